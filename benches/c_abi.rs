//! C-ABI benchmark of the QuarterCar FMU binary (`cargo xtask bench`, or
//! `cargo bench --bench c_abi -- [--so PATH] [--baseline PATH] [--json PATH] [--quick]`).
//! With `--baseline`, an A/B run: both libraries in one process, the cases
//! run in alternating rounds, and the ratios printed (see `ab`).
//!
//! The release `.so` is loaded with dlopen (libloading) and driven through its
//! exported FMI 2.0 functions, exactly as a master calls them. Each case is
//! timed over several runs of many iterations; the table shows the median of
//! the runs (ns per iteration) and the fastest and slowest run. Inputs change
//! every iteration (from a precomputed table, so no libm call is timed).
//!
//! Not a libtest harness (`harness = false` in Cargo.toml): `cargo bench`
//! passes `--bench`, which is accepted and ignored.

use quartercar::fmi::Causality;
use quartercar::md::{IntegerVar, RealVar};
use std::ffi::c_int;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

#[path = "support/fmi2_loader.rs"]
mod fmi2_loader;
use fmi2_loader::{Api, CO_SIMULATION, Instance, MODEL_EXCHANGE, OK, S};

/// A benchmark instance, initialized: the default car, or on a built-in road (`roadType`).
fn instance(api: &Api, fmu_type: c_int, road_type: Option<c_int>) -> Instance<'_> {
    let road: Vec<(IntegerVar, c_int)> = road_type.map(|r| (IntegerVar::roadType, r)).into_iter().collect();
    Instance::new(api, fmu_type, c"bench", &road)
}

/// The result of one case: ns per iteration of every run.
struct Case {
    name: &'static str,
    key: &'static str,
    iters: usize,
    runs_ns: Vec<f64>,
}

impl Case {
    fn sorted(&self) -> Vec<f64> {
        let mut v = self.runs_ns.clone();
        v.sort_by(f64::total_cmp);
        v
    }
    fn median(&self) -> f64 {
        let v = self.sorted();
        let n = v.len();
        if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
    }
}

/// The cases measured so far, and which to run.
struct Bench {
    runs: usize,
    only: Option<String>,
    cases: Vec<Case>,
}

impl Bench {
    /// Time `runs` runs of `iters` iterations of `body(k)` (k counts on across
    /// runs, so the simulation continues), after one warm-up run of `iters / 10`.
    /// With `--only KEY`, other cases are skipped.
    fn measure(&mut self, name: &'static str, key: &'static str, iters: usize, mut body: impl FnMut(usize)) {
        if self.only.as_deref().is_some_and(|only| !only.split(',').any(|k| k == key)) {
            return;
        }
        let mut k = 0;
        for _ in 0..iters / 10 {
            body(k);
            k += 1;
        }
        let mut runs_ns = Vec::with_capacity(self.runs);
        for _ in 0..self.runs {
            let start = Instant::now();
            for _ in 0..iters {
                body(k);
                k += 1;
            }
            runs_ns.push(start.elapsed().as_nanos() as f64 / iters as f64);
        }
        let case = Case { name, key, iters, runs_ns };
        eprintln!("  measured {:<64} median {:>10.1} ns", case.name, case.median());
        match self.cases.iter_mut().find(|c| c.key == key) {
            // A/B rounds: the runs of every round, per case.
            Some(seen) => seen.runs_ns.extend(case.runs_ns),
            None => self.cases.push(case),
        }
    }
}

/// Precomputed, changing inputs [y_S, F_A] and ME states (bounded, smooth).
const TABLE: usize = 4096;

fn input_table() -> Vec<[f64; 2]> {
    (0..TABLE).map(|k| [0.02 * (k as f64 * 0.0123).sin(), 300.0 * (k as f64 * 0.0071).cos()]).collect()
}

fn state_table() -> Vec<[f64; 4]> {
    (0..TABLE)
        .map(|k| {
            let s = k as f64 * 0.011;
            [0.01 * s.sin(), 0.1 * s.cos(), 0.003 * (2.0 * s).sin(), 0.05 * (3.0 * s).cos()]
        })
        .collect()
}

struct Options {
    so: PathBuf,
    /// A/B against this library (`--baseline PATH`).
    baseline: Option<PathBuf>,
    json: Option<PathBuf>,
    runs: usize,
    iters: usize,
    expm_iters: usize,
    only: Option<String>,
}

fn number(arg: Option<String>) -> usize {
    arg.and_then(|a| a.parse().ok()).unwrap_or_else(|| panic!("--runs and --iters need a positive integer"))
}

fn options() -> Options {
    let mut so = std::env::var_os("QUARTERCAR_SO").map(PathBuf::from);
    let mut json = None;
    let mut only = None;
    let mut baseline = None;
    let (mut runs, mut iters, mut expm_iters) = (9, 1_000_000, 50_000);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--bench" => {}
            "--so" => so = args.next().map(PathBuf::from),
            "--json" => json = args.next().map(PathBuf::from),
            "--baseline" => baseline = args.next().map(PathBuf::from),
            // A smoke run (e.g. while editing): not for reporting.
            "--quick" => (runs, iters, expm_iters) = (3, 100_000, 2_000),
            // For profiling one case, e.g. under callgrind: --only step_line --runs 1 --iters 100000.
            "--only" => only = args.next(),
            "--runs" => runs = number(args.next()),
            "--iters" => {
                iters = number(args.next());
                expm_iters = iters;
            }
            other => panic!(
                "unknown argument {other:?} (expected --so PATH, --baseline PATH, --json PATH, --quick, --only KEY, --runs N, --iters N)"
            ),
        }
    }
    let so =
        so.unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/target/release/libquartercar.so")));
    Options { so, baseline, json, runs, iters, expm_iters, only }
}

/// A CS instance stepped by the step line, reading every output.
struct Line<'a> {
    inst: Instance<'a>,
    t: f64,
    status: S,
}

impl<'a> Line<'a> {
    fn new(api: &'a Api) -> Self {
        Self { inst: instance(api, CO_SIMULATION, None), t: 0.0, status: OK }
    }

    /// One step: set the inputs `u`, doStep(1 ms), read `outputs` into `y`;
    /// with `per_variable` one fmi2SetReal per input and one fmi2GetReal per
    /// output (as OMSimulator and libcosim call per connection), else one
    /// call each for the whole lists.
    #[inline(always)]
    fn step(&mut self, inputs: &[u32], u: &[f64; 2], outputs: &[u32], y: &mut [f64], per_variable: bool) {
        let (api, c) = (self.inst.api, self.inst.c);
        // SAFETY: live instance; every array holds the length passed with it.
        unsafe {
            if per_variable {
                for (vr, v) in inputs.iter().zip(u) {
                    self.status |= (api.set_real)(c, vr, 1, v);
                }
                self.status |= (api.do_step)(c, self.t, 1e-3, 1);
                for (vr, v) in outputs.iter().zip(y.iter_mut()) {
                    self.status |= (api.get_real)(c, vr, 1, v);
                }
            } else {
                self.status |= (api.set_real)(c, inputs.as_ptr(), inputs.len(), u.as_ptr());
                self.status |= (api.do_step)(c, self.t, 1e-3, 1);
                self.status |= (api.get_real)(c, outputs.as_ptr(), outputs.len(), y.as_mut_ptr());
            }
        }
        self.t += 1e-3;
        black_box(&y);
    }
}

fn main() {
    let opt = options();
    let loadavg = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    eprintln!("benchmarking {} ({cpus} CPUs, loadavg {})", opt.so.display(), loadavg.trim());
    if let Some(baseline) = &opt.baseline {
        return ab(&opt, baseline);
    }
    let api = Api::load(&opt.so);
    let mut bench = Bench { runs: opt.runs, only: opt.only.clone(), cases: Vec::new() };
    let outputs = accepted_outputs(&api, &xml_outputs());
    run_cases(&api, &mut bench, &opt, &outputs);
    print_table(&bench.cases);
    if let Some(path) = &opt.json {
        write_json(path, &opt.so, &bench.cases);
    }
}

/// A/B: the baseline library and the one under test loaded side by side,
/// every case run once per round for each, in alternating order (ABBA...),
/// `runs` rounds; then both tables and the ratio of each case's medians
/// and the median of the per-round ratios.
fn ab(opt: &Options, baseline: &std::path::Path) {
    let apis = [Api::load(baseline), Api::load(&opt.so)];
    // Every output of this build's XML that both libraries accept: an
    // older build without some output is compared on the list it has.
    let outputs = accepted_outputs(&apis[0], &accepted_outputs(&apis[1], &xml_outputs()));
    let left_out = xml_outputs().len() - outputs.len();
    if left_out > 0 {
        println!(
            "the all-outputs cases read {} outputs: {left_out} of the XML's are not in the baseline",
            outputs.len()
        );
    }
    let mut benches = [(); 2].map(|_| Bench { runs: 1, only: opt.only.clone(), cases: Vec::new() });
    for round in 0..opt.runs {
        let order = if round % 2 == 0 { [0, 1] } else { [1, 0] };
        for i in order {
            eprintln!("round {}/{}: {}", round + 1, opt.runs, if i == 0 { "baseline" } else { "new" });
            run_cases(&apis[i], &mut benches[i], opt, &outputs);
        }
    }
    println!("\nA (baseline): {}", baseline.display());
    print_table(&benches[0].cases);
    println!("\nB (new): {}", opt.so.display());
    print_table(&benches[1].cases);
    println!("\nA/B: {} rounds, order alternating; ns per iteration, medians; B/A - 1", opt.runs);
    println!("{:<68} {:>9} {:>9} {:>10} {:>14}", "case", "A", "B", "B/A-1", "per round");
    for a in &benches[0].cases {
        let Some(b) = benches[1].cases.iter().find(|c| c.key == a.key) else { continue };
        let mut paired: Vec<f64> = a.runs_ns.iter().zip(&b.runs_ns).map(|(x, y)| y / x).collect();
        paired.sort_by(f64::total_cmp);
        let per_round = paired[paired.len() / 2];
        println!(
            "{:<68} {:>9.2} {:>9.2} {:>+9.2}% {:>+13.2}%",
            a.name,
            a.median(),
            b.median(),
            100.0 * (b.median() / a.median() - 1.0),
            100.0 * (per_round - 1.0)
        );
    }
    if let Some(path) = &opt.json {
        write_json(path, &opt.so, &benches[1].cases);
    }
}

/// Every output of the XML this bench was built with.
fn xml_outputs() -> Vec<u32> {
    RealVar::ALL.iter().filter(|var| var.causality() == Causality::Output).map(|var| var.vr()).collect()
}

/// Those of `outputs` that the library reads without an error, in order.
fn accepted_outputs(api: &Api, outputs: &[u32]) -> Vec<u32> {
    let inst = instance(api, CO_SIMULATION, None);
    let mut v = 0.0;
    // SAFETY: live instance; one value reference, one value.
    outputs.iter().copied().filter(|vr| unsafe { (api.get_real)(inst.c, vr, 1, &mut v) } == OK).collect()
}

/// Every case, on one library; `all_outputs` is the list of the all-outputs cases.
fn run_cases(api: &Api, bench: &mut Bench, opt: &Options, all_outputs: &[u32]) {
    // The nine kinematic outputs (vr 20..=28), and every output of the XML.
    let outputs: Vec<u32> = [
        RealVar::y_A,
        RealVar::y_R,
        RealVar::v_A,
        RealVar::v_R,
        RealVar::a_A,
        RealVar::a_R,
        RealVar::suspensionTravel,
        RealVar::tireDeflection,
        RealVar::tireForce,
    ]
    .iter()
    .map(|var| var.vr())
    .collect();
    let n_all = all_outputs.len();
    let input_vrs = [RealVar::y_S.vr(), RealVar::F_A.vr()];
    let inputs = input_table();
    let states = state_table();
    let iters = opt.iters;
    let h = 1e-3;
    let mut y = vec![0.0_f64; n_all];

    // Co-Simulation: the step line and its parts, each on a fresh default car.
    for (name, key, outs) in [
        ("CS  setReal(y_S, F_A) + doStep(h = 1 ms) + getReal(9 outputs)", "step_line", &outputs[..]),
        ("CS  setReal(y_S, F_A) + doStep(h = 1 ms) + getReal(all outputs)", "step_line_all", all_outputs),
    ] {
        let inst = instance(api, CO_SIMULATION, None);
        let mut t = 0.0;
        let mut status = OK;
        bench.measure(name, key, iters, |k| {
            let u = &inputs[k % TABLE];
            // SAFETY: live instance; arrays of the given lengths (y holds every output).
            unsafe {
                status |= (api.set_real)(inst.c, input_vrs.as_ptr(), 2, u.as_ptr());
                status |= (api.do_step)(inst.c, t, h, 1);
                status |= (api.get_real)(inst.c, outs.as_ptr(), outs.len(), y.as_mut_ptr());
            }
            t += h;
            black_box(&y);
        });
        assert_eq!(status, OK, "a call of the step line failed");
        assert!(y.iter().all(|v| v.is_finite()), "outputs not finite: {y:?}");
    }
    // As fmpy and most masters step: t_k = t0 + k·1 ms and h = t_(k+1) − t_k,
    // which differs from 1 ms by up to an ulp of t (1e-11 relative at t = 100 s);
    // on the default car and on the built-in road step (roadType 1), whose
    // pieces take the linear step too.
    for (name, key, road) in [
        ("CS  the step line with h = t_(k+1) - t_k, t_k = k·1 ms (as fmpy steps)", "step_line_master_h", None),
        ("CS  the step line on the built-in road step (roadType 1), h = t_(k+1) - t_k", "step_line_road", Some(1)),
    ] {
        let inst = instance(api, CO_SIMULATION, road);
        let mut status = OK;
        bench.measure(name, key, iters, |k| {
            let u = &inputs[k % TABLE];
            let (t, t_next) = (k as f64 * h, (k + 1) as f64 * h);
            // SAFETY: live instance; arrays of the given lengths.
            unsafe {
                status |= (api.set_real)(inst.c, input_vrs.as_ptr(), 2, u.as_ptr());
                status |= (api.do_step)(inst.c, t, t_next - t, 1);
                status |= (api.get_real)(inst.c, outputs.as_ptr(), outputs.len(), y.as_mut_ptr());
            }
            black_box(&y);
        });
        assert_eq!(status, OK, "{name}: a call failed");
    }
    {
        // The inputs in another order than the XML's (F_A, y_S): fmi2SetReal
        // takes its element-wise path, not the block copy.
        let inst = instance(api, CO_SIMULATION, None);
        let reordered = [input_vrs[1], input_vrs[0]];
        let mut t = 0.0;
        let mut status = OK;
        bench.measure(
            "CS  the step line with the inputs set as (F_A, y_S), all outputs",
            "step_line_all_reordered",
            iters,
            |k| {
                let [y_s, f_a] = inputs[k % TABLE];
                // SAFETY: live instance; arrays of the given lengths.
                unsafe {
                    status |= (api.set_real)(inst.c, reordered.as_ptr(), 2, [f_a, y_s].as_ptr());
                    status |= (api.do_step)(inst.c, t, h, 1);
                    status |= (api.get_real)(inst.c, all_outputs.as_ptr(), n_all, y.as_mut_ptr());
                }
                t += h;
                black_box(&y);
            },
        );
        assert_eq!(status, OK, "a call of the reordered step line failed");
    }
    {
        let mut line = Line::new(api);
        bench.measure(
            "CS  the step line, one setReal per input, one getReal per output",
            "step_line_per_variable",
            iters,
            |k| line.step(&input_vrs, &inputs[k % TABLE], all_outputs, &mut y, true),
        );
        assert_eq!(line.status, OK, "a call of the per-variable step line failed");
    }
    {
        // What per-variable calls cost at the least: the block line plus one
        // call of an export that checks nothing (fmi2GetTypesPlatform) for
        // each call the per-variable line makes beyond the block line's three.
        let extra = input_vrs.len() + all_outputs.len() - 2;
        let mut line = Line::new(api);
        bench.measure(
            "CS  the block step line + one unchecked C call per extra per-variable call",
            "step_line_call_floor",
            iters,
            |k| {
                line.step(&input_vrs, &inputs[k % TABLE], all_outputs, &mut y, false);
                for _ in 0..extra {
                    // SAFETY: no arguments; returns a static string.
                    black_box(unsafe { (api.get_types_platform)() });
                }
            },
        );
        assert_eq!(line.status, OK, "a call of the block step line failed");
    }
    {
        let inst = instance(api, CO_SIMULATION, None);
        bench.measure("  part: setReal(y_S, F_A) alone", "set_real", iters, |k| {
            let u = &inputs[k % TABLE];
            // SAFETY: live instance; arrays of length 2.
            black_box(unsafe { (api.set_real)(inst.c, input_vrs.as_ptr(), 2, u.as_ptr()) });
        });
    }
    {
        let inst = instance(api, CO_SIMULATION, None);
        // SAFETY: live instance; a constant non-zero input so the state moves.
        unsafe { (api.set_real)(inst.c, input_vrs.as_ptr(), 2, [0.01, 100.0].as_ptr()) };
        let mut t = 0.0;
        bench.measure("  part: doStep(h = 1 ms) alone (cached discretization)", "do_step", iters, |_| {
            // SAFETY: live instance.
            black_box(unsafe { (api.do_step)(inst.c, t, h, 1) });
            t += h;
        });
    }
    {
        let inst = instance(api, CO_SIMULATION, None);
        // SAFETY: live instance.
        unsafe { (api.set_real)(inst.c, input_vrs.as_ptr(), 2, [0.01, 100.0].as_ptr()) };
        let mut status = OK;
        bench.measure("  part: doStep alone, h = t_(k+1) - t_k (as fmpy steps)", "do_step_master_h", iters, |k| {
            let (t, t_next) = (k as f64 * h, (k + 1) as f64 * h);
            // SAFETY: live instance.
            status |= unsafe { (api.do_step)(inst.c, t, t_next - t, 1) };
        });
        assert_eq!(status, OK, "a doStep failed");
    }
    for (name, key, outs) in [
        ("  part: doStep(h = 1 ms) + getReal(9 outputs)", "do_step_get_real", &outputs[..]),
        ("  part: doStep(h = 1 ms) + getReal(all outputs)", "do_step_get_real_all", all_outputs),
    ] {
        let inst = instance(api, CO_SIMULATION, None);
        // SAFETY: live instance.
        unsafe { (api.set_real)(inst.c, input_vrs.as_ptr(), 2, [0.01, 100.0].as_ptr()) };
        let mut t = 0.0;
        bench.measure(name, key, iters, |_| {
            // SAFETY: live instance; y holds every output.
            unsafe {
                black_box((api.do_step)(inst.c, t, h, 1));
                black_box((api.get_real)(inst.c, outs.as_ptr(), outs.len(), y.as_mut_ptr()));
            }
            t += h;
            black_box(&y);
        });
        if key == "do_step_get_real_all" {
            // fmpy's recorder also reads the Boolean outputs after every step.
            let booleans: Vec<u32> = quartercar::md::BooleanVar::ALL
                .iter()
                .filter(|var| var.causality() == Causality::Output)
                .map(|var| var.vr())
                .collect();
            let mut b = vec![0 as c_int; booleans.len()];
            bench.measure("  part: getBoolean(all Boolean outputs)", "get_boolean_all", iters, |_| {
                // SAFETY: live instance; arrays of equal length.
                black_box(unsafe { (api.get_boolean)(inst.c, booleans.as_ptr(), booleans.len(), b.as_mut_ptr()) });
                black_box(&b);
            });
        }
        if key == "do_step_get_real" {
            bench.measure(
                "  part: getReal(9 outputs) alone, repeated (no step in between)",
                "get_real_again",
                iters,
                |_| {
                    // SAFETY: live instance; y holds every output.
                    black_box(unsafe { (api.get_real)(inst.c, outs.as_ptr(), outs.len(), y.as_mut_ptr()) });
                    black_box(&y);
                },
            );
        }
    }
    {
        let inst = instance(api, CO_SIMULATION, None);
        let order = [1 as c_int, 1];
        let mut t = 0.0;
        let mut status = OK;
        bench.measure(
            "CS  setReal + setRealInputDerivatives + doStep (FOH) + getReal(9)",
            "foh_step_line",
            iters,
            |k| {
                let u = &inputs[k % TABLE];
                let du = [0.05 * u[1] / 300.0, 20.0 * u[0] / 0.02];
                // SAFETY: live instance; arrays of the given lengths.
                unsafe {
                    status |= (api.set_real)(inst.c, input_vrs.as_ptr(), 2, u.as_ptr());
                    status |=
                        (api.set_real_input_derivatives)(inst.c, input_vrs.as_ptr(), 2, order.as_ptr(), du.as_ptr());
                    status |= (api.do_step)(inst.c, t, h, 1);
                    status |= (api.get_real)(inst.c, outputs.as_ptr(), outputs.len(), y.as_mut_ptr());
                }
                t += h;
                black_box(&y);
            },
        );
        assert_eq!(status, OK, "a call of the FOH step line failed");
        assert!(y.iter().all(|v| v.is_finite()), "outputs not finite: {y:?}");
    }
    // Every step at a new h: 4096 distinct values in [0.9, 1.1] ms, cycled,
    // so the two-entry caches (the previous two h) never hit: an adaptive master.
    let new_hs: Vec<f64> = (0..TABLE).map(|k| 0.9e-3 + 0.2e-3 * ((k * 2749) % TABLE) as f64 / TABLE as f64).collect();
    {
        let inst = instance(api, CO_SIMULATION, None);
        let mut t = 0.0;
        let mut status = OK;
        bench.measure(
            "CS  the step line (9 outputs) at a new h each step (cache miss)",
            "step_line_new_h",
            opt.expm_iters,
            |k| {
                let u = &inputs[k % TABLE];
                let hk = new_hs[k % TABLE];
                // SAFETY: live instance; arrays of the given lengths.
                unsafe {
                    status |= (api.set_real)(inst.c, input_vrs.as_ptr(), 2, u.as_ptr());
                    status |= (api.do_step)(inst.c, t, hk, 1);
                    status |= (api.get_real)(inst.c, outputs.as_ptr(), outputs.len(), y.as_mut_ptr());
                }
                t += hk;
                black_box(&y);
            },
        );
        assert_eq!(status, OK, "a step line at a new h failed");
    }
    {
        let inst = instance(api, CO_SIMULATION, None);
        // SAFETY: live instance.
        unsafe { (api.set_real)(inst.c, input_vrs.as_ptr(), 2, [0.01, 100.0].as_ptr()) };
        let mut t = 0.0;
        let mut status = OK;
        bench.measure("CS  doStep at a new h each step (cache miss)", "do_step_new_h", opt.expm_iters, |k| {
            let hk = new_hs[k % TABLE];
            // SAFETY: live instance.
            status |= unsafe { (api.do_step)(inst.c, t, hk, 1) };
            t += hk;
        });
        assert_eq!(status, OK, "a doStep at a new h failed");
    }
    // The built-in sine road (roadType 6): the piecewise step, 5 sub-steps of
    // 1 ms per 5 ms step, at a fixed h and at a new h in [4.5, 5.5] ms each step.
    for (name, key, new_h) in [
        ("CS  sine road (roadType 6), doStep(h = 5 ms, 5 sub-steps) + getReal(9)", "road_sub_steps", false),
        ("CS  sine road (roadType 6), the same at a new h each step", "road_sub_steps_new_h", true),
    ] {
        let inst = instance(api, CO_SIMULATION, Some(6));
        let mut t = 0.0;
        let mut status = OK;
        let iters = if new_h { opt.expm_iters } else { opt.expm_iters.max(opt.iters / 10) };
        bench.measure(name, key, iters, |k| {
            let hk = if new_h { 5.0 * new_hs[k % TABLE] } else { 5e-3 };
            // SAFETY: live instance; arrays of the given lengths.
            unsafe {
                status |= (api.do_step)(inst.c, t, hk, 1);
                status |= (api.get_real)(inst.c, outputs.as_ptr(), outputs.len(), y.as_mut_ptr());
            }
            t += hk;
            black_box(&y);
        });
        assert_eq!(status, OK, "{name}: a call failed");
    }
    {
        // The ride metrics' Wk filter alone (the library linked into this
        // harness, not the .so, in an A/B run too): 8 states, 4 sections, at
        // a fixed and a new h.
        use quartercar::physics::metrics::{RideMetrics, Sample, WkFilter};
        let filter = WkFilter::new();
        for (name, key, new_h) in [
            ("lib Wk filter step (RideMetrics::add), h = 1 ms", "wk_step", false),
            ("lib Wk filter step at a new h each step", "wk_step_new_h", true),
        ] {
            let mut metrics = RideMetrics::start(Sample::default());
            let mut t = 0.0;
            let mut ok = true;
            bench.measure(name, key, if new_h { opt.expm_iters } else { opt.iters }, |k| {
                let hk = if new_h { new_hs[k % TABLE] } else { 1e-3 };
                let a = inputs[k % TABLE][0] * 50.0;
                ok &= metrics.add(&filter, hk, t, Sample { a_body: a, travel: 0.0, tire_force: 0.0 });
                t += hk;
                black_box(&metrics);
            });
            assert!(ok, "{name}: a metrics step was refused");
        }
    }

    road_cases(api, bench, opt, &new_hs);

    // Model Exchange, in continuous-time mode.
    {
        let inst = instance(api, MODEL_EXCHANGE, None);
        // SAFETY: live instance.
        unsafe { (api.set_real)(inst.c, input_vrs.as_ptr(), 2, [0.01, 100.0].as_ptr()) };
        let mut dx = [0.0_f64; 4];
        bench.measure("ME  setContinuousStates(4) + getDerivatives(4)", "me_set_states_get_derivatives", iters, |k| {
            let x = &states[k % TABLE];
            // SAFETY: live instance; arrays of 4.
            unsafe {
                black_box((api.set_continuous_states)(inst.c, x.as_ptr(), 4));
                black_box((api.get_derivatives)(inst.c, dx.as_mut_ptr(), 4));
            }
            black_box(&dx);
        });
        bench.measure("ME  getDerivatives(4) alone", "me_get_derivatives", iters, |_| {
            // SAFETY: live instance; array of 4.
            black_box(unsafe { (api.get_derivatives)(inst.c, dx.as_mut_ptr(), 4) });
            black_box(&dx);
        });
        bench.measure(
            "ME  setTime + setContinuousStates(4) + getDerivatives(4)",
            "me_set_time_states_get_derivatives",
            iters,
            |k| {
                let x = &states[k % TABLE];
                // SAFETY: live instance; arrays of 4.
                unsafe {
                    black_box((api.set_time)(inst.c, k as f64 * 1e-4));
                    black_box((api.set_continuous_states)(inst.c, x.as_ptr(), 4));
                    black_box((api.get_derivatives)(inst.c, dx.as_mut_ptr(), 4));
                }
                black_box(&dx);
            },
        );
        assert!(dx.iter().all(|v| v.is_finite()));
    }
}

/// The built-in roads as users run them: start values set before
/// initialization, then doStep(h = 1 ms) + one getReal (y_A), each run
/// `ROAD_STEPS` steps of the simulation going on; the new-h probes of the
/// same work; and one pass of 360 `sin_cos` (libm, as the physics calls it).
fn road_cases(api: &Api, bench: &mut Bench, opt: &Options, new_hs: &[f64]) {
    use quartercar::md::BooleanVar;
    let lift = BooleanVar::tireLiftOff.vr();
    let y_a = [RealVar::y_A.vr()];
    let h = 1e-3;
    let steps = if opt.iters < ROAD_STEPS { opt.iters } else { ROAD_STEPS };
    let cases: [RoadCase; 7] = [
        ("road  flat (roadType 0): doStep(1 ms) + getReal(y_A)", "road_flat", vec![], vec![]),
        ("road  step (roadType 1)", "road_step", vec![(IntegerVar::roadType, 1)], vec![]),
        ("road  half-sine bump (roadType 3)", "road_bump", vec![(IntegerVar::roadType, 3)], vec![]),
        ("road  sine (roadType 6)", "road_sine", vec![(IntegerVar::roadType, 6)], vec![]),
        ("road  ISO 8608 class B (roadType 7)", "road_iso_b", vec![(IntegerVar::roadType, 7)], vec![]),
        ("road  ISO 8608 class B + tireLiftOff", "road_iso_b_lift", vec![(IntegerVar::roadType, 7)], vec![lift]),
        (
            "road  ISO 8608 class E + tireLiftOff",
            "road_iso_e_lift",
            vec![(IntegerVar::roadType, 7), (IntegerVar::roadClass, 5)],
            vec![lift],
        ),
    ];
    for (name, key, integers, booleans) in cases {
        let inst = Instance::with_start(api, CO_SIMULATION, c"bench", &integers, &booleans);
        let mut status = OK;
        let mut v = 0.0;
        bench.measure(name, key, steps, |k| {
            // SAFETY: live instance; one value reference, one value.
            unsafe {
                status |= (api.do_step)(inst.c, k as f64 * h, h, 1);
                status |= (api.get_real)(inst.c, y_a.as_ptr(), 1, &mut v);
            }
            black_box(v);
        });
        assert_eq!(status, OK, "{name}: a call failed");
    }
    // A new h each step against the fixed h, the same work: setReal(y_S) +
    // doStep + getReal(y_A) on the flat road; doStep + getReal(y_A) on ISO B.
    let y_s = [RealVar::y_S.vr()];
    for (name, key, road, new_h) in [
        ("road  flat: setReal(y_S) + doStep(1 ms) + getReal(y_A)", "probe_flat", None, false),
        ("road  flat: the same at a new h each step", "probe_flat_new_h", None, true),
        ("road  ISO B: doStep(1 ms) + getReal(y_A) (as road_iso_b)", "probe_iso", Some(7), false),
        ("road  ISO B: the same at a new h each step", "probe_iso_new_h", Some(7), true),
    ] {
        let inst = instance(api, CO_SIMULATION, road);
        let mut status = OK;
        let (mut t, mut v) = (0.0, 0.0);
        let flat = road.is_none();
        bench.measure(name, key, if flat { steps } else { steps / 4 }, |k| {
            let hk = if new_h { new_hs[k % TABLE] } else { h };
            // SAFETY: live instance; one value reference, one value.
            unsafe {
                if flat {
                    status |= (api.set_real)(inst.c, y_s.as_ptr(), 1, &(0.01 * (k % 7) as f64));
                }
                status |= (api.do_step)(inst.c, t, hk, 1);
                status |= (api.get_real)(inst.c, y_a.as_ptr(), 1, &mut v);
            }
            t += hk;
            black_box(v);
        });
        assert_eq!(status, OK, "{name}: a call failed");
    }
    read_after_set(api, bench, steps / 4);
    // The floor of a new h on the ISO road: one pass of 360 sin_cos, as the
    // physics evaluates a sinusoid (libm, the argument taken exactly).
    let omegas: Vec<f64> = (0..360).map(|k| 0.9 * 1.02_f64.powi(k)).collect();
    bench.measure("lib 360 x phase_sin_cos (the floor of a new h on ISO)", "sincos_360", steps / 4, |k| {
        let t = 20.0 + k as f64 * 1e-3;
        let mut acc = 0.0;
        for w in &omegas {
            let (s, c) = quartercar::physics::road::phase_sin_cos(*w, black_box(t), 0.3);
            acc += s + c;
        }
        black_box(acc);
    });
}

/// Read-after-set on the ISO B road: the same calls per step (setReal(F_A),
/// doStep(1 ms), getReal(all outputs)) in three orders, on one instance per
/// order: the step line; the read first; the input set between the step and
/// the read (outputs with direct feedthrough of F_A are stale when read); and
/// the step and read without the setReal, for what setting an input costs.
/// The orders run in rounds (one run each, order reversed every other round),
/// so that a slow phase of the machine hits them alike; medians of the rounds.
fn read_after_set(api: &Api, bench: &mut Bench, iters: usize) {
    let f_a = [RealVar::F_A.vr()];
    let outputs = xml_outputs();
    let h = 1e-3;
    const ORDERS: [(&str, &str); 4] = [
        ("ISO B: setReal(F_A) + doStep(1 ms) + getReal(all outputs)", "iso_set_step_get"),
        ("ISO B: getReal(all outputs) + setReal(F_A) + doStep(1 ms)", "iso_get_set_step"),
        ("ISO B: doStep(1 ms) + setReal(F_A) + getReal(all outputs)", "iso_step_set_get"),
        ("ISO B: doStep(1 ms) + getReal(all outputs), no setReal", "iso_step_get"),
    ];
    let insts: Vec<Instance<'_>> = ORDERS.iter().map(|_| instance(api, CO_SIMULATION, Some(7))).collect();
    let mut t = [0.0_f64; ORDERS.len()];
    let mut y = vec![0.0_f64; outputs.len()];
    let mut status = OK;
    let runs = std::mem::replace(&mut bench.runs, 1);
    for round in 0..runs.max(3) {
        for j in 0..ORDERS.len() {
            let i = if round % 2 == 0 { j } else { ORDERS.len() - 1 - j };
            let (name, key) = ORDERS[i];
            let c = insts[i].c;
            let t = &mut t[i];
            bench.measure(name, key, iters, |k| {
                let force = 100.0 * ((k % 11) as f64 - 5.0);
                let (set, step, get) = (api.set_real, api.do_step, api.get_real);
                let (n, yp) = (outputs.len(), y.as_mut_ptr());
                // SAFETY: live instance; arrays of the given lengths.
                unsafe {
                    status |= match i {
                        0 => set(c, f_a.as_ptr(), 1, &force) | step(c, *t, h, 1) | get(c, outputs.as_ptr(), n, yp),
                        1 => get(c, outputs.as_ptr(), n, yp) | set(c, f_a.as_ptr(), 1, &force) | step(c, *t, h, 1),
                        2 => step(c, *t, h, 1) | set(c, f_a.as_ptr(), 1, &force) | get(c, outputs.as_ptr(), n, yp),
                        _ => step(c, *t, h, 1) | get(c, outputs.as_ptr(), n, yp),
                    };
                }
                *t += h;
                black_box(&y);
            });
        }
    }
    bench.runs = runs;
    assert_eq!(status, OK, "read-after-set: a call failed");
    assert!(y.iter().all(|v| v.is_finite()), "outputs not finite: {y:?}");
}

/// A road case: name, key, Integer and Boolean (set true) start values.
type RoadCase = (&'static str, &'static str, Vec<(IntegerVar, c_int)>, Vec<u32>);

/// Steps of a road case's run (20 s at 1 ms).
const ROAD_STEPS: usize = 20_000;

fn print_table(cases: &[Case]) {
    println!();
    println!("QuarterCar C-ABI benchmark: ns per iteration, median of the runs (min / max run)");
    println!("{:<68} {:>11} {:>10} {:>10} {:>10}", "case", "runs×iters", "median", "min", "max");
    for c in cases {
        let v = c.sorted();
        let shape = format!("{}×{:.0e}", v.len(), c.iters as f64);
        println!("{:<68} {:>11} {:>10.1} {:>10.1} {:>10.1}", c.name, shape, c.median(), v[0], v[v.len() - 1]);
    }
    let get = |key: &str| cases.iter().find(|c| c.key == key).map(Case::median);
    // The line reads every output.
    if let (Some(line), Some(step), Some(set)) = (get("step_line_all"), get("do_step"), get("set_real")) {
        println!();
        println!(
            "step line (all outputs): {line:.1} ns (target ≤ 40 ns: {}); parts: setReal {set:.1} ns, \
             doStep {step:.1} ns, getReal(all) after a step ≈ {:.1} ns",
            if line <= 40.0 { "met" } else { "NOT met" },
            get("do_step_get_real_all").map_or(f64::NAN, |v| v - step)
        );
    }
    if let (Some(per), Some(line)) = (get("step_line_per_variable"), get("step_line_all")) {
        println!("step line with per-variable calls: {per:.1} ns ({:.2}x the block calls; goal ≤ 1.25x)", per / line);
        if let Some(floor) = get("step_line_call_floor") {
            println!("  the block calls plus as many unchecked C calls: {floor:.1} ns ({:.2}x)", floor / line);
        }
    }
    if let (Some(master), Some(line)) = (get("step_line_master_h"), get("step_line")) {
        println!(
            "step line with h = t_(k+1) - t_k as fmpy computes it: {master:.1} ns ({:.1}x the line at a fixed h)",
            master / line
        );
    }
    // Ratios of medians, and of the fastest runs (least disturbed by other load).
    let fastest = |key: &str| cases.iter().find(|c| c.key == key).map(|c| c.sorted()[0]);
    let ratio = |a: &str, b: &str| match (get(a), get(b), fastest(a), fastest(b)) {
        (Some(x), Some(y), Some(fx), Some(fy)) => {
            format!("{x:.1} ns = {:.2}x {y:.1} ns (fastest runs: {:.2}x)", x / y, fx / fy)
        }
        _ => "not measured".to_string(),
    };
    println!(
        "doStep at a new h each step over the cached step line (9 outputs; goal ≤ 5x): {}",
        ratio("do_step_new_h", "step_line")
    );
    println!("  over doStep alone at a fixed h: {}", ratio("do_step_new_h", "do_step"));
    println!("the step line at a new h each step over the cached step line: {}", ratio("step_line_new_h", "step_line"));
    println!(
        "sine road, 5 sub-steps, new h each step over a fixed h: {}",
        ratio("road_sub_steps_new_h", "road_sub_steps")
    );
    println!("Wk filter alone, new h each step over a fixed h: {}", ratio("wk_step_new_h", "wk_step"));
    println!();
    for (key, goal) in [
        ("road_step", 3.0),
        ("road_bump", 3.0),
        ("road_sine", 3.0),
        ("road_iso_b", 10.0),
        ("road_iso_b_lift", 15.0),
        ("road_iso_e_lift", 20.0),
    ] {
        println!("{key} over road_flat (goal ≤ {goal}x): {}", ratio(key, "road_flat"));
    }
    println!("new h, flat road, same work (goal ≤ 5x): {}", ratio("probe_flat_new_h", "probe_flat"));
    if let (Some(new), Some(fixed), Some(pass)) = (get("probe_iso_new_h"), get("probe_iso"), get("sincos_360")) {
        println!(
            "new h, ISO B: {new:.1} ns = {:.2}x (one pass of 360 sin_cos {pass:.1} ns + the fixed-h step {fixed:.1} ns) (goal ≤ 1.5x)",
            new / (pass + fixed)
        );
    }
    println!(
        "ISO B, read first (getReal, setReal, doStep) over the step line (setReal, doStep, getReal): {}",
        ratio("iso_get_set_step", "iso_set_step_get")
    );
    println!(
        "ISO B, read after set (doStep, setReal, getReal) over the step line: {}",
        ratio("iso_step_set_get", "iso_set_step_get")
    );
    println!("ISO B, the step line over the same without setReal(F_A): {}", ratio("iso_set_step_get", "iso_step_get"));
}

/// A flat JSON object of the medians (and the run times), for scripts/bench_fmpy.py.
fn write_json(path: &PathBuf, so: &std::path::Path, cases: &[Case]) {
    let mut s = String::from("{\n");
    s.push_str(&format!("  \"so\": {:?},\n", so.display().to_string()));
    for c in cases {
        let runs: Vec<String> = c.runs_ns.iter().map(|v| format!("{v:.3}")).collect();
        s.push_str(&format!("  \"{}_ns\": {:.3},\n", c.key, c.median()));
        s.push_str(&format!("  \"{}_runs_ns\": [{}],\n", c.key, runs.join(", ")));
    }
    s.push_str("  \"unit\": \"ns per iteration, median of runs\"\n}\n");
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    }
    std::fs::write(path, s).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    eprintln!("wrote {}", path.display());
}
