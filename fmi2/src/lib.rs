//! The FMI 2.0 layer: C types, the instance with its state machines, and the
//! exported functions. It is generic over [`Model`] (the `fmu-model` crate),
//! so every model gets the same guarded exports through [`export_fmi2!`];
//! `fmu-build` generates each model's variable table from its
//! modelDescription.xml.
//!
//! Every C function is one line of the table in [`export_fmi2!`], delegating
//! to [`api`], where each runs through one guarded entry point
//! ([`guard::guarded`]): null and foreign instance pointers are refused, the
//! state machine is checked, panics are caught, and errors move the instance
//! to the Error state with a logged reason.

#![warn(missing_docs)]

pub mod api;
pub mod fmu_state;
pub mod guard;
pub mod instance;
pub mod logger;
pub mod registry;
pub mod start_values;
pub mod state;
pub mod types;

pub use fmu_model::{Causality, Log, Model, NoLog, Phase, Severity, Variability, no_variable};
pub use instance::Instance;
pub use logger::Logger;
pub use state::{Kind, State};

/// Exports every FMI 2.0 function (common, Model Exchange, Co-Simulation) for
/// `$model`: one line per C function (its name, C arguments and the [`api`]
/// function it calls), expanded by [`fmi2_export!`]. Invoke once, in the crate
/// that becomes the FMU's cdylib.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        $crate::fmi2_registry!($model);
        mod fmi2_exports {
            //! The exported FMI 2.0 functions; each delegates to `fmi2::api`.
            //! Safety: the master passes pointers valid per the FMI 2.0 standard.
            #![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
            use $crate::types::*;
            $crate::fmi2_export! { $model;
            plain fmi2GetTypesPlatform() -> *const fmi2Char = types_platform;
            plain fmi2GetVersion() -> *const fmi2Char = version;
            unsafe fmi2SetDebugLogging(c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> fmi2Status = set_debug_logging;
            unsafe fmi2Instantiate(name: fmi2String, ty: fmi2Type, guid: fmi2String, resources: fmi2String, functions: *const fmi2CallbackFunctions, visible: fmi2Boolean, logging_on: fmi2Boolean) -> fmi2Component = instantiate;
            unsafe fmi2FreeInstance(c: fmi2Component) = free_instance;
            unsafe fmi2SetupExperiment(c: fmi2Component, tol_defined: fmi2Boolean, tol: fmi2Real, start: fmi2Real, stop_defined: fmi2Boolean, stop: fmi2Real) -> fmi2Status = setup_experiment;
            unsafe fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status = enter_initialization_mode;
            unsafe fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status = exit_initialization_mode;
            unsafe fmi2Terminate(c: fmi2Component) -> fmi2Status = terminate;
            unsafe fmi2Reset(c: fmi2Component) -> fmi2Status = reset;
            unsafe fmi2GetReal(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Real) -> fmi2Status = get_real;
            unsafe fmi2GetInteger(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Integer) -> fmi2Status = get_integer;
            unsafe fmi2GetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Boolean) -> fmi2Status = get_boolean;
            unsafe fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2String) -> fmi2Status = get_string;
            unsafe fmi2SetReal(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Real) -> fmi2Status = set_real;
            unsafe fmi2SetInteger(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Integer) -> fmi2Status = set_integer;
            unsafe fmi2SetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Boolean) -> fmi2Status = set_boolean;
            unsafe fmi2SetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2String) -> fmi2Status = set_string;
            unsafe fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status = get_fmu_state;
            unsafe fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status = set_fmu_state;
            unsafe fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status = free_fmu_state;
            unsafe fmi2SerializedFMUstateSize(c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> fmi2Status = serialized_fmu_state_size;
            unsafe fmi2SerializeFMUstate(c: fmi2Component, s: fmi2FMUstate, bytes: *mut fmi2Byte, n: usize) -> fmi2Status = serialize_fmu_state;
            unsafe fmi2DeSerializeFMUstate(c: fmi2Component, bytes: *const fmi2Byte, n: usize, s: *mut fmi2FMUstate) -> fmi2Status = deserialize_fmu_state;
            unsafe fmi2GetDirectionalDerivative(c: fmi2Component, unknown: *const fmi2ValueReference, n_unknown: usize, known: *const fmi2ValueReference, n_known: usize, dv_known: *const fmi2Real, dv_unknown: *mut fmi2Real) -> fmi2Status = get_directional_derivative;
            unsafe fmi2SetRealInputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, order: *const fmi2Integer, v: *const fmi2Real) -> fmi2Status = set_real_input_derivatives;
            unsafe fmi2GetRealOutputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, order: *const fmi2Integer, v: *mut fmi2Real) -> fmi2Status = get_real_output_derivatives;
            unsafe fmi2EnterEventMode(c: fmi2Component) -> fmi2Status = enter_event_mode;
            unsafe fmi2NewDiscreteStates(c: fmi2Component, info: *mut fmi2EventInfo) -> fmi2Status = new_discrete_states;
            unsafe fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status = enter_continuous_time_mode;
            unsafe fmi2CompletedIntegratorStep(c: fmi2Component, no_prior: fmi2Boolean, enter_event_mode: *mut fmi2Boolean, terminate: *mut fmi2Boolean) -> fmi2Status = completed_integrator_step;
            unsafe fmi2SetTime(c: fmi2Component, t: fmi2Real) -> fmi2Status = set_time;
            unsafe fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, n: usize) -> fmi2Status = set_continuous_states;
            unsafe fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, n: usize) -> fmi2Status = get_continuous_states;
            unsafe fmi2GetDerivatives(c: fmi2Component, dx: *mut fmi2Real, n: usize) -> fmi2Status = get_derivatives;
            unsafe fmi2GetEventIndicators(c: fmi2Component, z: *mut fmi2Real, n: usize) -> fmi2Status = get_event_indicators;
            unsafe fmi2GetNominalsOfContinuousStates(c: fmi2Component, x: *mut fmi2Real, n: usize) -> fmi2Status = get_nominals_of_continuous_states;
            unsafe fmi2DoStep(c: fmi2Component, t: fmi2Real, h: fmi2Real, no_prior: fmi2Boolean) -> fmi2Status = do_step;
            unsafe fmi2CancelStep(c: fmi2Component) -> fmi2Status = cancel_step;
            unsafe fmi2GetStatus(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Status) -> fmi2Status = get_status;
            unsafe fmi2GetRealStatus(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Real) -> fmi2Status = get_real_status;
            unsafe fmi2GetIntegerStatus(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Integer) -> fmi2Status = get_integer_status;
            unsafe fmi2GetBooleanStatus(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2Boolean) -> fmi2Status = get_boolean_status;
            unsafe fmi2GetStringStatus(c: fmi2Component, kind: fmi2StatusKind, v: *mut fmi2String) -> fmi2Status = get_string_status;
            }
        }
    };
}

/// Expands the exports table of [`export_fmi2!`]: `plain` functions take no
/// instance and are not generic; `unsafe` ones take the master's pointers and
/// call the [`api`] function for the model.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi2_export {
    ($model:ty; $($kind:ident $name:ident ($($arg:ident: $ty:ty),*) $(-> $ret:ty)? = $func:ident;)*) => {
        $($crate::fmi2_export!(@one $model; $kind $name ($($arg: $ty),*) $(-> $ret)? = $func);)*
    };
    (@one $model:ty; plain $name:ident () -> $ret:ty = $func:ident) => {
        #[doc = concat!("`", stringify!($name), "`: [`fmi2::api::", stringify!($func), "`].")]
        #[unsafe(no_mangle)]
        pub extern "C" fn $name() -> $ret {
            $crate::api::$func()
        }
    };
    (@one $model:ty; unsafe $name:ident ($($arg:ident: $ty:ty),*) $(-> $ret:ty)? = $func:ident) => {
        #[doc = concat!("`", stringify!($name), "`: [`fmi2::api::", stringify!($func), "`].")]
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name($($arg: $ty),*) $(-> $ret)? {
            // SAFETY: the pointers are the master's, valid per the FMI 2.0 standard.
            unsafe { $crate::api::$func::<$model>($($arg),*) }
        }
    };
}
