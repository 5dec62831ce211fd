//! Built-in road profiles, added to the road input y_S.
//!
//! Every profile is piecewise "polynomial of degree ≤ 1 plus sinusoids" in
//! time, with known breakpoints, so the solver can step it exactly: the
//! polynomial part as a first-order-hold input, each sinusoid through its
//! particular solution. Space maps to time through the speed v (x = v·τ,
//! τ = t − roadStart).
//!
//! ISO 8608: displacement PSD Gd(n) = Gd(n0)·(n/n0)^(−w), n0 = 0.1 cycles/m,
//! with Gd(n0) the geometric mean of the class (A = 16e-6 m³, ×4 per class
//! up to H = 262144e-6 m³). The profile is a sum of sinusoids at
//! log-spaced spatial frequencies from 2^(−1/2)·0.011 to 2^(1/2)·2.83
//! cycles/m (the octave bands 0.011 … 2.83), each with the exact power
//! ∫Gd dn of its sub-band and a phase drawn from `roadSeed`: deterministic,
//! continuous, and its variance equals the integral of Gd over the range.

use std::f64::consts::PI;

/// Which profile.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RoadType {
    /// No built-in profile: the road is y_S alone.
    None,
    /// A step of roadHeight at roadStart.
    Step,
    /// A ramp rising roadHeight over roadLength, then level.
    Ramp,
    /// A half-sine bump of roadHeight over roadLength.
    BumpHalfSine,
    /// A haversine (1 − cos) bump of roadHeight over roadLength.
    BumpHaversine,
    /// A rectangular pothole roadHeight deep and roadLength long.
    Pothole,
    /// roadHeight·sin(2π·roadFrequency·τ) from roadStart on.
    Sine,
    /// A random ISO 8608 road of class roadClass, waviness w, seed roadSeed.
    Iso8608,
}

impl RoadType {
    /// From the Integer variable `roadType` (0 … 7, in the order above).
    pub fn from_code(code: i32) -> Option<Self> {
        use RoadType::*;
        [None, Step, Ramp, BumpHalfSine, BumpHaversine, Pothole, Sine, Iso8608]
            .get(usize::try_from(code).ok()?)
            .copied()
    }
}

/// Parameters of the built-in profile.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RoadParams {
    /// Profile type.
    pub kind: RoadType,
    /// Height (or depth, or sine amplitude) \[m\].
    pub height: f64,
    /// Length of the feature along the road \[m\].
    pub length: f64,
    /// Time the feature starts \[s\].
    pub start: f64,
    /// Sine frequency \[Hz\].
    pub frequency: f64,
    /// Vehicle speed \[m/s\].
    pub v: f64,
    /// ISO 8608 class, 1 = A … 8 = H.
    pub class: i32,
    /// ISO 8608 waviness.
    pub w: f64,
    /// Seed of the ISO 8608 phases.
    pub seed: i32,
}

impl RoadParams {
    /// Equal bit for bit (unlike `==`, tells -0.0 from 0.0).
    pub fn bit_identical(&self, other: &Self) -> bool {
        let bits = |r: &Self| [r.height, r.length, r.start, r.frequency, r.v, r.w].map(f64::to_bits);
        self.kind == other.kind && self.class == other.class && self.seed == other.seed && bits(self) == bits(other)
    }
}

impl Default for RoadParams {
    fn default() -> Self {
        Self {
            kind: RoadType::None,
            height: 0.05,
            length: 1.0,
            start: 0.0,
            frequency: 1.0,
            v: 20.0,
            class: 2,
            w: 2.0,
            seed: 1,
        }
    }
}

/// The Real road parameters, by their public names.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RoadReal {
    /// `height`.
    Height,
    /// `length`.
    Length,
    /// `start`.
    Start,
    /// `frequency`.
    Frequency,
    /// `v`.
    Speed,
    /// `w`.
    Waviness,
}

impl RoadReal {
    /// Every one, in order.
    pub const ALL: [Self; 6] = [Self::Height, Self::Length, Self::Start, Self::Frequency, Self::Speed, Self::Waviness];

    /// Its public name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Height => "roadHeight",
            Self::Length => "roadLength",
            Self::Start => "roadStart",
            Self::Frequency => "roadFrequency",
            Self::Speed => "v",
            Self::Waviness => "w",
        }
    }

    /// Its value in `r`.
    pub fn get(self, r: &RoadParams) -> f64 {
        match self {
            Self::Height => r.height,
            Self::Length => r.length,
            Self::Start => r.start,
            Self::Frequency => r.frequency,
            Self::Speed => r.v,
            Self::Waviness => r.w,
        }
    }

    /// Its field in `r`.
    pub fn slot(self, r: &mut RoadParams) -> &mut f64 {
        match self {
            Self::Height => &mut r.height,
            Self::Length => &mut r.length,
            Self::Start => &mut r.start,
            Self::Frequency => &mut r.frequency,
            Self::Speed => &mut r.v,
            Self::Waviness => &mut r.w,
        }
    }
}

/// a·b exactly, as the rounded product and its error (Dekker, without
/// a fused multiply-add: the same bits on every platform).
fn two_product(a: f64, b: f64) -> (f64, f64) {
    let split = |x: f64| {
        let c = 134_217_729.0 * x;
        let hi = c - (c - x);
        (hi, x - hi)
    };
    let p = a * b;
    let ((ah, al), (bh, bl)) = (split(a), split(b));
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// sin and cos of ω·t + φ with the argument taken exactly: its rounding
/// (an ulp of ω·t, 2e-12 rad at ω·t = 1e4) is added back to first order,
/// so the phase of a fast sinusoid late in a run is as accurate as its
/// value. Every evaluation of the road sinusoids goes through it.
#[inline]
pub fn phase_sin_cos(omega: f64, t: f64, phase: f64) -> (f64, f64) {
    let (p, ep) = two_product(omega, t);
    let s = p + phase;
    let b = s - p;
    let es = (p - (s - b)) + (phase - b);
    let lo = ep + es;
    let (sn, cs) = libm::sincos(s);
    (sn + lo * cs, cs - lo * sn)
}

/// One sinusoid a·sin(ω·t + φ) in absolute time t.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sinusoid {
    /// Amplitude \[m\].
    pub amp: f64,
    /// Angular frequency \[rad/s\].
    pub omega: f64,
    /// Phase at t = 0 \[rad\].
    pub phase: f64,
}

impl Sinusoid {
    /// Value and time derivative at t.
    pub fn eval(&self, t: f64) -> (f64, f64) {
        let (s, c) = phase_sin_cos(self.omega, t, self.phase);
        (self.amp * s, self.amp * self.omega * c)
    }
}

/// The profile on one piece: c0 + c1·t plus the sinusoids.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece<'a> {
    /// Constant part (value at t = 0 of the linear part) \[m\].
    pub c0: f64,
    /// Slope \[m/s\].
    pub c1: f64,
    /// Sinusoids active on this piece.
    pub sines: &'a [Sinusoid],
}

impl Piece<'_> {
    /// Value and time derivative at t, each sinusoid evaluated directly and
    /// summed with compensation (the reference the advanced phasors are
    /// held to: its own rounding stays near one ulp of the sum).
    pub fn eval(&self, t: f64) -> (f64, f64) {
        let (mut y, mut v) = (Sum::of(self.c0 + self.c1 * t), Sum::of(self.c1));
        for s in self.sines {
            let (a, b) = s.eval(t);
            y.add(a);
            v.add(b);
        }
        (y.value(), v.value())
    }
}

/// A sum with Neumaier's compensation: the rounding error of each addition
/// is kept and added back once.
#[derive(Clone, Copy, Debug, Default)]
pub struct Sum {
    sum: f64,
    error: f64,
}

impl Sum {
    /// The sum of one term.
    pub fn of(v: f64) -> Self {
        Self { sum: v, error: 0.0 }
    }

    /// Add a term.
    pub fn add(&mut self, v: f64) {
        let t = self.sum + v;
        self.error += if self.sum.abs() >= v.abs() { (self.sum - t) + v } else { (v - t) + self.sum };
        self.sum = t;
    }

    /// The compensated sum.
    pub fn value(self) -> f64 {
        self.sum + self.error
    }
}

/// Gd(n0) of ISO 8608 class 1 = A … 8 = H \[m³\]: geometric means of the classes.
pub fn iso_gd0(class: i32) -> Option<f64> {
    (1..=8).contains(&class).then(|| 16e-6 * 4f64.powi(class - 1))
}

/// Spatial frequency range of the synthesis [cycles/m]: the octave bands
/// with centres 0.011 … 2.83.
pub const ISO_BAND: (f64, f64) = (0.011 / std::f64::consts::SQRT_2, 2.83 * std::f64::consts::SQRT_2);
/// Number of sinusoids of the ISO 8608 synthesis (40 per octave).
pub const ISO_COMPONENTS: usize = 360;

/// ∫ Gd dn over [lo, hi] in closed form.
pub fn iso_band_power(gd0: f64, w: f64, lo: f64, hi: f64) -> f64 {
    let n0 = 0.1;
    if (w - 1.0).abs() < 1e-12 {
        gd0 * n0 * libm::log(hi / lo)
    } else {
        gd0 * libm::pow(n0, w) * (libm::pow(hi, 1.0 - w) - libm::pow(lo, 1.0 - w)) / (1.0 - w)
    }
}

/// SplitMix64: a small, well-known generator, enough for phases.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A built-in road: its parameters and the sinusoids they imply.
#[derive(Clone, Debug, PartialEq)]
pub struct Road {
    params: RoadParams,
    sines: Vec<Sinusoid>,
    /// Where the piecewise definition changes (fixed by the parameters).
    breaks: [f64; 2],
}

impl RoadParams {
    /// The rules each value obeys on its own, as the FMI setters enforce
    /// them: finite, lengths, rates and speeds not negative, an ISO 8608
    /// class. [`Road::new`] checks the combination.
    pub fn check_values(&self) -> Result<(), String> {
        let p = self;
        if ![p.height, p.length, p.start, p.frequency, p.v, p.w].iter().all(|v| v.is_finite()) {
            return Err("road parameters must be finite".into());
        }
        if [p.length, p.frequency, p.v, p.w].iter().any(|v| *v < 0.0) {
            return Err("roadLength, roadFrequency, v and w must be >= 0".into());
        }
        if iso_gd0(p.class).is_none() {
            return Err(format!("roadClass {} must be 1 (A) … 8 (H)", p.class));
        }
        Ok(())
    }
}

impl Road {
    /// Check the parameters and build the profile.
    pub fn new(params: RoadParams) -> Result<Self, String> {
        let p = params;
        let finite = [p.height, p.length, p.start, p.frequency, p.v, p.w].iter().all(|v| v.is_finite());
        if !finite {
            return Err("road parameters must be finite".into());
        }
        let needs_length =
            matches!(p.kind, RoadType::Ramp | RoadType::BumpHalfSine | RoadType::BumpHaversine | RoadType::Pothole);
        if needs_length && !(p.length > 0.0 && p.v > 0.0) {
            return Err(format!("roadType {:?} needs roadLength > 0 and v > 0", p.kind));
        }
        if p.kind == RoadType::Sine && p.frequency <= 0.0 {
            return Err("roadType Sine needs roadFrequency > 0".into());
        }
        let sines = match p.kind {
            RoadType::BumpHalfSine => vec![Sinusoid { amp: p.height, omega: PI * p.v / p.length, phase: 0.0 }],
            // (1 − cos θ)/2 = 1/2 + sin(θ − π/2)/2
            RoadType::BumpHaversine => {
                vec![Sinusoid { amp: p.height / 2.0, omega: 2.0 * PI * p.v / p.length, phase: -PI / 2.0 }]
            }
            RoadType::Sine => vec![Sinusoid { amp: p.height, omega: 2.0 * PI * p.frequency, phase: 0.0 }],
            RoadType::Iso8608 => Self::iso_sines(&p)?,
            _ => Vec::new(),
        };
        // Phases relative to the start time: sin(ω(t − t0) + φ) = sin(ωt + φ − ωt0).
        let sines = sines.into_iter().map(|s| Sinusoid { phase: s.phase - s.omega * p.start, ..s }).collect();
        Ok(Self { params, sines, breaks: Self::breakpoints_of(&params) })
    }

    /// No built-in profile (always valid).
    pub fn none() -> Self {
        let params = RoadParams::default();
        Self { params, sines: Vec::new(), breaks: Self::breakpoints_of(&params) }
    }

    fn iso_sines(p: &RoadParams) -> Result<Vec<Sinusoid>, String> {
        let gd0 = iso_gd0(p.class).ok_or_else(|| format!("roadClass {} must be 1 (A) … 8 (H)", p.class))?;
        if p.v <= 0.0 || p.w <= 0.0 {
            return Err("roadType Iso8608 needs v > 0 and w > 0".into());
        }
        let (lo, hi) = ISO_BAND;
        let ratio = libm::pow(hi / lo, 1.0 / ISO_COMPONENTS as f64);
        let mut rng = 0x5143_4152_0000_0000_u64 ^ (p.seed as u32 as u64);
        Ok((0..ISO_COMPONENTS)
            .map(|k| {
                let a = lo * libm::pow(ratio, k as f64);
                let b = a * ratio;
                let power = iso_band_power(gd0, p.w, a, b);
                let phase = (splitmix64(&mut rng) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 * PI;
                Sinusoid { amp: (2.0 * power).sqrt(), omega: 2.0 * PI * (a * b).sqrt() * p.v, phase }
            })
            .collect())
    }

    /// The parameters.
    pub fn params(&self) -> &RoadParams {
        &self.params
    }

    /// The sinusoids of the profile (on the pieces that have them).
    pub fn sinusoids(&self) -> &[Sinusoid] {
        &self.sines
    }

    /// Whether there is any profile at all.
    pub fn is_none(&self) -> bool {
        self.params.kind == RoadType::None
    }

    /// The times where the piecewise definition changes.
    fn breakpoints(&self) -> [f64; 2] {
        self.breaks
    }

    fn breakpoints_of(p: &RoadParams) -> [f64; 2] {
        let end = if p.v > 0.0 { p.start + p.length / p.v } else { p.start };
        match p.kind {
            RoadType::None => [f64::INFINITY; 2],
            RoadType::Step | RoadType::Sine | RoadType::Iso8608 => [p.start, f64::INFINITY],
            _ => [p.start, end],
        }
    }

    /// The first breakpoint strictly inside (t0, t1), if any.
    pub fn next_breakpoint(&self, t0: f64, t1: f64) -> Option<f64> {
        self.breakpoints().into_iter().find(|&b| b > t0 && b < t1)
    }

    /// The piece that holds on an interval containing `t` (breakpoints
    /// belong to the piece after them).
    pub fn piece(&self, t: f64) -> Piece<'_> {
        let p = &self.params;
        let [b0, b1] = self.breakpoints();
        let none = Piece { c0: 0.0, c1: 0.0, sines: &[] };
        if t < b0 {
            return none;
        }
        let inside = t < b1;
        match p.kind {
            RoadType::None => none,
            RoadType::Step => Piece { c0: p.height, ..none },
            RoadType::Ramp if inside => {
                let slope = p.height * p.v / p.length;
                Piece { c0: -slope * p.start, c1: slope, sines: &[] }
            }
            RoadType::Ramp => Piece { c0: p.height, ..none },
            RoadType::BumpHalfSine if inside => Piece { sines: &self.sines, ..none },
            RoadType::BumpHaversine if inside => Piece { c0: p.height / 2.0, sines: &self.sines, ..none },
            RoadType::Pothole if inside => Piece { c0: -p.height, ..none },
            RoadType::Sine | RoadType::Iso8608 => Piece { sines: &self.sines, ..none },
            RoadType::BumpHalfSine | RoadType::BumpHaversine | RoadType::Pothole => none,
        }
    }

    /// Road height and its time derivative at t.
    pub fn eval(&self, t: f64) -> (f64, f64) {
        self.piece(t).eval(t)
    }

    /// Road height and its first three time derivatives at t.
    pub fn derivatives(&self, t: f64) -> [f64; 4] {
        let piece = self.piece(t);
        piece.sines.iter().fold([piece.c0 + piece.c1 * t, piece.c1, 0.0, 0.0], |mut acc, s| {
            let (sn, cs) = phase_sin_cos(s.omega, t, s.phase);
            let (a, w) = (s.amp, s.omega);
            acc[0] += a * sn;
            acc[1] += a * w * cs;
            acc[2] -= a * w * w * sn;
            acc[3] -= a * w * w * w * cs;
            acc
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn road(kind: RoadType) -> Road {
        Road::new(RoadParams { kind, height: 0.1, length: 2.0, start: 0.5, v: 10.0, ..RoadParams::default() }).unwrap()
    }

    #[test]
    fn deterministic_profiles_have_the_documented_shape() {
        // Feature from t = 0.5 s for 2 m / 10 m/s = 0.2 s.
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(road(RoadType::Step).eval(0.49).0, 0.0) && close(road(RoadType::Step).eval(0.5).0, 0.1));
        let r = road(RoadType::Ramp);
        assert!(close(r.eval(0.6).0, 0.05) && close(r.eval(0.6).1, 0.5) && close(r.eval(1.0).0, 0.1));
        let b = road(RoadType::BumpHalfSine);
        assert!(close(b.eval(0.6).0, 0.1) && close(b.eval(0.5).0, 0.0) && close(b.eval(0.71).0, 0.0));
        let h = road(RoadType::BumpHaversine);
        assert!(close(h.eval(0.6).0, 0.1) && close(h.eval(0.55).0, 0.05) && close(h.eval(0.5).0, 0.0));
        assert!(close(h.eval(0.5).1, 0.0), "a haversine starts with zero slope");
        let p = road(RoadType::Pothole);
        assert!(close(p.eval(0.6).0, -0.1) && close(p.eval(0.71).0, 0.0));
        let s = Road::new(RoadParams {
            kind: RoadType::Sine,
            height: 0.02,
            frequency: 2.0,
            start: 0.25,
            ..RoadParams::default()
        })
        .unwrap();
        assert!(close(s.eval(0.25 + 0.125).0, 0.02) && close(s.eval(0.2).0, 0.0));
        assert_eq!(b.next_breakpoint(0.0, 1.0), Some(0.5));
        assert_eq!(b.next_breakpoint(0.5, 1.0).map(|t| (t * 1e12).round() / 1e12), Some(0.7));
        assert!(road(RoadType::None).is_none() && road(RoadType::None).eval(3.0) == (0.0, 0.0));
    }

    #[test]
    fn slopes_are_derivatives() {
        for kind in [RoadType::Ramp, RoadType::BumpHalfSine, RoadType::BumpHaversine, RoadType::Iso8608] {
            let r = road(kind);
            for t in [0.55, 0.6, 0.65] {
                let dt = 1e-6;
                let fd = (r.eval(t + dt).0 - r.eval(t - dt).0) / (2.0 * dt);
                let (_, v) = r.eval(t);
                assert!((fd - v).abs() <= 1e-6 * (1.0 + v.abs()), "{kind:?} at {t}: {fd} vs {v}");
            }
        }
    }

    #[test]
    fn iso_classes_are_geometric_means_and_variance_is_the_integral() {
        assert_eq!(iso_gd0(1), Some(16e-6));
        assert_eq!(iso_gd0(2), Some(64e-6));
        assert!((iso_gd0(8).unwrap() - 262144e-6).abs() < 1e-18);
        assert_eq!(iso_gd0(0), None);
        let r = Road::new(RoadParams { kind: RoadType::Iso8608, class: 3, ..RoadParams::default() }).unwrap();
        let variance: f64 = r.sines.iter().map(|s| s.amp * s.amp / 2.0).sum();
        let integral = iso_band_power(256e-6, 2.0, ISO_BAND.0, ISO_BAND.1);
        assert!((variance - integral).abs() <= 1e-12 * integral, "{variance} vs {integral}");
        // w = 1 uses the logarithmic closed form.
        let p1 = iso_band_power(1.0, 1.0, 0.01, 0.1);
        assert!((p1 - 0.1 * 10f64.ln()).abs() < 1e-15);
    }

    #[test]
    fn iso_is_deterministic_per_seed() {
        let make = |seed| Road::new(RoadParams { kind: RoadType::Iso8608, seed, ..RoadParams::default() }).unwrap();
        assert_eq!(make(7), make(7));
        assert_ne!(make(7).eval(3.0), make(8).eval(3.0));
        assert!(Road::new(RoadParams { kind: RoadType::Iso8608, class: 9, ..RoadParams::default() }).is_err());
    }
}
