//! Reading a fusion process's `[[process.estimator]]` tables: which estimators it runs, each with
//! its name (which names its fused-state service), its output rate and its method's settings.

use toml::de::DeValue;

use crate::decode::fields::{with_article, Field, Result, Section};
use crate::model::{
    ComplementarySettings, ErrorStateSettings, EstimatorMethod, EstimatorSettings, LnsModel,
    LnsSettings, NoiseSettings,
};
use crate::rules::{is_positive, is_valid_name, NAME_RULE};

/// Every accepted estimator `kind`, in the order error messages list them.
pub(crate) const ESTIMATOR_KINDS: [&str; 5] =
    ["complementary", "gravity_kf", "lns", "error_state", "mekf"];

const COMMON_KEYS: [&str; 3] = ["name", "kind", "rate_hz"];
const COMPLEMENTARY_KEYS: [&str; 5] = [
    "tau_s",
    "accel_vrw",
    "gyro_arw",
    "accel_gate_deg",
    "learn_gyro_bias",
];
const NOISE_KEYS: [&str; 2] = ["gyro_noise", "accel_noise"];
const LNS_KEYS: [&str; 3] = ["gyro_noise", "accel_noise", "model"];
const ERROR_STATE_KEYS: [&str; 3] = ["gyro_noise", "accel_noise", "magnetic_declination_rad"];

/// Why a complementary table must hold one of the two forms.
const COMPLEMENTARY_RULE: &str =
    "give tau_s, or both accel_vrw and gyro_arw (then tau = accel_vrw / (g * gyro_arw))";

const NO_ESTIMATOR: &str =
    "a fusion process needs at least one [[process.estimator]] table (name, kind, rate_hz)";

/// An estimator as read, with its `name` key for the cross-process checks.
pub(crate) struct DecodedEstimator<'a> {
    pub settings: EstimatorSettings,
    pub name: Field<'a>,
}

/// Reads the `estimator` array of the fusion process `section`, whose loop runs at
/// `process_rate_hz` (an estimator's default rate, and its highest).
pub(crate) fn decode_estimators<'a>(
    section: &Section<'a>,
    process_rate_hz: f64,
) -> Result<Vec<DecodedEstimator<'a>>> {
    let Some(field) = section.get("estimator") else {
        return Err(section.missing("estimator", NO_ESTIMATOR));
    };
    let DeValue::Array(entries) = field.value.get_ref() else {
        let found = with_article(field.value.get_ref().type_str());
        return Err(field.error(
            &section.doc,
            format!("expected an array of tables ([[process.estimator]]), found {found}"),
        ));
    };
    if entries.is_empty() {
        return Err(field.error(&section.doc, NO_ESTIMATOR));
    }
    let mut decoded: Vec<DecodedEstimator<'a>> = Vec::new();
    for (index, entry) in entries.iter().enumerate() {
        let path = format!("{}[{index}]", field.key);
        let DeValue::Table(table) = entry.get_ref() else {
            return Err(section.doc.error(
                Some(section.doc.line_of(entry.span().start)),
                path,
                section.doc.snippet(entry.span()),
                format!(
                    "expected a table ([[process.estimator]]), found {}",
                    with_article(entry.get_ref().type_str())
                ),
            ));
        };
        let unnamed = Section::nested(section.doc, table, entry.span(), path.clone());
        let (name_field, name) = unnamed.required_string("name", "for every estimator")?;
        if !is_valid_name(name) {
            return Err(
                name_field.error(&section.doc, format!("estimator name must be {NAME_RULE}"))
            );
        }
        let table = Section::nested(section.doc, table, entry.span(), format!("{path} ({name})"));
        let estimator = decode_one(&table, name, process_rate_hz)?;
        let name_field = table.get("name").unwrap_or(name_field);
        decoded.push(DecodedEstimator {
            settings: estimator,
            name: name_field,
        });
    }
    Ok(decoded)
}

fn decode_one(table: &Section<'_>, name: &str, process_rate_hz: f64) -> Result<EstimatorSettings> {
    let (kind_field, kind) = table.required_string("kind", "for every estimator")?;
    let rate_hz = match table.number("rate_hz")? {
        None => process_rate_hz,
        Some((field, rate)) if !crate::limits::is_rate(rate) => {
            return Err(field.error(&table.doc, crate::limits::rate_rule()))
        }
        Some((field, rate)) if rate > process_rate_hz => {
            return Err(field.error(
                &table.doc,
                format!(
                    "an estimator cannot run faster than its fusion process ({process_rate_hz} Hz)"
                ),
            ))
        }
        Some((_, rate)) => rate,
    };
    let method = match kind {
        "complementary" => {
            table.deny_unknown(&allowed(&COMPLEMENTARY_KEYS), "a complementary estimator")?;
            EstimatorMethod::Complementary(complementary_settings(table)?)
        }
        "gravity_kf" => {
            table.deny_unknown(&allowed(&NOISE_KEYS), "a gravity_kf estimator")?;
            EstimatorMethod::GravityKf(noise_settings(table)?)
        }
        "mekf" => {
            table.deny_unknown(&allowed(&NOISE_KEYS), "a mekf estimator")?;
            EstimatorMethod::Mekf(noise_settings(table)?)
        }
        "lns" => {
            table.deny_unknown(&allowed(&LNS_KEYS), "an lns estimator")?;
            let model = match table.string("model")? {
                None => None,
                Some((field, name)) => Some(LnsModel::from_name(name).ok_or_else(|| {
                    field.error(
                        &table.doc,
                        format!(
                            "unknown lns model `{name}` (expected one of {})",
                            LnsModel::NAMES.join(", ")
                        ),
                    )
                })?),
            };
            EstimatorMethod::Lns(LnsSettings {
                model,
                noise: noise_settings(table)?,
            })
        }
        "error_state" => {
            table.deny_unknown(&allowed(&ERROR_STATE_KEYS), "an error_state estimator")?;
            let declination = match table.number("magnetic_declination_rad")? {
                Some((field, d)) if !(d.is_finite() && d.abs() <= std::f64::consts::PI) => {
                    return Err(field.error(&table.doc, "declination must be within ±π rad"))
                }
                found => found.map(|(_, d)| d),
            };
            EstimatorMethod::ErrorState(ErrorStateSettings {
                magnetic_declination_rad: declination,
                noise: noise_settings(table)?,
            })
        }
        _ => {
            return Err(kind_field.error(
                &table.doc,
                format!(
                    "unknown estimator kind `{kind}` (expected one of {})",
                    ESTIMATOR_KINDS.join(", ")
                ),
            ))
        }
    };
    Ok(EstimatorSettings {
        name: name.to_string(),
        rate_hz,
        method,
    })
}

/// The common keys plus a kind's own.
fn allowed<'k>(own: &[&'k str]) -> Vec<&'k str> {
    COMMON_KEYS.iter().chain(own).copied().collect()
}

/// An optional positive number, `rule` being the message when it is not.
pub(crate) fn optional_positive(
    section: &Section<'_>,
    name: &str,
    rule: &str,
) -> Result<Option<f64>> {
    match section.number(name)? {
        Some((field, x)) if !is_positive(x) => Err(field.error(&section.doc, rule)),
        found => Ok(found.map(|(_, x)| x)),
    }
}

fn noise_settings(table: &Section<'_>) -> Result<NoiseSettings> {
    let rule = "noise figure must be a positive number";
    Ok(NoiseSettings {
        gyro_noise: optional_positive(table, "gyro_noise", rule)?,
        accel_noise: optional_positive(table, "accel_noise", rule)?,
    })
}

fn complementary_settings(table: &Section<'_>) -> Result<ComplementarySettings> {
    let tau_s = optional_positive(
        table,
        "tau_s",
        "time constant must be a positive number of seconds",
    )?;
    let noise_rule = "noise figure must be a positive number";
    let accel_vrw = optional_positive(table, "accel_vrw", noise_rule)?;
    let gyro_arw = optional_positive(table, "gyro_arw", noise_rule)?;
    if tau_s.is_none() {
        let absent = match (accel_vrw, gyro_arw) {
            (Some(_), Some(_)) => None,
            (None, None) => Some("tau_s"),
            (None, Some(_)) => Some("accel_vrw"),
            (Some(_), None) => Some("gyro_arw"),
        };
        if let Some(absent) = absent {
            return Err(table.missing(absent, COMPLEMENTARY_RULE));
        }
    }
    let accel_gate_deg = match table.number("accel_gate_deg")? {
        Some((field, deg)) if !(is_positive(deg) && deg <= 180.0) => {
            return Err(field.error(
                &table.doc,
                "acceleration gate must be a number of degrees above 0 and at most 180",
            ))
        }
        found => found.map(|(_, deg)| deg),
    };
    let learn_gyro_bias = table.boolean("learn_gyro_bias")?.map(|(_, b)| b);
    Ok(ComplementarySettings {
        tau_s,
        accel_vrw,
        gyro_arw,
        accel_gate_deg,
        learn_gyro_bias,
    })
}
