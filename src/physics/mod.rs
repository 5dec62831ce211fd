//! The physics core: parameters, the linear state-space model, the exact
//! (matrix-exponential) solver and linear-system analysis. No `unsafe`, no FFI.

pub mod analysis;
pub mod metrics;
pub mod model;
pub mod params;
pub mod phasor;
pub mod road;
pub mod simulator;
pub mod solver;
pub mod spectral;

pub use model::{Input, Mode, NU, NX, NY, Output, State, StateSpace, Stop};
pub use params::{Flag, Param, ParamError, Parameters, Rule};
pub use phasor::RoadClock;
pub use road::{Road, RoadParams, RoadType};
pub use simulator::Simulator;
pub use solver::{Discretization, Solver};
