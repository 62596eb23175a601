//! Tests of the D-K iteration: the spool reference plant through every
//! stage, the stopping rules, the choice of the shipped iterate and the
//! D-scale realization (\[paper\] Table 1, \[ZDG96\] §11.4).

use super::*;
use crate::lti::TransferFunction;
use crate::synth::dscale::{dscale_state_space, fit_dscale};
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
    let text = include_str!("../../../tests/data/synth/spool_reference.json");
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
        "../../../tests/data/synth/spool_default_run.json"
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
    let closed_form = limit.uncertainty_weight_dc + limit.control_weight_dc / limit.plant_dc_gain;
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
        dk_iteration_with(&plant, &options, &mut |r| rows.push(r.clone()), &FailingFit).unwrap();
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
    let closed_form = limit.uncertainty_weight_dc + limit.control_weight_dc / limit.plant_dc_gain;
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
