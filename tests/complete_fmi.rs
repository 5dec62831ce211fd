//! The rest of FMI 2.0 through the C ABI: directional derivatives (the exact
//! A, B, C, D), Co-Simulation input derivatives (first-order hold) and output
//! derivatives, Model Exchange driven by an integrator of this test, and the
//! asynchronous-step status functions.
//!
//! Every reference is built here from the equations of motion
//!   m_A ÿ_A = −c_A (y_A − y_R) − d_A (v_A − v_R) + F_A
//!   m_R ÿ_R =  c_A (y_A − y_R) + d_A (v_A − v_R) − F_A − c_R (y_R − y_S) − d_R (v_R − ẏ_S)
//! or from closed-form solutions of the seed's wheel-only model, never from
//! the FMU's own matrices. State order [y_A, v_A, y_R, v_R], input order [y_S, F_A].
//!
//! Only on targets where the non-variadic capturing logger receives the
//! variadic argument correctly (see `common::LoggerFn`).
#![cfg(any(
    all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")),
    all(target_os = "windows", target_arch = "x86_64")
))]

mod common;

use common::vr::{self, OUTPUTS};
use common::*;
use std::ffi::c_int;
use std::ptr::{null, null_mut};

// ---------------------------------------------------------------------------
// The model, written out from the equations
// ---------------------------------------------------------------------------

/// der(y_A), der(v_A), der(y_R), der(v_R).
const DERIVATIVES: [Vr; 4] = [30, 31, 32, 33];
/// The continuous states [y_A, v_A, y_R, v_R] (value references 20, 22, 21, 23).
const STATES: [Vr; 4] = [vr::Y_A, vr::V_A, vr::Y_R, vr::V_R];
/// The inputs [y_S, F_A].
const INPUTS: [Vr; 2] = [vr::Y_S, vr::F_A];
/// All knowns: the inputs, then the states.
const KNOWNS: [Vr; 6] = [vr::Y_S, vr::F_A, vr::Y_A, vr::V_A, vr::Y_R, vr::V_R];
/// All unknowns: the 9 outputs, then the 4 state derivatives.
const UNKNOWNS: [Vr; 13] = [20, 21, 22, 23, 24, 25, 26, 27, 28, 30, 31, 32, 33];
/// The Real parameters this file sets.
const PARAMS: [Vr; 6] = [vr::M_A, vr::M_R, vr::C_A, vr::D_A, vr::C_R, vr::D_R];

/// Model parameters (g only sets the static load and enters no equation here).
#[derive(Clone, Copy, Debug)]
struct Params {
    m_a: f64,
    m_r: f64,
    c_a: f64,
    d_a: f64,
    c_r: f64,
    d_r: f64,
    body_fixed: bool,
}

/// The start values of modelDescription.xml.
const DEFAULT: Params =
    Params { m_a: 317.5, m_r: 45.4, c_a: 22000.0, d_a: 1500.0, c_r: 192000.0, d_r: 0.0, body_fixed: false };
/// The seed report's wheel-only model: m = 80, d = 1500, c_A = 4000, c_R = 36000.
const SEED: Params =
    Params { m_r: 80.0, c_a: 4000.0, d_a: 1500.0, c_r: 36000.0, d_r: 0.0, body_fixed: true, ..DEFAULT };
/// Default parameters with a tyre damper and a heavier body.
const MODIFIED: Params = Params { d_r: 40.0, m_a: 400.0, ..DEFAULT };

impl Params {
    fn values(&self) -> [f64; 6] {
        [self.m_a, self.m_r, self.c_a, self.d_a, self.c_r, self.d_r]
    }

    /// Set everything (bodyFixed is fixed: Instantiated or InitializationMode only).
    #[track_caller]
    fn apply(&self, inst: &Instance) {
        assert_eq!(inst.set_boolean(&[vr::BODY_FIXED], &[self.body_fixed]), OK, "{:?}", inst.log.errors());
        assert_eq!(inst.set_real(&PARAMS, &self.values()), OK, "{:?}", inst.log.errors());
    }

    /// The instance has exactly these parameters.
    #[track_caller]
    fn assert_in(&self, inst: &Instance) {
        assert_eq!(inst.real(&PARAMS), self.values());
        assert_eq!(inst.get_boolean(&[vr::BODY_FIXED]), (OK, vec![Boolean::from(self.body_fixed)]));
    }

    /// ẋ from the equations of motion (inputs u = [y_S, F_A], slopes du).
    /// With the body held still, y_A = v_A = 0 for the wheel and the body
    /// rows vanish: m_R ÿ_R = −d_A v_R − c_A y_R − c_R (y_R − y_S) − F_A − d_R (v_R − ẏ_S).
    fn rhs(&self, x: [f64; 4], u: [f64; 2], du: [f64; 2]) -> [f64; 4] {
        let [mut y_a, mut v_a, y_r, v_r] = x;
        let [y_s, f_a] = u;
        if self.body_fixed {
            (y_a, v_a) = (0.0, 0.0);
        }
        let suspension = self.c_a * (y_a - y_r) + self.d_a * (v_a - v_r);
        let tyre = -self.c_r * (y_r - y_s) - self.d_r * (v_r - du[0]);
        let acc_a = (-suspension + f_a) / self.m_a;
        let acc_r = (suspension - f_a + tyre) / self.m_r;
        if self.body_fixed { [0.0, 0.0, v_r, acc_r] } else { [v_a, acc_a, v_r, acc_r] }
    }

    /// The 9 outputs (value references 20..=28) from the definitions.
    fn outputs(&self, x: [f64; 4], u: [f64; 2], du: [f64; 2]) -> [f64; 9] {
        let [y_a, v_a, y_r, v_r] = x;
        let y_s = u[0];
        let dx = self.rhs(x, u, du);
        let tire_force = -self.c_r * (y_r - y_s) - self.d_r * (v_r - du[0]);
        [y_a, y_r, v_a, v_r, dx[1], dx[3], y_a - y_r, y_r - y_s, tire_force]
    }

    /// A, B, C, D, E, F (ẋ = Ax + Bu + E u̇, y = Cx + Du + F u̇) read off the
    /// equations column by column: the model is linear and every equation
    /// is zero at zero, so column j is the equation evaluated at e_j.
    fn linear(&self) -> Linear {
        let e4 = |j: usize| std::array::from_fn::<f64, 4, _>(|i| f64::from(u8::from(i == j)));
        let e2 = |j: usize| std::array::from_fn::<f64, 2, _>(|i| f64::from(u8::from(i == j)));
        let z4 = [0.0; 4];
        let z2 = [0.0; 2];
        let mut l = Linear::default();
        for j in 0..4 {
            let (dx, y) = (self.rhs(e4(j), z2, z2), self.outputs(e4(j), z2, z2));
            (0..4).for_each(|i| l.a[i][j] = dx[i]);
            (0..9).for_each(|i| l.c[i][j] = y[i]);
        }
        for j in 0..2 {
            let (dx, y) = (self.rhs(z4, e2(j), z2), self.outputs(z4, e2(j), z2));
            (0..4).for_each(|i| l.b[i][j] = dx[i]);
            (0..9).for_each(|i| l.d[i][j] = y[i]);
            let (dx, y) = (self.rhs(z4, z2, e2(j)), self.outputs(z4, z2, e2(j)));
            (0..4).for_each(|i| l.e[i][j] = dx[i]);
            (0..9).for_each(|i| l.f[i][j] = y[i]);
        }
        l
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct Linear {
    a: [[f64; 4]; 4],
    b: [[f64; 2]; 4],
    c: [[f64; 4]; 9],
    d: [[f64; 2]; 9],
    e: [[f64; 2]; 4],
    f: [[f64; 2]; 9],
}

impl Linear {
    /// The Jacobian of UNKNOWNS with respect to KNOWNS: [[D, C], [B, A]].
    fn jacobian(&self) -> [[f64; 6]; 13] {
        let mut j = [[0.0; 6]; 13];
        for (i, row) in j.iter_mut().enumerate() {
            let (inputs, states): (&[f64], &[f64]) =
                if i < 9 { (&self.d[i], &self.c[i]) } else { (&self.b[i - 9], &self.a[i - 9]) };
            row[..2].copy_from_slice(inputs);
            row[2..].copy_from_slice(states);
        }
        j
    }
}

/// M·v, and |M|·|v| (the scale against which rounding is judged).
fn mat_vec<const R: usize, const C: usize>(m: &[[f64; C]; R], v: &[f64; C]) -> ([f64; R], [f64; R]) {
    let mut out = [0.0; R];
    let mut scale = [0.0; R];
    for i in 0..R {
        for k in 0..C {
            out[i] += m[i][k] * v[k];
            scale[i] += (m[i][k] * v[k]).abs();
        }
    }
    (out, scale)
}

fn add<const N: usize>(a: [f64; N], b: [f64; N]) -> [f64; N] {
    std::array::from_fn(|i| a[i] + b[i])
}

/// Equal, or within 1e-15 relative (a few ulps); a reference zero must be exact.
#[track_caller]
fn assert_entry(got: f64, want: f64, what: &str) {
    assert!((got - want).abs() <= 1e-15 * want.abs(), "{what}: FMU {got:e} vs equations {want:e}");
}

/// A refused call: value references, a second array, values, and the words
/// its logged reason must contain.
type Case<T> = (&'static [Vr], &'static [T], &'static [f64], &'static [&'static str]);

// ---------------------------------------------------------------------------
// Closed forms for the seed's wheel-only model m ÿ + d ẏ + c y = c_R y_S
// ---------------------------------------------------------------------------

/// (m, d, c = c_A + c_R, c_R, σ = d/2m, ω0² = c/m, ωd).
fn seed_constants() -> (f64, f64, f64, f64, f64, f64, f64) {
    let (m, d, c_r) = (SEED.m_r, SEED.d_a + SEED.d_r, SEED.c_r);
    let c = SEED.c_a + c_r;
    let sigma = d / (2.0 * m);
    let w0_sq = c / m;
    (m, d, c, c_r, sigma, w0_sq, (w0_sq - sigma * sigma).sqrt())
}

/// Response to a road step y_S = h_s at t = 0 from rest: (y, ẏ).
fn step_response(h_s: f64, t: f64) -> (f64, f64) {
    let (_, _, c, c_r, sigma, w0_sq, wd) = seed_constants();
    let k = c_r * h_s / c;
    let e = (-sigma * t).exp();
    let (s, co) = (wd * t).sin_cos();
    (k * (1.0 - e * (co + sigma / wd * s)), k * w0_sq / wd * e * s)
}

/// Response to a road ramp y_S = k·t from rest: y = K(t − τ) + e^{−σt}(A cos ωd t
/// + B sin ωd t), K = c_R k / c, τ = d/c, A = Kτ, B = K(στ − 1)/ωd; returns (y, ẏ).
fn ramp_response(k: f64, t: f64) -> (f64, f64) {
    let (_, d, c, c_r, sigma, _, wd) = seed_constants();
    let kk = c_r * k / c;
    let tau = d / c;
    let (a, b) = (kk * tau, kk * (sigma * tau - 1.0) / wd);
    let e = (-sigma * t).exp();
    let (s, co) = (wd * t).sin_cos();
    let y = kk * (t - tau) + e * (a * co + b * s);
    let v = kk + e * ((-sigma * a + wd * b) * co + (-sigma * b - wd * a) * s);
    (y, v)
}

/// One exact step of length h with y_S held at u (zero-order hold), for the
/// wheel state [y, ẏ]: x⁺ = x_ss + Φ (x − x_ss) with x_ss = [c_R u / c, 0] and
/// Φ = e^{Ah} = e^{−σh} (cos ωd h · I + sin ωd h / ωd · (A + σI)).
fn zoh_step(x: [f64; 2], u: f64, h: f64) -> [f64; 2] {
    let (_, _, c, c_r, sigma, w0_sq, wd) = seed_constants();
    let e = (-sigma * h).exp();
    let (s, co) = (wd * h).sin_cos();
    let phi = [[e * (co + sigma * s / wd), e * s / wd], [-e * w0_sq * s / wd, e * (co - sigma * s / wd)]];
    let dy = x[0] - c_r * u / c;
    [c_r * u / c + phi[0][0] * dy + phi[0][1] * x[1], phi[1][0] * dy + phi[1][1] * x[1]]
}

// ---------------------------------------------------------------------------
// Instances
// ---------------------------------------------------------------------------

/// `inst` with `p`, initialized at t = 0 (parameters go between setup and
/// initialization mode, so common::initialize_at does not fit).
#[track_caller]
fn initialized_with(inst: Instance, p: &Params, stop: Option<f64>) -> Instance {
    assert_eq!(inst.setup_experiment(0.0, stop), OK);
    p.apply(&inst);
    assert_eq!(inst.enter_initialization_mode(), OK);
    assert_eq!(inst.exit_initialization_mode(), OK, "{:?}", inst.log.errors());
    p.assert_in(&inst);
    inst
}

/// A Co-Simulation instance with `p`, initialized at t = 0 (StepComplete).
#[track_caller]
fn cs_with(name: &str, p: &Params, stop: Option<f64>) -> Instance {
    initialized_with(Instance::new(name, true), p, stop)
}

/// A Model Exchange instance with `p`, initialized at t = 0 (EventMode).
#[track_caller]
fn me_with(name: &str, p: &Params) -> Instance {
    initialized_with(Instance::new_me(name, true), p, None)
}

/// A Model Exchange instance with `p` in ContinuousTimeMode.
#[track_caller]
fn me_continuous(name: &str, p: &Params) -> Instance {
    let inst = me_with(name, p);
    let (s, info) = inst.new_discrete_states();
    assert_eq!(s, OK, "{:?}", inst.log.errors());
    assert_eq!(info.new_discrete_states_needed, FALSE);
    assert_eq!(inst.enter_continuous_time_mode(), OK, "{:?}", inst.log.errors());
    inst
}

/// numberOfEventIndicators of modelDescription.xml, read at test time.
fn number_of_event_indicators() -> usize {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/modelDescription.xml");
    let xml = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let key = "numberOfEventIndicators=\"";
    let Some(start) = xml.find(key).map(|i| i + key.len()) else { return 0 };
    let len = xml[start..].find('"').expect("attribute is closed");
    xml[start..start + len].parse().expect("numberOfEventIndicators is a number")
}

// ---------------------------------------------------------------------------
// 1. Directional derivatives
// ---------------------------------------------------------------------------

/// The 13×6 Jacobian as the FMU gives it, one seed e_j per column.
#[track_caller]
fn jacobian_of(inst: &Instance, unknown: &[Vr], known: &[Vr]) -> Vec<Vec<f64>> {
    let mut cols = Vec::new();
    for j in 0..known.len() {
        let seed: Vec<f64> = (0..known.len()).map(|k| f64::from(u8::from(k == j))).collect();
        let (s, col) = inst.get_directional_derivative(unknown, known, &seed);
        assert_eq!(s, OK, "column {j}: {:?}", inst.log.errors());
        cols.push(col);
    }
    // Transpose to rows.
    (0..unknown.len()).map(|i| cols.iter().map(|c| c[i]).collect()).collect()
}

/// Every entry of the FMU's [[C, D], [A, B]] equals the equations'.
#[track_caller]
fn assert_jacobian(inst: &Instance, p: &Params, what: &str) {
    let got = jacobian_of(inst, &UNKNOWNS, &KNOWNS);
    let want = p.linear().jacobian();
    for (i, u) in UNKNOWNS.iter().enumerate() {
        for (j, k) in KNOWNS.iter().enumerate() {
            assert_entry(got[i][j], want[i][j], &format!("{what}: d(vr {u})/d(vr {k})"));
        }
    }
}

#[test]
fn directional_derivatives_rebuild_a_b_c_d() {
    for (p, what) in [(DEFAULT, "default"), (MODIFIED, "d_R = 40, m_A = 400"), (SEED, "seed")] {
        let inst = me_with("jacobian", &p);
        assert_jacobian(&inst, &p, what);
        // The same in continuous-time mode, at another state and input:
        // the model is linear, so nothing changes.
        let (s, _) = inst.new_discrete_states();
        assert_eq!(s, OK);
        assert_eq!(inst.enter_continuous_time_mode(), OK);
        assert_eq!(inst.set_continuous_states(&[0.01, -0.3, 0.002, 0.4]), OK);
        assert_eq!(inst.set_real(&INPUTS, &[0.03, 120.0]), OK);
        assert_jacobian(&inst, &p, &format!("{what}, continuous-time mode"));
        assert!(inst.log.errors().is_empty(), "{:?}", inst.log.errors());
    }

    // Tunable parameters changed in event mode: the matrices follow.
    let inst = me_with("jacobian retuned", &DEFAULT);
    let retuned = Params { c_r: 150000.0, d_a: 900.0, d_r: 12.5, ..DEFAULT };
    assert_eq!(inst.set_real(&PARAMS, &retuned.values()), OK, "{:?}", inst.log.errors());
    assert_jacobian(&inst, &retuned, "retuned in event mode");
}

#[test]
fn seed_wheel_block_has_the_closed_form_eigenvalues() {
    let inst = me_with("eigenvalues", &SEED);
    let j = jacobian_of(&inst, &DERIVATIVES[2..], &[vr::Y_R, vr::V_R]);
    // [[0, 1], [−c/m, −d/m]]: λ = T/2 ± i·sqrt(Δ − T²/4).
    let (trace, det) = (j[0][0] + j[1][1], j[0][0] * j[1][1] - j[0][1] * j[1][0]);
    let (re, im) = (trace / 2.0, (det - trace * trace / 4.0).sqrt());
    assert_eq!(re, -9.375, "real part −d/(2m)");
    let (_, _, _, _, _, _, wd) = seed_constants();
    assert!((im - wd).abs() <= 1e-13 * wd, "imaginary part {im} vs ωd = {wd}");
    assert!((im - 20.3005).abs() < 5e-5, "imaginary part {im}");
    // The body is held: its rows and columns are zero.
    let body = jacobian_of(&inst, &DERIVATIVES, &[vr::Y_A, vr::V_A]);
    assert!(body.iter().flatten().all(|v| *v == 0.0), "{body:?}");
}

#[test]
fn a_combined_seed_is_the_jacobian_times_the_seed() {
    for p in [DEFAULT, MODIFIED, SEED] {
        let inst = me_with("combination", &p);
        let dv = [0.3, -1.7, 0.01, 2.5, -0.4, 0.9];
        let (s, got) = inst.get_directional_derivative(&UNKNOWNS, &KNOWNS, &dv);
        assert_eq!(s, OK, "{:?}", inst.log.errors());
        let (want, scale) = mat_vec(&p.linear().jacobian(), &dv);
        for i in 0..13 {
            assert!((got[i] - want[i]).abs() <= 1e-14 * scale[i], "vr {}: {} vs {}", UNKNOWNS[i], got[i], want[i]);
        }

        // A subset of knowns in another order, and some unknowns.
        let known = [vr::V_R, vr::Y_S, vr::Y_A, vr::F_A];
        let dv = [2.0, -1.0, 0.5, 30.0];
        let unknown = [33, 25, 28, 20, 31];
        let (s, got) = inst.get_directional_derivative(&unknown, &known, &dv);
        assert_eq!(s, OK, "{:?}", inst.log.errors());
        let jac = p.linear().jacobian();
        for (i, u) in unknown.iter().enumerate() {
            let row = UNKNOWNS.iter().position(|x| x == u).unwrap();
            let (mut want, mut scale) = (0.0, 0.0);
            for (k, v) in known.iter().zip(dv) {
                let col = KNOWNS.iter().position(|x| x == k).unwrap();
                want += jac[row][col] * v;
                scale += (jac[row][col] * v).abs();
            }
            assert!((got[i] - want).abs() <= 1e-14 * scale, "vr {u}: {} vs {want}", got[i]);
        }
    }
}

#[test]
fn directional_derivative_refuses_what_is_not_a_known_or_unknown() {
    // (unknowns, knowns, seed, words of the logged reason)
    let cases: [Case<Vr>; 7] = [
        (&[vr::Y_R], &[vr::M_A], &[1.0], &["m_A", "not a known"]),
        (&[vr::Y_S], &[vr::Y_R], &[1.0], &["y_S", "not an unknown"]),
        (&[vr::M_R], &[vr::Y_R], &[1.0], &["m_R", "not an unknown"]),
        (&[vr::Y_R], &[32], &[1.0], &["der(y_R)", "not a known"]),
        (&[vr::Y_R], &[24], &[1.0], &["a_A", "not a known"]),
        (&[vr::Y_R], &[999], &[1.0], &["999"]),
        (&[vr::Y_R], &[vr::Y_S], &[f64::NAN], &["dvKnown"]),
    ];
    for (unknown, known, dv, words) in cases {
        let inst = me_with("bad directional derivative", &DEFAULT);
        let before = inst.real(&OUTPUTS);
        let (s, _) = inst.get_directional_derivative(unknown, known, dv);
        assert_eq!(s, ERROR, "unknown {unknown:?}, known {known:?}, dv {dv:?}");
        inst.log.assert_error(&["fmi2GetDirectionalDerivative"]);
        inst.log.assert_error(words);
        assert_eq!(bits(&inst.real(&OUTPUTS)), bits(&before));
    }

    // Not before initialization.
    let inst = Instance::new_me("too early", true);
    let (s, _) = inst.get_directional_derivative(&[vr::Y_R], &[vr::Y_S], &[1.0]);
    assert_eq!(s, ERROR);
    inst.log.assert_error(&["fmi2GetDirectionalDerivative", "Instantiated"]);
}

#[test]
fn co_simulation_outputs_with_respect_to_inputs_give_d() {
    for p in [DEFAULT, MODIFIED, SEED] {
        let inst = cs_with("D", &p, None);
        let d = p.linear().d;
        let mut t = 0.0;
        for round in 0..3 {
            let got = jacobian_of(&inst, &OUTPUTS, &INPUTS);
            for i in 0..9 {
                for j in 0..2 {
                    assert_entry(
                        got[i][j],
                        d[i][j],
                        &format!("round {round}: d(vr {})/d(vr {})", OUTPUTS[i], INPUTS[j]),
                    );
                }
            }
            let (s, got) = inst.get_directional_derivative(&OUTPUTS, &INPUTS, &[0.25, -40.0]);
            assert_eq!(s, OK);
            let (want, scale) = mat_vec(&d, &[0.25, -40.0]);
            for i in 0..9 {
                assert!((got[i] - want[i]).abs() <= 1e-14 * scale[i], "vr {}: {} vs {}", OUTPUTS[i], got[i], want[i]);
            }
            // D does not depend on the state: step on with inputs.
            assert_eq!(inst.set_real(&INPUTS, &[0.02, 300.0]), OK);
            assert_eq!(inst.do_step(t, 0.01), OK);
            t += 0.01;
        }
        assert!(inst.log.errors().is_empty(), "{:?}", inst.log.errors());
    }
}

// ---------------------------------------------------------------------------
// 2. Input derivatives (first-order hold)
// ---------------------------------------------------------------------------

const RAMP_K: f64 = 0.5;
const RAMP_H: f64 = 0.1;
const RAMP_STEPS: usize = 30;

/// The seed instance in Co-Simulation at rest, y_S = 0.
fn seed_cs(name: &str) -> Instance {
    cs_with(name, &SEED, None)
}

/// (t, y_R, v_R) at every communication point after the first.
type Trace = Vec<(f64, f64, f64)>;

/// Drive `inst` through the ramp: before every step `set` is called with
/// (step index, t); returns the trace.
fn ramp_run(inst: &Instance, mut set: impl FnMut(usize, f64)) -> Trace {
    let mut t = 0.0;
    let mut trace = Vec::new();
    for n in 0..RAMP_STEPS {
        set(n, t);
        assert_eq!(inst.do_step(t, RAMP_H), OK, "step {n}: {:?}", inst.log.errors());
        t += RAMP_H;
        let y = inst.real(&[vr::Y_R, vr::V_R]);
        trace.push((t, y[0], y[1]));
    }
    assert!(inst.log.errors().is_empty(), "{:?}", inst.log.errors());
    trace
}

#[track_caller]
fn assert_follows_ramp(trace: &Trace, what: &str) -> f64 {
    let mut worst = 0.0_f64;
    for &(t, y, v) in trace {
        let (y_ref, v_ref) = ramp_response(RAMP_K, t);
        assert!((y - y_ref).abs() <= 1e-10, "{what}: y_R({t}) = {y} vs ramp closed form {y_ref}");
        assert!((v - v_ref).abs() <= 1e-10, "{what}: v_R({t}) = {v} vs ramp closed form {v_ref}");
        worst = worst.max((y - y_ref).abs());
    }
    worst
}

#[test]
fn first_order_hold_gives_the_exact_ramp_response() {
    // The master sets y_S = k·t_n and the slope k at every communication point.
    let inst = seed_cs("ramp");
    let trace = ramp_run(&inst, |_, t| {
        assert_eq!(inst.set_real(&[vr::Y_S], &[RAMP_K * t]), OK);
        assert_eq!(inst.set_real_input_derivatives(&[vr::Y_S], &[1], &[RAMP_K]), OK, "{:?}", inst.log.errors());
    });
    let worst = assert_follows_ramp(&trace, "slope every step");
    eprintln!("first-order hold: max |y_R − ramp closed form| = {worst:e}");

    // The slope set once at t = 0 and never again: the FMU extrapolates the
    // input along the ramp by itself.
    let inst = seed_cs("ramp once");
    assert_eq!(inst.set_real_input_derivatives(&[vr::Y_S], &[1], &[RAMP_K]), OK);
    let once = ramp_run(&inst, |_, _| {});
    assert_follows_ramp(&once, "slope once");
    let (s, y_s) = inst.get_real(&[vr::Y_S]);
    let t_end = once.last().unwrap().0;
    assert_eq!(s, OK);
    assert!((y_s[0] - RAMP_K * t_end).abs() <= 1e-12, "y_S after the ramp: {} vs {}", y_s[0], RAMP_K * t_end);

    // Set in initialization mode instead: the same run, bit for bit.
    let inst = Instance::new("ramp in init", true);
    assert_eq!(inst.setup_experiment(0.0, None), OK);
    SEED.apply(&inst);
    assert_eq!(inst.enter_initialization_mode(), OK);
    assert_eq!(inst.set_real_input_derivatives(&[vr::Y_S], &[1], &[RAMP_K]), OK);
    assert_eq!(inst.exit_initialization_mode(), OK);
    let init = ramp_run(&inst, |_, _| {});
    let b = |tr: &Trace| tr.iter().flat_map(|(t, y, v)| [t.to_bits(), y.to_bits(), v.to_bits()]).collect::<Vec<_>>();
    assert_eq!(b(&init), b(&once));
}

#[test]
fn without_input_derivatives_the_input_is_held() {
    // y_S = k·t_n held over each step: the exact zero-order-hold answer.
    let inst = seed_cs("zoh");
    let trace = ramp_run(&inst, |_, t| assert_eq!(inst.set_real(&[vr::Y_S], &[RAMP_K * t]), OK));
    let mut x = [0.0, 0.0];
    let mut t = 0.0;
    let mut lag = 0.0_f64;
    for &(t_fmu, y, v) in &trace {
        x = zoh_step(x, RAMP_K * t, RAMP_H);
        t += RAMP_H;
        assert_eq!(t.to_bits(), t_fmu.to_bits());
        assert!((y - x[0]).abs() <= 1e-12, "y_R({t}) = {y} vs exact ZOH {}", x[0]);
        assert!((v - x[1]).abs() <= 1e-12, "v_R({t}) = {v} vs exact ZOH {}", x[1]);
        lag = lag.max(ramp_response(RAMP_K, t).0 - y);
    }
    // The staircase lags the ramp by about half a step: K·h/2 ≈ 0.0225 m.
    let kk = SEED.c_r * RAMP_K / (SEED.c_a + SEED.c_r);
    assert!(lag > 0.5 * kk * RAMP_H / 2.0 && lag < 2.0 * kk * RAMP_H / 2.0, "ZOH lag {lag} vs K·h/2");

    // The reference itself: with fine steps the staircase converges to the ramp.
    let (mut x, h, n) = ([0.0, 0.0], 1e-4, 30_000);
    for i in 0..n {
        x = zoh_step(x, RAMP_K * (i as f64 * h), h);
    }
    let fine_lag = ramp_response(RAMP_K, n as f64 * h).0 - x[0];
    assert!((fine_lag - kk * h / 2.0).abs() < 1e-3 * kk * h, "fine ZOH lag {fine_lag} vs K·h/2 = {}", kk * h / 2.0);
}

#[test]
fn bad_input_derivatives_are_refused_and_change_nothing() {
    /// A seed instance a few steps into a run with slopes [0.2, 30] set.
    fn prepared() -> Instance {
        let inst = seed_cs("bad input derivatives");
        let mut t = 0.0;
        for _ in 0..3 {
            assert_eq!(inst.set_real(&INPUTS, &[0.01 + t, 50.0]), OK);
            assert_eq!(inst.set_real_input_derivatives(&INPUTS, &[1, 1], &[0.2, 30.0]), OK);
            assert_eq!(inst.do_step(t, 0.05), OK);
            t += 0.05;
        }
        inst
    }
    /// What the slopes show through: inputs and all output derivatives.
    fn observe(inst: &Instance) -> Vec<u64> {
        let (s, d1) = inst.get_real_output_derivatives(&OUTPUTS, &[1; 9]);
        assert_eq!(s, OK, "{:?}", inst.log.errors());
        let (s, d2) = inst.get_real_output_derivatives(&OUTPUTS, &[2; 9]);
        assert_eq!(s, OK, "{:?}", inst.log.errors());
        [bits(&inst.real(&INPUTS)), bits(&inst.real(&OUTPUTS)), bits(&d1), bits(&d2)].concat()
    }
    let baseline = observe(&prepared());
    // The observation does see the slopes: a valid change shows.
    let changed = prepared();
    assert_eq!(changed.set_real_input_derivatives(&INPUTS, &[1, 1], &[0.5, 10.0]), OK);
    assert_ne!(observe(&changed), baseline, "the slopes are not observable");

    // (value references, orders, values, words of the logged reason)
    let cases: [Case<c_int>; 9] = [
        (&[vr::Y_S], &[2], &[0.5], &["y_S", "order 2"]),
        (&[vr::Y_S], &[0], &[0.5], &["y_S", "order 0"]),
        (&[vr::F_A], &[-1], &[0.5], &["F_A", "order -1"]),
        (&[vr::Y_A], &[1], &[0.5], &["y_A", "not a continuous input"]),
        (&[vr::M_A], &[1], &[0.5], &["m_A", "not a continuous input"]),
        (&[999], &[1], &[0.5], &["999"]),
        (&[vr::Y_S], &[1], &[f64::NAN], &["y_S", "must be finite"]),
        (&[vr::F_A], &[1], &[f64::INFINITY], &["F_A", "must be finite"]),
        // A valid first entry is not applied when a later one is refused.
        (&[vr::Y_S, vr::F_A], &[1, 2], &[0.5, 10.0], &["F_A", "order 2"]),
    ];
    for (vrs, orders, values, words) in cases {
        let inst = prepared();
        assert_eq!(inst.set_real_input_derivatives(vrs, orders, values), ERROR, "{vrs:?} {orders:?} {values:?}");
        inst.log.assert_error(&["fmi2SetRealInputDerivatives"]);
        inst.log.assert_error(words);
        assert!(observe(&inst) == baseline, "{vrs:?} {orders:?} {values:?} changed something");
    }
}

// ---------------------------------------------------------------------------
// 3. Output derivatives
// ---------------------------------------------------------------------------

/// The FMU's first and second output derivatives against C(Ax + Bu + Eu̇) + Du̇
/// and C(A(Ax + Bu + Eu̇) + Bu̇), with x read from the outputs.
#[track_caller]
fn check_output_derivatives(inst: &Instance, p: &Params, du: [f64; 2], what: &str) {
    let l = p.linear();
    let y = inst.real(&STATES);
    let x = [y[0], y[1], y[2], y[3]];
    let u = inst.real(&INPUTS);
    let u = [u[0], u[1]];
    let (ax, s_ax) = mat_vec(&l.a, &x);
    let (bu, s_bu) = mat_vec(&l.b, &u);
    let (edu, s_edu) = mat_vec(&l.e, &du);
    let (bdu, s_bdu) = mat_vec(&l.b, &du);
    let (ddu, s_ddu) = mat_vec(&l.d, &du);
    let xdot = add(add(ax, bu), edu);
    let s_xdot = add(add(s_ax, s_bu), s_edu);
    let abs_c = l.c.map(|r| r.map(f64::abs));
    let abs_a = l.a.map(|r| r.map(f64::abs));
    let (cx1, _) = mat_vec(&l.c, &xdot);
    let want1 = add(cx1, ddu);
    let scale1 = add(mat_vec(&abs_c, &s_xdot).0, s_ddu);
    let (axdot, _) = mat_vec(&l.a, &xdot);
    let xddot = add(axdot, bdu);
    let s_xddot = add(mat_vec(&abs_a, &s_xdot).0, s_bdu);
    let want2 = mat_vec(&l.c, &xddot).0;
    let scale2 = mat_vec(&abs_c, &s_xddot).0;

    // Orders 1 and 2 interleaved in one call.
    let vrs: Vec<Vr> = OUTPUTS.iter().flat_map(|v| [*v, *v]).collect();
    let orders: Vec<c_int> = OUTPUTS.iter().flat_map(|_| [1, 2]).collect();
    let (s, got) = inst.get_real_output_derivatives(&vrs, &orders);
    assert_eq!(s, OK, "{what}: {:?}", inst.log.errors());
    for i in 0..9 {
        let (g1, g2) = (got[2 * i], got[2 * i + 1]);
        assert!(
            (g1 - want1[i]).abs() <= 1e-13 * scale1[i],
            "{what}: d/dt vr {} = {g1} vs {} (scale {})",
            OUTPUTS[i],
            want1[i],
            scale1[i]
        );
        assert!(
            (g2 - want2[i]).abs() <= 1e-13 * scale2[i],
            "{what}: d²/dt² vr {} = {g2} vs {} (scale {})",
            OUTPUTS[i],
            want2[i],
            scale2[i]
        );
    }
    // The kinematic identities hold exactly: d/dt y_A = v_A (0 with the body
    // held), d/dt y_R = v_R.
    assert_eq!(got[0], if p.body_fixed { 0.0 } else { x[1] }, "{what}: d/dt y_A = v_A");
    assert_eq!(got[2], x[3], "{what}: d/dt y_R = v_R");
}

#[test]
fn output_derivatives_are_the_exact_rates() {
    for p in [DEFAULT, MODIFIED, SEED] {
        let inst = cs_with("output derivatives", &p, Some(1.0));
        let mut t = 0.0;
        let mut du = [0.0, 0.0];
        check_output_derivatives(&inst, &p, du, "at rest");
        for n in 0..60 {
            let phase = n as f64 * 0.1;
            assert_eq!(inst.set_real(&INPUTS, &[0.01 * phase.sin(), 200.0 * phase.cos()]), OK);
            du = [0.3 * phase.cos(), -50.0 * phase.sin()];
            assert_eq!(inst.set_real_input_derivatives(&INPUTS, &[1, 1], &du), OK);
            if n % 10 == 3 {
                check_output_derivatives(&inst, &p, du, &format!("before step {n}"));
            }
            assert_eq!(inst.do_step(t, 2e-3), OK);
            t += 2e-3;
            if n % 10 == 7 {
                check_output_derivatives(&inst, &p, du, &format!("after step {n}"));
            }
        }
        // Still available after the run ends.
        assert_eq!(inst.terminate(), OK);
        check_output_derivatives(&inst, &p, du, "terminated");
        assert!(inst.log.errors().is_empty(), "{:?}", inst.log.errors());
    }
}

#[test]
fn bad_output_derivative_requests_are_errors() {
    let cases: [(Vr, c_int, &[&str]); 6] = [
        (vr::Y_R, 3, &["y_R", "order 3"]),
        (vr::Y_R, 0, &["y_R", "order 0"]),
        (vr::Y_S, 1, &["y_S", "not a", "output"]),
        (vr::M_A, 1, &["m_A", "not a", "output"]),
        (32, 1, &["der(y_R)", "not a", "output"]),
        (999, 1, &["999"]),
    ];
    for (v, order, words) in cases {
        let inst = running_cs();
        let (s, _) = inst.get_real_output_derivatives(&[vr::Y_A, v], &[1, order]);
        assert_eq!(s, ERROR, "vr {v}, order {order}");
        inst.log.assert_error(&["fmi2GetRealOutputDerivatives"]);
        inst.log.assert_error(words);
    }
}

/// A Co-Simulation instance with default parameters a step into a run.
fn running_cs() -> Instance {
    let inst = cs_with("running", &DEFAULT, None);
    assert_eq!(inst.set_real(&INPUTS, &[0.02, 100.0]), OK);
    assert_eq!(inst.do_step(0.0, 1e-3), OK);
    inst
}

// ---------------------------------------------------------------------------
// 4. Model Exchange
// ---------------------------------------------------------------------------

#[test]
fn model_exchange_run_with_rk4_matches_the_closed_form() {
    let inst = Instance::new_me("ME seed step", true);
    // Nominals are available from the start.
    let (s, nominals) = inst.get_nominals(4);
    assert_eq!(s, OK, "{:?}", inst.log.errors());
    assert!(nominals.iter().all(|n| n.is_finite() && *n > 0.0), "{nominals:?}");

    assert_eq!(inst.setup_experiment(0.0, Some(1.0)), OK);
    SEED.apply(&inst);
    assert_eq!(inst.enter_initialization_mode(), OK);
    assert_eq!(inst.set_real(&[vr::Y_S], &[0.1]), OK);
    assert_eq!(inst.exit_initialization_mode(), OK, "{:?}", inst.log.errors());
    // Event mode: one event iteration, nothing to do.
    let (s, info) = inst.new_discrete_states();
    assert_eq!(s, OK);
    assert_eq!(
        (
            info.new_discrete_states_needed,
            info.terminate_simulation,
            info.nominals_of_continuous_states_changed,
            info.values_of_continuous_states_changed,
            info.next_event_time_defined
        ),
        (FALSE, FALSE, FALSE, FALSE, FALSE),
        "{info:?}"
    );
    assert_eq!(inst.enter_continuous_time_mode(), OK, "{:?}", inst.log.errors());
    let ni = number_of_event_indicators();
    assert_eq!(inst.get_event_indicators(ni).0, OK, "ni = numberOfEventIndicators = {ni}");

    let (s, x0) = inst.get_continuous_states(4);
    assert_eq!((s, x0.clone()), (OK, vec![0.0; 4]), "starts at rest");
    let mut x = [0.0; 4];
    let derivatives = |t: f64, x: [f64; 4]| -> [f64; 4] {
        assert_eq!(inst.set_time(t), OK);
        assert_eq!(inst.set_continuous_states(&x), OK);
        let (s, dx) = inst.get_derivatives(4);
        assert_eq!(s, OK, "{:?}", inst.log.errors());
        [dx[0], dx[1], dx[2], dx[3]]
    };
    let axpy = |x: [f64; 4], a: f64, d: [f64; 4]| -> [f64; 4] { std::array::from_fn(|i| x[i] + a * d[i]) };
    let (h, n) = (1e-4, 10_000);
    let mut worst = 0.0_f64;
    for step in 0..n {
        let t = step as f64 * h;
        let k1 = derivatives(t, x);
        let k2 = derivatives(t + h / 2.0, axpy(x, h / 2.0, k1));
        let k3 = derivatives(t + h / 2.0, axpy(x, h / 2.0, k2));
        let k4 = derivatives(t + h, axpy(x, h, k3));
        x = std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        let t = (step + 1) as f64 * h;
        assert_eq!(inst.set_time(t), OK);
        assert_eq!(inst.set_continuous_states(&x), OK);
        assert_eq!(inst.completed_integrator_step(true), (OK, FALSE, FALSE), "step {step}");
        let (y_ref, v_ref) = step_response(0.1, t);
        assert_eq!((x[0], x[1]), (0.0, 0.0), "the held body moved at t = {t}");
        assert!((x[2] - y_ref).abs() <= 1e-8, "y_R({t}) = {} vs closed form {y_ref}", x[2]);
        assert!((x[3] - v_ref).abs() <= 1e-8, "v_R({t}) = {} vs closed form {v_ref}", x[3]);
        worst = worst.max((x[2] - y_ref).abs());
        if step % 1000 == 999 {
            // The outputs are those of the states just set.
            let y = inst.real(&OUTPUTS);
            assert_eq!(y[..4], [x[0], x[2], x[1], x[3]]);
            assert_eq!(y[7], x[2] - 0.1, "tireDeflection");
        }
    }
    eprintln!("Model Exchange + RK4 (h = {h}): max |y_R − closed form| = {worst:e}");
    assert!(inst.log.errors().is_empty(), "{:?}", inst.log.errors());
    assert_eq!(inst.enter_event_mode(), OK);
    assert_eq!(inst.terminate(), OK, "fmi2Terminate from event mode");
    // States and derivatives stay readable after fmi2Terminate.
    assert_eq!(bits(&inst.get_continuous_states(4).1), bits(&x));
    assert_eq!(inst.get_derivatives(4).0, OK);
}

/// Model Exchange time events: the built-in roads are piecewise in time,
/// and fmi2NewDiscreteStates announces each breakpoint as nextEventTime
/// (roadStart, then roadStart + roadLength/v for the finite features); a
/// master that integrates up to each announced time and handles the event
/// there meets them all, in order, and then no more.
#[test]
fn model_exchange_time_events_are_the_road_breakpoints() {
    let (start, length, v) = (0.2, 2.0, 10.0);
    let end = start + length / v;
    let height = 0.05;
    // (roadType, its breakpoints after t = 0)
    let cases: [(i32, &[f64]); 7] = [
        (1, &[start]),      // Step
        (2, &[start, end]), // Ramp
        (3, &[start, end]), // BumpHalfSine
        (4, &[start, end]), // BumpHaversine
        (5, &[start, end]), // Pothole
        (6, &[start]),      // Sine
        (7, &[start]),      // Iso8608
    ];
    for (road, breakpoints) in cases {
        let inst = Instance::new_me("time events", true);
        assert_eq!(inst.setup_experiment(0.0, None), OK);
        // SAFETY: one-element arrays (roadType, vr 50).
        let s = unsafe { (fmi().set_integer)(inst.raw(), [50].as_ptr(), 1, [road].as_ptr()) };
        assert_eq!(s, OK, "{:?}", inst.log.errors());
        // roadHeight 51, roadLength 52, roadStart 53, v 55.
        assert_eq!(inst.set_real(&[51, 52, 53, 55], &[height, length, start, v]), OK, "{:?}", inst.log.errors());
        assert_eq!(inst.enter_initialization_mode(), OK);
        assert_eq!(inst.exit_initialization_mode(), OK, "roadType {road}: {:?}", inst.log.errors());
        let mut announced = Vec::new();
        let mut t = 0.0;
        let h = 0.03;
        loop {
            // Event mode: iterate, then take the announced next event time.
            let next = loop {
                let (s, info) = inst.new_discrete_states();
                assert_eq!(s, OK, "roadType {road} at t = {t}: {:?}", inst.log.errors());
                assert_eq!(info.terminate_simulation, FALSE);
                if info.new_discrete_states_needed == FALSE {
                    break (info.next_event_time_defined == TRUE).then_some(info.next_event_time);
                }
            };
            let Some(next) = next else { break };
            assert!(next > t, "roadType {road}: nextEventTime {next} is not after t = {t}");
            announced.push(next);
            assert!(announced.len() <= breakpoints.len(), "roadType {road}: announced {announced:?}");
            // Integrate (explicit Euler, as a master's solver would) up to the event.
            assert_eq!(inst.enter_continuous_time_mode(), OK);
            while t < next {
                let tn = (t + h).min(next);
                let (_, x) = inst.get_continuous_states(4);
                let (_, dx) = inst.get_derivatives(4);
                let xn: Vec<f64> = x.iter().zip(&dx).map(|(x, d)| x + (tn - t) * d).collect();
                assert_eq!(inst.set_time(tn), OK);
                assert_eq!(inst.set_continuous_states(&xn), OK);
                let (s, _, terminate) = inst.completed_integrator_step(true);
                assert_eq!((s, terminate), (OK, FALSE));
                t = tn;
            }
            assert_eq!(t.to_bits(), next.to_bits());
            assert_eq!(inst.enter_event_mode(), OK);
        }
        assert_eq!(announced, breakpoints, "roadType {road}: the announced next event times");
        assert!(inst.log.errors().is_empty(), "{:?}", inst.log.errors());
    }
}

#[test]
fn model_exchange_array_sizes_are_checked() {
    let ni = number_of_event_indicators();
    let inst = me_continuous("event indicators", &DEFAULT);
    assert_eq!(inst.get_event_indicators(ni).0, OK);
    // SAFETY: ni = 0 with a NULL array is an empty call; otherwise 64 slots suffice.
    let s = unsafe {
        if ni == 0 {
            (fmi().get_event_indicators)(inst.raw(), null_mut(), 0)
        } else {
            (fmi().get_event_indicators)(inst.raw(), [0.0; 64].as_mut_ptr(), ni)
        }
    };
    assert_eq!(s, OK);
    assert_eq!(inst.get_event_indicators(ni + 1).0, ERROR, "ni = {}", ni + 1);
    inst.log.assert_error(&["fmi2GetEventIndicators", &format!("ni = {}", ni + 1)]);

    type Call = fn(&Instance) -> Status;
    let cases: [(&str, Call); 7] = [
        ("fmi2GetContinuousStates", |i| i.get_continuous_states(3).0),
        ("fmi2GetContinuousStates", |i| i.get_continuous_states(5).0),
        ("fmi2GetDerivatives", |i| i.get_derivatives(3).0),
        ("fmi2GetDerivatives", |i| i.get_derivatives(0).0),
        ("fmi2GetNominalsOfContinuousStates", |i| i.get_nominals(5).0),
        ("fmi2SetContinuousStates", |i| i.set_continuous_states(&[0.0; 3])),
        ("fmi2SetContinuousStates", |i| i.set_continuous_states(&[0.0; 5])),
    ];
    for (name, call) in cases {
        let inst = me_continuous("nx", &DEFAULT);
        assert_eq!(inst.set_continuous_states(&[0.01, 0.1, 0.002, -0.2]), OK);
        assert_eq!(call(&inst), ERROR, "{name} with nx != 4");
        inst.log.assert_error(&[name, "nx = "]);
        assert_eq!(inst.get_continuous_states(4), (OK, vec![0.01, 0.1, 0.002, -0.2]), "{name} changed the states");
    }
}

#[test]
fn non_finite_states_are_refused_and_change_nothing() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for i in 0..4 {
            let inst = me_continuous("non-finite state", &DEFAULT);
            assert_eq!(inst.set_real(&INPUTS, &[0.01, 80.0]), OK);
            let x = [0.01, -0.2, 0.003, 0.5];
            assert_eq!(inst.set_continuous_states(&x), OK);
            let (_, dx) = inst.get_derivatives(4);
            let outputs = inst.real(&OUTPUTS);
            let mut y = x;
            y[i] = bad;
            assert_eq!(inst.set_continuous_states(&y), ERROR, "x[{i}] = {bad}");
            inst.log.assert_error(&["fmi2SetContinuousStates", &format!("x[{i}]"), "must be finite"]);
            // Readable in the Error state, and as before.
            assert_eq!(bits(&inst.get_continuous_states(4).1), bits(&x));
            assert_eq!(bits(&inst.get_derivatives(4).1), bits(&dx));
            assert_eq!(bits(&inst.real(&OUTPUTS)), bits(&outputs));
        }
    }
}

#[test]
fn model_exchange_state_machine() {
    // Instantiated: no derivatives, no time.
    let inst = Instance::new_me("ME states", true);
    assert_eq!(inst.get_derivatives(4).0, ERROR);
    inst.log.assert_error(&["fmi2GetDerivatives", "not allowed in state Instantiated"]);
    let inst = Instance::new_me("ME states", true);
    assert_eq!(inst.set_time(0.0), ERROR);
    inst.log.assert_error(&["fmi2SetTime", "Instantiated"]);

    // Event mode: no continuous states set, no integrator step; tunable
    // parameters may change, fixed ones not.
    let inst = me_with("ME states", &DEFAULT);
    assert_eq!(inst.set_continuous_states(&[0.0; 4]), ERROR);
    inst.log.assert_error(&["fmi2SetContinuousStates", "not allowed in state EventMode"]);
    let inst = me_with("ME states", &DEFAULT);
    assert_eq!(inst.completed_integrator_step(true).0, ERROR);
    inst.log.assert_error(&["fmi2CompletedIntegratorStep", "EventMode"]);
    let inst = me_with("ME states", &DEFAULT);
    assert_eq!(inst.set_boolean(&[vr::BODY_FIXED], &[true]), ERROR);
    inst.log.assert_error(&["bodyFixed", "fixed"]);

    let inst = me_with("ME states", &DEFAULT);
    assert_eq!(inst.set_time(0.5), OK, "fmi2SetTime in event mode");
    assert_eq!(inst.set_real(&[vr::C_A], &[30000.0]), OK, "a tunable parameter in event mode");
    let retuned = Params { c_a: 30000.0, ..DEFAULT };
    retuned.assert_in(&inst);
    assert_jacobian(&inst, &retuned, "c_A set in event mode");
    assert_eq!(inst.new_discrete_states().0, OK);
    assert_eq!(inst.enter_continuous_time_mode(), OK);
    // The derivatives use the new c_A.
    let x = [0.01, 0.0, -0.01, 0.0];
    assert_eq!(inst.set_continuous_states(&x), OK);
    let (s, dx) = inst.get_derivatives(4);
    assert_eq!(s, OK);
    let want = retuned.rhs(x, [0.0, 0.0], [0.0, 0.0]);
    (0..4).for_each(|i| assert_entry(dx[i], want[i], &format!("der[{i}] after retuning")));

    // Continuous-time mode: inputs yes, tunable parameters no.
    assert_eq!(inst.set_real(&[vr::Y_S], &[0.02]), OK, "an input in continuous-time mode");
    assert_eq!(inst.enter_continuous_time_mode(), ERROR, "enterContinuousTimeMode twice");
    inst.log.assert_error(&["fmi2EnterContinuousTimeMode", "not allowed in state ContinuousTimeMode"]);

    let inst = me_continuous("ME states", &DEFAULT);
    assert_eq!(inst.set_real(&[vr::C_A], &[30000.0]), ERROR, "a tunable parameter in continuous-time mode");
    inst.log.assert_error(&["c_A", "tunable", "event mode"]);
    assert_eq!(inst.real(&[vr::C_A]), [DEFAULT.c_a]);

    let inst = me_continuous("ME states", &DEFAULT);
    assert_eq!(inst.new_discrete_states().0, ERROR);
    inst.log.assert_error(&["fmi2NewDiscreteStates", "ContinuousTimeMode"]);

    let inst = me_continuous("ME states", &DEFAULT);
    assert_eq!(inst.set_time(f64::NAN), ERROR);
    inst.log.assert_error(&["fmi2SetTime", "finite"]);

    // Continuous-time → event mode and back; terminate from event mode.
    let inst = me_continuous("ME states", &DEFAULT);
    assert_eq!(inst.enter_event_mode(), OK);
    assert_eq!(inst.new_discrete_states().0, OK);
    assert_eq!(inst.enter_continuous_time_mode(), OK);
    assert_eq!(inst.enter_event_mode(), OK);
    assert_eq!(inst.terminate(), OK, "fmi2Terminate from event mode");
    assert_eq!(inst.enter_event_mode(), ERROR, "after fmi2Terminate");
    assert!(inst.log.errors().iter().all(|e| e.contains("Terminated")), "{:?}", inst.log.errors());

    // fmi2Terminate from continuous-time mode is allowed too.
    let inst = me_continuous("ME states", &DEFAULT);
    assert_eq!(inst.terminate(), OK);
}

#[test]
fn model_exchange_fmu_state_restores_only_into_model_exchange() {
    let a = me_continuous("ME state a", &MODIFIED);
    let x1 = [0.01, -0.2, 0.003, 0.5];
    assert_eq!(a.set_real(&INPUTS, &[0.02, 40.0]), OK);
    assert_eq!(a.set_time(0.25), OK);
    assert_eq!(a.set_continuous_states(&x1), OK);
    let dx1 = a.get_derivatives(4).1;
    let mut saved = a.new_fmu_state();
    let bytes = a.serialize_fmu_state(saved);

    // Move on, then restore.
    assert_eq!(a.set_real(&INPUTS, &[-0.05, 0.0]), OK);
    assert_eq!(a.set_continuous_states(&[0.0, 0.0, 0.0, 0.0]), OK);
    assert_eq!(a.set_fmu_state(saved), OK, "{:?}", a.log.errors());
    let check = |inst: &Instance, what: &str| {
        assert_eq!(bits(&inst.get_continuous_states(4).1), bits(&x1), "{what}: states");
        assert_eq!(bits(&inst.get_derivatives(4).1), bits(&dx1), "{what}: derivatives");
        assert_eq!(inst.real(&INPUTS), [0.02, 40.0], "{what}: inputs");
        MODIFIED.assert_in(inst);
        // Back in continuous-time mode: states may be set, the mode not re-entered.
        assert_eq!(inst.set_continuous_states(&x1), OK, "{what}: {:?}", inst.log.errors());
        assert!(inst.log.errors().is_empty(), "{what}: {:?}", inst.log.errors());
    };
    check(&a, "restored in place");

    // Into another Model Exchange instance (default parameters, event mode).
    let b = me_with("ME state b", &DEFAULT);
    assert_eq!(b.set_fmu_state(saved), OK, "{:?}", b.log.errors());
    check(&b, "restored into another ME instance");

    // Serialized, deserialized by a third one.
    let c = me_with("ME state c", &DEFAULT);
    let mut copy: FmuState = null_mut();
    assert_eq!(c.deserialize_fmu_state(&bytes, &mut copy), OK, "{:?}", c.log.errors());
    assert_eq!(c.set_fmu_state(copy), OK, "{:?}", c.log.errors());
    check(&c, "deserialized into a third ME instance");
    assert_eq!(c.free_fmu_state(&mut copy), OK);

    // A Co-Simulation state is refused by a Model Exchange instance ...
    let cs = running_cs();
    let mut cs_state = cs.new_fmu_state();
    let d = me_continuous("ME state d", &DEFAULT);
    assert_eq!(d.set_continuous_states(&x1), OK);
    assert_eq!(d.set_fmu_state(cs_state), ERROR);
    d.log.assert_error(&["fmi2SetFMUstate", "Co-Simulation", "Model Exchange"]);
    assert_eq!(bits(&d.get_continuous_states(4).1), bits(&x1), "the refused restore changed the states");
    DEFAULT.assert_in(&d);
    // ... and the other way round.
    assert_eq!(cs.set_fmu_state(saved), ERROR);
    cs.log.assert_error(&["fmi2SetFMUstate", "Model Exchange", "Co-Simulation"]);

    assert_eq!(cs.free_fmu_state(&mut cs_state), OK);
    assert_eq!(a.free_fmu_state(&mut saved), OK);
}

// ---------------------------------------------------------------------------
// 5. Status functions
// ---------------------------------------------------------------------------

#[test]
fn status_functions_for_a_synchronous_slave() {
    let inst = running_cs();
    inst.log.clear();
    // No asynchronous step: fmi2DoStepStatus does not exist, fmi2Discard,
    // nothing written, and the instance carries on.
    assert_eq!(inst.get_status(DO_STEP_STATUS), (DISCARD, -1));
    assert!(inst.log.records().iter().any(|r| r.status == DISCARD && r.message.contains("fmi2DoStepStatus")));
    assert_eq!(inst.do_step(1e-3, 1e-3), OK, "fmi2GetStatus must not move to Error: {:?}", inst.log.errors());
    assert_eq!(inst.get_string_status(PENDING_STATUS), (DISCARD, None));
    assert!(inst.log.records().iter().any(|r| r.status == DISCARD && r.message.contains("fmi2PendingStatus")));
    assert_eq!(inst.do_step(2e-3, 1e-3), OK, "fmi2GetStringStatus must not move to Error: {:?}", inst.log.errors());
    assert!(inst.log.errors().is_empty(), "{:?}", inst.log.errors());
    assert_eq!(inst.get_real_status(LAST_SUCCESSFUL_TIME), (OK, 2e-3 + 1e-3));

    // There is no Integer status in FMI 2.0.
    for kind in [DO_STEP_STATUS, PENDING_STATUS, LAST_SUCCESSFUL_TIME, TERMINATED] {
        let inst = running_cs();
        assert_eq!(inst.get_integer_status(kind), (ERROR, -1), "kind {kind}");
        inst.log.assert_error(&["fmi2GetIntegerStatus", "not an Integer status"]);
    }

    // The same after a step cut short at stopTime (state StepFailed).
    let inst = cs_with("stopped", &DEFAULT, Some(0.01));
    assert_eq!(inst.do_step(0.0, 0.1), DISCARD);
    assert_eq!(inst.get_status(DO_STEP_STATUS).0, DISCARD);
    assert_eq!(inst.get_string_status(PENDING_STATUS).0, DISCARD);
    assert_eq!(inst.get_boolean_status(TERMINATED), (OK, TRUE));
    assert!(inst.log.errors().is_empty(), "{:?}", inst.log.errors());
    assert_eq!(inst.terminate(), OK);
}

#[test]
fn null_value_pointers_of_the_new_functions_are_refused() {
    let f = fmi();
    // SAFETY: the NULL arrays come with n = 1 and must be refused; the other
    // arrays hold one element.
    unsafe {
        let inst = me_with("null", &DEFAULT);
        let s =
            (f.get_directional_derivative)(inst.raw(), [20].as_ptr(), 1, null(), 1, [1.0].as_ptr(), [0.0].as_mut_ptr());
        assert_eq!(s, ERROR);
        inst.log.assert_error(&["vKnown_ref[] is NULL but n = 1"]);

        let inst = me_continuous("null", &DEFAULT);
        assert_eq!((f.set_continuous_states)(inst.raw(), null(), 4), ERROR);
        inst.log.assert_error(&["is NULL but n = 4"]);

        let inst = me_continuous("null", &DEFAULT);
        assert_eq!((f.completed_integrator_step)(inst.raw(), TRUE, null_mut(), null_mut()), ERROR);
        inst.log.assert_error(&["fmi2CompletedIntegratorStep", "NULL"]);

        let inst = me_with("null", &DEFAULT);
        assert_eq!((f.new_discrete_states)(inst.raw(), null_mut()), ERROR);
        inst.log.assert_error(&["fmi2NewDiscreteStates", "NULL"]);

        let inst = running_cs();
        assert_eq!((f.set_real_input_derivatives)(inst.raw(), [10].as_ptr(), 1, null(), [1.0].as_ptr()), ERROR);
        inst.log.assert_error(&["order[] is NULL but n = 1"]);

        let inst = running_cs();
        assert_eq!((f.get_real_output_derivatives)(inst.raw(), [20].as_ptr(), 1, [1].as_ptr(), null_mut()), ERROR);
        inst.log.assert_error(&["value[] is NULL but n = 1"]);
    }
}

/// The ride metrics' output derivatives against central differences of the
/// metric outputs themselves, stepped with δ = 1e-5 s around T = 1 s on a
/// 2 Hz sine road (every signal moves smoothly; a held F_A would make a_A
/// jump at each communication point).
#[test]
fn ride_metric_output_derivatives_match_central_differences() {
    const METRICS: [Vr; 4] = [70, 71, 72, 73];
    let inst = Instance::new("metric_derivatives", true);
    // roadType 6 (sine), 2 cm at 2 Hz.
    // SAFETY: one-element arrays.
    let s = unsafe { (fmi().set_integer)(inst.raw(), [50].as_ptr(), 1, [6].as_ptr()) };
    assert_eq!(s, OK);
    assert_eq!(inst.set_real(&[51, 54], &[0.02, 2.0]), OK);
    initialize(&inst, None);
    let mut t = 0.0;
    let mut step = |inst: &Instance, h: f64| {
        assert_eq!(inst.do_step(t, h), OK);
        t += h;
    };
    for _ in 0..999 {
        step(&inst, 1e-3);
    }
    let d = 1e-5;
    for _ in 0..99 {
        step(&inst, d);
    }
    let before = inst.real(&METRICS);
    step(&inst, d);
    let now = inst.real(&METRICS);
    let (s1, d1) = inst.get_real_output_derivatives(&METRICS, &[1; 4]);
    let (s2, d2) = inst.get_real_output_derivatives(&METRICS, &[2; 4]);
    assert_eq!((s1, s2), (OK, OK), "{:?}", inst.log.errors());
    step(&inst, d);
    let after = inst.real(&METRICS);
    for k in 0..4 {
        let fd1 = (after[k] - before[k]) / (2.0 * d);
        let fd2 = (after[k] - 2.0 * now[k] + before[k]) / (d * d);
        eprintln!(
            "metric {}: d1 {:.9e} (fd rel. {:.1e}), d2 {:.9e} (fd rel. {:.1e})",
            METRICS[k],
            d1[k],
            (d1[k] - fd1).abs() / fd1.abs(),
            d2[k],
            (d2[k] - fd2).abs() / fd2.abs()
        );
        assert!(d1[k] != 0.0 && d2[k] != 0.0, "metric {}: a zero derivative tests nothing", METRICS[k]);
        assert!((d1[k] - fd1).abs() <= 1e-6 * fd1.abs(), "metric {}: d/dt {} vs {fd1}", METRICS[k], d1[k]);
        assert!((d2[k] - fd2).abs() <= 1e-5 * fd2.abs(), "metric {}: d2/dt2 {} vs {fd2}", METRICS[k], d2[k]);
    }
}
