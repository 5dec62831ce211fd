//! `cargo xtask sweep [OPTIONS]`: a parameter study of the FMU on Dask.
//!
//! Builds the FMU, sets up `.venv`, and runs `scripts/sweep.py <fmu>
//! target/sweep OPTIONS`: by default the d_A × c_A grid (6 × 5) on the
//! built-in ISO 8608 class B road at 20 m/s, 30 s per point, on a two-process
//! Dask LocalCluster; `--scheduler ADDRESS` uses a running cluster instead.
//! The results (sweep.csv, sweep.parquet, sweep.json) and the carpet plot
//! (carpet.png) go to `target/sweep/`. The options are the script's
//! (`cargo xtask sweep --help` lists them) and are passed through unchanged.

use super::{Result, Workspace, build_fmu, ensure_venv, run};

/// `cargo xtask sweep`.
pub(crate) fn sweep(ws: &Workspace, args: &[&str]) -> Result<()> {
    let fmu = build_fmu(ws)?;
    ensure_venv(ws)?;
    run(ws.script("sweep.py").arg(&fmu).arg(ws.target.join("sweep")).args(args))
}
