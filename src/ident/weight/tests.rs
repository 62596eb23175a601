//! Tests of the uncertainty bound and its weight: ℓ against the delta
//! method, the cover figures, W_M fits of every method covering the bound
//! after the exact scale, and the uncertain model of eq. (7).

use super::fit::NYQUIST_STAND_IN_FACTOR;
use super::*;
use crate::ident::options::WeightFitMethod;
use crate::lti::Domain;

#[test]
fn bound_is_k_sigma_over_the_magnitude() {
    let response = UncertainResponse {
        omegas: vec![1.0, 2.0],
        magnitude: vec![2.0, 0.5],
        phase: vec![0.0, 0.0],
        sigma_magnitude: vec![0.1, 0.05],
        sigma_phase: vec![0.0, 0.0],
    };
    let b = multiplicative_bound(&response, 3.0).unwrap();
    assert!((b[0] - 0.15).abs() < 1e-15 && (b[1] - 0.3).abs() < 1e-15);
    let mut zero = response.clone();
    zero.magnitude[1] = 0.0;
    assert!(matches!(
        multiplicative_bound(&zero, 3.0),
        Err(IdentError::ZeroGain { omega }) if omega == 2.0
    ));
    assert!(multiplicative_bound(&response, -1.0).is_err());
}

#[test]
fn cover_scales_a_fit_exactly_onto_the_bound() {
    let omegas = [1.0, 2.0, 3.0];
    let bound = [1.0, 2.0, 1.0];
    // The fit dips to 80 % of the bound at ω = 2 and exceeds it by 50 % at ω = 3.
    let fitted = [1.0, 1.6, 1.5];
    let c = cover(&omegas, &bound, &fitted).unwrap();
    assert!((c.scale_applied - 1.25).abs() < 1e-15);
    assert!((c.worst_under_bound - 0.8).abs() < 1e-15);
    assert_eq!(c.worst_under_omega, 2.0);
    assert!((c.worst_over_bound - 1.875).abs() < 1e-15);
    assert_eq!(c.worst_over_omega, 3.0);
    // Final ratios 1.25, 1, 1.875.
    let db = |r: f64| 20.0 * r.log10();
    assert!((c.median_over_bound_db - db(1.25)).abs() < 1e-12);
    assert!((c.mean_over_bound_db - (db(1.25) + db(1.875)) / 3.0).abs() < 1e-12);
    // A fit above the bound everywhere is scaled down until it touches:
    // ratios 2, 1.5, 1.5 become 4/3, 1, 1.
    let c = cover(&omegas, &bound, &[2.0, 3.0, 1.5]).unwrap();
    assert!((c.scale_applied - 1.0 / 1.5).abs() < 1e-15);
    assert!((c.worst_over_bound - 4.0 / 3.0).abs() < 1e-15);
    assert_eq!(c.median_over_bound_db, 0.0);
    assert!((c.mean_over_bound_db - db(4.0 / 3.0) / 3.0).abs() < 1e-12);
    assert!(cover(&omegas, &bound, &[1.0, 0.0, 1.0]).is_err());
}

/// Returns a fixed continuous function whatever the data: the pipeline
/// around the fitter is then checked against its known magnitude.
struct Known(TransferFunction);

impl MagnitudeFitter for Known {
    fn fit(
        &self,
        omegas: &[f64],
        magnitudes: &[f64],
        weights: &[f64],
        _: (usize, usize),
    ) -> Result<MagnitudeFit, String> {
        assert_eq!(omegas.len(), magnitudes.len());
        assert_eq!(omegas.len(), weights.len());
        assert!(omegas.iter().all(|w| w.is_finite() && *w > 0.0));
        // Only the transfer function goes on; the rest is for form's sake.
        let tf = &self.0;
        Ok(MagnitudeFit {
            tf: tf.clone(),
            gain: tf.num[0] / tf.den[0],
            zeros: tf.zeros().unwrap(),
            poles: tf.poles().unwrap(),
            max_log_error: 0.0,
            rms_log_error: 0.0,
            iterations: 0,
            refinement_steps: 0,
        })
    }
}

fn lead_lag() -> TransferFunction {
    // W_c(s) = 0.1 (s/5 + 1)/(s/500 + 1): stable, minimum phase.
    TransferFunction::new(vec![0.02, 0.1], vec![0.002, 1.0], Domain::Continuous).unwrap()
}

#[test]
fn the_weight_keeps_the_continuous_magnitude_on_the_warped_grid_and_covers_the_bound() {
    let ts = 0.01;
    let omegas = frequency::nyquist_grid(ts, 60, 1e-3);
    let wc = lead_lag();
    let exact: Vec<f64> = omegas
        .iter()
        .map(|&w| {
            wc.eval(num_complex::Complex64::new(0.0, tustin_warp(w, ts)))
                .norm()
        })
        .collect();
    // At Nyquist ω_c = ∞: |W_c(∞)| = 0.02/0.002 = 10.
    assert!(exact.last().unwrap().is_infinite() || (exact.last().unwrap() - 10.0).abs() < 1e-6);
    let mut bound: Vec<f64> = exact
        .iter()
        .map(|m| if m.is_finite() { *m } else { 10.0 })
        .collect();
    bound[20] *= 1.1;
    let fit = fit_weight(
        &omegas,
        &bound,
        ts,
        (1, 1),
        WeightFitMethod::Envelope,
        &Known(wc),
    )
    .unwrap();
    // Tustin preserves magnitudes point for point ([Oppenheim10] §7.2.2).
    for k in 0..omegas.len() {
        let m = if k == omegas.len() - 1 {
            10.0
        } else {
            exact[k]
        };
        assert!(
            (fit.magnitude[k] / fit.cover.scale_applied / m - 1.0).abs() < 1e-9,
            "k = {k}"
        );
        assert!(fit.magnitude[k] >= bound[k] * (1.0 - 1e-12));
    }
    assert!((fit.cover.scale_applied - 1.1).abs() < 1e-9);
    assert!((fit.cover.worst_under_bound - 1.0 / 1.1).abs() < 1e-9);
    assert_eq!(fit.cover.worst_under_omega, omegas[20]);
    assert!((fit.cover.worst_over_bound - 1.1).abs() < 1e-9);
    assert!(fit.w_m.domain.is_discrete());
    assert!(fit.w_m.poles().unwrap().iter().all(|p| p.norm() < 1.0));
}

#[test]
fn an_unstable_or_non_minimum_phase_fit_is_rejected() {
    let ts = 0.01;
    let omegas = frequency::nyquist_grid(ts, 10, 1e-2);
    let bound = vec![0.1; 10];
    // (s − 5)/(s + 500): a right-half-plane zero maps outside the unit disc.
    let nmp = TransferFunction::new(vec![1.0, -5.0], vec![1.0, 500.0], Domain::Continuous).unwrap();
    assert!(matches!(
        fit_weight(
            &omegas,
            &bound,
            ts,
            (1, 1),
            WeightFitMethod::LeastSquares,
            &Known(nmp)
        ),
        Err(IdentError::WeightDoesNotCover { .. })
    ));
    assert!(matches!(
        fit_weight(
            &omegas,
            &bound,
            ts,
            (2, 1),
            WeightFitMethod::LeastSquares,
            &Known(lead_lag())
        ),
        Err(IdentError::BadOption { .. })
    ));
}

#[test]
fn tustin_warp_is_the_identity_at_low_frequency_and_infinite_at_nyquist() {
    let ts = 0.01;
    assert!((tustin_warp(1e-3, ts) - 1e-3).abs() < 1e-12);
    // tan(π/4) = 1: ω = π/(2Ts) maps to 2/Ts.
    assert!((tustin_warp(std::f64::consts::PI / (2.0 * ts), ts) - 2.0 / ts).abs() < 1e-9);
    assert!(tustin_warp(std::f64::consts::PI / ts * (1.0 - 1e-9), ts) > 1e9);
}

/// |W_c(jω_c)| on the warped grid, and W_c(∞) at Nyquist: the magnitude
/// of the Tustin image of W_c on `omegas` (\[Oppenheim10\] §7.2.2).
fn warped_magnitude(wc: &TransferFunction, omegas: &[f64], ts: f64) -> Vec<f64> {
    let nyquist = std::f64::consts::PI / ts;
    omegas
        .iter()
        .map(|&w| {
            if w >= nyquist * (1.0 - 1e-9) {
                (wc.num[0] / wc.den[0]).abs()
            } else {
                wc.eval(num_complex::Complex64::new(0.0, tustin_warp(w, ts)))
                    .norm()
            }
        })
        .collect()
}

/// W_c(s) = 0.05 (s/2 + 1)(s/300 + 1)/((s/20 + 1)(s/2000 + 1)): rising
/// from 0.05 to 75 across the band, stable and minimum phase.
fn rational_bound() -> TransferFunction {
    // Descending powers of s, the products written out.
    let num = [0.5 / 300.0, 0.5 + 1.0 / 300.0, 1.0];
    let den = [0.05 / 2000.0, 0.05 + 1.0 / 2000.0, 1.0];
    TransferFunction::new(
        num.iter().map(|c| 0.05 * c).collect(),
        den.to_vec(),
        Domain::Continuous,
    )
    .unwrap()
}

#[test]
fn the_envelope_fit_recovers_a_rational_bound_with_unit_scale() {
    let ts = 0.01;
    let omegas = frequency::nyquist_grid(ts, 200, 1e-3);
    let truth = rational_bound();
    let bound = warped_magnitude(&truth, &omegas, ts);
    // The Nyquist sample stands in at ω_s (NYQUIST_STAND_IN_FACTOR doc)
    // with the target |W_c(∞)|, where the truth is |W_c(jω_s)| = |W_c(∞)|/ρ,
    // ρ ≈ 1 + 1.4e-3 here (the pole at 2000 rad/s, ω_s = 10·3720 rad/s).
    // Every other sample is exact, so the truth fits them all and the
    // log-magnitude least-squares fit of its order moves from it, to
    // first order, by H·δ: δ = ln ρ at the stand-in, 0 elsewhere, and H
    // the hat matrix, symmetric and idempotent for unit weights, so
    // |H_js| ≤ √(H_jj·H_ss) ≤ 1. So the raw ratio |W|/ℓ is ρ^{H_js} ∈ [1/ρ, ρ] at each
    // sample; at Nyquist it is ρ^{H_ss} ∈ [1, ρ], the fit above ω_s
    // falling as the truth's (the same roots); and the cover scale, the
    // reciprocal of the smallest, lies in [1/ρ, ρ]. Each bound carries
    // the kernel's accuracy on exact data as well (better than 1e-6 in
    // log magnitude, `lti::magnitude_fit` doc). The envelope's
    // reweighted fits have no such bound point by point (their hat
    // matrices are oblique), but it keeps the fit of least mean excess,
    // the plain one among them, so its mean excess is at most that.
    let kernel = 1e-6;
    let highest_warped = omegas
        .iter()
        .rev()
        .map(|&w| tustin_warp(w, ts))
        .find(|w| w.is_finite() && *w < 1e12)
        .unwrap();
    let stand_in = NYQUIST_STAND_IN_FACTOR * highest_warped;
    let rho = (truth.num[0] / truth.den[0]).abs()
        / truth
            .eval(num_complex::Complex64::new(0.0, stand_in))
            .norm();
    assert!(rho > 1.0 && rho < 1.0 + 2e-3, "ρ = {rho}");
    let fit = |method| fit_weight(&omegas, &bound, ts, (2, 2), method, &SharedMagnitudeFit);
    let plain = fit(WeightFitMethod::LeastSquares).unwrap();
    let scale = plain.cover.scale_applied;
    assert!(
        scale >= (1.0 - kernel) / rho && scale <= rho * (1.0 + kernel),
        "{:?}",
        plain.cover
    );
    let envelope = fit(WeightFitMethod::Envelope).unwrap();
    for w in [&plain, &envelope] {
        for (k, (m, l)) in w.magnitude.iter().zip(&bound).enumerate() {
            assert!(*m >= l * (1.0 - 1e-12), "k = {k}");
        }
    }
    for (k, (m, l)) in plain.magnitude.iter().zip(&bound).enumerate() {
        assert!(
            m / l <= rho * scale * (1.0 + 2.0 * kernel),
            "k = {k}: |W|/ℓ = {}",
            m / l
        );
    }
    assert!(envelope.cover.mean_over_bound_db <= plain.cover.mean_over_bound_db);
    assert!(plain.cover.mean_over_bound_db <= 20.0 * (rho * rho * (1.0 + 3.0 * kernel)).log10());
}

#[test]
fn the_envelope_covers_a_narrow_peak_far_more_tightly_than_scaled_least_squares() {
    let ts = 0.01;
    let omegas = frequency::nyquist_grid(ts, 300, 1e-3);
    let smooth = warped_magnitude(&rational_bound(), &omegas, ts);
    // A peak 14 dB high and 0.04 decades wide at 80 rad/s (the shape of
    // the first round's band-edge artifact) on the rational bound.
    let bound: Vec<f64> = omegas
        .iter()
        .zip(&smooth)
        .map(|(&w, &l)| {
            let x = (w / 80.0).log10() / 0.04;
            l * (1.0 + 4.0 * (-0.5 * x * x).exp())
        })
        .collect();
    let fit = |method| fit_weight(&omegas, &bound, ts, (4, 4), method, &SharedMagnitudeFit);
    let envelope = fit(WeightFitMethod::Envelope).unwrap();
    let least_squares = fit(WeightFitMethod::LeastSquares).unwrap();
    for w in [&envelope, &least_squares] {
        for (k, (m, l)) in w.magnitude.iter().zip(&bound).enumerate() {
            assert!(*m >= l * (1.0 - 1e-12), "k = {k}");
        }
        let response = w.w_m.freq_response(&omegas);
        for (g, m) in response.iter().zip(&w.magnitude) {
            assert!((g.norm() - m).abs() <= 1e-9 * m);
        }
    }
    // The plain fit averages the peak away and must be lifted by the
    // depth of its dip there; the envelope rises over the peak and needs
    // little lift. How far the plain fit gets depends on the kernel's
    // local minimum: from the same data it finds either real poles near
    // the peak (lift 3.4, mean excess 10.7 dB) or, with the Nyquist
    // stand-in moved to 10⁴× (another start), a resonant pair at 85
    // rad/s (1.30 and 2.3 dB). What the envelope is for: it lifts by a
    // small fraction of the plain fit's lift (in dB), and at least
    // halves the mean and median excess.
    let (e, l) = (envelope.cover, least_squares.cover);
    // The envelope's first step is the plain fit (its final cover
    // differs only by the rounding correction of the scale).
    let first = envelope.steps[0].cover;
    assert!((first.scale_applied / l.scale_applied - 1.0).abs() < 1e-9);
    assert!((first.mean_over_bound_db - l.mean_over_bound_db).abs() < 1e-9);
    assert!(
        l.scale_applied > 1.1,
        "the plain fit must dip below the peak: {l:?}"
    );
    let db = |r: f64| 20.0 * r.log10();
    assert!(
        db(e.scale_applied) < 0.25 * db(l.scale_applied),
        "{e:?} vs {l:?}"
    );
    assert!(
        e.mean_over_bound_db < 0.5 * l.mean_over_bound_db,
        "{e:?} vs {l:?}"
    );
    assert!(
        e.median_over_bound_db < 0.5 * l.median_over_bound_db,
        "{e:?} vs {l:?}"
    );
}

/// The checks every W_M must pass: discrete, stable and minimum phase,
/// its reported magnitudes its own, on or above the bound everywhere and
/// touching it.
fn assert_valid_cover(fit: &WeightFit, omegas: &[f64], bound: &[f64]) {
    assert!(fit.w_m.domain.is_discrete());
    assert!(fit.w_m.poles().unwrap().iter().all(|p| p.norm() < 1.0));
    assert!(fit.w_m.zeros().unwrap().iter().all(|z| z.norm() < 1.0));
    let response = fit.w_m.freq_response(omegas);
    let mut lowest = f64::INFINITY;
    for (k, ((g, m), l)) in response.iter().zip(&fit.magnitude).zip(bound).enumerate() {
        assert!((g.norm() - m).abs() <= 1e-9 * m, "k = {k}");
        assert!(*m >= l * (1.0 - 1e-12), "k = {k}: {m} below {l}");
        lowest = lowest.min(m / l);
    }
    // Touching to within the polynomial evaluation's rounding (the
    // scale correction of `fit_weight`).
    assert!(lowest - 1.0 < 1e-6, "lowest |W_M|/ℓ = {lowest}");
}

/// The default run's bound (tests/data/ident/default_bound.json, whose
/// `source` says how it was made) with the default 7/7 envelope. The
/// expectile search of that commit covered it with a mean excess of
/// 1.5746 dB (recorded in the file); the envelope must not be looser,
/// nor looser than the plain least-squares fit.
#[test]
fn the_default_bound_is_covered_no_looser_than_before() {
    let data: serde_json::Value =
        serde_json::from_str(include_str!("../../../tests/data/ident/default_bound.json")).unwrap();
    let floats = |key: &str| -> Vec<f64> {
        data[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let (omegas, bound) = (floats("omegas"), floats("bound"));
    let ts = data["ts"].as_f64().unwrap();
    let fit = fit_weight(
        &omegas,
        &bound,
        ts,
        (7, 7),
        WeightFitMethod::Envelope,
        &SharedMagnitudeFit,
    )
    .unwrap();
    assert_valid_cover(&fit, &omegas, &bound);
    assert_eq!(fit.w_m.den_degree(), 7);
    assert!(fit.cover.mean_over_bound_db <= 1.5746, "{:?}", fit.cover);
    assert!(fit.cover.mean_over_bound_db <= fit.steps[0].cover.mean_over_bound_db);
    // The spike at 76 rad/s is one grid point wide: the 1 % damping
    // floor bounds how tightly it can be followed.
    assert!(fit.cover.worst_over_bound < 11.0, "{:?}", fit.cover);
}

/// Bounds of other shapes on the default grid (Ts = 0.01 s, 400 points
/// from π/(1000 Ts)): a rippled lead-lag, the same with a narrow
/// resonant peak at 60 rad/s, one rising to a plateau at high frequency,
/// and the union of the default bound with a broad bump. Each W_M is a
/// valid cover no looser than the plain fit's, and on the narrow peak
/// it puts a lightly damped pole pair (the peak is 0.5 % wide).
#[test]
fn bounds_of_other_shapes_are_covered_tightly() {
    let ts = 0.01;
    let omegas = frequency::nyquist_grid(ts, 400, 1e-3);
    let default: serde_json::Value =
        serde_json::from_str(include_str!("../../../tests/data/ident/default_bound.json")).unwrap();
    let default_bound: Vec<f64> = default["bound"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let s = |w: f64| num_complex::Complex64::new(0.0, w);
    let ripple = |w: f64| {
        let x = w.log10();
        1.0 + 0.25 * (7.0 * x).sin() + 0.1 * (23.0 * x + 1.0).sin()
    };
    let lead_lag = |w: f64| 0.1 * ((s(w) / 5.0 + 1.0) / (s(w) / 50.0 + 1.0)).norm();
    let shapes: Vec<(&str, Vec<f64>)> = vec![
        (
            "lead-lag",
            omegas.iter().map(|&w| lead_lag(w) * ripple(w)).collect(),
        ),
        (
            "narrow peak",
            omegas
                .iter()
                .map(|&w| {
                    let x = w / 60.0;
                    let peak = 0.09 / num_complex::Complex64::new(1.0 - x * x, 0.01 * x).norm();
                    lead_lag(w) * (1.0 + peak) * ripple(w)
                })
                .collect(),
        ),
        (
            "plateau",
            omegas
                .iter()
                .map(|&w| {
                    0.05 * (1.0 + (w / 10.0).powi(4)).sqrt() / (1.0 + (w / 100.0).powi(4)).sqrt()
                        * ripple(w)
                })
                .collect(),
        ),
        (
            "union",
            omegas
                .iter()
                .zip(&default_bound)
                .map(|(&w, &l)| {
                    let x = (w / 40.0).log10() / 0.15;
                    let broad = 0.08
                        * ((s(w) / 3.0 + 1.0) / (s(w) / 30.0 + 1.0)).norm()
                        * (1.0 + 1.5 * (-0.5 * x * x).exp());
                    l.max(broad)
                })
                .collect(),
        ),
    ];
    for (name, bound) in &shapes {
        let fit = fit_weight(
            &omegas,
            bound,
            ts,
            (7, 7),
            WeightFitMethod::Envelope,
            &SharedMagnitudeFit,
        )
        .unwrap();
        assert_valid_cover(&fit, &omegas, bound);
        let plain = fit.steps[0].cover;
        assert!(
            fit.cover.mean_over_bound_db <= 0.6 * plain.mean_over_bound_db,
            "{name}: {:?} vs the plain fit's {plain:?}",
            fit.cover
        );
        if *name == "narrow peak" {
            // The pole pair near z = e^{±j 60 Ts}.
            let target = num_complex::Complex64::from_polar(1.0, 60.0 * ts);
            let resonant = fit.w_m.poles().unwrap().iter().any(|p| {
                let s = (p.ln()) / ts;
                (s.norm() / 60.0 - 1.0).abs() < 0.03 && -s.re / s.norm() < 0.05
            });
            assert!(resonant, "{name}: {:?} (near {target})", fit.w_m.poles());
        }
    }
}
