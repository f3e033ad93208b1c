//! `amsim watch` and the progress line of `amsim run`, used the way a person uses them: in
//! terminals. A private tmux server (`tmux -L amsim-watch-<pid>`, killed at the end) holds
//! one window running `amsim run --domain D --mode realtime` and one running
//! `amsim watch --domain D`; the tests read the screens with `tmux capture-pane -p`.
//!
//! Asserted: the run's progress line shows on its terminal (samples, misses, p99); the watch's
//! sample counter advances; its last screen says the run ended with every sample (or, when a
//! starved machine ended the realtime run early, that it stopped); it exits 0;
//! a watch of a domain that does not exist exits 1 listing the live one; `amsim watch` without
//! a domain lists it; a `--quiet` run on a terminal and a run whose stderr is a pipe print no
//! progress line. No timing asserts:
//! every wait is a bounded poll for a condition. tmux is a Debian package that
//! scripts/test.sh installs.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

const AMSIM: &str = env!("CARGO_BIN_EXE_amsim");

/// A private tmux server, killed when dropped.
struct Tmux {
    socket: String,
}

impl Tmux {
    fn start(socket: String, first_window: &str) -> Self {
        let ok = Command::new("tmux").arg("-V").output();
        assert!(
            ok.is_ok_and(|o| o.status.success()),
            "tmux is needed (Debian package tmux; scripts/test.sh installs it)"
        );
        let t = Self { socket };
        let command = in_sh(first_window);
        t.tmux(&[
            "new-session",
            "-d",
            "-x",
            "160",
            "-y",
            "50",
            "-s",
            "t",
            "-n",
            "w0",
            &command,
        ]);
        t
    }

    fn tmux(&self, args: &[&str]) -> String {
        // No user configuration (-f /dev/null): the screens are tmux's defaults.
        let o = Command::new("tmux")
            .args(["-f", "/dev/null", "-L"])
            .arg(&self.socket)
            .args(args)
            .env_remove("TMUX")
            .output()
            .expect("tmux runs");
        assert!(
            o.status.success(),
            "tmux {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).into_owned()
    }

    fn window(&self, name: &str, command: &str) {
        self.tmux(&["new-window", "-d", "-t", "t:", "-n", name, &in_sh(command)]);
    }

    fn screen(&self, window: &str) -> String {
        self.tmux(&["capture-pane", "-p", "-t", &format!("t:{window}")])
    }

    /// Poll `window`'s screen (every 100 ms, at most `secs`) until `pred` holds; the screen.
    fn wait_for(&self, window: &str, secs: u64, what: &str, pred: impl Fn(&str) -> bool) -> String {
        let start = Instant::now();
        loop {
            let s = self.screen(window);
            if pred(&s) {
                return s;
            }
            assert!(
                start.elapsed() < Duration::from_secs(secs),
                "{what} not seen within {secs} s; screen of {window}:\n{s}"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = Command::new("tmux")
            .args(["-L", &self.socket, "kill-server"])
            .env_remove("TMUX")
            .output();
    }
}

/// The watch's sample counter on `screen` (`sample N / M`).
fn counter(screen: &str) -> Option<(u64, u64)> {
    let at = screen.find("sample ")? + "sample ".len();
    let rest = &screen[at..];
    let (n, rest) = rest.split_once(" / ")?;
    let m: String = rest.chars().take_while(char::is_ascii_digit).collect();
    Some((n.trim().parse().ok()?, m.parse().ok()?))
}

/// `command` run by `sh` (whatever the user's shell, which tmux would use).
fn in_sh(command: &str) -> String {
    sh(&["sh", "-c", command])
}

/// A shell command line quoting `args`.
fn sh(args: &[&str]) -> String {
    args.iter()
        .map(|a| format!("'{}'", a.replace('\'', r"'\''")))
        .collect::<Vec<_>>()
        .join(" ")
}

fn listing() -> String {
    let o = Command::new(AMSIM).arg("watch").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn watch_in_tmux_follows_a_live_realtime_run_to_its_end() {
    let dir = common::temp_dir("watch", "tmux");
    let pid = std::process::id();
    let domain = format!("watch{pid}");
    let out = dir.join("out");
    let run = sh(&[
        AMSIM,
        "run",
        "--domain",
        &domain,
        "--mode",
        "realtime",
        "--set",
        "simulation.duration=6",
        "-o",
        out.to_str().unwrap(),
    ]);
    // The shells print the exit status and keep the window, so the last screen stays readable.
    let tmux = Tmux::start(
        format!("amsim-watch-{pid}"),
        &format!("{run}; echo \"run exit $?\"; sleep 600"),
    );

    // The run's domain shows in the listing once its services exist.
    let start = Instant::now();
    while !listing().contains(&domain) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{domain} never listed; run screen:\n{}",
            tmux.screen("w0")
        );
        std::thread::sleep(Duration::from_millis(100));
    }

    // A watch of a domain that does not exist: exit 1, naming it and listing the live one.
    let missing = format!("nosuch{pid}");
    tmux.window(
        "wx",
        &format!(
            "{}; echo \"watch exit $?\"; sleep 600",
            sh(&[AMSIM, "watch", "--domain", &missing])
        ),
    );
    let s = tmux.wait_for("wx", 60, "the refused watch's exit", |s| {
        s.contains("watch exit")
    });
    assert!(s.contains("watch exit 1"), "{s}");
    let joined = s.replace('\n', "");
    assert!(
        joined.contains(&format!("no live run in domain `{missing}`")),
        "{s}"
    );
    assert!(
        joined.contains("live amsim domains:") && joined.contains(&domain),
        "{s}"
    );

    // The watch of the live run.
    tmux.window(
        "w1",
        &format!(
            "{}; echo \"watch exit $?\"; sleep 600",
            sh(&[AMSIM, "watch", "--domain", &domain])
        ),
    );
    let first = tmux.wait_for("w1", 60, "the watch's sample counter", |s| {
        counter(s).is_some_and(|(n, _)| n > 0)
    });
    let (n1, planned) = counter(&first).unwrap();
    assert_eq!(planned, 6001, "{first}");
    for want in [
        "position error",
        "sensor-to-actuator latency",
        "node plant: ",
        "y (m) vs y_d",
    ] {
        assert!(first.contains(want), "{want:?} not on the screen:\n{first}");
    }
    // The counter advances (or the run already ended).
    let later = tmux.wait_for("w1", 60, "the counter advancing", |s| {
        s.contains("watch exit") || counter(s).is_some_and(|(n, _)| n > n1)
    });
    assert!(later.contains("watch exit") || counter(&later).unwrap().0 > n1);

    // The run's own terminal shows its progress line while it runs (or it already ended).
    let run_screen = tmux.wait_for("w0", 60, "the run's progress line", |s| {
        s.contains("samples, ") || s.contains("run exit")
    });
    if !run_screen.contains("run exit") {
        assert!(
            run_screen.contains("realtime run [") && run_screen.contains("deadline misses"),
            "{run_screen}"
        );
    }

    // A quiet run on a terminal draws no progress line, from start to end.
    let quiet = sh(&[
        AMSIM,
        "run",
        "--quiet",
        "--mode",
        "realtime",
        "--set",
        "simulation.duration=2",
        "-o",
        dir.join("quiet").to_str().unwrap(),
    ]);
    tmux.window("wq", &format!("{quiet}; echo \"quiet exit $?\"; sleep 600"));
    let start = Instant::now();
    loop {
        let s = tmux.screen("wq");
        assert!(!s.contains("samples, ") && !s.contains("eta"), "{s}");
        if s.contains("quiet exit") {
            // On a starved machine a realtime run may end early (a machine stall holds the
            // commands, and the plant refuses what the law then sends: exit 1, or a
            // divergence: exit 3); what is tested here is that no line was drawn.
            assert!(
                (s.contains("quiet exit 0") && s.contains("2001 of 2001 samples"))
                    || ((s.contains("quiet exit 1") || s.contains("quiet exit 3"))
                        && s.contains("of 2001 samples")),
                "{s}"
            );
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "the quiet run never ended:\n{s}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }

    // The watch's last screen says how the run ended, and the watch exited 0: with every
    // sample when the run completed; when a starved machine ended it early (exit 1 or 3, see
    // the quiet run above), as stopped, with no more samples than the run logged.
    let last = tmux.wait_for("w1", 300, "the watch's exit", |s| s.contains("watch exit"));
    assert!(last.contains("watch exit 0"), "{last}");
    let end = tmux.wait_for("w0", 300, "the run's exit", |s| s.contains("run exit"));
    if end.contains("run exit 0") {
        assert!(end.contains("6001 of 6001 samples"), "{end}");
        assert!(last.contains("run ended: all 6001 samples"), "{last}");
        assert_eq!(counter(&last), Some((6001, 6001)), "{last}");
    } else {
        assert!(
            end.contains("run exit 1") || end.contains("run exit 3"),
            "{end}"
        );
        let logged: u64 = end
            .replace('\n', " ")
            .split(" of 6001 samples")
            .next()
            .and_then(|head| head.rsplit(' ').next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no sample count in the run's summary:\n{end}"));
        let joined = last.replace('\n', "");
        assert!(joined.contains("run ended: stopped after"), "{last}");
        let (seen, planned) = counter(&last).unwrap_or_else(|| panic!("{last}"));
        assert!(
            planned == 6001 && seen <= logged,
            "{seen} > {logged}:\n{last}\n{end}"
        );
    }
    drop(tmux);
    common::ipc::assert_domain_clean(&domain);
    assert!(!listing().contains(&domain), "an ended run is not listed");
}

#[test]
fn a_run_whose_stderr_is_a_pipe_prints_no_progress_line() {
    let dir = common::temp_dir("watch", "pipe");
    let o = common::amsim(
        Path::new(&*dir),
        &["run", "--set", "simulation.duration=0.5", "-o", "out"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("eta") && !err.contains('\r'), "{err}");
}

#[test]
fn a_plain_watch_of_a_lockstep_run_that_waits_for_it_sees_every_row() {
    let dir = common::temp_dir("watch", "plain");
    let domain = format!("watchplain{}", std::process::id());
    let run = Command::new(AMSIM)
        .args(["run", "--domain", &domain, "--wait-for-taps", "1"])
        .args(["--set", "simulation.duration=2", "-o"])
        .arg(dir.join("out"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The watch refuses a domain that is not live yet: wait until the run lists it.
    let start = Instant::now();
    while !listing().contains(&domain) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{domain} never listed"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // stdout is a pipe: plain lines, then the summary.
    let w = Command::new(AMSIM)
        .args(["watch", "--domain", &domain])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&w.stdout);
    assert!(
        w.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&w.stderr)
    );
    // In lockstep the plant waits for a reader that keeps up: the watch saw every row.
    assert!(text.contains("run ended: all 2001 samples"), "{text}");
    assert!(text.contains("sample 2001 / 2001 (100.0 %)"), "{text}");
    assert!(text.contains("rows this watch missed: 0"), "{text}");
    assert!(
        !text.contains('\u{1b}'),
        "no terminal escapes in a pipe: {text}"
    );
    let o = run.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    common::ipc::assert_domain_clean(&domain);
}
