"""fmi2GetDirectionalDerivative: A, B, C, D rebuilt from the FMU alone, against
the reference matrices built from the equations, and against ModelStructure.

Knowns: inputs y_S (vr 10), F_A (vr 11) and, in Model Exchange, the states
y_A (20), v_A (22), y_R (21), v_R (23) - in the state order x = [y_A, v_A,
y_R, v_R], which is not value-reference order. Unknowns: der(y_A) .. der(v_R)
(vr 30..33), the nine linear outputs (vr 20..28), y_road (29) and the four
ride-quality metrics (70..73). The Boolean output `contact` (vr 60) has no
directional derivative (fmi2GetDirectionalDerivative is for Reals); its
declared dependencies are checked against the switching function instead.

With tireLiftOff / travelLimit the model is affine per contact mode (tyre on
the road or in the air, x bump stop free / extension / compression): the
partials are the mode's A, B, C, D, which the ModelStructure marks
"discrete" where they change with the mode.
"""

import ctypes

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from fmu_driver import initialize
from quartercar_reference import (
    DERIVATIVE_VRS,
    INPUT_VRS,
    INPUTS,
    METRIC_VRS,
    MODES,
    OUTPUT_VRS,
    REAL_OUTPUT_VRS,
    SEED,
    STATE_VRS,
    STATES,
    VR,
    f_b_row,
    mode_state_space,
    params,
    seed_constants,
    state_space,
)

CONFIGS = {
    "default": {},
    # every coefficient that can be non-zero is non-zero (d_R > 0)
    "tyre_damping_other_masses": {"d_R": 40.0, "m_A": 400.0, "m_R": 38.0, "c_A": 30000.0, "d_A": 1800.0},
    "seed_body_fixed": dict(SEED),
    "seed_body_fixed_tyre_damping": {**SEED, "d_R": 40.0},
}

# Each entry of A, B, C, D is a single quotient (or sum then quotient) of
# parameters, computed by the same IEEE operations on both sides, and the FMU
# returns partial * 1.0 for a unit seed: equal up to at most one rounding.
# 1e-14 relative is a few ulps.
RTOL = 1e-14


def jacobian(fmu, unknowns, knowns):
    """One fmi2GetDirectionalDerivative call per known, seed e_j."""
    J = np.empty((len(unknowns), len(knowns)))
    for j, known in enumerate(knowns):
        J[:, j] = fmu.getDirectionalDerivative(unknowns, [known], [1.0])
    return J


def rebuild(fmu):
    """A, B, C, D from an ME instance."""
    A = jacobian(fmu, DERIVATIVE_VRS, STATE_VRS)
    B = jacobian(fmu, DERIVATIVE_VRS, INPUT_VRS)
    C = jacobian(fmu, OUTPUT_VRS, STATE_VRS)
    D = jacobian(fmu, OUTPUT_VRS, INPUT_VRS)
    return A, B, C, D


def assert_matrix(M, R, label):
    assert M.shape == R.shape, label
    # zeros must be exact zeros; the rest within RTOL
    assert np.array_equal(M == 0.0, R == 0.0), f"{label}: zero pattern\n{M}\n{R}"
    np.testing.assert_allclose(M, R, rtol=RTOL, atol=0, err_msg=label)


@pytest.fixture(params=list(CONFIGS))
def config(request):
    return request.param


def me_instance(make_model, overrides):
    model = make_model()
    initialize(model, overrides, u0=(0.03, 100.0))
    # in event mode now; continuous-time mode as a solver would use it
    model.newDiscreteStates()
    model.enterContinuousTimeMode()
    return model


def test_me_rebuilds_A_B_C_D(make_model, config):
    overrides = CONFIGS[config]
    model = me_instance(make_model, overrides)
    # a state away from equilibrium: the partials of a linear model do not depend on it
    model.setContinuousStates((ctypes.c_double * 4)(0.01, -0.3, 0.004, 0.7), 4)
    got = rebuild(model)
    ref = state_space(params(**overrides))
    for M, R, name in zip(got, ref, "ABCD"):
        assert_matrix(M, R, f"{config}: {name}")


def test_seed_eigenvalues_of_rebuilt_A(make_model):
    model = me_instance(make_model, SEED)
    A = jacobian(model, DERIVATIVE_VRS, STATE_VRS)
    lam = np.linalg.eigvals(A)
    # body fixed: the body rows are zero -> two zero eigenvalues
    zero = lam[np.abs(lam) < 1e-12]
    wheel = np.sort_complex(lam[np.abs(lam) >= 1e-12])
    assert len(zero) == 2 and np.all(zero == 0.0), lam
    # the 2x2 wheel block alone has the same poles
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A[2:, 2:])), wheel, rtol=1e-14)
    # the seed report's -9.375 +- 20.3005i (given to 4 decimals)
    expected = np.array([-9.375 - 20.3005j, -9.375 + 20.3005j])
    assert np.max(np.abs(wheel - expected)) < 5e-5, wheel
    # and the closed form sigma = d/(2m), wd = sqrt(c/m - sigma^2); eigvals of a
    # 2x2 with entries ~500 are accurate to ~1e-13 relative
    m, d, c, sigma, wd, wn2 = seed_constants()
    np.testing.assert_allclose(wheel.real, -sigma, rtol=1e-12)
    np.testing.assert_allclose(np.abs(wheel.imag), wd, rtol=1e-12)


def test_seed_vector_is_linear(make_model):
    """A seed with several non-zero entries gives J dv (the FMU sums the columns)."""
    overrides = CONFIGS["tyre_damping_other_masses"]
    model = me_instance(make_model, overrides)
    A, B, C, D = state_space(params(**overrides))
    J = np.block([[A, B], [C, D]])
    knowns = STATE_VRS + INPUT_VRS
    unknowns = DERIVATIVE_VRS + OUTPUT_VRS
    rng = np.random.default_rng(3)
    for _ in range(5):
        dv = rng.uniform(-2, 2, len(knowns))
        got = np.array(model.getDirectionalDerivative(unknowns, knowns, list(dv)))
        # sum of <= 6 products in another order: (n+1) eps sum|J_ij dv_j|, 8 eps used
        bound = 8 * np.finfo(float).eps * (np.abs(J) @ np.abs(dv))
        assert np.all(np.abs(got - J @ dv) <= bound), (got, J @ dv)
    # the seed scales the result
    col = np.array(model.getDirectionalDerivative(unknowns, [VR["y_S"]], [2.5]))
    np.testing.assert_allclose(col, 2.5 * J[:, 4], rtol=RTOL, atol=0)


def test_me_partials_follow_a_parameter_change_in_event_mode(make_model):
    model = me_instance(make_model, {})
    model.enterEventMode()
    model.setReal([VR["d_R"], VR["m_A"]], [40.0, 420.0])
    got = rebuild(model)
    ref = state_space(params(d_R=40.0, m_A=420.0))
    for M, R, name in zip(got, ref, "ABCD"):
        assert_matrix(M, R, f"after change: {name}")


def test_cs_outputs_with_respect_to_inputs_give_D(make_slave, config):
    overrides = CONFIGS[config]
    slave = initialize(make_slave(), overrides, u0=(0.02, -50.0))
    A, B, C, D = state_space(params(**overrides))
    assert_matrix(jacobian(slave, OUTPUT_VRS, INPUT_VRS), D, f"{config}: CS D at t = 0")
    # after some steps (state away from 0) and with other inputs: still D
    t = 0.0
    for _ in range(10):
        slave.setReal(INPUT_VRS, [0.05, 300.0])
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
        t += 0.01
    assert_matrix(jacobian(slave, OUTPUT_VRS, INPUT_VRS), D, f"{config}: CS D after steps")


@pytest.mark.parametrize(
    "unknown, known",
    [
        (VR["y_R"], VR["m_A"]),  # a parameter is not a known
        (VR["y_S"], VR["F_A"]),  # an input is not an unknown
        (VR["a_R"], 99),  # no such variable
    ],
)
def test_invalid_directional_derivative_requests_are_refused(make_model, unknown, known):
    model = me_instance(make_model, {})
    with pytest.raises(FMICallException) as e:
        model.getDirectionalDerivative([unknown], [known], [1.0])
    assert e.value.status == 3  # fmi2Error


# --------------------------------------------------------------------------
# The road output and the metrics


def test_y_road_and_metric_partials(make_model, make_slave):
    # y_road = y_S + built-in profile: d/dy_S = 1, nothing else; the metrics are
    # integrals over the past: no instantaneous dependence on any known.
    model = me_instance(make_model, {})
    got = jacobian(model, [VR["y_road"]] + METRIC_VRS, INPUT_VRS + STATE_VRS)
    expected = np.zeros_like(got)
    expected[0, 0] = 1.0
    assert np.array_equal(got, expected), got
    slave = initialize(make_slave(), {}, u0=(0.02, -50.0))
    for _ in range(5):
        slave.doStep(currentCommunicationPoint=slave.getRealStatus(2), communicationStepSize=0.01)
    got = jacobian(slave, [VR["y_road"]] + METRIC_VRS, INPUT_VRS)
    assert np.array_equal(got, expected[:, :2]), got
    # and the metrics are non-zero there (the zero partials are not zero outputs)
    assert all(v > 0.0 for v in slave.getReal(METRIC_VRS)), slave.getReal(METRIC_VRS)


# --------------------------------------------------------------------------
# Contact modes: the partials are the mode's A, B, C, D

# Lift-off and bump stops on (travelLimit 2 cm, c_stop 5e5 N/m).
NONLINEAR = {"tireLiftOff": True, "travelLimit": 0.02, "c_stop": 5e5}

# States [y_A, v_A, y_R, v_R] that select each mode with the road at y_S = 0.03
# (me_instance): wheel 26 mm below the road (tyre compressed, total force
# > 0 for every config below) or 220 mm above it (beyond the static
# deflection F_static/c_R <= 0.11 m: in the air); travel y_A - y_R of 10 mm
# (free), +40 mm (extension stop) or -30 mm (compression stop).
MODE_STATES = {
    (contact, stop): (y_r + travel, -0.3, y_r, 0.7)
    for contact, y_r in ((True, 0.004), (False, 0.25))
    for stop, travel in (("free", 0.01), ("extension", 0.04), ("compression", -0.03))
}


def in_mode(model, mode):
    """Set the mode's state in continuous-time mode, then let an event
    iteration switch the contact mode (what a solver does at a state event)."""
    model.setContinuousStates((ctypes.c_double * 4)(*MODE_STATES[mode]), 4)
    model.enterEventMode()
    model.newDiscreteStates()
    model.enterContinuousTimeMode()
    assert model.getBoolean([VR["contact"]]) == [mode[0]], mode
    # in the mode it switched to, every switching function is >= 0
    z = (ctypes.c_double * 3)()
    model.getEventIndicators(z, 3)
    assert min(z) >= 0.0, (mode, list(z))


@pytest.mark.parametrize("mode", MODES, ids=lambda m: f"{'contact' if m[0] else 'air'}-{m[1]}")
def test_me_rebuilds_A_B_C_D_in_every_contact_mode(make_model, config, mode):
    overrides = {**CONFIGS[config], **NONLINEAR}
    model = me_instance(make_model, overrides)
    in_mode(model, mode)
    got = rebuild(model)
    ref = mode_state_space(params(**overrides), *mode)[:4]
    for M, R, name in zip(got, ref, "ABCD"):
        # the stop adds c_stop to c_A in another order of operations than the
        # reference ((c_A + c_stop)/m vs c_A/m + c_stop/m): a few ulps, in RTOL
        assert_matrix(M, R, f"{config} {mode}: {name}")


# --------------------------------------------------------------------------
# ModelStructure: declared dependencies against the rebuilt Jacobian

# Unknowns with a directional derivative: the Real outputs and the derivatives.
REAL_UNKNOWNS = REAL_OUTPUT_VRS + DERIVATIVE_VRS + [VR["F_B"], VR["wheelLoad"]]
# The body's motion, inputs of a vehicle corner (bodyExternal).
BODY_INPUTS = ["y_B", "v_B"]
BODY_INPUT_VRS = [VR[n] for n in BODY_INPUTS]
# The generic configurations as vehicle corners: the declared dependencies
# are those of both (bodyExternal is a fixed parameter).
CORNER = {"bodyExternal": True}


def declared(model_description):
    """{unknown vr: set of known vrs} from Outputs and Derivatives."""
    deps = {}
    for u in list(model_description.outputs) + list(model_description.derivatives):
        assert u.dependencies is not None, u.variable.name  # declared explicitly
        deps[u.variable.valueReference] = {v.valueReference for v in u.dependencies}
    return deps


def declared_real(model_description):
    """declared() without the Boolean output `contact` (no partials)."""
    deps = declared(model_description)
    del deps[VR["contact"]]
    return deps


def structural(make_model, overrides, mode=None):
    """{unknown vr: set of known vrs with a non-zero partial} (in `mode`)."""
    model = me_instance(make_model, overrides)
    if mode is not None:
        in_mode(model, mode)
    knowns = INPUT_VRS + BODY_INPUT_VRS + STATE_VRS
    J = jacobian(model, REAL_UNKNOWNS, knowns)
    return {u: {k for k, v in zip(knowns, J[i]) if v != 0.0} for i, u in enumerate(REAL_UNKNOWNS)}


def name_of(vr):
    names = {v: n for n, v in VR.items()}
    return names[vr]


def test_model_structure_lists_every_output_and_derivative(model_description):
    deps = declared(model_description)
    assert sorted(deps) == sorted(REAL_UNKNOWNS + [VR["contact"]])
    knowns = set(INPUT_VRS + BODY_INPUT_VRS + STATE_VRS)
    for u, ks in deps.items():
        assert ks <= knowns, (name_of(u), ks - knowns)
    # the metrics are declared with an empty list: they depend on no known
    for vr in METRIC_VRS:
        assert deps[vr] == set(), name_of(vr)
    assert deps[VR["y_road"]] == {VR["y_S"]}
    (road,) = [u for u in model_description.outputs if u.variable.name == "y_road"]
    assert road.dependenciesKind == ["constant"]


@pytest.mark.parametrize("corner", [False, True], ids=["own body", "corner"])
def test_nonzero_partials_are_declared_dependencies(make_model, model_description, config, corner):
    deps = declared_real(model_description)
    nonzero = structural(make_model, {**CONFIGS[config], **(CORNER if corner else {})})
    undeclared = {name_of(u): sorted(name_of(k) for k in nonzero[u] - deps[u]) for u in deps if nonzero[u] - deps[u]}
    assert not undeclared, f"{config}: non-zero partials missing from ModelStructure: {undeclared}"


def union(a, b):
    return {u: a[u] | b[u] for u in a}


@pytest.mark.parametrize("mode", MODES, ids=lambda m: f"{'contact' if m[0] else 'air'}-{m[1]}")
def test_nonzero_partials_are_declared_in_every_contact_mode(make_model, model_description, mode):
    deps = declared_real(model_description)
    overrides = {**CONFIGS["tyre_damping_other_masses"], **NONLINEAR}
    nonzero = structural(make_model, overrides, mode)
    undeclared = {name_of(u): sorted(name_of(k) for k in nonzero[u] - deps[u]) for u in deps if nonzero[u] - deps[u]}
    assert not undeclared, f"{mode}: non-zero partials missing from ModelStructure: {undeclared}"


def test_dependencies_are_exact_for_generic_parameters(make_model, model_description):
    # With d_R > 0 and the body free every declared dependency is a non-zero
    # coefficient: the declarations are not over-broad.
    # Declared: the union over the body inside and outside (bodyExternal).
    deps = declared_real(model_description)
    generic = CONFIGS["tyre_damping_other_masses"]
    nonzero = union(structural(make_model, generic), structural(make_model, {**generic, **CORNER}))
    diff = {name_of(u): sorted(name_of(k) for k in deps[u] ^ nonzero[u]) for u in deps if deps[u] != nonzero[u]}
    assert not diff, diff


def test_dependencies_at_default_parameters(make_model, model_description):
    # The default tyre damping is d_R = 0, so tireForce = -c_R (y_R - y_S) -
    # d_R v_R (and wheelLoad, its total) has a zero coefficient on v_R at the defaults. ModelStructure
    # still declares v_R (kind "discrete": d_R may change, and the tyre term
    # vanishes in the air; FMI 2.0 allows a declared dependency to be
    # numerically zero). Those are the only differences.
    deps = declared_real(model_description)
    nonzero = union(structural(make_model, {}), structural(make_model, CORNER))
    diff = {(name_of(u), name_of(k)) for u in deps for k in deps[u] ^ nonzero[u]}
    assert diff == {("tireForce", "v_R"), ("wheelLoad", "v_R")}, diff


def reference_jacobian(p, mode):
    """Rows: REAL_UNKNOWNS (9 outputs, y_road, 4 metrics, 4 derivatives, F_B, wheelLoad);
    columns: inputs, body inputs, then states (x order), from the mode's
    reference model. With bodyExternal the body states are the body inputs:
    their columns move to y_B, v_B."""
    A, B, C, D = mode_state_space(p, *mode)[:4]
    fb_c, fb_d, _ = f_b_row(p, mode[1])
    road = np.zeros((1, 6))
    road[0, 0] = 1.0  # y_road = y_S (no built-in profile): constant 1
    metrics = np.zeros((4, 6))
    # wheelLoad: the tireForce row (its constant, the static load, has no partial)
    load = np.concatenate([D[8], C[8]])[None, :]
    J = np.block([[D, C], [road], [metrics], [B, A], [fb_d[None, :], fb_c[None, :]], [load]])
    J = np.hstack([J[:, :2], np.zeros((J.shape[0], 2)), J[:, 2:]])
    if p.get("bodyExternal"):
        J[:, 2:4], J[:, 4:6] = J[:, 4:6].copy(), 0.0
    return J


def test_dependencies_kinds(model_description):
    """'constant' dependencies have partials that change with no parameter and
    in no contact mode; 'tunable' ones change with the tunable parameters but
    are the same in every contact mode; 'discrete' ones change between contact
    modes (tyre lift-off, bump stop); 'fixed': der(y_A) <- v_A, which only the
    fixed parameter bodyFixed changes. Checked with the reference at two
    parameter sets that differ in every tunable parameter, each in all six
    modes."""
    a = params(**NONLINEAR)
    b = params(m_A=250.0, m_R=38.0, c_A=30000.0, d_A=2200.0, c_R=210000.0, d_R=120.0, **NONLINEAR)
    # Each check per setting of the fixed parameter bodyExternal (own body,
    # corner); 'constant' across both, 'fixed' within each.
    settings = {"own": {}, "corner": {"bodyExternal": True}}
    J = {
        (s, name, mode): reference_jacobian({**p, **extra}, mode)
        for s, extra in settings.items()
        for name, p in (("a", a), ("b", b))
        for mode in MODES
    }
    rows = {vr: i for i, vr in enumerate(REAL_UNKNOWNS)}
    cols = {VR[n]: j for j, n in enumerate(INPUTS + BODY_INPUTS + STATES)}
    seen = set()
    for u in list(model_description.outputs) + list(model_description.derivatives):
        if u.variable.valueReference == VR["contact"]:
            continue  # Boolean: test_contact_dependencies
        if not u.dependencies:
            # the metrics: an empty list, and so no kinds (fmpy reads None)
            assert u.variable.valueReference in METRIC_VRS and not u.dependenciesKind, u.variable.name
            continue
        assert len(u.dependenciesKind) == len(u.dependencies), u.variable.name
        for v, kind in zip(u.dependencies, u.dependenciesKind):
            i, j = rows[u.variable.valueReference], cols[v.valueReference]
            values = {key: M[i, j] for key, M in J.items()}
            per_mode = {(s, n): {values[(s, n, m)] for m in MODES} for s in settings for n in ("a", "b")}
            seen.add(kind)
            label = (u.variable.name, v.name, kind)
            if kind == "constant":
                assert len(set(values.values())) == 1 and 0.0 not in values.values(), (label, values)
            elif kind == "fixed":
                # one value per setting of the fixed parameters, not 0 in every one
                for s in settings:
                    assert len(per_mode[(s, "a")] | per_mode[(s, "b")]) == 1, (label, values)
                assert set(values.values()) != {0.0}, (label, values)
            elif kind == "tunable":
                # the same in every mode, moves with the parameters (in some setting)
                assert all(len(m) == 1 for m in per_mode.values()), (label, values)
                assert any(per_mode[(s, "a")] != per_mode[(s, "b")] for s in settings), (label, values)
            else:
                assert kind == "discrete", label
                # changes at a mode switch (at the parameters with d_R > 0, in some setting)
                assert any(len(per_mode[(s, "b")]) > 1 for s in settings), (label, values)
    assert seen == {"constant", "fixed", "tunable", "discrete"}
    # 'fixed': bodyFixed switches der(y_A) <- v_A off
    held = reference_jacobian(params(bodyFixed=True), (True, "free"))
    # F_B follows the body inputs only on a corner
    corner = reference_jacobian(params(bodyExternal=True), (True, "free"))
    assert corner[rows[VR["F_B"]], cols[VR["y_B"]]] == -params()["c_A"]
    assert reference_jacobian(params(), (True, "free"))[rows[VR["F_B"]], cols[VR["y_B"]]] == 0.0
    assert held[rows[VR["der(y_A)"]], cols[VR["v_A"]]] == 0.0


def test_contact_dependencies(make_model, model_description):
    """`contact` is a Boolean: only kind 'dependent' applies (a Boolean has no
    linear coefficient). It switches when event indicator 0 crosses zero, so
    it depends on whatever that switching function depends on: measured here
    by perturbing each known in both contact states. The declared list is
    exactly these."""
    (u,) = [u for u in model_description.outputs if u.variable.name == "contact"]
    assert set(u.dependenciesKind) == {"dependent"}
    declared_set = {v.valueReference for v in u.dependencies}
    overrides = {**CONFIGS["tyre_damping_other_masses"], **NONLINEAR}
    measured = set()
    for mode in ((True, "free"), (False, "free")):
        model = me_instance(make_model, overrides)
        in_mode(model, mode)
        z0 = (ctypes.c_double * 3)()
        model.getEventIndicators(z0, 3)
        x0 = list(MODE_STATES[mode])
        for k, vr in enumerate(STATE_VRS):
            x = list(x0)
            x[k] += 1e-3
            model.setContinuousStates((ctypes.c_double * 4)(*x), 4)
            z = (ctypes.c_double * 3)()
            model.getEventIndicators(z, 3)
            if z[0] != z0[0]:
                measured.add(vr)
        model.setContinuousStates((ctypes.c_double * 4)(*x0), 4)
        model.setReal([VR["y_S"]], [0.031])
        z = (ctypes.c_double * 3)()
        model.getEventIndicators(z, 3)
        if z[0] != z0[0]:
            measured.add(VR["y_S"])
    # the tyre-contact switching function involves the wheel and the road only
    assert measured == {VR["y_S"], VR["y_R"], VR["v_R"]}, sorted(name_of(k) for k in measured)
    assert measured == declared_set, sorted(name_of(k) for k in measured ^ declared_set)
