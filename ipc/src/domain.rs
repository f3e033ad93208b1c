//! One iceoryx2 domain per run: its own `config.global.prefix` and root directory, so that
//! parallel runs and tests never see each other, and removal of everything a run leaves in
//! `/dev/shm` and under its root.
//!
//! A domain is either unique (`amsim<pid>x<nonce>_`, the default: the owner's pid is in the
//! prefix) or named (`amsim run --domain NAME`: prefix `amsim-NAME_`, root
//! `$TMPDIR/amsim-iceoryx2/amsim-NAME/`, so that outside processes can find it). A named
//! domain is claimed with an owner file `$TMPDIR/amsim-iceoryx2/amsim-NAME.owner` holding the
//! orchestrator's pid: a second run asking for a live domain is refused
//! ([`IpcError::DomainInUse`]); a dead owner's files are removed ([`remove_stale_domains`]).
//!
//! Everything of a domain is owner-only: [`Domain::create_private_root`] before iceoryx2 makes
//! its directories, [`Domain::restrict_permissions`] after it made its files (iceoryx2 0.10
//! gives one segment mode 0666 and its directories 0750, with an explicit `chmod`).

use crate::error::{IpcError, Result};
use iceoryx2::config::Config;
use iceoryx2::prelude::{FileName, Path as IoxPath, SemanticString};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Start of every amsim prefix; followed by the orchestrator's pid.
pub const PREFIX_STEM: &str = "amsim";
/// Start of the prefix of a named domain: `amsim-NAME_`.
pub const NAMED_STEM: &str = "amsim-";
/// Longest domain name.
pub const MAX_NAME_LEN: usize = 32;
/// Extension of a named domain's owner file.
const OWNER_EXT: &str = "owner";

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
    /// The name of a named domain (`--domain NAME`), `None` for a unique one.
    #[serde(default)]
    pub name: Option<String>,
}

/// The directory under which every amsim domain has its root (`$TMPDIR/amsim-iceoryx2`).
pub fn roots_dir() -> PathBuf {
    std::env::temp_dir().join("amsim-iceoryx2")
}

/// Check a domain name: 1 to [`MAX_NAME_LEN`] characters of `A-Z a-z 0-9 -`.
pub fn check_name(name: &str) -> Result<()> {
    let ok = !name.is_empty()
        && name.len() <= MAX_NAME_LEN
        && name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-');
    if ok {
        Ok(())
    } else {
        Err(IpcError::Spec(format!(
            "--domain `{name}`: a domain name is 1 to {MAX_NAME_LEN} characters of A-Z, a-z, \
             0-9 and `-`"
        )))
    }
}

/// The claim of a named domain: its owner file, removed on drop.
#[derive(Debug)]
pub struct DomainClaim {
    path: PathBuf,
    info: PathBuf,
}

impl DomainClaim {
    /// The owner file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for DomainClaim {
    fn drop(&mut self) {
        // Only our own claim: a later owner's file names another pid.
        if read_owner(&self.path).is_some_and(|(pid, _)| pid == std::process::id()) {
            let _ = std::fs::remove_file(&self.info);
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Create `path` (mode 0600) holding `text`, failing with `AlreadyExists` if it exists. The
/// file appears complete or not at all (written to a temporary, then hard-linked into place):
/// another run's stale-domain sweep that read an owner file between its creation and its
/// write took the live claim for a torn one and removed it, so the owner left its info file
/// behind (`ipc_open` `a_python_controller_flies_the_paper_scenario_in_lockstep`, seen once).
fn create_complete(path: &Path, text: &str) -> std::io::Result<()> {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    static N: AtomicU64 = AtomicU64::new(0);
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(
        ".{}-{}.tmp",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let tmp = PathBuf::from(tmp);
    let written = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(&tmp)
        .and_then(|mut f| f.write_all(text.as_bytes()))
        .and_then(|()| std::fs::hard_link(&tmp, path));
    let _ = std::fs::remove_file(&tmp);
    written
}

/// The pid and output directory in an owner file.
fn read_owner(path: &Path) -> Option<(u32, String)> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut lines = text.lines();
    let pid = lines.next()?.trim().parse().ok()?;
    Some((pid, lines.next().unwrap_or("?").to_string()))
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
        let root = roots_dir().join(prefix.trim_end_matches('_'));
        Self {
            prefix,
            root,
            name: None,
        }
    }

    /// The named domain `name`: prefix `amsim-NAME_`, root `$TMPDIR/amsim-iceoryx2/amsim-NAME`.
    pub fn named(name: &str) -> Result<Self> {
        check_name(name)?;
        let stem = format!("{NAMED_STEM}{name}");
        Ok(Self {
            prefix: format!("{stem}_"),
            root: roots_dir().join(&stem),
            name: Some(name.to_string()),
        })
    }

    /// Where a named domain's `domain.json` is also published while the run lives
    /// (`$TMPDIR/amsim-iceoryx2/amsim-NAME.json`, so that a process that knows only the name
    /// finds it), `None` for a unique one.
    pub fn info_file(&self) -> Option<PathBuf> {
        self.name
            .as_ref()
            .map(|_| roots_dir().join(format!("{}.json", self.prefix.trim_end_matches('_'))))
    }

    /// The owner file of a named domain (`None` for a unique one).
    pub fn owner_file(&self) -> Option<PathBuf> {
        self.name
            .as_ref()
            .map(|_| roots_dir().join(format!("{}.{OWNER_EXT}", self.prefix.trim_end_matches('_'))))
    }

    /// Claim a named domain for this process (a unique one needs no claim: `Ok(None)`). A
    /// live owner makes this [`IpcError::DomainInUse`]; a dead owner's files are removed first.
    /// `out_dir` is recorded for the refusal message of a second run.
    pub fn claim(&self, out_dir: &Path) -> Result<Option<DomainClaim>> {
        let (Some(name), Some(path)) = (&self.name, self.owner_file()) else {
            return Ok(None);
        };
        let dir = roots_dir();
        create_private_dir(&dir)?;
        for _ in 0..3 {
            match create_complete(
                &path,
                &format!("{}\n{}\n", std::process::id(), out_dir.display()),
            ) {
                Ok(()) => {
                    let info = self.info_file().unwrap_or_default();
                    let _ = std::fs::remove_file(&info); // a dead owner's
                    return Ok(Some(DomainClaim { path, info }));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    match read_owner(&path) {
                        Some((pid, out)) if alive(pid) => {
                            return Err(IpcError::DomainInUse {
                                name: name.clone(),
                                pid,
                                out,
                            })
                        }
                        _ => {
                            // A dead owner (or a torn file): its domain is stale.
                            self.remove_resources();
                            let _ = std::fs::remove_file(&path);
                        }
                    }
                }
                Err(e) => return Err(IpcError::io(format!("creating {}", path.display()), e)),
            }
        }
        Err(IpcError::Spec(format!(
            "could not claim domain `{name}` ({} keeps changing)",
            path.display()
        )))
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

    /// Create the domain's root and iceoryx2's service and node directories in it owner-only
    /// (0700), before any iceoryx2 object of the domain exists. iceoryx2 0.10 creates a missing
    /// directory with mode 0750 and then `chmod`s it explicitly (so a umask cannot narrow it),
    /// but leaves an existing one as it is (measured: docs/ipc-protocol.md, "Permissions").
    pub fn create_private_root(&self) -> Result<()> {
        let config = self.config()?;
        for dir in [
            self.root.clone(),
            PathBuf::from(config.global.service_dir().to_string()),
            PathBuf::from(config.global.node_dir().to_string()),
        ] {
            create_private_dir(&dir)?;
        }
        Ok(())
    }

    /// Take the group and other permission bits off every file of this domain (in
    /// `/dev/shm` and under its root, directories included) that this process's user owns.
    /// iceoryx2 0.10 gives its global management segment mode 0666 and a node's own directory
    /// 0750 with an explicit `fchmod`/`chmod`; every amsim process of a run calls this right
    /// after creating its iceoryx2 node (the hub also after creating the services). Returns
    /// how many modes were changed; files that vanish meanwhile are skipped.
    pub fn restrict_permissions(&self) -> usize {
        use std::os::unix::fs::{MetadataExt, PermissionsExt};
        // SAFETY: geteuid has no preconditions.
        let me = unsafe { libc::geteuid() };
        let mut paths = self.shm_files();
        paths.push(self.root.clone());
        walk_all(&self.root, &mut paths);
        let mut changed = 0;
        for p in paths {
            let Ok(m) = std::fs::symlink_metadata(&p) else {
                continue;
            };
            let mode = m.permissions().mode() & 0o7777;
            if m.file_type().is_symlink() || m.uid() != me || mode & 0o077 == 0 {
                continue;
            }
            let narrowed = std::fs::Permissions::from_mode(mode & 0o700);
            if std::fs::set_permissions(&p, narrowed).is_ok() {
                changed += 1;
            }
        }
        changed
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
    let roots = roots_dir();
    for e in std::fs::read_dir(&roots).into_iter().flatten().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if let Some(pid) = owner_of(&name) {
            if !alive(pid) && std::fs::remove_dir_all(e.path()).is_ok() {
                removed += 1;
            }
        }
        // A named domain whose owner died: its files, root and owner file.
        let named = name
            .strip_suffix(&format!(".{OWNER_EXT}"))
            .and_then(|stem| stem.strip_prefix(NAMED_STEM));
        if let Some(domain) = named.and_then(|n| Domain::named(n).ok()) {
            if read_owner(&e.path()).is_none_or(|(pid, _)| !alive(pid)) {
                removed += domain.remove_resources();
                if let Some(info) = domain.info_file() {
                    let _ = std::fs::remove_file(info);
                }
                if std::fs::remove_file(e.path()).is_ok() {
                    removed += 1;
                }
            }
        }
    }
    removed
}

/// Create `dir` (and its parents) with owner-only permissions for the last component.
pub fn create_private_dir(dir: &Path) -> Result<()> {
    use std::os::unix::fs::DirBuilderExt;
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(dir)
        .map_err(|e| IpcError::io(format!("creating {}", dir.display()), e))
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

/// Every entry under `dir`, directories included (not `dir` itself).
fn walk_all(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
        out.push(p.clone());
        if is_dir {
            walk_all(&p, out);
        }
    }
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

    #[test]
    fn named_domains_have_a_fixed_prefix_and_refuse_bad_names() {
        let d = Domain::named("demo-1").unwrap();
        assert_eq!(d.prefix, "amsim-demo-1_");
        assert_eq!(d.root, roots_dir().join("amsim-demo-1"));
        assert_eq!(d.owner_pid(), None, "no pid in a named prefix");
        assert!(d.config().is_ok());
        for bad in ["", "a_b", "a/b", "dé", &"x".repeat(MAX_NAME_LEN + 1)] {
            assert!(Domain::named(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn restricting_narrows_only_this_domains_files_to_the_owner() {
        use std::os::unix::fs::PermissionsExt;
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o7777;
        let set = |p: &Path, m: u32| {
            std::fs::set_permissions(p, std::fs::Permissions::from_mode(m)).unwrap()
        };
        let d = Domain::named(&format!("permtest{}", std::process::id())).unwrap();
        let other = Domain::named(&format!("permother{}", std::process::id())).unwrap();
        d.create_private_root().unwrap();
        assert_eq!(mode(&d.root), 0o700);
        let services = PathBuf::from(d.config().unwrap().global.service_dir().to_string());
        assert_eq!(mode(&services), 0o700, "{}", services.display());
        let shm = Path::new(SHM_DIR).join(format!("{}mgmt", d.prefix));
        let foreign = Path::new(SHM_DIR).join(format!("{}mgmt", other.prefix));
        let sub = d.root.join("nodes/42");
        std::fs::create_dir_all(&sub).unwrap();
        let tag = sub.join("x.port_tag");
        for (p, m) in [(&shm, 0o666), (&foreign, 0o666), (&tag, 0o440)] {
            std::fs::write(p, b"x").unwrap();
            set(p, m);
        }
        set(&sub, 0o750);
        set(&d.root, 0o755);
        assert_eq!(d.restrict_permissions(), 4);
        assert_eq!(mode(&shm), 0o600);
        assert_eq!(mode(&sub), 0o700);
        assert_eq!(mode(&tag), 0o400);
        assert_eq!(mode(&d.root), 0o700);
        assert_eq!(
            mode(&foreign),
            0o666,
            "another domain's file is not touched"
        );
        assert_eq!(d.restrict_permissions(), 0, "nothing left to narrow");
        d.remove_resources();
        std::fs::remove_file(&foreign).unwrap();
        assert!(d.shm_files().is_empty() && !d.root.exists());
    }

    #[test]
    fn a_live_claim_refuses_a_second_one_and_a_dead_one_is_taken_over() {
        let name = format!("claimtest{}", std::process::id());
        let d = Domain::named(&name).unwrap();
        let out = Path::new("/some/out");
        let claim = d.claim(out).unwrap().expect("a named domain is claimed");
        let e = d.claim(out).unwrap_err();
        assert!(
            matches!(&e, IpcError::DomainInUse { pid, .. } if *pid == std::process::id()),
            "{e}"
        );
        assert!(
            e.to_string().contains(&name) && e.to_string().contains("/some/out"),
            "{e}"
        );
        drop(claim);
        let path = d.owner_file().unwrap();
        assert!(!path.exists());
        // A dead owner (pid above pid_max) is taken over, its files removed.
        std::fs::write(&path, "2147483647\n/old\n").unwrap();
        let shm = Path::new(SHM_DIR).join(format!("{}stale", d.prefix));
        std::fs::write(&shm, b"x").unwrap();
        let claim = d.claim(out).unwrap().unwrap();
        assert!(!shm.exists(), "the dead owner's file was removed");
        drop(claim);
        assert!(!path.exists());
    }

    /// Regression: another run's stale-domain sweep read a live claim's owner file between its
    /// creation and its write, took it for torn and removed it; the owner then left its info
    /// file behind. An owner file that exists must always name its owner.
    #[test]
    fn an_owner_file_is_never_seen_torn_while_it_is_claimed() {
        let name = format!("torntest{}", std::process::id());
        let d = Domain::named(&name).unwrap();
        let path = d.owner_file().unwrap();
        let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let reader = {
            let (path, done) = (path.clone(), done.clone());
            std::thread::spawn(move || {
                let (mut seen, mut torn) = (0u64, 0u64);
                while !done.load(Ordering::Relaxed) {
                    // Opened once: what the handle reads is that one file, even if it is
                    // removed and claimed anew meanwhile.
                    if let Ok(mut f) = std::fs::File::open(&path) {
                        use std::io::Read;
                        seen += 1;
                        let mut text = String::new();
                        let pid = f.read_to_string(&mut text).ok().and_then(|_| {
                            text.lines()
                                .next()
                                .and_then(|l| l.trim().parse::<u32>().ok())
                        });
                        if pid != Some(std::process::id()) {
                            torn += 1;
                        }
                    }
                }
                (seen, torn)
            })
        };
        for _ in 0..2000 {
            drop(d.claim(Path::new("/some/out")).unwrap().unwrap());
        }
        done.store(true, Ordering::Relaxed);
        let (seen, torn) = reader.join().unwrap();
        assert_eq!(
            torn, 0,
            "{torn} of {seen} reads found an owner file without its owner"
        );
        assert!(!path.exists());
        let left: Vec<_> = std::fs::read_dir(roots_dir())
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().contains(&name))
            .map(|e| e.path())
            .collect();
        assert!(left.is_empty(), "left behind: {left:?}");
    }
}
