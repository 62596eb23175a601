//! `muplc run`: the whole chain from the config (measured data or the
//! embedded plant's experiment) to the PLC files (.st, .xml, controller
//! file) and the report, with the `[robustness] in_run` campaign; the PLC
//! files only if the gate passes. Prints the run summary on stdout.

use std::path::Path;

use anyhow::Context;
use serde_json::json;

use muplc::config::Config;
use muplc::pipeline::{self, Progress};

use super::common::{Bar, claim_outputs, commit_run, experiment, load_config, plc_set};
use super::robustness::campaign_results;
use super::{Failure, Global, failed};

pub(super) fn run(global: Global, config_path: Option<&Path>) -> Result<(), Failure> {
    let (config, base) = load_config(config_path)?;
    let plc_dir = config.resolve_dir(&config.output.plc_dir);
    let report_dir = config.resolve_dir(&config.output.report_dir);
    // Measured data are read and checked before the outputs are claimed, as
    // the config is: a record that cannot serve the run is bad input found
    // before any work. The simulated experiment is work, done under the
    // claim.
    let measured = if config.is_measured() {
        Some(experiment(&config, &base, None, None)?)
    } else {
        None
    };
    let claim = claim_outputs(&[&plc_dir, &report_dir], &config, config_path, &base)?;
    let mut bar = Bar::new(global);
    let data = match measured {
        Some(data) => Ok(data),
        None => {
            bar.stage("simulating the identification experiment");
            experiment(&config, &base, None, None)
        }
    };
    let outcome = data.and_then(|data| Ok(pipeline::run(&config, data, &mut bar)?));
    // `[robustness] in_run`: the campaign on the shipped controller, after
    // the design check; reported, not a gate for the PLC files.
    let campaign = match &outcome {
        Ok(run) if config.robustness.in_run => {
            bar.stage("robustness campaign");
            let mut input = muplc::pipeline::robustness_input(&config, run)?;
            input.controllers.retain(|c| c.shipped);
            let campaign = muplc::robustness::Campaign::new(input)?;
            let threads = std::thread::available_parallelism().map_or(1, usize::from);
            let results = campaign_results(global, &campaign, None, threads);
            let limits = muplc::robustness::effective_limits(
                &config.robustness.limits,
                &config.design_check,
            );
            let summary =
                muplc::robustness::summarize(&results, &limits, config.robustness.worst_listed);
            Some((summary, results))
        }
        _ => None,
    };
    bar.stage("writing the outputs");
    bar.finish();
    let run = outcome?;
    let reproduce = format!(
        "muplc robustness {} --valve",
        config_path.map_or_else(String::new, |p| p.display().to_string())
    );
    // Every byte is computed before anything is written; the transaction
    // then replaces both directories or neither.
    let report_files = muplc::report::build_with_campaign(
        &config,
        &run,
        campaign
            .as_ref()
            .map(|(summary, results)| muplc::report::RunCampaign {
                summary,
                results,
                reproduce: &reproduce,
            }),
    )
    .context("building the report")
    .map_err(failed)?;
    let report = muplc::report::file_set(&report_dir, &config.hash(), report_files);
    let plc = plc_set(&plc_dir, &config, &run.code, &run.antiwindup.discrete)?;
    let plc_verdict = plc_gate(&config, &run.verification, &run.design);
    let committed = commit_run(claim, report, plc, plc_verdict);
    let written = committed.as_ref().map_or_else(|_| Vec::new(), Clone::clone);
    // Wall-clock times go to stdout only: reports stay byte-identical.
    let seconds = bar.started.elapsed().as_secs_f64();
    let stage_seconds = bar.stage_seconds();
    let dk = &run.synthesis.dk;
    let reduced = &run.synthesis.reduced;
    if global.json {
        println!(
            "{}",
            json!({
                "name": config.name,
                "config_hash": config.hash(),
                "peak_mu": dk.peak_mu,
                "robust_performance": dk.robust_performance,
                "controller_order": dk.controller.k.order(),
                "reduced_order": reduced.order,
                "reduced_peak_mu": reduced.peak_mu,
                "anti_windup": run.antiwindup.reduced.choice,
                "paper_claims_hold": run.antiwindup.verdict.paper_claims_hold(),
                "verdict": run.antiwindup.verdict.statement(),
                "verification_passed": run.verification.equivalence.passed(),
                "software_in_the_loop_bit_identical": run.verification.sil.bit_identical,
                "design_check_passed": run.design.passed,
                "design_check": run.design.summary,
                "plc_files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
                "report": report_dir.join("index.html").display().to_string(),
                "seconds": seconds,
                "stage_seconds": stage_seconds
                    .iter()
                    .map(|(stage, t)| json!({"stage": stage, "seconds": t}))
                    .collect::<Vec<_>>(),
            })
        );
    } else if !global.quiet {
        let id = &run.identification.model;
        println!("muplc {} — {}", env!("CARGO_PKG_VERSION"), config.name);
        println!(
            "identification: ARX best na={} nb={} nk={} of {} structures; BJ{:?} nk={}, fit {:.1} % (validation; {:.1} % with its own means removed, as MATLAB's compare), residuals {}",
            id.arx_ranking.first().map_or(0, |a| a.na),
            id.arx_ranking.first().map_or(0, |a| a.nb),
            id.arx_ranking.first().map_or(0, |a| a.nk),
            id.arx_structures,
            id.bj.orders(),
            id.bj.nk,
            id.validation.fit_validation_nrmse,
            id.validation.fit_validation_nrmse_own_mean,
            if id.validation.residuals.residuals_white
                && id.validation.residuals.residuals_independent_of_input
            {
                "white and independent of u (99 %)"
            } else {
                "FAIL a test (see the report)"
            }
        );
        let uncertain = &run.identification.uncertain;
        if !run.data.compensation.is_identity() {
            println!(
                "actuator: dead-band compensation d = {:.4} (ramp ±{}) between the controller and the valve",
                run.data.compensation.deadband, run.data.compensation.ramp
            );
        }
        if let Some(band) = uncertain.excited_band {
            println!(
                "model supported by the data from {:.2} to {:.1} rad/s (the excited band)",
                band.low, band.high
            );
        }
        if let Some(artefacts) = &uncertain.artefacts {
            for a in &artefacts.artefacts {
                println!("  artefact: {}", a.describe());
            }
            if artefacts.artefacts.iter().any(|a| a.removed) {
                println!(
                    "  (G changed by at most {:.1} % by the removal; the change is part of the uncertainty bound)",
                    100.0 * artefacts.max_relative_change
                );
            }
        }
        for c in &uncertain.coverage {
            println!(
                "uncertainty: {} deviates from G by up to {:.1} % in its band; |W_M| covers {:.0} % of its {} grid points",
                c.label,
                100.0 * c.peak_deviation,
                100.0 * c.fraction_covered,
                c.points_in_band
            );
        }
        println!("D-K iteration (paper Table 1):");
        println!("  iteration  order  D-order        γ   peak μ  peak |S|  peak |T|");
        let count = |v: Option<usize>| v.map_or_else(|| "—".to_string(), |v| v.to_string());
        let number = |v: Option<f64>| v.map_or_else(|| "—".to_string(), |v| format!("{v:.4}"));
        for row in &dk.iterations {
            let head = format!(
                "  {:>9} {:>6} {:>8} {:>8}",
                row.index,
                count(row.controller_order),
                count(row.dscale_order),
                number(row.gamma)
            );
            match (row.completed(), row.failure()) {
                (Some(mu), _) => println!(
                    "{head} {:>8.4} {:>9.3} {:>9.3}{}{}",
                    mu.peak_mu,
                    mu.peak_sensitivity,
                    mu.peak_complementary_sensitivity,
                    if mu.on_floor { "  on the DC floor" } else { "" },
                    if row.index == dk.best + 1 {
                        "  ← shipped"
                    } else {
                        ""
                    }
                ),
                (None, Some((stage, cause))) => {
                    println!("{head}   failed at the {stage}: {cause}")
                }
                (None, None) => println!("{head}"),
            }
        }
        if let Some(floor) = dk.dc_floor.floor() {
            println!("  DC floor of μ (integral action): {:.4}", floor.value);
        }
        println!("  stopped: {}", dk.stop_reason);
        println!("  {}", dk.choice_reason);
        println!("  {}", dk.verdict);
        println!(
            "reduction: order {} → {} (peak μ {:.4}); anti-windup M = {}",
            dk.controller.k.order(),
            reduced.order,
            reduced.peak_mu,
            run.antiwindup.reduced.choice
        );
        let evaluation = &run.antiwindup.evaluation;
        println!(
            "step tests on {} (overshoot %, plain → anti-windup; plain: saturated share of samples, peak |u|):",
            evaluation.plant.label()
        );
        let unit = muplc::dataset::unit_suffix(&pipeline::output_unit(&config, &evaluation.plant));
        for s in &evaluation.steps {
            println!(
                "  {:>7.4}{unit}: {:>6.1} → {:>6.1}   {:>5.1} %  {:>5.2}",
                s.amplitude_mm,
                s.plain.figures.overshoot_percent,
                s.anti_windup.figures.overshoot_percent,
                100.0 * s.plain.saturated_fraction,
                s.plain.peak_abs_u
            );
        }
        let design = &run.antiwindup.design_loop;
        println!(
            "linear design loop K·G (unit step, no limits): overshoot {:.1} % full order, {:.1} % reduced, {:.1} % discrete; its u saturates above {:.2}{unit}",
            design.full_order.overshoot_percent,
            design.reduced.overshoot_percent,
            design.discrete.overshoot_percent,
            design.saturation_onset_step
        );
        println!("verdict: {}", run.antiwindup.verdict.statement());
        print_design_check(&run.design);
        if let Some((summary, _)) = &campaign {
            for c in &summary.controllers {
                println!(
                    "robustness campaign ({}): {} of {} valves pass every step ({:.1} %); interpreted ST = Rust reference on {} of {} checked valves",
                    c.name,
                    c.valves_passed,
                    summary.valves,
                    100.0 * c.pass_rate,
                    summary.reference.bit_identical,
                    summary.reference.valves_checked
                );
            }
        }
        println!(
            "code: {} multiplications per call; interpreter vs reference {} over {} calls; software in the loop {}",
            run.code.generated.cost.multiplies,
            if run.verification.equivalence.bit_identical {
                "bit-identical"
            } else {
                "within tolerance"
            },
            run.verification.equivalence.samples,
            if run.verification.sil.bit_identical {
                "bit-identical"
            } else {
                "differs"
            }
        );
        for path in &written {
            println!("wrote {}", path.display());
        }
        println!("wrote {}", report_dir.join("index.html").display());
        println!("time: {seconds:.2} s in all");
        for (stage, t) in &stage_seconds {
            println!("  {t:>6.2} s  {stage}");
        }
    }
    committed.map(|_| ())
}

/// The gate for the PLC files: the generated code matches its reference
/// (verify_code already fails a block that does not) and the controller
/// passes its design check, unless `[design_check] ship_failing_design`
/// ships it with the warning line in its header.
pub(super) fn plc_gate(
    config: &Config,
    verification: &pipeline::CodeVerification,
    design: &muplc::design_check::DesignCheckReport,
) -> Result<(), String> {
    if !verification.passed() {
        return Err("the generated code did not pass its verification".to_string());
    }
    if design.passed || config.design_check.ship_failing_design {
        Ok(())
    } else {
        Err(format!(
            "the controller failed its design check ({}); change the design (weights, \
             [identification]) or set [design_check] ship_failing_design = true to ship it \
             with a warning in its header",
            design
                .failed_checks()
                .map(|c| c.describe())
                .collect::<Vec<_>>()
                .join("; ")
        ))
    }
}

/// The design check's lines of the run summary.
pub(super) fn print_design_check(design: &muplc::design_check::DesignCheckReport) {
    let n = &design.nominal;
    let number = |v: Option<f64>, unit: &str| {
        v.map_or_else(|| "none".to_string(), |v| format!("{v:.1}{unit}"))
    };
    println!(
        "design check ({}): PM {}, GM {}, disk margin {:.3}, peak |S| {:.2}, |T| {:.2}, min damping {}, robust stability ‖W_M T‖∞ {:.3}, {} sampled loops {}",
        if design.passed { "passed" } else { "FAILED" },
        number(n.margins.phase_margin_deg, "°"),
        number(n.margins.gain_margin_db, " dB"),
        n.disk.alpha,
        n.peaks.sensitivity.value,
        n.peaks.complementary_sensitivity.value,
        n.poles
            .min_damping
            .map_or_else(|| "none".to_string(), |z| format!("{z:.3}")),
        design.robust.stability_peak.value,
        design.samples.len(),
        if design.samples.iter().all(|s| s.figures.poles.stable) {
            "all stable"
        } else {
            "NOT all stable"
        }
    );
    for c in &design.checks {
        if !c.passed {
            println!("  FAIL {}", c.describe());
        } else if let Some(note) = &c.note {
            println!("  note on {}: {note}", c.name);
        }
    }
}
