//! A `timerfd` armed at absolute `CLOCK_MONOTONIC` deadlines, attachable to an iceoryx2 WaitSet.
//!
//! The WaitSet's own timeout is rounded up to the kernel's millisecond, which made a fixed-rate
//! loop either wake up late or stop listening for samples well before each deadline (at 1 kHz,
//! for the whole period). A timer file descriptor in the same WaitSet wakes it at the deadline to
//! the microsecond while samples keep waking it in between. iceoryx2 has no such attachment
//! (its deadlines are relative and ride on the same timeout), hence this small wrapper.

use iceoryx2::prelude::{FileDescriptor, FileDescriptorBased, SynchronousMultiplexing};

#[derive(Debug)]
pub struct DeadlineTimer {
    fd: FileDescriptor,
}

impl DeadlineTimer {
    pub fn new() -> std::io::Result<Self> {
        // SAFETY: plain syscall; the returned descriptor is owned by the FileDescriptor below.
        let raw = unsafe {
            libc::timerfd_create(
                libc::CLOCK_MONOTONIC,
                libc::TFD_NONBLOCK | libc::TFD_CLOEXEC,
            )
        };
        if raw < 0 {
            return Err(std::io::Error::last_os_error());
        }
        let fd = FileDescriptor::new(raw).ok_or_else(|| {
            std::io::Error::other(format!("timerfd {raw} is not a valid descriptor"))
        })?;
        Ok(Self { fd })
    }

    fn raw(&self) -> i32 {
        // SAFETY: the descriptor stays owned by self; it is only passed to syscalls.
        unsafe { self.fd.native_handle() }
    }

    /// Fires once when `CLOCK_MONOTONIC` reaches `deadline_ns` (at once if it has). Re-arming
    /// discards an earlier expiry that was not read.
    pub fn arm(&self, deadline_ns: u64) -> std::io::Result<()> {
        // A zero it_value would disarm the timer: the earliest real deadline is 1 ns.
        let deadline_ns = deadline_ns.max(1);
        let spec = libc::itimerspec {
            it_interval: libc::timespec {
                tv_sec: 0,
                tv_nsec: 0,
            },
            it_value: libc::timespec {
                tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
                tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
            },
        };
        // SAFETY: valid descriptor and itimerspec; the old value may be null.
        let rc = unsafe {
            libc::timerfd_settime(
                self.raw(),
                libc::TFD_TIMER_ABSTIME,
                &spec,
                core::ptr::null_mut(),
            )
        };
        if rc == 0 {
            Ok(())
        } else {
            Err(std::io::Error::last_os_error())
        }
    }

    /// Consumes an expiry, so the descriptor stops being readable.
    pub fn clear(&self) {
        let mut expirations = 0u64;
        // SAFETY: reads 8 bytes into a u64 we own; EAGAIN (nothing expired) is fine.
        let _ = unsafe {
            libc::read(
                self.raw(),
                (&mut expirations as *mut u64).cast(),
                core::mem::size_of::<u64>(),
            )
        };
    }
}

impl FileDescriptorBased for DeadlineTimer {
    fn file_descriptor(&self) -> &FileDescriptor {
        &self.fd
    }
}

impl SynchronousMultiplexing for DeadlineTimer {}
