//! Limits on the work a config asks for, checked before any work so that
//! every run ends (in minutes at most) and never runs out of memory: the
//! limits that follow from several sections at once. Limits of one
//! section (orders, grid sizes, search widths, iteration counts) are in
//! that section's `validate`; the size of a CSV file is limited where it
//! is read ([`crate::dataset`]).
//!
//! | what | limit |
//! |------|-------|
//! | samples of one record: `experiment.duration`, `evaluation.duration`, `evaluation.random_reference.duration`, `verification.sil_duration` over `simulation.ts` | [`MAX_SAMPLES`] |
//! | RK4 steps of every simulation of a run together (the identification experiment, the closed-loop tests, software in the loop), from the substep (`simulation.substep`, shortened to the stable step of the `plant` parameters) and the PWM segments (`plant.pwm_frequency`) | [`MAX_RK4_STEPS`] |
//!
//! A run within them takes at most a few minutes on one core: an RK4 step
//! of the spool valve costs about 0.3 µs (`benches/plant.rs`), so the step
//! limit is about two and a half minutes of simulation.

use std::collections::BTreeMap;

use super::Config;
use crate::plant::{SpoolValve, SpoolValveParams};

pub use crate::dataset::MAX_SAMPLES;

/// Most RK4 steps the simulations of one run may take together (the
/// default run takes 3.4e6).
pub const MAX_RK4_STEPS: f64 = 5e8;

/// A config whose work exceeds a limit: the key to change and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{key}` = {}: {message}", shown(*value))]
pub struct LimitError {
    /// The full key path, e.g. `plant.moving_mass`.
    pub key: String,
    pub value: f64,
    pub message: String,
}

impl LimitError {
    /// The value and the reason, for a message that names the key already.
    pub fn detail(&self) -> String {
        format!("value {}: {}", shown(self.value), self.message)
    }
}

/// A number as a user reads it: `1e300`, not three hundred digits.
fn shown(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e7).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Checks the limits of the module documentation, of the keys the run
/// reads (with measured data no experiment is simulated; with the tests on
/// the identified model the valve simulates nothing).
pub fn check(config: &Config) -> Result<(), LimitError> {
    let ts = config.simulation.ts;
    let evaluation = &config.evaluation;
    let measured = config.is_measured();
    let valve = config.evaluates_on_valve();
    let mut durations = Vec::new();
    if !measured {
        durations.push(("experiment.duration", config.experiment.duration));
    }
    if valve {
        durations.extend([
            ("evaluation.duration", evaluation.duration),
            (
                "evaluation.random_reference.duration",
                evaluation.random_reference.duration,
            ),
            (
                "verification.sil_duration",
                config.verification.sil_duration,
            ),
        ]);
    } else {
        evaluation
            .model
            .check_sample_time(ts, MAX_SAMPLES)
            .map_err(|(key, message)| LimitError {
                key,
                value: evaluation.model.duration.unwrap_or(f64::NAN),
                message,
            })?;
    }
    for (key, duration) in durations {
        let samples = duration / ts;
        if samples.is_nan() || samples > MAX_SAMPLES as f64 {
            return Err(LimitError {
                key: key.to_string(),
                value: duration,
                message: format!(
                    "{samples:.3e} samples at simulation.ts = {ts} s; a record holds at most \
                     {MAX_SAMPLES} samples"
                ),
            });
        }
    }
    if !measured {
        simulated_record_length(config)?;
    }
    controller_order(config)?;
    if measured && !valve {
        return Ok(());
    }
    let steps = rk4_steps(config, &config.plant, config.simulation.substep);
    if steps <= MAX_RK4_STEPS {
        return Ok(());
    }
    Err(culprit(config, steps))
}

/// The samples an identification record needs with these options: the
/// estimation record more than the Box–Jenkins parameters and the largest
/// ARX structure's regressors and lags, the validation record more than
/// `residual_lags` + 1 (the checks [`crate::ident::identify`] makes,
/// before any work). Returns (estimation, validation) minima.
pub fn record_samples_needed(config: &Config) -> (usize, usize) {
    let id = &config.identification;
    let bj = id.bj;
    let bj_parameters = bj.nb + bj.nc + bj.nd + bj.nf;
    let estimation = (bj_parameters + 1).max(crate::ident::arx::search_samples_needed(&id.arx));
    let validation = id.residual_lags + 2;
    (estimation, validation)
}

/// The simulated records (`experiment.duration` at `simulation.ts`) hold
/// the samples the identification needs.
fn simulated_record_length(config: &Config) -> Result<(), LimitError> {
    let ts = config.simulation.ts;
    let samples = (config.experiment.duration / ts).floor();
    let (estimation, validation) = record_samples_needed(config);
    if samples < estimation as f64 {
        return Err(LimitError {
            key: "experiment.duration".to_string(),
            value: config.experiment.duration,
            message: format!(
                "{samples} samples at simulation.ts = {ts} s; the identification needs at least \
                 {estimation} (the largest ARX structure of identification.arx and the \
                 Box–Jenkins orders of identification.bj)"
            ),
        });
    }
    if samples < validation as f64 {
        return Err(LimitError {
            key: "identification.residual_lags".to_string(),
            value: config.identification.residual_lags as f64,
            message: format!(
                "the residual tests need more than residual_lags + 1 samples of validation \
                 data; the simulated record holds {samples} (experiment.duration = {} s at \
                 simulation.ts = {ts} s)",
                config.experiment.duration
            ),
        });
    }
    Ok(())
}

/// The largest order a controller of this config can have: the
/// generalized plant's (G, W_M, W_e, W_u) plus a D-scale and its inverse
/// of the largest fitted order. G = q^{−nk} B/F has order
/// max(nf, nk + nb − 1), nk the largest delay the search may take.
pub fn largest_controller_order(config: &Config) -> usize {
    let id = &config.identification;
    let nk = id
        .bj
        .nk
        .unwrap_or(id.arx.nk.1.saturating_add(id.bj.delay_search_width));
    let g = id.bj.nf.max((nk + id.bj.nb).saturating_sub(1));
    let (wm_num, wm_den) = id.uncertainty.weight_orders;
    let weight = |w: &crate::synth::RationalWeight| w.num.len().max(w.den.len()).saturating_sub(1);
    g + wm_num.max(wm_den)
        + weight(&config.weights.performance)
        + weight(&config.weights.control)
        + 2 * config.synthesis.dscale_max_order
}

/// `reduction.min_order` (and a set `max_order`) within the largest order
/// the controller can have.
fn controller_order(config: &Config) -> Result<(), LimitError> {
    let largest = largest_controller_order(config);
    let reduction = &config.reduction;
    for (key, order) in [
        ("reduction.min_order", reduction.min_order),
        ("reduction.max_order", reduction.max_order),
    ] {
        if order > largest {
            return Err(LimitError {
                key: key.to_string(),
                value: order as f64,
                message: format!(
                    "exceeds the largest order a controller of this config can have, \
                     {largest} (G of identification.bj, W_M of \
                     identification.uncertainty.weight_orders, the weights and two D-scales \
                     of synthesis.dscale_max_order)"
                ),
            });
        }
    }
    Ok(())
}

/// The samples every simulation of the run advances the plant by (the
/// estimation, validation and uncertainty records; each closed-loop test
/// runs the plain and the anti-windup controller; software in the loop
/// runs the interpreter and the reference).
fn simulated_samples(config: &Config) -> f64 {
    let ts = config.simulation.ts;
    let e = &config.evaluation;
    let records = 2.0 + config.experiment.uncertainty_amplitudes.len() as f64;
    let experiment = records * config.experiment.duration / ts;
    let steps = 2.0 * e.step_amplitudes_mm.len() as f64 * e.duration / ts;
    let random = 2.0 * e.random_reference.duration / ts;
    let sil = 2.0 * config.verification.sil_duration / ts;
    (experiment + steps + random + sil).ceil()
}

/// RK4 steps of the whole run with these plant parameters and substep:
/// per sample, the sample cut at the PWM edges (two per period) into
/// segments, each in steps no longer than the substep (or the stable
/// step).
fn rk4_steps(config: &Config, plant: &SpoolValveParams, substep: f64) -> f64 {
    let ts = config.simulation.ts;
    let h = substep.min(SpoolValve::stable_substep_limit(plant));
    let segments = 2.0 * (ts * plant.pwm_frequency).ceil() + 1.0;
    let per_sample = (ts / h).ceil() + segments;
    let total = per_sample * simulated_samples(config);
    if total.is_nan() { f64::INFINITY } else { total }
}

/// The key whose value makes the simulation too long: of the substep, the
/// PWM frequency and every plant parameter, the one whose default would
/// save the most steps; the durations if none would bring the run under the
/// limit.
fn culprit(config: &Config, steps: f64) -> LimitError {
    let defaults = Config::default();
    let mut best: Option<(String, f64, f64)> = None;
    let mut consider = |key: String, value: f64, with_default: f64| {
        if with_default < steps && best.as_ref().is_none_or(|(_, _, s)| with_default < *s) {
            best = Some((key, value, with_default));
        }
    };
    consider(
        "simulation.substep".to_string(),
        config.simulation.substep,
        rk4_steps(config, &config.plant, defaults.simulation.substep),
    );
    // Every plant parameter, by name, through the serde form (the
    // parameters are a flat table of numbers).
    let table = |p: &SpoolValveParams| -> BTreeMap<String, f64> {
        serde_json::to_value(p)
            .ok()
            .and_then(|v| serde_json::from_value(v).ok())
            .unwrap_or_default()
    };
    let ours = table(&config.plant);
    for (name, default) in table(&defaults.plant) {
        let Some(&value) = ours.get(&name) else {
            continue;
        };
        if value == default {
            continue;
        }
        let mut changed = ours.clone();
        changed.insert(name.clone(), default);
        let Some(plant) = serde_json::to_value(&changed)
            .ok()
            .and_then(|v| serde_json::from_value::<SpoolValveParams>(v).ok())
        else {
            continue;
        };
        consider(
            format!("plant.{name}"),
            value,
            rk4_steps(config, &plant, config.simulation.substep),
        );
    }
    let h = config
        .simulation
        .substep
        .min(SpoolValve::stable_substep_limit(&config.plant));
    let facts = format!(
        "the simulations would take {steps:.3e} RK4 steps (step {h:.3e} s, {:.0} PWM segments \
         per sample of {} s, {:.0} samples); the limit is {MAX_RK4_STEPS:e}",
        2.0 * (config.simulation.ts * config.plant.pwm_frequency).ceil() + 1.0,
        config.simulation.ts,
        simulated_samples(config)
    );
    match best {
        Some((key, value, with_default)) => LimitError {
            message: format!(
                "{facts}{}",
                if with_default <= MAX_RK4_STEPS {
                    String::new()
                } else {
                    "; the durations of the experiment and the tests add to it".to_string()
                }
            ),
            key,
            value,
        },
        None => LimitError {
            key: "experiment.duration".to_string(),
            value: config.experiment.duration,
            message: format!("{facts}; shorten the experiment and the closed-loop tests"),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(edit: impl FnOnce(&mut Config)) -> Result<(), LimitError> {
        let mut config = Config::default();
        edit(&mut config);
        check(&config)
    }

    #[test]
    fn the_default_run_is_within_the_limits() {
        assert_eq!(check(&Config::default()), Ok(()));
        let steps = rk4_steps(
            &Config::default(),
            &Config::default().plant,
            Config::default().simulation.substep,
        );
        // 5 experiment records (estimation, validation and the three
        // uncertainty amplitudes) of 6000 samples + 2·(5·200 + 1000 + 200)
        // closed-loop samples, 200 substeps and 3 PWM segments each.
        assert_eq!(simulated_samples(&Config::default()), 30_000.0 + 4_400.0);
        assert_eq!(steps, 34_400.0 * 203.0);
    }

    #[test]
    fn long_durations_name_their_key_and_the_limit() {
        for (key, edit) in [
            (
                "experiment.duration",
                Box::new(|c: &mut Config| c.experiment.duration = 1e9) as Box<dyn Fn(&mut Config)>,
            ),
            (
                "evaluation.duration",
                Box::new(|c: &mut Config| c.evaluation.duration = 1e9),
            ),
            (
                "evaluation.random_reference.duration",
                Box::new(|c: &mut Config| c.evaluation.random_reference.duration = 1e9),
            ),
            (
                "verification.sil_duration",
                Box::new(|c: &mut Config| c.verification.sil_duration = 1e9),
            ),
        ] {
            let e = with(edit).unwrap_err();
            assert_eq!(e.key, key);
            assert!(e.to_string().contains(&MAX_SAMPLES.to_string()), "{e}");
        }
    }

    #[test]
    fn a_stiff_or_fast_plant_names_the_parameter_that_makes_it_so() {
        for (key, edit) in [
            (
                "plant.moving_mass",
                Box::new(|c: &mut Config| c.plant.moving_mass = 1e-30) as Box<dyn Fn(&mut Config)>,
            ),
            (
                "plant.end_stop_stiffness",
                Box::new(|c: &mut Config| c.plant.end_stop_stiffness = 1e300),
            ),
            (
                "plant.pwm_frequency",
                Box::new(|c: &mut Config| c.plant.pwm_frequency = 1e9),
            ),
            (
                "simulation.substep",
                Box::new(|c: &mut Config| c.simulation.substep = 1e-12),
            ),
        ] {
            let e = with(edit).unwrap_err();
            assert_eq!(e.key, key, "{e}");
            assert!(e.to_string().contains("5e8"), "{e}");
        }
    }

    /// The step count is what the simulation does: compared with a count of
    /// the segments and substeps of one sample made the way
    /// `plant::simulate` makes them (edges at k/f and k/f + duty/f).
    #[test]
    fn the_step_count_bounds_the_steps_of_a_sample() {
        let config = Config::default();
        let ts = config.simulation.ts;
        let f = config.plant.pwm_frequency;
        let h = config
            .simulation
            .substep
            .min(SpoolValve::stable_substep_limit(&config.plant));
        for duty in [0.0, 0.3, 0.999] {
            let mut edges = vec![0.0, ts];
            let mut k = 0.0;
            while k / f < ts {
                for e in [k / f, (k + duty) / f] {
                    if e > 0.0 && e < ts {
                        edges.push(e);
                    }
                }
                k += 1.0;
            }
            edges.sort_by(f64::total_cmp);
            let steps: f64 = edges
                .windows(2)
                .map(|w| ((w[1] - w[0]) / h).ceil().max(1.0))
                .sum();
            let bound = (ts / h).ceil() + 2.0 * (ts * f).ceil() + 1.0;
            assert!(steps <= bound, "duty {duty}: {steps} > {bound}");
        }
    }
}
