//! What `index.html` says: the sections, tables, figures and notes of a
//! run's page, assembled from its [`RunReport`] (the HTML itself is
//! rendered by [`super::html`]).

use super::*;

/// On the identified model: where the tests' amplitudes and durations came
/// from, and the steps on the sampled members of the uncertainty set.
fn model_test_paragraphs(evaluation: &EvaluationSummary) -> Vec<String> {
    let Some(plan) = &evaluation.model_plan else {
        return Vec::new();
    };
    let mut out = vec![format!(
        "The closed-loop tests and the software-in-the-loop run use {}, not the embedded valve; steps are deviations from the operating point. {}.",
        evaluation.plant, plan.basis
    )];
    for run in &evaluation.perturbed {
        let steps: Vec<String> = run
            .steps
            .iter()
            .map(|s| {
                format!(
                    "{:.4}: {:.1} % → {:.1} %",
                    s.amplitude, s.plain.overshoot_percent, s.anti_windup.overshoot_percent
                )
            })
            .collect();
        out.push(format!(
            "On {} the overshoot (plain → anti-windup) is {}.",
            run.label,
            steps.join(", ")
        ));
    }
    out
}

fn opt(value: Option<f64>, digits: usize) -> String {
    value.map_or_else(|| "—".to_string(), |v| f(v, digits))
}

/// The page: the key tables next to the figures.
fn linear_step_cells(name: &str, step: &LinearStep) -> Vec<String> {
    vec![
        name.to_string(),
        f(step.overshoot_percent, 1),
        opt(step.rise_time, 4),
        opt(step.settling_time, 3),
        f(step.peak_time, 4),
        f(step.peak_abs_control, 3),
    ]
}

pub(super) fn index_page(report: &RunReport, figures: &[(String, String)]) -> IndexPage {
    let id = &report.identification;
    let syn = &report.synthesis;
    let figure_refs = |names: &[&str]| -> Vec<FigureRef> {
        figures
            .iter()
            .filter(|(file, _)| names.iter().any(|n| file.ends_with(n)))
            .map(|(file, caption)| FigureRef {
                file: file.clone(),
                caption: caption.clone(),
            })
            .collect()
    };
    let mut parameters = Table::new("Box–Jenkins parameters", &["parameter", "value", "σ"]);
    for p in &id.parameters {
        parameters = parameters.row(vec![
            p.name.clone(),
            format!("{:.6e}", p.value),
            format!("{:.3e}", p.std),
        ]);
    }
    let fits = Table::new(
        "Fit (NRMSE, %) and the paper's eq. (6) variance ratio",
        &["data", "simulation", "one-step prediction", "eq. (6)"],
    )
    .row(vec![
        "estimation".into(),
        f(id.validation.fit_estimation_nrmse, 2),
        f(id.validation.prediction_fit_estimation_nrmse, 2),
        f(id.validation.fit_estimation_eq6_variance_ratio, 2),
    ])
    .row(vec![
        "validation".into(),
        f(id.validation.fit_validation_nrmse, 2),
        f(id.validation.prediction_fit_validation_nrmse, 2),
        f(id.validation.fit_validation_eq6_variance_ratio, 2),
    ]);
    let mut dk = Table::new(
        "D-K iteration (paper Table 1)",
        &[
            "iteration",
            "controller order",
            "D-scale order",
            "achieved γ",
            "peak μ",
            "μ lower",
            "peak at (rad/s)",
            "peak |S|",
            "peak |T|",
            "status",
        ],
    );
    let count = |v: Option<usize>| v.map_or_else(|| "—".to_string(), |v| v.to_string());
    for r in &syn.dk_table {
        let status = match (&r.stage, &r.cause) {
            (Some(stage), Some(cause)) => format!("failed at the {stage}: {cause}"),
            _ if r.iteration == syn.best_iteration => "shipped".to_string(),
            _ if r.on_floor == Some(true) => "on the DC floor".to_string(),
            _ => "completed".to_string(),
        };
        dk = dk.row(vec![
            r.iteration.to_string(),
            count(r.controller_order),
            count(r.dscale_order),
            opt(r.gamma, 3),
            opt(r.peak_mu, 3),
            opt(r.peak_mu_lower, 3),
            opt(r.peak_frequency, 2),
            opt(r.peak_sensitivity, 3),
            opt(r.peak_complementary_sensitivity, 3),
            status,
        ]);
    }
    let mut reduction = Table::new(
        "Balanced reduction: order against peak μ",
        &["order", "peak μ", "nominally stable", "note"],
    );
    for step in &syn.reduction_table {
        reduction = reduction.row(vec![
            step.order.to_string(),
            opt(step.peak_mu, 4),
            step.nominally_stable.to_string(),
            step.note.clone().unwrap_or_default(),
        ]);
    }
    let table2 = |caption: &str, rows: &[CandidateM]| {
        let mut t = Table::new(
            caption,
            &[
                "choice for M",
                "max Re λ(Ā_K)",
                "(BᵀB)BᵀM (paper)",
                "(BᵀB)⁻¹BᵀM",
                "stable",
            ],
        );
        for c in rows {
            t = t.row(vec![
                c.name.clone(),
                format!("{:.4}", c.max_real_eigenvalue),
                format!("{:.4e}", c.criterion_paper),
                format!("{:.4e}", c.criterion_normalized),
                c.stable.to_string(),
            ]);
        }
        t
    };
    let on_valve = report.evaluation.model_plan.is_none();
    // The data's units (the config's u_unit, y_unit); the valve's are mm
    // and duty.
    let measured = matches!(report.data.source, DataSource::Measured { .. });
    let y_unit = report.data.y_unit.as_str();
    let signals = if measured {
        figures::Signals::measured(crate::dataset::Units {
            u: report.data.u_unit.clone(),
            y: y_unit.to_string(),
        })
    } else {
        figures::Signals::valve()
    };
    let model_step = crate::dataset::Units::label("step (y − y0)", y_unit);
    let mut steps = Table::new(
        &format!(
            "Step tests on {} (overshoot %, rise and settling s, steady-state error and ripple{})",
            report.evaluation.plant,
            if on_valve {
                " mm".to_string()
            } else if y_unit.is_empty() {
                " in y's units".to_string()
            } else {
                format!(" in {y_unit}")
            }
        ),
        &[
            if on_valve { "step (mm)" } else { &model_step },
            "controller",
            "overshoot",
            "rise",
            "settling",
            "e_ss",
            "ripple",
            "saturated %",
            "saturated s",
            "peak |u|",
        ],
    );
    for s in &report.evaluation.steps {
        for (name, fig, sat) in [
            ("plain", &s.plain, &s.plain_saturation),
            ("anti-windup", &s.anti_windup, &s.anti_windup_saturation),
        ] {
            steps = steps.row(vec![
                f(s.amplitude_mm, if on_valve { 1 } else { 4 }),
                name.to_string(),
                f(fig.overshoot_percent, 1),
                opt(fig.rise_time, 3),
                opt(fig.settling_time, 3),
                f(fig.steady_state_error, 4),
                f(fig.ripple_amplitude, 4),
                f(100.0 * sat.fraction, 1),
                f(sat.time, 3),
                f(sat.peak_abs_u, 3),
            ]);
        }
    }
    let design = &report.evaluation.design_loop;
    let mut design_loop = Table::new(
        &format!(
            "Linear design loop K·G on the design model, unit step, no limits ({} s); the discrete loop's u reaches its limit for steps above {}{}",
            design.duration,
            f(design.saturation_onset_step, 2),
            if measured {
                crate::dataset::Units::suffix(y_unit)
            } else {
                " mm".to_string()
            }
        ),
        &[
            "controller",
            "overshoot %",
            "rise s",
            "settling s",
            "peak at s",
            &if measured {
                if y_unit.is_empty() {
                    "peak |u| per unit step".to_string()
                } else {
                    format!("peak |u| per {y_unit}")
                }
            } else {
                "peak |u| per mm".to_string()
            },
        ],
    );
    for (name, step) in [
        ("full order, continuous", &design.full_order),
        ("reduced, continuous", &design.reduced),
        ("discrete (PLC), on Tustin G", &design.discrete),
    ] {
        design_loop = design_loop.row(linear_step_cells(name, step));
    }
    let mut code = Table::new(
        "Realizations of the discrete controller",
        &[
            "realization",
            "MAC per sample",
            "max |u_f32 − u_f64|",
            "relative",
        ],
    );
    for r in &report.code.realizations {
        code = code.row(vec![
            format!("{:?}", r.realization),
            r.multiply_accumulates.to_string(),
            format!("{:.3e}", r.max_f32_deviation),
            format!("{:.3e}", r.max_f32_relative_deviation),
        ]);
    }
    let v = &report.code.verification;
    let verification = format!(
        "{}: {} calls of the interpreted block against the Rust reference ({} with saturation, {} resets, {} disabled): {}; deviation of the code from the ideal f64 controller {:.3e} ({:.3e} of the range of u). Software in the loop on {} ({}{} step, {} samples): {}.",
        report.code.st_file,
        v.samples,
        v.saturated_calls,
        v.reset_calls,
        v.disabled_calls,
        if v.bit_identical {
            "bit-identical".to_string()
        } else {
            format!("max relative deviation {:.3e}", v.max_relative_deviation)
        },
        v.ideal_max_abs_deviation,
        v.ideal_deviation_relative_to_range,
        report.code.software_in_the_loop.plant,
        report.code.software_in_the_loop.step_mm,
        if on_valve {
            " mm".to_string()
        } else {
            crate::dataset::Units::suffix(y_unit)
        },
        report.code.software_in_the_loop.samples,
        if report.code.software_in_the_loop.bit_identical {
            "interpreter and reference bit-identical"
        } else {
            "interpreter and reference differ"
        },
    );
    let dc = &report.design_check;
    let mut design_checks = Table::new(
        "Design check of the shipped discrete controller on G and the W_M set ([design_check] limits)",
        &["figure", "value", "limit", "config key", "result", "note"],
    );
    for c in &dc.checks {
        let unit = |v: String| c.with_unit(v);
        design_checks = design_checks.row(vec![
            c.name.clone(),
            c.value
                .map_or_else(|| "—".to_string(), |v| unit(format!("{v:.4}"))),
            format!("{} {}", c.relation.symbol(), unit(format!("{}", c.limit))),
            c.key.clone().unwrap_or_default(),
            if c.passed { "pass" } else { "FAIL" }.to_string(),
            c.note.clone().unwrap_or_default(),
        ]);
    }
    let (mean_u, mean_y, rms_u) = (
        crate::dataset::Units::label("mean u", &report.data.u_unit),
        crate::dataset::Units::label("mean y", &report.data.y_unit),
        crate::dataset::Units::label("RMS u", &report.data.u_unit),
    );
    let mut coverage = Table::new(
        "Records for the uncertainty bound: their deviation |G_a/G − 1| from G in the band each excites, and how |W_M| covers it",
        &[
            "record",
            "samples",
            &mean_u,
            &mean_y,
            &rms_u,
            "band (rad/s)",
            "peak deviation",
            "covered",
            "worst d/|W_M|",
            "at (rad/s)",
        ],
    );
    for c in &report.uncertainty.coverage {
        coverage = coverage.row(vec![
            c.label.clone(),
            c.samples.to_string(),
            format!("{:.4}", c.mean_u),
            format!("{:.4}", c.mean_y),
            format!("{:.4}", c.rms_u),
            match (c.band_low, c.band_high) {
                (Some(low), Some(high)) => format!("{low:.3}–{high:.1}"),
                _ => "none".to_string(),
            },
            format!("{:.1} %", 100.0 * c.peak_deviation),
            format!(
                "{:.0} % of {} points",
                100.0 * c.fraction_covered,
                c.points_in_band
            ),
            f(c.worst_ratio, 3),
            f(c.worst_omega, 2),
        ]);
    }
    let residual = &id.validation.residuals;
    IndexPage {
        title: format!("muplc report: {}", report.name),
        version: report.muplc_version.clone(),
        summary: vec![
            ("config hash".into(), report.config_hash.clone()),
            (
                "data".into(),
                match &report.data.source {
                    DataSource::EmbeddedPlant => "embedded spool-valve model".to_string(),
                    DataSource::Measured { file, .. } => format!("measured: {file}"),
                },
            ),
            (
                "samples".into(),
                format!(
                    "{} estimation + {} validation at Ts = {} s",
                    report.data.estimation_samples, report.data.validation_samples, report.data.ts
                ),
            ),
            ("peak μ (best D-K iteration)".into(), f(syn.peak_mu, 4)),
            (
                "controller".into(),
                format!(
                    "order {} reduced to {} (peak μ {}), anti-windup M = {}",
                    syn.dk_table
                        .iter()
                        .find(|r| r.iteration == syn.best_iteration)
                        .and_then(|r| r.controller_order)
                        .unwrap_or(0),
                    syn.reduced_order,
                    f(syn.reduced_peak_mu, 4),
                    report.antiwindup.choice
                ),
            ),
        ],
        notes: vec![
            Note {
                text: syn.verdict.clone(),
                failed: !syn.robust_performance,
            },
            Note {
                text: id.validation.verdict.clone(),
                failed: !(residual.residuals_white && residual.residuals_independent_of_input),
            },
            Note {
                text: report.evaluation.verdict_statement.clone(),
                failed: report.evaluation.paper_claims_judged
                    && !report.evaluation.paper_claims_hold,
            },
            Note {
                text: dc.summary.clone(),
                failed: !dc.passed,
            },
        ],
        sections: vec![
            Section {
                title: "Identification (paper §2)".into(),
                paragraphs: vec![format!(
                    "ARX search over {} structures (AIC): best na = {}, nb = {}, nk = {}. Box–Jenkins orders nb, nc, nd, nf = {:?} with delay {}; λ̂ = {:.4e}; PEM: {} iterations, converged: {}.",
                    id.arx_structures,
                    id.arx_best.na,
                    id.arx_best.nb,
                    id.arx_best.nk,
                    id.bj_orders,
                    id.bj_delay,
                    id.lambda,
                    id.pem.iterations,
                    id.pem.converged
                )],
                tables: vec![fits, parameters],
                figures: figure_refs(&[
                    "identification_data.svg",
                    "model_vs_validation.svg",
                    "residual_tests.svg",
                ]),
            },
            Section {
                title: "Uncertainty model".into(),
                paragraphs: vec![format!(
                    "|G(1)| = {:.4}{}. W_M of order {} covers {}σ_|G|/|G| after a scale of {:.3}; worst over-bound {:.3}.",
                    report.uncertainty.g_dc_gain,
                    signals
                        .plant_gain()
                        .map_or_else(String::new, |unit| format!(" {unit}")),
                    report.uncertainty.w_m.den.len().saturating_sub(1),
                    report.uncertainty.sigma_multiple,
                    report.uncertainty.scale_applied,
                    report.uncertainty.worst_over_bound
                )],
                tables: if report.uncertainty.coverage.is_empty() {
                    vec![]
                } else {
                    vec![coverage]
                },
                figures: figure_refs(&["plant_bode.svg", "weight_fit.svg"]),
            },
            Section {
                title: "μ-synthesis (paper §3)".into(),
                paragraphs: vec![
                    format!(
                        "Generalized plant of order {}. {}.",
                        syn.plant_order, syn.stop_reason
                    ),
                    match &syn.dc_floor {
                        DcFloorOutcome::Computed(floor) => format!(
                            "DC floor of μ (integral action, whole block structure): {} ({}); the shipped iterate's peak {} on it.",
                            f(floor.value, 4),
                            floor.method,
                            if syn.chosen_on_floor {
                                "sits"
                            } else {
                                "does not sit"
                            }
                        ),
                        DcFloorOutcome::Unavailable { reason } => {
                            format!("No DC floor of μ: {reason}.")
                        }
                    },
                    format!("{}.", syn.choice_reason),
                ],
                tables: vec![dk, reduction],
                figures: figure_refs(&[
                    "mu.svg",
                    "controller_gain.svg",
                    "sensitivities.svg",
                    "hankel_singular_values.svg",
                ]),
            },
            Section {
                title: "Anti-windup (paper §4)".into(),
                paragraphs: [
                    report.antiwindup.selection_summary.clone(),
                    report.evaluation.verdict_statement.clone(),
                ]
                .into_iter()
                .chain(model_test_paragraphs(&report.evaluation))
                .chain(report.code.prefilter.map(|p| {
                    format!(
                        "{} Both controllers' closed-loop tests run behind it; their \
                         figures are against the commanded reference.",
                        p.describe()
                    )
                }))
                .collect(),
                tables: vec![
                    table2(
                        "Table 2 analogue, full-order controller",
                        &report.antiwindup.table_full_order,
                    ),
                    table2(
                        "Table 2 analogue, reduced controller (M is chosen on this one)",
                        &report.antiwindup.table_reduced,
                    ),
                    steps,
                    design_loop,
                ],
                figures: figure_refs(&["step_responses.svg", "random_reference.svg"]),
            },
            Section {
                title: "Design check (the gate for the PLC files)".into(),
                paragraphs: vec![
                    format!(
                        "The discrete controller that the PLC files hold (order {}), in the loop it forms with G (order {}) while u is not limited, and with members of the W_M set (order {} weight): {}",
                        dc.controller_order, dc.plant_order, dc.weight_order, dc.summary
                    ),
                    format!(
                        "Paper's claims on the nonlinear valve, next to it: {}",
                        report.evaluation.verdict_statement
                    ),
                ],
                tables: vec![design_checks],
                figures: figure_refs(&["design_check.svg"]),
            },
            Section {
                title: "Generated code".into(),
                paragraphs: vec![
                    format!(
                        "{} and {}: order {}, {} multiplications and {} additions per call.",
                        report.code.st_file,
                        report.code.xml_file,
                        report.code.order,
                        report.code.cost.multiplies,
                        report.code.cost.adds
                    ),
                    verification,
                ]
                .into_iter()
                .chain(report.code.prefilter.map(|p| p.describe()))
                .collect(),
                tables: vec![code],
                figures: vec![],
            },
        ],
    }
}
