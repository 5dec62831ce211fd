//! The one guarded entry point every export goes through, and the helpers
//! that turn C arguments into safe Rust values.

use super::instance::Instance;
use super::registry::{self, Registered, SlotExt};
use super::state::{Allowed, State};
use super::types::{fmi2Component, fmi2Status, fmi2String};
use std::borrow::Cow;
use std::ffi::CStr;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Run `body` on the instance behind `c`: refuse a component that is not a
/// live instance of this FMU (null, foreign, bogus or freed: see
/// [`registry`]) and one that another call holds, check the state machine,
/// catch panics, and on failure log the reason and move to the Error (or
/// Fatal) state. `body` returns the status on success (OK, Warning,
/// Discard; it logs those itself) or the reason for an fmi2Error.
///
/// # Safety
/// None for `c`, which may be any value; `body` is called with the instance
/// held exclusively.
pub unsafe fn guarded<M: Registered>(
    c: fmi2Component,
    func: &'static str,
    allowed: Allowed,
    body: impl FnOnce(&mut Instance<M>) -> Result<fmi2Status, String>,
) -> fmi2Status {
    let Some(slot) = registry::slot_of::<M>(c) else { return fmi2Status::fmi2Error };
    let held = match slot.try_hold::<M>() {
        Ok(held) => held,
        Err(refusal) => return registry::refused(slot, func, refusal),
    };
    // SAFETY: held by this call; the reference ends before the release.
    let inst = unsafe { slot.instance::<M>(&held) };
    let status = if allowed.kind().is_some_and(|k| k != inst.kind) || !allowed.contains(inst.state) {
        not_allowed(inst, func, allowed)
    } else {
        // The body's error becomes a status inside: a plain status leaves catch_unwind.
        let run = catch_unwind(AssertUnwindSafe(|| match body(&mut *inst) {
            Ok(status) => status,
            Err(reason) => fail(inst, fmi2Status::fmi2Error, &format!("{func}: {reason}")),
        }));
        run.unwrap_or_else(|panic| panicked(inst, func, panic.as_ref()))
    };
    slot.release(held);
    status
}

/// A call the instance's kind or state does not allow: refused, logged.
fn not_allowed<M>(inst: &mut Instance<M>, func: &str, allowed: Allowed) -> fmi2Status {
    let reason = match allowed.kind().filter(|k| *k != inst.kind) {
        Some(kind) => format!("{func}: only for {kind} instances; this one is {}", inst.kind),
        None => format!("{func}: not allowed in state {}", inst.state),
    };
    fail(inst, fmi2Status::fmi2Error, &reason)
}

fn panicked<M>(inst: &mut Instance<M>, func: &str, panic: &(dyn std::any::Any + Send)) -> fmi2Status {
    let what = panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    fail(inst, fmi2Status::fmi2Fatal, &format!("{func}: internal error (panic): {what}"))
}

/// Log `reason` and move to the state that `status` implies.
pub fn fail<M>(inst: &mut Instance<M>, status: fmi2Status, reason: &str) -> fmi2Status {
    inst.state = match (inst.state, status) {
        (State::Fatal, _) | (_, fmi2Status::fmi2Fatal) => State::Fatal,
        _ => State::Error,
    };
    inst.logger.log(status, reason);
    status
}

/// A slice from a C array, refusing NULL when `n > 0`.
///
/// # Safety
/// If non-null, `ptr` must point to `n` valid elements.
pub unsafe fn slice_in<'a, T>(ptr: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() || n > isize::MAX as usize / size_of::<T>().max(1) {
        return Err(bad_array(ptr.is_null(), what, n));
    }
    // SAFETY: non-null, and the caller guarantees n valid elements.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// A mutable slice from a C array, refusing NULL when `n > 0`.
///
/// # Safety
/// If non-null, `ptr` must point to `n` writable elements.
pub unsafe fn slice_out<'a, T>(ptr: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() || n > isize::MAX as usize / size_of::<T>().max(1) {
        return Err(bad_array(ptr.is_null(), what, n));
    }
    // SAFETY: non-null, and the caller guarantees n writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// Why an array argument is refused.
fn bad_array(null: bool, what: &str, n: usize) -> String {
    if null { format!("{what} is NULL but n = {n}") } else { format!("n = {n} is larger than any array") }
}

/// A C string argument as text (invalid UTF-8 replaced); None if NULL.
///
/// # Safety
/// If non-null, `s` must be a NUL-terminated string.
pub unsafe fn str_arg<'a>(s: fmi2String) -> Option<Cow<'a, str>> {
    // SAFETY: non-null and NUL-terminated per the contract.
    (!s.is_null()).then(|| unsafe { CStr::from_ptr(s) }.to_string_lossy())
}

/// Write one value through an out-pointer, refusing NULL.
///
/// # Safety
/// If non-null, `ptr` must be writable.
pub unsafe fn write_out<T>(ptr: *mut T, value: T, what: &str) -> Result<(), String> {
    // SAFETY: non-null and writable per the contract.
    match unsafe { ptr.as_mut() } {
        Some(p) => {
            *p = value;
            Ok(())
        }
        None => Err(format!("{what} is NULL")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::{self as st, Kind};
    use crate::{Logger, Model, Phase};

    /// A model whose SetReal of 7 and whose step panic, and whose setter
    /// counts its calls.
    struct Panicky {
        sets: u32,
    }

    crate::fmi2_registry!(Panicky);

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
        fn do_step(&mut self, _: f64, _: f64, _: &dyn crate::Log) -> Result<(), String> {
            panic!("no steps here")
        }
    }

    /// A registered instance in StepComplete.
    fn instance() -> fmi2Component {
        let logger = Logger::new(None, std::ptr::null_mut(), "panicky", Panicky::LOG_CATEGORIES, false);
        let mut inst = Box::new(Instance::<Panicky>::new(Kind::CoSimulation, logger, None));
        inst.state = State::StepComplete;
        registry::register(inst, None, std::ptr::null_mut(), "panicky").ok().expect("a free slot")
    }

    /// (setter calls, state) of the instance.
    fn seen(c: fmi2Component) -> (u32, State) {
        let slot = registry::slot_of::<Panicky>(c).unwrap();
        let held = slot.try_hold::<Panicky>().ok().unwrap();
        // SAFETY: held; the reference ends before the release.
        let inst = unsafe { slot.instance::<Panicky>(&held) };
        let seen = (inst.model.sets, inst.state);
        slot.release(held);
        seen
    }

    /// fmi2SetReal of one value, as exported.
    fn set(c: fmi2Component, value: f64) -> fmi2Status {
        // SAFETY: any `c` is allowed; one value reference and one value.
        unsafe { crate::api::set_real::<Panicky>(c, &1, 1, &value) }
    }

    #[test]
    fn a_panic_is_fatal_and_stays_inside() {
        let c = instance();
        assert_eq!(set(c, 1.0), fmi2Status::fmi2OK);
        assert_eq!(seen(c), (1, State::StepComplete));
        // The setter panics: fmi2Fatal.
        assert_eq!(set(c, 7.0), fmi2Status::fmi2Fatal);
        assert_eq!(seen(c), (1, State::Fatal));
        // SAFETY: a live instance, freed once.
        unsafe { crate::api::free_instance::<Panicky>(c) };
        // A panic in the step: fmi2Fatal too.
        let c = instance();
        // SAFETY: `c` is a live instance.
        let status = unsafe { guarded::<Panicky>(c, "fmi2DoStep", st::DO_STEP, |i| i.do_step(0.0, 1e-3)) };
        assert_eq!((status, seen(c).1), (fmi2Status::fmi2Fatal, State::Fatal));
        // SAFETY: as above.
        unsafe { crate::api::free_instance::<Panicky>(c) };
        // Freed: refused, without a crash.
        assert_eq!(set(c, 1.0), fmi2Status::fmi2Error);
    }

    #[test]
    fn a_call_from_inside_a_call_is_refused() {
        let c = instance();
        // A first call and a later one.
        for entry in ["first", "second"] {
            // SAFETY: `c` is a live instance; the inner call re-enters it.
            let inner = unsafe { guarded::<Panicky>(c, "fmi2DoStep", st::ANY_BUT_FATAL, |_| Ok(set(c, 1.0))) };
            assert_eq!(inner, fmi2Status::fmi2Error, "{entry}");
            assert_eq!(seen(c), (0, State::StepComplete), "{entry}: the refused inner call changed the instance");
        }
        // SAFETY: a live instance, freed once.
        unsafe { crate::api::free_instance::<Panicky>(c) };
    }
}
