//! The rules a single value must satisfy beyond its TOML type: what a name looks like, which
//! numbers are positive, a logger's chunk size, a bridge's endpoints and channel patterns.
//!
//! Plain predicates, so they read like the specification. The decoders apply them to each value
//! as it is read, and the cross-field checks (`validate`) to values met again, so they sit below
//! both; the numeric ranges of rates and durations are in [`crate::limits`].

use shm_types::Channel;

use crate::model::MIN_CHUNK_SIZE_BYTES;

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

/// The link protocols this build of the bridge has (Zenoh's other links are not compiled in).
pub const ENDPOINT_PROTOCOLS: [&str; 2] = ["tcp", "tls"];

/// Checks a `{channel}/{owner}` pattern's syntax: each segment a name, `*` or `**`, and a
/// first segment that is a name a channel's.
pub(crate) fn check_pattern(pattern: &str) -> std::result::Result<(), String> {
    for (i, segment) in pattern.split('/').enumerate() {
        if segment == "*" || segment == "**" {
            continue;
        }
        if !is_valid_name(segment) {
            return Err(format!(
                "`{pattern}`: segment `{segment}` must be a name (A-Z, a-z, 0-9, '_', '-'), `*` or `**`"
            ));
        }
        if i == 0 && Channel::from_name(segment).is_none() {
            return Err(format!(
                "`{pattern}`: `{segment}` is no channel (expected one of {})",
                channel_names()
            ));
        }
    }
    Ok(())
}

/// Splits an import pattern into its remote prefix and its `{channel}/{owner}` pattern.
pub(crate) fn split_import(pattern: &str) -> std::result::Result<(&str, &str), String> {
    let Some((prefix, rest)) = pattern.split_once('/') else {
        return Err(format!(
            "import `{pattern}` must be {{remote prefix}}/{{channel}}/{{owner}}, e.g. robot/fused/**"
        ));
    };
    if !is_valid_name(prefix) {
        return Err(format!(
            "import `{pattern}`: the remote prefix `{prefix}` must be a name (A-Z, a-z, 0-9, '_', '-')"
        ));
    }
    check_pattern(rest)?;
    Ok((prefix, rest))
}

/// Checks that `endpoint` is `protocol/address` with a protocol this build has.
pub fn check_endpoint(endpoint: &str) -> std::result::Result<(), String> {
    match endpoint.split_once('/') {
        Some((protocol, address))
            if ENDPOINT_PROTOCOLS.contains(&protocol) && !address.is_empty() =>
        {
            Ok(())
        }
        _ => Err(format!(
            "endpoint `{endpoint}` must be {}/HOST:PORT (the links this build has)",
            ENDPOINT_PROTOCOLS.join("/HOST:PORT or ")
        )),
    }
}

fn channel_names() -> String {
    let names: Vec<&str> = Channel::ALL.iter().map(|c| c.name()).collect();
    names.join(", ")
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

    #[test]
    fn bad_patterns_and_endpoints_are_named() {
        assert!(check_pattern("fused/**").is_ok());
        assert!(check_pattern("**").is_ok());
        assert!(check_pattern("nonsense/*")
            .unwrap_err()
            .contains("no channel"));
        assert!(check_pattern("fused/a.b").is_err());
        assert!(split_import("fused").is_err());
        assert_eq!(
            split_import("robot/fused/**").unwrap(),
            ("robot", "fused/**")
        );
        assert!(split_import("ro bot/fused/**").is_err());
        assert!(check_endpoint("tcp/127.0.0.1:7447").is_ok());
        assert!(check_endpoint("udp/127.0.0.1:7447").is_err());
        assert!(check_endpoint("127.0.0.1:7447").is_err());
    }
}
