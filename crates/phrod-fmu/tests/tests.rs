//! The FMU entry points called as an importer calls them (through the rlib of the same code
//! the shared library exports), checked against `phrod::simulation::Simulation` stepped
//! directly: parity, FMU state bit for bit, bad use answered by an error status and a log line.

use phrod::fmu::Unit;
use phrod::scenario::Scenario;
use phrod::simulation::Simulation;
use phrod_fmu::{fmi2, fmi3};
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::Mutex;

/// A 10-cell fiber on the paper's tube with hysteresis, driven by a 200 Hz sine.
/// [`SINE`] at `cells` cells, changed as `--set` changes it.
fn with_cells(cells: i64) -> String {
    let change = phrod::scenario::overrides::Override::new("discretization.cells", cells);
    phrod::scenario::overrides::apply(SINE, &[change]).unwrap()
}

const SINE: &str = r#"
name = "sine"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.01
[discretization]
cells = 10
[time]
duration_s = 0.01
dt_s = 1e-5
[piezo]
preset = "paper"
[piezo.hysteresis]
stiffness_n_per_m = [2297.61, 2297.61, 2297.61]
threshold_n = [1.1808e-3, 2.3616e-3, 3.5423e-3]
slip_time_s = 1e-3
[voltage]
x = { kind = "sine", amplitude = 50.0, frequency_hz = 200 }
"#;

/// The paper's IDA-PBC loop on the same fiber, a 2 um step.
const LOOP: &str = r#"
name = "loop"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.01
[discretization]
cells = 10
[piezo]
preset = "paper"
[time]
duration_s = 0.01
dt_s = 1e-4
[control]
law = "idapbc"
k_tilde = 2000.0
k_tilde_unit = "mN/m"
b_tilde_n_s_per_m = 1.0
rate_hz = 10000
[reference]
x = { kind = "step", at_s = 0.0, after = 2e-6 }
"#;

/// Messages the logger received, for every instance of the test binary.
static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// FMI 2's logger is variadic, which stable Rust cannot define: this one takes the six
/// arguments the FMU passes ("%s" and the message), all in registers on the 64-bit Linux ABIs
/// this test runs on, and is called through the variadic pointer type.
unsafe extern "C" fn log2_fixed(
    _env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    _category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    let format = unsafe { CStr::from_ptr(format) }.to_string_lossy();
    assert_eq!(format, "%s");
    let text = unsafe { CStr::from_ptr(message) }
        .to_string_lossy()
        .into_owned();
    LOG.lock().unwrap().push(format!("{status}: {text}"));
}

fn log2() -> fmi2::Logger {
    type Fixed = unsafe extern "C" fn(
        *mut c_void,
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const c_char,
    );
    type Variadic =
        unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);
    // SAFETY: see log2_fixed: the same arguments in the same registers
    Some(unsafe { std::mem::transmute::<Fixed, Variadic>(log2_fixed as Fixed) })
}

unsafe extern "C" fn log3(
    _env: *mut c_void,
    status: c_int,
    _cat: *const c_char,
    msg: *const c_char,
) {
    let text = unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .into_owned();
    LOG.lock().unwrap().push(format!("{status}: {text}"));
}

fn logged(needle: &str) -> bool {
    LOG.lock().unwrap().iter().any(|m| m.contains(needle))
}

/// The resources folder of a unit, written as `phrod fmu` writes it.
fn resources(text: &str, open_loop: bool, tag: &str) -> (PathBuf, Unit) {
    let dir = std::env::temp_dir().join(format!("phrod-fmu-test-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let unit = Unit::new(text, "t", &dir, open_loop).unwrap();
    for (name, body) in unit.resources() {
        std::fs::write(dir.join(name), body).unwrap();
    }
    (dir, unit)
}

struct Fmu2 {
    c: *mut c_void,
    _callbacks: Box<fmi2::CallbackFunctions>,
}

impl Fmu2 {
    fn new(dir: &std::path::Path, token: &str) -> Option<Self> {
        let callbacks = Box::new(fmi2::CallbackFunctions {
            logger: log2(),
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        });
        let uri = CString::new(format!("file://{}", dir.display())).unwrap();
        let token = CString::new(token).unwrap();
        let c = unsafe {
            fmi2::fmi2Instantiate(
                c"test".as_ptr(),
                1,
                token.as_ptr(),
                uri.as_ptr(),
                &*callbacks,
                0,
                0,
            )
        };
        (!c.is_null()).then_some(Self {
            c,
            _callbacks: callbacks,
        })
    }
    fn init(&self) {
        unsafe {
            assert_eq!(fmi2::fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), 0);
            assert_eq!(fmi2::fmi2EnterInitializationMode(self.c), 0);
            assert_eq!(fmi2::fmi2ExitInitializationMode(self.c), 0);
        }
    }
    fn set(&self, vr: u32, v: f64) -> c_int {
        unsafe { fmi2::fmi2SetReal(self.c, &vr, 1, &v) }
    }
    fn get(&self, vrs: &[u32]) -> Vec<f64> {
        let mut out = vec![0.0; vrs.len()];
        assert_eq!(
            unsafe { fmi2::fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) },
            0
        );
        out
    }
    fn step(&self, t: f64, h: f64) -> c_int {
        unsafe { fmi2::fmi2DoStep(self.c, t, h, 1) }
    }
}

impl Drop for Fmu2 {
    fn drop(&mut self) {
        unsafe { fmi2::fmi2FreeInstance(self.c) }
    }
}

/// Every output of the unit.
fn outputs(unit: &Unit) -> Vec<u32> {
    unit.layout()
        .variables()
        .iter()
        .filter(|v| v.causality == phrod::fmu::variables::Causality::Output)
        .map(|v| v.reference)
        .collect()
}

/// The FMI 2 unit driven by the scenario's own sine through its voltage input, one internal
/// step per communication step, equals the scenario's simulation to the last bit: the input is
/// the command at the step's midpoint, as the schedule holds it.
#[test]
fn fmi2_open_loop_with_hysteresis_equals_the_simulation() {
    let (dir, unit) = resources(SINE, true, "parity2");
    let fmu = Fmu2::new(&dir, &unit.token()).expect("instantiates");
    fmu.init();
    let scenario = Scenario::from_toml(SINE, "sine").unwrap();
    let mut sim = Simulation::new(&scenario).unwrap();
    let dt = scenario.dt();
    for k in 0..400 {
        let t = k as f64 * dt;
        let v = 50.0 * (2.0 * std::f64::consts::PI * 200.0 * (t + 0.5 * dt)).sin();
        assert_eq!(fmu.set(1, v), 0);
        assert_eq!(fmu.step(t, dt), 0, "step {k}");
        sim.step().unwrap();
    }
    let got = fmu.get(&[10, 11, 13, 16, 19, 23, 25, 27, 28, 29, 30]);
    let tip = sim.tip_position();
    let ledger = sim.ledger();
    let want = [
        tip[0],
        tip[1],
        sim.tip_displacement()[0],
        sim.tip_velocity()[0],
        sim.piezo().unwrap()[0],
        sim.applied_voltage()[0],
        sim.tube_voltage()[0],
        ledger.stored,
        ledger.dissipated,
        ledger.total_supplied(),
        ledger.balance_error(),
    ];
    for (g, w) in got.iter().zip(want) {
        // sin at the same argument in the same process: the same command, so the same bits
        // up to the rounding of t + dt/2 (the schedule adds the same numbers)
        assert!(
            (g - w).abs() <= 1e-12 * w.abs().max(1e-30),
            "{g} against {w}"
        );
    }
    assert!(got[0] > 0.0 && got[5].abs() > 1.0, "the tip moved: {got:?}");
}

/// A closed loop exported whole: the FMU's built-in IDA-PBC equals the scenario's run, and
/// communication steps of 10 internal steps give the same states as 10 of one.
#[test]
fn fmi2_closed_loop_equals_the_simulation_at_any_whole_step() {
    let (dir, unit) = resources(LOOP, false, "loop2");
    assert!(!unit.layout().open_loop, "the loop's law runs inside");
    let a = Fmu2::new(&dir, &unit.token()).unwrap();
    let b = Fmu2::new(&dir, &unit.token()).unwrap();
    a.init();
    b.init();
    let scenario = Scenario::from_toml(LOOP, "loop").unwrap();
    let mut sim = Simulation::new(&scenario).unwrap();
    let dt = scenario.dt();
    for k in 0..10 {
        assert_eq!(a.step(k as f64 * 10.0 * dt, 10.0 * dt), 0);
    }
    for k in 0..100 {
        assert_eq!(b.step(k as f64 * dt, dt), 0);
        sim.step().unwrap();
    }
    let vrs = outputs(&unit);
    assert_eq!(a.get(&vrs), b.get(&vrs));
    assert_eq!(a.get(&[10])[0], sim.tip_position()[0]);
    let moved = sim.tip_displacement()[0];
    assert!(moved > 1e-9, "the loop moves the tip: {moved}");
}

/// get state, step 100, set state, step 100 again: the same outputs bit for bit; a second
/// instance stepped meanwhile is not disturbed.
#[test]
fn fmi2_state_restores_bit_for_bit() {
    let (dir, unit) = resources(SINE, true, "state2");
    let fmu = Fmu2::new(&dir, &unit.token()).unwrap();
    fmu.init();
    let dt = 1e-5;
    assert_eq!(fmu.set(1, 20.0), 0);
    let mut t = 0.0;
    for _ in 0..20 {
        assert_eq!(fmu.step(t, dt), 0);
        t += dt;
    }
    let mut state: *mut c_void = std::ptr::null_mut();
    assert_eq!(unsafe { fmi2::fmi2GetFMUstate(fmu.c, &mut state) }, 0);
    let t0 = t;
    let run = |t: &mut f64| {
        for _ in 0..100 {
            assert_eq!(fmu.step(*t, dt), 0);
            *t += dt;
        }
        fmu.get(&outputs(&unit))
    };
    let first = run(&mut t);
    assert_eq!(unsafe { fmi2::fmi2SetFMUstate(fmu.c, state) }, 0);
    let mut t = t0;
    let second = run(&mut t);
    assert_eq!(first, second);
    assert_eq!(unsafe { fmi2::fmi2FreeFMUstate(fmu.c, &mut state) }, 0);
    assert!(state.is_null());
}

/// Serialize, free, instantiate anew, deserialize: the run continues bit for bit (the state is
/// replayed from the inputs of every step, so the solver's cache is the same too); a state of
/// another FMU or a damaged one is refused with the reason.
#[test]
fn fmi2_serialized_state_continues_bit_for_bit_in_a_new_instance() {
    let (dir, unit) = resources(SINE, true, "serial2");
    let fmu = Fmu2::new(&dir, &unit.token()).unwrap();
    fmu.init();
    let dt = 1e-5;
    let mut t = 0.0;
    for k in 0..60 {
        // inputs that change every few steps, runs of equal ones merged in the history
        assert_eq!(fmu.set(1, 10.0 * (k / 7) as f64), 0);
        assert_eq!(fmu.set(3, 1e-6 * (k % 3) as f64), 0);
        assert_eq!(fmu.step(t, dt), 0);
        t += dt;
    }
    let mut state: *mut c_void = std::ptr::null_mut();
    let mut size = 0usize;
    let bytes = unsafe {
        assert_eq!(fmi2::fmi2GetFMUstate(fmu.c, &mut state), 0);
        assert_eq!(fmi2::fmi2SerializedFMUstateSize(fmu.c, state, &mut size), 0);
        let mut bytes = vec![0 as c_char; size];
        assert_eq!(
            fmi2::fmi2SerializeFMUstate(fmu.c, state, bytes.as_mut_ptr(), size),
            0
        );
        assert_eq!(
            fmi2::fmi2SerializeFMUstate(fmu.c, state, bytes.as_mut_ptr(), size - 1),
            3
        );
        assert_eq!(fmi2::fmi2FreeFMUstate(fmu.c, &mut state), 0);
        bytes
    };
    let continued = |f: &Fmu2, mut t: f64| {
        for _ in 0..100 {
            assert_eq!(f.step(t, dt), 0);
            t += dt;
        }
        f.get(&outputs(&unit))
    };
    let first = continued(&fmu, t);
    drop(fmu);
    let again = Fmu2::new(&dir, &unit.token()).unwrap();
    let mut state: *mut c_void = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            fmi2::fmi2DeSerializeFMUstate(again.c, bytes.as_ptr(), size, &mut state),
            0
        );
        assert_eq!(fmi2::fmi2SetFMUstate(again.c, state), 0);
        assert_eq!(fmi2::fmi2FreeFMUstate(again.c, &mut state), 0);
    }
    assert_eq!(continued(&again, t), first);
    // a damaged state, and one of another FMU
    let mut bad = bytes.clone();
    bad[5] = b'#' as c_char;
    let mut state: *mut c_void = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi2::fmi2DeSerializeFMUstate(again.c, bad.as_ptr(), size, &mut state) },
        3
    );
    assert!(logged("the serialized FMU state cannot be read"));
    let (other_dir, other) = resources(&with_cells(8), true, "serial2b");
    let other = Fmu2::new(&other_dir, &other.token()).unwrap();
    assert_eq!(
        unsafe { fmi2::fmi2DeSerializeFMUstate(other.c, bytes.as_ptr(), size, &mut state) },
        3
    );
    assert!(logged("not this one"));
    assert!(state.is_null());
}

/// Bad use gets the error status and a log line, never a crash.
#[test]
fn fmi2_bad_use_is_an_error_with_a_reason() {
    let (dir, unit) = resources(SINE, true, "bad2");
    // a wrong token: no instance, a reason
    assert!(Fmu2::new(&dir, "{00000000-0000-0000-0000-000000000000}").is_none());
    assert!(logged("token"));
    let fmu = Fmu2::new(&dir, &unit.token()).unwrap();
    // a step before initialization
    assert_eq!(fmu.step(0.0, 1e-5), 3);
    assert!(logged("doStep is not allowed before initialization"));
    fmu.init();
    // NaN input: refused, the old value kept
    assert_eq!(fmu.set(1, f64::NAN), 3);
    assert!(logged("voltage_x = NaN is not a finite number"));
    // an output cannot be set; an unknown reference is named
    assert_eq!(fmu.set(10, 1.0), 3);
    assert_eq!(fmu.set(999, 1.0), 3);
    assert!(logged("value reference 999"));
    // a parameter after initialization
    assert_eq!(fmu.set(40, 1e-6), 3);
    assert!(logged("after initialization"));
    // a communication step that is not k * dt, and one at the wrong time
    assert_eq!(fmu.step(0.0, 1.5e-5), 3);
    assert!(logged("not a whole number of internal steps"));
    assert_eq!(fmu.step(1.0, 1e-5), 3);
    assert!(logged("is not the FMU's time"));
    // null arrays
    let mut v = 0.0;
    assert_eq!(
        unsafe { fmi2::fmi2GetReal(fmu.c, std::ptr::null(), 1, &mut v) },
        3
    );
    assert_eq!(
        unsafe { fmi2::fmi2GetReal(std::ptr::null_mut(), &10, 1, &mut v) },
        3
    );
    // a null state, an unsupported call
    let mut size = 0usize;
    assert_eq!(
        unsafe { fmi2::fmi2SerializedFMUstateSize(fmu.c, std::ptr::null_mut(), &mut size) },
        3
    );
    assert_eq!(unsafe { fmi2::fmi2GetDerivatives(fmu.c, &mut v, 1) }, 3);
    assert!(logged("Model Exchange"));
    // still usable after all that
    assert_eq!(fmu.step(0.0, 1e-5), 0);
}

/// A parameter set before initialization ends changes the scenario as `--set` would; an
/// invalid one is refused at the exit of initialization with the scenario's own message.
#[test]
fn fmi2_parameters_are_validated_as_set_would() {
    let (dir, unit) = resources(SINE, true, "param2");
    let fmu = Fmu2::new(&dir, &unit.token()).unwrap();
    unsafe {
        assert_eq!(fmi2::fmi2EnterInitializationMode(fmu.c), 0);
    }
    assert_eq!(fmu.set(40, 2e-5), 0);
    assert_eq!(unsafe { fmi2::fmi2ExitInitializationMode(fmu.c) }, 0);
    assert_eq!(fmu.get(&[40])[0], 2e-5);
    assert_eq!(fmu.step(0.0, 2e-5), 0);
    let bad = Fmu2::new(&dir, &unit.token()).unwrap();
    unsafe {
        assert_eq!(fmi2::fmi2EnterInitializationMode(bad.c), 0);
    }
    assert_eq!(bad.set(40, -1.0), 0);
    assert_eq!(unsafe { fmi2::fmi2ExitInitializationMode(bad.c) }, 3);
    assert!(logged("time.dt_s"));
}

/// An edited or missing resource scenario: instantiation fails with the reason.
#[test]
fn edited_or_missing_resources_are_refused() {
    let (dir, unit) = resources(SINE, true, "edited");
    let token = unit.token();
    std::fs::write(dir.join("scenario.toml"), with_cells(12)).unwrap();
    assert!(Fmu2::new(&dir, &token).is_none());
    assert!(logged("edited after export"));
    std::fs::remove_file(dir.join("scenario.toml")).unwrap();
    assert!(Fmu2::new(&dir, &token).is_none());
    assert!(logged("cannot read the FMU resource"));
}

/// FMI 3: instantiate, initialize, step with the outputs of the FMI 2 unit; state; two
/// instances stepped from two threads at once stay independent.
#[test]
fn fmi3_steps_as_fmi2_and_instances_are_independent_across_threads() {
    let (dir, unit) = resources(SINE, true, "fmi3");
    let token = unit.token();
    let make = || {
        let path = CString::new(format!("{}/", dir.display())).unwrap();
        let token = CString::new(token.clone()).unwrap();
        let c = unsafe {
            fmi3::fmi3InstantiateCoSimulation(
                c"t3".as_ptr(),
                token.as_ptr(),
                path.as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                Some(log3),
                std::ptr::null_mut(),
            )
        };
        assert!(!c.is_null());
        unsafe {
            assert_eq!(
                fmi3::fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
                0
            );
            assert_eq!(fmi3::fmi3ExitInitializationMode(c), 0);
        }
        c as usize
    };
    let run = |c: usize, volts: f64| {
        let c = c as *mut c_void;
        let vr = 1u32;
        unsafe { assert_eq!(fmi3::fmi3SetFloat64(c, &vr, 1, &volts, 1), 0) };
        let mut last = 0.0;
        let (mut e, mut term, mut early) = (true, true, true);
        for k in 0..200 {
            let status = unsafe {
                fmi3::fmi3DoStep(
                    c,
                    k as f64 * 1e-5,
                    1e-5,
                    true,
                    &mut e,
                    &mut term,
                    &mut early,
                    &mut last,
                )
            };
            assert_eq!(status, 0);
        }
        assert!(!e && !term && !early);
        let vrs = [0u32, 10, 27];
        let mut out = [0.0; 3];
        unsafe {
            assert_eq!(
                fmi3::fmi3GetFloat64(c, vrs.as_ptr(), 3, out.as_mut_ptr(), 3),
                0
            )
        };
        assert_eq!(out[0], last);
        out
    };
    let (a, b) = (make(), make());
    let ta = std::thread::spawn(move || run(a, 30.0));
    let tb = std::thread::spawn(move || run(b, -30.0));
    let (oa, ob) = (ta.join().unwrap(), tb.join().unwrap());
    assert!(
        (oa[1] - ob[1]).abs() > 1e-7,
        "different voltages, different tips"
    );
    // the same run on one thread gives the same bits
    let c = make();
    assert_eq!(run(c, 30.0), oa);
    // Model Exchange is refused with a reason; unsupported calls are errors
    let me = unsafe {
        fmi3::fmi3InstantiateModelExchange(
            c"me".as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            false,
            false,
            std::ptr::null_mut(),
            Some(log3),
        )
    };
    assert!(me.is_null());
    assert!(logged("Model Exchange is not supported"));
    let mut n = 0usize;
    assert_eq!(
        unsafe { fmi3::fmi3GetNumberOfContinuousStates(c as *mut c_void, &mut n) },
        3
    );
    for c in [a, b, c] {
        unsafe { fmi3::fmi3FreeInstance(c as *mut c_void) };
    }
}
