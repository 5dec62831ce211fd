"""scripts/sweep.py: the parameter study on Dask gives the sequential results bit for bit.

A small design (2 x 2 grid of d_A x c_A, 2 Monte Carlo samples on their own
roads with m_A varied, 1 s per run) runs once in this process and once on a
two-process LocalCluster. The results must be identical bit for bit, each
worker must have extracted the FMU exactly once, and the cluster, its worker
processes and their extractions must be gone afterwards.
"""

import multiprocessing
import os
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "scripts"))

import sweep  # noqa: E402

GRID = ["d_A=1000,2500", "c_A=15000:30000:2"]


@pytest.fixture(scope="module")
def parameters(fmu_path):
    return sweep.read_parameters(fmu_path)


@pytest.fixture(scope="module")
def design(parameters):
    return sweep.make_design(parameters, GRID, samples=2, road_seeds=True, vary=["m_A=0.1"], stop=1.0, step=1e-3)


@pytest.fixture(scope="module")
def sequential(fmu_path, design):
    return sweep.run_sequential(fmu_path, design, progress=False)


def test_design_order_and_values(design):
    runs = design.points()
    assert design.shape == (2, 2) and len(runs) == 8
    assert [(r["point"], r["sample"]) for r in runs] == [(p, s) for p in range(4) for s in range(2)]
    assert [r["grid"] for r in runs[::2]] == [
        {"d_A": 1000.0, "c_A": 15000.0},
        {"d_A": 1000.0, "c_A": 30000.0},
        {"d_A": 2500.0, "c_A": 15000.0},
        {"d_A": 2500.0, "c_A": 30000.0},
    ]
    # Common random numbers: sample k has the same road and mass at every grid point.
    for r in runs:
        assert r["start"]["roadSeed"] == r["sample"] + 1
        assert r["start"]["m_A"] == design.samples[r["sample"]]["m_A"]
        assert r["start"]["roadType"] == 7 and r["start"]["roadClass"] == 2 and r["start"]["v"] == 20.0
    m_a = [s["m_A"] for s in design.samples]
    assert m_a[0] != m_a[1] and all(abs(m / 317.5 - 1.0) <= 0.1 for m in m_a)
    assert design.varied() == ["d_A", "c_A", "roadSeed", "m_A"]


def test_axis_specs_and_errors(parameters):
    assert sweep.parse_axis("d_A=500:3000:6") == ("d_A", (500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0))
    assert sweep.parse_axis("c_A=1e4:4e4:3:log") == ("c_A", (10000.0, 20000.0, 40000.0))
    assert sweep.parse_axis("m_A=250, 300") == ("m_A", (250.0, 300.0))
    default = sweep.make_design(parameters, list(sweep.DEFAULT_GRID))
    assert default.shape == (6, 5) and len(default.points()) == 30
    assert 1500.0 in dict(default.axes)["d_A"] and 22000.0 in dict(default.axes)["c_A"]
    integer = sweep.make_design(parameters, ["roadClass=1,3"])
    assert [r["start"]["roadClass"] for r in integer.points()] == [1, 3]
    assert all(type(r["start"]["roadClass"]) is int for r in integer.points())
    for bad, message in [
        (dict(grid=["nope=1,2"]), "not a Real or Integer parameter"),
        (dict(grid=["roadClass=1.5,2"]), "not an integer"),
        (dict(grid=["d_A=1:2"]), "START:STOP:N"),
        (dict(grid=["d_A=1,1"]), "repeated"),
        (dict(grid=["d_A=1,2", "d_A=3,4"]), "already an axis"),
        (dict(grid=["d_A=1,2"], samples=3), "needs --road-seeds"),
        (dict(grid=["d_A=1,2"], samples=2, vary=["m_A=1.5"]), "fraction"),
        (dict(grid=["roadSeed=1,2"], samples=2, road_seeds=True), "both a grid axis and Monte Carlo"),
    ]:
        with pytest.raises(ValueError, match=message):
            sweep.make_design(parameters, **bad)


def test_sequential_results_are_sensible_and_repeatable(fmu_path, design, sequential):
    values = sequential.values
    assert values.shape == (8, len(sweep.OUTPUTS)) and np.all(np.isfinite(values)) and np.all(values > 0)
    assert len({tuple(row) for row in values}) == 8, "every run differs"
    again = sweep.run_sequential(fmu_path, design, progress=False)
    assert sweep.identical(sequential, again)


def test_dask_local_cluster_matches_sequential_bit_for_bit(fmu_path, design, sequential):
    from distributed import Client

    with sweep.local_cluster(2) as cluster, Client(cluster) as client:
        worker_pids = set(client.run(os.getpid).values())
        assert len(worker_pids) == 2
        distributed = sweep.run_dask(fmu_path, design, client, progress=False, keep_plugin=True)
        workers = distributed.workers
        # Once per worker, not per point: two workers, one extraction each, all 8 runs accounted for.
        assert len(workers) == 2
        assert [info["extractions"] for info in workers.values()] == [1, 1]
        assert sum(info["points"] for info in workers.values()) == 8
        dirs = [pathlib.Path(info["dir"]) for info in workers.values()]
        assert all(d.is_dir() for d in dirs) and len(set(dirs)) == 2
        # A second study on the same cluster keeps the extraction (same FMU, idempotent plugin).
        again = sweep.run_dask(fmu_path, design, client, progress=False)
        assert [info["extractions"] for info in again.workers.values()] == [1, 1]
        assert sum(info["points"] for info in again.workers.values()) == 16

    assert sweep.identical(sequential, distributed), np.argwhere(sequential.values != distributed.values)
    assert sweep.identical(sequential, again)
    assert distributed.values.view(np.uint64).tolist() == sequential.values.view(np.uint64).tolist()
    # Clean-up: unregistering the plugin removed the extractions, closing the cluster its processes.
    assert not any(d.exists() for d in dirs)
    assert multiprocessing.active_children() == []
    import psutil

    assert not [pid for pid in worker_pids if psutil.pid_exists(pid) and psutil.Process(pid).status() != "zombie"]


def test_outputs_round_trip(fmu_path, sequential, tmp_path):
    written = sweep.write_outputs(tmp_path, fmu_path, sequential)
    assert {p.name for p in written} == {"sweep.csv", "sweep.parquet", "sweep.json", "carpet.png"}
    table = sweep.read_csv(tmp_path / "sweep.csv")
    assert list(table) == ["point", "sample", "d_A", "c_A", "roadSeed", "m_A", *sweep.OUTPUTS]
    for j, name in enumerate(sweep.OUTPUTS):
        assert np.array_equal(np.array(table[name]), sequential.values[:, j]), name

    import pyarrow.parquet as pq

    parquet = pq.read_table(tmp_path / "sweep.parquet").to_pydict()
    assert list(parquet) == list(table)
    for j, name in enumerate(sweep.OUTPUTS):
        assert np.array_equal(np.array(parquet[name]), sequential.values[:, j]), name
    assert (tmp_path / "carpet.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
