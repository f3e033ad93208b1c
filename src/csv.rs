//! CSV time series (MODEL.md §9): a header line, then one row per sample, numbers in the
//! shortest form that reads back to the same `f64`.
//!
//! One writer for every runtime (`amsim simulate`/`compare`, `amsim run` and its recovery of a
//! killed run's plant log): [`RowFormatter`] formats with `zmij` (shortest round trip, measured
//! against `ryu` and `std` in `benches/whole_command.rs`, docs/performance.md), and
//! [`crate::csv_stream::CsvStream`] formats on its own threads while the loop runs, into an
//! [`crate::atomic::AtomicFile`].
//!
//! Spelling (docs/performance.md#csv): `zmij`'s shortest digits, with a trailing `.0` dropped so
//! integers read `5`, `0`, `-0` as before. Numbers of magnitude below 1e-5 or from 1e16 on are
//! written in exponent form (`1.5e-7`, `2.5e+16`) where `std`'s `Display` wrote every zero
//! (`0.00000015`); anything between is spelled as before, except an exact tie between two
//! shortest digit strings, where zmij (like Python's `repr`) writes `-1245589922904105.2` and
//! `std` wrote `…105.3`. Non-finite values are `NaN`, `inf`,
//! `-inf`. Every spelling parses back to the same bits with Rust's `str::parse`, NumPy and
//! pandas.

use crate::atomic::AtomicFile;
use amsim_controller::sample::{Sample, COLUMNS, NUM_COLUMNS};
use std::io::{self, BufRead, Write};
use std::path::Path;

/// Longest cell [`RowFormatter`] writes (`-2.2250738585072014e-308`), plus its separator.
pub const MAX_CELL_BYTES: usize = 25;
/// Longest row [`RowFormatter::format_row`] writes, with its newline.
pub const MAX_ROW_BYTES: usize = NUM_COLUMNS * MAX_CELL_BYTES;
/// Room a cell takes while being copied: fixed-size copies, longer than any cell.
const SLOT: usize = 32;

/// Formats rows into a byte buffer.
///
/// It keeps each column's last value and its spelling: a value equal to the one above it (17 %
/// of the paper run's cells: references, disturbances before their start, `F_meas`) is not
/// formatted again. Cells are moved with fixed-size copies into a buffer with room to spare
/// ([`Self::format_row`]) rather than one `memcpy` call each (docs/performance.md#csv).
pub struct RowFormatter {
    buf: zmij::Buffer,
    /// Per column: the last value's bits, its spelling (`SLOT` bytes, the first `len` used)
    /// and `len` (0: none yet).
    last: [u64; NUM_COLUMNS],
    cells: [[u8; SLOT]; NUM_COLUMNS],
    lens: [u8; NUM_COLUMNS],
}

impl Default for RowFormatter {
    fn default() -> Self {
        Self {
            buf: zmij::Buffer::new(),
            last: [0; NUM_COLUMNS],
            cells: [[0; SLOT]; NUM_COLUMNS],
            lens: [0; NUM_COLUMNS],
        }
    }
}

/// The CSV spelling of `v` from `buf`: zmij's shortest digits without a trailing `.0`.
#[inline]
fn spelling(buf: &mut zmij::Buffer, v: f64) -> &[u8] {
    let s = buf.format(v).as_bytes();
    s.strip_suffix(b".0").unwrap_or(s)
}

/// Copy `s` (at most [`SLOT`] bytes) to the start of `dst` (at least [`SLOT`] bytes) with two
/// overlapping fixed-size copies instead of a `memcpy` call; bytes of `dst` after `s.len()`
/// may change.
#[inline(always)]
fn copy_short(dst: &mut [u8], s: &[u8]) {
    let n = s.len();
    if n >= 16 {
        dst[..16].copy_from_slice(&s[..16]);
        dst[n - 16..n].copy_from_slice(&s[n - 16..]);
    } else if n >= 8 {
        dst[..8].copy_from_slice(&s[..8]);
        dst[n - 8..n].copy_from_slice(&s[n - 8..]);
    } else if n >= 4 {
        dst[..4].copy_from_slice(&s[..4]);
        dst[n - 4..n].copy_from_slice(&s[n - 4..]);
    } else {
        dst[..n].copy_from_slice(s);
    }
}

impl RowFormatter {
    /// A formatter.
    pub fn new() -> Self {
        Self::default()
    }

    /// Write `row` and its newline at the start of `dst`, which must hold at least
    /// [`room_for`]`(1)` bytes (it panics otherwise); the bytes written. Bytes after them may
    /// change.
    #[inline]
    pub fn format_row(&mut self, dst: &mut [u8], row: &Sample) -> usize {
        assert!(dst.len() >= room_for(1));
        let mut pos = 0;
        for (i, v) in row.values().into_iter().enumerate() {
            let bits = v.to_bits();
            if bits != self.last[i] || self.lens[i] == 0 {
                let s = spelling(&mut self.buf, v);
                copy_short(&mut self.cells[i], s);
                self.lens[i] = s.len() as u8;
                self.last[i] = bits;
            }
            dst[pos..pos + SLOT].copy_from_slice(&self.cells[i]);
            pos += usize::from(self.lens[i]);
            dst[pos] = b',';
            pos += 1;
        }
        dst[pos - 1] = b'\n';
        pos
    }

    /// Write `rows`, each with its newline, at the start of `dst`, which must hold at least
    /// [`room_for`]`(rows.len())` bytes; the bytes written.
    #[inline]
    pub fn format_rows(&mut self, dst: &mut [u8], rows: &[Sample]) -> usize {
        let mut len = 0;
        for r in rows {
            len += self.format_row(&mut dst[len..], r);
        }
        len
    }
}

/// Bytes a buffer needs for [`RowFormatter::format_rows`] of `rows` rows: the longest rows and
/// the room the last cell's fixed-size copy takes beyond its end.
pub const fn room_for(rows: usize) -> usize {
    rows * MAX_ROW_BYTES + SLOT - MAX_CELL_BYTES
}

/// The header line with its newline.
pub fn header() -> String {
    COLUMNS.join(",") + "\n"
}

/// Write `rows` as CSV to `w`.
pub fn write_rows<W: Write>(mut w: W, rows: &[Sample]) -> io::Result<()> {
    w.write_all(header().as_bytes())?;
    const ROWS: usize = 64;
    let mut f = RowFormatter::new();
    let mut buf = vec![0u8; room_for(ROWS)];
    for chunk in rows.chunks(ROWS) {
        let len = f.format_rows(&mut buf, chunk);
        w.write_all(&buf[..len])?;
    }
    w.flush()
}

/// Write `rows` to the file `path` atomically (complete under its name, or not at all).
pub fn write_file(path: &Path, rows: &[Sample]) -> io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    write_rows(&mut f, rows)?;
    f.commit()
}

/// A CSV that does not have the expected shape.
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    /// Reading failed.
    #[error("{path}: {source}")]
    Io {
        /// File.
        path: String,
        /// Cause.
        source: io::Error,
    },
    /// The header is not the column list of MODEL.md §9.
    #[error("{path}: line 1: header does not start with the amsim columns")]
    Header {
        /// File.
        path: String,
    },
    /// A cell is not a number.
    #[error("{path}: line {line}: column {column}: `{value}` is not a number")]
    Cell {
        /// File.
        path: String,
        /// 1-based line.
        line: usize,
        /// Column name.
        column: String,
        /// The text.
        value: String,
    },
}

/// Read a CSV written by [`write_rows`] (extra trailing columns are ignored).
pub fn read_file(path: &Path) -> Result<Vec<Sample>, CsvError> {
    let p = path.display().to_string();
    let io_err = |source| CsvError::Io {
        path: p.clone(),
        source,
    };
    let f = io::BufReader::new(std::fs::File::open(path).map_err(io_err)?);
    let mut rows = Vec::new();
    for (i, line) in f.lines().enumerate() {
        let line = line.map_err(io_err)?;
        if i == 0 {
            let head: Vec<&str> = line.split(',').take(NUM_COLUMNS).collect();
            if head != COLUMNS {
                return Err(CsvError::Header { path: p.clone() });
            }
            continue;
        }
        let mut v = [0.0; NUM_COLUMNS];
        let mut cells = line.split(',');
        for (j, slot) in v.iter_mut().enumerate() {
            let cell = cells.next().unwrap_or("");
            *slot = cell.parse().map_err(|_| CsvError::Cell {
                path: p.clone(),
                line: i + 1,
                column: COLUMNS[j].to_string(),
                value: cell.to_string(),
            })?;
        }
        rows.push(Sample::from_values(&v));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spell(v: f64) -> String {
        String::from_utf8(spelling(&mut zmij::Buffer::new(), v).to_vec()).unwrap()
    }

    #[test]
    fn spellings_are_shortest_and_integers_have_no_fraction() {
        assert_eq!(spell(5.0), "5");
        assert_eq!(spell(0.0), "0");
        assert_eq!(spell(-0.0), "-0");
        assert_eq!(spell(0.001), "0.001");
        assert_eq!(spell(1e-5), "0.00001");
        assert_eq!(spell(1.5e-7), "1.5e-7");
        assert_eq!(spell(2.5e16), "2.5e+16");
        assert_eq!(spell(123456.75), "123456.75");
        assert_eq!(spell(f64::NAN), "NaN");
        assert_eq!(spell(f64::NEG_INFINITY), "-inf");
        // Where std's Display writes no exponent, the spelling is std's.
        for v in [0.1, 1.0 / 3.0, -2.345678901234567, 1e15, 9.81, 0.00012345] {
            assert_eq!(spell(v), format!("{v}"));
        }
    }

    #[test]
    fn extreme_values_round_trip_bit_for_bit() {
        let vals = [
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE / 3.0,
            5e-324,
            f64::MAX,
            f64::MIN,
            1e300,
            -1e-300,
            0.1 + 0.2,
        ];
        for v in vals {
            let s = spell(v);
            assert!(s.len() < MAX_CELL_BYTES, "{s}");
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
        }
    }

    #[test]
    fn csv_round_trips_bit_for_bit() {
        let v: [f64; NUM_COLUMNS] =
            std::array::from_fn(|i| (i as f64 + 0.1).sqrt() * 1e-7 * (i as f64 - 20.0));
        let rows = vec![Sample::from_values(&v), Sample::default()];
        let dir = std::env::temp_dir().join(format!("amsim-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.csv");
        write_file(&path, &rows).unwrap();
        let back = read_file(&path).unwrap();
        assert_eq!(back.len(), 2);
        for (a, b) in back.iter().zip(&rows) {
            let (a, b) = (a.values(), b.values());
            assert!(a
                .iter()
                .zip(b.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits()));
        }
        std::fs::remove_dir_all(dir).unwrap();
    }
}
