"""Independent references for the QuarterCar FMU tests.

Everything here is built from the model equations with numpy/scipy only;
nothing is read from the FMU (apart from the tests comparing against it).

State x = [y_A, v_A, y_R, v_R], input u = [y_S, F_A] (zero-order hold over
each communication step):

    m_A*ydd_A = -c_A*(y_A - y_R) - d_A*(v_A - v_R) + F_A
    m_R*ydd_R =  c_A*(y_A - y_R) + d_A*(v_A - v_R) - F_A - c_R*(y_R - y_S) - d_R*v_R

bodyFixed: body rows are zero and the wheel obeys
    m_R*ydd = -d_A*yd - c_A*y - c_R*(y - y_S) - d_R*yd - F_A
"""

import math

import numpy as np
import scipy.linalg

# Output order used throughout the tests (= ModelStructure/Outputs order).
OUTPUTS = [
    "y_A",
    "y_R",
    "v_A",
    "v_R",
    "a_A",
    "a_R",
    "suspensionTravel",
    "tireDeflection",
    "tireForce",
]

# The interface of modelDescription.xml: name -> value reference.
VR = {
    "m_A": 1,
    "m_R": 2,
    "c_A": 3,
    "d_A": 4,
    "c_R": 5,
    "d_R": 6,
    "g": 7,
    "bodyFixed": 8,
    "y_S": 10,
    "F_A": 11,
    "y_A": 20,
    "y_R": 21,
    "v_A": 22,
    "v_R": 23,
    "a_A": 24,
    "a_R": 25,
    "suspensionTravel": 26,
    "tireDeflection": 27,
    "tireForce": 28,
    "der(y_A)": 30,
    "der(v_A)": 31,
    "der(y_R)": 32,
    "der(v_R)": 33,
    # contact nonlinearities
    "tireLiftOff": 40,
    "travelLimit": 41,
    "c_stop": 42,
    # built-in road profile
    "roadType": 50,
    "roadHeight": 51,
    "roadLength": 52,
    "roadStart": 53,
    "roadFrequency": 54,
    "v": 55,
    "roadClass": 56,
    "w": 57,
    "roadSeed": 58,
    # road, contact and ride-quality outputs
    "y_road": 29,
    "contact": 60,
    "rmsBodyAcceleration": 70,
    "a_w": 71,
    "rmsSuspensionTravel": 72,
    "rmsDynamicTireLoad": 73,
    # a vehicle corner (bodyExternal): the body's motion in, the force on it out
    "bodyExternal": 43,
    "y_B": 12,
    "v_B": 13,
    "F_B": 34,
    # the total tyre force (static + dynamic)
    "wheelLoad": 35,
    # extra static load on the corner
    "F_load": 44,
}
OUTPUT_VRS = [VR[n] for n in OUTPUTS]

# The ride-quality metrics: accumulated since initialization (no
# instantaneous dependence on any known).
METRICS = ["rmsBodyAcceleration", "a_w", "rmsSuspensionTravel", "rmsDynamicTireLoad"]
METRIC_VRS = [VR[n] for n in METRICS]
# The outputs after the nine linear ones, in ModelStructure/Outputs order:
# the effective road (Real), the contact flag (Boolean) and the metrics.
EXTRA_OUTPUTS = ["y_road", "contact"] + METRICS
# the suspension force on the body (a vehicle corner's output)
CORNER_OUTPUTS = ["F_B"]
# the total tyre force, see wheel_load
LOAD_OUTPUTS = ["wheelLoad"]
ALL_OUTPUTS = OUTPUTS + EXTRA_OUTPUTS + CORNER_OUTPUTS + LOAD_OUTPUTS
# The Real outputs (everything but the Boolean `contact`), for Jacobians.
REAL_OUTPUTS = OUTPUTS + ["y_road"] + METRICS
REAL_OUTPUT_VRS = [VR[n] for n in REAL_OUTPUTS]

DEFAULTS = {
    "m_A": 317.5,
    "m_R": 45.4,
    "c_A": 22000.0,
    "d_A": 1500.0,
    "c_R": 192000.0,
    "d_R": 0.0,
    "g": 9.81,
    "bodyFixed": False,
}

# The parameters added with the road profiles and contact nonlinearities:
# name -> (type, start); all of variability "fixed".
ROAD_AND_CONTACT_DEFAULTS = {
    "tireLiftOff": ("Boolean", False),
    "travelLimit": ("Real", 0.0),
    "c_stop": ("Real", 500000.0),
    "roadType": ("Integer", 0),
    "roadHeight": ("Real", 0.05),
    "roadLength": ("Real", 1.0),
    "roadStart": ("Real", 0.0),
    "roadFrequency": ("Real", 1.0),
    "v": ("Real", 20.0),
    "roadClass": ("Integer", 2),
    "w": ("Real", 2.0),
    "roadSeed": ("Integer", 1),
}

# The seed report's wheel-only configuration:
#   m*ydd + d*yd + c*y = c_R*y_S,  m = 80, d = 1500, c = c_A + c_R = 40000.
SEED = {
    "bodyFixed": True,
    "m_R": 80.0,
    "c_A": 4000.0,
    "d_A": 1500.0,
    "c_R": 36000.0,
}


def params(**overrides):
    """Full parameter set: defaults updated with overrides."""
    p = dict(DEFAULTS)
    p.update(overrides)
    return p


def state_space(p):
    """A (4x4), B (4x2), C (9x4), D (9x2) built from the equations above."""
    mA, mR = p["m_A"], p["m_R"]
    cA, dA, cR, dR = p["c_A"], p["d_A"], p["c_R"], p["d_R"]
    A = np.zeros((4, 4))
    B = np.zeros((4, 2))
    # wheel kinematics
    A[2, 3] = 1.0
    if not p["bodyFixed"]:
        # body row: m_A*a_A = -c_A*y_A - d_A*v_A + c_A*y_R + d_A*v_R + F_A
        A[0, 1] = 1.0
        A[1, :] = [-cA / mA, -dA / mA, cA / mA, dA / mA]
        B[1, :] = [0.0, 1.0 / mA]
        # wheel row, body coupling terms
        A[3, 0] = cA / mR
        A[3, 1] = dA / mR
    # wheel row: m_R*a_R = ... - (c_A + c_R)*y_R - (d_A + d_R)*v_R + c_R*y_S - F_A
    A[3, 2] = -(cA + cR) / mR
    A[3, 3] = -(dA + dR) / mR
    B[3, :] = [cR / mR, -1.0 / mR]

    C = np.zeros((9, 4))
    D = np.zeros((9, 2))
    C[0, 0] = 1.0  # y_A
    C[1, 2] = 1.0  # y_R
    C[2, 1] = 1.0  # v_A
    C[3, 3] = 1.0  # v_R
    C[4, :], D[4, :] = A[1, :], B[1, :]  # a_A
    C[5, :], D[5, :] = A[3, :], B[3, :]  # a_R
    C[6, :] = [1.0, 0.0, -1.0, 0.0]  # suspensionTravel = y_A - y_R
    C[7, 2], D[7, 0] = 1.0, -1.0  # tireDeflection = y_R - y_S
    C[8, :] = [0.0, 0.0, -cR, -dR]  # tireForce = -c_R*(y_R - y_S) - d_R*v_R
    D[8, 0] = cR
    return A, B, C, D


def zoh(A, B, h):
    """Exact ZOH discretization: expm([[A, B], [0, 0]]*h) = [[Phi, Gamma], [0, I]]."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = scipy.linalg.expm(M * h)
    return E[:n, :n], E[:n, n:]


def simulate(p, times, inputs, x0=None):
    """Exact response at the communication points.

    times:  t_0 .. t_N (the points the FMU is sampled at)
    inputs: u_0 .. u_{N-1} (or u_N too), shape (N, 2); u_k is held over [t_k, t_{k+1}]

    Returns Y of shape (N+1, 9) with Y[0] = C x_0 + D u_0 and
    Y[k+1] = C x_{k+1} + D u_k: after doStep the input set for the step is
    still the input of the instance when the outputs are read.
    """
    A, B, C, D = state_space(p)
    times = np.asarray(times, dtype=float)
    inputs = np.asarray(inputs, dtype=float)
    n = len(times) - 1
    assert inputs.shape[0] >= n and inputs.shape[1] == 2
    x = np.zeros(4) if x0 is None else np.asarray(x0, dtype=float)
    cache = {}
    Y = np.empty((n + 1, 9))
    Y[0] = C @ x + D @ inputs[0]
    for k in range(n):
        h = times[k + 1] - times[k]
        if h not in cache:
            cache[h] = zoh(A, B, h)
        Phi, Gam = cache[h]
        x = Phi @ x + Gam @ inputs[k]
        Y[k + 1] = C @ x + D @ inputs[k]
    return Y


def seed_constants(p=None):
    """(m, d, c, sigma, omega_d, omega_n^2) of the body-fixed wheel equation."""
    p = params(**SEED) if p is None else p
    m = p["m_R"]
    d = p["d_A"] + p["d_R"]
    c = p["c_A"] + p["c_R"]
    sigma = d / (2.0 * m)
    wd = math.sqrt(c / m - sigma**2)
    return m, d, c, sigma, wd, c / m


def seed_step(t, step, p=None):
    """Closed-form step response of m*ydd + d*yd + c*y = c_R*step (underdamped).

    Returns y, v, a (arrays over t)."""
    p = params(**SEED) if p is None else p
    m, d, c, sigma, wd, wn2 = seed_constants(p)
    K = p["c_R"] * step / c
    t = np.asarray(t, dtype=float)
    e = np.exp(-sigma * t)
    y = K * (1.0 - e * (np.cos(wd * t) + sigma / wd * np.sin(wd * t)))
    v = K * wn2 / wd * e * np.sin(wd * t)
    a = K * wn2 / wd * e * (wd * np.cos(wd * t) - sigma * np.sin(wd * t))
    return y, v, a


def assert_outputs_close(Y_fmu, Y_ref, rtol, atol, names=OUTPUTS, label=""):
    """|Y_fmu - Y_ref| <= rtol*max|Y_ref| + atol, per output column."""
    Y_fmu = np.asarray(Y_fmu, dtype=float)
    Y_ref = np.asarray(Y_ref, dtype=float)
    assert Y_fmu.shape == Y_ref.shape, (Y_fmu.shape, Y_ref.shape)
    problems = []
    for j, name in enumerate(names):
        scale = np.max(np.abs(Y_ref[:, j]))
        tol = rtol * scale + atol
        err = np.abs(Y_fmu[:, j] - Y_ref[:, j])
        k = int(np.argmax(err))
        if not (np.all(np.isfinite(Y_fmu[:, j])) and err[k] <= tol):
            problems.append(
                f"{name}: max |err| = {err[k]:.3e} at row {k} "
                f"(fmu {Y_fmu[k, j]!r}, ref {Y_ref[k, j]!r}), tol {tol:.3e}, scale {scale:.3e}"
            )
    assert not problems, f"{label}\n" + "\n".join(problems)


# ---------------------------------------------------------------------------
# Input rates (first-order hold, fmi2SetRealInputDerivatives) and Model
# Exchange. With inputs u(t) = u + udot*s over a step, the tyre damper acts on
# the relative velocity v_R - der(y_S), which adds the input-rate terms
#
#     xdot = A x + B u + E udot,   y = C x + D u + F udot,
#
# E[v_R, y_S] = d_R/m_R; F[a_R, y_S] = d_R/m_R, F[tireForce, y_S] = d_R
# (tireForce = -c_R*(y_R - y_S) - d_R*(v_R - der(y_S))).

# Continuous states, in the order of ModelStructure/Derivatives.
STATES = ["y_A", "v_A", "y_R", "v_R"]
STATE_VRS = [VR[n] for n in STATES]  # 20, 22, 21, 23
INPUTS = ["y_S", "F_A"]
INPUT_VRS = [VR[n] for n in INPUTS]  # 10, 11
DERIVATIVES = [f"der({n})" for n in STATES]
DERIVATIVE_VRS = [VR[n] for n in DERIVATIVES]  # 30..33


def rate_matrices(p):
    """E (4x2) and F (9x2): the input-rate terms (d_R * der(y_S))."""
    E = np.zeros((4, 2))
    F = np.zeros((9, 2))
    E[3, 0] = p["d_R"] / p["m_R"]  # wheel: + d_R*der(y_S)/m_R
    F[5, 0] = E[3, 0]  # a_R = wheel row of xdot
    F[8, 0] = p["d_R"]  # tireForce
    return E, F


def foh(A, B, E, h):
    """Exact discretization for inputs u + udot*s over [0, h].

    The augmented system z = [x, u, udot], zdot = [[A, B, E], [0, 0, I],
    [0, 0, 0]] z is autonomous, so x(h) = Phi x + G0 u + G1 udot is read off
    one expm of the augmented matrix times h."""
    n, m = B.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A
    M[:n, n : n + m] = B
    M[:n, n + m :] = E
    M[n : n + m, n + m :] = np.eye(m)
    X = scipy.linalg.expm(M * h)
    return X[:n, :n], X[:n, n : n + m], X[:n, n + m :]


def simulate_ramp(p, times, values, slopes, x0=None):
    """Exact response to piecewise-linear inputs.

    Over [t_k, t_{k+1}] the input is values[k] + slopes[k]*(t - t_k).
    Returns X (N+1, 4) and Y (N+1, 9), where Y[k+1] is read with the input
    at the end of the step, values[k] + slopes[k]*h, and the slope
    slopes[k] still in force (what an FMU reports after doStep); Y[0] uses
    values[0], slopes[0]."""
    A, B, C, D = state_space(p)
    E, F = rate_matrices(p)
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    slopes = np.asarray(slopes, dtype=float)
    n = len(times) - 1
    x = np.zeros(4) if x0 is None else np.asarray(x0, dtype=float)
    X = np.empty((n + 1, 4))
    Y = np.empty((n + 1, 9))
    X[0] = x
    Y[0] = C @ x + D @ values[0] + F @ slopes[0]
    cache = {}
    for k in range(n):
        h = times[k + 1] - times[k]
        if h not in cache:
            cache[h] = foh(A, B, E, h)
        Phi, G0, G1 = cache[h]
        x = Phi @ x + G0 @ values[k] + G1 @ slopes[k]
        X[k + 1] = x
        Y[k + 1] = C @ x + D @ (values[k] + slopes[k] * h) + F @ slopes[k]
    return X, Y


def seed_ramp(t, k, p=None):
    """Closed-form response of m*ydd + d*yd + c*y = c_R*k*t from rest
    (body fixed, d_R = 0, so the road rate does not enter the wheel equation):

        y = K (t - tau) + e^{-sigma t} (A cos wd t + B sin wd t),
        K = c_R k / c, tau = d / c, A = K tau, B = K (sigma tau - 1) / wd.

    Returns y, v (arrays over t)."""
    p = params(**SEED) if p is None else p
    assert p["bodyFixed"] and p["d_R"] == 0.0
    m, d, c, sigma, wd, wn2 = seed_constants(p)
    K = p["c_R"] * k / c
    tau = d / c
    Ac = K * tau
    Bc = K * (sigma * tau - 1.0) / wd
    t = np.asarray(t, dtype=float)
    e = np.exp(-sigma * t)
    cos, sin = np.cos(wd * t), np.sin(wd * t)
    y = K * (t - tau) + e * (Ac * cos + Bc * sin)
    v = K + e * ((-sigma * Ac + wd * Bc) * cos + (-sigma * Bc - wd * Ac) * sin)
    return y, v


# ---------------------------------------------------------------------------
# Contact modes (tyre lift-off, bump stops). Between switches the model is
# affine:  xdot = A x + B u + E udot + gx,  y = C x + D u + F udot + gy,  with
#
#   m_A*ydd_A = -F_susp - F_stop + F_A
#   m_R*ydd_R =  F_susp + F_stop - F_A + F_tyre
#   F_susp = c_A*(y_A - y_R) + d_A*(v_A - v_R)
#   F_stop = c_stop*(y_A - y_R - L) (extension stop engaged, travel > L),
#            c_stop*(y_A - y_R + L) (compression stop engaged, travel < -L), else 0
#   F_tyre = -c_R*(y_R - y_S) - d_R*(v_R - der(y_S))   in contact
#          = -F_static = -(m_A + m_R)*g                 in the air (total tyre force 0)
#
# (displacements from the static equilibrium, so the static load is already
# balanced in contact). bodyFixed: body rows zero, the body terms drop out of
# the wheel row (y_A = v_A = 0). tireForce is the dynamic tyre force F_tyre,
# tireDeflection = y_R - y_S in every mode.

MODES = [(contact, stop) for contact in (True, False) for stop in ("free", "extension", "compression")]


def static_tire_load(p):
    """(m_A + m_R) g + F_load: F_load is a constant downward force on the body."""
    return (p["m_A"] + p["m_R"]) * p["g"] + p.get("F_load", 0.0)


def wheel_load(p, tire_force, contact=True):
    """wheelLoad: the total tyre force F_static + F_tyre in contact, 0 in the
    air. The static load is (m_A + m_R) g in every configuration: with
    bodyFixed the body is held at its equilibrium, so the suspension still
    carries its weight to the wheel; with bodyExternal m_A is the body's share
    on this corner."""
    return np.where(contact, static_tire_load(p) + np.asarray(tire_force, dtype=float), 0.0)


def f_b_row(p, stop="free"):
    """F_B = -(c_A + k)(y_A - y_R) - d_A (v_A - v_R) + F_A + k L: its row over
    the states [y_A, v_A, y_R, v_R] and the inputs [y_S, F_A], and the constant."""
    k = p.get("c_stop", 0.0) if stop != "free" else 0.0
    L = {"free": 0.0, "extension": p.get("travelLimit", 0.0), "compression": -p.get("travelLimit", 0.0)}[stop]
    c = np.array([-(p["c_A"] + k), -p["d_A"], p["c_A"] + k, p["d_A"]])
    return c, np.array([0.0, 1.0]), k * L


def mode_state_space(p, contact=True, stop="free"):
    """(A, B, C, D, E, F, gx, gy) of one contact mode, from the equations above."""
    mA, mR = p["m_A"], p["m_R"]
    cA, dA = p["c_A"], p["d_A"]
    cR, dR = (p["c_R"], p["d_R"]) if contact else (0.0, 0.0)
    k = p.get("c_stop", 0.0) if stop != "free" else 0.0
    L = {"free": 0.0, "extension": p.get("travelLimit", 0.0), "compression": -p.get("travelLimit", 0.0)}[stop]
    # bodyExternal: the body states are the inputs y_B, v_B (no body rows),
    # the wheel still coupled to them
    external = p.get("bodyExternal", False)
    body = not p["bodyFixed"] and not external
    coupled = external or body
    A = np.zeros((4, 4))
    B = np.zeros((4, 2))
    E = np.zeros((4, 2))
    gx = np.zeros(4)
    A[2, 3] = 1.0
    # coupling force F_susp + F_stop = (cA + k)*(y_A - y_R) + dA*(v_A - v_R) - k*L
    if body:
        A[0, 1] = 1.0
        A[1, :] = [-(cA + k) / mA, -dA / mA, (cA + k) / mA, dA / mA]
        B[1, 1] = 1.0 / mA
        gx[1] = k * L / mA
    if coupled:
        A[3, 0] = (cA + k) / mR
        A[3, 1] = dA / mR
    A[3, 2] = -(cA + k + cR) / mR
    A[3, 3] = -(dA + dR) / mR
    B[3, :] = [cR / mR, -1.0 / mR]
    E[3, 0] = dR / mR
    gx[3] = -k * L / mR - (0.0 if contact else static_tire_load(p) / mR)

    C = np.zeros((9, 4))
    D = np.zeros((9, 2))
    F = np.zeros((9, 2))
    gy = np.zeros(9)
    C[0, 0] = C[1, 2] = C[2, 1] = C[3, 3] = 1.0
    C[4], D[4], gy[4] = A[1], B[1], gx[1]
    C[5], D[5], F[5], gy[5] = A[3], B[3], E[3], gx[3]
    C[6, :] = [1.0, 0.0, -1.0, 0.0]
    C[7, 2], D[7, 0] = 1.0, -1.0
    C[8, :] = [0.0, 0.0, -cR, -dR]
    D[8, 0], F[8, 0] = cR, dR
    gy[8] = 0.0 if contact else -static_tire_load(p)
    return A, B, C, D, E, F, gx, gy


# ---------------------------------------------------------------------------
# Built-in road profiles (roadType 1..6), from the descriptions in
# modelDescription.xml: the feature starts at roadStart = t0 and lasts
# roadLength / v (x = v (t - t0) along the road); breakpoints belong to the
# piece after them. The FMU adds the profile to y_S: y_road = y_S + profile.

ROAD_TYPES = {"none": 0, "step": 1, "ramp": 2, "half-sine": 3, "haversine": 4, "pothole": 5, "sine": 6, "iso8608": 7}


def road_profile(kind, t, height, length, start, v, frequency):
    """Closed form of the profile and its time derivative at t."""
    t = np.asarray(t, dtype=float)
    tau = t - start
    on = tau >= 0.0
    inside = on & (tau < length / v) if v > 0 else np.zeros_like(on)
    zero = np.zeros_like(t)
    if kind == "step":
        return np.where(on, height, 0.0), zero
    if kind == "ramp":
        s = height * v / length
        return np.where(inside, s * tau, np.where(on, height, 0.0)), np.where(inside, s, 0.0)
    if kind == "half-sine":
        w = np.pi * v / length
        return np.where(inside, height * np.sin(w * tau), 0.0), np.where(inside, height * w * np.cos(w * tau), 0.0)
    if kind == "haversine":
        w = 2.0 * np.pi * v / length
        return (
            np.where(inside, 0.5 * height * (1.0 - np.cos(w * tau)), 0.0),
            np.where(inside, 0.5 * height * w * np.sin(w * tau), 0.0),
        )
    if kind == "pothole":
        return np.where(inside, -height, 0.0), zero
    if kind == "sine":
        w = 2.0 * np.pi * frequency
        return np.where(on, height * np.sin(w * tau), 0.0), np.where(on, height * w * np.cos(w * tau), 0.0)
    raise ValueError(kind)


def road_pieces(kind, height, length, start, v, frequency):
    """The same profiles as pieces (begin, end, c0, c1, [(a, w, phi)]) on which
    road(t) = c0 + c1 (t - begin) + sum a sin(w (t - begin) + phi): a
    polynomial of degree <= 1 plus sinusoids, for the exact reference below."""
    inf = np.inf
    t0, t1 = start, start + length / v if v > 0 else start
    before = (-inf, t0, 0.0, 0.0, [])
    if kind == "step":
        return [before, (t0, inf, height, 0.0, [])]
    if kind == "ramp":
        return [before, (t0, t1, 0.0, height * v / length, []), (t1, inf, height, 0.0, [])]
    if kind == "half-sine":
        return [before, (t0, t1, 0.0, 0.0, [(height, np.pi * v / length, 0.0)]), (t1, inf, 0.0, 0.0, [])]
    if kind == "haversine":
        sine = (0.5 * height, 2.0 * np.pi * v / length, -0.5 * np.pi)
        return [before, (t0, t1, 0.5 * height, 0.0, [sine]), (t1, inf, 0.0, 0.0, [])]
    if kind == "pothole":
        return [before, (t0, t1, -height, 0.0, []), (t1, inf, 0.0, 0.0, [])]
    if kind == "sine":
        return [before, (t0, inf, 0.0, 0.0, [(height, 2.0 * np.pi * frequency, 0.0)])]
    raise ValueError(kind)


def _road_exponential(p, sines, h):
    """expm of the autonomous augmented system z = [x, r_lin, r_lin', s_k, c_k]:
    r_lin' constant, each sinusoid generated by the oscillator (s, c)' = w (c, -s)
    with s = a sin(.), c = a cos(.); the road is r = r_lin + sum s_k and its rate
    r' = r_lin' + sum w_k c_k enter x' = A x + B_y r + E_y r'."""
    A, B, C, D = state_space(p)
    E, F = rate_matrices(p)
    n = 6 + 2 * len(sines)
    M = np.zeros((n, n))
    M[:4, :4] = A
    M[:4, 4] = B[:, 0]
    M[:4, 5] = E[:, 0]
    M[4, 5] = 1.0
    for k, (_, w, _) in enumerate(sines):
        i = 6 + 2 * k
        M[:4, i] = B[:, 0]
        M[:4, i + 1] = E[:, 0] * w
        M[i, i + 1] = w
        M[i + 1, i] = -w
    return scipy.linalg.expm(M * h)


def simulate_road(p, pieces, times, x0=None):
    """Exact response of the linear car (tyre always on the road) to a road
    made of pieces, sampled at `times`: every communication interval is cut at
    the breakpoints inside it and each sub-interval is one matrix exponential
    of the augmented system (a method independent of the FMU's particular
    solutions). Returns X (N+1, 4), Y (N+1, 9) and the road at `times`; the
    outputs use the road and its rate at the sample time, y_S = road, F_A = 0."""
    A, B, C, D = state_space(p)
    E, F = rate_matrices(p)
    times = np.asarray(times, dtype=float)
    breaks = sorted({b for pc in pieces for b in pc[:2] if np.isfinite(b)})
    x = np.zeros(4) if x0 is None else np.asarray(x0, dtype=float)
    X = [x]
    cache = {}
    for ta, tb in zip(times[:-1], times[1:]):
        cuts = [ta] + [b for b in breaks if ta < b < tb] + [tb]
        for sa, sb in zip(cuts[:-1], cuts[1:]):
            i = next(i for i, pc in enumerate(pieces) if pc[0] <= 0.5 * (sa + sb) < pc[1])
            begin, _, c0, c1, sines = pieces[i]
            s = sa - begin if np.isfinite(begin) else 0.0
            z = [c0 + c1 * s, c1]
            for a, w, phi in sines:
                z += [a * np.sin(w * s + phi), a * np.cos(w * s + phi)]
            key = (i, sb - sa)
            if key not in cache:
                cache[key] = _road_exponential(p, sines, sb - sa)
            x = (cache[key] @ np.concatenate([x, z]))[:4]
        X.append(x)
    X = np.array(X)
    r, rd = road_of_pieces(pieces, times)
    U = np.column_stack([r, np.zeros_like(r)])
    Ud = np.column_stack([rd, np.zeros_like(r)])
    return X, X @ C.T + U @ D.T + Ud @ F.T, r


def road_of_pieces(pieces, t):
    """Road and rate of the pieces at t."""
    t = np.asarray(t, dtype=float)
    r, rd = np.zeros_like(t), np.zeros_like(t)
    for begin, end, c0, c1, sines in pieces:
        m = (t >= begin) & (t < end)
        s = t[m] - begin if np.isfinite(begin) else t[m]
        r[m] += c0 + c1 * s
        rd[m] += c1
        for a, w, phi in sines:
            r[m] += a * np.sin(w * s + phi)
            rd[m] += a * w * np.cos(w * s + phi)
    return r, rd
