//! The node processes the orchestrator started: spawning them (own process group, SIGTERM if
//! the orchestrator dies), noticing their exits, describing an exit status, and reaping —
//! killing (by pid, our own children only) what does not exit in time.

use super::options::POLL;
use crate::error::{IpcError, Result};
use crate::node::{protocol_culprit, EXIT_WATCHDOG};
use crate::role::Role;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{Child, ExitStatus};
use std::time::{Duration, Instant};

/// One started node.
struct Member {
    role: Role,
    child: Child,
    exit: Option<ExitStatus>,
}

/// The nodes started by this run (all roles in `amsim run` today).
#[derive(Default)]
pub struct Children {
    members: Vec<Member>,
}

impl Children {
    /// Start `<exe> node <role> --spec <spec_path>`.
    pub fn spawn(&mut self, exe: &Path, role: Role, spec_path: &Path) -> Result<()> {
        let mut cmd = std::process::Command::new(exe);
        cmd.arg("node")
            .arg(role.name())
            .arg("--spec")
            .arg(spec_path)
            .stdin(std::process::Stdio::null())
            // Own process group: a terminal's Ctrl-C reaches only the orchestrator, which then
            // stops the nodes in order (the plant flushes its log).
            .process_group(0);
        // SAFETY: prctl is async-signal-safe; the closure allocates nothing.
        unsafe {
            cmd.pre_exec(|| {
                // If the orchestrator dies, the nodes get SIGTERM and shut down.
                libc::prctl(
                    libc::PR_SET_PDEATHSIG,
                    libc::SIGTERM as libc::c_ulong,
                    0,
                    0,
                    0,
                );
                Ok(())
            });
        }
        let child = cmd
            .spawn()
            .map_err(|e| IpcError::io(format!("starting `{} node {role}`", exe.display()), e))?;
        self.members.push(Member {
            role,
            child,
            exit: None,
        });
        Ok(())
    }

    /// The pid of `role`'s process (0 if this run did not start one).
    pub fn pid(&self, role: Role) -> u32 {
        self.member(role).map_or(0, |m| m.child.id())
    }

    /// How `role`'s process ended, if it has.
    pub fn exit(&self, role: Role) -> Option<ExitStatus> {
        self.member(role).and_then(|m| m.exit)
    }

    /// The roles started, in start order.
    pub fn roles(&self) -> Vec<Role> {
        self.members.iter().map(|m| m.role).collect()
    }

    /// Whether any started process is still running (as far as last seen).
    pub fn any_running(&self) -> bool {
        self.members.iter().any(|m| m.exit.is_none())
    }

    /// Collect the exits that happened since the last call.
    pub fn poll(&mut self) -> Vec<(Role, ExitStatus)> {
        let mut ended = Vec::new();
        for m in &mut self.members {
            if m.exit.is_none() {
                if let Ok(Some(st)) = m.child.try_wait() {
                    m.exit = Some(st);
                    ended.push((m.role, st));
                }
            }
        }
        ended
    }

    /// Send SIGTERM (a node's stop request) to every started process still running.
    pub fn terminate(&mut self) {
        for m in &mut self.members {
            if m.exit.is_none() && matches!(m.child.try_wait(), Ok(None)) {
                // SAFETY: kill has no memory-safety preconditions; the pid is our own child,
                // not yet reaped (try_wait said it runs), so it cannot have been reused.
                unsafe { libc::kill(m.child.id() as libc::pid_t, libc::SIGTERM) };
            }
        }
    }

    /// Send SIGUSR1 to every started process still running: a node blocked in an FMU call
    /// reports the FMU and the call and exits (`crate::signals`); others ignore it.
    pub fn ask_blocked(&mut self) {
        for m in &mut self.members {
            if m.exit.is_none() && matches!(m.child.try_wait(), Ok(None)) {
                // SAFETY: as in `terminate`: our own child, not yet reaped.
                unsafe { libc::kill(m.child.id() as libc::pid_t, libc::SIGUSR1) };
            }
        }
    }

    /// Wait up to `grace` for every process, then SIGKILL what is left and reap it.
    pub fn reap(&mut self, grace: Duration) {
        let deadline = Instant::now() + grace;
        for m in &mut self.members {
            while m.exit.is_none() {
                if let Ok(Some(st)) = m.child.try_wait() {
                    m.exit = Some(st);
                    break;
                }
                if Instant::now() >= deadline {
                    let _ = m.child.kill();
                    m.exit = m.child.wait().ok();
                    break;
                }
                std::thread::sleep(POLL);
            }
        }
    }

    fn member(&self, role: Role) -> Option<&Member> {
        self.members.iter().find(|m| m.role == role)
    }
}

/// An exit status for people.
pub fn describe(status: &ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(0), _) => "exited normally".into(),
        (Some(c), _) if c == i32::from(EXIT_WATCHDOG) => "exited: its watchdog fired".into(),
        (Some(c), _) if protocol_culprit(c).is_some() => format!(
            "exited: rejected a message from the {}",
            protocol_culprit(c).map_or("?", |r| r.name())
        ),
        (Some(c), _) => format!("failed (exit status {c})"),
        (None, Some(s)) => format!("was killed by signal {s} ({})", signal_name(s)),
        _ => "ended".into(),
    }
}

fn signal_name(s: i32) -> &'static str {
    match s {
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGINT => "SIGINT",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        _ => "signal",
    }
}
