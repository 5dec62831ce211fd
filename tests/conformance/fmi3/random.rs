//! Random FMI 3.0 call sequences: the generic machinery of `crate::random`
//! (SplitMix64 `Rng`, the run and sequence seeds, the kept regressions in
//! `regressions.txt` under `<Model>/fmi3`, the per-state shares) with the
//! FMI 3.0 calls, the oracle of `spec::allowed` plus the XML's argument
//! rules, and the same runner checks: the status, the log, nothing changed
//! by a refusal (apart from the move to Terminated), values read back as
//! set, FMU states restoring what was known when they were taken, and a
//! run after fmi3Reset equal to a fresh instance's.

use super::harness::*;
use super::spec::{self, F, St};
use super::state_machine::{allowed, run};
use crate::random::generator::{Catalog, Rng, SPECIAL};
use crate::random::oracle::{Verdict, legal_real, plain_real, worst};
use crate::random::{pct, run_seed, sequence_seed, sequences};
use crate::spec::{SetPhase, Ty, Var};
use crate::support::split_state;
use std::collections::HashMap;
use std::io::Write;
use std::ptr::null_mut;

#[derive(Clone, Debug)]
enum Call {
    SetDebugLogging {
        on: bool,
        categories: Vec<String>,
    },
    EnterInit {
        start: f64,
        stop: Option<f64>,
    },
    ExitInit,
    EnterEventMode,
    EnterStepMode,
    EnterCt,
    Terminate,
    Reset,
    Get {
        ty: Ty,
        vrs: Vec<Vr>,
    },
    SetF64(Vec<(Vr, f64)>),
    SetI32(Vec<(Vr, i32)>),
    SetBool(Vec<(Vr, bool)>),
    /// Into a new state (None) or over a live one.
    GetState(Option<usize>),
    /// A live state, or NULL.
    SetState(Option<usize>),
    FreeState(usize),
    Serialize(usize),
    /// A kept blob, optionally with one byte flipped.
    Deserialize(usize, Option<usize>),
    Derivative {
        adjoint: bool,
        unknown: Vec<Vr>,
        known: Vec<Vr>,
        seed: Vec<f64>,
    },
    OutputDerivatives(Vec<(Vr, i32)>),
    DoStep {
        t: f64,
        h: f64,
    },
    UpdateDiscreteStates,
    CompletedIntegratorStep,
    SetTime(f64),
    SetStates(Vec<f64>),
    GetArray {
        which: u8,
        n: usize,
    },
}

impl Call {
    fn function(&self) -> F {
        match self {
            Call::SetDebugLogging { .. } => F::SetDebugLogging,
            Call::EnterInit { .. } => F::EnterInitializationMode,
            Call::ExitInit => F::ExitInitializationMode,
            Call::EnterEventMode => F::EnterEventMode,
            Call::EnterStepMode => F::EnterStepMode,
            Call::EnterCt => F::EnterContinuousTimeMode,
            Call::Terminate => F::Terminate,
            Call::Reset => F::Reset,
            Call::Get { ty: Ty::Integer, .. } => F::GetInt32,
            Call::Get { ty: Ty::Boolean, .. } => F::GetBoolean,
            Call::Get { .. } => F::GetFloat64,
            Call::SetF64(_) => F::SetFloat64,
            Call::SetI32(_) => F::SetInt32,
            Call::SetBool(_) => F::SetBoolean,
            Call::GetState(_) => F::GetFMUState,
            Call::SetState(_) => F::SetFMUState,
            Call::FreeState(_) => F::FreeFMUState,
            Call::Serialize(_) => F::SerializeFMUState,
            Call::Deserialize(..) => F::DeserializeFMUState,
            Call::Derivative { adjoint: false, .. } => F::GetDirectionalDerivative,
            Call::Derivative { .. } => F::GetAdjointDerivative,
            Call::OutputDerivatives(_) => F::GetOutputDerivatives,
            Call::DoStep { .. } => F::DoStep,
            Call::UpdateDiscreteStates => F::UpdateDiscreteStates,
            Call::CompletedIntegratorStep => F::CompletedIntegratorStep,
            Call::SetTime(_) => F::SetTime,
            Call::SetStates(_) => F::SetContinuousStates,
            Call::GetArray { which: 0, .. } => F::GetContinuousStates,
            Call::GetArray { which: 1, .. } => F::GetContinuousStateDerivatives,
            Call::GetArray { which: 2, .. } => F::GetEventIndicators,
            Call::GetArray { .. } => F::GetNominalsOfContinuousStates,
        }
    }
}

/// What the test knows of an instance.
#[derive(Clone, Debug)]
struct Tracked {
    me: bool,
    st: St,
    time: f64,
    stop: Option<f64>,
    /// Inputs and parameters, as bits.
    values: HashMap<Vr, u64>,
    /// An extreme (legal) value was set since the last reset.
    tainted: bool,
    /// fmi3DoStep asked for Event Mode.
    event_pending: bool,
}

impl Tracked {
    fn fresh(cat: &Catalog, me: bool) -> Self {
        let values = cat
            .vars
            .iter()
            .filter(|v| matches!(v.causality.as_str(), "input" | "parameter") && v.ty != Ty::String)
            .map(|v| (v.vr, start_bits(v)))
            .collect();
        Self { me, st: St::Instantiated, time: 0.0, stop: None, values, tainted: false, event_pending: false }
    }

    fn plain(&self) -> bool {
        !self.tainted && self.time.abs() < 1e6
    }
}

fn start_bits(v: &Var) -> u64 {
    let s = v.start.unwrap_or(0.0);
    if v.ty == Ty::Real { s.to_bits() } else { s as i64 as u64 }
}

fn phase(st: St) -> SetPhase {
    match st {
        St::Instantiated => SetPhase::Instantiated,
        St::InitializationMode => SetPhase::InitializationMode,
        St::ContinuousTimeMode => SetPhase::ContinuousTime,
        _ => SetPhase::Running,
    }
}

/// The weights of the generated calls in each state: mostly onward in the
/// start states, mostly back out of Terminated, so that most calls are made
/// in Event, Step or Continuous-Time Mode.
fn pick(g: &mut Rng, st: St, me: bool, events: bool, event_pending: bool, live: usize) -> usize {
    // 0 debug, 1 enterInit, 2 exitInit, 3 enterEvent, 4 enterStep, 5 enterCt, 6 terminate, 7 reset,
    // 8 get, 9 setF64, 10 setOther, 11 getState, 12 setState, 13 freeState, 14 serialize,
    // 15 deserialize, 16 derivative, 17 outputDerivatives, 18 doStep, 19 update, 20 completed,
    // 21 setTime, 22 setStates, 23 getArray
    let mut w = [1_u32; 24];
    match st {
        St::Instantiated => {
            w[1] = 120;
            w[9] = 20;
            w[10] = 6;
            w[12] = 4;
            w[15] = 3;
        }
        St::InitializationMode => {
            w[2] = 120;
            w[9] = 20;
            w[8] = 6;
        }
        St::EventMode => {
            w[4] = if me { 1 } else { 40 };
            w[5] = if me { 40 } else { 1 };
            w[19] = 25;
            w[8] = 20;
            w[9] = 20;
            w[10] = 4;
            w[11] = 6;
            w[12] = 4;
            w[14] = 3;
            w[15] = 3;
            w[16] = 5;
            w[23] = if me { 10 } else { 1 };
            w[21] = if me { 6 } else { 1 };
            w[6] = 2;
            w[7] = 2;
        }
        St::StepMode => {
            w[18] = 100;
            w[3] = if event_pending {
                200
            } else if events {
                6
            } else {
                1
            };
            w[8] = 30;
            w[9] = 30;
            w[10] = 5;
            w[11] = if live > 0 { 8 } else { 30 };
            w[12] = 6;
            w[13] = 3;
            w[14] = 4;
            w[15] = 4;
            w[16] = 8;
            w[17] = 8;
            w[6] = 2;
            w[7] = 2;
            w[0] = 2;
        }
        St::ContinuousTimeMode => {
            w[21] = 50;
            w[22] = 40;
            w[20] = 40;
            w[23] = 40;
            w[9] = 25;
            w[8] = 20;
            w[3] = 12;
            w[11] = 5;
            w[12] = 5;
            w[16] = 6;
            w[6] = 2;
        }
        St::Terminated => {
            w[7] = 60;
            w[12] = if live > 0 { 200 } else { 1 };
            w[8] = 10;
            w[11] = 4;
        }
    }
    g.weighted(&w)
}

struct Gen<'a> {
    cat: &'a Catalog,
    fmu: &'static Fmu3,
    rng: Rng,
    /// The instance uses Event Mode (ME, or CS with eventModeUsed).
    events: bool,
}

impl Gen<'_> {
    fn list<T>(&mut self, mut f: impl FnMut(&mut Self) -> T) -> Vec<T> {
        let n = [0, 1, 1, 1, 2, 2, 3][self.rng.below(7)];
        (0..n).map(|_| f(self)).collect()
    }

    fn vr(&mut self, preferred: &[Vr]) -> Vr {
        let r = self.rng.unit();
        if r < 0.94 && !preferred.is_empty() {
            *self.rng.pick(preferred).unwrap()
        } else if r < 0.98 {
            self.rng.pick(&self.cat.vars).map_or(0, |v| v.vr)
        } else {
            *self.rng.pick(&self.cat.unknown).unwrap()
        }
    }

    fn real_for(&mut self, vr: Vr) -> f64 {
        let md = &self.cat.fmu.md;
        match md.var(vr) {
            Some(v) if self.rng.chance(0.95) => md.valid_value(v, 6.0 * self.rng.unit() - 3.0),
            _ => *self.rng.pick(&SPECIAL).unwrap(),
        }
    }

    fn next(&mut self, tr: &Tracked, me: bool, live: usize, blobs: usize) -> Call {
        let md = &self.cat.fmu.md;
        let ph = phase(tr.st);
        let of =
            |keep: &dyn Fn(&Var) -> bool| -> Vec<Vr> { md.vars.iter().filter(|v| keep(v)).map(|v| v.vr).collect() };
        let nx = self.fmu.nx();
        match pick(&mut self.rng, tr.st, me, self.events, tr.event_pending, live) {
            0 => Call::SetDebugLogging {
                on: self.rng.chance(0.5),
                categories: self.list(|g| g.rng.pick(&g.cat.categories).cloned().unwrap_or_default()),
            },
            1 => {
                Call::EnterInit { start: 0.0, stop: [None, None, Some(0.05), Some(1.0), Some(-1.0)][self.rng.below(5)] }
            }
            2 => Call::ExitInit,
            3 => Call::EnterEventMode,
            4 => Call::EnterStepMode,
            5 => Call::EnterCt,
            6 => Call::Terminate,
            7 => Call::Reset,
            8 => {
                let ty = [Ty::Real, Ty::Real, Ty::Integer, Ty::Boolean][self.rng.below(4)];
                let mut preferred = of(&|v| v.ty == ty);
                if ty == Ty::Real {
                    preferred.push(TIME_VR);
                    preferred.extend(&self.fmu.indicators);
                }
                Call::Get { ty, vrs: self.list(|g| g.vr(&preferred)) }
            }
            9 => {
                let preferred = of(&|v| v.ty == Ty::Real && v.settable(ph));
                Call::SetF64(self.list(|g| {
                    let vr = g.vr(&preferred);
                    (vr, g.real_for(vr))
                }))
            }
            10 if self.rng.chance(0.5) => {
                let preferred = of(&|v| v.ty == Ty::Integer && v.settable(ph));
                Call::SetI32(self.list(|g| {
                    let vr = g.vr(&preferred);
                    let v = g.cat.fmu.md.var(vr);
                    let (lo, hi) = v.map_or((-3.0, 3.0), |v| (v.min.unwrap_or(-3.0), v.max.unwrap_or(3.0)));
                    (vr, (lo + g.rng.below((hi - lo) as usize + 2) as f64) as i32)
                }))
            }
            10 => {
                let preferred = of(&|v| v.ty == Ty::Boolean && v.settable(ph));
                Call::SetBool(self.list(|g| (g.vr(&preferred), g.rng.chance(0.5))))
            }
            11 => Call::GetState(if live > 0 && self.rng.chance(0.3) { Some(self.rng.below(live)) } else { None }),
            12 => Call::SetState(if live > 0 && self.rng.chance(0.95) { Some(self.rng.below(live)) } else { None }),
            13 if live > 0 => Call::FreeState(self.rng.below(live)),
            14 if live > 0 => Call::Serialize(self.rng.below(live)),
            15 if blobs > 0 => {
                let flip = self.rng.chance(0.3).then(|| self.rng.next() as usize);
                Call::Deserialize(self.rng.below(blobs), flip)
            }
            16 => {
                let unknowns: Vec<Vr> =
                    md.outputs.iter().chain(if me { md.derivatives.as_slice() } else { &[] }).copied().collect();
                let knowns: Vec<Vr> =
                    md.real_inputs().iter().map(|v| v.vr).chain(md.states.iter().copied().filter(|_| me)).collect();
                let unknown = self.list(|g| g.vr(&unknowns));
                let known = self.list(|g| g.vr(&knowns));
                let adjoint = self.rng.chance(0.5);
                let n = if adjoint { unknown.len() } else { known.len() };
                let seed =
                    (0..n).map(|_| if self.rng.chance(0.95) { self.rng.unit() - 0.5 } else { f64::NAN }).collect();
                Call::Derivative { adjoint, unknown, known, seed }
            }
            17 => {
                let outputs = of(&|v| v.causality == "output" && v.ty == Ty::Real && v.variability == "continuous");
                Call::OutputDerivatives(self.list(|g| (g.vr(&outputs), [1, 1, 1, 2, 0, 3][g.rng.below(6)])))
            }
            18 => {
                let t = if self.rng.chance(0.96) { tr.time } else { tr.time + 0.5 };
                let h = if self.rng.chance(0.96) {
                    [1e-3, 1e-3, 2.5e-3, 1e-2, 0.1][self.rng.below(5)]
                } else {
                    [0.0, -1e-3, f64::NAN, f64::INFINITY][self.rng.below(4)]
                };
                Call::DoStep { t, h }
            }
            19 => Call::UpdateDiscreteStates,
            20 => Call::CompletedIntegratorStep,
            21 => Call::SetTime(if self.rng.chance(0.95) { tr.time + 1e-3 } else { f64::NAN }),
            22 => {
                let n = if self.rng.chance(0.95) { nx } else { nx + 1 };
                Call::SetStates(
                    (0..n)
                        .map(|i| if self.rng.chance(0.98) { 1e-3 * (i as f64 + self.rng.unit()) } else { f64::NAN })
                        .collect(),
                )
            }
            _ => {
                let which = self.rng.below(4) as u8;
                let right = if which == 2 { self.fmu.indicators.len() } else { nx };
                Call::GetArray { which, n: if self.rng.chance(0.93) { right } else { right + 1 } }
            }
        }
    }
}

/// The statuses the standard and the XML allow: (OK possible, Error possible).
fn predict(cat: &Catalog, fmu: &Fmu3, tr: &Tracked, call: &Call) -> Verdict {
    let md = &cat.fmu.md;
    let known = |vr: &Vr, ty: Ty| match md.var(*vr) {
        Some(v) if v.ty == ty => Verdict::Good,
        None if ty == Ty::Real && (*vr == TIME_VR || fmu.indicators.contains(vr)) => Verdict::Good,
        _ => Verdict::Bad,
    };
    let ph = phase(tr.st);
    let settable = |vr: &Vr, ty: Ty| match md.var(*vr) {
        Some(v) if v.ty == ty && v.settable(ph) => Ok(v),
        _ => Err(Verdict::Bad),
    };
    let plain = tr.plain();
    let sure = |b: bool| if b { Verdict::Good } else { Verdict::Bad };
    match call {
        Call::SetDebugLogging { categories, .. } => sure(categories.iter().all(|c| md.log_categories.contains(c))),
        Call::EnterInit { start, stop } => sure(stop.is_none_or(|s| s >= *start)),
        Call::ExitInit | Call::UpdateDiscreteStates | Call::CompletedIntegratorStep => {
            if plain {
                Verdict::Good
            } else {
                Verdict::Open
            }
        }
        Call::EnterEventMode | Call::EnterStepMode | Call::EnterCt | Call::Terminate | Call::Reset => Verdict::Good,
        Call::Get { ty, vrs } => worst(vrs.iter().map(|vr| known(vr, *ty))),
        Call::SetF64(items) => worst(items.iter().map(|(vr, x)| match settable(vr, Ty::Real) {
            Err(v) => v,
            Ok(v) if !legal_real(v, *x) => Verdict::Bad,
            Ok(v) if plain_real(cat, v, *x) => Verdict::Good,
            Ok(_) => Verdict::Open,
        })),
        Call::SetI32(items) => worst(items.iter().map(|(vr, x)| match settable(vr, Ty::Integer) {
            Err(v) => v,
            Ok(v) => sure(!(v.min.is_some_and(|m| f64::from(*x) < m) || v.max.is_some_and(|m| f64::from(*x) > m))),
        })),
        Call::SetBool(items) => {
            worst(items.iter().map(|(vr, _)| settable(vr, Ty::Boolean).map_or(Verdict::Bad, |_| Verdict::Good)))
        }
        Call::GetState(_) | Call::FreeState(_) | Call::Serialize(_) => Verdict::Good,
        Call::SetState(None) => Verdict::Bad,
        // Every state the FMU hands out restores, whatever values it holds.
        Call::SetState(Some(_)) => Verdict::Good,
        Call::Deserialize(_, Some(_)) => Verdict::Bad,
        Call::Deserialize(_, None) => Verdict::Good,
        Call::Derivative { unknown, known: k, seed, .. } => {
            if !seed.iter().all(|x| x.is_finite()) {
                return Verdict::Bad;
            }
            let unknowns: Vec<Vr> =
                md.outputs.iter().chain(if tr.me { md.derivatives.as_slice() } else { &[] }).copied().collect();
            let u = worst(unknown.iter().map(|vr| {
                if unknowns.contains(vr) && md.var(*vr).is_some_and(|v| v.ty == Ty::Real) {
                    Verdict::Good
                } else {
                    match md.var(*vr) {
                        Some(v) if v.ty == Ty::Real && v.causality != "parameter" => Verdict::Open,
                        _ => Verdict::Bad,
                    }
                }
            }));
            // With nothing to compute, the roles of Float64 variables are open; their type is not.
            if unknown.is_empty() || k.is_empty() {
                let real = |vr: &Vr| md.var(*vr).is_some_and(|v| v.ty == Ty::Real);
                return if unknown.iter().chain(k).all(real) { Verdict::Open } else { Verdict::Bad };
            }
            if !md.interface(tr.me).is_some_and(|i| i.provides_directional_derivative) {
                return Verdict::Bad;
            }
            let kk = worst(k.iter().map(|vr| match md.var(*vr) {
                Some(v) if v.causality == "input" && v.ty == Ty::Real => Verdict::Good,
                Some(_) if md.states.contains(vr) => Verdict::Open,
                Some(v) if v.ty == Ty::Real && v.causality != "parameter" => Verdict::Open,
                _ => Verdict::Bad,
            }));
            worst([u, kk])
        }
        Call::OutputDerivatives(items) => {
            let max = md.cs.as_ref().map_or(0, |c| c.max_output_derivative_order as i32);
            worst(items.iter().map(|(vr, order)| match md.var(*vr) {
                Some(v)
                    if v.causality == "output"
                        && v.ty == Ty::Real
                        && v.variability == "continuous"
                        && (1..=max).contains(order) =>
                {
                    Verdict::Good
                }
                _ => Verdict::Bad,
            }))
        }
        Call::DoStep { t, h } => {
            let on_time = (t - tr.time).abs() <= 1e-12 * tr.time.abs().max(1.0);
            if !(*h > 0.0 && h.is_finite() && on_time && (t + h).is_finite()) {
                Verdict::Bad
            } else if plain {
                Verdict::Good
            } else {
                Verdict::Open
            }
        }
        Call::SetTime(t) => sure(t.is_finite()),
        Call::SetStates(x) => sure(x.len() == fmu.nx() && x.iter().all(|v| v.is_finite())),
        Call::GetArray { which, n } => sure(*n == if *which == 2 { fmu.indicators.len() } else { fmu.nx() }),
    }
}

/// Counts of one run.
#[derive(Default)]
struct Stats {
    sequences: u64,
    calls: u64,
    ok: u64,
    error: u64,
    refused_by_state: u64,
    states: HashMap<String, u64>,
}

/// Every value of an instance, as bits (None if a read failed).
type Values = Option<Vec<(Vr, u64)>>;

/// The snapshot a refused call is compared with: the state-machine position,
/// the FMU-state payload without it, and every value.
fn snapshot(inst: &Inst) -> (String, Vec<u8>, Values) {
    let bytes = inst.state_bytes();
    let (state, rest) = split_state(payload(&bytes));
    (state, rest, inst.all_values())
}

fn run_sequence(
    cat: &Catalog,
    fmu: &'static Fmu3,
    seed: u64,
    stats: &mut Stats,
    reference: &mut HashMap<(bool, bool), Vec<u64>>,
    made: &mut Vec<crate::random::Fingerprint>,
) -> Result<(), String> {
    let mut rng = Rng(seed);
    let kinds = fmu.kinds();
    let me = kinds[rng.below(kinds.len())];
    let setup = if me || !fmu.has_event_mode() || rng.chance(0.3) {
        CsSetup { event_mode_used: false, early_return_allowed: false }
    } else {
        CsSetup { event_mode_used: true, early_return_allowed: rng.chance(0.7) }
    };
    let setup = if me { default_setup(fmu) } else { setup };
    let inst =
        fmu.try_instance(me, setup, c"random3").map_err(|l| format!("instantiation refused: {:?}", l.records()))?;
    stats.sequences += 1;
    let length = 1 + rng.below(150);
    let mut g = Gen { cat, fmu, rng, events: me || setup.event_mode_used };
    let mut tr = Tracked::fresh(cat, me);
    let mut pool: Vec<(State, Tracked)> = Vec::new();
    let mut blobs: Vec<(Vec<u8>, Tracked)> = Vec::new();
    let mut done: Vec<String> = Vec::new();
    let mut result = Ok(());
    // Instantiated with loggingOn: every category is on until fmi3SetDebugLogging changes it.
    let mut enabled: Vec<String> = fmu.fmu.md.log_categories.clone();
    for i in 0..length {
        let call = g.next(&tr, me, pool.len(), blobs.len());
        stats.calls += 1;
        *stats.states.entry(tr.st.to_string()).or_default() += 1;
        done.push(format!("{}: {call:?}", tr.st));
        let status = step(cat, fmu, &inst, &call, &mut tr, &mut pool, &mut blobs, stats, &enabled);
        if let (Call::SetDebugLogging { on, categories }, Ok(OK)) = (&call, &status) {
            let all = &fmu.fmu.md.log_categories;
            for c in if categories.is_empty() { all } else { categories } {
                enabled.retain(|e| e != c);
                if *on {
                    enabled.push(c.clone());
                }
            }
        }
        if let Err(e) = status {
            result = Err(format!(
                "{} {} {setup:?}, call {i}: {e}\n  calls:\n    {}",
                fmu.name(),
                if me { "ME" } else { "CS" },
                done.join("\n    ")
            ));
            break;
        }
        if i % 3 == 2 {
            let (state, _, _) = snapshot(&inst);
            if state != tr.st.to_string() {
                result = Err(format!(
                    "after call {i} the FMU is in {state}, the test expects {}\n    {}",
                    tr.st,
                    done.join("\n    ")
                ));
                break;
            }
        }
    }
    *made = crate::random::Fingerprint::prefixes(&format!("{me} {setup:?} {length}"), done.iter().cloned());
    for (s, _) in &mut pool {
        let _ = inst.free_fmu_state(s);
    }
    if result.is_ok() {
        if inst.reset() != OK {
            return Err(format!("fmi3Reset at the end failed: {:?}", inst.log.errors()));
        }
        let want = reference.entry((me, setup.event_mode_used)).or_insert_with(|| {
            let fresh = fmu.try_instance(me, setup, c"reference").expect("instance");
            run(&fresh, 5, 0.0)
        });
        if run(&inst, 5, 0.0) != *want {
            result = Err(format!("after fmi3Reset a run differs from a fresh instance's\n    {}", done.join("\n    ")));
        }
    }
    result
}

#[allow(clippy::too_many_arguments)]
fn step(
    cat: &Catalog,
    fmu: &'static Fmu3,
    inst: &Inst,
    call: &Call,
    tr: &mut Tracked,
    pool: &mut Vec<(State, Tracked)>,
    blobs: &mut Vec<(Vec<u8>, Tracked)>,
    stats: &mut Stats,
    enabled: &[String],
) -> Result<S, String> {
    let f = call.function();
    let by_state = !allowed(f, inst, tr.st);
    let verdict = if by_state { Verdict::Bad } else { predict(cat, fmu, tr, call) };
    let before = (verdict != Verdict::Good).then(|| snapshot(inst));
    inst.log.clear();
    let (status, out) = execute(inst, call, pool, blobs);
    let ok_allowed = verdict != Verdict::Bad;
    let err_allowed = verdict != Verdict::Good;
    if !((status == OK && ok_allowed) || (status == ERROR && err_allowed)) {
        return Err(format!("{}: status {status}, verdict {verdict:?}; log {:?}", f.name(), inst.log.records()));
    }
    let records = inst.log.records();
    if let Some(r) = records.iter().find(|r| !enabled.contains(&r.category)) {
        return Err(format!("logged under {}, which is switched off: {r:?}", r.category));
    }
    let errors = inst.log.errors();
    if status == ERROR {
        stats.error += 1;
        if enabled.iter().any(|c| c == "logStatusError") && !errors.iter().any(|m| m.contains(&f.name())) {
            return Err(format!("fmi3Error without a reason naming {}: {:?}", f.name(), inst.log.records()));
        }
        if by_state {
            stats.refused_by_state += 1;
        }
        let after = snapshot(inst);
        let before = before.expect("a snapshot before every call that may fail");
        if after.0 != "Terminated" {
            return Err(format!("fmi3Error left the instance in {}", after.0));
        }
        if after.1 != before.1 || after.2 != before.2 {
            return Err(format!(
                "the refused call changed the instance:\n  before {}\n  after  {}",
                String::from_utf8_lossy(&before.1),
                String::from_utf8_lossy(&after.1)
            ));
        }
        tr.st = St::Terminated;
        return Ok(status);
    }
    stats.ok += 1;
    if !errors.is_empty() {
        return Err(format!("status OK but an error was logged: {errors:?}"));
    }
    let md = &cat.fmu.md;
    match (call, out) {
        (Call::Get { vrs, .. }, Out::Values(v)) => {
            for (vr, got) in vrs.iter().zip(v) {
                if let Some(want) = tr.values.get(vr) {
                    if got != *want {
                        return Err(format!("vr {vr} read {got:#x}, {want:#x} was set"));
                    }
                }
                if *vr == TIME_VR && got != tr.time.to_bits() {
                    return Err(format!("time read {}, the tracked time is {}", f64::from_bits(got), tr.time));
                }
                let output = md.var(*vr).is_some_and(|v| v.causality == "output" && v.ty == Ty::Real);
                if output && tr.plain() && !f64::from_bits(got).is_finite() {
                    return Err(format!("output vr {vr} = {} with plain values", f64::from_bits(got)));
                }
            }
        }
        (Call::DoStep { t, h }, Out::Step(o)) => {
            let flags = [o.event_handling_needed, o.terminate, o.early_return];
            if flags.iter().any(|b| *b > 1) {
                return Err(format!("fmi3DoStep flags {o:?}"));
            }
            let end = t + h;
            let stop = tr.stop.filter(|s| end > s + 1e-9 * s.abs().max(1.0));
            let last = o.last_successful_time;
            let want_end = stop.unwrap_or(end);
            if o.early_return == 1 {
                if !(inst.setup.early_return_allowed && last > *t && last <= want_end) {
                    return Err(format!("early return to {last} in [{t}, {want_end}] with {:?}", inst.setup));
                }
            } else if last.to_bits() != want_end.to_bits() {
                return Err(format!("lastSuccessfulTime {last}, expected {want_end}"));
            }
            if o.event_handling_needed == 1 && !inst.setup.event_mode_used {
                return Err(format!("eventHandlingNeeded {o:?} with {:?}", inst.setup));
            }
            if (o.terminate == 1) != (o.early_return == 0 && stop.is_some()) {
                return Err(format!("terminateSimulation {o:?}, stop {stop:?}"));
            }
            tr.time = last;
            tr.event_pending = o.event_handling_needed == 1;
        }
        (Call::UpdateDiscreteStates, Out::Update(u)) => {
            let flags = [
                u.discrete_states_need_update,
                u.terminate,
                u.nominals_changed,
                u.values_changed,
                u.next_event_time_defined,
            ];
            if flags.iter().any(|b| *b > 1) {
                return Err(format!("fmi3UpdateDiscreteStates flags {u:?}"));
            }
            if u.next_event_time_defined == 1 && !(u.next_event_time.is_finite() && u.next_event_time >= tr.time) {
                return Err(format!("next event time {} at t = {}", u.next_event_time, tr.time));
            }
        }
        (Call::GetArray { which: 3, .. }, Out::Reals(x)) if x.iter().any(|v| !(v.is_finite() && *v > 0.0)) => {
            return Err(format!("nominals {x:?}"));
        }
        _ => {}
    }
    apply(cat, inst, tr, call, pool, blobs);
    Ok(status)
}

enum Out {
    None,
    Values(Vec<u64>),
    Reals(Vec<f64>),
    Step(StepOut),
    Update(Update),
}

fn execute(inst: &Inst, call: &Call, pool: &mut Vec<(State, Tracked)>, blobs: &[(Vec<u8>, Tracked)]) -> (S, Out) {
    let fns = &inst.fmu.fmi;
    let c = inst.c;
    match call {
        Call::SetDebugLogging { on, categories } => {
            let owned: Vec<std::ffi::CString> =
                categories.iter().map(|s| std::ffi::CString::new(s.as_str()).unwrap_or_default()).collect();
            let ptrs: Vec<*const std::ffi::c_char> = owned.iter().map(|s| s.as_ptr()).collect();
            // SAFETY: ptrs holds ptrs.len() C strings.
            (unsafe { (fns.set_debug_logging)(c, u8::from(*on), ptrs.len(), ptrs.as_ptr()) }, Out::None)
        }
        Call::EnterInit { start, stop } => (inst.enter_init(*start, *stop), Out::None),
        Call::ExitInit => (inst.exit_init(), Out::None),
        Call::EnterEventMode => (inst.enter_event_mode(), Out::None),
        Call::EnterStepMode => (inst.enter_step_mode(), Out::None),
        Call::EnterCt => (inst.enter_ct(), Out::None),
        Call::Terminate => (inst.terminate(), Out::None),
        Call::Reset => (inst.reset(), Out::None),
        Call::Get { ty, vrs } => match ty {
            Ty::Integer => {
                let (s, v) = inst.get_i32(vrs);
                (s, Out::Values(v.into_iter().map(|x| x as i64 as u64).collect()))
            }
            Ty::Boolean => {
                let (s, v) = inst.get_bool(vrs);
                (s, Out::Values(v.into_iter().map(u64::from).collect()))
            }
            _ => {
                let (s, v) = inst.get_f64(vrs);
                (s, Out::Values(v.into_iter().map(f64::to_bits).collect()))
            }
        },
        Call::SetF64(items) => {
            let (vrs, x): (Vec<Vr>, Vec<f64>) = items.iter().copied().unzip();
            (inst.set_f64(&vrs, &x), Out::None)
        }
        Call::SetI32(items) => {
            let (vrs, x): (Vec<Vr>, Vec<i32>) = items.iter().copied().unzip();
            (inst.set_i32(&vrs, &x), Out::None)
        }
        Call::SetBool(items) => {
            let (vrs, x): (Vec<Vr>, Vec<bool>) = items.iter().copied().unzip();
            (inst.set_bool(&vrs, &x), Out::None)
        }
        Call::GetState(slot) => {
            let mut s: State = slot.map_or(null_mut(), |i| pool[i].0);
            let status = inst.get_fmu_state(&mut s);
            if status == OK && slot.is_none() {
                pool.push((s, Tracked::fresh_placeholder()));
            }
            (status, Out::None)
        }
        Call::SetState(h) => (inst.set_fmu_state(h.map_or(null_mut(), |i| pool[i].0)), Out::None),
        Call::FreeState(i) => {
            let mut s = pool[*i].0;
            let status = inst.free_fmu_state(&mut s);
            if status == OK {
                pool.remove(*i);
            }
            (status, Out::None)
        }
        Call::Serialize(i) => match inst.serialize(pool[*i].0) {
            Ok(bytes) => (OK, Out::Values(bytes.into_iter().map(u64::from).collect())),
            Err(s) => (s, Out::None),
        },
        Call::Deserialize(i, flip) => {
            let mut bytes = blobs[*i].0.clone();
            if let Some(k) = flip {
                let n = bytes.len();
                bytes[k % n] ^= 0x04;
            }
            let mut s: State = null_mut();
            let status = inst.deserialize(&bytes, &mut s);
            if status == OK {
                pool.push((s, Tracked::fresh_placeholder()));
            }
            (status, Out::None)
        }
        Call::Derivative { adjoint, unknown, known, seed } => {
            let n = if *adjoint { known.len() } else { unknown.len() };
            let mut out = vec![f64::NAN; n];
            let g = if *adjoint { fns.get_adjoint_derivative } else { fns.get_directional_derivative };
            // SAFETY: each array holds the count passed with it.
            let s = unsafe {
                g(
                    c,
                    unknown.as_ptr(),
                    unknown.len(),
                    known.as_ptr(),
                    known.len(),
                    seed.as_ptr(),
                    seed.len(),
                    out.as_mut_ptr(),
                    out.len(),
                )
            };
            (s, Out::Reals(out))
        }
        Call::OutputDerivatives(items) => {
            let (vrs, orders): (Vec<Vr>, Vec<i32>) = items.iter().copied().unzip();
            let mut out = vec![f64::NAN; vrs.len()];
            // SAFETY: each array holds the count passed with it.
            let s = unsafe {
                (fns.get_output_derivatives)(c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), out.as_mut_ptr(), out.len())
            };
            (s, Out::Reals(out))
        }
        Call::DoStep { t, h } => {
            let (s, o) = inst.do_step(*t, *h);
            (s, Out::Step(o))
        }
        Call::UpdateDiscreteStates => {
            let (s, u) = inst.update_discrete_states();
            (s, Out::Update(u))
        }
        Call::CompletedIntegratorStep => (inst.completed_integrator_step().0, Out::None),
        Call::SetTime(t) => (inst.set_time(*t), Out::None),
        Call::SetStates(x) => (inst.set_states(x), Out::None),
        Call::GetArray { which, n } => {
            let (s, v) = inst.get_array(*which, *n);
            (s, Out::Reals(v))
        }
    }
}

impl Tracked {
    /// What a state just made holds, until `apply` fills it in right after the call.
    fn fresh_placeholder() -> Self {
        Self {
            me: false,
            st: St::Instantiated,
            time: f64::NAN,
            stop: None,
            values: HashMap::new(),
            tainted: true,
            event_pending: false,
        }
    }
}

/// The tracked state after a successful call.
fn apply(
    cat: &Catalog,
    inst: &Inst,
    tr: &mut Tracked,
    call: &Call,
    pool: &mut [(State, Tracked)],
    blobs: &mut Vec<(Vec<u8>, Tracked)>,
) {
    let md = &cat.fmu.md;
    match call {
        Call::EnterInit { start, stop } => {
            tr.st = St::InitializationMode;
            tr.time = *start;
            tr.stop = *stop;
        }
        Call::ExitInit => tr.st = if inst.me || inst.setup.event_mode_used { St::EventMode } else { St::StepMode },
        Call::EnterEventMode => {
            tr.st = St::EventMode;
            tr.event_pending = false;
        }
        Call::EnterStepMode => tr.st = St::StepMode,
        Call::EnterCt => tr.st = St::ContinuousTimeMode,
        Call::Terminate => tr.st = St::Terminated,
        Call::Reset => *tr = Tracked::fresh(cat, tr.me),
        Call::SetF64(items) => {
            for (vr, x) in items {
                if md.var(*vr).is_some_and(|v| !plain_real(cat, v, *x)) {
                    tr.tainted = true;
                }
                tr.values.insert(*vr, x.to_bits());
            }
        }
        Call::SetI32(items) => items.iter().for_each(|(vr, x)| {
            tr.values.insert(*vr, *x as i64 as u64);
        }),
        Call::SetBool(items) => items.iter().for_each(|(vr, x)| {
            tr.values.insert(*vr, u64::from(*x));
        }),
        Call::GetState(Some(i)) => pool[*i].1 = tr.clone(),
        Call::GetState(None) => {
            if let Some(last) = pool.last_mut() {
                last.1 = tr.clone();
            }
        }
        Call::SetState(Some(i)) => *tr = pool[*i].1.clone(),
        Call::Serialize(i) => {
            let bytes = inst.serialize(pool[*i].0).expect("serialized just before");
            blobs.push((bytes, pool[*i].1.clone()));
        }
        Call::Deserialize(i, _) => {
            if let Some(last) = pool.last_mut() {
                last.1 = blobs[*i].1.clone();
            }
        }
        Call::SetTime(t) => tr.time = *t,
        _ => {}
    }
}

pub fn random_call_sequences(fmu: &'static Fmu3) {
    let cat = Catalog::new(fmu.fmu);
    let key = format!("{}/fmi3", fmu.name());
    let kept = crate::random::regressions_of(&key);
    let mut stats = Stats::default();
    let mut reference = HashMap::new();
    let started = std::time::Instant::now();
    for r in &kept {
        crate::random::check_regression(&key, r, |made| {
            run_sequence(&cat, fmu, r.seed, &mut stats, &mut reference, made)
        });
    }
    let (seed, origin) = run_seed();
    let (n, why) = sequences(fmu.fmu);
    let mut failure = None;
    for i in 0..n {
        let s = sequence_seed(seed, i);
        let mut made = Vec::new();
        if let Err(e) = run_sequence(&cat, fmu, s, &mut stats, &mut reference, &mut made) {
            failure = Some((s, e, made));
            break;
        }
    }
    let running: u64 = spec::RUNNING.iter().map(|s| stats.states.get(&s.to_string()).copied().unwrap_or(0)).sum();
    let all =
        [St::Instantiated, St::InitializationMode, St::EventMode, St::ContinuousTimeMode, St::StepMode, St::Terminated];
    let per_state: Vec<String> = all
        .iter()
        .filter_map(|s| stats.states.get(&s.to_string()).map(|n| format!("{s} {:.1} %", pct(*n, stats.calls))))
        .collect();
    let _ = writeln!(
        std::io::stderr(),
        "conformance random {key}: seed {seed:#018x} ({origin}), {} regression and {} new sequences ({why}), \
         {} calls in {:.1} s (OK {:.1} %, Error {:.1} %, refused by the state machine {:.1} %); \
         calls per state: {}; in EventMode/StepMode/ContinuousTimeMode: {:.1} %",
        kept.len(),
        stats.sequences - kept.len() as u64,
        stats.calls,
        started.elapsed().as_secs_f64(),
        pct(stats.ok, stats.calls),
        pct(stats.error, stats.calls),
        pct(stats.refused_by_state, stats.calls),
        per_state.join(", "),
        pct(running, stats.calls),
    );
    if let Some((s, e, made)) = failure {
        panic!(
            "{key}: sequence {s:#018x} of the run with seed {seed:#018x} failed:\n{e}\n\
             Rerun the whole run with CONFORMANCE_SEED={seed:#x}. To keep the sequence as a regression case, \
             add the line\n    {key} {s:#018x} {}  # what it found\nto tests/conformance/regressions.txt",
            crate::random::Fingerprint::of(&made)
        );
    }
    assert!(
        pct(running, stats.calls) >= 40.0,
        "{key}: only {:.1} % of the calls were made running",
        pct(running, stats.calls)
    );
}
