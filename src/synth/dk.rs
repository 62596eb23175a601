//! D-K iteration (\[paper\] §3, eq. (12); \[ZDG96\] §11.? / \[BDGPS\] `dkit`):
//! alternate H∞ synthesis on the D-scaled plant with μ analysis of the
//! unscaled closed loop.
//!
//! # The iteration
//! With P the generalized plant and Δ_P = diag(Δ, Δ_p) its block structure:
//!
//! 1. **K step.** K_i = the H∞ controller of the scaled plant
//!    P_i = diag(D_L, I) P diag(D_R⁻¹, I) (P_1 = P), by the γ-iteration of
//!    [`super::hinf`] (every γ verified on the closed loop); γ_i ≥
//!    ‖D_L F_l(P, K_i) D_R⁻¹‖∞ ≥ sup_ω μ.
//! 2. **μ step.** M = F_l(P, K_i) on the frequency grid (default 200
//!    log-spaced points up to the Nyquist frequency π/Ts of the discrete
//!    models), μ bounds by [`super::mu::mu_sweep`]: the upper bound's
//!    optimal scalings d(ω_k) are kept. Robust stability is the μ of the Δ
//!    block alone (|M11|), nominal performance the σ̄ of the performance
//!    block (‖[W_e S; W_u KS]‖∞ on the grid).
//! 3. **D step.** Each d(ω) (every block but the last, whose scaling is 1)
//!    is fitted by a stable, minimum-phase, biproper d(s)
//!    ([`super::dscale::fit_dscale`]); the next plant is P scaled by them
//!    ([`GeneralizedPlant::scaled`]). Since the d's act only on the (z, w)
//!    channels, the new controller also closes the loop around P.
//!
//! It stops when peak μ decreases by less than `dk_tolerance` (relative)
//! or after `dk_max_iterations`, and keeps the iteration with the lowest
//! peak μ. Each iteration is one row of the paper's Table 1 (controller
//! order, D-scale order, achieved γ, peak μ).
//!
//! # Why μ < 1 may be out of reach
//! At ω → 0 every controller has ‖[W_e S; W_u KS]‖ ≥ a·b/√(b² + a²|G(0)|²)
//! ([`super::generalized_plant::LowFrequencyLimit`]); with the default
//! weights that is ≈ 1.1/|G(0)|, so a plant whose DC gain is below about
//! 1.1 cannot reach robust performance whatever the iteration does. The
//! result's [`DkResult::verdict`] says which limit is active.
//!
//! # References
//! - \[paper\] Kralev, Mitov, Slavov 2021, §3, eqs. (11)–(12), Table 1.
//! - \[ZDG96\] ch. 11 (μ, D-scalings), §11.? (D-K iteration).
//! - \[BDGPS\] G. Balas, J. Doyle, K. Glover, A. Packard, R. Smith,
//!   *μ-Analysis and Synthesis Toolbox*, MathWorks (`dkit`).
//! - \[SP05\] S. Skogestad, I. Postlethwaite, *Multivariable Feedback
//!   Control*, 2nd ed., §8.12 (DK-iteration).

use serde::{Deserialize, Serialize};

use num_complex::Complex64;

use super::dscale::{DScaleFit, fit_dscale};
use super::error::{self, SynthError};
use super::generalized_plant::{GeneralizedPlant, LowFrequencyLimit};
use super::hinf::dense;
use super::hinf::{HinfController, gamma_iteration};
use super::mu::{MuSweep, log_spaced_grid, mu_sweep};
use super::options::SynthesisOptions;
use nalgebra::DMatrix;

use crate::lti::{Domain, StateSpace, TransferFunction};

/// One row of the paper's Table 1, with the μ analysis behind it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DkIteration {
    /// 1, 2, …
    pub index: usize,
    /// Order of the H∞ controller of this iteration (= the scaled plant's).
    pub controller_order: usize,
    /// Total order of the D-scalings in the plant this controller was
    /// designed for (0 in the first iteration).
    pub dscale_order: usize,
    /// The γ the H∞ step achieved on the scaled plant.
    pub gamma: f64,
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
    /// The μ sweep.
    pub mu: MuSweep,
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
    /// Table 1: every iteration in order.
    pub iterations: Vec<DkIteration>,
    /// Index into `iterations` of the lowest peak μ.
    pub best: usize,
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
    let structure = &plant.block_structure;
    let mut scaled = plant.clone();
    let mut scalings: Vec<BlockScaling> = Vec::new();
    let mut iterations: Vec<DkIteration> = Vec::new();
    let mut best: Option<(usize, HinfController, Vec<BlockScaling>, GeneralizedPlant)> = None;
    let mut hint = None;
    let mut stop_reason = format!(
        "reached the maximum of {} iterations",
        options.dk_max_iterations
    );
    for index in 1..=options.dk_max_iterations {
        let controller = match gamma_iteration(&scaled, options, hint) {
            Ok(c) => c,
            Err(e) if best.is_some() => {
                stop_reason = format!("the H∞ step of iteration {index} failed: {e}");
                break;
            }
            Err(e) => return Err(e),
        };
        let analysis = analyse(plant, &controller.k, &omegas, options.seed)?;
        let row = DkIteration {
            index,
            controller_order: controller.k.order(),
            dscale_order: scalings.iter().map(|s| s.order).sum(),
            gamma: controller.gamma,
            peak_mu: analysis.sweep.peak_upper,
            peak_mu_lower: analysis.sweep.peak_lower,
            peak_frequency: analysis.sweep.peak_frequency,
            robust_stability_peak: analysis.robust_stability_peak,
            nominal_performance_peak: analysis.nominal_performance_peak,
            mu: analysis.sweep,
        };
        progress(&row);
        let peak = row.peak_mu;
        let previous = iterations.last().map(|r: &DkIteration| r.peak_mu);
        let improved = best
            .as_ref()
            .is_none_or(|(b, ..)| peak < iterations[*b].peak_mu);
        let scaling_weights: Vec<Vec<f64>> = row.mu.scalings.clone();
        iterations.push(row);
        if improved {
            best = Some((
                iterations.len() - 1,
                controller,
                scalings.clone(),
                scaled.clone(),
            ));
        }
        if let Some(previous) = previous
            && previous - peak <= options.dk_tolerance * previous
        {
            stop_reason = format!(
                "peak μ went from {previous:.6} to {peak:.6}, a decrease of less than {} (relative)",
                options.dk_tolerance
            );
            break;
        }
        if index == options.dk_max_iterations {
            break;
        }
        // The D step.
        let mut next = Vec::with_capacity(structure.len() - 1);
        let mut failed = None;
        for block in 0..structure.len() - 1 {
            let d: Vec<f64> = scaling_weights.iter().map(|s| s[block]).collect();
            match fitter.fit(&omegas, &d, options.dscale_max_order) {
                Ok(d) => next.push(BlockScaling {
                    block,
                    order: d.order(),
                    d,
                }),
                Err(e) => {
                    failed = Some(format!(
                        "the D-scale fit of block {block} after iteration {index} failed: {e}"
                    ));
                    break;
                }
            }
        }
        if let Some(reason) = failed {
            stop_reason = reason;
            break;
        }
        scaled = plant.scaled(&next.iter().map(|s| s.d.clone()).collect::<Vec<_>>())?;
        scaled.sample_time = plant.sample_time;
        scalings = next;
        hint = Some(peak);
    }
    let (best, controller, dscales, scaled_plant) = best.ok_or_else(|| SynthError::DkFailed {
        reason: "no iteration completed".to_string(),
    })?;
    let chosen = &iterations[best];
    let certified_mu_bound = controller.closed_loop_norm;
    let (mut verdict, robust_performance) = verdict(chosen, plant.low_frequency_limit.as_ref());
    if certified_mu_bound < 1.0 {
        verdict.push_str(&format!(
            "; at every frequency (not only the grid) μ ≤ ‖D_L F_l(P, K) D_R⁻¹‖∞ = {certified_mu_bound:.4} < 1"
        ));
    }
    Ok(DkResult {
        best,
        peak_mu: chosen.peak_mu,
        certified_mu_bound,
        robust_stability_peak: chosen.robust_stability_peak,
        nominal_performance_peak: chosen.nominal_performance_peak,
        controller,
        dscales,
        scaled_plant,
        omegas,
        low_frequency_limit: plant.low_frequency_limit,
        stop_reason,
        robust_performance,
        verdict,
        iterations,
    })
}

/// Why peak μ is or is not below 1 (module docs).
fn verdict(row: &DkIteration, limit: Option<&LowFrequencyLimit>) -> (String, bool) {
    let peak = row.peak_mu;
    if peak < 1.0 {
        return (
            format!(
                "peak μ = {peak:.4} < 1 at ω = {:.4} rad/s: robust performance holds on the grid (robust stability {:.4}, nominal performance {:.4})",
                row.peak_frequency, row.robust_stability_peak, row.nominal_performance_peak
            ),
            true,
        );
    }
    let mut reasons = vec![format!(
        "peak μ = {peak:.4} ≥ 1 at ω = {:.4} rad/s",
        row.peak_frequency
    )];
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
        let (g, w_m) = crate::synth::models::discrete_models_from_json(include_str!(
            "../../tests/data/synth/spool_reference.json"
        ))
        .unwrap();
        let ts = g.domain.sample_time().unwrap();
        let g = TransferFunction::new(
            g.num.iter().map(|c| c * gain).collect(),
            g.den.clone(),
            g.domain,
        )
        .unwrap();
        let plant =
            generalized_plant_from_models(&g, &w_m, &WeightsConfig::default(), None).unwrap();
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
        result: &DkResult,
        rows: &[DkIteration],
    ) {
        assert_eq!(rows, &result.iterations[..], "progress saw every row");
        let best = &result.iterations[result.best];
        for (i, row) in result.iterations.iter().enumerate() {
            assert_eq!(row.index, i + 1);
            // γ bounds ‖D_L M D_R⁻¹‖∞ (to the closed-loop tolerance), which
            // bounds the scaled σ̄ at every ω, which bounds the μ upper bound
            // (to its certified optimality gap).
            assert!(
                row.peak_mu <= row.gamma * (1.0 + 1e-3) * (1.0 + 1e-3),
                "iteration {}: peak μ {} above γ {}",
                row.index,
                row.peak_mu,
                row.gamma
            );
            assert!(row.peak_mu_lower <= row.peak_mu * (1.0 + 1e-12));
            assert!(row.robust_stability_peak <= row.peak_mu * (1.0 + 1e-9));
            assert!(row.nominal_performance_peak <= row.peak_mu * (1.0 + 1e-9));
            assert!(best.peak_mu <= row.peak_mu);
            assert_eq!(row.controller_order, plant.order() + 2 * row.dscale_order);
        }
        assert_eq!(result.peak_mu, best.peak_mu);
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

    #[test]
    fn spool_reference_reaches_robust_performance_with_constant_scalings() {
        let plant = spool_reference_plant();
        let mut rows = Vec::new();
        let result = dk_iteration_with(
            &plant,
            &SynthesisOptions::default(),
            &mut |r| rows.push(r.clone()),
            &ConstantDScale,
        )
        .unwrap();
        assert_table_is_consistent(&plant, &result, &rows);
        assert!(result.robust_performance, "{}", result.verdict);
        assert!(result.peak_mu < 1.0);
        // The iteration improves on plain H∞ (iteration 1).
        assert!(result.peak_mu <= result.iterations[0].peak_mu);
    }

    #[test]
    fn spool_reference_reaches_robust_performance_with_rational_scalings() {
        let plant = spool_reference_plant();
        let options = SynthesisOptions::default();
        let mut rows = Vec::new();
        let result = dk_iteration(&plant, &options, &mut |r| rows.push(r.clone())).unwrap();
        for r in &result.iterations {
            eprintln!(
                "TABLE {} | order {} | D order {} | γ {:.4} | μ {:.4} (lower {:.4}) at {:.3} rad/s | RS {:.4} | NP {:.4}",
                r.index,
                r.controller_order,
                r.dscale_order,
                r.gamma,
                r.peak_mu,
                r.peak_mu_lower,
                r.peak_frequency,
                r.robust_stability_peak,
                r.nominal_performance_peak
            );
        }
        eprintln!("TABLE {} / {}", result.stop_reason, result.verdict);
        assert_table_is_consistent(&plant, &result, &rows);
        assert!(result.robust_performance, "{}", result.verdict);
        assert!(result.peak_mu <= result.iterations[0].peak_mu);
        for scaling in &result.dscales {
            assert!(scaling.order <= options.dscale_max_order);
            assert!(scaling.d.is_stable().unwrap());
        }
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
        let plant = generalized_plant(&g, &w_m, &WeightsConfig::default()).unwrap();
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
        assert_eq!(rows, result.iterations);
        assert!(
            plant
                .close_loop(&result.controller.k)
                .unwrap()
                .is_stable()
                .unwrap()
        );
        assert!(result.peak_mu <= result.certified_mu_bound * (1.0 + 1e-3));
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
        assert_table_is_consistent(&plant, &result, &rows);
        assert!(!result.robust_performance);
        assert!(
            result.verdict.contains("the DC gains forbid μ < 1"),
            "{}",
            result.verdict
        );
    }
}
