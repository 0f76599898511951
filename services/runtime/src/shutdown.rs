//! Clean shutdown on SIGINT and SIGTERM.
//!
//! The handlers only set a flag; every loop checks it at least once per wake-up, and blocking
//! calls return early because the signal interrupts them (iceoryx2's own signal handling is
//! switched off so there is exactly one owner of these signals).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Set once SIGINT or SIGTERM arrived.
#[derive(Clone, Debug)]
pub struct Shutdown {
    requested: Arc<AtomicBool>,
}

impl Shutdown {
    /// Installs the handlers.
    pub fn install() -> std::io::Result<Self> {
        let requested = Arc::new(AtomicBool::new(false));
        for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(signal, Arc::clone(&requested))?;
        }
        Ok(Self { requested })
    }

    pub fn requested(&self) -> bool {
        self.requested.load(Ordering::Relaxed)
    }

    /// Asks for shutdown from inside the process (a duration ran out).
    pub fn request(&self) {
        self.requested.store(true, Ordering::Relaxed);
    }
}
