//! Ride-quality metrics accumulated over a run.
//!
//! Definitions (T = elapsed time since initialization or reset):
//! - RMS body acceleration: sqrt(1/T ∫ a_A² dt);
//! - a_w: RMS of a_A filtered by the ISO 2631-1 weighting Wk (vertical,
//!   seated): band limiting (2nd-order Butterworth high-pass 0.4 Hz and
//!   low-pass 100 Hz), acceleration–velocity transition (f3 = f4 = 12.5 Hz,
//!   Q4 = 0.63) and upward step (f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz,
//!   Q6 = 0.91), realised as an 8-state filter;
//! - RMS suspension travel: sqrt(1/T ∫ (y_A − y_R)² dt);
//! - RMS dynamic tyre load over the static load: sqrt(1/T ∫ F_dyn² dt) / ((m_A + m_R)·g).
//!
//! The signals are sampled at the communication points. Between samples
//! a_A is taken linear (first-order hold), and the Wk filter is stepped
//! exactly for that input; the integrals use the trapezoidal rule. Both
//! are second-order accurate in the communication step.

use crate::solver::exp_argument_in_range;
use crate::spectral::{block_phis_pair, companion_invariants};
use nalgebra::{Complex, RowSVector, SMatrix, SVector};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, SQRT_2};

const NW: usize = 8;
/// Second-order sections of Wk.
const NS: usize = 4;

/// One section b(s)/a(s) = (b2 s² + b1 s + b0) / (s² + a1 s + a0).
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

fn wk_sections() -> [Biquad; 4] {
    let w = |f: f64| 2.0 * PI * f;
    let (w1, w2, w3, w4, w5, w6) = (w(0.4), w(100.0), w(12.5), w(12.5), w(2.37), w(3.35));
    let (q4, q5, q6) = (0.63, 0.91, 0.91);
    [
        Biquad { b: [1.0, 0.0, 0.0], a: [SQRT_2 * w1, w1 * w1] },
        Biquad { b: [0.0, 0.0, w2 * w2], a: [SQRT_2 * w2, w2 * w2] },
        Biquad { b: [0.0, w4 * w4 / w3, w4 * w4], a: [w4 / q4, w4 * w4] },
        Biquad { b: [1.0, w5 / q5, w5 * w5], a: [w6 / q6, w6 * w6] },
    ]
}

/// One section of the parallel form: z'' = −a0·z − a1·z' + input,
/// output β·z + α·z'.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// Denominator s² + a1·s + a0.
    pub a1: f64,
    /// Denominator s² + a1·s + a0.
    pub a0: f64,
    /// Numerator α·s + β.
    pub alpha: f64,
    /// Numerator α·s + β.
    pub beta: f64,
}

/// The Wk filter. (A, B, C) is the cascade of the four sections (the
/// definition, for |Wk| and as a reference); `sections` is the same
/// transfer function split into partial fractions, four independent
/// 2-state sections, which the metrics step: 4 blocks of 2×2 instead of a
/// dense 8×8 per step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WkFilter {
    /// System matrix of the cascade.
    pub a: SMatrix<f64, NW, NW>,
    /// Input vector of the cascade.
    pub b: SVector<f64, NW>,
    /// Output row of the cascade; its feed-through is 0.
    pub c: RowSVector<f64, NW>,
    /// The parallel form.
    pub sections: [Section; NS],
    /// max(1, a0, a1) over the sections (the range rule of a step size).
    pub largest_coefficient: f64,
}

impl WkFilter {
    /// The cascade of the four sections, each in controllable canonical form.
    pub fn new() -> Self {
        let mut a = SMatrix::<f64, NW, NW>::zeros();
        let mut b = SVector::<f64, NW>::zeros();
        // Output of the cascade so far as (row over states, feed-through from the input).
        let mut out_row = RowSVector::<f64, NW>::zeros();
        let mut out_d = 1.0;
        for (k, s) in wk_sections().iter().enumerate() {
            let i = 2 * k;
            let [b2, b1, b0] = s.b;
            let [a1, a0] = s.a;
            // x_i' = x_{i+1}; x_{i+1}' = −a0 x_i − a1 x_{i+1} + (input to this section)
            a[(i, i + 1)] = 1.0;
            a[(i + 1, i)] -= a0;
            a[(i + 1, i + 1)] -= a1;
            for j in 0..NW {
                a[(i + 1, j)] += out_row[j];
            }
            b[i + 1] += out_d;
            // This section's output: (b0 − b2 a0) x_i + (b1 − b2 a1) x_{i+1} + b2·input.
            let mut row = out_row * b2;
            row[i] += b0 - b2 * a0;
            row[i + 1] += b1 - b2 * a1;
            out_row = row;
            out_d *= b2;
        }
        debug_assert_eq!(out_d, 0.0);
        let sections = parallel_form(&wk_sections());
        let largest_coefficient = sections.iter().fold(1.0, |m: f64, s| m.max(s.a0).max(s.a1));
        Self { a, b, c: out_row, sections, largest_coefficient }
    }

    /// |Wk(j2πf)| of this realization.
    pub fn gain(&self, f: f64) -> f64 {
        let jw = Complex::new(0.0, 2.0 * PI * f);
        let m = SMatrix::<Complex<f64>, NW, NW>::from_fn(|r, c| {
            (if r == c { jw } else { Complex::new(0.0, 0.0) }) - Complex::new(self.a[(r, c)], 0.0)
        });
        let x = m.lu().solve(&self.b.map(|v| Complex::new(v, 0.0))).unwrap_or_default();
        {
            let g = (self.c.map(|v| Complex::new(v, 0.0)) * x)[(0, 0)];
            libm::hypot(g.re, g.im)
        }
    }
}

/// Partial fractions of Π N_k/D_k over the distinct complex pole pairs p_k:
/// the residue r_k = Π_j N_j(p_k) / ((p_k − p̄_k) Π_{j≠k} D_j(p_k)), and
/// r/(s − p) + r̄/(s − p̄) = (2 Re r · s − 2 Re(r p̄)) / D_k(s). Wk is
/// strictly proper (numerator degree 5, denominator 8), so there is no
/// direct term.
fn parallel_form(sections: &[Biquad; NS]) -> [Section; NS] {
    let num = |q: &Biquad, s: Complex<f64>| (s * q.b[0] + q.b[1]) * s + q.b[2];
    let den = |q: &Biquad, s: Complex<f64>| (s + q.a[0]) * s + q.a[1];
    std::array::from_fn(|k| {
        let [a1, a0] = sections[k].a;
        // Every section of Wk is underdamped (Q > 1/2): a complex pair.
        let p = Complex::new(-0.5 * a1, 0.5 * (4.0 * a0 - a1 * a1).sqrt());
        let mut r = sections.iter().fold(Complex::new(1.0, 0.0), |acc, q| acc * num(q, p));
        r /= p - p.conj();
        for (j, q) in sections.iter().enumerate() {
            if j != k {
                r /= den(q, p);
            }
        }
        Section { a1, a0, alpha: 2.0 * r.re, beta: -2.0 * (r * p.conj()).re }
    })
}

impl Default for WkFilter {
    fn default() -> Self {
        Self::new()
    }
}

/// The parallel Wk sections discretized exactly for a first-order-hold
/// input over h, as structure of arrays over the four sections (lane k is
/// section k), so one step is a few vector operations. With input a0 at
/// the start and a1 at the end, per section w⁺ = Φ w + A a0 + B a1
/// (A = g0 − g1/h, B = g1/h from the exponential). The metrics keep the
/// shifted state v = w − B a instead: then v⁺ = Φ v + E a0 with
/// E = A + Φ B, one input term less per state, and w = v + B a.
/// Aligned for 16-byte vector loads (32 made every step realign the stack).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(16))]
struct WkStep {
    /// Φ of each section: [[zz, zd], [dz, dd]].
    zz: [f64; NS],
    zd: [f64; NS],
    dz: [f64; NS],
    dd: [f64; NS],
    /// E = A + Φ B, the input term of the shifted state.
    ez: [f64; NS],
    ed: [f64; NS],
    /// B = g1/h, the shift.
    bz: [f64; NS],
    bd: [f64; NS],
    /// The output row: a_w = Σ β·z + α·z'.
    beta: [f64; NS],
    alpha: [f64; NS],
    /// The output of the shift: Σ β·bz + α·bd (a_w = output(v) + ob·a).
    ob: f64,
    h: f64,
}

impl WkStep {
    /// All terms 0.
    const EMPTY: Self = {
        let z = [0.0; NS];
        Self { zz: z, zd: z, dz: z, dd: z, ez: z, ed: z, bz: z, bd: z, beta: z, alpha: z, ob: 0.0, h: 0.0 }
    };

    /// The discretization for step size h, or None where it is refused.
    fn new(f: &WkFilter, h: f64) -> Option<Self> {
        let mut step = Self::EMPTY;
        (!Self::refuses(f, h)).then(|| {
            step.fill(f, h);
            step
        })
    }

    /// Whether step size h is refused: so short that 1/h overflows
    /// (subnormal h: infinite 1/T in the RMS values and B = g1/h), or beyond
    /// the augmented matrix's range rule (every a0, a1 ≥ 0), as before.
    fn refuses(f: &WkFilter, h: f64) -> bool {
        !((1.0 / h).is_finite() && exp_argument_in_range([f.largest_coefficient * h, h].iter()))
    }

    /// [`Self::new`] written over `self` (a cache entry, without copies),
    /// for an h that [`Self::refuses`] accepts.
    fn fill(&mut self, f: &WkFilter, h: f64) {
        let inv_h = 1.0 / h;
        self.h = h;
        // The section's A = [[0, 1], [−a0, −a1]] is a 2×2 block: m = −a1/2,
        // q = m² − a0, N = A − m I = [[a1/2, 1], [−a0, −a1/2]]; f(A) = c I + s N.
        // The four blocks first, then the products lane by lane (vectorized).
        let sec = &f.sections;
        let half: [f64; NS] = std::array::from_fn(|k| 0.5 * sec[k].a1);
        let mq: [_; NS] = std::array::from_fn(|k| companion_invariants(sec[k].a1, sec[k].a0));
        let [p0, p1] = block_phis_pair([mq[0].0, mq[1].0], [mq[0].1, mq[1].1], h);
        let [p2, p3] = block_phis_pair([mq[2].0, mq[3].0], [mq[2].1, mq[3].1], h);
        let p = [p0, p1, p2, p3];
        for k in 0..NS {
            let (zz, zd, dz, dd) = (
                p[k].phi.c + p[k].phi.s * half[k],
                p[k].phi.s,
                -sec[k].a0 * p[k].phi.s,
                p[k].phi.c - p[k].phi.s * half[k],
            );
            // Input a0 + s·t: Ψ b responds to a0, Ψ₂ b to the slope s = (a1 − a0)/h (b = [0, 1]).
            let (g0z, g0d) = (p[k].psi.s, p[k].psi.c - p[k].psi.s * half[k]);
            let (bz, bd) = (p[k].psi2.s * inv_h, (p[k].psi2.c - p[k].psi2.s * half[k]) * inv_h);
            let (az, ad) = (g0z - bz, g0d - bd);
            (self.zz[k], self.zd[k], self.dz[k], self.dd[k]) = (zz, zd, dz, dd);
            (self.bz[k], self.bd[k]) = (bz, bd);
            (self.ez[k], self.ed[k]) = (az + (zz * bz + zd * bd), ad + (dz * bz + dd * bd));
            (self.beta[k], self.alpha[k]) = (sec[k].beta, sec[k].alpha);
        }
        let t = |k: usize| self.beta[k] * self.bz[k] + self.alpha[k] * self.bd[k];
        self.ob = (t(0) + t(1)) + (t(2) + t(3));
    }

    /// The shifted state after the step, for input a0 at its start.
    fn advance_shifted(&self, v: &WkState, a0: f64) -> [f64; NW] {
        let (z, dz) = (&v.0[..NS], &v.0[NS..]);
        let mut out = [0.0; NW];
        for k in 0..NS {
            out[k] = (self.zz[k] * z[k] + self.zd[k] * dz[k]) + self.ez[k] * a0;
            out[NS + k] = (self.dz[k] * z[k] + self.dd[k] * dz[k]) + self.ed[k] * a0;
        }
        out
    }

    /// The weighted acceleration of a filter state.
    fn output(&self, w: &WkState) -> f64 {
        let t = |k: usize| self.beta[k] * w.0[k] + self.alpha[k] * w.0[NS + k];
        (t(0) + t(2)) + (t(1) + t(3))
    }
}

/// The Wk filter state: z of the four parallel sections, then their z'.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[repr(C, align(16))]
#[serde(transparent)]
pub struct WkState(pub [f64; NW]);

/// A tyre-load metric relative to the static load: `v` times
/// [`static_load_scale`].
pub fn per_static_load(v: f64, static_load: f64) -> f64 {
    v * static_load_scale(static_load)
}

/// 1 / static load, or 0 when there is none to compare with: zero, or so
/// small (a subnormal g) that its reciprocal overflows, which would make
/// the metric ∞ or NaN. A product, so the value read after every step needs
/// no division when the scale is kept.
pub fn static_load_scale(static_load: f64) -> f64 {
    let scale = 1.0 / static_load;
    if static_load > 0.0 && scale.is_finite() { scale } else { 0.0 }
}

/// 0 for subnormal values: physically nothing, and they make every
/// floating-point operation on them very slow.
pub fn flush_subnormal(v: f64) -> f64 {
    if v.abs() < f64::MIN_POSITIVE { 0.0 } else { v }
}

/// Below this a signal is physically zero, and the states behind it decay
/// towards the subnormal range: [`flush_states`] is then due.
pub const NEARLY_ZERO: f64 = 1e-200;

/// The states with subnormal entries set to 0, when `signal` (an output of
/// them, from the step before) is [`NEARLY_ZERO`]: a decaying state nears
/// the subnormal range only with its outputs, so the per-entry test runs
/// only then and not on every step.
pub fn flush_states<const N: usize>(states: [f64; N], signal: f64) -> [f64; N] {
    if signal.abs() < NEARLY_ZERO { states.map(flush_subnormal) } else { states }
}

/// The signals sampled at one communication point. The first sample is
/// taken as it is, so it may be non-finite (an input so large that an output
/// overflows); every later one is finite, as a step that would sample a
/// non-finite value is refused. Serialized by [`exact_f64`], which keeps
/// non-finite values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Body acceleration \[m/s²\].
    #[serde(with = "exact_f64")]
    pub a_body: f64,
    /// Suspension travel \[m\].
    #[serde(with = "exact_f64")]
    pub travel: f64,
    /// Dynamic tyre force \[N\].
    #[serde(with = "exact_f64")]
    pub tire_force: f64,
}

/// Every f64 exactly, as serde field codec (`#[serde(with = "exact_f64")]`):
/// a finite value as a JSON number (exact with serde_json's
/// `float_roundtrip`), a non-finite one, which JSON has no number for (serde_json
/// writes `null` and cannot read it back), as the string `"inf"`, `"-inf"`
/// or `"nan:"` and its 16 hex digits of bits (a NaN's sign and payload kept).
pub mod exact_f64 {
    use serde::Serializer;
    use serde::de::{self, Deserializer, Visitor};
    use std::fmt;

    /// Write `v`.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        match *v {
            v if v.is_finite() => s.serialize_f64(v),
            f64::INFINITY => s.serialize_str("inf"),
            f64::NEG_INFINITY => s.serialize_str("-inf"),
            v => s.serialize_str(&format!("nan:{:016x}", v.to_bits())),
        }
    }

    /// Read what [`serialize`] wrote.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        d.deserialize_any(Exact)
    }

    struct Exact;

    impl Visitor<'_> for Exact {
        type Value = f64;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a number, \"inf\", \"-inf\" or \"nan:\" and 16 hex digits")
        }

        fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
            Ok(v)
        }

        // Integral JSON numbers arrive as integers; all of them are exact f64
        // when written by `serialize` (which writes `1.0`, not `1`), and the
        // conversion rounds as the JSON number would otherwise.
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
            Ok(v as f64)
        }

        fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
            Ok(v as f64)
        }

        fn visit_str<E: de::Error>(self, v: &str) -> Result<f64, E> {
            let nan = |hex: &str| {
                let bits = u64::from_str_radix(hex, 16).ok().filter(|_| hex.len() == 16)?;
                Some(f64::from_bits(bits)).filter(|x| x.is_nan())
            };
            match v {
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                _ => {
                    v.strip_prefix("nan:").and_then(nan).ok_or_else(|| E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
        }
    }
}

/// The accumulated metrics: integrals, the Wk filter state and the last sample.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RideMetrics {
    /// Elapsed time \[s\].
    pub time: f64,
    /// ∫ a_A², ∫ a_w², ∫ travel², ∫ F_dyn² so far.
    pub integrals: [f64; 4],
    /// The Wk filter state shifted for the last step: v = w − B a_last with
    /// the B of the step size `wk_shift_h` (renamed with each change of
    /// layout, from `filter`, `wk_sections` and `wk_state`, so a state saved
    /// by an older build is refused).
    pub wk_shifted: WkState,
    /// The canonical step size whose B shifts `wk_shifted`; 0: no shift
    /// (the state itself, as at the start).
    pub wk_shift_h: f64,
    /// The last sample (start of the next interval).
    pub last: Sample,
    /// The weighted acceleration at the last sample.
    pub a_w_last: f64,
    #[serde(skip)]
    steps: [Option<WkStep>; 2],
    /// How often the filter was discretized (a diagnostic, not state).
    #[serde(skip)]
    discretizations: u64,
}

/// The metric values.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RideValues {
    /// RMS body acceleration \[m/s²\].
    pub rms_body_acceleration: f64,
    /// Wk-weighted RMS body acceleration a_w \[m/s²\].
    pub a_w: f64,
    /// RMS suspension travel \[m\].
    pub rms_travel: f64,
    /// RMS dynamic tyre load over the static load \[1\].
    pub rms_tire_load_ratio: f64,
}

impl RideMetrics {
    /// Start accumulating from this sample.
    pub fn start(first: Sample) -> Self {
        Self { last: first, ..Self::default() }
    }

    /// Add the interval of length h, starting at clock time t, ending with
    /// `next`. Returns false, changing nothing, if the result would not be
    /// finite (values far outside any physical range).
    pub fn add(&mut self, filter: &WkFilter, h: f64, t: f64, next: Sample) -> bool {
        // Same rule as the model's cache: the filter is discretized for the
        // canonical step, which depends only on (h, t).
        let Sample { a_body, travel, tire_force } = next;
        self.add_step(filter, h, crate::solver::canonical_step(h, t), a_body, travel, tire_force)
    }

    /// [`Self::add`] with the canonical step `hc` of (h, t) already known,
    /// the sample by its values (in registers: a [`Sample`] argument goes
    /// through memory, stored by field and loaded by pairs, which the store
    /// buffer cannot forward).
    pub fn add_step(&mut self, filter: &WkFilter, h: f64, hc: f64, a_body: f64, travel: f64, tire_force: f64) -> bool {
        let next = Sample { a_body, travel, tire_force };
        // Two entries, like the model's cache: a master's h = t_(k+1) − t_k
        // can round to two neighbouring canonical steps in turn, and one
        // entry would then recompute the exponentials every step.
        let hit = |s: &Option<WkStep>| s.as_ref().is_some_and(|s| s.h.to_bits() == hc.to_bits());
        let slot = if hit(&self.steps[0]) {
            0
        } else if hit(&self.steps[1]) {
            1
        } else {
            // Replace the entry the last step did not use, in place.
            let last = |s: &Option<WkStep>| s.as_ref().is_some_and(|s| s.h.to_bits() == self.wk_shift_h.to_bits());
            let slot = usize::from(!last(&self.steps[1]));
            // A step size beyond any use: refused, nothing changed.
            if WkStep::refuses(filter, hc) {
                return false;
            }
            self.steps[slot].get_or_insert(WkStep::EMPTY).fill(filter, hc);
            self.discretizations += 1;
            slot
        };
        let Some(step) = &self.steps[slot] else { return false };
        let (a0, aw0) = (self.last.a_body, self.a_w_last);
        // The state is shifted by the last step's B; a new step size needs
        // it shifted by its own (fmpy's h alternates between two canonical
        // steps, a fixed h never does).
        let v = if step.h.to_bits() == self.wk_shift_h.to_bits() {
            self.wk_shifted
        } else {
            match self.reshifted(filter, step) {
                Some(v) => v,
                None => return false,
            }
        };
        let Some(step) = &self.steps[slot] else { return false };
        // Subnormal filter states (a long rest) would make every step ~50× slower.
        // The trigger is the smaller of the filter's input and output: the
        // fast sections follow the input, the slow one carries a_w.
        let v1 = WkState(flush_states(step.advance_shifted(&v, a0), a0.abs().min(aw0.abs())));
        let aw1 = step.output(&v1) + step.ob * next.a_body;
        let trap = |a: f64, b: f64| 0.5 * h * (a * a + b * b);
        let integrals = [
            self.integrals[0] + trap(a0, next.a_body),
            self.integrals[1] + trap(aw0, aw1),
            self.integrals[2] + trap(self.last.travel, next.travel),
            self.integrals[3] + trap(self.last.tire_force, next.tire_force),
        ];
        // One sum is finite only if every term is (an overflowing sum of
        // finite terms also refuses: such values are far outside any use).
        // The integrals suffice: ∫a_w² holds a_w, and a_w holds every filter
        // state with a nonzero weight (tested), so a non-finite state makes
        // it non-finite too.
        if !((integrals[0] + integrals[1]) + (integrals[2] + integrals[3])).is_finite() {
            return false;
        }
        self.integrals = integrals;
        self.wk_shifted = v1;
        self.wk_shift_h = step.h;
        self.a_w_last = aw1;
        self.time += h;
        self.last = next;
        true
    }

    /// The B the state is shifted by: from the cached discretization of
    /// its step size, else computed (after a restore); 0 for no shift.
    /// `None` if that step size cannot be discretized (a checked state
    /// rules it out).
    fn shift_b(&self, filter: &WkFilter) -> Option<([f64; NS], [f64; NS])> {
        if self.wk_shift_h == 0.0 {
            return Some(([0.0; NS], [0.0; NS]));
        }
        match self.steps.iter().flatten().find(|s| s.h.to_bits() == self.wk_shift_h.to_bits()) {
            Some(s) => Some((s.bz, s.bd)),
            None => WkStep::new(filter, self.wk_shift_h).map(|s| (s.bz, s.bd)),
        }
    }

    /// The filter state itself, w = v + B a_last.
    pub fn filter_state(&self, filter: &WkFilter) -> Option<WkState> {
        let (bz, bd) = self.shift_b(filter)?;
        let (mut w, a) = (self.wk_shifted.0, self.last.a_body);
        for k in 0..NS {
            w[k] += bz[k] * a;
            w[NS + k] += bd[k] * a;
        }
        Some(WkState(w))
    }

    /// The state shifted for `step` instead of the last step's size:
    /// v + (B_last − B) a_last (not rare: fmpy's h alternates between two
    /// canonical steps).
    fn reshifted(&self, filter: &WkFilter, step: &WkStep) -> Option<WkState> {
        let (bz, bd) = self.shift_b(filter)?;
        let (mut v, a) = (self.wk_shifted.0, self.last.a_body);
        for k in 0..NS {
            v[k] += (bz[k] - step.bz[k]) * a;
            v[NS + k] += (bd[k] - step.bd[k]) * a;
        }
        Some(WkState(v))
    }

    /// The four RMS values so far (0 a_A, 1 a_w, 2 travel, 3 F_dyn; 0 before
    /// any time has passed).
    pub fn rms_all(&self) -> [f64; 4] {
        // The integrals are finite and ≥ 0, so before any time has passed
        // I·0 = 0.
        let inv_t = if self.time > 0.0 { 1.0 / self.time } else { 0.0 };
        self.integrals.map(|i| (i * inv_t).sqrt())
    }

    /// d/dT and d²/dT² of metric `i`'s RMS (0 ∫a_A², 1 ∫a_w², 2 ∫travel²,
    /// 3 ∫F_dyn²), read as the continuous-time RMS(T) = sqrt(I(T)/T) with
    /// I' = s², for the signal s at T (the last sample) and its rate `ds`:
    /// with f = I/T, f' = (s² − f)/T, f'' = 2(s·s' − f')/T,
    /// RMS' = f'/(2 RMS), RMS'' = f''/(2 RMS) − f'²/(4 RMS³).
    /// While the RMS is 0 (no time yet, or a signal that was 0 throughout,
    /// where the true slope is 0 or unbounded) both are reported as 0.
    pub fn rms_derivatives(&self, i: usize, ds: f64) -> [f64; 2] {
        let s = match i {
            0 => self.last.a_body,
            1 => self.a_w_last,
            2 => self.last.travel,
            _ => self.last.tire_force,
        };
        let t = self.time;
        let f = if t > 0.0 { self.integrals[i] / t } else { 0.0 };
        if f.is_nan() || f <= 0.0 {
            return [0.0, 0.0];
        }
        let rms = f.sqrt();
        let fp = (s * s - f) / t;
        let fpp = 2.0 * (s * ds - fp) / t;
        [fp / (2.0 * rms), fpp / (2.0 * rms) - fp * fp / (4.0 * rms * rms * rms)]
    }

    /// The rate of the weighted acceleration at the last sample: per
    /// section d/dt (β z + α z') = β z' + α (a_A − a0 z − a1 z').
    pub fn weighted_rate(&self, filter: &WkFilter) -> f64 {
        let Some(w) = self.filter_state(filter) else { return f64::NAN };
        let w = &w.0;
        let a = self.last.a_body;
        filter.sections.iter().enumerate().fold(0.0, |rate, (k, s)| {
            let (z, dz) = (w[k], w[NS + k]);
            rate + s.beta * dz + s.alpha * (a - s.a0 * z - s.a1 * dz)
        })
    }

    /// The metrics so far (zero before any time has passed).
    pub fn values(&self, static_load: f64) -> RideValues {
        let [a, a_w, travel, load] = self.rms_all();
        RideValues {
            rms_body_acceleration: a,
            a_w,
            rms_travel: travel,
            rms_tire_load_ratio: per_static_load(load, static_load),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wk_matches_the_tabulated_weights_of_iso_2631_1() {
        // ISO 2631-1:1997 Table 3, Wk (factors); the table rounds to 3 digits.
        let table = [
            (0.5, 0.418),
            (1.0, 0.482),
            (2.0, 0.531),
            (4.0, 0.967),
            (5.0, 1.039),
            (8.0, 1.036),
            (16.0, 0.768),
            (31.5, 0.405),
            (63.0, 0.186),
        ];
        let f = WkFilter::new();
        for (freq, w) in table {
            let g = f.gain(freq);
            assert!((g / w - 1.0).abs() < 2e-3, "{freq} Hz: {g} vs {w}");
        }
    }

    /// The cascade's complex response C (jω − A)⁻¹ B.
    fn cascade_response(f: &WkFilter, w: f64) -> Complex<f64> {
        let jw = Complex::new(0.0, w);
        let m = SMatrix::<Complex<f64>, NW, NW>::from_fn(|r, c| {
            (if r == c { jw } else { Complex::new(0.0, 0.0) }) - Complex::new(f.a[(r, c)], 0.0)
        });
        let x = m.lu().solve(&f.b.map(|v| Complex::new(v, 0.0))).unwrap();
        (f.c.map(|v| Complex::new(v, 0.0)) * x)[(0, 0)]
    }

    #[test]
    fn every_filter_state_has_a_finite_nonzero_weight_in_a_w() {
        // The finiteness check of a step relies on it (see add_step).
        let step = WkStep::new(&WkFilter::new(), 1e-3).unwrap();
        for k in 0..NS {
            for w in [step.beta[k], step.alpha[k]] {
                assert!(w.is_finite() && w != 0.0, "section {k}: weight {w}");
            }
        }
        // So an infinite state, or one so large that a_w² overflows, is refused.
        let f = WkFilter::new();
        for k in 0..NW {
            for v in [f64::INFINITY, f64::NAN, 1e300] {
                let mut m = RideMetrics::start(Sample::default());
                m.wk_shifted.0[k] = v;
                let data = |m: &RideMetrics| format!("{:?}", (m.time, m.integrals, m.wk_shifted, m.last, m.a_w_last));
                let before = data(&m);
                assert!(!m.add(&f, 1e-3, 0.0, Sample::default()), "state {k} = {v}");
                assert_eq!(data(&m), before, "a refused step changes nothing");
            }
        }
    }

    #[test]
    fn a_sample_serializes_every_f64_exactly() {
        // Non-finite values (an output that overflowed at initialization),
        // both NaN signs and a payload, -0.0, subnormals and the extremes.
        let nan = |bits: u64| f64::from_bits(bits);
        let values = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            nan(0x7ff8_0000_0000_0000),
            nan(0xfff8_0000_0000_0000),
            nan(0x7ff0_0000_dead_beef),
            -0.0,
            0.0,
            5e-324,
            f64::MAX,
            -f64::MAX,
            0.1 + 0.2,
            1.0,
            -3.0,
        ];
        for v in values {
            for s in [
                Sample { a_body: v, travel: 1.5, tire_force: -2.0 },
                Sample { a_body: 0.25, travel: v, tire_force: 7.0 },
                Sample { a_body: -1e-3, travel: 0.0, tire_force: v },
            ] {
                let json = serde_json::to_string(&s).unwrap();
                let back: Sample = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{json}: {e}"));
                let bits = |s: &Sample| [s.a_body, s.travel, s.tire_force].map(f64::to_bits);
                assert_eq!(bits(&back), bits(&s), "{json}");
                assert_eq!(serde_json::to_string(&back).unwrap(), json);
            }
        }
        let inf = Sample { a_body: 0.0, travel: 0.0, tire_force: f64::INFINITY };
        assert_eq!(serde_json::to_string(&inf).unwrap(), r#"{"a_body":0.0,"travel":0.0,"tire_force":"inf"}"#);
        // What the codec does not write is refused.
        for bad in ["null", "\"Infinity\"", "\"nan:7ff0000000000000\"", "\"nan:7ff8\"", "\"nan:xyz\"", "true"] {
            let json = format!(r#"{{"a_body":0.0,"travel":0.0,"tire_force":{bad}}}"#);
            assert!(serde_json::from_str::<Sample>(&json).is_err(), "{json} accepted");
        }
    }

    #[test]
    fn the_tyre_load_scale_is_finite_for_every_static_load() {
        assert_eq!(static_load_scale(2000.0), 1.0 / 2000.0);
        // None to compare with: zero, negative, NaN, or too small to invert.
        for s in [0.0, -1.0, f64::NAN, 1e-320, 5e-324] {
            assert_eq!(static_load_scale(s), 0.0, "static load {s:e}");
            assert_eq!(per_static_load(0.0, s), 0.0, "static load {s:e}");
            assert_eq!(per_static_load(12.5, s), 0.0, "static load {s:e}");
        }
    }

    #[test]
    fn parallel_sections_are_the_cascade_transfer_function() {
        let f = WkFilter::new();
        for k in 0..=60 {
            let w = 2.0 * PI * 10f64.powf(-2.0 + 5.0 * k as f64 / 60.0); // 0.01 Hz … 1 kHz
            let jw = Complex::new(0.0, w);
            let parallel: Complex<f64> =
                f.sections.iter().map(|s| (jw * s.alpha + s.beta) / ((jw + s.a1) * jw + s.a0)).sum();
            let cascade = cascade_response(&f, w);
            assert!((parallel - cascade).norm() <= 1e-12 * cascade.norm(), "{w} rad/s: {parallel} vs {cascade}");
        }
    }

    /// The dense 8×8 cascade discretized for h (one 10×10 exponential):
    /// Φ, and the responses to the input value and to its slope.
    fn cascade_step(f: &WkFilter, h: f64) -> (SMatrix<f64, NW, NW>, SVector<f64, NW>, SVector<f64, NW>) {
        let mut m = SMatrix::<f64, 10, 10>::zeros();
        m.fixed_view_mut::<NW, NW>(0, 0).copy_from(&(f.a * h));
        m.fixed_view_mut::<NW, 1>(0, NW).copy_from(&(f.b * h));
        m[(NW, NW + 1)] = h;
        let e = m.exp();
        (
            e.fixed_view::<NW, NW>(0, 0).into_owned(),
            e.fixed_view::<NW, 1>(0, NW).into_owned(),
            e.fixed_view::<NW, 1>(0, NW + 1).into_owned(),
        )
    }

    #[test]
    fn parallel_stepping_matches_the_cascade_stepped_exactly() {
        // The same FOH input through the dense cascade and through the
        // metrics' shifted parallel sections: at a fixed h, with h changing
        // every step (each change re-shifts the state), and across a
        // serialized copy (which restores without the cached
        // discretizations and must continue bit-identically).
        let f = WkFilter::new();
        let signal = |t: f64| 2.0 * (2.0 * PI * 1.3 * t).sin() + 0.7 * (2.0 * PI * 9.0 * t * (1.0 + t)).cos() - 0.3;
        let sample = |t: f64| Sample { a_body: signal(t), travel: 0.0, tire_force: 0.0 };
        let fixed = |_: usize| 1e-3;
        let changing = |k: usize| [1e-3, 0.7e-3, 1e-3, 1.3e-3, 1.3e-3][k % 5];
        for (case, h_of) in [("fixed h", &fixed as &dyn Fn(usize) -> f64), ("changing h", &changing)] {
            let mut metrics = RideMetrics::start(sample(0.0));
            let mut x = SVector::<f64, NW>::zeros();
            let (mut worst, mut peak, mut t0) = (0.0_f64, 0.0_f64, 0.0);
            let mut copy: Option<RideMetrics> = None;
            for k in 1..=5000 {
                let h = h_of(k);
                let t1 = t0 + h;
                let (phi, g0, g1) = cascade_step(&f, h);
                x = phi * x + g0 * signal(t0) + g1 * ((signal(t1) - signal(t0)) / h);
                assert!(metrics.add(&f, h, t0, sample(t1)));
                let cascade = (f.c * x)[0];
                worst = worst.max((metrics.a_w_last - cascade).abs());
                peak = peak.max(cascade.abs());
                if k == 2500 {
                    let json = serde_json::to_string(&metrics).unwrap();
                    let restored: RideMetrics = serde_json::from_str(&json).unwrap();
                    assert_eq!(restored.weighted_rate(&f).to_bits(), metrics.weighted_rate(&f).to_bits(), "{case}");
                    copy = Some(restored);
                }
                if let Some(c) = copy.as_mut().filter(|_| k > 2500) {
                    assert!(c.add(&f, h, t0, sample(t1)));
                    assert_eq!(c.a_w_last.to_bits(), metrics.a_w_last.to_bits(), "{case}, step {k}: restored copy");
                }
                t0 = t1;
            }
            assert!(peak > 0.5, "{case}: the test signal passes the filter: peak {peak}");
            eprintln!("{case}: parallel vs cascade: worst {worst:e}, peak {peak}");
            // Both are exact discretizations; they differ by rounding (measured 6e-13 of the peak).
            assert!(worst <= 1e-11 * peak, "{case}: parallel vs cascade: {worst:e} (peak {peak})");
        }
    }

    #[test]
    fn the_weighted_rate_is_the_filters_own() {
        // d a_w/dt from the unshifted state against central differences of
        // the filter driven by a smooth signal.
        let f = WkFilter::new();
        let signal = |t: f64| (2.0 * PI * 2.0 * t).sin();
        let h = 1e-4;
        let mut m = RideMetrics::start(Sample { a_body: signal(0.0), ..Sample::default() });
        let mut history = Vec::new();
        for k in 0..20_000 {
            let t = k as f64 * h;
            assert!(m.add(&f, h, t, Sample { a_body: signal(t + h), ..Sample::default() }));
            history.push((m.a_w_last, m.weighted_rate(&f)));
        }
        for k in [5_000, 12_345, 19_000] {
            let fd = (history[k + 1].0 - history[k - 1].0) / (2.0 * h);
            let rate = history[k].1;
            assert!((rate - fd).abs() <= 1e-4 * rate.abs().max(1.0), "step {k}: {rate} vs {fd}");
        }
    }

    #[test]
    fn a_master_clock_discretizes_the_filter_only_when_the_grid_changes() {
        // fmpy's pattern: t_k = k·1 ms, h = t_(k+1) − t_k, over 100 s. The
        // canonical step takes at most two neighbouring values per binade of
        // t, which the two cache entries hold.
        let f = WkFilter::new();
        let mut m = RideMetrics::start(Sample::default());
        for k in 0..100_000 {
            let (t, t1) = (k as f64 * 1e-3, (k + 1) as f64 * 1e-3);
            let a = (7.0 * t1).sin();
            assert!(m.add(&f, t1 - t, t, Sample { a_body: a, travel: 0.0, tire_force: 0.0 }));
        }
        // 100 s spans the binades up to 64 … 128 s: a few per binade at most.
        assert!(m.discretizations <= 24, "{} discretizations in 100 000 steps", m.discretizations);
    }

    #[test]
    fn rms_derivatives_match_the_closed_form_of_a_running_rms() {
        // s(t) = a + b·sin(ωt): I(T) = a²T + 2ab(1 − cos ωT)/ω + b²(T/2 − sin 2ωT/(4ω)).
        let (a, b, w) = (0.3, 1.2, 7.0);
        let s = |t: f64| a + b * (w * t).sin();
        let ds = |t: f64| b * w * (w * t).cos();
        let integral = |t: f64| {
            a * a * t + 2.0 * a * b * (1.0 - (w * t).cos()) / w + b * b * (t / 2.0 - (2.0 * w * t).sin() / (4.0 * w))
        };
        let rms = |t: f64| (integral(t) / t).sqrt();
        for t in [0.05, 0.4, 1.3, 5.0] {
            let m = RideMetrics {
                time: t,
                integrals: [integral(t), 0.0, 0.0, 0.0],
                last: Sample { a_body: s(t), ..Sample::default() },
                ..RideMetrics::default()
            };
            let [d1, d2] = m.rms_derivatives(0, ds(t));
            // Central differences of the closed form, step chosen for each order.
            let e = 1e-5;
            let fd1 = (rms(t + e) - rms(t - e)) / (2.0 * e);
            let e = 1e-4;
            let fd2 = (rms(t + e) - 2.0 * rms(t) + rms(t - e)) / (e * e);
            assert!((d1 - fd1).abs() <= 1e-8 * fd1.abs().max(1.0), "T = {t}: {d1} vs {fd1}");
            assert!((d2 - fd2).abs() <= 1e-5 * fd2.abs().max(1.0), "T = {t}: {d2} vs {fd2}");
        }
        assert_eq!(RideMetrics::default().rms_derivatives(0, 1.0), [0.0, 0.0], "before any time");
    }

    #[test]
    fn rms_of_a_sine_is_amplitude_over_sqrt2_and_a_w_applies_wk() {
        let filter = WkFilter::new();
        let (amp, f, h) = (2.0, 4.0, 1e-4);
        let w = 2.0 * PI * f;
        let sample = |t: f64| Sample { a_body: amp * (w * t).sin(), travel: 0.01, tire_force: 300.0 * (w * t).cos() };
        let mut m = RideMetrics::start(sample(0.0));
        let n = 200_000; // 20 s: the filter transient (0.4 Hz high-pass) has died out by the end's average
        for k in 1..=n {
            m.add(&filter, h, (k - 1) as f64 * h, sample(k as f64 * h));
        }
        let v = m.values(3000.0);
        assert!((v.rms_body_acceleration - amp / SQRT_2).abs() < 1e-6, "{}", v.rms_body_acceleration);
        assert!((v.rms_travel - 0.01).abs() < 1e-12);
        assert!((v.rms_tire_load_ratio - 0.1 / SQRT_2).abs() < 1e-6);
        let expected = amp / SQRT_2 * filter.gain(f);
        assert!((v.a_w / expected - 1.0).abs() < 5e-3, "{} vs {expected}", v.a_w);
    }
}
