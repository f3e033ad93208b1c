//! CSV time series (MODEL.md §9): a header line, then one row per sample, numbers in the
//! shortest form that reads back to the same `f64`.

use amsim_controller::sample::{Sample, COLUMNS, NUM_COLUMNS};
use std::io::{self, BufRead, Write};
use std::path::Path;

/// Write `rows` as CSV to `w`.
pub fn write_rows<W: Write>(w: W, rows: &[Sample]) -> io::Result<()> {
    let mut w = io::BufWriter::with_capacity(1 << 20, w);
    writeln!(w, "{}", COLUMNS.join(","))?;
    let mut line = String::with_capacity(1024);
    for r in rows {
        line.clear();
        for (i, v) in r.values().iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            use std::fmt::Write as _;
            let _ = write!(line, "{v}");
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    w.flush()
}

/// Write `rows` to the file `path` (created or truncated).
pub fn write_file(path: &Path, rows: &[Sample]) -> io::Result<()> {
    write_rows(std::fs::File::create(path)?, rows)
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
