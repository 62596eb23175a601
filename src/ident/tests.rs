//! End-to-end tests of [`identify`] on data from known systems.

use super::*;
use crate::ident::test_support::{bj_truth, simulate, white};

fn datasets(truth: &BoxJenkins, n: usize, noise: f64, seed: u64) -> (Dataset, Dataset) {
    let (u, y) = simulate(truth, n, noise, seed);
    let (uv, yv) = simulate(truth, n, noise, seed + 1);
    // An operating point, to be removed by the default mean removal.
    let shift = |v: Vec<f64>, c: f64| v.into_iter().map(|x| x + c).collect::<Vec<_>>();
    (
        Dataset::new(0.01, shift(u, 0.2), shift(y, 3.0)).unwrap(),
        Dataset::new(0.01, shift(uv, 0.2), shift(yv, 3.0)).unwrap(),
    )
}

fn small_options(truth: &BoxJenkins) -> IdentOptions {
    let (nb, nc, nd, nf) = truth.orders();
    IdentOptions {
        arx: ArxGrid {
            na: (1, 4),
            nb: (1, 4),
            nk: (0, 3),
            keep: 10,
        },
        bj: BjOrders {
            nb,
            nc,
            nd,
            nf,
            nk: None,
            delay_search_width: 1,
        },
        ..IdentOptions::default()
    }
}

#[test]
fn identifies_a_known_box_jenkins_system_end_to_end() {
    let truth = bj_truth();
    let (est, val) = datasets(&truth, 5000, 0.3, 21);
    let m = identify(&est, &val, &small_options(&truth)).unwrap();
    assert!(m.pem.converged);
    assert_eq!(m.bj.nk, 1, "the chosen delay must be the true one");
    assert_eq!(
        m.arx_best.nk, 1,
        "the AIC-best ARX delay must be the true one"
    );
    // Delays 0, 1, 2 were tried; the true one has the lowest cost.
    let tried: Vec<usize> = m.delay_candidates.iter().map(|c| c.nk).collect();
    assert_eq!(tried, vec![0, 1, 2]);
    assert_eq!(m.parameters.len(), truth.parameter_count());
    // Within 4σ of the truth, parameter by parameter.
    for ((est, sd), (t, name)) in m
        .parameters
        .iter()
        .zip(&m.parameter_std)
        .zip(truth.parameters().iter().zip(&m.parameter_names))
    {
        assert!((est - t).abs() < 4.0 * sd, "{name}: {est} ± {sd} vs {t}");
    }
    assert!((m.lambda / 0.09 - 1.0).abs() < 0.1, "λ̂ = {}", m.lambda);
    assert!((m.operating_point.y - 3.0).abs() < 0.1);
    let v = &m.validation;
    assert!(
        v.residuals.residuals_white && v.residuals.residuals_independent_of_input,
        "{}",
        v.verdict
    );
    // The simulated-output fit is bounded by the noise share of the output.
    assert!(v.fit_validation_nrmse > 50.0 && v.fit_validation_nrmse < 100.0);
    // The two fit measures are tied: J₆ = (1 − J/100)²·100.
    let j = v.fit_validation_nrmse;
    assert!((v.fit_validation_eq6_variance_ratio - (1.0 - j / 100.0).powi(2) * 100.0).abs() < 1e-9);
    assert!(v.prediction_fit_validation_nrmse > v.fit_validation_nrmse);
    // The lti forms evaluate to B/F and C/D on the unit circle.
    let (g, h) = (m.plant_tf().unwrap(), m.noise_tf().unwrap());
    for w in [0.3, 3.0, 30.0] {
        let z = num_complex::Complex64::from_polar(1.0, w * 0.01);
        let zi = z.inv();
        let expected_g = zi.powu(m.bj.nk as u32) * polynomial::evaluate(&m.bj.b, zi)
            / polynomial::evaluate(&m.bj.f, zi);
        let expected_h = polynomial::evaluate(&m.bj.c, zi) / polynomial::evaluate(&m.bj.d, zi);
        assert!((g.eval(z) - expected_g).norm() < 1e-12 * expected_g.norm());
        assert!((h.eval(z) - expected_h).norm() < 1e-12 * expected_h.norm());
    }
    assert_eq!(v.residuals.autocorrelation.len(), 26);
    assert_eq!(v.residuals.cross_correlation.len(), 51);
}

#[test]
fn a_model_with_too_little_noise_dynamics_fails_the_whiteness_test() {
    // Fitting an output-error structure (C = D = 1) to coloured noise leaves
    // coloured residuals.
    let truth = bj_truth();
    let (est, val) = datasets(&truth, 5000, 0.3, 23);
    let mut options = small_options(&truth);
    options.bj.nc = 0;
    options.bj.nd = 0;
    let m = identify(&est, &val, &options).unwrap();
    assert!(!m.validation.residuals.residuals_white);
    assert!(
        m.validation.verdict.contains("NOT white"),
        "{}",
        m.validation.verdict
    );
}

#[test]
fn non_finite_samples_are_errors() {
    let truth = bj_truth();
    let (mut est, val) = datasets(&truth, 500, 0.3, 1);
    est.u[17] = f64::NAN;
    let err = identify(&est, &val, &small_options(&truth)).unwrap_err();
    assert!(
        matches!(
            err,
            IdentError::NotFinite {
                role: Role::Estimation,
                signal: "u",
                index: 17,
                ..
            }
        ),
        "{err}"
    );
    let (est, mut val) = datasets(&truth, 500, 0.3, 1);
    val.y[3] = f64::INFINITY;
    assert!(matches!(
        identify(&est, &val, &small_options(&truth)),
        Err(IdentError::NotFinite {
            role: Role::Validation,
            ..
        })
    ));
}

#[test]
fn fewer_samples_than_parameters_is_an_error() {
    let truth = bj_truth();
    let (est, val) = datasets(&truth, 5, 0.3, 1);
    assert!(matches!(
        identify(&est, &val, &small_options(&truth)),
        Err(IdentError::TooShort { .. })
    ));
}

#[test]
fn zero_orders_where_one_is_required_are_errors() {
    // `identify` validates its options before any work, and the error names
    // the config key.
    let truth = bj_truth();
    let (est, val) = datasets(&truth, 500, 0.3, 1);
    let zero_order = |key: &str, set: &dyn Fn(&mut IdentOptions)| {
        let mut options = small_options(&truth);
        set(&mut options);
        match identify(&est, &val, &options) {
            Err(IdentError::Options(OptionsError {
                key: k,
                fault:
                    OptionFault::BelowMinimum {
                        value: 0, min: 1, ..
                    },
            })) => assert_eq!(k, key),
            other => panic!("{key}: {other:?}"),
        }
    };
    zero_order("identification.bj.nb", &|o| o.bj.nb = 0);
    zero_order("identification.arx.nb", &|o| o.arx.nb = (0, 3));
    zero_order("identification.residual_lags", &|o| o.residual_lags = 0);
}

#[test]
fn a_constant_or_poorly_exciting_input_is_an_error() {
    let truth = bj_truth();
    let (_, val) = datasets(&truth, 500, 0.3, 1);
    let constant = Dataset::new(0.01, vec![0.7; 500], white(500, 1.0, 3)).unwrap();
    assert!(matches!(
        identify(&constant, &val, &small_options(&truth)),
        Err(IdentError::ConstantInput)
    ));
    let sine: Vec<f64> = (0..500).map(|k| (0.2 * k as f64).sin()).collect();
    let one_tone = Dataset::new(0.01, sine, white(500, 1.0, 3)).unwrap();
    // Without offset removal the tone stays a pure sinusoid, exciting of
    // order 2 exactly (mean removal would add a constant: order 3).
    let options = IdentOptions {
        offset: OffsetRemoval::None,
        ..small_options(&truth)
    };
    assert!(matches!(
        identify(&one_tone, &val, &options),
        Err(IdentError::NotPersistentlyExciting { found: 2, .. })
    ));
}

#[test]
fn a_non_converging_pem_is_an_error_holding_the_best_iterate() {
    let truth = bj_truth();
    let (est, val) = datasets(&truth, 2000, 0.3, 5);
    let mut options = small_options(&truth);
    options.pem.max_iterations = 1;
    match identify(&est, &val, &options) {
        Err(IdentError::PemNotConverged { best }) => {
            assert!(!best.pem.converged);
            assert_eq!(best.pem.stop_reason, StopReason::IterationLimit);
            assert!(best.pem.final_cost <= best.pem.initial_cost);
            assert!(best.validation.verdict.contains("did NOT converge"));
        }
        other => panic!("expected PemNotConverged, got {other:?}"),
    }
    options.pem.require_convergence = false;
    let m = identify(&est, &val, &options).unwrap();
    assert!(!m.pem.converged);
}

#[test]
fn mismatched_sample_times_are_an_error() {
    let truth = bj_truth();
    let (est, mut val) = datasets(&truth, 500, 0.3, 1);
    val.ts = 0.02;
    assert!(matches!(
        identify(&est, &val, &small_options(&truth)),
        Err(IdentError::SampleTimeMismatch { .. })
    ));
}

#[test]
fn the_papers_setting_on_an_eighth_order_truth() {
    // Default options (1000 ARX structures, BJ(8, 2, 8, 8)) on a sweep plus
    // noise, as in the paper's §2, from a known 8th-order Box–Jenkins system.
    let truth = crate::ident::test_support::eighth_order_truth();
    let record = |seed: u64| {
        let u = crate::ident::test_support::sweep_with_noise(6000, seed);
        let e = white(6000, 0.01, seed + 1);
        let mut y = truth.simulate(&u);
        for (yi, vi) in y.iter_mut().zip(polynomial::filter(&truth.c, &truth.d, &e)) {
            *yi += vi;
        }
        Dataset::new(0.01, u, y).unwrap()
    };
    let (est, val) = (record(31), record(33));
    let m = identify(&est, &val, &IdentOptions::default()).unwrap();
    assert_eq!(m.arx_structures, 1000);
    assert!(m.pem.converged, "{:?}", m.pem);
    assert!((m.lambda / 1e-4 - 1.0).abs() < 0.05, "λ̂ = {}", m.lambda);
    let v = &m.validation;
    // On fresh data the residual variance stays near λ̂ (no overfitting) and
    // the residuals are independent of the input (G is right). Whiteness is
    // not asserted: with 10 noise parameters from N = 6000 the estimated C/D
    // leaves correlations that the 99 % χ² test may catch (on this seed the
    // true model's validation residuals give χ² = 25, the estimate's 46).
    assert!(
        (v.validation_residual_variance / m.lambda - 1.0).abs() < 0.1,
        "{v:?}"
    );
    assert!(v.residuals.residuals_independent_of_input, "{}", v.verdict);
    // The true |G| lies inside ±3σ_|G| at (almost) every frequency.
    let omegas = frequency::nyquist_grid(0.01, 200, 1e-3);
    let response =
        frequency::uncertain_response(&m.bj, &m.covariance, frequency::Part::Plant, &omegas, 0.01)
            .unwrap();
    let truth_response = frequency::uncertain_response(
        &truth,
        &DMatrix::zeros(m.parameters.len(), m.parameters.len()),
        frequency::Part::Plant,
        &omegas,
        0.01,
    )
    .unwrap();
    let inside = (0..omegas.len())
        .filter(|&k| {
            (response.magnitude[k] - truth_response.magnitude[k]).abs()
                <= 3.0 * response.sigma_magnitude[k]
        })
        .count();
    eprintln!(
        "true |G| inside ±3σ at {inside} of {} frequencies",
        omegas.len()
    );
    assert!(inside as f64 >= 0.9 * omegas.len() as f64, "{inside}");
}

#[test]
fn both_starts_reach_the_same_minimum_on_a_well_posed_problem() {
    let truth = bj_truth();
    let (est, val) = datasets(&truth, 3000, 0.3, 41);
    let run = |start| {
        let options = IdentOptions {
            start,
            ..small_options(&truth)
        };
        identify(&est, &val, &options).unwrap()
    };
    let paper = run(StartStrategy::Paper);
    let staged = run(StartStrategy::Staged);
    let best = run(StartStrategy::Best);
    assert_eq!(paper.bj_start.chosen, StartStrategy::Paper);
    assert!(paper.bj_start.staged.is_none() && paper.bj_start.staged_final_cost.is_none());
    assert_eq!(staged.bj_start.chosen, StartStrategy::Staged);
    assert!(staged.bj_start.paper_final_cost.is_none());
    let (a, b) = (paper.pem.final_cost, staged.pem.final_cost);
    assert!((a - b).abs() < 1e-6 * a, "{a} vs {b}");
    // "best" keeps the lower of the two, and reports both.
    assert_eq!(best.bj_start.paper_final_cost, Some(a));
    assert_eq!(best.bj_start.staged_final_cost, Some(b));
    assert_eq!(best.pem.final_cost, a.min(b));
    // The same minimum: the estimates agree to a small fraction of σ.
    for ((p, q), s) in paper
        .parameters
        .iter()
        .zip(&staged.parameters)
        .zip(&paper.parameter_std)
    {
        assert!((p - q).abs() < 0.05 * s, "{p} vs {q} (σ = {s})");
    }
}

#[test]
fn frequency_uncertainty_rejects_bad_grids() {
    let truth = bj_truth();
    let (est, val) = datasets(&truth, 1000, 0.3, 43);
    let m = identify(&est, &val, &small_options(&truth)).unwrap();
    let grid = |points, lowest| UncertaintyOptions {
        grid_points: points,
        lowest_fraction_of_nyquist: lowest,
        ..UncertaintyOptions::default()
    };
    assert!(weight::frequency_uncertainty(&m, &grid(1, 1e-3)).is_err());
    assert!(weight::frequency_uncertainty(&m, &grid(50, 0.0)).is_err());
    assert!(weight::frequency_uncertainty(&m, &grid(50, 1.0)).is_err());
    let u = weight::frequency_uncertainty(&m, &grid(50, 1e-2)).unwrap();
    assert_eq!(u.bound.len(), 50);
    // ℓ = 3σ/|G| entry by entry.
    for k in 0..50 {
        let expected = 3.0 * u.response.sigma_magnitude[k] / u.response.magnitude[k];
        assert!((u.bound[k] - expected).abs() <= 1e-15 * expected);
    }
    assert!((u.response.omegas[49] - std::f64::consts::PI / 0.01).abs() < 1e-9);
}

#[test]
fn the_uncertainty_weight_covers_the_bound_on_a_known_system() {
    let truth = crate::ident::test_support::eighth_order_truth();
    let record = |seed: u64| {
        let u = crate::ident::test_support::sweep_with_noise(6000, seed);
        let e = white(6000, 0.01, seed + 1);
        let mut y = truth.simulate(&u);
        for (yi, vi) in y.iter_mut().zip(polynomial::filter(&truth.c, &truth.d, &e)) {
            *yi += vi;
        }
        Dataset::new(0.01, u, y).unwrap()
    };
    let estimation = record(51);
    let m = identify(&estimation, &record(53), &IdentOptions::default()).unwrap();
    let evidence = ModelEvidence {
        estimation: &estimation,
        records: &[],
    };
    let options = UncertaintyOptions::default();
    let u = uncertainty_model(&m, &evidence, &IdentOptions::default()).unwrap();
    assert_eq!(u.omegas.len(), options.grid_points);
    assert!((u.omegas.last().unwrap() - std::f64::consts::PI / 0.01).abs() < 1e-9);
    // W_M is discrete, stable and minimum phase, of the asked orders.
    assert_eq!(u.w_m.domain, crate::lti::Domain::Discrete { ts: 0.01 });
    assert!(u.w_m.poles().unwrap().iter().all(|p| p.norm() < 1.0));
    assert!(u.w_m.zeros().unwrap().iter().all(|z| z.norm() < 1.0));
    assert_eq!(u.w_m.den_degree(), 7);
    // It lies on or above the bound at every grid point, and the reported
    // magnitudes are those of the returned W_M.
    let response = u.w_m.freq_response(&u.omegas);
    for (k, ((w, m), l)) in response
        .iter()
        .zip(&u.w_m_magnitude)
        .zip(&u.bound)
        .enumerate()
    {
        assert!((w.norm() - m).abs() <= 1e-9 * m, "k = {k}");
        assert!(*m >= l * (1.0 - 1e-12), "k = {k}");
    }
    assert!(u.scale_applied >= 1.0);
    let ratios: Vec<f64> = u
        .w_m_magnitude
        .iter()
        .zip(&u.bound)
        .map(|(w, l)| w / l)
        .collect();
    let largest = ratios.iter().copied().fold(0.0, f64::max);
    assert!((u.worst_over_bound - largest).abs() <= 1e-9 * largest);
    eprintln!(
        "W_M: scale {:.4}, worst under {:.4}, worst over {:.4}",
        u.scale_applied, u.worst_under_bound, u.worst_over_bound
    );
    // The paper's 7/6 orders are not biproper: the kernel refuses them.
    let paper_orders = IdentOptions {
        uncertainty: UncertaintyOptions {
            weight_orders: (7, 6),
            ..options
        },
        ..IdentOptions::default()
    };
    assert!(uncertainty_model(&m, &evidence, &paper_orders).is_err());
}

#[test]
fn progress_counts_every_delay_candidate_and_changes_nothing() {
    let truth = bj_truth();
    let (est, val) = datasets(&truth, 3000, 0.3, 5);
    let options = IdentOptions {
        start: StartStrategy::Best,
        ..small_options(&truth)
    };
    let mut events = Vec::new();
    let reported = identify_reporting(&est, &val, &options, &mut |p| events.push(p)).unwrap();
    let tried: Vec<usize> = reported.delay_candidates.iter().map(|c| c.nk).collect();
    // One opening event, then one as each candidate ends.
    assert_eq!(events.len(), tried.len() + 1, "{events:?}");
    for (k, event) in events.iter().enumerate() {
        assert_eq!((event.done, event.total), (k, tried.len()), "{events:?}");
    }
    let mut finished: Vec<usize> = events[1..].iter().map(|e| e.nk).collect();
    finished.sort_unstable();
    assert_eq!(finished, tried, "each candidate ends once");
    assert_eq!(reported, identify(&est, &val, &options).unwrap());
}
