//! The H∞ assumptions of a generalized plant (\[GD88\], \[ZDG96\] ch. 17),
//! checked before synthesis with the facts behind each.
//!
//! A1 (A, B2) stabilizable and A2 (C2, A) detectable by the PBH test at
//! every eigenvalue with Re λ ≥ −tol; A3 D12 full column rank and A4 D21
//! full row rank by their singular values; A5 P12 = (A, B2, C1, D12) and A6
//! P21 = (A, B1, C2, D21) without invariant zeros on the imaginary axis
//! (their rank conditions for all ω).
//!
//! # References
//! - \[GD88\] K. Glover, J. C. Doyle, Systems & Control Letters 11, 1988.
//! - \[ZDG96\] K. Zhou, J. C. Doyle, K. Glover, *Robust and Optimal Control*,
//!   1996, ch. 3 (PBH tests, system matrix and zeros), ch. 17 (assumptions).

use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::GeneralizedPlant;
use crate::lti::{Domain, StateSpace};
use crate::synth::dense::{self, hcat, vcat};
use crate::synth::error::{self, Assumption, SynthError};

/// The facts behind each assumption of [`check_hinf_assumptions`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AssumptionReport {
    /// Eigenvalues of A with Re λ ≥ −tol that were PBH-tested, with
    /// σ_min[A − λI, B2] (relative to ‖[A B2]‖) for A1.
    pub a1_tested_modes: Vec<(Complex64, f64)>,
    /// The same for (C2, A), A2: σ_min[A − λI; C2] relative to ‖[A; C2]‖.
    pub a2_tested_modes: Vec<(Complex64, f64)>,
    /// Singular values of D12 (A3).
    pub d12_singular_values: Vec<f64>,
    /// Singular values of D21 (A4).
    pub d21_singular_values: Vec<f64>,
    /// Invariant zeros of P12 = (A, B2, C1, D12) (A5).
    pub p12_zeros: Vec<Complex64>,
    /// Invariant zeros of P21 = (A, B1, C2, D21) (A6).
    pub p21_zeros: Vec<Complex64>,
    /// The smallest |Re z|/max(1, |z|) over the zeros of P12 and P21: how
    /// close the problem is to violating A5/A6 (∞ without zeros).
    pub min_zero_axis_distance: f64,
}

/// Relative tolerance of the rank decisions of the assumption checks: a
/// rank is deficient when σ_min ≤ this·‖·‖. √ε: eigenvalues of a defective
/// mode are computed to about ε^{1/2} for a 2×2 Jordan block.
pub const ASSUMPTION_TOLERANCE: f64 = 1.490_116_119_384_765_6e-8;

/// Checks A1–A6 of \[GD88\]/\[ZDG96\] ch. 17 (module docs); the error names the
/// assumption that fails with the offending mode, zero or singular values.
pub fn check_hinf_assumptions(plant: &GeneralizedPlant) -> Result<AssumptionReport, SynthError> {
    let tol = ASSUMPTION_TOLERANCE;
    // The rank tests are relative to ‖A‖, which is meaningless for a plant
    // whose time constants span 40 s to 1 ms unless its states are balanced
    // first (TB01ID-like, exact powers of two: the tests are unchanged in
    // exact arithmetic).
    let scaled = GeneralizedPlant {
        p: plant.p.state_scaling().0,
        ..plant.clone()
    };
    let plant = &scaled;
    let a = &plant.p.a;
    let n = a.nrows();
    let (b1, b2, c1, c2) = (plant.b1(), plant.b2(), plant.c1(), plant.c2());
    let (d12, d21) = (plant.d12(), plant.d21());
    let fail = |assumption, detail: String| SynthError::AssumptionViolated { assumption, detail };

    let d12_singular_values = dense::singular_values("D12", &d12)?;
    let d12_norm = d12_singular_values.first().copied().unwrap_or(0.0);
    if d12.ncols() > d12.nrows()
        || d12_singular_values
            .last()
            .is_none_or(|&s| s <= tol * d12_norm.max(f64::MIN_POSITIVE))
    {
        return Err(fail(
            Assumption::A3D12FullColumnRank,
            format!(
                "D12 is {}×{} with singular values {:?}",
                d12.nrows(),
                d12.ncols(),
                d12_singular_values
            ),
        ));
    }
    let d21_singular_values = dense::singular_values("D21", &d21)?;
    let d21_norm = d21_singular_values.first().copied().unwrap_or(0.0);
    if d21.nrows() > d21.ncols()
        || d21_singular_values
            .last()
            .is_none_or(|&s| s <= tol * d21_norm.max(f64::MIN_POSITIVE))
    {
        return Err(fail(
            Assumption::A4D21FullRowRank,
            format!(
                "D21 is {}×{} with singular values {:?}",
                d21.nrows(),
                d21.ncols(),
                d21_singular_values
            ),
        ));
    }

    let eigenvalues = crate::linalg::eigenvalues(a).map_err(error::linalg("eigenvalues of A"))?;
    let candidates: Vec<Complex64> = eigenvalues
        .iter()
        .copied()
        // Only modes on or right of the imaginary axis (to rounding, relative
        // to the mode's own size) need controllability from u; a slow stable
        // weight pole such as W_e's −0.025 must not be mistaken for one.
        .filter(|l| l.re >= -tol * l.norm().max(1.0) && l.im >= 0.0)
        .collect();
    let to_complex = |m: &DMatrix<f64>| m.map(|x| Complex64::new(x, 0.0));
    let ab_norm = hcat(&[a, &b2]).norm().max(f64::MIN_POSITIVE);
    let ac_norm = vcat(&[a, &c2]).norm().max(f64::MIN_POSITIVE);
    let mut a1_tested_modes = Vec::new();
    let mut a2_tested_modes = Vec::new();
    for &lambda in &candidates {
        let shifted = to_complex(a) - DMatrix::<Complex64>::identity(n, n) * lambda;
        let mut controllability = DMatrix::zeros(n, n + b2.ncols());
        controllability.view_mut((0, 0), (n, n)).copy_from(&shifted);
        controllability
            .view_mut((0, n), (n, b2.ncols()))
            .copy_from(&to_complex(&b2));
        let sigma = dense::min_singular_value_complex("[A − λI, B2]", &controllability)? / ab_norm;
        a1_tested_modes.push((lambda, sigma));
        if sigma <= tol {
            return Err(fail(
                Assumption::A1Stabilizable,
                format!(
                    "the mode λ = {lambda} (Re λ ≥ 0) is uncontrollable from u: σ_min[A − λI, B2]/‖[A B2]‖ = {sigma:e}"
                ),
            ));
        }
        let mut observability = DMatrix::zeros(n + c2.nrows(), n);
        observability.view_mut((0, 0), (n, n)).copy_from(&shifted);
        observability
            .view_mut((n, 0), (c2.nrows(), n))
            .copy_from(&to_complex(&c2));
        let sigma = dense::min_singular_value_complex("[A − λI; C2]", &observability)? / ac_norm;
        a2_tested_modes.push((lambda, sigma));
        if sigma <= tol {
            return Err(fail(
                Assumption::A2Detectable,
                format!(
                    "the mode λ = {lambda} (Re λ ≥ 0) is unobservable from y: σ_min[A − λI; C2]/‖[A; C2]‖ = {sigma:e}"
                ),
            ));
        }
    }

    let zeros_of = |b: &DMatrix<f64>, c: &DMatrix<f64>, d: &DMatrix<f64>, what| {
        StateSpace::new(
            a.clone(),
            b.clone(),
            c.clone(),
            d.clone(),
            Domain::Continuous,
        )
        .and_then(|s| s.zeros())
        .map_err(error::lti(what))
    };
    let p12_zeros = zeros_of(&b2, &c1, &d12, "zeros of P12")?;
    let p21_zeros = zeros_of(&b1, &c2, &d21, "zeros of P21")?;
    let axis_distance = |z: &Complex64| z.re.abs() / z.norm().max(1.0);
    let mut min_zero_axis_distance = f64::INFINITY;
    for (zeros, assumption, what) in [
        (&p12_zeros, Assumption::A5NoImaginaryAxisZerosP12, "P12"),
        (&p21_zeros, Assumption::A6NoImaginaryAxisZerosP21, "P21"),
    ] {
        for z in zeros {
            let distance = axis_distance(z);
            min_zero_axis_distance = min_zero_axis_distance.min(distance);
            if distance <= tol {
                return Err(fail(
                    assumption,
                    format!(
                        "{what} has the invariant zero {z} on the imaginary axis (|Re z|/max(1, |z|) = {distance:e}); a weight with a pole on the axis (an integrator) causes this"
                    ),
                ));
            }
        }
    }
    Ok(AssumptionReport {
        a1_tested_modes,
        a2_tested_modes,
        d12_singular_values,
        d21_singular_values,
        p12_zeros,
        p21_zeros,
        min_zero_axis_distance,
    })
}
