//! Small dense helpers for synthesis: guarded SVDs and symmetric
//! eigenvalues (every iterative nalgebra routine is called with an iteration
//! cap), block assembly.

use nalgebra::{DMatrix, SVD, SymmetricEigen};
use num_complex::Complex64;

use crate::linalg::Svd;
use crate::synth::error::SynthError;

fn iteration_cap(rows: usize, cols: usize) -> usize {
    100 * (rows.max(cols) + 10)
}

/// The full SVD (U, σ descending, Vᵀ) of a real matrix: the checked SVD
/// of `linalg` (nalgebra's own can return wrong singular values with
/// vectors), whose vectors are always there.
pub(crate) fn svd_full(what: &'static str, m: &DMatrix<f64>) -> Result<Svd<f64>, SynthError> {
    crate::linalg::svd(m).map_err(crate::synth::error::linalg(what))
}

/// The singular values (in no stated order) of nalgebra's values-only SVD,
/// with its iteration cap; no convergence is an error naming `what`.
fn nalgebra_singular_values<T: nalgebra::ComplexField<RealField = f64>>(
    what: &'static str,
    m: &DMatrix<T>,
) -> Result<nalgebra::DVector<f64>, SynthError> {
    let (rows, cols) = m.shape();
    SVD::try_new(
        m.clone(),
        false,
        false,
        f64::EPSILON,
        iteration_cap(rows, cols),
    )
    .map(|svd| svd.singular_values)
    .ok_or(SynthError::NoConvergence {
        algorithm: "SVD",
        what,
        rows,
        cols,
    })
}

/// Singular values, descending (empty for an empty matrix).
pub(crate) fn singular_values(
    what: &'static str,
    m: &DMatrix<f64>,
) -> Result<Vec<f64>, SynthError> {
    if m.is_empty() {
        return Ok(Vec::new());
    }
    let singular = nalgebra_singular_values(what, m)?;
    let mut values: Vec<f64> = singular.iter().copied().collect();
    values.sort_by(|a, b| b.total_cmp(a));
    Ok(values)
}

/// Largest singular value (0 for an empty matrix).
pub(crate) fn max_singular_value(what: &'static str, m: &DMatrix<f64>) -> Result<f64, SynthError> {
    Ok(singular_values(what, m)?.first().copied().unwrap_or(0.0))
}

/// Smallest singular value of a complex matrix with at least as many
/// columns as rows, or as many rows as columns (min(rows, cols) of them).
pub(crate) fn min_singular_value_complex(
    what: &'static str,
    m: &DMatrix<Complex64>,
) -> Result<f64, SynthError> {
    let (rows, cols) = m.shape();
    if rows == 0 || cols == 0 {
        return Ok(0.0);
    }
    let singular = nalgebra_singular_values(what, m)?;
    Ok(singular.iter().copied().fold(f64::INFINITY, f64::min))
}

/// Largest singular value of a complex matrix (0 for an empty one):
/// [`crate::lti::max_singular_value_complex`], the crate's one
/// implementation, its error naming `what`.
pub(crate) fn max_singular_value_complex(
    what: &'static str,
    m: &DMatrix<Complex64>,
) -> Result<f64, SynthError> {
    crate::lti::max_singular_value_complex(m).map_err(crate::synth::error::lti(what))
}

/// Eigenvalues of a symmetric matrix (of its symmetric part), ascending.
pub(crate) fn symmetric_eigenvalues(
    what: &'static str,
    m: &DMatrix<f64>,
) -> Result<Vec<f64>, SynthError> {
    let n = m.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    let sym = (m + m.transpose()) * 0.5;
    let eig = SymmetricEigen::try_new(sym, f64::EPSILON, iteration_cap(n, n)).ok_or(
        SynthError::NoConvergence {
            algorithm: "symmetric eigenvalue iteration",
            what,
            rows: n,
            cols: n,
        },
    )?;
    let mut values: Vec<f64> = eig.eigenvalues.iter().copied().collect();
    values.sort_by(f64::total_cmp);
    Ok(values)
}

pub(crate) use crate::linalg::{hcat, vcat};
