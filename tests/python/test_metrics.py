"""Ride-quality metrics: rmsBodyAcceleration, a_w (ISO 2631-1 Wk), rmsSuspensionTravel,
rmsDynamicTireLoad.

Definitions (modelDescription.xml, physics/src/metrics.rs): the signals are
sampled at the communication points since initialization; the RMS values use
the trapezoidal rule over those samples, sqrt(1/T sum h/2 (s_k^2 + s_k+1^2));
a_w is the same RMS of a_A filtered by Wk, the filter driven by a_A linearly
interpolated between the samples (first-order hold) and stepped exactly.

Everything here is recomputed in Python from the recorded outputs: the
trapezoidal sums with numpy, and Wk built from the ISO 2631-1 formulas,
checked against the standard's table, and simulated with scipy.signal.lsim
(linear interpolation of the input: the same first-order hold) or with an
exact FOH discretization for variable steps.
"""

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.signal
from fmpy import simulate_fmu

from quartercar_reference import METRIC_VRS, METRICS, VR, params, state_space, static_tire_load

F_STATIC = static_tire_load(params())
SIGNALS = ["a_A", "suspensionTravel", "tireForce"]

# --------------------------------------------------------------------------
# Wk from ISO 2631-1:1997, Annex A (frequencies in Hz, s the Laplace variable):
#   band limiting    H_h = s^2 / (s^2 + sqrt2 w1 s + w1^2),        f1 = 0.4
#                    H_l = w2^2 / (s^2 + sqrt2 w2 s + w2^2),       f2 = 100
#   a-v transition   H_t = (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2),  f3 = f4 = 12.5, Q4 = 0.63
#   upward step      H_s = (1 + s/(Q5 w5) + s^2/w5^2) / (1 + s/(Q6 w6) + s^2/w6^2) (w5/w6)^2,
#                    f5 = 2.37, Q5 = 0.91, f6 = 3.35, Q6 = 0.91
# (the factor (w5/w6)^2 makes H_s -> 1 at high frequency).


def _w(f):
    return 2.0 * math.pi * f


W1, W2, W3, W4, W5, W6 = _w(0.4), _w(100.0), _w(12.5), _w(12.5), _w(2.37), _w(3.35)
Q4, Q5, Q6 = 0.63, 0.91, 0.91
# each section as (numerator, denominator) polynomials in s, highest power first
WK_SECTIONS = [
    ([1.0, 0.0, 0.0], [1.0, math.sqrt(2) * W1, W1**2]),
    ([W2**2], [1.0, math.sqrt(2) * W2, W2**2]),
    ([1.0 / W3, 1.0], [1.0 / W4**2, 1.0 / (Q4 * W4), 1.0]),
    (list(np.array([1.0 / W5**2, 1.0 / (Q5 * W5), 1.0]) * (W5 / W6) ** 2), [1.0 / W6**2, 1.0 / (Q6 * W6), 1.0]),
]

# ISO 2631-1:1997 Table 3 (Wk, as factors; rounded to 3 digits)
WK_TABLE = [(0.5, 0.418), (1.0, 0.482), (2.0, 0.531), (4.0, 0.967), (8.0, 1.036), (16.0, 0.768), (31.5, 0.405)]


def wk_gain(f):
    """|Wk(j 2 pi f)| as the product of the four sections."""
    s = 1j * _w(f)
    g = 1.0 + 0j
    for b, a in WK_SECTIONS:
        g *= np.polyval(b, s) / np.polyval(a, s)
    return abs(g)


def wk_state_space():
    """The cascade as one (A, B, C, D): each section by scipy's tf2ss, in series."""
    A, B, C, D = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
    for b, a in WK_SECTIONS:
        a2, b2, c2, d2 = scipy.signal.tf2ss(b, a)
        n1, n2 = A.shape[0], a2.shape[0]
        An = np.zeros((n1 + n2, n1 + n2))
        An[:n1, :n1] = A
        An[n1:, :n1] = b2 @ C
        An[n1:, n1:] = a2
        A, B, C, D = An, np.vstack([B, b2 @ D]), np.hstack([d2 @ C, c2]), d2 @ D
    return A, B, C, D


def test_wk_matches_the_iso_2631_table():
    # the table gives three digits: 0.5 % covers its rounding (measured <= 0.1 %)
    for f, tabulated in WK_TABLE:
        assert abs(wk_gain(f) / tabulated - 1.0) <= 5e-3, (f, wk_gain(f), tabulated)
    # the state-space cascade is the same filter
    A, B, C, D = wk_state_space()
    assert A.shape == (8, 8) and D[0, 0] == 0.0
    for f in [0.1, 0.5, 1.0, 4.0, 16.0, 100.0, 400.0]:
        g = abs((C @ np.linalg.solve(1j * _w(f) * np.eye(8) - A, B) + D)[0, 0])
        assert g == pytest.approx(wk_gain(f), rel=1e-12), f
    # band limits: a high-pass (0 at DC) and a low-pass (-> 0 far above 100 Hz)
    assert wk_gain(0.01) < 1e-3 and wk_gain(2000.0) < 1e-3


def trapezoidal_rms(t, x):
    """Running sqrt(1/T integral x^2) by the trapezoidal rule over the samples (0 at t0)."""
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(t) * (x[1:] ** 2 + x[:-1] ** 2))])
    out = np.zeros_like(integral)
    out[1:] = np.sqrt(integral[1:] / (t[1:] - t[0]))
    return out


def wk_filtered(t, a):
    """Wk applied to a linearly interpolated between the samples, from rest."""
    _, y, _ = scipy.signal.lsim(wk_state_space(), a, t, interp=True)
    return y


# --------------------------------------------------------------------------
# CS runs

SCENARIOS = {
    # a random road, class C, 20 m/s: broadband body and wheel motion
    "iso8608_class_C": ({"roadType": 7, "roadClass": 3, "v": 20.0}, 20.0),
    # the 0.1 m bump with lift-off and bump stops: piecewise dynamics
    "bump_lift_off_stops": (
        {"roadType": 3, "roadHeight": 0.1, "roadLength": 0.5, "v": 15.0, "roadStart": 0.05,
         "tireLiftOff": True, "travelLimit": 0.02, "c_stop": 5e5},
        3.0,
    ),
}


@pytest.fixture(scope="module", params=list(SCENARIOS))
def scenario_run(request, fmu_path):
    start_values, stop_time = SCENARIOS[request.param]
    res = simulate_fmu(
        fmu_path,
        fmi_type="CoSimulation",
        start_values=start_values,
        output_interval=1e-3,
        stop_time=stop_time,
        output=SIGNALS + METRICS,
    )
    return request.param, res


def test_rms_metrics_are_trapezoidal_rms_of_the_samples(scenario_run):
    name, res = scenario_run
    t = res["time"]
    # at initialization no time has passed: all metrics are 0 (and they stay
    # exactly 0 while the road is flat, e.g. before the bump)
    for m in METRICS:
        assert res[m][0] == 0.0, (m, res[m][0])
    expected = {
        "rmsBodyAcceleration": trapezoidal_rms(t, res["a_A"]),
        "rmsSuspensionTravel": trapezoidal_rms(t, res["suspensionTravel"]),
        "rmsDynamicTireLoad": trapezoidal_rms(t, res["tireForce"] / F_STATIC),
    }
    for m, ref in expected.items():
        # The same sums in the same order, the FMU accumulating elapsed time as
        # a sum of h (vs t_k - t_0 here) and dividing by F_static after the
        # square root: a few roundings over <= 2e4 terms, measured <= 4e-15.
        # 1e-9 relative at every communication point.
        np.testing.assert_allclose(res[m][1:], ref[1:], rtol=1e-9, atol=0, err_msg=f"{name}: {m}")
        assert ref[-1] > 0.0


def test_a_w_is_the_wk_weighted_rms(scenario_run):
    name, res = scenario_run
    t = res["time"]
    a_w = trapezoidal_rms(t, wk_filtered(t, res["a_A"]))
    # Two exact first-order-hold simulations of the same 8th-order filter in
    # different realizations (the FMU's cascade, scipy's tf2ss sections and
    # expm): round-off only, measured <= 2e-13 relative. 1e-9 relative at
    # every communication point (the 1e-6 asked for, with three more digits:
    # still 5000 x the measured difference).
    np.testing.assert_allclose(res["a_w"][1:], a_w[1:], rtol=1e-9, atol=0, err_msg=name)
    # weighting matters: a_w differs from the unweighted RMS
    assert abs(res["a_w"][-1] / res["rmsBodyAcceleration"][-1] - 1.0) > 0.05


# --------------------------------------------------------------------------
# Variable communication steps, reset, FMU state


def start(slave, **values):
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.setInteger([VR["roadType"], VR["roadClass"]], [7, 3])
    for name, value in values.items():
        slave.setReal([VR[name]], [value])
    slave.exitInitializationMode()


def steps(slave, t, sizes):
    """doStep over `sizes` from t; returns times and records [a_A, tireForce, travel, metrics...]."""
    times, records = [t], [slave.getReal([VR["a_A"], VR["tireForce"], VR["suspensionTravel"]] + METRIC_VRS)]
    for h in sizes:
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        times.append(t)
        records.append(slave.getReal([VR["a_A"], VR["tireForce"], VR["suspensionTravel"]] + METRIC_VRS))
    return np.array(times), np.array(records)


def wk_filtered_foh(t, a):
    """Wk with a first-order hold on each (possibly different) interval: x+ =
    Phi x + G0 a_k + G1 (a_k+1 - a_k)/h from one expm of [[A, B, 0], [0, 0, 1], [0, 0, 0]] h."""
    A, B, C, D = wk_state_space()
    n = A.shape[0]
    x = np.zeros(n)
    y = [0.0]
    for k in range(len(t) - 1):
        h = t[k + 1] - t[k]
        M = np.zeros((n + 2, n + 2))
        M[:n, :n] = A
        M[:n, n] = B[:, 0]
        M[n, n + 1] = 1.0
        E = scipy.linalg.expm(M * h)
        x = E[:n, :n] @ x + E[:n, n] * a[k] + E[:n, n + 1] * (a[k + 1] - a[k]) / h
        y.append((C @ x)[0] + D[0, 0] * a[k + 1])
    return np.array(y)


def test_metrics_with_variable_communication_steps(make_slave):
    slave = make_slave()
    start(slave)
    pattern = [1e-3, 2.5e-3, 0.7e-3, 4e-3]
    t, rec = steps(slave, 0.0, pattern * 250)
    a_A, tire, travel = rec[:, 0], rec[:, 1], rec[:, 2]
    got = dict(zip(METRICS, rec[:, 3:].T))
    # as above: same sums, same order; 1e-9
    np.testing.assert_allclose(got["rmsBodyAcceleration"][1:], trapezoidal_rms(t, a_A)[1:], rtol=1e-9)
    np.testing.assert_allclose(got["rmsSuspensionTravel"][1:], trapezoidal_rms(t, travel)[1:], rtol=1e-9)
    np.testing.assert_allclose(got["rmsDynamicTireLoad"][1:], trapezoidal_rms(t, tire / F_STATIC)[1:], rtol=1e-9)
    # the filter re-discretized for each step size: exact FOH on both sides, 1e-9
    np.testing.assert_allclose(got["a_w"][1:], trapezoidal_rms(t, wk_filtered_foh(t, a_A))[1:], rtol=1e-9)


def test_metrics_reset_and_survive_state_restore(make_slave):
    a, b = make_slave("a"), make_slave("b")
    start(a)
    t1, first = steps(a, 0.0, [1e-3] * 400)
    assert np.all(first[-1, 3:] > 0.0)
    # fmi2Reset: the metrics start again from 0 at the new initialization
    a.reset()
    start(a)
    assert a.getReal(METRIC_VRS) == [0.0, 0.0, 0.0, 0.0]
    _, again = steps(a, 0.0, [1e-3] * 400)
    assert [[v.hex() for v in r] for r in again] == [[v.hex() for v in r] for r in first]

    # FMU state at t = 0.4 s: the continuation after a restore is bit-identical,
    # metrics included (they carry integrals and the Wk filter state)
    state = a.getFMUstate()
    _, cont = steps(a, 0.4, [1e-3] * 200)
    a.setFMUstate(state)
    _, cont2 = steps(a, 0.4, [1e-3] * 200)
    assert [[v.hex() for v in r] for r in cont2] == [[v.hex() for v in r] for r in cont]
    # ... and in another instance, through the serialized bytes
    start(b, v=5.0)
    b.setFMUstate(b.deSerializeFMUstate(a.serializeFMUstate(state)))
    _, cont3 = steps(b, 0.4, [1e-3] * 200)
    assert [[v.hex() for v in r] for r in cont3] == [[v.hex() for v in r] for r in cont]
    a.freeFMUstate(state)


# --------------------------------------------------------------------------
# A sine road: a_w / rmsBodyAcceleration -> |Wk(f)|

H_SINE = 1e-3  # communication step [s]


def a_A_gain(f):
    """|a_A / y_road| of the default car at f (tyre on the road, d_R = 0)."""
    A, B, C, D = state_space(params())
    s = 1j * _w(f)
    return abs((C[4] @ np.linalg.solve(s * np.eye(4) - A, B[:, 0])) + D[4, 0])


@pytest.mark.parametrize("f", [1.0, 4.0, 8.0, 16.0])
def test_sine_road_a_w_over_rms_is_wk(fmu_path, f):
    height = 0.01
    res = simulate_fmu(
        fmu_path,
        fmi_type="CoSimulation",
        start_values={"roadType": 6, "roadHeight": height, "roadFrequency": f},
        output_interval=H_SINE,
        stop_time=60.0,
        output=METRICS,
    )
    t = res["time"]
    # The running values give the integrals: rms(T)^2 T = integral over [0, T].
    # Over the window [30 s, 60 s] the car and the filter are in steady state
    # (slowest decay: the 0.4 Hz high-pass, e^{-1.78 x 30} ~ 1e-23).
    k1, k2 = 30000, 60000
    assert t[k1] == pytest.approx(30.0) and t[k2] == pytest.approx(60.0)

    def window_ms(m):
        return (res[m][k2] ** 2 * t[k2] - res[m][k1] ** 2 * t[k1]) / (t[k2] - t[k1])

    # There a_A is a pure sine sampled at an integer number of samples per
    # period (or half-period), over whole periods, so its trapezoidal mean
    # square is exactly amplitude^2 / 2.
    amplitude = height * a_A_gain(f)
    # the car's steady-state body acceleration, from G(jw); round-off ~1e-12
    assert math.sqrt(window_ms("rmsBodyAcceleration")) == pytest.approx(amplitude / math.sqrt(2), rel=1e-9)
    # The filter sees the samples linearly interpolated: the interpolant's
    # fundamental is the sine times sinc^2(f h) (the triangle kernel's
    # transform; 1 - 5e-5 at 4 Hz, 1 - 8e-4 at 16 Hz), so in steady state
    # a_w / rms = |Wk(f)| sinc^2(f h), up to the interpolation's images near
    # 1 kHz aliased back by the sampling, < 1e-8 relative through Wk's low-pass
    # (measured <= 2e-9). 1e-8 relative.
    ratio = math.sqrt(window_ms("a_w") / window_ms("rmsBodyAcceleration"))
    expected = wk_gain(f) * np.sinc(f * H_SINE) ** 2
    assert ratio == pytest.approx(expected, rel=1e-8), (ratio, expected, wk_gain(f))
    # Over the whole run the start-up transients (car and filter, decay rates
    # >= 1.8 /s, i.e. the first ~2 s of 60) still weigh in: measured <= 1.2e-3
    # at 1 Hz. 1 % of |Wk(f)|.
    long_run = res["a_w"][-1] / res["rmsBodyAcceleration"][-1]
    assert long_run == pytest.approx(wk_gain(f), rel=1e-2), (long_run, wk_gain(f))


def test_model_exchange_accumulates_metrics_at_integrator_steps(fmu_path):
    """completedIntegratorStepNotNeeded = false: in Model Exchange the metrics
    take a sample at each fmi2CompletedIntegratorStep - with fmpy, at every
    output point (CVode returns there, 1e-3 s), the same points as CS."""
    start_values = {"roadType": 6, "roadHeight": 0.01, "roadFrequency": 4.0}
    kwargs = dict(start_values=start_values, output_interval=1e-3, stop_time=10.0, output=METRICS)
    cs = simulate_fmu(fmu_path, fmi_type="CoSimulation", **kwargs)
    me = simulate_fmu(fmu_path, fmi_type="ModelExchange", relative_tolerance=1e-10, **kwargs)
    assert len(me["time"]) == len(cs["time"])
    for m in METRICS:
        # CVode at rtol 1e-10 on the samples: measured <= 1.1e-9 relative at
        # the end. 1e-7 of the final value, at every point.
        np.testing.assert_allclose(me[m], cs[m], rtol=0, atol=1e-7 * cs[m][-1], err_msg=m)
        assert me[m][0] == 0.0 and me[m][-1] > 0.0
