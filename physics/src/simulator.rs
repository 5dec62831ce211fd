//! Piecewise-exact stepping with the built-in road profile and the contact
//! nonlinearities (tyre lift-off, bump stops).
//!
//! Between road breakpoints and contact switches the model is linear and
//! time-invariant, with inputs that are linear in time plus sinusoids:
//! z = x − X_p(t), with X_p the particular solution for the road's
//! sinusoids, obeys ż = A z + B u + E u̇ + g with u linear in time, which
//! [`Discretization::step_affine`] steps exactly. Switching functions are
//! checked at least every [`CHECK_INTERVAL`]; a sign change is located on the
//! exact solution (Illinois regula falsi) to [`LOCATE_TOLERANCE`] and the step
//! continues from there in the new mode. So the result does not depend on the
//! communication step size. With no profile and no nonlinearity the step is
//! the plain linear one.
//!
//! The road sinusoids' particular solution and the road at the sub-step
//! ends come from [`RoadPhasors`] (one complex product per sinusoid and
//! sub-step); [`Simulator::set_direct_sums`] evaluates each sinusoid
//! directly instead, the reference the tests compare with.
//!
//! A switch is seen where a guard changes sign between two checks, or
//! where it is ≥ 0 at both but falls at the first and rises at the second
//! and dips below 0 in between (a lift-off shorter than a sub-step, on a
//! rough road fractions of a millisecond): every step size sees it.

use super::model::{Input, Mode, NX, Output, State, StateSpace, Stop, inp, st};
use super::params::Parameters;
use super::phasor::{RoadClock, RoadPhasors};
use super::road::{Piece, Road, Sum};
use super::solver::{Discretization, Solver, SolverError};
use super::stepping::Car;
use nalgebra::{Complex, SMatrix, SVector};

/// Switching functions are evaluated at least this often \[s\].
pub const CHECK_INTERVAL: f64 = 1e-3;
/// Events this close to a step's end end no step \[s\].
pub const SWITCH_TOLERANCE: f64 = 1e-14;
/// Switching instants are located to this accuracy \[s\]: the derivatives
/// jump at a switch, so an instant off by δ puts the velocities off by the
/// jump times δ (at 1e-14 s, 1.8e-12 of the wheel's RMS on class E); below
/// about 1e-17 s the guards' own rounding (1e-12 N of a 4 kN tyre load
/// changing at 1e5 N/s) stalls the search.
pub const LOCATE_TOLERANCE: f64 = 1e-16;
/// A step needing more sub-steps than this (10⁴ s at 1 ms) is refused.
const MAX_SUB_STEPS: f64 = 1e7;
/// More switches than this in one step means chattering: the step fails.
const MAX_SWITCHES: usize = 10_000;

type CVec = SVector<Complex<f64>, NX>;

/// A road piece as the stepping carries it: c0 + c1·t, plus all the road's
/// sinusoids if `sines` (every piece has all of them or none).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Lin {
    c0: f64,
    c1: f64,
    sines: bool,
}

impl Lin {
    fn of(piece: &Piece<'_>) -> Self {
        Self { c0: piece.c0, c1: piece.c1, sines: !piece.sines.is_empty() }
    }
}

/// Per mode: the solver and the particular-solution phasors of the road sinusoids.
#[derive(Clone, Debug)]
struct ModeData {
    solver: Solver,
    /// G_k = a_k (iω_k I − A)⁻¹ (b + iω_k e) for each road sinusoid.
    phasors: Vec<CVec>,
}

/// The model with its road and contact modes, and the car it steps (see
/// [`super::stepping`]).
#[derive(Clone, Debug)]
pub struct Simulator {
    params: Parameters,
    road: Road,
    modes: Box<[ModeData; Mode::COUNT]>,
    /// The road sinusoids advanced along the steps (see [`RoadPhasors`]).
    phasors: RoadPhasors,
    /// Evaluate every sinusoid directly at every time (the reference).
    direct: bool,
    /// State, inputs, time and ride metrics.
    pub(crate) car: Car,
}

/// What happened in a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    /// Number of contact/stop switches inside the step.
    pub switches: usize,
}

impl Simulator {
    /// A simulator for these parameters and this road.
    pub fn new(params: &Parameters, road: Road) -> Self {
        let modes = Self::build(params, &road);
        let phasors = Self::phasors_of(&road, &modes);
        Self { params: *params, road, modes, phasors, direct: false, car: Car::new(params) }
    }

    fn rebuild(&mut self) {
        self.modes = Self::build(&self.params, &self.road);
        self.phasors = Self::phasors_of(&self.road, &self.modes);
    }

    fn phasors_of(road: &Road, modes: &[ModeData; Mode::COUNT]) -> RoadPhasors {
        let g: Vec<_> = modes.iter().map(|m| m.phasors.clone()).collect();
        RoadPhasors::new(road.sinusoids(), &g)
    }

    /// Evaluate the road sinusoids directly (`sin_cos` of each) at every
    /// time instead of advancing their phasors: the reference the advanced
    /// phasors are tested against. Off by default.
    pub fn set_direct_sums(&mut self, on: bool) {
        self.direct = on;
        self.phasors.reset();
    }

    /// The clock of the advanced road phasors (part of an FMU state; None:
    /// there are none).
    pub fn road_clock(&self) -> Option<RoadClock> {
        self.phasors.clock()
    }

    /// Rebuild the road phasors of `clock` (from an FMU state), bit for bit
    /// as the steps left them; their sums in `mode`.
    pub fn set_road_clock(&mut self, clock: Option<&RoadClock>, mode: Mode) {
        if !self.direct {
            self.phasors.set_clock(clock, mode);
        }
    }

    /// Every mode's model, solver and road phasors.
    fn build(p: &Parameters, road: &Road) -> Box<[ModeData; Mode::COUNT]> {
        let sines = road.sinusoids();
        Box::new(std::array::from_fn(|i| {
            let ss = StateSpace::for_mode(p, Mode::from_index(i));
            let phasors = sines
                .iter()
                .map(|s| {
                    let jw = Complex::new(0.0, s.omega);
                    let m = SMatrix::<Complex<f64>, NX, NX>::from_fn(|r, c| {
                        let diag = if r == c { jw } else { Complex::new(0.0, 0.0) };
                        diag - Complex::new(ss.a[(r, c)], 0.0)
                    });
                    let rhs = CVec::from_fn(|r, _| Complex::new(ss.b[(r, inp::Y_S)], 0.0) + jw * ss.e[(r, inp::Y_S)]);
                    // iω is never an eigenvalue: every mode's A is damped or, in the
                    // air, has only the rigid-body eigenvalue 0, and ω > 0.
                    m.lu().solve(&rhs).unwrap_or_else(CVec::zeros) * Complex::new(s.amp, 0.0)
                })
                .collect();
            ModeData { solver: Solver::for_model(ss), phasors }
        }))
    }

    /// New parameters: rebuild every mode.
    pub fn set_parameters(&mut self, p: &Parameters) {
        self.params = *p;
        self.car.parameters_changed(p);
        self.rebuild();
    }

    /// New road: rebuild the particular solutions.
    pub fn set_road(&mut self, road: Road) {
        self.road = road;
        self.car.road_changed();
        self.rebuild();
    }

    /// The parameters.
    pub fn parameters(&self) -> &Parameters {
        &self.params
    }

    /// The road.
    pub fn road(&self) -> &Road {
        &self.road
    }

    /// The model of a mode.
    pub fn model(&self, mode: Mode) -> &StateSpace {
        self.modes[mode.index()].solver.model()
    }

    /// The linear model's solver (for the exact linear fast path and its cache).
    pub fn linear_solver(&mut self) -> &mut Solver {
        &mut self.modes[Mode::LINEAR.index()].solver
    }

    /// The road as c0 + c1·t over all of (t0, t1), when nothing else needs
    /// the piecewise step: no contact nonlinearity, no road breakpoint inside
    /// and no sinusoid on the piece. The step is then the plain linear one
    /// with a first-order-hold input.
    pub fn affine_road(&self, t0: f64, t1: f64) -> Option<(f64, f64)> {
        if self.params.is_nonlinear() || self.road.next_breakpoint(t0, t1).is_some() {
            return None;
        }
        let piece = self.road.piece(0.5 * (t0 + t1));
        piece.sines.is_empty().then_some((piece.c0, piece.c1))
    }

    /// Whether the plain linear step applies (no profile, no nonlinearity).
    #[inline]
    pub fn is_linear(&self) -> bool {
        self.road.is_none() && !self.params.is_nonlinear()
    }

    /// The total road input [y_road, F_A] and its slope at time t, for external
    /// inputs `u` set at `t0` with slopes `du`.
    pub fn total_input(&self, u: &Input, du: &Input, t0: f64, t: f64) -> (Input, Input) {
        let (y, v) = self.road_at(t);
        let mut ut = u + du * (t - t0);
        ut[inp::Y_S] += y;
        let mut dut = *du;
        dut[inp::Y_S] += v;
        (ut, dut)
    }

    /// Road height and slope at t: from the advanced phasors where they
    /// are at t, else [`Road::eval`].
    #[inline]
    pub fn road_at(&self, t: f64) -> (f64, f64) {
        let piece = self.road.piece(t);
        if piece.sines.is_empty() {
            return (piece.c0 + piece.c1 * t, piece.c1);
        }
        match self.phasors.road_at(t) {
            Some((y, v)) if !self.direct => (piece.c0 + piece.c1 * t + y, piece.c1 + v),
            _ => piece.eval(t),
        }
    }

    /// Outputs in `mode` at time t.
    pub fn output(&self, mode: Mode, x: &State, u: &Input, du: &Input, t0: f64, t: f64) -> Output {
        let (ut, dut) = self.total_input(u, du, t0, t);
        self.model(mode).output(x, &ut, &dut)
    }

    /// ẋ in `mode` at time t.
    pub fn derivative(&self, mode: Mode, x: &State, u: &Input, du: &Input, t0: f64, t: f64) -> State {
        let (ut, dut) = self.total_input(u, du, t0, t);
        self.model(mode).derivative(x, &ut, &dut)
    }

    /// The mode's switching functions at x, t: each stays ≥ 0 while the mode
    /// holds. Slot 0: tyre contact (total tyre force in contact, minus the
    /// tyre compression in the air); slot 1: extension stop; slot 2:
    /// compression stop. Switched-off nonlinearities give +1.
    pub fn guards(&self, mode: Mode, x: &State, road: (f64, f64)) -> [f64; 3] {
        let p = &self.params;
        let (y_road, v_road) = road;
        let contact = if !p.tire_lift_off {
            1.0
        } else if mode.contact {
            p.static_tire_load() - p.c_R * (x[st::Y_R] - y_road) - p.d_R * (x[st::V_R] - v_road)
        } else {
            (x[st::Y_R] - y_road) - p.static_tire_load() / p.c_R
        };
        let travel = x[st::Y_A] - x[st::Y_R];
        let limit = p.travel_limit;
        let (ext, comp) = if limit <= 0.0 {
            (1.0, 1.0)
        } else {
            match mode.stop {
                Stop::Free => (limit - travel, travel + limit),
                Stop::Extension => (travel - limit, 1.0),
                Stop::Compression => (1.0, -limit - travel),
            }
        };
        [contact, ext, comp]
    }

    /// Time derivatives of [`Simulator::guards`] along ẋ, for the road
    /// (y, ẏ, ÿ): they settle a guard that is exactly 0 at an event.
    pub fn guard_rates(&self, mode: Mode, x: &State, xdot: &State, road: [f64; 3]) -> [f64; 3] {
        let p = &self.params;
        let [_, v_road, a_road] = road;
        let contact = if !p.tire_lift_off {
            0.0
        } else if mode.contact {
            -p.c_R * (x[st::V_R] - v_road) - p.d_R * (xdot[st::V_R] - a_road)
        } else {
            x[st::V_R] - v_road
        };
        let travel_rate = x[st::V_A] - x[st::V_R];
        let (ext, comp) = if p.travel_limit <= 0.0 {
            (0.0, 0.0)
        } else {
            match mode.stop {
                Stop::Free => (-travel_rate, travel_rate),
                Stop::Extension => (travel_rate, 0.0),
                Stop::Compression => (0.0, -travel_rate),
            }
        };
        [contact, ext, comp]
    }

    /// The mode entered when guard `slot` of `mode` goes negative.
    pub fn switched(mode: Mode, slot: usize) -> Mode {
        match (slot, mode.stop) {
            (0, _) => Mode { contact: !mode.contact, ..mode },
            (1, Stop::Free) => Mode { stop: Stop::Extension, ..mode },
            (2, Stop::Free) => Mode { stop: Stop::Compression, ..mode },
            _ => Mode { stop: Stop::Free, ..mode },
        }
    }

    /// The mode that holds at rest-state `x` (used at initialization).
    pub fn initial_mode(&self, x: &State, road: (f64, f64)) -> Mode {
        let mut mode = Mode::LINEAR;
        for slot in 0..3 {
            if self.guards(mode, x, road)[slot] < 0.0 {
                mode = Self::switched(mode, slot);
            }
        }
        mode
    }

    /// The road sinusoids' particular solution in `mode` at t (zero off the
    /// piece), each sinusoid evaluated directly: the reference.
    pub fn particular_direct(&self, mode: Mode, piece: &Piece<'_>, t: f64) -> State {
        if piece.sines.is_empty() {
            return State::zeros();
        }
        // Summed with compensation, as `Piece::eval`: the reference's own
        // rounding stays far below what it is held against.
        let phasors = &self.modes[mode.index()].phasors;
        let mut acc = [Sum::default(); NX];
        for (s, g) in piece.sines.iter().zip(phasors) {
            let (sn, cs) = super::road::phase_sin_cos(s.omega, t, s.phase);
            let z = Complex::new(cs, sn);
            for (a, c) in acc.iter_mut().zip(g.iter()) {
                a.add((c * z).im);
            }
        }
        State::from_fn(|i, _| acc[i].value())
    }

    /// X_p in `mode` and the road (y, ẏ) at t on `piece`, directly (no
    /// phasor changes).
    fn particular_road(&self, mode: Mode, piece: &Lin, t: f64) -> (State, (f64, f64)) {
        let lin = (piece.c0 + piece.c1 * t, piece.c1);
        if !piece.sines {
            return (State::zeros(), lin);
        }
        if self.direct {
            let piece = Piece { c0: piece.c0, c1: piece.c1, sines: self.road.sinusoids() };
            return (self.particular_direct(mode, &piece, t), piece.eval(t));
        }
        let (xp, (y, v)) = self.phasors.direct(mode, t);
        (xp, (lin.0 + y, lin.1 + v))
    }

    /// [`Self::particular_road`] from the phasors where they are at t
    /// (else they move there).
    fn particular_at(&mut self, mode: Mode, piece: &Lin, t: f64) -> (State, (f64, f64)) {
        if !piece.sines || self.direct {
            return self.particular_road(mode, piece, t);
        }
        let (xp, (y, v)) = self.phasors.at(mode, t);
        (xp, (piece.c0 + piece.c1 * t + y, piece.c1 + v))
    }

    /// [`Self::particular_road`] at `tb`, the phasors advanced there from
    /// `ta` by the sub-step `delta`.
    fn particular_next(&mut self, mode: Mode, piece: &Lin, ta: f64, tb: f64, delta: f64) -> (State, (f64, f64)) {
        if !piece.sines || self.direct {
            return self.particular_road(mode, piece, tb);
        }
        let (xp, (y, v)) = self.phasors.advance(mode, ta, tb, delta);
        (xp, (piece.c0 + piece.c1 * tb + y, piece.c1 + v))
    }

    /// x at sa + d from x at sa (X_p there `xp_a`), in `mode`, on one road
    /// piece, with the road's (y, ẏ) at sa + d.
    #[allow(clippy::too_many_arguments)]
    fn propagate(
        &self,
        disc: &Discretization,
        mode: Mode,
        piece: &Lin,
        x: &State,
        xp_a: &State,
        u: &Input,
        du: &Input,
        t0: f64,
        sa: f64,
    ) -> (State, (f64, f64)) {
        let (xp_b, road) = self.particular_road(mode, piece, sa + disc.h);
        (Self::advance(disc, piece, &(x - xp_a), u, du, t0, sa) + xp_b, road)
    }

    /// z = x − X_p over one sub-step: the linear part of the road as a
    /// first-order-hold input.
    fn advance(disc: &Discretization, piece: &Lin, z: &State, u: &Input, du: &Input, t0: f64, sa: f64) -> State {
        let mut ua = u + du * (sa - t0);
        ua[inp::Y_S] += piece.c0 + piece.c1 * sa;
        let mut dua = *du;
        dua[inp::Y_S] += piece.c1;
        disc.step_affine(z, &ua, &dua)
    }

    /// Advance x (in `mode`) from t by h with external inputs u + du·(t' − t).
    pub fn step(
        &mut self,
        x: &mut State,
        mode: &mut Mode,
        u: &Input,
        du: &Input,
        t: f64,
        h: f64,
    ) -> Result<StepReport, SolverError> {
        self.step_events(x, mode, u, du, t, h, &mut |_| false).map(|(report, _)| report)
    }

    /// [`Simulator::step`], calling `event(t_e)` at each event inside the
    /// step: a located contact or stop switch (x, mode then just past it)
    /// and a road breakpoint. When `event` returns true the step ends there
    /// and the event time is returned with x and mode at it; when it always
    /// returns false the result is `step`'s. Events within
    /// [`SWITCH_TOLERANCE`] of the step's start or end end no step.
    #[allow(clippy::too_many_arguments)]
    pub fn step_events(
        &mut self,
        x: &mut State,
        mode: &mut Mode,
        u: &Input,
        du: &Input,
        t: f64,
        h: f64,
        event: &mut dyn FnMut(f64) -> bool,
    ) -> Result<(StepReport, Option<f64>), SolverError> {
        let mut stopped = None;
        let mut report = StepReport::default();
        let t_end = t + h;
        let mut ta = t;
        let mut xa = *x;
        let mut m = *mode;
        while t_end - ta > SWITCH_TOLERANCE {
            let tb = self.road.next_breakpoint(ta, t_end).unwrap_or(t_end);
            // Without a breakpoint or switch the span is the master's h itself,
            // not a difference of times, so sub-steps do not depend on t.
            let span = if ta == t && tb == t_end { h } else { tb - ta };
            // Sub-steps of at most CHECK_INTERVAL, give or take the few ulps by
            // which a master's t_next - t misses its nominal h (fmpy's 1 ms
            // steps are 1e-3 (1 + 9e-16) as often as not): one sub-step, not two.
            // A step of 1e9 s would be 1e12 of them.
            let n = (span / CHECK_INTERVAL * (1.0 - 1e-12)).ceil().max(1.0);
            if n > MAX_SUB_STEPS {
                return Err(SolverError::TooManySubSteps(h));
            }
            let n = n as usize;
            let delta = span / n as f64;
            let mut switched = false;
            // One piece up to tb; its particular solution is carried from one
            // sub-step's end to the next one's start.
            let piece = Lin::of(&self.road.piece(0.5 * (ta + tb)));
            let (mut xp_a, mut road_a) = self.particular_at(m, &piece, ta);
            for j in 0..n {
                let sa = ta + j as f64 * delta;
                let sb = if j + 1 == n { tb } else { ta + (j + 1) as f64 * delta };
                let (xp_b, road_b) = self.particular_next(m, &piece, sa, sb, delta);
                let disc = self.modes[m.index()].solver.discretization(delta, sa)?.0;
                let xb = Self::advance(disc, &piece, &(xa - xp_a), u, du, t, sa) + xp_b;
                let ends = [(&xa, &xp_a, road_a), (&xb, &xp_b, road_b)];
                if let Some((tau, slot)) = self.first_switch(m, &piece, ends, u, du, t, sa, sb)? {
                    let exact = self.modes[m.index()].solver.exact(tau)?;
                    xa = self.propagate(&exact, m, &piece, &xa, &xp_a, u, du, t, sa).0;
                    ta = sa + tau;
                    m = Self::switched(m, slot);
                    report.switches += 1;
                    if report.switches > MAX_SWITCHES {
                        return Err(SolverError::Chattering(ta));
                    }
                    switched = true;
                    break;
                }
                xa = xb;
                xp_a = xp_b;
                road_a = road_b;
            }
            if !switched {
                ta = tb;
            }
            // An event within SWITCH_TOLERANCE of either end ends no step: a
            // step of a few ulps (a road breakpoint at t + 5e-324) is none a
            // master or the ride metrics could take.
            if t_end - ta > SWITCH_TOLERANCE && ta - t > SWITCH_TOLERANCE && event(ta) {
                stopped = Some(ta);
                break;
            }
        }
        *x = xa;
        *mode = m;
        Ok((report, stopped))
    }

    /// The earliest guard that goes from ≥ 0 at sa to < 0 at sb, or that is
    /// ≥ 0 at both but dips below 0 in between, located on the exact
    /// solution: (time after sa just past the switch, slot).
    /// `ends`: x, X_p and the road piece's (y, ẏ) at sa and at sb.
    #[allow(clippy::too_many_arguments)]
    fn first_switch(
        &self,
        m: Mode,
        piece: &Lin,
        ends: [(&State, &State, (f64, f64)); 2],
        u: &Input,
        du: &Input,
        t0: f64,
        sa: f64,
        sb: f64,
    ) -> Result<Option<(f64, usize)>, SolverError> {
        if !self.params.is_nonlinear() {
            return Ok(None);
        }
        let total = |t: f64, (y, v): (f64, f64)| (y + u[inp::Y_S] + du[inp::Y_S] * (t - t0), v + du[inp::Y_S]);
        let [(xa, xp_a, road_a), (xb, _, road_b)] = ends;
        // The guards' rates at x, t with the total road (y, ẏ); the road's ÿ
        // is not carried, so in contact the tyre damper's d_R·ÿ is left out
        // (the rates only tell where a guard may dip between two checks).
        let rates = |x: &State, t: f64, (y, v): (f64, f64)| {
            let mut ut = u + du * (t - t0);
            ut[inp::Y_S] = y;
            let mut dut = *du;
            dut[inp::Y_S] = v;
            let xdot = self.model(m).derivative(x, &ut, &dut);
            self.guard_rates(m, x, &xdot, [y, v, 0.0])
        };
        let (road_a, road_b) = (total(sa, road_a), total(sb, road_b));
        let ga = self.guards(m, xa, road_a);
        let gb = self.guards(m, xb, road_b);
        let mut rates_at_ends = None;
        let mut best: Option<(f64, usize)> = None;
        for slot in 0..3 {
            let g_and_rate = |tau: f64| -> Result<(f64, f64), SolverError> {
                let d = self.modes[m.index()].solver.exact(tau)?;
                let (x, road) = self.propagate(&d, m, piece, xa, xp_a, u, du, t0, sa);
                let road = total(sa + tau, road);
                Ok((self.guards(m, &x, road)[slot], rates(&x, sa + tau, road)[slot]))
            };
            let g = |tau: f64| g_and_rate(tau).map(|(g, _)| g);
            if !(ga[slot] >= 0.0 && gb[slot].is_finite()) {
                continue;
            }
            let (ra, rb): &([f64; 3], [f64; 3]) =
                rates_at_ends.get_or_insert_with(|| (rates(xa, sa, road_a), rates(xb, sb, road_b)));
            let (a, b) = ((ga[slot], ra[slot]), (gb[slot], rb[slot]));
            let (mut hi, mut fhi, mut guess) = (sb - sa, gb[slot], f64::NAN);
            if gb[slot] < 0.0 {
                // The first estimate from the cubic through the ends' values
                // and rates: over a whole sub-step the guard is curved, and
                // the secant's first steps would be slow.
                guess = cubic_zero(a, b, sb - sa);
            } else {
                match Self::dip(a, b, sb - sa, &g_and_rate)? {
                    Some((tau, f)) => (hi, fhi) = (tau, f),
                    None => continue,
                }
            }
            let (mut lo, mut flo) = (0.0, ga[slot]);
            let mut side = 0i8;
            for _ in 0..200 {
                if hi - lo <= LOCATE_TOLERANCE {
                    break;
                }
                let mut mid = if guess.is_nan() { (lo * fhi - hi * flo) / (fhi - flo) } else { guess };
                guess = f64::NAN;
                if !(mid > lo && mid < hi) {
                    mid = 0.5 * (lo + hi);
                }
                let fm = g(mid)?;
                if fm < 0.0 {
                    (hi, fhi) = (mid, fm);
                    if side == -1 {
                        flo *= 0.5;
                    }
                    side = -1;
                } else {
                    (lo, flo) = (mid, fm);
                    if side == 1 {
                        fhi *= 0.5;
                    }
                    side = 1;
                }
            }
            if best.is_none_or(|(t, _)| hi < t) {
                best = Some((hi, slot));
            }
        }
        Ok(best)
    }

    /// A guard ≥ 0 at both ends of a sub-step of length `span` that falls
    /// at the start and rises at the end has a minimum inside: a lift-off or
    /// stop contact shorter than the sub-step. The minimum is sought where
    /// the cubic through the known values and rates puts it, on the exact
    /// solution (`g_and_rate`), a few times; Some((τ, g(τ))) with
    /// g(τ) < 0 when the guard dips below 0 there.
    fn dip(
        (ga, ra): (f64, f64),
        (gb, rb): (f64, f64),
        span: f64,
        g_and_rate: &dyn Fn(f64) -> Result<(f64, f64), SolverError>,
    ) -> Result<Option<(f64, f64)>, SolverError> {
        if !(ra < 0.0 && rb > 0.0) {
            return Ok(None);
        }
        // Known (τ, g, ġ), sorted by τ: the minimum lies between the last
        // falling one and the first rising one.
        let mut points = [(0.0, ga, ra), (span, gb, rb), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)];
        for len in 2..5 {
            let k = points[..len].iter().position(|p| p.2 > 0.0).unwrap_or(len - 1).max(1);
            let ((t0, g0, r0), (t1, g1, r1)) = (points[k - 1], points[k]);
            let (tau, predicted) = cubic_minimum((g0, r0), (g1, r1), t1 - t0);
            // A minimum the cubic puts well above 0 is no contact change.
            if predicted > 0.5 * g0.min(g1) || !(tau > 0.0 && tau < t1 - t0) {
                return Ok(None);
            }
            let (g, r) = g_and_rate(t0 + tau)?;
            if g < 0.0 {
                return Ok(Some((t0 + tau, g)));
            }
            points.copy_within(k..len, k + 1);
            points[k] = (t0 + tau, g, r);
        }
        Ok(None)
    }
}

/// The cubic (Hermite form) with value and rate (g0, r0) at 0 and (g1, r1)
/// at d, at s = τ/d.
fn hermite((g0, r0): (f64, f64), (g1, r1): (f64, f64), d: f64, s: f64) -> f64 {
    let (s2, s3) = (s * s, s * s * s);
    g0 * (2.0 * s3 - 3.0 * s2 + 1.0) + d * r0 * (s3 - 2.0 * s2 + s) + g1 * (3.0 * s2 - 2.0 * s3) + d * r1 * (s3 - s2)
}

/// The first zero in (0, d) of the cubic with value and rate (g0, r0) at 0
/// and (g1, r1) at d, g0 ≥ 0 > g1 (by bisection on the cubic alone).
fn cubic_zero((g0, r0): (f64, f64), (g1, r1): (f64, f64), d: f64) -> f64 {
    let p = |s: f64| hermite((g0, r0), (g1, r1), d, s);
    // The first of eight sample intervals where it changes sign, then halved.
    let (mut lo, mut hi) = (0.0, 1.0);
    for k in 1..=8 {
        let s = k as f64 / 8.0;
        if p(s) < 0.0 {
            hi = s;
            break;
        }
        lo = s;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if p(mid) < 0.0 { hi = mid } else { lo = mid }
    }
    0.5 * (lo + hi) * d
}

/// The minimum over [0, d] of the cubic with value and rate (g0, r0) at 0
/// and (g1, r1) at d: (where, value), from nine samples refined by Newton
/// steps on the cubic's derivative.
fn cubic_minimum((g0, r0): (f64, f64), (g1, r1): (f64, f64), d: f64) -> (f64, f64) {
    let p = |s: f64| hermite((g0, r0), (g1, r1), d, s);
    let dp = |s: f64| {
        6.0 * (g0 - g1) * (s * s - s) + d * r0 * (3.0 * s * s - 4.0 * s + 1.0) + d * r1 * (3.0 * s * s - 2.0 * s)
    };
    let ddp = |s: f64| 6.0 * (g0 - g1) * (2.0 * s - 1.0) + d * r0 * (6.0 * s - 4.0) + d * r1 * (6.0 * s - 2.0);
    let mut best = (0.0, g0);
    for k in 1..=8 {
        let s = k as f64 / 8.0;
        if p(s) < best.1 {
            best = (s, p(s));
        }
    }
    let mut s = best.0;
    for _ in 0..4 {
        let c = ddp(s);
        if c > 0.0 {
            s = (s - dp(s) / c).clamp(0.0, 1.0);
        }
    }
    let best = if p(s) < best.1 { (s, p(s)) } else { best };
    (best.0 * d, best.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phasor::MAX_CHAIN;
    use crate::road::{RoadParams, RoadType};

    fn bump(lift_off: bool) -> (Parameters, Road) {
        let p = Parameters { tire_lift_off: lift_off, ..Parameters::default() };
        let road = Road::new(RoadParams {
            kind: RoadType::BumpHalfSine,
            height: 0.1,
            length: 0.5,
            start: 0.05,
            v: 15.0,
            ..RoadParams::default()
        })
        .unwrap();
        (p, road)
    }

    fn run(sim: &mut Simulator, h: f64, t_end: f64, every: f64) -> Vec<(f64, State, Mode)> {
        let (mut x, mut mode, mut t) = (State::zeros(), Mode::LINEAR, 0.0);
        let mut out = vec![(0.0, x, mode)];
        let n = (t_end / h).round() as usize;
        let stride = (every / h).round() as usize;
        for k in 1..=n {
            sim.step(&mut x, &mut mode, &Input::zeros(), &Input::zeros(), t, h).unwrap();
            t = k as f64 * h;
            if k % stride == 0 {
                out.push((t, x, mode));
            }
        }
        out
    }

    #[test]
    fn linear_road_matches_the_input_path() {
        // A ramp profile equals the same ramp given as y_S with a slope.
        let p = Parameters::default();
        let road = Road::new(RoadParams {
            kind: RoadType::Ramp,
            height: 0.05,
            length: 2.0,
            start: 0.0,
            v: 20.0,
            ..RoadParams::default()
        })
        .unwrap();
        let mut sim = Simulator::new(&p, road);
        let mut plain = Simulator::new(&p, Road::none());
        let (mut x1, mut x2, mut m) = (State::zeros(), State::zeros(), Mode::LINEAR);
        let slope = 0.05 * 20.0 / 2.0;
        for k in 0..100 {
            let t = k as f64 * 1e-3;
            sim.step(&mut x1, &mut m, &Input::zeros(), &Input::zeros(), t, 1e-3).unwrap();
            plain
                .step(
                    &mut x2,
                    &mut m,
                    &Input::new(slope * t, 0.0, 0.0, 0.0),
                    &Input::new(slope, 0.0, 0.0, 0.0),
                    t,
                    1e-3,
                )
                .unwrap();
        }
        assert!((x1 - x2).norm() <= 1e-14, "{x1} vs {x2}");
    }

    #[test]
    fn sine_road_matches_the_seed_steady_state() {
        // Seed wheel under a built-in sine: after the transient, amplitude
        // ratio and phase are those of G(jω).
        let p = Parameters::seed();
        let w = 50.0;
        let road = Road::new(RoadParams {
            kind: RoadType::Sine,
            height: 0.01,
            frequency: w / (2.0 * std::f64::consts::PI),
            ..RoadParams::default()
        })
        .unwrap();
        let mut sim = Simulator::new(&p, road);
        let (mut x, mut m) = (State::zeros(), Mode::LINEAR);
        let h = 0.01;
        let mut t = 0.0;
        for k in 0..300 {
            sim.step(&mut x, &mut m, &Input::zeros(), &Input::zeros(), t, h).unwrap();
            t = (k + 1) as f64 * h;
        }
        let g = Complex::new(450.0, 0.0) / Complex::new(500.0 - w * w, 18.75 * w);
        let expected = 0.01 * (g * Complex::new((w * t).cos(), (w * t).sin())).im;
        assert!((x[st::Y_R] - expected).abs() < 1e-12, "{} vs {expected}", x[st::Y_R]);
    }

    #[test]
    fn lift_off_is_located_and_independent_of_the_step_size() {
        let (p, road) = bump(true);
        let fine = run(&mut Simulator::new(&p, road.clone()), 1e-3, 1.0, 1e-2);
        let coarse = run(&mut Simulator::new(&p, road), 1e-2, 1.0, 1e-2);
        assert!(fine.iter().any(|(_, _, m)| !m.contact), "the wheel must leave the road");
        for ((t1, x1, m1), (t2, x2, m2)) in fine.iter().zip(&coarse) {
            assert!((t1 - t2).abs() < 1e-12);
            assert_eq!(m1, m2, "mode at t = {t1}");
            assert!((x1 - x2).norm() <= 1e-8, "t = {t1}: {x1} vs {x2}");
        }
    }

    #[test]
    fn step_events_reports_every_event_and_stops_where_asked() {
        let (p, road) = bump(true);
        let (mut plain, mut seen) = (Simulator::new(&p, road.clone()), Simulator::new(&p, road));
        let (mut x1, mut m1, mut x2, mut m2) = (State::zeros(), Mode::LINEAR, State::zeros(), Mode::LINEAR);
        let mut events = Vec::new();
        // 7 ms: neither breakpoint is a communication point.
        let h = 7e-3;
        for k in 0..150 {
            let t = k as f64 * h;
            plain.step(&mut x1, &mut m1, &Input::zeros(), &Input::zeros(), t, h).unwrap();
            let mut note = |te: f64| {
                events.push(te);
                false
            };
            let (_, stopped) =
                seen.step_events(&mut x2, &mut m2, &Input::zeros(), &Input::zeros(), t, h, &mut note).unwrap();
            assert_eq!(stopped, None);
            // Never stopping: the step is `step`, bit for bit.
            assert_eq!((x1, m1), (x2, m2), "t = {t}");
        }
        // Both breakpoints of the bump (0.05 s and 0.05 + 0.5/15 s) and at least lift-off and touch-down.
        assert!(events.iter().any(|t| (t - 0.05).abs() < 1e-15), "{events:?}");
        assert!(events.iter().any(|t| (t - (0.05 + 0.5 / 15.0)).abs() < 1e-15), "{events:?}");
        assert!(events.len() >= 4, "{events:?}");
        // Asked to stop at the first event inside a step: x and mode are there.
        let (p, road) = bump(true);
        let mut sim = Simulator::new(&p, road);
        let (mut x, mut m) = (State::zeros(), Mode::LINEAR);
        let (_, stopped) =
            sim.step_events(&mut x, &mut m, &Input::zeros(), &Input::zeros(), 0.0, 0.5, &mut |_| true).unwrap();
        assert_eq!(stopped, Some(events[0]));
    }

    #[test]
    fn tyre_force_never_goes_below_zero_with_lift_off() {
        let (p, road) = bump(true);
        let mut sim = Simulator::new(&p, road);
        let (mut x, mut m, mut t) = (State::zeros(), Mode::LINEAR, 0.0);
        let mut min_total: f64 = f64::INFINITY;
        for k in 0..2000 {
            sim.step(&mut x, &mut m, &Input::zeros(), &Input::zeros(), t, 5e-4).unwrap();
            t = (k + 1) as f64 * 5e-4;
            let y = sim.output(m, &x, &Input::zeros(), &Input::zeros(), 0.0, t);
            min_total = min_total.min(p.static_tire_load() + y[crate::model::out::TIRE_FORCE]);
        }
        assert!(min_total >= -1e-6, "total tyre force {min_total}");
        // Without lift-off the same bump pulls on the road.
        let (p, road) = bump(false);
        let mut sim = Simulator::new(&p, road);
        let (mut x, mut m, mut t) = (State::zeros(), Mode::LINEAR, 0.0);
        let mut min_linear: f64 = f64::INFINITY;
        for k in 0..2000 {
            sim.step(&mut x, &mut m, &Input::zeros(), &Input::zeros(), t, 5e-4).unwrap();
            t = (k + 1) as f64 * 5e-4;
            let y = sim.output(m, &x, &Input::zeros(), &Input::zeros(), 0.0, t);
            min_linear = min_linear.min(p.static_tire_load() + y[crate::model::out::TIRE_FORCE]);
        }
        assert!(min_linear < -100.0, "the linear tyre must pull: {min_linear}");
    }

    /// The default car on an ISO 8608 road of `class`, with or without lift-off.
    fn iso(class: i32, lift_off: bool) -> Simulator {
        let p = Parameters { tire_lift_off: lift_off, ..Parameters::default() };
        Simulator::new(&p, Road::new(RoadParams { kind: RoadType::Iso8608, class, ..RoadParams::default() }).unwrap())
    }

    /// Step `sim` to `t_end` at h, calling `each(k, x, mode, outputs)` after
    /// step k; the number of switches. From t_k = k·h as masters compute it,
    /// or (`chained`) from t_(k+1) = t_k + h, where the direct evaluation's
    /// particular solution is continuous from step to step (at k·h it jumps
    /// by an ulp of t at each step, which adds up to 1e-12 of the outputs).
    fn iso_run(
        sim: &mut Simulator,
        h: f64,
        t_end: f64,
        chained: bool,
        each: &mut dyn FnMut(usize, &State, Mode, &Output),
    ) -> usize {
        let (mut x, mut m) = (State::zeros(), Mode::LINEAR);
        let (u, du) = (Input::zeros(), Input::zeros());
        let mut switches = 0;
        let mut t = 0.0;
        for k in 0..(t_end / h).round() as usize {
            if !chained {
                t = k as f64 * h;
            }
            switches += sim.step(&mut x, &mut m, &u, &du, t, h).unwrap().switches;
            // The outputs where the simulator's clock is (t + h, which the
            // next step's k·h may differ from by an ulp).
            each(k + 1, &x, m, &sim.output(m, &x, &u, &du, t + h, t + h));
            t += h;
        }
        switches
    }

    #[test]
    fn advanced_phasors_give_the_direct_sums_outputs() {
        // 30 s of ISO class B, and of class E with lift-off: each output
        // against its RMS, the direct evaluation of every sinusoid.
        for (class, lift_off) in [(2, false), (5, true)] {
            let mut reference = iso(class, lift_off);
            reference.set_direct_sums(true);
            let mut ys = Vec::new();
            let n_ref = iso_run(&mut reference, 1e-3, 30.0, true, &mut |_, _, m, y| ys.push((m, *y)));
            let rms =
                Output::from_fn(|i, _| (ys.iter().map(|(_, y)| y[i] * y[i]).sum::<f64>() / ys.len() as f64).sqrt());
            let mut worst = Output::zeros();
            let n = iso_run(&mut iso(class, lift_off), 1e-3, 30.0, true, &mut |k, _, m, y| {
                assert_eq!(m, ys[k - 1].0, "class {class}: mode at step {k}");
                worst = worst.zip_map(&(y - ys[k - 1].1), |w: f64, d: f64| w.max(d.abs()));
            });
            assert_eq!(n, n_ref);
            assert!(!lift_off || n > 20, "class {class}: the wheel must leave the road often ({n} switches)");
            let rel = worst.component_div(&rms);
            eprintln!("class {class}, lift-off {lift_off}: {n} switches, worst/RMS {rel:.2e}");
            assert!(rel.iter().all(|r| *r <= 1e-12), "class {class}: {rel:e}");
        }
    }

    #[test]
    fn iso_results_do_not_depend_on_the_step_size() {
        // h = 1 ms and 0.5 ms at their common points over 20 s: y_A, y_R,
        // also with lift-off (lift-offs shorter than a sub-step included).
        for (class, lift_off) in [(2, false), (5, false), (2, true), (5, true)] {
            let mut coarse = Vec::new();
            iso_run(&mut iso(class, lift_off), 1e-3, 20.0, false, &mut |_, x, _, _| coarse.push(*x));
            let (mut worst, mut end): (f64, f64) = (0.0, 0.0);
            iso_run(&mut iso(class, lift_off), 5e-4, 20.0, false, &mut |k, x, _, _| {
                if k % 2 == 0 {
                    let c = coarse[k / 2 - 1];
                    end = (x[st::Y_A] - c[st::Y_A]).abs().max((x[st::Y_R] - c[st::Y_R]).abs());
                    worst = worst.max(end);
                }
            });
            eprintln!("class {class}, lift-off {lift_off}: 1 ms vs 0.5 ms {worst:.2e} m, at 20 s {end:.2e} m");
            assert!(worst <= 1e-11, "class {class}, lift-off {lift_off}: {worst:e} m");
        }
    }

    #[test]
    fn a_road_clock_rebuilds_the_phasors_bit_for_bit() {
        // Class E with lift-off, taken mid-chain after switches: a fresh
        // simulator given the clock continues bit for bit; one stepping at
        // another h continues to the same motion.
        let h = 1e-3;
        let mut a = iso(5, true);
        let (mut x, mut m) = (State::zeros(), Mode::LINEAR);
        let (u, du) = (Input::zeros(), Input::zeros());
        let mut switches = 0;
        let mut k = 0;
        while switches < 4 || a.road_clock().is_none_or(|c| c.steps < 5) {
            switches += a.step(&mut x, &mut m, &u, &du, k as f64 * h, h).unwrap().switches;
            k += 1;
        }
        let clock = a.road_clock().unwrap();
        assert!(clock.is_valid() && clock.steps > 0, "{clock:?}");
        let (mut b, mut c) = (iso(5, true), iso(5, true));
        b.set_road_clock(Some(&clock), m);
        c.set_road_clock(Some(&clock), m);
        let t0 = k as f64 * h;
        assert_eq!(a.road_at(t0).0.to_bits(), b.road_at(t0).0.to_bits());
        let (mut xb, mut mb, mut xc, mut mc) = (x, m, x, m);
        let mut after = 0;
        for j in 0..3000 {
            let t = (k + j) as f64 * h;
            after += a.step(&mut x, &mut m, &u, &du, t, h).unwrap().switches;
            b.step(&mut xb, &mut mb, &u, &du, t, h).unwrap();
            assert_eq!((x.map(f64::to_bits), m), (xb.map(f64::to_bits), mb), "step {j}");
            for i in 0..2 {
                c.step(&mut xc, &mut mc, &u, &du, t + i as f64 * h / 2.0, h / 2.0).unwrap();
            }
            assert!((x - xc).amax() <= 1e-11, "step {j}: {x} vs {xc}");
        }
        assert!(after > 0, "switches after the restore too");
        // A clock that cannot be rebuilt is refused by is_valid.
        assert!(!RoadClock { steps: MAX_CHAIN + 1, ..clock }.is_valid());
        assert!(!RoadClock { t: f64::INFINITY, ..clock }.is_valid());
        assert!(!RoadClock { h: 0.0, ..clock }.is_valid(), "a chain of products needs its sub-step");
        assert!(RoadClock { h: 0.0, steps: 0, ..clock }.is_valid());
        // No clock: the phasors start on the direct evaluation again.
        b.set_road_clock(None, m);
        assert!(b.road_clock().is_none());
    }

    /// Largest |suspension travel| over 1 s on a 0.08 m road step, and whether a stop engaged.
    fn worst_travel(p: &Parameters, h: f64) -> (f64, bool, State) {
        let road =
            Road::new(RoadParams { kind: RoadType::Step, height: 0.08, start: 0.0, ..RoadParams::default() }).unwrap();
        let mut sim = Simulator::new(p, road);
        let (mut x, mut m, mut t) = (State::zeros(), Mode::LINEAR, 0.0);
        let (mut worst, mut engaged) = (0.0_f64, false);
        for k in 0..(1.0 / h).round() as usize {
            sim.step(&mut x, &mut m, &Input::zeros(), &Input::zeros(), t, h).unwrap();
            t = (k + 1) as f64 * h;
            worst = worst.max((x[st::Y_A] - x[st::Y_R]).abs());
            engaged |= m.stop != Stop::Free;
        }
        (worst, engaged, x)
    }

    #[test]
    fn bump_stops_limit_travel_progressively() {
        let limit = 0.02;
        let (free, free_engaged, _) = worst_travel(&Parameters::default(), 1e-3);
        let soft = Parameters { travel_limit: limit, c_stop: 5e5, ..Parameters::default() };
        let stiff = Parameters { c_stop: 5e6, ..soft };
        let (w_soft, engaged, x_fine) = worst_travel(&soft, 1e-3);
        let (w_stiff, _, _) = worst_travel(&stiff, 1e-3);
        assert!(!free_engaged && engaged);
        assert!(free > w_soft && w_soft > w_stiff && w_stiff > limit, "{free} {w_soft} {w_stiff}");
        // Overshoot beyond the limit scales like 1/sqrt(c_stop): ten times stiffer, about a third.
        assert!(w_stiff - limit < 0.5 * (w_soft - limit), "{w_soft} {w_stiff}");
        // Switches located on the exact solution: the step size does not matter.
        let (_, _, x_coarse) = worst_travel(&soft, 1e-2);
        assert!((x_fine - x_coarse).norm() <= 1e-8, "{x_fine} vs {x_coarse}");
    }
}
