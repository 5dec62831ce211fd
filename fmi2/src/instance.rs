//! One FMU instance: the model plus everything the FMI layer tracks around
//! it (state machine, time, experiment setup, logger). All methods are safe
//! Rust on slices; [`super::api`] does the pointer handling.

use super::fmu_state::Saved;
use super::logger::Logger;
use super::start_values::{self, Named, StartValue};
use super::state::{Kind, State};
use super::types::fmi2Status;
use super::{Model, Phase};

/// The object behind an `fmi2Component`.
pub struct Instance<M> {
    /// Unique in the process, never reused: the owner of this instance's FMU states.
    pub id: u64,
    /// The master's logger.
    pub logger: Logger,
    /// Model Exchange or Co-Simulation.
    pub kind: Kind,
    /// State machine position.
    pub state: State,
    /// Current simulation time.
    pub time: f64,
    /// stopTime from fmi2SetupExperiment, if defined.
    pub stop_time: Option<f64>,
    /// fmuResourceLocation as passed to fmi2Instantiate.
    pub resource_location: Option<String>,
    /// The model.
    pub model: M,
    /// Start values of the packaged modelDescription.xml, applied at
    /// instantiation and at every reset.
    starts: Vec<Named>,
}

impl<M: Model> Instance<M> {
    /// A fresh instance in state Instantiated.
    pub fn new(kind: Kind, logger: Logger, resource_location: Option<String>) -> Self {
        Self {
            id: 0,
            logger,
            kind,
            state: State::Instantiated,
            time: 0.0,
            stop_time: None,
            resource_location,
            model: M::new(),
            starts: Vec::new(),
        }
    }

    /// Read the packaged modelDescription.xml's start values and apply them
    /// (a problem is logged as a warning and the compiled defaults stay).
    pub fn load_start_values(&mut self) {
        match start_values::read(self.resource_location.as_deref(), M::GUID) {
            Ok(Some(starts)) => {
                self.starts = starts;
                self.apply_start_values();
            }
            Ok(None) => {}
            Err(e) => self.logger.log(fmi2Status::fmi2Warning, &format!("start values not read, defaults used: {e}")),
        }
    }

    fn apply_start_values(&mut self) {
        for s in &self.starts {
            let result = match s.value {
                StartValue::Real(vr, v) => {
                    self.model.check_real(vr, v, Phase::Instantiated).map(|_| self.model.set_real(vr, v))
                }
                StartValue::Integer(vr, v) => {
                    self.model.check_integer(vr, v, Phase::Instantiated).map(|_| self.model.set_integer(vr, v))
                }
                StartValue::Boolean(vr, v) => {
                    self.model.check_boolean(vr, v, Phase::Instantiated).map(|_| self.model.set_boolean(vr, v))
                }
            };
            if let Err(e) = result {
                self.logger.log(fmi2Status::fmi2Warning, &format!("start value of '{}' not applied: {e}", s.name));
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

    /// fmi2SetupExperiment.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), String> {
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
        Ok(())
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization(&mut self) -> Result<(), String> {
        self.state = State::InitializationMode;
        Ok(())
    }

    /// fmi2ExitInitializationMode.
    pub fn exit_initialization(&mut self) -> Result<(), String> {
        self.model.exit_initialization(&self.logger)?;
        self.state = match self.kind {
            Kind::ModelExchange => State::EventMode,
            Kind::CoSimulation => State::StepComplete,
        };
        self.logger.log_with(fmi2Status::fmi2OK, || format!("initialized at t = {}", self.time));
        Ok(())
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Result<(), String> {
        self.state = State::Terminated;
        Ok(())
    }

    /// fmi2Reset: back to the just-instantiated state with every default.
    /// Logging switches are kept: they belong to the master, not the model.
    pub fn reset(&mut self) -> Result<(), String> {
        self.model = M::new();
        self.apply_start_values();
        self.time = 0.0;
        self.stop_time = None;
        self.state = State::Instantiated;
        self.logger.log(fmi2Status::fmi2OK, "reset to start values");
        Ok(())
    }

    /// What fmi2GetFMUstate captures.
    pub fn save(&self) -> Saved<M::Snapshot> {
        Saved {
            kind: self.kind,
            state: self.state,
            time: self.time,
            stop_time: self.stop_time,
            model: self.model.snapshot(),
        }
    }

    /// fmi2SetFMUstate: check everything, then restore (including the
    /// state-machine position, which is how a master recovers from an error).
    pub fn restore(&mut self, saved: &Saved<M::Snapshot>) -> Result<(), String> {
        if saved.kind != self.kind {
            return Err(format!("the FMU state is from a {} instance; this one is {}", saved.kind, self.kind));
        }
        saved.check()?;
        M::check_snapshot(&saved.model, !saved.state.may_be_uninitialized())?;
        self.model.restore(&saved.model);
        self.state = saved.state;
        self.time = saved.time;
        self.stop_time = saved.stop_time;
        Ok(())
    }

    /// fmi2GetReal.
    pub fn get_real(&mut self, vr: &[u32], out: &mut [f64]) -> Result<(), String> {
        self.model.get_reals(vr, out).map_err(|v| super::no_variable::<M>(v, "Real"))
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
            check(&self.model, *v, *x, phase)?;
        }
        for (v, x) in vr.iter().zip(values) {
            apply(&mut self.model, *v, *x);
        }
        Ok(())
    }

    /// fmi2SetReal: all values are checked before any is applied.
    pub fn set_real(&mut self, vr: &[u32], values: &[f64]) -> Result<(), String> {
        self.check_then_apply(vr, values, M::check_real, M::set_real)
    }

    /// fmi2GetInteger.
    pub fn get_integer(&mut self, vr: &[u32], out: &mut [i32]) -> Result<(), String> {
        for (v, o) in vr.iter().zip(out.iter_mut()) {
            *o = self.model.get_integer(*v)?;
        }
        Ok(())
    }

    /// fmi2SetInteger.
    pub fn set_integer(&mut self, vr: &[u32], values: &[i32]) -> Result<(), String> {
        self.check_then_apply(vr, values, M::check_integer, M::set_integer)
    }

    /// fmi2SetBoolean.
    pub fn set_boolean(&mut self, vr: &[u32], values: &[bool]) -> Result<(), String> {
        self.check_then_apply(vr, values, M::check_boolean, M::set_boolean)
    }

    /// fmi2SetString.
    pub fn set_string(&mut self, vr: &[u32], values: &[&str]) -> Result<(), String> {
        self.check_then_apply(vr, values, M::check_string, M::set_string)
    }

    /// fmi2SetRealInputDerivatives: all entries are checked before any is applied.
    pub fn set_input_derivatives(&mut self, vr: &[u32], order: &[i32], values: &[f64]) -> Result<(), String> {
        for ((v, o), x) in vr.iter().zip(order).zip(values) {
            self.model.check_input_derivative(*v, *o, *x)?;
        }
        for ((v, o), x) in vr.iter().zip(order).zip(values) {
            self.model.set_input_derivative(*v, *o, *x);
        }
        Ok(())
    }

    /// fmi2GetRealOutputDerivatives.
    pub fn get_output_derivatives(&mut self, vr: &[u32], order: &[i32], out: &mut [f64]) -> Result<(), String> {
        for ((v, o), y) in vr.iter().zip(order).zip(out.iter_mut()) {
            *y = self.model.get_output_derivative(*v, *o)?;
        }
        Ok(())
    }

    /// fmi2GetDirectionalDerivative: dv_unknown = J · dv_known with the
    /// model's partial derivatives.
    pub fn directional_derivative(
        &mut self,
        unknown: &[u32],
        known: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), String> {
        Self::check_real(unknown)?;
        Self::check_real(known)?;
        for (u, out) in unknown.iter().zip(dv_unknown.iter_mut()) {
            let mut sum = 0.0;
            for (k, dv) in known.iter().zip(dv_known) {
                sum += self.model.partial_derivative(*u, *k)? * dv;
            }
            *out = sum;
        }
        Ok(())
    }

    /// Every value reference of a directional derivative names a Real
    /// variable, also when the other list is empty and nothing is computed.
    fn check_real(vrs: &[u32]) -> Result<(), String> {
        match vrs.iter().find(|vr| !matches!(M::describe_vr(**vr), Some((_, "Real")))) {
            Some(vr) => Err(super::no_variable::<M>(*vr, "Real")),
            None => Ok(()),
        }
    }

    /// ME fmi2SetTime.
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
            Err(format!("{what}: nx = {n}, but the model has {} continuous states", M::NUMBER_OF_STATES))
        }
    }

    /// fmi2DoStep: `t` must be the instance's time and `h` finite and > 0.
    /// A step that would pass a defined stopTime is carried out up to
    /// stopTime and returns fmi2Discard: fmi2LastSuccessfulTime is then
    /// stopTime and fmi2Terminated is true, so the master ends cleanly there.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<fmi2Status, String> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(format!("communicationStepSize = {h} must be finite and > 0"));
        }
        // The instance adopts the master's t every step, so only rounding of
        // one addition can separate the two clocks: 1e-12 relative is ample.
        // A NaN or infinite t fails the comparison too.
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
        if let Some(stop) = self.stop_time.filter(|stop| t + h > stop + 1e-9 * stop.abs().max(1.0)) {
            return self.step_to_stop(t, h, stop);
        }
        self.model.do_step(t, h, &self.logger)?;
        self.time = t + h;
        Ok(fmi2Status::fmi2OK)
    }

    /// The step that would pass stopTime: taken up to stopTime (if that is
    /// ahead), then fmi2Discard.
    fn step_to_stop(&mut self, t: f64, h: f64, stop: f64) -> Result<fmi2Status, String> {
        if stop - t > 0.0 {
            self.model.do_step(t, stop - t, &self.logger)?;
        }
        self.time = stop;
        self.state = State::StepFailed;
        self.logger.log_with(fmi2Status::fmi2Discard, || {
            format!("fmi2DoStep: a step of {h} from t = {t} would pass stopTime = {stop}; stepped to stopTime")
        });
        Ok(fmi2Status::fmi2Discard)
    }

    /// fmi2Terminated: the FMU asks to end only after stopping at stopTime.
    pub fn wants_to_terminate(&self) -> bool {
        self.state == State::StepFailed
    }
}
