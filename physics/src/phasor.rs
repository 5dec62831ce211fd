//! The road's sinusoids as phasors advanced in time, and the sums the
//! stepping needs from them.
//!
//! The particular solution of the road sinusoids in a mode is
//! X_p(t) = Σ_k Im(G_k z_k(t)) with z_k(t) = e^{i(ω_k t + φ_k)}, the road
//! y(t) = Σ_k a_k Im z_k, ẏ(t) = Σ_k a_k ω_k Re z_k. Evaluated directly that
//! is a `sin_cos` per sinusoid and time. [`RoadPhasors`] keeps a chain
//! w_k = z_k(t_a) e^{iω_k n δ}: evaluated directly at an anchor time t_a,
//! then advanced sub-step by sub-step with one complex product by the
//! cached e^{iω_k δ} (δ the canonical sub-step, see
//! [`super::solver::canonical_step`]), computing X_p, y and ẏ in the same
//! pass. The clock's times are the master's, which differ from
//! t_a + n·δ by the rounding of t and of δ; the sums are taken at the
//! clock's time t itself, of w_k (1 + iω_k ε) with ε = t − (t_a + n·δ)
//! computed exactly (|ω ε| ≤ [`MAX_PHASE_CORRECTION`], so the neglected
//! (ω ε)²/2 is far below rounding). The chain is anchored again on the
//! direct evaluation every [`MAX_CHAIN`] products and whenever δ changes,
//! so the rounding of the products never adds up beyond a few hundred ulps.
//!
//! The phasors are a function of the [`RoadClock`] alone (anchor time,
//! sub-step, number of products since the anchor, time): an FMU state
//! holds the clock and rebuilds the same bits.
//!
//! Sums run over eight lanes in a fixed order (no reassociation, no fused
//! multiply-add), so the compiler vectorizes them and every platform gives
//! the same bits.

use super::model::{Mode, NX, State};
use super::road::{Sinusoid, phase_sin_cos};
use nalgebra::{Complex, SVector};

/// The sums of a pass: X_p (NX) and the road's y and ẏ.
const SUMS: usize = NX + 2;
/// Columns taken together: four partial sums, so the additions do not wait
/// on each other.
const COLUMNS: usize = 4;
/// The sinusoids are padded to a multiple of this.
const L: usize = 8;
/// Products by e^{iω_k δ} before the chain is anchored again on the direct
/// evaluation (each adds at most about an ulp to every phasor).
pub const MAX_CHAIN: u32 = 256;

/// Largest |ω ε| of the first-order phase correction (beyond it the chain
/// is anchored again): (ω ε)²/2 stays below 1e-14.
pub const MAX_PHASE_CORRECTION: f64 = 1e-7;

/// Whether the sums at `at` serve for time `t`: the same time up to the
/// clock's rounding (a master's t_k = k·h differs from t_(k-1) + h by an
/// ulp or so; the phase error ω·Δt is the size of the rounding of ω·t).
#[inline]
fn same_time(at: f64, t: f64) -> bool {
    (t - at).abs() <= 4.0 * f64::EPSILON * t.abs()
}

/// What defines the phasors: evaluated directly at `anchor`, advanced
/// `steps` times by e^{iω h}, their sums taken at time `t`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RoadClock {
    /// Time of the sums (NaN: no phasors).
    pub t: f64,
    /// Time of the direct evaluation they started from.
    pub anchor: f64,
    /// The sub-step of the chain (0 before the first sub-step).
    pub h: f64,
    /// Products since the anchor (at most [`MAX_CHAIN`]).
    pub steps: u32,
}

impl Default for RoadClock {
    fn default() -> Self {
        Self { t: f64::NAN, anchor: f64::NAN, h: 0.0, steps: 0 }
    }
}

impl RoadClock {
    /// Whether it describes phasors that can be rebuilt (from an FMU state).
    pub fn is_valid(&self) -> bool {
        self.t.is_finite()
            && self.anchor.is_finite()
            && self.h.is_finite()
            && self.h >= 0.0
            && self.steps <= MAX_CHAIN
            && (self.steps == 0 || self.h > 0.0)
    }
}

/// The sums at the phasors' time.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Sums {
    mode: usize,
    xp: State,
    road: (f64, f64),
}

/// The road's sinusoids, their particular solutions in every mode and the
/// chain of phasors, as flat arrays over the sinusoids (padded to a
/// multiple of `L` with zero amplitudes), so each pass is a plain loop the compiler
/// vectorizes.
#[derive(Clone, Debug, PartialEq)]
pub struct RoadPhasors {
    omega: Vec<f64>,
    phase: Vec<f64>,
    /// Per mode the matrix of the sums, column-major, SUMS rows and 2N
    /// columns: first those of Im z_k (G_k's real parts; a_k for y), then
    /// those of Re z_k (G_k's imaginary parts; a_k ω_k for ẏ).
    modes: Vec<Vec<f64>>,
    /// The chain w_k = wc + i ws.
    wc: Vec<f64>,
    ws: Vec<f64>,
    /// The chain turned by the phase correction (scratch of the sums).
    zc: Vec<f64>,
    zs: Vec<f64>,
    /// e^{iω_k δ} for δ = `rot_h` (NaN: none computed).
    rc: Vec<f64>,
    rs: Vec<f64>,
    rot_h: f64,
    omega_max: f64,
    clock: RoadClock,
    /// The sums at `clock.t` in one mode, if computed.
    sums: Option<Sums>,
}

impl RoadPhasors {
    /// For these sinusoids, with G_k of each mode (`phasors[mode][k]`).
    pub fn new(sines: &[Sinusoid], phasors: &[Vec<SVector<Complex<f64>, NX>>]) -> Self {
        let n = sines.len().div_ceil(L) * L;
        let of = |f: &dyn Fn(&Sinusoid) -> f64| {
            let mut v: Vec<f64> = sines.iter().map(f).collect();
            v.resize(n, 0.0);
            v
        };
        let modes = phasors
            .iter()
            .map(|g| {
                let mut m = vec![0.0; 2 * n * SUMS];
                for (k, (gk, sk)) in g.iter().zip(sines).enumerate() {
                    for i in 0..NX {
                        m[k * SUMS + i] = gk[i].re;
                        m[(n + k) * SUMS + i] = gk[i].im;
                    }
                    m[k * SUMS + NX] = sk.amp;
                    m[(n + k) * SUMS + NX + 1] = sk.amp * sk.omega;
                }
                m
            })
            .collect();
        Self {
            omega: of(&|s| s.omega),
            phase: of(&|s| s.phase),
            modes,
            wc: vec![1.0; n],
            ws: vec![0.0; n],
            zc: vec![1.0; n],
            zs: vec![0.0; n],
            rc: vec![1.0; n],
            rs: vec![0.0; n],
            rot_h: f64::NAN,
            omega_max: sines.iter().fold(0.0, |m, s| m.max(s.omega.abs())),
            clock: RoadClock::default(),
            sums: None,
        }
    }

    /// The clock of the phasors (None: there are none).
    pub fn clock(&self) -> Option<RoadClock> {
        self.clock.t.is_finite().then_some(self.clock)
    }

    /// Add `COLUMNS` columns of a sums matrix times their phasor parts.
    fn add_columns(acc: &mut [[f64; SUMS]; COLUMNS], cols: &[f64], z: &[f64]) {
        for u in 0..COLUMNS {
            for i in 0..SUMS {
                acc[u][i] += cols[u * SUMS + i] * z[u];
            }
        }
    }

    /// The partial sums added up in a fixed order: X_p and the road (y, ẏ).
    fn totals(acc: &[[f64; SUMS]; COLUMNS]) -> (State, (f64, f64)) {
        let r: [f64; SUMS] = std::array::from_fn(|i| (acc[0][i] + acc[1][i]) + (acc[2][i] + acc[3][i]));
        (State::new(r[0], r[1], r[2], r[3]), (r[NX], r[NX + 1]))
    }

    /// X_p in a mode (its matrix `g`) and the road (y, ẏ) of phasors
    /// c + i s: the product of the SUMS × 2N matrix with [s; c], column by
    /// column (the six sums side by side in vector registers), in four
    /// interleaved partial sums.
    fn sums_of(g: &[f64], c: &[f64], s: &[f64]) -> (State, (f64, f64)) {
        let n = c.len();
        let mut acc = [[0.0; SUMS]; COLUMNS];
        for k in (0..n).step_by(COLUMNS) {
            let w = SUMS * COLUMNS;
            Self::add_columns(&mut acc, &g[k * SUMS..k * SUMS + w], &s[k..k + COLUMNS]);
            Self::add_columns(&mut acc, &g[(n + k) * SUMS..(n + k) * SUMS + w], &c[k..k + COLUMNS]);
        }
        Self::totals(&acc)
    }

    /// X_p in `mode` and the road (y, ẏ) of the sinusoids at t, evaluated
    /// directly (the phasors stay as they are); the same bits as the sums
    /// of a chain anchored at t.
    pub fn direct(&self, mode: Mode, t: f64) -> (State, (f64, f64)) {
        let g = &self.modes[mode.index()];
        let n = self.omega.len();
        let mut acc = [[0.0; SUMS]; COLUMNS];
        for k in (0..n).step_by(COLUMNS) {
            let (mut c, mut s) = ([0.0; COLUMNS], [0.0; COLUMNS]);
            for u in 0..COLUMNS {
                (s[u], c[u]) = phase_sin_cos(self.omega[k + u], t, self.phase[k + u]);
            }
            let w = SUMS * COLUMNS;
            Self::add_columns(&mut acc, &g[k * SUMS..k * SUMS + w], &s);
            Self::add_columns(&mut acc, &g[(n + k) * SUMS..(n + k) * SUMS + w], &c);
        }
        Self::totals(&acc)
    }

    /// The road (y, ẏ) of the sinusoids at t, if their sums are at t.
    pub fn road_at(&self, t: f64) -> Option<(f64, f64)> {
        (self.clock.t.to_bits() == t.to_bits()).then_some(self.sums?.road)
    }

    /// t − (t_a + n·δ) of the chain, the product n·δ taken exactly (δ
    /// split into halves of 26 bits, n < 2^27).
    fn residual(&self, t: f64) -> f64 {
        let c = &self.clock;
        if c.steps == 0 {
            return t - c.anchor;
        }
        let n = f64::from(c.steps);
        let split = 134_217_729.0 * c.h;
        let hi = split - (split - c.h);
        let lo = c.h - hi;
        ((t - c.anchor) - n * hi) - n * lo
    }

    /// The correction for t if it is small enough (None: anchor again).
    fn correction(&self, t: f64) -> Option<f64> {
        let eps = self.residual(t);
        (eps.abs() * self.omega_max <= MAX_PHASE_CORRECTION).then_some(eps)
    }

    /// The sums of the chain at t (phase correction `eps`), in `mode`.
    fn compute_sums(&mut self, mode: Mode, t: f64, eps: f64) -> Sums {
        let g = &self.modes[mode.index()];
        let (xp, road) = if eps == 0.0 {
            Self::sums_of(g, &self.wc, &self.ws)
        } else {
            let n = self.wc.len();
            let (wc, ws, omega, zc, zs) =
                (&self.wc[..n], &self.ws[..n], &self.omega[..n], &mut self.zc[..n], &mut self.zs[..n]);
            for k in 0..n {
                let e = omega[k] * eps;
                zc[k] = wc[k] - e * ws[k];
                zs[k] = ws[k] + e * wc[k];
            }
            Self::sums_of(g, &self.zc, &self.zs)
        };
        let sums = Sums { mode: mode.index(), xp, road };
        self.clock.t = t;
        self.sums = Some(sums);
        sums
    }

    /// Evaluate directly at t and start a chain there (of sub-steps `h`,
    /// 0: the next sub-step's).
    fn anchor(&mut self, mode: Mode, t: f64, h: f64) -> Sums {
        for k in 0..self.wc.len() {
            let (s, c) = phase_sin_cos(self.omega[k], t, self.phase[k]);
            (self.wc[k], self.ws[k]) = (c, s);
        }
        self.clock = RoadClock { t, anchor: t, h, steps: 0 };
        self.compute_sums(mode, t, 0.0)
    }

    /// e^{iω_k h} for every sinusoid.
    fn rotations(&mut self, h: f64) {
        if self.rot_h.to_bits() != h.to_bits() {
            for k in 0..self.rc.len() {
                let (s, c) = phase_sin_cos(self.omega[k], h, 0.0);
                (self.rc[k], self.rs[k]) = (c, s);
            }
            self.rot_h = h;
        }
    }

    /// One product of every phasor of the chain by its rotation.
    fn rotate(&mut self) {
        let n = self.wc.len();
        let (wc, ws, rc, rs) = (&mut self.wc[..n], &mut self.ws[..n], &self.rc[..n], &self.rs[..n]);
        for k in 0..n {
            let (c, s) = (wc[k], ws[k]);
            wc[k] = c * rc[k] - s * rs[k];
            ws[k] = c * rs[k] + s * rc[k];
        }
    }

    /// X_p in `mode` and the road (y, ẏ) at t: the sums already taken at t
    /// (up to the clock's rounding), else of the chain, else evaluated
    /// directly there (which starts a new chain).
    pub fn at(&mut self, mode: Mode, t: f64) -> (State, (f64, f64)) {
        let valid = self.clock.anchor.is_finite();
        let s = match self.sums {
            Some(s) if s.mode == mode.index() && same_time(self.clock.t, t) => s,
            _ => match self.correction(t) {
                Some(eps) if valid => self.compute_sums(mode, t, eps),
                _ => self.anchor(mode, t, 0.0),
            },
        };
        (s.xp, s.road)
    }

    /// Advance the chain by one sub-step of `delta` from `ta` and give
    /// X_p in `mode` and the road (y, ẏ) at `tb`: one product per sinusoid
    /// by the chain's rotation when `tb` is within the phase correction of
    /// the chain's next time (so the few-ulp jitter of a master's
    /// t_next − t, which moves the canonical sub-step by a grid point, keeps
    /// the chain), else (or when the chain is long) evaluated directly at
    /// `tb`, starting a chain of the canonical sub-step.
    pub fn advance(&mut self, mode: Mode, ta: f64, tb: f64, delta: f64) -> (State, (f64, f64)) {
        let h = super::solver::canonical_step(delta, ta);
        let c = self.clock;
        let chain_h = if c.h == 0.0 && c.steps == 0 { h } else { c.h };
        let s = if c.anchor.is_finite() && c.steps < MAX_CHAIN {
            self.clock = RoadClock { h: chain_h, steps: c.steps + 1, ..c };
            match self.correction(tb) {
                Some(eps) => {
                    self.rotations(chain_h);
                    self.rotate();
                    self.compute_sums(mode, tb, eps)
                }
                None => self.anchor(mode, tb, h),
            }
        } else {
            self.anchor(mode, tb, h)
        };
        (s.xp, s.road)
    }

    /// Rebuild the phasors of `clock` (as [`Self::advance`] left them),
    /// with their sums in `mode`; None or an invalid clock leaves none.
    pub fn set_clock(&mut self, clock: Option<&RoadClock>, mode: Mode) {
        let Some(clock) = clock.filter(|c| c.is_valid()) else {
            self.reset();
            return;
        };
        self.anchor(mode, clock.anchor, clock.h);
        if clock.steps > 0 {
            self.rotations(clock.h);
            for _ in 0..clock.steps {
                self.rotate();
            }
        }
        self.clock = *clock;
        let eps = self.residual(clock.t);
        self.compute_sums(mode, clock.t, eps);
    }

    /// Forget the phasors (the next time evaluates directly).
    pub fn reset(&mut self) {
        self.clock = RoadClock::default();
        self.sums = None;
    }
}
