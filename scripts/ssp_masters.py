"""The SSP systems of `cargo xtask ssp` run by real co-simulation masters, and
the monolithic reference they are judged against.

Systems (target/ssp/, written by xtask/src/ssp.rs):

* ActiveSuspension.ssp: QuarterCar `car` (built-in ISO 8608 class B road at
  20 m/s, from resources/car.ssv) and Skyhook `controller`
  (resources/controller.ssv): car.v_A, car.v_R -> controller, controller.F_A -> car.
* HalfCarHeave.ssp: QuarterCar `front` and `rear` with their own parameter
  sets; the rear road is the front road delayed by wheelbase/v
  (roadStart = wheelbase/v, same seed).

Masters (each `run_*` returns {"time": t, "<element>.<variable>": values} at
the communication points t_k = k*h, k = 0..N, or the values after each step
k = 1..N where the master records nothing at t = 0):

* fmpy      fmpy.ssp.simulation.simulate_ssp (Jacobi; ignores ParameterBindings,
            so the .ssv sets are passed explicitly, prefixed with the element name)
* libcosim  libcosimpy CosimExecution.from_ssp_file (integer ns time)
* ecos      ecospy EcosSimulation(ssp_path=...)
* container fmu_manipulation_toolbox `fmucontainer` builds one FMU from the
            system, simulated with fmpy.simulate_fmu

The reference (`Monolithic`) is the closed loop F_A = -c_sky*v_A solved in
one continuous model, exactly: the ISO road is re-implemented here from
physics/src/road.rs (a sum of 360 sinusoids, SplitMix64 phases), each
sinusoid contributes its particular solution and the homogeneous part is
propagated with expm. Only numpy/scipy; nothing is taken from the FMUs.

Run as a script it prints the measurements of every master that runs here:
    python scripts/ssp_masters.py [target/ssp]
"""

import math
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import zipfile

import numpy as np
import scipy.linalg

REPO = pathlib.Path(__file__).resolve().parents[1]
SSP_DIR = pathlib.Path(os.environ.get("QUARTERCAR_SSP") or REPO / "target" / "ssp")

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}

# ---------------------------------------------------------------------------
# Parameters (must match xtask/src/ssp.rs; the tests also read them back from
# the .ssv files and compare)

CAR_DEFAULTS = {"m_A": 317.5, "m_R": 45.4, "c_A": 22000.0, "d_A": 1500.0, "c_R": 192000.0, "d_R": 0.0}
ROAD = {"roadType": 7, "roadClass": 2, "v": 20.0, "w": 2.0, "roadSeed": 1, "roadStart": 0.0}
C_SKY = 2000.0


def car_params(**overrides):
    p = dict(CAR_DEFAULTS)
    p.update(ROAD)
    p.update(overrides)
    return p


# ---------------------------------------------------------------------------
# ISO 8608 road, exactly as physics/src/road.rs builds it

ISO_BAND = (0.011 / math.sqrt(2.0), 2.83 * math.sqrt(2.0))
ISO_COMPONENTS = 360
MASK64 = (1 << 64) - 1


def _splitmix64(state):
    state = (state + 0x9E3779B97F4A7C15) & MASK64
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
    return state, z ^ (z >> 31)


def _band_power(gd0, w, lo, hi):
    n0 = 0.1
    if abs(w - 1.0) < 1e-12:
        return gd0 * n0 * math.log(hi / lo)
    return gd0 * n0**w * (hi ** (1.0 - w) - lo ** (1.0 - w)) / (1.0 - w)


def iso_sines(road_class=2, w=2.0, v=20.0, seed=1, start=0.0):
    """(amp, omega, phase) arrays: the road is sum amp*sin(omega*t + phase) for t >= start."""
    gd0 = 16e-6 * 4.0 ** (road_class - 1)
    lo, hi = ISO_BAND
    ratio = (hi / lo) ** (1.0 / ISO_COMPONENTS)
    state = 0x5143415200000000 ^ (seed & 0xFFFFFFFF)
    amp, omega, phase = [], [], []
    for k in range(ISO_COMPONENTS):
        a = lo * ratio**k
        b = a * ratio
        state, r = _splitmix64(state)
        phi = (r >> 11) / float(1 << 53) * 2.0 * math.pi
        om = 2.0 * math.pi * math.sqrt(a * b) * v
        amp.append(math.sqrt(2.0 * _band_power(gd0, w, a, b)))
        omega.append(om)
        phase.append(phi - om * start)
    return np.array(amp), np.array(omega), np.array(phase)


def road_profile(t, p):
    """The built-in ISO road y_road(t) of parameter set p (y_S = 0)."""
    amp, om, ph = iso_sines(p["roadClass"], p["w"], p["v"], p["roadSeed"], p["roadStart"])
    t = np.atleast_1d(np.asarray(t, dtype=float))
    y = np.zeros(len(t))
    for i in range(0, len(t), 4096):
        tt = t[i : i + 4096]
        y[i : i + 4096] = np.sin(np.outer(tt, om) + ph) @ amp
    return np.where(t >= p["roadStart"], y, 0.0)


# ---------------------------------------------------------------------------
# Monolithic reference


class Monolithic:
    """x' = (A - c_sky*B_F*e_vA^T) x + B_y*y_road(t), x(0) = 0, solved exactly.

    State x = [y_A, v_A, y_R, v_R]; B_y = [0, 0, 0, c_R/m_R] (d_R = 0),
    B_F = [0, 1/m_A, 0, -1/m_R]. With y_road = sum a_k sin(w_k t + p_k):
    x = sum_k Im(a_k (i w_k I - A)^-1 B_y e^{i(w_k t + p_k)}) + e^{A (t - t0)} (x(t0) - X_p(t0)),
    t0 = roadStart (x = 0 before)."""

    def __init__(self, p, c_sky=C_SKY):
        assert p.get("d_R", 0.0) == 0.0, "the reference assumes d_R = 0 (no road-rate input)"
        self.p = p
        mA, mR, cA, dA, cR = p["m_A"], p["m_R"], p["c_A"], p["d_A"], p["c_R"]
        A = np.array(
            [
                [0.0, 1.0, 0.0, 0.0],
                [-cA / mA, -dA / mA, cA / mA, dA / mA],
                [0.0, 0.0, 0.0, 1.0],
                [cA / mR, dA / mR, -(cA + cR) / mR, -dA / mR],
            ]
        )
        b_f = np.array([0.0, 1.0 / mA, 0.0, -1.0 / mR])
        self.A = A - c_sky * np.outer(b_f, [0.0, 1.0, 0.0, 0.0])
        self.b_y = np.array([0.0, 0.0, 0.0, cR / mR])
        self.amp, self.om, self.ph = iso_sines(p["roadClass"], p["w"], p["v"], p["roadSeed"], p["roadStart"])
        # Z[k] = (i w_k I - A)^-1 B_y a_k
        eye = np.eye(4)
        self.Z = np.array([np.linalg.solve(1j * w * eye - self.A, self.b_y * a) for w, a in zip(self.om, self.amp)])

    def particular(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        X = np.empty((len(t), 4))
        for i in range(0, len(t), 4096):
            E = np.exp(1j * (np.outer(t[i : i + 4096], self.om) + self.ph))
            X[i : i + 4096] = (E @ self.Z).imag
        return X

    def solve(self, t):
        """States X (N, 4), road y_road (N,) and body acceleration a_A (N,) at the
        times t (uniformly spaced from t[0] = 0)."""
        t = np.asarray(t, dtype=float)
        t0 = self.p["roadStart"]
        X = np.zeros((len(t), 4))
        on = t >= t0
        if np.any(on):
            tt = t[on]
            Xp = self.particular(tt)
            xh = -self.particular([t0])[0]
            H = np.empty_like(Xp)
            # homogeneous part e^{A (t - t0)} xh, exact at every point
            cache = {}
            prev = t0
            for j, tj in enumerate(tt):
                dt = tj - prev
                key = round(dt, 15)
                if key not in cache:
                    cache[key] = scipy.linalg.expm(self.A * dt)
                xh = cache[key] @ xh
                H[j] = xh
                prev = tj
            X[on] = Xp + H
        y = road_profile(t, self.p)
        a = X @ self.A[1]
        return X, y, a


def trapz_rms(t, a):
    """sqrt(1/T int a^2 dt), trapezoidal on the samples (as the FMU's metric)."""
    t = np.asarray(t, dtype=float)
    a2 = np.asarray(a, dtype=float) ** 2
    return math.sqrt(np.sum(0.5 * (a2[1:] + a2[:-1]) * np.diff(t)) / (t[-1] - t[0]))


# ---------------------------------------------------------------------------
# Reading the SSP files


def ssp_path(name, ssp_dir=None):
    return pathlib.Path(ssp_dir or SSP_DIR) / f"{name}.ssp"


def read_system(ssp):
    """[(component name, FMU source, {parameter: value})] of an .ssp archive, in
    SSD order, with each component's ParameterBinding (.ssv) read from the archive."""
    from lxml import etree

    with zipfile.ZipFile(ssp) as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
        out = []
        for c in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
            params = {}
            for b in c.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
                ssv = etree.fromstring(z.read(b.get("source")))
                for p in ssv.iterfind("ssv:Parameters/ssv:Parameter", NS):
                    (typed,) = list(p)
                    kind = etree.QName(typed).localname
                    value = typed.get("value")
                    if kind == "Boolean":
                        params[p.get("name")] = value == "true"
                    else:
                        params[p.get("name")] = int(value) if kind == "Integer" else float(value)
            out.append((c.get("name"), c.get("source"), params))
    return out


def _steps(h, t_end):
    n = int(round(t_end / h))
    assert abs(n * h - t_end) < 1e-9 * t_end, (h, t_end)
    return n


# ---------------------------------------------------------------------------
# Masters. Each: run_<master>(ssp, h, t_end, signals, overrides) with
# signals = ["car.y_A", ...] and overrides = {"controller.c_sky": 0.0, ...}
# (applied after the parameter sets). Returns {"time": t_k, signal: values}
# for k = 1..N (the values after each communication step).


def run_fmpy(ssp, h, t_end, signals, overrides=None):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    # simulate_ssp ignores the SSD's ParameterBindings; it applies one
    # explicit ParameterSet whose names are prefixed with the element name.
    ps = ParameterSet(name="explicit")
    values = {f"{c}.{k}": v for c, _, params in read_system(ssp) for k, v in params.items()}
    values.update(overrides or {})
    for name, value in values.items():
        p = Parameter(name=name)
        if isinstance(value, bool):
            p.type, p.value = "Boolean", "true" if value else "false"
        else:
            p.type = "Integer" if isinstance(value, int) else "Real"
            p.value = str(value)
        ps.parameters.append(p)
    n = _steps(h, t_end)
    # simulate_ssp loops `while time < stop_time: ...; time += step_size`
    r = simulate_ssp(str(ssp), start_time=0.0, stop_time=(n - 0.5) * h, step_size=h, parameter_set=ps)
    assert len(r) == n, (len(r), n)
    out = {"time": np.arange(1, n + 1) * h}
    for s in signals:
        out[s] = np.asarray(r[s], dtype=float)  # row k: values after the step from t_k
    return out


def _initial_value(ex, slave, ref, value):
    """A libcosim start value of the variable's type (bool, int, else Real)."""
    if isinstance(value, bool):
        ex.boolean_initial_value(slave, ref, value)
    elif isinstance(value, int):
        ex.integer_initial_value(slave, ref, value)
    else:
        ex.real_initial_value(slave, ref, float(value))


def run_libcosim(ssp, h, t_end, signals, overrides=None):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)

    step_ns = int(round(h * 1e9))
    assert abs(step_ns * 1e-9 - h) < 1e-15
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=step_ns)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    index, refs = {}, {}
    for info in ex.slave_infos():
        name = info.name.decode()
        index[name] = info.index
        refs[name] = {v.name.decode(): v.reference for v in ex.slave_variables(info.index)}
    for key, value in (overrides or {}).items():
        el, var = key.split(".", 1)
        _initial_value(ex, index[el], refs[el][var], value)
    by_slave = {}
    for s in signals:
        el, var = s.split(".", 1)
        by_slave.setdefault(el, []).append((s, refs[el][var]))
    n = _steps(h, t_end)
    out = {s: np.empty(n) for s in signals}
    for k in range(n):
        assert ex.step(1)
        for el, items in by_slave.items():
            vals = obs.last_real_values(index[el], [vr for _, vr in items])
            for (s, _), v in zip(items, vals):
                out[s][k] = v
    assert ex.status().current_time == n * step_ns, (ex.status().current_time, n * step_ns)
    out["time"] = np.arange(1, n + 1) * h
    return out


def run_ecos(ssp, h, t_end, signals, overrides=None):
    from ecospy import EcosSimulation

    sim = EcosSimulation(ssp_path=str(ssp), step_size=h)
    try:
        # ecos keys parameter sets by their name; every .ssv of these systems is "nominal"
        if not sim.init(0.0, "nominal"):
            raise RuntimeError("ecos: init failed")
        for key, value in (overrides or {}).items():
            sim.set_real(key.replace(".", "::", 1), float(value))  # tunable parameters only
        names = [s.replace(".", "::", 1) for s in signals]
        n = _steps(h, t_end)
        out = {s: np.empty(n) for s in signals}
        for k in range(n):
            sim.step(1)
            for s, name in zip(signals, names):
                out[s][k] = sim.get_real(name)
        sim.terminate()
    finally:
        sim.free()
    out["time"] = np.arange(1, n + 1) * h
    return out


def build_container(ssp, h, signals, overrides=None, workdir=None):
    """One FMU Container built by fmu_manipulation_toolbox from the .ssp archive.

    Its SSP reader takes the components and the connections of the SSD only
    (no ParameterBindings, no exposed outputs), so the parameter sets of the
    archive are added as the container's start values and the signals as its
    outputs ("<element>_<variable>"), through the same Assembly API the
    `fmucontainer` command uses."""
    from fmu_manipulation_toolbox.assembly import Assembly

    work = pathlib.Path(workdir or tempfile.mkdtemp(prefix="ssp_container_"))
    shutil.copy(ssp, work / pathlib.Path(ssp).name)
    asm = Assembly(pathlib.Path(ssp).name, fmu_directory=work, default_step_size=h)
    root = asm.root
    components = read_system(ssp)
    assert len(root.fmu_names_list) == len(components), (root.fmu_names_list, components)
    fmu_of = {c: fmu for (c, _, _), fmu in zip(components, root.fmu_names_list)}
    for c, _, params in components:
        for k, v in params.items():
            root.add_start_value(fmu_of[c], k, ("true" if v else "false") if isinstance(v, bool) else str(v))
    for key, value in (overrides or {}).items():
        el, var = key.split(".", 1)
        root.add_start_value(fmu_of[el], var, str(value))
    for s in signals:
        el, var = s.split(".", 1)
        root.add_output(fmu_of[el], var, f"{el}_{var}")
    asm.make_fmu()
    fmu = work / pathlib.Path(ssp).with_suffix(".fmu").name
    assert fmu.is_file(), f"fmucontainer wrote no {fmu}"
    return fmu


def run_container(ssp, h, t_end, signals, overrides=None):
    from fmpy import simulate_fmu

    work = pathlib.Path(tempfile.mkdtemp(prefix="ssp_container_"))
    try:
        fmu = build_container(ssp, h, signals, overrides, work)
        n = _steps(h, t_end)
        r = simulate_fmu(
            str(fmu), start_time=0.0, stop_time=n * h, step_size=h, output_interval=h,
            output=[s.replace(".", "_", 1) for s in signals],
        )
        assert len(r) == n + 1 and abs(r["time"][-1] - n * h) < 1e-9, (len(r), r["time"][-1])
        out = {"time": np.arange(1, n + 1) * h}
        for s in signals:
            out[s] = np.asarray(r[s.replace(".", "_", 1)][1:], dtype=float)
        return out
    finally:
        shutil.rmtree(work, ignore_errors=True)


MASTERS = {"fmpy": run_fmpy, "libcosim": run_libcosim, "ecos": run_ecos, "container": run_container}


# ---------------------------------------------------------------------------
# Measurements (shared by tests/python/test_ssp.py and the command line)

STEPS = [4e-3, 2e-3, 1e-3, 5e-4]
CONVERGENCE_T = 1.0
RMS_T = 10.0
RMS_H = 1e-3
HALF_T = 2.0


def active_car():
    """(car parameters, c_sky) of ActiveSuspension.ssp, read from its .ssv sets."""
    comps = {c: p for c, _, p in read_system(ssp_path("ActiveSuspension"))}
    return car_params(**comps["car"]), comps["controller"]["c_sky"]


def convergence(master, steps=STEPS, t_end=CONVERGENCE_T):
    """Max |y_A - y_A,mono| over (0, t_end] per step size, and the observed orders."""
    p, c_sky = active_car()
    mono = Monolithic(p, c_sky)
    errors = []
    for h in steps:
        r = MASTERS[master](ssp_path("ActiveSuspension"), h, t_end, ["car.y_A"])
        X, _, _ = mono.solve(np.concatenate([[0.0], r["time"]]))
        errors.append(float(np.max(np.abs(r["car.y_A"] - X[1:, 0]))))
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(len(errors) - 1)]
    return errors, orders


def rms_reduction(master, h=RMS_H, t_end=RMS_T):
    """RMS body acceleration (and a_w) of the passive (c_sky = 0) and the active
    loop from the master, and the monolithic prediction on the same samples."""
    p, c_sky = active_car()
    sig = ["car.rmsBodyAcceleration", "car.a_w"]
    ssp = ssp_path("ActiveSuspension")
    active = MASTERS[master](ssp, h, t_end, sig)
    passive = MASTERS[master](ssp, h, t_end, sig, overrides={"controller.c_sky": 0.0})
    t = np.concatenate([[0.0], active["time"]])
    mono = {}
    for label, c in (("active", c_sky), ("passive", 0.0)):
        _, _, a = Monolithic(p, c).solve(t)
        mono[label] = trapz_rms(t, a)
    got = {"active": active["car.rmsBodyAcceleration"][-1], "passive": passive["car.rmsBodyAcceleration"][-1]}
    return {
        "master": got,
        "mono": mono,
        "reduction": 1.0 - got["active"] / got["passive"],
        "mono_reduction": 1.0 - mono["active"] / mono["passive"],
        "a_w": {"active": active["car.a_w"][-1], "passive": passive["car.a_w"][-1]},
    }


def half_car(master, h=1e-3, t_end=HALF_T):
    """HalfCarHeave: each car against its own exact passive reference, and the
    rear road against the front road delayed by roadStart_rear."""
    ssp = ssp_path("HalfCarHeave")
    comps = {c: car_params(**p) for c, _, p in read_system(ssp)}
    sig = [f"{c}.{v}" for c in ("front", "rear") for v in ("y_A", "y_road")]
    r = MASTERS[master](ssp, h, t_end, sig)
    t = np.concatenate([[0.0], r["time"]])
    out = {"delay": comps["rear"]["roadStart"]}
    for c in ("front", "rear"):
        X, y, _ = Monolithic(comps[c], 0.0).solve(t)
        out[f"{c}_y_A_err"] = float(np.max(np.abs(r[f"{c}.y_A"] - X[1:, 0])))
        out[f"{c}_road_err"] = float(np.max(np.abs(r[f"{c}.y_road"] - y[1:])))
        out[f"{c}_y_A_max"] = float(np.max(np.abs(X[:, 0])))
    lag = int(round(out["delay"] / h))
    front, rear = r["front.y_road"], r["rear.y_road"]
    out["delay_err"] = float(np.max(np.abs(rear[lag:] - front[: len(front) - lag])))
    out["rear_before_start"] = float(np.max(np.abs(rear[: lag - 1])))
    return out


# ---------------------------------------------------------------------------
# The full vehicle (FullVehicle*.ssp) against the 7-DOF reference of
# tests/python/full_vehicle_reference.py

sys.path.insert(0, str(REPO / "tests" / "python"))
import full_vehicle_reference as fvr  # noqa: E402

FULL_MOTIONS = ["heave", "pitch", "roll"]
FULL_T = 1.0
FULL_RMS_T = 1.0
FULL_RMS_H = 5e-4
# The reference grid: a divisor of every step size, fine enough that the
# reference's own road interpolation is far below the co-simulation errors
# (the bump: h/8; the ISO road, whose RMS acceleration is compared: h/2).
FULL_REF_DIVISIONS = 8
FULL_RMS_REF_DIVISIONS = 2
_REFERENCES = {}


# ActiveFullVehicle's corner with a tyre damper and a force-limited actuator
# (xtask/src/ssp.rs ACTIVE_CORNER*; the tests read them back from the .ssv files).
ACTIVE_CORNER = "FL"
ACTIVE_CORNER_D_R = 400.0
ACTIVE_CORNER_F_MAX = 80.0


def full_vehicle_system(name):
    """(body parameters, corner sets in fvr.CORNERS order, corner parameter sets by name)."""
    comps = {c: p for c, _, p in read_system(ssp_path(name))}
    body = {k: comps["body"][k] for k in fvr.BODY}
    corner = [{k: comps[c][k] for k in fvr.FRONT} for c in fvr.CORNERS]
    return body, corner, {c: comps[c] for c in fvr.CORNERS}


def full_vehicle_skyhooks(name):
    """The Skyhook sets of the system in fvr.CORNERS order (sky_XX: c_sky, F_max), or None."""
    comps = {c: p for c, _, p in read_system(ssp_path(name))}
    if not all(f"sky_{c}" in comps for c in fvr.CORNERS):
        return None
    return [{k: comps[f"sky_{c}"][k] for k in ("c_sky", "F_max")} for c in fvr.CORNERS]


def corner_road(t, p):
    """The built-in road of a corner's parameter set: ISO 8608, a haversine bump, or none."""
    t = np.asarray(t, dtype=float)
    kind = p.get("roadType", 0)
    if kind == 0:
        return np.zeros_like(t)
    if kind == 7:
        return road_profile(t, p)
    if kind == 4:
        tau = t - p["roadStart"]
        inside = (tau >= 0.0) & (tau < p["roadLength"] / p["v"])
        w = 2.0 * math.pi * p["v"] / p["roadLength"]
        return np.where(inside, 0.5 * p["roadHeight"] * (1.0 - np.cos(w * tau)), 0.0)
    raise ValueError(f"road type {kind} has no reference here")


def full_vehicle_reference(name, h_ref, t_end):
    """The 7-DOF response to the corners' roads on the grid k*h_ref: t, q, qdd
    (computed once per system and grid)."""
    key = (str(ssp_path(name)), h_ref, t_end)
    if key not in _REFERENCES:
        _REFERENCES[key] = _full_vehicle_reference(name, h_ref, t_end)
    return _REFERENCES[key]


def _full_vehicle_reference(name, h_ref, t_end):
    body, corner, sets = full_vehicle_system(name)
    t = np.arange(_steps(h_ref, t_end) + 1) * h_ref
    road = np.column_stack([corner_road(t, sets[c]) for c in fvr.CORNERS])
    skyhooks = full_vehicle_skyhooks(name)
    if skyhooks is None:
        q, _, qdd = fvr.simulate(t, road, body=body, corner=corner)
        return t, q, qdd
    q, _, qdd, force, switches = fvr.simulate_skyhook(t, road, skyhooks, body=body, corner=corner)
    return t, q, qdd, force, switches


def full_convergence(master, steps=STEPS, t_end=FULL_T):
    """FullVehicleBump: max |heave|, |pitch|, |roll| error over (0, t_end] per
    step size against the 7-DOF reference, the observed orders per motion,
    and the reference's peak of each motion."""
    h_ref = min(steps) / FULL_REF_DIVISIONS
    _, q, _ = full_vehicle_reference("FullVehicleBump", h_ref, t_end)
    signals = [f"body.{m}" for m in FULL_MOTIONS]
    errors = {m: [] for m in FULL_MOTIONS}
    for h in steps:
        r = MASTERS[master](ssp_path("FullVehicleBump"), h, t_end, signals)
        stride = int(round(h / h_ref))
        ref = q[stride::stride]
        for i, m in enumerate(FULL_MOTIONS):
            errors[m].append(float(np.max(np.abs(r[f"body.{m}"] - ref[:, i]))))
    orders = {m: [math.log2(e[i] / e[i + 1]) for i in range(len(e) - 1)] for m, e in errors.items()}
    peaks = {m: float(np.max(np.abs(q[:, i]))) for i, m in enumerate(FULL_MOTIONS)}
    return errors, orders, peaks


def full_rms(master, h=FULL_RMS_H, t_end=FULL_RMS_T, system="FullVehicle", result=None):
    """FullVehicle (or `system`, of the same components) on the ISO roads: RMS
    heave, pitch and roll accelerations (trapezoidal over [0, t_end], from rest)
    from the master and the 7-DOF reference. `result`: the master's run if
    done already (its body.<motion>Acc signals at h)."""
    h_ref = h / FULL_RMS_REF_DIVISIONS
    _, _, qdd = full_vehicle_reference(system, h_ref, t_end)
    signals = [f"body.{m}Acc" for m in FULL_MOTIONS]
    r = result or MASTERS[master](ssp_path(system), h, t_end, signals)
    t = np.concatenate([[0.0], r["time"]])
    ref = qdd[::FULL_RMS_REF_DIVISIONS]
    got, want = {}, {}
    for i, m in enumerate(FULL_MOTIONS):
        got[m] = trapz_rms(t, np.concatenate([[0.0], r[f"body.{m}Acc"]]))
        want[m] = trapz_rms(t, ref[:, i])
    return got, want


def full_active(master, steps=STEPS, t_end=FULL_T):
    """ActiveFullVehicle on its ISO roads against the 7-DOF reference with a
    skyhook per corner (the limited corner clipped exactly): per step size the
    max error of heave, pitch, roll and the limited corner's wheel y_R over
    (0, t_end] and the observed orders (keyed by signal); at the smallest step the RMS accelerations (master and
    reference) and the limited actuator's force (master and reference)."""
    h_ref = min(steps) / FULL_REF_DIVISIONS
    t_ref, q, qdd, force, switches = full_vehicle_reference("ActiveFullVehicle", h_ref, t_end)
    k = fvr.CORNERS.index(ACTIVE_CORNER)
    # The body's motions and the limited corner's wheel (its tyre damper acts there first).
    wheel = f"{ACTIVE_CORNER}.y_R"
    columns = {**{f"body.{m}": i for i, m in enumerate(FULL_MOTIONS)}, wheel: 3 + k}
    signals = [*columns, *(f"body.{m}Acc" for m in FULL_MOTIONS), f"sky_{ACTIVE_CORNER}.F_A"]
    errors = {s: [] for s in columns}
    for h in steps:
        r = MASTERS[master](ssp_path("ActiveFullVehicle"), h, t_end, signals)
        stride = int(round(h / h_ref))
        ref = q[stride::stride]
        for s, i in columns.items():
            errors[s].append(float(np.max(np.abs(r[s] - ref[:, i]))))
    orders = {s: [math.log2(e[i] / e[i + 1]) for i in range(len(e) - 1)] for s, e in errors.items()}
    peaks = {s: float(np.max(np.abs(q[:, i]))) for s, i in columns.items()}
    t = np.concatenate([[0.0], r["time"]])
    ref_acc = qdd[::stride]
    rms = {
        m: (trapz_rms(t, np.concatenate([[0.0], r[f"body.{m}Acc"]])), trapz_rms(t, ref_acc[:, i]))
        for i, m in enumerate(FULL_MOTIONS)
    }
    return {
        "errors": errors,
        "orders": orders,
        "peaks": peaks,
        "rms": rms,
        "force": r[f"sky_{ACTIVE_CORNER}.F_A"],
        "reference_force": force[:, k],
        "switches": [s for s in switches if k in s[1]],
    }


# ---------------------------------------------------------------------------
# libcosim's ECCO (energy-conservation-based step-size control) on the full
# vehicle's power bonds: CosimAlgorithm.create_ecco_algorithm, the FMUs added
# as local slaves and connected here (from_ssp_file takes no algorithm).


def run_libcosim_ecco(ssp, t_end, signals, params=None):
    """FullVehicle*.ssp under ECCO, one power bond per corner (body: v_XX out,
    F_XX in; corner: F_B out, v_B in). Returns ({"time": t_k, signal: values}
    at the steps ECCO took, number of steps)."""
    from libcosimpy.CosimAlgorithm import CosimAlgorithm, EccoParams
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    work = pathlib.Path(tempfile.mkdtemp(prefix="ssp_ecco_"))
    try:
        with zipfile.ZipFile(ssp) as z:
            z.extractall(work)
        algo = CosimAlgorithm.create_ecco_algorithm(params or EccoParams(step_size=1e-4, min_step_size=1e-5, max_step_size=1e-2, abs_tolerance=1e-4, rel_tolerance=1e-4))
        ex = CosimExecution.from_algorithm(algo)
        components = read_system(ssp)
        index, refs, slaves = {}, {}, []
        for name, source, _ in components:
            slave = CosimLocalSlave(str(work / source), name)
            slaves.append(slave)
            index[name] = ex.add_local_slave(slave)
            refs[name] = {v.name.decode(): v.reference for v in ex.slave_variables(index[name])}
        for name, _, values in components:
            for k, v in values.items():
                _initial_value(ex, index[name], refs[name][k], v)
        from lxml import etree

        with zipfile.ZipFile(ssp) as z:
            root = etree.fromstring(z.read("SystemStructure.ssd"))
        for c in root.iterfind("ssd:System/ssd:Connections/ssd:Connection", NS):
            se, sc, ee, ec = (c.get(a) for a in ("startElement", "startConnector", "endElement", "endConnector"))
            ex.connect_real_variables(index[se], refs[se][sc], index[ee], refs[ee][ec])
        for c in fvr.CORNERS:
            b, k = refs["body"], refs[c]
            rc = algo.add_power_bond(index["body"], b[f"v_{c}"], b[f"F_{c}"], index[c], k["F_B"], k["v_B"])
            if rc != 0:
                raise RuntimeError(f"ecco: power bond {c} refused")
        obs = CosimObserver.create_last_value()
        ex.add_observer(obs)
        by_slave = {}
        for s in signals:
            el, var = s.split(".", 1)
            by_slave.setdefault(el, []).append((s, refs[el][var]))
        times, out = [], {s: [] for s in signals}
        end_ns = int(round(t_end * 1e9))
        while ex.status().current_time < end_ns:
            if not ex.step(1):
                raise RuntimeError("ecco: step failed")
            times.append(ex.status().current_time * 1e-9)
            for el, items in by_slave.items():
                for (s, _), v in zip(items, obs.last_real_values(index[el], [vr for _, vr in items])):
                    out[s].append(v)
        result = {"time": np.array(times)}
        result.update({s: np.array(v) for s, v in out.items()})
        return result, len(times)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def full_ecco(t_end=FULL_T):
    """ECCO on FullVehicleBump: steps, max heave/pitch/roll error against the
    7-DOF reference (interpolated linearly on its 1/16 ms grid), wall time."""
    import time

    h_ref = min(STEPS) / FULL_REF_DIVISIONS
    t_ref, q, _ = full_vehicle_reference("FullVehicleBump", h_ref, t_end)
    start = time.perf_counter()
    r, steps = run_libcosim_ecco(ssp_path("FullVehicleBump"), t_end, [f"body.{m}" for m in FULL_MOTIONS])
    wall = time.perf_counter() - start
    keep = r["time"] <= t_end + 1e-12
    errors = {
        m: float(np.max(np.abs(r[f"body.{m}"][keep] - np.interp(r["time"][keep], t_ref, q[:, i]))))
        for i, m in enumerate(FULL_MOTIONS)
    }
    return {"steps": steps, "errors": errors, "wall_s": wall, "t_last": float(r["time"][-1])}


def main(argv):
    masters = argv or list(MASTERS)
    for m in masters:
        try:
            errors, orders = convergence(m)
            rms = rms_reduction(m)
            half = half_car(m)
        except Exception as e:  # report and go on with the next master
            print(f"{m}: FAILED: {type(e).__name__}: {e}")
            continue
        print(f"{m}:")
        print("  y_A error, h = " + ", ".join(f"{h * 1e3:g} ms: {e:.3e}" for h, e in zip(STEPS, errors)))
        print("  observed order " + ", ".join(f"{p:.3f}" for p in orders))
        print(
            f"  RMS a_A passive {rms['master']['passive']:.5f} active {rms['master']['active']:.5f} m/s2, "
            f"reduction {100 * rms['reduction']:.2f} % (monolithic {rms['mono']['passive']:.5f} -> "
            f"{rms['mono']['active']:.5f}, {100 * rms['mono_reduction']:.2f} %)"
        )
        print(f"  a_w passive {rms['a_w']['passive']:.5f} active {rms['a_w']['active']:.5f} m/s2")
        print("  half car: " + ", ".join(f"{k} {v:.3g}" for k, v in half.items()))
        try:
            ferr, forders, peaks = full_convergence(m)
            got, want = full_rms(m)
        except Exception as e:  # report and go on with the next master
            print(f"  full vehicle: FAILED: {type(e).__name__}: {e}")
            continue
        for mo in FULL_MOTIONS:
            print(
                f"  full vehicle {mo}: error "
                + ", ".join(f"{h * 1e3:g} ms: {e:.3e}" for h, e in zip(STEPS, ferr[mo]))
                + f" (peak {peaks[mo]:.3e}); order "
                + ", ".join(f"{p:.3f}" for p in forders[mo])
            )
        if m == "libcosim":
            ecco = full_ecco()
            print(
                f"  full vehicle, libcosim ECCO: {ecco['steps']} steps over {FULL_T:g} s, max error "
                + ", ".join(f"{mo} {e:.3e}" for mo, e in ecco["errors"].items())
                + f", {ecco['wall_s']:.1f} s wall"
            )
        print(
            f"  full vehicle RMS acc at h = {FULL_RMS_H * 1e3:g} ms: "
            + ", ".join(f"{mo} {got[mo]:.5f} vs {want[mo]:.5f} ({100 * (got[mo] / want[mo] - 1):+.2f} %)" for mo in FULL_MOTIONS)
        )


if __name__ == "__main__":
    if len(sys.argv) > 1 and pathlib.Path(sys.argv[1]).is_dir():
        SSP_DIR = pathlib.Path(sys.argv.pop(1))
    main(sys.argv[1:])
