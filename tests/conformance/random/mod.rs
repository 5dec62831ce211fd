//! Random FMI call sequences, split into
//! * `generator`: the next call, weighted by the tracked state;
//! * `oracle`: what the standard's tables and the XML say it must return;
//! * `runner`: makes the calls through the C ABI and checks everything.
//!
//! Each run takes a fresh seed (or `$CONFORMANCE_SEED`), prints it with
//! the share of calls made in each state to stderr (outside the test
//! harness's capture, so it shows in every run's output), and requires at
//! least 40 % of the calls in StepComplete, EventMode or ContinuousTimeMode.
//! Every sequence has its own seed, derived from the run's; a failing
//! sequence's seed is printed with the line to add to
//! `tests/conformance/regressions.txt`, whose sequences run first, always.
//! `$CONFORMANCE_SEQUENCES` sets the number of sequences per FMU.

pub mod generator;
pub mod oracle;
pub mod runner;

use crate::harness::Fmu;
use crate::spec::St;
use generator::Catalog;
use runner::{Library, Stats, run_sequence};
use std::io::Write;
use std::time::Instant;

/// The regression sequences of `fmu`.
fn regressions(fmu: &Fmu) -> Vec<Regression> {
    regressions_of(fmu.spec.name)
}

/// A kept regression: the sequence seed, the fingerprint of the calls it
/// made when it was kept, and the note.
pub struct Regression {
    pub seed: u64,
    pub fingerprint: Fingerprint,
    pub note: String,
}

/// The regression sequences kept under `key` (the model name; `<Model>/fmi3`
/// for the FMI 3.0 sequences). Each line: key, seed, fingerprint; a line
/// without a fingerprint is refused.
pub fn regressions_of(key: &str) -> Vec<Regression> {
    let text = include_str!("../regressions.txt");
    text.lines()
        .map(|l| l.split_once('#').map_or((l, ""), |(a, b)| (a, b.trim())))
        .filter_map(|(line, note)| {
            let mut words = line.split_whitespace();
            let (name, seed) = (words.next()?, words.next()?);
            let seed = u64::from_str_radix(seed.trim_start_matches("0x"), 16)
                .unwrap_or_else(|_| panic!("regressions.txt: bad seed {seed:?}"));
            let fingerprint = words
                .next()
                .and_then(Fingerprint::parse)
                .unwrap_or_else(|| panic!("regressions.txt: {name} {seed:#018x} has no fingerprint (calls:hash)"));
            (name == key).then(|| Regression { seed, fingerprint, note: note.to_string() })
        })
        .collect()
}

/// What a sequence did, to tell a kept sequence from a different one with
/// the same seed (after a change of the generator or of what it tracks):
/// a 64-bit FNV-1a hash over its setup and, call by call, the state the
/// test tracked and the call as generated (`{:?}`), after `calls` calls.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fingerprint {
    pub calls: usize,
    pub hash: u64,
}

impl Fingerprint {
    /// `calls:hash` (hash in hex), as written in regressions.txt.
    pub fn parse(word: &str) -> Option<Self> {
        let (calls, hash) = word.split_once(':')?;
        let calls = calls.parse().ok().filter(|n| *n > 0)?;
        Some(Self { calls, hash: u64::from_str_radix(hash.trim_start_matches("0x"), 16).ok()? })
    }

    /// The fingerprint after each call of a sequence: `setup`, then each call's text.
    pub fn prefixes(setup: &str, calls: impl IntoIterator<Item = String>) -> Vec<Self> {
        let mut hash = 0xcbf2_9ce4_8422_2325_u64;
        let mut feed = |text: &str| {
            for b in text.bytes().chain([0xff]) {
                hash = (hash ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
            }
            hash
        };
        feed(setup);
        calls.into_iter().enumerate().map(|(i, c)| Self { calls: i + 1, hash: feed(&c) }).collect()
    }

    /// Whether a sequence with these prefixes made the kept calls: the same
    /// first `self.calls` calls.
    pub fn matches(&self, prefixes: &[Self]) -> bool {
        self.calls >= 1 && prefixes.get(self.calls - 1) == Some(self)
    }

    /// The fingerprint of the whole sequence (its last prefix), as written in
    /// regressions.txt.
    pub fn of(prefixes: &[Self]) -> String {
        prefixes.last().map_or_else(|| "none".to_string(), |f| format!("{}:{:016x}", f.calls, f.hash))
    }
}

/// Run kept regression `r` by `run` (which fills the fingerprint prefixes of
/// the calls it made): it must pass, and make the calls it made when kept.
pub fn check_regression(key: &str, r: &Regression, run: impl FnOnce(&mut Vec<Fingerprint>) -> Result<(), String>) {
    let mut made = Vec::new();
    if let Err(e) = run(&mut made) {
        panic!("{key}: regression sequence {:#018x} ({}) fails again:\n{e}", r.seed, r.note);
    }
    assert!(
        r.fingerprint.matches(&made),
        "{key}: regression sequence {:#018x} ({}) no longer makes the calls it was kept for: fingerprint {}:{:016x} \
         in regressions.txt, the first {} calls now {}, the whole sequence {}. The generator or the oracle changed \
         what this seed generates: find the sequence that still shows the finding and keep it instead",
        r.seed,
        r.note,
        r.fingerprint.calls,
        r.fingerprint.hash,
        r.fingerprint.calls,
        made.get(r.fingerprint.calls.saturating_sub(1))
            .map_or("were not made".to_string(), |f| format!("{:016x}", f.hash)),
        Fingerprint::of(&made)
    );
}

/// The run's seed: `$CONFORMANCE_SEED` (hex), else fresh from the clock and the process id.
pub fn run_seed() -> (u64, &'static str) {
    if let Ok(s) = std::env::var("CONFORMANCE_SEED") {
        let seed = u64::from_str_radix(s.trim().trim_start_matches("0x"), 16).expect("CONFORMANCE_SEED is hex");
        return (seed, "from CONFORMANCE_SEED");
    }
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64);
    let mut rng = generator::Rng(nanos ^ (u64::from(std::process::id()) << 32));
    (rng.next(), "fresh")
}

/// The seed of sequence `i` of a run.
pub fn sequence_seed(run: u64, i: u64) -> u64 {
    generator::Rng(run ^ i.wrapping_mul(0xd134_2543_de82_ef95)).next()
}

/// Sequences per FMU: fewer with the unoptimized library `cargo test` builds.
pub fn sequences(fmu: &Fmu) -> (u64, &'static str) {
    if let Some(n) = std::env::var("CONFORMANCE_SEQUENCES").ok().and_then(|n| n.parse().ok()) {
        return (n, "CONFORMANCE_SEQUENCES");
    }
    if std::env::var_os(fmu.spec.env).is_some() || !cfg!(debug_assertions) {
        (20_000, "release library")
    } else {
        (1_000, "debug library: reduced run")
    }
}

/// The share of `part` in `all`, in percent.
pub fn pct(part: u64, all: u64) -> f64 {
    100.0 * part as f64 / all.max(1) as f64
}

pub fn random_call_sequences(fmu: &'static Fmu) {
    let cat = Catalog::new(fmu);
    let mut lib = Library::new(&cat);
    let mut stats = Stats::default();
    let started = Instant::now();
    let name = fmu.spec.name;
    // The kept regressions first.
    let kept = regressions(fmu);
    for r in &kept {
        check_regression(name, r, |made| run_sequence(&cat, r.seed, &mut lib, &mut stats, Some(made)));
    }
    let (seed, origin) = run_seed();
    let (n, why) = sequences(fmu);
    let mut failure = None;
    for i in 0..n {
        let s = sequence_seed(seed, i);
        let mut made = Vec::new();
        if let Err(e) = run_sequence(&cat, s, &mut lib, &mut stats, Some(&mut made)).map_err(|e| (e, made)) {
            failure = Some((s, e));
            break;
        }
    }
    let running = [St::StepComplete, St::EventMode, St::ContinuousTimeMode]
        .iter()
        .map(|s| stats.states[*s as usize])
        .sum::<u64>();
    let states = [
        St::Instantiated,
        St::InitializationMode,
        St::StepComplete,
        St::EventMode,
        St::ContinuousTimeMode,
        St::StepFailed,
        St::Terminated,
        St::Error,
    ];
    let per_state: Vec<String> = states
        .iter()
        .filter(|s| stats.states[**s as usize] > 0)
        .map(|s| format!("{s} {:.1} %", pct(stats.states[*s as usize], stats.calls)))
        .collect();
    // Written past the test harness's capture, so it is in every run's output.
    let _ = writeln!(
        std::io::stderr(),
        "conformance random {name}: seed {seed:#018x} ({origin}), {} regression and {} new sequences ({why}), \
         {} calls in {:.1} s (OK {:.1} %, Discard {:.1} %, Error {:.1} %, refused by the state machine {:.1} %); \
         calls per state: {}; in StepComplete/EventMode/ContinuousTimeMode: {:.1} %",
        kept.len(),
        stats.sequences - kept.len() as u64,
        stats.calls,
        started.elapsed().as_secs_f64(),
        pct(stats.ok, stats.calls),
        pct(stats.discard, stats.calls),
        pct(stats.error, stats.calls),
        pct(stats.refused_by_state, stats.calls),
        per_state.join(", "),
        pct(running, stats.calls),
    );
    if let Some((s, (e, made))) = failure {
        panic!(
            "{name}: sequence {s:#018x} of the run with seed {seed:#018x} failed:\n{e}\n\
             Rerun the whole run with CONFORMANCE_SEED={seed:#x}. To keep the sequence as a regression case, \
             add the line\n    {name} {s:#018x} {}  # what it found\nto tests/conformance/regressions.txt",
            Fingerprint::of(&made)
        );
    }
    assert!(
        pct(running, stats.calls) >= 40.0,
        "{name}: only {:.1} % of the calls were made running",
        pct(running, stats.calls)
    );
}
