//! SIGINT and SIGTERM during a long run. The first one sets a flag that the run checks
//! between frames, so that it stops on a whole frame with its files closed and its
//! manifest written; a second one of the same kind ends the program at once, for a
//! user who does not want to wait for the frame.

use signal_hook::consts::{SIGINT, SIGTERM};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

/// The signals received, once watched.
pub struct Watch {
    received: Arc<AtomicBool>,
    which: Arc<AtomicUsize>,
}

impl Watch {
    /// Starts watching for SIGINT and SIGTERM (until the program ends).
    pub fn start() -> std::io::Result<Self> {
        let received = Arc::new(AtomicBool::new(false));
        let which = Arc::new(AtomicUsize::new(0));
        for sig in [SIGINT, SIGTERM] {
            // Registered first, so that it sees the flag as the previous signal left
            // it: a second signal exits with the shell's code for death by it.
            signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, received.clone())?;
            signal_hook::flag::register(sig, received.clone())?;
            signal_hook::flag::register_usize(sig, which.clone(), sig as usize)?;
        }
        Ok(Self { received, which })
    }

    /// The signal received, if any: its name and the exit code a shell gives a
    /// program it ended (128 + its number: 130 for SIGINT, 143 for SIGTERM).
    pub fn received(&self) -> Option<(&'static str, u8)> {
        if !self.received.load(Ordering::SeqCst) {
            return None;
        }
        Some(match self.which.load(Ordering::SeqCst) as i32 {
            SIGTERM => ("SIGTERM", 143),
            _ => ("SIGINT", 130),
        })
    }
}
