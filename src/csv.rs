//! CSV time series (MODEL.md §9): a header line, then one row per sample, numbers in the
//! shortest form that reads back to the same `f64`.
//!
//! One writer for every runtime (`amsim simulate`/`compare`, `amsim run` and its recovery of a
//! killed run's plant log): [`RowFormatter`] formats with `zmij` (shortest round trip, measured
//! against `ryu` and `std` in `benches/csv_format.rs`, docs/performance.md), and
//! [`CsvStream`] formats on its own thread while the loop runs, into an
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
use std::path::{Path, PathBuf};
use std::sync::mpsc;

/// Longest cell [`RowFormatter`] writes (`-2.2250738585072014e-308`), plus its separator.
pub const MAX_CELL_BYTES: usize = 25;

/// Formats rows into a byte buffer.
#[derive(Default)]
pub struct RowFormatter {
    buf: zmij::Buffer,
}

impl RowFormatter {
    /// A formatter.
    pub fn new() -> Self {
        Self::default()
    }

    /// Append one number in the CSV spelling.
    #[inline]
    pub fn push_f64(&mut self, out: &mut Vec<u8>, v: f64) {
        let s = self.buf.format(v).as_bytes();
        let s = s.strip_suffix(b".0").unwrap_or(s);
        out.extend_from_slice(s);
    }

    /// Append `row` and its newline.
    #[inline]
    pub fn push_row(&mut self, out: &mut Vec<u8>, row: &Sample) {
        for (i, v) in row.values().iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            self.push_f64(out, *v);
        }
        out.push(b'\n');
    }
}

/// The header line with its newline.
pub fn header() -> String {
    COLUMNS.join(",") + "\n"
}

/// Write `rows` as CSV to `w`.
pub fn write_rows<W: Write>(mut w: W, rows: &[Sample]) -> io::Result<()> {
    w.write_all(header().as_bytes())?;
    let mut f = RowFormatter::new();
    let mut line = Vec::with_capacity(1 << 16);
    for chunk in rows.chunks(64) {
        line.clear();
        for r in chunk {
            f.push_row(&mut line, r);
        }
        w.write_all(&line)?;
    }
    w.flush()
}

/// Write `rows` to the file `path` atomically (complete under its name, or not at all).
pub fn write_file(path: &Path, rows: &[Sample]) -> io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    write_rows(&mut f, rows)?;
    f.commit()
}

/// Rows per chunk handed to the writer thread.
const CHUNK: usize = 2048;
/// Chunks in flight (bounded: a slow disk slows the loop instead of filling memory).
const IN_FLIGHT: usize = 4;

/// A CSV written on its own thread from rows pushed one at a time: the loop hands over chunks
/// of [`CHUNK`] rows through a bounded channel and gets the emptied buffers back, so memory is
/// a few chunks whatever the run's length.
pub struct CsvStream {
    path: PathBuf,
    chunk: Vec<Sample>,
    tx: Option<mpsc::SyncSender<Vec<Sample>>>,
    recycled: mpsc::Receiver<Vec<Sample>>,
    writer: Option<std::thread::JoinHandle<io::Result<u64>>>,
}

impl CsvStream {
    /// Start writing `path` (atomically: it appears when [`Self::finish`] succeeds).
    pub fn create(path: &Path) -> io::Result<Self> {
        Self::create_with(path, AtomicFile::create(path)?)
    }

    /// Start writing the CSV into `sink` (named `path` in messages). [`Self::finish`] calls
    /// `commit` on it.
    pub fn create_with<S: Sink>(path: &Path, mut sink: S) -> io::Result<Self> {
        let (tx, rx) = mpsc::sync_channel::<Vec<Sample>>(IN_FLIGHT);
        let (back_tx, recycled) = mpsc::channel::<Vec<Sample>>();
        let writer = std::thread::Builder::new()
            .name("csv-writer".into())
            .spawn(move || -> io::Result<u64> {
                let mut f = RowFormatter::new();
                let mut bytes = Vec::with_capacity(CHUNK * NUM_COLUMNS * 20);
                bytes.extend_from_slice(header().as_bytes());
                let mut written = 0u64;
                for chunk in rx {
                    for r in &chunk {
                        f.push_row(&mut bytes, r);
                    }
                    sink.write_all(&bytes)?;
                    written += bytes.len() as u64;
                    bytes.clear();
                    // The loop may have finished and dropped its receiver: nothing to recycle.
                    let _ = back_tx.send(chunk);
                }
                if !bytes.is_empty() {
                    sink.write_all(&bytes)?;
                    written += bytes.len() as u64;
                }
                sink.commit()?;
                Ok(written)
            })?;
        Ok(Self {
            path: path.to_path_buf(),
            chunk: Vec::with_capacity(CHUNK),
            tx: Some(tx),
            recycled,
            writer: Some(writer),
        })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Queue one row. Blocks while [`IN_FLIGHT`] chunks wait for the writer. Returns `false`
    /// once the writer has failed (the error is reported by [`Self::finish`]).
    #[inline]
    pub fn push(&mut self, row: &Sample) -> bool {
        self.chunk.push(*row);
        if self.chunk.len() == CHUNK {
            return self.send();
        }
        true
    }

    /// Hand the rows queued so far to the writer now (instead of when a chunk is full), so that
    /// it formats them while the caller does something else. Returns `false` once the writer
    /// has failed.
    pub fn flush(&mut self) -> bool {
        if self.chunk.is_empty() {
            return self.tx.is_some();
        }
        self.send()
    }

    fn send(&mut self) -> bool {
        let Some(tx) = &self.tx else {
            return false;
        };
        let next = self
            .recycled
            .try_recv()
            .map(|mut v| {
                v.clear();
                v
            })
            .unwrap_or_else(|_| Vec::with_capacity(CHUNK));
        let full = std::mem::replace(&mut self.chunk, next);
        if tx.send(full).is_err() {
            // The writer stopped on an error.
            self.tx = None;
            return false;
        }
        true
    }

    /// Write the remaining rows, close and commit the file; the bytes written.
    pub fn finish(mut self) -> io::Result<u64> {
        if !self.chunk.is_empty() {
            self.send();
        }
        self.tx = None;
        match self.writer.take().expect("finished once").join() {
            Ok(r) => r,
            Err(_) => Err(io::Error::other("the CSV writer thread panicked")),
        }
    }
}

impl Drop for CsvStream {
    fn drop(&mut self) {
        // Not finished (an error or panic upstream): stop the writer; its sink drops without a
        // commit and removes the temporary.
        self.tx = None;
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }
}

/// Where a [`CsvStream`] writes: bytes, then a commit that makes them visible.
pub trait Sink: Write + Send + 'static {
    /// Finish: make what was written visible under its final name.
    fn commit(self) -> io::Result<()>;
}

impl Sink for AtomicFile {
    fn commit(self) -> io::Result<()> {
        AtomicFile::commit(self)
    }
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
        let mut out = Vec::new();
        RowFormatter::new().push_f64(&mut out, v);
        String::from_utf8(out).unwrap()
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

    /// A sink that fails after `limit` bytes, like a full disk.
    struct Full {
        limit: usize,
        written: usize,
    }
    impl Write for Full {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            if self.written + buf.len() > self.limit {
                return Err(io::Error::from_raw_os_error(28)); // ENOSPC
            }
            self.written += buf.len();
            Ok(buf.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }
    impl Sink for Full {
        fn commit(self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_failing_sink_stops_the_stream_and_finish_reports_it() {
        let mut s = CsvStream::create_with(
            Path::new("x.csv"),
            Full {
                limit: 100_000,
                written: 0,
            },
        )
        .unwrap();
        let row = Sample {
            t: 0.123456789,
            ..Sample::default()
        };
        let mut refused = false;
        for _ in 0..200_000 {
            if !s.push(&row) {
                refused = true;
                break;
            }
        }
        assert!(
            refused,
            "the stream keeps accepting rows after its sink failed"
        );
        let e = s.finish().unwrap_err();
        assert_eq!(e.raw_os_error(), Some(28), "{e}");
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
