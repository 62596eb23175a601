//! A robustness campaign of the default config, timed: the default run
//! (identification to generated ST), then N valves × 5 steps × the plain
//! and the anti-windup block in the interpreter, on 1 and on T threads,
//! with the time per closed-loop run split into the plant and the rest.
//!
//! `cargo run --release --example robustness_default [N [T]]`
//! (default N = 1000, T = 2). Other engineers share the machine: the load
//! average is printed with the figures.

use std::time::Instant;

use muplc::codegen::ir::ControllerIr;
use muplc::config::Config;
use muplc::pipeline::robustness_input;
use muplc::pipeline::{self, Silent};
use muplc::plant::{Plant, SpoolValve, step_reference};
use muplc::robustness::{Campaign, summarize};
use muplc::verify::{ReferenceLoopController, run_on_valve};

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".to_string())
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let valves: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(1000);
    let threads: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(2);
    let mut config = Config::default();
    config.robustness.valves = valves;
    println!("load average before: {}", load_average());

    let started = Instant::now();
    let data = pipeline::simulated_experiment(&config)?;
    let run = pipeline::run(&config, data, &mut Silent)?;
    println!("default run: {:.2} s", started.elapsed().as_secs_f64());
    for step in &run.antiwindup.evaluation.steps {
        println!(
            "  the run's own evaluation (f64 controller, nominal valve, {} s): {} mm: overshoot plain {:.2} %, anti-windup {:.2} %; settling {:?} / {:?}",
            config.evaluation.duration,
            step.amplitude_mm,
            step.plain.figures.overshoot_percent,
            step.anti_windup.figures.overshoot_percent,
            step.plain.figures.settling_time,
            step.anti_windup.figures.settling_time
        );
    }

    let input = robustness_input(&config, &run)?;
    let o = input.options.clone();
    let controllers = input.controllers.len();
    let runs = valves * o.step_amplitudes_mm.len() * controllers;
    let samples = (o.duration / input.simulation.ts).round() as usize;
    println!(
        "campaign: {valves} valves × {} steps × {controllers} controllers = {runs} closed-loop runs of {samples} samples ({} s)",
        o.step_amplitudes_mm.len(),
        o.duration
    );
    // Simulated seconds per valve over every test, for the per-run split.
    let random = &o.random_reference;
    let disturbance = &o.supply_disturbance;
    let simulated_per_valve = controllers as f64
        * (o.step_amplitudes_mm.len() as f64 * o.duration
            + if random.enabled {
                random.seeds_per_valve as f64 * random.duration
            } else {
                0.0
            }
            + if disturbance.enabled {
                disturbance.duration
            } else {
                0.0
            });
    println!(
        "  with the random reference ({}) and the supply disturbance ({}): {simulated_per_valve} s simulated per valve",
        if random.enabled { "on" } else { "off" },
        if disturbance.enabled { "on" } else { "off" },
    );

    // Where the time of one run goes: the plant alone, replaying the control
    // sequence that the shipped block (its Rust f32 reference) applied to
    // the nominal valve in the 2.5 mm step, against the whole run with the
    // interpreted block.
    let campaign = Campaign::new(input)?;
    let one = Instant::now();
    let reps = 20;
    for _ in 0..reps {
        campaign.run_valve(0);
    }
    let per_valve = one.elapsed().as_secs_f64() / reps as f64;
    let draw = campaign.draw(0);
    let mut valve = SpoolValve::new(draw.plant.clone(), draw.simulation.clone())?;
    let shipped = campaign
        .input()
        .controllers
        .iter()
        .find(|c| c.shipped)
        .expect("a shipped controller");
    let interface = &campaign.input().interface;
    let ir = ControllerIr::build(&shipped.controller, interface, &shipped.codegen)?;
    let mut plant_seconds = 0.0;
    for &amplitude in &o.step_amplitudes_mm {
        let reference = step_reference(
            amplitude,
            o.step_time,
            o.duration,
            campaign.input().simulation.ts,
        )?;
        let log = run_on_valve(
            &mut valve,
            &mut ReferenceLoopController::<f32>::new(&ir)?,
            &reference,
            &shipped.controller,
            interface,
        )?;
        let plant_only = Instant::now();
        for _ in 0..reps {
            valve.reset();
            muplc::plant::simulate_open_loop(&mut valve, &log.u_sat)?;
        }
        let per_run = plant_only.elapsed().as_secs_f64() / reps as f64;
        plant_seconds += per_run;
        let steps = valve.step_counts();
        println!(
            "  plant alone in the {amplitude} mm step of the shipped block: {:.2} ms ({:.0}× real time, {:.1} steps per sample at tolerance {:e})",
            1e3 * per_run,
            o.duration / per_run,
            (steps.accepted + steps.rejected) as f64 / log.u_sat.len() as f64,
            draw.simulation.tolerance,
        );
    }
    let plant_per_run = plant_seconds / o.step_amplitudes_mm.len() as f64;
    // In runs of the step's length.
    let runs_per_valve = simulated_per_valve / o.duration;
    println!(
        "one valve: {:.1} ms ({:.2} ms per step-long run); plant alone {:.2} ms per step run on average ({:.0}× real time), so the interpreter and the rest take {:.2} ms",
        1e3 * per_valve,
        1e3 * per_valve / runs_per_valve,
        1e3 * plant_per_run,
        o.duration / plant_per_run,
        1e3 * (per_valve / runs_per_valve - plant_per_run)
    );

    let mut times = Vec::new();
    let mut reference_results = None;
    for t in [1, threads] {
        if t == 1 && valves > 200 {
            // One thread on the whole campaign would take minutes on a
            // loaded machine; the per-valve time above gives the figure.
            continue;
        }
        let start = Instant::now();
        let results = campaign.results(None, t, &|_| ());
        let seconds = start.elapsed().as_secs_f64();
        println!(
            "{t} thread(s): {seconds:.2} s ({:.1} ms per valve), load average now {}",
            1e3 * seconds / valves as f64,
            load_average()
        );
        times.push((t, seconds));
        match &reference_results {
            None => reference_results = Some(results),
            Some(r) => println!("identical to 1 thread: {}", r == &results),
        }
    }
    if let Some(results) = &reference_results {
        let summary = summarize(results, &campaign.input().options.limits, 5);
        for c in &summary.controllers {
            println!(
                "{}{}: {} of {} valves pass every step",
                c.name,
                if c.shipped { " (shipped)" } else { "" },
                c.valves_passed,
                summary.valves
            );
            for a in &c.amplitudes {
                let p = |key: &str| {
                    a.percentiles
                        .iter()
                        .find(|p| p.metric == key)
                        .map(|p| format!("{}/{}/{}", fmt(p.p50), fmt(p.p95), fmt(p.max)))
                        .unwrap_or_default()
                };
                println!(
                    "  {} mm: pass {:.1} %, overshoot % {}, settling s {}, limit cycle mm {}",
                    a.amplitude_mm,
                    100.0 * a.pass_rate,
                    p("overshoot_percent"),
                    p("settling_time_s"),
                    p("limit_cycle_mm")
                );
            }
        }
        println!(
            "reference check: {} of {} valves bit-identical",
            summary.reference.bit_identical, summary.reference.valves_checked
        );
    }
    Ok(())
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("∞".to_string(), |v| format!("{v:.3}"))
}
