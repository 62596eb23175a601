//! The run report: `report.json` with every figure of the run, SVG plots
//! (one per figure of the paper that the run reproduces), CSV traces of the
//! closed-loop tests, and `index.html` that shows them with the key tables.
//!
//! [`build`] turns a [`Run`] into the files in memory (pure and
//! deterministic: no timings, no dates); [`file_set`] hands them to the
//! output transaction ([`crate::output`]), which replaces the report
//! directory as a whole or not at all.

pub mod figures;
pub mod html;
mod page;
pub mod plot;
pub mod robustness;

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::antiwindup::{
    CandidateM, DesignLoopReport, LinearStep, RealizationFigures, Selection, StepFigures, StepRun,
    Trace, Verdict,
};
use crate::codegen::CostPerCall;
use crate::config::Config;
use crate::ident::{ArxCandidate, PemReport, ValidationReport};
use crate::lti::TransferFunction;
use crate::output::FileSet;
use crate::pipeline::{DataSource, Run, SilReport};
use crate::synth::weights::weight_state_space;
use crate::synth::{DcFloorOutcome, DkIteration, DkStage, LowFrequencyLimit, ReductionStep};
use crate::verify::VerifyReport;

use html::{FigureRef, IndexPage, Note, Section, Table};
use plot::{Figure, PlotError};

/// Why the report could not be made or written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error("report.json: {0}")]
    Json(String),
    #[error("index.html: {0}")]
    Html(String),
}

/// A file of the report, relative to the report directory.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportFile {
    pub path: PathBuf,
    pub contents: Vec<u8>,
}

#[derive(Debug, Clone, Serialize)]
pub struct DataSummary {
    pub source: DataSource,
    pub ts: f64,
    pub estimation_samples: usize,
    pub validation_samples: usize,
    pub u_unit: String,
    pub y_unit: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct Parameter {
    pub name: String,
    pub value: f64,
    pub std: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct IdentificationSummary {
    pub operating_point_u: f64,
    pub operating_point_y: f64,
    pub arx_structures: usize,
    pub arx_best: ArxCandidate,
    pub arx_ranking: Vec<ArxCandidate>,
    pub bj_orders: [usize; 4],
    pub bj_delay: usize,
    pub parameters: Vec<Parameter>,
    pub lambda: f64,
    pub pem: PemReport,
    pub validation: ValidationReport,
}

#[derive(Debug, Clone, Serialize)]
pub struct UncertaintySummary {
    pub g: TransferFunction,
    pub g_dc_gain: f64,
    pub w_m: TransferFunction,
    pub sigma_multiple: f64,
    pub worst_under_bound: f64,
    pub worst_over_bound: f64,
    pub scale_applied: f64,
    /// Per further record (other amplitudes of the embedded valve, or the
    /// records of `data` after the first): its deviation from G and how
    /// |W_M| covers it.
    pub coverage: Vec<CoverageRow>,
}

/// How |W_M| covers one record's deviation |Ĝ_a/G − 1| ([`crate::ident::coverage`]).
#[derive(Debug, Clone, Serialize)]
pub struct CoverageRow {
    pub label: String,
    pub samples: usize,
    /// The record's means of u (the controller's coordinates) and y: its
    /// operating point, next to the model's (u₀, y₀).
    pub mean_u: f64,
    pub mean_y: f64,
    /// RMS of u about its mean: the record's excitation amplitude.
    pub rms_u: f64,
    /// The band the record excites (rad/s); null if its input has no power.
    pub band_low: Option<f64>,
    pub band_high: Option<f64>,
    pub points_in_band: usize,
    pub points_covered: usize,
    pub fraction_covered: f64,
    pub peak_deviation: f64,
    /// max over the band of d_a/|W_M| (≤ 1: covered everywhere).
    pub worst_ratio: f64,
    pub worst_omega: f64,
}

impl CoverageRow {
    fn of(
        coverage: &crate::ident::coverage::Coverage,
        deviation: Option<&crate::ident::coverage::RecordDeviation>,
        record: Option<&crate::ident::CoverageRecord>,
    ) -> Self {
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let (samples, mean_u, mean_y, rms_u) =
            record.map_or((0, f64::NAN, f64::NAN, f64::NAN), |r| {
                let (u, y) = (&r.data.u, &r.data.y);
                let mu = mean(u);
                let rms = (u.iter().map(|v| (v - mu).powi(2)).sum::<f64>() / u.len().max(1) as f64)
                    .sqrt();
                (u.len(), mu, mean(y), rms)
            });
        let band = deviation.and_then(|d| d.band);
        CoverageRow {
            label: coverage.label.clone(),
            samples,
            mean_u,
            mean_y,
            rms_u,
            band_low: band.map(|b| b.low),
            band_high: band.map(|b| b.high),
            points_in_band: coverage.points_in_band,
            points_covered: coverage.points_covered,
            fraction_covered: coverage.fraction_covered,
            peak_deviation: coverage.peak_deviation,
            worst_ratio: coverage.worst_ratio,
            worst_omega: coverage.worst_omega,
        }
    }
}

/// One row of the D-K table; a failed iteration has null figures where its
/// steps did not run, its `status` is "failed" and `stage`/`cause` say why.
#[derive(Debug, Clone, Serialize)]
pub struct DkRow {
    pub iteration: usize,
    pub controller_order: Option<usize>,
    pub dscale_order: Option<usize>,
    pub gamma: Option<f64>,
    pub peak_mu: Option<f64>,
    pub peak_mu_lower: Option<f64>,
    pub peak_frequency: Option<f64>,
    pub robust_stability_peak: Option<f64>,
    pub nominal_performance_peak: Option<f64>,
    /// "completed" or "failed".
    pub status: &'static str,
    pub stage: Option<DkStage>,
    pub cause: Option<String>,
    /// Peak |S| and |T| of the loop on the μ grid.
    pub peak_sensitivity: Option<f64>,
    pub peak_complementary_sensitivity: Option<f64>,
    /// Whether the peak sits on the DC floor.
    pub on_floor: Option<bool>,
}

impl DkRow {
    fn of(it: &DkIteration) -> Self {
        let mu = it.completed();
        let failure = it.failure();
        DkRow {
            iteration: it.index,
            controller_order: it.controller_order,
            dscale_order: it.dscale_order,
            gamma: it.gamma,
            peak_mu: mu.map(|m| m.peak_mu),
            peak_mu_lower: mu.map(|m| m.peak_mu_lower),
            peak_frequency: mu.map(|m| m.peak_frequency),
            robust_stability_peak: mu.map(|m| m.robust_stability_peak),
            nominal_performance_peak: mu.map(|m| m.nominal_performance_peak),
            status: if mu.is_some() { "completed" } else { "failed" },
            stage: failure.map(|(stage, _)| stage),
            cause: failure.map(|(_, cause)| cause.to_string()),
            peak_sensitivity: mu.map(|m| m.peak_sensitivity),
            peak_complementary_sensitivity: mu.map(|m| m.peak_complementary_sensitivity),
            on_floor: mu.map(|m| m.on_floor),
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct SynthesisSummary {
    pub plant_order: usize,
    pub low_frequency_limit: Option<LowFrequencyLimit>,
    pub dk_table: Vec<DkRow>,
    /// The `iteration` (1-based, as in `dk_table`) whose controller is kept.
    pub best_iteration: usize,
    pub peak_mu: f64,
    pub certified_mu_bound: f64,
    pub robust_performance: bool,
    pub verdict: String,
    pub stop_reason: String,
    /// Which rule chose `best_iteration` ([`crate::synth::dk`] module docs).
    pub choice_reason: String,
    /// The DC floor of μ under integral action, or why there is none.
    pub dc_floor: DcFloorOutcome,
    /// Whether the best iteration's peak sits on the DC floor.
    pub chosen_on_floor: bool,
    pub hankel_singular_values: Vec<f64>,
    pub kept_slow_order: usize,
    pub reduction_table: Vec<ReductionStep>,
    pub reduced_order: usize,
    pub reduced_peak_mu: f64,
    pub reduced_certified_mu_bound: f64,
    pub reduction_error_bound: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct AntiWindupSummary {
    pub choice: String,
    pub table_full_order: Vec<CandidateM>,
    pub table_reduced: Vec<CandidateM>,
    /// How M was chosen (on the reduced, discrete controller) and, if the
    /// plain controller ships, why.
    pub selection: Selection,
    pub selection_summary: String,
}

/// How much one controller's u saturated on one step.
#[derive(Debug, Clone, Serialize)]
pub struct SaturationRow {
    /// Fraction of samples with u beyond its limits.
    pub fraction: f64,
    /// Time with u beyond its limits (s).
    pub time: f64,
    /// max |u| before the limits.
    pub peak_abs_u: f64,
}

impl SaturationRow {
    fn of(run: &StepRun) -> Self {
        SaturationRow {
            fraction: run.saturated_fraction,
            time: run.saturated_time,
            peak_abs_u: run.peak_abs_u,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct StepRow {
    pub amplitude_mm: f64,
    pub plain: StepFigures,
    pub plain_saturated_fraction: f64,
    pub plain_saturation: SaturationRow,
    pub anti_windup: StepFigures,
    pub anti_windup_saturated_fraction: f64,
    pub anti_windup_saturation: SaturationRow,
}

#[derive(Debug, Clone, Serialize)]
pub struct RandomRow {
    pub controller: String,
    pub rms_error: f64,
    pub max_abs_error: f64,
    pub saturated_fraction: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct EvaluationSummary {
    /// The plant every closed-loop test (and the software-in-the-loop run)
    /// used.
    pub plant: String,
    /// How the tests on the identified model were set (none on the valve).
    pub model_plan: Option<crate::antiwindup::ModelTestPlan>,
    pub steps: Vec<StepRow>,
    /// The steps on members of the uncertainty set (model tests only).
    pub perturbed: Vec<crate::antiwindup::PerturbedRun>,
    pub random: Vec<RandomRow>,
    /// Unit-step figures of the linear design loop K·G.
    pub design_loop: DesignLoopReport,
    /// The verdict on the paper's anti-windup claims, with its numbers…
    pub verdict: Verdict,
    /// …and as a sentence.
    pub verdict_statement: String,
    pub paper_claims_hold: bool,
    /// Whether the paper's claims were judged (only on the embedded valve).
    pub paper_claims_judged: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct CodeSummary {
    pub st_file: String,
    pub xml_file: String,
    pub order: usize,
    pub cost: CostPerCall,
    pub realizations: Vec<RealizationFigures>,
    pub verification: VerifyReport,
    pub software_in_the_loop: SilReport,
    /// The block's reference prefilter (`[codegen.prefilter]`), absent
    /// when it is off.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prefilter: Option<crate::codegen::DiscretePrefilter>,
}

/// Everything `report.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    pub muplc_version: String,
    pub name: String,
    pub config_hash: String,
    pub data: DataSummary,
    pub identification: IdentificationSummary,
    pub uncertainty: UncertaintySummary,
    pub synthesis: SynthesisSummary,
    pub antiwindup: AntiWindupSummary,
    pub evaluation: EvaluationSummary,
    /// The design check of the shipped controller (every figure, check and
    /// curve).
    pub design_check: crate::design_check::DesignCheckReport,
    pub code: CodeSummary,
}

/// The summary of a run.
pub fn summarize(config: &Config, run: &Run) -> RunReport {
    let model = &run.identification.model;
    let unc = &run.identification.uncertain;
    let dk = &run.synthesis.dk;
    let reduced = &run.synthesis.reduced;
    let (nb, nc, nd, nf) = model.bj.orders();
    RunReport {
        muplc_version: env!("CARGO_PKG_VERSION").to_string(),
        name: config.name.clone(),
        config_hash: config.hash(),
        data: DataSummary {
            source: run.data.source.clone(),
            ts: run.data.estimation.ts,
            estimation_samples: run.data.estimation.len(),
            validation_samples: run.data.validation.len(),
            u_unit: run.data.estimation.u_unit.clone(),
            y_unit: run.data.estimation.y_unit.clone(),
        },
        identification: IdentificationSummary {
            operating_point_u: model.operating_point.u,
            operating_point_y: model.operating_point.y,
            arx_structures: model.arx_structures,
            arx_best: model.arx_ranking.first().copied().unwrap_or(ArxCandidate {
                na: 0,
                nb: 0,
                nk: 0,
                aic: f64::NAN,
                loss: f64::NAN,
            }),
            arx_ranking: model.arx_ranking.iter().take(10).copied().collect(),
            bj_orders: [nb, nc, nd, nf],
            bj_delay: model.bj.nk,
            parameters: model
                .parameter_names
                .iter()
                .zip(&model.parameters)
                .zip(&model.parameter_std)
                .map(|((name, &value), &std)| Parameter {
                    name: name.clone(),
                    value,
                    std,
                })
                .collect(),
            lambda: model.lambda,
            pem: model.pem.clone(),
            validation: model.validation.clone(),
        },
        uncertainty: UncertaintySummary {
            g: unc.g.clone(),
            g_dc_gain: unc.g.dc_gain(),
            w_m: unc.w_m.clone(),
            sigma_multiple: unc.sigma_multiple,
            worst_under_bound: unc.worst_under_bound,
            worst_over_bound: unc.worst_over_bound,
            scale_applied: unc.scale_applied,
            coverage: unc
                .coverage
                .iter()
                .map(|c| {
                    let find = |label: &str| label == c.label;
                    CoverageRow::of(
                        c,
                        unc.deviations.iter().find(|d| find(&d.label)),
                        run.data.uncertainty_records.iter().find(|r| find(&r.label)),
                    )
                })
                .collect(),
        },
        synthesis: SynthesisSummary {
            plant_order: run.synthesis.plant.p.order(),
            low_frequency_limit: dk.low_frequency_limit,
            dk_table: dk.iterations.iter().map(DkRow::of).collect(),
            best_iteration: dk.best + 1,
            peak_mu: dk.peak_mu,
            certified_mu_bound: dk.certified_mu_bound,
            robust_performance: dk.robust_performance,
            verdict: dk.verdict.clone(),
            stop_reason: dk.stop_reason.clone(),
            choice_reason: dk.choice_reason.clone(),
            dc_floor: dk.dc_floor.clone(),
            chosen_on_floor: dk.chosen_on_floor,
            hankel_singular_values: reduced.hankel_singular_values.clone(),
            kept_slow_order: reduced.kept_order,
            reduction_table: reduced.order_table.clone(),
            reduced_order: reduced.order,
            reduced_peak_mu: reduced.peak_mu,
            reduced_certified_mu_bound: reduced.certified_mu_bound,
            reduction_error_bound: reduced.error_bound,
        },
        antiwindup: AntiWindupSummary {
            choice: run.antiwindup.reduced.choice.clone(),
            table_full_order: run.antiwindup.full.table.clone(),
            table_reduced: run.antiwindup.reduced.table.clone(),
            selection: run.antiwindup.selection.clone(),
            selection_summary: run.antiwindup.selection.summary(),
        },
        evaluation: EvaluationSummary {
            plant: run.antiwindup.evaluation.plant.label().to_string(),
            model_plan: match &run.antiwindup.evaluation.plant {
                crate::antiwindup::TestPlant::IdentifiedModel { plan, .. } => {
                    Some((**plan).clone())
                }
                crate::antiwindup::TestPlant::EmbeddedValve => None,
            },
            perturbed: run.antiwindup.evaluation.perturbed.clone(),
            steps: run
                .antiwindup
                .evaluation
                .steps
                .iter()
                .map(|s| StepRow {
                    amplitude_mm: s.amplitude_mm,
                    plain: s.plain.figures.clone(),
                    plain_saturated_fraction: s.plain.saturated_fraction,
                    plain_saturation: SaturationRow::of(&s.plain),
                    anti_windup: s.anti_windup.figures.clone(),
                    anti_windup_saturated_fraction: s.anti_windup.saturated_fraction,
                    anti_windup_saturation: SaturationRow::of(&s.anti_windup),
                })
                .collect(),
            random: [
                ("plain", &run.antiwindup.evaluation.random_plain),
                ("anti-windup", &run.antiwindup.evaluation.random_anti_windup),
            ]
            .into_iter()
            .map(|(name, r)| RandomRow {
                controller: name.to_string(),
                rms_error: r.rms_error,
                max_abs_error: r.max_abs_error,
                saturated_fraction: r.saturated_fraction,
            })
            .collect(),
            design_loop: run.antiwindup.design_loop.clone(),
            verdict: run.antiwindup.verdict.clone(),
            verdict_statement: run.antiwindup.verdict.statement(),
            paper_claims_hold: run.antiwindup.verdict.paper_claims_hold(),
            paper_claims_judged: run.antiwindup.verdict.judges_the_paper(),
        },
        design_check: run.design.clone(),
        code: CodeSummary {
            st_file: run.code.generated.st_file_name.clone(),
            xml_file: run.code.generated.xml_file_name.clone(),
            order: run.antiwindup.discrete.order(),
            cost: run.code.generated.cost,
            realizations: run.antiwindup.realizations.clone(),
            verification: run.verification.equivalence.clone(),
            software_in_the_loop: run.verification.sil.clone(),
            prefilter: config
                .codegen
                .prefilter
                .discretize(config.simulation.ts)
                .ok()
                .flatten(),
        },
    }
}

/// The figures of a run with their file names and captions.
pub fn run_figures(config: &Config, run: &Run) -> Vec<(&'static str, String, Figure)> {
    let unc = &run.identification.uncertain;
    let s = &run.synthesis;
    let omegas = &s.dk.omegas;
    let signals = signals(run);
    let mut out = vec![
        (
            "identification_data.svg",
            "Identification data set (paper Fig. 3)".to_string(),
            figures::identification_data(&run.data.estimation, &signals),
        ),
        (
            "model_vs_validation.svg",
            "Box–Jenkins model against the validation data (paper Fig. 4)".to_string(),
            figures::model_vs_validation(
                &run.data.validation,
                &run.identification.model,
                &signals,
            ),
        ),
        (
            "residual_tests.svg",
            "Residual tests with 99 % bounds (paper Fig. 5)".to_string(),
            figures::residual_tests(&run.identification.model.validation),
        ),
        (
            "plant_bode.svg",
            "Bode diagram of G with σ bands (paper Fig. 6)".to_string(),
            figures::plant_bode(unc, &signals),
        ),
        (
            "weight_fit.svg",
            "W_M over the multiplicative bound (paper Fig. 7)".to_string(),
            figures::weight_fit(unc),
        ),
        (
            "mu.svg",
            "μ over frequency per D-K iteration (Table 1)".to_string(),
            figures::mu_per_iteration(&s.dk.iterations),
        ),
        (
            "controller_gain.svg",
            "Gain of the μ-controller, full and reduced (paper Fig. 9)".to_string(),
            figures::controller_gain(&s.dk.controller.k, &s.reduced.k, omegas, &signals),
        ),
        (
            "hankel_singular_values.svg",
            "Hankel singular values of the μ-controller".to_string(),
            figures::hankel_singular_values(&s.reduced.hankel_singular_values, s.reduced.order),
        ),
        (
            "step_responses.svg",
            "Nonlinear step responses and control actions, plain and anti-windup (paper Figs. 12, 14, 15)"
                .to_string(),
            figures::step_responses(&run.antiwindup.evaluation, &signals),
        ),
        (
            "random_reference.svg",
            "Band-limited random reference (paper Fig. 13)".to_string(),
            figures::random_reference(&run.antiwindup.evaluation, &signals),
        ),
        (
            "design_check.svg",
            "Design check: |S|, |T|, |W_M T| against their limits, and the Nyquist curve".to_string(),
            figures::design_check_loop(&run.design, &config.design_check),
        ),
    ];
    if let (Ok(w_e), Ok(w_u)) = (
        weight_state_space("weights.performance", &config.weights.performance),
        weight_state_space("weights.control", &config.weights.control),
    ) {
        out.insert(
            7,
            (
                "sensitivities.svg",
                "S and KS against the inverse weights, nominal and perturbed (paper Figs. 10, 11)"
                    .to_string(),
                figures::sensitivities(
                    &s.g,
                    &s.w_m,
                    &s.reduced.k,
                    (&w_e, &w_u),
                    omegas,
                    8,
                    &signals,
                ),
            ),
        );
    }
    out
}

/// The signals of the run's figures: the embedded valve's, or the
/// measured data's in their units.
pub fn signals(run: &Run) -> figures::Signals {
    match run.data.source {
        DataSource::EmbeddedPlant => figures::Signals::valve(),
        DataSource::Measured { .. } => {
            figures::Signals::measured(crate::dataset::Units::of(&run.data.estimation))
        }
    }
}

fn trace_csv(trace: &Trace) -> Vec<u8> {
    let mut text = String::from("t,r,y,u,u_sat\n");
    for k in 0..trace.t.len() {
        text.push_str(&format!(
            "{},{},{},{},{}\n",
            trace.t[k], trace.r[k], trace.y[k], trace.u[k], trace.u_sat[k]
        ));
    }
    text.into_bytes()
}

fn file_safe(label: &str) -> String {
    let mut out = String::new();
    for c in label.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    out.trim_matches('_').to_string()
}

fn f(value: f64, digits: usize) -> String {
    format!("{value:.digits$}")
}

/// All files of the report of `run`, in memory.
pub fn build(config: &Config, run: &Run) -> Result<Vec<ReportFile>, ReportError> {
    build_with_campaign(config, run, None)
}

/// A robustness campaign that `muplc run` ran (`[robustness] in_run`): its
/// summary, results and the command that re-runs one valve.
pub struct RunCampaign<'a> {
    pub summary: &'a crate::robustness::RobustnessSummary,
    pub results: &'a crate::robustness::CampaignResults,
    pub reproduce: &'a str,
}

/// [`build`], with the campaign's files under `robustness/` and its
/// section and notes in index.html when `campaign` is given; report.json
/// and every other file are the same as without it.
pub fn build_with_campaign(
    config: &Config,
    run: &Run,
    campaign: Option<RunCampaign<'_>>,
) -> Result<Vec<ReportFile>, ReportError> {
    let report = summarize(config, run);
    let mut files = Vec::new();
    let json =
        serde_json::to_string_pretty(&report).map_err(|e| ReportError::Json(e.to_string()))?;
    files.push(ReportFile {
        path: PathBuf::from("report.json"),
        contents: json.into_bytes(),
    });
    let mut listed = Vec::new();
    for (name, caption, figure) in run_figures(config, run) {
        let path = format!("figures/{name}");
        files.push(ReportFile {
            path: PathBuf::from(&path),
            contents: plot::render_svg(&figure)?.into_bytes(),
        });
        listed.push((path, caption));
    }
    for trace in run.antiwindup.evaluation.traces() {
        files.push(ReportFile {
            path: PathBuf::from(format!("traces/{}.csv", file_safe(&trace.label))),
            contents: trace_csv(trace),
        });
    }
    let mut page = page::index_page(&report, &listed);
    if let Some(c) = campaign {
        let (campaign_files, section) =
            robustness::files_and_section(c.summary, c.results, c.reproduce, "robustness/")?;
        files.extend(campaign_files);
        page.notes.push(robustness::pass_note(c.summary));
        page.notes.push(robustness::reference_note(c.summary));
        page.sections.push(section);
    }
    let html = page.html().map_err(|e| ReportError::Html(e.to_string()))?;
    files.push(ReportFile {
        path: PathBuf::from("index.html"),
        contents: html.into_bytes(),
    });
    Ok(files)
}

/// The report as the output set of `dir` for run `run` (the config hash),
/// for [`crate::output::Claim::commit`], which replaces the directory as a
/// whole or leaves it as it was.
pub fn file_set(dir: &Path, run: &str, files: Vec<ReportFile>) -> FileSet {
    FileSet::new(
        dir,
        run,
        files.into_iter().map(|f| (f.path, f.contents)).collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_names_from_labels() {
        assert_eq!(file_safe("plain, step 2.5 mm"), "plain_step_2_5_mm");
        assert_eq!(file_safe("anti-windup, random"), "anti_windup_random");
    }

    #[test]
    fn the_file_set_holds_every_report_file_under_its_path() {
        let files = vec![
            ReportFile {
                path: PathBuf::from("report.json"),
                contents: b"{}".to_vec(),
            },
            ReportFile {
                path: PathBuf::from("figures/mu.svg"),
                contents: b"<svg/>".to_vec(),
            },
        ];
        let set = file_set(Path::new("muplc-out/x"), "hash", files);
        assert_eq!(set.dir, PathBuf::from("muplc-out/x"));
        assert_eq!(set.run, "hash");
        assert_eq!(
            set.files[1],
            (PathBuf::from("figures/mu.svg"), b"<svg/>".to_vec())
        );
    }
}
