//! `cargo xtask analyze`: the linear analysis of the quarter car, from the
//! physics core itself (`StateSpace::new`, `LinearSystem::road_to_position`,
//! `physics::analysis`), as text or as JSON.
//!
//! ```text
//! cargo xtask analyze [--seed] [--set NAME=VALUE ...] [--omega W ...] [--json]
//! ```
//!
//! Parameters start from the modelDescription.xml start values
//! (`Parameters::default()`), or from the seed report's configuration with
//! `--seed`; `--set` changes any parameter (checked with the parameter rules).
//! With `--seed` and no `--set` the text names each of the seed report's
//! statements next to the computed result, and where the report is wrong.

use quartercar_physics::analysis::{self, LinearSystem, STEP_GRID, StepScan};
use quartercar_physics::{NU, NX, NY, Param, Parameters, StateSpace};
use serde_json::{Value, json};
use std::f64::consts::PI;
use std::fmt::Write as _;

/// The usage lines for `cargo xtask help`.
pub const USAGE: &str = "\
  analyze [--seed] [--set NAME=VALUE ...] [--omega W ...] [--json]
         linear analysis (matrices, modes, stability, ranks, DC gain, step
         metrics, frequency response) of the XML defaults or, with --seed, of
         the seed report's configuration, naming the report's errors";

/// Frequencies of the frequency response unless `--omega` is given \[rad/s\]
/// (the seed's section 4.2).
const DEFAULT_OMEGAS: [f64; 3] = [1.0, 50.0, 100.0];

/// The settling band: 2 % of the final value.
const BAND: f64 = 0.02;

const STATES: [&str; NX] = ["y_A", "v_A", "y_R", "v_R"];
const INPUTS: [&str; NU] = quartercar_physics::model::inp::NAMES;
const OUTPUTS: [&str; NY] = quartercar_physics::model::out::NAMES;

/// `cargo xtask analyze ARGS`: print the report.
pub fn run(args: &[&str]) -> Result<(), String> {
    print!("{}", report(args)?);
    Ok(())
}

/// The report for these arguments (text, or JSON with `--json`).
pub fn report(args: &[&str]) -> Result<String, String> {
    let options = Options::parse(args)?;
    let analysis = Analysis::new(&options)?;
    Ok(if options.json {
        let mut text = serde_json::to_string_pretty(&analysis.to_json()).map_err(|e| e.to_string())?;
        text.push('\n');
        text
    } else {
        analysis.to_text()
    })
}

/// The parsed command line.
#[derive(Debug, Default)]
struct Options {
    seed: bool,
    sets: Vec<(String, String)>,
    omegas: Vec<f64>,
    json: bool,
}

impl Options {
    fn parse(args: &[&str]) -> Result<Self, String> {
        let mut o = Self::default();
        let mut omega_given = false;
        let mut i = 0;
        // The values following a flag, up to the next `--flag`.
        let values = |i: &mut usize| {
            let start = *i;
            while *i < args.len() && !args[*i].starts_with("--") {
                *i += 1;
            }
            &args[start..*i]
        };
        while i < args.len() {
            let flag = args[i];
            i += 1;
            match flag {
                "--seed" => o.seed = true,
                "--json" => o.json = true,
                "--set" => {
                    let v = values(&mut i);
                    if v.is_empty() {
                        return Err("--set needs NAME=VALUE, e.g. --set m_A=400".into());
                    }
                    for s in v {
                        let (name, value) =
                            s.split_once('=').ok_or_else(|| format!("--set {s}: expected NAME=VALUE"))?;
                        o.sets.push((name.trim().to_owned(), value.trim().to_owned()));
                    }
                }
                "--omega" => {
                    let v = values(&mut i);
                    if v.is_empty() {
                        return Err("--omega needs at least one frequency in rad/s, e.g. --omega 5 10".into());
                    }
                    omega_given = true;
                    for s in v {
                        let w: f64 = s.parse().map_err(|_| format!("--omega {s}: not a number"))?;
                        if !(w.is_finite() && w >= 0.0) {
                            return Err(format!("--omega {s}: must be finite and >= 0 (rad/s)"));
                        }
                        o.omegas.push(w);
                    }
                }
                other => return Err(format!("analyze: unknown argument `{other}`\n\nusage:\n{USAGE}")),
            }
        }
        if !omega_given {
            o.omegas = DEFAULT_OMEGAS.to_vec();
        }
        Ok(o)
    }

    /// The parameters: the base set, then each `--set` in order, checked.
    fn parameters(&self) -> Result<Parameters, String> {
        let mut p = if self.seed { Parameters::seed() } else { Parameters::default() };
        for (name, value) in &self.sets {
            let context = |e: String| format!("--set {name}={value}: {e}");
            if let Some(param) = Param::ALL.iter().copied().find(|q| q.name() == name) {
                let v: f64 = value.parse().map_err(|_| context(format!("`{value}` is not a number")))?;
                p.set(param, v).map_err(|e| context(e.to_string()))?;
            } else if let Some(flag) = bool_param(&mut p, name) {
                *flag = match value.as_str() {
                    "true" | "1" => true,
                    "false" | "0" => false,
                    _ => return Err(context(format!("`{value}` is not a Boolean (true/false)"))),
                };
            } else {
                let known: Vec<&str> = Param::ALL.iter().map(|q| q.name()).chain(BOOL_PARAMS.iter().copied()).collect();
                return Err(context(format!("unknown parameter `{name}`; known: {}", known.join(", "))));
            }
        }
        p.validate().map_err(|e| e.to_string())?;
        Ok(p)
    }
}

/// The Boolean parameters, by their modelDescription.xml names.
const BOOL_PARAMS: [&str; 2] = ["bodyFixed", "tireLiftOff"];

fn bool_param<'a>(p: &'a mut Parameters, name: &str) -> Option<&'a mut bool> {
    match name {
        "bodyFixed" => Some(&mut p.body_fixed),
        "tireLiftOff" => Some(&mut p.tire_lift_off),
        _ => None,
    }
}

fn bool_params(p: &Parameters) -> Vec<(&'static str, bool)> {
    let mut q = *p;
    BOOL_PARAMS.iter().map(|&n| (n, bool_param(&mut q, n).is_some_and(|b| *b))).collect()
}

/// Units of the real parameters (by name; unknown ones get none).
fn unit(name: &str) -> &'static str {
    match name {
        "m_A" | "m_R" => "kg",
        "c_A" | "c_R" | "c_stop" => "N/m",
        "d_A" | "d_R" => "N.s/m",
        "g" => "m/s2",
        "travelLimit" => "m",
        _ => "",
    }
}

/// A dense row-major matrix, converted from the physics core's matrices.
type Mat = Vec<Vec<f64>>;

fn mat<M: std::ops::Index<(usize, usize), Output = f64>>(m: &M, rows: usize, cols: usize) -> Mat {
    (0..rows).map(|i| (0..cols).map(|j| m[(i, j)]).collect()).collect()
}

fn is_zero(m: &Mat) -> bool {
    m.iter().flatten().all(|&v| v == 0.0)
}

/// One statement of the seed report next to the computed result.
struct SeedNote {
    /// Section / equation of the report.
    place: &'static str,
    /// What the report says.
    seed: String,
    /// The computed or corrected result.
    correct: String,
    /// Whether the report's statement holds.
    agrees: bool,
}

/// Where a note is printed.
#[derive(Clone, Copy, PartialEq)]
enum Topic {
    Model,
    Matrices,
    Eigenvalues,
    Stability,
    Observability,
    Controllability,
    Frequency,
}

/// Everything the report shows, computed once.
struct Analysis {
    params: Parameters,
    configuration: &'static str,
    changes: Vec<(String, String)>,
    /// A, B, C, D, E, F of the full model.
    full: [Mat; 6],
    full_eigenvalues: Vec<(f64, f64)>,
    /// A, B, C, D of the analysed road→position system.
    sys: [Mat; 4],
    sys_states: Vec<&'static str>,
    sys_output: &'static str,
    /// E (n×1) and F of the analysed system: the tyre damper's ẏ_S terms.
    rate: (Mat, f64),
    eigenvalues: Vec<(f64, f64)>,
    modes: Vec<analysis::Mode>,
    /// Characteristic polynomial, monic, highest power first.
    char_poly: Vec<f64>,
    hurwitz_minors: Vec<f64>,
    controllability: RankedMatrix,
    observability: RankedMatrix,
    dc_gain: Option<f64>,
    step: Result<StepScan, String>,
    step_closed_form: Option<analysis::StepMetrics>,
    /// (ω, G(jω)); None where jω is an eigenvalue.
    frequency: Vec<(f64, Option<Response>)>,
    seed_notes: Vec<(Topic, SeedNote)>,
}

/// G(jω) at one frequency.
#[derive(Clone, Copy)]
struct Response {
    magnitude: f64,
    /// Continuous phase \[deg\].
    phase_deg: f64,
    re: f64,
    im: f64,
}

/// A controllability or observability matrix with its numerical rank.
struct RankedMatrix {
    m: Mat,
    rank: usize,
    singular_values: Vec<f64>,
}

/// Converts a matrix of the physics core (rows × columns known from it).
macro_rules! dmat {
    ($m:expr) => {{
        let m = &$m;
        mat(m, m.nrows(), m.ncols())
    }};
}

/// A controllability or observability matrix with its rank.
macro_rules! ranked {
    ($m:expr) => {{
        let m = $m;
        RankedMatrix { m: dmat!(m), rank: analysis::rank(&m), singular_values: analysis::singular_values(&m) }
    }};
}

impl Analysis {
    fn new(o: &Options) -> Result<Self, String> {
        let p = o.parameters()?;
        let ss = StateSpace::new(&p);
        let full = [
            mat(&ss.a, NX, NX),
            mat(&ss.b, NX, NU),
            mat(&ss.c, NY, NX),
            mat(&ss.d, NY, NU),
            mat(&ss.e, NX, NU),
            mat(&ss.f, NY, NU),
        ];
        let full_eigenvalues = LinearSystem::full(&p).eigenvalues().iter().map(|l| (l.re, l.im)).collect();
        let sys = LinearSystem::road_to_position(&p);
        let (states, output) = analysis::road_to_position_selection(&p);
        let (e, f) = analysis::road_to_position_rate(&p);
        let eig = sys.eigenvalues();
        let char_poly: Vec<f64> = if p.body_fixed {
            vec![p.m_R, p.d_A + p.d_R, p.c_A + p.c_R]
        } else {
            analysis::characteristic_polynomial_2dof(&p).to_vec()
        };
        let char_poly: Vec<f64> = char_poly.iter().map(|c| c / char_poly[0]).collect();
        let step_closed_form = (p.body_fixed && p.d_R == 0.0)
            .then(|| analysis::step_metrics_1dof(p.m_R, p.d_A, p.c_A + p.c_R, p.c_R, BAND))
            .flatten();
        let frequency = o
            .omegas
            .iter()
            .map(|&w| {
                let g = sys.frequency_response_with_rate(&e, f, w);
                (
                    w,
                    g.map(|g| Response {
                        magnitude: g.norm(),
                        phase_deg: sys.continuous_phase(g, w).to_degrees(),
                        re: g.re,
                        im: g.im,
                    }),
                )
            })
            .collect();
        let mut a = Self {
            params: p,
            configuration: if o.seed { "seed" } else { "default" },
            changes: o.sets.clone(),
            full,
            full_eigenvalues,
            sys: [dmat!(sys.a), dmat!(sys.b), dmat!(sys.c), dmat!(sys.d)],
            sys_states: states.iter().map(|&i| STATES[i]).collect(),
            sys_output: OUTPUTS[output],
            rate: (dmat!(e), f),
            eigenvalues: eig.iter().map(|l| (l.re, l.im)).collect(),
            modes: sys.modes(),
            hurwitz_minors: analysis::hurwitz_minors(&char_poly),
            char_poly,
            controllability: ranked!(sys.controllability()),
            observability: ranked!(sys.observability()),
            dc_gain: sys.dc_gain().map(|g| g[(0, 0)]),
            step: analysis::road_step_metrics(&p, BAND, STEP_GRID).map_err(|e| e.to_string()),
            step_closed_form,
            frequency,
            seed_notes: Vec::new(),
        };
        if o.seed && o.sets.is_empty() {
            a.seed_notes = a.seed_comparison();
        }
        Ok(a)
    }

    fn order(&self) -> usize {
        self.sys[0].len()
    }

    /// Every Re λ < 0, by more than rounding (1e-12·max|λ|).
    fn stable(&self) -> bool {
        let max_abs = self.eigenvalues.iter().map(|&(re, im)| re.hypot(im)).fold(0.0, f64::max);
        self.max_real_part() < -1e-12 * max_abs
    }

    fn max_real_part(&self) -> f64 {
        self.eigenvalues.iter().map(|&(re, _)| re).fold(f64::NEG_INFINITY, f64::max)
    }

    /// The seed's wheel in its own symbols: (m, d, c) = (m_R, d_A + d_R, c_A + c_R).
    fn wheel(&self) -> (f64, f64, f64) {
        let p = &self.params;
        (p.m_R, p.d_A + p.d_R, p.c_A + p.c_R)
    }

    /// The seed report's statements, each next to the computed result.
    fn seed_comparison(&self) -> Vec<(Topic, SeedNote)> {
        let p = &self.params;
        let (m, d, c) = self.wheel();
        let c_r = p.c_R;
        let [a, b, cm, dm] = &self.sys;
        let near = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1.0);
        let a_ok = near(a[0][0], 0.0) && near(a[0][1], 1.0) && near(a[1][0], -c / m) && near(a[1][1], -d / m);
        let b_ok = near(b[0][0], 0.0) && near(b[1][0], c_r / m);
        let (re, im) = self.eigenvalues[0];
        let eig_ok = near(re, -9.375) && (im.abs() - 20.30).abs() < 0.005;
        let q = &self.controllability.m;
        let o = &self.observability.m;
        let o_ok = o == &vec![vec![1.0, 0.0], vec![0.0, 1.0]] && self.observability.rank == 2;
        let det_q = q[0][0] * q[1][1] - q[0][1] * q[1][0];
        let disc = (d / m).powi(2) - 4.0 * c / m;
        let zeta = self.modes.first().map_or(f64::NAN, |md| md.zeta);
        let wn = (c / m).sqrt();
        let g_at = |w: f64| self.frequency.iter().find(|f| f.0 == w).and_then(|f| f.1).map(|g| g.magnitude);
        let g100 = g_at(100.0).map_or(String::new(), |g| format!(" vs {} exact", num(g)));
        let g1 = g_at(1.0).map_or(String::new(), |g| format!(" (|G(1)| = {})", num(g)));
        let note = |topic, place, seed: &str, correct: String, agrees| {
            (topic, SeedNote { place, seed: seed.to_owned(), correct, agrees })
        };
        vec![
            note(
                Topic::Model,
                "sec. 3.3, eq. 2, 18",
                "a \"2-DOF vehicle model\" with body and wheel; m = 80 kg, d = 1500 N.s/m, c = 40000 N/m, \
                 c_R = 36000 N/m",
                format!(
                    "eq. 2 is one mass, the wheel, with the body held fixed (bodyFixed = true): m = m_R = {}, \
                     d = d_A = {}, and c = c_A + c_R = {} because both springs act on the wheel in parallel, \
                     so c_A = c - c_R = {} N/m",
                    num(m),
                    num(d),
                    num(c),
                    num(p.c_A)
                ),
                false,
            ),
            note(
                Topic::Model,
                "eq. 14 (and 15)",
                "d̃·x̃₂ enters with a plus sign: (+d̃·x̃₂ - c̃·x̃₁ + c̃_R·ỹ_s)",
                "-d̃·x̃₂ (sign typo; eq. 13 and 17 have the minus)".to_owned(),
                false,
            ),
            note(
                Topic::Model,
                "eq. 16",
                "dx̃₂/dt̃ = 1/80 (-m̃·x̃₂ - c̃·x̃₁ + c̃_R·ỹ_s)",
                "dx̃₂/dt̃ = 1/m̃ (-d̃·x̃₂ - c̃·x̃₁ + c̃_R·ỹ_s): 80 stands where 1/m̃ belongs and m̃ where d̃ \
                 belongs"
                    .to_owned(),
                false,
            ),
            note(
                Topic::Matrices,
                "eq. 9, sec. 4.3",
                "A = [0 1; -c/m -d/m]",
                format!(
                    "A = [0 1; -c/m -d/m] = [{} {}; {} {}]",
                    num(a[0][0]),
                    num(a[0][1]),
                    num(a[1][0]),
                    num(a[1][1])
                ),
                a_ok,
            ),
            note(
                Topic::Matrices,
                "eq. 9, sec. 4.3",
                "B = [0; c_R/m]",
                format!("B = [0; c_R/m] = [{}; {}]", num(b[0][0]), num(b[1][0])),
                b_ok,
            ),
            note(
                Topic::Matrices,
                "sec. 4.3, eq. 23",
                "C = [1; 0] (a column), D = [0], and Ẏ = CX + DU",
                format!(
                    "C = [{} {}] is a row (y = x1, as eq. 10 has it), D = [{}], and y = Cx + Du: the output \
                     carries no dot",
                    num(cm[0][0]),
                    num(cm[0][1]),
                    num(dm[0][0])
                ),
                false,
            ),
            note(
                Topic::Eigenvalues,
                "sec. 4.3.1",
                "λ₁,₂ = -9.375 ± 20.30i, in the left half-plane, so stable",
                format!("λ₁,₂ = {} ± {}i (Re < 0: stable)", num(re), num(im.abs())),
                eig_ok,
            ),
            note(
                Topic::Stability,
                "sec. 4.3.1, eq. 24/25",
                "stable if (d/m)² - 4c/m < 0 (eq. 24) or (d/m)² - 4c/m < d/m (eq. 25), \"always satisfied\" \
                 as c ≫ d (cited as eq. 23)",
                format!(
                    "eq. 24 only says the eigenvalues are complex (here (d/m)² - 4c/m = {}: an oscillating mode, \
                     ζ = {}); eq. 25 is no stability test. Stability of λ² + (d/m)λ + c/m needs \
                     (Hurwitz) d/m > 0 and c/m > 0, here {} and {}: stable. An over-damped wheel (d = 1e5) \
                     violates eq. 24 and is stable",
                    num(disc),
                    num(zeta),
                    num(d / m),
                    num(c / m)
                ),
                false,
            ),
            note(
                Topic::Observability,
                "sec. 4.3.2",
                "O = [C; CA] = [1 0; 0 1], full rank 2: observable",
                format!(
                    "O = [C; CA] = [{} {}; {} {}], rank {}: observable (the test is rank O = n; \"O ≠ 0\" is \
                     not it)",
                    num(o[0][0]),
                    num(o[0][1]),
                    num(o[1][0]),
                    num(o[1][1]),
                    self.observability.rank
                ),
                o_ok,
            ),
            note(
                Topic::Controllability,
                "sec. 4.3.3",
                "AB = [c_R/m; d·c_R/m²]",
                format!("AB = [c_R/m; -d·c_R/m²] = [{}; {}] (sign error)", num(q[0][1]), num(q[1][1])),
                false,
            ),
            note(
                Topic::Controllability,
                "sec. 4.3.3",
                "controllable if \"the determinant of C_o\" ≠ 0, written C_o = |B AB|",
                format!(
                    "C_o = [B AB] is a matrix (|·| would be its determinant): det C_o = -c_R²/m² = {}, \
                     rank {} = n: controllable (the conclusion holds)",
                    num(det_q),
                    self.controllability.rank
                ),
                false,
            ),
            note(
                Topic::Frequency,
                "sec. 4.2",
                "at 1 rad/s the wheel follows the road \"with minor damping\"; at 50 and 100 rad/s the small \
                 response is the damping effect, \"increased damping\" at 100 rad/s",
                format!(
                    "at 1 rad/s the wheel follows at the DC gain c_R/c = {}{}: the static split between tyre \
                     and suspension spring, not damping. Above ωn = {} rad/s the attenuation is the mass's \
                     inertia, |G| → c_R/(m·ω²) = {} at 100 rad/s{}; d is the same at every frequency and only \
                     bounds the resonance (not listed in the errata table of docs/model.md)",
                    num(c_r / c),
                    g1,
                    num(wn),
                    num(c_r / (m * 1e4)),
                    g100
                ),
                false,
            ),
        ]
    }
}

/// A number with 7 significant digits, trailing zeros trimmed.
fn num(x: f64) -> String {
    if x == 0.0 {
        return "0".to_owned();
    }
    if !x.is_finite() {
        return x.to_string();
    }
    let trim = |s: String| {
        if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_owned() } else { s }
    };
    let e = x.abs().log10().floor() as i32;
    if (-4..9).contains(&e) {
        let decimals = (6 - e).max(0) as usize;
        trim(format!("{x:.decimals$}"))
    } else {
        let s = format!("{x:.6e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        format!("{}e{exponent}", trim(mantissa.to_owned()))
    }
}

/// "", "A", "A²", … for k = 0, 1, 2, …: the k-th power of a matrix name.
fn power(name: &str, k: usize) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    match k {
        0 => String::new(),
        1 => name.to_owned(),
        _ => format!("{name}{}", k.to_string().chars().map(|c| SUP[c as usize - '0' as usize]).collect::<String>()),
    }
}

/// λ as "re ± im·i" for a conjugate pair, "re" when real.
fn complex(re: f64, im: f64) -> String {
    if im == 0.0 {
        num(re)
    } else if im > 0.0 {
        format!("{} + {}i", num(re), num(im))
    } else {
        format!("{} - {}i", num(re), num(-im))
    }
}

/// A labelled matrix, columns right-aligned.
fn matrix_text(out: &mut String, name: &str, m: &Mat, rows: &[String], cols: &[&str]) {
    let cells: Vec<Vec<String>> = m.iter().map(|r| r.iter().map(|&v| num(v)).collect()).collect();
    let label = rows.iter().map(String::len).chain([name.len()]).max().unwrap_or(0);
    let widths: Vec<usize> = (0..cols.len())
        .map(|j| cells.iter().map(|r| r[j].chars().count()).chain([cols[j].len()]).max().unwrap_or(0) + 2)
        .collect();
    let _ = write!(out, "  {name:<label$}");
    for (c, w) in cols.iter().zip(&widths) {
        let _ = write!(out, "{c:>w$}");
    }
    out.push('\n');
    for (r, cells) in rows.iter().zip(&cells) {
        let _ = write!(out, "  {r:<label$}");
        for (c, w) in cells.iter().zip(&widths) {
            let _ = write!(out, "{c:>w$}");
        }
        out.push('\n');
    }
}

fn der(names: &[&str]) -> Vec<String> {
    names.iter().map(|n| format!("der({n})")).collect()
}

fn strings(names: &[&str]) -> Vec<String> {
    names.iter().map(|n| n.to_string()).collect()
}

fn json_eigen(list: &[(f64, f64)]) -> Value {
    list.iter().map(|&(re, im)| json!({ "re": re, "im": im })).collect()
}

impl Analysis {
    fn notes_text(&self, out: &mut String, topic: Topic) {
        for (_, n) in self.seed_notes.iter().filter(|(t, _)| *t == topic) {
            let verdict = if n.agrees { "agrees" } else { "WRONG" };
            let _ = writeln!(out, "  seed report, {}: {}", n.place, n.seed);
            let _ = writeln!(out, "    -> {verdict}: {}", n.correct);
        }
    }

    fn to_text(&self) -> String {
        let p = &self.params;
        let n = self.order();
        let mut out = String::new();
        let o = &mut out;
        let _ = writeln!(o, "QuarterCar linear analysis");
        let base = if self.configuration == "seed" {
            "the seed report's configuration (Parameters::seed())"
        } else {
            "the modelDescription.xml start values (Parameters::default())"
        };
        let _ = writeln!(o, "Parameters: {base}");
        if !self.changes.is_empty() {
            let changes: Vec<String> = self.changes.iter().map(|(k, v)| format!("{k}={v}")).collect();
            let _ = writeln!(o, "  changed by --set: {}", changes.join(", "));
        }
        let mut items: Vec<String> = Param::ALL
            .iter()
            .map(|&q| format!("{} = {} {}", q.name(), num(p.get(q)), unit(q.name())).trim_end().to_owned())
            .collect();
        items.extend(bool_params(p).iter().map(|(name, v)| format!("{name} = {v}")));
        for chunk in items.chunks(5) {
            let _ = writeln!(o, "  {}", chunk.join(", "));
        }
        if p.is_nonlinear() {
            let _ = writeln!(
                o,
                "  contact nonlinearities are on (tireLiftOff / travelLimit > 0): this is the analysis of the \
                 linear regime, tyre on the road and bump stops free, around equilibrium"
            );
        }

        let _ = writeln!(o, "\n1. Full model, from physics::StateSpace::new (= the FMU's directional derivatives)");
        let _ = writeln!(o, "  dx/dt = A x + B u (+ E du/dt),  y = C x + D u (+ F du/dt)");
        let _ = writeln!(o, "  x = [{}], u = [{}], y = [{}]", STATES.join(", "), INPUTS.join(", "), OUTPUTS.join(", "));
        let [a, b, c, d, e, f] = &self.full;
        matrix_text(o, "A", a, &der(&STATES), &STATES);
        matrix_text(o, "B", b, &der(&STATES), &INPUTS);
        matrix_text(o, "C", c, &strings(&OUTPUTS), &STATES);
        matrix_text(o, "D", d, &strings(&OUTPUTS), &INPUTS);
        if is_zero(e) && is_zero(f) {
            let _ = writeln!(o, "  E = 0, F = 0 (they carry the tyre damper's d_R·dy_S/dt; d_R = 0)");
        } else {
            matrix_text(o, "E", e, &der(&STATES), &INPUTS);
            matrix_text(o, "F", f, &strings(&OUTPUTS), &INPUTS);
        }
        let ev: Vec<String> = self.full_eigenvalues.iter().map(|&(re, im)| complex(re, im)).collect();
        let _ = writeln!(o, "  eigenvalues of A: {}", ev.join(", "));
        if p.body_fixed {
            let _ = writeln!(
                o,
                "  (bodyFixed: the body rows of A are zero, which adds the double eigenvalue 0 of the held body)"
            );
        }

        let _ = writeln!(o, "\n2. Analysed system: road y_S -> {} ({} states)", self.sys_output, n);
        if p.body_fixed {
            let (m, dd, cc) = self.wheel();
            let _ = writeln!(
                o,
                "  the wheel with the body held fixed, the seed's eq. 2/9/10: m·y'' + d·y' + c·y = c_R·y_S with \
                 m = m_R = {}, d = d_A + d_R = {}, c = c_A + c_R = {}; x = [x1, x2] = [y_R, v_R]",
                num(m),
                num(dd),
                num(cc)
            );
            let _ = writeln!(o, "  A = [0 1; -c/m -d/m], B = [0; c_R/m], C = [1 0] (a row), D = [0]");
        } else {
            let _ = writeln!(o, "  the free two-mass car, input y_S, output the body position y_A");
        }
        let [sa, sb, sc, sd] = &self.sys;
        let st = &self.sys_states;
        matrix_text(o, "A", sa, &der(st), st);
        matrix_text(o, "B", sb, &der(st), &["y_S"]);
        matrix_text(o, "C", sc, &[self.sys_output.to_owned()], st);
        matrix_text(o, "D", sd, &[self.sys_output.to_owned()], &["y_S"]);
        if !is_zero(&self.rate.0) || self.rate.1 != 0.0 {
            matrix_text(o, "E", &self.rate.0, &der(st), &["y_S"]);
            let _ = writeln!(
                o,
                "  (d_R > 0: dx/dt = A x + B y_S + E dy_S/dt, so G(s) = C (sI - A)^-1 (B + sE) + D{}; \
                 the step response starts with x(0+) = E)",
                if self.rate.1 != 0.0 { " + sF" } else { "" }
            );
        }
        self.notes_text(o, Topic::Model);
        self.notes_text(o, Topic::Matrices);

        let _ = writeln!(o, "\n3. Eigenvalues and modes");
        let ev: Vec<String> = self.eigenvalues.iter().map(|&(re, im)| complex(re, im)).collect();
        let _ = writeln!(o, "  eigenvalues: {}", ev.join(", "));
        let _ = writeln!(o, "  {:<26}{:>14}{:>12}{:>12}{:>14}", "mode λ", "ωn [rad/s]", "fn [Hz]", "ζ", "ωd [rad/s]");
        for m in &self.modes {
            let l = m.lambda;
            let name = if l.im > 0.0 { format!("{} ± {}i", num(l.re), num(l.im)) } else { num(l.re) };
            let _ = writeln!(
                o,
                "  {:<26}{:>14}{:>12}{:>12}{:>14}{}",
                name,
                num(m.omega_n),
                num(m.omega_n / (2.0 * PI)),
                num(m.zeta),
                num(l.im),
                if l.im == 0.0 { format!("   real: time constant {} s", num(1.0 / l.re.abs())) } else { String::new() }
            );
        }
        self.notes_text(o, Topic::Eigenvalues);

        let _ = writeln!(o, "\n4. Stability (asymptotically stable iff every eigenvalue has Re λ < 0)");
        let max_re = self.max_real_part();
        let max_abs = self.eigenvalues.iter().map(|&(re, im)| re.hypot(im)).fold(0.0, f64::max);
        let verdict = if self.stable() {
            "stable"
        } else if max_re.abs() <= 1e-12 * max_abs {
            "NOT asymptotically stable (Re λ = 0 to rounding: an undamped mode, marginal at best)"
        } else {
            "NOT asymptotically stable (unstable)"
        };
        let _ = writeln!(o, "  max Re λ = {} -> {verdict}", num(max_re));
        let poly: Vec<String> = self.char_poly.iter().map(|&c| num(c)).collect();
        let minors: Vec<String> = self.hurwitz_minors.iter().map(|&c| num(c)).collect();
        let hurwitz = analysis::hurwitz_stable(&self.char_poly);
        let _ = writeln!(
            o,
            "  Routh–Hurwitz, independent of A: characteristic polynomial (monic, {}) [{}], Hurwitz minors [{}] -> {}",
            if p.body_fixed { "s² + (d/m)s + c/m" } else { "det(s²M + sD + K)/(m_A·m_R)" },
            poly.join(", "),
            minors.join(", "),
            if hurwitz { "all > 0: stable" } else { "not all > 0: not asymptotically stable" }
        );
        if p.body_fixed {
            let (m, d, c) = self.wheel();
            let _ = writeln!(
                o,
                "  2-state wheel: d/m = {} {} 0 and c/m = {} {} 0 -> {}",
                num(d / m),
                if d / m > 0.0 { ">" } else { "<=" },
                num(c / m),
                if c / m > 0.0 { ">" } else { "<=" },
                if analysis::second_order_is_stable(m, d, c) { "stable" } else { "not asymptotically stable" }
            );
        }
        self.notes_text(o, Topic::Stability);

        let _ = writeln!(o, "\n5. Controllability and observability (road input y_S, output {})", self.sys_output);
        let cols: Vec<String> = (0..n).map(|k| format!("{}B", power("A", k))).collect();
        let colrefs: Vec<&str> = cols.iter().map(String::as_str).collect();
        matrix_text(o, "Q_c", &self.controllability.m, &strings(st), &colrefs);
        self.rank_text(o, &self.controllability, "controllable");
        self.notes_text(o, Topic::Controllability);
        let rows: Vec<String> = (0..n).map(|k| format!("C{}", power("A", k))).collect();
        matrix_text(o, "O", &self.observability.m, &rows, st);
        self.rank_text(o, &self.observability, "observable");
        self.notes_text(o, Topic::Observability);

        let _ = writeln!(o, "\n6. DC gain");
        let dc = self.dc_gain.map_or("undefined (A singular)".to_owned(), num);
        let why = if p.body_fixed { "c_R/(c_A + c_R)" } else { "1: the body follows the road" };
        let _ = writeln!(o, "  G(0) = D - C A^-1 B = {dc}   (= {why})");

        let _ = writeln!(
            o,
            "\n7. Step response: unit road step y_S = 1(t) m -> {} (scale by the step height)",
            self.sys_output
        );
        match &self.step {
            Err(e) => {
                let _ = writeln!(o, "  no step metrics: {e}");
            }
            Ok(s) => self.step_text(o, s),
        }

        let _ = writeln!(o, "\n8. Frequency response y/y_S = G(jω) (phase continuous from 0° at ω = 0)");
        let _ = writeln!(o, "  {:>12}{:>12}{:>14}{:>14}", "ω [rad/s]", "f [Hz]", "|G|", "phase [deg]");
        for (w, g) in &self.frequency {
            match g {
                Some(Response { magnitude: mag, phase_deg: ph, .. }) => {
                    let _ =
                        writeln!(o, "  {:>12}{:>12}{:>14}{:>14}", num(*w), num(w / (2.0 * PI)), num(*mag), num(*ph));
                }
                None => {
                    let _ =
                        writeln!(o, "  {:>12}{:>12}  undefined (jω is an eigenvalue)", num(*w), num(w / (2.0 * PI)));
                }
            }
        }
        self.notes_text(o, Topic::Frequency);
        out
    }

    fn rank_text(&self, o: &mut String, r: &RankedMatrix, what: &str) {
        let n = self.order();
        let sv = &r.singular_values;
        let ratio = match (sv.first(), sv.last()) {
            (Some(&hi), Some(&lo)) if hi > 0.0 => num(lo / hi),
            _ => "-".to_owned(),
        };
        let verdict = if r.rank == n { what.to_owned() } else { format!("NOT {what}") };
        let _ = writeln!(o, "  rank {} of n = {n} (smallest/largest singular value {ratio}) -> {verdict}", r.rank);
    }

    fn step_text(&self, o: &mut String, s: &StepScan) {
        let m = &s.metrics;
        let _ = writeln!(
            o,
            "  method: the exact (matrix-exponential) response from physics::Solver on a {} s grid; peak time by \
             Newton on dy/dt = 0 (± {} s), the last 2 % crossing by bisection (± {} s); scanned to t = {} s, \
             where a Lyapunov bound {}",
            num(s.grid_step),
            num(s.peak_time_tolerance),
            num(s.settling_time_tolerance),
            num(s.scanned_until),
            if s.certified {
                "proves the response stays in the band and below the peak"
            } else {
                "did NOT yet close (step limit): the settling time is unknown"
            }
        );
        let _ = writeln!(o, "  final value          {} m", num(m.final_value));
        match m.peak {
            Some(pk) => {
                let _ = writeln!(o, "  peak                 {} m at t = {} s", num(pk.value), num(pk.time));
            }
            None => {
                let _ = writeln!(o, "  peak                 none: approaches the final value from below");
            }
        }
        let _ = writeln!(o, "  overshoot            {} %", num(m.overshoot_percent));
        let ts = m.settling_time.map_or("unknown".to_owned(), |t| format!("{} s", num(t)));
        let _ = writeln!(o, "  settling time (2 %)  {ts}");
        if let Some(cf) = &self.step_closed_form {
            let (mm, d, c) = self.wheel();
            let sigma = d / (2.0 * mm);
            let wd = (c / mm - sigma * sigma).max(0.0).sqrt();
            let peak = cf.peak.map_or("no overshoot".to_owned(), |pk| {
                format!("t_p = π/ωd = {} s, overshoot e^(-σπ/ωd) = {} %", num(pk.time), num(cf.overshoot_percent))
            });
            let _ = writeln!(
                o,
                "  closed form (σ = d/2m = {}, ωd = {}): {peak}, 2 % settling time {} s (envelope estimate 4/σ = {} s)",
                num(sigma),
                num(wd),
                cf.settling_time.map_or("-".to_owned(), num),
                num(4.0 / sigma)
            );
            let diff = |a: Option<f64>, b: Option<f64>| match (a, b) {
                (Some(a), Some(b)) if a == b => "0".to_owned(),
                (Some(a), Some(b)) => format!("{:.1e}", a - b),
                _ => "-".to_owned(),
            };
            let _ = writeln!(
                o,
                "  numeric - closed form: t_p {} s, peak {} m, overshoot {} %-points, settling time {} s",
                diff(m.peak.map(|p| p.time), cf.peak.map(|p| p.time)),
                diff(m.peak.map(|p| p.value), cf.peak.map(|p| p.value)),
                diff(Some(m.overshoot_percent), Some(cf.overshoot_percent)),
                diff(m.settling_time, cf.settling_time)
            );
        }
    }

    fn to_json(&self) -> Value {
        let p = &self.params;
        let mut params = serde_json::Map::new();
        for q in Param::ALL {
            params.insert(q.name().to_owned(), json!(p.get(q)));
        }
        for (name, v) in bool_params(p) {
            params.insert(name.to_owned(), json!(v));
        }
        let changes: serde_json::Map<String, Value> = self.changes.iter().map(|(k, v)| (k.clone(), json!(v))).collect();
        let [a, b, c, d, e, f] = &self.full;
        let [sa, sb, sc, sd] = &self.sys;
        let ranked = |r: &RankedMatrix| {
            json!({
                "matrix": r.m,
                "rank": r.rank,
                "order": self.order(),
                "full_rank": r.rank == self.order(),
                "singular_values": r.singular_values,
            })
        };
        let mut stability = json!({
            "criterion": "asymptotically stable iff every eigenvalue has Re(lambda) < 0 (by more than 1e-12 max|lambda|)",
            "max_real_part": self.max_real_part(),
            "stable": self.stable(),
            "characteristic_polynomial": self.char_poly,
            "hurwitz_minors": self.hurwitz_minors,
            "hurwitz_stable": analysis::hurwitz_stable(&self.char_poly),
        });
        if p.body_fixed {
            let (m, d, c) = self.wheel();
            stability["second_order"] = json!({
                "m": m, "d": d, "c": c,
                "d_over_m": d / m,
                "c_over_m": c / m,
                "stable": analysis::second_order_is_stable(m, d, c),
            });
        }
        let metrics_json = |m: &analysis::StepMetrics| {
            json!({
                "final_value": m.final_value,
                "peak": m.peak.map(|p| p.value),
                "peak_time": m.peak.map(|p| p.time),
                "overshoot_percent": m.overshoot_percent,
                "settling_time": m.settling_time,
                "band": m.band,
            })
        };
        let step = match &self.step {
            Err(e) => json!({ "error": e }),
            Ok(s) => {
                let mut v = metrics_json(&s.metrics);
                v["input"] = json!("unit road step y_S = 1(t) m");
                v["output"] = json!(self.sys_output);
                v["method"] = json!({
                    "grid_step": s.grid_step,
                    "scanned_until": s.scanned_until,
                    "certified": s.certified,
                    "peak_time_tolerance": s.peak_time_tolerance,
                    "settling_time_tolerance": s.settling_time_tolerance,
                });
                v["closed_form"] = self.step_closed_form.as_ref().map_or(Value::Null, metrics_json);
                v
            }
        };
        let frequency: Vec<Value> = self
            .frequency
            .iter()
            .map(|&(w, g)| match g {
                Some(Response { magnitude: mag, phase_deg: ph, re, im }) => json!({
                    "omega": w, "f_hz": w / (2.0 * PI), "magnitude": mag, "phase_deg": ph, "re": re, "im": im,
                }),
                None => json!({ "omega": w, "f_hz": w / (2.0 * PI), "magnitude": null, "phase_deg": null }),
            })
            .collect();
        let modes: Vec<Value> = self
            .modes
            .iter()
            .map(|m| {
                json!({
                    "re": m.lambda.re, "im": m.lambda.im,
                    "omega_n": m.omega_n, "f_n_hz": m.omega_n / (2.0 * PI),
                    "zeta": m.zeta, "omega_d": m.lambda.im,
                })
            })
            .collect();
        let mut v = json!({
            "configuration": self.configuration,
            "changes": changes,
            "parameters": params,
            "linear_regime_only": p.is_nonlinear(),
            "full_model": {
                "source": "quartercar_physics::StateSpace::new",
                "states": STATES, "inputs": INPUTS, "outputs": OUTPUTS,
                "A": a, "B": b, "C": c, "D": d, "E": e, "F": f,
                "eigenvalues": json_eigen(&self.full_eigenvalues),
            },
            "analysed_system": {
                "source": "quartercar_physics::analysis::LinearSystem::road_to_position",
                "input": "y_S", "output": self.sys_output, "states": self.sys_states,
                "A": sa, "B": sb, "C": sc, "D": sd, "E": self.rate.0, "F": self.rate.1,
            },
            "eigenvalues": json_eigen(&self.eigenvalues),
            "modes": modes,
            "stability": stability,
            "controllability": ranked(&self.controllability),
            "observability": ranked(&self.observability),
            "dc_gain": self.dc_gain,
            "step": step,
            "frequency_response": frequency,
        });
        if !self.seed_notes.is_empty() {
            v["seed_comparison"] = self
                .seed_notes
                .iter()
                .map(|(_, n)| json!({ "place": n.place, "seed": n.seed, "correct": n.correct, "agrees": n.agrees }))
                .collect();
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quartercar_physics::analysis::step_metrics_1dof;

    fn json_report(args: &[&str]) -> Value {
        let mut a = args.to_vec();
        a.push("--json");
        serde_json::from_str(&report(&a).unwrap()).unwrap()
    }

    fn f(v: &Value) -> f64 {
        v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
    }

    fn matrix(v: &Value) -> Mat {
        v.as_array().unwrap().iter().map(|r| r.as_array().unwrap().iter().map(f).collect()).collect()
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1.0)
    }

    #[test]
    fn seed_json_reproduces_section_4_with_corrections() {
        let v = json_report(&["--seed"]);
        assert_eq!(v["configuration"], "seed");
        assert_eq!(v["parameters"]["bodyFixed"], true);
        assert_eq!(f(&v["parameters"]["c_A"]), 4000.0);
        let s = &v["analysed_system"];
        assert_eq!((s["input"].as_str(), s["output"].as_str()), (Some("y_S"), Some("y_R")));
        assert_eq!(matrix(&s["A"]), vec![vec![0.0, 1.0], vec![-500.0, -18.75]]);
        assert_eq!(matrix(&s["B"]), vec![vec![0.0], vec![450.0]]);
        assert_eq!(matrix(&s["C"]), vec![vec![1.0, 0.0]], "C is a row");
        assert_eq!(matrix(&s["D"]), vec![vec![0.0]]);

        let ev = v["eigenvalues"].as_array().unwrap();
        assert_eq!(ev.len(), 2);
        let wd = (500.0_f64 - 9.375 * 9.375).sqrt();
        for (e, sign) in ev.iter().zip([1.0, -1.0]) {
            assert!(close(f(&e["re"]), -9.375, 1e-14), "{e}");
            assert!(close(f(&e["im"]), sign * wd, 1e-14), "{e}");
            assert!((f(&e["im"]) - sign * 20.3005).abs() < 5e-5, "{e}");
        }
        let mode = &v["modes"][0];
        assert!(close(f(&mode["omega_n"]), 500.0_f64.sqrt(), 1e-14));
        assert!(close(f(&mode["zeta"]), 18.75 / (2.0 * 500.0_f64.sqrt()), 1e-14));

        let st = &v["stability"];
        assert_eq!(st["stable"], true);
        assert_eq!(st["hurwitz_stable"], true);
        assert_eq!((f(&st["second_order"]["d_over_m"]), f(&st["second_order"]["c_over_m"])), (18.75, 500.0));
        assert_eq!(st["second_order"]["stable"], true);

        assert_eq!(v["controllability"]["rank"], 2);
        assert_eq!(v["observability"]["rank"], 2);
        assert_eq!(
            matrix(&v["controllability"]["matrix"]),
            vec![vec![0.0, 450.0], vec![450.0, -1500.0 * 36000.0 / 6400.0]]
        );
        assert_eq!(matrix(&v["observability"]["matrix"]), vec![vec![1.0, 0.0], vec![0.0, 1.0]]);
        assert!(close(f(&v["dc_gain"]), 0.9, 1e-14));

        // Step metrics against the closed form of m·ÿ + d·ẏ + c·y = c_R·1(t).
        let step = &v["step"];
        let sigma = 9.375;
        let os = (-sigma * PI / wd).exp();
        assert!(close(f(&step["final_value"]), 0.9, 1e-14));
        assert!((f(&step["peak_time"]) - PI / wd).abs() < 1e-12, "{step}");
        assert!(close(f(&step["peak"]), 0.9 * (1.0 + os), 1e-13), "{step}");
        assert!(close(f(&step["overshoot_percent"]), 100.0 * os, 1e-12), "{step}");
        let cf = step_metrics_1dof(80.0, 1500.0, 40000.0, 36000.0, 0.02).unwrap();
        assert!((f(&step["settling_time"]) - cf.settling_time.unwrap()).abs() < 1e-12, "{step}");
        assert!((f(&step["closed_form"]["settling_time"]) - cf.settling_time.unwrap()).abs() == 0.0);
        assert_eq!(step["method"]["certified"], true);
        assert_eq!(f(&step["method"]["grid_step"]), STEP_GRID);

        // Default frequencies, the seed's 1, 50, 100 rad/s.
        let fr = v["frequency_response"].as_array().unwrap();
        assert_eq!(fr.iter().map(|x| f(&x["omega"])).collect::<Vec<_>>(), vec![1.0, 50.0, 100.0]);
        for x in fr {
            let w = f(&x["omega"]);
            let (re, im) = (500.0 - w * w, 18.75 * w);
            assert!(close(f(&x["magnitude"]), 450.0 / re.hypot(im), 1e-14), "{x}");
            assert!(close(f(&x["phase_deg"]), -im.atan2(re).to_degrees(), 1e-12), "{x}");
        }

        // The seed's statements: A, B, eigenvalues and O hold; the rest is corrected.
        let notes = v["seed_comparison"].as_array().unwrap();
        let agreeing: Vec<&str> =
            notes.iter().filter(|n| n["agrees"] == true).map(|n| n["seed"].as_str().unwrap()).collect();
        assert_eq!(agreeing.len(), 4, "{agreeing:?}");
        assert!(agreeing.iter().any(|s| s.starts_with("A = ")) && agreeing.iter().any(|s| s.starts_with("O = ")));
        let all = serde_json::to_string(notes).unwrap();
        for needle in ["[450; -8437.5]", "d/m > 0 and c/m > 0", "c_A = c - c_R = 4000", "eq. 14", "eq. 16", "is a row"]
        {
            assert!(all.contains(needle), "{needle} missing from {all}");
        }
    }

    #[test]
    fn matrices_are_the_physics_core_state_space() {
        for args in [vec![], vec!["--seed"], vec!["--set", "d_R=250", "m_A=400", "bodyFixed=false"]] {
            let v = json_report(&args);
            let o = Options::parse(&args).unwrap();
            let ss = StateSpace::new(&o.parameters().unwrap());
            let full = &v["full_model"];
            assert_eq!(matrix(&full["A"]), mat(&ss.a, NX, NX));
            assert_eq!(matrix(&full["B"]), mat(&ss.b, NX, NU));
            assert_eq!(matrix(&full["C"]), mat(&ss.c, NY, NX));
            assert_eq!(matrix(&full["D"]), mat(&ss.d, NY, NU));
            assert_eq!(matrix(&full["E"]), mat(&ss.e, NX, NU));
            assert_eq!(matrix(&full["F"]), mat(&ss.f, NY, NU));
        }
    }

    #[test]
    fn set_and_omega_change_the_analysis() {
        let v = json_report(&["--set", "d_A=3000", "--omega", "5", "10"]);
        assert_eq!(v["configuration"], "default");
        assert_eq!(f(&v["parameters"]["d_A"]), 3000.0);
        assert_eq!(v["changes"]["d_A"], "3000");
        assert_eq!(v["analysed_system"]["output"], "y_A");
        assert_eq!(v["eigenvalues"].as_array().unwrap().len(), 4);
        assert_eq!((v["controllability"]["rank"].as_u64(), v["observability"]["rank"].as_u64()), (Some(4), Some(4)));
        assert!(close(f(&v["dc_gain"]), 1.0, 1e-12));
        let p = Parameters { d_A: 3000.0, ..Parameters::default() };
        let sys = LinearSystem::road_to_position(&p);
        let fr = v["frequency_response"].as_array().unwrap();
        assert_eq!(fr.len(), 2);
        for x in fr {
            let w = f(&x["omega"]);
            assert!(close(f(&x["magnitude"]), sys.frequency_response(w).unwrap().norm(), 1e-14));
        }
        assert!(v.get("seed_comparison").is_none());
        // The body-fixed wheel of the default car; repeated --set, last wins.
        let w = json_report(&["--set", "bodyFixed=true", "--set", "c_A=1000", "c_A=2000"]);
        assert_eq!(w["analysed_system"]["output"], "y_R");
        assert_eq!(f(&w["parameters"]["c_A"]), 2000.0);
        assert!(close(f(&w["dc_gain"]), 192000.0 / 194000.0, 1e-14));
    }

    #[test]
    fn tyre_damper_shows_in_the_transfer_function() {
        let v = json_report(&["--seed", "--set", "d_R=400", "--omega", "30"]);
        assert!(v.get("seed_comparison").is_none(), "changed seed: no comparison");
        assert_eq!(matrix(&v["analysed_system"]["E"]), vec![vec![0.0], vec![5.0]]);
        assert!(v["step"]["closed_form"].is_null());
        let x = &v["frequency_response"][0];
        let g = 1.0 / ((40000.0 - 80.0 * 900.0_f64).powi(2) + (1900.0 * 30.0_f64).powi(2)).sqrt()
            * (36000.0_f64).hypot(400.0 * 30.0);
        assert!(close(f(&x["magnitude"]), g, 1e-14), "{x} vs {g}");
        let text = report(&["--seed", "--set", "d_R=400"]).unwrap();
        assert!(text.contains("G(s) = C (sI - A)^-1 (B + sE) + D"), "{text}");
    }

    #[test]
    fn text_report_for_the_seed_names_each_error() {
        let text = report(&["--seed"]).unwrap();
        for needle in [
            "-9.375 ± 20.30048i",
            "C = [1 0] is a row",
            "AB = [c_R/m; -d·c_R/m²] = [450; -8437.5]",
            "d/m > 0 and c/m > 0",
            "c_A = c - c_R = 4000",
            "eq. 14 (and 15)",
            "eq. 16",
            "C_o = [B AB] is a matrix",
            "rank 2 of n = 2",
            "G(0) = D - C A^-1 B = 0.9",
            "settling time (2 %)",
        ] {
            assert!(text.contains(needle), "missing `{needle}` in\n{text}");
        }
        assert_eq!(text.matches("-> WRONG").count(), 8);
        assert_eq!(text.matches("-> agrees").count(), 4);
        assert!(!report(&[]).unwrap().contains("seed report,"));
    }

    #[test]
    fn bad_arguments_fail_clearly() {
        let err = |args: &[&str]| report(args).unwrap_err();
        assert!(err(&["--set", "m_A=-1"]).contains("m_A = -1 refused: must be finite and > 0"));
        assert!(err(&["--set", "d_A=-0.5"]).contains("must be finite and >= 0"));
        assert!(err(&["--set", "c_R=inf"]).contains("refused"));
        assert!(err(&["--set", "m_A=abc"]).contains("`abc` is not a number"));
        assert!(err(&["--set", "foo=1"]).contains("unknown parameter `foo`; known: m_A"));
        assert!(err(&["--set", "bodyFixed=maybe"]).contains("not a Boolean"));
        assert!(err(&["--set", "m_A"]).contains("expected NAME=VALUE"));
        assert!(err(&["--set"]).contains("--set needs NAME=VALUE"));
        assert!(err(&["--omega"]).contains("--omega needs"));
        assert!(err(&["--omega", "-1"]).contains("must be finite and >= 0"));
        assert!(err(&["--omega", "x"]).contains("not a number"));
        assert!(err(&["--frobnicate"]).contains("unknown argument `--frobnicate`"));
    }

    #[test]
    fn undamped_car_reports_no_step_metrics() {
        let v = json_report(&["--set", "d_A=0", "--omega", "0"]);
        assert_eq!(v["stability"]["stable"], false);
        assert!(v["step"]["error"].as_str().unwrap().contains("not asymptotically stable"));
        assert!(close(f(&v["frequency_response"][0]["magnitude"]), 1.0, 1e-12));
        let text = report(&["--set", "d_A=0"]).unwrap();
        assert!(text.contains("NOT asymptotically stable") && text.contains("no step metrics"), "{text}");
    }

    #[test]
    fn numbers_are_short_and_exact_enough() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(-18.75), "-18.75");
        assert_eq!(num(450.0), "450");
        assert_eq!(num(-0.0125), "-0.0125");
        assert_eq!(num(20.300477), "20.30048");
        assert_eq!(num(1.079085e9), "1.079085e9");
        assert_eq!(num(3.4e-20), "3.4e-20");
        assert_eq!(power("A", 0), "");
        assert_eq!(power("A", 3), "A³");
    }
}
