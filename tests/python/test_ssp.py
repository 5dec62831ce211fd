"""The SSP 1.0 systems of `cargo xtask ssp` (target/ssp/; ActiveSuspensionFMI3 and
FullVehicleFMI3 are ActiveSuspension and FullVehicle with the FMI 3.0 FMUs), checked against the
SSP schemas and run by four real co-simulation masters installed from PyPI
(fmpy's SSP simulation, OSP libcosimpy, ecospy, an FMU Container built by
fmu_manipulation_toolbox and run by fmpy).

`cargo xtask test` writes target/ssp/ before pytest runs and passes its path as
$QUARTERCAR_SSP (default <repo>/target/ssp); nothing here builds it.
Drivers and the monolithic reference: scripts/ssp_masters.py.
"""

import hashlib
import pathlib
import sys
import zipfile

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "scripts"))

import ssp_masters as sm  # noqa: E402

FULL_SYSTEMS = ["FullVehicle", "FullVehicleFMI3", "ActiveFullVehicle", "FullVehicleBump"]
SYSTEMS = ["ActiveSuspension", "ActiveSuspensionFMI3", "HalfCarHeave", *FULL_SYSTEMS]
# Each FMI 3.0 system, the FMI 2.0 system it repeats, and its FMUs.
FMI3_SYSTEMS = {
    "ActiveSuspensionFMI3": ("ActiveSuspension", ["resources/QuarterCar.fmu", "resources/Skyhook.fmu"]),
    "FullVehicleFMI3": ("FullVehicle", ["resources/Body.fmu", "resources/QuarterCar.fmu"]),
}
MASTERS = list(sm.MASTERS)
# ActiveSuspensionFMI3 (the same system with the FMI 3.0 FMUs), master by master:
# ecos and the FMU Container import FMI 3.0; fmpy's SSP simulation and libcosim do not.
FMI3_MASTERS = ["ecos", "container"]
FMI3_REFUSED = {
    "fmpy": "fmpy.ssp.simulation instantiates every component as FMU2Slave (FMI 1.0 or 2.0 only)",
    "libcosim": "libcosim (libcosimpy 0.0.6) imports FMI 1.0 and 2.0 only: 'Unsupported FMI version'",
}
# The RMS comparison runs at h = 0.25 ms: the coupling delay costs
# reduction in proportion to h (measured: 12.6 % of the predicted reduction
# at 2 ms, 6.3 % at 1 ms, 3.1 % at 0.5 ms, 1.6 % at 0.25 ms).
RMS_H = 2.5e-4


@pytest.fixture(scope="module")
def ssp_dir():
    missing = [n for n in SYSTEMS if not sm.ssp_path(n).is_file()]
    if missing:
        pytest.fail(
            f"SSP archives missing in {sm.SSP_DIR}: {', '.join(m + '.ssp' for m in missing)}; "
            "run `cargo xtask ssp` (`cargo xtask test` does it before pytest)",
            pytrace=False,
        )
    return sm.SSP_DIR


def master_available(name):
    """Import the master's package, failing with the reason if it cannot load here."""
    try:
        if name == "fmpy":
            import fmpy.ssp.simulation  # noqa: F401
        elif name == "libcosim":
            import libcosimpy.CosimExecution  # noqa: F401
        elif name == "ecos":
            import ecospy  # noqa: F401
        elif name == "container":
            import fmu_manipulation_toolbox.assembly  # noqa: F401
    except OSError as e:
        hint = " (ecospy needs Debian's libtbb12: apt-get install -y libtbb12)" if "tbb" in str(e) else ""
        pytest.fail(f"master {name} cannot load: {e}{hint}", pytrace=False)
    except ImportError as e:
        pytest.fail(f"master {name} is not installed: {e}; see tests/python/requirements.txt", pytrace=False)


# ---------------------------------------------------------------------------
# The files


def schema(name):
    from lxml import etree
    import fmpy

    path = pathlib.Path(fmpy.__file__).parent / "ssp" / "schema" / name
    return etree.XMLSchema(etree.parse(str(path)))


@pytest.mark.parametrize("system", SYSTEMS)
def test_ssd_and_ssv_files_validate_against_the_ssp_1_0_schemas(ssp_dir, system):
    from lxml import etree

    ssd_schema = schema("SystemStructureDescription.xsd")
    ssv_schema = schema("SystemStructureParameterValues.xsd")
    with zipfile.ZipFile(sm.ssp_path(system)) as z:
        names = z.namelist()
        ssd = etree.fromstring(z.read("SystemStructure.ssd"))
        assert ssd_schema.validate(ssd), ssd_schema.error_log
        assert ssd.get("version") == "1.0"
        sources = [c.get("source") for c in ssd.iterfind(".//ssd:Component", sm.NS)]
        bindings = [b.get("source") for b in ssd.iterfind(".//ssd:ParameterBinding", sm.NS)]
        assert sources and all(s in names for s in sources), (sources, names)
        assert len(bindings) == len(sources) and all(b in names for b in bindings), (bindings, names)
        for b in bindings:
            ssv = etree.fromstring(z.read(b))
            assert ssv_schema.validate(ssv), (b, ssv_schema.error_log)
        # the unpacked tree next to the archive holds the same files
        for n in names:
            assert (ssp_dir / system / n).read_bytes() == z.read(n), n


@pytest.mark.parametrize("system", SYSTEMS)
def test_embedded_fmus_are_the_packaged_ones(ssp_dir, system, fmu_path):
    digest = lambda data: hashlib.sha256(data).hexdigest()  # noqa: E731
    with zipfile.ZipFile(sm.ssp_path(system)) as z:
        packaged_dir = pathlib.Path(fmu_path).parent / ("fmi3" if system.endswith("FMI3") else "")
        for n in z.namelist():
            if n.endswith(".fmu"):
                packaged = packaged_dir / pathlib.Path(n).name
                assert digest(z.read(n)) == digest(packaged.read_bytes()), n


def test_parameter_sets(ssp_dir):
    active = {c: (src, p) for c, src, p in sm.read_system(sm.ssp_path("ActiveSuspension"))}
    car_src, car = active["car"]
    assert car_src == "resources/QuarterCar.fmu" and active["controller"][0] == "resources/Skyhook.fmu"
    assert (car["roadType"], car["roadClass"], car["v"]) == (7, 2, 20.0)
    assert active["controller"][1] == {"c_sky": 2000.0, "F_max": 0.0}
    assert sm.car_params(**car) == sm.car_params(), "ActiveSuspension's car is the default quarter car"

    half = {c: p for c, _, p in sm.read_system(sm.ssp_path("HalfCarHeave"))}
    front, rear = half["front"], half["rear"]
    assert front["roadStart"] == 0.0 and rear["roadStart"] == pytest.approx(2.7 / 20.0, abs=0.0)
    assert front["m_A"] != rear["m_A"] and front["c_A"] != rear["c_A"]
    same_road = ["roadType", "roadClass", "w", "v", "roadSeed"]
    assert [front[k] for k in same_road] == [rear[k] for k in same_road] == [7, 2, 2.0, 20.0, 1]


def test_python_road_is_the_fmus_road(ssp_dir, fmu_path):
    """The reference's ISO 8608 profile (re-implemented from road.rs) is the FMU's."""
    from fmpy import simulate_fmu

    p = sm.car_params()
    r = simulate_fmu(fmu_path, stop_time=1.0, output_interval=1e-3, step_size=1e-3,
                     start_values={k: p[k] for k in ("roadType", "roadClass", "v")}, output=["y_road", "y_A"])
    assert np.max(np.abs(r["y_road"] - sm.road_profile(r["time"], p))) < 1e-13
    X, _, _ = sm.Monolithic(p, c_sky=0.0).solve(r["time"])
    assert np.max(np.abs(r["y_A"] - X[:, 0])) < 1e-12


# ---------------------------------------------------------------------------
# The masters


@pytest.fixture(scope="module")
def rms_reference():
    """Monolithic RMS a_A (active, passive) on the RMS_H samples, computed once."""
    p, c_sky = sm.active_car()
    t = np.arange(int(round(sm.RMS_T / RMS_H)) + 1) * RMS_H
    return {label: sm.trapz_rms(t, sm.Monolithic(p, c).solve(t)[2]) for label, c in (("active", c_sky), ("passive", 0.0))}


@pytest.mark.parametrize("master", MASTERS)
def test_skyhook_reduces_rms_body_acceleration_as_predicted(ssp_dir, master, rms_reference):
    master_available(master)
    ssp = sm.ssp_path("ActiveSuspension")
    sig = ["car.rmsBodyAcceleration"]
    active = sm.MASTERS[master](ssp, RMS_H, sm.RMS_T, sig)["car.rmsBodyAcceleration"][-1]
    passive = sm.MASTERS[master](ssp, RMS_H, sm.RMS_T, sig, {"controller.c_sky": 0.0})["car.rmsBodyAcceleration"][-1]
    mono = rms_reference
    # with c_sky = 0 the loop carries F_A = 0 and the car is exact
    assert passive == pytest.approx(mono["passive"], rel=1e-9), (passive, mono)
    assert active == pytest.approx(mono["active"], rel=0.02), (active, mono)
    reduction, predicted = 1.0 - active / passive, 1.0 - mono["active"] / mono["passive"]
    assert 0.08 < predicted < 0.15, predicted
    assert reduction == pytest.approx(predicted, rel=0.02), (reduction, predicted)


@pytest.mark.parametrize("master", MASTERS)
def test_cosimulation_error_is_first_order_in_the_step(ssp_dir, master):
    master_available(master)
    errors, orders = sm.convergence(master)
    assert all(0.9 < p < 1.1 for p in orders), (errors, orders)
    assert errors[-1] < 2e-3 * 0.02, errors  # 0.2 % of the ~2 cm body motion at h = 0.5 ms


@pytest.mark.parametrize("master", MASTERS)
def test_half_car_instances_take_their_own_parameter_sets(ssp_dir, master):
    master_available(master)
    r = sm.half_car(master)
    # no coupling: each car is its own exact, passive quarter car on its road
    for c in ("front", "rear"):
        assert r[f"{c}_road_err"] < 1e-12, r
        assert r[f"{c}_y_A_err"] < 1e-12, r
    assert r["delay_err"] < 1e-12 and r["rear_before_start"] == 0.0, r
    assert abs(r["front_y_A_max"] - r["rear_y_A_max"]) > 1e-4, r


# ---------------------------------------------------------------------------
# ActiveSuspension with the FMI 3.0 FMUs

# The binaries/ folders of the FMI 3.0 FMUs (xtask/src/platforms.rs).
FMI3_TUPLES = {"x86_64-linux", "x86_64-windows", "aarch64-linux"}


@pytest.mark.parametrize("system", list(FMI3_SYSTEMS))
def test_the_fmi3_system_holds_only_fmi3_fmus(ssp_dir, system):
    """Every component of an FMI 3.0 system is an FMI 3.0 FMU with no FMI 2.0
    binary, so a master that runs it imports FMI 3.0; the system and its
    parameter sets are its FMI 2.0 system's."""
    from lxml import etree
    import io

    twin, expected = FMI3_SYSTEMS[system]
    with zipfile.ZipFile(sm.ssp_path(system)) as z:
        fmus = [n for n in z.namelist() if n.endswith(".fmu")]
        assert sorted(fmus) == expected, fmus
        for n in fmus:
            with zipfile.ZipFile(io.BytesIO(z.read(n))) as f:
                md = etree.fromstring(f.read("modelDescription.xml"))
                assert md.get("fmiVersion") == "3.0", n
                binaries = {p.split("/")[1] for p in f.namelist() if p.startswith("binaries/") and p.count("/") > 1}
                # FMI 3.0 platform tuples only (docs/platforms.md), the host's among them.
                assert "x86_64-linux" in binaries and binaries <= FMI3_TUPLES, (n, binaries)
    assert sm.read_system(sm.ssp_path(system)) == sm.read_system(sm.ssp_path(twin))


@pytest.mark.parametrize("master", FMI3_MASTERS)
def test_the_fmi3_active_suspension_gives_the_fmi2_systems_results(ssp_dir, master):
    """The same master on the FMI 3.0 and the FMI 2.0 system: bit-identical
    signals, with the controller on and off (so every check of the FMI 2.0
    system above holds for the FMI 3.0 one)."""
    master_available(master)
    sig = ["car.y_A", "car.a_A", "car.rmsBodyAcceleration", "controller.F_A"]
    for overrides in (None, {"controller.c_sky": 0.0}):
        three = sm.MASTERS[master](sm.ssp_path("ActiveSuspensionFMI3"), 1e-3, 1.0, sig, overrides)
        two = sm.MASTERS[master](sm.ssp_path("ActiveSuspension"), 1e-3, 1.0, sig, overrides)
        for s in sig:
            assert np.array_equal(three[s], two[s]), (master, overrides, s)
        assert np.max(np.abs(three["car.y_A"])) > 1e-3, "the car moves"
        if overrides is None:
            assert np.max(np.abs(three["controller.F_A"])) > 1.0, "the controller acts"
        else:
            assert np.all(three["controller.F_A"] == 0.0)


def test_the_container_embeds_the_fmi3_fmus(ssp_dir, tmp_path):
    """The FMU Container (itself an FMI 2.0 FMU) embeds the two FMI 3.0 FMUs
    as they are, with their FMI 3.0 binaries: it runs them through FMI 3.0."""
    master_available("container")
    fmu = sm.build_container(sm.ssp_path("ActiveSuspensionFMI3"), 1e-3, ["car.y_A"], workdir=tmp_path)
    from lxml import etree

    with zipfile.ZipFile(fmu) as z:
        names = z.namelist()
        inner = [n for n in names if n.count("/") == 2 and n.startswith("resources/") and n.endswith("/modelDescription.xml")]
        versions = {n: etree.fromstring(z.read(n)).get("fmiVersion") for n in inner}
        binaries = sorted(n.split("/", 2)[2] for n in names if n.startswith("resources/") and "/binaries/" in n)
    assert len(versions) == 2 and set(versions.values()) == {"3.0"}, versions
    assert {"binaries/x86_64-linux/QuarterCar.so", "binaries/x86_64-linux/Skyhook.so"} <= set(binaries), binaries
    assert {b.split("/")[1] for b in binaries} <= FMI3_TUPLES, binaries


@pytest.mark.parametrize("master", list(FMI3_REFUSED))
def test_masters_without_fmi3_refuse_the_fmi3_system(ssp_dir, master):
    """fmpy's SSP simulation and libcosim cannot import FMI 3.0: each refuses
    the system with its reason (see FMI3_REFUSED), not with a wrong result."""
    master_available(master)
    ssp = sm.ssp_path("ActiveSuspensionFMI3")
    if master == "fmpy":
        with pytest.raises(Exception, match=r"Cannot find shared library .*binaries/linux64/"):
            sm.run_fmpy(ssp, 1e-3, 0.01, ["car.y_A"])
    else:
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy._internal import get_last_error_message

        with pytest.raises(AssertionError):
            CosimExecution.from_ssp_file(str(ssp), step_size=1_000_000)
        assert "Unsupported FMI version" in get_last_error_message()


# The full vehicle: Body.fmu and four bodyExternal corners


def test_full_vehicle_parameter_sets(ssp_dir):
    """Body and corners are the 7-DOF reference's data; left and right roads
    differ, each rear road is its front road delayed by (l_f + l_r)/v."""
    fvr = sm.fvr
    for name in FULL_SYSTEMS:
        comps = {c: (src, p) for c, src, p in sm.read_system(sm.ssp_path(name))}
        assert comps["body"] == ("resources/Body.fmu", fvr.BODY), name
        delay = (fvr.BODY["l_f"] + fvr.BODY["l_r"]) / 20.0
        for c, ref in zip(fvr.CORNERS, fvr.corners()):
            if name == "ActiveFullVehicle" and c == sm.ACTIVE_CORNER:
                ref = dict(ref, d_R=sm.ACTIVE_CORNER_D_R)
            src, p = comps[c]
            assert src == "resources/QuarterCar.fmu" and p["bodyExternal"] is True, (name, c)
            assert {k: p[k] for k in ref} == ref, (name, c)
            assert p["roadStart"] == pytest.approx(comps[c[0].replace("R", "F") + c[1]][1]["roadStart"] + (delay if c[0] == "R" else 0.0), abs=1e-15)
        if name != "FullVehicleBump":
            assert comps["FL"][1]["roadSeed"] == comps["RL"][1]["roadSeed"] != comps["FR"][1]["roadSeed"] == comps["RR"][1]["roadSeed"]
        else:
            assert comps["FL"][1]["roadType"] == comps["RL"][1]["roadType"] == 4 and comps["FR"][1]["roadType"] == 0
    skyhooks = [c for c, src, _ in sm.read_system(sm.ssp_path("ActiveFullVehicle")) if src == "resources/Skyhook.fmu"]
    assert sorted(skyhooks) == [f"sky_{c}" for c in sorted(fvr.CORNERS)]
    # One corner with a tyre damper and a force limit, the others without.
    assert sm.full_vehicle_skyhooks("ActiveFullVehicle") == [
        {"c_sky": 2000.0, "F_max": sm.ACTIVE_CORNER_F_MAX if c == sm.ACTIVE_CORNER else 0.0} for c in fvr.CORNERS
    ]
    assert sm.ACTIVE_CORNER_D_R > 0.0 and sm.ACTIVE_CORNER_F_MAX > 0.0


def test_full_vehicle_reference_road_excites_heave_pitch_and_roll(ssp_dir):
    """The bump road of the convergence test moves all three body coordinates."""
    _, q, _ = sm.full_vehicle_reference("FullVehicleBump", 5e-4, sm.FULL_T)
    peaks = np.max(np.abs(q[:, :3]), axis=0)
    assert np.all(peaks > [2e-3, 2e-3, 2e-3]), peaks


# Observed order of the error per halving of h: the masters couple the FMUs
# with a one-step delay (Jacobi or Gauss-Seidel on held inputs), a first-order
# scheme, so each halving must at least nearly halve the error (order >= 0.8;
# the exact corner and body steps add no error of their own).
MIN_ORDER = 0.8


@pytest.mark.parametrize("master", MASTERS)
def test_full_vehicle_converges_to_the_7dof_reference(ssp_dir, master):
    master_available(master)
    errors, orders, peaks = sm.full_convergence(master)
    print(f"{master}: errors {errors}, orders {orders}, peaks {peaks}")
    for m in sm.FULL_MOTIONS:
        assert all(p >= MIN_ORDER for p in orders[m]), (m, errors[m], orders[m])
        # at h = 0.5 ms within 2 % of the motion's peak
        assert errors[m][-1] < 0.02 * peaks[m], (m, errors[m], peaks[m])


@pytest.mark.parametrize("master", MASTERS)
def test_full_vehicle_rms_accelerations_match_the_7dof_reference(ssp_dir, master):
    master_available(master)
    got, want = sm.full_rms(master)
    print(f"{master}: RMS at h = {sm.FULL_RMS_H}: {got} vs {want}")
    for m in sm.FULL_MOTIONS:
        assert got[m] == pytest.approx(want[m], rel=0.02), (m, got, want)


# ActiveFullVehicle: a Skyhook per corner, the front-left corner with a tyre
# damper (d_R > 0) and its force limited (F_max > 0)

# The masters that run ActiveFullVehicle (13 FMUs, four step sizes): the two
# system-level masters; fmpy's SSP simulation and the FMU Container run the
# same components in FullVehicle and the Skyhook in ActiveSuspension above.
ACTIVE_MASTERS = ["libcosim", "ecos"]


@pytest.fixture(scope="module")
def active_reference(ssp_dir):
    """The 7-DOF reference of ActiveFullVehicle on the convergence grid."""
    return sm.full_vehicle_reference("ActiveFullVehicle", min(sm.STEPS) / sm.FULL_REF_DIVISIONS, sm.FULL_T)


def test_the_active_full_vehicle_saturates_part_of_the_time(active_reference):
    """The case checks the limit: in the reference the limited actuator sits at
    ±F_max for a good part of the run and leaves it again, many times."""
    _, _, _, force, switches = active_reference
    k = sm.fvr.CORNERS.index(sm.ACTIVE_CORNER)
    at_limit = np.mean(np.abs(force[:, k]) >= sm.ACTIVE_CORNER_F_MAX * (1 - 1e-12))
    assert 0.2 < at_limit < 0.8, at_limit
    assert len([s for s in switches if k in s[1]]) >= 10, switches
    # the unlimited corners are never clipped
    assert all(s[1] == [k] for s in switches), switches


@pytest.mark.parametrize("master", ACTIVE_MASTERS)
def test_active_full_vehicle_converges_to_the_7dof_reference(ssp_dir, master, active_reference):
    """Error and order as for FullVehicle: each halving of h at least nearly
    halves the error (order >= MIN_ORDER) in heave, pitch, roll and the
    limited corner's wheel displacement, the error
    at 0.5 ms is below 2 % of the motion's peak, the RMS accelerations within
    2 %. The reference is exact (clipping located in time), so a model
    difference (d_R, F_max, the clipping) would stop the error falling with h."""
    master_available(master)
    r = sm.full_active(master)
    print(f"{master}: errors {r['errors']}, orders {r['orders']}, peaks {r['peaks']}, rms {r['rms']}")
    assert len(r["errors"]) == 4  # heave, pitch, roll and the limited corner's wheel
    for s, e in r["errors"].items():
        assert all(p >= MIN_ORDER for p in r["orders"][s]), (s, e, r["orders"][s])
        assert e[-1] < 0.02 * r["peaks"][s], (s, e, r["peaks"][s])
    for m in sm.FULL_MOTIONS:
        got, want = r["rms"][m]
        assert got == pytest.approx(want, rel=0.02), (m, got, want)
    # The co-simulated Skyhook clips at F_max as the reference does.
    f = np.abs(r["force"])
    assert np.max(f) == sm.ACTIVE_CORNER_F_MAX, np.max(f)
    at_limit, ref_at_limit = np.mean(f == sm.ACTIVE_CORNER_F_MAX), np.mean(np.abs(r["reference_force"]) >= sm.ACTIVE_CORNER_F_MAX * (1 - 1e-12))
    assert at_limit == pytest.approx(ref_at_limit, abs=0.02), (at_limit, ref_at_limit)


# FullVehicleFMI3: the full vehicle with the FMI 3.0 Body and corners


@pytest.mark.parametrize("master", FMI3_MASTERS)
def test_full_vehicle_fmi3_matches_the_7dof_reference_and_the_fmi2_system(ssp_dir, master):
    """The masters that import FMI 3.0 run FullVehicleFMI3: its RMS heave,
    pitch and roll accelerations are the 7-DOF reference's within 2 %, as
    FullVehicle's are, and every signal is FullVehicle's in the same master,
    bit for bit."""
    master_available(master)
    signals = [f"body.{m}" for m in sm.FULL_MOTIONS] + [f"body.{m}Acc" for m in sm.FULL_MOTIONS] + ["FL.F_B", "RR.F_B"]
    three = sm.MASTERS[master](sm.ssp_path("FullVehicleFMI3"), sm.FULL_RMS_H, sm.FULL_RMS_T, signals)
    got, want = sm.full_rms(master, system="FullVehicleFMI3", result=three)
    print(f"{master}: FMI 3.0 RMS at h = {sm.FULL_RMS_H}: {got} vs {want}")
    for m in sm.FULL_MOTIONS:
        assert got[m] == pytest.approx(want[m], rel=0.02), (m, got, want)
    two = sm.MASTERS[master](sm.ssp_path("FullVehicle"), sm.FULL_RMS_H, sm.FULL_RMS_T, signals)
    for s in signals:
        assert np.array_equal(three[s], two[s]), (master, s)
    assert np.max(np.abs(three["body.heave"])) > 1e-3, "the body moves"
