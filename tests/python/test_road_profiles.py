"""Built-in road profiles (roadType 1..7) through fmpy.simulate_fmu (Co-Simulation).

Deterministic profiles (step, ramp, half-sine bump, haversine bump, pothole,
sine): y_road against the closed form, the car's response against exact
references (an augmented matrix exponential that generates the road's
sinusoids with an oscillator, cut at the breakpoints; the seed report's closed
forms; the first-order-hold discretization for the ramp) and step-size
independence. ISO 8608: the spectrum of a long profile against Gd(n), its
RMS, the class ladder, and its determinism (seed, fmi2Reset, FMU state).

The feature starts at roadStart = 0.1234 s and lasts roadLength / v = 0.5 m /
10 m/s = 0.05 s: neither breakpoint (0.1234 s, 0.1734 s) is a communication
point at 1e-3 s or 1e-2 s, so they fall inside steps, which the FMU splits.
"""

import cmath
import functools
import math

import numpy as np
import pytest
import scipy.signal
from fmpy import simulate_fmu
from fmu_driver import cs_run
from quartercar_reference import (
    OUTPUTS,
    ROAD_TYPES,
    SEED,
    VR,
    params,
    road_pieces,
    road_profile,
    seed_constants,
    seed_ramp,
    seed_step,
    simulate_ramp,
    simulate_road,
)

FEATURE = {"roadHeight": 0.05, "roadLength": 0.5, "roadStart": 0.1234, "v": 10.0, "roadFrequency": 3.0}
DETERMINISTIC = ["step", "ramp", "half-sine", "haversine", "pothole", "sine"]
CARS = {
    "default": {},
    # tyre damping: the road rate der(y_road) enters the wheel and the tyre force
    "tyre_damping": {"d_R": 40.0},
    "seed_body_fixed": dict(SEED),
}
T_END = 2.0
INTERVALS = (1e-3, 1e-2)


def _shape(feature):
    """The feature's parameters in the order the reference functions take them."""
    return tuple(feature[k] for k in ("roadHeight", "roadLength", "roadStart", "v", "roadFrequency"))


def profile(kind, t, feature=FEATURE):
    return road_profile(kind, t, *_shape(feature))


def pieces(kind, feature=FEATURE):
    return road_pieces(kind, *_shape(feature))


@functools.lru_cache(maxsize=None)
def _run(fmu_path, kind, car, interval, stop_time=T_END, extra=()):
    start_values = {**CARS[car], "roadType": ROAD_TYPES[kind], **FEATURE, **dict(extra)}
    return cs_run(fmu_path, start_values, interval, stop_time)


@pytest.fixture
def run(fmu_path):
    return functools.partial(_run, fmu_path)


def columns(res, names=OUTPUTS):
    return np.column_stack([res[n] for n in names])


def assert_close_per_output(Y, Y_ref, rtol, label, names=OUTPUTS, atol=1e-15):
    """|Y - Y_ref| <= rtol * max|Y_ref| + atol per output column."""
    problems = []
    for j, name in enumerate(names):
        scale = np.max(np.abs(Y_ref[:, j]))
        err = np.abs(Y[:, j] - Y_ref[:, j])
        k = int(np.argmax(err))
        if not err[k] <= rtol * scale + atol:
            problems.append(f"{name}: |err| {err[k]:.3e} at row {k} > {rtol:g} x {scale:.3e}")
    assert not problems, f"{label}\n" + "\n".join(problems)


# --------------------------------------------------------------------------
# Deterministic profiles


@pytest.mark.parametrize("interval", INTERVALS)
@pytest.mark.parametrize("kind", DETERMINISTIC)
def test_y_road_is_the_closed_form_profile(run, kind, interval):
    res = run(kind, "default", interval)
    t = res["time"]
    n = int(round(T_END / interval))
    np.testing.assert_array_equal(t, np.arange(n + 1) * interval)
    y, _ = profile(kind, t)
    # The FMU evaluates the same closed forms with its phase folded into the
    # sine's argument (sin(w t + phi - w t0) instead of sin(w (t - t0))): the
    # argument differs by a few eps * w * t <= 1e-13 rad, so values by ~1e-14
    # of the height. 1e-12 x height.
    np.testing.assert_allclose(res["y_road"], y, rtol=0, atol=1e-12 * FEATURE["roadHeight"])
    # the feature is there (not a comparison of zeros): at 1e-3 s the samples
    # reach the height to within the discretization of the peak
    height = FEATURE["roadHeight"]
    extreme = np.max(np.abs(res["y_road"]))
    assert extreme <= height * (1 + 1e-12)
    if interval == 1e-3:
        assert extreme > 0.95 * height, extreme
    # y_S stays 0: the profile is added inside the FMU
    assert res["y_road"][0] == 0.0


@pytest.mark.parametrize("car", ["default", "tyre_damping"])
@pytest.mark.parametrize("kind", DETERMINISTIC)
def test_response_matches_exact_augmented_reference(run, kind, car):
    res = run(kind, car, 1e-3)
    t = res["time"]
    X, Y_ref, road = simulate_road(params(**CARS[car]), pieces(kind), t)
    # Both sides are exact (the reference: one expm per sub-interval of a
    # 6..8-state augmented system; the FMU: its exponential plus particular
    # solutions): only round-off differs, measured <= 4e-14 of each output's
    # largest magnitude over 2000 steps. 1e-10 relative leaves 3 orders of margin
    # and is far below any approximation (a zero-order hold of the road would
    # be off by ~1e-2 relative at this step).
    assert_close_per_output(columns(res), Y_ref, 1e-10, f"{kind} / {car}")
    # the reference's own road is the closed form
    np.testing.assert_allclose(road, profile(kind, t)[0], rtol=0, atol=1e-15)
    assert np.max(np.abs(res["y_A"])) > 1e-3 and np.max(np.abs(res["y_R"])) > 1e-2


def seed_sine_closed_form(t, height, freq, start):
    """Seed wheel m y'' + d y' + c y = c_R r(t), r = H sin(w (t - t0)) from t0,
    at rest before: y = H Im(G e^{jw tau}) + e^{-sigma tau}(alpha cos wd tau +
    beta sin wd tau), the homogeneous part cancelling the particular solution's
    initial value and slope."""
    p = params(**SEED)
    m, d, c, sigma, wd, wn2 = seed_constants(p)
    w = 2.0 * math.pi * freq
    G = (p["c_R"] / m) / (c / m - w**2 + 1j * w * d / m)
    tau = np.maximum(np.asarray(t, dtype=float) - start, 0.0)
    on = np.asarray(t) >= start
    yp0, vp0 = height * G.imag, height * w * G.real
    alpha = -yp0
    beta = (-vp0 + sigma * alpha) / wd
    e = np.exp(-sigma * tau)
    cos, sin = np.cos(wd * tau), np.sin(wd * tau)
    y = height * (G * np.exp(1j * w * tau)).imag + e * (alpha * cos + beta * sin)
    transient_rate = (-sigma * alpha + wd * beta) * cos - (sigma * beta + wd * alpha) * sin
    v = height * w * (G * np.exp(1j * w * tau)).real + e * transient_rate
    return np.where(on, y, 0.0), np.where(on, v, 0.0), G


@pytest.mark.parametrize("interval", INTERVALS)
@pytest.mark.parametrize("kind", ["step", "ramp", "pothole", "sine"])
def test_seed_wheel_matches_closed_forms(run, kind, interval):
    """The seed report's wheel (body fixed) under the profiles, against closed
    forms: a step is seed_step shifted to t0; a pothole the difference of two
    shifted steps of -H; a ramp the difference of two shifted seed_ramps
    (superposition: the model is linear and time-invariant, d_R = 0); the sine
    the closed form with its transient."""
    res = run(kind, "seed_body_fixed", interval)
    t = res["time"]
    H, t0 = FEATURE["roadHeight"], FEATURE["roadStart"]
    t1 = t0 + FEATURE["roadLength"] / FEATURE["v"]

    def shifted(fn, ts, *args):
        y, v = fn(np.maximum(t - ts, 0.0), *args)[:2]
        return np.where(t >= ts, y, 0.0), np.where(t >= ts, v, 0.0)

    if kind == "step":
        y, v = shifted(seed_step, t0, H)
    elif kind == "pothole":
        (ya, va), (yb, vb) = shifted(seed_step, t0, -H), shifted(seed_step, t1, -H)
        y, v = ya - yb, va - vb
    elif kind == "ramp":
        k = H * FEATURE["v"] / FEATURE["roadLength"]
        (ya, va), (yb, vb) = shifted(seed_ramp, t0, k), shifted(seed_ramp, t1, k)
        y, v = ya - yb, va - vb
    else:
        y, v, _ = seed_sine_closed_form(t, H, FEATURE["roadFrequency"], t0)
    # Closed form vs exact stepping: round-off only (~1e-15 relative per step,
    # a stable system). 1e-10 of the response's magnitude (the superpositions
    # subtract two responses of the same size: no loss beyond that).
    scale_y, scale_v = np.max(np.abs(y)), np.max(np.abs(v))
    np.testing.assert_allclose(res["y_R"], y, rtol=0, atol=1e-10 * scale_y)
    np.testing.assert_allclose(res["v_R"], v, rtol=0, atol=1e-10 * scale_v)
    assert scale_y > 0.01
    for name in ("y_A", "v_A", "a_A"):
        assert np.all(res[name] == 0.0), name


@pytest.mark.parametrize("interval", INTERVALS)
def test_ramp_matches_first_order_hold_reference(run, interval):
    """The ramp profile is piecewise linear: the exact first-order-hold
    discretization (quartercar_reference.simulate_ramp, one expm of the
    [A B E; 0 0 I; 0 0 0] system per sub-step) on a grid cut at the two
    breakpoints gives the exact answer, here with tyre damping so that the
    ramp's rate matters."""
    res = run("ramp", "tyre_damping", interval)
    t = res["time"]
    t0 = FEATURE["roadStart"]
    t1 = t0 + FEATURE["roadLength"] / FEATURE["v"]
    grid = np.unique(np.concatenate([t, [t0, t1]]))
    values, slopes = profile("ramp", grid)
    # each sub-step [g_k, g_k+1] starts at values[k] with the slope of the piece it lies on
    mid_slopes = profile("ramp", 0.5 * (grid[:-1] + grid[1:]))[1]
    u = np.column_stack([values[:-1], np.zeros(len(grid) - 1)])
    du = np.column_stack([mid_slopes, np.zeros(len(grid) - 1)])
    X, Y = simulate_ramp(params(**CARS["tyre_damping"]), grid, u, du)
    keep = np.searchsorted(grid, t)
    assert np.array_equal(grid[keep], t)
    # Exact vs exact: round-off only; 1e-10 of each output's scale as above.
    assert_close_per_output(columns(res), Y[keep], 1e-10, f"ramp FOH, interval {interval}")


@pytest.mark.parametrize("interval", INTERVALS)
@pytest.mark.parametrize("omega", [50.0, 100.0])
def test_sine_steady_state_is_G_jw_without_hold_lag(fmu_path, omega, interval):
    """Seed wheel on the built-in sine: in steady state y_R = H |G| sin(w t +
    arg G) with G(jw) of the continuous model - the FMU integrates the sine
    itself, so there is no zero-order-hold lag (a held input sampled at h would
    lag by w h / 2 = 0.025 .. 0.5 rad here, and lose (w h)^2/24 of amplitude)."""
    H = 0.01
    res = simulate_fmu(
        fmu_path,
        fmi_type="CoSimulation",
        start_values={**SEED, "roadType": ROAD_TYPES["sine"], "roadHeight": H, "roadFrequency": omega / (2 * math.pi)},
        output_interval=interval,
        stop_time=4.0,
        output=["y_R", "y_road"],
    )
    t, y = res["time"], res["y_R"]
    # transient e^{-sigma t} = e^{-9.375 * 3} ~ 7e-13 of its initial size at t = 3 s
    sel = t >= 3.0
    M = np.column_stack([np.sin(omega * t[sel]), np.cos(omega * t[sel])])
    (a, b), *_ = np.linalg.lstsq(M, y[sel], rcond=None)
    G_meas = complex(a, b) / H
    _, _, G = seed_sine_closed_form(t, H, omega / (2 * math.pi), 0.0)
    # Exact integration: the fit recovers G to its round-off (~1e-13) plus the
    # transient left at 3 s (7e-13 relative). 1e-9 in amplitude ratio and in
    # phase [rad] - 2.5e7 x below the smallest hold lag it would otherwise show.
    assert abs(abs(G_meas) / abs(G) - 1.0) <= 1e-9, (G_meas, G)
    assert abs(cmath.phase(G_meas / G)) <= 1e-9, (cmath.phase(G_meas), cmath.phase(G))
    assert omega * interval / 2 >= 0.025  # the lag that is absent
    # and nothing but that sinusoid is left
    assert np.max(np.abs(y[sel] - M @ [a, b])) <= 1e-9 * H * abs(G)


@pytest.mark.parametrize("kind", DETERMINISTIC + ["iso8608"])
def test_output_intervals_agree_at_common_points(run, kind):
    """The profiles are integrated exactly inside the steps (breakpoints
    located, sinusoids through their particular solutions), so the trajectory
    does not depend on the communication step."""
    fine, coarse = run(kind, "tyre_damping", 1e-3), run(kind, "tyre_damping", 1e-2)
    np.testing.assert_array_equal(coarse["time"], fine["time"][::10])
    # Measured <= 2e-14 of each output's magnitude (1e-16 m for the positions):
    # round-off of 10 steps vs 1. 1e-10 relative to each output's largest
    # magnitude (for positions [m] and velocities [m/s], all below 1e-10 absolute).
    names = OUTPUTS + ["y_road"]
    assert_close_per_output(columns(coarse, names), columns(fine, names)[::10], 1e-10, kind, names)
    # the road itself depends on time only: bit for bit
    np.testing.assert_array_equal(coarse["y_road"], fine["y_road"][::10])


# --------------------------------------------------------------------------
# ISO 8608

V_ISO = 20.0  # m/s
H_ISO = 5e-3  # output interval [s]: fs = 200 Hz, Nyquist 100 Hz > 2.83 sqrt 2 c/m x 20 m/s = 80 Hz
T_ISO = 1000.0
N0 = 0.1  # c/m
GD0 = {c: 16e-6 * 4 ** (c - 1) for c in range(1, 9)}  # m^3, class A = 1 .. H = 8
OCTAVE_CENTRES = [0.011, 0.022, 0.044, 0.088, 0.177, 0.354, 0.707, 1.41, 2.83]  # c/m


def gd_band_integral(gd0, w, lo, hi):
    """Integral of Gd(n) = Gd(n0) (n/n0)^-w over [lo, hi] [m^2]."""
    if abs(w - 1.0) < 1e-12:
        return gd0 * N0 * math.log(hi / lo)
    return gd0 * N0**w * (hi ** (1.0 - w) - lo ** (1.0 - w)) / (1.0 - w)


@pytest.fixture(scope="module")
def iso_long(fmu_path):
    """1000 s of class B (Gd(n0) = 64e-6 m^3), w = 2, seed 1 at 20 m/s."""
    res = simulate_fmu(
        fmu_path,
        fmi_type="CoSimulation",
        start_values={"roadType": ROAD_TYPES["iso8608"], "roadClass": 2, "v": V_ISO, "w": 2.0, "roadSeed": 1},
        output_interval=H_ISO,
        stop_time=T_ISO,
        output=["y_road"],
    )
    assert len(res) == int(round(T_ISO / H_ISO)) + 1
    return res["y_road"]


def test_iso_psd_follows_gd_in_every_octave_band(iso_long):
    """Welch PSD of the time signal, converted to space: n = f/v, Gd(n) =
    G(f) v, so the integral of Gd over a band [lo, hi] c/m is the integral of
    G(f) over [lo v, hi v] Hz.

    nperseg = 2^15 (163.84 s): bin width fs/nperseg = 6.1e-3 Hz, so the
    lowest band (0.0078 .. 0.0156 c/m = 0.156 .. 0.311 Hz) holds ~25 bins,
    and 1000 s give 11 half-overlapping Hann segments to average. Each bin
    covers [f - df/2, f + df/2]; the edge bins count with the fraction of
    that interval inside the band.

    10 %: the profile is a finite sum of sinusoids (40 per octave) with random
    phases, so the estimate is not noise-free: window leakage across the band
    edges and beats between neighbouring components that a 164 s segment
    cannot resolve move a band's estimate by a few per cent (measured <= 4.1 %
    for seeds 1..3, in the three lowest bands; <= 0.4 % from 0.088 c/m up)."""
    fs = 1.0 / H_ISO
    f, P = scipy.signal.welch(iso_long, fs=fs, nperseg=2**15)
    df = f[1] - f[0]
    lowest = OCTAVE_CENTRES[0] * (math.sqrt(2) - 1 / math.sqrt(2)) * V_ISO / df
    assert lowest > 20, lowest
    problems = []
    for centre in OCTAVE_CENTRES:
        lo, hi = centre / math.sqrt(2), centre * math.sqrt(2)
        weights = np.clip(np.minimum(f + df / 2, hi * V_ISO) - np.maximum(f - df / 2, lo * V_ISO), 0.0, None)
        measured = float(np.sum(P * weights))
        expected = gd_band_integral(GD0[2], 2.0, lo, hi)
        if not abs(measured / expected - 1.0) <= 0.10:
            problems.append(f"band {centre} c/m: {measured:.4e} vs {expected:.4e} m^2 ({measured / expected - 1:+.1%})")
    assert not problems, "\n".join(problems)


def test_iso_rms_is_the_integral_of_gd(iso_long):
    """The profile's variance is the integral of Gd over 0.011/sqrt2 .. 2.83 sqrt2
    c/m. 2 %: the sample RMS of 1000 s of a sum of sinusoids differs from the
    sum of their powers by the beats of neighbouring low components (a few
    beat periods in 1000 s at 0.16 Hz x 1.7 %); measured 0.1 .. 0.5 % for
    seeds 1..3."""
    expected = math.sqrt(gd_band_integral(GD0[2], 2.0, 0.011 / math.sqrt(2), 2.83 * math.sqrt(2)))
    rms = float(np.sqrt(np.mean(iso_long**2)))
    assert abs(rms / expected - 1.0) <= 0.02, (rms, expected)
    # class B over this range: sqrt(64e-6 x 0.1^2 x (1/0.00778 - 1/4.0)) = 9.06 mm
    assert expected == pytest.approx(9.062e-3, rel=1e-3)


def iso_run(fmu_path, stop_time=10.0, interval=H_ISO, **overrides):
    start_values = {"roadType": ROAD_TYPES["iso8608"], "v": V_ISO, **overrides}
    return simulate_fmu(
        fmu_path,
        fmi_type="CoSimulation",
        start_values=start_values,
        output_interval=interval,
        stop_time=stop_time,
        output=["y_road", "y_A", "y_R", "v_A", "v_R"],
    )


def test_iso_classes_are_the_geometric_means(fmu_path):
    """Gd(n0) = 16e-6 m^3 x 4^(class - 1): the amplitudes go with sqrt(Gd),
    so class k's profile is 2^(k-1) times class A's at every point (same seed,
    same phases). Scaling by powers of two is exact in binary floating point,
    so the ratio is exact up to the final rounding of the sum (8 eps)."""
    y = {c: iso_run(fmu_path, roadClass=c)["y_road"] for c in range(1, 9)}
    assert np.max(np.abs(y[1])) > 1e-3
    for c in range(2, 9):
        bound = 8 * np.finfo(float).eps * np.max(np.abs(y[c]))
        np.testing.assert_allclose(y[c], 2.0 ** (c - 1) * y[1], rtol=0, atol=bound)
    # class H over class A: 4^7 in Gd
    assert GD0[8] / GD0[1] == 4**7 and GD0[8] == pytest.approx(262144e-6, rel=1e-15)
    ratio = np.sum(y[8] ** 2) / np.sum(y[1] ** 2)
    assert ratio == pytest.approx(4**7, rel=1e-13)


def test_iso_road_start_delays_the_profile(fmu_path):
    """The ISO road starts at roadStart: zero before, and the same road (phases
    relative to the start) shifted in time after. 1.0 s = 200 output steps."""
    base = iso_run(fmu_path, stop_time=6.0)["y_road"]
    delayed = iso_run(fmu_path, stop_time=6.0, roadStart=1.0)["y_road"]
    shift = 200
    assert np.all(delayed[:shift] == 0.0)
    # the phase is folded into the argument (w t + phi - w t0): a few eps x w t
    # of the argument, w <= 2 pi 80 Hz, t <= 6 s: ~1e-12 of the amplitude
    np.testing.assert_allclose(delayed[shift:], base[: len(base) - shift], rtol=0, atol=1e-10 * np.max(np.abs(base)))


def iso_start(slave, seed, expect_defaults=False):
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    if expect_defaults:
        # back at the start values: no road, seed 1, v = 20 m/s
        assert slave.getInteger([VR["roadType"], VR["roadSeed"]]) == [0, 1]
    slave.setInteger([VR["roadType"], VR["roadSeed"]], [ROAD_TYPES["iso8608"], seed])
    slave.setReal([VR["v"]], [V_ISO])
    slave.exitInitializationMode()


RECORD = [VR[n] for n in ("y_road", "y_A", "y_R", "v_A", "v_R", "a_A", "tireForce")]


def iso_steps(slave, t, n, h=H_ISO):
    """n steps from t; every record as float.hex (bit-for-bit comparisons)."""
    trace = []
    for k in range(n):
        slave.doStep(currentCommunicationPoint=t + k * h, communicationStepSize=h)
        trace.append([v.hex() for v in slave.getReal(RECORD)])
    return trace


def test_iso_is_deterministic_per_seed_and_survives_reset_and_state_restore(make_slave):
    a, b, c = make_slave("a"), make_slave("b"), make_slave("c")
    iso_start(a, 1)
    iso_start(b, 1)
    iso_start(c, 2)
    first = iso_steps(a, 0.0, 400)
    # the same seed in another instance: bit for bit
    assert iso_steps(b, 0.0, 400) == first
    # another seed: another road
    other = iso_steps(c, 0.0, 400)
    y1 = np.array([float.fromhex(r[0]) for r in first])
    y2 = np.array([float.fromhex(r[0]) for r in other])
    assert np.max(np.abs(y1 - y2)) > 0.5 * np.sqrt(np.mean(y1**2)), "seeds 1 and 2 give the same road"

    # fmi2Reset: every variable back to its start value; set up again and rerun
    a.reset()
    iso_start(a, 1, expect_defaults=True)
    assert iso_steps(a, 0.0, 400) == first

    # FMU state: saved at t1, restored after a continuation, the continuation again
    t1 = 400 * H_ISO
    state = a.getFMUstate()
    continuation = iso_steps(a, t1, 200)
    a.setFMUstate(state)
    assert iso_steps(a, t1, 200) == continuation
    # ... also in an instance that has another seed (the road comes with the state)
    c.setFMUstate(state)
    assert iso_steps(c, t1, 200) == continuation
    a.freeFMUstate(state)
