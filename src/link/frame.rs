//! Framing: COBS with a zero delimiter and a 32-bit CRC on every frame.
//!
//! A frame on the wire is `COBS(payload ‖ crc32(payload) as 4 bytes LE) 0x00`.
//! COBS removes every zero byte from the encoded frame (costing one byte in
//! 254, plus one), so the zero marks the frame's end without ambiguity and a
//! reader that lost its place finds the next frame at the next zero. The CRC
//! is CRC-32 (IEEE 802.3, `crc32fast`): it detects every error of up to
//! three flipped bits in frames of this size and all but one in 2^32 of the
//! rest.
//!
//! [`FrameReader`] takes bytes as they arrive and hands out whole, checked
//! payloads; it never allocates and never panics, whatever it is fed.

/// The largest payload a frame may carry (bytes).
pub const MAX_PAYLOAD: usize = 256;
/// The CRC's size (bytes).
const CRC: usize = 4;
/// The largest frame on the wire: COBS of payload and CRC, and the zero.
pub const MAX_WIRE: usize = cobs::max_encoding_length(MAX_PAYLOAD + CRC) + 1;

/// Why bytes received did not make a frame. Counted by the reader's owner,
/// never fatal by themselves.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum FrameError {
    /// The bytes between two zeros are no valid COBS encoding.
    Encoding,
    /// The frame is too short to hold a CRC.
    Short,
    /// More bytes than the largest frame arrived before a zero; they were
    /// dropped up to the next zero.
    Overlong,
    /// The CRC does not match the payload.
    Crc,
}

impl std::fmt::Display for FrameError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FrameError::Encoding => "not a COBS frame",
            FrameError::Short => "a frame too short for its CRC",
            FrameError::Overlong => "a frame longer than the largest one",
            FrameError::Crc => "a CRC error",
        })
    }
}

/// Encodes `payload` as one frame into `out`; returns the frame's length on
/// the wire, its ending zero included.
///
/// # Panics
/// If `payload` is longer than [`MAX_PAYLOAD`]: the messages of this
/// protocol are all shorter, so that is a programming error.
pub fn encode_frame(payload: &[u8], out: &mut [u8; MAX_WIRE]) -> usize {
    assert!(
        payload.len() <= MAX_PAYLOAD,
        "payload of {} bytes",
        payload.len()
    );
    let mut raw = [0u8; MAX_PAYLOAD + CRC];
    raw[..payload.len()].copy_from_slice(payload);
    let crc = crc32fast::hash(payload);
    raw[payload.len()..payload.len() + CRC].copy_from_slice(&crc.to_le_bytes());
    let n = cobs::encode(&raw[..payload.len() + CRC], &mut out[..MAX_WIRE - 1]);
    out[n] = 0;
    n + 1
}

/// Collects bytes into frames.
#[derive(Clone, Debug)]
pub struct FrameReader {
    /// The encoded bytes of the frame being received.
    buf: [u8; MAX_WIRE],
    /// How many of them there are.
    len: usize,
    /// True while dropping an overlong frame up to its zero.
    skipping: bool,
    /// The last frame's decoded payload.
    payload: [u8; MAX_PAYLOAD + CRC],
}

impl Default for FrameReader {
    fn default() -> Self {
        FrameReader {
            buf: [0; MAX_WIRE],
            len: 0,
            skipping: false,
            payload: [0; MAX_PAYLOAD + CRC],
        }
    }
}

impl FrameReader {
    /// A reader waiting for the start of a frame.
    pub fn new() -> FrameReader {
        FrameReader::default()
    }

    /// Takes one byte. At a frame's end returns `Some(Ok(payload))` with its
    /// checked payload, or `Some(Err(_))` for bytes that made no frame;
    /// `None` while a frame is still arriving. Empty frames (two zeros in a
    /// row, as a sender may use to flush a line) are passed over.
    pub fn push(&mut self, byte: u8) -> Option<Result<&[u8], FrameError>> {
        if byte != 0 {
            if self.skipping {
                return None;
            }
            if self.len == self.buf.len() {
                self.skipping = true;
                self.len = 0;
                return Some(Err(FrameError::Overlong));
            }
            self.buf[self.len] = byte;
            self.len += 1;
            return None;
        }
        let len = std::mem::take(&mut self.len);
        if std::mem::take(&mut self.skipping) || len == 0 {
            return None;
        }
        Some(self.decode(len))
    }

    fn decode(&mut self, len: usize) -> Result<&[u8], FrameError> {
        let report =
            cobs::decode(&self.buf[..len], &mut self.payload).map_err(|_| FrameError::Encoding)?;
        let n = report.frame_size();
        if n < CRC {
            return Err(FrameError::Short);
        }
        let (payload, crc) = self.payload[..n].split_at(n - CRC);
        let crc = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
        if crc32fast::hash(payload) != crc {
            return Err(FrameError::Crc);
        }
        Ok(payload)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frames_of(bytes: &[u8]) -> Vec<Result<Vec<u8>, FrameError>> {
        let mut reader = FrameReader::new();
        bytes
            .iter()
            .filter_map(|&b| reader.push(b).map(|r| r.map(<[u8]>::to_vec)))
            .collect()
    }

    #[test]
    fn a_frame_round_trips_and_has_no_zero_inside() {
        let payload: Vec<u8> = (0..=191u8).map(|i| i.wrapping_mul(37) % 3).collect();
        let mut wire = [0u8; MAX_WIRE];
        let n = encode_frame(&payload, &mut wire);
        assert!(!wire[..n - 1].contains(&0), "a zero inside the frame");
        assert_eq!(wire[n - 1], 0);
        assert!(n <= MAX_WIRE);
        assert_eq!(frames_of(&wire[..n]), vec![Ok(payload)]);
    }

    #[test]
    fn the_reader_resynchronises_after_garbage() {
        let mut wire = [0u8; MAX_WIRE];
        let n = encode_frame(b"hello", &mut wire);
        let mut bytes = vec![7, 9, 200, 13];
        bytes.push(0); // the garbage ends at a zero: one bad frame
        bytes.extend_from_slice(&wire[..n]);
        bytes.extend(std::iter::repeat_n(5u8, 3 * MAX_WIRE)); // an overlong run
        bytes.push(0);
        bytes.extend_from_slice(&wire[..n]);
        let frames = frames_of(&bytes);
        assert_eq!(frames.len(), 4, "{frames:?}");
        assert!(frames[0].is_err());
        assert_eq!(frames[1], Ok(b"hello".to_vec()));
        assert_eq!(frames[2], Err(FrameError::Overlong));
        assert_eq!(frames[3], Ok(b"hello".to_vec()));
    }

    #[test]
    fn a_flipped_bit_is_a_crc_or_encoding_error() {
        let mut wire = [0u8; MAX_WIRE];
        let n = encode_frame(b"joint set points", &mut wire);
        for bit in 0..(n - 1) * 8 {
            let mut bad = wire;
            bad[bit / 8] ^= 1 << (bit % 8);
            let frames = frames_of(&bad[..n]);
            assert!(frames.iter().all(Result::is_err), "bit {bit}: {frames:?}");
        }
    }
}
