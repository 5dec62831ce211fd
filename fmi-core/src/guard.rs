//! The one guarded entry point every export goes through, and the helpers
//! that turn C arguments into safe Rust values.

use crate::registry::{self, Registered};
use crate::{Allowed, Instance, State, Status, Version};
use std::borrow::Cow;
use std::ffi::{CStr, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Run `body` on the instance behind `c`: refuse a pointer that is not a
/// live instance of this FMU and version (null, foreign, bogus or freed:
/// see [`registry`]) and one that another call holds (another thread, or a
/// callback of the master re-entering), check the state machine, catch
/// panics, and on failure log the reason and move to the version's error
/// state ([`Version::STATES`]) or Fatal. `body` returns the status on
/// success (OK, Warning, Discard; it logs those itself) or the reason for
/// an Error.
///
/// # Safety
/// None for `c`, which may be any value; `body` is called with the instance
/// held exclusively.
pub unsafe fn guarded<V: Version, M: Registered<V>>(
    c: *mut c_void,
    func: &'static str,
    allowed: Allowed,
    body: impl FnOnce(&mut Instance<M>) -> Result<Status, String>,
) -> Status {
    let Some(slot) = M::registry().slot_of(c) else { return Status::Error };
    let held = match slot.try_enter() {
        Ok(held) => held,
        Err(refusal) => return registry::refused::<V>(slot, func, refusal),
    };
    // SAFETY: held by this call, a slot of M's registry; the reference ends before the release.
    let inst = unsafe { registry::instance::<M>(&held) };
    let status = if allowed.kind().is_some_and(|k| k != inst.kind) || !allowed.contains(inst.state) {
        let reason = match allowed.kind().filter(|k| *k != inst.kind) {
            Some(kind) => format!("{func}: only for {kind} instances; this one is {}", inst.kind),
            None => format!("{func}: not allowed in state {}", inst.state),
        };
        fail::<V, M>(inst, Status::Error, &reason)
    } else {
        // The body's error becomes a status inside: a plain status leaves catch_unwind.
        let run = catch_unwind(AssertUnwindSafe(|| match body(&mut *inst) {
            Ok(status) => status,
            Err(reason) => fail::<V, M>(inst, Status::Error, &format!("{func}: {reason}")),
        }));
        run.unwrap_or_else(|panic| {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            fail::<V, M>(inst, Status::Fatal, &format!("{func}: internal error (panic): {what}"))
        })
    };
    slot.release(held);
    status
}

/// Log `reason` and move to the state that `status` implies.
pub fn fail<V: Version, M>(inst: &mut Instance<M>, status: Status, reason: &str) -> Status {
    inst.state = match (inst.state, status) {
        (State::Fatal, _) | (_, Status::Fatal) => State::Fatal,
        _ => V::STATES.1,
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
pub unsafe fn str_arg<'a>(s: *const c_char) -> Option<Cow<'a, str>> {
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
