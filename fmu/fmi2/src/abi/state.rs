//! `fmi2GetFMUstate` … `fmi2DeSerializeFMUstate`: in-memory states tagged with the GUID hash,
//! serialized through the versioned envelope of [`crate::snapshot`].

use super::entry::{guard, slice_in, slice_out};
use crate::instance::{Failure, Instance};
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
/// `state` must be NULL or a live state pointer returned by an `fmi2*FMUstate` function of an
/// amsim FMU (every one starts with a `u64` tag), not referenced elsewhere while the returned
/// reference lives.
unsafe fn state_ref<'a, M: Model>(
    state: Fmi2FmuState,
) -> Result<&'a mut StateBox<M::State>, Failure> {
    if state.is_null() {
        return Err(Failure::Rejected("NULL FMU state".to_string()));
    }
    // SAFETY: non-NULL, so by the contract a `StateBox` of some amsim FMU: `repr(C)` with the
    // `u64` tag first, aligned and initialised.
    let tag = unsafe { *(state as *const u64) };
    if tag != state_tag::<M>() {
        return Err(Failure::Rejected(format!(
            "the FMU state was not created by {}",
            M::INFO.model_identifier
        )));
    }
    // SAFETY: the tag is this FMU's, so the pointer is a live `Box<StateBox<M::State>>` of
    // this FMU, unaliased by the contract.
    Ok(unsafe { &mut *(state as *mut StateBox<M::State>) })
}

/// A new heap state holding `snapshot`, as the opaque pointer handed to the importer.
fn new_state<M: Model>(snapshot: Snapshot<M::State>) -> Fmi2FmuState {
    let b = Box::new(StateBox {
        tag: state_tag::<M>(),
        snapshot,
    });
    Box::into_raw(b) as Fmi2FmuState
}

/// `fmi2GetFMUstate`: allocates a new state, or overwrites `*state` if it is not NULL.
///
/// # Safety
/// `state` must be NULL or a valid pointer to an `fmi2FMUstate` that is NULL or a live state
/// of this FMU; `c` as for [`guard`].
pub unsafe fn get_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    // SAFETY: by the contract `state` is NULL or valid for reads and writes.
    let slot = unsafe { state.as_mut() };
    // SAFETY: by the contract `*state` is NULL (→ None) or a live state (checked by its tag).
    let existing = slot
        .as_ref()
        .filter(|s| !s.is_null())
        .map(|s| unsafe { state_ref::<M>(**s) });
    let body = |inst: &mut Instance<M>| {
        let Some(slot) = slot else {
            return Err(Failure::Rejected("NULL fmi2FMUstate pointer".to_string()));
        };
        let snapshot = inst.snapshot()?;
        match existing {
            None => *slot = new_state::<M>(snapshot),
            Some(b) => b?.snapshot = snapshot,
        }
        Ok(Fmi2Status::Ok)
    };
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, "fmi2GetFMUstate", lc::GET_FMU_STATE, body) }
}

/// `fmi2SetFMUstate` (also recovers an instance from the error state).
///
/// # Safety
/// `state` must be NULL or a live state of this FMU; `c` as for [`guard`].
pub unsafe fn set_fmu_state<M: Model>(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    // SAFETY: by the contract NULL (refused) or a live state (checked by its tag).
    let b = unsafe { state_ref::<M>(state) };
    let body = |inst: &mut Instance<M>| {
        inst.restore(&b?.snapshot)
            .map_err(|e| Failure::Rejected(crate::error::message(&e)))?;
        Ok(Fmi2Status::Ok)
    };
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, "fmi2SetFMUstate", lc::SET_FMU_STATE, body) }
}

/// `fmi2FreeFMUstate`: frees `*state` and sets it to NULL.
///
/// # Safety
/// `state` must be NULL or a valid pointer to an `fmi2FMUstate` that is NULL or a live state of
/// this FMU, not used again after it is freed; `c` as for [`guard`].
pub unsafe fn free_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    // SAFETY: by the contract `state` is NULL or valid for reads and writes.
    let slot = unsafe { state.as_mut() };
    // SAFETY: by the contract `*state` is NULL (→ None) or a live state (checked by its tag).
    let existing = slot
        .as_ref()
        .filter(|s| !s.is_null())
        .map(|s| unsafe { state_ref::<M>(**s) });
    let body = |_: &mut Instance<M>| {
        let (Some(slot), Some(b)) = (slot, existing) else {
            return Ok(Fmi2Status::Ok);
        };
        let b: *mut StateBox<M::State> = b?;
        // SAFETY: `b` is this FMU's live state, allocated by `new_state` as a `Box`; the
        // importer gives it up with this call, and the slot is cleared right after.
        drop(unsafe { Box::from_raw(b) });
        *slot = std::ptr::null_mut();
        Ok(Fmi2Status::Ok)
    };
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, "fmi2FreeFMUstate", lc::FREE_FMU_STATE, body) }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `state` must be NULL or a live state of this FMU, `size` NULL or valid for a write; `c` as
/// for [`guard`].
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    // SAFETY: by the contract NULL (refused) or a live state (checked by its tag).
    let b = unsafe { state_ref::<M>(state) };
    // SAFETY: by the contract `size` is NULL or valid for one write.
    let size = unsafe { size.as_mut() };
    let body = |_: &mut Instance<M>| {
        let b = b?;
        let Some(size) = size else {
            return Err(Failure::Rejected("NULL size pointer".to_string()));
        };
        let bytes = snapshot::encode(&b.snapshot, M::INFO.guid).map_err(Failure::Rejected)?;
        *size = bytes.len();
        Ok(Fmi2Status::Ok)
    };
    let (name, mask) = ("fmi2SerializedFMUstateSize", lc::GET_FMU_STATE);
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, name, mask, body) }
}

/// `fmi2SerializeFMUstate` into a buffer of `size` bytes (at least the serialized size).
///
/// # Safety
/// `state` must be NULL or a live state of this FMU and `buffer` NULL or valid for `size`
/// byte writes; `c` as for [`guard`].
pub unsafe fn serialize_fmu_state<M: Model>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    buffer: *mut Fmi2Byte,
    size: usize,
) -> Fmi2Status {
    // SAFETY: by the contract NULL (refused) or a live state (checked by its tag).
    let b = unsafe { state_ref::<M>(state) };
    // SAFETY: by the contract `buffer` is NULL or valid for `size` byte writes.
    let out = unsafe { slice_out(buffer.cast::<u8>(), size) };
    let body = |_: &mut Instance<M>| {
        let b = b?;
        let bytes = snapshot::encode(&b.snapshot, M::INFO.guid).map_err(Failure::Rejected)?;
        let out = match out {
            Some(out) if out.len() >= bytes.len() => out,
            _ => {
                return Err(Failure::Rejected(format!(
                    "buffer of {size} bytes for a state of {} bytes",
                    bytes.len()
                )))
            }
        };
        for (slot, byte) in out.iter_mut().zip(bytes) {
            slot.write(byte);
        }
        Ok(Fmi2Status::Ok)
    };
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, "fmi2SerializeFMUstate", lc::GET_FMU_STATE, body) }
}

/// `fmi2DeSerializeFMUstate`: a blob of another FMU or version, or a damaged one, is rejected
/// with a logged error and `*state` is left untouched; the instance is not affected.
///
/// # Safety
/// `buffer` must be NULL or hold `size` bytes; `state` NULL or a valid pointer to an
/// `fmi2FMUstate` that is NULL or a live state; `c` as for [`guard`].
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: Fmi2Component,
    buffer: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    // SAFETY: by the contract `buffer` is NULL or holds `size` readable bytes.
    let bytes = unsafe { slice_in(buffer.cast::<u8>(), size) };
    // SAFETY: by the contract `state` is NULL or valid for reads and writes.
    let slot = unsafe { state.as_mut() };
    // SAFETY: by the contract `*state` is NULL (→ None) or a live state (checked by its tag; a
    // state of another FMU is not reused).
    let existing = slot
        .as_ref()
        .filter(|s| !s.is_null())
        .and_then(|s| unsafe { state_ref::<M>(**s) }.ok());
    let body = |_: &mut Instance<M>| {
        let (Some(slot), Some(bytes)) = (slot, bytes) else {
            return Err(Failure::Rejected(
                "NULL buffer or state pointer".to_string(),
            ));
        };
        let mut guids = vec![M::INFO.guid];
        guids.extend_from_slice(M::LEGACY_GUIDS);
        let (which, payload) =
            snapshot::open(bytes, &guids).map_err(|e| Failure::Rejected(e.to_string()))?;
        let snapshot: Snapshot<M::State> = match which {
            0 => snapshot::decode_payload(payload).map_err(|e| Failure::Rejected(e.to_string()))?,
            i => M::upgrade(i - 1, payload)
                .map_err(|e| Failure::Rejected(crate::error::message(&e)))?,
        };
        match existing {
            Some(b) => b.snapshot = snapshot,
            None => *slot = new_state::<M>(snapshot),
        }
        Ok(Fmi2Status::Ok)
    };
    let (name, mask) = ("fmi2DeSerializeFMUstate", lc::SET_FMU_STATE);
    // SAFETY: `c` is passed on under this function's own contract, which is `guard`'s.
    unsafe { guard::<M>(c, name, mask, body) }
}
