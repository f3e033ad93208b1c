//! The CSV of a run written while the run goes on ([`CsvStream`]): rows pushed one at a time
//! are formatted by [`crate::csv::RowFormatter`] on formatter threads and written in order
//! into a [`Sink`] (an [`AtomicFile`] for `amsim simulate`/`compare`), which is committed once
//! every row is written.

use crate::atomic::AtomicFile;
use crate::csv::{header, room_for, RowFormatter};
use amsim_controller::sample::Sample;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc, Condvar, Mutex};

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
        match (st.error.take(), &st.sink) {
            (Some(e), _) => Err(e),
            // The last formatter out commits a closed stream; a sink still here was not.
            (None, Some(_)) => Err(io::Error::other("the CSV was not committed")),
            (None, None) => Ok(st.written),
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
    let _leaving = Leaving(turns);
    write_chunks(rx, back_tx, turns);
}

/// A formatter's exit, also when it panics: counted, the others woken (a panic is an error,
/// so that one waiting for the panicked one's turn stops instead of waiting for ever), and
/// the last one out commits a closed stream.
struct Leaving<'a, S: Sink>(&'a Turns<S>);

impl<S: Sink> Drop for Leaving<'_, S> {
    fn drop(&mut self) {
        let mut st = self.0.lock();
        if std::thread::panicking() && st.error.is_none() {
            st.error = Some(io::Error::other("a CSV formatter thread panicked"));
        }
        st.live -= 1;
        if st.live == 0 {
            self.0.commit_if_closed(&mut st);
        }
        drop(st);
        self.0.turn.notify_all();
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
    let mut bytes = vec![0u8; head.len() + room_for(CHUNK)];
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
        len += f.format_rows(&mut bytes[len..], &chunk);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::csv::write_rows;
    use amsim_controller::sample::NUM_COLUMNS;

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

    /// A sink whose second write panics.
    struct Panics(usize);
    impl Write for Panics {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            self.0 += 1;
            assert!(self.0 < 2, "a sink that panics");
            Ok(buf.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }
    impl Sink for Panics {
        fn commit(self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_formatter_that_panics_fails_the_stream_and_the_others_stop() {
        // Two formatters: the one waiting for the panicked one's turn must not wait for ever.
        let mut s = CsvStream::create_with(Path::new("x.csv"), Panics(0), 2).unwrap();
        let mut refused = false;
        for _ in 0..CHUNK * 50 {
            if !s.push(&Sample::default()) {
                refused = true;
                break;
            }
        }
        assert!(
            refused,
            "the stream kept taking rows after its formatters stopped"
        );
        let e = s.finish().unwrap_err();
        assert!(e.to_string().contains("panicked"), "{e}");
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
}
