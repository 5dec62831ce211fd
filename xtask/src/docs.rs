//! The `documentation/index.html` of each FMU, generated when it is packaged:
//! the facts (model name, GUID or instantiation token, FMI version,
//! capability flags, every variable) come from its `modelDescription.xml`
//! (FMI 2.0 or FMI 3.0), the prose from
//! `docs/fmu/<modelIdentifier>.md`. Nothing in it is kept by hand, so it
//! cannot drift from the interface it documents.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use quick_xml::XmlVersion;
use quick_xml::events::{BytesStart, Event};

use crate::Result;

/// Renders the documentation of FMU `id` and writes it to
/// `<target>/fmu/<id>/documentation/index.html`; returns that path.
pub fn write_index(root: &Path, target: &Path, id: &str, xml: &str) -> Result<PathBuf> {
    let html = render(root, id, xml)?;
    let dir = target.join("fmu").join(id).join("documentation");
    fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let path = dir.join("index.html");
    crate::write_file(&path, &html)?;
    Ok(path)
}

/// The documentation of FMU `id` for its model description `xml` (FMI 2.0
/// or 3.0), with the prose of `docs/fmu/<id>.md`.
pub fn render(root: &Path, id: &str, xml: &str) -> Result<String> {
    let text_path = root.join("docs").join("fmu").join(format!("{id}.md"));
    let text = fs::read_to_string(&text_path).map_err(|e| format!("cannot read {}: {e}", text_path.display()))?;
    render_index(xml, &text).map_err(|e| format!("{id}'s modelDescription.xml: {e}"))
}

/// An element's attributes, in document order.
type Attributes = Vec<(String, String)>;

/// The parts of a modelDescription.xml the documentation shows.
#[derive(Default)]
struct ModelDescription {
    /// The attributes of `fmiModelDescription`; None until it is read.
    model: Option<Attributes>,
    /// `("Co-Simulation" | "Model Exchange", attributes)` per interface element.
    interfaces: Vec<(&'static str, Attributes)>,
    /// The attributes of `DefaultExperiment`, if there is one.
    default_experiment: Option<Attributes>,
    /// The ScalarVariables, in XML order.
    variables: Vec<Variable>,
    /// The log categories: (name, description).
    log_categories: Vec<(String, String)>,
}

/// One variable: its own attributes, and its type element's (FMI 3.0: the
/// same element's).
struct Variable {
    attributes: Attributes,
    /// `Real`, `Integer`, `Boolean`, `String` or `Enumeration` (FMI 2.0), the
    /// element name (FMI 3.0: `Float64`, `Int32`, …).
    ty: String,
    type_attributes: Attributes,
}

fn get<'a>(attributes: &'a Attributes, key: &str) -> Option<&'a str> {
    attributes.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

fn attributes_of(element: &BytesStart) -> Result<Attributes> {
    element
        .attributes()
        .map(|attribute| {
            let attribute = attribute.map_err(|e| format!("bad attribute: {e}"))?;
            let key = <_ as AsRef<str>>::as_ref(&attribute.key).to_owned();
            let value = attribute.normalized_value(XmlVersion::Explicit1_0).map_err(|e| format!("{key}: {e}"))?;
            Ok((key, value.into_owned()))
        })
        .collect()
}

fn parse(xml: &str) -> Result<ModelDescription> {
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut md = ModelDescription::default();
    // The element path from the root, to tell a variable's type element
    // from the same name elsewhere (TypeDefinitions).
    let mut path: Vec<String> = Vec::new();
    loop {
        let event = reader.read_event().map_err(|e| format!("not well-formed XML: {e}"))?;
        let (element, empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                path.pop();
                continue;
            }
            Event::Eof => match path.last() {
                Some(open) => return Err(format!("not well-formed XML: <{open}> is not closed")),
                None => break,
            },
            _ => continue,
        };
        let name = <_ as AsRef<str>>::as_ref(&element.name()).to_owned();
        let parent = path.last().map(String::as_str);
        match (parent, name.as_str()) {
            (None, "fmiModelDescription") => md.model = Some(attributes_of(element)?),
            (Some("fmiModelDescription"), "CoSimulation") => {
                md.interfaces.push(("Co-Simulation", attributes_of(element)?));
            }
            (Some("fmiModelDescription"), "ModelExchange") => {
                md.interfaces.push(("Model Exchange", attributes_of(element)?));
            }
            (Some("fmiModelDescription"), "DefaultExperiment") => md.default_experiment = Some(attributes_of(element)?),
            (Some("LogCategories"), "Category") => {
                let attributes = attributes_of(element)?;
                let field = |key| get(&attributes, key).unwrap_or_default().to_owned();
                md.log_categories.push((field("name"), field("description")));
            }
            (Some("ModelVariables"), "ScalarVariable") => md.variables.push(Variable {
                attributes: attributes_of(element)?,
                ty: String::new(),
                type_attributes: Vec::new(),
            }),
            (Some("ScalarVariable"), ty @ ("Real" | "Integer" | "Boolean" | "String" | "Enumeration")) => {
                let variable = md.variables.last_mut().ok_or("a variable type outside a ScalarVariable")?;
                variable.ty = ty.to_owned();
                variable.type_attributes = attributes_of(element)?;
            }
            // FMI 3.0: the element is the type, and holds unit, start, min, max itself.
            (Some("ModelVariables"), ty) if is_fmi3_variable(ty) => {
                let attributes = attributes_of(element)?;
                md.variables.push(Variable {
                    attributes: attributes.clone(),
                    ty: ty.to_owned(),
                    type_attributes: attributes,
                });
            }
            _ => {}
        }
        if !empty {
            path.push(name);
        }
    }
    // Co-Simulation first: the interface most masters use.
    md.interfaces.sort_by_key(|(kind, _)| *kind != "Co-Simulation");
    if md.model.is_none() {
        return Err("no fmiModelDescription element".to_owned());
    }
    if let Some(v) = md.variables.iter().find(|v| v.ty.is_empty()) {
        return Err(format!("ScalarVariable {:?} has no type element", get(&v.attributes, "name").unwrap_or("?")));
    }
    Ok(md)
}

/// Whether `name` is a variable element of FMI 3.0 (`Float64`, `Int32`, …).
fn is_fmi3_variable(name: &str) -> bool {
    ["Float", "Int", "UInt"].iter().any(|p| name.starts_with(p))
        || matches!(name, "Boolean" | "String" | "Binary" | "Enumeration")
}

/// Text with `<`, `>`, `&` and `"` escaped for HTML.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

const STYLE: &str = "\
body { font-family: system-ui, sans-serif; max-width: 76em; margin: 2em auto; padding: 0 1em; line-height: 1.45; color: #222; }
h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.8em; }
table { border-collapse: collapse; margin: 0.8em 0; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
table.variables td:last-child { min-width: 22em; }
code, pre { background: #f3f3f3; font-family: ui-monospace, \"DejaVu Sans Mono\", monospace; font-size: 0.95em; }
pre { padding: 0.5em 1em; overflow-x: auto; }
footer { margin-top: 2em; color: #666; font-size: 0.9em; }";

/// The whole page: the facts of `xml` around the prose of `text` (markdown).
fn render_index(xml: &str, text: &str) -> Result<String> {
    let md = parse(xml)?;
    let model = |key| md.model.as_ref().and_then(|m| get(m, key)).unwrap_or("");
    let name = escape(model("modelName"));
    let mut html = String::new();
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{name} — FMI {} FMU</title>\n<style>\n{STYLE}\n</style>\n</head>\n<body>\n<h1>{name}</h1>\n<p>{}</p>\n",
        escape(model("fmiVersion")),
        escape(model("description"))
    );

    let interfaces: Vec<&str> = md.interfaces.iter().map(|(kind, _)| *kind).collect();
    let mut facts = vec![
        ("FMI version", model("fmiVersion").to_owned()),
        ("Interfaces", interfaces.join(", ")),
        (
            "Model identifier",
            md.interfaces.first().and_then(|(_, a)| get(a, "modelIdentifier")).unwrap_or("").to_owned(),
        ),
        ("Version", model("version").to_owned()),
        ("GUID", model("guid").to_owned()),
        ("Instantiation token", model("instantiationToken").to_owned()),
        ("Event indicators", model("numberOfEventIndicators").to_owned()),
    ];
    if let Some(experiment) = &md.default_experiment {
        let text: Vec<String> = experiment.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        facts.push(("Default experiment", text.join(", ")));
    }
    html.push_str("<table>\n");
    for (key, value) in facts.iter().filter(|(_, v)| !v.is_empty()) {
        let _ = writeln!(html, "<tr><th>{key}</th><td><code>{}</code></td></tr>", escape(value));
    }
    html.push_str("</table>\n");

    html.push_str(&markdown(text));

    html.push_str("<h2>Capability flags</h2>\n<table>\n<tr><th>Flag</th>");
    for kind in &interfaces {
        let _ = write!(html, "<th>{kind}</th>");
    }
    html.push_str("</tr>\n");
    let mut flags: Vec<&str> = Vec::new();
    for (_, attributes) in &md.interfaces {
        for (key, _) in attributes {
            if key != "modelIdentifier" && !flags.contains(&key.as_str()) {
                flags.push(key);
            }
        }
    }
    for flag in flags {
        let _ = write!(html, "<tr><td><code>{}</code></td>", escape(flag));
        for (_, attributes) in &md.interfaces {
            let _ = write!(html, "<td>{}</td>", escape(get(attributes, flag).unwrap_or("–")));
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</table>\n");

    html.push_str("<h2>Variables</h2>\n<p>VR: value reference. Start: the start value, – where the variable has none (calculated).</p>\n<table class=\"variables\">\n<tr><th>Name</th><th>VR</th><th>Causality</th><th>Variability</th><th>Type</th><th>Unit</th><th>Start</th><th>Min</th><th>Max</th><th>Description</th></tr>\n");
    // The standard's defaults where the XML leaves them out (FMI 3.0:
    // continuous only for the float types).
    let fmi3 = model("fmiVersion").starts_with('3');
    for v in &md.variables {
        let own = |key| escape(get(&v.attributes, key).unwrap_or(""));
        let typed = |key| escape(get(&v.type_attributes, key).unwrap_or(""));
        let fmi3_discrete = fmi3 && !v.ty.starts_with("Float");
        let causality = escape(get(&v.attributes, "causality").unwrap_or("local"));
        let variability =
            escape(get(&v.attributes, "variability").unwrap_or(if fmi3_discrete { "discrete" } else { "continuous" }));
        let start = get(&v.type_attributes, "start").map_or_else(|| "–".to_owned(), escape);
        let _ = writeln!(
            html,
            "<tr><td><code>{}</code></td><td>{}</td><td>{causality}</td><td>{variability}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            own("name"),
            own("valueReference"),
            escape(&v.ty),
            typed("unit"),
            start,
            typed("min"),
            typed("max"),
            own("description"),
        );
    }
    html.push_str("</table>\n");

    if !md.log_categories.is_empty() {
        html.push_str("<h2>Log categories</h2>\n<table>\n");
        for (category, description) in &md.log_categories {
            let _ =
                writeln!(html, "<tr><td><code>{}</code></td><td>{}</td></tr>", escape(category), escape(description));
        }
        html.push_str("</table>\n");
    }
    html.push_str(
        "<footer>Generated by <code>cargo xtask fmu</code> from this FMU's modelDescription.xml and its text in the project's docs/fmu/.</footer>\n</body>\n</html>\n",
    );
    Ok(html)
}

/// The markdown the FMU texts use, as HTML: `#` headings, paragraphs,
/// `- ` lists, `|` tables, fenced code blocks; inline `code`, **bold** and
/// `[links](url)`. Anything else is text.
fn markdown(text: &str) -> String {
    let mut html = String::new();
    let lines: Vec<&str> = text.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i].trim_end();
        if line.trim().is_empty() {
            i += 1;
        } else if line.starts_with("```") {
            html.push_str("<pre><code>");
            i += 1;
            while i < lines.len() && !lines[i].starts_with("```") {
                html.push_str(&escape(lines[i]));
                html.push('\n');
                i += 1;
            }
            html.push_str("</code></pre>\n");
            i += 1;
        } else if let Some((level, title)) = heading(line) {
            let _ = writeln!(html, "<h{level}>{}</h{level}>", inline(title));
            i += 1;
        } else if line.starts_with('|') {
            html.push_str("<table>\n");
            let mut header = true;
            while i < lines.len() && lines[i].starts_with('|') {
                let cells: Vec<&str> = lines[i].trim().trim_matches('|').split('|').map(str::trim).collect();
                let rule = cells.iter().all(|c| !c.is_empty() && c.chars().all(|ch| matches!(ch, '-' | ':')));
                if !rule {
                    let tag =
                        if header && lines.get(i + 1).is_some_and(|next| next.contains("---")) { "th" } else { "td" };
                    html.push_str("<tr>");
                    for cell in cells {
                        let _ = write!(html, "<{tag}>{}</{tag}>", inline(cell));
                    }
                    html.push_str("</tr>\n");
                }
                header = false;
                i += 1;
            }
            html.push_str("</table>\n");
        } else if line.starts_with("- ") {
            html.push_str("<ul>\n");
            while i < lines.len() && lines[i].starts_with("- ") {
                let mut item = lines[i][2..].trim().to_owned();
                i += 1;
                while i < lines.len() && lines[i].starts_with("  ") && !lines[i].trim().is_empty() {
                    item.push(' ');
                    item.push_str(lines[i].trim());
                    i += 1;
                }
                let _ = writeln!(html, "<li>{}</li>", inline(&item));
            }
            html.push_str("</ul>\n");
        } else {
            let mut paragraph = Vec::new();
            while i < lines.len() {
                let l = lines[i].trim_end();
                if l.trim().is_empty()
                    || l.starts_with("```")
                    || l.starts_with('|')
                    || l.starts_with("- ")
                    || heading(l).is_some()
                {
                    break;
                }
                paragraph.push(l.trim());
                i += 1;
            }
            let _ = writeln!(html, "<p>{}</p>", inline(&paragraph.join(" ")));
        }
    }
    html
}

/// `(level, title)` of a `#`…`######` heading line.
fn heading(line: &str) -> Option<(usize, &str)> {
    let level = line.chars().take_while(|&c| c == '#').count();
    let title = line[level..].strip_prefix(' ')?;
    (1..=6).contains(&level).then_some((level, title.trim()))
}

/// Inline markdown: `code` (taken literally), **bold**, `[text](url)`.
fn inline(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    let mut bold = false;
    while let Some(c) = rest.chars().next() {
        if c == '`'
            && let Some(end) = rest[1..].find('`')
        {
            let _ = write!(out, "<code>{}</code>", escape(&rest[1..=end]));
            rest = &rest[end + 2..];
        } else if rest.starts_with("**") {
            out.push_str(if bold { "</strong>" } else { "<strong>" });
            bold = !bold;
            rest = &rest[2..];
        } else if let Some((label, url, len)) = link(rest) {
            let _ = write!(out, "<a href=\"{}\">{}</a>", escape(url), inline(label));
            rest = &rest[len..];
        } else {
            out.push_str(&escape(&rest[..c.len_utf8()]));
            rest = &rest[c.len_utf8()..];
        }
    }
    if bold {
        out.push_str("</strong>");
    }
    out
}

/// A `[label](url)` at the start of `text`: label, url, length in bytes.
fn link(text: &str) -> Option<(&str, &str, usize)> {
    let label_end = text.strip_prefix('[')?.find("](")? + 1;
    let url_end = text[label_end + 2..].find(')')? + label_end + 2;
    Some((&text[1..label_end], &text[label_end + 2..url_end], url_end + 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    const QUARTERCAR: &str = include_str!("../../modelDescription.xml");
    const SKYHOOK: &str = include_str!("../../skyhook/modelDescription.xml");

    /// `(name, valueReference)` of every ScalarVariable, found by plain text
    /// search rather than by the parser under test.
    fn variables_by_text(xml: &str) -> Vec<(String, String)> {
        let attribute = |element: &str, key: &str| -> String {
            let start = element.find(&format!(" {key}=\"")).expect("attribute present") + key.len() + 3;
            element[start..start + element[start..].find('"').unwrap()].to_owned()
        };
        xml.split("<ScalarVariable").skip(1).map(|e| (attribute(e, "name"), attribute(e, "valueReference"))).collect()
    }

    /// Every FMU of fmus.toml: (name, its FMI 2.0 model description).
    fn every_fmu() -> Vec<(String, String)> {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
        let manifest = fmu_build::manifest::Manifest::read(root).unwrap();
        manifest
            .packaged()
            .map(|f| (f.name.clone(), fs::read_to_string(root.join(&f.model_description)).unwrap()))
            .collect()
    }

    #[test]
    fn every_fmu_has_its_text_and_a_page_in_each_of_its_versions() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
        let manifest = fmu_build::manifest::Manifest::read(root).unwrap();
        assert!(manifest.packaged().count() >= 3);
        for (fmu, (name, xml)) in manifest.packaged().zip(every_fmu()) {
            let text = fs::read_to_string(root.join("docs").join("fmu").join(format!("{name}.md"))).unwrap();
            assert!(text.len() > 100, "docs/fmu/{name}.md says too little");
            let html = render(root, &name, &xml).unwrap();
            assert!(html.contains(&format!("<h1>{name}</h1>")) && html.contains("— FMI 2.0 FMU</title>"));
            if fmu.has_fmi3() {
                let html = render(root, &name, &crate::fmi3_xml::generate(&xml).unwrap()).unwrap();
                assert!(html.contains("— FMI 3.0 FMU</title>"), "{name}");
            }
        }
    }

    #[test]
    fn the_page_lists_every_variable_of_the_xml_in_its_own_row() {
        let fmus = every_fmu();
        assert!(fmus.iter().any(|(name, _)| name == "Skyhook"));
        for (_, xml) in &fmus {
            let xml = xml.as_str();
            let html = render_index(xml, "").unwrap();
            let variables = variables_by_text(xml);
            assert!(variables.len() >= 5, "the XML scan found too few variables");
            for (name, vr) in &variables {
                let row = format!("<tr><td><code>{}</code></td><td>{vr}</td>", escape(name));
                assert_eq!(html.matches(&row).count(), 1, "{name} (vr {vr}) should have exactly one row");
            }
            // The variables table has one row per variable, plus its header.
            let table = &html[html.find("<h2>Variables</h2>").unwrap()..];
            let table = &table[..table.find("</table>").unwrap()];
            assert_eq!(table.matches("<tr>").count(), variables.len() + 1);
        }
    }

    #[test]
    fn the_page_shows_the_model_facts_and_every_capability_flag() {
        let html = render_index(QUARTERCAR, "").unwrap();
        assert!(html.contains("<h1>QuarterCar</h1>"));
        assert!(html.contains("{61588c91-2c8a-4da9-9de2-5a5e86ebe334}"));
        assert!(html.contains("<th>Co-Simulation</th><th>Model Exchange</th>"));
        assert!(html.contains("<tr><td><code>canInterpolateInputs</code></td><td>true</td><td>–</td></tr>"));
        assert!(
            html.contains("<tr><td><code>completedIntegratorStepNotNeeded</code></td><td>–</td><td>false</td></tr>")
        );
        assert!(
            html.contains("<tr><td><code>providesDirectionalDerivative</code></td><td>true</td><td>true</td></tr>")
        );
        assert!(html.contains("<tr><td><code>m_A</code></td><td>1</td><td>parameter</td><td>tunable</td><td>Real</td><td>kg</td><td>317.5</td><td>0</td><td></td>"));
        let skyhook = render_index(SKYHOOK, "").unwrap();
        assert!(skyhook.contains("<tr><td><code>canInterpolateInputs</code></td><td>false</td></tr>"));
    }

    #[test]
    fn an_fmi3_description_shows_its_own_facts_flags_and_variables() {
        let xml = crate::fmi3_xml::generate(QUARTERCAR).unwrap();
        let html = render_index(&xml, "").unwrap();
        assert!(html.contains("<title>QuarterCar — FMI 3.0 FMU</title>"), "{html}");
        assert!(
            html.contains("<tr><th>Instantiation token</th><td><code>{61588c91-2c8a-4da9-9de2-5a5e86ebe334}</code>")
        );
        assert!(!html.contains("<th>GUID</th>") && !html.contains("canInterpolateInputs"));
        assert!(html.contains("<tr><td><code>canGetAndSetFMUState</code></td><td>true</td><td>true</td></tr>"));
        assert!(html.contains("<tr><td><code>m_A</code></td><td>1</td><td>parameter</td><td>tunable</td><td>Float64</td><td>kg</td><td>317.5</td><td>0</td><td></td>"));
        assert!(html.contains("<tr><td><code>roadType</code></td><td>"), "{html}");
        // One row per variable: the FMI 2.0 ones, time and the event indicators.
        let table = &html[html.find("<h2>Variables</h2>").unwrap()..];
        let table = &table[..table.find("</table>").unwrap()];
        let indicators = xml.matches("<EventIndicator ").count();
        assert!(indicators > 0);
        assert_eq!(table.matches("<tr>").count(), variables_by_text(QUARTERCAR).len() + 1 + indicators + 1);
        // FMI 3.0's default variability of a non-float variable is discrete.
        let int = r#"<fmiModelDescription fmiVersion="3.0" modelName="I" instantiationToken="{i}">
            <ModelVariables><Int32 name="n" valueReference="1" causality="parameter"/><Float64 name="x" valueReference="2"/></ModelVariables>
            </fmiModelDescription>"#;
        let html = render_index(int, "").unwrap();
        assert!(
            html.contains("<tr><td><code>n</code></td><td>1</td><td>parameter</td><td>discrete</td><td>Int32</td>")
        );
        assert!(
            html.contains("<tr><td><code>x</code></td><td>2</td><td>local</td><td>continuous</td><td>Float64</td>")
        );
    }

    #[test]
    fn markup_in_the_xml_is_escaped() {
        let xml = r#"<fmiModelDescription fmiVersion="2.0" modelName="A&lt;b&gt;" guid="{x}" description="x &amp; &quot;y&quot;">
            <ModelVariables><ScalarVariable name="der(x&lt;1)" valueReference="1"><Real/></ScalarVariable></ModelVariables>
            </fmiModelDescription>"#;
        let html = render_index(xml, "").unwrap();
        assert!(html.contains("<h1>A&lt;b&gt;</h1>"));
        assert!(html.contains("<p>x &amp; &quot;y&quot;</p>"));
        assert!(
            html.contains(
                "<tr><td><code>der(x&lt;1)</code></td><td>1</td><td>local</td><td>continuous</td><td>Real</td>"
            )
        );
    }

    #[test]
    fn a_broken_xml_is_an_error() {
        assert!(render_index("<fmiModelDescription><ModelVariables>", "").unwrap_err().contains("not well-formed"));
        assert!(render_index("<other/>", "").unwrap_err().contains("no fmiModelDescription"));
        let untyped = r#"<fmiModelDescription><ModelVariables><ScalarVariable name="x" valueReference="1"/></ModelVariables></fmiModelDescription>"#;
        assert!(render_index(untyped, "").unwrap_err().contains("\"x\" has no type element"));
    }

    #[test]
    fn markdown_blocks_and_inline_markup() {
        let text = "## Title\n\nA *plain* line\nwith `a<b` and **bold** and [a link](https://x.org/?a=1&b=2).\n\n- one\n  more\n- two\n\n| A | B |\n|---|---|\n| `1` | 2 |\n\n```\nx < y\n```\n";
        let html = markdown(text);
        assert_eq!(
            html,
            "<h2>Title</h2>\n<p>A *plain* line with <code>a&lt;b</code> and <strong>bold</strong> and <a href=\"https://x.org/?a=1&amp;b=2\">a link</a>.</p>\n\
             <ul>\n<li>one more</li>\n<li>two</li>\n</ul>\n\
             <table>\n<tr><th>A</th><th>B</th></tr>\n<tr><td><code>1</code></td><td>2</td></tr>\n</table>\n\
             <pre><code>x &lt; y\n</code></pre>\n"
        );
    }
}
