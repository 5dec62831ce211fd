//! The FMU binary loaded with dlopen (libloading) and the FMI 2.0 functions
//! a driver without the test harness needs, resolved by their C names: one
//! loader for the C-ABI benchmark (`benches/c_abi.rs`) and the platform
//! scenario (`examples/platform_scenario.rs`).
#![allow(dead_code)]

use libloading::Library;
use quartercar::md::{self, IntegerVar};
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::Path;

/// fmi2Component.
pub type C = *mut c_void;
/// fmi2Status.
pub type S = c_int;
/// fmi2String.
pub type Str = *const c_char;

pub const OK: S = 0;
pub const MODEL_EXCHANGE: c_int = 0;
pub const CO_SIMULATION: c_int = 1;

/// The logger, non-variadic: the FMU always calls it as
/// `logger(env, name, status, category, "%s", text)`, and on x86-64 (System V
/// and Windows) and aarch64 Linux a non-variadic callee receives that sixth
/// argument where a variadic call puts it (see tests/common/mod.rs). With
/// loggingOn = false only warnings and errors arrive; print them.
unsafe extern "C" fn logger(_env: *mut c_void, _name: Str, status: S, _category: Str, _format: Str, text: Str) {
    if !text.is_null() {
        // SAFETY: the FMU passes a NUL-terminated message.
        eprintln!("FMU log (status {status}): {}", unsafe { CStr::from_ptr(text) }.to_string_lossy());
    }
}

type LoggerFn = unsafe extern "C" fn(*mut c_void, Str, S, Str, Str, Str);

/// fmi2CallbackFunctions.
#[repr(C)]
pub struct Callbacks {
    logger: Option<LoggerFn>,
    allocate_memory: *const c_void,
    free_memory: *const c_void,
    step_finished: *const c_void,
    component_environment: *mut c_void,
}

/// The FMI 2.0 functions, resolved by their C names.
pub struct Api {
    _lib: Library,
    pub get_types_platform: unsafe extern "C" fn() -> Str,
    pub instantiate: unsafe extern "C" fn(Str, c_int, Str, Str, *const Callbacks, c_int, c_int) -> C,
    pub free_instance: unsafe extern "C" fn(C),
    pub setup_experiment: unsafe extern "C" fn(C, c_int, f64, f64, c_int, f64) -> S,
    pub enter_initialization_mode: unsafe extern "C" fn(C) -> S,
    pub exit_initialization_mode: unsafe extern "C" fn(C) -> S,
    pub enter_continuous_time_mode: unsafe extern "C" fn(C) -> S,
    pub set_real: unsafe extern "C" fn(C, *const u32, usize, *const f64) -> S,
    pub get_real: unsafe extern "C" fn(C, *const u32, usize, *mut f64) -> S,
    pub get_boolean: unsafe extern "C" fn(C, *const u32, usize, *mut c_int) -> S,
    pub set_integer: unsafe extern "C" fn(C, *const u32, usize, *const c_int) -> S,
    pub set_boolean: unsafe extern "C" fn(C, *const u32, usize, *const c_int) -> S,
    pub set_real_input_derivatives: unsafe extern "C" fn(C, *const u32, usize, *const c_int, *const f64) -> S,
    pub do_step: unsafe extern "C" fn(C, f64, f64, c_int) -> S,
    pub set_time: unsafe extern "C" fn(C, f64) -> S,
    pub set_continuous_states: unsafe extern "C" fn(C, *const f64, usize) -> S,
    pub get_derivatives: unsafe extern "C" fn(C, *mut f64, usize) -> S,
    pub get_event_indicators: unsafe extern "C" fn(C, *mut f64, usize) -> S,
}

impl Api {
    /// Load the library at `path`; a missing library or function is a panic (of the driver).
    pub fn load(path: &Path) -> Self {
        // SAFETY: loading runs the library's initialisers; the FMU defines none of its own.
        let lib = unsafe { Library::new(path) }.unwrap_or_else(|e| panic!("cannot load {}: {e}", path.display()));
        macro_rules! sym {
            ($name:literal) => {
                // SAFETY: the field's type is the FMI 2.0 prototype of this function.
                *unsafe { lib.get($name) }.unwrap_or_else(|e| panic!("{}: {e}", $name))
            };
        }
        Self {
            get_types_platform: sym!("fmi2GetTypesPlatform"),
            instantiate: sym!("fmi2Instantiate"),
            free_instance: sym!("fmi2FreeInstance"),
            setup_experiment: sym!("fmi2SetupExperiment"),
            enter_initialization_mode: sym!("fmi2EnterInitializationMode"),
            exit_initialization_mode: sym!("fmi2ExitInitializationMode"),
            enter_continuous_time_mode: sym!("fmi2EnterContinuousTimeMode"),
            set_real: sym!("fmi2SetReal"),
            get_real: sym!("fmi2GetReal"),
            get_boolean: sym!("fmi2GetBoolean"),
            set_integer: sym!("fmi2SetInteger"),
            set_boolean: sym!("fmi2SetBoolean"),
            set_real_input_derivatives: sym!("fmi2SetRealInputDerivatives"),
            do_step: sym!("fmi2DoStep"),
            set_time: sym!("fmi2SetTime"),
            set_continuous_states: sym!("fmi2SetContinuousStates"),
            get_derivatives: sym!("fmi2GetDerivatives"),
            get_event_indicators: sym!("fmi2GetEventIndicators"),
            _lib: lib,
        }
    }
}

/// One initialized instance (CS: StepComplete at t = 0; ME: continuous-time
/// mode), freed on drop.
pub struct Instance<'a> {
    pub api: &'a Api,
    pub c: C,
    _callbacks: Box<Callbacks>,
}

impl<'a> Instance<'a> {
    /// Instantiated as `name` (loggingOn = false) with the integer
    /// parameters set, then initialized.
    pub fn new(api: &'a Api, fmu_type: c_int, name: &CStr, integers: &[(IntegerVar, c_int)]) -> Self {
        Self::with_start(api, fmu_type, name, integers, &[])
    }

    /// [`Self::new`], with Boolean parameters (value references) set to true too.
    pub fn with_start(
        api: &'a Api,
        fmu_type: c_int,
        name: &CStr,
        integers: &[(IntegerVar, c_int)],
        booleans: &[u32],
    ) -> Self {
        let callbacks = Box::new(Callbacks {
            logger: Some(logger),
            allocate_memory: std::ptr::null(),
            free_memory: std::ptr::null(),
            step_finished: std::ptr::null(),
            component_environment: std::ptr::null_mut(),
        });
        let guid = CString::new(md::GUID).expect("GUID without NUL");
        // SAFETY: valid strings and callbacks for the duration of the call.
        let c = unsafe { (api.instantiate)(name.as_ptr(), fmu_type, guid.as_ptr(), c"".as_ptr(), &*callbacks, 0, 0) };
        assert!(!c.is_null(), "fmi2Instantiate returned NULL");
        // SAFETY: live instance; one-element arrays.
        unsafe {
            for (var, value) in integers {
                assert_eq!((api.set_integer)(c, &var.vr(), 1, value), OK, "set {}", var.name());
            }
            for vr in booleans {
                assert_eq!((api.set_boolean)(c, vr, 1, &1), OK, "set Boolean {vr}");
            }
            assert_eq!((api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!((api.enter_initialization_mode)(c), OK);
            assert_eq!((api.exit_initialization_mode)(c), OK);
            if fmu_type == MODEL_EXCHANGE {
                assert_eq!((api.enter_continuous_time_mode)(c), OK);
            }
        }
        Self { api, c, _callbacks: callbacks }
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: created by fmi2Instantiate, freed once.
        unsafe { (self.api.free_instance)(self.c) }
    }
}
