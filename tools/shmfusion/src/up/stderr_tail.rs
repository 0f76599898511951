//! The newest lines of each child's standard error, kept for the error that gives up on it
//! (both the child's own reader and the log relay feed it).

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

/// Lines of a child's standard error kept for the error that gives up on it.
const KEPT_STDERR_LINES: usize = 20;

/// The newest lines of a child's standard error, over all its runs.
pub type StderrTail = Arc<Mutex<VecDeque<String>>>;

/// Keeps `line` among the newest [`KEPT_STDERR_LINES`] of `tail`.
pub fn keep_line(tail: &StderrTail, line: String) {
    let mut kept = tail.lock().unwrap_or_else(|p| p.into_inner());
    if kept.len() == KEPT_STDERR_LINES {
        kept.pop_front();
    }
    kept.push_back(line);
}
