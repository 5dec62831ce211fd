//! The quarter-car physics: parameters, the linear state-space model, the
//! exact (matrix-exponential) solver, the roads, the simulator that walks a
//! communication step through sub-steps and events, the ride metrics and
//! linear-system analysis. Plain Rust: no `unsafe`, no FFI, nothing generated.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod analysis;
pub mod metrics;
pub mod model;
pub mod params;
pub mod phasor;
pub mod road;
pub mod saved;
pub mod simulator;
pub mod solver;
pub mod spectral;
pub mod stepping;

pub use model::{Input, Mode, NU, NX, NY, Output, State, StateSpace, Stop};
pub use params::{Flag, Param, ParamError, Parameters, Rule};
pub use phasor::RoadClock;
pub use road::{Road, RoadParams, RoadReal, RoadType};
pub use saved::Saved;
pub use simulator::Simulator;
pub use solver::{Discretization, Solver};
pub use stepping::{Extra, Known, METRICS, Note, Readout, StepError, Unknown};
