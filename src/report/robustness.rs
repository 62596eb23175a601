//! The robustness campaign's report: `robustness.json` (the summary),
//! `valves.csv` (every valve, controller and step with the valve's
//! parameters), the envelope and histogram figures and `index.html`.
//! Pure and deterministic like [`super::build`].

use std::path::PathBuf;

use super::html::{FigureRef, IndexPage, Note, Section, Table};
use super::plot::{self, Figure, Panel, Scale, Series};
use super::{ReportError, ReportFile, f};
use crate::robustness::summary::{
    DISTURBANCE_METRICS, METRICS, Percentiles, TRACKING_METRICS, TestSummary, disturbance_envelope,
    disturbance_metrics, envelope, metrics, tracking_metrics,
};
use crate::robustness::{CampaignResults, RobustnessSummary};

/// The envelope of the step responses per controller: P5–P95 dashed,
/// the median solid, one colour per amplitude.
pub fn envelope_figure(results: &CampaignResults) -> Figure {
    let h = &results.header;
    let panels = h
        .controllers
        .iter()
        .enumerate()
        .map(|(c, info)| {
            let mut panel = Panel::new(
                "time (s)",
                &format!("spool position, {} (mm)", info.name),
                Scale::Linear,
                Scale::Linear,
            );
            for (k, &amplitude) in h.step_amplitudes_mm.iter().enumerate() {
                let (p5, p50, p95) = envelope(results, c, amplitude);
                let t: Vec<f64> = (0..p50.len()).map(|i| i as f64 * h.ts).collect();
                panel = panel
                    .with(Series::line(&format!("{amplitude} mm median"), &t, &p50, k))
                    .with(Series::dashed(&format!("{amplitude} mm P5"), &t, &p5, k))
                    .with(Series::dashed(&format!("{amplitude} mm P95"), &t, &p95, k));
            }
            panel
        })
        .collect();
    let mut figure = Figure::new(
        &format!(
            "Step responses over {} valves: median and P5–P95",
            results.valves.len()
        ),
        panels,
    );
    figure.panel_height = 380;
    figure
}

/// The envelope of the supply-disturbance runs, one panel per controller
/// (`None` if the test did not run).
pub fn disturbance_figure(results: &CampaignResults) -> Option<Figure> {
    let h = &results.header;
    let test = h.supply_disturbance.as_ref()?;
    let panels = (0..h.controllers.len())
        .map(|c| {
            let (p5, p50, p95) = disturbance_envelope(results, c);
            let t: Vec<f64> = (0..p50.len()).map(|i| i as f64 * h.ts).collect();
            Panel::new(
                "time (s)",
                &format!("spool position, {} (mm)", h.controllers[c].name),
                Scale::Linear,
                Scale::Linear,
            )
            .with(Series::line("median", &t, &p50, 0))
            .with(Series::dashed("P5", &t, &p5, 0))
            .with(Series::dashed("P95", &t, &p95, 0))
        })
        .collect();
    let mut figure = Figure::new(
        &format!(
            "Supply {:+.0} % at {} s, holding {} mm, over {} valves: median and P5–P95",
            100.0 * test.relative_change,
            test.disturbance_time,
            test.setpoint_mm,
            results.valves.len()
        ),
        panels,
    );
    figure.panel_height = 320;
    Some(figure)
}

/// Bins of a histogram: `bins` equal bins over [min, max] of the finite
/// values; returns (bin centres, counts).
pub fn histogram(values: &[f64], bins: usize) -> (Vec<f64>, Vec<f64>) {
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if values.is_empty() || bins == 0 {
        return (Vec::new(), Vec::new());
    }
    let width = if hi > lo {
        (hi - lo) / bins as f64
    } else {
        1.0
    };
    let mut counts = vec![0.0; bins];
    for &v in values {
        let b = (((v - lo) / width) as usize).min(bins - 1);
        counts[b] += 1.0;
    }
    let centres = (0..bins).map(|b| lo + (b as f64 + 0.5) * width).collect();
    (centres, counts)
}

/// Histograms of each metric of the shipped controller at every
/// amplitude (a step that did not settle is left out of the settling and
/// rise-time panels and counted in the table).
pub fn histogram_figure(results: &CampaignResults) -> Figure {
    let h = &results.header;
    let shipped = h.controllers.iter().position(|c| c.shipped).unwrap_or(0);
    // A metric that no run reached (e.g. no settling time in a short run)
    // has no values to draw: its panel is left out.
    let panels = METRICS
        .iter()
        .enumerate()
        .filter_map(|(m, (_, label))| {
            let mut panel = Panel::new(label, "valves", Scale::Linear, Scale::Linear);
            let mut drawn = false;
            for (k, &amplitude) in h.step_amplitudes_mm.iter().enumerate() {
                let values: Vec<f64> = results
                    .valves
                    .iter()
                    .flat_map(|v| &v.steps)
                    .filter(|s| s.controller == shipped && s.amplitude_mm == amplitude)
                    .filter_map(|s| metrics(s).and_then(|r| r[m].1))
                    .collect();
                let (x, n) = histogram(&values, 30);
                if !x.is_empty() {
                    drawn = true;
                    panel = panel.with(Series::stems(&format!("{amplitude} mm"), &x, &n, k));
                }
            }
            drawn.then_some(panel)
        })
        .collect();
    let name = &h.controllers[shipped].name;
    let mut figure = Figure::new(
        &format!("Distribution over the valves, {name} (shipped)"),
        panels,
    );
    figure.panel_height = 260;
    figure
}

/// Every valve, controller and step as CSV.
pub fn valves_csv(results: &CampaignResults) -> Vec<u8> {
    let h = &results.header;
    let names: Vec<String> = results
        .valves
        .first()
        .map(|v| v.parameters.iter().map(|p| p.name.clone()).collect())
        .unwrap_or_default();
    let mut out = String::from("valve,seed,controller,amplitude_mm");
    for (key, _) in METRICS {
        out.push(',');
        out.push_str(key);
    }
    out.push_str(",failure");
    for n in &names {
        out.push(',');
        out.push_str(n);
    }
    out.push('\n');
    for v in &results.valves {
        let params: String = v
            .parameters
            .iter()
            .map(|p| format!(",{:e}", p.value))
            .collect();
        if let Some(failure) = &v.failure {
            out.push_str(&format!(
                "{},{},,,{}\"{}\"{params}\n",
                v.index,
                v.seed,
                ",".repeat(METRICS.len()),
                failure.replace('"', "'")
            ));
            continue;
        }
        for s in &v.steps {
            out.push_str(&format!(
                "{},{},{},{}",
                v.index, v.seed, h.controllers[s.controller].name, s.amplitude_mm
            ));
            match metrics(s) {
                Some(row) => {
                    for (_, value) in row {
                        out.push(',');
                        out.push_str(&value.map_or("inf".to_string(), |x| format!("{x:e}")));
                    }
                }
                None => out.push_str(&",".repeat(METRICS.len())),
            }
            out.push(',');
            if let Some(failure) = &s.failure {
                out.push_str(&format!("\"{}\"", failure.replace('"', "'")));
            }
            out.push_str(&params);
            out.push('\n');
        }
    }
    out.into_bytes()
}

/// Every random-reference and supply-disturbance run as CSV (`test` is
/// `random_reference` with the reference's index and seed, or
/// `supply_disturbance`); the valve's parameters are in valves.csv.
pub fn tests_csv(results: &CampaignResults) -> Vec<u8> {
    let h = &results.header;
    let cell = |v: Option<f64>| v.map_or("inf".to_string(), |x| format!("{x:e}"));
    let failure = |f: &Option<String>| {
        f.as_ref()
            .map_or(String::new(), |f| format!("\"{}\"", f.replace('"', "'")))
    };
    let mut out = String::from("valve,controller,test,reference,reference_seed");
    for (key, _) in TRACKING_METRICS.iter().chain(&DISTURBANCE_METRICS) {
        out.push_str(&format!(",{}", key));
    }
    out.push_str(",failure\n");
    let blank_tracking = ",".repeat(TRACKING_METRICS.len());
    let blank_disturbance = ",".repeat(DISTURBANCE_METRICS.len());
    for v in &results.valves {
        for r in &v.tracking {
            out.push_str(&format!(
                "{},{},random_reference,{},{}",
                v.index, h.controllers[r.controller].name, r.realization, r.seed
            ));
            match tracking_metrics(r) {
                Some(row) => row
                    .iter()
                    .for_each(|(_, x)| out.push_str(&format!(",{}", cell(*x)))),
                None => out.push_str(&blank_tracking),
            }
            out.push_str(&format!("{blank_disturbance},{}\n", failure(&r.failure)));
        }
        for d in &v.disturbance {
            out.push_str(&format!(
                "{},{},supply_disturbance,,{blank_tracking}",
                v.index, h.controllers[d.controller].name
            ));
            match disturbance_metrics(d) {
                Some(row) => row
                    .iter()
                    .for_each(|(_, x)| out.push_str(&format!(",{}", cell(*x)))),
                None => out.push_str(&blank_disturbance),
            }
            out.push_str(&format!(",{}\n", failure(&d.failure)));
        }
    }
    out.into_bytes()
}

/// "P50 / P95 / max" of a percentile row (∞ where not reached).
fn percentile_cell(p: &Percentiles) -> String {
    let cell = |v: Option<f64>| v.map_or("∞".to_string(), |x| f(x, 3));
    format!("{} / {} / {}", cell(p.p50), cell(p.p95), cell(p.max))
}

/// One row per controller of a test beyond the steps.
fn test_table<'a>(
    title: &str,
    keys: &[(&str, &str)],
    rows: impl Iterator<Item = (String, &'a TestSummary)>,
) -> Table {
    let labels: Vec<String> = keys
        .iter()
        .map(|(_, label)| format!("{label} P50 / P95 / max"))
        .collect();
    let mut header = vec!["controller", "runs", "failed"];
    header.extend(labels.iter().map(String::as_str));
    let mut table = Table::new(title, &header);
    for (name, t) in rows {
        let mut row = vec![name, t.completed.to_string(), t.failed.to_string()];
        row.extend(t.percentiles.iter().map(percentile_cell));
        table = table.row(row);
    }
    table
}

/// The campaign's section of index.html.
pub fn section(summary: &RobustnessSummary, figures: Vec<FigureRef>, reproduce: &str) -> Section {
    let l = &summary.limits;
    let mut tables = Vec::new();
    for c in &summary.controllers {
        let mut header = vec!["amplitude (mm)", "pass"];
        let labels: Vec<String> = METRICS
            .iter()
            .map(|(_, label)| format!("{label} P50 / P95 / max"))
            .collect();
        header.extend(labels.iter().map(String::as_str));
        let mut table = Table::new(
            &format!(
                "{}{}: {} of {} valves pass every step ({:.1} %)",
                c.name,
                if c.shipped { " (shipped)" } else { "" },
                c.valves_passed,
                summary.valves,
                100.0 * c.pass_rate
            ),
            &header,
        );
        for a in &c.amplitudes {
            let mut row = vec![
                f(a.amplitude_mm, 2),
                format!("{:.1} %", 100.0 * a.pass_rate),
            ];
            row.extend(a.percentiles.iter().map(percentile_cell));
            table = table.row(row);
        }
        tables.push(table);
    }
    let names: Vec<String> = summary
        .worst
        .first()
        .map(|w| w.parameters.iter().map(|p| p.name.clone()).collect())
        .unwrap_or_default();
    let mut header = vec![
        "valve",
        "seed",
        "failed steps",
        "unsettled steps",
        "worst",
        "at (mm)",
        "metric / limit",
    ];
    header.extend(names.iter().map(String::as_str));
    let mut worst = Table::new(
        &format!("The worst valves of the shipped controller (re-run one: {reproduce} K)"),
        &header,
    );
    for w in &summary.worst {
        let mut row = vec![
            w.index.to_string(),
            w.seed.to_string(),
            w.failed_steps.to_string(),
            w.unsettled_steps.to_string(),
            w.worst_metric.clone(),
            f(w.worst_amplitude_mm, 2),
            f(w.worst_ratio, 2),
        ];
        row.extend(w.parameters.iter().map(|p| format!("{:.4e}", p.value)));
        worst = worst.row(row);
    }
    tables.push(worst);
    let named = |c: &crate::robustness::summary::ControllerSummary| {
        format!("{}{}", c.name, if c.shipped { " (shipped)" } else { "" })
    };
    let mut paragraphs = Vec::new();
    let random: Vec<_> = summary
        .controllers
        .iter()
        .filter_map(|c| c.random_reference.as_ref().map(|t| (named(c), t)))
        .collect();
    if !random.is_empty() {
        paragraphs.push(
            "Random reference: each controller tracks band-limited random references ([robustness.random_reference]); the error is r − y over the whole run. These figures, like the disturbance's, do not enter the pass rate.".to_string(),
        );
        tables.push(test_table(
            "Random reference: tracking over the valves",
            &TRACKING_METRICS,
            random.into_iter(),
        ));
    }
    let disturbance: Vec<_> = summary
        .controllers
        .iter()
        .filter_map(|c| c.supply_disturbance.as_ref().map(|t| (named(c), t)))
        .collect();
    if !disturbance.is_empty() {
        paragraphs.push(
            "Supply disturbance: the loop holds its setpoint and the pilot supply changes in one sample ([robustness.supply_disturbance]); the deviation is measured from the mean position over the 0.1 s before, and the loop has recovered once it stays within the recovery band (∞: not by the end of the run).".to_string(),
        );
        tables.push(test_table(
            "Supply disturbance: rejection over the valves",
            &DISTURBANCE_METRICS,
            disturbance.into_iter(),
        ));
    }
    Section {
        title: "Robustness campaign".to_string(),
        paragraphs: vec![
            format!(
                "{} valves drawn around the nominal plant (seed {}); on each, the generated ST runs in the embedded interpreter in closed loop, one step of each amplitude from rest. Percentiles are nearest-rank; ∞ marks steps that did not settle (or rise to 90 %).",
                summary.valves, summary.seed
            ),
            format!(
                "A step passes with overshoot ≤ {} %, settled within the run into ± the larger of 2 % and {} mm{}, |steady-state error| ≤ {} mm and a final peak-to-peak ≤ {} mm.",
                l.max_overshoot_percent,
                l.min_settling_band_mm,
                l.max_settling_time
                    .map_or(String::new(), |t| format!(" by {t} s after the step")),
                l.max_steady_state_error_mm,
                l.max_limit_cycle_mm
            ),
            format!(
                "The Rust f32 reference ran beside the interpreted block on every run of {} valves: {} bit-identical.",
                summary.reference.valves_checked, summary.reference.bit_identical
            ),
        ]
        .into_iter()
        .chain(paragraphs)
        .collect(),
        tables,
        figures,
    }
}

/// The campaign's files without index.html, under `prefix` (empty for
/// the campaign's own report, `robustness/` inside a run's), and its
/// section of an index page whose figures are referred to from there.
pub fn files_and_section(
    summary: &RobustnessSummary,
    results: &CampaignResults,
    reproduce: &str,
    prefix: &str,
) -> Result<(Vec<ReportFile>, Section), ReportError> {
    let mut files = vec![ReportFile {
        path: PathBuf::from(format!("{prefix}robustness.json")),
        contents: serde_json::to_string_pretty(summary)
            .map_err(|e| ReportError::Json(e.to_string()))?
            .into_bytes(),
    }];
    files.push(ReportFile {
        path: PathBuf::from(format!("{prefix}valves.csv")),
        contents: valves_csv(results),
    });
    let h = &results.header;
    if h.random_reference.is_some() || h.supply_disturbance.is_some() {
        files.push(ReportFile {
            path: PathBuf::from(format!("{prefix}tests.csv")),
            contents: tests_csv(results),
        });
    }
    let mut figures = vec![
        (
            "envelope.svg",
            "Step responses over the valves: median (solid) and P5–P95 (dashed) per amplitude",
            envelope_figure(results),
        ),
        (
            "histograms.svg",
            "Histograms of each metric over the valves, the shipped controller",
            histogram_figure(results),
        ),
    ];
    if let Some(figure) = disturbance_figure(results) {
        figures.push((
            "disturbance.svg",
            "The supply disturbance over the valves: median (solid) and P5–P95 (dashed)",
            figure,
        ));
    }
    let mut refs = Vec::new();
    for (name, caption, figure) in figures {
        let path = format!("{prefix}figures/{name}");
        files.push(ReportFile {
            path: PathBuf::from(&path),
            contents: plot::render_svg(&figure)?.into_bytes(),
        });
        refs.push(FigureRef {
            file: path,
            caption: caption.to_string(),
        });
    }
    Ok((files, section(summary, refs, reproduce)))
}

/// The note of the campaign on an index page: the shipped controller's
/// pass rate (marked failed unless every valve passes).
pub fn pass_note(summary: &RobustnessSummary) -> Note {
    let shipped = summary.controllers.iter().find(|c| c.shipped);
    Note {
        text: match shipped {
            Some(c) => format!(
                "robustness campaign, shipped controller ({}): {:.1} % of {} valves pass every step",
                c.name,
                100.0 * c.pass_rate,
                summary.valves
            ),
            None => "robustness campaign: no shipped controller".to_string(),
        },
        failed: shipped.is_none_or(|c| c.valves_passed < summary.valves),
    }
}

/// The note of the reference check on an index page.
pub fn reference_note(summary: &RobustnessSummary) -> Note {
    Note {
        text: format!(
            "interpreted ST = Rust reference on {} of {} checked valves",
            summary.reference.bit_identical, summary.reference.valves_checked
        ),
        failed: !summary.verified(),
    }
}

/// Every file of the campaign's report; `reproduce` is the command that
/// re-runs one valve (without the index).
pub fn build(
    summary: &RobustnessSummary,
    results: &CampaignResults,
    title: &str,
    reproduce: &str,
) -> Result<Vec<ReportFile>, ReportError> {
    let (mut files, section) = files_and_section(summary, results, reproduce, "")?;
    let page = IndexPage {
        title: title.to_string(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        summary: vec![
            ("config hash".to_string(), summary.config_hash.clone()),
            ("valves".to_string(), summary.valves.to_string()),
            ("seed".to_string(), summary.seed.to_string()),
        ],
        notes: vec![pass_note(summary), reference_note(summary)],
        sections: vec![section],
    };
    files.push(ReportFile {
        path: PathBuf::from("index.html"),
        contents: page
            .html()
            .map_err(|e| ReportError::Html(e.to_string()))?
            .into_bytes(),
    });
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_counts_every_value_once() {
        let values: Vec<f64> = (0..100).map(|k| k as f64 / 10.0).collect();
        let (x, n) = histogram(&values, 10);
        assert_eq!(n.iter().sum::<f64>(), 100.0);
        assert_eq!(n, vec![10.0; 10]);
        assert!((x[0] - 0.495).abs() < 1e-12);
        // All equal: one full bin.
        let (_, n) = histogram(&[2.0; 5], 4);
        assert_eq!(n, vec![5.0, 0.0, 0.0, 0.0]);
    }
}
