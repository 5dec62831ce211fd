//! The oracle: what the standard and the FMU's XML say a call must return,
//! from the tracked state of the instance. The state machine is the
//! standard's tables (`spec::TABLE`, written from the standard, not from
//! fmi2/src/state.rs); the argument rules are those of the standard and the
//! XML (known value references of the right type, section 2.2.7 for which
//! variable may be set when, finite values within [min, max], h > 0,
//! currentCommunicationPoint = time, the stop time, array sizes, NULL
//! pointers). Where the XML leaves it open (a model may refuse legal but
//! extreme values, e.g. a mass of 0 inside min = 0), the oracle allows
//! fmi2OK or fmi2Error.

use super::generator::{Bytes, Call, Catalog, Handle, Slot};
use crate::spec::{self, SetPhase, St, Ty, Var};
use std::collections::HashMap;

pub const B_OK: u8 = 1;
pub const B_WARNING: u8 = 2;
pub const B_DISCARD: u8 = 4;
pub const B_ERROR: u8 = 8;

/// What the test knows of an instance: everything an FMU state restores.
#[derive(Clone, Debug)]
pub struct Tracked {
    pub me: bool,
    pub st: St,
    pub time: f64,
    pub stop: Option<f64>,
    /// Values of the inputs and parameters, as bits (None: not known, e.g.
    /// an input moved by its derivative during a step).
    pub values: HashMap<u32, Option<u64>>,
    /// Model Exchange continuous states, while known.
    pub x: Option<Vec<f64>>,
    /// Inputs with a derivative set (fmi2SetRealInputDerivatives).
    pub moving: Vec<u32>,
    /// A legal but extreme value was set since the last reset: the model
    /// may refuse to step, and outputs may overflow.
    pub tainted: bool,
}

impl Tracked {
    pub fn fresh(cat: &Catalog, me: bool) -> Self {
        let values = cat.vars.iter().filter(|v| tracked_var(v)).map(|v| (v.vr, Some(start_bits(v)))).collect();
        Self { me, st: St::Instantiated, time: 0.0, stop: None, values, x: None, moving: Vec::new(), tainted: false }
    }

    /// Whether the ride on is plain: no extreme value since the last reset.
    pub fn plain(&self) -> bool {
        !self.tainted && self.time.abs() < 1e6
    }
}

/// Inputs and parameters of the types the test tracks.
fn tracked_var(v: &Var) -> bool {
    matches!(v.causality.as_str(), "input" | "parameter") && v.ty != Ty::String
}

fn start_bits(v: &Var) -> u64 {
    let s = v.start.unwrap_or(0.0);
    match v.ty {
        Ty::Real => s.to_bits(),
        _ => s as i64 as u64,
    }
}

/// How sure the oracle is of an argument list.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verdict {
    Good,
    Open,
    Bad,
}

pub fn worst(v: impl IntoIterator<Item = Verdict>) -> Verdict {
    v.into_iter().max().unwrap_or(Verdict::Good)
}

/// The prediction for one call.
#[derive(Clone, Debug)]
pub struct Expect {
    /// The statuses allowed (bits B_OK, B_DISCARD, B_ERROR).
    pub mask: u8,
    /// If refused by the state machine: words the logged error must contain.
    pub state_refusal: Option<String>,
}

fn kind_name(me: bool) -> &'static str {
    if me { "Model Exchange" } else { "Co-Simulation" }
}

/// A Real value for `v` is legal by the XML: finite and within [min, max].
pub fn legal_real(v: &Var, x: f64) -> bool {
    x.is_finite() && v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m)
}

/// A legal value the model must take: within the range the generator's
/// valid values come from (start ± 3 steps, inside the XML's bounds).
pub fn plain_real(cat: &Catalog, v: &Var, x: f64) -> bool {
    let md = &cat.fmu.md;
    let (a, b) = (md.valid_value(v, -3.0), md.valid_value(v, 3.0));
    legal_real(v, x) && x >= a.min(b) && x <= a.max(b) && !(x == 0.0 && x.is_sign_negative())
}

fn typed(cat: &Catalog, vr: u32, ty: Ty) -> Result<&Var, Verdict> {
    match cat.fmu.md.var(vr) {
        Some(v) if v.ty == ty => Ok(v),
        _ => Err(Verdict::Bad),
    }
}

/// The verdict on setting each of `items` in the tracked state.
fn set_verdict<T>(
    cat: &Catalog,
    tr: &Tracked,
    ty: Ty,
    items: &[(u32, T)],
    value: impl Fn(&Var, &T) -> Verdict,
) -> Verdict {
    let phase = SetPhase::of(tr.st).unwrap_or(SetPhase::Running);
    worst(items.iter().map(|(vr, x)| match typed(cat, *vr, ty) {
        Err(v) => v,
        Ok(var) if !var.settable(phase) => Verdict::Bad,
        Ok(var) => value(var, x),
    }))
}

/// What the standard says `call` returns on an instance in the tracked state.
pub fn predict(
    cat: &Catalog,
    tr: &Tracked,
    call: &Call,
    states: &[(crate::common::FmuState, Tracked)],
    blobs: &[(Vec<u8>, Tracked)],
) -> Expect {
    let f = call.function();
    let md = &cat.fmu.md;
    if !spec::allowed(f, tr.me, tr.st) {
        let words = if spec::allowed_anywhere(f, tr.me) {
            format!("{}: not allowed in state {}", f.name(), tr.st)
        } else {
            format!("{}: only for {} instances", f.name(), kind_name(!tr.me))
        };
        return Expect { mask: B_ERROR, state_refusal: Some(words) };
    }
    let cs = md.cs.as_ref();
    let nx = md.states.len();
    let plain = tr.plain();
    let (verdict, mask_good) = match call {
        Call::SetDebugLogging { categories, null_array, .. } => {
            let bad =
                (*null_array && !categories.is_empty()) || categories.iter().any(|c| !md.log_categories.contains(c));
            (if bad { Verdict::Bad } else { Verdict::Good }, B_OK)
        }
        Call::SetupExperiment { start, stop, .. } => {
            let ok = start.is_finite() && stop.is_none_or(|s| s.is_finite() && s >= *start);
            (if ok { Verdict::Good } else { Verdict::Bad }, B_OK)
        }
        Call::EnterInitializationMode | Call::Terminate | Call::Reset => (Verdict::Good, B_OK),
        Call::ExitInitializationMode => (if plain { Verdict::Good } else { Verdict::Open }, B_OK),
        Call::Get { ty, vrs } => {
            (worst(vrs.iter().map(|vr| typed(cat, *vr, *ty).err().unwrap_or(Verdict::Good))), B_OK)
        }
        Call::SetReal { items } => (
            set_verdict(cat, tr, Ty::Real, items, |v, x| {
                if !legal_real(v, *x) {
                    Verdict::Bad
                } else if plain_real(cat, v, *x) {
                    Verdict::Good
                } else {
                    Verdict::Open
                }
            }),
            B_OK,
        ),
        Call::SetInteger { items } => (
            set_verdict(cat, tr, Ty::Integer, items, |v, x| {
                let x = f64::from(*x);
                if v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m) { Verdict::Bad } else { Verdict::Good }
            }),
            B_OK,
        ),
        Call::SetBoolean { items } => (set_verdict(cat, tr, Ty::Boolean, items, |_, _| Verdict::Good), B_OK),
        Call::SetString { items } => (set_verdict(cat, tr, Ty::String, items, |_, _| Verdict::Good), B_OK),
        Call::NullArray { .. } => (Verdict::Bad, B_OK),
        Call::GetFMUstate(slot) => (if *slot == Slot::NullPtr { Verdict::Bad } else { Verdict::Good }, B_OK),
        Call::SetFMUstate(h) => {
            let v = match h {
                Handle::Live(i) => {
                    let saved = &states[*i].1;
                    if saved.me != tr.me { Verdict::Bad } else { Verdict::Good }
                }
                _ => Verdict::Bad,
            };
            (v, B_OK)
        }
        Call::FreeFMUstate(h) => {
            (if matches!(h, Handle::Live(_) | Handle::Null) { Verdict::Good } else { Verdict::Bad }, B_OK)
        }
        Call::SerializedFMUstateSize(h) => {
            (if matches!(h, Handle::Live(_)) { Verdict::Good } else { Verdict::Bad }, B_OK)
        }
        Call::SerializeFMUstate(h, delta) => {
            let v = if matches!(h, Handle::Live(_)) && *delta >= 0 { Verdict::Good } else { Verdict::Bad };
            (v, B_OK)
        }
        Call::DeSerializeFMUstate(bytes, slot) => {
            let v = match (bytes, slot) {
                (_, Slot::NullPtr) => Verdict::Bad,
                (Bytes::Blob(i), _) => {
                    // A state of the other interface may be refused here or on restore.
                    let saved = &blobs[*i].1;
                    if saved.me == tr.me { Verdict::Good } else { Verdict::Open }
                }
                (
                    Bytes::Appended(..)
                    | Bytes::Flipped(..)
                    | Bytes::Truncated(..)
                    | Bytes::OtherFmu(_)
                    | Bytes::Null(_),
                    _,
                ) => Verdict::Bad,
                (Bytes::Random(_), _) => Verdict::Bad,
            };
            (v, B_OK)
        }
        Call::GetDirectionalDerivative { unknown, known, seed } => {
            let provides = md.interface(tr.me).is_some_and(|i| i.provides_directional_derivative);
            let unknowns: Vec<u32> =
                md.outputs.iter().chain(if tr.me { md.derivatives.as_slice() } else { &[] }).copied().collect();
            let is_input = |vr: &u32| md.var(*vr).is_some_and(|v| v.causality == "input" && v.ty == Ty::Real);
            let seeds = if seed.iter().all(|x| x.is_finite()) { Verdict::Good } else { Verdict::Bad };
            let v = if seeds == Verdict::Bad {
                Verdict::Bad
            } else if unknown.is_empty() || known.is_empty() {
                // Nothing to compute, but every value reference must still name a Real.
                let real = |vr: &u32| md.var(*vr).is_some_and(|v| v.ty == Ty::Real);
                if unknown.iter().chain(known).all(real) { Verdict::Good } else { Verdict::Bad }
            } else if !provides {
                Verdict::Bad
            } else {
                let u = worst(unknown.iter().map(|vr| match md.var(*vr) {
                    Some(v) if v.ty == Ty::Real && unknowns.contains(vr) => Verdict::Good,
                    Some(v) if v.ty == Ty::Real && v.causality != "parameter" => Verdict::Open,
                    _ => Verdict::Bad,
                }));
                let k = worst(known.iter().map(|vr| match md.var(*vr) {
                    Some(_) if is_input(vr) || (tr.me && md.states.contains(vr)) => Verdict::Good,
                    Some(v) if v.ty == Ty::Real && v.causality != "parameter" => Verdict::Open,
                    _ => Verdict::Bad,
                }));
                worst([u, k])
            };
            (v, B_OK)
        }
        Call::SetRealInputDerivatives { items } => {
            let can = cs.is_some_and(|c| c.can_interpolate_inputs);
            let v = worst(items.iter().map(|(vr, order, x)| match md.var(*vr) {
                Some(v) if v.causality == "input" && v.ty == Ty::Real && can && *order == 1 && x.is_finite() => {
                    if x.abs() <= 1.0 {
                        Verdict::Good
                    } else {
                        Verdict::Open
                    }
                }
                Some(v) if v.causality == "input" && v.ty == Ty::Real && can && *order == 2 && x.is_finite() => {
                    Verdict::Open
                }
                _ => Verdict::Bad,
            }));
            (v, B_OK)
        }
        Call::GetRealOutputDerivatives { items } => {
            let max = cs.map_or(0, |c| c.max_output_derivative_order as i32);
            let v = worst(items.iter().map(|(vr, order)| match md.var(*vr) {
                Some(v)
                    if v.causality == "output"
                        && v.ty == Ty::Real
                        && v.variability == "continuous"
                        && (1..=max).contains(order) =>
                {
                    Verdict::Good
                }
                _ => Verdict::Bad,
            }));
            (v, B_OK)
        }
        Call::DoStep { t, h } => {
            let on_time = (t - tr.time).abs() <= 1e-12 * tr.time.abs().max(1.0);
            if !(*h > 0.0 && h.is_finite() && on_time && (t + h).is_finite()) {
                (Verdict::Bad, B_OK)
            } else {
                let past_stop = tr.stop.is_some_and(|s| t + h > s + 1e-9 * s.abs().max(1.0));
                let mask = if past_stop { B_DISCARD } else { B_OK };
                // Tiny or huge steps, and steps of an extreme model, may be refused with a reason.
                let sure = plain && (1e-6..=10.0).contains(h);
                (if sure { Verdict::Good } else { Verdict::Open }, mask)
            }
        }
        Call::CancelStep => (Verdict::Bad, B_OK),
        Call::Status { func, kind } => {
            // fmi2StatusKind: 0 DoStepStatus, 1 PendingStatus, 2 LastSuccessfulTime, 3 Terminated.
            match (func, kind) {
                (0, 0) | (4, 1) => (Verdict::Good, B_DISCARD),
                (1, 2) | (3, 3) => (Verdict::Good, B_OK),
                (2, _) => (Verdict::Bad, B_OK),
                _ => (Verdict::Open, B_DISCARD),
            }
        }
        Call::EnterEventMode | Call::EnterContinuousTimeMode => (Verdict::Good, B_OK),
        Call::NewDiscreteStates | Call::CompletedIntegratorStep { .. } => {
            (if plain { Verdict::Good } else { Verdict::Open }, B_OK)
        }
        Call::SetTime(t) => (if t.is_finite() { Verdict::Good } else { Verdict::Bad }, B_OK),
        Call::SetContinuousStates(x) => {
            let v = if x.len() != nx || !x.iter().all(|v| v.is_finite()) {
                Verdict::Bad
            } else if x.iter().all(|v| v.abs() < 1e3) {
                Verdict::Good
            } else {
                Verdict::Open
            };
            (v, B_OK)
        }
        Call::GetArray { which, n } => {
            let right = if *which == 2 { md.number_of_event_indicators } else { nx };
            (if *n == right { Verdict::Good } else { Verdict::Bad }, B_OK)
        }
    };
    let mask = match verdict {
        Verdict::Good => mask_good,
        Verdict::Open => mask_good | B_OK | B_ERROR,
        Verdict::Bad => B_ERROR,
    };
    Expect { mask, state_refusal: None }
}

/// The tracked state after `call` returned `status` (not fmi2Error).
pub fn apply(cat: &Catalog, tr: &mut Tracked, call: &Call, status: i32) {
    let md = &cat.fmu.md;
    let ok = status == crate::common::OK;
    match call {
        Call::SetupExperiment { start, stop, .. } => {
            tr.time = *start;
            tr.stop = *stop;
        }
        Call::EnterInitializationMode => tr.st = St::InitializationMode,
        Call::ExitInitializationMode => {
            tr.st = if tr.me { St::EventMode } else { St::StepComplete };
            tr.x = None;
        }
        Call::Terminate => tr.st = St::Terminated,
        Call::Reset => {
            let moving = Vec::new();
            *tr = Tracked { moving, ..Tracked::fresh(cat, tr.me) };
        }
        Call::SetReal { items } => {
            for (vr, x) in items {
                if let Some(v) = md.var(*vr) {
                    if !plain_real(cat, v, *x) {
                        tr.tainted = true;
                    }
                }
                tr.values.insert(*vr, Some(x.to_bits()));
            }
        }
        Call::SetInteger { items } => {
            for (vr, x) in items {
                tr.values.insert(*vr, Some(*x as i64 as u64));
            }
        }
        Call::SetBoolean { items } => {
            for (vr, x) in items {
                tr.values.insert(*vr, Some(u64::from(*x)));
            }
        }
        Call::SetRealInputDerivatives { items } => {
            for (vr, _, x) in items {
                if *x != 0.0 && !tr.moving.contains(vr) {
                    tr.moving.push(*vr);
                }
                if x.abs() > 1.0 {
                    tr.tainted = true;
                }
            }
        }
        Call::DoStep { t, h } if ok => {
            tr.time = t + h;
            for vr in &tr.moving {
                tr.values.insert(*vr, None);
            }
        }
        Call::DoStep { .. } => {
            // fmi2Discard: stepped to stopTime.
            tr.time = tr.stop.expect("a discard comes from the stop time");
            tr.st = St::StepFailed;
            for vr in &tr.moving {
                tr.values.insert(*vr, None);
            }
        }
        Call::EnterEventMode => {
            tr.st = St::EventMode;
        }
        Call::EnterContinuousTimeMode => tr.st = St::ContinuousTimeMode,
        Call::NewDiscreteStates => tr.x = None,
        Call::SetTime(t) => {
            tr.time = *t;
            if t.abs() > 1e6 {
                tr.tainted = true;
            }
        }
        Call::SetContinuousStates(x) => {
            if x.iter().any(|v| v.abs() >= 1e3) {
                tr.tainted = true;
            }
            tr.x = Some(x.clone());
        }
        _ => {}
    }
}
