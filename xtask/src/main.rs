//! Developer commands for QuarterCar, run as `cargo xtask <command>`.
//!
//! * `fmu`  — build the release libraries for every platform of
//!   [`platforms::PLATFORMS`] (`--native`: the host's only) and package
//!   every FMU of `fmus.toml` as `target/fmu/<name>.fmu` (and the FMI 3.0
//!   FMUs in `target/fmu/fmi3/`).
//! * `model-structure` — write the ModelStructure (`Outputs`, `Derivatives`,
//!   `InitialUnknowns`) of `modelDescription.xml` from the physics; `fmu`
//!   refuses an XML whose lists differ from them.
//! * `add-binary` — put a binary built elsewhere (macOS) into an existing FMU.
//! * `demo` — build the FMU, set up `.venv`, and run `scripts/demo.py`, which
//!   simulates a few cases with FMPy and writes CSVs and plots to `target/demo/`.
//! * `test` — everything CI checks: formatting, clippy, the FMU, `cargo test`
//!   against the release binary, and the Python tests in `tests/python`.
//!
//! `std`, `zip`, `serde_json` and fmu-build's reader of `fmus.toml`;
//! arguments are parsed by hand.

use std::env;
use std::ffi::OsString;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::SystemTime;

mod analyze;
mod bench;
mod cross_check;
mod docs;
mod fmi3_xml;
mod model_structure;
mod platforms;
mod ssp;
mod sweep;

use fmu_build::manifest::{Fmu, Manifest};
use zip::CompressionMethod;
use zip::write::{SimpleFileOptions, ZipWriter};

/// The cargo package (and cdylib) that holds the model.
const CRATE_NAME: &str = "quartercar";

/// Python requirements for the demo and the Python tests, relative to the workspace root.
const REQUIREMENTS: &str = "tests/python/requirements.txt";

/// The usage text shown by `help` and on bad arguments.
const USAGE: &str = "\
usage: cargo xtask <command>

commands:
  fmu    build the release libraries (linux64, win64, aarch64-linux) and write the FMUs of fmus.toml
         to target/fmu/*.fmu and target/fmu/fmi3/*.fmu ([--native]: linux64 only)
  model-structure  write the ModelStructure of modelDescription.xml from the physics (fmu refuses it stale)
  add-binary  put a binary into an existing FMU: --fmu FMU --platform PLATFORM --lib LIBRARY [--out FMU]
  demo   build the FMU, set up .venv, run scripts/demo.py (output in target/demo)
  test   fmt check, clippy, FMU, cargo test, emulated platforms, Python tests (what CI runs;
         [--only STEP]: one step by its name, e.g. --only \"emulated platforms\")
  analyze  linear analysis from the physics core: [--seed] [--set NAME=VALUE ...] [--omega W ...] [--json]
  cross-check  build the FMU and write the FMI Cross-Check tree to target/cross-check
  ssp    build the FMUs and write the SSP 1.0 systems to target/ssp (ActiveSuspension, ActiveSuspensionFMI3,
         HalfCarHeave, FullVehicle, FullVehicleFMI3, ActiveFullVehicle, FullVehicleBump)
  sweep  parameter study on Dask, results and carpet plot in target/sweep ([--scheduler ADDRESS] [--grid NAME=SPEC ...]; --help)
  bench  benchmarks, not part of test: the C-ABI harness, the road master, the end-to-end runs against their flat
         twins, fmpy's FMU share ([--quick] [--baseline OLD.so] [--only c-abi,road-master,end-to-end,fmpy])
  help   show this message";

/// Errors are messages for the developer; `main` prints them and exits non-zero.
type Result<T, E = String> = std::result::Result<T, E>;

fn main() -> ExitCode {
    let args: Vec<String> = env::args().skip(1).collect();
    let result = match args.iter().map(String::as_str).collect::<Vec<_>>().as_slice() {
        ["fmu"] => Workspace::locate().and_then(|ws| build_fmu(&ws).map(|_| ())),
        ["fmu", "--native"] => {
            Workspace::locate().and_then(|ws| build_fmu_for(&ws, &platforms::selected(true)).map(|_| ()))
        }
        ["add-binary", rest @ ..] => platforms::add_binary_command(rest),
        ["model-structure"] => Workspace::locate().and_then(|ws| model_structure::command(&ws.model_description())),
        ["demo"] => Workspace::locate().and_then(|ws| demo(&ws)),
        ["test"] => Workspace::locate().and_then(|ws| test(&ws, None)),
        ["test", "--only", step] => Workspace::locate().and_then(|ws| test(&ws, Some(step))),
        ["analyze", rest @ ..] => analyze::run(rest),
        ["bench", rest @ ..] => Workspace::locate().and_then(|ws| bench::bench(&ws, rest)),
        ["cross-check"] => Workspace::locate().and_then(|ws| cross_check::cross_check(&ws).map(|_| ())),
        ["ssp"] => Workspace::locate().and_then(|ws| ssp::ssp(&ws)),
        ["sweep", rest @ ..] => Workspace::locate().and_then(|ws| sweep::sweep(&ws, rest)),
        ["help" | "-h" | "--help"] => {
            println!("{USAGE}");
            Ok(())
        }
        [] => Err(format!("no command given\n\n{USAGE}")),
        other => Err(format!("unknown arguments: {}\n\n{USAGE}", other.join(" "))),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("xtask: error: {message}");
            ExitCode::FAILURE
        }
    }
}

/// Where things are: the workspace root and cargo's target directory; and
/// the FMUs (`fmus.toml`).
struct Workspace {
    root: PathBuf,
    target: PathBuf,
    fmus: Manifest,
    /// QuarterCar's `modelIdentifier`, the name of its `fmus.toml` entry:
    /// names the archive and the shared library inside it.
    model_identifier: String,
}

impl Workspace {
    /// The root is the parent of this crate's manifest directory; the target
    /// directory is the one cargo reports (which honours `CARGO_TARGET_DIR` and
    /// `build.target-dir`), else `CARGO_TARGET_DIR`, else `<root>/target`.
    /// The manifest is read and checked against the workspace.
    fn locate() -> Result<Self> {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"))
            .parent()
            .ok_or("xtask's manifest directory has no parent")?
            .to_path_buf();
        let target = match cargo_metadata_target_dir(&root) {
            Some(dir) => dir,
            None => match env::var_os("CARGO_TARGET_DIR") {
                Some(dir) => root.join(dir),
                None => root.join("target"),
            },
        };
        let fmus = Manifest::read(&root)?;
        let model_identifier = fmus
            .packaged()
            .find(|fmu| fmu.crate_name == CRATE_NAME)
            .map(|fmu| fmu.name.clone())
            .ok_or_else(|| format!("fmus.toml: no [[fmu]] entry of the crate {CRATE_NAME}"))?;
        Ok(Self { root, target, fmus, model_identifier })
    }

    /// The release build of the QuarterCar cdylib, as cargo names it.
    fn release_library(&self) -> PathBuf {
        self.release_library_of(CRATE_NAME)
    }

    /// The release build of a package's cdylib, as cargo names it on Linux.
    fn release_library_of(&self, crate_name: &str) -> PathBuf {
        self.target.join("release").join(format!("lib{}.so", crate_name.replace('-', "_")))
    }

    /// QuarterCar's modelDescription.xml.
    fn model_description(&self) -> PathBuf {
        self.root.join("modelDescription.xml")
    }

    /// The packaged FMU.
    fn fmu_path(&self) -> PathBuf {
        self.packaged_fmu(&self.model_identifier)
    }

    /// The packaged FMI 2.0 FMU of this name.
    fn packaged_fmu(&self, name: &str) -> PathBuf {
        self.target.join("fmu").join(format!("{name}.fmu"))
    }

    /// The Python virtual environment used by `demo` and `test`.
    fn venv(&self) -> PathBuf {
        self.root.join(".venv")
    }

    /// The virtual environment's interpreter.
    fn venv_python(&self) -> PathBuf {
        self.venv().join("bin").join("python")
    }

    /// `scripts/<name>` run by the venv's interpreter, from the workspace root.
    fn script(&self, name: &str) -> Command {
        let mut cmd = Command::new(self.venv_python());
        cmd.arg(self.root.join("scripts").join(name)).current_dir(&self.root);
        cmd
    }
}

/// The cargo binary that runs us (cargo sets `CARGO` for `cargo run`).
fn cargo() -> Command {
    Command::new(env::var_os("CARGO").unwrap_or_else(|| OsString::from("cargo")))
}

/// Asks `cargo metadata` for the target directory; `None` if that fails.
fn cargo_metadata_target_dir(root: &Path) -> Option<PathBuf> {
    let output = cargo().args(["metadata", "--format-version", "1", "--no-deps"]).current_dir(root).output().ok()?;
    if !output.status.success() {
        return None;
    }
    target_directory(&output.stdout)
}

/// `target_directory` of `cargo metadata`'s JSON output.
fn target_directory(metadata: &[u8]) -> Option<PathBuf> {
    let value: serde_json::Value = serde_json::from_slice(metadata).ok()?;
    value.get("target_directory")?.as_str().map(PathBuf::from)
}

/// Renders a command for the log line printed before it runs.
fn describe(cmd: &Command) -> String {
    let mut text = cmd.get_program().to_string_lossy().into_owned();
    for arg in cmd.get_args() {
        text.push(' ');
        text.push_str(&arg.to_string_lossy());
    }
    text
}

/// Runs a command to completion, inheriting stdio; non-zero exit is an error.
fn run(cmd: &mut Command) -> Result<()> {
    let text = describe(cmd);
    eprintln!("xtask: $ {text}");
    let status = cmd.status().map_err(|e| format!("could not start `{text}`: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("`{text}` failed ({status})")) }
}

/// Reads a file, naming it in the error.
fn read(path: &Path) -> Result<Vec<u8>> {
    fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))
}

/// Write a text file, naming it in the error.
fn write_file(path: &Path, text: &str) -> Result<()> {
    fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// One file of the FMU archive.
struct Entry {
    /// Path inside the archive, with forward slashes.
    name: String,
    /// Source file on disk.
    source: PathBuf,
    /// Unix permission bits recorded in the archive.
    mode: u32,
}

/// `cargo xtask fmu`: builds the release libraries for every platform and
/// writes every FMU to target/fmu/. Returns the path of QuarterCar.fmu.
fn build_fmu(ws: &Workspace) -> Result<PathBuf> {
    build_fmu_for(ws, &platforms::selected(false))
}

/// [`build_fmu`] for the given platforms.
fn build_fmu_for(ws: &Workspace, targets: &[&platforms::Platform]) -> Result<PathBuf> {
    let xml = read(&ws.model_description())?;
    model_structure::check(&String::from_utf8_lossy(&xml))?;
    let mut build = cargo();
    build.args(["build", "--release"]);
    for spec in ws.fmus.packaged() {
        build.args(["--package", &spec.crate_name]);
    }
    run(build.current_dir(&ws.root))?;
    let crates: Vec<&str> = ws.fmus.packaged().map(|spec| spec.crate_name.as_str()).collect();
    platforms::build_cross(ws, targets, &crates)?;
    for spec in ws.fmus.packaged() {
        package_fmu(ws, spec, targets)?;
        if spec.has_fmi3() {
            fmi3_xml::package_fmu3(ws, spec, targets)?;
        }
    }
    platforms::report(ws, targets, &ws.model_identifier)?;
    Ok(ws.fmu_path())
}

/// Writes `<modelIdentifier>.fmu` with the built library of every platform
/// (the manifest has checked the model description's identifier).
fn package_fmu(ws: &Workspace, spec: &Fmu, targets: &[&platforms::Platform]) -> Result<PathBuf> {
    let id = spec.name.as_str();
    let model_description = ws.root.join(&spec.model_description);
    let xml = String::from_utf8(read(&model_description)?)
        .map_err(|_| format!("{} is not UTF-8", model_description.display()))?;

    // The packaged XML and documentation name the platforms this FMU holds.
    let dirs: Vec<&str> = targets.iter().map(|p| p.fmi2_dir).collect();
    let stage = ws.target.join("fmu-binaries").join(id);
    fs::create_dir_all(&stage).map_err(|e| format!("cannot create {}: {e}", stage.display()))?;
    let packaged_xml = stage.join("modelDescription.xml");
    write_file(&packaged_xml, &platforms::annotate_model_description(&xml, &dirs)?)?;
    let documentation = docs::write_index(&ws.root, &ws.target, id, &xml)?;
    let html =
        String::from_utf8(read(&documentation)?).map_err(|_| format!("{} is not UTF-8", documentation.display()))?;
    let packaged_html = stage.join("index.html");
    write_file(&packaged_html, &platforms::annotate_documentation(&html, &dirs, false)?)?;

    let mut entries = vec![
        Entry { name: "modelDescription.xml".to_owned(), source: packaged_xml.clone(), mode: 0o644 },
        // The binary reads its start values from the packaged XML; masters
        // such as fmpy extract only resources/ and binaries/, so a copy lives there.
        Entry { name: "resources/modelDescription.xml".to_owned(), source: packaged_xml, mode: 0o644 },
    ];
    for platform in targets {
        entries.push(Entry {
            name: format!("binaries/{}/{}", platform.fmi2_dir, platform.fmu_binary_name(id)),
            source: platforms::stage(ws, platform, &spec.crate_name, id, spec.has_fmi3())?,
            mode: 0o755,
        });
    }
    entries.push(Entry { name: "documentation/index.html".to_owned(), source: packaged_html, mode: 0o644 });

    let fmu = ws.packaged_fmu(id);
    write_zip(&fmu, &entries)?;
    let size = fs::metadata(&fmu).map_err(|e| format!("{}: {e}", fmu.display()))?.len();
    eprintln!("xtask: {} ({size} bytes; {})", fmu.display(), dirs.join(", "));
    println!("{}", fmu.display());
    Ok(fmu)
}

/// Writes a deflate-compressed zip of `entries` to `path`, via a temporary
/// file renamed into place, so a failed run never leaves a truncated FMU and
/// concurrent runs do not trip over each other's partial files.
fn write_zip(path: &Path, entries: &[Entry]) -> Result<()> {
    let dir = path.parent().ok_or("FMU path has no parent directory")?;
    fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut partial_name = path.file_name().ok_or("FMU path has no file name")?.to_owned();
    partial_name.push(format!(".partial-{}", std::process::id()));
    let partial = dir.join(partial_name);

    let write = || -> Result<()> {
        let file = fs::File::create(&partial).map_err(|e| format!("cannot create {}: {e}", partial.display()))?;
        let mut zip = ZipWriter::new(io::BufWriter::new(file));
        let zip_error = |e: zip::result::ZipError| format!("writing {}: {e}", partial.display());
        let io_error = |e: io::Error| format!("writing {}: {e}", partial.display());
        for entry in entries {
            let data = read(&entry.source)?;
            let options = SimpleFileOptions::default()
                .compression_method(CompressionMethod::Deflated)
                .unix_permissions(entry.mode);
            zip.start_file(entry.name.as_str(), options).map_err(zip_error)?;
            zip.write_all(&data).map_err(io_error)?;
        }
        zip.finish()
            .map_err(zip_error)?
            .into_inner()
            .map_err(|e| io_error(e.into_error()))?
            .sync_all()
            .map_err(io_error)
    };

    match write() {
        Ok(()) => fs::rename(&partial, path)
            .map_err(|e| format!("cannot rename {} to {}: {e}", partial.display(), path.display())),
        Err(e) => {
            // Best effort: the error that matters is the one being returned.
            let _ = fs::remove_file(&partial);
            Err(e)
        }
    }
}

/// Makes sure `.venv` exists and has the pinned requirements installed.
///
/// The venv is created with `python3 -m venv` if its interpreter is missing.
/// Requirements are (re)installed when the stamp file `.venv/.requirements-stamp`
/// is missing or older than `tests/python/requirements.txt`.
fn ensure_venv(ws: &Workspace) -> Result<()> {
    let venv = ws.venv();
    let python = ws.venv_python();
    let stamp = venv.join(".requirements-stamp");
    let requirements = ws.root.join(REQUIREMENTS);

    if !python.exists() {
        // A stale stamp from a broken venv must not skip the install.
        let _ = fs::remove_file(&stamp);
        run(Command::new("python3").arg("-m").arg("venv").arg(&venv).current_dir(&ws.root))?;
    }

    let modified = |path: &Path| -> Option<SystemTime> { fs::metadata(path).ok()?.modified().ok() };
    let requirements_time = modified(&requirements).ok_or_else(|| format!("cannot read {}", requirements.display()))?;
    let up_to_date = modified(&stamp).is_some_and(|stamp_time| stamp_time >= requirements_time);
    if up_to_date {
        return Ok(());
    }

    run(Command::new(&python)
        .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check", "-r"])
        .arg(&requirements)
        .current_dir(&ws.root))?;
    fs::write(&stamp, format!("installed from {REQUIREMENTS}; delete this file to reinstall\n"))
        .map_err(|e| format!("cannot write {}: {e}", stamp.display()))
}

/// Debian packages the Python tests need: ecospy (an SSP master) loads
/// libtbb.so.12 from libtbb12. Installed with apt-get when missing (CI runs
/// as root on a fresh machine); elsewhere the error names the package.
fn ensure_system_packages() -> Result<()> {
    let listed = Command::new("ldconfig").arg("-p").output().map_err(|e| format!("cannot run ldconfig: {e}"))?;
    if String::from_utf8_lossy(&listed.stdout).contains("libtbb.so.12") {
        return Ok(());
    }
    run(Command::new("apt-get").args(["update", "-qq"]))
        .and_then(|()| run(Command::new("apt-get").args(["install", "-y", "-qq", "libtbb12"])))
        .map_err(|e| format!("{e}\nlibtbb12 is needed by ecospy: install it with `apt-get install libtbb12` (as root)"))
}

/// `cargo xtask demo`: FMU, venv, then `scripts/demo.py <fmu> <target/demo>`.
fn demo(ws: &Workspace) -> Result<()> {
    let fmu = build_fmu(ws)?;
    ensure_venv(ws)?;
    run(ws.script("demo.py").arg(&fmu).arg(ws.target.join("demo")))
}

/// Absolute form of a path that exists, naming it in the error.
fn absolute(path: &Path) -> Result<PathBuf> {
    fs::canonicalize(path).map_err(|e| format!("cannot resolve {}: {e}", path.display()))
}

/// One step of `cargo xtask test`.
struct Step<'a> {
    /// Short name for the progress and error lines.
    name: &'static str,
    /// What to do about a failure, if there is a standard fix.
    hint: Option<&'static str>,
    /// The work.
    run: Box<dyn Fn() -> Result<()> + 'a>,
}

/// `cargo xtask test`: every check, in order, stopping at the first failure;
/// with `only`, the step of that name alone (its inputs must be built already).
fn test(ws: &Workspace, only: Option<&str>) -> Result<()> {
    let steps = [
        Step {
            name: "formatting",
            hint: Some("run `cargo fmt --all` to fix"),
            run: Box::new(|| run(cargo().args(["fmt", "--all", "--check"]).current_dir(&ws.root))),
        },
        Step {
            name: "clippy",
            hint: None,
            run: Box::new(|| {
                run(cargo()
                    .args(["clippy", "--workspace", "--all-targets", "--", "-D", "warnings"])
                    .current_dir(&ws.root))
            }),
        },
        Step {
            name: "documentation",
            hint: Some("escape brackets that are not links, e.g. units: `\\[m\\]`"),
            run: Box::new(|| {
                run(cargo()
                    .args(["doc", "--workspace", "--no-deps"])
                    .env("RUSTDOCFLAGS", "-D warnings")
                    .current_dir(&ws.root))
            }),
        },
        Step { name: "FMU packaging", hint: None, run: Box::new(|| build_fmu(ws).map(|_| ())) },
        Step {
            name: "cargo test",
            hint: None,
            run: Box::new(|| {
                let mut cmd = cargo();
                cmd.args(["test", "--workspace"]).current_dir(&ws.root);
                for spec in ws.fmus.packaged() {
                    cmd.env(spec.library_env(), absolute(&ws.release_library_of(&spec.crate_name))?);
                }
                run(&mut cmd)
            }),
        },
        Step {
            name: "emulated platforms",
            hint: None,
            run: Box::new(|| platforms::emulated_tests(ws, &platforms::selected(false), &ws.model_identifier)),
        },
        Step { name: "system packages", hint: None, run: Box::new(ensure_system_packages) },
        Step { name: "Python environment", hint: None, run: Box::new(|| ensure_venv(ws)) },
        Step { name: "cross-check tree", hint: None, run: Box::new(|| cross_check::cross_check(ws).map(|_| ())) },
        Step { name: "SSP systems", hint: None, run: Box::new(|| ssp::ssp(ws)) },
        Step { name: "Python tests", hint: None, run: Box::new(|| python_tests(ws)) },
    ];

    let total = steps.len();
    if let Some(only) = only
        && !steps.iter().any(|step| step.name == only)
    {
        let names: Vec<&str> = steps.iter().map(|step| step.name).collect();
        return Err(format!("no test step {only:?}; the steps: {}", names.join(", ")));
    }
    for (index, step) in steps.iter().enumerate() {
        if only.is_some_and(|only| only != step.name) {
            continue;
        }
        let number = index + 1;
        let name = step.name;
        eprintln!("xtask: ==> [{number}/{total}] {name}");
        (step.run)().map_err(|e| {
            let hint = step.hint.map(|h| format!("; {h}")).unwrap_or_default();
            format!("test step {number}/{total} ({name}) failed: {e}{hint}")
        })?;
    }
    if only.is_none() {
        eprintln!("xtask: all {total} test steps passed");
    }
    Ok(())
}

/// Runs pytest on `tests/python` with `<NAME>_FMU` set to each packaged FMU
/// of `fmus.toml` (`QUARTERCAR_FMU`, ...).
/// A run that collects no tests (pytest's exit code 5) counts as a failure.
fn python_tests(ws: &Workspace) -> Result<()> {
    // The spectral discretization of the core, for test_discretization.py.
    let dump = ws.target.join("discretization.json");
    let out = cargo()
        .args(["run", "--quiet", "--release", "--example", "discretization_dump"])
        .current_dir(&ws.root)
        .output()
        .map_err(|e| format!("could not run the discretization_dump example: {e}"))?;
    if !out.status.success() {
        return Err(format!("the discretization_dump example failed: {}", String::from_utf8_lossy(&out.stderr)));
    }
    fs::write(&dump, &out.stdout).map_err(|e| format!("{}: {e}", dump.display()))?;
    let mut cmd = Command::new(ws.venv_python());
    cmd.args(["-m", "pytest", "-q", "tests/python"]);
    for spec in ws.fmus.packaged() {
        cmd.env(spec.fmu_env(), absolute(&ws.packaged_fmu(&spec.name))?);
    }
    cmd.env("QUARTERCAR_CROSS_CHECK", ws.target.join("cross-check"))
        .env("QUARTERCAR_SSP", ws.target.join("ssp"))
        .env("QUARTERCAR_DISCRETIZATION", &dump)
        .current_dir(&ws.root);
    let text = describe(&cmd);
    eprintln!("xtask: $ {text}");
    let status = cmd.status().map_err(|e| format!("could not start `{text}`: {e}"))?;
    match status.code() {
        Some(0) => Ok(()),
        Some(5) => Err("pytest collected no tests in tests/python".to_owned()),
        _ => Err(format!("`{text}` failed ({status})")),
    }
}

#[cfg(test)]
mod tests {
    use super::target_directory;
    use std::path::Path;

    #[test]
    fn reads_the_target_directory() {
        let json = br#"{"packages":[],"target_directory":"/work/main/target","version":1}"#;
        assert_eq!(target_directory(json).as_deref(), Some(Path::new("/work/main/target")));
    }

    #[test]
    fn unescapes_the_target_directory() {
        let json = r#"{"target_directory":"C:\\a \"b\"\/c\u00e9"}"#;
        assert_eq!(target_directory(json.as_bytes()).as_deref(), Some(Path::new("C:\\a \"b\"/c\u{e9}")));
    }

    #[test]
    fn a_missing_field_or_bad_json_is_none() {
        assert_eq!(target_directory(br#"{"x":"y"}"#), None);
        assert_eq!(target_directory(br#"{"target_directory":"abc"#), None);
        assert_eq!(target_directory(br#"{"target_directory":3}"#), None);
    }
}
