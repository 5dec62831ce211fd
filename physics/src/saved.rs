//! What an FMU state holds of a simulated car, and the checks a state read
//! back from a master passes before it is restored.

use crate::metrics::{RideMetrics, WkFilter};
use crate::model::{Mode, NU, NX, State, Stop};
use crate::params::Parameters;
use crate::phasor::RoadClock;
use crate::road::{Road, RoadParams};
use crate::simulator::Simulator;
use serde::{Deserialize, Serialize};

/// A saved car. The simulator's caches are derived and rebuilt,
/// bit-identically.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Saved {
    /// Parameters.
    pub params: Parameters,
    /// Road parameters (as set: they may still be refused at initialization).
    pub road: RoadParams,
    /// State [y_A, v_A, y_R, v_R].
    pub x: [f64; NX],
    /// Contact mode.
    pub mode: Mode,
    /// Time of x and u.
    pub t: f64,
    /// Inputs [y_S, F_A, y_B, v_B].
    pub u: [f64; NU],
    /// Input slopes [ẏ_S, Ḟ_A, ẏ_B, v̇_B].
    pub du: [f64; NU],
    /// Ride metrics so far.
    pub metrics: RideMetrics,
    /// Time the metrics started.
    pub metrics_start: f64,
    /// Where the road's phasors are (they are rebuilt from it bit for bit;
    /// None: there are none).
    #[serde(default)]
    pub road_clock: Option<RoadClock>,
}

impl Saved {
    /// Why this state cannot be restored, if it cannot (`initialized`: the
    /// road parameters must then make a road).
    pub fn check(&self, initialized: bool) -> Result<(), String> {
        let invalid = |e: String| format!("the FMU state is invalid: {e}");
        self.params.validate().map_err(|e| invalid(e.to_string()))?;
        self.road.check_values().map_err(invalid)?;
        // Before initialization ends the combination may still be incomplete
        // (it is refused at fmi2ExitInitializationMode, as when set).
        if initialized {
            Road::new(self.road).map_err(invalid)?;
        }
        let m = &self.metrics;
        let finite =
            self.x.iter().chain(&self.u).chain(&self.du).chain([&self.t, &self.metrics_start, &m.time, &m.a_w_last]);
        if !finite.chain(&m.integrals).chain(&m.wk_shifted.0).chain([&m.wk_shift_h]).all(|v| v.is_finite()) {
            return Err(invalid("non-finite state, input, time or ride metric".into()));
        }
        // The first sample is the outputs at initialization, which an extreme
        // input can overflow; a step never samples a non-finite value.
        let last = [m.last.a_body, m.last.travel, m.last.tire_force];
        if m.time > 0.0 && !last.iter().all(|v| v.is_finite()) {
            return Err(invalid(format!("non-finite ride metric sample {last:?} after {} s", m.time)));
        }
        if self.road_clock.is_some_and(|c| !c.is_valid()) {
            return Err(invalid("impossible road phasor clock".into()));
        }
        // The filter's shift must be a step size the filter can be discretized for.
        if m.wk_shift_h < 0.0 || m.filter_state(&WkFilter::new()).is_none() {
            return Err(invalid(format!("Wk filter shift for h = {} is impossible", m.wk_shift_h)));
        }
        // The RMS values divide by the elapsed time (a step this short is refused).
        if m.time < 0.0 || (m.time > 0.0 && !(1.0 / m.time).is_finite()) {
            return Err(invalid(format!("ride metrics over {} s are impossible", m.time)));
        }
        // A mode the parameters cannot reach would be stepped by the wrong model.
        let p = &self.params;
        if (!p.tire_lift_off && !self.mode.contact) || (p.travel_limit <= 0.0 && self.mode.stop != Stop::Free) {
            return Err(invalid(format!("contact mode {:?} is impossible with these parameters", self.mode)));
        }
        Ok(())
    }
}

impl Simulator {
    /// The car as an FMU state saves it, with the road parameters as set.
    pub fn save(&self, road: RoadParams) -> Saved {
        let (metrics, metrics_start) = self.metrics();
        Saved {
            params: *self.parameters(),
            road,
            x: (*self.state()).into(),
            mode: self.mode(),
            t: self.time(),
            u: (*self.inputs()).into(),
            du: (*self.input_slopes()).into(),
            metrics: metrics.clone(),
            metrics_start,
            road_clock: self.road_clock(),
        }
    }

    /// Restore a checked state, its road already set: the parameters only if
    /// they differ (bitwise: -0.0 and 0.0 are different values to restore),
    /// so the cached discretizations stay.
    pub fn restore_saved(&mut self, s: &Saved) {
        if !self.parameters().bit_identical(&s.params) {
            self.set_parameters(&s.params);
        }
        let (u, du) = (s.u.into(), s.du.into());
        self.restore(&State::from(s.x), s.mode, s.t, (&u, &du), &s.metrics, s.metrics_start, s.road_clock.as_ref());
    }
}
