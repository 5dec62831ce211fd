"""Co-Simulation with input derivatives (canInterpolateInputs, first-order
hold) and output derivatives (maxOutputDerivativeOrder = 2), through
fmpy's FMU2Slave driven by hand.

Why not fmpy.simulate_fmu(..., set_input_derivatives=True): in fmpy 0.3.32
it cannot drive this FMU.
  * fmpy/simulation.py line 291, Input.__init__, allocates the derivative
    buffer with a fixed length, `derivatives=(value_type * 9)()`, whatever the
    number of continuous inputs; Input.apply (lines 336-338) then does
    `derivatives[:] = d` with one slope per input, and ctypes refuses a slice
    assignment of a different length (ValueError "Can only assign sequence of
    same size") for this FMU's 1 or 2 Real inputs - before
    fmi2SetRealInputDerivatives is even called.
  * Input.interpolate (lines 401-403) returns slope 0 when `time` is the
    first table point (np.searchsorted gives i0 = 0: "hold first value",
    np.zeros_like), so even with the buffer fixed the first step from t = 0
    would get slope 0 - a zero-order-hold first step.
"""

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from fmu_driver import initialize
from quartercar_reference import (
    INPUT_VRS,
    OUTPUT_VRS,
    OUTPUTS,
    SEED,
    STATES,
    VR,
    assert_outputs_close,
    foh,
    params,
    rate_matrices,
    seed_ramp,
    simulate,
    simulate_ramp,
    state_space,
)

H = 0.1  # communication step [s]
N = 20  # steps: 2 s
K_RAMP = 0.1  # road ramp rate [m/s]


def ramp_run(slave, slopes, h=H, n=N, with_derivatives=True, on_point=None):
    """Inputs u(t) = slopes * t. Before each doStep(t_n, h): setReal(u(t_n)) and
    (FOH) fmi2SetRealInputDerivatives(slopes). Returns t, outputs (n+1, 9).
    on_point(k, t) is called at every communication point."""
    slopes = np.asarray(slopes, dtype=float)
    t = 0.0
    times, Y = [t], [slave.getReal(OUTPUT_VRS)]
    for k in range(n):
        # t_k computed as k*h (not accumulated): the input is exactly slopes*t_k
        t_k = k * h
        slave.setReal(INPUT_VRS, list(slopes * t_k))
        if with_derivatives:
            slave.setRealInputDerivatives(INPUT_VRS, [1, 1], list(slopes))
        if on_point is not None:
            on_point(k, t_k)
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        times.append(t)
        Y.append(slave.getReal(OUTPUT_VRS))
    return np.array(times), np.array(Y)


def test_seed_ramp_with_input_derivatives_matches_closed_form(make_slave):
    slave = make_slave()
    initialize(slave, SEED)
    t, Y = ramp_run(slave, [K_RAMP, 0.0])
    y, v = seed_ramp(t, K_RAMP)
    # Exact FOH stepping: only round-off of the exponential over 20 steps
    # (~1e-16 relative per step) separates the FMU from the closed form; the
    # response reaches 0.18 m, so 1e-10 m is ~5e-10 relative, five orders of
    # magnitude above round-off and far below any approximation error (the ZOH
    # answer below is 4e-3 m off).
    np.testing.assert_allclose(Y[:, OUTPUTS.index("y_R")], y, rtol=0, atol=1e-10)
    # v_R ~ 0.1 m/s: same argument
    np.testing.assert_allclose(Y[:, OUTPUTS.index("v_R")], v, rtol=0, atol=1e-10)
    # the FMU's own input followed the ramp over each step: u(t_N) = k t_N
    assert slave.getReal([VR["y_S"]])[0] == pytest.approx(K_RAMP * t[-1], rel=1e-15)
    # not a trivial comparison: the wheel moves and is past the transient
    assert y[-1] > 0.15


def test_input_derivative_set_once_is_followed_by_the_fmu(make_slave):
    # After fmi2DoStep the FMU's input is the end value of the ramp (the
    # slope stays in force until set again), so setting the slope once at
    # t = 0 and never touching y_S again gives the same ramp response.
    slave = make_slave()
    initialize(slave, SEED)
    slave.setRealInputDerivatives([VR["y_S"]], [1], [K_RAMP])
    t = 0.0
    Y = []
    for _ in range(N):
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=H)
        t += H
        Y.append(slave.getReal([VR["y_R"]])[0])
    y, _ = seed_ramp(np.arange(1, N + 1) * H, K_RAMP)
    # as above
    np.testing.assert_allclose(Y, y, rtol=0, atol=1e-10)


def test_seed_ramp_without_input_derivatives_is_zero_order_hold(make_slave):
    slave = make_slave()
    initialize(slave, SEED)
    t, Y = ramp_run(slave, [K_RAMP, 0.0], with_derivatives=False)
    # zero-order hold: y_S = k t_n held over [t_n, t_n + h]
    u = np.column_stack([K_RAMP * np.arange(N + 1) * H, np.zeros(N + 1)])
    Y_ref = simulate(params(**SEED), t, u)
    # both sides exact ZOH; only round-off differs: same 1e-10 m as the ramp
    np.testing.assert_allclose(Y[:, OUTPUTS.index("y_R")], Y_ref[:, OUTPUTS.index("y_R")], rtol=0, atol=1e-10)
    # every output (the reference's outputs use the input held over the last step)
    assert_outputs_close(Y, Y_ref, rtol=1e-9, atol=1e-12, label="ZOH ramp")
    # and it is not the ramp answer: it lags by about h/2 (K*h/2 = 4.5e-3 m)
    y_ramp, _ = seed_ramp(t, K_RAMP)
    assert np.max(np.abs(Y[:, OUTPUTS.index("y_R")] - y_ramp)) > 1e-3


# The default car with tyre damping: the road rate acts on the wheel through
# d_R*der(y_S) (+d_R*k/m_R in the wheel equation), plus a force ramp.
P_DAMPED = {"d_R": 200.0}
SLOPES_DAMPED = [K_RAMP, 2000.0]  # y_S rate [m/s], F_A rate [N/s]


def test_default_car_ramp_with_tyre_damping_matches_exact_foh(make_slave):
    slave = make_slave()
    initialize(slave, P_DAMPED)
    t, Y = ramp_run(slave, SLOPES_DAMPED)
    p = params(**P_DAMPED)
    values = np.outer(np.arange(N + 1) * H, SLOPES_DAMPED)
    slopes = np.tile(SLOPES_DAMPED, (N + 1, 1))
    _, Y_ref = simulate_ramp(p, t, values, slopes)
    # exact FOH on both sides (different formulations of the same
    # exponential): round-off only, 1e-9 of each output's largest magnitude.
    # Row 0 was read before the first slope was set (the reference's row 0
    # has it), so the comparison starts after the first step.
    assert_outputs_close(Y[1:], Y_ref[1:], rtol=1e-9, atol=1e-12, label="FOH, d_R = 200")
    # row 0: at rest, no input, no slope yet: all outputs exactly 0
    assert np.all(Y[0] == 0.0), Y[0]
    # the d_R*der(y_S) term matters: the exact FOH answer without it (E = 0)
    # is off - the tyre damper pushes the wheel with an extra d_R*k = 20 N,
    # a quasi-static offset of d_R*k/c_R = 1.04e-4 m of y_R (max 1.1e-4 m
    # measured), against the 1e-9 relative agreement above
    A, B, C, D = state_space(p)
    E, F = rate_matrices(p)
    assert E[3, 0] == 200.0 / p["m_R"]
    Phi, G0, G1 = foh(A, B, np.zeros_like(E), H)
    x = np.zeros(4)
    y_noE = [0.0]
    for k in range(N):
        x = Phi @ x + G0 @ values[k] + G1 @ slopes[k]
        y_noE.append(x[2])
    j = OUTPUTS.index("y_R")
    assert np.max(np.abs(Y[:, j] - np.array(y_noE))) > 0.5 * p["d_R"] * K_RAMP / p["c_R"]
    # and the ZOH answer (slopes ignored) is off by centimetres (1.06e-2 m measured)
    Y_zoh = simulate(p, t, values)
    assert np.max(np.abs(Y[:, j] - Y_zoh[:, j])) > 1e-3


def test_tyre_damper_rate_term_in_the_wheel_equation(make_slave):
    """The slope of y_S enters the wheel equation as +d_R*k/m_R: with the
    FMU at rest and a pure road rate (y_S = 0 now), the wheel acceleration is
    exactly that (the first-order output derivatives of v_R as well)."""
    p = params(**P_DAMPED)
    slave = make_slave()
    initialize(slave, P_DAMPED)
    slave.setRealInputDerivatives([VR["y_S"]], [1], [K_RAMP])
    expected = p["d_R"] * K_RAMP / p["m_R"]
    a_R = slave.getReal([VR["a_R"]])[0]
    assert a_R == pytest.approx(expected, rel=1e-15)
    assert slave.getRealOutputDerivatives([VR["v_R"]], [1])[0] == pytest.approx(expected, rel=1e-15)
    # tireForce includes +d_R*der(y_S)
    assert slave.getReal([VR["tireForce"]])[0] == pytest.approx(p["d_R"] * K_RAMP, rel=1e-15)


# --------------------------------------------------------------------------
# fmi2GetRealOutputDerivatives


def output_rates(p, x, u, du):
    """With inputs linear in time (udot constant, uddot = 0):
    xdot = A x + B u + E udot,  dy/dt = C xdot + D udot,
    d2y/dt2 = C xddot = C (A xdot + B udot),
    d3y/dt3 = C (A^2 xdot + A B udot) (for the finite-difference error bound).
    Also returns the absolute-value sums of the terms (rounding scale)."""
    A, B, C, D = state_space(p)
    E, F = rate_matrices(p)
    aA, aB, aC, aD, aE = map(np.abs, (A, B, C, D, E))
    ax, au, adu = map(np.abs, (x, u, du))
    xd = A @ x + B @ u + E @ du
    xd_abs = aA @ ax + aB @ au + aE @ adu
    y1 = C @ xd + D @ du
    y1_abs = aC @ xd_abs + aD @ adu
    xdd = A @ xd + B @ du
    xdd_abs = aA @ xd_abs + aB @ adu
    y2 = C @ xdd
    y2_abs = aC @ xdd_abs
    y3 = C @ (A @ xdd)
    return y1, y2, y3, y1_abs, y2_abs


def test_output_derivatives_equal_the_reference(make_slave):
    p = params(**P_DAMPED)
    slave = make_slave()
    initialize(slave, P_DAMPED)
    slopes = np.array(SLOPES_DAMPED)
    checked = []

    def check(k, t_k):
        if k % 4:
            return
        # the FMU's own state: y_A, v_A, y_R, v_R are outputs (C rows = identity)
        x = np.array(slave.getReal([VR[n] for n in STATES]))
        u = np.array(slave.getReal(INPUT_VRS))
        d1 = np.array(slave.getRealOutputDerivatives(OUTPUT_VRS, [1] * 9))
        d2 = np.array(slave.getRealOutputDerivatives(OUTPUT_VRS, [2] * 9))
        y1, y2, _, y1_abs, y2_abs = output_rates(p, x, u, slopes)
        # same linear forms evaluated in another order: at most a few
        # roundings per level on two/three nested sums, each bounded by eps
        # times the sum of absolute values of the terms; 1e-13 x that sum
        # covers it (eps = 2.2e-16) with margin and is still a tight check.
        assert np.all(np.abs(d1 - y1) <= 1e-13 * y1_abs + 1e-300), (t_k, d1, y1)
        assert np.all(np.abs(d2 - y2) <= 1e-13 * y2_abs + 1e-300), (t_k, d2, y2)
        # v_A, v_R are the first derivatives of y_A, y_R: exact identities
        assert d1[OUTPUTS.index("y_R")] == x[3] and d1[OUTPUTS.index("y_A")] == x[1]
        checked.append(k)

    ramp_run(slave, slopes, on_point=check)
    assert checked == [0, 4, 8, 12, 16]
    # after the last step too (the state of the instance is StepComplete)
    d1 = slave.getRealOutputDerivatives(OUTPUT_VRS, [1] * 9)
    assert all(math.isfinite(v) for v in d1)


def test_first_output_derivative_agrees_with_finite_differences(make_slave):
    """Sanity check: order 1 against central differences of a fine run."""
    p = params(**P_DAMPED)
    h = 1e-4
    n = 5000  # 0.5 s
    slopes = np.array(SLOPES_DAMPED)
    slave = make_slave()
    initialize(slave, P_DAMPED)
    # slopes set once: the FMU follows the ramps itself (see above), so every
    # communication point is on one exact trajectory
    slave.setRealInputDerivatives(INPUT_VRS, [1, 1], list(slopes))
    probes = {1000, 2500, 4000}
    Y = []
    derivs = {}
    x_at = {}
    t = 0.0
    for k in range(n + 1):
        Y.append(slave.getReal(OUTPUT_VRS))
        if k in probes:
            derivs[k] = np.array(slave.getRealOutputDerivatives(OUTPUT_VRS, [1] * 9))
            x_at[k] = np.array(slave.getReal([VR[s] for s in STATES] + INPUT_VRS))
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
    Y = np.array(Y)
    for k in sorted(probes):
        fd = (Y[k + 1] - Y[k - 1]) / (2 * h)
        x, u = x_at[k][:4], x_at[k][4:]
        _, _, y3, _, _ = output_rates(p, x, u, slopes)
        # central difference error h^2/6 |y'''| (x2 for the variation of y'''
        # over +-h), plus round-off of the difference: 2 eps |y| / (2h)
        tol = 2 * h**2 / 6 * np.abs(y3) + 4 * np.finfo(float).eps * np.max(np.abs(Y), axis=0) / h
        assert np.all(np.abs(derivs[k] - fd) <= tol), (k, derivs[k], fd, tol)
        # the check is not vacuous: tolerances are small against the derivatives
        j = OUTPUTS.index("a_R")
        assert tol[j] < 1e-3 * max(abs(derivs[k][j]), 1.0)


@pytest.mark.parametrize(
    "call",
    [
        # only orders 1 and 2 of output derivatives are provided (maxOutputDerivativeOrder = 2)
        lambda s: s.getRealOutputDerivatives([VR["y_R"]], [3]),
        lambda s: s.getRealOutputDerivatives([VR["y_R"]], [0]),
        # y_S is an input, not an output
        lambda s: s.getRealOutputDerivatives([VR["y_S"]], [1]),
        # input derivatives: first-order hold only
        lambda s: s.setRealInputDerivatives([VR["y_S"]], [2], [0.1]),
        # y_R is an output, not an input
        lambda s: s.setRealInputDerivatives([VR["y_R"]], [1], [0.1]),
        # a parameter is not a continuous input
        lambda s: s.setRealInputDerivatives([VR["d_R"]], [1], [0.1]),
        # non-finite slope
        lambda s: s.setRealInputDerivatives([VR["F_A"]], [1], [float("inf")]),
    ],
    ids=[
        "output_order_3",
        "output_order_0",
        "output_derivative_of_input",
        "input_order_2",
        "input_derivative_of_output",
        "input_derivative_of_parameter",
        "input_derivative_inf",
    ],
)
def test_invalid_derivative_calls_are_refused(make_slave, call):
    slave = make_slave()
    initialize(slave, P_DAMPED)
    slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
    before = slave.getReal(OUTPUT_VRS)
    with pytest.raises(FMICallException) as e:
        call(slave)
    assert e.value.status == 3  # fmi2Error
    # refused before anything was applied: outputs (which depend on the input slopes) unchanged
    assert slave.getReal(OUTPUT_VRS) == before
