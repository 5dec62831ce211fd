"""The end-to-end runs users make, each against its flat-road twin (run by `cargo xtask bench`).

    python scripts/bench_end_to_end.py --fmu target/fmu/QuarterCar.fmu --ssp target/ssp/FullVehicle.ssp \
        --shim target/bench/fmu_timer.so --json target/bench/end_to_end.json [--quick] [--rounds 3]

Groups, each a flat-road twin and the cases on a road, the same calls and outputs on both sides:

* fmpy: `simulate_fmu` (Co-Simulation, every output recorded) of the default car, 30 s at 1 ms:
  flat, ISO 8608 class B (roadType = 7), ISO B + tireLiftOff.
* FullVehicle.ssp, 10 s at 1 ms, in fmpy (`simulate_ssp`) and in libcosim (`from_ssp_file`), through
  scripts/ssp_masters.py: the system as written, against the same system with the four corners'
  roadType = 0; both read body heave, pitch, roll, their accelerations and FL.y_road.
* The default sweep, `scripts/sweep.py FMU OUT --sequential` as a user runs it, against the same with
  `--set roadType=0`: its own timing of the study (sweep.json `timings_s.total`) and the process's.

Every run is a fresh child process (imports are not timed); wall time is `perf_counter` around the
run, CPU time `process_time` (every thread of the process; the sweep: its own `thread_time` of the
runs), which a shared machine disturbs less. The cases of a group run back to back in rounds, the
order reversed every other round, after one untimed warm-up run; the table gives the medians of the
rounds and their ratios to the flat twin's medians; the targets are judged on wall time.

The FMU's share: after the plain rounds, one more run of every case on a copy of the FMU (or of the
.ssp) whose binaries are benches/fmu_timer.c (a shim that forwards every FMI call to the real
library and adds up the call's CLOCK_MONOTONIC time; see that file). The share is the time inside
the FMU's calls, less the shim's own timer cost per call, over that run's wall time. libcosim
steps its slaves on a thread pool: there the calls' times are summed over the threads.
"""

import argparse
import json
import os
import pathlib
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile

REPO = pathlib.Path(__file__).resolve().parents[1]
STEP = 1e-3
FMPY_STOP, SSP_STOP, SWEEP_STOP = 30.0, 10.0, 30.0
QUICK_STOP = {"fmpy": 3.0, "ssp": 1.0, "sweep": 3.0}
CORNERS = ("FL", "FR", "RL", "RR")
SSP_SIGNALS = [f"body.{m}" for m in ("heave", "pitch", "roll", "heaveAcc", "pitchAcc", "rollAcc")] + ["FL.y_road"]

# (group, case, what it runs); the first case of a group is its flat-road twin.
CASES = [
    ("fmpy simulate_fmu, car, 1 ms", "flat", {"kind": "fmpy", "start": {}}),
    ("fmpy simulate_fmu, car, 1 ms", "ISO B", {"kind": "fmpy", "start": {"roadType": 7}}),
    ("fmpy simulate_fmu, car, 1 ms", "ISO B + tireLiftOff",
     {"kind": "fmpy", "start": {"roadType": 7, "tireLiftOff": True}}),  # fmt: skip
    ("FullVehicle.ssp, fmpy, 1 ms", "flat corners", {"kind": "ssp", "master": "fmpy", "flat": True}),
    ("FullVehicle.ssp, fmpy, 1 ms", "ISO B corners", {"kind": "ssp", "master": "fmpy", "flat": False}),
    ("FullVehicle.ssp, libcosim, 1 ms", "flat corners", {"kind": "ssp", "master": "libcosim", "flat": True}),
    ("FullVehicle.ssp, libcosim, 1 ms", "ISO B corners", {"kind": "ssp", "master": "libcosim", "flat": False}),
    ("sweep.py --sequential (default)", "--set roadType=0", {"kind": "sweep", "flat": True}),
    ("sweep.py --sequential (default)", "default (ISO B)", {"kind": "sweep", "flat": False}),
]

# Targets of issue 24 (a case's median over its flat twin's).
TARGETS = {
    ("fmpy simulate_fmu, car, 1 ms", "ISO B + tireLiftOff"): 1.3,
    ("FullVehicle.ssp, libcosim, 1 ms", "ISO B corners"): 1.5,
    ("sweep.py --sequential (default)", "default (ISO B)"): 2.0,
}


def machine():
    """lscpu's model name and the number of CPUs, the kernel and Python."""
    model = "unknown"
    try:
        for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
            if line.startswith("Model name:"):
                model = line.split(":", 1)[1].strip()
    except OSError:
        pass
    return {"cpu": model, "cpus": os.cpu_count(), "kernel": platform.release(), "python": platform.python_version()}


def commit():
    r = subprocess.run(["git", "describe", "--always", "--dirty", "--abbrev=7"], cwd=REPO, capture_output=True, text=True)
    return r.stdout.strip() or "unknown"


# ---------------------------------------------------------------------------
# The timing shim in an FMU's and an SSP's binaries


def wrap_fmu_bytes(fmu_bytes, shim):
    """The FMU (bytes) with every binaries/linux64/*.so replaced by the shim, the real one as *.so.real."""
    import io

    src = zipfile.ZipFile(io.BytesIO(fmu_bytes))
    out = io.BytesIO()
    wrapped = 0
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            data = src.read(info.filename)
            if info.filename.startswith("binaries/linux64/") and info.filename.endswith(".so"):
                dst.writestr(info.filename + ".real", data)
                data = shim
                wrapped += 1
            dst.writestr(info.filename, data)
    if wrapped == 0:
        raise RuntimeError("no binaries/linux64/*.so to wrap")
    return out.getvalue()


def wrap_fmu(fmu, dest, shim_path):
    shim = pathlib.Path(shim_path).read_bytes()
    pathlib.Path(dest).write_bytes(wrap_fmu_bytes(pathlib.Path(fmu).read_bytes(), shim))
    return dest


def wrap_ssp(ssp, dest, shim_path):
    """The .ssp with each of its resources/*.fmu wrapped."""
    shim = pathlib.Path(shim_path).read_bytes()
    with zipfile.ZipFile(ssp) as src, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            data = src.read(info.filename)
            if info.filename.endswith(".fmu"):
                data = wrap_fmu_bytes(data, shim)
            dst.writestr(info.filename, data)
    return dest


def read_times(path):
    """Per library (file name without .so.real): calls, ns inside the calls, ns of the timer in them."""
    per_lib = {}
    if not os.path.exists(path):
        return per_lib
    with open(path) as f:
        for line in f:
            rec = json.loads(line)
            lib = pathlib.Path(rec["lib"]).name.removesuffix(".so.real")
            acc = per_lib.setdefault(lib, {"calls": 0, "ns": 0, "timer_ns": 0.0, "per_function": {}})
            for name, (n, ns) in rec["calls"].items():
                acc["calls"] += n
                acc["ns"] += ns
                acc["timer_ns"] += n * rec["timer_ns"]
                fn = acc["per_function"].setdefault(name, [0, 0])
                fn[0] += n
                fn[1] += ns
    return per_lib


# ---------------------------------------------------------------------------
# One run (in a child process)


def run_fmpy(fmu, stop, start):
    from fmpy import simulate_fmu

    t0, c0 = time.perf_counter(), time.process_time()
    r = simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=stop, output_interval=STEP, start_values=start)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    n = round(stop / STEP)
    assert len(r) == n + 1, (len(r), n)
    road = float(max(abs(r["y_road"])))
    assert (road == 0.0) == ("roadType" not in start), f"y_road peak {road} with start values {start}"
    return {"wall_s": wall, "cpu_s": cpu, "y_road_peak": road}


def run_ssp(ssp, stop, master, flat):
    sys.path.insert(0, str(REPO / "scripts"))
    import ssp_masters

    overrides = {f"{c}.roadType": 0 for c in CORNERS} if flat else {}
    t0, c0 = time.perf_counter(), time.process_time()
    r = ssp_masters.MASTERS[master](ssp, STEP, stop, SSP_SIGNALS, overrides)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    road = float(max(abs(r["FL.y_road"])))
    assert (road == 0.0) == flat, f"FL.y_road peak {road}, flat twin: {flat}"
    return {"wall_s": wall, "cpu_s": cpu, "y_road_peak": road}


def run_sweep(fmu, stop, flat, out_dir):
    cmd = [sys.executable, str(REPO / "scripts" / "sweep.py"), fmu, str(out_dir), "--sequential", "--no-progress"]
    if flat:
        cmd += ["--set", "roadType=0"]
    if stop != SWEEP_STOP:
        cmd += ["--stop", str(stop)]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env=os.environ)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}")
    meta = json.loads((pathlib.Path(out_dir) / "sweep.json").read_text())
    assert meta["base"].get("roadType") == (0 if flat else 7), meta["base"]
    # The study as sweep.py times it (extraction and runs; CPU: its thread's time in the runs),
    # and the whole process.
    t = meta["timings_s"]
    return {"wall_s": t["total"], "cpu_s": t["cpu_runs"], "process_s": wall, "runs": meta["runs"]}


def child(args):
    spec = json.loads(args.child)
    kind = spec["kind"]
    if kind == "fmpy":
        out = run_fmpy(spec["fmu"], spec["stop"], spec["start"])
    elif kind == "ssp":
        out = run_ssp(spec["ssp"], spec["stop"], spec["master"], spec["flat"])
    else:
        with tempfile.TemporaryDirectory(prefix="bench-sweep-") as tmp:
            out = run_sweep(spec["fmu"], spec["stop"], spec["flat"], tmp)
    print(json.dumps(out))


def run_child(spec, times_file=None):
    env = dict(os.environ)
    env.pop("QUARTERCAR_FMU_TIMES", None)
    if times_file:
        env["QUARTERCAR_FMU_TIMES"] = times_file
    r = subprocess.run([sys.executable, __file__, "--child", json.dumps(spec)], capture_output=True, text=True,
                       env=env)  # fmt: skip
    if r.returncode != 0:
        raise RuntimeError(f"{spec}: failed\n{r.stderr[-3000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------------------
# Aggregation


def median(values):
    return statistics.median(values) if values else float("nan")


def summarize(results):
    """Per case: medians of the rounds' wall and CPU times and their ratios to the flat twin's
    (the group's first case in CASES)."""
    twin = {}
    for group, case, _ in CASES:
        twin.setdefault(group, case)
    flat = {group: (median(w), median(c)) for group, case, w, c, _ in results if twin.get(group) == case}
    rows = []
    for group, case, walls, cpus, share in results:
        wall, cpu = median(walls), median(cpus)
        flat_wall, flat_cpu = flat.get(group, (float("nan"), float("nan")))
        target = TARGETS.get((group, case))
        rows.append({
            "group": group, "case": case, "walls_s": walls, "cpus_s": cpus, "median_s": wall, "ratio": wall / flat_wall,
            "cpu_median_s": cpu, "cpu_ratio": cpu / flat_cpu, "target": target,
            "met": None if target is None else wall / flat_wall <= target, "share": share,
        })  # fmt: skip
    return rows


def share_of(per_lib, wall):
    """FMU share of one timed run: QuarterCar alone and every FMU, with the timer's own cost taken off."""
    def frac(libs):
        inside = sum(max(0.0, v["ns"] - v["timer_ns"]) for v in libs) * 1e-9
        return inside / wall if wall > 0 else float("nan")

    return {
        "wall_s": wall,
        "quartercar": frac([v for k, v in per_lib.items() if k == "QuarterCar"]),
        "all_fmus": frac(list(per_lib.values())),
        "calls": {k: v["calls"] for k, v in per_lib.items()},
        "raw_inside_s": {k: v["ns"] * 1e-9 for k, v in per_lib.items()},
        "timer_s": {k: v["timer_ns"] * 1e-9 for k, v in per_lib.items()},
        "per_function_s": {k: {f: [n, ns * 1e-9] for f, (n, ns) in v["per_function"].items()} for k, v in per_lib.items()},
    }


def table(rows, info):
    stops = info["simulated_s"]
    lines = [f"end-to-end runs: {info['cpu']}, {info['cpus']} CPUs; commit {info['commit']}; "
             f"{info['rounds']} rounds, medians; ratio to the flat twin of the same invocation; simulated "
             f"{stops['fmpy']:g} s (fmpy), {stops['ssp']:g} s (SSP), {stops['sweep']:g} s per sweep point"]  # fmt: skip
    lines.append(f"  {'group':<34} {'case':<20} {'wall [s]':>8} {'× flat':>7} {'CPU [s]':>8} {'× flat':>7} "
                 f"{'target':>9} {'FMU share':>9} {'all FMUs':>8}  wall of the rounds [s]")  # fmt: skip
    for r in rows:
        s = r["share"] or {}
        tgt = "" if r["target"] is None else f"≤ {r['target']:g} " + ("ok" if r["met"] else "NO")
        q = f"{100 * s['quartercar']:.1f} %" if "quartercar" in s else "-"
        a = f"{100 * s['all_fmus']:.1f} %" if "all_fmus" in s else "-"
        walls = ", ".join(f"{w:.3f}" for w in r["walls_s"])
        lines.append(f"  {r['group']:<34} {r['case']:<20} {r['median_s']:>8.3f} {r['ratio']:>7.2f} "
                     f"{r['cpu_median_s']:>8.3f} {r['cpu_ratio']:>7.2f} {tgt:>9} {q:>9} {a:>8}  {walls}")  # fmt: skip
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu")
    ap.add_argument("--ssp", help="FullVehicle.ssp")
    ap.add_argument("--shim", help="the built benches/fmu_timer.c (without it no FMU share is measured)")
    ap.add_argument("--json", help="write the results here")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="short runs (3 s, 1 s, sweep of 3 s), one round")
    ap.add_argument("--groups", help="comma-separated substrings of the group names to run")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        return child(args)

    rounds = 1 if args.quick else args.rounds
    stop = QUICK_STOP if args.quick else {"fmpy": FMPY_STOP, "ssp": SSP_STOP, "sweep": SWEEP_STOP}
    work = pathlib.Path(tempfile.mkdtemp(prefix="bench-e2e-"))
    fmu = str(pathlib.Path(args.fmu).resolve())
    ssp = str(pathlib.Path(args.ssp).resolve()) if args.ssp else None
    timed = {}
    if args.shim:
        timed["fmu"] = wrap_fmu(fmu, str(work / "QuarterCar.fmu"), args.shim)
        if ssp:
            timed["ssp"] = wrap_ssp(ssp, str(work / "FullVehicle.ssp"), args.shim)
    info = machine() | {"commit": commit(), "rounds": rounds, "quick": args.quick, "simulated_s": stop}
    print(f"machine: {info['cpu']}, {info['cpus']} CPUs (lscpu); commit {info['commit']}", flush=True)

    groups = []
    for group, case, spec in CASES:
        if args.groups and not any(g in group for g in args.groups.split(",")):
            continue
        if spec["kind"] == "ssp" and not ssp:
            continue
        if not groups or groups[-1][0] != group:
            groups.append((group, []))
        groups[-1][1].append((case, spec))

    results = []
    try:
        for group, cases in groups:
            def full_spec(spec, wrapped):
                s = dict(spec, stop=stop[spec["kind"]])
                s["fmu"] = timed["fmu"] if wrapped else fmu
                s["ssp"] = timed.get("ssp") if wrapped else ssp
                return s

            walls = {case: [] for case, _ in cases}
            cpus = {case: [] for case, _ in cases}
            errors = {}
            # Warm-up (not counted): the first run of a group finds cold caches.
            first = cases[0][1]
            try:
                run_child(dict(full_spec(first, False), stop=QUICK_STOP[first["kind"]]))
            except RuntimeError:
                pass  # reported by the rounds
            for rnd in range(rounds):
                order = cases if rnd % 2 == 0 else cases[::-1]
                for case, spec in order:
                    if case in errors:
                        continue
                    try:
                        out = run_child(full_spec(spec, False))
                    except RuntimeError as e:
                        errors[case] = str(e)
                        print(f"{group} / {case}: FAILED\n{e}", flush=True)
                        continue
                    walls[case].append(out["wall_s"])
                    cpus[case].append(out["cpu_s"])
                    print(f"  {group} / {case}: round {rnd + 1}: {out['wall_s']:.3f} s wall, {out['cpu_s']:.3f} s CPU",
                          flush=True)  # fmt: skip
            shares = {}
            if args.shim:
                for i, (case, spec) in enumerate(cases if rounds % 2 == 0 else cases[::-1]):
                    if case in errors:
                        continue
                    times = str(work / f"times-{len(results)}-{i}.jsonl")
                    out = run_child(full_spec(spec, True), times)
                    shares[case] = share_of(read_times(times), out["wall_s"])
                    print(f"  {group} / {case}: timed run {out['wall_s']:.3f} s, QuarterCar's calls "
                          f"{100 * shares[case]['quartercar']:.1f} %", flush=True)  # fmt: skip
            for case, _ in cases:
                if case in errors:
                    print(f"{group} / {case}: not measured: {errors[case].splitlines()[-1]}")
                    continue
                results.append((group, case, walls[case], cpus[case], shares.get(case)))
    finally:
        shutil.rmtree(work, ignore_errors=True)

    rows = summarize(results)
    print()
    print(table(rows, info))
    if args.json:
        path = pathlib.Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps({"machine": info, "cases": rows}, indent=2) + "\n")
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
