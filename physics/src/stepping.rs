//! The simulated car: its state, inputs, time and ride metrics, and the
//! communication step that [`Simulator::do_step`] walks through them: the
//! plain linear step where nothing else is needed, else the piecewise-exact
//! step through sub-steps and located events; the outputs at the step's
//! end, computed once; a refused step changes nothing.

use crate::metrics::{
    RideMetrics, Sample, WkFilter, flush_states, flush_subnormal, per_static_load, static_load_scale,
};
use crate::model::{Input, Mode, Output, State, inp, out, st};
use crate::params::{Flag, Parameters};
use crate::phasor::RoadClock;
use crate::simulator::Simulator;
use crate::solver::{CanonicalStep, SolverError};
use std::fmt;

/// What the stepping carries from one communication point to the next.
#[derive(Clone, Debug)]
pub(crate) struct Car {
    x: State,
    mode: Mode,
    /// Time of x and u.
    t: f64,
    u: Input,
    /// Input slopes (first-order hold).
    du: Input,
    wk: WkFilter,
    metrics: RideMetrics,
    /// Time the metrics started (initialization).
    metrics_start: f64,
    /// The RMS values of `metrics` (computed with them).
    rms: [f64; METRICS],
    /// The step size rounding of the last step (derived, not state).
    rounding: CanonicalStep,
    /// [`static_load_scale`] of the parameters, for the tyre-load metric.
    load_scale: f64,
    /// The outputs at t, valid if `y_valid` (computed since anything they
    /// depend on changed).
    y: Output,
    y_valid: bool,
}

impl Car {
    pub(crate) fn new(p: &Parameters) -> Self {
        Self {
            x: State::zeros(),
            mode: Mode::LINEAR,
            t: 0.0,
            u: Input::zeros(),
            du: Input::zeros(),
            wk: WkFilter::new(),
            metrics: RideMetrics::default(),
            metrics_start: 0.0,
            rms: [0.0; METRICS],
            rounding: CanonicalStep::default(),
            load_scale: static_load_scale(p.static_tire_load()),
            y: Output::zeros(),
            y_valid: false,
        }
    }

    pub(crate) fn parameters_changed(&mut self, p: &Parameters) {
        self.load_scale = static_load_scale(p.static_tire_load());
        self.y_valid = false;
    }

    pub(crate) fn road_changed(&mut self) {
        self.y_valid = false;
    }
}

/// Something a step has to say besides its result (for the log).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Note {
    /// A step size not seen before: its discretization was computed.
    NewStepSize(f64),
    /// Contact or stop switches inside the step from `t`.
    Switches {
        /// The step's start.
        t: f64,
        /// How many.
        count: usize,
    },
}

impl fmt::Display for Note {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NewStepSize(h) => write!(f, "new step size h = {h}: discretization computed (one expm)"),
            Self::Switches { t, count } => write!(f, "t = {t}: {count} contact switch(es) in this step"),
        }
    }
}

/// Why a step was refused (nothing changed).
#[derive(Clone, Debug, PartialEq)]
pub enum StepError {
    /// The solver refused the step size or the switching.
    Solver(SolverError),
    /// A value of the result would not be finite.
    NotFinite {
        /// The step's start.
        t: f64,
        /// Its size.
        h: f64,
    },
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Solver(e) => e.fmt(f),
            Self::NotFinite { t, h } => write!(
                f,
                "a step of {h} from t = {t} gives non-finite values (inputs or parameters far outside any physical range); nothing changed"
            ),
        }
    }
}

impl std::error::Error for StepError {}

impl From<SolverError> for StepError {
    fn from(e: SolverError) -> Self {
        Self::Solver(e)
    }
}

/// The sampled signals of the ride metrics, from the outputs.
fn sample_of(y: &Output) -> Sample {
    Sample { a_body: y[out::A_A], travel: y[out::SUSPENSION_TRAVEL], tire_force: y[out::TIRE_FORCE] }
}

/// With `bodyExternal` the body states are the inputs y_B, v_B.
fn follow_body(x: &mut State, u: &Input) {
    x[st::Y_A] = u[inp::Y_B];
    x[st::V_A] = u[inp::V_B];
}

/// The outputs besides the model's y, by their public names: y_road, then
/// the ride metrics in the order of [`RideMetrics::rms_all`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Extra {
    /// y_S plus the built-in road profile.
    YRoad,
    /// RMS body acceleration.
    RmsBodyAcceleration,
    /// The weighted RMS body acceleration a_w.
    Aw,
    /// RMS suspension travel.
    RmsTravel,
    /// RMS dynamic tyre load over the static load.
    RmsTireLoad,
}

impl Extra {
    /// Every one, in order.
    pub const ALL: [Self; 5] = [Self::YRoad, Self::RmsBodyAcceleration, Self::Aw, Self::RmsTravel, Self::RmsTireLoad];

    /// Its public name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::YRoad => "y_road",
            Self::RmsBodyAcceleration => "rmsBodyAcceleration",
            Self::Aw => "a_w",
            Self::RmsTravel => "rmsSuspensionTravel",
            Self::RmsTireLoad => "rmsDynamicTireLoad",
        }
    }

    /// Index k of [`RideMetrics::rms_all`] for a metric.
    pub const fn metric(self) -> Option<usize> {
        match self {
            Self::YRoad => None,
            m => Some(m as usize - 1),
        }
    }
}

/// An unknown of the linearization at the current point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Unknown {
    /// Output i.
    Output(usize),
    /// y_road.
    RoadHeight,
    /// A ride metric.
    Metric,
    /// The derivative of state i.
    Derivative(usize),
}

/// A known of the linearization.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Known {
    /// Input i.
    Input(usize),
    /// State i.
    State(usize),
}

/// The simulator with its outputs current ([`Simulator::readout`]): every
/// [`Simulator`] reader, and the outputs without a check per read.
#[derive(Clone, Copy, Debug)]
pub struct Readout<'a> {
    sim: &'a Simulator,
}

impl Readout<'_> {
    /// The outputs now.
    #[inline]
    pub fn outputs(&self) -> &Output {
        &self.sim.car.y
    }
}

impl std::ops::Deref for Readout<'_> {
    type Target = Simulator;

    #[inline]
    fn deref(&self) -> &Simulator {
        self.sim
    }
}

/// The ride metrics by index: 0 RMS a_A, 1 a_w, 2 RMS travel, 3 RMS dynamic
/// tyre load over the static load.
pub const METRICS: usize = 4;

impl Simulator {
    /// The state [y_A, v_A, y_R, v_R] as stepped or set.
    #[inline]
    pub fn state(&self) -> &State {
        &self.car.x
    }

    /// The state the model uses: x, with an external body's states taken
    /// from its inputs (in Model Exchange the solver's values for them are
    /// not the body's).
    #[inline]
    pub fn model_state(&self) -> State {
        self.body_followed(self.car.x, &self.car.u)
    }

    #[inline]
    fn body_followed(&self, mut x: State, u: &Input) -> State {
        if self.parameters().body_external {
            follow_body(&mut x, u);
        }
        x
    }

    /// Set the state (kept as set; an external body's are read from its inputs).
    #[inline]
    pub fn set_state(&mut self, x: &State) {
        self.car.x = *x;
        self.car.y_valid = false;
    }

    /// The contact mode.
    #[inline]
    pub fn mode(&self) -> Mode {
        self.car.mode
    }

    /// The time of the state and the inputs.
    #[inline]
    pub fn time(&self) -> f64 {
        self.car.t
    }

    /// Set the time (Model Exchange).
    #[inline]
    pub fn set_time(&mut self, t: f64) {
        self.car.t = t;
        self.car.y_valid = false;
    }

    /// The external inputs [y_S, F_A, y_B, v_B].
    #[inline]
    pub fn inputs(&self) -> &Input {
        &self.car.u
    }

    /// The inputs' slopes (first-order hold).
    #[inline]
    pub fn input_slopes(&self) -> &Input {
        &self.car.du
    }

    /// Set input `i`.
    #[inline]
    pub fn set_input(&mut self, i: usize, value: f64) {
        self.car.u[i] = value;
        self.car.y_valid = false;
    }

    /// Set the slope of input `i`; it follows its ramp until set again.
    #[inline]
    pub fn set_input_slope(&mut self, i: usize, value: f64) {
        self.car.du[i] = value;
        self.car.y_valid = false;
    }

    /// Switch a flag. A held body, or one no longer external, is put at
    /// rest at equilibrium (an external one is read from its inputs).
    pub fn set_flag(&mut self, flag: Flag, value: bool) {
        let mut p = *self.parameters();
        if p.flag(flag) == value {
            return;
        }
        p.set_flag(flag, value);
        if p.body_fixed || flag == Flag::bodyExternal {
            self.car.x[st::Y_A] = 0.0;
            self.car.x[st::V_A] = 0.0;
        }
        self.set_parameters(&p);
    }

    /// The ride metrics so far and the time they started.
    pub fn metrics(&self) -> (&RideMetrics, f64) {
        (&self.car.metrics, self.car.metrics_start)
    }

    /// Everything an FMU state restores besides parameters and road: state,
    /// mode, time, inputs and slopes, metrics, and the road phasors' clock.
    #[allow(clippy::too_many_arguments)]
    pub fn restore(
        &mut self,
        x: &State,
        mode: Mode,
        t: f64,
        (u, du): (&Input, &Input),
        metrics: &RideMetrics,
        metrics_start: f64,
        clock: Option<&RoadClock>,
    ) {
        let car = &mut self.car;
        (car.x, car.mode, car.t, car.u, car.du) = (*x, mode, t, *u, *du);
        car.metrics = metrics.clone();
        car.rms = metrics.rms_all();
        car.metrics_start = metrics_start;
        car.y_valid = false;
        self.set_road_clock(clock, mode);
    }

    /// End of initialization: the contact mode that holds at the state, and
    /// the ride metrics start from the outputs there.
    pub fn initialize(&mut self) {
        let road = self.road_now();
        self.car.mode = self.initial_mode(&self.model_state(), road);
        self.car.y_valid = false;
        let first = sample_of(self.outputs());
        self.car.metrics = RideMetrics::start(first);
        self.car.rms = self.car.metrics.rms_all();
        self.car.metrics_start = self.car.t;
    }

    /// The outputs now (computed once after a step or a change).
    #[inline]
    pub fn outputs(&mut self) -> &Output {
        self.update_outputs();
        &self.car.y
    }

    /// Every value a master reads, with the outputs brought up to date once
    /// for all of them (a read of many values checks once, not per value).
    #[inline]
    pub fn readout(&mut self) -> Readout<'_> {
        self.update_outputs();
        Readout { sim: self }
    }

    /// Compute the outputs if anything they depend on changed.
    #[inline]
    fn update_outputs(&mut self) {
        if !self.car.y_valid {
            let c = &self.car;
            let x = self.model_state();
            self.car.y = if self.is_linear() {
                // No profile: the total input is u itself.
                self.model(Mode::LINEAR).output(&x, &c.u, &c.du)
            } else {
                self.output(c.mode, &x, &c.u, &c.du, c.t, c.t)
            };
            self.car.y_valid = true;
        }
    }

    /// Road plus y_S, and its slope, at the current time.
    fn road_now(&self) -> (f64, f64) {
        let c = &self.car;
        let (ut, dut) = self.total_input(&c.u, &c.du, c.t, c.t);
        (ut[inp::Y_S], dut[inp::Y_S])
    }

    /// y_road: y_S plus the built-in profile (+ 0.0 without one, as the sum
    /// with the road gives); on a piece with sinusoids evaluated directly, a
    /// function of t alone whatever steps led there.
    #[inline]
    pub fn road_height(&self) -> f64 {
        let c = &self.car;
        if self.road().is_none() {
            c.u[inp::Y_S] + 0.0
        } else if !self.road().piece(c.t).sines.is_empty() {
            c.u[inp::Y_S] + self.road().eval(c.t).0
        } else {
            self.road_now().0
        }
    }

    /// Ride metric `k` (see [`METRICS`]) so far.
    #[inline]
    pub fn metric(&self, k: usize) -> f64 {
        let rms = self.car.rms[k];
        if k == 3 { rms * self.car.load_scale } else { rms }
    }

    /// The total input and its first three time derivatives now: external
    /// inputs are linear in time, the built-in profile adds its own.
    fn input_derivatives(&self) -> [Input; 4] {
        let c = &self.car;
        let road = self.road().derivatives(c.t);
        let mut u = [c.u, c.du, Input::zeros(), Input::zeros()];
        for (k, r) in road.iter().enumerate() {
            u[k][inp::Y_S] += r;
        }
        u
    }

    /// d/dt (order 1) and d²/dt² (order 2) of y_road now.
    pub fn road_height_derivative(&self, order: usize) -> f64 {
        self.input_derivatives()[order][inp::Y_S]
    }

    /// d/dt (order 1) and d²/dt² (order 2) of output `i` now.
    pub fn output_derivative(&self, i: usize, order: usize) -> f64 {
        let u = self.input_derivatives();
        let (ss, x) = (self.model(self.car.mode), self.model_state());
        if order == 1 { ss.output_rate(&x, &[u[0], u[1], u[2]])[i] } else { ss.output_acceleration(&x, &u)[i] }
    }

    /// d/dT (order 1) and d²/dT² (order 2) of ride metric `k` now.
    pub fn metric_derivative(&self, k: usize, order: usize) -> f64 {
        let u = self.input_derivatives();
        let rate = self.model(self.car.mode).output_rate(&self.model_state(), &[u[0], u[1], u[2]]);
        let m = &self.car.metrics;
        let ds = match k {
            0 => rate[out::A_A],
            1 => m.weighted_rate(&self.car.wk),
            2 => rate[out::SUSPENSION_TRAVEL],
            _ => rate[out::TIRE_FORCE],
        };
        let d = m.rms_derivatives(k, ds)[order - 1];
        if k == 3 { per_static_load(d, self.parameters().static_tire_load()) } else { d }
    }

    /// ẋ now.
    pub fn derivatives(&self) -> State {
        let c = &self.car;
        self.derivative(c.mode, &self.model_state(), &c.u, &c.du, c.t, c.t)
    }

    /// ∂unknown/∂known now: linear within the contact mode, the entries of
    /// A, B, C, D. An external body's inputs act through the body states
    /// they set; those states, set by the inputs, are no independent knowns.
    pub fn partial(&self, unknown: Unknown, known: Known) -> f64 {
        let ss = self.model(self.car.mode);
        let known = match known {
            Known::Input(inp::Y_B) if self.parameters().body_external => Known::State(st::Y_A),
            Known::Input(inp::V_B) if self.parameters().body_external => Known::State(st::V_A),
            Known::State(st::Y_A | st::V_A) if self.parameters().body_external => return 0.0,
            k => k,
        };
        match (unknown, known) {
            (Unknown::Output(i), Known::State(j)) => ss.c[(i, j)],
            (Unknown::Output(i), Known::Input(j)) => ss.d[(i, j)],
            (Unknown::RoadHeight, Known::Input(j)) => f64::from(j == inp::Y_S),
            (Unknown::RoadHeight, Known::State(_)) => 0.0,
            // Accumulated over the past: no instantaneous dependence.
            (Unknown::Metric, _) => 0.0,
            (Unknown::Derivative(i), Known::State(j)) => ss.a[(i, j)],
            (Unknown::Derivative(i), Known::Input(j)) => ss.b[(i, j)],
        }
    }

    /// The event indicators (the guards of the mode) now.
    pub fn event_indicators(&self) -> [f64; 3] {
        self.guards(self.car.mode, &self.model_state(), self.road_now())
    }

    /// The event indicators and their rates now.
    fn guards_and_rates(&self) -> ([f64; 3], [f64; 3]) {
        let c = &self.car;
        let x = self.model_state();
        let g = self.guards(c.mode, &x, self.road_now());
        let road = self.road().derivatives(c.t);
        let y_road = [road[0] + c.u[inp::Y_S], road[1] + c.du[inp::Y_S], road[2]];
        (g, self.guard_rates(c.mode, &x, &self.derivatives(), y_road))
    }

    /// At an event (an indicator reached z ≤ 0) the mode switches; a solver
    /// often stops exactly on the root (z = 0): then the rate decides
    /// whether the guard is on its way out. Returns the next road breakpoint.
    pub fn event_update(&mut self) -> Option<f64> {
        let (g, rates) = self.guards_and_rates();
        let mut mode = self.car.mode;
        for slot in 0..g.len() {
            if g[slot] < 0.0 || (g[slot] == 0.0 && rates[slot] < 0.0) {
                mode = Self::switched(mode, slot);
            }
        }
        self.car.mode = mode;
        self.car.y_valid = false;
        self.road().next_breakpoint(self.car.t, f64::INFINITY)
    }

    /// A Model Exchange integrator step ended at the current time: the ride
    /// metrics take the sample. Returns a guard of the mode below zero and
    /// not on its way back (slot, value): an event the master missed.
    pub fn integrator_step_completed(&mut self) -> Option<(usize, f64)> {
        let t0 = self.car.metrics_start + self.car.metrics.time;
        let h = self.car.t - t0;
        if h > 0.0 {
            let next = sample_of(self.outputs());
            // Non-finite (absurd states from the master): the metrics stay as they were.
            let car = &mut self.car;
            let _ = car.metrics.add(&car.wk, h, t0, next);
            car.rms = car.metrics.rms_all();
        }
        let (g, rates) = self.guards_and_rates();
        (0..g.len()).find(|&k| g[k] < 0.0 && rates[k] <= 0.0).map(|k| (k, g[k]))
    }

    /// The communication step from t by h.
    pub fn do_step(&mut self, t: f64, h: f64, note: &mut dyn FnMut(Note)) -> Result<(), StepError> {
        let hc = self.car.rounding.of(h, t);
        if self.is_linear() {
            return self.step_linear(t, h, hc, None, note);
        }
        match self.affine_road(t, t + h) {
            Some(road) if self.car.mode == Mode::LINEAR => self.step_linear(t, h, hc, Some(road), note),
            _ => self.step_piecewise(t, h, note, &mut |_| false).map(|_| ()),
        }
    }

    /// [`Self::do_step`] that ends at the first event `event` accepts (FMI
    /// 3.0 early return), returning its time; otherwise the same step, bit
    /// for bit.
    pub fn do_step_events(
        &mut self,
        t: f64,
        h: f64,
        note: &mut dyn FnMut(Note),
        event: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Option<f64>, StepError> {
        // The steps without switches or breakpoints are do_step's own.
        if self.is_linear() || (self.car.mode == Mode::LINEAR && self.affine_road(t, t + h).is_some()) {
            return self.do_step(t, h, note).map(|()| None);
        }
        self.step_piecewise(t, h, note, event)
    }

    /// The inputs `u` after a step of h: they follow their ramp until the
    /// master sets them again. Per input, so a held one keeps its bits,
    /// -0.0 included (-0.0 + 0.0 · h would be +0.0).
    fn inputs_after(&self, u: Input, h: f64) -> Input {
        let du = &self.car.du;
        Input::from_fn(|j, _| if du[j] == 0.0 { u[j] } else { u[j] + du[j] * h })
    }

    /// The plain linear step (no nonlinearity; no road, or a road piece
    /// c0 + c1·t over the whole step): a mat-vec, the outputs and the
    /// metrics. Computed into locals: a refused step changes nothing.
    fn step_linear(
        &mut self,
        t: f64,
        h: f64,
        hc: f64,
        road: Option<(f64, f64)>,
        note: &mut dyn FnMut(Note),
    ) -> Result<(), StepError> {
        let (x_now, u_now, du) = (self.car.x, self.car.u, self.car.du);
        // An external body starts the step where its inputs are.
        let x0 = self.body_followed(x_now, &u_now);
        let (disc, fresh) = self.linear_solver().discretization_for(hc)?;
        if fresh {
            note(Note::NewStepSize(h));
        }
        // The total input over the step: external inputs plus the road piece.
        let held = du == Input::zeros();
        let (mut u0, mut du0, mut ramp) = (u_now, du, !held);
        if let Some((c0, c1)) = road {
            u0[inp::Y_S] += c0 + c1 * t;
            du0[inp::Y_S] += c1;
            ramp = du0 != Input::zeros();
        }
        let x = if ramp { disc.step_ramp(&x0, &u0, &du0) } else { disc.step(&x0, &u0) };
        // A long rest decays into subnormal numbers, which are physically 0
        // and would make every later step ~50× slower. (The trigger is a_A
        // at the start of the step, as sampled by the metrics: part of the
        // FMU state, so a restored state steps bit-identically.)
        let x = State::from(flush_states(x.into(), self.car.metrics.last.a_body));
        let u = self.inputs_after(u_now, h);
        // The total input at t + h, where the outputs are read (at a road
        // breakpoint, the road after it, as everywhere).
        let (mut ut, mut dut, mut held) = (u, du, held);
        if road.is_some() {
            let (y, v) = self.road().eval(t + h);
            ut[inp::Y_S] += y;
            dut[inp::Y_S] += v;
            held = dut == Input::zeros();
        }
        let y = self.model(Mode::LINEAR).output_for(&x, &ut, &dut, held);
        // The outputs hold the states. One sum is finite only if every term
        // is (a sum of finite terms that overflows also refuses: such values
        // are far outside any physical range).
        let sum = y.sum() + ut.sum();
        self.finish_step(t, h, hc, sum.is_finite(), (x, None, u), &y)
    }

    /// The piecewise-exact step, ending at the first event `event` accepts.
    /// A refused step leaves the road phasors where they were: the
    /// sub-steps may have advanced them over part of the step.
    fn step_piecewise(
        &mut self,
        t: f64,
        h: f64,
        note: &mut dyn FnMut(Note),
        event: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Option<f64>, StepError> {
        let clock = self.road_clock();
        let result = self.step_piecewise_taken(t, h, note, event);
        if result.is_err() {
            self.set_road_clock(clock.as_ref(), self.car.mode);
        }
        result
    }

    fn step_piecewise_taken(
        &mut self,
        t: f64,
        h: f64,
        note: &mut dyn FnMut(Note),
        event: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Option<f64>, StepError> {
        let (mut x, mut mode) = (self.model_state(), self.car.mode);
        let (u0, du) = (self.car.u, self.car.du);
        let (report, stopped) = self.step_events(&mut x, &mut mode, &u0, &du, t, h, event)?;
        if report.switches > 0 {
            note(Note::Switches { t, count: report.switches });
        }
        let h = stopped.map_or(h, |te| te - t);
        let hc = self.car.rounding.of(h, t);
        let x = x.map(flush_subnormal);
        let u = self.inputs_after(u0, h);
        let y = self.output(mode, &x, &u, &du, t + h, t + h);
        let finite = y.iter().all(|v| v.is_finite()) && u.iter().all(|v| v.is_finite());
        self.finish_step(t, h, hc, finite, (x, Some(mode), u), &y)?;
        Ok(stopped)
    }

    /// The end of every step: the ride metrics take the sample at t + h,
    /// then the new state, mode (None: unchanged), inputs and outputs are
    /// taken. Refused, with nothing changed, if a value is not finite
    /// (`finite` for the caller's, the metrics check their own).
    fn finish_step(
        &mut self,
        t: f64,
        h: f64,
        hc: f64,
        finite: bool,
        (x, mode, u): (State, Option<Mode>, Input),
        y: &Output,
    ) -> Result<(), StepError> {
        let external = self.parameters().body_external;
        let car = &mut self.car;
        let next = sample_of(y);
        if !(finite && car.metrics.add_step(&car.wk, h, hc, next.a_body, next.travel, next.tire_force)) {
            return Err(StepError::NotFinite { t, h });
        }
        car.x = x;
        if let Some(mode) = mode {
            car.mode = mode;
        }
        car.u = u;
        // The body states followed the inputs' ramps: the same values up to rounding.
        if external {
            follow_body(&mut car.x, &car.u);
        }
        car.t = t + h;
        (car.y, car.y_valid) = (*y, true);
        car.rms = car.metrics.rms_all();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::NEARLY_ZERO;
    use crate::road::{Road, RoadParams, RoadType};
    use crate::solver::Discretization;

    fn quiet(_: Note) {}

    fn simulator(p: Parameters, road: RoadParams) -> Simulator {
        let mut sim = Simulator::new(&p, Road::new(road).unwrap());
        sim.initialize();
        sim
    }

    fn iso(class: i32, lift_off: bool) -> Simulator {
        let p = Parameters { tire_lift_off: lift_off, ..Parameters::default() };
        simulator(p, RoadParams { kind: RoadType::Iso8608, class, ..RoadParams::default() })
    }

    #[test]
    fn a_flat_road_step_is_the_exact_discretization() {
        // One step with y_S and F_A held and then ramped: the state is the
        // augmented matrix exponential's, the outputs those of the model at
        // the new state and inputs.
        let p = Parameters::default();
        let mut sim = simulator(p, RoadParams::default());
        let ss = *sim.model(Mode::LINEAR);
        let (u, du) = (Input::new(0.01, 50.0, 0.0, 0.0), Input::new(0.2, -30.0, 0.0, 0.0));
        for (k, slope) in [(0, false), (1, true)] {
            let (x0, t) = (*sim.state(), sim.time());
            sim.set_input(inp::Y_S, u[0]);
            sim.set_input(inp::F_A, u[1]);
            if slope {
                sim.set_input_slope(inp::Y_S, du[0]);
                sim.set_input_slope(inp::F_A, du[1]);
            }
            let h = 2e-3;
            sim.do_step(t, h, &mut quiet).unwrap();
            let d = Discretization::new(&ss, h).unwrap();
            let expected = if slope { d.step_ramp(&x0, &u, &du) } else { d.step(&x0, &u) };
            assert!((sim.state() - expected).amax() <= 1e-15, "step {k}: {} vs {expected}", sim.state());
            assert_eq!(sim.time(), t + h);
            let u1 = if slope { u + du * h } else { u };
            assert_eq!(*sim.inputs(), u1, "the inputs follow their ramps");
            let y = ss.output(sim.state(), &u1, &du.map(|v| if slope { v } else { 0.0 }));
            assert!((sim.outputs() - y).amax() <= 1e-12, "step {k}: {} vs {y}", sim.outputs());
        }
    }

    #[test]
    fn a_held_input_settles_at_the_static_deflection() {
        // y_S held: both masses end where the road puts them (closed form:
        // the springs unloaded again), whatever the step size.
        for h in [1e-3, 7e-3] {
            let mut sim = simulator(Parameters::default(), RoadParams::default());
            sim.set_input(inp::Y_S, 0.02);
            let n = (10.0 / h) as usize;
            for k in 0..n {
                sim.do_step(k as f64 * h, h, &mut quiet).unwrap();
            }
            let x = sim.state();
            assert!((x[st::Y_A] - 0.02).abs() < 1e-9 && (x[st::Y_R] - 0.02).abs() < 1e-9, "h = {h}: {x}");
            assert!(sim.outputs()[out::SUSPENSION_TRAVEL].abs() < 1e-9);
            assert_eq!(sim.road_height(), 0.02);
        }
    }

    #[test]
    fn a_step_stops_at_the_event_the_callback_accepts() {
        // A bump from t = 10.5 ms to 10.5 ms + 0.5 m / 15 m/s: a step over
        // the start ends exactly there when the callback accepts it (early
        // return), and goes on to the same end as `do_step` when it does not.
        let p = Parameters::default();
        let road = RoadParams {
            kind: RoadType::BumpHalfSine,
            height: 0.1,
            length: 0.5,
            start: 0.0105,
            v: 15.0,
            ..Default::default()
        };
        let (mut a, mut b) = (simulator(p, road), simulator(p, road));
        let mut seen = Vec::new();
        let stopped = a
            .do_step_events(0.0, 0.02, &mut quiet, &mut |te| {
                seen.push(te);
                true
            })
            .unwrap();
        assert_eq!(stopped, Some(0.0105));
        assert_eq!(seen, [0.0105]);
        assert_eq!(a.time(), 0.0105);
        assert_eq!(a.state(), &State::zeros(), "nothing moved before the bump");
        // Not accepted: the same bits as do_step.
        let mut c = simulator(p, road);
        assert_eq!(c.do_step_events(0.0, 0.02, &mut quiet, &mut |_| false).unwrap(), None);
        b.do_step(0.0, 0.02, &mut quiet).unwrap();
        assert_eq!(b.state().map(f64::to_bits), c.state().map(f64::to_bits));
        assert_eq!(b.outputs().map(f64::to_bits), c.outputs().map(f64::to_bits));
        // From the bump's start the rest of the step: the same point, up to
        // the splitting of the step.
        a.do_step(0.0105, 0.02 - 0.0105, &mut quiet).unwrap();
        assert!((a.state() - b.state()).amax() <= 1e-15, "{} vs {}", a.state(), b.state());
    }

    #[test]
    fn a_step_reports_its_switches_and_new_step_sizes() {
        // Class E with lift-off: the first step with switches says so, with
        // its start; its count of contact changes matches the mode's.
        let mut sim = iso(5, true);
        let h = 1e-3;
        let mut k = 0;
        loop {
            assert!(k < 20_000, "class E lifts the wheel off within 20 s");
            let (t, before) = (k as f64 * h, sim.mode().contact);
            let mut notes = Vec::new();
            sim.do_step(t, h, &mut |n| notes.push(n)).unwrap();
            k += 1;
            if let [Note::Switches { t: at, count }] = notes[..] {
                assert_eq!(at, t);
                assert_eq!(count % 2 == 1, sim.mode().contact != before, "{count} switches");
                break;
            }
            assert!(notes.is_empty(), "{notes:?}");
            assert_eq!(sim.mode().contact, before, "a switch without its note");
        }
        let mut flat = simulator(Parameters::default(), RoadParams::default());
        let mut notes = Vec::new();
        flat.do_step(0.0, 3e-3, &mut |n| notes.push(n)).unwrap();
        flat.do_step(3e-3, 3e-3, &mut |n| notes.push(n)).unwrap();
        assert_eq!(notes, [Note::NewStepSize(3e-3)], "one expm per new step size");
    }

    #[test]
    fn a_refused_step_changes_nothing_not_even_the_road_phasors() {
        // On the ISO road a step of 1e5 s needs 1e8 sub-steps and is
        // refused: state, time, outputs and the phasors' clock stay.
        let mut sim = iso(2, false);
        for k in 0..5 {
            sim.do_step(k as f64 * 1e-3, 1e-3, &mut quiet).unwrap();
        }
        let (x, t, y, clock) = (*sim.state(), sim.time(), *sim.outputs(), sim.road_clock());
        let err = sim.do_step(t, 1e5, &mut quiet).unwrap_err();
        assert!(matches!(err, StepError::Solver(SolverError::TooManySubSteps(_))), "{err}");
        assert_eq!((*sim.state(), sim.time(), sim.road_clock()), (x, t, clock));
        assert_eq!(sim.outputs().map(f64::to_bits), y.map(f64::to_bits));
        // A step refused for non-finite values, part way through the sub-steps.
        sim.set_input(inp::F_A, 1e308);
        let err = sim.do_step(t, 5e-3, &mut quiet).unwrap_err();
        assert_eq!(err, StepError::NotFinite { t, h: 5e-3 });
        assert_eq!((*sim.state(), sim.time(), sim.road_clock()), (x, t, clock));
        // And it continues as if the refused steps had never been tried.
        sim.set_input(inp::F_A, 0.0);
        let mut twin = iso(2, false);
        for k in 0..10 {
            twin.do_step(k as f64 * 1e-3, 1e-3, &mut quiet).unwrap();
            if k >= 5 {
                sim.do_step(k as f64 * 1e-3, 1e-3, &mut quiet).unwrap();
            }
        }
        assert_eq!(sim.state().map(f64::to_bits), twin.state().map(f64::to_bits));
    }

    #[test]
    fn output_derivatives_are_the_rates_of_the_stepped_outputs() {
        // Central differences of the outputs stepped to t, t + δ and t + 2δ
        // (sine road, a ramped input): the first and second derivatives the
        // simulator reports at t + δ.
        let p = Parameters::default();
        let road = RoadParams { kind: RoadType::Sine, height: 0.01, frequency: 3.0, ..RoadParams::default() };
        let mut base = simulator(p, road);
        base.set_input_slope(inp::F_A, 40.0);
        for k in 0..300 {
            base.do_step(k as f64 * 1e-3, 1e-3, &mut quiet).unwrap();
        }
        let (t, d) = (base.time(), 1e-4);
        let at = |span: f64| {
            let mut s = base.clone();
            if span > 0.0 {
                s.do_step(t, span, &mut quiet).unwrap();
            }
            s
        };
        let (mut s0, mut s1, mut s2) = (at(0.0), at(d), at(2.0 * d));
        let (y0, y1, y2) = (*s0.outputs(), *s1.outputs(), *s2.outputs());
        for i in 0..crate::model::NY {
            let rate = (y2[i] - y0[i]) / (2.0 * d);
            let acc = (y2[i] - 2.0 * y1[i] + y0[i]) / (d * d);
            let (r, a) = (s1.output_derivative(i, 1), s1.output_derivative(i, 2));
            assert!((rate - r).abs() <= 1e-4 * (r.abs() + a.abs() * d), "output {i}: {rate} vs {r}");
            assert!((acc - a).abs() <= 1e-3 * (a.abs() + r.abs() / d * 1e-2), "output {i}: {acc} vs {a}");
        }
        let rate = (s2.road_height() - s0.road_height()) / (2.0 * d);
        let r = s1.road_height_derivative(1);
        assert!((rate - r).abs() <= 1e-6 * r.abs(), "{rate} vs {r}");
    }

    #[test]
    fn an_external_body_follows_its_inputs() {
        // With bodyExternal the body states are y_B, v_B, ramped with their
        // slopes over the step; the wheel sees the body there.
        let p = Parameters { body_external: true, ..Parameters::default() };
        let mut sim = simulator(p, RoadParams::default());
        sim.set_input(inp::Y_B, 0.01);
        sim.set_input(inp::V_B, -0.2);
        sim.set_input_slope(inp::Y_B, -0.2);
        let h = 1e-3;
        sim.do_step(0.0, h, &mut quiet).unwrap();
        assert_eq!(sim.state()[st::Y_A], 0.01 - 0.2 * h);
        assert_eq!(sim.state()[st::V_A], -0.2);
        assert_eq!(sim.model_state(), *sim.state());
        // The state set by a solver is not the body's: the model reads the inputs.
        sim.set_state(&State::new(5.0, 5.0, 0.0, 0.0));
        assert_eq!(sim.model_state()[st::Y_A], sim.inputs()[inp::Y_B]);
        // Switching the flag off puts the body at rest at equilibrium.
        sim.set_flag(Flag::bodyExternal, false);
        assert_eq!((sim.state()[st::Y_A], sim.state()[st::V_A]), (0.0, 0.0));
    }

    #[test]
    fn a_restored_state_continues_the_iso_road_bit_for_bit() {
        // ISO class E with lift-off, the state taken after switches and in
        // the middle of a chain of phasor products, through JSON into a fresh
        // simulator: the same bits from there on. Restored into one stepping
        // at another h, the same motion.
        let h = 1e-3;
        let mut a = iso(5, true);
        let mut k = 0;
        while a.mode().contact || a.road_clock().is_none_or(|c| c.steps < 3) {
            a.do_step(k as f64 * h, h, &mut quiet).unwrap();
            k += 1;
        }
        let (m, start) = a.metrics();
        let saved = (
            <[f64; 4]>::from(*a.state()),
            a.mode(),
            a.time(),
            <[f64; 4]>::from(*a.inputs()),
            m.clone(),
            start,
            a.road_clock(),
        );
        let json = serde_json::to_string(&saved).unwrap();
        let (x, mode, t, u, metrics, start, clock): (
            [f64; 4],
            Mode,
            f64,
            [f64; 4],
            RideMetrics,
            f64,
            Option<RoadClock>,
        ) = serde_json::from_str(&json).unwrap();
        let (mut b, mut c) = (iso(5, true), iso(5, true));
        for s in [&mut b, &mut c] {
            s.restore(&State::from(x), mode, t, (&Input::from(u), &Input::zeros()), &metrics, start, clock.as_ref());
        }
        assert_eq!(a.road_height().to_bits(), b.road_height().to_bits());
        let mut lifted = 0;
        for j in 0..2000 {
            let t = (k + j) as f64 * h;
            a.do_step(t, h, &mut quiet).unwrap();
            b.do_step(t, h, &mut quiet).unwrap();
            assert_eq!(a.state().map(f64::to_bits), b.state().map(f64::to_bits), "step {j}");
            assert_eq!((a.mode(), a.road_height().to_bits()), (b.mode(), b.road_height().to_bits()));
            assert_eq!(a.outputs().map(f64::to_bits), b.outputs().map(f64::to_bits));
            lifted += usize::from(!a.mode().contact);
            c.do_step(t, h / 2.0, &mut quiet).unwrap();
            c.do_step(t + h / 2.0, h / 2.0, &mut quiet).unwrap();
            assert!((a.state() - c.state()).amax() <= 1e-11, "step {j}: {} vs {}", a.state(), c.state());
        }
        assert!(lifted > 0, "the wheel must leave the road after the restore too");
    }

    #[test]
    fn a_long_rest_decays_without_subnormal_states() {
        // After a disturbance the car and the Wk filter decay towards 0;
        // subnormal entries (which slow every operation) must be flushed
        // as they appear, although the flush test runs only once the
        // signals are nearly zero. A stiffer damper makes the fast Wk
        // sections reach the subnormal range long before a_w does.
        for (d_a, steps) in [(None, 2_000_000u32), (Some(3000.0), 400_000), (Some(6000.0), 400_000)] {
            let mut p = Parameters::default();
            if let Some(d) = d_a {
                p.d_A = d;
            }
            let mut sim = simulator(p, RoadParams::default());
            let h = 1e-3;
            let mut nearly_zero_from = None;
            for k in 0..steps {
                let t = f64::from(k) * h;
                match k {
                    0 => sim.set_input(inp::Y_S, 0.02),
                    100 => sim.set_input(inp::F_A, 300.0),
                    200 => {
                        sim.set_input(inp::Y_S, 0.0);
                        sim.set_input(inp::F_A, 0.0)
                    }
                    _ => {}
                }
                sim.do_step(t, h, &mut quiet).unwrap();
                let m = sim.metrics().0;
                if let Some(v) = sim.state().iter().chain(&m.wk_shifted.0).find(|v| v.is_subnormal()) {
                    panic!("d_A {d_a:?}, step {k}: subnormal state {v:e}: x = {}, v = {:?}", sim.state(), m.wk_shifted);
                }
                if nearly_zero_from.is_none() && m.last.a_body.abs() < NEARLY_ZERO {
                    nearly_zero_from = Some(k);
                }
            }
            // The run reaches the regime where the flush test runs.
            assert!(nearly_zero_from.is_some_and(|k| k < steps - 100_000), "d_A {d_a:?}: {nearly_zero_from:?}");
            assert!(sim.state().iter().all(|v| v.abs() < 1e-250), "d_A {d_a:?}: x = {}", sim.state());
        }
    }
}
