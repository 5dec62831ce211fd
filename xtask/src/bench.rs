//! `cargo xtask bench [--quick] [--baseline PATH] [--only PARTS]`: the
//! benchmarks (not part of `test`).
//!
//! 1. Builds the release library and the FMUs, and writes the SSP systems.
//! 2. `c-abi`: the C-ABI harness `benches/c_abi.rs` on the release `.so`
//!    (`cargo bench --bench c_abi`): ns per call of the CS step line
//!    (setReal + doStep + getReal), a step at a new h (one expm), the ME
//!    derivative calls, the road cases and the new-h probes, read-after-set on
//!    the ISO road; it writes the medians to `target/bench/c_abi.json`.
//! 3. `road-master`: `benches/road_master.c`, an outside C master, compiled
//!    with `cc` and run on the release `.so`: every built-in road case and the
//!    new-h probes in one invocation, in rounds of alternating order; medians
//!    in `target/bench/road_master.json`.
//! 4. `end-to-end`: `scripts/bench_end_to_end.py` in `.venv`: fmpy
//!    `simulate_fmu` 30 s, `FullVehicle.ssp` 10 s in fmpy and libcosim, and the
//!    default sweep, each against its flat-road twin, with the FMU's share
//!    measured through the timing shim `benches/fmu_timer.c`; results in
//!    `target/bench/end_to_end.json`.
//! 5. `fmpy`: `scripts/bench_fmpy.py` in `.venv`: fmpy's `simulate_fmu` of the
//!    default car for 100 s at 1 ms, with the FMU's share of the wall time.
//!
//! `--quick` shortens every part for a smoke run; its numbers are not for
//! reporting. `--baseline PATH` makes part 2 an A/B run of the new library
//! against the one at PATH (e.g. a build of the previous commit): both in one
//! process, the cases in alternating rounds, the ratios printed. `--only`
//! takes a comma-separated list of the parts' names.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::{CRATE_NAME, Result, Workspace, absolute, build_fmu, cargo, ensure_venv, read, run, ssp, write_file};

/// The parts of `cargo xtask bench`, in the order they run.
const PARTS: [&str; 4] = ["c-abi", "road-master", "end-to-end", "fmpy"];

/// The parsed command line.
#[derive(Debug, PartialEq)]
struct Options {
    quick: bool,
    baseline: Option<PathBuf>,
    parts: Vec<&'static str>,
}

fn parse_options(args: &[&str]) -> Result<Options> {
    let mut options = Options { quick: false, baseline: None, parts: PARTS.to_vec() };
    let mut rest = args.iter();
    while let Some(arg) = rest.next() {
        match *arg {
            "--quick" => options.quick = true,
            "--baseline" => options.baseline = Some(PathBuf::from(rest.next().ok_or("--baseline needs a path")?)),
            "--only" => {
                let list = rest.next().ok_or("--only needs a comma-separated list of parts")?;
                let mut parts = Vec::new();
                for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
                    let part = PARTS
                        .iter()
                        .find(|p| **p == name)
                        .ok_or_else(|| format!("bench: unknown part {name} (the parts: {})", PARTS.join(", ")))?;
                    parts.push(*part);
                }
                if parts.is_empty() {
                    return Err("--only needs at least one part".into());
                }
                // Always in the order of PARTS.
                options.parts = PARTS.iter().copied().filter(|p| parts.contains(p)).collect();
            }
            other => {
                return Err(format!(
                    "bench: unknown argument {other} (expected --quick, --baseline PATH, --only PARTS)"
                ));
            }
        }
    }
    Ok(options)
}

/// `cargo xtask bench`.
pub(crate) fn bench(ws: &Workspace, args: &[&str]) -> Result<()> {
    let options = parse_options(args)?;
    let baseline = options.baseline.as_deref().map(absolute).transpose()?;
    let fmu = build_fmu(ws)?;
    let so = absolute(&ws.release_library())?;
    let dir = ws.target.join("bench");
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let c_abi_json = dir.join("c_abi.json");
    let wants = |part: &str| options.parts.contains(&part);

    if wants("c-abi") {
        let mut harness = cargo();
        harness
            .args(["bench", "--package", CRATE_NAME, "--bench", "c_abi", "--", "--so"])
            .arg(&so)
            .arg("--json")
            .arg(&c_abi_json)
            .current_dir(&ws.root);
        if options.quick {
            harness.arg("--quick");
        }
        if let Some(baseline) = &baseline {
            harness.arg("--baseline").arg(baseline);
        }
        run(&mut harness)?;
    }
    if wants("road-master") {
        road_master(ws, &so, &dir, options.quick)?;
    }
    if wants("end-to-end") || wants("fmpy") {
        ensure_venv(ws)?;
    }
    if wants("end-to-end") {
        let ssp = ssp::write_all(ws)?.into_iter().find(|p| p.file_name().is_some_and(|n| n == "FullVehicle.ssp"));
        let shim = dir.join("fmu_timer.so");
        run(Command::new("cc")
            .args(["-O2", "-shared", "-fPIC", "-o"])
            .arg(&shim)
            .arg(ws.root.join("benches").join("fmu_timer.c"))
            .arg("-ldl"))?;
        let mut e2e = ws.script("bench_end_to_end.py");
        e2e.arg("--fmu").arg(&fmu).arg("--shim").arg(&shim).arg("--json").arg(dir.join("end_to_end.json"));
        if let Some(ssp) = ssp {
            e2e.arg("--ssp").arg(ssp);
        }
        if options.quick {
            e2e.arg("--quick");
        }
        run(&mut e2e)?;
    }
    if wants("fmpy") {
        let mut fmpy = ws.script("bench_fmpy.py");
        fmpy.arg(&fmu);
        if c_abi_json.exists() {
            fmpy.arg("--native").arg(&c_abi_json);
        }
        if options.quick {
            fmpy.args(["--repeat", "1"]);
        }
        run(&mut fmpy)?;
    }
    Ok(())
}

/// Compiles and runs `benches/road_master.c` on `so` (3 rounds of 20 000
/// steps, `--quick` 1 round of 2 000), prints its table and writes the
/// parsed figures to `road_master.json` in `dir`.
fn road_master(ws: &Workspace, so: &Path, dir: &Path, quick: bool) -> Result<()> {
    let exe = dir.join("road_master");
    run(Command::new("cc")
        .arg("-O2")
        .arg("-o")
        .arg(&exe)
        .arg(ws.root.join("benches").join("road_master.c"))
        .arg("-ldl"))?;
    let xml = String::from_utf8(read(&ws.root.join("modelDescription.xml"))?)
        .map_err(|_| "modelDescription.xml is not UTF-8".to_string())?;
    let guid = guid_of(&xml).ok_or("modelDescription.xml has no guid")?;
    let (rounds, steps) = if quick { (1, 2000) } else { (3, 20_000) };
    let mut cmd = Command::new(&exe);
    cmd.arg(so).arg(guid).arg(rounds.to_string()).arg(steps.to_string());
    eprintln!("xtask: $ {}", super::describe(&cmd));
    let out = cmd.output().map_err(|e| format!("cannot run {}: {e}", exe.display()))?;
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    eprint!("{}", String::from_utf8_lossy(&out.stderr));
    if !out.status.success() {
        return Err(format!("{} failed ({}):\n{text}", exe.display(), out.status));
    }
    let machine = machine();
    println!("road master on {} ({} CPUs):\n{text}", machine.0, machine.1);
    let (cases, probes) = parse_road_master(&text)?;
    let json = serde_json::json!({
        "machine": { "cpu": machine.0, "cpus": machine.1 },
        "so": so.display().to_string(),
        "rounds": rounds,
        "steps": steps,
        "unit": "ns per step, medians of the rounds (process CPU time, wall time); ratios to the flat road",
        "cases": cases.iter().map(|c| serde_json::json!({
            "name": c.name, "cpu_ns": c.cpu_ns, "cpu_ratio": c.cpu_ratio, "wall_ns": c.wall_ns, "wall_ratio": c.wall_ratio,
        })).collect::<Vec<_>>(),
        "probes": probes.iter().map(|p| serde_json::json!({ "name": p.name, "cpu_ns": p.cpu_ns, "wall_ns": p.wall_ns }))
            .collect::<Vec<_>>(),
    });
    let path = dir.join("road_master.json");
    write_file(&path, &format!("{json:#}\n"))?;
    eprintln!("wrote {}", path.display());
    Ok(())
}

/// The `guid` attribute of a model description.
fn guid_of(xml: &str) -> Option<&str> {
    let start = xml.find("guid=\"")? + "guid=\"".len();
    let len = xml[start..].find('"')?;
    Some(&xml[start..start + len])
}

/// lscpu's model name (or "unknown") and the number of CPUs.
fn machine() -> (String, usize) {
    let lscpu = Command::new("lscpu").output().map(|o| String::from_utf8_lossy(&o.stdout).into_owned());
    let model = lscpu.ok().and_then(|text| model_name(&text).map(str::to_owned)).unwrap_or_else(|| "unknown".into());
    (model, std::thread::available_parallelism().map_or(0, |n| n.get()))
}

/// The `Model name:` line of lscpu's output.
fn model_name(lscpu: &str) -> Option<&str> {
    lscpu.lines().find_map(|line| line.strip_prefix("Model name:")).map(str::trim)
}

/// A road case of road_master's table.
#[derive(Debug, PartialEq)]
struct RoadCase {
    name: String,
    cpu_ns: f64,
    cpu_ratio: f64,
    wall_ns: f64,
    wall_ratio: f64,
}

/// A new-h probe of road_master's table.
#[derive(Debug, PartialEq)]
struct Probe {
    name: String,
    cpu_ns: f64,
    wall_ns: f64,
}

/// The case lines (`NAME CPU RATIOx | WALL RATIOx   y_A(end) = ...`) and the
/// probe lines (`NAME CPU | WALL`) of road_master's output.
fn parse_road_master(text: &str) -> Result<(Vec<RoadCase>, Vec<Probe>)> {
    let number =
        |s: &str, line: &str| s.parse::<f64>().map_err(|_| format!("road_master: cannot read {s:?} in {line:?}"));
    let (mut cases, mut probes) = (Vec::new(), Vec::new());
    for line in text.lines() {
        let Some((left, right)) = line.split_once(" | ") else { continue };
        let tokens: Vec<&str> = left.split_whitespace().collect();
        let right: Vec<&str> = right.split_whitespace().collect();
        let [.., before, last] = tokens[..] else { continue };
        // The name: what comes before the figures.
        let name_before = |figures: usize| {
            let mut name = left.trim_end();
            for token in tokens[tokens.len() - figures..].iter().rev() {
                name = name.strip_suffix(token).unwrap_or(name).trim_end();
            }
            name.trim().to_string()
        };
        match (before.parse::<f64>(), last.strip_suffix('x').map(str::parse::<f64>)) {
            (Ok(cpu_ns), Some(Ok(cpu_ratio))) => {
                let (Some(wall), Some(wall_ratio)) = (right.first(), right.get(1).and_then(|r| r.strip_suffix('x')))
                else {
                    return Err(format!("road_master: no wall time and ratio in {line:?}"));
                };
                cases.push(RoadCase {
                    name: name_before(2),
                    cpu_ns,
                    cpu_ratio,
                    wall_ns: number(wall, line)?,
                    wall_ratio: number(wall_ratio, line)?,
                });
            }
            _ => {
                // A probe (NAME CPU | WALL); other lines with a bar are headings.
                let Ok(cpu_ns) = last.parse::<f64>() else { continue };
                let wall = right.first().ok_or_else(|| format!("road_master: no wall time in {line:?}"))?;
                probes.push(Probe { name: name_before(1), cpu_ns, wall_ns: number(wall, line)? });
            }
        }
    }
    if cases.is_empty() {
        return Err(format!("road_master: no case lines in its output:\n{text}"));
    }
    Ok((cases, probes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_default_to_every_part_and_only_keeps_their_order() {
        let all = parse_options(&[]).unwrap();
        assert_eq!(all, Options { quick: false, baseline: None, parts: PARTS.to_vec() });
        let some = parse_options(&["--only", "fmpy,road-master", "--quick"]).unwrap();
        assert_eq!(some.parts, vec!["road-master", "fmpy"]);
        assert!(some.quick);
        assert_eq!(parse_options(&["--baseline", "old.so"]).unwrap().baseline, Some(PathBuf::from("old.so")));
        assert!(parse_options(&["--only", "c-abi,nothing"]).unwrap_err().contains("unknown part nothing"));
        assert!(parse_options(&["--only", ","]).is_err());
        assert!(parse_options(&["--only"]).is_err());
        assert!(parse_options(&["--fast"]).is_err());
    }

    #[test]
    fn road_master_output_is_read_into_cases_and_probes() {
        let text = "\
3 rounds x 20000 steps; ns per step, medians (process CPU time | wall time), ratio to flat
flat (roadType 0)                        101.5   1.00x |      103.0   1.00x   y_A(end) = 0
ISO 8608 class B + tireLiftOff          2300.2  22.66x |     2310.0  22.43x   y_A(end) = -0.0012345678901234567
flat: setReal(y_S) + doStep(1 ms) + getReal(y_A)        130.0 |      131.5
  the same at a new h each step                          520.4 |      522.0
new h over fixed h, flat (SetReal + DoStep + GetReal): 4.00x cpu, 3.97x wall
";
        let (cases, probes) = parse_road_master(text).unwrap();
        assert_eq!(
            cases,
            vec![
                RoadCase {
                    name: "flat (roadType 0)".into(),
                    cpu_ns: 101.5,
                    cpu_ratio: 1.0,
                    wall_ns: 103.0,
                    wall_ratio: 1.0
                },
                RoadCase {
                    name: "ISO 8608 class B + tireLiftOff".into(),
                    cpu_ns: 2300.2,
                    cpu_ratio: 22.66,
                    wall_ns: 2310.0,
                    wall_ratio: 22.43
                },
            ]
        );
        assert_eq!(
            probes,
            vec![
                Probe {
                    name: "flat: setReal(y_S) + doStep(1 ms) + getReal(y_A)".into(),
                    cpu_ns: 130.0,
                    wall_ns: 131.5
                },
                Probe { name: "the same at a new h each step".into(), cpu_ns: 520.4, wall_ns: 522.0 },
            ]
        );
        assert!(parse_road_master("no table here\n").is_err());
        assert!(parse_road_master("flat 1.0 1.00x | oops\n").is_err());
    }

    #[test]
    fn guid_and_model_name_are_found() {
        assert_eq!(guid_of(r#"<fmiModelDescription fmiVersion="2.0" guid="{abc-1}" x="y">"#), Some("{abc-1}"));
        assert_eq!(guid_of("<fmiModelDescription/>"), None);
        let lscpu =
            "Architecture:  x86_64\nCPU(s):  2\nModel name:                              AMD EPYC\nStepping: 1\n";
        assert_eq!(model_name(lscpu), Some("AMD EPYC"));
        assert_eq!(model_name("Architecture: x86_64\n"), None);
    }
}
