//! The FMI 2.0 state machines — Model Exchange (spec section 3.2.3) and
//! Co-Simulation (section 4.2.4): which function may be called in which
//! state, for which kind of instance.

use serde::{Deserialize, Serialize};
use std::fmt;

/// What an instance was instantiated as.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Kind {
    /// fmi2ModelExchange: the master integrates the states.
    ModelExchange,
    /// fmi2CoSimulation: the FMU steps itself.
    CoSimulation,
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Kind::ModelExchange => "Model Exchange",
            Kind::CoSimulation => "Co-Simulation",
        })
    }
}

/// The instance's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum State {
    /// After fmi2Instantiate or fmi2Reset.
    Instantiated,
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    InitializationMode,
    /// ME: event mode.
    EventMode,
    /// ME: continuous-time mode.
    ContinuousTimeMode,
    /// CS: ready for fmi2DoStep (slaveInitialized / stepComplete).
    StepComplete,
    /// CS: fmi2DoStep returned fmi2Discard.
    StepFailed,
    /// After fmi2Terminate.
    Terminated,
    /// A call returned fmi2Error.
    Error,
    /// A call returned fmi2Fatal.
    Fatal,
}

impl State {
    const fn bit(self) -> u16 {
        1 << self as u16
    }

    /// Whether an instance of this kind can be in this state (Fatal is
    /// reachable, but never restorable: see `Saved::check`).
    pub fn possible_for(self, kind: Kind) -> bool {
        match self {
            State::EventMode | State::ContinuousTimeMode => kind == Kind::ModelExchange,
            State::StepComplete | State::StepFailed => kind == Kind::CoSimulation,
            _ => true,
        }
    }

    /// Whether the model may hold values that are only checked together at
    /// fmi2ExitInitializationMode (also in Error, which is reachable from
    /// before initialization).
    pub fn may_be_uninitialized(self) -> bool {
        matches!(self, State::Instantiated | State::InitializationMode | State::Error)
    }
}

impl fmt::Display for State {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// The states in which a function is allowed, and for which kind of instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Allowed {
    bits: u16,
    only: Option<Kind>,
}

impl Allowed {
    const fn of(states: &[State]) -> Self {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i].bit();
            i += 1;
        }
        Self { bits, only: None }
    }

    /// Every state but `s`.
    const fn all_but(s: State) -> Self {
        Self { bits: (Fatal.bit() << 1) - 1 - s.bit(), only: None }
    }

    const fn only(self, kind: Kind) -> Self {
        Self { bits: self.bits, only: Some(kind) }
    }

    /// Whether a call is allowed in `s`.
    pub const fn contains(self, s: State) -> bool {
        self.bits & s.bit() != 0
    }

    /// The kind of instance the function is for, if restricted.
    pub const fn kind(self) -> Option<Kind> {
        self.only
    }
}

use State::*;

/// fmi2SetDebugLogging, fmi2Reset, FMU-state functions.
pub const ANY_BUT_FATAL: Allowed = Allowed::all_but(Fatal);
/// fmi2SetupExperiment, fmi2EnterInitializationMode.
pub const INSTANTIATED: Allowed = Allowed::of(&[Instantiated]);
/// fmi2ExitInitializationMode.
pub const INITIALIZATION: Allowed = Allowed::of(&[InitializationMode]);
/// fmi2Terminate.
pub const TERMINATE: Allowed = Allowed::of(&[EventMode, ContinuousTimeMode, StepComplete, StepFailed]);
/// fmi2GetReal/Integer/Boolean/String, fmi2GetDirectionalDerivative.
pub const GET: Allowed =
    Allowed::of(&[InitializationMode, EventMode, ContinuousTimeMode, StepComplete, StepFailed, Terminated, Error]);
/// fmi2SetReal.
pub const SET_REAL: Allowed =
    Allowed::of(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, StepComplete]);
/// fmi2SetInteger/Boolean/String (not in continuous-time mode).
pub const SET_OTHER: Allowed = Allowed::of(&[Instantiated, InitializationMode, EventMode, StepComplete]);

/// ME: fmi2EnterEventMode.
pub const ENTER_EVENT_MODE: Allowed = Allowed::of(&[EventMode, ContinuousTimeMode]).only(Kind::ModelExchange);
/// ME: fmi2NewDiscreteStates.
pub const NEW_DISCRETE_STATES: Allowed = Allowed::of(&[EventMode]).only(Kind::ModelExchange);
/// ME: fmi2EnterContinuousTimeMode.
pub const ENTER_CONTINUOUS_TIME_MODE: Allowed = Allowed::of(&[EventMode]).only(Kind::ModelExchange);
/// ME: fmi2CompletedIntegratorStep.
pub const COMPLETED_INTEGRATOR_STEP: Allowed = Allowed::of(&[ContinuousTimeMode]).only(Kind::ModelExchange);
/// ME: fmi2SetTime.
pub const SET_TIME: Allowed = Allowed::of(&[EventMode, ContinuousTimeMode]).only(Kind::ModelExchange);
/// ME: fmi2SetContinuousStates.
pub const SET_CONTINUOUS_STATES: Allowed = Allowed::of(&[ContinuousTimeMode]).only(Kind::ModelExchange);
/// ME: fmi2GetContinuousStates, fmi2GetEventIndicators.
pub const GET_CONTINUOUS_STATES: Allowed =
    Allowed::of(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]).only(Kind::ModelExchange);
/// ME: fmi2GetDerivatives.
pub const GET_DERIVATIVES: Allowed =
    Allowed::of(&[EventMode, ContinuousTimeMode, Terminated, Error]).only(Kind::ModelExchange);
/// ME: fmi2GetNominalsOfContinuousStates.
pub const GET_NOMINALS: Allowed =
    Allowed::of(&[Instantiated, EventMode, ContinuousTimeMode, Terminated, Error]).only(Kind::ModelExchange);

/// CS: fmi2SetRealInputDerivatives.
pub const SET_INPUT_DERIVATIVES: Allowed =
    Allowed::of(&[Instantiated, InitializationMode, StepComplete]).only(Kind::CoSimulation);
/// CS: fmi2GetRealOutputDerivatives.
pub const GET_OUTPUT_DERIVATIVES: Allowed =
    Allowed::of(&[StepComplete, StepFailed, Terminated, Error]).only(Kind::CoSimulation);
/// CS: fmi2DoStep.
pub const DO_STEP: Allowed = Allowed::of(&[StepComplete]).only(Kind::CoSimulation);
/// CS: fmi2CancelStep — only while an asynchronous step is pending, which never happens here.
pub const CANCEL_STEP: Allowed = Allowed::of(&[]).only(Kind::CoSimulation);
/// CS: fmi2GetStatus and friends.
pub const GET_STATUS: Allowed = Allowed::of(&[StepComplete, StepFailed, Terminated]).only(Kind::CoSimulation);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masks_follow_the_spec_tables() {
        assert!(DO_STEP.contains(StepComplete) && !DO_STEP.contains(Instantiated) && !DO_STEP.contains(Terminated));
        assert_eq!(DO_STEP.kind(), Some(Kind::CoSimulation));
        assert!(SET_REAL.contains(Instantiated) && SET_REAL.contains(ContinuousTimeMode) && !SET_REAL.contains(Error));
        assert!(!SET_OTHER.contains(ContinuousTimeMode));
        assert!(GET.contains(Error) && !GET.contains(Instantiated));
        assert!(ANY_BUT_FATAL.contains(Error) && !ANY_BUT_FATAL.contains(Fatal));
        assert!(
            TERMINATE.contains(StepFailed) && TERMINATE.contains(EventMode) && !TERMINATE.contains(InitializationMode)
        );
        assert!(!CANCEL_STEP.contains(StepComplete));
        assert!(SET_CONTINUOUS_STATES.contains(ContinuousTimeMode) && !SET_CONTINUOUS_STATES.contains(EventMode));
        assert!(GET_NOMINALS.contains(Instantiated) && !GET_DERIVATIVES.contains(InitializationMode));
        assert_eq!(GET.kind(), None);
    }
}
