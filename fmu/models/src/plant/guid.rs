//! The plant FMU's GUIDs: today's, and those of the earlier interfaces whose serialized states
//! it still reads (`legacy`).

/// The plant's GUID. Change it (and the fingerprint test) whenever the variables or the
/// FMU-state layout change.
pub const GUID: &str = "amsim-plant-fmi2-v3-ie0b6a186823a44c4";

/// The GUID of the first interface (before the contact and realism parameters), whose
/// serialized states are still read.
pub const GUID_V1: &str = "amsim-plant-fmi2-v1-ic29e29067ec718c2";

/// The GUID of the second interface (before variable communication steps: no sub-sample time
/// in the state, no `fmu.max_samples_per_step`), whose serialized states are still read.
pub const GUID_V2: &str = "amsim-plant-fmi2-v2-i27166ff71124c36c";
