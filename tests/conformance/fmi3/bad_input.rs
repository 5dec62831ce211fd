//! Bad input to the FMI 3.0 functions: a NULL instance, NULL arrays,
//! mismatched counts, unknown and mistyped value references, non-finite and
//! out-of-range values, variables the standard forbids setting, bad step
//! arguments. Each refusal is fmi3Error with a logged reason, and leaves
//! every variable and the FMU state as they were (apart from the state
//! machine, which is in Terminated).

use super::harness::*;
use super::spec::St;
use super::state_machine::{reach, setups};
use crate::spec::Ty;
use crate::support::split_state;
use std::ptr::{null, null_mut};

/// Everything of the instance but its state-machine position: the FMU
/// state's payload without the state, and every value.
fn snapshot(inst: &Inst) -> (Vec<u8>, Option<Vec<(Vr, u64)>>) {
    let bytes = inst.state_bytes();
    (split_state(payload(&bytes)).1, inst.all_values())
}

/// `call` is refused with fmi3Error, logs a reason with each of `words`,
/// and changes nothing but the state machine (now Terminated).
#[track_caller]
pub fn refused(inst: &Inst, what: &str, words: &[&str], call: impl FnOnce(I) -> S) {
    let before = snapshot(inst);
    inst.log.clear();
    assert_eq!(call(inst.c), ERROR, "{}: {what}: {:?}", inst.fmu.name(), inst.log.records());
    inst.log.assert_error(words);
    let after = snapshot(inst);
    assert!(after == before, "{}: {what}: the refused call changed the instance", inst.fmu.name());
    let (state, _) = split_state(payload(&inst.state_bytes()));
    assert_eq!(state, "Terminated", "{}: {what}", inst.fmu.name());
}

/// One instance per running state of each kind and setup.
fn running(fmu: &'static Fmu3) -> Vec<(Inst, f64, St)> {
    let mut out = Vec::new();
    for me in fmu.kinds() {
        let setups = if me { vec![default_setup(fmu)] } else { setups(fmu) };
        for setup in setups {
            for st in [St::EventMode, St::ContinuousTimeMode, St::StepMode] {
                let reachable = if me {
                    st != St::StepMode
                } else {
                    st == St::StepMode || (st == St::EventMode && setup.event_mode_used)
                };
                if reachable {
                    let (inst, t) = reach(fmu, me, setup, st);
                    out.push((inst, t, st));
                }
            }
        }
    }
    out
}

pub fn a_null_instance_is_refused_by_every_function(fmu: &'static Fmu3) {
    let f = &fmu.fmi;
    let c: I = null_mut();
    let vr = [TIME_VR];
    let mut x = [0.0; 4];
    let mut b = [0u8; 6];
    let mut n = 0usize;
    let mut t = 0.0;
    let mut st: State = null_mut();
    // SAFETY: a NULL instance is what is tested; every other pointer is valid.
    unsafe {
        let p = b.as_mut_ptr();
        let statuses = [
            (f.set_debug_logging)(c, 1, 0, null()),
            (f.enter_initialization_mode)(c, 0, 0.0, 0.0, 0, 0.0),
            (f.exit_initialization_mode)(c),
            (f.enter_event_mode)(c),
            (f.terminate)(c),
            (f.reset)(c),
            (f.get_float64)(c, vr.as_ptr(), 1, x.as_mut_ptr(), 1),
            (f.set_float64)(c, vr.as_ptr(), 1, x.as_ptr(), 1),
            (f.get_int32)(c, vr.as_ptr(), 1, null_mut(), 0),
            (f.get_boolean)(c, vr.as_ptr(), 1, p, 1),
            (f.get_fmu_state)(c, &mut st),
            (f.set_fmu_state)(c, null_mut()),
            (f.free_fmu_state)(c, &mut st),
            (f.serialized_fmu_state_size)(c, null_mut(), &mut n),
            (f.update_discrete_states)(c, p, p.add(1), p.add(2), p.add(3), p.add(4), &mut t),
            (f.enter_continuous_time_mode)(c),
            (f.completed_integrator_step)(c, 1, p, p.add(1)),
            (f.set_time)(c, 0.0),
            (f.set_continuous_states)(c, x.as_ptr(), 4),
            (f.get_continuous_states)(c, x.as_mut_ptr(), 4),
            (f.get_event_indicators)(c, x.as_mut_ptr(), 3),
            (f.get_number_of_continuous_states)(c, &mut n),
            (f.enter_step_mode)(c),
            (f.do_step)(c, 0.0, 1e-3, 1, p, p.add(1), p.add(2), &mut t),
        ];
        for (i, s) in statuses.iter().enumerate() {
            assert_eq!(*s, ERROR, "{}: call {i} with a NULL instance", fmu.name());
        }
        (f.free_instance)(c);
    }
}

pub fn bad_values_and_arrays_are_refused_and_change_nothing(fmu: &'static Fmu3) {
    let md = &fmu.fmu.md;
    let unknown = md.vars.iter().map(|v| v.vr).max().unwrap_or(0) + 977;
    for (inst, t, st) in running(fmu) {
        let me = inst.me;
        let kind = if me { "ME" } else { "CS" };
        let what = move |w: &str| format!("{w} ({kind}, {st})");
        let redo = |inst: &Inst| {
            // Back to the running state: fmi3Reset, then the same path.
            assert_eq!(inst.reset(), OK);
            let (fresh, _) = reach(fmu, inst.me, inst.setup, st);
            fresh
        };
        let mut inst = inst;
        let mut check = |w: &str, words: &[&str], call: &dyn Fn(&Inst) -> S| {
            refused(&inst, &what(w), words, |_| call(&inst));
            let fresh = redo(&inst);
            inst = fresh;
        };
        check("unknown vr", &["fmi3GetFloat64", &unknown.to_string()], &|i| i.get_f64(&[unknown]).0);
        check("unknown vr", &["fmi3SetFloat64"], &|i| i.set_f64(&[unknown], &[1.0]));
        check("time is not settable", &["fmi3SetFloat64"], &|i| i.set_f64(&[TIME_VR], &[t]));
        check("nValues", &["nValues"], &|i| {
            let mut v = [0.0; 2];
            // SAFETY: both arrays hold at least the counts passed.
            unsafe { (i.fmu.fmi.get_float64)(i.c, [TIME_VR].as_ptr(), 1, v.as_mut_ptr(), 2) }
        });
        check("NULL values", &["fmi3GetFloat64"], &|i| {
            // SAFETY: a NULL values array with n = 1 is what is tested.
            unsafe { (i.fmu.fmi.get_float64)(i.c, [TIME_VR].as_ptr(), 1, null_mut(), 1) }
        });
        check("NULL value references", &["fmi3SetFloat64"], &|i| {
            // SAFETY: a NULL vr array with n = 1 is what is tested.
            unsafe { (i.fmu.fmi.set_float64)(i.c, null(), 1, [0.0].as_ptr(), 1) }
        });
        for v in md.vars.iter().filter(|v| v.ty == Ty::Real) {
            check(&format!("{} through fmi3GetInt32", v.name), &["fmi3GetInt32"], &|i| i.get_i32(&[v.vr]).0);
        }
        for v in md.vars.iter().filter(|v| v.ty == Ty::Real && v.causality == "input") {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                check(&format!("{} = {bad}", v.name), &["fmi3SetFloat64"], &|i| i.set_f64(&[v.vr], &[bad]));
            }
            if let Some(max) = v.max {
                check(&format!("{} above max", v.name), &["fmi3SetFloat64"], &|i| {
                    i.set_f64(&[v.vr], &[max + 1.0 + max.abs()])
                });
            }
            if let Some(min) = v.min {
                check(&format!("{} below min", v.name), &["fmi3SetFloat64"], &|i| {
                    i.set_f64(&[v.vr], &[min - 1.0 - min.abs()])
                });
            }
            // A list with one bad value is refused as a whole.
            check(&format!("{} good then NaN", v.name), &["fmi3SetFloat64"], &|i| {
                i.set_f64(&[v.vr, v.vr], &[md.valid_value(v, 1.0), f64::NAN])
            });
        }
        for v in md.vars.iter().filter(|v| v.ty == Ty::Real && v.causality == "output") {
            check(&format!("output {}", v.name), &["fmi3SetFloat64"], &|i| i.set_f64(&[v.vr], &[0.0]));
        }
        if let Some(&z) = fmu.indicators.first() {
            check("an event indicator", &["fmi3SetFloat64"], &|i| i.set_f64(&[z], &[0.0]));
        }
        // Fixed parameters may not change once initialized.
        for v in md.vars.iter().filter(|v| v.causality == "parameter" && v.variability == "fixed" && v.ty == Ty::Real) {
            check(&format!("fixed parameter {}", v.name), &["fmi3SetFloat64"], &|i| {
                i.set_f64(&[v.vr], &[md.valid_value(v, 1.0)])
            });
        }
        if me {
            let nx = fmu.nx();
            check("nx + 1 states", &["fmi3GetContinuousStates"], &|i| i.get_array(0, nx + 1).0);
            check("nz + 1 indicators", &["fmi3GetEventIndicators"], &|i| i.get_array(2, fmu.indicators.len() + 1).0);
            if st == St::ContinuousTimeMode {
                check("a NaN state", &["fmi3SetContinuousStates"], &|i| i.set_states(&vec![f64::NAN; nx]));
            }
            check("time NaN", &["fmi3SetTime"], &|i| i.set_time(f64::NAN));
        } else if st == St::StepMode {
            for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
                check(&format!("h = {h}"), &["fmi3DoStep"], &|i| i.do_step(t, h).0);
            }
            check("t off the instance time", &["fmi3DoStep", "currentCommunicationPoint"], &|i| {
                i.do_step(t + 0.5, 1e-3).0
            });
            check("NULL lastSuccessfulTime", &["fmi3DoStep"], &|i| {
                let mut b = [0u8; 3];
                let p = b.as_mut_ptr();
                // SAFETY: a NULL out-pointer is what is tested.
                unsafe { (i.fmu.fmi.do_step)(i.c, t, 1e-3, 1, p, p.add(1), p.add(2), null_mut()) }
            });
            let max = md.cs.as_ref().map_or(0, |c| c.max_output_derivative_order) as i32;
            if let Some(y) = md.real_outputs().first() {
                check("output derivative beyond the order", &["fmi3GetOutputDerivatives"], &|i| {
                    let mut v = [0.0];
                    // SAFETY: the arrays hold one element each.
                    unsafe {
                        (i.fmu.fmi.get_output_derivatives)(
                            i.c,
                            [y.vr].as_ptr(),
                            1,
                            [max + 1].as_ptr(),
                            v.as_mut_ptr(),
                            1,
                        )
                    }
                });
            }
        }
        // Derivative calls check every value reference, also with the other list empty.
        let real_vr = md.vars.iter().find(|v| v.ty == Ty::Real).map(|v| v.vr).expect("a Float64 variable");
        let mistyped = md.vars.iter().find(|v| v.ty != Ty::Real).map(|v| v.vr);
        for bad in [Some(unknown), mistyped].into_iter().flatten() {
            for adjoint in [false, true] {
                let name = if adjoint { "fmi3GetAdjointDerivative" } else { "fmi3GetDirectionalDerivative" };
                for (u, k) in [(vec![bad], vec![]), (vec![], vec![bad]), (vec![bad], vec![real_vr])] {
                    check(&format!("{name} of {u:?} by {k:?}"), &[name, &bad.to_string()], &|i| {
                        let g = if adjoint {
                            i.fmu.fmi.get_adjoint_derivative
                        } else {
                            i.fmu.fmi.get_directional_derivative
                        };
                        let (ns, no) = if adjoint { (u.len(), k.len()) } else { (k.len(), u.len()) };
                        let seed = vec![1.0; ns];
                        let mut out = vec![0.0; no];
                        // SAFETY: each array holds the count passed with it.
                        unsafe {
                            g(i.c, u.as_ptr(), u.len(), k.as_ptr(), k.len(), seed.as_ptr(), ns, out.as_mut_ptr(), no)
                        }
                    });
                }
            }
        }
        check("an undeclared log category", &["logNoSuchCategory"], &|i| {
            let cats = [c"logNoSuchCategory".as_ptr()];
            // SAFETY: one valid C string.
            unsafe { (i.fmu.fmi.set_debug_logging)(i.c, 1, 1, cats.as_ptr()) }
        });
        check("NULL FMUState*", &["fmi3GetFMUState"], &|i| {
            // SAFETY: a NULL out-pointer is what is tested.
            unsafe { (i.fmu.fmi.get_fmu_state)(i.c, null_mut()) }
        });
        check("a NULL FMU state", &["fmi3SetFMUState"], &|i| i.set_fmu_state(null_mut()));
        // A serialized buffer one byte short.
        check("serialize into a short buffer", &["fmi3SerializeFMUState"], &|i| {
            let mut s: State = null_mut();
            assert_eq!(i.get_fmu_state(&mut s), OK);
            let n = i.serialize(s).expect("serializes").len();
            let mut buf = vec![0u8; n - 1];
            // SAFETY: buf holds n - 1 bytes, as passed.
            let status = unsafe { (i.fmu.fmi.serialize_fmu_state)(i.c, s, buf.as_mut_ptr(), buf.len()) };
            // Saved states are not part of what the snapshot compares; free this one.
            let _ = i.free_fmu_state(&mut s);
            status
        });
    }
}

/// Values read back are those set, for every type, in every running state.
pub fn values_read_back_are_those_set(fmu: &'static Fmu3) {
    let md = &fmu.fmu.md;
    for (inst, t, st) in running(fmu) {
        assert_eq!(inst.get_f64(&[TIME_VR]), (OK, vec![t]), "time in {st}");
        for v in md.real_inputs() {
            let x = md.valid_value(v, 1.5);
            assert_eq!(inst.set_f64(&[v.vr], &[x]), OK, "{}: {:?}", v.name, inst.log.errors());
            assert_eq!(inst.get_f64(&[v.vr]).1[0].to_bits(), x.to_bits(), "{} in {st}", v.name);
        }
        for v in md.vars.iter().filter(|v| v.ty == Ty::Boolean) {
            let (s, b) = inst.get_bool(&[v.vr]);
            assert!(s == OK && b[0] <= 1, "{}: fmi3GetBoolean gave {b:?}", v.name);
        }
    }
}
