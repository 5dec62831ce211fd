//! Instances share nothing: N instances of an FMU stepped on N threads at
//! the same time (N = 1..=8), each with its own parameters, inputs and step
//! sizes, give bit for bit the values of the same runs made one after the
//! other on one thread; instances of every interface, and of the other FMUs
//! of the workspace, run alongside.

use crate::common::*;
use crate::fmu_state::Driver;
use crate::harness::{FMUS, Fmu, by_name};
use crate::spec::Ty;
use crate::support::all_values;
use std::sync::Barrier;

const MAX_THREADS: usize = 8;

/// Steps per run: more with a release library.
fn steps(fmu: &Fmu) -> usize {
    if std::env::var_os(fmu.spec.env).is_some() || !cfg!(debug_assertions) { 2000 } else { 500 }
}

/// Run `k` of `fmu`: every non-constant Real parameter moved by its own
/// amount before initialization, a tunable one changed half-way, inputs
/// and step sizes of its own, every variable after every step, as bits.
fn run(fmu: &'static Fmu, me: bool, k: usize) -> Vec<u64> {
    let md = &fmu.md;
    let inst = fmu.try_instance(me, &format!("run{k}"), false).expect("instance");
    let params = md.select(|v| v.ty == Ty::Real && v.causality == "parameter" && v.variability != "constant");
    let (vrs, values): (Vec<Vr>, Vec<f64>) =
        params.iter().enumerate().map(|(i, v)| (v.vr, md.valid_value(v, ((k + i) % 5) as f64 * 0.5))).unzip();
    assert_eq!(inst.set_real(&vrs, &values), OK, "{:?}", inst.log.records());
    let mut d = Driver::start(&inst, me, None);
    let tunable = md.select(|v| v.ty == Ty::Real && v.causality == "parameter" && v.variability == "tunable");
    let inputs = md.real_inputs();
    let n = steps(fmu);
    let mut trace = Vec::new();
    for s in 0..n {
        if s == n / 2 {
            if let Some(v) = tunable.first() {
                d.set_tunable(v.vr, md.valid_value(v, 1.0 + k as f64 * 0.3));
            }
        }
        let (vrs, u): (Vec<Vr>, Vec<f64>) = inputs
            .iter()
            .enumerate()
            .map(|(i, v)| {
                (v.vr, md.valid_value(v, 2.0 * (0.01 * s as f64 * (k + i + 1) as f64).sin() + 0.1 * k as f64))
            })
            .unzip();
        assert_eq!(inst.set_real(&vrs, &u), OK);
        d.step(if (s + k) % 5 == 0 { 2e-3 } else { 1e-3 });
        trace.extend(all_values(&inst).expect("readable").into_iter().map(|(_, b)| b));
    }
    assert!(inst.log.errors().is_empty(), "{:?}", inst.log.errors());
    trace
}

/// The (FMU, interface) of run `k` on a thread: mostly `fmu`, every third
/// one another FMU of the workspace or the other interface.
fn job(fmu: &'static Fmu, k: usize) -> (&'static Fmu, bool) {
    let all: Vec<(&'static Fmu, bool)> =
        FMUS.iter().map(|s| by_name(s.name)).flat_map(|f| f.kinds().into_iter().map(move |me| (f, me))).collect();
    let own = (fmu, fmu.kinds()[k % fmu.kinds().len()]);
    if k % 3 == 2 { all[k % all.len()] } else { own }
}

pub fn concurrent_instances_match_sequential_runs_bit_for_bit(fmu: &'static Fmu) {
    // One after the other on this thread.
    let reference: Vec<Vec<u64>> = (0..MAX_THREADS)
        .map(|k| {
            let (f, me) = job(fmu, k);
            run(f, me, k)
        })
        .collect();
    for k in 0..MAX_THREADS {
        for j in k + 1..MAX_THREADS {
            if job(fmu, k).0.spec.name == job(fmu, j).0.spec.name && job(fmu, k).1 == job(fmu, j).1 {
                assert_ne!(reference[k], reference[j], "runs {k} and {j} must differ, or the comparison proves little");
            }
        }
    }
    for n in 1..=MAX_THREADS {
        let barrier = Barrier::new(n);
        let traces: Vec<Vec<u64>> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..n)
                .map(|k| {
                    let barrier = &barrier;
                    s.spawn(move || {
                        let (f, me) = job(fmu, k);
                        barrier.wait(); // all threads step at the same time
                        run(f, me, k)
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().expect("thread panicked")).collect()
        });
        for (k, trace) in traces.iter().enumerate() {
            assert!(*trace == reference[k], "{}: {n} threads: run {k} differs from its sequential run", fmu.spec.name);
        }
    }
}

/// One thread calls an instance over and over while another frees it, in
/// every FMU and both versions, through the exported functions: the free
/// is refused while a call holds the instance ("in use", logged) and taken
/// between two calls; every call after it is refused (Error), none crashes
/// or reaches freed memory. (The conformance suite runs under Wine and
/// QEMU too, so this covers the registry on all three platforms.)
#[test]
fn one_thread_frees_an_instance_while_another_calls_it() {
    use crate::fmi3::harness as h3;
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    const ROUNDS: usize = 20;
    /// Calls until the free, then calls that must all be refused.
    fn hammer(call: impl Fn() -> i32, freed: &AtomicBool, ok: &AtomicUsize) -> (usize, usize) {
        let (mut before, mut after) = (0, 0);
        while after < 100 {
            let was_freed = freed.load(Ordering::Acquire);
            let s = call();
            if was_freed {
                assert_eq!(s, ERROR, "a call after the free was not refused");
                after += 1;
            } else {
                assert!(s == OK || s == ERROR, "status {s}");
                before += usize::from(s == OK);
                ok.store(before, Ordering::Release);
            }
        }
        (before, after)
    }
    /// Once the other thread's calls succeed, free until a free is not
    /// refused as in use (the log says which).
    fn free_between_calls(free: impl Fn(), refused: impl Fn() -> bool, freed: &AtomicBool, ok: &AtomicUsize) {
        while ok.load(Ordering::Acquire) < 10 {
            std::thread::yield_now();
        }
        loop {
            free();
            if !refused() {
                freed.store(true, Ordering::Release);
                return;
            }
        }
    }
    for fmu in FMUS.iter().map(|s| by_name(s.name)) {
        for me in fmu.kinds() {
            let vr = fmu.md.select(|v| v.ty == Ty::Real && v.causality == "parameter")[0].vr;
            for _ in 0..ROUNDS {
                let inst = fmu.instance(me, "freed under a call");
                // fmi2GetReal is allowed from initialization on.
                assert_eq!(inst.setup_experiment(0.0, None), OK);
                assert_eq!(inst.enter_initialization_mode(), OK);
                let (c, fmi) = (inst.raw() as usize, &fmu.fmi);
                let (freed, ok) = (AtomicBool::new(false), AtomicUsize::new(0));
                let call = || {
                    let mut v = f64::NAN;
                    // SAFETY: any component value is allowed; one value reference and one value.
                    unsafe { (fmi.get_real)(c as Component, &vr, 1, &mut v) }
                };
                let (before, after) = std::thread::scope(|s| {
                    let caller = s.spawn(|| hammer(call, &freed, &ok));
                    free_between_calls(
                        // SAFETY: as above.
                        || unsafe { (fmi.free_instance)(c as Component) },
                        || inst.log.take().iter().any(|r| r.message.contains("in use")),
                        &freed,
                        &ok,
                    );
                    caller.join().expect("the calling thread")
                });
                assert!(before >= 10 && after == 100, "{}: {before} calls before the free", fmu.spec.name);
                // Freed here: the instance's own drop must not free again.
                std::mem::forget(inst);
            }
        }
    }
    for name in h3::FMI3_FMUS {
        let fmu = h3::by_name(name);
        for me in fmu.kinds() {
            for _ in 0..ROUNDS {
                let inst = fmu.instance(me);
                let (c, fmi) = (inst.c as usize, &fmu.fmi);
                let (freed, ok) = (AtomicBool::new(false), AtomicUsize::new(0));
                let call = || {
                    let mut v = f64::NAN;
                    // SAFETY: any instance value is allowed; one value reference and one value.
                    unsafe { (fmi.get_float64)(c as h3::I, &h3::TIME_VR, 1, &mut v, 1) }
                };
                let (before, after) = std::thread::scope(|s| {
                    let caller = s.spawn(|| hammer(call, &freed, &ok));
                    free_between_calls(
                        // SAFETY: as above.
                        || unsafe { (fmi.free_instance)(c as h3::I) },
                        || inst.log.take().iter().any(|r| r.message.contains("in use")),
                        &freed,
                        &ok,
                    );
                    caller.join().expect("the calling thread")
                });
                assert!(before >= 10 && after == 100, "{name}: {before} calls before the free");
                std::mem::forget(inst);
            }
        }
    }
}
