//! The FMI 2.0 functions, generic over the model. Each turns its C
//! arguments into safe values and runs inside [`guarded`].

use super::fmu_state::{self, FmuState};
use super::guard::{guarded, slice_in, slice_out, str_arg, write_out};
use super::instance::Instance;
use super::logger::Logger;
use super::registry::{self, Refusal, Registered, SlotExt};
use super::state::{self, Kind};
use super::types::*;
use std::panic::{AssertUnwindSafe, catch_unwind};

const OK: Result<fmi2Status, String> = Ok(fmi2Status::fmi2OK);

/// fmi2GetTypesPlatform.
pub fn types_platform() -> *const fmi2Char {
    c"default".as_ptr()
}

/// fmi2GetVersion.
pub fn version() -> *const fmi2Char {
    c"2.0".as_ptr()
}

/// fmi2Instantiate: NULL (with a log call where a logger exists) for a wrong
/// GUID, an unknown fmuType (or Model Exchange when the XML does not declare
/// it), an empty name or missing callbacks.
///
/// # Safety
/// Pointer arguments must be null or valid per the FMI 2.0 standard.
pub unsafe fn instantiate<M: Registered>(
    name: fmi2String,
    ty: fmi2Type,
    guid: fmi2String,
    resources: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let made = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: null or valid per the contract.
        let functions = unsafe { functions.as_ref() }?;
        functions.logger?;
        // SAFETY: null or NUL-terminated per the contract.
        let (name, guid, resources) = unsafe { (str_arg(name), str_arg(guid), str_arg(resources)) };
        let shown = name.as_deref().unwrap_or("");
        let logger =
            Logger::new(functions.logger, functions.componentEnvironment, shown, M::LOG_CATEGORIES, logging_on != 0);
        let refuse = |reason: String| {
            logger.log(fmi2Status::fmi2Error, &format!("fmi2Instantiate: {reason}"));
            None
        };
        if shown.is_empty() {
            return refuse("instanceName is NULL or empty".into());
        }
        let kind = match ty {
            FMI2_CO_SIMULATION => Kind::CoSimulation,
            FMI2_MODEL_EXCHANGE if M::MODEL_EXCHANGE => Kind::ModelExchange,
            FMI2_MODEL_EXCHANGE => return refuse("fmuType ModelExchange is not supported by this FMU".into()),
            other => return refuse(format!("fmuType {other} is unknown (0 = ModelExchange, 1 = CoSimulation)")),
        };
        match guid.as_deref() {
            Some(g) if g == M::GUID => {}
            other => {
                return refuse(format!("GUID {:?} does not match this FMU's {}", other.unwrap_or("(NULL)"), M::GUID));
            }
        }
        let mut inst = Instance::<M>::new(kind, logger, resources.map(|r| r.into_owned()));
        inst.load_start_values();
        match registry::register(Box::new(inst), functions.logger, functions.componentEnvironment, shown) {
            Ok(c) => {
                // SAFETY: any component is allowed; this one was just registered.
                unsafe {
                    guarded::<M>(c, "fmi2Instantiate", state::ANY_BUT_FATAL, |i| {
                        i.logger.log(fmi2Status::fmi2OK, "instantiated");
                        OK
                    })
                };
                Some(c)
            }
            Err(inst) => {
                let reason =
                    format!("fmi2Instantiate: {} instances are alive, the most this FMU holds", registry::SLOTS);
                inst.logger.log(fmi2Status::fmi2Error, &reason);
                None
            }
        }
    }));
    made.ok().flatten().unwrap_or(std::ptr::null_mut())
}

/// fmi2FreeInstance, with every FMU state of the instance the master has
/// not freed. NULL, a foreign, bogus or already freed component does
/// nothing (see [`registry`]); an instance in a call on another thread is
/// not freed (logged).
///
/// # Safety
/// None for `c`, which may be any value.
pub unsafe fn free_instance<M: Registered>(c: fmi2Component) {
    let Some(slot) = registry::slot_of::<M>(c) else { return };
    let _ = catch_unwind(AssertUnwindSafe(|| match slot.try_hold::<M>() {
        Ok(held) => {
            // SAFETY: `enter` checked the model; the states are FmuState<M>.
            let left = registry::states::<M>().free_all(slot.instance_id());
            // SAFETY: as above.
            let inst = unsafe { registry::unregister::<M>(slot, held) };
            if left > 0 {
                inst.logger.log_with(fmi2Status::fmi2OK, || {
                    format!(
                        "fmi2FreeInstance: {left} FMU state(s) not freed by fmi2FreeFMUstate freed with the instance"
                    )
                });
            }
            drop(inst);
        }
        Err(Refusal::InUse) => slot.log_in_use("fmi2FreeInstance"),
        Err(Refusal::Unknown) => {}
    }));
}

/// fmi2SetDebugLogging.
///
/// # Safety
/// See [`guarded`]; `cats` must point to `n` C strings when `n > 0`.
pub unsafe fn set_debug_logging<M: Registered>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    cats: *const fmi2String,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2SetDebugLogging", state::ANY_BUT_FATAL, |inst| {
            let ptrs = slice_in(cats, n, "categories[]")?;
            let mut names = Vec::with_capacity(n);
            for (i, p) in ptrs.iter().enumerate() {
                names.push(str_arg(*p).ok_or_else(|| format!("categories[{i}] is NULL"))?);
            }
            let names: Vec<&str> = names.iter().map(|s| s.as_ref()).collect();
            inst.logger.set_debug_logging(on != 0, &names)?;
            OK
        })
    }
}

/// fmi2SetupExperiment (the tolerance is passed to no model: the trait has none).
///
/// # Safety
/// See [`guarded`].
pub unsafe fn setup_experiment<M: Registered>(
    c: fmi2Component,
    _tol_defined: fmi2Boolean,
    _tol: fmi2Real,
    start: fmi2Real,
    stop_defined: fmi2Boolean,
    stop: fmi2Real,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2SetupExperiment", state::INSTANTIATED, |inst| {
            inst.setup_experiment(start, (stop_defined != 0).then_some(stop))?;
            OK
        })
    }
}

/// fmi2EnterInitializationMode.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn enter_initialization_mode<M: Registered>(c: fmi2Component) -> fmi2Status {
    unsafe { guarded::<M>(c, "fmi2EnterInitializationMode", state::INSTANTIATED, |i| i.enter_initialization().and(OK)) }
}

/// fmi2ExitInitializationMode.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn exit_initialization_mode<M: Registered>(c: fmi2Component) -> fmi2Status {
    unsafe { guarded::<M>(c, "fmi2ExitInitializationMode", state::INITIALIZATION, |i| i.exit_initialization().and(OK)) }
}

/// fmi2Terminate.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn terminate<M: Registered>(c: fmi2Component) -> fmi2Status {
    unsafe { guarded::<M>(c, "fmi2Terminate", state::TERMINATE, |i| i.terminate().and(OK)) }
}

/// fmi2Reset.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn reset<M: Registered>(c: fmi2Component) -> fmi2Status {
    unsafe { guarded::<M>(c, "fmi2Reset", state::ANY_BUT_FATAL, |i| i.reset().and(OK)) }
}

/// fmi2GetReal.
///
/// # Safety
/// See [`guarded`]; `vr` and `v` must hold `n` elements.
pub unsafe fn get_real<M: Registered>(c: fmi2Component, vr: *const u32, n: usize, v: *mut f64) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetReal", state::GET, |inst| {
            inst.get_real(slice_in(vr, n, "vr[]")?, slice_out(v, n, "value[]")?)?;
            OK
        })
    }
}

/// fmi2SetReal: every value checked before any is applied.
///
/// # Safety
/// See [`guarded`]; `vr` and `v` must hold `n` elements.
pub unsafe fn set_real<M: Registered>(c: fmi2Component, vr: *const u32, n: usize, v: *const f64) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2SetReal", state::SET_REAL, |inst| {
            inst.set_real(slice_in(vr, n, "vr[]")?, slice_in(v, n, "value[]")?)?;
            OK
        })
    }
}

/// fmi2GetInteger.
///
/// # Safety
/// See [`guarded`]; `vr` and `v` must hold `n` elements.
pub unsafe fn get_integer<M: Registered>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    v: *mut fmi2Integer,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetInteger", state::GET, |inst| {
            inst.get_integer(slice_in(vr, n, "vr[]")?, slice_out(v, n, "value[]")?)?;
            OK
        })
    }
}

/// fmi2SetInteger.
///
/// # Safety
/// See [`guarded`]; `vr` and `v` must hold `n` elements.
pub unsafe fn set_integer<M: Registered>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    v: *const fmi2Integer,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2SetInteger", state::SET_OTHER, |inst| {
            inst.set_integer(slice_in(vr, n, "vr[]")?, slice_in(v, n, "value[]")?)?;
            OK
        })
    }
}

/// fmi2GetBoolean.
///
/// # Safety
/// See [`guarded`]; `vr` and `v` must hold `n` elements.
pub unsafe fn get_boolean<M: Registered>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    v: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetBoolean", state::GET, |inst| {
            let vr = slice_in(vr, n, "vr[]")?;
            let out = slice_out(v, n, "value[]")?;
            for (r, o) in vr.iter().zip(out.iter_mut()) {
                *o = if inst.model.get_boolean(*r)? { FMI2_TRUE } else { FMI2_FALSE };
            }
            OK
        })
    }
}

/// fmi2SetBoolean (any non-zero value is true).
///
/// # Safety
/// See [`guarded`]; `vr` and `v` must hold `n` elements.
pub unsafe fn set_boolean<M: Registered>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    v: *const fmi2Boolean,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2SetBoolean", state::SET_OTHER, |inst| {
            let vr = slice_in(vr, n, "vr[]")?;
            let values: Vec<bool> = slice_in(v, n, "value[]")?.iter().map(|b| *b != 0).collect();
            inst.set_boolean(vr, &values)?;
            OK
        })
    }
}

/// fmi2GetString.
///
/// # Safety
/// See [`guarded`]; `vr` and `v` must hold `n` elements.
pub unsafe fn get_string<M: Registered>(c: fmi2Component, vr: *const u32, n: usize, v: *mut fmi2String) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetString", state::GET, |inst| {
            let vr = slice_in(vr, n, "vr[]")?;
            let out = slice_out(v, n, "value[]")?;
            for (r, o) in vr.iter().zip(out.iter_mut()) {
                *o = inst.model.get_string(*r)?.as_ptr();
            }
            OK
        })
    }
}

/// fmi2SetString.
///
/// # Safety
/// See [`guarded`]; `vr` and `v` must hold `n` elements.
pub unsafe fn set_string<M: Registered>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    v: *const fmi2String,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2SetString", state::SET_OTHER, |inst| {
            let vr = slice_in(vr, n, "vr[]")?;
            let mut values = Vec::with_capacity(n);
            for (i, p) in slice_in(v, n, "value[]")?.iter().enumerate() {
                values.push(str_arg(*p).ok_or_else(|| format!("value[{i}] is NULL"))?);
            }
            let values: Vec<&str> = values.iter().map(|s| s.as_ref()).collect();
            inst.set_string(vr, &values)?;
            OK
        })
    }
}

// FMU states: handles are tokens of the state table (`registry`), never
// dereferenced. Any live instance of this FMU may use any live state of it
// (restore, serialize, overwrite, free); a state not freed by
// fmi2FreeFMUstate is freed with the instance that created it.

/// fmi2GetFMUstate: a new state, or the instance's own state `*s` overwritten.
///
/// # Safety
/// See [`guarded`]; `s` must be writable (NULL, state handles and other
/// values that cannot be an address are refused).
pub unsafe fn get_fmu_state<M: Registered>(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetFMUstate", state::ANY_BUT_FATAL, |inst| {
            let slot = registry::states::<M>().place(s)?;
            registry::states::<M>().store(inst.id, slot, FmuState::new(inst.save()))?;
            OK
        })
    }
}

/// fmi2SetFMUstate: a live state of any instance of this FMU (of the same
/// interface type).
///
/// # Safety
/// See [`guarded`]; `s` may be any value.
pub unsafe fn set_fmu_state<M: Registered>(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2SetFMUstate", state::ANY_BUT_FATAL, |inst| {
            let saved = registry::states::<M>().with(s, |st| Ok(st.saved.clone()))?;
            inst.restore(&saved)?;
            inst.logger.log_with(fmi2Status::fmi2OK, || format!("FMU state restored (t = {})", inst.time));
            OK
        })
    }
}

/// fmi2FreeFMUstate (`*s` NULL is allowed and does nothing): a live state
/// of any instance of this FMU. The live state passed itself instead of its
/// address (fmusim 0.0.39) is freed with fmi2Warning.
///
/// # Safety
/// See [`guarded`] and [`get_fmu_state`].
pub unsafe fn free_fmu_state<M: Registered>(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2FreeFMUstate", state::ANY_BUT_FATAL, |inst| match registry::states::<M>().free_at(s)? {
            None => OK,
            Some(warning) => {
                inst.logger.log(fmi2Status::fmi2Warning, &format!("fmi2FreeFMUstate: {warning}"));
                Ok(fmi2Status::fmi2Warning)
            }
        })
    }
}

/// fmi2SerializedFMUstateSize (a live state of any instance of this FMU).
///
/// # Safety
/// See [`guarded`]; `s` may be any value; `size` must be writable.
pub unsafe fn serialized_fmu_state_size<M: Registered>(
    c: fmi2Component,
    s: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2SerializedFMUstateSize", state::ANY_BUT_FATAL, |_| {
            let n = registry::states::<M>().with(s, |st| Ok(fmu_state::serialize(&st.saved, M::GUID)?.len()))?;
            write_out(size, n, "size")?;
            OK
        })
    }
}

/// fmi2SerializeFMUstate: `n` must be at least the size reported.
///
/// # Safety
/// See [`guarded`]; `s` may be any value; `bytes` must hold `n` bytes.
pub unsafe fn serialize_fmu_state<M: Registered>(
    c: fmi2Component,
    s: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    n: usize,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2SerializeFMUstate", state::ANY_BUT_FATAL, |_| {
            let data = registry::states::<M>().with(s, |st| fmu_state::serialize(&st.saved, M::GUID))?;
            if n < data.len() {
                return Err(format!("size = {n} is too small; fmi2SerializedFMUstateSize gives {}", data.len()));
            }
            let out = slice_out(bytes.cast::<u8>(), data.len(), "serializedState")?;
            out.copy_from_slice(&data);
            OK
        })
    }
}

/// fmi2DeSerializeFMUstate: checks the bytes completely; on any problem
/// nothing is allocated and `*s` is untouched.
///
/// # Safety
/// See [`guarded`] and [`get_fmu_state`]; `bytes` must hold `n` bytes.
pub unsafe fn deserialize_fmu_state<M: Registered>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    n: usize,
    s: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2DeSerializeFMUstate", state::ANY_BUT_FATAL, |inst| {
            let slot = registry::states::<M>().place(s)?;
            let data = slice_in(bytes.cast::<u8>(), n, "serializedState")?;
            let saved = fmu_state::deserialize::<M::Snapshot>(data, M::GUID)?;
            saved.check()?;
            M::check_snapshot(&saved.model, !saved.state.may_be_uninitialized())?;
            registry::states::<M>().store(inst.id, slot, FmuState::new(saved))?;
            OK
        })
    }
}

/// fmi2DoStep.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn do_step<M: Registered>(c: fmi2Component, t: fmi2Real, h: fmi2Real, _no_prior: fmi2Boolean) -> fmi2Status {
    unsafe { guarded::<M>(c, "fmi2DoStep", state::DO_STEP, |inst| inst.do_step(t, h)) }
}

/// fmi2CancelStep: there is never an asynchronous step to cancel.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn cancel_step<M: Registered>(c: fmi2Component) -> fmi2Status {
    unsafe { guarded::<M>(c, "fmi2CancelStep", state::CANCEL_STEP, |_| OK) }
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

/// fmi2GetStatus: steps are synchronous, so no step status exists (fmi2Discard).
///
/// # Safety
/// See [`guarded`].
pub unsafe fn get_status<M: Registered>(c: fmi2Component, kind: fmi2StatusKind, _v: *mut fmi2Status) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetStatus", state::GET_STATUS, |inst| {
            inst.logger.log_with(fmi2Status::fmi2Discard, || {
                format!(
                    "fmi2GetStatus: {} is only defined after fmi2DoStep returned fmi2Pending",
                    status_kind_name(kind)
                )
            });
            Ok(fmi2Status::fmi2Discard)
        })
    }
}

/// fmi2GetRealStatus: fmi2LastSuccessfulTime is the instance time.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn get_real_status<M: Registered>(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Real) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetRealStatus", state::GET_STATUS, |inst| {
            if kind != FMI2_LAST_SUCCESSFUL_TIME {
                return Err(format!("{} is not a Real status", status_kind_name(kind)));
            }
            write_out(v, inst.time, "value")?;
            OK
        })
    }
}

/// fmi2GetIntegerStatus: no Integer status is defined by FMI 2.0.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn get_integer_status<M: Registered>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _v: *mut fmi2Integer,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetIntegerStatus", state::GET_STATUS, |_| {
            Err(format!("{} is not an Integer status", status_kind_name(kind)))
        })
    }
}

/// fmi2GetBooleanStatus: fmi2Terminated is true after a step was cut short
/// at stopTime (fmi2Discard), else false.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn get_boolean_status<M: Registered>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    v: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetBooleanStatus", state::GET_STATUS, |inst| {
            if kind != FMI2_TERMINATED {
                return Err(format!("{} is not a Boolean status", status_kind_name(kind)));
            }
            write_out(v, if inst.wants_to_terminate() { FMI2_TRUE } else { FMI2_FALSE }, "value")?;
            OK
        })
    }
}

/// fmi2GetStringStatus: fmi2PendingStatus only exists for asynchronous steps.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn get_string_status<M: Registered>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    _v: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetStringStatus", state::GET_STATUS, |inst| {
            inst.logger.log_with(fmi2Status::fmi2Discard, || {
                format!("fmi2GetStringStatus: {} is only defined for asynchronous steps", status_kind_name(kind))
            });
            Ok(fmi2Status::fmi2Discard)
        })
    }
}

/// fmi2GetDirectionalDerivative: the model's partial derivatives of outputs
/// (and, in ME, state derivatives) with respect to inputs and states.
///
/// # Safety
/// See [`guarded`]; the arrays must hold the given numbers of elements.
pub unsafe fn get_directional_derivative<M: Registered>(
    c: fmi2Component,
    unknown: *const u32,
    n_unknown: usize,
    known: *const u32,
    n_known: usize,
    dv_known: *const f64,
    dv_unknown: *mut f64,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetDirectionalDerivative", state::GET, |inst| {
            let unknown = slice_in(unknown, n_unknown, "vUnknown_ref[]")?;
            let known = slice_in(known, n_known, "vKnown_ref[]")?;
            let dv_known = slice_in(dv_known, n_known, "dvKnown[]")?;
            if let Some((i, v)) = dv_known.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(format!("dvKnown[{i}] = {v} must be finite"));
            }
            let dv_unknown = slice_out(dv_unknown, n_unknown, "dvUnknown[]")?;
            inst.directional_derivative(unknown, known, dv_known, dv_unknown)?;
            OK
        })
    }
}

/// fmi2SetRealInputDerivatives (CS, order 1 only).
///
/// # Safety
/// See [`guarded`]; the arrays must hold `n` elements.
pub unsafe fn set_real_input_derivatives<M: Registered>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    order: *const fmi2Integer,
    v: *const f64,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2SetRealInputDerivatives", state::SET_INPUT_DERIVATIVES, |inst| {
            inst.set_input_derivatives(
                slice_in(vr, n, "vr[]")?,
                slice_in(order, n, "order[]")?,
                slice_in(v, n, "value[]")?,
            )?;
            OK
        })
    }
}

/// fmi2GetRealOutputDerivatives (CS, orders 1 and 2).
///
/// # Safety
/// See [`guarded`]; the arrays must hold `n` elements.
pub unsafe fn get_real_output_derivatives<M: Registered>(
    c: fmi2Component,
    vr: *const u32,
    n: usize,
    order: *const fmi2Integer,
    v: *mut f64,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetRealOutputDerivatives", state::GET_OUTPUT_DERIVATIVES, |inst| {
            inst.get_output_derivatives(
                slice_in(vr, n, "vr[]")?,
                slice_in(order, n, "order[]")?,
                slice_out(v, n, "value[]")?,
            )?;
            OK
        })
    }
}

/// fmi2EnterEventMode (ME).
///
/// # Safety
/// See [`guarded`].
pub unsafe fn enter_event_mode<M: Registered>(c: fmi2Component) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2EnterEventMode", state::ENTER_EVENT_MODE, |inst| {
            inst.state = state::State::EventMode;
            OK
        })
    }
}

/// fmi2NewDiscreteStates (ME): the model handles the events at the current
/// time and announces its next time event, if any.
///
/// # Safety
/// See [`guarded`]; `info` must be writable.
pub unsafe fn new_discrete_states<M: Registered>(c: fmi2Component, info: *mut fmi2EventInfo) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2NewDiscreteStates", state::NEW_DISCRETE_STATES, |inst| {
            if info.is_null() {
                return Err("fmi2EventInfo* is NULL".into());
            }
            let next = inst.model.update_discrete_states();
            let event = fmi2EventInfo {
                nextEventTimeDefined: if next.is_some() { FMI2_TRUE } else { FMI2_FALSE },
                nextEventTime: next.unwrap_or(0.0),
                ..fmi2EventInfo::default()
            };
            write_out(info, event, "fmi2EventInfo*")?;
            OK
        })
    }
}

/// fmi2EnterContinuousTimeMode (ME).
///
/// # Safety
/// See [`guarded`].
pub unsafe fn enter_continuous_time_mode<M: Registered>(c: fmi2Component) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2EnterContinuousTimeMode", state::ENTER_CONTINUOUS_TIME_MODE, |inst| {
            inst.state = state::State::ContinuousTimeMode;
            OK
        })
    }
}

/// fmi2CompletedIntegratorStep (ME): asks for event mode when the model
/// finds a state event the master did not locate; never asks to stop.
///
/// # Safety
/// See [`guarded`]; the out-pointers must be writable.
pub unsafe fn completed_integrator_step<M: Registered>(
    c: fmi2Component,
    _no_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2CompletedIntegratorStep", state::COMPLETED_INTEGRATOR_STEP, |inst| {
            // Both checked before the model sees the step: a refused call changes nothing.
            if enter_event_mode.is_null() {
                return Err("enterEventMode* is NULL".into());
            }
            if terminate.is_null() {
                return Err("terminateSimulation* is NULL".into());
            }
            let event = inst.model.completed_integrator_step();
            if let Some(why) = &event {
                inst.logger
                    .log(fmi2Status::fmi2OK, &format!("fmi2CompletedIntegratorStep: {why}: enterEventMode = true"));
            }
            write_out(enter_event_mode, if event.is_some() { FMI2_TRUE } else { FMI2_FALSE }, "enterEventMode*")?;
            write_out(terminate, FMI2_FALSE, "terminateSimulation*")?;
            OK
        })
    }
}

/// fmi2SetTime (ME).
///
/// # Safety
/// See [`guarded`].
pub unsafe fn set_time<M: Registered>(c: fmi2Component, t: f64) -> fmi2Status {
    unsafe { guarded::<M>(c, "fmi2SetTime", state::SET_TIME, |inst| inst.set_time(t).and(OK)) }
}

/// fmi2SetContinuousStates (ME): checked completely before any is applied.
///
/// # Safety
/// See [`guarded`]; `x` must hold `n` elements.
pub unsafe fn set_continuous_states<M: Registered>(c: fmi2Component, x: *const f64, n: usize) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2SetContinuousStates", state::SET_CONTINUOUS_STATES, |inst| {
            inst.check_state_count(n, "x[]")?;
            let x = slice_in(x, n, "x[]")?;
            inst.model.check_states(x)?;
            inst.model.set_states(x);
            OK
        })
    }
}

/// fmi2GetContinuousStates (ME).
///
/// # Safety
/// See [`guarded`]; `x` must hold `n` elements.
pub unsafe fn get_continuous_states<M: Registered>(c: fmi2Component, x: *mut f64, n: usize) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetContinuousStates", state::GET_CONTINUOUS_STATES, |inst| {
            inst.check_state_count(n, "x[]")?;
            inst.model.get_states(slice_out(x, n, "x[]")?);
            OK
        })
    }
}

/// fmi2GetDerivatives (ME).
///
/// # Safety
/// See [`guarded`]; `dx` must hold `n` elements.
pub unsafe fn get_derivatives<M: Registered>(c: fmi2Component, dx: *mut f64, n: usize) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetDerivatives", state::GET_DERIVATIVES, |inst| {
            inst.check_state_count(n, "derivatives[]")?;
            inst.model.get_derivatives(slice_out(dx, n, "derivatives[]")?);
            OK
        })
    }
}

/// fmi2GetEventIndicators (ME): `n` must be numberOfEventIndicators.
///
/// # Safety
/// See [`guarded`]; `z` must hold `n` elements.
pub unsafe fn get_event_indicators<M: Registered>(c: fmi2Component, z: *mut f64, n: usize) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetEventIndicators", state::GET_CONTINUOUS_STATES, |inst| {
            if n != M::NUMBER_OF_EVENT_INDICATORS {
                return Err(format!("ni = {n}, but the model has {} event indicators", M::NUMBER_OF_EVENT_INDICATORS));
            }
            inst.model.get_event_indicators(slice_out(z, n, "eventIndicators[]")?);
            OK
        })
    }
}

/// fmi2GetNominalsOfContinuousStates (ME).
///
/// # Safety
/// See [`guarded`]; `x` must hold `n` elements.
pub unsafe fn get_nominals_of_continuous_states<M: Registered>(c: fmi2Component, x: *mut f64, n: usize) -> fmi2Status {
    unsafe {
        guarded::<M>(c, "fmi2GetNominalsOfContinuousStates", state::GET_NOMINALS, |inst| {
            inst.check_state_count(n, "x_nominal[]")?;
            inst.model.get_nominals(slice_out(x, n, "x_nominal[]")?);
            OK
        })
    }
}
