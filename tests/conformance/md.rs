//! What an FMU's modelDescription.xml declares, as the conformance tests
//! need it: the interfaces and their capability flags, the variables
//! (value reference, type, causality, variability, initial, start, min,
//! max), the continuous states and event indicators, the log categories.
//! Parsed here with roxmltree, independently of the FMU's own build-time
//! table (fmu-build).

use crate::spec::{Ty, Var};
use std::collections::HashMap;

/// The capability flags of one interface element (ModelExchange or CoSimulation).
#[derive(Clone, Debug, Default)]
pub struct Interface {
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
    /// CS only.
    pub can_interpolate_inputs: bool,
    /// CS only.
    pub max_output_derivative_order: u32,
}

/// One modelDescription.xml.
#[derive(Clone, Debug)]
pub struct ModelDescription {
    pub model_name: String,
    pub guid: String,
    pub me: Option<Interface>,
    pub cs: Option<Interface>,
    pub vars: Vec<Var>,
    /// Value references of the continuous states, in the order of
    /// ModelStructure/Derivatives (the order of fmi2GetContinuousStates).
    pub states: Vec<u32>,
    /// Value references of the state derivatives, same order.
    pub derivatives: Vec<u32>,
    /// ModelStructure/Outputs, as value references.
    pub outputs: Vec<u32>,
    pub number_of_event_indicators: usize,
    pub log_categories: Vec<String>,
}

fn flag(node: roxmltree::Node, name: &str) -> bool {
    node.attribute(name) == Some("true")
}

fn number(text: &str, what: &str) -> f64 {
    match text {
        "true" => 1.0,
        "false" => 0.0,
        t => t.parse().unwrap_or_else(|_| panic!("{what}: not a number: {t:?}")),
    }
}

impl ModelDescription {
    /// Parse the XML text; panics with the reason on anything the tests cannot use.
    pub fn parse(text: &str) -> Self {
        let doc = roxmltree::Document::parse(text).unwrap_or_else(|e| panic!("modelDescription.xml: {e}"));
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "fmiModelDescription");
        let child = |name: &str| root.children().find(|n| n.tag_name().name() == name);
        let interface = |name: &str| {
            child(name).map(|n| Interface {
                can_get_and_set_fmu_state: flag(n, "canGetAndSetFMUstate"),
                can_serialize_fmu_state: flag(n, "canSerializeFMUstate"),
                provides_directional_derivative: flag(n, "providesDirectionalDerivative"),
                can_interpolate_inputs: flag(n, "canInterpolateInputs"),
                max_output_derivative_order: n.attribute("maxOutputDerivativeOrder").map_or(0, |v| v.parse().unwrap()),
            })
        };
        let mut vars = Vec::new();
        if let Some(mv) = child("ModelVariables") {
            for sv in mv.children().filter(|n| n.tag_name().name() == "ScalarVariable") {
                let name = sv.attribute("name").expect("name").to_string();
                let el = sv.children().find(|n| n.is_element()).unwrap_or_else(|| panic!("{name}: no type element"));
                let ty = match el.tag_name().name() {
                    "Real" => Ty::Real,
                    "Integer" | "Enumeration" => Ty::Integer,
                    "Boolean" => Ty::Boolean,
                    "String" => Ty::String,
                    other => panic!("{name}: type {other}"),
                };
                let causality = sv.attribute("causality").unwrap_or("local").to_string();
                let variability = sv.attribute("variability").unwrap_or("continuous").to_string();
                // Section 2.2.7: the default of `initial`.
                let initial = sv.attribute("initial").map(str::to_string).unwrap_or_else(|| {
                    match (causality.as_str(), variability.as_str()) {
                        ("input" | "independent", _) => String::new(),
                        ("parameter", _) | (_, "constant") => "exact".into(),
                        _ => "calculated".into(),
                    }
                });
                let num = |a: &str| el.attribute(a).map(|v| number(v, &name));
                vars.push(Var {
                    vr: sv.attribute("valueReference").expect("valueReference").parse().expect("vr"),
                    ty,
                    causality,
                    variability,
                    initial,
                    start: num("start"),
                    min: num("min"),
                    max: num("max"),
                    derivative: el.attribute("derivative").map(|d| d.parse().expect("derivative")),
                    index: vars.len() + 1,
                    name,
                });
            }
        }
        let structure = child("ModelStructure");
        let unknowns = |list: &str| -> Vec<u32> {
            structure
                .and_then(|s| s.children().find(|n| n.tag_name().name() == list))
                .map(|l| {
                    l.children()
                        .filter(|n| n.tag_name().name() == "Unknown")
                        .map(|u| {
                            let i: usize = u.attribute("index").expect("index").parse().expect("index");
                            vars[i - 1].vr
                        })
                        .collect()
                })
                .unwrap_or_default()
        };
        let derivatives = unknowns("Derivatives");
        let by_vr: HashMap<u32, &Var> = vars.iter().map(|v| (v.vr, v)).collect();
        let states = derivatives
            .iter()
            .map(|d| {
                let i = by_vr[d].derivative.expect("a Derivatives unknown declares derivative=");
                vars[i - 1].vr
            })
            .collect();
        let log_categories = child("LogCategories")
            .map(|c| c.children().filter_map(|n| n.attribute("name")).map(str::to_string).collect())
            .unwrap_or_default();
        Self {
            model_name: root.attribute("modelName").expect("modelName").to_string(),
            guid: root.attribute("guid").expect("guid").to_string(),
            me: interface("ModelExchange"),
            cs: interface("CoSimulation"),
            outputs: unknowns("Outputs"),
            states,
            derivatives,
            number_of_event_indicators: root.attribute("numberOfEventIndicators").map_or(0, |n| n.parse().unwrap()),
            log_categories,
            vars,
        }
    }

    /// The variable with value reference `vr` (the first one, for aliases).
    pub fn var(&self, vr: u32) -> Option<&Var> {
        self.vars.iter().find(|v| v.vr == vr)
    }

    /// The variable named `name`.
    pub fn named(&self, name: &str) -> Option<&Var> {
        self.vars.iter().find(|v| v.name == name)
    }

    /// The variables that `keep` selects.
    pub fn select(&self, keep: impl Fn(&Var) -> bool) -> Vec<&Var> {
        self.vars.iter().filter(|v| keep(v)).collect()
    }

    /// Continuous Real inputs.
    pub fn real_inputs(&self) -> Vec<&Var> {
        self.select(|v| v.ty == Ty::Real && v.causality == "input" && v.variability == "continuous")
    }

    /// Real outputs.
    pub fn real_outputs(&self) -> Vec<&Var> {
        self.select(|v| v.ty == Ty::Real && v.causality == "output")
    }

    /// Whether the interface exists: `me` Model Exchange, else Co-Simulation.
    pub fn interface(&self, me: bool) -> Option<&Interface> {
        if me { self.me.as_ref() } else { self.cs.as_ref() }
    }

    /// A value that every rule of the XML accepts for `v`: its start value
    /// moved by `k` small steps, clamped into [min, max].
    pub fn valid_value(&self, v: &Var, k: f64) -> f64 {
        let start = v.start.unwrap_or(0.0);
        let step = if start == 0.0 { 0.01 } else { 0.05 * start.abs() };
        let x = start + k * step;
        x.clamp(v.min.unwrap_or(f64::MIN), v.max.unwrap_or(f64::MAX))
    }
}
