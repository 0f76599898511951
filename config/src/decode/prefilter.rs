//! The fusion process's pre-filters (dissertation §5.2), one per input channel:
//!
//! ```toml
//! [process.prefilter]
//! accelerometer = { kind = "median", faults = 1 }         # window 2·faults + 1
//! gyro = { kind = "diagnostic", threshold = 0.5, extrapolation = "first_order" }
//! magnetometer = { kind = "closest_pair" }                 # threshold-less, k = 3
//! range = { kind = "diagnostic", threshold = 0.3, reacquire_after = 20 }
//! ```
//!
//! Channels: accelerometer, gyro, magnetometer (per axis), range, air_temperature,
//! air_pressure. A diagnostic filter's threshold is in the channel's SI unit; `extrapolation` is
//! `zero_order` (default) or `first_order`; `reacquire_after` (default 50) accepts a genuine
//! step after that many rejections in a row. An absent channel is not filtered.

use crate::decode::estimator::optional_positive;
use crate::decode::fields::{Result, Section};
use crate::model::{ChannelFilter, Extrapolation, PrefilterConfig, PREFILTER_CHANNELS};

const KINDS: [&str; 3] = ["median", "diagnostic", "closest_pair"];

/// Reads the fusion process's `prefilter` table.
pub(crate) fn prefilter_settings(table: &Section<'_>) -> Result<PrefilterConfig> {
    table.deny_unknown(&PREFILTER_CHANNELS, "the prefilter table")?;
    let mut config = PrefilterConfig::default();
    for channel in PREFILTER_CHANNELS {
        if let Some(filter) = table.table(channel)? {
            *config.slot(channel) = Some(channel_filter(&filter)?);
        }
    }
    Ok(config)
}

fn channel_filter(table: &Section<'_>) -> Result<ChannelFilter> {
    let (kind_field, kind) = table.required_string(
        "kind",
        &format!("for a pre-filter (one of {})", KINDS.join(", ")),
    )?;
    match kind {
        "median" => {
            table.deny_unknown(&["kind", "faults"], "a median pre-filter")?;
            let faults = match table.integer("faults")? {
                None => return Err(table.missing("faults", "required for a median pre-filter")),
                Some((field, n)) if !(1..=50).contains(&n) => {
                    return Err(field.error(&table.doc, "faults must be 1 to 50"))
                }
                Some((_, n)) => n as u32,
            };
            Ok(ChannelFilter::Median { faults })
        }
        "diagnostic" => {
            table.deny_unknown(
                &["kind", "threshold", "extrapolation", "reacquire_after"],
                "a diagnostic pre-filter",
            )?;
            let Some(threshold) = optional_positive(
                table,
                "threshold",
                "threshold must be a positive number (the channel's SI unit)",
            )?
            else {
                return Err(table.missing("threshold", "required for a diagnostic pre-filter"));
            };
            let extrapolation = match table.string("extrapolation")? {
                None => Extrapolation::ZeroOrder,
                Some((_, "zero_order")) => Extrapolation::ZeroOrder,
                Some((_, "first_order")) => Extrapolation::FirstOrder,
                Some((field, other)) => {
                    return Err(field.error(
                        &table.doc,
                        format!(
                            "unknown extrapolation `{other}` (expected zero_order or first_order)"
                        ),
                    ))
                }
            };
            let reacquire_after = match table.integer("reacquire_after")? {
                None => 50,
                Some((field, n)) if !(1..=1_000_000).contains(&n) => {
                    return Err(field.error(&table.doc, "reacquire_after must be 1 to 1000000"))
                }
                Some((_, n)) => n as u32,
            };
            Ok(ChannelFilter::Diagnostic {
                threshold,
                extrapolation,
                reacquire_after,
            })
        }
        "closest_pair" => {
            table.deny_unknown(&["kind"], "a closest_pair pre-filter")?;
            Ok(ChannelFilter::ClosestPair)
        }
        _ => Err(kind_field.error(
            &table.doc,
            format!(
                "unknown pre-filter kind `{kind}` (expected one of {})",
                KINDS.join(", ")
            ),
        )),
    }
}
