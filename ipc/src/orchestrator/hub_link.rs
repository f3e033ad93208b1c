//! The orchestrator's end of the hub process ([`super::hub_process`]): start it, ask it to set
//! the phase or read the status boards, and notice when it died or hangs. Every request is
//! bounded by [`ANSWER_TIMEOUT`]; a hub that crashed or did not answer in time is killed and
//! marked lost, after which the last statuses it reported are what the orchestrator knows and
//! nodes are stopped by signal instead of through the control board.

use super::children::describe;
use super::hub_process::{parse_progress, parse_statuses, HUB_ARG};
use crate::error::{IpcError, Result};
use crate::payload::{Phase, ProgressMsg, StatusMsg};
use std::io::{BufRead, BufReader, Write};
use std::os::fd::AsRawFd;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, ChildStdin, ChildStdout, Stdio};
use std::time::{Duration, Instant};

/// How long the hub gets to answer one request (it answers in microseconds; a hub that takes
/// this long is stuck in corrupted shared memory).
pub const ANSWER_TIMEOUT: Duration = Duration::from_secs(5);

/// The hub process of a run.
pub struct HubLink {
    child: Child,
    stdin: Option<ChildStdin>,
    stdout: BufReader<ChildStdout>,
    last: [StatusMsg; 3],
    lost: Option<String>,
}

/// The least time the hub process is given to start and create the services, whatever the
/// run's handshake timeout: it is amsim's own process, and on a loaded machine its start alone
/// can take longer than a short node handshake timeout (regression: a 300 ms handshake timeout
/// failed as "the hub process did not start" under load).
pub const HUB_START_TIMEOUT: Duration = Duration::from_secs(30);

impl HubLink {
    /// Start `<exe> node hub --spec <spec_path>` and wait until it has created every service
    /// (bounded by `timeout`, at least [`HUB_START_TIMEOUT`]).
    pub fn start(exe: &Path, spec_path: &Path, timeout: Duration) -> Result<Self> {
        let timeout = timeout.max(HUB_START_TIMEOUT);
        let mut cmd = std::process::Command::new(exe);
        cmd.arg("node")
            .arg(HUB_ARG)
            .arg("--spec")
            .arg(spec_path)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .process_group(0);
        // SAFETY: prctl is async-signal-safe; the closure allocates nothing.
        unsafe {
            cmd.pre_exec(|| {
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
        let mut child = cmd
            .spawn()
            .map_err(|e| IpcError::io(format!("starting `{} node hub`", exe.display()), e))?;
        let stdin = child.stdin.take();
        let stdout = BufReader::new(child.stdout.take().expect("stdout is piped"));
        let mut link = Self {
            child,
            stdin,
            stdout,
            last: [StatusMsg::default(); 3],
            lost: None,
        };
        match link.read_answer(timeout) {
            Some(l) if l == "ready" => Ok(link),
            answer => {
                let why = answer.unwrap_or_else(|| link.lost.clone().unwrap_or_default());
                link.kill();
                Err(IpcError::Spec(format!(
                    "the hub process did not start: {why}"
                )))
            }
        }
    }

    /// Why the hub is gone, if it is (crashed, hung, or answered nonsense).
    pub fn lost(&self) -> Option<&str> {
        self.lost.as_deref()
    }

    /// The hub's pid.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Tell every node the run's phase. Returns false if the hub is lost.
    pub fn set_phase(&mut self, phase: Phase) -> bool {
        self.request(&format!("phase {}", phase as u32))
            .is_some_and(|a| a == "ok")
    }

    /// The latest status of every role (the last known ones once the hub is lost).
    pub fn statuses(&mut self) -> [StatusMsg; 3] {
        if let Some(line) = self.request("status") {
            match parse_statuses(&line) {
                Some(s) => self.last = s,
                None => self.lose(format!("answered `{line}` to a status request")),
            }
        }
        self.last
    }

    /// The plant's latest progress board (`None` if the hub is lost).
    pub fn progress(&mut self) -> Option<ProgressMsg> {
        let line = self.request("progress")?;
        match parse_progress(&line) {
            Some(p) => Some(p),
            None => {
                self.lose(format!("answered `{line}` to a progress request"));
                None
            }
        }
    }

    /// Taps attached to the telemetry service (`None` if the hub is lost).
    pub fn taps(&mut self) -> Option<usize> {
        let line = self.request("taps")?;
        match line.strip_prefix("taps ").and_then(|n| n.parse().ok()) {
            Some(n) => Some(n),
            None => {
                self.lose(format!("answered `{line}` to a taps request"));
                None
            }
        }
    }

    /// Whether the hub process has exited (it must not, before [`HubLink::close`]); marks it
    /// lost if so.
    pub fn check(&mut self) -> bool {
        if self.lost.is_none() {
            if let Ok(Some(st)) = self.child.try_wait() {
                self.lost = Some(format!("the hub process {}", describe(&st)));
            }
        }
        self.lost.is_none()
    }

    /// Let iceoryx2 reclaim dead nodes' resources, then let the hub drop its ports and exit
    /// (bounded; killed otherwise). Returns how the hub ended, for the report.
    pub fn close(mut self) -> String {
        if self.lost.is_none() {
            let _ = self.request("cleanup");
        }
        self.stdin = None; // end of input: the hub exits
        let deadline = Instant::now() + ANSWER_TIMEOUT;
        loop {
            match self.child.try_wait() {
                Ok(Some(st)) => {
                    return match &self.lost {
                        Some(why) => format!("lost ({why}); {}", describe(&st)),
                        None => describe(&st),
                    };
                }
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(2));
                }
                _ => {
                    self.kill();
                    return format!(
                        "killed: did not exit within {} s after the run",
                        ANSWER_TIMEOUT.as_secs()
                    );
                }
            }
        }
    }

    fn request(&mut self, line: &str) -> Option<String> {
        if self.lost.is_some() {
            return None;
        }
        let sent = self
            .stdin
            .as_mut()
            .map(|s| writeln!(s, "{line}").and_then(|()| s.flush()));
        if !matches!(sent, Some(Ok(()))) {
            self.lose("its pipe closed".into());
            return None;
        }
        let answer = self.read_answer(ANSWER_TIMEOUT)?;
        if answer.starts_with("error") {
            self.lose(format!("`{line}`: {answer}"));
            return None;
        }
        Some(answer)
    }

    /// One answer line, waiting at most `timeout`; `None` (and lost) on a timeout or a closed
    /// pipe.
    fn read_answer(&mut self, timeout: Duration) -> Option<String> {
        if self.stdout.buffer().is_empty() && !readable(&self.stdout, timeout) {
            self.lose(format!("no answer within {} ms", timeout.as_millis()));
            return None;
        }
        let mut line = String::new();
        match self.stdout.read_line(&mut line) {
            Ok(n) if n > 0 => Some(line.trim_end().to_string()),
            _ => {
                let st = self.child.wait().ok();
                let how = st.map_or("ended".into(), |s| describe(&s));
                self.lose(format!("the hub process {how}"));
                None
            }
        }
    }

    fn lose(&mut self, why: String) {
        if self.lost.is_none() {
            tracing::warn!("hub lost: {why}");
            self.lost = Some(why);
        }
        self.kill();
    }

    fn kill(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

impl Drop for HubLink {
    fn drop(&mut self) {
        self.stdin = None;
        let deadline = Instant::now() + Duration::from_millis(500);
        while matches!(self.child.try_wait(), Ok(None)) && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(2));
        }
        self.kill();
    }
}

/// Whether `r` has data (or end of file) within `timeout`.
fn readable(r: &BufReader<ChildStdout>, timeout: Duration) -> bool {
    let mut fd = libc::pollfd {
        fd: r.get_ref().as_raw_fd(),
        events: libc::POLLIN,
        revents: 0,
    };
    let deadline = Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let ms = left.as_millis().min(i32::MAX as u128) as i32;
        // SAFETY: one valid pollfd for the duration of the call.
        let n = unsafe { libc::poll(&mut fd, 1, ms) };
        if n > 0 {
            return true;
        }
        let interrupted =
            n < 0 && std::io::Error::last_os_error().raw_os_error() == Some(libc::EINTR);
        if !interrupted || left.is_zero() {
            return false;
        }
    }
}
