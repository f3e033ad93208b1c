//! Writing an RGB bitmap as a PNG file, with the encoder settings chosen for the plots.
//!
//! The plots are mostly white with thin lines and text. The Paeth filter on every row
//! compresses them nearly as well as the per-row adaptive choice (which tries all five filters
//! on every row) at a part of the cost; fdeflate's fast mode (`png::Compression::Fast`, as
//! before) does the compression. Measured on the seven figures of `amsim simulate`
//! (docs/performance.md, "Plots"): 1.87 MB instead of 1.56 MB together; Sub and Up, cheaper
//! still, give 5.4 and 7.6 MB with fdeflate's fast mode.

use std::io::{self, Write};
use std::path::Path;

/// The filter every row gets.
pub const FILTER: png::FilterType = png::FilterType::Paeth;

/// Encode `rgb` (`width` × `height` pixels, 3 bytes each, rows top to bottom) as a PNG into `w`.
pub fn encode<W: Write>(w: W, rgb: &[u8], (width, height): (u32, u32)) -> io::Result<()> {
    let mut e = png::Encoder::new(w, width, height);
    e.set_color(png::ColorType::Rgb);
    e.set_depth(png::BitDepth::Eight);
    e.set_compression(png::Compression::Fast);
    e.set_filter(FILTER);
    e.set_adaptive_filter(png::AdaptiveFilterType::NonAdaptive);
    let mut writer = e.write_header().map_err(io::Error::other)?;
    writer.write_image_data(rgb).map_err(io::Error::other)?;
    writer.finish().map_err(io::Error::other)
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

    #[test]
    fn an_encoded_bitmap_decodes_to_the_same_pixels() {
        let (w, h) = (37u32, 11u32);
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i * 7 % 251) as u8).collect();
        let mut bytes = Vec::new();
        encode(&mut bytes, &rgb, (w, h)).expect("encoded");
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .expect("a PNG");
        let mut back = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut back).expect("a frame");
        assert_eq!((info.width, info.height), (w, h));
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(&back[..info.buffer_size()], &rgb[..]);
    }

    #[test]
    fn a_wrong_buffer_size_is_an_error() {
        let err = encode(Vec::new(), &[0u8; 5], (2, 2)).unwrap_err();
        assert!(err.to_string().to_lowercase().contains("size"), "{err}");
    }
}
