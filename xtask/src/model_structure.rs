//! `cargo xtask model-structure`: the ModelStructure `Outputs`,
//! `Derivatives` and `InitialUnknowns` of QuarterCar's `modelDescription.xml`
//! derived from the physics, and the check (run when the FMUs are packaged)
//! that the XML holds exactly them.
//!
//! An output that is a row of the state-space model (`physics::model::out`)
//! depends on the knowns whose entries in its rows of C and D are non-zero;
//! a state derivative on those of its rows of A and B. The entries are
//! taken in every contact mode, for every setting of the Boolean parameters
//! and two settings of the other fixed parameters, each at two sets of the
//! tunable parameters (generic values: no entry is zero by accident). A
//! state whose rows of A and B are zero and whose row of E is one input's
//! unit vector follows that input (an external body's y_A, v_A follow y_B,
//! v_B): its column counts as that input's, as in the binding's partials.
//!
//! The kind of a dependency, as FMI 2.0 defines it: `constant` if the entry
//! is one value everywhere, `fixed` if it changes with the fixed parameters
//! only, `tunable` if with the tunable ones too but not between contact
//! modes, else `discrete` (it changes when the mode does).
//!
//! The outputs that are no row of the model: y_road (the road input with
//! the built-in profile, `Simulator::total_input`), contact (the switching
//! functions that toggle it, `Simulator::guards`; kind `dependent`, as a
//! Boolean has no coefficient) and the ride metrics (integrals over the
//! past: no instantaneous dependency).
//!
//! `InitialUnknowns`: each output and state derivative at initialization
//! (see [`initial_values`]) depends on the inputs and parameters whose
//! change moves it at some setting. The parameters that are no physics
//! parameter shape the built-in road, which acts through the road input's
//! value and slope. The binding's own perturbation test
//! (`initial_unknowns_depend_on_exactly_the_declared_knowns`) checks the
//! result against the FMU's values.

use super::Result;
use super::fmi3_xml::{self, Element};
use quartercar_physics::model::{inp, out};
use quartercar_physics::{Flag, Input, Mode, NU, NX, Param, Parameters, Road, Simulator, State, StateSpace};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The command that rewrites the lists, as the check's message names it.
pub const COMMAND: &str = "cargo xtask model-structure";

/// How an output that is no row of C and D depends on the knowns.
#[derive(Clone, Copy, Debug)]
enum Other {
    /// The road input y_S with the built-in profile.
    Road,
    /// The tyre-contact flag, switched by the guards.
    Contact,
    /// Accumulated over the past.
    History,
}

/// The outputs that are no row of the state-space model, by how the binding computes them.
const OTHER_OUTPUTS: [(&str, Other); 6] = [
    ("y_road", Other::Road),
    ("contact", Other::Contact),
    ("rmsBodyAcceleration", Other::History),
    ("a_w", Other::History),
    ("rmsSuspensionTravel", Other::History),
    ("rmsDynamicTireLoad", Other::History),
];

#[derive(Clone, Copy, Debug)]
enum Source {
    /// Row of C and D.
    Row(usize),
    /// Row of A and B (the derivative of this state).
    Derivative(usize),
    Other(Other),
}

/// A variable of the XML.
struct Var {
    name: String,
    causality: String,
    variability: String,
    /// 1-based index of the state it is the derivative of.
    derivative: Option<usize>,
}

/// One unknown: its 1-based index, its dependencies (ascending) and their kinds.
#[derive(Debug, PartialEq)]
struct Unknown {
    index: usize,
    deps: Vec<(usize, &'static str)>,
}

/// The derived `Outputs`, `Derivatives` and `InitialUnknowns` (whose
/// dependencies have no kinds: "").
#[derive(Debug, PartialEq)]
struct Structure {
    outputs: Vec<Unknown>,
    derivatives: Vec<Unknown>,
    initial: Vec<Unknown>,
}

fn variables(root: &Element) -> Result<Vec<Var>> {
    let list = root.child("ModelVariables").ok_or("no ModelVariables")?;
    list.children
        .iter()
        .filter(|c| c.name == "ScalarVariable")
        .map(|sv| {
            let name = sv.attr("name").ok_or("a ScalarVariable has no name")?.to_owned();
            let derivative = sv
                .children
                .first()
                .and_then(|t| t.attr("derivative"))
                .map(|d| d.parse().map_err(|_| format!("'{name}': derivative '{d}' is not an index")))
                .transpose()?;
            Ok(Var {
                causality: sv.attr("causality").unwrap_or("local").to_owned(),
                variability: sv.attr("variability").unwrap_or("continuous").to_owned(),
                derivative,
                name,
            })
        })
        .collect()
}

/// One parameter set: which fixed setting, which tunable set.
struct Setting {
    fixed: usize,
    tunable: usize,
    p: Parameters,
}

/// Every fixed setting (each combination of the Boolean parameters, two
/// sets of the other fixed ones) at two sets of the tunable parameters.
/// Each parameter moves by its own factor, so no ratio of two stays put.
fn settings(vars: &[Var]) -> Result<Vec<Setting>> {
    let defaults = Parameters::default();
    let mut settings = Vec::new();
    let flag_settings = 1usize << Flag::ALL.len();
    for fixed in 0..2 {
        for bits in 0..flag_settings {
            for tunable in 0..2 {
                let mut p = defaults;
                for (k, param) in Param::ALL.into_iter().enumerate() {
                    let var = vars
                        .iter()
                        .find(|v| v.name == param.name())
                        .ok_or(format!("parameter '{}' of the physics is no variable of the XML", param.name()))?;
                    // A zero default (d_R, travelLimit, F_load) would hide its entries.
                    let generic = if defaults.get(param) > 0.0 { defaults.get(param) } else { 0.7 };
                    let moved = if var.variability == "tunable" { tunable } else { fixed };
                    let factor = 1.0 + moved as f64 * (0.13 + 0.07 * k as f64);
                    p.set(param, generic * factor).map_err(|e| e.to_string())?;
                }
                for (k, flag) in Flag::ALL.iter().enumerate() {
                    p.set_flag(*flag, bits >> k & 1 == 1);
                }
                settings.push(Setting { fixed: fixed * flag_settings + bits, tunable, p });
            }
        }
    }
    Ok(settings)
}

/// The input each state follows, if its rows of A and B are zero and its
/// row of E is that input's unit vector.
fn followed_inputs(ss: &StateSpace) -> [Option<usize>; NX] {
    std::array::from_fn(|i| {
        let still = ss.a.row(i).iter().chain(ss.b.row(i).iter()).all(|v| *v == 0.0);
        let e = ss.e.row(i);
        let ones: Vec<usize> = (0..NU).filter(|&j| e[j] != 0.0).collect();
        match ones.as_slice() {
            [j] if still && e[*j] == 1.0 => Some(*j),
            _ => None,
        }
    })
}

/// The unknown's partials in `mode` by column (the states, then the inputs).
fn entries(source: Source, sim: &Simulator, mode: Mode, ss: &StateSpace) -> [f64; NX + NU] {
    let mut row = [0.0; NX + NU];
    let (x_part, u_part) = match source {
        Source::Row(i) => (ss.c.row(i).clone_owned(), ss.d.row(i).clone_owned()),
        Source::Derivative(i) => (ss.a.row(i).clone_owned(), ss.b.row(i).clone_owned()),
        Source::Other(Other::History) => return row,
        Source::Other(other) => {
            let zero = Input::zeros();
            let road = |u: &Input| sim.total_input(u, &zero, 0.0, 0.0).0[inp::Y_S];
            let unit_input = |j: usize| Input::from_fn(|k, _| f64::from(k == j));
            let unit_state = |j: usize| State::from_fn(|k, _| f64::from(k == j));
            match other {
                Other::Road => {
                    for j in 0..NU {
                        row[NX + j] = road(&unit_input(j)) - road(&zero);
                    }
                }
                _ => {
                    // The guards whose sign change toggles contact.
                    let slots: Vec<usize> =
                        (0..3).filter(|&s| Simulator::switched(mode, s).contact != mode.contact).collect();
                    let guard = |x: &State, u: &Input| -> Vec<f64> {
                        let g = sim.guards(mode, x, (road(u), 0.0));
                        slots.iter().map(|&s| g[s]).collect()
                    };
                    let base = guard(&State::zeros(), &zero);
                    let moved = |g: Vec<f64>| g.iter().zip(&base).map(|(a, b)| (a - b).abs()).sum();
                    for (j, r) in row[..NX].iter_mut().enumerate() {
                        *r = moved(guard(&unit_state(j), &zero));
                    }
                    for j in 0..NU {
                        row[NX + j] = moved(guard(&State::zeros(), &unit_input(j)));
                    }
                }
            }
            return row;
        }
    };
    row[..NX].copy_from_slice(x_part.as_slice());
    row[NX..].copy_from_slice(u_part.as_slice());
    row
}

/// A partial at one point: (fixed setting, tunable set, value).
type Partial = (usize, usize, f64);

/// The FMI 2.0 kind of a dependency from its partial at every point, or
/// None if it is zero everywhere.
fn kind(values: &[Partial]) -> Option<&'static str> {
    if values.iter().all(|v| v.2 == 0.0) {
        return None;
    }
    let one_value_per = |key: &dyn Fn(&Partial) -> (usize, usize)| {
        let mut seen = BTreeMap::new();
        values.iter().all(|v| *seen.entry(key(v)).or_insert(v.2) == v.2)
    };
    Some(if one_value_per(&|_| (0, 0)) {
        "constant"
    } else if one_value_per(&|v| (v.0, 0)) {
        "fixed"
    } else if one_value_per(&|v| (v.0, v.1)) {
        "tunable"
    } else {
        "discrete"
    })
}

/// The `Outputs` and `Derivatives` the physics gives the variables of `root`.
fn derive(root: &Element) -> Result<Structure> {
    let vars = variables(root)?;
    let index_of = |name: &str, what: &str| -> Result<usize> {
        let i = vars
            .iter()
            .position(|v| v.name == name)
            .ok_or(format!("the physics' {what} '{name}' is no variable of the XML"))?;
        Ok(i + 1)
    };
    let mut state_index = [0; NX];
    for (i, name) in quartercar_physics::model::st::NAMES.iter().enumerate() {
        state_index[i] = index_of(name, "state")?;
        if !vars.iter().any(|v| v.derivative == Some(state_index[i])) {
            return Err(format!(
                "the physics' state '{name}' is no continuous state of the XML (no derivative names it)"
            ));
        }
    }
    let mut input_index = [0; NU];
    for (j, name) in inp::NAMES.iter().enumerate() {
        input_index[j] = index_of(name, "input")?;
        if vars[input_index[j] - 1].causality != "input" {
            return Err(format!("the physics' input '{name}' is no input of the XML"));
        }
    }
    let mut unknowns: Vec<(bool, usize, Source)> = Vec::new();
    for (i, v) in vars.iter().enumerate().filter(|(_, v)| v.causality == "output") {
        let source = match out::NAMES.iter().position(|n| *n == v.name) {
            Some(row) => Source::Row(row),
            None => match OTHER_OUTPUTS.iter().find(|(n, _)| *n == v.name) {
                Some((_, other)) => Source::Other(*other),
                None => {
                    return Err(format!(
                        "output '{}' is neither a row of the state-space model (physics::model::out) nor one of {:?} (xtask/src/model_structure.rs)",
                        v.name,
                        OTHER_OUTPUTS.map(|o| o.0)
                    ));
                }
            },
        };
        unknowns.push((true, i + 1, source));
    }
    let derivatives: Vec<usize> =
        (0..NX).filter_map(|i| vars.iter().position(|v| v.derivative == Some(state_index[i])).map(|d| d + 1)).collect();
    for (i, d) in derivatives.iter().enumerate() {
        unknowns.push((false, *d, Source::Derivative(i)));
    }

    let mut knowns: Vec<usize> = state_index.iter().chain(&input_index).copied().collect();
    knowns.sort_unstable();
    // Per unknown and known: the partial at every point.
    let mut values: Vec<BTreeMap<usize, Vec<Partial>>> = vec![BTreeMap::new(); unknowns.len()];
    for setting in settings(&vars)? {
        let sim = Simulator::new(&setting.p, Road::none());
        for m in 0..Mode::COUNT {
            let mode = Mode::from_index(m);
            let ss = StateSpace::for_mode(&setting.p, mode);
            let followed = followed_inputs(&ss);
            for (k, (_, _, source)) in unknowns.iter().enumerate() {
                let row = entries(*source, &sim, mode, &ss);
                let mut by_known: BTreeMap<usize, f64> = knowns.iter().map(|&i| (i, 0.0)).collect();
                for (col, v) in row.iter().enumerate() {
                    let known = match col.checked_sub(NX) {
                        Some(j) => input_index[j],
                        None => followed[col].map_or(state_index[col], |j| input_index[j]),
                    };
                    *by_known.entry(known).or_default() += v;
                }
                for (known, v) in by_known {
                    values[k].entry(known).or_default().push((setting.fixed, setting.tunable, v));
                }
            }
        }
    }
    let initial = initial_unknowns(&vars, &unknowns, &input_index)?;
    let mut structure = Structure { outputs: Vec::new(), derivatives: Vec::new(), initial };
    for ((is_output, index, source), per_known) in unknowns.into_iter().zip(values) {
        let deps: Vec<(usize, &'static str)> = per_known
            .iter()
            .filter_map(|(known, v)| kind(v).map(|k| (*known, k)))
            .map(|(known, k)| (known, if matches!(source, Source::Other(Other::Contact)) { "dependent" } else { k }))
            .collect();
        let list = if is_output { &mut structure.outputs } else { &mut structure.derivatives };
        list.push(Unknown { index, deps });
    }
    Ok(structure)
}

/// A known in Initialization Mode.
#[derive(Clone, Copy)]
enum Known {
    Input(usize),
    Param(Param),
    Flag(Flag),
    /// A parameter of the built-in road profile: it acts through the road
    /// input's value and slope.
    Road,
}

/// The unknowns' values at initialization: the states at equilibrium (0),
/// an external body's at its inputs, in the linear mode (the contact mode
/// is chosen when initialization ends), `u` the road input with the profile.
fn initial_values(p: &Parameters, u: &Input, du: &Input, sources: &[Source]) -> Vec<f64> {
    let ss = StateSpace::for_mode(p, Mode::LINEAR);
    let mut x = State::zeros();
    for (i, followed) in followed_inputs(&ss).iter().enumerate() {
        if let Some(j) = followed {
            x[i] = u[*j];
        }
    }
    let (y, dx) = (ss.output(&x, u, du), ss.derivative(&x, u, du));
    sources
        .iter()
        .map(|s| match s {
            Source::Row(i) => y[*i],
            Source::Derivative(i) => dx[*i],
            Source::Other(Other::Road) => u[inp::Y_S],
            // No contact switch and no history yet.
            Source::Other(Other::Contact | Other::History) => 0.0,
        })
        .collect()
}

/// `InitialUnknowns`: the outputs and state derivatives, each depending on
/// the inputs and parameters whose change moves its initial value at some
/// setting of [`settings`] (a generic point: every input and the road
/// slope non-zero).
fn initial_unknowns(
    vars: &[Var],
    unknowns: &[(bool, usize, Source)],
    input_index: &[usize; NU],
) -> Result<Vec<Unknown>> {
    let mut knowns = Vec::new();
    for (i, v) in vars.iter().enumerate() {
        let known = match v.causality.as_str() {
            "input" => match input_index.iter().position(|&k| k == i + 1) {
                Some(j) => Known::Input(j),
                None => return Err(format!("input '{}' is no input of the physics (physics::model::inp)", v.name)),
            },
            "parameter" => match (Param::named(&v.name), Flag::named(&v.name)) {
                (Some(p), _) => Known::Param(p),
                (_, Some(f)) => Known::Flag(f),
                _ => Known::Road,
            },
            _ => continue,
        };
        knowns.push((i + 1, known));
    }
    let mut sorted: Vec<(usize, Source)> = unknowns.iter().map(|(_, i, s)| (*i, *s)).collect();
    sorted.sort_by_key(|u| u.0);
    let sources: Vec<Source> = sorted.iter().map(|u| u.1).collect();
    let mut deps: Vec<Vec<(usize, &'static str)>> = vec![Vec::new(); sorted.len()];
    let u = Input::new(0.004, 120.0, 0.007, -0.05);
    let du = Input::new(0.3, 0.0, 0.0, 0.0);
    for setting in settings(vars)? {
        let p = setting.p;
        let base = initial_values(&p, &u, &du, &sources);
        for &(index, known) in &knowns {
            let moved: Vec<Vec<f64>> = match known {
                Known::Input(j) => {
                    let mut v = u;
                    v[j] *= 1.1;
                    vec![initial_values(&p, &v, &du, &sources)]
                }
                Known::Param(param) => {
                    let mut q = p;
                    q.set(param, p.get(param) * 1.1).map_err(|e| e.to_string())?;
                    vec![initial_values(&q, &u, &du, &sources)]
                }
                Known::Flag(flag) => {
                    let mut q = p;
                    q.set_flag(flag, !p.flag(flag));
                    vec![initial_values(&q, &u, &du, &sources)]
                }
                Known::Road => {
                    let (mut v, mut dv) = (u, du);
                    v[inp::Y_S] += 0.013;
                    dv[inp::Y_S] += 0.013;
                    vec![initial_values(&p, &v, &du, &sources), initial_values(&p, &u, &dv, &sources)]
                }
            };
            for (k, list) in deps.iter_mut().enumerate() {
                if moved.iter().any(|m| m[k] != base[k]) && !list.iter().any(|d| d.0 == index) {
                    list.push((index, ""));
                }
            }
        }
    }
    Ok(sorted
        .into_iter()
        .zip(deps)
        .map(|((index, _), mut deps)| {
            deps.sort_unstable();
            Unknown { index, deps }
        })
        .collect())
}

/// The `<Unknown .../>` element of one unknown.
fn element(u: &Unknown) -> String {
    let deps: Vec<String> = u.deps.iter().map(|d| d.0.to_string()).collect();
    let kinds: Vec<&str> = u.deps.iter().map(|d| d.1).collect();
    if deps.is_empty() || kinds.iter().all(|k| k.is_empty()) {
        format!("<Unknown index=\"{}\" dependencies=\"{}\"/>", u.index, deps.join(" "))
    } else {
        format!(
            "<Unknown index=\"{}\" dependencies=\"{}\" dependenciesKind=\"{}\"/>",
            u.index,
            deps.join(" "),
            kinds.join(" ")
        )
    }
}

/// `text` with the content of its one `<section>` element replaced by `unknowns`.
fn replace_section(text: &str, section: &str, unknowns: &[Unknown]) -> Result<String> {
    let (open, close) = (format!("<{section}>"), format!("</{section}>"));
    let (Some(start), Some(end)) = (text.find(&open), text.find(&close)) else {
        return Err(format!("modelDescription.xml has no <{section}>…</{section}> in its ModelStructure"));
    };
    if text.matches(&open).count() != 1 || end < start {
        return Err(format!("modelDescription.xml must have one <{section}> element"));
    }
    let line_start = |at: usize| text[..at].rfind('\n').map_or(0, |n| n + 1);
    let indent = &text[line_start(start)..start];
    let mut out = String::from(&text[..start + open.len()]);
    out.push('\n');
    for u in unknowns {
        let _ = writeln!(out, "{indent}  {}", element(u));
    }
    out.push_str(&text[line_start(end)..]);
    Ok(out)
}

/// `xml` with its `Outputs`, `Derivatives` and `InitialUnknowns` as the physics gives them.
fn rewrite(xml: &str, structure: &Structure) -> Result<String> {
    let mut text = replace_section(xml, "Outputs", &structure.outputs)?;
    if !structure.derivatives.is_empty() {
        text = replace_section(&text, "Derivatives", &structure.derivatives)?;
    }
    replace_section(&text, "InitialUnknowns", &structure.initial)
}

/// What the XML declares for each unknown of a list: index → (dependencies, kinds) as written.
fn declared(root: &Element, section: &str) -> BTreeMap<usize, (String, String)> {
    let list = root.child("ModelStructure").and_then(|s| s.child(section));
    list.into_iter()
        .flat_map(|l| &l.children)
        .filter_map(|u| {
            let index = u.attr("index")?.parse().ok()?;
            let words = |k: &str| u.attr(k).unwrap_or("").split_whitespace().collect::<Vec<_>>().join(" ");
            Some((index, (words("dependencies"), words("dependenciesKind"))))
        })
        .collect()
}

/// The XML rewritten, and for each unknown whose lists differ a line naming
/// the declared and the derived dependencies.
fn compare(xml: &str) -> Result<(String, Vec<String>)> {
    let root = fmi3_xml::parse(xml)?;
    let structure = derive(&root)?;
    let names: Vec<String> = variables(&root)?.into_iter().map(|v| v.name).collect();
    let named = |deps: &str| -> String {
        let list: Vec<&str> = deps
            .split_whitespace()
            .map(|d| d.parse::<usize>().ok().and_then(|i| names.get(i - 1)).map_or(d, |n| n))
            .collect();
        if list.is_empty() { "none".to_owned() } else { list.join(" ") }
    };
    let mut differences = Vec::new();
    let sections = [
        ("Outputs", "output", &structure.outputs),
        ("Derivatives", "derivative", &structure.derivatives),
        ("InitialUnknowns", "initial unknown", &structure.initial),
    ];
    let in_parens = |k: &str| if k.is_empty() { String::new() } else { format!(" ({k})") };
    for (section, what, list) in sections {
        let mut declared = declared(&root, section);
        for u in list {
            let deps = u.deps.iter().map(|d| d.0.to_string()).collect::<Vec<_>>().join(" ");
            let kinds = u.deps.iter().map(|d| d.1).filter(|k| !k.is_empty()).collect::<Vec<_>>().join(" ");
            let name = &names[u.index - 1];
            match declared.remove(&u.index) {
                Some((d, k)) if d == deps && k == kinds => {}
                Some((d, k)) => differences.push(format!(
                    "{what} {name}: declared {}{}, derived {}{}",
                    named(&d),
                    in_parens(&k),
                    named(&deps),
                    in_parens(&kinds)
                )),
                None => differences.push(format!(
                    "{what} {name}: not declared, derived {}{}",
                    named(&deps),
                    in_parens(&kinds)
                )),
            }
        }
        for index in declared.keys() {
            let name = names.get(index - 1).map_or("?", String::as_str);
            differences.push(format!("{section} lists {name} (index {index}), which the model does not have there"));
        }
    }
    let rewritten = rewrite(xml, &structure)?;
    if differences.is_empty() && rewritten != xml {
        differences.push("the lists are not in the generated layout".to_owned());
    }
    Ok((rewritten, differences))
}

/// Fails with the differences if the XML's lists are not those the physics gives.
pub fn check(xml: &str) -> Result<()> {
    let (_, differences) = compare(xml)?;
    if differences.is_empty() {
        return Ok(());
    }
    Err(format!(
        "ModelStructure of modelDescription.xml differs from the model's structure: {}; run `{COMMAND}`",
        differences.join("; ")
    ))
}

/// `cargo xtask model-structure`: rewrite the lists of `path` in place and
/// print what changed.
pub fn command(path: &std::path::Path) -> Result<()> {
    let xml = String::from_utf8(super::read(path)?).map_err(|_| format!("{} is not UTF-8", path.display()))?;
    let (rewritten, differences) = compare(&xml)?;
    if differences.is_empty() {
        eprintln!("xtask: {}: the ModelStructure is the model's", path.display());
        return Ok(());
    }
    for d in &differences {
        eprintln!("xtask: {d}");
    }
    super::write_file(path, &rewritten)?;
    eprintln!("xtask: rewrote the ModelStructure of {}", path.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = include_str!("../../modelDescription.xml");

    #[test]
    fn the_model_description_declares_the_models_structure() {
        check(XML).unwrap();
    }

    #[test]
    fn a_stale_entry_is_named_and_rewritten() {
        let stale = XML.replace(
            r#"<Unknown index="18" dependencies="9 12" dependenciesKind="constant constant"/>"#,
            r#"<Unknown index="18" dependencies="12" dependenciesKind="constant"/>"#,
        );
        assert_ne!(stale, XML);
        let err = check(&stale).unwrap_err();
        assert!(
            err.contains("output tireDeflection: declared y_R (constant), derived y_S y_R (constant constant)"),
            "{err}"
        );
        assert!(err.ends_with(&format!("run `{COMMAND}`")), "{err}");
        let (rewritten, _) = compare(&stale).unwrap();
        assert!(rewritten == XML, "the rewritten XML is not the checked-in one");
    }

    #[test]
    fn a_stale_initial_unknown_is_named() {
        let stale = XML.replace(
            r#"<Unknown index="15" dependencies="1 8 10 42"/>"#,
            r#"<Unknown index="15" dependencies="1 10 42"/>"#,
        );
        assert_ne!(stale, XML);
        let err = check(&stale).unwrap_err();
        assert!(
            err.contains("initial unknown a_A: declared m_A F_A bodyExternal, derived m_A bodyFixed F_A bodyExternal"),
            "{err}"
        );
        let (rewritten, _) = compare(&stale).unwrap();
        assert!(rewritten == XML, "the rewritten XML is not the checked-in one");
    }

    #[test]
    fn kinds_follow_the_fmi_definitions() {
        // (setting, tunable set, value)
        assert_eq!(kind(&[(0, 0, 0.0), (1, 1, 0.0)]), None);
        assert_eq!(kind(&[(0, 0, 1.0), (1, 1, 1.0)]), Some("constant"));
        assert_eq!(kind(&[(0, 0, 1.0), (0, 1, 1.0), (1, 0, 0.0)]), Some("fixed"));
        assert_eq!(kind(&[(0, 0, 1.0), (0, 0, 1.0), (0, 1, 2.0)]), Some("tunable"));
        assert_eq!(kind(&[(0, 0, 1.0), (0, 0, 3.0)]), Some("discrete"));
    }

    #[test]
    fn an_external_body_follows_its_inputs() {
        let p = Parameters { body_external: true, ..Parameters::default() };
        let followed = followed_inputs(&StateSpace::new(&p));
        assert_eq!(followed, [Some(inp::Y_B), Some(inp::V_B), None, None]);
        assert_eq!(followed_inputs(&StateSpace::new(&Parameters::default())), [None; NX]);
    }

    #[test]
    fn an_output_the_generator_cannot_place_is_refused() {
        let xml = XML.replace(r#"name="a_w""#, r#"name="a_x""#);
        let err = check(&xml).unwrap_err();
        assert!(err.contains("output 'a_x' is neither a row of the state-space model"), "{err}");
    }
}
