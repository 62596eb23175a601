//! The distribution of every metric over the valves: percentiles per
//! controller and step amplitude, pass rates against the limits, and the
//! worst valves with what it takes to re-run them.
//!
//! Percentiles are nearest-rank (`[HF96]` definition 1): P_q is the
//! ⌈q·n/100⌉-th smallest value, an actual sample, so a percentile never
//! depends on interpolation or on the order the valves ran in. A step that
//! never settles (or never reaches 90 % for the rise time) counts as
//! +∞: its percentile is `None` once such steps reach that rank.

use serde::{Deserialize, Serialize};

use super::campaign::{
    CampaignResults, DisturbanceOutcome, ParameterValue, StepOutcome, TrackingOutcome, ValveResult,
};
use super::options::PassLimits;

/// The metrics of a step, in report order: key, unit, value (`None` = +∞).
pub fn metrics(step: &StepOutcome) -> Option<[(&'static str, Option<f64>); 7]> {
    let f = step.figures.as_ref()?;
    Some([
        ("overshoot_percent", Some(f.overshoot_percent)),
        ("rise_time_s", f.rise_time),
        ("settling_time_s", f.settling_time),
        (
            "abs_steady_state_error_mm",
            Some(f.steady_state_error.abs()),
        ),
        ("limit_cycle_mm", Some(f.ripple_amplitude)),
        ("saturated_percent", Some(100.0 * step.saturated_fraction)),
        ("peak_abs_u", Some(step.peak_abs_u)),
    ])
}

/// The metric keys of [`metrics`] with a description for tables.
pub const METRICS: [(&str, &str); 7] = [
    ("overshoot_percent", "overshoot (%)"),
    ("rise_time_s", "10–90 % rise time (s)"),
    ("settling_time_s", "2 % settling time (s)"),
    ("abs_steady_state_error_mm", "|steady-state error| (mm)"),
    ("limit_cycle_mm", "limit cycle, peak-to-peak (mm)"),
    ("saturated_percent", "time saturated (%)"),
    ("peak_abs_u", "peak |u| (1)"),
];

/// The metrics of a random-reference run, in report order.
pub fn tracking_metrics(run: &TrackingOutcome) -> Option<[(&'static str, Option<f64>); 4]> {
    let f = run.figures.as_ref()?;
    Some([
        ("rms_error_mm", Some(f.rms_error_mm)),
        ("peak_error_mm", Some(f.peak_error_mm)),
        ("saturated_percent", Some(100.0 * f.saturated_fraction)),
        ("peak_abs_u", Some(f.peak_abs_u)),
    ])
}

/// The keys of [`tracking_metrics`] with a description for tables.
pub const TRACKING_METRICS: [(&str, &str); 4] = [
    ("rms_error_mm", "RMS tracking error (mm)"),
    ("peak_error_mm", "peak tracking error (mm)"),
    ("saturated_percent", "time saturated (%)"),
    ("peak_abs_u", "peak |u| (1)"),
];

/// The metrics of a disturbance run, in report order (`None` = +∞: not
/// recovered).
pub fn disturbance_metrics(run: &DisturbanceOutcome) -> Option<[(&'static str, Option<f64>); 3]> {
    let f = run.figures.as_ref()?;
    Some([
        ("peak_deviation_mm", Some(f.peak_deviation_mm)),
        ("recovery_time_s", f.recovery_time),
        ("saturated_percent", Some(100.0 * f.saturated_fraction)),
    ])
}

/// The keys of [`disturbance_metrics`] with a description for tables.
pub const DISTURBANCE_METRICS: [(&str, &str); 3] = [
    ("peak_deviation_mm", "peak deviation (mm)"),
    ("recovery_time_s", "recovery time (s)"),
    ("saturated_percent", "time saturated after it (%)"),
];

/// Percentiles of one metric.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Percentiles {
    pub metric: String,
    /// `None`: +∞ (not settled / not risen) at that rank.
    pub p50: Option<f64>,
    pub p95: Option<f64>,
    pub max: Option<f64>,
}

/// The nearest-rank percentile `q` (0 < q ≤ 100) of `sorted` (ascending,
/// `None` = +∞ last).
pub fn percentile(sorted: &[Option<f64>], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((q / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// Sorts `values` ascending with `None` (+∞) last.
pub fn sort_values(values: &mut [Option<f64>]) {
    values.sort_by(|a, b| match (a, b) {
        (Some(x), Some(y)) => x.total_cmp(y),
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => std::cmp::Ordering::Equal,
    });
}

/// One controller at one amplitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AmplitudeSummary {
    pub amplitude_mm: f64,
    /// Steps that ran to the end (the others failed: see the valves).
    pub completed: usize,
    pub failed: usize,
    pub passed: usize,
    /// passed / valves.
    pub pass_rate: f64,
    pub percentiles: Vec<Percentiles>,
}

/// One controller on one of the tests beyond the steps (figures only:
/// they do not enter the pass rate).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TestSummary {
    /// Runs that completed (the others failed: see the valves).
    pub completed: usize,
    pub failed: usize,
    pub percentiles: Vec<Percentiles>,
}

/// P50/P95/max of each metric column of `rows` (`keys` in column order);
/// `failed` runs are counted, not ranked.
fn test_summary<const M: usize>(
    rows: &[[(&'static str, Option<f64>); M]],
    keys: &[(&str, &str); M],
    failed: usize,
) -> TestSummary {
    TestSummary {
        completed: rows.len(),
        failed,
        percentiles: keys
            .iter()
            .enumerate()
            .map(|(m, (key, _))| column_percentiles(key, rows.iter().map(|r| r[m].1).collect()))
            .collect(),
    }
}

/// P50/P95/max of `values` (`None` = +∞) as metric `key`.
fn column_percentiles(key: &str, mut values: Vec<Option<f64>>) -> Percentiles {
    sort_values(&mut values);
    Percentiles {
        metric: key.to_string(),
        p50: percentile(&values, 50.0),
        p95: percentile(&values, 95.0),
        max: percentile(&values, 100.0),
    }
}

/// One controller over the campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerSummary {
    pub name: String,
    pub shipped: bool,
    pub amplitudes: Vec<AmplitudeSummary>,
    /// Over every random reference of every valve; `None` if the test was
    /// off.
    pub random_reference: Option<TestSummary>,
    /// Over the valves' supply disturbance runs; `None` if the test was
    /// off.
    pub supply_disturbance: Option<TestSummary>,
    /// Valves that pass at every amplitude.
    pub valves_passed: usize,
    pub pass_rate: f64,
}

/// One of the worst valves of the shipped controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorstValve {
    pub index: usize,
    pub seed: u64,
    /// Steps that failed to run (or the valve could not be built: all).
    pub failed_steps: usize,
    /// Steps that did not settle within the run.
    pub unsettled_steps: usize,
    /// Largest metric / limit over its steps (the settling time only where
    /// it settled).
    pub worst_ratio: f64,
    /// Which metric and step gave it.
    pub worst_metric: String,
    pub worst_amplitude_mm: f64,
    pub parameters: Vec<ParameterValue>,
}

/// The reference check over the valves it ran on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceSummary {
    pub valves_checked: usize,
    pub bit_identical: usize,
    /// Valve and first difference of the first valve that differed.
    pub first_difference: Option<String>,
}

/// The campaign's summary (`robustness.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobustnessSummary {
    pub config_hash: String,
    pub valves: usize,
    pub seed: u64,
    /// Valves whose parameters failed the plant's checks.
    pub valves_not_built: usize,
    pub limits: PassLimits,
    pub controllers: Vec<ControllerSummary>,
    pub worst: Vec<WorstValve>,
    pub reference: ReferenceSummary,
}

impl RobustnessSummary {
    /// Every reference check was bit-identical and no valve or run
    /// failed to complete.
    pub fn verified(&self) -> bool {
        let none_failed = |t: &Option<TestSummary>| t.as_ref().is_none_or(|t| t.failed == 0);
        self.reference.bit_identical == self.reference.valves_checked
            && self.valves_not_built == 0
            && self.controllers.iter().all(|c| {
                c.amplitudes.iter().all(|a| a.failed == 0)
                    && none_failed(&c.random_reference)
                    && none_failed(&c.supply_disturbance)
            })
    }
}

/// The largest ratio metric/limit of a completed step, the metric that
/// gave it, and whether the step settled (the settling time enters the
/// ratio only where it did). `None` for a step that failed.
fn step_ratio(step: &StepOutcome, limits: &PassLimits) -> Option<(f64, &'static str, bool)> {
    let f = step.figures.as_ref()?;
    let mut ratios = vec![
        (
            f.overshoot_percent / limits.max_overshoot_percent,
            "overshoot_percent",
        ),
        (
            f.steady_state_error.abs() / limits.max_steady_state_error_mm,
            "abs_steady_state_error_mm",
        ),
        (
            f.ripple_amplitude / limits.max_limit_cycle_mm,
            "limit_cycle_mm",
        ),
    ];
    if let (Some(settling), Some(limit)) = (f.settling_time, limits.max_settling_time) {
        ratios.push((settling / limit, "settling_time_s"));
    }
    let (ratio, metric) =
        ratios.into_iter().fold(
            (f64::NEG_INFINITY, ""),
            |best, r| if r.0 > best.0 { r } else { best },
        );
    Some((ratio, metric, f.settling_time.is_some()))
}

/// A step passes if every ratio is at most 1.
pub fn step_passes(step: &StepOutcome, limits: &PassLimits) -> bool {
    step_ratio(step, limits).is_some_and(|(r, _, settled)| settled && r <= 1.0)
}

/// The limits that apply: `[robustness.limits]`, tightened by the design
/// check's optional step limits.
pub fn effective_limits(
    limits: &PassLimits,
    design_check: &crate::design_check::DesignCheckOptions,
) -> PassLimits {
    let tighter = |own: f64, other: Option<f64>| other.map_or(own, |o| own.min(o));
    PassLimits {
        max_overshoot_percent: tighter(
            limits.max_overshoot_percent,
            design_check.max_overshoot_percent,
        ),
        max_settling_time: match (limits.max_settling_time, design_check.max_settling_time) {
            (Some(own), other) => Some(tighter(own, other)),
            (None, other) => other,
        },
        ..limits.clone()
    }
}

/// Summarizes `results` against `limits`, listing the `worst_listed`
/// worst valves of the shipped controller.
pub fn summarize(
    results: &CampaignResults,
    limits: &PassLimits,
    worst_listed: usize,
) -> RobustnessSummary {
    let header = &results.header;
    let valves = &results.valves;
    let built: Vec<&ValveResult> = valves.iter().filter(|v| v.failure.is_none()).collect();
    let controllers = header
        .controllers
        .iter()
        .enumerate()
        .map(|(c, info)| {
            let amplitudes = header
                .step_amplitudes_mm
                .iter()
                .map(|&amplitude| {
                    let steps: Vec<&StepOutcome> = built
                        .iter()
                        .flat_map(|v| &v.steps)
                        .filter(|s| s.controller == c && s.amplitude_mm == amplitude)
                        .collect();
                    let rows: Vec<_> = steps.iter().filter_map(|s| metrics(s)).collect();
                    let table = test_summary(&rows, &METRICS, steps.len() - rows.len());
                    let passed = steps.iter().filter(|s| step_passes(s, limits)).count();
                    AmplitudeSummary {
                        amplitude_mm: amplitude,
                        completed: table.completed,
                        failed: table.failed,
                        passed,
                        pass_rate: passed as f64 / valves.len().max(1) as f64,
                        percentiles: table.percentiles,
                    }
                })
                .collect();
            let valves_passed = built
                .iter()
                .filter(|v| {
                    v.steps
                        .iter()
                        .filter(|s| s.controller == c)
                        .all(|s| step_passes(s, limits))
                })
                .count();
            let runs: Vec<&TrackingOutcome> = built
                .iter()
                .flat_map(|v| &v.tracking)
                .filter(|r| r.controller == c)
                .collect();
            let rows: Vec<_> = runs.iter().filter_map(|r| tracking_metrics(r)).collect();
            let random_reference = header
                .random_reference
                .as_ref()
                .map(|_| test_summary(&rows, &TRACKING_METRICS, runs.len() - rows.len()));
            let runs: Vec<&DisturbanceOutcome> = built
                .iter()
                .flat_map(|v| &v.disturbance)
                .filter(|r| r.controller == c)
                .collect();
            let rows: Vec<_> = runs.iter().filter_map(|r| disturbance_metrics(r)).collect();
            let supply_disturbance = header
                .supply_disturbance
                .as_ref()
                .map(|_| test_summary(&rows, &DISTURBANCE_METRICS, runs.len() - rows.len()));
            ControllerSummary {
                name: info.name.clone(),
                shipped: info.shipped,
                amplitudes,
                random_reference,
                supply_disturbance,
                valves_passed,
                pass_rate: valves_passed as f64 / valves.len().max(1) as f64,
            }
        })
        .collect();

    let shipped = header
        .controllers
        .iter()
        .position(|c| c.shipped)
        .unwrap_or(0);
    let steps_per_valve = header.step_amplitudes_mm.len();
    let mut ranked: Vec<WorstValve> = valves
        .iter()
        .map(|v| {
            let mut w = WorstValve {
                index: v.index,
                seed: v.seed,
                failed_steps: if v.failure.is_some() {
                    steps_per_valve
                } else {
                    0
                },
                unsettled_steps: 0,
                worst_ratio: 0.0,
                worst_metric: String::new(),
                worst_amplitude_mm: 0.0,
                parameters: v.parameters.clone(),
            };
            for s in v.steps.iter().filter(|s| s.controller == shipped) {
                match step_ratio(s, limits) {
                    None => w.failed_steps += 1,
                    Some((ratio, metric, settled)) => {
                        w.unsettled_steps += usize::from(!settled);
                        if ratio > w.worst_ratio || w.worst_metric.is_empty() {
                            w.worst_ratio = ratio;
                            w.worst_metric = metric.to_string();
                            w.worst_amplitude_mm = s.amplitude_mm;
                        }
                    }
                }
            }
            w
        })
        .collect();
    // Failed runs first, then valves that fail a limit (a step that did
    // not settle fails), then by the largest metric / limit.
    let passes =
        |w: &WorstValve| w.failed_steps == 0 && w.unsettled_steps == 0 && w.worst_ratio <= 1.0;
    ranked.sort_by(|a, b| {
        b.failed_steps
            .cmp(&a.failed_steps)
            .then(passes(a).cmp(&passes(b)))
            .then(b.worst_ratio.total_cmp(&a.worst_ratio))
            .then(b.unsettled_steps.cmp(&a.unsettled_steps))
            .then(a.index.cmp(&b.index))
    });
    ranked.truncate(worst_listed);

    let checked: Vec<_> = valves
        .iter()
        .filter_map(|v| v.reference_check.as_ref().map(|c| (v.index, c)))
        .collect();
    let reference = ReferenceSummary {
        valves_checked: checked.len(),
        bit_identical: checked.iter().filter(|(_, c)| c.bit_identical).count(),
        first_difference: checked
            .iter()
            .find(|(_, c)| !c.bit_identical)
            .map(|(i, c)| {
                format!(
                    "valve {i}: {}",
                    c.first_difference.as_deref().unwrap_or("differs")
                )
            }),
    };
    RobustnessSummary {
        config_hash: header.config_hash.clone(),
        valves: valves.len(),
        seed: header.seed,
        valves_not_built: valves.len() - built.len(),
        limits: limits.clone(),
        controllers,
        worst: ranked,
        reference,
    }
}

/// P5, P50 and P95 of the position over the valves at each sample, for
/// controller `controller` at `amplitude` (the envelope figure); steps
/// that failed are left out. Returns (p5, p50, p95), empty if no step ran.
pub fn envelope(
    results: &CampaignResults,
    controller: usize,
    amplitude: f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let traces: Vec<&Vec<f32>> = results
        .valves
        .iter()
        .flat_map(|v| &v.steps)
        .filter(|s| {
            s.controller == controller && s.amplitude_mm == amplitude && s.failure.is_none()
        })
        .map(|s| &s.y)
        .collect();
    bands(&traces)
}

/// [`envelope`] of the supply-disturbance runs of `controller`.
pub fn disturbance_envelope(
    results: &CampaignResults,
    controller: usize,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let traces: Vec<&Vec<f32>> = results
        .valves
        .iter()
        .flat_map(|v| &v.disturbance)
        .filter(|d| d.controller == controller && d.failure.is_none())
        .map(|d| &d.y)
        .collect();
    bands(&traces)
}

/// P5, P50 and P95 over `traces` at each sample (as long as the shortest).
fn bands(traces: &[&Vec<f32>]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let samples = traces.iter().map(|y| y.len()).min().unwrap_or(0);
    let mut bands = (Vec::new(), Vec::new(), Vec::new());
    let mut column: Vec<Option<f64>> = Vec::with_capacity(traces.len());
    for k in 0..samples {
        column.clear();
        column.extend(traces.iter().map(|y| Some(f64::from(y[k]))));
        sort_values(&mut column);
        let at = |q| percentile(&column, q).unwrap_or(f64::NAN);
        bands.0.push(at(5.0));
        bands.1.push(at(50.0));
        bands.2.push(at(95.0));
    }
    bands
}

#[cfg(test)]
mod tests {
    use super::super::campaign::ValveResult;
    use super::*;

    #[test]
    fn nearest_rank_percentiles_match_the_definition() {
        // [HF96] definition 1 on 1..=20: P50 is the 10th value, P95 the
        // 19th, P100 the largest; P5 the first.
        let mut v: Vec<Option<f64>> = (1..=20).rev().map(|k| Some(k as f64)).collect();
        sort_values(&mut v);
        assert_eq!(percentile(&v, 50.0), Some(10.0));
        assert_eq!(percentile(&v, 95.0), Some(19.0));
        assert_eq!(percentile(&v, 100.0), Some(20.0));
        assert_eq!(percentile(&v, 5.0), Some(1.0));
        // One value: every percentile is it.
        assert_eq!(percentile(&[Some(3.0)], 50.0), Some(3.0));
        // +∞ sorts last and shows at the ranks it reaches.
        let mut w = vec![None, Some(2.0), Some(1.0)];
        sort_values(&mut w);
        assert_eq!(w, vec![Some(1.0), Some(2.0), None]);
        assert_eq!(percentile(&w, 50.0), Some(2.0));
        assert_eq!(percentile(&w, 95.0), None);
        assert_eq!(percentile(&[], 50.0), None);
    }

    #[test]
    fn the_design_check_tightens_the_step_limits() {
        let own = PassLimits::default();
        let mut dc = crate::design_check::DesignCheckOptions::default();
        assert_eq!(effective_limits(&own, &dc), own);
        dc.max_overshoot_percent = Some(5.0);
        dc.max_settling_time = Some(2.0);
        let l = effective_limits(&own, &dc);
        assert_eq!(l.max_overshoot_percent, 5.0);
        // No settling limit of its own: the design check's applies.
        assert_eq!(l.max_settling_time, Some(2.0));
        let own = PassLimits {
            max_settling_time: Some(0.5),
            ..PassLimits::default()
        };
        assert_eq!(effective_limits(&own, &dc).max_settling_time, Some(0.5));
    }

    fn step(controller: usize, overshoot: f64, settling: Option<f64>) -> StepOutcome {
        StepOutcome {
            controller,
            amplitude_mm: 1.0,
            figures: Some(crate::antiwindup::StepFigures {
                overshoot_percent: overshoot,
                rise_time: Some(0.03),
                settling_time: settling,
                steady_state_error: 0.001,
                ripple_amplitude: 0.02,
            }),
            saturated_fraction: 0.0,
            peak_abs_u: 0.5,
            failure: None,
            y: vec![],
        }
    }

    fn results(steps: Vec<StepOutcome>) -> CampaignResults {
        use super::super::campaign::{CampaignHeader, ControllerInfo};
        CampaignResults {
            header: CampaignHeader {
                muplc_version: "t".to_string(),
                config_hash: "h".to_string(),
                valves: steps.len(),
                seed: 1,
                step_amplitudes_mm: vec![1.0],
                step_time: 0.1,
                ts: 0.01,
                controllers: vec![ControllerInfo {
                    name: "k".to_string(),
                    shipped: true,
                }],
                random_reference: None,
                supply_disturbance: None,
            },
            shard: None,
            valves: steps
                .into_iter()
                .enumerate()
                .map(|(index, s)| ValveResult {
                    index,
                    seed: index as u64,
                    parameters: vec![],
                    steps: vec![s],
                    tracking: vec![],
                    disturbance: vec![],
                    reference_check: None,
                    failure: None,
                })
                .collect(),
        }
    }

    #[test]
    fn pass_rates_and_the_worst_valves_follow_the_limits() {
        let limits = PassLimits::default();
        let mut failed = step(0, 0.0, Some(0.1));
        failed.figures = None;
        failed.failure = Some("diverged".to_string());
        let r = results(vec![
            step(0, 5.0, Some(0.2)),  // passes
            step(0, 30.0, Some(0.2)), // overshoot 1.5 × the limit
            step(0, 5.0, None),       // never settles
            step(0, 10.0, Some(0.4)), // passes
            failed,
        ]);
        let s = summarize(&r, &limits, 10);
        let c = &s.controllers[0];
        assert_eq!(c.valves_passed, 2);
        assert_eq!(c.pass_rate, 0.4);
        let a = &c.amplitudes[0];
        assert_eq!((a.completed, a.failed, a.passed), (4, 1, 2));
        // Overshoot of the completed steps 5, 5, 10, 30: P50 = 5, max 30.
        let os = &a.percentiles[0];
        assert_eq!((os.p50, os.max), (Some(5.0), Some(30.0)));
        // Settling 0.2, 0.2, 0.4, ∞: P95 is ∞.
        assert_eq!(a.percentiles[2].p95, None);
        let order: Vec<usize> = s.worst.iter().map(|w| w.index).collect();
        assert_eq!(order, vec![4, 1, 2, 3, 0]);
        assert_eq!(s.worst[1].worst_metric, "overshoot_percent");
        assert!((s.worst[1].worst_ratio - 1.5).abs() < 1e-12);
        assert!(!s.verified());
    }
}
