"""Model Exchange: fmpy's CVode run against the exact solution, and the ME
API (FMU2Model) driven by hand against the reference matrices.

The ME interface has states x = [y_A, v_A, y_R, v_R] (ModelStructure/
Derivatives order) with derivatives der(y_A), der(v_A), der(y_R), der(v_R),
xdot = A x + B u (no input rates in ME), y = C x + D u.
"""

import ctypes
import inspect

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException  # fmpy defines it in fmi1 (not re-exported by fmi2)
from fmpy.fmi2 import fmi2Error, fmi2OK, fmi2Real

from fmu_driver import initialize
from quartercar_reference import (
    DERIVATIVE_VRS,
    INPUT_VRS,
    OUTPUT_VRS,
    OUTPUTS,
    SEED,
    STATES,
    VR,
    params,
    seed_step,
    simulate,
    state_space,
)

NX = 4
NZ = 3  # event indicators: slot 0 tyre contact, slots 1/2 extension/compression bump stop


def test_state_order_and_capabilities(model_description):
    md = model_description
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == "QuarterCar"
    assert md.numberOfContinuousStates == NX
    # tyre contact, extension stop, compression stop
    assert md.numberOfEventIndicators == NZ
    # the ride-quality metrics accumulate at completed integrator steps
    assert md.modelExchange.completedIntegratorStepNotNeeded is False
    # the order every test here relies on: x = [y_A, v_A, y_R, v_R]
    assert [d.variable.derivative.name for d in md.derivatives] == STATES
    assert [d.variable.valueReference for d in md.derivatives] == DERIVATIVE_VRS
    assert md.modelExchange.providesDirectionalDerivative is True


# --------------------------------------------------------------------------
# fmpy.simulate_fmu with CVode


def run_me(fmu_path, start_values):
    return simulate_fmu(
        fmu_path,
        fmi_type="ModelExchange",
        start_values=start_values,
        relative_tolerance=1e-8,
        output_interval=1e-3,
        stop_time=2.0,
    )


def test_cvode_is_fmpys_default_me_solver():
    # the runs below rely on the default solver (no `solver=` argument)
    assert inspect.signature(simulate_fmu).parameters["solver"].default == "CVode"


# CVode's tolerances are local (per step): rtol 1e-8, atol = rtol*nominal
# (fmpy multiplies the FMU's nominals 0.01 m, 0.1 m/s by rtol, i.e. 1e-10 m,
# 1e-9 m/s). The global error of a BDF run over ~10^3 steps accumulates to
# 10..100 times that: 1e-6 of the response scale leaves that margin (measured
# ~2e-7). Scales: positions - the road step height; every other output - its
# largest magnitude over the run (velocities ~ step x wheel frequency).
ME_REL = 1e-6
POSITIONS = ["y_A", "y_R", "suspensionTravel", "tireDeflection"]


def assert_me_close(res, Y_ref, step, names):
    problems = []
    for name in names:
        j = OUTPUTS.index(name)
        scale = step if name in POSITIONS else np.max(np.abs(Y_ref[:, j]))
        err = np.max(np.abs(res[name] - Y_ref[:, j]))
        if not err <= ME_REL * scale:
            problems.append(f"{name}: max |err| {err:.3e} > {ME_REL:g} x {scale:.3e}")
    assert not problems, "\n".join(problems)


def test_me_default_car_road_step_matches_exact_solution(fmu_path):
    step = 0.05
    res = run_me(fmu_path, {"y_S": step})
    t = res["time"]
    assert len(t) == 2001
    np.testing.assert_allclose(t, np.arange(2001) * 1e-3, rtol=0, atol=1e-12)
    # exact (matrix exponential) answer for the constant input
    Y_ref = simulate(params(), t, np.tile([step, 0.0], (len(t), 1)))
    assert_me_close(res, Y_ref, step, OUTPUTS)
    # the comparison is not trivial: the body and wheel both move by centimetres
    assert np.max(np.abs(Y_ref[:, OUTPUTS.index("y_A")])) > 0.05
    assert np.max(np.abs(Y_ref[:, OUTPUTS.index("y_R")])) > 0.05


def test_me_seed_road_step_matches_closed_form(fmu_path):
    step = 0.1
    res = run_me(fmu_path, {**SEED, "y_S": step})
    t = res["time"]
    y, v, a = seed_step(t, step)
    p = params(**SEED)
    Y_ref = np.zeros((len(t), 9))
    Y_ref[:, OUTPUTS.index("y_R")] = y
    Y_ref[:, OUTPUTS.index("v_R")] = v
    Y_ref[:, OUTPUTS.index("a_R")] = a
    Y_ref[:, OUTPUTS.index("suspensionTravel")] = -y
    Y_ref[:, OUTPUTS.index("tireDeflection")] = y - step
    Y_ref[:, OUTPUTS.index("tireForce")] = -p["c_R"] * (y - step)
    assert_me_close(res, Y_ref, step, [n for n in OUTPUTS if not n.endswith("_A")])
    # body fixed: der(y_A) = der(v_A) = 0 exactly, so the integrator keeps them at 0
    for name in ("y_A", "v_A", "a_A"):
        assert np.all(res[name] == 0.0), (name, np.max(np.abs(res[name])))


# --------------------------------------------------------------------------
# FMU2Model by hand


def vec(values):
    values = list(values)
    return (fmi2Real * len(values))(*values)


def to_continuous_time(model, overrides=None, u0=(0.0, 0.0)):
    initialize(model, overrides, u0)
    # no discrete states and no events: one call settles the event iteration
    new_discrete_states_needed, terminate, nominals_changed, values_changed, next_defined, _ = model.newDiscreteStates()
    assert (new_discrete_states_needed, terminate, next_defined) == (False, False, False)
    model.enterContinuousTimeMode()


def derivatives(model):
    dx = vec([np.nan] * NX)
    assert model.getDerivatives(dx, NX) == fmi2OK
    return np.array(list(dx))


def states(model):
    x = vec([np.nan] * NX)
    assert model.getContinuousStates(x, NX) == fmi2OK
    return np.array(list(x))


CONFIGS = {
    "default": {},
    "tyre_damping_other_masses": {"d_R": 40.0, "m_A": 400.0, "m_R": 38.0, "c_A": 30000.0},
    "seed_body_fixed": dict(SEED),
}


def rounding_bound(M, v):
    """|M v| evaluated in another summation order differs by at most
    (n + 1) eps sum|M_ij v_j| (n <= 6 terms); 8 eps is the bound used."""
    return 8 * np.finfo(float).eps * (np.abs(M) @ np.abs(v))


@pytest.mark.parametrize("config", list(CONFIGS))
def test_get_derivatives_is_A_x_plus_B_u(make_model, config):
    p = params(**CONFIGS[config])
    A, B, C, D = state_space(p)
    model = make_model()
    to_continuous_time(model, CONFIGS[config], u0=(0.05, 0.0))
    # initial state: static equilibrium, the road step only enters through B
    x0 = states(model)
    assert np.all(x0 == 0.0), x0
    np.testing.assert_allclose(derivatives(model), B @ [0.05, 0.0], rtol=1e-15, atol=0)

    rng = np.random.default_rng(7)
    for i in range(20):
        x = rng.uniform(-1, 1, NX) * [0.05, 0.5, 0.05, 0.5]
        u = rng.uniform(-1, 1, 2) * [0.05, 500.0]
        t = 0.01 * (i + 1)
        model.setTime(t)
        model.setReal(INPUT_VRS, list(u))
        assert model.setContinuousStates(vec(x), NX) == fmi2OK
        # the states read back bit-exactly
        assert np.array_equal(states(model), x)
        dx = derivatives(model)
        xu = np.concatenate([x, u])
        AB = np.hstack([A, B])
        ref = AB @ xu
        assert np.all(np.abs(dx - ref) <= rounding_bound(AB, xu)), (i, dx, ref)
        # the der(...) variables are the same numbers as fmi2GetDerivatives
        assert model.getReal(DERIVATIVE_VRS) == list(dx)
        # outputs at this state: y = C x + D u (no input rates in ME)
        CD = np.hstack([C, D])
        y = np.array(model.getReal(OUTPUT_VRS))
        assert np.all(np.abs(y - CD @ xu) <= rounding_bound(CD, xu)), (i, y, CD @ xu)
        # time-invariant: another time, the same derivatives
        model.setTime(t + 1.0)
        assert np.array_equal(derivatives(model), dx)
    if p["bodyFixed"]:
        # body rows of A and B vanish: whatever the body states, no body motion
        assert dx[0] == 0.0 and dx[1] == 0.0


def test_tunable_parameter_changed_in_event_mode_changes_the_derivatives(make_model):
    model = make_model()
    to_continuous_time(model, u0=(0.0, 0.0))
    x = np.array([0.01, -0.2, 0.003, 0.4])
    model.setContinuousStates(vec(x), NX)
    model.enterEventMode()
    model.setReal([VR["d_R"], VR["m_R"]], [60.0, 50.0])
    model.newDiscreteStates()
    model.enterContinuousTimeMode()
    A, B, C, D = state_space(params(d_R=60.0, m_R=50.0))
    np.testing.assert_allclose(derivatives(model), A @ x, rtol=0, atol=np.max(rounding_bound(A, x)))
    # and not the old ones
    A0 = state_space(params())[0]
    assert abs(derivatives(model)[3] - (A0 @ x)[3]) > 1.0


def test_nominals_event_indicators_and_completed_integrator_step(make_model, model_description):
    model = make_model()
    # nominals may be asked for right after instantiation
    nominal = vec([np.nan] * NX)
    assert model.getNominalsOfContinuousStates(nominal, NX) == fmi2OK
    nominal = np.array(list(nominal))
    assert np.all(np.isfinite(nominal)) and np.all(nominal > 0.0), nominal

    to_continuous_time(model)
    again = vec([np.nan] * NX)
    assert model.getNominalsOfContinuousStates(again, NX) == fmi2OK
    assert list(again) == list(nominal)

    assert model_description.numberOfEventIndicators == NZ
    # tireLiftOff = false and travelLimit = 0 (the defaults): the switching
    # functions of the switched-off nonlinearities are exactly +1
    z = vec([np.nan] * NZ)
    assert model.getEventIndicators(z, NZ) == fmi2OK
    assert list(z) == [1.0, 1.0, 1.0]
    # ... whatever the state and the road
    model.setContinuousStates(vec([0.3, -2.0, 0.2, 5.0]), NX)
    model.setReal([VR["y_S"]], [-0.1])
    assert model.getEventIndicators(z, NZ) == fmi2OK
    assert list(z) == [1.0, 1.0, 1.0]
    model.setContinuousStates(vec([0.0] * NX), NX)
    model.setReal([VR["y_S"]], [0.0])

    assert model.completedIntegratorStep() == (False, False)
    assert model.completedIntegratorStep(noSetFMUStatePriorToCurrentPoint=0) == (False, False)
    # ... and the instance is still in continuous-time mode
    assert model.setContinuousStates(vec([0.0, 0.0, 0.01, 0.0]), NX) == fmi2OK
    model.enterEventMode()
    model.newDiscreteStates()
    model.enterContinuousTimeMode()
    model.terminate()


def test_event_indicators_are_the_switching_functions(make_model):
    """With lift-off and bump stops on, in the initial mode (tyre on the road,
    stops free): z0 = total tyre force F_static - c_R (y_R - y_S) - d_R v_R
    (ME has no input rates), z1 = travelLimit - travel, z2 = travel +
    travelLimit, travel = y_A - y_R. No event iteration in between, so the
    mode stays the initial one even where an indicator is negative."""
    overrides = {"d_R": 40.0, "tireLiftOff": True, "travelLimit": 0.02, "c_stop": 5e5}
    p = params(d_R=40.0)
    f_static = (p["m_A"] + p["m_R"]) * p["g"]
    model = make_model()
    to_continuous_time(model, overrides)
    rng = np.random.default_rng(11)
    signs = set()
    for i in range(30):
        x = rng.uniform(-1, 1, NX) * [0.04, 0.5, 0.04, 0.5]
        y_s = rng.uniform(-0.03, 0.03)
        model.setContinuousStates(vec(x), NX)
        model.setReal([VR["y_S"]], [y_s])
        z = vec([np.nan] * NZ)
        assert model.getEventIndicators(z, NZ) == fmi2OK
        travel = x[0] - x[2]
        terms = [f_static, -p["c_R"] * (x[2] - y_s), -p["d_R"] * x[3]]
        ref = [sum(terms), 0.02 - travel, travel + 0.02]
        # a sum of three terms in another order: 4 eps sum|terms|; the travel
        # ones are two roundings of numbers <= |y_A| + |y_R| + limit
        eps = np.finfo(float).eps
        bounds = [4 * eps * sum(abs(t) for t in terms)] + [2 * eps * (abs(x[0]) + abs(x[2]) + 0.02)] * 2
        for k in range(NZ):
            assert abs(z[k] - ref[k]) <= bounds[k], (i, k, z[k], ref[k])
            signs.add((k, z[k] > 0))
    # both signs of every indicator were exercised
    assert len(signs) == 2 * NZ, signs


def raw(model, name, restype, *argtypes):
    """A function of the shared library called directly (for the functions of
    the other interface type, which fmpy's class does not offer)."""
    f = model.dll[name]  # a new function object: fmpy's own prototypes stay untouched
    f.restype = restype
    f.argtypes = argtypes
    return f


def in_event_mode(model):
    model.setupExperiment(startTime=0.0)
    model.enterInitializationMode()
    model.exitInitializationMode()


def in_continuous_time_mode(model):
    in_event_mode(model)
    model.newDiscreteStates()
    model.enterContinuousTimeMode()


ILLEGAL_ME = {
    # fmi2SetContinuousStates is only allowed in continuous-time mode
    "setContinuousStates_in_event_mode": (in_event_mode, lambda m: m.setContinuousStates(vec([0.0] * NX), NX)),
    "setContinuousStates_in_initialization_mode": (
        lambda m: (m.setupExperiment(startTime=0.0), m.enterInitializationMode()),
        lambda m: m.setContinuousStates(vec([0.0] * NX), NX),
    ),
    # fmi2CompletedIntegratorStep: continuous-time mode only
    "completedIntegratorStep_in_event_mode": (in_event_mode, lambda m: m.completedIntegratorStep()),
    # fmi2NewDiscreteStates: event mode only
    "newDiscreteStates_in_continuous_time_mode": (in_continuous_time_mode, lambda m: m.newDiscreteStates()),
    # fmi2EnterContinuousTimeMode: from event mode only
    "enterContinuousTimeMode_in_initialization_mode": (
        lambda m: (m.setupExperiment(startTime=0.0), m.enterInitializationMode()),
        lambda m: m.enterContinuousTimeMode(),
    ),
    "enterContinuousTimeMode_before_initialization": (lambda m: None, lambda m: m.enterContinuousTimeMode()),
    # a tunable parameter may change in event mode, not in continuous-time mode
    "tunable_parameter_in_continuous_time_mode": (in_continuous_time_mode, lambda m: m.setReal([VR["m_A"]], [400.0])),
    # wrong vector lengths
    "setContinuousStates_wrong_nx": (in_continuous_time_mode, lambda m: m.setContinuousStates(vec([0.0] * 3), 3)),
    "getDerivatives_wrong_nx": (in_continuous_time_mode, lambda m: m.getDerivatives(vec([0.0] * 5), 5)),
    "getEventIndicators_one_indicator": (in_continuous_time_mode, lambda m: m.getEventIndicators(vec([0.0]), 1)),
    # the Co-Simulation functions do not apply to a Model Exchange instance
    "fmi2DoStep_on_me_instance": (
        in_continuous_time_mode,
        lambda m: raw(m, "fmi2DoStep", ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int)(
            m.component, 0.0, 1e-3, 1
        ),
    ),
    "fmi2SetRealInputDerivatives_on_me_instance": (
        in_event_mode,
        lambda m: raw(
            m,
            "fmi2SetRealInputDerivatives",
            ctypes.c_int,
            ctypes.c_void_p,
            ctypes.POINTER(ctypes.c_uint),
            ctypes.c_size_t,
            ctypes.POINTER(ctypes.c_int),
            ctypes.POINTER(ctypes.c_double),
        )(m.component, (ctypes.c_uint * 1)(VR["y_S"]), 1, (ctypes.c_int * 1)(1), (ctypes.c_double * 1)(0.1)),
    ),
}


@pytest.mark.parametrize("case", list(ILLEGAL_ME))
def test_illegal_me_calls_are_refused(make_model, case):
    prepare, call = ILLEGAL_ME[case]
    model = make_model()
    prepare(model)
    try:
        status = call(model)
    except FMICallException as e:
        status = e.status
    # fmpy raises for calls through its class; the raw calls return the status
    assert status == fmi2Error, (case, status)
    # refused, not crashed: the instance still answers fmi2GetReal (allowed in the error state)
    if case != "enterContinuousTimeMode_before_initialization":
        assert model.getReal([VR["m_A"]]) == [317.5]


def test_me_functions_are_refused_on_a_cs_instance(make_slave):
    slave = make_slave()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    get_derivatives = raw(
        slave, "fmi2GetDerivatives", ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_double), ctypes.c_size_t
    )
    dx = vec([0.0] * NX)
    assert get_derivatives(slave.component, dx, NX) == fmi2Error
