//! The byte forms a payload takes off shared memory: bincode for shmfusion peers (the bridge's
//! default), and the JSON of the MCAP log (written by [`crate::any_subscriber`]) for everyone
//! else. Both come from the payloads' serde derives, so they follow the layout as it is.

use serde::de::DeserializeOwned;
use serde::Serialize;

/// bincode 2's standard configuration: little-endian, variable-length integers. Both ends of a
/// bridge must use the same one; the layout version in the wire encoding covers the fields.
pub const BINCODE: bincode::config::Configuration = bincode::config::standard();

/// Appends `payload`'s bincode encoding to `out`.
pub fn encode_bincode<T: Serialize>(
    payload: &T,
    out: &mut Vec<u8>,
) -> Result<(), bincode::error::EncodeError> {
    bincode::serde::encode_into_std_write(payload, out, BINCODE).map(|_| ())
}

/// Decodes a whole buffer as one `T`: trailing bytes are as wrong as missing ones.
pub fn decode_bincode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    let (value, used) =
        bincode::serde::decode_from_slice::<T, _>(bytes, BINCODE).map_err(|e| e.to_string())?;
    if used != bytes.len() {
        return Err(format!(
            "{} bytes left over after the payload",
            bytes.len() - used
        ));
    }
    Ok(value)
}

/// Decodes the JSON of one `T`.
pub fn decode_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    serde_json::from_slice(bytes).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use shm_types::{FixedName, FusedState, HealthReport};

    #[test]
    fn payloads_survive_both_encodings() {
        let mut state = FusedState {
            estimator: FixedName::new("complementary"),
            roll_rad: 0.25,
            covariance_diagonal: [-1.0; 15],
            ..Default::default()
        };
        state.header.seq = 41;
        state.header.sample_ns = 123;
        state.header.publish_ns = 456;
        state.header.source_id = 7;
        let mut bytes = Vec::new();
        encode_bincode(&state, &mut bytes).unwrap();
        assert_eq!(decode_bincode::<FusedState>(&bytes).unwrap(), state);
        assert!(decode_bincode::<FusedState>(&bytes[..bytes.len() - 1]).is_err());
        bytes.push(0);
        assert!(decode_bincode::<FusedState>(&bytes).is_err());
        let json = serde_json::to_vec(&state).unwrap();
        assert_eq!(decode_json::<FusedState>(&json).unwrap(), state);
        let report = HealthReport::default();
        let mut bytes = Vec::new();
        encode_bincode(&report, &mut bytes).unwrap();
        assert_eq!(decode_bincode::<HealthReport>(&bytes).unwrap(), report);
        assert!(decode_bincode::<HealthReport>(b"garbage").is_err());
    }
}
