//! One FMU instance: the model plus everything the FMI layer tracks around
//! it (state machine, time, experiment, logger, the master's Co-Simulation
//! choices). All methods are safe Rust on slices; [`crate::api`] does the
//! pointer handling.

use crate::fmu_state::Saved;
use crate::logger::Logger;
use crate::start_values::{self, Named, StartValue};
use crate::{Kind, Model, Phase, State, Status, Version, no_variable};
use std::path::PathBuf;

/// Co-Simulation with events: what the master chose at instantiation.
#[derive(Default)]
pub struct Events {
    /// The master enters event mode when the FMU asks.
    pub event_mode_used: bool,
    /// A step may end early, at an event inside it.
    pub early_return_allowed: bool,
    /// The master's intermediate-update callback, called at each event
    /// located inside a step with its time and whether the step may return
    /// early there; true if the master asks it to.
    pub intermediate_update: Option<Box<dyn FnMut(f64, bool) -> bool>>,
}

/// How a step ended (the instance's time is where).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stepped {
    /// The step returned early at this event time.
    pub early_return: Option<f64>,
    /// The step was cut at stopTime.
    pub at_stop: bool,
}

/// The object behind an instance pointer.
pub struct Instance<M> {
    /// Unique in the process, never reused: the owner of this instance's FMU states.
    pub id: u64,
    /// The master's logger.
    pub logger: Logger,
    /// Model Exchange or Co-Simulation.
    pub kind: Kind,
    /// State machine position.
    pub state: State,
    /// Whether initialization ended since instantiation or the last reset.
    pub initialized: bool,
    /// Current simulation time.
    pub time: f64,
    /// stopTime of the experiment, if defined.
    pub stop_time: Option<f64>,
    /// The resources directory, where the packaged start values are looked for.
    pub resources: Option<PathBuf>,
    /// Co-Simulation with events.
    pub events: Events,
    /// The model.
    pub model: M,
    /// Start values of the packaged modelDescription.xml, applied at
    /// instantiation and at every reset.
    starts: Vec<Named>,
}

impl<M: Model> Instance<M> {
    /// A fresh instance in state Instantiated.
    pub fn new(kind: Kind, logger: Logger, resources: Option<PathBuf>, events: Events) -> Self {
        Self {
            id: 0,
            logger,
            kind,
            state: State::Instantiated,
            initialized: false,
            time: 0.0,
            stop_time: None,
            resources,
            events,
            model: M::new(),
            starts: Vec::new(),
        }
    }

    /// Read the packaged modelDescription.xml's start values and apply them
    /// (a problem is logged as a warning and the compiled defaults stay).
    pub fn load_start_values<V: Version>(&mut self) {
        match start_values::read(self.resources.as_deref(), M::GUID, V::TOKEN.0) {
            Ok(Some(starts)) => {
                self.starts = starts;
                self.apply_start_values();
            }
            Ok(None) => {}
            Err(e) => self.logger.log(Status::Warning, &format!("start values not read, defaults used: {e}")),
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
                self.logger.log(Status::Warning, &format!("start value of '{}' not applied: {e}", s.name));
            }
        }
    }

    /// What may be set now.
    pub fn phase(&self) -> Phase {
        match self.state {
            State::Instantiated => Phase::Instantiated,
            State::InitializationMode => Phase::Initialization,
            State::ContinuousTimeMode => Phase::ContinuousTime,
            _ => Phase::Running,
        }
    }

    /// The experiment's start and stop times.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), String> {
        if !start.is_finite() {
            return Err(format!("startTime = {start} must be finite"));
        }
        if let Some(stop) = stop
            && !(stop.is_finite() && stop >= start)
        {
            return Err(format!("stopTime = {stop} must be finite and >= startTime = {start}"));
        }
        self.time = start;
        self.stop_time = stop;
        self.model.set_time(start);
        Ok(())
    }

    /// ExitInitializationMode: event mode for ME and for CS with event
    /// mode, else the version's step state.
    pub fn exit_initialization<V: Version>(&mut self) -> Result<(), String> {
        self.model.exit_initialization(&self.logger)?;
        self.initialized = true;
        self.state = match self.kind {
            Kind::ModelExchange => State::EventMode,
            Kind::CoSimulation if self.events.event_mode_used => State::EventMode,
            Kind::CoSimulation => V::STATES.0,
        };
        self.logger.log_with(Status::Ok, || format!("initialized at t = {}", self.time));
        Ok(())
    }

    /// Reset: back to the just-instantiated state with every default.
    /// Logging switches are kept: they belong to the master, not the model.
    pub fn reset(&mut self) {
        self.model = M::new();
        self.apply_start_values();
        self.time = 0.0;
        self.stop_time = None;
        self.initialized = false;
        self.state = State::Instantiated;
        self.logger.log(Status::Ok, "reset to start values");
    }

    /// What GetFMUState captures.
    pub fn save<V: Version>(&self) -> Saved<M::Snapshot> {
        Saved {
            kind: self.kind,
            state: self.state,
            initialized: V::SAVES_INITIALIZED.then_some(self.initialized),
            time: self.time,
            stop_time: self.stop_time,
            model: self.model.snapshot(),
        }
    }

    /// SetFMUState: check everything, then restore (including the
    /// state-machine position, which is how a master recovers from an error).
    pub fn restore<V: Version>(&mut self, saved: &Saved<M::Snapshot>) -> Result<(), String> {
        if saved.kind != self.kind {
            return Err(format!("the FMU state is from a {} instance; this one is {}", saved.kind, self.kind));
        }
        saved.check::<V>()?;
        M::check_snapshot(&saved.model, saved.initialized())?;
        self.model.restore(&saved.model);
        self.state = saved.state;
        self.initialized = saved.initialized();
        self.time = saved.time;
        self.stop_time = saved.stop_time;
        Ok(())
    }

    /// Check every value, then apply them all: a refused batch changes nothing.
    pub fn check_then_apply<V: Version, T: Copy>(
        &mut self,
        vr: &[u32],
        values: &[T],
        check: impl Fn(&M, u32, T, Phase) -> Result<(), String>,
        apply: impl Fn(&mut M, u32, T),
    ) -> Result<(), String> {
        let phase = self.phase();
        for (v, x) in vr.iter().zip(values) {
            if let Some(why) = V::refuse_set::<M>(*v) {
                return Err(why);
            }
            check(&self.model, *v, *x, phase)?;
        }
        for (v, x) in vr.iter().zip(values) {
            apply(&mut self.model, *v, *x);
        }
        Ok(())
    }

    /// GetReal: the model's batch, or value by value when the list holds a
    /// variable of the version's own.
    pub fn get_real<V: Version>(&mut self, vr: &[u32], out: &mut [f64]) -> Result<(), String> {
        if self.model.get_reals(vr, out).is_ok() {
            return Ok(());
        }
        for (v, o) in vr.iter().zip(out.iter_mut()) {
            *o = match V::own_real(self, *v) {
                Some(x) => x,
                None => self.model.get_real(*v).ok_or_else(|| no_variable::<M>(*v, V::TYPES.0))?,
            };
        }
        Ok(())
    }

    /// Every value reference of a derivative call names a Real variable,
    /// also when the other list is empty and nothing is computed.
    pub fn check_real<V: Version>(vrs: &[u32]) -> Result<(), String> {
        match vrs.iter().find(|vr| !matches!(M::describe_vr(**vr), Some((_, "Real")))) {
            Some(vr) => Err(no_variable::<M>(*vr, V::TYPES.0)),
            None => Ok(()),
        }
    }

    /// ME SetTime.
    pub fn set_time(&mut self, t: f64) -> Result<(), String> {
        if !t.is_finite() {
            return Err(format!("time = {t} must be finite"));
        }
        self.time = t;
        self.model.set_time(t);
        Ok(())
    }

    /// DoStep: `t` must be the instance's time and `h` finite and > 0.
    ///
    /// Without early return and intermediate update the model takes the
    /// step in one; otherwise it steps event by event: at each located event
    /// the master's callback is told, and with early return allowed the step
    /// ends there when the master uses event mode or asks for it. A step
    /// that would pass a defined stopTime ends at stopTime.
    pub fn step(&mut self, func: &str, t: f64, h: f64) -> Result<Stepped, String> {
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
        let past_stop = self.stop_time.filter(|stop| t + h > stop + 1e-9 * stop.abs().max(1.0));
        let h = match past_stop {
            Some(stop) if stop - t > 0.0 => stop - t,
            Some(stop) => {
                self.time = stop;
                return Ok(Stepped { early_return: None, at_stop: true });
            }
            None => h,
        };
        let Self { model, logger, state, events, .. } = self;
        let stopped = if events.early_return_allowed || events.intermediate_update.is_some() {
            let (early, event_mode) = (events.early_return_allowed, events.event_mode_used);
            let mut at_event = |te: f64| -> bool {
                let mut requested = false;
                if let Some(cb) = events.intermediate_update.as_mut() {
                    let before = *state;
                    *state = State::IntermediateUpdateMode;
                    requested = cb(te, early);
                    *state = before;
                }
                early && (event_mode || requested)
            };
            model.do_step_events(t, h, logger, &mut at_event)?
        } else {
            model.do_step(t, h, logger)?;
            None
        };
        self.time = match (stopped, past_stop) {
            (Some(te), _) => te,
            (None, Some(stop)) => stop,
            (None, None) => t + h,
        };
        if let Some(te) = stopped {
            self.logger.log_with(Status::Ok, || format!("{func}: event at t = {te}: early return"));
        }
        Ok(Stepped { early_return: stopped, at_stop: stopped.is_none() && past_stop.is_some() })
    }
}
