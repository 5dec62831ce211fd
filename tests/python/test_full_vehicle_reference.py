"""Checks of the monolithic 7-DOF reference (full_vehicle_reference.py)
against what must hold independently of it: the quarter-car model
(quartercar_reference.py) for a symmetric car in pure heave, the symmetry of
pitch and roll, the static gain, and the modes' ranges."""

import numpy as np

import full_vehicle_reference as fv
import quartercar_reference as qc

H = 1e-3


def grid(stop):
    return np.arange(int(round(stop / H)) + 1) * H


def test_symmetric_car_in_pure_heave_is_four_quarter_cars():
    # A body with l_f = l_r and four equal corners on the same road step:
    # no pitch or roll, and heave and wheels follow the 2-DOF quarter car
    # with a quarter of the body mass.
    corner = dict(fv.FRONT)
    body = dict(fv.BODY, m_B=4 * corner["m_A"], l_f=1.35, l_r=1.35)
    t = grid(2.0)
    road = np.full((len(t), 4), 0.05)
    q, dq, _ = fv.simulate(t, road, body=body, corner=[corner] * 4)
    p = qc.params(m_A=corner["m_A"], m_R=corner["m_R"], c_A=corner["c_A"], d_A=corner["d_A"],
                  c_R=corner["c_R"], d_R=0.0, bodyFixed=False)
    y = qc.simulate(p, t, np.column_stack([np.full(len(t), 0.05), np.zeros(len(t))]))
    scale = np.abs(y[:, 0]).max()
    assert scale > 0.04
    assert np.abs(q[:, 0] - y[:, 0]).max() <= 1e-12 * scale
    for i in range(4):
        assert np.abs(q[:, 3 + i] - y[:, 1]).max() <= 1e-12 * scale
    assert np.abs(q[:, 1:3]).max() <= 1e-12 * scale


def test_a_left_right_antisymmetric_road_rolls_without_heave_or_pitch():
    t = grid(2.0)
    bump = 0.02 * np.sin(np.pi * np.clip(t / 0.2, 0, 1))
    road = np.column_stack([bump, -bump, bump, -bump])
    q, _, _ = fv.simulate(t, road)
    roll = np.abs(q[:, 2]).max()
    assert roll > 1e-3
    assert np.abs(q[:, 0]).max() <= 1e-12 * roll
    assert np.abs(q[:, 1]).max() <= 1e-12 * roll


def test_a_raised_road_raises_everything_by_as_much():
    # Static gain: the equilibrium under a constant road height y is q = y
    # for heave and every wheel, zero pitch and roll (-A^-1 B from the model).
    A, B = fv.state_space()
    u = np.zeros(12)
    u[0:4] = 0.01
    x = -np.linalg.solve(A, B @ u)
    np.testing.assert_allclose(x[[0, 3, 4, 5, 6]], 0.01, rtol=1e-12)
    assert np.abs(x[[1, 2]]).max() < 1e-15 and np.abs(x[7:]).max() < 1e-15
    # and the simulated response settles there.
    t = grid(15.0)
    q, _, _ = fv.simulate(t, np.full((len(t), 4), 0.01))
    np.testing.assert_allclose(q[-1, [0, 3, 4, 5, 6]], 0.01, rtol=1e-9)


def test_the_modes_are_stable_and_where_a_passenger_car_has_them():
    m = fv.modes()
    names = [n for n, _, _ in m]
    assert set(names[:3]) == {"heave", "pitch", "roll"}
    for name, f, zeta in m[:3]:
        assert 0.8 < f < 2.0 and 0.1 < zeta < 0.5, (name, f, zeta)
    assert sorted(names[3:]) == sorted(f"{a} wheel hop, {p}" for a in ("front", "rear") for p in ("in phase", "anti-phase"))
    for name, f, zeta in m[3:]:
        assert 8.0 < f < 15.0 and 0.1 < zeta < 0.5, (name, f, zeta)
    # An uncoupled estimate: heave of the body on the four corners' series
    # springs, sqrt(k/m)/2π, within 10 %.
    k = sum(c["c_A"] * c["c_R"] / (c["c_A"] + c["c_R"]) for c in fv.corners())
    f_heave = np.sqrt(k / fv.BODY["m_B"]) / (2 * np.pi)
    assert abs(dict((n, f) for n, f, _ in m)["heave"] / f_heave - 1) < 0.1


# The skyhook loop (simulate_skyhook): F_A,i = clip(−c_sky,i·ż_i, ±F_max,i)


def _bumpy_roads(t):
    """Four different smooth roads (heave, pitch and roll all excited)."""
    bump = lambda t0, a: a * np.sin(np.pi * np.clip((t - t0) / 0.25, 0, 1)) ** 2  # noqa: E731
    return np.column_stack([bump(0.1, 0.05), bump(0.2, -0.03), bump(0.235, 0.04), bump(0.4, 0.02)])


def _ode_reference(t, road, skyhook, corner):
    """The same loop integrated by scipy's DOP853 (tolerance 1e-12, at most
    one grid step per step), the clipping evaluated in the right-hand side:
    an independent solution of the equations."""
    from scipy.integrate import solve_ivp

    A, B = fv.state_space(fv.BODY, corner)
    K = fv.skyhook_gain(fv.BODY, skyhook)
    f_max = np.array([s["F_max"] for s in skyhook])
    limited = f_max > 0.0
    h = t[1] - t[0]
    slope = np.vstack([np.diff(road, axis=0) / h, np.zeros((1, 4))])

    def rhs(tt, x):
        k = min(int(tt / h), len(t) - 2)
        f = K @ x
        f[limited] = np.clip(f[limited], -f_max[limited], f_max[limited])
        return A @ x + B @ np.concatenate([road[k] + slope[k] * (tt - t[k]), slope[k], f])

    sol = solve_ivp(rhs, (t[0], t[-1]), np.zeros(14), method="DOP853", t_eval=t, rtol=1e-12, atol=1e-15, max_step=h)
    assert sol.success
    return sol.y.T[:, :7]


def test_the_skyhook_loop_with_a_force_limit_is_the_odes_solution():
    # A tyre damper and a limited actuator at the front left, unlimited
    # elsewhere; roads linear between samples 5 ms apart (the reference is
    # exact for any grid; a coarse one keeps the ODE solver's kinks few).
    corner = [dict(fv.FRONT, d_R=400.0), fv.FRONT, fv.REAR, fv.REAR]
    skyhook = [dict(c_sky=2000.0, F_max=150.0)] + [dict(c_sky=2000.0, F_max=0.0)] * 3
    t = np.arange(141) * 5e-3
    road = _bumpy_roads(t)
    q, _, _, force, switches = fv.simulate_skyhook(t, road, skyhook, corner=corner)
    # the case clips, more than once, and only where it may
    assert np.mean(np.abs(force[:, 0]) >= 150.0 * (1 - 1e-12)) > 0.3
    assert len(switches) >= 4 and all(s[1] == [0] for s in switches), switches
    assert np.max(np.abs(force[:, 1:])) > 150.0
    ode = _ode_reference(t, road, skyhook, corner)
    scale = np.abs(q).max(axis=0)
    assert np.all(np.abs(q - ode).max(axis=0) <= 1e-9 * scale), np.abs(q - ode).max(axis=0) / scale


def test_an_unreached_limit_is_the_linear_loop_and_c_sky_0_is_the_passive_car():
    t = grid(1.0)
    road = _bumpy_roads(t)
    free = [dict(c_sky=2000.0, F_max=0.0)] * 4
    far = [dict(c_sky=2000.0, F_max=1e9)] * 4
    q_free, _, _, _, sw_free = fv.simulate_skyhook(t, road, free)
    q_far, _, _, _, sw_far = fv.simulate_skyhook(t, road, far)
    assert sw_free == [] and sw_far == []
    assert np.array_equal(q_free, q_far)
    q_passive, _, _, f0, _ = fv.simulate_skyhook(t, road, [dict(c_sky=0.0, F_max=0.0)] * 4)
    q_open, _, _ = fv.simulate(t, road)
    assert np.all(f0 == 0.0)
    assert np.abs(q_passive - q_open).max() <= 1e-14 * np.abs(q_open).max()
    # the skyhook damps the body: less heave than the passive car
    assert np.abs(q_free[:, 0]).max() < 0.9 * np.abs(q_open[:, 0]).max()
