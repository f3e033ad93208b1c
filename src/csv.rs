//! CSV time series (MODEL.md §9): a header line, then one row per sample, numbers in the
//! shortest form that reads back to the same `f64`.
//!
//! One writer for every runtime (`amsim simulate`/`compare`, `amsim run` and its recovery of a
//! killed run's plant log): [`RowFormatter`] formats with `zmij` (shortest round trip, measured
//! against `ryu` and `std` in `benches/csv_format.rs`, docs/performance.md), and
//! [`CsvStream`] formats on its own threads while the loop runs, into an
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
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc, Condvar, Mutex};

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

    /// Append one number in the CSV spelling.
    #[inline]
    pub fn push_f64(&mut self, out: &mut Vec<u8>, v: f64) {
        out.extend_from_slice(spelling(&mut self.buf, v));
    }

    /// Write `row` and its newline at the start of `dst`, which must hold at least
    /// [`MAX_ROW_BYTES`] + 7 bytes (it panics otherwise); the bytes written. Bytes after them
    /// may change.
    #[inline]
    pub fn format_row(&mut self, dst: &mut [u8], row: &Sample) -> usize {
        assert!(dst.len() >= MAX_ROW_BYTES + SLOT - MAX_CELL_BYTES);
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

    /// Append `row` and its newline.
    #[inline]
    pub fn push_row(&mut self, out: &mut Vec<u8>, row: &Sample) {
        let at = out.len();
        out.resize(at + MAX_ROW_BYTES + SLOT, 0);
        let n = self.format_row(&mut out[at..], row);
        out.truncate(at + n);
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

/// Rows per chunk handed to the formatters.
const CHUNK: usize = 2048;
/// Chunks in flight (bounded: a slow disk slows the loop instead of filling memory).
const IN_FLIGHT: usize = 4;
/// Most formatter threads of one stream.
pub const MAX_FORMATTERS: usize = 4;

/// A CSV written on its own threads from rows pushed one at a time: the loop hands over chunks
/// of [`CHUNK`] rows through a bounded channel and gets the emptied buffers back, so memory is
/// a few chunks whatever the run's length.
///
/// With several formatter threads ([`Self::create_parallel`]) each takes the next chunk,
/// formats it and waits for its turn to write, so the file's bytes are the same as with one.
/// After [`Self::close`] the last formatter commits the file as soon as it has written the
/// last chunk, while the caller goes on (the plots); [`Self::finish`] waits for that.
pub struct CsvStream {
    path: PathBuf,
    chunk: Vec<Sample>,
    sent: u64,
    tx: Option<mpsc::SyncSender<(u64, Vec<Sample>)>>,
    recycled: mpsc::Receiver<Vec<Sample>>,
    formatters: Vec<std::thread::JoinHandle<()>>,
    state: Arc<dyn StreamEnd>,
}

/// What the formatters share: the sink and whose turn it is to write.
struct Turns<S> {
    state: Mutex<TurnState<S>>,
    turn: Condvar,
    /// Set by [`CsvStream::close`] before the channel closes: the last formatter commits.
    closed: AtomicBool,
}

struct TurnState<S> {
    /// The chunk to be written next.
    next: u64,
    /// Until committed.
    sink: Option<S>,
    written: u64,
    error: Option<io::Error>,
    /// Formatter threads still running.
    live: usize,
}

/// The type-erased end of a stream: closing it and its outcome.
trait StreamEnd: Send + Sync {
    fn mark_closed(&self);
    /// After every formatter has stopped: the bytes written, or the first error.
    fn outcome(&self) -> io::Result<u64>;
}

impl<S: Sink> Turns<S> {
    fn lock(&self) -> std::sync::MutexGuard<'_, TurnState<S>> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Commit the sink if the stream was closed, nothing failed and it is still open.
    fn commit_if_closed(&self, st: &mut TurnState<S>) {
        if !self.closed.load(Ordering::SeqCst) || st.error.is_some() {
            return;
        }
        if let Some(sink) = st.sink.take() {
            if let Err(e) = sink.commit() {
                st.error = Some(e);
            }
        }
    }
}

impl<S: Sink> StreamEnd for Turns<S> {
    fn mark_closed(&self) {
        self.closed.store(true, Ordering::SeqCst);
    }

    fn outcome(&self) -> io::Result<u64> {
        let mut st = self.lock();
        // No formatter left to commit (none could start, or all ended before the close).
        self.commit_if_closed(&mut st);
        match st.error.take() {
            Some(e) => Err(e),
            None => Ok(st.written),
        }
    }
}

impl CsvStream {
    /// Start writing `path` (atomically: it appears when [`Self::finish`] succeeds), formatted
    /// on one thread.
    pub fn create(path: &Path) -> io::Result<Self> {
        Self::create_parallel(path, 1)
    }

    /// [`Self::create`] with `formatters` threads (1 to [`MAX_FORMATTERS`]): worth it where
    /// a core is free beside the loop (`amsim simulate` on two cores, docs/performance.md).
    pub fn create_parallel(path: &Path, formatters: usize) -> io::Result<Self> {
        Self::create_with(path, AtomicFile::create(path)?, formatters)
    }

    /// Start writing the CSV into `sink` (named `path` in messages) with `formatters` threads.
    /// The stream calls `commit` on it once every row is written after [`Self::close`] or
    /// [`Self::finish`]; a stream dropped before never commits.
    pub fn create_with<S: Sink>(path: &Path, sink: S, formatters: usize) -> io::Result<Self> {
        let (tx, rx) = mpsc::sync_channel::<(u64, Vec<Sample>)>(IN_FLIGHT);
        let rx = Arc::new(Mutex::new(rx));
        let (back_tx, recycled) = mpsc::channel::<Vec<Sample>>();
        let turns = Arc::new(Turns {
            state: Mutex::new(TurnState {
                next: 0,
                sink: Some(sink),
                written: 0,
                error: None,
                live: 0,
            }),
            turn: Condvar::new(),
            closed: AtomicBool::new(false),
        });
        let mut threads = Vec::new();
        for i in 0..formatters.clamp(1, MAX_FORMATTERS) {
            let (rx, back_tx, t) = (Arc::clone(&rx), back_tx.clone(), Arc::clone(&turns));
            turns.lock().live += 1;
            let spawned = std::thread::Builder::new()
                .name(format!("csv-writer-{i}"))
                .spawn(move || format_chunks(&rx, &back_tx, &t));
            match spawned {
                Ok(t) => threads.push(t),
                Err(e) => {
                    turns.lock().live -= 1;
                    // Fewer threads than asked still write the file; none cannot.
                    if threads.is_empty() {
                        return Err(e);
                    }
                    break;
                }
            }
        }
        Ok(Self {
            path: path.to_path_buf(),
            chunk: Vec::with_capacity(CHUNK),
            sent: 0,
            tx: Some(tx),
            recycled,
            formatters: threads,
            state: turns,
        })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Queue one row. Blocks while [`IN_FLIGHT`] chunks wait for the formatters. Returns
    /// `false` once writing has failed (the error is reported by [`Self::finish`]) or the
    /// stream is closed.
    #[inline]
    pub fn push(&mut self, row: &Sample) -> bool {
        if self.tx.is_none() {
            return false;
        }
        self.chunk.push(*row);
        if self.chunk.len() == CHUNK {
            return self.send();
        }
        true
    }

    /// Hand the rows queued so far to the formatters now (instead of when a chunk is full), so
    /// that they format them while the caller does something else. Returns `false` once
    /// writing has failed.
    pub fn flush(&mut self) -> bool {
        if self.chunk.is_empty() {
            return self.tx.is_some();
        }
        self.send()
    }

    /// No more rows: hand over the last ones; the file is committed in the background as
    /// soon as they are written. [`Self::finish`] gives the outcome.
    pub fn close(&mut self) {
        if self.tx.is_none() {
            return;
        }
        self.flush();
        // Before the channel closes, so that the formatter that sees it closed commits.
        self.state.mark_closed();
        self.tx = None;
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
        if tx.send((self.sent, full)).is_err() {
            // Every formatter stopped: writing failed.
            self.tx = None;
            return false;
        }
        self.sent += 1;
        true
    }

    /// Write the remaining rows, close and commit the file; the bytes written.
    pub fn finish(mut self) -> io::Result<u64> {
        self.close();
        let mut panicked = false;
        for t in self.formatters.drain(..) {
            panicked |= t.join().is_err();
        }
        if panicked {
            return Err(io::Error::other("a CSV formatter thread panicked"));
        }
        self.state.outcome()
    }
}

/// One formatter thread: take the next chunk, format it, write it in its turn (chunk `k` after
/// chunk `k − 1`), until the channel closes or writing fails; the last one to stop commits a
/// closed stream.
fn format_chunks<S: Sink>(
    rx: &Mutex<mpsc::Receiver<(u64, Vec<Sample>)>>,
    back_tx: &mpsc::Sender<Vec<Sample>>,
    turns: &Turns<S>,
) {
    write_chunks(rx, back_tx, turns);
    let mut st = turns.lock();
    st.live -= 1;
    if st.live == 0 {
        turns.commit_if_closed(&mut st);
    }
}

fn write_chunks<S: Sink>(
    rx: &Mutex<mpsc::Receiver<(u64, Vec<Sample>)>>,
    back_tx: &mpsc::Sender<Vec<Sample>>,
    turns: &Turns<S>,
) {
    let mut f = RowFormatter::new();
    let head = header();
    // Room for the header and a full chunk of the longest rows; pages are touched only as
    // far as rows reach.
    let mut bytes = vec![0u8; head.len() + CHUNK * MAX_ROW_BYTES + SLOT];
    loop {
        // Taking chunks under one lock hands them out in order: the chunk before ours is
        // already being formatted, so our turn comes.
        let next = rx.lock().unwrap_or_else(|p| p.into_inner()).recv();
        let Ok((seq, chunk)) = next else {
            return;
        };
        let mut len = 0;
        if seq == 0 {
            bytes[..head.len()].copy_from_slice(head.as_bytes());
            len = head.len();
        }
        for r in &chunk {
            len += f.format_row(&mut bytes[len..], r);
        }
        // The loop may have finished and dropped its receiver: nothing to recycle.
        let _ = back_tx.send(chunk);
        let mut st = turns.lock();
        while st.next != seq && st.error.is_none() {
            st = turns.turn.wait(st).unwrap_or_else(|p| p.into_inner());
        }
        if st.error.is_some() {
            return;
        }
        let sink = st.sink.as_mut().expect("not committed while formatting");
        match sink.write_all(&bytes[..len]) {
            Ok(()) => {
                st.written += len as u64;
                st.next += 1;
            }
            Err(e) => st.error = Some(e),
        }
        turns.turn.notify_all();
        if st.error.is_some() {
            return;
        }
    }
}

impl Drop for CsvStream {
    fn drop(&mut self) {
        // Not finished (an error or panic upstream): stop the formatters without closing;
        // the sink drops uncommitted and removes the temporary.
        self.tx = None;
        for t in self.formatters.drain(..) {
            let _ = t.join();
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
        for formatters in [1, 3] {
            fails_after_its_sink_is_full(formatters);
        }
    }

    fn fails_after_its_sink_is_full(formatters: usize) {
        let mut s = CsvStream::create_with(
            Path::new("x.csv"),
            Full {
                limit: 100_000,
                written: 0,
            },
            formatters,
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

    /// A sink in memory, readable after the commit.
    #[derive(Clone, Default)]
    struct Memory(Arc<Mutex<(Vec<u8>, bool)>>);
    impl Write for Memory {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            self.0.lock().unwrap().0.extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }
    impl Sink for Memory {
        fn commit(self) -> io::Result<()> {
            self.0.lock().unwrap().1 = true;
            Ok(())
        }
    }

    #[test]
    fn several_formatters_write_the_same_bytes_as_one_in_order() {
        // Rows that differ (so a chunk out of order shows), over many chunks and a part chunk.
        let rows: Vec<Sample> = (0..CHUNK * 9 + 77)
            .map(|k| {
                let v: [f64; NUM_COLUMNS] = std::array::from_fn(|i| {
                    amsim_plant::maths::sin(k as f64 * 0.001) * (i as f64 + 1.0)
                });
                Sample::from_values(&v)
            })
            .collect();
        let mut expected = Vec::new();
        write_rows(&mut expected, &rows).unwrap();
        for formatters in [1, 2, 3, MAX_FORMATTERS] {
            let sink = Memory::default();
            let mut s =
                CsvStream::create_with(Path::new("x.csv"), sink.clone(), formatters).unwrap();
            for (k, r) in rows.iter().enumerate() {
                assert!(s.push(r));
                if k == CHUNK * 4 + 5 {
                    // A part chunk in the middle (as after a loop's end).
                    assert!(s.flush());
                }
            }
            let n = s.finish().unwrap();
            let (bytes, committed) = sink.0.lock().unwrap().clone();
            assert!(committed, "{formatters} formatters: not committed");
            assert_eq!(n, bytes.len() as u64);
            assert!(bytes == expected, "{formatters} formatters: other bytes");
        }
    }

    #[test]
    fn a_closed_stream_commits_in_the_background_before_finish() {
        let sink = Memory::default();
        let mut s = CsvStream::create_with(Path::new("x.csv"), sink.clone(), 2).unwrap();
        for _ in 0..CHUNK * 3 + 1 {
            s.push(&Sample::default());
        }
        s.close();
        assert!(!s.push(&Sample::default()), "a closed stream took a row");
        // The formatters commit on their own (a generous bound, not a timing).
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
        while !sink.0.lock().unwrap().1 {
            assert!(std::time::Instant::now() < deadline, "never committed");
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        let n = s.finish().unwrap();
        assert_eq!(n, sink.0.lock().unwrap().0.len() as u64);
        let rows = (n as usize - header().len()) / b"0,".len() / NUM_COLUMNS;
        assert_eq!(rows, CHUNK * 3 + 1);
    }

    #[test]
    fn a_dropped_stream_does_not_commit() {
        let sink = Memory::default();
        let mut s = CsvStream::create_with(Path::new("x.csv"), sink.clone(), 2).unwrap();
        for _ in 0..CHUNK * 3 {
            s.push(&Sample::default());
        }
        drop(s);
        assert!(!sink.0.lock().unwrap().1);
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
