//! `Config::parse` must return, never panic, whatever it is given: the supervisor parses files
//! people edit by hand. Inputs come from a fixed-seed xorshift generator so a failure reproduces.
//!
//! Beyond "no panic", every outcome is checked for the crate's promises: an error displays as one
//! line and points inside the text; an accepted configuration survives `to_toml` unchanged.

use shmfusion_config::{Config, DEFAULT_TOML};

/// xorshift64: tiny, deterministic, good enough to shake a parser.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    fn pick<'a>(&mut self, items: &[&'a str]) -> &'a str {
        items[self.below(items.len())]
    }
}

/// Fragments that make mutations land on interesting parser and validator paths.
const FRAGMENTS: &[&str] = &[
    "[[process]]\n",
    "[process]\n",
    "[[process.estimator]]\n",
    "kind = \"complementary\"\n",
    "name = \"imu\"\n",
    "kind = \"fusion\"\n",
    "kind = \"controller\"\n",
    "estimator = \"imu\"\n",
    "tau_s = 0\n",
    "rate_hz = ",
    "nan",
    "-inf",
    "0",
    "-1",
    "1e999",
    "9223372036854775807",
    "99999999999999999999",
    "0x7fffffffffffffff",
    "1979-05-27T07:32:00Z",
    "\"\"\"multi\nline\"\"\"",
    "'''",
    "{ a = 1 }",
    "[1, [2]]",
    "a.b.c = 1\n",
    "\"",
    "=",
    "\n",
    "#",
    "µ",
    "\u{0}",
    "\r\n",
];

const ALPHABET: &[u8] = b"[]{}=\".,'#\n\r\t _-+0123456789abcdefinstprocesnamkdu\\";

/// Runs one input through `parse` and checks the outcome; true when it was accepted.
fn exercise(text: &str) -> bool {
    let outcome = std::panic::catch_unwind(|| Config::parse(text, "fuzz.toml"));
    let result = match outcome {
        Ok(result) => result,
        Err(_) => panic!("Config::parse panicked on {text:?}"),
    };
    match result {
        Ok(config) => {
            let written = config.to_toml();
            let again = Config::parse(&written, "fuzz.toml")
                .unwrap_or_else(|err| panic!("to_toml output rejected: {err}\n{written}"));
            assert_eq!(again, config, "round trip changed {text:?}");
            true
        }
        Err(err) => {
            let shown = err.to_string();
            assert_eq!(shown.lines().count(), 1, "{shown:?} from {text:?}");
            if let Some(line) = err.line {
                assert!(
                    line >= 1 && line <= text.lines().count() + 1,
                    "{shown} from {text:?}"
                );
            }
            false
        }
    }
}

#[test]
fn random_bytes_never_panic() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for _ in 0..300 {
        let len = rng.below(200);
        let bytes: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        let _ = exercise(&String::from_utf8_lossy(&bytes));
    }
}

#[test]
fn random_toml_like_text_never_panics() {
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    for _ in 0..300 {
        let len = rng.below(300);
        let bytes: Vec<u8> = (0..len)
            .map(|_| ALPHABET[rng.below(ALPHABET.len())])
            .collect();
        let _ = exercise(&String::from_utf8_lossy(&bytes));
    }
}

#[test]
fn mutated_default_never_panics() {
    let mut rng = Rng(0xd1b5_4a32_d192_ed03);
    let mut accepted = 0;
    for _ in 0..1000 {
        let mut text = DEFAULT_TOML.to_string();
        for _ in 0..1 + rng.below(3) {
            text = mutate(&mut rng, &text);
        }
        accepted += usize::from(exercise(&text));
    }
    // Many mutations hit comments or whitespace and stay valid; those exercise the round trip.
    assert!(accepted > 50, "only {accepted} mutations were accepted");
    assert!(
        accepted < 950,
        "{accepted} mutations were accepted: are they mutating?"
    );
}

/// One random edit: delete, insert, duplicate or swap lines, or overwrite a character.
fn mutate(rng: &mut Rng, text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let at = rng.below(chars.len() + 1);
    let head: String = chars[..at].iter().collect();
    let tail: String = chars[at..].iter().collect();
    match rng.below(6) {
        0 => {
            let cut = rng.below(40).min(tail.chars().count());
            format!("{head}{}", tail.chars().skip(cut).collect::<String>())
        }
        1 => format!("{head}{}{tail}", rng.pick(FRAGMENTS)),
        2 => {
            let replacement = ALPHABET[rng.below(ALPHABET.len())] as char;
            format!(
                "{head}{replacement}{}",
                tail.chars().skip(1).collect::<String>()
            )
        }
        3 => {
            let mut lines: Vec<&str> = text.lines().collect();
            let i = rng.below(lines.len());
            if i < lines.len() {
                lines.insert(i, lines[i]);
            }
            lines.join("\n")
        }
        4 => {
            let mut lines: Vec<&str> = text.lines().collect();
            let (i, j) = (rng.below(lines.len()), rng.below(lines.len()));
            if i < lines.len() && j < lines.len() {
                lines.swap(i, j);
            }
            lines.join("\n")
        }
        _ => head,
    }
}
