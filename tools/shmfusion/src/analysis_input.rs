//! What the analysis subcommands share: opening an input file with a progress bar and
//! reporting bad input (exit status 2).

use std::fs::File;
use std::io::Read;
use std::path::Path;
use std::process::ExitCode;

use indicatif::{ProgressBar, ProgressStyle};
use shmfusion_process::context::EXIT_CONFIG;

/// Inputs smaller than this are read without a progress bar (they take no noticeable time).
const PROGRESS_FROM_BYTES: u64 = 8 << 20;

/// An input file, read through a progress bar on stderr when it is large (indicatif draws
/// nothing when stderr is not a terminal).
pub struct Input {
    /// The name errors use.
    pub source: String,
    pub reader: Box<dyn Read>,
    pub progress: ProgressBar,
}

impl Input {
    pub fn open(path: &Path, what: &str) -> Result<Self, String> {
        let source = path.display().to_string();
        let file = File::open(path).map_err(|e| format!("{source}: cannot open: {e}"))?;
        let length = file.metadata().map(|m| m.len()).unwrap_or(0);
        let progress = if length >= PROGRESS_FROM_BYTES {
            let bar = ProgressBar::new(length).with_message(what.to_string());
            if let Ok(style) = ProgressStyle::with_template(
                "{msg} [{bar:30}] {bytes}/{total_bytes} {bytes_per_sec} eta {eta}",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar
        } else {
            ProgressBar::hidden()
        };
        let reader = Box::new(progress.wrap_read(file));
        Ok(Self {
            source,
            reader,
            progress,
        })
    }
}

/// Logs a bad-input error and gives exit status 2.
pub fn bad_input(command: &str, error: impl std::fmt::Display) -> ExitCode {
    tracing::error!("{command}: {error}");
    ExitCode::from(EXIT_CONFIG)
}

/// Writes a command's output to stdout. A closed pipe (`| head`) ends the output quietly
/// instead of panicking as `println!` would.
pub fn emit(command: &str, text: &str) -> ExitCode {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!("{command}: writing the output: {e}");
            ExitCode::FAILURE
        }
    }
}
