//! A fixed scenario through the FMU's C ABI, printed bit for bit, so that the
//! binaries of different platforms can be compared (`cargo xtask test` runs it
//! natively, under Wine and under qemu-user and requires the same output).
//!
//! Usage: `platform_scenario QUARTERCAR-LIBRARY SKYHOOK-LIBRARY BODY-LIBRARY`,
//! run from the workspace root (the FMUs' modelDescription.xml files are read
//! from there). Every line is a label and the IEEE-754 bits (hex) of the
//! values; every line must be the same on every platform:
//!
//! 1. Co-Simulation, default car, a triangle-wave road on `y_S` (computed
//!    here without libm, so the input is the same on every platform) and an
//!    actuator force `F_A`, 400 steps of 2.5 ms: all Real and Boolean outputs;
//! 2. Co-Simulation, the built-in sine road (`roadType` 6) and the ISO 8608
//!    road (`roadType` 7, its random generator and filter), 400 steps each;
//! 3. Model Exchange: the derivatives and event indicators at a few states;
//! 4. through FMI 2.0 and FMI 3.0 (the same binaries), with every Real
//!    output after each step: the ISO road with `tireLiftOff` (20 000 steps
//!    of 1 ms; y_A after every step, all outputs every 100th), class E with
//!    `tireLiftOff` and bump stops (the tyre lifts off, the stops engage),
//!    the corner (`bodyExternal`, triangle-wave y_B, v_B, F_A), Skyhook
//!    (triangle-wave v_A beyond its force limit) and Body (triangle-wave
//!    corner forces).

use quartercar::fmi::Causality;
use quartercar::md::{self, BooleanVar, IntegerVar, RealVar};
use std::ffi::c_int;
use std::fmt::Write as _;

#[path = "../benches/support/fmi2_loader.rs"]
mod fmi2_loader;
use fmi2_loader::{Api, CO_SIMULATION, Instance, MODEL_EXCHANGE, OK};

/// The calls of the scenario, each asserted OK.
impl Instance<'_> {
    fn set_real(&self, vrs: &[u32], values: &[f64]) {
        // SAFETY: live instance; equal lengths.
        assert_eq!(unsafe { (self.api.set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }, OK);
    }

    fn get_real(&self, vrs: &[u32]) -> Vec<f64> {
        let mut values = vec![0.0; vrs.len()];
        // SAFETY: live instance; equal lengths.
        assert_eq!(unsafe { (self.api.get_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }, OK);
        values
    }

    fn get_boolean(&self, vrs: &[u32]) -> Vec<c_int> {
        let mut values = vec![0; vrs.len()];
        // SAFETY: live instance; equal lengths.
        assert_eq!(unsafe { (self.api.get_boolean)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }, OK);
        values
    }

    fn do_step(&self, t: f64, h: f64) {
        // SAFETY: live instance.
        assert_eq!(unsafe { (self.api.do_step)(self.c, t, h, 1) }, OK, "fmi2DoStep at t = {t}");
    }
}

/// `label` and the bits of `values`, one line.
fn line(out: &mut String, label: &str, values: &[f64]) {
    let _ = write!(out, "{label}");
    for v in values {
        let _ = write!(out, " {:016x}", v.to_bits());
    }
    out.push('\n');
}

/// Triangle wave between −a and a with period `n` steps: exact in binary
/// floating point, no libm.
fn triangle(k: usize, n: usize, a: f64) -> f64 {
    let phase = (k % n) as f64 / n as f64;
    let x = if phase < 0.5 { 4.0 * phase - 1.0 } else { 3.0 - 4.0 * phase };
    a * x
}

/// Steps a Co-Simulation instance, printing every output after each step.
fn co_simulation(out: &mut String, label: &str, inst: &Instance, steps: usize, input: impl Fn(usize) -> [f64; 2]) {
    let outputs: Vec<u32> =
        RealVar::ALL.iter().filter(|var| var.causality() == Causality::Output).map(|var| var.vr()).collect();
    let booleans: Vec<u32> =
        BooleanVar::ALL.iter().filter(|var| var.causality() == Causality::Output).map(|var| var.vr()).collect();
    let inputs = [RealVar::y_S.vr(), RealVar::F_A.vr()];
    let h = 2.5e-3;
    for k in 0..steps {
        inst.set_real(&inputs, &input(k));
        inst.do_step(k as f64 * h, h);
        let flags: Vec<f64> = inst.get_boolean(&booleans).into_iter().map(f64::from).collect();
        line(out, &format!("{label} {k}"), &[inst.get_real(&outputs), flags].concat());
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [path, skyhook, body] = args.as_slice() else {
        panic!("usage: platform_scenario QUARTERCAR-LIBRARY SKYHOOK-LIBRARY BODY-LIBRARY")
    };
    let api = Api::load(std::path::Path::new(path));
    let mut out = String::new();

    let car = Instance::new(&api, CO_SIMULATION, c"scenario", &[]);
    co_simulation(&mut out, "cs-triangle", &car, 400, |k| [triangle(k, 160, 0.04), triangle(k + 40, 100, 300.0)]);
    drop(car);

    for (label, road) in [("cs-sine-road", 6), ("cs-iso-road", 7)] {
        let inst = Instance::new(&api, CO_SIMULATION, c"scenario", &[(IntegerVar::roadType, road)]);
        co_simulation(&mut out, label, &inst, 400, |_| [0.0, 0.0]);
    }

    let me = Instance::new(&api, MODEL_EXCHANGE, c"scenario", &[]);
    let states = md::CONTINUOUS_STATES.len();
    for j in 0..8 {
        let t = j as f64 * 0.125;
        let x: Vec<f64> = (0..states).map(|i| triangle(3 * j + i, 7, 0.02 * (i + 1) as f64)).collect();
        let mut dx = vec![0.0; states];
        let mut z = vec![0.0; md::NUMBER_OF_EVENT_INDICATORS];
        me.set_real(&[RealVar::y_S.vr()], &[triangle(j, 5, 0.03)]);
        // SAFETY: live instance; the arrays have the declared lengths.
        unsafe {
            assert_eq!((api.set_time)(me.c, t), OK);
            assert_eq!((api.set_continuous_states)(me.c, x.as_ptr(), x.len()), OK);
            assert_eq!((api.get_derivatives)(me.c, dx.as_mut_ptr(), dx.len()), OK);
            assert_eq!((api.get_event_indicators)(me.c, z.as_mut_ptr(), z.len()), OK);
        }
        line(&mut out, &format!("me {j}"), &[dx, z].concat());
    }
    drop(me);

    let quartercar = Fmu::load(path, "modelDescription.xml");
    let skyhook = Fmu::load(skyhook, "skyhook/modelDescription.xml");
    let body = Fmu::load(body, "body/modelDescription.xml");
    for fmi3 in [false, true] {
        let v = if fmi3 { "fmi3" } else { "fmi2" };
        let iso_lift_off = [("roadType", Start::Int(7)), ("tireLiftOff", Start::Bool(true))];
        quartercar.run(&mut out, &format!("{v} iso-lift-off"), fmi3, &iso_lift_off, 20_000, 1e-3, 100, |_| vec![]);
        let rough = [
            ("roadType", Start::Int(7)),
            ("roadClass", Start::Int(5)),
            ("tireLiftOff", Start::Bool(true)),
            ("travelLimit", Start::Real(0.02)),
        ];
        let rows = quartercar.run(&mut out, &format!("{v} iso-e-contact"), fmi3, &rough, 2_000, 1e-3, 1, |_| vec![]);
        // The run covers what it is for: the tyre lifts off and lands, the stops engage.
        let (contact, travel) = (quartercar.column("contact"), quartercar.column("suspensionTravel"));
        assert!(rows.iter().any(|r| r[contact] == 0.0) && rows.iter().any(|r| r[contact] == 1.0), "{v}: no lift-off");
        assert!(rows.iter().any(|r| r[travel].abs() > 0.02), "{v}: the bump stops never engage");
        let corner = [("bodyExternal", Start::Bool(true))];
        quartercar.run(&mut out, &format!("{v} corner"), fmi3, &corner, 400, 2.5e-3, 1, |k| {
            vec![("y_B", triangle(k, 160, 0.03)), ("v_B", triangle(k + 40, 160, 0.3)), ("F_A", triangle(k, 100, 200.0))]
        });
        skyhook.run(&mut out, &format!("{v} skyhook"), fmi3, &[("F_max", Start::Real(150.0))], 400, 2.5e-3, 1, |k| {
            vec![("v_A", triangle(k, 160, 0.12)), ("v_R", triangle(k + 40, 100, 0.5))]
        });
        body.run(&mut out, &format!("{v} body"), fmi3, &[], 400, 2.5e-3, 1, |k| {
            let f = |j: usize| triangle(k + 30 * j, 80 + 20 * j, 500.0 + 100.0 * j as f64);
            vec![("F_FL", f(0)), ("F_FR", f(1)), ("F_RL", f(2)), ("F_RR", f(3))]
        });
    }

    print!("{out}");
}

/// A start value set before initialization.
#[derive(Clone, Copy)]
enum Start {
    Real(f64),
    Int(i32),
    Bool(bool),
}

/// One FMU binary driven through FMI 2.0 or FMI 3.0 by name, its variables
/// read from its FMI 2.0 modelDescription.xml (the FMI 3.0 description has
/// the same value references).
struct Fmu {
    lib: libloading::Library,
    guid: std::ffi::CString,
    /// (name, value reference, causality, type element) of every variable.
    vars: Vec<(String, u32, String, String)>,
}

/// The value of `attr="…"` in `text`.
fn attribute<'a>(text: &'a str, attr: &str) -> Option<&'a str> {
    let start = text.find(&format!(" {attr}=\""))? + attr.len() + 3;
    text[start..].split('"').next()
}

type Ptr = *mut std::ffi::c_void;

unsafe extern "C" fn fmi3_logger(
    _env: Ptr,
    _status: c_int,
    _category: *const std::ffi::c_char,
    _message: *const std::ffi::c_char,
) {
}

impl Fmu {
    fn load(library: &str, xml: &str) -> Self {
        let text = std::fs::read_to_string(xml).unwrap_or_else(|e| panic!("{xml}: {e}"));
        let guid = attribute(&text, "guid").unwrap_or_else(|| panic!("{xml}: no guid"));
        let vars = text
            .split("<ScalarVariable")
            .skip(1)
            .map(|v| {
                let head = v.split("</ScalarVariable>").next().unwrap_or(v);
                let ty = ["Real", "Integer", "Boolean", "String"]
                    .into_iter()
                    .find(|t| head.contains(&format!("<{t}")))
                    .unwrap_or_else(|| panic!("{xml}: a variable without type"));
                let get = |a: &str| attribute(head, a).unwrap_or("").to_owned();
                let vr = get("valueReference").parse().unwrap_or_else(|e| panic!("{xml}: valueReference: {e}"));
                (get("name"), vr, get("causality"), ty.to_owned())
            })
            .collect();
        // SAFETY: loading runs the library's initialisers; the FMUs define none of their own.
        let lib = unsafe { libloading::Library::new(library) }.unwrap_or_else(|e| panic!("cannot load {library}: {e}"));
        Self { lib, guid: std::ffi::CString::new(guid).expect("GUID without NUL"), vars }
    }

    fn vr(&self, name: &str) -> u32 {
        self.vars.iter().find(|v| v.0 == name).unwrap_or_else(|| panic!("no variable {name}")).1
    }

    /// The C function `name` as the pointer type `T`.
    fn sym<T: Copy>(&self, name: &str) -> T {
        // SAFETY: `T` is the FMI prototype of `name` at every call site.
        *unsafe { self.lib.get::<T>(name.as_bytes()) }.unwrap_or_else(|e| panic!("{name}: {e}"))
    }

    /// The outputs a run reads: every Real output, then every Boolean one.
    fn outputs(&self) -> (Vec<u32>, Vec<u32>) {
        let of = |ty: &str| self.vars.iter().filter(|v| v.2 == "output" && v.3 == ty).map(|v| v.1).collect();
        (of("Real"), of("Boolean"))
    }

    /// The column of output `name` in the rows [`Fmu::run`] returns.
    fn column(&self, name: &str) -> usize {
        let (reals, booleans) = self.outputs();
        let vr = self.vr(name);
        reals.iter().chain(&booleans).position(|o| *o == vr).unwrap_or_else(|| panic!("{name} is no output"))
    }

    /// A Co-Simulation run from t = 0: `starts` set before initialization,
    /// `inputs(k)` before step k, every Real and Boolean output (as 0 or 1)
    /// printed after every `every`-th step (y_A, if there is one, after every
    /// step). Returns the outputs after each step.
    #[allow(clippy::too_many_arguments)]
    fn run(
        &self,
        out: &mut String,
        label: &str,
        fmi3: bool,
        starts: &[(&str, Start)],
        steps: usize,
        h: f64,
        every: usize,
        inputs: impl Fn(usize) -> Vec<(&'static str, f64)>,
    ) -> Vec<Vec<f64>> {
        let (outputs, booleans) = self.outputs();
        let y_a = self.vars.iter().find(|v| v.0 == "y_A").map(|v| v.1);
        let mut values = vec![0.0; outputs.len()];
        let mut flags = vec![0_u8; 4 * booleans.len()];
        let mut rows = Vec::with_capacity(steps);
        let inst = if fmi3 { self.start3(starts) } else { self.start2(starts) };
        for k in 0..steps {
            let (vrs, vals): (Vec<u32>, Vec<f64>) = inputs(k).into_iter().map(|(n, x)| (self.vr(n), x)).unzip();
            let t = k as f64 * h;
            // SAFETY: live instance of this library; each array holds the count passed with it.
            unsafe {
                if fmi3 {
                    type SetF64 = unsafe extern "C" fn(Ptr, *const u32, usize, *const f64, usize) -> c_int;
                    type Step =
                        unsafe extern "C" fn(Ptr, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> c_int;
                    type GetF64 = unsafe extern "C" fn(Ptr, *const u32, usize, *mut f64, usize) -> c_int;
                    let set: SetF64 = self.sym("fmi3SetFloat64");
                    assert_eq!(set(inst, vrs.as_ptr(), vrs.len(), vals.as_ptr(), vals.len()), OK);
                    let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
                    let step: Step = self.sym("fmi3DoStep");
                    assert_eq!(
                        step(inst, t, h, true, &mut event, &mut terminate, &mut early, &mut last),
                        OK,
                        "{label} {k}"
                    );
                    let get: GetF64 = self.sym("fmi3GetFloat64");
                    assert_eq!(get(inst, outputs.as_ptr(), outputs.len(), values.as_mut_ptr(), values.len()), OK);
                    type GetBool = unsafe extern "C" fn(Ptr, *const u32, usize, *mut bool, usize) -> c_int;
                    let get: GetBool = self.sym("fmi3GetBoolean");
                    let p = flags.as_mut_ptr().cast::<bool>();
                    assert_eq!(get(inst, booleans.as_ptr(), booleans.len(), p, booleans.len()), OK);
                } else {
                    type SetReal = unsafe extern "C" fn(Ptr, *const u32, usize, *const f64) -> c_int;
                    type Step = unsafe extern "C" fn(Ptr, f64, f64, c_int) -> c_int;
                    type GetReal = unsafe extern "C" fn(Ptr, *const u32, usize, *mut f64) -> c_int;
                    let set: SetReal = self.sym("fmi2SetReal");
                    assert_eq!(set(inst, vrs.as_ptr(), vrs.len(), vals.as_ptr()), OK);
                    let step: Step = self.sym("fmi2DoStep");
                    assert_eq!(step(inst, t, h, 1), OK, "{label} {k}");
                    let get: GetReal = self.sym("fmi2GetReal");
                    assert_eq!(get(inst, outputs.as_ptr(), outputs.len(), values.as_mut_ptr()), OK);
                    type GetBool = unsafe extern "C" fn(Ptr, *const u32, usize, *mut c_int) -> c_int;
                    let get: GetBool = self.sym("fmi2GetBoolean");
                    let p = flags.as_mut_ptr().cast::<c_int>();
                    assert_eq!(get(inst, booleans.as_ptr(), booleans.len(), p), OK);
                }
            }
            // fmi3Boolean is one byte, fmi2Boolean an int: 0 is false either way.
            let truth = |i: usize| {
                let bytes = if fmi3 { &flags[i..=i] } else { &flags[4 * i..4 * i + 4] };
                f64::from(u8::from(bytes.iter().any(|b| *b != 0)))
            };
            let row: Vec<f64> = values.iter().copied().chain((0..booleans.len()).map(truth)).collect();
            if (k + 1) % every == 0 {
                line(out, &format!("{label} {k}"), &row);
            } else if let Some(i) = y_a.and_then(|vr| outputs.iter().position(|o| *o == vr)) {
                line(out, &format!("{label} {k} y_A"), &values[i..=i]);
            }
            rows.push(row);
        }
        let free: unsafe extern "C" fn(Ptr) = self.sym(if fmi3 { "fmi3FreeInstance" } else { "fmi2FreeInstance" });
        // SAFETY: created by this library's instantiate, freed once.
        unsafe { free(inst) }
        rows
    }

    /// An FMI 2.0 Co-Simulation instance, initialized at t = 0.
    fn start2(&self, starts: &[(&str, Start)]) -> Ptr {
        #[repr(C)]
        struct Callbacks {
            logger: Option<unsafe extern "C" fn()>,
            allocate: *const std::ffi::c_void,
            free: *const std::ffi::c_void,
            step_finished: *const std::ffi::c_void,
            env: Ptr,
        }
        // fmi2CallbackLogger is variadic; with loggingOn = false it is never called.
        unsafe extern "C" fn no_log() {}
        static CALLBACKS: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
        let callbacks = *CALLBACKS.get_or_init(|| {
            let c = Callbacks {
                logger: Some(no_log),
                allocate: std::ptr::null(),
                free: std::ptr::null(),
                step_finished: std::ptr::null(),
                env: std::ptr::null_mut(),
            };
            Box::into_raw(Box::new(c)) as usize
        });
        type Instantiate = unsafe extern "C" fn(
            *const std::ffi::c_char,
            c_int,
            *const std::ffi::c_char,
            *const std::ffi::c_char,
            usize,
            c_int,
            c_int,
        ) -> Ptr;
        let instantiate: Instantiate = self.sym("fmi2Instantiate");
        // SAFETY: valid strings and callbacks that live for the process.
        let c = unsafe {
            instantiate(c"scenario".as_ptr(), CO_SIMULATION, self.guid.as_ptr(), c"".as_ptr(), callbacks, 0, 0)
        };
        assert!(!c.is_null(), "fmi2Instantiate returned NULL");
        for (name, value) in starts {
            let vr = self.vr(name);
            // SAFETY: live instance; one-element arrays.
            let status = unsafe {
                match *value {
                    Start::Real(x) => self
                        .sym::<unsafe extern "C" fn(Ptr, *const u32, usize, *const f64) -> c_int>("fmi2SetReal")(
                        c, &vr, 1, &x,
                    ),
                    Start::Int(i) => self
                        .sym::<unsafe extern "C" fn(Ptr, *const u32, usize, *const c_int) -> c_int>("fmi2SetInteger")(
                        c, &vr, 1, &i,
                    ),
                    Start::Bool(b) => {
                        let b = c_int::from(b);
                        self.sym::<unsafe extern "C" fn(Ptr, *const u32, usize, *const c_int) -> c_int>(
                            "fmi2SetBoolean",
                        )(c, &vr, 1, &b)
                    }
                }
            };
            assert_eq!(status, OK, "set {name}");
        }
        // SAFETY: live instance.
        unsafe {
            let setup: unsafe extern "C" fn(Ptr, c_int, f64, f64, c_int, f64) -> c_int =
                self.sym("fmi2SetupExperiment");
            assert_eq!(setup(c, 0, 0.0, 0.0, 0, 0.0), OK);
            let enter: unsafe extern "C" fn(Ptr) -> c_int = self.sym("fmi2EnterInitializationMode");
            assert_eq!(enter(c), OK);
            let exit: unsafe extern "C" fn(Ptr) -> c_int = self.sym("fmi2ExitInitializationMode");
            assert_eq!(exit(c), OK);
        }
        c
    }

    /// An FMI 3.0 Co-Simulation instance, initialized at t = 0.
    fn start3(&self, starts: &[(&str, Start)]) -> Ptr {
        type Instantiate = unsafe extern "C" fn(
            *const std::ffi::c_char,
            *const std::ffi::c_char,
            *const std::ffi::c_char,
            bool,
            bool,
            bool,
            bool,
            *const u32,
            usize,
            Ptr,
            unsafe extern "C" fn(Ptr, c_int, *const std::ffi::c_char, *const std::ffi::c_char),
            *const std::ffi::c_void,
        ) -> Ptr;
        let instantiate: Instantiate = self.sym("fmi3InstantiateCoSimulation");
        // SAFETY: valid strings and callback; no intermediate update.
        let c = unsafe {
            instantiate(
                c"scenario".as_ptr(),
                self.guid.as_ptr(),
                c"".as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                fmi3_logger,
                std::ptr::null(),
            )
        };
        assert!(!c.is_null(), "fmi3InstantiateCoSimulation returned NULL");
        for (name, value) in starts {
            let vr = self.vr(name);
            // SAFETY: live instance; one-element arrays.
            let status = unsafe {
                match *value {
                    Start::Real(x) => self
                        .sym::<unsafe extern "C" fn(Ptr, *const u32, usize, *const f64, usize) -> c_int>(
                            "fmi3SetFloat64",
                        )(c, &vr, 1, &x, 1),
                    Start::Int(i) => self
                        .sym::<unsafe extern "C" fn(Ptr, *const u32, usize, *const i32, usize) -> c_int>(
                            "fmi3SetInt32",
                        )(c, &vr, 1, &i, 1),
                    Start::Bool(b) => self
                        .sym::<unsafe extern "C" fn(Ptr, *const u32, usize, *const bool, usize) -> c_int>(
                            "fmi3SetBoolean",
                        )(c, &vr, 1, &b, 1),
                }
            };
            assert_eq!(status, OK, "set {name}");
        }
        // SAFETY: live instance.
        unsafe {
            let enter: unsafe extern "C" fn(Ptr, bool, f64, f64, bool, f64) -> c_int =
                self.sym("fmi3EnterInitializationMode");
            assert_eq!(enter(c, false, 0.0, 0.0, false, 0.0), OK);
            let exit: unsafe extern "C" fn(Ptr) -> c_int = self.sym("fmi3ExitInitializationMode");
            assert_eq!(exit(c), OK);
        }
        c
    }
}
