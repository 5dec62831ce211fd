//! `cargo xtask cross-check`: the FMU as an FMI Cross-Check submission.
//!
//! Writes `target/cross-check/` in the layout of the FMI Cross-Check rules
//! (<https://github.com/modelica/fmi-cross-check>, rules 4.1, section 9.1):
//!
//! ```text
//! target/cross-check/
//!   models.json                      the scenarios, input of scripts/cross_check_refs.py
//!   fmus/2.0/{cs,me}/<platform>/QuarterCar/<version>/<Model>/
//!   fmus/3.0/{cs,me}/<tuple>/QuarterCar/<version>/<Model>/     the same with the FMI 3.0 FMU
//!     <Model>.fmu                    the packaged FMU, start values set for the model
//!     <Model>_in.csv                 road input (written by scripts/cross_check_refs.py)
//!     <Model>_ref.csv                reference outputs (written by scripts/cross_check_refs.py)
//!     <Model>_ref.opt                StartTime, StopTime, StepSize, RelTol
//!     README.md                      what the model is and how the reference was made
//! ```
//!
//! The rules allow no start-value overrides when a tool imports a test FMU,
//! so each model's FMU is the packaged `target/fmu/QuarterCar.fmu` with the
//! `start` attributes of its parameters (and the `DefaultExperiment`) edited
//! in that copy's `modelDescription.xml`. Every other entry, the binaries in
//! particular, is copied byte for byte, and the GUID is unchanged (the binary
//! checks it). Each platform the FMU holds (`linux64`, `win64`,
//! `aarch64-linux`) gets its `<platform>` directory with the same models and
//! files; the rules and fmpy's checker name only `c-code`, `darwin64`,
//! `linux32`, `linux64`, `win32` and `win64`, so fmpy's `validate_vendor_repo`
//! passes over `aarch64-linux` (the Python tests check that directory with
//! `validate_test_fmu` themselves).
//!
//! The references are not produced by the FMU: `scripts/cross_check_refs.py`
//! computes them from the model equations with numpy/scipy
//! (`tests/python/quartercar_reference.py`, exact zero-order-hold stepping).
//! Finally fmpy's `validate_vendor_repo` checks the tree, as the Cross-Check
//! repository's CI does.

use std::fmt::Write as _;
use std::fs;
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

use zip::write::{SimpleFileOptions, ZipWriter};
use zip::{CompressionMethod, ZipArchive};

use super::{Result, Workspace, build_fmu, ensure_venv, run, write_file};

/// `{FMI_Version}` of the tree.
const FMI_VERSION: &str = "2.0";

/// `{Tool_Name}` of the tree: the FMU is its own exporting tool.
const TOOL_NAME: &str = "QuarterCar";

/// Used as `{Tool_Version}` when Cargo.toml has no package version.
const FALLBACK_VERSION: &str = "0.1.0";

/// The FMI types the FMU supports, as `{FMI_Type}` directory names.
const FMI_TYPES: [&str; 2] = ["cs", "me"];

/// The road input `y_S` of a model; `F_A` is 0 throughout.
///
/// The script samples the signal at the communication points
/// `t_k = StartTime + k·StepSize` and writes the held (staircase) signal to
/// `<Model>_in.csv`, a repeated time point at each change, so the linear
/// interpolation the rules prescribe reproduces the held input exactly.
enum Road {
    /// `y_S = value` from `StartTime` on: a step at t = 0 (the states start at equilibrium).
    Constant { value: &'static str },
    /// `y_S = amplitude·sin(2π(f_start·t + (f_stop − f_start)·t²/(2T)))`, T = StopTime − StartTime.
    Chirp { amplitude: &'static str, f_start: &'static str, f_stop: &'static str },
    /// `y_S = height·sin(π(t − start)/duration)` for start ≤ t ≤ start + duration, else 0.
    HalfSineBump { height: &'static str, start: &'static str, duration: &'static str },
}

impl Road {
    /// The JSON object passed to the script.
    fn json(&self) -> String {
        match self {
            Road::Constant { value } => format!(r#"{{"kind": "constant", "value": {value}}}"#),
            Road::Chirp { amplitude, f_start, f_stop } => {
                format!(r#"{{"kind": "chirp", "amplitude": {amplitude}, "f_start": {f_start}, "f_stop": {f_stop}}}"#)
            }
            Road::HalfSineBump { height, start, duration } => {
                format!(r#"{{"kind": "half_sine_bump", "height": {height}, "start": {start}, "duration": {duration}}}"#)
            }
        }
    }

    /// One sentence for the README.
    fn describe(&self) -> String {
        match self {
            Road::Constant { value } => format!("a road step: `y_S = {value}` m from t = 0 on"),
            Road::Chirp { amplitude, f_start, f_stop } => format!(
                "a linear sine sweep (chirp) of the road, `y_S = {amplitude}·sin(2π(f0·t + (f1 − f0)·t²/(2T)))` m \
                 from f0 = {f_start} Hz to f1 = {f_stop} Hz over T = StopTime − StartTime"
            ),
            Road::HalfSineBump { height, start, duration } => format!(
                "a half-sine bump, `y_S = {height}·sin(π(t − {start})/{duration})` m for \
                 {start} s ≤ t ≤ {start} s + {duration} s and 0 otherwise"
            ),
        }
    }
}

/// One test model of the tree.
struct Model {
    /// `{Model_Name}`.
    name: &'static str,
    /// What it shows, for the README.
    about: &'static str,
    /// Parameter start values written into the copy's modelDescription.xml
    /// (all other parameters keep the packaged defaults).
    start_values: &'static [(&'static str, &'static str)],
    /// `_ref.opt` and `DefaultExperiment`.
    start_time: &'static str,
    stop_time: &'static str,
    step_size: &'static str,
    rel_tol: &'static str,
    /// The input.
    road: Road,
}

/// The models: at least three per platform and FMI type, as the rules ask.
/// Each has at most 500 communication steps: `<Model>_ref.csv` then has at
/// most 501 rows and the staircase `<Model>_in.csv` at most 1000, the size
/// above which fmpy's cross-check report flags a CSV, and fmpy's default
/// output interval (DefaultExperiment stepSize, doubled while above 1000
/// points) is StepSize.
const MODELS: [Model; 3] = [
    Model {
        name: "SeedStep",
        about: "The seed report's configuration: the wheel with the body held still \
                (m = 80 kg, d = 1500 N·s/m, c = c_A + c_R = 40000 N/m, c_R = 36000 N/m) \
                under a 0.1 m road step. The wheel settles at the DC gain c_R/c = 0.9 of the step.",
        start_values: &[("bodyFixed", "true"), ("m_R", "80"), ("c_A", "4000"), ("d_A", "1500"), ("c_R", "36000")],
        start_time: "0",
        stop_time: "1",
        step_size: "2e-3",
        rel_tol: "1e-6",
        road: Road::Constant { value: "0.1" },
    },
    Model {
        name: "CarSineSweep",
        about: "The default quarter car (body 317.5 kg, wheel 45.4 kg) driven by a 1 cm road sine sweep \
                through the body mode (≈ 1.2 Hz) and the wheel-hop mode (≈ 11 Hz).",
        start_values: &[],
        start_time: "0",
        stop_time: "2.5",
        step_size: "5e-3",
        rel_tol: "1e-6",
        road: Road::Chirp { amplitude: "0.01", f_start: "0.5", f_stop: "12" },
    },
    Model {
        name: "CarBump",
        about: "The default quarter car driving over a 5 cm half-sine bump that lasts 0.1 s \
                (a 1 m long bump at 36 km/h), then settling.",
        start_values: &[],
        start_time: "0",
        stop_time: "2",
        step_size: "4e-3",
        rel_tol: "1e-6",
        road: Road::HalfSineBump { height: "0.05", start: "0.2", duration: "0.1" },
    },
];

/// `cargo xtask cross-check`: FMU, venv, the tree, references, validation.
/// Returns the root of the tree.
pub(crate) fn cross_check(ws: &Workspace) -> Result<PathBuf> {
    let fmu = build_fmu(ws)?;
    ensure_venv(ws)?;

    let version = package_version(&ws.root.join("Cargo.toml"))?;
    let root = ws.target.join("cross-check");
    if root.exists() {
        fs::remove_dir_all(&root).map_err(|e| format!("cannot remove {}: {e}", root.display()))?;
    }

    let packaged_xml = read_entry(&fmu, "modelDescription.xml")?;
    let platforms = fmu_platforms(&fmu)?;
    let fmu3 = super::fmi3_xml::fmu3_path(ws, &ws.model_identifier);
    let platforms3 = fmu_platforms(&fmu3)?;
    let mut spec = String::from("{\n  \"models\": [\n");
    for (index, model) in MODELS.iter().enumerate() {
        let xml = model_description(&packaged_xml, model)?;
        let mut dirs = Vec::new();
        for fmi_type in FMI_TYPES {
            for platform in &platforms {
                let dir = root
                    .join("fmus")
                    .join(FMI_VERSION)
                    .join(fmi_type)
                    .join(platform)
                    .join(TOOL_NAME)
                    .join(&version)
                    .join(model.name);
                fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
                copy_fmu_with_model_description(&fmu, &dir.join(format!("{}.fmu", model.name)), &xml)?;
                write_file(&dir.join(format!("{}_ref.opt", model.name)), &ref_opt(model))?;
                write_file(
                    &dir.join("README.md"),
                    &readme(model, fmi_type, platform, &platforms, &version, &ws.model_identifier),
                )?;
                dirs.push(dir);
            }
        }
        // The FMI 3.0 tree beside it: the same edited XML, translated.
        let xml3 = super::fmi3_xml::generate(&xml).map_err(|e| format!("model {}: FMI 3.0: {e}", model.name))?;
        for fmi_type in FMI_TYPES {
            for platform in &platforms3 {
                let dir = root
                    .join("fmus")
                    .join("3.0")
                    .join(fmi_type)
                    .join(platform)
                    .join(TOOL_NAME)
                    .join(&version)
                    .join(model.name);
                fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
                copy_fmu_with_model_description(&fmu3, &dir.join(format!("{}.fmu", model.name)), &xml3)?;
                write_file(&dir.join(format!("{}_ref.opt", model.name)), &ref_opt(model))?;
                let text = readme(model, fmi_type, platform, &platforms3, &version, &ws.model_identifier)
                    .replacen("FMI 2.0 ", "FMI 3.0 ", 1);
                write_file(&dir.join("README.md"), &text)?;
                dirs.push(dir);
            }
        }
        spec.push_str(&model_json(model, &dirs));
        spec.push_str(if index + 1 < MODELS.len() { ",\n" } else { "\n" });
    }
    spec.push_str("  ]\n}\n");
    let spec_path = root.join("models.json");
    write_file(&spec_path, &spec)?;

    run(ws.script("cross_check_refs.py").arg(&spec_path))?;
    run(Command::new(ws.venv_python())
        .args(["-m", "fmpy.cross_check.validate_vendor_repo"])
        .arg(&root)
        .current_dir(&ws.root))
    .map_err(|e| format!("fmpy found problems in the cross-check tree: {e}"))?;

    println!("{}", root.display());
    Ok(root)
}

/// The `version` of the `[package]` table of a Cargo.toml, else [`FALLBACK_VERSION`].
fn package_version(manifest: &Path) -> Result<String> {
    let text = fs::read_to_string(manifest).map_err(|e| format!("cannot read {}: {e}", manifest.display()))?;
    Ok(package_version_of(&text).unwrap_or_else(|| FALLBACK_VERSION.to_owned()))
}

/// The `version = "..."` line of the `[package]` table.
fn package_version_of(toml: &str) -> Option<String> {
    let mut in_package = false;
    for line in toml.lines().map(str::trim) {
        if line.starts_with('[') {
            in_package = line == "[package]";
        } else if in_package
            && let Some(value) = line.strip_prefix("version").and_then(|rest| rest.trim_start().strip_prefix('='))
        {
            let value = value.trim().strip_prefix('"')?;
            return Some(value[..value.find('"')?].to_owned());
        }
    }
    None
}

/// The packaged modelDescription.xml with the model's start values and experiment.
fn model_description(packaged: &str, model: &Model) -> Result<String> {
    let mut xml = packaged.to_owned();
    for (name, value) in model.start_values {
        xml = set_start(&xml, name, value).map_err(|e| format!("model {}: {e}", model.name))?;
    }
    set_default_experiment(&xml, model).map_err(|e| format!("model {}: {e}", model.name))
}

/// Sets the `start` attribute of the type element of ScalarVariable `name`.
/// The value must be a number or `true`/`false`; the variable must exist once
/// and already have a start value (so only declared defaults are replaced).
fn set_start(xml: &str, name: &str, value: &str) -> Result<String> {
    if value.parse::<f64>().is_err() && value != "true" && value != "false" {
        return Err(format!("start value {value:?} of {name} is neither a number nor true/false"));
    }
    let open = format!("<ScalarVariable name=\"{name}\"");
    let begin = xml.find(&open).ok_or_else(|| format!("no ScalarVariable {name} in modelDescription.xml"))?;
    if xml[begin + open.len()..].contains(&open) {
        return Err(format!("ScalarVariable {name} appears twice in modelDescription.xml"));
    }
    let end =
        begin + xml[begin..].find("</ScalarVariable>").ok_or_else(|| format!("ScalarVariable {name} is not closed"))?;
    let element = ["<Real", "<Boolean", "<Integer", "<Enumeration", "<String"]
        .iter()
        .filter_map(|tag| xml[begin..end].find(tag))
        .min()
        .map(|offset| begin + offset)
        .ok_or_else(|| format!("ScalarVariable {name} has no type element"))?;
    let attribute = " start=\"";
    let value_begin = element
        + xml[element..end].find(attribute).ok_or_else(|| format!("ScalarVariable {name} has no start value"))?
        + attribute.len();
    let value_end =
        value_begin + xml[value_begin..end].find('"').ok_or_else(|| format!("start of {name} is not closed"))?;
    Ok(format!("{}{value}{}", &xml[..value_begin], &xml[value_end..]))
}

/// Replaces the DefaultExperiment element with the model's `_ref.opt` settings.
fn set_default_experiment(xml: &str, model: &Model) -> Result<String> {
    let begin = xml.find("<DefaultExperiment").ok_or("no DefaultExperiment in modelDescription.xml")?;
    let end = begin + xml[begin..].find("/>").ok_or("DefaultExperiment is not an empty element")? + 2;
    Ok(format!(
        "{}<DefaultExperiment startTime=\"{}\" stopTime=\"{}\" tolerance=\"{}\" stepSize=\"{}\"/>{}",
        &xml[..begin],
        model.start_time,
        model.stop_time,
        model.rel_tol,
        model.step_size,
        &xml[end..]
    ))
}

/// The folders under `binaries/` of an FMU, sorted.
fn fmu_platforms(archive_path: &Path) -> Result<Vec<String>> {
    let file = fs::File::open(archive_path).map_err(|e| format!("cannot open {}: {e}", archive_path.display()))?;
    let archive = ZipArchive::new(io::BufReader::new(file)).map_err(zip_error(archive_path))?;
    let mut platforms = Vec::new();
    for name in archive.file_names() {
        let name = name.map_err(zip_error(archive_path))?;
        if let Some((dir, file)) = name.strip_prefix("binaries/").and_then(|rest| rest.split_once('/'))
            && !dir.is_empty()
            && !file.is_empty()
            && !platforms.iter().any(|p| p == dir)
        {
            platforms.push(dir.to_owned());
        }
    }
    platforms.sort();
    if platforms.is_empty() {
        return Err(format!("{} has no binaries", archive_path.display()));
    }
    Ok(platforms)
}

/// The text of a zip entry.
fn read_entry(archive_path: &Path, name: &str) -> Result<String> {
    let file = fs::File::open(archive_path).map_err(|e| format!("cannot open {}: {e}", archive_path.display()))?;
    let mut archive =
        ZipArchive::new(io::BufReader::new(file)).map_err(|e| format!("reading {}: {e}", archive_path.display()))?;
    let mut entry = archive.by_name(name).map_err(|e| format!("{} in {}: {e}", name, archive_path.display()))?;
    let mut text = String::new();
    entry.read_to_string(&mut text).map_err(|e| format!("reading {} in {}: {e}", name, archive_path.display()))?;
    Ok(text)
}

/// Copies the FMU at `source` to `dest`, with `modelDescription.xml` replaced
/// by `xml`; every other entry is copied raw (same compressed bytes and CRC).
fn copy_fmu_with_model_description(source: &Path, dest: &Path, xml: &str) -> Result<()> {
    let file = fs::File::open(source).map_err(|e| format!("cannot open {}: {e}", source.display()))?;
    let mut archive = ZipArchive::new(io::BufReader::new(file)).map_err(zip_error(source))?;
    let out = fs::File::create(dest).map_err(|e| format!("cannot create {}: {e}", dest.display()))?;
    let mut zip = ZipWriter::new(io::BufWriter::new(out));
    let mut replaced = false;
    for index in 0..archive.len() {
        let entry = archive.by_index_raw(index).map_err(zip_error(source))?;
        // The top-level file and its copy in resources/ (read by the binary
        // when a master extracts only resources/ and binaries/, as fmpy does).
        let name: String = String::from(&*entry.name().map_err(zip_error(source))?);
        if name == "modelDescription.xml" || name == "resources/modelDescription.xml" {
            let options =
                SimpleFileOptions::default().compression_method(CompressionMethod::Deflated).unix_permissions(0o644);
            drop(entry);
            zip.start_file(&*name, options).map_err(zip_error(dest))?;
            zip.write_all(xml.as_bytes()).map_err(|e| format!("writing {}: {e}", dest.display()))?;
            replaced = true;
        } else {
            zip.raw_copy_file(entry).map_err(zip_error(dest))?;
        }
    }
    if !replaced {
        return Err(format!("{} has no modelDescription.xml", source.display()));
    }
    zip.finish()
        .map_err(zip_error(dest))?
        .into_inner()
        .map_err(|e| format!("writing {}: {}", dest.display(), e.into_error()))?
        .sync_all()
        .map_err(|e| format!("writing {}: {e}", dest.display()))
}

/// A zip error as a message naming the archive.
fn zip_error(path: &Path) -> impl Fn(zip::result::ZipError) -> String + '_ {
    move |e| format!("{}: {e}", path.display())
}

/// Writes a text file, naming it in the error.
/// `<Model>_ref.opt`: the four required elements, `Name, value` per line.
fn ref_opt(model: &Model) -> String {
    format!(
        "StartTime, {}\nStopTime, {}\nStepSize, {}\nRelTol, {}\n",
        model.start_time, model.stop_time, model.step_size, model.rel_tol
    )
}

/// A JSON string literal.
fn json_string(text: &str) -> String {
    let mut out = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if u32::from(c) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The model's entry of models.json; numbers are written as in the table.
fn model_json(model: &Model, dirs: &[PathBuf]) -> String {
    let dirs: Vec<String> = dirs.iter().map(|d| json_string(&d.to_string_lossy())).collect();
    let starts: Vec<String> =
        model.start_values.iter().map(|(name, value)| format!("{}: {value}", json_string(name))).collect();
    format!(
        "    {{\n      \"name\": {},\n      \"dirs\": [{}],\n      \"start_values\": {{{}}},\n      \
         \"StartTime\": {}, \"StopTime\": {}, \"StepSize\": {}, \"RelTol\": {},\n      \"road\": {}\n    }}",
        json_string(model.name),
        dirs.join(", "),
        starts.join(", "),
        model.start_time,
        model.stop_time,
        model.step_size,
        model.rel_tol,
        model.road.json()
    )
}

/// The model directory's README.md.
fn readme(
    model: &Model,
    fmi_type: &str,
    platform: &str,
    platforms: &[String],
    version: &str,
    model_identifier: &str,
) -> String {
    let interface = if fmi_type == "cs" { "Co-Simulation" } else { "Model Exchange" };
    let starts = if model.start_values.is_empty() {
        "none: every parameter has the packaged default".to_owned()
    } else {
        model.start_values.iter().map(|(name, value)| format!("`{name} = {value}`")).collect::<Vec<_>>().join(", ")
    };
    let name = model.name;
    let all = platforms.join(", ");
    format!(
        "# {name}\n\
         \n\
         QuarterCar {version}, FMI 2.0 {interface}, {platform}: a linear quarter-car suspension model \
         (body m_A, wheel m_R, suspension c_A/d_A, tyre c_R/d_R; inputs road `y_S` and actuator force `F_A`). \
         The FMU holds the binaries for {all}; the directories of these platforms hold the same files.\n\
         \n\
         {about}\n\
         \n\
         - Parameters set in this copy's modelDescription.xml (start values; the binary and GUID are those \
         of the packaged `{model_identifier}.fmu`): {starts}.\n\
         - Input (`{name}_in.csv`): {road}; `F_A = 0`. The road is sampled every StepSize and held; \
         each change is written as a repeated time point, so the linear interpolation of the Cross-Check \
         rules gives the held signal exactly.\n\
         - Options (`{name}_ref.opt`): StartTime {start}, StopTime {stop}, StepSize {step} (communication \
         step / output interval), RelTol {tol}.\n\
         - Reference (`{name}_ref.csv`, all outputs at every StepSize, values just before the input changes \
         at that instant): not computed by the FMU but by `scripts/cross_check_refs.py` from the model \
         equations with numpy/scipy, the exact zero-order-hold solution (matrix exponential). The FMU \
         steps Co-Simulation exactly and must match it to round-off; Model Exchange matches it to the \
         integrator's tolerance.\n\
         \n\
         Regenerate and check with `cargo xtask cross-check` in the QuarterCar repository (see its \
         docs/tools.md, \"FMI Cross-Check tree\").\n",
        about = model.about,
        road = model.road.describe(),
        start = model.start_time,
        stop = model.stop_time,
        step = model.step_size,
        tol = model.rel_tol,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<fmiModelDescription guid="{g}">
  <DefaultExperiment startTime="0" stopTime="2" stepSize="1e-3"/>
  <ModelVariables>
    <ScalarVariable name="m_A" valueReference="1" description="a start=&quot;x&quot;">
      <Real unit="kg" start="317.5" min="0"/></ScalarVariable>
    <ScalarVariable name="m_A2" valueReference="2">
      <Real unit="kg" start="1"/></ScalarVariable>
    <ScalarVariable name="bodyFixed" valueReference="8">
      <Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="y_A" valueReference="20">
      <Real unit="m"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn sets_only_the_named_start_value() {
        let xml = set_start(XML, "m_A", "80").unwrap();
        assert!(xml.contains(r#"<Real unit="kg" start="80" min="0"/>"#));
        assert!(xml.contains(r#"<Real unit="kg" start="1"/>"#));
        assert_eq!(xml.len(), XML.len() - 3);
        let xml = set_start(&xml, "bodyFixed", "true").unwrap();
        assert!(xml.contains(r#"<Boolean start="true"/>"#));
    }

    #[test]
    fn refuses_unknown_variables_bad_values_and_missing_starts() {
        assert!(set_start(XML, "m_B", "1").unwrap_err().contains("no ScalarVariable m_B"));
        assert!(set_start(XML, "m_A", "x\"").unwrap_err().contains("neither a number"));
        assert!(set_start(XML, "y_A", "1").unwrap_err().contains("no start value"));
    }

    #[test]
    fn replaces_default_experiment() {
        let xml = set_default_experiment(XML, &MODELS[0]).unwrap();
        assert!(xml.contains(r#"<DefaultExperiment startTime="0" stopTime="1" tolerance="1e-6" stepSize="2e-3"/>"#));
        assert!(!xml.contains("stopTime=\"2\""));
    }

    #[test]
    fn reads_package_version() {
        let toml = "[workspace]\nversion = \"9\"\n[package]\nname = \"q\"\nversion = \"1.2.3\"\n[dependencies]\n";
        assert_eq!(package_version_of(toml).as_deref(), Some("1.2.3"));
        assert_eq!(package_version_of("[package]\nname = \"q\"\n"), None);
    }

    #[test]
    fn models_are_valid_and_have_at_most_500_steps() {
        assert!(MODELS.len() >= 3);
        for model in &MODELS {
            let number = |s: &str| s.parse::<f64>().unwrap();
            let steps = (number(model.stop_time) - number(model.start_time)) / number(model.step_size);
            assert!((steps - steps.round()).abs() < 1e-9 && steps <= 500.0, "{}: {steps} steps", model.name);
            for (name, value) in model.start_values {
                set_start(include_str!("../../modelDescription.xml"), name, value).unwrap();
            }
        }
    }

    #[test]
    fn json_strings_are_escaped() {
        assert_eq!(json_string("a\"b\\c\n"), r#""a\"b\\c\u000a""#);
    }
}
