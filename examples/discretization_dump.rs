//! Prints, as JSON, the spectral discretization of every model of the
//! accuracy sweep ([`quartercar::physics::spectral::sweep_parameters`], every
//! contact mode; the augmented expm's where the splitting is refused) over
//! step sizes 1e-6 … 10 s, and the Wk sections, for the
//! independent check in tests/python/test_discretization.py (scipy and
//! mpmath). The "stepping" section holds what the solver steps with
//! ([`Solver::exact`]: Φ − I, Γ = ΨB, Γ₁ = Ψ₂B + ΨE, Ψg, the splitting's or
//! the fallback's) with the model's B, E and g, at 10 step sizes per decade
//! from 1e-9 s to 10 s and every tenth decade from 1e-150 s. `cargo run --release --example discretization_dump > out.json`.

use quartercar::physics::metrics::WkFilter;
use quartercar::physics::model::{Mode, StateSpace};
use quartercar::physics::solver::Solver;
use quartercar::physics::spectral::{
    Spectral, augmented_matrices, block_phis_pair, companion_invariants, sweep_parameters,
};
use std::fmt::Write;

/// A matrix as a JSON list of rows, with every bit of each value.
fn rows<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> String {
    let row = |r: usize| (0..C).map(|c| format!("{:e}", m[(r, c)])).collect::<Vec<_>>().join(", ");
    format!("[{}]", (0..R).map(|r| format!("[{}]", row(r))).collect::<Vec<_>>().join(", "))
}

fn main() {
    let steps: Vec<f64> = (0..=35).map(|i| 10f64.powf(-6.0 + i as f64 / 5.0)).collect();
    let mut out = String::from("{\"models\": [\n");
    let mut first = true;
    for (name, p) in sweep_parameters() {
        for mode in 0..Mode::COUNT {
            let ss = StateSpace::for_mode(&p, Mode::from_index(mode));
            // Where the splitting is refused the solver takes the augmented expm:
            // those matrices are dumped, so every model of the sweep is checked.
            let sp = Spectral::new(&ss);
            if !first {
                out.push_str(",\n");
            }
            first = false;
            let _ = write!(
                out,
                "{{\"name\": {:?}, \"mode\": {mode}, \"fallback\": {}, \"blocks\": \"{:?}\", \"kappa\": {:e}, \"a\": {}, \"steps\": [",
                name,
                sp.is_none(),
                sp.as_ref().map(|sp| sp.blocks()),
                sp.as_ref().map_or(0.0, |sp| sp.projector_norm()),
                rows(&ss.a)
            );
            for (i, &h) in steps.iter().enumerate() {
                let m = match &sp {
                    Some(sp) => sp.matrices(h),
                    None => augmented_matrices(&ss.a, h),
                };
                let _ = write!(
                    out,
                    "{}{{\"h\": {h:e}, \"phi\": {}, \"phi_minus_i\": {}, \"psi\": {}, \"psi2\": {}}}",
                    if i > 0 { ", " } else { "" },
                    rows(&m.phi),
                    rows(&m.phi_minus_i),
                    rows(&m.psi),
                    rows(&m.psi2)
                );
            }
            out.push_str("]}");
        }
    }
    out.push_str("\n], \"stepping\": [\n");
    // Every tenth decade from 1e-150 s (the two-term series), then 10 per
    // decade from 1e-9 s to 10 s.
    let sparse = (0..15).map(|i| 10f64.powi(-150 + 10 * i));
    let dense: Vec<f64> = sparse.chain((0..=100).map(|i| 10f64.powf(-9.0 + i as f64 / 10.0))).collect();
    let mut first = true;
    for (name, p) in sweep_parameters() {
        for mode in 0..Mode::COUNT {
            let ss = StateSpace::for_mode(&p, Mode::from_index(mode));
            let solver = Solver::for_model(ss);
            if !first {
                out.push_str(",\n");
            }
            first = false;
            let _ = write!(
                out,
                "{{\"name\": {:?}, \"mode\": {mode}, \"fallback\": {}, \"a\": {}, \"b\": {}, \"e\": {}, \"g\": {}, \"steps\": [",
                name,
                !solver.uses_spectral(),
                rows(&ss.a),
                rows(&ss.b),
                rows(&ss.e),
                rows(&ss.gx)
            );
            for (i, &h) in dense.iter().enumerate() {
                let d = solver.exact(h).expect("every h of the grid is accepted");
                let _ = write!(
                    out,
                    "{}{{\"h\": {h:e}, \"phi_minus_i\": {}, \"gamma\": {}, \"gamma_rate\": {}, \"gamma_affine\": {}}}",
                    if i > 0 { ", " } else { "" },
                    rows(&d.phi_minus_i),
                    rows(&d.gamma),
                    rows(&d.gamma_rate),
                    rows(&d.gamma_affine)
                );
            }
            out.push_str("]}");
        }
    }
    out.push_str("\n], \"wk\": [\n");
    let f = WkFilter::new();
    for (k, s) in f.sections.iter().enumerate() {
        let _ = write!(out, "{}{{\"a1\": {:e}, \"a0\": {:e}, \"steps\": [", if k > 0 { ",\n" } else { "" }, s.a1, s.a0);
        for (i, &h) in steps.iter().enumerate() {
            // As the filter computes them (WkFilter's cache fill).
            let ((m, q), q_lo) = companion_invariants(s.a1, s.a0);
            let [b, _] = block_phis_pair([(m, q); 2], [q_lo; 2], h);
            let pair = |p: quartercar::physics::spectral::Pair| format!("[{:e}, {:e}]", p.c, p.s);
            let _ = write!(
                out,
                "{}{{\"h\": {h:e}, \"phi\": {}, \"psi\": {}, \"psi2\": {}}}",
                if i > 0 { ", " } else { "" },
                pair(b.phi),
                pair(b.psi),
                pair(b.psi2)
            );
        }
        out.push_str("]}");
    }
    out.push_str("\n]}\n");
    print!("{out}");
}
