//! A node process's entry point: parse `node <role> --spec FILE`, serve the role, map the
//! outcome to an exit status the orchestrator understands.

use super::controller::ControllerNode;
use super::event_loop::serve;
use super::observer::ObserverNode;
use super::plant::PlantNode;
use crate::error::{IpcError, Result};
use crate::role::Role;
use std::path::{Path, PathBuf};

/// Exit status of a node whose watchdog fired (its upstream went silent: a symptom, not the
/// cause, of a failure elsewhere).
pub const EXIT_WATCHDOG: u8 = 4;

/// Exit status of a node that rejected a message from the plant; the observer's and the
/// controller's are this plus one and plus two ([`protocol_exit`]): the status names the
/// sender to blame.
pub const EXIT_PROTOCOL_BASE: u8 = 5;

/// The exit status of a node that rejected a message from `from`.
pub fn protocol_exit(from: Role) -> u8 {
    EXIT_PROTOCOL_BASE + from.index() as u8
}

/// The sender a node's exit `code` blames, if it is a protocol exit.
pub fn protocol_culprit(code: i32) -> Option<Role> {
    let i = code.checked_sub(i32::from(EXIT_PROTOCOL_BASE))?;
    usize::try_from(i)
        .ok()
        .and_then(|i| Role::ALL.get(i).copied())
}

/// Run the node `role` of the run described at `spec_path` to completion.
pub fn run(role: Role, spec_path: &Path) -> Result<()> {
    match role {
        Role::Plant => serve::<PlantNode>(spec_path),
        Role::Observer => serve::<ObserverNode>(spec_path),
        Role::Controller => serve::<ControllerNode>(spec_path),
    }
}

/// Run a node as a process's main function: the exit status to end the process with —
/// 0 when done (or stopped on request), [`EXIT_WATCHDOG`] when its watchdog fired,
/// [`protocol_exit`] when it rejected a message, 1 on any other failure (printed to stderr).
pub fn main_exit_code(role: Role, spec_path: &Path) -> u8 {
    match run(role, spec_path) {
        Ok(()) => 0,
        Err(e @ IpcError::Stopped { .. }) => {
            tracing::info!("{e}");
            0
        }
        Err(e @ IpcError::Watchdog { .. }) => {
            eprintln!("error: {e}");
            EXIT_WATCHDOG
        }
        Err(e @ IpcError::Protocol { from, .. }) => {
            eprintln!("error: {e}");
            protocol_exit(from)
        }
        Err(e) => {
            eprintln!("error: {role} node: {e}");
            if matches!(e, IpcError::FmuPrepare(_) | IpcError::FmuCall(_)) {
                // The orchestrator adds the node's own account to its report.
                if let Some(dir) = spec_path.parent() {
                    let _ = std::fs::write(crate::spec::failure_file(dir, role), e.to_string());
                }
            }
            1
        }
    }
}

/// Parse a node command line `node <role> --spec FILE` (after the program name).
pub fn parse_args(args: &[String]) -> Result<(Role, PathBuf)> {
    match args {
        [node, role, flag, file] if node == "node" && flag == "--spec" => {
            let role = Role::from_name(role)
                .ok_or_else(|| IpcError::Usage(format!("unknown role `{role}`")))?;
            Ok((role, file.into()))
        }
        _ => Err(IpcError::Usage(format!("got {} arguments", args.len()))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_command_lines_parse_and_bad_ones_say_why() {
        let args = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let (role, spec) = parse_args(&args(&["node", "observer", "--spec", "s.json"])).unwrap();
        assert_eq!((role, spec), (Role::Observer, PathBuf::from("s.json")));
        let e = parse_args(&args(&["node", "pilot", "--spec", "s.json"])).unwrap_err();
        assert!(
            matches!(&e, IpcError::Usage(m) if m.contains("pilot")),
            "{e}"
        );
        let e = parse_args(&args(&["node", "plant"])).unwrap_err();
        assert!(matches!(e, IpcError::Usage(_)), "{e}");
    }
}
