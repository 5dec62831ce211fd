//! One FMU instance: the model plus everything the FMI 3.0 layer tracks
//! around it (state machine, time, experiment, logger, the importer's
//! Co-Simulation choices). All methods are safe Rust on slices;
//! [`super::api`] does the pointer handling.

use super::fmu_state::Saved;
use super::logger::Logger;
use super::start_values::{self, Named, StartValue};
use super::state::{Kind, State};
use super::types::{fmi3Boolean, fmi3InstanceEnvironment, fmi3IntermediateUpdateCallback, fmi3Status};
use super::{EVENT_INDICATOR_VR, Model, Phase, TIME_VR, no_variable};

/// What the importer chose at fmi3InstantiateCoSimulation.
#[derive(Clone, Copy, Debug)]
pub struct CoSimulationSetup {
    /// eventModeUsed: the importer enters Event Mode when the FMU asks.
    pub event_mode_used: bool,
    /// earlyReturnAllowed: fmi3DoStep may end before the requested time.
    pub early_return_allowed: bool,
    /// The intermediate-update callback, if any.
    pub intermediate_update: fmi3IntermediateUpdateCallback,
    /// Passed back to the callback.
    pub env: fmi3InstanceEnvironment,
}

impl Default for CoSimulationSetup {
    fn default() -> Self {
        Self {
            event_mode_used: false,
            early_return_allowed: false,
            intermediate_update: None,
            env: std::ptr::null_mut(),
        }
    }
}

/// The outcome of fmi3DoStep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    /// eventHandlingNeeded.
    pub event_handling_needed: bool,
    /// terminateSimulation.
    pub terminate: bool,
    /// earlyReturn.
    pub early_return: bool,
    /// lastSuccessfulTime.
    pub last_successful_time: f64,
}

/// The object behind an `fmi3Instance`.
pub struct Instance<M> {
    /// Unique in the process, never reused: the owner of this instance's FMU states.
    pub id: u64,
    /// The importer's logger.
    pub logger: Logger,
    /// Model Exchange or Co-Simulation.
    pub kind: Kind,
    /// State machine position.
    pub state: State,
    /// Whether initialization ended since instantiation or the last reset.
    pub initialized: bool,
    /// Current simulation time.
    pub time: f64,
    /// stopTime from fmi3EnterInitializationMode, if defined.
    pub stop_time: Option<f64>,
    /// resourcePath as passed at instantiation.
    pub resource_path: Option<String>,
    /// Co-Simulation: the importer's choices.
    pub cs: CoSimulationSetup,
    /// The model.
    pub model: M,
    /// Start values of the packaged modelDescription.xml, applied at
    /// instantiation and at every reset.
    starts: Vec<Named>,
}

impl<M: Model> Instance<M> {
    /// A fresh instance in state Instantiated.
    pub fn new(kind: Kind, logger: Logger, resource_path: Option<String>, cs: CoSimulationSetup) -> Self {
        Self {
            id: 0,
            logger,
            kind,
            state: State::Instantiated,
            initialized: false,
            time: 0.0,
            stop_time: None,
            resource_path,
            cs,
            model: M::new(),
            starts: Vec::new(),
        }
    }

    /// Read the packaged modelDescription.xml's start values and apply them
    /// (a problem is logged as a warning and the compiled defaults stay).
    pub fn load_start_values(&mut self) {
        match start_values::read(self.resource_path.as_deref(), M::GUID) {
            Ok(Some(starts)) => {
                self.starts = starts;
                self.apply_start_values();
            }
            Ok(None) => {}
            Err(e) => self.logger.log(fmi3Status::fmi3Warning, &format!("start values not read, defaults used: {e}")),
        }
    }

    fn apply_start_values(&mut self) {
        for s in &self.starts {
            let result = match s.value {
                StartValue::Float64(vr, v) => {
                    self.model.check_real(vr, v, Phase::Instantiated).map(|_| self.model.set_real(vr, v))
                }
                StartValue::Int32(vr, v) => {
                    self.model.check_integer(vr, v, Phase::Instantiated).map(|_| self.model.set_integer(vr, v))
                }
                StartValue::Boolean(vr, v) => {
                    self.model.check_boolean(vr, v, Phase::Instantiated).map(|_| self.model.set_boolean(vr, v))
                }
            };
            if let Err(e) = result {
                self.logger.log(fmi3Status::fmi3Warning, &format!("start value of '{}' not applied: {e}", s.name));
            }
        }
    }

    fn phase(&self) -> Phase {
        match self.state {
            State::Instantiated => Phase::Instantiated,
            State::InitializationMode => Phase::Initialization,
            State::ContinuousTimeMode => Phase::ContinuousTime,
            _ => Phase::Running,
        }
    }

    /// fmi3EnterInitializationMode: the experiment's times.
    pub fn enter_initialization(&mut self, start: f64, stop: Option<f64>) -> Result<(), String> {
        if !start.is_finite() {
            return Err(format!("startTime = {start} must be finite"));
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return Err(format!("stopTime = {stop} must be finite and >= startTime = {start}"));
            }
        }
        self.time = start;
        self.stop_time = stop;
        self.model.set_time(start);
        self.state = State::InitializationMode;
        Ok(())
    }

    /// fmi3ExitInitializationMode: Event Mode for ME and for CS with
    /// eventModeUsed, else Step Mode.
    pub fn exit_initialization(&mut self) -> Result<(), String> {
        self.model.exit_initialization(&self.logger)?;
        self.initialized = true;
        self.state = match self.kind {
            Kind::ModelExchange => State::EventMode,
            Kind::CoSimulation if self.cs.event_mode_used => State::EventMode,
            Kind::CoSimulation => State::StepMode,
        };
        self.logger.log_with(fmi3Status::fmi3OK, || format!("initialized at t = {}", self.time));
        Ok(())
    }

    /// fmi3Reset: back to the just-instantiated state with every default.
    /// Logging switches are kept: they belong to the importer, not the model.
    pub fn reset(&mut self) {
        self.model = M::new();
        self.apply_start_values();
        self.time = 0.0;
        self.stop_time = None;
        self.initialized = false;
        self.state = State::Instantiated;
        self.logger.log(fmi3Status::fmi3OK, "reset to start values");
    }

    /// What fmi3GetFMUState captures.
    pub fn save(&self) -> Saved<M::Snapshot> {
        Saved {
            kind: self.kind,
            state: self.state,
            initialized: self.initialized,
            time: self.time,
            stop_time: self.stop_time,
            model: self.model.snapshot(),
        }
    }

    /// fmi3SetFMUState: check everything, then restore (including the
    /// state-machine position, which is how an importer recovers from an error).
    pub fn restore(&mut self, saved: &Saved<M::Snapshot>) -> Result<(), String> {
        if saved.kind != self.kind {
            return Err(format!("the FMU state is from a {} instance; this one is {}", saved.kind, self.kind));
        }
        saved.check()?;
        M::check_snapshot(&saved.model, saved.initialized)?;
        self.model.restore(&saved.model);
        self.state = saved.state;
        self.initialized = saved.initialized;
        self.time = saved.time;
        self.stop_time = saved.stop_time;
        Ok(())
    }

    /// The value of a variable the layer owns: the independent variable and
    /// the event indicators.
    fn layer_float64(&mut self, vr: u32) -> Option<f64> {
        if vr == TIME_VR {
            return Some(self.time);
        }
        let k = vr.checked_sub(EVENT_INDICATOR_VR)? as usize;
        if k >= M::NUMBER_OF_EVENT_INDICATORS {
            return None;
        }
        let mut z = vec![0.0; M::NUMBER_OF_EVENT_INDICATORS];
        self.model.get_event_indicators(&mut z);
        Some(z[k])
    }

    /// fmi3GetFloat64: the model's batch, or value by value when the list
    /// holds a variable of the layer.
    pub fn get_float64(&mut self, vr: &[u32], out: &mut [f64]) -> Result<(), String> {
        if self.model.get_reals(vr, out).is_ok() {
            return Ok(());
        }
        for (v, o) in vr.iter().zip(out.iter_mut()) {
            *o = match self.layer_float64(*v) {
                Some(x) => x,
                None => self.model.get_real(*v).ok_or_else(|| no_variable::<M>(*v, "Float64"))?,
            };
        }
        Ok(())
    }

    /// Why a variable of the layer cannot be set, if `vr` is one.
    fn layer_refuses(vr: u32) -> Option<String> {
        let k = vr.checked_sub(EVENT_INDICATOR_VR).map(|k| k as usize);
        if vr == TIME_VR {
            Some("time is the independent variable and cannot be set".into())
        } else if k.is_some_and(|k| k < M::NUMBER_OF_EVENT_INDICATORS) {
            Some(format!("value reference {vr} is an event indicator and cannot be set"))
        } else {
            None
        }
    }

    /// Check every value, then apply them all: a refused batch changes nothing.
    fn check_then_apply<T: Copy>(
        &mut self,
        vr: &[u32],
        values: &[T],
        check: impl Fn(&M, u32, T, Phase) -> Result<(), String>,
        apply: impl Fn(&mut M, u32, T),
    ) -> Result<(), String> {
        let phase = self.phase();
        for (v, x) in vr.iter().zip(values) {
            if let Some(why) = Self::layer_refuses(*v) {
                return Err(why);
            }
            check(&self.model, *v, *x, phase)?;
        }
        for (v, x) in vr.iter().zip(values) {
            apply(&mut self.model, *v, *x);
        }
        Ok(())
    }

    /// fmi3SetFloat64: all values are checked before any is applied.
    pub fn set_float64(&mut self, vr: &[u32], values: &[f64]) -> Result<(), String> {
        self.check_then_apply(vr, values, M::check_real, M::set_real)
    }

    /// fmi3GetInt32.
    pub fn get_int32(&mut self, vr: &[u32], out: &mut [i32]) -> Result<(), String> {
        for (v, o) in vr.iter().zip(out.iter_mut()) {
            *o = self.model.get_integer(*v).map_err(|_| no_variable::<M>(*v, "Int32"))?;
        }
        Ok(())
    }

    /// fmi3SetInt32.
    pub fn set_int32(&mut self, vr: &[u32], values: &[i32]) -> Result<(), String> {
        self.check_then_apply(vr, values, M::check_integer, M::set_integer)
    }

    /// fmi3GetBoolean.
    pub fn get_boolean(&mut self, vr: &[u32], out: &mut [fmi3Boolean]) -> Result<(), String> {
        for (v, o) in vr.iter().zip(out.iter_mut()) {
            *o = super::types::boolean(self.model.get_boolean(*v)?);
        }
        Ok(())
    }

    /// fmi3SetBoolean.
    pub fn set_boolean(&mut self, vr: &[u32], values: &[bool]) -> Result<(), String> {
        self.check_then_apply(vr, values, M::check_boolean, M::set_boolean)
    }

    /// fmi3SetString.
    pub fn set_string(&mut self, vr: &[u32], values: &[&str]) -> Result<(), String> {
        self.check_then_apply(vr, values, M::check_string, M::set_string)
    }

    /// fmi3GetOutputDerivatives.
    pub fn get_output_derivatives(&mut self, vr: &[u32], order: &[i32], out: &mut [f64]) -> Result<(), String> {
        for ((v, o), y) in vr.iter().zip(order).zip(out.iter_mut()) {
            *y = self.model.get_output_derivative(*v, *o)?;
        }
        Ok(())
    }

    /// fmi3GetDirectionalDerivative: sensitivity = J · seed, J the exact
    /// partial derivatives of the unknowns with respect to the knowns.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Result<(), String> {
        Self::check_float64(unknowns)?;
        Self::check_float64(knowns)?;
        let mut out = vec![0.0; unknowns.len()];
        for (u, o) in unknowns.iter().zip(out.iter_mut()) {
            let mut sum = 0.0;
            for (k, s) in knowns.iter().zip(seed) {
                sum += self.model.partial_derivative(*u, *k)? * s;
            }
            *o = sum;
        }
        sensitivity.copy_from_slice(&out);
        Ok(())
    }

    /// Every value reference of a derivative call names a Float64 variable,
    /// also when the other list is empty and nothing is computed.
    fn check_float64(vrs: &[u32]) -> Result<(), String> {
        match vrs.iter().find(|vr| !matches!(M::describe_vr(**vr), Some((_, "Real")))) {
            Some(vr) => Err(no_variable::<M>(*vr, "Float64")),
            None => Ok(()),
        }
    }

    /// fmi3GetAdjointDerivative: sensitivity = Jᵀ · seed (the seed has one
    /// entry per unknown, the sensitivity one per known).
    pub fn adjoint_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Result<(), String> {
        Self::check_float64(unknowns)?;
        Self::check_float64(knowns)?;
        let mut out = vec![0.0; knowns.len()];
        for (k, o) in knowns.iter().zip(out.iter_mut()) {
            let mut sum = 0.0;
            for (u, s) in unknowns.iter().zip(seed) {
                sum += self.model.partial_derivative(*u, *k)? * s;
            }
            *o = sum;
        }
        sensitivity.copy_from_slice(&out);
        Ok(())
    }

    /// ME fmi3SetTime.
    pub fn set_time(&mut self, t: f64) -> Result<(), String> {
        if !t.is_finite() {
            return Err(format!("time = {t} must be finite"));
        }
        self.time = t;
        self.model.set_time(t);
        Ok(())
    }

    /// ME: `n` must be the number of states.
    pub fn check_state_count(&self, n: usize, what: &str) -> Result<(), String> {
        if n == M::NUMBER_OF_STATES {
            Ok(())
        } else {
            Err(format!("{what}: nContinuousStates = {n}, but the model has {} continuous states", M::NUMBER_OF_STATES))
        }
    }

    /// fmi3DoStep: `t` must be the instance's time and `h` finite and > 0.
    ///
    /// Without early return and intermediate update the model takes the
    /// step as under FMI 2.0. Otherwise it steps event by event: at each
    /// located event the importer's callback is told, and with early return
    /// allowed the step ends there when the importer uses Event Mode or asks
    /// for it. A step that would pass a defined stopTime ends at stopTime
    /// with terminateSimulation.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(format!("communicationStepSize = {h} must be finite and > 0"));
        }
        // The instance adopts the importer's t every step, so only rounding of
        // one addition can separate the two clocks.
        let on_time = (t - self.time).abs() <= 1e-12 * self.time.abs().max(1.0);
        if !on_time {
            return Err(format!("currentCommunicationPoint = {t} is not the instance's time {}", self.time));
        }
        // The time after the step must be a time the instance can go on from.
        if !(t + h).is_finite() {
            return Err(format!(
                "currentCommunicationPoint + communicationStepSize = {t} + {h} overflows: the step must end at a finite time"
            ));
        }
        // fmpy treats points within 1e-9 relative of stopTime as stopTime.
        let past_stop = self.stop_time.filter(|stop| t + h > stop + 1e-9 * stop.abs().max(1.0));
        let h = match past_stop {
            Some(stop) if stop - t > 0.0 => stop - t,
            Some(stop) => {
                self.time = stop;
                return Ok(StepOutcome {
                    event_handling_needed: false,
                    terminate: true,
                    early_return: false,
                    last_successful_time: stop,
                });
            }
            None => h,
        };
        let cs = self.cs;
        let stopped = if cs.early_return_allowed || cs.intermediate_update.is_some() {
            let Self { model, logger, state, .. } = self;
            let mut at_event = |te: f64| -> bool {
                let mut requested = false;
                if let Some(cb) = cs.intermediate_update {
                    let (mut req, mut req_time) = (0u8, te);
                    *state = State::IntermediateUpdateMode;
                    // SAFETY: the importer's callback with its own environment;
                    // both out-pointers are valid locals.
                    unsafe {
                        cb(cs.env, te, 0, 0, 1, super::types::boolean(cs.early_return_allowed), &mut req, &mut req_time)
                    };
                    *state = State::StepMode;
                    requested = req != 0;
                }
                cs.early_return_allowed && (cs.event_mode_used || requested)
            };
            model.do_step_events(t, h, logger, &mut at_event)?
        } else {
            self.model.do_step(t, h, &self.logger)?;
            None
        };
        self.time = match (stopped, past_stop) {
            (Some(te), _) => te,
            (None, Some(stop)) => stop,
            (None, None) => t + h,
        };
        if let Some(te) = stopped {
            self.logger.log_with(fmi3Status::fmi3OK, || format!("fmi3DoStep: event at t = {te}: early return"));
        }
        Ok(StepOutcome {
            event_handling_needed: stopped.is_some() && cs.event_mode_used,
            terminate: stopped.is_none() && past_stop.is_some(),
            early_return: stopped.is_some(),
            last_successful_time: self.time,
        })
    }
}
