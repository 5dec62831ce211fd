"""The Rust core's spectral discretization against independent references.

$QUARTERCAR_DISCRETIZATION names the JSON that `cargo run --release --example
discretization_dump` prints (`cargo xtask test` writes it to target/discretization.json):
Φ = e^{Ah}, Φ − I, Ψ = ∫₀ʰ e^{As} ds and Ψ₂ = ∫₀ʰ e^{A(h−s)} s ds of every model of the
accuracy sweep (default car, seed body-fixed set, d_A = 0, d_R = 0, c_R = 1e8 and 1e10,
critical damping ± 1e-6, an overdamped car the splitting refuses, every contact mode) for
h = 1e-6 … 10 s, and the four Wk sections; and what the solver steps with (Φ − I, Γ = ΨB,
Γ₁ = Ψ₂B + ΨE, Ψg from `Solver::exact`, the splitting's or the augmented expm's) at 10 step
sizes per decade from 1e-9 s to 10 s and every tenth decade from 1e-150 s.

References: the same matrices in 40-digit arithmetic (mpmath: Taylor series of the
φ-functions for Ah/2^s, then s doublings), and scipy.linalg.expm of the augmented matrix
[[A, I, 0], [0, 0, I], [0, 0, 0]]·h in double precision. The requirement is 1e-12 of the
max-norm against the exact values, for every model (the augmented expm where the splitting is
refused). scipy checks the 40-digit reference where ‖Ah‖ ≤ 1 (there the two agree to 1e-12);
ours against scipy is printed, not bounded: scaling and squaring rounds more than 1e-12 where
e^{Ah} has decayed by many orders or ‖Ah‖ is 1e7 (stiff tyres over seconds), and its error
depends on the host's BLAS kernels, so two errors within the bound may add up beyond it.
"""

import json
import math
import multiprocessing
import os
import pathlib

import mpmath as mp
import numpy as np
import pytest
import scipy.linalg

REPO = pathlib.Path(__file__).resolve().parents[2]
DEFAULT = REPO / "target" / "discretization.json"
TOL = 1e-12
mp.mp.dps = 40


def bound(model, h):
    """The bound a model is held to: 1e-12 of the max-norm, every model, every h."""
    return TOL


@pytest.fixture(scope="module")
def dump():
    value = os.environ.get("QUARTERCAR_DISCRETIZATION")
    path = pathlib.Path(value or DEFAULT)
    if not path.is_file():
        pytest.fail(
            f"{path} not found: run `cargo run --release --example discretization_dump > {path}` "
            "(cargo xtask test does)",
            pytrace=False,
        )
    return json.loads(path.read_text())


def exact(a, h):
    """Φ, Φ − I, Ψ, Ψ₂ of the 4×4 (or 2×2) A for step h in 40 digits."""
    n = len(a)
    A = mp.matrix([[mp.mpf(v) for v in row] for row in a])
    H = mp.mpf(h)
    norm = max(sum(abs(A[i, j]) for j in range(n)) for i in range(n)) * H
    s = 0
    while norm / 2**s > 0.25:
        s += 1
    hs = H / 2**s
    Z = A * hs
    eye = mp.eye(n)
    # φ_k(Z) = Σ Z^j/(j+k)!; 40 terms at ‖Z‖ ≤ 1/4 is far below 1e-40.
    term = eye
    phi1 = mp.zeros(n, n)
    phi2 = mp.zeros(n, n)
    fact1, fact2 = mp.mpf(1), mp.mpf(2)
    for j in range(40):
        phi1 += term / fact1
        phi2 += term / fact2
        term = term * Z
        fact1 *= j + 2
        fact2 *= j + 3
    psi = phi1 * hs
    psi2 = phi2 * hs**2
    phim = A * psi  # Φ − I = AΨ
    # Φ kept on its own: I + (Φ − I) would cancel in 40 digits where Φ has decayed to 1e-48.
    phi = eye + phim
    step = hs
    for _ in range(s):
        # Ψ₂(2h) = ΦΨ₂ + Ψ₂ + hΨ, Ψ(2h) = (I + Φ)Ψ, Φ(2h) − I = (Φ − I)(Φ + I), Φ(2h) = Φ².
        psi2 = phi * psi2 + psi2 + psi * step
        psi = (eye + phi) * psi
        phim = phim * (phi + eye)
        phi = phi * phi
        step *= 2
    return phi, phim, psi, psi2


def augmented_scipy(a, h):
    a = np.array(a)
    n = len(a)
    m = np.zeros((3 * n, 3 * n))
    m[:n, :n] = a * h
    m[: 2 * n, n:] += np.eye(2 * n) * h
    e = scipy.linalg.expm(m)
    psi = e[:n, n : 2 * n]
    return e[:n, :n], a @ psi, psi, e[:n, 2 * n :]


def to_np(m):
    return np.array([[float(m[i, j]) for j in range(m.cols)] for i in range(m.rows)])


def rel(x, ref):
    """Relative to the max-norm; absolute where the reference is 0 (a Φ decayed below 1e-308)."""
    scale = np.max(np.abs(ref))
    diff = float(np.max(np.abs(np.array(x) - ref)))
    return diff / scale if scale > 0 else diff


NAMES = ("phi", "phi_minus_i", "psi", "psi2")


def test_models_against_exact_and_scipy(dump):
    worst_exact = dict.fromkeys(NAMES, 0.0)
    worst_scipy = dict.fromkeys(NAMES, 0.0)
    scipy_own = dict.fromkeys(NAMES, 0.0)
    models = dump["models"]
    assert len(models) >= 80, "the sweep covers every mode of every parameter set"
    assert any(m["name"].startswith("seed, ζ = 1 − 1e-6") for m in models)
    assert any(m["name"].startswith("full car, slow pair") for m in models)
    # The refused splitting (real eigenvalues of the two pairs meeting, in
    # contact: mode 0) is checked as the solver takes it: the augmented expm.
    assert sum(m["fallback"] for m in models) == 1
    for model in models:
        # Every fourth step size of the dump: 9 per model, 1e-6 … 10 s (0.8 decades apart).
        norm_a = float(np.max(np.sum(np.abs(np.array(model["a"])), axis=1)))
        for step in model["steps"][::4]:
            h = step["h"]
            ref = [to_np(m) for m in exact(model["a"], h)]
            sp = augmented_scipy(model["a"], h)
            for name, r, s in zip(NAMES, ref, sp):
                ours = step[name]
                e = rel(ours, r)
                es = rel(ours, s)
                own = rel(s, r)
                where = f"{model['name']}, mode {model['mode']}, h = {h:e}, {name}"
                limit = bound(model, h)
                assert e <= limit, f"{where}: {e:.2e} from the exact value (bound {limit:.0e})"
                # scipy checks the 40-digit reference itself where its scaling
                # and squaring is accurate. (Ours against scipy is only printed:
                # both err by up to the bound, in either direction, and scipy's
                # error depends on the host's BLAS kernels.)
                if norm_a * h <= 1.0:
                    assert own <= limit, f"{where}: scipy {own:.2e} from the 40-digit reference"
                worst_exact[name] = max(worst_exact[name], e)
                worst_scipy[name] = max(worst_scipy[name], es)
                scipy_own[name] = max(scipy_own[name], own)
    print(f"worst against the exact values: {worst_exact}")
    print(f"worst against scipy: {worst_scipy}; scipy against the exact values: {scipy_own}")


STEPPING = ("phi_minus_i", "gamma", "gamma_rate", "gamma_affine")


def stepping_errors(model):
    """The worst error of each stepping term of one model over its step sizes, and where.

    Φ − I against its max-norm; Γ = ΨB, Γ₁ = Ψ₂B + ΨE column by column (each
    input's response against its own size: the road and the actuator force
    differ by orders of magnitude); Ψg against its max-norm.
    """
    b, e, g = mp.matrix(model["b"]), mp.matrix(model["e"]), mp.matrix(model["g"])
    worst = {name: (0.0, math.nan) for name in STEPPING}
    for step in model["steps"]:
        h = step["h"]
        _, phim, psi, psi2 = exact(model["a"], h)
        refs = {"phi_minus_i": phim, "gamma": psi * b, "gamma_rate": psi2 * b + psi * e, "gamma_affine": psi * g}
        for name, ref in refs.items():
            ref = to_np(ref)
            ours = np.array(step[name]).reshape(ref.shape)
            columns = range(ref.shape[1]) if name in ("gamma", "gamma_rate") else [slice(None)]
            err = max(rel(ours[:, c], ref[:, c]) for c in columns)
            if err > worst[name][0]:
                worst[name] = (err, h)
    return model["name"], model["mode"], model["fallback"], len(model["steps"]), worst


def test_stepping_path_against_exact(dump):
    """What the solver steps with (`Solver::exact`: the terms the cache holds),
    at every h of the dense grid, every model and contact mode of the sweep."""
    models = dump["stepping"]
    assert len(models) == len(dump["models"]), "every model and mode of the sweep"
    assert sum(m["fallback"] for m in models) == 1, "the refused splitting (d_A = 4919, d_R = 1000, in contact)"
    # The models are independent: one process per core (the 40-digit
    # references take about a second per model).
    with multiprocessing.get_context("fork").Pool(os.cpu_count()) as pool:
        results = pool.map(stepping_errors, models)
    overall = dict.fromkeys(STEPPING, 0.0)
    for name, mode, fallback, count, worst in results:
        assert count == 116, f"{name}, mode {mode}: 15 sparse + 101 dense step sizes"
        for term, (err, h) in worst.items():
            where = f"{name}, mode {mode}{' (expm)' if fallback else ''}, {term} at h = {h:e}"
            assert err <= TOL, f"{where}: {err:.2e} from the exact value"
            overall[term] = max(overall[term], err)
    print(f"worst of the stepping terms against the exact values: {overall}")


def test_wk_sections_against_exact_and_scipy(dump):
    for sec in dump["wk"]:
        a = [[0.0, 1.0], [-sec["a0"], -sec["a1"]]]
        half = 0.5 * sec["a1"]
        n = np.array([[half, 1.0], [-sec["a0"], -half]])
        for step in sec["steps"][::3]:
            h = step["h"]
            phi, _, psi, psi2 = (to_np(m) for m in exact(a, h))
            sp = augmented_scipy(a, h)
            for name, r, s in (("phi", phi, sp[0]), ("psi", psi, sp[2]), ("psi2", psi2, sp[3])):
                c, sc = step[name]
                ours = np.eye(2) * c + n * sc
                e, own = rel(ours, r), rel(s, r)
                assert e <= TOL, f"Wk a0 = {sec['a0']:.4g}, h = {h:e}, {name}: {e:.2e}"
                assert rel(ours, s) <= max(TOL, 2 * own), f"Wk, h = {h:e}, {name} against scipy"
