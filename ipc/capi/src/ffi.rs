//! The `extern "C"` functions of `ipc/include/amsim_ipc_tap.h`.
//!
//! Every function catches panics (a panic becomes [`AMSIM_ERROR`] with the message in the
//! handle), checks its pointers, and returns a status code; the last error of a handle is kept
//! in the handle itself (`amsim_tap_last_error`), so there is no global mutable state and two
//! taps in one process never see each other's errors.

use crate::error::CapiError;
use crate::format;
use crate::tap::{Next, Tap};
use amsim_ipc::payload::TelemetryMsg;
use std::ffi::{c_char, c_int, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Duration;

/// Status: success (a row was read, a call succeeded).
pub const AMSIM_OK: c_int = 0;
/// Status: no row within the timeout; the run goes on.
pub const AMSIM_TIMEOUT: c_int = 1;
/// Status: the run is over and every row it published was read.
pub const AMSIM_END: c_int = 2;
/// Status: failure (the message: `amsim_tap_last_error`).
pub const AMSIM_ERROR: c_int = -1;

/// A tap handle (`amsim_tap` in C): the tap once opened, and the last error.
pub struct AmsimTap {
    tap: Option<Tap>,
    last_error: CString,
}

impl AmsimTap {
    fn fail(&mut self, e: CapiError) -> c_int {
        let text = e.to_string().replace('\0', " ");
        self.last_error = CString::new(text).unwrap_or_default();
        AMSIM_ERROR
    }
}

/// The message of a caught panic.
fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".into())
}

/// Run `f` on the handle `tap`, catching panics into its last error.
///
/// # Safety
/// `tap` is null or a pointer from [`amsim_tap_new`] not yet freed, used by one thread.
unsafe fn with_tap(
    tap: *mut AmsimTap,
    f: impl FnOnce(&mut AmsimTap) -> Result<c_int, CapiError>,
) -> c_int {
    // SAFETY: the caller's contract.
    let Some(t) = (unsafe { tap.as_mut() }) else {
        return AMSIM_ERROR;
    };
    let r = catch_unwind(AssertUnwindSafe(|| f(&mut *t)));
    match r {
        Ok(Ok(code)) => code,
        Ok(Err(e)) => t.fail(e),
        Err(p) => t.fail(CapiError::Panicked(panic_text(p))),
    }
}

/// A new, unopened tap handle; null only if memory ran out. Free it with [`amsim_tap_free`].
#[no_mangle]
pub extern "C" fn amsim_tap_new() -> *mut AmsimTap {
    catch_unwind(|| {
        Box::into_raw(Box::new(AmsimTap {
            tap: None,
            last_error: CString::default(),
        }))
    })
    .unwrap_or(std::ptr::null_mut())
}

/// Open the telemetry of the run of `--domain` `domain` (a NUL-terminated name), waiting up to
/// `timeout_ms` for the run to appear. [`AMSIM_OK`] or [`AMSIM_ERROR`].
///
/// # Safety
/// `tap` is null or from [`amsim_tap_new`]; `domain` is null or a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn amsim_tap_open(
    tap: *mut AmsimTap,
    domain: *const c_char,
    timeout_ms: u64,
) -> c_int {
    // SAFETY: the caller's contract.
    unsafe {
        with_tap(tap, |t| {
            if domain.is_null() {
                return Err(CapiError::Argument("amsim_tap_open: domain is NULL".into()));
            }
            // SAFETY: the caller's contract.
            let name = CStr::from_ptr(domain).to_str().map_err(|_| {
                CapiError::Argument("amsim_tap_open: the domain name is not UTF-8".into())
            })?;
            t.tap = None;
            t.tap = Some(Tap::open(name, Duration::from_millis(timeout_ms))?);
            Ok(AMSIM_OK)
        })
    }
}

/// Wait up to `timeout_ms` for the next row and copy it into `*row`: [`AMSIM_OK`] (a row),
/// [`AMSIM_TIMEOUT`], [`AMSIM_END`] (the run is over, every row read) or [`AMSIM_ERROR`].
///
/// # Safety
/// `tap` is null or from [`amsim_tap_new`]; `row` is null or points to an
/// `amsim_telemetry_msg`.
#[no_mangle]
pub unsafe extern "C" fn amsim_tap_next(
    tap: *mut AmsimTap,
    timeout_ms: u64,
    row: *mut TelemetryMsg,
) -> c_int {
    // SAFETY: the caller's contract.
    unsafe {
        with_tap(tap, |t| {
            if row.is_null() {
                return Err(CapiError::Argument("amsim_tap_next: row is NULL".into()));
            }
            let tap = t.tap.as_mut().ok_or(CapiError::NotOpen)?;
            Ok(match tap.next(Duration::from_millis(timeout_ms))? {
                Next::Row(r) => {
                    // SAFETY: `row` points to a writable amsim_telemetry_msg.
                    row.write(r);
                    AMSIM_OK
                }
                Next::Timeout => AMSIM_TIMEOUT,
                Next::End => AMSIM_END,
            })
        })
    }
}

/// Rows of a complete run (N + 1, from the run's domain file); 0 if `tap` is null or not open.
///
/// # Safety
/// `tap` is null or from [`amsim_tap_new`].
#[no_mangle]
pub unsafe extern "C" fn amsim_tap_samples(tap: *const AmsimTap) -> u64 {
    // SAFETY: the caller's contract.
    catch_unwind(AssertUnwindSafe(|| {
        unsafe { tap.as_ref() }
            .and_then(|t| t.tap.as_ref())
            .map_or(0, Tap::samples)
    }))
    .unwrap_or(0)
}

/// Rows this tap never saw (dropped before it read them); 0 if `tap` is null or not open.
///
/// # Safety
/// `tap` is null or from [`amsim_tap_new`].
#[no_mangle]
pub unsafe extern "C" fn amsim_tap_missed(tap: *const AmsimTap) -> u64 {
    // SAFETY: the caller's contract.
    catch_unwind(AssertUnwindSafe(|| {
        unsafe { tap.as_ref() }
            .and_then(|t| t.tap.as_ref())
            .map_or(0, Tap::missed)
    }))
    .unwrap_or(0)
}

/// The last error of `tap` (empty if none; "null tap" for a null handle). Valid until the next
/// call on `tap`.
///
/// # Safety
/// `tap` is null or from [`amsim_tap_new`].
#[no_mangle]
pub unsafe extern "C" fn amsim_tap_last_error(tap: *const AmsimTap) -> *const c_char {
    static NULL_TAP: &CStr = c"null tap";
    // SAFETY: the caller's contract.
    match unsafe { tap.as_ref() } {
        Some(t) => t.last_error.as_ptr(),
        None => NULL_TAP.as_ptr(),
    }
}

/// Close and free `tap` (null is ignored). Its iceoryx2 ports and node are released.
///
/// # Safety
/// `tap` is null or from [`amsim_tap_new`], not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn amsim_tap_free(tap: *mut AmsimTap) {
    if tap.is_null() {
        return;
    }
    // SAFETY: the caller's contract: a pointer from Box::into_raw, freed once.
    let b = unsafe { Box::from_raw(tap) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(b)));
}

/// Copy `text` and a NUL into `buf` of `len` bytes; `*written` (if not null) = the bytes
/// needed without the NUL. [`AMSIM_ERROR`] if `buf` is null or too small.
///
/// # Safety
/// `buf` is null or has `len` writable bytes; `written` is null or writable.
unsafe fn copy_out(text: &[u8], buf: *mut c_char, len: usize, written: *mut usize) -> c_int {
    if !written.is_null() {
        // SAFETY: the caller's contract.
        unsafe { written.write(text.len()) };
    }
    if buf.is_null() || len < text.len() + 1 {
        return AMSIM_ERROR;
    }
    // SAFETY: `buf` has at least text.len() + 1 bytes.
    unsafe {
        std::ptr::copy_nonoverlapping(text.as_ptr(), buf.cast::<u8>(), text.len());
        buf.add(text.len()).write(0);
    }
    AMSIM_OK
}

/// Format `row` as amsim writes a CSV line (its spelling of every number, `,` between cells,
/// a `\n` at the end) into `buf` (`len` bytes, NUL-terminated). `*written` (if not null) gets
/// the line's length without the NUL, also when `buf` is too small ([`AMSIM_ERROR`]); 1 024
/// bytes always suffice. [`AMSIM_ERROR`] also if `row` is null or its `columns` is not 45.
///
/// # Safety
/// `row` is null or points to an `amsim_telemetry_msg`; `buf` is null or has `len` writable
/// bytes; `written` is null or writable.
#[no_mangle]
pub unsafe extern "C" fn amsim_format_row(
    row: *const TelemetryMsg,
    buf: *mut c_char,
    len: usize,
    written: *mut usize,
) -> c_int {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract.
        let Some(row) = (unsafe { row.as_ref() }) else {
            return AMSIM_ERROR;
        };
        if row.columns as usize != row.row.len() {
            return AMSIM_ERROR;
        }
        let mut line = Vec::with_capacity(1024);
        format::push_row(&mut line, &row.row);
        // SAFETY: the caller's contract.
        unsafe { copy_out(&line, buf, len, written) }
    }))
    .unwrap_or(AMSIM_ERROR)
}

/// The CSV header line of amsim (MODEL.md §9, with its `\n`) into `buf`, as
/// [`amsim_format_row`] does.
///
/// # Safety
/// `buf` is null or has `len` writable bytes; `written` is null or writable.
#[no_mangle]
pub unsafe extern "C" fn amsim_csv_header(
    buf: *mut c_char,
    len: usize,
    written: *mut usize,
) -> c_int {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's contract.
        unsafe { copy_out(format::header().as_bytes(), buf, len, written) }
    }))
    .unwrap_or(AMSIM_ERROR)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_handles_and_unopened_taps_fail_cleanly() {
        // SAFETY: null and fresh handles are within the contract.
        unsafe {
            assert_eq!(
                amsim_tap_open(std::ptr::null_mut(), c"x".as_ptr(), 0),
                AMSIM_ERROR
            );
            let t = amsim_tap_new();
            let mut row = TelemetryMsg::default();
            assert_eq!(amsim_tap_next(t, 0, &mut row), AMSIM_ERROR);
            let e = CStr::from_ptr(amsim_tap_last_error(t)).to_str().unwrap();
            assert!(e.contains("not open"), "{e}");
            assert_eq!(amsim_tap_open(t, c"bad_name".as_ptr(), 0), AMSIM_ERROR);
            let e = CStr::from_ptr(amsim_tap_last_error(t)).to_str().unwrap();
            assert!(e.contains("bad_name"), "{e}");
            let name = CString::new(format!("capinone{}", std::process::id())).unwrap();
            assert_eq!(amsim_tap_open(t, name.as_ptr(), 50), AMSIM_ERROR);
            let e = CStr::from_ptr(amsim_tap_last_error(t)).to_str().unwrap();
            assert!(e.contains("no live run") && e.contains("50 ms"), "{e}");
            assert_eq!(amsim_tap_samples(t), 0);
            amsim_tap_free(t);
            amsim_tap_free(std::ptr::null_mut());
        }
    }

    #[test]
    fn rows_and_the_header_are_formatted_into_the_buffer_or_refused_when_it_is_short() {
        let mut row = TelemetryMsg::default();
        row.row[0] = 0.001;
        row.row[1] = -1.5e-7;
        let mut buf = [0 as c_char; 1024];
        let mut n = 0usize;
        // SAFETY: valid pointers and lengths.
        unsafe {
            assert_eq!(
                amsim_format_row(&row, buf.as_mut_ptr(), buf.len(), &mut n),
                AMSIM_OK
            );
            let s = CStr::from_ptr(buf.as_ptr()).to_str().unwrap();
            assert_eq!(s.len(), n);
            assert!(
                s.starts_with("0.001,-1.5e-7,0,") && s.ends_with(",0\n"),
                "{s}"
            );
            assert_eq!(s.matches(',').count(), 44);
            assert_eq!(
                amsim_format_row(&row, buf.as_mut_ptr(), 5, &mut n),
                AMSIM_ERROR
            );
            assert_eq!(n, s.len(), "the needed length is reported");
            row.columns = 3;
            assert_eq!(
                amsim_format_row(&row, buf.as_mut_ptr(), 1024, &mut n),
                AMSIM_ERROR
            );
            assert_eq!(
                amsim_csv_header(buf.as_mut_ptr(), buf.len(), &mut n),
                AMSIM_OK
            );
            let h = CStr::from_ptr(buf.as_ptr()).to_str().unwrap();
            assert_eq!(h, format::header());
        }
    }
}
