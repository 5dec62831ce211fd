//! fmi2FreeInstance / fmi3FreeInstance free the FMU states a master never
//! freed (the states of fmi2GetFMUstate / fmi3GetFMUState and of the
//! deserialization): an instance's whole life, forgotten states included,
//! leaves not one byte allocated behind.
//!
//! How: this binary installs a `#[global_allocator]` that keeps the bytes
//! live per thread (allocated minus freed, a thread-local switch), and links
//! the crate as an rlib, so the FMU code runs in this process on this
//! allocator (see tests/alloc.rs). The calls go to the exported `extern "C"`
//! functions themselves (`quartercar::fmi2_exports`, `quartercar::fmi3_exports`).
//! One-time allocations of the process (the registries' tables) are
//! made by a first life that is not counted; every later life must come out
//! at exactly 0 bytes. `the_count_sees_forgotten_states` shows that the count
//! fails where a state is left: the same life without the instance's free.
//!
//! The FMI 2.0 logger is a non-variadic function cast to the variadic C
//! type, as in tests/alloc.rs (valid on x86_64 and aarch64 Linux and x86_64
//! Windows, hence the cfg).
#![cfg(any(
    all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")),
    all(target_os = "windows", target_arch = "x86_64")
))]

use fmi2::types::{
    FMI2_CO_SIMULATION, FMI2_MODEL_EXCHANGE, fmi2CallbackFunctions, fmi2CallbackLogger, fmi2Component, fmi2Status,
    fmi2Type,
};
use quartercar::fmi2_exports as api2;
use quartercar::md;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::{CString, c_char, c_void};
use std::ptr::null_mut;

// ---------------------------------------------------------------------------
// The allocator: live bytes of this thread while the switch is on
// ---------------------------------------------------------------------------

struct Live;

thread_local! {
    // const-initialized Cells without destructors: reading them never allocates.
    static ON: Cell<bool> = const { Cell::new(false) };
    static BYTES: Cell<i64> = const { Cell::new(0) };
}

fn add(n: i64) {
    // try_with: the allocator may run while thread-locals are torn down.
    let _ = ON.try_with(|on| {
        if on.get() {
            let _ = BYTES.try_with(|b| b.set(b.get() + n));
        }
    });
}

fn size(layout: Layout) -> i64 {
    i64::try_from(layout.size()).unwrap_or(i64::MAX)
}

// SAFETY: every method forwards to `System` with the caller's arguments.
unsafe impl GlobalAlloc for Live {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            add(size(layout));
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            add(size(layout));
        }
        p
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            add(i64::try_from(new_size).unwrap_or(i64::MAX) - size(layout));
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        add(-size(layout));
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Live = Live;

/// Runs `f`; its result and the bytes this thread allocated meanwhile and
/// did not free.
fn live_bytes<R>(f: impl FnOnce() -> R) -> (R, i64) {
    BYTES.with(|b| b.set(0));
    ON.with(|on| on.set(true));
    let r = f();
    ON.with(|on| on.set(false));
    (r, BYTES.with(Cell::get))
}

// ---------------------------------------------------------------------------
// FMI 2.0
// ---------------------------------------------------------------------------

type PlainLogger =
    unsafe extern "C" fn(*mut c_void, *const c_char, fmi2Status, *const c_char, *const c_char, *const c_char);
type VariadicLogger = unsafe extern "C" fn(*mut c_void, *const c_char, fmi2Status, *const c_char, *const c_char, ...);

unsafe extern "C" fn quiet2(
    _: *mut c_void,
    _: *const c_char,
    _: fmi2Status,
    _: *const c_char,
    _: *const c_char,
    _: *const c_char,
) {
}

fn logger2() -> fmi2CallbackLogger {
    // SAFETY: both are `extern "C"` function pointers; on x86_64 and aarch64
    // Linux a variadic call with one pointer argument after the fixed ones
    // passes it where this non-variadic callee reads its sixth parameter.
    Some(unsafe { std::mem::transmute::<PlainLogger, VariadicLogger>(quiet2 as PlainLogger) })
}

const OK2: fmi2Status = fmi2Status::fmi2OK;

/// An initialized FMI 2.0 instance that stepped (CS) or moved in time (ME),
/// with `n` states of fmi2GetFMUstate and one of fmi2DeSerializeFMUstate,
/// none of them freed. Returns the instance (still live) and the states.
fn forgetful_life2(kind: fmi2Type, n: usize) -> (fmi2Component, Vec<*mut c_void>) {
    let callbacks = fmi2CallbackFunctions {
        logger: logger2(),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let guid = CString::new(md::GUID).unwrap();
    // SAFETY: valid strings and callbacks (the instance copies them); every
    // other pointer points to a live local of the right size.
    unsafe {
        let c = api2::fmi2Instantiate(c"forgetful".as_ptr(), kind, guid.as_ptr(), c"".as_ptr(), &callbacks, 0, 1);
        assert!(!c.is_null());
        assert_eq!(api2::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK2);
        assert_eq!(api2::fmi2EnterInitializationMode(c), OK2);
        assert_eq!(api2::fmi2ExitInitializationMode(c), OK2);
        let mut states = Vec::new();
        for k in 0..n {
            if kind == FMI2_CO_SIMULATION {
                assert_eq!(api2::fmi2DoStep(c, k as f64 * 1e-3, 1e-3, 1), OK2);
            }
            let mut s = null_mut();
            assert_eq!(api2::fmi2GetFMUstate(c, &mut s), OK2);
            states.push(s);
        }
        let mut size = 0;
        assert_eq!(api2::fmi2SerializedFMUstateSize(c, states[0], &mut size), OK2);
        let mut bytes = vec![0u8; size];
        assert_eq!(api2::fmi2SerializeFMUstate(c, states[0], bytes.as_mut_ptr().cast(), size), OK2);
        let mut s = null_mut();
        assert_eq!(api2::fmi2DeSerializeFMUstate(c, bytes.as_ptr().cast(), size, &mut s), OK2);
        states.push(s);
        (c, states)
    }
}

fn free2(c: fmi2Component) {
    // SAFETY: a live instance of this FMU.
    unsafe { api2::fmi2FreeInstance(c) }
}

// ---------------------------------------------------------------------------
// FMI 3.0
// ---------------------------------------------------------------------------

use fmi3::types::{fmi3Instance, fmi3Status};
use quartercar::fmi3_exports as api3;

unsafe extern "C" fn quiet3(_: *mut c_void, _: fmi3Status, _: *const c_char, _: *const c_char) {}

const OK3: fmi3Status = fmi3Status::fmi3OK;

/// As [`forgetful_life2`] through the FMI 3.0 functions (`me`: Model
/// Exchange, else Co-Simulation).
fn forgetful_life3(me: bool, n: usize) -> (fmi3Instance, Vec<*mut c_void>) {
    let token = CString::new(md::GUID).unwrap();
    let name = c"forgetful".as_ptr();
    // SAFETY: valid strings and callback; every other pointer points to a
    // live local of the right size.
    unsafe {
        let c = if me {
            api3::fmi3InstantiateModelExchange(name, token.as_ptr(), c"".as_ptr(), 0, 1, null_mut(), Some(quiet3))
        } else {
            api3::fmi3InstantiateCoSimulation(
                name,
                token.as_ptr(),
                c"".as_ptr(),
                0,
                1,
                0,
                0,
                std::ptr::null(),
                0,
                null_mut(),
                Some(quiet3),
                None,
            )
        };
        assert!(!c.is_null());
        assert_eq!(api3::fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0), OK3);
        assert_eq!(api3::fmi3ExitInitializationMode(c), OK3);
        let mut states = Vec::new();
        for k in 0..n {
            if !me {
                let (mut event, mut terminate, mut early, mut last) = (0, 0, 0, 0.0);
                let t = k as f64 * 1e-3;
                let s = api3::fmi3DoStep(c, t, 1e-3, 1, &mut event, &mut terminate, &mut early, &mut last);
                assert_eq!(s, OK3);
            }
            let mut s = null_mut();
            assert_eq!(api3::fmi3GetFMUState(c, &mut s), OK3);
            states.push(s);
        }
        let mut size = 0;
        assert_eq!(api3::fmi3SerializedFMUStateSize(c, states[0], &mut size), OK3);
        let mut bytes = vec![0u8; size];
        assert_eq!(api3::fmi3SerializeFMUState(c, states[0], bytes.as_mut_ptr(), size), OK3);
        let mut s = null_mut();
        assert_eq!(api3::fmi3DeserializeFMUState(c, bytes.as_ptr(), size, &mut s), OK3);
        states.push(s);
        (c, states)
    }
}

fn free3(c: fmi3Instance) {
    // SAFETY: a live instance of this FMU.
    unsafe { api3::fmi3FreeInstance(c) }
}

// ---------------------------------------------------------------------------
// The tests
// ---------------------------------------------------------------------------

/// One life of each interface in each version, forgotten states freed with
/// the instance: the bytes left, by life.
fn lives(n: usize) -> [(&'static str, i64); 4] {
    [
        ("FMI 2.0 CS", live_bytes(|| free2(forgetful_life2(FMI2_CO_SIMULATION, n).0)).1),
        ("FMI 2.0 ME", live_bytes(|| free2(forgetful_life2(FMI2_MODEL_EXCHANGE, n).0)).1),
        ("FMI 3.0 CS", live_bytes(|| free3(forgetful_life3(false, n).0)).1),
        ("FMI 3.0 ME", live_bytes(|| free3(forgetful_life3(true, n).0)).1),
    ]
}

/// The tests share the FMU's registries, whose tables grow with the states
/// alive at once: they run one at a time.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn free_instance_frees_every_state_the_master_forgot() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    // The process's one-time allocations (the registries' tables, up to the
    // largest number of states used below), not counted.
    let _ = lives(64);
    for n in [1, 6, 64, 3] {
        for (what, left) in lives(n) {
            assert_eq!(left, 0, "{what}: {n} + 1 forgotten states: {left} bytes left after the instance was freed");
        }
    }
}

#[test]
fn the_count_sees_forgotten_states() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let _ = lives(64);
    // The same lives without the instance's free: the instance and its
    // states stay, and the count grows with the number of states.
    let left = |n: usize| {
        let (c2, b2) = live_bytes(|| forgetful_life2(FMI2_CO_SIMULATION, n).0);
        let (c3, b3) = live_bytes(|| forgetful_life3(false, n).0);
        free2(c2);
        free3(c3);
        (b2, b3)
    };
    let (one2, one3) = left(1);
    let (many2, many3) = left(40);
    assert!(one2 > 0 && one3 > 0, "a live instance holds memory: {one2}, {one3} bytes");
    // 39 more states, each a Snapshot at least.
    let state = std::mem::size_of::<quartercar::quartercar::Snapshot>() as i64;
    assert!(many2 - one2 >= 39 * state, "FMI 2.0: 39 more states hold {} bytes (a Snapshot is {state})", many2 - one2);
    assert!(many3 - one3 >= 39 * state, "FMI 3.0: 39 more states hold {} bytes (a Snapshot is {state})", many3 - one3);
    // And freed with the instance, nothing is left.
    for (what, left) in lives(40) {
        assert_eq!(left, 0, "{what}");
    }
}
