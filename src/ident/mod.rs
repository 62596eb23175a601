//! System identification: the paper's §2 from data to an uncertain model.
//!
//! [`identify`] runs, on an estimation and a validation [`Dataset`]:
//!
//! 1. **Preprocessing** ([`preprocess`]): checks (finite samples, equal sample
//!    times, length against the parameter count, persistence of excitation)
//!    and removal of the operating point taken from the estimation data.
//! 2. **ARX search** ([`arx`]): least squares by QR for every structure of the
//!    grid (default 1000: the paper's "1000 autoregressive models"), ranked by
//!    Akaike's criterion N ln V + 2d.
//! 3. **Box–Jenkins PEM** ([`box_jenkins`]): y = (B/F)q^{−nk}u + (C/D)e by
//!    Levenberg–Marquardt on the prediction errors. The paper's eq. (5) start
//!    F := A, D := A, B := B, C := 1 ([`start`]) takes (A, B) from an ARX model
//!    **re-estimated at the Box–Jenkins orders** (na = nf, nb = nb; na = nd
//!    for D when nd ≠ nf) with the Akaike-best ARX's delay nk, because the
//!    Akaike-best orders need not equal the BJ orders (both are reported).
//!    By default (`start = "best"`) the search also runs from a staged start
//!    (output-error B/F, then a Hannan–Rissanen noise model) and the lower
//!    final cost wins; `start = "paper"` runs the paper's start alone.
//!    With `bj.nk` unset, the delay is the Akaike-best ARX's and its
//!    neighbours (`bj.delay_search_width`, default ±1, never below the ARX
//!    grid's smallest delay); the lowest final cost
//!    among the converged candidates wins (among all if none converged), and
//!    every candidate is reported.
//!    The cost leaves out the first max(nc+nf, nd+nf, nd+nk+nb−1) prediction
//!    errors, which the zero initial conditions dominate (conditional least
//!    squares); the validation residual tests leave them out too.
//! 4. **Covariance** ([`covariance`]): C_θ = λ̂ (Σψψᵀ)⁻¹, λ̂ = (1/N)Σε² over
//!    the N samples in the cost.
//! 5. **Validation** ([`validation`]): NRMSE fits (and the paper's eq. 6 as
//!    printed, a variance ratio), simulation and one-step prediction,
//!    residual whiteness and input independence at the paper's 99 %.
//!
//! A PEM that stops without converging is, by default
//! (`pem.require_convergence = true`), the error
//! [`IdentError::PemNotConverged`] holding the complete best-iterate model;
//! with `require_convergence = false` the model is returned with
//! `pem.converged == false` and the verdict says so.
//!
//! [`frequency`] gives |G(e^{jωTs})| with σ_|G| by the delta method;
//! [`weight`] the bound ℓ = 3σ_|G|/|G| of the paper's eq. (7)
//! ([`weight::frequency_uncertainty`]) and a discrete, stable,
//! minimum-phase W_M that covers it ([`uncertainty_model`], fitted by the
//! shared magnitude-fit kernel on the Tustin-warped grid).
//!
//! # References
//! - \[Ljung99\] L. Ljung, *System Identification: Theory for the User*, 2nd ed., 1999:
//!   §4.2 (model structures), §7.3 (PEM), §9.3 (covariance), §10.2–10.3
//!   (Gauss–Newton), §16.4 (AIC), §16.6 (residual tests).
//! - \[SS89\] T. Söderström, P. Stoica, *System Identification*, 1989.
//! - \[Pintelon12\] R. Pintelon, J. Schoukens, *System Identification: A Frequency Domain Approach*, 2nd ed.
//! - The paper: Kralev, Mitov, Slavov (2021), eqs. (4)–(8).

pub mod artefacts;
pub mod arx;
pub mod box_jenkins;
pub mod covariance;
pub mod coverage;
pub mod frequency;
pub mod options;
pub mod polynomial;
pub mod preprocess;
pub mod spectral;
pub mod start;
pub mod statistics;
pub mod validation;
pub mod weight;

#[cfg(test)]
mod test_support;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

pub use artefacts::{ArtefactReport, ArtefactRule};
pub use arx::{ArxCandidate, ArxModel};
pub use box_jenkins::{BoxJenkins, PemReport, StopReason};
pub use coverage::{Coverage, CoverageRecord, RecordDeviation};
pub use options::{
    ArxGrid, BjOrders, IdentOptions, OffsetRemoval, OptionFault, OptionsError, PemOptions,
    UncertaintyOptions, UncertaintySource,
};
pub use preprocess::Role;
pub use spectral::ExcitedBand;
pub use start::{PaperStart, StagedStart};
pub use validation::ValidationReport;
pub use weight::{ModelEvidence, UncertainModel, uncertainty_model};

use crate::dataset::Dataset;

/// Relative mismatch allowed between the sample times of the two data sets.
const SAMPLE_TIME_TOLERANCE: f64 = 1e-9;

/// What went wrong in identification.
#[derive(Debug, thiserror::Error)]
pub enum IdentError {
    #[error("{role}: sample time must be finite and positive, got {ts}")]
    BadSampleTime { role: Role, ts: f64 },
    #[error(
        "the data sets have different sample times: estimation {estimation} s, validation {validation} s"
    )]
    SampleTimeMismatch { estimation: f64, validation: f64 },
    #[error("{role}: u has {u} samples but y has {y}")]
    LengthMismatch { role: Role, u: usize, y: usize },
    #[error("{role}: sample {index} of `{signal}` is not finite ({value})")]
    NotFinite {
        role: Role,
        signal: &'static str,
        index: usize,
        value: f64,
    },
    #[error(
        "{role}: {samples} samples are too few for {parameters} parameters (at least {required} needed)"
    )]
    TooShort {
        role: Role,
        samples: usize,
        required: usize,
        parameters: usize,
    },
    #[error("the input is constant after offset removal: it excites nothing")]
    ConstantInput,
    #[error(
        "the input is persistently exciting of order {found} only; order {required} is needed for the model orders"
    )]
    NotPersistentlyExciting { required: usize, found: usize },
    #[error("`{name}` must be at least 1")]
    ZeroOrder { name: &'static str },
    #[error("`{name}` is an empty range {lo}..={hi}")]
    EmptyRange {
        name: &'static str,
        lo: usize,
        hi: usize,
    },
    #[error("`{name}`: {reason}")]
    BadOption { name: &'static str, reason: String },
    #[error(transparent)]
    Options(#[from] OptionsError),
    #[error("θ has {got} entries but the model structure has {expected} parameters")]
    ParameterCount { expected: usize, got: usize },
    #[error("polynomial {name} must be monic (leading coefficient 1)")]
    NotMonic { name: &'static str },
    #[error(
        "the model has non-finite coefficients or gives non-finite prediction errors on the data"
    )]
    NonFiniteModel,
    #[error("ARX({na}, {nb}, {nk}) has collinear regressors on these data")]
    RankDeficient { na: usize, nb: usize, nk: usize },
    #[error(
        "none of the {structures} ARX structures could be fitted (all regressors collinear): the data do not excite the structures of `identification.arx` (an input that barely moves, or a constant output); check the record, or lower `identification.arx.na` / `nb`"
    )]
    NoArxStructure { structures: usize },
    #[error(
        "the information matrix Σψψᵀ has rank {rank} < {parameters}: the parameters are not identifiable from these data (over-parameterized model?)"
    )]
    SingularInformation { rank: usize, parameters: usize },
    #[error("|G| is zero at ω = {omega} rad/s: the multiplicative bound σ/|G| is infinite there")]
    ZeroGain { omega: f64 },
    #[error(
        "the identified model has artefacts the data do not support: {found} (the excited band ends at {band_top:.1} rad/s); end the sweep above them (`experiment.chirp_end_hz`), lower the plant orders (`identification.bj.nb`, `nf`), or accept them with `identification.artefacts = \"keep\"`"
    )]
    ModelArtefacts { found: String, band_top: f64 },
    #[error("the uncertainty weight W_M does not cover the bound: {reason}")]
    WeightDoesNotCover { reason: String },
    #[error(transparent)]
    Lti(#[from] crate::lti::LtiError),
    #[error(transparent)]
    Polynomial(#[from] polynomial::PolynomialError),
    #[error(
        "the prediction-error minimization did not converge ({}) after {} iterations (best cost {:.6e}); allow more iterations with `identification.pem.max_iterations` (now {}), loosen `identification.pem.cost_tolerance`, lower the orders of `identification.bj`, or use the best iterate with `identification.pem.require_convergence = false`",
        .best.pem.stop_reason, .best.pem.iterations, .best.pem.final_cost, .best.pem.iterations
    )]
    PemNotConverged { best: Box<IdentifiedModel> },
}

/// The operating point removed from the data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OperatingPoint {
    pub u: f64,
    pub y: f64,
}

/// Which start model the Box–Jenkins search used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum StartStrategy {
    /// Only the paper's eq. (5) start.
    Paper,
    /// Only the staged start (output error, then Hannan–Rissanen noise model).
    Staged,
    /// Both; the lower final cost wins.
    #[default]
    Best,
}

/// The starts of the Box–Jenkins search and what became of them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BjStart {
    /// The paper's eq. (5) start.
    pub paper: PaperStart,
    /// Final cost of the search from the paper's start, if it was run.
    pub paper_final_cost: Option<f64>,
    /// The staged start, if it was built.
    pub staged: Option<StagedStart>,
    /// Final cost of the search from the staged start, if it was run.
    pub staged_final_cost: Option<f64>,
    /// Why the staged start or its search failed, if it did.
    pub staged_error: Option<String>,
    /// The start whose search gave the returned model.
    pub chosen: StartStrategy,
}

/// One input delay tried for the Box–Jenkins model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DelayCandidate {
    pub nk: usize,
    /// Final prediction-error cost, if the estimation ran.
    pub final_cost: Option<f64>,
    /// Whether its minimization converged.
    pub converged: bool,
    /// Why it failed, if it did.
    pub error: Option<String>,
}

/// Everything [`identify`] produces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdentifiedModel {
    /// Sample time in seconds.
    pub ts: f64,
    /// The operating point subtracted from u and y.
    pub operating_point: OperatingPoint,
    /// Order up to which the estimation input was found persistently exciting
    /// (checked up to the order the model needs).
    pub excitation_order: usize,
    /// The best ARX structures by AIC, best first.
    pub arx_ranking: Vec<ArxCandidate>,
    /// Number of ARX structures fitted.
    pub arx_structures: usize,
    /// The Akaike-best ARX model.
    pub arx_best: ArxModel,
    /// The input delays tried for the Box–Jenkins model and their costs.
    pub delay_candidates: Vec<DelayCandidate>,
    /// The Box–Jenkins start of the chosen delay.
    pub bj_start: BjStart,
    /// The estimated Box–Jenkins model.
    pub bj: BoxJenkins,
    /// Names of the entries of θ (`b0`, …, `c1`, …, `d1`, …, `f1`, …).
    pub parameter_names: Vec<String>,
    /// θ̂ = (b, c, d, f).
    pub parameters: Vec<f64>,
    /// C_θ.
    pub covariance: DMatrix<f64>,
    /// σ of each parameter, √diag C_θ.
    pub parameter_std: Vec<f64>,
    /// λ̂ = (1/N)Σε² on the estimation data.
    pub lambda: f64,
    /// The minimization report.
    pub pem: PemReport,
    /// Fits and residual tests.
    pub validation: ValidationReport,
}

impl IdentifiedModel {
    /// The plant G(z) = B(z⁻¹)z^{−nk}/F(z⁻¹), discrete with this sample time.
    pub fn plant_tf(&self) -> Result<crate::lti::TransferFunction, IdentError> {
        Ok(crate::lti::TransferFunction::from_z_inverse(
            &self.bj.b_with_delay(),
            &self.bj.f,
            self.ts,
        )?)
    }

    /// The noise model H(z) = C(z⁻¹)/D(z⁻¹), discrete with this sample time.
    pub fn noise_tf(&self) -> Result<crate::lti::TransferFunction, IdentError> {
        Ok(crate::lti::TransferFunction::from_z_inverse(
            &self.bj.c, &self.bj.d, self.ts,
        )?)
    }
}

/// Identifies a Box–Jenkins model with its covariance from `estimation` and
/// validates it on `validation` (module doc for the steps). The options are
/// checked first ([`IdentOptions::validate`]), W_M's included, so that a
/// setting the later stages would refuse fails before the search.
pub fn identify(
    estimation: &Dataset,
    validation: &Dataset,
    options: &IdentOptions,
) -> Result<IdentifiedModel, IdentError> {
    identify_reporting(estimation, validation, options, &mut |_| {})
}

/// How far [`identify_reporting`] has come: the Box–Jenkins estimates of
/// the candidate delays (each from one or two starts) are what takes time
/// on a long record; the ARX search before them is one QR factorization.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FitProgress {
    /// Candidate delays estimated so far.
    pub done: usize,
    /// Candidate delays in all.
    pub total: usize,
    /// The delay just estimated (the first candidate when `done == 0`).
    pub nk: usize,
}

/// [`identify`], telling `on_fit` when the Box–Jenkins estimates begin
/// (`done == 0`) and as each candidate delay's ends, so that a caller can
/// show progress.
pub fn identify_reporting(
    estimation: &Dataset,
    validation: &Dataset,
    options: &IdentOptions,
    on_fit: &mut dyn FnMut(FitProgress),
) -> Result<IdentifiedModel, IdentError> {
    options.validate()?;
    preprocess::check(estimation, Role::Estimation)?;
    preprocess::check(validation, Role::Validation)?;
    if (estimation.ts - validation.ts).abs() > SAMPLE_TIME_TOLERANCE * estimation.ts {
        return Err(IdentError::SampleTimeMismatch {
            estimation: estimation.ts,
            validation: validation.ts,
        });
    }
    let offsets = preprocess::offsets(estimation, options.offset)?;
    let est = preprocess::remove_offsets(estimation, offsets);
    let val = preprocess::remove_offsets(validation, offsets);
    let bj = options.bj;
    let parameters = bj.nb + bj.nc + bj.nd + bj.nf;
    preprocess::check_length(Role::Estimation, est.u.len(), 0, parameters)?;
    preprocess::check_length(Role::Validation, val.u.len(), options.residual_lags, 1)?;
    let required_excitation = options.arx.nb.1.max(bj.nb + bj.nf);
    preprocess::check_excitation(&est.u, required_excitation)?;

    let search = arx::arx_search(&est.u, &est.y, &options.arx)?;
    let delays: Vec<usize> = match bj.nk {
        Some(nk) => vec![nk],
        None => {
            // The neighbours stay inside the ARX grid's delays: its smallest
            // nk states what the sampling allows (≥ 1 when y[k] is read
            // before u[k] is applied).
            let nk = search.best.nk;
            let lowest = nk
                .saturating_sub(bj.delay_search_width)
                .max(options.arx.nk.0);
            (lowest..=nk + bj.delay_search_width).collect()
        }
    };
    let fits = estimate_delays(&est.u, &est.y, &bj, &delays, options, on_fit);
    let mut delay_candidates = Vec::with_capacity(delays.len());
    let mut best: Option<(box_jenkins::PemEstimate, BjStart)> = None;
    let mut first_error = None;
    for (&nk, fit) in delays.iter().zip(fits) {
        match fit {
            Ok((fit, start)) => {
                delay_candidates.push(DelayCandidate {
                    nk,
                    final_cost: Some(fit.report.final_cost),
                    converged: fit.report.converged,
                    error: None,
                });
                // A converged candidate beats an unconverged one; among equals
                // the lower cost wins.
                let key = |f: &box_jenkins::PemEstimate| (!f.report.converged, f.report.final_cost);
                if best.as_ref().is_none_or(|(b, _)| {
                    key(&fit).partial_cmp(&key(b)) == Some(std::cmp::Ordering::Less)
                }) {
                    best = Some((fit, start));
                }
            }
            Err(e) => {
                delay_candidates.push(DelayCandidate {
                    nk,
                    final_cost: None,
                    converged: false,
                    error: Some(e.to_string()),
                });
                first_error.get_or_insert(e);
            }
        }
    }
    let (fit, start) = match (best, first_error) {
        (Some(best), _) => best,
        (None, Some(e)) => return Err(e),
        (None, None) => {
            return Err(IdentError::BadOption {
                name: "bj.nk",
                reason: "no input delay to estimate".to_string(),
            });
        }
    };
    // The choice prefers a converged delay; say so where a non-converged
    // one had the lower cost, with the key that changes it.
    let delay_note = delay_candidates
        .iter()
        .filter(|c| !c.converged && c.nk != fit.model.nk)
        .filter_map(|c| c.final_cost.map(|cost| (c.nk, cost)))
        .filter(|&(_, cost)| cost < fit.report.final_cost)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(nk, cost)| {
            format!(
                "the delay search kept nk = {} (converged, cost {:.6e}) over nk = {nk}, whose \
                 cost {cost:.6e} is lower but whose minimization did not converge; to use it, \
                 set `identification.bj.nk = {nk}` with more `identification.pem.max_iterations`",
                fit.model.nk, fit.report.final_cost
            )
        });
    let model = fit.model;

    let validation_residuals = model.prediction_errors(&val.u, &val.y);
    let report = validation::report(
        &validation::ValidationInputs {
            estimation_u: &est.u,
            estimation_y: &est.y,
            estimation_simulated: &model.simulate(&est.u),
            estimation_residuals: &fit.residuals,
            validation_u: &val.u,
            validation_y: &val.y,
            validation_simulated: &model.simulate(&val.u),
            validation_simulated_own_mean: &model.simulate(&preprocess::demeaned(&val.u)),
            validation_residuals: &validation_residuals,
            transient_samples: fit.transient_samples,
        },
        options.residual_lags,
        options.confidence,
    );
    let mut validation_report = report;
    if let Some(note) = delay_note {
        validation_report.verdict = format!("{}; {note}", validation_report.verdict);
    }
    if !fit.report.converged {
        validation_report.verdict = format!(
            "the PEM did NOT converge ({}), so these are the figures of its best iterate; {}",
            fit.report.stop_reason, validation_report.verdict
        );
    }
    let identified = IdentifiedModel {
        ts: estimation.ts,
        operating_point: OperatingPoint {
            u: offsets.0,
            y: offsets.1,
        },
        excitation_order: required_excitation,
        arx_ranking: search.ranking,
        arx_structures: search.structures,
        arx_best: search.best,
        delay_candidates,
        bj_start: start,
        parameter_names: model.parameter_names(),
        parameters: model.parameters(),
        bj: model,
        covariance: fit.covariance.covariance,
        parameter_std: fit.covariance.std,
        lambda: fit.covariance.lambda,
        pem: fit.report,
        validation: validation_report,
    };
    if !identified.pem.converged && options.pem.require_convergence {
        return Err(IdentError::PemNotConverged {
            best: Box::new(identified),
        });
    }
    Ok(identified)
}

/// The Box–Jenkins estimate of every candidate delay, in the order of
/// `delays`. The candidates are independent minimizations on the same
/// record, so they run on up to as many threads as the machine has cores;
/// each result depends only on its delay, so the outcome does not depend
/// on the thread count. `on_fit` hears, on the caller's thread, of each
/// candidate as it ends (in the order they end).
fn estimate_delays(
    u: &[f64],
    y: &[f64],
    orders: &BjOrders,
    delays: &[usize],
    options: &IdentOptions,
    on_fit: &mut dyn FnMut(FitProgress),
) -> Vec<Result<(box_jenkins::PemEstimate, BjStart), IdentError>> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let total = delays.len();
    let threads = std::thread::available_parallelism()
        .map_or(1, usize::from)
        .min(total)
        .max(1);
    let next = AtomicUsize::new(0);
    let mut results: Vec<Option<_>> = (0..total).map(|_| None).collect();
    std::thread::scope(|scope| {
        let (send, receive) = std::sync::mpsc::channel();
        for _ in 0..threads {
            let send = send.clone();
            let next = &next;
            scope.spawn(move || {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&nk) = delays.get(k) else { break };
                    let fit = estimate_from_starts(u, y, orders, nk, options);
                    if send.send((k, fit)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(send);
        on_fit(FitProgress {
            done: 0,
            total,
            nk: delays.first().copied().unwrap_or(0),
        });
        for (done, (k, fit)) in receive.iter().enumerate() {
            results[k] = Some(fit);
            on_fit(FitProgress {
                done: done + 1,
                total,
                nk: delays[k],
            });
        }
    });
    results
        .into_iter()
        .zip(delays)
        .map(|(fit, &nk)| {
            // A worker that panicked (a defect) left its slot empty; the
            // scope has re-raised the panic before this point, so this is
            // unreachable, but an error is the safe answer.
            fit.unwrap_or_else(|| {
                Err(IdentError::BadOption {
                    name: "bj.nk",
                    reason: format!("the minimization for nk = {nk} did not finish"),
                })
            })
        })
        .collect()
}

/// Runs the Box–Jenkins search from the starts that `options.start` asks
/// for and keeps the lowest final cost ([`start`] module doc).
fn estimate_from_starts(
    u: &[f64],
    y: &[f64],
    orders: &BjOrders,
    nk: usize,
    options: &IdentOptions,
) -> Result<(box_jenkins::PemEstimate, BjStart), IdentError> {
    let paper = start::paper_start(u, y, orders, nk)?;
    let from_paper = || box_jenkins::pem(u, y, &paper.model, &options.pem);
    let from_staged = || {
        start::staged_start(u, y, &paper.model, orders, &options.pem).and_then(|s| {
            let fit = box_jenkins::pem(u, y, &s.model, &options.pem)?;
            Ok((s, fit))
        })
    };
    let mut record = BjStart {
        paper: paper.clone(),
        paper_final_cost: None,
        staged: None,
        staged_final_cost: None,
        staged_error: None,
        chosen: StartStrategy::Paper,
    };
    let fit = match options.start {
        StartStrategy::Paper => {
            let fit = from_paper()?;
            record.paper_final_cost = Some(fit.report.final_cost);
            fit
        }
        StartStrategy::Staged => {
            let (staged, fit) = from_staged()?;
            record.staged = Some(staged);
            record.staged_final_cost = Some(fit.report.final_cost);
            record.chosen = StartStrategy::Staged;
            fit
        }
        StartStrategy::Best => {
            let paper_fit = from_paper()?;
            record.paper_final_cost = Some(paper_fit.report.final_cost);
            // A failed staged start leaves the paper's; it is reported.
            match from_staged() {
                Ok((staged, fit)) => {
                    record.staged = Some(staged);
                    record.staged_final_cost = Some(fit.report.final_cost);
                    if fit.report.final_cost < paper_fit.report.final_cost {
                        record.chosen = StartStrategy::Staged;
                        fit
                    } else {
                        paper_fit
                    }
                }
                Err(e) => {
                    record.staged_error = Some(e.to_string());
                    paper_fit
                }
            }
        }
    };
    Ok((fit, record))
}

#[cfg(test)]
mod tests;
