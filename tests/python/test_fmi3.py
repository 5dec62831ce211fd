"""QuarterCar and Skyhook as FMI 3.0 FMUs (target/fmu/fmi3/, next to the FMI
2.0 FMUs of $QUARTERCAR_FMU): the same binary and model binding behind the
FMI 3.0 layer, with a modelDescription.xml generated from the FMI 2.0 one.

* validation: fmpy's schema and model-description checks find nothing;
* physics: the seed step against its closed form, the seed sine and the
  default car against the exact discrete reference (scipy);
* FMI 3.0 Co-Simulation equals FMI 2.0 Co-Simulation bit for bit (no early
  return), Model Exchange matches Co-Simulation within the solver tolerance;
* events: with event mode and early return fmi3DoStep stops at every contact
  switch and road breakpoint; the switch times are the independent hybrid
  reference's (scipy DOP853 with event location) and the trajectory is the
  one without early return; the intermediate-update callback sees the same
  events and can ask for the early return;
* directional and adjoint derivatives (the adjoint is the transposed
  product), output derivatives, FMU states (get/set/serialize).
"""

import ctypes
import math
import pathlib

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.validation import validate_fmu

import fmus
from quartercar_reference import OUTPUTS, SEED, VR, params, seed_step, simulate
from test_contact import hybrid_reference

STATES = ["y_A", "v_A", "y_R", "v_R"]
# The lift-off case: a 0.15 m half-sine bump over 0.5 m at 15 m/s from 0.05 s.
BUMP = {"roadType": 3, "roadHeight": 0.15, "roadLength": 0.5, "v": 15.0, "roadStart": 0.05, "tireLiftOff": True}
BREAKPOINTS = [0.05, 0.05 + 0.5 / 15.0]


@pytest.fixture(scope="session")
def fmi3_dir(fmu_path):
    return pathlib.Path(fmu_path).parent / "fmi3"


@pytest.fixture(scope="session")
def car3(fmi3_dir):
    path = fmi3_dir / "QuarterCar.fmu"
    assert path.is_file(), f"{path} missing: run `cargo xtask fmu`"
    return str(path)


@pytest.fixture(scope="session")
def sky3(fmi3_dir):
    return str(fmi3_dir / "Skyhook.fmu")


@pytest.fixture(scope="session")
def car3_unzipped(car3, tmp_path_factory):
    return extract(car3, unzipdir=str(tmp_path_factory.mktemp("QuarterCar3")))


def cs(path, start_values, interval=1e-3, stop_time=1.0, output=None, **kw):
    return simulate_fmu(
        path,
        fmi_type="CoSimulation",
        start_values=start_values,
        output_interval=interval,
        stop_time=stop_time,
        output=output or OUTPUTS + ["y_road", "contact"],
        **kw,
    )


# --------------------------------------------------------------------------
# Validation


@pytest.mark.parametrize("name", fmus.names("3.0"))
def test_fmi3_fmus_validate_clean(fmu_file, name):
    path = fmu_file(name, "3.0")
    assert validate_fmu(path) == []
    md = read_model_description(path, validate=True)
    assert md.fmiVersion == "3.0"
    assert md.coSimulation is not None and md.coSimulation.modelIdentifier == name


def test_the_generated_xml_is_the_fmi2_interface(fmu_path, car3):
    md2, md3 = read_model_description(fmu_path), read_model_description(car3)
    assert md3.guid == md2.guid
    v2 = {v.name: v for v in md2.modelVariables}
    v3 = {v.name: v for v in md3.modelVariables}
    # FMI 3.0 adds the independent variable and one variable per event indicator.
    assert set(v3) - set(v2) == {"time", "eventIndicator1", "eventIndicator2", "eventIndicator3"}
    types = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
    for name, a in v2.items():
        b = v3[name]
        assert (b.valueReference, b.causality, b.variability) == (a.valueReference, a.causality, a.variability), name
        assert b.type == types[a.type], name
        assert (b.start, b.min, b.max, b.unit) == (a.start, a.min, a.max, a.unit), name
    deps2 = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md2.outputs}
    deps3 = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md3.outputs}
    assert deps3 == deps2
    assert [u.variable.name for u in md3.derivatives] == [u.variable.name for u in md2.derivatives]
    assert len(md3.eventIndicators) == md2.numberOfEventIndicators == 3
    assert md3.coSimulation.hasEventMode and md3.coSimulation.providesIntermediateUpdate
    assert md3.modelExchange.providesAdjointDerivatives


# --------------------------------------------------------------------------
# Physics, and FMI 3.0 = FMI 2.0


def test_seed_step_matches_the_closed_form(car3):
    res = cs(car3, {**SEED, "y_S": 0.1}, stop_time=2.0, output=OUTPUTS)
    y, v, _ = seed_step(res["time"], 0.1)
    np.testing.assert_allclose(res["y_R"], y, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res["v_R"], v, rtol=0, atol=1e-9)
    assert np.all(res["y_A"] == 0.0)


def sine_input(w, amp=0.01, h=1e-3, t_end=1.0):
    n = int(round(t_end / h))
    t = np.arange(n + 1) * h
    signals = np.zeros(n + 1, dtype=[("time", np.float64), ("y_S", np.float64), ("F_A", np.float64)])
    signals["time"], signals["y_S"] = t, amp * np.sin(w * t)
    return signals


@pytest.mark.parametrize("case", ["seed-sine", "default-car"])
def test_matches_the_exact_discrete_reference(car3, case):
    if case == "seed-sine":
        start, signals = dict(SEED), sine_input(50.0)
    else:
        start = {}
        signals = sine_input(8.0, amp=0.02)
        signals["F_A"] = 200.0 * np.cos(3.0 * signals["time"])
    res = simulate_fmu(car3, fmi_type="CoSimulation", start_values=start, input=signals,
                       output_interval=1e-3, stop_time=1.0, output=OUTPUTS)
    t = signals["time"]
    np.testing.assert_array_equal(res["time"], t)
    u = np.column_stack([signals["y_S"], signals["F_A"]])
    Y = simulate(params(**start), t, u)
    for j, name in enumerate(OUTPUTS):
        scale = max(np.max(np.abs(Y[:, j])), 1e-12)
        np.testing.assert_allclose(res[name], Y[:, j], rtol=0, atol=1e-9 * scale, err_msg=f"{case} {name}")


CASES = {
    "default step": ({"y_S": 0.05}, None),
    "seed sine": (dict(SEED), sine_input(50.0)),
    "lift-off bump": (BUMP, None),
    "bump stops": ({"roadType": 1, "roadHeight": 0.08, "roadStart": 0.0537, "travelLimit": 0.02}, None),
}


@pytest.mark.parametrize("case", list(CASES))
def test_co_simulation_is_bit_identical_to_fmi2(fmu_path, car3, case):
    start, signals = CASES[case]
    r2 = cs(fmu_path, start, input=signals)
    r3 = cs(car3, start, input=signals)
    assert len(r2) == len(r3)
    for name in r2.dtype.names:
        assert np.array_equal(r2[name], r3[name]), f"{case}: {name} differs"


def test_skyhook_is_bit_identical_to_fmi2(fmu_path, sky3):
    sky2 = str(pathlib.Path(fmu_path).parent / "Skyhook.fmu")
    signals = np.zeros(11, dtype=[("time", np.float64), ("v_A", np.float64), ("v_R", np.float64)])
    signals["time"] = np.linspace(0.0, 1.0, 11)
    signals["v_A"] = np.linspace(-1.0, 1.0, 11)
    start = {"F_max": 1500.0}
    r2 = cs(sky2, start, interval=0.1, input=signals, output=["F_A"])
    r3 = cs(sky3, start, interval=0.1, input=signals, output=["F_A"])
    np.testing.assert_array_equal(r2["F_A"], r3["F_A"])
    # The output after the step from t_k holds the input set at t_k.
    held = np.concatenate([[signals["v_A"][0]], signals["v_A"][:-1]])
    np.testing.assert_array_equal(r3["F_A"], np.clip(-2000.0 * held, -1500.0, 1500.0))


@pytest.mark.parametrize("case", ["default step", "lift-off bump"])
def test_model_exchange_matches_co_simulation(car3, case):
    start = CASES[case][0]
    ref = cs(car3, start)
    me = simulate_fmu(car3, fmi_type="ModelExchange", start_values=start, output_interval=1e-3, stop_time=1.0,
                      relative_tolerance=1e-10, record_events=False, output=OUTPUTS + ["contact"])
    height = start.get("roadHeight", start.get("y_S"))
    for name in ["y_A", "y_R"]:
        err = np.max(np.abs(np.interp(ref["time"], me["time"], me[name]) - ref[name]))
        assert err <= 1e-6 * height, f"{case} {name}: {err:.3e}"
    if case == "lift-off bump":
        assert not np.all(me["contact"]) and not np.all(ref["contact"]), "the wheel must leave the road"


# --------------------------------------------------------------------------
# Event mode, early return, intermediate update


def off_grid(times, h):
    return [t for t in times if abs(t / h - round(t / h)) > 1e-6]


@pytest.fixture(scope="module")
def early_return_runs(car3):
    through = cs(car3, BUMP)
    early = cs(car3, BUMP, use_event_mode=True, early_return_allowed=True)
    return through, early


def test_early_return_stops_at_each_switch_of_the_reference(early_return_runs):
    _, early = early_return_runs
    stops = sorted(set(off_grid(early["time"], 1e-3)))
    breakpoints = [t for t in stops if any(abs(t - b) < 1e-12 for b in BREAKPOINTS)]
    switches = [t for t in stops if t not in breakpoints]
    _, _, ref = hybrid_reference(BUMP, np.arange(1001) * 1e-3)
    ref_times = [t for t, what in ref if what == "contact"]
    assert len(ref_times) >= 2, ref  # lift-off and touch-down at least
    assert len(switches) == len(ref_times), (switches, ref_times)
    for got, want in zip(switches, ref_times):
        assert abs(got - want) <= 1e-9, (got, want)
    # The breakpoint inside a step (the bump's end) is an early return too.
    assert len(breakpoints) == 1 and abs(breakpoints[0] - BREAKPOINTS[1]) < 1e-12


def test_early_return_changes_the_trajectory_only_by_round_off(early_return_runs):
    through, early = early_return_runs
    grid = {round(t / 1e-3): i for i, t in enumerate(early["time"]) if abs(t / 1e-3 - round(t / 1e-3)) <= 1e-6}
    assert len(grid) == len(through)
    idx = [grid[k] for k in range(len(through))]
    for name in STATES:
        scale = np.max(np.abs(through[name]))
        err = np.max(np.abs(early[name][idx] - through[name]))
        assert err <= 1e-9 * scale, f"{name}: {err:.3e} of {scale:.3e}"
    np.testing.assert_array_equal(early["contact"][idx], through["contact"])


def make_slave(unzipdir, name="fmi3", **kw):
    md = read_model_description(unzipdir)
    slave = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="QuarterCar", instanceName=name)
    slave.instantiate(**kw)
    return slave


def start_bump(slave):
    for name, value in BUMP.items():
        if isinstance(value, bool):
            slave.setBoolean([VR[name]], [value])
        elif name == "roadType":
            slave.setInt32([VR[name]], [value])
        else:
            slave.setFloat64([VR[name]], [value])
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()


def test_doStep_reports_the_event_and_event_mode_follows(car3_unzipped):
    slave = make_slave(car3_unzipped, eventModeUsed=True, earlyReturnAllowed=True)
    start_bump(slave)
    # Event mode after initialization (eventModeUsed): no time event announced in CS.
    need, terminate, _, _, next_defined, _ = slave.updateDiscreteStates()
    assert not need and not terminate and not next_defined
    slave.enterStepMode()
    t, stops = 0.0, []
    while t < 0.3:
        event, terminate, early, last = slave.doStep(t, 0.01)
        assert not terminate
        if early:
            assert event and t < last < t + 0.01
            stops.append(last)
            slave.enterEventMode()
            slave.updateDiscreteStates()
            slave.enterStepMode()
            t = last
        else:
            assert not event and last == t + 0.01
            t = t + 0.01
    assert len(stops) >= 3  # bump end, lift-off, touch-down
    slave.terminate()
    slave.freeInstance()


def test_intermediate_update_sees_each_event_and_can_return_early(car3_unzipped):
    calls = []

    def callback(env, t, set_requested, get_allowed, finished, can_return_early, requested, requested_time):
        calls.append((t, bool(can_return_early)))
        requested[0] = bool(can_return_early) and len(calls) == 1

    # Without early return the callback still sees the events, and the step is FMI 2.0's.
    seen = make_slave(car3_unzipped, "seen", intermediateUpdate=callback)
    plain = make_slave(car3_unzipped, "plain")
    for slave in (seen, plain):
        start_bump(slave)
    for k in range(30):
        for slave in (seen, plain):
            event, _, early, _ = slave.doStep(k * 0.01, 0.01)
            assert not event and not early
    assert len(calls) >= 3 and not any(c for _, c in calls)
    vrs = [VR[n] for n in STATES]
    assert seen.getFloat64(vrs) == plain.getFloat64(vrs)
    # With early return allowed, the first call asks for it: the step ends there.
    calls.clear()
    asked = make_slave(car3_unzipped, "asked", earlyReturnAllowed=True, intermediateUpdate=callback)
    start_bump(asked)
    t = 0.0
    while not calls:
        event, _, early, last = asked.doStep(t, 0.01)
        t = last
    assert early and not event and last == calls[0][0] and calls[0][1]
    for slave in (seen, plain, asked):
        slave.terminate()
        slave.freeInstance()


# --------------------------------------------------------------------------
# Derivatives and FMU states


def test_adjoint_is_the_transposed_directional_derivative(car3_unzipped):
    # Parameters of this test (none at its default), so the Jacobian below is this test's own.
    p = {"m_A": 300.0, "m_R": 40.0, "c_A": 25000.0, "d_A": 1800.0, "c_R": 180000.0, "d_R": 350.0}
    slave = make_slave(car3_unzipped)
    slave.setFloat64([VR[n] for n in p], list(p.values()))
    slave.setFloat64([VR["y_S"]], [0.03])
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    slave.doStep(0.0, 0.01)
    unknowns = [VR[n] for n in ["a_A", "a_R", "tireForce", "suspensionTravel"]]
    knowns = [VR[n] for n in ["y_S", "F_A"] + STATES]
    mA, mR, cA, dA, cR, dR = (p[n] for n in ["m_A", "m_R", "c_A", "d_A", "c_R", "d_R"])
    # The rows of C and D for these outputs, written out from the equations of motion
    # (columns y_S, F_A, y_A, v_A, y_R, v_R):
    #   m_A a_A = -c_A (y_A - y_R) - d_A (v_A - v_R) + F_A
    #   m_R a_R =  c_A (y_A - y_R) + d_A (v_A - v_R) - c_R (y_R - y_S) - d_R (v_R - der(y_S)) - F_A
    #   tireForce = -c_R (y_R - y_S) - d_R (v_R - der(y_S)),  suspensionTravel = y_A - y_R
    J = np.array([
        [0.0, 1 / mA, -cA / mA, -dA / mA, cA / mA, dA / mA],
        [cR / mR, -1 / mR, cA / mR, dA / mR, -(cA + cR) / mR, -(dA + dR) / mR],
        [cR, 0.0, 0.0, 0.0, -cR, -dR],
        [0.0, 0.0, 1.0, 0.0, -1.0, 0.0],
    ])
    # The FMU's directional derivatives are these rows (each a quotient or a parameter: to 1 ulp).
    for j in range(len(knowns)):
        column = slave.getDirectionalDerivative(unknowns, knowns, list(np.eye(len(knowns))[j]))
        np.testing.assert_allclose(column, J[:, j], rtol=2.3e-16, atol=0, err_msg=f"column {j}")
    # The adjoint is J's transpose applied to the seed, J written out above (not the FMU's).
    seed = [0.3, -1.0, 2.0, 0.5]
    # (fmpy's default nSensitivity is len(unknowns); the adjoint's is len(knowns).)
    adjoint = slave.getAdjointDerivative(unknowns, knowns, seed, nSensitivity=len(knowns))
    expected = J.T @ np.array(seed)
    # Four products summed in some order: a few ulps of the largest term.
    scale = np.abs(J.T) @ np.abs(np.array(seed))
    assert np.all(np.abs(np.array(adjoint) - expected) <= 8 * np.finfo(float).eps * scale), (adjoint, expected)
    slave.terminate()
    slave.freeInstance()


def test_fmu_state_round_trip_and_output_derivatives(car3_unzipped):
    a = make_slave(car3_unzipped, "a")
    start_bump(a)
    for k in range(60):
        a.doStep(k * 1e-3, 1e-3)
    state = a.getFMUState()
    data = a.serializeFMUState(state)
    assert bytes(data[:8]) == b"FMI3STAT"
    vrs = [VR[n] for n in STATES + ["tireForce"]]
    for k in range(60, 200):
        a.doStep(k * 1e-3, 1e-3)
    after = a.getFloat64(vrs)
    # A second instance restored from the bytes continues identically.
    b = make_slave(car3_unzipped, "b")
    b.setFMUState(b.deserializeFMUState(data))
    for k in range(60, 200):
        b.doStep(k * 1e-3, 1e-3)
    assert b.getFloat64(vrs) == after
    # And the first, set back, too.
    a.setFMUState(state)
    for k in range(60, 200):
        a.doStep(k * 1e-3, 1e-3)
    assert a.getFloat64(vrs) == after
    # dy_R/dt is v_R.
    (dy,) = a.getOutputDerivatives([VR["y_R"]], [1])
    assert dy == a.getFloat64([VR["v_R"]])[0]
    a.freeFMUState(state)
    for s in (a, b):
        s.terminate()
        s.freeInstance()


# --------------------------------------------------------------------------
# The FMI 3.0 cross-check tree (fmus/3.0/{cs,me}/x86_64-linux/QuarterCar/...)

from test_cross_check import CASES as XC_CASES  # noqa: E402
from test_cross_check import IDS as XC_IDS  # noqa: E402
from test_cross_check import MODELS as XC_MODELS  # noqa: E402
from test_cross_check import as_matrix, tree  # noqa: E402,F401  (tree: the fixture)
from test_cross_check import simulate as xc_simulate  # noqa: E402


def fmi3_model_dir(tree, fmi_type, model):
    versions = sorted((tree / "fmus" / "3.0" / fmi_type / "x86_64-linux" / "QuarterCar").glob("*"))
    assert len(versions) == 1, versions
    path = versions[0] / model
    assert sorted(p.name for p in versions[0].iterdir()) == sorted(XC_MODELS)
    return path


@pytest.mark.parametrize("fmi_type, model", XC_CASES, ids=XC_IDS)
def test_fmi3_cross_check_model_validates_and_matches_its_reference(tree, fmi_type, model):
    # fmpy's vendor-repo walk skips FMI 3.0 directories, so its per-model check is called directly.
    from fmpy.cross_check.validate_vendor_repo import validate_test_fmu

    path = fmi3_model_dir(tree, fmi_type, model)
    assert validate_test_fmu(str(path)) == []
    assert read_model_description(str(path / f"{model}.fmu")).fmiVersion == "3.0"
    opts, reference, result = xc_simulate(path, fmi_type, model)
    names = list(reference.dtype.names[1:])
    t = result["time"]
    if fmi_type == "me":
        first = np.concatenate(([True], np.diff(t) > 0))
        result, t = result[first], t[first]
    np.testing.assert_array_equal(t, reference["time"])
    rtol = 1e-10 if fmi_type == "cs" else 200 * opts["RelTol"]
    got, want = as_matrix(result, names), as_matrix(reference, names)
    for j, name in enumerate(names):
        scale = max(np.ptp(want[:, j]), 1e-12)
        err = np.max(np.abs(got[:, j] - want[:, j]))
        assert err <= rtol * scale + 1e-13, f"{fmi_type}/{model} {name}: {err:.3e} > {rtol:g} x {scale:.3e}"


# --------------------------------------------------------------------------
# FMU3Model by hand


def test_fmu3model_by_hand_derivatives_are_A_x_plus_B_u(car3_unzipped):
    """fmpy's FMU3Model driven call by call: 4 states and 3 event indicators, and
    fmi3GetContinuousStateDerivatives = A x + B u of the reference matrices
    (quartercar_reference.state_space) to rounding, outputs C x + D u, the
    states read back bit-exactly, positive nominals."""
    from quartercar_reference import DERIVATIVE_VRS, INPUT_VRS, OUTPUT_VRS, state_space

    md = read_model_description(car3_unzipped)
    model = FMU3Model(guid=md.guid, unzipDirectory=car3_unzipped, modelIdentifier="QuarterCar", instanceName="me3")
    model.instantiate()
    model.enterInitializationMode()
    model.setFloat64(INPUT_VRS, [0.05, 0.0])
    model.exitInitializationMode()
    need_update, terminate, _, _, _, _ = model.updateDiscreteStates()
    assert (need_update, terminate) == (False, False)
    model.enterContinuousTimeMode()
    nx = model.getNumberOfContinuousStates()
    assert (nx, model.getNumberOfEventIndicators()) == (4, 3)
    arr = lambda n: (ctypes.c_double * n)(*([math.nan] * n))  # noqa: E731
    A, B, C, D = state_space(params())
    AB, CD = np.hstack([A, B]), np.hstack([C, D])
    eps8 = 8 * np.finfo(float).eps
    rng = np.random.default_rng(11)
    for i in range(20):
        x = rng.uniform(-1, 1, nx) * [0.05, 0.5, 0.05, 0.5]
        u = rng.uniform(-1, 1, 2) * [0.05, 500.0]
        model.setTime(0.01 * (i + 1))
        model.setFloat64(INPUT_VRS, list(u))
        model.setContinuousStates((ctypes.c_double * nx)(*x), nx)
        back = arr(nx)
        model.getContinuousStates(back, nx)
        assert np.array_equal(np.array(back), x)
        dx = arr(nx)
        model.getContinuousStateDerivatives(dx, nx)
        xu = np.concatenate([x, u])
        assert np.all(np.abs(np.array(dx) - AB @ xu) <= eps8 * (np.abs(AB) @ np.abs(xu))), (i, list(dx))
        assert model.getFloat64(DERIVATIVE_VRS) == list(dx)
        y = np.array(model.getFloat64(OUTPUT_VRS))
        assert np.all(np.abs(y - CD @ xu) <= eps8 * (np.abs(CD) @ np.abs(xu))), (i, y)
        z = arr(3)
        model.getEventIndicators(z, 3)
        assert np.all(np.isfinite(np.array(z)))
        _, terminate = model.completedIntegratorStep()
        assert not terminate
    nominals = arr(nx)
    model.getNominalsOfContinuousStates(nominals, nx)
    assert np.all(np.array(nominals) > 0.0)
    model.terminate()
    model.freeInstance()
