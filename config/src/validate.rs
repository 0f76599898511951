//! The rules a value must satisfy beyond its TOML type.
//!
//! Single-value rules are plain predicates so they read like the specification; the cross-process
//! rules (unique names, resolvable references) run after every process was read, because a
//! reference may point forward in the file.

use std::collections::HashMap;

use crate::document::Document;
use crate::fields::Result;
use crate::model::{Role, MIN_CHUNK_SIZE_BYTES};
use crate::process::Decoded;

/// What a prefix or process name may look like: both end up inside iceoryx2 service names and
/// file names, so they stay short and free of separators.
pub(crate) const NAME_RULE: &str = "1 to 32 characters of A-Z, a-z, 0-9, '_' or '-'";

pub(crate) const RATE_RULE: &str = "rate must be a positive number of hertz";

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

/// Whether a logger chunk size is acceptable.
pub(crate) fn is_valid_chunk_size(bytes: i64) -> bool {
    bytes >= MIN_CHUNK_SIZE_BYTES as i64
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
