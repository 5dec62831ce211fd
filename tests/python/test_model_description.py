"""1. Static checks of the packaged FMU and its modelDescription.xml."""

import math
import pathlib
import zipfile

import fmpy
import fmpy.validation
from fmpy import read_model_description

from quartercar_reference import ALL_OUTPUTS, DEFAULTS, METRICS, OUTPUTS, ROAD_AND_CONTACT_DEFAULTS, VR

REPO_MD = pathlib.Path(__file__).resolve().parents[2] / "modelDescription.xml"


def test_validate_fmu_reports_no_problems(fmu_path):
    problems = fmpy.validation.validate_fmu(fmu_path)
    assert problems == [], problems


def test_fmu_contains_linux64_binary(fmu_path):
    with zipfile.ZipFile(fmu_path) as zf:
        names = set(zf.namelist())
    assert "modelDescription.xml" in names
    assert "binaries/linux64/QuarterCar.so" in names, sorted(names)
    assert "linux64" in fmpy.supported_platforms(fmu_path)


def test_model_structure_outputs_are_exactly_the_outputs(model_description):
    md = model_description
    assert md.fmiVersion == "2.0"
    # One binary serves both interfaces.
    assert md.coSimulation is not None and md.modelExchange is not None
    assert md.coSimulation.modelIdentifier == md.modelExchange.modelIdentifier == "QuarterCar"
    assert md.coSimulation.canHandleVariableCommunicationStepSize is True
    # the nine linear outputs, then y_road, contact, the four metrics, F_B and wheelLoad
    assert [u.variable.name for u in md.outputs] == ALL_OUTPUTS
    assert sorted(v.name for v in md.modelVariables if v.causality == "output") == sorted(ALL_OUTPUTS)
    # every output is an initial unknown as well, and so is every state
    # derivative (listed in variable-index order: the nine outputs 11..19, the
    # derivatives 20..23, then the outputs 36..41, 45 and 46)
    derivatives = ["der(y_A)", "der(v_A)", "der(y_R)", "der(v_R)"]
    assert [u.variable.name for u in md.initialUnknowns] == OUTPUTS + derivatives + ALL_OUTPUTS[len(OUTPUTS) :]
    assert [u.variable.name for u in md.derivatives] == derivatives
    assert [u.variable.derivative.name for u in md.derivatives] == ["y_A", "v_A", "y_R", "v_R"]


def test_new_output_types_and_variabilities(model_description):
    variables = {v.name: v for v in model_description.modelVariables}
    assert variables["y_road"].type == "Real" and variables["y_road"].variability == "continuous"
    # the contact flag only changes at events
    assert variables["contact"].type == "Boolean" and variables["contact"].variability == "discrete"
    for name in METRICS:
        assert variables[name].type == "Real" and variables[name].variability == "continuous", name
    for name in ALL_OUTPUTS:
        assert variables[name].initial == "calculated", name


def test_event_indicators_and_completed_integrator_step_are_declared(model_description):
    # slot 0 tyre contact, slots 1/2 extension/compression bump stop
    assert model_description.numberOfEventIndicators == 3
    # the metrics accumulate at completed integrator steps in Model Exchange
    assert model_description.modelExchange.completedIntegratorStepNotNeeded is False
    assert model_description.modelExchange.needsCompletedIntegratorStep is True


def test_default_experiment(model_description):
    de = model_description.defaultExperiment
    assert de is not None
    assert float(de.startTime) == 0.0
    assert float(de.stopTime) == 2.0
    assert float(de.stepSize) == 1e-3


def test_interface_names_value_references_and_start_values(model_description):
    variables = {v.name: v for v in model_description.modelVariables}
    assert {n: v.valueReference for n, v in variables.items()} == VR
    for name, value in DEFAULTS.items():
        v = variables[name]
        assert v.causality == "parameter", name
        if name == "bodyFixed":
            assert v.type == "Boolean" and v.variability == "fixed"
            assert v.start in ("false", False), v.start
        else:
            assert v.type == "Real" and v.variability == "tunable", name
            assert float(v.start) == value, (name, v.start)
    for name, (type_, value) in ROAD_AND_CONTACT_DEFAULTS.items():
        v = variables[name]
        assert v.causality == "parameter" and v.variability == "fixed", name
        assert v.type == type_, (name, v.type)
        if type_ == "Boolean":
            assert v.start in ("false", False), (name, v.start)
        elif type_ == "Integer":
            assert int(v.start) == value, (name, v.start)
        else:
            assert float(v.start) == value, (name, v.start)
    for name in ("y_S", "F_A"):
        assert variables[name].causality == "input"
        assert float(variables[name].start) == 0.0
    for name in ALL_OUTPUTS:
        assert variables[name].causality == "output"
        assert variables[name].start is None


def test_packaged_model_description_is_the_repository_interface(model_description):
    repo = read_model_description(str(REPO_MD))
    assert model_description.guid == repo.guid

    def summary(md):
        return [
            (v.name, v.valueReference, v.causality, v.variability, v.type, v.start)
            for v in md.modelVariables
        ]

    assert summary(model_description) == summary(repo)
