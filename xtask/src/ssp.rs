//! `cargo xtask ssp`: the FMUs composed into SSP 1.0 systems.
//!
//! Writes, for each system, the unpacked tree and the archive:
//!
//! ```text
//! target/ssp/
//!   <System>/SystemStructure.ssd     the system: components, connectors, connections
//!   <System>/resources/*.fmu         copies of target/fmu/QuarterCar.fmu, Skyhook.fmu (or of fmi3/)
//!   <System>/resources/*.ssv         one parameter set per component (its ParameterBinding)
//!   <System>.ssp                     the same files as a zip archive
//! ```
//!
//! * `ActiveSuspension`: QuarterCar `car` on its built-in ISO 8608 road
//!   (class B at 20 m/s, `car.ssv`) in a loop with the Skyhook `controller`
//!   (`controller.ssv`): car.v_A, car.v_R → controller; controller.F_A → car.
//! * `ActiveSuspensionFMI3`: the same system with the FMI 3.0 FMUs
//!   (`target/fmu/fmi3/`), for the masters that import FMI 3.0.
//! * `HalfCarHeave`: two QuarterCar instances, `front` and `rear`, with their
//!   own masses and springs. The ISO road is `x = v·(t − roadStart)` and zero
//!   before `roadStart`, so the rear set's `roadStart = wheelbase/v` with the
//!   same seed makes the rear road the front road delayed by wheelbase/v.
//! * `FullVehicle`: Body.fmu `body` and four QuarterCar corners `FL`, `FR`,
//!   `RL`, `RR` with `bodyExternal = true` (front and rear sets differ):
//!   body.z_XX → XX.y_B, body.v_XX → XX.v_B, XX.F_B → body.F_XX. Each corner
//!   on its ISO 8608 road, left seed 1, right seed 2, each rear corner the
//!   front one of its side delayed by (l_f + l_r)/v.
//! * `FullVehicleFMI3`: the same system with the FMI 3.0 FMUs.
//! * `ActiveFullVehicle`: the same with a Skyhook `sky_XX` per corner:
//!   body.v_XX, XX.v_R → sky_XX; sky_XX.F_A → XX.F_A. The front-left corner
//!   has a tyre damper (d_R > 0) and its actuator force is limited (F_max > 0).
//! * `FullVehicleBump`: `FullVehicle` on a haversine bump under the left
//!   wheels (front, then rear (l_f + l_r)/v later) and a flat right side:
//!   heave, pitch and roll from one event, for the convergence tests.
//!
//! The files follow the SSP 1.0 schemas (`tests/python/test_ssp.py` validates
//! them with the schemas fmpy ships); the masters that run them are in
//! `scripts/ssp_masters.py`. Parameter values here are mirrored there (the
//! tests read them back from the .ssv files and compare).

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use super::{Entry, Result, Workspace, build_fmu, write_file, write_zip};

const SSD_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const SSC_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const SSV_NS: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";

/// The name of every component's parameter set. Masters that select sets by
/// name apply them all with it (ecos: `init(parameter_set = "nominal")`);
/// the others apply each component's ParameterBinding.
const PARAMETER_SET: &str = "nominal";

/// Wheelbase of the half car \[m\]; the rear road lags the front by WHEELBASE / SPEED.
const WHEELBASE: f64 = 2.7;
/// Vehicle speed of every system \[m/s\].
const SPEED: f64 = 20.0;

/// A parameter value in a .ssv set.
#[derive(Clone, Copy)]
enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// A Real connector of a component: FMU variable name and SSP kind.
struct Connector {
    name: &'static str,
    kind: &'static str,
}

const fn input(name: &'static str) -> Connector {
    Connector { name, kind: "input" }
}

const fn output(name: &'static str) -> Connector {
    Connector { name, kind: "output" }
}

/// One FMU instance of a system.
struct Component {
    name: &'static str,
    /// Path under target/fmu/; its file name is the one under resources/.
    fmu: &'static str,
    connectors: Vec<Connector>,
    /// The component's parameter set, written to `resources/<name>.ssv`.
    parameters: Vec<(&'static str, Value)>,
}

/// A system: its components and connections (start element.connector → end).
struct System {
    name: &'static str,
    description: &'static str,
    stop_time: f64,
    components: Vec<Component>,
    connections: Vec<(&'static str, &'static str, &'static str, &'static str)>,
}

/// The car outputs every system exposes.
fn car_outputs() -> Vec<Connector> {
    ["y_A", "v_A", "v_R", "a_A", "y_road", "rmsBodyAcceleration", "a_w"].into_iter().map(output).collect()
}

/// The ISO 8608 class B road at SPEED, seed 1, starting at `start`.
fn iso_road(start: f64) -> Vec<(&'static str, Value)> {
    vec![
        ("roadType", Value::Integer(7)),
        ("roadClass", Value::Integer(2)),
        ("w", Value::Real(2.0)),
        ("v", Value::Real(SPEED)),
        ("roadSeed", Value::Integer(1)),
        ("roadStart", Value::Real(start)),
    ]
}

/// Body and wheel parameters followed by the road.
fn car_parameters(m_a: f64, m_r: f64, c_a: f64, d_a: f64, c_r: f64, road_start: f64) -> Vec<(&'static str, Value)> {
    let mut p = vec![
        ("m_A", Value::Real(m_a)),
        ("m_R", Value::Real(m_r)),
        ("c_A", Value::Real(c_a)),
        ("d_A", Value::Real(d_a)),
        ("c_R", Value::Real(c_r)),
        ("d_R", Value::Real(0.0)),
    ];
    p.extend(iso_road(road_start));
    p
}

/// Body.fmu's parameters (its defaults, written out): the body carrying the
/// HalfCarHeave corners, front 400 kg and rear 300 kg per side.
const BODY: [(&str, f64); 7] = [
    ("m_B", 1400.0),
    ("I_pitch", 2500.0),
    ("I_roll", 500.0),
    ("l_f", 1.157),
    ("l_r", 1.543),
    ("track_f", 1.55),
    ("track_r", 1.55),
];

/// The corners of the full vehicle, in Body.fmu's order.
const CORNERS: [&str; 4] = ["FL", "FR", "RL", "RR"];

/// Front and rear corner sets (the HalfCarHeave cars): m_A, m_R, c_A, d_A, c_R.
const FRONT: [f64; 5] = [400.0, 50.0, 30000.0, 1800.0, 200000.0];
const REAR: [f64; 5] = [300.0, 45.0, 22000.0, 1400.0, 190000.0];

/// The road under a full-vehicle corner.
#[derive(Clone, Copy, PartialEq)]
enum VehicleRoad {
    /// ISO 8608 class B, left seed 1, right seed 2.
    Iso,
    /// A haversine bump under the left wheels at BUMP_START (rear later), nothing on the right.
    LeftBump,
}

/// Start of the left front bump \[s\], its height and length \[m\].
const BUMP_START: f64 = 0.1;
const BUMP_HEIGHT: f64 = 0.05;
const BUMP_LENGTH: f64 = 2.0;

/// The body's wheelbase l_f + l_r \[m\].
fn vehicle_wheelbase() -> f64 {
    let get = |name: &str| BODY.iter().find(|(n, _)| *n == name).map_or(0.0, |(_, v)| *v);
    get("l_f") + get("l_r")
}

/// ActiveFullVehicle's front-left corner: a tyre damper d_R \[N·s/m\] and an
/// actuator limited to ±F_max \[N\] (the other corners: d_R = 0, no limit), so
/// that the full vehicle runs both and the Skyhook saturates (part of the time).
const ACTIVE_CORNER: &str = "FL";
const ACTIVE_CORNER_D_R: f64 = 400.0;
const ACTIVE_CORNER_F_MAX: f64 = 80.0;

/// A corner's parameter set: QuarterCar with the body outside, on its road,
/// with tyre damping `d_r`.
fn corner_parameters(corner: &str, road: VehicleRoad, d_r: f64) -> Vec<(&'static str, Value)> {
    let front = corner.starts_with('F');
    let left = corner.ends_with('L');
    let [m_a, m_r, c_a, d_a, c_r] = if front { FRONT } else { REAR };
    let delay = if front { 0.0 } else { vehicle_wheelbase() / SPEED };
    let mut p = vec![
        ("bodyExternal", Value::Boolean(true)),
        ("m_A", Value::Real(m_a)),
        ("m_R", Value::Real(m_r)),
        ("c_A", Value::Real(c_a)),
        ("d_A", Value::Real(d_a)),
        ("c_R", Value::Real(c_r)),
        ("d_R", Value::Real(d_r)),
    ];
    match road {
        VehicleRoad::Iso => {
            let mut iso = iso_road(delay);
            for entry in &mut iso {
                if entry.0 == "roadSeed" {
                    entry.1 = Value::Integer(if left { 1 } else { 2 });
                }
            }
            p.extend(iso);
        }
        VehicleRoad::LeftBump => p.extend([
            ("roadType", Value::Integer(if left { 4 } else { 0 })),
            ("roadHeight", Value::Real(BUMP_HEIGHT)),
            ("roadLength", Value::Real(BUMP_LENGTH)),
            ("v", Value::Real(SPEED)),
            ("roadStart", Value::Real(BUMP_START + delay)),
        ]),
    }
    p
}

/// The packaged FMU `file` of FMI 2.0, or of FMI 3.0 (under target/fmu/fmi3/).
fn packaged(file: &'static str, fmi3: bool) -> &'static str {
    match (file, fmi3) {
        (_, false) => file,
        ("QuarterCar.fmu", true) => "fmi3/QuarterCar.fmu",
        ("Skyhook.fmu", true) => "fmi3/Skyhook.fmu",
        ("Body.fmu", true) => "fmi3/Body.fmu",
        _ => unreachable!("no FMI 3.0 build of {file}"),
    }
}

/// Body.fmu with the four corners (and a Skyhook per corner if `active`, the
/// `ACTIVE_CORNER` with its tyre damper and force limit), from the FMI 2.0
/// FMUs or the FMI 3.0 ones.
fn full_vehicle(name: &'static str, description: &'static str, road: VehicleRoad, active: bool, fmi3: bool) -> System {
    let mut body_connectors: Vec<Connector> = Vec::new();
    let mut components = Vec::new();
    let mut connections = Vec::new();
    // Interned names: the system tables hold &'static str.
    let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
    for c in CORNERS {
        body_connectors.push(input(leak(format!("F_{c}"))));
        body_connectors.push(output(leak(format!("z_{c}"))));
        body_connectors.push(output(leak(format!("v_{c}"))));
    }
    for o in ["heave", "pitch", "roll", "heaveAcc", "pitchAcc", "rollAcc"] {
        body_connectors.push(output(o));
    }
    components.push(Component {
        name: "body",
        fmu: packaged("Body.fmu", fmi3),
        connectors: body_connectors,
        parameters: BODY.iter().map(|(n, v)| (*n, Value::Real(*v))).collect(),
    });
    for c in CORNERS {
        let mut connectors =
            vec![input("y_B"), input("v_B"), output("F_B"), output("y_road"), output("y_R"), output("v_R")];
        if active {
            connectors.push(input("F_A"));
        }
        let limited = active && c == ACTIVE_CORNER;
        components.push(Component {
            name: c,
            fmu: packaged("QuarterCar.fmu", fmi3),
            connectors,
            parameters: corner_parameters(c, road, if limited { ACTIVE_CORNER_D_R } else { 0.0 }),
        });
        connections.push(("body", leak(format!("z_{c}")), c, "y_B"));
        connections.push(("body", leak(format!("v_{c}")), c, "v_B"));
        connections.push((c, "F_B", "body", leak(format!("F_{c}"))));
        if active {
            let sky = leak(format!("sky_{c}"));
            components.push(Component {
                name: sky,
                fmu: packaged("Skyhook.fmu", fmi3),
                connectors: vec![input("v_A"), input("v_R"), output("F_A")],
                parameters: vec![
                    ("c_sky", Value::Real(2000.0)),
                    ("F_max", Value::Real(if limited { ACTIVE_CORNER_F_MAX } else { 0.0 })),
                ],
            });
            connections.push(("body", leak(format!("v_{c}")), sky, "v_A"));
            connections.push((c, "v_R", sky, "v_R"));
            connections.push((sky, "F_A", c, "F_A"));
        }
    }
    System { name, description, stop_time: 5.0, components, connections }
}

/// The QuarterCar `car` with the Skyhook `controller` in a loop, from the
/// FMUs `car_fmu` and `controller_fmu` (paths under target/fmu/).
fn active_suspension(name: &'static str, car_fmu: &'static str, controller_fmu: &'static str) -> System {
    let mut car_connectors = vec![input("F_A")];
    car_connectors.extend(car_outputs());
    System {
        name,
        description: "QuarterCar on an ISO 8608 class B road at 20 m/s with a Skyhook controller (F_A = -c_sky v_A)",
        stop_time: 10.0,
        components: vec![
            Component {
                name: "car",
                fmu: car_fmu,
                connectors: car_connectors,
                parameters: car_parameters(317.5, 45.4, 22000.0, 1500.0, 192000.0, 0.0),
            },
            Component {
                name: "controller",
                fmu: controller_fmu,
                connectors: vec![input("v_A"), input("v_R"), output("F_A")],
                parameters: vec![("c_sky", Value::Real(2000.0)), ("F_max", Value::Real(0.0))],
            },
        ],
        connections: vec![
            ("car", "v_A", "controller", "v_A"),
            ("car", "v_R", "controller", "v_R"),
            ("controller", "F_A", "car", "F_A"),
        ],
    }
}

/// The file name of a component's FMU (its name under resources/).
fn file_name(fmu: &str) -> &str {
    fmu.rsplit('/').next().unwrap_or(fmu)
}

fn systems() -> Vec<System> {
    vec![
        active_suspension("ActiveSuspension", "QuarterCar.fmu", "Skyhook.fmu"),
        active_suspension("ActiveSuspensionFMI3", "fmi3/QuarterCar.fmu", "fmi3/Skyhook.fmu"),
        System {
            name: "HalfCarHeave",
            description: "Front and rear QuarterCar on the same ISO 8608 class B road, the rear delayed by wheelbase/v",
            stop_time: 5.0,
            components: vec![
                Component {
                    name: "front",
                    fmu: "QuarterCar.fmu",
                    connectors: car_outputs(),
                    parameters: car_parameters(400.0, 50.0, 30000.0, 1800.0, 200000.0, 0.0),
                },
                Component {
                    name: "rear",
                    fmu: "QuarterCar.fmu",
                    connectors: car_outputs(),
                    parameters: car_parameters(300.0, 45.0, 22000.0, 1400.0, 190000.0, WHEELBASE / SPEED),
                },
            ],
            connections: vec![],
        },
        full_vehicle(
            "FullVehicle",
            "Body.fmu and four QuarterCar corners (bodyExternal) on ISO 8608 class B roads at 20 m/s, left and right seeds differ, rear delayed by (l_f + l_r)/v",
            VehicleRoad::Iso,
            false,
            false,
        ),
        full_vehicle(
            "FullVehicleFMI3",
            "Body.fmu and four QuarterCar corners (bodyExternal) on ISO 8608 class B roads at 20 m/s, left and right seeds differ, rear delayed by (l_f + l_r)/v",
            VehicleRoad::Iso,
            false,
            true,
        ),
        full_vehicle(
            "ActiveFullVehicle",
            "FullVehicle with a Skyhook controller per corner (F_A = -c_sky v_body corner); front left: tyre damping d_R and the force limited to F_max",
            VehicleRoad::Iso,
            true,
            false,
        ),
        full_vehicle(
            "FullVehicleBump",
            "FullVehicle on a haversine bump under the left wheels, front then rear, flat on the right",
            VehicleRoad::LeftBump,
            false,
            false,
        ),
    ]
}

/// A number as XML text that reads back as the same f64 (`{:?}` is the shortest round trip).
fn number(value: f64) -> String {
    format!("{value:?}")
}

fn xml_escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The component's parameter set (SystemStructureParameterValues 1.0).
fn ssv(component: &Component) -> String {
    let mut xml = String::new();
    let _ = writeln!(xml, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(xml, r#"<ssv:ParameterSet xmlns:ssv="{SSV_NS}" version="1.0" name="{PARAMETER_SET}">"#);
    let _ = writeln!(xml, "  <!-- parameters of the component `{}` -->", component.name);
    let _ = writeln!(xml, "  <ssv:Parameters>");
    for (name, value) in &component.parameters {
        let typed = match value {
            Value::Real(v) => format!(r#"<ssv:Real value="{}"/>"#, number(*v)),
            Value::Integer(v) => format!(r#"<ssv:Integer value="{v}"/>"#),
            Value::Boolean(v) => format!(r#"<ssv:Boolean value="{v}"/>"#),
        };
        let _ = writeln!(xml, r#"    <ssv:Parameter name="{name}">{typed}</ssv:Parameter>"#);
    }
    let _ = writeln!(xml, "  </ssv:Parameters>");
    let _ = writeln!(xml, "</ssv:ParameterSet>");
    xml
}

/// The SystemStructure.ssd of a system (SystemStructureDescription 1.0).
fn ssd(system: &System) -> String {
    let mut xml = String::new();
    let _ = writeln!(xml, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        xml,
        r#"<ssd:SystemStructureDescription xmlns:ssd="{SSD_NS}" xmlns:ssc="{SSC_NS}" version="1.0" name="{name}" generationTool="cargo xtask ssp">"#,
        name = system.name
    );
    let _ = writeln!(xml, r#"  <ssd:System name="{}" description="{}">"#, system.name, xml_escape(system.description));
    let _ = writeln!(xml, "    <ssd:Elements>");
    for c in &system.components {
        let _ = writeln!(
            xml,
            r#"      <ssd:Component name="{}" type="application/x-fmu-sharedlibrary" source="resources/{}">"#,
            c.name,
            file_name(c.fmu)
        );
        let _ = writeln!(xml, "        <ssd:Connectors>");
        for k in &c.connectors {
            let _ = writeln!(
                xml,
                r#"          <ssd:Connector name="{}" kind="{}"><ssc:Real/></ssd:Connector>"#,
                k.name, k.kind
            );
        }
        let _ = writeln!(xml, "        </ssd:Connectors>");
        let _ = writeln!(xml, "        <ssd:ParameterBindings>");
        let _ = writeln!(
            xml,
            r#"          <ssd:ParameterBinding type="application/x-ssp-parameter-set" source="resources/{}.ssv"/>"#,
            c.name
        );
        let _ = writeln!(xml, "        </ssd:ParameterBindings>");
        let _ = writeln!(xml, "      </ssd:Component>");
    }
    let _ = writeln!(xml, "    </ssd:Elements>");
    if !system.connections.is_empty() {
        let _ = writeln!(xml, "    <ssd:Connections>");
        for (se, sc, ee, ec) in &system.connections {
            let _ = writeln!(
                xml,
                r#"      <ssd:Connection startElement="{se}" startConnector="{sc}" endElement="{ee}" endConnector="{ec}"/>"#
            );
        }
        let _ = writeln!(xml, "    </ssd:Connections>");
    }
    let _ = writeln!(xml, "  </ssd:System>");
    let _ = writeln!(xml, r#"  <ssd:DefaultExperiment startTime="0.0" stopTime="{}"/>"#, number(system.stop_time));
    let _ = writeln!(xml, "</ssd:SystemStructureDescription>");
    xml
}

/// Writes one system's tree and archive from the packaged FMUs in `fmu_dir`.
fn write_system(system: &System, fmu_dir: &Path, out: &Path) -> Result<PathBuf> {
    let dir = out.join(system.name);
    if dir.exists() {
        fs::remove_dir_all(&dir).map_err(|e| format!("cannot remove {}: {e}", dir.display()))?;
    }
    let resources = dir.join("resources");
    fs::create_dir_all(&resources).map_err(|e| format!("cannot create {}: {e}", resources.display()))?;

    let ssd_path = dir.join("SystemStructure.ssd");
    write_file(&ssd_path, &ssd(system))?;
    let mut entries = vec![Entry { name: "SystemStructure.ssd".to_owned(), source: ssd_path, mode: 0o644 }];
    let mut fmus: Vec<&str> = system.components.iter().map(|c| c.fmu).collect();
    fmus.sort_unstable();
    fmus.dedup();
    for fmu in fmus {
        let source = fmu_dir.join(fmu);
        let dest = resources.join(file_name(fmu));
        fs::copy(&source, &dest).map_err(|e| {
            format!("cannot copy {} to {}: {e} (run `cargo xtask fmu` first)", source.display(), dest.display())
        })?;
        entries.push(Entry { name: format!("resources/{}", file_name(fmu)), source: dest, mode: 0o644 });
    }
    for c in &system.components {
        let path = resources.join(format!("{}.ssv", c.name));
        write_file(&path, &ssv(c))?;
        entries.push(Entry { name: format!("resources/{}.ssv", c.name), source: path, mode: 0o644 });
    }
    let archive = out.join(format!("{}.ssp", system.name));
    write_zip(&archive, &entries)?;
    println!("{}", archive.display());
    Ok(archive)
}

/// `cargo xtask ssp`: builds the FMUs and writes every system to target/ssp/.
pub(crate) fn ssp(ws: &Workspace) -> Result<()> {
    build_fmu(ws)?;
    write_all(ws).map(|_| ())
}

/// Writes every system to target/ssp/ from the FMUs packaged already; the archives' paths.
pub(crate) fn write_all(ws: &Workspace) -> Result<Vec<PathBuf>> {
    let fmu_dir = ws.target.join("fmu");
    let out = ws.target.join("ssp");
    systems().iter().map(|system| write_system(system, &fmu_dir, &out)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rear_road_is_delayed_by_wheelbase_over_speed() {
        let half = systems().into_iter().find(|s| s.name == "HalfCarHeave").unwrap();
        let start = |name: &str| {
            let c = half.components.iter().find(|c| c.name == name).unwrap();
            c.parameters.iter().find_map(|(n, v)| match (n, v) {
                (&"roadStart", Value::Real(x)) => Some(*x),
                _ => None,
            })
        };
        assert_eq!(start("front"), Some(0.0));
        assert_eq!(start("rear"), Some(WHEELBASE / SPEED));
    }

    #[test]
    fn every_connection_names_declared_connectors() {
        for system in systems() {
            for (se, sc, ee, ec) in &system.connections {
                let has = |el: &str, con: &str, kind: &str| {
                    system
                        .components
                        .iter()
                        .any(|c| c.name == el && c.connectors.iter().any(|k| k.name == con && k.kind == kind))
                };
                assert!(has(se, sc, "output") && has(ee, ec, "input"), "{se}.{sc} -> {ee}.{ec}");
            }
        }
    }

    #[test]
    fn the_fmi3_systems_are_the_fmi2_ones_with_the_fmi3_fmus() {
        let all = systems();
        for (name2, name3) in [("ActiveSuspension", "ActiveSuspensionFMI3"), ("FullVehicle", "FullVehicleFMI3")] {
            let two = all.iter().find(|s| s.name == name2).unwrap();
            let three = all.iter().find(|s| s.name == name3).unwrap();
            assert_eq!(ssd(two).replace(name2, "X"), ssd(three).replace(name3, "X"));
            assert_eq!(two.components.len(), three.components.len());
            for (a, b) in two.components.iter().zip(&three.components) {
                assert_eq!(ssv(a), ssv(b));
                assert_eq!(format!("fmi3/{}", a.fmu), b.fmu);
            }
        }
    }

    #[test]
    fn full_vehicle_corners_have_their_roads_and_couplings() {
        let all = systems();
        let full = all.iter().find(|s| s.name == "FullVehicle").unwrap();
        let param = |c: &Component, name: &str| c.parameters.iter().find(|(n, _)| *n == name).map(|(_, v)| *v);
        let real = |v: Option<Value>| match v {
            Some(Value::Real(x)) => x,
            _ => f64::NAN,
        };
        let int = |v: Option<Value>| match v {
            Some(Value::Integer(x)) => x,
            _ => -1,
        };
        let corner = |n: &str| full.components.iter().find(|c| c.name == n).unwrap();
        assert_eq!(int(param(corner("FL"), "roadSeed")), int(param(corner("RL"), "roadSeed")));
        assert_ne!(int(param(corner("FL"), "roadSeed")), int(param(corner("FR"), "roadSeed")));
        assert_eq!(real(param(corner("FL"), "roadStart")), 0.0);
        assert_eq!(real(param(corner("RR"), "roadStart")), (1.157 + 1.543) / SPEED);
        assert!(matches!(param(corner("RR"), "bodyExternal"), Some(Value::Boolean(true))));
        assert_ne!(real(param(corner("FL"), "c_A")), real(param(corner("RL"), "c_A")));
        for c in CORNERS {
            for (se, sc, ee, ec) in [
                ("body", format!("z_{c}"), c, "y_B".to_string()),
                ("body", format!("v_{c}"), c, "v_B".to_string()),
                (c, "F_B".to_string(), "body", format!("F_{c}")),
            ] {
                assert!(full.connections.iter().any(|k| (k.0, k.1, k.2, k.3) == (se, sc.as_str(), ee, ec.as_str())));
            }
        }
        let active = all.iter().find(|s| s.name == "ActiveFullVehicle").unwrap();
        assert_eq!(active.components.iter().filter(|c| c.fmu == "Skyhook.fmu").count(), 4);
        // One corner with a tyre damper and a force-limited actuator, the others without.
        let component = |n: &str| active.components.iter().find(|c| c.name == n).unwrap();
        for c in CORNERS {
            let (d_r, f_max) = (real(param(component(c), "d_R")), real(param(component(&format!("sky_{c}")), "F_max")));
            if c == ACTIVE_CORNER {
                assert!(d_r > 0.0 && f_max > 0.0, "{c}: d_R {d_r}, F_max {f_max}");
            } else {
                assert!(d_r == 0.0 && f_max == 0.0, "{c}: d_R {d_r}, F_max {f_max}");
            }
            assert_eq!(real(param(corner(c), "d_R")), 0.0, "FullVehicle {c}");
        }
    }

    #[test]
    fn numbers_round_trip() {
        assert_eq!(number(0.135), "0.135");
        assert_eq!(number(2000.0), "2000.0");
        assert_eq!(number(WHEELBASE / SPEED).parse::<f64>().unwrap(), WHEELBASE / SPEED);
    }
}
