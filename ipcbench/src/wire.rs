//! The benchmark message: a 32-byte header (sequence number and three monotonic-clock
//! timestamps) followed by an opaque body, `size` bytes in all.
//!
//! iceoryx2 carries it as a `[u8]` slice in shared memory, header in the first 32 bytes.
//! Sockets carry a [`WireMsg`] serialized with postcard, framed as a little-endian `u32`
//! length and the postcard bytes; the body is `size - HEADER_LEN` bytes so both carry the
//! same payload.

use serde::de::{Deserializer, Error as _, Visitor};
use serde::{Deserialize, Serialize, Serializer};

/// Bytes of the header.
pub const HEADER_LEN: usize = 32;
/// Smallest message.
pub const MIN_SIZE: usize = 64;
/// Largest message (4 MiB).
pub const MAX_SIZE: usize = 4 << 20;
/// Largest message UDP carries in one datagram here: the IPv4 limit of 65 507 payload bytes,
/// less the frame length (4) and postcard's worst-case header and length varints (4·10 + 3).
pub const UDP_MAX_PAYLOAD: usize = 65_507 - 4 - 43;
/// Bit set in the sequence number of handshake messages.
pub const HELLO: u64 = 1 << 63;
/// Sequence number that tells the echo side to stop (it does not answer it).
pub const STOP: u64 = u64::MAX;

/// The header fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Header {
    /// Sequence number (measured messages count from 0; see [`HELLO`], [`STOP`]).
    pub seq: u64,
    /// When the benchmark side started sending, ns on `CLOCK_MONOTONIC`.
    pub ping_send_ns: u64,
    /// When the echo side had the message, ns.
    pub echo_recv_ns: u64,
    /// When the echo side started sending its reply, ns.
    pub echo_send_ns: u64,
}

impl Header {
    /// Write into the first [`HEADER_LEN`] bytes of `out` (which must be at least that long).
    #[inline]
    pub fn write(&self, out: &mut [u8]) {
        out[0..8].copy_from_slice(&self.seq.to_le_bytes());
        out[8..16].copy_from_slice(&self.ping_send_ns.to_le_bytes());
        out[16..24].copy_from_slice(&self.echo_recv_ns.to_le_bytes());
        out[24..32].copy_from_slice(&self.echo_send_ns.to_le_bytes());
    }

    /// Read from the first [`HEADER_LEN`] bytes of `b`.
    #[inline]
    pub fn read(b: &[u8]) -> crate::error::Result<Self> {
        if b.len() < HEADER_LEN {
            return Err(crate::error::BenchError::Protocol(format!(
                "message of {} B is shorter than the header",
                b.len()
            )));
        }
        let u = |i: usize| {
            let mut a = [0u8; 8];
            a.copy_from_slice(&b[i..i + 8]);
            u64::from_le_bytes(a)
        };
        Ok(Self {
            seq: u(0),
            ping_send_ns: u(8),
            echo_recv_ns: u(16),
            echo_send_ns: u(24),
        })
    }
}

/// A received message as the link hands it over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Received {
    /// Its header.
    pub header: Header,
    /// When the transport delivered it (before deserialization), ns.
    pub recv_ns: u64,
    /// The last byte of the body (the "touch": proves the receiver read the payload's end).
    pub last: u8,
}

/// The socket form of a message (postcard).
#[derive(Debug, Serialize, Deserialize)]
pub struct WireMsg<'a> {
    /// Sequence number.
    pub seq: u64,
    /// See [`Header::ping_send_ns`].
    pub ping_send_ns: u64,
    /// See [`Header::echo_recv_ns`].
    pub echo_recv_ns: u64,
    /// See [`Header::echo_send_ns`].
    pub echo_send_ns: u64,
    /// The body, borrowed on both sides.
    #[serde(borrow)]
    pub body: Bytes<'a>,
}

/// A byte slice that serde serializes as bytes (one length and a copy), not as a sequence.
#[derive(Debug, Clone, Copy)]
pub struct Bytes<'a>(pub &'a [u8]);

impl Serialize for Bytes<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(self.0)
    }
}

impl<'de: 'a, 'a> Deserialize<'de> for Bytes<'a> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Bytes<'de>;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("borrowed bytes")
            }
            fn visit_borrowed_bytes<E: serde::de::Error>(
                self,
                v: &'de [u8],
            ) -> Result<Self::Value, E> {
                Ok(Bytes(v))
            }
        }
        d.deserialize_bytes(V).map_err(D::Error::custom)
    }
}

impl<'a> WireMsg<'a> {
    /// A message with header `h` and body `body`.
    pub fn new(h: &Header, body: &'a [u8]) -> Self {
        Self {
            seq: h.seq,
            ping_send_ns: h.ping_send_ns,
            echo_recv_ns: h.echo_recv_ns,
            echo_send_ns: h.echo_send_ns,
            body: Bytes(body),
        }
    }

    /// Its header.
    pub fn header(&self) -> Header {
        Header {
            seq: self.seq,
            ping_send_ns: self.ping_send_ns,
            echo_recv_ns: self.echo_recv_ns,
            echo_send_ns: self.echo_send_ns,
        }
    }
}

/// Serialize `h` + `body` as a frame (`u32` length, postcard bytes) into `buf`, which is
/// grown as needed; returns the frame length.
pub fn encode_frame(h: &Header, body: &[u8], buf: &mut Vec<u8>) -> crate::error::Result<usize> {
    let need = body.len() + 64;
    if buf.len() < need {
        buf.resize(need, 0);
    }
    let n = postcard::to_slice(&WireMsg::new(h, body), &mut buf[4..])?.len();
    buf[..4].copy_from_slice(&(n as u32).to_le_bytes());
    Ok(n + 4)
}

/// The postcard length announced by a frame's first 4 bytes.
pub fn frame_len(prefix: &[u8]) -> usize {
    let mut a = [0u8; 4];
    a.copy_from_slice(&prefix[..4]);
    u32::from_le_bytes(a) as usize
}

/// Deserialize the postcard part of a frame.
pub fn decode(bytes: &[u8]) -> crate::error::Result<(Header, u8)> {
    let m: WireMsg<'_> = postcard::from_bytes(bytes)?;
    Ok((m.header(), m.body.0.last().copied().unwrap_or(0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_round_trip() {
        let h = Header {
            seq: 7,
            ping_send_ns: 1,
            echo_recv_ns: 2,
            echo_send_ns: u64::MAX - 1,
        };
        let body: Vec<u8> = (0..1000u32).map(|i| i as u8).collect();
        let mut buf = Vec::new();
        let n = encode_frame(&h, &body, &mut buf).unwrap();
        assert_eq!(frame_len(&buf) + 4, n);
        let (back, last) = decode(&buf[4..n]).unwrap();
        assert_eq!(back, h);
        assert_eq!(last, body[999]);
        let mut raw = [0u8; HEADER_LEN];
        h.write(&mut raw);
        assert_eq!(Header::read(&raw).unwrap(), h);
    }

    #[test]
    fn udp_limit_leaves_room_for_the_frame() {
        let body = vec![1u8; UDP_MAX_PAYLOAD - HEADER_LEN];
        let h = Header {
            seq: STOP,
            ping_send_ns: u64::MAX,
            echo_recv_ns: u64::MAX,
            echo_send_ns: u64::MAX,
        };
        let mut buf = Vec::new();
        assert!(encode_frame(&h, &body, &mut buf).unwrap() <= 65_507);
    }
}
