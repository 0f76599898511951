//! What a sample looks like on Zenoh: the key it travels on and the encoding that says how its
//! bytes are to be read.
//!
//! Key: `shmfusion/{prefix}/{channel}/{owner}`. Encoding: `application/octet-stream;{type}`
//! for bincode or `application/json;{type}` for the MCAP log's JSON, where `{type}` is the
//! payload's iceoryx2 type name with its layout version (`shmfusion/v3/FusedState`). A sample
//! of another layout version, of another type than its key's channel, or in an encoding other
//! than these two, is refused: read with this build's layout its bytes would mean something
//! else.

use shm_types::LAYOUT_VERSION;
use shmfusion_config::WireEncoding;
use shmfusion_runtime::any_publisher::Form;

/// The first segment of every key.
pub const KEY_ROOT: &str = "shmfusion";

const BINCODE_ID: &str = "application/octet-stream";
const JSON_ID: &str = "application/json";

/// The Zenoh key of `{channel}/{owner}` (or of a pattern of them) in pipeline `prefix`.
pub fn key(prefix: &str, path: &str) -> String {
    format!("{KEY_ROOT}/{prefix}/{path}")
}

/// The pipeline prefix and `{channel}/{owner}` of a key, if it is one of shmfusion's.
pub fn split_key(key: &str) -> Option<(&str, &str)> {
    let rest = key.strip_prefix(KEY_ROOT)?.strip_prefix('/')?;
    rest.split_once('/')
}

/// The encoding string of a sample of `type_name` sent as `encoding`.
pub fn encoding(encoding: WireEncoding, type_name: &str) -> String {
    let id = match encoding {
        WireEncoding::Bincode => BINCODE_ID,
        WireEncoding::Json => JSON_ID,
    };
    format!("{id};{type_name}")
}

pub fn form(encoding: WireEncoding) -> Form {
    match encoding {
        WireEncoding::Bincode => Form::Bincode,
        WireEncoding::Json => Form::Json,
    }
}

/// Why a sample from the network was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Refusal {
    /// Neither of the two encodings, or no payload type named.
    Encoding,
    /// A shmfusion payload of another layout version.
    Layout,
    /// The type named is not the one of the key's channel.
    Type,
    /// The bytes are not one payload of the type.
    Decode,
    /// A key of no channel this bridge imports.
    Key,
}

impl Refusal {
    pub const ALL: [Refusal; 5] = [
        Refusal::Encoding,
        Refusal::Layout,
        Refusal::Type,
        Refusal::Decode,
        Refusal::Key,
    ];

    pub fn name(&self) -> &'static str {
        match self {
            Refusal::Encoding => "encoding",
            Refusal::Layout => "layout",
            Refusal::Type => "type",
            Refusal::Decode => "decode",
            Refusal::Key => "key",
        }
    }
}

/// Reads an encoding string as the form of a payload of `type_name`; the error says why not.
pub fn check_encoding(encoding: &str, type_name: &str) -> Result<Form, (Refusal, String)> {
    let (id, schema) = encoding.split_once(';').unwrap_or((encoding, ""));
    let form = match id {
        BINCODE_ID => Form::Bincode,
        JSON_ID => Form::Json,
        _ => {
            return Err((
                Refusal::Encoding,
                format!(
                "encoding `{encoding}` (expected {BINCODE_ID} or {JSON_ID} with a shmfusion type)"
            ),
            ))
        }
    };
    if schema == type_name {
        return Ok(form);
    }
    // `shmfusion/v{N}/{Type}`: another version is another layout.
    let version = schema
        .strip_prefix("shmfusion/v")
        .and_then(|rest| rest.split_once('/'))
        .and_then(|(v, _)| v.parse::<u32>().ok());
    match version {
        Some(v) if v != LAYOUT_VERSION => Err((
            Refusal::Layout,
            format!(
                "payload layout v{v} (`{schema}`), but this build has layout v{LAYOUT_VERSION}: \
                 run the same shmfusion on both sides"
            ),
        )),
        Some(_) => Err((
            Refusal::Type,
            format!("type `{schema}` on a key of `{type_name}`"),
        )),
        None => Err((
            Refusal::Encoding,
            format!("encoding `{encoding}` names no shmfusion payload type"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TYPE: &str = "shmfusion/v3/FusedState";

    #[test]
    fn keys_and_encodings_round_trip() {
        assert_eq!(key("robot", "fused/lns"), "shmfusion/robot/fused/lns");
        assert_eq!(
            split_key("shmfusion/robot/fused/lns"),
            Some(("robot", "fused/lns"))
        );
        assert_eq!(split_key("other/robot/fused/lns"), None);
        let e = encoding(WireEncoding::Bincode, TYPE);
        assert_eq!(e, "application/octet-stream;shmfusion/v3/FusedState");
        assert_eq!(check_encoding(&e, TYPE), Ok(Form::Bincode));
        let e = encoding(WireEncoding::Json, TYPE);
        assert_eq!(check_encoding(&e, TYPE), Ok(Form::Json));
    }

    #[test]
    fn other_layouts_types_and_encodings_are_refused() {
        let refusal = |e: &str| check_encoding(e, TYPE).unwrap_err().0;
        assert_eq!(
            refusal("application/octet-stream;shmfusion/v999/FusedState"),
            Refusal::Layout
        );
        assert_eq!(
            refusal("application/octet-stream;shmfusion/v3/ImuSample"),
            Refusal::Type
        );
        assert_eq!(
            refusal("text/plain;shmfusion/v3/FusedState"),
            Refusal::Encoding
        );
        assert_eq!(refusal("application/octet-stream"), Refusal::Encoding);
        assert_eq!(refusal("zenoh/bytes"), Refusal::Encoding);
    }
}
