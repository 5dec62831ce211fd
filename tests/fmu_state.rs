//! QuarterCar's FMU states through the C ABI: payloads edited field by
//! field (parameters, states, metrics, shapes), signed zeros, a restore in
//! another process, a road incomplete before initialization. Get/set/free,
//! serialization round trips, corrupted and foreign bytes for every FMU are
//! in tests/conformance/fmu_state.rs.
//!
//! Every comparison of a continuation is bit for bit: the model steps with
//! an exact discretization, so a restored state must give the very same
//! floating-point numbers, in this process and in another one.
//!
//! Only on targets where the non-variadic capturing logger receives the
//! variadic argument correctly (see `common::LoggerFn`).
#![cfg(any(
    all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")),
    all(target_os = "windows", target_arch = "x86_64")
))]

mod common;

use common::vr::{self, OUTPUTS};
use common::*;
use serde_json::Value;
use std::ptr::null_mut;

// ---------------------------------------------------------------------------
// Helpers: a run with inputs and tunable parameters, and its trace
// ---------------------------------------------------------------------------

/// The inputs [y_S, F_A] used before step `k`.
fn inputs(k: usize) -> [f64; 2] {
    let k = k as f64;
    [0.03 * (0.37 * k).sin() + 0.01, 400.0 * (0.23 * k).cos()]
}

/// Step sizes: mostly 1 ms, sometimes 2.5 ms (the solver switches discretization).
fn step_size(k: usize) -> f64 {
    if k % 7 == 3 { 2.5e-3 } else { 1e-3 }
}

/// The tunable parameters, in the order a trace records them.
const PARAMS: [Vr; 7] = [vr::M_A, vr::M_R, vr::C_A, vr::D_A, vr::C_R, vr::D_R, vr::G];

/// fmi2LastSuccessfulTime, which must be readable.
#[track_caller]
fn time_of(inst: &Instance) -> f64 {
    let (s, t) = inst.get_real_status(LAST_SUCCESSFUL_TIME);
    assert_eq!(s, OK, "fmi2GetRealStatus; log: {:?}", inst.log.records());
    t
}

/// Bring a running instance (t = 0) to t1: 40 steps with changing inputs,
/// c_A changed after 10 steps and m_A after 25. Returns t1.
#[track_caller]
fn prepare(inst: &Instance) -> f64 {
    let mut t = 0.0;
    for k in 0..40 {
        if k == 10 {
            assert_eq!(inst.set_real(&[vr::C_A], &[30000.0]), OK);
        }
        if k == 25 {
            assert_eq!(inst.set_real(&[vr::M_A], &[350.0]), OK);
        }
        assert_eq!(inst.set_real(&[vr::Y_S, vr::F_A], &inputs(k)), OK);
        let h = step_size(k);
        assert_eq!(inst.do_step(t, h), OK, "step {k}: {:?}", inst.log.errors());
        t += h;
    }
    assert_eq!(time_of(inst).to_bits(), t.to_bits());
    t
}

/// One record of a trace: outputs, inputs and parameters, as bits.
fn record(inst: &Instance) -> Vec<u64> {
    let mut r = bits(&inst.real(&OUTPUTS));
    r.extend(bits(&inst.real(&[vr::Y_S, vr::F_A])));
    r.extend(bits(&inst.real(&PARAMS)));
    r
}

/// A continuation of `n` steps from `t0` (the instance's time). Each step
/// records before touching anything (so restored inputs and parameters are
/// seen), sets the inputs only on even steps (held on odd ones), changes
/// d_A at step 8 and c_R at step 15 (a restore must undo that), and varies
/// the step size. Returns the records and the final time, all as bits.
#[track_caller]
fn continuation(inst: &Instance, t0: f64, n: usize) -> (Vec<Vec<u64>>, u64) {
    assert_eq!(time_of(inst).to_bits(), t0.to_bits(), "the continuation starts at the instance's time");
    let mut t = t0;
    let mut trace = Vec::with_capacity(n + 1);
    for k in 0..n {
        trace.push(record(inst));
        if k % 2 == 0 {
            assert_eq!(inst.set_real(&[vr::Y_S, vr::F_A], &inputs(100 + k)), OK);
        }
        if k == 8 {
            assert_eq!(inst.set_real(&[vr::D_A], &[2100.0]), OK);
        }
        if k == 15 {
            assert_eq!(inst.set_real(&[vr::C_R], &[150000.0]), OK);
        }
        let h = step_size(k + 1);
        assert_eq!(inst.do_step(t, h), OK, "continuation step {k} from t = {t}: {:?}", inst.log.errors());
        t += h;
    }
    trace.push(record(inst));
    assert_eq!(time_of(inst).to_bits(), t.to_bits());
    (trace, t.to_bits())
}

const N: usize = 30;

// ---------------------------------------------------------------------------
// The serialized layout, parsed independently of the FMU
// ---------------------------------------------------------------------------

/// The fields of a serialized state (layout of fmi-core/src/fmu_state.rs:
/// magic, u16 version, u16 + GUID, u32 + payload, CRC-32 of the rest; LE).
#[derive(Clone, Debug, PartialEq)]
struct Parts {
    magic: [u8; 8],
    version: u16,
    guid: Vec<u8>,
    payload: Vec<u8>,
}

impl Parts {
    /// Parse well-formed bytes, checking lengths and the CRC.
    #[track_caller]
    fn parse(bytes: &[u8]) -> Self {
        let u16_at = |i: usize| u16::from_le_bytes([bytes[i], bytes[i + 1]]);
        let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
        let magic: [u8; 8] = bytes[..8].try_into().unwrap();
        let version = u16_at(8);
        let g = u16_at(10) as usize;
        let guid = bytes[12..12 + g].to_vec();
        let p = u32_at(12 + g) as usize;
        let payload = bytes[16 + g..16 + g + p].to_vec();
        assert_eq!(bytes.len(), 16 + g + p + 4, "length fields and total length disagree");
        let n = bytes.len();
        assert_eq!(u32_at(n - 4), crc32fast::hash(&bytes[..n - 4]), "CRC-32 of the serialized state");
        Self { magic, version, guid, payload }
    }

    /// Encode with lengths and a valid CRC.
    fn encode(&self) -> Vec<u8> {
        let mut out = self.magic.to_vec();
        out.extend_from_slice(&self.version.to_le_bytes());
        out.extend_from_slice(&(self.guid.len() as u16).to_le_bytes());
        out.extend_from_slice(&self.guid);
        out.extend_from_slice(&(self.payload.len() as u32).to_le_bytes());
        out.extend_from_slice(&self.payload);
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    fn json(&self) -> Value {
        serde_json::from_slice(&self.payload).expect("the payload is JSON")
    }
}

/// `bytes` with the JSON payload edited, re-encoded with a valid CRC.
fn edit_payload(bytes: &[u8], edit: impl FnOnce(&mut Value)) -> Vec<u8> {
    let mut parts = Parts::parse(bytes);
    let mut json = parts.json();
    edit(&mut json);
    parts.payload = serde_json::to_vec(&json).unwrap();
    parts.encode()
}

/// `bytes` with the raw payload text replaced (for numbers JSON values cannot hold).
fn replace_in_payload(bytes: &[u8], from: &str, to: &str) -> Vec<u8> {
    let mut parts = Parts::parse(bytes);
    let text = String::from_utf8(parts.payload.clone()).unwrap();
    assert!(text.contains(from), "{from:?} not in {text}");
    parts.payload = text.replacen(from, to, 1).into_bytes();
    parts.encode()
}

/// JSON equality with numbers compared by their f64 bits.
fn same_bits(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            x.is_f64() == y.is_f64() && x.as_f64().map(f64::to_bits) == y.as_f64().map(f64::to_bits)
        }
        (Value::Array(x), Value::Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(x, y)| same_bits(x, y)),
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same_bits(v, w)))
        }
        _ => a == b,
    }
}

// ---------------------------------------------------------------------------
// The refusal harness: an instance, a good and a previous state
// ---------------------------------------------------------------------------

/// An instance at t1 with a good state, and an older state (t0) used as the
/// "previous" *FMUstate of fmi2DeSerializeFMUstate.
struct Target {
    inst: Instance,
    t1: f64,
    good: FmuState,
    bytes: Vec<u8>,
    outputs: Vec<u64>,
    payload: Value,
    previous: FmuState,
    previous_bytes: Vec<u8>,
    checked: usize,
}

impl Target {
    fn new() -> Self {
        let inst = running("corrupted");
        assert_eq!(inst.set_real(&[vr::Y_S, vr::F_A], &inputs(0)), OK);
        assert_eq!(inst.do_step(0.0, 1e-3), OK);
        let previous = inst.new_fmu_state();
        let previous_bytes = inst.serialize_fmu_state(previous);
        assert_eq!(inst.reset(), OK);
        initialize(&inst, None);
        let t1 = prepare(&inst);
        let good = inst.new_fmu_state();
        let bytes = inst.serialize_fmu_state(good);
        let payload = Parts::parse(&bytes).json();
        let outputs = bits(&inst.real(&OUTPUTS));
        assert_ne!(previous_bytes, bytes);
        Self { inst, t1, good, bytes, outputs, payload, previous, previous_bytes, checked: 0 }
    }

    /// `bad` must be refused with a reason containing one of `words`, into a
    /// NULL and into the previous state, leaving both and the instance (apart
    /// from its Error state) untouched; a good state then recovers it.
    #[track_caller]
    fn refused(&mut self, bad: &[u8], words: &[&str], what: &str) {
        let inst = &self.inst;
        for into_previous in [false, true] {
            let mut s: FmuState = if into_previous { self.previous } else { null_mut() };
            inst.log.clear();
            let status = inst.deserialize_fmu_state(bad, &mut s);
            assert_eq!(status, ERROR, "{what} (into {}) accepted", if into_previous { "a state" } else { "NULL" });
            let errors = inst.log.errors();
            assert!(
                errors.iter().any(|m| m.contains("fmi2DeSerializeFMUstate") && words.iter().any(|w| m.contains(w))),
                "{what}: no logged error contains any of {words:?}; errors: {errors:?}"
            );
            if into_previous {
                assert_eq!(s, self.previous, "{what}: *FMUstate changed");
                assert_eq!(inst.serialize_fmu_state(s), self.previous_bytes, "{what}: the previous state changed");
            } else {
                assert!(s.is_null(), "{what}: *FMUstate was written");
            }

            // Outputs unchanged (fmi2GetReal is allowed in Error).
            assert_eq!(bits(&inst.real(&OUTPUTS)), self.outputs, "{what}: outputs changed");
            // Time, parameters, state and inputs unchanged, the state machine
            // in Error: what fmi2GetFMUstate captures now.
            let mut probe = inst.new_fmu_state();
            let mut now = Parts::parse(&inst.serialize_fmu_state(probe)).json();
            assert_eq!(inst.free_fmu_state(&mut probe), OK);
            assert_eq!(now["state"], "Error", "{what}: {now}");
            now["state"] = self.payload["state"].clone();
            assert!(same_bits(&now, &self.payload), "{what}: the instance changed: {now} vs {}", self.payload);

            // A good state brings it back.
            assert_eq!(inst.set_fmu_state(self.good), OK, "{what}: {:?}", inst.log.errors());
            assert_eq!(time_of(inst).to_bits(), self.t1.to_bits());
        }
        self.checked += 1;
    }

    /// Finally the instance still steps exactly like a fresh restore.
    fn finish(mut self) -> usize {
        let here = continuation(&self.inst, self.t1, N);
        let other = running("other");
        assert_eq!(other.set_fmu_state(self.good), OK);
        assert!(continuation(&other, self.t1, N) == here, "the instance differs after all the refusals");
        assert_eq!(self.inst.free_fmu_state(&mut self.good), OK);
        assert_eq!(self.inst.free_fmu_state(&mut self.previous), OK);
        self.checked
    }
}

// ---------------------------------------------------------------------------
// Valid checksum, invalid content: QuarterCar's payload
// ---------------------------------------------------------------------------

#[test]
fn valid_checksum_but_invalid_content_is_refused() {
    let mut target = Target::new();
    let bytes = target.bytes.clone();

    // The editing helper itself: without an edit (the JSON keys reordered)
    // the bytes are accepted and give back the very same state.
    let mut s: FmuState = null_mut();
    assert_eq!(target.inst.deserialize_fmu_state(&edit_payload(&bytes, |_| {}), &mut s), OK);
    assert_eq!(target.inst.serialize_fmu_state(s), bytes);
    assert_eq!(target.inst.free_fmu_state(&mut s), OK);
    // A valid edit is accepted and restores what it says.
    let heavier = edit_payload(&bytes, |j| j["model"]["params"]["m_A"] = 500.0.into());
    let b = running("edited");
    assert_eq!(b.deserialize_fmu_state(&heavier, &mut s), OK, "{:?}", b.log.errors());
    assert_eq!(b.set_fmu_state(s), OK);
    assert_eq!(b.real(&[vr::M_A]), [500.0]);
    assert_eq!(b.free_fmu_state(&mut s), OK);

    // Parameters breaking their rules: the deserializer checks the model.
    let params: [(&str, f64, &str); 9] = [
        ("m_A", -1.0, "m_A"),
        ("m_A", 0.0, "m_A"),
        ("m_R", -45.4, "m_R"),
        ("c_A", 0.0, "c_A"),
        ("c_R", -1.0, "c_R"),
        ("d_A", -1e-300, "d_A"),
        ("d_R", -1.0, "d_R"),
        ("g", -9.81, "g ="),
        ("m_A", f64::MIN, "m_A"),
    ];
    for (name, value, word) in params {
        let bad = edit_payload(&bytes, |j| j["model"]["params"][name] = value.into());
        target.refused(&bad, &[word], &format!("{name} = {value}"));
    }

    // Non-finite numbers: NaN is written as null by JSON encoders, and
    // 1e999 overflows; neither decodes into an f64.
    let time = Value::from(target.t1).to_string();
    for (path, what) in [("time", "time"), ("x", "state x[0]"), ("u", "input u[1]"), ("c_A", "c_A")] {
        let bad = edit_payload(&bytes, |j| {
            let slot = match path {
                "time" => &mut j["time"],
                "x" => &mut j["model"]["x"][0],
                "u" => &mut j["model"]["u"][1],
                _ => &mut j["model"]["params"]["c_A"],
            };
            *slot = Value::Null;
        });
        target.refused(&bad, &["decode"], &format!("{what} = null (NaN)"));
    }
    for to in ["1e999", "-1e999", "\"NaN\"", "\"inf\""] {
        let bad = replace_in_payload(&bytes, &format!("\"time\":{time}"), &format!("\"time\":{to}"));
        target.refused(&bad, &["decode"], &format!("time = {to}"));
    }
    let bad = replace_in_payload(&bytes, "\"m_A\":350.0", "\"m_A\":1e999");
    target.refused(&bad, &["decode"], "m_A = 1e999");

    // Wrong shapes and names.
    type Edit = Box<dyn Fn(&mut Value)>;
    let shapes: [(&str, Edit); 7] = [
        ("x of length 3", Box::new(|j: &mut Value| j["model"]["x"].as_array_mut().unwrap().truncate(3))),
        ("u of length 3", Box::new(|j: &mut Value| j["model"]["u"].as_array_mut().unwrap().push(0.0.into()))),
        ("no model", Box::new(|j: &mut Value| _ = j.as_object_mut().unwrap().remove("model"))),
        ("no time", Box::new(|j: &mut Value| _ = j.as_object_mut().unwrap().remove("time"))),
        ("state Bogus", Box::new(|j: &mut Value| j["state"] = "Bogus".into())),
        ("time a string", Box::new(|j: &mut Value| j["time"] = "0.04".into())),
        ("payload an array", Box::new(|j: &mut Value| *j = Value::Array(vec![j.clone()]))),
    ];
    for (what, edit) in shapes {
        target.refused(&edit_payload(&bytes, edit), &["decode"], what);
    }

    target.finish();
}

#[test]
fn restore_is_bit_exact_for_signed_zero_parameters() {
    // d_R = -0.0 is a legal value (>= 0) and fmi2SetReal keeps its sign;
    // a restore must bring back exactly that, not the +0.0 that compares
    // equal to it.
    let a = running("signed zero");
    assert_eq!(a.set_real(&[vr::D_R], &[-0.0]), OK);
    assert_eq!(bits(&a.real(&[vr::D_R])), bits(&[-0.0]));
    let t1 = prepare(&a);
    let mut state = a.new_fmu_state();
    let bytes = a.serialize_fmu_state(state);
    let reference = continuation(&a, t1, N);

    let b = running("signed zero b"); // d_R = +0.0, everything else default
    assert_eq!(b.set_real(&[vr::C_A, vr::M_A], &[30000.0, 350.0]), OK, "the other parameters as in `prepare`");
    assert_eq!(b.set_fmu_state(state), OK);
    assert_eq!(bits(&b.real(&[vr::D_R])), bits(&[-0.0]), "d_R after restoring a state with d_R = -0.0");
    let mut again = b.new_fmu_state();
    assert_eq!(b.serialize_fmu_state(again), bytes, "the restored instance's state differs from the one restored");
    assert!(continuation(&b, t1, N) == reference);
    assert_eq!(b.free_fmu_state(&mut again), OK);
    assert_eq!(a.free_fmu_state(&mut state), OK);
}

// ---------------------------------------------------------------------------
// Two processes
// ---------------------------------------------------------------------------

/// Set in the child process: the file with the serialized state.
const CHILD_ENV: &str = "QUARTERCAR_FMU_STATE_CHILD";
const CHILD_TEST: &str = "serialized_state_restores_in_another_process";
const MARK: &str = "FMU-STATE-CHILD ";

fn hex(record: &[u64]) -> String {
    record.iter().map(|b| format!("{b:016x}")).collect::<Vec<_>>().join(",")
}

/// Child: load the FMU, instantiate (other parameters, so nothing is
/// inherited by chance), deserialize, restore, continue; print the trace.
fn child(path: &std::ffi::OsStr) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.to_string_lossy()));
    let inst = Instance::new("child", false);
    assert_eq!(inst.set_real(&[vr::M_A, vr::C_R], &[200.0, 100000.0]), OK);
    initialize(&inst, Some(0.5));
    let mut state: FmuState = null_mut();
    assert_eq!(inst.deserialize_fmu_state(&bytes, &mut state), OK, "{:?}", inst.log.errors());
    assert_eq!(inst.set_fmu_state(state), OK, "{:?}", inst.log.errors());
    let t1 = time_of(&inst);
    let (trace, t_end) = continuation(&inst, t1, N);
    println!("{MARK}pid {}", std::process::id());
    println!("{MARK}t1 {:016x}", t1.to_bits());
    for r in &trace {
        println!("{MARK}record {}", hex(r));
    }
    println!("{MARK}end {t_end:016x}");
    assert_eq!(inst.free_fmu_state(&mut state), OK);
}

#[test]
fn serialized_state_restores_in_another_process() {
    if let Some(path) = std::env::var_os(CHILD_ENV) {
        child(&path);
        return;
    }
    let a = running("parent");
    let t1 = prepare(&a);
    let mut state = a.new_fmu_state();
    let bytes = a.serialize_fmu_state(state);
    let (trace, t_end) = continuation(&a, t1, N);

    let path = std::env::temp_dir().join(format!("quartercar-fmu-state-{}.bin", std::process::id()));
    std::fs::write(&path, &bytes).unwrap();
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--exact", CHILD_TEST, "--nocapture", "--test-threads=1"])
        .env(CHILD_ENV, &path)
        .env("QUARTERCAR_SO", library_path())
        .output()
        .expect("re-run this test binary as the child");
    let _ = std::fs::remove_file(&path);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "child failed: {}\n{stdout}\n{}", out.status, String::from_utf8_lossy(&out.stderr));

    // The harness prints "test <name> ... " before the child's first line.
    let lines: Vec<&str> = stdout.lines().filter_map(|l| l.find(MARK).map(|i| &l[i + MARK.len()..])).collect();
    let value = |key: &str| -> Vec<&str> { lines.iter().filter_map(|l| l.strip_prefix(key)).collect() };
    let pid = value("pid ");
    let pid: u32 = pid.first().unwrap_or_else(|| panic!("no pid in the child's output:\n{stdout}")).parse().unwrap();
    assert_ne!(pid, std::process::id(), "the child is another process");
    assert_eq!(value("t1 "), [format!("{:016x}", t1.to_bits())], "time after restore in the child");
    let records: Vec<String> = trace.iter().map(|r| hex(r)).collect();
    assert_eq!(value("record "), records, "the child's continuation differs from the parent's");
    assert_eq!(value("end "), [format!("{t_end:016x}")]);
    assert_eq!(a.free_fmu_state(&mut state), OK);
}

#[test]
fn a_state_saved_before_initialization_with_an_incomplete_road_restores() {
    // roadType Sine with roadFrequency = 0 is legal until
    // fmi2ExitInitializationMode, so a state saved then must restore, by
    // fmi2SetFMUstate and through bytes, and still be refused at exit.
    let inst = Instance::new("incomplete road", true);
    // SAFETY: one-element arrays.
    let s = unsafe { (fmi().set_integer)(inst.raw(), [50].as_ptr(), 1, [6].as_ptr()) }; // roadType
    assert_eq!(s, OK);
    assert_eq!(inst.set_real(&[54], &[0.0]), OK); // roadFrequency
    let mut state = inst.new_fmu_state();
    assert_eq!(inst.set_fmu_state(state), OK, "{:?}", inst.log.errors());
    let bytes = inst.serialize_fmu_state(state);
    let mut copy: FmuState = null_mut();
    assert_eq!(inst.deserialize_fmu_state(&bytes, &mut copy), OK, "{:?}", inst.log.errors());
    assert_eq!(inst.set_fmu_state(copy), OK);
    assert_eq!(inst.setup_experiment(0.0, None), OK);
    assert_eq!(inst.enter_initialization_mode(), OK);
    assert_eq!(inst.exit_initialization_mode(), ERROR);
    inst.log.assert_error(&["roadType Sine needs roadFrequency > 0"]);
    assert_eq!(inst.free_fmu_state(&mut state), OK);
    assert_eq!(inst.free_fmu_state(&mut copy), OK);
}

#[test]
fn deserialize_refuses_states_the_instance_kind_or_the_parameters_cannot_reach() {
    let mut target = Target::new();
    // A Co-Simulation instance cannot be in an ME state (it could then never step).
    let event_mode = edit_payload(&target.bytes, |j| j["state"] = "EventMode".into());
    target.refused(&event_mode, &["inconsistent", "never in state EventMode"], "CS state EventMode");
    // Airborne although tyre lift-off is off: the linear model would step it.
    let airborne = edit_payload(&target.bytes, |j| j["model"]["mode"]["contact"] = false.into());
    target.refused(&airborne, &["contact mode", "impossible"], "contact = false without lift-off");
    // A ride metric that is not a number.
    let nan = edit_payload(&target.bytes, |j| j["model"]["metrics"]["a_w_last"] = "NaN".into());
    target.refused(&nan, &["invalid"], "NaN ride metric");
    // The Wk filter's shift for a step size that cannot be (negative, or
    // beyond any discretization), and metrics over a time too short to divide by.
    let shift = edit_payload(&target.bytes, |j| j["model"]["metrics"]["wk_shift_h"] = (-1e-3).into());
    target.refused(&shift, &["Wk filter shift", "impossible"], "negative shift step");
    let shift = edit_payload(&target.bytes, |j| j["model"]["metrics"]["wk_shift_h"] = 1e40.into());
    target.refused(&shift, &["Wk filter shift", "impossible"], "huge shift step");
    let time = edit_payload(&target.bytes, |j| j["model"]["metrics"]["time"] = 1e-320.into());
    target.refused(&time, &["ride metrics over", "impossible"], "subnormal metrics time");
    target.finish();
}
