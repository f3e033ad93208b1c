//! Progress lines of the long commands (`amsim run`, `amsim bench ipc`, `amsim compare` /
//! `simulate`), drawn with indicatif on stderr — only when stderr is a terminal and `--quiet`
//! was not given, so pipes and CI logs get nothing; without colour when `NO_COLOR` is set.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Whether to show progress: not `quiet`, and stderr is a terminal.
pub fn wanted(quiet: bool) -> bool {
    !quiet && std::io::stderr().is_terminal()
}

/// A bar of `len` steps with `template` (an indicatif template whose bar is `{bar}`; the
/// colour `.cyan/blue` is added unless `NO_COLOR` is set), drawn on stderr if `show`, else
/// hidden.
pub fn bar(len: u64, template: &str, show: bool) -> ProgressBar {
    let template = styled(template, crate::watch::colour());
    let style = ProgressStyle::with_template(&template)
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    let target = if show {
        ProgressDrawTarget::stderr_with_hz(4)
    } else {
        ProgressDrawTarget::hidden()
    };
    ProgressBar::with_draw_target(Some(len), target).with_style(style)
}

/// `template` with its `{bar}` 30 wide, in colour (cyan on blue) if `colour`.
pub fn styled(template: &str, colour: bool) -> String {
    if colour {
        template.replace("{bar}", "{bar:30.cyan/blue}")
    } else {
        template.replace("{bar}", "{bar:30}")
    }
}

/// Rows of an in-process study counted by its loops, shown as a bar once the study has run
/// longer than [`StudyProgress::AFTER`] (a short run prints nothing).
pub struct StudyProgress {
    /// Rows produced so far (the loops add to it).
    pub rows: AtomicU64,
    done: AtomicBool,
}

impl Default for StudyProgress {
    fn default() -> Self {
        Self::new()
    }
}

impl StudyProgress {
    /// How long a study runs before its bar appears.
    pub const AFTER: Duration = Duration::from_secs(2);

    /// Nothing counted yet.
    pub fn new() -> Self {
        Self {
            rows: AtomicU64::new(0),
            done: AtomicBool::new(false),
        }
    }

    /// Say the loops are over ([`StudyProgress::follow`] returns).
    pub fn finish(&self) {
        self.done.store(true, Ordering::Release);
    }

    /// Until [`StudyProgress::finish`]: after [`StudyProgress::AFTER`], show the rows done of
    /// `total` (sleeping between looks; call on a thread of its own).
    pub fn follow(&self, total: u64, what: &str) {
        let start = Instant::now();
        let mut bar: Option<ProgressBar> = None;
        while !self.done.load(Ordering::Acquire) {
            // Short sleeps: the study's end is noticed within 20 ms.
            std::thread::sleep(Duration::from_millis(20));
            if bar.is_none() && start.elapsed() >= Self::AFTER {
                let b = self::bar(
                    total,
                    &format!("{what} [{{bar}}] {{pos}}/{{len}} samples, eta {{eta}}"),
                    true,
                );
                b.reset_elapsed();
                bar = Some(b);
            }
            if let Some(b) = &bar {
                b.set_position(self.rows.load(Ordering::Relaxed).min(total));
            }
        }
        if let Some(b) = bar {
            b.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_color_leaves_the_bar_without_colour() {
        assert_eq!(styled("[{bar}] {pos}", true), "[{bar:30.cyan/blue}] {pos}");
        assert_eq!(styled("[{bar}] {pos}", false), "[{bar:30}] {pos}");
        for colour in [true, false] {
            assert!(ProgressStyle::with_template(&styled("[{bar}] {pos}", colour)).is_ok());
        }
    }

    #[test]
    fn a_hidden_bar_counts_and_a_short_study_shows_nothing() {
        let b = bar(10, "[{bar}] {pos}/{len}", false);
        b.inc(3);
        assert_eq!(b.position(), 3);
        assert!(b.is_hidden());
        let p = StudyProgress::new();
        p.rows.fetch_add(5, Ordering::Relaxed);
        p.finish();
        // Returns at once (done), and never drew a bar.
        p.follow(10, "test");
        assert_eq!(p.rows.load(Ordering::Relaxed), 5);
    }
}
