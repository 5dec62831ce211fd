//! The C types of the FMI 2.0 API (fmi2TypesPlatform.h, fmi2FunctionTypes.h).
#![allow(non_camel_case_types, non_snake_case)]

use libc::{c_char, c_double, c_int, c_uint, c_void, size_t};

/// fmi2Component: the instance pointer handed to the master.
pub type fmi2Component = *mut c_void;
/// fmi2ComponentEnvironment: the master's pointer passed back to the logger.
pub type fmi2ComponentEnvironment = *mut c_void;
/// fmi2FMUstate: an opaque saved state.
pub type fmi2FMUstate = *mut c_void;
/// fmi2ValueReference.
pub type fmi2ValueReference = c_uint;
/// fmi2Real.
pub type fmi2Real = c_double;
/// fmi2Integer.
pub type fmi2Integer = c_int;
/// fmi2Boolean (0 or 1).
pub type fmi2Boolean = c_int;
/// fmi2Char.
pub type fmi2Char = c_char;
/// fmi2String.
pub type fmi2String = *const fmi2Char;
/// fmi2Byte.
pub type fmi2Byte = c_char;

/// fmi2True.
pub const FMI2_TRUE: fmi2Boolean = 1;
/// fmi2False.
pub const FMI2_FALSE: fmi2Boolean = 0;

fmi_core::c_status! {
    /// fmi2Status (fmi2Pending: an asynchronous step in progress, never here).
    fmi2Status { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending = 5 }
}

/// fmi2Type: what the master instantiates.
pub type fmi2Type = c_int;
/// fmi2ModelExchange.
pub const FMI2_MODEL_EXCHANGE: fmi2Type = 0;
/// fmi2CoSimulation.
pub const FMI2_CO_SIMULATION: fmi2Type = 1;

/// fmi2StatusKind.
pub type fmi2StatusKind = c_int;
/// fmi2DoStepStatus.
pub const FMI2_DO_STEP_STATUS: fmi2StatusKind = 0;
/// fmi2PendingStatus.
pub const FMI2_PENDING_STATUS: fmi2StatusKind = 1;
/// fmi2LastSuccessfulTime.
pub const FMI2_LAST_SUCCESSFUL_TIME: fmi2StatusKind = 2;
/// fmi2Terminated.
pub const FMI2_TERMINATED: fmi2StatusKind = 3;

/// The master's logger. Variadic: the message is a printf format, so the
/// FMU always passes "%s" and the text as the argument.
pub type fmi2CallbackLogger =
    Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...)>;
/// allocateMemory callback (unused: canNotUseMemoryManagementFunctions).
pub type fmi2CallbackAllocateMemory = Option<unsafe extern "C" fn(size_t, size_t) -> *mut c_void>;
/// freeMemory callback (unused).
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(*mut c_void)>;
/// stepFinished callback (asynchronous stepping, unused).
pub type fmi2StepFinished = Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>;

/// fmi2CallbackFunctions.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct fmi2CallbackFunctions {
    /// Logger (required).
    pub logger: fmi2CallbackLogger,
    /// Allocator (ignored).
    pub allocateMemory: fmi2CallbackAllocateMemory,
    /// Deallocator (ignored).
    pub freeMemory: fmi2CallbackFreeMemory,
    /// Asynchronous step callback (ignored).
    pub stepFinished: fmi2StepFinished,
    /// Passed back to the logger.
    pub componentEnvironment: fmi2ComponentEnvironment,
}

/// fmi2EventInfo (Model Exchange).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct fmi2EventInfo {
    /// Another event iteration is needed.
    pub newDiscreteStatesNeeded: fmi2Boolean,
    /// The FMU asks to end the simulation.
    pub terminateSimulation: fmi2Boolean,
    /// Nominal values of the states changed.
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    /// The states were changed by the event.
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    /// A time event is scheduled at nextEventTime.
    pub nextEventTimeDefined: fmi2Boolean,
    /// Time of the next time event.
    pub nextEventTime: fmi2Real,
}
