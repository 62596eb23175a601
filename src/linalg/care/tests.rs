use nalgebra::DMatrix;

use super::*;
use crate::linalg::test_support::*;

/// The stabilizing CARE solution by the matrix sign function of the
/// Hamiltonian with determinantal scaling (Byers 1987; Gardiner & Laub
/// 1986): `Z ← (Z/c + c·Z⁻¹)/2`, `c = |det Z|^{1/2n}`, until `Z` settles;
/// then `W = sign(H)` satisfies `W·[I; X] = −[I; X]`, solved for `X` in
/// the least-squares sense from `[W12; W22 + I]·X = −[W11 + I; W21]`.
/// An independent algorithm for cross-checks (no Schur form, no
/// reordering).
pub(super) fn care_by_sign_function(
    a: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    scaled: bool,
    stop: f64,
) -> DMatrix<f64> {
    let n = a.nrows();
    let mut z = hamiltonian(a, q, r);
    for _ in 0..100 {
        let lu = z.clone().lu();
        let log_det: f64 = lu.u().diagonal().iter().map(|d| d.abs().ln()).sum();
        let c = if scaled {
            (log_det / (2 * n) as f64).exp()
        } else {
            1.0
        };
        let inv = lu
            .try_inverse()
            .expect("Hamiltonian without axis eigenvalues is invertible");
        let next = (&z / c + inv * c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if change < stop {
            break;
        }
    }
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(z.view((n, n), (n, n)) + DMatrix::identity(n, n)));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(z.view((0, 0), (n, n)) + DMatrix::identity(n, n))));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-z.view((n, 0), (n, n))));
    let qr = lhs.qr();
    let mut qtb = rhs;
    qr.q_tr_mul(&mut qtb);
    let x = qr
        .r()
        .solve_upper_triangular(&qtb.rows(0, n).clone_owned())
        .expect("R of the least-squares problem is invertible");
    0.5 * (&x + x.transpose())
}

/// `1/σ_min` of the closed-loop Lyapunov operator `N ↦ A_clᵀN + NA_cl`
/// (the Fréchet derivative of the Riccati map at the solution), from its
/// Kronecker form: to first order a defect `F` moves `X` by at most
/// `‖L⁻¹‖·‖F‖_F` (small n only).
fn riccati_sensitivity(a: &DMatrix<f64>, r: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
    let n = a.nrows();
    let acl_t = (a - r * x).transpose();
    let id = DMatrix::<f64>::identity(n, n);
    let op = id.kronecker(&acl_t) + acl_t.kronecker(&id);
    let sv = nalgebra::linalg::SVD::try_new(op, false, false, EPS, 10_000)
        .expect("SVD converges")
        .singular_values;
    1.0 / sv.min()
}

/// The bound of `riccati_sensitivity` for two approximate solutions:
/// `‖X1 − X2‖_F ≤ ‖L⁻¹‖·(‖F(X1)‖ + ‖F(X2)‖ + 2·δ)`, where `δ = 8·n·eps·scale`
/// covers the rounding in evaluating `F` (scale = the residual's
/// denominator), doubled for the neglected second-order terms.
fn assert_same_solution(
    a: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x1: &DMatrix<f64>,
    x2: &DMatrix<f64>,
) {
    let n = a.nrows() as f64;
    let scale = q.norm() + 2.0 * a.norm() * x1.norm() + r.norm() * x1.norm().powi(2);
    let defect = |x: &DMatrix<f64>| riccati_defect(a, q, r, x).norm();
    let bound = 2.0
        * riccati_sensitivity(a, r, x1)
        * (defect(x1) + defect(x2) + 2.0 * 8.0 * n * EPS * scale);
    let diff = (x1 - x2).norm();
    assert!(diff <= bound, "‖X1 − X2‖ = {diff:e} > bound {bound:e}");
}

/// Checks every promise of a returned solution against the data.
fn assert_valid_solution(
    a: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: &CareSolution,
    max_residual: f64,
) {
    assert_eq!(s.x, s.x.transpose(), "X is exactly symmetric");
    assert!(s.residual <= max_residual, "residual {:e}", s.residual);
    assert_eq!(
        s.residual,
        care_residual(a, q, r, &s.x),
        "reported residual is the defined one"
    );
    let cl = closed_loop(a, r, &s.x);
    match_eigenvalues(
        &s.closed_loop_eigenvalues,
        &eigenvalues(&cl).expect("eigenvalues"),
        |_| 0.0,
    )
    .expect("closed-loop eigenvalues are those of A − RX");
    assert!(
        s.closed_loop_eigenvalues.iter().all(|l| l.re < 0.0),
        "A − RX is Hurwitz"
    );
}

fn scalar(v: f64) -> DMatrix<f64> {
    DMatrix::from_element(1, 1, v)
}

/// Scalar CARE `2a·x − r·x² + q = 0`: the stabilizing root is
/// `x = (a + √(a² + q·r))/r` (then `a − r·x = −√(a² + q·r) < 0`), and for
/// `r = 0`, `a < 0`: `x = −q/(2a)`.
#[test]
fn care_scalar_closed_forms() {
    for (a, q, r) in [
        (1.0, 2.0, 3.0),
        (-2.0, 1.0, 0.5),
        (0.0, 1.0, 1.0),
        (2.0, 1.0, -1.0),
        (-3.0, 0.0, 1.0),
    ] {
        let s = care(&scalar(a), &scalar(q), &scalar(r)).expect("solvable");
        let exact = (a + (a * a + q * r).sqrt()) / r;
        assert!(
            (s.x[(0, 0)] - exact).abs() <= 8.0 * EPS * exact.abs().max(1.0),
            "a={a} q={q} r={r}"
        );
        assert!(
            (s.closed_loop_eigenvalues[0].re + (a * a + q * r).sqrt()).abs()
                <= 1e-14 * (1.0 + a.abs())
        );
        assert_valid_solution(&scalar(a), &scalar(q), &scalar(r), &s, 1e-15);
    }
    let s = care(&scalar(-1.0), &scalar(4.0), &scalar(0.0)).expect("Lyapunov case");
    assert!((s.x[(0, 0)] - 2.0).abs() <= 4.0 * EPS * 2.0);
}

/// LQR of the double integrator `A = [0 1; 0 0]`, `B = [0; 1]`, `R = BBᵀ`.
/// With `X = [x1 x2; x2 x3]` the CARE reads `q11 − x2² = 0`,
/// `x1 − x2·x3 = 0`, `2·x2 + q22 − x3² = 0`. `Q = I`: `X = [√3 1; 1 √3]`
/// (the textbook result); `Q = diag(1, 2)`: `X = [2 1; 1 2]` (Example 1 of
/// the CAREX benchmark collection, Benner, Laub & Mehrmann 1995).
#[test]
fn care_double_integrator_lqr() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let r = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]);
    let s3 = 3f64.sqrt();
    for (q, exact) in [
        (
            DMatrix::identity(2, 2),
            DMatrix::from_row_slice(2, 2, &[s3, 1.0, 1.0, s3]),
        ),
        (
            DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.0]),
            DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 2.0]),
        ),
    ] {
        let s = care(&a, &q, &r).expect("solvable");
        assert!(
            (&s.x - &exact).norm() <= 16.0 * EPS * exact.norm(),
            "{}",
            s.x
        );
        assert_valid_solution(&a, &q, &r, &s, 1e-15);
    }
}

/// A decoupled problem in rotated coordinates: with an orthogonal `V`,
/// `(VAVᵀ, VQVᵀ, VRVᵀ)` has the solution `V·X·Vᵀ` where `X` is diagonal
/// with the scalar roots; one channel has negative `r` (indefinite `R`).
#[test]
fn care_rotated_decoupled_closed_form() {
    let theta = 0.6_f64;
    let v = DMatrix::from_row_slice(2, 2, &[theta.cos(), -theta.sin(), theta.sin(), theta.cos()]);
    let (a_d, q_d, r_d): ([f64; 2], [f64; 2], [f64; 2]) = ([1.5, -0.5], [2.0, 3.0], [1.0, -0.04]);
    let root = |k: usize| (a_d[k] + (a_d[k] * a_d[k] + q_d[k] * r_d[k]).sqrt()) / r_d[k];
    let diag = |d: [f64; 2]| DMatrix::from_row_slice(2, 2, &[d[0], 0.0, 0.0, d[1]]);
    let rot = |m: DMatrix<f64>| &v * m * v.transpose();
    let (a, q, r) = (rot(diag(a_d)), rot(diag(q_d)), rot(diag(r_d)));
    let exact = rot(diag([root(0), root(1)]));
    let s = care(&a, &symmetric_part(&q), &symmetric_part(&r)).expect("solvable");
    assert!(
        (&s.x - &exact).norm() <= 32.0 * EPS * exact.norm(),
        "{} vs {exact}",
        s.x
    );
}

/// Scalar H∞ X-Riccati ([ZDG96] §14.2 form): plant `ẋ = a·x + b1·w + b2·u`,
/// `z = [c·x; u]`, so `Q = c²`, `R = b2² − b1²/γ²`. The Hamiltonian
/// eigenvalues are `±√(a² + c²·R)`: on the imaginary axis iff
/// `γ < γ_axis = b1/√(b2² + a²/c²)`. With `a = b1 = b2 = c = 1`:
/// `γ_axis = 1/√2`; at `γ = 1`, `R = 0` and `a > 0`, so the stable
/// eigenvector is `[0; 1]` (U11 = 0, no stabilizing solution); elsewhere
/// `X = (a + √(a² + c²R))/R` (negative for `R < 0`, which H∞ rejects itself).
#[test]
fn care_scalar_hinf_gamma_regimes() {
    let (a, b1, b2, c) = (1.0_f64, 1.0_f64, 1.0_f64, 1.0_f64);
    let r_of = |gamma: f64| b2 * b2 - b1 * b1 / (gamma * gamma);
    let gamma_axis = b1 / (b2 * b2 + a * a / (c * c)).sqrt();
    for gamma in [0.3, 0.5, 0.7, gamma_axis * 0.999] {
        match care(&scalar(a), &scalar(c * c), &scalar(r_of(gamma))) {
            Err(LinalgError::ImaginaryAxisEigenvalues {
                min_abs_real,
                tolerance,
            }) => {
                assert!(min_abs_real <= tolerance);
            }
            other => panic!("γ = {gamma}: expected ImaginaryAxisEigenvalues, got {other:?}"),
        }
    }
    match care(&scalar(a), &scalar(c * c), &scalar(r_of(1.0))) {
        Err(LinalgError::NoStabilizingSolution { u11_rcond, .. }) => assert!(u11_rcond < 1e-15),
        other => panic!("γ = 1: expected NoStabilizingSolution, got {other:?}"),
    }
    for gamma in [gamma_axis * 1.01, 0.8, 0.95, 1.05, 2.0, 100.0] {
        let r = r_of(gamma);
        let s = care(&scalar(a), &scalar(c * c), &scalar(r)).expect("solvable");
        let disc = (a * a + c * c * r).sqrt();
        let exact = (a + disc) / r;
        // The root's sensitivity to rounding of r grows like 1/disc near γ_axis.
        let tol = 16.0 * EPS * exact.abs() * (1.0 + a.abs() / disc);
        assert!(
            (s.x[(0, 0)] - exact).abs() <= tol,
            "γ = {gamma}: {} vs {exact}",
            s.x[(0, 0)]
        );
        assert_valid_solution(&scalar(a), &scalar(c * c), &scalar(r), &s, 1e-14);
    }
}

/// Hamiltonians with eigenvalues exactly on the imaginary axis:
/// `A = 0, Q = 0` (all eigenvalues 0) and an undamped oscillator with no
/// input and no output weight (eigenvalues ±i twice).
#[test]
fn care_imaginary_axis_hamiltonians_are_rejected() {
    let zero = DMatrix::zeros(2, 2);
    assert!(matches!(
        care(&zero, &zero, &DMatrix::identity(2, 2)),
        Err(LinalgError::ImaginaryAxisEigenvalues { .. })
    ));
    assert!(matches!(
        care(&zero, &zero, &zero),
        Err(LinalgError::ImaginaryAxisEigenvalues { .. })
    ));
    let oscillator = DMatrix::from_row_slice(2, 2, &[0.0, 2.0, -2.0, 0.0]);
    assert!(matches!(
        care(&oscillator, &zero, &zero),
        Err(LinalgError::ImaginaryAxisEigenvalues { .. })
    ));
    // A stable uncontrollable mode is fine, an unstable one is not.
    let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, 2.0]);
    let r = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1.0]);
    assert!(care(&a, &DMatrix::identity(2, 2), &r).is_ok());
    let r_wrong = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
    assert!(matches!(
        care(&a, &DMatrix::identity(2, 2), &r_wrong),
        Err(LinalgError::NoStabilizingSolution { .. })
    ));
}

/// The options are honoured: the scalar problem `a = −0.01, q = r = 0`
/// has Hamiltonian eigenvalues ±0.01 (‖H‖_F = 0.01·√2): accepted by
/// default, rejected with an axis tolerance of 1.
#[test]
fn care_options_are_honoured() {
    let (a, q, r) = (scalar(-0.01), scalar(0.0), scalar(0.0));
    assert!(care(&a, &q, &r).is_ok());
    let strict = CareOptions {
        imaginary_axis_tolerance: 1.0,
        ..CareOptions::default()
    };
    assert!(matches!(
        care_with_options(&a, &q, &r, &strict),
        Err(LinalgError::ImaginaryAxisEigenvalues { .. })
    ));
    let demanding = CareOptions {
        residual_tolerance: -1.0,
        ..CareOptions::default()
    };
    assert!(matches!(
        care_with_options(&scalar(1.0), &scalar(1.0), &scalar(1.0), &demanding),
        Err(LinalgError::ResidualTooLarge { .. })
    ));
}

#[test]
fn care_validates_input() {
    let a = DMatrix::identity(2, 2);
    let nonsym = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 0.0, 1.0]);
    assert!(matches!(
        care(&a, &nonsym, &a),
        Err(LinalgError::NotSymmetric { .. })
    ));
    assert!(matches!(
        care(&a, &a, &nonsym),
        Err(LinalgError::NotSymmetric { .. })
    ));
    assert!(matches!(
        care(&a, &DMatrix::identity(3, 3), &a),
        Err(LinalgError::DimensionMismatch {
            expected: 2,
            got: 3,
            ..
        })
    ));
    assert!(matches!(
        care(&DMatrix::zeros(2, 3), &a, &a),
        Err(LinalgError::NotSquare { .. })
    ));
    let mut bad = a.clone();
    bad[(0, 0)] = f64::NAN;
    assert!(matches!(
        care(&bad, &a, &a),
        Err(LinalgError::NotFinite { .. })
    ));
    assert!(matches!(
        care(&a, &bad, &a),
        Err(LinalgError::NotFinite { .. })
    ));
    let empty = care(
        &DMatrix::zeros(0, 0),
        &DMatrix::zeros(0, 0),
        &DMatrix::zeros(0, 0),
    )
    .expect("empty");
    assert_eq!(empty.x.shape(), (0, 0));
}

/// Cross-check against the scaled matrix-sign-function solution (a
/// different algorithm) on a moderately sized LQR problem, within the
/// first-order sensitivity bound of the Riccati map.
#[test]
fn care_agrees_with_sign_function_n20() {
    let mut rng = rng(61);
    let n = 20;
    let a = random_matrix(&mut rng, n, n);
    let b = random_matrix(&mut rng, n, 3);
    let c = random_matrix(&mut rng, 4, n);
    let (q, r) = (c.transpose() * &c, &b * b.transpose());
    let s = care(&a, &q, &r).expect("solvable");
    assert_valid_solution(&a, &q, &r, &s, 1e-14);
    let x_sign = care_by_sign_function(&a, &q, &r, true, 1e-13);
    assert_same_solution(&a, &q, &r, &s.x, &x_sign);
}

/// H∞-type data with indefinite `R = B2B2ᵀ − γ⁻²B1B1ᵀ` (γ large enough
/// for a stabilizing solution), cross-checked against the sign function.
#[test]
fn care_indefinite_r_hinf_type() {
    let mut rng = rng(62);
    let n = 8;
    let a = random_matrix(&mut rng, n, n);
    let b1 = random_matrix(&mut rng, n, 2);
    let b2 = random_matrix(&mut rng, n, 2);
    let c1 = random_matrix(&mut rng, 3, n);
    let q = c1.transpose() * &c1;
    let gamma: f64 = 5.0;
    let r = &b2 * b2.transpose() - &b1 * b1.transpose() / (gamma * gamma);
    // R really is indefinite.
    let r_eig = nalgebra::linalg::SymmetricEigen::try_new(r.clone(), EPS, 10_000)
        .expect("converges")
        .eigenvalues;
    assert!(r_eig.min() < 0.0 && r_eig.max() > 0.0);
    let s = care(&a, &q, &r).expect("solvable at this γ");
    assert_valid_solution(&a, &q, &r, &s, 1e-14);
    let x_sign = care_by_sign_function(&a, &q, &r, true, 1e-13);
    assert_same_solution(&a, &q, &r, &s.x, &x_sign);
}

/// n = 60: a plain (unscaled) sign-function iteration stopped at a relative
/// change of 1e-2 leaves a relative residual around 1e-8; Newton–Kleinman
/// refinement from it must reach round-off (< 1e-12) in a few steps, and
/// `care` itself must reach it too (two stabilizing solutions with
/// round-off residuals are the unique stabilizing solution).
#[test]
fn care_refinement_reaches_round_off_n60() {
    let mut rng = rng(63);
    let n = 60;
    let a = random_matrix(&mut rng, n, n);
    let b = random_matrix(&mut rng, n, 10);
    let (q, r) = (DMatrix::identity(n, n), &b * b.transpose());
    let x_plain = care_by_sign_function(&a, &q, &r, false, 1e-2);
    let start = care_residual(&a, &q, &r, &x_plain);
    assert!((1e-10..1e-5).contains(&start), "start residual {start:e}");
    let (x_refined, residual, steps) = newton_kleinman(&a, &q, &r, x_plain, 10);
    assert!(residual < 1e-12, "refined residual {residual:e}");
    assert!((1..=6).contains(&steps), "{steps} steps");
    assert!(spectral_abscissa(&(&a - &r * &x_refined)) < 0.0);
    let s = care(&a, &q, &r).expect("solvable");
    assert_valid_solution(&a, &q, &r, &s, 1e-12);
}

/// Regression for the symplectic balancing: states graded over six orders
/// of magnitude (`A = D·G·D⁻¹`, `D = diag(10^{k/10})`). Without balancing
/// the Schur solution of seed 0 is not stabilizing (checked by disabling
/// it: `NotStable`, closed-loop abscissa 2.9); with it both seeds solve.
#[test]
fn care_badly_scaled_states() {
    let n = 60;
    for seed in 0..2u64 {
        let mut rng = rng(seed);
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(n, |k, _| {
            10f64.powf(k as f64 / 10.0)
        }));
        let d_inv = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(n, |k, _| {
            10f64.powf(-(k as f64) / 10.0)
        }));
        let a = &d * random_matrix(&mut rng, n, n) * &d_inv;
        let b = random_matrix(&mut rng, n, 5);
        let (q, r) = (DMatrix::identity(n, n), &b * b.transpose());
        let s = care(&a, &q, &r).expect("solvable after balancing");
        assert_valid_solution(&a, &q, &r, &s, 1e-12);
    }
}

/// The random LQR data of the property test: `A = 2·random(n, n)`,
/// `B = random(n, m)`, `C = random(m, n)`, `Q = CᵀC + I/10`, `R = BBᵀ`.
/// Returns `(A, B, Q, R)`.
fn random_lqr(
    n: usize,
    m: usize,
    seed: u64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let mut rng = rng(seed);
    let a = random_matrix(&mut rng, n, n) * 2.0;
    let b = random_matrix(&mut rng, n, m);
    let c = random_matrix(&mut rng, m, n);
    let q = c.transpose() * &c + DMatrix::identity(n, n) * 0.1;
    let r = &b * b.transpose();
    (a, b, q, r)
}

/// The Hamiltonian `[A −R; −Q −Aᵀ]` of `AᵀX + XA − XRX + Q = 0`.
fn hamiltonian(a: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-r));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    h
}

/// The smallest `|Re λ|` of the Hamiltonian's eigenvalues.
fn hamiltonian_axis_distance(a: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> f64 {
    eigenvalues(&hamiltonian(a, q, r))
        .expect("eigenvalues")
        .iter()
        .map(|l| l.re.abs())
        .fold(f64::INFINITY, f64::min)
}

/// Regression (found by the property test, n = 20, m = 1): an LQR problem
/// whose stabilizing solution exists ((A, B) controllable, Q > 0) but is
/// very ill-conditioned. Checked at 80 digits with mpmath (eigenvectors of
/// the Hamiltonian of exactly these f64 data, `X = V2·V1⁻¹`):
/// `‖X‖_F = 1.696873e14`, `λ_min(X) = 7.3e-3`, closed-loop poles (the
/// stable Hamiltonian eigenvalues) with real parts in [−6.26, −0.5818285],
/// gain `‖BᵀX‖ = 3.76e7`, closed-loop eigenvector condition 2.6e10. The
/// exact `X` rounded to f64 gives `A − R·X` *formed in plain f64* a
/// spectral abscissa of +201 (the rounding in `R·X` is ~0.03 absolute),
/// which is how `care` used to report `NotStable` (abscissa +587); with
/// `R·X` formed accurately ([`closed_loop`]) it is Hurwitz. scipy's
/// `solve_continuous_are` and SLICOT `SB02MD` (via slycot) get relative
/// residuals ~1e-16 and forward errors of 2 % and 3 % (SB02MD's `RCOND`
/// 2.2e-15); ours has 3.0 %, as `eps/σ_min(U11) = 3.4 %` predicts.
#[test]
fn care_ill_conditioned_single_input_lqr_n20() {
    let (a, b, q, r) = random_lqr(20, 1, 7_821_306_301_871_270_933);
    // Not an imaginary-axis problem: |Re λ| ≥ 0.5818285 (mpmath).
    let margin = hamiltonian_axis_distance(&a, &q, &r);
    assert!((margin - 0.581_828_5).abs() < 1e-6, "margin {margin}");
    let s = care(&a, &q, &r).expect("stabilizing solution");
    assert_valid_solution(&a, &q, &r, &s, 1e-15);
    // The conditioning figure predicts the forward error: the exact norm
    // is met within eps/σ_min(U11) (doubled).
    let predicted = EPS / s.u11_rcond;
    assert!((1e-2..1e-1).contains(&predicted), "eps/σ = {predicted:e}");
    let norm_error = (s.x.norm() / 1.696_873e14 - 1.0).abs();
    assert!(norm_error <= 2.0 * predicted, "‖X‖ off by {norm_error:e}");
    // X > 0 as LQR theory says; its smallest eigenvalue (exact 7.3e-3) is
    // resolved although ‖X‖ is 1.7e14.
    let x_eig = nalgebra::linalg::SymmetricEigen::try_new(s.x.clone(), EPS, 10_000)
        .expect("converges")
        .eigenvalues;
    assert!(x_eig.min() > 0.0, "λ_min(X) = {:e}", x_eig.min());
    // The closed loop's slowest poles are the exact ones to within the
    // few per cent the gain is good to; the gain form agrees.
    let abscissa = s
        .closed_loop_eigenvalues
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((abscissa + 0.581_828_5).abs() < 0.1, "abscissa {abscissa}");
    assert!(spectral_abscissa(&(&a - &b * (b.transpose() * &s.x))) < 0.0);
    // Why the accurate product matters: plain f64 `A − R·X` of the same X,
    // and of an independent sign-function solution, is not Hurwitz.
    assert!(spectral_abscissa(&(&a - &r * &s.x)) > 0.0);
    let x_sign = care_by_sign_function(&a, &q, &r, true, 1e-13);
    assert!(care_residual(&a, &q, &r, &x_sign) < 1e-14);
    assert!(spectral_abscissa(&(&a - &r * &x_sign)) > 0.0);
    assert!(spectral_abscissa(&closed_loop(&a, &r, &x_sign)) < 0.0);
}

/// A case at the edge of f64 (property-test distribution, n = 17, m = 1):
/// mpmath at 80 digits gives `‖X‖_F = 6.829e15`; scipy and SLICOT
/// `SB02MD` return X with relative errors of 60 % and 51 % whose gain-form
/// closed loops `A − B·BᵀX` are not Hurwitz (+0.82, +0.20). By default
/// `care` declines: `U11` is singular to working precision. Told to go on
/// (`u11_rcond_tolerance = 0`), it must either return a solution that
/// keeps every promise (round-off residual, Hurwitz closed loop, ‖X‖
/// within the predicted `eps/σ_min(U11)`; it does, with ‖X‖ 10 % low) or
/// an error.
#[test]
fn care_edge_of_f64_single_input_lqr_n17() {
    let (a, _, q, r) = random_lqr(17, 1, 8_891_030_988_999_661_053);
    assert!(hamiltonian_axis_distance(&a, &q, &r) > 0.1);
    match care(&a, &q, &r) {
        Err(LinalgError::NoStabilizingSolution { u11_rcond, .. }) => {
            assert!(u11_rcond < EPS, "σ_min(U11) = {u11_rcond:e}");
        }
        other => panic!("expected NoStabilizingSolution, got {other:?}"),
    }
    let regardless = CareOptions {
        u11_rcond_tolerance: 0.0,
        ..CareOptions::default()
    };
    match care_with_options(&a, &q, &r, &regardless) {
        Ok(s) => {
            assert_valid_solution(&a, &q, &r, &s, 1e-15);
            let norm_error = (s.x.norm() / 6.829e15 - 1.0).abs();
            assert!(norm_error <= EPS / s.u11_rcond, "‖X‖ off by {norm_error:e}");
        }
        Err(e) => panic!("expected a solution, got {e}"),
    }
}

/// [`closed_loop`] against exact integer arithmetic on a product built to
/// cancel: `R = b·bᵀ` and `X = M + W` with integer entries, where the
/// columns of `W` (entries ~2^40) are orthogonal to `b` exactly, so
/// `R·X = R·M` is small (~2^20) while `|R|·|X|` is ~2^52. Every entry
/// fits an `i128`, and the exact result rounded once is the truth.
#[test]
fn closed_loop_product_is_accurate_under_cancellation() {
    use rand::RngExt;
    let mut rng = rng(77);
    let n = 12;
    let mut int = |lo: i64, hi: i64| rng.random_range(lo..=hi);
    let b: Vec<i64> = (0..n).map(|_| int(-4095, 4095)).collect();
    // w ⊥ b: w = b_1·e_0 − b_0·e_1 style pairs, scaled.
    let big = 1_i64 << 28;
    let w: Vec<Vec<i64>> = (0..n)
        .map(|j| {
            let (p, q) = (j % (n - 1), j % (n - 1) + 1);
            let s = int(big / 2, big);
            let mut v = vec![0_i64; n];
            v[p] = b[q] * s;
            v[q] = -b[p] * s;
            v
        })
        .collect();
    let m: Vec<Vec<i64>> = (0..n)
        .map(|_| (0..n).map(|_| int(-255, 255)).collect())
        .collect();
    let a_int: Vec<Vec<i64>> = (0..n)
        .map(|_| (0..n).map(|_| int(-1000, 1000)).collect())
        .collect();
    let x_int = |k: usize, j: usize| m[k][j] + w[j][k];
    let r = DMatrix::from_fn(n, n, |i, k| (b[i] * b[k]) as f64);
    let x = DMatrix::from_fn(n, n, |k, j| x_int(k, j) as f64);
    let a = DMatrix::from_fn(n, n, |i, j| a_int[i][j] as f64);
    // The data are exact in f64 (|x| < 2^53).
    assert!(x.iter().all(|v| v.abs() < 2f64.powi(53)));
    let exact = DMatrix::from_fn(n, n, |i, j| {
        let rx: i128 = (0..n)
            .map(|k| i128::from(b[i] * b[k]) * i128::from(x_int(k, j)))
            .sum();
        (i128::from(a_int[i][j]) - rx) as f64
    });
    let accurate = closed_loop(&a, &r, &x);
    let plain = &a - &r * &x;
    for (got, want) in accurate.iter().zip(exact.iter()) {
        assert!(
            (got - want).abs() <= 2.0 * EPS * want.abs(),
            "{got} vs {want}"
        );
    }
    // The test has teeth: plain f64 evaluation is visibly wrong here.
    assert!((&plain - &exact).norm() > 1e3 * EPS * exact.norm());
}

/// Below this `σ_min(U11)` the property test accepts the typed verdict that
/// the problem is beyond f64 (`NoStabilizingSolution`: U11 singular to
/// working precision): the Schur solution's
/// relative error `eps/σ_min(U11)` exceeds 2e-6 there, and single-input
/// problems of order ~15–20 reach σ_min ~ 1e-13–1e-16 (‖X‖ ~ 1e12–1e16,
/// e.g. `care_beyond_f64_single_input_lqr_n17`). A verdict above it would
/// be giving up on a solvable problem. In local runs of 400 and 2000 cases
/// and one of 20000 of this distribution (other seeds), with the accurate
/// closed-loop product, the one typed verdict had σ_min = 1.7e-16, and
/// solved cases went down to σ_min = 5.9e-15.
const LQR_PROPERTY_ILL_CONDITIONED_U11: f64 = 1e-10;

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x6d75_706c_6361_7265),
        failure_persistence: None,
        ..Default::default()
    })]

    /// Random LQR problems (R = BBᵀ, Q = CᵀC + I/10): round-off residual,
    /// Hurwitz closed loop, and X ≥ 0 as LQR theory guarantees
    /// ([ZDG96] Cor. 13.8). (A, B) is controllable and Q > 0 with
    /// probability one, so a stabilizing solution exists; the only
    /// acceptable failure is the typed verdict that it is beyond f64 (U11
    /// singular to working precision), and only with σ_min(U11) below
    /// `LQR_PROPERTY_ILL_CONDITIONED_U11`.
    #[test]
    fn care_random_lqr_property(n in 1usize..=20, m in 1usize..=4, seed in proptest::prelude::any::<u64>()) {
        let (a, _, q, r) = random_lqr(n, m, seed);
        match care(&a, &q, &r) {
            Ok(s) => {
                assert_valid_solution(&a, &q, &r, &s, 1e-12);
                let x_eig = nalgebra::linalg::SymmetricEigen::try_new(s.x.clone(), EPS, 10_000).expect("converges").eigenvalues;
                proptest::prop_assert!(x_eig.min() >= -1e-12 * x_eig.max().abs());
            }
            Err(LinalgError::NoStabilizingSolution { u11_rcond, .. }) => {
                proptest::prop_assert!(
                    u11_rcond < LQR_PROPERTY_ILL_CONDITIONED_U11,
                    "typed ill-conditioning verdict at σ_min(U11) = {:e}", u11_rcond
                );
            }
            Err(e) => proptest::prop_assert!(false, "n = {}, m = {}, seed = {}: {}", n, m, seed, e),
        }
    }
}
