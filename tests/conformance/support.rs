//! Helpers every conformance test uses: bringing an instance of any FMU to
//! any state of the standard's state machines, the whole state of an
//! instance (to show that a refused call changed nothing), and valid
//! arguments for every function, all derived from the FMU's XML.
#![allow(dead_code)]

use crate::common::*;
use crate::harness::{Fmu, Instance};
use crate::spec::{F, St, Ty, Var};
use std::ffi::c_char;
use std::ptr::{null, null_mut};

pub fn kind_name(me: bool) -> &'static str {
    if me { "Model Exchange" } else { "Co-Simulation" }
}

/// A value reference no variable of the FMU has.
pub fn unknown_vr(fmu: &Fmu) -> Vr {
    fmu.md.vars.iter().map(|v| v.vr).max().unwrap_or(0) + 977
}

/// Continuous-state values for fmi2SetContinuousStates: small, non-zero.
pub fn some_states(fmu: &Fmu, k: f64) -> Vec<f64> {
    (0..fmu.md.states.len()).map(|i| k * 1e-3 * (i as f64 + 1.0) * if i % 2 == 0 { 1.0 } else { -1.0 }).collect()
}

/// An instance of `fmu` of the kind in state `st`, with its first continuous
/// input moved off its start value (so that stepped outputs are not all
/// trivial), and its time.
pub fn reach(fmu: &'static Fmu, me: bool, st: St) -> (Instance, f64) {
    let inst = fmu.instance(me, "conformance");
    if let Some(u) = fmu.md.real_inputs().first() {
        assert_eq!(inst.set_real(&[u.vr], &[fmu.md.valid_value(u, 2.0)]), OK, "{:?}", inst.log.errors());
    }
    let stop = if st == St::StepFailed { Some(2e-3) } else { Some(10.0) };
    let mut time = 0.0;
    if st == St::Instantiated {
        return (inst, time);
    }
    assert_eq!(inst.setup_experiment(0.0, stop), OK);
    assert_eq!(inst.enter_initialization_mode(), OK, "{:?}", inst.log.errors());
    if st == St::InitializationMode {
        return (inst, time);
    }
    assert_eq!(inst.exit_initialization_mode(), OK, "{:?}", inst.log.records());
    if me {
        assert_eq!(inst.enter_continuous_time_mode(), OK);
        assert_eq!(inst.set_continuous_states(&some_states(fmu, 1.0)), OK, "{:?}", inst.log.errors());
        assert_eq!(inst.set_time(1e-3), OK);
        assert_eq!(inst.completed_integrator_step(true).0, OK);
        time = 1e-3;
        if st != St::ContinuousTimeMode {
            assert_eq!(inst.enter_event_mode(), OK);
        }
    } else if st == St::StepFailed {
        assert_eq!(inst.do_step(0.0, 1e-2), DISCARD);
        time = 2e-3;
    } else {
        assert_eq!(inst.do_step(0.0, 1e-3), OK, "{:?}", inst.log.errors());
        time = 1e-3;
    }
    match st {
        St::Terminated => assert_eq!(inst.terminate(), OK),
        St::Error => {
            let (s, _) = inst.get_real(&[unknown_vr(fmu)]);
            assert_eq!(s, ERROR);
        }
        _ => {}
    }
    inst.log.clear();
    (inst, time)
}

// ---------------------------------------------------------------------------
// The whole state of an instance
// ---------------------------------------------------------------------------

/// The serialized bytes of `state`, or the failing status.
pub fn serialize(inst: &Instance, state: FmuState) -> Result<Vec<u8>, i32> {
    let (s, size) = inst.serialized_fmu_state_size(state);
    if s != OK {
        return Err(s);
    }
    let mut bytes = vec![0_u8; size];
    let s = inst.serialize_fmu_state_into(state, &mut bytes);
    if s != OK {
        return Err(s);
    }
    Ok(bytes)
}

/// Everything fmi2GetFMUstate captures of the instance now, serialized.
#[track_caller]
pub fn state_bytes(inst: &Instance) -> Vec<u8> {
    let mut state: FmuState = null_mut();
    assert_eq!(inst.get_fmu_state(&mut state), OK, "fmi2GetFMUstate for a snapshot: {:?}", inst.log.records());
    let bytes = serialize(inst, state).unwrap_or_else(|s| panic!("serializing a snapshot: status {s}"));
    assert_eq!(inst.free_fmu_state(&mut state), OK, "fmi2FreeFMUstate of a snapshot");
    bytes
}

/// The payload of serialized FMU-state bytes (the layout of
/// fmi-core/src/fmu_state.rs: magic `FMI2STAT`, u16 version, u16 GUID length
/// and GUID, u32 payload length and payload, CRC-32; little-endian).
#[track_caller]
pub fn payload(bytes: &[u8]) -> &[u8] {
    assert!(bytes.len() >= 16 && &bytes[..8] == b"FMI2STAT", "not serialized FMU-state bytes");
    let g = u16::from_le_bytes([bytes[10], bytes[11]]) as usize;
    let p = u32::from_le_bytes(bytes[12 + g..16 + g].try_into().unwrap()) as usize;
    &bytes[16 + g..16 + g + p]
}

/// The payload split into the state-machine position (`"state":"…"`) and the rest.
#[track_caller]
pub fn split_state(payload: &[u8]) -> (String, Vec<u8>) {
    let key = b"\"state\":\"";
    let i = payload.windows(key.len()).position(|w| w == key).expect("a \"state\" field") + key.len();
    let j = i + payload[i..].iter().position(|&b| b == b'"').expect("the state is a string");
    (String::from_utf8_lossy(&payload[i..j]).into_owned(), [&payload[..i], &payload[j..]].concat())
}

/// Re-encode serialized bytes with a new payload and a valid CRC.
pub fn with_payload(bytes: &[u8], new_payload: &[u8]) -> Vec<u8> {
    let g = u16::from_le_bytes([bytes[10], bytes[11]]) as usize;
    let mut out = bytes[..12 + g].to_vec();
    out.extend_from_slice(&(new_payload.len() as u32).to_le_bytes());
    out.extend_from_slice(new_payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// What can be seen of an instance: its state-machine position, the rest of
/// its FMU state (serialized) and the value of every variable (as bits),
/// where the state allows reading them.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    pub state: String,
    pub rest: Vec<u8>,
    pub values: Option<Vec<(String, u64)>>,
}

/// Every variable's value, read one type at a time (None in Instantiated,
/// where no getter is allowed).
pub fn all_values(inst: &Instance) -> Option<Vec<(String, u64)>> {
    let md = &inst.fmu.md;
    let mut out = Vec::new();
    for ty in [Ty::Real, Ty::Integer, Ty::Boolean, Ty::String] {
        let vars: Vec<&Var> = md.vars.iter().filter(|v| v.ty == ty).collect();
        if vars.is_empty() {
            continue;
        }
        let vrs: Vec<Vr> = vars.iter().map(|v| v.vr).collect();
        let (s, bits): (Status, Vec<u64>) = match ty {
            Ty::Real => {
                let (s, v) = inst.get_real(&vrs);
                (s, v.iter().map(|x| x.to_bits()).collect())
            }
            Ty::Integer => {
                let (s, v) = inst.get_integer(&vrs);
                (s, v.iter().map(|x| *x as u64).collect())
            }
            Ty::Boolean => {
                let (s, v) = inst.get_boolean(&vrs);
                (s, v.iter().map(|x| *x as u64).collect())
            }
            Ty::String => {
                let (s, v) = inst.get_string(&vrs);
                (s, v.iter().map(|x| x.as_ref().map_or(u64::MAX, |t| crc32fast::hash(t.as_bytes()).into())).collect())
            }
        };
        if s != OK {
            return None;
        }
        out.extend(vars.iter().map(|v| v.name.clone()).zip(bits));
    }
    Some(out)
}

/// The instance as seen from outside (see [`Snapshot`]). Reading the
/// values goes through the state machine, so take it only where a failed
/// read cannot change the state (it is skipped in Instantiated).
#[track_caller]
pub fn snapshot(inst: &Instance) -> Snapshot {
    let (state, rest) = split_state(payload(&state_bytes(inst)));
    let values = if state == "Instantiated" { None } else { all_values(inst) };
    Snapshot { state, rest, values }
}

/// Run `call` on `inst`, which must refuse it: fmi2Error, an error logged
/// containing every one of `words`, the state machine in Error and nothing
/// else changed (the FMU state and every variable's value as before).
#[track_caller]
pub fn refused(inst: &Instance, what: &str, words: &[&str], call: impl FnOnce(Component) -> Status) {
    let before = snapshot(inst);
    inst.log.clear();
    let status = call(inst.raw());
    let fmu = inst.fmu.spec.name;
    assert_eq!(status, ERROR, "{fmu}: {what}: accepted; log {:?}", inst.log.records());
    let errors = inst.log.errors();
    assert!(
        errors.iter().any(|m| words.iter().all(|w| m.contains(w))),
        "{fmu}: {what}: no logged error contains all of {words:?}; errors: {errors:?}"
    );
    let after = snapshot(inst);
    assert_eq!(after.state, "Error", "{fmu}: {what}: the instance is in {}, not Error", after.state);
    assert!(
        after.rest == before.rest,
        "{fmu}: {what}: the refused call changed the instance:\n  before {}\n  after  {}",
        String::from_utf8_lossy(&before.rest),
        String::from_utf8_lossy(&after.rest)
    );
    if let Some(values) = &before.values {
        assert_eq!(after.values.as_ref(), Some(values), "{fmu}: {what}: values changed");
    }
}

// ---------------------------------------------------------------------------
// Valid arguments for every function
// ---------------------------------------------------------------------------

/// A state of an instance of the kind (stepped), its serialized bytes, and
/// the helper instance that owns it.
pub struct Donor {
    pub inst: Instance,
    pub state: FmuState,
    pub bytes: Vec<u8>,
}

impl Donor {
    pub fn new(fmu: &'static Fmu, me: bool) -> Self {
        let (inst, _) = reach(fmu, me, if me { St::EventMode } else { St::StepComplete });
        let state = inst.new_fmu_state();
        let bytes = inst.serialize_fmu_state(state);
        Self { inst, state, bytes }
    }

    pub fn fresh_state(&self) -> FmuState {
        self.inst.new_fmu_state()
    }
}

impl Drop for Donor {
    fn drop(&mut self) {
        let _ = self.inst.free_fmu_state(&mut self.state);
    }
}

/// The value references a valid call uses: one variable of each kind the
/// function needs, or none (then the call is an empty one, n = 0).
pub struct Picks {
    pub real: Option<Vr>,
    pub integer: Option<Vr>,
    pub boolean: Option<Vr>,
    pub string: Option<Vr>,
    /// A continuous Real input: settable in every state fmi2SetReal is allowed in.
    pub input: Option<Vr>,
    pub input_value: f64,
    /// An output and a known it depends on (input or state), for directional derivatives.
    pub output: Option<Vr>,
    pub known: Option<Vr>,
    pub continuous_output: Option<Vr>,
}

pub fn picks(fmu: &Fmu) -> Picks {
    let md = &fmu.md;
    let first = |ty: Ty| md.vars.iter().find(|v| v.ty == ty).map(|v| v.vr);
    let input = md.real_inputs().first().map(|v| (v.vr, md.valid_value(v, 1.0)));
    let output = md.outputs.iter().copied().find(|vr| md.var(*vr).is_some_and(|v| v.ty == Ty::Real));
    let known = input.map(|(vr, _)| vr).or_else(|| md.states.first().copied());
    let continuous_output = md.real_outputs().iter().find(|v| v.variability == "continuous").map(|v| v.vr);
    Picks {
        real: first(Ty::Real),
        integer: first(Ty::Integer),
        boolean: first(Ty::Boolean),
        string: first(Ty::String),
        input: input.map(|(vr, _)| vr),
        input_value: input.map_or(0.0, |(_, x)| x),
        output,
        known,
        continuous_output,
    }
}

/// (pointer, n) of a one-element list, or (NULL, 0) for none.
fn one<T>(v: Option<&T>) -> (*const T, usize) {
    v.map_or((null(), 0), |x| (std::ptr::from_ref(x), 1))
}

/// Call `f` on `c` with arguments that are valid in every state where `f`
/// is allowed, so that only the state machine decides.
pub fn call_valid(fmu: &Fmu, f: F, c: Component, time: f64, donor: &Donor) -> Status {
    let fmi = &fmu.fmi;
    let p = picks(fmu);
    let cs = fmu.md.cs.as_ref();
    let nx = fmu.md.states.len();
    let ni = fmu.md.number_of_event_indicators;
    let mut r = vec![0.0_f64; nx.max(1)];
    let mut i = [0_i32; 1];
    let mut z = vec![0.0_f64; ni.max(1)];
    let mut strs = [null::<c_char>(); 1];
    let x = some_states(fmu, 1.0);
    let (real, nr) = one(p.real.as_ref());
    let (int, nint) = one(p.integer.as_ref());
    let (boolean, nb) = one(p.boolean.as_ref());
    let (string, ns) = one(p.string.as_ref());
    let (input, nu) = one(p.input.as_ref());
    let derivative_input = one(p.input.as_ref().filter(|_| cs.is_some_and(|c| c.can_interpolate_inputs)));
    let output_derivative =
        one(p.continuous_output.as_ref().filter(|_| cs.is_some_and(|c| c.max_output_derivative_order >= 1)));
    let directional = [&fmu.md.cs, &fmu.md.me].into_iter().flatten().any(|i| i.provides_directional_derivative);
    let (dd_unknown, dd_known) = match (p.output, p.known) {
        (Some(o), Some(k)) if directional => (vec![o], vec![k]),
        _ => (vec![], vec![]),
    };
    // SAFETY: every array holds the number of elements passed with it and
    // every out-pointer is writable; FMU states come from this library.
    unsafe {
        match f {
            F::SetDebugLogging => (fmi.set_debug_logging)(c, TRUE, 0, null()),
            F::SetupExperiment => (fmi.setup_experiment)(c, FALSE, 0.0, 0.0, FALSE, 0.0),
            F::EnterInitializationMode => (fmi.enter_initialization_mode)(c),
            F::ExitInitializationMode => (fmi.exit_initialization_mode)(c),
            F::Terminate => (fmi.terminate)(c),
            F::Reset => (fmi.reset)(c),
            F::GetReal => (fmi.get_real)(c, real, nr, r.as_mut_ptr()),
            F::GetInteger => (fmi.get_integer)(c, int, nint, i.as_mut_ptr()),
            F::GetBoolean => (fmi.get_boolean)(c, boolean, nb, i.as_mut_ptr()),
            F::GetString => (fmi.get_string)(c, string, ns, strs.as_mut_ptr()),
            F::SetReal => (fmi.set_real)(c, input, nu, [p.input_value].as_ptr()),
            // No variable of these types is settable in every state of the
            // setter (a fixed parameter is not after initialization): an empty call.
            F::SetInteger => (fmi.set_integer)(c, null(), 0, null()),
            F::SetBoolean => (fmi.set_boolean)(c, null(), 0, null()),
            F::SetString => (fmi.set_string)(c, null(), 0, null()),
            F::GetFMUstate => {
                let mut s: FmuState = null_mut();
                let status = (fmi.get_fmu_state)(c, &mut s);
                if !s.is_null() {
                    (fmi.free_fmu_state)(donor.inst.raw(), &mut s);
                }
                status
            }
            F::SetFMUstate => (fmi.set_fmu_state)(c, donor.state),
            F::FreeFMUstate => {
                let mut s = donor.fresh_state();
                let status = (fmi.free_fmu_state)(c, &mut s);
                if !s.is_null() {
                    (fmi.free_fmu_state)(donor.inst.raw(), &mut s);
                }
                status
            }
            F::SerializedFMUstateSize => (fmi.serialized_fmu_state_size)(c, donor.state, &mut 0),
            F::SerializeFMUstate => {
                let mut buf = vec![0 as c_char; donor.bytes.len()];
                (fmi.serialize_fmu_state)(c, donor.state, buf.as_mut_ptr(), buf.len())
            }
            F::DeSerializeFMUstate => {
                let mut s: FmuState = null_mut();
                let status = (fmi.deserialize_fmu_state)(c, donor.bytes.as_ptr().cast(), donor.bytes.len(), &mut s);
                if !s.is_null() {
                    (fmi.free_fmu_state)(donor.inst.raw(), &mut s);
                }
                status
            }
            F::GetDirectionalDerivative => (fmi.get_directional_derivative)(
                c,
                dd_unknown.as_ptr(),
                dd_unknown.len(),
                dd_known.as_ptr(),
                dd_known.len(),
                [1.0].as_ptr(),
                r.as_mut_ptr(),
            ),
            F::SetRealInputDerivatives => {
                let (vr, n) = derivative_input;
                (fmi.set_real_input_derivatives)(c, vr, n, [1].as_ptr(), [0.1].as_ptr())
            }
            F::GetRealOutputDerivatives => {
                let (vr, n) = output_derivative;
                (fmi.get_real_output_derivatives)(c, vr, n, [1].as_ptr(), r.as_mut_ptr())
            }
            F::DoStep => (fmi.do_step)(c, time, 1e-3, TRUE),
            F::CancelStep => (fmi.cancel_step)(c),
            F::GetStatus => (fmi.get_status)(c, DO_STEP_STATUS, &mut 0),
            F::GetRealStatus => (fmi.get_real_status)(c, LAST_SUCCESSFUL_TIME, r.as_mut_ptr()),
            F::GetIntegerStatus => (fmi.get_integer_status)(c, DO_STEP_STATUS, i.as_mut_ptr()),
            F::GetBooleanStatus => (fmi.get_boolean_status)(c, TERMINATED, i.as_mut_ptr()),
            F::GetStringStatus => (fmi.get_string_status)(c, PENDING_STATUS, &mut null()),
            F::EnterEventMode => (fmi.enter_event_mode)(c),
            F::NewDiscreteStates => (fmi.new_discrete_states)(c, &mut EventInfo::default()),
            F::EnterContinuousTimeMode => (fmi.enter_continuous_time_mode)(c),
            F::CompletedIntegratorStep => (fmi.completed_integrator_step)(c, TRUE, &mut 0, &mut 0),
            F::SetTime => (fmi.set_time)(c, time),
            F::SetContinuousStates => (fmi.set_continuous_states)(c, x.as_ptr(), nx),
            F::GetEventIndicators => (fmi.get_event_indicators)(c, z.as_mut_ptr(), ni),
            F::GetContinuousStates => (fmi.get_continuous_states)(c, r.as_mut_ptr(), nx),
            F::GetDerivatives => (fmi.get_derivatives)(c, r.as_mut_ptr(), nx),
            F::GetNominalsOfContinuousStates => (fmi.get_nominals_of_continuous_states)(c, r.as_mut_ptr(), nx),
        }
    }
}

/// What a valid call of `f` returns where it is allowed.
pub fn valid_status(f: F) -> Status {
    match f {
        // Steps are synchronous: fmi2DoStepStatus and fmi2PendingStatus do
        // not exist (fmi2Discard), and FMI 2.0 defines no Integer status.
        F::GetStatus | F::GetStringStatus => DISCARD,
        F::GetIntegerStatus => ERROR,
        _ => OK,
    }
}

/// fmi2Get/Set of one type with one value reference.
pub fn access(fmu: &Fmu, ty: Ty, set: bool, c: Component, vr: Vr) -> Status {
    let fmi = &fmu.fmi;
    let vrs = [vr];
    // SAFETY: one-element arrays.
    unsafe {
        match (ty, set) {
            (Ty::Real, false) => (fmi.get_real)(c, vrs.as_ptr(), 1, [0.0].as_mut_ptr()),
            (Ty::Integer, false) => (fmi.get_integer)(c, vrs.as_ptr(), 1, [0].as_mut_ptr()),
            (Ty::Boolean, false) => (fmi.get_boolean)(c, vrs.as_ptr(), 1, [0].as_mut_ptr()),
            (Ty::String, false) => (fmi.get_string)(c, vrs.as_ptr(), 1, [null()].as_mut_ptr()),
            (Ty::Real, true) => (fmi.set_real)(c, vrs.as_ptr(), 1, [1.0].as_ptr()),
            (Ty::Integer, true) => (fmi.set_integer)(c, vrs.as_ptr(), 1, [1].as_ptr()),
            (Ty::Boolean, true) => (fmi.set_boolean)(c, vrs.as_ptr(), 1, [TRUE].as_ptr()),
            (Ty::String, true) => (fmi.set_string)(c, vrs.as_ptr(), 1, [c"x".as_ptr()].as_ptr()),
        }
    }
}

/// The C name of the getter or setter of a type.
pub fn accessor(ty: Ty, set: bool) -> String {
    format!("fmi2{}{ty:?}", if set { "Set" } else { "Get" })
}
