//! FMU states for every FMU: fmi2GetFMUstate, fmi2SetFMUstate,
//! fmi2FreeFMUstate and the serialization functions. Every comparison of a
//! continuation is bit for bit (all variables and the time after every step).

use crate::common::*;
use crate::harness::{FMUS, Fmu, Instance, by_name};
use crate::spec::{St, Ty};
use crate::state_machine::inputs_at;
use crate::support::*;
use std::ptr::null_mut;

/// Steps of a continuation.
const N: usize = 30;

/// Step sizes: mostly 1 ms, sometimes 2.5 ms.
fn step_size(k: usize) -> f64 {
    if k % 7 == 3 { 2.5e-3 } else { 1e-3 }
}

/// The time of the instance, from its FMU state (works in every state and interface).
#[track_caller]
pub fn time_of(inst: &Instance) -> f64 {
    let bytes = state_bytes(inst);
    let json: serde_json::Value = serde_json::from_slice(payload(&bytes)).expect("JSON payload");
    json["time"].as_f64().expect("a time")
}

/// Drives an initialized instance of either interface: CS by fmi2DoStep,
/// ME by explicit Euler steps on the FMU's own derivatives (handling the
/// events it asks for). The tunable parameters are set in event mode (ME).
pub struct Driver<'a> {
    pub inst: &'a Instance,
    pub me: bool,
    pub t: f64,
}

impl<'a> Driver<'a> {
    /// An instance initialized at t = 0 (CS: StepComplete; ME: continuous-time mode).
    pub fn start(inst: &'a Instance, me: bool, stop: Option<f64>) -> Self {
        assert_eq!(inst.setup_experiment(0.0, stop), OK);
        assert_eq!(inst.enter_initialization_mode(), OK);
        assert_eq!(inst.exit_initialization_mode(), OK, "{:?}", inst.log.errors());
        if me {
            assert_eq!(inst.enter_continuous_time_mode(), OK);
        }
        Self { inst, me, t: 0.0 }
    }

    /// Continue an instance that is at time t (after a restore).
    pub fn at(inst: &'a Instance, me: bool) -> Self {
        Self { inst, me, t: time_of(inst) }
    }

    pub fn set_inputs(&self, k: usize) {
        let (vrs, u) = inputs_at(self.inst.fmu, k, 0.3);
        assert_eq!(self.inst.set_real(&vrs, &u), OK, "{:?}", self.inst.log.errors());
    }

    /// Set a tunable parameter between steps.
    pub fn set_tunable(&self, vr: Vr, value: f64) {
        if self.me {
            assert_eq!(self.inst.enter_event_mode(), OK);
        }
        assert_eq!(self.inst.set_real(&[vr], &[value]), OK, "{:?}", self.inst.log.errors());
        if self.me {
            self.event_iteration();
            assert_eq!(self.inst.enter_continuous_time_mode(), OK);
        }
    }

    fn event_iteration(&self) {
        for _ in 0..100 {
            let (s, info) = self.inst.new_discrete_states();
            assert_eq!(s, OK, "{:?}", self.inst.log.errors());
            if info.new_discrete_states_needed == FALSE {
                return;
            }
        }
        panic!("the event iteration does not end");
    }

    pub fn step(&mut self, h: f64) {
        let inst = self.inst;
        if self.me {
            let nx = inst.fmu.md.states.len();
            let (s, x) = inst.get_continuous_states(nx);
            assert_eq!(s, OK);
            let (s, dx) = inst.get_derivatives(nx);
            assert_eq!(s, OK);
            self.t += h;
            assert_eq!(inst.set_time(self.t), OK);
            let next: Vec<f64> = x.iter().zip(&dx).map(|(x, d)| x + h * d).collect();
            assert_eq!(inst.set_continuous_states(&next), OK);
            let (s, event, _) = inst.completed_integrator_step(true);
            assert_eq!(s, OK, "{:?}", inst.log.errors());
            if event == TRUE {
                assert_eq!(inst.enter_event_mode(), OK);
                self.event_iteration();
                assert_eq!(inst.enter_continuous_time_mode(), OK);
            }
        } else {
            assert_eq!(inst.do_step(self.t, h), OK, "step from {}: {:?}", self.t, inst.log.errors());
            self.t += h;
        }
    }
}

/// The tunable Real parameters and two values for each, within their ranges.
fn tunables(fmu: &Fmu) -> Vec<(Vr, f64, f64)> {
    let md = &fmu.md;
    md.select(|v| v.ty == Ty::Real && v.causality == "parameter" && v.variability == "tunable")
        .iter()
        .map(|v| (v.vr, md.valid_value(v, 2.0), md.valid_value(v, -1.0)))
        .collect()
}

/// Bring an initialized instance to t1: 40 steps with changing inputs, the
/// first tunable parameter changed after 10 steps and the last after 25.
fn prepare(inst: &Instance, me: bool) -> f64 {
    let mut d = Driver::start(inst, me, None);
    let tun = tunables(inst.fmu);
    for k in 0..40 {
        if k == 10 {
            if let Some((vr, a, _)) = tun.first() {
                d.set_tunable(*vr, *a);
            }
        }
        if k == 25 {
            if let Some((vr, a, _)) = tun.last() {
                d.set_tunable(*vr, *a);
            }
        }
        d.set_inputs(k);
        d.step(step_size(k));
    }
    assert_eq!(time_of(inst).to_bits(), d.t.to_bits());
    d.t
}

/// One record: every variable's value and the time, as bits.
fn record(inst: &Instance) -> Vec<u64> {
    let mut r: Vec<u64> = all_values(inst).expect("readable").into_iter().map(|(_, b)| b).collect();
    r.push(time_of(inst).to_bits());
    r
}

/// A continuation of `n` steps from the instance's time. Each step records
/// before touching anything, sets the inputs only on even steps, changes
/// tunable parameters at steps 8 and 15 (a restore must undo that).
fn continuation(inst: &Instance, me: bool, n: usize) -> Vec<Vec<u64>> {
    let mut d = Driver::at(inst, me);
    let tun = tunables(inst.fmu);
    let mut trace = Vec::with_capacity(n + 1);
    for k in 0..n {
        trace.push(record(inst));
        if k % 2 == 0 {
            d.set_inputs(100 + k);
        }
        if k == 8 {
            if let Some((vr, _, b)) = tun.first() {
                d.set_tunable(*vr, *b);
            }
        }
        if k == 15 {
            if let Some((vr, _, b)) = tun.last() {
                d.set_tunable(*vr, *b);
            }
        }
        d.step(step_size(k + 1));
    }
    trace.push(record(inst));
    trace
}

fn initialized(fmu: &'static Fmu, me: bool, name: &str) -> Instance {
    let inst = fmu.instance(me, name);
    Driver::start(&inst, me, None);
    inst
}

pub fn set_fmu_state_gives_a_bit_identical_continuation(fmu: &'static Fmu) {
    for me in fmu.kinds() {
        let a = fmu.instance(me, "a");
        let t1 = prepare(&a, me);
        let state = a.new_fmu_state();
        let first = continuation(&a, me, N);
        assert_ne!(first[0], first[N], "{}: the continuation changes something", fmu.spec.name);

        // The same instance, twice (a state stays valid after fmi2SetFMUstate).
        for round in 0..2 {
            assert_eq!(a.set_fmu_state(state), OK, "{:?}", a.log.errors());
            assert_eq!(time_of(&a).to_bits(), t1.to_bits(), "time after restore, round {round}");
            assert!(
                continuation(&a, me, N) == first,
                "{}: continuation after restore differs ({round})",
                fmu.spec.name
            );
        }
        // A fresh, initialized and stepped instance.
        let b = initialized(fmu, me, "b");
        Driver::at(&b, me).step(0.01);
        assert_eq!(b.set_fmu_state(state), OK, "{:?}", b.log.errors());
        assert!(continuation(&b, me, N) == first, "{}: continuation in another instance differs", fmu.spec.name);

        // One initialized with other parameters and a stop time before the
        // continuation ends: the restore brings parameters and stopTime (none).
        let c = fmu.instance(me, "c");
        for (vr, _, b) in tunables(fmu) {
            assert_eq!(c.set_real(&[vr], &[b]), OK);
        }
        Driver::start(&c, me, Some(0.01));
        assert_eq!(c.set_fmu_state(state), OK, "{:?}", c.log.errors());
        assert!(continuation(&c, me, N) == first, "{}: continuation with other parameters differs", fmu.spec.name);

        // One only instantiated: the restore also brings the state machine along.
        let d = fmu.instance(me, "d");
        assert_eq!(d.set_fmu_state(state), OK, "{:?}", d.log.errors());
        assert!(continuation(&d, me, N) == first, "{}: continuation in a new instance differs", fmu.spec.name);

        for inst in [&a, &b, &c, &d] {
            assert!(inst.log.errors().is_empty(), "{:?}", inst.log.errors());
        }
        let mut state = state;
        assert_eq!(d.free_fmu_state(&mut state), OK);
    }
}

pub fn fmu_state_of_each_phase_restores_that_phase(fmu: &'static Fmu) {
    let md = &fmu.md;
    let param = md.select(|v| v.ty == Ty::Real && v.causality == "parameter" && v.variability != "constant");
    let input = picks(fmu).input;
    for me in fmu.kinds() {
        let running = if me { St::EventMode } else { St::StepComplete };
        // Instantiated, with a parameter set: setupExperiment is allowed again.
        let a = fmu.instance(me, "phases");
        let p = param.first().map(|v| (v.vr, md.valid_value(v, 2.0)));
        if let Some((vr, x)) = p {
            assert_eq!(a.set_real(&[vr], &[x]), OK);
        }
        let instantiated = a.new_fmu_state();
        assert_eq!(a.enter_initialization_mode(), OK);
        if let Some(u) = input {
            assert_eq!(a.set_real(&[u], &[0.02]), OK);
        }
        let init_mode = a.new_fmu_state();
        assert_eq!(a.exit_initialization_mode(), OK);
        assert_eq!(a.terminate(), OK);
        let terminated = a.new_fmu_state();
        let y_terminated = all_values(&a);

        let (b, _) = reach(fmu, me, running);
        assert_eq!(b.set_fmu_state(instantiated), OK, "{:?}", b.log.errors());
        assert_eq!(b.exit_initialization_mode(), ERROR, "exit in the restored Instantiated state");
        b.log.assert_error(&["fmi2ExitInitializationMode: not allowed in state Instantiated"]);

        let (b, _) = reach(fmu, me, running);
        assert_eq!(b.set_fmu_state(instantiated), OK);
        assert_eq!(b.setup_experiment(0.0, None), OK, "{:?}", b.log.errors());
        assert_eq!(b.enter_initialization_mode(), OK);
        if let Some((vr, x)) = p {
            assert_eq!(b.real(&[vr]), [x]);
        }

        let (b, _) = reach(fmu, me, running);
        assert_eq!(b.set_fmu_state(init_mode), OK);
        if let Some(u) = input {
            assert_eq!(b.real(&[u]), [0.02]);
        }
        assert_eq!(b.exit_initialization_mode(), OK, "{:?}", b.log.errors());

        let (b, _) = reach(fmu, me, running);
        assert_eq!(b.set_fmu_state(terminated), OK);
        assert_eq!(all_values(&b), y_terminated);
        assert_eq!(b.terminate(), ERROR, "fmi2Terminate in the restored Terminated state");
        b.log.assert_error(&["fmi2Terminate: not allowed in state Terminated"]);

        for mut s in [instantiated, init_mode, terminated] {
            assert_eq!(a.free_fmu_state(&mut s), OK);
        }
    }
}

pub fn get_overwrites_in_place_free_nulls_and_null_is_refused(fmu: &'static Fmu) {
    for me in fmu.kinds() {
        let a = fmu.instance(me, "pointers");
        prepare(&a, me);
        let mut state: FmuState = null_mut();
        assert_eq!(a.get_fmu_state(&mut state), OK);
        assert!(!state.is_null());
        let first = state;
        let bytes_t1 = a.serialize_fmu_state(state);

        // Step on, take the state again into the same pointer: overwritten in place.
        let trace = continuation(&a, me, 10);
        let t2 = time_of(&a);
        let y2 = trace.last().unwrap().clone();
        assert_eq!(a.get_fmu_state(&mut state), OK);
        assert_eq!(state, first, "fmi2GetFMUstate with *FMUstate non-NULL must reuse the state");
        assert_ne!(a.serialize_fmu_state(state), bytes_t1, "the state was not overwritten");
        continuation(&a, me, 5);
        assert_eq!(a.set_fmu_state(state), OK);
        assert_eq!(time_of(&a).to_bits(), t2.to_bits());
        assert_eq!(record(&a), y2, "the overwritten state restores t2");

        // fmi2FreeFMUstate sets the pointer to NULL; freeing NULL is fine.
        assert_eq!(a.free_fmu_state(&mut state), OK);
        assert!(state.is_null(), "fmi2FreeFMUstate must set *FMUstate to NULL");
        assert_eq!(a.free_fmu_state(&mut state), OK, "fmi2FreeFMUstate of NULL");
        assert!(state.is_null());
        // Still running, nothing logged as an error.
        Driver::at(&a, me).step(1e-3);
        assert!(a.log.errors().is_empty(), "{:?}", a.log.errors());

        // fmi2SetFMUstate(NULL) is an error, the instance goes to Error, nothing else changes.
        let (b, _) = reach(fmu, me, if me { St::EventMode } else { St::StepComplete });
        refused(&b, "fmi2SetFMUstate(NULL)", &["fmi2SetFMUstate", "NULL"], |c| unsafe {
            (fmu.fmi.set_fmu_state)(c, null_mut())
        });
    }
}

pub fn set_fmu_state_recovers_from_an_error(fmu: &'static Fmu) {
    let input = picks(fmu).input;
    for me in fmu.kinds() {
        let a = fmu.instance(me, "recovery");
        prepare(&a, me);
        let mut state = a.new_fmu_state();
        let reference = continuation(&a, me, N);

        // A refused call: the instance is in Error and refuses to go on.
        assert_eq!(a.set_fmu_state(state), OK);
        assert_eq!(a.get_real(&[unknown_vr(fmu)]).0, ERROR);
        if let Some(u) = input {
            assert_eq!(a.set_real(&[u], &[f64::NAN]), ERROR);
        }
        assert_eq!(a.terminate(), ERROR);
        a.log.assert_error(&["fmi2Terminate: not allowed in state Error"]);
        // fmi2SetFMUstate brings it back, stepping identically.
        assert_eq!(a.set_fmu_state(state), OK, "{:?}", a.log.errors());
        assert!(continuation(&a, me, N) == reference, "{}: continuation after recovery differs", fmu.spec.name);

        // fmi2Reset from Error (Instantiated, defaults), then the state.
        assert_eq!(a.enter_initialization_mode(), ERROR);
        assert_eq!(a.reset(), OK);
        assert_eq!(a.set_fmu_state(state), OK);
        assert!(continuation(&a, me, N) == reference, "{}: after fmi2Reset and restore", fmu.spec.name);

        // A state taken in the Error state restores the Error state.
        assert_eq!(a.enter_initialization_mode(), ERROR);
        let mut in_error = a.new_fmu_state();
        let b = initialized(fmu, me, "recovery b");
        assert_eq!(b.set_fmu_state(in_error), OK);
        assert_eq!(b.terminate(), ERROR);
        b.log.assert_error(&["fmi2Terminate: not allowed in state Error"]);
        assert_eq!(b.set_fmu_state(state), OK);
        assert!(continuation(&b, me, N) == reference);

        assert_eq!(a.free_fmu_state(&mut in_error), OK);
        assert_eq!(a.free_fmu_state(&mut state), OK);
    }
}

/// The fields of a serialized state (fmi-core/src/fmu_state.rs: magic, u16
/// version, u16 + GUID, u32 + payload, CRC-32 of the rest; little-endian).
#[derive(Clone, Debug, PartialEq)]
pub struct Parts {
    pub magic: [u8; 8],
    pub version: u16,
    pub guid: Vec<u8>,
    pub payload: Vec<u8>,
}

impl Parts {
    /// Parse well-formed bytes, checking lengths and the CRC.
    #[track_caller]
    pub fn parse(bytes: &[u8]) -> Self {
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
    pub fn encode(&self) -> Vec<u8> {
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

    /// Offsets of the fields: (GUID, payload length, payload, CRC).
    pub fn offsets(&self) -> (usize, usize, usize, usize) {
        let g = 12;
        let pl = g + self.guid.len();
        let p = pl + 4;
        (g, pl, p, p + self.payload.len())
    }
}

pub fn serialized_state_round_trips_bit_identically(fmu: &'static Fmu) {
    for me in fmu.kinds() {
        let a = fmu.instance(me, "serialize");
        let t1 = prepare(&a, me);
        let mut state = a.new_fmu_state();
        let reference = continuation(&a, me, N);

        let (s, size) = a.serialized_fmu_state_size(state);
        assert_eq!(s, OK);
        let bytes = a.serialize_fmu_state(state);
        assert_eq!(bytes.len(), size);
        assert_eq!(a.serialize_fmu_state(state), bytes, "serializing twice gives the same bytes");

        // The documented layout.
        let parts = Parts::parse(&bytes);
        assert_eq!(&parts.magic, b"FMI2STAT");
        assert_eq!(parts.version, 1);
        assert_eq!(parts.guid, fmu.md.guid.as_bytes());
        let json: serde_json::Value = serde_json::from_slice(&parts.payload).expect("JSON payload");
        assert_eq!(json["time"].as_f64().map(f64::to_bits), Some(t1.to_bits()), "{json}");
        let running = if me { "ContinuousTimeMode" } else { "StepComplete" };
        assert_eq!(json["state"], running, "{json}");
        assert_eq!(parts.encode(), bytes, "the test's encoder reproduces the FMU's bytes");

        // A bigger buffer: the state is written at its start, the rest is untouched.
        let mut big = vec![0xA5_u8; size + 100];
        assert_eq!(a.serialize_fmu_state_into(state, &mut big), OK);
        assert_eq!(&big[..size], &bytes[..]);
        assert!(big[size..].iter().all(|&b| b == 0xA5), "bytes past the state were written");

        // Deserialize in this and in another instance, into a new state.
        let b = initialized(fmu, me, "deserialize");
        for inst in [&a, &b] {
            let mut restored: FmuState = null_mut();
            assert_eq!(inst.deserialize_fmu_state(&bytes, &mut restored), OK, "{:?}", inst.log.errors());
            assert!(!restored.is_null());
            assert_ne!(restored, state);
            assert_eq!(inst.serialize_fmu_state(restored), bytes, "re-serializing a deserialized state");
            assert_eq!(inst.set_fmu_state(restored), OK);
            assert!(continuation(inst, me, N) == reference, "{}: continuation from bytes differs", fmu.spec.name);
            assert_eq!(inst.free_fmu_state(&mut restored), OK);
        }

        // Into an existing state: reused in place, its content replaced.
        let mut existing = b.new_fmu_state();
        let before = existing;
        assert_eq!(b.deserialize_fmu_state(&bytes, &mut existing), OK);
        assert_eq!(existing, before, "fmi2DeSerializeFMUstate with *FMUstate non-NULL must reuse the state");
        assert_eq!(b.serialize_fmu_state(existing), bytes);
        assert_eq!(b.set_fmu_state(existing), OK);
        assert!(continuation(&b, me, N) == reference);
        assert!(a.log.errors().is_empty() && b.log.errors().is_empty(), "{:?} {:?}", a.log.errors(), b.log.errors());

        // A buffer too small, or empty: fmi2Error, nothing written, nothing changed.
        for n in [size - 1, 1, 0] {
            let (c, _) = reach(fmu, me, St::InitializationMode);
            let mut small = vec![0xA5_u8; n];
            refused(&c, &format!("buffer of {n}"), &["fmi2SerializeFMUstate", "too small"], |c| unsafe {
                (fmu.fmi.serialize_fmu_state)(c, state, small.as_mut_ptr().cast(), n)
            });
            assert!(small.iter().all(|&b| b == 0xA5), "a refused fmi2SerializeFMUstate wrote into the buffer");
        }
        assert_eq!(b.free_fmu_state(&mut existing), OK);
        assert_eq!(a.free_fmu_state(&mut state), OK);
    }
}

/// An instance with a good state and an older one used as the "previous"
/// *FMUstate of fmi2DeSerializeFMUstate.
struct Target {
    inst: Instance,
    me: bool,
    good: FmuState,
    seen: Snapshot,
    previous: FmuState,
    previous_bytes: Vec<u8>,
    checked: usize,
}

impl Target {
    fn new(fmu: &'static Fmu, me: bool) -> Self {
        let inst = fmu.instance(me, "corrupted");
        let mut d = Driver::start(&inst, me, None);
        d.set_inputs(0);
        d.step(1e-3);
        let previous = inst.new_fmu_state();
        let previous_bytes = inst.serialize_fmu_state(previous);
        assert_eq!(inst.reset(), OK);
        prepare(&inst, me);
        let good = inst.new_fmu_state();
        let seen = snapshot(&inst);
        Self { inst, me, good, seen, previous, previous_bytes, checked: 0 }
    }

    /// `bad` must be refused with a reason containing one of `words`, into a
    /// NULL and into the previous state, leaving both and the instance (apart
    /// from its Error state) untouched; a good state then recovers it.
    #[track_caller]
    fn refused(&mut self, bad: &[u8], words: &[&str], what: &str) {
        let inst = &self.inst;
        let name = inst.fmu.spec.name;
        for into_previous in [false, true] {
            let mut s: FmuState = if into_previous { self.previous } else { null_mut() };
            inst.log.clear();
            let status = inst.deserialize_fmu_state(bad, &mut s);
            assert_eq!(
                status,
                ERROR,
                "{name}: {what} (into {}) accepted",
                if into_previous { "a state" } else { "NULL" }
            );
            let errors = inst.log.errors();
            assert!(
                errors.iter().any(|m| m.contains("fmi2DeSerializeFMUstate") && words.iter().any(|w| m.contains(w))),
                "{name}: {what}: no logged error contains any of {words:?}; errors: {errors:?}"
            );
            if into_previous {
                assert_eq!(s, self.previous, "{what}: *FMUstate changed");
                assert_eq!(inst.serialize_fmu_state(s), self.previous_bytes, "{what}: the previous state changed");
            } else {
                assert!(s.is_null(), "{what}: *FMUstate was written");
            }
            let now = snapshot(inst);
            assert_eq!(now.state, "Error", "{name}: {what}");
            assert!(
                now.rest == self.seen.rest && now.values == self.seen.values,
                "{name}: {what}: the instance changed"
            );
            // A good state brings it back.
            assert_eq!(inst.set_fmu_state(self.good), OK, "{what}: {:?}", inst.log.errors());
        }
        self.checked += 1;
    }

    /// Finally the instance still steps exactly like a fresh restore.
    fn finish(mut self) -> usize {
        let here = continuation(&self.inst, self.me, N);
        let other = self.inst.fmu.instance(self.me, "other");
        assert_eq!(other.set_fmu_state(self.good), OK);
        assert!(continuation(&other, self.me, N) == here, "the instance differs after all the refusals");
        assert_eq!(self.inst.free_fmu_state(&mut self.good), OK);
        assert_eq!(self.inst.free_fmu_state(&mut self.previous), OK);
        self.checked
    }
}

/// A small deterministic generator (xorshift64*), for the random-bytes cases.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next() as u8).collect()
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

pub fn corrupted_bytes_are_refused_and_change_nothing(fmu: &'static Fmu) {
    for me in fmu.kinds() {
        let mut target = Target::new(fmu, me);
        let bytes = target.inst.serialize_fmu_state(target.good);
        let parts = Parts::parse(&bytes);
        let (g, pl, p, crc) = parts.offsets();
        let n = bytes.len();

        // Every byte flipped, all bits or the lowest one.
        for i in 0..n {
            let words: &[&str] = match i {
                _ if i < 8 => &["magic"],
                _ if i < g - 2 => &["version"],
                _ if i < pl => &["GUID"],
                _ if i < p => &["truncated", "unexpected bytes"],
                _ => &["checksum"],
            };
            assert!(i < crc + 4);
            for mask in [0xFF_u8, 0x01] {
                let mut bad = bytes.clone();
                bad[i] ^= mask;
                target.refused(&bad, words, &format!("byte {i} of {n} xor {mask:#04x}"));
            }
        }
        // Truncated to every length (0 included).
        for len in 0..n {
            target.refused(&bytes[..len], &["truncated"], &format!("truncation to {len} of {n} bytes"));
        }
        // Bytes appended.
        for extra in [&[0_u8][..], &[0xFF], &[1, 2, 3, 4], &bytes[..]] {
            let mut bad = bytes.clone();
            bad.extend_from_slice(extra);
            target.refused(&bad, &["unexpected bytes"], &format!("{} bytes appended", extra.len()));
        }
        // Another format version, GUID or magic, with a valid CRC.
        for version in [0_u16, 2, 0x0100, u16::MAX] {
            let bad = Parts { version, ..parts.clone() }.encode();
            target.refused(&bad, &["version"], &format!("version {version}"));
        }
        let mut same_len = parts.guid.clone();
        same_len[1] = if same_len[1] == b'0' { b'1' } else { b'0' };
        for other in [same_len, b"{00000000-0000-0000-0000-000000000000}".to_vec(), b"{x}".to_vec(), Vec::new()] {
            let bad = Parts { guid: other.clone(), ..parts.clone() }.encode();
            target.refused(&bad, &["GUID"], &format!("GUID {:?}", String::from_utf8_lossy(&other)));
        }
        let mut bad = bytes.clone();
        bad[g - 2..g].copy_from_slice(&u16::MAX.to_le_bytes());
        target.refused(&bad, &["GUID"], "GUID length 65535");
        for magic in [*b"FMI2STAU", *b"fmi2stat", *b"FMI3STAT", [0; 8]] {
            let bad = Parts { magic, ..parts.clone() }.encode();
            target.refused(&bad, &["magic"], &format!("magic {:?}", String::from_utf8_lossy(&magic)));
        }
        // A payload length that disagrees with the data, with the CRC recomputed.
        for delta in [-1_i64, 1, -(parts.payload.len() as i64), 1 << 20] {
            let mut bad = bytes.clone();
            let len = (parts.payload.len() as i64 + delta) as u32;
            bad[pl..p].copy_from_slice(&len.to_le_bytes());
            let crc = crc32fast::hash(&bad[..n - 4]);
            bad[n - 4..].copy_from_slice(&crc.to_le_bytes());
            target.refused(&bad, &["truncated", "unexpected bytes"], &format!("payload length {len}"));
        }
        // The CRC wrong in any bit.
        for bit in 0..32 {
            let mut bad = bytes.clone();
            let crc = u32::from_le_bytes(bad[n - 4..].try_into().unwrap()) ^ (1 << bit);
            bad[n - 4..].copy_from_slice(&crc.to_le_bytes());
            target.refused(&bad, &["checksum"], &format!("CRC bit {bit} flipped"));
        }
        let mut bad = bytes.clone();
        let crc = crc32fast::hash(&bad[p..n - 4]);
        bad[n - 4..].copy_from_slice(&crc.to_le_bytes());
        target.refused(&bad, &["checksum"], "CRC of the payload only");
        // A NULL buffer of size 0.
        {
            let inst = &target.inst;
            let mut s: FmuState = null_mut();
            // SAFETY: size 0: nothing is read.
            let status = unsafe { (fmu.fmi.deserialize_fmu_state)(inst.raw(), std::ptr::null(), 0, &mut s) };
            assert_eq!(status, ERROR, "NULL buffer of size 0");
            assert!(s.is_null());
            inst.log.assert_error(&["fmi2DeSerializeFMUstate", "truncated"]);
            assert_eq!(inst.set_fmu_state(target.good), OK);
        }
        // Random bytes; random bytes behind a valid header; a random or cut payload with a valid CRC.
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        for k in 0..200 {
            let len = rng.below(2 * n);
            target.refused(&rng.bytes(len), &["magic", "truncated"], &format!("random bytes #{k} ({len})"));
        }
        for k in 0..100 {
            let mut bad = bytes[..p].to_vec();
            let len = rng.below(n);
            bad.extend(rng.bytes(len));
            let words = ["truncated", "unexpected bytes", "checksum"];
            target.refused(&bad, &words, &format!("valid header, random tail #{k} ({len})"));
        }
        for k in 0..100 {
            let len = rng.below(parts.payload.len());
            let payload = if k % 2 == 0 { rng.bytes(len) } else { parts.payload[..len].to_vec() };
            let bad = Parts { payload, ..parts.clone() }.encode();
            target.refused(&bad, &["decode"], &format!("payload #{k} with a valid CRC"));
        }
        // A state machine position no instance of the kind can be in, and Fatal.
        let other_kind = if me { "StepComplete" } else { "EventMode" };
        for st in [other_kind, "Fatal"] {
            let mut json: serde_json::Value = serde_json::from_slice(&parts.payload).unwrap();
            json["state"] = st.into();
            let bad = Parts { payload: serde_json::to_vec(&json).unwrap(), ..parts.clone() }.encode();
            target.refused(&bad, &["inconsistent"], &format!("state {st}"));
        }
        let checked = target.finish();
        assert!(checked > 2 * n + n + 400, "{checked} cases");
    }
}

pub fn states_of_another_fmu_or_kind_are_refused(fmu: &'static Fmu) {
    for me in fmu.kinds() {
        let mut target = Target::new(fmu, me);
        // Bytes serialized by every other FMU of the workspace.
        for other in FMUS.iter().map(|s| by_name(s.name)).filter(|o| o.md.guid != fmu.md.guid) {
            for other_me in other.kinds() {
                let (inst, _) = reach(other, other_me, if other_me { St::EventMode } else { St::StepComplete });
                let bytes = state_bytes(&inst);
                target.refused(&bytes, &["GUID"], &format!("a state of {}", other.spec.name));
                // Its payload under this FMU's GUID (a valid CRC): the model data does not decode.
                let mut parts = Parts::parse(&bytes);
                parts.guid = fmu.md.guid.as_bytes().to_vec();
                target.refused(
                    &parts.encode(),
                    &["decode", "inconsistent", "invalid"],
                    &format!("{}'s payload", other.spec.name),
                );
            }
        }
        // A state of the other interface of this FMU.
        if fmu.has(!me) {
            let (inst, _) = reach(fmu, !me, if me { St::StepComplete } else { St::EventMode });
            let bytes = state_bytes(&inst);
            let mut s: FmuState = null_mut();
            let t = &target.inst;
            // Either step may refuse it; restoring it must not happen.
            if t.deserialize_fmu_state(&bytes, &mut s) == OK {
                let before = snapshot(t);
                assert_eq!(
                    t.set_fmu_state(s),
                    ERROR,
                    "{} state restored into a {} instance",
                    kind_name(!me),
                    kind_name(me)
                );
                t.log.assert_error(&["fmi2SetFMUstate"]);
                let after = snapshot(t);
                assert_eq!((after.rest, after.values), (before.rest, before.values));
                assert_eq!(t.free_fmu_state(&mut s), OK);
                assert_eq!(t.set_fmu_state(target.good), OK);
            } else {
                assert!(s.is_null());
                t.log.assert_error(&["fmi2DeSerializeFMUstate"]);
                assert_eq!(t.set_fmu_state(target.good), OK);
            }
        }
        target.finish();
    }
}

/// Every FMU state the FMU hands out restores, also after a legal but
/// extreme input (each real input at ±f64::MAX, one at a time and all at
/// once, set in initialization mode): an output may overflow at
/// initialization, and the state holds the overflowed value. fmi2SetFMUstate
/// and the serialized bytes give an instance with every value bit-identical,
/// and the bytes serialize again to themselves.
pub fn a_state_after_an_extreme_input_restores(fmu: &'static Fmu) {
    let inputs: Vec<Vr> = fmu.md.real_inputs().iter().map(|v| v.vr).collect();
    let mut cases: Vec<Vec<(Vr, f64)>> = Vec::new();
    for &vr in &inputs {
        cases.push(vec![(vr, f64::MAX)]);
        cases.push(vec![(vr, -f64::MAX)]);
    }
    cases.push(inputs.iter().map(|&vr| (vr, f64::MAX)).collect());
    cases.push(inputs.iter().enumerate().map(|(i, &vr)| (vr, if i % 2 == 0 { f64::MAX } else { -f64::MAX })).collect());
    let mut non_finite = 0;
    for me in fmu.kinds() {
        for case in &cases {
            let what = format!("{} {}: {case:?}", fmu.spec.name, kind_name(me));
            let inst = fmu.instance(me, "extreme");
            assert_eq!(inst.setup_experiment(0.0, None), OK);
            assert_eq!(inst.enter_initialization_mode(), OK);
            let (vrs, u): (Vec<Vr>, Vec<f64>) = case.iter().copied().unzip();
            assert_eq!(inst.set_real(&vrs, &u), OK, "{what}: finite, so accepted: {:?}", inst.log.errors());
            if inst.exit_initialization_mode() != OK {
                // Refused with a reason is fine; the refused instance is not the subject.
                inst.log.assert_error(&["fmi2ExitInitializationMode"]);
                continue;
            }
            let values = all_values(&inst).expect("readable after initialization");
            non_finite += usize::from(values.iter().any(|(_, b)| !f64::from_bits(*b).is_finite()));
            let mut state = inst.new_fmu_state();
            assert_eq!(inst.set_fmu_state(state), OK, "{what}: its own state: {:?}", inst.log.errors());
            assert_eq!(all_values(&inst), Some(values.clone()), "{what}: values after fmi2SetFMUstate");
            if fmu.can_serialize() {
                let bytes = inst.serialize_fmu_state(state);
                let other = fmu.instance(me, "extreme copy");
                let mut copy: FmuState = null_mut();
                assert_eq!(other.deserialize_fmu_state(&bytes, &mut copy), OK, "{what}: {:?}", other.log.errors());
                assert_eq!(other.serialize_fmu_state(copy), bytes, "{what}: re-serialized");
                assert_eq!(other.set_fmu_state(copy), OK, "{what}: its bytes: {:?}", other.log.errors());
                assert_eq!(all_values(&other), Some(values), "{what}: values after the bytes restored");
                assert_eq!(other.free_fmu_state(&mut copy), OK);
            }
            assert_eq!(inst.free_fmu_state(&mut state), OK);
        }
    }
    eprintln!("{}: {non_finite} of the initialized extreme cases read a non-finite value", fmu.spec.name);
}
