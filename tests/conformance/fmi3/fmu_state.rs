//! FMI 3.0 FMU states: get/set/free, serialization, bit-identical
//! continuations, corrupted and foreign states refused without a change,
//! and recovery from Terminated after an error.

use super::harness::*;
use super::spec::St;
use super::state_machine::{inputs_at, reach};
use std::ptr::null_mut;

/// `n` more steps (CS: 1 ms; ME: explicit Euler) from the instance's time `t`; every value as bits.
fn continue_run(inst: &Inst, t0: f64, n: usize) -> Vec<u64> {
    let fmu = inst.fmu;
    let nx = fmu.nx();
    let mut t = t0;
    let mut out = Vec::new();
    for k in 0..n {
        let (vrs, u) = inputs_at(fmu, k, 0.3);
        assert_eq!(inst.set_f64(&vrs, &u), OK, "{:?}", inst.log.errors());
        if inst.me {
            let (_, x) = inst.get_array(0, nx);
            let (_, dx) = inst.get_array(1, nx);
            t += 1e-3;
            assert_eq!(inst.set_time(t), OK);
            let next: Vec<f64> = x.iter().zip(&dx).map(|(x, d)| x + 1e-3 * d).collect();
            assert_eq!(inst.set_states(&next), OK);
            assert_eq!(inst.completed_integrator_step().0, OK);
        } else {
            let (s, o) = inst.do_step(t, 1e-3);
            assert_eq!(s, OK, "{:?}", inst.log.errors());
            t = o.last_successful_time;
        }
        out.extend(inst.all_values().expect("readable").into_iter().map(|(_, b)| b));
    }
    out
}

fn running_state(me: bool) -> St {
    if me { St::ContinuousTimeMode } else { St::StepMode }
}

pub fn set_fmu_state_gives_a_bit_identical_continuation(fmu: &'static Fmu3) {
    for me in fmu.kinds() {
        let (inst, t) = reach(fmu, me, default_setup(fmu), running_state(me));
        let _ = continue_run(&inst, t, 7);
        let t = inst.get_f64(&[TIME_VR]).1[0];
        let mut s: State = null_mut();
        assert_eq!(inst.get_fmu_state(&mut s), OK);
        let first = continue_run(&inst, t, 40);
        assert_eq!(inst.set_fmu_state(s), OK, "{:?}", inst.log.errors());
        assert_eq!(inst.get_f64(&[TIME_VR]).1[0].to_bits(), t.to_bits());
        let second = continue_run(&inst, t, 40);
        assert!(first == second, "{}: the continuation after fmi3SetFMUState differs", fmu.name());
        // Through bytes into a fresh instance: the same continuation.
        let bytes = inst.serialize(s).expect("serializes");
        let other = fmu.instance(me);
        let mut s2: State = null_mut();
        assert_eq!(other.deserialize(&bytes, &mut s2), OK, "{:?}", other.log.errors());
        assert_eq!(other.set_fmu_state(s2), OK, "{:?}", other.log.errors());
        let third = continue_run(&other, t, 40);
        assert!(first == third, "{}: the continuation from serialized bytes differs", fmu.name());
        // Serialize again: the same bytes.
        assert_eq!(other.serialize(s2).expect("serializes"), bytes);
        assert_eq!(inst.free_fmu_state(&mut s), OK);
        assert!(s.is_null(), "fmi3FreeFMUState sets the state to NULL");
        assert_eq!(inst.free_fmu_state(&mut s), OK, "freeing NULL is a no-op");
        assert_eq!(other.free_fmu_state(&mut s2), OK);
    }
}

pub fn a_state_of_each_phase_restores_that_phase(fmu: &'static Fmu3) {
    for me in fmu.kinds() {
        let setup = default_setup(fmu);
        for st in super::state_machine::states(me, setup) {
            let (inst, _) = reach(fmu, me, setup, st);
            let values = inst.all_values();
            let mut s: State = null_mut();
            assert_eq!(inst.get_fmu_state(&mut s), OK);
            let (donor, _) = reach(fmu, me, setup, running_state(me));
            assert_eq!(donor.set_fmu_state(s), OK, "{st}: {:?}", donor.log.errors());
            assert_eq!(donor.all_values(), values, "{st}: values after restoring");
            let (state, _) = crate::support::split_state(payload(&donor.state_bytes()));
            assert_eq!(state, st.to_string());
            assert_eq!(inst.free_fmu_state(&mut s), OK);
        }
    }
}

pub fn corrupted_and_foreign_states_are_refused_and_change_nothing(fmu: &'static Fmu3) {
    for me in fmu.kinds() {
        let (inst, _) = reach(fmu, me, default_setup(fmu), running_state(me));
        let bytes = inst.state_bytes();
        let mut cases: Vec<(String, Vec<u8>)> = Vec::new();
        for i in (0..bytes.len()).step_by((bytes.len() / 37).max(1)) {
            let mut b = bytes.clone();
            b[i] ^= 0x10;
            cases.push((format!("bit flipped at byte {i}"), b));
        }
        cases.push(("truncated".into(), bytes[..bytes.len() - 1].to_vec()));
        cases.push(("appended".into(), [bytes.as_slice(), &[0]].concat()));
        cases.push(("empty".into(), Vec::new()));
        // The FMI 2.0 serialization of the same binary and model.
        let two = crate::harness::by_name(fmu.name()).instance(me, "fmi2");
        cases.push(("an FMI 2.0 state".into(), crate::support::state_bytes(&two)));
        // Every other FMI 3.0 FMU's state.
        for other in FMI3_FMUS.iter().map(|n| by_name(n)).filter(|o| o.token != fmu.token) {
            for other_me in other.kinds() {
                let o = other.instance(other_me);
                cases.push((format!("a state of {}", other.name()), o.state_bytes()));
            }
        }
        for (what, b) in cases {
            let target = fmu.instance(me);
            let before = target.all_values();
            let mut s: State = null_mut();
            assert_eq!(target.deserialize(&b, &mut s), ERROR, "{}: {what} accepted", fmu.name());
            assert!(s.is_null(), "{what}: a refused deserialization wrote a state");
            target.log.assert_error(&["fmi3DeserializeFMUState"]);
            assert_eq!(target.all_values(), before, "{what}: changed the instance");
        }
        // A state of the other interface type deserializes but does not restore.
        if fmu.kinds().len() == 2 {
            let other = fmu.instance(!me);
            let mut s: State = null_mut();
            assert_eq!(other.deserialize(&bytes, &mut s), OK);
            let before = other.all_values();
            assert_eq!(other.set_fmu_state(s), ERROR, "a state of the other kind restored");
            other.log.assert_error(&["fmi3SetFMUState"]);
            assert_eq!(other.all_values(), before);
            assert_eq!(other.free_fmu_state(&mut s), OK);
        }
    }
}

pub fn set_fmu_state_recovers_from_an_error(fmu: &'static Fmu3) {
    for me in fmu.kinds() {
        let st = running_state(me);
        let (inst, t) = reach(fmu, me, default_setup(fmu), st);
        let mut s: State = null_mut();
        assert_eq!(inst.get_fmu_state(&mut s), OK);
        let values = inst.all_values();
        assert_eq!(inst.get_f64(&[u32::MAX]).0, ERROR);
        assert_eq!(inst.set_fmu_state(s), OK, "fmi3SetFMUState in Terminated: {:?}", inst.log.errors());
        assert_eq!(inst.all_values(), values);
        let run = continue_run(&inst, t, 10);
        let (fresh, _) = reach(fmu, me, default_setup(fmu), st);
        assert!(run == continue_run(&fresh, t, 10), "{}: a run after recovering differs", fmu.name());
        assert_eq!(inst.free_fmu_state(&mut s), OK);
    }
}

/// Every FMU state the FMU hands out restores, also after a legal but
/// extreme input (each Float64 input at ±f64::MAX, one at a time and all at
/// once, set in initialization mode): an output may overflow at
/// initialization, and the state holds the overflowed value.
/// fmi3SetFMUState and the serialized bytes give an instance with every
/// value bit-identical, and the bytes serialize again to themselves.
pub fn a_state_after_an_extreme_input_restores(fmu: &'static Fmu3) {
    let inputs: Vec<Vr> = fmu.fmu.md.real_inputs().iter().map(|v| v.vr).collect();
    let mut cases: Vec<Vec<(Vr, f64)>> = Vec::new();
    for &vr in &inputs {
        cases.push(vec![(vr, f64::MAX)]);
        cases.push(vec![(vr, -f64::MAX)]);
    }
    cases.push(inputs.iter().map(|&vr| (vr, f64::MAX)).collect());
    cases.push(inputs.iter().enumerate().map(|(i, &vr)| (vr, if i % 2 == 0 { f64::MAX } else { -f64::MAX })).collect());
    for me in fmu.kinds() {
        for case in &cases {
            let what = format!("{} {}: {case:?}", fmu.name(), if me { "ME" } else { "CS" });
            let inst = fmu.instance(me);
            assert_eq!(inst.enter_init(0.0, None), OK);
            let (vrs, u): (Vec<Vr>, Vec<f64>) = case.iter().copied().unzip();
            assert_eq!(inst.set_f64(&vrs, &u), OK, "{what}: finite, so accepted: {:?}", inst.log.errors());
            if inst.exit_init() != OK {
                // Refused with a reason is fine; the refused instance is not the subject.
                inst.log.assert_error(&["fmi3ExitInitializationMode"]);
                continue;
            }
            let values = inst.all_values().expect("readable after initialization");
            let mut s: State = null_mut();
            assert_eq!(inst.get_fmu_state(&mut s), OK);
            assert_eq!(inst.set_fmu_state(s), OK, "{what}: its own state: {:?}", inst.log.errors());
            assert_eq!(inst.all_values(), Some(values.clone()), "{what}: values after fmi3SetFMUState");
            let bytes = inst.serialize(s).expect("serializes");
            let other = fmu.instance(me);
            let mut copy: State = null_mut();
            assert_eq!(other.deserialize(&bytes, &mut copy), OK, "{what}: {:?}", other.log.errors());
            assert_eq!(other.serialize(copy).expect("serializes"), bytes, "{what}: re-serialized");
            assert_eq!(other.set_fmu_state(copy), OK, "{what}: its bytes: {:?}", other.log.errors());
            assert_eq!(other.all_values(), Some(values), "{what}: values after the bytes restored");
            assert_eq!(other.free_fmu_state(&mut copy), OK);
            assert_eq!(inst.free_fmu_state(&mut s), OK);
        }
    }
}
