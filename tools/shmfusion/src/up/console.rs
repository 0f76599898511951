//! `up`'s console: the one writer of its stderr. Every child's log lines come through it,
//! prefixed with the child's name (`[imu] …`, as ros2 launch does), and so do `up`'s own.
//!
//! On a terminal the health monitor's table stays at the bottom and is redrawn in place: a
//! line is printed above it by erasing the table, printing the line and drawing the table
//! again. Off a terminal (a pipe, a file) the table is not printed at all: the health monitor
//! logs every change of state, and those lines are what a log needs.

use std::io::Write;
use std::sync::{Arc, Mutex};

/// Erase from the cursor to the end of the screen.
const ERASE_DOWN: &str = "\x1b[J";

#[derive(Default)]
struct Screen {
    /// The table as last drawn, one string per line.
    table: Vec<String>,
    /// Whether `table` is on the screen now.
    drawn: bool,
}

/// The console, shared by the relay threads and `up`'s own logging.
#[derive(Clone)]
pub struct Console {
    terminal: bool,
    colour: bool,
    screen: Arc<Mutex<Screen>>,
}

impl std::fmt::Debug for Console {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Console")
            .field("terminal", &self.terminal)
            .finish()
    }
}

impl Console {
    /// The console of this process's stderr.
    pub fn stderr() -> Self {
        use std::io::IsTerminal;
        Self {
            terminal: std::io::stderr().is_terminal(),
            colour: shmfusion_process::context::colour_stderr(),
            screen: Arc::default(),
        }
    }

    pub fn colour(&self) -> bool {
        self.colour
    }

    /// Prints `text` (one or more whole lines, each ending in a newline) above the table.
    pub fn print(&self, text: &str) {
        let mut screen = self.screen.lock().unwrap_or_else(|e| e.into_inner());
        let mut out = String::new();
        if screen.drawn {
            out.push_str(&erase(screen.table.len()));
        }
        out.push_str(text);
        if self.terminal && !screen.table.is_empty() {
            out.push_str(&screen.table.join("\n"));
            out.push('\n');
            screen.drawn = true;
        }
        write_all(&out);
    }

    /// Replaces the health table; shown only on a terminal.
    pub fn table(&self, lines: Vec<String>) {
        if !self.terminal {
            return;
        }
        let mut screen = self.screen.lock().unwrap_or_else(|e| e.into_inner());
        let mut out = String::new();
        if screen.drawn {
            out.push_str(&erase(screen.table.len()));
        }
        out.push_str(&lines.join("\n"));
        out.push('\n');
        screen.table = lines;
        screen.drawn = true;
        write_all(&out);
    }

    /// Takes the table off the screen for good (at the stop: the last table stays above the
    /// lines that follow, as a record of the end state).
    pub fn release(&self) {
        let mut screen = self.screen.lock().unwrap_or_else(|e| e.into_inner());
        screen.table.clear();
        screen.drawn = false;
    }
}

/// Moves the cursor up over `lines` lines and erases them.
fn erase(lines: usize) -> String {
    if lines == 0 {
        String::new()
    } else {
        format!("\x1b[{lines}F{ERASE_DOWN}")
    }
}

fn write_all(text: &str) {
    let stderr = std::io::stderr();
    let mut lock = stderr.lock();
    let _ = lock.write_all(text.as_bytes());
    let _ = lock.flush();
}

/// `up`'s own log output, through the console (see [`shmfusion_process::context::init_logging_with`]).
pub struct ConsoleWriter {
    console: Console,
    buffer: Vec<u8>,
}

impl Write for ConsoleWriter {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        self.buffer.extend_from_slice(bytes);
        Ok(bytes.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Drop for ConsoleWriter {
    /// tracing writes one event per writer: the whole event is printed at once.
    fn drop(&mut self) {
        if !self.buffer.is_empty() {
            self.console.print(&String::from_utf8_lossy(&self.buffer));
        }
    }
}

/// The console every `up` of this process prints through (one per process).
pub fn global() -> &'static Console {
    static CONSOLE: std::sync::OnceLock<Console> = std::sync::OnceLock::new();
    CONSOLE.get_or_init(Console::stderr)
}

/// A `MakeWriter` for tracing that prints through [`global`].
pub fn make_writer() -> tracing_subscriber::fmt::writer::BoxMakeWriter {
    tracing_subscriber::fmt::writer::BoxMakeWriter::new(|| ConsoleWriter {
        console: global().clone(),
        buffer: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erasing_moves_up_over_the_table_and_clears_below() {
        assert_eq!(erase(0), "");
        assert_eq!(erase(3), "\x1b[3F\x1b[J");
    }
}
