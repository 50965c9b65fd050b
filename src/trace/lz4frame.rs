//! A chunk compressed as one LZ4 frame (the LZ4 frame format, which MCAP's
//! `lz4` compression names) in one call: independent blocks, each
//! compressed straight from the chunk by the block compressor, with the
//! frame's header and block sizes written here.
//!
//! The streaming frame encoder (`lz4::Encoder`, liblz4's `LZ4F_*`) cut a
//! chunk into linked 64 KiB blocks and, after each, copied the 64 KiB
//! window it links to into a buffer of its own (`LZ4_saveDict`); it also
//! built and initialised a context per chunk. A whole chunk up to 4 MiB
//! is one block here: the same compressor (`LZ4_compress_fast` at the
//! acceleration liblz4's frame API gives the level, or `LZ4_compress_HC`)
//! with its whole 64 KiB window over the chunk, and nothing copied.
//!
//! Invariants:
//! - The output is what `LZ4F_compressFrame` writes for the same input,
//!   level, maximum block size and independent blocks (no checksums, no
//!   content size): header `04 22 4D 18`, FLG, BD, the header checksum
//!   (the second byte of the XXH32 of FLG and BD), the blocks, the end
//!   mark. A block that does not get smaller is stored (its size with the
//!   high bit set), as liblz4 does.
//! - The maximum block size is the smallest of 64 KiB, 256 KiB, 1 MiB and
//!   4 MiB that holds the chunk; a chunk over 4 MiB is several 4 MiB blocks.
//! - `out` is grown to the bound once and reused: no allocation, and no
//!   zeroing, for a chunk no larger than an earlier one.

use std::io;

use lz4::block::{compress_bound, compress_to_buffer, CompressionMode};

/// The frame's magic number, little endian.
const MAGIC: [u8; 4] = [0x04, 0x22, 0x4D, 0x18];

/// FLG: version 01, independent blocks, no block or content checksum, no
/// content size, no dictionary.
const FLG: u8 = 0b0110_0000;

/// The maximum block sizes of the frame format by their BD code (4 to 7).
const BLOCK_SIZES: [(u8, usize); 4] = [(4, 64 << 10), (5, 256 << 10), (6, 1 << 20), (7, 4 << 20)];

/// A block stored uncompressed: this bit set in its size.
const STORED: u32 = 0x8000_0000;

/// The frame header's bytes before its blocks: magic, FLG, BD, checksum.
const HEADER: usize = 7;

/// The block compressor and its setting for a frame level, as liblz4's
/// frame API maps it: below 3 the fast compressor with acceleration
/// `1 - level` for a negative level (1 otherwise), from 3 the
/// high-compression one at that level.
fn mode(level: i32) -> CompressionMode {
    if level >= 3 {
        CompressionMode::HIGHCOMPRESSION(level)
    } else if level < 0 {
        CompressionMode::FAST(level.saturating_neg().saturating_add(1))
    } else {
        CompressionMode::FAST(1)
    }
}

/// XXH32 with seed 0 of fewer than 16 bytes (the frame descriptor's
/// checksum is over two here).
fn xxh32_short(data: &[u8]) -> u32 {
    const P1: u32 = 2_654_435_761;
    const P2: u32 = 2_246_822_519;
    const P3: u32 = 3_266_489_917;
    const P4: u32 = 668_265_263;
    const P5: u32 = 374_761_393;
    debug_assert!(data.len() < 16);
    let mut h = P5.wrapping_add(data.len() as u32);
    let mut words = data.chunks_exact(4);
    for w in &mut words {
        let k = u32::from_le_bytes([w[0], w[1], w[2], w[3]]);
        h = h
            .wrapping_add(k.wrapping_mul(P3))
            .rotate_left(17)
            .wrapping_mul(P4);
    }
    for &b in words.remainder() {
        h = h
            .wrapping_add(u32::from(b).wrapping_mul(P5))
            .rotate_left(11)
            .wrapping_mul(P1);
    }
    h ^= h >> 15;
    h = h.wrapping_mul(P2);
    h ^= h >> 13;
    h = h.wrapping_mul(P3);
    h ^ (h >> 16)
}

/// The BD code and size of the smallest maximum block size that holds
/// `len` bytes (the largest for more).
fn block_size(len: usize) -> (u8, usize) {
    BLOCK_SIZES
        .iter()
        .copied()
        .find(|&(_, size)| len <= size)
        .unwrap_or(BLOCK_SIZES[BLOCK_SIZES.len() - 1])
}

/// Compresses `raw` as one LZ4 frame at `level` into `out` (its length
/// left at least the bound, for the next chunk); returns the frame's
/// length: the frame is `out[..length]`.
pub fn compress_frame(raw: &[u8], level: i32, out: &mut Vec<u8>) -> io::Result<usize> {
    let (code, size) = block_size(raw.len());
    let blocks = raw.len().div_ceil(size);
    let bound = compress_bound(size.min(raw.len()))?;
    let need = HEADER + blocks * (4 + bound) + 4;
    if out.len() < need {
        out.resize(need, 0);
    }
    let bd = code << 4;
    out[..4].copy_from_slice(&MAGIC);
    out[4] = FLG;
    out[5] = bd;
    out[6] = (xxh32_short(&[FLG, bd]) >> 8) as u8;
    let mut at = HEADER;
    let mode = Some(mode(level));
    for block in raw.chunks(size) {
        let body = at + 4;
        let n = compress_to_buffer(block, mode, false, &mut out[body..body + bound])?;
        let head = if n == 0 || n >= block.len() {
            out[body..body + block.len()].copy_from_slice(block);
            block.len() as u32 | STORED
        } else {
            n as u32
        };
        out[at..body].copy_from_slice(&head.to_le_bytes());
        at = body + (head & !STORED) as usize;
    }
    out[at..at + 4].copy_from_slice(&[0; 4]); // end mark
    Ok(at + 4)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Read, Write};

    /// What liblz4's frame encoder writes with independent blocks of
    /// `size` at most.
    fn by_liblz4(raw: &[u8], level: i32, size: lz4::BlockSize) -> Vec<u8> {
        let mut encoder = lz4::EncoderBuilder::new()
            .level(level as u32)
            .block_size(size)
            .block_mode(lz4::BlockMode::Independent)
            .checksum(lz4::ContentChecksum::NoChecksum)
            .block_checksum(lz4::liblz4::BlockChecksum::NoBlockChecksum)
            .build(Vec::new())
            .expect("encoder");
        encoder.write_all(raw).expect("write");
        let (out, result) = encoder.finish();
        result.expect("finish");
        out
    }

    fn decoded(frame: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        lz4::Decoder::new(frame)
            .expect("decoder")
            .read_to_end(&mut out)
            .expect("decode");
        out
    }

    /// Bytes like a trace's: repeating records with slowly changing values.
    fn chunk_like(len: usize) -> Vec<u8> {
        let mut out = Vec::with_capacity(len + 64);
        let mut k = 0u64;
        while out.len() < len {
            out.extend_from_slice(b"\x05message");
            out.extend_from_slice(&(k as f64 * 1e-3).sin().to_le_bytes());
            out.extend_from_slice(&k.to_le_bytes());
            k += 1;
        }
        out.truncate(len);
        out
    }

    #[test]
    fn frames_are_liblz4s_bit_for_bit() {
        let cases = [
            (100, lz4::BlockSize::Max64KB),
            (64 << 10, lz4::BlockSize::Max64KB),
            ((128 << 10) + 700, lz4::BlockSize::Max256KB),
            (300 << 10, lz4::BlockSize::Max1MB),
        ];
        for (len, size) in cases {
            let raw = chunk_like(len);
            for level in [-8, -1, 0, 1, 4] {
                let mut out = Vec::new();
                let n = compress_frame(&raw, level, &mut out).expect("compress");
                assert_eq!(
                    out[..n],
                    by_liblz4(&raw, level, size.clone())[..],
                    "{len} bytes, level {level}"
                );
                assert_eq!(decoded(&out[..n]), raw, "{len} bytes, level {level}");
            }
        }
    }

    #[test]
    fn a_block_that_does_not_shrink_is_stored_and_a_large_chunk_split() {
        // xorshift noise does not compress
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        let noise: Vec<u8> = (0..5000)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x as u8
            })
            .collect();
        let mut out = Vec::new();
        let n = compress_frame(&noise, -8, &mut out).expect("compress");
        let head = u32::from_le_bytes([out[7], out[8], out[9], out[10]]);
        assert_eq!(head, 5000 | STORED);
        assert_eq!(out[..n], by_liblz4(&noise, -8, lz4::BlockSize::Max64KB)[..]);
        assert_eq!(decoded(&out[..n]), noise);

        // over 4 MiB: two blocks; the buffer, reused, is not shrunk
        let raw = chunk_like((4 << 20) + 1000);
        let n = compress_frame(&raw, -8, &mut out).expect("compress");
        assert_eq!(out[5], 7 << 4);
        assert_eq!(decoded(&out[..n]), raw);
        let grown = out.len();
        let small = chunk_like(1000);
        let n = compress_frame(&small, -8, &mut out).expect("compress");
        assert_eq!(out.len(), grown);
        assert_eq!(decoded(&out[..n]), small);
    }

    #[test]
    fn the_header_checksum_is_xxh32s() {
        // XXH32 of the empty input and of "a", seed 0 (the reference values)
        assert_eq!(xxh32_short(b""), 0x02CC_5D05);
        assert_eq!(xxh32_short(b"a"), 0x550D_7456);
    }
}
