//! Reproducers of defects the conformance suite and importers found, one
//! test each, kept so that the fixes stay fixed.

use crate::common::*;
use crate::fmi3::bad_input::refused as refused3;
use crate::fmi3::harness as h3;
use crate::fmi3::spec::St as St3;
use crate::fmi3::state_machine::reach as reach3;
use crate::harness::{FMUS, by_name};
use crate::md::ModelDescription;
use crate::spec::{St, Ty};
use crate::support::{kind_name, reach, refused};

/// The rule both versions' do-step refusal names.
const RULE: &str = "the step must end at a finite time";

/// fmi2DoStep must not take the instance's time to +inf: a step whose end
/// t + h is not finite is refused with fmi2Error and the rule named, so an
/// accepted step always leaves a finite time and an FMU state that
/// restores. (Skyhook, whose step does nothing else, once accepted it.)
#[test]
fn a_step_never_takes_the_time_to_infinity() {
    for fmu in FMUS.iter().map(|s| by_name(s.name)).filter(|f| f.has(false)) {
        let inst = fmu.instance(false, "infinite time");
        assert_eq!(inst.setup_experiment(0.0, None), OK);
        assert_eq!(inst.enter_initialization_mode(), OK);
        assert_eq!(inst.exit_initialization_mode(), OK);
        let mut t = 0.0;
        for _ in 0..2 {
            if inst.do_step(t, f64::MAX) != OK {
                break;
            }
            t += f64::MAX;
            let (s, last) = inst.get_real_status(LAST_SUCCESSFUL_TIME);
            assert_eq!(s, OK);
            assert!(last.is_finite(), "{}: an accepted step took the time to {last}", fmu.spec.name);
            let mut state = inst.new_fmu_state();
            assert_eq!(inst.set_fmu_state(state), OK, "{}: {:?}", fmu.spec.name, inst.log.errors());
            assert_eq!(inst.free_fmu_state(&mut state), OK);
        }
        // From the largest start time every step overflows: refused, the rule named.
        let inst = fmu.instance(false, "late start");
        assert_eq!(inst.setup_experiment(f64::MAX, None), OK, "{}: {:?}", fmu.spec.name, inst.log.errors());
        assert_eq!(inst.enter_initialization_mode(), OK);
        assert_eq!(inst.exit_initialization_mode(), OK, "{}: {:?}", fmu.spec.name, inst.log.errors());
        assert_eq!(inst.do_step(f64::MAX, f64::MAX), ERROR, "{}", fmu.spec.name);
        assert!(inst.log.errors().iter().any(|e| e.contains(RULE)), "{}: {:?}", fmu.spec.name, inst.log.errors());
    }
}

/// The same for fmi3DoStep, in every FMI 3.0 FMU.
#[test]
fn an_fmi3_step_never_takes_the_time_to_infinity() {
    for name in h3::FMI3_FMUS {
        let fmu = h3::by_name(name);
        for start in [0.0, f64::MAX] {
            let inst = fmu.instance(false);
            assert_eq!(inst.enter_init(start, None), h3::OK, "{name}: {:?}", inst.log.records());
            assert_eq!(inst.exit_init(), h3::OK, "{name}: {:?}", inst.log.records());
            if fmu.has_event_mode() {
                assert_eq!(inst.enter_step_mode(), h3::OK);
            }
            let mut t = start;
            for k in 0..2 {
                let (s, out) = inst.do_step(t, f64::MAX);
                if s != h3::OK {
                    assert_eq!(s, h3::ERROR, "{name}: step {k} from {t}");
                    break;
                }
                t = out.last_successful_time;
                let (s, now) = inst.get_f64(&[h3::TIME_VR]);
                assert_eq!(s, h3::OK);
                assert!(t.is_finite() && now[0] == t, "{name}: an accepted step took the time to {t} ({now:?})");
                let mut state = std::ptr::null_mut();
                assert_eq!(inst.get_fmu_state(&mut state), h3::OK);
                assert_eq!(inst.set_fmu_state(state), h3::OK, "{name}: {:?}", inst.log.records());
                assert_eq!(inst.free_fmu_state(&mut state), h3::OK);
            }
            if start == f64::MAX {
                assert!(t == start, "{name}: a step from the largest time was accepted");
                assert!(inst.log.errors().iter().any(|e| e.contains(RULE)), "{name}: {:?}", inst.log.errors());
            }
        }
    }
}

/// What a Model Exchange master needs of an instance, in either version.
trait MeInstance {
    fn states(&self) -> Vec<f64>;
    fn derivatives(&self) -> Vec<f64>;
    fn set_states(&self, x: &[f64]);
    fn indicators(&self) -> Vec<f64>;
    fn set_time(&self, t: f64);
    /// CompletedIntegratorStep: enterEventMode.
    fn completed(&self) -> bool;
    /// EnterEventMode (unless in event mode after initialization), the
    /// event iteration, EnterContinuousTimeMode: the next time event.
    fn handle_event(&self, enter: bool) -> Option<f64>;
    /// In free flight, the contact guard: the gap (m) by which the wheel is
    /// above the road beyond its static tyre deflection; None in contact.
    fn free_flight_gap(&self) -> Option<f64>;
}

const CONTACT: u32 = 60;

impl MeInstance for crate::harness::Instance {
    fn states(&self) -> Vec<f64> {
        let (s, x) = self.get_continuous_states(4);
        assert_eq!(s, OK);
        x
    }
    fn derivatives(&self) -> Vec<f64> {
        let (s, dx) = self.get_derivatives(4);
        assert_eq!(s, OK);
        dx
    }
    fn set_states(&self, x: &[f64]) {
        assert_eq!(self.set_continuous_states(x), OK);
    }
    fn indicators(&self) -> Vec<f64> {
        let (s, z) = self.get_event_indicators(3);
        assert_eq!(s, OK);
        z
    }
    fn set_time(&self, t: f64) {
        assert_eq!(crate::harness::Instance::set_time(self, t), OK);
    }
    fn completed(&self) -> bool {
        let (s, event, terminate) = self.completed_integrator_step(true);
        assert_eq!((s, terminate), (OK, 0));
        event != 0
    }
    fn handle_event(&self, enter: bool) -> Option<f64> {
        assert!(!enter || self.enter_event_mode() == OK);
        let info = loop {
            let (s, info) = self.new_discrete_states();
            assert_eq!(s, OK);
            if info.new_discrete_states_needed == 0 {
                break info;
            }
        };
        assert_eq!(self.enter_continuous_time_mode(), OK);
        (info.next_event_time_defined != 0).then_some(info.next_event_time)
    }
    fn free_flight_gap(&self) -> Option<f64> {
        let (s, contact) = self.get_boolean(&[CONTACT]);
        assert_eq!(s, OK);
        (contact[0] == 0).then(|| self.indicators()[0])
    }
}

impl MeInstance for h3::Inst {
    fn states(&self) -> Vec<f64> {
        let (s, x) = self.get_array(0, 4);
        assert_eq!(s, h3::OK);
        x
    }
    fn derivatives(&self) -> Vec<f64> {
        let (s, dx) = self.get_array(1, 4);
        assert_eq!(s, h3::OK);
        dx
    }
    fn set_states(&self, x: &[f64]) {
        assert_eq!(h3::Inst::set_states(self, x), h3::OK);
    }
    fn indicators(&self) -> Vec<f64> {
        let (s, z) = self.get_array(2, 3);
        assert_eq!(s, h3::OK);
        z
    }
    fn set_time(&self, t: f64) {
        assert_eq!(h3::Inst::set_time(self, t), h3::OK);
    }
    fn completed(&self) -> bool {
        let (s, event, terminate) = self.completed_integrator_step();
        assert_eq!((s, terminate), (h3::OK, 0));
        event != 0
    }
    fn handle_event(&self, enter: bool) -> Option<f64> {
        assert!(!enter || self.enter_event_mode() == h3::OK);
        let update = loop {
            let (s, u) = self.update_discrete_states();
            assert_eq!(s, h3::OK);
            if u.discrete_states_need_update == 0 {
                break u;
            }
        };
        assert_eq!(self.enter_ct(), h3::OK);
        (update.next_event_time_defined != 0).then_some(update.next_event_time)
    }
    fn free_flight_gap(&self) -> Option<f64> {
        let (s, contact) = self.get_bool(&[CONTACT]);
        assert_eq!(s, h3::OK);
        (contact[0] == 0).then(|| self.indicators()[0])
    }
}

/// fmusim 0.0.39's forward Euler (FMIEuler.c and the ME loop around it):
/// the states advanced and set, the event indicators read with them while
/// the time is still the previous one, a state event only where their sign
/// differs from the stored ones, and the stored ones never refreshed after
/// an event (the FMU reports no changed states). Then SetTime,
/// CompletedIntegratorStep, and the event iteration on a state, time or
/// step event. Returns (the lowest free-flight gap seen after an
/// iteration, how many steps ended with enterEventMode).
fn euler_like_fmusim(inst: &impl MeInstance, h: f64, stop: f64) -> (f64, usize) {
    let mut next_event = inst.handle_event(false);
    let mut pre_z = inst.indicators();
    let (mut t, mut lowest, mut step_events) = (0.0, f64::INFINITY, 0);
    let mut k = 0u32;
    while t < stop {
        let regular = f64::from(k + 1) * h;
        let time_event = next_event.is_some_and(|te| te <= regular);
        let t_next = if time_event { next_event.unwrap_or(regular) } else { regular };
        let (mut x, dx) = (inst.states(), inst.derivatives());
        x.iter_mut().zip(&dx).for_each(|(x, d)| *x += (t_next - t) * d);
        inst.set_states(&x);
        let z = inst.indicators();
        let state_event = z.iter().zip(&pre_z).any(|(z, p)| (*p <= 0.0 && *z > 0.0) || (*p > 0.0 && *z <= 0.0));
        pre_z = z;
        t = t_next;
        if t == regular {
            k += 1;
        }
        inst.set_time(t);
        let step_event = inst.completed();
        step_events += usize::from(step_event);
        if state_event || time_event || step_event {
            next_event = inst.handle_event(true);
        }
        if let Some(gap) = inst.free_flight_gap() {
            lowest = lowest.min(gap);
        }
    }
    (lowest, step_events)
}

/// The parameters of the run the issue reports: the ISO 8608 road of class F
/// with tyre lift-off.
const ROAD_TYPE: u32 = 50;
const ROAD_CLASS: u32 = 56;
const TIRE_LIFT_OFF: u32 = 40;

/// Under fmusim's Euler the wheel sank 12 m through an ISO class F road
/// within 2 s while the FMU stayed in free flight with its contact guard
/// negative: the indicators it compares are stale, so the sign change of
/// re-contact went unseen. The FMU now asks for event mode at
/// CompletedIntegratorStep when a guard of its mode is negative and not
/// rising, so no step ends in free flight with the wheel more than a
/// step's travel below the road. Both versions, QuarterCar.
#[test]
fn under_fmusims_euler_the_wheel_stays_on_the_road() {
    const H: f64 = 1e-3;
    const STOP: f64 = 2.0;
    // A wheel falling at 10 m/s travels 1 cm in a step; more than that below the road is sinking.
    const SUNK: f64 = -0.01;
    let fmu = by_name("QuarterCar");
    let inst = fmu.instance(true, "fmusim euler");
    assert_eq!(inst.setup_experiment(0.0, None), OK);
    assert_eq!(inst.enter_initialization_mode(), OK);
    assert_eq!(inst.set_integer(&[ROAD_TYPE, ROAD_CLASS], &[7, 6]), OK);
    assert_eq!(inst.set_boolean(&[TIRE_LIFT_OFF], &[true]), OK);
    assert_eq!(inst.exit_initialization_mode(), OK, "{:?}", inst.log.errors());
    let (lowest, step_events) = euler_like_fmusim(&inst, H, STOP);
    assert!(lowest > SUNK, "FMI 2.0: the wheel sank to {lowest} m below the road");
    assert!(step_events > 0, "FMI 2.0: no step asked for event mode");
    assert!(inst.log.any("enterEventMode = true"), "FMI 2.0: the request is not logged");

    let fmu = h3::by_name("QuarterCar");
    let inst = fmu.instance(true);
    assert_eq!(inst.enter_init(0.0, None), h3::OK);
    assert_eq!(inst.set_i32(&[ROAD_TYPE, ROAD_CLASS], &[7, 6]), h3::OK);
    assert_eq!(inst.set_bool(&[TIRE_LIFT_OFF], &[true]), h3::OK);
    assert_eq!(inst.exit_init(), h3::OK, "{:?}", inst.log.errors());
    let (lowest, step_events) = euler_like_fmusim(&inst, H, STOP);
    assert!(lowest > SUNK, "FMI 3.0: the wheel sank to {lowest} m below the road");
    assert!(step_events > 0, "FMI 3.0: no step asked for event mode");
    assert!(inst.log.any("enterEventMode = true"), "FMI 3.0: the request is not logged");
}

/// The value references of `md` that name no Real variable, each with the
/// word its refusal names: every variable of another type (its name), and
/// one that names no variable (its number).
fn not_real(md: &ModelDescription) -> Vec<(String, Vr)> {
    let unknown = md.vars.iter().map(|v| v.vr).max().unwrap_or(0) + 977;
    let mistyped = md.vars.iter().filter(|v| v.ty != Ty::Real).map(|v| (v.name.clone(), v.vr));
    mistyped.chain([(unknown.to_string(), unknown)]).collect()
}

/// What no directional derivative is of, or by, each with the word its
/// refusal names: [`not_real`] and the Real parameters (for an FMU without
/// directional derivatives, "not provided").
fn neither_known_nor_unknown(md: &ModelDescription, provides: bool) -> Vec<(String, Vr)> {
    let params = md.vars.iter().filter(|v| v.ty == Ty::Real && v.causality == "parameter");
    let params = params.map(|v| (if provides { v.name.clone() } else { "not provided".into() }, v.vr));
    not_real(md).into_iter().chain(params).collect()
}

/// The unknowns (Real outputs; in ME the state derivatives too) and the
/// knowns (Real inputs; in ME the states too) of directional derivatives.
fn unknowns_and_knowns(md: &ModelDescription, me: bool) -> (Vec<Vr>, Vec<Vr>) {
    let real = |vr: &&Vr| md.var(**vr).is_some_and(|v| v.ty == Ty::Real);
    let ders: &[Vr] = if me { &md.derivatives } else { &[] };
    let states: &[Vr] = if me { &md.states } else { &[] };
    let unknowns = md.outputs.iter().filter(real).chain(ders).copied().collect();
    let knowns = md.real_inputs().iter().map(|v| v.vr).chain(states.iter().copied()).collect();
    (unknowns, knowns)
}

/// fmi2GetDirectionalDerivative on `c`, with a seed of ones.
fn directional_derivative(fmu: &crate::harness::Fmu, c: Component, unknowns: &[Vr], knowns: &[Vr]) -> Status {
    let seed = vec![1.0; knowns.len()];
    let mut out = vec![f64::NAN; unknowns.len()];
    // SAFETY: each array holds the number of elements passed with it.
    unsafe {
        (fmu.fmi.get_directional_derivative)(
            c,
            unknowns.as_ptr(),
            unknowns.len(),
            knowns.as_ptr(),
            knowns.len(),
            seed.as_ptr(),
            out.as_mut_ptr(),
        )
    }
}

/// fmi3GetDirectionalDerivative, or with `adjoint` fmi3GetAdjointDerivative,
/// with a seed of ones.
fn fmi3_derivative(inst: &h3::Inst, adjoint: bool, unknowns: &[Vr], knowns: &[Vr]) -> h3::S {
    let f = &inst.fmu.fmi;
    let g = if adjoint { f.get_adjoint_derivative } else { f.get_directional_derivative };
    let (n_seed, n_out) = if adjoint { (unknowns.len(), knowns.len()) } else { (knowns.len(), unknowns.len()) };
    let seed = vec![1.0; n_seed];
    let mut out = vec![f64::NAN; n_out];
    // SAFETY: each array holds the count passed with it.
    unsafe {
        g(
            inst.c,
            unknowns.as_ptr(),
            unknowns.len(),
            knowns.as_ptr(),
            knowns.len(),
            seed.as_ptr(),
            n_seed,
            out.as_mut_ptr(),
            n_out,
        )
    }
}

fn fmi3_name(adjoint: bool) -> &'static str {
    if adjoint { "fmi3GetAdjointDerivative" } else { "fmi3GetDirectionalDerivative" }
}

/// The running state where an FMU's directional derivatives are asked for.
fn running(me: bool) -> St {
    if me { St::EventMode } else { St::StepComplete }
}

fn fmi3_running(me: bool) -> St3 {
    if me { St3::EventMode } else { St3::StepMode }
}

/// fmi2GetDirectionalDerivative checks every value reference, also when
/// the other list is empty and nothing is computed: one that names no Real
/// variable is refused. Every FMU, each interface.
#[test]
fn a_directional_derivative_with_one_empty_list_still_checks_the_other() {
    for fmu in FMUS.iter().map(|s| by_name(s.name)) {
        for me in fmu.kinds() {
            for (word, bad) in not_real(&fmu.md) {
                for (unknowns, knowns) in [(vec![bad], vec![]), (vec![], vec![bad])] {
                    let (inst, _) = reach(fmu, me, running(me));
                    let what = format!("{} unknowns {unknowns:?}, knowns {knowns:?}", kind_name(me));
                    refused(&inst, &what, &["fmi2GetDirectionalDerivative", &word], |c| {
                        directional_derivative(fmu, c, &unknowns, &knowns)
                    });
                }
            }
        }
    }
}

/// The same for both FMI 3.0 derivative functions and value references that
/// name no Float64 variable. (QuarterCar once returned fmi3OK here.)
#[test]
fn an_fmi3_derivative_with_one_empty_list_still_checks_the_other() {
    for name in h3::FMI3_FMUS {
        let fmu = h3::by_name(name);
        for me in fmu.kinds() {
            for (word, bad) in not_real(&fmu.fmu.md) {
                for adjoint in [false, true] {
                    for (unknowns, knowns) in [(vec![bad], vec![]), (vec![], vec![bad])] {
                        let (inst, _) = reach3(fmu, me, h3::default_setup(fmu), fmi3_running(me));
                        let what = format!("{} unknowns {unknowns:?}, knowns {knowns:?}", kind_name(me));
                        refused3(&inst, &what, &[fmi3_name(adjoint), &word], |_| {
                            fmi3_derivative(&inst, adjoint, &unknowns, &knowns)
                        });
                    }
                }
            }
        }
    }
}

/// A directional derivative of what is no unknown, or by what is no known,
/// is refused whatever the other value reference is: every such variable
/// against every known and every unknown, each interface, every FMU.
/// (QuarterCarCorner once returned fmi2OK for a Boolean unknown by an
/// external body's state, whose partials it knew to be 0 without looking
/// at the unknown.)
#[test]
fn a_directional_derivative_of_no_unknown_or_by_no_known_is_refused() {
    for fmu in FMUS.iter().map(|s| by_name(s.name)) {
        for me in fmu.kinds() {
            let provides = fmu.md.interface(me).unwrap().provides_directional_derivative;
            let (unknowns, knowns) = unknowns_and_knowns(&fmu.md, me);
            for (word, bad) in neither_known_nor_unknown(&fmu.md, provides) {
                let pairs = knowns.iter().map(|k| (bad, *k)).chain(unknowns.iter().map(|u| (*u, bad)));
                for (unknown, known) in pairs {
                    let (inst, _) = reach(fmu, me, running(me));
                    let what = format!("{} unknown {unknown}, known {known}", kind_name(me));
                    refused(&inst, &what, &["fmi2GetDirectionalDerivative", &word], |c| {
                        directional_derivative(fmu, c, &[unknown], &[known])
                    });
                }
            }
        }
    }
}

/// The same for both FMI 3.0 derivative functions, every FMI 3.0 FMU.
#[test]
fn an_fmi3_derivative_of_no_unknown_or_by_no_known_is_refused() {
    for name in h3::FMI3_FMUS {
        let fmu = h3::by_name(name);
        let md = &fmu.fmu.md;
        for me in fmu.kinds() {
            let provides = md.interface(me).unwrap().provides_directional_derivative;
            let (unknowns, knowns) = unknowns_and_knowns(md, me);
            for (word, bad) in neither_known_nor_unknown(md, provides) {
                let pairs = knowns.iter().map(|k| (bad, *k)).chain(unknowns.iter().map(|u| (*u, bad)));
                for (unknown, known) in pairs {
                    for adjoint in [false, true] {
                        let (inst, _) = reach3(fmu, me, h3::default_setup(fmu), fmi3_running(me));
                        let what = format!("{} unknown {unknown}, known {known}", kind_name(me));
                        refused3(&inst, &what, &[fmi3_name(adjoint), &word], |_| {
                            fmi3_derivative(&inst, adjoint, &[unknown], &[known])
                        });
                    }
                }
            }
        }
    }
}

/// Continuous states for the tests of fmi2GetContinuousStates: small
/// values of both signs, larger ones, and -0.0 (which must keep its sign).
fn states_to_set(n: usize) -> Vec<Vec<f64>> {
    let some = |k: f64| (0..n).map(|i| k * 1e-3 * (i as f64 + 1.0) * if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
    vec![some(1.0), some(-70.0), vec![-0.0; n]]
}

/// fmi2GetContinuousStates returns exactly the states fmi2SetContinuousStates
/// set, bit for bit, also after the inputs and the time change, the
/// derivatives, event indicators and outputs are read, and Event Mode is
/// entered. Every Model Exchange FMU. (QuarterCarCorner once returned its
/// external body's inputs for the body's states.)
#[test]
fn continuous_states_read_back_are_those_set() {
    for fmu in FMUS.iter().map(|s| by_name(s.name)).filter(|f| f.has(true)) {
        let md = &fmu.md;
        let (name, nx) = (fmu.spec.name, md.states.len());
        let inputs = md.real_inputs();
        let outputs: Vec<Vr> = md.real_outputs().iter().map(|v| v.vr).collect();
        for x in states_to_set(nx) {
            let (inst, t) = reach(fmu, true, St::ContinuousTimeMode);
            let read_back = |when: &str| {
                let (s, got) = inst.get_continuous_states(nx);
                assert_eq!(s, OK, "{name}: {when}: {:?}", inst.log.errors());
                assert_eq!(bits(&got), bits(&x), "{name}: {when}: states {got:?}, set {x:?}");
            };
            assert_eq!(inst.set_continuous_states(&x), OK, "{name}: {:?}", inst.log.errors());
            read_back("right after fmi2SetContinuousStates");
            for (k, v) in inputs.iter().enumerate() {
                assert_eq!(inst.set_real(&[v.vr], &[md.valid_value(v, 3.0 + k as f64)]), OK, "{name}: {}", v.name);
            }
            read_back("after fmi2SetReal of every input");
            assert_eq!(inst.set_time(t + 1e-3), OK);
            assert_eq!(inst.get_derivatives(nx).0, OK);
            assert_eq!(inst.get_event_indicators(md.number_of_event_indicators).0, OK);
            assert_eq!(inst.get_real(&outputs).0, OK);
            read_back("after fmi2SetTime and reading the derivatives, indicators and outputs");
            assert_eq!(inst.enter_event_mode(), OK);
            read_back("in Event Mode");
        }
    }
}

/// The same through fmi3SetContinuousStates and fmi3GetContinuousStates,
/// every FMI 3.0 FMU with Model Exchange.
#[test]
fn fmi3_continuous_states_read_back_are_those_set() {
    for name in h3::FMI3_FMUS {
        let fmu = h3::by_name(name);
        if !fmu.kinds().contains(&true) {
            continue;
        }
        let md = &fmu.fmu.md;
        let nx = fmu.nx();
        let inputs = md.real_inputs();
        let outputs: Vec<Vr> = md.real_outputs().iter().map(|v| v.vr).collect();
        for x in states_to_set(nx) {
            let (inst, t) = reach3(fmu, true, h3::default_setup(fmu), St3::ContinuousTimeMode);
            let read_back = |when: &str| {
                let (s, got) = inst.get_array(0, nx);
                assert_eq!(s, h3::OK, "{name}: {when}: {:?}", inst.log.errors());
                assert_eq!(bits(&got), bits(&x), "{name}: {when}: states {got:?}, set {x:?}");
            };
            assert_eq!(inst.set_states(&x), h3::OK, "{name}: {:?}", inst.log.errors());
            read_back("right after fmi3SetContinuousStates");
            for (k, v) in inputs.iter().enumerate() {
                assert_eq!(inst.set_f64(&[v.vr], &[md.valid_value(v, 3.0 + k as f64)]), h3::OK, "{name}: {}", v.name);
            }
            read_back("after fmi3SetFloat64 of every input");
            assert_eq!(inst.set_time(t + 1e-3), h3::OK);
            assert_eq!(inst.get_array(1, nx).0, h3::OK);
            assert_eq!(inst.get_array(2, fmu.indicators.len()).0, h3::OK);
            assert_eq!(inst.get_f64(&outputs).0, h3::OK);
            read_back("after fmi3SetTime and reading the derivatives, indicators and outputs");
            assert_eq!(inst.enter_event_mode(), h3::OK);
            read_back("in Event Mode");
        }
    }
}

/// Over a step in which some inputs follow the slopes fmi2SetRealInputDerivatives
/// gave them, the inputs without one keep their bits, -0.0 included: every
/// input at -0.0 (where its range takes 0) beside each input with a slope,
/// over two steps. Every Co-Simulation FMU with canInterpolateInputs (FMI
/// 3.0 has no input derivatives). (QuarterCarCorner once read the held
/// -0.0 back as +0.0: -0.0 + 0.0 · h.)
#[test]
fn inputs_held_beside_a_ramped_one_keep_their_bits() {
    for fmu in FMUS.iter().map(|s| by_name(s.name)) {
        if !fmu.md.cs.as_ref().is_some_and(|cs| cs.can_interpolate_inputs) {
            continue;
        }
        let name = fmu.spec.name;
        let inputs = fmu.md.real_inputs();
        let takes_zero = |v: &&&crate::spec::Var| v.min.is_none_or(|m| m <= 0.0) && v.max.is_none_or(|m| m >= 0.0);
        for ramped in &inputs {
            let held: Vec<Vr> = inputs.iter().filter(|v| v.vr != ramped.vr).filter(takes_zero).map(|v| v.vr).collect();
            if held.is_empty() {
                continue;
            }
            let (inst, mut t) = reach(fmu, false, St::StepComplete);
            assert_eq!(inst.set_real(&held, &vec![-0.0; held.len()]), OK, "{name}: {:?}", inst.log.errors());
            assert_eq!(
                inst.set_real_input_derivatives(&[ramped.vr], &[1], &[0.5]),
                OK,
                "{name}: {:?}",
                inst.log.errors()
            );
            for step in 1..=2 {
                assert_eq!(inst.do_step(t, 1e-3), OK, "{name}: {:?}", inst.log.errors());
                t += 1e-3;
                let got = inst.real(&held);
                assert!(
                    got.iter().all(|v| v.to_bits() == (-0.0_f64).to_bits()),
                    "{name}: after step {step} with {} ramped, the inputs {held:?} held at -0.0 read {got:?}",
                    ramped.name
                );
            }
        }
    }
}
