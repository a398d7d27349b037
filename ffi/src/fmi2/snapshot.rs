//! A saved FMU state (fmi2GetFMUstate, fmi3GetFMUState) and its serialized bytes: a format
//! word, the model's fingerprint, the state word, the time, the values and the model's own
//! state, and a checksum, all checked before any of it is used.

use super::states::*;

/// A saved FMU state (fmi2GetFMUstate).
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub state: u32,
    pub time: f64,
    pub values: Vec<f64>,
    pub internal: Vec<f64>,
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
    /// Little-endian bytes: the format word `LYRAFMU2`, the model's fingerprint, the state, the
    /// time, the two f64 arrays with their lengths, and the FNV-1a checksum of all before it.
    pub fn to_bytes(&self, model: u64) -> Vec<u8> {
        let mut b = Vec::with_capacity(48 + 8 * (self.values.len() + self.internal.len()));
        b.extend_from_slice(b"LYRAFMU2");
        b.extend_from_slice(&model.to_le_bytes());
        b.extend_from_slice(&u64::from(self.state).to_le_bytes());
        b.extend_from_slice(&self.time.to_le_bytes());
        for part in [&self.values, &self.internal] {
            b.extend_from_slice(&(part.len() as u64).to_le_bytes());
            for v in part.iter() {
                b.extend_from_slice(&v.to_le_bytes());
            }
        }
        let sum = fnv1a(&b);
        b.extend_from_slice(&sum.to_le_bytes());
        b
    }

    /// Parse [`Snapshot::to_bytes`] for the model with fingerprint `model`, checking the format,
    /// the checksum, the model, the state word and the time before anything is used.
    pub fn from_bytes(b: &[u8], model: u64) -> Result<Self, &'static str> {
        const NOT_OURS: &str = "the bytes are not a serialized lyra FMU state (format LYRAFMU2)";
        let word = |k: usize| -> Option<[u8; 8]> { b.get(k..k + 8)?.try_into().ok() };
        if b.get(..8) != Some(b"LYRAFMU2".as_slice()) || b.len() < 48 {
            return Err(NOT_OURS);
        }
        let (body, sum) = b.split_at(b.len() - 8);
        if fnv1a(body).to_le_bytes() != sum {
            return Err("the serialized FMU state is damaged (its checksum does not match)");
        }
        if u64::from_le_bytes(word(8).ok_or(NOT_OURS)?) != model {
            return Err("the serialized FMU state belongs to another model or version");
        }
        let state = u64::from_le_bytes(word(16).ok_or(NOT_OURS)?);
        let restorable = state.count_ones() == 1 && state & u64::from(RESTORABLE) != 0;
        if !restorable {
            return Err("the serialized FMU state holds no state an instance can continue from");
        }
        let time = f64::from_le_bytes(word(24).ok_or(NOT_OURS)?);
        if !time.is_finite() {
            return Err("the serialized FMU state's time is not finite");
        }
        let mut at = 32;
        let mut parts = Vec::new();
        for _ in 0..2 {
            let n = u64::from_le_bytes(word(at).ok_or(NOT_OURS)?) as usize;
            at += 8;
            // The checksum covers the lengths, so a length past the bytes is damage too.
            if n > (body.len() - at) / 8 {
                return Err(NOT_OURS);
            }
            let v: Vec<f64> = (0..n)
                .map(|k| f64::from_le_bytes(word(at + 8 * k).unwrap_or_default()))
                .collect();
            at += 8 * n;
            parts.push(v);
        }
        if at != body.len() {
            return Err(NOT_OURS);
        }
        Ok(Snapshot {
            state: state as u32,
            time,
            internal: parts.pop().unwrap_or_default(),
            values: parts.pop().unwrap_or_default(),
        })
    }
}
