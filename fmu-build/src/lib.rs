//! Build-time support for the FMUs of this workspace: reads a model's
//! `modelDescription.xml` (FMI 2.0; the FMI 3.0 one is generated from it
//! when the FMU is packaged, so both versions share one interface), checks
//! it, and generates the Rust table of the interface (GUID, value
//! references, names, start values) the model crate uses. An inconsistent
//! XML fails the build with a message naming the variable. Call [`run`]
//! from the model crate's `build.rs`.

pub mod manifest;

use serde::Deserialize;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::{env, fs, path::Path, process};

/// The path under which the generated code finds the model trait crate's
/// `Causality` and `Variability` (the `fmu` crate every binding imports).
const FMI_PATH: &str = "fmu";

#[derive(Deserialize)]
struct Fmi {
    #[serde(rename = "@fmiVersion")]
    fmi_version: String,
    #[serde(rename = "@modelName")]
    model_name: String,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "@numberOfEventIndicators", default)]
    number_of_event_indicators: usize,
    #[serde(rename = "CoSimulation")]
    co_simulation: Option<Interface>,
    #[serde(rename = "ModelExchange")]
    model_exchange: Option<Interface>,
    #[serde(rename = "UnitDefinitions", default)]
    unit_definitions: UnitDefinitions,
    #[serde(rename = "LogCategories", default)]
    log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: Option<DefaultExperiment>,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    model_structure: ModelStructure,
}

#[derive(Deserialize)]
struct Interface {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
}

#[derive(Deserialize, Default)]
struct UnitDefinitions {
    #[serde(rename = "Unit", default)]
    units: Vec<Named>,
}

#[derive(Deserialize, Default)]
struct LogCategories {
    #[serde(rename = "Category", default)]
    categories: Vec<Named>,
}

#[derive(Deserialize)]
struct Named {
    #[serde(rename = "@name")]
    name: String,
}

#[derive(Deserialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: Option<f64>,
    #[serde(rename = "@stopTime")]
    stop_time: Option<f64>,
    #[serde(rename = "@stepSize")]
    step_size: Option<f64>,
}

#[derive(Deserialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    variables: Vec<ScalarVariable>,
}

#[derive(Deserialize)]
struct ScalarVariable {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@description")]
    description: Option<String>,
    #[serde(rename = "@causality")]
    causality: Option<String>,
    #[serde(rename = "@variability")]
    variability: Option<String>,
    #[serde(rename = "@initial")]
    initial: Option<String>,
    #[serde(rename = "Real")]
    real: Option<TypeAttrs>,
    #[serde(rename = "Integer")]
    integer: Option<TypeAttrs>,
    #[serde(rename = "Boolean")]
    boolean: Option<TypeAttrs>,
    #[serde(rename = "String")]
    string: Option<TypeAttrs>,
    #[serde(rename = "Enumeration")]
    enumeration: Option<TypeAttrs>,
}

#[derive(Deserialize)]
struct TypeAttrs {
    #[serde(rename = "@start")]
    start: Option<String>,
    #[serde(rename = "@unit")]
    unit: Option<String>,
    #[serde(rename = "@derivative")]
    derivative: Option<usize>,
    #[serde(rename = "@min")]
    min: Option<String>,
    #[serde(rename = "@max")]
    max: Option<String>,
}

#[derive(Deserialize)]
struct ModelStructure {
    #[serde(rename = "Outputs", default)]
    outputs: Unknowns,
    #[serde(rename = "Derivatives", default)]
    derivatives: Unknowns,
    #[serde(rename = "InitialUnknowns", default)]
    initial_unknowns: Unknowns,
}

#[derive(Deserialize, Default)]
struct Unknowns {
    #[serde(rename = "Unknown", default)]
    unknowns: Vec<Unknown>,
}

#[derive(Deserialize)]
struct Unknown {
    #[serde(rename = "@index")]
    index: usize,
    #[serde(rename = "@dependencies")]
    dependencies: Option<String>,
    #[serde(rename = "@dependenciesKind")]
    dependencies_kind: Option<String>,
}

/// dependenciesKind must pair up with dependencies, one legal word each.
fn check_kinds(list: &str, u: &Unknown, name: &str) -> Result<(), String> {
    let Some(kinds) = &u.dependencies_kind else { return Ok(()) };
    let deps = u
        .dependencies
        .as_deref()
        .ok_or_else(|| refused(format!("ModelStructure/{list}: '{name}' has dependenciesKind without dependencies")))?;
    let kinds: Vec<&str> = kinds.split_whitespace().collect();
    if kinds.len() != deps.split_whitespace().count() {
        return Err(refused(format!(
            "ModelStructure/{list}: '{name}' has {} dependenciesKind for {} dependencies",
            kinds.len(),
            deps.split_whitespace().count()
        )));
    }
    if let Some(bad) =
        kinds.iter().find(|k| !matches!(**k, "dependent" | "constant" | "fixed" | "tunable" | "discrete"))
    {
        return Err(refused(format!("ModelStructure/{list}: '{name}' has an unknown dependenciesKind '{bad}'")));
    }
    Ok(())
}

/// One checked variable, ready for code generation.
struct Var {
    index: usize,
    name: String,
    vr: u32,
    ty: &'static str,
    causality: String,
    variability: String,
    initial: Option<String>,
    /// The start value as a Rust literal of the type.
    start: Option<String>,
    /// min and max (Real and Integer; absent bounds are ±infinity or the i32 limits).
    range: Option<(String, String)>,
    /// 1-based index of the state this variable is the derivative of.
    derivative: Option<usize>,
}

/// The message for a refused XML.
fn refused(msg: String) -> String {
    format!("modelDescription.xml: {msg}")
}

/// Default `initial` per FMI 2.0 section 2.2.7 (table of causality x variability).
fn default_initial(causality: &str, variability: &str) -> Option<&'static str> {
    match (causality, variability) {
        ("parameter", _) => Some("exact"),
        ("input", _) | ("independent", _) => None,
        ("calculatedParameter", _) => Some("calculated"),
        ("output", "constant") | ("local", "constant") => Some("exact"),
        ("output", _) | ("local", _) => Some("calculated"),
        _ => None,
    }
}

fn legal(causality: &str, variability: &str, initial: Option<&str>) -> bool {
    matches!(
        (causality, variability, initial),
        ("parameter", "fixed" | "tunable", Some("exact"))
            | ("calculatedParameter", "fixed" | "tunable", Some("calculated" | "approx"))
            | ("input", "discrete" | "continuous", None)
            | ("output", "constant", Some("exact"))
            | ("output", "discrete" | "continuous", Some("calculated" | "exact" | "approx"))
            | ("local", "constant", Some("exact"))
            | ("local", "fixed" | "tunable", Some("calculated" | "approx"))
            | ("local", "discrete" | "continuous", Some("calculated" | "exact" | "approx"))
            | ("independent", "continuous", None)
    )
}

fn check_variable(index: usize, sv: &ScalarVariable, units: &BTreeSet<&str>) -> Result<Var, String> {
    let what = format!("variable '{}' (index {index})", sv.name);
    let typed: Vec<(&'static str, &TypeAttrs)> = [
        ("Real", &sv.real),
        ("Integer", &sv.integer),
        ("Boolean", &sv.boolean),
        ("String", &sv.string),
        ("Enumeration", &sv.enumeration),
    ]
    .into_iter()
    .filter_map(|(t, a)| a.as_ref().map(|a| (t, a)))
    .collect();
    let (ty, attrs) = match typed.as_slice() {
        [one] => *one,
        _ => return Err(refused(format!("{what} must have exactly one type element"))),
    };
    if ty == "Enumeration" {
        return Err(refused(format!("{what}: Enumeration variables are not supported by the generated table")));
    }
    if sv.name.is_empty() || sv.name.chars().any(char::is_control) {
        return Err(refused(format!("{what}: the name must be non-empty without control characters")));
    }
    if sv.description.as_deref().is_none_or(str::is_empty) {
        return Err(refused(format!("{what} has no description")));
    }
    let causality = sv.causality.clone().unwrap_or_else(|| "local".into());
    let variability = sv.variability.clone().unwrap_or_else(|| "continuous".into());
    if ty != "Real" && variability == "continuous" {
        return Err(refused(format!("{what} is of type {ty} and cannot be continuous")));
    }
    let initial = sv.initial.clone().or_else(|| default_initial(&causality, &variability).map(String::from));
    if !legal(&causality, &variability, initial.as_deref()) {
        return Err(refused(format!(
            "{what}: causality=\"{causality}\", variability=\"{variability}\", initial=\"{}\" is not a legal FMI 2.0 combination",
            initial.as_deref().unwrap_or("(none)")
        )));
    }
    let needs_start = matches!(initial.as_deref(), Some("exact" | "approx")) || causality == "input";
    match (&attrs.start, needs_start) {
        (None, true) => return Err(refused(format!("{what} needs a start value (initial/causality require one)"))),
        (Some(_), false) => {
            return Err(refused(format!("{what} must not have a start value (initial=\"calculated\")")));
        }
        _ => {}
    }
    // Parsed once: the Rust literal for the table, the number for the range check.
    let start = attrs.start.as_ref().map(|text| -> Result<_, String> {
        let t = text.trim();
        let parsed = match ty {
            "Real" => t.parse::<f64>().ok().filter(|v| v.is_finite()).map(|v| (format!("{v:?}_f64"), Some(v))),
            "Integer" => t.parse::<i32>().ok().map(|v| (format!("{v}_i32"), Some(f64::from(v)))),
            "Boolean" => match t {
                "true" | "1" => Some(("true".to_string(), None)),
                "false" | "0" => Some(("false".to_string(), None)),
                _ => None,
            },
            _ => Some((format!("{text:?}"), None)),
        };
        parsed.ok_or_else(|| refused(format!("{what}: start value '{text}' is not a valid {ty}")))
    });
    let start = start.transpose()?;
    let range = check_range(&what, ty, attrs, start.as_ref().and_then(|s| s.1))?;
    if ty == "Real" {
        match &attrs.unit {
            None => return Err(refused(format!("{what} has no unit"))),
            Some(u) if !units.contains(u.as_str()) => {
                return Err(refused(format!("{what}: unit '{u}' is not declared in UnitDefinitions")));
            }
            _ => {}
        }
    }
    Ok(Var {
        index,
        name: sv.name.clone(),
        vr: sv.value_reference,
        ty,
        causality,
        variability,
        initial,
        start: start.map(|s| s.0),
        range,
        derivative: attrs.derivative,
    })
}

/// min ≤ start ≤ max, as Rust literals of the type (None for other types).
fn check_range(
    what: &str,
    ty: &str,
    attrs: &TypeAttrs,
    start: Option<f64>,
) -> Result<Option<(String, String)>, String> {
    let bound = |b: &Option<String>, name: &str, default: f64| -> Result<f64, String> {
        match b {
            None => Ok(default),
            Some(text) => {
                let parsed = match ty {
                    "Real" => text.trim().parse::<f64>().ok().filter(|v| !v.is_nan()),
                    "Integer" => text.trim().parse::<i32>().ok().map(f64::from),
                    _ => return Err(refused(format!("{what}: {name} is only defined for Real and Integer variables"))),
                };
                parsed.ok_or_else(|| refused(format!("{what}: {name} '{text}' is not a valid {ty}")))
            }
        }
    };
    if !matches!(ty, "Real" | "Integer") {
        bound(&attrs.min, "min", 0.0)?;
        bound(&attrs.max, "max", 0.0)?;
        return Ok(None);
    }
    let (lo, hi) = (bound(&attrs.min, "min", f64::NEG_INFINITY)?, bound(&attrs.max, "max", f64::INFINITY)?);
    if lo > hi {
        return Err(refused(format!("{what}: min = {lo} is above max = {hi}")));
    }
    if let Some(start) = start
        && !(lo..=hi).contains(&start)
    {
        return Err(refused(format!("{what}: start = {start} is outside [min, max] = [{lo}, {hi}]")));
    }
    let lit = |v: f64| match (ty, v) {
        ("Real", v) if v == f64::INFINITY => "f64::INFINITY".to_string(),
        ("Real", v) if v == f64::NEG_INFINITY => "f64::NEG_INFINITY".to_string(),
        ("Real", v) => format!("{v:?}_f64"),
        (_, v) if v == f64::INFINITY => "i32::MAX".to_string(),
        (_, v) if v == f64::NEG_INFINITY => "i32::MIN".to_string(),
        (_, v) => format!("{}_i32", v as i32),
    };
    Ok(Some((lit(lo), lit(hi))))
}

/// The value-reference indices (1-based) of a dependency list.
fn dependencies(list: &str, u: &Unknown, name: &str) -> Result<Vec<usize>, String> {
    let text = u.dependencies.as_deref().unwrap_or("");
    text.split_whitespace()
        .map(|d| {
            d.parse()
                .map_err(|_| refused(format!("ModelStructure/{list}: '{name}' has a non-numeric dependency '{d}'")))
        })
        .collect()
}

/// The checked ModelStructure: per unknown (by index), its declared dependencies.
struct Structure {
    /// Outputs and Derivatives: the knowns (inputs, states) each unknown depends on.
    running: BTreeMap<usize, Vec<usize>>,
    /// InitialUnknowns: the knowns in Initialization Mode (inputs, exact variables).
    initial: BTreeMap<usize, Vec<usize>>,
}

fn check_structure(md: &Fmi, vars: &[Var]) -> Result<Structure, String> {
    let by_index = |i: usize, list: &str| -> Result<&Var, String> {
        vars.get(i.wrapping_sub(1))
            .ok_or_else(|| refused(format!("ModelStructure/{list}: index {i} is not a variable (1..={})", vars.len())))
    };
    let s = &md.model_structure;
    let mut states = BTreeSet::new();
    for u in &s.derivatives.unknowns {
        let der = by_index(u.index, "Derivatives")?;
        let state = der.derivative.ok_or_else(|| {
            refused(format!("ModelStructure/Derivatives lists '{}', which has no derivative attribute", der.name))
        })?;
        by_index(state, "Derivatives (state)")?;
        states.insert(state);
    }
    let mut running = BTreeMap::new();
    let mut listed = BTreeSet::new();
    for (list, unknowns) in [("Outputs", &s.outputs.unknowns), ("Derivatives", &s.derivatives.unknowns)] {
        for u in unknowns {
            let v = by_index(u.index, list)?;
            if list == "Outputs" && v.causality != "output" {
                return Err(refused(format!(
                    "ModelStructure/Outputs lists '{}' (index {}), which is not an output",
                    v.name, v.index
                )));
            }
            check_kinds(list, u, &v.name)?;
            let deps = dependencies(list, u, &v.name)?;
            for &d in &deps {
                let k = by_index(d, &format!("{list} dependencies"))?;
                if k.causality != "input" && !states.contains(&d) {
                    return Err(refused(format!(
                        "ModelStructure/{list}: '{}' depends on '{}' (index {d}), which is neither an input nor a state",
                        v.name, k.name
                    )));
                }
            }
            if !listed.insert((list, u.index)) {
                return Err(refused(format!("ModelStructure/{list} lists '{}' twice", v.name)));
            }
            // An output that is also a state derivative (a rate output) is
            // one function of the knowns in both lists.
            if let Some(other) = running.insert(u.index, deps.clone()).filter(|other| *other != deps) {
                return Err(refused(format!(
                    "ModelStructure: '{}' is listed in Outputs and Derivatives with different dependencies ({other:?} and {deps:?})",
                    v.name
                )));
            }
        }
    }
    for v in vars.iter().filter(|v| v.causality == "output") {
        if !s.outputs.unknowns.iter().any(|u| u.index == v.index) {
            return Err(refused(format!(
                "output '{}' (index {}) is missing from ModelStructure/Outputs",
                v.name, v.index
            )));
        }
    }
    let not_exact = |v: &Var| matches!(v.initial.as_deref(), Some("approx" | "calculated"));
    let mut expected: BTreeSet<usize> = vars
        .iter()
        .filter(|v| (v.causality == "output" && not_exact(v)) || v.causality == "calculatedParameter")
        .map(|v| v.index)
        .collect();
    for u in &s.derivatives.unknowns {
        let der = &vars[u.index - 1];
        for v in [der, &vars[der.derivative.unwrap_or(u.index) - 1]] {
            if not_exact(v) {
                expected.insert(v.index);
            }
        }
    }
    let mut initial = BTreeMap::new();
    for u in &s.initial_unknowns.unknowns {
        let v = by_index(u.index, "InitialUnknowns")?;
        if !expected.contains(&u.index) {
            return Err(refused(format!(
                "ModelStructure/InitialUnknowns lists '{}' (index {}), which is not an initial unknown",
                v.name, u.index
            )));
        }
        // Absent, FMI 2.0 reads "depends on every known": a master then
        // sees an algebraic loop through every connected input.
        if u.dependencies.is_none() {
            return Err(refused(format!(
                "ModelStructure/InitialUnknowns: '{}' declares no dependencies (absent means it depends on every input and parameter)",
                v.name
            )));
        }
        check_kinds("InitialUnknowns", u, &v.name)?;
        if let Some(bad) = u
            .dependencies_kind
            .iter()
            .flat_map(|k| k.split_whitespace())
            .find(|k| !matches!(*k, "dependent" | "constant"))
        {
            return Err(refused(format!(
                "ModelStructure/InitialUnknowns: '{}' has dependenciesKind '{bad}' (only dependent and constant apply at initialization)",
                v.name
            )));
        }
        let deps = dependencies("InitialUnknowns", u, &v.name)?;
        for &d in &deps {
            let k = by_index(d, "InitialUnknowns dependencies")?;
            let known = k.causality == "input" || k.causality == "independent" || k.initial.as_deref() == Some("exact");
            if !known {
                return Err(refused(format!(
                    "ModelStructure/InitialUnknowns: '{}' depends on '{}' (index {d}), which is not known at initialization (an input or an exact variable)",
                    v.name, k.name
                )));
            }
        }
        if initial.insert(u.index, deps).is_some() {
            return Err(refused(format!("ModelStructure/InitialUnknowns lists '{}' twice", v.name)));
        }
    }
    if let Some(i) = expected.iter().find(|i| !initial.contains_key(i)) {
        return Err(refused(format!(
            "'{}' (index {i}) is missing from ModelStructure/InitialUnknowns",
            vars[i - 1].name
        )));
    }
    // At initialization an unknown can depend on an input only through its
    // running dependencies: directly, or through a state that is itself an
    // initial unknown.
    for (&i, deps) in &initial {
        // (A state's initial value is the model's own choice.)
        let Some(run) = running.get(&i).filter(|_| !states.contains(&i)) else { continue };
        let mut reachable = BTreeSet::new();
        for &d in run {
            if vars[d - 1].causality == "input" {
                reachable.insert(d);
            } else if d != i {
                let via = initial.get(&d).into_iter().flatten();
                reachable.extend(via.filter(|k| vars[**k - 1].causality == "input"));
            }
        }
        if let Some(&d) = deps.iter().find(|d| vars[**d - 1].causality == "input" && !reachable.contains(d)) {
            return Err(refused(format!(
                "ModelStructure/InitialUnknowns: '{}' depends on input '{}' (index {d}), which its Outputs/Derivatives dependencies do not reach",
                vars[i - 1].name,
                vars[d - 1].name
            )));
        }
    }
    Ok(Structure { running, initial })
}

/// The Rust identifier for an XML name: `der(v_A)` → `der_v_A`, other
/// non-identifier characters → `_`.
fn ident(name: &str) -> String {
    let inner = name.strip_prefix("der(").and_then(|r| r.strip_suffix(')')).map(|r| format!("der_{r}"));
    let base = inner.unwrap_or_else(|| name.to_string());
    let id: String = base.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
    if id.starts_with(|c: char| c.is_ascii_digit()) { format!("_{id}") } else { id }
}

fn rust_enum(out: &mut String, enum_name: &str, ty: &str, rust_ty: &str, vars: &[&Var]) {
    let start = |v: &Var| -> String { v.start.as_ref().map_or("None".into(), |lit| format!("Some({lit})")) };
    let cap = |s: &str| {
        let mut c = s.chars();
        c.next().map(|f| f.to_ascii_uppercase().to_string() + c.as_str()).unwrap_or_default()
    };
    let _ = writeln!(out, "/// The {ty} variables of modelDescription.xml, one variant per variable.");
    let _ = writeln!(out, "#[allow(non_camel_case_types, clippy::enum_variant_names)]");
    let _ = writeln!(out, "#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]");
    let _ = writeln!(out, "pub enum {enum_name} {{");
    for v in vars {
        let _ = writeln!(out, "    /// `{}` (valueReference {}, {}, {})", v.name, v.vr, v.causality, v.variability);
        let _ = writeln!(out, "    {},", ident(&v.name));
    }
    let _ = writeln!(out, "}}\n");
    let _ = writeln!(out, "impl {enum_name} {{");
    let _ = writeln!(out, "    /// Every variable of this type, in modelDescription.xml order.");
    let list: Vec<String> = vars.iter().map(|v| format!("Self::{}", ident(&v.name))).collect();
    let _ = writeln!(out, "    pub const ALL: [Self; {}] = [{}];", vars.len(), list.join(", "));
    let arms = |f: &dyn Fn(&Var) -> String| -> String {
        if vars.is_empty() {
            return "match self {}".into();
        }
        let mut s = String::from("match self {\n");
        for v in vars {
            let _ = writeln!(s, "            Self::{} => {},", ident(&v.name), f(v));
        }
        s + "        }"
    };
    let _ = writeln!(out, "    /// The variable with this value reference, if it is of type {ty}.");
    let max_vr = vars.iter().map(|v| v.vr).max();
    match max_vr {
        // Dense enough: one bounds-checked load (this runs for every value
        // of every fmi2Get/Set call).
        Some(max) if max < 4096 => {
            let mut table = vec!["None".to_string(); max as usize + 1];
            for v in vars {
                table[v.vr as usize] = format!("Some({enum_name}::{})", ident(&v.name));
            }
            let _ = writeln!(out, "    #[inline]");
            let _ = writeln!(out, "    pub const fn from_vr(vr: u32) -> Option<Self> {{");
            let _ =
                writeln!(out, "        const BY_VR: [Option<{enum_name}>; {}] = [{}];", table.len(), table.join(", "));
            let _ = writeln!(
                out,
                "        if (vr as usize) < BY_VR.len() {{ BY_VR[vr as usize] }} else {{ None }}\n    }}"
            );
        }
        _ => {
            let _ = writeln!(out, "    #[allow(clippy::match_single_binding)]");
            let _ = writeln!(out, "    #[inline]");
            let _ = writeln!(out, "    pub const fn from_vr(vr: u32) -> Option<Self> {{");
            let _ = writeln!(out, "        match vr {{");
            for v in vars {
                let _ = writeln!(out, "            {} => Some(Self::{}),", v.vr, ident(&v.name));
            }
            let _ = writeln!(out, "            _ => None,\n        }}\n    }}");
        }
    }
    let _ = writeln!(
        out,
        "    /// Its value reference.\n    pub const fn vr(self) -> u32 {{\n        {}\n    }}",
        arms(&|v| v.vr.to_string())
    );
    let _ = writeln!(
        out,
        "    /// Its name.\n    pub const fn name(self) -> &'static str {{\n        {}\n    }}",
        arms(&|v| format!("{:?}", v.name))
    );
    let _ = writeln!(
        out,
        "    /// The variable of this type with this name.\n    pub const fn named(name: &str) -> Option<Self> {{\n        let mut i = 0;\n        while i < Self::ALL.len() {{\n            if same_name(Self::ALL[i].name(), name) {{\n                return Some(Self::ALL[i]);\n            }}\n            i += 1;\n        }}\n        None\n    }}"
    );
    let _ = writeln!(
        out,
        "    /// Its causality.\n    pub const fn causality(self) -> Causality {{\n        {}\n    }}",
        arms(&|v| format!("Causality::{}", cap(&v.causality)))
    );
    let _ = writeln!(
        out,
        "    /// Its variability.\n    pub const fn variability(self) -> Variability {{\n        {}\n    }}",
        arms(&|v| format!("Variability::{}", cap(&v.variability)))
    );
    let _ = writeln!(
        out,
        "    /// Its start value, where the XML gives one.\n    pub const fn start(self) -> Option<{rust_ty}> {{\n        {}\n    }}",
        arms(&|v| start(v))
    );
    if matches!(ty, "Real" | "Integer") {
        let _ = writeln!(
            out,
            "    /// Its [min, max] (unbounded sides are the type's extremes).\n    pub const fn range(self) -> ({rust_ty}, {rust_ty}) {{\n        {}\n    }}",
            arms(&|v| v.range.as_ref().map(|(lo, hi)| format!("({lo}, {hi})")).unwrap_or_default())
        );
    }
    let _ = writeln!(out, "}}\n");
}

/// Check the XML and return the generated Rust source, or the reason it is refused.
pub fn check_and_generate(text: &str) -> Result<String, String> {
    generate(text)
}

/// For a model crate's build.rs: check `xml_path` and write the table to
/// `$OUT_DIR/model_description.rs` (include it with `include!`); on any
/// problem print it and exit with status 1, which fails the build. On ELF
/// targets it also links the cdylib with `-z nodelete`: see the comment inside.
pub fn run(xml_path: &str) {
    println!("cargo:rerun-if-changed={xml_path}");
    // The FMI layers keep their live instances and FMU states in statics. A
    // master that dlcloses the library while an instance lives (ecos does,
    // between two instantiations) and loads it again would find them empty;
    // so the library, once loaded, stays loaded (RTLD_NODELETE).
    let os = env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if matches!(
        os.as_str(),
        "linux" | "android" | "freebsd" | "netbsd" | "openbsd" | "dragonfly" | "solaris" | "illumos"
    ) {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-z,nodelete");
    }
    let text = fs::read_to_string(xml_path).unwrap_or_else(|e| {
        eprintln!("error: cannot read {xml_path}: {e}");
        process::exit(1)
    });
    let code = check_and_generate(&text).unwrap_or_else(|msg| {
        eprintln!("error: {msg}");
        process::exit(1)
    });
    let out_dir = env::var("OUT_DIR").unwrap_or_else(|_| {
        eprintln!("error: OUT_DIR is not set");
        process::exit(1)
    });
    let dest = Path::new(&out_dir).join("model_description.rs");
    if let Err(e) = fs::write(&dest, code) {
        eprintln!("error: cannot write {}: {e}", dest.display());
        process::exit(1);
    }
}

fn generate(text: &str) -> Result<String, String> {
    let md: Fmi = quick_xml::de::from_str(text).map_err(|e| refused(format!("cannot parse: {e}")))?;

    if md.fmi_version != "2.0" {
        return Err(refused(format!("fmiVersion is '{}', expected 2.0", md.fmi_version)));
    }
    let guid = md.guid.trim();
    if guid.is_empty() {
        return Err(refused("the guid attribute is empty".into()));
    }
    let cs = md.co_simulation.as_ref().ok_or_else(|| refused("no <CoSimulation> element".into()))?;
    if let Some(me) = &md.model_exchange {
        if me.model_identifier != cs.model_identifier {
            return Err(refused("ModelExchange and CoSimulation must share one modelIdentifier (one binary)".into()));
        }
    }
    let units: BTreeSet<&str> = md.unit_definitions.units.iter().map(|u| u.name.as_str()).collect();
    let vars: Vec<Var> = md
        .model_variables
        .variables
        .iter()
        .enumerate()
        .map(|(i, sv)| check_variable(i + 1, sv, &units))
        .collect::<Result<_, _>>()?;

    let mut names = BTreeMap::new();
    let mut vrs = BTreeMap::new();
    for v in &vars {
        if let Some(first) = names.insert(v.name.as_str(), v.index) {
            return Err(refused(format!(
                "variable '{}' (index {}) has the same name as index {first}",
                v.name, v.index
            )));
        }
        if let Some(other) = vrs.insert(v.vr, v.name.as_str()) {
            return Err(refused(format!(
                "variable '{}' has valueReference {}, already used by '{other}'",
                v.name, v.vr
            )));
        }
    }
    let mut idents = BTreeMap::new();
    for v in &vars {
        if let Some(other) = idents.insert(ident(&v.name), v.name.as_str()) {
            return Err(refused(format!(
                "variable '{}' and '{other}' map to the same Rust identifier {}",
                v.name,
                ident(&v.name)
            )));
        }
    }
    let structure = check_structure(&md, &vars)?;
    let categories: Vec<&str> = md.log_categories.categories.iter().map(|c| c.name.as_str()).collect();
    let mut seen = BTreeSet::new();
    for c in &categories {
        if !seen.insert(*c) {
            return Err(refused(format!("log category '{c}' is declared twice")));
        }
    }
    // The FMI core logs each status under these names (fmi-core/src/logger.rs).
    for required in ["logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal"] {
        if !seen.contains(required) {
            return Err(refused(format!("LogCategories must declare '{required}' (the FMI layer logs under it)")));
        }
    }
    let de = md.default_experiment.as_ref();

    let mut out = String::new();
    let _ = writeln!(out, "// Generated by build.rs from modelDescription.xml. Do not edit.\n");
    let _ = writeln!(out, "/// The model's GUID; fmi2Instantiate refuses any other.\npub const GUID: &str = {guid:?};");
    let _ = writeln!(out, "/// modelName from the XML.\npub const MODEL_NAME: &str = {:?};", md.model_name);
    let _ = writeln!(
        out,
        "/// modelIdentifier: the binary's file name.\npub const MODEL_IDENTIFIER: &str = {:?};",
        cs.model_identifier
    );
    let _ = writeln!(
        out,
        "/// Declared log categories, in XML order.\npub const LOG_CATEGORIES: &[&str] = &{categories:?};"
    );
    let _ = writeln!(
        out,
        "/// DefaultExperiment (startTime, stopTime, stepSize).\npub const DEFAULT_EXPERIMENT: (f64, f64, f64) = ({:?}, {:?}, {:?});",
        de.and_then(|d| d.start_time).unwrap_or(0.0),
        de.and_then(|d| d.stop_time).unwrap_or(1.0),
        de.and_then(|d| d.step_size).unwrap_or(1e-3)
    );
    let _ = writeln!(out, "/// Number of ScalarVariables.\npub const NUM_VARIABLES: usize = {};\n", vars.len());
    let states: Vec<(String, String)> = md
        .model_structure
        .derivatives
        .unknowns
        .iter()
        .map(|u| {
            let der = &vars[u.index - 1];
            let state = &vars[der.derivative.unwrap_or(u.index) - 1];
            (format!("RealVar::{}", ident(&state.name)), format!("RealVar::{}", ident(&der.name)))
        })
        .collect();
    let _ = writeln!(
        out,
        "/// Continuous states (ModelStructure/Derivatives order) and their derivative variables.\npub const CONTINUOUS_STATES: [(RealVar, RealVar); {}] = [{}];\n",
        states.len(),
        states.iter().map(|(s, d)| format!("({s}, {d})")).collect::<Vec<_>>().join(", ")
    );
    let _ = writeln!(
        out,
        "/// Whether the XML declares Model Exchange.\npub const HAS_MODEL_EXCHANGE: bool = {};\n",
        md.model_exchange.is_some()
    );
    let _ = writeln!(
        out,
        "/// numberOfEventIndicators.\npub const NUMBER_OF_EVENT_INDICATORS: usize = {};\n",
        md.number_of_event_indicators
    );
    let _ = writeln!(out, "use {FMI_PATH}::{{Causality, Variability}};\n");
    let _ = writeln!(
        out,
        "/// Whether two names are equal (usable in constants).\npub const fn same_name(a: &str, b: &str) -> bool {{\n    let (a, b) = (a.as_bytes(), b.as_bytes());\n    if a.len() != b.len() {{\n        return false;\n    }}\n    let mut i = 0;\n    while i < a.len() {{\n        if a[i] != b[i] {{\n            return false;\n        }}\n        i += 1;\n    }}\n    true\n}}\n"
    );
    for (enum_name, ty, rust_ty) in [
        ("RealVar", "Real", "f64"),
        ("IntegerVar", "Integer", "i32"),
        ("BooleanVar", "Boolean", "bool"),
        ("StringVar", "String", "&'static str"),
    ] {
        let of_type: Vec<&Var> = vars.iter().filter(|v| v.ty == ty).collect();
        rust_enum(&mut out, enum_name, ty, rust_ty, &of_type);
    }
    let real_inputs: Vec<&Var> = vars.iter().filter(|v| v.ty == "Real" && v.causality == "input").collect();
    let real_outputs: Vec<&Var> =
        md.model_structure.outputs.unknowns.iter().map(|u| &vars[u.index - 1]).filter(|v| v.ty == "Real").collect();
    for (list, what, order, of) in [
        ("REAL_INPUTS", "input", "in XML order", &real_inputs),
        ("REAL_OUTPUTS", "output", "in ModelStructure/Outputs order", &real_outputs),
    ] {
        let names: Vec<String> = of.iter().map(|v| format!("RealVar::{}", ident(&v.name))).collect();
        let _ = writeln!(
            out,
            "/// The Real {what}s, {order}: position k is {what} index k.\npub const {list}: [RealVar; {}] = [{}];\n",
            of.len(),
            names.join(", ")
        );
        let mut arms = String::new();
        for (k, v) in of.iter().enumerate() {
            let _ = writeln!(arms, "            Self::{} => Some({k}),", ident(&v.name));
        }
        let _ = writeln!(
            out,
            "impl RealVar {{\n    /// Its position in [`{list}`], if it is a Real {what}.\n    #[allow(unreachable_patterns)]\n    #[inline]\n    pub const fn {what}_index(self) -> Option<usize> {{\n        match self {{\n{arms}            _ => None,\n        }}\n    }}\n}}\n"
        );
    }
    let deps_table = |table: &BTreeMap<usize, Vec<usize>>| -> String {
        let rows: Vec<String> = table
            .iter()
            .map(|(u, deps)| {
                let names: Vec<String> = deps.iter().map(|d| format!("{:?}", vars[d - 1].name)).collect();
                format!("    ({:?}, &[{}]),", vars[u - 1].name, names.join(", "))
            })
            .collect();
        format!("&[\n{}\n]", rows.join("\n"))
    };
    let _ = writeln!(
        out,
        "/// ModelStructure/Outputs and Derivatives: each unknown with the knowns it depends on, by name.\npub const DEPENDENCIES: &[(&str, &[&str])] = {};\n",
        deps_table(&structure.running)
    );
    let _ = writeln!(
        out,
        "/// ModelStructure/InitialUnknowns: each unknown with the knowns it depends on in Initialization Mode, by name.\npub const INITIAL_DEPENDENCIES: &[(&str, &[&str])] = {};\n",
        deps_table(&structure.initial)
    );
    let _ =
        writeln!(out, "/// Name and type of the variable with this value reference, of any type (for error messages).");
    let _ =
        writeln!(out, "pub const fn describe_vr(vr: u32) -> Option<(&'static str, &'static str)> {{\n    match vr {{");
    for v in &vars {
        let _ = writeln!(out, "        {} => Some(({:?}, {:?})),", v.vr, v.name, v.ty);
    }
    let _ = writeln!(out, "        _ => None,\n    }}\n}}");

    Ok(out)
}
