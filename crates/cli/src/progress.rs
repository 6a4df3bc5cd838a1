//! Progress of long operations, on stderr.
//!
//! On a terminal, an operation still running after a second shows one line,
//! `fit: EM iteration 12 of 200, log-likelihood -3.2104 (7 s)`, redrawn ten
//! times a second and erased when the operation ends, so the output of a
//! quick command is unchanged. Elsewhere (a pipe, a log file) nothing is
//! shown, unless `RIEPBD_PROGRESS=always` asks for plain lines, one a second
//! from the start and one with the final status; `RIEPBD_PROGRESS=never` turns progress off on a terminal.

use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// One line redrawn in place after a second (a terminal).
    Line,
    /// A plain line a second (`RIEPBD_PROGRESS=always`).
    Log,
}

impl Mode {
    fn from_environment() -> Option<Self> {
        match std::env::var("RIEPBD_PROGRESS").as_deref() {
            Ok("always") => Some(Mode::Log),
            Ok("never") => None,
            _ => std::io::stderr().is_terminal().then_some(Mode::Line),
        }
    }

    /// How long an operation runs before it is shown, and how often it is
    /// redrawn then.
    fn timing(self) -> (Duration, Duration) {
        match self {
            Mode::Line => (Duration::from_secs(1), Duration::from_millis(100)),
            Mode::Log => (Duration::ZERO, Duration::from_secs(1)),
        }
    }
}

/// The progress of one operation: a status that the operation updates and
/// a thread that shows it (none when progress is not shown). Dropping it
/// ends the display.
#[derive(Debug)]
pub(crate) struct Progress {
    status: Arc<Mutex<String>>,
    stop: Arc<AtomicBool>,
    shower: Option<JoinHandle<()>>,
}

impl Progress {
    /// Starts showing the operation `what` (e.g. `fit`).
    pub(crate) fn start(what: &str) -> Self {
        let status = Arc::new(Mutex::new(String::from("starting")));
        let stop = Arc::new(AtomicBool::new(false));
        let shower = Mode::from_environment().map(|mode| {
            let (status, stop, what) = (status.clone(), stop.clone(), what.to_string());
            std::thread::spawn(move || show(mode, &what, &status, &stop))
        });
        Progress {
            status,
            stop,
            shower,
        }
    }

    /// Sets the status shown; `status` is only called when progress is
    /// shown, so a hot loop pays nothing for it otherwise.
    pub(crate) fn set(&self, status: impl FnOnce() -> String) {
        if self.shower.is_some()
            && let Ok(mut s) = self.status.lock()
        {
            *s = status();
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.shower.take() {
            let _ = t.join();
        }
    }
}

/// The showing thread: waits out the delay, then draws the status at the
/// mode's rate until told to stop, and erases its line.
fn show(mode: Mode, what: &str, status: &Mutex<String>, stop: &AtomicBool) {
    let (delay, every) = mode.timing();
    let start = Instant::now();
    let tick = Duration::from_millis(20);
    let draw = |now: Instant| {
        let text = status.lock().map(|s| s.clone()).unwrap_or_default();
        let line = format!("{what}: {text} ({} s)", (now - start).as_secs());
        let mut err = std::io::stderr().lock();
        let _ = match mode {
            Mode::Line => write!(err, "\r\x1b[2K{line}"),
            Mode::Log => writeln!(err, "{line}"),
        };
        let _ = err.flush();
    };
    let mut drawn: Option<Instant> = None;
    while !stop.load(Ordering::Relaxed) {
        let now = Instant::now();
        if now - start >= delay && drawn.is_none_or(|t| now - t >= every) {
            draw(now);
            drawn = Some(now);
        }
        std::thread::sleep(tick);
    }
    match mode {
        // The line is erased; a log ends with the final status.
        Mode::Line if drawn.is_some() => {
            let _ = write!(std::io::stderr().lock(), "\r\x1b[2K");
        }
        Mode::Log => draw(Instant::now()),
        Mode::Line => {}
    }
}

/// The status of an EM iteration.
pub(crate) fn em_status(p: &riepbd::stats::EmProgress) -> String {
    let run = if p.runs > 1 {
        format!("run {} of {}, ", p.run + 1, p.runs)
    } else {
        String::new()
    };
    format!(
        "{run}EM iteration {} of at most {}, log-likelihood {:.4} per sample",
        p.iteration, p.max_iter, p.log_likelihood
    )
}
