//! Deterministic random streams: one independent ChaCha20 stream per sensor.
//!
//! Every sensor draws from its own stream, so adding a sensor, changing one sensor's rate or
//! switching one model off never changes what another sensor reads for the same seed.

use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;

/// The random stream of `sensor` (a stable name such as `"imu.gyro"`) for run `seed`.
///
/// The seed keys the generator; the sensor name, hashed, selects one of ChaCha's 2⁶⁴ streams.
/// Both are platform-independent, so the same seed gives the same bytes everywhere.
pub fn stream(seed: u64, sensor: &str) -> ChaCha20Rng {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    rng.set_stream(fnv1a(sensor));
    rng
}

/// 64-bit FNV-1a: tiny, stable across Rust versions (unlike `DefaultHasher`).
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |hash, byte| {
        (hash ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_are_reproducible_and_independent() {
        let a: Vec<u64> = stream(7, "imu.gyro").random_iter().take(4).collect();
        let b: Vec<u64> = stream(7, "imu.gyro").random_iter().take(4).collect();
        let c: Vec<u64> = stream(7, "imu.accel").random_iter().take(4).collect();
        let d: Vec<u64> = stream(8, "imu.gyro").random_iter().take(4).collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }
}
