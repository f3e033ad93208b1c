//! Writing an RGB bitmap as a PNG file, with the encoder settings chosen for the plots.
//!
//! The plots are mostly white with thin lines and text. The Paeth filter on every row
//! compresses them nearly as well as the per-row adaptive choice (which tries all five filters
//! on every row) at a part of the cost; fdeflate (the `png` crate's `Compression::Fast`)
//! does the compression. Measured on the seven figures of `amsim simulate`
//! (docs/performance.md, "Plots"): 1.87 MB instead of 1.56 MB together; Sub and Up, cheaper
//! still, give 5.4 and 7.6 MB with fdeflate's fast mode.
//!
//! The file is put together here (signature, `IHDR`, one `IDAT`, `IEND`; PNG specification
//! §5, §11) rather than by the `png` crate, whose Paeth filter was half of the encoding's
//! instructions: [`paeth_row`] is written so that the compiler vectorises it (the predictor of
//! every byte depends only on the unfiltered bitmap). Tests decode the result with the `png`
//! crate.

use std::io::{self, Write};
use std::path::Path;

/// The PNG signature (specification §5.2).
const SIGNATURE: [u8; 8] = [137, 80, 78, 71, 13, 10, 26, 10];
/// Bytes per pixel (8-bit RGB).
const BPP: usize = 3;
/// Rows filtered before they are handed to the compressor together.
const BATCH: usize = 64;
/// The filter-type byte of a Paeth-filtered row (specification §9.2).
const PAETH: u8 = 4;

/// Write one chunk: length, type, data, CRC of type and data (specification §5.3).
fn chunk<W: Write>(w: &mut W, kind: &[u8; 4], data: &[u8]) -> io::Result<()> {
    let len = u32::try_from(data.len())
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "PNG chunk too long"))?;
    let mut crc = crc32fast::Hasher::new();
    crc.update(kind);
    crc.update(data);
    w.write_all(&len.to_be_bytes())?;
    w.write_all(kind)?;
    w.write_all(data)?;
    w.write_all(&crc.finalize().to_be_bytes())
}

/// The Paeth predictor (specification §9.4): of `a` (left), `b` (above), `c` (above left),
/// the one nearest to `a + b − c`, ties in that order. In stb_image's equivalent form
/// (public domain), without branches and with few operations, so that it vectorises well;
/// a test compares it with the specification's form on every input.
#[inline(always)]
fn predict(a: u8, b: u8, c: u8) -> u8 {
    let thresh = i16::from(c) * 3 - (i16::from(a) + i16::from(b));
    let (lo, hi) = (a.min(b), a.max(b));
    let t0 = if i16::from(hi) <= thresh { lo } else { c };
    if thresh <= i16::from(lo) {
        hi
    } else {
        t0
    }
}

/// Bytes filtered per step of [`paeth_row`]: fixed-size blocks the compiler vectorises.
const LANES: usize = 32;

/// Whether two blocks of `LANES + BPP` (35) bytes are equal: three 16-byte comparisons,
/// the last overlapping the second.
#[inline(always)]
fn same_35(p: &[u8], q: &[u8]) -> bool {
    const _: () = assert!(LANES + BPP == 35);
    let w = |s: &[u8], at: usize| u128::from_ne_bytes(s[at..at + 16].try_into().expect("16 bytes"));
    (w(p, 0) == w(q, 0)) & (w(p, 16) == w(q, 16)) & (w(p, 19) == w(q, 19))
}

/// Paeth-filter `row` (the row above: `prev`, zeros for the first) into `out`, all of one
/// length.
pub fn paeth_row(out: &mut [u8], row: &[u8], prev: &[u8]) {
    let n = row.len();
    assert!(out.len() == n && prev.len() == n && n >= BPP);
    // The first pixel has no left neighbours (a = c = 0): the predictor is the byte above.
    for i in 0..BPP {
        out[i] = row[i].wrapping_sub(prev[i]);
    }
    // Byte i (from BPP on) predicts from a = row[i − BPP], b = prev[i], c = prev[i − BPP].
    let (x, a) = (&row[BPP..], &row[..n - BPP]);
    let (b, c) = (&prev[BPP..], &prev[..n - BPP]);
    let o = &mut out[BPP..];
    let blocks = (n - BPP) / LANES * LANES;
    for k in (0..blocks).step_by(LANES) {
        let o: &mut [u8; LANES] = (&mut o[k..k + LANES]).try_into().expect("a block");
        // A block whose bytes and left neighbours equal those above (most of a plot's white)
        // filters to zeros: x = b and a = c make the predictor b.
        if same_35(&row[k..k + LANES + BPP], &prev[k..k + LANES + BPP]) {
            *o = [0; LANES];
            continue;
        }
        let x: &[u8; LANES] = x[k..k + LANES].try_into().expect("a block");
        let a: &[u8; LANES] = a[k..k + LANES].try_into().expect("a block");
        let b: &[u8; LANES] = b[k..k + LANES].try_into().expect("a block");
        let c: &[u8; LANES] = c[k..k + LANES].try_into().expect("a block");
        for j in 0..LANES {
            o[j] = x[j].wrapping_sub(predict(a[j], b[j], c[j]));
        }
    }
    for k in blocks..n - BPP {
        o[k] = x[k].wrapping_sub(predict(a[k], b[k], c[k]));
    }
}

/// Encode `rgb` (`width` × `height` pixels, 3 bytes each, rows top to bottom) as a PNG into `w`.
pub fn encode<W: Write>(mut w: W, rgb: &[u8], (width, height): (u32, u32)) -> io::Result<()> {
    let stride = width as usize * BPP;
    if width == 0 || height == 0 || rgb.len() != stride * height as usize {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "a {width} × {height} RGB bitmap has {} bytes, not the buffer's size {}",
                stride * height as usize,
                rgb.len()
            ),
        ));
    }
    w.write_all(&SIGNATURE)?;
    let mut ihdr = [0u8; 13];
    ihdr[..4].copy_from_slice(&width.to_be_bytes());
    ihdr[4..8].copy_from_slice(&height.to_be_bytes());
    // Bit depth 8, colour type 2 (RGB), deflate, adaptive filtering, no interlace.
    ihdr[8..].copy_from_slice(&[8, 2, 0, 0, 0]);
    chunk(&mut w, b"IHDR", &ihdr)?;
    let mut z = fdeflate::Compressor::new(Vec::with_capacity(rgb.len() / 16))?;
    let zero = vec![0u8; stride];
    let mut filtered = vec![0u8; BATCH * (stride + 1)];
    let rows: Vec<&[u8]> = rgb.chunks_exact(stride).collect();
    for (b, batch) in rows.chunks(BATCH).enumerate() {
        let mut used = 0;
        for (i, row) in batch.iter().enumerate() {
            let k = b * BATCH + i;
            let prev = if k == 0 { &zero[..] } else { rows[k - 1] };
            filtered[used] = PAETH;
            paeth_row(&mut filtered[used + 1..used + 1 + stride], row, prev);
            used += stride + 1;
        }
        z.write_data(&filtered[..used])?;
    }
    chunk(&mut w, b"IDAT", &z.finish()?)?;
    chunk(&mut w, b"IEND", &[])
}

/// Write `rgb` as the PNG file `path` (created or truncated).
pub fn write(path: &Path, rgb: &[u8], size: (u32, u32)) -> io::Result<()> {
    let mut f = io::BufWriter::new(std::fs::File::create(path)?);
    encode(&mut f, rgb, size)?;
    f.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Decode `bytes` with the `png` crate (it checks every CRC and the zlib checksum).
    fn decode(bytes: Vec<u8>) -> (u32, u32, Vec<u8>) {
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .expect("a PNG");
        let mut back = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut back).expect("a frame");
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        back.truncate(info.buffer_size());
        (info.width, info.height, back)
    }

    #[test]
    fn an_encoded_bitmap_decodes_to_the_same_pixels() {
        let (w, h) = (37u32, 11u32);
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i * 7 % 251) as u8).collect();
        let mut bytes = Vec::new();
        encode(&mut bytes, &rgb, (w, h)).expect("encoded");
        assert_eq!(decode(bytes), (w, h, rgb));
    }

    #[test]
    fn a_plot_like_bitmap_over_many_batches_decodes_to_the_same_pixels() {
        // White with lines, a dark band and noise; more rows than a batch, a part batch at
        // the end, and every Paeth tie (equal neighbours everywhere in the white).
        let (w, h) = (641u32, BATCH as u32 * 3 + 17);
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        let mut state = 12345u32;
        for y in 0..h as usize {
            for x in 0..w as usize {
                let i = (y * w as usize + x) * 3;
                let line = (x as f64 * 0.3 - y as f64).abs() < 1.5 || x == 100;
                let band = (90..110).contains(&y);
                if line || band {
                    rgb[i..i + 3].copy_from_slice(&[20, (x % 256) as u8, 200]);
                }
                if y > 150 {
                    state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                    rgb[i + (x % 3)] = (state >> 24) as u8;
                }
            }
        }
        let mut bytes = Vec::new();
        encode(&mut bytes, &rgb, (w, h)).expect("encoded");
        assert!(
            bytes.len() < rgb.len(),
            "{} bytes for {}",
            bytes.len(),
            rgb.len()
        );
        assert_eq!(decode(bytes), (w, h, rgb));
    }

    #[test]
    fn the_paeth_filter_follows_the_specification() {
        // The predictor written out as in PNG specification §9.4, on every neighbour triple.
        fn spec(a: u8, b: u8, c: u8) -> u8 {
            let p = i32::from(a) + i32::from(b) - i32::from(c);
            let (pa, pb, pc) = (
                (p - i32::from(a)).abs(),
                (p - i32::from(b)).abs(),
                (p - i32::from(c)).abs(),
            );
            if pa <= pb && pa <= pc {
                a
            } else if pb <= pc {
                b
            } else {
                c
            }
        }
        for a in 0..=255u8 {
            for b in 0..=255u8 {
                for c in 0..=255u8 {
                    assert_eq!(predict(a, b, c), spec(a, b, c), "{a} {b} {c}");
                }
            }
        }
    }

    #[test]
    fn a_wrong_buffer_size_is_an_error() {
        let err = encode(Vec::new(), &[0u8; 5], (2, 2)).unwrap_err();
        assert!(err.to_string().to_lowercase().contains("size"), "{err}");
    }
}
