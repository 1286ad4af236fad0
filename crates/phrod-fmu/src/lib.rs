//! The shared library inside phrod's FMUs: the C functions of FMI 2.0 Co-Simulation
//! ([`fmi2`]) and FMI 3.0 Co-Simulation ([`fmi3`]) over [`phrod::fmu::Unit`].
//!
//! This crate is phrod's C ABI, and the only place with `unsafe` code: the importer hands raw
//! pointers (instances, value-reference arrays, strings, callbacks) and the FMI standard fixes
//! the signatures. Every entry point checks its pointers for null, catches any panic and turns
//! it into the fatal status with a logged message, so no panic crosses the C boundary. The
//! unit's own logic (phases, variables, stepping, state) is safe Rust in `phrod::fmu`, tested
//! there; the functions here only translate.

use phrod::fmu::{FmuError, Unit};
use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;

pub mod fmi2;
pub mod fmi3;
mod state;

/// The status of a call, numbered as both FMI 2 and FMI 3 number it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i32)]
pub enum Status {
    /// fmi2OK / fmi3OK.
    Ok = 0,
    /// fmi2Warning / fmi3Warning.
    Warning = 1,
    /// fmi2Discard / fmi3Discard: the step could not be taken; the state is the last good one.
    Discard = 2,
    /// fmi2Error / fmi3Error: the call was wrong; the instance is still usable.
    Error = 3,
    /// fmi2Fatal / fmi3Fatal: a bug (a caught panic); the instance must be freed.
    Fatal = 4,
}

/// How an instance reports to the importer.
#[derive(Clone, Copy)]
pub(crate) enum Logger {
    /// FMI 2's variadic logger (called with the format "%s" and the message).
    Two(fmi2::Logger, *mut c_void),
    /// FMI 3's logger.
    Three(fmi3::Logger, *mut c_void),
    /// No logger given.
    Silent,
}

/// One instance: the unit, its name and its logger. The unit sits behind a mutex, so that an
/// importer that calls one instance from two threads at once gets an error, not a data race.
pub(crate) struct Instance {
    unit: Mutex<Unit>,
    name: CString,
    logger: Logger,
    debug: std::sync::atomic::AtomicBool,
}

impl Instance {
    pub(crate) fn new(unit: Unit, name: &str, logger: Logger, debug: bool) -> Self {
        Self {
            unit: Mutex::new(unit),
            name: cstring(name),
            logger,
            debug: debug.into(),
        }
    }

    /// Log `message` with `status` (errors always; information only with debug logging on).
    pub(crate) fn log(&self, status: Status, category: &str, message: &str) {
        if status == Status::Ok && !self.debug.load(std::sync::atomic::Ordering::Relaxed) {
            return;
        }
        log_to(self.logger, &self.name, status, category, message);
    }

    pub(crate) fn set_debug(&self, on: bool) {
        self.debug.store(on, std::sync::atomic::Ordering::Relaxed);
    }
}

/// Send a message to `logger`.
pub(crate) fn log_to(logger: Logger, name: &CStr, status: Status, category: &str, message: &str) {
    let category = cstring(category);
    let message = cstring(message);
    // SAFETY: the importer gave these callbacks for the instance's life; the strings are ours
    // and live through the call; FMI 2's logger is printf-like, so it gets "%s" and the text.
    unsafe {
        match logger {
            Logger::Two(Some(f), env) => f(
                env,
                name.as_ptr(),
                status as i32,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            ),
            Logger::Three(Some(f), env) => {
                f(env, status as i32, category.as_ptr(), message.as_ptr())
            }
            _ => {}
        }
    }
}

/// A C string of `text` (an inner NUL, which no phrod message has, is dropped).
pub(crate) fn cstring(text: &str) -> CString {
    CString::new(text.replace('\0', "")).unwrap_or_default()
}

/// A C string argument, or None for null or text that is not UTF-8.
///
/// # Safety
/// `p` is null or points to a NUL-terminated string.
pub(crate) unsafe fn text<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: the caller's contract
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

/// An array argument of `n` elements (empty for n = 0, None for a null pointer with n > 0).
///
/// # Safety
/// `p` is null or points to `n` valid elements.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: the caller's contract
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// A mutable array argument of `n` elements.
///
/// # Safety
/// `p` is null or points to `n` valid, writable elements.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: the caller's contract
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// Run `f` on the unit of instance `instance` for the entry point `call`: a null instance is
/// an error, a unit in use by another thread an error, a panic the fatal status; every error
/// is logged with its message.
///
/// # Safety
/// `instance` is null or an instance made by this library's instantiate and not yet freed.
pub(crate) unsafe fn with_unit(
    instance: *mut c_void,
    call: &str,
    f: impl FnOnce(&mut Unit) -> Result<Status, FmuError>,
) -> Status {
    if instance.is_null() {
        return Status::Error;
    }
    // SAFETY: the caller's contract: a live instance of ours
    let inst = unsafe { &*(instance as *const Instance) };
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let Ok(mut unit) = inst.unit.try_lock() else {
            return Err((
                Status::Error,
                "the instance is in use by another call (one instance must not be called from two threads at once)".to_string(),
            ));
        };
        f(&mut unit).map_err(|e| (error_status(&e), e.to_string()))
    }));
    match outcome {
        Ok(Ok(status)) => status,
        Ok(Err((status, message))) => {
            inst.log(status, "logStatusError", &format!("{call}: {message}"));
            status
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic".into());
            inst.log(
                Status::Fatal,
                "logStatusFatal",
                &format!("{call}: internal error ({what}); please report it"),
            );
            Status::Fatal
        }
    }
}

/// A step the simulation could not take is a discard (the state is the last good one);
/// anything else the importer did wrong is an error.
fn error_status(e: &FmuError) -> Status {
    match e {
        FmuError::Simulation(_) => Status::Discard,
        _ => Status::Error,
    }
}

/// Catch a panic in an entry point that has no instance yet (instantiate).
pub(crate) fn guarded<T>(fallback: T, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(fallback)
}

/// The resources folder of an FMU from FMI 2's `fmuResourceLocation` URI
/// (`file:///abs/path/resources`, `file:/abs/path`, percent-encoded) or a plain path.
pub fn resource_dir(location: &str) -> std::path::PathBuf {
    let rest = location
        .strip_prefix("file://localhost")
        .or_else(|| location.strip_prefix("file://"))
        .or_else(|| location.strip_prefix("file:"))
        .unwrap_or(location);
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    std::path::PathBuf::from(String::from_utf8_lossy(&out).into_owned())
}

/// Load the unit of an FMU's resources and check the importer's token against it.
pub(crate) fn load_unit(resources: &std::path::Path, token: Option<&str>) -> Result<Unit, String> {
    let unit = Unit::load(resources).map_err(|e| e.to_string())?;
    match token {
        Some(t) if t != unit.token() => Err(format!(
            "the model description's token {t} is not this FMU's {} (resources/ edited after export?)",
            unit.token()
        )),
        _ => Ok(unit),
    }
}

/// The error of a call given a null pointer where an array or a state was due.
pub(crate) fn null_array() -> FmuError {
    FmuError::NullPointer
}

/// The error of a call the FMU has but does not support.
pub(crate) fn unsupported(what: &'static str) -> FmuError {
    FmuError::Unsupported(what)
}

/// Make an instance of the FMU whose resources are in `resources` for the importer's
/// `token`, or log why not (as `call`) and return null.
pub(crate) fn instantiate(
    call: &str,
    name: &str,
    resources: Result<std::path::PathBuf, String>,
    token: Option<&str>,
    logger: Logger,
    debug: bool,
) -> *mut c_void {
    match resources.and_then(|dir| load_unit(&dir, token)) {
        Ok(unit) => {
            Box::into_raw(Box::new(Instance::new(unit, name, logger, debug))) as *mut c_void
        }
        Err(message) => {
            let line = format!("{call}: {message}");
            log_to(
                logger,
                &cstring(name),
                Status::Error,
                "logStatusError",
                &line,
            );
            std::ptr::null_mut()
        }
    }
}

/// Free an instance made by [`instantiate`].
///
/// # Safety
/// `c` is null or an instance of ours not yet freed.
pub(crate) unsafe fn free(c: *mut c_void) {
    if !c.is_null() {
        // SAFETY: the caller's contract
        guarded((), || drop(unsafe { Box::from_raw(c as *mut Instance) }));
    }
}

/// Get `nvr` Float64 values by reference (FMI 2 `GetReal`, FMI 3 `GetFloat64`).
///
/// # Safety
/// The arrays are null or hold their counts.
pub(crate) unsafe fn get_reals(
    u: &Unit,
    vr: *const u32,
    nvr: usize,
    values: *mut f64,
    n_values: usize,
) -> Result<Status, FmuError> {
    let (Some(vr), Some(out)) = (unsafe { slice(vr, nvr) }, unsafe {
        slice_mut(values, n_values)
    }) else {
        return Err(null_array());
    };
    u.get_many(vr, out).map(|_| Status::Ok)
}

/// Set `nvr` Float64 values by reference (FMI 2 `SetReal`, FMI 3 `SetFloat64`).
///
/// # Safety
/// The arrays are null or hold their counts.
pub(crate) unsafe fn set_reals(
    u: &mut Unit,
    vr: *const u32,
    nvr: usize,
    values: *const f64,
    n_values: usize,
) -> Result<Status, FmuError> {
    let (Some(vr), Some(values)) = (unsafe { slice(vr, nvr) }, unsafe {
        slice(values, n_values)
    }) else {
        return Err(null_array());
    };
    u.set_many(vr, values).map(|_| Status::Ok)
}

/// A get/set of a type the FMU has no variable of: fine for no reference, an error naming
/// the first one otherwise.
///
/// # Safety
/// `vr` is null or holds `nvr` references.
pub(crate) unsafe fn no_variables(vr: *const u32, nvr: usize) -> Result<Status, FmuError> {
    match nvr {
        0 => Ok(Status::Ok),
        _ => {
            let first = unsafe { slice(vr, 1) }.and_then(|v| v.first().copied());
            Err(FmuError::UnknownReference(first.unwrap_or(0)))
        }
    }
}

/// Entry points of a type the FMU has no variable of: `name(instance, vr, nvr, the rest)`.
macro_rules! no_variables_of {
    ($($name:ident($($arg:ident: $t:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: *mut c_void, vr: *const u32, nvr: usize, $($arg: $t),*) -> c_int {
            $(let _ = $arg;)*
            unsafe { with_unit(c, stringify!($name), |_| crate::no_variables(vr, nvr)) as c_int }
        }
    )*};
}
pub(crate) use no_variables_of;

/// Entry points the FMU has but does not support: the error status with a logged reason.
macro_rules! unsupported_calls {
    ($($name:ident($($arg:ident: $t:ty),*) $why:literal;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: *mut c_void, $($arg: $t),*) -> c_int {
            $(let _ = $arg;)*
            unsafe { with_unit(c, stringify!($name), |_| Err(crate::unsupported($why))) as c_int }
        }
    )*};
}
pub(crate) use unsupported_calls;
