//! The plant's binary log: a 16-byte header, then one row per sample of `NUM_COLUMNS`
//! little-endian `f64` in `COLUMNS` order (MODEL.md §9).
//!
//! Binary keeps float formatting out of the realtime loop, and fixed-size rows make a log cut
//! short by a crash trivially valid: rows are written whole, and a reader ignores a trailing
//! partial row. The orchestrator turns it into the CSV with the one CSV writer of the
//! workspace, so `amsim run` and `amsim simulate` cannot disagree on the format.

use crate::error::{IpcError, Result};
use amsim_controller::sample::{Sample, NUM_COLUMNS};
use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"AMSIMLOG";
const VERSION: u32 = 1;
const HEADER: usize = 16;
const ROW: usize = NUM_COLUMNS * 8;
/// Rows buffered before they are written (a crash loses at most these).
const FLUSH_ROWS: usize = 128;

/// Appends rows to a log file.
pub struct LogWriter {
    file: File,
    path: PathBuf,
    buf: Vec<u8>,
    rows: u64,
}

impl LogWriter {
    /// Create (truncate) the log at `path` and write its header.
    pub fn create(path: &Path) -> Result<Self> {
        let what = || format!("creating log {}", path.display());
        let mut file = File::create(path).map_err(|e| IpcError::io(what(), e))?;
        let mut head = Vec::with_capacity(HEADER);
        head.extend_from_slice(MAGIC);
        head.extend_from_slice(&VERSION.to_le_bytes());
        head.extend_from_slice(&(NUM_COLUMNS as u32).to_le_bytes());
        file.write_all(&head).map_err(|e| IpcError::io(what(), e))?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
            buf: Vec::with_capacity(FLUSH_ROWS * ROW),
            rows: 0,
        })
    }

    /// Append one row (written out every `FLUSH_ROWS` rows).
    #[inline]
    pub fn push(&mut self, row: &Sample) -> Result<()> {
        for v in row.values() {
            self.buf.extend_from_slice(&v.to_le_bytes());
        }
        self.rows += 1;
        if self.buf.len() >= FLUSH_ROWS * ROW {
            self.flush()?;
        }
        Ok(())
    }

    /// Rows pushed so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Write out the buffered rows.
    pub fn flush(&mut self) -> Result<()> {
        if !self.buf.is_empty() {
            self.file
                .write_all(&self.buf)
                .map_err(|e| IpcError::io(format!("writing log {}", self.path.display()), e))?;
            self.buf.clear();
        }
        Ok(())
    }
}

impl Drop for LogWriter {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

/// The length of a log file that holds at least one whole row.
pub fn min_len_with_rows() -> u64 {
    (HEADER + ROW) as u64
}

/// Read a log; a trailing partial row (a writer killed mid-write) is dropped. Returns the rows
/// and whether such a partial row was found.
pub fn read_log(path: &Path) -> Result<(Vec<Sample>, bool)> {
    let p = path.display().to_string();
    let mut bytes = Vec::new();
    File::open(path)
        .and_then(|mut f| f.read_to_end(&mut bytes))
        .map_err(|e| IpcError::io(format!("reading log {p}"), e))?;
    let bad = |reason: &str| IpcError::Log {
        path: p.clone(),
        reason: reason.to_string(),
    };
    if bytes.len() < HEADER || &bytes[..8] != MAGIC {
        return Err(bad("missing header"));
    }
    let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    let cols = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]);
    if version != VERSION || cols as usize != NUM_COLUMNS {
        return Err(bad(&format!(
            "version {version} with {cols} columns, expected {VERSION} with {NUM_COLUMNS}"
        )));
    }
    let body = &bytes[HEADER..];
    let rows = body
        .chunks_exact(ROW)
        .map(|chunk| {
            let mut v = [0.0; NUM_COLUMNS];
            for (slot, b) in v.iter_mut().zip(chunk.chunks_exact(8)) {
                *slot = f64::from_le_bytes(b.try_into().unwrap_or([0; 8]));
            }
            Sample::from_values(&v)
        })
        .collect();
    Ok((rows, body.len() % ROW != 0))
}

/// A log written by a background thread, so the loop never blocks in `write(2)` (under
/// write-back pressure from other processes a page-cache write can stall for milliseconds).
/// Rows are handed over in batches; the thread runs under the default scheduler and may use
/// any CPU, whatever the placement of the loop.
pub struct AsyncLog {
    batch: Vec<Sample>,
    tx: Option<std::sync::mpsc::Sender<Vec<Sample>>>,
    thread: Option<std::thread::JoinHandle<Result<()>>>,
    rows: u64,
}

/// Rows per batch handed to the writer thread.
const BATCH: usize = 64;

impl AsyncLog {
    /// Create the log at `path` and start its writer thread.
    pub fn create(path: &Path) -> Result<Self> {
        let mut writer = LogWriter::create(path)?;
        let (tx, rx) = std::sync::mpsc::channel::<Vec<Sample>>();
        let thread = std::thread::Builder::new()
            .name("plant-log".into())
            .spawn(move || {
                crate::sched::release_to_default();
                for batch in rx {
                    for row in &batch {
                        writer.push(row)?;
                    }
                    writer.flush()?;
                }
                writer.flush()
            })
            .map_err(|e| IpcError::io("starting the log thread", e))?;
        Ok(Self {
            batch: Vec::with_capacity(BATCH),
            tx: Some(tx),
            thread: Some(thread),
            rows: 0,
        })
    }

    /// Append one row.
    #[inline]
    pub fn push(&mut self, row: &Sample) {
        self.batch.push(*row);
        self.rows += 1;
        if self.batch.len() >= BATCH {
            self.hand_over();
        }
    }

    fn hand_over(&mut self) {
        let full = std::mem::replace(&mut self.batch, Vec::with_capacity(BATCH));
        if let Some(tx) = &self.tx {
            // A send fails only if the thread ended, i.e. a write failed: `finish` reports it.
            let _ = tx.send(full);
        }
    }

    /// Rows pushed so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Write everything out and stop the thread; reports a failed write.
    pub fn finish(&mut self) -> Result<()> {
        if !self.batch.is_empty() {
            self.hand_over();
        }
        self.tx = None;
        match self.thread.take().map(|t| t.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(IpcError::Log {
                path: "plant log".into(),
                reason: "the writer thread panicked".into(),
            }),
            None => Ok(()),
        }
    }
}

impl Drop for AsyncLog {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_log_round_trips_and_tolerates_a_torn_last_row() {
        let dir = std::env::temp_dir().join(format!("amsim-ipc-log-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.log");
        let v: [f64; NUM_COLUMNS] = std::array::from_fn(|i| (i as f64).sqrt() * -1e-9);
        {
            let mut w = LogWriter::create(&path).unwrap();
            for _ in 0..300 {
                w.push(&Sample::from_values(&v)).unwrap();
            }
        }
        let (rows, torn) = read_log(&path).unwrap();
        assert_eq!(rows.len(), 300);
        assert!(!torn);
        assert!(rows[299]
            .values()
            .iter()
            .zip(v.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .unwrap();
        f.write_all(&[1, 2, 3]).unwrap();
        let (rows, torn) = read_log(&path).unwrap();
        assert_eq!((rows.len(), torn), (300, true));
        std::fs::write(&path, b"nope").unwrap();
        assert!(read_log(&path).is_err());
        std::fs::remove_dir_all(dir).unwrap();
    }
}
