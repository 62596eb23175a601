//! The committed `plc-out/<name>/` of every config in `examples/` is exactly
//! what `muplc run` makes of it: each config is run by the built binary in a
//! temporary working directory and its PLC files are compared byte for byte
//! with the committed ones (the same files, the same bytes). Together with
//! the unit test `codegen::plc_out::tests::committed_plc_out_is_up_to_date`,
//! which owns `plc-out/test_controller/`, this test also rejects any other
//! entry of `plc-out/`.
//!
//! After a deliberate change, `MUPLC_UPDATE_PLC_OUT=1 cargo test --release
//! --test cli_plc_out` rewrites the examples' directories (and removes stale
//! files in them); review the diff before committing.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use muplc::config::Config;

fn repository() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The example configs, sorted by file name.
fn example_configs() -> Vec<PathBuf> {
    let dir = repository().join("examples");
    let mut configs: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("reading {}: {e}", dir.display()))
        .map(|entry| entry.expect("directory entry").path())
        .filter(|path| path.extension().is_some_and(|e| e == "toml"))
        .collect();
    configs.sort();
    configs
}

/// Every file directly in `dir` (none if it does not exist): name → bytes.
/// A subdirectory is a failure: `muplc run` writes none.
fn files_in(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut files = BTreeMap::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return files;
    };
    for entry in entries {
        let path = entry.expect("directory entry").path();
        assert!(
            path.is_file(),
            "{} is not a file; plc-out/<name>/ holds only the generated files",
            path.display()
        );
        let name = path
            .file_name()
            .expect("file name")
            .to_string_lossy()
            .into_owned();
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        files.insert(name, bytes);
    }
    files
}

/// The first line where `a` and `b` differ, for the failure message.
fn first_difference(a: &[u8], b: &[u8]) -> String {
    let a = String::from_utf8_lossy(a);
    let b = String::from_utf8_lossy(b);
    let (mut a_lines, mut b_lines) = (a.lines(), b.lines());
    let mut number = 0;
    loop {
        number += 1;
        match (a_lines.next(), b_lines.next()) {
            (Some(x), Some(y)) if x == y => {}
            (None, None) => return "only line endings differ".to_string(),
            (x, y) => {
                return format!(
                    "line {number}: committed {:?}, generated {:?}",
                    x.unwrap_or("<end of file>"),
                    y.unwrap_or("<end of file>")
                );
            }
        }
    }
}

/// What differs between the committed and the generated directory.
fn differences(
    committed: &BTreeMap<String, Vec<u8>>,
    generated: &BTreeMap<String, Vec<u8>>,
) -> Vec<String> {
    let mut problems = Vec::new();
    for (name, bytes) in generated {
        match committed.get(name) {
            None => problems.push(format!("{name}: missing from the committed directory")),
            Some(old) if old != bytes => {
                problems.push(format!("{name}: differs, {}", first_difference(old, bytes)))
            }
            Some(_) => {}
        }
    }
    for name in committed.keys() {
        if !generated.contains_key(name) {
            problems.push(format!(
                "{name}: committed, but `muplc run` does not write it"
            ));
        }
    }
    problems
}

/// Runs `muplc --quiet run CONFIG` in a fresh working directory and returns
/// the files of its plc-out/<name>/.
fn generate(config_path: &Path, plc_dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let work = tempfile::tempdir().expect("temporary directory");
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_muplc"))
        .current_dir(work.path())
        .arg("--quiet")
        .arg("run")
        .arg(config_path)
        .output()
        .expect("starting muplc");
    assert!(
        output.status.success(),
        "muplc run {} failed ({}): {}",
        config_path.display(),
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    let files = files_in(&work.path().join(plc_dir));
    assert!(
        !files.is_empty(),
        "muplc run {} wrote nothing to {}",
        config_path.display(),
        plc_dir.display()
    );
    files
}

#[test]
fn committed_plc_out_matches_every_example() {
    let update = std::env::var_os("MUPLC_UPDATE_PLC_OUT").is_some_and(|v| v == "1");
    let configs = example_configs();
    assert!(
        configs.len() >= 2,
        "expected examples/spool_valve.toml and examples/measured_data.toml, found {configs:?}"
    );
    let jobs: Vec<(PathBuf, String, PathBuf)> = configs
        .iter()
        .map(|path| {
            let config = Config::load(path).unwrap_or_else(|e| panic!("{e}"));
            let plc_dir = config.resolve_dir(&config.output.plc_dir);
            let expected = Path::new("plc-out").join(&config.name);
            assert_eq!(
                plc_dir,
                expected,
                "{}: output.plc_dir must be the default plc-out/{{name}} so that its files \
                 are committed under plc-out/",
                path.display()
            );
            (path.clone(), config.name, plc_dir)
        })
        .collect();
    // The runs are independent processes: run them side by side.
    let generated: Vec<BTreeMap<String, Vec<u8>>> = std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .iter()
            .map(|(path, _, plc_dir)| scope.spawn(move || generate(path, plc_dir)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });

    let mut problems = Vec::new();
    for ((path, _, plc_dir), generated) in jobs.iter().zip(&generated) {
        let committed_dir = repository().join(plc_dir);
        let committed = files_in(&committed_dir);
        let found = differences(&committed, generated);
        if found.is_empty() {
            continue;
        }
        if update {
            std::fs::create_dir_all(&committed_dir).expect("creating the directory");
            for name in committed.keys().filter(|n| !generated.contains_key(*n)) {
                std::fs::remove_file(committed_dir.join(name)).expect("removing a stale file");
            }
            for (name, bytes) in generated {
                std::fs::write(committed_dir.join(name), bytes).expect("writing");
            }
            eprintln!("rewrote {}", committed_dir.display());
        } else {
            problems.push(format!(
                "{} (from {}):\n    {}",
                plc_dir.display(),
                path.display(),
                found.join("\n    ")
            ));
        }
    }

    // Every entry of plc-out/ has an owner: an example, or the codegen
    // module's fixed test controller.
    let owned: Vec<String> = jobs
        .iter()
        .map(|(_, name, _)| name.clone())
        .chain([muplc::codegen::plc_out::test_controller_job().directory])
        .collect();
    let root = repository().join("plc-out");
    for entry in std::fs::read_dir(&root).expect("reading plc-out/") {
        let path = entry.expect("directory entry").path();
        let name = path
            .file_name()
            .expect("file name")
            .to_string_lossy()
            .into_owned();
        if !(path.is_dir() && owned.contains(&name)) {
            problems.push(format!(
                "plc-out/{name}: no config in examples/ (nor the codegen test controller) \
                 generates it; remove it"
            ));
        }
    }

    assert!(
        problems.is_empty(),
        "plc-out/ is not what muplc generates from examples/:\n  {}\n\
         If the change is deliberate, rerun with MUPLC_UPDATE_PLC_OUT=1 and review the diff.",
        problems.join("\n  ")
    );
}

#[test]
fn differences_name_missing_changed_and_stale_files() {
    let committed = BTreeMap::from([
        ("a.st".to_string(), b"x\ny\n".to_vec()),
        ("old.st".to_string(), b"z".to_vec()),
    ]);
    let generated = BTreeMap::from([
        ("a.st".to_string(), b"x\nw\n".to_vec()),
        ("b.xml".to_string(), b"q".to_vec()),
    ]);
    let found = differences(&committed, &generated);
    assert_eq!(found.len(), 3, "{found:?}");
    assert!(found[0].starts_with("a.st: differs, line 2"), "{found:?}");
    assert!(found[1].starts_with("b.xml: missing"), "{found:?}");
    assert!(found[2].starts_with("old.st: committed"), "{found:?}");
    assert!(differences(&generated, &generated).is_empty());
}

/// The measured-data example's block works at the data's operating point:
/// its U0 is the mean of the estimation record's input (the offset that
/// identification removes, `offset = "mean"`, computed here from the CSV
/// itself) to REAL rounding, its header states y0 = the output's mean, and
/// the committed block, interpreted, gives u_valve = u0 after a reset at
/// r = y = y0.
#[test]
fn measured_data_block_sits_at_the_records_operating_point() {
    let root = repository();
    let config_path = root.join("examples/measured_data.toml");
    let text = std::fs::read_to_string(&config_path).expect("config");
    let config: Config = toml::from_str(&text).expect("parses");
    let data_file = config_path.parent().expect("examples/").join(
        config
            .data
            .as_ref()
            .and_then(|d| d.estimation())
            .expect("measured data"),
    );
    let data = muplc::dataset::Dataset::read_csv_file(&data_file).expect("CSV");
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (u0, y0) = (mean(&data.u), mean(&data.y));
    assert!(u0 != 0.0 && y0 != 0.0, "the record has an operating point");

    let st_path = root.join("plc-out/measured_data/mu_controller.st");
    let st = std::fs::read_to_string(&st_path).expect("committed .st");
    let declared = |name: &str| -> f64 {
        let pattern = format!("    {name} : REAL := ");
        let start = st
            .find(&pattern)
            .unwrap_or_else(|| panic!("{name} in {st}"))
            + pattern.len();
        let end = start + st[start..].find(';').expect("end");
        st[start..end].parse().expect("a real literal")
    };
    assert_eq!((declared("U0") as f32).to_bits(), (u0 as f32).to_bits());
    let header_y0 = st
        .lines()
        .find_map(|l| l.split("y0 = ").nth(1))
        .and_then(|rest| rest.split([',', ' ']).next())
        .expect("y0 in the header")
        .trim()
        .parse::<f64>()
        .expect("a number");
    assert!(
        (header_y0 - y0).abs() <= 1e-12 * y0.abs().max(1.0),
        "{header_y0} vs {y0}"
    );

    let program = muplc::st::Program::compile(&st).expect("compiles");
    let mut block = program.instantiate("FB_MuController").expect("instance");
    let real = |v: f64| muplc::st::Value::Real(v as f32);
    for (name, value) in [
        ("r", real(y0)),
        ("y", real(y0)),
        ("u_sat", real(u0)),
        ("reset", muplc::st::Value::Bool(true)),
        ("enable", muplc::st::Value::Bool(true)),
    ] {
        block.set_input(name, value).expect("input");
    }
    block.call(&muplc::st::Limits::default()).expect("runs");
    assert_eq!(block.get("u").expect("u"), muplc::st::Value::Real(0.0));
    assert_eq!(block.get("u_valve").expect("u_valve"), real(u0));
}
