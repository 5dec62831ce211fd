//! The FMI 3.0 state machine: every function in every state of each
//! interface type (and of Co-Simulation with and without Event Mode),
//! against `spec::allowed`; a refusal moves the instance to Terminated and
//! changes no variable; fmi3Reset recovers; instantiation refuses bad
//! arguments and undeclared interface types.

use super::harness::*;
use super::spec::{self, F, St};
use crate::spec::Ty;
use std::ffi::c_char;
use std::ptr::{null, null_mut};

/// An instance of the kind in state `st` (Co-Simulation with `setup`), and its time.
pub fn reach(fmu: &'static Fmu3, me: bool, setup: CsSetup, st: St) -> (Inst, f64) {
    let inst = fmu.try_instance(me, setup, c"conformance3").unwrap_or_else(|l| panic!("{:?}", l.records()));
    let md = &fmu.fmu.md;
    if let Some(u) = md.real_inputs().first() {
        assert_eq!(inst.set_f64(&[u.vr], &[md.valid_value(u, 2.0)]), OK, "{:?}", inst.log.errors());
    }
    if st == St::Instantiated {
        return (inst, 0.0);
    }
    assert_eq!(inst.enter_init(0.0, Some(10.0)), OK, "{:?}", inst.log.errors());
    if st == St::InitializationMode {
        return (inst, 0.0);
    }
    assert_eq!(inst.exit_init(), OK, "{:?}", inst.log.errors());
    let event_mode_first = me || setup.event_mode_used;
    let mut time = 0.0;
    match st {
        St::EventMode => assert!(event_mode_first, "no Event Mode for this setup"),
        St::ContinuousTimeMode => {
            assert_eq!(inst.enter_ct(), OK);
            assert_eq!(inst.set_time(1e-3), OK);
            time = 1e-3;
        }
        St::StepMode | St::Terminated if !me => {
            if event_mode_first {
                assert_eq!(inst.enter_step_mode(), OK);
            }
            assert_eq!(inst.do_step(0.0, 1e-3).0, OK, "{:?}", inst.log.errors());
            time = 1e-3;
        }
        _ => {}
    }
    if st == St::Terminated {
        assert_eq!(inst.terminate(), OK);
    }
    inst.log.clear();
    (inst, time)
}

/// The states an instance of the kind and setup can be in.
pub fn states(me: bool, setup: CsSetup) -> Vec<St> {
    if me {
        spec::ME_STATES.to_vec()
    } else {
        spec::CS_STATES.into_iter().filter(|s| *s != St::EventMode || setup.event_mode_used).collect()
    }
}

/// The setups to test: Co-Simulation with Event Mode (where declared) and without.
pub fn setups(fmu: &Fmu3) -> Vec<CsSetup> {
    let plain = CsSetup { event_mode_used: false, early_return_allowed: false };
    if fmu.has_event_mode() { vec![default_setup(fmu), plain] } else { vec![plain] }
}

/// The standard's answer for this instance: the table, plus fmi3EnterEventMode
/// in Co-Simulation only with eventModeUsed.
pub fn allowed(f: F, inst: &Inst, st: St) -> bool {
    spec::allowed(f, inst.me, st) && !(f == F::EnterEventMode && !inst.me && !inst.setup.event_mode_used)
}

/// Call `f` on `inst` with valid arguments (from the XML); the status.
pub fn call_valid(inst: &Inst, f: F, time: f64) -> S {
    let fmu = inst.fmu;
    let md = &fmu.fmu.md;
    let fns = &fmu.fmi;
    let c = inst.c;
    let nx = fmu.nx();
    let nz = fmu.indicators.len();
    let first = |ty: Ty| md.vars.iter().find(|v| v.ty == ty).map(|v| v.vr);
    let output = md.real_outputs().first().map(|v| v.vr);
    let input = md.real_inputs().first().map(|v| v.vr);
    let mut b = [0x55_u8; 6];
    let mut x = vec![0.0; nx.max(1)];
    let mut z = vec![0.0; nz.max(1)];
    let mut n = 0usize;
    let mut t = f64::NAN;
    let mut state: State = null_mut();
    // SAFETY: every pointer passed is valid for the count passed with it.
    unsafe {
        match f {
            F::SetDebugLogging => (fns.set_debug_logging)(c, 1, 0, null()),
            F::EnterInitializationMode => inst.enter_init(time, None),
            F::ExitInitializationMode => inst.exit_init(),
            F::EnterEventMode => inst.enter_event_mode(),
            F::Terminate => inst.terminate(),
            F::Reset => inst.reset(),
            F::GetFloat64 => inst.get_f64(&[TIME_VR]).0,
            F::SetFloat64 => match input.and_then(|vr| md.var(vr)) {
                Some(v) => inst.set_f64(&[v.vr], &[md.valid_value(v, 1.0)]),
                None => inst.set_f64(&[], &[]),
            },
            F::GetInt32 => inst.get_i32(&first(Ty::Integer).into_iter().collect::<Vec<_>>()).0,
            F::SetInt32 => inst.set_i32(&[], &[]),
            F::GetBoolean => inst.get_bool(&first(Ty::Boolean).into_iter().collect::<Vec<_>>()).0,
            F::SetBoolean => inst.set_bool(&[], &[]),
            F::GetFMUState | F::FreeFMUState => {
                let s = inst.get_fmu_state(&mut state);
                if s != OK {
                    return s;
                }
                if f == F::GetFMUState {
                    let _ = inst.free_fmu_state(&mut state);
                    s
                } else {
                    inst.free_fmu_state(&mut state)
                }
            }
            F::SetFMUState | F::SerializedFMUStateSize | F::SerializeFMUState | F::DeserializeFMUState => {
                // A state of this very instance, taken just before.
                let s = inst.get_fmu_state(&mut state);
                if s != OK {
                    return s;
                }
                let s = match f {
                    F::SetFMUState => inst.set_fmu_state(state),
                    F::SerializedFMUStateSize => (fns.serialized_fmu_state_size)(c, state, &mut n),
                    F::SerializeFMUState => inst.serialize(state).err().unwrap_or(OK),
                    _ => match inst.serialize(state) {
                        Ok(bytes) => {
                            let mut other: State = null_mut();
                            let s = inst.deserialize(&bytes, &mut other);
                            if s == OK {
                                let _ = inst.free_fmu_state(&mut other);
                            }
                            s
                        }
                        Err(s) => s,
                    },
                };
                let _ = inst.free_fmu_state(&mut state);
                s
            }
            F::GetDirectionalDerivative | F::GetAdjointDerivative => {
                // Without providesDirectionalDerivatives only the empty call is valid.
                let provides = md.interface(inst.me).is_some_and(|i| i.provides_directional_derivative);
                let (u, k): (Vec<Vr>, Vec<Vr>) = match (output, input) {
                    (Some(o), Some(i)) if provides => (vec![o], vec![i]),
                    _ => (vec![], vec![]),
                };
                let seed = vec![1.0; if f == F::GetDirectionalDerivative { k.len() } else { u.len() }];
                let mut out = vec![f64::NAN; if f == F::GetDirectionalDerivative { u.len() } else { k.len() }];
                let g = if f == F::GetDirectionalDerivative {
                    fns.get_directional_derivative
                } else {
                    fns.get_adjoint_derivative
                };
                g(c, u.as_ptr(), u.len(), k.as_ptr(), k.len(), seed.as_ptr(), seed.len(), out.as_mut_ptr(), out.len())
            }
            F::EnterConfigurationMode => (fns.enter_configuration_mode)(c),
            F::ExitConfigurationMode => (fns.exit_configuration_mode)(c),
            F::EvaluateDiscreteStates => (fns.evaluate_discrete_states)(c),
            F::ActivateModelPartition => (fns.activate_model_partition)(c, 0, time),
            F::UpdateDiscreteStates => inst.update_discrete_states().0,
            F::EnterContinuousTimeMode => inst.enter_ct(),
            F::CompletedIntegratorStep => inst.completed_integrator_step().0,
            F::SetTime => inst.set_time(time),
            F::SetContinuousStates => {
                let x: Vec<f64> = (0..nx).map(|i| 1e-3 * (i as f64 + 1.0)).collect();
                inst.set_states(&x)
            }
            F::GetContinuousStates => (fns.get_continuous_states)(c, x.as_mut_ptr(), nx),
            F::GetContinuousStateDerivatives => (fns.get_continuous_state_derivatives)(c, x.as_mut_ptr(), nx),
            F::GetNominalsOfContinuousStates => (fns.get_nominals_of_continuous_states)(c, x.as_mut_ptr(), nx),
            F::GetEventIndicators => (fns.get_event_indicators)(c, z.as_mut_ptr(), nz),
            F::GetNumberOfEventIndicators => (fns.get_number_of_event_indicators)(c, &mut n),
            F::GetNumberOfContinuousStates => (fns.get_number_of_continuous_states)(c, &mut n),
            F::EnterStepMode => inst.enter_step_mode(),
            F::GetOutputDerivatives => {
                let max = md.cs.as_ref().map_or(0, |i| i.max_output_derivative_order);
                let vrs: Vec<Vr> = output.filter(|_| max >= 1).into_iter().collect();
                let orders = vec![1; vrs.len()];
                let mut out = vec![f64::NAN; vrs.len()];
                (fns.get_output_derivatives)(c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), out.as_mut_ptr(), out.len())
            }
            F::DoStep => {
                let p = b.as_mut_ptr();
                (fns.do_step)(c, time, 1e-3, 1, p, p.add(1), p.add(2), &mut t)
            }
        }
    }
}

/// The instance is in Terminated: values readable, nothing moves, fmi3Reset recovers.
#[track_caller]
pub fn assert_terminated_then_reset(inst: &Inst, time: f64, what: &str) {
    assert_eq!(inst.get_f64(&[TIME_VR]).0, OK, "{what}: fmi3GetFloat64 in Terminated");
    if inst.me {
        assert_eq!(inst.set_time(time), ERROR, "{what}: fmi3SetTime after the error");
    } else {
        assert_eq!(inst.do_step(time, 1e-3).0, ERROR, "{what}: fmi3DoStep after the error");
    }
    inst.log.assert_error(&["not allowed in state Terminated"]);
    assert_eq!(inst.reset(), OK, "{what}: fmi3Reset");
    assert_eq!(inst.enter_init(0.0, None), OK, "{what}: a run after fmi3Reset");
}

pub fn every_function_in_every_state_follows_the_standard(fmu: &'static Fmu3) {
    let (mut allowed_cases, mut refused_cases) = (0, 0);
    for me in fmu.kinds() {
        let setups = if me { vec![default_setup(fmu)] } else { setups(fmu) };
        for setup in setups {
            for st in states(me, setup) {
                for f in spec::FUNCTIONS {
                    let (inst, time) = reach(fmu, me, setup, st);
                    let what = format!("{} on {} {setup:?} in {st}", f.name(), if me { "ME" } else { "CS" });
                    let before = inst.all_values();
                    let status = call_valid(&inst, f, time);
                    if allowed(f, &inst, st) {
                        allowed_cases += 1;
                        assert_eq!(status, OK, "{what}: {:?}", inst.log.records());
                        assert!(inst.log.errors().is_empty(), "{what}: {:?}", inst.log.errors());
                    } else {
                        refused_cases += 1;
                        assert_eq!(status, ERROR, "{what}: refused by the standard, but: {:?}", inst.log.records());
                        let name = f.name();
                        let words = if spec::other_interface_only(f, me) {
                            format!("{name}: only for")
                        } else {
                            format!("{name}: ")
                        };
                        inst.log.assert_error(&[&words]);
                        assert_eq!(inst.all_values(), before, "{what}: the refused call changed a value");
                        assert_terminated_then_reset(&inst, time, &what);
                    }
                }
            }
        }
    }
    println!("{}: {allowed_cases} allowed and {refused_cases} refused (function, state) pairs", fmu.name());
    assert!(allowed_cases > 0 && refused_cases > 0);
}

pub fn instantiation_refuses_bad_arguments(fmu: &'static Fmu3) {
    let setup = default_setup(fmu);
    for me in [false, true] {
        let got = fmu.try_instance(me, setup, c"kinds");
        assert_eq!(
            got.is_ok(),
            fmu.fmu.has(me),
            "{}: {} declared {}",
            fmu.name(),
            if me { "ME" } else { "CS" },
            fmu.fmu.has(me)
        );
    }
    let me = fmu.kinds()[0];
    let wrong = c"{00000000-0000-0000-0000-000000000000}";
    let log = fmu.try_instance_with(me, setup, c"x", wrong).err().expect("a wrong token is refused");
    log.assert_error(&["instantiationToken"]);
    // The token of every other FMU of the workspace is wrong too.
    for other in FMI3_FMUS.iter().map(|n| by_name(n)).filter(|o| o.token != fmu.token) {
        assert!(fmu.try_instance_with(me, setup, c"x", &other.token).is_err(), "{}'s token accepted", other.name());
    }
    for name in [c"", c" ", c"\t"] {
        assert!(fmu.try_instance(me, setup, name).is_err(), "instance name {name:?} accepted");
    }
    // NULL name, NULL token.
    // SAFETY: NULL strings are what is tested; the FMU must refuse them.
    unsafe {
        let f = &fmu.fmi;
        if me {
            assert!((f.instantiate_me)(null(), fmu.token.as_ptr(), null(), 0, 0, null_mut(), None).is_null());
            assert!((f.instantiate_me)(c"x".as_ptr(), null(), null(), 0, 0, null_mut(), None).is_null());
        } else {
            let cs = |name: *const c_char, token: *const c_char, n_req: usize, vr: *const Vr| {
                (f.instantiate_cs)(name, token, null(), 0, 0, 0, 0, vr, n_req, null_mut(), None, None)
            };
            assert!(cs(null(), fmu.token.as_ptr(), 0, null()).is_null());
            assert!(cs(c"x".as_ptr(), null(), 0, null()).is_null());
            // No variable is an intermediate variable.
            assert!(cs(c"x".as_ptr(), fmu.token.as_ptr(), 1, [1].as_ptr()).is_null());
        }
        if fmu.fmu.has(false) {
            // eventModeUsed = true is for an FMU that declares hasEventMode only.
            let events = CsSetup { event_mode_used: true, early_return_allowed: false };
            let got = fmu.try_instance(false, events, c"events");
            assert_eq!(got.is_ok(), fmu.has_event_mode(), "{}: eventModeUsed = true", fmu.name());
            if let Err(log) = got {
                log.assert_error(&["hasEventMode"]);
            }
        }
        // Scheduled Execution is not declared.
        let se = (f.instantiate_se)(
            c"x".as_ptr(),
            fmu.token.as_ptr(),
            null(),
            0,
            0,
            null_mut(),
            None,
            null(),
            null(),
            null(),
        );
        assert!(se.is_null());
        // fmi3FreeInstance(NULL) does nothing.
        (f.free_instance)(null_mut());
        assert_eq!(std::ffi::CStr::from_ptr((f.get_version)()).to_str(), Ok("3.0"));
    }
}

/// fmi3Reset brings back every start value; a rerun is bit-identical.
pub fn reset_then_rerun_is_bit_identical(fmu: &'static Fmu3) {
    for me in fmu.kinds() {
        let inst = fmu.instance(me);
        let first = run(&inst, 50, 0.0);
        assert_eq!(inst.reset(), OK);
        let second = run(&inst, 50, 0.0);
        assert!(first == second, "{}: rerun after fmi3Reset differs", fmu.name());
        let fresh = run(&fmu.instance(me), 50, 0.0);
        assert!(first == fresh, "{}: a fresh instance differs", fmu.name());
    }
}

/// The inputs of step `k`: every continuous Float64 input on a slow sine within its range.
pub fn inputs_at(fmu: &Fmu3, k: usize, phase: f64) -> (Vec<Vr>, Vec<f64>) {
    let md = &fmu.fmu.md;
    md.real_inputs()
        .iter()
        .enumerate()
        .map(|(i, v)| (v.vr, md.valid_value(v, 3.0 * ((k as f64 * 0.037) + phase + i as f64).sin())))
        .unzip()
}

/// Initialize (t = 0, no stop time) and run `n` steps of 1 ms (CS) or
/// explicit-Euler integrator steps (ME), every value as bits after each.
pub fn run(inst: &Inst, n: usize, phase: f64) -> Vec<u64> {
    let fmu = inst.fmu;
    let name = fmu.name();
    let nx = fmu.nx();
    let h = 1e-3;
    assert_eq!(inst.enter_init(0.0, None), OK, "{name}: {:?}", inst.log.errors());
    assert_eq!(inst.exit_init(), OK, "{name}: {:?}", inst.log.errors());
    if inst.me {
        assert_eq!(inst.enter_ct(), OK);
    } else if inst.setup.event_mode_used {
        assert_eq!(inst.enter_step_mode(), OK);
    }
    let mut out = Vec::new();
    let mut t = 0.0;
    for k in 0..n {
        let (vrs, u) = inputs_at(fmu, k, phase);
        assert_eq!(inst.set_f64(&vrs, &u), OK, "{name}: {:?}", inst.log.errors());
        if inst.me {
            let (s, x) = inst.get_array(0, nx);
            assert_eq!(s, OK);
            let (s, dx) = inst.get_array(1, nx);
            assert_eq!(s, OK);
            let next: Vec<f64> = x.iter().zip(&dx).map(|(x, d)| x + h * d).collect();
            t += h;
            assert_eq!(inst.set_time(t), OK);
            assert_eq!(inst.set_states(&next), OK);
            let (s, event, terminate) = inst.completed_integrator_step();
            assert_eq!((s, terminate), (OK, 0), "{name}: {:?}", inst.log.errors());
            if event != 0 {
                assert_eq!(inst.enter_event_mode(), OK);
                assert_eq!(inst.update_discrete_states().0, OK);
                assert_eq!(inst.enter_ct(), OK);
            }
        } else {
            let (s, o) = inst.do_step(t, h);
            assert_eq!(s, OK, "{name}: {:?}", inst.log.errors());
            t = o.last_successful_time;
            if o.event_handling_needed != 0 {
                assert_eq!(inst.enter_event_mode(), OK);
                assert_eq!(inst.update_discrete_states().0, OK);
                assert_eq!(inst.enter_step_mode(), OK);
            }
        }
        out.extend(inst.all_values().expect("every variable readable").into_iter().map(|(_, b)| b));
    }
    out
}
