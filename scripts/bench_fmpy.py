"""End-to-end fmpy benchmark of the QuarterCar FMU (run by `cargo xtask bench`).

    python scripts/bench_fmpy.py target/fmu/QuarterCar.fmu [--native target/bench/c_abi.json]

fmpy's `simulate_fmu` runs the default car as a Co-Simulation for 100 s at
output_interval = 1 ms (100 000 doStep calls), in two cases: a road step
(start value y_S = 0.05, so no setReal per step) and a road profile plus an
actuator force given as fmpy input signals (fmpy calls setReal every step).

How the FMU's share is measured (three independent ways):

1. wall time: `simulate_fmu` as a user calls it, median of --repeat runs.
2. ctypes timing: a second run on an FMU2Slave whose ctypes function pointers
   (fmpy keeps them in `FMU2Slave._functions`, called from `_call`) are
   wrapped by a timer: perf_counter_ns() before and after each foreign call.
   The sum is the time inside the ctypes calls, which is the FMU's time plus
   ctypes' argument conversion, so it is an upper bound on the FMU's time.
3. native estimate (with --native): calls per function counted in (2) times
   the ns per call the C-ABI harness measured (benches/c_abi.rs) for the same
   calls (doStep with h = t_(k+1) - t_k, as fmpy computes it); this is the
   FMU's own time, without ctypes, but with warm caches.
4. sampling (if `perf` is installed): the plain run of (1) under
   `perf record`; the share of CPU samples whose shared object is the FMU's
   QuarterCar.so. No instrumentation at all.
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

STOP = 100.0
INTERVAL = 1e-3


def input_signal(stop):
    """Road profile y_S and actuator force F_A, sampled every 10 ms (fmpy interpolates linearly)."""
    t = np.arange(0.0, stop + 0.01, 0.01)
    sig = np.zeros(len(t), dtype=[("time", np.float64), ("y_S", np.float64), ("F_A", np.float64)])
    sig["time"] = t
    sig["y_S"] = 0.02 * np.sin(2 * np.pi * 1.3 * t) + 0.01 * np.sin(2 * np.pi * 7.1 * t)
    sig["F_A"] = 200.0 * np.sin(2 * np.pi * 0.7 * t)
    return sig


CASES = {
    "road step (no inputs)": dict(start_values={"y_S": 0.05}),
    "road + force inputs": dict(input=None),  # filled in main()
}


class Timed:
    """A ctypes function pointer with a timer around each call."""

    __slots__ = ("f", "ns", "n", "restype", "argtypes", "argnames")

    def __init__(self, f):
        self.f = f
        self.ns = 0
        self.n = 0
        self.restype = f.restype
        self.argtypes = f.argtypes
        self.argnames = getattr(f, "argnames", None)

    def __call__(self, *args, _clock=time.perf_counter_ns):
        t0 = _clock()
        r = self.f(*args)
        self.ns += _clock() - t0
        self.n += 1
        return r


def simulate(unzipdir, md, kwargs, fmu_instance=None):
    return simulate_fmu(
        unzipdir,
        model_description=md,
        fmi_type="CoSimulation",
        stop_time=STOP,
        output_interval=INTERVAL,
        fmu_instance=fmu_instance,
        **kwargs,
    )


def plain_runs(unzipdir, md, kwargs, repeat):
    walls = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = simulate(unzipdir, md, kwargs)
        walls.append(time.perf_counter() - t0)
    assert len(res) == round(STOP / INTERVAL) + 1, len(res)
    assert np.all(np.isfinite(res["y_A"])), "non-finite y_A"
    return walls


def timed_run(unzipdir, md, kwargs):
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="bench",
    )
    fmu._functions = {name: Timed(f) for name, f in fmu._functions.items()}
    fmu.instantiate()
    t0 = time.perf_counter()
    res = simulate(unzipdir, md, kwargs, fmu_instance=fmu)
    wall = time.perf_counter() - t0
    fmu.freeInstance()
    assert len(res) == round(STOP / INTERVAL) + 1
    calls = {name: (f.n, f.ns) for name, f in fmu._functions.items() if f.n}
    return wall, calls


def native_estimate(calls, native):
    """FMU time from call counts x the harness's ns per call (None if unknown)."""
    if native is None:
        return None, []
    # fmpy's recorder reads every Real output after each step: the harness's
    # (doStep + getReal(all outputs)) - doStep.
    get_after_step = native.get("do_step_get_real_all_ns", native["do_step_get_real_ns"])
    # fmpy's h = t_(k+1) - t_k jitters by an ulp of t: the harness's doStep
    # with h computed the same way, where measured.
    per_call = {
        "fmi2DoStep": native.get("do_step_master_h_ns", native["do_step_ns"]),
        # Two medians' difference can come out below zero on a noisy machine;
        # a read costs at least a repeated read without a step in between.
        "fmi2GetReal": max(get_after_step - native["do_step_ns"], native.get("get_real_again_ns", 0.0)),
        "fmi2SetReal": native["set_real_ns"],
    }
    if "get_boolean_all_ns" in native:
        per_call["fmi2GetBoolean"] = native["get_boolean_all_ns"]
    total, rows = 0.0, []
    for name, (n, _) in sorted(calls.items()):
        if name in per_call:
            total += n * per_call[name]
            rows.append(f"{name} {n} x {per_call[name]:.1f} ns")
    return total * 1e-9, rows


def perf_share(fmu, case):
    """Share of perf samples in QuarterCar.so for one plain run (None if perf is missing or fails)."""
    perf = shutil.which("perf")
    if perf is None:
        return None, "perf not installed"
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "perf.data")
        cmd = [perf, "record", "-q", "-F", "2999", "-o", data, "--", sys.executable, __file__, fmu,
               "--only-case", case, "--repeat", "1", "--no-perf"]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            return None, f"perf record failed: {r.stderr.strip()[-300:]}"
        rep = subprocess.run([perf, "report", "-i", data, "--sort", "dso", "--stdio", "-q"],
                             capture_output=True, text=True)
        share = 0.0
        for line in rep.stdout.splitlines():
            parts = line.split()
            if len(parts) >= 2 and parts[0].endswith("%") and parts[1].startswith("QuarterCar"):
                share += float(parts[0].rstrip("%"))
        return share, rep.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("fmu")
    ap.add_argument("--native", help="JSON written by the C-ABI harness (benches/c_abi.rs --json)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only-case", help=argparse.SUPPRESS)
    ap.add_argument("--no-perf", action="store_true", help="skip the perf sampling measurement")
    args = ap.parse_args()

    native = None
    if args.native:
        with open(args.native) as f:
            native = json.load(f)

    CASES["road + force inputs"]["input"] = input_signal(STOP)
    md = read_model_description(args.fmu)
    unzipdir = extract(args.fmu)
    n_steps = round(STOP / INTERVAL)

    if args.only_case:  # the child of perf_share: one plain run, nothing printed
        plain_runs(unzipdir, md, CASES[args.only_case], args.repeat)
        shutil.rmtree(unzipdir, ignore_errors=True)
        return

    print(f"fmpy end-to-end: simulate_fmu(CoSimulation, default car, stop_time={STOP:g} s, "
          f"output_interval={INTERVAL:g} s) = {n_steps} doStep calls")
    print(__doc__.split("How the FMU's share is measured")[1].split("\n", 1)[1].rstrip())
    print()
    summary = []
    for case, kwargs in CASES.items():
        walls = plain_runs(unzipdir, md, kwargs, args.repeat)
        wall = statistics.median(walls)
        t_wall, calls = timed_run(unzipdir, md, kwargs)
        inside = sum(ns for _, ns in calls.values()) * 1e-9
        step_calls = {k: v for k, v in calls.items() if k in ("fmi2DoStep", "fmi2SetReal", "fmi2GetReal")}
        inside_step = sum(ns for _, ns in step_calls.values()) * 1e-9
        est, est_rows = native_estimate(calls, native)
        print(f"== {case}")
        print(f"  (1) wall time, plain simulate_fmu: median {wall:.3f} s of {len(walls)} runs "
              f"({', '.join(f'{w:.3f}' for w in walls)}); {wall / n_steps * 1e6:.2f} µs per step")
        print(f"  (2) timed run: wall {t_wall:.3f} s; inside ctypes calls {inside * 1e3:.1f} ms "
              f"(doStep/setReal/getReal {inside_step * 1e3:.1f} ms) = "
              f"{100 * inside / t_wall:.2f} % of the timed run, {100 * inside / wall:.2f} % of the plain wall time")
        for name, (n, ns) in sorted(calls.items(), key=lambda kv: -kv[1][1]):
            print(f"        {name:<32} {n:>8} calls  {ns * 1e-6:>9.2f} ms  {ns / n:>8.0f} ns/call (incl. ctypes)")
        row = dict(case=case, wall=wall, ctypes_share=100 * inside / wall)
        if est is not None:
            print(f"  (3) native estimate: {est * 1e3:.2f} ms = {100 * est / wall:.3f} % of the plain wall time "
                  f"({'; '.join(est_rows)})")
            row["native_share"] = 100 * est / wall
        if not args.no_perf:
            share, detail = perf_share(args.fmu, case)
            if share is None:
                print(f"  (4) sampling: skipped ({detail})")
            else:
                print(f"  (4) sampling: {share:.2f} % of perf samples in QuarterCar.so")
                row["perf_share"] = share
        summary.append(row)
        print()

    print("FMU share of an fmpy run (target < 2 %):")
    print(f"  {'case':<24} {'wall [s]':>9} {'perf (4)':>9} {'native (3)':>11} {'ctypes (2)':>11}")
    for r in summary:
        fmt = lambda k: f"{r[k]:.2f} %" if k in r else "-"
        print(f"  {r['case']:<24} {r['wall']:>9.3f} {fmt('perf_share'):>9} {fmt('native_share'):>11} "
              f"{fmt('ctypes_share'):>11}")
    # The FMU's own time: the sampled share where perf ran, else the native estimate.
    own = [r.get("perf_share", r.get("native_share")) for r in summary]
    if all(v is not None for v in own):
        worst = max(own)
        print(f"  FMU's own share (perf, else native estimate): at most {worst:.2f} %: "
              f"target {'met' if worst < 2.0 else 'NOT met'}")
    print("  (2) is an upper bound: it includes ctypes' conversion of every argument and result "
          "(compare its ns/call above with the harness's ns per call used in (3)).")
    shutil.rmtree(unzipdir, ignore_errors=True)


if __name__ == "__main__":
    main()
