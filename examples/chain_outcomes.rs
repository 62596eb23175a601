//! The chain on other experiments (issue 12): chirp end frequencies 8, 12,
//! 20 and 30 Hz against identification seeds 1–5, every other key at its
//! default; then the default experiment simulated at integrator tolerances
//! near the default 1e-6 (one pair a bit apart, the others 5 % and 10 %
//! off), which move the records by far less than the sensor noise (at most
//! 5e-5 mm, the one-bit pair 2e-12 mm, against 5e-3 mm) and so show how
//! much of the shipped design those last digits decide. Prints one row
//! per run: success with peak μ, reduced order, the design check's verdict
//! and the nonlinear overshoots at 0.5 and 2.5 mm, or the stage and
//! message at which the run stopped.
//!
//!     cargo run --release --example chain_outcomes
use muplc::config::Config;
use muplc::pipeline::{self, Silent};
use std::time::Instant;

/// Runs `config` and prints its row after `label`; true if it completed.
fn outcome(label: &str, config: &Config) -> bool {
    let start = Instant::now();
    let outcome = pipeline::simulated_experiment(config)
        .and_then(|data| pipeline::run(config, data, &mut Silent));
    let seconds = start.elapsed().as_secs_f64();
    match outcome {
        Ok(run) => {
            let steps = &run.antiwindup.evaluation.steps;
            let overshoot = |i: usize| {
                steps
                    .get(i)
                    .map_or(f64::NAN, |s| s.plain.figures.overshoot_percent)
            };
            let last = steps.len().saturating_sub(1);
            println!(
                "{label}  completed: peak μ {:.3}, order {}, design check {}, overshoot {:.1} % at {} mm, {:.1} % at {} mm (anti-windup {:.1} %), paper's claims {} ({seconds:.1} s)",
                run.synthesis.dk.peak_mu,
                run.synthesis.reduced.order,
                if run.design.passed {
                    "passed"
                } else {
                    "FAILED"
                },
                overshoot(0),
                steps.first().map_or(f64::NAN, |s| s.amplitude_mm),
                overshoot(last),
                steps.get(last).map_or(f64::NAN, |s| s.amplitude_mm),
                steps
                    .get(last)
                    .map_or(f64::NAN, |s| s.anti_windup.figures.overshoot_percent),
                if run.antiwindup.verdict.paper_claims_hold() {
                    "hold"
                } else {
                    "do not hold"
                },
            );
            true
        }
        Err(e) => {
            println!("{label}  stopped: {e}");
            false
        }
    }
}

fn main() {
    println!("chirp end  seed  outcome");
    let (mut completed, mut total) = (0, 0);
    for end in [8.0, 12.0, 20.0, 30.0] {
        for seed in 1..=5u64 {
            total += 1;
            let mut config = Config::default();
            config.experiment.chirp_end_hz = end;
            config.experiment.identification_seed = seed;
            completed += usize::from(outcome(&format!("{end:>6} Hz  {seed:>4}"), &config));
        }
    }
    println!("{completed} of {total} runs completed");
    println!("integrator tolerance  outcome");
    // 9.5e-7 and 0.95 × 1e-6 differ in their last bit only.
    for tolerance in [9.5e-7, 0.95 * 1e-6, 1e-6, 1.05e-6, 1.1e-6] {
        let mut config = Config::default();
        config.simulation.tolerance = tolerance;
        outcome(&format!("{tolerance:>22e}"), &config);
    }
}
