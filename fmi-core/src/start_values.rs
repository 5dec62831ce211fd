//! The start values of the packaged modelDescription.xml (FMI 2.0 or 3.0).
//!
//! The XML is the FMU's statement of its defaults, and a tool may ship the
//! same binary with edited start values (the FMI cross-check rules do). So
//! at instantiation the FMU reads `<resources>/../modelDescription.xml`,
//! or, where a master extracted only resources/ and binaries/ (fmpy does),
//! the copy `<resources>/modelDescription.xml` packaged with it, and applies
//! the parameter and input start values through the normal, checked
//! setters; a reset applies them again. Without a readable file the
//! compiled-in defaults (from the XML at build time) hold.

use serde::Deserialize;
use std::path::Path;

#[derive(Deserialize)]
struct Md {
    #[serde(rename = "@guid")]
    guid: Option<String>,
    #[serde(rename = "@instantiationToken")]
    token: Option<String>,
    #[serde(rename = "ModelVariables")]
    variables: Vars,
}

#[derive(Deserialize)]
struct Vars {
    #[serde(rename = "$value", default)]
    list: Vec<Var>,
}

/// A variable: FMI 2.0 names its type in a child element, FMI 3.0 in the
/// element's own name.
#[derive(Deserialize)]
enum Var {
    ScalarVariable(Scalar),
    Float64(Attrs),
    Int32(Attrs),
    Boolean(Attrs),
    #[serde(other)]
    Other,
}

#[derive(Deserialize)]
struct Scalar {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    vr: u32,
    #[serde(rename = "@causality")]
    causality: Option<String>,
    #[serde(rename = "Real")]
    real: Option<Start>,
    #[serde(rename = "Integer")]
    integer: Option<Start>,
    #[serde(rename = "Boolean")]
    boolean: Option<Start>,
}

#[derive(Deserialize)]
struct Attrs {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    vr: u32,
    #[serde(rename = "@causality")]
    causality: Option<String>,
    #[serde(rename = "@start")]
    start: Option<String>,
}

#[derive(Deserialize)]
struct Start {
    #[serde(rename = "@start")]
    start: Option<String>,
}

/// One start value to apply.
#[derive(Clone, Debug, PartialEq)]
pub enum StartValue {
    /// A Real (Float64).
    Real(u32, f64),
    /// An Integer (Int32).
    Integer(u32, i32),
    /// A Boolean.
    Boolean(u32, bool),
}

/// A start value with the variable's name (for messages).
#[derive(Clone, Debug, PartialEq)]
pub struct Named {
    /// Variable name.
    pub name: String,
    /// The value.
    pub value: StartValue,
}

/// The variable's name, value reference, causality, type (0 Real, 1
/// Integer, 2 Boolean) and start, if it is of one of those types and has one.
fn flat(v: Var) -> Option<(String, u32, Option<String>, u8, String)> {
    match v {
        Var::ScalarVariable(s) => {
            let (ty, start) = [(0, s.real), (1, s.integer), (2, s.boolean)]
                .into_iter()
                .find_map(|(ty, st)| st.and_then(|st| st.start).map(|start| (ty, start)))?;
            Some((s.name, s.vr, s.causality, ty, start))
        }
        Var::Float64(a) => Some((a.name, a.vr, a.causality, 0, a.start?)),
        Var::Int32(a) => Some((a.name, a.vr, a.causality, 1, a.start?)),
        Var::Boolean(a) => Some((a.name, a.vr, a.causality, 2, a.start?)),
        Var::Other => None,
    }
}

/// Parameter and input start values of the XML text, if its GUID or
/// instantiationToken (as `word` names it) is `token`.
pub fn parse(text: &str, token: &str, word: &str) -> Result<Vec<Named>, String> {
    let md: Md = quick_xml::de::from_str(text).map_err(|e| format!("cannot parse: {e}"))?;
    let theirs = md.guid.or(md.token).unwrap_or_default();
    if theirs != token {
        return Err(format!("its {word} {theirs} is not this binary's {token}"));
    }
    let mut out = Vec::new();
    for (name, vr, causality, ty, s) in md.variables.list.into_iter().filter_map(flat) {
        if !matches!(causality.as_deref(), Some("parameter" | "input")) {
            continue;
        }
        let bad = || format!("start value '{s}' of '{name}' is not valid");
        let value = match ty {
            0 => StartValue::Real(vr, s.trim().parse().map_err(|_| bad())?),
            1 => StartValue::Integer(vr, s.trim().parse().map_err(|_| bad())?),
            _ => StartValue::Boolean(
                vr,
                match s.trim() {
                    "true" | "1" => true,
                    "false" | "0" => false,
                    _ => return Err(bad()),
                },
            ),
        };
        out.push(Named { name, value });
    }
    Ok(out)
}

/// Read the start values next to the resources directory `dir`. `Ok(None)`
/// when there is no directory or no file (the compiled defaults hold).
pub fn read(dir: Option<&Path>, token: &str, word: &str) -> Result<Option<Vec<Named>>, String> {
    let Some(dir) = dir else { return Ok(None) };
    let candidates =
        [dir.parent().map(|root| root.join("modelDescription.xml")), Some(dir.join("modelDescription.xml"))];
    for file in candidates.into_iter().flatten() {
        if let Ok(text) = std::fs::read_to_string(&file) {
            return parse(&text, token, word).map(Some).map_err(|e| format!("{}: {e}", file.display()));
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML2: &str = r#"<fmiModelDescription fmiVersion="2.0" modelName="T" guid="{g}">
  <ModelVariables>
    <ScalarVariable name="m_A" valueReference="1" causality="parameter" variability="tunable"><Real start="317.5"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="2" causality="parameter" variability="fixed"><Integer start="3"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="3" causality="parameter" variability="fixed"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="4" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="5" causality="output" variability="continuous"><Real/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;

    const XML3: &str = r#"<fmiModelDescription fmiVersion="3.0" modelName="T" instantiationToken="{g}">
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="m_A" valueReference="1" causality="parameter" variability="tunable" start="317.5"/>
    <Int32 name="mode" valueReference="2" causality="parameter" variability="fixed" start="3"/>
    <Boolean name="on" valueReference="3" causality="parameter" variability="fixed" start="true"/>
    <Float64 name="u" valueReference="4" causality="input" variability="continuous" start="0"/>
    <Float64 name="y" valueReference="5" causality="output" variability="continuous"/>
    <String name="s" valueReference="6" causality="parameter" variability="fixed"><Start value="x"/></String>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn parameter_and_input_starts_are_read_from_either_version() {
        for xml in [XML2, XML3] {
            let starts = parse(xml, "{g}", "token").unwrap();
            let values: Vec<_> = starts.iter().map(|s| (s.name.as_str(), s.value.clone())).collect();
            assert_eq!(
                values,
                [
                    ("m_A", StartValue::Real(1, 317.5)),
                    ("mode", StartValue::Integer(2, 3)),
                    ("on", StartValue::Boolean(3, true)),
                    ("u", StartValue::Real(4, 0.0))
                ]
            );
            assert!(parse(xml, "{other}", "token").unwrap_err().contains("token"));
            let broken = xml.replacen(r#"start="317.5""#, r#"start="heavy""#, 1);
            assert!(parse(&broken, "{g}", "token").unwrap_err().contains("m_A"));
        }
    }
}
