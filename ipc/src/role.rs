//! The node roles of a run (a leaf module: every other module may name a role, none of them is
//! needed to define one).

use serde::{Deserialize, Serialize};

/// The three node roles, in chain order: plant → observer → controller → plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Integrates the plant, is the clock in realtime mode, writes the log.
    Plant,
    /// Runs the extended state observers.
    Observer,
    /// Runs the control law.
    Controller,
}

impl Role {
    /// All three, in chain order.
    pub const ALL: [Role; 3] = [Role::Plant, Role::Observer, Role::Controller];

    /// Lower-case name (CLI value, iceoryx2 node name).
    pub fn name(self) -> &'static str {
        match self {
            Role::Plant => "plant",
            Role::Observer => "observer",
            Role::Controller => "controller",
        }
    }

    /// The role called `name` ([`Role::name`]), if any.
    pub fn from_name(name: &str) -> Option<Role> {
        Role::ALL.into_iter().find(|r| r.name() == name)
    }

    /// Index in [`Role::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_index_the_chain_order() {
        for (i, r) in Role::ALL.into_iter().enumerate() {
            assert_eq!(Role::from_name(r.name()), Some(r));
            assert_eq!(r.index(), i);
        }
        assert_eq!(Role::from_name("pilot"), None);
    }
}
