//! A saved FMU state (fmi2GetFMUstate, fmi3GetFMUState) and its serialized bytes.
//!
//! The bytes come from the types: a [`Serialized`] envelope (a format name and version, the
//! model's fingerprint, the [`Snapshot`] with the model's own [`ModelState`]) through serde as
//! CBOR, then the FNV-1a checksum of those bytes. Reading them checks the checksum, the
//! format, the version, the model, the state word and the time before any of it is used.

use super::states::*;
use crate::models::ModelState;
use serde::{Deserialize, Serialize};

/// A saved FMU state (fmi2GetFMUstate).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// The instance's state (one of the FMI state bits).
    pub state: u32,
    /// Its time, s.
    pub time: f64,
    /// Every variable's value, in the table's order.
    pub values: Vec<f64>,
    /// The model's own state beyond its variables.
    pub internal: ModelState,
}

/// The serialized form's name, and its version: a change of [`Serialized`] or of the types in
/// it takes a new version, and bytes of another are refused by name.
const FORMAT: &str = "lyra FMU state";
const VERSION: u32 = 5;

/// What the bytes hold, before the checksum.
#[derive(Serialize, Deserialize)]
struct Serialized {
    format: String,
    version: u32,
    /// [`model_fingerprint`] of the model that saved it.
    model: u64,
    snapshot: Snapshot,
}

/// The states a snapshot may hold: those a call can leave an instance in and still continue
/// from. Error and fatal are not among them, nor is any word that is not exactly one state.
const RESTORABLE: u32 =
    INSTANTIATED | INITIALIZATION | STEP_COMPLETE | EVENT | CONTINUOUS | TERMINATED | STEP_FAILED;

/// 64-bit FNV-1a: the snapshot's checksum and the model's fingerprint, made to catch a damaged
/// or foreign byte string, not an adversary.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// A fingerprint of a model's variable table (names, in order): states of another model, or of
/// another version of this one, carry another.
pub fn model_fingerprint(table: &[crate::variables::Variable]) -> u64 {
    let names: Vec<u8> = table
        .iter()
        .flat_map(|v| v.name.bytes().chain(std::iter::once(0)))
        .collect();
    fnv1a(&names)
}

impl Snapshot {
    /// The CBOR bytes of the envelope for the model with fingerprint `model`, then their
    /// FNV-1a checksum (8 bytes, little-endian).
    pub fn to_bytes(&self, model: u64) -> Vec<u8> {
        let envelope = Serialized {
            format: FORMAT.into(),
            version: VERSION,
            model,
            snapshot: self.clone(),
        };
        let mut b = Vec::new();
        // Writing plain data to a Vec cannot fail; an empty result would be refused on reading.
        let _ = ciborium::into_writer(&envelope, &mut b);
        let sum = fnv1a(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }

    /// Parse [`Snapshot::to_bytes`] for the model with fingerprint `model`, checking the
    /// checksum, the format and version, the model, the state word and the time before
    /// anything is used.
    pub fn from_bytes(b: &[u8], model: u64) -> Result<Self, &'static str> {
        const NOT_OURS: &str = "the bytes are not a serialized lyra FMU state (format version 5)";
        if b.len() < 9 {
            return Err(NOT_OURS);
        }
        let (body, sum) = b.split_at(b.len() - 8);
        if fnv1a(body).to_le_bytes() != sum {
            return Err("the serialized FMU state is damaged (its checksum does not match)");
        }
        let envelope: Serialized = ciborium::from_reader(body).map_err(|_| NOT_OURS)?;
        if envelope.format != FORMAT || envelope.version != VERSION {
            return Err(NOT_OURS);
        }
        if envelope.model != model {
            return Err("the serialized FMU state belongs to another model or version");
        }
        let snapshot = envelope.snapshot;
        let restorable = snapshot.state.count_ones() == 1 && snapshot.state & RESTORABLE != 0;
        if !restorable {
            return Err("the serialized FMU state holds no state an instance can continue from");
        }
        if !snapshot.time.is_finite() {
            return Err("the serialized FMU state's time is not finite");
        }
        Ok(snapshot)
    }
}
