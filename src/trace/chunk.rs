//! The records of one MCAP chunk, checked before they are trusted.
//!
//! The `mcap` crate's `ChunkReader` (0.23.4) takes the length of each record
//! inside a chunk from the decompressed bytes and grows its output buffer to
//! it before the chunk's CRC is checked: one flipped bit in a compressed
//! chunk made it ask for exabytes (an abort) or overflow the capacity (a
//! panic). Here a chunk is decompressed whole into a buffer no larger than
//! it can be, its CRC is checked, and only then are its records cut out,
//! each length checked against the bytes that are left.
//!
//! Invariants:
//! - No allocation is sized by a number read from the file before that
//!   number has been checked against [`MAX_UNCOMPRESSED`] and against what
//!   the chunk's compressed bytes can hold (lz4 expands at most 255 times;
//!   an uncompressed chunk holds its own length).
//! - The decompressors write at most the declared size plus one byte (so
//!   that a chunk longer than it says is seen), whatever the data claims.
//! - A record is returned only if the whole chunk decompressed to exactly
//!   its declared size with a matching CRC (when the CRC is not zero, which
//!   MCAP reserves for "not computed"), and every record's length fits.

use std::io::Read;

use mcap::records::{ChunkHeader, Record};

/// The largest uncompressed chunk taken: fprog writes chunks of 128 KiB
/// (one message more at most); other tools write a few MiB.
pub const MAX_UNCOMPRESSED: u64 = 64 << 20;

/// lz4's largest expansion: a match of 255 bytes per byte of input, at best.
const LZ4_MAX_RATIO: u64 = 255;

/// An opcode and a length before each record.
const RECORD_PREFIX: usize = 1 + 8;

/// The records of the chunk `header`, `data` (its compressed bytes), or why
/// it is damaged.
pub fn records<'a>(
    header: &ChunkHeader,
    data: &[u8],
    out: &'a mut Vec<u8>,
) -> Result<Vec<Record<'a>>, String> {
    check_sizes(header, data)?;
    decompress(header, data, out)?;
    if out.len() as u64 != header.uncompressed_size {
        return Err(format!(
            "it decompresses to {} bytes, not the {} its header gives",
            out.len(),
            header.uncompressed_size
        ));
    }
    if header.uncompressed_crc != 0 {
        let crc = crc32fast::hash(out);
        if crc != header.uncompressed_crc {
            return Err(format!(
                "CRC {crc:#010x} of its contents, not the {:#010x} its header gives",
                header.uncompressed_crc
            ));
        }
    }
    split(out)
}

/// The chunk's declared sizes against its bytes and the bounds.
fn check_sizes(header: &ChunkHeader, data: &[u8]) -> Result<(), String> {
    let (compressed, uncompressed) = (header.compressed_size, header.uncompressed_size);
    if compressed != data.len() as u64 {
        return Err(format!(
            "its header gives {compressed} compressed bytes, the record holds {}",
            data.len()
        ));
    }
    if uncompressed > MAX_UNCOMPRESSED {
        return Err(format!(
            "its header gives {uncompressed} uncompressed bytes, more than the \
             {MAX_UNCOMPRESSED} read"
        ));
    }
    let most = match header.compression.as_str() {
        "" => compressed,
        "lz4" => compressed.saturating_mul(LZ4_MAX_RATIO),
        "zstd" => MAX_UNCOMPRESSED,
        other => return Err(format!("unknown compression `{other}`")),
    };
    if uncompressed > most {
        return Err(format!(
            "its header gives {uncompressed} uncompressed bytes, more than its \
             {compressed} {} bytes can hold",
            header.compression
        ));
    }
    Ok(())
}

/// Decompresses `data` into `out`: at most one byte more than declared.
fn decompress(header: &ChunkHeader, data: &[u8], out: &mut Vec<u8>) -> Result<(), String> {
    out.clear();
    // The declared size has been bounded (check_sizes).
    let size = header.uncompressed_size as usize;
    let limit = header.uncompressed_size + 1;
    let result = match header.compression.as_str() {
        "" => {
            out.extend_from_slice(data);
            Ok(())
        }
        "lz4" => {
            out.reserve(size);
            lz4::Decoder::new(data)
                .and_then(|d| d.take(limit).read_to_end(out))
                .map(drop)
        }
        _ => {
            out.reserve(size);
            zstd::stream::read::Decoder::with_buffer(data)
                .and_then(|mut d| {
                    // No window larger than the largest chunk taken.
                    d.window_log_max(26)?;
                    d.take(limit).read_to_end(out)
                })
                .map(drop)
        }
    };
    result.map_err(|e| format!("it does not decompress ({} data): {e}", header.compression))
}

/// Cuts the uncompressed chunk `bytes` into its records.
fn split(mut bytes: &[u8]) -> Result<Vec<Record<'_>>, String> {
    let mut records = Vec::new();
    while !bytes.is_empty() {
        let Some((prefix, rest)) = bytes.split_first_chunk::<RECORD_PREFIX>() else {
            return Err(format!(
                "it ends inside a record's header ({} bytes)",
                bytes.len()
            ));
        };
        let opcode = prefix[0];
        let mut len = [0u8; 8];
        len.copy_from_slice(&prefix[1..]);
        let len = u64::from_le_bytes(len);
        if len > rest.len() as u64 {
            return Err(format!(
                "a record (opcode {opcode:#04x}) claims {len} bytes, {} are left in the chunk",
                rest.len()
            ));
        }
        let (body, rest) = rest.split_at(len as usize);
        let record = mcap::parse_record(opcode, body)
            .map_err(|e| format!("a record (opcode {opcode:#04x}) does not parse: {e}"))?;
        records.push(record);
        bytes = rest;
    }
    Ok(records)
}
