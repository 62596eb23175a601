//! Tests of the γ-iteration against closed forms, a textbook example with
//! its published optimum, the Glover–Doyle formulas, and the closed-loop
//! norm computed independently.

use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::gamma::{central_controller, closed_loop_test, riccati, try_gamma};
use super::normalize::NormalizedPlant;
use super::*;
use crate::lti::{Domain, StateSpace, TransferFunction};
use crate::synth::dense::{hcat, vcat};
use crate::synth::mu::{BlockStructure, FullBlock};

/// P = [A B1 B2; C1 D11 D12; C2 D21 D22] as a generalized plant whose
/// (z, w) channels form one full block.
#[allow(clippy::too_many_arguments)]
fn plant(
    a: DMatrix<f64>,
    b1: DMatrix<f64>,
    b2: DMatrix<f64>,
    c1: DMatrix<f64>,
    c2: DMatrix<f64>,
    d11: DMatrix<f64>,
    d12: DMatrix<f64>,
    d21: DMatrix<f64>,
    d22: DMatrix<f64>,
) -> GeneralizedPlant {
    let (m1, m2, p1, p2) = (b1.ncols(), b2.ncols(), c1.nrows(), c2.nrows());
    let p = StateSpace::new(
        a,
        hcat(&[&b1, &b2]),
        vcat(&[&c1, &c2]),
        vcat(&[&hcat(&[&d11, &d12]), &hcat(&[&d21, &d22])]),
        Domain::Continuous,
    )
    .unwrap();
    let structure = BlockStructure::new(vec![FullBlock { rows: p1, cols: m1 }]).unwrap();
    GeneralizedPlant::new(p, m1, m2, p1, p2, structure, vec![], vec![]).unwrap()
}

fn m(rows: usize, cols: usize, data: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(rows, cols, data)
}

/// The first-order problem
///
/// ```text
/// ẋ = a x + w1 + u,   z = (x, u),   y = x + w2 + d22·u
/// ```
///
/// (\[DGKF89\] form: D11 = 0, D12 = [0; 1], D21 = [0 1]). Both Riccati
/// equations are 2aX − (1 − γ⁻²)X² + 1 = 0, so X∞ = Y∞ =
/// (a + √(a² + β))/β with β = 1 − γ⁻² (γ > 1), and X∞ decreases in γ. The
/// coupling ρ(X∞Y∞) = X∞² < γ² is active at X∞ = γ, which gives
/// a + √(a² + β) = γβ, i.e. γ² − 2aγ − 2 = 0:
///
/// ```text
/// γ_opt = a + √(a² + 2)      (valid when γ_opt > 1, i.e. a > −1/2).
/// ```
///
/// For γ ≤ 1 and a ≥ 0 the X equation has no non-negative stabilizing
/// solution, so nothing below γ_opt is feasible. D22 does not change the set
/// of closed loops (loop shifting), hence not γ_opt.
fn first_order(a: f64, d22: f64) -> GeneralizedPlant {
    plant(
        m(1, 1, &[a]),
        m(1, 2, &[1.0, 0.0]),
        m(1, 1, &[1.0]),
        m(2, 1, &[1.0, 0.0]),
        m(1, 1, &[1.0]),
        DMatrix::zeros(2, 2),
        m(2, 1, &[0.0, 1.0]),
        m(1, 2, &[0.0, 1.0]),
        m(1, 1, &[d22]),
    )
}

fn first_order_optimum(a: f64) -> f64 {
    a + (a * a + 2.0).sqrt()
}

/// The closed loop's ‖T_zw‖∞ recomputed from the returned controller, and a
/// check that it is not below the value on a dense grid (the norm is a
/// supremum; the two evaluations of σ̄ agree to the conditioning of
/// jωI − A, 1e-7 relative for the stiff plants here).
fn independent_norm(plant: &GeneralizedPlant, k: &StateSpace) -> f64 {
    let closed = plant.p.lft_lower(k).unwrap();
    assert!(
        closed.is_stable().unwrap(),
        "the closed loop must be stable"
    );
    let norm = closed.hinf_norm().unwrap().value;
    let grid: Vec<f64> = (0..400)
        .map(|i| 10f64.powf(-4.0 + 9.0 * i as f64 / 399.0))
        .collect();
    for response in closed.freq_response(&grid).unwrap() {
        let sigma = response.svd(false, false).singular_values.max();
        assert!(
            sigma <= norm * (1.0 + 1e-7),
            "grid value {sigma} above the norm {norm}"
        );
    }
    norm
}

/// Everything the γ-iteration promises about its result.
fn assert_sound(plant: &GeneralizedPlant, result: &HinfController, tol: f64) {
    let norm = independent_norm(plant, &result.k);
    assert!(
        (norm - result.closed_loop_norm).abs() <= 1e-9 * norm,
        "reported {} vs recomputed {norm}",
        result.closed_loop_norm
    );
    assert!(
        norm <= result.gamma * (1.0 + 1e-3),
        "‖T_zw‖∞ = {norm} above γ = {}",
        result.gamma
    );
    assert!(
        (result.gamma - norm).abs() <= tol * result.gamma,
        "γ = {} but ‖T_zw‖∞ = {norm}",
        result.gamma
    );
    assert!(result.converged);
    assert!(result.gamma_infeasible < result.gamma);
    assert!(result.gamma - result.gamma_infeasible <= 1e-4 * result.gamma * (1.0 + 1e-12));
    for t in &result.tries {
        assert_eq!(t.feasible, t.verdict.is_feasible());
        assert!(!t.reason.is_empty());
        if t.feasible {
            let cl = t
                .closed_loop_norm
                .expect("a feasible try has a closed-loop norm");
            assert!(cl <= t.gamma * (1.0 + 1e-3));
        }
    }
}

#[test]
fn first_order_problem_reaches_its_closed_form_optimum() {
    for a in [-0.25, 0.0, 1.0, 2.0] {
        let expected = first_order_optimum(a);
        for d22 in [0.0, 0.5] {
            let p = first_order(a, d22);
            let result = hinf_synthesis(&p, &SynthesisOptions::default()).unwrap();
            assert!(
                (result.gamma - expected).abs() <= 1e-3 * expected,
                "a = {a}, d22 = {d22}: γ = {} vs closed form {expected}",
                result.gamma
            );
            assert!(result.gamma >= expected * (1.0 - 1e-9));
            assert_sound(&p, &result, 1e-3);
            // No controller beats the optimum.
            assert!(result.closed_loop_norm >= expected * (1.0 - 1e-8));
        }
    }
}

/// The back-off: the controller returned is the central controller at
/// (1 + gamma_backoff)·γ_min, where γ_min is what the iteration without
/// back-off returns (the closed-form optimum of the first-order problem);
/// its independently computed closed-loop norm lies between the optimum
/// and the backed-off γ.
#[test]
fn gamma_backoff_returns_the_central_controller_above_the_optimum() {
    let p = first_order(1.0, 0.0);
    let optimum = first_order_optimum(1.0);
    let tight = hinf_synthesis(&p, &SynthesisOptions::default()).unwrap();
    assert_eq!(tight.gamma, tight.gamma_smallest_feasible);
    for backoff in [0.02, 0.1] {
        let options = SynthesisOptions {
            gamma_backoff: backoff,
            ..SynthesisOptions::default()
        };
        let backed = hinf_synthesis(&p, &options).unwrap();
        assert_eq!(backed.gamma_smallest_feasible, tight.gamma);
        assert!(
            (backed.gamma - (1.0 + backoff) * tight.gamma).abs() <= 1e-12 * backed.gamma,
            "γ = {} for back-off {backoff}",
            backed.gamma
        );
        let norm = independent_norm(&p, &backed.k);
        assert!(
            norm >= optimum * (1.0 - 1e-8),
            "{norm} below the optimum {optimum}"
        );
        assert!(
            norm <= backed.gamma * (1.0 + 1e-3),
            "{norm} above γ {}",
            backed.gamma
        );
    }
}

#[test]
fn optimum_is_invariant_under_channel_rotations_and_scalings() {
    // z → Qz and w → Vw with orthogonal Q, V leave ‖T_zw‖∞ unchanged; u and
    // y scalings are absorbed by the controller.
    let a = 1.0;
    let base = first_order(a, 0.3);
    let (c, s) = (0.6, 0.8);
    let q = m(2, 2, &[c, -s, s, c]);
    let v = m(2, 2, &[c, s, -s, c]);
    let (su, sy) = (2.5, 0.2);
    let rotated = plant(
        base.p.a.clone(),
        base.b1() * v.transpose(),
        base.b2() * su,
        &q * base.c1(),
        base.c2() * sy,
        &q * base.d11() * v.transpose(),
        &q * base.d12() * su,
        base.d21() * v.transpose() * sy,
        base.d22() * (su * sy),
    );
    let result = hinf_synthesis(&rotated, &SynthesisOptions::default()).unwrap();
    let expected = first_order_optimum(a);
    assert!((result.gamma - expected).abs() <= 1e-3 * expected);
    assert_sound(&rotated, &result, 1e-3);
}

#[test]
fn gamma_below_the_optimum_is_infeasible_with_the_reason() {
    let p = first_order(1.0, 0.0);
    let normalized = NormalizedPlant::new(&p).unwrap();
    let options = SynthesisOptions::default();
    let gamma_opt = first_order_optimum(1.0);
    let below = try_gamma(&p, &normalized, 0.99 * gamma_opt, &options);
    match below.verdict {
        GammaVerdict::SpectralRadius {
            rho_xy,
            gamma_squared,
        } => {
            // ρ(XY) = X² with X from the closed form.
            let g = 0.99 * gamma_opt;
            let beta = 1.0 - 1.0 / (g * g);
            let x = (1.0 + (1.0 + beta).sqrt()) / beta;
            assert!((rho_xy - x * x).abs() <= 1e-9 * x * x);
            assert!((gamma_squared - g * g).abs() <= 1e-12 * g * g);
        }
        other => panic!("expected the coupling condition to fail, got {other:?}"),
    }
    // γ < 1 with a = 1: X∞ has no non-negative stabilizing solution.
    let low = try_gamma(&p, &normalized, 0.8, &options);
    assert!(!low.verdict.is_feasible());
    assert!(matches!(
        low.verdict,
        GammaVerdict::XRiccati { .. } | GammaVerdict::XIndefinite { .. }
    ));
    let above = try_gamma(&p, &normalized, 1.01 * gamma_opt, &options);
    assert!(above.verdict.is_feasible(), "{}", above.verdict);
    // The iteration reports every try below the optimum as infeasible.
    let result = hinf_synthesis(&p, &options).unwrap();
    for t in &result.tries {
        if t.gamma < gamma_opt * (1.0 - 1e-6) {
            assert!(
                !t.feasible,
                "γ = {} below the optimum was accepted",
                t.gamma
            );
        }
    }
}

/// A random plant of the spool valve's shape (w: 2, u: 1, z: 3, y: 1) with
/// general D11, D12, D21 and D22 ≠ 0.
fn random_plant(seed: u64, n: usize) -> GeneralizedPlant {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut r = |rows, cols, scale: f64| {
        DMatrix::from_fn(rows, cols, |_, _| {
            scale * rng.sample::<f64, _>(StandardNormal)
        })
    };
    let a = r(n, n, 1.0) - DMatrix::identity(n, n) * 1.5;
    plant(
        a,
        r(n, 2, 1.0),
        r(n, 1, 1.0),
        r(3, n, 1.0),
        r(1, n, 1.0),
        r(3, 2, 0.2),
        r(3, 1, 1.0),
        r(1, 2, 1.0),
        r(1, 1, 0.5),
    )
}

#[test]
fn observer_form_is_the_glover_doyle_central_controller() {
    let p = random_plant(7, 5);
    let options = SynthesisOptions::default();
    let optimum = hinf_synthesis(&p, &options).unwrap();
    assert_sound(&p, &optimum, 1e-3);
    let gamma = 1.3 * optimum.gamma;
    let normalized = NormalizedPlant::new(&p).unwrap();
    let solution = riccati(&normalized, gamma, &options).unwrap();
    let (k, obs) = central_controller(&normalized, &solution, gamma).unwrap();

    // The decomposition the anti-windup stage relies on, exactly.
    let names: Vec<&str> = obs.control_terms.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names, ["B2", "H12", "H2D22"]);
    let sum = obs
        .control_terms
        .iter()
        .fold(DMatrix::zeros(5, 1), |acc, t| acc + &t.matrix);
    let scale = obs.a_k.norm();
    assert!((&obs.a_bar + &sum * &obs.c_k - &obs.a_k).norm() <= 1e-13 * scale);
    assert!((&obs.b_bar + &sum * &obs.d_k - &obs.b_k).norm() <= 1e-13 * scale);
    assert_eq!(obs.a_k, k.a);
    let n = 5;
    let z_check =
        &obs.z_inf * (DMatrix::identity(n, n) - &obs.y_inf * &obs.x_inf / (gamma * gamma));
    assert!((z_check - DMatrix::identity(n, n)).norm() < 1e-10);

    // [GD88] §5 central controller with Z∞ on the input side, in the
    // normalized channels, written out independently of gamma.rs.
    let (m1, p1, p2) = (2, 3, 1);
    let f = &solution.f;
    let l = &solution.l;
    let f12 = f.rows(m1 - p2, p2).into_owned();
    let f2 = f.rows(m1, 1).into_owned();
    let l12 = l.columns(p1 - 1, 1).into_owned();
    let l2 = l.columns(p1, p2).into_owned();
    let d = &normalized.d11n;
    let (d1111, d1112, d1121, d1122) = (
        d.view((0, 0), (2, 1)).into_owned(),
        d.view((0, 1), (2, 1)).into_owned(),
        d.view((2, 0), (1, 1)).into_owned(),
        d.view((2, 1), (1, 1)).into_owned(),
    );
    let g2 = gamma * gamma;
    let inner = (DMatrix::identity(2, 2) * g2 - &d1111 * d1111.transpose())
        .try_inverse()
        .unwrap();
    let d_hat = -(&d1121 * d1111.transpose() * inner * &d1112) - d1122;
    let z = (DMatrix::identity(n, n) - &solution.y * &solution.x / g2)
        .try_inverse()
        .unwrap();
    let b = hcat(&[&normalized.b1n, &normalized.b2n]);
    let b_hat1 = -(&z * &l2) + &z * (&normalized.b2n + &l12) * &d_hat;
    let c2_f12 = &normalized.c2n + &f12;
    let c_hat1 = &f2 - &d_hat * &c2_f12;
    let a_hat = &normalized.a + &b * f - &b_hat1 * &c2_f12;
    // Undo the normalization (u = T_u ũ, ỹ = T_y y) and shift D22 back:
    // K = K₀ (1 + D22 K₀)⁻¹ as a negative feedback around K₀.
    let k0 = StateSpace::new(
        a_hat,
        b_hat1 * &normalized.t_y,
        &normalized.t_u * c_hat1,
        &normalized.t_u * d_hat * &normalized.t_y,
        Domain::Continuous,
    )
    .unwrap();
    let d22 = StateSpace::static_gain(p.d22(), Domain::Continuous).unwrap();
    let k_gd = k0.feedback(&d22, -1.0).unwrap();
    for omega in [0.0, 0.1, 1.0, 7.0, 100.0] {
        let s = Complex64::new(0.0, omega);
        let (ours, theirs) = (k.eval(s).unwrap()[(0, 0)], k_gd.eval(s).unwrap()[(0, 0)]);
        assert!(
            (ours - theirs).norm() <= 1e-8 * theirs.norm().max(1e-3),
            "ω = {omega}: {ours} vs {theirs}"
        );
    }
    // And the loop closes below γ.
    assert!(independent_norm(&p, &k) < gamma);
}

/// The mixed-sensitivity S/KS design of \[SP05\] Example 2.17 (2nd ed.;
/// Example 2.11 in the 1st ed.): G = 200/((10s + 1)(0.05s + 1)²),
/// W_P = (s/M + ω_B)/(s + ω_B A) with M = 1.5, ω_B = 10, A = 10⁻⁴, W_u = 1,
/// z = (W_P e, W_u u), e = r − G u measured. The book reports
/// γ_min = 1.37; python-control 0.10.2 `mixsyn` (SLICOT SB10AD through
/// slycot 0.7.1) gives 1.365925 on the same generalized plant.
fn skogestad_postlethwaite(g: &StateSpace, wp: &StateSpace) -> GeneralizedPlant {
    // e = r − y, y = G u: states (x_G, x_P).
    let (ng, np) = (g.order(), wp.order());
    let n = ng + np;
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, 0), (ng, ng)).copy_from(&g.a);
    a.view_mut((ng, 0), (np, ng)).copy_from(&(-&wp.b * &g.c));
    a.view_mut((ng, ng), (np, np)).copy_from(&wp.a);
    let b1 = vcat(&[&DMatrix::zeros(ng, 1), &wp.b]);
    let b2 = vcat(&[&g.b, &(-&wp.b * &g.d)]);
    let dp = wp.d[(0, 0)];
    let c_e = hcat(&[&(-&g.c), &DMatrix::zeros(1, np)]);
    let c_z1 = hcat(&[&(-&g.c * dp), &wp.c]);
    let c1 = vcat(&[&c_z1, &DMatrix::zeros(1, n)]);
    let gd = g.d[(0, 0)];
    plant(
        a,
        b1,
        b2,
        c1,
        c_e,
        m(2, 1, &[dp, 0.0]),
        m(2, 1, &[-dp * gd, 1.0]),
        m(1, 1, &[1.0]),
        m(1, 1, &[-gd]),
    )
}

fn sp_models() -> (StateSpace, StateSpace) {
    let tf = |num: Vec<f64>, den: Vec<f64>| {
        StateSpace::from_transfer_function(
            &TransferFunction::new(num, den, Domain::Continuous).unwrap(),
        )
        .unwrap()
    };
    // (10s + 1)(0.05s + 1)² = 0.025s³ + 1.0025s² + 10.1s + 1.
    let g = tf(vec![200.0], vec![0.025, 1.0025, 10.1, 1.0]);
    let (mm, wb, aa) = (1.5, 10.0, 1e-4);
    let wp = tf(vec![1.0 / mm, wb], vec![1.0, wb * aa]);
    (g, wp)
}

/// SB10AD's optimum for this plant (see [`skogestad_postlethwaite`]).
const SP_GAMMA_SB10AD: f64 = 1.365_925;

#[test]
fn skogestad_postlethwaite_mixed_sensitivity() {
    let (g, wp) = sp_models();
    let p = skogestad_postlethwaite(&g, &wp);
    let result = hinf_synthesis(&p, &SynthesisOptions::default()).unwrap();
    assert!(
        (result.gamma - SP_GAMMA_SB10AD).abs() <= 1e-3 * SP_GAMMA_SB10AD,
        "γ = {}",
        result.gamma
    );
    // The book's two-digit figure.
    assert!((result.gamma - 1.37).abs() < 0.005);
    assert_sound(&p, &result, 1e-3);
}

#[test]
fn skogestad_postlethwaite_after_a_tustin_round_trip() {
    let (g, wp) = sp_models();
    let ts = 0.01;
    let round_trip = |s: &StateSpace| s.c2d_tustin(ts, None).unwrap().d2c_tustin(None).unwrap();
    let p = skogestad_postlethwaite(&round_trip(&g), &round_trip(&wp));
    let result = hinf_synthesis(&p, &SynthesisOptions::default()).unwrap();
    assert!((result.gamma - SP_GAMMA_SB10AD).abs() <= 1e-3 * SP_GAMMA_SB10AD);
    assert_sound(&p, &result, 1e-3);
}

/// A seeded 20-state plant with poles from −10⁻² to −10³ (and one
/// unstable pair): the Riccati equations are badly scaled and Z∞ is
/// ill-conditioned near the optimum, where the closed-loop test decides.
fn twenty_state_plant() -> GeneralizedPlant {
    spread_pole_plant(20, 20, true)
}

/// A seeded n-state plant with poles from −10⁻² to −10³ in a random basis
/// (one unstable pair if asked): the family of [`twenty_state_plant`].
fn spread_pole_plant(seed: u64, n: usize, unstable_pair: bool) -> GeneralizedPlant {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut modal = DMatrix::zeros(n, n);
    let mut i = 0;
    while i < n {
        let magnitude = 10f64.powf(-2.0 + 5.0 * i as f64 / (n - 1) as f64);
        if i + 1 < n && i % 4 == 0 {
            let re = if unstable_pair && i == 8 {
                0.05 * magnitude
            } else {
                -0.3 * magnitude
            };
            let im = magnitude;
            modal[(i, i)] = re;
            modal[(i + 1, i + 1)] = re;
            modal[(i, i + 1)] = im;
            modal[(i + 1, i)] = -im;
            i += 2;
        } else {
            modal[(i, i)] = -magnitude;
            i += 1;
        }
    }
    let mut r =
        |rows, cols| DMatrix::from_fn(rows, cols, |_, _| rng.sample::<f64, _>(StandardNormal));
    let t = r(n, n) + DMatrix::identity(n, n) * 3.0;
    let t_inv = t.clone().try_inverse().unwrap();
    let a = &t * modal * &t_inv;
    plant(
        a,
        r(n, 2),
        r(n, 1),
        r(3, n),
        r(1, n),
        DMatrix::zeros(3, 2),
        m(3, 1, &[0.0, 0.0, 0.1]),
        m(1, 2, &[0.0, 0.05]),
        DMatrix::zeros(1, 1),
    )
}

#[test]
fn twenty_state_plant_gamma_equals_the_closed_loop_norm() {
    let p = twenty_state_plant();
    let result = hinf_synthesis(&p, &SynthesisOptions::default()).unwrap();
    assert_sound(&p, &result, 1e-3);
}

#[test]
fn violated_assumption_stops_synthesis() {
    let mut p = first_order(1.0, 0.0);
    p.p.d[(1, 2)] = 0.0; // D12 = 0
    assert!(matches!(
        hinf_synthesis(&p, &SynthesisOptions::default()),
        Err(SynthError::AssumptionViolated {
            assumption: crate::synth::Assumption::A3D12FullColumnRank,
            ..
        })
    ));
}

/// A 5-state plant (w: 2, u: 1, z: 3, y: 1; D11, D22 ≠ 0) on which the
/// Riccati-only tests of established tools fail (numpy
/// `default_rng(7)`: A = N(0,1) − 1.5I, B, C ~ N(0,1), D11 ~ 0.2·N(0,1),
/// D12, D21 ~ N(0,1), D22 ~ 0.5·N(0,1), entries printed with
/// `repr`). Checked by hand with python-control 0.10.2 / slycot 0.7.1:
/// `hinfsyn` (SLICOT SB10AD) returns γ = 3.2836 while ‖F_l(P, K)‖∞ of its
/// own controller is 4.0536; SB10FD accepts γ = 3.72 and 3.73 with
/// closed-loop norms 3.7309 and 3.7306 (both above γ), and at γ = 3.75
/// gives a controller with 3.7485, so γ_opt ≤ 3.7485.
fn sb10ad_counterexample() -> GeneralizedPlant {
    let a = [
        -1.4987698466425174,
        0.2987455375084699,
        -0.2741378553622176,
        -0.8905918387572742,
        -0.45467078517172255,
        -0.9916465549964624,
        -1.4398563974025615,
        1.3402152455545335,
        -0.49220651855132963,
        -0.6204748998199404,
        0.4898420501851982,
        0.35688700816006075,
        -1.3945857510021014,
        -0.9304680447082047,
        -0.02925182246327349,
        0.6953031944582878,
        -1.344214547285082,
        -0.45761576104021817,
        -3.4012227398008443,
        -1.289537739784976,
        -1.8417350377917323,
        -0.23509113107468127,
        -1.2674464814437032,
        0.2712643588217015,
        -1.3432489133757748,
    ];
    let b = [
        -0.18693094462995438,
        -2.516759710820513,
        -0.5386928958466366,
        -0.048500945401071985,
        0.11330898600330756,
        -1.5301357655053935,
        -0.47775327603393064,
        -0.9785190780566395,
        -0.8088372394255993,
        1.0608986233860787,
        -0.8075346753318965,
        -0.0325217049455206,
        0.8843898673831739,
        -0.583600432743302,
        -0.11170194958415963,
    ];
    let c = [
        0.11046414324948059,
        0.06378177425506196,
        -1.2250558264176934,
        0.0761402303770081,
        1.3588234217415376,
        -1.5471446781284823,
        0.8593826880215982,
        0.11935402569658124,
        -0.6414703941072214,
        2.000416546342423,
        0.7622597120847118,
        -1.1992889021052233,
        0.07451622877146342,
        0.5766895836701853,
        -0.1887821253507493,
        0.682910267195206,
        -0.06651732014941557,
        0.6672475608343279,
        1.438522591656152,
        -0.6756622510056528,
    ];
    let d = [
        0.04062772207792181,
        -0.09266151530768303,
        0.8987638721004078,
        0.025453682245166167,
        -0.237438905570028,
        1.145222007454132,
        -0.11586031930053464,
        -0.03923919456089934,
        -1.323527792484255,
        -0.7946423659870495,
        0.6469034225734218,
        -0.9962098920872472,
    ];
    let (a, b, c, d) = (m(5, 5, &a), m(5, 3, &b), m(4, 5, &c), m(4, 3, &d));
    plant(
        a,
        b.columns(0, 2).into_owned(),
        b.columns(2, 1).into_owned(),
        c.rows(0, 3).into_owned(),
        c.rows(3, 1).into_owned(),
        d.view((0, 0), (3, 2)).into_owned(),
        d.view((0, 2), (3, 1)).into_owned(),
        d.view((3, 0), (1, 2)).into_owned(),
        d.view((3, 2), (1, 1)).into_owned(),
    )
}

#[test]
fn regression_plant_where_sb10ad_returns_a_gamma_its_controller_misses() {
    let p = sb10ad_counterexample();
    let result = hinf_synthesis(&p, &SynthesisOptions::default()).unwrap();
    assert_sound(&p, &result, 1e-3);
    // ‖T_zw‖∞ ≥ γ_opt for every stabilizing controller, and ours is within
    // 1e-3 of γ, so γ is not below the optimum by more than that; the SB10FD
    // controller bounds the optimum from above.
    assert!(
        result.gamma <= 3.7485 * (1.0 + 1e-3),
        "γ = {}",
        result.gamma
    );
    assert!(
        result.gamma > 3.2836 * 1.1,
        "γ = {} is SB10AD's wrong answer",
        result.gamma
    );
}

#[test]
fn sound_with_the_hamiltonian_axis_test_almost_off() {
    // With the imaginary-axis test of the Hamiltonians almost off (as a
    // tool that only sorts the Schur form would do), the Riccati solutions
    // near the optimum must still be rejected, by the CARE's residual and
    // stability checks or by the closed-loop test, and the γ returned must
    // still be what the controller achieves.
    for p in [sb10ad_counterexample(), twenty_state_plant()] {
        let options = SynthesisOptions {
            imaginary_axis_tolerance: 1e-15,
            ..SynthesisOptions::default()
        };
        let result = hinf_synthesis(&p, &options).unwrap();
        assert_sound(&p, &result, 1e-3);
    }
}

#[test]
fn closed_loop_test_rejects_what_the_controller_does_not_achieve() {
    let p = first_order(1.0, 0.0);
    let gamma_opt = first_order_optimum(1.0);
    let normalized = NormalizedPlant::new(&p).unwrap();
    let options = SynthesisOptions::default();
    let solution = riccati(&normalized, 1.2 * gamma_opt, &options).unwrap();
    let (k, _) = central_controller(&normalized, &solution, 1.2 * gamma_opt).unwrap();
    let norm = independent_norm(&p, &k);
    let (verdict, found) = closed_loop_test(&p, &k, 1.2 * gamma_opt, 1e-3);
    assert!(verdict.is_ok());
    assert!((found.unwrap().0 - norm).abs() <= 1e-12 * norm);
    // The same controller judged against a γ it does not reach.
    let (verdict, _) = closed_loop_test(&p, &k, 0.9 * norm, 1e-3);
    assert!(matches!(
        verdict,
        Err(GammaVerdict::ClosedLoopNormTooLarge { norm: n, .. }) if (n - norm).abs() <= 1e-12 * norm
    ));
    // Positive feedback through the unstable plant (a = 1) destabilizes.
    let mut flipped = k.clone();
    flipped.c = -flipped.c;
    flipped.d = -flipped.d;
    let (verdict, _) = closed_loop_test(&p, &flipped, 10.0 * norm, 1e-3);
    assert!(
        matches!(verdict, Err(GammaVerdict::ClosedLoopUnstable { .. })),
        "{verdict:?}"
    );
}

/// Tries after the first feasible γ, and what plain bisection in log γ
/// from the same bracket needs: ⌈log₂(ln(γ_u/γ_l)/ln(1 + tol))⌉.
fn tries_after_the_bracket(result: &HinfController, tol: f64) -> (usize, usize) {
    let first_feasible = result.tries.iter().position(|t| t.feasible).unwrap();
    let upper = result.tries[first_feasible].gamma;
    let lower = result.tries[..first_feasible]
        .iter()
        .map(|t| t.gamma)
        .fold(result.gamma_infeasible.min(upper / 4.0), f64::max);
    let bisection = ((upper / lower).ln() / tol.ln_1p()).log2().ceil() as usize;
    (result.tries.len() - first_feasible - 1, bisection)
}

/// The norm-guided steps (module docs) keep every promise on plants where
/// the coupling condition, an X∞/Y∞ equation or the closed-loop test
/// decides: the result is sound, the smallest feasible γ tried is
/// returned and the largest infeasible one is the lower end.
#[test]
fn norm_guided_bracketing_keeps_the_bracket_ordered() {
    let options = SynthesisOptions::default();
    let (g, wp) = sp_models();
    let plants = [
        twenty_state_plant(),
        skogestad_postlethwaite(&g, &wp),
        first_order(1.0, 0.0),
        sb10ad_counterexample(),
        spread_pole_plant(0, 16, false),
        spread_pole_plant(27, 24, false),
    ];
    for p in &plants {
        let result = hinf_synthesis(p, &options).unwrap();
        assert_sound(p, &result, 1e-3);
        let feasible = result.tries.iter().filter(|t| t.feasible).map(|t| t.gamma);
        assert_eq!(feasible.fold(f64::INFINITY, f64::min), result.gamma);
        let infeasible = result.tries.iter().filter(|t| !t.feasible).map(|t| t.gamma);
        assert_eq!(infeasible.fold(0.0, f64::max), result.gamma_infeasible);
    }
}

/// Where a Riccati equation's solvability (not the coupling condition)
/// decides the optimum, the central controller's norm lies far closer to
/// γ_opt than its γ: jumps to the achieved norm and one probe close the
/// bracket that plain bisection in log γ needs 14 tries for (the
/// bisection alone took 14 on this plant).
#[test]
fn achieved_norms_close_the_bracket_where_a_riccati_equation_decides() {
    let p = spread_pole_plant(0, 16, false);
    let options = SynthesisOptions::default();
    let result = hinf_synthesis(&p, &options).unwrap();
    assert_sound(&p, &result, 1e-3);
    let last_infeasible = result.tries.iter().rev().find(|t| !t.feasible).unwrap();
    assert!(
        matches!(
            last_infeasible.verdict,
            GammaVerdict::XRiccati { .. } | GammaVerdict::YRiccati { .. }
        ),
        "{:?}",
        last_infeasible.verdict
    );
    let (after, bisection) = tries_after_the_bracket(&result, options.gamma_tolerance);
    assert!(
        after <= 4 && 3 * after < bisection,
        "{after} tries after the first feasible γ, bisection {bisection}: {:#?}",
        result.tries
    );
}

/// Regression: near the optimum of the Skogestad–Postlethwaite problem the
/// closed loop is nearly all-pass (σ̄ flat within 10⁻⁷ from 0.2 to 13
/// rad/s) and its Hamiltonian at the norm's level showed one imaginary
/// eigenvalue, its partner 5·10⁻³|λ| off the axis: the norm iteration crept
/// by 2·tol per step and gave up, and the γ-iteration took a feasible γ for
/// infeasible. The odd crossing now gets its most nearly imaginary partner.
#[test]
fn nearly_all_pass_closed_loop_norm_converges() {
    let (g, wp) = sp_models();
    let p = skogestad_postlethwaite(&g, &wp);
    let options = SynthesisOptions::default();
    let normalized = NormalizedPlant::new(&p).unwrap();
    let gamma = 1.373_497_959_679_503_2;
    let solution = riccati(&normalized, gamma, &options).unwrap();
    let (k, _) = central_controller(&normalized, &solution, gamma).unwrap();
    let norm = independent_norm(&p, &k);
    let closed = p.p.lft_lower(&k).unwrap();
    let grid: Vec<f64> = (0..2000)
        .map(|i| 10f64.powf(-1.0 + 2.0 * i as f64 / 1999.0))
        .collect();
    let grid_max = closed
        .freq_response(&grid)
        .unwrap()
        .iter()
        .map(|g| g.clone().svd(false, false).singular_values.max())
        .fold(0.0, f64::max);
    assert!(
        norm >= grid_max * (1.0 - 1e-10),
        "{norm} below the grid's {grid_max}"
    );
    assert!(norm < gamma, "{norm} not below γ = {gamma}");
}
