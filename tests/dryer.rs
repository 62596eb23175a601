//! The whole chain on real laboratory data of a plant other than the valve:
//! the DaISy hair dryer (`tests/data/daisy-dryer/`, README and PROVENANCE)
//! with `examples/dryer.toml`.
//!
//! - identification: the validation fit within one point of an independent
//!   Box–Jenkins fit of the same structure (scipy, `reference_fit.py` beside
//!   the data; its output is quoted in its docstring), in both conventions;
//!   the operating point is the estimation half's means, computed here from
//!   the CSV;
//! - the automatic anti-windup choice finishes the run (here with the plain
//!   controller and its stated reason: no candidate passes Theorem 2's
//!   sign);
//! - the shipped controller passes the design check (`[design_check]`
//!   defaults) on G and W_M;
//! - the closed-loop tests ran on the identified model with steps taken from
//!   the output's range, the software-in-the-loop run too, and no paper claim
//!   is judged;
//! - `muplc run` writes a report that says so.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use muplc::config::Config;
use muplc::dataset::Dataset;
use muplc::design_check::{DesignCheckInput, check_design};
use muplc::pipeline::{self, Silent};

/// From `reference_fit.py 2 2 2 2 3` (scipy least_squares, 40 starts).
const SCIPY_VALIDATION_FIT: f64 = 84.659;
const SCIPY_VALIDATION_FIT_OWN_MEAN: f64 = 89.472;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn config_path() -> PathBuf {
    root().join("examples/dryer.toml")
}

/// (t, u, y) columns of the record, read without muplc.
fn columns() -> (Vec<f64>, Vec<f64>) {
    let text =
        std::fs::read_to_string(root().join("tests/data/daisy-dryer/dryer.csv")).expect("csv");
    let mut u = Vec::new();
    let mut y = Vec::new();
    for line in text.lines().skip(1) {
        let fields: Vec<f64> = line
            .split(',')
            .map(|f| f.parse().expect("number"))
            .collect();
        u.push(fields[1]);
        y.push(fields[2]);
    }
    (u, y)
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

#[test]
fn the_dryer_runs_end_to_end_on_its_own_model() {
    let path = config_path();
    let config = Config::load(&path).expect("examples/dryer.toml");
    let file = path.parent().expect("dir").join(
        config
            .data
            .as_ref()
            .and_then(|d| d.estimation())
            .expect("data"),
    );
    let data = Dataset::read_csv_file(&file).expect("csv");
    let name = file.display().to_string();
    let data =
        pipeline::measured_experiment(&config, data, None, &name, None, Vec::new()).expect("data");
    let run = pipeline::run(&config, data, &mut Silent).expect("the chain runs");

    let (u, y) = columns();
    assert_eq!(u.len(), 1000);
    let model = &run.identification.model;
    let op = model.operating_point;
    assert!((op.u - mean(&u[..500])).abs() < 1e-12, "u0 = {}", op.u);
    assert!((op.y - mean(&y[..500])).abs() < 1e-12, "y0 = {}", op.y);
    let v = &model.validation;
    assert!(
        (v.fit_validation_nrmse - SCIPY_VALIDATION_FIT).abs() < 1.0,
        "fit {} vs scipy {SCIPY_VALIDATION_FIT}",
        v.fit_validation_nrmse
    );
    assert!(
        (v.fit_validation_nrmse_own_mean - SCIPY_VALIDATION_FIT_OWN_MEAN).abs() < 1.0,
        "fit (own mean) {} vs scipy {SCIPY_VALIDATION_FIT_OWN_MEAN}",
        v.fit_validation_nrmse_own_mean
    );

    // Automatic anti-windup gave a controller and its reason.
    assert_eq!(config.antiwindup.choice, muplc::antiwindup::MChoice::Auto);
    assert!(!run.antiwindup.selection.summary().is_empty());

    let uncertain = &run.identification.uncertain;
    let check = check_design(
        &DesignCheckInput {
            controller: &run.antiwindup.discrete,
            plant: &uncertain.g,
            weight: &uncertain.w_m,
            peak_mu: Some(run.synthesis.dk.peak_mu),
        },
        &config.design_check,
    )
    .expect("design check");
    assert!(check.passed, "{}", check.summary);

    // The tests ran on the model, steps from the output's range.
    let evaluation = &run.antiwindup.evaluation;
    let muplc::antiwindup::TestPlant::IdentifiedModel { plan, .. } = &evaluation.plant else {
        panic!("the tests ran on the embedded valve");
    };
    let estimation = &y[..500];
    let range = estimation.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - estimation.iter().cloned().fold(f64::INFINITY, f64::min);
    let fractions = &config.evaluation.model.step_range_fractions;
    assert_eq!(evaluation.steps.len(), fractions.len());
    for (step, fraction) in evaluation.steps.iter().zip(fractions) {
        assert!((step.amplitude_mm - fraction * range).abs() < 1e-9);
    }
    assert!(plan.duration <= 500.0 * config.simulation.ts + plan.step_time + 1e-9);
    assert_eq!(evaluation.perturbed.len(), 2);
    assert!(run.verification.sil.plant.contains("identified model"));
    assert!(run.verification.sil.bit_identical);
    assert!(!run.antiwindup.verdict.judges_the_paper());
}

#[test]
fn muplc_run_on_the_dryer_writes_a_report_in_its_context() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let output = Command::new(env!("CARGO_BIN_EXE_muplc"))
        .current_dir(dir.path())
        .args(["run"])
        .arg(config_path())
        .output()
        .expect("run");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("step tests on the identified model"),
        "{stdout}"
    );
    assert!(stdout.contains("No paper claims are judged"), "{stdout}");
    let report_dir = dir.path().join("muplc-out/dryer");
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(report_dir.join("report.json")).expect("report.json"),
    )
    .expect("json");
    let evaluation = &report["evaluation"];
    assert!(
        evaluation["plant"]
            .as_str()
            .is_some_and(|p| p.contains("identified model")),
        "{evaluation}"
    );
    assert_eq!(evaluation["paper_claims_judged"], false);
    assert!(evaluation["model_plan"]["basis"].is_string());
    let html = std::fs::read_to_string(report_dir.join("index.html")).expect("index.html");
    assert!(html.contains("Step tests on the identified model"));
    assert!(html.contains("not the embedded valve"));
    assert!(!html.contains("paper's claims hold"));
    let steps =
        std::fs::read_to_string(report_dir.join("figures/step_responses.svg")).expect("svg");
    assert!(steps.contains("identified model"));
    assert!(!steps.contains("spool position"));
    assert!(dir.path().join("plc-out/dryer/mu_controller.st").exists());
}

/// The committed block for the dryer (`plc-out/dryer/`, which
/// `tests/cli_plc_out.rs` shows is what `muplc run` writes) states the
/// data's units and constants: the operating point U0 and the header's
/// u0, y0 are the estimation half's means computed here from the CSV, the
/// limits are `[antiwindup] u_min`, `u_max` as deviations and u0 + them
/// absolute, each in the config's units (V for both the heater voltage
/// and the thermocouple's reading).
#[test]
fn the_dryer_block_states_its_units_operating_point_and_limits() {
    let config = Config::load(&config_path()).expect("examples/dryer.toml");
    assert_eq!(config.u_unit.as_deref(), Some("V"));
    assert_eq!(config.y_unit.as_deref(), Some("V"));
    let st = std::fs::read_to_string(root().join("plc-out/dryer/mu_controller.st")).expect("st");
    let (u, y) = columns();
    let (u0, y0) = (mean(&u[..500]), mean(&y[..500]));
    let declared = |name: &str| -> (f64, String) {
        let line = st
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{name} : REAL := ")))
            .unwrap_or_else(|| panic!("no constant {name}"));
        let value = line
            .split(":= ")
            .nth(1)
            .and_then(|v| v.split(';').next())
            .expect("value");
        (value.parse().expect("number"), line.to_string())
    };
    let (stored_u0, line) = declared("U0");
    // REAL: the f64 mean rounded to f32.
    assert_eq!(stored_u0 as f32, u0 as f32, "{line}");
    assert!(line.ends_with("; in V *)"), "{line}");
    let aw = &config.antiwindup;
    for (name, limit) in [("U_MIN", aw.u_min), ("U_MAX", aw.u_max)] {
        let (value, line) = declared(name);
        assert_eq!(value, limit, "{line}");
        assert!(line.ends_with("; in V *)"), "{line}");
    }
    // The header's operating point and limits: shortest round-trip f64.
    let header_value = |after: &str| -> f64 {
        let start = st.find(after).unwrap_or_else(|| panic!("no {after:?}")) + after.len();
        let text: String = st[start..]
            .chars()
            .take_while(|c| !c.is_whitespace() && *c != ',')
            .collect();
        text.parse().unwrap_or_else(|_| panic!("{after:?}: {text}"))
    };
    assert!((header_value("u0 = ") - u0).abs() < 1e-12);
    assert!((header_value("y0 = ") - y0).abs() < 1e-12);
    assert!(st.contains(&format!(
        "u0 = {} V, y0 = {} V",
        header_value("u0 = "),
        header_value("y0 = ")
    )));
    let absolute = format!(
        "{} V and {} V absolute",
        header_value("u0 = ") + aw.u_min,
        header_value("u0 = ") + aw.u_max
    );
    assert!(st.contains(&absolute), "no `{absolute}`");
    assert!(
        st.contains("Units       : r, y and e in V; u, u_limited, u_min, u_max,"),
        "the header states the units"
    );
    for signal in [
        "r : REAL; (* reference r[k]; in V *)",
        "y : REAL; (* measurement y[k]; in V *)",
    ] {
        assert!(st.contains(signal), "no `{signal}`");
    }
}

/// The report of a run on measured data labels its figures in the data's
/// units, and a header annotation that disagrees with the config is
/// refused naming the file.
#[test]
fn measured_units_label_the_figures_and_a_disagreeing_header_is_refused() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let (u, y) = columns();
    let mut csv = String::from("t[s],u[V],y[degC]\n");
    for k in 0..u.len() {
        csv.push_str(&format!("{},{},{}\n", k as f64 * 0.08, u[k], y[k]));
    }
    std::fs::write(dir.path().join("dryer.csv"), csv).expect("write");
    let text = std::fs::read_to_string(config_path()).expect("config");
    let text = text.replace("../tests/data/daisy-dryer/dryer.csv", "dryer.csv");
    let config = dir.path().join("dryer.toml");
    std::fs::write(&config, &text).expect("write");
    let output = Command::new(env!("CARGO_BIN_EXE_muplc"))
        .current_dir(dir.path())
        .args(["--quiet", "run"])
        .arg(&config)
        .output()
        .expect("run");
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("dryer.csv") && stderr.contains("`degC`") && stderr.contains("y_unit"),
        "{stderr}"
    );
    std::fs::write(&config, text.replace("y_unit = \"V\"", "y_unit = \"degC\"")).expect("write");
    let output = Command::new(env!("CARGO_BIN_EXE_muplc"))
        .current_dir(dir.path())
        .args(["--quiet", "run"])
        .arg(&config)
        .output()
        .expect("run");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let report = dir.path().join("muplc-out/dryer");
    let figure =
        |name: &str| std::fs::read_to_string(report.join("figures").join(name)).expect(name);
    let data = figure("identification_data.svg");
    assert!(data.contains("y (degC)") && data.contains("u (V)"));
    assert!(figure("plant_bode.svg").contains("degC per V"));
    assert!(figure("controller_gain.svg").contains("V per degC"));
    let steps = figure("step_responses.svg");
    assert!(steps.contains("y − y0, plain (degC)") && steps.contains("applied u − u0, plain (V)"));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(report.join("report.json")).expect("json"))
            .expect("json");
    assert_eq!(json["data"]["u_unit"], "V");
    assert_eq!(json["data"]["y_unit"], "degC");
    let st =
        std::fs::read_to_string(dir.path().join("plc-out/dryer/mu_controller.st")).expect("st");
    assert!(st.contains("(* measurement y[k]; in degC *)"));
}
