//! Simulation speed of the embedded spool valve, for both integrators.
//!
//! Three cases: the default identification experiment (two 60 s records
//! at Ts = 0.01 s), one second at a constant mid duty (PWM switching all the
//! time, the inner loop alone), and a 2 s closed-loop step with a PI
//! controller called once per Ts, at the closed-loop tolerance as every
//! closed-loop run of the pipeline (`SimulationOptions::closed_loop`). Before divan's table, `main` prints the
//! real-time factor of each (simulated seconds per wall-clock second, the
//! fastest of a few runs); the counters make divan's "item/s" divided by
//! 1000 the same factor.

use std::time::Instant;

use divan::Bencher;
use divan::counter::ItemsCount;
use muplc::actuator::DeadbandCompensation;
use muplc::plant::{
    Controller, ExperimentConfig, Integrator, Plant, SimulationOptions, SpoolValve,
    SpoolValveParams, identification_experiment, run_closed_loop, step_reference,
};

const INTEGRATORS: [Integrator; 2] = [Integrator::Rk4Reference, Integrator::Rosenbrock];

fn options(integrator: Integrator) -> SimulationOptions {
    SimulationOptions {
        integrator,
        ..SimulationOptions::default()
    }
}

/// u = K_p·e + I, I += K_i·Ts·e (clamped to the duty range): a simple
/// stand-in for the generated controller.
struct Pi {
    integral: f64,
}

impl Controller for Pi {
    fn reset(&mut self) {
        self.integral = 0.0;
    }
    fn step(&mut self, r: f64, y: f64, _u_applied_previous: f64) -> f64 {
        let e = r - y;
        let u = 0.2 * e + self.integral;
        self.integral = (self.integral + 2.0 * 0.01 * e).clamp(-1.0, 1.0);
        u
    }
}

fn experiment(integrator: Integrator) {
    // Through the default run's dead-band compensation.
    let map = DeadbandCompensation {
        deadband: 0.17,
        ramp: 0.02,
    };
    identification_experiment(
        &SpoolValveParams::default(),
        &options(integrator),
        &ExperimentConfig::default(),
        &map,
    )
    .unwrap();
}

fn half_duty(valve: &mut SpoolValve) -> f64 {
    valve.reset();
    for _ in 0..100 {
        valve.advance(0.5).unwrap();
    }
    valve.measure()
}

fn closed_loop_step(valve: &mut SpoolValve, reference: &[f64]) {
    let mut pi = Pi { integral: 0.0 };
    run_closed_loop(valve, &mut pi, reference, -1.0, 1.0).unwrap();
}

/// Simulated seconds per wall-clock second, the best of `runs`.
fn real_time_factor(simulated: f64, runs: usize, mut run: impl FnMut()) -> f64 {
    let fastest = (0..runs)
        .map(|_| {
            let start = Instant::now();
            run();
            start.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    simulated / fastest
}

fn main() {
    let duration = ExperimentConfig::default().duration;
    let reference = step_reference(1.5, 0.1, 2.0, 0.01).unwrap();
    println!("real-time factors (simulated s per wall-clock s, best of several runs):");
    for integrator in INTEGRATORS {
        let mut valve = SpoolValve::new(SpoolValveParams::default(), options(integrator)).unwrap();
        let identification = real_time_factor(2.0 * duration, 3, || experiment(integrator));
        let mid_duty = real_time_factor(1.0, 20, || {
            half_duty(&mut valve);
        });
        let mut closed = SpoolValve::new(
            SpoolValveParams::default(),
            options(integrator).closed_loop(),
        )
        .unwrap();
        let closed_loop = real_time_factor(2.0, 10, || closed_loop_step(&mut closed, &reference));
        println!(
            "  {integrator:?}: identification 2 × {duration} s {identification:.0}×, \
             1 s at half duty {mid_duty:.0}×, 2 s closed-loop PI step {closed_loop:.0}×"
        );
    }
    divan::main();
}

#[divan::bench(args = INTEGRATORS, sample_count = 5, sample_size = 1)]
fn identification_experiment_default(bencher: Bencher, integrator: Integrator) {
    let simulated_ms = (2.0 * ExperimentConfig::default().duration * 1e3).round() as usize;
    bencher
        .counter(ItemsCount::new(simulated_ms))
        .bench(|| experiment(integrator));
}

#[divan::bench(args = INTEGRATORS, sample_count = 20, sample_size = 1)]
fn one_second_at_half_duty(bencher: Bencher, integrator: Integrator) {
    let mut valve = SpoolValve::new(SpoolValveParams::default(), options(integrator)).unwrap();
    bencher
        .counter(ItemsCount::new(1000usize))
        .bench_local(|| half_duty(&mut valve));
}

#[divan::bench(args = INTEGRATORS, sample_count = 10, sample_size = 1)]
fn closed_loop_pi_step_2_s(bencher: Bencher, integrator: Integrator) {
    let mut valve = SpoolValve::new(
        SpoolValveParams::default(),
        options(integrator).closed_loop(),
    )
    .unwrap();
    let reference = step_reference(1.5, 0.1, 2.0, 0.01).unwrap();
    bencher
        .counter(ItemsCount::new(2000usize))
        .bench_local(|| closed_loop_step(&mut valve, &reference));
}
