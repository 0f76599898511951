//! Mutation fuzzing of every reader of outside bytes (issue 13): x-io CSV, device lines, NMEA,
//! shmfusion's MCAP logs, the simulator's CSV, the configuration (TOML), plan-rates JSON, the
//! calibration tables, and the Allan fit on extreme scales.
//!
//! Each reader starts from real examples (x-io's recording, an MCAP log written here the way
//! the logger writes it, `config/default.toml` and `config/examples/*`, NMEA sentences from
//! receivers, the dissertation's tables) and reads mutations of them: bit flips, interesting
//! bytes and numbers, deleted, repeated and truncated pieces, huge little-endian lengths. Every
//! case is asserted to
//! * return, never panic (`catch_unwind`);
//! * end in time: a watchdog aborts the test, naming the case, if one takes over
//!   [`CASE_TIMEOUT`];
//! * allocate boundedly: a counting global allocator measures the peak of live bytes each case
//!   adds on its thread, which must stay under [`CASE_MEMORY`]; a single request above
//!   [`REFUSED_ALLOCATION`] is refused on the spot (the process then aborts, after naming the
//!   request), so "memory allocation of 1 TB" can never be attempted.
//!
//! The mutations are seeded (`SHMFUSION_FUZZ_SEED`, default fixed) and each reader runs for a
//! fixed time (`SHMFUSION_FUZZ_SECS`, default 4 s), so a run is reproducible by case number and
//! the suite stays within a minute. `fuzz/` has `cargo fuzz` targets for long runs.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::BTreeMap;
use std::io::Write;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use shmfusion_formats::device::DeviceFormat;
use shmfusion_formats::nmea::NmeaFormat;
use shmfusion_formats::text_file::{LineFormat, TextFile};
use shmfusion_formats::xio::XioFormat;
use shmfusion_formats::{DeviceScale, Format, NmeaSettings};
use shmfusion_tests::fixtures::small_mcap_log;

// ---------------------------------------------------------------------------------------------
// Counting allocator.

/// No single allocation of a reader may ask for more than this; such a request is refused.
const REFUSED_ALLOCATION: usize = 512 * 1024 * 1024;

/// What one case may add to its thread's live bytes at its peak: the largest MCAP chunk
/// (64 MiB) and a little.
const CASE_MEMORY: isize = 80 * 1024 * 1024;

/// Longest one case may take (debug build, loaded machine) before it counts as a hang.
const CASE_TIMEOUT: Duration = Duration::from_secs(20);

struct Counting;

thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn add_live(bytes: isize) {
    // `try_with`: the thread's slots may be gone while it exits.
    let _ = LIVE.try_with(|live| {
        let now = live.get() + bytes;
        live.set(now);
        let _ = PEAK.try_with(|peak| peak.set(peak.get().max(now)));
    });
}

// SAFETY: forwards to the system allocator; the bookkeeping allocates nothing.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.size() > REFUSED_ALLOCATION {
            refuse(layout.size());
            return std::ptr::null_mut();
        }
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            add_live(layout.size() as isize);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        add_live(-(layout.size() as isize));
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > REFUSED_ALLOCATION {
            refuse(new_size);
            return std::ptr::null_mut();
        }
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            add_live(new_size as isize - layout.size() as isize);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Says which case asked, without allocating (we are inside the allocator).
fn refuse(size: usize) {
    let mut message = *b"fuzz_inputs: refused an allocation of 00000000000000000000 bytes in case 00000000000000000000\n";
    write_decimal(&mut message[38..58], size as u64);
    write_decimal(&mut message[73..93], CURRENT_CASE.load(Ordering::Relaxed));
    // SAFETY: write(2) of a stack buffer to stderr.
    unsafe { libc::write(2, message.as_ptr().cast(), message.len()) };
}

fn write_decimal(out: &mut [u8], mut n: u64) {
    for b in out.iter_mut().rev() {
        *b = b'0' + (n % 10) as u8;
        n /= 10;
    }
}

/// The case being run (by any reader), for the refusal message.
static CURRENT_CASE: AtomicU64 = AtomicU64::new(0);

// ---------------------------------------------------------------------------------------------
// Watchdog: one per process, watching every running reader.

struct Running {
    started: Instant,
    what: String,
}

static RUNNING: Mutex<BTreeMap<u64, Running>> = Mutex::new(BTreeMap::new());
static WATCHDOG: AtomicBool = AtomicBool::new(false);

fn start_watchdog() {
    if WATCHDOG.swap(true, Ordering::SeqCst) {
        return;
    }
    std::thread::spawn(|| loop {
        std::thread::sleep(Duration::from_millis(200));
        let running = RUNNING.lock().unwrap_or_else(|e| e.into_inner());
        for r in running.values() {
            if r.started.elapsed() > CASE_TIMEOUT {
                eprintln!(
                    "fuzz_inputs: {} has run for over {CASE_TIMEOUT:?}: a reader hangs",
                    r.what
                );
                std::process::abort();
            }
        }
    });
}

// ---------------------------------------------------------------------------------------------
// Mutations.

/// xorshift64*: tiny and deterministic.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const FRAGMENTS: &[&[u8]] = &[
    b"\n",
    b"\r\n",
    b",",
    b",,,,",
    b"-",
    b"nan",
    b"inf",
    b"-1",
    b"0",
    b"1e308",
    b"1e-320",
    b"99999999999999999999",
    b"18446744073709551615",
    b"100000",
    b"8000000",
    b"\x00",
    b"\xff\xfe",
    b"\xc3",
    b"\xe2\x82\xac",
    b"$GPGGA,",
    b"*00",
    b"[[process]]\n",
    b"rate_hz = ",
    b"\"",
    b"{",
    b"[",
    b"}",
    b"]",
    b"\"best\":",
];

fn mutate(rng: &mut Rng, seed: &[u8]) -> Vec<u8> {
    let mut data = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = data.len();
        let at = rng.below(len + 1);
        match rng.below(9) {
            0 if len > 0 => data[at.min(len - 1)] ^= 1 << rng.below(8),
            1 if len > 0 => data[at.min(len - 1)] = rng.next() as u8,
            2 => {
                let fragment = FRAGMENTS[rng.below(FRAGMENTS.len())];
                data.splice(at..at, fragment.iter().copied());
            }
            3 => {
                let end = (at + rng.below(64)).min(len);
                data.drain(at..end);
            }
            4 => {
                let end = (at + rng.below(256)).min(len);
                let piece = data[at..end].to_vec();
                for _ in 0..1 + rng.below(8) {
                    data.splice(at..at, piece.iter().copied());
                }
            }
            5 => data.truncate(at),
            6 if len >= 8 => {
                // A huge length where one might be (MCAP lengths are little-endian u64).
                let at = at.min(len - 8);
                let value: u64 = match rng.below(4) {
                    0 => u64::MAX - rng.below(16) as u64,
                    1 => 1 << (32 + rng.below(31)),
                    2 => u32::MAX as u64 + rng.below(16) as u64,
                    _ => rng.next(),
                };
                data[at..at + 8].copy_from_slice(&value.to_le_bytes());
            }
            7 if len >= 4 => {
                let at = at.min(len - 4);
                data[at..at + 4].copy_from_slice(&(rng.next() as u32).to_le_bytes());
            }
            _ => {
                // A number-shaped run of digits, for text formats.
                let digits: Vec<u8> = (0..1 + rng.below(24))
                    .map(|_| b"0123456789.e-"[rng.below(13)])
                    .collect();
                data.splice(at..at, digits);
            }
        }
    }
    data
}

/// Runs `read` over mutations of `seeds` for the time budget; fails on a panic or a case that
/// allocates beyond [`CASE_MEMORY`]. Returns how many cases ran.
fn fuzz(name: &str, seeds: &[Vec<u8>], mut read: impl FnMut(&[u8])) -> u64 {
    assert!(!seeds.is_empty(), "{name}: no seed inputs");
    start_watchdog();
    let seed = std::env::var("SHMFUSION_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5eed_1313_u64);
    let secs: f64 = std::env::var("SHMFUSION_FUZZ_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(4.0);
    let budget = Duration::from_secs_f64(secs);
    // One stream per reader, so each reader's cases do not depend on the others'.
    let name_hash = name.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    });
    let mut rng = Rng((seed ^ name_hash) | 1);
    let id = name_hash;
    let start = Instant::now();
    let mut cases = 0u64;
    // The seeds themselves first, then mutations until the budget is spent.
    while cases < seeds.len() as u64 || start.elapsed() < budget {
        let input = match seeds.get(cases as usize) {
            Some(seed) => seed.clone(),
            None => {
                let pick = rng.below(seeds.len());
                mutate(&mut rng, &seeds[pick])
            }
        };
        let what = format!("{name} case {cases} (seed {seed:#x})");
        CURRENT_CASE.store(cases, Ordering::Relaxed);
        RUNNING.lock().unwrap_or_else(|e| e.into_inner()).insert(
            id,
            Running {
                started: Instant::now(),
                what: what.clone(),
            },
        );
        let before = LIVE.with(Cell::get);
        PEAK.with(|p| p.set(before));
        let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| read(&input)));
        let peak = PEAK.with(Cell::get) - before;
        RUNNING
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .remove(&id);
        if outcome.is_err() || peak > CASE_MEMORY {
            let kept = std::env::temp_dir().join(format!("fuzz-{name}-{cases}.bin"));
            let _ = std::fs::write(&kept, &input);
            assert!(
                outcome.is_ok(),
                "{what} panicked; input kept in {}",
                kept.display()
            );
            panic!(
                "{what} allocated {peak} bytes at its peak (at most {CASE_MEMORY}); input kept in {}",
                kept.display()
            );
        }
        cases += 1;
    }
    eprintln!(
        "{name}: {cases} cases in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    cases
}

// ---------------------------------------------------------------------------------------------
// Seeds.

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap()
}

/// The first `lines` lines of x-io's recording (all of it is read once, unmutated).
fn xio_seed(lines: usize) -> Vec<u8> {
    let path = shmfusion_tests::sources::xio_file();
    let text = std::fs::read_to_string(path).unwrap();
    let mut out: String = text.lines().take(lines).collect::<Vec<_>>().join("\n");
    out.push('\n');
    out.into_bytes()
}

/// Drains a text reader over `bytes`.
fn drain_text<F: LineFormat>(bytes: &[u8], format: F) -> usize {
    TextFile::new(Path::new("fuzz"), bytes, format).count()
}

/// A temporary file holding each case, for the readers that take a path.
struct CaseFile {
    _dir: tempfile::TempDir,
    path: PathBuf,
}

impl CaseFile {
    fn new(name: &str) -> Self {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(name);
        CaseFile { _dir: dir, path }
    }

    fn write(&self, bytes: &[u8]) -> &Path {
        let mut file = std::fs::File::create(&self.path).unwrap();
        file.write_all(bytes).unwrap();
        &self.path
    }
}

/// NMEA sentences from receivers, with RMC/VTG/GGA epochs and midnight.
const NMEA: &str = "$GPGGA,092750.000,5321.6802,N,00630.3372,W,1,8,1.03,61.7,M,55.2,M,,*76\n\
$GPRMC,092750.000,A,5321.6802,N,00630.3372,W,0.02,31.66,280511,,,A*43\n\
$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\n\
$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A\n\
$GPVTG,054.7,T,034.4,M,005.5,N,010.2,K*48\n\
$GPGSV,3,1,11,03,03,111,00,04,15,270,00,06,01,010,00,13,06,292,00*74\n";

/// Gives a mutated sentence a valid checksum again, so that mutations reach the fields.
fn fix_checksums(bytes: &[u8]) -> Vec<u8> {
    let text = String::from_utf8_lossy(bytes);
    let mut out = String::new();
    for line in text.lines() {
        match line.strip_prefix('$').and_then(|l| l.rsplit_once('*')) {
            Some((body, _)) => {
                let sum = body.bytes().fold(0u8, |x, b| x ^ b);
                out.push_str(&format!("${body}*{sum:02X}\n"));
            }
            None => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    out.into_bytes()
}

// ---------------------------------------------------------------------------------------------
// The readers.

#[test]
fn xio_csv() {
    // The whole recording reads, unmutated, completely.
    let whole = std::fs::read(shmfusion_tests::sources::xio_file()).unwrap();
    assert_eq!(drain_text(&whole, XioFormat::default()), 2 * 13_514);
    let seeds = vec![xio_seed(400), xio_seed(3)];
    let file = CaseFile::new("x.csv");
    let mut sniffed = 0;
    fuzz("xio", &seeds, |bytes| {
        drain_text(bytes, XioFormat::default());
        // And through the file API, as replay opens it (sniffing first).
        if bytes.len() % 8 == 0 {
            let path = file.write(bytes);
            if shmfusion_formats::sniff(path).is_ok() {
                sniffed += 1;
            }
            if let Ok(records) = shmfusion_formats::open(path, &Format::Xio) {
                records.count();
            }
        }
    });
    assert!(sniffed > 0);
}

#[test]
fn device_lines() {
    let mut seed = String::from("Ax,Ay,Az,Gx,Gy,Gz,Mx,My,Mz,time\n");
    for i in 0..200 {
        seed.push_str(&format!(
            "{},{},16384,{},-262,5,109,218,-436,{}\n",
            i % 7,
            -(i % 5),
            131 * (i % 3),
            1000 + 10 * i
        ));
    }
    let seeds = vec![seed.into_bytes()];
    fuzz("device", &seeds, |bytes| {
        drain_text(
            bytes,
            DeviceFormat {
                scale: DeviceScale::default(),
            },
        );
    });
}

#[test]
fn nmea_sentences() {
    let seeds = vec![NMEA.repeat(20).into_bytes(), NMEA.as_bytes().to_vec()];
    fuzz("nmea", &seeds, |bytes| {
        drain_text(bytes, NmeaFormat::new(NmeaSettings::default()));
        // Mutations behind a valid checksum, as a device could send them.
        let fixed = fix_checksums(bytes);
        drain_text(&fixed, NmeaFormat::new(NmeaSettings::default()));
        for line in String::from_utf8_lossy(&fixed).lines() {
            let _ = shmfusion_formats::nmea::parse_sentence(line);
        }
    });
}

#[test]
fn mcap_logs() {
    let seeds = vec![
        small_mcap_log(Some(mcap::Compression::Zstd)),
        small_mcap_log(Some(mcap::Compression::Lz4)),
        small_mcap_log(None),
    ];
    // Unmutated, every sensor sample reads back.
    let file = CaseFile::new("log.mcap");
    for seed in &seeds {
        let path = file.write(seed);
        let records = shmfusion_formats::open(path, &Format::Mcap).unwrap();
        let read: Vec<_> = records.collect::<Result<_, _>>().unwrap();
        assert_eq!(read.len(), 60 + 15 + 3);
    }
    fuzz("mcap", &seeds, |bytes| {
        let path = file.write(bytes);
        if let Ok(records) = shmfusion_formats::open_time_ordered(path, &Format::Mcap) {
            records.count();
        }
    });
}

#[test]
fn sim_csv() {
    use shmfusion_sim::csv::{SimCsvReader, SimCsvWriter};
    use shmfusion_sim::{Preset, RigSensor, Scenario, Simulation};
    let rig: Vec<RigSensor> = [
        (Preset::Mpu6050, 100.0),
        (Preset::Hmc5883l, 50.0),
        (Preset::Bme280, 10.0),
        (Preset::Ma40b8, 10.0),
        (Preset::GnssL1, 5.0),
    ]
    .into_iter()
    .map(|(p, rate_hz)| RigSensor {
        name: p.channel().name().to_string(),
        rate_hz,
        settings: p.settings(),
    })
    .collect();
    let mut writer = SimCsvWriter::new(Vec::new()).unwrap();
    for record in Simulation::new(Scenario::Manoeuvre.trajectory(3), rig, 3, true, 1.0) {
        writer.write(&record).unwrap();
    }
    let seeds = vec![writer.finish().unwrap()];
    fuzz("sim_csv", &seeds, |bytes| {
        if let Ok(reader) = SimCsvReader::new(bytes, "fuzz.csv") {
            reader.count();
        }
    });
}

#[test]
fn configuration() {
    let examples = repo().join("config/examples");
    let mut seeds = vec![std::fs::read(repo().join("config/default.toml")).unwrap()];
    let mut names: Vec<PathBuf> = std::fs::read_dir(&examples)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    for path in &names {
        seeds.push(std::fs::read(path).unwrap());
    }
    assert!(seeds.len() >= 3, "{names:?}");
    // Parsed as if they were in config/examples, so relative files (the polling plan) resolve.
    let origin = examples.join("fuzz.toml").display().to_string();
    fuzz("config", &seeds, |bytes| {
        let text = String::from_utf8_lossy(bytes);
        let _ = shmfusion_config::Config::parse(&text, &origin);
    });
    // Deep nesting is an error, not a stack overflow.
    let deep = format!("a = {}", "[".repeat(100_000));
    assert!(shmfusion_config::Config::parse(&deep, "deep.toml").is_err());
}

#[test]
fn plan_json() {
    let seeds = vec![std::fs::read(repo().join("config/examples/polling-plan.json")).unwrap()];
    fuzz("plan_json", &seeds, |bytes| {
        let text = String::from_utf8_lossy(bytes);
        let _ = shmfusion_analysis::rates::PollingProgram::from_plan_json(&text);
    });
    let deep = format!("{}1{}", "[".repeat(100_000), "]".repeat(100_000));
    assert!(shmfusion_analysis::rates::PollingProgram::from_plan_json(&deep).is_err());
}

#[test]
fn calibration_tables_and_allan_fit() {
    use shmfusion_analysis::allan::{fit, AllanPoint, FitTerms};
    use shmfusion_analysis::calibration::{accel, gyro, mag};
    let data = repo().join("tools/analysis/data");
    let seeds: Vec<Vec<u8>> = [
        "accel_table_6_3.csv",
        "gyro_table_T1.csv",
        "mag_table_6_9.csv",
    ]
    .iter()
    .map(|name| std::fs::read(data.join(name)).unwrap())
    .collect();
    fuzz("calibration", &seeds, |bytes| {
        if let Ok(u) = accel::read_positions("fuzz.csv", bytes) {
            let _ = accel::fit(&u, 9.81);
        }
        if let Ok(d) = gyro::read("fuzz.csv", bytes) {
            let _ = gyro::fit(&d, 9.81, "fuzz.csv");
        }
        if let Ok(d) = mag::read("fuzz.csv", bytes) {
            let _ = mag::fit(&d, 18964.0, -46962.0, "fuzz.csv");
        }
    });
    // The noise fit on random data at any finite scale returns, with finite or no numbers.
    let mut rng = Rng(0x0a11a4);
    for case in 0..300 {
        let sigma = 10f64.powi(rng.below(600) as i32 - 300);
        let tau0 = 10f64.powi(rng.below(600) as i32 - 300);
        let points: Vec<AllanPoint> = (0..20)
            .map(|j| AllanPoint {
                m: j + 1,
                tau_s: tau0 * (j + 1) as f64,
                adev: sigma * (1.0 + (rng.next() % 1000) as f64 / 100.0),
                terms: 100,
                independent: 100.0 / (j + 1) as f64,
            })
            .collect();
        let outcome = std::panic::catch_unwind(|| {
            fit(
                &points,
                FitTerms {
                    ramp: case % 2 == 0,
                    quantization: case % 3 == 0,
                },
            )
        });
        assert!(
            outcome.is_ok(),
            "Allan fit panicked at σ {sigma:e}, τ0 {tau0:e}"
        );
    }
}
