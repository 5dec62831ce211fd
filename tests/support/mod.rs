//! Small helpers on top of `common` for tests/bad_input.rs: the whole FMU
//! state of an instance as bytes (to show that a refused call changed
//! nothing) and the serialized layout.
#![allow(dead_code)]

use crate::common::{FmuState, Instance, OK, fmi};
use std::ptr::null_mut;

/// The serialized bytes of `state` (size, then serialize), or the failing status.
pub fn serialize(inst: &Instance, state: FmuState) -> Result<Vec<u8>, i32> {
    let mut size = 0_usize;
    // SAFETY: `size` is writable; `state` is a live state of this FMU.
    let s = unsafe { (fmi().serialized_fmu_state_size)(inst.raw(), state, &mut size) };
    if s != OK {
        return Err(s);
    }
    let mut bytes = vec![0_u8; size];
    // SAFETY: `bytes` holds `size` writable bytes.
    let s = unsafe { (fmi().serialize_fmu_state)(inst.raw(), state, bytes.as_mut_ptr().cast(), size) };
    if s != OK {
        return Err(s);
    }
    Ok(bytes)
}

/// Everything fmi2GetFMUstate captures of the instance now (time, state
/// machine position, parameters, inputs, states, metrics), serialized.
/// Panics if the instance cannot give its state (never in a live instance).
#[track_caller]
pub fn state_bytes(inst: &Instance) -> Vec<u8> {
    let mut state: FmuState = null_mut();
    // SAFETY: `state` is writable and NULL: a new state is created.
    let s = unsafe { (fmi().get_fmu_state)(inst.raw(), &mut state) };
    assert_eq!(s, OK, "fmi2GetFMUstate for a snapshot: {:?}", inst.log.records());
    let bytes = serialize(inst, state).unwrap_or_else(|s| panic!("serializing a snapshot: status {s}"));
    // SAFETY: created just above, freed once.
    let s = unsafe { (fmi().free_fmu_state)(inst.raw(), &mut state) };
    assert_eq!(s, OK, "fmi2FreeFMUstate of a snapshot");
    bytes
}

/// The payload of serialized FMU-state bytes (README: magic `FMI2STAT`, u16
/// version, u16 GUID length and GUID, u32 payload length and payload, CRC-32;
/// little-endian).
#[track_caller]
pub fn payload(bytes: &[u8]) -> &[u8] {
    assert!(bytes.len() >= 16 && &bytes[..8] == b"FMI2STAT", "not serialized FMU-state bytes");
    let g = u16::from_le_bytes([bytes[10], bytes[11]]) as usize;
    let p = u32::from_le_bytes(bytes[12 + g..16 + g].try_into().unwrap()) as usize;
    &bytes[16 + g..16 + g + p]
}

/// The payload split into the state-machine position (`"state":"…"`) and
/// everything else.
#[track_caller]
pub fn split_state(payload: &[u8]) -> (String, Vec<u8>) {
    let key = b"\"state\":\"";
    let i = payload.windows(key.len()).position(|w| w == key).expect("a \"state\" field") + key.len();
    let j = i + payload[i..].iter().position(|&b| b == b'"').expect("the state is a string");
    (String::from_utf8_lossy(&payload[i..j]).into_owned(), [&payload[..i], &payload[j..]].concat())
}

/// The instance's state-machine position and the rest of its state.
#[track_caller]
pub fn snapshot(inst: &Instance) -> (String, Vec<u8>) {
    split_state(payload(&state_bytes(inst)))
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
