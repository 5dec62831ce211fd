"""wheelLoad: the total vertical tyre force, static + dynamic, 0 while the
tyre is off the road, through fmpy.simulate_fmu (Co-Simulation).

References, none read from the FMU: the static load (m_A + m_R) g at
equilibrium; over a road step the exact augmented-exponential response of
quartercar_reference.simulate_road with quartercar_reference.wheel_load; with
tireLiftOff over a 0.1 m bump the hybrid DOP853 reference of test_contact.
"""

import numpy as np
import pytest
from fmu_driver import cs_run
from quartercar_reference import (
    OUTPUTS,
    ROAD_TYPES,
    SEED,
    params,
    road_pieces,
    simulate_road,
    static_tire_load,
    wheel_load,
)
from test_contact import BUMP, LIFT_OFF, hybrid_reference

CONFIGS = {
    "default": {},
    "other_masses_and_gravity": {"m_A": 400.0, "m_R": 38.0, "g": 9.80665},
    # the body held at its equilibrium: the suspension still carries its weight
    "seed_body_fixed": dict(SEED),
    # a vehicle corner: m_A is the body's share on this wheel
    "corner": {"bodyExternal": True},
    # an extra static load (payload, downforce) on the body
    "extra_load": {"F_load": 1500.0},
}
# A 0.05 m road step at 0.1234 s (inside a step at 1e-3 s).
STEP = {"roadType": ROAD_TYPES["step"], "roadHeight": 0.05, "roadStart": 0.1234}


def cs(fmu_path, start_values, interval=1e-3, stop_time=1.0):
    return cs_run(fmu_path, start_values, interval, stop_time, extra=("y_road", "contact", "wheelLoad"))


@pytest.mark.parametrize("config", list(CONFIGS))
def test_at_equilibrium_it_is_the_static_load(fmu_path, config):
    res = cs(fmu_path, CONFIGS[config], stop_time=0.2)
    p = params(**{k: v for k, v in CONFIGS[config].items() if k != "bodyExternal"})
    # at rest the states stay 0 and the dynamic force is exactly 0: the same
    # IEEE product on both sides
    expected = (p["m_A"] + p["m_R"]) * p["g"] + p.get("F_load", 0.0)
    assert np.all(res["wheelLoad"] == expected), (config, res["wheelLoad"][:3], expected)


@pytest.mark.parametrize("car", [{}, {"d_R": 40.0}], ids=["default", "tyre_damping"])
def test_over_a_road_step_it_matches_the_exact_reference(fmu_path, car):
    res = cs(fmu_path, {**STEP, **car}, stop_time=2.0)
    p = params(**car)
    pieces = road_pieces("step", STEP["roadHeight"], 1.0, STEP["roadStart"], 20.0, 1.0)
    _, Y, _ = simulate_road(p, pieces, res["time"])
    ref = wheel_load(p, Y[:, OUTPUTS.index("tireForce")])
    # Both sides exact (see test_road_profiles): round-off only. 1e-10 of the
    # largest dynamic force plus the static load's last bits.
    dynamic = np.max(np.abs(ref - static_tire_load(p)))
    assert dynamic > 1000.0, dynamic  # the step loads the tyre
    np.testing.assert_allclose(res["wheelLoad"], ref, rtol=0, atol=1e-10 * dynamic + 1e-12 * static_tire_load(p))


# F_load presses the wheel onto the road: it flies shorter (measured 80 ms
# without, 55 ms with 2000 N).
FLIGHTS = {0.0: (0.075, 0.085), 2000.0: (0.05, 0.06)}


@pytest.mark.parametrize("F_load", list(FLIGHTS))
def test_with_lift_off_it_is_zero_in_the_air_and_the_total_force_on_the_road(fmu_path, F_load):
    car = {"F_load": F_load} if F_load else {}
    res = cs(fmu_path, {**BUMP, **LIFT_OFF, **car})
    load, contact = res["wheelLoad"], res["contact"].astype(bool)
    F_static = static_tire_load(params(**car))
    # the wheel does fly, as long as the load lets it, and comes back
    low, high = FLIGHTS[F_load]
    assert low <= np.sum(~contact) * 1e-3 <= high and contact[0] and contact[-1], np.sum(~contact)
    # in the air exactly 0; on the road the static load plus tireForce, bit for bit
    assert np.all(load[~contact] == 0.0), load[~contact]
    assert np.array_equal(load[contact], F_static + res["tireForce"][contact])
    assert np.min(load) >= 0.0 and np.max(load) > 3 * F_static
    # against the hybrid reference: the tyre force of its states on the road
    X, ref_contact, _ = hybrid_reference({**BUMP, **LIFT_OFF, **car}, res["time"], car)
    np.testing.assert_array_equal(contact, ref_contact)
    p = params(**car)
    t = res["time"]
    road = np.where((t >= BUMP["roadStart"]) & (t < BUMP["roadStart"] + BUMP["roadLength"] / BUMP["v"]),
                    BUMP["roadHeight"] * np.sin(np.pi * BUMP["v"] / BUMP["roadLength"] * (t - BUMP["roadStart"])), 0.0)
    ref = wheel_load(p, -p["c_R"] * (X[:, 2] - road), ref_contact)
    # the reference's states to ~1e-12 (test_contact): c_R x 1e-9 x the bump height
    np.testing.assert_allclose(load, ref, rtol=0, atol=p["c_R"] * 1e-9 * BUMP["roadHeight"])
