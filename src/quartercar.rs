//! The QuarterCar FMU model: maps the variables of modelDescription.xml onto
//! the physics, by name. Which physics quantity a variable is follows from
//! the names the physics gives its parameters, inputs, outputs and states;
//! the constants below check at compile time that every variable has one
//! and every physics quantity has its variable, with the XML's start values
//! equal to the physics defaults. The stepping, the outputs and the events
//! are the physics' [`Simulator`]'s.

use crate::fmi::{Causality, Log, Model, Phase, Severity, no_variable};
use crate::md::{self, BooleanVar, IntegerVar, RealVar, same_name};
use crate::physics::METRICS;
use crate::physics::model::{NX, NY, inp, out, st};
use crate::physics::{
    Extra, Flag, Known, Note, Param, Parameters, Road, RoadParams, RoadReal, RoadType, Simulator, Unknown,
};

/// Nominal magnitudes of [y_A, v_A, y_R, v_R] for Model Exchange solvers
/// (fmpy's CVode uses rtol·nominal as the absolute tolerance): road
/// displacements of centimetres, speeds of decimetres per second.
const NOMINALS: [f64; NX] = [0.01, 0.1, 0.01, 0.1];

/// One quarter car: the road parameters as set, and the simulator (with
/// the parameters, state, inputs and ride metrics).
#[derive(Clone, Debug)]
pub struct QuarterCar {
    road: RoadParams,
    /// Why the current road parameters are refused (reported at initialization).
    road_error: Option<String>,
    sim: Simulator,
}

/// What an FMU state holds of the model.
pub use crate::physics::Saved as Snapshot;

/// A Real variable as the physics sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Role {
    Parameter(Param),
    Road(RoadReal),
    /// Index into [`Input`].
    Input(usize),
    /// Index into [`Output`].
    Output(usize),
    Extra(Extra),
    /// Index into [`State`] of the state it is the derivative of.
    Derivative(usize),
}

/// The index of `name` in `names`.
const fn position(names: &[&str], name: &str) -> Option<usize> {
    let mut i = 0;
    while i < names.len() {
        if same_name(names[i], name) {
            return Some(i);
        }
        i += 1;
    }
    None
}

/// The role of a Real variable, by its name and causality; a variable the
/// physics has no quantity for fails the build.
const fn role_of(var: RealVar) -> Role {
    let name = var.name();
    let role = match var.causality() {
        Causality::Parameter => match Param::named(name) {
            Some(p) => Some(Role::Parameter(p)),
            None => {
                let mut found = None;
                let mut i = 0;
                while i < RoadReal::ALL.len() {
                    if same_name(RoadReal::ALL[i].name(), name) {
                        found = Some(Role::Road(RoadReal::ALL[i]));
                    }
                    i += 1;
                }
                found
            }
        },
        Causality::Input => match position(&inp::NAMES, name) {
            Some(i) => Some(Role::Input(i)),
            None => None,
        },
        Causality::Output => match position(&out::NAMES, name) {
            Some(i) => Some(Role::Output(i)),
            None => {
                let mut found = None;
                let mut i = 0;
                while i < Extra::ALL.len() {
                    if same_name(Extra::ALL[i].name(), name) {
                        found = Some(Role::Extra(Extra::ALL[i]));
                    }
                    i += 1;
                }
                found
            }
        },
        Causality::Local => {
            // A state derivative: the physics index of its state.
            let mut found = None;
            let mut k = 0;
            while k < md::CONTINUOUS_STATES.len() {
                let (state, der) = md::CONTINUOUS_STATES[k];
                if der as usize == var as usize {
                    found = match position(&st::NAMES, state.name()) {
                        Some(i) => Some(Role::Derivative(i)),
                        None => None,
                    };
                }
                k += 1;
            }
            found
        }
        _ => None,
    };
    match role {
        Some(role) => role,
        None => panic!("a Real variable of modelDescription.xml has no physics quantity of that name and causality"),
    }
}

/// The role of every Real variable, indexed by its position in
/// `RealVar::ALL` (its discriminant): one load per value on the Get/Set path.
const ROLES: [Role; RealVar::ALL.len()] = {
    let mut table = [Role::Input(0); RealVar::ALL.len()];
    let mut i = 0;
    while i < table.len() {
        table[i] = role_of(RealVar::ALL[i]);
        i += 1;
    }
    table
};

/// The Boolean parameters by the discriminant of their variable (None: `contact`).
const FLAGS: [Option<Flag>; BooleanVar::ALL.len()] = {
    let mut table = [None; BooleanVar::ALL.len()];
    let mut i = 0;
    while i < table.len() {
        let var = BooleanVar::ALL[i];
        table[i] = Flag::named(var.name());
        let is_parameter = matches!(var.causality(), Causality::Parameter);
        assert!(table[i].is_some() == is_parameter, "a Boolean parameter of the XML is no Flag of the physics");
        i += 1;
    }
    table
};

/// Every physics quantity has its variable, and the XML's start values are
/// the physics defaults.
const _: () = {
    let d = Parameters::DEFAULT;
    let mut i = 0;
    while i < Param::ALL.len() {
        let p = Param::ALL[i];
        match RealVar::named(p.name()) {
            Some(var) => match var.start() {
                Some(start) => {
                    assert!(start.to_bits() == d.get(p).to_bits(), "a parameter's XML start is not its default")
                }
                None => panic!("a parameter has no XML start"),
            },
            None => panic!("a Param of the physics has no Real variable"),
        }
        i += 1;
    }
    let mut i = 0;
    while i < Flag::ALL.len() {
        let f = Flag::ALL[i];
        match BooleanVar::named(f.name()) {
            Some(var) => {
                assert!(matches!(var.start(), Some(v) if v == d.flag(f)), "a flag's XML start is not its default")
            }
            None => panic!("a Flag of the physics has no Boolean variable"),
        }
        i += 1;
    }
    let mut i = 0;
    while i < out::NAMES.len() {
        assert!(RealVar::named(out::NAMES[i]).is_some(), "an output of the physics has no variable");
        i += 1;
    }
    let mut i = 0;
    while i < inp::NAMES.len() {
        assert!(RealVar::named(inp::NAMES[i]).is_some(), "an input of the physics has no variable");
        i += 1;
    }
    // The XML's states in the physics' order.
    assert!(md::CONTINUOUS_STATES.len() == NX, "the XML's continuous states are not the physics' states");
    let mut i = 0;
    while i < NX {
        assert!(
            same_name(md::CONTINUOUS_STATES[i].0.name(), st::NAMES[i]),
            "the XML's states are not in physics order"
        );
        i += 1;
    }
};

#[inline]
fn role(var: RealVar) -> Role {
    ROLES[var as usize]
}

/// The state index of a continuous-state variable (ModelStructure/Derivatives order).
fn state_index(var: RealVar) -> Option<usize> {
    md::CONTINUOUS_STATES.iter().position(|(s, _)| *s == var)
}

/// Whether `var` may be set to `value` in `phase`, and if not, why.
fn refusal(var: RealVar, value: f64, phase: Phase) -> Result<(), String> {
    let name = var.name();
    phase.may_set(var.causality(), var.variability()).map_err(|why| format!("{name} {why}"))?;
    match role(var) {
        Role::Parameter(p) => p.check(value).map_err(|e| e.to_string())?,
        _ if !value.is_finite() => return Err(format!("{name} = {value} refused: must be finite")),
        _ => {}
    }
    let (lo, hi) = var.range();
    if value < lo || value > hi {
        return Err(format!("{name} = {value} refused: outside [min, max] = [{lo}, {hi}] of modelDescription.xml"));
    }
    Ok(())
}

fn real(vr: u32) -> Result<RealVar, String> {
    RealVar::from_vr(vr).ok_or_else(|| no_variable::<QuarterCar>(vr, "Real"))
}

fn road_defaults() -> RoadParams {
    let r = |var: RealVar| var.start().unwrap_or(0.0);
    let i = |var: IntegerVar| var.start().unwrap_or(0);
    RoadParams {
        kind: RoadType::from_code(i(IntegerVar::roadType)).unwrap_or(RoadType::None),
        height: r(RealVar::roadHeight),
        length: r(RealVar::roadLength),
        start: r(RealVar::roadStart),
        frequency: r(RealVar::roadFrequency),
        v: r(RealVar::v),
        class: i(IntegerVar::roadClass),
        w: r(RealVar::w),
        seed: i(IntegerVar::roadSeed),
    }
}

/// The physics' notes on a step, as Info messages.
fn noted(log: &dyn Log) -> impl FnMut(Note) + '_ {
    move |note| log.log_with(Severity::Info, || note.to_string())
}

/// The largest value reference of a Real variable.
const MAX_REAL_VR: usize = {
    let (mut max, mut i) = (0, 0);
    while i < RealVar::ALL.len() {
        if RealVar::ALL[i].vr() as usize > max {
            max = RealVar::ALL[i].vr() as usize;
        }
        i += 1;
    }
    max
};

/// Where a read finds a Real by value reference: output i at i and ride
/// metric k at NY + k (values computed once per step), any other Real
/// variable at [`BY_ROLE`].
const SLOTS: [u8; MAX_REAL_VR + 1] = {
    let mut table = [BY_ROLE; MAX_REAL_VR + 1];
    let mut i = 0;
    while i < RealVar::ALL.len() {
        table[RealVar::ALL[i].vr() as usize] = match ROLES[i] {
            Role::Output(k) => k as u8,
            Role::Extra(m) => match m.metric() {
                Some(k) => (NY + k) as u8,
                None => BY_ROLE,
            },
            _ => BY_ROLE,
        };
        i += 1;
    }
    table
};

/// [`SLOTS`] of a value reference that is no output or metric.
const BY_ROLE: u8 = u8::MAX;

/// The Real variable `vr` (None: no Real variable), from the values the
/// simulator computed once for this read: outputs and metrics by their
/// slot, the rest by role.
#[inline]
fn read_real(sim: &crate::physics::Readout<'_>, road: &RoadParams, vr: u32) -> Option<f64> {
    let slot = usize::from(*SLOTS.get(vr as usize)?);
    if slot < NY {
        Some(sim.outputs()[slot])
    } else if slot < NY + METRICS {
        Some(sim.metric(slot - NY))
    } else {
        read_by_role(sim, road, vr)
    }
}

/// A Real that is no output or metric.
fn read_by_role(sim: &crate::physics::Readout<'_>, road: &RoadParams, vr: u32) -> Option<f64> {
    Some(match role(RealVar::from_vr(vr)?) {
        Role::Parameter(p) => sim.parameters().get(p),
        Role::Road(r) => r.get(road),
        Role::Input(i) => sim.inputs()[i],
        Role::Output(i) => sim.outputs()[i],
        Role::Extra(Extra::YRoad) => sim.road_height(),
        Role::Extra(m) => sim.metric(m.metric()?),
        Role::Derivative(i) => sim.derivatives()[i],
    })
}

/// Orders 1 and 2 of an output derivative; others refused with the reason.
fn derivative_order(var: RealVar, order: i32) -> Result<usize, String> {
    match order {
        1 | 2 => Ok(order as usize),
        _ => Err(format!("{}: derivative order {order} refused: orders 1 and 2 are provided", var.name())),
    }
}

impl QuarterCar {
    /// Rebuild the road after a road parameter changed; an invalid
    /// combination is remembered and refused at initialization.
    fn road_changed(&mut self) {
        match Road::new(self.road) {
            Ok(road) => {
                self.sim.set_road(road);
                self.road_error = None;
            }
            Err(e) => self.road_error = Some(e),
        }
    }

    /// One checked parameter; the same value keeps the cached discretizations.
    fn set_parameter(&mut self, p: Param, value: f64) {
        let mut params = *self.sim.parameters();
        if params.get(p).to_bits() != value.to_bits() && params.set(p, value).is_ok() {
            self.sim.set_parameters(&params);
        }
    }

    /// One checked road parameter.
    fn set_road_parameter(&mut self, r: RoadReal, value: f64) {
        if r.get(&self.road).to_bits() != value.to_bits() {
            *r.slot(&mut self.road) = value;
            self.road_changed();
        }
    }
}

impl Model for QuarterCar {
    const GUID: &'static str = md::GUID;
    const LOG_CATEGORIES: &'static [&'static str] = md::LOG_CATEGORIES;
    const MODEL_EXCHANGE: bool = md::HAS_MODEL_EXCHANGE;
    const NUMBER_OF_STATES: usize = NX;
    const NUMBER_OF_EVENT_INDICATORS: usize = md::NUMBER_OF_EVENT_INDICATORS;
    type Snapshot = Snapshot;

    fn new() -> Self {
        let road = road_defaults();
        let (built, road_error) = match Road::new(road) {
            Ok(r) => (r, None),
            Err(e) => (Road::none(), Some(e)),
        };
        let mut sim = Simulator::new(&Parameters::default(), built);
        for (i, name) in inp::NAMES.iter().enumerate() {
            sim.set_input(i, RealVar::named(name).and_then(|var| var.start()).unwrap_or(0.0));
        }
        Self { road, road_error, sim }
    }

    fn snapshot(&self) -> Snapshot {
        self.sim.save(self.road)
    }

    fn check_snapshot(s: &Snapshot, initialized: bool) -> Result<(), String> {
        s.check(initialized)
    }

    fn restore(&mut self, s: &Snapshot) {
        if !self.road.bit_identical(&s.road) {
            self.road = s.road;
            self.road_changed();
        }
        self.sim.restore_saved(s);
    }

    fn describe_vr(vr: u32) -> Option<(&'static str, &'static str)> {
        md::describe_vr(vr)
    }

    #[inline]
    fn get_real(&mut self, vr: u32) -> Option<f64> {
        read_real(&self.sim.readout(), &self.road, vr)
    }

    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), u32> {
        let sim = self.sim.readout();
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = read_real(&sim, &self.road, *vr).ok_or(*vr)?;
        }
        Ok(())
    }

    fn check_real(&self, vr: u32, value: f64, phase: Phase) -> Result<(), String> {
        refusal(real(vr)?, value, phase)
    }

    fn set_real(&mut self, vr: u32, value: f64) {
        let Some(var) = RealVar::from_vr(vr) else { return };
        match role(var) {
            Role::Parameter(p) => self.set_parameter(p, value),
            Role::Road(r) => self.set_road_parameter(r, value),
            Role::Input(i) => self.sim.set_input(i, value),
            Role::Output(_) | Role::Extra(_) | Role::Derivative(_) => {}
        }
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        match IntegerVar::from_vr(vr) {
            Some(IntegerVar::roadType) => Ok(self.road.kind as i32),
            Some(IntegerVar::roadClass) => Ok(self.road.class),
            Some(IntegerVar::roadSeed) => Ok(self.road.seed),
            None => Err(no_variable::<Self>(vr, "Integer")),
        }
    }

    fn check_integer(&self, vr: u32, value: i32, phase: Phase) -> Result<(), String> {
        let var = IntegerVar::from_vr(vr).ok_or_else(|| no_variable::<Self>(vr, "Integer"))?;
        phase.may_set(var.causality(), var.variability()).map_err(|why| format!("{} {why}", var.name()))?;
        let (lo, hi) = var.range();
        match var {
            IntegerVar::roadType if RoadType::from_code(value).is_none() => {
                Err(format!("roadType = {value} refused: must be 0 … 7"))
            }
            IntegerVar::roadClass if !(1..=8).contains(&value) => {
                Err(format!("roadClass = {value} refused: must be 1 (A) … 8 (H)"))
            }
            _ if !(lo..=hi).contains(&value) => Err(format!(
                "{} = {value} refused: outside [min, max] = [{lo}, {hi}] of modelDescription.xml",
                var.name()
            )),
            _ => Ok(()),
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32) {
        let before = self.road;
        match IntegerVar::from_vr(vr) {
            Some(IntegerVar::roadType) => self.road.kind = RoadType::from_code(value).unwrap_or(self.road.kind),
            Some(IntegerVar::roadClass) => self.road.class = value,
            Some(IntegerVar::roadSeed) => self.road.seed = value,
            None => return,
        }
        // Same value: keep the road and the discretizations (as set_real does).
        if !self.road.bit_identical(&before) {
            self.road_changed();
        }
    }

    fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        match BooleanVar::from_vr(vr) {
            Some(BooleanVar::contact) => Ok(self.sim.mode().contact),
            Some(var) => Ok(FLAGS[var as usize].is_some_and(|f| self.sim.parameters().flag(f))),
            None => Err(no_variable::<Self>(vr, "Boolean")),
        }
    }

    fn check_boolean(&self, vr: u32, _value: bool, phase: Phase) -> Result<(), String> {
        let var = BooleanVar::from_vr(vr).ok_or_else(|| no_variable::<Self>(vr, "Boolean"))?;
        phase.may_set(var.causality(), var.variability()).map_err(|why| format!("{} {why}", var.name()))
    }

    fn set_boolean(&mut self, vr: u32, value: bool) {
        if let Some(flag) = BooleanVar::from_vr(vr).and_then(|var| FLAGS[var as usize]) {
            self.sim.set_flag(flag, value);
        }
    }

    fn check_input_derivative(&self, vr: u32, order: i32, value: f64) -> Result<(), String> {
        let var = real(vr)?;
        let Role::Input(_) = role(var) else {
            return Err(format!("{} is not a continuous input", var.name()));
        };
        if order != 1 {
            return Err(format!("{}: derivative order {order} refused: only order 1 (first-order hold)", var.name()));
        }
        if !value.is_finite() {
            return Err(format!("{}: derivative {value} refused: must be finite", var.name()));
        }
        Ok(())
    }

    fn set_input_derivative(&mut self, vr: u32, _order: i32, value: f64) {
        if let Some(Role::Input(i)) = RealVar::from_vr(vr).map(role) {
            self.sim.set_input_slope(i, value);
        }
    }

    fn get_output_derivative(&mut self, vr: u32, order: i32) -> Result<f64, String> {
        let var = real(vr)?;
        match role(var) {
            Role::Extra(Extra::YRoad) => Ok(self.sim.road_height_derivative(derivative_order(var, order)?)),
            Role::Extra(m) => Ok(self.sim.metric_derivative(m.metric().unwrap_or(0), derivative_order(var, order)?)),
            Role::Output(i) => Ok(self.sim.output_derivative(i, derivative_order(var, order)?)),
            _ => Err(format!("{} is not a continuous output", var.name())),
        }
    }

    fn partial_derivative(&mut self, unknown: u32, known: u32) -> Result<f64, String> {
        let known_var = real(known)?;
        let known = match (role(known_var), state_index(known_var)) {
            (Role::Input(j), _) => Known::Input(j),
            (_, Some(j)) => Known::State(j),
            _ => return Err(format!("{} is not a known (an input or a continuous state)", known_var.name())),
        };
        let unknown_var = real(unknown)?;
        let unknown = match role(unknown_var) {
            Role::Output(i) => Unknown::Output(i),
            Role::Extra(Extra::YRoad) => Unknown::RoadHeight,
            Role::Extra(_) => Unknown::Metric,
            Role::Derivative(i) => Unknown::Derivative(i),
            _ => return Err(format!("{} is not an unknown (an output or a state derivative)", unknown_var.name())),
        };
        Ok(self.sim.partial(unknown, known))
    }

    fn set_time(&mut self, t: f64) {
        self.sim.set_time(t);
    }

    fn get_states(&self, out: &mut [f64]) {
        out.iter_mut().zip(self.sim.state().iter()).for_each(|(o, x)| *o = *x);
    }

    fn check_states(&self, x: &[f64]) -> Result<(), String> {
        match x.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(i) => Err(format!("x[{i}] ({}) = {} must be finite", md::CONTINUOUS_STATES[i].0.name(), x[i])),
        }
    }

    fn set_states(&mut self, x: &[f64]) {
        let mut s = *self.sim.state();
        s.iter_mut().zip(x).for_each(|(s, v)| *s = *v);
        self.sim.set_state(&s);
    }

    fn get_derivatives(&mut self, out: &mut [f64]) {
        out.iter_mut().zip(self.sim.derivatives().iter()).for_each(|(o, d)| *o = *d);
    }

    fn get_nominals(&self, out: &mut [f64]) {
        out.iter_mut().zip(NOMINALS).for_each(|(o, n)| *o = n);
    }

    fn get_event_indicators(&mut self, out: &mut [f64]) {
        out.iter_mut().zip(self.sim.event_indicators()).for_each(|(o, v)| *o = v);
    }

    fn update_discrete_states(&mut self) -> Option<f64> {
        self.sim.event_update()
    }

    fn exit_initialization(&mut self, _log: &dyn Log) -> Result<(), String> {
        if let Some(e) = &self.road_error {
            return Err(format!("road parameters refused: {e}"));
        }
        self.sim.initialize();
        Ok(())
    }

    fn completed_integrator_step(&mut self) -> Option<String> {
        // An event the master missed (fmusim's Euler compares stale indicators).
        let (slot, g) = self.sim.integrator_step_completed()?;
        Some(format!("event indicator {slot} = {g} is negative in the current mode"))
    }

    fn do_step_events(
        &mut self,
        t: f64,
        h: f64,
        log: &dyn Log,
        event: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Option<f64>, String> {
        self.sim.do_step_events(t, h, &mut noted(log), event).map_err(|e| e.to_string())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &dyn Log) -> Result<(), String> {
        self.sim.do_step(t, h, &mut noted(log)).map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_real_variable_is_the_physics_quantity_of_its_name() {
        for var in RealVar::ALL {
            let name = match role(var) {
                Role::Parameter(p) => p.name().to_string(),
                Role::Road(r) => r.name().to_string(),
                Role::Input(i) => inp::NAMES[i].to_string(),
                Role::Output(i) => out::NAMES[i].to_string(),
                Role::Extra(r) => r.name().to_string(),
                Role::Derivative(i) => format!("der({})", st::NAMES[i]),
            };
            assert_eq!(name, var.name());
        }
    }

    /// The value of an initial unknown (Real, or the Boolean `contact` as 0/1).
    #[test]
    fn the_tables_are_indexed_as_they_are_read() {
        for (i, var) in RealVar::ALL.iter().enumerate() {
            assert_eq!(*var as usize, i, "{}", var.name());
            assert_eq!(role(*var), role_of(*var));
            let slot = match role(*var) {
                Role::Output(k) => k as u8,
                Role::Extra(m) => m.metric().map_or(BY_ROLE, |k| (NY + k) as u8),
                _ => BY_ROLE,
            };
            assert_eq!(SLOTS[var.vr() as usize], slot, "{}", var.name());
        }
    }

    #[test]
    fn xml_states_are_in_physics_order() {
        let names: Vec<&str> = md::CONTINUOUS_STATES.iter().map(|(s, _)| s.name()).collect();
        assert_eq!(names, ["y_A", "v_A", "y_R", "v_R"]);
        for (i, (s, d)) in md::CONTINUOUS_STATES.iter().enumerate() {
            assert_eq!(state_index(*s), Some(i));
            assert_eq!(role(*d), Role::Derivative(i));
            assert_eq!(d.name(), format!("der({})", s.name()));
        }
    }

    #[test]
    fn road_defaults_come_from_the_xml() {
        let r = road_defaults();
        assert_eq!(r.kind, RoadType::None);
        assert_eq!((r.height, r.length, r.v, r.class, r.w, r.seed), (0.05, 1.0, 20.0, 2, 2.0, 1));
    }
}
