//! `data` as a list of measured records (issue 12): the first file is the
//! estimation record, every further one a record for the uncertainty
//! bound, whose deviation |G_a/G − 1| from the identified G joins the
//! paper's 3σ band in the bound W_M covers.
//!
//! The records are written by the embedded valve in the test
//! ([`pipeline::simulated_experiment`] of the default config: the
//! estimation and validation records at the default amplitude, and its
//! record at 1.4 times that amplitude, which the valve's nonlinearity
//! makes deviate from G more than the 3σ band allows).

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use muplc::config::Config;
use muplc::dataset::Dataset;
use muplc::ident::coverage;
use muplc::pipeline::{self, ExperimentData, MeasuredRecord, Silent};

fn muplc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_muplc"))
}

/// The default experiment on the embedded valve: estimation, validation
/// and the record at 1.4 times the amplitude.
fn valve_records() -> (Dataset, Dataset, Dataset) {
    let data = pipeline::simulated_experiment(&Config::default()).expect("experiment");
    let large = data
        .uncertainty_records
        .iter()
        .find(|r| r.label == "amplitude × 1.4")
        .expect("the default experiment has a record at 1.4 times the amplitude")
        .data
        .clone();
    (data.estimation, data.validation, large)
}

fn write_csv(path: &Path, data: &Dataset) {
    let mut bytes = Vec::new();
    data.write_csv(&mut bytes).expect("csv");
    std::fs::write(path, bytes).expect("write");
}

/// The measured-data config of `examples/measured_data.toml` (its data
/// come from the embedded valve, so its closed-loop tests run there) with
/// `data` and the output directories given.
fn config_text(data: &str, out: &Path) -> String {
    format!(
        "name = \"records\"\n{data}\nvalidation_data = \"val.csv\"\n\
         [output]\nplc_dir = {:?}\nreport_dir = {:?}\n\
         [evaluation]\nplant = \"embedded_valve\"\n[synthesis]\ngamma_backoff = 0.02\n",
        out.join("plc").display().to_string(),
        out.join("report").display().to_string(),
    )
}

/// A run on two records, the second at another amplitude: report.json
/// has its coverage row, labelled by its file name, with its larger
/// excitation; |W_M| covers it; the controller file that embeds the config
/// with the list reads back (`muplc verify` validates it and its hash).
#[test]
fn a_second_record_is_covered_and_reported() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let (estimation, validation, large) = valve_records();
    write_csv(&dir.path().join("est.csv"), &estimation);
    write_csv(&dir.path().join("val.csv"), &validation);
    write_csv(&dir.path().join("large.csv"), &large);
    let out = dir.path().join("out");
    let config = dir.path().join("config.toml");
    std::fs::write(
        &config,
        config_text("data = [\"est.csv\", \"large.csv\"]", &out),
    )
    .expect("write");
    let output = muplc()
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
    let report: serde_json::Value = serde_json::from_slice(
        &std::fs::read(out.join("report/report.json")).expect("report.json"),
    )
    .expect("json");
    let rows = report["uncertainty"]["coverage"]
        .as_array()
        .expect("coverage");
    assert_eq!(rows.len(), 1, "{rows:?}");
    let row = &rows[0];
    assert_eq!(row["label"], "large.csv");
    assert_eq!(row["samples"], large.len());
    let rms = |u: &[f64]| {
        let m = u.iter().sum::<f64>() / u.len() as f64;
        (u.iter().map(|v| (v - m).powi(2)).sum::<f64>() / u.len() as f64).sqrt()
    };
    let rms_u = row["rms_u"].as_f64().expect("rms_u");
    assert!((rms_u - rms(&large.u)).abs() < 1e-12, "{rms_u}");
    assert!(rms_u > 1.3 * rms(&estimation.u), "another amplitude");
    assert!(row["points_in_band"].as_u64().expect("points") > 100);
    assert_eq!(row["fraction_covered"], 1.0, "{row}");
    assert!(row["worst_ratio"].as_f64().expect("ratio") <= 1.0 + 1e-9);
    let html = std::fs::read_to_string(out.join("report/index.html")).expect("index.html");
    assert!(
        html.contains("large.csv"),
        "the coverage table names the record"
    );

    let verify = muplc()
        .current_dir(dir.path())
        .args(["--quiet", "verify"])
        .arg(out.join("plc/mu_controller.st"))
        .output()
        .expect("verify");
    assert!(
        verify.status.success(),
        "{}",
        String::from_utf8_lossy(&verify.stderr)
    );
    let controller: serde_json::Value = serde_json::from_slice(
        &std::fs::read(out.join("plc/mu_controller.json")).expect("controller file"),
    )
    .expect("json");
    assert_eq!(
        controller["config"]["data"],
        serde_json::json!(["est.csv", "large.csv"])
    );
}

/// The bound with the record is the union of the bound without it and the
/// record's deviation, so it grows where the record deviates more; the W_M
/// fitted without the record leaves part of it uncovered, the W_M fitted
/// with it covers all of it. (The estimation record is the same, so G is
/// the same in both runs.)
#[test]
fn the_union_bound_grows_to_cover_a_record_that_deviates_more() {
    let (estimation, validation, large) = valve_records();
    let config = Config::default();
    let experiment = |records: Vec<MeasuredRecord>| -> ExperimentData {
        pipeline::measured_experiment(
            &config,
            estimation.clone(),
            Some(validation.clone()),
            "est.csv",
            Some("val.csv"),
            records,
        )
        .expect("measured data")
    };
    let without = pipeline::identify(&config, &experiment(Vec::new()), &mut Silent)
        .expect("identification")
        .uncertain;
    let record = MeasuredRecord {
        file: "large.csv".to_string(),
        label: "large.csv".to_string(),
        data: large,
    };
    let data = experiment(vec![record]);
    let with = pipeline::identify(&config, &data, &mut Silent)
        .expect("identification")
        .uncertain;
    assert_eq!(without.g, with.g);
    assert!(without.coverage.is_empty());
    let deviation = &with.deviations[0];
    // The bound with the record is max(bound without it, d_a) (the
    // artefact screen is the same for the same G).
    for (i, (b_with, b_without)) in with.bound.iter().zip(&without.bound).enumerate() {
        let expected = b_without.max(deviation.deviation[i]);
        assert!(
            (b_with - expected).abs() <= 1e-12 * expected,
            "ω = {}: {b_with} against {expected}",
            with.omegas[i]
        );
    }
    let grown = with
        .bound
        .iter()
        .zip(&without.bound)
        .filter(|(a, b)| *a > *b)
        .count();
    assert!(grown > 10, "the record raises the bound at {grown} points");
    // The same deviation measured against the W_M fitted without it.
    let g_response = without.g.freq_response(&without.omegas);
    let again =
        coverage::record_deviation(&without.omegas, &g_response, &data.uncertainty_records[0])
            .expect("deviation");
    let uncovered = coverage::coverage(&without.omegas, &without.w_m_magnitude, &again);
    assert!(
        uncovered.worst_ratio > 1.05 && uncovered.fraction_covered < 1.0,
        "the W_M without the record covers it already: {uncovered:?}"
    );
    let covered = &with.coverage[0];
    assert_eq!(covered.fraction_covered, 1.0, "{covered:?}");
    // W_M grows where the record raised the bound.
    let (k, _) = with
        .bound
        .iter()
        .zip(&without.bound)
        .enumerate()
        .max_by(|(_, a), (_, b)| (a.0 / a.1).total_cmp(&(b.0 / b.1)))
        .expect("grid");
    assert!(with.w_m_magnitude[k] > without.w_m_magnitude[k]);
}

/// A config in a fresh directory with `data` (and `validation_data`) as
/// given, and two good records `a.csv`, `b.csv` beside it.
struct Case {
    dir: tempfile::TempDir,
    config: PathBuf,
}

impl Case {
    fn new(keys: &str, files: &[(&str, &str)]) -> Case {
        let dir = tempfile::tempdir().expect("temporary directory");
        let good = |n: usize, gain: f64| {
            let mut text = String::from("t,u,y\n");
            for k in 0..n {
                let u = if (k / 8) % 2 == 0 { 0.5 } else { -0.5 };
                text.push_str(&format!("{},{u},{}\n", k as f64 * 0.01, gain * u));
            }
            text
        };
        std::fs::write(dir.path().join("a.csv"), good(400, 1.0)).expect("write");
        std::fs::write(dir.path().join("b.csv"), good(400, 2.0)).expect("write");
        for (name, text) in files {
            std::fs::write(dir.path().join(name), text).expect("write");
        }
        std::fs::create_dir(dir.path().join("out")).expect("out");
        let config = dir.path().join("config.toml");
        std::fs::write(&config, config_text(keys, &dir.path().join("out"))).expect("write");
        Case { dir, config }
    }

    /// `muplc run` exits 2 before any work, naming `file` (the config if
    /// `None`) and every needle.
    fn refused(&self, file: Option<&str>, needles: &[&str]) {
        let output = muplc()
            .current_dir(self.dir.path())
            .args(["--quiet", "run"])
            .arg(&self.config)
            .output()
            .expect("run");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{stderr}");
        let name = match file {
            Some(f) => self.dir.path().join(f).display().to_string(),
            None => self.config.display().to_string(),
        };
        assert!(stderr.contains(&name), "names no file {name}: {stderr}");
        for needle in needles {
            assert!(stderr.contains(needle), "no {needle:?}: {stderr}");
        }
        let left = std::fs::read_dir(self.dir.path().join("out"))
            .expect("out")
            .count();
        assert_eq!(left, 0, "work was started");
    }
}

#[test]
fn an_empty_list_names_the_key() {
    Case::new("data = []", &[]).refused(None, &["key `data`", "empty list"]);
}

#[test]
fn a_record_twice_names_its_index() {
    Case::new("data = [\"a.csv\", \"b.csv\", \"./b.csv\"]", &[])
        .refused(None, &["`data[2]`", "same file as `data[1]`"]);
    Case::new("data = [\"a.csv\", \"a.csv\"]", &[])
        .refused(None, &["`data[1]`", "same file as `data[0]`"]);
}

#[test]
fn the_validation_record_as_an_uncertainty_record_names_its_index() {
    Case::new("data = [\"a.csv\", \"val.csv\"]", &[("val.csv", "t,u,y\n")])
        .refused(None, &["`data[1]`", "same file as `validation_data`"]);
}

#[test]
fn a_record_that_is_not_a_path_names_its_index() {
    Case::new("data = [\"a.csv\", 3]", &[]).refused(None, &["data[1]"]);
}

#[test]
fn an_unreadable_or_malformed_record_names_its_file() {
    let val = "t,u,y\n".to_string()
        + &(0..400)
            .map(|k| {
                format!(
                    "{},{},{}\n",
                    k as f64 * 0.01,
                    (k % 7) as f64,
                    (k % 5) as f64
                )
            })
            .collect::<String>();
    Case::new("data = [\"a.csv\", \"missing.csv\"]", &[("val.csv", &val)])
        .refused(Some("missing.csv"), &["cannot read"]);
    Case::new(
        "data = [\"a.csv\", \"bad.csv\"]",
        &[("val.csv", &val), ("bad.csv", "t,u,y\n0,0,0\n0.01,x,1\n")],
    )
    .refused(Some("bad.csv"), &["line 3", "`x` is not a number"]);
    Case::new(
        "data = [\"a.csv\", \"slow.csv\"]",
        &[
            ("val.csv", &val),
            ("slow.csv", "t,u,y\n0,0,0\n0.02,1,1\n0.04,0,2\n"),
        ],
    )
    .refused(Some("slow.csv"), &["Ts = 0.02 s", "simulation.ts"]);
    Case::new(
        "data = [\"a.csv\", \"short.csv\"]",
        &[
            ("val.csv", &val),
            ("short.csv", "t,u,y\n0,0,0\n0.01,1,1\n0.02,0,2\n"),
        ],
    )
    .refused(Some("short.csv"), &["3 samples", "uncertainty bound"]);
    let flat = "t,u,y\n".to_string()
        + &(0..400)
            .map(|k| format!("{},{},1.5\n", k as f64 * 0.01, (k % 3) as f64))
            .collect::<String>();
    Case::new(
        "data = [\"a.csv\", \"flat.csv\"]",
        &[("val.csv", &val), ("flat.csv", &flat)],
    )
    .refused(Some("flat.csv"), &["y is constant (1.5)"]);
}
