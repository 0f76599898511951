//! Every number is validated at load (issue 13): rates within the documented range, periods
//! and durations that cannot overflow, and no more publishers than a health report holds.

use shmfusion_config::limits::{MAX_PUBLISHERS, MAX_RATE_HZ, MIN_RATE_HZ};
use shmfusion_config::Config;

const ORIGIN: &str = "limits.toml";

fn sensors(n: usize, kind: &str) -> String {
    (0..n)
        .map(|i| {
            format!(
                "[[process]]\nname = \"s{i}\"\nkind = \"{kind}\"\nrate_hz = 10.0\nsource = \"sim\"\n\n"
            )
        })
        .collect()
}

const HEALTH: &str = "[[process]]\nname = \"health\"\nkind = \"health\"\nrate_hz = 1.0\n\n";
const HEAD: &str = "prefix = \"p\"\nlog_dir = \"l\"\n\n";

#[test]
fn a_health_report_holds_every_publisher_or_the_configuration_is_refused() {
    // 16 magnetometers fill a report exactly.
    let text = format!("{HEAD}{HEALTH}{}", sensors(MAX_PUBLISHERS, "magnetometer"));
    Config::parse(&text, ORIGIN).unwrap_or_else(|e| panic!("{e}"));
    // Issue 13: a 17th was accepted, and health silently watched only the first 16.
    let text = format!(
        "{HEAD}{HEALTH}{}",
        sensors(MAX_PUBLISHERS + 1, "magnetometer")
    );
    let err = Config::parse(&text, ORIGIN).unwrap_err();
    let last = format!("name = \"s{MAX_PUBLISHERS}\"");
    let line = text[..text.find(&last).unwrap()].matches('\n').count() + 1;
    assert_eq!(err.line, Some(line), "{err}");
    assert!(err.message.contains("would watch 17 publishers"), "{err}");
    assert!(err.message.contains("at most 16"), "{err}");
    // A simulated IMU publishes its truth too: 8 of them are 16 publishers, 9 too many.
    let text = format!("{HEAD}{HEALTH}{}", sensors(8, "imu"));
    Config::parse(&text, ORIGIN).unwrap_or_else(|e| panic!("{e}"));
    let text = format!("{HEAD}{HEALTH}{}", sensors(9, "imu"));
    assert!(Config::parse(&text, ORIGIN).is_err());
    // Without a health monitor nobody reports on them, so nothing limits them.
    let text = format!("{HEAD}{}", sensors(MAX_PUBLISHERS + 4, "magnetometer"));
    Config::parse(&text, ORIGIN).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn every_rate_key_is_in_range() {
    let fusion = |process: &str, estimator: &str| {
        format!(
            "{HEAD}[[process]]\nname = \"f\"\nkind = \"fusion\"\nrate_hz = {process}\n\
             [[process.estimator]]\nname = \"c\"\nkind = \"complementary\"\nrate_hz = {estimator}\ntau_s = 1\n"
        )
    };
    Config::parse(
        &fusion(&MAX_RATE_HZ.to_string(), &MIN_RATE_HZ.to_string()),
        ORIGIN,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    for (process, estimator, key) in [
        ("1e300", "1", "process[0] (f).rate_hz"),
        ("1e-11", "1e-11", "process[0] (f).rate_hz"),
        ("100", "1e-300", "process[0] (f).estimator[0] (c).rate_hz"),
    ] {
        let err = Config::parse(&fusion(process, estimator), ORIGIN).unwrap_err();
        assert_eq!(err.key, key, "{err}");
        assert!(err.message.contains("from 0.001 to 100000"), "{err}");
    }
    let replay = format!(
        "{HEAD}[[process]]\nname = \"imu\"\nkind = \"imu\"\nrate_hz = 100.0\nsource = \"replay\"\n\
         [process.replay]\npath = \"{}\"\nformat = \"xio\"\ntiming = \"fast\"\nfast_rate_hz = 1e300\n",
        concat!(env!("CARGO_MANIFEST_DIR"), "/default.toml")
    );
    let err = Config::parse(&replay, ORIGIN).unwrap_err();
    assert_eq!(err.key, "process[0] (imu).replay.fast_rate_hz", "{err}");
}

#[test]
fn counts_and_periods_that_would_overflow_are_refused() {
    let health = format!(
        "{HEAD}[[process]]\nname = \"h\"\nkind = \"health\"\nrate_hz = 1\nstale_after_periods = 1e300\n"
    );
    let err = Config::parse(&health, ORIGIN).unwrap_err();
    assert_eq!(err.key, "process[0] (h).stale_after_periods", "{err}");
    let logger = format!(
        "{HEAD}[[process]]\nname = \"l\"\nkind = \"logger\"\nchunk_size_bytes = 1000000000000\n"
    );
    let err = Config::parse(&logger, ORIGIN).unwrap_err();
    assert_eq!(err.key, "process[0] (l).chunk_size_bytes", "{err}");
}
