//! Linear-system analysis: eigenvalues, modes, controllability,
//! observability, stability, DC gain, frequency response, and closed-form
//! responses used to check the solver.

use super::model::{Input, NU, NX, NY, State, StateSpace, inp, out, st};
use super::params::{ParamError, Parameters};
use super::solver::{Discretization, Solver, SolverError};
use nalgebra::{Complex, DMatrix, DVector};
use std::fmt;

/// A linear system with dynamically sized matrices, for analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearSystem {
    /// System matrix.
    pub a: DMatrix<f64>,
    /// Input matrix.
    pub b: DMatrix<f64>,
    /// Output matrix.
    pub c: DMatrix<f64>,
    /// Feed-through matrix.
    pub d: DMatrix<f64>,
}

/// One eigenvalue with its natural frequency and damping ratio.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// Eigenvalue λ \[1/s\].
    pub lambda: Complex<f64>,
    /// Natural frequency ωn = |λ| \[rad/s\].
    pub omega_n: f64,
    /// Damping ratio ζ = −Re λ / |λ|.
    pub zeta: f64,
}

impl LinearSystem {
    /// The road-to-position system (u = y_S, y = wheel position for the
    /// body-fixed model, body position otherwise). With `body_fixed` only the
    /// wheel states remain: this is the seed's eq. 9/10 model, with C = \[1 0\]
    /// as a row (the seed prints it as a column).
    pub fn road_to_position(p: &Parameters) -> Self {
        let ss = StateSpace::new(p);
        let (states, output) = road_to_position_selection(p);
        let n = states.len();
        Self {
            a: DMatrix::from_fn(n, n, |i, j| ss.a[(states[i], states[j])]),
            b: DMatrix::from_fn(n, 1, |i, _| ss.b[(states[i], inp::Y_S)]),
            c: DMatrix::from_fn(1, n, |_, j| ss.c[(output, states[j])]),
            d: DMatrix::from_element(1, 1, ss.d[(output, inp::Y_S)]),
        }
    }

    /// The full model: 4 states, inputs [y_S, F_A], the 9 outputs of
    /// [`out`] (A, B, C, D of [`StateSpace::new`] as dynamic matrices).
    pub fn full(p: &Parameters) -> Self {
        let ss = StateSpace::new(p);
        Self {
            a: DMatrix::from_fn(NX, NX, |i, j| ss.a[(i, j)]),
            b: DMatrix::from_fn(NX, NU, |i, j| ss.b[(i, j)]),
            c: DMatrix::from_fn(NY, NX, |i, j| ss.c[(i, j)]),
            d: DMatrix::from_fn(NY, NU, |i, j| ss.d[(i, j)]),
        }
    }

    /// Number of states.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// Eigenvalues of A, sorted by imaginary part (descending), then real part.
    pub fn eigenvalues(&self) -> Vec<Complex<f64>> {
        let mut ev: Vec<Complex<f64>> = self.a.complex_eigenvalues().iter().copied().collect();
        ev.sort_by(|x, y| y.im.total_cmp(&x.im).then(x.re.total_cmp(&y.re)));
        ev
    }

    /// Modes (one per eigenvalue with Im λ ≥ 0).
    pub fn modes(&self) -> Vec<Mode> {
        modes_of(&self.eigenvalues())
    }

    /// Controllability matrix [B, AB, …, A^{n−1}B].
    pub fn controllability(&self) -> DMatrix<f64> {
        let n = self.order();
        let m = self.b.ncols();
        let mut q = DMatrix::zeros(n, n * m);
        let mut blk = self.b.clone();
        for k in 0..n {
            q.view_mut((0, k * m), (n, m)).copy_from(&blk);
            blk = &self.a * blk;
        }
        q
    }

    /// Observability matrix [C; CA; …; CA^{n−1}].
    pub fn observability(&self) -> DMatrix<f64> {
        let n = self.order();
        let p = self.c.nrows();
        let mut o = DMatrix::zeros(n * p, n);
        let mut blk = self.c.clone();
        for k in 0..n {
            o.view_mut((k * p, 0), (p, n)).copy_from(&blk);
            blk *= &self.a;
        }
        o
    }

    /// Asymptotically stable: every eigenvalue has Re λ < 0.
    pub fn is_stable(&self) -> bool {
        self.eigenvalues().iter().all(|l| l.re < 0.0)
    }

    /// Static gain D − C A⁻¹ B (None if A is singular).
    pub fn dc_gain(&self) -> Option<DMatrix<f64>> {
        let a_inv_b = self.a.clone().lu().solve(&self.b)?;
        Some(&self.d - &self.c * a_inv_b)
    }

    /// Frequency response C (jωI − A)⁻¹ B + D of the first input/output pair.
    pub fn frequency_response(&self, omega: f64) -> Option<Complex<f64>> {
        self.frequency_response_with_rate(&DMatrix::zeros(self.order(), 1), 0.0, omega)
    }

    /// Frequency response C (jωI − A)⁻¹ (B + jωE) + D + jωF of the first
    /// input/output pair, for a model ẋ = Ax + Bu + Eu̇, y = Cx + Du + Fu̇
    /// (`e`: n×1, `f`: the scalar F; see [`road_to_position_rate`]).
    pub fn frequency_response_with_rate(&self, e: &DMatrix<f64>, f: f64, omega: f64) -> Option<Complex<f64>> {
        let n = self.order();
        let jw_a = DMatrix::from_fn(n, n, |i, j| Complex::new(-self.a[(i, j)], if i == j { omega } else { 0.0 }));
        let b = DMatrix::from_fn(n, 1, |i, _| Complex::new(self.b[(i, 0)], omega * e[(i, 0)]));
        let x = jw_a.lu().solve(&b)?;
        let c = self.c.row(0).map(|v| Complex::new(v, 0.0));
        Some((c * x)[(0, 0)] + Complex::new(self.d[(0, 0)], omega * f))
    }

    /// Phase of `g` = G(jω) in radians, continuous in ω from arg G(0).
    ///
    /// arg G = arg N(jω) − Σ arg(jω − λᵢ) with N = G·Π(jω − λᵢ): for a stable
    /// system each arg(jω − λᵢ) lies in (−90°, 90°) and is continuous, so the
    /// pole phase needs no unwrapping; N's phase is taken as its principal
    /// value, which is exact while N's zeros are in the left half-plane and
    /// at most two (here N ∝ c_R + d_R·s for the wheel and ∝ (c_A + d_A·s)·
    /// (c_R + d_R·s) for the body). Unstable systems get the principal arg G.
    pub fn continuous_phase(&self, g: Complex<f64>, omega: f64) -> f64 {
        let ev = self.eigenvalues();
        if !ev.iter().all(|l| l.re < 0.0) {
            return libm::atan2(g.im, g.re);
        }
        let jw = Complex::new(0.0, omega);
        let numerator = ev.iter().fold(g, |acc, l| acc * (jw - l));
        libm::atan2(numerator.im, numerator.re) - ev.iter().map(|l| libm::atan2(omega - l.im, -l.re)).sum::<f64>()
    }
}

/// The states and the output of the road→position system, in the numbering
/// of the full model: the wheel [y_R, v_R] → y_R when the body is fixed,
/// all four states → y_A otherwise.
pub fn road_to_position_selection(p: &Parameters) -> (&'static [usize], usize) {
    if p.body_fixed { (&[st::Y_R, st::V_R], out::Y_R) } else { (&[st::Y_A, st::V_A, st::Y_R, st::V_R], out::Y_A) }
}

/// The input-rate terms of the road→position system: the column E (n×1) in
/// ẋ = Ax + B·y_S + E·ẏ_S and the scalar F in y = Cx + D·y_S + F·ẏ_S. They
/// carry the tyre damper d_R and are zero when d_R = 0 (the seed, the
/// defaults); [`LinearSystem`] itself holds only A, B, C, D.
pub fn road_to_position_rate(p: &Parameters) -> (DMatrix<f64>, f64) {
    let ss = StateSpace::new(p);
    let (states, output) = road_to_position_selection(p);
    (DMatrix::from_fn(states.len(), 1, |i, _| ss.e[(states[i], inp::Y_S)]), ss.f[(output, inp::Y_S)])
}

/// Numerical rank by singular values (relative tolerance).
pub fn rank(m: &DMatrix<f64>) -> usize {
    let sv = m.clone().svd(false, false).singular_values;
    let max = sv.iter().fold(0.0_f64, |a, &b| a.max(b));
    let tol = max * (m.nrows().max(m.ncols()) as f64) * f64::EPSILON;
    sv.iter().filter(|&&s| s > tol).count()
}

/// Singular values, largest first.
pub fn singular_values(m: &DMatrix<f64>) -> Vec<f64> {
    let mut sv: Vec<f64> = m.clone().svd(false, false).singular_values.iter().copied().collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    sv
}

/// Modes from a list of eigenvalues (one per eigenvalue with Im λ ≥ 0).
pub fn modes_of(eigenvalues: &[Complex<f64>]) -> Vec<Mode> {
    eigenvalues
        .iter()
        .filter(|l| l.im >= 0.0)
        .map(|&lambda| {
            let omega_n = libm::hypot(lambda.re, lambda.im);
            Mode { lambda, omega_n, zeta: if omega_n > 0.0 { -lambda.re / omega_n } else { 1.0 } }
        })
        .collect()
}

/// Stability of m·ÿ + d·ẏ + c·y = k(t) by the Hurwitz criterion for
/// λ² + (d/m)λ + c/m: stable iff d/m > 0 and c/m > 0. (The seed's eq. 24/25
/// are not stability conditions: eq. 24 only says the roots are complex.)
pub fn second_order_is_stable(m: f64, d: f64, c: f64) -> bool {
    d / m > 0.0 && c / m > 0.0
}

/// Leading principal minors Δ₁ … Δₙ of the Hurwitz matrix of the polynomial
/// a₀sⁿ + a₁sⁿ⁻¹ + … + aₙ (coefficients highest power first),
/// H_ij = a_{2j−i} (1-based, a_k = 0 outside 0 … n). With a₀ > 0 all roots
/// have Re s < 0 iff every Δₖ > 0 (Routh–Hurwitz); for λ² + (d/m)λ + c/m
/// the minors are d/m and (d/m)(c/m), i.e. d/m > 0 and c/m > 0.
pub fn hurwitz_minors(coeffs: &[f64]) -> Vec<f64> {
    let n = coeffs.len().saturating_sub(1);
    let a = |k: isize| if (0..=n as isize).contains(&k) { coeffs[k as usize] } else { 0.0 };
    let h = DMatrix::from_fn(n, n, |i, j| a(2 * (j as isize + 1) - (i as isize + 1)));
    (1..=n).map(|k| h.view((0, 0), (k, k)).into_owned().determinant()).collect()
}

/// Routh–Hurwitz: a₀ > 0 and every Hurwitz minor > 0 (see [`hurwitz_minors`]).
pub fn hurwitz_stable(coeffs: &[f64]) -> bool {
    coeffs.first().is_some_and(|&a0| a0 > 0.0) && hurwitz_minors(coeffs).iter().all(|&m| m > 0.0)
}

/// Closed-form response from rest of m·ÿ + d·ẏ + c·y = k·1(t) at time t:
/// returns (y, ẏ). Covers under-, critically and over-damped cases.
pub fn step_response_1dof(m: f64, d: f64, c: f64, k: f64, t: f64) -> (f64, f64) {
    let y_ss = k / c;
    let sigma = d / (2.0 * m);
    let w0sq = c / m;
    let disc = sigma * sigma - w0sq;
    if disc < 0.0 {
        let wd = (-disc).sqrt();
        let e = libm::exp(-sigma * t);
        let (s, co) = libm::sincos(wd * t);
        (y_ss * (1.0 - e * (co + sigma / wd * s)), y_ss * e * (w0sq / wd) * s)
    } else if disc == 0.0 {
        let e = libm::exp(-sigma * t);
        (y_ss * (1.0 - (1.0 + sigma * t) * e), y_ss * sigma * sigma * t * e)
    } else {
        let r = disc.sqrt();
        let (r1, r2) = (-sigma + r, -sigma - r);
        let (e1, e2) = (libm::exp(r1 * t), libm::exp(r2 * t));
        (y_ss * (1.0 + (r2 * e1 - r1 * e2) / (r1 - r2)), y_ss * r1 * r2 * (e1 - e2) / (r1 - r2))
    }
}

/// Closed-form response from rest of m·ÿ + d·ẏ + c·y = k·t (under-damped):
/// returns (y, ẏ).
pub fn ramp_response_1dof(m: f64, d: f64, c: f64, k: f64, t: f64) -> (f64, f64) {
    let g = k / c;
    let tau = d / c;
    let sigma = d / (2.0 * m);
    let wd = (c / m - sigma * sigma).sqrt();
    let (a, b) = (g * tau, g * (sigma * tau - 1.0) / wd);
    let e = libm::exp(-sigma * t);
    let (s, co) = libm::sincos(wd * t);
    let y = g * (t - tau) + e * (a * co + b * s);
    let v = g + e * ((-sigma * a + wd * b) * co + (-sigma * b - wd * a) * s);
    (y, v)
}

/// Characteristic polynomial det(s²M + sD + K) of the free 2-DOF car,
/// coefficients from s⁴ down to s⁰ — derived by hand, independent of A.
pub fn characteristic_polynomial_2dof(p: &Parameters) -> [f64; 5] {
    let body = [p.m_A, p.d_A, p.c_A];
    let wheel = [p.m_R, p.d_A + p.d_R, p.c_A + p.c_R];
    let coupling = [p.d_A, p.c_A];
    let mut poly = [0.0; 5];
    for (i, a) in body.iter().enumerate() {
        for (j, b) in wheel.iter().enumerate() {
            poly[i + j] += a * b;
        }
    }
    // − (d_A s + c_A)²  occupies s², s¹, s⁰.
    poly[2] -= coupling[0] * coupling[0];
    poly[3] -= 2.0 * coupling[0] * coupling[1];
    poly[4] -= coupling[1] * coupling[1];
    poly
}

/// All complex roots of a polynomial (coefficients highest power first) by
/// the Durand–Kerner iteration, polished until the update stalls.
pub fn polynomial_roots(coeffs: &[f64]) -> Vec<Complex<f64>> {
    let n = coeffs.len().saturating_sub(1);
    if n == 0 || coeffs[0] == 0.0 {
        return Vec::new();
    }
    let monic: Vec<f64> = coeffs.iter().map(|c| c / coeffs[0]).collect();
    let eval = |z: Complex<f64>| monic.iter().fold(Complex::new(0.0, 0.0), |acc, &c| acc * z + c);
    // Cauchy bound for the starting circle.
    let radius = 1.0 + monic[1..].iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    let seed = Complex::new(0.4, 0.9);
    let mut z: Vec<Complex<f64>> = (0..n).map(|k| seed.powu(k as u32) * radius).collect();
    for _ in 0..500 {
        let mut delta: f64 = 0.0;
        for i in 0..n {
            let denom = (0..n).filter(|&j| j != i).fold(Complex::new(1.0, 0.0), |acc, j| acc * (z[i] - z[j]));
            let step = eval(z[i]) / denom;
            z[i] -= step;
            delta = delta.max(libm::hypot(step.re, step.im) / libm::hypot(z[i].re, z[i].im).max(1e-300));
        }
        if delta < 1e-15 {
            break;
        }
    }
    z.sort_by(|x, y| y.im.total_cmp(&x.im).then(x.re.total_cmp(&y.re)));
    z
}

/// Solve the Lyapunov equation AᵀP + PA = −Q for P (Kronecker form,
/// symmetrized); None if the linear system is singular.
pub fn lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let at = a.transpose();
    let eye = DMatrix::<f64>::identity(n, n);
    // Column-major vec: vec(AᵀP) = (I ⊗ Aᵀ) vec P, vec(PA) = (Aᵀ ⊗ I) vec P.
    let k = eye.kronecker(&at) + at.kronecker(&eye);
    let rhs = -DVector::from_column_slice(q.as_slice());
    let x = k.lu().solve(&rhs)?;
    let p = DMatrix::from_column_slice(n, n, x.as_slice());
    Some((&p + p.transpose()) * 0.5)
}

/// The largest value of a step response.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    /// Output at the peak.
    pub value: f64,
    /// Time of the peak \[s\].
    pub time: f64,
}

/// Metrics of a step response y(t) → y_ss.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepMetrics {
    /// Final value y_ss (the DC gain times the step height).
    pub final_value: f64,
    /// The maximum, if the response overshoots y_ss (None: it approaches
    /// y_ss from below and the supremum y_ss is never reached).
    pub peak: Option<Peak>,
    /// (peak − y_ss)/|y_ss| in percent; 0 without overshoot.
    pub overshoot_percent: f64,
    /// Settling time: the last time |y − y_ss| = band·|y_ss| \[s\] (None if
    /// it could not be established).
    pub settling_time: Option<f64>,
    /// The settling band as a fraction of |y_ss| (0.02 for the 2 % time).
    pub band: f64,
}

/// [`StepMetrics`] computed from the exact response, with how they were found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepScan {
    /// The metrics.
    pub metrics: StepMetrics,
    /// Grid on which the exact response was sampled \[s\].
    pub grid_step: f64,
    /// The scan ended here \[s\]: from this time on the response provably stays
    /// in the band and below the peak (if `certified`).
    pub scanned_until: f64,
    /// Whether the Lyapunov bound closed the scan before the step limit.
    pub certified: bool,
    /// Estimated uncertainty of the peak time \[s\]: the larger of the last
    /// Newton step and [`SOLUTION_ACCURACY`]·max|λ|·|y_ss| / |ÿ(t_p)|.
    pub peak_time_tolerance: f64,
    /// Estimated uncertainty of the settling time \[s\]: the larger of the
    /// final bisection half-bracket and [`SOLUTION_ACCURACY`]·|y_ss| / |ẏ(t_s)|.
    pub settling_time_tolerance: f64,
}

/// Why step metrics could not be computed.
#[derive(Clone, Debug, PartialEq)]
pub enum StepMetricsError {
    /// A parameter breaks its rule.
    Param(ParamError),
    /// band must be in (0, 1) and the grid step finite and > 0.
    BadArgument(&'static str),
    /// Some eigenvalue has Re λ ≥ 0: there is no final value to settle to.
    NotAsymptoticallyStable {
        /// max Re λ.
        max_real_part: f64,
    },
    /// The exact solver refused a step.
    Solver(SolverError),
}

impl fmt::Display for StepMetricsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Param(e) => write!(f, "{e}"),
            Self::BadArgument(what) => write!(f, "{what}"),
            Self::NotAsymptoticallyStable { max_real_part } => {
                write!(f, "not asymptotically stable (max Re λ = {max_real_part}): the step response does not settle")
            }
            Self::Solver(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for StepMetricsError {}

impl From<SolverError> for StepMetricsError {
    fn from(e: SolverError) -> Self {
        Self::Solver(e)
    }
}

/// Grid step used by [`road_step_metrics`] unless the modes need a finer one \[s\].
pub const STEP_GRID: f64 = 1e-4;

/// Longest scan of [`road_step_metrics`], in grid steps.
pub const MAX_SCAN_STEPS: usize = 20_000_000;

/// Relative accuracy assumed for the exact solution in the uncertainty
/// estimates of [`StepScan`] (the solver's tests find ≤ 1e-14).
pub const SOLUTION_ACCURACY: f64 = 1e-14;

/// Overshoot below this fraction of |y_ss| counts as none.
pub const OVERSHOOT_TOLERANCE: f64 = 1e-9;

/// Exact state of the road→position model after a unit road step y_S = 1(t)
/// at time t ≥ 0: the tyre damper's impulse d_R·δ(t) sets x(0+) = E·1, then
/// the input is held and one matrix exponential gives x(t).
pub fn road_step_state(p: &Parameters, t: f64) -> Result<State, SolverError> {
    let ss = StateSpace::new(p);
    let u = Input::new(1.0, 0.0, 0.0, 0.0);
    let x0 = ss.e * u;
    if t == 0.0 { Ok(x0) } else { Ok(Discretization::new(&ss, t)?.step(&x0, &u)) }
}

/// Exact road→position output (y_R when the body is fixed, y_A otherwise)
/// at time t after a unit road step.
pub fn road_step_response(p: &Parameters, t: f64) -> Result<f64, SolverError> {
    let ss = StateSpace::new(p);
    let (_, o) = road_to_position_selection(p);
    Ok(ss.output(&road_step_state(p, t)?, &Input::new(1.0, 0.0, 0.0, 0.0), &Input::zeros())[o])
}

/// Peak, overshoot and settling time of the road→position response to a unit
/// road step y_S = 1(t), from the exact solution.
///
/// The response is stepped exactly ([`Solver`], matrix exponential) on a grid
/// of `grid_step` (made finer if a mode needs it: at most π/(50·max|λ|)).
/// The largest sample's time is refined by Newton's method on ẏ = 0 with the
/// exact ẏ, ÿ of the model at exactly discretized sub-steps; the last sample
/// outside the band is refined by bisecting the band crossing to a few ulps.
/// The scan stops once a Lyapunov bound (AᵀP + PA = −I, |y − y_ss|² ≤
/// C P⁻¹ Cᵀ · eᵀPe, non-increasing) proves the response stays in the band and
/// below the peak found, so the metrics are the global ones.
pub fn road_step_metrics(p: &Parameters, band: f64, grid_step: f64) -> Result<StepScan, StepMetricsError> {
    if !(band > 0.0 && band < 1.0) {
        return Err(StepMetricsError::BadArgument("the settling band must be in (0, 1)"));
    }
    if !(grid_step.is_finite() && grid_step > 0.0) {
        return Err(StepMetricsError::BadArgument("the grid step must be finite and > 0"));
    }
    p.validate().map_err(StepMetricsError::Param)?;
    let sys = LinearSystem::road_to_position(p);
    let ev = sys.eigenvalues();
    let max_real_part = ev.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
    let unstable = StepMetricsError::NotAsymptoticallyStable { max_real_part };
    // Re λ within rounding of 0 (an undamped mode) does not decay either.
    let omega_max = ev.iter().map(|l| libm::hypot(l.re, l.im)).fold(0.0, f64::max);
    if max_real_part >= -1e-12 * omega_max {
        return Err(unstable);
    }
    let y_ss = sys.dc_gain().ok_or(unstable.clone())?[(0, 0)];
    let n = sys.order();
    let lyap = lyapunov(&sys.a, &DMatrix::identity(n, n)).ok_or(unstable.clone())?;
    let chol = lyap.clone().cholesky().ok_or(unstable.clone())?;
    let kc = (&sys.c * chol.solve(&sys.c.transpose()))[(0, 0)];
    let x_ss = -sys.a.clone().lu().solve(&sys.b).ok_or(unstable)?;
    let (states, o) = road_to_position_selection(p);
    let bound = |x: &[f64; NX]| {
        let mut e = [0.0; NX];
        for (i, &s) in states.iter().enumerate() {
            e[i] = x[s] - x_ss[(i, 0)];
        }
        let v: f64 = (0..n).map(|i| e[i] * (0..n).map(|j| lyap[(i, j)] * e[j]).sum::<f64>()).sum();
        (kc * v).max(0.0).sqrt()
    };

    let h = grid_step.min(std::f64::consts::PI / (50.0 * omega_max));
    let mut solver = Solver::new(p);
    let ss = *solver.model();
    let u = Input::new(1.0, 0.0, 0.0, 0.0);
    let du = Input::zeros();
    let y_of = |x: &State| ss.output(x, &u, &du)[o];
    // Exact state a time τ ≥ 0 after `base`, inputs held.
    let after = |base: &State, tau: f64| -> Result<State, SolverError> {
        if tau == 0.0 { Ok(*base) } else { Ok(Discretization::new(&ss, tau)?.step(base, &u)) }
    };
    let band_abs = band * y_ss.abs();
    let tol = OVERSHOOT_TOLERANCE * y_ss.abs();

    // The grid loop is the solver's step x ← x + ((Φ − I)x + Γu) on plain
    // arrays, so that long scans stay cheap in unoptimized builds too.
    let disc = *solver.discretization(h, 0.0)?.0;
    let gu = disc.gamma * u;
    let phi_m: [[f64; NX]; NX] = std::array::from_fn(|i| std::array::from_fn(|j| disc.phi_minus_i[(i, j)]));
    let gamma_u: [f64; NX] = std::array::from_fn(|i| gu[i]);
    let c_o: [f64; NX] = std::array::from_fn(|j| ss.c[(o, j)]);
    let y_offset = y_of(&State::zeros());
    let y_arr = |x: &[f64; NX]| c_o.iter().zip(x).map(|(c, x)| c * x).sum::<f64>() + y_offset;
    let to_state = |x: &[f64; NX]| State::from_column_slice(x);

    // The tyre damper's impulse d_R·δ(t) at the step: x(0+) = E·1.
    let x0 = ss.e * u;
    let mut x: [f64; NX] = std::array::from_fn(|i| x0[i]);
    // (value, index, state one sample before)
    let mut best = (y_arr(&x), 0usize, x);
    // (index, state) of the last sample outside the band
    let mut last_out = ((y_arr(&x) - y_ss).abs() > band_abs).then_some((0usize, x));
    let mut k = 0usize;
    let certified = loop {
        let b = bound(&x);
        if b <= band_abs && b < (best.0 - y_ss).max(tol) {
            break true;
        }
        if k >= MAX_SCAN_STEPS {
            break false;
        }
        let prev = x;
        for (i, xi) in x.iter_mut().enumerate() {
            *xi += (0..NX).map(|j| phi_m[i][j] * prev[j]).sum::<f64>() + gamma_u[i];
        }
        k += 1;
        let y = y_arr(&x);
        if y > best.0 {
            best = (y, k, prev);
        }
        if (y - y_ss).abs() > band_abs {
            last_out = Some((k, x));
        }
    };
    let best = (best.0, best.1, to_state(&best.2));
    let last_out = last_out.map(|(j, xj)| (j, to_state(&xj)));

    let mut peak = None;
    let mut peak_time_tolerance = 0.0;
    if best.0 - y_ss > tol && best.1 > 0 {
        // Newton on ẏ(τ) = 0 from the sample before the largest one.
        let t0 = (best.1 - 1) as f64 * h;
        let (mut tau, mut value, mut curvature) = (h, best.0, f64::NAN);
        for _ in 0..50 {
            let xt = after(&best.2, tau)?;
            let rate = ss.output_rate(&xt, &[u, du, Input::zeros()])[o];
            let acc = ss.output_acceleration(&xt, &[u, du, Input::zeros(), Input::zeros()])[o];
            if acc.is_nan() || acc >= 0.0 {
                break;
            }
            curvature = acc;
            let next = (tau - rate / acc).clamp(0.0, 2.0 * h);
            peak_time_tolerance = (next - tau).abs();
            tau = next;
            if peak_time_tolerance <= 4.0 * f64::EPSILON * (t0 + tau) {
                break;
            }
        }
        let refined = y_of(&after(&best.2, tau)?);
        if refined >= value {
            value = refined;
            peak_time_tolerance = peak_time_tolerance.max(SOLUTION_ACCURACY * omega_max * y_ss.abs() / curvature.abs());
        } else {
            tau = h;
            peak_time_tolerance = h;
        }
        peak = Some(Peak { value, time: t0 + tau });
    }
    let overshoot_percent = peak.map_or(0.0, |pk| 100.0 * (pk.value - y_ss) / y_ss.abs());

    let mut settling_time = None;
    let mut settling_time_tolerance = 0.0;
    if let Some((j, xj)) = last_out.filter(|&(j, _)| certified && j < k) {
        // |y − y_ss| > band at t_j and ≤ band at t_{j+1}: bisect the crossing.
        let t0 = j as f64 * h;
        let (mut lo, mut hi) = (0.0, h);
        while hi - lo > 4.0 * f64::EPSILON * (t0 + h) {
            let mid = 0.5 * (lo + hi);
            if (y_of(&after(&xj, mid)?) - y_ss).abs() > band_abs {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let tau = 0.5 * (lo + hi);
        let slope = ss.output_rate(&after(&xj, tau)?, &[u, du, du])[o];
        settling_time = Some(t0 + tau);
        settling_time_tolerance = (0.5 * (hi - lo)).max(SOLUTION_ACCURACY * y_ss.abs() / slope.abs());
    } else if last_out.is_none() {
        settling_time = Some(0.0);
    }

    Ok(StepScan {
        metrics: StepMetrics { final_value: y_ss, peak, overshoot_percent, settling_time, band },
        grid_step: h,
        scanned_until: k as f64 * h,
        certified,
        peak_time_tolerance,
        settling_time_tolerance,
    })
}

/// Closed-form step metrics of m·ÿ + d·ẏ + c·y = k·1(t) (None unless
/// m, d, c > 0, i.e. asymptotically stable).
///
/// Under-damped (σ = d/2m, ω_d = √(c/m − σ²)): peak at t_p = π/ω_d with
/// overshoot e^{−σπ/ω_d}; the error 1 − y/y_ss = e^{−σt}(cos ω_d t +
/// (σ/ω_d) sin ω_d t) has its extrema ±e^{−σ jπ/ω_d} at t = jπ/ω_d, so the
/// settling time lies after the last extremum outside the band and before
/// the next zero of the error, where |error| decreases: found by bisection.
/// Critically and over-damped: no overshoot, the error decreases
/// monotonically; bisection on [`step_response_1dof`].
pub fn step_metrics_1dof(m: f64, d: f64, c: f64, k: f64, band: f64) -> Option<StepMetrics> {
    if !(m > 0.0 && d > 0.0 && c > 0.0 && band > 0.0 && band < 1.0) {
        return None;
    }
    let y_ss = k / c;
    let sigma = d / (2.0 * m);
    let disc = c / m - sigma * sigma;
    let bisect = |mut lo: f64, mut hi: f64, outside: &dyn Fn(f64) -> bool| {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if outside(mid) { lo = mid } else { hi = mid }
        }
        0.5 * (lo + hi)
    };
    if disc > 0.0 {
        let wd = disc.sqrt();
        let pi = std::f64::consts::PI;
        let decay = sigma * pi / wd;
        let os = libm::exp(-decay);
        let j = ((libm::log(1.0 / band) / decay).ceil() - 1.0).max(0.0);
        let t_ext = j * pi / wd;
        let t_zero = (j * pi + pi / 2.0 + libm::atan(sigma / wd)) / wd;
        let err = |t: f64| libm::exp(-sigma * t) * (libm::cos(wd * t) + sigma / wd * libm::sin(wd * t));
        let ts = bisect(t_ext, t_zero, &|t| err(t).abs() > band);
        Some(StepMetrics {
            final_value: y_ss,
            peak: Some(Peak { value: y_ss * (1.0 + os), time: pi / wd }),
            overshoot_percent: 100.0 * os,
            settling_time: Some(ts),
            band,
        })
    } else {
        let err = |t: f64| 1.0 - step_response_1dof(m, d, c, c, t).0;
        let mut hi = 1.0 / sigma;
        while err(hi) > band {
            hi *= 2.0;
        }
        let ts = bisect(0.0, hi, &|t| err(t) > band);
        Some(StepMetrics { final_value: y_ss, peak: None, overshoot_percent: 0.0, settling_time: Some(ts), band })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seed() -> LinearSystem {
        LinearSystem::road_to_position(&Parameters::seed())
    }

    #[test]
    fn seed_matrices_are_eq_9_and_10() {
        let s = seed();
        assert_eq!(s.a, DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -500.0, -18.75]));
        assert_eq!(s.b, DMatrix::from_row_slice(2, 1, &[0.0, 450.0]));
        assert_eq!(s.c, DMatrix::from_row_slice(1, 2, &[1.0, 0.0]), "C is a row");
        assert_eq!(s.d[(0, 0)], 0.0);
    }

    #[test]
    fn full_system_is_the_state_space_and_holds_the_fixed_body() {
        let p = Parameters::seed();
        let ss = StateSpace::new(&p);
        let full = LinearSystem::full(&p);
        assert_eq!(
            (full.a.shape(), full.b.shape(), full.c.shape(), full.d.shape()),
            ((NX, NX), (NX, NU), (NY, NX), (NY, NU))
        );
        assert!(
            full.a.iter().zip(ss.a.iter()).all(|(x, y)| x == y) && full.c.iter().zip(ss.c.iter()).all(|(x, y)| x == y)
        );
        // The held body adds a double eigenvalue 0 to the wheel's pair.
        let ev = full.eigenvalues();
        assert_eq!(ev.iter().filter(|l| l.norm() == 0.0).count(), 2, "{ev:?}");
        let wheel = seed().eigenvalues();
        assert!(wheel.iter().all(|w| ev.iter().any(|l| (l - w).norm() < 1e-12)));
    }

    #[test]
    fn seed_eigenvalues_and_dc_gain() {
        let s = seed();
        let ev = s.eigenvalues();
        let wd = (500.0_f64 - 9.375 * 9.375).sqrt();
        assert!((ev[0] - Complex::new(-9.375, wd)).norm() < 1e-12, "{ev:?}");
        assert!((ev[1] - Complex::new(-9.375, -wd)).norm() < 1e-12, "{ev:?}");
        assert!((wd - 20.3005).abs() < 5e-5);
        assert!((s.dc_gain().unwrap()[(0, 0)] - 0.9).abs() < 1e-14);
        assert!(s.is_stable());
        let m = s.modes();
        assert_eq!(m.len(), 1);
        assert!((m[0].omega_n - 500.0_f64.sqrt()).abs() < 1e-12);
        assert!((m[0].zeta - 18.75 / (2.0 * 500.0_f64.sqrt())).abs() < 1e-12);
    }

    #[test]
    fn seed_controllability_and_observability() {
        let s = seed();
        let co = s.controllability();
        // AB = [c_R/m, −d·c_R/m²]: the seed drops the minus sign.
        let (m, d, c_r) = (80.0, 1500.0, 36000.0);
        assert_eq!(co, DMatrix::from_row_slice(2, 2, &[0.0, c_r / m, c_r / m, -d * c_r / (m * m)]));
        assert_eq!(rank(&co), 2);
        let o = s.observability();
        assert_eq!(o, DMatrix::identity(2, 2));
        assert_eq!(rank(&o), 2);
        assert_eq!(rank(&DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0])), 1);
    }

    #[test]
    fn hurwitz_criterion_not_the_seeds_eq_24() {
        assert!(second_order_is_stable(80.0, 1500.0, 40000.0));
        // Over-damped but stable: violates eq. 24, still stable.
        assert!(second_order_is_stable(80.0, 1e5, 40000.0));
        assert!(LinearSystem::road_to_position(&Parameters { d_A: 1e5, ..Parameters::seed() }).is_stable());
        assert!(!second_order_is_stable(80.0, -10.0, 40000.0));
        assert!(!second_order_is_stable(80.0, 10.0, -40000.0));
    }

    #[test]
    fn default_car_modes_two_independent_ways() {
        let p = Parameters::default();
        let sys = LinearSystem::road_to_position(&p);
        let from_a = sys.modes();
        let roots = polynomial_roots(&characteristic_polynomial_2dof(&p));
        let poly = characteristic_polynomial_2dof(&p);
        for r in &roots {
            let val = poly.iter().fold(Complex::new(0.0, 0.0), |acc, &c| acc * r + c);
            assert!(val.norm() <= 1e-9 * poly[4].abs(), "p({r}) = {val}");
        }
        let from_poly = modes_of(&roots);
        assert_eq!(from_a.len(), 2);
        assert_eq!(from_poly.len(), 2);
        let mut a_sorted = from_a.clone();
        let mut p_sorted = from_poly.clone();
        a_sorted.sort_by(|x, y| x.omega_n.total_cmp(&y.omega_n));
        p_sorted.sort_by(|x, y| x.omega_n.total_cmp(&y.omega_n));
        for (x, y) in a_sorted.iter().zip(&p_sorted) {
            assert!((x.omega_n - y.omega_n).abs() <= 1e-9 * y.omega_n, "{x:?} vs {y:?}");
            assert!((x.zeta - y.zeta).abs() <= 1e-9, "{x:?} vs {y:?}");
        }
        // Body bounce near 1.2 Hz, wheel hop near 11 Hz for this car.
        let f = |m: &Mode| m.omega_n / (2.0 * std::f64::consts::PI);
        assert!((1.0..1.5).contains(&f(&a_sorted[0])), "{}", f(&a_sorted[0]));
        assert!((10.0..13.0).contains(&f(&a_sorted[1])), "{}", f(&a_sorted[1]));
    }

    #[test]
    fn frequency_response_of_the_seed() {
        let s = seed();
        for w in [1.0, 50.0, 100.0] {
            let g = s.frequency_response(w).unwrap();
            let expected = Complex::new(36000.0 / 80.0, 0.0) / Complex::new(500.0 - w * w, 18.75 * w);
            assert!((g - expected).norm() < 1e-14 * expected.norm().max(1.0), "{w}: {g} vs {expected}");
        }
    }

    #[test]
    fn closed_form_satisfies_the_ode() {
        for (m, d, c) in [(80.0, 1500.0, 40000.0), (1.0, 2.0, 1.0), (1.0, 10.0, 1.0)] {
            let k = 3.0;
            let h = 1e-5;
            for &t in &[0.01, 0.1, 0.7] {
                let (y, v) = step_response_1dof(m, d, c, k, t);
                let (yp, vp) = step_response_1dof(m, d, c, k, t + h);
                let (ym, vm) = step_response_1dof(m, d, c, k, t - h);
                assert!(((yp - ym) / (2.0 * h) - v).abs() < 1e-6 * (1.0 + v.abs()));
                let acc = (vp - vm) / (2.0 * h);
                assert!((m * acc + d * v + c * y - k).abs() < 1e-4 * k.max(c * y.abs()));
            }
            assert_eq!(step_response_1dof(m, d, c, k, 0.0), (0.0, 0.0));
        }
    }

    /// σ, ω_d of the seed wheel.
    fn seed_sigma_wd() -> (f64, f64) {
        let sigma = 1500.0 / (2.0 * 80.0);
        (sigma, (500.0_f64 - sigma * sigma).sqrt())
    }

    #[test]
    fn seed_step_metrics_match_the_closed_form() {
        let scan = road_step_metrics(&Parameters::seed(), 0.02, STEP_GRID).unwrap();
        let m = scan.metrics;
        let (sigma, wd) = seed_sigma_wd();
        let pi = std::f64::consts::PI;
        let os = (-sigma * pi / wd).exp();
        assert!(scan.certified);
        assert_eq!(scan.grid_step, STEP_GRID);
        assert!((m.final_value - 0.9).abs() < 1e-14);
        let peak = m.peak.unwrap();
        assert!((peak.time - pi / wd).abs() < 1e-12, "t_p {} vs π/ω_d {}", peak.time, pi / wd);
        assert!((peak.value - 0.9 * (1.0 + os)).abs() < 1e-13, "{} vs {}", peak.value, 0.9 * (1.0 + os));
        assert!((m.overshoot_percent - 100.0 * os).abs() < 1e-11, "{} vs {}", m.overshoot_percent, 100.0 * os);
        assert!(scan.peak_time_tolerance < 1e-13 && scan.settling_time_tolerance < 1e-13, "{scan:?}");

        let cf = step_metrics_1dof(80.0, 1500.0, 40000.0, 36000.0, 0.02).unwrap();
        assert!((cf.peak.unwrap().time - pi / wd).abs() < 1e-15);
        assert!((cf.overshoot_percent - 100.0 * os).abs() < 1e-12);
        let ts = m.settling_time.unwrap();
        let ts_cf = cf.settling_time.unwrap();
        assert!((ts - ts_cf).abs() < 1e-12, "t_s {ts} vs closed form {ts_cf}");
        // The last band exit follows the second error extremum (5.5 % at
        // 2π/ω_d); the third (1.3 %) is inside. 4/σ is only the envelope estimate.
        assert!(ts > 2.0 * pi / wd && ts < 3.0 * pi / wd, "{ts}");
        assert!((ts - 4.0 / sigma).abs() < 0.15, "{ts} vs 4/σ = {}", 4.0 / sigma);
        // At t_s the error is exactly 2 %, and never more afterwards.
        let err = |t: f64| (1.0 - step_response_1dof(80.0, 1500.0, 40000.0, 40000.0, t).0).abs();
        assert!((err(ts) - 0.02).abs() < 1e-12, "{}", err(ts));
        assert!((1..=20000).all(|i| err(ts + i as f64 * 1e-4) <= 0.02));
        assert!(err(ts - 1e-6) > 0.02);
    }

    #[test]
    fn over_damped_step_has_no_overshoot() {
        let p = Parameters { d_A: 1e5, ..Parameters::seed() };
        let scan = road_step_metrics(&p, 0.02, STEP_GRID).unwrap();
        let cf = step_metrics_1dof(80.0, 1e5, 40000.0, 36000.0, 0.02).unwrap();
        assert!(scan.certified);
        assert_eq!((scan.metrics.peak, scan.metrics.overshoot_percent), (None, 0.0));
        assert_eq!((cf.peak, cf.overshoot_percent), (None, 0.0));
        let (ts, ts_cf) = (scan.metrics.settling_time.unwrap(), cf.settling_time.unwrap());
        assert!((ts - ts_cf).abs() < 1e-10 * ts_cf, "{ts} vs {ts_cf}");
        // Dominated by the slow root ≈ −c/d: ln(50)·d/c ≈ 9.8 s.
        assert!((ts - 50.0_f64.ln() * 1e5 / 40000.0).abs() < 0.1, "{ts}");
    }

    #[test]
    fn default_car_step_metrics_against_a_dense_scan() {
        // Brute force: the exact response sampled every 1e-5 s.
        let p = Parameters::default();
        let scan = road_step_metrics(&p, 0.02, STEP_GRID).unwrap();
        assert!(scan.certified);
        let m = scan.metrics;
        assert!((m.final_value - 1.0).abs() < 1e-12, "body follows the road: {}", m.final_value);
        let mut solver = Solver::new(&p);
        let (h, u) = (1e-5, Input::new(1.0, 0.0, 0.0, 0.0));
        let mut x = State::zeros();
        let (mut peak, mut t_peak, mut last_out) = (f64::NEG_INFINITY, 0.0, 0.0);
        for k in 1..=(scan.scanned_until / h) as usize + 1000 {
            x = solver.step(&x, &u, h).unwrap();
            let t = k as f64 * h;
            if x[st::Y_A] > peak {
                (peak, t_peak) = (x[st::Y_A], t);
            }
            if (x[st::Y_A] - 1.0).abs() > 0.02 {
                last_out = t;
            }
        }
        let pk = m.peak.unwrap();
        assert!(pk.value >= peak && pk.value - peak < 1e-9, "{pk:?} vs {peak}");
        assert!((pk.time - t_peak).abs() <= h, "{pk:?} vs {t_peak}");
        let ts = m.settling_time.unwrap();
        assert!(ts > last_out && ts <= last_out + h, "{ts} vs {last_out}");
        assert!((road_step_response(&p, pk.time).unwrap() - pk.value).abs() < 1e-13);
    }

    #[test]
    fn tyre_damper_enters_step_and_frequency_response() {
        let p = Parameters { d_R: 400.0, ..Parameters::seed() };
        let (m, d, c, c_r, d_r) = (80.0, 1900.0, 40000.0, 36000.0, 400.0);
        let (e, f) = road_to_position_rate(&p);
        assert_eq!(e, DMatrix::from_row_slice(2, 1, &[0.0, d_r / m]));
        assert_eq!(f, 0.0);
        // Step = c_R·(unit step) + d_R·(impulse response = ẏ of the unit step).
        for t in [0.0, 0.01, 0.1, 0.3, 1.0] {
            let expected = step_response_1dof(m, d, c, c_r, t).0 + d_r * step_response_1dof(m, d, c, 1.0, t).1;
            let y = road_step_response(&p, t).unwrap();
            assert!((y - expected).abs() < 1e-13, "t = {t}: {y} vs {expected}");
        }
        let sys = LinearSystem::road_to_position(&p);
        for w in [0.0, 1.0, 50.0, 100.0] {
            let g = sys.frequency_response_with_rate(&e, f, w).unwrap();
            let expected = Complex::new(c_r, w * d_r) / Complex::new(c - m * w * w, d * w);
            assert!((g - expected).norm() < 1e-14 * expected.norm(), "{w}: {g} vs {expected}");
        }
        let scan = road_step_metrics(&p, 0.02, STEP_GRID).unwrap();
        assert!((scan.metrics.final_value - 0.9).abs() < 1e-14);
        // At the peak the closed-form slope c_R·ẏ₁ + d_R·ÿ₁ vanishes (ÿ₁ from the ODE).
        let t_p = scan.metrics.peak.unwrap().time;
        let (y1, v1) = step_response_1dof(m, d, c, 1.0, t_p);
        let slope = c_r * v1 + d_r * (1.0 - d * v1 - c * y1) / m;
        assert!(slope.abs() < 1e-10, "slope at the peak {slope}");
    }

    #[test]
    fn phase_is_continuous_past_minus_180_degrees() {
        let sys = LinearSystem::road_to_position(&Parameters::default());
        let mut prev = 0.0;
        for i in 0..=600 {
            let w = 10f64.powf(-2.0 + i as f64 / 100.0);
            let g = sys.frequency_response(w).unwrap();
            let ph = sys.continuous_phase(g, w);
            let wrapped = (ph - g.arg()) / (2.0 * std::f64::consts::PI);
            assert!((wrapped - wrapped.round()).abs() < 1e-9, "{w}: {ph} vs arg {}", g.arg());
            assert!((ph - prev).abs() < 0.2, "jump at {w}: {prev} → {ph}");
            prev = ph;
        }
        // Four poles, one zero (d_A s + c_A): the phase tends to −270°.
        assert!((prev.to_degrees() + 270.0).abs() < 1.0, "{}", prev.to_degrees());
        let seed = seed();
        let g = seed.frequency_response(50.0).unwrap();
        assert!((seed.continuous_phase(g, 50.0) - g.arg()).abs() < 1e-14);
    }

    #[test]
    fn lyapunov_solution_and_refusals() {
        let sys = LinearSystem::road_to_position(&Parameters::default());
        let q = DMatrix::identity(4, 4);
        let p = lyapunov(&sys.a, &q).unwrap();
        let residual = sys.a.transpose() * &p + &p * &sys.a + &q;
        assert!(residual.norm() < 1e-9 * p.norm(), "{residual}");
        assert!(p.clone().cholesky().is_some(), "P > 0 for a stable A");

        let undamped = Parameters { d_A: 0.0, ..Parameters::seed() };
        assert!(matches!(
            road_step_metrics(&undamped, 0.02, STEP_GRID),
            Err(StepMetricsError::NotAsymptoticallyStable { .. })
        ));
        assert!(step_metrics_1dof(80.0, 0.0, 40000.0, 36000.0, 0.02).is_none());
        assert!(matches!(
            road_step_metrics(&Parameters::seed(), 1.5, STEP_GRID),
            Err(StepMetricsError::BadArgument(_))
        ));
        assert!(matches!(road_step_metrics(&Parameters::seed(), 0.02, 0.0), Err(StepMetricsError::BadArgument(_))));
        let bad = Parameters { m_R: -1.0, ..Parameters::seed() };
        assert!(matches!(road_step_metrics(&bad, 0.02, STEP_GRID), Err(StepMetricsError::Param(_))));
    }

    #[test]
    fn hurwitz_minors_decide_stability() {
        // λ² + (d/m)λ + c/m: minors d/m and (d/m)(c/m).
        let m = hurwitz_minors(&[1.0, 18.75, 500.0]);
        assert_eq!(m, vec![18.75, 18.75 * 500.0]);
        assert!(hurwitz_stable(&[80.0, 1500.0, 40000.0]));
        assert!(!hurwitz_stable(&[80.0, -10.0, 40000.0]) && !hurwitz_stable(&[80.0, 10.0, -40000.0]));
        // The free car's quartic (hand-derived, independent of A) is Hurwitz.
        assert!(hurwitz_stable(&characteristic_polynomial_2dof(&Parameters::default())));
        // (s + 1)(s² − s + 4) = s³ + 0·s² + 3s + 4: all roots known, not stable.
        assert!(!hurwitz_stable(&[1.0, 0.0, 3.0, 4.0]));
        // (s + 1)(s + 2)(s + 3) = s³ + 6s² + 11s + 6: stable, Δ₂ = 6·11 − 6 = 60.
        let m3 = hurwitz_minors(&[1.0, 6.0, 11.0, 6.0]);
        assert!((m3[0] - 6.0).abs() < 1e-12 && (m3[1] - 60.0).abs() < 1e-12 && (m3[2] - 360.0).abs() < 1e-9, "{m3:?}");
        // Undamped (d_A = d_R = 0): the quartic's odd coefficients vanish, marginal.
        let undamped = Parameters { d_A: 0.0, ..Parameters::default() };
        assert!(!hurwitz_stable(&characteristic_polynomial_2dof(&undamped)));
    }
}
