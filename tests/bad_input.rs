//! QuarterCar's own bad-input rules (the generic ones, for every FMU, are
//! in tests/conformance/bad_input.rs): the physical parameter rules, the
//! integer ranges and the built-in roads' requirements, absurd but legal
//! parameters, huge steps, and defects found by random call sequences.
//!
//! Every refused call must return fmi2Error, log why (naming the function
//! and, where there is one, the variable), move the instance to Error and
//! change nothing else: the instance's whole state (fmi2GetFMUstate,
//! serialized) is compared before and after.
#![cfg(any(
    all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")),
    all(target_os = "windows", target_arch = "x86_64")
))]

mod common;
mod spec;
mod support;

use common::*;
use spec::{St, Ty, Var};
use std::ptr::null_mut;

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

fn var(name: &str) -> Var {
    spec::variables().into_iter().find(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}"))
}

fn vr(name: &str) -> Vr {
    var(name).vr
}

/// An instance of the kind in state `st`, with y_S = 0.02 applied (so the
/// outputs are not all zero once it has stepped), and its time.
fn reach(me: bool, st: St) -> (Instance, f64) {
    let inst = if me { Instance::new_me("bad input", true) } else { Instance::new("bad input", true) };
    let y_s = vr("y_S");
    let stop = if st == St::StepFailed { Some(2e-3) } else { Some(10.0) };
    assert_eq!(inst.set_real(&[y_s], &[0.02]), OK);
    let mut time = 0.0;
    if st == St::Instantiated {
        return (inst, time);
    }
    assert_eq!(inst.setup_experiment(0.0, stop), OK);
    assert_eq!(inst.enter_initialization_mode(), OK);
    if st == St::InitializationMode {
        return (inst, time);
    }
    assert_eq!(inst.exit_initialization_mode(), OK, "{:?}", inst.log.records());
    if me {
        assert_eq!(inst.enter_continuous_time_mode(), OK);
        assert_eq!(inst.set_continuous_states(&[0.01, 0.1, 0.002, -0.2]), OK);
        assert_eq!(inst.set_time(1e-3), OK);
        assert_eq!(inst.completed_integrator_step(true).0, OK);
        time = 1e-3;
        if st != St::ContinuousTimeMode {
            assert_eq!(inst.enter_event_mode(), OK);
        }
    } else if st == St::StepFailed {
        assert_eq!(inst.do_step(0.0, 1e-2), DISCARD);
        time = 2e-3;
    } else {
        assert_eq!(inst.do_step(0.0, 1e-3), OK);
        time = 1e-3;
    }
    match st {
        St::Terminated => assert_eq!(inst.terminate(), OK),
        St::Error => {
            let (s, _) = inst.get_real(&[999]);
            assert_eq!(s, ERROR);
        }
        _ => {}
    }
    inst.log.clear();
    (inst, time)
}

/// Run `call` on `inst`, which must refuse it: fmi2Error, an error logged
/// containing every one of `words`, the state machine in Error and nothing
/// else changed.
#[track_caller]
fn refused(inst: &Instance, what: &str, words: &[&str], call: impl FnOnce(Component) -> Status) {
    let (_, before) = support::snapshot(inst);
    inst.log.clear();
    let status = call(inst.raw());
    assert_eq!(status, ERROR, "{what}: accepted; log {:?}", inst.log.records());
    let errors = inst.log.errors();
    assert!(
        errors.iter().any(|m| words.iter().all(|w| m.contains(w))),
        "{what}: no logged error contains all of {words:?}; errors: {errors:?}"
    );
    let (state, after) = support::snapshot(inst);
    assert_eq!(state, "Error", "{what}: the instance is in {state}, not Error");
    assert!(
        after == before,
        "{what}: the refused call changed the instance:\n  before {}\n  after  {}",
        String::from_utf8_lossy(&before),
        String::from_utf8_lossy(&after)
    );
}

// ---------------------------------------------------------------------------
// Values
// ---------------------------------------------------------------------------

fn set_real_call(vr: Vr, value: f64) -> impl FnOnce(Component) -> Status {
    // SAFETY: one-element arrays.
    move |c| unsafe { (fmi().set_real)(c, [vr].as_ptr(), 1, [value].as_ptr()) }
}

#[test]
fn non_physical_parameters_are_refused() {
    for v in spec::variables() {
        let Some(rule) = spec::physical_rule(&v.name) else { continue };
        let (positive, text) =
            if rule(0.0) { (false, "must be finite and >= 0") } else { (true, "must be finite and > 0") };
        let mut bad = vec![-1.0, -1e-300, f64::MIN, -f64::MIN_POSITIVE];
        if positive {
            bad.extend([0.0, -0.0]);
        }
        for value in bad {
            assert!(!rule(value));
            let mut states = vec![(false, St::Instantiated)];
            if v.variability == "tunable" {
                states.extend([(false, St::StepComplete), (true, St::EventMode)]);
            }
            for (me, st) in states {
                let (inst, _) = reach(me, st);
                let what = format!("{} = {value} in {st}", v.name);
                let shown = format!("{} = {value} refused: {text}", v.name);
                refused(&inst, &what, &["fmi2SetReal", &shown], set_real_call(v.vr, value));
            }
        }
    }
    // Integers out of their declared range.
    for (name, bad, words) in [
        ("roadType", -1, "roadType = -1 refused: must be 0 … 7"),
        ("roadType", 8, "roadType = 8 refused: must be 0 … 7"),
        ("roadType", i32::MIN, "must be 0 … 7"),
        ("roadClass", 0, "roadClass = 0 refused: must be 1 (A) … 8 (H)"),
        ("roadClass", 9, "roadClass = 9 refused"),
    ] {
        let (inst, _) = reach(false, St::Instantiated);
        let v = vr(name);
        refused(&inst, &format!("{name} = {bad}"), &["fmi2SetInteger", words], |c| unsafe {
            (fmi().set_integer)(c, [v].as_ptr(), 1, [bad].as_ptr())
        });
    }
    // Below the XML's min="0" (no physical rule of their own): refused when set.
    for (name, value) in [("roadLength", -1.0), ("v", -20.0), ("w", -f64::MIN_POSITIVE), ("roadFrequency", -1.0)] {
        for me in [false, true] {
            let (inst, _) = reach(me, St::Instantiated);
            let shown = format!("{name} = {value} refused: outside [min, max] = [0, inf] of modelDescription.xml");
            refused(&inst, &format!("{name} = {value}"), &["fmi2SetReal", &shown], set_real_call(vr(name), value));
        }
    }
    // A built-in road that its parameters cannot make: refused when the
    // model is initialized (each value alone may be valid).
    for (road, real, value, words) in [
        (3, "roadLength", 0.0, "roadType BumpHalfSine needs roadLength > 0 and v > 0"),
        (2, "v", 0.0, "roadType Ramp needs roadLength > 0 and v > 0"),
        (5, "roadLength", 0.0, "roadType Pothole needs roadLength > 0 and v > 0"),
        (6, "roadFrequency", 0.0, "roadType Sine needs roadFrequency > 0"),
        (7, "w", 0.0, "roadType Iso8608 needs v > 0 and w > 0"),
    ] {
        for me in [false, true] {
            let (inst, _) = reach(me, St::Instantiated);
            assert_eq!(inst.set_real(&[vr(real)], &[value]), OK, "{real} = {value} alone is accepted");
            // SAFETY: one-element arrays.
            let s = unsafe { (fmi().set_integer)(inst.raw(), [vr("roadType")].as_ptr(), 1, [road].as_ptr()) };
            assert_eq!(s, OK);
            assert_eq!(inst.setup_experiment(0.0, None), OK);
            assert_eq!(inst.enter_initialization_mode(), OK);
            refused(
                &inst,
                &format!("roadType {road} with {real} = {value}"),
                &["fmi2ExitInitializationMode", words],
                |c| unsafe { (fmi().exit_initialization_mode)(c) },
            );
        }
    }
    // Legal but numerically absurd parameters: the step is refused with a reason.
    for (name, value) in [("m_A", 1e-300), ("c_A", 1e300), ("d_R", 1e300)] {
        let inst = Instance::new("absurd", true);
        assert_eq!(inst.set_real(&[vr(name)], &[value]), OK, "{name} = {value} is legal");
        assert_eq!(inst.setup_experiment(0.0, None), OK);
        assert_eq!(inst.enter_initialization_mode(), OK);
        assert_eq!(inst.exit_initialization_mode(), OK);
        refused(
            &inst,
            &format!("a step with {name} = {value}"),
            &["fmi2DoStep", "is not finite (parameters out of range)"],
            |c| unsafe { (fmi().do_step)(c, 0.0, 1e-3, TRUE) },
        );
    }
}

// ---------------------------------------------------------------------------
// Defects found by random call sequences (kept as reproducers)
// ---------------------------------------------------------------------------

#[test]
fn completed_integrator_step_with_null_pointers_changes_nothing() {
    let (inst, _) = reach(true, St::ContinuousTimeMode);
    assert_eq!(inst.set_continuous_states(&[0.02, 0.3, -0.01, 0.1]), OK);
    assert_eq!(inst.set_time(0.1), OK);
    // SAFETY: the NULL pointers must be refused.
    refused(&inst, "fmi2CompletedIntegratorStep(NULL, NULL)", &["fmi2CompletedIntegratorStep", "NULL"], |c| unsafe {
        (fmi().completed_integrator_step)(c, TRUE, null_mut(), null_mut())
    });
}

#[test]
fn a_refused_step_changes_nothing() {
    let inst = Instance::new("refused step", true);
    assert_eq!(inst.setup_experiment(0.0, None), OK);
    assert_eq!(inst.enter_initialization_mode(), OK);
    assert_eq!(inst.exit_initialization_mode(), OK);
    assert_eq!(inst.do_step(0.0, 1e-3), OK);
    // currentCommunicationPoint within the 1e-12 tolerance, h absurd: refused.
    let t = 1e-3 + 1e-15;
    refused(&inst, "fmi2DoStep(t + 1e-15, 1e100)", &["fmi2DoStep", "not finite"], |c| unsafe {
        (fmi().do_step)(c, t, 1e100, TRUE)
    });
}

#[test]
fn huge_finite_step_sizes_are_refused_promptly() {
    // 1e37 … 1e75 once hung in nalgebra's expm (its squaring count overflowed);
    // 1e9 s on a sine road would have been 1e12 sub-steps of 1 ms.
    for (road, h, words) in
        [(0, 1e40, "is not finite"), (0, 1e37, "not finite"), (6, 1e9, "needs more than 10^7 sub-steps")]
    {
        let inst = Instance::new("huge step", true);
        // SAFETY: one-element arrays.
        let s = unsafe { (fmi().set_integer)(inst.raw(), [vr("roadType")].as_ptr(), 1, [road].as_ptr()) };
        assert_eq!(s, OK);
        initialize(&inst, None);
        refused(&inst, &format!("roadType {road}, h = {h:e}"), &["fmi2DoStep", words], |c| unsafe {
            (fmi().do_step)(c, 0.0, h, TRUE)
        });
    }
    // Model Exchange: an accepted step of 1e40 s leaves the ride metrics as they were.
    let inst = Instance::new_me("huge ME step", true);
    initialize(&inst, None);
    assert_eq!(inst.enter_continuous_time_mode(), OK);
    let metrics = [vr("rmsBodyAcceleration"), vr("a_w")];
    let before = inst.real(&metrics);
    assert_eq!(inst.set_time(1e40), OK);
    assert_eq!(inst.completed_integrator_step(true).0, OK);
    assert_eq!(bits(&inst.real(&metrics)), bits(&before));
}

#[test]
fn restoring_a_state_restores_tire_lift_off() {
    let inst = Instance::new("restore", true);
    let mut state = inst.new_fmu_state(); // tireLiftOff = false
    assert_eq!(inst.set_boolean(&[vr("tireLiftOff")], &[true]), OK);
    assert_eq!(inst.set_fmu_state(state), OK);
    assert_eq!(inst.enter_initialization_mode(), OK);
    assert_eq!(inst.get_boolean(&[vr("tireLiftOff")]), (OK, vec![FALSE]), "tireLiftOff after the restore");
    assert_eq!(inst.free_fmu_state(&mut state), OK);
}

#[test]
fn restoring_a_state_restores_signed_zero_road_parameters() {
    for name in ["roadStart", "roadHeight"] {
        let inst = Instance::new("restore", true);
        assert_eq!(inst.set_real(&[vr(name)], &[-0.0]), OK);
        let mut state = inst.new_fmu_state();
        let saved = inst.serialize_fmu_state(state);
        assert_eq!(inst.reset(), OK); // back to +0.0 (roadStart) / 0.05 (roadHeight)
        assert_eq!(inst.set_real(&[vr(name)], &[0.0]), OK);
        assert_eq!(inst.set_fmu_state(state), OK);
        let now = support::state_bytes(&inst);
        let (now, saved) =
            (String::from_utf8_lossy(support::payload(&now)), String::from_utf8_lossy(support::payload(&saved)));
        assert_eq!(now, saved, "{name}: the restored state differs from the saved one");
        assert_eq!(inst.free_fmu_state(&mut state), OK);
    }
}

#[test]
fn an_accepted_step_has_finite_outputs() {
    let outputs: Vec<Vr> =
        spec::variables().iter().filter(|v| v.ty == Ty::Real && v.causality == "output").map(|v| v.vr).collect();
    // (what is set, step size): every value is accepted by its setter.
    let cases: [(&str, f64, f64); 4] =
        [("y_S", 1.7e308, 1e-3), ("y_S", 1e300, 1e-3), ("F_A", -3.6e-4, 1e-320), ("F_A", 1e-3, 5e-324)];
    let mut failures = Vec::new();
    for (name, value, h) in cases {
        let (inst, _) = reach(false, St::StepComplete);
        assert_eq!(inst.reset(), OK);
        assert_eq!(inst.setup_experiment(0.0, None), OK);
        assert_eq!(inst.enter_initialization_mode(), OK);
        assert_eq!(inst.exit_initialization_mode(), OK);
        assert_eq!(inst.set_real(&[vr(name)], &[value]), OK, "{name} = {value} is accepted");
        let s = inst.do_step(0.0, h);
        if s == OK {
            let y = inst.real(&outputs);
            let bad: Vec<String> = outputs
                .iter()
                .zip(&y)
                .filter(|(_, v)| !v.is_finite())
                .map(|(r, v)| format!("{} = {v}", spec::variables().iter().find(|x| x.vr == *r).unwrap().name))
                .collect();
            if !bad.is_empty() {
                failures.push(format!("{name} = {value}, h = {h}: fmi2OK and {}", bad.join(", ")));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A state fmi2GetFMUstate gave must restore. With y_S = f64::MAX (finite,
/// so accepted) the dynamic tyre force overflows at initialization, and the
/// ride metrics' first sample holds it: the state and its serialized bytes
/// must carry the +inf (JSON has no number for it) and restore to the same
/// values. (Found by tests/conformance random sequences; for every FMU and
/// input: `fmu_state::a_state_after_an_extreme_input_restores` there.)
#[test]
fn a_state_got_after_an_extreme_input_restores() {
    let inst = Instance::new("extreme input", true);
    assert_eq!(inst.setup_experiment(0.0, None), OK);
    assert_eq!(inst.enter_initialization_mode(), OK);
    assert_eq!(inst.set_real(&[vr("y_S")], &[f64::MAX]), OK, "y_S = MAX is finite: accepted");
    assert_eq!(inst.exit_initialization_mode(), OK, "{:?}", inst.log.errors());
    let mut state = inst.new_fmu_state();
    assert_eq!(inst.set_fmu_state(state), OK, "a state fmi2GetFMUstate gave: {:?}", inst.log.errors());
    let force = inst.real(&[vr("tireForce")])[0];
    assert_eq!(force, f64::INFINITY, "the dynamic tyre force overflows");
    let bytes = inst.serialize_fmu_state(state);
    let mut copy: FmuState = null_mut();
    assert_eq!(inst.deserialize_fmu_state(&bytes, &mut copy), OK, "its bytes: {:?}", inst.log.errors());
    let other = Instance::new("extreme input copy", true);
    assert_eq!(other.set_fmu_state(copy), OK, "{:?}", other.log.errors());
    assert_eq!(other.real(&[vr("tireForce")])[0], force);
    assert_eq!(inst.free_fmu_state(&mut copy), OK);
    assert_eq!(inst.free_fmu_state(&mut state), OK);
}
