//! Tests of the generalized plant: the interconnection against the
//! closed-form F_l(P, K) of eq. (9), the H∞ assumption checks, D-scaling,
//! the low-frequency limits and the DC floor (\[paper\] §3, \[GD88\], \[ZDG96\]).

use num_complex::Complex64;

use super::*;
use crate::synth::dense::hcat;
use crate::synth::error::Assumption;

fn tf(num: &[f64], den: &[f64]) -> TransferFunction {
    TransferFunction::new(num.to_vec(), den.to_vec(), Domain::Continuous).unwrap()
}

fn ss(num: &[f64], den: &[f64]) -> StateSpace {
    StateSpace::from_transfer_function(&tf(num, den)).unwrap()
}

fn at(t: &TransferFunction, s: Complex64) -> Complex64 {
    t.eval(s)
}

/// A biproper plant with right-half-plane zeros (as the inverse Tustin
/// map of a delayed model gives), G = 100(1 − s/200)²/((s + 1)(1 + s/200)),
/// and a W_M of order 2.
fn example() -> (TransferFunction, TransferFunction) {
    (
        tf(&[0.5, -200.0, 20000.0], &[1.0, 201.0, 200.0]),
        tf(&[0.5, 0.3, 0.1], &[0.02, 0.3, 1.0]),
    )
}

/// Regression: a plant realization with a large coupling entry made
/// ‖A‖ ≈ 1e7, and the A1/A2 candidate test Re λ ≥ −tol·‖A‖ then took
/// W_e's stable pole at −0.025 for a marginal mode and failed A1.
#[test]
fn regression_slow_stable_weight_pole_is_not_taken_for_marginal() {
    let g = StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[-1000.0, 1e7, 0.0, -500.0]),
        DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
        DMatrix::from_row_slice(1, 2, &[2e-4, 0.0]),
        DMatrix::from_element(1, 1, 0.0),
        Domain::Continuous,
    )
    .unwrap();
    let w_m = ss(&[0.2], &[1.0]);
    let plant = generalized_plant(&g, &w_m, &WeightsConfig::paper()).unwrap();
    assert!(plant.p.a.norm() > 1e6, "the regression needs a large ‖A‖");
    let report = check_hinf_assumptions(&plant).unwrap();
    assert!(
        report
            .a1_tested_modes
            .iter()
            .all(|(lambda, _)| lambda.re > -1e-3),
        "stable modes were PBH-tested: {:?}",
        report.a1_tested_modes
    );
}

#[test]
fn plant_matches_the_transfer_matrix_of_eq_9() {
    let (g_tf, wm_tf) = example();
    let weights = WeightsConfig::paper();
    let we_tf = tf(&weights.performance.num, &weights.performance.den);
    let wu_tf = tf(&weights.control.num, &weights.control.den);
    let plant = generalized_plant(
        &StateSpace::from_transfer_function(&g_tf).unwrap(),
        &StateSpace::from_transfer_function(&wm_tf).unwrap(),
        &weights,
    )
    .unwrap();
    assert_eq!(plant.order(), 2 + 2 + 2 + 1);
    for omega in [0.0, 0.01, 0.3, 2.0, 40.0, 900.0] {
        let s = Complex64::new(0.0, omega);
        let (g, wm, we, wu) = (at(&g_tf, s), at(&wm_tf, s), at(&we_tf, s), at(&wu_tf, s));
        let one = Complex64::new(1.0, 0.0);
        let zero = Complex64::new(0.0, 0.0);
        let expected = [
            [zero, zero, one],
            [-we * g * wm, we, -we * g],
            [zero, zero, wu],
            [-g * wm, one, -g],
        ];
        let got = plant.p.eval(s).unwrap();
        for (i, row) in expected.iter().enumerate() {
            for (j, want) in row.iter().enumerate() {
                let err = (got[(i, j)] - want).norm();
                assert!(
                    err <= 1e-10 * (1.0 + want.norm()),
                    "ω = {omega}: P[{i},{j}] = {} vs {want}",
                    got[(i, j)]
                );
            }
        }
    }
    // With u = K e: F_l(P, K) is eq. (9) with S = 1/(1 + GK).
    let k_tf = tf(&[2.0, 1.0], &[1.0, 0.0]);
    let closed = plant
        .close_loop(&StateSpace::from_transfer_function(&k_tf).unwrap())
        .unwrap();
    for omega in [0.05, 1.0, 30.0] {
        let s = Complex64::new(0.0, omega);
        let (g, wm, we, wu, k) = (
            at(&g_tf, s),
            at(&wm_tf, s),
            at(&we_tf, s),
            at(&wu_tf, s),
            at(&k_tf, s),
        );
        let sens = Complex64::new(1.0, 0.0) / (g * k + 1.0);
        let ks = k * sens;
        let expected = [
            [-ks * wm * g, ks],
            [-we * sens * wm * g, we * sens],
            [-wu * ks * wm * g, wu * ks],
        ];
        let got = closed.eval(s).unwrap();
        for (i, row) in expected.iter().enumerate() {
            for (j, want) in row.iter().enumerate() {
                assert!((got[(i, j)] - want).norm() <= 1e-9 * (1.0 + want.norm()));
            }
        }
    }
}

#[test]
fn low_frequency_limit_is_the_minimum_over_constant_gains() {
    let (g_tf, wm_tf) = example();
    let plant = generalized_plant(
        &StateSpace::from_transfer_function(&g_tf).unwrap(),
        &StateSpace::from_transfer_function(&wm_tf).unwrap(),
        &WeightsConfig::paper(),
    )
    .unwrap();
    let limit = plant.low_frequency_limit.unwrap();
    assert!((limit.plant_dc_gain - 100.0).abs() < 1e-9);
    assert!((limit.performance_weight_dc - 1000.0).abs() < 1e-9);
    assert!((limit.control_weight_dc - 1.1).abs() < 1e-12);
    // Brute force over real and complex k = K(0) on a fine polar grid.
    let (a, b, g) = (1000.0, 1.1, 100.0);
    let mut best = f64::INFINITY;
    for i in 0..4000 {
        // The optimal real k is g·a²/b² ≈ 8e7.
        let magnitude = 10f64.powf(-4.0 + 14.0 * i as f64 / 4000.0);
        for j in 0..64 {
            let k = Complex64::from_polar(magnitude, std::f64::consts::TAU * j as f64 / 64.0);
            let den = (k * g + 1.0).norm();
            let value = ((a * a + b * b * k.norm_sqr()).sqrt()) / den;
            best = best.min(value);
        }
    }
    assert!(limit.performance_lower_bound <= best * (1.0 + 1e-12));
    assert!(
        best <= limit.performance_lower_bound * (1.0 + 1e-3),
        "{best}"
    );
}

/// M(0) of the paper's structure under integral action (module docs of
/// [`DcFloor`]): rows (u_Δ, z_e, z_u), columns (y_Δ, r).
fn rank_one_limit(g: f64, w_m: f64, w_u: f64) -> [[f64; 2]; 3] {
    [[-w_m, 1.0 / g], [0.0, 0.0], [-w_u * w_m, w_u / g]]
}

#[test]
fn dc_floor_is_the_rank_one_closed_form() {
    let weights = WeightsConfig::paper();
    let w_u_dc = weights.control.num[1] / weights.control.den[1];
    // The example, a plant with a negative DC gain, and the reference
    // spool valve.
    let (g_tf, wm_tf) = example();
    let negative = tf(&[-3.0, -6.0], &[1.0, 3.0, 2.0]);
    let (g_ref, wm_ref) = crate::synth::models::spool_reference_models().unwrap();
    let (g_ref, wm_ref) = continuous_models(&g_ref, &wm_ref, None).unwrap();
    let cases = [
        (
            StateSpace::from_transfer_function(&g_tf).unwrap(),
            StateSpace::from_transfer_function(&wm_tf).unwrap(),
        ),
        (
            StateSpace::from_transfer_function(&negative).unwrap(),
            StateSpace::from_transfer_function(&wm_tf).unwrap(),
        ),
        (g_ref, wm_ref),
    ];
    for (g, w_m) in &cases {
        let plant = generalized_plant(g, w_m, &weights).unwrap();
        let floor = plant.dc_floor().unwrap();
        let floor = floor.floor().expect("a finite DC gain gives a floor");
        assert!(!floor.pole_at_dc);
        let (g0, wm0) = (g.dc_gain().unwrap()[(0, 0)], w_m.dc_gain().unwrap()[(0, 0)]);
        let expected = rank_one_limit(g0, wm0, w_u_dc);
        for (i, row) in expected.iter().enumerate() {
            for (j, want) in row.iter().enumerate() {
                let got = floor.limit[i][j];
                assert!(
                    (got - want).abs() <= 1e-9 * (1.0 + want.abs()),
                    "M(0)[{i},{j}] = {got} vs {want}"
                );
            }
        }
        // μ of the rank-one M(0) = Σ‖a_i‖‖b_i‖ = |W_M(0)| + |W_u(0)|/|G(0)|,
        // against the crate's upper bound.
        let closed_form = wm0.abs() + w_u_dc / g0.abs();
        assert!(
            (floor.value - closed_form).abs() <= 1e-6 * closed_form,
            "floor {} vs closed form {closed_form}",
            floor.value
        );
    }
}

#[test]
fn dc_floor_limit_is_the_closed_loop_of_an_integrating_controller() {
    // Independent of the DC equations: F_l(P, K) for a PI controller
    // K = 0.002(s + 1)/s at ω → 0.
    let (g_tf, wm_tf) = example();
    let plant = generalized_plant(
        &StateSpace::from_transfer_function(&g_tf).unwrap(),
        &StateSpace::from_transfer_function(&wm_tf).unwrap(),
        &WeightsConfig::paper(),
    )
    .unwrap();
    let k = ss(&[0.002, 0.002], &[1.0, 0.0]);
    let closed = plant.close_loop(&k).unwrap();
    assert!(closed.is_stable().unwrap(), "the PI loop must be stable");
    let floor = plant.dc_floor().unwrap();
    let limit = &floor.floor().unwrap().limit;
    let m = closed.eval(Complex64::new(0.0, 1e-10)).unwrap();
    for (i, row) in limit.iter().enumerate() {
        for (j, want) in row.iter().enumerate() {
            assert!(
                (m[(i, j)] - want).norm() <= 1e-5 * (1.0 + want.abs()),
                "F_l(P, K)(j·1e-10)[{i},{j}] = {} vs M(0) = {want}",
                m[(i, j)]
            );
        }
    }
}

#[test]
fn dc_floor_of_an_integrating_plant_is_the_uncertainty_alone() {
    // G = 5/(s(0.1s + 1)) has no P(0); 1/G(0) = 0, so the control term
    // of the floor vanishes and M(0) = [−W_M 0; 0 0; −W_u W_M 0].
    let g = ss(&[5.0], &[0.1, 1.0, 0.0]);
    let w_m = ss(&[0.2, 0.3], &[0.01, 1.0]);
    let weights = WeightsConfig::paper();
    let plant = generalized_plant(&g, &w_m, &weights).unwrap();
    let floor = plant.dc_floor().unwrap();
    let floor = floor.floor().expect("the DC equations are regular");
    assert!(floor.pole_at_dc);
    let w_u_dc = weights.control.num[1] / weights.control.den[1];
    let expected = [[-0.3, 0.0], [0.0, 0.0], [-w_u_dc * 0.3, 0.0]];
    for (i, row) in expected.iter().enumerate() {
        for (j, want) in row.iter().enumerate() {
            let got = floor.limit[i][j];
            assert!(
                (got - want).abs() <= 1e-9,
                "M(0)[{i},{j}] = {got} vs {want}"
            );
        }
    }
    assert!((floor.value - 0.3).abs() <= 1e-6, "{}", floor.value);
}

#[test]
fn no_dc_floor_when_the_plant_blocks_dc() {
    // G = s/(s + 1)² has a zero at s = 0: integral action cannot make
    // the error vanish, R(0) is singular and no floor is claimed.
    let g = ss(&[1.0, 0.0], &[1.0, 2.0, 1.0]);
    let w_m = ss(&[0.2], &[1.0]);
    let plant = generalized_plant(&g, &w_m, &WeightsConfig::paper()).unwrap();
    match plant.dc_floor().unwrap() {
        DcFloorOutcome::Unavailable { reason } => {
            assert!(reason.contains("singular"), "{reason}")
        }
        other => panic!("expected no floor, got {other:?}"),
    }
}

#[test]
fn continuous_models_invert_tustin() {
    let ts = 0.01;
    let g_c = ss(&[-0.5, 100.0], &[0.01, 1.1, 1.0]);
    let wm_c = ss(&[0.5, 0.3, 0.1], &[0.02, 0.3, 1.0]);
    let g_d = g_c
        .c2d_tustin(ts, None)
        .unwrap()
        .to_transfer_function()
        .unwrap();
    let wm_d = wm_c
        .c2d_tustin(ts, None)
        .unwrap()
        .to_transfer_function()
        .unwrap();
    let (g, wm) = continuous_models(&g_d, &wm_d, None).unwrap();
    for omega in [0.1, 10.0, 250.0] {
        let s = Complex64::new(0.0, omega);
        for (got, want) in [(&g, &g_c), (&wm, &wm_c)] {
            let (x, y) = (got.eval(s).unwrap()[(0, 0)], want.eval(s).unwrap()[(0, 0)]);
            assert!((x - y).norm() <= 1e-8 * y.norm());
        }
    }
    // A delay z⁻¹ maps to (1 − sTs/2)/(1 + sTs/2): biproper with a zero at 2/Ts.
    let delay = TransferFunction::from_z_inverse(&[0.0, 1.0], &[1.0], ts).unwrap();
    let (d, _) = continuous_models(&delay, &wm_d, None).unwrap();
    assert!((d.d[(0, 0)] + 1.0).abs() < 1e-12);
    let zeros = d.zeros().unwrap();
    assert_eq!(zeros.len(), 1);
    assert!((zeros[0].re - 2.0 / ts).abs() < 1e-9 && zeros[0].im.abs() < 1e-9);
    // Mismatched sample times are an error.
    let other = TransferFunction::from_z_inverse(&[1.0], &[1.0, -0.5], 0.02).unwrap();
    assert!(matches!(
        continuous_models(&g_d, &other, None),
        Err(SynthError::SampleTimeMismatch { .. })
    ));
    assert!(matches!(
        continuous_models(&g_d, &tf(&[1.0], &[1.0, 1.0]), None),
        Err(SynthError::WrongDomain { .. })
    ));
}

#[test]
fn default_plant_satisfies_the_assumptions() {
    let (g_tf, wm_tf) = example();
    let plant = generalized_plant(
        &StateSpace::from_transfer_function(&g_tf).unwrap(),
        &StateSpace::from_transfer_function(&wm_tf).unwrap(),
        &WeightsConfig::paper(),
    )
    .unwrap();
    let report = check_hinf_assumptions(&plant).unwrap();
    // D12 = [1; 0; 0.11]: σ = √(1 + 0.0121). D21 = [−G(∞)W_M(∞), 1].
    assert!((report.d12_singular_values[0] - (1.0f64 + 0.0121).sqrt()).abs() < 1e-12);
    let gm: f64 = 0.5 * (0.5 / 0.02);
    assert!((report.d21_singular_values[0] - (1.0 + gm * gm).sqrt()).abs() < 1e-9);
    // The zeros of P21 include the pole of W_u (its state is not driven by w).
    assert!(report.p21_zeros.iter().any(|z| (z.re + 5.0).abs() < 1e-8));
    assert!(report.min_zero_axis_distance > 1e-3);
}

/// A one-disturbance, one-control plant with one error and one
/// measurement from its blocks (row-major).
#[allow(clippy::too_many_arguments)]
fn small_plant(
    n: usize,
    a: &[f64],
    b1: &[f64],
    b2: &[f64],
    c1: &[f64],
    c2: &[f64],
    d12: f64,
    d21: f64,
) -> GeneralizedPlant {
    let b = hcat(&[
        &DMatrix::from_column_slice(n, 1, b1),
        &DMatrix::from_column_slice(n, 1, b2),
    ]);
    let c = vcat(&[
        &DMatrix::from_row_slice(1, n, c1),
        &DMatrix::from_row_slice(1, n, c2),
    ]);
    let d = DMatrix::from_row_slice(2, 2, &[0.0, d12, d21, 0.0]);
    let p = StateSpace::new(
        DMatrix::from_row_slice(n, n, a),
        b,
        c,
        d,
        Domain::Continuous,
    )
    .unwrap();
    let structure = BlockStructure::new(vec![FullBlock { rows: 1, cols: 1 }]).unwrap();
    GeneralizedPlant::new(p, 1, 1, 1, 1, structure, vec![], vec![]).unwrap()
}

fn failed(plant: &GeneralizedPlant) -> Assumption {
    match check_hinf_assumptions(plant) {
        Err(SynthError::AssumptionViolated { assumption, .. }) => assumption,
        other => panic!("expected an assumption violation, got {other:?}"),
    }
}

#[test]
fn each_violated_assumption_is_named() {
    let a = [1.0, 0.0, 0.0, -1.0];
    // The unstable mode λ = 1 is not reached by u.
    let p = small_plant(
        2,
        &a,
        &[1.0, 1.0],
        &[0.0, 1.0],
        &[1.0, 1.0],
        &[1.0, 1.0],
        1.0,
        1.0,
    );
    assert_eq!(failed(&p), Assumption::A1Stabilizable);
    // … or not seen by y.
    let p = small_plant(
        2,
        &a,
        &[1.0, 1.0],
        &[1.0, 1.0],
        &[1.0, 1.0],
        &[0.0, 1.0],
        1.0,
        1.0,
    );
    assert_eq!(failed(&p), Assumption::A2Detectable);
    let p = small_plant(
        2,
        &a,
        &[1.0, 1.0],
        &[1.0, 1.0],
        &[1.0, 1.0],
        &[1.0, 1.0],
        0.0,
        1.0,
    );
    assert_eq!(failed(&p), Assumption::A3D12FullColumnRank);
    let p = small_plant(
        2,
        &a,
        &[1.0, 1.0],
        &[1.0, 1.0],
        &[1.0, 1.0],
        &[1.0, 1.0],
        1.0,
        0.0,
    );
    assert_eq!(failed(&p), Assumption::A4D21FullRowRank);
    // P12 = 1 − 1/(s + 1) = s/(s + 1): a zero at s = 0.
    let p = small_plant(1, &[-1.0], &[1.0], &[1.0], &[-1.0], &[1.0], 1.0, 1.0);
    assert_eq!(failed(&p), Assumption::A5NoImaginaryAxisZerosP12);
    // P21 likewise.
    let p = small_plant(1, &[-1.0], &[1.0], &[1.0], &[1.0], &[-1.0], 1.0, 1.0);
    assert_eq!(failed(&p), Assumption::A6NoImaginaryAxisZerosP21);
    // A well-posed one passes.
    let p = small_plant(1, &[-1.0], &[1.0], &[1.0], &[1.0], &[1.0], 1.0, 1.0);
    let report = check_hinf_assumptions(&p).unwrap();
    assert!((report.p12_zeros[0].re + 2.0).abs() < 1e-12);
}

#[test]
fn d_scaling_scales_the_uncertainty_channel() {
    let (g_tf, wm_tf) = example();
    let plant = generalized_plant(
        &StateSpace::from_transfer_function(&g_tf).unwrap(),
        &StateSpace::from_transfer_function(&wm_tf).unwrap(),
        &WeightsConfig::paper(),
    )
    .unwrap();
    let d_tf = tf(&[2.0, 3.0], &[1.0, 5.0]);
    let scaled = plant
        .scaled(&[StateSpace::from_transfer_function(&d_tf).unwrap()])
        .unwrap();
    assert_eq!(scaled.order(), plant.order() + 2);
    for omega in [0.0, 0.7, 20.0] {
        let s = Complex64::new(0.0, omega);
        let d = at(&d_tf, s);
        let (p, q) = (plant.p.eval(s).unwrap(), scaled.p.eval(s).unwrap());
        for i in 0..4 {
            for j in 0..3 {
                let left = if i == 0 { d } else { Complex64::new(1.0, 0.0) };
                let right = if j == 0 { d } else { Complex64::new(1.0, 0.0) };
                let want = left * p[(i, j)] / right;
                assert!((q[(i, j)] - want).norm() <= 1e-10 * (1.0 + want.norm()));
            }
        }
    }
    // A non-minimum-phase scaling has no stable inverse.
    let bad = StateSpace::from_transfer_function(&tf(&[1.0, -3.0], &[1.0, 5.0])).unwrap();
    assert!(plant.scaled(&[bad]).is_err());
    assert!(plant.scaled(&[]).is_err());
}
