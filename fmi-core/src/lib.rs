//! The FMI core: what every FMI version of this workspace shares, in terms
//! of no version and no model. It drives any [`Model`] (the `fmu-model`
//! crate) through
//!
//! - [`instance`]: the instance and its lifecycle (start values, reset,
//!   steps, FMU states as plain data),
//! - [`guard`]: the one guarded entry point (handle checks, state mask,
//!   `catch_unwind`, status) and the checked C arguments,
//! - [`registry`]: the handle registry of instances and FMU states,
//! - [`fmu_state`]: the serialized FMU-state codec,
//! - [`logger`], [`start_values`],
//! - [`api`]: the function bodies both versions export.
//!
//! A version layer (`fmi2`, `fmi3`) describes itself as a [`Version`]
//! (its words, its logger callback, its error state), names each
//! function's allowed states with an [`Allowed`] mask and exports its C
//! functions as one table of rows that call [`api`].

#![warn(missing_docs)]

pub mod api;
pub mod fmu_state;
pub mod guard;
pub mod instance;
pub mod logger;
pub mod registry;
pub mod start_values;

pub use fmu_model::{Causality, Log, Model, NoLog, Phase, Severity, Variability, no_variable};
pub use instance::Instance;
pub use registry::Registered;

use serde::{Deserialize, Serialize};
use std::ffi::{CStr, c_void};
use std::fmt;

/// The status of a call, numbered as every FMI version's C enum numbers it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    /// All well.
    Ok,
    /// Things are not quite right, but the computation can continue.
    Warning,
    /// The call was refused; the master may try something else.
    Discard,
    /// The instance cannot continue.
    Error,
    /// All instances are unusable.
    Fatal,
}

/// Defines a version's C status enum (`repr(C)`, numbered as [`Status`],
/// then any extra variants) and its conversion from [`Status`].
#[macro_export]
macro_rules! c_status {
    ($(#[$doc:meta])* $name:ident { $ok:ident, $warning:ident, $discard:ident, $error:ident, $fatal:ident $(, $extra:ident = $n:literal)* }) => {
        $(#[$doc])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
        #[allow(missing_docs)]
        pub enum $name { $ok = 0, $warning = 1, $discard = 2, $error = 3, $fatal = 4 $(, $extra = $n)* }

        impl From<$crate::Status> for $name {
            fn from(s: $crate::Status) -> Self {
                match s {
                    $crate::Status::Ok => Self::$ok,
                    $crate::Status::Warning => Self::$warning,
                    $crate::Status::Discard => Self::$discard,
                    $crate::Status::Error => Self::$error,
                    $crate::Status::Fatal => Self::$fatal,
                }
            }
        }
    };
}

/// Expands a version layer's export table into `pub mod $module` for
/// `$model`: functions that return a constant string (`[name = c"text"]`),
/// then one `extern "C"` function per row, `name(C arguments) -> C return =
/// function(arguments)`, which calls `function` of the layer's `api` module
/// (the core's [`api`] and the layer's own) for the version and the model,
/// with its name first. The rows see the layer's masks and C types.
#[macro_export]
macro_rules! export_table {
    ($layer:tt, $version:ty, $model:ty, $module:ident; [$($text_fn:ident = $text:literal),*]
     $($name:ident ($($arg:ident: $ty:ty),*) $(-> $ret:ty)? = $f:ident ($($e:expr),*);)*) => {
        $crate::registered!($version, $model);
        /// The exported functions of one FMI version.
        pub mod $module {
            #![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments, clippy::useless_conversion)]
            use $crate::api::Vector::*;
            use $crate::{State, guard::write_out};
            use $layer::{state::*, types::*};
            $(
                #[doc = concat!("`", stringify!($text_fn), "`.")]
                #[unsafe(no_mangle)]
                pub extern "C" fn $text_fn() -> *const std::ffi::c_char {
                    $text.as_ptr()
                }
            )*
            $(
                #[doc = concat!("`", stringify!($name), "`.")]
                #[unsafe(no_mangle)]
                pub unsafe extern "C" fn $name($($arg: $ty),*) $(-> $ret)? {
                    // SAFETY: the master's pointers, valid per the FMI standard (or checked).
                    unsafe { $layer::api::$f::<$version, $model>(stringify!($name), $($e),*) }.into()
                }
            )*
        }
    };
}

/// What an instance was instantiated as.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Kind {
    /// Model Exchange: the master integrates the states.
    ModelExchange,
    /// Co-Simulation: the FMU steps itself.
    CoSimulation,
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Kind::ModelExchange => "Model Exchange",
            Kind::CoSimulation => "Co-Simulation",
        })
    }
}

/// The instance's state: the states of every version's state machine
/// under their standard names; a version's [`Allowed`] masks name only its own.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum State {
    /// After instantiation or reset.
    Instantiated,
    /// Between entering and exiting initialization.
    InitializationMode,
    /// Event mode (ME; FMI 3.0 CS with eventModeUsed).
    EventMode,
    /// ME: continuous-time mode.
    ContinuousTimeMode,
    /// FMI 2.0 CS: ready for a step.
    StepComplete,
    /// FMI 2.0 CS: a step returned Discard.
    StepFailed,
    /// FMI 3.0 CS: step mode.
    StepMode,
    /// FMI 3.0 CS: inside the importer's intermediate-update callback.
    IntermediateUpdateMode,
    /// After terminate (FMI 3.0: also after an error).
    Terminated,
    /// FMI 2.0: a call returned Error.
    Error,
    /// A call returned Fatal.
    Fatal,
}

impl fmt::Display for State {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// The states in which a function is allowed, and for which kind of instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Allowed {
    bits: u16,
    only: Option<Kind>,
}

impl Allowed {
    /// Allowed in these states.
    pub const fn of(states: &[State]) -> Self {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= 1 << states[i] as u16;
            i += 1;
        }
        Self { bits, only: None }
    }

    /// Restricted to instances of `kind`.
    pub const fn only(self, kind: Kind) -> Self {
        Self { bits: self.bits, only: Some(kind) }
    }

    /// Whether a call is allowed in `s`.
    pub const fn contains(self, s: State) -> bool {
        self.bits & (1 << s as u16) != 0
    }

    /// The kind of instance the function is for, if restricted.
    pub const fn kind(self) -> Option<Kind> {
        self.only
    }
}

/// What the core needs to know of one FMI version: its words in messages,
/// its logger callback, and the states its lifecycle moves through.
/// Implemented by each version layer.
pub trait Version: 'static {
    /// The type names of Real and Integer variables in messages.
    const TYPES: (&'static str, &'static str);
    /// The names of the value-reference, value and derivative-order arrays in messages.
    const ARRAYS: (&'static str, &'static str, &'static str);
    /// An FMU-state handle and its C type, as messages name them.
    const HANDLE: (&'static str, &'static str);
    /// The name of the model's identity ("GUID", "instantiationToken") and
    /// the magic of this version's serialized FMU states.
    const TOKEN: (&'static str, &'static [u8; 8]);
    /// The Co-Simulation state after initialization (without event mode),
    /// and the state a call that returns Error leaves the instance in.
    const STATES: (State, State);
    /// The states an FMU state may be restored in, into a Model Exchange
    /// and into a Co-Simulation instance.
    const RESTORABLE: (Allowed, Allowed);
    /// Whether a saved FMU state records `initialized`; by default it
    /// follows from the state.
    const SAVES_INITIALIZED: bool = false;
    /// Pass one message to the master's callback (`callback` as registered,
    /// never 0), the message as data.
    ///
    /// # Safety
    /// `callback` must be this version's logger callback, as a function pointer.
    unsafe fn emit(callback: usize, env: *mut c_void, name: &CStr, status: Status, category: &CStr, message: &str);
    /// The value of a Real variable the version declares itself, if `vr` is one.
    fn own_real<M: Model>(_inst: &mut Instance<M>, _vr: u32) -> Option<f64> {
        None
    }
    /// Why a variable the version declares itself cannot be set, if `vr` is one.
    fn refuse_set<M: Model>(_vr: u32) -> Option<String> {
        None
    }
}

#[cfg(test)]
pub(crate) mod tests {
    //! A version for the core's own tests, and a model whose SetReal of 7
    //! and whose step panic.
    use super::*;
    use crate::api;

    pub struct Test;

    impl Version for Test {
        const TYPES: (&'static str, &'static str) = ("Real", "Integer");
        const ARRAYS: (&'static str, &'static str, &'static str) = ("vr[]", "value[]", "order[]");
        const HANDLE: (&'static str, &'static str) = ("FMUState", "TestState");
        const TOKEN: (&'static str, &'static [u8; 8]) = ("token", b"TESTSTAT");
        const STATES: (State, State) = (State::StepMode, State::Terminated);
        const RESTORABLE: (Allowed, Allowed) = (Allowed::of(&[]), Allowed::of(&[State::StepMode]));
        const SAVES_INITIALIZED: bool = true;
        unsafe fn emit(_: usize, _: *mut c_void, _: &CStr, _: Status, _: &CStr, _: &str) {}
    }

    struct Panicky {
        sets: u32,
    }

    crate::registered!(Test, Panicky);

    impl Model for Panicky {
        const GUID: &'static str = "{panicky}";
        const LOG_CATEGORIES: &'static [&'static str] = &["logAll"];
        type Snapshot = ();
        fn new() -> Self {
            Self { sets: 0 }
        }
        fn snapshot(&self) {}
        fn check_snapshot(_: &(), _: bool) -> Result<(), String> {
            Ok(())
        }
        fn restore(&mut self, _: &()) {}
        fn describe_vr(_: u32) -> Option<(&'static str, &'static str)> {
            None
        }
        fn get_real(&mut self, _: u32) -> Option<f64> {
            Some(0.0)
        }
        fn check_real(&self, _: u32, _: f64, _: Phase) -> Result<(), String> {
            Ok(())
        }
        fn set_real(&mut self, _: u32, value: f64) {
            assert!(value != 7.0, "unlucky value");
            self.sets += 1;
        }
        fn do_step(&mut self, _: f64, _: f64, _: &dyn Log) -> Result<(), String> {
            panic!("no steps here")
        }
    }

    const ANY: Allowed = Allowed::of(&[State::StepMode, State::Terminated]);

    /// A registered instance in step mode.
    fn instance() -> *mut c_void {
        let logger = logger::Logger::new::<Test>(0, std::ptr::null_mut(), "panicky", &["logAll"], false);
        let mut inst = Box::new(Instance::<Panicky>::new(Kind::CoSimulation, logger, None, Default::default()));
        inst.state = State::StepMode;
        registry::register::<Test, Panicky>(inst, "panicky").ok().expect("a free slot")
    }

    /// (setter calls, state) of the instance.
    fn seen(c: *mut c_void) -> (u32, State) {
        let mut seen = None;
        // SAFETY: any pointer is allowed.
        unsafe {
            guard::guarded::<Test, Panicky>(
                c,
                "seen",
                Allowed::of(&[State::StepMode, State::Terminated, State::Fatal]),
                |i| {
                    seen = Some((i.model.sets, i.state));
                    Ok(Status::Ok)
                },
            )
        };
        seen.expect("a live instance")
    }

    fn set(c: *mut c_void, value: f64) -> Status {
        // SAFETY: any `c` is allowed; one value reference and one value.
        unsafe { api::set_real::<Test, Panicky>("set", ANY, c, (&1, 1, &value, 1)) }
    }

    #[test]
    fn a_panic_is_fatal_and_stays_inside() {
        let c = instance();
        assert_eq!(set(c, 1.0), Status::Ok);
        assert_eq!(seen(c), (1, State::StepMode));
        assert_eq!(set(c, 7.0), Status::Fatal);
        assert_eq!(seen(c), (1, State::Fatal));
        // SAFETY: a live instance, freed once.
        unsafe { api::free_instance::<Test, Panicky>("free", c) };
        let c = instance();
        // SAFETY: `c` is a live instance.
        let status = unsafe {
            guard::guarded::<Test, Panicky>(c, "step", ANY, |i| i.step("step", 0.0, 1e-3).map(|_| Status::Ok))
        };
        assert_eq!((status, seen(c).1), (Status::Fatal, State::Fatal));
        // SAFETY: as above.
        unsafe { api::free_instance::<Test, Panicky>("free", c) };
        // Freed: refused, without a crash.
        assert_eq!(set(c, 1.0), Status::Error);
    }

    #[test]
    fn a_call_from_inside_a_call_is_refused_and_an_error_terminates() {
        let c = instance();
        for entry in ["first", "second"] {
            // SAFETY: `c` is a live instance; the inner call re-enters it.
            let inner = unsafe { guard::guarded::<Test, Panicky>(c, "outer", ANY, |_| Ok(set(c, 1.0))) };
            assert_eq!(inner, Status::Error, "{entry}");
            assert_eq!(seen(c), (0, State::StepMode), "{entry}: the refused inner call changed the instance");
        }
        // SAFETY: a live instance.
        let status = unsafe { api::not_declared::<Test, Panicky>("refused", ANY, c, "never") };
        assert_eq!((status, seen(c).1), (Status::Error, State::Terminated));
        // SAFETY: a live instance, freed once.
        unsafe { api::free_instance::<Test, Panicky>("free", c) };
    }
}
