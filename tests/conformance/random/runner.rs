//! The runner: one sequence of generated calls on a fresh instance, each
//! made through the C ABI and checked against the oracle and the tracked
//! state. Beyond the status, it checks that
//! * nothing is fatal, every log call uses the "%s" format, the instance
//!   name and the category of its status, an fmi2Error logs a reason naming
//!   the function (and the state, if the state machine refused), and no
//!   other status logs an error;
//! * after an fmi2Error the instance's FMU state and every variable are as
//!   before, apart from the state machine, which is in Error;
//! * values read back are those set (inputs, parameters, the time, the
//!   Model Exchange states), a restored FMU state brings back what was
//!   known when it was taken, a serialized state names the FMU's GUID, and
//!   outputs are finite while every value set was plain.

use super::generator::{Bytes, Call, Catalog, Generator, Handle, INVALID_STATE_HANDLES, Rng, Slot};
use super::oracle::{self, B_DISCARD, B_ERROR, B_OK, B_WARNING, Tracked};
use crate::common::*;
use crate::harness::{FMUS, Instance, by_name};
use crate::spec::{St, Ty};
use crate::state_machine::run_with;
use crate::support::{payload, snapshot, split_state, state_bytes};
use std::ffi::{CString, c_char, c_int, c_void};
use std::ptr::{null, null_mut};

/// Counts of one run.
#[derive(Default, Debug)]
pub struct Stats {
    pub sequences: u64,
    pub calls: u64,
    pub ok: u64,
    pub discard: u64,
    pub error: u64,
    pub refused_by_state: u64,
    /// Calls per tracked state before the call (index: `St as usize`).
    pub states: [u64; 8],
}

/// What sequences share: serialized states of donor instances of each kind
/// (so a state moves between instances), then those the running sequence
/// serialized, and states of the other FMUs. The donors are made the same
/// way every run, so a sequence depends on its seed alone.
pub struct Library {
    pub blobs: Vec<(Vec<u8>, Tracked)>,
    /// The first `donors` blobs are the donors'.
    pub donors: usize,
    pub other_fmu_blobs: Vec<Vec<u8>>,
    /// Live states of other FMUs (for foreign handles), with their instances.
    pub foreign: Vec<(Instance, FmuState)>,
    /// Freed state pointers (for stale handles; never dereferenced here).
    pub stale: Vec<usize>,
    /// A short run of a fresh instance of each kind (CS, ME), all values as bits.
    pub reference: [Option<Vec<u64>>; 2],
}

impl Library {
    pub fn new(cat: &Catalog) -> Self {
        let mut other_fmu_blobs = Vec::new();
        let mut foreign = Vec::new();
        for other in FMUS.iter().map(|s| by_name(s.name)).filter(|f| f.md.guid != cat.fmu.md.guid) {
            for me in other.kinds() {
                let inst = other.instance(me, "other FMU");
                assert_eq!(inst.enter_initialization_mode(), OK);
                other_fmu_blobs.push(state_bytes(&inst));
                let state = inst.new_fmu_state();
                foreign.push((inst, state));
            }
        }
        let mut blobs = Vec::new();
        for me in cat.fmu.kinds() {
            let inst = cat.fmu.instance(me, "donor");
            let mut tr = Tracked::fresh(cat, me);
            blobs.push((state_bytes(&inst), tr.clone()));
            for call in [
                Call::SetupExperiment { tolerance: None, start: 0.0, stop: None },
                Call::EnterInitializationMode,
                Call::ExitInitializationMode,
            ] {
                oracle::apply(cat, &mut tr, &call, OK);
            }
            assert_eq!(inst.setup_experiment(0.0, None), OK);
            assert_eq!(inst.enter_initialization_mode(), OK);
            assert_eq!(inst.exit_initialization_mode(), OK);
            blobs.push((state_bytes(&inst), tr.clone()));
            if !me {
                for _ in 0..10 {
                    let call = Call::DoStep { t: tr.time, h: 1e-3 };
                    assert_eq!(inst.do_step(tr.time, 1e-3), OK);
                    oracle::apply(cat, &mut tr, &call, OK);
                }
                blobs.push((state_bytes(&inst), tr.clone()));
            }
        }
        let donors = blobs.len();
        Self { blobs, donors, other_fmu_blobs, foreign, stale: Vec::new(), reference: [None, None] }
    }
}

impl Drop for Library {
    fn drop(&mut self) {
        for (inst, state) in &mut self.foreign {
            let _ = inst.free_fmu_state(state);
        }
    }
}

fn bit(s: Status) -> u8 {
    match s {
        OK => B_OK,
        WARNING => B_WARNING,
        DISCARD => B_DISCARD,
        ERROR => B_ERROR,
        FATAL => 16,
        PENDING => 32,
        _ => 64,
    }
}

fn category(status: Status) -> &'static str {
    match status {
        OK | PENDING => "logEvents",
        WARNING => "logStatusWarning",
        DISCARD => "logStatusDiscard",
        ERROR => "logStatusError",
        _ => "logStatusFatal",
    }
}

/// Memory that is no FMU state (for random handles).
static NOT_A_STATE: [u64; 64] = [0x5555_5555_5555_5555; 64];

/// What a call gave back besides its status.
enum Out {
    None,
    Reals(Vec<f64>),
    Ints(Vec<c_int>),
    Real(f64),
    Bool(c_int),
    Size(usize),
    Info(EventInfo),
    Flags(c_int, c_int),
}

/// One sequence, from its own seed. Err: what went wrong, with the calls so far.
/// `made`: filled with the fingerprint prefixes of the calls made (see
/// [`super::Fingerprint`]).
pub fn run_sequence(
    cat: &Catalog,
    seed: u64,
    lib: &mut Library,
    stats: &mut Stats,
    made: Option<&mut Vec<super::Fingerprint>>,
) -> Result<(), String> {
    let fmu = cat.fmu;
    let mut rng = Rng(seed);
    let kinds = fmu.kinds();
    let me = kinds[rng.below(kinds.len())];
    let logging_on = rng.chance(0.5);
    let name = ["random", "%s%n%s", "x"][rng.below(3)];
    let length = 1 + rng.below(120);
    let inst = fmu
        .try_instance(me, name, logging_on)
        .map_err(|log| format!("fmi2Instantiate refused: {:?}", log.records()))?;
    stats.sequences += 1;
    lib.blobs.truncate(lib.donors);
    let mut tr = Tracked::fresh(cat, me);
    let mut pool = Pool::default();
    // The calls so far, formatted only for a failure report.
    let mut done: Vec<(St, Call)> = Vec::new();
    let show =
        |done: &[(St, Call)]| done.iter().map(|(st, c)| format!("{st}: {c:?}")).collect::<Vec<_>>().join("\n    ");
    let mut g = Generator { cat, rng, blobs: lib.blobs.len(), other_fmu_blobs: lib.other_fmu_blobs.len() };
    let mut result = Ok(());
    // The log categories switched on (loggingOn = false: the warnings and errors only).
    let mut enabled: Vec<String> = fmu
        .md
        .log_categories
        .iter()
        .filter(|c| logging_on || matches!(c.as_str(), "logStatusWarning" | "logStatusError" | "logStatusFatal"))
        .cloned()
        .collect();
    for i in 0..length {
        g.blobs = lib.blobs.len();
        let call = g.next(&tr, pool.states.len());
        let st = tr.st;
        stats.calls += 1;
        stats.states[st as usize] += 1;
        done.push((st, call.clone()));
        let status = step(cat, &inst, name, &call, &mut tr, &mut pool, lib, stats, &enabled);
        if let Err(e) = status {
            result = Err(format!(
                "{} {} instance (loggingOn {logging_on}), call {i}: {e}\n  calls:\n    {}",
                fmu.spec.name,
                if me { "Model Exchange" } else { "Co-Simulation" },
                show(&done)
            ));
            break;
        }
        if let (Call::SetDebugLogging { on, categories, .. }, Ok(OK)) = (&call, status) {
            let all = &fmu.md.log_categories;
            for c in if categories.is_empty() { all } else { categories } {
                enabled.retain(|e| e != c);
                if *on {
                    enabled.push(c.clone());
                }
            }
        }
        // Now and then: the FMU's own state machine is where the test expects it.
        if i % 3 == 2 {
            let (state, _) = split_state(payload(&state_bytes(&inst)));
            if state != tr.st.to_string() {
                result = Err(format!(
                    "{}: after call {i} the FMU is in {state}, the test expects {}\n    {}",
                    fmu.spec.name,
                    tr.st,
                    show(&done)
                ));
                break;
            }
        }
    }
    if let Some(made) = made {
        let setup = format!("{me} {logging_on} {name} {length}");
        *made = super::Fingerprint::prefixes(&setup, done.iter().map(|(st, c)| format!("{st}: {c:?}")));
    }
    for (state, _) in &mut pool.states {
        let _ = inst.free_fmu_state(state);
    }
    // At the end fmi2Reset recovers the instance: a run afterwards is bit for
    // bit the run of a fresh instance.
    if result.is_ok() {
        if inst.reset() != OK {
            return Err(format!("{}: fmi2Reset at the end failed: {:?}", fmu.spec.name, inst.log.errors()));
        }
        let reference = lib.reference[usize::from(me)]
            .get_or_insert_with(|| run_with(&fmu.instance(me, "reference"), me, 5, 1e-3, 0.0))
            .clone();
        if run_with(&inst, me, 5, 1e-3, 0.0) != reference {
            result = Err(format!(
                "{}: after fmi2Reset a run differs from a fresh instance's\n    {}",
                fmu.spec.name,
                show(&done)
            ));
        }
    }
    result
}

/// The FMU states of a sequence, each with what the test knew of the
/// instance when it was taken.
#[derive(Default)]
pub struct Pool {
    pub states: Vec<(FmuState, Tracked)>,
}

#[allow(clippy::too_many_arguments)]
fn step(
    cat: &Catalog,
    inst: &Instance,
    name: &str,
    call: &Call,
    tr: &mut Tracked,
    pool: &mut Pool,
    lib: &mut Library,
    stats: &mut Stats,
    enabled: &[String],
) -> Result<Status, String> {
    let fmu = cat.fmu;
    let md = &fmu.md;
    let expect = oracle::predict(cat, tr, call, &pool.states, &lib.blobs);
    let before = (expect.mask & B_ERROR != 0).then(|| snapshot(inst));
    inst.log.clear();
    let (status, out) = execute(cat, inst, call, tr, pool, lib);
    let f = call.function();
    // The status.
    if bit(status) & expect.mask == 0 {
        return Err(format!("status {status}, expected one of mask {:#x}; log {:?}", expect.mask, inst.log.records()));
    }
    // The log.
    let records = inst.log.records();
    for r in &records {
        if r.format != "%s" || r.instance_name != name || r.category != category(r.status) {
            return Err(format!("bad log call {r:?}"));
        }
        if !enabled.contains(&r.category) {
            return Err(format!("logged under {}, which is switched off: {r:?}", r.category));
        }
    }
    let errors_logged = enabled.iter().any(|c| c == "logStatusError");
    let errors: Vec<&str> = records.iter().filter(|r| r.status == ERROR).map(|r| r.message.as_str()).collect();
    if status == ERROR {
        stats.error += 1;
        if errors_logged && !errors.iter().any(|m| m.contains(&f.name())) {
            return Err(format!("fmi2Error without a logged reason naming {}: {records:?}", f.name()));
        }
        if let Some(words) = &expect.state_refusal {
            stats.refused_by_state += 1;
            if errors_logged && !errors.iter().any(|m| m.contains(words.as_str())) {
                return Err(format!("refused by the state machine, but no error says {words:?}: {errors:?}"));
            }
        }
        let after = snapshot(inst);
        let before = before.expect("a snapshot before every call that may fail");
        if after.state != "Error" {
            return Err(format!("fmi2Error left the instance in {}", after.state));
        }
        if after.rest != before.rest || (before.values.is_some() && after.values != before.values) {
            return Err(format!(
                "the refused call changed the instance:\n  before {}\n  after  {}\n  values {:?}\n  now    {:?}",
                String::from_utf8_lossy(&before.rest),
                String::from_utf8_lossy(&after.rest),
                before.values,
                after.values
            ));
        }
        tr.st = St::Error;
        return Ok(status);
    }
    if !errors.is_empty() {
        return Err(format!("status {status} but an error was logged: {errors:?}"));
    }
    if status == DISCARD {
        stats.discard += 1;
    } else {
        stats.ok += 1;
    }
    // What the call gave back.
    match (call, &out) {
        (Call::Get { ty, vrs }, out) => {
            for (k, vr) in vrs.iter().enumerate() {
                if let (Ty::Boolean, Out::Ints(v)) = (ty, out) {
                    if v[k] != TRUE && v[k] != FALSE {
                        return Err(format!("fmi2GetBoolean gave {}", v[k]));
                    }
                }
                let got = match out {
                    Out::Reals(v) => v[k].to_bits(),
                    Out::Ints(v) => v[k] as i64 as u64,
                    _ => continue,
                };
                if let Some(Some(want)) = tr.values.get(vr) {
                    if got != *want {
                        return Err(format!("{} of vr {vr} read {got:#x}, {want:#x} was set", f.name()));
                    }
                }
                let output = md.var(*vr).is_some_and(|v| v.causality == "output" && v.ty == Ty::Real);
                if *ty == Ty::Real && output && tr.plain() && !f64::from_bits(got).is_finite() {
                    return Err(format!("output vr {vr} = {} while every value set was plain", f64::from_bits(got)));
                }
            }
        }
        (Call::GetDirectionalDerivative { .. } | Call::GetRealOutputDerivatives { .. }, Out::Reals(v))
            if tr.plain() && v.iter().any(|x| !x.is_finite()) =>
        {
            return Err(format!("{} gave {v:?} while every value set was plain", f.name()));
        }
        (Call::NewDiscreteStates, Out::Info(info)) => {
            let flags = [
                info.new_discrete_states_needed,
                info.terminate_simulation,
                info.nominals_of_continuous_states_changed,
                info.values_of_continuous_states_changed,
                info.next_event_time_defined,
            ];
            if flags.iter().any(|b| *b != TRUE && *b != FALSE) {
                return Err(format!("fmi2EventInfo {info:?}"));
            }
            if info.next_event_time_defined == TRUE
                && !(info.next_event_time.is_finite() && info.next_event_time >= tr.time)
            {
                return Err(format!("next event time {} at t = {}", info.next_event_time, tr.time));
            }
        }
        (Call::CompletedIntegratorStep { .. }, Out::Flags(a, b))
            if [a, b].iter().any(|x| **x != TRUE && **x != FALSE) =>
        {
            return Err(format!("fmi2CompletedIntegratorStep flags {a} {b}"));
        }
        (Call::GetArray { which: 3, .. }, Out::Reals(x)) if x.iter().any(|v| !(v.is_finite() && *v > 0.0)) => {
            return Err(format!("nominals {x:?}"));
        }
        (Call::GetArray { which: 0, .. }, Out::Reals(x)) => {
            if let Some(want) = &tr.x {
                if crate::common::bits(x) != crate::common::bits(want) {
                    return Err(format!("fmi2GetContinuousStates gave {x:?}, {want:?} was set"));
                }
            }
        }
        (Call::GetArray { .. }, Out::Reals(x)) if tr.plain() && x.iter().any(|v| !v.is_finite()) => {
            return Err(format!("{} gave {x:?} while every value set was plain", f.name()));
        }
        (Call::Status { func: 1, kind: 2 }, Out::Real(t)) if t.to_bits() != tr.time.to_bits() => {
            return Err(format!("fmi2LastSuccessfulTime {t} vs the tracked time {}", tr.time));
        }
        (Call::Status { func: 3, kind: 3 }, Out::Bool(b)) => {
            let want = match tr.st {
                St::StepComplete => Some(FALSE),
                St::StepFailed => Some(TRUE),
                _ => None,
            };
            if want.is_some_and(|w| w != *b) {
                return Err(format!("fmi2Terminated = {b} in {}", tr.st));
            }
        }
        (Call::SerializedFMUstateSize(Handle::Live(i)), Out::Size(n)) => {
            let mut probe = vec![0_u8; *n];
            if inst.serialize_fmu_state_into(pool.states[*i].0, &mut probe) != OK {
                return Err(format!("a state of the announced size {n} does not serialize"));
            }
        }
        _ => {}
    }
    match call {
        Call::SetFMUstate(Handle::Live(i)) => *tr = pool.states[*i].1.clone(),
        _ => oracle::apply(cat, tr, call, status),
    }
    if matches!(call, Call::DoStep { .. }) && tr.plain() {
        let outputs: Vec<u32> = md.real_outputs().iter().map(|v| v.vr).collect();
        let (s, y) = inst.get_real(&outputs);
        if s != OK || y.iter().any(|v| !v.is_finite()) {
            return Err(format!("outputs after a step with plain values: status {s}, {y:?}"));
        }
    }
    Ok(status)
}

fn not_a_state() -> FmuState {
    std::ptr::from_ref(&NOT_A_STATE).cast_mut().cast::<c_void>()
}

fn handle_ptr(h: Handle, pool: &Pool, lib: &Library) -> FmuState {
    match h {
        Handle::Live(i) => pool.states[i].0,
        Handle::Null => null_mut(),
        _ if !INVALID_STATE_HANDLES => unreachable!("invalid handles are switched off"),
        Handle::Random => not_a_state(),
        // Before any state was freed (or where no other FMU's state exists)
        // these are still handles the FMU never gave this instance: never
        // NULL, which fmi2FreeFMUstate accepts.
        Handle::Stale => lib.stale.last().map_or_else(not_a_state, |p| *p as FmuState),
        Handle::Foreign => lib.foreign.first().map_or_else(not_a_state, |(_, s)| *s),
    }
}

/// Make the call through the C ABI.
fn execute(
    cat: &Catalog,
    inst: &Instance,
    call: &Call,
    tr: &Tracked,
    pool: &mut Pool,
    lib: &mut Library,
) -> (Status, Out) {
    let fmi = &cat.fmu.fmi;
    let md = &cat.fmu.md;
    let c = inst.raw();
    let nx = md.states.len();
    // SAFETY (every arm): each array holds the number of elements passed
    // with it, out-pointers are writable, FMU states are live states of this
    // library or NULL (or, only with INVALID_STATE_HANDLES, the handles the
    // FMU is to refuse).
    unsafe {
        match call {
            Call::SetDebugLogging { on, categories, null_array } => {
                let owned: Vec<CString> = categories.iter().map(|s| CString::new(s.as_str()).unwrap()).collect();
                let ptrs: Vec<*const c_char> = owned.iter().map(|s| s.as_ptr()).collect();
                let p = if *null_array || ptrs.is_empty() { null() } else { ptrs.as_ptr() };
                ((fmi.set_debug_logging)(c, Boolean::from(*on), ptrs.len(), p), Out::None)
            }
            Call::SetupExperiment { tolerance, start, stop } => (
                (fmi.setup_experiment)(
                    c,
                    Boolean::from(tolerance.is_some()),
                    tolerance.unwrap_or(0.0),
                    *start,
                    Boolean::from(stop.is_some()),
                    stop.unwrap_or(0.0),
                ),
                Out::None,
            ),
            Call::EnterInitializationMode => ((fmi.enter_initialization_mode)(c), Out::None),
            Call::ExitInitializationMode => ((fmi.exit_initialization_mode)(c), Out::None),
            Call::Terminate => ((fmi.terminate)(c), Out::None),
            Call::Reset => ((fmi.reset)(c), Out::None),
            Call::Get { ty, vrs } => {
                let n = vrs.len();
                match ty {
                    Ty::Real => {
                        let mut v = vec![f64::NAN; n];
                        ((fmi.get_real)(c, vrs.as_ptr(), n, v.as_mut_ptr()), Out::Reals(v))
                    }
                    Ty::Integer => {
                        let mut v = vec![-1; n];
                        ((fmi.get_integer)(c, vrs.as_ptr(), n, v.as_mut_ptr()), Out::Ints(v))
                    }
                    Ty::Boolean => {
                        let mut v = vec![-1; n];
                        ((fmi.get_boolean)(c, vrs.as_ptr(), n, v.as_mut_ptr()), Out::Ints(v))
                    }
                    Ty::String => {
                        let mut v = vec![null::<c_char>(); n];
                        ((fmi.get_string)(c, vrs.as_ptr(), n, v.as_mut_ptr()), Out::None)
                    }
                }
            }
            Call::SetReal { items } => {
                let (vrs, v): (Vec<u32>, Vec<f64>) = items.iter().copied().unzip();
                ((fmi.set_real)(c, vrs.as_ptr(), vrs.len(), v.as_ptr()), Out::None)
            }
            Call::SetInteger { items } => {
                let (vrs, v): (Vec<u32>, Vec<i32>) = items.iter().copied().unzip();
                ((fmi.set_integer)(c, vrs.as_ptr(), vrs.len(), v.as_ptr()), Out::None)
            }
            Call::SetBoolean { items } => {
                let (vrs, v): (Vec<u32>, Vec<Boolean>) = items.iter().map(|(r, b)| (*r, Boolean::from(*b))).unzip();
                ((fmi.set_boolean)(c, vrs.as_ptr(), vrs.len(), v.as_ptr()), Out::None)
            }
            Call::SetString { items } => {
                let owned: Vec<CString> = items.iter().map(|(_, s)| CString::new(s.as_str()).unwrap()).collect();
                let vrs: Vec<u32> = items.iter().map(|(r, _)| *r).collect();
                let ptrs: Vec<*const c_char> = owned.iter().map(|s| s.as_ptr()).collect();
                ((fmi.set_string)(c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()), Out::None)
            }
            Call::NullArray { f, vr } => {
                let vrs = [md.vars.first().map_or(0, |v| v.vr)];
                let p: *const u32 = if *vr { null() } else { vrs.as_ptr() };
                let (mut r, mut i) = ([0.0_f64], [0 as c_int]);
                let s = match f {
                    crate::spec::F::GetReal => (fmi.get_real)(c, p, 1, if *vr { r.as_mut_ptr() } else { null_mut() }),
                    crate::spec::F::SetReal => (fmi.set_real)(c, p, 1, if *vr { r.as_ptr() } else { null() }),
                    crate::spec::F::GetInteger => {
                        (fmi.get_integer)(c, p, 1, if *vr { i.as_mut_ptr() } else { null_mut() })
                    }
                    crate::spec::F::SetInteger => (fmi.set_integer)(c, p, 1, if *vr { i.as_ptr() } else { null() }),
                    crate::spec::F::GetBoolean => {
                        (fmi.get_boolean)(c, p, 1, if *vr { i.as_mut_ptr() } else { null_mut() })
                    }
                    _ => (fmi.set_boolean)(c, p, 1, if *vr { i.as_ptr() } else { null() }),
                };
                (s, Out::None)
            }
            Call::GetFMUstate(slot) => match slot {
                Slot::New => {
                    let mut s: FmuState = null_mut();
                    let status = (fmi.get_fmu_state)(c, &mut s);
                    if status == OK {
                        assert!(!s.is_null(), "fmi2GetFMUstate returned fmi2OK and NULL");
                        pool.states.push((s, tr.clone()));
                    }
                    (status, Out::None)
                }
                Slot::Existing(i) => {
                    let was = pool.states[*i].0;
                    let status = (fmi.get_fmu_state)(c, &mut pool.states[*i].0);
                    if status == OK {
                        assert_eq!(pool.states[*i].0, was, "fmi2GetFMUstate with *FMUstate non-NULL must reuse it");
                        pool.states[*i].1 = tr.clone();
                    }
                    (status, Out::None)
                }
                Slot::NullPtr => ((fmi.get_fmu_state)(c, null_mut()), Out::None),
            },
            Call::SetFMUstate(h) => ((fmi.set_fmu_state)(c, handle_ptr(*h, pool, lib)), Out::None),
            Call::FreeFMUstate(h) => {
                let mut p = handle_ptr(*h, pool, lib);
                let status = (fmi.free_fmu_state)(c, &mut p);
                if let (OK, Handle::Live(i)) = (status, h) {
                    assert!(p.is_null(), "fmi2FreeFMUstate must set *FMUstate to NULL");
                    let (freed, _) = pool.states.swap_remove(*i);
                    lib.stale.push(freed as usize);
                }
                (status, Out::None)
            }
            Call::SerializedFMUstateSize(h) => {
                let mut size = usize::MAX;
                ((fmi.serialized_fmu_state_size)(c, handle_ptr(*h, pool, lib), &mut size), Out::Size(size))
            }
            Call::SerializeFMUstate(h, delta) => {
                let p = handle_ptr(*h, pool, lib);
                let size = match h {
                    Handle::Live(_) => {
                        let mut size = 0;
                        assert_eq!((fmi.serialized_fmu_state_size)(c, p, &mut size), OK, "the size of a live state");
                        size
                    }
                    _ => 100,
                };
                let n = match *delta {
                    i64::MIN => 0,
                    d => (size as i64 + d) as usize,
                };
                let mut buf = vec![0xA5_u8; n];
                let status = (fmi.serialize_fmu_state)(c, p, buf.as_mut_ptr().cast(), n);
                if let (OK, Handle::Live(i)) = (status, h) {
                    assert!(size > 16 && size < 1 << 20, "serialized size {size}");
                    assert!(
                        buf[size..].iter().all(|b| *b == 0xA5),
                        "fmi2SerializeFMUstate wrote past the state's size"
                    );
                    buf.truncate(size);
                    let parts = crate::fmu_state::Parts::parse(&buf);
                    assert_eq!(parts.guid, md.guid.as_bytes(), "a serialized state names the FMU's GUID");
                    lib.blobs.push((buf, pool.states[*i].1.clone()));
                } else if status != OK {
                    assert!(buf.iter().all(|b| *b == 0xA5), "a refused fmi2SerializeFMUstate wrote into the buffer");
                }
                (status, Out::None)
            }
            Call::DeSerializeFMUstate(bytes, slot) => {
                let (data, origin): (Option<Vec<u8>>, Option<Tracked>) = match bytes {
                    Bytes::Blob(i) => (Some(lib.blobs[*i].0.clone()), Some(lib.blobs[*i].1.clone())),
                    Bytes::Flipped(i, at, mask) => {
                        let mut b = lib.blobs[*i].0.clone();
                        let k = at % b.len();
                        b[k] ^= mask;
                        (Some(b), None)
                    }
                    Bytes::Truncated(i, len) => {
                        let b = &lib.blobs[*i].0;
                        (Some(b[..len % b.len()].to_vec()), None)
                    }
                    Bytes::Appended(i, x) => {
                        let mut b = lib.blobs[*i].0.clone();
                        b.push(*x);
                        (Some(b), None)
                    }
                    Bytes::Random(b) => (Some(b.clone()), None),
                    Bytes::OtherFmu(i) => (Some(lib.other_fmu_blobs[*i].clone()), None),
                    Bytes::Null(_) => (None, None),
                };
                let (ptr, len) = match (&data, bytes) {
                    (Some(d), _) => (d.as_ptr().cast::<c_char>(), d.len()),
                    (None, Bytes::Null(n)) => (null(), *n),
                    _ => unreachable!(),
                };
                match slot {
                    Slot::New => {
                        let mut s: FmuState = null_mut();
                        let status = (fmi.deserialize_fmu_state)(c, ptr, len, &mut s);
                        if status == OK {
                            pool.states.push((s, origin.expect("only a good blob is accepted")));
                        } else {
                            assert!(s.is_null(), "a refused fmi2DeSerializeFMUstate wrote *FMUstate");
                        }
                        (status, Out::None)
                    }
                    Slot::Existing(i) => {
                        let was = pool.states[*i].0;
                        let mut size = 0;
                        assert_eq!((fmi.serialized_fmu_state_size)(c, was, &mut size), OK);
                        let mut before = vec![0_u8; size];
                        assert_eq!((fmi.serialize_fmu_state)(c, was, before.as_mut_ptr().cast(), size), OK);
                        let status = (fmi.deserialize_fmu_state)(c, ptr, len, &mut pool.states[*i].0);
                        if status != OK {
                            let mut after = vec![0_u8; size];
                            let s = (fmi.serialize_fmu_state)(c, was, after.as_mut_ptr().cast(), size);
                            assert!(s == OK && after == before, "a refused fmi2DeSerializeFMUstate changed the state");
                        }
                        assert_eq!(pool.states[*i].0, was, "fmi2DeSerializeFMUstate into a state must reuse it");
                        if status == OK {
                            pool.states[*i].1 = origin.expect("only a good blob is accepted");
                        }
                        (status, Out::None)
                    }
                    Slot::NullPtr => ((fmi.deserialize_fmu_state)(c, ptr, len, null_mut()), Out::None),
                }
            }
            Call::GetDirectionalDerivative { unknown, known, seed } => {
                let mut out = vec![f64::NAN; unknown.len()];
                let s = (fmi.get_directional_derivative)(
                    c,
                    unknown.as_ptr(),
                    unknown.len(),
                    known.as_ptr(),
                    known.len(),
                    seed.as_ptr(),
                    out.as_mut_ptr(),
                );
                (s, Out::Reals(out))
            }
            Call::SetRealInputDerivatives { items } => {
                let vrs: Vec<u32> = items.iter().map(|i| i.0).collect();
                let orders: Vec<c_int> = items.iter().map(|i| i.1).collect();
                let values: Vec<f64> = items.iter().map(|i| i.2).collect();
                (
                    (fmi.set_real_input_derivatives)(c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), values.as_ptr()),
                    Out::None,
                )
            }
            Call::GetRealOutputDerivatives { items } => {
                let vrs: Vec<u32> = items.iter().map(|i| i.0).collect();
                let orders: Vec<c_int> = items.iter().map(|i| i.1).collect();
                let mut v = vec![f64::NAN; vrs.len()];
                (
                    (fmi.get_real_output_derivatives)(c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), v.as_mut_ptr()),
                    Out::Reals(v),
                )
            }
            Call::DoStep { t, h } => ((fmi.do_step)(c, *t, *h, TRUE), Out::None),
            Call::CancelStep => ((fmi.cancel_step)(c), Out::None),
            Call::Status { func, kind } => match func {
                0 => ((fmi.get_status)(c, *kind, &mut -1), Out::None),
                1 => {
                    let mut v = f64::NAN;
                    ((fmi.get_real_status)(c, *kind, &mut v), Out::Real(v))
                }
                2 => ((fmi.get_integer_status)(c, *kind, &mut -1), Out::None),
                3 => {
                    let mut v = -1;
                    ((fmi.get_boolean_status)(c, *kind, &mut v), Out::Bool(v))
                }
                _ => ((fmi.get_string_status)(c, *kind, &mut null()), Out::None),
            },
            Call::EnterEventMode => ((fmi.enter_event_mode)(c), Out::None),
            Call::NewDiscreteStates => {
                let mut info = EventInfo { next_event_time: f64::NAN, ..EventInfo::default() };
                info.new_discrete_states_needed = 0x55;
                ((fmi.new_discrete_states)(c, &mut info), Out::Info(info))
            }
            Call::EnterContinuousTimeMode => ((fmi.enter_continuous_time_mode)(c), Out::None),
            Call::CompletedIntegratorStep { no_prior } => {
                let (mut event, mut stop) = (-1, -1);
                let s = (fmi.completed_integrator_step)(c, Boolean::from(*no_prior), &mut event, &mut stop);
                (s, Out::Flags(event, stop))
            }
            Call::SetTime(t) => ((fmi.set_time)(c, *t), Out::None),
            Call::SetContinuousStates(x) => ((fmi.set_continuous_states)(c, x.as_ptr(), x.len()), Out::None),
            Call::GetArray { which, n } => {
                let mut v = vec![f64::NAN; (*n).max(1)];
                let f = match which {
                    0 => fmi.get_continuous_states,
                    1 => fmi.get_derivatives,
                    2 => fmi.get_event_indicators,
                    _ => fmi.get_nominals_of_continuous_states,
                };
                let s = f(c, v.as_mut_ptr(), *n);
                v.truncate(*n);
                let _ = nx;
                (s, Out::Reals(v))
            }
        }
    }
}
