//! The FMU state functions both versions share (get, set, free, size, serialize,
//! deserialize), over `phrod::fmu::UnitState` boxed behind the importer's opaque pointer.

use crate::{slice, slice_mut, Status};
use phrod::fmu::{FmuError, Unit, UnitState};
use std::ffi::c_void;

/// Store a state in `*slot`: a new box if null, else the box it holds.
///
/// # Safety
/// `slot` is null or valid; `*slot` is null or a state made here and not freed.
unsafe fn put(slot: *mut *mut c_void, saved: UnitState) -> Result<Status, FmuError> {
    // SAFETY: the caller's contract
    let Some(slot) = (unsafe { slot.as_mut() }) else {
        return Err(null());
    };
    match unsafe { (*slot as *mut UnitState).as_mut() } {
        Some(existing) => *existing = saved,
        None => *slot = Box::into_raw(Box::new(saved)) as *mut c_void,
    }
    Ok(Status::Ok)
}

/// The state behind an opaque pointer.
///
/// # Safety
/// `state` is null or a state made here and not freed.
unsafe fn saved<'a>(state: *mut c_void) -> Result<&'a UnitState, FmuError> {
    // SAFETY: the caller's contract
    unsafe { (state as *const UnitState).as_ref() }.ok_or_else(null)
}

fn null() -> FmuError {
    crate::null_array()
}

/// getFMUState.
///
/// # Safety
/// As [`put`].
pub(crate) unsafe fn get(u: &mut Unit, slot: *mut *mut c_void) -> Result<Status, FmuError> {
    unsafe { put(slot, u.save()) }
}

/// setFMUState.
///
/// # Safety
/// As [`saved`].
pub(crate) unsafe fn set(u: &mut Unit, state: *mut c_void) -> Result<Status, FmuError> {
    u.restore(unsafe { saved(state) }?).map(|_| Status::Ok)
}

/// freeFMUState: the box dropped and `*slot` set to null.
///
/// # Safety
/// As [`put`].
pub(crate) unsafe fn free(slot: *mut *mut c_void) -> Result<Status, FmuError> {
    if let Some(slot) = unsafe { slot.as_mut() } {
        if !slot.is_null() {
            drop(unsafe { Box::from_raw(*slot as *mut UnitState) });
            *slot = std::ptr::null_mut();
        }
    }
    Ok(Status::Ok)
}

/// serializedFMUStateSize.
///
/// # Safety
/// As [`saved`]; `size` null or valid.
pub(crate) unsafe fn size(
    u: &mut Unit,
    state: *mut c_void,
    size: *mut usize,
) -> Result<Status, FmuError> {
    let saved = unsafe { saved(state) }?;
    let size = unsafe { size.as_mut() }.ok_or_else(null)?;
    *size = u.serialize(saved).len();
    Ok(Status::Ok)
}

/// serializeFMUState into a buffer of exactly the size asked before.
///
/// # Safety
/// As [`saved`]; `bytes` null or `size` writable bytes.
pub(crate) unsafe fn serialize(
    u: &mut Unit,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Result<Status, FmuError> {
    let saved = unsafe { saved(state) }?;
    let out = unsafe { slice_mut(bytes, size) }.ok_or_else(null)?;
    let data = u.serialize(saved);
    if data.len() != out.len() {
        return Err(FmuError::State(format!(
            "the buffer holds {} bytes, the state {} (ask its size first)",
            out.len(),
            data.len()
        )));
    }
    out.copy_from_slice(&data);
    Ok(Status::Ok)
}

/// deserializeFMUState into `*slot`.
///
/// # Safety
/// `bytes` null or `size` readable bytes; `slot` as [`put`].
pub(crate) unsafe fn deserialize(
    u: &mut Unit,
    bytes: *const u8,
    size: usize,
    slot: *mut *mut c_void,
) -> Result<Status, FmuError> {
    let data = unsafe { slice(bytes, size) }.ok_or_else(null)?;
    let saved = u.deserialize(data)?;
    unsafe { put(slot, saved) }
}
