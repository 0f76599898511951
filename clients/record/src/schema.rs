//! JSON Schemas of the records, as Foxglove and JSON Schema validators read them.

use foxglove::Schema;
use schemars::generate::SchemaSettings;
use schemars::JsonSchema;

/// The draft-07 JSON Schema of `T`, named by `T`'s schema name (`shmfusion.ImuSample`), with
/// every definition inlined: Foxglove does not follow `$ref`s.
pub fn json_schema<T: JsonSchema>() -> Schema {
    let generator = SchemaSettings::draft07()
        .with(|s| s.inline_subschemas = true)
        .into_generator();
    let schema = generator.into_root_schema_for::<T>();
    let data = serde_json::to_vec(&schema).expect("a schema is plain JSON");
    Schema::new(T::schema_name().into_owned(), "jsonschema", data)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fused::FusedRecord;
    use crate::health::HealthRecord;

    fn schema_of<T: JsonSchema>() -> serde_json::Value {
        serde_json::from_slice(&json_schema::<T>().data).unwrap()
    }

    #[test]
    fn schemas_have_no_references_and_say_what_may_be_null_or_absent() {
        let fused = schema_of::<FusedRecord>();
        let text = fused.to_string();
        assert!(!text.contains("$ref"), "{text}");
        assert!(!text.contains("reserved") && !text.contains("[`"), "{text}");
        let required: Vec<_> = fused["required"].as_array().unwrap().iter().collect();
        assert!(!required
            .iter()
            .any(|r| *r == "velocity_m_s" || *r == "position_m"));
        assert_eq!(
            fused["properties"]["roll_rad"]["type"],
            serde_json::json!(["number", "null"])
        );
        assert_eq!(json_schema::<FusedRecord>().name, "shmfusion.FusedState");
        let health = schema_of::<HealthRecord>().to_string();
        assert!(
            health.contains("\"STALE\"") && health.contains("\"transition\""),
            "{health}"
        );
    }
}
