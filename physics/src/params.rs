//! Quarter-car parameters and the rules they must satisfy.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Declares [`Parameters`] from one list: per field its public name (the
/// variant of [`Param`] or [`Flag`], as the FMU's variables are named), its
/// default and, for numbers, its [`Rule`]. `ALL`, `get`/`set`, `validate`
/// and `bit_identical` follow from that list, so none can miss a field.
macro_rules! parameters {
    (
        numbers { $( $(#[doc = $doc:literal])* $field:ident as $name:ident = $default:expr, $rule:ident; )* }
        flags { $( $(#[doc = $fdoc:literal])* $flag:ident as $fname:ident = $fdefault:expr; )* }
    ) => {
        /// Physical parameters of the quarter car (seed report, Figure 1), SI units.
        #[allow(non_snake_case)]
        #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
        pub struct Parameters {
            $( $(#[doc = $doc])* pub $field: f64, )*
            $( $(#[doc = $fdoc])* pub $flag: bool, )*
        }

        /// Names a numeric parameter, for checks and messages.
        #[allow(non_camel_case_types)]
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Param {
            $( $(#[doc = $doc])* $name, )*
        }

        /// Names a Boolean parameter.
        #[allow(non_camel_case_types)]
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Flag {
            $( $(#[doc = $fdoc])* $fname, )*
        }

        impl Param {
            /// All numeric parameters.
            pub const ALL: [Param; [$(Param::$name),*].len()] = [$(Param::$name),*];

            /// Its public name (the FMU's variable name).
            pub const fn name(self) -> &'static str {
                match self { $( Param::$name => stringify!($name), )* }
            }

            /// The rule its values must satisfy.
            pub const fn rule(self) -> Rule {
                match self { $( Param::$name => Rule::$rule, )* }
            }

            /// The parameter with this public name.
            pub const fn named(name: &str) -> Option<Self> {
                let mut i = 0;
                while i < Self::ALL.len() {
                    if same_name(Self::ALL[i].name(), name) {
                        return Some(Self::ALL[i]);
                    }
                    i += 1;
                }
                None
            }
        }

        impl Flag {
            /// All Boolean parameters.
            pub const ALL: [Flag; [$(Flag::$fname),*].len()] = [$(Flag::$fname),*];

            /// Its public name (the FMU's variable name).
            pub const fn name(self) -> &'static str {
                match self { $( Flag::$fname => stringify!($fname), )* }
            }

            /// The flag with this public name.
            pub const fn named(name: &str) -> Option<Self> {
                let mut i = 0;
                while i < Self::ALL.len() {
                    if same_name(Self::ALL[i].name(), name) {
                        return Some(Self::ALL[i]);
                    }
                    i += 1;
                }
                None
            }
        }

        impl Parameters {
            /// The defaults (a passenger-car rear corner).
            pub const DEFAULT: Self = Self { $( $field: $default, )* $( $flag: $fdefault, )* };

            /// Read a numeric parameter.
            pub const fn get(&self, p: Param) -> f64 {
                match p { $( Param::$name => self.$field, )* }
            }

            /// Set a numeric parameter after checking its rule; on error nothing changes.
            pub fn set(&mut self, p: Param, value: f64) -> Result<(), ParamError> {
                p.check(value)?;
                *match p { $( Param::$name => &mut self.$field, )* } = value;
                Ok(())
            }

            /// Read a Boolean parameter.
            pub const fn flag(&self, f: Flag) -> bool {
                match f { $( Flag::$fname => self.$flag, )* }
            }

            /// Set a Boolean parameter.
            pub fn set_flag(&mut self, f: Flag, value: bool) {
                *match f { $( Flag::$fname => &mut self.$flag, )* } = value;
            }

            /// Equal bit for bit (unlike `==`, tells -0.0 from 0.0).
            pub fn bit_identical(&self, other: &Self) -> bool {
                true $( && self.$field.to_bits() == other.$field.to_bits() )* $( && self.$flag == other.$flag )*
            }
        }
    };
}

parameters! {
    numbers {
        /// Body (sprung) mass \[kg\].
        m_A as m_A = 317.5, Positive;
        /// Wheel (unsprung) mass \[kg\].
        m_R as m_R = 45.4, Positive;
        /// Suspension spring \[N/m\].
        c_A as c_A = 22000.0, Positive;
        /// Suspension damper \[N·s/m\] (the seed's `d`).
        d_A as d_A = 1500.0, NonNegative;
        /// Tyre spring \[N/m\].
        c_R as c_R = 192000.0, Positive;
        /// Tyre damper \[N·s/m\].
        d_R as d_R = 0.0, NonNegative;
        /// Gravity \[m/s²\]; only sets the static tyre load.
        g as g = 9.81, NonNegative;
        /// Suspension travel beyond which the bump stops engage \[m\]; 0 = no stops.
        travel_limit as travelLimit = 0.0, NonNegative;
        /// Bump-stop stiffness \[N/m\].
        c_stop as c_stop = 500000.0, NonNegative;
        /// Extra static load on the corner \[N\] (payload, downforce): a
        /// constant downward force on the body, carried to the tyre.
        F_load as F_load = 0.0, NonNegative;
    }
    flags {
        /// Body held still: the single-mass wheel model the seed analyses.
        body_fixed as bodyFixed = false;
        /// The tyre can leave the road (it only pushes).
        tire_lift_off as tireLiftOff = false;
        /// The body is outside the model (a corner of a vehicle): its
        /// displacement and velocity are the inputs y_B, v_B, and F_B is the
        /// suspension force on it; m_A only sets the static tyre load.
        /// Overrides `body_fixed`.
        body_external as bodyExternal = false;
    }
}

/// What a numeric parameter must satisfy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    /// Finite and > 0 (masses, springs that carry the car).
    Positive,
    /// Finite and >= 0 (dampers, gravity, optional stops).
    NonNegative,
}

impl Rule {
    /// The rule in words, for messages.
    pub const fn text(self) -> &'static str {
        match self {
            Rule::Positive => "must be finite and > 0",
            Rule::NonNegative => "must be finite and >= 0",
        }
    }

    /// Whether `value` satisfies it.
    pub fn holds(self, value: f64) -> bool {
        value.is_finite()
            && match self {
                Rule::Positive => value > 0.0,
                Rule::NonNegative => value >= 0.0,
            }
    }
}

/// Whether two names are equal (usable in constants).
const fn same_name(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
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
    /// Check `value` against this parameter's [`Rule`].
    pub fn check(self, value: f64) -> Result<(), ParamError> {
        let rule = self.rule();
        if rule.holds(value) { Ok(()) } else { Err(ParamError { param: self, value, rule: rule.text() }) }
    }
}

impl Default for Parameters {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl Parameters {
    /// The configuration the seed report analyses: the wheel alone with the
    /// body held still, m = 80 kg, d = 1500 N·s/m, c_A = 4000 N/m,
    /// c_R = 36000 N/m (so c = c_A + c_R = 40000 N/m).
    pub fn seed() -> Self {
        Self { m_R: 80.0, c_A: 4000.0, d_A: 1500.0, c_R: 36000.0, d_R: 0.0, body_fixed: true, ..Self::default() }
    }

    /// Check every parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        Param::ALL.iter().try_for_each(|&p| p.check(self.get(p)))
    }

    /// Whether a contact nonlinearity is switched on.
    pub fn is_nonlinear(&self) -> bool {
        self.tire_lift_off || self.travel_limit > 0.0
    }

    /// Static tyre load (m_A + m_R)·g + F_load \[N\]: the tyre force at equilibrium.
    pub fn static_tire_load(&self) -> f64 {
        (self.m_A + self.m_R) * self.g + self.F_load
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_the_rules() {
        let p = Parameters::default();
        assert_eq!(
            (p.m_A, p.m_R, p.c_A, p.d_A, p.c_R, p.d_R, p.g),
            (317.5, 45.4, 22000.0, 1500.0, 192000.0, 0.0, 9.81)
        );
        assert!(!p.body_fixed && !p.body_external);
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

    #[test]
    fn the_extra_load_adds_to_the_static_tyre_load() {
        let p = Parameters { F_load: 1500.0, ..Parameters::default() };
        assert_eq!(p.static_tire_load(), (317.5 + 45.4) * 9.81 + 1500.0);
        assert_eq!(Parameters::default().static_tire_load(), (317.5 + 45.4) * 9.81);
        let mut q = p;
        assert!(q.set(Param::F_load, -1.0).is_err() && q.F_load == 1500.0);
    }
}
