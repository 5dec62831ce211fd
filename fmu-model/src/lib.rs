//! The model trait of this workspace: what an FMU's model binding provides
//! (variables, phases, steps, events, continuous states, snapshots), in
//! terms of no FMI version. The FMI core (the `fmi-core` crate) drives any [`Model`];
//! a model never sees a C type.

#![warn(missing_docs)]

use std::ffi::CStr;

/// How serious a logged message is; each FMI layer maps it to its status.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// An event or other information (category logEvents).
    Info,
    /// A warning.
    Warning,
    /// A step or value that is discarded.
    Discard,
    /// An error: the call fails.
    Error,
    /// The instance is unusable.
    Fatal,
}

/// Where a model's messages go: the FMI layer's logger. Messages are data,
/// never format strings.
pub trait Log {
    /// Whether a message of this severity would reach the master.
    fn enabled(&self, severity: Severity) -> bool;
    /// Pass `message` on, if its severity is enabled.
    fn log(&self, severity: Severity, message: &str);
}

impl dyn Log + '_ {
    /// Log a message built only when its severity is enabled.
    pub fn log_with(&self, severity: Severity, message: impl FnOnce() -> String) {
        if self.enabled(severity) {
            self.log(severity, &message());
        }
    }
}

/// A [`Log`] that drops every message (tests, tools).
pub struct NoLog;

impl Log for NoLog {
    fn enabled(&self, _severity: Severity) -> bool {
        false
    }
    fn log(&self, _severity: Severity, _message: &str) {}
}

/// Causality of a variable (modelDescription.xml).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set by the user before initialization or between steps.
    Parameter,
    /// Computed from parameters.
    CalculatedParameter,
    /// Set by the master at every step.
    Input,
    /// Read by the master.
    Output,
    /// Internal.
    Local,
    /// Time.
    Independent,
}

/// Variability of a variable (modelDescription.xml).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Fixed after initialization.
    Fixed,
    /// May change between steps.
    Tunable,
    /// Changes only at events.
    Discrete,
    /// Changes continuously.
    Continuous,
}

/// When a value is being set, which decides what may be set (FMI 2.0 2.2.7,
/// FMI 3.0 2.2.4 name the same phases).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// After instantiation: parameters (fixed or tunable) and inputs.
    Instantiated,
    /// In initialization mode: parameters and inputs.
    Initialization,
    /// Between steps (CS) or in event mode (ME): inputs and tunable parameters.
    Running,
    /// ME continuous-time mode: inputs only.
    ContinuousTime,
}

impl Phase {
    /// Whether a variable of this causality and variability may be set now.
    pub fn may_set(self, causality: Causality, variability: Variability) -> Result<(), &'static str> {
        match (causality, variability, self) {
            (Causality::Input, _, _) => Ok(()),
            (Causality::Parameter, Variability::Tunable, Phase::ContinuousTime) => {
                Err("is a tunable parameter and can only change in event mode")
            }
            (Causality::Parameter, Variability::Tunable, _) => Ok(()),
            (Causality::Parameter, Variability::Fixed, Phase::Instantiated | Phase::Initialization) => Ok(()),
            (Causality::Parameter, _, Phase::Running) => {
                Err("is a fixed parameter and cannot change after initialization")
            }
            (Causality::Output, _, _) => Err("is an output and cannot be set"),
            (Causality::CalculatedParameter, _, _) => Err("is a calculated parameter and cannot be set"),
            _ => Err("cannot be set"),
        }
    }
}

/// What the FMI layer needs from a model. Values are checked before any is
/// applied, so a refused call leaves the model as it was.
pub trait Model: Sized {
    /// The GUID of modelDescription.xml.
    const GUID: &'static str;
    /// The declared log categories.
    const LOG_CATEGORIES: &'static [&'static str];
    /// Whether the XML declares Model Exchange (instantiation as ME is accepted).
    const MODEL_EXCHANGE: bool = false;
    /// Number of continuous states (Model Exchange).
    const NUMBER_OF_STATES: usize = 0;
    /// Number of event indicators (Model Exchange).
    const NUMBER_OF_EVENT_INDICATORS: usize = 0;

    /// Everything that determines the model's future, as plain data
    /// (serialized into FMU states; derived data such as caches stay out).
    type Snapshot: Clone + serde::Serialize + serde::de::DeserializeOwned;

    /// A model with every variable at its start value.
    fn new() -> Self;

    /// Capture the model's data.
    fn snapshot(&self) -> Self::Snapshot;
    /// Check a snapshot (e.g. decoded from bytes) without applying it.
    /// `initialized` is false for a state saved before initialization ended
    /// (or in Error), where values need only be valid one by one.
    fn check_snapshot(snapshot: &Self::Snapshot, initialized: bool) -> Result<(), String>;
    /// Restore a snapshot that passed [`Model::check_snapshot`].
    fn restore(&mut self, snapshot: &Self::Snapshot);

    /// Name and type of the variable with this value reference (any type).
    fn describe_vr(vr: u32) -> Option<(&'static str, &'static str)>;

    /// Read a Real; `None` if `vr` is not a Real variable (the layer words
    /// the error, so the hot path carries no message).
    fn get_real(&mut self, vr: u32) -> Option<f64>;
    /// Read several Reals (`out` as long as `vr`); `Err(vr)` for the first
    /// value reference that is not a Real variable. The default reads them
    /// one by one; a model may override it with a batch.
    fn get_reals(&mut self, vr: &[u32], out: &mut [f64]) -> Result<(), u32> {
        for (v, o) in vr.iter().zip(out.iter_mut()) {
            *o = self.get_real(*v).ok_or(*v)?;
        }
        Ok(())
    }
    /// Check that a Real may be set to `value` now (nothing changes).
    fn check_real(&self, vr: u32, value: f64, phase: Phase) -> Result<(), String>;
    /// Set a Real that passed [`Model::check_real`].
    fn set_real(&mut self, vr: u32, value: f64);
    /// Read an Integer.
    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        Err(no_variable::<Self>(vr, "Integer"))
    }
    /// Check an Integer.
    fn check_integer(&self, vr: u32, _value: i32, _phase: Phase) -> Result<(), String> {
        Err(no_variable::<Self>(vr, "Integer"))
    }
    /// Set a checked Integer.
    fn set_integer(&mut self, _vr: u32, _value: i32) {}

    /// Read a Boolean.
    fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        Err(no_variable::<Self>(vr, "Boolean"))
    }
    /// Check a Boolean.
    fn check_boolean(&self, vr: u32, _value: bool, _phase: Phase) -> Result<(), String> {
        Err(no_variable::<Self>(vr, "Boolean"))
    }
    /// Set a checked Boolean.
    fn set_boolean(&mut self, _vr: u32, _value: bool) {}

    /// Read a String (valid until the next call on this instance).
    fn get_string(&mut self, vr: u32) -> Result<&CStr, String> {
        Err(no_variable::<Self>(vr, "String"))
    }
    /// Check a String.
    fn check_string(&self, vr: u32, _value: &str, _phase: Phase) -> Result<(), String> {
        Err(no_variable::<Self>(vr, "String"))
    }
    /// Set a checked String.
    fn set_string(&mut self, _vr: u32, _value: &str) {}

    /// Check one input derivative (SetRealInputDerivatives / SetInputDerivatives) (nothing changes).
    fn check_input_derivative(&self, _vr: u32, _order: i32, _value: f64) -> Result<(), String> {
        Err("input derivatives are not supported (canInterpolateInputs is false)".into())
    }
    /// Apply a checked input derivative.
    fn set_input_derivative(&mut self, _vr: u32, _order: i32, _value: f64) {}
    /// The derivative of order `order` of one output.
    fn get_output_derivative(&mut self, _vr: u32, _order: i32) -> Result<f64, String> {
        Err("output derivatives are not provided (maxOutputDerivativeOrder is 0)".into())
    }
    /// ∂unknown/∂known at the current point (directional and adjoint derivatives).
    fn partial_derivative(&mut self, _unknown: u32, _known: u32) -> Result<f64, String> {
        Err("directional derivatives are not provided".into())
    }

    /// ME: the current time (SetTime).
    fn set_time(&mut self, _t: f64) {}
    /// ME: the continuous states, `NUMBER_OF_STATES` of them.
    fn get_states(&self, _out: &mut [f64]) {}
    /// ME: check new continuous states (nothing changes).
    fn check_states(&self, _x: &[f64]) -> Result<(), String> {
        Ok(())
    }
    /// ME: set checked continuous states.
    fn set_states(&mut self, _x: &[f64]) {}
    /// ME: the state derivatives.
    fn get_derivatives(&mut self, _out: &mut [f64]) {}
    /// ME: nominal magnitudes of the states.
    fn get_nominals(&self, _out: &mut [f64]) {}
    /// ME: the event indicators.
    fn get_event_indicators(&mut self, _out: &mut [f64]) {}
    /// ME CompletedIntegratorStep: the master accepted a step. `Some(why)`
    /// when the model must enter event mode now: an event indicator of the
    /// current mode is negative and not rising, a state event the master
    /// did not locate (the layer sets enterEventMode and logs `why`).
    fn completed_integrator_step(&mut self) -> Option<String> {
        None
    }
    /// ME NewDiscreteStates / UpdateDiscreteStates: handle the events at the current time;
    /// returns the time of the next time event, if any.
    fn update_discrete_states(&mut self) -> Option<f64> {
        None
    }

    /// ExitInitializationMode: final consistency checks.
    fn exit_initialization(&mut self, _log: &dyn Log) -> Result<(), String> {
        Ok(())
    }

    /// Advance from `t` by `h` (> 0, finite, already checked). On error the
    /// model must be unchanged.
    fn do_step(&mut self, t: f64, h: f64, log: &dyn Log) -> Result<(), String>;

    /// Co-Simulation with events (FMI 3.0 event mode, early return,
    /// intermediate update): advance from `t` by at most `h` as
    /// [`Model::do_step`] does, calling `event(t_e)` at each event located
    /// inside the step (a mode switch, a breakpoint of a built-in input),
    /// with the model then at `t_e` in the mode after the event. When `event`
    /// returns true the step ends there and `Ok(Some(t_e))` is returned, the
    /// model at `t_e` as after a `do_step` to `t_e`; when it always returns
    /// false the result equals `do_step`'s bit for bit. The default: a model
    /// without events.
    fn do_step_events(
        &mut self,
        t: f64,
        h: f64,
        log: &dyn Log,
        _event: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Option<f64>, String> {
        self.do_step(t, h, log).map(|()| None)
    }
}

/// The message for a value reference that is not a variable of type `ty`.
pub fn no_variable<M: Model>(vr: u32, ty: &str) -> String {
    match M::describe_vr(vr) {
        Some((name, actual)) => format!("value reference {vr} is '{name}' of type {actual}, not {ty}"),
        None => format!("unknown value reference {vr}"),
    }
}
