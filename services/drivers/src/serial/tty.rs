//! Opening a tty for reading in raw mode.
//!
//! termios through `nix`: raw mode (no line editing, no echo, no translation of CR or NL, 8 data
//! bits), the configured baud rate, reads that return whatever has arrived. The descriptor is
//! non-blocking and read after `poll`, so the driver can notice a stop request between bytes.
//! A path that is not a terminal (a FIFO fed by another program) is read as a plain byte stream,
//! with a warning; a regular file is refused (that is what replay is for).

use std::os::fd::{AsFd, OwnedFd};
use std::path::Path;

use nix::fcntl::{open, OFlag};
use nix::sys::stat::Mode;
use nix::sys::termios::{self, BaudRate, ControlFlags, SetArg, SpecialCharacterIndices};

/// The termios constant of a baud rate the configuration accepted.
pub fn baud_rate(baud: u32) -> Option<BaudRate> {
    Some(match baud {
        1200 => BaudRate::B1200,
        2400 => BaudRate::B2400,
        4800 => BaudRate::B4800,
        9600 => BaudRate::B9600,
        19_200 => BaudRate::B19200,
        38_400 => BaudRate::B38400,
        57_600 => BaudRate::B57600,
        115_200 => BaudRate::B115200,
        230_400 => BaudRate::B230400,
        460_800 => BaudRate::B460800,
        500_000 => BaudRate::B500000,
        921_600 => BaudRate::B921600,
        1_000_000 => BaudRate::B1000000,
        _ => return None,
    })
}

/// Opens `path` and puts it into raw mode at `baud`.
pub fn open_raw(path: &Path, baud: u32) -> anyhow::Result<OwnedFd> {
    let fd = open(
        path,
        OFlag::O_RDWR | OFlag::O_NOCTTY | OFlag::O_NONBLOCK | OFlag::O_CLOEXEC,
        Mode::empty(),
    )
    .map_err(|e| anyhow::anyhow!("{}: cannot open: {e}", path.display()))?;
    // A regular file would be read again from the start at every "reopen".
    let stat = nix::sys::stat::fstat(fd.as_fd())
        .map_err(|e| anyhow::anyhow!("{}: cannot stat: {e}", path.display()))?;
    if nix::sys::stat::SFlag::from_bits_truncate(stat.st_mode) & nix::sys::stat::SFlag::S_IFMT
        == nix::sys::stat::SFlag::S_IFREG
    {
        anyhow::bail!(
            "{}: is a regular file, not a device (a recording is replayed with source = \"replay\")",
            path.display()
        );
    }
    match termios::tcgetattr(fd.as_fd()) {
        Ok(mut settings) => {
            termios::cfmakeraw(&mut settings);
            let speed = baud_rate(baud).ok_or_else(|| {
                anyhow::anyhow!("{}: unsupported baud rate {baud}", path.display())
            })?;
            termios::cfsetspeed(&mut settings, speed)
                .map_err(|e| anyhow::anyhow!("{}: cannot set {baud} baud: {e}", path.display()))?;
            // Ignore modem control lines (a USB adapter without DCD would never deliver), and
            // enable the receiver.
            settings.control_flags |= ControlFlags::CLOCAL | ControlFlags::CREAD;
            settings.control_chars[SpecialCharacterIndices::VMIN as usize] = 1;
            settings.control_chars[SpecialCharacterIndices::VTIME as usize] = 0;
            termios::tcsetattr(fd.as_fd(), SetArg::TCSANOW, &settings).map_err(|e| {
                anyhow::anyhow!("{}: cannot configure the tty: {e}", path.display())
            })?;
        }
        Err(nix::errno::Errno::ENOTTY) => {
            tracing::warn!(path = %path.display(), "not a terminal: reading it as a byte stream");
        }
        Err(e) => anyhow::bail!("{}: cannot read the tty settings: {e}", path.display()),
    }
    Ok(fd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_files_and_missing_paths_are_refused_with_the_path() {
        let path = std::env::temp_dir().join(format!("shmfusion-tty-test-{}", std::process::id()));
        std::fs::write(&path, b"1,2,3\n").unwrap();
        let err = open_raw(&path, 115_200).unwrap_err().to_string();
        std::fs::remove_file(&path).unwrap();
        assert!(
            err.contains("regular file") && err.contains(&*path.to_string_lossy()),
            "{err}"
        );
        let err = open_raw(Path::new("/dev/shmfusion-no-such-tty"), 9600).unwrap_err();
        assert!(err.to_string().contains("cannot open"), "{err}");
    }

    #[test]
    fn every_configured_baud_rate_has_a_termios_constant() {
        for baud in shmfusion_config::device_source::BAUD_RATES {
            assert!(baud_rate(baud).is_some(), "{baud}");
        }
    }
}
