//! The ROS 2 `cdr` message encoding (OMG XCDR1, little endian) for the few
//! field types fprog's trace messages use: `float64`, `uint32`, `string`, and
//! fixed arrays of them.
//!
//! Invariants:
//! - A message starts with the 4-byte encapsulation header `00 01 00 00`
//!   (CDR, little endian); every primitive is aligned to its own size
//!   (at most 8), counted from the end of that header.
//! - A `string` is a `uint32` length that counts the terminating NUL, the
//!   UTF-8 bytes, then the NUL. Fixed arrays (`float64[6]`) have no length.
//! - [`Writer`] appends to a caller's reused buffer (alone in it, or at its
//!   end: alignment counts from the message's own header) and allocates
//!   nothing once the buffer has grown to a message's size; [`Reader`] reports a short or
//!   malformed message as an error, never a panic.

/// The encapsulation header: representation CDR_LE, no options.
const HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Writes one message into a buffer: a buffer of its own ([`Writer::new`])
/// or the end of a longer one ([`Writer::append`], the open chunk of a trace).
pub struct Writer<'a> {
    out: &'a mut Vec<u8>,
    /// Where the message's fields begin in `out` (after its header): the
    /// origin of the alignment.
    base: usize,
}

/// Zero bytes to pad with (at most 7 are needed).
const ZEROS: [u8; 8] = [0; 8];

impl<'a> Writer<'a> {
    /// Clears `out` and writes the encapsulation header.
    pub fn new(out: &'a mut Vec<u8>) -> Writer<'a> {
        out.clear();
        Writer::append(out)
    }

    /// Writes the encapsulation header at the end of `out`: the message
    /// follows what `out` holds.
    pub fn append(out: &'a mut Vec<u8>) -> Writer<'a> {
        out.extend_from_slice(&HEADER);
        let base = out.len();
        Writer { out, base }
    }

    fn align(&mut self, size: usize) {
        let offset = self.out.len() - self.base;
        let pad = (size - offset % size) % size;
        self.out.extend_from_slice(&ZEROS[..pad]);
    }

    /// Pads to `size` (a power of two up to 8) as the next field of that
    /// size would.
    pub fn pad_to(&mut self, size: usize) {
        self.align(size);
    }

    /// Bytes already encoded, as they are: a run of fields encoded before at
    /// the same offset from the message's start (so with the same padding).
    pub fn raw(&mut self, bytes: &[u8]) {
        self.out.extend_from_slice(bytes);
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.out.extend_from_slice(&v.to_le_bytes());
    }

    /// A fixed array `float64[N]`.
    pub fn f64s(&mut self, values: &[f64]) {
        self.align(8);
        for v in values {
            self.out.extend_from_slice(&v.to_le_bytes());
        }
    }

    /// `N` `float64` values one after another, `M` = 8 `N` bytes: fixed
    /// arrays `float64[K]` in a row (no padding between them), as
    /// [`Writer::f64s`] writes each, in one copy.
    pub fn f64_array<const N: usize, const M: usize>(&mut self, values: &[f64; N]) {
        const { assert!(M == 8 * N, "M must be 8 N") };
        self.align(8);
        let mut bytes = [0u8; M];
        for (b, v) in bytes.chunks_exact_mut(8).zip(values) {
            b.copy_from_slice(&v.to_le_bytes());
        }
        self.out.extend_from_slice(&bytes);
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.out.extend_from_slice(&v.to_le_bytes());
    }

    /// A `string`. A string longer than `u32::MAX - 1` bytes is cut there.
    pub fn string(&mut self, s: &str) {
        let bytes = &s.as_bytes()[..s.len().min(u32::MAX as usize - 1)];
        self.u32(bytes.len() as u32 + 1);
        self.out.extend_from_slice(bytes);
        self.out.push(0);
    }
}

/// Reads one message field by field, in the order it was written.
pub struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    /// Checks the encapsulation header.
    pub fn new(data: &'a [u8]) -> Result<Reader<'a>, String> {
        match data.get(..HEADER.len()) {
            Some(h) if h[0] == 0x00 && h[1] == 0x01 => Ok(Reader {
                data: &data[HEADER.len()..],
                at: 0,
            }),
            Some(h) => Err(format!(
                "unsupported CDR representation {:02x}{:02x} (only little-endian CDR)",
                h[0], h[1]
            )),
            None => Err("shorter than the CDR header".into()),
        }
    }

    fn take(&mut self, size: usize, align: usize) -> Result<&'a [u8], String> {
        let start = self.at.div_ceil(align) * align;
        let bytes = start
            .checked_add(size)
            .and_then(|end| self.data.get(start..end))
            .ok_or_else(|| format!("message ends at byte {} of a field", self.data.len()))?;
        self.at = start + size;
        Ok(bytes)
    }

    /// A `float64`.
    pub fn f64(&mut self) -> Result<f64, String> {
        let b = self.take(8, 8)?;
        Ok(f64::from_le_bytes(b.try_into().expect("8 bytes")))
    }

    /// A fixed array `float64[N]`.
    pub fn f64s<const N: usize>(&mut self) -> Result<[f64; N], String> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64()?;
        }
        Ok(out)
    }

    /// A `uint32`.
    pub fn u32(&mut self) -> Result<u32, String> {
        let b = self.take(4, 4)?;
        Ok(u32::from_le_bytes(b.try_into().expect("4 bytes")))
    }

    /// A `string` (borrowed from the message).
    pub fn string(&mut self) -> Result<&'a str, String> {
        let len = self.u32()? as usize;
        let bytes = self.take(len, 1)?;
        match bytes.split_last() {
            Some((0, text)) => std::str::from_utf8(text).map_err(|e| e.to_string()),
            _ => Err("a string without its terminating NUL".into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_follows_xcdr1_alignment() {
        let mut buffer = Vec::new();
        let mut w = Writer::new(&mut buffer);
        w.u32(7);
        w.f64(1.5);
        w.string("ab");
        w.f64s(&[2.0]);
        w.f64_array::<2, 16>(&[3.0, 4.0]);
        let mut expected = vec![0, 1, 0, 0];
        expected.extend_from_slice(&7u32.to_le_bytes());
        expected.extend_from_slice(&[0; 4]); // pad to 8
        expected.extend_from_slice(&1.5f64.to_le_bytes());
        expected.extend_from_slice(&3u32.to_le_bytes());
        expected.extend_from_slice(b"ab\0");
        expected.extend_from_slice(&[0; 1]); // offset 23 -> 24
        expected.extend_from_slice(&2.0f64.to_le_bytes());
        expected.extend_from_slice(&3.0f64.to_le_bytes());
        expected.extend_from_slice(&4.0f64.to_le_bytes());
        assert_eq!(buffer, expected);

        let mut r = Reader::new(&buffer).unwrap();
        assert_eq!(r.u32(), Ok(7));
        assert_eq!(r.f64(), Ok(1.5));
        assert_eq!(r.string(), Ok("ab"));
        assert_eq!(r.f64s::<1>(), Ok([2.0]));
        assert_eq!(r.f64s::<2>(), Ok([3.0, 4.0]));
        assert!(r.f64().is_err(), "reading past the end is an error");
    }

    #[test]
    fn an_appended_message_aligns_from_its_own_header() {
        let mut alone = Vec::new();
        let mut w = Writer::new(&mut alone);
        w.u32(7);
        w.string("abc");
        w.f64s(&[1.0, 2.0]);
        let mut shared = vec![9u8; 3];
        let mut w = Writer::append(&mut shared);
        w.u32(7);
        w.string("abc");
        w.f64s(&[1.0, 2.0]);
        assert_eq!(&shared[..3], &[9, 9, 9]);
        assert_eq!(&shared[3..], &alone[..]);
    }

    #[test]
    fn malformed_messages_are_errors() {
        assert!(Reader::new(&[0, 1]).is_err());
        assert!(Reader::new(&[0, 0, 0, 0]).is_err(), "big endian refused");
        let mut r = Reader::new(&[0, 1, 0, 0, 9, 0, 0, 0, b'a']).unwrap();
        assert!(r.string().is_err(), "length beyond the message");
        let mut r = Reader::new(&[0, 1, 0, 0, 1, 0, 0, 0, b'a']).unwrap();
        assert!(r.string().is_err(), "no NUL");
    }
}
