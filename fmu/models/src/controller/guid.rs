//! The controller FMU's GUIDs: today's, and those of the earlier interfaces whose serialized
//! states it still reads (`legacy`).

/// The controller's GUID. Change it (and the fingerprint test) whenever the variables or the
/// FMU-state layout change.
pub const GUID: &str = "amsim-controller-fmi2-v4-i94e91adad0e7f9cd";

/// The GUID of the third interface (every parameter `fixed`), whose serialized states are
/// still read.
pub const GUID_V3: &str = "amsim-controller-fmi2-v3-i19a04a5287464401";

/// The GUID of the second interface (before variable communication steps), whose serialized
/// states are still read.
pub const GUID_V2: &str = "amsim-controller-fmi2-v2-icbe79ed09c32c7b0";

/// The GUID of the controller's first interface.
pub const GUID_V1: &str = "amsim-controller-fmi2-v1-i0377e253a0e70c44";
