//! The FMI 3.0 FMUs: their modelDescription.xml is generated from the FMI
//! 2.0 one of the same model (one source of the interface: the same value
//! references, names, units, start values, min/max and ModelStructure), and
//! packaged with the same binary as `target/fmu/fmi3/<modelIdentifier>.fmu`.
//!
//! The translation:
//! * Real → Float64, Integer → Int32, Boolean → Boolean, String → String
//!   (an Enumeration or a declaredType is refused: no model has one);
//!   ModelStructure indices become value references.
//! * FMI 3.0 declares what FMI 2.0 leaves implicit: the independent variable
//!   `time` (value reference [`fmi3::TIME_VR`]) and one Float64 variable per
//!   event indicator ([`fmi3::EVENT_INDICATOR_VR`] + k), which the `fmi3`
//!   layer answers.
//! * A model with event indicators has events in Co-Simulation too, located
//!   inside fmi3DoStep: `hasEventMode`, `providesIntermediateUpdate` and
//!   `canReturnEarlyAfterIntermediateUpdate` are declared for it.
//! * Capability flags are renamed (`canGetAndSetFMUstate` →
//!   `canGetAndSetFMUState`, `providesDirectionalDerivative` →
//!   `providesDirectionalDerivatives`, and the adjoint derivatives with it);
//!   `canInterpolateInputs`, `canRunAsynchronuously` and
//!   `canNotUseMemoryManagementFunctions` have no FMI 3.0 counterpart.

use super::platforms::{self, Platform};
use super::{Entry, Fmu, Result, Workspace, read, write_file, write_zip};
use quick_xml::XmlVersion;
use quick_xml::escape::escape;
use quick_xml::events::{BytesStart, Event};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::fs;
use std::path::PathBuf;

/// An element of the FMI 2.0 XML: name, attributes in order, children.
#[derive(Debug)]
pub(crate) struct Element {
    pub(crate) name: String,
    attrs: Vec<(String, String)>,
    pub(crate) children: Vec<Element>,
}

impl Element {
    pub(crate) fn attr(&self, key: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    pub(crate) fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    fn start(e: &BytesStart<'_>) -> Result<Self> {
        let name = e.name().as_ref().to_owned();
        let mut attrs = Vec::new();
        for a in e.attributes() {
            let a = a.map_err(|err| format!("<{name}>: bad attribute: {err}"))?;
            let key = a.key.as_ref().to_owned();
            let value = a.normalized_value(XmlVersion::Implicit1_0).map_err(|err| format!("<{name} {key}>: {err}"))?;
            attrs.push((key, value.into_owned()));
        }
        Ok(Self { name, attrs, children: Vec::new() })
    }
}

/// The element tree of an XML text (text and comments dropped).
pub(crate) fn parse(text: &str) -> Result<Element> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut stack: Vec<Element> = Vec::new();
    loop {
        let event = reader.read_event().map_err(|e| format!("XML error at {}: {e}", reader.buffer_position()))?;
        match event {
            Event::Start(e) => stack.push(Element::start(&e)?),
            Event::Empty(e) => {
                let el = Element::start(&e)?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(el),
                    None => return Ok(el),
                }
            }
            Event::End(_) => {
                let el = stack.pop().ok_or("unbalanced end tag")?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(el),
                    None => return Ok(el),
                }
            }
            Event::Eof => return Err("no root element".into()),
            _ => {}
        }
    }
}

/// ` key="value"` for each pair whose value is present.
fn attrs<'a>(pairs: impl IntoIterator<Item = (&'a str, Option<&'a str>)>) -> String {
    let mut out = String::new();
    for (k, v) in pairs {
        if let Some(v) = v {
            let _ = write!(out, " {k}=\"{}\"", escape(v));
        }
    }
    out
}

/// Copy an element and its children unchanged (units, log categories).
fn copy(el: &Element, indent: usize, out: &mut String) {
    let pad = " ".repeat(indent);
    let a = attrs(el.attrs.iter().map(|(k, v)| (k.as_str(), Some(v.as_str()))));
    if el.children.is_empty() {
        let _ = writeln!(out, "{pad}<{}{a}/>", el.name);
    } else {
        let _ = writeln!(out, "{pad}<{}{a}>", el.name);
        for c in &el.children {
            copy(c, indent + 2, out);
        }
        let _ = writeln!(out, "{pad}</{}>", el.name);
    }
}

/// FMI 2.0 status names in copied text (the log categories' descriptions)
/// as the FMI 3.0 layer returns them.
fn fmi3_status_names(text: &str) -> String {
    ["OK", "Warning", "Discard", "Error", "Fatal"]
        .iter()
        .fold(text.to_owned(), |t, s| t.replace(&format!("fmi2{s}"), &format!("fmi3{s}")))
}

/// The FMI 3.0 modelDescription.xml for an FMI 2.0 one.
pub fn generate(fmi2: &str) -> Result<String> {
    let root = parse(fmi2)?;
    if root.name != "fmiModelDescription" || root.attr("fmiVersion") != Some("2.0") {
        return Err("not an FMI 2.0 modelDescription.xml".into());
    }
    let n_indicators: usize = root
        .attr("numberOfEventIndicators")
        .unwrap_or("0")
        .parse()
        .map_err(|_| "numberOfEventIndicators is not a number")?;
    let vars: Vec<&Element> = root
        .child("ModelVariables")
        .ok_or("no ModelVariables")?
        .children
        .iter()
        .filter(|c| c.name == "ScalarVariable")
        .collect();
    let vr_of_index = |index: &str| -> Result<String> {
        let i: usize = index.parse().map_err(|_| format!("index {index} is not a number"))?;
        let var = i.checked_sub(1).and_then(|i| vars.get(i)).ok_or(format!("index {index} names no variable"))?;
        Ok(var.attr("valueReference").unwrap_or_default().to_owned())
    };
    // FMI 3.0 value references are unique over all variables, and the
    // layer's own must be free.
    let mut seen = BTreeSet::new();
    for v in &vars {
        let name = v.attr("name").unwrap_or("?");
        let vr: u32 =
            v.attr("valueReference").and_then(|s| s.parse().ok()).ok_or(format!("'{name}': bad valueReference"))?;
        let layer = vr == fmi3::TIME_VR
            || (fmi3::EVENT_INDICATOR_VR..fmi3::EVENT_INDICATOR_VR + n_indicators as u32).contains(&vr);
        if layer || !seen.insert(vr) {
            return Err(format!("'{name}': valueReference {vr} is not unique in FMI 3.0 (or is the layer's own)"));
        }
        if name == "time" {
            return Err("a variable is named 'time', the name of the FMI 3.0 independent variable".into());
        }
    }

    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ =
        writeln!(out, "<!-- Generated by `cargo xtask fmu` from the FMI 2.0 modelDescription.xml: edit that one. -->");
    let header = [
        ("fmiVersion", Some("3.0")),
        ("modelName", root.attr("modelName")),
        ("instantiationToken", root.attr("guid")),
        ("description", root.attr("description")),
        ("author", root.attr("author")),
        ("version", root.attr("version")),
        ("copyright", root.attr("copyright")),
        ("license", root.attr("license")),
        ("generationTool", root.attr("generationTool")),
        ("variableNamingConvention", root.attr("variableNamingConvention")),
    ];
    let _ = writeln!(out, "<fmiModelDescription{}>", attrs(header));
    // Event mode and early return exactly for a model with event indicators;
    // fmi3InstantiateCoSimulation refuses eventModeUsed by the same rule.
    let events = n_indicators > 0;
    let flag = |b: bool| Some(if b { "true" } else { "false" });
    if let Some(me) = root.child("ModelExchange") {
        let completed_not_needed = me.attr("completedIntegratorStepNotNeeded") == Some("true");
        let dd = me.attr("providesDirectionalDerivative");
        let a = attrs([
            ("modelIdentifier", me.attr("modelIdentifier")),
            ("needsExecutionTool", me.attr("needsExecutionTool")),
            ("canBeInstantiatedOnlyOncePerProcess", me.attr("canBeInstantiatedOnlyOncePerProcess")),
            ("canGetAndSetFMUState", me.attr("canGetAndSetFMUstate")),
            ("canSerializeFMUState", me.attr("canSerializeFMUstate")),
            ("providesDirectionalDerivatives", dd),
            ("providesAdjointDerivatives", dd),
            ("needsCompletedIntegratorStep", flag(!completed_not_needed)),
            ("providesEvaluateDiscreteStates", flag(false)),
        ]);
        let _ = writeln!(out, "  <ModelExchange{a}/>");
    }
    if let Some(cs) = root.child("CoSimulation") {
        let dd = cs.attr("providesDirectionalDerivative");
        let a = attrs([
            ("modelIdentifier", cs.attr("modelIdentifier")),
            ("needsExecutionTool", cs.attr("needsExecutionTool")),
            ("canBeInstantiatedOnlyOncePerProcess", cs.attr("canBeInstantiatedOnlyOncePerProcess")),
            ("canGetAndSetFMUState", cs.attr("canGetAndSetFMUstate")),
            ("canSerializeFMUState", cs.attr("canSerializeFMUstate")),
            ("providesDirectionalDerivatives", dd),
            ("providesAdjointDerivatives", dd),
            ("canHandleVariableCommunicationStepSize", cs.attr("canHandleVariableCommunicationStepSize")),
            ("maxOutputDerivativeOrder", cs.attr("maxOutputDerivativeOrder")),
            ("providesIntermediateUpdate", flag(events)),
            ("mightReturnEarlyFromDoStep", flag(events)),
            ("canReturnEarlyAfterIntermediateUpdate", flag(events)),
            ("hasEventMode", flag(events)),
            ("providesEvaluateDiscreteStates", flag(false)),
        ]);
        let _ = writeln!(out, "  <CoSimulation{a}/>");
    }
    for section in ["UnitDefinitions", "LogCategories", "DefaultExperiment"] {
        if let Some(el) = root.child(section) {
            let mut text = String::new();
            copy(el, 2, &mut text);
            out.push_str(&fmi3_status_names(&text));
        }
    }

    out.push_str("  <ModelVariables>\n");
    let time_vr = fmi3::TIME_VR.to_string();
    let time = attrs([
        ("name", Some("time")),
        ("valueReference", Some(time_vr.as_str())),
        ("causality", Some("independent")),
        ("variability", Some("continuous")),
        ("description", Some("Simulation time")),
    ]);
    // Seconds where the model defines the unit (an undefined unit is invalid).
    let units = root.child("UnitDefinitions").map(|u| u.children.as_slice()).unwrap_or_default();
    let seconds = units.iter().any(|u| u.attr("name") == Some("s"));
    let _ = writeln!(out, "    <Float64{time}{}/>", if seconds { " unit=\"s\"" } else { "" });
    for v in &vars {
        let name = v.attr("name").unwrap_or("?");
        let (ty, el) = [("Float64", "Real"), ("Int32", "Integer"), ("Boolean", "Boolean"), ("String", "String")]
            .iter()
            .find_map(|(ty, el)| v.child(el).map(|c| (*ty, c)))
            .ok_or(format!("'{name}': no Real, Integer, Boolean or String element (Enumeration is not translated)"))?;
        if el.attr("declaredType").is_some() {
            return Err(format!("'{name}': declaredType is not translated"));
        }
        let derivative = el.attr("derivative").map(vr_of_index).transpose()?;
        let mut pairs: Vec<(&str, Option<&str>)> =
            ["name", "valueReference", "description", "causality", "variability", "initial"]
                .iter()
                .map(|k| (*k, v.attr(k)))
                .collect();
        pairs.push(("canHandleMultipleSetPerTimeInstant", v.attr("canHandleMultipleSetPerTimeInstant")));
        let typed: &[&str] = match ty {
            "Float64" => &["quantity", "unit", "displayUnit", "relativeQuantity", "min", "max", "nominal", "unbounded"],
            "Int32" => &["quantity", "min", "max"],
            _ => &[],
        };
        pairs.extend(typed.iter().map(|k| (*k, el.attr(k))));
        if ty != "String" {
            pairs.push(("start", el.attr("start")));
        }
        pairs.push(("derivative", derivative.as_deref()));
        if ty == "Float64" {
            pairs.push(("reinit", v.attr("reinit")));
        }
        let a = attrs(pairs);
        match (ty, el.attr("start")) {
            ("String", Some(s)) => {
                let _ = writeln!(out, "    <String{a}><Start value=\"{}\"/></String>", escape(s));
            }
            _ => {
                let _ = writeln!(out, "    <{ty}{a}/>");
            }
        }
    }
    for k in 0..n_indicators {
        let vr = (fmi3::EVENT_INDICATOR_VR + k as u32).to_string();
        let name = format!("eventIndicator{}", k + 1);
        let what = format!("Event indicator {} of the model (a state event where it crosses zero)", k + 1);
        let a = attrs([
            ("name", Some(name.as_str())),
            ("valueReference", Some(vr.as_str())),
            ("description", Some(what.as_str())),
            ("causality", Some("local")),
            ("variability", Some("continuous")),
        ]);
        let _ = writeln!(out, "    <Float64{a}/>");
    }
    out.push_str("  </ModelVariables>\n");

    out.push_str("  <ModelStructure>\n");
    let structure = root.child("ModelStructure").ok_or("no ModelStructure")?;
    for (section, element) in
        [("Outputs", "Output"), ("Derivatives", "ContinuousStateDerivative"), ("InitialUnknowns", "InitialUnknown")]
    {
        let Some(list) = structure.child(section) else { continue };
        for u in list.children.iter().filter(|c| c.name == "Unknown") {
            let vr = vr_of_index(u.attr("index").ok_or(format!("{section}: Unknown without index"))?)?;
            let deps = u
                .attr("dependencies")
                .map(|d| d.split_whitespace().map(vr_of_index).collect::<Result<Vec<_>>>().map(|v| v.join(" ")))
                .transpose()?;
            let a = attrs([
                ("valueReference", Some(vr.as_str())),
                ("dependencies", deps.as_deref()),
                ("dependenciesKind", u.attr("dependenciesKind")),
            ]);
            let _ = writeln!(out, "    <{element}{a}/>");
        }
    }
    for k in 0..n_indicators {
        let _ = writeln!(out, "    <EventIndicator valueReference=\"{}\"/>", fmi3::EVENT_INDICATOR_VR + k as u32);
    }
    out.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    Ok(out)
}

/// `target/fmu/fmi3/<modelIdentifier>.fmu`.
pub(crate) fn fmu3_path(ws: &Workspace, id: &str) -> PathBuf {
    ws.target.join("fmu").join("fmi3").join(format!("{id}.fmu"))
}

/// Writes `target/fmu/fmi3/<modelIdentifier>.fmu` for one built library:
/// the generated XML (also in resources/, where the binary reads its start
/// values), the binary and the documentation.
pub fn package_fmu3(ws: &Workspace, spec: &Fmu, targets: &[&Platform]) -> Result<PathBuf> {
    let id = spec.name.as_str();
    let source = ws.root.join(&spec.model_description);
    let text = String::from_utf8(read(&source)?).map_err(|_| format!("{} is not UTF-8", source.display()))?;
    let xml = generate(&text).map_err(|e| format!("{}: FMI 3.0 translation: {e}", source.display()))?;
    let out_dir = ws.target.join("fmu").join("fmi3");
    fs::create_dir_all(&out_dir).map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let generated = out_dir.join(format!("{id}.modelDescription.xml"));
    let tuples: Vec<&str> = targets.iter().map(|p| p.fmi3_tuple).collect();
    write_file(&generated, &platforms::annotate_model_description3(&xml, &tuples)?)?;
    // Its facts and variables are those of the FMI 3.0 description.
    let html = crate::docs::render(&ws.root, id, &xml)?;
    let documentation = out_dir.join(format!("{id}.index.html"));
    write_file(&documentation, &platforms::annotate_documentation(&html, &tuples, true)?)?;
    let mut entries = vec![
        Entry { name: "modelDescription.xml".to_owned(), source: generated.clone(), mode: 0o644 },
        Entry { name: "resources/modelDescription.xml".to_owned(), source: generated, mode: 0o644 },
        Entry { name: "documentation/index.html".to_owned(), source: documentation, mode: 0o644 },
    ];
    // The binaries staged (stripped, exports checked) for the FMI 2.0 FMU: one library serves both.
    for platform in targets {
        entries.push(Entry {
            name: format!("binaries/{}/{}", platform.fmi3_tuple, platform.fmu_binary_name(id)),
            source: platform.staged_library(ws, id),
            mode: 0o755,
        });
    }
    let fmu = fmu3_path(ws, id);
    write_zip(&fmu, &entries)?;
    println!("{}", fmu.display());
    Ok(fmu)
}

#[cfg(test)]
mod tests {
    use super::generate;

    const XML: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="T" guid="{g}" numberOfEventIndicators="1">
  <CoSimulation modelIdentifier="T" canGetAndSetFMUstate="true" providesDirectionalDerivative="true" canInterpolateInputs="true"/>
  <LogCategories><Category name="logStatusWarning" description="Calls that returned fmi2Warning"/></LogCategories>
  <ModelVariables>
    <ScalarVariable name="k &amp; m" valueReference="3" causality="parameter" variability="fixed"><Real unit="N" start="2" min="0"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="5" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="6" causality="local" variability="continuous"><Real derivative="2"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="7" causality="parameter" variability="fixed"><Integer start="1" max="8"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies="2" dependenciesKind="constant"/></Outputs>
    <Derivatives><Unknown index="3" dependencies="1 2"/></Derivatives>
    <InitialUnknowns><Unknown index="2"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn translates_types_indices_and_flags() {
        let out = generate(XML).unwrap();
        assert!(out.contains(r#"fmiVersion="3.0" modelName="T" instantiationToken="{g}""#), "{out}");
        assert!(out.contains(r#"<Float64 name="time" valueReference="0" causality="independent""#), "{out}");
        assert!(out.contains(r#"<Float64 name="k &amp; m" valueReference="3" causality="parameter" variability="fixed" unit="N" min="0" start="2"/>"#), "{out}");
        assert!(out.contains(r#"<Float64 name="der(x)" valueReference="6" causality="local" variability="continuous" derivative="5"/>"#), "{out}");
        assert!(
            out.contains(
                r#"<Int32 name="n" valueReference="7" causality="parameter" variability="fixed" max="8" start="1"/>"#
            ),
            "{out}"
        );
        assert!(out.contains(r#"<Output valueReference="5" dependencies="5" dependenciesKind="constant"/>"#), "{out}");
        assert!(out.contains(r#"<ContinuousStateDerivative valueReference="6" dependencies="3 5"/>"#), "{out}");
        assert!(out.contains(r#"<InitialUnknown valueReference="5"/>"#), "{out}");
        assert!(out.contains(r#"<EventIndicator valueReference="1000000"/>"#), "{out}");
        assert!(out.contains(r#"canGetAndSetFMUState="true""#) && out.contains(r#"providesAdjointDerivatives="true""#));
        assert!(out.contains(r#"hasEventMode="true""#) && !out.contains("canInterpolateInputs"), "{out}");
        assert!(out.contains(r#"description="Calls that returned fmi3Warning""#) && !out.contains("fmi2"), "{out}");
    }

    #[test]
    fn refuses_what_fmi3_cannot_hold() {
        let dup = XML.replace(r#"name="n" valueReference="7""#, r#"name="n" valueReference="5""#);
        assert!(generate(&dup).unwrap_err().contains("not unique"));
        let zero = XML.replace(r#"valueReference="3""#, r#"valueReference="0""#);
        assert!(generate(&zero).is_err());
        let bad = XML.replace(r#"derivative="2""#, r#"derivative="9""#);
        assert!(generate(&bad).unwrap_err().contains("index 9"));
    }
}
