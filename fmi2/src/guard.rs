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
    let status = run(unsafe { slot.instance::<M>(&held) }, func, allowed, body);
    slot.release(held);
    status
}

/// [`guarded`] on the held instance.
#[inline(always)]
fn run<M: Registered>(
    inst: &mut Instance<M>,
    func: &'static str,
    allowed: Allowed,
    body: impl FnOnce(&mut Instance<M>) -> Result<fmi2Status, String>,
) -> fmi2Status {
    if let Some(kind) = allowed.kind().filter(|k| *k != inst.kind) {
        return wrong_kind(inst, func, kind);
    }
    if !allowed.contains(inst.state) {
        return wrong_state(inst, func);
    }
    // The status leaves catch_unwind as a plain status: a Result there is
    // returned through memory, and the caller read its 4-byte status back
    // as 8 bytes (a load that is not store-forwarded: a stall per call).
    let result = catch_unwind(AssertUnwindSafe(|| match body(&mut *inst) {
        Ok(status) => status,
        Err(reason) => refused(inst, func, &reason),
    }));
    result.unwrap_or_else(|panic| panicked(inst, func, panic.as_ref()))
}

/// A fast path under the guard of [`guarded`]: `fast` runs (with the same
/// pointer, kind and state checks, and under catch_unwind too) and either
/// finishes the call (`Some`) or declines (`None`: nothing refused, nothing
/// logged), and the caller takes its full path. The caller makes that full
/// path a call out of line, so a fast path that calls nothing saves no
/// registers for it.
///
/// # Safety
/// As for [`guarded`].
#[inline(always)]
pub unsafe fn guarded_fast<M: Registered>(
    c: fmi2Component,
    func: &'static str,
    allowed: Allowed,
    fast: impl FnOnce(&mut Instance<M>) -> Option<fmi2Status>,
) -> Option<fmi2Status> {
    let slot = registry::slot_of::<M>(c)?;
    let held = slot.try_hold::<M>().ok()?;
    // SAFETY: held by this call; the reference ends before the release.
    let done = run_fast(unsafe { slot.instance::<M>(&held) }, func, allowed, fast);
    slot.release(held);
    done
}

/// [`guarded_fast`] on the thread the instance's slot is biased to, and
/// None on any other (as for a declining `fast`): with no call but to
/// `fast`, so the caller's fast path needs no frame; its out-of-line path
/// takes [`guarded_fast`] or [`guarded`].
///
/// # Safety
/// As for [`guarded`].
#[inline(always)]
pub unsafe fn guarded_biased<M: Registered>(
    c: fmi2Component,
    func: &'static str,
    allowed: Allowed,
    fast: impl FnOnce(&mut Instance<M>) -> Option<fmi2Status>,
) -> Option<fmi2Status> {
    let slot = registry::slot_of::<M>(c)?;
    let held = slot.try_hold_biased::<M>()?;
    // SAFETY: held by this call; the reference ends before the release.
    let done = run_fast(unsafe { slot.instance::<M>(&held) }, func, allowed, fast);
    slot.release_biased(held);
    done
}

/// `fast` on a held instance, if its kind and state allow the call.
#[inline(always)]
fn run_fast<M: Registered>(
    inst: &mut Instance<M>,
    func: &'static str,
    allowed: Allowed,
    fast: impl FnOnce(&mut Instance<M>) -> Option<fmi2Status>,
) -> Option<fmi2Status> {
    if !(allowed.kind().is_none_or(|k| k == inst.kind) && allowed.contains(inst.state)) {
        return None;
    }
    match catch_unwind(AssertUnwindSafe(|| fast(&mut *inst))) {
        Ok(done) => done,
        Err(panic) => Some(panicked(inst, func, panic.as_ref())),
    }
}

/// Whether two arrays of `n` elements, one of `A` and one of `B`, may be
/// taken as slices (both non-null when `n > 0`): one test for the pair,
/// the fast paths' version of [`slice_in`] and [`slice_out`].
#[inline(always)]
pub fn arrays_ok<A, B>(a: *const A, b: *const B, n: usize) -> bool {
    let max = isize::MAX as usize / size_of::<A>().max(size_of::<B>()).max(1);
    n == 0 || !(a.is_null() | b.is_null() | (n > max))
}

/// A slice of `n` elements at `p`, which [`arrays_ok`] accepted.
///
/// # Safety
/// `p` must point to `n` valid elements if `n > 0`.
#[inline(always)]
pub unsafe fn array_in<'a, T>(p: *const T, n: usize) -> &'a [T] {
    // SAFETY: the caller's contract; an empty slice needs a dangling pointer, not `p`.
    if n == 0 { &[] } else { unsafe { std::slice::from_raw_parts(p, n) } }
}

/// A mutable slice of `n` elements at `p`, which [`arrays_ok`] accepted.
///
/// # Safety
/// `p` must point to `n` writable elements if `n > 0`.
#[inline(always)]
pub unsafe fn array_out<'a, T>(p: *mut T, n: usize) -> &'a mut [T] {
    // SAFETY: the caller's contract.
    if n == 0 { &mut [] } else { unsafe { std::slice::from_raw_parts_mut(p, n) } }
}

// The refusals, out of line and cold: every export inlines `guarded`, and
// its fast path should not carry their formatting.

#[cold]
#[inline(never)]
fn wrong_kind<M>(inst: &mut Instance<M>, func: &str, kind: super::state::Kind) -> fmi2Status {
    let reason = format!("{func}: only for {kind} instances; this one is {}", inst.kind);
    fail(inst, fmi2Status::fmi2Error, &reason)
}

#[cold]
#[inline(never)]
fn wrong_state<M>(inst: &mut Instance<M>, func: &str) -> fmi2Status {
    let reason = format!("{func}: not allowed in state {}", inst.state);
    fail(inst, fmi2Status::fmi2Error, &reason)
}

#[cold]
#[inline(never)]
fn refused<M>(inst: &mut Instance<M>, func: &str, reason: &str) -> fmi2Status {
    fail(inst, fmi2Status::fmi2Error, &format!("{func}: {reason}"))
}

#[cold]
#[inline(never)]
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
    // SAFETY: the caller's contract.
    unsafe { try_slice_in(ptr, n) }.ok_or_else(|| bad_array(ptr.is_null(), what, n))
}

/// [`slice_in`] without the reason, for fast paths (None: refused).
///
/// # Safety
/// If non-null, `ptr` must point to `n` valid elements.
#[inline(always)]
pub unsafe fn try_slice_in<'a, T>(ptr: *const T, n: usize) -> Option<&'a [T]> {
    // SAFETY: accepted by `arrays_ok`; the caller guarantees n valid elements.
    arrays_ok(ptr, ptr, n).then(|| unsafe { array_in(ptr, n) })
}

/// A mutable slice from a C array, refusing NULL when `n > 0`.
///
/// # Safety
/// If non-null, `ptr` must point to `n` writable elements.
pub unsafe fn slice_out<'a, T>(ptr: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    // SAFETY: the caller's contract.
    unsafe { try_slice_out(ptr, n) }.ok_or_else(|| bad_array(ptr.is_null(), what, n))
}

/// [`slice_out`] without the reason, for fast paths (None: refused).
///
/// # Safety
/// If non-null, `ptr` must point to `n` writable elements.
#[inline(always)]
pub unsafe fn try_slice_out<'a, T>(ptr: *mut T, n: usize) -> Option<&'a mut [T]> {
    // SAFETY: accepted by `arrays_ok`; the caller guarantees n writable elements.
    arrays_ok(ptr, ptr, n).then(|| unsafe { array_out(ptr, n) })
}

/// Why an array argument is refused (out of line: the common case is fine).
#[cold]
#[inline(never)]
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

    /// A model whose input fast path and step panic, and whose full path
    /// counts its calls.
    struct Panicky {
        full_path_sets: u32,
    }

    crate::fmi2_registry!(Panicky);

    impl Model for Panicky {
        const GUID: &'static str = "{panicky}";
        const LOG_CATEGORIES: &'static [&'static str] = &["logAll"];
        type Snapshot = ();
        fn new() -> Self {
            Self { full_path_sets: 0 }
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
            self.full_path_sets += 1;
        }
        fn set_inputs(&mut self, _: &[u32], values: &[f64]) -> bool {
            assert!(values.first() != Some(&13.0), "unlucky input");
            false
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

    /// (full-path calls, state) of the instance.
    fn seen(c: fmi2Component) -> (u32, State) {
        let slot = registry::slot_of::<Panicky>(c).unwrap();
        let held = slot.try_hold::<Panicky>().ok().unwrap();
        // SAFETY: held; the reference ends before the release.
        let inst = unsafe { slot.instance::<Panicky>(&held) };
        let seen = (inst.model.full_path_sets, inst.state);
        slot.release(held);
        seen
    }

    /// fmi2SetReal of one input, as exported: the biased fast path, the
    /// fast path from any thread, then the full path.
    fn set(c: fmi2Component, value: f64) -> fmi2Status {
        // SAFETY: any `c` is allowed; one value reference and one value.
        unsafe { crate::api::set_real::<Panicky>(c, &1, 1, &value) }
    }

    #[test]
    fn a_panic_in_either_path_is_fatal_and_stays_inside() {
        // The fast path declines: the full path runs, once.
        let c = instance();
        assert_eq!(set(c, 1.0), fmi2Status::fmi2OK);
        assert_eq!(seen(c), (1, State::StepComplete));
        // The fast path panics: fmi2Fatal, the full path does not run.
        assert_eq!(set(c, 13.0), fmi2Status::fmi2Fatal);
        assert_eq!(seen(c), (1, State::Fatal));
        // SAFETY: a live instance, freed once.
        unsafe { crate::api::free_instance::<Panicky>(c) };
        // The fast path declines and the full path behind it panics: fmi2Fatal.
        let c = instance();
        assert_eq!(set(c, 7.0), fmi2Status::fmi2Fatal);
        assert_eq!(seen(c), (0, State::Fatal));
        // SAFETY: as above.
        unsafe { crate::api::free_instance::<Panicky>(c) };
        // A panic in the full path of plain `guarded` (the step): fmi2Fatal too.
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
        // Entered by the swap (a new slot), then by the bias to this thread.
        for entry in ["swapped", "biased"] {
            // SAFETY: `c` is a live instance; the inner call re-enters it.
            let inner = unsafe { guarded::<Panicky>(c, "fmi2DoStep", st::ANY_BUT_FATAL, |_| Ok(set(c, 1.0))) };
            assert_eq!(inner, fmi2Status::fmi2Error, "{entry}");
            assert_eq!(seen(c), (0, State::StepComplete), "{entry}: the refused inner call changed the instance");
        }
        // SAFETY: a live instance, freed once.
        unsafe { crate::api::free_instance::<Panicky>(c) };
    }
}
