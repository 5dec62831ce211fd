//! The bodies of the exported functions, generic over the version and the
//! model. Each takes its function's name and allowed states from the
//! version's export table, turns its C arguments into safe values and runs
//! inside [`guarded`].
//!
//! # Safety
//! Every function here takes the master's pointers: each must be null or
//! valid per the FMI standard for as many elements as its count says; the
//! instance pointer may be any value.
#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

use crate::guard::{check_counts, guarded, slice_in, slice_out, str_arg, write_out};
use crate::instance::{Events, Instance};
use crate::logger::Logger;
use crate::registry::{self, Refusal, Registered};
use crate::{Allowed, Kind, State, Status, Version, no_variable};
use std::ffi::{CStr, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

const OK: Result<Status, String> = Ok(Status::Ok);

/// What an instantiation function was given, its C strings read.
pub struct Instantiation {
    /// Model Exchange or Co-Simulation.
    pub kind: Kind,
    /// instanceName.
    pub name: Option<String>,
    /// The GUID / instantiationToken.
    pub token: Option<String>,
    /// The resources directory.
    pub resources: Option<PathBuf>,
    /// loggingOn.
    pub logging_on: bool,
    /// The master's log callback as a function pointer (0: none) and its environment.
    pub callback: (usize, *mut c_void),
    /// Co-Simulation with events.
    pub events: Events,
}

/// A C string argument as an owned string (invalid UTF-8 replaced); None if NULL.
pub unsafe fn string(s: *const c_char) -> Option<String> {
    unsafe { str_arg(s) }.map(|s| s.into_owned())
}

/// Instantiate: NULL (with a log call where a logger exists) for a wrong
/// token, Model Exchange when the model does not declare it, or an empty
/// name; `refusal` is the version's reason to refuse before any of these.
pub fn instantiate<V: Version, M: Registered<V>>(
    func: &'static str,
    args: Instantiation,
    refusal: Option<String>,
) -> *mut c_void {
    let made = catch_unwind(AssertUnwindSafe(|| {
        let shown = args.name.as_deref().unwrap_or("");
        let (cb, env) = args.callback;
        let logger = Logger::new::<V>(cb, env, shown, M::LOG_CATEGORIES, args.logging_on);
        let refuse = |reason: String| {
            logger.log(Status::Error, &format!("{func}: {reason}"));
            None
        };
        if shown.trim().is_empty() {
            return refuse("instanceName is NULL or empty".into());
        }
        if let Some(reason) = refusal {
            return refuse(reason);
        }
        if args.kind == Kind::ModelExchange && !M::MODEL_EXCHANGE {
            return refuse("this FMU does not declare Model Exchange".into());
        }
        match args.token.as_deref() {
            Some(g) if g == M::GUID => {}
            other => {
                let given = other.unwrap_or("(NULL)");
                return refuse(format!("{} {given:?} does not match this FMU's {}", V::TOKEN.0, M::GUID));
            }
        }
        let mut inst = Instance::<M>::new(args.kind, logger, args.resources, args.events);
        inst.load_start_values::<V>();
        match registry::register::<V, M>(Box::new(inst), shown) {
            Ok(c) => {
                // SAFETY: any instance pointer is allowed; this one was just registered.
                unsafe { guarded::<V, M>(c, func, Allowed::of(&[State::Instantiated]), |i| log(i, "instantiated")) };
                Some(c)
            }
            Err(inst) => {
                let reason = format!("{func}: {} instances are alive, the most this FMU holds", registry::SLOTS);
                inst.logger.log(Status::Error, &reason);
                None
            }
        }
    }));
    made.ok().flatten().unwrap_or(std::ptr::null_mut())
}

fn log<M>(inst: &mut Instance<M>, message: &str) -> Result<Status, String> {
    inst.logger.log(Status::Ok, message);
    OK
}

/// A refused instantiation: logged (if there is a logger), NULL.
pub fn refuse_instantiation<V: Version, M: Registered<V>>(
    func: &str,
    name: Option<String>,
    callback: (usize, *mut c_void),
    reason: &str,
) -> *mut c_void {
    let _ = catch_unwind(|| {
        let logger = Logger::new::<V>(callback.0, callback.1, &name.unwrap_or_default(), M::LOG_CATEGORIES, true);
        logger.log(Status::Error, &format!("{func}: {reason}"));
    });
    std::ptr::null_mut()
}

/// FreeInstance, with every FMU state of the instance the master has not
/// freed. NULL, a foreign, bogus or already freed pointer does nothing (see
/// [`registry`]); an instance in a call (on another thread, or from one of
/// its callbacks) is not freed (logged).
pub unsafe fn free_instance<V: Version, M: Registered<V>>(func: &'static str, c: *mut c_void) {
    let Some(slot) = M::registry().slot_of(c) else { return };
    let _ = catch_unwind(AssertUnwindSafe(|| match slot.try_enter() {
        Ok(held) => {
            let left = registry::states::<V, M>().free_all(slot.instance_id());
            // SAFETY: held, in M's registry.
            let inst = unsafe { registry::unregister::<M>(slot, held) };
            if left > 0 {
                let free_state = func.replace("Instance", V::HANDLE.0);
                inst.logger.log_with(Status::Ok, || {
                    format!("{func}: {left} FMU state(s) not freed by {free_state} freed with the instance")
                });
            }
            drop(inst);
        }
        Err(refusal @ Refusal::InUse) => drop(registry::refused::<V>(slot, func, refusal)),
        Err(Refusal::Unknown) => {}
    }));
}

/// A function that takes nothing but the instance: `body` on it, guarded.
pub unsafe fn call<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    body: impl FnOnce(&mut Instance<M>) -> Result<(), String>,
) -> Status {
    unsafe { guarded::<V, M>(c, func, allowed, |inst| body(inst).and(OK)) }
}

/// A function of a capability the FMU does not declare: always refused.
pub unsafe fn not_declared<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    why: &'static str,
) -> Status {
    unsafe { guarded::<V, M>(c, func, allowed, |_| Err(why.into())) }
}

/// SetDebugLogging.
pub unsafe fn set_debug_logging<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    on: bool,
    n: usize,
    cats: *const *const c_char,
) -> Status {
    unsafe {
        guarded::<V, M>(c, func, allowed, |inst| {
            let ptrs = slice_in(cats, n, "categories[]")?;
            let mut names = Vec::with_capacity(n);
            for (i, p) in ptrs.iter().enumerate() {
                names.push(str_arg(*p).ok_or_else(|| format!("categories[{i}] is NULL"))?);
            }
            let names: Vec<&str> = names.iter().map(|s| s.as_ref()).collect();
            inst.logger.set_debug_logging(on, &names)?;
            OK
        })
    }
}

/// Enter initialization mode, with the experiment's times where the
/// version passes them here (start, stop if defined).
pub unsafe fn enter_initialization_mode<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    experiment: Option<(f64, Option<f64>)>,
) -> Status {
    unsafe {
        call::<V, M>(func, allowed, c, |inst| {
            if let Some((start, stop)) = experiment {
                inst.setup_experiment(start, stop)?;
            }
            inst.state = State::InitializationMode;
            Ok(())
        })
    }
}

/// Move to state `to` (terminate, event mode, continuous-time mode, step
/// mode). Event mode in Co-Simulation needs the master's eventModeUsed.
pub unsafe fn enter<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    to: State,
) -> Status {
    unsafe {
        call::<V, M>(func, allowed, c, |inst| {
            if to == State::EventMode && inst.kind == Kind::CoSimulation && !inst.events.event_mode_used {
                return Err("the instance was created with eventModeUsed = false".into());
            }
            inst.state = to;
            Ok(())
        })
    }
}

/// GetReal / GetFloat64.
pub unsafe fn get_real<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    (vr, n_vr, v, n_v): (*const u32, usize, *mut f64, usize),
) -> Status {
    unsafe {
        guarded::<V, M>(c, func, allowed, |inst| {
            check_counts(n_vr, n_v)?;
            inst.get_real::<V>(slice_in(vr, n_vr, V::ARRAYS.0)?, slice_out(v, n_v, V::ARRAYS.1)?)?;
            OK
        })
    }
}

/// Get of one value after another through the model's `get`, converted to the C type.
unsafe fn get_each<V: Version, M: Registered<V>, T, C>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    (vr, n_vr, v, n_v): (*const u32, usize, *mut C, usize),
    get: impl Fn(&mut Instance<M>, u32) -> Result<T, String>,
    to_c: impl Fn(T) -> C,
) -> Status {
    unsafe {
        guarded::<V, M>(c, func, allowed, |inst| {
            check_counts(n_vr, n_v)?;
            let out = slice_out(v, n_v, V::ARRAYS.1)?;
            for (r, o) in slice_in(vr, n_vr, V::ARRAYS.0)?.iter().zip(out.iter_mut()) {
                *o = to_c(get(inst, *r)?);
            }
            OK
        })
    }
}

/// GetInteger / GetInt32.
pub unsafe fn get_integer<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    (vr, n_vr, v, n_v): (*const u32, usize, *mut i32, usize),
) -> Status {
    let get = |i: &mut Instance<M>, r| i.model.get_integer(r).map_err(|_| no_variable::<M>(r, V::TYPES.1));
    unsafe { get_each::<V, M, _, _>(func, allowed, c, (vr, n_vr, v, n_v), get, |x| x) }
}

/// GetBoolean (the C type's 1 and 0).
pub unsafe fn get_boolean<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    (vr, n_vr, v, n_v): (*const u32, usize, *mut impl From<bool>, usize),
) -> Status {
    let get = |i: &mut Instance<M>, r| i.model.get_boolean(r);
    unsafe { get_each::<V, M, _, _>(func, allowed, c, (vr, n_vr, v, n_v), get, Into::into) }
}

/// GetString (valid until the next call on the instance).
pub unsafe fn get_string<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    (vr, n_vr, v, n_v): (*const u32, usize, *mut *const c_char, usize),
) -> Status {
    let get = |i: &mut Instance<M>, r| i.model.get_string(r).map(CStr::as_ptr);
    unsafe { get_each::<V, M, _, _>(func, allowed, c, (vr, n_vr, v, n_v), get, |p| p) }
}

/// Set of values of one type, each read from C by `from_c`: every value
/// checked before any is applied.
unsafe fn set_each<'a, V: Version, M: Registered<V>, T: Copy, C: 'a>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    (vr, n_vr, v, n_v): (*const u32, usize, *const C, usize),
    from_c: impl Fn(usize, &'a C) -> Result<T, String>,
    check: impl Fn(&M, u32, T, crate::Phase) -> Result<(), String>,
    apply: impl Fn(&mut M, u32, T),
) -> Status {
    unsafe {
        guarded::<V, M>(c, func, allowed, |inst| {
            check_counts(n_vr, n_v)?;
            let vr = slice_in(vr, n_vr, V::ARRAYS.0)?;
            let values = slice_in(v, n_v, V::ARRAYS.1)?;
            let values = values.iter().enumerate().map(|(i, x)| from_c(i, x)).collect::<Result<Vec<T>, _>>()?;
            inst.check_then_apply::<V, T>(vr, &values, check, apply)?;
            OK
        })
    }
}

/// SetReal / SetFloat64: every value checked before any is applied.
pub unsafe fn set_real<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    (vr, n_vr, v, n_v): (*const u32, usize, *const f64, usize),
) -> Status {
    unsafe {
        guarded::<V, M>(c, func, allowed, |inst| {
            check_counts(n_vr, n_v)?;
            let (vr, v) = (slice_in(vr, n_vr, V::ARRAYS.0)?, slice_in(v, n_v, V::ARRAYS.1)?);
            inst.check_then_apply::<V, f64>(vr, v, M::check_real, M::set_real)?;
            OK
        })
    }
}

/// SetInteger / SetInt32.
pub unsafe fn set_integer<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    (vr, n_vr, v, n_v): (*const u32, usize, *const i32, usize),
) -> Status {
    unsafe {
        set_each::<V, M, i32, i32>(
            func,
            allowed,
            c,
            (vr, n_vr, v, n_v),
            |_, x| Ok(*x),
            M::check_integer,
            M::set_integer,
        )
    }
}

/// SetBoolean (any non-zero value is true).
pub unsafe fn set_boolean<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    (vr, n_vr, v, n_v): (*const u32, usize, *const (impl Copy + Default + PartialEq), usize),
) -> Status {
    let from_c = |_, x: &_| Ok(*x != Default::default());
    unsafe { set_each::<V, M, bool, _>(func, allowed, c, (vr, n_vr, v, n_v), from_c, M::check_boolean, M::set_boolean) }
}

/// SetString.
pub unsafe fn set_string<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    (vr, n_vr, v, n_v): (*const u32, usize, *const *const c_char, usize),
) -> Status {
    let name = V::ARRAYS.1.trim_end_matches("[]");
    unsafe {
        guarded::<V, M>(c, func, allowed, |inst| {
            check_counts(n_vr, n_v)?;
            let vr = slice_in(vr, n_vr, V::ARRAYS.0)?;
            let mut values = Vec::with_capacity(n_v);
            for (i, p) in slice_in(v, n_v, V::ARRAYS.1)?.iter().enumerate() {
                values.push(str_arg(*p).ok_or_else(|| format!("{name}[{i}] is NULL"))?);
            }
            let values: Vec<&str> = values.iter().map(|s| s.as_ref()).collect();
            inst.check_then_apply::<V, &str>(vr, &values, M::check_string, M::set_string)?;
            OK
        })
    }
}

/// Get or set of a type this FMU has no variable of: an empty list is
/// fine, any value reference is refused, naming the variable it is.
pub unsafe fn no_such_type<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    ty: &'static str,
    (vr, n_vr, n_v): (*const u32, usize, usize),
) -> Status {
    unsafe {
        guarded::<V, M>(c, func, allowed, |_| {
            check_counts(n_vr, n_v)?;
            match slice_in(vr, n_vr, V::ARRAYS.0)?.first() {
                None => OK,
                Some(v) => Err(no_variable::<M>(*v, ty)),
            }
        })
    }
}

/// Directional (J · seed) or adjoint (Jᵀ · seed) derivative of the unknowns
/// with respect to the knowns, from the model's exact partial derivatives;
/// the four arrays as messages name them.
pub unsafe fn derivative<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    adjoint: bool,
    (unknowns, n_unknowns, knowns, n_knowns): (*const u32, usize, *const u32, usize),
    (seed, n_seed, sensitivity, n_sensitivity): (*const f64, usize, *mut f64, usize),
    [u_name, k_name, seed_name, out_name]: [&'static str; 4],
) -> Status {
    unsafe {
        guarded::<V, M>(c, func, allowed, |inst| {
            let (rows, cols) = if adjoint { (n_knowns, n_unknowns) } else { (n_unknowns, n_knowns) };
            if n_seed != cols || n_sensitivity != rows {
                let (s, o) = if adjoint { ("nUnknowns", "nKnowns") } else { ("nKnowns", "nUnknowns") };
                return Err(format!(
                    "nSeed = {n_seed} must be {s} = {cols} and nSensitivity = {n_sensitivity} {o} = {rows}"
                ));
            }
            let unknowns = slice_in(unknowns, n_unknowns, u_name)?;
            let knowns = slice_in(knowns, n_knowns, k_name)?;
            let seed = slice_in(seed, n_seed, seed_name)?;
            if let Some((i, v)) = seed.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(format!("{}[{i}] = {v} must be finite", seed_name.trim_end_matches("[]")));
            }
            let out = slice_out(sensitivity, n_sensitivity, out_name)?;
            Instance::<M>::check_real::<V>(unknowns)?;
            Instance::<M>::check_real::<V>(knowns)?;
            let (outer, inner) = if adjoint { (knowns, unknowns) } else { (unknowns, knowns) };
            for (a, o) in outer.iter().zip(out.iter_mut()) {
                let mut sum = 0.0;
                for (b, s) in inner.iter().zip(seed) {
                    let (u, k) = if adjoint { (*b, *a) } else { (*a, *b) };
                    sum += inst.model.partial_derivative(u, k)? * s;
                }
                *o = sum;
            }
            OK
        })
    }
}

/// SetRealInputDerivatives: every entry checked before any is applied.
pub unsafe fn set_input_derivatives<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    (vr, n, order, v): (*const u32, usize, *const i32, *const f64),
) -> Status {
    unsafe {
        guarded::<V, M>(c, func, allowed, |inst| {
            let (vr, order) = (slice_in(vr, n, V::ARRAYS.0)?, slice_in(order, n, V::ARRAYS.2)?);
            let v = slice_in(v, n, V::ARRAYS.1)?;
            for ((v, o), x) in vr.iter().zip(order).zip(v) {
                inst.model.check_input_derivative(*v, *o, *x)?;
            }
            for ((v, o), x) in vr.iter().zip(order).zip(v) {
                inst.model.set_input_derivative(*v, *o, *x);
            }
            OK
        })
    }
}

/// GetRealOutputDerivatives / GetOutputDerivatives.
pub unsafe fn get_output_derivatives<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    (vr, n_vr, order): (*const u32, usize, *const i32),
    v: *mut f64,
    n_v: usize,
) -> Status {
    unsafe {
        guarded::<V, M>(c, func, allowed, |inst| {
            check_counts(n_vr, n_v)?;
            let (vr, order) = (slice_in(vr, n_vr, V::ARRAYS.0)?, slice_in(order, n_vr, V::ARRAYS.2)?);
            let out = slice_out(v, n_v, V::ARRAYS.1)?;
            for ((v, o), y) in vr.iter().zip(order).zip(out.iter_mut()) {
                *y = inst.model.get_output_derivative(*v, *o)?;
            }
            OK
        })
    }
}

// FMU states: handles are tokens of the state table (`registry`), never
// dereferenced. Any live instance of this FMU may use any live state of it
// (restore, serialize, overwrite, free); a state not freed by
// FreeFMUState is freed with the instance that created it.

/// GetFMUState: a new state, or the instance's own state `*s` overwritten.
pub unsafe fn get_fmu_state<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    s: *mut *mut c_void,
) -> Status {
    let states = registry::states::<V, M>();
    unsafe { call::<V, M>(func, allowed, c, |inst| states.store(inst.id, states.place(s)?, inst.save::<V>())) }
}

/// SetFMUState: a live state of any instance of this FMU (of the same kind).
pub unsafe fn set_fmu_state<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    s: *mut c_void,
) -> Status {
    unsafe {
        call::<V, M>(func, allowed, c, |inst| {
            let saved = registry::states::<V, M>().with(s, |st| Ok(st.clone()))?;
            inst.restore::<V>(&saved)?;
            inst.logger.log_with(Status::Ok, || format!("FMU state restored (t = {})", inst.time));
            Ok(())
        })
    }
}

/// FreeFMUState (`*s` NULL is allowed and does nothing). The live state
/// passed itself instead of its address (fmusim 0.0.39) is freed with a Warning.
pub unsafe fn free_fmu_state<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    s: *mut *mut c_void,
) -> Status {
    unsafe {
        guarded::<V, M>(c, func, allowed, |inst| match registry::states::<V, M>().free_at(s)? {
            None => OK,
            Some(warning) => {
                inst.logger.log(Status::Warning, &format!("{func}: {warning}"));
                Ok(Status::Warning)
            }
        })
    }
}

/// SerializedFMUStateSize.
pub unsafe fn serialized_fmu_state_size<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    s: *mut c_void,
    size: *mut usize,
) -> Status {
    let states = registry::states::<V, M>();
    let n = |_: &mut Instance<M>| states.with(s, |st| Ok(crate::fmu_state::serialize::<V, _>(st, M::GUID)?.len()));
    unsafe { call::<V, M>(func, allowed, c, |inst| write_out(size, n(inst)?, "size")) }
}

/// SerializeFMUState: `n` must be at least the size reported.
pub unsafe fn serialize_fmu_state<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    s: *mut c_void,
    bytes: *mut u8,
    n: usize,
) -> Status {
    unsafe {
        call::<V, M>(func, allowed, c, |_| {
            let data = registry::states::<V, M>().with(s, |st| crate::fmu_state::serialize::<V, _>(st, M::GUID))?;
            if n < data.len() {
                let size_func = func.replace("Serialize", "Serialized");
                return Err(format!("size = {n} is too small; {size_func}Size gives {}", data.len()));
            }
            slice_out(bytes, data.len(), "serializedState")?.copy_from_slice(&data);
            Ok(())
        })
    }
}

/// DeserializeFMUState: checks the bytes completely; on any problem
/// nothing is allocated and `*s` is untouched.
pub unsafe fn deserialize_fmu_state<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    bytes: *const u8,
    n: usize,
    s: *mut *mut c_void,
) -> Status {
    let states = registry::states::<V, M>();
    unsafe {
        call::<V, M>(func, allowed, c, |inst| {
            let slot = states.place(s)?;
            let saved =
                crate::fmu_state::deserialize::<V, M::Snapshot>(slice_in(bytes, n, "serializedState")?, M::GUID)?;
            saved.check::<V>()?;
            M::check_snapshot(&saved.model, saved.initialized())?;
            states.store(inst.id, slot, saved)
        })
    }
}

/// CompletedIntegratorStep (ME): asks for event mode when the model finds
/// a state event the master did not locate; never asks to stop.
pub unsafe fn completed_integrator_step<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    enter_event_mode: *mut impl From<bool>,
    terminate: *mut impl From<bool>,
) -> Status {
    unsafe {
        call::<V, M>(func, allowed, c, |inst| {
            // Both checked before the model sees the step: a refused call changes nothing.
            if enter_event_mode.is_null() {
                return Err("enterEventMode* is NULL".into());
            }
            if terminate.is_null() {
                return Err("terminateSimulation* is NULL".into());
            }
            let event = inst.model.completed_integrator_step();
            if let Some(why) = &event {
                inst.logger.log(Status::Ok, &format!("{func}: {why}: enterEventMode = true"));
            }
            *enter_event_mode = event.is_some().into();
            *terminate = false.into();
            Ok(())
        })
    }
}

/// ME: `n` must be the number of states (`indicators`: event indicators),
/// as messages name it `count`.
fn check_count<M: crate::Model>(n: usize, (what, count): (&str, &str), indicators: bool) -> Result<(), String> {
    let (expected, of) = match indicators {
        false => (M::NUMBER_OF_STATES, "continuous states"),
        true => (M::NUMBER_OF_EVENT_INDICATORS, "event indicators"),
    };
    if n == expected {
        Ok(())
    } else if indicators {
        Err(format!("{count} = {n}, but the model has {expected} {of}"))
    } else {
        Err(format!("{what}: {count} = {n}, but the model has {expected} {of}"))
    }
}

/// SetContinuousStates (ME): checked completely before any is applied.
pub unsafe fn set_continuous_states<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    x: *const f64,
    n: usize,
    (what, count): (&'static str, &'static str),
) -> Status {
    unsafe {
        call::<V, M>(func, allowed, c, |inst| {
            check_count::<M>(n, (what, count), false)?;
            let x = slice_in(x, n, what)?;
            inst.model.check_states(x)?;
            inst.model.set_states(x);
            Ok(())
        })
    }
}

/// What an ME array getter reads.
#[derive(Clone, Copy)]
pub enum Vector {
    /// The continuous states.
    States,
    /// Their derivatives.
    Derivatives,
    /// Their nominal magnitudes.
    Nominals,
    /// The event indicators.
    EventIndicators,
}

/// GetContinuousStates, GetDerivatives, GetNominalsOfContinuousStates,
/// GetEventIndicators (ME): `n` must be the model's count (the array and
/// the count as messages name them).
pub unsafe fn get_vector<V: Version, M: Registered<V>>(
    func: &'static str,
    allowed: Allowed,
    c: *mut c_void,
    (vector, what, count): (Vector, &'static str, &'static str),
    x: *mut f64,
    n: usize,
) -> Status {
    unsafe {
        call::<V, M>(func, allowed, c, |inst| {
            check_count::<M>(n, (what, count), matches!(vector, Vector::EventIndicators))?;
            let out = slice_out(x, n, what)?;
            match vector {
                Vector::States => inst.model.get_states(out),
                Vector::Derivatives => inst.model.get_derivatives(out),
                Vector::Nominals => inst.model.get_nominals(out),
                Vector::EventIndicators => inst.model.get_event_indicators(out),
            }
            Ok(())
        })
    }
}
