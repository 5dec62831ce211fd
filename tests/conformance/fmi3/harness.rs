//! The FMI 3.0 view of an FMU binary of the workspace: the same library the
//! FMI 2.0 suite loads (one binary serves both versions), its FMI 3.0
//! functions resolved by name, and instances with a capturing logger.
//!
//! What an FMU declares comes from its FMI 2.0 modelDescription.xml (the
//! source the FMI 3.0 one is generated from, with the same value
//! references) plus the variables FMI 3.0 adds: the independent variable
//! `time` and one Float64 per event indicator.
#![allow(dead_code)]

use crate::common::{Collector, LogRecord};
use crate::harness::{self, Fmu};
use libloading::Library;
use std::ffi::{CStr, CString, c_char, c_void};
use std::sync::OnceLock;

pub type I = *mut c_void;
pub type S = i32;
pub type Vr = u32;
pub type State = *mut c_void;
type Str = *const c_char;
type B = u8;

pub const OK: S = 0;
pub const WARNING: S = 1;
pub const DISCARD: S = 2;
pub const ERROR: S = 3;
pub const FATAL: S = 4;

/// `fmi3::TIME_VR`, `fmi3::EVENT_INDICATOR_VR`.
pub const TIME_VR: Vr = 0;
pub const EVENT_INDICATOR_VR: Vr = 1_000_000;

/// fmi3LogMessageCallback.
pub type LogFn = unsafe extern "C" fn(*mut c_void, S, Str, Str);
/// fmi3IntermediateUpdateCallback.
pub type UpdateFn = unsafe extern "C" fn(*mut c_void, f64, B, B, B, B, *mut B, *mut f64);

macro_rules! fmi3_functions {
    ($($field:ident = $sym:literal : $ty:ty;)*) => {
        /// Every FMI 3.0 function the suite calls, resolved by name.
        pub struct Fmi3 {
            _lib: Library,
            $(pub $field: $ty,)*
        }

        /// The C names resolved.
        pub const SYMBOLS: &[&str] = &[$($sym),*];

        impl Fmi3 {
            fn load(path: &std::path::Path) -> Result<Self, String> {
                // SAFETY: the FMU binary's initializers are plain Rust statics.
                let lib = unsafe { Library::new(path) }.map_err(|e| format!("cannot load {}: {e}", path.display()))?;
                $(
                    // SAFETY: the type is the prototype of fmi3FunctionTypes.h.
                    let $field: $ty = *unsafe { lib.get::<$ty>($sym.as_bytes()) }.map_err(|e| format!("{}: {e}", $sym))?;
                )*
                Ok(Self { _lib: lib, $($field,)* })
            }
        }
    };
}

fmi3_functions! {
    get_version = "fmi3GetVersion": unsafe extern "C" fn() -> Str;
    set_debug_logging = "fmi3SetDebugLogging": unsafe extern "C" fn(I, B, usize, *const Str) -> S;
    instantiate_me = "fmi3InstantiateModelExchange": unsafe extern "C" fn(Str, Str, Str, B, B, *mut c_void, Option<LogFn>) -> I;
    instantiate_cs = "fmi3InstantiateCoSimulation":
        unsafe extern "C" fn(Str, Str, Str, B, B, B, B, *const Vr, usize, *mut c_void, Option<LogFn>, Option<UpdateFn>) -> I;
    instantiate_se = "fmi3InstantiateScheduledExecution":
        unsafe extern "C" fn(Str, Str, Str, B, B, *mut c_void, Option<LogFn>, *const c_void, *const c_void, *const c_void) -> I;
    free_instance = "fmi3FreeInstance": unsafe extern "C" fn(I);
    enter_initialization_mode = "fmi3EnterInitializationMode": unsafe extern "C" fn(I, B, f64, f64, B, f64) -> S;
    exit_initialization_mode = "fmi3ExitInitializationMode": unsafe extern "C" fn(I) -> S;
    enter_event_mode = "fmi3EnterEventMode": unsafe extern "C" fn(I) -> S;
    terminate = "fmi3Terminate": unsafe extern "C" fn(I) -> S;
    reset = "fmi3Reset": unsafe extern "C" fn(I) -> S;
    get_float64 = "fmi3GetFloat64": unsafe extern "C" fn(I, *const Vr, usize, *mut f64, usize) -> S;
    set_float64 = "fmi3SetFloat64": unsafe extern "C" fn(I, *const Vr, usize, *const f64, usize) -> S;
    get_int32 = "fmi3GetInt32": unsafe extern "C" fn(I, *const Vr, usize, *mut i32, usize) -> S;
    set_int32 = "fmi3SetInt32": unsafe extern "C" fn(I, *const Vr, usize, *const i32, usize) -> S;
    get_boolean = "fmi3GetBoolean": unsafe extern "C" fn(I, *const Vr, usize, *mut B, usize) -> S;
    set_boolean = "fmi3SetBoolean": unsafe extern "C" fn(I, *const Vr, usize, *const B, usize) -> S;
    get_string = "fmi3GetString": unsafe extern "C" fn(I, *const Vr, usize, *mut Str, usize) -> S;
    set_string = "fmi3SetString": unsafe extern "C" fn(I, *const Vr, usize, *const Str, usize) -> S;
    get_float32 = "fmi3GetFloat32": unsafe extern "C" fn(I, *const Vr, usize, *mut f32, usize) -> S;
    get_uint64 = "fmi3GetUInt64": unsafe extern "C" fn(I, *const Vr, usize, *mut u64, usize) -> S;
    get_clock = "fmi3GetClock": unsafe extern "C" fn(I, *const Vr, usize, *mut B) -> S;
    get_number_of_variable_dependencies = "fmi3GetNumberOfVariableDependencies":
        unsafe extern "C" fn(I, Vr, *mut usize) -> S;
    get_fmu_state = "fmi3GetFMUState": unsafe extern "C" fn(I, *mut State) -> S;
    set_fmu_state = "fmi3SetFMUState": unsafe extern "C" fn(I, State) -> S;
    free_fmu_state = "fmi3FreeFMUState": unsafe extern "C" fn(I, *mut State) -> S;
    serialized_fmu_state_size = "fmi3SerializedFMUStateSize": unsafe extern "C" fn(I, State, *mut usize) -> S;
    serialize_fmu_state = "fmi3SerializeFMUState": unsafe extern "C" fn(I, State, *mut u8, usize) -> S;
    deserialize_fmu_state = "fmi3DeserializeFMUState": unsafe extern "C" fn(I, *const u8, usize, *mut State) -> S;
    get_directional_derivative = "fmi3GetDirectionalDerivative":
        unsafe extern "C" fn(I, *const Vr, usize, *const Vr, usize, *const f64, usize, *mut f64, usize) -> S;
    get_adjoint_derivative = "fmi3GetAdjointDerivative":
        unsafe extern "C" fn(I, *const Vr, usize, *const Vr, usize, *const f64, usize, *mut f64, usize) -> S;
    enter_configuration_mode = "fmi3EnterConfigurationMode": unsafe extern "C" fn(I) -> S;
    exit_configuration_mode = "fmi3ExitConfigurationMode": unsafe extern "C" fn(I) -> S;
    evaluate_discrete_states = "fmi3EvaluateDiscreteStates": unsafe extern "C" fn(I) -> S;
    update_discrete_states = "fmi3UpdateDiscreteStates": unsafe extern "C" fn(I, *mut B, *mut B, *mut B, *mut B, *mut B, *mut f64) -> S;
    enter_continuous_time_mode = "fmi3EnterContinuousTimeMode": unsafe extern "C" fn(I) -> S;
    completed_integrator_step = "fmi3CompletedIntegratorStep": unsafe extern "C" fn(I, B, *mut B, *mut B) -> S;
    set_time = "fmi3SetTime": unsafe extern "C" fn(I, f64) -> S;
    set_continuous_states = "fmi3SetContinuousStates": unsafe extern "C" fn(I, *const f64, usize) -> S;
    get_continuous_state_derivatives = "fmi3GetContinuousStateDerivatives": unsafe extern "C" fn(I, *mut f64, usize) -> S;
    get_event_indicators = "fmi3GetEventIndicators": unsafe extern "C" fn(I, *mut f64, usize) -> S;
    get_continuous_states = "fmi3GetContinuousStates": unsafe extern "C" fn(I, *mut f64, usize) -> S;
    get_nominals_of_continuous_states = "fmi3GetNominalsOfContinuousStates": unsafe extern "C" fn(I, *mut f64, usize) -> S;
    get_number_of_event_indicators = "fmi3GetNumberOfEventIndicators": unsafe extern "C" fn(I, *mut usize) -> S;
    get_number_of_continuous_states = "fmi3GetNumberOfContinuousStates": unsafe extern "C" fn(I, *mut usize) -> S;
    enter_step_mode = "fmi3EnterStepMode": unsafe extern "C" fn(I) -> S;
    get_output_derivatives = "fmi3GetOutputDerivatives": unsafe extern "C" fn(I, *const Vr, usize, *const i32, *mut f64, usize) -> S;
    do_step = "fmi3DoStep": unsafe extern "C" fn(I, f64, f64, B, *mut B, *mut B, *mut B, *mut f64) -> S;
    activate_model_partition = "fmi3ActivateModelPartition": unsafe extern "C" fn(I, Vr, f64) -> S;
}

pub use crate::harness::FMI3_FMUS;

/// One FMU, FMI 3.0 side.
pub struct Fmu3 {
    /// The FMI 2.0 side: the XML and the library path.
    pub fmu: &'static Fmu,
    pub fmi: Fmi3,
    pub token: CString,
    /// Value references of the event indicators (FMI 3.0 variables).
    pub indicators: Vec<Vr>,
}

/// The FMU named `name` (one of [`FMI3_FMUS`]), loaded once per process.
pub fn by_name(name: &str) -> &'static Fmu3 {
    static LOADED: [OnceLock<Fmu3>; FMI3_FMUS.len()] = [const { OnceLock::new() }; FMI3_FMUS.len()];
    let i = FMI3_FMUS.iter().position(|n| *n == name).unwrap_or_else(|| panic!("no FMI 3.0 FMU {name}"));
    LOADED[i].get_or_init(|| {
        let fmu = harness::by_name(name);
        let fmi = Fmi3::load(&fmu.fmi.path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let indicators = (0..fmu.md.number_of_event_indicators as Vr).map(|k| EVENT_INDICATOR_VR + k).collect();
        Fmu3 { fmu, fmi, token: fmu.guid.clone(), indicators }
    })
}

/// How a Co-Simulation instance is created.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CsSetup {
    pub event_mode_used: bool,
    pub early_return_allowed: bool,
}

/// The setup the suite uses by default: Event Mode where the FMU has it.
pub fn default_setup(fmu: &Fmu3) -> CsSetup {
    let events = fmu.has_event_mode();
    CsSetup { event_mode_used: events, early_return_allowed: events }
}

unsafe extern "C" fn capture(env: *mut c_void, status: S, category: Str, message: Str) {
    // SAFETY: the environment is the instance's live Collector.
    let Some(log) = (unsafe { env.cast::<Collector>().as_ref() }) else { return };
    // SAFETY: NUL-terminated or NULL.
    let text = |p: Str| {
        if p.is_null() { String::from("(NULL)") } else { unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned() }
    };
    let message = text(message);
    log.push(LogRecord {
        instance_name: String::new(),
        status,
        category: text(category),
        format: message.clone(),
        message,
    });
}

impl Fmu3 {
    pub fn name(&self) -> &'static str {
        self.fmu.spec.name
    }

    /// The interfaces, as `me` flags.
    pub fn kinds(&self) -> Vec<bool> {
        self.fmu.kinds()
    }

    /// hasEventMode of the generated FMI 3.0 description: the model has event indicators.
    pub fn has_event_mode(&self) -> bool {
        !self.indicators.is_empty()
    }

    /// Number of continuous states.
    pub fn nx(&self) -> usize {
        self.fmu.md.states.len()
    }

    /// An instance, or the log of the refusal.
    pub fn try_instance(&'static self, me: bool, setup: CsSetup, name: &CStr) -> Result<Inst, Box<Collector>> {
        self.try_instance_with(me, setup, name, &self.token)
    }

    pub fn try_instance_with(
        &'static self,
        me: bool,
        setup: CsSetup,
        name: &CStr,
        token: &CStr,
    ) -> Result<Inst, Box<Collector>> {
        let log = Box::<Collector>::default();
        let env = std::ptr::from_ref::<Collector>(&log).cast_mut().cast();
        let res = c"file:///nonexistent/resources/".as_ptr();
        // SAFETY: every pointer is valid for the call; the collector outlives the instance.
        let c = unsafe {
            if me {
                (self.fmi.instantiate_me)(name.as_ptr(), token.as_ptr(), res, 0, 1, env, Some(capture))
            } else {
                (self.fmi.instantiate_cs)(
                    name.as_ptr(),
                    token.as_ptr(),
                    res,
                    0,
                    1,
                    u8::from(setup.event_mode_used),
                    u8::from(setup.early_return_allowed),
                    std::ptr::null(),
                    0,
                    env,
                    Some(capture),
                    None,
                )
            }
        };
        if c.is_null() { Err(log) } else { Ok(Inst { fmu: self, c, log, me, setup }) }
    }

    /// An instance of the kind with the default setup; panics if NULL.
    #[track_caller]
    pub fn instance(&'static self, me: bool) -> Inst {
        self.try_instance(me, default_setup(self), c"conformance3")
            .unwrap_or_else(|log| panic!("{}: instantiation refused: {:?}", self.name(), log.records()))
    }
}

/// An FMI 3.0 instance, freed on drop.
pub struct Inst {
    pub fmu: &'static Fmu3,
    pub c: I,
    pub log: Box<Collector>,
    pub me: bool,
    pub setup: CsSetup,
}

/// The outputs of fmi3DoStep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOut {
    pub event_handling_needed: u8,
    pub terminate: u8,
    pub early_return: u8,
    pub last_successful_time: f64,
}

/// The outputs of fmi3UpdateDiscreteStates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Update {
    pub discrete_states_need_update: u8,
    pub terminate: u8,
    pub nominals_changed: u8,
    pub values_changed: u8,
    pub next_event_time_defined: u8,
    pub next_event_time: f64,
}

impl Inst {
    fn f(&self) -> &Fmi3 {
        &self.fmu.fmi
    }

    pub fn enter_init(&self, start: f64, stop: Option<f64>) -> S {
        // SAFETY: live instance.
        unsafe {
            (self.f().enter_initialization_mode)(self.c, 0, 0.0, start, u8::from(stop.is_some()), stop.unwrap_or(0.0))
        }
    }

    pub fn exit_init(&self) -> S {
        // SAFETY: live instance.
        unsafe { (self.f().exit_initialization_mode)(self.c) }
    }

    pub fn enter_event_mode(&self) -> S {
        // SAFETY: live instance.
        unsafe { (self.f().enter_event_mode)(self.c) }
    }

    pub fn enter_step_mode(&self) -> S {
        // SAFETY: live instance.
        unsafe { (self.f().enter_step_mode)(self.c) }
    }

    pub fn enter_ct(&self) -> S {
        // SAFETY: live instance.
        unsafe { (self.f().enter_continuous_time_mode)(self.c) }
    }

    pub fn terminate(&self) -> S {
        // SAFETY: live instance.
        unsafe { (self.f().terminate)(self.c) }
    }

    pub fn reset(&self) -> S {
        // SAFETY: live instance.
        unsafe { (self.f().reset)(self.c) }
    }

    /// fmi3GetFloat64; NaN where nothing was written.
    pub fn get_f64(&self, vrs: &[Vr]) -> (S, Vec<f64>) {
        let mut v = vec![f64::NAN; vrs.len()];
        // SAFETY: both arrays hold vrs.len() elements.
        let s = unsafe { (self.f().get_float64)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len()) };
        (s, v)
    }

    pub fn set_f64(&self, vrs: &[Vr], values: &[f64]) -> S {
        // SAFETY: each array holds the count passed with it.
        unsafe { (self.f().set_float64)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) }
    }

    pub fn get_i32(&self, vrs: &[Vr]) -> (S, Vec<i32>) {
        let mut v = vec![-7; vrs.len()];
        // SAFETY: both arrays hold vrs.len() elements.
        let s = unsafe { (self.f().get_int32)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len()) };
        (s, v)
    }

    pub fn set_i32(&self, vrs: &[Vr], values: &[i32]) -> S {
        // SAFETY: each array holds the count passed with it.
        unsafe { (self.f().set_int32)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) }
    }

    pub fn get_bool(&self, vrs: &[Vr]) -> (S, Vec<u8>) {
        let mut v = vec![0x55; vrs.len()];
        // SAFETY: both arrays hold vrs.len() elements.
        let s = unsafe { (self.f().get_boolean)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len()) };
        (s, v)
    }

    pub fn set_bool(&self, vrs: &[Vr], values: &[bool]) -> S {
        let b: Vec<u8> = values.iter().map(|&x| u8::from(x)).collect();
        // SAFETY: each array holds the count passed with it.
        unsafe { (self.f().set_boolean)(self.c, vrs.as_ptr(), vrs.len(), b.as_ptr(), b.len()) }
    }

    /// fmi3DoStep; the outputs are 0x55 / NaN where nothing was written.
    pub fn do_step(&self, t: f64, h: f64) -> (S, StepOut) {
        let mut o = StepOut {
            event_handling_needed: 0x55,
            terminate: 0x55,
            early_return: 0x55,
            last_successful_time: f64::NAN,
        };
        // SAFETY: every out-pointer is writable.
        let s = unsafe {
            (self.f().do_step)(
                self.c,
                t,
                h,
                1,
                &mut o.event_handling_needed,
                &mut o.terminate,
                &mut o.early_return,
                &mut o.last_successful_time,
            )
        };
        (s, o)
    }

    pub fn update_discrete_states(&self) -> (S, Update) {
        let mut u = Update {
            discrete_states_need_update: 0x55,
            terminate: 0x55,
            nominals_changed: 0x55,
            values_changed: 0x55,
            next_event_time_defined: 0x55,
            next_event_time: f64::NAN,
        };
        // SAFETY: every out-pointer is writable.
        let s = unsafe {
            (self.f().update_discrete_states)(
                self.c,
                &mut u.discrete_states_need_update,
                &mut u.terminate,
                &mut u.nominals_changed,
                &mut u.values_changed,
                &mut u.next_event_time_defined,
                &mut u.next_event_time,
            )
        };
        (s, u)
    }

    pub fn completed_integrator_step(&self) -> (S, u8, u8) {
        let (mut e, mut t) = (0x55, 0x55);
        // SAFETY: both out-pointers are writable.
        let s = unsafe { (self.f().completed_integrator_step)(self.c, 1, &mut e, &mut t) };
        (s, e, t)
    }

    pub fn set_time(&self, t: f64) -> S {
        // SAFETY: live instance.
        unsafe { (self.f().set_time)(self.c, t) }
    }

    pub fn set_states(&self, x: &[f64]) -> S {
        // SAFETY: x holds x.len() elements.
        unsafe { (self.f().set_continuous_states)(self.c, x.as_ptr(), x.len()) }
    }

    /// One of the four ME array getters (0 states, 1 derivatives, 2 event indicators, 3 nominals) with n.
    pub fn get_array(&self, which: u8, n: usize) -> (S, Vec<f64>) {
        let f = match which {
            0 => self.f().get_continuous_states,
            1 => self.f().get_continuous_state_derivatives,
            2 => self.f().get_event_indicators,
            _ => self.f().get_nominals_of_continuous_states,
        };
        let mut v = vec![f64::NAN; n];
        // SAFETY: v holds n elements.
        let s = unsafe { f(self.c, v.as_mut_ptr(), n) };
        (s, v)
    }

    pub fn get_fmu_state(&self, state: &mut State) -> S {
        // SAFETY: `state` is writable; `*state` is NULL or a live state of this FMU.
        unsafe { (self.f().get_fmu_state)(self.c, state) }
    }

    pub fn set_fmu_state(&self, state: State) -> S {
        // SAFETY: NULL or a live state of this FMU.
        unsafe { (self.f().set_fmu_state)(self.c, state) }
    }

    pub fn free_fmu_state(&self, state: &mut State) -> S {
        // SAFETY: `state` is writable; `*state` is NULL or a live state of this FMU.
        unsafe { (self.f().free_fmu_state)(self.c, state) }
    }

    /// Size, then serialize: the bytes, or the first failing status.
    pub fn serialize(&self, state: State) -> Result<Vec<u8>, S> {
        let mut size = usize::MAX;
        // SAFETY: `size` is writable.
        let s = unsafe { (self.f().serialized_fmu_state_size)(self.c, state, &mut size) };
        if s != OK {
            return Err(s);
        }
        let mut bytes = vec![0_u8; size];
        // SAFETY: `bytes` holds `size` writable bytes.
        let s = unsafe { (self.f().serialize_fmu_state)(self.c, state, bytes.as_mut_ptr(), bytes.len()) };
        if s != OK { Err(s) } else { Ok(bytes) }
    }

    pub fn deserialize(&self, bytes: &[u8], state: &mut State) -> S {
        // SAFETY: `bytes` holds bytes.len() bytes; `state` is writable.
        unsafe { (self.f().deserialize_fmu_state)(self.c, bytes.as_ptr(), bytes.len(), state) }
    }

    /// The serialized bytes of the instance's whole state now.
    #[track_caller]
    pub fn state_bytes(&self) -> Vec<u8> {
        let mut st: State = std::ptr::null_mut();
        assert_eq!(self.get_fmu_state(&mut st), OK, "fmi3GetFMUState: {:?}", self.log.records());
        let bytes = self.serialize(st).unwrap_or_else(|s| panic!("serializing: status {s}"));
        assert_eq!(self.free_fmu_state(&mut st), OK);
        bytes
    }

    /// Every variable of the FMU as (value reference, bits), or None if a read fails.
    pub fn all_values(&self) -> Option<Vec<(Vr, u64)>> {
        use crate::spec::Ty;
        let md = &self.fmu.fmu.md;
        let mut out = Vec::new();
        let (s, t) = self.get_f64(&[TIME_VR]);
        if s != OK {
            return None;
        }
        out.push((TIME_VR, t[0].to_bits()));
        for v in &md.vars {
            let bits = match v.ty {
                Ty::Real => {
                    let (s, x) = self.get_f64(&[v.vr]);
                    (s == OK).then(|| x[0].to_bits())?
                }
                Ty::Integer => {
                    let (s, x) = self.get_i32(&[v.vr]);
                    (s == OK).then(|| x[0] as u64)?
                }
                Ty::Boolean => {
                    let (s, x) = self.get_bool(&[v.vr]);
                    (s == OK).then(|| u64::from(x[0]))?
                }
                Ty::String => continue,
            };
            out.push((v.vr, bits));
        }
        if !self.fmu.indicators.is_empty() {
            let (s, z) = self.get_f64(&self.fmu.indicators);
            if s != OK {
                return None;
            }
            out.extend(self.fmu.indicators.iter().zip(z).map(|(vr, z)| (*vr, z.to_bits())));
        }
        Some(out)
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: created by fmi3Instantiate*, freed exactly once; the collector lives until after this.
        unsafe { (self.fmu.fmi.free_instance)(self.c) }
    }
}

/// The JSON payload of serialized FMI 3.0 FMU-state bytes (layout of
/// fmi-core/src/fmu_state.rs: magic `FMI3STAT`, u16 version, u16 token length
/// and token, u32 payload length and payload, CRC-32).
#[track_caller]
pub fn payload(bytes: &[u8]) -> &[u8] {
    assert!(bytes.len() >= 16 && &bytes[..8] == b"FMI3STAT", "not serialized FMI 3.0 FMU-state bytes");
    let g = u16::from_le_bytes([bytes[10], bytes[11]]) as usize;
    let p = u32::from_le_bytes(bytes[12 + g..16 + g].try_into().unwrap()) as usize;
    &bytes[16 + g..16 + g + p]
}
