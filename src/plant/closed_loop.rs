//! The closed-loop runner and step-response metrics.
//!
//! The runner follows the calling convention of
//! [`crate::antiwindup::DiscreteController`]: at sample k the controller
//! receives r\[k\], y\[k\] and u_sat[k−1], the control applied since the
//! previous sample (u_sat[−1] = 0), and returns u\[k\]; the runner limits it to
//! u_sat\[k\] = clamp(u\[k\], u_min, u_max) and holds it on the plant for one
//! sample. The runner knows nothing else of the controller.

use super::{Plant, PlantError};

/// A discrete SISO controller called once per sample.
pub trait Controller {
    /// Returns to the initial state (the next call is the first).
    fn reset(&mut self);
    /// One sample: reference `r`, measured output `y`, and the control
    /// applied since the previous call, `u_applied_previous` (0 on the
    /// first call). Returns the unsaturated control `u[k]`.
    fn step(&mut self, r: f64, y: f64, u_applied_previous: f64) -> f64;
}

/// Signals of a closed-loop run, one entry per sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ClosedLoopLog {
    /// Time of each sample (s).
    pub t: Vec<f64>,
    /// Reference.
    pub r: Vec<f64>,
    /// Measured output.
    pub y: Vec<f64>,
    /// Controller output before the limits.
    pub u: Vec<f64>,
    /// Control applied to the plant.
    pub u_sat: Vec<f64>,
}

/// Runs `controller` on `plant` over `reference`, after resetting both, so
/// every run starts from rest and is reproducible.
///
/// ```text
/// at sample k:  y[k]     = plant.measure()
///               u[k]     = controller.step(r[k], y[k], u_sat[k−1])   (u_sat[−1] = 0)
///               u_sat[k] = clamp(u[k], u_min, u_max)
///               plant.advance(u_sat[k])
/// ```
pub fn run_closed_loop(
    plant: &mut dyn Plant,
    controller: &mut dyn Controller,
    reference: &[f64],
    u_min: f64,
    u_max: f64,
) -> Result<ClosedLoopLog, PlantError> {
    if u_min.partial_cmp(&u_max) != Some(std::cmp::Ordering::Less)
        || !u_min.is_finite()
        || !u_max.is_finite()
    {
        return Err(PlantError::InvalidLimits { u_min, u_max });
    }
    if reference.is_empty() {
        return Err(PlantError::Empty {
            what: "the reference",
        });
    }
    let ts = plant.sample_time();
    if let Some((k, &value)) = reference.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(PlantError::InvalidExperiment {
            field: "reference",
            value,
            reason: if k == 0 {
                "the first sample is not finite"
            } else {
                "a sample is not finite"
            },
        });
    }
    plant.reset();
    controller.reset();
    let n = reference.len();
    let mut log = ClosedLoopLog {
        t: Vec::with_capacity(n),
        r: Vec::with_capacity(n),
        y: Vec::with_capacity(n),
        u: Vec::with_capacity(n),
        u_sat: Vec::with_capacity(n),
    };
    let mut u_sat_previous = 0.0;
    for (k, &r) in reference.iter().enumerate() {
        let y = plant.measure();
        let u = controller.step(r, y, u_sat_previous);
        if !u.is_finite() {
            return Err(PlantError::NonFiniteControl { index: k, value: u });
        }
        let u_sat = u.clamp(u_min, u_max);
        plant.advance(u_sat)?;
        log.t.push(k as f64 * ts);
        log.r.push(r);
        log.y.push(y);
        log.u.push(u);
        log.u_sat.push(u_sat);
        u_sat_previous = u_sat;
    }
    Ok(log)
}

/// Step-response figures of a closed-loop log. Times are measured from the
/// step; `None` where the response never meets the criterion.
#[derive(Debug, Clone, PartialEq)]
pub struct StepMetrics {
    /// Largest excursion beyond the step amplitude, in % of it (0 if none).
    pub overshoot_percent: f64,
    /// Time from 10 % to 90 % of the amplitude (s), interpolated between
    /// samples.
    pub rise_time: Option<f64>,
    /// Time after which the output stays within ±2 % of the amplitude (s);
    /// `None` unless it stays there for at least the last tenth of the
    /// record after the step.
    pub settling_time: Option<f64>,
    /// Amplitude minus the mean output over the evaluation window.
    pub steady_state_error: f64,
    /// Peak-to-peak output over the evaluation window.
    pub ripple_amplitude: f64,
    /// Start time of the evaluation window (s): the last fifth of the
    /// record after the step, or the settling instant if that is later.
    pub window_start: f64,
}

/// Step metrics for a step of `amplitude` (from 0) at `t_step`.
pub fn step_metrics(
    log: &ClosedLoopLog,
    amplitude: f64,
    t_step: f64,
) -> Result<StepMetrics, PlantError> {
    step_metrics_in_band(log, amplitude, t_step, 0.02)
}

/// [`step_metrics`] with the settling band ± `band` (a fraction of the
/// amplitude; [`step_metrics`] uses 2 %) instead of ±2 %: for a measured
/// output whose ripple and noise exceed 2 % of a small step.
pub fn step_metrics_in_band(
    log: &ClosedLoopLog,
    amplitude: f64,
    t_step: f64,
    band: f64,
) -> Result<StepMetrics, PlantError> {
    if !(band.is_finite() && band > 0.0) {
        return Err(PlantError::InvalidExperiment {
            field: "settling band",
            value: band,
            reason: "must be finite and positive",
        });
    }
    if !(amplitude.is_finite() && amplitude != 0.0) {
        return Err(PlantError::InvalidExperiment {
            field: "amplitude",
            value: amplitude,
            reason: "must be finite and nonzero",
        });
    }
    let first = log.t.iter().position(|&t| t >= t_step - 1e-12);
    let Some(first) = first else {
        return Err(PlantError::Empty {
            what: "the log after the step time",
        });
    };
    let t = &log.t[first..];
    let z: Vec<f64> = log.y[first..].iter().map(|y| y / amplitude).collect();
    let n = z.len();

    let peak = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let overshoot_percent = 100.0 * (peak - 1.0).max(0.0);

    let crossing = |level: f64, from: usize| -> Option<(usize, f64)> {
        (from..n).find(|&k| z[k] >= level).map(|k| {
            if k == 0 || k == from {
                (k, t[k])
            } else {
                // Linear interpolation between samples k−1 and k.
                let fraction = (level - z[k - 1]) / (z[k] - z[k - 1]);
                (k, t[k - 1] + fraction * (t[k] - t[k - 1]))
            }
        })
    };
    let rise_time =
        crossing(0.1, 0).and_then(|(k10, t10)| crossing(0.9, k10).map(|(_, t90)| t90 - t10));

    // Settled: inside the band from some sample to the end of the record,
    // and for at least a tenth of the record after the step (a response
    // that enters the band only in its last samples has not been seen to
    // settle).
    let last_outside = (0..n).rev().find(|&k| (z[k] - 1.0).abs() > band);
    let settled_from = match last_outside {
        None => Some(0),
        Some(k) if n - (k + 1) >= (n / 10).max(1) => Some(k + 1),
        Some(_) => None,
    };
    let settling_time = settled_from.map(|k| t[k] - t_step);
    let window = settled_from.unwrap_or(0).max(n - (n / 5).max(1));
    let y_window = &log.y[first + window..];
    let mean = y_window.iter().sum::<f64>() / y_window.len() as f64;
    let (lo, hi) = y_window
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &y| {
            (lo.min(y), hi.max(y))
        });
    Ok(StepMetrics {
        overshoot_percent,
        rise_time,
        settling_time,
        steady_state_error: amplitude - mean,
        ripple_amplitude: hi - lo,
        window_start: t[window],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y[k+1] = y\[k\] + u[k]: a discrete integrator, exact to follow by hand.
    struct Integrator {
        y: f64,
        resets: usize,
    }

    impl Plant for Integrator {
        fn reset(&mut self) {
            self.y = 0.0;
            self.resets += 1;
        }
        fn advance(&mut self, u_applied: f64) -> Result<(), PlantError> {
            self.y += u_applied;
            Ok(())
        }
        fn measure(&mut self) -> f64 {
            self.y
        }
        fn sample_time(&self) -> f64 {
            0.5
        }
    }

    /// Records what it is called with and returns a scripted output.
    struct Spy {
        script: Vec<f64>,
        calls: Vec<(f64, f64, f64)>,
        resets: usize,
    }

    impl Controller for Spy {
        fn reset(&mut self) {
            self.calls.clear();
            self.resets += 1;
        }
        fn step(&mut self, r: f64, y: f64, u_applied_previous: f64) -> f64 {
            self.calls.push((r, y, u_applied_previous));
            self.script[self.calls.len() - 1]
        }
    }

    #[test]
    fn the_runner_follows_the_calling_convention() {
        let mut plant = Integrator { y: 7.0, resets: 0 };
        let mut spy = Spy {
            script: vec![0.5, 3.0, -2.0, 0.25],
            calls: vec![],
            resets: 0,
        };
        let reference = [1.0, 2.0, 3.0, 4.0];
        let log = run_closed_loop(&mut plant, &mut spy, &reference, -1.0, 1.0).unwrap();
        assert_eq!((plant.resets, spy.resets), (1, 1));
        assert_eq!(log.t, vec![0.0, 0.5, 1.0, 1.5]);
        assert_eq!(log.u, vec![0.5, 3.0, -2.0, 0.25]);
        assert_eq!(log.u_sat, vec![0.5, 1.0, -1.0, 0.25]);
        // y[k] is the integral of the applied control up to k − 1.
        assert_eq!(log.y, vec![0.0, 0.5, 1.5, 0.5]);
        // At k the controller sees r[k], y[k] and u_sat[k−1] (0 at k = 0).
        let expected: Vec<(f64, f64, f64)> = vec![
            (1.0, 0.0, 0.0),
            (2.0, 0.5, 0.5),
            (3.0, 1.5, 1.0),
            (4.0, 0.5, -1.0),
        ];
        assert_eq!(spy.calls, expected);
    }

    #[test]
    fn bad_limits_references_and_controls_are_errors() {
        let mut plant = Integrator { y: 0.0, resets: 0 };
        let mut spy = Spy {
            script: vec![f64::NAN],
            calls: vec![],
            resets: 0,
        };
        assert!(matches!(
            run_closed_loop(&mut plant, &mut spy, &[1.0], 1.0, -1.0),
            Err(PlantError::InvalidLimits { .. })
        ));
        assert!(matches!(
            run_closed_loop(&mut plant, &mut spy, &[1.0], f64::NAN, 1.0),
            Err(PlantError::InvalidLimits { .. })
        ));
        assert!(matches!(
            run_closed_loop(&mut plant, &mut spy, &[], -1.0, 1.0),
            Err(PlantError::Empty { .. })
        ));
        assert!(matches!(
            run_closed_loop(&mut plant, &mut spy, &[f64::INFINITY], -1.0, 1.0),
            Err(PlantError::InvalidExperiment { .. })
        ));
        assert!(matches!(
            run_closed_loop(&mut plant, &mut spy, &[1.0], -1.0, 1.0),
            Err(PlantError::NonFiniteControl { index: 0, .. })
        ));
    }

    fn log_of(t: &[f64], y: &[f64], amplitude: f64) -> ClosedLoopLog {
        ClosedLoopLog {
            t: t.to_vec(),
            r: vec![amplitude; t.len()],
            y: y.to_vec(),
            u: vec![0.0; t.len()],
            u_sat: vec![0.0; t.len()],
        }
    }

    #[test]
    fn first_order_step_metrics_match_the_closed_forms() {
        // y = A(1 − e^{−t/τ}): 10–90 % rise τ·ln 9, 2 % settling τ·ln 50,
        // no overshoot.
        let (tau, amplitude, dt) = (0.2, 2.5, 1e-4);
        let t: Vec<f64> = (0..30_000).map(|k| k as f64 * dt).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| amplitude * (1.0 - (-t / tau).exp()))
            .collect();
        let m = step_metrics(&log_of(&t, &y, amplitude), amplitude, 0.0).unwrap();
        assert_eq!(m.overshoot_percent, 0.0);
        assert!((m.rise_time.unwrap() - tau * 9f64.ln()).abs() < 1e-6);
        assert!((m.settling_time.unwrap() - tau * 50f64.ln()).abs() <= dt);
        assert!(m.steady_state_error.abs() < 1e-4 * amplitude);
    }

    #[test]
    fn second_order_overshoot_matches_the_closed_form() {
        // Underdamped y = A(1 − e^{−ζωt}(cos ω_d t + ζ/√(1−ζ²) sin ω_d t)):
        // overshoot 100·exp(−πζ/√(1−ζ²)) %; a negative step as well.
        let (zeta, w, dt) = (0.3, 20.0, 1e-5);
        let wd = w * (1.0f64 - zeta * zeta).sqrt();
        for amplitude in [1.0, -0.5] {
            let t: Vec<f64> = (0..200_000).map(|k| k as f64 * dt).collect();
            let y: Vec<f64> = t
                .iter()
                .map(|&t| {
                    amplitude
                        * (1.0
                            - (-zeta * w * t).exp()
                                * ((wd * t).cos()
                                    + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()))
                })
                .collect();
            let m = step_metrics(&log_of(&t, &y, amplitude), amplitude, 0.0).unwrap();
            let expected =
                100.0 * (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
            assert!(
                (m.overshoot_percent - expected).abs() < 1e-3,
                "{} vs {expected}",
                m.overshoot_percent
            );
            assert!(m.settling_time.is_some());
        }
    }

    #[test]
    fn a_response_that_never_settles_reports_none_and_its_final_ripple() {
        // A sustained oscillation of ±10 % about the target.
        let t: Vec<f64> = (0..1000).map(|k| k as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|t| 1.0 + 0.1 * (10.0 * t).sin()).collect();
        let m = step_metrics(&log_of(&t, &y, 1.0), 1.0, 0.0).unwrap();
        assert_eq!(m.settling_time, None);
        assert!(
            (m.ripple_amplitude - 0.2).abs() < 0.01,
            "{}",
            m.ripple_amplitude
        );
        assert!(step_metrics(&log_of(&t, &y, 1.0), 0.0, 0.0).is_err());
        assert!(step_metrics(&log_of(&t, &y, 1.0), 1.0, 100.0).is_err());
    }
}
