//! `muplc robustness`: the Monte Carlo campaign of the generated ST in
//! closed loop with valves drawn from `[robustness.parameters]`; writes
//! its report (`[robustness] report_dir`), or one shard's results file,
//! or merges shard files into the report, or prints one valve again
//! (writing nothing). Also the campaign runner with its progress bar that
//! `run` uses for `[robustness] in_run`.

use std::path::PathBuf;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use muplc::pipeline::{self, Progress};

use super::common::{Bar, claim_outputs, experiment, load_config, read_json, to_json};
use super::common::{output_failure, write_output_file};
use super::{Failure, Global, RobustnessArgs, failed, input};

impl From<muplc::robustness::RobustnessError> for Failure {
    fn from(e: muplc::robustness::RobustnessError) -> Self {
        if e.is_input_error() {
            Failure::Input(e.into())
        } else {
            Failure::Failed(e.into())
        }
    }
}

/// `muplc robustness`: the campaign, one shard of it, the merge of its
/// shards, or one valve again.
pub(super) fn robustness(global: Global, args: &RobustnessArgs) -> Result<(), Failure> {
    use muplc::robustness::{self as rb, Campaign, CampaignResults, Shard};
    let (config, base) = load_config(args.config.as_deref())?;
    let options = &config.robustness;
    let threads = match args.threads {
        Some(0) => {
            return Err(input(anyhow::anyhow!(
                "--threads 0: needs at least one thread"
            )));
        }
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
    if let Some(k) = args.valve
        && k >= options.valves
    {
        return Err(input(anyhow::anyhow!(
            "--valve {k}: the campaign has valves 0..{} (robustness.valves = {})",
            options.valves.saturating_sub(1),
            options.valves
        )));
    }
    let limits = rb::effective_limits(&options.limits, &config.design_check);
    let report_dir = config.resolve_dir(&options.report_dir);
    let reproduce = format!(
        "muplc robustness {} --valve",
        args.config
            .as_deref()
            .map_or_else(String::new, |p| p.display().to_string())
    );
    let title = format!("muplc robustness campaign: {}", config.name);

    // The report of a whole campaign, written as one output set.
    let write_report = |claim: muplc::output::Claim,
                        results: &CampaignResults|
     -> Result<rb::RobustnessSummary, Failure> {
        let summary = rb::summarize(results, &limits, options.worst_listed);
        let files = muplc::report::robustness::build(&summary, results, &title, &reproduce)
            .context("building the robustness report")
            .map_err(failed)?;
        let set = muplc::report::file_set(&report_dir, &config.hash(), files);
        claim.commit(&[set]).map_err(output_failure)?;
        Ok(summary)
    };

    let summary = if !args.merge.is_empty() {
        let claim = claim_outputs(&[&report_dir], &config, args.config.as_deref(), &base)?;
        let shards = args
            .merge
            .iter()
            .map(|p| read_json::<CampaignResults>(p))
            .collect::<Result<Vec<_>, _>>()?;
        let names: Vec<String> = args.merge.iter().map(|p| p.display().to_string()).collect();
        let results = rb::merge(shards, &names)?;
        if results.header.config_hash != config.hash() {
            return Err(input(anyhow::anyhow!(
                "the shards were run with config hash {}, this config has {}",
                results.header.config_hash,
                config.hash()
            )));
        }
        write_report(claim, &results)?
    } else {
        let claim = match (args.valve, shard) {
            (None, None) => Some(claim_outputs(
                &[&report_dir],
                &config,
                args.config.as_deref(),
                &base,
            )?),
            _ => None,
        };
        let mut bar = Bar::new(global);
        bar.stage(if config.data.is_some() {
            "reading the measured data"
        } else {
            "simulating the identification experiment"
        });
        let data = experiment(&config, &base, None, None);
        let outcome = data.and_then(|data| Ok(pipeline::run(&config, data, &mut bar)?));
        bar.finish();
        let run = outcome?;
        let campaign = Campaign::new(muplc::pipeline::robustness_input(&config, &run)?)?;
        if let Some(k) = args.valve {
            print_valve(&campaign, k);
            return Ok(());
        }
        let results = campaign_results(global, &campaign, shard, threads);
        match (shard, claim) {
            (Some(s), _) => {
                let path = args.output.clone().unwrap_or_else(|| {
                    PathBuf::from(format!("robustness-shard-{}-of-{}.json", s.index, s.count))
                });
                write_output_file(&path, &to_json(&results)?)?;
                if !global.quiet {
                    println!(
                        "shard {}/{}: {} valves, wrote {}",
                        s.index,
                        s.count,
                        results.valves.len(),
                        path.display()
                    );
                }
                return Ok(());
            }
            (None, Some(claim)) => write_report(claim, &results)?,
            (None, None) => return Err(failed(anyhow::anyhow!("no output claimed"))),
        }
    };
    if global.json {
        println!(
            "{}",
            serde_json::to_string(&summary)
                .context("serializing")
                .map_err(failed)?
        );
    } else if !global.quiet {
        for c in &summary.controllers {
            println!(
                "{}{}: {} of {} valves pass every step ({:.1} %)",
                c.name,
                if c.shipped { " (shipped)" } else { "" },
                c.valves_passed,
                summary.valves,
                100.0 * c.pass_rate
            );
        }
        println!(
            "reference check: {} of {} valves bit-identical",
            summary.reference.bit_identical, summary.reference.valves_checked
        );
        println!("wrote {}", report_dir.join("index.html").display());
    }
    if summary.verified() {
        Ok(())
    } else {
        Err(failed(anyhow::anyhow!(
            "the campaign did not verify: {}",
            summary
                .reference
                .first_difference
                .clone()
                .unwrap_or_else(|| "a valve or a run failed (see valves.csv)".to_string())
        )))
    }
}

/// The campaign (or one shard) on `threads` threads, with a progress bar
/// and ETA on stderr unless quiet.
pub(super) fn campaign_results(
    global: Global,
    campaign: &muplc::robustness::Campaign,
    shard: Option<muplc::robustness::Shard>,
    threads: usize,
) -> muplc::robustness::CampaignResults {
    let valves = campaign.input().options.valves;
    let total = shard.map_or(valves, |s| s.valves(valves).len());
    let progress = if global.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr())
    };
    progress.set_style(
        ProgressStyle::with_template("[{elapsed}] {bar:40} {pos}/{len} valves, ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let results = campaign.results(shard, threads, &|done| progress.set_position(done as u64));
    progress.finish_and_clear();
    results
}

/// Valve `k` of the campaign: its parameters and the figures of each step.
fn print_valve(campaign: &muplc::robustness::Campaign, k: usize) {
    let result = campaign.run_valve(k);
    println!("valve {k} (seed {})", result.seed);
    for p in &result.parameters {
        println!("  {} = {:e}", p.name, p.value);
    }
    if let Some(failure) = &result.failure {
        println!("  not built: {failure}");
    }
    let names = &campaign.header().controllers;
    for s in &result.steps {
        let name = &names[s.controller].name;
        match &s.figures {
            Some(f) => println!(
                "  {name}, {} mm: overshoot {:.2} %, rise {}, settling {}, steady-state error {:.4} mm, limit cycle {:.4} mm, saturated {:.1} %, peak |u| {:.3}",
                s.amplitude_mm,
                f.overshoot_percent,
                f.rise_time.map_or("—".to_string(), |t| format!("{t:.3} s")),
                f.settling_time
                    .map_or("not settled".to_string(), |t| format!("{t:.3} s")),
                f.steady_state_error,
                f.ripple_amplitude,
                100.0 * s.saturated_fraction,
                s.peak_abs_u
            ),
            None => println!(
                "  {name}, {} mm: failed: {}",
                s.amplitude_mm,
                s.failure.as_deref().unwrap_or("?")
            ),
        }
    }
    if let Some(check) = &result.reference_check {
        println!(
            "  Rust reference: {}",
            if check.bit_identical {
                "bit-identical".to_string()
            } else {
                check.first_difference.clone().unwrap_or_default()
            }
        );
    }
}
