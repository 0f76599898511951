use iceoryx2::prelude::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A short name stored inline (shared memory cannot hold a `String`): up to 32 bytes of UTF-8,
/// zero-padded. It serialises as a plain JSON string.
#[repr(C)]
#[derive(Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[type_name("shmfusion/v3/FixedName")]
pub struct FixedName {
    pub bytes: [u8; 32],
}

impl FixedName {
    /// Stores `name`, cut at 32 bytes on a character boundary.
    pub fn new(name: &str) -> Self {
        let mut end = name.len().min(32);
        while !name.is_char_boundary(end) {
            end -= 1;
        }
        let mut bytes = [0u8; 32];
        bytes[..end].copy_from_slice(&name.as_bytes()[..end]);
        Self { bytes }
    }

    /// The stored name; bytes that are not UTF-8 (a corrupt sample) end it.
    pub fn as_str(&self) -> &str {
        let len = self.bytes.iter().position(|b| *b == 0).unwrap_or(32);
        match core::str::from_utf8(&self.bytes[..len]) {
            Ok(s) => s,
            Err(e) => core::str::from_utf8(&self.bytes[..e.valid_up_to()]).unwrap_or(""),
        }
    }
}

impl core::fmt::Debug for FixedName {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

impl Serialize for FixedName {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for FixedName {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        Ok(Self::new(&s))
    }
}

impl JsonSchema for FixedName {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "FixedName".into()
    }
    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        String::json_schema(generator)
    }
}
