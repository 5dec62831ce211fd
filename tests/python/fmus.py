"""The FMUs of fmus.toml, the workspace's one list of them, for the tests.

`ENTRIES` are its [[fmu]] tables as dicts (name, crate, model_description,
fmi; a variant: name, variant_of, starts); `PACKAGED` those `cargo xtask fmu`
writes (variants are configurations of another entry's FMU, not FMUs of
their own). The packaged FMU `name` is $<NAME>_FMU (`cargo xtask test` sets
it), else target/fmu/<name>.fmu; its FMI 3.0 FMU is fmi3/<name>.fmu beside it.
"""

import os
import pathlib
import tomllib

REPO = pathlib.Path(__file__).resolve().parents[2]

with open(REPO / "fmus.toml", "rb") as _file:
    ENTRIES = tomllib.load(_file)["fmu"]
PACKAGED = [entry for entry in ENTRIES if "variant_of" not in entry]
_BY_NAME = {entry["name"]: entry for entry in PACKAGED}


def names(version="2.0"):
    """The packaged FMUs with an FMU of FMI `version` ("2.0" or "3.0"), in manifest order."""
    return [entry["name"] for entry in PACKAGED if version in entry["fmi"]]


def fmu_env(name):
    """The environment variable naming the packaged FMI 2.0 FMU `name`."""
    return f"{name.upper()}_FMU"


def fmu_file(name, version="2.0"):
    """The path of the packaged FMU `name` of FMI `version` (which need not exist yet)."""
    entry = _BY_NAME.get(name)
    if entry is None or version not in entry["fmi"]:
        raise KeyError(f"fmus.toml lists no FMI {version} FMU {name!r}")
    value = os.environ.get(fmu_env(name))
    path = pathlib.Path(value).resolve() if value else REPO / "target" / "fmu" / f"{name}.fmu"
    return path if version == "2.0" else path.parent / "fmi3" / f"{name}.fmu"
