//! The live view's settings (`kind = "foxglove"`).

/// The address the live view listens on when its `address` is absent: this machine only.
pub const DEFAULT_FOXGLOVE_ADDRESS: &str = "127.0.0.1:8765";

/// Settings of the live view (`kind = "foxglove"`).
#[derive(Debug, Clone, PartialEq)]
pub struct FoxgloveSettings {
    /// Where its WebSocket server listens. `127.0.0.1` takes connections from this machine
    /// only; `0.0.0.0` from any (every channel is readable by whoever connects).
    pub address: std::net::SocketAddr,
}

impl Default for FoxgloveSettings {
    fn default() -> Self {
        FoxgloveSettings {
            address: DEFAULT_FOXGLOVE_ADDRESS
                .parse()
                .expect("the default address is an address"),
        }
    }
}
