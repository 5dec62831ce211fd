//! The exact discretization for any step size from a splitting of A that is
//! computed once per model: e^{Ah}, Ψ(h) = ∫₀ʰ e^{As} ds and
//! Ψ₂(h) = ∫₀ʰ e^{A(h−s)} s ds from a few scalar functions per step, at the
//! accuracy of the augmented-matrix exponential, for a fraction of its cost.
//!
//! **2×2 blocks.** A real 2×2 matrix M with m = tr M / 2 and q = m² − det M
//! has N = M − m·I with N² = q·I, so every analytic f(M) is c·I + s·N. For
//! the step, Z = M h = x·I + N_h with x = m h, N_h = h N, N_h² = y·I,
//! y = q h², and φ₀(Z) = e^Z, φ₁(Z) = (e^Z − I)/Z, φ₂(Z) = (φ₁(Z) − I)/Z give
//! Φ = φ₀, Ψ = h φ₁, Ψ₂ = h² φ₂. Their (c, s) are entire functions of (x, y),
//! evaluated in [`block_phis`]:
//! - for r = |x| + √|y| ≤ 0.25 (both eigenvalues of Z within that disc) by
//!   the Taylor series of φ₂ in Horner form, then φ₁ = I + Z φ₂ and
//!   φ₀ − I = Z φ₁: no cancellation for small |λh| (the expm1 of a block);
//! - otherwise from e^x, cos/sin (y < 0) or cosh/sinh (y > 0) of √|y| by the
//!   recurrences φ₁ = Z⁻¹(φ₀ − I), φ₂ = Z⁻¹(φ₁ − I), where det Z ≥ r²/2
//!   (φ₂ then rounds by about 2ε/r), or,
//!   for real eigenvalues at least half their magnitude apart, from scalar
//!   φ-functions of each eigenvalue. sin(√−y)/√−y and sinh(√y)/√y are taken
//!   without a difference, so a coincident pair (critical damping, a rigid
//!   body's Jordan block, a zero block) is no special case.
//!
//! **4×4 models.** The four eigenvalues of A are split into two pairs (the
//! complex-conjugate pairs, else the real eigenvalues in sorted order), each
//! the roots of a real quadratic p_i. A Bézout identity s₁p₁ + s₂p₂ = 1 gives
//! the spectral projectors E₁ = s₂(A)p₂(A), E₂ = I − E₁, and on range E_i, A
//! is a 2×2 block: f(A) = Σ_i (c_i E_i + s_i (A − m_i I) E_i). The four
//! matrices E_i, (A − m_i I)E_i and their products with B, E and g are kept,
//! computed in double-double and rounded once (E₁ is sensitive to the
//! factors' coefficients, and (A − m_i I)E_i is far smaller than
//! |A||E_i| for a rigid-body pair); a step size costs two [`block_phis`]
//! and a few linear combinations.
//!
//! **When the splitting is not used.** Close eigenvalues in different pairs
//! (the two modes of the car at nearly one frequency, or an overdamped car
//! whose real eigenvalues meet: [`CLOSE_REAL_PAIRS`]) make the projectors
//! large and the sums above cancel: their rounding grows with ‖E_i‖. The
//! splitting is refused, and [`Solver`](super::solver::Solver) takes the
//! augmented expm for this model, when the projectors' ∞-norm in the
//! coordinates scaled by [`Spectral::scaling`] exceeds [`MAX_PROJECTOR_NORM`], when
//! the eigenvalues cannot be computed or paired, or when the Bézout system is
//! singular.

use super::model::{NU, NX, State, StateSpace};
use super::params::Parameters;
use nalgebra::{Complex, SMatrix, Schur};

/// (c, s) of f(M) = c·I + s·N for a 2×2 block, N = M − m·I.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pair {
    /// Coefficient of I.
    pub c: f64,
    /// Coefficient of N.
    pub s: f64,
}

/// The step matrices of one 2×2 block for one h, each as a [`Pair`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockPhis {
    /// Φ = e^{Mh}.
    pub phi: Pair,
    /// Φ − I, with full relative precision for small h.
    pub phi_minus_i: Pair,
    /// Ψ = ∫₀ʰ e^{Ms} ds.
    pub psi: Pair,
    /// Ψ₂ = ∫₀ʰ e^{M(h−s)} s ds (the response to an input ramp).
    pub psi2: Pair,
}

/// 1/(j+2)! for j = 0 … 18: the Taylor coefficients of φ₂.
const PHI2_COEFFS: [f64; 19] = {
    let mut c = [0.0; 19];
    let mut f = 2.0;
    let mut j = 0;
    while j < 19 {
        c[j] = 1.0 / f;
        f *= (j + 3) as f64;
        j += 1;
    }
    c
};

/// The largest r = |x| + √|y| for which the φ₂ series truncated after the
/// term Z^K (index K − 2 here, K = 2 … 18) is accurate to 2⁻⁵⁷: the first
/// omitted term of c and of s, max(r^{K+1}, (K+1) r^K)/(K+3)!, is below it
/// (|c| ≥ 0.36, |s| ≥ 0.1 for r ≤ 1). Rounded down.
const SERIES_RADIUS: [f64; 17] = [
    1.6e-8, 1.07e-5, 2.89e-4, 2.15e-3, 8.43e-3, 2.274e-2, 4.853e-2, 8.848e-2, 0.1443, 0.2170, 0.3068, 0.4136, 0.5367,
    0.6754, 0.8288, 0.9962, 1.1765,
];

/// Within this r = |x| + √|y| the series is used; beyond it the closed
/// form, whose φ₂ = Z⁻¹(φ₁ − I) rounds by about 2ε/r (below 10ε here), costs
/// fewer instructions than the 11 and more terms the series would need.
const SERIES_LIMIT: f64 = 0.25;

/// Within this |z| the scalar φ-functions take the series (a term costs
/// one multiply-add there).
const SCALAR_SERIES_LIMIT: f64 = 1.0;

/// The number of series terms after Z⁰ for r ≤ `radius`.
const fn terms_for(radius: f64) -> usize {
    let mut k = 0;
    while k + 1 < SERIES_RADIUS.len() && radius > SERIES_RADIUS[k] {
        k += 1;
    }
    k + 2
}

/// The lowest binary exponent of r with its own entry in [`TERMS_BY_EXPONENT`].
const LOWEST_EXPONENT: i64 = -40;

/// The terms for r in [2^e, 2^(e+1)), e = [`LOWEST_EXPONENT`] … 0, at index
/// e − LOWEST_EXPONENT: the count for the binade's upper end (at most one
/// term more than r itself needs).
const TERMS_BY_EXPONENT: [u8; 41] = {
    let mut t = [0u8; 41];
    let mut i = 0;
    let mut upper = 1.0 / (1u64 << 39) as f64;
    while i < 41 {
        t[i] = terms_for(upper) as u8;
        upper *= 2.0;
        i += 1;
    }
    t
};

/// The number of series terms after Z⁰ for 0 ≤ r ≤ 2, from r's exponent
/// bits (no search).
fn series_terms(r: f64) -> usize {
    let e = ((r.to_bits() >> 52) & 0x7FF) as i64 - 1023;
    TERMS_BY_EXPONENT[(e.clamp(LOWEST_EXPONENT, 0) - LOWEST_EXPONENT) as usize] as usize
}

/// φ₂(Z) = Σ_{j ≤ K} Z^j/(j+2)! as (c, s), Z = x I + N_h, N_h² = y I.
#[inline]
fn phi2_series(x: f64, y: f64, r: f64) -> Pair {
    let k = series_terms(r);
    let (mut c, mut s) = (PHI2_COEFFS[k], 0.0);
    // Horner: P ← P Z + coeff, with (cI + sN)(xI + N) = (cx + sy) I + (c + sx) N.
    for coeff in PHI2_COEFFS[..k].iter().rev() {
        (c, s) = (c * x + s * y + coeff, s * x + c);
    }
    Pair { c, s }
}

/// Dimensionless φ-functions [φ₀, φ₀ − I, φ₁, φ₂] of Z from φ₂ (series regime).
#[inline]
fn from_phi2(x: f64, y: f64, p2: Pair) -> [Pair; 4] {
    // Z·(cI + sN) = (cx + sy) I + (c + sx) N.
    let zmul = |p: Pair| Pair { c: p.c * x + p.s * y, s: p.s * x + p.c };
    let z2 = zmul(p2);
    let p1 = Pair { c: 1.0 + z2.c, s: z2.s };
    let p0m = zmul(p1);
    [Pair { c: 1.0 + p0m.c, s: p0m.s }, p0m, p1, p2]
}

/// Scalar [φ₀, φ₀ − 1, φ₁, φ₂] of a real z.
#[inline]
fn scalar_phis(z: f64) -> [f64; 4] {
    if z.abs() <= SCALAR_SERIES_LIMIT {
        let p2 = phi2_series(z, 0.0, z.abs()).c;
        let p1 = z * p2 + 1.0;
        let p0m = z * p1;
        [1.0 + p0m, p0m, p1, p2]
    } else {
        // |z| > 1: e^z − 1 and φ₁ − 1 lose at most a factor of 3.
        let e = libm::exp(z);
        let p1 = (e - 1.0) / z;
        [e, e - 1.0, p1, (p1 - 1.0) / z]
    }
}

/// The dimensionless [φ₀, φ₀ − I, φ₁, φ₂] of Z = x I + N_h, N_h² = y I, for
/// r = |x| + √|y| > 1; `y_lo` is the rounding error of y (y + y_lo is y to
/// about 32 digits).
fn closed_form(x: f64, y: f64, y_lo: f64) -> [Pair; 4] {
    if y > 0.0 {
        let d = y.sqrt();
        // Real eigenvalues x ± d at least half their magnitude apart: each on its own.
        if 4.0 * d >= x.abs() + d {
            let (f1, f2) = (scalar_phis(x + d), scalar_phis(x - d));
            let inv = 0.5 / d;
            return std::array::from_fn(|k| Pair { c: 0.5 * (f1[k] + f2[k]), s: (f1[k] - f2[k]) * inv });
        }
    }
    // e^Z = e^x (C I + S N_h) with C = cos √−y, S = sin √−y / √−y (y < 0),
    // cosh and sinh (y > 0); C − 1 = ∓2 sin(h)²(√|y|/2) keeps φ₀ − I exact.
    let (c0, c0m, s0) = if y > 1.0 {
        // A close real pair with |x| > 3√y > 3: from both exponentials
        // (e^x·cosh √y could be 0·∞), and e^{x±√y} is not near 1.
        let d = y.sqrt();
        let (e1, e2) = (libm::exp(x + d), libm::exp(x - d));
        let c0 = 0.5 * (e1 + e2);
        (c0, c0 - 1.0, (e1 - e2) * (0.5 / d))
    } else {
        let (cs, csm, sn) = if y < 0.0 {
            // The angle √−y to about 32 digits: an oscillation of hundreds of
            // radians over a long step would otherwise carry the angle's
            // rounding (ε·√−y) into every term.
            let nu = (-y).sqrt();
            let (sq, sq_lo) = two_prod(nu, nu);
            let nu_lo = if nu > 0.0 { (((-y - sq) - sq_lo) - y_lo) / (2.0 * nu) } else { 0.0 };
            let (s, c) = libm::sincos(0.5 * nu);
            let (s, c) = (s + c * (0.5 * nu_lo), c - s * (0.5 * nu_lo));
            (1.0 - 2.0 * s * s, -2.0 * s * s, if nu > 0.0 { 2.0 * s * c / nu } else { 1.0 })
        } else {
            let d = y.sqrt();
            let (s, c) = (libm::sinh(0.5 * d), libm::cosh(0.5 * d));
            (1.0 + 2.0 * s * s, 2.0 * s * s, if d > 0.0 { 2.0 * s * c / d } else { 1.0 })
        };
        let (ex, exm) = if x < -0.5 {
            let e = libm::exp(x);
            (e, e - 1.0)
        } else {
            let em = libm::expm1(x);
            (1.0 + em, em)
        };
        (ex * cs, exm * cs + csm, ex * sn)
    };
    // Z⁻¹ (cI + sN) = ((xc − ys) I + (xs − c) N) / (x² − y).
    let inv_det = 1.0 / (x * x - y);
    let zinv = |c: f64, s: f64| Pair { c: (x * c - y * s) * inv_det, s: (x * s - c) * inv_det };
    let p1 = zinv(c0m, s0);
    let p2 = zinv(p1.c - 1.0, p1.s);
    [Pair { c: c0, s: s0 }, Pair { c: c0m, s: s0 }, p1, p2]
}

/// Φ, Φ − I, Ψ and Ψ₂ of a 2×2 block with invariants m = tr/2, q = m² − det
/// for step size h (see the module documentation).
pub fn block_phis(m: f64, q: f64, h: f64) -> BlockPhis {
    block_phis_dd(m, (q, 0.0), h)
}

/// [`block_phis`] for q given as hi + lo.
#[inline]
fn block_phis_dd(m: f64, (q, q_lo): (f64, f64), h: f64) -> BlockPhis {
    let (x, y) = (m * h, q * h * h);
    let r = x.abs() + y.abs().sqrt();
    let phis = if r <= SERIES_LIMIT {
        from_phi2(x, y, phi2_series(x, y, r))
    } else {
        // y = q·h² with its rounding error (only the closed form's angle needs it).
        let (p, p_lo) = two_prod(q, h);
        let (y, y_lo) = two_prod(p, h);
        closed_form(x, y, y_lo + (p_lo + q_lo * h) * h)
    };
    with_step(phis, h)
}

/// (m, q) of the block [[0, 1], [−a0, −a1]] (λ² + a1 λ + a0), m = −a1/2,
/// q = m² − a0, and the rounding error of q (for [`block_phis_pair`]).
pub fn companion_invariants(a1: f64, a0: f64) -> ((f64, f64), f64) {
    let m = -0.5 * a1;
    let (mm, mm_lo) = two_prod(m, m);
    let q = Dd::two_sum(mm, -a0);
    let q = Dd::fast(q.hi, q.lo + mm_lo);
    ((m, q.hi), q.lo)
}

/// a·b = p + e exactly (Dekker's product, plain arithmetic so that it is the
/// same on every platform; |a|, |b| well inside the range).
#[inline]
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    const SPLIT: f64 = 134_217_729.0; // 2^27 + 1
    let split = |v: f64| {
        let c = SPLIT * v;
        let hi = c - (c - v);
        (hi, v - hi)
    };
    let p = a * b;
    let ((ah, al), (bh, bl)) = (split(a), split(b));
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// [`block_phis`] of two blocks (m, q) at once (q_lo: the rounding errors
/// of the q): where both are in the series regime, their series side by side
/// in the two lanes of a vector, with the terms the larger r needs (one
/// dependency chain instead of two).
#[inline]
pub fn block_phis_pair(b: [(f64, f64); 2], q_lo: [f64; 2], h: f64) -> [BlockPhis; 2] {
    let x = [b[0].0 * h, b[1].0 * h];
    let y = [b[0].1 * h * h, b[1].1 * h * h];
    let r = [x[0].abs() + y[0].abs().sqrt(), x[1].abs() + y[1].abs().sqrt()];
    if !(r[0] <= SERIES_LIMIT && r[1] <= SERIES_LIMIT) {
        return [block_phis_dd(b[0].0, (b[0].1, q_lo[0]), h), block_phis_dd(b[1].0, (b[1].1, q_lo[1]), h)];
    }
    let k = series_terms(r[0].max(r[1]));
    let (mut c, mut s) = ([PHI2_COEFFS[k]; 2], [0.0; 2]);
    for coeff in PHI2_COEFFS[..k].iter().rev() {
        for l in 0..2 {
            (c[l], s[l]) = (c[l] * x[l] + s[l] * y[l] + coeff, s[l] * x[l] + c[l]);
        }
    }
    std::array::from_fn(|l| with_step(from_phi2(x[l], y[l], Pair { c: c[l], s: s[l] }), h))
}

/// The dimensionless [φ₀, φ₀ − I, φ₁, φ₂] of Mh scaled to Φ, Φ − I, Ψ, Ψ₂.
fn with_step([p0, p0m, p1, p2]: [Pair; 4], h: f64) -> BlockPhis {
    let h2 = h * h;
    BlockPhis {
        phi: Pair { c: p0.c, s: p0.s * h },
        phi_minus_i: Pair { c: p0m.c, s: p0m.s * h },
        psi: Pair { c: p1.c * h, s: p1.s * h2 },
        psi2: Pair { c: p2.c * h2, s: p2.s * (h2 * h) },
    }
}

/// Parameters whose linear model (in contact) the splitting refuses: an
/// overdamped car whose two pairs of real eigenvalues meet (projectors of
/// norm > [`MAX_PROJECTOR_NORM`]), so that the solver takes the augmented expm.
pub const CLOSE_REAL_PAIRS: Parameters = Parameters { d_A: 4919.0, d_R: 1000.0, ..Parameters::DEFAULT };

/// Beyond this ∞-norm of a scaled spectral projector the splitting is not
/// used (its rounding grows with the norm; see the module documentation).
pub const MAX_PROJECTOR_NORM: f64 = 100.0;

type M4 = SMatrix<f64, NX, NX>;
type M42 = SMatrix<f64, NX, NU>;

/// A linear combination Σ_k w_k·X_k of four same-shaped matrices, entry by
/// entry, into `out` (written out: vectorized, no generic product, no copy).
fn combine_into<const R: usize, const C: usize>(
    w: [f64; 4],
    x: &[SMatrix<f64, R, C>; 4],
    out: &mut SMatrix<f64, R, C>,
) {
    let (o, a, b, c, d) = (out.as_mut_slice(), x[0].as_slice(), x[1].as_slice(), x[2].as_slice(), x[3].as_slice());
    for j in 0..R * C {
        o[j] = (w[0] * a[j] + w[1] * b[j]) + (w[2] * c[j] + w[3] * d[j]);
    }
}

/// [`combine_into`] + `out`.
fn add_combination<const R: usize, const C: usize>(
    w: [f64; 4],
    x: &[SMatrix<f64, R, C>; 4],
    out: &mut SMatrix<f64, R, C>,
) {
    let (o, a, b, c, d) = (out.as_mut_slice(), x[0].as_slice(), x[1].as_slice(), x[2].as_slice(), x[3].as_slice());
    for j in 0..R * C {
        o[j] += (w[0] * a[j] + w[1] * b[j]) + (w[2] * c[j] + w[3] * d[j]);
    }
}

/// Σ_k w_k·X_k.
fn combine<const R: usize, const C: usize>(w: [f64; 4], x: &[SMatrix<f64, R, C>; 4]) -> SMatrix<f64, R, C> {
    let mut out = SMatrix::<f64, R, C>::zeros();
    combine_into(w, x, &mut out);
    out
}

/// The spectral splitting of one model's A, with the products the
/// discretization needs; built once per model (parameters and mode).
#[derive(Clone, Debug, PartialEq)]
pub struct Spectral {
    /// (m_i, q_i) of the two eigenvalue pairs.
    blocks: [(f64, f64); 2],
    /// The rounding errors of the q_i (q_i + q_lo_i to about 32 digits).
    q_lo: [f64; 2],
    /// [E₁, N₁E₁, E₂, N₂E₂] with N_i = A − m_i I.
    basis: [M4; 4],
    /// The basis times B.
    basis_b: [M42; 4],
    /// The basis times E (None when E = 0).
    basis_e: Option<[M42; 4]>,
    /// The basis times g (None when g = 0).
    basis_g: Option<[State; 4]>,
    /// The larger scaled ∞-norm of E₁, E₂ (the splitting's condition).
    projector_norm: f64,
    /// max |a_ij|.
    largest_entry: f64,
}

/// Φ, Φ − I, Ψ and Ψ₂ of a model for one step size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepMatrices {
    /// Φ = e^{Ah}.
    pub phi: M4,
    /// Φ − I.
    pub phi_minus_i: M4,
    /// Ψ = ∫₀ʰ e^{As} ds.
    pub psi: M4,
    /// Ψ₂ = ∫₀ʰ e^{A(h−s)} s ds.
    pub psi2: M4,
}

impl Spectral {
    /// The splitting of `ss.a`, or None where it is ill-conditioned or
    /// cannot be computed (see the module documentation).
    pub fn new(ss: &StateSpace) -> Option<Self> {
        let a = ss.a;
        if !a.iter().all(|v| v.is_finite()) {
            return None;
        }
        let id = M4::identity();
        let (blocks, q_lo, basis_dd) = if let Some((blocks, q_lo)) = diagonal_blocks(&a) {
            // Body and wheel uncoupled (body fixed): the blocks are A's own,
            // and E₁ projects onto the body's states exactly.
            let e1 = M4::from_diagonal(&nalgebra::Vector4::new(1.0, 1.0, 0.0, 0.0));
            let e2 = id - e1;
            let n = |m: f64| a - id * m;
            let exact = |m: M4| DdMatrix::from(&m);
            (blocks, q_lo, [exact(e1), exact(n(blocks[0].0) * e1), exact(e2), exact(n(blocks[1].0) * e2)])
        } else {
            let quads = refine_factors(&a, eigenvalue_pairs(&a)?)?;
            let ((a1, a0), (b1, b0)) = (quads[0], quads[1]);
            let ad = DdMatrix::from(&a);
            let quads_dd = refine_factors_dd(&ad, quads);
            let invariants = quads_dd.map(invariants_dd);
            let blocks = invariants.map(|(m, q, _)| (m, q));
            let q_lo = invariants.map(|(_, _, q_lo)| q_lo);
            let [(a1d, a0d), (b1d, b0d)] = quads_dd;
            // (u1 λ + u0) p1 + (w1 λ + w0) p2 = 1, coefficients of λ³ … λ⁰,
            // solved in double and refined with the residual in double-double
            // (E₁ and A·E₁ are as sensitive to w as to the factors).
            #[rustfmt::skip]
            let sylvester = SMatrix::<f64, 4, 4>::new(
                1.0, 0.0, 1.0, 0.0,
                a1, 1.0, b1, 1.0,
                a0, a1, b0, b1,
                0.0, a0, 0.0, b0,
            );
            let lu = sylvester.lu();
            let c = lu.solve(&nalgebra::Vector4::new(0.0, 0.0, 0.0, 1.0))?;
            let mut u = [Dd::of(c[0]), Dd::of(c[1]), Dd::of(c[2]), Dd::of(c[3])];
            for _ in 0..2 {
                let [u1, u0, w1, w0] = u;
                let r = [
                    u1.add(w1).neg(),
                    u0.add(a1d.mul(u1)).add(w0).add(b1d.mul(w1)).neg(),
                    a0d.mul(u1).add(a1d.mul(u0)).add(b0d.mul(w1)).add(b1d.mul(w0)).neg(),
                    Dd::of(1.0).sub(a0d.mul(u0)).sub(b0d.mul(w0)),
                ];
                let d = lu.solve(&nalgebra::Vector4::new(r[0].hi, r[1].hi, r[2].hi, r[3].hi))?;
                u = std::array::from_fn(|k| u[k].add(Dd::of(d[k])));
            }
            let (w1, w0) = (u[2], u[3]);
            // The basis in double-double arithmetic, rounded once: N_iE_i is small
            // where |A||E_i| is not (a rigid-body pair: A E₁ is 1e-3 of it in the
            // air), and E₁ = s₂(A)p₂(A) cancels terms of order ‖A‖³.
            let p2 = ad.mul(&ad).add(&ad.scaled_dd(b1d)).add_identity_dd(b0d);
            let e1 = ad.scaled_dd(w1).add_identity_dd(w0).mul(&p2);
            let e2 = e1.scaled(-1.0).add_identity(1.0);
            let n1e1 = ad.mul(&e1).add(&e1.scaled(-blocks[0].0));
            let n2e2 = ad.mul(&e2).add(&e2.scaled(-blocks[1].0));
            (blocks, q_lo, [e1, n1e1, e2, n2e2])
        };
        let [e1, e2] = [basis_dd[0].round(), basis_dd[2].round()];
        let basis = basis_dd.map(|m| m.round());
        let scale = Self::scaling(&a);
        let norm = |e: &M4| {
            (0..NX).map(|r| (0..NX).map(|c| (e[(r, c)] * scale[c] / scale[r]).abs()).sum::<f64>()).fold(0.0, f64::max)
        };
        let projector_norm = norm(&e1).max(norm(&e2));
        if projector_norm.is_nan()
            || projector_norm > MAX_PROJECTOR_NORM
            || !basis.iter().flat_map(|m| m.iter()).all(|v| v.is_finite())
        {
            return None;
        }
        // The products with B, E and g from the unrounded basis, rounded once.
        let basis_b = basis_dd.map(|m| m.mul_f64(&ss.b));
        let basis_e = (ss.e != M42::zeros()).then(|| basis_dd.map(|m| m.mul_f64(&ss.e)));
        let basis_g = (ss.gx != State::zeros()).then(|| basis_dd.map(|m| m.mul_f64(&ss.gx)));
        let largest_entry = a.amax();
        Some(Self { blocks, q_lo, basis, basis_b, basis_e, basis_g, projector_norm, largest_entry })
    }

    /// The diagonal scaling D of the state in which the projectors are
    /// computed and their norm is taken (D⁻¹ E D): positions by 1, velocities
    /// by a power of two near √max|a_ij| (≈ the fastest frequency), so that
    /// the units of the state (m, m/s) do not count as ill-conditioning.
    pub fn scaling(a: &M4) -> [f64; NX] {
        let w = a.amax().sqrt();
        // The power of two at or below it (so that scaling is exact).
        let w = if w >= 1.0 && w.is_finite() { f64::from_bits(w.to_bits() & 0xFFF0_0000_0000_0000) } else { 1.0 };
        [1.0, w, 1.0, w]
    }

    /// The larger scaled ∞-norm of the two projectors (1 for orthogonal ones).
    pub fn projector_norm(&self) -> f64 {
        self.projector_norm
    }

    /// max |a_ij| of the model's A.
    pub fn largest_entry(&self) -> f64 {
        self.largest_entry
    }

    /// The two eigenvalue pairs as (m, q): λ = m ± √q.
    pub fn blocks(&self) -> [(f64, f64); 2] {
        self.blocks
    }

    /// The coefficients [c₁, s₁, c₂, s₂] of one step matrix in the basis.
    fn weights(p: [Pair; 2]) -> [f64; 4] {
        [p[0].c, p[0].s, p[1].c, p[1].s]
    }

    /// The two blocks' φ-functions for step size h.
    fn phis(&self, h: f64) -> [BlockPhis; 2] {
        block_phis_pair(self.blocks, self.q_lo, h)
    }

    /// Φ − I, Γ = ΨB, Γ₁ = Ψ₂B + ΨE and Ψg for step size h, written into
    /// the four matrices (in place: a cache entry is filled without copies).
    #[inline]
    pub fn terms_into(
        &self,
        h: f64,
        phi_minus_i: &mut M4,
        gamma: &mut M42,
        gamma_rate: &mut M42,
        gamma_affine: &mut State,
    ) {
        let [p, q] = self.phis(h);
        let psi = Self::weights([p.psi, q.psi]);
        combine_into(Self::weights([p.phi_minus_i, q.phi_minus_i]), &self.basis, phi_minus_i);
        combine_into(psi, &self.basis_b, gamma);
        combine_into(Self::weights([p.psi2, q.psi2]), &self.basis_b, gamma_rate);
        if let Some(be) = &self.basis_e {
            add_combination(psi, be, gamma_rate);
        }
        match &self.basis_g {
            Some(bg) => combine_into(psi, bg, gamma_affine),
            None => *gamma_affine = State::zeros(),
        }
    }

    /// Φ, Φ − I, Ψ and Ψ₂ for step size h.
    pub fn matrices(&self, h: f64) -> StepMatrices {
        let [p, q] = self.phis(h);
        StepMatrices {
            phi: combine(Self::weights([p.phi, q.phi]), &self.basis),
            phi_minus_i: combine(Self::weights([p.phi_minus_i, q.phi_minus_i]), &self.basis),
            psi: combine(Self::weights([p.psi, q.psi]), &self.basis),
            psi2: combine(Self::weights([p.psi2, q.psi2]), &self.basis),
        }
    }
}

/// A double-double number hi + lo, |lo| ≤ ulp(hi)/2 (about 32 digits).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Dd {
    hi: f64,
    lo: f64,
}

impl Dd {
    /// a + b exactly as hi + lo (Knuth's two-sum).
    fn two_sum(a: f64, b: f64) -> Self {
        let s = a + b;
        let bb = s - a;
        Self { hi: s, lo: (a - (s - bb)) + (b - bb) }
    }

    /// hi + lo renormalized (|lo| small against hi).
    fn fast(hi: f64, lo: f64) -> Self {
        let s = hi + lo;
        Self { hi: s, lo: lo - (s - hi) }
    }

    fn add(self, o: Self) -> Self {
        let s = Self::two_sum(self.hi, o.hi);
        Self::fast(s.hi, s.lo + (self.lo + o.lo))
    }

    fn of(v: f64) -> Self {
        Self { hi: v, lo: 0.0 }
    }

    fn neg(self) -> Self {
        Self { hi: -self.hi, lo: -self.lo }
    }

    fn sub(self, o: Self) -> Self {
        self.add(o.neg())
    }

    /// self / k for a small positive integer k.
    fn div_int(self, k: f64) -> Self {
        let q1 = self.hi / k;
        let r = self.sub(Dd::of(q1).mul(Dd::of(k)));
        Self::fast(q1, r.hi / k)
    }

    fn mul(self, o: Self) -> Self {
        let p = self.hi * o.hi;
        // The exact error of the product by a fused multiply-add.
        let e = self.hi.mul_add(o.hi, -p);
        Self::fast(p, e + (self.hi * o.lo + self.lo * o.hi))
    }
}

/// A 4×4 matrix of double-double numbers (the spectral basis before rounding).
#[derive(Clone, Copy, Debug, Default)]
struct DdMatrix([[Dd; NX]; NX]);

impl DdMatrix {
    fn from(m: &M4) -> Self {
        Self(std::array::from_fn(|r| std::array::from_fn(|c| Dd { hi: m[(r, c)], lo: 0.0 })))
    }

    fn mul(&self, o: &Self) -> Self {
        Self(std::array::from_fn(|r| {
            std::array::from_fn(|c| (0..NX).fold(Dd::default(), |acc, k| acc.add(self.0[r][k].mul(o.0[k][c]))))
        }))
    }

    fn add(&self, o: &Self) -> Self {
        Self(std::array::from_fn(|r| std::array::from_fn(|c| self.0[r][c].add(o.0[r][c]))))
    }

    fn scaled(&self, f: f64) -> Self {
        self.scaled_dd(Dd::of(f))
    }

    fn scaled_dd(&self, f: Dd) -> Self {
        Self(self.0.map(|row| row.map(|v| v.mul(f))))
    }

    /// self + f·I.
    fn add_identity(&self, f: f64) -> Self {
        self.add_identity_dd(Dd::of(f))
    }

    fn add_identity_dd(&self, f: Dd) -> Self {
        let mut out = *self;
        for i in 0..NX {
            out.0[i][i] = out.0[i][i].add(f);
        }
        out
    }

    fn trace(&self) -> Dd {
        (0..NX).fold(Dd::default(), |acc, i| acc.add(self.0[i][i]))
    }

    /// The nearest double matrix.
    fn round(&self) -> M4 {
        M4::from_fn(|r, c| self.0[r][c].hi + self.0[r][c].lo)
    }

    /// self · m, rounded once.
    fn mul_f64<const C: usize>(&self, m: &SMatrix<f64, NX, C>) -> SMatrix<f64, NX, C> {
        SMatrix::from_fn(|r, c| {
            let v = (0..NX).fold(Dd::default(), |acc, k| acc.add(self.0[r][k].mul(Dd { hi: m[(k, c)], lo: 0.0 })));
            v.hi + v.lo
        })
    }
}

/// The characteristic polynomial λ⁴ + c3 λ³ + c2 λ² + c1 λ + c0 of A in
/// double-double (Faddeev–LeVerrier: M_k = A M_{k−1} + c_{4−k+1} I,
/// c_{4−k} = −tr(A M_k)/k).
fn characteristic_dd(a: &DdMatrix) -> [Dd; 4] {
    let mut m = DdMatrix::from(&M4::identity());
    let mut c = [Dd::default(); 4];
    for k in 1..=NX {
        let am = a.mul(&m);
        let ck = am.trace().neg().div_int(k as f64);
        c[NX - k] = ck;
        m = am.add_identity_dd(ck);
    }
    // c[3] = c3 … c[0] = c0.
    [c[3], c[2], c[1], c[0]]
}

/// The quadratic factors refined in double-double: Newton steps on
/// p1·p2 = p with the residual in double-double (the Jacobian in double).
/// E₁ = s₂(A)p₂(A) is sensitive to p₂'s coefficients (for the car in the air
/// 1e-12 of E₁ and 2e-10 of A·E₁ per ε of b1), so double factors do not do.
fn refine_factors_dd(a: &DdMatrix, quads: [(f64, f64); 2]) -> [(Dd, Dd); 2] {
    let [c3, c2, c1, c0] = characteristic_dd(a);
    let ((a1, a0), (b1, b0)) = (quads[0], quads[1]);
    let (mut a1, mut a0, mut b1, mut b0) = (Dd::of(a1), Dd::of(a0), Dd::of(b1), Dd::of(b0));
    for _ in 0..3 {
        let f = [
            a1.add(b1).sub(c3),
            a0.add(b0).add(a1.mul(b1)).sub(c2),
            a1.mul(b0).add(a0.mul(b1)).sub(c1),
            a0.mul(b0).sub(c0),
        ];
        #[rustfmt::skip]
        let jac = SMatrix::<f64, 4, 4>::new(
            1.0, 0.0, 1.0, 0.0,
            b1.hi, 1.0, a1.hi, 1.0,
            b0.hi, b1.hi, a0.hi, a1.hi,
            0.0, b0.hi, 0.0, a0.hi,
        );
        let rhs = nalgebra::Vector4::new(f[0].hi, f[1].hi, f[2].hi, f[3].hi);
        let Some(d) = jac.lu().solve(&rhs) else { break };
        if !d.iter().all(|v| v.is_finite()) {
            break;
        }
        (a1, a0, b1, b0) = (a1.sub(Dd::of(d[0])), a0.sub(Dd::of(d[1])), b1.sub(Dd::of(d[2])), b0.sub(Dd::of(d[3])));
    }
    [(a1, a0), (b1, b0)]
}

/// (m, q, q_lo) of λ² + a1 λ + a0 from double-double coefficients: q = m² − a0
/// rounded once (near critical damping a small difference of large terms),
/// q_lo what the rounding dropped.
fn invariants_dd((a1, a0): (Dd, Dd)) -> (f64, f64, f64) {
    let m = a1.mul(Dd::of(-0.5));
    let q = m.mul(m).sub(a0);
    let rounded = Dd::fast(q.hi, q.lo);
    (m.hi + m.lo, rounded.hi, rounded.lo)
}

/// Φ, Φ − I (as AΨ), Ψ, Ψ₂ of `a` for step size h from the 12×12 augmented
/// exponential (the fallback's matrices; a reference for the tests).
pub fn augmented_matrices(a: &M4, h: f64) -> StepMatrices {
    let mut m = SMatrix::<f64, 12, 12>::zeros();
    m.fixed_view_mut::<4, 4>(0, 0).copy_from(&(a * h));
    for i in 0..8 {
        m[(i, i + 4)] = h;
    }
    let e = m.exp();
    let psi = e.fixed_view::<4, 4>(0, 4).into_owned();
    StepMatrices {
        phi: e.fixed_view::<4, 4>(0, 0).into_owned(),
        phi_minus_i: a * psi,
        psi,
        psi2: e.fixed_view::<4, 4>(0, 8).into_owned(),
    }
}

/// The (m, q) of two 2×2 blocks and the rounding errors of the q.
type Blocks = ([(f64, f64); 2], [f64; 2]);

/// (m, q) of the two 2×2 diagonal blocks when A has no coupling between
/// states 0, 1 and 2, 3 (the body-fixed model), from the entries themselves,
/// and the rounding errors of the q.
fn diagonal_blocks(a: &M4) -> Option<Blocks> {
    let coupled = (0..2).any(|r| (2..4).any(|c| a[(r, c)] != 0.0 || a[(c, r)] != 0.0));
    if coupled {
        return None;
    }
    let block = |i: usize| {
        let (p, q, r, s) = (a[(i, i)], a[(i, i + 1)], a[(i + 1, i)], a[(i + 1, i + 1)]);
        // q = ((p − s)/2)² + q·r in double-double, rounded once.
        let half_diff = Dd::two_sum(p, -s).mul(Dd::of(0.5));
        let q = half_diff.mul(half_diff).add(Dd::of(q).mul(Dd::of(r)));
        let q = Dd::fast(q.hi, q.lo);
        ((0.5 * (p + s), q.hi), q.lo)
    };
    let ((b0, lo0), (b1, lo1)) = (block(0), block(2));
    Some(([b0, b1], [lo0, lo1]))
}

/// The characteristic polynomial λ⁴ + c3 λ³ + c2 λ² + c1 λ + c0 of A, from
/// its principal minors (no similarity transform, so each coefficient is
/// accurate to the rounding of its own terms).
fn characteristic(a: &M4) -> [f64; 4] {
    let m2 = |i: usize, j: usize| a[(i, i)] * a[(j, j)] - a[(i, j)] * a[(j, i)];
    let m3 = |i: usize, j: usize, k: usize| {
        a[(i, i)] * m2(j, k) - a[(i, j)] * (a[(j, i)] * a[(k, k)] - a[(j, k)] * a[(k, i)])
            + a[(i, k)] * (a[(j, i)] * a[(k, j)] - a[(j, j)] * a[(k, i)])
    };
    let c3 = -(a[(0, 0)] + a[(1, 1)] + a[(2, 2)] + a[(3, 3)]);
    let c2 = m2(0, 1) + m2(0, 2) + m2(0, 3) + m2(1, 2) + m2(1, 3) + m2(2, 3);
    let c1 = -(m3(1, 2, 3) + m3(0, 2, 3) + m3(0, 1, 3) + m3(0, 1, 2));
    // det A by the first row (the model's first row is [0, 1, 0, 0]).
    let minor = |skip: usize| {
        let cols: Vec<usize> = (0..4).filter(|&c| c != skip).collect();
        let e = |r: usize, c: usize| a[(r, cols[c])];
        e(1, 0) * (e(2, 1) * e(3, 2) - e(2, 2) * e(3, 1)) - e(1, 1) * (e(2, 0) * e(3, 2) - e(2, 2) * e(3, 0))
            + e(1, 2) * (e(2, 0) * e(3, 1) - e(2, 1) * e(3, 0))
    };
    let c0 =
        (0..4).filter(|&c| a[(0, c)] != 0.0).map(|c| if c % 2 == 0 { 1.0 } else { -1.0 } * a[(0, c)] * minor(c)).sum();
    [c3, c2, c1, c0]
}

/// The quadratic factors (a1, a0), (b1, b0) of A's characteristic
/// polynomial, from the eigenvalue pairs refined by Newton's method on
/// (λ² + a1λ + a0)(λ² + b1λ + b0) = p(λ) (Bairstow). The eigenvalues of the
/// Schur form are accurate to ε‖A‖, which for the slow body mode of a stiff
/// tyre is 1e-10 of its own size; the factors of p are accurate to the
/// rounding of p's coefficients.
fn refine_factors(a: &M4, pairs: [(f64, f64); 2]) -> Option<[(f64, f64); 2]> {
    let [c3, c2, c1, c0] = characteristic(a);
    let coeffs = |(m, q): (f64, f64)| (-2.0 * m, m * m - q);
    let start = (coeffs(pairs[0]), coeffs(pairs[1]));
    // The residual of p1·p2 = p, each equation relative to the size of its terms.
    let residual = |(a1, a0): (f64, f64), (b1, b0): (f64, f64)| {
        let eq = [
            ((a1 + b1) - c3, a1.abs() + b1.abs() + c3.abs()),
            ((a0 + b0 + a1 * b1) - c2, a0.abs() + b0.abs() + (a1 * b1).abs() + c2.abs()),
            ((a1 * b0 + a0 * b1) - c1, (a1 * b0).abs() + (a0 * b1).abs() + c1.abs()),
            (a0 * b0 - c0, (a0 * b0).abs() + c0.abs()),
        ];
        eq.iter().map(|(r, size)| if *size > 0.0 { r.abs() / size } else { r.abs() }).fold(0.0, f64::max)
    };
    let ((mut a1, mut a0), (mut b1, mut b0)) = start;
    let mut best = (residual(start.0, start.1), start);
    for _ in 0..30 {
        let f = nalgebra::Vector4::new(a1 + b1 - c3, a0 + b0 + a1 * b1 - c2, a1 * b0 + a0 * b1 - c1, a0 * b0 - c0);
        #[rustfmt::skip]
        let jac = SMatrix::<f64, 4, 4>::new(
            1.0, 0.0, 1.0, 0.0,
            b1, 1.0, a1, 1.0,
            b0, b1, a0, a1,
            0.0, b0, 0.0, a0,
        );
        let Some(d) = jac.lu().solve(&f) else { break };
        (a1, a0, b1, b0) = (a1 - d[0], a0 - d[1], b1 - d[2], b0 - d[3]);
        if ![a1, a0, b1, b0].iter().all(|v| v.is_finite()) {
            break;
        }
        let r = residual((a1, a0), (b1, b0));
        if r < best.0 {
            best = (r, ((a1, a0), (b1, b0)));
        }
        if r == 0.0 {
            break;
        }
    }
    Some([best.1.0, best.1.1])
}

/// The eigenvalues of A as two pairs (m, q), λ = m ± √q: each complex
/// pair, then the real eigenvalues in sorted order, paired neighbour with
/// neighbour (which keeps close real eigenvalues in one pair).
fn eigenvalue_pairs(a: &M4) -> Option<[(f64, f64); 2]> {
    let schur = Schur::try_new(*a, f64::EPSILON, 10_000)?;
    let ev = schur.complex_eigenvalues();
    let upper: Vec<Complex<f64>> = ev.iter().copied().filter(|z| z.im > 0.0).collect();
    let mut real: Vec<f64> = ev.iter().filter(|z| z.im == 0.0).map(|z| z.re).collect();
    real.sort_by(f64::total_cmp);
    let complex_pair = |z: &Complex<f64>| (z.re, -(z.im * z.im));
    let real_pair = |a: f64, b: f64| (0.5 * (a + b), 0.25 * (a - b) * (a - b));
    match (upper.as_slice(), real.as_slice()) {
        ([z1, z2], []) => Some([complex_pair(z1), complex_pair(z2)]),
        ([z], [a, b]) => Some([complex_pair(z), real_pair(*a, *b)]),
        ([], [a, b, c, d]) => Some([real_pair(*a, *b), real_pair(*c, *d)]),
        _ => None,
    }
}

/// The parameter sets of the accuracy tests (each with every contact mode):
/// the default car, the seed's body-fixed set, d_A = 0, d_R = 0, a tyre
/// damper, very stiff tyres (c_R = 1e8), and critical damping ± 1e-6 of the
/// seed's wheel and of the full car's body mode.
pub fn sweep_parameters() -> Vec<(String, Parameters)> {
    let base = Parameters { tire_lift_off: true, travel_limit: 0.03, c_stop: 2e5, ..Parameters::default() };
    let seed = Parameters { tire_lift_off: true, travel_limit: 0.03, c_stop: 2e5, ..Parameters::seed() };
    // ζ of the seed's wheel m_R ÿ + d_A ẏ + (c_A + c_R) y: 1 ± 1e-6.
    let crit = 2.0 * ((seed.c_A + seed.c_R) * seed.m_R).sqrt();
    let mut sets = vec![
        ("default".to_string(), base),
        ("seed (body fixed)".to_string(), seed),
        ("d_A = 0".to_string(), Parameters { d_A: 0.0, ..base }),
        ("d_A = d_R = 0".to_string(), Parameters { d_A: 0.0, d_R: 0.0, ..base }),
        ("d_R = 300".to_string(), Parameters { d_R: 300.0, ..base }),
        ("c_R = 1e8".to_string(), Parameters { c_R: 1e8, ..base }),
        ("c_R = 1e8, d_R = 500".to_string(), Parameters { c_R: 1e8, d_R: 500.0, ..base }),
        ("seed, d = 0".to_string(), Parameters { d_A: 0.0, ..seed }),
        ("seed, ζ = 1".to_string(), Parameters { d_A: crit, ..seed }),
        ("seed, ζ = 1 − 1e-6".to_string(), Parameters { d_A: crit * (1.0 - 1e-6), ..seed }),
        ("seed, ζ = 1 + 1e-6".to_string(), Parameters { d_A: crit * (1.0 + 1e-6), ..seed }),
        ("seed, c_R = 1e8".to_string(), Parameters { c_R: 1e8, ..seed }),
        ("c_R = 1e10, d_R = 500".to_string(), Parameters { c_R: 1e10, d_R: 500.0, ..base }),
        // Overdamped: a real eigenvalue of each pair within 1 % of the other;
        // the splitting is refused in contact (the expm).
        ("d_A = 4919, d_R = 1000".to_string(), CLOSE_REAL_PAIRS),
    ];
    // The full car's body mode at critical damping ± 1e-6: d_A where the
    // body pair's discriminant changes sign (the slower pair).
    let body_q = |d_a: f64| {
        let ss = StateSpace::new(&Parameters { d_A: d_a, ..base });
        let pairs = eigenvalue_pairs(&ss.a).unwrap();
        let slow = if pairs[0].0.abs() < pairs[1].0.abs() { pairs[0] } else { pairs[1] };
        slow.1
    };
    let (mut lo, mut hi) = (100.0, 5_000.0);
    if body_q(lo) < 0.0 && body_q(hi) > 0.0 {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if body_q(mid) < 0.0 { lo = mid } else { hi = mid }
        }
        for (name, f) in [
            ("full car, slow pair critical", 1.0),
            ("full car, slow pair ζ ≈ 1 − 1e-6", 1.0 - 2e-6),
            ("full car, slow pair ζ ≈ 1 + 1e-6", 1.0 + 2e-6),
        ] {
            sets.push((name.to_string(), Parameters { d_A: lo * f, ..base }));
        }
    }
    sets
}

#[cfg(test)]
mod tests {
    use super::*;

    /// exp of the 2×2 block and its integrals by the 6×6 augmented matrix.
    fn block_reference(mm: &SMatrix<f64, 2, 2>, h: f64) -> [SMatrix<f64, 2, 2>; 3] {
        let mut aug = SMatrix::<f64, 6, 6>::zeros();
        aug.fixed_view_mut::<2, 2>(0, 0).copy_from(&(mm * h));
        for i in 0..4 {
            aug[(i, i + 2)] = h;
        }
        let e = aug.exp();
        [
            e.fixed_view::<2, 2>(0, 0).into_owned(),
            e.fixed_view::<2, 2>(0, 2).into_owned(),
            e.fixed_view::<2, 2>(0, 4).into_owned(),
        ]
    }

    fn rel(a: &SMatrix<f64, 2, 2>, b: &SMatrix<f64, 2, 2>) -> f64 {
        (a - b).amax() / b.amax()
    }

    #[test]
    fn blocks_match_the_augmented_exponential() {
        // Companion blocks [[0, 1], [−k, −d]]: underdamped, critical, ± 1e-9 and
        // − 1e-6 of it, overdamped, a stiff tyre, k ≈ 0, a Jordan block at 0, a
        // rigid body with a damper. (The exact checks, undamped ones included, are
        // tests/python/test_discretization.py.)
        let crit = |k: f64| 2.0 * k.sqrt();
        let cases = [
            (500.0, 18.75),
            (500.0, crit(500.0)),
            (500.0, crit(500.0) * (1.0 + 1e-9)),
            (500.0, crit(500.0) * (1.0 - 1e-9)),
            (500.0, crit(500.0) * (1.0 - 1e-6)),
            (500.0, 400.0),
            (2.5e6, 3000.0),
            (1e-30, 0.0),
            (0.0, 0.0),
            (0.0, 30.0),
        ];
        let mut worst = 0.0_f64;
        for (k, d) in cases {
            let mm = SMatrix::<f64, 2, 2>::new(0.0, 1.0, -k, -d);
            let (m, q) = (-0.5 * d, 0.25 * d * d - k);
            let nn = mm - SMatrix::<f64, 2, 2>::identity() * m;
            for i in 0..=70 {
                let h = 10f64.powf(-6.0 + i as f64 / 10.0);
                let b = block_phis(m, q, h);
                let f = |p: Pair| SMatrix::<f64, 2, 2>::identity() * p.c + nn * p.s;
                let [phi, psi, psi2] = block_reference(&mm, h);
                for (name, ours, reference) in
                    [("phi", f(b.phi), phi), ("psi", f(b.psi), psi), ("psi2", f(b.psi2), psi2)]
                {
                    // Φ against max(‖Φ‖, 1): the squarings of the expm round a Φ that
                    // has decayed by orders by more than 1e-12 of it (the exact check of
                    // those is tests/python/test_discretization.py, 40 digits).
                    let scale = if name == "phi" { reference.amax().max(1.0) } else { reference.amax() };
                    let e = (ours - reference).amax() / scale;
                    worst = worst.max(e);
                    // Against the double-precision expm, whose own rounding reaches
                    // 1e-12 here; the 1e-12 check against exact values is in Python.
                    assert!(e <= 1e-11, "k = {k}, d = {d}, h = {h:e}: {name} relative error {e:e}");
                }
                // Φ − I = MΨ (the difference Φ − I of the reference would round).
                let e = rel(&f(b.phi_minus_i), &(mm * psi));
                assert!(e <= 1e-11, "k = {k}, d = {d}, h = {h:e}: phi − I relative error {e:e}");
            }
        }
        eprintln!("2×2 blocks against the augmented expm: worst {worst:e}");
    }

    use crate::model::Mode;

    fn augmented(a: &M4, h: f64) -> StepMatrices {
        augmented_matrices(a, h)
    }

    fn show(e: &[f64]) -> String {
        e.iter().map(|v| format!("{v:.2e}")).collect::<Vec<_>>().join(", ")
    }

    fn rel4(a: &M4, b: &M4) -> f64 {
        (a - b).amax() / b.amax()
    }

    #[test]
    fn models_match_the_augmented_exponential_in_every_mode() {
        let mut worst = [0.0_f64; 4];
        let mut refused = Vec::new();
        for (name, p) in sweep_parameters() {
            for mode in 0..Mode::COUNT {
                let ss = StateSpace::for_mode(&p, Mode::from_index(mode));
                let Some(sp) = Spectral::new(&ss) else {
                    refused.push(format!("{name}, mode {mode}"));
                    continue;
                };
                let mut w = [0.0_f64; 4];
                for i in 0..=35 {
                    let h = 10f64.powf(-6.0 + i as f64 / 5.0);
                    let ours = sp.matrices(h);
                    let reference = augmented(&ss.a, h);
                    // Φ against max(‖Φ‖, 1), as for the blocks.
                    let e = [
                        (ours.phi - reference.phi).amax() / reference.phi.amax().max(1.0),
                        rel4(&ours.phi_minus_i, &reference.phi_minus_i),
                        rel4(&ours.psi, &reference.psi),
                        rel4(&ours.psi2, &reference.psi2),
                    ];
                    for k in 0..4 {
                        w[k] = w[k].max(e[k]);
                    }
                }
                eprintln!("{name}, mode {mode}: κ = {:.3e}, worst [Φ, Φ−I, Ψ, Ψ₂] {}", sp.projector_norm(), show(&w));
                for k in 0..4 {
                    worst[k] = worst[k].max(w[k]);
                }
            }
        }
        eprintln!("refused: {refused:?}; worst {}", show(&worst));
        // Against the double-precision expm: its own rounding, and the cases
        // cases where its squarings round more (h of seconds), stay below
        // 1e-10. The 1e-12 check against exact values is
        // tests/python/test_discretization.py.
        assert!(worst.iter().all(|&e| e <= 1e-10), "{}", show(&worst));
        assert_eq!(refused, ["d_A = 4919, d_R = 1000, mode 0"], "meeting real eigenvalues take the expm");
    }

    #[test]
    fn a_refused_splitting_falls_back_to_the_expm_and_is_counted() {
        use crate::solver::{Discretization, Solver, expm_fallbacks};
        let ss = StateSpace::new(&CLOSE_REAL_PAIRS);
        assert!(Spectral::new(&ss).is_none(), "the splitting of meeting real eigenvalues is refused");
        let mut solver = Solver::for_model(ss);
        assert!(!solver.uses_spectral());
        let before = expm_fallbacks();
        let (d, fresh) = solver.discretization_for(1e-3).unwrap();
        assert!(fresh);
        assert_eq!(*d, Discretization::new(&ss, 1e-3).unwrap(), "the fallback is the augmented expm");
        assert!(solver.exact(2e-3).is_ok());
        // The exact count (process-wide, so other tests here add to it): tests/expm_fallbacks.rs.
        assert!(expm_fallbacks() > before, "counted");
        // The default car takes the splitting in every mode.
        let p = Parameters { tire_lift_off: true, travel_limit: 0.03, c_stop: 2e5, ..Parameters::default() };
        for mode in 0..Mode::COUNT {
            assert!(Solver::for_model(StateSpace::for_mode(&p, Mode::from_index(mode))).uses_spectral(), "mode {mode}");
        }
    }

    #[test]
    fn a_discretization_is_a_function_of_the_model_and_h_alone() {
        use crate::solver::Solver;
        // Cached or not, after any other step sizes: the same bits (a restored
        // FMU state then steps bit-identically whatever the instance did before).
        let p = Parameters::default();
        let hs = [1e-3, 7.3e-4, 1e-3, 2.5e-2, 1.1e-3, 1e-3, 3.0, 7.3e-4];
        let mut a = Solver::new(&p);
        for (k, &h) in hs.iter().enumerate() {
            let cached = *a.discretization_for(h).unwrap().0;
            let fresh = *Solver::new(&p).discretization_for(h).unwrap().0;
            assert_eq!(cached, fresh, "step {k}, h = {h}");
            assert_eq!(cached, a.exact(h).unwrap(), "step {k}, h = {h}");
        }
    }
}
