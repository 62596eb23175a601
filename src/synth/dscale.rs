//! Rational fits of the D-scalings of μ analysis, for D-K iteration.
//!
//! [`crate::synth::mu::mu_sweep`] returns, for each block i and frequency ω_k,
//! the optimal scaling d_i(ω_k) > 0 (d_F = 1). D-K iteration needs each as a
//! transfer function d_i(s) that is stable, minimum-phase and **biproper**,
//! so that d_i(s) and 1/d_i(s) are both stable and proper: the scaled plant
//! is then formed in state space by scaling the Δ channels of block i by
//! d_i(s) on the z side and 1/d_i(s) on the w side (identity on the
//! performance block, whose d_F = 1, and on the measurement and control
//! channels). Only |d_i(jω)| matters for σ̄(D M D⁻¹): a diagonal unitary,
//! constant on each block, commutes with the structure.
//!
//! [`fit_dscale`] fits orders 0, 1, 2, … with
//! [`fit_minimum_phase_magnitude`] and returns the first whose largest log
//! error meets the tolerance, else the best one tried (\[BDGPS\] `musynfit`
//! does the same by hand). The tolerance bounds what the fit costs: if
//! |ln |d̂_i(jω)| − ln d_i(ω)| ≤ τ for every block, then with
//! D̂ = D E, E = diag(e_i) and |ln e_i| ≤ τ,
//! σ̄(D̂ M D̂⁻¹) = σ̄(E (D M D⁻¹) E⁻¹) ≤ e^{2τ} σ̄(D M D⁻¹).
//!
//! The D-K iteration takes its fits through [`DScaleFitter`]:
//! [`RationalDScale`] (the default, [`fit_dscale`] realized as a cascade of
//! first- and second-order biproper sections, accurate when the poles and
//! zeros span decades) or [`ConstantDScale`] (order 0, the constant-D
//! iteration).
//!
//! # References
//! - \[BDGPS\] G. Balas, J. Doyle, K. Glover, A. Packard, R. Smith, *μ-Analysis
//!   and Synthesis Toolbox*, MathWorks (`musynfit`, `fitmag`).
//! - \[ZDG96\] K. Zhou, J. Doyle, K. Glover, *Robust and Optimal Control*,
//!   1996, §11.4 (D-K iteration).

use serde::{Deserialize, Serialize};

use crate::lti::magnitude_fit::{
    MAX_MAGNITUDE_FIT_ORDER, MagnitudeFitError, MagnitudeFitOptions, fit_minimum_phase_magnitude,
};
use nalgebra::DMatrix;

use super::error::{self, SynthError};
use crate::lti::{Complex64, Domain, StateSpace, TransferFunction};

/// A D-scaling fitted by a rational function.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DScaleFit {
    /// d(s): continuous, stable, minimum-phase, biproper, d(0) > 0.
    pub tf: TransferFunction,
    /// The same d(s) as gain · Π(s − z_i)/Π(s − p_j): the accurate form for
    /// building realizations of d(s) and 1/d(s).
    pub gain: f64,
    pub zeros: Vec<Complex64>,
    pub poles: Vec<Complex64>,
    /// Numerator and denominator degree.
    pub order: usize,
    /// max_k |ln|d(jω_k)| − ln d_k| (natural log: 0.1 ≈ 10 % ≈ 0.87 dB)
    /// over the samples with positive weight.
    pub max_log_error: f64,
    /// Weighted RMS of the same errors.
    pub rms_log_error: f64,
    /// Whether `max_log_error` ≤ the tolerance asked for.
    pub meets_tolerance: bool,
}

/// What went wrong in a D-scale fit.
#[derive(Debug, Clone, thiserror::Error)]
pub enum DScaleError {
    #[error("D-scale fit: the tolerance must be finite and positive, got {tolerance}")]
    BadTolerance { tolerance: f64 },
    #[error("D-scale fit: maximum order {max_order} exceeds the fit's limit {limit}")]
    MaxOrderTooHigh { max_order: usize, limit: usize },
    #[error("D-scale fit: {0}")]
    Fit(#[from] MagnitudeFitError),
}

/// The lowest-order fit of `scalings[k]` = d(ω_k) whose largest log error
/// is at most `tolerance` (natural log), trying orders 0..=`max_order`; if
/// none meets it, the one with the smallest largest error. Frequencies are
/// in rad/s, positive and increasing; scalings positive. Orders above what
/// the samples determine, (points − 1)/2, are not tried.
pub fn fit_dscale(
    omegas: &[f64],
    scalings: &[f64],
    max_order: usize,
    tolerance: f64,
) -> Result<DScaleFit, DScaleError> {
    fit_dscale_weighted(omegas, scalings, None, max_order, tolerance)
}

/// [`fit_dscale`] with per-sample weights (≥ 0) on the squared log errors,
/// e.g. to favour the frequencies where μ is near its peak; samples with
/// weight 0 are ignored, also by the tolerance test.
pub fn fit_dscale_weighted(
    omegas: &[f64],
    scalings: &[f64],
    weights: Option<&[f64]>,
    max_order: usize,
    tolerance: f64,
) -> Result<DScaleFit, DScaleError> {
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(DScaleError::BadTolerance { tolerance });
    }
    if max_order > MAX_MAGNITUDE_FIT_ORDER {
        return Err(DScaleError::MaxOrderTooHigh {
            max_order,
            limit: MAX_MAGNITUDE_FIT_ORDER,
        });
    }
    let points = match weights {
        Some(w) => w.iter().filter(|&&w| w > 0.0).count(),
        None => omegas.len(),
    };
    let supported = points.saturating_sub(1) / 2;
    let mut best: Option<DScaleFit> = None;
    for order in 0..=max_order.min(supported) {
        let mut options = MagnitudeFitOptions::new(order);
        if let Some(w) = weights {
            options = options.with_weights(w.to_vec());
        }
        let fit = fit_minimum_phase_magnitude(omegas, scalings, &options)?;
        let candidate = DScaleFit {
            tf: fit.tf,
            gain: fit.gain,
            zeros: fit.zeros,
            poles: fit.poles,
            order,
            max_log_error: fit.max_log_error,
            rms_log_error: fit.rms_log_error,
            meets_tolerance: fit.max_log_error <= tolerance,
        };
        if candidate.meets_tolerance {
            return Ok(candidate);
        }
        if best
            .as_ref()
            .is_none_or(|b| candidate.max_log_error < b.max_log_error)
        {
            best = Some(candidate);
        }
    }
    // Order 0 is always tried, so `best` is set; the error is for form's sake.
    best.ok_or(DScaleError::Fit(MagnitudeFitError::TooFewPoints {
        order: 0,
        points,
        required: 1,
    }))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::mu::{BlockStructure, FullBlock, log_spaced_grid, mu_sweep};
    use nalgebra::DMatrix;

    fn c(re: f64, im: f64) -> Complex64 {
        Complex64::new(re, im)
    }

    fn assert_valid(fit: &DScaleFit) {
        assert_eq!(fit.tf.num_degree(), fit.order);
        assert_eq!(fit.tf.den_degree(), fit.order);
        for p in fit.tf.poles().unwrap() {
            assert!(p.re < 0.0, "pole {p}");
        }
        for z in fit.tf.zeros().unwrap() {
            assert!(z.re < 0.0, "zero {z}");
        }
        assert!(fit.tf.dc_gain() > 0.0);
    }

    /// d(ω) = 3|(jω + 1)/(jω + 10)| is exactly first order: order 0 cannot
    /// meet a 1 % tolerance (d varies tenfold), order 1 meets it exactly.
    #[test]
    fn smooth_first_order_scaling_gets_order_one() {
        let omegas = log_spaced_grid(1e-2, 1e3, 120).unwrap();
        let d: Vec<f64> = omegas
            .iter()
            .map(|&w| 3.0 * ((c(0.0, w) + 1.0) / (c(0.0, w) + 10.0)).norm())
            .collect();
        let fit = fit_dscale(&omegas, &d, 6, 0.01).unwrap();
        assert_eq!(fit.order, 1);
        assert!(fit.meets_tolerance);
        assert!(fit.max_log_error < 1e-8);
        assert_valid(&fit);
        // A constant scaling is order 0.
        let flat = vec![2.5; omegas.len()];
        let fit = fit_dscale(&omegas, &flat, 6, 0.01).unwrap();
        assert_eq!(fit.order, 0);
        assert!((fit.gain - 2.5).abs() < 1e-12);
    }

    /// A smooth scaling that is not rational (a sigmoid in log ω): the
    /// chosen order is the first that meets the tolerance, tighter
    /// tolerances need at least as high an order, and an unreachable one
    /// returns the best fit tried, flagged.
    #[test]
    fn order_follows_the_tolerance() {
        let omegas = log_spaced_grid(1e-2, 1e3, 150).unwrap();
        let d: Vec<f64> = omegas
            .iter()
            .map(|&w| (2.0 * (w / 3.0).log10().atan()).exp())
            .collect();
        let mut previous_order = 0;
        for tolerance in [0.3, 0.1, 0.03, 0.01, 0.003] {
            let fit = fit_dscale(&omegas, &d, 10, tolerance).unwrap();
            assert_valid(&fit);
            assert!(
                fit.meets_tolerance,
                "tolerance {tolerance}: {}",
                fit.max_log_error
            );
            assert!(fit.max_log_error <= tolerance);
            assert!(fit.order >= previous_order);
            if fit.order > 0 {
                let lower = fit_dscale(&omegas, &d, fit.order - 1, tolerance).unwrap();
                assert!(!lower.meets_tolerance, "order {} was enough", fit.order - 1);
            }
            previous_order = fit.order;
        }
        let capped = fit_dscale(&omegas, &d, 1, 1e-9).unwrap();
        assert!(!capped.meets_tolerance);
        assert!(capped.order <= 1);
        let order_zero = fit_dscale(&omegas, &d, 0, 1e-9).unwrap();
        assert!(capped.max_log_error <= order_zero.max_log_error);
    }

    /// The scalings of a real μ sweep, fitted within τ, give a D(s) whose
    /// scaled σ̄ stays within e^{2τ} of the μ upper bound at every frequency
    /// (module docs), checked with |d̂(jω)| from the transfer function.
    #[test]
    fn fitted_scalings_of_a_sweep_keep_the_bound() {
        let s = BlockStructure::new(vec![
            FullBlock { rows: 1, cols: 1 },
            FullBlock { rows: 2, cols: 1 },
        ])
        .unwrap();
        let omegas = log_spaced_grid(1e-2, 1e2, 81).unwrap();
        let response = |w: f64| {
            let jw = c(0.0, w);
            let p = c(1.0, 0.0) / (jw + 1.0);
            let q = c(2.0, 0.0) / (jw * jw + jw * 0.4 + 1.0);
            DMatrix::from_row_slice(3, 2, &[p, q, q * 0.5, p * 3.0, -p * q, c(0.2, 0.0) + p])
        };
        let responses: Vec<_> = omegas.iter().map(|&w| response(w)).collect();
        let sweep = mu_sweep(&omegas, &responses, &s, 1).unwrap();
        let d = sweep.block_scalings(0).unwrap();
        let tolerance = 0.02;
        let fit = fit_dscale(&omegas, &d, 8, tolerance).unwrap();
        assert!(fit.meets_tolerance, "max log error {}", fit.max_log_error);
        assert_valid(&fit);
        for (k, (&w, m)) in omegas.iter().zip(&responses).enumerate() {
            let dk = fit.tf.eval(c(0.0, w)).norm();
            let mut scaled = m.clone();
            scaled[(0, 1)] *= dk;
            scaled[(1, 0)] /= dk;
            scaled[(2, 0)] /= dk;
            let value = scaled.svd(false, false).singular_values.max();
            assert!(value <= sweep.upper[k] * (2.0 * tolerance).exp() * (1.0 + 1e-12));
        }
    }

    #[test]
    fn weights_exclude_samples() {
        let omegas = log_spaced_grid(1e-1, 1e2, 60).unwrap();
        let mut d: Vec<f64> = omegas
            .iter()
            .map(|&w| ((c(0.0, w) + 2.0) / (c(0.0, w) + 20.0)).norm())
            .collect();
        let mut weights = vec![1.0; d.len()];
        d[30] *= 100.0;
        weights[30] = 0.0;
        let fit = fit_dscale_weighted(&omegas, &d, Some(&weights), 4, 1e-6).unwrap();
        assert_eq!(fit.order, 1);
        assert!(fit.max_log_error < 1e-6);
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        let omegas = [1.0, 2.0, 3.0];
        let d = [1.0, 1.0, 1.0];
        for tolerance in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                fit_dscale(&omegas, &d, 2, tolerance),
                Err(DScaleError::BadTolerance { .. })
            ));
        }
        assert!(matches!(
            fit_dscale(&omegas, &d, MAX_MAGNITUDE_FIT_ORDER + 1, 0.1),
            Err(DScaleError::MaxOrderTooHigh { .. })
        ));
        assert!(matches!(
            fit_dscale(&omegas, &[1.0, -1.0, 1.0], 2, 0.1),
            Err(DScaleError::Fit(MagnitudeFitError::BadMagnitude {
                index: 1,
                ..
            }))
        ));
        assert!(matches!(
            fit_dscale(&[], &[], 2, 0.1),
            Err(DScaleError::Fit(MagnitudeFitError::TooFewPoints { .. }))
        ));
        // Three samples support order 1 at most; asking for more is not an error.
        let fit = fit_dscale(&omegas, &[1.0, 2.0, 3.0], 5, 1e-12).unwrap();
        assert!(fit.order <= 1);
    }
}
