//! `fmi2GetFMUstate` … `fmi2DeSerializeFMUstate`: in-memory states tagged with the GUID hash,
//! serialized through the versioned envelope of [`crate::snapshot`].

use super::guard;
use crate::instance::Failure;
use crate::lifecycle as lc;
use crate::model::Model;
use crate::snapshot::{self, Snapshot};
use crate::types::*;

/// The in-memory FMU state behind an `fmi2FMUstate`, tagged with the GUID hash so a state of
/// another FMU is recognised.
#[repr(C)]
pub struct StateBox<S> {
    tag: u64,
    snapshot: Snapshot<S>,
}

fn state_tag<M: Model>() -> u64 {
    crate::hash::fnv1a64(M::INFO.guid.as_bytes()) ^ 0x5354_4154_4542_4f58
}

/// The snapshot behind `state`, if it is one of this FMU's.
///
/// # Safety
/// `state` must be NULL or a state pointer returned by an `fmi2*FMUstate` function.
unsafe fn state_ref<'a, M: Model>(
    state: Fmi2FmuState,
) -> Result<&'a mut StateBox<M::State>, Failure> {
    if state.is_null() {
        return Err(Failure::Rejected("NULL FMU state".to_string()));
    }
    // SAFETY: every state pointer starts with the u64 tag (repr(C)).
    let tag = unsafe { *(state as *const u64) };
    if tag != state_tag::<M>() {
        return Err(Failure::Rejected(format!(
            "the FMU state was not created by {}",
            M::INFO.model_identifier
        )));
    }
    // SAFETY: the tag identifies our own box type.
    Ok(unsafe { &mut *(state as *mut StateBox<M::State>) })
}

/// `fmi2GetFMUstate`: allocates a new state, or overwrites `*state` if it is not NULL.
///
/// # Safety
/// `state` must be a valid pointer to an `fmi2FMUstate` (NULL or ours).
pub unsafe fn get_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2GetFMUstate", lc::GET_FMU_STATE, |inst| {
            if state.is_null() {
                return Err(Failure::Rejected("NULL fmi2FMUstate pointer".to_string()));
            }
            let snapshot = inst.snapshot().map_err(Failure::Error)?;
            if (*state).is_null() {
                let b = Box::new(StateBox {
                    tag: state_tag::<M>(),
                    snapshot,
                });
                *state = Box::into_raw(b) as Fmi2FmuState;
            } else {
                state_ref::<M>(*state)?.snapshot = snapshot;
            }
            Ok(Fmi2Status::Ok)
        })
    }
}

/// `fmi2SetFMUstate` (also recovers an instance from the error state).
///
/// # Safety
/// `state` must be NULL or a state of this FMU.
pub unsafe fn set_fmu_state<M: Model>(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2SetFMUstate", lc::SET_FMU_STATE, |inst| {
            let b = state_ref::<M>(state)?;
            inst.restore(&b.snapshot).map_err(Failure::Rejected)?;
            Ok(Fmi2Status::Ok)
        })
    }
}

/// `fmi2FreeFMUstate`: frees `*state` and sets it to NULL.
///
/// # Safety
/// `state` must be a valid pointer to NULL or a state of this FMU.
pub unsafe fn free_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2FreeFMUstate", lc::FREE_FMU_STATE, |_| {
            if state.is_null() || (*state).is_null() {
                return Ok(Fmi2Status::Ok);
            }
            let b = state_ref::<M>(*state)?;
            drop(Box::from_raw(b as *mut StateBox<M::State>));
            *state = std::ptr::null_mut();
            Ok(Fmi2Status::Ok)
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `state` must be a state of this FMU, `size` a valid pointer.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2SerializedFMUstateSize", lc::GET_FMU_STATE, |_| {
            let b = state_ref::<M>(state)?;
            if size.is_null() {
                return Err(Failure::Rejected("NULL size pointer".to_string()));
            }
            let bytes = snapshot::encode(&b.snapshot, M::INFO.guid).map_err(Failure::Rejected)?;
            *size = bytes.len();
            Ok(Fmi2Status::Ok)
        })
    }
}

/// `fmi2SerializeFMUstate` into a buffer of `size` bytes (at least the serialized size).
///
/// # Safety
/// `state` must be a state of this FMU and `buffer` hold `size` bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    buffer: *mut Fmi2Byte,
    size: usize,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2SerializeFMUstate", lc::GET_FMU_STATE, |_| {
            let b = state_ref::<M>(state)?;
            let bytes = snapshot::encode(&b.snapshot, M::INFO.guid).map_err(Failure::Rejected)?;
            if buffer.is_null() || size < bytes.len() {
                return Err(Failure::Rejected(format!(
                    "buffer of {size} bytes for a state of {} bytes",
                    bytes.len()
                )));
            }
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), buffer as *mut u8, bytes.len());
            Ok(Fmi2Status::Ok)
        })
    }
}

/// `fmi2DeSerializeFMUstate`: a blob of another FMU or version, or a damaged one, is rejected
/// with a logged error and `*state` is left untouched; the instance is not affected.
///
/// # Safety
/// `buffer` must hold `size` bytes; `state` must be a valid pointer.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: Fmi2Component,
    buffer: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2DeSerializeFMUstate", lc::SET_FMU_STATE, |_| {
            if state.is_null() || (buffer.is_null() && size > 0) {
                return Err(Failure::Rejected(
                    "NULL buffer or state pointer".to_string(),
                ));
            }
            let bytes: &[u8] = if size == 0 {
                &[]
            } else {
                std::slice::from_raw_parts(buffer as *const u8, size)
            };
            let mut guids = vec![M::INFO.guid];
            guids.extend_from_slice(M::LEGACY_GUIDS);
            let (which, payload) =
                snapshot::open(bytes, &guids).map_err(|e| Failure::Rejected(e.to_string()))?;
            let snapshot: Snapshot<M::State> = match which {
                0 => snapshot::decode_payload(payload)
                    .map_err(|e| Failure::Rejected(e.to_string()))?,
                i => M::upgrade(i - 1, payload).map_err(|e| {
                    Failure::Rejected(format!(
                        "serialized FMU state of the earlier interface {}: {e}",
                        guids[i]
                    ))
                })?,
            };
            if !(*state).is_null() {
                if let Ok(b) = state_ref::<M>(*state) {
                    b.snapshot = snapshot;
                    return Ok(Fmi2Status::Ok);
                }
            }
            *state = Box::into_raw(Box::new(StateBox {
                tag: state_tag::<M>(),
                snapshot,
            })) as Fmi2FmuState;
            Ok(Fmi2Status::Ok)
        })
    }
}
