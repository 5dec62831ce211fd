//! The FMI 2.0 state machines — Model Exchange (spec section 3.2.3) and
//! Co-Simulation (section 4.2.4): which function may be called in which
//! state, for which kind of instance, as masks over the core's states.

use fmi_core::{Allowed, Kind, State};

use State::*;

/// The states an FMU state restores in, into a Model Exchange and into a
/// Co-Simulation instance (never Fatal).
pub const RESTORABLE: (Allowed, Allowed) = (
    Allowed::of(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]),
    Allowed::of(&[Instantiated, InitializationMode, StepComplete, StepFailed, Terminated, Error]),
);

/// fmi2SetDebugLogging, fmi2Reset, FMU-state functions.
pub const ANY_BUT_FATAL: Allowed = Allowed::of(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
]);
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
