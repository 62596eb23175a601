//! Physics tests of the spool-valve plant: each checks a law or a design
//! property against a truth computed independently of the simulation
//! (a force balance, the continuity equation, a spectrum, a symmetry, RK4's
//! stability polynomial), never against numbers the simulation produced.

use nalgebra::{Matrix6, linalg::Schur};
use num_complex::Complex64;

use super::model::{Model, STATES};
use super::*;
use crate::actuator::DeadbandCompensation;
use crate::dataset::Dataset;

fn quiet() -> SimulationOptions {
    SimulationOptions {
        noise_std_mm: 0.0,
        ..SimulationOptions::default()
    }
}

fn valve() -> SpoolValve {
    SpoolValve::new(SpoolValveParams::default(), quiet()).unwrap()
}

/// The noise-free options with the RK4 reference: for the tests that read
/// the trajectory between samples on its fine, equal substeps (quadratures
/// of flows and spectra) or that check RK4 itself.
fn quiet_reference() -> SimulationOptions {
    SimulationOptions {
        integrator: Integrator::Rk4Reference,
        ..quiet()
    }
}

fn reference_valve() -> SpoolValve {
    SpoolValve::new(SpoolValveParams::default(), quiet_reference()).unwrap()
}

/// Holds `u` for `seconds` (whole samples).
fn hold(valve: &mut SpoolValve, u: f64, seconds: f64) {
    let samples = (seconds / valve.options().ts).round() as usize;
    for _ in 0..samples {
        valve.advance(u).unwrap();
    }
}

#[test]
fn positive_duty_moves_the_spool_right_and_negative_duty_moves_it_left() {
    let mut right = valve();
    let mut left = valve();
    for k in 0..40 {
        // A duty that varies, so the mirror check covers transients.
        let u = 0.3 + 0.4 * (0.2 * k as f64).sin().abs();
        right.advance(u).unwrap();
        left.advance(-u).unwrap();
        let (r, l) = (right.state(), left.state());
        // The circuit is mirror symmetric: u → −u swaps chambers A and B and
        // must give x → −x.
        assert!(
            (r.position + l.position).abs() <= 1e-12,
            "k = {k}: {} vs {}",
            r.position,
            l.position
        );
        assert!((r.pressure_a - l.pressure_b).abs() <= 1e-6);
    }
    assert!(right.state().position > 1e-3, "{}", right.state().position);
    assert!(right.state().pressure_a > right.state().pressure_b);
}

#[test]
fn with_all_coils_off_the_spring_and_the_vented_chambers_return_the_spool_to_neutral() {
    let p = SpoolValveParams::default();
    let centring_band = p.spring_preload / p.centring_contact_stiffness;
    for u in [1.0, -1.0] {
        let mut v = valve();
        hold(&mut v, u, 0.3);
        assert!(v.state().position.abs() > 0.9 * p.stroke);
        hold(&mut v, 0.0, 1.0);
        let s = v.state();
        // Inside the band where the preloaded retainers rest on the housing.
        assert!(s.position.abs() <= centring_band, "x = {} m", s.position);
        assert!(s.velocity.abs() < 1e-5, "v = {}", s.velocity);
        // Fail-safe: both chambers vented to tank, supply valves shut.
        for pressure in [s.pressure_a, s.pressure_b] {
            assert!(
                (pressure - p.tank_pressure).abs() < 1e2,
                "p = {pressure} Pa"
            );
        }
        let open = s.openings();
        assert!(open.supply_to_a < 1e-12 && open.supply_to_b < 1e-12);
    }
}

#[test]
fn full_duty_holds_the_spool_on_its_end_stop_with_the_contact_force_balance() {
    let p = SpoolValveParams::default();
    let mut v = valve();
    let mut farthest: f64 = 0.0;
    for _ in 0..60 {
        v.advance_traced(1.0, &mut |_, s, _| farthest = farthest.max(s.position))
            .unwrap();
    }
    let s = v.state();
    // At rest on the stop: chamber A at supply pressure (its tank valve is
    // shut), B vented, so the static balance on the contact is
    // A·(p_S − p_T) = F_0 + k(s + δ − x_c) + F_flow(s + δ) + k_s δ.
    let area = p.spool_area();
    let centring_band = p.spring_preload / p.centring_contact_stiffness;
    let flow_rate = p.metering_edges
        * 2.0
        * p.discharge_coefficient
        * p.metering_area_gradient
        * p.metering_pressure_drop
        * p.jet_angle.cos();
    let push = area * (p.supply_pressure - p.tank_pressure)
        - p.spring_preload
        - p.spring_rate * (p.stroke - centring_band)
        - flow_rate * (p.stroke - p.metering_overlap);
    let penetration = push / (p.end_stop_stiffness + p.spring_rate + flow_rate);
    assert!(penetration > 0.0, "the defaults must reach the stop");
    let simulated = s.position - p.stroke;
    assert!(
        (simulated - penetration).abs() <= 1e-3 * penetration,
        "penetration {simulated} m, force balance {penetration} m"
    );
    assert!(s.velocity.abs() < 1e-6);
    // The impact does not drive the spool far into the stop.
    assert!(farthest - p.stroke < 10.0 * penetration, "peak {farthest}");
}

#[test]
fn a_constant_duty_settles_to_a_position_that_grows_monotonically_with_the_duty() {
    let p = SpoolValveParams::default();
    let duties: Vec<f64> = (0..=20).map(|i| 0.05 * i as f64).collect();
    let settled = static_characteristic(&p, &quiet(), &duties, 2.0).unwrap();
    let later = static_characteristic(&p, &quiet(), &duties, 3.0).unwrap();
    for k in 0..duties.len() {
        // Steady: one more second changes the mean position by < 2 µm.
        assert!(
            (settled[k] - later[k]).abs() < 2e-3,
            "duty {}: {} mm then {} mm",
            duties[k],
            settled[k],
            later[k]
        );
        if k > 0 {
            assert!(
                settled[k] > settled[k - 1],
                "duty {} gives {} mm, not above {} mm",
                duties[k],
                settled[k],
                settled[k - 1]
            );
        }
    }
    // From neutral at zero duty to the end stop at full duty.
    assert!(settled[0].abs() < 1e-9);
    assert!((settled[20] - 1e3 * p.stroke).abs() < 0.01);
}

/// Amplitude of the Fourier component at `frequency` of a trajectory
/// sampled at non-uniform times, by the trapezoidal rule over its span.
fn fourier_amplitude(t: &[f64], x: &[f64], frequency: f64) -> f64 {
    let w = std::f64::consts::TAU * frequency;
    let mut sum = Complex64::new(0.0, 0.0);
    for k in 1..t.len() {
        let a = x[k - 1] * Complex64::from_polar(1.0, -w * t[k - 1]);
        let b = x[k] * Complex64::from_polar(1.0, -w * t[k]);
        sum += 0.5 * (t[k] - t[k - 1]) * (a + b);
    }
    2.0 * sum.norm() / (t[t.len() - 1] - t[0])
}

#[test]
fn small_duty_shows_the_switching_ripple_at_the_carrier_frequency() {
    for carrier in [100.0, 150.0] {
        let params = SpoolValveParams {
            pwm_frequency: carrier,
            ..SpoolValveParams::default()
        };
        let mut v = SpoolValve::new(params, quiet_reference()).unwrap();
        let duty = 0.2;
        hold(&mut v, duty, 2.0);
        let (mut t, mut x) = (vec![], vec![]);
        // 1 s holds a whole number of cycles of every frequency tested below
        // for both carriers, so the bins do not leak into each other.
        for _ in 0..100 {
            v.advance_traced(duty, &mut |time, s, _| {
                t.push(time);
                x.push(s.position);
            })
            .unwrap();
        }
        // Remove the mean and any slow creep (least-squares line), so that
        // only the periodic motion is left.
        let n = t.len() as f64;
        let (tm, xm) = (t.iter().sum::<f64>() / n, x.iter().sum::<f64>() / n);
        let slope = t
            .iter()
            .zip(&x)
            .map(|(t, x)| (t - tm) * (x - xm))
            .sum::<f64>()
            / t.iter().map(|t| (t - tm) * (t - tm)).sum::<f64>();
        let ac: Vec<f64> = t
            .iter()
            .zip(&x)
            .map(|(t, x)| x - xm - slope * (t - tm))
            .collect();
        let fundamental = fourier_amplitude(&t, &ac, carrier);
        assert!(
            fundamental > 5e-6,
            "carrier {carrier} Hz: ripple {fundamental} m"
        );
        for harmonic in 2..=5 {
            let h = fourier_amplitude(&t, &ac, harmonic as f64 * carrier);
            assert!(
                h < fundamental,
                "carrier {carrier} Hz: harmonic {harmonic} has {h} m"
            );
        }
        // Steady periodic motion: no energy between the harmonics.
        for off in [0.3, 0.5, 1.5, 2.5] {
            let a = fourier_amplitude(&t, &ac, off * carrier);
            assert!(
                a < 0.01 * fundamental,
                "carrier {carrier} Hz: {off}·f has {a} m, fundamental {fundamental} m"
            );
        }
    }
}

#[test]
fn oil_balance_of_each_chamber_holds_over_a_cycle() {
    // Continuity of a control volume [Mer67] ch. 2: between any two times
    // ∫(Q_in − Q_out) dt + V_cav = ΔV + ∫ V/β dp. Both integrals are taken
    // here by the trapezoidal rule over the RK4 substeps, from the valve
    // flows and the volume law, independently of the pressure equation.
    let p = SpoolValveParams::default();
    let model = Model::new(&p);
    let mut v = reference_valve();
    let area = p.spool_area();
    let neutral = p.dead_volume + area * p.stroke;
    let volumes = |x: f64| [neutral + area * x, neutral - area * x];
    let net = |f: &ChamberFlows| [f.net_a(), f.net_b()];
    let pressures = |s: &ValveState| [s.pressure_a, s.pressure_b];
    // Per chamber: ∫Q dt, ∫V/β dp, ∫|Q| dt (the scale of the balance).
    let mut flow = [0.0; 2];
    let mut compression = [0.0; 2];
    let mut magnitude = [0.0; 2];
    let first = *v.state();
    let mut previous = (0.0, first, model.flows(&first));
    let balance =
        |flow: &[f64; 2], compression: &[f64; 2], cavitated: [f64; 2], x: f64, c: usize| {
            let stored = compression[c] + volumes(x)[c] - volumes(first.position)[c];
            (flow[c] + cavitated[c], stored)
        };
    let commands = [(0.6, 0.2), (-0.5, 0.25), (0.3, 0.15), (0.0, 0.6)];
    for (step, (u, seconds)) in commands.into_iter().enumerate() {
        for _ in 0..(seconds / 0.01_f64).round() as usize {
            v.advance_traced(u, &mut |t, s, _| {
                let flows = model.flows(s);
                let (t0, s0, f0) = previous;
                let (q0, q1) = (net(&f0), net(&flows));
                let (v0, v1) = (volumes(s0.position), volumes(s.position));
                let (p0, p1) = (pressures(&s0), pressures(s));
                for c in 0..2 {
                    flow[c] += 0.5 * (t - t0) * (q0[c] + q1[c]);
                    magnitude[c] += 0.5 * (t - t0) * (q0[c].abs() + q1[c].abs());
                    compression[c] += 0.5 * (v0[c] + v1[c]) / p.bulk_modulus * (p1[c] - p0[c]);
                }
                previous = (t, *s, flows);
            })
            .unwrap();
        }
        let x = v.state().position;
        if step == 0 {
            // Far from neutral: an open interval, where ΔV ≠ 0 matters.
            assert!(x.abs() > 0.3 * p.stroke);
        }
        for (c, scale) in magnitude.iter().enumerate() {
            let (supplied, stored) = balance(&flow, &compression, v.cavitated_volume(), x, c);
            assert!(
                (supplied - stored).abs() <= 1e-4 * scale,
                "after command {step}, chamber {c}: supplied {supplied} m³, stored {stored} m³ (scale {scale} m³)"
            );
        }
    }
    // The whole cycle ends at rest in neutral, and it made a chamber cavitate,
    // so the released volume is part of what was checked.
    assert!(v.state().position.abs() < 1e-4);
    let cavitated = v.cavitated_volume();
    assert!(
        cavitated[0] + cavitated[1] > 1e-3 * (magnitude[0] + magnitude[1]),
        "{cavitated:?}"
    );
}

#[test]
fn halving_the_substep_changes_a_2_s_response_by_less_than_a_micrometre() {
    let cfg = ExperimentConfig {
        duration: 2.0,
        ..ExperimentConfig::default()
    };
    let u = chirp_with_noise(&cfg, 0.01, 3).unwrap();
    let response = |substep: f64| {
        let options = SimulationOptions {
            substep,
            ..quiet_reference()
        };
        let mut v = SpoolValve::new(SpoolValveParams::default(), options).unwrap();
        simulate_open_loop(&mut v, &u).unwrap().y
    };
    let h = SimulationOptions::default().substep;
    let coarse = response(h);
    let fine = response(0.5 * h);
    let worst = coarse
        .iter()
        .zip(&fine)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let excursion = fine.iter().fold(0.0f64, |m, y| m.max(y.abs()));
    assert!(
        excursion > 1.0,
        "the test input must move the spool (peak {excursion} mm)"
    );
    // 1 µm: a fifth of the default sensor noise.
    assert!(worst < 1e-3, "halving the substep changed y by {worst} mm");
}

/// Central-difference Jacobian of the right-hand side, in scaled
/// coordinates X = S·Z so that the entries are of comparable size (the
/// eigenvalues do not depend on the scaling).
fn scaled_jacobian(model: &Model, x: &[f64; STATES], coils: Coils) -> Matrix6<f64> {
    let scale = [1e-3, 1e-1, 1e6, 1e6, 1.0, 1.0];
    let mut j = Matrix6::zeros();
    for c in 0..STATES {
        let step = 1e-6 * scale[c];
        let (mut plus, mut minus) = (*x, *x);
        plus[c] += step;
        minus[c] -= step;
        let (fp, fm) = (
            model.derivative(&plus, coils),
            model.derivative(&minus, coils),
        );
        for r in 0..STATES {
            j[(r, c)] = (fp[r] - fm[r]) / (2.0 * step) * scale[c] / scale[r];
        }
    }
    j
}

#[test]
fn the_linearised_modes_lie_inside_the_rk4_stability_region_at_the_default_substep() {
    // RK4 applied to y' = λy multiplies y by the stability polynomial
    // R(z) = 1 + z + z²/2 + z³/6 + z⁴/24, z = hλ ([HNW96] §IV.2); the step
    // is stable for a mode when |R(z)| ≤ 1. States are taken along a run that
    // visits neutral, mid-stroke, both end stops and cavitating chambers.
    let p = SpoolValveParams::default();
    let limit = SpoolValve::stable_substep_limit(&p);
    let mut v = reference_valve();
    let h = v.substep();
    assert_eq!(
        h,
        SimulationOptions::default().substep,
        "the default must be inside the limit"
    );
    let model = v.model().clone();
    let mut states = vec![];
    let mut stride = 0;
    for (u, seconds) in [(0.5, 0.2), (1.0, 0.2), (-1.0, 0.3), (0.0, 0.3), (0.3, 0.2)] {
        for _ in 0..(seconds / 0.01_f64).round() as usize {
            v.advance_traced(u, &mut |_, s, coils| {
                stride += 1;
                if stride % 7 == 0 {
                    states.push((s.to_array(), coils));
                }
            })
            .unwrap();
        }
    }
    assert!(states.len() > 100);
    let mut fastest: f64 = 0.0;
    for (x, coils) in &states {
        let j = scaled_jacobian(&model, x, *coils);
        let schur = Schur::try_new(j, 1e-12, 10_000).expect("Schur form of a 6×6 Jacobian");
        for lambda in schur.complex_eigenvalues().iter() {
            fastest = fastest.max(lambda.norm());
            let z = *lambda * h;
            let r = 1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0;
            assert!(
                r.norm() <= 1.0 + 1e-9,
                "λ = {lambda} at {x:?}: |R(hλ)| = {}",
                r.norm()
            );
            // The estimate behind `stable_substep_limit` bounds every mode.
            assert!(
                lambda.norm() * limit <= 2.7,
                "λ = {lambda} exceeds the bound"
            );
        }
    }
    // The hydraulic mode is there and is as stiff as the issue says.
    assert!(fastest > 1e4, "fastest mode {fastest} rad/s");
}

#[test]
fn a_substep_outside_the_stability_region_is_shortened_and_bad_options_are_rejected() {
    let p = SpoolValveParams::default();
    let limit = SpoolValve::stable_substep_limit(&p);
    let options = SimulationOptions {
        substep: 1e-3,
        ..quiet_reference()
    };
    let mut long = SpoolValve::new(p.clone(), options).unwrap();
    assert_eq!(long.substep(), limit);
    hold(&mut long, 1.0, 0.3);
    assert!(long.state().position.is_finite() && long.state().position > 0.9 * p.stroke);
    let options = SimulationOptions {
        ts: f64::NAN,
        ..SimulationOptions::default()
    };
    match SpoolValve::new(SpoolValveParams::default(), options) {
        Err(PlantError::InvalidOption { field, .. }) => assert_eq!(field, "ts"),
        other => panic!("{other:?}"),
    }
    let options = SimulationOptions {
        substep: 0.02,
        ..SimulationOptions::default()
    };
    assert!(matches!(
        SpoolValve::new(SpoolValveParams::default(), options),
        Err(PlantError::InvalidOption {
            field: "substep",
            ..
        })
    ));
    let bad = SpoolValveParams {
        moving_mass: -0.12,
        ..SpoolValveParams::default()
    };
    let message = SpoolValve::new(bad, quiet()).unwrap_err().to_string();
    assert!(message.contains("moving_mass"), "{message}");
}

#[test]
fn open_loop_simulation_saturates_the_input_and_rejects_nan() {
    let mut v = valve();
    let data = simulate_open_loop(&mut v, &[2.0, -3.0, 0.5]).unwrap();
    assert_eq!(data.u, vec![1.0, -1.0, 0.5]);
    // y[k] is measured before u[k] acts.
    assert_eq!(data.y[0], 0.0);
    let mut v = valve();
    assert!(matches!(
        simulate_open_loop(&mut v, &[0.1, f64::NAN]),
        Err(PlantError::NonFiniteInput { .. })
    ));
    let mut v = valve();
    assert!(matches!(
        v.advance(f64::INFINITY),
        Err(PlantError::NonFiniteInput { .. })
    ));
}

#[test]
fn identification_data_are_reproducible_with_independent_noise_and_round_trip_through_csv() {
    let cfg = ExperimentConfig {
        duration: 20.0,
        ..ExperimentConfig::default()
    };
    let p = SpoolValveParams::default();
    let noisy = SimulationOptions::default();
    let (est, val) =
        identification_experiment(&p, &noisy, &cfg, &DeadbandCompensation::default()).unwrap();
    let (est_again, val_again) =
        identification_experiment(&p, &noisy, &cfg, &DeadbandCompensation::default()).unwrap();
    assert_eq!(est, est_again);
    assert_eq!(val, val_again);
    assert_ne!(est.u, val.u, "validation needs its own η");
    assert_eq!(est.ts, 0.01);
    // Open loop, the sensor noise does not act on the plant, so the noisy
    // record minus the noise-free one is the noise itself.
    let (est_clean, val_clean) =
        identification_experiment(&p, &quiet(), &cfg, &DeadbandCompensation::default()).unwrap();
    let noise = |a: &Dataset, b: &Dataset| {
        a.y.iter()
            .zip(&b.y)
            .map(|(x, y)| x - y)
            .collect::<Vec<f64>>()
    };
    let (n_est, n_val) = (noise(&est, &est_clean), noise(&val, &val_clean));
    let n = n_est.len() as f64;
    let std = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    for e in [&n_est, &n_val] {
        // The sample std of N normal draws has a relative spread 1/√(2N).
        assert!((std(e) / noisy.noise_std_mm - 1.0).abs() < 5.0 / (2.0 * n).sqrt());
    }
    let correlation =
        n_est.iter().zip(&n_val).map(|(a, b)| a * b).sum::<f64>() / (n * std(&n_est) * std(&n_val));
    assert!(
        correlation.abs() < 4.0 / n.sqrt(),
        "noise correlation {correlation}"
    );

    let mut csv = Vec::new();
    est.write_csv(&mut csv).unwrap();
    let back = Dataset::read_csv(csv.as_slice(), "estimation.csv").unwrap();
    assert_eq!(back.u, est.u);
    assert_eq!(back.y, est.y);
    assert!((back.ts - est.ts).abs() < 1e-12);
}

/// A discrete PI controller written for this test only:
/// u\[k\] = K_p e\[k\] + I\[k\], I[k+1] = I\[k\] + K_i·Ts·e\[k\], with the integrator
/// clamped to the duty range.
struct TestPi {
    kp: f64,
    ki: f64,
    ts: f64,
    integral: f64,
}

impl Controller for TestPi {
    fn reset(&mut self) {
        self.integral = 0.0;
    }
    fn step(&mut self, r: f64, y: f64, _u_applied_previous: f64) -> f64 {
        let e = r - y;
        let u = self.kp * e + self.integral;
        self.integral = (self.integral + self.ki * self.ts * e).clamp(-1.0, 1.0);
        u
    }
}

#[test]
fn a_proportional_integral_loop_settles_on_a_step() {
    let mut plant =
        SpoolValve::new(SpoolValveParams::default(), SimulationOptions::default()).unwrap();
    let mut pi = TestPi {
        kp: 0.2,
        ki: 2.0,
        ts: 0.01,
        integral: 0.0,
    };
    let amplitude = 1.5;
    let reference = step_reference(amplitude, 0.1, 3.0, 0.01).unwrap();
    let log = run_closed_loop(&mut plant, &mut pi, &reference, -1.0, 1.0).unwrap();
    let m = step_metrics(&log, amplitude, 0.1).unwrap();
    let settling = m.settling_time.expect("the loop settles");
    assert!(settling < 1.5, "{m:?}");
    assert!(m.steady_state_error.abs() < 0.01, "{m:?}");
    assert!(m.overshoot_percent < 20.0, "{m:?}");
    // The integrator holds a duty beyond the dead band of the preload and
    // short of the one that reaches the end stop.
    let duty = log.u_sat[log.u_sat.len() - 1];
    let p = SpoolValveParams::default();
    let band = static_characteristic(&p, &quiet(), &[duty - 0.1, duty + 0.1], 2.0).unwrap();
    assert!(
        band[0] < amplitude && amplitude < band[1],
        "duty {duty}: {band:?}"
    );
}

/// The sweep's envelope: full amplitude before the taper, falling as a
/// raised cosine to zero at the end of the record (checked on the
/// noise-free chirp against the closed form of the envelope at the local
/// peaks of |u|).
#[test]
fn the_sweep_is_tapered_over_the_end_of_the_record() {
    let cfg = ExperimentConfig {
        duration: 20.0,
        noise_std: 0.0,
        end_taper: 0.25,
        amplitude: 1.0,
        uncertainty_amplitudes: vec![],
        ..ExperimentConfig::default()
    };
    let u = chirp_with_noise(&cfg, 0.01, 1).unwrap();
    let n = u.len();
    let envelope = |tau: f64| {
        if tau > 0.75 {
            0.5 + 0.5 * (std::f64::consts::PI * (tau - 0.75) / 0.25).cos()
        } else {
            1.0
        }
    };
    let mut checked = 0;
    for k in 1..n - 1 {
        let tau = k as f64 / n as f64;
        if u[k].abs() >= u[k - 1].abs() && u[k].abs() >= u[k + 1].abs() && u[k].abs() > 0.05 {
            // A sampled peak lies within one sample's phase of the true
            // one: at 12 Hz and 100 Hz sampling, within cos(0.38) = 0.93.
            assert!(u[k].abs() <= envelope(tau) + 1e-12, "k = {k}");
            assert!(
                u[k].abs() >= 0.9 * envelope(tau),
                "k = {k}: {} vs {}",
                u[k],
                envelope(tau)
            );
            checked += 1;
        }
    }
    assert!(checked > 100);
    assert!(u[n - 1].abs() < 1e-3);
    let untapered = chirp_with_noise(
        &ExperimentConfig {
            end_taper: 0.0,
            ..cfg.clone()
        },
        0.01,
        1,
    )
    .unwrap();
    assert!(untapered[n - 30..].iter().any(|v| v.abs() > 0.9));
}

/// The uncertainty records: one per relative amplitude, scaled, each with
/// its own η, and the experiment's input is the controller's command: the
/// valve receives comp(u).
#[test]
fn the_uncertainty_records_scale_the_sweep_and_drive_the_valve_through_the_map() {
    let cfg = ExperimentConfig {
        duration: 4.0,
        uncertainty_amplitudes: vec![1.0, 0.6],
        ..ExperimentConfig::default()
    };
    let map = DeadbandCompensation {
        deadband: 0.17,
        ramp: 0.02,
    };
    let p = SpoolValveParams::default();
    let records = uncertainty_experiment(&p, &quiet(), &cfg, &map).unwrap();
    assert_eq!(records.len(), 2);
    let peak = |d: &Dataset| d.u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!((peak(&records[0].data) - cfg.amplitude).abs() < 1e-12);
    assert!((peak(&records[1].data) - 0.6 * cfg.amplitude).abs() < 1e-12);
    assert_ne!(records[0].data.u, records[1].data.u);
    let (est, _) = identification_experiment(&p, &quiet(), &cfg, &map).unwrap();
    assert_ne!(records[0].data.u, est.u, "a record needs its own η");
    // The same valve driven by comp(u) directly gives the same output.
    let mut valve = SpoolValve::new(p, quiet()).unwrap();
    let direct: Vec<f64> = est.u.iter().map(|&u| map.apply(u)).collect();
    let by_hand = simulate_open_loop(&mut valve, &direct).unwrap();
    assert_eq!(by_hand.y, est.y);
}

/// max |a − b| over two equally long records.
fn largest_difference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The DC gain Σb/Σa of the least-squares ARX(2, 2, 1) model of a record,
/// offsets removed: a downstream figure that identification builds on.
fn arx_dc_gain(data: &Dataset) -> f64 {
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (u0, y0) = (mean(&data.u), mean(&data.y));
    let u: Vec<f64> = data.u.iter().map(|u| u - u0).collect();
    let y: Vec<f64> = data.y.iter().map(|y| y - y0).collect();
    let model = crate::ident::arx::arx(&u, &y, 2, 2, 1).unwrap();
    model.b.iter().sum::<f64>() / model.a.iter().sum::<f64>()
}

// The accuracy of the default (Rosenbrock) integrator against the RK4
// reference, on what the pipeline uses: the identification experiment (at
// `tolerance`) and a closed-loop step (at `closed_loop_tolerance`). Both runs
// draw the same sensor noise, so the outputs differ by the integration
// alone. The bound is a tenth of the sensor noise's standard deviation
// (0.005 mm), so that no figure a user reads can tell the integrators apart.
// Measured: 8e-5 mm on the experiment (of the order of the reference's own
// error: RK4 at half its substep moves the same records by ≈ 4e-5 mm) and
// 2.4e-4 mm in the closed-loop step (1.1e-5 mm between RK4 and RK4 at half
// its substep there).
const INTEGRATOR_BOUND_MM: f64 = 0.1 * 0.005;

#[test]
fn the_default_integrator_matches_the_rk4_reference_on_the_identification_experiment() {
    let p = SpoolValveParams::default();
    let cfg = ExperimentConfig::default();
    let fast = SimulationOptions::default();
    assert_eq!(fast.integrator, Integrator::Rosenbrock);
    let reference = SimulationOptions {
        integrator: Integrator::Rk4Reference,
        ..SimulationOptions::default()
    };
    // Through the default run's dead-band compensation, as the pipeline
    // records it.
    let map = DeadbandCompensation {
        deadband: 0.17,
        ramp: 0.02,
    };
    let (fe, fv) = identification_experiment(&p, &fast, &cfg, &map).unwrap();
    let (re, rv) = identification_experiment(&p, &reference, &cfg, &map).unwrap();
    assert_eq!((fe.u.clone(), fv.u.clone()), (re.u.clone(), rv.u.clone()));
    let worst = largest_difference(&fe.y, &re.y).max(largest_difference(&fv.y, &rv.y));
    let excursion = re.y.iter().fold(0.0f64, |m, y| m.max(y.abs()));
    assert!(
        excursion > 2.0,
        "the chirp must move the spool (peak {excursion} mm)"
    );
    assert!(
        worst < INTEGRATOR_BOUND_MM,
        "max |Δy| = {worst:e} mm between the integrators"
    );
    // The low-frequency gain that identification finds, on either record:
    // the integrators' difference is well inside what the sensor noise
    // alone makes it vary by (a relative 1e-3 here).
    for (f, r) in [(&fe, &re), (&fv, &rv)] {
        let (gf, gr) = (arx_dc_gain(f), arx_dc_gain(r));
        assert!(gr > 1.0, "DC gain {gr} mm per unit duty");
        assert!(
            ((gf - gr) / gr).abs() < 1e-4,
            "ARX DC gain {gf} (Rosenbrock) vs {gr} (RK4)"
        );
    }
}

#[test]
fn the_default_integrator_matches_the_rk4_reference_in_closed_loop() {
    // At the closed-loop tolerance, as every closed-loop run on the valve
    // is simulated (the RK4 reference ignores it).
    let run = |integrator| {
        let options = SimulationOptions {
            integrator,
            ..SimulationOptions::default()
        }
        .closed_loop();
        let mut plant = SpoolValve::new(SpoolValveParams::default(), options).unwrap();
        let mut pi = TestPi {
            kp: 0.2,
            ki: 2.0,
            ts: 0.01,
            integral: 0.0,
        };
        let reference = step_reference(1.5, 0.1, 2.0, 0.01).unwrap();
        run_closed_loop(&mut plant, &mut pi, &reference, -1.0, 1.0).unwrap()
    };
    let fast = run(Integrator::Rosenbrock);
    let reference = run(Integrator::Rk4Reference);
    let worst = largest_difference(&fast.y, &reference.y);
    assert!(
        worst < INTEGRATOR_BOUND_MM,
        "closed loop: max |Δy| = {worst:e} mm"
    );
    let (mf, mr) = (
        step_metrics(&fast, 1.5, 0.1).unwrap(),
        step_metrics(&reference, 1.5, 0.1).unwrap(),
    );
    assert!(
        (mf.overshoot_percent - mr.overshoot_percent).abs() < 0.1,
        "{mf:?} vs {mr:?}"
    );
    assert!((mf.rise_time.unwrap() - mr.rise_time.unwrap()).abs() < 1e-3);
    assert!((mf.steady_state_error - mr.steady_state_error).abs() < INTEGRATOR_BOUND_MM);
}

#[test]
fn the_rosenbrock_integrator_is_deterministic_and_restarts_exactly_on_reset() {
    let cfg = ExperimentConfig {
        duration: 3.0,
        ..ExperimentConfig::default()
    };
    let u = chirp_with_noise(&cfg, 0.01, 5).unwrap();
    let mut v = valve();
    let first = simulate_open_loop(&mut v, &u).unwrap();
    let steps = v.step_counts();
    assert!(steps.accepted > 0);
    v.reset();
    assert_eq!(v.step_counts(), StepCounts::default());
    let again = simulate_open_loop(&mut v, &u).unwrap();
    let fresh = simulate_open_loop(&mut valve(), &u).unwrap();
    // Bit for bit, including the step sequence.
    assert_eq!(first, again);
    assert_eq!(first, fresh);
    assert_eq!(v.step_counts(), steps);
    // On threads: each valve owns its whole state.
    let threads: Vec<Dataset> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..2)
            .map(|_| scope.spawn(|| simulate_open_loop(&mut valve(), &u).unwrap()))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for data in threads {
        assert_eq!(data, first);
    }
}

#[test]
fn the_rosenbrock_integrator_takes_far_fewer_steps_than_the_stable_rk4_substep() {
    // At a constant mid duty, the hardest steady case (PWM edges every 5 ms,
    // a cavitating chamber, the hydraulic ringing they excite).
    let mut fast = valve();
    hold(&mut fast, 0.5, 1.0);
    let mut reference = reference_valve();
    hold(&mut reference, 0.5, 1.0);
    let (f, r) = (fast.step_counts(), reference.step_counts());
    assert!(r.accepted >= 100 * 200, "{r:?}");
    assert!(
        2 * (f.accepted + f.rejected) < r.accepted,
        "Rosenbrock {f:?}, RK4 {r:?}"
    );
    let dx = (fast.state().position - reference.state().position).abs();
    assert!(dx * 1e3 < INTEGRATOR_BOUND_MM, "Δx = {dx:e} m");
}

#[test]
fn the_integrator_and_tolerance_keys_are_checked() {
    let parsed: SimulationOptions = toml::from_str(
        "integrator = \"rk4_reference\"\ntolerance = 1e-7\nclosed_loop_tolerance = 2e-6\n",
    )
    .unwrap();
    assert_eq!(parsed.integrator, Integrator::Rk4Reference);
    assert_eq!(parsed.tolerance, 1e-7);
    assert_eq!(parsed.closed_loop_tolerance, 2e-6);
    assert!(toml::from_str::<SimulationOptions>("integrator = \"euler\"\n").is_err());
    for bad in [0.0, -1e-6, 0.1, f64::NAN] {
        let open_loop = SimulationOptions {
            tolerance: bad,
            ..SimulationOptions::default()
        };
        let closed_loop = SimulationOptions {
            closed_loop_tolerance: bad,
            ..SimulationOptions::default()
        };
        for (options, key) in [
            (open_loop, "tolerance"),
            (closed_loop, "closed_loop_tolerance"),
        ] {
            match options.validate() {
                Err(PlantError::InvalidOption { field, .. }) => assert_eq!(field, key),
                other => panic!("{key} {bad}: {other:?}"),
            }
        }
    }
}

#[test]
fn the_closed_loop_options_change_the_tolerance_alone() {
    let options = SimulationOptions {
        seed: 9,
        pwm_phase: 0.25,
        ..SimulationOptions::default()
    };
    let closed = options.closed_loop();
    assert_eq!(closed.tolerance, options.closed_loop_tolerance);
    assert_ne!(closed.tolerance, options.tolerance);
    assert_eq!(
        SimulationOptions {
            tolerance: options.tolerance,
            ..closed.clone()
        },
        options
    );
    assert_eq!(closed.closed_loop(), closed);
}

#[test]
fn the_jacobian_matches_central_differences_along_a_run() {
    // The model's analytic Jacobian against central differences of its own
    // right-hand side (with the floor in the equations, as the Rosenbrock
    // integrator uses it), at states through neutral, the end stops, PWM
    // switching and cavitation; the iteration matrix it factors solves its
    // systems to rounding.
    let p = SpoolValveParams::default();
    let model = Model::new(&p);
    let mut v = reference_valve();
    let mut states = vec![];
    let mut stride = 0;
    for (u, seconds) in [(0.5, 0.2), (1.0, 0.2), (-1.0, 0.3), (0.0, 0.3), (0.3, 0.2)] {
        for _ in 0..(seconds / 0.01_f64).round() as usize {
            v.advance_traced(u, &mut |_, s, coils| {
                stride += 1;
                if stride % 37 == 0 {
                    states.push((s.to_array(), coils));
                }
            })
            .unwrap();
        }
    }
    let scale = [1e-3, 1e-1, 1e6, 1e6, 1.0, 1.0];
    let mut checked = 0;
    for (x, coils) in &states {
        let (f, j) = model.linearise_on_floor(x, *coils);
        assert_eq!(f, model.derivative_on_floor(x, *coils));
        let dense = j.dense();
        for c in 0..STATES {
            let step = 1e-7 * scale[c];
            let (mut plus, mut minus) = (*x, *x);
            plus[c] += step;
            minus[c] -= step;
            // Central differences are only a truth away from the kinks.
            let kink = |y: &[f64; STATES]| {
                let (cav, s, band) = (
                    p.cavitation_pressure,
                    p.stroke,
                    p.spring_preload / p.centring_contact_stiffness,
                );
                let side = |z: f64, edge: f64| (z > edge) as u8;
                [
                    side(y[0].abs(), s),
                    side(y[0].abs(), band),
                    side(y[0].abs(), p.metering_overlap),
                    side(y[2], cav),
                    side(y[3], cav),
                    side(y[4], 0.0) + side(y[4], 1.0),
                    side(y[5], 0.0) + side(y[5], 1.0),
                ]
            };
            let (fp, fm) = (
                model.derivative_on_floor(&plus, *coils),
                model.derivative_on_floor(&minus, *coils),
            );
            if kink(&plus) != kink(&minus) || kink(&plus) != kink(x) {
                continue;
            }
            for r in 0..STATES {
                let numeric = (fp[r] - fm[r]) / (2.0 * step);
                let size = (numeric.abs() + dense[r][c].abs()) * scale[c] / scale[r];
                let error = (numeric - dense[r][c]).abs() * scale[c] / scale[r];
                assert!(
                    error <= 1e-5 * size + 1e-9,
                    "∂f{r}/∂x{c} at {x:?}: analytic {}, numeric {numeric}",
                    dense[r][c]
                );
                checked += 1;
            }
        }
        for g in [1e3, 1e5] {
            let factor = j.factor(g).expect("a positive pivot");
            let rhs = [1e-3, -0.2, 3e5, -1e5, 0.5, -0.25];
            let k = factor.solve(&rhs);
            for r in 0..STATES {
                let back = g * k[r] - (0..STATES).map(|c| dense[r][c] * k[c]).sum::<f64>();
                let size =
                    g * k[r].abs() + (0..STATES).map(|c| (dense[r][c] * k[c]).abs()).sum::<f64>();
                assert!(
                    (back - rhs[r]).abs() <= 1e-12 * size,
                    "row {r}: {back} vs {}",
                    rhs[r]
                );
            }
        }
    }
    assert!(checked > 1000, "{checked} entries checked");
}
