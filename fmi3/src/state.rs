//! The FMI 3.0 state machine (standard sections 2.3, 3.2 and 4.2): which
//! function may be called in which state, for which interface type, as
//! masks over the core's states.
//!
//! A call that returns fmi3Error moves the instance to Terminated (section
//! 2.3.1: "the FMU enters state Terminated"); fmi3Fatal to Fatal, where only
//! fmi3FreeInstance remains. Configuration and Reconfiguration Mode are never
//! entered (no structural parameters), nor Clock Activation Mode (no
//! Scheduled Execution).

use fmi_core::{Allowed, Kind, State};

use State::*;

/// The states an FMU state restores in, into a Model Exchange and into a
/// Co-Simulation instance (never Fatal, nor Intermediate Update Mode).
pub const RESTORABLE: (Allowed, Allowed) = (
    Allowed::of(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated]),
    Allowed::of(&[Instantiated, InitializationMode, EventMode, StepMode, Terminated]),
);

/// fmi3SetDebugLogging, fmi3Reset, the FMU-state functions, the variable
/// dependency and clock functions (which refuse in their body).
pub const ANY_BUT_FATAL: Allowed =
    Allowed::of(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, StepMode, Terminated]);
/// fmi3EnterInitializationMode.
pub const INSTANTIATED: Allowed = Allowed::of(&[Instantiated]);
/// fmi3ExitInitializationMode.
pub const INITIALIZATION: Allowed = Allowed::of(&[InitializationMode]);
/// fmi3Terminate.
pub const TERMINATE: Allowed = Allowed::of(&[EventMode, ContinuousTimeMode, StepMode]);
/// fmi3Get{VariableType} (no variable is an intermediate variable, so
/// none may be read in Intermediate Update Mode).
pub const GET: Allowed =
    Allowed::of(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, StepMode, Terminated]);
/// fmi3SetFloat64 (in Continuous-Time Mode: inputs only).
pub const SET_FLOAT: Allowed =
    Allowed::of(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, StepMode]);
/// fmi3Set of the other types (not in Continuous-Time Mode).
pub const SET_OTHER: Allowed = Allowed::of(&[Instantiated, InitializationMode, EventMode, StepMode]);
/// fmi3GetDirectionalDerivative, fmi3GetAdjointDerivative.
pub const DERIVATIVES: Allowed =
    Allowed::of(&[InitializationMode, EventMode, ContinuousTimeMode, StepMode, Terminated]);
/// fmi3EnterEventMode: from Continuous-Time Mode (ME) or Step Mode (CS).
pub const ENTER_EVENT_MODE: Allowed = Allowed::of(&[ContinuousTimeMode, StepMode]);
/// fmi3UpdateDiscreteStates.
pub const UPDATE_DISCRETE_STATES: Allowed = Allowed::of(&[EventMode]);
/// Never allowed: fmi3EvaluateDiscreteStates (providesEvaluateDiscreteStates
/// is false), the configuration modes (no structural parameters),
/// fmi3ActivateModelPartition (no Scheduled Execution).
pub const NEVER: Allowed = Allowed::of(&[]);

/// ME: fmi3EnterContinuousTimeMode.
pub const ENTER_CONTINUOUS_TIME_MODE: Allowed = Allowed::of(&[EventMode]).only(Kind::ModelExchange);
/// ME: fmi3CompletedIntegratorStep.
pub const COMPLETED_INTEGRATOR_STEP: Allowed = Allowed::of(&[ContinuousTimeMode]).only(Kind::ModelExchange);
/// ME: fmi3SetTime.
pub const SET_TIME: Allowed = Allowed::of(&[EventMode, ContinuousTimeMode]).only(Kind::ModelExchange);
/// ME: fmi3SetContinuousStates.
pub const SET_CONTINUOUS_STATES: Allowed = Allowed::of(&[ContinuousTimeMode]).only(Kind::ModelExchange);
/// ME: fmi3GetContinuousStates, fmi3GetContinuousStateDerivatives,
/// fmi3GetEventIndicators, fmi3GetNominalsOfContinuousStates.
pub const GET_CONTINUOUS: Allowed =
    Allowed::of(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated]).only(Kind::ModelExchange);
/// ME: fmi3GetNumberOfContinuousStates, fmi3GetNumberOfEventIndicators.
pub const GET_NUMBER_OF: Allowed = ANY_BUT_FATAL.only(Kind::ModelExchange);

/// CS: fmi3EnterStepMode.
pub const ENTER_STEP_MODE: Allowed = Allowed::of(&[EventMode]).only(Kind::CoSimulation);
/// CS: fmi3GetOutputDerivatives.
pub const GET_OUTPUT_DERIVATIVES: Allowed = Allowed::of(&[StepMode, Terminated]).only(Kind::CoSimulation);
/// CS: fmi3DoStep.
pub const DO_STEP: Allowed = Allowed::of(&[StepMode]).only(Kind::CoSimulation);
