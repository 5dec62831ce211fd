//! The one guarded entry point every export goes through, and the helpers
//! that turn C arguments into safe Rust values.

use super::instance::Instance;
use super::registry::{self, Registered, SlotExt};
use super::state::{Allowed, State};
use super::types::{fmi3Instance, fmi3Status, fmi3String};
use std::borrow::Cow;
use std::ffi::CStr;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Run `body` on the instance behind `instance`: refuse a pointer that is
/// not a live instance of this FMU (null, foreign, bogus or freed: see
/// [`registry`]) and one that another call holds, check the state machine,
/// catch panics, and on failure log the reason and move to Terminated
/// (fmi3Error) or Fatal. `body` returns the status on success (OK, Warning,
/// Discard; it logs those itself) or the reason for an fmi3Error.
///
/// A call made from inside the importer's intermediate-update callback
/// (the instance is then held by fmi3DoStep) is refused with fmi3Error
/// before the instance is touched: no variable is an intermediate variable.
///
/// # Safety
/// None for `instance`, which may be any value; `body` is called with the
/// instance held exclusively.
pub unsafe fn guarded<M: Registered>(
    instance: fmi3Instance,
    func: &'static str,
    allowed: Allowed,
    body: impl FnOnce(&mut Instance<M>) -> Result<fmi3Status, String>,
) -> fmi3Status {
    let Some(slot) = registry::slot_of::<M>(instance) else { return fmi3Status::fmi3Error };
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
            Err(reason) => fail(inst, fmi3Status::fmi3Error, &format!("{func}: {reason}")),
        }));
        run.unwrap_or_else(|panic| panicked(inst, func, panic.as_ref()))
    };
    slot.release(held);
    status
}

/// A call the instance's kind or state does not allow: refused, logged.
fn not_allowed<M>(inst: &mut Instance<M>, func: &str, allowed: Allowed) -> fmi3Status {
    let reason = match allowed.kind().filter(|k| *k != inst.kind) {
        Some(kind) => format!("{func}: only for {kind} instances; this one is {}", inst.kind),
        None => format!("{func}: not allowed in state {}", inst.state),
    };
    fail(inst, fmi3Status::fmi3Error, &reason)
}

fn panicked<M>(inst: &mut Instance<M>, func: &str, panic: &(dyn std::any::Any + Send)) -> fmi3Status {
    let what = panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    fail(inst, fmi3Status::fmi3Fatal, &format!("{func}: internal error (panic): {what}"))
}

/// Log `reason` and move to the state that `status` implies: Terminated
/// after fmi3Error (FMI 3.0 section 2.3.1), Fatal after fmi3Fatal.
pub fn fail<M>(inst: &mut Instance<M>, status: fmi3Status, reason: &str) -> fmi3Status {
    inst.state = match (inst.state, status) {
        (State::Fatal, _) | (_, fmi3Status::fmi3Fatal) => State::Fatal,
        _ => State::Terminated,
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

fn bad_array(null: bool, what: &str, n: usize) -> String {
    if null { format!("{what} is NULL but n = {n}") } else { format!("n = {n} is larger than any array") }
}

/// `nValues` must equal `nValueReferences` (every variable is a scalar).
pub fn check_counts(n_vr: usize, n_values: usize) -> Result<(), String> {
    if n_vr == n_values {
        Ok(())
    } else {
        Err(format!("nValues = {n_values} but nValueReferences = {n_vr}; every variable of this FMU is a scalar"))
    }
}

/// A C string argument as text (invalid UTF-8 replaced); None if NULL.
///
/// # Safety
/// If non-null, `s` must be a NUL-terminated string.
pub unsafe fn str_arg<'a>(s: fmi3String) -> Option<Cow<'a, str>> {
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
