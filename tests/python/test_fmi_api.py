"""7. The FMI 2.0 API driven directly through fmpy's FMU2Slave."""

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException  # fmpy defines it in fmi1 (not re-exported by fmi2)

from fmu_driver import initialize, set_params
from quartercar_reference import DEFAULTS, OUTPUT_VRS, VR, assert_outputs_close, params, simulate

REAL_PARAMS = ["m_A", "m_R", "c_A", "d_A", "c_R", "d_R", "g"]
P_RUN = {"m_A": 400.0, "c_A": 25000.0, "d_R": 50.0}


def run(slave, steps, inputs, t0=0.0):
    """doStep loop; inputs[k] is set before step k. Returns times, outputs."""
    t = t0
    times = [t]
    Y = [slave.getReal(OUTPUT_VRS)]
    for h, u in zip(steps, inputs):
        slave.setReal([VR["y_S"], VR["F_A"]], list(u))
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        times.append(t)
        Y.append(slave.getReal(OUTPUT_VRS))
    return np.array(times), np.array(Y)


def variable_schedule(seed=1):
    rng = np.random.default_rng(seed)
    steps = [1e-3, 2.5e-3] * 20
    # log-uniform in [1e-5, 0.5] plus both ends
    steps += list(10 ** rng.uniform(-5, math.log10(0.5), 10)) + [1e-5, 0.5]
    steps += [1e-3, 2.5e-3] * 5  # back to the first sizes (discretization rebuilt again)
    inputs = np.column_stack([rng.uniform(-0.05, 0.05, len(steps)), rng.uniform(-500, 500, len(steps))])
    return np.array(steps), inputs


def test_variable_step_size_matches_exact_reference(make_slave):
    steps, inputs = variable_schedule()
    slave = make_slave()
    initialize(slave, P_RUN, u0=inputs[0])
    times, Y = run(slave, steps, inputs)
    Y_ref = simulate(params(**P_RUN), times, inputs)
    # Exact ZOH per step on both sides; inputs jump every step, steps span
    # 1e-5..0.5 s. Only round-off differs: 1e-9 of each output's max, floor 1e-12.
    assert_outputs_close(Y, Y_ref, rtol=1e-9, atol=1e-12, label="variable steps")


@pytest.mark.parametrize("phase", ["initialization", "step"])
def test_negative_mass_is_refused_and_old_value_kept(make_slave, phase):
    slave = make_slave()
    if phase == "initialization":
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
    else:
        initialize(slave, u0=(0.02, 0.0))
        run(slave, [1e-3] * 3, [(0.02, 0.0)] * 3)
    assert slave.getReal([VR["m_A"]]) == [317.5]
    with pytest.raises(FMICallException):
        slave.setReal([VR["m_A"]], [-1.0])
    # instance is in the FMI error state now; fmi2GetReal is still allowed
    assert slave.getReal([VR["m_A"]]) == [317.5]


def test_nan_input_is_refused_and_old_value_kept(make_slave):
    slave = make_slave()
    initialize(slave, u0=(0.02, 0.0))
    run(slave, [1e-3] * 5, [(0.02, 0.0)] * 5)
    before = slave.getReal(OUTPUT_VRS)
    with pytest.raises(FMICallException):
        slave.setReal([VR["y_S"]], [float("nan")])
    assert slave.getReal([VR["y_S"]]) == [0.02]
    after = slave.getReal(OUTPUT_VRS)
    assert all(math.isfinite(v) for v in after), after
    assert after == before


@pytest.mark.parametrize("offset", [0.25, -1e-3])
def test_dostep_at_wrong_communication_point_is_refused(make_slave, offset):
    slave = make_slave()
    initialize(slave, u0=(0.02, 0.0))
    times, Y = run(slave, [1e-3] * 4, [(0.02, 0.0)] * 4)
    t = times[-1]
    with pytest.raises(FMICallException):
        slave.doStep(currentCommunicationPoint=t + offset, communicationStepSize=1e-3)
    # refused: the state did not advance
    assert slave.getReal(OUTPUT_VRS) == list(Y[-1])


def test_reset_then_rerun_is_bit_identical(make_slave):
    steps, inputs = variable_schedule(seed=2)
    slave = make_slave()

    def one_run():
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        # start values in force after instantiate / reset (FMI 2.0: fmi2Reset
        # returns the instance to the state right after fmi2Instantiate)
        got = slave.getReal([VR[n] for n in REAL_PARAMS] + [VR["y_S"], VR["F_A"]])
        assert got == [DEFAULTS[n] for n in REAL_PARAMS] + [0.0, 0.0]
        set_params(slave, P_RUN)
        slave.setReal([VR["y_S"], VR["F_A"]], list(inputs[0]))
        slave.exitInitializationMode()
        return run(slave, steps, inputs)

    t1, Y1 = one_run()
    slave.terminate()
    slave.reset()
    t2, Y2 = one_run()
    np.testing.assert_array_equal(t1, t2)
    # same calls, same arithmetic: bit-identical, no tolerance
    assert np.array_equal(Y1, Y2)
    # and the first run is the right one, not just a repeatable one
    Y_ref = simulate(params(**P_RUN), t1, inputs)
    assert_outputs_close(Y1, Y_ref, rtol=1e-9, atol=1e-12, label="before reset")
