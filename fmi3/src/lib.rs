//! The FMI 3.0 layer over the FMI core (`fmi-core`): the C types
//! ([`types`]), the state-machine masks ([`state`]), the few functions FMI
//! 3.0 has alone ([`api`]) and one export table ([`export_fmi3!`]), as the
//! FMI 2.0 layer has. One binary serves both FMUs: the fmi2* and fmi3*
//! symbols do not clash, and each FMU's XML names only its own.
//!
//! Two kinds of variable belong to this layer rather than to the model,
//! because FMI 3.0 declares them and FMI 2.0 does not: the independent
//! variable `time` ([`TIME_VR`]) and the event indicators
//! ([`EVENT_INDICATOR_VR`] + k). The generated FMI 3.0 modelDescription.xml
//! uses these value references.

#![warn(missing_docs)]

pub mod state;
pub mod types;

pub use fmi_core;

use fmi_core::logger::c_string;
use fmi_core::{Allowed, Instance, Model, State, Status, Version};
use std::ffi::{CStr, c_void};
use types::*;

/// Value reference of the independent variable `time` (no model uses 0).
pub const TIME_VR: u32 = 0;
/// Value reference of event indicator 0; indicator k is this + k.
pub const EVENT_INDICATOR_VR: u32 = 1_000_000;

/// FMI 3.0 as the core sees it.
pub struct Fmi3;

impl Version for Fmi3 {
    const TYPES: (&'static str, &'static str) = ("Float64", "Int32");
    const ARRAYS: (&'static str, &'static str, &'static str) = ("valueReferences[]", "values[]", "orders[]");
    const HANDLE: (&'static str, &'static str) = ("FMUState", "fmi3FMUState");

    /// `time` and the event indicators.
    fn own_real<M: Model>(inst: &mut Instance<M>, vr: u32) -> Option<f64> {
        if vr == TIME_VR {
            return Some(inst.time);
        }
        let k = vr.checked_sub(EVENT_INDICATOR_VR)? as usize;
        if k >= M::NUMBER_OF_EVENT_INDICATORS {
            return None;
        }
        let mut z = vec![0.0; M::NUMBER_OF_EVENT_INDICATORS];
        inst.model.get_event_indicators(&mut z);
        Some(z[k])
    }

    fn refuse_set<M: Model>(vr: u32) -> Option<String> {
        let k = vr.checked_sub(EVENT_INDICATOR_VR).map(|k| k as usize);
        if vr == TIME_VR {
            Some("time is the independent variable and cannot be set".into())
        } else if k.is_some_and(|k| k < M::NUMBER_OF_EVENT_INDICATORS) {
            Some(format!("value reference {vr} is an event indicator and cannot be set"))
        } else {
            None
        }
    }

    const TOKEN: (&'static str, &'static [u8; 8]) = ("instantiationToken", b"FMI3STAT");
    const STATES: (State, State) = (State::StepMode, State::Terminated);
    const RESTORABLE: (Allowed, Allowed) = state::RESTORABLE;
    const SAVES_INITIALIZED: bool = true;

    unsafe fn emit(callback: usize, env: *mut c_void, name: &CStr, status: Status, category: &CStr, message: &str) {
        type Logger = unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);
        // SAFETY: registered from the importer's fmi3LogMessageCallback, never 0 here.
        let cb = unsafe { std::mem::transmute::<usize, Logger>(callback) };
        // The instance name leads, as FMI 2.0's logger argument did.
        let msg = c_string(&format!("[{}] {message}", name.to_string_lossy()));
        // SAFETY: both strings are NUL-terminated and live across the call.
        unsafe { cb(env, status.into(), category.as_ptr(), msg.as_ptr()) }
    }
}

/// The functions the export table calls: the core's, and those FMI 3.0
/// has alone.
pub mod api {
    #![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]
    pub use fmi_core::api::*;

    use super::types::*;
    use fmi_core::guard::{guarded, slice_in};
    use fmi_core::instance::Events;
    use fmi_core::{Allowed, Kind, Registered, Status, Version};
    use std::ffi::c_void;

    /// Why fmi3GetVariableDependencies and fmi3GetNumberOfVariableDependencies refuse.
    pub const DEPENDENCIES: &str = "variable dependencies are given by modelDescription.xml's ModelStructure only";
    /// The derivative arrays as messages name them.
    pub const DERIVATIVE_ARRAYS: [&str; 4] = ["unknowns[]", "knowns[]", "seed[]", "sensitivity[]"];
    /// Why the configuration modes are never entered.
    pub const STRUCTURAL: &str = "this FMU has no structural parameters";

    /// What both instantiation functions take.
    pub type Common =
        (fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3InstanceEnvironment, fmi3LogMessageCallback);

    unsafe fn instantiation(
        (name, token, resources, logging_on, env, log): Common,
        kind: Kind,
        events: Events,
    ) -> Instantiation {
        // SAFETY: null or NUL-terminated per the contract.
        unsafe {
            Instantiation {
                kind,
                name: string(name),
                token: string(token),
                resources: string(resources).filter(|p| !p.is_empty()).map(Into::into),
                logging_on: logging_on != 0,
                callback: (log.map_or(0, |f| f as usize), env),
                events,
            }
        }
    }

    /// fmi3InstantiateModelExchange.
    pub unsafe fn instantiate_model_exchange<V: Version, M: Registered<V>>(
        func: &'static str,
        common: Common,
    ) -> *mut c_void {
        unsafe {
            fmi_core::api::instantiate::<V, M>(
                func,
                instantiation(common, Kind::ModelExchange, Events::default()),
                None,
            )
        }
    }

    /// fmi3InstantiateCoSimulation. Intermediate variables cannot be
    /// required (no variable has intermediateUpdate = true), nor event mode
    /// without event indicators (hasEventMode is declared for a model with
    /// them, xtask/src/fmi3_xml.rs).
    pub unsafe fn instantiate_co_simulation<V: Version, M: Registered<V>>(
        func: &'static str,
        common: Common,
        (event_mode_used, early_return_allowed): (fmi3Boolean, fmi3Boolean),
        n_required: usize,
        intermediate_update: fmi3IntermediateUpdateCallback,
    ) -> *mut c_void {
        let (name, callback) = (unsafe { string(common.0) }, (common.5.map_or(0, |f| f as usize), common.4));
        if n_required > 0 {
            let why =
                format!("nRequiredIntermediateVariables = {n_required}, but no variable is an intermediate variable");
            return refuse_instantiation::<V, M>(func, name, callback, &why);
        }
        if event_mode_used != 0 && M::NUMBER_OF_EVENT_INDICATORS == 0 {
            let why = "eventModeUsed = true, but the FMU declares hasEventMode = false";
            return refuse_instantiation::<V, M>(func, name, callback, why);
        }
        let env = common.4;
        let intermediate_update = intermediate_update.map(|cb| -> Box<dyn FnMut(f64, bool) -> bool> {
            Box::new(move |t, can_return_early| {
                let (mut requested, mut requested_time) = (FMI3_FALSE, t);
                // SAFETY: the importer's callback with its own environment; both out-pointers are valid locals.
                unsafe {
                    cb(
                        env,
                        t,
                        FMI3_FALSE,
                        FMI3_FALSE,
                        FMI3_TRUE,
                        boolean(can_return_early),
                        &mut requested,
                        &mut requested_time,
                    )
                };
                requested != 0
            })
        });
        let events = Events {
            event_mode_used: event_mode_used != 0,
            early_return_allowed: early_return_allowed != 0,
            intermediate_update,
        };
        unsafe { fmi_core::api::instantiate::<V, M>(func, instantiation(common, Kind::CoSimulation, events), None) }
    }

    /// fmi3InstantiateScheduledExecution: not declared, always NULL.
    pub unsafe fn instantiate_scheduled_execution<V: Version, M: Registered<V>>(
        func: &'static str,
        common: Common,
    ) -> *mut c_void {
        let (name, callback) = (unsafe { string(common.0) }, (common.5.map_or(0, |f| f as usize), common.4));
        refuse_instantiation::<V, M>(func, name, callback, "this FMU does not declare Scheduled Execution")
    }

    /// The clock and interval functions: the FMU has no clocks, so every
    /// value reference is refused (an empty list is fine).
    pub unsafe fn no_clocks<V: Version, M: Registered<V>>(
        func: &'static str,
        allowed: Allowed,
        c: *mut c_void,
        vr: *const u32,
        n_vr: usize,
    ) -> Status {
        unsafe {
            call::<V, M>(func, allowed, c, |_| match slice_in(vr, n_vr, "valueReferences[]")?.first() {
                None => Ok(()),
                Some(v) => Err(format!("value reference {v} is not a clock: this FMU has no clocks")),
            })
        }
    }

    /// fmi3UpdateDiscreteStates. ME: switch the modes whose indicators
    /// crossed, and announce the next time event (a road breakpoint). CS: the
    /// step located and handled the event already, so nothing changes and no
    /// time event is announced (the FMU returns early at each one itself).
    pub unsafe fn update_discrete_states<V: Version, M: Registered<V>>(
        func: &'static str,
        allowed: Allowed,
        c: *mut c_void,
        flags: [*mut fmi3Boolean; 5],
        next_time: *mut f64,
    ) -> Status {
        const NAMES: [&str; 5] = [
            "discreteStatesNeedUpdate",
            "terminateSimulation",
            "nominalsOfContinuousStatesChanged",
            "valuesOfContinuousStatesChanged",
            "nextEventTimeDefined",
        ];
        unsafe {
            call::<V, M>(func, allowed, c, |inst| {
                if let Some(i) = flags.iter().position(|p| p.is_null()) {
                    return Err(format!("{}* is NULL", NAMES[i]));
                }
                if next_time.is_null() {
                    return Err("nextEventTime* is NULL".into());
                }
                let next = match inst.kind {
                    Kind::ModelExchange => inst.model.update_discrete_states(),
                    Kind::CoSimulation => None,
                };
                for p in &flags[..4] {
                    **p = FMI3_FALSE;
                }
                *flags[4] = boolean(next.is_some());
                *next_time = next.unwrap_or(0.0);
                Ok(())
            })
        }
    }

    /// fmi3DoStep: the outcome through the out-pointers, all checked before
    /// the step (a refused call changes nothing). A step that would pass a
    /// defined stopTime ends there with terminateSimulation.
    pub unsafe fn do_step<V: Version, M: Registered<V>>(
        func: &'static str,
        allowed: Allowed,
        c: *mut c_void,
        (t, h): (f64, f64),
        flags: [*mut fmi3Boolean; 3],
        last_successful_time: *mut f64,
    ) -> Status {
        const NAMES: [&str; 3] = ["eventHandlingNeeded*", "terminateSimulation*", "earlyReturn*"];
        unsafe {
            guarded::<V, M>(c, func, allowed, |inst| {
                if let Some(i) = flags.iter().position(|p| p.is_null()) {
                    return Err(format!("{} is NULL", NAMES[i]));
                }
                if last_successful_time.is_null() {
                    return Err("lastSuccessfulTime* is NULL".into());
                }
                let stepped = inst.step(func, t, h)?;
                let early = stepped.early_return.is_some();
                *flags[0] = boolean(early && inst.events.event_mode_used);
                *flags[1] = boolean(stepped.at_stop);
                *flags[2] = boolean(early);
                *last_successful_time = inst.time;
                Ok(Status::Ok)
            })
        }
    }
}

/// Exports every FMI 3.0 function (common, Model Exchange, Co-Simulation,
/// and the refusing Scheduled Execution and clock functions) for `$model`:
/// one row per C function, its C arguments and the [`api`] function it
/// calls with its allowed states ([`state`]). Invoke once, in the crate
/// that becomes the FMU's cdylib.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        $crate::fmi_core::export_table! { $crate, $crate::Fmi3, $model, fmi3_exports;
            [fmi3GetVersion = c"3.0"]
            fmi3SetDebugLogging(c: fmi3Instance, on: fmi3Boolean, n: usize, cats: *const fmi3String) -> fmi3Status = set_debug_logging(ANY_BUT_FATAL, c, on != 0, n, cats);
            fmi3InstantiateModelExchange(name: fmi3String, token: fmi3String, resources: fmi3String, _visible: fmi3Boolean, logging_on: fmi3Boolean, env: fmi3InstanceEnvironment, log: fmi3LogMessageCallback) -> fmi3Instance = instantiate_model_exchange((name, token, resources, logging_on, env, log));
            fmi3InstantiateCoSimulation(name: fmi3String, token: fmi3String, resources: fmi3String, _visible: fmi3Boolean, logging_on: fmi3Boolean, event_mode_used: fmi3Boolean, early_return_allowed: fmi3Boolean, _required: *const fmi3ValueReference, n_required: usize, env: fmi3InstanceEnvironment, log: fmi3LogMessageCallback, intermediate: fmi3IntermediateUpdateCallback) -> fmi3Instance = instantiate_co_simulation((name, token, resources, logging_on, env, log), (event_mode_used, early_return_allowed), n_required, intermediate);
            fmi3InstantiateScheduledExecution(name: fmi3String, token: fmi3String, resources: fmi3String, _visible: fmi3Boolean, logging_on: fmi3Boolean, env: fmi3InstanceEnvironment, log: fmi3LogMessageCallback, _clock_update: fmi3ClockUpdateCallback, _lock: fmi3PreemptionCallback, _unlock: fmi3PreemptionCallback) -> fmi3Instance = instantiate_scheduled_execution((name, token, resources, logging_on, env, log));
            fmi3FreeInstance(c: fmi3Instance) = free_instance(c);
            fmi3EnterInitializationMode(c: fmi3Instance, _tol_defined: fmi3Boolean, _tol: fmi3Float64, start: fmi3Float64, stop_defined: fmi3Boolean, stop: fmi3Float64) -> fmi3Status = enter_initialization_mode(INSTANTIATED, c, Some((start, (stop_defined != 0).then_some(stop))));
            fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status = call(INITIALIZATION, c, |i| i.exit_initialization::<$crate::Fmi3>());
            fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status = enter(ENTER_EVENT_MODE, c, State::EventMode);
            fmi3Terminate(c: fmi3Instance) -> fmi3Status = enter(TERMINATE, c, State::Terminated);
            fmi3Reset(c: fmi3Instance) -> fmi3Status = call(ANY_BUT_FATAL, c, |i| { i.reset(); Ok(()) });
            fmi3GetFloat64(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, v: *mut fmi3Float64, n_v: usize) -> fmi3Status = get_real(GET, c, (vr, n_vr, v, n_v));
            fmi3SetFloat64(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, v: *const fmi3Float64, n_v: usize) -> fmi3Status = set_real(SET_FLOAT, c, (vr, n_vr, v, n_v));
            fmi3GetInt32(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, v: *mut fmi3Int32, n_v: usize) -> fmi3Status = get_integer(GET, c, (vr, n_vr, v, n_v));
            fmi3SetInt32(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, v: *const fmi3Int32, n_v: usize) -> fmi3Status = set_integer(SET_OTHER, c, (vr, n_vr, v, n_v));
            fmi3GetBoolean(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, v: *mut fmi3Boolean, n_v: usize) -> fmi3Status = get_boolean(GET, c, (vr, n_vr, v, n_v));
            fmi3SetBoolean(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, v: *const fmi3Boolean, n_v: usize) -> fmi3Status = set_boolean(SET_OTHER, c, (vr, n_vr, v, n_v));
            fmi3GetString(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, v: *mut fmi3String, n_v: usize) -> fmi3Status = get_string(GET, c, (vr, n_vr, v, n_v));
            fmi3SetString(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, v: *const fmi3String, n_v: usize) -> fmi3Status = set_string(SET_OTHER, c, (vr, n_vr, v, n_v));
            fmi3GetFloat32(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *mut fmi3Float32, n_v: usize) -> fmi3Status = no_such_type(GET, c, "Float32", (vr, n_vr, n_v));
            fmi3GetInt8(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *mut fmi3Int8, n_v: usize) -> fmi3Status = no_such_type(GET, c, "Int8", (vr, n_vr, n_v));
            fmi3GetUInt8(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *mut fmi3UInt8, n_v: usize) -> fmi3Status = no_such_type(GET, c, "UInt8", (vr, n_vr, n_v));
            fmi3GetInt16(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *mut fmi3Int16, n_v: usize) -> fmi3Status = no_such_type(GET, c, "Int16", (vr, n_vr, n_v));
            fmi3GetUInt16(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *mut fmi3UInt16, n_v: usize) -> fmi3Status = no_such_type(GET, c, "UInt16", (vr, n_vr, n_v));
            fmi3GetUInt32(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *mut fmi3UInt32, n_v: usize) -> fmi3Status = no_such_type(GET, c, "UInt32", (vr, n_vr, n_v));
            fmi3GetInt64(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *mut fmi3Int64, n_v: usize) -> fmi3Status = no_such_type(GET, c, "Int64", (vr, n_vr, n_v));
            fmi3GetUInt64(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *mut fmi3UInt64, n_v: usize) -> fmi3Status = no_such_type(GET, c, "UInt64", (vr, n_vr, n_v));
            fmi3SetFloat32(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *const fmi3Float32, n_v: usize) -> fmi3Status = no_such_type(SET_FLOAT, c, "Float32", (vr, n_vr, n_v));
            fmi3SetInt8(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *const fmi3Int8, n_v: usize) -> fmi3Status = no_such_type(SET_OTHER, c, "Int8", (vr, n_vr, n_v));
            fmi3SetUInt8(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *const fmi3UInt8, n_v: usize) -> fmi3Status = no_such_type(SET_OTHER, c, "UInt8", (vr, n_vr, n_v));
            fmi3SetInt16(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *const fmi3Int16, n_v: usize) -> fmi3Status = no_such_type(SET_OTHER, c, "Int16", (vr, n_vr, n_v));
            fmi3SetUInt16(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *const fmi3UInt16, n_v: usize) -> fmi3Status = no_such_type(SET_OTHER, c, "UInt16", (vr, n_vr, n_v));
            fmi3SetUInt32(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *const fmi3UInt32, n_v: usize) -> fmi3Status = no_such_type(SET_OTHER, c, "UInt32", (vr, n_vr, n_v));
            fmi3SetInt64(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *const fmi3Int64, n_v: usize) -> fmi3Status = no_such_type(SET_OTHER, c, "Int64", (vr, n_vr, n_v));
            fmi3SetUInt64(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *const fmi3UInt64, n_v: usize) -> fmi3Status = no_such_type(SET_OTHER, c, "UInt64", (vr, n_vr, n_v));
            fmi3GetBinary(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _sizes: *mut usize, _v: *mut fmi3Binary, n_v: usize) -> fmi3Status = no_such_type(GET, c, "Binary", (vr, n_vr, n_v));
            fmi3SetBinary(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _sizes: *const usize, _v: *const fmi3Binary, n_v: usize) -> fmi3Status = no_such_type(SET_OTHER, c, "Binary", (vr, n_vr, n_v));
            fmi3GetClock(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *mut fmi3Clock) -> fmi3Status = no_clocks(ANY_BUT_FATAL, c, vr, n_vr);
            fmi3SetClock(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *const fmi3Clock) -> fmi3Status = no_clocks(ANY_BUT_FATAL, c, vr, n_vr);
            fmi3GetIntervalDecimal(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *mut fmi3Float64, _q: *mut fmi3IntervalQualifier) -> fmi3Status = no_clocks(ANY_BUT_FATAL, c, vr, n_vr);
            fmi3GetIntervalFraction(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _counters: *mut fmi3UInt64, _resolutions: *mut fmi3UInt64, _q: *mut fmi3IntervalQualifier) -> fmi3Status = no_clocks(ANY_BUT_FATAL, c, vr, n_vr);
            fmi3GetShiftDecimal(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *mut fmi3Float64) -> fmi3Status = no_clocks(ANY_BUT_FATAL, c, vr, n_vr);
            fmi3GetShiftFraction(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _counters: *mut fmi3UInt64, _resolutions: *mut fmi3UInt64) -> fmi3Status = no_clocks(ANY_BUT_FATAL, c, vr, n_vr);
            fmi3SetIntervalDecimal(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *const fmi3Float64) -> fmi3Status = no_clocks(ANY_BUT_FATAL, c, vr, n_vr);
            fmi3SetIntervalFraction(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _counters: *const fmi3UInt64, _resolutions: *const fmi3UInt64) -> fmi3Status = no_clocks(ANY_BUT_FATAL, c, vr, n_vr);
            fmi3SetShiftDecimal(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _v: *const fmi3Float64) -> fmi3Status = no_clocks(ANY_BUT_FATAL, c, vr, n_vr);
            fmi3SetShiftFraction(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, _counters: *const fmi3UInt64, _resolutions: *const fmi3UInt64) -> fmi3Status = no_clocks(ANY_BUT_FATAL, c, vr, n_vr);
            fmi3GetNumberOfVariableDependencies(c: fmi3Instance, _vr: fmi3ValueReference, _n: *mut usize) -> fmi3Status = not_declared(ANY_BUT_FATAL, c, $crate::api::DEPENDENCIES);
            fmi3GetVariableDependencies(c: fmi3Instance, _dependent: fmi3ValueReference, _element_indices_of_dependent: *mut usize, _independents: *mut fmi3ValueReference, _element_indices_of_independents: *mut usize, _kinds: *mut fmi3DependencyKind, _n: usize) -> fmi3Status = not_declared(ANY_BUT_FATAL, c, $crate::api::DEPENDENCIES);
            fmi3GetFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status = get_fmu_state(ANY_BUT_FATAL, c, s);
            fmi3SetFMUState(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status = set_fmu_state(ANY_BUT_FATAL, c, s);
            fmi3FreeFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status = free_fmu_state(ANY_BUT_FATAL, c, s);
            fmi3SerializedFMUStateSize(c: fmi3Instance, s: fmi3FMUState, size: *mut usize) -> fmi3Status = serialized_fmu_state_size(ANY_BUT_FATAL, c, s, size);
            fmi3SerializeFMUState(c: fmi3Instance, s: fmi3FMUState, bytes: *mut fmi3Byte, n: usize) -> fmi3Status = serialize_fmu_state(ANY_BUT_FATAL, c, s, bytes, n);
            fmi3DeserializeFMUState(c: fmi3Instance, bytes: *const fmi3Byte, n: usize, s: *mut fmi3FMUState) -> fmi3Status = deserialize_fmu_state(ANY_BUT_FATAL, c, bytes, n, s);
            fmi3GetDirectionalDerivative(c: fmi3Instance, unknowns: *const fmi3ValueReference, n_unknowns: usize, knowns: *const fmi3ValueReference, n_knowns: usize, seed: *const fmi3Float64, n_seed: usize, sensitivity: *mut fmi3Float64, n_sensitivity: usize) -> fmi3Status = derivative(DERIVATIVES, c, false, (unknowns, n_unknowns, knowns, n_knowns), (seed, n_seed, sensitivity, n_sensitivity), $crate::api::DERIVATIVE_ARRAYS);
            fmi3GetAdjointDerivative(c: fmi3Instance, unknowns: *const fmi3ValueReference, n_unknowns: usize, knowns: *const fmi3ValueReference, n_knowns: usize, seed: *const fmi3Float64, n_seed: usize, sensitivity: *mut fmi3Float64, n_sensitivity: usize) -> fmi3Status = derivative(DERIVATIVES, c, true, (unknowns, n_unknowns, knowns, n_knowns), (seed, n_seed, sensitivity, n_sensitivity), $crate::api::DERIVATIVE_ARRAYS);
            fmi3EnterConfigurationMode(c: fmi3Instance) -> fmi3Status = not_declared(ANY_BUT_FATAL, c, $crate::api::STRUCTURAL);
            fmi3ExitConfigurationMode(c: fmi3Instance) -> fmi3Status = not_declared(ANY_BUT_FATAL, c, $crate::api::STRUCTURAL);
            fmi3EvaluateDiscreteStates(c: fmi3Instance) -> fmi3Status = not_declared(ANY_BUT_FATAL, c, "not provided (providesEvaluateDiscreteStates is false)");
            fmi3UpdateDiscreteStates(c: fmi3Instance, need_update: *mut fmi3Boolean, terminate: *mut fmi3Boolean, nominals_changed: *mut fmi3Boolean, values_changed: *mut fmi3Boolean, next_defined: *mut fmi3Boolean, next_time: *mut fmi3Float64) -> fmi3Status = update_discrete_states(UPDATE_DISCRETE_STATES, c, [need_update, terminate, nominals_changed, values_changed, next_defined], next_time);
            fmi3EnterContinuousTimeMode(c: fmi3Instance) -> fmi3Status = enter(ENTER_CONTINUOUS_TIME_MODE, c, State::ContinuousTimeMode);
            fmi3CompletedIntegratorStep(c: fmi3Instance, _no_prior: fmi3Boolean, enter_event_mode: *mut fmi3Boolean, terminate: *mut fmi3Boolean) -> fmi3Status = completed_integrator_step(COMPLETED_INTEGRATOR_STEP, c, enter_event_mode, terminate);
            fmi3SetTime(c: fmi3Instance, t: fmi3Float64) -> fmi3Status = call(SET_TIME, c, |i| i.set_time(t));
            fmi3SetContinuousStates(c: fmi3Instance, x: *const fmi3Float64, n: usize) -> fmi3Status = set_continuous_states(SET_CONTINUOUS_STATES, c, x, n, ("continuousStates[]", "nContinuousStates"));
            fmi3GetNumberOfContinuousStates(c: fmi3Instance, n: *mut usize) -> fmi3Status = call(GET_NUMBER_OF, c, |_| write_out(n, <$model as $crate::fmi_core::Model>::NUMBER_OF_STATES, "nContinuousStates*"));
            fmi3GetContinuousStates(c: fmi3Instance, x: *mut fmi3Float64, n: usize) -> fmi3Status = get_vector(GET_CONTINUOUS, c, (States, "continuousStates[]", "nContinuousStates"), x, n);
            fmi3GetNominalsOfContinuousStates(c: fmi3Instance, x: *mut fmi3Float64, n: usize) -> fmi3Status = get_vector(GET_CONTINUOUS, c, (Nominals, "nominals[]", "nContinuousStates"), x, n);
            fmi3GetContinuousStateDerivatives(c: fmi3Instance, dx: *mut fmi3Float64, n: usize) -> fmi3Status = get_vector(GET_CONTINUOUS, c, (Derivatives, "derivatives[]", "nContinuousStates"), dx, n);
            fmi3GetNumberOfEventIndicators(c: fmi3Instance, n: *mut usize) -> fmi3Status = call(GET_NUMBER_OF, c, |_| write_out(n, <$model as $crate::fmi_core::Model>::NUMBER_OF_EVENT_INDICATORS, "nEventIndicators*"));
            fmi3GetEventIndicators(c: fmi3Instance, z: *mut fmi3Float64, n: usize) -> fmi3Status = get_vector(GET_CONTINUOUS, c, (EventIndicators, "eventIndicators[]", "nEventIndicators"), z, n);
            fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status = enter(ENTER_STEP_MODE, c, State::StepMode);
            fmi3GetOutputDerivatives(c: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, orders: *const fmi3Int32, v: *mut fmi3Float64, n_v: usize) -> fmi3Status = get_output_derivatives(GET_OUTPUT_DERIVATIVES, c, (vr, n_vr, orders), v, n_v);
            fmi3DoStep(c: fmi3Instance, t: fmi3Float64, h: fmi3Float64, _no_prior: fmi3Boolean, event_handling_needed: *mut fmi3Boolean, terminate: *mut fmi3Boolean, early_return: *mut fmi3Boolean, last_successful_time: *mut fmi3Float64) -> fmi3Status = do_step(DO_STEP, c, (t, h), [event_handling_needed, terminate, early_return], last_successful_time);
            fmi3ActivateModelPartition(c: fmi3Instance, _clock: fmi3ValueReference, _t: fmi3Float64) -> fmi3Status = not_declared(ANY_BUT_FATAL, c, "this FMU does not declare Scheduled Execution");
        }
    };
}
