//! Exact zero-order-hold stepping with the matrix exponential.
//!
//! Over a step of length h with inputs u(t₀+s) = u + u̇·s (zero-order hold
//! when u̇ = 0, first-order hold otherwise),
//!   x(t₀+h) = Φ x + Ψ B u + (Ψ₂ B + Ψ E) u̇,
//! with Φ = e^{Ah}, Ψ = ∫₀ʰ e^{As} ds and Ψ₂ = ∫₀ʰ e^{A(h−s)} s ds. The step
//! is taken as x + (AΨ x + …): Φ − I keeps full relative precision for small
//! h, where Φ itself would round its ≈1 diagonal and the rounding would add
//! up over many steps. A [`Solver`] splits A once into two 2×2 spectral
//! blocks ([`Spectral`]) and forms the matrices for each new h from a few
//! scalar functions; where that splitting is ill-conditioned it takes the
//! exponential of the augmented matrix [[A, I, 0], [0, 0, I], [0, 0, 0]]·h
//! ([`Discretization::new`]) and counts it in [`expm_fallbacks`].
//! Discretizations are cached per h, so a repeated h costs a mat-vec.

use super::model::{Input, NU, NX, State, StateSpace};
use super::params::Parameters;
use super::spectral::Spectral;
use nalgebra::SMatrix;
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};

/// Discretizations a [`Solver`] took by the augmented expm because its
/// model's spectral splitting was refused (all solvers of the process).
static EXPM_FALLBACKS: AtomicU64 = AtomicU64::new(0);

/// How many discretizations so far fell back to the augmented expm.
pub fn expm_fallbacks() -> u64 {
    EXPM_FALLBACKS.load(Ordering::Relaxed)
}

const NA: usize = 3 * NX;

/// Φ − I, Γ = ΨB, Γ₁ = Ψ₂B + ΨE, Ψg.
type Terms = (SMatrix<f64, NX, NX>, SMatrix<f64, NX, NU>, SMatrix<f64, NX, NU>, State);

/// The step size the discretization is computed for: h rounded to a grid of
/// about 4 ulps of the clock time t (a power of two, so the rounding is the
/// only inexact operation). Masters compute h = t_next − t, which is only
/// known to a few ulps of t (at t = 100 s, 1e-11 of a 1 ms step): such
/// jittered step sizes map to one value, and because the value depends only
/// on (h, t), never on which steps came before, a restored FMU state steps
/// bit-identically in any instance. The model time differs from the clock by
/// the clock's own rounding.
pub fn canonical_step(h: f64, t: f64) -> f64 {
    const EXPONENT: u64 = 0xFFF0_0000_0000_0000;
    const TWO_52: f64 = 4_503_599_627_370_496.0;
    let scale = 4.0 * f64::EPSILON * t.abs().max(h);
    if !(scale >= f64::MIN_POSITIVE && scale.is_finite()) {
        return h;
    }
    // On the hot path, so no log2/powi, division or libm round: q is the
    // power of two at or below scale (its exponent bits), 1/q is exact from
    // the bits too, and y = h/q < 2^51 is rounded by adding and removing 2^52.
    let q = f64::from_bits(scale.to_bits() & EXPONENT);
    let y = h * f64::from_bits((2046_u64 << 52) - q.to_bits());
    let r = (y + TWO_52) - TWO_52;
    // That rounds ties to even; f64::round, the rule the grid was defined
    // with, rounds them away from zero.
    let r = if y - r == 0.5 { r + 1.0 } else { r };
    let hc = r * q;
    if hc > 0.0 { hc } else { h }
}

/// [`canonical_step`] remembered for the last h and binade of t: it
/// depends only on h and the binade of max(|t|, h), which those two fix. A
/// repeated step size skips the rounding. (The default entry, h = 0 in
/// binade 0, is what canonical_step gives for it: 0.)
#[derive(Clone, Copy, Debug, Default)]
pub struct CanonicalStep {
    key: (u64, u64),
    hc: f64,
}

impl CanonicalStep {
    /// `canonical_step(h, t)`.
    #[inline]
    pub fn of(&mut self, h: f64, t: f64) -> f64 {
        let key = (h.to_bits(), (t.to_bits() >> 52) & 0x7FF);
        // Infinite and NaN t share that exponent but not the result.
        if key.1 == 0x7FF {
            return canonical_step(h, t);
        }
        if key != self.key {
            *self = Self { key, hc: canonical_step(h, t) };
        }
        self.hc
    }
}

/// Beyond this magnitude of an entry of A·h the exponential is refused:
/// nalgebra's scaling-and-squaring count overflows for entries near 1e40
/// and then squares without end, and any physical step is far below it
/// (the default car reaches it at h ≈ 1e25 s).
const EXP_ARGUMENT_LIMIT: f64 = 1e30;

/// Whether the exponential of a matrix with these entries may be taken:
/// all finite and within `EXP_ARGUMENT_LIMIT`.
pub fn exp_argument_in_range<'a>(entries: impl IntoIterator<Item = &'a f64>) -> bool {
    entries.into_iter().all(|v| v.abs() <= EXP_ARGUMENT_LIMIT)
}

/// Why a step could not be taken.
#[derive(Clone, Debug, PartialEq)]
pub enum SolverError {
    /// h must be finite and > 0.
    BadStepSize(f64),
    /// The exponential overflowed (parameters far outside any physical range).
    NotFinite(f64),
    /// The contact mode switched without end (at this time).
    Chattering(f64),
    /// The step needs more sub-steps than the piecewise stepper takes.
    TooManySubSteps(f64),
}

impl fmt::Display for SolverError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::BadStepSize(h) => write!(f, "step size h = {h} refused: must be finite and > 0"),
            Self::NotFinite(h) => write!(f, "the discretization for h = {h} is not finite (parameters out of range)"),
            Self::Chattering(t) => write!(f, "the contact mode switches without end at t = {t}"),
            Self::TooManySubSteps(h) => write!(
                f,
                "a step of h = {h} needs more than 10^7 sub-steps of at most 1 ms (road or contact); take shorter steps"
            ),
        }
    }
}

impl std::error::Error for SolverError {}

/// Φ and Γ for one step size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Discretization {
    /// The step size these matrices are for.
    pub h: f64,
    /// Φ − I = AΨ, accurate even when Φ is close to I.
    pub phi_minus_i: SMatrix<f64, NX, NX>,
    /// Γ = ∫₀ʰ e^{As} ds · B (response to the input value).
    pub gamma: SMatrix<f64, NX, NU>,
    /// Γ₁ = Ψ₂ B + Ψ E (response to the input slope).
    pub gamma_rate: SMatrix<f64, NX, NU>,
    /// Ψ g (response to the mode's constant term).
    pub gamma_affine: State,
}

impl Discretization {
    /// Φ = e^{Ah} (the step itself uses Φ − I).
    pub fn phi(&self) -> SMatrix<f64, NX, NX> {
        self.phi_minus_i + SMatrix::identity()
    }

    /// Discretize `ss` exactly for step size `h` by one 12×12 matrix
    /// exponential of the augmented matrix (the reference and the fallback
    /// of [`Solver`], which is faster where its splitting applies).
    pub fn new(ss: &StateSpace, h: f64) -> Result<Self, SolverError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(SolverError::BadStepSize(h));
        }
        let mut m = SMatrix::<f64, NA, NA>::zeros();
        m.fixed_view_mut::<NX, NX>(0, 0).copy_from(&(ss.a * h));
        for i in 0..2 * NX {
            m[(i, i + NX)] = h;
        }
        if !exp_argument_in_range(m.iter()) {
            return Err(SolverError::NotFinite(h));
        }
        let e = m.exp();
        let psi = e.fixed_view::<NX, NX>(0, NX).into_owned();
        let psi2 = e.fixed_view::<NX, NX>(0, 2 * NX).into_owned();
        let phi_minus_i = ss.a * psi;
        Self::checked(h, (phi_minus_i, psi * ss.b, psi2 * ss.b + psi * ss.e, psi * ss.gx))
    }

    /// Discretize `ss` for step size `h` from its spectral splitting `sp`
    /// (built from the same model).
    pub fn from_spectral(sp: &Spectral, h: f64) -> Result<Self, SolverError> {
        let mut d = Self::zero(h);
        d.fill_from_spectral(sp, h)?;
        Ok(d)
    }

    /// All terms 0, for step size `h`.
    fn zero(h: f64) -> Self {
        Self {
            h,
            phi_minus_i: SMatrix::zeros(),
            gamma: SMatrix::zeros(),
            gamma_rate: SMatrix::zeros(),
            gamma_affine: State::zeros(),
        }
    }

    /// [`Self::from_spectral`] written over `self` (a cache entry, without
    /// copies); on an error `self` holds no valid discretization.
    #[inline]
    fn fill_from_spectral(&mut self, sp: &Spectral, h: f64) -> Result<(), SolverError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(SolverError::BadStepSize(h));
        }
        // The augmented matrix's range rule, so both paths refuse the same h.
        if sp.largest_entry().max(1.0) * h > EXP_ARGUMENT_LIMIT {
            return Err(SolverError::NotFinite(h));
        }
        self.h = h;
        sp.terms_into(h, &mut self.phi_minus_i, &mut self.gamma, &mut self.gamma_rate, &mut self.gamma_affine);
        if self.is_finite() { Ok(()) } else { Err(SolverError::NotFinite(h)) }
    }

    /// Whether every term is finite: one sum is finite only if every term
    /// is (a sum of finite terms that overflows also counts as not finite:
    /// such terms are far outside any physical range).
    #[inline]
    fn is_finite(&self) -> bool {
        let sum = |m: &[f64]| m.iter().fold(0.0, |s, v| s + v);
        (sum(self.phi_minus_i.as_slice()) + sum(self.gamma.as_slice())).is_finite()
            && (sum(self.gamma_rate.as_slice()) + sum(self.gamma_affine.as_slice())).is_finite()
    }

    /// The discretization with these terms, if they are finite.
    fn checked(h: f64, (phi_minus_i, gamma, gamma_rate, gamma_affine): Terms) -> Result<Self, SolverError> {
        let d = Self { h, phi_minus_i, gamma, gamma_rate, gamma_affine };
        if d.is_finite() { Ok(d) } else { Err(SolverError::NotFinite(h)) }
    }

    /// x(t+h) for inputs held at `u`.
    pub fn step(&self, x: &State, u: &Input) -> State {
        // Written out: nalgebra's generic product is not inlined here, and
        // this runs on every step.
        // Over the columns of the column-major matrices, so the four rows
        // run side by side in vector registers.
        // Γ = ΨB has only the y_S and F_A columns: B has no y_B, v_B columns.
        let (p, g) = (self.phi_minus_i.as_slice(), self.gamma.as_slice());
        let mut next = [0.0; NX];
        for i in 0..NX {
            let px = p[i] * x[0] + p[NX + i] * x[1] + p[2 * NX + i] * x[2] + p[3 * NX + i] * x[3];
            next[i] = x[i] + (px + (g[i] * u[0] + g[NX + i] * u[1]));
        }
        State::from(next)
    }

    /// x(t+h) for inputs u + u̇·s over the step, with the mode's constant term.
    #[inline]
    pub fn step_affine(&self, x: &State, u: &Input, du: &Input) -> State {
        // Written out over the columns, as `step` (the generic products are
        // calls, on every sub-step of a road or contact step).
        let (p, g, r) = (self.phi_minus_i.as_slice(), self.gamma.as_slice(), self.gamma_rate.as_slice());
        let mut next = [0.0; NX];
        for i in 0..NX {
            let px = p[i] * x[0] + p[NX + i] * x[1] + p[2 * NX + i] * x[2] + p[3 * NX + i] * x[3];
            let gu = (g[i] * u[0] + g[NX + i] * u[1]) + (g[2 * NX + i] * u[2] + g[3 * NX + i] * u[3]);
            let rd = (r[i] * du[0] + r[NX + i] * du[1]) + (r[2 * NX + i] * du[2] + r[3 * NX + i] * du[3]);
            next[i] = x[i] + (((px + gu) + rd) + self.gamma_affine[i]);
        }
        State::from(next)
    }

    /// x(t+h) for inputs u + u̇·s over the step.
    #[inline]
    pub fn step_ramp(&self, x: &State, u: &Input, du: &Input) -> State {
        x + (self.phi_minus_i * x + self.gamma * u + self.gamma_rate * du)
    }
}

/// The model, its spectral splitting, and a two-entry cache of
/// discretizations (a master that alternates two step sizes, e.g. a
/// shorter last step, pays nothing for either). A discretization is a
/// function of (model, h) alone, whether cached or not.
#[derive(Clone, Debug)]
pub struct Solver {
    ss: StateSpace,
    cache: [Option<Discretization>; 2],
    newest: usize,
    /// None: the splitting is ill-conditioned; every h takes the augmented expm.
    spectral: Option<Spectral>,
}

impl Solver {
    /// A solver for these parameters (the linear model).
    pub fn new(p: &Parameters) -> Self {
        Self::for_model(StateSpace::new(p))
    }

    /// A solver for a given model (e.g. one contact mode).
    pub fn for_model(ss: StateSpace) -> Self {
        let spectral = Spectral::new(&ss);
        Self { ss, cache: [None, None], newest: 0, spectral }
    }

    /// Whether new step sizes take the spectral splitting (else the augmented expm).
    pub fn uses_spectral(&self) -> bool {
        self.spectral.is_some()
    }

    /// The spectral splitting of the model, if it is used.
    pub fn spectral(&self) -> Option<&Spectral> {
        self.spectral.as_ref()
    }

    /// The discretization for step size `h`, computed (not cached): from
    /// the splitting, or the augmented expm where it is refused.
    pub fn exact(&self, h: f64) -> Result<Discretization, SolverError> {
        match &self.spectral {
            Some(sp) => Discretization::from_spectral(sp, h),
            None => {
                // Counted once taken: a refused h is no discretization.
                let d = Discretization::new(&self.ss, h)?;
                EXPM_FALLBACKS.fetch_add(1, Ordering::Relaxed);
                Ok(d)
            }
        }
    }

    /// New parameters: rebuild the model and drop cached discretizations.
    pub fn set_parameters(&mut self, p: &Parameters) {
        *self = Self::new(p);
    }

    /// The continuous-time model.
    pub fn model(&self) -> &StateSpace {
        &self.ss
    }

    /// The discretization for a step of `h` from clock time `t`, and whether
    /// it had to be computed now.
    ///
    /// The discretization is for [`canonical_step`]`(h, t)`, so step sizes
    /// that differ only by clock rounding share one; the instance clock
    /// still advances by the master's h.
    pub fn discretization(&mut self, h: f64, t: f64) -> Result<(&Discretization, bool), SolverError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(SolverError::BadStepSize(h));
        }
        self.discretization_for(canonical_step(h, t))
    }

    /// The discretization for a step size that is already canonical.
    pub fn discretization_for(&mut self, h: f64) -> Result<(&Discretization, bool), SolverError> {
        let hit = self.cache.iter().position(|d| d.is_some_and(|d| d.h.to_bits() == h.to_bits()));
        let (slot, fresh) = match hit {
            Some(i) => (i, false),
            None => (self.compute_entry(h)?, true),
        };
        match &self.cache[slot] {
            Some(d) => Ok((d, fresh)),
            None => Err(SolverError::BadStepSize(h)),
        }
    }

    /// A cache miss: the discretization for h computed over the older
    /// entry (in place, without copies); its slot.
    fn compute_entry(&mut self, h: f64) -> Result<usize, SolverError> {
        let slot = 1 - self.newest;
        match &self.spectral {
            Some(sp) => {
                let entry = self.cache[slot].get_or_insert_with(|| Discretization::zero(h));
                if let Err(e) = entry.fill_from_spectral(sp, h) {
                    self.cache[slot] = None;
                    return Err(e);
                }
            }
            None => {
                self.cache[slot] = None;
                self.cache[slot] = Some(self.exact(h)?);
            }
        }
        self.newest = slot;
        Ok(slot)
    }

    /// x(t+h) with inputs held at `u` over the step.
    pub fn step(&mut self, x: &State, u: &Input, h: f64) -> Result<State, SolverError> {
        Ok(self.discretization(h, 0.0)?.0.step(x, u))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{ramp_response_1dof, step_response_1dof};

    /// The seed configuration under a 0.1 m road step, stepped with h, against
    /// the closed-form 1-DOF response, relative to the final value.
    fn seed_step_error(h: f64, t_end: f64) -> f64 {
        let p = Parameters::seed();
        let mut solver = Solver::new(&p);
        let u = Input::new(0.1, 0.0, 0.0, 0.0);
        let mut x = State::zeros();
        let n = (t_end / h).round() as usize;
        let y_ss = 0.1 * p.c_R / (p.c_A + p.c_R);
        let (mut err_y, mut err_v, mut v_peak) = (0.0_f64, 0.0_f64, 0.0_f64);
        for k in 1..=n {
            x = solver.step(&x, &u, h).unwrap();
            let (y, v) = step_response_1dof(p.m_R, p.d_A, p.c_A + p.c_R, p.c_R * 0.1, k as f64 * h);
            err_y = err_y.max((x[2] - y).abs());
            err_v = err_v.max((x[3] - v).abs());
            v_peak = v_peak.max(v.abs());
            assert_eq!((x[0], x[1]), (0.0, 0.0), "the fixed body moved");
        }
        // Velocity relative to its peak; for h = 1 s the samples miss the peak,
        // so use the analytic peak speed of this response (≈ 1.64 m/s).
        let v_scale = v_peak.max(1.6);
        (err_y / y_ss).max(err_v / v_scale)
    }

    #[test]
    fn exact_step_matches_closed_form_for_all_step_sizes() {
        for (h, t_end) in [(1e-5, 0.5), (1e-3, 2.0), (0.1, 3.0), (1.0, 5.0)] {
            let e = seed_step_error(h, t_end);
            eprintln!("h = {h}: max relative error {e:.2e}");
            assert!(e <= 1e-12, "h = {h}: relative error {e:e}");
        }
    }

    #[test]
    fn first_order_hold_is_the_exact_ramp_response() {
        // y_S = k·t: m·ÿ + d·ẏ + c·y = c_R·k·t, against the closed form.
        let p = Parameters::seed();
        let k = 0.2;
        for h in [1e-3, 0.1, 1.0] {
            let mut s = Solver::new(&p);
            let mut x = State::zeros();
            for n in 1..=(3.0 / h) as usize {
                let t0 = (n - 1) as f64 * h;
                let u = Input::new(k * t0, 0.0, 0.0, 0.0);
                x = s.discretization(h, 0.0).unwrap().0.step_ramp(&x, &u, &Input::new(k, 0.0, 0.0, 0.0));
                let (y, v) = ramp_response_1dof(p.m_R, p.d_A, p.c_A + p.c_R, p.c_R * k, n as f64 * h);
                assert!((x[2] - y).abs() <= 1e-12 * (k * 3.0), "h = {h}, n = {n}: {} vs {y}", x[2]);
                assert!((x[3] - v).abs() <= 1e-12 * k, "h = {h}, n = {n}: {} vs {v}", x[3]);
            }
        }
    }

    #[test]
    fn tyre_damper_sees_the_road_slope() {
        // With d_R > 0 a road ramp adds d_R·k to the wheel force: compare
        // one long step with many short ones.
        let p = Parameters { d_R: 300.0, ..Parameters::default() };
        let mut s = Solver::new(&p);
        let k = 0.5;
        let one = s.discretization(0.2, 0.0).unwrap().0.step_ramp(
            &State::zeros(),
            &Input::zeros(),
            &Input::new(k, 0.0, 0.0, 0.0),
        );
        let mut x = State::zeros();
        for n in 0..200 {
            let u = Input::new(k * n as f64 * 1e-3, 0.0, 0.0, 0.0);
            x = s.discretization(1e-3, 0.0).unwrap().0.step_ramp(&x, &u, &Input::new(k, 0.0, 0.0, 0.0));
        }
        assert!((x - one).norm() <= 1e-12 * one.norm(), "{x} vs {one}");
        let no_damper_rate = Discretization::new(&StateSpace::new(&Parameters::default()), 0.2).unwrap();
        assert!((no_damper_rate.gamma_rate - s.discretization(0.2, 0.0).unwrap().0.gamma_rate).norm() > 1e-6);
    }

    #[test]
    fn cache_hits_and_misses() {
        let mut s = Solver::new(&Parameters::default());
        assert!(s.discretization(1e-3, 0.0).unwrap().1);
        assert!(!s.discretization(1e-3, 0.0).unwrap().1);
        assert!(s.discretization(5e-4, 0.0).unwrap().1);
        assert!(!s.discretization(1e-3, 0.0).unwrap().1, "two step sizes fit in the cache");
        assert!(!s.discretization(0.0010000000000000002, 0.0).unwrap().1, "an ulp of h is rounding");
        assert!(s.discretization(1.000001e-3, 0.0).unwrap().1, "a real change does not");
        // At t = 100 s, h = t_next − t is only known to an ulp of t (1.4e-14 s).
        let t: f64 = 100.0;
        let jittered = (t + 1.000001e-3) - t;
        assert!(jittered != 1.000001e-3);
        s.discretization(1.000001e-3, t).unwrap();
        assert!(!s.discretization(jittered, t).unwrap().1, "clock rounding reuses the entry");
        assert!(s.discretization(jittered, 0.0).unwrap().1, "at t = 0 the same difference is a new step");
        // Only (h, t) decide: the value is the same whatever came before.
        assert_eq!(canonical_step(jittered, t), canonical_step(1.000001e-3, t));
        assert!((canonical_step(1e-3, 0.0) - 1e-3).abs() <= 4.0 * f64::EPSILON * 1e-3);
        s.set_parameters(&Parameters::seed());
        assert!(s.discretization(1e-3, 0.0).unwrap().1, "new parameters drop the cache");
        assert_eq!(s.discretization(0.0, 0.0).unwrap_err(), SolverError::BadStepSize(0.0));
        assert!(matches!(s.discretization(f64::NAN, 0.0), Err(SolverError::BadStepSize(_))));
    }

    #[test]
    fn canonical_step_is_h_over_q_rounded() {
        // Against the definition, computed the slow way, over step sizes and
        // clock times including exact ties and jittered differences.
        let definition = |h: f64, t: f64| {
            let scale = 4.0 * f64::EPSILON * t.abs().max(h);
            let q = 2f64.powi(scale.log2().floor() as i32);
            let hc = (h / q).round() * q;
            if hc > 0.0 { hc } else { h }
        };
        let mut cases = 0;
        for t in [0.0_f64, 1e-9, 0.3, 1.0, 100.0, 12345.678, -7.0, 1e9] {
            for h in [1e-3, 1.000001e-3, 2.5e-4, 0.1, 1.0, 1e-12, 3e-15] {
                let jittered = (t + h) - t;
                for hh in [h, jittered, h + 0.5 * 4.0 * f64::EPSILON * t.abs().max(h)] {
                    if hh > 0.0 {
                        assert_eq!(canonical_step(hh, t).to_bits(), definition(hh, t).to_bits(), "h = {hh:e}, t = {t}");
                        cases += 1;
                    }
                }
            }
        }
        assert!(cases > 150);
    }

    #[test]
    fn the_remembered_canonical_step_is_the_function() {
        let mut memo = CanonicalStep::default();
        let mut t = 0.0_f64;
        // Across binades of t (0.5, 1, 2, 4 … 128 s), jittered h, a changing h.
        for k in 0..200_000 {
            let h = if k % 7 == 0 { 2.5e-4 } else { ((k + 1) as f64 * 1e-3) - (k as f64 * 1e-3) };
            assert_eq!(memo.of(h, t).to_bits(), canonical_step(h, t).to_bits(), "h = {h:e}, t = {t}");
            t += h;
        }
        // Step sizes above t, negative and tiny times, zero: every pair, and
        // each pair after every other (a hit must never cross a binade).
        let times = [0.0, -0.0, 5e-324, 1e-300, 0.7, 0.9, -0.8, -3.0, 1e6, 1.5e6, f64::INFINITY, f64::NAN];
        let steps = [1e-3, 0.6, 0.75, 2.0, 3.0, 1e3, 1e-12, 0.0];
        for (t1, h1) in times.iter().flat_map(|t| steps.iter().map(move |h| (*t, *h))) {
            for (t2, h2) in times.iter().flat_map(|t| steps.iter().map(move |h| (*t, *h))) {
                for (t, h) in [(t1, h1), (t2, h2)] {
                    assert_eq!(memo.of(h, t).to_bits(), canonical_step(h, t).to_bits(), "h = {h:e}, t = {t:e}");
                }
            }
        }
    }

    #[test]
    fn steps_compose_exactly() {
        // e^{A·2h} applied once equals e^{Ah} applied twice (to rounding).
        let mut s = Solver::new(&Parameters::default());
        let x0 = State::new(0.01, 0.0, -0.002, 0.1);
        let u = Input::new(0.03, 200.0, 0.0, 0.0);
        let half = s.step(&x0, &u, 0.05).unwrap();
        let two = s.step(&half, &u, 0.05).unwrap();
        let one = s.step(&x0, &u, 0.1).unwrap();
        assert!((two - one).norm() <= 1e-13 * one.norm().max(1e-3), "{two} vs {one}");
    }
}
