//! One iceoryx2 domain per run: its own `config.global.prefix` and root directory, so that
//! parallel runs and tests never see each other, and removal of everything a run leaves in
//! `/dev/shm` and under its root.

use crate::error::{IpcError, Result};
use iceoryx2::config::Config;
use iceoryx2::prelude::{FileName, Path as IoxPath, SemanticString};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Start of every amsim prefix; followed by the orchestrator's pid.
pub const PREFIX_STEM: &str = "amsim";

/// Directory of the shared-memory files.
pub const SHM_DIR: &str = "/dev/shm";

/// The iceoryx2 domain of one run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Domain {
    /// `config.global.prefix`: `amsim<pid>x<nonce>_` (the owner's pid lets a later run tell
    /// whether the owner is dead).
    pub prefix: String,
    /// `config.global.root_path` (a directory of its own; removed at the end).
    pub root: PathBuf,
}

impl Domain {
    /// A fresh domain owned by this process (unique per call).
    pub fn unique() -> Self {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let prefix = format!(
            "{PREFIX_STEM}{}x{:x}{n}_",
            std::process::id(),
            nanos & 0x00ff_ffff
        );
        let root = std::env::temp_dir()
            .join("amsim-iceoryx2")
            .join(prefix.trim_end_matches('_'));
        Self { prefix, root }
    }

    /// The iceoryx2 configuration of this domain (defaults otherwise; no config file is read).
    pub fn config(&self) -> Result<Config> {
        let mut config = Config::default();
        config.global.prefix = FileName::new(self.prefix.as_bytes())
            .map_err(|e| IpcError::ice(format!("prefix `{}`", self.prefix), e))?;
        let mut root = self.root.display().to_string();
        if !root.ends_with('/') {
            root.push('/');
        }
        let path = IoxPath::new(root.as_bytes())
            .map_err(|e| IpcError::ice(format!("root path `{root}`"), e))?;
        config.global.set_root_path(&path);
        Ok(config)
    }

    /// Files of this domain in `/dev/shm`.
    pub fn shm_files(&self) -> Vec<PathBuf> {
        files_with_prefix(Path::new(SHM_DIR), &self.prefix)
    }

    /// Files left under the domain's root directory (empty if it does not exist).
    pub fn root_files(&self) -> Vec<PathBuf> {
        let mut out = Vec::new();
        walk(&self.root, &mut out);
        out
    }

    /// Remove everything of this domain from `/dev/shm` and its root. Returns how many files
    /// were removed. Call only once no process of the run uses them.
    pub fn remove_resources(&self) -> usize {
        let mut n = 0;
        for f in self.shm_files() {
            if std::fs::remove_file(&f).is_ok() {
                n += 1;
            }
        }
        n += self.root_files().len();
        let _ = std::fs::remove_dir_all(&self.root);
        n
    }

    /// The pid of the process that owns this domain (from the prefix).
    pub fn owner_pid(&self) -> Option<u32> {
        owner_of(&self.prefix)
    }
}

/// Pid encoded in an amsim prefix or file name (`amsim<pid>x…`).
pub fn owner_of(name: &str) -> Option<u32> {
    let rest = name.strip_prefix(PREFIX_STEM)?;
    let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
    if rest[digits.len()..].starts_with('x') {
        digits.parse().ok()
    } else {
        None
    }
}

/// Whether process `pid` exists and has not ended (a zombie, killed but not yet reaped by
/// its parent, counts as ended).
pub fn alive(pid: u32) -> bool {
    // SAFETY: kill with signal 0 only checks for existence and permission.
    let r = unsafe { libc::kill(pid as libc::pid_t, 0) };
    let exists = r == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH);
    exists && !zombie(pid)
}

fn zombie(pid: u32) -> bool {
    // /proc/<pid>/stat: "pid (comm) S …"; comm may hold spaces and parentheses.
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| {
            let rest = &s[s.rfind(')')? + 1..];
            rest.split_whitespace().next().map(|st| st == "Z")
        })
        .unwrap_or(false)
}

/// Remove the shared-memory files and root directories of amsim runs whose owner process no
/// longer exists (a crashed or SIGKILLed orchestrator). Returns how many were removed.
pub fn remove_stale_domains() -> usize {
    let mut removed = 0;
    let shm = std::fs::read_dir(SHM_DIR).into_iter().flatten().flatten();
    for e in shm {
        let name = e.file_name().to_string_lossy().into_owned();
        if let Some(pid) = owner_of(&name) {
            if !alive(pid) && std::fs::remove_file(e.path()).is_ok() {
                removed += 1;
            }
        }
    }
    let roots = std::env::temp_dir().join("amsim-iceoryx2");
    for e in std::fs::read_dir(&roots).into_iter().flatten().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if let Some(pid) = owner_of(&name) {
            if !alive(pid) && std::fs::remove_dir_all(e.path()).is_ok() {
                removed += 1;
            }
        }
    }
    removed
}

fn files_with_prefix(dir: &Path, prefix: &str) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
        .map(|e| e.path())
        .collect()
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_are_unique_and_name_their_owner() {
        let a = Domain::unique();
        let b = Domain::unique();
        assert_ne!(a.prefix, b.prefix);
        assert_eq!(a.owner_pid(), Some(std::process::id()));
        assert!(a.config().is_ok());
        assert_eq!(owner_of("iox2_abc"), None);
        assert_eq!(owner_of("amsim12x3_foo"), Some(12));
    }
}
