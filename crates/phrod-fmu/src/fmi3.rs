//! FMI 3.0 Co-Simulation: the functions of `fmi3FunctionTypes.h`. Model Exchange and
//! Scheduled Execution, clocks, event mode and the typed variables the FMU has none of exist
//! (importers look them up) and return fmi3Error with a logged reason.
#![allow(non_snake_case)]
#![allow(clippy::missing_safety_doc, clippy::not_unsafe_ptr_arg_deref)]

use crate::state;
use crate::{
    get_reals, guarded, instantiate, log_to, no_variables_of, set_reals, text, unsupported_calls,
    with_unit, Instance, Logger as Log, Status,
};
use phrod::fmu::FmuError;
use std::ffi::{c_char, c_int, c_void};

/// `fmi3LogMessageCallback`.
pub type Logger = Option<unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char)>;

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: *mut c_void,
    logging_on: bool,
    _n: usize,
    _categories: *const *const c_char,
) -> c_int {
    if c.is_null() {
        return Status::Error as c_int;
    }
    // SAFETY: a live instance of ours (FMI's contract)
    unsafe { &*(c as *const Instance) }.set_debug(logging_on);
    Status::Ok as c_int
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const u32,
    _n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: Logger,
    _intermediate_update: *mut c_void,
) -> *mut c_void {
    guarded(std::ptr::null_mut(), || {
        // SAFETY: FMI's contract: null or valid strings
        let (name, token, path) = unsafe {
            (
                text(instance_name),
                text(instantiation_token),
                text(resource_path),
            )
        };
        let logger = Log::Three(log_message, instance_environment);
        let name = name.unwrap_or("phrod");
        let resources = match (event_mode_used, path) {
            (false, Some(path)) => Ok(std::path::PathBuf::from(path)),
            (false, None) => Err("no resourcePath given".to_string()),
            (true, _) => Err("event mode is not supported (hasEventMode is false)".to_string()),
        };
        instantiate(
            "fmi3InstantiateCoSimulation",
            name,
            resources,
            token,
            logger,
            logging_on,
        )
    })
}

/// Instantiation for an interface the FMU does not provide: a logged reason, no instance.
fn not_provided(
    name: *const c_char,
    env: *mut c_void,
    log: Logger,
    interface: &str,
) -> *mut c_void {
    guarded(std::ptr::null_mut(), || {
        // SAFETY: FMI's contract: null or a valid string
        let name = unsafe { text(name) }.unwrap_or("phrod");
        log_to(
            Log::Three(log, env),
            &crate::cstring(name),
            Status::Error,
            "logStatusError",
            &format!("this FMU is for Co-Simulation only ({interface} is not supported)"),
        );
        std::ptr::null_mut()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    instance_environment: *mut c_void,
    log_message: Logger,
) -> *mut c_void {
    not_provided(
        instance_name,
        instance_environment,
        log_message,
        "Model Exchange",
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    instance_environment: *mut c_void,
    log_message: Logger,
    _clock_update: *mut c_void,
    _lock_preemption: *mut c_void,
    _unlock_preemption: *mut c_void,
) -> *mut c_void {
    not_provided(
        instance_name,
        instance_environment,
        log_message,
        "Scheduled Execution",
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(c: *mut c_void) {
    unsafe { crate::free(c) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> c_int {
    unsafe {
        with_unit(c, "fmi3EnterInitializationMode", |u| {
            if start_time != 0.0 {
                return Err(FmuError::TimeMismatch {
                    t: start_time,
                    now: u.simulation().time(),
                });
            }
            u.enter_initialization().map(|_| Status::Ok)
        }) as c_int
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: *mut c_void) -> c_int {
    unsafe {
        with_unit(c, "fmi3ExitInitializationMode", |u| {
            u.exit_initialization().map(|_| Status::Ok)
        }) as c_int
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(c: *mut c_void) -> c_int {
    unsafe { with_unit(c, "fmi3Terminate", |u| u.terminate().map(|_| Status::Ok)) as c_int }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(c: *mut c_void) -> c_int {
    unsafe { with_unit(c, "fmi3Reset", |u| u.reset().map(|_| Status::Ok)) as c_int }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut f64,
    n_values: usize,
) -> c_int {
    unsafe {
        with_unit(c, "fmi3GetFloat64", |u| {
            get_reals(u, vr, nvr, values, n_values)
        }) as c_int
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const f64,
    n_values: usize,
) -> c_int {
    unsafe {
        with_unit(c, "fmi3SetFloat64", |u| {
            set_reals(u, vr, nvr, values, n_values)
        }) as c_int
    }
}

no_variables_of! {
    fmi3GetFloat32(v: *mut f32, n: usize);
    fmi3GetInt8(v: *mut i8, n: usize);
    fmi3GetUInt8(v: *mut u8, n: usize);
    fmi3GetInt16(v: *mut i16, n: usize);
    fmi3GetUInt16(v: *mut u16, n: usize);
    fmi3GetInt32(v: *mut i32, n: usize);
    fmi3GetUInt32(v: *mut u32, n: usize);
    fmi3GetInt64(v: *mut i64, n: usize);
    fmi3GetUInt64(v: *mut u64, n: usize);
    fmi3GetBoolean(v: *mut bool, n: usize);
    fmi3GetString(v: *mut *const c_char, n: usize);
    fmi3GetBinary(sizes: *mut usize, v: *mut *const u8, n: usize);
    fmi3GetClock(v: *mut bool);
    fmi3SetFloat32(v: *const f32, n: usize);
    fmi3SetInt8(v: *const i8, n: usize);
    fmi3SetUInt8(v: *const u8, n: usize);
    fmi3SetInt16(v: *const i16, n: usize);
    fmi3SetUInt16(v: *const u16, n: usize);
    fmi3SetInt32(v: *const i32, n: usize);
    fmi3SetUInt32(v: *const u32, n: usize);
    fmi3SetInt64(v: *const i64, n: usize);
    fmi3SetUInt64(v: *const u64, n: usize);
    fmi3SetBoolean(v: *const bool, n: usize);
    fmi3SetString(v: *const *const c_char, n: usize);
    fmi3SetBinary(sizes: *const usize, v: *const *const u8, n: usize);
    fmi3SetClock(v: *const bool);
    fmi3GetIntervalDecimal(v: *mut f64, q: *mut c_int);
    fmi3GetIntervalFraction(counters: *mut u64, resolutions: *mut u64, q: *mut c_int);
    fmi3GetShiftDecimal(v: *mut f64);
    fmi3GetShiftFraction(counters: *mut u64, resolutions: *mut u64);
    fmi3SetIntervalDecimal(v: *const f64);
    fmi3SetIntervalFraction(counters: *const u64, resolutions: *const u64);
    fmi3SetShiftDecimal(v: *const f64);
    fmi3SetShiftFraction(counters: *const u64, resolutions: *const u64);
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(c: *mut c_void) -> c_int {
    // without event mode the unit is in step mode once initialization ends
    unsafe {
        with_unit(c, "fmi3EnterStepMode", |_| {
            Err(crate::unsupported(
                "fmi3EnterStepMode (there is no event mode: step mode follows initialization)",
            ))
        }) as c_int
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    c: *mut c_void,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> c_int {
    unsafe {
        with_unit(c, "fmi3DoStep", |u| {
            let result = u.step(current_communication_point, communication_step_size);
            for flag in [event_handling_needed, terminate_simulation, early_return] {
                if let Some(f) = flag.as_mut() {
                    *f = false;
                }
            }
            if let Some(t) = last_successful_time.as_mut() {
                *t = u.simulation().time();
            }
            result.map(|_| Status::Ok)
        }) as c_int
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(c: *mut c_void, state: *mut *mut c_void) -> c_int {
    unsafe { with_unit(c, "fmi3GetFMUState", |u| state::get(u, state)) as c_int }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(c: *mut c_void, state: *mut c_void) -> c_int {
    unsafe { with_unit(c, "fmi3SetFMUState", |u| state::set(u, state)) as c_int }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(c: *mut c_void, state: *mut *mut c_void) -> c_int {
    unsafe { with_unit(c, "fmi3FreeFMUState", |_| state::free(state)) as c_int }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    c: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> c_int {
    unsafe {
        with_unit(c, "fmi3SerializedFMUStateSize", |u| {
            state::size(u, state, size)
        }) as c_int
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    c: *mut c_void,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> c_int {
    unsafe {
        with_unit(c, "fmi3SerializeFMUState", |u| {
            state::serialize(u, state, bytes, size)
        }) as c_int
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    c: *mut c_void,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> c_int {
    unsafe {
        with_unit(c, "fmi3DeserializeFMUState", |u| {
            state::deserialize(u, bytes, size, state)
        }) as c_int
    }
}

unsupported_calls! {
    fmi3EnterEventMode() "event mode (hasEventMode is false)";
    fmi3GetNumberOfVariableDependencies(vr: u32, n: *mut usize) "variable dependencies";
    fmi3GetVariableDependencies(vr: u32, ei: *mut usize, ind: *mut u32, eii: *mut usize, kinds: *mut c_int, n: usize) "variable dependencies";
    fmi3GetDirectionalDerivative(u: *const u32, nu: usize, k: *const u32, nk: usize, seed: *const f64, ns: usize, sens: *mut f64, nsens: usize) "directional derivatives";
    fmi3GetAdjointDerivative(u: *const u32, nu: usize, k: *const u32, nk: usize, seed: *const f64, ns: usize, sens: *mut f64, nsens: usize) "adjoint derivatives";
    fmi3EnterConfigurationMode() "configuration mode (no structural parameters)";
    fmi3ExitConfigurationMode() "configuration mode (no structural parameters)";
    fmi3EvaluateDiscreteStates() "discrete states (event mode)";
    fmi3UpdateDiscreteStates(a: *mut bool, b: *mut bool, d: *mut bool, e: *mut bool, f: *mut bool, t: *mut f64) "discrete states (event mode)";
    fmi3EnterContinuousTimeMode() "Model Exchange";
    fmi3CompletedIntegratorStep(no_prior: bool, enter: *mut bool, terminate: *mut bool) "Model Exchange";
    fmi3SetTime(time: f64) "Model Exchange";
    fmi3SetContinuousStates(x: *const f64, n: usize) "Model Exchange";
    fmi3GetContinuousStateDerivatives(dx: *mut f64, n: usize) "Model Exchange";
    fmi3GetEventIndicators(z: *mut f64, n: usize) "Model Exchange";
    fmi3GetContinuousStates(x: *mut f64, n: usize) "Model Exchange";
    fmi3GetNominalsOfContinuousStates(x: *mut f64, n: usize) "Model Exchange";
    fmi3GetNumberOfEventIndicators(n: *mut usize) "Model Exchange";
    fmi3GetNumberOfContinuousStates(n: *mut usize) "Model Exchange";
    fmi3GetOutputDerivatives(vr: *const u32, nvr: usize, orders: *const i32, v: *mut f64, n: usize) "output derivatives";
    fmi3ActivateModelPartition(clock: u32, t: f64) "Scheduled Execution";
}
