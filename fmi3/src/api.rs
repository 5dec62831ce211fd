//! The FMI 3.0 functions, generic over the model. Each turns its C
//! arguments into safe values and runs inside [`guarded`].

use super::fmu_state::{self, FmuState};
use super::guard::{check_counts, guarded, slice_in, slice_out, str_arg, write_out};
use super::instance::{CoSimulationSetup, Instance};
use super::logger::Logger;
use super::registry::{self, Refusal, Registered, SlotExt};
use super::state::{self, Kind, State};
use super::types::*;
use std::panic::{AssertUnwindSafe, catch_unwind};

const OK: Result<fmi3Status, String> = Ok(fmi3Status::fmi3OK);

/// fmi3GetVersion.
pub fn version() -> *const fmi3Char {
    c"3.0".as_ptr()
}

/// The shared part of the instantiation functions: NULL (with a log call
/// where a logger exists) for a wrong instantiation token, an interface type
/// the model does not declare or an empty name.
///
/// # Safety
/// Pointer arguments must be null or valid per the FMI 3.0 standard.
#[allow(clippy::too_many_arguments)]
unsafe fn instantiate<M: Registered>(
    func: &'static str,
    kind: Kind,
    name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    cs: CoSimulationSetup,
) -> fmi3Instance {
    let made = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: null or NUL-terminated per the contract.
        let (name, token, resources) = unsafe { (str_arg(name), str_arg(token), str_arg(resource_path)) };
        let shown = name.as_deref().unwrap_or("");
        let logger = Logger::new(log_message, env, shown, M::LOG_CATEGORIES, logging_on != 0);
        let refuse = |reason: String| {
            logger.log(fmi3Status::fmi3Error, &format!("{func}: {reason}"));
            None
        };
        if shown.trim().is_empty() {
            return refuse("instanceName is NULL or empty".into());
        }
        if kind == Kind::ModelExchange && !M::MODEL_EXCHANGE {
            return refuse("this FMU does not declare Model Exchange".into());
        }
        match token.as_deref() {
            Some(g) if g == M::GUID => {}
            other => {
                let given = other.unwrap_or("(NULL)");
                return refuse(format!("instantiationToken {given:?} does not match this FMU's {}", M::GUID));
            }
        }
        let mut inst = Instance::<M>::new(kind, logger, resources.map(|r| r.into_owned()), cs);
        inst.load_start_values();
        match registry::register(Box::new(inst), log_message, env, shown) {
            Ok(c) => {
                // SAFETY: any instance pointer is allowed; this one was just registered.
                unsafe {
                    guarded::<M>(c, func, state::ANY_BUT_FATAL, |i| {
                        i.logger.log(fmi3Status::fmi3OK, "instantiated");
                        OK
                    })
                };
                Some(c)
            }
            Err(inst) => {
                let reason = format!("{func}: {} instances are alive, the most this FMU holds", registry::SLOTS);
                inst.logger.log(fmi3Status::fmi3Error, &reason);
                None
            }
        }
    }));
    made.ok().flatten().unwrap_or(std::ptr::null_mut())
}

/// fmi3InstantiateModelExchange.
///
/// # Safety
/// Pointer arguments must be null or valid per the FMI 3.0 standard.
pub unsafe fn instantiate_model_exchange<M: Registered>(
    name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let cs = CoSimulationSetup::default();
    let func = "fmi3InstantiateModelExchange";
    unsafe { instantiate::<M>(func, Kind::ModelExchange, name, token, resource_path, logging_on, env, log_message, cs) }
}

/// fmi3InstantiateCoSimulation. Intermediate variables cannot be required:
/// no variable has intermediateUpdate = true.
///
/// # Safety
/// Pointer arguments must be null or valid per the FMI 3.0 standard.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Registered>(
    name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    early_return_allowed: fmi3Boolean,
    _required: *const fmi3ValueReference,
    n_required: usize,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let func = "fmi3InstantiateCoSimulation";
    if n_required > 0 {
        // SAFETY: null or NUL-terminated per the contract.
        let shown = unsafe { str_arg(name) }.unwrap_or_default().into_owned();
        let logger = Logger::new(log_message, env, &shown, M::LOG_CATEGORIES, true);
        let why = format!(
            "{func}: nRequiredIntermediateVariables = {n_required}, but no variable is an intermediate variable"
        );
        logger.log(fmi3Status::fmi3Error, &why);
        return std::ptr::null_mut();
    }
    // hasEventMode is declared for a model with event indicators
    // (xtask/src/fmi3_xml.rs); without it eventModeUsed must be false.
    if event_mode_used != 0 && M::NUMBER_OF_EVENT_INDICATORS == 0 {
        // SAFETY: null or NUL-terminated per the contract.
        let shown = unsafe { str_arg(name) }.unwrap_or_default().into_owned();
        let logger = Logger::new(log_message, env, &shown, M::LOG_CATEGORIES, true);
        logger.log(
            fmi3Status::fmi3Error,
            &format!("{func}: eventModeUsed = true, but the FMU declares hasEventMode = false"),
        );
        return std::ptr::null_mut();
    }
    let cs = CoSimulationSetup {
        event_mode_used: event_mode_used != 0,
        early_return_allowed: early_return_allowed != 0,
        intermediate_update,
        env,
    };
    unsafe { instantiate::<M>(func, Kind::CoSimulation, name, token, resource_path, logging_on, env, log_message, cs) }
}

/// fmi3InstantiateScheduledExecution: not declared, always NULL.
///
/// # Safety
/// Pointer arguments must be null or valid per the FMI 3.0 standard.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_scheduled_execution<M: Registered>(
    name: fmi3String,
    _token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    _logging_on: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _clock_update: fmi3ClockUpdateCallback,
    _lock: fmi3PreemptionCallback,
    _unlock: fmi3PreemptionCallback,
) -> fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: null or NUL-terminated per the contract.
        let shown = unsafe { str_arg(name) }.unwrap_or_default().into_owned();
        let logger = Logger::new(log_message, env, &shown, M::LOG_CATEGORIES, true);
        logger.log(
            fmi3Status::fmi3Error,
            "fmi3InstantiateScheduledExecution: this FMU does not declare Scheduled Execution",
        );
    }));
    std::ptr::null_mut()
}

/// fmi3FreeInstance, with every FMU state of the instance the importer
/// has not freed. NULL, a foreign, bogus or already freed instance pointer
/// does nothing (see [`registry`]); an instance in a call (on another
/// thread, or from its intermediate-update callback) is not freed (logged).
///
/// # Safety
/// None for `c`, which may be any value.
pub unsafe fn free_instance<M: Registered>(c: fmi3Instance) {
    let Some(slot) = registry::slot_of::<M>(c) else { return };
    let _ = catch_unwind(AssertUnwindSafe(|| match slot.try_hold::<M>() {
        Ok(held) => {
            // SAFETY: the tag checked the model; the states are FmuState<M>.
            let left = registry::states::<M>().free_all(slot.instance_id());
            // SAFETY: as above.
            let inst = unsafe { registry::unregister::<M>(slot, held) };
            if left > 0 {
                inst.logger.log_with(fmi3Status::fmi3OK, || {
                    format!(
                        "fmi3FreeInstance: {left} FMU state(s) not freed by fmi3FreeFMUState freed with the instance"
                    )
                });
            }
            drop(inst);
        }
        Err(Refusal::InUse) => slot.log_in_use("fmi3FreeInstance"),
        Err(Refusal::Unknown) => {}
    }));
}

/// fmi3SetDebugLogging.
///
/// # Safety
/// See [`guarded`]; `cats` must point to `n` C strings when `n > 0`.
pub unsafe fn set_debug_logging<M: Registered>(
    c: fmi3Instance,
    on: fmi3Boolean,
    n: usize,
    cats: *const fmi3String,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3SetDebugLogging", state::ANY_BUT_FATAL, |inst| {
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

/// fmi3EnterInitializationMode (the tolerance is not used: the CS solver is
/// exact, and in ME the importer integrates).
///
/// # Safety
/// See [`guarded`].
pub unsafe fn enter_initialization_mode<M: Registered>(
    c: fmi3Instance,
    _tol_defined: fmi3Boolean,
    _tol: f64,
    start: f64,
    stop_defined: fmi3Boolean,
    stop: f64,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3EnterInitializationMode", state::INSTANTIATED, |inst| {
            inst.enter_initialization(start, (stop_defined != 0).then_some(stop))?;
            OK
        })
    }
}

/// fmi3ExitInitializationMode.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn exit_initialization_mode<M: Registered>(c: fmi3Instance) -> fmi3Status {
    unsafe { guarded::<M>(c, "fmi3ExitInitializationMode", state::INITIALIZATION, |i| i.exit_initialization().and(OK)) }
}

/// fmi3EnterEventMode: ME from Continuous-Time Mode; CS from Step Mode, only
/// when the importer declared eventModeUsed.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn enter_event_mode<M: Registered>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3EnterEventMode", state::ENTER_EVENT_MODE, |inst| {
            if inst.kind == Kind::CoSimulation && !inst.cs.event_mode_used {
                return Err("the instance was created with eventModeUsed = false".into());
            }
            inst.state = State::EventMode;
            OK
        })
    }
}

/// fmi3Terminate.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn terminate<M: Registered>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3Terminate", state::TERMINATE, |inst| {
            inst.state = State::Terminated;
            OK
        })
    }
}

/// fmi3Reset.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn reset<M: Registered>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3Reset", state::ANY_BUT_FATAL, |inst| {
            inst.reset();
            OK
        })
    }
}

/// fmi3GetFloat64.
///
/// # Safety
/// See [`guarded`]; `vr` must hold `n_vr` and `v` `n_v` elements.
pub unsafe fn get_float64<M: Registered>(
    c: fmi3Instance,
    vr: *const u32,
    n_vr: usize,
    v: *mut f64,
    n_v: usize,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3GetFloat64", state::GET, |inst| {
            check_counts(n_vr, n_v)?;
            inst.get_float64(slice_in(vr, n_vr, "valueReferences[]")?, slice_out(v, n_v, "values[]")?)?;
            OK
        })
    }
}

/// fmi3SetFloat64: every value checked before any is applied.
///
/// # Safety
/// See [`guarded`]; `vr` must hold `n_vr` and `v` `n_v` elements.
pub unsafe fn set_float64<M: Registered>(
    c: fmi3Instance,
    vr: *const u32,
    n_vr: usize,
    v: *const f64,
    n_v: usize,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3SetFloat64", state::SET_FLOAT, |inst| {
            check_counts(n_vr, n_v)?;
            inst.set_float64(slice_in(vr, n_vr, "valueReferences[]")?, slice_in(v, n_v, "values[]")?)?;
            OK
        })
    }
}

/// fmi3GetInt32.
///
/// # Safety
/// See [`guarded`]; the arrays must hold the given numbers of elements.
pub unsafe fn get_int32<M: Registered>(
    c: fmi3Instance,
    vr: *const u32,
    n_vr: usize,
    v: *mut i32,
    n_v: usize,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3GetInt32", state::GET, |inst| {
            check_counts(n_vr, n_v)?;
            inst.get_int32(slice_in(vr, n_vr, "valueReferences[]")?, slice_out(v, n_v, "values[]")?)?;
            OK
        })
    }
}

/// fmi3SetInt32.
///
/// # Safety
/// See [`guarded`]; the arrays must hold the given numbers of elements.
pub unsafe fn set_int32<M: Registered>(
    c: fmi3Instance,
    vr: *const u32,
    n_vr: usize,
    v: *const i32,
    n_v: usize,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3SetInt32", state::SET_OTHER, |inst| {
            check_counts(n_vr, n_v)?;
            inst.set_int32(slice_in(vr, n_vr, "valueReferences[]")?, slice_in(v, n_v, "values[]")?)?;
            OK
        })
    }
}

/// fmi3GetBoolean.
///
/// # Safety
/// See [`guarded`]; the arrays must hold the given numbers of elements.
pub unsafe fn get_boolean<M: Registered>(
    c: fmi3Instance,
    vr: *const u32,
    n_vr: usize,
    v: *mut fmi3Boolean,
    n_v: usize,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3GetBoolean", state::GET, |inst| {
            check_counts(n_vr, n_v)?;
            inst.get_boolean(slice_in(vr, n_vr, "valueReferences[]")?, slice_out(v, n_v, "values[]")?)?;
            OK
        })
    }
}

/// fmi3SetBoolean (any non-zero byte is true).
///
/// # Safety
/// See [`guarded`]; the arrays must hold the given numbers of elements.
pub unsafe fn set_boolean<M: Registered>(
    c: fmi3Instance,
    vr: *const u32,
    n_vr: usize,
    v: *const fmi3Boolean,
    n_v: usize,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3SetBoolean", state::SET_OTHER, |inst| {
            check_counts(n_vr, n_v)?;
            let vr = slice_in(vr, n_vr, "valueReferences[]")?;
            let values: Vec<bool> = slice_in(v, n_v, "values[]")?.iter().map(|b| *b != 0).collect();
            inst.set_boolean(vr, &values)?;
            OK
        })
    }
}

/// fmi3GetString.
///
/// # Safety
/// See [`guarded`]; the arrays must hold the given numbers of elements.
pub unsafe fn get_string<M: Registered>(
    c: fmi3Instance,
    vr: *const u32,
    n_vr: usize,
    v: *mut fmi3String,
    n_v: usize,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3GetString", state::GET, |inst| {
            check_counts(n_vr, n_v)?;
            let vr = slice_in(vr, n_vr, "valueReferences[]")?;
            let out = slice_out(v, n_v, "values[]")?;
            for (r, o) in vr.iter().zip(out.iter_mut()) {
                *o = inst.model.get_string(*r)?.as_ptr();
            }
            OK
        })
    }
}

/// fmi3SetString.
///
/// # Safety
/// See [`guarded`]; the arrays must hold the given numbers of elements.
pub unsafe fn set_string<M: Registered>(
    c: fmi3Instance,
    vr: *const u32,
    n_vr: usize,
    v: *const fmi3String,
    n_v: usize,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3SetString", state::SET_OTHER, |inst| {
            check_counts(n_vr, n_v)?;
            let vr = slice_in(vr, n_vr, "valueReferences[]")?;
            let mut values = Vec::with_capacity(n_v);
            for (i, p) in slice_in(v, n_v, "values[]")?.iter().enumerate() {
                values.push(str_arg(*p).ok_or_else(|| format!("values[{i}] is NULL"))?);
            }
            let values: Vec<&str> = values.iter().map(|s| s.as_ref()).collect();
            inst.set_string(vr, &values)?;
            OK
        })
    }
}

/// Get or set of a type this FMU has no variable of (Float32, the integer
/// types but Int32, Binary): an empty list is fine, any value reference is
/// refused, naming the variable it is.
///
/// # Safety
/// See [`guarded`]; `vr` must hold `n_vr` elements.
pub unsafe fn no_such_type<M: Registered>(
    c: fmi3Instance,
    func: &'static str,
    ty: &'static str,
    allowed: state::Allowed,
    vr: *const u32,
    n_vr: usize,
    n_v: usize,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, func, allowed, |_| {
            check_counts(n_vr, n_v)?;
            match slice_in(vr, n_vr, "valueReferences[]")?.first() {
                None => OK,
                Some(v) => Err(super::no_variable::<M>(*v, ty)),
            }
        })
    }
}

/// The clock and interval functions: the FMU has no clocks, so every
/// value reference is refused (an empty list is fine).
///
/// # Safety
/// See [`guarded`]; `vr` must hold `n_vr` elements.
pub unsafe fn no_clocks<M: Registered>(c: fmi3Instance, func: &'static str, vr: *const u32, n_vr: usize) -> fmi3Status {
    unsafe {
        guarded::<M>(c, func, state::ANY_BUT_FATAL, |_| match slice_in(vr, n_vr, "valueReferences[]")?.first() {
            None => OK,
            Some(v) => Err(format!("value reference {v} is not a clock: this FMU has no clocks")),
        })
    }
}

/// A function of a capability the FMU does not declare: always refused.
///
/// # Safety
/// See [`guarded`].
pub unsafe fn not_declared<M: Registered>(c: fmi3Instance, func: &'static str, why: &'static str) -> fmi3Status {
    unsafe { guarded::<M>(c, func, state::ANY_BUT_FATAL, |_| Err(why.into())) }
}

/// fmi3GetNumberOfVariableDependencies: not provided (the dependencies are
/// in modelDescription.xml's ModelStructure).
///
/// # Safety
/// See [`guarded`].
pub unsafe fn get_number_of_variable_dependencies<M: Registered>(
    c: fmi3Instance,
    _vr: u32,
    _n: *mut usize,
) -> fmi3Status {
    unsafe {
        not_declared::<M>(
            c,
            "fmi3GetNumberOfVariableDependencies",
            "variable dependencies are given by modelDescription.xml's ModelStructure only",
        )
    }
}

// FMU states: handles are tokens of the state table (`registry`), never
// dereferenced. Any live instance of this FMU may use any live state of it
// (restore, serialize, overwrite, free); a state not freed by
// fmi3FreeFMUState is freed with the instance that created it.

/// fmi3GetFMUState: a new state, or the instance's own state `*s` overwritten.
///
/// # Safety
/// See [`guarded`]; `s` must be writable (NULL, state handles and other
/// values that cannot be an address are refused).
pub unsafe fn get_fmu_state<M: Registered>(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3GetFMUState", state::ANY_BUT_FATAL, |inst| {
            let slot = registry::states::<M>().place(s)?;
            registry::states::<M>().store(inst.id, slot, FmuState::new(inst.save()))?;
            OK
        })
    }
}

/// fmi3SetFMUState: a live state of any instance of this FMU (of the same
/// interface type).
///
/// # Safety
/// See [`guarded`]; `s` may be any value.
pub unsafe fn set_fmu_state<M: Registered>(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3SetFMUState", state::ANY_BUT_FATAL, |inst| {
            let saved = registry::states::<M>().with(s, |st| Ok(st.saved.clone()))?;
            inst.restore(&saved)?;
            inst.logger.log_with(fmi3Status::fmi3OK, || format!("FMU state restored (t = {})", inst.time));
            OK
        })
    }
}

/// fmi3FreeFMUState (`*s` NULL is allowed and does nothing): a live state
/// of any instance of this FMU. The live state passed itself instead of its
/// address (fmusim 0.0.39) is freed with fmi3Warning.
///
/// # Safety
/// See [`guarded`] and [`get_fmu_state`].
pub unsafe fn free_fmu_state<M: Registered>(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3FreeFMUState", state::ANY_BUT_FATAL, |inst| match registry::states::<M>().free_at(s)? {
            None => OK,
            Some(warning) => {
                inst.logger.log(fmi3Status::fmi3Warning, &format!("fmi3FreeFMUState: {warning}"));
                Ok(fmi3Status::fmi3Warning)
            }
        })
    }
}

/// fmi3SerializedFMUStateSize (a live state of any instance of this FMU).
///
/// # Safety
/// See [`guarded`]; `s` may be any value; `size` must be writable.
pub unsafe fn serialized_fmu_state_size<M: Registered>(
    c: fmi3Instance,
    s: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3SerializedFMUStateSize", state::ANY_BUT_FATAL, |_| {
            let n = registry::states::<M>().with(s, |st| Ok(fmu_state::serialize(&st.saved, M::GUID)?.len()))?;
            write_out(size, n, "size")?;
            OK
        })
    }
}

/// fmi3SerializeFMUState: `n` must be at least the size reported.
///
/// # Safety
/// See [`guarded`]; `s` may be any value; `bytes` must hold `n` bytes.
pub unsafe fn serialize_fmu_state<M: Registered>(
    c: fmi3Instance,
    s: fmi3FMUState,
    bytes: *mut fmi3Byte,
    n: usize,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3SerializeFMUState", state::ANY_BUT_FATAL, |_| {
            let data = registry::states::<M>().with(s, |st| fmu_state::serialize(&st.saved, M::GUID))?;
            if n < data.len() {
                return Err(format!("size = {n} is too small; fmi3SerializedFMUStateSize gives {}", data.len()));
            }
            let out = slice_out(bytes, data.len(), "serializedState")?;
            out.copy_from_slice(&data);
            OK
        })
    }
}

/// fmi3DeserializeFMUState: checks the bytes completely; on any problem
/// nothing is allocated and `*s` is untouched.
///
/// # Safety
/// See [`guarded`] and [`get_fmu_state`]; `bytes` must hold `n` bytes.
pub unsafe fn deserialize_fmu_state<M: Registered>(
    c: fmi3Instance,
    bytes: *const fmi3Byte,
    n: usize,
    s: *mut fmi3FMUState,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3DeserializeFMUState", state::ANY_BUT_FATAL, |inst| {
            let slot = registry::states::<M>().place(s)?;
            let data = slice_in(bytes, n, "serializedState")?;
            let saved = fmu_state::deserialize::<M::Snapshot>(data, M::GUID)?;
            saved.check()?;
            M::check_snapshot(&saved.model, saved.initialized)?;
            registry::states::<M>().store(inst.id, slot, FmuState::new(saved))?;
            OK
        })
    }
}

/// The arguments of the directional and adjoint derivatives, checked.
///
/// # Safety
/// The arrays must hold the given numbers of elements.
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
unsafe fn derivative_args<'a>(
    unknowns: *const u32,
    n_unknowns: usize,
    knowns: *const u32,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
) -> Result<(&'a [u32], &'a [u32], &'a [f64], &'a mut [f64]), String> {
    unsafe {
        let unknowns = slice_in(unknowns, n_unknowns, "unknowns[]")?;
        let knowns = slice_in(knowns, n_knowns, "knowns[]")?;
        let seed = slice_in(seed, n_seed, "seed[]")?;
        if let Some((i, v)) = seed.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(format!("seed[{i}] = {v} must be finite"));
        }
        let sensitivity = slice_out(sensitivity, n_sensitivity, "sensitivity[]")?;
        Ok((unknowns, knowns, seed, sensitivity))
    }
}

/// fmi3GetDirectionalDerivative: exact J · seed (nSeed = nKnowns,
/// nSensitivity = nUnknowns: every variable is a scalar).
///
/// # Safety
/// See [`guarded`]; the arrays must hold the given numbers of elements.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<M: Registered>(
    c: fmi3Instance,
    unknowns: *const u32,
    n_unknowns: usize,
    knowns: *const u32,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3GetDirectionalDerivative", state::DERIVATIVES, |inst| {
            if n_seed != n_knowns || n_sensitivity != n_unknowns {
                return Err(format!(
                    "nSeed = {n_seed} must be nKnowns = {n_knowns} and nSensitivity = {n_sensitivity} nUnknowns = {n_unknowns}"
                ));
            }
            let (u, k, s, out) =
                derivative_args(unknowns, n_unknowns, knowns, n_knowns, seed, n_seed, sensitivity, n_sensitivity)?;
            inst.directional_derivative(u, k, s, out)?;
            OK
        })
    }
}

/// fmi3GetAdjointDerivative: exact Jᵀ · seed (nSeed = nUnknowns,
/// nSensitivity = nKnowns).
///
/// # Safety
/// See [`guarded`]; the arrays must hold the given numbers of elements.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_adjoint_derivative<M: Registered>(
    c: fmi3Instance,
    unknowns: *const u32,
    n_unknowns: usize,
    knowns: *const u32,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3GetAdjointDerivative", state::DERIVATIVES, |inst| {
            if n_seed != n_unknowns || n_sensitivity != n_knowns {
                return Err(format!(
                    "nSeed = {n_seed} must be nUnknowns = {n_unknowns} and nSensitivity = {n_sensitivity} nKnowns = {n_knowns}"
                ));
            }
            let (u, k, s, out) =
                derivative_args(unknowns, n_unknowns, knowns, n_knowns, seed, n_seed, sensitivity, n_sensitivity)?;
            inst.adjoint_derivative(u, k, s, out)?;
            OK
        })
    }
}

/// fmi3UpdateDiscreteStates. ME: switch the modes whose indicators
/// crossed, and announce the next time event (a road breakpoint). CS: the
/// step located and handled the event already, so nothing changes and no
/// time event is announced (the FMU returns early at each one itself).
///
/// # Safety
/// See [`guarded`]; the out-pointers must be writable.
#[allow(clippy::too_many_arguments)]
pub unsafe fn update_discrete_states<M: Registered>(
    c: fmi3Instance,
    need_update: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_defined: *mut fmi3Boolean,
    next_time: *mut f64,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3UpdateDiscreteStates", state::UPDATE_DISCRETE_STATES, |inst| {
            let outs = [need_update, terminate, nominals_changed, values_changed, next_defined];
            let names = ["discreteStatesNeedUpdate", "terminateSimulation", "nominalsOfContinuousStatesChanged"];
            let names = [names[0], names[1], names[2], "valuesOfContinuousStatesChanged", "nextEventTimeDefined"];
            if let Some(i) = outs.iter().position(|p| p.is_null()) {
                return Err(format!("{}* is NULL", names[i]));
            }
            if next_time.is_null() {
                return Err("nextEventTime* is NULL".into());
            }
            let next = match inst.kind {
                Kind::ModelExchange => inst.model.update_discrete_states(),
                Kind::CoSimulation => None,
            };
            for p in &outs[..4] {
                **p = FMI3_FALSE;
            }
            *next_defined = boolean(next.is_some());
            *next_time = next.unwrap_or(0.0);
            OK
        })
    }
}

/// fmi3EnterContinuousTimeMode (ME).
///
/// # Safety
/// See [`guarded`].
pub unsafe fn enter_continuous_time_mode<M: Registered>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3EnterContinuousTimeMode", state::ENTER_CONTINUOUS_TIME_MODE, |inst| {
            inst.state = State::ContinuousTimeMode;
            OK
        })
    }
}

/// fmi3EnterStepMode (CS).
///
/// # Safety
/// See [`guarded`].
pub unsafe fn enter_step_mode<M: Registered>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3EnterStepMode", state::ENTER_STEP_MODE, |inst| {
            inst.state = State::StepMode;
            OK
        })
    }
}

/// fmi3CompletedIntegratorStep (ME): asks for Event Mode when the model
/// finds a state event the importer did not locate; never asks to stop.
///
/// # Safety
/// See [`guarded`]; the out-pointers must be writable.
pub unsafe fn completed_integrator_step<M: Registered>(
    c: fmi3Instance,
    _no_prior: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3CompletedIntegratorStep", state::COMPLETED_INTEGRATOR_STEP, |inst| {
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
                    .log(fmi3Status::fmi3OK, &format!("fmi3CompletedIntegratorStep: {why}: enterEventMode = true"));
            }
            *enter_event_mode = boolean(event.is_some());
            *terminate = FMI3_FALSE;
            OK
        })
    }
}

/// fmi3SetTime (ME).
///
/// # Safety
/// See [`guarded`].
pub unsafe fn set_time<M: Registered>(c: fmi3Instance, t: f64) -> fmi3Status {
    unsafe { guarded::<M>(c, "fmi3SetTime", state::SET_TIME, |inst| inst.set_time(t).and(OK)) }
}

/// fmi3SetContinuousStates (ME): checked completely before any is applied.
///
/// # Safety
/// See [`guarded`]; `x` must hold `n` elements.
pub unsafe fn set_continuous_states<M: Registered>(c: fmi3Instance, x: *const f64, n: usize) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3SetContinuousStates", state::SET_CONTINUOUS_STATES, |inst| {
            inst.check_state_count(n, "continuousStates[]")?;
            let x = slice_in(x, n, "continuousStates[]")?;
            inst.model.check_states(x)?;
            inst.model.set_states(x);
            OK
        })
    }
}

/// fmi3GetContinuousStates (ME).
///
/// # Safety
/// See [`guarded`]; `x` must hold `n` elements.
pub unsafe fn get_continuous_states<M: Registered>(c: fmi3Instance, x: *mut f64, n: usize) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3GetContinuousStates", state::GET_CONTINUOUS, |inst| {
            inst.check_state_count(n, "continuousStates[]")?;
            inst.model.get_states(slice_out(x, n, "continuousStates[]")?);
            OK
        })
    }
}

/// fmi3GetContinuousStateDerivatives (ME).
///
/// # Safety
/// See [`guarded`]; `dx` must hold `n` elements.
pub unsafe fn get_continuous_state_derivatives<M: Registered>(c: fmi3Instance, dx: *mut f64, n: usize) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3GetContinuousStateDerivatives", state::GET_CONTINUOUS, |inst| {
            inst.check_state_count(n, "derivatives[]")?;
            inst.model.get_derivatives(slice_out(dx, n, "derivatives[]")?);
            OK
        })
    }
}

/// fmi3GetEventIndicators (ME): `n` must be the number of event indicators.
///
/// # Safety
/// See [`guarded`]; `z` must hold `n` elements.
pub unsafe fn get_event_indicators<M: Registered>(c: fmi3Instance, z: *mut f64, n: usize) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3GetEventIndicators", state::GET_CONTINUOUS, |inst| {
            if n != M::NUMBER_OF_EVENT_INDICATORS {
                return Err(format!(
                    "nEventIndicators = {n}, but the model has {} event indicators",
                    M::NUMBER_OF_EVENT_INDICATORS
                ));
            }
            inst.model.get_event_indicators(slice_out(z, n, "eventIndicators[]")?);
            OK
        })
    }
}

/// fmi3GetNominalsOfContinuousStates (ME).
///
/// # Safety
/// See [`guarded`]; `x` must hold `n` elements.
pub unsafe fn get_nominals_of_continuous_states<M: Registered>(c: fmi3Instance, x: *mut f64, n: usize) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3GetNominalsOfContinuousStates", state::GET_CONTINUOUS, |inst| {
            inst.check_state_count(n, "nominals[]")?;
            inst.model.get_nominals(slice_out(x, n, "nominals[]")?);
            OK
        })
    }
}

/// fmi3GetNumberOfEventIndicators (ME).
///
/// # Safety
/// See [`guarded`]; `n` must be writable.
pub unsafe fn get_number_of_event_indicators<M: Registered>(c: fmi3Instance, n: *mut usize) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3GetNumberOfEventIndicators", state::GET_NUMBER_OF, |_| {
            write_out(n, M::NUMBER_OF_EVENT_INDICATORS, "nEventIndicators*")?;
            OK
        })
    }
}

/// fmi3GetNumberOfContinuousStates (ME).
///
/// # Safety
/// See [`guarded`]; `n` must be writable.
pub unsafe fn get_number_of_continuous_states<M: Registered>(c: fmi3Instance, n: *mut usize) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3GetNumberOfContinuousStates", state::GET_NUMBER_OF, |_| {
            write_out(n, M::NUMBER_OF_STATES, "nContinuousStates*")?;
            OK
        })
    }
}

/// fmi3GetOutputDerivatives (CS, orders 1 and 2).
///
/// # Safety
/// See [`guarded`]; the arrays must hold the given numbers of elements.
pub unsafe fn get_output_derivatives<M: Registered>(
    c: fmi3Instance,
    vr: *const u32,
    n_vr: usize,
    order: *const i32,
    v: *mut f64,
    n_v: usize,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3GetOutputDerivatives", state::GET_OUTPUT_DERIVATIVES, |inst| {
            check_counts(n_vr, n_v)?;
            inst.get_output_derivatives(
                slice_in(vr, n_vr, "valueReferences[]")?,
                slice_in(order, n_vr, "orders[]")?,
                slice_out(v, n_v, "values[]")?,
            )?;
            OK
        })
    }
}

/// fmi3DoStep.
///
/// # Safety
/// See [`guarded`]; the out-pointers must be writable.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Registered>(
    c: fmi3Instance,
    t: f64,
    h: f64,
    _no_prior: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut f64,
) -> fmi3Status {
    unsafe {
        guarded::<M>(c, "fmi3DoStep", state::DO_STEP, |inst| {
            // Checked before the step: a refused call changes nothing.
            let outs = [event_handling_needed, terminate, early_return];
            let names = ["eventHandlingNeeded*", "terminateSimulation*", "earlyReturn*"];
            if let Some(i) = outs.iter().position(|p| p.is_null()) {
                return Err(format!("{} is NULL", names[i]));
            }
            if last_successful_time.is_null() {
                return Err("lastSuccessfulTime* is NULL".into());
            }
            let outcome = inst.do_step(t, h)?;
            *event_handling_needed = boolean(outcome.event_handling_needed);
            *terminate = boolean(outcome.terminate);
            *early_return = boolean(outcome.early_return);
            *last_successful_time = outcome.last_successful_time;
            OK
        })
    }
}
