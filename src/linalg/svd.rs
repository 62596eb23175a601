//! A checked singular value decomposition M = U Σ Vᴴ (real or complex).
//!
//! nalgebra 0.35's implicit-shift SVD can return wrong singular values, and
//! vectors that do not reconstruct M, depending on which vectors are asked
//! for (nalgebra issues #983 and #1211). Seen here: for a 24×24 product of
//! Gramian factors (balanced truncation of a random 24-state system) it gave
//! σ₃ = 24.471 instead of 24.277 when U and V were computed, with
//! ‖UΣVᵀ − M‖_F/‖M‖_F = 1.4e-2, and a truncation error 1000 times its
//! bound.
//!
//! So the decomposition is always computed with both vector sets and
//! accepted only when it is backward stable and orthonormal:
//!
//! ```text
//! ‖U Σ Vᴴ − M‖_F ≤ τ ‖M‖_F,   ‖UᴴU − I‖_F ≤ τ,   ‖VᴴV − I‖_F ≤ τ,
//! τ = 64 · max(m, n) · ε,
//! ```
//!
//! the accuracy a backward-stable SVD attains (\[GVL13\] §8.6.3). A
//! decomposition that fails the test is recomputed for P M with P a seeded
//! random orthogonal matrix (the singular values of P M are those of M, and
//! U = Pᵀ U′), which moves the iteration off the path that failed. After
//! [`SVD_ATTEMPTS`] tries the most accurate one is returned if its defect is
//! below [`ACCEPTABLE_DEFECT`]; otherwise the one-sided Jacobi SVD computes
//! it (checked the same way), and only if that fails too is the result an
//! error, never a wrong answer.
//!
//! # References
//! - \[GVL13\] G. H. Golub, C. F. Van Loan, *Matrix Computations*, 4th ed.,
//!   2013, §8.6 (the SVD algorithm and its backward stability; §8.6.4
//!   one-sided Jacobi).
//! - \[DV92\] J. Demmel, K. Veselić, "Jacobi's method is more accurate than
//!   QR", SIAM J. Matrix Anal. Appl. 13(4), 1992.

use nalgebra::{ComplexField, DMatrix, DVector, SVD};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::LinalgError;

/// How many decompositions (the first on M itself) are tried.
pub const SVD_ATTEMPTS: usize = 4;

/// The largest defect accepted when no attempt reaches τ. nalgebra's SVD is
/// not always backward stable to τ: on matrices near a multiple of I (such
/// as I − A·Ts/2 in Tustin's map) its defect reaches 1e-12…3e-11, which
/// still gives every singular value to about that relative accuracy. The
/// failures this module guards against are of order 1e-2; √ε ≈ 1.5e-8
/// separates the two by decades on every case seen.
pub const ACCEPTABLE_DEFECT: f64 = 1.5e-8;

/// A checked SVD: `m = u · diag(singular_values) · v_t`, singular values in
/// descending order.
#[derive(Debug, Clone)]
pub struct Svd<T: ComplexField> {
    pub u: DMatrix<T>,
    pub singular_values: DVector<f64>,
    pub v_t: DMatrix<T>,
}

/// Iteration cap of one nalgebra SVD: the implicit-shift QR needs a few
/// sweeps per singular value.
fn iteration_cap(rows: usize, cols: usize) -> usize {
    100 * (rows.max(cols) + 10)
}

/// A Haar-like random orthogonal matrix: Q of the QR factors of a Gaussian
/// matrix, seeded so that every run tries the same rotations.
fn random_orthogonal(n: usize, seed: u64) -> DMatrix<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let g = DMatrix::from_fn(n, n, |_, _| rng.sample::<f64, _>(StandardNormal));
    g.qr().q()
}

/// The backward error and loss of orthonormality of a decomposition.
fn defect<T: ComplexField<RealField = f64>>(
    m: &DMatrix<T>,
    u: &DMatrix<T>,
    sigma: &DVector<f64>,
    v_t: &DMatrix<T>,
) -> f64 {
    let k = sigma.len();
    let mut scaled = u.clone();
    for j in 0..k {
        let s = T::from_real(sigma[j]);
        for i in 0..scaled.nrows() {
            scaled[(i, j)] *= s.clone();
        }
    }
    let norm = m.norm().max(f64::MIN_POSITIVE);
    let backward = (scaled * v_t - m).norm() / norm;
    let orthonormal = |q: &DMatrix<T>| (q.adjoint() * q - DMatrix::<T>::identity(k, k)).norm();
    backward
        .max(orthonormal(u))
        .max(orthonormal(&v_t.adjoint()))
}

/// The checked SVD of `m` (module docs). An empty matrix has an empty SVD.
pub fn svd<T: ComplexField<RealField = f64>>(m: &DMatrix<T>) -> Result<Svd<T>, LinalgError> {
    let (rows, cols) = m.shape();
    if m.iter().any(|x| !x.clone().is_finite()) {
        return Err(LinalgError::NotFinite {
            what: "the matrix of the SVD",
        });
    }
    let k = rows.min(cols);
    if k == 0 {
        return Ok(Svd {
            u: DMatrix::zeros(rows, 0),
            singular_values: DVector::zeros(0),
            v_t: DMatrix::zeros(0, cols),
        });
    }
    let tolerance = 64.0 * rows.max(cols) as f64 * f64::EPSILON;
    let mut best: Option<(f64, Svd<T>)> = None;
    for attempt in 0..SVD_ATTEMPTS {
        let rotation = (attempt > 0).then(|| random_orthogonal(rows, attempt as u64));
        let rotated = match &rotation {
            Some(p) => p.map(T::from_real) * m,
            None => m.clone(),
        };
        let Some(decomposition) = SVD::try_new(
            rotated.clone(),
            true,
            true,
            f64::EPSILON,
            iteration_cap(rows, cols),
        ) else {
            continue;
        };
        let (Some(u), Some(v_t)) = (decomposition.u, decomposition.v_t) else {
            continue;
        };
        let sigma = decomposition.singular_values;
        let error = defect(&rotated, &u, &sigma, &v_t);
        if !error.is_finite() {
            continue;
        }
        let u = match &rotation {
            Some(p) => p.transpose().map(T::from_real) * u,
            None => u,
        };
        if error <= tolerance {
            return Ok(sorted(u, sigma, v_t));
        }
        if best.as_ref().is_none_or(|(e, _)| error < *e) {
            best = Some((error, sorted(u, sigma, v_t)));
        }
    }
    if let Some((error, decomposition)) = &best
        && *error <= ACCEPTABLE_DEFECT
    {
        return Ok(decomposition.clone());
    }
    // nalgebra failed on every rotation (seen on graded 2×2 matrices, whose
    // special-cased path loses up to 4e-2 of ‖M‖): one-sided Jacobi.
    let decomposition = one_sided_jacobi(m)?;
    let error = defect(
        m,
        &decomposition.u,
        &decomposition.singular_values,
        &decomposition.v_t,
    );
    if error.is_finite() && error <= ACCEPTABLE_DEFECT {
        Ok(decomposition)
    } else {
        Err(LinalgError::SvdInaccurate {
            rows,
            cols,
            defect: error.min(best.map_or(f64::INFINITY, |(e, _)| e)),
            tolerance: ACCEPTABLE_DEFECT,
        })
    }
}

/// Sweeps of [`one_sided_jacobi`] at most; it converges quadratically, in
/// well under 20 sweeps for the sizes here.
const JACOBI_SWEEPS: usize = 60;

/// The one-sided (Hestenes) Jacobi SVD (\[GVL13\] §8.6.4, \[DV92\]):
/// plane rotations V applied to the columns of M (of Mᴴ if M is wide) until
/// every pair is orthogonal to working precision, |a_pᴴa_q| ≤
/// √m·ε‖a_p‖‖a_q‖ for m rows (the threshold of LAPACK's DGESVJ: the
/// rounding of an m-term inner product; with ε alone graded complex
/// matrices can rotate forever);
/// then σ_j = ‖a_j‖, u_j = a_j/σ_j. For a complex pair the phase of a_pᴴa_q
/// is first taken out of a_q, leaving a real rotation. Slower than the
/// bidiagonal QR but backward stable on every input, graded ones included.
fn one_sided_jacobi<T: ComplexField<RealField = f64>>(
    m: &DMatrix<T>,
) -> Result<Svd<T>, LinalgError> {
    let (rows, cols) = m.shape();
    if rows < cols {
        let t = one_sided_jacobi(&m.adjoint())?;
        return Ok(Svd {
            u: t.v_t.adjoint(),
            singular_values: t.singular_values,
            v_t: t.u.adjoint(),
        });
    }
    let n = cols;
    let mut a = m.clone();
    let mut v = DMatrix::<T>::identity(n, n);
    let mut converged = false;
    let orthogonal = (rows as f64).sqrt() * f64::EPSILON;
    for _ in 0..JACOBI_SWEEPS {
        let mut rotated = false;
        for p in 0..n {
            for q in p + 1..n {
                let alpha = a.column(p).norm_squared();
                let beta = a.column(q).norm_squared();
                let gamma = a.column(p).dotc(&a.column(q));
                let magnitude = gamma.clone().modulus();
                // The norms' product, not √(αβ): for a graded matrix αβ
                // underflows to 0 (columns of 1e-160 and below) while the
                // pair is still to be tested, and the test could then
                // never pass. A column whose squared norm underflows to a
                // subnormal or zero (‖a‖ < 1.5e-154, far below ε‖M‖ for
                // any M this crate decomposes), whose products then carry
                // no relative precision, is a zero column: nothing to
                // rotate.
                if alpha < f64::MIN_POSITIVE
                    || beta < f64::MIN_POSITIVE
                    || magnitude <= orthogonal * (alpha.sqrt() * beta.sqrt())
                    || magnitude == 0.0
                {
                    continue;
                }
                rotated = true;
                // a_q ← a_q·conj(phase) makes a_pᴴa_q = |γ| real.
                let phase = gamma.clone().unscale(magnitude).conjugate();
                let zeta = (beta - alpha) / (2.0 * magnitude);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for matrix in [&mut a, &mut v] {
                    for i in 0..matrix.nrows() {
                        let x = matrix[(i, p)].clone();
                        let y = matrix[(i, q)].clone() * phase.clone();
                        matrix[(i, p)] = x.clone().scale(c) - y.clone().scale(s);
                        matrix[(i, q)] = x.scale(s) + y.scale(c);
                    }
                }
            }
        }
        if !rotated {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(LinalgError::NoConvergence {
            algorithm: "one-sided Jacobi SVD",
            iterations: JACOBI_SWEEPS,
        });
    }
    let sigma = DVector::from_fn(n, |j, _| a.column(j).norm());
    let mut u = DMatrix::<T>::zeros(rows, n);
    let largest = sigma.max();
    let mut missing = Vec::new();
    for j in 0..n {
        if sigma[j] > f64::EPSILON * largest * rows as f64 && sigma[j] > 0.0 {
            u.set_column(j, &a.column(j).unscale(sigma[j]));
        } else {
            missing.push(j);
        }
    }
    // Columns for zero singular values: an orthonormal completion
    // (modified Gram–Schmidt on the unit vectors).
    let mut candidate = 0;
    for j in missing {
        while candidate < rows {
            let mut e = DVector::<T>::zeros(rows);
            e[candidate] = T::one();
            candidate += 1;
            for k in 0..n {
                let projection = u.column(k).dotc(&e);
                e -= u.column(k) * projection;
            }
            let norm = e.norm();
            if norm > 0.5 {
                u.set_column(j, &e.unscale(norm));
                break;
            }
        }
    }
    Ok(sorted(u, sigma, v.adjoint()))
}

/// Singular values in descending order, from the checked SVD.
pub fn singular_values<T: ComplexField<RealField = f64>>(
    m: &DMatrix<T>,
) -> Result<DVector<f64>, LinalgError> {
    Ok(svd(m)?.singular_values)
}

/// The decomposition with its singular values in descending order.
fn sorted<T: ComplexField<RealField = f64>>(
    u: DMatrix<T>,
    sigma: DVector<f64>,
    v_t: DMatrix<T>,
) -> Svd<T> {
    let mut order: Vec<usize> = (0..sigma.len()).collect();
    order.sort_by(|&a, &b| sigma[b].total_cmp(&sigma[a]));
    Svd {
        u: DMatrix::from_fn(u.nrows(), order.len(), |i, j| u[(i, order[j])].clone()),
        singular_values: DVector::from_fn(order.len(), |j, _| sigma[order[j]]),
        v_t: DMatrix::from_fn(order.len(), v_t.ncols(), |i, j| v_t[(order[i], j)].clone()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    /// Independent truth: the singular values as square roots of the
    /// eigenvalues of MᵀM, largest first.
    fn singular_values_from_gram(m: &DMatrix<f64>) -> Vec<f64> {
        let mut eig: Vec<f64> = (m.transpose() * m)
            .symmetric_eigenvalues()
            .iter()
            .map(|l| l.max(0.0).sqrt())
            .collect();
        eig.sort_by(|a, b| b.total_cmp(a));
        eig
    }

    /// The 24×24 matrix on which nalgebra's SVD with vectors returned
    /// σ₃ = 24.471 (and a reconstruction error of 1.4e-2): U_oᵀU_c of the
    /// random system of `lti::property_tests` with seed 4021986737894785214.
    /// Its singular values by numpy (LAPACK dgesdd) begin 47.9115417,
    /// 46.87938079, 24.27717266, 22.73651857, 11.36252805.
    fn regression_matrix() -> DMatrix<f64> {
        let text = include_str!("svd_regression_matrix.txt");
        let values: Vec<f64> = text
            .split_whitespace()
            .map(|v| v.parse().expect("a number"))
            .collect();
        DMatrix::from_row_slice(24, 24, &values)
    }

    #[test]
    fn the_nalgebra_failure_case_is_decomposed_correctly() {
        let m = regression_matrix();
        // The raw nalgebra decomposition fails the test (the reason for
        // this module); should nalgebra be fixed, this line says so.
        let raw = SVD::try_new(m.clone(), true, true, f64::EPSILON, 3400).expect("converges");
        let raw_defect = defect(
            &m,
            raw.u.as_ref().unwrap(),
            &raw.singular_values,
            raw.v_t.as_ref().unwrap(),
        );
        assert!(
            raw_defect > 1e-6,
            "nalgebra's SVD is now accurate here: {raw_defect:e}"
        );
        let s = svd(&m).expect("checked SVD");
        let published = [
            47.9115417,
            46.87938079,
            24.27717266,
            22.73651857,
            11.36252805,
        ];
        for (got, want) in s.singular_values.iter().zip(published) {
            assert!((got - want).abs() < 1e-7 * want, "{got} vs {want}");
        }
        assert!(defect(&m, &s.u, &s.singular_values, &s.v_t) <= 64.0 * 24.0 * f64::EPSILON);
        // Independent truth: σ² are the eigenvalues of MᵀM.
        let eig = singular_values_from_gram(&m);
        for (got, want) in s.singular_values.iter().zip(&eig).take(12) {
            assert!((got - want).abs() <= 1e-10 * eig[0], "{got} vs {want}");
        }
    }

    /// Closed forms: a diagonal matrix, a rank-one outer product, a
    /// rectangular matrix, a complex one and the empty one.
    #[test]
    fn closed_forms() {
        let d = DMatrix::from_diagonal(&DVector::from_vec(vec![-3.0, 0.5, 2.0]));
        assert_eq!(singular_values(&d).unwrap().as_slice(), &[3.0, 2.0, 0.5]);
        let x = DVector::from_vec(vec![1.0, 2.0, 2.0]);
        let y = DVector::from_vec(vec![3.0, 4.0]);
        let rank_one = &x * y.transpose();
        let s = singular_values(&rank_one).unwrap();
        assert!((s[0] - 15.0).abs() < 1e-13 && s[1].abs() < 1e-13);
        let wide = rank_one.transpose();
        let s = svd(&wide).unwrap();
        assert_eq!((s.u.shape(), s.v_t.shape()), ((2, 2), (2, 3)));
        let z = DMatrix::from_row_slice(
            2,
            2,
            &[
                Complex64::new(0.0, 2.0),
                Complex64::new(0.0, 0.0),
                Complex64::new(0.0, 0.0),
                Complex64::new(-1.0, 0.0),
            ],
        );
        assert_eq!(singular_values(&z).unwrap().as_slice(), &[2.0, 1.0]);
        assert_eq!(
            singular_values(&DMatrix::<f64>::zeros(0, 3)).unwrap().len(),
            0
        );
        let mut nan = d.clone();
        nan[(1, 1)] = f64::NAN;
        assert!(matches!(svd(&nan), Err(LinalgError::NotFinite { .. })));
    }

    /// Graded 2×2 matrices break nalgebra's special-cased 2×2 path (a
    /// backward error of 4e-2 of ‖M‖ on this one, rows 15 decades apart);
    /// the checked SVD gets a backward-stable one (from a rotated attempt or
    /// Jacobi). Truth: σ₁σ₂ = |det M| and σ₁² + σ₂² = ‖M‖_F².
    #[test]
    fn graded_two_by_two_matrices() {
        let m = DMatrix::from_column_slice(
            2,
            2,
            &[
                -0.38200723927214314,
                320164237434959.94,
                -1.2574738071175555,
                -653142718661017.0,
            ],
        );
        let m: DMatrix<f64> = m;
        let s = svd(&m).expect("checked SVD");
        assert!(defect(&m, &s.u, &s.singular_values, &s.v_t) <= 64.0 * 2.0 * f64::EPSILON);
        let det: f64 = (m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)]).abs();
        let (s1, s2): (f64, f64) = (s.singular_values[0], s.singular_values[1]);
        // Weyl: a backward error δ‖M‖ moves each σ by at most δ‖M‖, so the
        // small σ₂ = det/σ₁ is known to that absolute accuracy only.
        let bound = 64.0 * 2.0 * f64::EPSILON * m.norm();
        assert!((s2 - det / s1).abs() <= bound, "{s2} vs {}", det / s1);
        assert!((s1 * s1 + s2 * s2 - m.norm_squared()).abs() <= 1e-14 * m.norm_squared());
    }

    /// One-sided Jacobi on its own: random real and complex matrices, tall,
    /// wide, square and rank-deficient, against the eigenvalues of MᴴM and
    /// its own backward error and orthonormality.
    #[test]
    fn one_sided_jacobi_on_random_matrices() {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let mut normal = || rng.sample::<f64, _>(StandardNormal);
        for (rows, cols, rank) in [
            (5, 5, 5),
            (7, 3, 3),
            (3, 7, 3),
            (6, 6, 4),
            (1, 4, 1),
            (8, 5, 2),
        ] {
            let left = DMatrix::from_fn(rows, rank, |_, _| normal());
            let right = DMatrix::from_fn(rank, cols, |_, _| normal());
            let m = &left * &right;
            let s = one_sided_jacobi(&m).expect("converges");
            let k = rows.min(cols);
            assert_eq!((s.u.shape(), s.v_t.shape()), ((rows, k), (k, cols)));
            assert!(defect(&m, &s.u, &s.singular_values, &s.v_t) <= 64.0 * 8.0 * f64::EPSILON);
            let eig = singular_values_from_gram(&m);
            for (got, want) in s.singular_values.iter().zip(&eig) {
                assert!((got - want).abs() <= 1e-7 * eig[0], "{got} vs {want}");
            }
            for j in rank..k {
                assert!(s.singular_values[j] <= 1e-12 * eig[0]);
            }
            let z = DMatrix::from_fn(rows, cols, |i, j| {
                Complex64::new(m[(i, j)], normal() * (i + j) as f64)
            });
            let sz = one_sided_jacobi(&z).expect("converges");
            assert!(defect(&z, &sz.u, &sz.singular_values, &sz.v_t) <= 64.0 * 8.0 * f64::EPSILON);
            let checked = svd(&z).expect("checked");
            for (a, b) in sz
                .singular_values
                .iter()
                .zip(checked.singular_values.iter())
            {
                assert!((a - b).abs() <= 1e-12 * sz.singular_values[0]);
            }
        }
    }

    /// Graded columns (each 1e-2 … 1e-6 times the one before, down to
    /// 1e-174), real and complex, tall and square: the one-sided Jacobi
    /// converges with a backward error at rounding level. Before its
    /// orthogonality test used the columns' norms, treated columns whose
    /// squared norm underflows as zero and took LAPACK DGESVJ's √m·ε, 20 of
    /// these 200 matrices (complex 30×30 ones) ran out of sweeps.
    #[test]
    fn one_sided_jacobi_converges_on_graded_matrices() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut normal = || rng.sample::<f64, _>(StandardNormal);
        for (rows, cols) in [(20, 8), (60, 10), (200, 6), (1000, 4), (30, 30)] {
            for trial in 0..20 {
                let grade = 2 * (trial % 4);
                let scale: Vec<f64> = (0..cols).map(|j| 10f64.powi(-grade * j as i32)).collect();
                let m = DMatrix::from_fn(rows, cols, |_, j| normal() * scale[j]);
                let z = DMatrix::from_fn(rows, cols, |i, j| {
                    Complex64::new(m[(i, j)], normal() * scale[j])
                });
                let tolerance = 64.0 * rows as f64 * f64::EPSILON;
                let s = one_sided_jacobi(&m)
                    .unwrap_or_else(|e| panic!("real {rows}×{cols}, grade {grade}: {e}"));
                assert!(defect(&m, &s.u, &s.singular_values, &s.v_t) <= tolerance);
                let sz = one_sided_jacobi(&z)
                    .unwrap_or_else(|e| panic!("complex {rows}×{cols}, grade {grade}: {e}"));
                assert!(defect(&z, &sz.u, &sz.singular_values, &sz.v_t) <= tolerance);
                // The largest singular value is the first column's scale
                // (√rows times it, to a few per cent for these sizes).
                let first = sz.singular_values[0] / (rows as f64 * 2.0).sqrt();
                assert!((0.5..2.0).contains(&first), "σ₁/√(2·rows) = {first}");
            }
        }
    }
}
