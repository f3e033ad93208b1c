//! What both model descriptions share besides the units (`units`): the copyright line.

/// `copyright` of both model descriptions, from the crate's Cargo metadata (`authors`,
/// `license`).
pub const COPYRIGHT: &str = concat!(
    "Copyright (c) ",
    env!("CARGO_PKG_AUTHORS"),
    "; licensed under ",
    env!("CARGO_PKG_LICENSE")
);
