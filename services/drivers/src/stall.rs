//! Stalling on request, for fault injection: after SIGUSR1 a driver stops publishing but stays
//! alive (its process runs, its iceoryx2 node stays alive, its schedule goes on); SIGUSR2 makes
//! it publish again. This is what a hung sensor bus looks like to the rest of the pipeline, and
//! what `shmfusion chaos stall` sends. Signals need no extra service or port, and a driver that
//! is stalled this way can still be stopped with SIGTERM as usual.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// The signal that stalls a driver.
pub const STALL_SIGNAL: i32 = signal_hook::consts::SIGUSR1;
/// The signal that resumes it.
pub const RESUME_SIGNAL: i32 = signal_hook::consts::SIGUSR2;

/// Whether the driver was told to stall. The handlers only store a number.
#[derive(Clone, Debug)]
pub struct StallSwitch {
    state: Arc<AtomicUsize>,
}

impl StallSwitch {
    pub fn install() -> std::io::Result<Self> {
        let state = Arc::new(AtomicUsize::new(0));
        signal_hook::flag::register_usize(STALL_SIGNAL, Arc::clone(&state), 1)?;
        signal_hook::flag::register_usize(RESUME_SIGNAL, Arc::clone(&state), 0)?;
        Ok(Self { state })
    }

    pub fn stalled(&self) -> bool {
        self.state.load(Ordering::Relaxed) == 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_signals_switch_the_stall_on_and_off() {
        let switch = StallSwitch::install().unwrap();
        assert!(!switch.stalled());
        // SAFETY: raise delivers the signal to this thread; the handlers only store a number.
        unsafe { libc::raise(STALL_SIGNAL) };
        assert!(switch.stalled());
        unsafe { libc::raise(RESUME_SIGNAL) };
        assert!(!switch.stalled());
    }
}
