//! The cross-field rules, on the processes as decoded: unique names, resolvable references, a
//! health report that holds every publisher, and (`bridge`) a bridge's imports resolved against
//! the remote pipeline. They run after every process was read, because a reference may point
//! forward in the file. The rules of single values are in [`crate::rules`].

mod bridge;

use std::collections::HashMap;

use crate::decode::document::Document;
use crate::decode::fields::Result;
use crate::decode::process::Decoded;
use crate::model::Role;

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
