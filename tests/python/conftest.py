"""Fixtures for the FMU tests.

The FMUs are those of fmus.toml (see fmus.py): the FMU `name` is
$<NAME>_FMU (`cargo xtask test` sets each to the absolute path of
target/fmu/<name>.fmu after building it), defaulting to
<repo>/target/fmu/<name>.fmu. The QuarterCar FMU is the fixture `fmu_path`;
`fmu_file(name, version)` gives any of them. Nothing is skipped: a missing
FMU fails every test that needs it, with a message saying how to build it.
"""

import os

import pytest

import fmus


def packaged_fmu(name, version="2.0"):
    """Absolute path (str, as fmpy expects) of a packaged FMU of fmus.toml; fails the test if it is missing."""
    path = fmus.fmu_file(name, version)
    if not path.is_file():
        env = fmus.fmu_env(name)
        value = os.environ.get(env)
        source = f"{env}={value}" if value else f"default {fmus.fmu_file(name)} ({env} not set)"
        if version != "2.0":
            source = f"{path}, the FMI {version} FMU beside {source},"
        pytest.fail(
            f"{name} FMU not found: {source} does not exist; "
            f"run `cargo xtask test`, or build it with `cargo xtask fmu`",
            pytrace=False,
        )
    return str(path)


@pytest.fixture(scope="session")
def fmu_path():
    """Absolute path (str, as fmpy expects) of the packaged QuarterCar FMU."""
    return packaged_fmu("QuarterCar")


@pytest.fixture(scope="session")
def fmu_file():
    """`fmu_file(name, version="2.0")`: the path of a packaged FMU of fmus.toml (see `packaged_fmu`)."""
    return packaged_fmu


@pytest.fixture(scope="session")
def model_description(fmu_path):
    from fmpy import read_model_description

    return read_model_description(fmu_path)


@pytest.fixture(scope="session")
def unzipdir(fmu_path, tmp_path_factory):
    from fmpy import extract

    return extract(fmu_path, unzipdir=str(tmp_path_factory.mktemp("QuarterCar_fmu")))


def _factory(cls, unzipdir, model_description, interface, default_name):
    """Instances of `cls` (instantiated, not yet set up), all freed at teardown."""
    made = []

    def make(name=default_name):
        instance = cls(
            guid=model_description.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=interface.modelIdentifier,
            instanceName=f"{name}{len(made)}",
        )
        instance.instantiate()
        made.append(instance)
        return instance

    return make, made


@pytest.fixture
def make_slave(unzipdir, model_description):
    """Factory for FMU2Slave (Co-Simulation) instances; freed at teardown."""
    from fmpy.fmi2 import FMU2Slave

    make, made = _factory(FMU2Slave, unzipdir, model_description, model_description.coSimulation, "instance")
    yield make
    for instance in reversed(made):
        instance.freeInstance()


@pytest.fixture
def make_model(unzipdir, model_description):
    """Factory for FMU2Model (Model Exchange) instances; freed at teardown."""
    from fmpy.fmi2 import FMU2Model

    make, made = _factory(FMU2Model, unzipdir, model_description, model_description.modelExchange, "model")
    yield make
    for instance in reversed(made):
        instance.freeInstance()
