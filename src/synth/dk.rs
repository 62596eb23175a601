//! D-K iteration (\[paper\] §3, eq. (12); \[ZDG96\] §11.? / \[BDGPS\] `dkit`):
//! alternate H∞ synthesis on the D-scaled plant with μ analysis of the
//! unscaled closed loop, stop by a stated rule, and ship the iterate that
//! serves the design.
//!
//! # The iteration
//! With P the generalized plant and Δ_P = diag(Δ, Δ_p) its block structure,
//! iteration i is one row of the paper's Table 1 and has up to three steps:
//!
//! 1. **D step** (i ≥ 2). Each d(ω) of iteration i − 1's μ sweep (every
//!    block but the last, whose scaling is 1) is fitted by a stable,
//!    minimum-phase, biproper d(s) ([`super::dscale::fit_dscale`]); the
//!    plant of iteration i is P_i = diag(D_L, I) P diag(D_R⁻¹, I)
//!    ([`GeneralizedPlant::scaled`]; P_1 = P). Since the d's act only on the
//!    (z, w) channels, the new controller also closes the loop around P.
//! 2. **K step.** K_i = the H∞ controller of P_i by the γ-iteration of
//!    [`super::hinf`] (every γ verified on the closed loop); γ_i ≥
//!    ‖D_L F_l(P, K_i) D_R⁻¹‖∞ ≥ sup_ω μ.
//! 3. **μ step.** M = F_l(P, K_i) on the frequency grid (default 200
//!    log-spaced points up to the Nyquist frequency π/Ts of the discrete
//!    models), μ bounds by [`super::mu::mu_sweep`] (its optimal scalings
//!    d(ω_k) feed the next D step). Robust stability is the μ of the Δ
//!    block alone (|M11|), nominal performance the σ̄ of the performance
//!    block (‖[W_e S; W_u KS]‖∞ on the grid). On the same grid the loop that
//!    K closes is measured: S = (I − P22 K)⁻¹ at the measurement and
//!    T = I − S (for the spool valve P22 = −G, so S = 1/(1 + GK)); their
//!    peaks are the classical damping figures M_S and M_T.
//!
//! # The DC floor
//! Every controller with integral action gives the same closed loop at
//! ω = 0 ([`super::generalized_plant::DcFloor`]); its μ for the whole block
//! structure is a floor under the peak. For the paper's structure it is
//! |W_M(0)| + |W_u(0)|/|G(0)| (the uncertainty to tolerate at DC plus the
//! control that holding the output costs), 0.113 + 0.219 = 0.332 on the
//! default run. An iterate's peak *sits on the floor* when it is within
//! `dk_floor_tolerance` (relative) of it and is attained at the lowest grid
//! frequency.
//!
//! # When the iteration stops
//! After each completed iterate, in this order:
//! - its peak sits on the DC floor: no later iterate can lower the peak,
//!   so further iterations could only flatten μ below the floor elsewhere,
//!   which the peak does not reward (and which, on the default run, the H∞
//!   step buys with a resonant loop);
//! - its peak μ rose, or fell by less than `dk_tolerance` (relative), from
//!   the previous iterate's;
//! - it was iteration `dk_max_iterations`.
//!
//! An iteration whose D step, K step or μ step fails is a row with its
//! stage and cause ([`IterationOutcome::Failed`]) and ends the iteration;
//! so does a γ that explodes: above [`GAMMA_BLOW_UP`] times the first
//! iteration's (the D-scaled problem is then numerically broken: a D-scale
//! fitted within `dscale_tolerance` makes the previous controller give the
//! new plant a norm near the previous peak μ, so the optimal γ cannot grow
//! much), or a γ-iteration that hits its cap of `max_gamma_tries` before
//! the bracket closes. The stop reason names the row. If iteration 1 fails
//! there is nothing to ship and the run fails with that error.
//!
//! # Which iterate is shipped
//! μ < 1 is the specification: robust performance for every plant in the
//! W_M set. Iterates that meet it all meet it; a lower peak μ below 1 is
//! margin against uncertainty beyond W_M, but what the weights do not
//! price — the damping of the nominal loop, which sets overshoot and the
//! margins against everything W_M does not model (the valve's
//! nonlinearity, saturation, discretization) — is free to get worse as D-K
//! reshapes the loop to use the slack in μ. On the default run (paper
//! weights) iteration 1, plain H∞, has μ = 0.574, PM 73°, M_T 1.07 and 8 %
//! linear step overshoot (3.7 % at 0.5 mm on the nonlinear valve), while
//! iteration 2 reaches the floor 0.332 with PM 38°, M_T 1.55 and 39 %
//! (39 % on the valve): a number bought with the loop. With weights that
//! price damping (W_u = 1.65 flat, identification amplitude 0.6) the later
//! iterate costs nothing (M_S 1.155 → 1.166 for μ 0.978 → 0.918) and its
//! margin in μ is worth keeping. Hence, among the completed iterates:
//!
//! 1. those with peak μ < 1 whose loop is *well damped*: peak |S| ≤
//!    `dk_sensitivity_peak_limit` (default 2) and peak |T| ≤
//!    `dk_complementary_peak_limit` (default 1.25), the usual limits of
//!    \[SP05\] §2.4.3 (they guarantee GM ≥ 2 and PM ≥ 29°, and PM ≥ 47°
//!    from M_T); of those the lowest peak μ;
//! 2. if none is well damped, of those with μ < 1 the best damped, the
//!    smallest max(M_S/limit, M_T/limit);
//! 3. if none has μ < 1, the lowest peak μ (closest to the specification).
//!
//! In 1 and 3 an earlier iterate within `dk_tolerance` of the lowest peak μ
//! is preferred: it is of lower or equal order and the later gain is below
//! the iteration's own resolution. [`DkResult::choice_reason`] says which
//! rule chose and what the others had. The peaks of |S| and |T| are read
//! on the μ grid, enough to rank iterates; the design check of the shipped
//! controller measures margins on a dense grid.
//!
//! # Why μ < 1 may be out of reach
//! At ω → 0 every controller has ‖[W_e S; W_u KS]‖ ≥ a·b/√(b² + a²|G(0)|²)
//! ([`super::generalized_plant::LowFrequencyLimit`]); with the default
//! weights that is ≈ 1.1/|G(0)|, so a plant whose DC gain is below about
//! 1.1 cannot reach robust performance whatever the iteration does, and a
//! DC floor ≥ 1 rules it out for every controller with integral action.
//! The result's [`DkResult::verdict`] says which limit is active.
//!
//! # References
//! - \[paper\] Kralev, Mitov, Slavov 2021, §3, eqs. (11)–(12), Table 1.
//! - \[ZDG96\] ch. 11 (μ, D-scalings), §11.? (D-K iteration).
//! - \[BDGPS\] G. Balas, J. Doyle, K. Glover, A. Packard, R. Smith,
//!   *μ-Analysis and Synthesis Toolbox*, MathWorks (`dkit`).
//! - \[SP05\] S. Skogestad, I. Postlethwaite, *Multivariable Feedback
//!   Control*, 2nd ed., §2.4.3 (peaks of S and T and the margins they
//!   guarantee), §8.12 (DK-iteration).

use std::fmt;

use serde::{Deserialize, Serialize};

use num_complex::Complex64;

use super::dense;
use super::dscale::{DScaleFit, fit_dscale};
use super::error::{self, SynthError};
use super::generalized_plant::{DcFloorOutcome, GeneralizedPlant, LowFrequencyLimit};
use super::hinf::{HinfController, gamma_iteration};
use super::mu::{MuSweep, log_spaced_grid, mu_sweep};
use super::options::SynthesisOptions;
use nalgebra::DMatrix;

use crate::lti::{Domain, StateSpace, TransferFunction};

/// A γ above this multiple of the first iteration's is a failed H∞ step
/// (module docs).
pub const GAMMA_BLOW_UP: f64 = 10.0;

/// The step of a D-K iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DkStage {
    /// Fitting the previous iteration's D-scalings and scaling the plant.
    DScaleFit,
    /// The γ-iteration on the scaled plant.
    HinfStep,
    /// μ and the loop's |S|, |T| on the grid.
    MuStep,
}

impl fmt::Display for DkStage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            DkStage::DScaleFit => "D-scale fit",
            DkStage::HinfStep => "H∞ step",
            DkStage::MuStep => "μ step",
        })
    }
}

/// The μ analysis of a completed iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationMu {
    /// Peak over the grid of the μ upper bound of F_l(P, K).
    pub peak_mu: f64,
    /// Peak of the certified lower bound.
    pub peak_mu_lower: f64,
    /// Where the upper bound peaks (rad/s).
    pub peak_frequency: f64,
    /// max_ω |M11|: μ of the uncertainty block alone (robust stability).
    pub robust_stability_peak: f64,
    /// max_ω σ̄ of the performance block (nominal performance,
    /// ‖[W_e S; W_u KS]‖∞ on the grid).
    pub nominal_performance_peak: f64,
    /// max_ω σ̄(S), S = (I − P22 K)⁻¹: the loop's M_S on the grid.
    pub peak_sensitivity: f64,
    /// max_ω σ̄(T), T = I − S: the loop's M_T on the grid.
    pub peak_complementary_sensitivity: f64,
    /// Whether the peak sits on the DC floor (module docs).
    pub on_floor: bool,
    /// The μ sweep.
    pub mu: MuSweep,
}

/// How an iteration ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum IterationOutcome {
    /// All three steps ran; the controller is a candidate.
    Completed(Box<IterationMu>),
    /// A step failed (or γ exploded): no candidate, and the iteration
    /// stopped here.
    Failed { stage: DkStage, cause: String },
}

/// One row of the paper's Table 1: every iteration, completed or not.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DkIteration {
    /// 1, 2, …
    pub index: usize,
    /// Total order of the D-scalings in the plant this controller was
    /// designed for (0 in the first iteration; None if their fit failed).
    pub dscale_order: Option<usize>,
    /// Order of the H∞ controller (= the scaled plant's; None if the H∞
    /// step gave none).
    pub controller_order: Option<usize>,
    /// The γ the H∞ step achieved on the scaled plant (None if none).
    pub gamma: Option<f64>,
    /// The μ analysis, or the stage that failed and why.
    pub outcome: IterationOutcome,
}

impl DkIteration {
    /// The μ analysis of a completed iteration.
    pub fn completed(&self) -> Option<&IterationMu> {
        match &self.outcome {
            IterationOutcome::Completed(mu) => Some(mu),
            IterationOutcome::Failed { .. } => None,
        }
    }

    /// The failed stage and its cause.
    pub fn failure(&self) -> Option<(DkStage, &str)> {
        match &self.outcome {
            IterationOutcome::Completed(_) => None,
            IterationOutcome::Failed { stage, cause } => Some((*stage, cause)),
        }
    }
}

/// A fitted D-scaling of one block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlockScaling {
    /// Index of the block in the structure.
    pub block: usize,
    /// d(s), stable, minimum phase, biproper.
    pub d: StateSpace,
    /// Its order.
    pub order: usize,
}

/// The result of [`dk_iteration`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DkResult {
    /// Table 1: every iteration in order, failed ones included.
    pub iterations: Vec<DkIteration>,
    /// Index into `iterations` of the shipped iterate (always a completed
    /// row; module docs for the rule).
    pub best: usize,
    /// Which rule chose `best`, with the figures of the other candidates.
    pub choice_reason: String,
    /// The controller of the best iteration (H∞ for its scaled plant).
    pub controller: HinfController,
    /// The D-scalings of the best iteration's plant (empty in iteration 1).
    pub dscales: Vec<BlockScaling>,
    /// The plant the best controller was synthesized for.
    pub scaled_plant: GeneralizedPlant,
    /// The frequency grid (rad/s).
    pub omegas: Vec<f64>,
    /// Peak μ of the best iteration.
    pub peak_mu: f64,
    /// ‖D_L F_l(P, K) D_R⁻¹‖∞ of the best iteration (its H∞ step's
    /// closed-loop norm): an upper bound of μ at every frequency, not only
    /// on the grid (for each ω, σ̄ of the scaled matrix bounds μ; only |d|
    /// matters).
    pub certified_mu_bound: f64,
    /// Robust stability and nominal performance of the best iteration.
    pub robust_stability_peak: f64,
    pub nominal_performance_peak: f64,
    /// The DC-gain limit on performance, if the plant carries it.
    pub low_frequency_limit: Option<LowFrequencyLimit>,
    /// The DC floor of μ for the whole block structure under integral
    /// action, or why there is none.
    pub dc_floor: DcFloorOutcome,
    /// Whether the best iteration's peak sits on the DC floor.
    pub chosen_on_floor: bool,
    /// Why the iteration stopped.
    pub stop_reason: String,
    /// Whether peak μ < 1 (robust performance on the grid) and, if not,
    /// which limit is active.
    pub robust_performance: bool,
    pub verdict: String,
}

/// The μ grid: `frequency_points` log-spaced from `frequency_min` to π/Ts
/// (or `frequency_max` without a sample time).
pub fn frequency_grid(
    plant: &GeneralizedPlant,
    options: &SynthesisOptions,
) -> Result<Vec<f64>, SynthError> {
    let top = plant
        .sample_time
        .map_or(options.frequency_max, |ts| std::f64::consts::PI / ts);
    log_spaced_grid(options.frequency_min, top, options.frequency_points)
        .map_err(error::mu("frequency grid"))
}

/// μ of F_l(P, K) on the grid, with the robust stability and nominal
/// performance peaks.
pub(crate) struct Analysis {
    pub sweep: MuSweep,
    pub robust_stability_peak: f64,
    pub nominal_performance_peak: f64,
}

pub(crate) fn analyse(
    plant: &GeneralizedPlant,
    k: &StateSpace,
    omegas: &[f64],
    seed: u64,
) -> Result<Analysis, SynthError> {
    let closed = plant.close_loop(k)?;
    let responses = closed
        .freq_response(omegas)
        .map_err(error::lti("closed-loop frequency response"))?;
    let structure = &plant.block_structure;
    let sweep = mu_sweep(omegas, &responses, structure, seed).map_err(error::mu("μ sweep"))?;
    let last = structure.len() - 1;
    let mut robust_stability_peak: f64 = 0.0;
    let mut nominal_performance_peak: f64 = 0.0;
    for m in &responses {
        let block_norm = |index: usize| -> Result<f64, SynthError> {
            let (sub, _) = structure
                .sub_problem(m, &[index])
                .map_err(error::mu("sub-problem"))?;
            dense::max_singular_value_complex("a block of M", &sub)
        };
        if last > 0 {
            let (sub, sub_structure) = structure
                .sub_problem(m, &(0..last).collect::<Vec<_>>())
                .map_err(error::mu("sub-problem"))?;
            let rs = if sub_structure.len() == 1 {
                dense::max_singular_value_complex("the uncertainty block of M", &sub)?
            } else {
                super::mu::mu_upper_bound(&sub, &sub_structure)
                    .map_err(error::mu("robust stability"))?
                    .value
            };
            robust_stability_peak = robust_stability_peak.max(rs);
        }
        nominal_performance_peak = nominal_performance_peak.max(block_norm(last)?);
    }
    Ok(Analysis {
        sweep,
        robust_stability_peak,
        nominal_performance_peak,
    })
}

/// Fits a stable, minimum-phase, biproper d(s) to magnitudes d(ω_k) > 0.
pub trait DScaleFitter {
    /// `omegas` (rad/s, increasing), `magnitudes` (positive), order at most
    /// `max_order`; a continuous SISO state-space model.
    fn fit(
        &self,
        omegas: &[f64],
        magnitudes: &[f64],
        max_order: usize,
    ) -> Result<StateSpace, SynthError>;
}

/// Order-0 D-scalings: the constant that minimizes Σ (ln d − ln d(ω_k))²,
/// the geometric mean of d(ω_k). Trivially stable, minimum phase and
/// biproper; the D-K iteration with it is the constant-D iteration.
#[derive(Debug, Clone, Copy, Default)]
pub struct ConstantDScale;

impl DScaleFitter for ConstantDScale {
    fn fit(
        &self,
        _omegas: &[f64],
        magnitudes: &[f64],
        _max_order: usize,
    ) -> Result<StateSpace, SynthError> {
        if magnitudes.is_empty() {
            return Err(SynthError::DkFailed {
                reason: "no D-scaling magnitudes to fit".to_string(),
            });
        }
        if let Some(&bad) = magnitudes.iter().find(|m| !(m.is_finite() && **m > 0.0)) {
            return Err(SynthError::InvalidOption {
                key: "D-scaling magnitude",
                value: bad,
                requirement: "finite and positive",
            });
        }
        let mean = (magnitudes.iter().map(|v| v.ln()).sum::<f64>() / magnitudes.len() as f64).exp();
        StateSpace::static_gain(DMatrix::from_element(1, 1, mean), Domain::Continuous)
            .map_err(error::lti("constant D-scaling"))
    }
}

/// The default fitter: [`fit_dscale`] (lowest order up to `max_order`
/// whose largest log error is at most `tolerance`), realized as a cascade
/// of first- and second-order biproper sections built from its poles and
/// zeros (accurate when they span decades, unlike a companion form).
#[derive(Debug, Clone, Copy)]
pub struct RationalDScale {
    /// Largest accepted |ln|d̂(jω)| − ln d(ω)|; the fit then raises
    /// σ̄(D M D⁻¹) by at most e^{2·tolerance} ([`super::dscale`]).
    pub tolerance: f64,
}

impl DScaleFitter for RationalDScale {
    fn fit(
        &self,
        omegas: &[f64],
        magnitudes: &[f64],
        max_order: usize,
    ) -> Result<StateSpace, SynthError> {
        let fit = fit_dscale(omegas, magnitudes, max_order, self.tolerance).map_err(|e| {
            SynthError::DkFailed {
                reason: format!("D-scale fit: {e}"),
            }
        })?;
        dscale_state_space(&fit)
    }
}

/// Monic real factors of a set of conjugate-closed roots: [1, −r] for a
/// real root, [1, −2 Re z, |z|²] for each pair.
fn real_factors(roots: &[Complex64]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let scale = roots.iter().map(|r| r.norm()).fold(0.0, f64::max);
    let tol = 1e3 * f64::EPSILON * scale.max(f64::MIN_POSITIVE);
    let mut quadratics = Vec::new();
    let mut linears = Vec::new();
    for r in roots {
        if r.im.abs() <= tol {
            linears.push(vec![1.0, -r.re]);
        } else if r.im > 0.0 {
            quadratics.push(vec![1.0, -2.0 * r.re, r.norm_sqr()]);
        }
    }
    (quadratics, linears)
}

/// Two linear factors into one quadratic.
fn merge_linears(linears: &mut Vec<Vec<f64>>, quadratics: &mut Vec<Vec<f64>>) {
    if let (Some(a), Some(b)) = (linears.pop(), linears.pop()) {
        quadratics.push(vec![1.0, a[1] + b[1], a[1] * b[1]]);
    }
}

/// d(s) = gain·Π(s − z)/Π(s − p) as a cascade of biproper sections.
pub(crate) fn dscale_state_space(fit: &DScaleFit) -> Result<StateSpace, SynthError> {
    let bad = |e| error::lti("D-scale realization")(e);
    if fit.zeros.len() != fit.poles.len() {
        return Err(SynthError::DkFailed {
            reason: format!(
                "a D-scale must be biproper, but the fit has {} zeros and {} poles",
                fit.zeros.len(),
                fit.poles.len()
            ),
        });
    }
    let (mut num_q, mut num_l) = real_factors(&fit.zeros);
    let (mut den_q, mut den_l) = real_factors(&fit.poles);
    while num_q.len() < den_q.len() && num_l.len() >= 2 {
        merge_linears(&mut num_l, &mut num_q);
    }
    while den_q.len() < num_q.len() && den_l.len() >= 2 {
        merge_linears(&mut den_l, &mut den_q);
    }
    if num_q.len() != den_q.len() || num_l.len() != den_l.len() {
        return Err(SynthError::DkFailed {
            reason: "the D-scale's zeros and poles are not conjugate-closed".to_string(),
        });
    }
    let mut sections = num_q
        .into_iter()
        .zip(den_q)
        .chain(num_l.into_iter().zip(den_l));
    let mut d = StateSpace::static_gain(DMatrix::from_element(1, 1, fit.gain), Domain::Continuous)
        .map_err(bad)?;
    for (num, den) in sections.by_ref() {
        let section = TransferFunction::new(num, den, Domain::Continuous)
            .and_then(|tf| StateSpace::from_transfer_function(&tf))
            .map_err(bad)?;
        d = d.series(&section).map_err(bad)?;
    }
    Ok(d)
}

/// D-K iteration (module docs) with the default D-scale fits
/// ([`RationalDScale`] with `options.dscale_tolerance`); `progress` is
/// called after every iteration with its Table 1 row.
pub fn dk_iteration(
    plant: &GeneralizedPlant,
    options: &SynthesisOptions,
    progress: &mut dyn FnMut(&DkIteration),
) -> Result<DkResult, SynthError> {
    dk_iteration_with(
        plant,
        options,
        progress,
        &RationalDScale {
            tolerance: options.dscale_tolerance,
        },
    )
}

/// What a completed iteration leaves for the choice at the end.
struct Candidate {
    row: usize,
    controller: HinfController,
    scalings: Vec<BlockScaling>,
    plant: GeneralizedPlant,
}

/// max_ω σ̄(S) and max_ω σ̄(I − S) with S = (I − P22 K)⁻¹ (module docs),
/// from P22's responses on the grid.
fn loop_peaks(
    p22: &[DMatrix<Complex64>],
    k: &StateSpace,
    omegas: &[f64],
) -> Result<(f64, f64), SynthError> {
    let k_responses = k
        .freq_response(omegas)
        .map_err(error::lti("the controller's frequency response"))?;
    let mut peaks = (0.0f64, 0.0f64);
    for ((p, k), &omega) in p22.iter().zip(&k_responses).zip(omegas) {
        let identity = DMatrix::<Complex64>::identity(p.nrows(), p.nrows());
        let s = (&identity - p * k)
            .try_inverse()
            .ok_or_else(|| SynthError::DkFailed {
                reason: format!(
                    "I − P22 K is singular at ω = {omega} rad/s (a closed-loop pole on the grid)"
                ),
            })?;
        let t = &identity - &s;
        peaks.0 = peaks.0.max(dense::max_singular_value_complex("S", &s)?);
        peaks.1 = peaks.1.max(dense::max_singular_value_complex("T", &t)?);
    }
    Ok(peaks)
}

/// Whether a sweep's peak sits on the floor: within `tolerance` of it and
/// attained (within `tolerance`) at the lowest grid frequency.
fn sits_on_floor(sweep: &MuSweep, floor: f64, tolerance: f64) -> bool {
    let peak = sweep.peak_upper;
    let lowest = sweep.upper.first().copied().unwrap_or(0.0);
    (peak - floor).abs() <= tolerance * floor && lowest >= peak * (1.0 - tolerance)
}

/// The D step: fits of the scalings of the previous sweep and the plant
/// scaled by them, or the cause of the failure.
fn d_step(
    plant: &GeneralizedPlant,
    previous: &MuSweep,
    options: &SynthesisOptions,
    fitter: &dyn DScaleFitter,
) -> Result<(Vec<BlockScaling>, GeneralizedPlant), String> {
    let blocks = plant.block_structure.len() - 1;
    let mut next = Vec::with_capacity(blocks);
    for block in 0..blocks {
        let d: Vec<f64> = previous.scalings.iter().map(|s| s[block]).collect();
        let fitted = fitter
            .fit(&previous.omegas, &d, options.dscale_max_order)
            .map_err(|e| format!("block {block}: {e}"))?;
        next.push(BlockScaling {
            block,
            order: fitted.order(),
            d: fitted,
        });
    }
    let mut scaled = plant
        .scaled(&next.iter().map(|s| s.d.clone()).collect::<Vec<_>>())
        .map_err(|e| format!("scaling the plant: {e}"))?;
    scaled.sample_time = plant.sample_time;
    Ok((next, scaled))
}

/// D-K iteration (module docs) with the D-scale fits of `fitter`;
/// `progress` is called after every iteration with its Table 1 row.
pub fn dk_iteration_with(
    plant: &GeneralizedPlant,
    options: &SynthesisOptions,
    progress: &mut dyn FnMut(&DkIteration),
    fitter: &dyn DScaleFitter,
) -> Result<DkResult, SynthError> {
    options.validate()?;
    let omegas = frequency_grid(plant, options)?;
    let dc_floor = plant.dc_floor()?;
    let floor = dc_floor.floor().map(|f| f.value);
    let p22 = StateSpace::new(
        plant.p.a.clone(),
        plant.b2(),
        plant.c2(),
        plant.d22(),
        Domain::Continuous,
    )
    .and_then(|p22| p22.freq_response(&omegas))
    .map_err(error::lti("P22 on the grid"))?;
    let mut scaled = plant.clone();
    let mut scalings: Vec<BlockScaling> = Vec::new();
    let mut iterations: Vec<DkIteration> = Vec::new();
    let mut candidates: Vec<Candidate> = Vec::new();
    let mut first_gamma: Option<f64> = None;
    let mut stop_reason = format!("reached dk_max_iterations = {}", options.dk_max_iterations);
    for index in 1..=options.dk_max_iterations {
        let mut row = DkIteration {
            index,
            dscale_order: None,
            controller_order: None,
            gamma: None,
            outcome: IterationOutcome::Failed {
                stage: DkStage::DScaleFit,
                cause: String::new(),
            },
        };
        let outcome: Result<(HinfController, IterationMu), (DkStage, String)> = 'steps: {
            if let Some(previous) = candidates.last() {
                let sweep = &iterations[previous.row]
                    .completed()
                    .expect("candidates are completed rows")
                    .mu;
                match d_step(plant, sweep, options, fitter) {
                    Ok((next, next_plant)) => {
                        scalings = next;
                        scaled = next_plant;
                    }
                    Err(cause) => break 'steps Err((DkStage::DScaleFit, cause)),
                }
            }
            row.dscale_order = Some(scalings.iter().map(|s| s.order).sum());
            let hint = candidates.last().map(|c| {
                iterations[c.row]
                    .completed()
                    .expect("candidates are completed rows")
                    .peak_mu
            });
            let controller = match gamma_iteration(&scaled, options, hint) {
                Ok(c) => c,
                // Nothing to ship: the typed error says why.
                Err(e) if index == 1 => return Err(e),
                Err(e) => break 'steps Err((DkStage::HinfStep, e.to_string())),
            };
            row.controller_order = Some(controller.k.order());
            row.gamma = Some(controller.gamma);
            if !controller.converged {
                break 'steps Err((
                    DkStage::HinfStep,
                    format!(
                        "the γ-iteration hit its cap of max_gamma_tries = {} with γ in ({:.4e}, {:.4e}] (not within gamma_tolerance)",
                        options.max_gamma_tries, controller.gamma_infeasible, controller.gamma
                    ),
                ));
            }
            if let Some(first) = first_gamma
                && controller.gamma > GAMMA_BLOW_UP * first
            {
                break 'steps Err((
                    DkStage::HinfStep,
                    format!(
                        "γ = {:.4e} exploded: more than {GAMMA_BLOW_UP} times iteration 1's γ = {first:.4}; the D-scaled plant is numerically broken",
                        controller.gamma
                    ),
                ));
            }
            let measured = analyse(plant, &controller.k, &omegas, options.seed)
                .and_then(|a| loop_peaks(&p22, &controller.k, &omegas).map(|peaks| (a, peaks)));
            let (analysis, (peak_sensitivity, peak_complementary_sensitivity)) = match measured {
                Ok(m) => m,
                Err(e) if index == 1 => return Err(e),
                Err(e) => break 'steps Err((DkStage::MuStep, e.to_string())),
            };
            let on_floor = floor
                .is_some_and(|f| sits_on_floor(&analysis.sweep, f, options.dk_floor_tolerance));
            Ok((
                controller,
                IterationMu {
                    peak_mu: analysis.sweep.peak_upper,
                    peak_mu_lower: analysis.sweep.peak_lower,
                    peak_frequency: analysis.sweep.peak_frequency,
                    robust_stability_peak: analysis.robust_stability_peak,
                    nominal_performance_peak: analysis.nominal_performance_peak,
                    peak_sensitivity,
                    peak_complementary_sensitivity,
                    on_floor,
                    mu: analysis.sweep,
                },
            ))
        };
        match outcome {
            Err((stage, cause)) => {
                stop_reason = format!("iteration {index} failed at the {stage}: {cause}");
                row.outcome = IterationOutcome::Failed { stage, cause };
                progress(&row);
                iterations.push(row);
                break;
            }
            Ok((controller, mu)) => {
                first_gamma.get_or_insert(controller.gamma);
                let peak = mu.peak_mu;
                let lowest = (mu.mu.omegas[0], mu.mu.upper[0]);
                let on_floor = mu.on_floor;
                row.outcome = IterationOutcome::Completed(Box::new(mu));
                progress(&row);
                let previous = candidates.last().map(|c| {
                    let r = &iterations[c.row];
                    (r.index, r.completed().expect("completed").peak_mu)
                });
                iterations.push(row);
                candidates.push(Candidate {
                    row: iterations.len() - 1,
                    controller,
                    scalings: scalings.clone(),
                    plant: scaled.clone(),
                });
                if let (true, Some(f)) = (on_floor, floor) {
                    stop_reason = format!(
                        "iteration {index}: peak μ = {peak:.4} sits on the DC floor {f:.4} (within dk_floor_tolerance = {}; μ = {:.4} at the lowest grid frequency {} rad/s): no controller with integral action has a lower peak, so later iterations cannot lower it",
                        options.dk_floor_tolerance, lowest.1, lowest.0
                    );
                    break;
                }
                if let Some((previous_index, previous_peak)) = previous {
                    let change = if peak > previous_peak {
                        Some(format!(
                            "peak μ rose from {previous_peak:.6} (iteration {previous_index}) to {peak:.6} (iteration {index})"
                        ))
                    } else if peak == previous_peak {
                        Some(format!(
                            "peak μ stayed at {peak:.6} from iteration {previous_index} to {index}"
                        ))
                    } else if previous_peak - peak <= options.dk_tolerance * previous_peak {
                        Some(format!(
                            "peak μ fell from {previous_peak:.6} (iteration {previous_index}) to {peak:.6} (iteration {index}), by less than dk_tolerance = {} (relative)",
                            options.dk_tolerance
                        ))
                    } else {
                        None
                    };
                    if let Some(change) = change {
                        stop_reason = change;
                        break;
                    }
                }
            }
        }
    }
    let Some((chosen, choice_reason)) = choose(&iterations, options) else {
        return Err(SynthError::DkFailed {
            reason: format!("no iteration completed; {stop_reason}"),
        });
    };
    let candidate = candidates
        .into_iter()
        .find(|c| c.row == chosen)
        .expect("the choice is a completed row");
    let row = iterations[chosen]
        .completed()
        .expect("the choice is a completed row");
    let certified_mu_bound = candidate.controller.closed_loop_norm;
    let (mut verdict, robust_performance) =
        verdict(row, plant.low_frequency_limit.as_ref(), &dc_floor);
    if certified_mu_bound < 1.0 {
        verdict.push_str(&format!(
            "; at every frequency (not only the grid) μ ≤ ‖D_L F_l(P, K) D_R⁻¹‖∞ = {certified_mu_bound:.4} < 1"
        ));
    }
    Ok(DkResult {
        best: chosen,
        choice_reason,
        peak_mu: row.peak_mu,
        certified_mu_bound,
        robust_stability_peak: row.robust_stability_peak,
        nominal_performance_peak: row.nominal_performance_peak,
        chosen_on_floor: row.on_floor,
        controller: candidate.controller,
        dscales: candidate.scalings,
        scaled_plant: candidate.plant,
        omegas,
        low_frequency_limit: plant.low_frequency_limit,
        dc_floor,
        stop_reason,
        robust_performance,
        verdict,
        iterations,
    })
}

/// The shipped iterate by the rule of the module docs, and why; None when
/// no iteration completed.
fn choose(iterations: &[DkIteration], options: &SynthesisOptions) -> Option<(usize, String)> {
    let completed: Vec<(usize, &IterationMu)> = iterations
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.completed().map(|mu| (i, mu)))
        .collect();
    if completed.is_empty() {
        return None;
    }
    let (s_limit, t_limit) = (
        options.dk_sensitivity_peak_limit,
        options.dk_complementary_peak_limit,
    );
    let damping = |mu: &IterationMu| {
        (mu.peak_sensitivity / s_limit).max(mu.peak_complementary_sensitivity / t_limit)
    };
    let figures = |i: usize, mu: &IterationMu| {
        format!(
            "iteration {}: μ = {:.4}, peak |S| = {:.3}, peak |T| = {:.3}",
            i + 1,
            mu.peak_mu,
            mu.peak_sensitivity,
            mu.peak_complementary_sensitivity
        )
    };
    // The earliest of `pool` within dk_tolerance of its lowest peak μ.
    let lowest_mu = |pool: &[(usize, &IterationMu)]| -> (usize, bool) {
        let lowest = pool
            .iter()
            .map(|(_, mu)| mu.peak_mu)
            .fold(f64::INFINITY, f64::min);
        let (i, mu) = pool
            .iter()
            .find(|(_, mu)| mu.peak_mu <= lowest * (1.0 + options.dk_tolerance))
            .expect("a non-empty pool");
        (*i, mu.peak_mu > lowest)
    };
    let meets: Vec<(usize, &IterationMu)> = completed
        .iter()
        .copied()
        .filter(|(_, mu)| mu.peak_mu < 1.0)
        .collect();
    let damped: Vec<(usize, &IterationMu)> = meets
        .iter()
        .copied()
        .filter(|(_, mu)| damping(mu) <= 1.0)
        .collect();
    // Why each other completed iterate lost; `by_damping` for rule 2.
    let others = |chosen: usize, pool: &[(usize, &IterationMu)], by_damping: bool| -> String {
        let chosen_mu = completed
            .iter()
            .find(|(i, _)| *i == chosen)
            .map_or(f64::NAN, |(_, mu)| mu.peak_mu);
        let rest: Vec<String> = completed
            .iter()
            .filter(|(i, _)| *i != chosen)
            .map(|(i, mu)| {
                let why = if mu.peak_mu >= 1.0 && chosen_mu < 1.0 {
                    "μ ≥ 1"
                } else if !pool.iter().any(|(j, _)| j == i) {
                    "not well damped"
                } else if by_damping {
                    "less damped"
                } else if mu.peak_mu > chosen_mu {
                    "higher μ"
                } else {
                    "later, within dk_tolerance"
                };
                format!("{} ({why})", figures(*i, mu))
            })
            .collect();
        if rest.is_empty() {
            String::new()
        } else {
            format!("; the others: {}", rest.join("; "))
        }
    };
    let lowest_text = |within: bool| {
        if within {
            format!(
                "the earliest within dk_tolerance = {} of the lowest peak μ",
                options.dk_tolerance
            )
        } else {
            "the lowest peak μ".to_string()
        }
    };
    let (chosen, reason) = if !damped.is_empty() {
        let (i, within) = lowest_mu(&damped);
        (
            i,
            format!(
                "iteration {} is shipped: {} among the iterations with peak μ < 1 whose loop is well damped (peak |S| ≤ {s_limit}, peak |T| ≤ {t_limit}): {}{}",
                i + 1,
                lowest_text(within),
                figures(i, completed.iter().find(|(j, _)| *j == i)?.1),
                others(i, &damped, false)
            ),
        )
    } else if !meets.is_empty() {
        let (i, mu) = meets
            .iter()
            .copied()
            .min_by(|a, b| damping(a.1).total_cmp(&damping(b.1)))
            .expect("a non-empty pool");
        (
            i,
            format!(
                "iteration {} is shipped: no iteration with peak μ < 1 has peak |S| ≤ {s_limit} and peak |T| ≤ {t_limit}, and it is the best damped of them (max(|S|/{s_limit}, |T|/{t_limit}) = {:.3}): {}{}",
                i + 1,
                damping(mu),
                figures(i, mu),
                others(i, &meets, true)
            ),
        )
    } else {
        let (i, within) = lowest_mu(&completed);
        (
            i,
            format!(
                "iteration {} is shipped: no iteration reaches peak μ < 1, and it has {}: {}{}",
                i + 1,
                lowest_text(within),
                figures(i, completed.iter().find(|(j, _)| *j == i)?.1),
                others(i, &completed, false)
            ),
        )
    };
    Some((chosen, reason))
}

/// Why peak μ is or is not below 1 (module docs).
fn verdict(
    row: &IterationMu,
    limit: Option<&LowFrequencyLimit>,
    dc_floor: &DcFloorOutcome,
) -> (String, bool) {
    let peak = row.peak_mu;
    let floor = dc_floor.floor();
    let on_floor = match floor {
        Some(f) if row.on_floor => format!(
            "; the peak sits on the DC floor {:.4} that integral action and the weights set at ω = 0, not on anything the controller can change",
            f.value
        ),
        _ => String::new(),
    };
    if peak < 1.0 {
        return (
            format!(
                "peak μ = {peak:.4} < 1 at ω = {:.4} rad/s: robust performance holds on the grid (robust stability {:.4}, nominal performance {:.4}){on_floor}",
                row.peak_frequency, row.robust_stability_peak, row.nominal_performance_peak
            ),
            true,
        );
    }
    let mut reasons = vec![format!(
        "peak μ = {peak:.4} ≥ 1 at ω = {:.4} rad/s{on_floor}",
        row.peak_frequency
    )];
    if let Some(f) = floor
        && f.value >= 1.0
    {
        reasons.push(format!(
            "the DC floor forbids μ < 1: every controller with integral action has μ(M(0)) = {:.4} ≥ 1 for the whole block structure (for the paper's structure |W_M(0)| + |W_u(0)|/|G(0)|)",
            f.value
        ));
    }
    if let Some(limit) = limit {
        if limit.performance_lower_bound >= 1.0 {
            reasons.push(format!(
                "the DC gains forbid μ < 1: with |G(0)| = {:.4}, |W_e(0)| = {:.4}, |W_u(0)| = {:.4} every controller has nominal performance ≥ {:.4} at ω = 0",
                limit.plant_dc_gain,
                limit.performance_weight_dc,
                limit.control_weight_dc,
                limit.performance_lower_bound
            ));
        }
        if limit.robust_stability_lower_bound >= 1.0 {
            reasons.push(format!(
                "the uncertainty weight forbids μ < 1: |W_M(0)| = {:.4} with |W_e(0)| = {:.4} gives μ(M(0)) ≥ {:.4} for every controller (tracking needs |T(0)| ≈ 1, so the uncertainty exceeds 100 % where the loop must be tight; check W_M below the identification band)",
                limit.uncertainty_weight_dc,
                limit.performance_weight_dc,
                limit.robust_stability_lower_bound
            ));
        }
    }
    if row.robust_stability_peak >= 1.0 {
        reasons.push(format!(
            "robust stability alone fails (μ of the uncertainty block {:.4} ≥ 1): W_M is too large for this plant",
            row.robust_stability_peak
        ));
    }
    if row.nominal_performance_peak >= 1.0 {
        reasons.push(format!(
            "nominal performance alone fails (‖[W_e S; W_u KS]‖ = {:.4} ≥ 1): the weights ask for more than the nominal plant allows",
            row.nominal_performance_peak
        ));
    }
    if reasons.len() == 1 {
        reasons.push(format!(
            "robust stability ({:.4}) and nominal performance ({:.4}) hold separately; their combination does not",
            row.robust_stability_peak, row.nominal_performance_peak
        ));
    }
    (reasons.join("; "), false)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::synth::generalized_plant::{generalized_plant, generalized_plant_from_models};
    use crate::synth::options::WeightsConfig;

    /// The reference G and W_M of `tests/data/synth/spool_reference.json`
    /// (see its `source`).
    pub(crate) fn spool_reference_plant() -> GeneralizedPlant {
        scaled_reference_plant(1.0)
    }

    /// The reference plant with G multiplied by `gain`.
    fn scaled_reference_plant(gain: f64) -> GeneralizedPlant {
        let (g, w_m) = crate::synth::models::spool_reference_models().unwrap();
        let ts = g.domain.sample_time().unwrap();
        let g = TransferFunction::new(
            g.num.iter().map(|c| c * gain).collect(),
            g.den.clone(),
            g.domain,
        )
        .unwrap();
        let plant = generalized_plant_from_models(&g, &w_m, &WeightsConfig::paper(), None).unwrap();
        assert_eq!(plant.sample_time, Some(ts));
        plant
    }

    #[test]
    fn reference_w_m_covers_its_bound_and_is_stable_minimum_phase() {
        let text = include_str!("../../tests/data/synth/spool_reference.json");
        let (_, w_m) = crate::synth::models::discrete_models_from_json(text).unwrap();
        let data: serde_json::Value = serde_json::from_str(text).unwrap();
        let numbers = |v: &serde_json::Value| -> Vec<f64> {
            v.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        let omegas = numbers(&data["bound"]["omegas"]);
        let bound = numbers(&data["bound"]["values"]);
        for (w, l) in w_m.freq_response(&omegas).iter().zip(&bound) {
            assert!(
                w.norm() >= l * (1.0 - 1e-9),
                "|W_M| = {} below ℓ = {l}",
                w.norm()
            );
        }
        for root in w_m.poles().unwrap().iter().chain(&w_m.zeros().unwrap()) {
            assert!(root.norm() < 1.0, "W_M root {root} outside the unit disc");
        }
    }

    /// What every D-K result promises, whatever the fitter.
    fn assert_table_is_consistent(
        plant: &GeneralizedPlant,
        options: &SynthesisOptions,
        result: &DkResult,
        rows: &[DkIteration],
    ) {
        assert_eq!(rows, &result.iterations[..], "progress saw every row");
        let best = result.iterations[result.best]
            .completed()
            .expect("the shipped iterate is a completed row");
        let last = result.iterations.len() - 1;
        for (i, row) in result.iterations.iter().enumerate() {
            assert_eq!(row.index, i + 1);
            // Only the last row may have failed: a failure ends the iteration.
            let Some(mu) = row.completed() else {
                assert_eq!(i, last, "a failed row that is not the last");
                let (stage, cause) = row.failure().unwrap();
                assert!(!cause.is_empty());
                assert!(
                    result
                        .stop_reason
                        .contains(&format!("iteration {} failed at the {stage}", row.index)),
                    "{}",
                    result.stop_reason
                );
                continue;
            };
            let gamma = row.gamma.unwrap();
            // γ bounds ‖D_L M D_R⁻¹‖∞ (to the closed-loop tolerance), which
            // bounds the scaled σ̄ at every ω, which bounds the μ upper bound
            // (to its certified optimality gap).
            assert!(
                mu.peak_mu <= gamma * (1.0 + 1e-3) * (1.0 + 1e-3),
                "iteration {}: peak μ {} above γ {gamma}",
                row.index,
                mu.peak_mu,
            );
            assert!(mu.peak_mu_lower <= mu.peak_mu * (1.0 + 1e-12));
            assert!(mu.robust_stability_peak <= mu.peak_mu * (1.0 + 1e-9));
            assert!(mu.nominal_performance_peak <= mu.peak_mu * (1.0 + 1e-9));
            // S + T = I: the peaks cannot both be below 1/2.
            assert!(mu.peak_sensitivity + mu.peak_complementary_sensitivity >= 1.0 - 1e-9);
            assert_eq!(
                row.controller_order.unwrap(),
                plant.order() + 2 * row.dscale_order.unwrap()
            );
            assert_eq!(
                mu.on_floor,
                result.dc_floor.floor().is_some_and(|f| sits_on_floor(
                    &mu.mu,
                    f.value,
                    options.dk_floor_tolerance
                ))
            );
            // The iteration stops at the first iterate on the floor.
            if mu.on_floor {
                assert_eq!(i, last);
                assert!(
                    result.stop_reason.contains("sits on the DC floor"),
                    "{}",
                    result.stop_reason
                );
            }
            // The rule: an iterate with μ < 1 is shipped whenever one exists.
            if mu.peak_mu < 1.0 {
                assert!(best.peak_mu < 1.0);
            } else if best.peak_mu >= 1.0 {
                assert!(best.peak_mu <= mu.peak_mu * (1.0 + options.dk_tolerance));
            }
        }
        assert_eq!(result.peak_mu, best.peak_mu);
        assert_eq!(result.chosen_on_floor, best.on_floor);
        assert!(
            result
                .choice_reason
                .starts_with(&format!("iteration {} is shipped", result.best + 1)),
            "{}",
            result.choice_reason
        );
        // The certificate: the scaled closed loop's norm, recomputed,
        // bounds the grid's μ and μ between the grid points (checked on a
        // grid ten times finer).
        let scaled_norm = result
            .scaled_plant
            .close_loop(&result.controller.k)
            .unwrap()
            .hinf_norm()
            .unwrap()
            .value;
        assert!((scaled_norm - result.certified_mu_bound).abs() <= 1e-9 * scaled_norm);
        assert!(best.peak_mu <= scaled_norm * (1.0 + 1e-3));
        let fine = log_spaced_grid(1e-3, std::f64::consts::PI / 0.01, 2000).unwrap();
        let fine_mu = analyse(plant, &result.controller.k, &fine, 0).unwrap();
        assert!(fine_mu.sweep.peak_upper <= scaled_norm * (1.0 + 1e-3));
        assert_eq!(result.robust_performance, best.peak_mu < 1.0);
        assert_eq!(result.omegas.len(), 200);
        assert!((result.omegas[199] - std::f64::consts::PI / 0.01).abs() < 1e-9);
        // The controller closes a stable loop around the unscaled plant.
        assert!(
            plant
                .close_loop(&result.controller.k)
                .unwrap()
                .is_stable()
                .unwrap()
        );
        if let Some(limit) = &result.low_frequency_limit {
            // At ω = 0 exactly, no controller beats the DC bounds.
            let at_dc = analyse(plant, &result.controller.k, &[0.0], 0).unwrap();
            assert!(at_dc.nominal_performance_peak >= limit.performance_lower_bound * (1.0 - 1e-9));
            // Only the larger of the two blocks is bounded by a·c/(a + c).
            let larger = at_dc
                .robust_stability_peak
                .max(at_dc.nominal_performance_peak);
            assert!(larger >= limit.robust_stability_lower_bound * (1.0 - 1e-9));
            assert!(at_dc.sweep.peak_upper >= limit.mu_lower_bound * (1.0 - 1e-9));
        }
    }

    /// Prints Table 1 (for `--nocapture`).
    fn print_table(result: &DkResult) {
        for r in &result.iterations {
            match (r.completed(), r.failure()) {
                (Some(mu), _) => eprintln!(
                    "TABLE {} | order {:?} | D order {:?} | γ {:.4} | μ {:.4} (lower {:.4}) at {:.3} rad/s | RS {:.4} | NP {:.4} | |S| {:.3} |T| {:.3} | floor {}",
                    r.index,
                    r.controller_order,
                    r.dscale_order,
                    r.gamma.unwrap(),
                    mu.peak_mu,
                    mu.peak_mu_lower,
                    mu.peak_frequency,
                    mu.robust_stability_peak,
                    mu.nominal_performance_peak,
                    mu.peak_sensitivity,
                    mu.peak_complementary_sensitivity,
                    mu.on_floor
                ),
                (None, Some((stage, cause))) => {
                    eprintln!("TABLE {} | failed at the {stage}: {cause}", r.index)
                }
                (None, None) => {}
            }
        }
        eprintln!(
            "TABLE floor {:?}\nTABLE stop: {}\nTABLE choice: {}\nTABLE verdict: {}",
            result.dc_floor.floor().map(|f| f.value),
            result.stop_reason,
            result.choice_reason,
            result.verdict
        );
    }

    #[test]
    fn spool_reference_reaches_robust_performance_with_constant_scalings() {
        let plant = spool_reference_plant();
        let options = SynthesisOptions::default();
        let mut rows = Vec::new();
        let result = dk_iteration_with(
            &plant,
            &options,
            &mut |r| rows.push(r.clone()),
            &ConstantDScale,
        )
        .unwrap();
        print_table(&result);
        assert_table_is_consistent(&plant, &options, &result, &rows);
        assert!(result.robust_performance, "{}", result.verdict);
        assert!(result.peak_mu < 1.0);
    }

    #[test]
    fn spool_reference_reaches_robust_performance_with_rational_scalings() {
        let plant = spool_reference_plant();
        let options = SynthesisOptions::default();
        let mut rows = Vec::new();
        let result = dk_iteration(&plant, &options, &mut |r| rows.push(r.clone())).unwrap();
        print_table(&result);
        assert_table_is_consistent(&plant, &options, &result, &rows);
        assert!(result.robust_performance, "{}", result.verdict);
        for scaling in &result.dscales {
            assert!(scaling.order <= options.dscale_max_order);
            assert!(scaling.d.is_stable().unwrap());
        }
    }

    /// The uncertain model of the default run (see the file's `source`).
    fn default_run_plant() -> GeneralizedPlant {
        let (g, w_m) = crate::synth::models::discrete_models_from_json(include_str!(
            "../../tests/data/synth/spool_default_run.json"
        ))
        .unwrap();
        generalized_plant_from_models(&g, &w_m, &WeightsConfig::paper(), None).unwrap()
    }

    #[test]
    fn peak_on_the_dc_floor_stops_the_iteration_and_the_damped_iterate_is_shipped() {
        let plant = default_run_plant();
        let options = SynthesisOptions::default();
        let mut rows = Vec::new();
        let result = dk_iteration(&plant, &options, &mut |r| rows.push(r.clone())).unwrap();
        print_table(&result);
        assert_table_is_consistent(&plant, &options, &result, &rows);
        // The floor is the closed form |W_M(0)| + |W_u(0)|/|G(0)| ≈ 0.332.
        let limit = plant.low_frequency_limit.unwrap();
        let closed_form =
            limit.uncertainty_weight_dc + limit.control_weight_dc / limit.plant_dc_gain;
        let floor = result.dc_floor.floor().unwrap();
        assert!((floor.value - closed_form).abs() <= 1e-6 * closed_form);
        assert!((floor.value - 0.332).abs() < 5e-4, "{}", floor.value);
        // The last iterate sits on it, and the stop reason says so.
        let last = result.iterations.last().unwrap().completed().unwrap();
        assert!(last.on_floor);
        assert!((last.peak_mu - floor.value).abs() <= options.dk_floor_tolerance * floor.value);
        assert!(
            result.stop_reason.contains("sits on the DC floor"),
            "{}",
            result.stop_reason
        );
        // It pays for the floor with a resonant loop, so iteration 1 is
        // shipped: μ < 1 and well damped.
        assert!(last.peak_complementary_sensitivity > options.dk_complementary_peak_limit);
        assert_eq!(result.best, 0);
        assert!(!result.chosen_on_floor);
        let shipped = result.iterations[0].completed().unwrap();
        assert!(shipped.peak_mu < 1.0);
        assert!(shipped.peak_sensitivity <= options.dk_sensitivity_peak_limit);
        assert!(shipped.peak_complementary_sensitivity <= options.dk_complementary_peak_limit);
        assert!(
            result.choice_reason.contains("not well damped"),
            "{}",
            result.choice_reason
        );
        // The D-scales do their job: the floor iterate's μ is lower.
        assert!(last.peak_mu < shipped.peak_mu);
    }

    /// A D-scale fitter that always fails.
    struct FailingFit;

    impl DScaleFitter for FailingFit {
        fn fit(&self, _: &[f64], _: &[f64], _: usize) -> Result<StateSpace, SynthError> {
            Err(SynthError::DkFailed {
                reason: "injected fit failure".to_string(),
            })
        }
    }

    /// Constant D-scalings `factor` times the geometric mean: a poor D step
    /// on purpose.
    struct OffsetConstant(f64);

    impl DScaleFitter for OffsetConstant {
        fn fit(
            &self,
            omegas: &[f64],
            magnitudes: &[f64],
            max_order: usize,
        ) -> Result<StateSpace, SynthError> {
            ConstantDScale
                .fit(omegas, magnitudes, max_order)?
                .scaled(self.0)
                .map_err(error::lti("offset D-scaling"))
        }
    }

    #[test]
    fn a_failed_dscale_fit_is_a_row_with_its_cause() {
        let plant = spool_reference_plant();
        let options = SynthesisOptions::default();
        let mut rows = Vec::new();
        let result =
            dk_iteration_with(&plant, &options, &mut |r| rows.push(r.clone()), &FailingFit)
                .unwrap();
        assert_table_is_consistent(&plant, &options, &result, &rows);
        assert_eq!(result.iterations.len(), 2);
        let failed = &result.iterations[1];
        assert_eq!(failed.index, 2);
        assert_eq!(
            (failed.dscale_order, failed.controller_order, failed.gamma),
            (None, None, None)
        );
        let (stage, cause) = failed.failure().unwrap();
        assert_eq!(stage, DkStage::DScaleFit);
        assert!(
            cause.contains("block 0") && cause.contains("injected fit failure"),
            "{cause}"
        );
        assert_eq!(
            result.stop_reason,
            format!("iteration 2 failed at the D-scale fit: {cause}")
        );
        // The shipped iterate is the completed one.
        assert_eq!(result.best, 0);
        assert!(result.iterations[0].completed().is_some());
        // The controller file carries the failed row through JSON.
        let json = serde_json::to_string(&result).unwrap();
        let back: DkResult = serde_json::from_str(&json).unwrap();
        assert_eq!(back.iterations, result.iterations);
        assert_eq!(back.dc_floor, result.dc_floor);
    }

    #[test]
    fn a_rising_peak_mu_is_described_as_a_rise() {
        let plant = spool_reference_plant();
        let options = SynthesisOptions::default();
        let mut rows = Vec::new();
        let result = dk_iteration_with(
            &plant,
            &options,
            &mut |r| rows.push(r.clone()),
            &OffsetConstant(5.0),
        )
        .unwrap();
        print_table(&result);
        assert_table_is_consistent(&plant, &options, &result, &rows);
        let peaks: Vec<f64> = result
            .iterations
            .iter()
            .map(|r| r.completed().unwrap().peak_mu)
            .collect();
        assert_eq!(peaks.len(), 2, "the rise stops the iteration");
        assert!(peaks[1] > peaks[0], "the case needs a rise: {peaks:?}");
        assert_eq!(
            result.stop_reason,
            format!(
                "peak μ rose from {:.6} (iteration 1) to {:.6} (iteration 2)",
                peaks[0], peaks[1]
            )
        );
    }

    #[test]
    fn an_exploding_gamma_is_a_failed_row() {
        // d = 10⁶ on the uncertainty channel: the scaled problem has to
        // bound 10⁶·|KS| at DC, where KS → 1/G(0).
        let plant = spool_reference_plant();
        let options = SynthesisOptions::default();
        let mut rows = Vec::new();
        let result = dk_iteration_with(
            &plant,
            &options,
            &mut |r| rows.push(r.clone()),
            &OffsetConstant(1e6),
        )
        .unwrap();
        print_table(&result);
        assert_table_is_consistent(&plant, &options, &result, &rows);
        assert_eq!(result.iterations.len(), 2);
        let first = result.iterations[0].gamma.unwrap();
        let failed = &result.iterations[1];
        let (stage, cause) = failed.failure().expect("a failed row");
        assert_eq!(stage, DkStage::HinfStep);
        assert!(cause.contains("exploded"), "{cause}");
        assert!(failed.gamma.unwrap() > GAMMA_BLOW_UP * first);
        assert!(
            result
                .stop_reason
                .starts_with("iteration 2 failed at the H∞ step")
        );
        assert_eq!(result.best, 0);
    }

    #[test]
    fn a_gamma_iteration_at_its_cap_is_not_shipped() {
        let plant = spool_reference_plant();
        let options = SynthesisOptions {
            max_gamma_tries: 4,
            ..SynthesisOptions::default()
        };
        let mut rows = Vec::new();
        let error = dk_iteration(&plant, &options, &mut |r| rows.push(r.clone())).unwrap_err();
        let text = error.to_string();
        assert!(
            text.contains("no iteration completed")
                && text.contains("iteration 1 failed at the H∞ step")
                && text.contains("hit its cap of max_gamma_tries = 4"),
            "{text}"
        );
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0].failure().unwrap().0, DkStage::HinfStep);
    }

    /// A completed row with the given figures (the sweep is a stand-in).
    fn row(index: usize, peak_mu: f64, s: f64, t: f64) -> DkIteration {
        let sweep = MuSweep {
            omegas: vec![1.0],
            upper: vec![peak_mu],
            lower: vec![peak_mu],
            scalings: vec![vec![1.0, 1.0]],
            optimality_gaps: vec![0.0],
            peak_upper: peak_mu,
            peak_frequency: 1.0,
            peak_lower: peak_mu,
            max_gap: 0.0,
        };
        DkIteration {
            index,
            dscale_order: Some(0),
            controller_order: Some(1),
            gamma: Some(peak_mu),
            outcome: IterationOutcome::Completed(Box::new(IterationMu {
                peak_mu,
                peak_mu_lower: peak_mu,
                peak_frequency: 1.0,
                robust_stability_peak: 0.0,
                nominal_performance_peak: 0.0,
                peak_sensitivity: s,
                peak_complementary_sensitivity: t,
                on_floor: false,
                mu: sweep,
            })),
        }
    }

    #[test]
    fn the_choice_rule() {
        let options = SynthesisOptions::default();
        let chosen = |rows: &[DkIteration]| choose(rows, &options).map(|(i, _)| i);
        // The default run: the floor iterate is resonant.
        assert_eq!(
            chosen(&[row(1, 0.574, 1.20, 1.07), row(2, 0.332, 1.85, 1.55)]),
            Some(0)
        );
        // Damping costs nothing: the lower μ, and of two within
        // dk_tolerance the earlier.
        assert_eq!(
            chosen(&[
                row(1, 0.978, 1.155, 1.001),
                row(2, 0.918, 1.166, 1.001),
                row(3, 0.918 * (1.0 - 0.5e-3), 1.166, 1.001),
            ]),
            Some(1)
        );
        // No well-damped iterate with μ < 1: the best damped of those.
        let (i, reason) = choose(
            &[
                row(1, 0.9, 2.5, 1.3),
                row(2, 0.8, 3.0, 2.0),
                row(3, 1.2, 1.1, 1.0),
            ],
            &options,
        )
        .unwrap();
        assert_eq!(i, 0, "{reason}");
        assert!(reason.contains("best damped"), "{reason}");
        // None with μ < 1: the lowest μ, failed rows ignored.
        let failed = DkIteration {
            index: 3,
            dscale_order: Some(2),
            controller_order: None,
            gamma: None,
            outcome: IterationOutcome::Failed {
                stage: DkStage::HinfStep,
                cause: "no feasible γ".to_string(),
            },
        };
        assert_eq!(
            chosen(&[row(1, 1.5, 1.1, 1.0), row(2, 1.2, 1.9, 1.6), failed.clone()]),
            Some(1)
        );
        assert_eq!(chosen(&[failed]), None);
    }

    #[test]
    fn rational_dscale_realizes_the_fitted_function() {
        // A d(ω) with poles and zeros three decades apart, sampled on the
        // default grid.
        let omegas = crate::synth::mu::log_spaced_grid(1e-3, 314.0, 200).unwrap();
        let truth = |w: f64| {
            let s = Complex64::new(0.0, w);
            ((s + 0.01) * (s * s + s * 4.0 + 400.0) / ((s + 1.0) * (s * s + s * 0.2 + 4.0))).norm()
                * 2.0
        };
        let d: Vec<f64> = omegas.iter().map(|&w| truth(w)).collect();
        let fit = fit_dscale(&omegas, &d, 4, 0.01).unwrap();
        assert_eq!(fit.order, 3);
        let ss = dscale_state_space(&fit).unwrap();
        assert_eq!(ss.order(), 3);
        assert!(ss.is_stable().unwrap());
        for &w in omegas.iter().step_by(17) {
            let s = Complex64::new(0.0, w);
            let (x, y) = (ss.eval(s).unwrap()[(0, 0)], fit.tf.eval(s));
            assert!((x - y).norm() <= 1e-9 * y.norm(), "ω = {w}: {x} vs {y}");
            assert!((x.norm().ln() - truth(w).ln()).abs() <= 0.01 + 1e-12);
        }
    }

    #[test]
    fn integrating_plant_is_handled() {
        // G = 5/(s(0.1s + 1)), W_M = 0.2(s + 1)/(0.01s + 1): the integrator
        // is a pole on the imaginary axis of P, stabilizable from u and
        // detectable from e; the DC gain is infinite, so the low-frequency
        // limit is 0.
        let ss = |num: Vec<f64>, den: Vec<f64>| {
            StateSpace::from_transfer_function(
                &TransferFunction::new(num, den, Domain::Continuous).unwrap(),
            )
            .unwrap()
        };
        let g = ss(vec![5.0], vec![0.1, 1.0, 0.0]);
        let w_m = ss(vec![0.2, 0.2], vec![0.01, 1.0]);
        let plant = generalized_plant(&g, &w_m, &WeightsConfig::paper()).unwrap();
        let limit = plant.low_frequency_limit.unwrap();
        assert!(limit.plant_dc_gain.is_infinite());
        assert_eq!(limit.performance_lower_bound, 0.0);
        let options = SynthesisOptions {
            dk_max_iterations: 3,
            frequency_max: 1e3,
            ..SynthesisOptions::default()
        };
        let mut rows = Vec::new();
        let result = dk_iteration(&plant, &options, &mut |r| rows.push(r.clone())).unwrap();
        print_table(&result);
        assert_eq!(rows, result.iterations);
        assert!(
            plant
                .close_loop(&result.controller.k)
                .unwrap()
                .is_stable()
                .unwrap()
        );
        assert!(result.peak_mu <= result.certified_mu_bound * (1.0 + 1e-3));
        // No P(0), but a floor: the plant needs no steady-state control
        // (1/G(0) = 0), so only the uncertainty term |W_M(0)| = 0.2 is left.
        let floor = result.dc_floor.floor().expect("a floor");
        assert!(floor.pole_at_dc);
        assert!((floor.value - 0.2).abs() <= 1e-9, "{}", floor.value);
    }

    #[test]
    fn low_dc_gain_is_reported_as_the_reason() {
        // |G(0)| ≈ 0.57 mm per unit duty: 1.1/|G(0)| ≈ 1.9 > 1.
        let plant = scaled_reference_plant(0.1);
        let limit = plant.low_frequency_limit.unwrap();
        assert!(limit.performance_lower_bound > 1.5);
        let options = SynthesisOptions {
            dk_max_iterations: 2,
            ..SynthesisOptions::default()
        };
        let mut rows = Vec::new();
        let result = dk_iteration_with(
            &plant,
            &options,
            &mut |r| rows.push(r.clone()),
            &ConstantDScale,
        )
        .unwrap();
        print_table(&result);
        assert_table_is_consistent(&plant, &options, &result, &rows);
        assert!(!result.robust_performance);
        assert!(
            result.verdict.contains("the DC gains forbid μ < 1"),
            "{}",
            result.verdict
        );
        // The whole structure's floor: |W_M(0)| + |W_u(0)|/|G(0)| > 1.
        let floor = result.dc_floor.floor().unwrap().value;
        let closed_form =
            limit.uncertainty_weight_dc + limit.control_weight_dc / limit.plant_dc_gain;
        assert!(
            (floor - closed_form).abs() <= 1e-6 * closed_form,
            "{floor} vs {closed_form}"
        );
        assert!(
            result.verdict.contains("the DC floor forbids μ < 1"),
            "{}",
            result.verdict
        );
    }
}
