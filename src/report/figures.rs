//! The figures of the report, one per figure of the paper that a run
//! reproduces. Each function takes the artifacts it shows and returns a
//! [`Figure`]; none does IO.

use crate::antiwindup::EvaluationReport;
use crate::dataset::{Dataset, Units};
use crate::ident::weight::UncertainModel;
use crate::ident::{IdentifiedModel, ValidationReport};
use crate::lti::StateSpace;
use crate::synth::DkIteration;

use super::plot::{Figure, Panel, Scale, Series};

/// Magnitude in decibels.
pub(crate) fn db(magnitude: f64) -> f64 {
    20.0 * magnitude.log10()
}

/// How the figures name u and y: the embedded valve's spool position (mm)
/// and PWM duty (1), or measured data's y and u in the config's units
/// (`u_unit`, `y_unit`; no unit where it gives none).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Signals {
    pub valve: bool,
    pub units: Units,
}

impl Signals {
    /// The embedded valve's signals.
    pub fn valve() -> Signals {
        Signals {
            valve: true,
            units: Units {
                u: "1".to_string(),
                y: "mm".to_string(),
            },
        }
    }

    /// Measured signals in `units`.
    pub fn measured(units: Units) -> Signals {
        Signals {
            valve: false,
            units,
        }
    }

    /// The axis label of y.
    pub fn y_axis(&self) -> String {
        if self.valve {
            format!("spool position ({})", self.units.y)
        } else {
            Units::label("y", &self.units.y)
        }
    }

    /// The axis label of u.
    pub fn u_axis(&self) -> String {
        if self.valve {
            "PWM duty u (1)".to_string()
        } else {
            Units::label("u", &self.units.u)
        }
    }

    /// The unit of G's gain: "mm per unit duty" on the valve.
    pub fn plant_gain(&self) -> Option<String> {
        let from = if self.valve { "duty" } else { "u" };
        Units::per(&self.units.y, &self.units.u, from)
    }

    /// The unit of the controller's gain: "duty per mm" on the valve.
    pub fn controller_gain(&self) -> Option<String> {
        if self.valve {
            return Some("duty per mm".to_string());
        }
        Units::per(&self.units.u, &self.units.y, "y")
    }
}

/// `magnitude (dB, unit)`, or `magnitude (dB)` without a unit.
fn magnitude_db(quantity: &str, unit: Option<String>) -> String {
    match unit {
        Some(unit) => format!("{quantity} (dB, {unit})"),
        None => format!("{quantity} (dB)"),
    }
}

/// Identification data set (paper Fig. 3): spool position above, PWM duty
/// below (y and u for measured data).
pub fn identification_data(data: &Dataset, signals: &Signals) -> Figure {
    let t: Vec<f64> = (0..data.len()).map(|k| data.time(k)).collect();
    Figure::new(
        "Identification data set",
        vec![
            Panel::new("time (s)", &signals.y_axis(), Scale::Linear, Scale::Linear)
                .with(Series::line("y", &t, &data.y, 0)),
            Panel::new("time (s)", &signals.u_axis(), Scale::Linear, Scale::Linear)
                .with(Series::line("u", &t, &data.u, 1)),
        ],
    )
}

/// The Box–Jenkins model's simulated output against the validation data
/// (paper Fig. 4). The simulation runs on the offset-free input and the
/// operating point is added back.
pub fn model_vs_validation(
    validation: &Dataset,
    model: &IdentifiedModel,
    signals: &Signals,
) -> Figure {
    let t: Vec<f64> = (0..validation.len()).map(|k| validation.time(k)).collect();
    let u: Vec<f64> = validation
        .u
        .iter()
        .map(|u| u - model.operating_point.u)
        .collect();
    let simulated: Vec<f64> = model
        .bj
        .simulate(&u)
        .iter()
        .map(|y| y + model.operating_point.y)
        .collect();
    Figure::new(
        &format!(
            "Box–Jenkins model against the validation data (fit {:.2} %)",
            model.validation.fit_validation_nrmse
        ),
        vec![
            Panel::new("time (s)", &signals.y_axis(), Scale::Linear, Scale::Linear)
                .with(Series::line("measured", &t, &validation.y, 0))
                .with(Series::dashed("model (simulation)", &t, &simulated, 1)),
        ],
    )
}

/// Residual tests on the validation data with their 99 % bands (paper
/// Fig. 5): autocorrelation of ε left, cross-correlation of ε and u right
/// (here stacked).
pub fn residual_tests(report: &ValidationReport) -> Figure {
    let tests = &report.residuals;
    let lags_auto: Vec<f64> = (0..tests.autocorrelation.len()).map(|k| k as f64).collect();
    let m = tests.lags as f64;
    let lags_cross: Vec<f64> = (0..tests.cross_correlation.len())
        .map(|i| i as f64 - m)
        .collect();
    let band = |lags: &[f64], sign: f64| -> Series {
        let first = lags.first().copied().unwrap_or(0.0);
        let last = lags.last().copied().unwrap_or(0.0);
        Series::dashed(
            if sign > 0.0 { "99 % band" } else { "" },
            &[first, last],
            &[sign * tests.bound, sign * tests.bound],
            1,
        )
    };
    let confidence = 100.0 * tests.confidence;
    Figure::new(
        &format!("Residual tests on the validation data ({confidence:.0} % confidence)"),
        vec![
            Panel::new(
                "lag τ (samples)",
                "autocorrelation of ε (1)",
                Scale::Linear,
                Scale::Linear,
            )
            .with(Series::stems(
                "ρ_ε(τ)",
                &lags_auto,
                &tests.autocorrelation,
                0,
            ))
            .with(band(&lags_auto, 1.0))
            .with(band(&lags_auto, -1.0)),
            Panel::new(
                "lag τ (samples)",
                "cross-correlation of ε and u (1)",
                Scale::Linear,
                Scale::Linear,
            )
            .with(Series::stems(
                "ρ_εu(τ)",
                &lags_cross,
                &tests.cross_correlation,
                0,
            ))
            .with(band(&lags_cross, 1.0))
            .with(band(&lags_cross, -1.0)),
        ],
    )
}

/// Bode diagram of G with its confidence band (paper Fig. 6).
pub fn plant_bode(model: &UncertainModel, signals: &Signals) -> Figure {
    let k = model.sigma_multiple;
    let w = &model.omegas;
    let upper: Vec<f64> = model
        .g_magnitude
        .iter()
        .zip(&model.sigma_g_magnitude)
        .map(|(g, s)| db(g + k * s))
        .collect();
    let lower: Vec<f64> = model
        .g_magnitude
        .iter()
        .zip(&model.sigma_g_magnitude)
        .map(|(g, s)| db((g - k * s).max(g * 1e-3)))
        .collect();
    let magnitude: Vec<f64> = model.g_magnitude.iter().map(|g| db(*g)).collect();
    let phase: Vec<f64> = unwrap_degrees(&model.g_phase);
    let (lowest, highest) = lower
        .iter()
        .chain(&upper)
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(*v), hi.max(*v))
        });
    let mut magnitude_panel = Panel::new(
        "frequency (rad/s)",
        &magnitude_db("magnitude", signals.plant_gain()),
        Scale::Log,
        Scale::Linear,
    )
    .with(Series::line("|G|", w, &magnitude, 0))
    .with(Series::dashed(&format!("|G| + {k}σ"), w, &upper, 1))
    .with(Series::dashed(&format!("|G| − {k}σ"), w, &lower, 2));
    if let Some(band) = model.excited_band {
        for (edge, label) in [(band.low, "excited band"), (band.high, "")] {
            magnitude_panel =
                magnitude_panel.with(Series::dashed(label, &[edge, edge], &[lowest, highest], 3));
        }
    }
    if let Some(report) = &model.artefacts {
        for a in report.artefacts.iter() {
            let label = if a.removed {
                "artefact (removed)"
            } else {
                "artefact (kept)"
            };
            magnitude_panel = magnitude_panel.with(Series::dashed(
                label,
                &[a.natural_frequency, a.natural_frequency],
                &[lowest, highest],
                4,
            ));
        }
    }
    Figure::new(
        &format!("Bode diagram of the identified G with ±{k}σ bands"),
        vec![
            magnitude_panel,
            Panel::new(
                "frequency (rad/s)",
                "phase (deg)",
                Scale::Log,
                Scale::Linear,
            )
            .with(Series::line("arg G", w, &phase, 0)),
        ],
    )
}

/// The multiplicative bound and its rational cover W_M (paper Fig. 7), with
/// what the bound is made of: the paper's kσ band and, in the band each
/// further record excites, its relative deviation |G_a/G − 1| from G.
pub fn weight_fit(model: &UncertainModel) -> Figure {
    let w = &model.omegas;
    let bound: Vec<f64> = model.bound.iter().map(|b| db(*b)).collect();
    let fit: Vec<f64> = model.w_m_magnitude.iter().map(|b| db(*b)).collect();
    let noise_bound = if model.noise_bound.is_empty() {
        &model.bound
    } else {
        &model.noise_bound
    };
    let noise: Vec<f64> = noise_bound.iter().map(|b| db(*b)).collect();
    let mut panel = Panel::new(
        "frequency (rad/s)",
        "magnitude (dB)",
        Scale::Log,
        Scale::Linear,
    )
    .with(Series::line("|W_M|", w, &fit, 0))
    .with(Series::dashed("bound ℓ (covered by W_M)", w, &bound, 1))
    .with(Series::dashed(
        &format!("{}σ_|G| / |G| (the paper's bound)", model.sigma_multiple),
        w,
        &noise,
        2,
    ));
    for (i, deviation) in model.deviations.iter().enumerate() {
        let (x, y): (Vec<f64>, Vec<f64>) = w
            .iter()
            .zip(&deviation.deviation)
            .zip(&deviation.in_band)
            .filter(|(_, inside)| **inside)
            .map(|((omega, d), _)| (*omega, db(*d)))
            .unzip();
        panel = panel.with(Series::line(
            &format!("|G_a/G − 1|, {}", deviation.label),
            &x,
            &y,
            3 + i,
        ));
    }
    Figure::new("Multiplicative uncertainty: what W_M covers", vec![panel])
}

/// Phase in degrees, unwrapped so that the curve has no ±360° jumps.
pub(crate) fn unwrap_degrees(radians: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(radians.len());
    let mut offset = 0.0;
    let mut previous: Option<f64> = None;
    for &p in radians {
        if let Some(q) = previous {
            let jump = p + offset - q;
            offset -= (jump / (2.0 * std::f64::consts::PI)).round() * 2.0 * std::f64::consts::PI;
        }
        let value = p + offset;
        out.push(value);
        previous = Some(value);
    }
    out.iter().map(|r| r.to_degrees()).collect()
}

/// Gain of a SISO system over `omegas` in dB (NaN where it cannot be
/// evaluated, which the plot drops).
fn gain_db(system: &StateSpace, omegas: &[f64]) -> Vec<f64> {
    match system.freq_response(omegas) {
        Ok(responses) => responses.iter().map(|m| db(m[(0, 0)].norm())).collect(),
        Err(_) => vec![f64::NAN; omegas.len()],
    }
}

/// The μ-controller's gain, full and reduced (paper Fig. 9).
pub fn controller_gain(
    full: &StateSpace,
    reduced: &StateSpace,
    omegas: &[f64],
    signals: &Signals,
) -> Figure {
    Figure::new(
        "Controller gain",
        vec![
            Panel::new(
                "frequency (rad/s)",
                &magnitude_db("|K|", signals.controller_gain()),
                Scale::Log,
                Scale::Linear,
            )
            .with(Series::line(
                &format!("full order {}", full.order()),
                omegas,
                &gain_db(full, omegas),
                0,
            ))
            .with(Series::dashed(
                &format!("reduced order {}", reduced.order()),
                omegas,
                &gain_db(reduced, omegas),
                1,
            )),
        ],
    )
}

/// Output sensitivity S and input sensitivity KS of the loop with the
/// reduced controller against the inverse weights, for the nominal plant
/// and for plants G(1 + W_M δ) with sampled |δ| = 1 (paper Figs. 10, 11).
pub fn sensitivities(
    g: &StateSpace,
    w_m: &StateSpace,
    k: &StateSpace,
    (w_e, w_u): (&StateSpace, &StateSpace),
    omegas: &[f64],
    perturbations: usize,
    signals: &Signals,
) -> Figure {
    use num_complex::Complex64;
    let response = |s: &StateSpace| -> Vec<Complex64> {
        s.freq_response(omegas)
            .map(|r| r.iter().map(|m| m[(0, 0)]).collect())
            .unwrap_or_else(|_| vec![Complex64::new(f64::NAN, 0.0); omegas.len()])
    };
    let (gr, wr, kr) = (response(g), response(w_m), response(k));
    let inverse =
        |s: &StateSpace| -> Vec<f64> { response(s).iter().map(|v| -db(v.norm())).collect() };
    let mut s_panel = Panel::new("frequency (rad/s)", "|S| (dB)", Scale::Log, Scale::Linear)
        .with(Series::dashed("1/|W_e|", omegas, &inverse(w_e), 6));
    let mut ks_panel = Panel::new(
        "frequency (rad/s)",
        &magnitude_db("|KS|", signals.controller_gain()),
        Scale::Log,
        Scale::Linear,
    )
    .with(Series::dashed("1/|W_u|", omegas, &inverse(w_u), 6));
    for j in 0..=perturbations {
        // δ on the unit circle, deterministic: j = 0 is the nominal plant.
        let delta = if j == 0 {
            Complex64::new(0.0, 0.0)
        } else {
            Complex64::from_polar(
                1.0,
                2.0 * std::f64::consts::PI * (j as f64 - 0.5) / perturbations as f64,
            )
        };
        let (mut s_db, mut ks_db) = (Vec::new(), Vec::new());
        for i in 0..omegas.len() {
            let gp = gr[i] * (Complex64::new(1.0, 0.0) + wr[i] * delta);
            let s = Complex64::new(1.0, 0.0) / (Complex64::new(1.0, 0.0) + gp * kr[i]);
            s_db.push(db(s.norm()));
            ks_db.push(db((kr[i] * s).norm()));
        }
        let (label, color) = if j == 0 {
            ("nominal", 0)
        } else if j == 1 {
            ("perturbed, |δ| = 1", 1)
        } else {
            ("", 1)
        };
        s_panel = s_panel.with(Series::line(label, omegas, &s_db, color));
        ks_panel = ks_panel.with(Series::line(label, omegas, &ks_db, color));
    }
    Figure::new(
        "Sensitivities against the inverse weights",
        vec![s_panel, ks_panel],
    )
}

/// μ upper bound over frequency for every D-K iteration.
pub fn mu_per_iteration(iterations: &[DkIteration]) -> Figure {
    let mut panel = Panel::new(
        "frequency (rad/s)",
        "μ upper bound (1)",
        Scale::Log,
        Scale::Linear,
    );
    // A failed iteration has no μ curve.
    let completed: Vec<_> = iterations
        .iter()
        .filter_map(|it| it.completed().map(|mu| (it.index, mu)))
        .collect();
    for (k, (index, it)) in completed.iter().enumerate() {
        panel = panel.with(Series::line(
            &format!("iteration {index} (peak {:.3})", it.peak_mu),
            &it.mu.omegas,
            &it.mu.upper,
            k,
        ));
    }
    if let Some((_, first)) = completed.first() {
        let omegas = [
            first.mu.omegas[0],
            *first.mu.omegas.last().unwrap_or(&first.mu.omegas[0]),
        ];
        panel = panel.with(Series::dashed("μ = 1", &omegas, &[1.0, 1.0], 6));
    }
    Figure::new("Structured singular value per D-K iteration", vec![panel])
}

/// Hankel singular values of the μ-controller's stable part.
pub fn hankel_singular_values(values: &[f64], kept: usize) -> Figure {
    let index: Vec<f64> = (1..=values.len()).map(|i| i as f64).collect();
    Figure::new(
        &format!("Hankel singular values of the controller (order {kept} kept)"),
        vec![
            Panel::new("index (1)", "σ_i (1)", Scale::Linear, Scale::Log)
                .with(Series::line("σ_i", &index, values, 0)),
        ],
    )
}

/// Nonlinear step responses and control actions, plain and anti-windup
/// (paper Figs. 12, 14, 15).
/// The axis labels of the closed-loop figures: the valve's quantities, or
/// the model's output and input as deviations from the operating point.
fn loop_axes(evaluation: &EvaluationReport) -> (&'static str, &'static str, &'static str) {
    if evaluation.plant.is_embedded_valve() {
        ("spool position", "applied duty", " mm")
    } else {
        ("y − y0", "applied u − u0", "")
    }
}

/// The units of the closed-loop figures: the valve's mm and duty, or the
/// data's (none where the config gives none).
fn loop_units(evaluation: &EvaluationReport, signals: &Signals) -> Units {
    if evaluation.plant.is_embedded_valve() {
        Signals::valve().units
    } else {
        signals.units.clone()
    }
}

pub fn step_responses(evaluation: &EvaluationReport, signals: &Signals) -> Figure {
    let (y_name, u_name, step_unit) = loop_axes(evaluation);
    let units = loop_units(evaluation, signals);
    let step_unit = if evaluation.plant.is_embedded_valve() {
        step_unit.to_string()
    } else {
        Units::suffix(&units.y)
    };
    let panel = |quantity: String| Panel::new("time (s)", &quantity, Scale::Linear, Scale::Linear);
    let mut plain_y = panel(Units::label(&format!("{y_name}, plain"), &units.y));
    let mut aw_y = panel(Units::label(&format!("{y_name}, anti-windup"), &units.y));
    let mut plain_u = panel(Units::label(&format!("{u_name}, plain"), &units.u));
    let mut aw_u = panel(Units::label(&format!("{u_name}, anti-windup"), &units.u));
    for (k, step) in evaluation.steps.iter().enumerate() {
        let label = format!("{}{step_unit}", step.amplitude_mm);
        let (p, a) = (&step.plain.trace, &step.anti_windup.trace);
        plain_y = plain_y.with(Series::line(&label, &p.t, &p.y, k));
        aw_y = aw_y.with(Series::line(&label, &a.t, &a.y, k));
        plain_u = plain_u.with(Series::line(&label, &p.t, &p.u_sat, k));
        aw_u = aw_u.with(Series::line(&label, &a.t, &a.u_sat, k));
    }
    let mut figure = Figure::new(
        &format!("Step responses on {}", evaluation.plant.label()),
        vec![plain_y, aw_y, plain_u, aw_u],
    );
    figure.panel_height = 300;
    figure
}

/// The band-limited random reference, plain and anti-windup (paper Fig. 13).
pub fn random_reference(evaluation: &EvaluationReport, signals: &Signals) -> Figure {
    let (p, a) = (
        &evaluation.random_plain.trace,
        &evaluation.random_anti_windup.trace,
    );
    let (y_name, u_name, _) = loop_axes(evaluation);
    let units = loop_units(evaluation, signals);
    Figure::new(
        &format!(
            "Band-limited random reference on {}",
            evaluation.plant.label()
        ),
        vec![
            Panel::new(
                "time (s)",
                &Units::label(y_name, &units.y),
                Scale::Linear,
                Scale::Linear,
            )
            .with(Series::dashed("reference", &p.t, &p.r, 6))
            .with(Series::line("plain", &p.t, &p.y, 0))
            .with(Series::line("anti-windup", &a.t, &a.y, 1)),
            Panel::new(
                "time (s)",
                &Units::label(u_name, &units.u),
                Scale::Linear,
                Scale::Linear,
            )
            .with(Series::line("plain", &p.t, &p.u_sat, 0))
            .with(Series::line("anti-windup", &a.t, &a.u_sat, 1)),
        ],
    )
}

/// |S|, |T|, |W_M T| and the worst-case |S| of the shipped loop against
/// the design check's |S| limit and the robust-stability limit 1, and the
/// Nyquist curve of L = G K.
pub fn design_check_loop(
    report: &crate::design_check::DesignCheckReport,
    options: &crate::design_check::DesignCheckOptions,
) -> Figure {
    let c = &report.curves;
    let w = &c.frequency;
    let dbs = |v: &[f64]| -> Vec<f64> { v.iter().map(|x| db(*x)).collect() };
    let (worst_w, worst): (Vec<f64>, Vec<f64>) = w
        .iter()
        .zip(&c.worst_case_sensitivity)
        .filter_map(|(omega, v)| v.map(|v| (*omega, db(v))))
        .unzip();
    let flat = |value: f64| vec![db(value); w.len()];
    let magnitudes = Panel::new(
        "frequency (rad/s)",
        "magnitude (dB)",
        Scale::Log,
        Scale::Linear,
    )
    .with(Series::line("|S|", w, &dbs(&c.sensitivity), 0))
    .with(Series::line(
        "|T|",
        w,
        &dbs(&c.complementary_sensitivity),
        1,
    ))
    .with(Series::line(
        "|W_M T|",
        w,
        &dbs(&c.weighted_complementary_sensitivity),
        2,
    ))
    .with(Series::dashed(
        "worst-case |S| over the W_M set",
        &worst_w,
        &worst,
        3,
    ))
    .with(Series::dashed(
        "limit on peak |S| (design_check.max_peak_sensitivity)",
        w,
        &flat(options.max_peak_sensitivity),
        4,
    ))
    .with(Series::dashed(
        "limit on |W_M T| (design_check.max_robust_stability_peak)",
        w,
        &flat(options.max_robust_stability_peak),
        5,
    ));
    let nyquist = Panel::new("Re L", "Im L", Scale::Linear, Scale::Linear)
        .with(Series::line("L = G K", &c.loop_re, &c.loop_im, 0))
        .with(Series::dashed(
            "critical point −1",
            &[-1.0, -1.0],
            &[-0.05, 0.05],
            4,
        ));
    Figure::new("Design check: the shipped loop", vec![magnitudes, nyquist])
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn unwrapping_removes_full_turns() {
        let wrapped = [0.0, -0.9 * PI, 0.9 * PI, 0.1 * PI];
        let got = unwrap_degrees(&wrapped);
        // −162° → +162° is a jump of +324°, i.e. −36° the short way.
        let expected = [0.0, -162.0, -198.0, -342.0];
        for (g, e) in got.iter().zip(expected) {
            assert!((g - e).abs() < 1e-9, "{got:?}");
        }
    }

    #[test]
    fn decibels() {
        assert!((db(10.0) - 20.0).abs() < 1e-12);
        assert!((db(0.1) + 20.0).abs() < 1e-12);
    }

    #[test]
    fn identification_figure_has_labelled_axes() {
        let data = Dataset::new(0.01, vec![0.0, 0.5, -0.5], vec![0.0, 1.0, 2.0]).unwrap();
        let svg =
            super::super::plot::render_svg(&identification_data(&data, &Signals::valve())).unwrap();
        assert!(svg.contains("spool position (mm)"));
        assert!(svg.contains("PWM duty u (1)"));
        let dryer = Signals::measured(Units {
            u: "V".to_string(),
            y: "degC".to_string(),
        });
        let svg = super::super::plot::render_svg(&identification_data(&data, &dryer)).unwrap();
        assert!(svg.contains("y (degC)") && svg.contains("u (V)"), "{svg}");
        assert_eq!(dryer.plant_gain().as_deref(), Some("degC per V"));
        assert_eq!(dryer.controller_gain().as_deref(), Some("V per degC"));
        assert_eq!(
            Signals::valve().plant_gain().as_deref(),
            Some("mm per unit duty")
        );
    }
}
