//! The importers' own mistakes, through the C ABI of both FMUs' binaries
//! (QuarterCar: `$QUARTERCAR_SO`, Skyhook: `$SKYHOOK_SO`; without them the
//! libraries of this test's profile, built first): invalid FMU-state
//! handles, states of other instances and of the other FMU, states the master
//! never frees, calls on freed or bogus instance pointers, and two calls in
//! one instance at once (from two threads, or re-entering from the logger).
//!
//! Each case runs in a child process (this executable, re-run with the
//! case's own test as its only test and `ROBUSTNESS_CASE` and
//! `ROBUSTNESS_LIB` set), so a crash of the FMU is a failed test with the
//! child's output, not an aborted harness. The child's last line is
//! `robustness case <name> passed`; the parent checks it, that the child's
//! harness ran one test, and the exit status. docs/robustness.md lists what
//! is caught and what is not.
//!
//! `scripts/valgrind.sh robustness` runs the `forgotten_states` case under
//! valgrind (no definitely or indirectly lost bytes).
//!
//! Only on targets where the non-variadic capturing logger receives the
//! variadic argument correctly (x86_64 and aarch64 Linux).
#![cfg(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")))]

use libloading::Library;
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::ptr::{null, null_mut};
use std::sync::Mutex;
use std::sync::mpsc;

type C = *mut c_void;
type S = c_int;
type Str = *const c_char;
type State = *mut c_void;

const OK: S = 0;
const WARNING: S = 1;
const ERROR: S = 3;
const CO_SIMULATION: c_int = 1;
const LAST_SUCCESSFUL_TIME: c_int = 2;
/// The FMI 3.0 value reference of `time`.
const TIME_VR: u32 = 0;

// ---------------------------------------------------------------------------
// The libraries (FMI 2.0 and FMI 3.0 exports of one binary) and a capturing logger
// ---------------------------------------------------------------------------

/// The non-variadic FMI 2.0 logger (see tests/common: on x86_64 and aarch64
/// Linux it receives the one "%s" argument in the register a variadic callee reads).
type LoggerFn = unsafe extern "C" fn(*mut c_void, Str, S, Str, Str, Str);

#[repr(C)]
struct Callbacks {
    logger: Option<LoggerFn>,
    allocate_memory: *const c_void,
    free_memory: *const c_void,
    step_finished: *const c_void,
    component_environment: *mut c_void,
}

/// Run once, on the next message an instance logs.
type Hook = Box<dyn FnOnce(&str) + Send>;

/// What an instance logged, and a hook for the next message.
#[derive(Default)]
struct Log {
    messages: Mutex<Vec<String>>,
    hook: Mutex<Option<Hook>>,
}

impl Log {
    fn all(&self) -> Vec<String> {
        self.messages.lock().unwrap().clone()
    }
    fn contains(&self, needle: &str) -> bool {
        self.all().iter().any(|m| m.contains(needle))
    }
    fn clear(&self) {
        self.messages.lock().unwrap().clear();
    }
    /// Record a message and run the hook, if any.
    ///
    /// # Safety
    /// `env` is a live Log; `text` null or NUL-terminated.
    unsafe fn record(env: *mut c_void, text: Str) {
        // SAFETY: env is the Log of the instance, alive while the instance is.
        let log = unsafe { &*env.cast::<Log>() };
        let text = if text.is_null() {
            String::new()
        } else {
            // SAFETY: the FMU passes a NUL-terminated message.
            unsafe { CStr::from_ptr(text) }.to_string_lossy().into_owned()
        };
        log.messages.lock().unwrap().push(text.clone());
        // Taken out before it runs, so another thread's message does not wait for it.
        let hook = log.hook.lock().unwrap().take();
        if let Some(hook) = hook {
            hook(&text);
        }
    }
}

unsafe extern "C" fn logger(env: *mut c_void, _name: Str, _status: S, _category: Str, _format: Str, text: Str) {
    // SAFETY: as for Log::record.
    unsafe { Log::record(env, text) }
}

unsafe extern "C" fn logger3(env: *mut c_void, _status: S, _category: Str, text: Str) {
    // SAFETY: as for Log::record.
    unsafe { Log::record(env, text) }
}

macro_rules! api {
    ($lib:ident, $($field:ident = $name:literal : $ty:ty;)*) => {
        /// The functions of one FMI version of one FMU binary.
        struct $lib {
            path: PathBuf,
            guid: CString,
            _lib: Library,
            $($field: $ty,)*
        }
        impl $lib {
            fn load(path: &Path, guid: &str) -> $lib {
                // SAFETY: loading runs the library's initialisers; the FMU defines none of its own.
                let lib = unsafe { Library::new(path) }.unwrap_or_else(|e| panic!("cannot load {}: {e}", path.display()));
                $lib {
                    path: path.to_path_buf(),
                    guid: CString::new(guid).unwrap(),
                    // SAFETY: each field's type is the FMI prototype of the function.
                    $($field: *unsafe { lib.get::<$ty>($name.as_bytes()) }.unwrap_or_else(|e| panic!("{}: {e}", $name)),)*
                    _lib: lib,
                }
            }
        }
    };
}

api! { Lib2,
    instantiate = "fmi2Instantiate": unsafe extern "C" fn(Str, c_int, Str, Str, *const Callbacks, c_int, c_int) -> C;
    free_instance = "fmi2FreeInstance": unsafe extern "C" fn(C);
    setup_experiment = "fmi2SetupExperiment": unsafe extern "C" fn(C, c_int, f64, f64, c_int, f64) -> S;
    enter_initialization_mode = "fmi2EnterInitializationMode": unsafe extern "C" fn(C) -> S;
    exit_initialization_mode = "fmi2ExitInitializationMode": unsafe extern "C" fn(C) -> S;
    reset = "fmi2Reset": unsafe extern "C" fn(C) -> S;
    terminate = "fmi2Terminate": unsafe extern "C" fn(C) -> S;
    do_step = "fmi2DoStep": unsafe extern "C" fn(C, f64, f64, c_int) -> S;
    get_real = "fmi2GetReal": unsafe extern "C" fn(C, *const u32, usize, *mut f64) -> S;
    set_real = "fmi2SetReal": unsafe extern "C" fn(C, *const u32, usize, *const f64) -> S;
    get_real_status = "fmi2GetRealStatus": unsafe extern "C" fn(C, c_int, *mut f64) -> S;
    set_debug_logging = "fmi2SetDebugLogging": unsafe extern "C" fn(C, c_int, usize, *const Str) -> S;
    get_fmu_state = "fmi2GetFMUstate": unsafe extern "C" fn(C, *mut State) -> S;
    set_fmu_state = "fmi2SetFMUstate": unsafe extern "C" fn(C, State) -> S;
    free_fmu_state = "fmi2FreeFMUstate": unsafe extern "C" fn(C, *mut State) -> S;
    serialized_size = "fmi2SerializedFMUstateSize": unsafe extern "C" fn(C, State, *mut usize) -> S;
    serialize = "fmi2SerializeFMUstate": unsafe extern "C" fn(C, State, *mut u8, usize) -> S;
    deserialize = "fmi2DeSerializeFMUstate": unsafe extern "C" fn(C, *const u8, usize, *mut State) -> S;
}

type Logger3 = unsafe extern "C" fn(*mut c_void, S, Str, Str);

api! { Lib3,
    instantiate = "fmi3InstantiateCoSimulation": unsafe extern "C" fn(
        Str, Str, Str, bool, bool, bool, bool, *const u32, usize, *mut c_void, Option<Logger3>, *const c_void,
    ) -> C;
    free_instance = "fmi3FreeInstance": unsafe extern "C" fn(C);
    enter_initialization_mode = "fmi3EnterInitializationMode": unsafe extern "C" fn(C, bool, f64, f64, bool, f64) -> S;
    exit_initialization_mode = "fmi3ExitInitializationMode": unsafe extern "C" fn(C) -> S;
    reset = "fmi3Reset": unsafe extern "C" fn(C) -> S;
    terminate = "fmi3Terminate": unsafe extern "C" fn(C) -> S;
    do_step = "fmi3DoStep": unsafe extern "C" fn(C, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> S;
    get_float64 = "fmi3GetFloat64": unsafe extern "C" fn(C, *const u32, usize, *mut f64, usize) -> S;
    set_float64 = "fmi3SetFloat64": unsafe extern "C" fn(C, *const u32, usize, *const f64, usize) -> S;
    set_debug_logging = "fmi3SetDebugLogging": unsafe extern "C" fn(C, bool, usize, *const Str) -> S;
    get_fmu_state = "fmi3GetFMUState": unsafe extern "C" fn(C, *mut State) -> S;
    set_fmu_state = "fmi3SetFMUState": unsafe extern "C" fn(C, State) -> S;
    free_fmu_state = "fmi3FreeFMUState": unsafe extern "C" fn(C, *mut State) -> S;
    serialized_size = "fmi3SerializedFMUStateSize": unsafe extern "C" fn(C, State, *mut usize) -> S;
    serialize = "fmi3SerializeFMUState": unsafe extern "C" fn(C, State, *mut u8, usize) -> S;
    deserialize = "fmi3DeserializeFMUState": unsafe extern "C" fn(C, *const u8, usize, *mut State) -> S;
}

/// The calls the cases make, the same for both FMI versions (in FMI 2.0
/// terms; `time` is fmi2GetRealStatus(fmi2LastSuccessfulTime) or
/// fmi3GetFloat64 of `time`). Every method is unsafe as the C function is.
trait Api: Sync {
    /// "fmi2" or "fmi3", the prefix of the function names in messages.
    const PREFIX: &'static str;
    /// A Co-Simulation instance logging into `log`, and what must outlive it.
    unsafe fn instantiate_cs(&self, name: &CStr, log: *mut Log, logging_on: bool) -> (C, Option<Box<Callbacks>>);
    /// Into StepComplete / StepMode at t = 0.
    unsafe fn initialize(&self, c: C) -> S;
    unsafe fn free_instance(&self, c: C);
    unsafe fn do_step(&self, c: C, t: f64, h: f64, no_set_prior: c_int) -> S;
    unsafe fn get_real(&self, c: C, vr: *const u32, n: usize, v: *mut f64) -> S;
    unsafe fn set_real(&self, c: C, vr: *const u32, n: usize, v: *const f64) -> S;
    unsafe fn time(&self, c: C, t: *mut f64) -> S;
    unsafe fn set_debug_logging(&self, c: C, on: c_int, n: usize, cats: *const Str) -> S;
    unsafe fn reset(&self, c: C) -> S;
    unsafe fn terminate(&self, c: C) -> S;
    unsafe fn get_fmu_state(&self, c: C, s: *mut State) -> S;
    unsafe fn set_fmu_state(&self, c: C, s: State) -> S;
    unsafe fn free_fmu_state(&self, c: C, s: *mut State) -> S;
    unsafe fn serialized_size(&self, c: C, s: State, n: *mut usize) -> S;
    unsafe fn serialize(&self, c: C, s: State, bytes: *mut u8, n: usize) -> S;
    unsafe fn deserialize(&self, c: C, bytes: *const u8, n: usize, s: *mut State) -> S;
    /// A `'static` fmi2DoStep / fmi3DoStep(c, 0, 1e-3), for a hook re-entering the FMU.
    fn step_fn(&self) -> Box<dyn Fn(C) -> S + Send>;
    /// The library loaded from `path` (another handle of the same binary).
    fn open(path: &Path, guid: &str) -> Self
    where
        Self: Sized;
}

impl Api for Lib2 {
    fn open(path: &Path, guid: &str) -> Self {
        Lib2::load(path, guid)
    }
    const PREFIX: &'static str = "fmi2";
    unsafe fn instantiate_cs(&self, name: &CStr, log: *mut Log, logging_on: bool) -> (C, Option<Box<Callbacks>>) {
        let callbacks = Box::new(Callbacks {
            logger: Some(logger),
            allocate_memory: null(),
            free_memory: null(),
            step_finished: null(),
            component_environment: log.cast(),
        });
        // SAFETY: valid strings and callbacks that outlive the instance.
        let c = unsafe {
            (self.instantiate)(
                name.as_ptr(),
                CO_SIMULATION,
                self.guid.as_ptr(),
                c"".as_ptr(),
                &*callbacks,
                0,
                logging_on as c_int,
            )
        };
        (c, Some(callbacks))
    }
    unsafe fn initialize(&self, c: C) -> S {
        // SAFETY: the caller's.
        unsafe {
            let s = (self.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0);
            if s != OK {
                return s;
            }
            let s = (self.enter_initialization_mode)(c);
            if s != OK {
                return s;
            }
            (self.exit_initialization_mode)(c)
        }
    }
    unsafe fn free_instance(&self, c: C) {
        unsafe { (self.free_instance)(c) }
    }
    unsafe fn do_step(&self, c: C, t: f64, h: f64, no_set_prior: c_int) -> S {
        unsafe { (self.do_step)(c, t, h, no_set_prior) }
    }
    unsafe fn get_real(&self, c: C, vr: *const u32, n: usize, v: *mut f64) -> S {
        unsafe { (self.get_real)(c, vr, n, v) }
    }
    unsafe fn set_real(&self, c: C, vr: *const u32, n: usize, v: *const f64) -> S {
        unsafe { (self.set_real)(c, vr, n, v) }
    }
    unsafe fn time(&self, c: C, t: *mut f64) -> S {
        unsafe { (self.get_real_status)(c, LAST_SUCCESSFUL_TIME, t) }
    }
    unsafe fn set_debug_logging(&self, c: C, on: c_int, n: usize, cats: *const Str) -> S {
        unsafe { (self.set_debug_logging)(c, on, n, cats) }
    }
    unsafe fn reset(&self, c: C) -> S {
        unsafe { (self.reset)(c) }
    }
    unsafe fn terminate(&self, c: C) -> S {
        unsafe { (self.terminate)(c) }
    }
    unsafe fn get_fmu_state(&self, c: C, s: *mut State) -> S {
        unsafe { (self.get_fmu_state)(c, s) }
    }
    unsafe fn set_fmu_state(&self, c: C, s: State) -> S {
        unsafe { (self.set_fmu_state)(c, s) }
    }
    unsafe fn free_fmu_state(&self, c: C, s: *mut State) -> S {
        unsafe { (self.free_fmu_state)(c, s) }
    }
    unsafe fn serialized_size(&self, c: C, s: State, n: *mut usize) -> S {
        unsafe { (self.serialized_size)(c, s, n) }
    }
    unsafe fn serialize(&self, c: C, s: State, bytes: *mut u8, n: usize) -> S {
        unsafe { (self.serialize)(c, s, bytes, n) }
    }
    unsafe fn deserialize(&self, c: C, bytes: *const u8, n: usize, s: *mut State) -> S {
        unsafe { (self.deserialize)(c, bytes, n, s) }
    }
    fn step_fn(&self) -> Box<dyn Fn(C) -> S + Send> {
        let f = self.do_step;
        // SAFETY: any component value is allowed.
        Box::new(move |c| unsafe { f(c, 0.0, 1e-3, 1) })
    }
}

impl Api for Lib3 {
    fn open(path: &Path, guid: &str) -> Self {
        Lib3::load(path, guid)
    }
    const PREFIX: &'static str = "fmi3";
    unsafe fn instantiate_cs(&self, name: &CStr, log: *mut Log, logging_on: bool) -> (C, Option<Box<Callbacks>>) {
        // SAFETY: valid strings; the log outlives the instance.
        let c = unsafe {
            (self.instantiate)(
                name.as_ptr(),
                self.guid.as_ptr(),
                null(),
                false,
                logging_on,
                false,
                false,
                null(),
                0,
                log.cast(),
                Some(logger3),
                null(),
            )
        };
        (c, None)
    }
    unsafe fn initialize(&self, c: C) -> S {
        // SAFETY: the caller's.
        unsafe {
            let s = (self.enter_initialization_mode)(c, false, 0.0, 0.0, false, 0.0);
            if s != OK {
                return s;
            }
            (self.exit_initialization_mode)(c)
        }
    }
    unsafe fn free_instance(&self, c: C) {
        unsafe { (self.free_instance)(c) }
    }
    unsafe fn do_step(&self, c: C, t: f64, h: f64, no_set_prior: c_int) -> S {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        // SAFETY: the out-pointers are locals.
        unsafe { (self.do_step)(c, t, h, no_set_prior != 0, &mut event, &mut terminate, &mut early, &mut last) }
    }
    unsafe fn get_real(&self, c: C, vr: *const u32, n: usize, v: *mut f64) -> S {
        unsafe { (self.get_float64)(c, vr, n, v, n) }
    }
    unsafe fn set_real(&self, c: C, vr: *const u32, n: usize, v: *const f64) -> S {
        unsafe { (self.set_float64)(c, vr, n, v, n) }
    }
    unsafe fn time(&self, c: C, t: *mut f64) -> S {
        unsafe { (self.get_float64)(c, &TIME_VR, 1, t, 1) }
    }
    unsafe fn set_debug_logging(&self, c: C, on: c_int, n: usize, cats: *const Str) -> S {
        unsafe { (self.set_debug_logging)(c, on != 0, n, cats) }
    }
    unsafe fn reset(&self, c: C) -> S {
        unsafe { (self.reset)(c) }
    }
    unsafe fn terminate(&self, c: C) -> S {
        unsafe { (self.terminate)(c) }
    }
    unsafe fn get_fmu_state(&self, c: C, s: *mut State) -> S {
        unsafe { (self.get_fmu_state)(c, s) }
    }
    unsafe fn set_fmu_state(&self, c: C, s: State) -> S {
        unsafe { (self.set_fmu_state)(c, s) }
    }
    unsafe fn free_fmu_state(&self, c: C, s: *mut State) -> S {
        unsafe { (self.free_fmu_state)(c, s) }
    }
    unsafe fn serialized_size(&self, c: C, s: State, n: *mut usize) -> S {
        unsafe { (self.serialized_size)(c, s, n) }
    }
    unsafe fn serialize(&self, c: C, s: State, bytes: *mut u8, n: usize) -> S {
        unsafe { (self.serialize)(c, s, bytes, n) }
    }
    unsafe fn deserialize(&self, c: C, bytes: *const u8, n: usize, s: *mut State) -> S {
        unsafe { (self.deserialize)(c, bytes, n, s) }
    }
    fn step_fn(&self) -> Box<dyn Fn(C) -> S + Send> {
        let f = self.do_step;
        Box::new(move |c| {
            let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
            // SAFETY: any instance value is allowed; the out-pointers are locals.
            unsafe { f(c, 0.0, 1e-3, true, &mut event, &mut terminate, &mut early, &mut last) }
        })
    }
}

/// One Co-Simulation instance, initialized (StepComplete / StepMode at t = 0), with its log.
struct Inst<'a, L: Api> {
    lib: &'a L,
    c: C,
    log: Box<Log>,
    _callbacks: Option<Box<Callbacks>>,
    freed: bool,
}

// SAFETY: the tests share an instance between threads on purpose (the FMU
// must refuse concurrent calls); the Log is Sync.
unsafe impl<L: Api> Sync for Inst<'_, L> {}

impl<'a, L: Api> Inst<'a, L> {
    fn new(lib: &'a L, name: &str, logging_on: bool) -> Self {
        let log = Box::<Log>::default();
        let name = CString::new(name).unwrap();
        // SAFETY: a valid name; the log outlives the instance.
        let (c, callbacks) = unsafe { lib.instantiate_cs(&name, (&*log as *const Log).cast_mut(), logging_on) };
        assert!(!c.is_null(), "{}: instantiation returned NULL: {:?}", L::PREFIX, log.all());
        // SAFETY: a live instance.
        assert_eq!(unsafe { lib.initialize(c) }, OK, "{:?}", log.all());
        Inst { lib, c, log, _callbacks: callbacks, freed: false }
    }

    fn time(&self) -> f64 {
        let mut t = f64::NAN;
        // SAFETY: `t` is writable; any component value is allowed.
        assert_eq!(unsafe { self.lib.time(self.c, &mut t) }, OK);
        t
    }

    fn step(&self, h: f64) -> S {
        // SAFETY: any component value is allowed.
        unsafe { self.lib.do_step(self.c, self.time(), h, 1) }
    }

    fn get_state(&self, s: &mut State) -> S {
        // SAFETY: `s` is writable.
        unsafe { self.lib.get_fmu_state(self.c, s) }
    }

    fn new_state(&self) -> State {
        let mut s = null_mut();
        assert_eq!(self.get_state(&mut s), OK, "{:?}", self.log.all());
        assert!(!s.is_null());
        s
    }

    fn set_state(&self, s: State) -> S {
        // SAFETY: the FMU must refuse any value that is not a live state.
        unsafe { self.lib.set_fmu_state(self.c, s) }
    }

    fn free_state(&self, s: *mut State) -> S {
        // SAFETY: the FMU must refuse any value it cannot use (see the cases).
        unsafe { self.lib.free_fmu_state(self.c, s) }
    }

    fn size(&self, s: State) -> (S, usize) {
        let mut n = 0;
        // SAFETY: `n` is writable.
        let status = unsafe { self.lib.serialized_size(self.c, s, &mut n) };
        (status, n)
    }

    fn serialize(&self, s: State) -> (S, Vec<u8>) {
        let mut buffer = vec![0u8; 1 << 16];
        let (status, n) = self.size(s);
        if status != OK {
            // Called anyway, with a large enough buffer.
            // SAFETY: the buffer holds its length.
            let status = unsafe { self.lib.serialize(self.c, s, buffer.as_mut_ptr(), buffer.len()) };
            return (status, Vec::new());
        }
        // SAFETY: the buffer holds n bytes.
        let status = unsafe { self.lib.serialize(self.c, s, buffer.as_mut_ptr(), n) };
        buffer.truncate(n);
        (status, buffer)
    }

    /// The instance's complete saved state, serialized.
    fn snapshot(&self) -> Vec<u8> {
        let s = self.new_state();
        let (status, bytes) = self.serialize(s);
        assert_eq!(status, OK, "{:?}", self.log.all());
        let mut s = s;
        assert_eq!(self.free_state(&mut s), OK);
        bytes
    }

    fn free(&mut self) {
        // SAFETY: a live instance, freed once here.
        unsafe { self.lib.free_instance(self.c) };
        self.freed = true;
    }
}

impl<L: Api> Drop for Inst<'_, L> {
    fn drop(&mut self) {
        if !self.freed {
            self.free();
        }
    }
}

/// The saved state's JSON payload without its state-machine position (a
/// refused call moves the instance to Error; everything else must stay).
fn values_of(bytes: &[u8]) -> serde_json::Value {
    let guid_len = u16::from_le_bytes([bytes[10], bytes[11]]) as usize;
    let at = 12 + guid_len;
    let n = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let mut v: serde_json::Value = serde_json::from_slice(&bytes[at + 4..at + 4 + n]).expect("JSON payload");
    v.as_object_mut().expect("an object").remove("state");
    v
}

// ---------------------------------------------------------------------------
// The cases (run in the child)
// ---------------------------------------------------------------------------

/// Handles that are not states, and a handle passed where its address is
/// expected (as the Reference FMUs' fmusim 0.0.39 does): fmi2Error, a logged
/// reason, and nothing changed; the real state keeps working.
fn bogus_state_handles<L: Api>(lib: &L, _other: &L) {
    let a = Inst::new(lib, "a", false);
    assert_eq!(a.step(1e-3), OK);
    let mut state = a.new_state();
    let mut freed = a.new_state();
    assert_eq!(a.free_state(&mut freed), OK);
    assert!(freed.is_null(), "fmi2FreeFMUstate sets the handle to NULL");
    // The freed handle's old value, as a master that kept a copy holds it.
    let mut stale = a.new_state();
    let stale_copy = stale;
    assert_eq!(a.free_state(&mut stale), OK);
    let mut local = 0x1234_5678_u64;
    let heap = vec![0xFFu8; 256];
    let bogus: Vec<(&str, State)> = vec![
        ("0x1", 1 as State),
        ("0xdeadbeef", 0xdead_beef_usize as State),
        ("a freed state", stale_copy),
        ("the address of a live state's handle", (&mut state as *mut State).cast()),
        ("a pointer to a local integer", (&mut local as *mut u64).cast()),
        ("a pointer to heap bytes", heap.as_ptr().cast_mut().cast()),
        ("a kernel-half address", usize::MAX as State),
    ];
    let before = values_of(&a.snapshot());
    for (what, s) in &bogus {
        for (call, status) in [
            ("fmi2SetFMUstate", a.set_state(*s)),
            ("fmi2SerializedFMUstateSize", a.size(*s).0),
            ("fmi2SerializeFMUstate", a.serialize(*s).0),
        ] {
            assert_eq!(status, ERROR, "{call} with {what}");
            assert_eq!(values_of(&a.snapshot()), before, "{call} with {what} changed the instance");
            assert_eq!(a.set_state(state), OK, "the live state restores after {call} with {what}");
        }
        a.log.clear();
        assert_eq!(a.set_state(*s), ERROR);
        assert!(a.log.contains("is not a live state of this FMU"), "{what}: {:?}", a.log.all());
        assert_eq!(a.set_state(state), OK);
    }
    // fmi2FreeFMUstate with the handle itself, or values that cannot be the
    // address of the master's variable.
    for (what, p, reason) in [
        ("a freed handle itself", stale_copy.cast::<State>(), "freed FMU state itself"),
        ("0x1", std::ptr::dangling_mut::<u8>().cast::<State>(), "not a valid address"),
        ("0x1001", 0x1001 as *mut State, "not a valid address"),
        ("a misaligned pointer", heap.as_ptr().wrapping_add(3).cast_mut().cast::<State>(), "not a valid address"),
    ] {
        a.log.clear();
        assert_eq!(a.free_state(p), ERROR, "fmi2FreeFMUstate with {what}");
        assert!(a.log.contains(reason), "{what}: {:?}", a.log.all());
        assert_eq!(a.set_state(state), OK, "the state survives fmi2FreeFMUstate with {what}");
    }
    // The address of a variable that holds no live state: refused, the variable untouched.
    for (what, value) in
        [("0x1", 1 as State), ("a freed state", stale_copy), ("a kernel-half address", usize::MAX as State)]
    {
        let mut var = value;
        a.log.clear();
        assert_eq!(a.free_state(&mut var), ERROR, "fmi2FreeFMUstate(&{what})");
        assert_eq!(var, value, "fmi2FreeFMUstate(&{what}) changed the variable");
        assert!(a.log.contains("is not a live state of this FMU"), "{what}: {:?}", a.log.all());
        assert_eq!(a.set_state(state), OK);
    }
    // fmi2GetFMUstate and fmi2DeSerializeFMUstate into a variable holding a non-state.
    let (_, bytes) = a.serialize(state);
    for value in [1 as State, stale_copy] {
        let mut var = value;
        assert_eq!(a.get_state(&mut var), ERROR);
        assert_eq!(var, value);
        // SAFETY: `bytes` holds its length; `var` is writable.
        assert_eq!(unsafe { lib.deserialize(a.c, bytes.as_ptr(), bytes.len(), &mut var) }, ERROR);
        assert_eq!(var, value);
        assert_eq!(a.set_state(state), OK);
    }
    // A double free: the first frees, the second is refused.
    let copy = state;
    assert_eq!(a.free_state(&mut state), OK);
    let mut again = copy;
    assert_eq!(a.free_state(&mut again), ERROR, "a double free");
    assert_eq!(a.set_state(copy), ERROR, "a freed state");
    drop(heap);
}

/// fmusim 0.0.39's `--final-fmu-state-file` and `--initial-fmu-state-file`
/// pass the state itself to fmi2FreeFMUstate / fmi3FreeFMUState, not its
/// address. The FMU knows the value is a live state: it frees it, logs a
/// warning naming the mistake and returns Warning, so the save and the
/// resume complete as fmusim makes them; a second free of the same handle is
/// refused (Error, "freed FMU state itself").
fn state_passed_itself_to_free<L: Api>(lib: &L, _other: &L) {
    // The save: step, get the state, serialize it, free it as fmusim does.
    let a = Inst::new(lib, "save", false);
    assert_eq!(a.step(1e-3), OK);
    let t = a.time();
    let state = a.new_state();
    let (status, bytes) = a.serialize(state);
    assert_eq!(status, OK, "{:?}", a.log.all());
    a.log.clear();
    assert_eq!(a.free_state(state.cast::<State>()), WARNING, "freeing the state itself: {:?}", a.log.all());
    assert!(a.log.contains("is a live FMU state itself"), "the warning names the mistake: {:?}", a.log.all());
    assert_eq!(a.set_state(state), ERROR, "the state passed itself was freed");
    a.log.clear();
    assert_eq!(a.free_state(state.cast::<State>()), ERROR, "a second free of the same handle");
    assert!(a.log.contains("freed FMU state itself"), "{:?}", a.log.all());
    // The resume: a new instance takes the bytes, restores them, frees the state as fmusim does, steps on.
    let b = Inst::new(lib, "resume", false);
    let mut resumed = null_mut();
    // SAFETY: `bytes` holds its length; `resumed` is writable.
    assert_eq!(unsafe { lib.deserialize(b.c, bytes.as_ptr(), bytes.len(), &mut resumed) }, OK, "{:?}", b.log.all());
    assert_eq!(b.set_state(resumed), OK, "{:?}", b.log.all());
    assert_eq!(b.free_state(resumed.cast::<State>()), WARNING, "{:?}", b.log.all());
    assert_eq!(b.time(), t, "resumed at the saved time");
    assert_eq!(values_of(&b.snapshot()), values_of(&bytes), "resumed with the saved values");
    assert_eq!(b.step(1e-3), OK, "{:?}", b.log.all());
    assert_eq!(b.set_state(resumed), ERROR, "the resumed state passed itself was freed");
}

/// A state of another instance of the same FMU restores, serializes,
/// is overwritten and freed there too (the rule: any live instance of the
/// FMU may use any live state of it).
fn other_instance_states<L: Api>(lib: &L, _other: &L) {
    let a = Inst::new(lib, "a", false);
    let b = Inst::new(lib, "b", false);
    for _ in 0..10 {
        assert_eq!(a.step(1e-3), OK);
    }
    let mut sa = a.new_state();
    let a_values = values_of(&a.snapshot());
    let b_values = values_of(&b.snapshot());
    assert_ne!(b_values, a_values, "the instances must differ, or the check proves little");
    assert_eq!(b.set_state(sa), OK, "{:?}", b.log.all());
    assert_eq!(values_of(&b.snapshot()), a_values, "b restored a's state");
    assert!((b.time() - 0.01).abs() < 1e-12);
    let (status, bytes_via_b) = b.serialize(sa);
    assert_eq!(status, OK);
    assert_eq!(bytes_via_b, a.serialize(sa).1, "serialized through either instance");
    // b overwrites a's state with its own (after a step: t = 0.011) ...
    assert_eq!(b.step(1e-3), OK);
    let b_values = values_of(&b.snapshot());
    let keep = sa;
    assert_eq!(b.get_state(&mut sa), OK);
    assert_eq!(sa, keep, "overwritten in place");
    assert_eq!(a.set_state(sa), OK);
    assert_eq!(values_of(&a.snapshot()), b_values, "a restored the state b overwrote");
    // ... and frees it; then it is gone for both.
    assert_eq!(b.free_state(&mut sa), OK);
    assert!(sa.is_null());
    assert_eq!(a.set_state(keep), ERROR, "freed through b");
    assert_eq!(b.set_state(keep), ERROR, "freed through b");
    // A state outlives neither its instance: b's state dies with b.
    let mut b = b;
    let sb = b.new_state();
    assert_eq!(a.set_state(sb), OK);
    b.free();
    assert_eq!(a.set_state(sb), ERROR, "freed with its instance");
}

/// A state of the other FMU (its own state table) is unknown here.
fn other_fmu_states<L: Api>(lib: &L, other: &L) {
    let a = Inst::new(lib, "a", false);
    let x = Inst::new(other, "x", false);
    let mut sx = x.new_state();
    let keep = sx;
    let before = values_of(&a.snapshot());
    assert_eq!(a.set_state(sx), ERROR);
    assert!(a.log.contains("is not a live state of this FMU"), "{:?}", a.log.all());
    assert_eq!(a.size(sx).0, ERROR);
    assert_eq!(a.serialize(sx).0, ERROR);
    assert_eq!(a.free_state(&mut sx), ERROR);
    assert_eq!(sx, keep);
    assert_eq!(values_of(&a.snapshot()), before);
    // The other FMU's instance is not a component here either.
    // SAFETY: the FMU must refuse a component of another FMU without reading it.
    assert_eq!(unsafe { lib.do_step(x.c, 0.0, 1e-3, 1) }, ERROR);
    assert_eq!(x.set_state(sx), OK, "still live in its own FMU");
    assert_eq!(x.free_state(&mut sx), OK);
}

/// States the master never frees (modelica/fmusim 0.8) go with their
/// instance: valgrind finds no leak, and the stale handles are refused.
fn forgotten_states<L: Api>(lib: &L, _other: &L) {
    let mut stale = Vec::new();
    for k in 0..20 {
        let mut a = Inst::new(lib, &format!("forgetful{k}"), false);
        for _ in 0..5 {
            assert_eq!(a.step(1e-3), OK);
            stale.push(a.new_state());
        }
        let (_, bytes) = a.serialize(stale[stale.len() - 1]);
        let mut s = null_mut();
        // SAFETY: `bytes` holds its length; `s` is writable.
        assert_eq!(unsafe { lib.deserialize(a.c, bytes.as_ptr(), bytes.len(), &mut s) }, OK);
        stale.push(s);
        a.free();
    }
    let b = Inst::new(lib, "b", false);
    for s in &stale {
        assert_eq!(b.set_state(*s), ERROR, "a state freed with its instance");
    }
}

/// Calls on a freed instance, a second fmi2FreeInstance, and bogus
/// component pointers: fmi2Error (or nothing, for fmi2FreeInstance).
fn freed_instance<L: Api>(lib: &L, _other: &L) {
    let mut a = Inst::new(lib, "a", false);
    let mut s = a.new_state();
    let c = a.c;
    a.free();
    let mut check = |c: C, what: &str| {
        let mut t = 0.0;
        let mut s2 = null_mut();
        let mut n = 0;
        let vr = [0u32];
        let mut v = [0.0];
        // SAFETY: every component value is allowed; the other pointers are valid.
        unsafe {
            assert_eq!(lib.do_step(c, 0.0, 1e-3, 1), ERROR, "{what}: fmi2DoStep");
            assert_eq!(lib.get_real(c, vr.as_ptr(), 1, v.as_mut_ptr()), ERROR, "{what}: fmi2GetReal");
            assert_eq!(lib.set_real(c, vr.as_ptr(), 1, v.as_ptr()), ERROR, "{what}: fmi2SetReal");
            assert_eq!(lib.time(c, &mut t), ERROR, "{what}: fmi2GetRealStatus");
            assert_eq!(lib.get_fmu_state(c, &mut s2), ERROR, "{what}: fmi2GetFMUstate");
            assert_eq!(lib.set_fmu_state(c, s), ERROR, "{what}: fmi2SetFMUstate");
            assert_eq!(lib.serialized_size(c, s, &mut n), ERROR, "{what}: fmi2SerializedFMUstateSize");
            assert_eq!(lib.free_fmu_state(c, &mut s), ERROR, "{what}: fmi2FreeFMUstate");
            assert_eq!(lib.set_debug_logging(c, 1, 0, null()), ERROR, "{what}: fmi2SetDebugLogging");
            assert_eq!(lib.reset(c), ERROR, "{what}: fmi2Reset");
            assert_eq!(lib.terminate(c), ERROR, "{what}: fmi2Terminate");
            lib.free_instance(c);
        }
        assert!(s2.is_null());
    };
    check(c, "freed");
    check(c, "freed twice");
    // A new instance does not reuse the freed component at once.
    let b = Inst::new(lib, "b", false);
    assert_ne!(b.c, c, "a freed component is reused only after every other slot");
    check(c, "freed, with a new instance alive");
    assert_eq!(b.step(1e-3), OK, "the new instance is unaffected");
    let mut local = [0u64; 64];
    let heap = vec![0xA5u8; 4096];
    check(1 as C, "0x1");
    check(0xdead_beef_usize as C, "0xdeadbeef");
    check(usize::MAX as C, "an address at the top");
    check(local.as_mut_ptr().cast(), "a pointer to the stack");
    check(heap.as_ptr().cast_mut().cast(), "a pointer to heap bytes");
    check(b.c.wrapping_byte_add(8), "a pointer into a live component");
    assert_eq!(b.step(1e-3), OK, "the new instance is still unaffected");
}

/// A call that comes while another holds the instance gets fmi2Error,
/// logged, and changes nothing; afterwards both threads may call it.
fn two_threads<L: Api>(lib: &L, _other: &L) {
    let a = Inst::new(lib, "a", true);
    assert_eq!(a.step(1e-3), OK);
    let state = a.new_state();
    let before = values_of(&a.snapshot());
    let (inside_tx, inside_rx) = mpsc::channel::<()>();
    let (release_tx, release_rx) = mpsc::channel::<()>();
    // The next message (fmi2SetFMUstate's "FMU state restored") holds its call open.
    *a.log.hook.lock().unwrap() = Some(Box::new(move |_| {
        inside_tx.send(()).unwrap();
        release_rx.recv().unwrap();
    }));
    let (first, refused) = std::thread::scope(|scope| {
        let (handle, a) = (state as usize, &a);
        let holder = scope.spawn(move || a.set_state(handle as State));
        inside_rx.recv().unwrap();
        let mut s = null_mut();
        let vr = [0u32];
        let mut v = [0.0];
        let mut t = 0.0;
        // SAFETY: a live instance (held by the other thread); valid pointers.
        let refused = unsafe {
            vec![
                ("fmi2DoStep", lib.do_step(a.c, 1e-3, 1e-3, 1)),
                ("fmi2GetReal", lib.get_real(a.c, vr.as_ptr(), 1, v.as_mut_ptr())),
                ("fmi2SetReal", lib.set_real(a.c, vr.as_ptr(), 1, v.as_ptr())),
                ("fmi2GetRealStatus", lib.time(a.c, &mut t)),
                ("fmi2GetFMUstate", lib.get_fmu_state(a.c, &mut s)),
                ("fmi2Reset", lib.reset(a.c)),
                ("fmi2FreeInstance", {
                    lib.free_instance(a.c);
                    ERROR
                }),
            ]
        };
        assert!(s.is_null());
        release_tx.send(()).unwrap();
        (holder.join().unwrap(), refused)
    });
    assert_eq!(first, OK, "the holding call");
    for (call, status) in &refused {
        assert_eq!(*status, ERROR, "{call} while another thread is in a call");
    }
    let in_use = a.log.all().iter().filter(|m| m.contains("instance in use by another call")).count();
    assert_eq!(in_use, refused.len(), "every refusal logged: {:?}", a.log.all());
    assert!(a.log.contains(&format!("{}FreeInstance: instance in use", L::PREFIX)), "{:?}", a.log.all());
    // Not freed, not changed (nor moved to Error: the refusals did not touch it).
    assert_eq!(values_of(&a.snapshot()), before);
    assert_eq!(a.step(1e-3), OK, "{:?}", a.log.all());
    // Now from another thread, and back: ownership moves, calls succeed.
    std::thread::scope(|scope| {
        scope.spawn(|| assert_eq!(a.step(1e-3), OK)).join().unwrap();
    });
    assert_eq!(a.step(1e-3), OK);
    // A call from inside a call on the same thread (the logger re-entering).
    let (tx, rx) = mpsc::channel::<S>();
    let c = a.c as usize;
    let do_step = lib.step_fn();
    *a.log.hook.lock().unwrap() = Some(Box::new(move |_| {
        tx.send(do_step(c as C)).unwrap();
    }));
    assert_eq!(a.set_state(state), OK);
    assert_eq!(rx.recv().unwrap(), ERROR, "a re-entrant call");
    let mut state = state;
    assert_eq!(a.free_state(&mut state), OK);
}

/// Two threads calling one instance as fast as they can: every call is OK
/// or refused as in use (logged), nothing crashes, and the instance stays
/// consistent: its time is one of the times the threads restored.
fn hammer<L: Api>(lib: &L, _other: &L) {
    let a = Inst::new(lib, "a", false);
    let mut states = Vec::new();
    for _ in 0..2 {
        assert_eq!(a.step(1e-3), OK);
        states.push(a.new_state() as usize);
    }
    let n = if cfg!(debug_assertions) { 20_000 } else { 100_000 };
    let counts: Vec<(usize, usize)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..2)
            .map(|k| {
                let (a, states) = (&a, &states);
                scope.spawn(move || {
                    let (mut ok, mut refused) = (0, 0);
                    let mut own = null_mut();
                    for i in 0..n {
                        let mut t = 0.0;
                        // SAFETY: a live instance; valid pointers.
                        let status = unsafe {
                            match i % 3 {
                                0 => a.lib.set_fmu_state(a.c, states[k] as State),
                                1 => a.lib.time(a.c, &mut t),
                                _ => a.lib.get_fmu_state(a.c, &mut own),
                            }
                        };
                        match status {
                            OK => ok += 1,
                            ERROR => refused += 1,
                            other => panic!("status {other}"),
                        }
                    }
                    while !own.is_null() && a.free_state(&mut own) != OK {
                        refused += 1;
                    }
                    (ok, refused)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let refused: usize = counts.iter().map(|c| c.1).sum();
    let logged = a.log.all().iter().filter(|m| m.contains("instance in use by another call")).count();
    let others: Vec<String> =
        a.log.all().into_iter().filter(|m| !m.contains("instance in use by another call")).collect();
    assert!(others.is_empty(), "only refusals for being in use: {others:?}");
    assert_eq!(logged, refused, "every refusal logged");
    let t = a.time();
    assert!(t == 1e-3 || t == 2e-3, "time {t} is one of the restored states'");
    assert_eq!(a.step(1e-3), OK);
    println!("calls OK / refused: {counts:?}");
    for s in states {
        let mut s = s as State;
        assert_eq!(a.free_state(&mut s), OK);
    }
}

/// A master that unloads the library while an instance lives and loads it
/// again (ecos 0.7 between two fmi2Instantiate calls): the library stays
/// loaded (`-z nodelete`), the first instance keeps its component and works
/// through the new handle, and the second gets a component of its own.
/// Run as the only holder of the library (see `child`).
fn reload<L: Api>(path: &Path, guid: &str) {
    const RTLD_NOW: c_int = 2;
    const RTLD_NOLOAD: c_int = 4;
    let log_a = Box::<Log>::default();
    let first = L::open(path, guid);
    // SAFETY: a valid name; the log and callbacks outlive the instance.
    let (a, callbacks_a) = unsafe { first.instantiate_cs(c"a", (&*log_a as *const Log).cast_mut(), false) };
    assert!(!a.is_null());
    // SAFETY: a live instance.
    assert_eq!(unsafe { first.initialize(a) }, OK);
    drop(first);
    // SAFETY: RTLD_NOLOAD only looks the library up.
    let still = unsafe { libloading::os::unix::Library::open(Some(path), RTLD_NOW | RTLD_NOLOAD) };
    assert!(still.is_ok(), "the library was unloaded with an instance alive");
    drop(still);
    let lib = L::open(path, guid);
    let mut b = Inst::new(&lib, "b", false);
    assert_ne!(b.c, a, "the second instance has a component of its own");
    let mut t = f64::NAN;
    // SAFETY: `a` is live; `t` is writable.
    unsafe {
        assert_eq!(lib.do_step(a, 0.0, 1e-3, 1), OK, "{:?}", log_a.all());
        assert_eq!(lib.time(a, &mut t), OK);
    }
    assert!((t - 1e-3).abs() < 1e-15, "a stepped on its own: t = {t}");
    assert!(b.time().abs() < 1e-15, "b did not move with a: t = {}", b.time());
    assert_eq!(b.step(1e-3), OK);
    b.free();
    // SAFETY: freed once.
    unsafe { lib.free_instance(a) };
    drop(callbacks_a);
}

/// Run the case named `case` against `lib` (and the other FMU's `other`).
fn run_named<L: Api>(case: &str, lib: &L, other: &L) {
    match case {
        "bogus_state_handles" => bogus_state_handles(lib, other),
        "state_passed_itself_to_free" => state_passed_itself_to_free(lib, other),
        "other_instance_states" => other_instance_states(lib, other),
        "other_fmu_states" => other_fmu_states(lib, other),
        "forgotten_states" => forgotten_states(lib, other),
        "freed_instance" => freed_instance(lib, other),
        "two_threads" => two_threads(lib, other),
        "hammer" => hammer(lib, other),
        _ => panic!("no case {case}"),
    }
}

// ---------------------------------------------------------------------------
// The parent: which libraries, and the child processes
// ---------------------------------------------------------------------------

/// The two FMUs: (name, env var, crate, folder of modelDescription.xml).
const FMUS: [(&str, &str, &str, &str); 2] =
    [("QuarterCar", "QUARTERCAR_SO", "quartercar", "."), ("Skyhook", "SKYHOOK_SO", "skyhook", "skyhook")];

fn guid(dir: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir).join("modelDescription.xml");
    let xml = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let at = xml.find("guid=\"").expect("a guid attribute") + 6;
    xml[at..at + xml[at..].find('"').unwrap()].to_string()
}

/// target/<profile>, where the test executable's `deps/` is.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().and_then(|deps| deps.parent()).expect("in target/<profile>/deps").to_path_buf()
}

/// The binary of FMU `k`: its env var, else built for this test's profile.
fn library(k: usize) -> PathBuf {
    let (_, var, krate, _) = FMUS[k];
    if let Some(p) = std::env::var_os(var) {
        return PathBuf::from(p);
    }
    static BUILT: std::sync::Once = std::sync::Once::new();
    BUILT.call_once(|| {
        let dir = profile_dir();
        let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
        cmd.current_dir(env!("CARGO_MANIFEST_DIR")).args([
            "build",
            "--lib",
            "--quiet",
            "-p",
            "quartercar",
            "-p",
            "skyhook",
        ]);
        if dir.file_name().is_some_and(|p| p == "release") {
            cmd.arg("--release");
        }
        assert!(cmd.status().expect("cargo build").success(), "building the FMU libraries failed");
    });
    profile_dir().join(format!("lib{krate}.so"))
}

/// Run `case` in a child process against the FMI `fmi` (2 or 3) exports
/// of FMU `k` (the other FMU for the cross-FMU case): this executable again,
/// running only `test`, the calling test itself (see [`all`]).
fn run_case(test: &str, case: &str, k: usize, fmi: u8) {
    let exe = std::env::current_exe().unwrap();
    let mut cmd = Command::new(&exe);
    cmd.args([test, "--exact", "--nocapture", "--test-threads=1"])
        .env("ROBUSTNESS_CASE", case)
        .env("ROBUSTNESS_FMU", k.to_string())
        .env("ROBUSTNESS_FMI", fmi.to_string())
        .env("ROBUSTNESS_LIB", library(k))
        .env("ROBUSTNESS_OTHER_LIB", library(1 - k));
    let out = cmd.output().expect("the child process");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        // The child's harness ran the one test, and the case said it passed.
        out.status.success()
            && stdout.contains("test result: ok. 1 passed")
            && stdout.contains(&format!("robustness case {case} passed")),
        "{case} on {} (FMI {fmi}): {} (a crash is a signal)\n--- stdout\n{stdout}\n--- stderr\n{stderr}",
        FMUS[k].0,
        out.status
    );
}

/// The test `test` of `case`: in the parent, `case` against both FMUs,
/// through their FMI 2.0 and their FMI 3.0 exports, each in a child process
/// running `test` again; in that child (`ROBUSTNESS_CASE` set), the case.
fn all(test: &str, case: &str) {
    if let Ok(asked) = std::env::var("ROBUSTNESS_CASE") {
        assert_eq!(asked, case, "ROBUSTNESS_CASE names another case than the test {test} runs");
        return child(case);
    }
    for k in 0..FMUS.len() {
        for fmi in [2, 3] {
            run_case(test, case, k, fmi);
        }
    }
}

/// The child: runs `case` on the FMU and FMI version of `ROBUSTNESS_FMU`,
/// `ROBUSTNESS_FMI` and `ROBUSTNESS_LIB`, and says it passed.
fn child(case: &str) {
    let k: usize = std::env::var("ROBUSTNESS_FMU").unwrap().parse().unwrap();
    let fmi = std::env::var("ROBUSTNESS_FMI").unwrap();
    let (path, other) =
        (std::env::var_os("ROBUSTNESS_LIB").unwrap(), std::env::var_os("ROBUSTNESS_OTHER_LIB").unwrap());
    let (guid, other_guid) = (guid(FMUS[k].3), guid(FMUS[1 - k].3));
    if case == "reload" {
        // Nothing else holds the library here.
        if fmi == "3" {
            reload::<Lib3>(Path::new(&path), &guid)
        } else {
            reload::<Lib2>(Path::new(&path), &guid)
        }
        println!("{} FMI {fmi}: robustness case {case} passed", FMUS[k].0);
        return;
    }
    let shown = if fmi == "3" {
        let lib = Lib3::load(Path::new(&path), &guid);
        run_named(case, &lib, &Lib3::load(Path::new(&other), &other_guid));
        lib.path.clone()
    } else {
        let lib = Lib2::load(Path::new(&path), &guid);
        run_named(case, &lib, &Lib2::load(Path::new(&other), &other_guid));
        lib.path.clone()
    };
    println!("{} FMI {fmi} ({}): robustness case {case} passed", FMUS[k].0, shown.display());
}

/// A test per case, each given its own name: its children run it again.
macro_rules! cases {
    ($($test:ident: $case:literal;)*) => {
        $(
            #[test]
            fn $test() {
                all(stringify!($test), $case);
            }
        )*
    };
}

cases! {
    invalid_state_handles_are_refused_without_a_crash: "bogus_state_handles";
    a_state_passed_itself_to_free_is_freed_with_a_warning: "state_passed_itself_to_free";
    states_of_another_instance_are_usable_through_any_instance: "other_instance_states";
    states_of_the_other_fmu_are_refused: "other_fmu_states";
    states_never_freed_go_with_their_instance: "forgotten_states";
    freed_and_bogus_instances_are_refused_without_a_crash: "freed_instance";
    a_second_call_in_an_instance_is_refused: "two_threads";
    two_threads_hammering_one_instance_do_not_corrupt_it: "hammer";
    a_library_unloaded_under_a_live_instance_stays_loaded: "reload";
}
