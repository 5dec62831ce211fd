"""The standard 7-DOF full-car ride model, written from its equations of
motion (independently of the FMUs): body heave, pitch and roll and the four
wheel hops, each corner a suspension spring c_A and damper d_A between body
corner and wheel, and a tyre spring c_R and damper d_R between wheel and road.

Coordinates (all from static equilibrium, + up): q = [heave, pitch, roll,
w_FL, w_FR, w_RL, w_RR]; pitch positive nose up, roll positive left side up;
the body corner above wheel i is z_i = heave + p_i·pitch + r_i·roll with
p = (l_f, l_f, −l_r, −l_r) and r = (t_f/2, −t_f/2, t_r/2, −t_r/2). The road
under each tyre, y_i(t), and its rate enter through the tyres; an actuator
force F_A,i between body and wheel (+ pushes the body up) is an input too.

The solution is exact for roads that are linear between the sample points
(first-order hold via the matrix exponential), so a fine grid gives the
continuous response of any smooth road to its interpolation error.

`simulate_skyhook` closes the loop with a skyhook actuator per corner,
F_A,i = −c_sky,i·ż_i (ż_i the body corner's velocity), clipped to ±F_max,i
where F_max,i > 0. The clipped loop is piecewise linear: in each mode (every
limited corner linear, at +F_max or at −F_max) it is a linear system solved
exactly as above, and the times where a corner's −c_sky·ż_i reaches ±F_max
are located inside the grid steps on the exact solution (regula falsi), where
the mode switches. The force is continuous there (both sides give ±F_max),
so the switch time's rounding (≤ 1e-15 of the step) enters the state only
at second order.
"""

import numpy as np
import scipy.linalg

CORNERS = ("FL", "FR", "RL", "RR")

# Body.fmu's defaults and the HalfCarHeave corners (front, rear) of the SSP systems.
BODY = dict(m_B=1400.0, I_pitch=2500.0, I_roll=500.0, l_f=1.157, l_r=1.543, track_f=1.55, track_r=1.55)
FRONT = dict(m_A=400.0, m_R=50.0, c_A=30000.0, d_A=1800.0, c_R=200000.0, d_R=0.0)
REAR = dict(m_A=300.0, m_R=45.0, c_A=22000.0, d_A=1400.0, c_R=190000.0, d_R=0.0)


def corners(front=FRONT, rear=REAR):
    """Per-corner parameter sets in CORNERS order."""
    return [front, front, rear, rear]


def arms(body):
    """4×3: row i maps (heave, pitch, roll) to the body corner above wheel i."""
    hf, hr = body["track_f"] / 2.0, body["track_r"] / 2.0
    return np.array([[1.0, body["l_f"], hf], [1.0, body["l_f"], -hf], [1.0, -body["l_r"], hr], [1.0, -body["l_r"], -hr]])


def state_space(body=BODY, corner=None):
    """x = [q, q̇] (14), u = [y_1..4, ẏ_1..4, F_A,1..4] (12): ẋ = A x + B u."""
    corner = corners() if corner is None else corner
    L = arms(body)
    cA = np.array([c["c_A"] for c in corner])
    dA = np.array([c["d_A"] for c in corner])
    cR = np.array([c["c_R"] for c in corner])
    dR = np.array([c["d_R"] for c in corner])
    mR = np.array([c["m_R"] for c in corner])
    M = np.diag([body["m_B"], body["I_pitch"], body["I_roll"], *mR])
    # Stiffness and damping from the suspension (between z_i = L_i·q_b and
    # w_i) and the tyres (between w_i and the road).
    T = np.hstack([L, -np.eye(4)])  # suspension travel z_i − w_i = T_i · q
    K = T.T @ np.diag(cA) @ T
    C = T.T @ np.diag(dA) @ T
    K[3:, 3:] += np.diag(cR)
    C[3:, 3:] += np.diag(dR)
    # Generalized forces of the inputs: the tyres on the wheels, the
    # actuators +F on the body corner and −F on the wheel.
    G = np.zeros((7, 12))
    G[3:, 0:4] = np.diag(cR)
    G[3:, 4:8] = np.diag(dR)
    G[:, 8:12] = T.T
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((7, 7)), np.eye(7)], [-Minv @ K, -Minv @ C]])
    B = np.vstack([np.zeros((7, 12)), Minv @ G])
    return A, B


def modes(body=BODY, corner=None):
    """The seven modes as (name, natural frequency [Hz], damping ratio),
    lowest frequency first. A mode is named by what dominates its shape
    (kinetic-energy weights): heave, pitch or roll of the body, or the hop
    of one axle's wheels, in phase (both up) or in anti-phase (one up, one
    down; the axle's roll-like hop)."""
    corner = corners() if corner is None else corner
    A, _ = state_space(body, corner)
    mass = np.array([body["m_B"], body["I_pitch"], body["I_roll"], *[c["m_R"] for c in corner]])
    lam, vec = np.linalg.eig(A)
    out = []
    for k in np.flatnonzero(lam.imag > 0):
        shape = vec[:7, k] / vec[:7, k][np.argmax(np.abs(vec[:7, k]))]
        energy = mass * np.abs(shape) ** 2
        body_part, front, rear = energy[:3], energy[3:5].sum(), energy[5:7].sum()
        if body_part.max() >= max(front, rear):
            name = ("heave", "pitch", "roll")[int(np.argmax(body_part))]
        else:
            axle, pair = ("front", shape[3:5]) if front >= rear else ("rear", shape[5:7])
            phase = "in phase" if (pair[0] * np.conj(pair[1])).real > 0 else "anti-phase"
            name = f"{axle} wheel hop, {phase}"
        wn = abs(lam[k])
        out.append((name, wn / (2 * np.pi), -lam[k].real / wn))
    if len(out) != 7:
        raise ValueError(f"expected 7 oscillating modes, found {len(out)} (an over-damped mode?)")
    return sorted(out, key=lambda m: m[1])


def foh(A, B, h):
    """Exact discretization for inputs linear over the step:
    x⁺ = Φ x + Γ0 u_k + Γ1 (u_{k+1} − u_k)."""
    n, m = B.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A
    M[:n, n:n + m] = B
    M[n:n + m, n + m:] = np.eye(m) / h
    E = scipy.linalg.expm(M * h)
    return E[:n, :n], E[:n, n:n + m], E[:n, n + m:]


def simulate(times, road, force=None, body=BODY, corner=None):
    """Response on a uniform grid `times` to the road heights road[k, i]
    (linear between samples; their slopes are the road rates) and actuator
    forces force[k, i] (linear too; default 0). Returns q (N, 7), q̇ (N, 7),
    q̈ (N, 7), with q̈ from the equations at each sample."""
    times = np.asarray(times, dtype=float)
    h = times[1] - times[0]
    if not np.allclose(np.diff(times), h, rtol=1e-9, atol=0):
        raise ValueError("simulate needs a uniform grid")
    road = np.asarray(road, dtype=float)
    force = np.zeros_like(road) if force is None else np.asarray(force, dtype=float)
    rate = np.vstack([np.diff(road, axis=0) / h, np.zeros((1, 4))])
    u = np.hstack([road, rate, force])
    A, B = state_space(body, corner)
    Phi, G0, G1 = foh(A, B, h)
    x = np.zeros((len(times), 14))
    for k in range(len(times) - 1):
        # The rate input is piecewise constant, held on [t_k, t_k+1): its
        # FOH increment is zero inside the step.
        du = u[k + 1] - u[k]
        du[4:8] = 0.0
        x[k + 1] = Phi @ x[k] + G0 @ u[k] + G1 @ du
    acc = x @ A[7:].T + u @ B[7:].T
    return x[:, :7], x[:, 7:], acc


def skyhook_gain(body=BODY, skyhook=None):
    """4×14: row i gives the unclipped skyhook force −c_sky,i·ż_i from x = [q, q̇]."""
    c = np.array([s["c_sky"] for s in skyhook])
    K = np.zeros((4, 14))
    K[:, 7:10] = -c[:, None] * arms(body)
    return K


def _exact_at(A, B, x, u, udot, d):
    """x(d) of ẋ = A x + B u(t), u(t) = u + udot·t, from x(0) = x (the
    augmented matrix exponential, for an arbitrary d)."""
    n, m = B.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A
    M[:n, n:n + m] = B
    M[n:n + m, n + m:] = np.eye(m)
    return (scipy.linalg.expm(M * d) @ np.concatenate([x, u, udot]))[:n]


def simulate_skyhook(times, road, skyhook, body=BODY, corner=None):
    """The closed loop F_A,i = clip(−c_sky,i·ż_i, ±F_max,i) (no clipping where
    F_max,i = 0) on a uniform grid, roads as in `simulate`; skyhook is one
    dict(c_sky=..., F_max=...) per corner. Returns q, q̇, q̈ (N, 7), the
    actuator forces F (N, 4) at the samples, and the switch times (one
    (t, corner, new mode) per located switch; mode 0 linear, ±1 at ±F_max)."""
    times = np.asarray(times, dtype=float)
    h = times[1] - times[0]
    if not np.allclose(np.diff(times), h, rtol=1e-9, atol=0):
        raise ValueError("simulate_skyhook needs a uniform grid")
    road = np.asarray(road, dtype=float)
    A, B = state_space(body, corner)
    K = skyhook_gain(body, skyhook)
    f_max = np.array([s["F_max"] for s in skyhook], dtype=float)
    limited = [i for i in range(4) if f_max[i] > 0.0]
    BF = B[:, 8:12]
    systems = {}

    def system(mode):
        """(A_s, f_s, Φ, Γ0, Γ1) of a mode: corner i linear (0) or at mode_i·F_max,i."""
        if mode not in systems:
            lin = np.diag([1.0 if mi == 0 else 0.0 for mi in mode])
            As = A + BF @ lin @ K
            fs = np.array([mi * fm for mi, fm in zip(mode, f_max)])
            systems[mode] = (As, fs, *foh(As, B, h))
        return systems[mode]

    def guards(mode, x):
        """≥ 0 while the mode holds: per limited corner (and side), (corner, next mode, value)."""
        f = K @ x
        out = []
        for i in limited:
            if mode[i] == 0:
                out += [(i, 1, f_max[i] - f[i]), (i, -1, f[i] + f_max[i])]
            else:
                out.append((i, 0, mode[i] * (f[i] - mode[i] * f_max[i])))
        return out

    def least(mode, x):
        return min((g for _, _, g in guards(mode, x)), default=np.inf)

    rate = np.vstack([np.diff(road, axis=0) / h, np.zeros((1, 4))])
    x = np.zeros((len(times), 14))
    mode = (0, 0, 0, 0)
    switches = []
    for k in range(len(times) - 1):
        slope = rate[k]
        udot = np.concatenate([slope, np.zeros(8)])
        xa, tau = x[k], 0.0
        while True:
            As, fs, Phi, G0, G1 = system(mode)
            ua = np.concatenate([road[k] + slope * tau, slope, fs])
            if tau == 0.0:
                du = np.concatenate([road[k + 1] - road[k], np.zeros(8)])
                xb = Phi @ xa + G0 @ ua + G1 @ du
            else:
                xb = _exact_at(As, B, xa, ua, udot, h - tau)
            if least(mode, xb) >= 0.0:
                break
            # The first zero of the least guard on (0, h − tau], by regula
            # falsi (Illinois): lo where the mode holds, hi where it does not.
            lo, hi, x_hi = 0.0, h - tau, xb
            g_lo, g_hi, kept = least(mode, xa), least(mode, xb), 0
            for _ in range(100):
                if hi - lo <= 1e-15 * h:
                    break
                mid = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
                if not lo < mid < hi:
                    mid = 0.5 * (lo + hi)
                    if not lo < mid < hi:
                        break
                x_mid = _exact_at(As, B, xa, ua, udot, mid)
                g_mid = least(mode, x_mid)
                if g_mid >= 0.0:
                    lo, g_lo = mid, g_mid
                    kept = kept + 1 if kept > 0 else 1
                    if kept > 1:
                        g_hi *= 0.5
                else:
                    hi, x_hi, g_hi = mid, x_mid, g_mid
                    kept = kept - 1 if kept < 0 else -1
                    if kept < -1:
                        g_lo *= 0.5
            crossed = [(i, nxt) for i, nxt, g in guards(mode, x_hi) if g < 0.0]
            new = list(mode)
            for i, nxt in crossed:
                new[i] = nxt
            mode = tuple(new)
            tau += hi
            xa = x_hi
            switches.append((times[k] + tau, [i for i, _ in crossed], mode))
            if tau >= h:
                xb = xa
                break
        x[k + 1] = xb
    force = x @ K.T
    for i in limited:
        force[:, i] = np.clip(force[:, i], -f_max[i], f_max[i])
    u = np.hstack([road, rate, force])
    acc = x @ A[7:].T + u @ B[7:].T
    return x[:, :7], x[:, 7:], acc, force, switches
