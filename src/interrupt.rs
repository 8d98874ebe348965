//! SIGINT and SIGTERM as a request to stop at the next safe point, for the training examples:
//! the run writes its training state and exits with the shell's status for the signal (130,
//! 143). A second signal of the same kind ends the process at once.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use signal_hook::consts::{SIGINT, SIGTERM};

/// A signal that asks a run to stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// SIGINT (Ctrl-C).
    Interrupt,
    /// SIGTERM (`kill`, a scheduler's stop).
    Terminate,
}

impl Signal {
    /// The exit status a shell reports for a process ended by this signal: 128 + its number.
    pub fn exit_code(self) -> u8 {
        match self {
            Self::Interrupt => 130,
            Self::Terminate => 143,
        }
    }

    /// The signal's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Interrupt => "SIGINT",
            Self::Terminate => "SIGTERM",
        }
    }
}

/// Watches for SIGINT and SIGTERM from [`Interrupt::install`] on.
#[derive(Debug, Clone)]
pub struct Interrupt {
    received: Arc<AtomicUsize>,
}

impl Interrupt {
    /// Installs the handlers. The first SIGINT or SIGTERM is recorded for
    /// [`received`](Self::received); a second one (of either kind) ends the process at once with its exit status.
    ///
    /// # Errors
    /// The OS error when a handler cannot be installed.
    pub fn install() -> std::io::Result<Self> {
        let received = Arc::new(AtomicUsize::new(0));
        let seen = Arc::new(AtomicBool::new(false));
        for sig in [SIGINT, SIGTERM] {
            let code = Self::code(sig).map_or(1, |s| i32::from(s.exit_code()));
            // In order: a signal after the first ends the process; the first is recorded.
            signal_hook::flag::register_conditional_shutdown(sig, code, Arc::clone(&seen))?;
            signal_hook::flag::register(sig, Arc::clone(&seen))?;
            signal_hook::flag::register_usize(sig, Arc::clone(&received), sig as usize)?;
        }
        Ok(Self { received })
    }

    fn code(sig: i32) -> Option<Signal> {
        match sig {
            SIGINT => Some(Signal::Interrupt),
            SIGTERM => Some(Signal::Terminate),
            _ => None,
        }
    }

    /// The first signal received, if any.
    pub fn received(&self) -> Option<Signal> {
        Self::code(self.received.load(Ordering::SeqCst) as i32)
    }
}
