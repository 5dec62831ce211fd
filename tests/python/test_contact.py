"""Contact nonlinearities: tyre lift-off (tireLiftOff) and bump stops
(travelLimit, c_stop), through fmpy.simulate_fmu.

Co-Simulation locates every switch inside the step on the exact solution,
so the trajectory must not depend on the communication step and must match an
independent hybrid reference: scipy's DOP853 integrating the mode equations
(quartercar_reference.mode_state_space, written out as scalars below) with
terminal events on the switching functions, restarted in the new mode at each
event. Model Exchange: fmpy's CVode with the three event indicators.

Switching functions (each >= 0 while its mode holds):
  tyre on the road:  total tyre force  F_static - c_R (y_R - y_road) - d_R (v_R - der(y_road))
  tyre in the air:   (y_R - y_road) - F_static / c_R   (the tyre would be compressed again)
  stops free:        travelLimit - travel,  travel + travelLimit
  extension stop:    travel - travelLimit;  compression stop: -travelLimit - travel
with travel = y_A - y_R and F_static = (m_A + m_R) g.
"""

import ctypes
import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmu_driver import cs_run
from quartercar_reference import OUTPUTS, VR, params, static_tire_load
from scipy.integrate import solve_ivp

# The brief's bump: 0.1 m half-sine over 0.5 m at 15 m/s (33 ms), from 0.05 s.
BUMP = {"roadType": 3, "roadHeight": 0.1, "roadLength": 0.5, "v": 15.0, "roadStart": 0.05}
LIFT_OFF = {"tireLiftOff": True}
# A 0.08 m road step at 0.0537 s (inside a step at 1e-3 s and at 1e-2 s).
STEP = {"roadType": 1, "roadHeight": 0.08, "roadStart": 0.0537}
STOPS = {"travelLimit": 0.02, "c_stop": 5e5}
STATES = ["y_A", "v_A", "y_R", "v_R"]
POSITIONS = ["y_A", "y_R"]
F_STATIC = static_tire_load(params())


def cs(fmu_path, start_values, interval, stop_time=1.0):
    return cs_run(fmu_path, start_values, interval, stop_time, extra=("y_road", "contact"))


def me(fmu_path, start_values, stop_time=1.0, rtol=1e-10):
    return simulate_fmu(
        fmu_path,
        fmi_type="ModelExchange",
        start_values=start_values,
        output_interval=1e-3,
        stop_time=stop_time,
        relative_tolerance=rtol,
        record_events=False,
        output=OUTPUTS + ["y_road", "contact"],
    )


# --------------------------------------------------------------------------
# Independent hybrid reference


def road_of(start_values):
    """Road height and rate at t for the BUMP / STEP profiles above."""
    kind, H, t0 = start_values["roadType"], start_values["roadHeight"], start_values["roadStart"]
    if kind == 1:
        return (lambda t: (H if t >= t0 else 0.0, 0.0)), [t0]
    assert kind == 3
    t1 = t0 + start_values["roadLength"] / start_values["v"]
    w = math.pi * start_values["v"] / start_values["roadLength"]

    def road(t):
        if t0 <= t < t1:
            return H * math.sin(w * (t - t0)), H * w * math.cos(w * (t - t0))
        return 0.0, 0.0

    return road, [t0, t1]


def hybrid_reference(start_values, times, overrides=None):
    """States at `times` and the contact flag, from the equations of motion
    integrated mode by mode (DOP853, rtol 1e-13, atol 1e-15) with terminal
    events on the switching functions and restarts at the road breakpoints."""
    p = params(**(overrides or {}))
    F_static = static_tire_load(p)
    mA, mR, cA, dA, cR, dR = (p[k] for k in ("m_A", "m_R", "c_A", "d_A", "c_R", "d_R"))
    lift_off = start_values.get("tireLiftOff", False)
    limit = start_values.get("travelLimit", 0.0)
    c_stop = start_values.get("c_stop", 5e5)
    road, breaks = road_of(start_values)

    def rhs(contact, stop):
        def f(t, x):
            y_a, v_a, y_r, v_r = x
            r, rd = road(t)
            travel = y_a - y_r
            coupling = cA * travel + dA * (v_a - v_r)
            if stop == "extension":
                coupling += c_stop * (travel - limit)
            elif stop == "compression":
                coupling += c_stop * (travel + limit)
            tyre = -cR * (y_r - r) - dR * (v_r - rd) if contact else -F_static
            return [v_a, -coupling / mA, v_r, (coupling + tyre) / mR]

        return f

    def switching(contact, stop):
        """[(what happens, g)], each g >= 0 while the mode holds."""
        gs = []
        if lift_off:
            if contact:
                gs.append(("contact", lambda t, x: F_static - cR * (x[2] - road(t)[0]) - dR * (x[3] - road(t)[1])))
            else:
                gs.append(("contact", lambda t, x: (x[2] - road(t)[0]) - F_static / cR))
        if limit > 0:
            if stop == "free":
                gs.append(("extension", lambda t, x: limit - (x[0] - x[2])))
                gs.append(("compression", lambda t, x: (x[0] - x[2]) + limit))
            elif stop == "extension":
                gs.append(("free", lambda t, x: (x[0] - x[2]) - limit))
            else:
                gs.append(("free", lambda t, x: -limit - (x[0] - x[2])))
        for _, g in gs:
            g.terminal, g.direction = True, -1
        return gs

    times = np.asarray(times, dtype=float)
    X = np.zeros((len(times), 4))
    contact_flags = np.ones(len(times), dtype=bool)
    x, t, mode, k = np.zeros(4), times[0], (True, "free"), 1
    switches = []
    stops = sorted(set(breaks + [times[-1]]))
    while t < times[-1]:
        t_end = min(b for b in stops if b > t)
        gs = switching(*mode)
        sol = solve_ivp(
            rhs(*mode), (t, t_end), x, method="DOP853", rtol=1e-13, atol=1e-15,
            events=[g for _, g in gs] or None, dense_output=True,
        )
        assert sol.status >= 0, sol.message
        while k < len(times) and times[k] <= sol.t[-1]:
            X[k] = sol.sol(times[k])
            contact_flags[k] = mode[0]
            k += 1
        x, t = sol.y[:, -1], sol.t[-1]
        if sol.status == 1:
            (what,) = [gs[i][0] for i, e in enumerate(sol.t_events) if len(e)]
            mode = (not mode[0], mode[1]) if what == "contact" else (mode[0], what)
            switches.append((t, what))
    return X, contact_flags, switches


def assert_states_close(res, X, rel, height, label):
    """Positions within rel x height, velocities within rel x their largest magnitude."""
    problems = []
    for j, name in enumerate(STATES):
        scale = height if name in POSITIONS else np.max(np.abs(X[:, j]))
        err = np.max(np.abs(res[name] - X[:, j]))
        if not err <= rel * scale:
            problems.append(f"{name}: max |err| {err:.3e} > {rel:g} x {scale:.3e}")
    assert not problems, f"{label}\n" + "\n".join(problems)


# --------------------------------------------------------------------------
# Tyre lift-off on a 0.1 m bump


@pytest.fixture(scope="module")
def lift_off_runs(fmu_path):
    return {h: cs(fmu_path, {**BUMP, **LIFT_OFF}, h) for h in (1e-3, 1e-2)}


def test_the_wheel_leaves_the_road(lift_off_runs):
    res = lift_off_runs[1e-3]
    air = ~res["contact"].astype(bool)
    # the wheel flies ~80 ms (lift-off at 78.1 ms, touchdown at 158.4 ms)
    assert 0.05 <= np.sum(air) * 1e-3 <= 0.12, np.sum(air)
    # in contact at the start and again at the end
    assert res["contact"][0] and res["contact"][-1]
    # while in the air the tyre carries nothing: total force 0 (tireForce = -F_static)
    np.testing.assert_allclose(F_STATIC + res["tireForce"][air], 0.0, rtol=0, atol=1e-9)


def test_total_tyre_force_never_pulls(fmu_path):
    """The tyre only pushes: F_static + tireForce >= 0 at every output point,
    here every 0.1 ms. -1e-6 N: at a located lift-off the force in contact is
    zero to the location accuracy (1e-12 s x dF/dt ~ 1e6 N/s = 1e-6 N)."""
    res = cs(fmu_path, {**BUMP, **LIFT_OFF}, 1e-4, stop_time=0.5)
    total = F_STATIC + res["tireForce"]
    assert np.min(total) >= -1e-6, np.min(total)
    # the bump does load the tyre: up to 5.5 x the static load before lift-off
    assert np.max(total) > 4 * F_STATIC


def test_without_lift_off_the_tyre_pulls_the_road(fmu_path):
    """The same bump on the linear tyre: the total tyre force goes far
    negative (the tyre 'pulls' the wheel down onto the road) - physically
    impossible, which is what tireLiftOff corrects."""
    res = cs(fmu_path, BUMP, 1e-3)
    total = F_STATIC + res["tireForce"]
    assert np.min(total) < -1000.0, np.min(total)  # measured -12679 N
    assert np.all(res["contact"].astype(bool))


def test_lift_off_trajectory_does_not_depend_on_the_step(lift_off_runs):
    fine, coarse = lift_off_runs[1e-3], lift_off_runs[1e-2]
    np.testing.assert_array_equal(coarse["time"], fine["time"][::10])
    # Switches located on the exact solution to 1e-12 s, exact stepping
    # between them: measured <= 7e-15 (m and m/s). 1e-8 absolute.
    for name in STATES:
        np.testing.assert_allclose(coarse[name], fine[name][::10], rtol=0, atol=1e-8, err_msg=name)
    np.testing.assert_array_equal(coarse["contact"], fine["contact"][::10])


@pytest.mark.parametrize("car", [{}, {"d_R": 200.0}], ids=["default", "tyre_damping"])
def test_lift_off_matches_hybrid_reference(fmu_path, car):
    start_values = {**BUMP, **LIFT_OFF, **car}
    res = cs(fmu_path, start_values, 1e-3)
    X, contact, switches = hybrid_reference(start_values, res["time"], car)
    assert [w for _, w in switches] == ["contact", "contact"], switches
    # DOP853 at rtol 1e-13 with event times located by brentq (~4 eps): the
    # reference is good to ~1e-12 (measured <= 7e-12 m/s on v_R, 8e-14 m). 1e-9 relative
    # to the bump height (positions) or the velocity's magnitude.
    assert_states_close(res, X, 1e-9, BUMP["roadHeight"], f"lift-off {car}")
    np.testing.assert_array_equal(res["contact"].astype(bool), contact)


def test_model_exchange_lift_off_matches_co_simulation(fmu_path, lift_off_runs):
    """fmpy's CVode (BDF, rtol 1e-10, atol = rtol x nominal = 1e-12 m,
    1e-11 m/s) locating lift-off and touchdown through event indicator 0.
    Measured: 2.9e-10 m (y_R), 1.2e-8 m/s (v_R); its error scales with rtol
    (1.1e-8 m at 1e-8). Tolerance 1e-6 relative to the bump height for
    positions and to the largest velocity for velocities: > 200 x the
    measured error, 10^4 x below what a missed or mislocated switch does
    (centimetres)."""
    ref = lift_off_runs[1e-3]
    res = me(fmu_path, {**BUMP, **LIFT_OFF})
    np.testing.assert_allclose(res["time"], ref["time"], rtol=0, atol=1e-12)
    X = np.column_stack([ref[n] for n in STATES])
    assert_states_close(res, X, 1e-6, BUMP["roadHeight"], "ME vs CS, lift-off")
    np.testing.assert_array_equal(res["contact"], ref["contact"])


# --------------------------------------------------------------------------
# Bump stops on a 0.08 m road step


@pytest.fixture(scope="module")
def stop_runs(fmu_path):
    return {
        "free": cs(fmu_path, STEP, 1e-3, stop_time=1.5),
        1e-3: cs(fmu_path, {**STEP, **STOPS}, 1e-3, stop_time=1.5),
        1e-2: cs(fmu_path, {**STEP, **STOPS}, 1e-2, stop_time=1.5),
    }


def test_bump_stops_limit_the_travel(stop_runs):
    free = np.max(np.abs(stop_runs["free"]["suspensionTravel"]))
    limited = np.max(np.abs(stop_runs[1e-3]["suspensionTravel"]))
    limit = STOPS["travelLimit"]
    # measured: 94.9 mm without stops, 51.6 mm with them (a stiff spring
    # beyond 20 mm, not a rigid wall)
    assert free > limited > limit, (free, limited)
    assert free - limited > 0.02
    # the stops change nothing while the travel stays inside the limit
    inside = np.max(np.abs(stop_runs["free"]["suspensionTravel"][:40]))
    assert inside < limit
    for name in STATES:
        np.testing.assert_array_equal(stop_runs[1e-3][name][:40], stop_runs["free"][name][:40])


def test_bump_stop_trajectory_does_not_depend_on_the_step(stop_runs):
    fine, coarse = stop_runs[1e-3], stop_runs[1e-2]
    np.testing.assert_array_equal(coarse["time"], fine["time"][::10])
    # as for lift-off: measured <= 3.5e-13; 1e-8 absolute
    for name in STATES:
        np.testing.assert_allclose(coarse[name], fine[name][::10], rtol=0, atol=1e-8, err_msg=name)


def test_bump_stops_match_hybrid_reference(stop_runs):
    res = stop_runs[1e-3]
    start_values = {**STEP, **STOPS}
    X, _, switches = hybrid_reference(start_values, res["time"])
    kinds = {w for _, w in switches}
    assert {"extension", "compression", "free"} <= kinds, switches
    # as for lift-off: the reference is good to ~1e-12; 1e-9 relative
    assert_states_close(res, X, 1e-9, STEP["roadHeight"], "bump stops")


def test_lift_off_and_bump_stops_together_match_hybrid_reference(fmu_path):
    start_values = {**BUMP, **LIFT_OFF, **STOPS}
    fine, coarse = cs(fmu_path, start_values, 1e-3, 1.5), cs(fmu_path, start_values, 1e-2, 1.5)
    X, contact, switches = hybrid_reference(start_values, fine["time"])
    assert len(switches) > 10 and {"contact", "extension", "compression"} <= {w for _, w in switches}
    assert_states_close(fine, X, 1e-9, BUMP["roadHeight"], "lift-off + stops")
    np.testing.assert_array_equal(fine["contact"].astype(bool), contact)
    for name in STATES:
        np.testing.assert_allclose(coarse[name], fine[name][::10], rtol=0, atol=1e-8, err_msg=name)


def test_model_exchange_bump_stops_match_co_simulation(fmu_path, stop_runs):
    """As for lift-off (measured 2.8e-10 m at rtol 1e-10), through event
    indicators 1 and 2."""
    ref = stop_runs[1e-3]
    res = me(fmu_path, {**STEP, **STOPS}, stop_time=1.5)
    X = np.column_stack([ref[n] for n in STATES])
    assert_states_close(res, X, 1e-6, STEP["roadHeight"], "ME vs CS, bump stops")


# --------------------------------------------------------------------------
# Model Exchange: an event indicator that is exactly 0 at the event.
#
# A root-finding integrator stops at the located root, where the indicator
# may be exactly 0 (CVode returns such points; FMI 2.0 counts z <= 0 as the
# other domain: an event is z crossing from z > 0 to z <= 0). The FMU's
# fmi2NewDiscreteStates only switches a mode when its switching function is
# strictly < 0, so at z == 0 the switch is lost; the indicator then stays
# negative in the old mode and no later crossing recovers it. The runs below
# are fmpy's default CVode at settings where that happens (found by a sweep of
# stopTime (CVode's maxStep = stopTime/50) and rtol; the cases above pass).

# These cases once lost a switch: CVode stopped with an indicator exactly 0.0
# and fmi2NewDiscreteStates only switched on < 0. It now switches on z = 0
# when the switching function is decreasing.


@pytest.mark.parametrize(
    "case, stop_time, rtol",
    [
        # touchdown at 0.1584 s found with indicator 0 == 0.0: the wheel stays
        # "in the air" and sinks through the road (y_R = -8.98 m at 1.5 s)
        ("lift-off", 1.5, 1e-9),
        # lift-off at 0.0781 s with indicator 0 == 0.0: the tyre keeps pulling
        # (total force -11894 N at 0.0833 s), y_R off by 1.6e-2 m
        ("lift-off", 1.0, 1e-11),
        # extension stop at 0.1052 s with indicator 1 == 0.0: the stop never
        # engages, travel reaches 60 mm (CS: 40.7 mm), y_R off by 4.6e-2 m
        ("lift-off + stops", 1.5, 1e-10),
    ],
)
def test_model_exchange_does_not_lose_switches(fmu_path, case, stop_time, rtol):
    start_values = {**BUMP, **LIFT_OFF, **(STOPS if "stops" in case else {})}
    ref = cs(fmu_path, start_values, 1e-3, stop_time)
    res = me(fmu_path, start_values, stop_time=stop_time, rtol=rtol)
    X = np.column_stack([ref[n] for n in STATES])
    # as above: 1e-6 relative (CVode's own error at these rtol is <= 2e-9 m)
    assert_states_close(res, X, 1e-6, BUMP["roadHeight"], f"ME vs CS, {case}, stopTime {stop_time}, rtol {rtol}")


def test_event_iteration_switches_at_an_indicator_of_exactly_zero(make_model):
    """Directly: Model Exchange, bump stops on, travel exactly at the limit
    (indicator 1 == 0.0) and opening (v_A > v_R). The event iteration must
    engage the extension stop: in that mode indicator 2 is the constant +1
    (a compression stop cannot be reached from it)."""
    model = make_model()
    model.setupExperiment(startTime=0.0)
    model.enterInitializationMode()
    model.setReal([VR["travelLimit"], VR["c_stop"]], [0.02, 5e5])
    model.exitInitializationMode()
    model.newDiscreteStates()
    model.enterContinuousTimeMode()
    x = (0.02, 0.5, 0.0, -0.5)  # travel = 0.02 - 0.0 = travelLimit exactly
    model.setContinuousStates((ctypes.c_double * 4)(*x), 4)
    z = (ctypes.c_double * 3)()
    model.getEventIndicators(z, 3)
    assert z[1] == 0.0 and z[2] == 0.04, list(z)
    model.enterEventMode()
    model.newDiscreteStates()
    model.enterContinuousTimeMode()
    model.getEventIndicators(z, 3)
    assert z[2] == 1.0, f"extension stop not engaged at indicator 0.0: indicators {list(z)}"
