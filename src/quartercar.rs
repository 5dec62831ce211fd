//! The QuarterCar FMU model: maps the variables of modelDescription.xml onto
//! the physics core, by name. Which physics quantity a variable is follows
//! from the names the physics gives its parameters, inputs, outputs and
//! states; the constants below check at compile time that every variable
//! has one and every physics quantity has its variable, with the XML's
//! start values equal to the physics defaults.

use crate::fmi::{Causality, Log, Model, Phase, Severity, no_variable};
use crate::md::{self, BooleanVar, IntegerVar, RealVar, same_name};
use crate::physics::metrics::{
    RideMetrics, Sample, WkFilter, flush_states, flush_subnormal, per_static_load, static_load_scale,
};
use crate::physics::model::{NU, NX, Stop, inp, out, st};
use crate::physics::solver::CanonicalStep;
use crate::physics::{
    Flag, Input, Mode, Output, Param, ParamError, Parameters, Road, RoadClock, RoadParams, RoadType, Simulator, State,
};
use serde::{Deserialize, Serialize};

/// Nominal magnitudes of [y_A, v_A, y_R, v_R] for Model Exchange solvers
/// (fmpy's CVode uses rtol·nominal as the absolute tolerance): road
/// displacements of centimetres, speeds of decimetres per second.
const NOMINALS: [f64; NX] = [0.01, 0.1, 0.01, 0.1];

/// One quarter car: road, simulator (with the parameters), state, inputs and slopes.
#[derive(Clone, Debug)]
pub struct QuarterCar {
    road: RoadParams,
    /// Why the current road parameters are refused (reported at initialization).
    road_error: Option<String>,
    sim: Simulator,
    x: State,
    mode: Mode,
    /// Time of x and u.
    t: f64,
    u: Input,
    /// Input slopes from fmi2SetRealInputDerivatives (first-order hold).
    du: Input,
    /// Every Real output by its index in `md::REAL_OUTPUTS`: those of y
    /// valid if `y_valid`, y_road and the ride metrics ([`Rest`]) if
    /// `rest_valid` (computed when first read).
    published: [f64; N_OUT],
    y_valid: bool,
    rest_valid: bool,
    /// y_road is not in `published` yet: on a piece with sinusoids it is
    /// evaluated directly (a function of t alone, whatever steps led
    /// there), and only when read.
    road_pending: bool,
    /// [`static_load_scale`] of the parameters, for the tyre-load metric.
    load_scale: f64,
    wk: WkFilter,
    metrics: RideMetrics,
    /// Time the metrics started (initialization).
    metrics_start: f64,
    /// The step size rounding of the last step (derived, not state).
    rounding: CanonicalStep,
}

/// The sampled signals of the ride metrics, from the outputs.
fn sample_of(y: &Output) -> Sample {
    Sample { a_body: y[out::A_A], travel: y[out::SUSPENSION_TRAVEL], tire_force: y[out::TIRE_FORCE] }
}

/// What an FMU state holds of the model. The simulator's caches are derived
/// and rebuilt, bit-identically.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Parameters.
    pub params: Parameters,
    /// Road parameters.
    pub road: RoadParams,
    /// State [y_A, v_A, y_R, v_R].
    pub x: [f64; 4],
    /// Contact mode.
    pub mode: Mode,
    /// Time of x and u.
    pub t: f64,
    /// Inputs [y_S, F_A, y_B, v_B].
    pub u: [f64; NU],
    /// Input slopes [ẏ_S, Ḟ_A, ẏ_B, v̇_B].
    pub du: [f64; NU],
    /// Ride metrics so far.
    pub metrics: RideMetrics,
    /// Time the metrics started.
    pub metrics_start: f64,
    /// Where the road's phasors are (they are rebuilt from it bit for bit;
    /// None: there are none).
    #[serde(default)]
    pub road_clock: Option<RoadClock>,
}

/// The outputs besides y, by their index in `QuarterCar::rest`: y_road,
/// then the ride metrics in the order of [`RideMetrics::rms_all`].
#[derive(Clone, Copy, Debug, PartialEq)]
enum Rest {
    YRoad,
    RmsBodyAcceleration,
    Aw,
    RmsTravel,
    RmsTireLoad,
}

impl Rest {
    const ALL: [Self; 5] = [Self::YRoad, Self::RmsBodyAcceleration, Self::Aw, Self::RmsTravel, Self::RmsTireLoad];

    const fn name(self) -> &'static str {
        match self {
            Self::YRoad => "y_road",
            Self::RmsBodyAcceleration => "rmsBodyAcceleration",
            Self::Aw => "a_w",
            Self::RmsTravel => "rmsSuspensionTravel",
            Self::RmsTireLoad => "rmsDynamicTireLoad",
        }
    }

    /// Index k of [`RideMetrics::rms_all`] for a metric.
    const fn metric(self) -> Option<usize> {
        match self {
            Self::YRoad => None,
            m => Some(m as usize - 1),
        }
    }
}

/// The road parameters held in Real variables.
#[derive(Clone, Copy, Debug, PartialEq)]
enum RoadReal {
    Height,
    Length,
    Start,
    Frequency,
    Speed,
    Waviness,
}

impl RoadReal {
    const ALL: [Self; 6] = [Self::Height, Self::Length, Self::Start, Self::Frequency, Self::Speed, Self::Waviness];

    const fn name(self) -> &'static str {
        match self {
            Self::Height => "roadHeight",
            Self::Length => "roadLength",
            Self::Start => "roadStart",
            Self::Frequency => "roadFrequency",
            Self::Speed => "v",
            Self::Waviness => "w",
        }
    }

    fn get(self, r: &RoadParams) -> f64 {
        match self {
            Self::Height => r.height,
            Self::Length => r.length,
            Self::Start => r.start,
            Self::Frequency => r.frequency,
            Self::Speed => r.v,
            Self::Waviness => r.w,
        }
    }

    fn slot(self, r: &mut RoadParams) -> &mut f64 {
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

/// A Real variable as the physics sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Role {
    Parameter(Param),
    Road(RoadReal),
    /// Index into [`Input`].
    Input(usize),
    /// Index into [`Output`].
    Output(usize),
    Rest(Rest),
    /// Index into [`State`] of the state it is the derivative of.
    Derivative(usize),
}

/// The index of `name` in `names`.
const fn position(names: &[&str], name: &str) -> Option<usize> {
    let mut i = 0;
    while i < names.len() {
        if same_name(names[i], name) {
            return Some(i);
        }
        i += 1;
    }
    None
}

/// The role of a Real variable, by its name and causality; a variable the
/// physics has no quantity for fails the build.
const fn role_of(var: RealVar) -> Role {
    let name = var.name();
    let role = match var.causality() {
        Causality::Parameter => match Param::named(name) {
            Some(p) => Some(Role::Parameter(p)),
            None => {
                let mut found = None;
                let mut i = 0;
                while i < RoadReal::ALL.len() {
                    if same_name(RoadReal::ALL[i].name(), name) {
                        found = Some(Role::Road(RoadReal::ALL[i]));
                    }
                    i += 1;
                }
                found
            }
        },
        Causality::Input => match position(&inp::NAMES, name) {
            Some(i) => Some(Role::Input(i)),
            None => None,
        },
        Causality::Output => match position(&out::NAMES, name) {
            Some(i) => Some(Role::Output(i)),
            None => {
                let mut found = None;
                let mut i = 0;
                while i < Rest::ALL.len() {
                    if same_name(Rest::ALL[i].name(), name) {
                        found = Some(Role::Rest(Rest::ALL[i]));
                    }
                    i += 1;
                }
                found
            }
        },
        Causality::Local => {
            // A state derivative: the physics index of its state.
            let mut found = None;
            let mut k = 0;
            while k < md::CONTINUOUS_STATES.len() {
                let (state, der) = md::CONTINUOUS_STATES[k];
                if der as usize == var as usize {
                    found = match position(&st::NAMES, state.name()) {
                        Some(i) => Some(Role::Derivative(i)),
                        None => None,
                    };
                }
                k += 1;
            }
            found
        }
        _ => None,
    };
    match role {
        Some(role) => role,
        None => panic!("a Real variable of modelDescription.xml has no physics quantity of that name and causality"),
    }
}

/// The role of every Real variable, indexed by its position in
/// `RealVar::ALL` (its discriminant): one load per value on the Get/Set path.
const ROLES: [Role; RealVar::ALL.len()] = {
    let mut table = [Role::Input(0); RealVar::ALL.len()];
    let mut i = 0;
    while i < table.len() {
        table[i] = role_of(RealVar::ALL[i]);
        i += 1;
    }
    table
};

/// Number of Real outputs.
const N_OUT: usize = md::REAL_OUTPUTS.len();

/// The role of each Real output, by its index in `md::REAL_OUTPUTS`.
const OUTPUT_ROLES: [Role; N_OUT] = {
    let mut table = [Role::Input(0); N_OUT];
    let mut k = 0;
    while k < N_OUT {
        table[k] = role_of(md::REAL_OUTPUTS[k]);
        k += 1;
    }
    table
};

/// The index in `published` of output i of [`Output`].
const fn published_index(i: usize) -> usize {
    let mut k = 0;
    while k < N_OUT {
        if let Role::Output(j) = OUTPUT_ROLES[k]
            && j == i
        {
            return k;
        }
        k += 1;
    }
    panic!("an output of the physics is not published")
}

/// The largest Real value reference.
const MAX_REAL_VR: usize = {
    let (mut max, mut i) = (0, 0);
    while i < RealVar::ALL.len() {
        let vr = RealVar::ALL[i].vr() as usize;
        if vr > max {
            max = vr;
        }
        i += 1;
    }
    max
};

/// By value reference: the index of a Real output in `published`, or
/// [`NONE`] (one load per value read after every step).
const OUTPUT_BY_VR: [u8; MAX_REAL_VR + 1] = {
    let mut table = [NONE; MAX_REAL_VR + 1];
    let mut k = 0;
    while k < N_OUT {
        table[md::REAL_OUTPUTS[k].vr() as usize] = k as u8;
        k += 1;
    }
    table
};

const NONE: u8 = u8::MAX;

/// The Boolean parameters by the discriminant of their variable (None: `contact`).
const FLAGS: [Option<Flag>; BooleanVar::ALL.len()] = {
    let mut table = [None; BooleanVar::ALL.len()];
    let mut i = 0;
    while i < table.len() {
        let var = BooleanVar::ALL[i];
        table[i] = Flag::named(var.name());
        let is_parameter = matches!(var.causality(), Causality::Parameter);
        assert!(table[i].is_some() == is_parameter, "a Boolean parameter of the XML is no Flag of the physics");
        i += 1;
    }
    table
};

/// Every physics quantity has its variable, and the XML's start values are
/// the physics defaults.
const _: () = {
    let d = Parameters::DEFAULT;
    let mut i = 0;
    while i < Param::ALL.len() {
        let p = Param::ALL[i];
        match RealVar::named(p.name()) {
            Some(var) => match var.start() {
                Some(start) => {
                    assert!(start.to_bits() == d.get(p).to_bits(), "a parameter's XML start is not its default")
                }
                None => panic!("a parameter has no XML start"),
            },
            None => panic!("a Param of the physics has no Real variable"),
        }
        i += 1;
    }
    let mut i = 0;
    while i < Flag::ALL.len() {
        let f = Flag::ALL[i];
        match BooleanVar::named(f.name()) {
            Some(var) => {
                assert!(matches!(var.start(), Some(v) if v == d.flag(f)), "a flag's XML start is not its default")
            }
            None => panic!("a Flag of the physics has no Boolean variable"),
        }
        i += 1;
    }
    let mut i = 0;
    while i < out::NAMES.len() {
        assert!(RealVar::named(out::NAMES[i]).is_some(), "an output of the physics has no variable");
        i += 1;
    }
    let mut i = 0;
    while i < inp::NAMES.len() {
        assert!(RealVar::named(inp::NAMES[i]).is_some(), "an input of the physics has no variable");
        i += 1;
    }
    // The XML's states in the physics' order.
    assert!(md::CONTINUOUS_STATES.len() == NX, "the XML's continuous states are not the physics' states");
    let mut i = 0;
    while i < NX {
        assert!(
            same_name(md::CONTINUOUS_STATES[i].0.name(), st::NAMES[i]),
            "the XML's states are not in physics order"
        );
        i += 1;
    }
};

#[inline]
fn role(var: RealVar) -> Role {
    ROLES[var as usize]
}

/// The state index of a continuous-state variable (ModelStructure/Derivatives order).
fn state_index(var: RealVar) -> Option<usize> {
    md::CONTINUOUS_STATES.iter().position(|(s, _)| *s == var)
}

/// Why a Real may not take a value now.
#[derive(Debug)]
enum Refusal {
    /// Its causality and variability forbid setting it in this phase.
    NotNow(&'static str),
    /// A parameter's own rule.
    Parameter(ParamError),
    NotFinite,
    /// Outside modelDescription.xml's [min, max].
    OutOfRange(f64, f64),
}

impl Refusal {
    fn text(self, var: RealVar, value: f64) -> String {
        let name = var.name();
        match self {
            Self::NotNow(why) => format!("{name} {why}"),
            Self::Parameter(e) => e.to_string(),
            Self::NotFinite => format!("{name} = {value} refused: must be finite"),
            Self::OutOfRange(lo, hi) => {
                format!("{name} = {value} refused: outside [min, max] = [{lo}, {hi}] of modelDescription.xml")
            }
        }
    }
}

/// Whether `var` may be set to `value` in `phase`, and if not, why.
fn refusal(var: RealVar, value: f64, phase: Phase) -> Option<Refusal> {
    if let Err(why) = phase.may_set(var.causality(), var.variability()) {
        return Some(Refusal::NotNow(why));
    }
    match role(var) {
        Role::Parameter(p) => {
            if let Err(e) = p.check(value) {
                return Some(Refusal::Parameter(e));
            }
        }
        _ if !value.is_finite() => return Some(Refusal::NotFinite),
        _ => {}
    }
    let (lo, hi) = var.range();
    (value < lo || value > hi).then_some(Refusal::OutOfRange(lo, hi))
}

fn real(vr: u32) -> Result<RealVar, String> {
    RealVar::from_vr(vr).ok_or_else(|| no_variable::<QuarterCar>(vr, "Real"))
}

fn road_defaults() -> RoadParams {
    let r = |var: RealVar| var.start().unwrap_or(0.0);
    let i = |var: IntegerVar| var.start().unwrap_or(0);
    RoadParams {
        kind: RoadType::from_code(i(IntegerVar::roadType)).unwrap_or(RoadType::None),
        height: r(RealVar::roadHeight),
        length: r(RealVar::roadLength),
        start: r(RealVar::roadStart),
        frequency: r(RealVar::roadFrequency),
        v: r(RealVar::v),
        class: i(IntegerVar::roadClass),
        w: r(RealVar::w),
        seed: i(IntegerVar::roadSeed),
    }
}

/// `v` read lane by lane. The state and the inputs were last written lane
/// by lane (by the previous step, by fmi2SetReal), and a wider load over
/// narrower stores still in flight is not store-forwarded: it waits until
/// they reach the cache. black_box keeps the compiler from merging the
/// lane loads into vector loads again.
#[inline(always)]
fn by_lane<const N: usize>(v: &nalgebra::SVector<f64, N>) -> nalgebra::SVector<f64, N> {
    nalgebra::SVector::from_fn(|i, _| std::hint::black_box(v[i]))
}

/// With `bodyExternal` the body states are the inputs y_B, v_B.
#[inline(always)]
fn follow_body(x: &mut State, u: &Input) {
    x[st::Y_A] = u[inp::Y_B];
    x[st::V_A] = u[inp::V_B];
}

impl QuarterCar {
    /// The state the model uses: x, with an external body's states taken
    /// from its inputs (in Model Exchange the solver's values for them are
    /// not the body's).
    #[inline]
    fn model_state(&self) -> State {
        self.body_followed(self.x, &self.u)
    }

    /// `x` with an external body's states taken from the inputs `u`.
    #[inline]
    fn body_followed(&self, mut x: State, u: &Input) -> State {
        if self.sim.parameters().body_external {
            follow_body(&mut x, u);
        }
        x
    }

    /// The current parameters.
    pub fn parameters(&self) -> &Parameters {
        self.sim.parameters()
    }

    /// The current state [y_A, v_A, y_R, v_R].
    pub fn state(&self) -> &State {
        &self.x
    }

    /// Every Real output, current.
    #[inline]
    fn published(&mut self) -> &[f64; N_OUT] {
        if !self.y_valid {
            self.refresh_outputs();
        }
        if !self.rest_valid {
            self.refresh_rest_when_read();
        }
        &self.published
    }

    #[inline(never)]
    fn refresh_outputs(&mut self) {
        let x = self.model_state();
        let y = if self.sim.is_linear() {
            // No profile: the total input is u itself.
            self.sim.model(Mode::LINEAR).output(&x, &self.u, &self.du)
        } else {
            self.sim.output(self.mode, &x, &self.u, &self.du, self.t, self.t)
        };
        self.set_outputs(&y);
    }

    /// y is current; y_road and the metrics are computed when read.
    #[inline(always)]
    fn set_outputs(&mut self, y: &Output) {
        for (k, role) in OUTPUT_ROLES.iter().enumerate() {
            if let Role::Output(i) = role {
                self.published[k] = y[*i];
            }
        }
        self.y_valid = true;
        self.rest_valid = false;
    }

    /// [`Self::refresh_rest`] when read after something it depends on
    /// changed: out of line, off the read path.
    #[inline(never)]
    fn refresh_rest_when_read(&mut self) {
        self.refresh_rest();
    }

    /// y_road and the ride metrics (at the end of a step, and when read
    /// after something they depend on changed). Inlined into the step,
    /// where the integrals are still in registers.
    #[inline(always)]
    fn refresh_rest(&mut self) {
        let rms = self.metrics.rms_all();
        let road = self.road_output();
        for (k, role) in OUTPUT_ROLES.iter().enumerate() {
            if let Role::Rest(r) = role {
                self.published[k] = match r.metric() {
                    None => road,
                    Some(m) if *r == Rest::RmsTireLoad => rms[m] * self.load_scale,
                    Some(m) => rms[m],
                };
            }
        }
        self.rest_valid = true;
    }

    /// Something the outputs depend on changed.
    #[inline]
    fn invalidate(&mut self) {
        self.y_valid = false;
        self.rest_valid = false;
    }

    /// Road plus y_S, and its slope, at the current time.
    fn road_now(&self) -> (f64, f64) {
        let (ut, dut) = self.sim.total_input(&self.u, &self.du, self.t, self.t);
        (ut[inp::Y_S], dut[inp::Y_S])
    }

    /// The event indicators (guards of the mode) and their rates now.
    fn guards_and_rates(&self) -> ([f64; 3], [f64; 3]) {
        let x = self.model_state();
        let g = self.sim.guards(self.mode, &x, self.road_now());
        let xdot = self.sim.derivative(self.mode, &x, &self.u, &self.du, self.t, self.t);
        let road = self.sim.road().derivatives(self.t);
        let y_road = [road[0] + self.u[inp::Y_S], road[1] + self.du[inp::Y_S], road[2]];
        (g, self.sim.guard_rates(self.mode, &x, &xdot, y_road))
    }

    /// Rebuild the road after a road parameter changed; an invalid
    /// combination is remembered and refused at initialization.
    fn road_changed(&mut self) {
        match Road::new(self.road) {
            Ok(road) => {
                self.sim.set_road(road);
                self.road_error = None;
            }
            Err(e) => self.road_error = Some(e),
        }
        self.invalidate();
    }

    fn sample(&mut self) -> Sample {
        if !self.y_valid {
            self.refresh_outputs();
        }
        let p = &self.published;
        Sample {
            a_body: p[published_index(out::A_A)],
            travel: p[published_index(out::SUSPENSION_TRAVEL)],
            tire_force: p[published_index(out::TIRE_FORCE)],
        }
    }

    /// y_road: y_S plus the built-in profile (+ 0.0 without one, as the sum
    /// with the road gives); NaN and `road_pending` where the piece has
    /// sinusoids ([`Self::fill_road_output`] evaluates it when read).
    #[inline]
    fn road_output(&mut self) -> f64 {
        self.road_pending = false;
        if self.sim.road().is_none() {
            self.u[inp::Y_S] + 0.0
        } else if !self.sim.road().piece(self.t).sines.is_empty() {
            self.road_pending = true;
            f64::NAN
        } else {
            self.road_now().0
        }
    }

    /// The pending y_road, evaluated directly, if `vrs` reads it.
    #[inline(never)]
    fn fill_road_output(&mut self, vrs: &[u32]) {
        let vr = RealVar::y_road.vr();
        if vrs.contains(&vr) {
            let road = self.sim.road().eval(self.t).0;
            self.published[usize::from(OUTPUT_BY_VR[vr as usize])] = self.u[inp::Y_S] + road;
            self.road_pending = false;
        }
    }

    /// [`Model::get_reals`] of a list with other variables than outputs.
    #[inline(never)]
    fn get_reals_slowly(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), u32> {
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = self.get_real(*vr).ok_or(*vr)?;
        }
        Ok(())
    }

    /// The outputs as published, one table load each; false if any is stale or not an output.
    fn read_current(&self, vrs: &[u32], out: &mut [f64]) -> bool {
        if !(self.y_valid && self.rest_valid) || (self.road_pending && vrs.contains(&RealVar::y_road.vr())) {
            return false;
        }
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            match OUTPUT_BY_VR.get(*vr as usize).and_then(|i| self.published.get(usize::from(*i))) {
                Some(v) => *o = *v,
                None => return false,
            }
        }
        true
    }

    /// One checked parameter; the same value keeps the cached discretizations.
    fn set_parameter(&mut self, p: Param, value: f64) {
        let mut params = *self.sim.parameters();
        if params.get(p).to_bits() != value.to_bits() && params.set(p, value).is_ok() {
            self.set_parameters(&params);
        }
    }

    /// One checked road parameter.
    fn set_road_parameter(&mut self, r: RoadReal, value: f64) {
        if r.get(&self.road).to_bits() != value.to_bits() {
            *r.slot(&mut self.road) = value;
            self.road_changed();
        }
    }

    /// New parameters (already checked).
    fn set_parameters(&mut self, p: &Parameters) {
        self.sim.set_parameters(p);
        self.load_scale = static_load_scale(p.static_tire_load());
        self.invalidate();
    }
}

impl Model for QuarterCar {
    const GUID: &'static str = md::GUID;
    const LOG_CATEGORIES: &'static [&'static str] = md::LOG_CATEGORIES;
    const MODEL_EXCHANGE: bool = md::HAS_MODEL_EXCHANGE;
    const NUMBER_OF_STATES: usize = NX;
    const NUMBER_OF_EVENT_INDICATORS: usize = md::NUMBER_OF_EVENT_INDICATORS;
    type Snapshot = Snapshot;

    fn new() -> Self {
        let params = Parameters::default();
        let road = road_defaults();
        let start = |var: RealVar| var.start().unwrap_or(0.0);
        let (built, road_error) = match Road::new(road) {
            Ok(r) => (r, None),
            Err(e) => (Road::none(), Some(e)),
        };
        Self {
            sim: Simulator::new(&params, built),
            road,
            road_error,
            x: State::zeros(),
            mode: Mode::LINEAR,
            t: 0.0,
            u: Input::new(start(RealVar::y_S), start(RealVar::F_A), start(RealVar::y_B), start(RealVar::v_B)),
            du: Input::zeros(),
            published: [0.0; N_OUT],
            y_valid: false,
            rest_valid: false,
            road_pending: false,
            load_scale: static_load_scale(params.static_tire_load()),
            wk: WkFilter::new(),
            metrics: RideMetrics::default(),
            metrics_start: 0.0,
            rounding: CanonicalStep::default(),
        }
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            params: *self.sim.parameters(),
            road: self.road,
            x: self.x.into(),
            mode: self.mode,
            t: self.t,
            u: self.u.into(),
            du: self.du.into(),
            metrics: self.metrics.clone(),
            metrics_start: self.metrics_start,
            road_clock: self.sim.road_clock(),
        }
    }

    fn check_snapshot(s: &Snapshot, initialized: bool) -> Result<(), String> {
        let invalid = |e: String| format!("the FMU state is invalid: {e}");
        s.params.validate().map_err(|e| invalid(e.to_string()))?;
        s.road.check_values().map_err(invalid)?;
        // Before initialization ends the combination may still be incomplete
        // (it is refused at fmi2ExitInitializationMode, as when set).
        if initialized {
            Road::new(s.road).map_err(invalid)?;
        }
        let m = &s.metrics;
        let finite = s.x.iter().chain(&s.u).chain(&s.du).chain([&s.t, &s.metrics_start, &m.time, &m.a_w_last]);
        if !finite.chain(&m.integrals).chain(&m.wk_shifted.0).chain([&m.wk_shift_h]).all(|v| v.is_finite()) {
            return Err(invalid("non-finite state, input, time or ride metric".into()));
        }
        // The first sample is the outputs at initialization, which an extreme
        // input can overflow; a step never samples a non-finite value.
        let last = [m.last.a_body, m.last.travel, m.last.tire_force];
        if m.time > 0.0 && !last.iter().all(|v| v.is_finite()) {
            return Err(invalid(format!("non-finite ride metric sample {last:?} after {} s", m.time)));
        }
        if s.road_clock.is_some_and(|c| !c.is_valid()) {
            return Err(invalid("impossible road phasor clock".into()));
        }
        // The filter's shift must be a step size the filter can be discretized for.
        if m.wk_shift_h < 0.0 || m.filter_state(&WkFilter::new()).is_none() {
            return Err(invalid(format!("Wk filter shift for h = {} is impossible", m.wk_shift_h)));
        }
        // The RMS values divide by the elapsed time (a step this short is refused).
        if m.time < 0.0 || (m.time > 0.0 && !(1.0 / m.time).is_finite()) {
            return Err(invalid(format!("ride metrics over {} s are impossible", m.time)));
        }
        // A mode the parameters cannot reach would be stepped by the wrong model.
        if (!s.params.tire_lift_off && !s.mode.contact) || (s.params.travel_limit <= 0.0 && s.mode.stop != Stop::Free) {
            return Err(invalid(format!("contact mode {:?} is impossible with these parameters", s.mode)));
        }
        Ok(())
    }

    fn restore(&mut self, s: &Snapshot) {
        // Bitwise, like set_real: -0.0 and 0.0 are different values to restore.
        if !self.sim.parameters().bit_identical(&s.params) {
            self.set_parameters(&s.params);
        }
        if !self.road.bit_identical(&s.road) {
            self.road = s.road;
            self.road_changed();
        }
        self.x = State::from(s.x);
        self.mode = s.mode;
        self.t = s.t;
        self.u = Input::from(s.u);
        self.du = Input::from(s.du);
        self.metrics = s.metrics.clone();
        self.metrics_start = s.metrics_start;
        self.sim.set_road_clock(s.road_clock.as_ref(), s.mode);
        self.invalidate();
    }

    fn describe_vr(vr: u32) -> Option<(&'static str, &'static str)> {
        md::describe_vr(vr)
    }

    #[inline]
    fn get_real(&mut self, vr: u32) -> Option<f64> {
        Some(match role(RealVar::from_vr(vr)?) {
            Role::Parameter(p) => self.sim.parameters().get(p),
            Role::Road(r) => r.get(&self.road),
            Role::Input(i) => self.u[i],
            Role::Output(_) | Role::Rest(_) => {
                self.published();
                if self.road_pending {
                    self.fill_road_output(&[vr]);
                }
                self.published[usize::from(OUTPUT_BY_VR[vr as usize])]
            }
            Role::Derivative(i) => {
                self.sim.derivative(self.mode, &self.model_state(), &self.u, &self.du, self.t, self.t)[i]
            }
        })
    }

    #[inline]
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), u32> {
        // The outputs, once computed: one table load each (`read_current`).
        if vrs.is_empty() {
            return Ok(());
        }
        self.published();
        if self.road_pending {
            self.fill_road_output(vrs);
        }
        if self.read_current(vrs, out) { Ok(()) } else { self.get_reals_slowly(vrs, out) }
    }

    fn check_real(&self, vr: u32, value: f64, phase: Phase) -> Result<(), String> {
        // The checks carry no text; the reason is worded only for a refusal.
        match RealVar::from_vr(vr) {
            Some(var) => match refusal(var, value, phase) {
                None => Ok(()),
                Some(why) => Err(why.text(var, value)),
            },
            None => Err(no_variable::<Self>(vr, "Real")),
        }
    }

    fn set_real(&mut self, vr: u32, value: f64) {
        let Some(var) = RealVar::from_vr(vr) else { return };
        match role(var) {
            Role::Parameter(p) => self.set_parameter(p, value),
            Role::Road(r) => self.set_road_parameter(r, value),
            Role::Input(i) => {
                self.u[i] = value;
                self.invalidate();
            }
            Role::Output(_) | Role::Rest(_) | Role::Derivative(_) => {}
        }
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        match IntegerVar::from_vr(vr) {
            Some(IntegerVar::roadType) => Ok(self.road.kind as i32),
            Some(IntegerVar::roadClass) => Ok(self.road.class),
            Some(IntegerVar::roadSeed) => Ok(self.road.seed),
            None => Err(no_variable::<Self>(vr, "Integer")),
        }
    }

    fn check_integer(&self, vr: u32, value: i32, phase: Phase) -> Result<(), String> {
        let var = IntegerVar::from_vr(vr).ok_or_else(|| no_variable::<Self>(vr, "Integer"))?;
        phase.may_set(var.causality(), var.variability()).map_err(|why| format!("{} {why}", var.name()))?;
        let (lo, hi) = var.range();
        match var {
            IntegerVar::roadType if RoadType::from_code(value).is_none() => {
                Err(format!("roadType = {value} refused: must be 0 … 7"))
            }
            IntegerVar::roadClass if !(1..=8).contains(&value) => {
                Err(format!("roadClass = {value} refused: must be 1 (A) … 8 (H)"))
            }
            _ if !(lo..=hi).contains(&value) => Err(format!(
                "{} = {value} refused: outside [min, max] = [{lo}, {hi}] of modelDescription.xml",
                var.name()
            )),
            _ => Ok(()),
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32) {
        let before = self.road;
        match IntegerVar::from_vr(vr) {
            Some(IntegerVar::roadType) => self.road.kind = RoadType::from_code(value).unwrap_or(self.road.kind),
            Some(IntegerVar::roadClass) => self.road.class = value,
            Some(IntegerVar::roadSeed) => self.road.seed = value,
            None => return,
        }
        // Same value: keep the road and the discretizations (as set_real does).
        if !self.road.bit_identical(&before) {
            self.road_changed();
        }
    }

    fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        match BooleanVar::from_vr(vr) {
            Some(BooleanVar::contact) => Ok(self.mode.contact),
            Some(var) => Ok(FLAGS[var as usize].is_some_and(|f| self.sim.parameters().flag(f))),
            None => Err(no_variable::<Self>(vr, "Boolean")),
        }
    }

    fn check_boolean(&self, vr: u32, _value: bool, phase: Phase) -> Result<(), String> {
        let var = BooleanVar::from_vr(vr).ok_or_else(|| no_variable::<Self>(vr, "Boolean"))?;
        phase.may_set(var.causality(), var.variability()).map_err(|why| format!("{} {why}", var.name()))
    }

    fn set_boolean(&mut self, vr: u32, value: bool) {
        let Some(flag) = BooleanVar::from_vr(vr).and_then(|var| FLAGS[var as usize]) else { return };
        let mut params = *self.sim.parameters();
        if params.flag(flag) == value {
            return;
        }
        params.set_flag(flag, value);
        // A held body, or one no longer external, at rest at equilibrium
        // (an external one is read from its inputs).
        if params.body_fixed || flag == Flag::bodyExternal {
            self.x[st::Y_A] = 0.0;
            self.x[st::V_A] = 0.0;
        }
        self.set_parameters(&params);
    }

    fn check_input_derivative(&self, vr: u32, order: i32, value: f64) -> Result<(), String> {
        let var = real(vr)?;
        let Role::Input(_) = role(var) else {
            return Err(format!("{} is not a continuous input", var.name()));
        };
        if order != 1 {
            return Err(format!("{}: derivative order {order} refused: only order 1 (first-order hold)", var.name()));
        }
        if !value.is_finite() {
            return Err(format!("{}: derivative {value} refused: must be finite", var.name()));
        }
        Ok(())
    }

    fn set_input_derivative(&mut self, vr: u32, _order: i32, value: f64) {
        if let Some(Role::Input(i)) = RealVar::from_vr(vr).map(role) {
            self.du[i] = value;
            self.invalidate();
        }
    }

    fn get_output_derivative(&mut self, vr: u32, order: i32) -> Result<f64, String> {
        let var = real(vr)?;
        // The total input and its derivatives: external inputs are linear in
        // time, the built-in profile adds its own.
        let road = self.sim.road().derivatives(self.t);
        let mut u = [self.u, self.du, Input::zeros(), Input::zeros()];
        for (k, r) in road.iter().enumerate() {
            u[k][inp::Y_S] += r;
        }
        if role(var) == Role::Rest(Rest::YRoad) {
            return match order {
                1 => Ok(u[1][inp::Y_S]),
                2 => Ok(u[2][inp::Y_S]),
                _ => Err(format!("y_road: derivative order {order} refused: orders 1 and 2 are provided")),
            };
        }
        if let Role::Rest(m) = role(var)
            && let Some(k) = m.metric()
        {
            if !(1..=2).contains(&order) {
                return Err(format!("{}: derivative order {order} refused: orders 1 and 2 are provided", var.name()));
            }
            let rate = self.sim.model(self.mode).output_rate(&self.model_state(), &[u[0], u[1], u[2]]);
            let ds = match m {
                Rest::RmsBodyAcceleration => rate[out::A_A],
                Rest::Aw => self.metrics.weighted_rate(&self.wk),
                Rest::RmsTravel => rate[out::SUSPENSION_TRAVEL],
                Rest::RmsTireLoad | Rest::YRoad => rate[out::TIRE_FORCE],
            };
            let d = self.metrics.rms_derivatives(k, ds)[(order - 1) as usize];
            let load = self.sim.parameters().static_tire_load();
            return Ok(if m == Rest::RmsTireLoad { per_static_load(d, load) } else { d });
        }
        let Role::Output(i) = role(var) else {
            return Err(format!("{} is not a continuous output", var.name()));
        };
        let (ss, x) = (self.sim.model(self.mode), self.model_state());
        match order {
            1 => Ok(ss.output_rate(&x, &[u[0], u[1], u[2]])[i]),
            2 => Ok(ss.output_acceleration(&x, &u)[i]),
            _ => Err(format!("{}: derivative order {order} refused: orders 1 and 2 are provided", var.name())),
        }
    }

    fn partial_derivative(&mut self, unknown: u32, known: u32) -> Result<f64, String> {
        let ss = self.sim.model(self.mode);
        let known_var = real(known)?;
        enum Known {
            Input(usize),
            State(usize),
        }
        let external = self.sim.parameters().body_external;
        let known = match (role(known_var), state_index(known_var)) {
            // An external body's inputs act through the body states they set;
            // those states, set by the inputs, are no independent knowns.
            (Role::Input(inp::Y_B), _) if external => Known::State(st::Y_A),
            (Role::Input(inp::V_B), _) if external => Known::State(st::V_A),
            (Role::Input(j), _) => Known::Input(j),
            (_, Some(j)) => Known::State(j),
            _ => return Err(format!("{} is not a known (an input or a continuous state)", known_var.name())),
        };
        let unknown_var = real(unknown)?;
        let unknown_role = role(unknown_var);
        if external && matches!(state_index(known_var), Some(st::Y_A | st::V_A)) {
            return match unknown_role {
                Role::Output(_) | Role::Rest(_) | Role::Derivative(_) => Ok(0.0),
                _ => Err(format!("{} is not an unknown (an output or a state derivative)", unknown_var.name())),
            };
        }
        // Linear within the contact mode: the partials are the entries of A, B, C, D.
        Ok(match (unknown_role, known) {
            (Role::Output(i), Known::State(j)) => ss.c[(i, j)],
            (Role::Output(i), Known::Input(j)) => ss.d[(i, j)],
            (Role::Rest(Rest::YRoad), Known::Input(j)) => f64::from(j == inp::Y_S),
            (Role::Rest(Rest::YRoad), Known::State(_)) => 0.0,
            // Accumulated over the past: no instantaneous dependence.
            (Role::Rest(_), _) => 0.0,
            (Role::Derivative(i), Known::State(j)) => ss.a[(i, j)],
            (Role::Derivative(i), Known::Input(j)) => ss.b[(i, j)],
            _ => return Err(format!("{} is not an unknown (an output or a state derivative)", unknown_var.name())),
        })
    }

    fn set_time(&mut self, t: f64) {
        self.t = t;
        self.invalidate();
    }

    fn get_states(&self, out: &mut [f64]) {
        out.iter_mut().zip(self.x.iter()).for_each(|(o, x)| *o = *x);
    }

    fn check_states(&self, x: &[f64]) -> Result<(), String> {
        match x.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(i) => Err(format!("x[{i}] ({}) = {} must be finite", md::CONTINUOUS_STATES[i].0.name(), x[i])),
        }
    }

    fn set_states(&mut self, x: &[f64]) {
        // Kept as set; an external body's are read from its inputs (`model_state`).
        self.x.iter_mut().zip(x).for_each(|(s, v)| *s = *v);
        self.invalidate();
    }

    fn get_derivatives(&mut self, out: &mut [f64]) {
        let dx = self.sim.derivative(self.mode, &self.model_state(), &self.u, &self.du, self.t, self.t);
        out.iter_mut().zip(dx.iter()).for_each(|(o, d)| *o = *d);
    }

    fn get_nominals(&self, out: &mut [f64]) {
        out.iter_mut().zip(NOMINALS).for_each(|(o, n)| *o = n);
    }

    fn get_event_indicators(&mut self, out: &mut [f64]) {
        let g = self.sim.guards(self.mode, &self.model_state(), self.road_now());
        out.iter_mut().zip(g).for_each(|(o, v)| *o = v);
    }

    fn update_discrete_states(&mut self) -> Option<f64> {
        // An event means an indicator reached z ≤ 0. A solver often stops
        // exactly on the root (z = 0): then the rate decides whether the
        // guard is on its way out.
        let (g, rates) = self.guards_and_rates();
        let mut mode = self.mode;
        for slot in 0..g.len() {
            if g[slot] < 0.0 || (g[slot] == 0.0 && rates[slot] < 0.0) {
                mode = Simulator::switched(mode, slot);
            }
        }
        self.mode = mode;
        self.invalidate();
        self.sim.road().next_breakpoint(self.t, f64::INFINITY)
    }

    fn exit_initialization(&mut self, _log: &dyn Log) -> Result<(), String> {
        if let Some(e) = &self.road_error {
            return Err(format!("road parameters refused: {e}"));
        }
        self.mode = self.sim.initial_mode(&self.model_state(), self.road_now());
        self.invalidate();
        let first = self.sample();
        self.metrics = RideMetrics::start(first);
        self.metrics_start = self.t;
        self.rest_valid = false;
        Ok(())
    }

    fn completed_integrator_step(&mut self) -> Option<String> {
        let t0 = self.metrics_start + self.metrics.time;
        let h = self.t - t0;
        if h > 0.0 {
            let next = self.sample();
            // Non-finite (absurd states from the master): the metrics stay as they were.
            let _ = self.metrics.add(&self.wk, h, t0, next);
            self.rest_valid = false;
        }
        // A guard of the mode below zero and not on its way back is an event
        // the master missed (fmusim's Euler compares stale indicators).
        let (g, rates) = self.guards_and_rates();
        let slot = (0..g.len()).find(|&k| g[k] < 0.0 && rates[k] <= 0.0)?;
        Some(format!("event indicator {slot} = {} is negative in the current mode", g[slot]))
    }

    fn do_step_events(
        &mut self,
        t: f64,
        h: f64,
        log: &dyn Log,
        event: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Option<f64>, String> {
        // The steps without switches or breakpoints are do_step's own.
        let plain = self.sim.is_linear() || (self.mode == Mode::LINEAR && self.sim.affine_road(t, t + h).is_some());
        if plain {
            return self.do_step(t, h, log).map(|()| None);
        }
        self.step_piecewise_events(t, h, log, event)
    }

    fn do_step(&mut self, t: f64, h: f64, log: &dyn Log) -> Result<(), String> {
        let hc = self.rounding.of(h, t);
        if self.sim.is_linear() {
            return self.step_linear(t, h, hc, None, log);
        }
        match self.sim.affine_road(t, t + h) {
            Some(road) if self.mode == Mode::LINEAR => self.step_linear(t, h, hc, Some(road), log),
            _ => self.step_piecewise(t, h, hc, log),
        }
    }
}

impl QuarterCar {
    /// The inputs `u` after a step of h: they follow their ramp until the
    /// master sets them again. Per input, so a held one keeps its bits,
    /// -0.0 included (-0.0 + 0.0 · h would be +0.0).
    fn inputs_after(&self, u: Input, h: f64) -> Input {
        Input::from_fn(|j, _| if self.du[j] == 0.0 { u[j] } else { u[j] + self.du[j] * h })
    }

    /// Why a step is refused when its result would not be finite.
    fn not_finite(t: f64, h: f64) -> String {
        format!(
            "a step of {h} from t = {t} gives non-finite values (inputs or parameters far outside any physical range); nothing changed"
        )
    }

    /// The plain linear step (no nonlinearity; no road, or a road piece
    /// c0 + c1·t over the whole step): a mat-vec, the outputs and the
    /// metrics; y_road and the metric values are computed when read.
    /// Computed into locals: a refused step changes nothing. Inlined into
    /// do_step with what it calls: the step line is a few hundred
    /// instructions, and each call level costs its register saves.
    #[inline(always)]
    fn step_linear(&mut self, t: f64, h: f64, hc: f64, road: Option<(f64, f64)>, log: &dyn Log) -> Result<(), String> {
        let (x_now, u_now) = (by_lane(&self.x), by_lane(&self.u));
        // An external body starts the step where its inputs are.
        let x0 = self.body_followed(x_now, &u_now);
        let (disc, fresh) = self.sim.linear_solver().discretization_for(hc).map_err(|e| e.to_string())?;
        if fresh {
            log.log_with(Severity::Info, || format!("new step size h = {h}: discretization computed (one expm)"));
        }
        // The total input over the step: external inputs plus the road piece.
        let held = self.du == Input::zeros();
        let (mut u0, mut du0, mut ramp) = (u_now, self.du, !held);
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
        let x = State::from(flush_states(x.into(), self.metrics.last.a_body));
        let u = self.inputs_after(u_now, h);
        // The total input at t + h, where the outputs are read (at a road
        // breakpoint, the road after it, as everywhere).
        let (mut ut, mut dut, mut held) = (u, self.du, held);
        if road.is_some() {
            let (y, v) = self.sim.road().eval(t + h);
            ut[inp::Y_S] += y;
            dut[inp::Y_S] += v;
            held = dut == Input::zeros();
        }
        let y = self.sim.model(Mode::LINEAR).output_for(&x, &ut, &dut, held);
        // The outputs hold the states. One sum is finite only if every term
        // is (a sum of finite terms that overflows also refuses: such values
        // are far outside any physical range).
        let sum = y.sum() + ut.sum();
        self.finish_step(t, h, hc, sum.is_finite(), (x, None, u), &y)
    }

    /// The end of every step: the ride metrics take the sample at t + h,
    /// then the new state, mode (None: unchanged), inputs and outputs are taken. Refused,
    /// with nothing changed, if a value is not finite (`finite` for the
    /// caller's, the metrics check their own).
    #[inline(always)]
    fn finish_step(
        &mut self,
        t: f64,
        h: f64,
        hc: f64,
        finite: bool,
        (x, mode, u): (State, Option<Mode>, Input),
        y: &Output,
    ) -> Result<(), String> {
        if !(finite && self.metrics.add_step(&self.wk, h, hc, sample_of(y))) {
            return Err(Self::not_finite(t, h));
        }
        self.x = x;
        if let Some(mode) = mode {
            self.mode = mode;
        }
        self.u = u;
        // The body states followed the inputs' ramps: the same values up to rounding.
        if self.sim.parameters().body_external {
            follow_body(&mut self.x, &self.u);
        }
        self.t = t + h;
        self.set_outputs(y);
        self.refresh_rest();
        Ok(())
    }

    /// Road profile or contact nonlinearities: the piecewise-exact step.
    #[inline(never)]
    fn step_piecewise(&mut self, t: f64, h: f64, hc: f64, log: &dyn Log) -> Result<(), String> {
        let clock = self.sim.road_clock();
        let result = self.step_piecewise_taken(t, h, hc, log);
        self.unless_taken(&result, clock);
        result
    }

    /// A refused step leaves the road phasors where they were: the
    /// simulator may have advanced them over some of the step's sub-steps.
    fn unless_taken<T>(&mut self, result: &Result<T, String>, clock: Option<RoadClock>) {
        if result.is_err() {
            self.sim.set_road_clock(clock.as_ref(), self.mode);
        }
    }

    fn step_piecewise_taken(&mut self, t: f64, h: f64, hc: f64, log: &dyn Log) -> Result<(), String> {
        let (mut x, mut mode) = (self.model_state(), self.mode);
        let report = self.sim.step(&mut x, &mut mode, &self.u, &self.du, t, h).map_err(|e| e.to_string())?;
        if report.switches > 0 {
            log.log_with(Severity::Info, || format!("t = {t}: {} contact switch(es) in this step", report.switches));
        }
        let x = x.map(flush_subnormal);
        let u = self.inputs_after(self.u, h);
        let y = self.sim.output(mode, &x, &u, &self.du, t + h, t + h);
        let finite = y.iter().all(|v| v.is_finite()) && u.iter().all(|v| v.is_finite());
        self.finish_step(t, h, hc, finite, (x, Some(mode), u), &y)
    }
}

impl QuarterCar {
    /// The piecewise-exact step that ends at the first event `event`
    /// accepts (FMI 3.0 early return); otherwise the same step as
    /// `step_piecewise`, bit for bit.
    fn step_piecewise_events(
        &mut self,
        t: f64,
        h: f64,
        log: &dyn Log,
        event: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Option<f64>, String> {
        let clock = self.sim.road_clock();
        let result = self.step_piecewise_events_taken(t, h, log, event);
        self.unless_taken(&result, clock);
        result
    }

    fn step_piecewise_events_taken(
        &mut self,
        t: f64,
        h: f64,
        log: &dyn Log,
        event: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Option<f64>, String> {
        let (mut x, mut mode) = (self.model_state(), self.mode);
        let (report, stopped) =
            self.sim.step_events(&mut x, &mut mode, &self.u, &self.du, t, h, event).map_err(|e| e.to_string())?;
        if report.switches > 0 {
            log.log_with(Severity::Info, || format!("t = {t}: {} contact switch(es) in this step", report.switches));
        }
        let h = stopped.map_or(h, |te| te - t);
        let hc = self.rounding.of(h, t);
        let x = x.map(flush_subnormal);
        let u = self.inputs_after(self.u, h);
        let y = self.sim.output(mode, &x, &u, &self.du, t + h, t + h);
        let finite = y.iter().all(|v| v.is_finite()) && u.iter().all(|v| v.is_finite());
        self.finish_step(t, h, hc, finite, (x, Some(mode), u), &y)?;
        Ok(stopped)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::metrics::NEARLY_ZERO;

    #[test]
    fn every_real_variable_is_the_physics_quantity_of_its_name() {
        for var in RealVar::ALL {
            let name = match role(var) {
                Role::Parameter(p) => p.name().to_string(),
                Role::Road(r) => r.name().to_string(),
                Role::Input(i) => inp::NAMES[i].to_string(),
                Role::Output(i) => out::NAMES[i].to_string(),
                Role::Rest(r) => r.name().to_string(),
                Role::Derivative(i) => format!("der({})", st::NAMES[i]),
            };
            assert_eq!(name, var.name());
        }
    }

    /// The value of an initial unknown (Real, or the Boolean `contact` as 0/1).
    fn value_of(car: &mut QuarterCar, name: &str) -> u64 {
        match (RealVar::named(name), BooleanVar::named(name)) {
            (Some(var), _) => car.get_real(var.vr()).unwrap().to_bits(),
            (_, Some(var)) => u64::from(car.get_boolean(var.vr()).unwrap()),
            _ => panic!("{name} is no Real or Boolean variable"),
        }
    }

    /// A car in Initialization Mode with `known` changed from the base (None: refused).
    fn changed(base: &QuarterCar, known: &str) -> Option<QuarterCar> {
        let mut car = base.clone();
        let phase = Phase::Initialization;
        if let Some(var) = RealVar::named(known) {
            let v = car.get_real(var.vr()).unwrap();
            let new = if v == 0.0 { 0.013 } else { v * 1.1 };
            car.check_real(var.vr(), new, phase).ok()?;
            car.set_real(var.vr(), new);
        } else if let Some(var) = IntegerVar::named(known) {
            let v = car.get_integer(var.vr()).unwrap();
            let new = if v < var.range().1 { v + 1 } else { v - 1 };
            car.check_integer(var.vr(), new, phase).ok()?;
            car.set_integer(var.vr(), new);
        } else {
            let var = BooleanVar::named(known).unwrap();
            let v = car.get_boolean(var.vr()).unwrap();
            car.check_boolean(var.vr(), !v, phase).ok()?;
            car.set_boolean(var.vr(), !v);
        }
        Some(car)
    }

    #[test]
    fn initial_unknowns_depend_on_exactly_the_declared_knowns() {
        // In Initialization Mode, change one known at a time (every input
        // and parameter) from generic points inside the road feature, one
        // per road type, and note
        // which initial unknowns change: each change must be declared, and
        // each declared dependency must show in some point.
        let knowns: Vec<&str> = RealVar::ALL
            .iter()
            .filter(|var| matches!(var.causality(), Causality::Input | Causality::Parameter))
            .map(|var| var.name())
            .chain(IntegerVar::ALL.iter().map(|var| var.name()))
            .chain(BooleanVar::ALL.iter().filter(|var| var.causality() == Causality::Parameter).map(|var| var.name()))
            .collect();
        let mut observed: std::collections::BTreeSet<(&str, &str)> = Default::default();
        for (road_type, external) in (0..=7).flat_map(|r| [(r, false), (r, true)]) {
            let mut base = QuarterCar::new();
            base.set_boolean(BooleanVar::bodyExternal.vr(), external);
            base.set_real(RealVar::y_B.vr(), 0.007);
            base.set_real(RealVar::v_B.vr(), -0.05);
            base.set_real(RealVar::d_R.vr(), 30.0);
            base.set_real(RealVar::y_S.vr(), 0.004);
            base.set_real(RealVar::F_A.vr(), 120.0);
            base.set_real(RealVar::roadStart.vr(), -0.013);
            base.set_real(RealVar::roadLength.vr(), 0.5);
            base.set_input_derivative(RealVar::y_S.vr(), 1, 0.3);
            base.set_integer(IntegerVar::roadType.vr(), road_type);
            for known in &knowns {
                let Some(mut car) = changed(&base, known) else { continue };
                let mut before = base.clone();
                for (unknown, _) in md::INITIAL_DEPENDENCIES {
                    if value_of(&mut car, unknown) != value_of(&mut before, unknown) {
                        observed.insert((unknown, known));
                    }
                }
            }
        }
        let declared: std::collections::BTreeSet<(&str, &str)> =
            md::INITIAL_DEPENDENCIES.iter().flat_map(|(u, deps)| deps.iter().map(move |d| (*u, *d))).collect();
        let undeclared: Vec<_> = observed.difference(&declared).collect();
        assert!(undeclared.is_empty(), "initial unknowns changing with undeclared knowns: {undeclared:?}");
        let unseen: Vec<_> = declared.difference(&observed).collect();
        assert!(unseen.is_empty(), "declared initial dependencies with no effect: {unseen:?}");
    }

    #[test]
    fn the_role_table_is_indexed_by_discriminant() {
        for (i, var) in RealVar::ALL.iter().enumerate() {
            assert_eq!(*var as usize, i, "{}", var.name());
            assert_eq!(role(*var), role_of(*var));
        }
    }

    #[test]
    fn xml_states_are_in_physics_order() {
        let names: Vec<&str> = md::CONTINUOUS_STATES.iter().map(|(s, _)| s.name()).collect();
        assert_eq!(names, ["y_A", "v_A", "y_R", "v_R"]);
        for (i, (s, d)) in md::CONTINUOUS_STATES.iter().enumerate() {
            assert_eq!(state_index(*s), Some(i));
            assert_eq!(role(*d), Role::Derivative(i));
            assert_eq!(d.name(), format!("der({})", s.name()));
        }
    }

    #[test]
    fn a_serialized_state_continues_the_iso_road_bit_for_bit() {
        // ISO class E with lift-off, the state taken after switches and in
        // the middle of a chain of phasor products, through JSON into a fresh
        // car: the same bits from there on. Restored into a car stepping at
        // another h, the same motion.
        let log = crate::fmi::NoLog;
        let make = || {
            let mut car = QuarterCar::new();
            car.set_integer(IntegerVar::roadType.vr(), 7);
            car.set_integer(IntegerVar::roadClass.vr(), 5);
            car.set_boolean(BooleanVar::tireLiftOff.vr(), true);
            car.exit_initialization(&log).unwrap();
            car
        };
        let h = 1e-3;
        let mut a = make();
        let mut k = 0;
        while a.mode.contact || a.sim.road_clock().is_none_or(|c| c.steps < 3) {
            a.do_step(k as f64 * h, h, &log).unwrap();
            k += 1;
        }
        let json = serde_json::to_string(&a.snapshot()).unwrap();
        let state: Snapshot = serde_json::from_str(&json).unwrap();
        assert!(QuarterCar::check_snapshot(&state, true).is_ok());
        let (mut b, mut c) = (make(), make());
        b.restore(&state);
        c.restore(&state);
        let y_road = RealVar::y_road.vr();
        assert_eq!(a.get_real(y_road).unwrap().to_bits(), b.get_real(y_road).unwrap().to_bits());
        let mut lifted = 0;
        for j in 0..2000 {
            let t = (k + j) as f64 * h;
            a.do_step(t, h, &log).unwrap();
            b.do_step(t, h, &log).unwrap();
            assert_eq!(a.x.map(f64::to_bits), b.x.map(f64::to_bits), "step {j}");
            assert_eq!((a.mode, a.get_real(y_road).map(f64::to_bits)), (b.mode, b.get_real(y_road).map(f64::to_bits)));
            lifted += usize::from(!a.mode.contact);
            c.do_step(t, h / 2.0, &log).unwrap();
            c.do_step(t + h / 2.0, h / 2.0, &log).unwrap();
            assert!((a.x - c.x).amax() <= 1e-11, "step {j}: {} vs {}", a.x, c.x);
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
            let log = crate::fmi::NoLog;
            let mut car = QuarterCar::new();
            if let Some(d) = d_a {
                car.set_real(RealVar::d_A.vr(), d);
            }
            car.exit_initialization(&log).unwrap();
            let (ys, fa) = (RealVar::y_S.vr(), RealVar::F_A.vr());
            let h = 1e-3;
            let mut nearly_zero_from = None;
            for k in 0..steps {
                let t = f64::from(k) * h;
                match k {
                    0 => car.set_real(ys, 0.02),
                    100 => car.set_real(fa, 300.0),
                    200 => {
                        car.set_real(ys, 0.0);
                        car.set_real(fa, 0.0)
                    }
                    _ => {}
                }
                car.do_step(t, h, &log).unwrap();
                let states = car.x.iter().chain(&car.metrics.wk_shifted.0);
                if let Some(v) = states.clone().find(|v| v.is_subnormal()) {
                    panic!(
                        "d_A {d_a:?}, step {k}: subnormal state {v:e}: x = {}, v = {:?}",
                        car.x, car.metrics.wk_shifted
                    );
                }
                if nearly_zero_from.is_none() && car.metrics.last.a_body.abs() < NEARLY_ZERO {
                    nearly_zero_from = Some(k);
                }
            }
            // The run reaches the regime where the flush test runs.
            assert!(nearly_zero_from.is_some_and(|k| k < steps - 100_000), "d_A {d_a:?}: {nearly_zero_from:?}");
            assert!(car.x.iter().all(|v| v.abs() < 1e-250), "d_A {d_a:?}: x = {}", car.x);
        }
    }

    #[test]
    fn road_defaults_come_from_the_xml() {
        let r = road_defaults();
        assert_eq!(r.kind, RoadType::None);
        assert_eq!((r.height, r.length, r.v, r.class, r.w, r.seed), (0.05, 1.0, 20.0, 2, 2.0, 1));
    }
}
