"""Body.fmu: the rigid vehicle body (heave, pitch, roll) under four corner
forces, against an independent exact solution: the 6-state continuous model
written here from the equations of motion and discretized by scipy's
matrix exponential (zero-order hold), and in Model Exchange against CVode."""


import numpy as np
import pytest
import scipy.linalg
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

import fmus

BODY = fmus.fmu_file("Body")
CORNERS = ["FL", "FR", "RL", "RR"]
# The documented defaults (modelDescription.xml start values).
P = dict(m_B=1400.0, I_pitch=2500.0, I_roll=500.0, l_f=1.157, l_r=1.543, track_f=1.55, track_r=1.55)


@pytest.fixture(scope="module")
def body():
    if not BODY.is_file():
        pytest.fail(f"Body FMU not found at {BODY}; run `cargo xtask fmu`", pytrace=False)
    return str(BODY)


def continuous_model(p):
    """x = [heave, pitch, roll, rates], u = the corner forces; outputs the
    corner displacements and velocities (z_i, v_i in CORNERS order)."""
    arms = np.array([
        [1.0, p["l_f"], p["track_f"] / 2],
        [1.0, p["l_f"], -p["track_f"] / 2],
        [1.0, -p["l_r"], p["track_r"] / 2],
        [1.0, -p["l_r"], -p["track_r"] / 2],
    ])
    inertia = np.diag([p["m_B"], p["I_pitch"], p["I_roll"]])
    a = np.zeros((6, 6))
    a[:3, 3:] = np.eye(3)
    b = np.zeros((6, 4))
    b[3:, :] = np.linalg.solve(inertia, arms.T)
    return a, b, arms


def zoh_reference(p, times, forces):
    """Exact response to forces held over each interval [t_k, t_k+1)."""
    a, b, arms = continuous_model(p)
    x = np.zeros(6)
    out = [x.copy()]
    for k in range(len(times) - 1):
        h = times[k + 1] - times[k]
        aug = np.zeros((10, 10))
        aug[:6, :6], aug[:6, 6:] = a, b
        e = scipy.linalg.expm(aug * h)
        x = e[:6, :6] @ x + e[:6, 6:] @ forces[k]
        out.append(x.copy())
    return np.array(out), arms


def force_signal(times):
    """Piecewise-constant forces that excite heave, pitch and roll: a left
    front push, then a right rear pull, then all four together."""
    f = np.zeros((len(times), 4))
    f[(times >= 0.0) & (times < 0.3), 0] = 800.0
    f[(times >= 0.2) & (times < 0.6), 3] = -500.0
    f[(times >= 0.5) & (times < 0.8), :] = 250.0
    return f


def structured_input(times, forces):
    """The held forces as an fmpy input signal. Each change is written as a
    repeated time point (the old value, then the new one), which fmpy treats
    as an input event: Model Exchange restarts CVode there instead of
    integrating past the step with the old force."""
    rows = [(times[0], *forces[0])]
    for k in range(1, len(times)):
        if np.any(forces[k] != forces[k - 1]):
            rows.append((times[k], *forces[k - 1]))
        rows.append((times[k], *forces[k]))
    dtype = [("time", np.float64)] + [(f"F_{c}", np.float64) for c in CORNERS]
    return np.array(rows, dtype=dtype)


def test_validates_with_both_interfaces(body):
    assert validate_fmu(body) == []
    md = read_model_description(body)
    assert md.coSimulation is not None and md.modelExchange is not None
    assert md.numberOfContinuousStates == 6
    params = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    assert params == P


def test_co_simulation_is_the_exact_zoh_solution(body):
    h = 1e-3
    times = np.round(np.arange(0.0, 1.0 + h / 2, h), 12)
    forces = force_signal(times)
    res = simulate_fmu(body, fmi_type="CoSimulation", stop_time=1.0, output_interval=h,
                       input=structured_input(times, forces),
                       output=["heave", "pitch", "roll", "heaveRate", "pitchRate", "rollRate"]
                       + [f"{q}_{c}" for c in CORNERS for q in ("z", "v")])
    x, arms = zoh_reference(P, times, forces)
    assert len(res) == len(times)
    for i, name in enumerate(["heave", "pitch", "roll", "heaveRate", "pitchRate", "rollRate"]):
        scale = np.abs(x[:, i]).max()
        assert scale > 1e-4, f"{name} is not excited"
        err = np.abs(res[name] - x[:, i]).max()
        assert err <= 1e-12 * scale + 1e-15, f"{name}: {err:.3e} of {scale:.3e}"
    for j, c in enumerate(CORNERS):
        z, v = x[:, :3] @ arms[j], x[:, 3:] @ arms[j]
        assert np.abs(res[f"z_{c}"] - z).max() <= 1e-12 * np.abs(z).max()
        assert np.abs(res[f"v_{c}"] - v).max() <= 1e-12 * np.abs(v).max()


def test_accelerations_are_the_equations_of_motion(body):
    from fmpy.fmi2 import FMU2Slave
    from fmpy import extract

    md = read_model_description(body)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(body), modelIdentifier="Body", instanceName="acc")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    f = np.array([300.0, -120.0, 75.0, 410.0])
    s.setReal([vr[f"F_{c}"] for c in CORNERS], list(f))
    acc = s.getReal([vr["heaveAcc"], vr["pitchAcc"], vr["rollAcc"]])
    _, b, _ = continuous_model(P)
    np.testing.assert_allclose(acc, b[3:] @ f, rtol=1e-14)
    s.terminate()
    s.freeInstance()


def test_model_exchange_matches_co_simulation(body):
    h = 1e-3
    times = np.round(np.arange(0.0, 1.0 + h / 2, h), 12)
    forces = force_signal(times)
    outputs = ["heave", "pitch", "roll"]
    cs = simulate_fmu(body, fmi_type="CoSimulation", stop_time=1.0, output_interval=h,
                      input=structured_input(times, forces), output=outputs)
    me = simulate_fmu(body, fmi_type="ModelExchange", stop_time=1.0, output_interval=h,
                      relative_tolerance=1e-8, input=structured_input(times, forces), output=outputs)
    for name in outputs:
        scale = np.abs(cs[name]).max()
        err = np.abs(np.interp(cs["time"], me["time"], me[name]) - cs[name]).max()
        assert err <= 1e-6 * scale, f"{name}: {err:.3e} of {scale:.3e}"
