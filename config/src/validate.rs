//! The rules a value must satisfy beyond its TOML type.
//!
//! Single-value rules are plain predicates so they read like the specification; the cross-process
//! rules (unique names, resolvable references) run after every process was read, because a
//! reference may point forward in the file.

use std::collections::HashMap;

use crate::decode::document::Document;
use crate::decode::fields::Result;
use crate::decode::process::Decoded;
use crate::model::{Role, MIN_CHUNK_SIZE_BYTES};

/// What a prefix or process name may look like: both end up inside iceoryx2 service names and
/// file names, so they stay short and free of separators.
pub(crate) const NAME_RULE: &str = "1 to 32 characters of A-Z, a-z, 0-9, '_' or '-'";

/// Whether `name` follows [`NAME_RULE`].
pub(crate) fn is_valid_name(name: &str) -> bool {
    (1..=32).contains(&name.len())
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

/// Positive and finite: rates, time constants, noise figures, periods. Zero, negative, NaN and
/// infinity would each turn into a division by zero or a loop that never sleeps.
pub(crate) fn is_positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

/// Whether a logger chunk size is acceptable: at least the minimum, and no more than the
/// log reader accepts.
pub(crate) fn is_valid_chunk_size(bytes: i64) -> bool {
    bytes >= MIN_CHUNK_SIZE_BYTES as i64
        && bytes <= shmfusion_formats::mcap_log::MAX_CHUNK_BYTES as i64
}

/// Process names are unique: they name services and appear in the health table.
pub(crate) fn check_unique_names(doc: &Document<'_>, decoded: &[Decoded<'_>]) -> Result<()> {
    let mut first_line: HashMap<&str, usize> = HashMap::new();
    for entry in decoded {
        let name = entry.process.name.as_str();
        if let Some(&line) = first_line.get(name) {
            return Err(entry.name.error(
                doc,
                format!("duplicate process name `{name}` (first defined at line {line})"),
            ));
        }
        first_line.insert(name, entry.name.line);
    }
    Ok(())
}

/// Estimator names are unique across the file: each names a fused-state service.
pub(crate) fn check_unique_estimators(doc: &Document<'_>, decoded: &[Decoded<'_>]) -> Result<()> {
    let mut first_line: HashMap<&str, usize> = HashMap::new();
    for estimator in decoded.iter().flat_map(|entry| &entry.estimators) {
        let name = estimator.settings.name.as_str();
        if let Some(&line) = first_line.get(name) {
            return Err(estimator.name.error(
                doc,
                format!("duplicate estimator name `{name}` (first defined at line {line})"),
            ));
        }
        first_line.insert(name, estimator.name.line);
    }
    Ok(())
}

/// A health monitor reports on every publisher but its own in one report, which holds at most
/// [`crate::limits::MAX_PUBLISHERS`]: a configuration with more is refused at the process
/// that makes one too many (nothing may go unwatched silently).
pub(crate) fn check_publisher_count(doc: &Document<'_>, decoded: &[Decoded<'_>]) -> Result<()> {
    let limit = crate::limits::MAX_PUBLISHERS;
    for monitor in decoded
        .iter()
        .filter(|d| matches!(d.process.role, Role::Health(_)))
    {
        let mut watched = 0;
        for entry in decoded {
            if std::ptr::eq(entry, monitor) {
                continue;
            }
            watched += crate::model::channels::channels_of(&entry.process).len();
            if watched > limit {
                return Err(entry.name.error(
                    doc,
                    format!(
                        "with this process the health monitor `{}` would watch {watched} \
                         publishers (every sensor, a simulated IMU's truth, each estimator, \
                         each controller and other health monitor); one health report holds at \
                         most {limit} (shm_types::MAX_HEALTH_ENTRIES): use fewer processes or \
                         estimators",
                        monitor.process.name
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Every controller's `estimator` names an estimator of a fusion process.
pub(crate) fn check_estimators(doc: &Document<'_>, decoded: &[Decoded<'_>]) -> Result<()> {
    let names: Vec<&str> = decoded
        .iter()
        .flat_map(|entry| &entry.estimators)
        .map(|e| e.settings.name.as_str())
        .collect();
    for entry in decoded {
        let (Role::Controller(controller), Some(field)) = (&entry.process.role, &entry.estimator)
        else {
            continue;
        };
        let name = controller.estimator.as_str();
        if !names.contains(&name) {
            return Err(field.error(
                doc,
                format!(
                    "estimator `{name}` is not an estimator of any fusion process (they are: {})",
                    names.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert!(is_valid_name("imu"));
        assert!(is_valid_name("a-B_9"));
        assert!(is_valid_name(&"x".repeat(32)));
        assert!(!is_valid_name(&"x".repeat(33)));
        assert!(!is_valid_name(""));
        assert!(!is_valid_name("a b"));
        assert!(!is_valid_name("a/b"));
        assert!(!is_valid_name("é"));
    }

    #[test]
    fn positive_numbers() {
        assert!(is_positive(1e-9));
        for bad in [0.0, -0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(!is_positive(bad), "{bad}");
        }
    }

    #[test]
    fn chunk_sizes() {
        assert!(is_valid_chunk_size(1024));
        assert!(!is_valid_chunk_size(1023));
        assert!(!is_valid_chunk_size(-1));
    }
}
