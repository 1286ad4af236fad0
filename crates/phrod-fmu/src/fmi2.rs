//! FMI 2.0 Co-Simulation: the functions of `fmi2Functions.h`, in its order. Model Exchange
//! entry points exist (importers look them up) and return fmi2Error with a logged reason.
#![allow(non_snake_case)]
// the FMI signatures: raw pointers checked for null before use, and every function `unsafe`
// to call by its C contract
#![allow(clippy::missing_safety_doc, clippy::not_unsafe_ptr_arg_deref)]

use crate::state;
use crate::{
    get_reals, guarded, instantiate, no_variables_of, resource_dir, set_reals, text, unsupported,
    unsupported_calls, with_unit, Instance, Logger as Log, Status,
};
use phrod::fmu::FmuError;
use std::ffi::{c_char, c_int, c_void};

/// `fmi2CallbackLogger`: printf-like.
pub type Logger = Option<
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...),
>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    /// The logger.
    pub logger: Logger,
    /// Memory allocation (not used: the FMU allocates its own).
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// Memory release (not used).
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// Asynchronous step end (not used: steps are synchronous).
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    /// The importer's environment, passed back to the logger.
    pub component_environment: *mut c_void,
}

const CO_SIMULATION: c_int = 1;

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> c_int {
    if c.is_null() {
        return Status::Error as c_int;
    }
    // SAFETY: a live instance of ours (FMI's contract)
    unsafe { &*(c as *const Instance) }.set_debug(logging_on != 0);
    Status::Ok as c_int
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    guarded(std::ptr::null_mut(), || {
        // SAFETY: FMI's contract: null or valid strings and callback struct
        let (name, guid, location) =
            unsafe { (text(instance_name), text(guid), text(resource_location)) };
        let logger = match unsafe { functions.as_ref() } {
            Some(f) => Log::Two(f.logger, f.component_environment),
            None => Log::Silent,
        };
        let name = name.unwrap_or("phrod");
        let resources = match (fmu_type, location) {
            (CO_SIMULATION, Some(location)) => Ok(resource_dir(location)),
            (CO_SIMULATION, None) => Err("no fmuResourceLocation given".to_string()),
            _ => Err(
                "this FMU is for Co-Simulation only (Model Exchange is not supported)".to_string(),
            ),
        };
        instantiate(
            "fmi2Instantiate",
            name,
            resources,
            guid,
            logger,
            logging_on != 0,
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    unsafe { crate::free(c) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: c_int,
    _stop_time: f64,
) -> c_int {
    unsafe {
        with_unit(c, "fmi2SetupExperiment", |u| {
            if start_time != 0.0 {
                return Err(FmuError::TimeMismatch {
                    t: start_time,
                    now: u.simulation().time(),
                });
            }
            Ok(Status::Ok)
        }) as c_int
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> c_int {
    unsafe {
        with_unit(c, "fmi2EnterInitializationMode", |u| {
            u.enter_initialization().map(|_| Status::Ok)
        }) as c_int
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> c_int {
    unsafe {
        with_unit(c, "fmi2ExitInitializationMode", |u| {
            u.exit_initialization().map(|_| Status::Ok)
        }) as c_int
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> c_int {
    unsafe { with_unit(c, "fmi2Terminate", |u| u.terminate().map(|_| Status::Ok)) as c_int }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> c_int {
    unsafe { with_unit(c, "fmi2Reset", |u| u.reset().map(|_| Status::Ok)) as c_int }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    value: *mut f64,
) -> c_int {
    unsafe { with_unit(c, "fmi2GetReal", |u| get_reals(u, vr, nvr, value, nvr)) as c_int }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    value: *const f64,
) -> c_int {
    unsafe { with_unit(c, "fmi2SetReal", |u| set_reals(u, vr, nvr, value, nvr)) as c_int }
}

no_variables_of! {
    fmi2GetInteger(value: *mut c_int);
    fmi2GetBoolean(value: *mut c_int);
    fmi2GetString(value: *mut *const c_char);
    fmi2SetInteger(value: *const c_int);
    fmi2SetBoolean(value: *const c_int);
    fmi2SetString(value: *const *const c_char);
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: *mut c_void,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: c_int,
) -> c_int {
    unsafe {
        with_unit(c, "fmi2DoStep", |u| {
            u.step(current_communication_point, communication_step_size)
                .map(|_| Status::Ok)
        }) as c_int
    }
}

const LAST_SUCCESSFUL_TIME: c_int = 2;

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> c_int {
    unsafe {
        with_unit(c, "fmi2GetRealStatus", |u| match (kind, value.as_mut()) {
            (LAST_SUCCESSFUL_TIME, Some(v)) => {
                *v = u.simulation().time();
                Ok(Status::Ok)
            }
            _ => Err(unsupported(
                "fmi2GetRealStatus of a kind other than fmi2LastSuccessfulTime",
            )),
        }) as c_int
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> c_int {
    unsafe { with_unit(c, "fmi2GetFMUstate", |u| state::get(u, state)) as c_int }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> c_int {
    unsafe { with_unit(c, "fmi2SetFMUstate", |u| state::set(u, state)) as c_int }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> c_int {
    unsafe { with_unit(c, "fmi2FreeFMUstate", |_| state::free(state)) as c_int }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> c_int {
    unsafe {
        with_unit(c, "fmi2SerializedFMUstateSize", |u| {
            state::size(u, state, size)
        }) as c_int
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    state: *mut c_void,
    bytes: *mut c_char,
    size: usize,
) -> c_int {
    unsafe {
        with_unit(c, "fmi2SerializeFMUstate", |u| {
            state::serialize(u, state, bytes as *mut u8, size)
        }) as c_int
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    bytes: *const c_char,
    size: usize,
    state: *mut *mut c_void,
) -> c_int {
    unsafe {
        with_unit(c, "fmi2DeSerializeFMUstate", |u| {
            state::deserialize(u, bytes as *const u8, size, state)
        }) as c_int
    }
}

unsupported_calls! {
    fmi2GetDirectionalDerivative(u: *const u32, nu: usize, z: *const u32, nz: usize, dz: *const f64, du: *mut f64) "directional derivatives";
    fmi2SetRealInputDerivatives(vr: *const u32, nvr: usize, order: *const c_int, value: *const f64) "input derivatives (canInterpolateInputs is false)";
    fmi2GetRealOutputDerivatives(vr: *const u32, nvr: usize, order: *const c_int, value: *mut f64) "output derivatives (maxOutputDerivativeOrder is 0)";
    fmi2CancelStep() "cancelling a step (steps are synchronous)";
    fmi2GetStatus(kind: c_int, value: *mut c_int) "fmi2GetStatus (steps are synchronous)";
    fmi2GetIntegerStatus(kind: c_int, value: *mut c_int) "fmi2GetIntegerStatus";
    fmi2GetBooleanStatus(kind: c_int, value: *mut c_int) "fmi2GetBooleanStatus (steps are synchronous)";
    fmi2GetStringStatus(kind: c_int, value: *mut *const c_char) "fmi2GetStringStatus (steps are synchronous)";
    fmi2EnterEventMode() "Model Exchange";
    fmi2NewDiscreteStates(info: *mut c_void) "Model Exchange";
    fmi2EnterContinuousTimeMode() "Model Exchange";
    fmi2CompletedIntegratorStep(no_prior: c_int, enter: *mut c_int, terminate: *mut c_int) "Model Exchange";
    fmi2SetTime(time: f64) "Model Exchange";
    fmi2SetContinuousStates(x: *const f64, nx: usize) "Model Exchange";
    fmi2GetDerivatives(dx: *mut f64, nx: usize) "Model Exchange";
    fmi2GetEventIndicators(z: *mut f64, nz: usize) "Model Exchange";
    fmi2GetContinuousStates(x: *mut f64, nx: usize) "Model Exchange";
    fmi2GetNominalsOfContinuousStates(x: *mut f64, nx: usize) "Model Exchange";
}
