//! A measured number that may not be one.

use schemars::{json_schema, JsonSchema, Schema, SchemaGenerator};
use serde::{Serialize, Serializer};

/// A float that is written as a JSON number when it is finite and as `null` when it is NaN or
/// infinite (JSON has neither). Its schema says so, so a validator accepts both and a reader
/// knows what `null` means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading(pub f64);

impl Serialize for Reading {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.0.is_finite() {
            s.serialize_f64(self.0)
        } else {
            s.serialize_none()
        }
    }
}

impl JsonSchema for Reading {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Reading".into()
    }
    fn inline_schema() -> bool {
        true
    }
    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        json_schema!({
            "type": ["number", "null"],
            "$comment": "null: the value was not a number (NaN) or infinite"
        })
    }
}

/// Three readings from three floats.
pub fn readings3(v: [f64; 3]) -> [Reading; 3] {
    v.map(Reading)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_values_are_null_and_finite_ones_exact() {
        let json = serde_json::to_string(&[
            Reading(f64::NAN),
            Reading(f64::INFINITY),
            Reading(0.1),
            Reading(-0.0),
        ])
        .unwrap();
        assert_eq!(json, "[null,null,0.1,-0.0]");
    }
}
