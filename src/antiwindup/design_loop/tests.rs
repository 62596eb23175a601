use nalgebra::DMatrix;

use super::*;
use crate::antiwindup::evaluation::{RandomRun, StepComparison, StepFigures, StepRun, Trace};
use crate::antiwindup::{AntiWindupOptions, anti_windup_decomposed, discretize, fixtures};

const TS: f64 = 0.01;

fn continuous(a: &[f64], b: &[f64], c: &[f64], d: f64) -> StateSpace {
    let n = b.len();
    StateSpace::new(
        DMatrix::from_row_slice(n, n, a),
        DMatrix::from_column_slice(n, 1, b),
        DMatrix::from_row_slice(1, n, c),
        DMatrix::from_element(1, 1, d),
        Domain::Continuous,
    )
    .expect("valid")
}

/// G = 1/s.
fn integrator() -> StateSpace {
    continuous(&[0.0], &[1.0], &[1.0], 0.0)
}

/// K = ωn²/(s + 2ζωn): with G = 1/s the loop is the standard second-order
/// one, T = ωn²/(s² + 2ζωn s + ωn²).
fn second_order_controller(zeta: f64, omega_n: f64) -> StateSpace {
    continuous(&[-2.0 * zeta * omega_n], &[1.0], &[omega_n * omega_n], 0.0)
}

/// The closed forms of the underdamped second-order step response
/// (Franklin, Powell, Emami-Naeini, *Feedback Control of Dynamic Systems*,
/// §3.4): overshoot exp(−ζπ/√(1−ζ²)), peak time π/ω_d. The control
/// u = K S r = ωn² s/(s² + 2ζωn s + ωn²) r is ωn²/ω_d e^{−ζωn t} sin ω_d t,
/// whose maximum, at ω_d t = arccos ζ, is ωn exp(−ζ arccos ζ / √(1−ζ²)).
#[test]
fn second_order_loop_matches_the_closed_forms() {
    for (zeta, omega_n) in [(0.2, 30.0), (0.4, 40.0), (0.7, 15.0)] {
        let figures = loop_step(
            &second_order_controller(zeta, omega_n),
            &integrator(),
            TS / SUBSAMPLES as f64,
            2.0,
        )
        .expect("runs");
        let root = (1.0f64 - zeta * zeta).sqrt();
        let overshoot = 100.0 * (-zeta * std::f64::consts::PI / root).exp();
        let peak_time = std::f64::consts::PI / (omega_n * root);
        let peak_u = omega_n * (-zeta * zeta.acos() / root).exp();
        let h = TS / SUBSAMPLES as f64;
        // The sampled peak misses the true one by at most the curvature
        // over half a sample: ½ |y''| (h/2)² with |y''| ≤ ωn² (1 + overshoot).
        let sampling = 0.5 * omega_n * omega_n * 2.0 * (h / 2.0).powi(2);
        assert!(
            (figures.overshoot_percent - overshoot).abs() <= 100.0 * sampling + 1e-9,
            "ζ = {zeta}: {} vs {overshoot}",
            figures.overshoot_percent
        );
        assert!((figures.peak_time - peak_time).abs() <= h / 2.0 + 1e-12);
        let sampling_u = 0.5 * omega_n.powi(3) * 2.0 * (h / 2.0).powi(2);
        assert!(
            (figures.peak_abs_control - peak_u).abs() <= sampling_u + 1e-9,
            "ζ = {zeta}: {} vs {peak_u}",
            figures.peak_abs_control
        );
        assert!(figures.settling_time.is_some());
    }
}

/// K = a on G = 1/s: T = a/(s + a), y = 1 − e^{−at}: rise time (10–90 %)
/// ln 9 / a, 2 % settling time ln 50 / a, no overshoot, peak u = a at t = 0.
#[test]
fn first_order_loop_has_the_exponential_times() {
    let a = 12.0;
    let k =
        StateSpace::static_gain(DMatrix::from_element(1, 1, a), Domain::Continuous).expect("valid");
    let h = TS / SUBSAMPLES as f64;
    let figures = loop_step(&k, &integrator(), h, 2.0).expect("runs");
    assert_eq!(figures.overshoot_percent, 0.0);
    let rise = 9f64.ln() / a;
    // Linear interpolation of 1 − e^{−at} between samples errs by at most
    // a² h² / 8 in y, i.e. a h² / 8 / (slope ≥ 0.1 a) in time.
    let rise_tolerance = 2.0 * (a * a * h * h / 8.0) / (0.1 * a);
    let measured = figures.rise_time.expect("rises");
    assert!(
        (measured - rise).abs() <= rise_tolerance,
        "{measured} vs {rise}"
    );
    let settling = 50f64.ln() / a;
    let measured = figures.settling_time.expect("settles");
    assert!(
        measured >= settling - 1e-12 && measured <= settling + h,
        "{measured}"
    );
    assert!((figures.peak_abs_control - a).abs() <= 1e-12);
}

/// The discrete figures use the controller the PLC runs, unsaturated: the
/// plain and the anti-windup form of one controller (K_mod ≡ K while
/// u_sat = u) give the same figures, and at Ts = 10 ms the Tustin loop is
/// close to the continuous one for this slow (≈ 10 rad/s) design.
#[test]
fn discrete_loop_is_the_unsaturated_controller() {
    let options = AntiWindupOptions::default();
    let lqg = fixtures::lqg();
    let awc = anti_windup_decomposed(&lqg.decomposition, &options).expect("admissible");
    let k = awc.plain().expect("valid");
    let modified = discretize(&awc, TS, &options).expect("discretizes");
    let plain = crate::antiwindup::discretize_plain(&k, TS, &options).expect("discretizes");
    assert!(modified.b_saturated.norm() > 0.0);
    let report = design_loop(&lqg.plant, &k, &k, &modified, 3.0).expect("runs");
    let plain_report = design_loop(&lqg.plant, &k, &k, &plain, 3.0).expect("runs");
    let (a, b) = (&report.discrete, &plain_report.discrete);
    assert!((a.overshoot_percent - b.overshoot_percent).abs() <= 1e-9);
    assert!((a.peak_abs_control - b.peak_abs_control).abs() <= 1e-9 * b.peak_abs_control);
    assert_eq!(a.rise_time.is_some(), b.rise_time.is_some());
    assert_eq!(
        report.saturation_onset_step,
        modified.u_max.min(-modified.u_min) / report.discrete.peak_abs_control
    );
    assert_eq!(report.full_order, report.reduced);
    // Tustin at ω Ts ≪ 1: the overshoots agree within a few percent points.
    assert!(
        (report.discrete.overshoot_percent - report.full_order.overshoot_percent).abs() < 3.0,
        "{report:?}"
    );
}

#[test]
fn bad_input_is_a_typed_error() {
    let k = second_order_controller(0.5, 10.0);
    let lqg = fixtures::lqg();
    let options = AntiWindupOptions::default();
    let awc = anti_windup_decomposed(&lqg.decomposition, &options).expect("admissible");
    let discrete = discretize(&awc, TS, &options).expect("discretizes");
    assert!(matches!(
        design_loop(&integrator(), &k, &k, &discrete, f64::NAN),
        Err(AntiWindupError::InvalidOption { .. })
    ));
    let sampled = integrator().c2d_zoh(TS).expect("ok");
    assert!(matches!(
        design_loop(&sampled, &k, &k, &discrete, 1.0),
        Err(AntiWindupError::InvalidOption { .. })
    ));
    let two_outputs = integrator().stack_outputs(&integrator()).expect("stacks");
    assert!(matches!(
        design_loop(&two_outputs, &k, &k, &discrete, 1.0),
        Err(AntiWindupError::NotSiso { .. }) | Err(AntiWindupError::Lti(_))
    ));
}

fn run(overshoot: f64, saturated: f64, peak_u: f64) -> StepRun {
    StepRun {
        figures: StepFigures {
            overshoot_percent: overshoot,
            rise_time: None,
            settling_time: None,
            steady_state_error: 0.0,
            ripple_amplitude: 0.0,
        },
        saturated_fraction: saturated,
        saturated_time: 0.0,
        peak_abs_u: peak_u,
        trace: Trace {
            label: String::new(),
            t: vec![],
            r: vec![],
            y: vec![],
            u: vec![],
            u_sat: vec![],
        },
    }
}

fn random_run() -> RandomRun {
    RandomRun {
        rms_error: 0.0,
        max_abs_error: 0.0,
        saturated_fraction: 0.0,
        trace: run(0.0, 0.0, 0.0).trace,
    }
}

/// Steps given as (amplitude, plain overshoot, plain saturated fraction,
/// anti-windup overshoot), deliberately not in amplitude order.
fn evaluation(steps: &[(f64, f64, f64, f64)]) -> EvaluationReport {
    EvaluationReport {
        steps: steps
            .iter()
            .map(|&(amplitude, plain, saturated, aw)| StepComparison {
                amplitude_mm: amplitude,
                plain: run(plain, saturated, 0.3 * amplitude),
                anti_windup: run(aw, saturated, 0.3 * amplitude),
            })
            .collect(),
        random_plain: random_run(),
        random_anti_windup: random_run(),
        plant: Default::default(),
        perturbed: Vec::new(),
    }
}

fn design(overshoot: f64) -> DesignLoopReport {
    let step = LinearStep {
        overshoot_percent: overshoot,
        rise_time: Some(0.02),
        settling_time: Some(0.3),
        peak_time: 0.07,
        peak_abs_control: 0.9,
    };
    DesignLoopReport {
        full_order: LinearStep {
            overshoot_percent: overshoot + 4.0,
            ..step.clone()
        },
        reduced: step.clone(),
        discrete: LinearStep {
            overshoot_percent: overshoot - 2.0,
            ..step
        },
        duration: 1.9,
        saturation_onset_step: 1.0 / 0.9,
    }
}

#[test]
fn verdict_recognises_the_papers_behaviour() {
    let report = evaluation(&[
        (2.5, 20.0, 0.2, 4.0),
        (0.5, 0.0, 0.0, 0.0),
        (1.5, 8.0, 0.05, 2.0),
    ]);
    let v = verdict(&report, &design(2.0)).expect("steps");
    assert!(v.paper_claims_hold(), "{v:?}");
    assert_eq!(
        v,
        Verdict::PaperClaimsHold {
            smallest_step_mm: 0.5,
            smallest_plain_overshoot_percent: 0.0,
            largest_step_mm: 2.5,
            largest_plain_overshoot_percent: 20.0,
            largest_anti_windup_overshoot_percent: 4.0,
        }
    );
    // Anti-windup above half of the plain overshoot: no longer the claim.
    let report = evaluation(&[(0.5, 0.0, 0.0, 0.0), (2.5, 20.0, 0.2, 10.5)]);
    assert!(
        !verdict(&report, &design(2.0))
            .expect("steps")
            .paper_claims_hold()
    );
}

#[test]
fn verdict_blames_the_linear_design_with_its_numbers() {
    // The default example's pattern: large unsaturated overshoot at the
    // smallest step, not monotone, anti-windup helps only where u saturates.
    let report = evaluation(&[
        (0.5, 38.9, 0.0, 38.9),
        (2.0, 75.2, 0.025, 62.6),
        (2.5, 74.6, 0.03, 56.0),
    ]);
    let v = verdict(&report, &design(32.6)).expect("steps");
    let Verdict::LinearDesign {
        smallest_step_mm,
        smallest_plain_overshoot_percent,
        design_overshoot_reduced_percent,
        design_overshoot_full_percent,
        largest_anti_windup_overshoot_percent,
        ..
    } = v
    else {
        panic!("{v:?}");
    };
    assert_eq!(smallest_step_mm, 0.5);
    assert_eq!(smallest_plain_overshoot_percent, 38.9);
    assert_eq!(design_overshoot_reduced_percent, 32.6);
    assert_eq!(design_overshoot_full_percent, 36.6);
    assert_eq!(largest_anti_windup_overshoot_percent, 56.0);
    let text = v.statement();
    for piece in [
        "0.5 mm (38.9 %)",
        "no saturation",
        "32.6 %",
        "36.6 %",
        "30.6 %",
        "3.0 %",
        "74.6 %",
        "56.0 %",
        "(37.3 %) lies below the 38.9 %",
        "above 1.11 mm",
    ] {
        assert!(text.contains(piece), "{piece:?} missing from {text}");
    }
    // With a smaller unsaturated overshoot the halving target is reachable
    // in principle and the statement does not claim otherwise.
    let reachable = evaluation(&[(0.5, 12.0, 0.0, 12.0), (2.5, 74.6, 0.03, 56.0)]);
    let text = verdict(&reachable, &design(32.6))
        .expect("steps")
        .statement();
    assert!(!text.contains("lies below"), "{text}");
}

#[test]
fn verdict_separates_plant_nonlinearity_and_unexplained_cases() {
    let unsaturated = evaluation(&[(0.5, 30.0, 0.0, 30.0), (2.5, 40.0, 0.1, 38.0)]);
    let v = verdict(&unsaturated, &design(3.0)).expect("steps");
    assert!(matches!(v, Verdict::PlantNonlinearity { .. }), "{v:?}");
    assert!(v.statement().contains("only 3.0 %"));
    // Saturated already at the smallest step: nothing to attribute.
    let saturated = evaluation(&[(0.5, 30.0, 0.01, 30.0), (2.5, 20.0, 0.1, 18.0)]);
    let v = verdict(&saturated, &design(30.0)).expect("steps");
    assert!(
        matches!(
            v,
            Verdict::Unexplained {
                plain_overshoot_grows: false,
                ..
            }
        ),
        "{v:?}"
    );
    // Small unsaturated overshoot at the smallest step, no halving.
    let small = evaluation(&[(0.5, 5.0, 0.0, 5.0), (2.5, 20.0, 0.1, 18.0)]);
    assert!(matches!(
        verdict(&small, &design(30.0)).expect("steps"),
        Verdict::Unexplained {
            plain_overshoot_grows: true,
            ..
        }
    ));
    let text = verdict(&small, &design(30.0)).expect("steps").statement();
    assert!(text.contains("not to half or less"), "{text}");
    // Halved but not growing (the well-damped design of issue 13: 2.8 % at
    // 0.5 mm, 1.4 % at 1 mm, 17 % → 7.5 % at 2.5 mm): the statement must not
    // deny the halving it saw.
    let halved = evaluation(&[
        (0.5, 2.8, 0.0, 2.8),
        (1.0, 1.4, 0.0, 1.4),
        (2.5, 17.0, 0.02, 7.5),
    ]);
    let v = verdict(&halved, &design(3.0)).expect("steps");
    assert!(matches!(v, Verdict::Unexplained { .. }), "{v:?}");
    let text = v.statement();
    assert!(
        text.contains("does not grow") && text.contains("7.5 %, half or less"),
        "{text}"
    );
    let empty = evaluation(&[]);
    assert!(verdict(&empty, &design(30.0)).is_err());
}

#[test]
fn behind_a_reference_prefilter_no_paper_claim_is_judged() {
    // The pattern the paper's claims need, and the prefilter's (nothing
    // saturates): neither is judged behind a prefilter.
    for steps in [
        [(0.5, 0.0, 0.0, 0.0), (2.5, 20.0, 0.2, 4.0)],
        [(0.5, 2.7, 0.0, 2.7), (2.5, 2.0, 0.0, 2.0)],
    ] {
        let report = evaluation(&steps);
        let v = verdict_behind_prefilter(&report, &design(2.0), Some(0.02)).expect("steps");
        assert!(!v.judges_the_paper() && !v.paper_claims_hold(), "{v:?}");
        let Verdict::ReferenceFiltered {
            time_constant,
            largest_step_mm,
            largest_plain_overshoot_percent,
            ..
        } = v
        else {
            panic!("{v:?}");
        };
        assert_eq!(time_constant, 0.02);
        assert_eq!(largest_step_mm, 2.5);
        assert_eq!(largest_plain_overshoot_percent, steps[1].1);
        assert!(v.statement().contains("τ = 0.02 s"), "{}", v.statement());
        // Without it the same tests are judged as before.
        assert_eq!(
            verdict_behind_prefilter(&report, &design(2.0), None).unwrap(),
            verdict(&report, &design(2.0)).unwrap()
        );
    }
}
