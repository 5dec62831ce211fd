"""Skyhook.fmu: the controller FMU built from the same FMI layer, alone and in
a closed loop with QuarterCar.fmu (co-simulation against the monolithic,
exactly discretized closed-loop system)."""


import numpy as np
import pytest
import scipy.linalg
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

import fmus
import quartercar_reference as ref

SKYHOOK = fmus.fmu_file("Skyhook")
VR = {"c_sky": 1, "F_max": 2, "v_A": 10, "v_R": 11, "F_A": 20}


@pytest.fixture(scope="module")
def skyhook():
    if not SKYHOOK.is_file():
        pytest.fail(f"Skyhook FMU not found at {SKYHOOK}; run `cargo xtask fmu`", pytrace=False)
    return str(SKYHOOK)


def slave(path, name):
    md = read_model_description(path)
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName=name)
    s.instantiate()
    return s


def test_validates_and_has_only_co_simulation(skyhook):
    assert validate_fmu(skyhook) == []
    md = read_model_description(skyhook)
    assert md.coSimulation is not None and md.modelExchange is None
    assert [v.name for v in md.modelVariables] == ["c_sky", "F_max", "v_A", "v_R", "F_A"]


def test_law_clipping_and_directional_derivative(skyhook):
    s = slave(skyhook, "law")
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    for v in [-0.4, 0.0, 0.25]:
        s.setReal([VR["v_A"], VR["v_R"]], [v, 3.0])
        assert s.getReal([VR["F_A"]])[0] == pytest.approx(-2000.0 * v, abs=0.0)
        assert s.getDirectionalDerivative([VR["F_A"]], [VR["v_A"]], [1.0])[0] == -2000.0
        assert s.getDirectionalDerivative([VR["F_A"]], [VR["v_R"]], [1.0])[0] == 0.0
    s.setReal([VR["F_max"]], [300.0])
    s.setReal([VR["v_A"]], [0.25])
    assert s.getReal([VR["F_A"]])[0] == -300.0
    assert s.getDirectionalDerivative([VR["F_A"]], [VR["v_A"]], [1.0])[0] == 0.0
    with pytest.raises(FMICallException):
        s.setReal([VR["c_sky"]], [-1.0])
    s.freeInstance()


def closed_loop(car, sky, h, t_end, step):
    """Gauss-Seidel coupling: car steps with F_A from the controller's last output."""
    car.setupExperiment(startTime=0.0)
    sky.setupExperiment(startTime=0.0)
    for s in (car, sky):
        s.enterInitializationMode()
        s.exitInitializationMode()
    car.setReal([ref.VR["y_S"]], [step])
    t, out = 0.0, []
    n = int(round(t_end / h))
    for k in range(n):
        v_a, v_r = car.getReal([ref.VR["v_A"], ref.VR["v_R"]])
        sky.setReal([VR["v_A"], VR["v_R"]], [v_a, v_r])
        f = sky.getReal([VR["F_A"]])[0]
        car.setReal([ref.VR["F_A"]], [f])
        car.doStep(t, h)
        sky.doStep(t, h)
        t = (k + 1) * h
        out.append(car.getReal([ref.VR["y_A"]])[0])
    return np.array(out)


def monolithic(h, t_end, step, c_sky=2000.0):
    """The same loop closed inside one exact model: F_A = -c_sky v_A."""
    A, B, C, D = ref.state_space(ref.params())
    A_cl = A - c_sky * np.outer(B[:, 1], [0.0, 1.0, 0.0, 0.0])
    b = B[:, 0] * step
    n = int(round(t_end / h))
    M = np.zeros((5, 5))
    M[:4, :4] = A_cl * h
    M[:4, 4] = b * h
    E = scipy.linalg.expm(M)
    x, out = np.zeros(4), []
    for _ in range(n):
        x = E[:4, :4] @ x + E[:4, 4]
        out.append(x[0])
    return np.array(out)


def test_closed_loop_converges_to_the_monolithic_solution(fmu_path, skyhook):
    # The coupling delays F_A by one step, an O(h) error: halving h about
    # halves it (first order), and the error vanishes as h -> 0.
    errors = []
    for h in [4e-3, 2e-3, 1e-3, 5e-4]:
        car, sky = slave(fmu_path, "car"), slave(skyhook, "sky")
        y = closed_loop(car, sky, h, 1.0, 0.05)
        car.freeInstance()
        sky.freeInstance()
        errors.append(np.max(np.abs(y - monolithic(h, 1.0, 0.05))))
    orders = [np.log2(errors[i] / errors[i + 1]) for i in range(len(errors) - 1)]
    assert all(0.8 < p < 1.3 for p in orders), (errors, orders)
    assert errors[-1] < 1e-3 * 0.05 * 2, errors
    # The skyhook damps the body: its overshoot is smaller than the passive car's.
    passive = ref.simulate(ref.params(), np.arange(0, 1001) * 1e-3, np.tile([0.05, 0.0], (1000, 1)))[:, 0]
    active = monolithic(1e-3, 1.0, 0.05)
    assert active.max() < passive.max()
