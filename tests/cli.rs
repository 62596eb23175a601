//! The `muplc` binary end to end: the default run and the measured-data
//! example, the per-stage subcommands chained through their files, `check`
//! on broken ST, bad input (exit code 2, a message that names the problem,
//! an existing plc-out directory left byte for byte as it was), `--json`
//! and `--help`.
//!
//! Every test works in its own temporary directory; nothing is written into
//! the repository. The figures in report.json are checked for presence and
//! for the relations that must hold between them (bounds, orders, closed
//! forms of the code cost), never against numbers this code computed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use assert_cmd::Command;
use predicates::prelude::*;
use serde_json::Value;
use tempfile::TempDir;

fn muplc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_muplc"))
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name)
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn stdout_json(output: &std::process::Output) -> Value {
    let text = String::from_utf8_lossy(&output.stdout);
    serde_json::from_str(text.trim())
        .unwrap_or_else(|e| panic!("stdout is not one JSON document ({e}): {text}"))
}

/// The value at a `/`-separated JSON pointer, or a failure naming it.
fn at<'a>(value: &'a Value, pointer: &str) -> &'a Value {
    value
        .pointer(pointer)
        .unwrap_or_else(|| panic!("report.json has no {pointer}"))
}

fn number(value: &Value, pointer: &str) -> f64 {
    let x = at(value, pointer)
        .as_f64()
        .unwrap_or_else(|| panic!("{pointer} is not a number: {}", at(value, pointer)));
    assert!(x.is_finite(), "{pointer} = {x} is not finite");
    x
}

fn count(value: &Value, pointer: &str) -> usize {
    at(value, pointer)
        .as_u64()
        .unwrap_or_else(|| panic!("{pointer} is not a count: {}", at(value, pointer))) as usize
}

fn array<'a>(value: &'a Value, pointer: &str) -> &'a Vec<Value> {
    at(value, pointer)
        .as_array()
        .unwrap_or_else(|| panic!("{pointer} is not an array"))
}

fn flag(value: &Value, pointer: &str) -> bool {
    at(value, pointer)
        .as_bool()
        .unwrap_or_else(|| panic!("{pointer} is not a bool"))
}

/// Every file under `dir`, relative path → bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, files: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let path = entry.expect("directory entry").path();
            if path.is_dir() {
                walk(root, &path, files);
            } else {
                let bytes = std::fs::read(&path).expect("read");
                files.insert(
                    path.strip_prefix(root).expect("prefix").to_path_buf(),
                    bytes,
                );
            }
        }
    }
    let mut files = BTreeMap::new();
    walk(dir, dir, &mut files);
    files
}

/// The XML of `path` parses from start to end.
fn assert_well_formed_xml(path: &Path) {
    let text = std::fs::read_to_string(path).expect("read");
    let mut reader = quick_xml::Reader::from_str(&text);
    loop {
        match reader.read_event() {
            Ok(quick_xml::events::Event::Eof) => break,
            Ok(_) => {}
            Err(e) => panic!(
                "{} is not well-formed XML at byte {}: {e}",
                path.display(),
                reader.buffer_position()
            ),
        }
    }
}

/// The text elements of an SVG.
fn svg_texts(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).expect("read");
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut texts = Vec::new();
    let mut inside = false;
    loop {
        match reader.read_event() {
            Ok(quick_xml::events::Event::Start(e)) if e.name().into_inner() == "text" => {
                inside = true
            }
            Ok(quick_xml::events::Event::End(e)) if e.name().into_inner() == "text" => {
                inside = false
            }
            Ok(quick_xml::events::Event::Text(t)) if inside => {
                texts.push(t.into_inner().trim().to_string())
            }
            Ok(quick_xml::events::Event::Eof) => break,
            Ok(_) => {}
            Err(e) => panic!("{}: {e}", path.display()),
        }
    }
    texts
}

/// A finished `muplc --json run` in a temporary working directory.
struct RunOutput {
    dir: TempDir,
    stdout: Value,
    name: String,
}

impl RunOutput {
    fn plc_dir(&self) -> PathBuf {
        self.dir.path().join("plc-out").join(&self.name)
    }
    fn report_dir(&self) -> PathBuf {
        self.dir.path().join("muplc-out").join(&self.name)
    }
    fn report(&self) -> Value {
        read_json(&self.report_dir().join("report.json"))
    }
}

fn run_in_temporary_directory(config: Option<&Path>, name: &str) -> RunOutput {
    let dir = tempfile::tempdir().expect("temporary directory");
    let mut command = muplc();
    command.current_dir(dir.path()).args(["--json", "run"]);
    if let Some(config) = config {
        command.arg(config);
    }
    let output = command.output().expect("starting muplc");
    assert!(
        output.status.success(),
        "muplc run failed ({}): {}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    // Progress bars are silent when stderr is not a terminal.
    assert!(
        output.stderr.is_empty(),
        "stderr is not a terminal, yet: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    RunOutput {
        stdout: stdout_json(&output),
        dir,
        name: name.to_string(),
    }
}

/// `muplc --json run` without a config (the embedded default), shared by
/// the tests that read its outputs.
fn default_run() -> &'static RunOutput {
    static RUN: OnceLock<RunOutput> = OnceLock::new();
    RUN.get_or_init(|| run_in_temporary_directory(None, "spool_valve"))
}

/// The files and figures every run must produce, and the relations between
/// the figures of report.json.
fn check_run_outputs(run: &RunOutput) {
    let plc = run.plc_dir();
    for file in [
        "mu_controller.st",
        "mu_controller.xml",
        "mu_controller.json",
    ] {
        assert!(
            plc.join(file).is_file(),
            "{} is missing",
            plc.join(file).display()
        );
    }
    assert_well_formed_xml(&plc.join("mu_controller.xml"));
    let st = std::fs::read_to_string(plc.join("mu_controller.st")).expect("read");
    assert!(st.contains("FUNCTION_BLOCK FB_MuController"), "{st}");
    assert!(st.contains("END_FUNCTION_BLOCK"), "{st}");
    // The generated block passes the checker of the same binary.
    muplc()
        .arg("check")
        .arg(plc.join("mu_controller.st"))
        .assert()
        .success();

    let report_dir = run.report_dir();
    let report = run.report();
    assert_eq!(at(&report, "/name").as_str(), Some(run.name.as_str()));

    // Identification: the chosen ARX structure is the head of the ranking,
    // every Box-Jenkins parameter has a finite σ ≥ 0, fit ≤ 100 %.
    let ranking = array(&report, "/identification/arx_ranking");
    assert!(!ranking.is_empty());
    assert_eq!(&ranking[0], at(&report, "/identification/arx_best"));
    let parameters = array(&report, "/identification/parameters");
    assert!(!parameters.is_empty());
    for p in parameters {
        number(p, "/value");
        assert!(number(p, "/std") >= 0.0, "{p}");
    }
    let fit = number(&report, "/identification/validation/fit_validation_nrmse");
    assert!(fit <= 100.0 && fit > 0.0, "fit {fit} %");

    // D-K table (paper Table 1): iterations numbered 1, 2, ...; a completed
    // row has upper bound ≥ lower bound of μ, a failed one (only the last)
    // its stage and cause; the shipped row is a completed one, below 1
    // whenever some row is, and the certified bound (an H∞ norm over all
    // frequencies) is not below its peak.
    let table = array(&report, "/synthesis/dk_table");
    assert!(!table.is_empty(), "empty D-K table");
    let mut some_below_one = false;
    for (k, row) in table.iter().enumerate() {
        assert_eq!(count(row, "/iteration"), k + 1, "{row}");
        match at(row, "/status").as_str() {
            Some("completed") => {
                let upper = number(row, "/peak_mu");
                let lower = number(row, "/peak_mu_lower");
                assert!(upper > 0.0 && lower > 0.0, "{row}");
                assert!(
                    lower <= upper * (1.0 + 1e-9),
                    "μ lower bound above upper: {row}"
                );
                assert!(number(row, "/gamma") > 0.0, "{row}");
                assert!(count(row, "/controller_order") > 0, "{row}");
                assert!(number(row, "/peak_sensitivity") > 0.0, "{row}");
                flag(row, "/on_floor");
                some_below_one |= upper < 1.0;
            }
            Some("failed") => {
                assert_eq!(k + 1, table.len(), "a failed row ends the table: {row}");
                assert!(at(row, "/stage").is_string(), "{row}");
                assert!(at(row, "/cause").is_string(), "{row}");
            }
            other => panic!("status {other:?}: {row}"),
        }
    }
    let peak_mu = number(&report, "/synthesis/peak_mu");
    let best = count(&report, "/synthesis/best_iteration");
    let best_row = table
        .iter()
        .find(|row| count(row, "/iteration") == best)
        .expect("best_iteration names a row of the D-K table");
    assert_eq!(at(best_row, "/status"), "completed", "{best_row}");
    assert_eq!(number(best_row, "/peak_mu"), peak_mu, "best row {best_row}");
    assert_eq!(
        flag(best_row, "/on_floor"),
        flag(&report, "/synthesis/chosen_on_floor")
    );
    assert!(
        !some_below_one || peak_mu < 1.0,
        "μ < 1 was reached but not shipped"
    );
    // Both are upper bounds of μ: the certified one with the fitted
    // rational D-scales at every frequency, peak μ with the D optimized
    // per grid point to its tolerance; neither can be below μ's lower
    // bound, and they agree to the optimizer's tolerance.
    let certified = number(&report, "/synthesis/certified_mu_bound");
    assert!(
        certified >= number(best_row, "/peak_mu_lower") * (1.0 - 1e-4),
        "certified {certified} below the lower bound (beyond the H∞ norm's tolerance)"
    );
    assert!(
        (certified - peak_mu).abs() <= 1e-3 * peak_mu,
        "certified {certified} vs peak μ {peak_mu}"
    );
    assert_eq!(
        flag(&report, "/synthesis/robust_performance"),
        peak_mu < 1.0,
        "robust_performance disagrees with peak μ = {peak_mu}"
    );
    assert!(
        !at(&report, "/synthesis/stop_reason")
            .as_str()
            .unwrap()
            .is_empty()
    );
    assert!(
        at(&report, "/synthesis/choice_reason")
            .as_str()
            .unwrap()
            .starts_with(&format!("iteration {best} is shipped"))
    );
    if at(&report, "/synthesis/dc_floor/status") == "computed" {
        assert!(number(&report, "/synthesis/dc_floor/value") > 0.0);
    }
    let full_order = count(best_row, "/controller_order");

    // Reduction: Hankel singular values sorted, non-negative, one per state
    // that was not kept as a slow mode; reduced order ≤ full order.
    let hsv = array(&report, "/synthesis/hankel_singular_values");
    let hsv: Vec<f64> = hsv.iter().map(|v| v.as_f64().expect("number")).collect();
    assert!(hsv.iter().all(|s| s.is_finite() && *s >= 0.0), "{hsv:?}");
    assert!(hsv.windows(2).all(|w| w[0] >= w[1]), "not sorted: {hsv:?}");
    let kept = count(&report, "/synthesis/kept_slow_order");
    assert_eq!(
        hsv.len() + kept,
        full_order,
        "HSVs {hsv:?} + {kept} slow states"
    );
    let reduced_order = count(&report, "/synthesis/reduced_order");
    assert!(reduced_order >= 1 && reduced_order <= full_order);
    let reduced_mu = number(&report, "/synthesis/reduced_peak_mu");
    assert!(reduced_mu > 0.0);
    let reduction = array(&report, "/synthesis/reduction_table");
    assert!(
        reduction
            .iter()
            .any(|row| count(row, "/order") == reduced_order
                && number(row, "/peak_mu") == reduced_mu),
        "the chosen order {reduced_order} is not in the reduction table"
    );

    // Table 2 (anti-windup candidates): the chosen M is a stable candidate
    // of the reduced controller's table; the names are distinct.
    let choice = at(&report, "/antiwindup/choice").as_str().expect("string");
    for table in ["/antiwindup/table_full_order", "/antiwindup/table_reduced"] {
        let rows = array(&report, table);
        assert!(rows.len() >= 2, "{table}");
        let mut names: Vec<&str> = rows
            .iter()
            .map(|r| r["name"].as_str().expect("name"))
            .collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), rows.len(), "{table}: repeated names");
        for row in rows {
            number(row, "/max_real_eigenvalue");
            assert_eq!(
                flag(row, "/stable"),
                number(row, "/max_real_eigenvalue") < 0.0,
                "{table}: {row}"
            );
        }
    }
    let chosen = array(&report, "/antiwindup/table_reduced")
        .iter()
        .find(|r| r["name"] == choice)
        .unwrap_or_else(|| panic!("choice {choice} not in Table 2"));
    assert!(flag(chosen, "/stable"), "{chosen}");

    // Step tests on the nonlinear plant: one row per amplitude, increasing,
    // with finite figures for both controllers.
    let steps = array(&report, "/evaluation/steps");
    assert!(!steps.is_empty());
    let amplitudes: Vec<f64> = steps.iter().map(|s| number(s, "/amplitude_mm")).collect();
    assert!(amplitudes.windows(2).all(|w| w[0] < w[1]), "{amplitudes:?}");
    for s in steps {
        for side in ["plain", "anti_windup"] {
            number(s, &format!("/{side}/overshoot_percent"));
            assert!(number(s, &format!("/{side}/rise_time")) > 0.0, "{s}");
            let saturated = number(s, &format!("/{side}_saturated_fraction"));
            assert!((0.0..=1.0).contains(&saturated), "{s}");
        }
    }

    // Code cost of the dense realization (the default): x⁺ = A x + B_e e +
    // B_s u_sat and u = C x + D e take n² + 2n + n + 1 multiplications, and
    // the embedded valve's dead-band compensation (comp and comp⁻¹) one
    // each.
    assert_eq!(count(&report, "/code/order"), reduced_order);
    let n = reduced_order;
    let st = std::fs::read_to_string(plc.join("mu_controller.st")).expect("ST file");
    let compensation = if st.contains("COMP_D : REAL") { 2 } else { 0 };
    assert_eq!(
        count(&report, "/code/cost/multiplies"),
        n * n + 3 * n + 1 + compensation
    );
    assert_eq!(count(&report, "/code/cost/state_copies"), n);

    // Verification: the interpreted block matches the reference bit for
    // bit, step by step and in closed loop.
    assert!(count(&report, "/code/verification/samples") >= 2000);
    assert!(flag(&report, "/code/verification/bit_identical"));
    assert_eq!(
        number(&report, "/code/verification/max_relative_deviation"),
        0.0
    );
    assert!(number(&report, "/code/verification/ideal_max_abs_deviation") >= 0.0);
    assert!(flag(&report, "/code/software_in_the_loop/bit_identical"));
    assert_eq!(
        number(&report, "/code/software_in_the_loop/max_output_deviation"),
        0.0
    );

    // index.html shows every figure, each an SVG with labelled axes
    // ("quantity (unit)"), and the key tables.
    let html = std::fs::read_to_string(report_dir.join("index.html")).expect("index.html");
    assert!(html.contains("</html>"));
    let figures: Vec<&str> = html
        .split("src=\"")
        .skip(1)
        .filter_map(|rest| rest.split('"').next())
        .collect();
    assert!(figures.len() >= 10, "index.html shows {figures:?}");
    for figure in &figures {
        let path = report_dir.join(figure);
        assert!(
            path.is_file(),
            "index.html shows {figure}, which is missing"
        );
        assert!(figure.ends_with(".svg"), "{figure}");
        let labels: Vec<String> = svg_texts(&path)
            .into_iter()
            .filter(|t| t.ends_with(')') && t.contains(" ("))
            .collect();
        assert!(
            labels.len() >= 2,
            "{figure}: axis labels with units: {labels:?}"
        );
    }
    for column in ["peak μ", "Table", "Hankel"] {
        assert!(
            html.contains(column),
            "index.html does not mention {column}"
        );
    }
}

#[test]
fn default_run_writes_the_plc_files_and_a_consistent_report() {
    let run = default_run();
    check_run_outputs(run);
    // The JSON summary on stdout agrees with report.json.
    let report = run.report();
    assert_eq!(run.stdout["peak_mu"], report["synthesis"]["peak_mu"]);
    assert_eq!(
        run.stdout["reduced_order"],
        report["synthesis"]["reduced_order"]
    );
    assert_eq!(run.stdout["anti_windup"], report["antiwindup"]["choice"]);
    assert_eq!(run.stdout["verification_passed"], Value::Bool(true));
    assert_eq!(at(&report, "/data/source").as_str(), Some("embedded_plant"));
    for file in array(&run.stdout, "/plc_files") {
        let path = run.dir.path().join(file.as_str().expect("path"));
        assert!(path.is_file(), "{}", path.display());
    }
    // The documented example is the default: the same code comes out.
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("plc-out/spool_valve");
    let from_example = std::fs::read(committed.join("mu_controller.st")).expect("committed");
    let from_default = std::fs::read(run.plc_dir().join("mu_controller.st")).expect("generated");
    assert!(
        from_example == from_default,
        "`muplc run` and `muplc run examples/spool_valve.toml` generate different code"
    );
}

/// Determinism: the default config run again in another directory gives
/// byte-identical PLC files and reports (figures, traces, index.html).
#[test]
fn the_same_config_gives_byte_identical_outputs() {
    let first = default_run();
    let second = run_in_temporary_directory(Some(&example("spool_valve.toml")), "spool_valve");
    for (a, b) in [
        (first.plc_dir(), second.plc_dir()),
        (first.report_dir(), second.report_dir()),
    ] {
        let (a_files, b_files) = (snapshot(&a), snapshot(&b));
        assert!(a_files.len() >= 3, "{}: too few files", a.display());
        assert_eq!(
            a_files.keys().collect::<Vec<_>>(),
            b_files.keys().collect::<Vec<_>>()
        );
        for (name, contents) in &a_files {
            assert!(
                b_files[name] == *contents,
                "{} differs between two runs of the same config",
                name.display()
            );
        }
    }
}

#[test]
fn measured_data_example_runs_from_its_csv_files() {
    let config = example("measured_data.toml");
    let run = run_in_temporary_directory(Some(&config), "measured_data");
    check_run_outputs(&run);
    let report = run.report();
    assert_eq!(
        at(&report, "/data/source").as_str(),
        None,
        "{}",
        report["data"]
    );
    let source = at(&report, "/data/source/measured");
    let file = source["file"].as_str().expect("file");
    assert!(file.ends_with("spool_valve_measured.csv"), "{source}");
    let validation = source["validation_file"].as_str().expect("validation file");
    assert!(
        validation.ends_with("spool_valve_measured_validation.csv"),
        "{source}"
    );
    // The sample counts are the CSV rows (header excluded).
    let rows = |name: &str| {
        let path = example("data").join(name);
        std::fs::read_to_string(&path).expect("csv").lines().count() - 1
    };
    assert_eq!(
        count(&report, "/data/estimation_samples"),
        rows("spool_valve_measured.csv")
    );
    assert_eq!(
        count(&report, "/data/validation_samples"),
        rows("spool_valve_measured_validation.csv")
    );
    // Other data, so another model than the default run's.
    assert_ne!(
        report["identification"]["parameters"],
        default_run().report()["identification"]["parameters"]
    );
}

#[test]
fn stages_chained_through_files_reproduce_the_whole_run() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = |name: &str| dir.path().join(name);
    let step = |args: &[&str]| -> Value {
        let output = muplc()
            .current_dir(dir.path())
            .arg("--json")
            .args(args)
            .output()
            .expect("starting muplc");
        assert!(
            output.status.success(),
            "muplc {args:?} failed ({}): {}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        );
        stdout_json(&output)
    };
    let simulated = step(&["simulate", "--output", "data"]);
    assert_eq!(simulated["samples"], 6000);
    for csv in ["data/identification.csv", "data/validation.csv"] {
        let text = std::fs::read_to_string(path(csv)).expect("csv");
        assert_eq!(text.lines().next(), Some("t,u,y"), "{csv}");
        assert_eq!(text.lines().count(), 6001, "{csv}");
    }
    // The simulated CSVs are the measured-data path: identification from
    // them works, but they hold the estimation and validation records
    // only (not the uncertainty records at other amplitudes, nor the
    // dead-band compensation the experiment ran through), so the whole-run
    // chain below starts from `identify` on the embedded experiment.
    let from_csv = step(&[
        "identify",
        "--data",
        "data/identification.csv",
        "--validation",
        "data/validation.csv",
        "--output",
        "model_from_csv.json",
    ]);
    assert_eq!(from_csv["file"], "model_from_csv.json");
    let identified = step(&["identify", "--output", "model.json"]);
    assert_eq!(identified["file"], "model.json");
    assert!(path("model.json").is_file());
    // A model file edited to hold what identification never writes is bad
    // input naming the file and the key (before: the synthesis took it).
    let mut model = read_json(&path("model.json"));
    model["identification"]["uncertain"]["g"]["den"] = Value::Array(vec![Value::from(1.0); 400]);
    std::fs::write(path("edited.json"), model.to_string()).expect("write");
    let mut model = read_json(&path("model.json"));
    model["data"]["estimation"]["u"][3] = Value::from(1e200);
    std::fs::write(path("huge.json"), model.to_string()).expect("write");
    for (file, needle) in [
        ("edited.json", "identification.uncertain.g"),
        ("huge.json", "data.estimation"),
    ] {
        muplc()
            .current_dir(dir.path())
            .args(["synth", "--model", file, "--output", "never.json"])
            .assert()
            .code(2)
            .stderr(predicate::str::contains(file))
            .stderr(predicate::str::contains(needle));
    }
    assert!(!path("never.json").exists());
    let synthesized = step(&[
        "synth",
        "--model",
        "model.json",
        "--output",
        "controller.json",
    ]);
    assert!(path("controller.json").is_file());
    let generated = step(&[
        "generate",
        "--controller",
        "controller.json",
        "--output",
        "plc",
    ]);
    assert_eq!(generated["verification_passed"], true);
    assert_eq!(generated["software_in_the_loop_bit_identical"], true);
    let verified = step(&["verify", "plc/mu_controller.st"]);
    assert_eq!(verified["passed"], true);
    assert_eq!(verified["verification"]["bit_identical"], true);
    let checked = step(&["check", "plc/mu_controller.st"]);
    assert_eq!(checked["errors"], 0);
    assert_eq!(checked["diagnostics"], Value::Array(vec![]));

    // The files between the stages lose nothing: the same data (CSV with
    // shortest round-trip floats), the same figures and the same PLC files,
    // byte for byte, as the whole run in one process.
    let run = default_run();
    assert_eq!(synthesized["peak_mu"], run.stdout["peak_mu"]);
    assert_eq!(synthesized["reduced_order"], run.stdout["reduced_order"]);
    assert_eq!(synthesized["anti_windup"], run.stdout["anti_windup"]);
    let staged = snapshot(&path("plc"));
    let whole = snapshot(&run.plc_dir());
    assert_eq!(
        staged.keys().collect::<Vec<_>>(),
        whole.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in &staged {
        assert!(
            whole.get(name) == Some(bytes),
            "{}: the stage-by-stage file differs from the one of `muplc run`",
            name.display()
        );
    }

    // verify catches a block that does not implement its controller: one
    // coefficient changed in the ST file, the controller file as it was.
    let st = std::fs::read_to_string(path("plc/mu_controller.st")).expect("read");
    let tampered: String = st
        .lines()
        .map(|line| {
            if line.trim_start().starts_with("D : REAL := ") {
                "    D : REAL := 0.5; (* tampered feedthrough *)\n".to_string()
            } else {
                format!("{line}\n")
            }
        })
        .collect();
    assert_ne!(
        tampered, st,
        "no `D : REAL := ...` line in the generated block"
    );
    std::fs::write(path("plc/tampered.st"), &tampered).expect("write");
    muplc()
        .current_dir(dir.path())
        .args([
            "verify",
            "plc/tampered.st",
            "--controller",
            "plc/mu_controller.json",
        ])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("plc/tampered.st"))
        .stderr(predicate::str::contains("not equivalent"))
        .stderr(predicate::str::contains("first mismatch at call"))
        .stderr(predicate::str::contains("Some(").not());
}

#[test]
fn check_reports_the_line_and_column_of_an_error() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let file = dir.path().join("broken.st");
    // Line 5, column 12 is the `;` where an operand is missing.
    std::fs::write(
        &file,
        "FUNCTION_BLOCK FB\nVAR\n    x : REAL;\nEND_VAR\n  x := x + ;\nEND_FUNCTION_BLOCK\n",
    )
    .expect("write");
    muplc()
        .arg("check")
        .arg(&file)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("broken.st:5:12"));
    let output = muplc()
        .args(["--json", "check"])
        .arg(&file)
        .output()
        .expect("run");
    assert_eq!(output.status.code(), Some(1));
    let json = stdout_json(&output);
    assert_eq!(json["errors"], 1);
    assert_eq!(json["diagnostics"][0]["line"], 5);
    assert_eq!(json["diagnostics"][0]["column"], 12);
    assert_eq!(json["diagnostics"][0]["severity"], "error");
    // A valid hand-written file with every construct of the subset passes.
    let kitchen_sink = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/st/kitchen_sink.st");
    muplc()
        .arg("check")
        .arg(&kitchen_sink)
        .assert()
        .success()
        .stdout(predicate::str::contains("0 error(s)"));
    // A missing file is bad input.
    muplc()
        .arg("check")
        .arg(dir.path().join("missing.st"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("missing.st"));
}

/// An earlier run's PLC files in `plc_dir`, written the way muplc writes
/// them (through the output transaction, with the manifest that marks the
/// directory as muplc's).
fn earlier_outputs(plc_dir: &Path) {
    let files = [
        ("mu_controller.st", "(* an earlier, good controller *)\n"),
        ("mu_controller.xml", "<project/>\n"),
        ("mu_controller.json", "{}\n"),
    ]
    .iter()
    .map(|(name, text)| (PathBuf::from(name), text.as_bytes().to_vec()))
    .collect();
    let set = muplc::output::FileSet::new(plc_dir, "earlier", files);
    muplc::output::Claim::new(&[plc_dir], &muplc::output::Protected::default())
        .expect("claiming a fresh directory")
        .commit(&[set])
        .expect("writing the earlier outputs");
}

/// A bad-input case: the config (with an `[output]` section pointing into
/// the test's directory added), extra files beside it, and what the error
/// message must name.
struct BadInput {
    what: &'static str,
    top_level: &'static str,
    tables: &'static str,
    files: Vec<(&'static str, String)>,
    message: &'static [&'static str],
}

/// The measured example with u scaled by `factor`.
fn scaled_csv(factor: f64) -> String {
    let text = std::fs::read_to_string(example("data/spool_valve_measured.csv")).expect("csv");
    let mut lines = text.lines();
    let header = lines.next().expect("header");
    std::iter::once(format!("{header}\n"))
        .chain(lines.map(|line| {
            let fields: Vec<&str> = line.split(',').collect();
            let u: f64 = fields[1].parse().expect("u");
            format!("{},{},{}\n", fields[0], u * factor, fields[2])
        }))
        .collect()
}

/// The measured example without data row `k` (0-based; file line k + 2).
fn csv_without_row(k: usize) -> String {
    let text = std::fs::read_to_string(example("data/spool_valve_measured.csv")).expect("csv");
    text.lines()
        .enumerate()
        .filter(|(line, _)| *line != k + 1)
        .map(|(_, l)| format!("{l}\n"))
        .collect()
}

/// The first 20 rows of the measured example, with a NaN at line 8.
fn csv_with_nan() -> String {
    let text = std::fs::read_to_string(example("data/spool_valve_measured.csv")).expect("csv");
    text.lines()
        .take(20)
        .enumerate()
        .map(|(k, line)| {
            if k + 1 == 8 {
                let t = line.split(',').next().expect("t");
                format!("{t},NaN,0.1\n")
            } else {
                format!("{line}\n")
            }
        })
        .collect()
}

#[test]
fn bad_input_exits_2_names_the_problem_and_leaves_plc_out_untouched() {
    let cases = [
        BadInput {
            what: "unknown key",
            top_level: "",
            tables: "[plant]\nmoving_mas = 0.1\n",
            files: vec![],
            message: &["plant.moving_mas", "unknown field"],
        },
        BadInput {
            what: "wrong type",
            top_level: "",
            tables: "[simulation]\nts = \"fast\"\n",
            files: vec![],
            message: &["simulation.ts", "invalid type"],
        },
        BadInput {
            what: "negative sample time",
            top_level: "",
            tables: "[simulation]\nts = -0.01\n",
            files: vec![],
            message: &["[simulation]", "ts", "-0.01"],
        },
        BadInput {
            what: "missing data file",
            top_level: "data = \"no_such_file.csv\"\n",
            tables: "",
            files: vec![],
            message: &["no_such_file.csv"],
        },
        BadInput {
            what: "missing validation file",
            top_level: "data = \"nan_free.csv\"\nvalidation_data = \"absent.csv\"\n",
            tables: "",
            files: vec![(
                "nan_free.csv",
                "t,u,y\n0,0.1,0.2\n0.01,0.1,0.2\n".to_string(),
            )],
            message: &["absent.csv"],
        },
        BadInput {
            what: "NaN in the CSV",
            top_level: "data = \"with_nan.csv\"\n",
            tables: "",
            files: vec![("with_nan.csv", csv_with_nan())],
            message: &["with_nan.csv", "line 8", "NaN"],
        },
        BadInput {
            what: "reserved word as function block name",
            top_level: "",
            tables: "[codegen]\nfb_name = \"END_IF\"\n",
            files: vec![],
            message: &["codegen.fb_name", "END_IF", "reserved"],
        },
        BadInput {
            what: "identifier starting with a digit",
            top_level: "",
            tables: "[codegen]\nfb_name = \"9_block\"\n",
            files: vec![],
            message: &["codegen.fb_name", "9_block"],
        },
        BadInput {
            what: "data sampled at another Ts than simulation.ts",
            top_level: "data = \"half_ts.csv\"\n",
            tables: "",
            files: vec![(
                "half_ts.csv",
                "t,u,y\n0,0.1,0.2\n0.005,0.1,0.2\n0.01,0.1,0.2\n".to_string(),
            )],
            message: &["half_ts.csv", "0.005", "simulation.ts"],
        },
        BadInput {
            what: "TOML syntax error",
            top_level: "",
            tables: "[plant\n",
            files: vec![],
            message: &["config.toml", "line"],
        },
        // Issue 15: work the config asks for beyond the limits is refused
        // before any work, naming the key and the limit (these aborted or
        // ran for minutes).
        BadInput {
            what: "experiment of 1e9 s",
            top_level: "",
            tables: "[experiment]\nduration = 1e9\n",
            files: vec![],
            message: &["config.toml", "experiment.duration", "100000 samples"],
        },
        BadInput {
            what: "closed-loop tests of 1e9 s",
            top_level: "",
            tables: "[evaluation]\nduration = 1e9\n",
            files: vec![],
            message: &["evaluation.duration", "100000 samples"],
        },
        BadInput {
            what: "a billion verification calls",
            top_level: "",
            tables: "[verification]\nsamples = 1000000000\n",
            files: vec![],
            message: &["verification.samples", "1000000"],
        },
        BadInput {
            what: "software in the loop for 1e9 s",
            top_level: "",
            tables: "[verification]\nsil_duration = 1e9\n",
            files: vec![],
            message: &["verification.sil_duration", "100000 samples"],
        },
        BadInput {
            what: "a substep of 1e-12 s",
            top_level: "",
            tables: "[simulation]\nsubstep = 1e-12\n",
            files: vec![],
            message: &["[simulation]", "substep", "100000"],
        },
        BadInput {
            what: "PWM at 1 GHz",
            top_level: "",
            tables: "[plant]\npwm_frequency = 1e9\n",
            files: vec![],
            message: &["plant.pwm_frequency", "RK4 steps", "5e8"],
        },
        BadInput {
            what: "end stops of 1e300 N/m",
            top_level: "",
            tables: "[plant]\nend_stop_stiffness = 1e300\n",
            files: vec![],
            message: &["plant.end_stop_stiffness", "RK4 steps", "5e8"],
        },
        BadInput {
            what: "a spool of 1e-30 kg",
            top_level: "",
            tables: "[plant]\nmoving_mass = 1e-30\n",
            files: vec![],
            message: &["plant.moving_mass", "RK4 steps", "5e8"],
        },
        BadInput {
            what: "a delay search over 2001 delays",
            top_level: "",
            tables: "[identification.bj]\ndelay_search_width = 1000\n",
            files: vec![],
            message: &["identification.bj.delay_search_width", "at most 10"],
        },
        BadInput {
            what: "Box-Jenkins nb = 50",
            top_level: "",
            tables: "[identification.bj]\nnb = 50\n",
            files: vec![],
            message: &["identification.bj.nb", "at most 30"],
        },
        BadInput {
            what: "ten million uncertainty grid points",
            top_level: "",
            tables: "[identification.uncertainty]\ngrid_points = 10000000\n",
            files: vec![],
            message: &["identification.uncertainty.grid_points", "at most 20000"],
        },
        BadInput {
            what: "ten million μ frequency points",
            top_level: "",
            tables: "[synthesis]\nfrequency_points = 10000000\n",
            files: vec![],
            message: &["[synthesis]", "frequency_points", "at most 5000"],
        },
        BadInput {
            what: "data from /dev/zero",
            top_level: "data = \"/dev/zero\"\n",
            tables: "",
            files: vec![],
            message: &["/dev/zero", "64 MiB"],
        },
        BadInput {
            what: "u scaled by 1e200",
            top_level: "data = \"huge_u.csv\"\n",
            tables: "",
            files: vec![("huge_u.csv", scaled_csv(1e200))],
            message: &["huge_u.csv", "line 2", "beyond ±1e30", "rescale"],
        },
        BadInput {
            what: "a row missing at line 3002",
            top_level: "data = \"gap.csv\"\n",
            tables: "",
            files: vec![("gap.csv", csv_without_row(3000))],
            message: &["gap.csv", "line 3002", "missing"],
        },
        BadInput {
            what: "two million rows",
            top_level: "data = \"long.csv\"\n",
            tables: "",
            files: vec![(
                "long.csv",
                std::iter::once("t,u,y\n".to_string())
                    .chain((0..2_000_000).map(|k| format!("{}e-2,0,0\n", k)))
                    .collect(),
            )],
            message: &["long.csv", "100000 rows"],
        },
    ];
    for case in &cases {
        let dir = tempfile::tempdir().expect("temporary directory");
        let plc_dir = dir.path().join("plc");
        let report_dir = dir.path().join("report");
        earlier_outputs(&plc_dir);
        let before = snapshot(&plc_dir);
        for (name, text) in &case.files {
            std::fs::write(dir.path().join(name), text).expect("write");
        }
        let config = dir.path().join("config.toml");
        // {:?} of a path without quotes or backslashes is a TOML basic string.
        let text = format!(
            "{}[output]\nplc_dir = {:?}\nreport_dir = {:?}\n{}",
            case.top_level,
            plc_dir.display().to_string(),
            report_dir.display().to_string(),
            case.tables
        );
        std::fs::write(&config, text).expect("write");
        let output = muplc()
            .current_dir(dir.path())
            .args(["--quiet", "run"])
            .arg(&config)
            .output()
            .expect("run");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{}: {stderr}", case.what);
        for needle in case.message {
            assert!(
                stderr.contains(needle),
                "{}: the message does not name {needle:?}: {stderr}",
                case.what
            );
        }
        assert!(
            snapshot(&plc_dir) == before,
            "{}: the existing plc-out directory was changed",
            case.what
        );
        assert!(!report_dir.exists(), "{}: a report was written", case.what);
    }
}

#[test]
fn bad_input_to_the_stage_subcommands_exits_2() {
    let dir = tempfile::tempdir().expect("temporary directory");
    std::fs::write(dir.path().join("nan.csv"), csv_with_nan()).expect("write");
    std::fs::write(dir.path().join("garbage.json"), "{\"muplc\": 1}").expect("write");
    let cases: [(&[&str], &str); 6] = [
        (&["identify", "--data", "nan.csv"], "line 8"),
        (&["identify", "--data", "absent.csv"], "absent.csv"),
        (&["synth", "--model", "absent.json"], "absent.json"),
        (&["synth", "--model", "garbage.json"], "garbage.json"),
        (
            &[
                "generate",
                "--controller",
                "garbage.json",
                "--output",
                "plc",
            ],
            "garbage.json",
        ),
        (&["verify", "absent.st"], "absent.st"),
    ];
    for (args, needle) in cases {
        muplc()
            .current_dir(dir.path())
            .args(args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(needle));
    }
    assert!(!dir.path().join("plc").exists());
    assert!(!dir.path().join("model.json").exists());
    // An unknown argument is a usage error, also exit code 2.
    muplc()
        .args(["run", "--no-such-flag"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--no-such-flag"));
}

#[test]
fn quiet_prints_nothing_and_json_is_one_document() {
    let dir = tempfile::tempdir().expect("temporary directory");
    muplc()
        .current_dir(dir.path())
        .args(["--quiet", "simulate", "--output", "q"])
        .assert()
        .success()
        .stdout(predicate::str::is_empty())
        .stderr(predicate::str::is_empty());
    let output = muplc()
        .current_dir(dir.path())
        .args(["--json", "simulate", "--output", "j"])
        .output()
        .expect("run");
    assert!(output.status.success());
    let json = stdout_json(&output);
    assert_eq!(json["ts"], 0.01);
    assert_eq!(array(&json, "/files").len(), 2);
    // The same seeds give the same data, whatever the output mode.
    assert_eq!(
        std::fs::read(dir.path().join("q/identification.csv")).expect("read"),
        std::fs::read(dir.path().join("j/identification.csv")).expect("read")
    );
}

#[test]
fn config_prints_the_effective_config_which_parses_back() {
    let output = muplc().arg("config").output().expect("run");
    assert!(output.status.success());
    let text = String::from_utf8(output.stdout).expect("utf-8");
    let default = muplc::config::Config::from_toml_str(&text, "stdout").expect("parses");
    assert_eq!(default, muplc::config::Config::default());
    let output = muplc()
        .arg("config")
        .arg(example("measured_data.toml"))
        .output()
        .expect("run");
    assert!(output.status.success());
    let text = String::from_utf8(output.stdout).expect("utf-8");
    let measured = muplc::config::Config::from_toml_str(&text, "stdout").expect("parses");
    // The example changes the name, the data files and their units, the plant of the
    // closed-loop tests (its data come from the embedded valve) and the
    // γ back-off, nothing else.
    let mut expected = muplc::config::Config {
        name: "measured_data".to_string(),
        data: Some("data/spool_valve_measured.csv".into()),
        validation_data: Some("data/spool_valve_measured_validation.csv".into()),
        u_unit: Some("1".to_string()),
        y_unit: Some("mm".to_string()),
        ..muplc::config::Config::default()
    };
    expected.evaluation.plant = muplc::antiwindup::EvaluationPlant::EmbeddedValve;
    expected.synthesis.gamma_backoff = 0.02;
    assert_eq!(measured, expected);
}

#[test]
fn every_subcommand_has_help() {
    muplc()
        .arg("--help")
        .assert()
        .success()
        .stdout(predicate::str::contains("Exit codes"));
    muplc()
        .arg("--version")
        .assert()
        .success()
        .stdout(predicate::str::contains(env!("CARGO_PKG_VERSION")));
    for (subcommand, mentions) in [
        ("run", "CONFIG"),
        ("simulate", "--output"),
        ("identify", "--validation"),
        ("synth", "--model"),
        ("generate", "--controller"),
        ("verify", "FILE"),
        ("check", "FILE"),
        ("config", "CONFIG"),
    ] {
        muplc()
            .args([subcommand, "--help"])
            .assert()
            .success()
            .stdout(
                predicate::str::contains(format!("Usage: muplc {subcommand}"))
                    .and(predicate::str::contains(mentions))
                    .and(predicate::str::contains("--quiet"))
                    .and(predicate::str::contains("--json")),
            );
    }
}

/// Every entry under `dir` (files with their bytes, directories as `None`),
/// hidden ones included: what a refused run must leave exactly as it was.
fn tree(dir: &Path) -> BTreeMap<PathBuf, Option<Vec<u8>>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Option<Vec<u8>>>) {
        for entry in std::fs::read_dir(dir).expect("read_dir") {
            let path = entry.expect("entry").path();
            let rel = path.strip_prefix(root).expect("prefix").to_path_buf();
            if path.is_dir() {
                out.insert(rel, None);
                walk(root, &path, out);
            } else {
                out.insert(rel, Some(std::fs::read(&path).expect("read")));
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// Issue 15: output directories that muplc did not write, that overlap,
/// that are a file, the working directory, a directory holding the config,
/// or a system path are refused with exit code 2 before any work; nothing
/// is deleted, moved or created (these deleted a user's files or replaced
/// the PLC files before failing).
#[test]
fn output_directories_that_are_not_muplcs_to_replace_are_refused_before_any_work() {
    let cases: [(&str, &str, &[&str]); 9] = [
        (
            "an existing directory with a user's file",
            "report_dir = \"d\"",
            &["d:", "muplc-manifest.json", "move it away"],
        ),
        (
            "plc_dir equal to report_dir",
            "plc_dir = \"same\"\nreport_dir = \"same\"",
            &["same", "overlaps"],
        ),
        (
            "report_dir inside plc_dir",
            "plc_dir = \"out\"\nreport_dir = \"out/report\"",
            &["out/report", "overlaps"],
        ),
        (
            "report_dir naming a file",
            "report_dir = \"notes.txt\"",
            &["notes.txt", "not a directory"],
        ),
        (
            "report_dir = \".\"",
            "report_dir = \".\"",
            &["working directory"],
        ),
        (
            "report_dir holding the config",
            "report_dir = \"cfg\"",
            &["cfg", "config.toml", "reads"],
        ),
        (
            "a system path",
            "report_dir = \"/usr/share/muplc\"",
            &["/usr/share/muplc", "system directory /usr"],
        ),
        ("the root", "plc_dir = \"/\"", &["root or a top-level"]),
        (
            "a parent of the working directory",
            "plc_dir = \"..\"",
            &["working directory or one of its parents"],
        ),
    ];
    for (what, output, needles) in cases {
        let root = tempfile::tempdir().expect("temporary directory");
        let work = root.path().join("work");
        std::fs::create_dir_all(work.join("d")).expect("mkdir");
        std::fs::write(work.join("d/important.txt"), "keep").expect("write");
        std::fs::write(work.join("notes.txt"), "mine").expect("write");
        std::fs::create_dir_all(work.join("cfg")).expect("mkdir");
        let config = work.join("cfg/config.toml");
        // Paths in [output] are relative to the working directory.
        std::fs::write(&config, format!("name = \"x\"\n[output]\n{output}\n")).expect("write");
        let before = tree(root.path());
        let output = muplc()
            .current_dir(&work)
            .args(["--quiet", "run"])
            .arg(&config)
            .output()
            .expect("run");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{what}: {stderr}");
        for needle in needles {
            assert!(stderr.contains(needle), "{what}: no {needle:?} in {stderr}");
        }
        assert!(
            tree(root.path()) == before,
            "{what}: the refused run changed the file system"
        );
    }
}

/// Issue 15: while one run holds the outputs of a config, a second run on
/// them stops at once with exit code 2 and "in use" (two runs at once left
/// a report without its report.json). The lock is held here by the library,
/// as a running `muplc run` holds it.
#[test]
fn a_second_run_on_the_same_outputs_is_refused_as_in_use() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let plc = dir.path().join("plc-out/spool_valve");
    let report = dir.path().join("muplc-out/spool_valve");
    let holder = muplc::output::Claim::new(&[&plc, &report], &muplc::output::Protected::default())
        .expect("claim");
    muplc()
        .current_dir(dir.path())
        .args(["--quiet", "run"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("in use by another muplc run"))
        .stderr(predicate::str::contains(std::process::id().to_string()));
    drop(holder);
    assert!(!plc.exists() && !report.exists());
    assert!(
        !dir.path().join("plc-out").exists(),
        "the lock's directories are removed"
    );
}

/// A copy of the default run's PLC files (with their manifest) in a fresh
/// directory, for the verify tests that edit them.
fn plc_copy() -> (TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("temporary directory");
    let plc = dir.path().join("plc");
    std::fs::create_dir_all(&plc).expect("mkdir");
    for (name, bytes) in snapshot(&default_run().plc_dir()) {
        std::fs::write(plc.join(name), bytes).expect("write");
    }
    (dir, plc)
}

/// Issue 15: `muplc verify` says first whether the .st, the .xml and the
/// .json come from one run; a set mixed from two runs (as a run killed
/// between its renames left) is a failure naming each file's hash, said
/// before any verification.
#[test]
fn verify_says_first_whether_the_files_come_from_one_run() {
    let (dir, plc) = plc_copy();
    let output = muplc()
        .current_dir(dir.path())
        .args(["verify", "plc/mu_controller.st"])
        .output()
        .expect("run");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    let first = stdout.lines().next().unwrap_or_default();
    assert!(
        first.contains("mu_controller.st")
            && first.contains("mu_controller.xml")
            && first.contains("mu_controller.json")
            && first.contains("belong to one run (config hash"),
        "{stdout}"
    );
    // A new .st with the old .xml and .json.
    let st = std::fs::read_to_string(plc.join("mu_controller.st")).expect("read");
    let hash = default_run().stdout["config_hash"]
        .as_str()
        .expect("hash")
        .to_string();
    let other = "f".repeat(64);
    std::fs::write(plc.join("mu_controller.st"), st.replace(&hash, &other)).expect("write");
    let output = muplc()
        .current_dir(dir.path())
        .args(["verify", "plc/mu_controller.st"])
        .output()
        .expect("run");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("come from different runs"), "{stderr}");
    assert!(
        stderr.contains(&format!(
            "plc/mu_controller.st has config hash {}",
            &other[..12]
        )),
        "{stderr}"
    );
    assert!(
        stderr.contains(&format!(
            "plc/mu_controller.json has config hash {}",
            &hash[..12]
        )),
        "{stderr}"
    );
    assert!(
        !stderr.contains("not equivalent"),
        "said before verifying: {stderr}"
    );
}

/// Issue 15: a tampered controller file is bad input (exit code 2) whose
/// message names the .json and the key; before, wrong dimensions, ts ≤ 0,
/// u_min ≥ u_max and values beyond REAL failed verification (exit 1) naming
/// the .st, dimensions whose product wraps around were accepted, and an
/// embedded config asking for a billion samples aborted.
#[test]
fn a_tampered_controller_file_is_bad_input_naming_the_json() {
    let (dir, plc) = plc_copy();
    let original: Value = read_json(&plc.join("mu_controller.json"));
    type Edit = fn(&mut Value);
    let cases: [(&str, Edit, &[&str]); 6] = [
        (
            "dimensions whose product wraps to 0",
            |v| v["controller"]["a"] = serde_json::json!([[], 4294967296u64, 4294967296u64]),
            &[
                "controller",
                "A claims 4294967296 × 4294967296 entries but holds 0",
            ],
        ),
        (
            "a state matrix of the wrong size",
            |v| v["controller"]["a"] = serde_json::json!([[1.0, 0.0, 0.0, 1.0], 2, 2]),
            &["controller", "entries"],
        ),
        (
            "ts = 0",
            |v| v["controller"]["ts"] = serde_json::json!(0.0),
            &["controller", "sample time"],
        ),
        (
            "u_min above u_max",
            |v| v["controller"]["u_min"] = serde_json::json!(2.0),
            &["controller", "u_min < u_max"],
        ),
        (
            "a coefficient beyond REAL",
            |v| v["controller"]["d"] = serde_json::json!(1e39),
            &["controller.d", "REAL"],
        ),
        (
            "an embedded config asking for a billion calls",
            |v| v["config"]["verification"]["samples"] = serde_json::json!(1_000_000_000u64),
            &["verification.samples"],
        ),
    ];
    for (what, edit, needles) in cases {
        let mut value = original.clone();
        edit(&mut value);
        std::fs::write(
            plc.join("mu_controller.json"),
            serde_json::to_string_pretty(&value).expect("json"),
        )
        .expect("write");
        let output = muplc()
            .current_dir(dir.path())
            .args(["verify", "plc/mu_controller.st"])
            .output()
            .expect("run");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{what}: {stderr}");
        assert!(
            stderr.contains("plc/mu_controller.json"),
            "{what}: {stderr}"
        );
        for needle in needles {
            assert!(stderr.contains(needle), "{what}: no {needle:?} in {stderr}");
        }
    }
}

/// Issue 15: the ST front end. A byte-order mark is accepted, an empty or
/// comment-only file is error ST0207, a million-deep IF gives a short
/// report, `MOD 0` fails verification as `/ 0` does, and verification
/// diagnostics name the user's file (they named `generated.st`).
#[test]
fn the_st_front_end_takes_boms_rejects_empty_files_and_names_the_users_file() {
    let (dir, plc) = plc_copy();
    let st = std::fs::read_to_string(plc.join("mu_controller.st")).expect("read");
    std::fs::write(plc.join("bom.st"), format!("\u{feff}{st}")).expect("write");
    muplc()
        .arg("check")
        .arg(plc.join("bom.st"))
        .assert()
        .success()
        .stdout(predicate::str::contains("0 error(s)"));
    for (name, text) in [
        ("empty.st", ""),
        ("comments.st", "(* only a comment *)\n// and this\n"),
    ] {
        std::fs::write(plc.join(name), text).expect("write");
        muplc()
            .arg("check")
            .arg(plc.join(name))
            .assert()
            .code(1)
            .stderr(predicate::str::contains("ST0207"))
            .stderr(predicate::str::contains(name));
    }
    let deep = format!(
        "PROGRAM p\n{}x := 1;{}\nEND_PROGRAM\n",
        "IF TRUE THEN ".repeat(1_000_000),
        " END_IF;".repeat(1_000_000)
    );
    std::fs::write(plc.join("deep.st"), deep).expect("write");
    let output = muplc()
        .arg("check")
        .arg(plc.join("deep.st"))
        .output()
        .expect("run");
    assert_eq!(output.status.code(), Some(1));
    assert!(
        output.stderr.len() < 20_000,
        "{} bytes of diagnostics",
        output.stderr.len()
    );
    // MOD 0 in the block, executed at every call: caught like `/ 0`, at the
    // user's file and line.
    let with_mod = st
        .replacen("\nVAR\n", "\nVAR\n    probe : DINT;\n    zero : DINT;\n", 1)
        .replacen(
            "END_FUNCTION_BLOCK",
            "probe := 7 MOD zero;\nEND_FUNCTION_BLOCK",
            1,
        );
    let line = with_mod
        .lines()
        .position(|l| l.starts_with("probe := 7 MOD zero;"))
        .expect("inserted")
        + 1;
    std::fs::write(plc.join("mod0.st"), &with_mod).expect("write");
    let output = muplc()
        .current_dir(dir.path())
        .args([
            "verify",
            "plc/mod0.st",
            "--controller",
            "plc/mu_controller.json",
        ])
        .output()
        .expect("run");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("ST0901"), "{stderr}");
    assert!(stderr.contains(&format!("plc/mod0.st:{line}:")), "{stderr}");
    assert!(!stderr.contains("generated.st"), "{stderr}");
}

/// The design check is the gate for the PLC files (issue 13): a performance
/// weight ×100 gives peak μ ≥ 1, so the run exits 1 naming μ and its config
/// key, writes the report (with the failing checks in report.json) and
/// leaves the earlier PLC files byte for byte; with
/// `ship_failing_design = true` the same design ships and its ST header
/// opens with the warning line naming what failed.
#[test]
fn a_design_that_fails_its_check_exits_1_and_leaves_the_plc_files() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let plc_dir = dir.path().join("plc");
    earlier_outputs(&plc_dir);
    let before = snapshot(&plc_dir);
    let body = |ship: bool| {
        format!(
            "name = \"greedy\"\n\
             [output]\nplc_dir = \"plc\"\nreport_dir = \"report\"\n\
             [weights.performance]\nnum = [100000.0]\nden = [20.0, 200.1, 1.0]\n\
             [design_check]\nship_failing_design = {ship}\n"
        )
    };
    let config = dir.path().join("greedy.toml");
    std::fs::write(&config, body(false)).expect("config");
    let output = muplc()
        .current_dir(dir.path())
        .args(["--quiet", "run"])
        .arg(&config)
        .output()
        .expect("starting muplc");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("design check"), "{stderr}");
    assert!(
        stderr.contains("peak mu") && stderr.contains("design_check.max_peak_mu"),
        "{stderr}"
    );
    assert!(stderr.contains("left as it was"), "{stderr}");
    assert_eq!(snapshot(&plc_dir), before, "the PLC files changed");
    let report = read_json(&dir.path().join("report").join("report.json"));
    assert!(!flag(&report, "/design_check/passed"));
    let failed: Vec<&str> = array(&report, "/design_check/checks")
        .iter()
        .filter(|c| !c["passed"].as_bool().unwrap_or(true))
        .filter_map(|c| c["name"].as_str())
        .collect();
    assert!(failed.contains(&"peak mu"), "{failed:?}");
    let peak_mu = number(&report, "/design_check/peak_mu");
    assert!(peak_mu >= 1.0, "peak μ {peak_mu}");

    std::fs::write(&config, body(true)).expect("config");
    muplc()
        .current_dir(dir.path())
        .args(["--quiet", "run"])
        .arg(&config)
        .assert()
        .success();
    let st = std::fs::read_to_string(plc_dir.join("mu_controller.st")).expect("ST file");
    let header: String = st.lines().take(6).collect::<Vec<_>>().join("\n");
    assert!(
        header.contains("WARNING: this controller FAILED the design check")
            && header.contains("design_check.max_peak_mu"),
        "{header}"
    );
}
