//! FMU states: the in-memory snapshot behind `fmi2FMUstate` and its serialized form, a
//! versioned envelope around a `postcard` payload:
//!
//! ```text
//! magic "AMSIMFS\0" (8) | format version u16 LE | FNV-1a 64 of the GUID u64 LE |
//! payload length u32 LE | postcard payload | CRC-32 of everything before, u32 LE
//! ```
//!
//! A blob of another FMU (GUID hash), another format version, a wrong length, a bad checksum or
//! a payload that does not decode is rejected with an [`EnvelopeError`], never misread.
//!
//! The envelope layout is format version 1. When a model's interface or state layout changes,
//! its GUID changes; states saved under an earlier GUID are read through the model's
//! [`crate::Model::LEGACY_GUIDS`] and [`crate::Model::upgrade`] (see [`open`]), so committed
//! blobs keep loading.

use crate::hash::fnv1a64;
use crate::lifecycle::Lifecycle;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// The envelope's magic bytes.
pub const MAGIC: [u8; 8] = *b"AMSIMFS\0";
/// The envelope format version written (and the only one read).
pub const FORMAT_VERSION: u16 = 1;
const HEADER: usize = 8 + 2 + 8 + 4;
const TRAILER: usize = 4;

/// One settable variable's value (parameters and inputs are part of the state).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Value {
    /// A Real.
    Real(f64),
    /// An Integer.
    Integer(i32),
    /// A Boolean.
    Boolean(bool),
    /// A String.
    String(String),
}

/// A complete FMU state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot<S> {
    /// Life-cycle state at the time of saving.
    pub lifecycle: Lifecycle,
    /// Values of the settable variables (parameters, inputs), in table order.
    pub values: Vec<Value>,
    /// End time of the last successful step, s.
    pub last_successful_time: f64,
    /// The model's dynamic state.
    pub model: S,
}

/// Why a serialized state was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnvelopeError {
    /// Shorter than header and trailer.
    #[error("serialized FMU state too short: {0} bytes, at least {min} needed", min = HEADER + TRAILER)]
    TooShort(usize),
    /// Not an amsim FMU state.
    #[error("not an amsim FMU state (bad magic bytes)")]
    BadMagic,
    /// A format version this FMU does not read.
    #[error(
        "serialized FMU state has format version {found}, this FMU reads version {FORMAT_VERSION}"
    )]
    Version {
        /// The version in the blob.
        found: u16,
    },
    /// Saved by another FMU (or another interface version of this one).
    #[error("serialized FMU state belongs to another FMU (GUID hash {found:#018x}, this FMU's is {expected:#018x})")]
    ForeignGuid {
        /// Hash in the blob.
        found: u64,
        /// This FMU's.
        expected: u64,
    },
    /// The length field disagrees with the buffer.
    #[error("serialized FMU state is truncated or padded: header says {declared} payload bytes, buffer holds {actual}")]
    Length {
        /// Declared payload length.
        declared: usize,
        /// Available.
        actual: usize,
    },
    /// Corrupted.
    #[error(
        "serialized FMU state is corrupted: checksum {found:#010x}, computed {computed:#010x}"
    )]
    Checksum {
        /// Stored checksum.
        found: u32,
        /// Computed checksum.
        computed: u32,
    },
    /// The payload does not decode.
    #[error("serialized FMU state payload does not decode: {0}")]
    Payload(String),
}

/// Serialize `snapshot` for the FMU with `guid`.
pub fn encode<S: Serialize>(snapshot: &Snapshot<S>, guid: &str) -> Result<Vec<u8>, String> {
    let payload = postcard::to_allocvec(snapshot).map_err(|e| e.to_string())?;
    let len = u32::try_from(payload.len()).map_err(|_| "FMU state too large".to_string())?;
    let mut out = Vec::with_capacity(HEADER + payload.len() + TRAILER);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&fnv1a64(guid.as_bytes()).to_le_bytes());
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(&payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(out)
}

fn le<const N: usize>(b: &[u8], at: usize) -> [u8; N] {
    let mut a = [0; N];
    a.copy_from_slice(&b[at..at + N]);
    a
}

/// Decode a blob serialized by [`encode`] for the FMU with `guid`.
pub fn decode<S: DeserializeOwned>(bytes: &[u8], guid: &str) -> Result<Snapshot<S>, EnvelopeError> {
    let (_, payload) = open(bytes, &[guid])?;
    decode_payload(payload)
}

/// Decode a postcard payload (from [`open`]) as a snapshot with model state `S`.
pub fn decode_payload<S: DeserializeOwned>(payload: &[u8]) -> Result<Snapshot<S>, EnvelopeError> {
    let (snapshot, rest): (Snapshot<S>, &[u8]) =
        postcard::take_from_bytes(payload).map_err(|e| EnvelopeError::Payload(e.to_string()))?;
    if !rest.is_empty() {
        return Err(EnvelopeError::Payload(format!(
            "{} trailing bytes after the state",
            rest.len()
        )));
    }
    Ok(snapshot)
}

/// Check the envelope of `bytes` against any of `guids` (the current GUID first, then
/// accepted earlier ones): returns the index of the GUID it was saved under and the payload.
/// A GUID mismatch is reported against `guids[0]`.
pub fn open<'a>(bytes: &'a [u8], guids: &[&str]) -> Result<(usize, &'a [u8]), EnvelopeError> {
    if bytes.len() < HEADER + TRAILER {
        return Err(EnvelopeError::TooShort(bytes.len()));
    }
    if bytes[..8] != MAGIC {
        return Err(EnvelopeError::BadMagic);
    }
    let version = u16::from_le_bytes(le(bytes, 8));
    if version != FORMAT_VERSION {
        return Err(EnvelopeError::Version { found: version });
    }
    let found = u64::from_le_bytes(le(bytes, 10));
    let which = guids
        .iter()
        .position(|g| fnv1a64(g.as_bytes()) == found)
        .ok_or_else(|| EnvelopeError::ForeignGuid {
            found,
            expected: guids.first().map_or(0, |g| fnv1a64(g.as_bytes())),
        })?;
    let declared = u32::from_le_bytes(le(bytes, 18)) as usize;
    let actual = bytes.len() - HEADER - TRAILER;
    if declared != actual {
        return Err(EnvelopeError::Length { declared, actual });
    }
    let body = bytes.len() - TRAILER;
    let stored = u32::from_le_bytes(le(bytes, body));
    let computed = crc32fast::hash(&bytes[..body]);
    if stored != computed {
        return Err(EnvelopeError::Checksum {
            found: stored,
            computed,
        });
    }
    Ok((which, &bytes[HEADER..body]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Snapshot<(u64, [f64; 2])> {
        Snapshot {
            lifecycle: Lifecycle::StepComplete,
            values: vec![
                Value::Real(0.5),
                Value::Boolean(true),
                Value::String("x".into()),
            ],
            last_successful_time: 1.25,
            model: (7, [1.0, -2.0]),
        }
    }

    #[test]
    fn round_trip() {
        let b = encode(&sample(), "g1").unwrap();
        assert_eq!(decode::<(u64, [f64; 2])>(&b, "g1").unwrap(), sample());
    }

    #[test]
    fn foreign_truncated_corrupted_and_future_blobs_are_rejected() {
        let b = encode(&sample(), "g1").unwrap();
        type S = (u64, [f64; 2]);
        assert!(matches!(
            decode::<S>(&b, "g2"),
            Err(EnvelopeError::ForeignGuid { .. })
        ));
        assert!(matches!(
            decode::<S>(&b[..b.len() - 1], "g1"),
            Err(EnvelopeError::Length { .. })
        ));
        assert!(matches!(
            decode::<S>(&b[..10], "g1"),
            Err(EnvelopeError::TooShort(10))
        ));
        let mut c = b.clone();
        c[HEADER + 3] ^= 0x40;
        assert!(matches!(
            decode::<S>(&c, "g1"),
            Err(EnvelopeError::Checksum { .. })
        ));
        let mut v = b.clone();
        v[8] = 2;
        assert!(matches!(
            decode::<S>(&v, "g1"),
            Err(EnvelopeError::Version { found: 2 })
        ));
        let mut m = b.clone();
        m[0] = b'X';
        assert_eq!(decode::<S>(&m, "g1"), Err(EnvelopeError::BadMagic));
        // A valid envelope whose payload has another shape.
        let other = encode(
            &Snapshot {
                model: 3u8,
                ..sample_u8()
            },
            "g1",
        )
        .unwrap();
        assert!(matches!(
            decode::<S>(&other, "g1"),
            Err(EnvelopeError::Payload(_))
        ));
    }

    #[test]
    fn a_blob_of_an_accepted_earlier_guid_opens_with_its_index() {
        let b = encode(&sample(), "old").unwrap();
        let (which, payload) = open(&b, &["new", "old"]).unwrap();
        assert_eq!(which, 1);
        assert_eq!(
            decode_payload::<(u64, [f64; 2])>(payload).unwrap(),
            sample()
        );
        assert!(matches!(
            open(&b, &["new"]),
            Err(EnvelopeError::ForeignGuid { .. })
        ));
    }

    fn sample_u8() -> Snapshot<u8> {
        Snapshot {
            lifecycle: Lifecycle::Instantiated,
            values: vec![],
            last_successful_time: 0.0,
            model: 0,
        }
    }
}
