//! The FMU binary driven through its C ABI, as a master would: the cdylib is
//! loaded with dlopen and every call goes through the exported FMI 2.0
//! functions (see `common` for the loader and the capturing logger).
//!
//! The library is `$QUARTERCAR_SO` if set (`cargo xtask test` points it at the
//! release build), else `target/<profile>/libquartercar.so`, which `cargo test`
//! builds next to this test's executable.
//!
//! Only on targets where the non-variadic capturing logger receives the
//! variadic argument correctly (see `common::LoggerFn`).
#![cfg(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")))]

mod common;

use common::vr::{self, OUTPUTS};
use common::*;
use std::ffi::{CStr, CString, c_char};
use std::ptr::{null, null_mut};

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

/// The seed configuration: wheel only, m = 80, d = 1500, c_A = 4000, c_R = 36000.
const SEED_M: f64 = 80.0;
const SEED_D: f64 = 1500.0;
const SEED_C_A: f64 = 4000.0;
const SEED_C_R: f64 = 36000.0;
const SEED_STEP: f64 = 0.1;

/// Closed-form response of m·ÿ = −d·ẏ − c_A·y − c_R·(y − y_S) to a road step
/// y_S at t = 0 from rest: y = K(1 − e^{−σt}(cos ωd t + σ/ωd sin ωd t)) and
/// ẏ = K ω0²/ωd e^{−σt} sin ωd t, K = c_R y_S / (c_A + c_R), σ = d/(2m),
/// ω0² = (c_A + c_R)/m, ωd = sqrt(ω0² − σ²). Returns (K, y, ẏ).
fn seed_closed_form(t: f64) -> (f64, f64, f64) {
    let c = SEED_C_A + SEED_C_R;
    let k = SEED_C_R * SEED_STEP / c;
    let sigma = SEED_D / (2.0 * SEED_M);
    let w0_sq = c / SEED_M;
    let wd = (w0_sq - sigma * sigma).sqrt();
    let e = (-sigma * t).exp();
    let (s, co) = (wd * t).sin_cos();
    (k, k * (1.0 - e * (co + sigma / wd * s)), k * w0_sq / wd * e * s)
}

/// Run the seed step experiment on `inst` (Instantiated): stop time 1,
/// parameters before initialization, y_S = 0.1, 1000 steps of 1e-3.
/// Returns (t_k, outputs_k) for k = 0..=1000 and the master's final time.
fn run_seed(inst: &Instance) -> (Vec<(f64, Vec<f64>)>, f64) {
    assert_eq!(inst.setup_experiment(0.0, Some(1.0)), OK);
    assert_eq!(inst.set_boolean(&[vr::BODY_FIXED], &[true]), OK);
    assert_eq!(inst.set_real(&[vr::M_R, vr::C_A, vr::D_A, vr::C_R], &[SEED_M, SEED_C_A, SEED_D, SEED_C_R]), OK);
    assert_eq!(inst.enter_initialization_mode(), OK);
    assert_eq!(inst.set_real(&[vr::Y_S], &[SEED_STEP]), OK);
    assert_eq!(inst.exit_initialization_mode(), OK, "{:?}", inst.log.records());
    let h = 1e-3;
    let mut t = 0.0;
    let mut traj = vec![(0.0, inst.real(&OUTPUTS))];
    for k in 1..=1000 {
        assert_eq!(inst.do_step(t, h), OK, "step {k} from t = {t}: {:?}", inst.log.errors());
        t += h;
        traj.push((k as f64 * h, inst.real(&OUTPUTS)));
    }
    (traj, t)
}

/// y_R within 1e-12·K of the closed form at every step, v_R within 1e-12 of
/// the peak speed, and the body exactly still.
#[track_caller]
fn check_seed(traj: &[(f64, Vec<f64>)]) {
    let v_peak = traj.iter().map(|(t, _)| seed_closed_form(*t).2.abs()).fold(0.0, f64::max);
    for (t, y) in traj {
        let (k, y_ref, v_ref) = seed_closed_form(*t);
        assert!((k - 0.09).abs() < 1e-15, "K = {k}");
        let (y_a, y_r, v_a, v_r) = (y[0], y[1], y[2], y[3]);
        assert_eq!(y_a, 0.0, "y_A at t = {t}");
        assert_eq!(v_a, 0.0, "v_A at t = {t}");
        let rel = (y_r - y_ref).abs() / k;
        assert!(rel <= 1e-12, "y_R at t = {t}: {y_r} vs closed form {y_ref} (relative error {rel:e})");
        let rel_v = (v_r - v_ref).abs() / v_peak;
        assert!(rel_v <= 1e-12, "v_R at t = {t}: {v_r} vs closed form {v_ref} (relative error {rel_v:e})");
        // tireDeflection = y_R − y_S (vr 27)
        assert!((y[7] - (y_r - SEED_STEP)).abs() <= 1e-15, "tireDeflection at t = {t}");
    }
}

/// Assert `c` is NULL (freeing it otherwise, then failing).
#[track_caller]
fn assert_refused(c: Component, what: &str) {
    if !c.is_null() {
        // SAFETY: a live instance just returned by fmi2Instantiate.
        unsafe { (fmi().free_instance)(c) };
        panic!("fmi2Instantiate accepted {what}");
    }
}

// ---------------------------------------------------------------------------
// 1. Full run
// ---------------------------------------------------------------------------

#[test]
fn full_run_matches_closed_form_step_response() {
    let inst = Instance::new("seed step", true);
    let (traj, t_end) = run_seed(&inst);
    assert_eq!(traj.len(), 1001);
    assert!((t_end - 1.0).abs() < 1e-12, "final time {t_end}");
    check_seed(&traj);
    // The end is the final value approached: K(1 − e^{−9.375}·…) ≈ K.
    let y_end = traj[1000].1[1];
    assert!((y_end - 0.09).abs() < 1e-5, "y_R(1) = {y_end}");

    let (s, last) = inst.get_real_status(LAST_SUCCESSFUL_TIME);
    assert_eq!((s, last.to_bits()), (OK, t_end.to_bits()));
    assert_eq!(inst.terminate(), OK);
    // Outputs stay readable after fmi2Terminate and are unchanged.
    assert_eq!(bits(&inst.real(&OUTPUTS)), bits(&traj[1000].1));
    assert!(inst.log.errors().is_empty(), "{:?}", inst.log.errors());
    drop(inst); // fmi2FreeInstance
}

// ---------------------------------------------------------------------------
// 2. fmi2Instantiate refusals
// ---------------------------------------------------------------------------

#[test]
fn instantiate_refuses_bad_arguments() {
    let log = Collector::default();
    let cb = callbacks(&log);
    let guid = CString::new(guid()).unwrap();
    let name = c"refusals";

    // The good case works with these very arguments.
    let ok = instantiate_raw(Some(name), CO_SIMULATION, Some(&guid), Some(&cb), true);
    assert!(!ok.is_null(), "{:?}", log.records());
    // SAFETY: live instance.
    unsafe { (fmi().free_instance)(ok) };
    log.clear();

    let wrong = c"{00000000-0000-0000-0000-000000000000}";
    assert_refused(instantiate_raw(Some(name), CO_SIMULATION, Some(wrong), Some(&cb), true), "a wrong GUID");
    log.assert_error(&["GUID", "{00000000-0000-0000-0000-000000000000}"]);
    assert!(log.records().iter().all(|r| r.instance_name == "refusals"));
    log.clear();

    assert_refused(instantiate_raw(Some(name), CO_SIMULATION, None, Some(&cb), true), "a NULL GUID");
    log.assert_error(&["GUID"]);
    log.clear();

    // Model Exchange is provided too: an instance, no error.
    let me = instantiate_raw(Some(name), MODEL_EXCHANGE, Some(&guid), Some(&cb), true);
    assert!(!me.is_null(), "fmi2ModelExchange refused: {:?}", log.records());
    // SAFETY: live instance.
    unsafe { (fmi().free_instance)(me) };
    assert!(log.errors().is_empty(), "{:?}", log.errors());
    log.clear();

    assert_refused(instantiate_raw(Some(name), 7, Some(&guid), Some(&cb), true), "fmuType 7");
    log.assert_error(&["fmuType", "7"]);
    log.clear();

    assert_refused(instantiate_raw(Some(c""), CO_SIMULATION, Some(&guid), Some(&cb), true), "an empty name");
    log.assert_error(&["instanceName"]);
    log.clear();

    assert_refused(instantiate_raw(None, CO_SIMULATION, Some(&guid), Some(&cb), true), "a NULL name");
    log.assert_error(&["instanceName"]);

    assert_refused(instantiate_raw(Some(name), CO_SIMULATION, Some(&guid), None, true), "NULL callbacks");

    let no_logger = CallbackFunctions { logger: None, ..cb };
    assert_refused(instantiate_raw(Some(name), CO_SIMULATION, Some(&guid), Some(&no_logger), true), "a NULL logger");
}

// ---------------------------------------------------------------------------
// 3. Illegal call order and the Error state
// ---------------------------------------------------------------------------

#[test]
fn illegal_call_order_is_an_error() {
    let inst = Instance::new("order", true);
    assert_eq!(inst.do_step(0.0, 1e-3), ERROR);
    inst.log.assert_error(&["fmi2DoStep: not allowed in state Instantiated"]);

    let inst = Instance::new("order", true);
    assert_eq!(inst.exit_initialization_mode(), ERROR);
    inst.log.assert_error(&["fmi2ExitInitializationMode: not allowed in state Instantiated"]);

    let inst = Instance::new("order", true);
    assert_eq!(inst.enter_initialization_mode(), OK);
    assert_eq!(inst.enter_initialization_mode(), ERROR);
    inst.log.assert_error(&["fmi2EnterInitializationMode: not allowed in state InitializationMode"]);

    let inst = running("order");
    assert_eq!(inst.setup_experiment(0.0, Some(1.0)), ERROR);
    inst.log.assert_error(&["fmi2SetupExperiment: not allowed in state StepComplete"]);

    let inst = Instance::new("order", true);
    let (s, _) = inst.get_real(&[vr::M_A]);
    assert_eq!(s, ERROR);
    inst.log.assert_error(&["fmi2GetReal: not allowed in state Instantiated"]);

    let inst = running("order");
    assert_eq!(inst.do_step(0.0, 1e-3), OK);
    assert_eq!(inst.terminate(), OK);
    assert_eq!(inst.terminate(), ERROR);
    inst.log.assert_error(&["fmi2Terminate: not allowed in state Terminated"]);
    assert_eq!(inst.do_step(1e-3, 1e-3), ERROR);
}

#[test]
fn error_state_allows_get_and_reset_only() {
    let inst = running("error state");
    assert_eq!(inst.set_real(&[vr::Y_S], &[0.01]), OK);
    assert_eq!(inst.do_step(0.0, 1e-3), OK);
    let before = inst.real(&OUTPUTS);
    // An illegal call moves the instance to the Error state.
    assert_eq!(inst.setup_experiment(0.0, None), ERROR);
    inst.log.clear();

    // fmi2GetReal is allowed in Error and returns the last values.
    let (s, after) = inst.get_real(&OUTPUTS);
    assert_eq!(s, OK);
    assert_eq!(bits(&after), bits(&before));
    // fmi2DoStep, fmi2SetReal and fmi2Terminate are not.
    assert_eq!(inst.do_step(1e-3, 1e-3), ERROR);
    inst.log.assert_error(&["fmi2DoStep: not allowed in state Error"]);
    assert_eq!(inst.set_real(&[vr::Y_S], &[0.0]), ERROR);
    inst.log.assert_error(&["fmi2SetReal: not allowed in state Error"]);
    assert_eq!(inst.terminate(), ERROR);

    // fmi2Reset returns to Instantiated: getReal is refused there again ...
    assert_eq!(inst.reset(), OK);
    let (s, _) = inst.get_real(&[vr::M_A]);
    assert_eq!(s, ERROR, "fmi2GetReal after fmi2Reset must see state Instantiated");
    inst.log.assert_error(&["fmi2GetReal: not allowed in state Instantiated"]);
    // ... and once more from the Error state, a full run works.
    assert_eq!(inst.reset(), OK);
    inst.log.clear();
    let (traj, _) = run_seed(&inst);
    check_seed(&traj);
    assert!(inst.log.errors().is_empty(), "{:?}", inst.log.errors());
    assert_eq!(inst.terminate(), OK);
}

// ---------------------------------------------------------------------------
// 4. Non-finite inputs
// ---------------------------------------------------------------------------

#[test]
fn non_finite_inputs_are_refused_and_change_nothing() {
    for (input, name) in [(vr::Y_S, "y_S"), (vr::F_A, "F_A")] {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let inst = running("non-finite");
            let mut t = 0.0;
            for k in 0..20 {
                let u = [0.02 * (k as f64 * 0.3).sin(), 150.0 * (k as f64 * 0.2).cos()];
                assert_eq!(inst.set_real(&[vr::Y_S, vr::F_A], &u), OK);
                assert_eq!(inst.do_step(t, 1e-3), OK);
                t += 1e-3;
            }
            let before = inst.real(&OUTPUTS);
            let inputs_before = inst.real(&[vr::Y_S, vr::F_A]);
            assert!(before.iter().all(|v| v.is_finite()) && before.iter().any(|v| *v != 0.0), "{before:?}");

            assert_eq!(inst.set_real(&[input], &[bad]), ERROR, "{name} = {bad}");
            inst.log.assert_error(&["fmi2SetReal", name]);

            let (s, after) = inst.get_real(&OUTPUTS);
            assert_eq!(s, OK, "fmi2GetReal in the Error state");
            assert_eq!(bits(&after), bits(&before), "{name} = {bad} changed the outputs");
            assert_eq!(
                bits(&inst.real(&[vr::Y_S, vr::F_A])),
                bits(&inputs_before),
                "{name} = {bad} changed the inputs"
            );
        }
    }
}

// ---------------------------------------------------------------------------
// 5. Parameter rules
// ---------------------------------------------------------------------------

#[test]
fn negative_mass_is_refused_atomically() {
    let inst = running("negative mass");
    assert_eq!(inst.real(&[vr::M_A]), [317.5]);
    assert_eq!(inst.set_real(&[vr::M_A], &[-1.0]), ERROR);
    inst.log.assert_error(&["m_A", "-1", "must be finite and > 0"]);
    assert_eq!(inst.real(&[vr::M_A]), [317.5]);

    // A batch: the valid first value must not be applied either.
    assert_eq!(inst.reset(), OK);
    initialize(&inst, None);
    inst.log.clear();
    assert_eq!(inst.set_real(&[vr::M_A, vr::M_R], &[400.0, -5.0]), ERROR);
    inst.log.assert_error(&["m_R", "-5", "must be finite and > 0"]);
    assert_eq!(inst.real(&[vr::M_A, vr::M_R]), [317.5, 45.4]);

    // The same batch before initialization (state Instantiated).
    let inst = Instance::new("negative mass", true);
    assert_eq!(inst.set_real(&[vr::M_A, vr::M_R], &[400.0, -5.0]), ERROR);
    inst.log.assert_error(&["m_R", "must be finite and > 0"]);
    assert_eq!(inst.real(&[vr::M_A, vr::M_R]), [317.5, 45.4]);
}

// ---------------------------------------------------------------------------
// 6./7. Determinism: interleaved instances and fmi2Reset
// ---------------------------------------------------------------------------

struct Scenario {
    params: &'static [(Vr, f64)],
    body_fixed: Option<bool>,
    h: f64,
    steps: usize,
    phase: f64,
}

/// Default parameters, road and actuator both moving.
const SCENARIO_A: Scenario = Scenario { params: &[], body_fixed: None, h: 1e-3, steps: 400, phase: 0.0 };
/// Other parameters, step size and inputs.
const SCENARIO_B: Scenario = Scenario {
    params: &[(vr::M_A, 400.0), (vr::C_A, 25000.0), (vr::D_R, 50.0), (vr::G, 9.0)],
    body_fixed: None,
    h: 2.5e-3,
    steps: 300,
    phase: 1.3,
};
/// The wheel-only model with another tyre.
const SCENARIO_C: Scenario = Scenario {
    params: &[(vr::M_R, 60.0), (vr::C_R, 150000.0)],
    body_fixed: Some(true),
    h: 5e-4,
    steps: 200,
    phase: 2.1,
};

/// Drives one instance through a scenario one step at a time.
struct Runner<'a> {
    inst: &'a Instance,
    sc: &'a Scenario,
    k: usize,
    t: f64,
    out: Vec<u64>,
}

impl<'a> Runner<'a> {
    fn inputs(sc: &Scenario, k: usize) -> [f64; 2] {
        let x = k as f64 * 0.037 + sc.phase;
        [0.03 * x.sin() + 0.01 * (3.0 * x).cos(), 300.0 * (0.7 * x).cos()]
    }

    fn start(inst: &'a Instance, sc: &'a Scenario) -> Self {
        assert_eq!(inst.setup_experiment(0.0, None), OK);
        if let Some(b) = sc.body_fixed {
            assert_eq!(inst.set_boolean(&[vr::BODY_FIXED], &[b]), OK);
        }
        for &(r, v) in sc.params {
            assert_eq!(inst.set_real(&[r], &[v]), OK);
        }
        assert_eq!(inst.enter_initialization_mode(), OK);
        assert_eq!(inst.set_real(&[vr::Y_S, vr::F_A], &Self::inputs(sc, 0)), OK);
        assert_eq!(inst.exit_initialization_mode(), OK);
        let out = bits(&inst.real(&OUTPUTS));
        Self { inst, sc, k: 0, t: 0.0, out }
    }

    fn step(&mut self) {
        assert_eq!(self.inst.set_real(&[vr::Y_S, vr::F_A], &Self::inputs(self.sc, self.k)), OK);
        assert_eq!(self.inst.do_step(self.t, self.sc.h), OK, "{:?}", self.inst.log.errors());
        self.t += self.sc.h;
        self.k += 1;
        self.out.extend(bits(&self.inst.real(&OUTPUTS)));
    }

    fn done(&self) -> bool {
        self.k >= self.sc.steps
    }

    fn run(inst: &'a Instance, sc: &'a Scenario) -> Vec<u64> {
        let mut r = Self::start(inst, sc);
        while !r.done() {
            r.step();
        }
        r.out
    }
}

#[test]
fn interleaved_instances_match_separate_runs() {
    let alone_a = Runner::run(&Instance::new("A alone", false), &SCENARIO_A);
    let alone_b = Runner::run(&Instance::new("B alone", false), &SCENARIO_B);
    assert_ne!(alone_a[9..18], alone_b[9..18], "the scenarios must differ");

    let (ia, ib) = (Instance::new("A", false), Instance::new("B", false));
    let (mut a, mut b) = (Runner::start(&ia, &SCENARIO_A), Runner::start(&ib, &SCENARIO_B));
    while !(a.done() && b.done()) {
        if !a.done() {
            a.step();
        }
        if !b.done() {
            b.step();
        }
    }
    assert!(a.out == alone_a, "instance A differs when interleaved with B");
    assert!(b.out == alone_b, "instance B differs when interleaved with A");
    assert!(ia.log.errors().is_empty() && ib.log.errors().is_empty());

    // The same, with instances running concurrently on several threads.
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..6)
            .map(|i| {
                scope.spawn(move || {
                    let sc = if i % 2 == 0 { &SCENARIO_A } else { &SCENARIO_B };
                    (i, Runner::run(&Instance::new(&format!("thread {i}"), false), sc))
                })
            })
            .collect();
        for h in handles {
            let (i, out) = h.join().expect("thread panicked");
            let alone = if i % 2 == 0 { &alone_a } else { &alone_b };
            assert!(out == *alone, "thread {i} differs from the run alone");
        }
    });
}

#[test]
fn batch_reads_give_each_value_whatever_the_list() {
    // Reads of the same list after every step take a remembered plan;
    // changing, reordered, partial and mixed lists must give the values of
    // one-by-one reads all the same, and a bad list must still be refused.
    // Two instances in lockstep: one reads only lists (so its plan lives
    // across steps), the other only single values.
    let (lists_inst, single_inst) = (seed_instance("batch reads", None), seed_instance("single reads", None));
    let everything: Vec<Vr> = [OUTPUTS.as_slice(), &[29, 70, 71, 72, 73]].concat();
    let reversed: Vec<Vr> = everything.iter().rev().copied().collect();
    let mixed = [vr::Y_R, vr::M_R, 24, vr::Y_S, 71, vr::D_R];
    let lists: [&[Vr]; 7] = [&everything, &everything, &reversed, &OUTPUTS[..3], &mixed, &everything, &[25, 25, 21]];
    let mut t = 0.0;
    for k in 0..40 {
        let u = [0.01 * (k % 7) as f64, 50.0 * (k % 3) as f64];
        for inst in [&lists_inst, &single_inst] {
            assert_eq!(inst.set_real(&[vr::Y_S, vr::F_A], &u), OK);
            assert_eq!(inst.do_step(t, 1e-3), OK);
        }
        t += 1e-3;
        let list = lists[k % lists.len()];
        let single: Vec<f64> = list.iter().map(|v| single_inst.real(&[*v])[0]).collect();
        // The first read after the step may take the plan of the step
        // before (same list), the second takes this one's.
        for read in 0..2 {
            assert_eq!(lists_inst.real(list), single, "step {k}, read {read}, list {list:?}");
        }
        assert!(k < 3 || single.iter().any(|v| *v != 0.0), "step {k}: the car moves");
    }
    // The planned list followed by an unknown value reference: refused.
    let planned: Vec<f64> = everything.iter().map(|v| single_inst.real(&[*v])[0]).collect();
    assert_eq!(lists_inst.real(&everything), planned);
    let bad: Vec<Vr> = [everything.as_slice(), &[9999]].concat();
    assert_eq!(lists_inst.get_real(&bad).0, ERROR);
    lists_inst.log.assert_error(&["9999"]);
}

#[test]
fn input_lists_set_the_same_inputs_whatever_their_order() {
    // All inputs in the XML's order take a block copy; every other list
    // (reordered, partial, repeated, mixed with a parameter) takes the
    // element-wise path: both must set the same inputs, bit for bit.
    let (block, other) = (seed_instance("inputs in order", None), seed_instance("inputs otherwise", None));
    let m_r = other.real(&[vr::M_R])[0];
    let mut t = 0.0;
    for k in 0..24 {
        // (-0.0 now and then: its bits must survive every path.)
        let f_a = if k % 5 == 2 { -0.0 } else { 120.0 * (k as f64 * 0.4).cos() };
        let u = [if k % 7 == 3 { -0.0 } else { 0.02 * (k as f64 * 0.7).sin() }, f_a];
        assert_eq!(block.set_real(&[vr::Y_S, vr::F_A], &u), OK);
        let status = match k % 4 {
            0 => other.set_real(&[vr::F_A, vr::Y_S], &[u[1], u[0]]),
            1 => other.set_real(&[vr::Y_S], &[u[0]]) | other.set_real(&[vr::F_A], &[u[1]]),
            2 => other.set_real(&[vr::Y_S, vr::F_A, vr::Y_S], &[7.0, u[1], u[0]]),
            _ => other.set_real(&[vr::Y_S, vr::M_R, vr::F_A], &[u[0], m_r, u[1]]),
        };
        assert_eq!(status, OK, "step {k}");
        for inst in [&block, &other] {
            assert_eq!(bits(&inst.real(&[vr::Y_S, vr::F_A])), bits(&u), "step {k}");
            assert_eq!(inst.do_step(t, 1e-3), OK);
        }
        t += 1e-3;
        assert_eq!(bits(&block.real(&OUTPUTS)), bits(&other.real(&OUTPUTS)), "step {k}");
    }
    // One refused value changes neither input, in the ordered list (block
    // copy) and in the reordered one (element-wise, the good value first).
    for (list, bad) in [
        ([vr::Y_S, vr::F_A], [f64::NAN, 1.0]),
        ([vr::Y_S, vr::F_A], [0.01, f64::INFINITY]),
        ([vr::F_A, vr::Y_S], [1.0, f64::NAN]),
        ([vr::F_A, vr::Y_S], [f64::NEG_INFINITY, 0.01]),
    ] {
        let inst = seed_instance("refusal", None);
        assert_eq!(inst.set_real(&[vr::Y_S, vr::F_A], &[0.03, 40.0]), OK);
        assert_eq!(inst.set_real(&list, &bad), ERROR, "{list:?} = {bad:?}");
        inst.log.assert_error(&["fmi2SetReal"]);
        assert_eq!(inst.real(&[vr::Y_S, vr::F_A]), [0.03, 40.0], "{list:?} = {bad:?} changed an input");
    }
}

#[test]
fn reset_then_rerun_is_bit_identical() {
    let inst = Instance::new("reset", false);
    let first = Runner::run(&inst, &SCENARIO_A);
    assert_eq!(inst.reset(), OK);
    let second = Runner::run(&inst, &SCENARIO_A);
    assert!(first == second, "rerun after fmi2Reset differs");

    // A run with other parameters (and the body fixed) in between: fmi2Reset
    // must restore every start value, as a fresh instance has them.
    assert_eq!(inst.reset(), OK);
    let _ = Runner::run(&inst, &SCENARIO_C);
    assert_eq!(inst.reset(), OK);
    assert_eq!(inst.enter_initialization_mode(), OK);
    assert_eq!(
        inst.real(&[vr::M_A, vr::M_R, vr::C_A, vr::D_A, vr::C_R, vr::D_R, vr::G]),
        [317.5, 45.4, 22000.0, 1500.0, 192000.0, 0.0, 9.81]
    );
    assert_eq!(inst.get_boolean(&[vr::BODY_FIXED]), (OK, vec![FALSE]));
    assert_eq!(inst.reset(), OK);
    let third = Runner::run(&inst, &SCENARIO_A);
    assert!(first == third, "run after fmi2Reset from another scenario differs");
    let fresh = Runner::run(&Instance::new("fresh", false), &SCENARIO_A);
    assert!(first == fresh, "a fresh instance differs");
}

// ---------------------------------------------------------------------------
// 8. NULL instance pointer
// ---------------------------------------------------------------------------

#[test]
fn null_instance_is_refused_everywhere() {
    let f = fmi();
    let c: Component = null_mut();
    let vrs = [vr::M_A];
    let mut r = [0.0_f64];
    let mut i = [0_i32];
    let mut b = [0_i32];
    let mut s: [*const c_char; 1] = [null()];
    let strs: [*const c_char; 1] = [c"x".as_ptr()];
    let order = [1_i32];
    let mut state: *mut std::ffi::c_void = null_mut();
    let mut size = 0_usize;
    let mut bytes = [0 as c_char; 16];
    let mut st: Status = -1;
    let cats = [c"logEvents".as_ptr()];
    // SAFETY: every pointer other than the instance is valid; the FMU must
    // refuse the NULL instance before touching anything.
    let results: Vec<(&str, Status)> = unsafe {
        vec![
            ("fmi2SetDebugLogging", (f.set_debug_logging)(c, TRUE, 1, cats.as_ptr())),
            ("fmi2SetupExperiment", (f.setup_experiment)(c, FALSE, 0.0, 0.0, TRUE, 1.0)),
            ("fmi2EnterInitializationMode", (f.enter_initialization_mode)(c)),
            ("fmi2ExitInitializationMode", (f.exit_initialization_mode)(c)),
            ("fmi2Terminate", (f.terminate)(c)),
            ("fmi2Reset", (f.reset)(c)),
            ("fmi2GetReal", (f.get_real)(c, vrs.as_ptr(), 1, r.as_mut_ptr())),
            ("fmi2GetInteger", (f.get_integer)(c, vrs.as_ptr(), 1, i.as_mut_ptr())),
            ("fmi2GetBoolean", (f.get_boolean)(c, vrs.as_ptr(), 1, b.as_mut_ptr())),
            ("fmi2GetString", (f.get_string)(c, vrs.as_ptr(), 1, s.as_mut_ptr())),
            ("fmi2SetReal", (f.set_real)(c, vrs.as_ptr(), 1, r.as_ptr())),
            ("fmi2SetInteger", (f.set_integer)(c, vrs.as_ptr(), 1, i.as_ptr())),
            ("fmi2SetBoolean", (f.set_boolean)(c, vrs.as_ptr(), 1, b.as_ptr())),
            ("fmi2SetString", (f.set_string)(c, vrs.as_ptr(), 1, strs.as_ptr())),
            ("fmi2GetFMUstate", (f.get_fmu_state)(c, &mut state)),
            ("fmi2SetFMUstate", (f.set_fmu_state)(c, state)),
            ("fmi2FreeFMUstate", (f.free_fmu_state)(c, &mut state)),
            ("fmi2SerializedFMUstateSize", (f.serialized_fmu_state_size)(c, state, &mut size)),
            ("fmi2SerializeFMUstate", (f.serialize_fmu_state)(c, state, bytes.as_mut_ptr(), bytes.len())),
            ("fmi2DeSerializeFMUstate", (f.deserialize_fmu_state)(c, bytes.as_ptr(), bytes.len(), &mut state)),
            (
                "fmi2GetDirectionalDerivative",
                (f.get_directional_derivative)(c, vrs.as_ptr(), 1, vrs.as_ptr(), 1, r.as_ptr(), r.as_mut_ptr()),
            ),
            (
                "fmi2SetRealInputDerivatives",
                (f.set_real_input_derivatives)(c, vrs.as_ptr(), 1, order.as_ptr(), r.as_ptr()),
            ),
            (
                "fmi2GetRealOutputDerivatives",
                (f.get_real_output_derivatives)(c, vrs.as_ptr(), 1, order.as_ptr(), r.as_mut_ptr()),
            ),
            ("fmi2DoStep", (f.do_step)(c, 0.0, 1e-3, TRUE)),
            ("fmi2CancelStep", (f.cancel_step)(c)),
            ("fmi2GetStatus", (f.get_status)(c, DO_STEP_STATUS, &mut st)),
            ("fmi2GetRealStatus", (f.get_real_status)(c, LAST_SUCCESSFUL_TIME, r.as_mut_ptr())),
            ("fmi2GetIntegerStatus", (f.get_integer_status)(c, DO_STEP_STATUS, i.as_mut_ptr())),
            ("fmi2GetBooleanStatus", (f.get_boolean_status)(c, TERMINATED, b.as_mut_ptr())),
            ("fmi2GetStringStatus", (f.get_string_status)(c, PENDING_STATUS, s.as_mut_ptr())),
        ]
    };
    // Every function of SYMBOLS taking an instance is covered.
    assert_eq!(results.len(), SYMBOLS.len() - 4);
    for (name, status) in results {
        assert_eq!(status, ERROR, "{name}(NULL, ...)");
    }
    assert_eq!(r[0].to_bits(), 0.0_f64.to_bits(), "nothing written");
    // SAFETY: fmi2FreeInstance(NULL) is a no-op per the standard.
    unsafe { (f.free_instance)(null_mut()) };
}

// ---------------------------------------------------------------------------
// 9. Array arguments and value references
// ---------------------------------------------------------------------------

#[test]
fn null_arrays_are_refused_when_n_is_positive() {
    let f = fmi();
    let vrs = [vr::Y_S];
    let reals = [0.0_f64];
    let ints = [0_i32];
    let strs = [c"x".as_ptr()];
    type Call = Box<dyn Fn(Component) -> Status>;
    // SAFETY (all closures): the non-NULL arrays hold one element; the FMU
    // must refuse the NULL one.
    let cases: Vec<(&str, Call)> = vec![
        ("fmi2GetReal vr", Box::new(move |c| unsafe { (f.get_real)(c, null(), 1, [0.0].as_mut_ptr()) })),
        ("fmi2GetReal value", Box::new(move |c| unsafe { (f.get_real)(c, vrs.as_ptr(), 1, null_mut()) })),
        ("fmi2SetReal vr", Box::new(move |c| unsafe { (f.set_real)(c, null(), 1, reals.as_ptr()) })),
        ("fmi2SetReal value", Box::new(move |c| unsafe { (f.set_real)(c, vrs.as_ptr(), 1, null()) })),
        ("fmi2GetInteger vr", Box::new(move |c| unsafe { (f.get_integer)(c, null(), 1, [0].as_mut_ptr()) })),
        ("fmi2SetInteger value", Box::new(move |c| unsafe { (f.set_integer)(c, vrs.as_ptr(), 1, null()) })),
        ("fmi2GetBoolean vr", Box::new(move |c| unsafe { (f.get_boolean)(c, null(), 1, [0].as_mut_ptr()) })),
        ("fmi2GetBoolean value", Box::new(move |c| unsafe { (f.get_boolean)(c, [8].as_ptr(), 1, null_mut()) })),
        ("fmi2SetBoolean value", Box::new(move |c| unsafe { (f.set_boolean)(c, [8].as_ptr(), 1, null()) })),
        ("fmi2SetBoolean vr", Box::new(move |c| unsafe { (f.set_boolean)(c, null(), 1, ints.as_ptr()) })),
        ("fmi2GetString value", Box::new(move |c| unsafe { (f.get_string)(c, vrs.as_ptr(), 1, null_mut()) })),
        ("fmi2SetString vr", Box::new(move |c| unsafe { (f.set_string)(c, null(), 1, strs.as_ptr()) })),
        ("fmi2SetString value", Box::new(move |c| unsafe { (f.set_string)(c, vrs.as_ptr(), 1, null()) })),
    ];
    for (what, call) in cases {
        let inst = running("null arrays");
        assert_eq!(call(inst.raw()), ERROR, "{what} NULL with n = 1");
        inst.log.assert_error(&["is NULL but n = 1"]);
    }

    // n = 0 with NULL arrays is a valid empty call.
    let inst = running("empty arrays");
    // SAFETY: n = 0, nothing is read or written.
    unsafe {
        let c = inst.raw();
        assert_eq!((f.get_real)(c, null(), 0, null_mut()), OK, "fmi2GetReal n = 0");
        assert_eq!((f.set_real)(c, null(), 0, null()), OK, "fmi2SetReal n = 0");
        assert_eq!((f.get_integer)(c, null(), 0, null_mut()), OK, "fmi2GetInteger n = 0");
        assert_eq!((f.set_integer)(c, null(), 0, null()), OK, "fmi2SetInteger n = 0");
        assert_eq!((f.get_boolean)(c, null(), 0, null_mut()), OK, "fmi2GetBoolean n = 0");
        assert_eq!((f.set_boolean)(c, null(), 0, null()), OK, "fmi2SetBoolean n = 0");
        assert_eq!((f.get_string)(c, null(), 0, null_mut()), OK, "fmi2GetString n = 0");
        assert_eq!((f.set_string)(c, null(), 0, null()), OK, "fmi2SetString n = 0");
    }
    // Still StepComplete.
    assert_eq!(inst.do_step(0.0, 1e-3), OK, "{:?}", inst.log.errors());
    assert!(inst.log.errors().is_empty());
}

#[test]
fn unknown_and_mistyped_value_references_are_refused() {
    let inst = running("vr");
    let (s, _) = inst.get_real(&[999]);
    assert_eq!(s, ERROR);
    inst.log.assert_error(&["999"]);

    let inst = running("vr");
    assert_eq!(inst.set_real(&[vr::Y_S, 999], &[0.01, 1.0]), ERROR);
    inst.log.assert_error(&["999"]);
    assert_eq!(inst.real(&[vr::Y_S]), [0.0], "the valid first value of the batch was applied");

    let inst = running("vr");
    let (s, _) = inst.get_real(&[vr::BODY_FIXED]);
    assert_eq!(s, ERROR, "getReal of the Boolean bodyFixed");
    inst.log.assert_error(&["bodyFixed", "Boolean", "Real"]);

    let inst = running("vr");
    let (s, _) = inst.get_boolean(&[vr::M_A]);
    assert_eq!(s, ERROR, "getBoolean of the Real m_A");
    inst.log.assert_error(&["m_A", "Real", "Boolean"]);

    let inst = running("vr");
    assert_eq!(inst.set_boolean(&[vr::M_A], &[true]), ERROR, "setBoolean of the Real m_A");
    inst.log.assert_error(&["m_A", "Real", "Boolean"]);

    let inst = running("vr");
    let mut v = [0_i32];
    // SAFETY: one-element arrays.
    let s = unsafe { (fmi().get_integer)(inst.raw(), [vr::M_A].as_ptr(), 1, v.as_mut_ptr()) };
    assert_eq!(s, ERROR, "getInteger of the Real m_A");
    inst.log.assert_error(&["m_A", "Real", "Integer"]);
}

// ---------------------------------------------------------------------------
// 10. fmi2DoStep arguments
// ---------------------------------------------------------------------------

#[test]
fn do_step_checks_its_arguments() {
    // currentCommunicationPoint must be the instance time.
    let inst = running("step args");
    assert_eq!(inst.do_step(0.5, 1e-3), ERROR);
    inst.log.assert_error(&["currentCommunicationPoint"]);

    let inst = running("step args");
    assert_eq!(inst.do_step(0.0, 0.01), OK);
    assert_eq!(inst.do_step(0.0, 0.01), ERROR, "repeating t = 0 after the instance moved to 0.01");
    inst.log.assert_error(&["currentCommunicationPoint"]);

    for h in [0.0, -1e-3, f64::NAN, f64::INFINITY, -0.0] {
        let inst = running("step args");
        assert_eq!(inst.set_real(&[vr::Y_S], &[0.02]), OK);
        let before = inst.real(&OUTPUTS);
        assert_eq!(inst.do_step(0.0, h), ERROR, "h = {h}");
        inst.log.assert_error(&["communicationStepSize"]);
        assert_eq!(bits(&inst.real(&OUTPUTS)), bits(&before), "refused h = {h} changed the outputs");
    }

    let inst = running("step args");
    assert_eq!(inst.do_step(f64::NAN, 1e-3), ERROR, "t = NaN");

    // The instance time starts at startTime.
    let inst = Instance::new("start time", true);
    initialize_at(&inst, 5.0, Some(6.0));
    assert_eq!(inst.do_step(0.0, 0.5), ERROR, "t = 0 with startTime = 5");
    inst.log.assert_error(&["currentCommunicationPoint"]);
    let inst = Instance::new("start time", true);
    initialize_at(&inst, 5.0, Some(6.0));
    assert_eq!(inst.do_step(5.0, 0.5), OK);
    assert_eq!(inst.do_step(5.5, 0.5), OK);
    assert_eq!(inst.get_real_status(LAST_SUCCESSFUL_TIME), (OK, 6.0));
    assert_eq!(inst.get_boolean_status(TERMINATED), (OK, FALSE), "stopTime reached, not passed");
    // From stopTime itself nothing is left to step: fmi2Discard, still at stopTime.
    assert_eq!(inst.do_step(6.0, 0.5), DISCARD, "past stopTime = 6");
    assert_stopped_at(&inst, 6.0);
    // The slave is done: fmi2Terminate is allowed, as for any finished run.
    assert_eq!(inst.terminate(), OK);

    // A step that would pass a defined stop time is carried out up to
    // stopTime and returns fmi2Discard.
    let stop = 0.25;
    let inst = seed_instance("stop time", Some(stop));
    assert_eq!(inst.do_step(0.0, 0.4), DISCARD);
    assert_stopped_at(&inst, stop);
    let y = inst.real(&OUTPUTS);
    // The state at stopTime is the closed-form response at stopTime ...
    let (k, y_ref, v_ref) = seed_closed_form(stop);
    assert_eq!((y[0], y[2]), (0.0, 0.0), "the fixed body moved");
    assert!((y[1] - y_ref).abs() <= 1e-12 * k, "y_R({stop}) = {} vs closed form {y_ref}", y[1]);
    assert!((y[3] - v_ref).abs() <= 2e-12, "v_R({stop}) = {} vs closed form {v_ref}", y[3]);
    // ... and exactly what an instance stepping precisely to stopTime has.
    let exact = seed_instance("exactly to stop time", Some(stop));
    assert_eq!(exact.do_step(0.0, stop), OK);
    assert_eq!(bits(&y), bits(&exact.real(&OUTPUTS)), "shortened step vs a step of stopTime - t");
    // No step after the discarded one.
    assert_eq!(inst.do_step(stop, 0.1), ERROR);
    inst.log.assert_error(&["fmi2DoStep", "StepFailed"]);
    assert_eq!(bits(&inst.real(&OUTPUTS)), bits(&y), "the refused step changed the outputs");

    // Landing on stopTime is OK; a step from there is a zero-length discard.
    let inst = Instance::new("stop time", true);
    initialize(&inst, Some(0.01));
    assert_eq!(inst.set_real(&[vr::Y_S], &[0.02]), OK);
    assert_eq!(inst.do_step(0.0, 0.005), OK);
    assert_eq!(inst.do_step(0.005, 0.005), OK);
    let before = inst.real(&OUTPUTS);
    assert!(before.iter().any(|v| *v != 0.0), "{before:?}");
    assert_eq!(inst.do_step(0.01, 1e-3), DISCARD);
    assert_stopped_at(&inst, 0.01);
    assert_eq!(bits(&inst.real(&OUTPUTS)), bits(&before), "a step of zero length changed the outputs");
    assert_eq!(inst.do_step(0.01, 1e-3), ERROR);
}

/// The seed configuration (wheel only) with y_S = 0.1 from t = 0, initialized
/// (state StepComplete at t = 0) with the given stop time.
#[track_caller]
fn seed_instance(name: &str, stop: Option<f64>) -> Instance {
    let inst = Instance::new(name, true);
    assert_eq!(inst.setup_experiment(0.0, stop), OK);
    assert_eq!(inst.set_boolean(&[vr::BODY_FIXED], &[true]), OK);
    assert_eq!(inst.set_real(&[vr::M_R, vr::C_A, vr::D_A, vr::C_R], &[SEED_M, SEED_C_A, SEED_D, SEED_C_R]), OK);
    assert_eq!(inst.enter_initialization_mode(), OK);
    assert_eq!(inst.set_real(&[vr::Y_S], &[SEED_STEP]), OK);
    assert_eq!(inst.exit_initialization_mode(), OK, "{:?}", inst.log.records());
    inst
}

/// After a step cut short at `stop` (fmi2Discard): the last successful time
/// is stopTime, fmi2Terminated is true, the discard was logged with its
/// reason, and nothing was an error.
#[track_caller]
fn assert_stopped_at(inst: &Instance, stop: f64) {
    let (s, last) = inst.get_real_status(LAST_SUCCESSFUL_TIME);
    assert_eq!((s, last.to_bits()), (OK, stop.to_bits()), "fmi2LastSuccessfulTime {last} vs stopTime {stop}");
    assert_eq!(inst.get_boolean_status(TERMINATED), (OK, TRUE), "fmi2Terminated after stopping at stopTime");
    let records = inst.log.records();
    assert!(
        records
            .iter()
            .any(|r| r.status == DISCARD && r.category == "logStatusDiscard" && r.message.contains("stopTime")),
        "no fmi2Discard naming stopTime was logged: {records:?}"
    );
    assert!(inst.log.errors().is_empty(), "{:?}", inst.log.errors());
}

// ---------------------------------------------------------------------------
// 11. Causality and variability
// ---------------------------------------------------------------------------

#[test]
fn fixed_parameters_and_outputs_cannot_be_set() {
    // bodyFixed (fixed) is settable up to initialization mode ...
    let inst = Instance::new("fixed", true);
    assert_eq!(inst.set_boolean(&[vr::BODY_FIXED], &[true]), OK);
    assert_eq!(inst.enter_initialization_mode(), OK);
    assert_eq!(inst.set_boolean(&[vr::BODY_FIXED], &[false]), OK);
    assert_eq!(inst.exit_initialization_mode(), OK);
    // ... but not after.
    assert_eq!(inst.set_boolean(&[vr::BODY_FIXED], &[true]), ERROR);
    inst.log.assert_error(&["bodyFixed", "fixed"]);
    assert_eq!(inst.get_boolean(&[vr::BODY_FIXED]), (OK, vec![FALSE]));

    // Tunable parameters still can be set between steps.
    let inst = running("tunable");
    assert_eq!(inst.set_real(&[vr::C_A], &[30000.0]), OK);
    assert_eq!(inst.real(&[vr::C_A]), [30000.0]);

    // Outputs never.
    let inst = running("output");
    assert_eq!(inst.set_real(&[vr::Y_A], &[0.1]), ERROR);
    inst.log.assert_error(&["y_A", "output"]);
    assert_eq!(inst.real(&[vr::Y_A]), [0.0]);

    let inst = Instance::new("output", true);
    assert_eq!(inst.set_real(&[vr::Y_A], &[0.1]), ERROR, "an output before initialization");
    inst.log.assert_error(&["y_A", "output"]);
}

// ---------------------------------------------------------------------------
// 12. Hostile instance names
// ---------------------------------------------------------------------------

#[test]
fn printf_and_huge_instance_names_are_passed_intact() {
    let huge = "%s%n".repeat(250_000);
    assert_eq!(huge.len(), 1_000_000);
    for name in ["%s%n%s%n", huge.as_str()] {
        let inst = Instance::new(name, true);
        // An error, logged with the name as given.
        assert_eq!(inst.do_step(0.0, 1e-3), ERROR);
        inst.log.assert_error(&["fmi2DoStep: not allowed in state Instantiated"]);
        let records = inst.log.records();
        assert!(records.iter().any(|r| r.message == "instantiated"), "{records:?}");
        assert!(records.len() >= 2);
        for r in &records {
            assert!(r.instance_name == name, "instance name changed ({} chars logged)", r.instance_name.len());
            assert_eq!(r.format, "%s", "the message must be passed as the argument of a \"%s\" format");
        }
        // The instance still works.
        assert_eq!(inst.reset(), OK);
        initialize(&inst, None);
        assert_eq!(inst.do_step(0.0, 1e-3), OK);
    }
}

// ---------------------------------------------------------------------------
// 13. Capabilities and status functions
// ---------------------------------------------------------------------------

#[test]
fn unsupported_and_wrong_kind_calls_are_errors() {
    // Directional, input and output derivatives are provided now (see
    // tests/complete_fmi.rs); what remains unsupported is fmi2CancelStep:
    // steps are synchronous, so there is never one to cancel.
    let inst = running("cancel");
    assert_eq!(inst.do_step(0.0, 1e-3), OK);
    assert_eq!(inst.cancel_step(), ERROR);
    inst.log.assert_error(&["fmi2CancelStep"]);

    let f = fmi();
    let vrs = [vr::Y_S];
    let outs = [vr::Y_A];
    let order = [1_i32];
    type Call = Box<dyn Fn(Component) -> Status>;
    // SAFETY (all closures): every pointer is valid for what it describes.
    let cs_only: Vec<(&str, Call)> = vec![
        ("fmi2DoStep", Box::new(move |c| unsafe { (f.do_step)(c, 0.0, 1e-3, TRUE) })),
        ("fmi2CancelStep", Box::new(move |c| unsafe { (f.cancel_step)(c) })),
        (
            "fmi2SetRealInputDerivatives",
            Box::new(move |c| unsafe {
                (f.set_real_input_derivatives)(c, vrs.as_ptr(), 1, order.as_ptr(), [0.1].as_ptr())
            }),
        ),
        (
            "fmi2GetRealOutputDerivatives",
            Box::new(move |c| unsafe {
                (f.get_real_output_derivatives)(c, outs.as_ptr(), 1, order.as_ptr(), [0.0].as_mut_ptr())
            }),
        ),
        ("fmi2GetStatus", Box::new(move |c| unsafe { (f.get_status)(c, DO_STEP_STATUS, &mut -1) })),
        ("fmi2GetRealStatus", Box::new(move |c| unsafe { (f.get_real_status)(c, LAST_SUCCESSFUL_TIME, &mut 0.0) })),
        ("fmi2GetIntegerStatus", Box::new(move |c| unsafe { (f.get_integer_status)(c, DO_STEP_STATUS, &mut 0) })),
        ("fmi2GetBooleanStatus", Box::new(move |c| unsafe { (f.get_boolean_status)(c, TERMINATED, &mut 0) })),
        ("fmi2GetStringStatus", Box::new(move |c| unsafe { (f.get_string_status)(c, PENDING_STATUS, &mut null()) })),
    ];
    for (name, call) in &cs_only {
        let inst = Instance::new_me("CS-only on ME", true);
        initialize(&inst, None); // EventMode
        inst.log.clear();
        assert_eq!(call(inst.raw()), ERROR, "{name} on a Model Exchange instance");
        inst.log.assert_error(&[name, "only for", "Co-Simulation"]);
    }

    // SAFETY (all closures): every pointer is valid for what it describes.
    let me_only: Vec<(&str, Call)> = vec![
        ("fmi2EnterEventMode", Box::new(move |c| unsafe { (f.enter_event_mode)(c) })),
        ("fmi2NewDiscreteStates", Box::new(move |c| unsafe { (f.new_discrete_states)(c, &mut EventInfo::default()) })),
        ("fmi2EnterContinuousTimeMode", Box::new(move |c| unsafe { (f.enter_continuous_time_mode)(c) })),
        (
            "fmi2CompletedIntegratorStep",
            Box::new(move |c| unsafe { (f.completed_integrator_step)(c, TRUE, &mut 0, &mut 0) }),
        ),
        ("fmi2SetTime", Box::new(move |c| unsafe { (f.set_time)(c, 0.0) })),
        ("fmi2SetContinuousStates", Box::new(move |c| unsafe { (f.set_continuous_states)(c, [0.0; 4].as_ptr(), 4) })),
        (
            "fmi2GetContinuousStates",
            Box::new(move |c| unsafe { (f.get_continuous_states)(c, [0.0; 4].as_mut_ptr(), 4) }),
        ),
        ("fmi2GetDerivatives", Box::new(move |c| unsafe { (f.get_derivatives)(c, [0.0; 4].as_mut_ptr(), 4) })),
        ("fmi2GetEventIndicators", Box::new(move |c| unsafe { (f.get_event_indicators)(c, null_mut(), 0) })),
        (
            "fmi2GetNominalsOfContinuousStates",
            Box::new(move |c| unsafe { (f.get_nominals_of_continuous_states)(c, [0.0; 4].as_mut_ptr(), 4) }),
        ),
    ];
    assert_eq!(me_only.len(), ME_SYMBOLS.len(), "every Model Exchange function");
    for (name, call) in &me_only {
        let inst = running("ME-only on CS");
        inst.log.clear();
        assert_eq!(call(inst.raw()), ERROR, "{name} on a Co-Simulation instance");
        inst.log.assert_error(&[name, "only for", "Model Exchange"]);
    }
}

#[test]
fn status_functions() {
    let inst = running("status");
    let mut t = 0.0;
    for h in [1e-3, 2.5e-3, 1e-3, 0.1] {
        assert_eq!(inst.do_step(t, h), OK);
        t += h;
    }
    let (s, last) = inst.get_real_status(LAST_SUCCESSFUL_TIME);
    assert_eq!(s, OK);
    assert_eq!(last.to_bits(), t.to_bits(), "fmi2LastSuccessfulTime {last} vs {t}");
    assert!((last - 0.1045).abs() < 1e-15);
    let (s, terminated) = inst.get_boolean_status(TERMINATED);
    assert_eq!((s, terminated), (OK, FALSE));
    assert!(inst.log.errors().is_empty(), "{:?}", inst.log.errors());

    // No asynchronous step is ever pending: fmi2CancelStep is an error.
    assert_eq!(inst.cancel_step(), ERROR);
    inst.log.assert_error(&["fmi2CancelStep"]);
}

// ---------------------------------------------------------------------------
// 14. fmi2SetDebugLogging
// ---------------------------------------------------------------------------

fn events(log: &Collector) -> Vec<String> {
    log.records().into_iter().filter(|r| r.category == "logEvents").map(|r| r.message).collect()
}

#[test]
fn debug_logging_switches_log_events() {
    // loggingOn = false: no lifecycle events ...
    let inst = Instance::new("quiet", false);
    initialize(&inst, None);
    assert_eq!(inst.do_step(0.0, 1e-3), OK);
    assert!(events(&inst.log).is_empty(), "{:?}", events(&inst.log));
    assert!(inst.log.records().is_empty(), "{:?}", inst.log.records());

    // ... until logEvents is switched on: a new step size is announced.
    assert_eq!(inst.set_debug_logging(true, &["logEvents"]), OK);
    assert_eq!(inst.do_step(1e-3, 2e-3), OK);
    let ev = events(&inst.log);
    assert!(ev.iter().any(|m| m.contains("new step size") && m.contains("0.002")), "{ev:?}");
    for r in inst.log.records() {
        assert_eq!((r.status, r.category.as_str(), r.format.as_str()), (OK, "logEvents", "%s"));
        assert_eq!(r.instance_name, "quiet");
    }

    // Off again: nothing more.
    inst.log.clear();
    assert_eq!(inst.set_debug_logging(false, &["logEvents"]), OK);
    assert_eq!(inst.do_step(3e-3, 3e-3), OK);
    assert!(inst.log.records().is_empty(), "{:?}", inst.log.records());

    // Errors reach the master even with loggingOn = false.
    let inst = Instance::new("quiet errors", false);
    assert!(inst.log.records().is_empty(), "{:?}", inst.log.records());
    assert_eq!(inst.do_step(0.0, 1e-3), ERROR);
    inst.log.assert_error(&["fmi2DoStep: not allowed in state Instantiated"]);

    // loggingOn = true: "instantiated" and the first step size are events.
    let inst = Instance::new("loud", true);
    initialize(&inst, None);
    assert_eq!(inst.do_step(0.0, 1e-3), OK);
    let ev = events(&inst.log);
    assert!(ev.iter().any(|m| m == "instantiated"), "{ev:?}");
    assert!(ev.iter().any(|m| m.contains("new step size")), "{ev:?}");

    // An undeclared category is an error naming it.
    let inst = running("unknown category");
    assert_eq!(inst.set_debug_logging(true, &["logNoSuchCategory"]), ERROR);
    inst.log.assert_error(&["logNoSuchCategory"]);
}

// ---------------------------------------------------------------------------
// 15. Version and platform
// ---------------------------------------------------------------------------

#[test]
fn version_and_types_platform() {
    let f = fmi();
    // SAFETY: both return static C strings.
    let (version, platform) = unsafe { (CStr::from_ptr((f.get_version)()), CStr::from_ptr((f.get_types_platform)())) };
    assert_eq!(version.to_str(), Ok("2.0"));
    assert_eq!(platform.to_str(), Ok("default"));
    assert_eq!(SYMBOLS.len(), 34, "all FMI 2.0 common and Co-Simulation functions resolved");
}
