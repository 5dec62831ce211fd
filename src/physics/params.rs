//! Quarter-car parameters and the rules they must satisfy.

use crate::md::{BooleanVar, RealVar};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Physical parameters of the quarter car (seed report, Figure 1), SI units.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    /// Body (sprung) mass \[kg\].
    pub m_A: f64,
    /// Wheel (unsprung) mass \[kg\].
    pub m_R: f64,
    /// Suspension spring \[N/m\].
    pub c_A: f64,
    /// Suspension damper \[N·s/m\] (the seed's `d`).
    pub d_A: f64,
    /// Tyre spring \[N/m\].
    pub c_R: f64,
    /// Tyre damper \[N·s/m\].
    pub d_R: f64,
    /// Gravity \[m/s²\]; only sets the static tyre load.
    pub g: f64,
    /// Body held still: the single-mass wheel model the seed analyses.
    pub body_fixed: bool,
    /// The tyre can leave the road (it only pushes).
    pub tire_lift_off: bool,
    /// Suspension travel beyond which the bump stops engage \[m\]; 0 = no stops.
    pub travel_limit: f64,
    /// Bump-stop stiffness \[N/m\].
    pub c_stop: f64,
}

/// Names a physical parameter, for checks and messages.
#[allow(non_camel_case_types)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Param {
    /// Body mass.
    m_A,
    /// Wheel mass.
    m_R,
    /// Suspension spring.
    c_A,
    /// Suspension damper.
    d_A,
    /// Tyre spring.
    c_R,
    /// Tyre damper.
    d_R,
    /// Gravity.
    g,
    /// Bump-stop travel limit (0 = none).
    travelLimit,
    /// Bump-stop stiffness.
    c_stop,
}

/// A parameter value that breaks its rule.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// Which parameter.
    pub param: Param,
    /// The refused value.
    pub value: f64,
    /// The rule it breaks, e.g. "must be finite and > 0".
    pub rule: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {} refused: {}", self.param.name(), self.value, self.rule)
    }
}

impl std::error::Error for ParamError {}

impl Param {
    /// All parameters.
    pub const ALL: [Param; 9] =
        [Self::m_A, Self::m_R, Self::c_A, Self::d_A, Self::c_R, Self::d_R, Self::g, Self::travelLimit, Self::c_stop];

    /// The variable name used in code and in modelDescription.xml.
    pub const fn name(self) -> &'static str {
        self.var().name()
    }

    /// The modelDescription.xml variable of this parameter.
    pub const fn var(self) -> RealVar {
        match self {
            Self::m_A => RealVar::m_A,
            Self::m_R => RealVar::m_R,
            Self::c_A => RealVar::c_A,
            Self::d_A => RealVar::d_A,
            Self::c_R => RealVar::c_R,
            Self::d_R => RealVar::d_R,
            Self::g => RealVar::g,
            Self::travelLimit => RealVar::travelLimit,
            Self::c_stop => RealVar::c_stop,
        }
    }

    /// Check `value` against this parameter's rule: masses and springs
    /// finite and > 0; dampers and gravity finite and >= 0.
    pub fn check(self, value: f64) -> Result<(), ParamError> {
        let (ok, rule) = match self {
            Self::m_A | Self::m_R | Self::c_A | Self::c_R => {
                (value.is_finite() && value > 0.0, "must be finite and > 0")
            }
            Self::d_A | Self::d_R | Self::g | Self::travelLimit | Self::c_stop => {
                (value.is_finite() && value >= 0.0, "must be finite and >= 0")
            }
        };
        if ok { Ok(()) } else { Err(ParamError { param: self, value, rule }) }
    }
}

impl Default for Parameters {
    /// The start values of modelDescription.xml (a passenger-car rear corner).
    fn default() -> Self {
        let s = |var: RealVar| var.start().unwrap_or(f64::NAN);
        Self {
            m_A: s(RealVar::m_A),
            m_R: s(RealVar::m_R),
            c_A: s(RealVar::c_A),
            d_A: s(RealVar::d_A),
            c_R: s(RealVar::c_R),
            d_R: s(RealVar::d_R),
            g: s(RealVar::g),
            body_fixed: matches!(BooleanVar::bodyFixed.start(), Some(true)),
            tire_lift_off: matches!(BooleanVar::tireLiftOff.start(), Some(true)),
            travel_limit: s(RealVar::travelLimit),
            c_stop: s(RealVar::c_stop),
        }
    }
}

impl Parameters {
    /// The configuration the seed report analyses: the wheel alone with the
    /// body held still, m = 80 kg, d = 1500 N·s/m, c_A = 4000 N/m,
    /// c_R = 36000 N/m (so c = c_A + c_R = 40000 N/m).
    pub fn seed() -> Self {
        Self { m_R: 80.0, c_A: 4000.0, d_A: 1500.0, c_R: 36000.0, d_R: 0.0, body_fixed: true, ..Self::default() }
    }

    /// Read a parameter.
    pub fn get(&self, p: Param) -> f64 {
        match p {
            Param::m_A => self.m_A,
            Param::m_R => self.m_R,
            Param::c_A => self.c_A,
            Param::d_A => self.d_A,
            Param::c_R => self.c_R,
            Param::d_R => self.d_R,
            Param::g => self.g,
            Param::travelLimit => self.travel_limit,
            Param::c_stop => self.c_stop,
        }
    }

    /// Set a parameter after checking its rule; on error nothing changes.
    pub fn set(&mut self, p: Param, value: f64) -> Result<(), ParamError> {
        p.check(value)?;
        *match p {
            Param::m_A => &mut self.m_A,
            Param::m_R => &mut self.m_R,
            Param::c_A => &mut self.c_A,
            Param::d_A => &mut self.d_A,
            Param::c_R => &mut self.c_R,
            Param::d_R => &mut self.d_R,
            Param::g => &mut self.g,
            Param::travelLimit => &mut self.travel_limit,
            Param::c_stop => &mut self.c_stop,
        } = value;
        Ok(())
    }

    /// Equal bit for bit (unlike `==`, tells -0.0 from 0.0).
    pub fn bit_identical(&self, other: &Self) -> bool {
        self.body_fixed == other.body_fixed
            && self.tire_lift_off == other.tire_lift_off
            && Param::ALL.iter().all(|&p| self.get(p).to_bits() == other.get(p).to_bits())
    }

    /// Check every parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        Param::ALL.iter().try_for_each(|&p| p.check(self.get(p)))
    }

    /// Whether a contact nonlinearity is switched on.
    pub fn is_nonlinear(&self) -> bool {
        self.tire_lift_off || self.travel_limit > 0.0
    }

    /// Static tyre load (m_A + m_R)·g \[N\]: the tyre force at equilibrium.
    pub fn static_tire_load(&self) -> f64 {
        (self.m_A + self.m_R) * self.g
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_come_from_the_xml_and_pass_the_rules() {
        let p = Parameters::default();
        assert_eq!(
            (p.m_A, p.m_R, p.c_A, p.d_A, p.c_R, p.d_R, p.g),
            (317.5, 45.4, 22000.0, 1500.0, 192000.0, 0.0, 9.81)
        );
        assert!(!p.body_fixed);
        assert!(p.validate().is_ok());
    }

    #[test]
    fn bad_values_are_refused_and_leave_the_old_value() {
        let mut p = Parameters::default();
        for (param, bad) in [
            (Param::m_A, -1.0),
            (Param::m_R, 0.0),
            (Param::c_A, f64::NAN),
            (Param::d_A, -0.1),
            (Param::c_R, f64::INFINITY),
        ] {
            let before = p.get(param);
            let e = p.set(param, bad).unwrap_err();
            assert_eq!(e.param, param);
            assert!(e.to_string().starts_with(param.name()), "{e}");
            assert_eq!(p.get(param).to_bits(), before.to_bits());
        }
        assert!(p.set(Param::d_A, 0.0).is_ok());
    }
}
