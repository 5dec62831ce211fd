"""Drive an instantiated FMU2Slave or FMU2Model into a running state: the
parameter setting and initialization that several test files share; and the
Co-Simulation run through fmpy that they read outputs from."""

from fmpy import simulate_fmu
from quartercar_reference import INPUT_VRS, OUTPUTS, VR

BOOLEANS = ("bodyFixed", "tireLiftOff", "bodyExternal")


def set_params(fmu, overrides):
    """Set parameters by name: Booleans as Boolean, the rest as Real."""
    for name, value in overrides.items():
        if name in BOOLEANS:
            fmu.setBoolean([VR[name]], [bool(value)])
        else:
            fmu.setReal([VR[name]], [float(value)])


def initialize(fmu, overrides=None, u0=(0.0, 0.0)):
    """setupExperiment(0), parameters and inputs in initialization mode,
    exitInitializationMode. Returns the FMU."""
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    set_params(fmu, overrides or {})
    fmu.setReal(INPUT_VRS, list(u0))
    fmu.exitInitializationMode()
    return fmu


def cs_run(fmu_path, start_values, interval, stop_time=1.0, extra=("y_road",)):
    """fmpy's Co-Simulation run of the FMU: the outputs and `extra` at every `interval`."""
    return simulate_fmu(
        fmu_path,
        fmi_type="CoSimulation",
        start_values=start_values,
        output_interval=interval,
        stop_time=stop_time,
        output=OUTPUTS + list(extra),
    )
