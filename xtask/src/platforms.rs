//! The platforms the FMUs are built for, and how each is built, checked and
//! tested.
//!
//! [`PLATFORMS`] is the one table: the FMI 2.0 `binaries/` folder, the FMI 3.0
//! platform tuple, the Rust target, the linker and binutils, and the runner
//! that executes the target's programs here (the host itself, Wine, or
//! qemu-user). linux64 is built by the workspace's own toolchain; the others
//! by Debian's `rustc-web` (the only compiler here whose sysroot has the
//! standard library's sources) with `-Z build-std`, into `target/cross/`,
//! where the built standard library stays cached between runs.
//!
//! Every binary goes into the FMU stripped of debug information, after two
//! checks: it exports exactly the FMI 2.0 functions ([`FMI2_FUNCTIONS`]) and
//! it imports only system libraries (for Windows: no MinGW runtime DLL).

use std::collections::BTreeSet;
use std::ffi::OsString;
use std::fs;
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::process::Command;

use zip::write::{SimpleFileOptions, ZipWriter};
use zip::{CompressionMethod, ZipArchive};

use super::{Result, Workspace, absolute, cargo, describe, run};

/// How a platform's programs are run on this (x86-64 Linux) machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Runner {
    /// Directly.
    Host,
    /// Under Wine (`/usr/lib/wine/wine64`, a private prefix in target/cross/).
    Wine,
    /// Under qemu-user, with `-L` at the root of the target's C library.
    Qemu { emulator: &'static str, sysroot: &'static str },
}

/// One platform of the FMUs.
pub(crate) struct Platform {
    /// The FMI 2.0 folder under `binaries/`.
    pub(crate) fmi2_dir: &'static str,
    /// The FMI 3.0 platform tuple (the `binaries/` folder of an FMI 3.0 FMU).
    #[allow(dead_code)] // for the FMI 3.0 FMUs; FMI 2.0 uses fmi2_dir
    pub(crate) fmi3_tuple: &'static str,
    /// The Rust target triple.
    pub(crate) rust_target: &'static str,
    /// Built by the workspace's toolchain (the host) rather than by `rustc-web`.
    pub(crate) native: bool,
    /// The C compiler that links for the target (None: cargo's default).
    pub(crate) linker: Option<&'static str>,
    /// Extra rustc flags for the target.
    pub(crate) rustflags: &'static str,
    /// Prefix of the target's binutils (`strip`, `objdump`, `nm`).
    pub(crate) binutils: &'static str,
    /// File name of a cdylib as cargo writes it: prefix and suffix.
    pub(crate) lib_prefix: &'static str,
    pub(crate) lib_suffix: &'static str,
    /// Runs the target's programs here.
    pub(crate) runner: Runner,
    /// Debian packages needed to build for the platform and to run its programs.
    pub(crate) packages: &'static [&'static str],
    /// The libraries the binary may import: the system's own (lower case).
    pub(crate) system_libraries: &'static [&'static str],
}

/// The system libraries of a glibc Linux a Rust cdylib may link.
const LINUX_SYSTEM_LIBRARIES: &[&str] = &[
    "libc.so.6",
    "libm.so.6",
    "libgcc_s.so.1",
    "libpthread.so.0",
    "libdl.so.2",
    "librt.so.1",
    "ld-linux-x86-64.so.2",
    "ld-linux-aarch64.so.1",
];

/// The platforms built by `cargo xtask fmu`; the first is the host's.
pub(crate) const PLATFORMS: [Platform; 3] = [
    Platform {
        fmi2_dir: "linux64",
        fmi3_tuple: "x86_64-linux",
        rust_target: "x86_64-unknown-linux-gnu",
        native: true,
        linker: None,
        rustflags: "",
        binutils: "",
        lib_prefix: "lib",
        lib_suffix: ".so",
        runner: Runner::Host,
        packages: &[],
        system_libraries: LINUX_SYSTEM_LIBRARIES,
    },
    Platform {
        fmi2_dir: "win64",
        fmi3_tuple: "x86_64-windows",
        rust_target: "x86_64-pc-windows-gnu",
        native: false,
        linker: Some("x86_64-w64-mingw32-gcc"),
        // libgcc and winpthread linked statically: the DLL then needs no
        // libgcc_s_seh-1.dll or libwinpthread-1.dll beside it.
        rustflags: "-C target-feature=+crt-static -C link-arg=-static-libgcc -C link-arg=-static",
        binutils: "x86_64-w64-mingw32-",
        lib_prefix: "",
        lib_suffix: ".dll",
        runner: Runner::Wine,
        packages: &["gcc-mingw-w64-x86-64", "wine64"],
        // DLLs of every Windows 10 and later (bcryptprimitives.dll has ProcessPrng).
        system_libraries: &[
            "kernel32.dll",
            "ntdll.dll",
            "msvcrt.dll",
            "bcryptprimitives.dll",
            "advapi32.dll",
            "userenv.dll",
            "ws2_32.dll",
            "api-ms-win-core-synch-l1-2-0.dll",
        ],
    },
    Platform {
        fmi2_dir: "aarch64-linux",
        fmi3_tuple: "aarch64-linux",
        rust_target: "aarch64-unknown-linux-gnu",
        native: false,
        linker: Some("aarch64-linux-gnu-gcc"),
        rustflags: "",
        binutils: "aarch64-linux-gnu-",
        lib_prefix: "lib",
        lib_suffix: ".so",
        runner: Runner::Qemu { emulator: "qemu-aarch64", sysroot: "/usr/aarch64-linux-gnu" },
        packages: &["gcc-aarch64-linux-gnu", "libc6-dev-arm64-cross", "qemu-user"],
        system_libraries: LINUX_SYSTEM_LIBRARIES,
    },
];

/// Debian packages for every cross build: the compiler with the standard
/// library's sources, and its cargo.
const CROSS_TOOLCHAIN_PACKAGES: &[&str] = &["rustc-web", "rust-web-src", "cargo-web", "binutils"];

/// The cross toolchain's programs (from rustc-web and cargo-web).
const CROSS_RUSTC: &str = "/usr/bin/rustc";
const CROSS_RUSTDOC: &str = "/usr/bin/rustdoc";
const CROSS_CARGO: &str = "/usr/bin/cargo";

/// Debian's Wine 8.0 installs its loader here, not on PATH.
const WINE: &str = "/usr/lib/wine/wine64";
const WINESERVER: &str = "/usr/lib/wine/wineserver";

/// The test suites that `cargo xtask test` also runs under Wine and qemu-user,
/// as `--test` targets of the quartercar package. The one list: rename here
/// when the suites are renamed. Every `--test` target of the package is here
/// or in [`NATIVE_ONLY_TESTS`] (checked against `cargo metadata`).
pub(crate) const EMULATED_TESTS: &[&str] = &[
    "c_abi",
    "bad_input",
    "fmu_state",
    "conformance",
    "complete_fmi",
    "alloc",
    "model_description_checks",
    "freed_states",
    "expm_fallbacks",
    "initial_unknowns",
];

/// The quartercar package's test targets that run natively only, with the reason.
const NATIVE_ONLY_TESTS: &[(&str, &str)] = &[
    ("long_run", "10^8 steps (minutes natively, hours emulated) and the resident memory from Linux's /proc"),
    ("robustness", "every case is a child process watched for Linux signals; qemu-user cannot run a child"),
];

/// Unit tests of the workspace's libraries (the package, its lib target's
/// name; the model trait and the FMI 3.0 layer have none), run there too: the physics with the
/// contact modes, the road, the discretization and the stepping, the QuarterCar binding with the
/// corner, Skyhook, Body, the FMI core with the instance registry (its two-thread tests, on each
/// platform), the FMI 2.0 layer's resource URIs.
const EMULATED_UNIT_TESTS: &[(&str, &str)] = &[
    ("quartercar-physics", "quartercar_physics"),
    ("quartercar", "quartercar"),
    ("skyhook", "skyhook"),
    ("body", "body"),
    ("fmi-core", "fmi_core"),
    ("fmi2", "fmi2"),
];

/// Random call sequences per FMU in the emulated conformance suite
/// (`CONFORMANCE_SEQUENCES`; the native run does more, see tests/conformance/random).
const EMULATED_RANDOM_SEQUENCES: &str = "300";

/// Tests that cannot run under a runner, with the reason (passed as `--skip`).
fn skipped_tests(runner: Runner) -> &'static [(&'static str, &'static str)] {
    match runner {
        // qemu-user emulates one process: a child started with execve is an
        // aarch64 program the host kernel cannot run (no binfmt_misc here).
        Runner::Qemu { .. } => &[(
            "serialized_state_restores_in_another_process",
            "re-runs the test binary as a child process, which qemu-user cannot follow",
        )],
        Runner::Host | Runner::Wine => &[],
    }
}

/// The FMI 2.0 functions (FMI 2.0.4, section 2.1 and chapters 3 and 4): the
/// exports every binary must have, no more and no fewer.
pub(crate) const FMI2_FUNCTIONS: [&str; 44] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// The FMI 3.0 functions (FMI 3.0, fmi3FunctionTypes.h): the further exports
/// of a binary that also implements FMI 3.0, no more and no fewer.
pub(crate) const FMI3_FUNCTIONS: [&str; 75] = [
    "fmi3ActivateModelPartition",
    "fmi3CompletedIntegratorStep",
    "fmi3DeserializeFMUState",
    "fmi3DoStep",
    "fmi3EnterConfigurationMode",
    "fmi3EnterContinuousTimeMode",
    "fmi3EnterEventMode",
    "fmi3EnterInitializationMode",
    "fmi3EnterStepMode",
    "fmi3EvaluateDiscreteStates",
    "fmi3ExitConfigurationMode",
    "fmi3ExitInitializationMode",
    "fmi3FreeFMUState",
    "fmi3FreeInstance",
    "fmi3GetAdjointDerivative",
    "fmi3GetBinary",
    "fmi3GetBoolean",
    "fmi3GetClock",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetContinuousStates",
    "fmi3GetDirectionalDerivative",
    "fmi3GetEventIndicators",
    "fmi3GetFMUState",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt16",
    "fmi3GetInt32",
    "fmi3GetInt64",
    "fmi3GetInt8",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetOutputDerivatives",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3GetString",
    "fmi3GetUInt16",
    "fmi3GetUInt32",
    "fmi3GetUInt64",
    "fmi3GetUInt8",
    "fmi3GetVariableDependencies",
    "fmi3GetVersion",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateScheduledExecution",
    "fmi3Reset",
    "fmi3SerializeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SetBinary",
    "fmi3SetBoolean",
    "fmi3SetClock",
    "fmi3SetContinuousStates",
    "fmi3SetDebugLogging",
    "fmi3SetFMUState",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt16",
    "fmi3SetInt32",
    "fmi3SetInt64",
    "fmi3SetInt8",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3SetString",
    "fmi3SetTime",
    "fmi3SetUInt16",
    "fmi3SetUInt32",
    "fmi3SetUInt64",
    "fmi3SetUInt8",
    "fmi3Terminate",
    "fmi3UpdateDiscreteStates",
];

/// Which platforms a command builds.
pub(crate) fn selected(native_only: bool) -> Vec<&'static Platform> {
    PLATFORMS.iter().filter(|p| p.native || !native_only).collect()
}

/// The host's platform (the first of [`PLATFORMS`]).
pub(crate) fn host() -> &'static Platform {
    &PLATFORMS[0]
}

impl Platform {
    /// The file name of the binary inside the FMU.
    pub(crate) fn fmu_binary_name(&self, model_identifier: &str) -> String {
        format!("{model_identifier}{}", binary_suffix(self.fmi2_dir).unwrap_or(self.lib_suffix))
    }

    /// Where cargo writes the release cdylib of `crate_name` for this platform.
    pub(crate) fn built_library(&self, ws: &Workspace, crate_name: &str) -> PathBuf {
        let dir =
            if self.native { ws.target.join("release") } else { cross_dir(ws).join(self.rust_target).join("release") };
        dir.join(format!("{}{crate_name}{}", self.lib_prefix, self.lib_suffix))
    }

    /// The stripped, checked copy that goes into the FMU.
    pub(crate) fn staged_library(&self, ws: &Workspace, model_identifier: &str) -> PathBuf {
        ws.target.join("fmu-binaries").join(self.fmi2_dir).join(self.fmu_binary_name(model_identifier))
    }

    fn tool(&self, name: &str) -> Command {
        Command::new(format!("{}{name}", self.binutils))
    }

    /// The cross cargo with the environment for this target.
    fn cross_cargo(&self, ws: &Workspace) -> Command {
        let mut cmd = Command::new(CROSS_CARGO);
        let key = self.rust_target.to_uppercase().replace('-', "_");
        // Variables of the outer (rustup) cargo must not steer the inner one.
        for var in ["RUSTUP_TOOLCHAIN", "CARGO", "RUSTC_WRAPPER", "RUSTFLAGS", "CARGO_ENCODED_RUSTFLAGS"] {
            cmd.env_remove(var);
        }
        cmd.env("RUSTC", CROSS_RUSTC)
            .env("RUSTDOC", CROSS_RUSTDOC)
            // build-std is unstable; rustc-web is a stable compiler.
            .env("RUSTC_BOOTSTRAP", "1")
            .env(format!("CARGO_TARGET_{key}_RUSTFLAGS"), self.rustflags)
            .current_dir(&ws.root);
        if let Some(linker) = self.linker {
            cmd.env(format!("CARGO_TARGET_{key}_LINKER"), linker);
        }
        cmd
    }

    /// `cargo <subcommand> --release -Z build-std --target <triple>` into target/cross.
    fn cross_cargo_command(&self, ws: &Workspace, subcommand: &str) -> Command {
        let mut cmd = self.cross_cargo(ws);
        cmd.args([subcommand, "--release", "-Z", "build-std=std,panic_unwind", "--target", self.rust_target])
            .arg("--target-dir")
            .arg(cross_dir(ws));
        cmd
    }
}

/// The target directory of the cross builds (with their standard libraries).
fn cross_dir(ws: &Workspace) -> PathBuf {
    ws.target.join("cross")
}

/// The binary's suffix in an FMU's `binaries/<platform>/` folder, by the FMI
/// 2.0 platform names and the FMI 3.0 tuples; `None` for an unknown platform.
pub(crate) fn binary_suffix(platform: &str) -> Option<&'static str> {
    match platform {
        "win32" | "win64" => Some(".dll"),
        "linux32" | "linux64" => Some(".so"),
        "darwin32" | "darwin64" => Some(".dylib"),
        _ => {
            let (arch, os) = platform.split_once('-')?;
            if !["x86", "x86_64", "aarch32", "aarch64"].contains(&arch) {
                return None;
            }
            match os {
                "windows" => Some(".dll"),
                "linux" => Some(".so"),
                "darwin" => Some(".dylib"),
                _ => None,
            }
        }
    }
}

/// Installs the Debian packages that are missing (CI runs as root on a fresh
/// machine); elsewhere the error names them.
pub(crate) fn ensure_packages(packages: &[&str]) -> Result<()> {
    let missing: Vec<&str> = packages
        .iter()
        .copied()
        .filter(|package| {
            let status = Command::new("dpkg-query").args(["-W", "-f=${Status}", package]).output();
            !status.is_ok_and(|out| String::from_utf8_lossy(&out.stdout).contains("install ok installed"))
        })
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let list = missing.join(" ");
    run(Command::new("apt-get").args(["update", "-qq"]))
        .and_then(|()| {
            run(Command::new("apt-get")
                .args(["install", "-y", "-qq", "--no-install-recommends"])
                .args(&missing)
                .env("DEBIAN_FRONTEND", "noninteractive"))
        })
        .map_err(|e| {
            format!("{e}\nthe cross builds need Debian's {list}: install with `apt-get install {list}` (as root)")
        })
}

/// Builds the release cdylibs of `crates` for the cross platforms among
/// `platforms` (the host's are built by the caller with the workspace's cargo).
pub(crate) fn build_cross(ws: &Workspace, platforms: &[&Platform], crates: &[&str]) -> Result<()> {
    let cross: Vec<&&Platform> = platforms.iter().filter(|p| !p.native).collect();
    if cross.is_empty() {
        return Ok(());
    }
    let mut packages: Vec<&str> = CROSS_TOOLCHAIN_PACKAGES.to_vec();
    packages.extend(cross.iter().flat_map(|p| p.packages.iter().copied()));
    ensure_packages(&packages)?;
    for platform in cross {
        let mut cmd = platform.cross_cargo_command(ws, "build");
        for name in crates {
            cmd.args(["--package", name]);
        }
        run(&mut cmd)?;
    }
    Ok(())
}

/// Copies the built library to its staged path without debug information and
/// checks its exports and imports. Returns the staged path.
pub(crate) fn stage(
    ws: &Workspace,
    platform: &Platform,
    crate_name: &str,
    model_identifier: &str,
    fmi3: bool,
) -> Result<PathBuf> {
    let built = platform.built_library(ws, crate_name);
    let staged = platform.staged_library(ws, model_identifier);
    let dir = staged.parent().ok_or("staged library has no parent directory")?;
    fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    // -p keeps the dates: GNU strip otherwise writes the current time into a
    // PE header, and every packing would give another DLL.
    run(platform.tool("strip").args(["-p", "--strip-debug", "-o"]).arg(&staged).arg(&built))?;
    let (exports, imports) = exports_and_imports(platform, &staged)?;
    check_exports(&exports, fmi3).map_err(|e| format!("{}: {e}", staged.display()))?;
    check_imports(platform, &imports).map_err(|e| format!("{}: {e}", staged.display()))?;
    Ok(staged)
}

/// Runs a command and returns its standard output; non-zero exit is an error.
fn output(cmd: &mut Command) -> Result<String> {
    let text = describe(cmd);
    let out = cmd.output().map_err(|e| format!("could not start `{text}`: {e}"))?;
    if !out.status.success() {
        return Err(format!("`{text}` failed ({}): {}", out.status, String::from_utf8_lossy(&out.stderr)));
    }
    String::from_utf8(out.stdout).map_err(|_| format!("`{text}` printed no UTF-8"))
}

/// The exported function names and the imported libraries of a binary.
fn exports_and_imports(platform: &Platform, binary: &Path) -> Result<(BTreeSet<String>, BTreeSet<String>)> {
    let headers = output(platform.tool("objdump").arg("-p").arg(binary))?;
    if platform.lib_suffix == ".dll" {
        Ok((pe_exports(&headers), pe_imports(&headers)))
    } else {
        let symbols = output(platform.tool("nm").args(["-D", "--defined-only", "--format=posix"]).arg(binary))?;
        Ok((elf_exports(&symbols), elf_needed(&headers)))
    }
}

/// The names of the export table in `objdump -p` output of a PE file
/// (the lines `[   n] name` after "[Ordinal/Name Pointer] Table").
fn pe_exports(headers: &str) -> BTreeSet<String> {
    headers
        .lines()
        .skip_while(|line| !line.contains("[Ordinal/Name Pointer] Table"))
        .skip(1)
        .map_while(|line| {
            let rest = line.trim().strip_prefix('[')?;
            let (_, name) = rest.split_once(']')?;
            Some(name.trim().to_owned())
        })
        .collect()
}

/// The `DLL Name:` lines of `objdump -p` output of a PE file.
fn pe_imports(headers: &str) -> BTreeSet<String> {
    headers.lines().filter_map(|line| line.trim().strip_prefix("DLL Name:")).map(|n| n.trim().to_owned()).collect()
}

/// The defined functions (`T`) in `nm -D --defined-only --format=posix` output.
fn elf_exports(symbols: &str) -> BTreeSet<String> {
    symbols
        .lines()
        .filter_map(|line| {
            let mut fields = line.split_whitespace();
            let name = fields.next()?;
            matches!(fields.next()?, "T" | "t" | "W" | "i").then(|| name.to_owned())
        })
        .collect()
}

/// The `NEEDED` entries of `objdump -p` output of an ELF file.
fn elf_needed(headers: &str) -> BTreeSet<String> {
    headers.lines().filter_map(|line| line.trim().strip_prefix("NEEDED")).map(|n| n.trim().to_owned()).collect()
}

/// The exports must be exactly [`FMI2_FUNCTIONS`], and with `fmi3` also [`FMI3_FUNCTIONS`].
fn check_exports(exports: &BTreeSet<String>, fmi3: bool) -> Result<()> {
    let mut expected: BTreeSet<String> = FMI2_FUNCTIONS.iter().map(|&s| s.to_owned()).collect();
    if fmi3 {
        expected.extend(FMI3_FUNCTIONS.iter().map(|&s| s.to_owned()));
    }
    let extra: Vec<&String> = exports.difference(&expected).collect();
    let missing: Vec<&String> = expected.difference(exports).collect();
    if extra.is_empty() && missing.is_empty() {
        Ok(())
    } else {
        let what = if fmi3 { "the fmi2 and fmi3 functions" } else { "the fmi2 functions" };
        Err(format!("exports must be exactly {what}; extra: {extra:?}, missing: {missing:?}"))
    }
}

/// Every import must be a system library of the platform.
fn check_imports(platform: &Platform, imports: &BTreeSet<String>) -> Result<()> {
    let foreign: Vec<&String> =
        imports.iter().filter(|name| !platform.system_libraries.contains(&name.to_lowercase().as_str())).collect();
    if foreign.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "imports libraries that are not part of {}: {foreign:?} (allowed: {:?})",
            platform.fmi2_dir, platform.system_libraries
        ))
    }
}

/// The `objdump -p` imports of the staged binaries, for the docs and the log.
pub(crate) fn describe_imports(ws: &Workspace, platform: &Platform, model_identifier: &str) -> Result<String> {
    let (_, imports) = exports_and_imports(platform, &platform.staged_library(ws, model_identifier))?;
    Ok(imports.into_iter().collect::<Vec<_>>().join(", "))
}

// ---------------------------------------------------------------------------
// The platform list in modelDescription.xml and documentation/index.html

/// The tool name of the vendor annotation that lists the platforms.
const ANNOTATION_TOOL: &str = "QuarterCar";

/// `xml` with a `VendorAnnotations` element listing `platforms` (the folders
/// under `binaries/`), in place of an earlier one or before `ModelVariables`
/// (the position FMI 2.0's schema gives VendorAnnotations).
pub(crate) fn annotate_model_description(xml: &str, platforms: &[&str]) -> Result<String> {
    let mut block = format!("<VendorAnnotations>\n    <Tool name=\"{ANNOTATION_TOOL}\">\n      <Platforms>\n");
    for platform in platforms {
        block.push_str(&format!("        <Platform name=\"{platform}\"/>\n"));
    }
    block.push_str("      </Platforms>\n    </Tool>\n  </VendorAnnotations>");
    if let Some(begin) = xml.find("<VendorAnnotations>") {
        let end = begin
            + xml[begin..].find("</VendorAnnotations>").ok_or("VendorAnnotations is not closed")?
            + "</VendorAnnotations>".len();
        if !xml[begin..end].contains(&format!("<Tool name=\"{ANNOTATION_TOOL}\">"))
            || xml[begin..end].matches("<Tool ").count() != 1
        {
            return Err("modelDescription.xml has VendorAnnotations of other tools; merge by hand".to_owned());
        }
        return Ok(format!("{}{block}{}", &xml[..begin], &xml[end..]));
    }
    let at = xml.find("<ModelVariables").ok_or("modelDescription.xml has no ModelVariables")?;
    Ok(format!("{}{block}\n\n  {}", &xml[..at], &xml[at..]))
}

/// The annotation type of the FMI 3.0 platform list.
pub(crate) const ANNOTATION_TYPE: &str = "org.quartercar.platforms";

/// FMI 3.0 `xml` with an `Annotations` element (the last child of
/// fmiModelDescription in FMI 3.0's schema) listing the `tuples` under `binaries/`.
pub(crate) fn annotate_model_description3(xml: &str, tuples: &[&str]) -> Result<String> {
    if xml.contains("<Annotations>") {
        return Err("the FMI 3.0 modelDescription.xml has Annotations already; merge by hand".to_owned());
    }
    let mut block = format!("  <Annotations>\n    <Annotation type=\"{ANNOTATION_TYPE}\">\n      <Platforms>\n");
    for tuple in tuples {
        block.push_str(&format!("        <Platform name=\"{tuple}\"/>\n"));
    }
    block.push_str("      </Platforms>\n    </Annotation>\n  </Annotations>\n");
    let at = xml.rfind("</fmiModelDescription>").ok_or("modelDescription.xml has no </fmiModelDescription>")?;
    Ok(format!("{}{block}{}", &xml[..at], &xml[at..]))
}

/// Marks around the generated platform list in documentation/index.html.
const DOC_BEGIN: &str = "<!-- platforms: generated by cargo xtask fmu -->";
const DOC_END: &str = "<!-- /platforms -->";

/// The HTML section that names the platforms an FMU holds: `platforms` are
/// folders under `binaries/`, FMI 3.0 tuples if `fmi3`.
pub(crate) fn platforms_html(platforms: &[&str], fmi3: bool) -> String {
    let mut html = format!(
        "{DOC_BEGIN}\n<h2 id=\"platforms\">Platforms</h2>\n<p>Binaries in this FMU (<code>binaries/</code>):</p>\n<ul>\n"
    );
    // Each by the folder name of the FMU's FMI version, with the other's.
    for platform in platforms {
        let about = match PLATFORMS.iter().find(|p| *platform == if fmi3 { p.fmi3_tuple } else { p.fmi2_dir }) {
            Some(p) if fmi3 => format!(" ({}, FMI 2.0 folder <code>{}</code>)", p.rust_target, p.fmi2_dir),
            Some(p) => format!(" ({}, FMI 3.0 tuple <code>{}</code>)", p.rust_target, p.fmi3_tuple),
            None => String::new(),
        };
        html.push_str(&format!("<li><code>{platform}</code>{about}</li>\n"));
    }
    html.push_str("</ul>\n");
    html.push_str(DOC_END);
    html
}

/// `html` with the platform section replaced, or inserted before `</body>`.
pub(crate) fn annotate_documentation(html: &str, platforms: &[&str], fmi3: bool) -> Result<String> {
    let section = platforms_html(platforms, fmi3);
    if let Some(begin) = html.find(DOC_BEGIN) {
        let end = begin + html[begin..].find(DOC_END).ok_or("platform section is not closed")? + DOC_END.len();
        return Ok(format!("{}{section}{}", &html[..begin], &html[end..]));
    }
    let at = html.rfind("</body>").ok_or("documentation/index.html has no </body>")?;
    Ok(format!("{}{section}\n{}", &html[..at], &html[at..]))
}

// ---------------------------------------------------------------------------
// cargo xtask add-binary

/// The usage of `cargo xtask add-binary`.
pub(crate) const ADD_BINARY_USAGE: &str =
    "usage: cargo xtask add-binary --fmu FMU --platform PLATFORM --lib LIBRARY [--out FMU]";

/// `cargo xtask add-binary --fmu X.fmu --platform darwin64 --lib libquartercar.dylib [--out Y.fmu]`:
/// puts a binary built elsewhere into an existing FMU (in place, or into `--out`).
pub(crate) fn add_binary_command(args: &[&str]) -> Result<()> {
    let mut fmu = None;
    let mut platform = None;
    let mut lib = None;
    let mut out = None;
    let mut rest = args.iter();
    while let Some(flag) = rest.next() {
        let slot = match *flag {
            "--fmu" => &mut fmu,
            "--platform" => &mut platform,
            "--lib" => &mut lib,
            "--out" => &mut out,
            other => return Err(format!("unknown argument {other}\n{ADD_BINARY_USAGE}")),
        };
        *slot = Some(*rest.next().ok_or_else(|| format!("{flag} needs a value\n{ADD_BINARY_USAGE}"))?);
    }
    let (Some(fmu), Some(platform), Some(lib)) = (fmu, platform, lib) else {
        return Err(format!("--fmu, --platform and --lib are required\n{ADD_BINARY_USAGE}"));
    };
    let fmu = Path::new(fmu);
    let name = add_binary(fmu, platform, Path::new(lib), Path::new(out.unwrap_or(&fmu.to_string_lossy())))?;
    println!("added {name}");
    Ok(())
}

/// The `modelIdentifier` of a modelDescription.xml (the first one).
fn model_identifier(xml: &str) -> Result<String> {
    let key = "modelIdentifier=\"";
    let start = xml.find(key).ok_or("modelDescription.xml has no modelIdentifier")? + key.len();
    let len = xml[start..].find('"').ok_or("modelIdentifier is not closed")?;
    Ok(xml[start..start + len].to_owned())
}

/// Whether the file starts like a shared library of the platform's kind:
/// Mach-O (thin or universal) for darwin, PE for Windows, ELF for Linux.
fn looks_like(suffix: &str, head: &[u8]) -> bool {
    match suffix {
        ".dylib" => [[0xcf, 0xfa, 0xed, 0xfe], [0xce, 0xfa, 0xed, 0xfe], [0xca, 0xfe, 0xba, 0xbe]]
            .iter()
            .any(|m| head.starts_with(m)),
        ".dll" => head.starts_with(b"MZ"),
        _ => head.starts_with(b"\x7fELF"),
    }
}

/// Writes `out`: the FMU at `fmu` with `binaries/<platform>/<modelIdentifier><suffix>`
/// set to the bytes of `lib`, and the platform lists of modelDescription.xml
/// (and its copy in resources/) and documentation/index.html updated. Every
/// other entry is copied raw. Returns the new entry's name.
pub(crate) fn add_binary(fmu: &Path, platform: &str, lib: &Path, out: &Path) -> Result<String> {
    let suffix = binary_suffix(platform).ok_or_else(|| {
        format!("unknown platform {platform:?}: use an FMI 2.0 name (win64, linux64, darwin64, ...) or an FMI 3.0 tuple (aarch64-darwin, ...)")
    })?;
    let library = fs::read(lib).map_err(|e| format!("cannot read {}: {e}", lib.display()))?;
    if !looks_like(suffix, &library) {
        return Err(format!("{} is not a {suffix} library for {platform}", lib.display()));
    }
    let file = fs::File::open(fmu).map_err(|e| format!("cannot open {}: {e}", fmu.display()))?;
    let mut archive = ZipArchive::new(io::BufReader::new(file)).map_err(|e| format!("{}: {e}", fmu.display()))?;
    let zip_error = |path: &Path| {
        let path = path.display().to_string();
        move |e: zip::result::ZipError| format!("{path}: {e}")
    };

    let mut text_entry = |name: &str| -> Result<Option<String>> {
        let Ok(mut entry) = archive.by_name(name) else { return Ok(None) };
        let mut text = String::new();
        entry.read_to_string(&mut text).map_err(|e| format!("{name} in {}: {e}", fmu.display()))?;
        Ok(Some(text))
    };
    let xml =
        text_entry("modelDescription.xml")?.ok_or_else(|| format!("{} has no modelDescription.xml", fmu.display()))?;
    let documentation = text_entry("documentation/index.html")?;
    let id = model_identifier(&xml)?;
    let new_name = format!("binaries/{platform}/{id}{suffix}");

    let names: Vec<String> =
        archive.file_names().map(|n| n.map(String::from)).collect::<Result<_, _>>().map_err(zip_error(fmu))?;
    let mut platforms: BTreeSet<String> = names
        .iter()
        .filter_map(|name| Some(name.strip_prefix("binaries/")?.split_once('/')?.0.to_owned()))
        .filter(|dir| !dir.is_empty())
        .collect();
    platforms.insert(platform.to_owned());
    let platforms: Vec<&str> = platforms.iter().map(String::as_str).collect();
    let xml = annotate_model_description(&xml, &platforms)?;
    let documentation = documentation.map(|html| annotate_documentation(&html, &platforms, false)).transpose()?;

    let partial = out.with_extension(format!("fmu.partial-{}", std::process::id()));
    let mut write = || -> Result<()> {
        let file = fs::File::create(&partial).map_err(|e| format!("cannot create {}: {e}", partial.display()))?;
        let mut zip = ZipWriter::new(io::BufWriter::new(file));
        let io_error = |e: io::Error| format!("writing {}: {e}", partial.display());
        let deflated =
            |mode| SimpleFileOptions::default().compression_method(CompressionMethod::Deflated).unix_permissions(mode);
        for index in 0..archive.len() {
            let entry = archive.by_index_raw(index).map_err(zip_error(fmu))?;
            let name = String::from(&*entry.name().map_err(zip_error(fmu))?);
            let replacement = match name.as_str() {
                "modelDescription.xml" | "resources/modelDescription.xml" => Some(xml.as_bytes()),
                "documentation/index.html" => documentation.as_deref().map(str::as_bytes),
                n if n == new_name => continue,
                _ => None,
            };
            match replacement {
                Some(bytes) => {
                    drop(entry);
                    zip.start_file(name.as_str(), deflated(0o644)).map_err(zip_error(&partial))?;
                    zip.write_all(bytes).map_err(io_error)?;
                }
                None => zip.raw_copy_file(entry).map_err(zip_error(&partial))?,
            }
        }
        zip.start_file(new_name.as_str(), deflated(0o755)).map_err(zip_error(&partial))?;
        zip.write_all(&library).map_err(io_error)?;
        zip.finish()
            .map_err(zip_error(&partial))?
            .into_inner()
            .map_err(|e| io_error(e.into_error()))?
            .sync_all()
            .map_err(io_error)
    };
    match write() {
        Ok(()) => fs::rename(&partial, out)
            .map_err(|e| format!("cannot rename {} to {}: {e}", partial.display(), out.display()))?,
        Err(e) => {
            let _ = fs::remove_file(&partial);
            return Err(e);
        }
    }
    Ok(new_name)
}

// ---------------------------------------------------------------------------
// cargo xtask test: the C-ABI suites and the scenario under Wine and qemu-user

/// The example that prints a fixed scenario's outputs bit for bit.
const SCENARIO: &str = "platform_scenario";

/// A path as the platform's programs must be given it: Wine maps `/` to `Z:`.
fn program_path(runner: Runner, path: &Path) -> OsString {
    match runner {
        Runner::Wine => format!("Z:{}", path.display()).replace('/', "\\").into(),
        Runner::Host | Runner::Qemu { .. } => path.as_os_str().to_owned(),
    }
}

/// A command that runs `program` on `runner`.
fn runner_command(ws: &Workspace, runner: Runner, program: &Path) -> Result<Command> {
    Ok(match runner {
        Runner::Host => Command::new(program),
        Runner::Wine => {
            let stand_in = wine_stand_in(ws)?;
            let mut cmd = Command::new(WINE);
            cmd.arg(program)
                .env("WINEPREFIX", wine_prefix(ws))
                .env("WINEDEBUG", "-all")
                // No Mono or Gecko installer dialogs while the prefix is created.
                .env("WINEDLLOVERRIDES", "mscoree,mshtml=")
                .env("WINEPATH", program_path(runner, &stand_in));
            cmd
        }
        Runner::Qemu { emulator, sysroot } => {
            let mut cmd = Command::new(emulator);
            cmd.args(["-L", sysroot]).arg(program);
            cmd
        }
    })
}

fn wine_prefix(ws: &Workspace) -> PathBuf {
    cross_dir(ws).join("wine-prefix")
}

/// Builds the test-only bcryptprimitives.dll (see xtask/wine/bcryptprimitives.c)
/// into its own directory, outside everything that is packed. Returns the directory.
fn wine_stand_in(ws: &Workspace) -> Result<PathBuf> {
    let dir = cross_dir(ws).join("wine-stand-in");
    let dll = dir.join("bcryptprimitives.dll");
    let source = ws.root.join("xtask").join("wine").join("bcryptprimitives.c");
    let modified = |path: &Path| fs::metadata(path).and_then(|m| m.modified()).ok();
    if modified(&dll).is_some_and(|built| modified(&source).is_some_and(|src| built >= src)) {
        return Ok(dir);
    }
    fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    run(Command::new("x86_64-w64-mingw32-gcc")
        .args(["-shared", "-O2", "-s", "-o"])
        .arg(&dll)
        .arg(&source)
        .arg("-ladvapi32"))?;
    Ok(dir)
}

/// The executables of a `cargo test --no-run --message-format=json` or
/// `cargo build --message-format=json` run, by target name.
fn executables(json_lines: &str) -> Result<Vec<(String, PathBuf)>> {
    let mut found = Vec::new();
    for line in json_lines.lines().filter(|l| l.starts_with('{')) {
        let message: serde_json::Value = serde_json::from_str(line).map_err(|e| format!("cargo message: {e}"))?;
        if message["reason"] != "compiler-artifact" {
            continue;
        }
        if let (Some(name), Some(exe)) = (message["target"]["name"].as_str(), message["executable"].as_str()) {
            found.push((name.to_owned(), PathBuf::from(exe)));
        }
    }
    Ok(found)
}

/// Runs `cmd` (a cargo build with `--message-format=json`) and returns the executables it wrote.
fn build_executables(cmd: &mut Command) -> Result<Vec<(String, PathBuf)>> {
    cmd.arg("--message-format=json-render-diagnostics").stderr(std::process::Stdio::inherit());
    let text = describe(cmd);
    eprintln!("xtask: $ {text}");
    executables(&output(cmd)?)
}

/// The scenario's output from `program` on `runner` with the libraries of
/// QuarterCar, Skyhook and Body at `libraries`.
fn scenario_output(ws: &Workspace, runner: Runner, program: &Path, libraries: &[PathBuf; 3]) -> Result<String> {
    let mut cmd = runner_command(ws, runner, program)?;
    cmd.args(libraries.iter().map(|l| program_path(runner, l))).current_dir(&ws.root);
    output(&mut cmd)
}

/// The staged (packed) binaries of QuarterCar, Skyhook and Body for `platform`, absolute.
fn staged_libraries(ws: &Workspace, platform: &Platform, model_identifier: &str) -> Result<[PathBuf; 3]> {
    Ok([
        absolute(&platform.staged_library(ws, model_identifier))?,
        absolute(&platform.staged_library(ws, "Skyhook"))?,
        absolute(&platform.staged_library(ws, "Body"))?,
    ])
}

/// The test names of a libtest binary (`--list`; with `ignored`, `--list --ignored`).
fn listed_tests(cmd: &mut Command, ignored: bool) -> Result<BTreeSet<String>> {
    cmd.arg("--list");
    if ignored {
        cmd.arg("--ignored");
    }
    let text = output(cmd)?;
    Ok(text.lines().filter_map(|l| l.strip_suffix(": test")).map(str::to_owned).collect())
}

/// The test names a native (host) build of each emulated suite lists, and
/// those of them marked `#[ignore]`, by suite name.
type Listing = Vec<(String, BTreeSet<String>, BTreeSet<String>)>;

/// Builds every emulated suite for the host (the profile of `cargo test`)
/// and lists its tests.
fn native_listing(ws: &Workspace) -> Result<Listing> {
    let mut build = cargo();
    build.args(["test", "--no-run", "--package", "quartercar"]).current_dir(&ws.root);
    for test in EMULATED_TESTS {
        build.args(["--test", test]);
    }
    let tests = build_executables(&mut build)?;
    let mut listing = Vec::new();
    for test in EMULATED_TESTS {
        let exe = find_executable(&tests, test)?;
        let all = listed_tests(Command::new(&exe).current_dir(&ws.root), false)?;
        let ignored = listed_tests(Command::new(&exe).current_dir(&ws.root), true)?;
        listing.push(((*test).to_owned(), all, ignored));
    }
    for (package, lib) in EMULATED_UNIT_TESTS {
        let mut build = cargo();
        build.args(["test", "--no-run", "--package", package, "--lib"]).current_dir(&ws.root);
        let exe = find_executable(&build_executables(&mut build)?, lib)?;
        let all = listed_tests(Command::new(&exe).current_dir(&ws.root), false)?;
        let ignored = listed_tests(Command::new(&exe).current_dir(&ws.root), true)?;
        listing.push(((*lib).to_owned(), all, ignored));
    }
    Ok(listing)
}

/// Every `--test` target of the quartercar package is emulated or named native-only.
fn check_suites_are_listed(ws: &Workspace) -> Result<()> {
    let out = cargo()
        .args(["metadata", "--format-version", "1", "--no-deps"])
        .current_dir(&ws.root)
        .output()
        .map_err(|e| format!("cargo metadata: {e}"))?;
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).map_err(|e| format!("cargo metadata: {e}"))?;
    let package = meta["packages"]
        .as_array()
        .and_then(|p| p.iter().find(|p| p["name"] == "quartercar"))
        .ok_or("cargo metadata lists no quartercar package")?;
    let mut missing = Vec::new();
    for target in package["targets"].as_array().into_iter().flatten() {
        let is_test = target["kind"].as_array().is_some_and(|k| k.iter().any(|k| k == "test"));
        let name = target["name"].as_str().unwrap_or_default();
        if is_test && !EMULATED_TESTS.contains(&name) && !NATIVE_ONLY_TESTS.iter().any(|(n, _)| *n == name) {
            missing.push(name.to_owned());
        }
    }
    if missing.is_empty() {
        Ok(())
    } else {
        Err(format!("test targets neither emulated nor native-only (xtask/src/platforms.rs): {}", missing.join(", ")))
    }
}

/// An emulated suite ran what the native one lists: the same test names, and
/// every one of them passed but the ignored and the skipped.
fn check_same_tests(
    suite: &str,
    native: &(String, BTreeSet<String>, BTreeSet<String>),
    emulated: &BTreeSet<String>,
    passed: usize,
    skipped: &[&str],
) -> Result<()> {
    let (_, all, ignored) = native;
    if emulated != all {
        let only_native: Vec<&String> = all.difference(emulated).collect();
        let only_here: Vec<&String> = emulated.difference(all).collect();
        return Err(format!(
            "{suite}: the tests differ from the native build's: only native {only_native:?}, only here {only_here:?}"
        ));
    }
    let skipped_here = all.iter().filter(|t| skipped.iter().any(|s| t.contains(s))).count();
    let expected = all.len() - ignored.len() - skipped_here;
    if passed != expected {
        return Err(format!(
            "{suite}: {passed} tests passed, the native build lists {} ({} ignored, {skipped_here} skipped here)",
            all.len(),
            ignored.len()
        ));
    }
    Ok(())
}

/// `cargo xtask test`'s emulated step: for every cross platform among
/// `platforms`, the suites of [`EMULATED_TESTS`] and the unit tests of
/// [`EMULATED_UNIT_TESTS`] built for the target and run on its runner
/// against the staged (packed) binaries; each must list the same tests as
/// its native build and pass every one of them (but the ignored, and the
/// skipped of [`skipped_tests`]). Then the fixed scenario, compared bit for
/// bit with the host's run.
pub(crate) fn emulated_tests(ws: &Workspace, platforms: &[&Platform], model_identifier: &str) -> Result<()> {
    let host = host();
    check_suites_are_listed(ws)?;
    let listing = native_listing(ws)?;
    let native_of =
        |suite: &str| listing.iter().find(|(n, _, _)| n == suite).ok_or(format!("no native listing of {suite}"));
    let mut native = cargo();
    native.args(["build", "--release", "--example", SCENARIO]).current_dir(&ws.root);
    let native_exe = find_executable(&build_executables(&mut native)?, SCENARIO)?;
    let reference = scenario_output(ws, Runner::Host, &native_exe, &staged_libraries(ws, host, model_identifier)?)?;
    if reference.lines().count() < 40_000 {
        return Err(format!("the scenario printed only {} lines on the host", reference.lines().count()));
    }

    for platform in platforms.iter().filter(|p| !p.native) {
        let mut packages = CROSS_TOOLCHAIN_PACKAGES.to_vec();
        packages.extend(platform.packages);
        ensure_packages(&packages)?;
        let library = absolute(&platform.staged_library(ws, model_identifier))?;
        let skipped: Vec<&str> = skipped_tests(platform.runner).iter().map(|(name, _)| *name).collect();

        let mut build = platform.cross_cargo_command(ws, "test");
        build.args(["--no-run", "--package", "quartercar"]);
        for test in EMULATED_TESTS {
            build.args(["--test", test]);
        }
        let tests = build_executables(&mut build)?;
        for (package, lib) in EMULATED_UNIT_TESTS {
            let mut build = platform.cross_cargo_command(ws, "test");
            build.args(["--no-run", "--package", package, "--lib"]);
            let exe = find_executable(&build_executables(&mut build)?, lib)?;
            let mut cmd = runner_command(ws, platform.runner, &exe)?;
            cmd.current_dir(&ws.root);
            let listed = listed_tests(&mut cmd, false)?;
            let mut cmd = runner_command(ws, platform.runner, &exe)?;
            cmd.current_dir(&ws.root);
            for name in &skipped {
                cmd.args(["--skip", name]);
            }
            let passed = run_tests(&mut cmd).map_err(|e| format!("{package} on {}: {e}", platform.fmi2_dir))?;
            check_same_tests(lib, native_of(lib)?, &listed, passed, &skipped)
                .map_err(|e| format!("{} ({package} unit tests): {e}", platform.fmi2_dir))?;
            eprintln!(
                "xtask: {}: {package} (unit tests): {passed} tests passed, the native build's tests",
                platform.fmi2_dir
            );
        }
        let mut build = platform.cross_cargo_command(ws, "build");
        build.args(["--package", "quartercar", "--example", SCENARIO]);
        let scenario = find_executable(&build_executables(&mut build)?, SCENARIO)?;

        for test in EMULATED_TESTS {
            let exe = find_executable(&tests, test)?;
            let command = || -> Result<Command> {
                let mut cmd = runner_command(ws, platform.runner, &exe)?;
                cmd.env("QUARTERCAR_SO", program_path(platform.runner, &library))
                    .env("CONFORMANCE_SEQUENCES", EMULATED_RANDOM_SEQUENCES)
                    .current_dir(&ws.root);
                for (env, id) in [("SKYHOOK_SO", "Skyhook"), ("BODY_SO", "Body")] {
                    cmd.env(env, program_path(platform.runner, &absolute(&platform.staged_library(ws, id))?));
                }
                Ok(cmd)
            };
            let listed = listed_tests(&mut command()?, false)?;
            let mut cmd = command()?;
            for (name, reason) in skipped_tests(platform.runner) {
                eprintln!("xtask: {}: skipping {name}: {reason}", platform.fmi2_dir);
                cmd.args(["--skip", name]);
            }
            let passed = run_tests(&mut cmd).map_err(|e| format!("{} on {}: {e}", test, platform.fmi2_dir))?;
            check_same_tests(test, native_of(test)?, &listed, passed, &skipped)
                .map_err(|e| format!("{}: {e}", platform.fmi2_dir))?;
            eprintln!("xtask: {}: {test}: {passed} tests passed, the native build's tests", platform.fmi2_dir);
        }

        let result =
            scenario_output(ws, platform.runner, &scenario, &staged_libraries(ws, platform, model_identifier)?)?;
        compare_scenarios(&reference, &result)
            .map_err(|e| format!("{} scenario differs from linux64: {e}", platform.fmi2_dir))?;
        eprintln!(
            "xtask: {}: scenario agrees with linux64 bit for bit ({} lines)",
            platform.fmi2_dir,
            reference.lines().count()
        );
        if platform.runner == Runner::Wine {
            // The prefix's wineserver lingers after the last program; end it.
            let _ = Command::new(WINESERVER).arg("-k").env("WINEPREFIX", wine_prefix(ws)).status();
        }
    }
    Ok(())
}

/// Runs a libtest binary, echoing its output, and returns how many tests
/// passed; a binary that ran no test (e.g. compiled out by a `cfg` for this
/// target) is an error, not a pass.
fn run_tests(cmd: &mut Command) -> Result<usize> {
    let text = describe(cmd);
    eprintln!("xtask: $ {text}");
    let out = cmd.output().map_err(|e| format!("could not start `{text}`: {e}"))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    print!("{stdout}");
    eprint!("{}", String::from_utf8_lossy(&out.stderr));
    if !out.status.success() {
        return Err(format!("`{text}` failed ({})", out.status));
    }
    let passed = passed_tests(&stdout);
    if passed == 0 {
        return Err(format!("`{text}` ran no tests"));
    }
    Ok(passed)
}

/// The sum of the "N passed" counts of libtest's `test result:` lines.
fn passed_tests(output: &str) -> usize {
    output
        .lines()
        .filter_map(|line| {
            line.strip_prefix("test result: ")?.split("; ").next()?.split(' ').nth(1)?.parse::<usize>().ok()
        })
        .sum()
}

fn find_executable(found: &[(String, PathBuf)], name: &str) -> Result<PathBuf> {
    found
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, p)| p.clone())
        .ok_or_else(|| format!("cargo built no executable for {name}"))
}

/// Both outputs must be equal line for line, every value bit for bit (the
/// physics calls one libm, the `libm` crate, on every platform); the error
/// shows the first difference.
fn compare_scenarios(reference: &str, result: &str) -> Result<()> {
    let (a, b): (Vec<&str>, Vec<&str>) = (reference.lines().collect(), result.lines().collect());
    if let Some((index, (x, y))) = a.iter().zip(&b).enumerate().find(|(_, (x, y))| x != y) {
        return Err(format!("line {}:\n  linux64: {x}\n  here:    {y}", index + 1));
    }
    if a.len() != b.len() {
        return Err(format!("{} lines against linux64's {}", b.len(), a.len()));
    }
    Ok(())
}

/// Where `cargo xtask fmu` reports what the binaries import.
pub(crate) fn report(ws: &Workspace, platforms: &[&Platform], model_identifier: &str) -> Result<()> {
    for platform in platforms {
        let path = platform.staged_library(ws, model_identifier);
        let size = fs::metadata(&path).map_err(|e| format!("{}: {e}", path.display()))?.len();
        eprintln!(
            "xtask: {}/{}: {} bytes, imports {}",
            platform.fmi2_dir,
            platform.fmu_binary_name(model_identifier),
            size,
            describe_imports(ws, platform, model_identifier)?
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::env;

    #[test]
    fn the_table_has_the_fmi_platforms_once() {
        let dirs: BTreeSet<&str> = PLATFORMS.iter().map(|p| p.fmi2_dir).collect();
        assert_eq!(dirs, BTreeSet::from(["linux64", "win64", "aarch64-linux"]));
        let tuples: BTreeSet<&str> = PLATFORMS.iter().map(|p| p.fmi3_tuple).collect();
        assert_eq!(tuples, BTreeSet::from(["x86_64-linux", "x86_64-windows", "aarch64-linux"]));
        assert!(host().native && PLATFORMS.iter().filter(|p| p.native).count() == 1);
        for p in &PLATFORMS {
            assert_eq!(binary_suffix(p.fmi2_dir), Some(p.lib_suffix), "{}", p.fmi2_dir);
            assert_eq!(binary_suffix(p.fmi3_tuple), Some(p.lib_suffix), "{}", p.fmi3_tuple);
        }
    }

    #[test]
    fn suffixes_of_other_platforms() {
        assert_eq!(binary_suffix("darwin64"), Some(".dylib"));
        assert_eq!(binary_suffix("aarch64-darwin"), Some(".dylib"));
        assert_eq!(binary_suffix("win32"), Some(".dll"));
        assert_eq!(binary_suffix("riscv64-linux"), None);
        assert_eq!(binary_suffix("linux"), None);
    }

    #[test]
    fn fmi2_functions_are_44_distinct_names() {
        let set: BTreeSet<&str> = FMI2_FUNCTIONS.iter().copied().collect();
        assert_eq!(set.len(), 44);
        assert!(set.iter().all(|name| name.starts_with("fmi2")));
    }

    #[test]
    fn reads_pe_export_and_import_tables() {
        let headers = "\
The Import Tables (interpreted .idata section contents)
\tDLL Name: KERNEL32.dll
\tvma:  Hint/Ord Member-Name Bound-To
\tDLL Name: libgcc_s_seh-1.dll

[Ordinal/Name Pointer] Table
\t[   0] fmi2CancelStep
\t[   1] fmi2DoStep

The Function Table (interpreted .pdata section contents)
";
        assert_eq!(pe_exports(headers), BTreeSet::from(["fmi2CancelStep".to_owned(), "fmi2DoStep".to_owned()]));
        let imports = pe_imports(headers);
        assert_eq!(imports, BTreeSet::from(["KERNEL32.dll".to_owned(), "libgcc_s_seh-1.dll".to_owned()]));
        let error = check_imports(&PLATFORMS[1], &imports).unwrap_err();
        assert!(error.contains("libgcc_s_seh-1.dll") && !error.contains("[\"KERNEL32.dll\""), "{error}");
        assert!(check_exports(&pe_exports(headers), false).unwrap_err().contains("missing"));
    }

    #[test]
    fn reads_elf_symbols_and_needed() {
        let symbols = "fmi2DoStep T 1234 10\nmemcpy U\nrust_eh_personality T 99 1\n";
        assert_eq!(elf_exports(symbols), BTreeSet::from(["fmi2DoStep".to_owned(), "rust_eh_personality".to_owned()]));
        let error = check_exports(&elf_exports(symbols), false).unwrap_err();
        assert!(error.contains("rust_eh_personality"), "{error}");
        let headers =
            "Dynamic Section:\n  NEEDED               libgcc_s.so.1\n  NEEDED               libc.so.6\n  SONAME x\n";
        let needed = elf_needed(headers);
        assert_eq!(needed, BTreeSet::from(["libc.so.6".to_owned(), "libgcc_s.so.1".to_owned()]));
        assert!(check_imports(&PLATFORMS[2], &needed).is_ok());
        let all: BTreeSet<String> = FMI2_FUNCTIONS.iter().map(|s| s.to_string()).collect();
        assert!(check_exports(&all, false).is_ok());
        let error = check_exports(&all, true).unwrap_err();
        assert!(error.contains("fmi3DoStep") && error.contains("missing"), "{error}");
        let both: BTreeSet<String> = all.iter().cloned().chain(FMI3_FUNCTIONS.iter().map(|s| s.to_string())).collect();
        assert!(check_exports(&both, true).is_ok());
        assert!(check_exports(&both, false).unwrap_err().contains("extra"));
    }

    #[test]
    fn counts_the_tests_that_passed() {
        let out = "running 3 tests\n...\ntest result: ok. 3 passed; 0 failed; 1 ignored; 0 measured; 0 filtered out\n";
        assert_eq!(passed_tests(out), 3);
        assert_eq!(passed_tests("running 0 tests\n\ntest result: ok. 0 passed; 0 failed; 0 ignored\n"), 0);
        assert_eq!(passed_tests(&format!("{out}{out}")), 6);
    }

    #[test]
    fn wine_paths_are_on_drive_z() {
        assert_eq!(program_path(Runner::Wine, Path::new("/a/b c/Q.dll")), OsString::from("Z:\\a\\b c\\Q.dll"));
        assert_eq!(program_path(Runner::Host, Path::new("/a/b")), OsString::from("/a/b"));
    }

    const XML: &str = "<fmiModelDescription modelIdentifier=\"M\">\n  <DefaultExperiment/>\n\n  <ModelVariables>\n  </ModelVariables>\n</fmiModelDescription>\n";

    #[test]
    fn model_description_lists_the_platforms_once() {
        let once = annotate_model_description(XML, &["linux64", "win64"]).unwrap();
        assert!(once.find("<VendorAnnotations>").unwrap() < once.find("<ModelVariables").unwrap());
        assert!(once.contains("<Platform name=\"linux64\"/>\n        <Platform name=\"win64\"/>"));
        let twice = annotate_model_description(&once, &["darwin64"]).unwrap();
        assert_eq!(twice.matches("<VendorAnnotations>").count(), 1);
        assert!(twice.contains("<Platform name=\"darwin64\"/>") && !twice.contains("\"win64\""), "{twice}");
        let other = XML
            .replace("<ModelVariables>", "<VendorAnnotations><Tool name=\"X\"/></VendorAnnotations><ModelVariables>");
        assert!(annotate_model_description(&other, &["linux64"]).is_err());
    }

    #[test]
    fn documentation_lists_the_platforms_once() {
        let html = "<html><body><p>x</p></body></html>";
        let once = annotate_documentation(html, &["linux64", "aarch64-linux"], false).unwrap();
        assert!(once.contains("<code>aarch64-linux</code> (aarch64-unknown-linux-gnu"));
        assert!(once.ends_with("</body></html>"));
        let twice = annotate_documentation(&once, &["win64"], false).unwrap();
        assert_eq!(twice.matches("<h2 id=\"platforms\">Platforms</h2>").count(), 1);
        assert!(twice.contains("<code>win64</code>") && !twice.contains("aarch64-linux"));
        let fmi3 = annotate_documentation(html, &["x86_64-windows", "aarch64-linux"], true).unwrap();
        assert!(
            fmi3.contains("<li><code>x86_64-windows</code> (x86_64-pc-windows-gnu, FMI 2.0 folder <code>win64</code>)")
        );
        assert!(fmi3.contains("<li><code>aarch64-linux</code> (aarch64-unknown-linux-gnu, FMI 2.0 folder"));
    }

    /// A small FMU: modelDescription.xml (and its resources/ copy), documentation, a linux64 binary.
    fn write_test_fmu(path: &Path) {
        let file = fs::File::create(path).unwrap();
        let mut zip = ZipWriter::new(file);
        let options = SimpleFileOptions::default().compression_method(CompressionMethod::Deflated);
        for (name, data) in [
            ("modelDescription.xml", XML.as_bytes()),
            ("resources/modelDescription.xml", XML.as_bytes()),
            ("documentation/index.html", b"<html><body></body></html>".as_slice()),
            ("binaries/linux64/M.so", b"\x7fELF linux".as_slice()),
        ] {
            zip.start_file(name, options).unwrap();
            zip.write_all(data).unwrap();
        }
        zip.finish().unwrap();
    }

    fn entry(path: &Path, name: &str) -> Vec<u8> {
        let mut archive = ZipArchive::new(fs::File::open(path).unwrap()).unwrap();
        let mut data = Vec::new();
        archive.by_name(name).unwrap().read_to_end(&mut data).unwrap();
        data
    }

    #[test]
    fn add_binary_puts_a_dylib_into_a_copy_and_lists_it() {
        let dir = env::temp_dir().join(format!("xtask-add-binary-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let (fmu, copy, dylib) = (dir.join("M.fmu"), dir.join("M-mac.fmu"), dir.join("libm.dylib"));
        write_test_fmu(&fmu);
        let original = fs::read(&fmu).unwrap();
        fs::write(&dylib, b"\xcf\xfa\xed\xfe dummy mach-o").unwrap();

        let name = add_binary(&fmu, "darwin64", &dylib, &copy).unwrap();
        assert_eq!(name, "binaries/darwin64/M.dylib");
        assert_eq!(fs::read(&fmu).unwrap(), original, "the source FMU is unchanged");
        assert_eq!(entry(&copy, &name), fs::read(&dylib).unwrap());
        assert_eq!(entry(&copy, "binaries/linux64/M.so"), b"\x7fELF linux");
        for xml in ["modelDescription.xml", "resources/modelDescription.xml"] {
            let xml = String::from_utf8(entry(&copy, xml)).unwrap();
            assert!(xml.contains("<Platform name=\"darwin64\"/>") && xml.contains("<Platform name=\"linux64\"/>"));
        }
        assert!(String::from_utf8(entry(&copy, "documentation/index.html")).unwrap().contains("<code>darwin64</code>"));

        // Again, in place: the entry is replaced, not duplicated.
        add_binary(&copy, "darwin64", &dylib, &copy).unwrap();
        let archive = ZipArchive::new(fs::File::open(&copy).unwrap()).unwrap();
        assert_eq!(archive.file_names().filter(|n| n.as_ref().unwrap().starts_with("binaries/darwin64/")).count(), 1);
        assert_eq!(archive.len(), 5);

        // A file that is no Mach-O, and an unknown platform, are refused.
        assert!(add_binary(&fmu, "darwin64", &fmu, &copy).unwrap_err().contains("is not a .dylib"));
        assert!(add_binary(&fmu, "plan9", &dylib, &copy).unwrap_err().contains("unknown platform"));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn scenario_comparison_names_the_first_difference() {
        assert!(compare_scenarios("a 1\nb 2\n", "a 1\nb 2\n").is_ok());
        assert!(compare_scenarios("a 1\nb 2\n", "a 1\nb 3\n").unwrap_err().contains("line 2"));
        assert!(compare_scenarios("a 1\nb 2\n", "a 1\n").unwrap_err().contains("1 lines"));
        // Every line bit for bit, the roads through libm too: one ulp is a difference.
        let one = format!("{:016x}", 1.0f64.to_bits());
        let next = format!("{:016x}", (1.0f64 + f64::EPSILON).to_bits());
        for label in ["cs-sine-road 3", "fmi2 iso-lift-off 7 y_A", "cs-triangle 3"] {
            assert!(compare_scenarios(&format!("{label} {one}\n"), &format!("{label} {next}\n")).is_err());
        }
    }

    #[test]
    fn an_emulated_suite_must_run_the_native_tests() {
        let names = |n: &[&str]| n.iter().map(|s| s.to_string()).collect::<BTreeSet<String>>();
        let native = ("s".to_owned(), names(&["a", "b", "c", "d"]), names(&["d"]));
        assert!(check_same_tests("s", &native, &names(&["a", "b", "c", "d"]), 3, &[]).is_ok());
        assert!(check_same_tests("s", &native, &names(&["a", "b", "c", "d"]), 2, &["b"]).is_ok());
        // A test missing (compiled out), one passed fewer, or a skip not declared: refused.
        let missing = check_same_tests("s", &native, &names(&["a", "b", "d"]), 2, &[]).unwrap_err();
        assert!(missing.contains("only native [\"c\"]"), "{missing}");
        assert!(
            check_same_tests("s", &native, &names(&["a", "b", "c", "d"]), 2, &[])
                .unwrap_err()
                .contains("2 tests passed")
        );
        assert!(check_same_tests("s", &native, &names(&["a", "b", "c", "d", "e"]), 3, &[]).is_err());
    }

    #[test]
    fn cargo_messages_give_the_executables() {
        let json = r#"{"reason":"compiler-artifact","target":{"name":"c_abi","kind":["test"]},"executable":"/t/c_abi-1"}
{"reason":"compiler-artifact","target":{"name":"quartercar","kind":["lib"]},"executable":null}
{"reason":"build-finished","success":true}"#;
        assert_eq!(executables(json).unwrap(), vec![("c_abi".to_owned(), PathBuf::from("/t/c_abi-1"))]);
    }
}
