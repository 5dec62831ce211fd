//! FMU states (GetFMUState & co.) and their serialized form.
//!
//! Serialized layout, all integers little-endian:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | the version's magic ([`Version::TOKEN`]: `FMI2STAT`, `FMI3STAT`) |
//! | 2 | format version (1) |
//! | 2 + n | length n of the model's GUID / instantiationToken, the token (UTF-8) |
//! | 4 + m | payload length m, payload: the [`Saved`] state as JSON (serde) |
//! | 4 | CRC-32 (IEEE) of everything before it |
//!
//! No pointers, so a state serialized in one process restores in another;
//! each version has its own magic, so a state of one is never taken for the other's.

use crate::{Kind, State, Version};
use serde::{Deserialize, Serialize};

/// Version of the serialized layout; bump on any incompatible change.
pub const FORMAT_VERSION: u16 = 1;

/// Everything that determines an instance's future.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Saved<S> {
    /// Model Exchange or Co-Simulation: a state restores only into the same kind.
    pub kind: Kind,
    /// State-machine position.
    pub state: State,
    /// Whether initialization ended (the model's values were checked
    /// together); recorded where [`Version::SAVES_INITIALIZED`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initialized: Option<bool>,
    /// Simulation time.
    pub time: f64,
    /// stopTime, if defined.
    pub stop_time: Option<f64>,
    /// The model's own data.
    pub model: S,
}

impl<S> Saved<S> {
    /// Whether the model's values were checked together when saved: as
    /// recorded, else as the state implies.
    pub fn initialized(&self) -> bool {
        self.initialized
            .unwrap_or(!matches!(self.state, State::Instantiated | State::InitializationMode | State::Error))
    }

    /// The checks every saved state must pass, whatever the model: a state
    /// an instance of its kind can be in, finite times, and a consistent
    /// initialization.
    pub fn check<V: Version>(&self) -> Result<(), String> {
        if !self.time.is_finite() || self.stop_time.is_some_and(|s| !s.is_finite()) {
            return Err("the FMU state is inconsistent (time or stopTime)".into());
        }
        if self.initialized.is_some() != V::SAVES_INITIALIZED {
            return Err("the FMU state is inconsistent (initialized)".into());
        }
        let restorable = match self.kind {
            Kind::ModelExchange => V::RESTORABLE.0,
            Kind::CoSimulation => V::RESTORABLE.1,
        };
        if !restorable.contains(self.state) {
            return Err(format!(
                "the FMU state is inconsistent: a {} instance is never in state {}",
                self.kind, self.state
            ));
        }
        let needs_init = !matches!(self.state, State::Instantiated | State::InitializationMode | State::Terminated);
        if V::SAVES_INITIALIZED && needs_init && !self.initialized() {
            return Err(format!("the FMU state is inconsistent: state {} before initialization", self.state));
        }
        Ok(())
    }
}

/// Serialize a saved state for the FMU with this token.
pub fn serialize<V: Version, S: Serialize>(saved: &Saved<S>, token: &str) -> Result<Vec<u8>, String> {
    let payload = serde_json::to_vec(saved).map_err(|e| format!("cannot serialize the state: {e}"))?;
    let token_len = u16::try_from(token.len()).map_err(|_| format!("{} too long", V::TOKEN.0))?;
    let payload_len = u32::try_from(payload.len()).map_err(|_| "state too large".to_string())?;
    let mut out = Vec::with_capacity(8 + 2 + 2 + token.len() + 4 + payload.len() + 4);
    out.extend_from_slice(V::TOKEN.1);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&token_len.to_le_bytes());
    out.extend_from_slice(token.as_bytes());
    out.extend_from_slice(&payload_len.to_le_bytes());
    out.extend_from_slice(&payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(out)
}

/// Reads fields off the front of a byte slice, failing with what is missing.
struct Reader<'a>(&'a [u8]);

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        if self.0.len() < n {
            return Err(format!("truncated: {what} needs {n} bytes, {} left", self.0.len()));
        }
        let (head, rest) = self.0.split_at(n);
        self.0 = rest;
        Ok(head)
    }

    fn u16(&mut self, what: &str) -> Result<u16, String> {
        let b = self.take(2, what)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    fn u32(&mut self, what: &str) -> Result<u32, String> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
}

/// Parse and check serialized bytes: magic, version, token, length,
/// checksum, then the payload. Any mismatch is an error naming it.
pub fn deserialize<V: Version, S: for<'de> Deserialize<'de>>(bytes: &[u8], token: &str) -> Result<Saved<S>, String> {
    let mut r = Reader(bytes);
    if r.take(V::TOKEN.1.len(), "the magic")? != V::TOKEN.1 {
        return Err("not a serialized FMU state of this FMU (bad magic)".into());
    }
    let version = r.u16("the format version")?;
    if version != FORMAT_VERSION {
        return Err(format!("format version {version} is not supported (this FMU writes {FORMAT_VERSION})"));
    }
    let word = V::TOKEN.0;
    let token_len = r.u16(&format!("the {word} length"))? as usize;
    let theirs = r.take(token_len, &format!("the {word}"))?;
    if theirs != token.as_bytes() {
        return Err(format!("the state belongs to {word} {}, not {token}", String::from_utf8_lossy(theirs)));
    }
    let payload_len = r.u32("the payload length")? as usize;
    let payload = r.take(payload_len, "the payload")?;
    let stored = r.u32("the checksum")?;
    if !r.0.is_empty() {
        return Err(format!("{} unexpected bytes after the checksum", r.0.len()));
    }
    let actual = crc32fast::hash(&bytes[..bytes.len() - 4]);
    if stored != actual {
        return Err(format!("checksum mismatch (stored {stored:08x}, computed {actual:08x}): the bytes are corrupted"));
    }
    serde_json::from_slice(payload).map_err(|e| format!("the payload does not decode: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::Test;

    const TOKEN: &str = "{0000-test}";

    fn sample() -> Saved<Vec<f64>> {
        Saved {
            kind: Kind::CoSimulation,
            state: State::StepMode,
            initialized: Some(true),
            time: 0.1 + 0.2,
            stop_time: Some(2.0),
            model: vec![1e-300, -0.0, 317.5],
        }
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let bytes = serialize::<Test, _>(&sample(), TOKEN).unwrap();
        let back: Saved<Vec<f64>> = deserialize::<Test, _>(&bytes, TOKEN).unwrap();
        assert_eq!(back.time.to_bits(), sample().time.to_bits());
        assert_eq!(back.model[1].to_bits(), (-0.0_f64).to_bits());
        assert_eq!(back, sample());
    }

    #[test]
    fn impossible_states_are_refused() {
        assert!(Saved { kind: Kind::ModelExchange, ..sample() }.check::<Test>().is_err());
        assert!(Saved { initialized: Some(false), ..sample() }.check::<Test>().is_err());
        assert!(Saved { initialized: None, ..sample() }.check::<Test>().is_err());
        assert!(Saved { state: State::Fatal, ..sample() }.check::<Test>().is_err());
        assert!(sample().check::<Test>().is_ok());
    }
}
