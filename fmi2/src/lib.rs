//! The FMI 2.0 layer over the FMI core (`fmi-core`): the C types
//! ([`types`]), the state-machine masks ([`state`]), the few functions FMI
//! 2.0 has alone ([`api`]) and one export table ([`export_fmi2!`]). Each row
//! of the table calls the core for the model with the function's name and
//! allowed states; the core's guarded entry point does the rest.

#![warn(missing_docs)]

pub mod state;
pub mod types;

pub use fmi_core;

use fmi_core::logger::c_string;
use fmi_core::{Allowed, State, Status, Version};
use std::ffi::{CStr, c_void};
use types::*;

/// FMI 2.0 as the core sees it.
pub struct Fmi2;

impl Version for Fmi2 {
    const TYPES: (&'static str, &'static str) = ("Real", "Integer");
    const ARRAYS: (&'static str, &'static str, &'static str) = ("vr[]", "value[]", "order[]");
    const HANDLE: (&'static str, &'static str) = ("FMUstate", "fmi2FMUstate");

    unsafe fn emit(callback: usize, env: *mut c_void, name: &CStr, status: Status, category: &CStr, message: &str) {
        type Logger =
            unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
        // SAFETY: registered from the master's fmi2CallbackLogger, never 0 here.
        let cb = unsafe { std::mem::transmute::<usize, Logger>(callback) };
        let msg = c_string(message);
        // SAFETY: the callback is variadic: "%s" consumes exactly the one C-string argument passed.
        unsafe { cb(env, name.as_ptr(), status.into(), category.as_ptr(), c"%s".as_ptr(), msg.as_ptr()) }
    }

    const TOKEN: (&'static str, &'static [u8; 8]) = ("GUID", b"FMI2STAT");
    const STATES: (State, State) = (State::StepComplete, State::Error);
    const RESTORABLE: (Allowed, Allowed) = state::RESTORABLE;
}

/// The functions the export table calls: the core's, and those FMI 2.0
/// has alone.
pub mod api {
    #![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]
    pub use fmi_core::api::*;

    use super::types::*;
    use fmi_core::guard::{guarded, write_out};
    use fmi_core::instance::{Events, Instance};
    use fmi_core::{Allowed, Kind, Registered, State, Status, Version};
    use std::ffi::c_void;
    use std::path::PathBuf;

    /// The directory a `file:` URI points to (percent-decoded).
    pub fn path_of_file_uri(uri: &str) -> Option<PathBuf> {
        let rest = uri.strip_prefix("file://").or_else(|| uri.strip_prefix("file:"))?;
        // file:///abs, file:/abs and file://localhost/abs all name /abs.
        let (bytes, mut out) = (rest.strip_prefix("localhost").unwrap_or(rest).as_bytes(), Vec::new());
        let mut i = 0;
        while i < bytes.len() {
            let escaped = bytes[i] == b'%' && i + 2 < bytes.len();
            let hex = || u8::from_str_radix(std::str::from_utf8(&bytes[i + 1..i + 3]).ok()?, 16).ok();
            out.push(if escaped { hex()? } else { bytes[i] });
            i += if escaped { 3 } else { 1 };
        }
        String::from_utf8(out).ok().map(PathBuf::from)
    }

    #[test]
    fn file_uris() {
        assert_eq!(path_of_file_uri("file:///tmp/a%20b/resources"), Some(PathBuf::from("/tmp/a b/resources")));
        assert_eq!(path_of_file_uri("file:/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(path_of_file_uri("file://localhost/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(path_of_file_uri("http://host/x"), None);
        assert_eq!(path_of_file_uri("file:///bad%zz"), None);
    }

    /// fmi2Instantiate: NULL without a log call for missing callbacks, and
    /// with one for an unknown fmuType (or Model Exchange when the XML does
    /// not declare it) and whatever the core refuses.
    pub unsafe fn instantiate<V: Version, M: Registered<V>>(
        func: &'static str,
        name: fmi2String,
        ty: fmi2Type,
        guid: fmi2String,
        resources: fmi2String,
        functions: *const fmi2CallbackFunctions,
        logging_on: fmi2Boolean,
    ) -> *mut c_void {
        // SAFETY: null or valid per the contract.
        let Some(functions) = (unsafe { functions.as_ref() }) else { return std::ptr::null_mut() };
        let Some(logger) = functions.logger else { return std::ptr::null_mut() };
        let (kind, refusal) = match ty {
            FMI2_CO_SIMULATION => (Kind::CoSimulation, None),
            FMI2_MODEL_EXCHANGE if M::MODEL_EXCHANGE => (Kind::ModelExchange, None),
            FMI2_MODEL_EXCHANGE => {
                (Kind::ModelExchange, Some("fmuType ModelExchange is not supported by this FMU".into()))
            }
            other => {
                (Kind::CoSimulation, Some(format!("fmuType {other} is unknown (0 = ModelExchange, 1 = CoSimulation)")))
            }
        };
        // SAFETY: null or NUL-terminated per the contract.
        let args = unsafe {
            Instantiation {
                kind,
                name: string(name),
                token: string(guid),
                resources: string(resources).and_then(|uri| path_of_file_uri(&uri)),
                logging_on: logging_on != 0,
                callback: (logger as usize, functions.componentEnvironment),
                events: Events::default(),
            }
        };
        fmi_core::api::instantiate::<V, M>(func, args, refusal)
    }

    /// fmi2DoStep: a step that would pass a defined stopTime is carried out
    /// up to stopTime and returns fmi2Discard: fmi2LastSuccessfulTime is
    /// then stopTime and fmi2Terminated is true, so the master ends cleanly there.
    pub unsafe fn do_step<V: Version, M: Registered<V>>(
        func: &'static str,
        allowed: Allowed,
        c: *mut c_void,
        t: f64,
        h: f64,
    ) -> Status {
        unsafe {
            guarded::<V, M>(c, func, allowed, |inst| {
                if !inst.step(func, t, h)?.at_stop {
                    return Ok(Status::Ok);
                }
                let stop = inst.time;
                inst.state = State::StepFailed;
                inst.logger.log_with(Status::Discard, || {
                    format!("{func}: a step of {h} from t = {t} would pass stopTime = {stop}; stepped to stopTime")
                });
                Ok(Status::Discard)
            })
        }
    }

    /// fmi2NewDiscreteStates (ME): the model handles the events at the
    /// current time and announces its next time event, if any.
    pub unsafe fn new_discrete_states<V: Version, M: Registered<V>>(
        func: &'static str,
        allowed: Allowed,
        c: *mut c_void,
        info: *mut fmi2EventInfo,
    ) -> Status {
        unsafe {
            call::<V, M>(func, allowed, c, |inst| {
                if info.is_null() {
                    return Err("fmi2EventInfo* is NULL".into());
                }
                let next = inst.model.update_discrete_states();
                let event = fmi2EventInfo {
                    nextEventTimeDefined: next.is_some().into(),
                    nextEventTime: next.unwrap_or(0.0),
                    ..fmi2EventInfo::default()
                };
                write_out(info, event, "fmi2EventInfo*")
            })
        }
    }

    fn status_kind_name(kind: fmi2StatusKind) -> String {
        match kind {
            FMI2_DO_STEP_STATUS => "fmi2DoStepStatus".into(),
            FMI2_PENDING_STATUS => "fmi2PendingStatus".into(),
            FMI2_LAST_SUCCESSFUL_TIME => "fmi2LastSuccessfulTime".into(),
            FMI2_TERMINATED => "fmi2Terminated".into(),
            other => format!("status kind {other}"),
        }
    }

    /// fmi2GetStatus, fmi2GetStringStatus: steps are synchronous, so these
    /// statuses are never defined (fmi2Discard, logged with `when` they would be).
    pub unsafe fn pending_status<V: Version, M: Registered<V>>(
        func: &'static str,
        allowed: Allowed,
        c: *mut c_void,
        kind: fmi2StatusKind,
        when: &'static str,
    ) -> Status {
        unsafe {
            guarded::<V, M>(c, func, allowed, |inst| {
                let what = || format!("{func}: {} is only defined {when}", status_kind_name(kind));
                inst.logger.log_with(Status::Discard, what);
                Ok(Status::Discard)
            })
        }
    }

    /// fmi2GetRealStatus (fmi2LastSuccessfulTime: the instance time),
    /// fmi2GetBooleanStatus (fmi2Terminated: true after a step was cut short
    /// at stopTime), fmi2GetIntegerStatus (none): the status `kind` of type
    /// `ty` if it is `defined`, written by `write`.
    pub unsafe fn typed_status<V: Version, M: Registered<V>>(
        func: &'static str,
        allowed: Allowed,
        c: *mut c_void,
        kind: fmi2StatusKind,
        (defined, ty): (Option<fmi2StatusKind>, &'static str),
        write: impl FnOnce(&Instance<M>) -> Result<(), String>,
    ) -> Status {
        unsafe {
            call::<V, M>(func, allowed, c, |inst| match defined {
                Some(k) if k == kind => write(inst),
                _ => Err(format!("{} is not {ty} status", status_kind_name(kind))),
            })
        }
    }
}

/// Exports every FMI 2.0 function (common, Model Exchange, Co-Simulation) for
/// `$model`: one row per C function, its C arguments and the [`api`]
/// function it calls with its allowed states ([`state`]). Invoke once, in
/// the crate that becomes the FMU's cdylib.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        $crate::fmi_core::export_table! { $crate, $crate::Fmi2, $model, fmi2_exports;
            [fmi2GetTypesPlatform = c"default", fmi2GetVersion = c"2.0"]
            fmi2SetDebugLogging(c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> fmi2Status = set_debug_logging(ANY_BUT_FATAL, c, on != 0, n, cats);
            fmi2Instantiate(name: fmi2String, ty: fmi2Type, guid: fmi2String, resources: fmi2String, functions: *const fmi2CallbackFunctions, _visible: fmi2Boolean, logging_on: fmi2Boolean) -> fmi2Component = instantiate(name, ty, guid, resources, functions, logging_on);
            fmi2FreeInstance(c: fmi2Component) = free_instance(c);
            fmi2SetupExperiment(c: fmi2Component, _tol_defined: fmi2Boolean, _tol: fmi2Real, start: fmi2Real, stop_defined: fmi2Boolean, stop: fmi2Real) -> fmi2Status = call(INSTANTIATED, c, |i| i.setup_experiment(start, (stop_defined != 0).then_some(stop)));
            fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status = enter_initialization_mode(INSTANTIATED, c, None);
            fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status = call(INITIALIZATION, c, |i| i.exit_initialization::<$crate::Fmi2>());
            fmi2Terminate(c: fmi2Component) -> fmi2Status = enter(TERMINATE, c, State::Terminated);
            fmi2Reset(c: fmi2Component) -> fmi2Status = call(ANY_BUT_FATAL, c, |i| { i.reset(); Ok(()) });
            fmi2GetReal(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Real) -> fmi2Status = get_real(GET, c, (vr, n, v, n));
            fmi2GetInteger(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Integer) -> fmi2Status = get_integer(GET, c, (vr, n, v, n));
            fmi2GetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Boolean) -> fmi2Status = get_boolean(GET, c, (vr, n, v, n));
            fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2String) -> fmi2Status = get_string(GET, c, (vr, n, v, n));
            fmi2SetReal(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Real) -> fmi2Status = set_real(SET_REAL, c, (vr, n, v, n));
            fmi2SetInteger(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Integer) -> fmi2Status = set_integer(SET_OTHER, c, (vr, n, v, n));
            fmi2SetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Boolean) -> fmi2Status = set_boolean(SET_OTHER, c, (vr, n, v, n));
            fmi2SetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2String) -> fmi2Status = set_string(SET_OTHER, c, (vr, n, v, n));
            fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status = get_fmu_state(ANY_BUT_FATAL, c, s);
            fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status = set_fmu_state(ANY_BUT_FATAL, c, s);
            fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status = free_fmu_state(ANY_BUT_FATAL, c, s);
            fmi2SerializedFMUstateSize(c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> fmi2Status = serialized_fmu_state_size(ANY_BUT_FATAL, c, s, size);
            fmi2SerializeFMUstate(c: fmi2Component, s: fmi2FMUstate, bytes: *mut fmi2Byte, n: usize) -> fmi2Status = serialize_fmu_state(ANY_BUT_FATAL, c, s, bytes.cast(), n);
            fmi2DeSerializeFMUstate(c: fmi2Component, bytes: *const fmi2Byte, n: usize, s: *mut fmi2FMUstate) -> fmi2Status = deserialize_fmu_state(ANY_BUT_FATAL, c, bytes.cast(), n, s);
            fmi2GetDirectionalDerivative(c: fmi2Component, unknown: *const fmi2ValueReference, n_unknown: usize, known: *const fmi2ValueReference, n_known: usize, dv_known: *const fmi2Real, dv_unknown: *mut fmi2Real) -> fmi2Status = derivative(GET, c, false, (unknown, n_unknown, known, n_known), (dv_known, n_known, dv_unknown, n_unknown), ["vUnknown_ref[]", "vKnown_ref[]", "dvKnown[]", "dvUnknown[]"]);
            fmi2SetRealInputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, order: *const fmi2Integer, v: *const fmi2Real) -> fmi2Status = set_input_derivatives(SET_INPUT_DERIVATIVES, c, (vr, n, order, v));
            fmi2GetRealOutputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, order: *const fmi2Integer, v: *mut fmi2Real) -> fmi2Status = get_output_derivatives(GET_OUTPUT_DERIVATIVES, c, (vr, n, order), v, n);
            fmi2EnterEventMode(c: fmi2Component) -> fmi2Status = enter(ENTER_EVENT_MODE, c, State::EventMode);
            fmi2NewDiscreteStates(c: fmi2Component, info: *mut fmi2EventInfo) -> fmi2Status = new_discrete_states(NEW_DISCRETE_STATES, c, info);
            fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status = enter(ENTER_CONTINUOUS_TIME_MODE, c, State::ContinuousTimeMode);
            fmi2CompletedIntegratorStep(c: fmi2Component, _no_prior: fmi2Boolean, enter_event_mode: *mut fmi2Boolean, terminate: *mut fmi2Boolean) -> fmi2Status = completed_integrator_step(COMPLETED_INTEGRATOR_STEP, c, enter_event_mode, terminate);
            fmi2SetTime(c: fmi2Component, t: fmi2Real) -> fmi2Status = call(SET_TIME, c, |i| i.set_time(t));
            fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, n: usize) -> fmi2Status = set_continuous_states(SET_CONTINUOUS_STATES, c, x, n, ("x[]", "nx"));
            fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, n: usize) -> fmi2Status = get_vector(GET_CONTINUOUS_STATES, c, (States, "x[]", "nx"), x, n);
            fmi2GetDerivatives(c: fmi2Component, dx: *mut fmi2Real, n: usize) -> fmi2Status = get_vector(GET_DERIVATIVES, c, (Derivatives, "derivatives[]", "nx"), dx, n);
            fmi2GetEventIndicators(c: fmi2Component, z: *mut fmi2Real, n: usize) -> fmi2Status = get_vector(GET_CONTINUOUS_STATES, c, (EventIndicators, "eventIndicators[]", "ni"), z, n);
            fmi2GetNominalsOfContinuousStates(c: fmi2Component, x: *mut fmi2Real, n: usize) -> fmi2Status = get_vector(GET_NOMINALS, c, (Nominals, "x_nominal[]", "nx"), x, n);
            fmi2DoStep(c: fmi2Component, t: fmi2Real, h: fmi2Real, _no_prior: fmi2Boolean) -> fmi2Status = do_step(DO_STEP, c, t, h);
            fmi2CancelStep(c: fmi2Component) -> fmi2Status = call(CANCEL_STEP, c, |_| Ok(()));
            fmi2GetStatus(c: fmi2Component, kind: fmi2StatusKind, _v: *mut fmi2Status) -> fmi2Status = pending_status(GET_STATUS, c, kind, "after fmi2DoStep returned fmi2Pending");
            fmi2GetRealStatus(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Real) -> fmi2Status = typed_status(GET_STATUS, c, kind, (Some(FMI2_LAST_SUCCESSFUL_TIME), "a Real"), |i| write_out(v, i.time, "value"));
            fmi2GetIntegerStatus(c: fmi2Component, kind: fmi2StatusKind, _v: *mut fmi2Integer) -> fmi2Status = typed_status(GET_STATUS, c, kind, (None, "an Integer"), |_| Ok(()));
            fmi2GetBooleanStatus(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Boolean) -> fmi2Status = typed_status(GET_STATUS, c, kind, (Some(FMI2_TERMINATED), "a Boolean"), |i| write_out(v, (i.state == State::StepFailed).into(), "value"));
            fmi2GetStringStatus(c: fmi2Component, kind: fmi2StatusKind, _v: *mut fmi2String) -> fmi2Status = pending_status(GET_STATUS, c, kind, "for asynchronous steps");
        }
    };
}
