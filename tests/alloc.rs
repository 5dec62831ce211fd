//! The hot path allocates nothing: after the first step at a given h (which
//! computes and caches the discretization), fmi2SetReal, fmi2DoStep,
//! fmi2GetReal, fmi2SetRealInputDerivatives with a first-order-hold step,
//! fmi2GetRealOutputDerivatives, and the Model Exchange calls
//! fmi2SetTime/fmi2SetContinuousStates/fmi2GetDerivatives make no call to
//! the allocator (loggingOn = false).
//!
//! How: this test binary installs a counting `#[global_allocator]` and links
//! the crate as an rlib, so the FMU code runs in this process and uses this
//! allocator. (A cdylib loaded with dlopen would bring its own Rust global
//! allocator, which this one cannot see.) The calls go to the exported
//! `extern "C" fn fmi2…` themselves (`quartercar::fmi2_exports`), with the
//! same C-level arguments a master passes.
//!
//! Counting is per thread (a thread-local switch), so the test harness and
//! tests running in parallel on other threads do not disturb the count.
//! `the_counter_sees_allocations_inside_the_fmu` shows that the count can
//! fail: an allocation inside the counted region, in this file and inside
//! the FMU (a log message built with loggingOn = true), is detected.
//!
//! The logger is a non-variadic function cast to the variadic C type, as in
//! `tests/common` (valid on x86_64 and aarch64 Linux and x86_64 Windows, hence the cfg).
#![cfg(any(
    all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")),
    all(target_os = "windows", target_arch = "x86_64")
))]

use fmi2::types::{
    FMI2_CO_SIMULATION, FMI2_MODEL_EXCHANGE, fmi2CallbackFunctions, fmi2CallbackLogger, fmi2Component, fmi2Status,
    fmi2Type,
};
use quartercar::fmi2_exports as api;
use quartercar::md::{self, RealVar};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::{CString, c_char, c_void};
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};

// ---------------------------------------------------------------------------
// The counting allocator
// ---------------------------------------------------------------------------

/// Forwards to the system allocator and counts every call (alloc,
/// alloc_zeroed, realloc, dealloc) made by a thread whose switch is on.
struct Counting;

thread_local! {
    // const-initialized Cells without destructors: reading them never allocates.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static CALLS: Cell<u64> = const { Cell::new(0) };
}

fn note() {
    // try_with: the allocator may run while thread-locals are torn down.
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            let _ = CALLS.try_with(|n| n.set(n.get() + 1));
        }
    });
}

// SAFETY: every method forwards to `System` with the caller's arguments.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note();
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` and returns its result with the number of allocator calls this
/// thread made meanwhile.
fn allocator_calls<R>(f: impl FnOnce() -> R) -> (R, u64) {
    CALLS.with(|n| n.set(0));
    COUNTING.with(|on| on.set(true));
    let r = f();
    COUNTING.with(|on| on.set(false));
    (r, CALLS.with(Cell::get))
}

/// Allocator calls of `f` on this thread; adds them to `total`.
fn counted<R>(total: &mut u64, f: impl FnOnce() -> R) -> R {
    let (r, n) = allocator_calls(f);
    *total += n;
    r
}

// ---------------------------------------------------------------------------
// An instance driven through quartercar::fmi2_exports
// ---------------------------------------------------------------------------

/// Log calls received (the logger itself does not allocate).
static LOG_CALLS: AtomicUsize = AtomicUsize::new(0);

/// The logger, non-variadic: the FMU always calls it as
/// `logger(env, name, status, category, "%s", text)`.
unsafe extern "C" fn count_log(
    _env: *mut c_void,
    _name: *const c_char,
    _status: fmi2Status,
    _category: *const c_char,
    _format: *const c_char,
    _text: *const c_char,
) {
    LOG_CALLS.fetch_add(1, Ordering::Relaxed);
}

type PlainLogger =
    unsafe extern "C" fn(*mut c_void, *const c_char, fmi2Status, *const c_char, *const c_char, *const c_char);
type VariadicLogger = unsafe extern "C" fn(*mut c_void, *const c_char, fmi2Status, *const c_char, *const c_char, ...);

fn logger() -> fmi2CallbackLogger {
    // SAFETY: both are `extern "C"` function pointers; on x86_64 and aarch64
    // Linux a variadic call with one pointer argument after the fixed ones
    // passes it where this non-variadic callee reads its sixth parameter.
    Some(unsafe { std::mem::transmute::<PlainLogger, VariadicLogger>(count_log as PlainLogger) })
}

const OK: fmi2Status = fmi2Status::fmi2OK;

/// One instance, freed on drop.
struct Fmu(fmi2Component);

impl Fmu {
    /// Instantiated, initialized (CS: StepComplete; ME: continuous-time mode) at t = 0.
    fn new(kind: fmi2Type, logging_on: bool) -> Self {
        Self::new_with(kind, logging_on, |_| {})
    }

    /// As [`Fmu::new`], calling `before_init` on the instantiated component
    /// (to set fixed parameters) before initialization.
    fn new_with(kind: fmi2Type, logging_on: bool, before_init: impl FnOnce(fmi2Component)) -> Self {
        let callbacks = fmi2CallbackFunctions {
            logger: logger(),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let guid = CString::new(md::GUID).unwrap();
        // SAFETY: valid strings and callbacks (the instance copies them).
        let c = unsafe {
            api::fmi2Instantiate(
                c"alloc".as_ptr(),
                kind,
                guid.as_ptr(),
                c"".as_ptr(),
                &callbacks,
                0,
                i32::from(logging_on),
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate returned NULL");
        before_init(c);
        // SAFETY: live instance.
        unsafe {
            assert_eq!(api::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(api::fmi2EnterInitializationMode(c), OK);
            assert_eq!(api::fmi2ExitInitializationMode(c), OK);
            if kind == FMI2_MODEL_EXCHANGE {
                assert_eq!(api::fmi2EnterContinuousTimeMode(c), OK);
            }
        }
        Self(c)
    }

    fn set_real(&self, vr: &[u32], v: &[f64]) -> fmi2Status {
        assert_eq!(vr.len(), v.len());
        // SAFETY: live instance; arrays of equal length.
        unsafe { api::fmi2SetReal(self.0, vr.as_ptr(), vr.len(), v.as_ptr()) }
    }

    fn get_real(&self, vr: &[u32], out: &mut [f64]) -> fmi2Status {
        assert_eq!(vr.len(), out.len());
        // SAFETY: live instance; arrays of equal length.
        unsafe { api::fmi2GetReal(self.0, vr.as_ptr(), vr.len(), out.as_mut_ptr()) }
    }

    fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { api::fmi2DoStep(self.0, t, h, 1) }
    }

    fn set_input_derivatives(&self, vr: &[u32], order: &[i32], v: &[f64]) -> fmi2Status {
        // SAFETY: live instance; arrays of equal length.
        unsafe { api::fmi2SetRealInputDerivatives(self.0, vr.as_ptr(), vr.len(), order.as_ptr(), v.as_ptr()) }
    }

    fn get_output_derivatives(&self, vr: &[u32], order: &[i32], out: &mut [f64]) -> fmi2Status {
        // SAFETY: live instance; arrays of equal length.
        unsafe { api::fmi2GetRealOutputDerivatives(self.0, vr.as_ptr(), vr.len(), order.as_ptr(), out.as_mut_ptr()) }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: created by fmi2Instantiate, freed once.
        unsafe { api::fmi2FreeInstance(self.0) }
    }
}

const ITERATIONS: usize = 10_000;

/// Every Real output of modelDescription.xml.
fn outputs() -> Vec<u32> {
    use quartercar::fmi::Causality;
    RealVar::ALL.iter().filter(|var| var.causality() == Causality::Output).map(|var| var.vr()).collect()
}

/// The outputs with time derivatives (fmi2GetRealOutputDerivatives): the
/// continuous kinematic ones and the road.
fn differentiable_outputs() -> Vec<u32> {
    use quartercar::fmi::Variability;
    let running_metrics =
        [RealVar::rmsBodyAcceleration, RealVar::a_w, RealVar::rmsSuspensionTravel, RealVar::rmsDynamicTireLoad];
    outputs()
        .into_iter()
        .filter(|vr| {
            let var = RealVar::from_vr(*vr).expect("a Real");
            var.variability() == Variability::Continuous && !running_metrics.contains(&var)
        })
        .collect()
}

const INPUTS: [u32; 2] = [RealVar::y_S.vr(), RealVar::F_A.vr()];

/// Changing inputs [y_S, F_A] for iteration k (computed outside the counted calls).
fn inputs(k: usize) -> [f64; 2] {
    let k = k as f64;
    [0.02 * (0.013 * k).sin(), 300.0 * (0.007 * k).cos()]
}

// ---------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------

#[test]
fn co_simulation_step_set_and_get_allocate_nothing() {
    let fmu = Fmu::new(FMI2_CO_SIMULATION, false);
    let outputs = outputs();
    let mut y = vec![0.0; outputs.len()];
    // The first step at each of the two step sizes computes its discretization.
    let (h1, h2) = (1e-3, 5e-4);
    let mut t = 0.0;
    for h in [h1, h2] {
        assert_eq!(fmu.do_step(t, h), OK);
        t += h;
    }
    let (mut set, mut step, mut get, mut ok) = (0, 0, 0, true);
    for k in 0..ITERATIONS {
        let u = inputs(k);
        // Both cached step sizes, alternating irregularly.
        let h = if k % 3 == 0 { h2 } else { h1 };
        ok &= counted(&mut set, || fmu.set_real(&INPUTS, &u)) == OK;
        ok &= counted(&mut step, || fmu.do_step(t, h)) == OK;
        ok &= counted(&mut get, || fmu.get_real(&outputs, &mut y)) == OK;
        t += h;
    }
    assert!(ok, "a call failed");
    assert!(y.iter().all(|v| v.is_finite()) && y[0] != 0.0, "{y:?}");
    assert_eq!(
        (set, step, get),
        (0, 0, 0),
        "allocator calls over {ITERATIONS} iterations (fmi2SetReal, fmi2DoStep, fmi2GetReal)"
    );
}

#[test]
fn first_order_hold_step_allocates_nothing() {
    let fmu = Fmu::new(FMI2_CO_SIMULATION, false);
    let outputs = outputs();
    let mut y = vec![0.0; outputs.len()];
    let differentiable = differentiable_outputs();
    let mut dy = vec![0.0; differentiable.len()];
    let orders1 = vec![1; differentiable.len()];
    let orders2 = vec![2; differentiable.len()];
    let h = 1e-3;
    assert_eq!(fmu.do_step(0.0, h), OK);
    let mut t = h;
    let (mut set, mut set_der, mut step, mut get, mut get_der, mut ok) = (0, 0, 0, 0, 0, true);
    for k in 0..ITERATIONS {
        let u = inputs(k);
        let du = [0.5 * (0.013 * k as f64).cos(), -3.0 * (0.007 * k as f64).sin()];
        ok &= counted(&mut set, || fmu.set_real(&INPUTS, &u)) == OK;
        ok &= counted(&mut set_der, || fmu.set_input_derivatives(&INPUTS, &[1, 1], &du)) == OK;
        ok &= counted(&mut step, || fmu.do_step(t, h)) == OK;
        ok &= counted(&mut get, || fmu.get_real(&outputs, &mut y)) == OK;
        ok &= counted(&mut get_der, || fmu.get_output_derivatives(&differentiable, &orders1, &mut dy)) == OK;
        ok &= counted(&mut get_der, || fmu.get_output_derivatives(&differentiable, &orders2, &mut dy)) == OK;
        t += h;
    }
    assert!(ok, "a call failed");
    assert!(y.iter().chain(&dy).all(|v| v.is_finite()), "{y:?} {dy:?}");
    assert_eq!(differentiable.len(), 12, "the 9 kinematic outputs, y_road, F_B and wheelLoad: {differentiable:?}");
    assert_eq!(
        (set, set_der, step, get, get_der),
        (0, 0, 0, 0, 0),
        "allocator calls over {ITERATIONS} iterations (fmi2SetReal, fmi2SetRealInputDerivatives, fmi2DoStep, \
         fmi2GetReal, fmi2GetRealOutputDerivatives)"
    );
}

#[test]
fn model_exchange_derivatives_allocate_nothing() {
    let fmu = Fmu::new(FMI2_MODEL_EXCHANGE, false);
    assert_eq!(fmu.set_real(&INPUTS, &[0.01, 100.0]), OK);
    let c = fmu.0;
    let (mut set_time, mut set_x, mut get_dx, mut get_x, mut ok) = (0, 0, 0, 0, true);
    let mut dx = [0.0; 4];
    let mut x_out = [0.0; 4];
    for k in 0..ITERATIONS {
        let s = k as f64 * 0.011;
        let x = [0.01 * s.sin(), 0.1 * s.cos(), 0.003 * (2.0 * s).sin(), 0.05 * (3.0 * s).cos()];
        let t = k as f64 * 1e-4;
        // SAFETY: live ME instance in continuous-time mode; arrays of 4.
        unsafe {
            ok &= counted(&mut set_time, || api::fmi2SetTime(c, t)) == OK;
            ok &= counted(&mut set_x, || api::fmi2SetContinuousStates(c, x.as_ptr(), 4)) == OK;
            ok &= counted(&mut get_dx, || api::fmi2GetDerivatives(c, dx.as_mut_ptr(), 4)) == OK;
            ok &= counted(&mut get_dx, || api::fmi2GetDerivatives(c, dx.as_mut_ptr(), 4)) == OK;
            ok &= counted(&mut get_x, || api::fmi2GetContinuousStates(c, x_out.as_mut_ptr(), 4)) == OK;
        }
        ok &= x_out == x;
    }
    assert!(ok, "a call failed or the states did not round-trip");
    assert!(dx.iter().all(|v| v.is_finite()) && dx != [0.0; 4], "{dx:?}");
    assert_eq!(
        (set_time, set_x, get_dx, get_x),
        (0, 0, 0, 0),
        "allocator calls over {ITERATIONS} iterations (fmi2SetTime, fmi2SetContinuousStates, fmi2GetDerivatives, \
         fmi2GetContinuousStates)"
    );
}

/// The nonlinear contact model (tyre lift-off, bump stops, with located
/// switches) and a built-in ISO 8608 road: stepping allocates nothing either.
#[test]
fn contact_model_and_iso_road_steps_allocate_nothing() {
    let set_up = |c: fmi2Component| {
        let (bools, bv) = ([md::BooleanVar::tireLiftOff.vr()], [1]);
        let (reals, rv) = ([RealVar::travelLimit.vr()], [0.03]);
        let (ints, iv) = ([md::IntegerVar::roadType.vr(), md::IntegerVar::roadClass.vr()], [7, 6]);
        // SAFETY: live instance; arrays of equal length.
        unsafe {
            assert_eq!(api::fmi2SetBoolean(c, bools.as_ptr(), 1, bv.as_ptr()), OK);
            assert_eq!(api::fmi2SetReal(c, reals.as_ptr(), 1, rv.as_ptr()), OK);
            assert_eq!(api::fmi2SetInteger(c, ints.as_ptr(), 2, iv.as_ptr()), OK);
        }
    };
    let fmu = Fmu::new_with(FMI2_CO_SIMULATION, false, set_up);
    let outputs = outputs();
    let mut y = vec![0.0; outputs.len()];
    let h = 1e-3;
    assert_eq!(fmu.do_step(0.0, h), OK);
    let mut t = h;
    let (mut set, mut step, mut get, mut ok) = (0, 0, 0, true);
    let mut lifted_off = 0;
    for k in 0..ITERATIONS {
        // Large road and actuator inputs, so the tyre leaves the road and the
        // bump stops engage now and then.
        let u = [0.08 * (0.02 * k as f64).sin(), 6000.0 * (0.011 * k as f64).sin()];
        ok &= counted(&mut set, || fmu.set_real(&INPUTS, &u)) == OK;
        ok &= counted(&mut step, || fmu.do_step(t, h)) == OK;
        ok &= counted(&mut get, || fmu.get_real(&outputs, &mut y)) == OK;
        t += h;
        let mut contact = [1];
        // SAFETY: live instance; arrays of 1.
        unsafe { api::fmi2GetBoolean(fmu.0, [md::BooleanVar::contact.vr()].as_ptr(), 1, contact.as_mut_ptr()) };
        lifted_off += usize::from(contact[0] == 0);
    }
    assert!(ok, "a call failed");
    assert!(lifted_off > 0, "the tyre never left the road: the nonlinear path was not exercised");
    assert_eq!(
        (set, step, get),
        (0, 0, 0),
        "allocator calls over {ITERATIONS} iterations (fmi2SetReal, fmi2DoStep, fmi2GetReal)"
    );
}

/// The counter is not blind: an allocation in the counted region is seen,
/// both in this file and inside the FMU's code.
#[test]
fn the_counter_sees_allocations_inside_the_fmu() {
    let (b, n) = allocator_calls(|| black_box(Box::new(black_box(7_u64))));
    assert_eq!(*b, 7);
    assert_eq!(n, 1, "a Box::new in the counted region must count once");
    drop(b);

    // With loggingOn = true, a step at a new h logs "new step size ...":
    // the message is built with format! inside the FMU, through this
    // binary's allocator.
    let fmu = Fmu::new(FMI2_CO_SIMULATION, true);
    let before = LOG_CALLS.load(Ordering::Relaxed);
    let (status, n) = allocator_calls(|| fmu.do_step(0.0, 1e-3));
    assert_eq!(status, OK);
    assert!(LOG_CALLS.load(Ordering::Relaxed) > before, "the new-h step was not logged");
    assert!(n > 0, "the log message built inside the FMU was not counted");

    // A refused call builds its error message: counted as well.
    let (status, n) = allocator_calls(|| fmu.do_step(123.0, 1e-3));
    assert_eq!(status, fmi2Status::fmi2Error);
    assert!(n > 0, "the error message built inside the FMU was not counted");
}

/// For the record (not a requirement): the first step at a new h with
/// loggingOn = false, which computes the discretization (one expm).
#[test]
fn first_step_at_a_new_h_is_reported() {
    let fmu = Fmu::new(FMI2_CO_SIMULATION, false);
    let (status, n) = allocator_calls(|| fmu.do_step(0.0, 1e-3));
    assert_eq!(status, OK);
    eprintln!("first fmi2DoStep at a new h (loggingOn = false): {n} allocator calls");
}
