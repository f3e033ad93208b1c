//! The body of every `fmi2*` function, generic over the model. Each one runs inside
//! [`guard`]: a NULL instance is rejected, the per-function allowed-state check runs first,
//! panics are caught (→ `fmi2Fatal`), and every failure is logged with the function's name.
//! The [`export_fmi2!`](crate::export_fmi2) macro turns these into the C symbols.

mod entry;
mod lifecycle_calls;
mod state;
mod stepping;
mod values;

pub use entry::guard;
pub use lifecycle_calls::*;
pub use state::*;
pub use stepping::*;
pub use values::*;
