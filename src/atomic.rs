//! Outputs that are complete or absent, and output directories one process at a time.
//!
//! - [`AtomicFile`]: a file written under a temporary name beside its final one
//!   (`.STEM.tmp-PID.EXT`) and renamed over it only when [`AtomicFile::commit`] succeeds; dropped
//!   without a commit (an error, a panic), the temporary is removed. A full disk therefore
//!   leaves the previous file (or none), never a CSV cut mid-row or a 0-byte PNG under the
//!   final name.
//! - [`OutLock`]: `.amsim.lock` in an output directory, created exclusively and holding the
//!   owner's pid. A second process that wants the directory while the owner lives is refused
//!   with that pid; a lock whose owner is gone (killed) is taken over.
//!   Taking a directory over also removes the temporaries its dead owners left
//!   ([`sweep_stale_temporaries`]): after a SIGKILL nothing half-written stays behind.
//! - [`write_via`]: the same guarantee for writers that insist on a path (the PNG encoder).
//! - [`free_bytes`]: the space left for an unprivileged writer on the directory's file system.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// A file that appears under its final name only once complete.
#[derive(Debug)]
pub struct AtomicFile {
    dest: PathBuf,
    tmp: PathBuf,
    file: Option<io::BufWriter<File>>,
}

/// The temporary name used for `dest`: `.STEM.tmp-PID.EXT` in the same directory (so the
/// rename stays on one file system, and writers that pick a format by extension still see it).
pub fn temp_name(dest: &Path) -> PathBuf {
    let stem = dest
        .file_stem()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = dest
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    dest.with_file_name(format!(".{stem}.tmp-{}{ext}", std::process::id()))
}

impl AtomicFile {
    /// Start writing `dest` (its temporary is created or truncated).
    pub fn create(dest: &Path) -> io::Result<Self> {
        let tmp = temp_name(dest);
        let file = File::create(&tmp)?;
        Ok(Self {
            dest: dest.to_path_buf(),
            tmp,
            file: Some(io::BufWriter::with_capacity(1 << 20, file)),
        })
    }

    /// The final path.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Flush and rename the temporary over the final name. On failure the temporary is
    /// removed and the final name is untouched.
    pub fn commit(mut self) -> io::Result<()> {
        let w = self.file.take().expect("committed once");
        let file = w.into_inner().map_err(io::IntoInnerError::into_error)?;
        drop(file);
        replace(&self.tmp, &self.dest)
        // On an error `self` drops here and removes the temporary.
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.as_mut().expect("not committed").write(buf)
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.file.as_mut().expect("not committed").write_all(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file.as_mut().expect("not committed").flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        // After a successful commit the temporary no longer exists (renamed); otherwise remove
        // what was written.
        drop(self.file.take());
        let _ = std::fs::remove_file(&self.tmp);
    }
}

/// Write `bytes` to `dest` atomically.
pub fn write(dest: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(dest)?;
    f.write_all(bytes)?;
    f.commit()
}

/// Let `draw` write `dest`'s temporary (by path), then rename it over `dest`; on any failure
/// the temporary is removed and `dest` is untouched.
pub fn write_via<E: From<io::Error>>(
    dest: &Path,
    draw: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let tmp = temp_name(dest);
    let done = draw(&tmp).and_then(|()| Ok(replace(&tmp, dest)?));
    if done.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    done
}

/// Move the complete temporary `tmp` to `dest`, atomically: a reader sees the old file or the
/// new one under `dest`, never neither.
///
/// On Linux an existing regular file is swapped out (`renameat2(RENAME_EXCHANGE)`) and then
/// removed, instead of renamed over: ext4 starts writing back a file renamed over another one
/// (its `auto_da_alloc`, for programs that do not `fsync`) on the renaming thread. For the 40 MB
/// CSV of `amsim simulate` that cost 13–18 ms against 6–7 ms for the swap and the removal of
/// the old file (docs/performance.md). Neither way is durable against a power cut: amsim does
/// not `fsync` its outputs. Where the swap is not possible (no file there yet, a directory,
/// another system or file system) this is `std::fs::rename`.
pub fn replace(tmp: &Path, dest: &Path) -> io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        let is_file = std::fs::symlink_metadata(dest).is_ok_and(|m| m.file_type().is_file());
        if is_file {
            use rustix::fs::{renameat_with, RenameFlags, CWD};
            // The swap is all or nothing: if it fails (a file system without it, the file
            // gone meanwhile), nothing changed and the rename below does the work or reports.
            if renameat_with(CWD, tmp, CWD, dest, RenameFlags::EXCHANGE).is_ok() {
                // `tmp` now names the old file; the new one is in place whatever happens to
                // it (the caller's temporary clean-up tries again).
                if let Err(e) = std::fs::remove_file(tmp) {
                    tracing::warn!(old = %tmp.display(), error = %e, "cannot remove a replaced file");
                }
                return Ok(());
            }
        }
    }
    std::fs::rename(tmp, dest)
}

/// The pid in a temporary's name `.STEM.tmp-PID.EXT` (or `.STEM.tmp-PID`), if it is one.
fn temp_owner(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?;
    let at = rest.rfind(".tmp-")?;
    let digits: String = rest[at + 5..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    let after = &rest[at + 5 + digits.len()..];
    if digits.is_empty() || !(after.is_empty() || after.starts_with('.')) {
        return None;
    }
    digits.parse().ok()
}

/// Remove the temporaries ([`temp_name`]) in `dir` whose writer no longer exists (a process
/// killed while writing); returns the names removed. Temporaries of live processes stay.
pub fn sweep_stale_temporaries(dir: &Path) -> Vec<String> {
    let me = std::process::id();
    let mut removed = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return removed;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let stale = temp_owner(&name).is_some_and(|pid| pid != me && !alive(pid));
        if stale && std::fs::remove_file(e.path()).is_ok() {
            removed.push(name);
        }
    }
    removed.sort();
    removed
}

/// Name of the lock file in an output directory.
pub const LOCK_FILE: &str = ".amsim.lock";

/// Exclusive use of an output directory by this process (released on drop).
#[derive(Debug)]
pub struct OutLock {
    path: PathBuf,
}

/// Why an output directory could not be locked.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// A live process holds it.
    #[error(
        "{dir} is in use by another amsim process (pid {pid}; lock file {lock}): wait for it \
         to finish or choose another --out",
        dir = dir.display(),
        lock = lock.display()
    )]
    Held {
        /// The directory.
        dir: PathBuf,
        /// The holder's pid.
        pid: u32,
        /// The lock file.
        lock: PathBuf,
    },
    /// The lock file could not be created or read.
    #[error("cannot lock {}: {source}", path.display())]
    Io {
        /// The lock file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
}

/// Whether process `pid` exists (Linux: `/proc/PID`).
fn alive(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}

impl OutLock {
    /// Lock `dir` (which must exist) for this process. A lock left by a process that no
    /// longer exists is taken over; one of a live process is refused with its pid.
    pub fn acquire(dir: &Path) -> Result<Self, LockError> {
        let path = dir.join(LOCK_FILE);
        let io_err = |source| LockError::Io {
            path: path.clone(),
            source,
        };
        let me = std::process::id();
        // Two attempts: the second after removing a stale lock.
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    f.write_all(format!("{me}\n").as_bytes()).map_err(io_err)?;
                    let removed = sweep_stale_temporaries(dir);
                    if !removed.is_empty() {
                        tracing::warn!(
                            "{}: removed {} temporary file(s) left by a killed amsim process: {}",
                            dir.display(),
                            removed.len(),
                            removed.join(", ")
                        );
                    }
                    return Ok(Self { path });
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                    let text = match std::fs::read_to_string(&path) {
                        Ok(t) => t,
                        // Removed between our create and read: try again.
                        Err(e) if e.kind() == io::ErrorKind::NotFound => continue,
                        Err(e) => return Err(io_err(e)),
                    };
                    match text.trim().parse::<u32>() {
                        Ok(pid) if pid != me && alive(pid) => {
                            return Err(LockError::Held {
                                dir: dir.to_path_buf(),
                                pid,
                                lock: path.clone(),
                            })
                        }
                        // A dead owner, our own pid (a lock this process leaked), or a file
                        // cut short by a crash between create and write: stale.
                        _ => match std::fs::remove_file(&path) {
                            Ok(()) => {}
                            Err(e) if e.kind() == io::ErrorKind::NotFound => {}
                            Err(e) => return Err(io_err(e)),
                        },
                    }
                }
                Err(e) => return Err(io_err(e)),
            }
        }
        // Another process took the stale lock between our removal and our create.
        let pid = std::fs::read_to_string(&path)
            .ok()
            .and_then(|t| t.trim().parse().ok())
            .unwrap_or(0);
        Err(LockError::Held {
            dir: dir.to_path_buf(),
            pid,
            lock: path,
        })
    }
}

impl Drop for OutLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Bytes an unprivileged process can still write on the file system of `dir`.
pub fn free_bytes(dir: &Path) -> io::Result<u64> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(dir.as_os_str().as_bytes())
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
    // SAFETY: `c` is a valid NUL-terminated path and `st` a properly sized out-parameter.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(c.as_ptr(), &mut st) } != 0 {
        return Err(io::Error::last_os_error());
    }
    #[allow(clippy::unnecessary_cast)]
    Ok((st.f_bavail as u64).saturating_mul(st.f_frsize as u64))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("amsim-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn taking_over_a_directory_removes_the_temporaries_of_dead_writers_only() {
        let dir = temp_dir("stale");
        // Linux pids stay below 2^22 (pid_max), so 4194305 and 4194999 are never alive; pid 1
        // always is; our own temporaries may be in flight.
        let me = std::process::id();
        for n in [
            ".amsim_cngftsm.tmp-4194305.csv".to_string(),
            ".metrics.tmp-4194999.json".to_string(),
            ".positions.tmp-1.png".to_string(),
            format!(".force.tmp-{me}.png"),
            "cngftsm.csv".to_string(),
            ".hidden".to_string(),
            ".x.tmp-12ab.csv".to_string(),
        ] {
            std::fs::write(dir.join(n), b"x").unwrap();
        }
        std::fs::write(dir.join(LOCK_FILE), "4194305\n").unwrap();
        let lock = OutLock::acquire(&dir).unwrap();
        let mut kept = names(&dir);
        kept.retain(|n| n != LOCK_FILE);
        assert_eq!(
            kept,
            [
                format!(".force.tmp-{me}.png"),
                ".hidden".to_string(),
                ".positions.tmp-1.png".to_string(),
                ".x.tmp-12ab.csv".to_string(),
                "cngftsm.csv".to_string(),
            ]
        );
        drop(lock);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn write_via_renames_on_success_and_removes_the_temporary_on_failure() {
        let dir = temp_dir("via");
        let dest = dir.join("p.png");
        std::fs::write(&dest, b"old").unwrap();
        let failed: io::Result<()> = write_via(&dest, |tmp| {
            std::fs::write(tmp, b"half")?;
            Err(io::Error::other("disk full"))
        });
        assert!(failed.is_err());
        assert_eq!(names(&dir), ["p.png"]);
        assert_eq!(std::fs::read(&dest).unwrap(), b"old");
        write_via::<io::Error>(&dest, |tmp| std::fs::write(tmp, b"new")).unwrap();
        assert_eq!(std::fs::read(&dest).unwrap(), b"new");
        assert_eq!(names(&dir), ["p.png"]);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_file_appears_only_when_committed_and_a_dropped_one_leaves_nothing() {
        let dir = temp_dir("commit");
        let dest = dir.join("a.csv");
        let mut f = AtomicFile::create(&dest).unwrap();
        f.write_all(b"half a ro").unwrap();
        assert!(!dest.exists());
        drop(f);
        assert!(names(&dir).is_empty(), "{:?}", names(&dir));
        std::fs::write(&dest, b"old").unwrap();
        let mut f = AtomicFile::create(&dest).unwrap();
        f.write_all(b"new").unwrap();
        assert_eq!(std::fs::read(&dest).unwrap(), b"old");
        f.commit().unwrap();
        assert_eq!(std::fs::read(&dest).unwrap(), b"new");
        assert_eq!(names(&dir), ["a.csv"]);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn replace_moves_the_temporary_over_a_file_a_symlink_or_nothing() {
        use std::io::Read;
        use std::os::unix::fs::MetadataExt;
        let dir = temp_dir("replace");
        let (tmp, dest) = (dir.join(".d.tmp-1.csv"), dir.join("d.csv"));
        // Over an existing file that a reader holds open: the reader keeps the old bytes, the
        // name gets the temporary's inode, nothing else is left.
        std::fs::write(&dest, b"old").unwrap();
        let mut reader = File::open(&dest).unwrap();
        std::fs::write(&tmp, b"new").unwrap();
        let inode = std::fs::metadata(&tmp).unwrap().ino();
        replace(&tmp, &dest).unwrap();
        assert_eq!(std::fs::read(&dest).unwrap(), b"new");
        assert_eq!(std::fs::metadata(&dest).unwrap().ino(), inode);
        let mut old = String::new();
        reader.read_to_string(&mut old).unwrap();
        assert_eq!(old, "old");
        assert_eq!(names(&dir), ["d.csv"]);
        // Over nothing.
        std::fs::remove_file(&dest).unwrap();
        std::fs::write(&tmp, b"first").unwrap();
        replace(&tmp, &dest).unwrap();
        assert_eq!(std::fs::read(&dest).unwrap(), b"first");
        // Over a symlink: the link is replaced, its target untouched (as a rename does).
        std::fs::remove_file(&dest).unwrap();
        std::fs::write(dir.join("target"), b"target").unwrap();
        std::os::unix::fs::symlink(dir.join("target"), &dest).unwrap();
        std::fs::write(&tmp, b"file").unwrap();
        replace(&tmp, &dest).unwrap();
        assert!(std::fs::symlink_metadata(&dest)
            .unwrap()
            .file_type()
            .is_file());
        assert_eq!(std::fs::read(&dest).unwrap(), b"file");
        assert_eq!(std::fs::read(dir.join("target")).unwrap(), b"target");
        assert_eq!(names(&dir), ["d.csv", "target"]);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_failed_rename_removes_the_temporary_and_keeps_what_was_there() {
        let dir = temp_dir("rename");
        // A directory under the final name: the rename fails (EISDIR / ENOTEMPTY).
        std::fs::create_dir_all(dir.join("a.csv").join("x")).unwrap();
        let mut f = AtomicFile::create(&dir.join("a.csv")).unwrap();
        f.write_all(b"rows").unwrap();
        assert!(f.commit().is_err());
        assert_eq!(names(&dir), ["a.csv"]);
        assert!(dir.join("a.csv").is_dir());
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_live_lock_is_refused_with_its_pid_and_a_dead_one_is_taken_over() {
        let dir = temp_dir("lock");
        // pid 1 always exists.
        std::fs::write(dir.join(LOCK_FILE), "1\n").unwrap();
        let e = OutLock::acquire(&dir).unwrap_err();
        assert!(matches!(e, LockError::Held { pid: 1, .. }), "{e}");
        assert!(e.to_string().contains("pid 1"), "{e}");
        // A pid beyond pid_max cannot be alive.
        std::fs::write(dir.join(LOCK_FILE), "4294967295\n").unwrap();
        let lock = OutLock::acquire(&dir).unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join(LOCK_FILE)).unwrap().trim(),
            std::process::id().to_string()
        );
        drop(lock);
        assert!(!dir.join(LOCK_FILE).exists());
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn free_space_is_reported_and_a_missing_directory_is_an_error() {
        assert!(free_bytes(&std::env::temp_dir()).unwrap() > 0);
        assert!(free_bytes(Path::new("/nonexistent-amsim-dir")).is_err());
    }
}
