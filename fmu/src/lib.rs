//! What a model binding imports: the model trait (the `fmu-model` crate)
//! and [`export_fmu!`], the one line that makes the binding's crate an FMU
//! of every FMI version this workspace ships (the `fmi2` and `fmi3` layers
//! over the FMI core).

#![warn(missing_docs)]

pub use fmu_model::*;

#[doc(hidden)]
pub use {fmi2, fmi3};

/// Exports `$model` as an FMI 2.0 and an FMI 3.0 FMU (Co-Simulation, and
/// Model Exchange where the model declares it). Invoke once, in the crate
/// that becomes the FMU's cdylib.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        $crate::fmi2::export_fmi2!($model);
        $crate::fmi3::export_fmi3!($model);
    };
}
