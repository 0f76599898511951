//! The Foxglove layout in the repository (`foxglove/shmfusion-layout.json`) shows what the
//! default pipeline publishes: every topic it names is one the logger and the live view have,
//! and every field path is a field of that topic's record.

use std::collections::BTreeSet;

use shmfusion_config::channels::published_channels;
use shmfusion_config::Config;
use shmfusion_record::{log_channel, outputs};

fn layout() -> serde_json::Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../foxglove/shmfusion-layout.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `/fused/lns.roll_rad` → (`/fused/lns`, [`roll_rad`]).
fn split(path: &str) -> (String, Vec<String>) {
    let mut parts = path.split('.');
    let topic = parts.next().unwrap().to_string();
    (topic, parts.map(str::to_string).collect())
}

#[test]
fn the_layout_names_only_topics_and_fields_the_pipeline_has() {
    let config = Config::load(None).unwrap();
    let mut channels = published_channels(&config);
    channels.push(log_channel());
    let outputs: Vec<_> = channels.iter().flat_map(outputs).collect();
    let topics: BTreeSet<&str> = outputs.iter().map(|o| o.topic.as_str()).collect();
    let layout = layout();
    let panels = layout["configById"].as_object().unwrap();
    let mut paths = Vec::new();
    for (id, panel) in panels {
        for p in panel["paths"].as_array().into_iter().flatten() {
            paths.push(p["value"].as_str().unwrap().to_string());
        }
        for key in ["followTopic", "topicToRender", "topicPath"] {
            if let Some(p) = panel[key].as_str() {
                paths.push(p.to_string());
            }
        }
        for topic in panel["topics"]
            .as_object()
            .into_iter()
            .flatten()
            .map(|(t, _)| t)
        {
            paths.push(topic.clone());
        }
        assert!(
            layout["layout"].to_string().contains(&format!("\"{id}\"")),
            "panel {id} is not placed in the layout"
        );
    }
    assert!(paths.len() >= 15, "{paths:?}");
    for path in paths {
        let (topic, fields) = split(&path);
        assert!(
            topics.contains(topic.as_str()),
            "{topic} is not published: {topics:?}"
        );
        let output = outputs.iter().find(|o| o.topic == topic).unwrap();
        if fields.is_empty() {
            continue;
        }
        assert_eq!(output.schema.encoding, "jsonschema", "{path}");
        let schema: serde_json::Value = serde_json::from_slice(&output.schema.data).unwrap();
        let mut at = &schema;
        for field in &fields {
            at = &at["properties"][field];
            assert!(
                !at.is_null(),
                "{path}: no field {field} in {}",
                output.schema.name
            );
        }
    }
    // Each estimator of the default configuration is plotted, and its frame followed in 3D.
    let text = layout.to_string();
    for e in ["complementary", "gravity_kf", "lns", "error_state"] {
        for angle in ["roll", "pitch", "yaw"] {
            assert!(
                text.contains(&format!("/fused/{e}.{angle}_rad")),
                "{e} {angle}"
            );
        }
        assert!(text.contains(&format!("base_link_{e}")), "{e} frame");
    }
}
