//! Seeded, bounded mutation testing of every reader of user input: the ST
//! front end (lexer, parser, checker, diagnostics, evaluator under a step
//! budget), the TOML config with its validation and work limits, the CSV
//! reader, and the controller JSON with its validation (and, where it
//! validates, code generation and verification of the generated block).
//!
//! Each case runs on its own thread under a time budget: a panic, an abort
//! (the whole test binary dies) or a case that does not end within the
//! budget fails the test and names the reader, the seed and the case. The
//! mutations start from the repository's own valid inputs and splice in the
//! values that broke readers before (huge numbers, NaN, zero, negative,
//! huge counts, deep nesting, a byte-order mark, a megabyte field).
//!
//! Deterministic: every input comes from `ChaCha8Rng` seeded per reader.

use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

use muplc::config::Config;
use muplc::dataset::Dataset;
use muplc::pipeline::ControllerFile;
use muplc::st::ast::PouKind;
use muplc::st::{Limits, Program};

/// A case that takes longer than this hangs (the slowest accepted case, a
/// controller verified over 2000 calls, takes about 0.1 s; the machine may
/// be shared).
const BUDGET: Duration = Duration::from_secs(20);

fn repository() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &str) -> String {
    let path = repository().join(path);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Runs `work` on its own thread; fails naming `what` if it panics or does
/// not end within [`BUDGET`].
fn bounded(what: &str, work: impl FnOnce() + Send + 'static) {
    let (done, wait) = mpsc::channel();
    let started = Instant::now();
    std::thread::Builder::new()
        .name(what.chars().take(60).collect())
        .spawn(move || {
            work();
            let _ = done.send(());
        })
        .expect("spawning a case");
    match wait.recv_timeout(BUDGET) {
        Ok(()) => {}
        Err(mpsc::RecvTimeoutError::Timeout) => {
            panic!("{what}: did not end within {BUDGET:?}")
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            panic!(
                "{what}: panicked after {:?} (see the message above)",
                started.elapsed()
            )
        }
    }
}

/// Values that broke readers before, and their neighbours.
const HOSTILE_NUMBERS: [&str; 22] = [
    "0",
    "-1",
    "1e9",
    "1e-30",
    "1e300",
    "-1e300",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "1000000000",
    "10000000",
    "18446744073709551615",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967296",
    "65536",
    "32767",
    "0.5",
    "1e200",
    "2.5e-7",
    "1000",
];

/// Splices `piece` over a random stretch (0 to 7 characters) of `text`.
fn splice(rng: &mut ChaCha8Rng, text: &str, piece: &str) -> String {
    let boundaries: Vec<usize> = text
        .char_indices()
        .map(|(i, _)| i)
        .chain([text.len()])
        .collect();
    let first = rng.random_range(0..boundaries.len());
    let last = (first + rng.random_range(0..8usize)).min(boundaries.len() - 1);
    let (a, b) = (boundaries[first], boundaries[last]);
    format!("{}{piece}{}", &text[..a], &text[b..])
}

/// Replaces the `k`-th number-looking word of `text` (k random) by `value`.
fn replace_number(rng: &mut ChaCha8Rng, text: &str, value: &str) -> String {
    let spans: Vec<(usize, usize)> = {
        let bytes = text.as_bytes();
        let mut out = Vec::new();
        let mut i = 0;
        while i < bytes.len() {
            if bytes[i].is_ascii_digit() {
                let start = i;
                while i < bytes.len()
                    && (bytes[i].is_ascii_alphanumeric() || b".+-_".contains(&bytes[i]))
                {
                    i += 1;
                }
                out.push((start, i));
            } else {
                i += 1;
            }
        }
        out
    };
    if spans.is_empty() {
        return text.to_string();
    }
    let (a, b) = spans[rng.random_range(0..spans.len())];
    format!("{}{value}{}", &text[..a], &text[b..])
}

/// One random edit of a text input.
fn mutate(rng: &mut ChaCha8Rng, text: &str, pieces: &[&str]) -> String {
    match rng.random_range(0..7u32) {
        0 | 1 => {
            let value = HOSTILE_NUMBERS[rng.random_range(0..HOSTILE_NUMBERS.len())];
            replace_number(rng, text, value)
        }
        2 => {
            let piece = pieces[rng.random_range(0..pieces.len())];
            splice(rng, text, piece)
        }
        3 => {
            // Delete or duplicate a line.
            let mut lines: Vec<&str> = text.lines().collect();
            if !lines.is_empty() {
                let k = rng.random_range(0..lines.len());
                if rng.random_bool(0.5) {
                    lines.remove(k);
                } else {
                    lines.insert(k, lines[k]);
                }
            }
            lines.join("\n")
        }
        4 => {
            // Cut the text short.
            let cut = rng.random_range(0..=text.len());
            let cut = (0..=cut)
                .rev()
                .find(|&i| text.is_char_boundary(i))
                .unwrap_or(0);
            text[..cut].to_string()
        }
        5 => splice(rng, text, ""),
        _ => format!("\u{feff}{text}"),
    }
}

/// A few edits on top of each other.
fn mutated(rng: &mut ChaCha8Rng, seed: &str, pieces: &[&str]) -> String {
    let mut text = seed.to_string();
    for _ in 0..rng.random_range(1..4u32) {
        text = mutate(rng, &text, pieces);
    }
    text
}

/// Everything a user can do with an ST text, results ignored; the run of
/// every POU is bounded by the interpreter's step budget.
fn exercise_st(source: &str) {
    let diagnostics = muplc::st::check(source);
    let _ = muplc::st::diagnostics::render_list(&diagnostics, source, "fuzz.st", 50);
    let Ok(program) = Program::compile(source) else {
        return;
    };
    let limits = Limits {
        max_steps: 20_000,
        max_call_depth: 16,
    };
    for pou in program.pous() {
        if pou.kind == PouKind::Function {
            continue;
        }
        let Ok(mut instance) = program.instantiate(&pou.name) else {
            continue;
        };
        for _ in 0..3 {
            if let Err(e) = instance.call(&limits) {
                let _ = e.render(source, "fuzz.st");
            }
        }
    }
}

#[test]
fn the_st_front_end_survives_mutated_programs() {
    let seeds = [
        read("tests/st/kitchen_sink.st"),
        read("tests/st/state_space.st"),
        read("plc-out/spool_valve/mu_controller.st"),
    ];
    let deep = format!(
        "{}x := 1;{}",
        "IF TRUE THEN ".repeat(20_000),
        "END_IF;".repeat(20_000)
    );
    let long_line = "a".repeat(1 << 20);
    let pieces = [
        " MOD 0 ",
        " / 0 ",
        " 32767 + 1 ",
        " -2147483648 / -1 ",
        "(*",
        "*)",
        "//",
        "{",
        "END_IF;",
        "FOR i := 0 TO 32767 DO ",
        "WHILE TRUE DO ",
        "\u{feff}",
        "\r\n",
        deep.as_str(),
        long_line.as_str(),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    for case in 0..240 {
        let seed = &seeds[case % seeds.len()];
        let source = mutated(&mut rng, seed, &pieces);
        bounded(&format!("ST case {case}"), move || exercise_st(&source));
    }
    // The degenerate units: nothing, comments only, a byte-order mark only.
    for source in ["", "(* nothing *)\n", "\u{feff}", "// x\n{pragma}\n"] {
        let d = muplc::st::check(source);
        assert!(
            d.iter().any(|d| d.code == "ST0207"),
            "{source:?} declares nothing: {d:?}"
        );
    }
}

#[test]
fn the_config_reader_survives_mutated_configs_and_bounds_the_work() {
    let seeds = [
        read("examples/spool_valve.toml"),
        read("examples/measured_data.toml"),
    ];
    let pieces = [
        "\n[plant]\nmoving_mass = 1e-30\n",
        "\n[simulation]\nsubstep = 1e-12\n",
        "\n[experiment]\nduration = 1e9\n",
        "\n[identification.bj]\nnb = 50\n",
        "\n[synthesis]\nfrequency_points = 10000000\n",
        "= [",
        "\"",
        "[[",
        "\n[output]\nplc_dir = \".\"\n",
        "\u{0}",
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    let mut accepted = 0;
    for case in 0..300 {
        let text = mutated(&mut rng, &seeds[case % seeds.len()], &pieces);
        let (done, result) = mpsc::channel();
        bounded(&format!("config case {case}"), move || {
            let outcome = Config::from_toml_str(&text, "fuzz.toml");
            // An accepted config is within the work limits by construction:
            // check it again, as a run would.
            if let Ok(config) = &outcome {
                assert_eq!(muplc::config::limits::check(config), Ok(()), "{text}");
            }
            let _ = done.send(outcome.is_ok());
        });
        accepted += usize::from(result.recv().unwrap_or(false));
    }
    // The mutations are not so wild that nothing gets through.
    assert!(
        accepted > 30,
        "only {accepted} of 300 mutated configs parsed"
    );
}

#[test]
fn the_csv_reader_survives_mutated_files() {
    let seed: String = read("examples/data/spool_valve_measured.csv")
        .lines()
        .take(300)
        .map(|l| format!("{l}\n"))
        .collect();
    let field = "9".repeat(1 << 20);
    let pieces = [
        ",",
        "\n",
        "\r\n",
        "\"",
        "NaN",
        "1e200",
        ",,,,",
        "t,u,y\n",
        "\u{feff}",
        field.as_str(),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for case in 0..300 {
        let text = mutated(&mut rng, &seed, &pieces);
        bounded(&format!("CSV case {case}"), move || {
            if let Err(e) = Dataset::read_csv(text.as_bytes(), "fuzz.csv") {
                // Messages quote at most an excerpt of a field.
                let message = e.to_string();
                assert!(
                    message.len() < 1000,
                    "{} bytes: {}",
                    message.len(),
                    &message[..200]
                );
            }
        });
    }
}

#[test]
fn the_controller_file_reader_survives_mutated_files() {
    let seed = read("plc-out/spool_valve/mu_controller.json");
    let pieces = [
        "[[], 4294967296, 4294967296]",
        "[[1.0], 1, 1]",
        "-0.0",
        "null",
        "{}",
        "\"Dense\"",
        "1e39",
        "[",
        "]",
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(18);
    let mut verified = 0;
    for case in 0..200 {
        let text = mutated(&mut rng, &seed, &pieces);
        let (done, result) = mpsc::channel();
        let check_code = verified < 12;
        bounded(&format!("controller JSON case {case}"), move || {
            let Ok(file) = serde_json::from_str::<ControllerFile>(&text) else {
                let _ = done.send(false);
                return;
            };
            if file.validate("fuzz.json").is_err() {
                let _ = done.send(false);
                return;
            }
            // A file that validates generates code and verifies it against
            // itself (a dozen cases: each is 2000 interpreted calls).
            if check_code {
                let meta = muplc::codegen::GenerationMeta {
                    generator_version: "fuzz".to_string(),
                    config_hash: file.config_hash.clone(),
                    source_description: "fuzz".to_string(),
                    design_warning: String::new(),
                };
                if let Ok(code) = muplc::codegen::generate(
                    &file.controller,
                    &file.plant_interface,
                    &file.config.codegen,
                    &meta,
                ) {
                    let scenario = muplc::verify::VerifyScenario {
                        samples: 2000,
                        seed: 1,
                    };
                    let _ = muplc::verify::verify(
                        &code.st_source,
                        &file.controller,
                        &file.plant_interface,
                        &file.config.codegen,
                        &scenario,
                    );
                }
            }
            let _ = done.send(true);
        });
        verified += usize::from(result.recv().unwrap_or(false));
    }
    assert!(
        verified > 5,
        "only {verified} of 200 mutated files validated"
    );
}
