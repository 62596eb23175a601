//! The robustness campaign (issue 17): determinism across thread counts,
//! shards merged equal to one run, a zero spread equal to the nominal run
//! assembled by hand, the reference check catching a defect, config
//! errors naming their key, and the `muplc robustness` command end to end.

use std::path::Path;

use assert_cmd::Command;
use muplc::actuator::DeadbandCompensation;
use muplc::antiwindup::DiscreteController;
use muplc::codegen::{
    CodegenOptions, GenerationMeta, PlantInterface, fixtures, generate, ir::ControllerIr,
};
use muplc::config::Config;
use muplc::plant::{
    Plant, SimulationOptions, SpoolValve, SpoolValveParams, band_limited_random_reference,
    run_closed_loop, step_metrics_in_band, step_reference,
};
use muplc::robustness::{
    Campaign, CampaignController, CampaignInput, CampaignResults, ParameterSpreads,
    RandomReferenceTest, RobustnessOptions, Shard, Spread, SupplyDisturbanceTest, merge, summarize,
};
use muplc::verify::ReferenceLoopController;

fn meta() -> GenerationMeta {
    GenerationMeta {
        generator_version: "test".to_string(),
        config_hash: "0".repeat(64),
        source_description: "robustness test".to_string(),
        design_warning: String::new(),
    }
}

fn controller(
    name: &str,
    shipped: bool,
    k: DiscreteController,
    interface: &PlantInterface,
) -> CampaignController {
    let codegen = CodegenOptions::default();
    let code = generate(&k, interface, &codegen, &meta()).expect("generates");
    CampaignController {
        name: name.to_string(),
        shipped,
        controller: k,
        codegen,
        st_source: code.st_source,
        st_file_name: code.st_file_name,
    }
}

/// A small campaign of the codegen PI fixture (a test controller tuned on
/// the embedded valve) and a detuned copy as the "plain" controller.
fn input(valves: usize, compensation: DeadbandCompensation) -> CampaignInput {
    let interface = PlantInterface {
        compensation,
        ..PlantInterface::default()
    };
    let pi = fixtures::spool_valve_pi();
    let mut slower = pi.clone();
    slower.c[1] *= 0.7;
    CampaignInput {
        config_hash: "a".repeat(64),
        plant: SpoolValveParams::default(),
        simulation: SimulationOptions::default(),
        interface,
        options: RobustnessOptions {
            valves,
            step_amplitudes_mm: vec![0.5, 2.5],
            duration: 0.6,
            reference_check_every: 3,
            random_reference: RandomReferenceTest {
                duration: 1.5,
                ..RandomReferenceTest::default()
            },
            supply_disturbance: SupplyDisturbanceTest {
                enabled: true,
                disturbance_time: 0.6,
                duration: 1.2,
                ..SupplyDisturbanceTest::default()
            },
            ..RobustnessOptions::default()
        },
        controllers: vec![
            controller("plain", false, slower, &interface),
            controller("anti-windup", true, pi, &interface),
        ],
    }
}

fn json(results: &CampaignResults) -> String {
    serde_json::to_string(results).expect("serializes")
}

fn report_bytes(results: &CampaignResults, options: &RobustnessOptions) -> Vec<Vec<u8>> {
    let summary = summarize(results, &options.limits, options.worst_listed);
    muplc::report::robustness::build(&summary, results, "test", "muplc robustness --valve")
        .expect("report")
        .into_iter()
        .map(|f| f.contents)
        .collect()
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let campaign = Campaign::new(input(7, DeadbandCompensation::default())).expect("campaign");
    let one = campaign.results(None, 1, &|_| ());
    let two = campaign.results(None, 2, &|_| ());
    let five = campaign.results(None, 5, &|_| ());
    assert_eq!(one.valves.len(), 7);
    assert_eq!(json(&one), json(&two));
    assert_eq!(json(&one), json(&five));
    let options = &campaign.input().options;
    assert_eq!(report_bytes(&one, options), report_bytes(&two, options));
    // The valves differ from each other (the spread is real) and every run
    // completed.
    assert_ne!(one.valves[0].parameters, one.valves[1].parameters);
    assert_ne!(one.valves[0].steps[1].y, one.valves[1].steps[1].y);
    assert!(one.valves.iter().all(|v| v.failure.is_none()));
    assert!(
        one.valves
            .iter()
            .flat_map(|v| &v.steps)
            .all(|s| s.figures.is_some())
    );
    // The tests beyond the steps ran on every valve and controller, and
    // their figures sit in the summary.
    for v in &one.valves {
        assert_eq!(v.tracking.len(), 2);
        assert_eq!(v.disturbance.len(), 2);
        assert!(v.tracking.iter().all(|t| t.figures.is_some()));
        assert!(v.disturbance.iter().all(|d| d.figures.is_some()));
    }
    let summary = summarize(&one, &options.limits, 3);
    for c in &summary.controllers {
        assert_eq!(c.random_reference.as_ref().expect("ran").completed, 7);
        assert_eq!(c.supply_disturbance.as_ref().expect("ran").completed, 7);
    }
}

#[test]
fn shards_merge_into_the_single_run() {
    let campaign = Campaign::new(input(8, DeadbandCompensation::default())).expect("campaign");
    let whole = campaign.results(None, 2, &|_| ());
    let shard = |i| {
        campaign.results(
            Some(Shard::parse(&format!("{i}/3")).expect("shard")),
            1,
            &|_| (),
        )
    };
    let (s1, s2, s3) = (shard(1), shard(2), shard(3));
    assert_eq!(
        s2.valves.iter().map(|v| v.index).collect::<Vec<_>>(),
        vec![1, 4, 7]
    );
    // Through the file form, in any order.
    let back = |r: &CampaignResults| -> CampaignResults {
        serde_json::from_str(&serde_json::to_string_pretty(r).unwrap()).unwrap()
    };
    let names: Vec<String> = ["c", "a", "b"].iter().map(|s| s.to_string()).collect();
    let merged = merge(vec![back(&s3), back(&s1), back(&s2)], &names).expect("merges");
    assert_eq!(json(&merged), json(&whole));
    let options = &campaign.input().options;
    assert_eq!(
        report_bytes(&merged, options),
        report_bytes(&whole, options)
    );

    // What does not make one campaign is refused, naming the files.
    let missing = merge(vec![s1.clone(), s3.clone()], &names).unwrap_err();
    assert!(
        missing.to_string().contains("shard 2/3 is missing"),
        "{missing}"
    );
    let twice = merge(vec![s1.clone(), s1.clone(), s3.clone()], &names).unwrap_err();
    assert!(twice.to_string().contains("both shard 1/3"), "{twice}");
    let mut other = s2.clone();
    other.header.config_hash = "b".repeat(64);
    let foreign = merge(vec![s1.clone(), other, s3.clone()], &names).unwrap_err();
    assert!(
        foreign.to_string().contains("different campaigns"),
        "{foreign}"
    );
    assert!(merge(vec![whole.clone()], &names).is_err());
    let mut short = s2.clone();
    short.valves.pop();
    assert!(merge(vec![s1, short, s3], &names).is_err());
    assert!(Shard::parse("0/3").is_err());
    assert!(Shard::parse("4/3").is_err());
    assert!(Shard::parse("x").is_err());
}

#[test]
fn a_zero_spread_reproduces_the_nominal_run_exactly() {
    // A compensation that is not the identity, so the actuator path is
    // exercised too.
    let compensation = DeadbandCompensation {
        deadband: 0.15,
        ramp: 0.02,
    };
    let mut input = input(3, compensation);
    let zero = Spread {
        relative: 0.0,
        absolute: 0.0,
        ..Spread::default()
    };
    input.options.parameters = ParameterSpreads {
        supply_pressure: zero,
        oil_temperature: zero,
        viscous_friction: zero,
        coulomb_friction: zero,
        bulk_modulus: zero,
        spring_rate: zero,
        spring_preload: zero,
        moving_mass: zero,
        micro_valve_diameter: zero,
        solenoid_on_time_constant: zero,
        solenoid_off_time_constant: zero,
        sensor_noise: zero,
        pwm_phase: zero,
        independent_noise: false,
    };
    assert!(input.options.parameters.all_zero());
    let options = input.options.clone();
    let k = input.controllers[1].controller.clone();
    let campaign = Campaign::new(input).expect("campaign");
    let results = campaign.results(None, 2, &|_| ());

    // The nominal run assembled by hand from the plant, the actuator map,
    // the Rust f32 reference of the block and the runner.
    // The block applies the compensation itself (its u_valve drives the raw
    // valve), so the valve's limits are the images of the controller's.
    let interface = PlantInterface {
        compensation,
        ..PlantInterface::default()
    };
    let ir = ControllerIr::build(&k, &interface, &CodegenOptions::default()).expect("ir");
    // A closed-loop run: at the closed-loop tolerance, as the campaign.
    let nominal_valve = || {
        SpoolValve::new(
            SpoolValveParams::default(),
            SimulationOptions::default().closed_loop(),
        )
        .unwrap()
    };
    let nominal_run = |reference: &[f64]| {
        run_closed_loop(
            &mut nominal_valve(),
            &mut ReferenceLoopController::<f32>::new(&ir).unwrap(),
            reference,
            compensation.apply(k.u_min),
            compensation.apply(k.u_max),
        )
        .unwrap()
    };
    for &amplitude in &options.step_amplitudes_mm {
        let reference =
            step_reference(amplitude, options.step_time, options.duration, 0.01).unwrap();
        let log = nominal_run(&reference);
        // The campaign's settling band: 2 % of the step, widened to
        // limits.min_settling_band_mm for small steps.
        let band = (options.limits.min_settling_band_mm / amplitude).max(0.02);
        let nominal = step_metrics_in_band(&log, amplitude, options.step_time, band).unwrap();
        for v in &results.valves {
            let step = v
                .steps
                .iter()
                .find(|s| s.controller == 1 && s.amplitude_mm == amplitude)
                .expect("step");
            let f = step.figures.as_ref().expect("completed");
            assert_eq!(
                f.overshoot_percent.to_bits(),
                nominal.overshoot_percent.to_bits()
            );
            assert_eq!(f.rise_time, nominal.rise_time);
            assert_eq!(f.settling_time, nominal.settling_time);
            assert_eq!(
                f.steady_state_error.to_bits(),
                nominal.steady_state_error.to_bits()
            );
            assert_eq!(
                f.ripple_amplitude.to_bits(),
                nominal.ripple_amplitude.to_bits()
            );
            let y: Vec<f32> = log.y.iter().map(|&y| y as f32).collect();
            assert_eq!(step.y, y, "valve {} at {amplitude} mm", v.index);
        }
    }
    // The random references: valve k tracks the reference of its own seed
    // (drawn from the valve's seed), on the nominal valve.
    let random = &options.random_reference;
    for v in &results.valves {
        let t = v
            .tracking
            .iter()
            .find(|t| t.controller == 1)
            .expect("tracking run");
        assert_eq!(t.seed, muplc::robustness::sample::reference_seed(v.seed, 0));
        let reference = band_limited_random_reference(
            random.amplitude_mm,
            random.bandwidth_hz,
            random.duration,
            0.01,
            t.seed,
        )
        .unwrap();
        let log = nominal_run(&reference);
        let n = log.r.len() as f64;
        let rms = (log
            .r
            .iter()
            .zip(&log.y)
            .map(|(r, y)| (r - y) * (r - y))
            .sum::<f64>()
            / n)
            .sqrt();
        let f = t.figures.as_ref().expect("completed");
        assert_eq!(f.rms_error_mm.to_bits(), rms.to_bits(), "valve {}", v.index);
    }
    // The supply disturbance: the nominal valve whose supply drops at the
    // disturbance sample, assembled here by advancing it sample by sample.
    let d = &options.supply_disturbance;
    let reference = step_reference(d.setpoint_mm, d.step_time, d.duration, 0.01).unwrap();
    let mut valve = nominal_valve();
    let mut block = ReferenceLoopController::<f32>::new(&ir).unwrap();
    let (u_min, u_max) = (compensation.apply(k.u_min), compensation.apply(k.u_max));
    let at = (d.disturbance_time / 0.01).round() as usize;
    let mut y = Vec::new();
    let mut u_previous = 0.0;
    for (i, &r) in reference.iter().enumerate() {
        let measured = valve.measure();
        let u =
            muplc::plant::Controller::step(&mut block, r, measured, u_previous).clamp(u_min, u_max);
        if i == at {
            let p = SpoolValveParams::default().supply_pressure * (1.0 + d.relative_change);
            valve.set_supply_pressure(p).unwrap();
        }
        valve.advance(u).unwrap();
        y.push(measured as f32);
        u_previous = u;
    }
    for v in &results.valves {
        let run = v.disturbance.iter().find(|d| d.controller == 1).unwrap();
        assert_eq!(run.y, y, "valve {}", v.index);
        let f = run.figures.as_ref().expect("completed");
        // 20 % less supply moves the held spool by far more than the noise.
        assert!(f.peak_deviation_mm > 0.05, "{f:?}");
    }
    // With the default spread the same valves differ from the nominal one.
    let spread = Campaign::new(self::input(1, compensation)).unwrap();
    let varied = spread.run_valve(0);
    let zero_run = &results.valves[0];
    assert_ne!(varied.steps[3].y, zero_run.steps[3].y);
}

#[test]
fn the_reference_check_is_bit_identical_and_catches_a_defect() {
    let campaign = Campaign::new(input(4, DeadbandCompensation::default())).expect("campaign");
    let results = campaign.results(None, 2, &|_| ());
    let checked: Vec<_> = results
        .valves
        .iter()
        .filter_map(|v| v.reference_check.as_ref().map(|c| (v.index, c)))
        .collect();
    // reference_check_every = 3: valves 0 and 3.
    assert_eq!(
        checked.iter().map(|(i, _)| *i).collect::<Vec<_>>(),
        vec![0, 3]
    );
    assert!(checked.iter().all(|(_, c)| c.bit_identical));
    let summary = summarize(&results, &campaign.input().options.limits, 3);
    assert!(summary.verified());
    assert_eq!(summary.worst.len(), 3);

    // The reference built from a controller one ulp-scale step away from
    // the ST's: the check must see it.
    let mut defective = input(1, DeadbandCompensation::default());
    defective.controllers[1].controller.c[1] *= 1.0 + 1e-6;
    let campaign = Campaign::new(defective).expect("campaign");
    let v = campaign.run_valve(0);
    let check = v.reference_check.expect("valve 0 is checked");
    assert!(!check.bit_identical);
    assert!(check.first_difference.expect("located").contains("u ="));
}

#[test]
fn config_errors_name_the_key() {
    let cases = [
        ("[robustness]\nvalves = 0\n", "robustness.valves"),
        (
            "[robustness.parameters]\nbulk_modulus = { relative = 1.5 }\n",
            "robustness.parameters.bulk_modulus",
        ),
        (
            "[robustness.parameters]\noil_temperature = { absolute = 100.0 }\n",
            "robustness.parameters.oil_temperature",
        ),
        (
            "[robustness.parameters]\nspring_rate = { relative = -0.1 }\n",
            "robustness.parameters.spring_rate.relative",
        ),
        (
            "[robustness.limits]\nmax_settling_time = 0.0\n",
            "robustness.limits.max_settling_time",
        ),
        (
            "[robustness.limits]\nmin_settling_band_mm = -1.0\n",
            "robustness.limits.min_settling_band_mm",
        ),
        ("[robustness]\nduration = 0.1\n", "robustness.duration"),
        (
            "[robustness]\nstep_amplitudes_mm = []\n",
            "robustness.step_amplitudes_mm",
        ),
        (
            "[robustness.random_reference]\nseeds_per_valve = 0\n",
            "robustness.random_reference.seeds_per_valve",
        ),
        (
            "[robustness.random_reference]\nbandwidth_hz = 80.0\n",
            "robustness.random_reference.bandwidth_hz",
        ),
        (
            "[robustness.supply_disturbance]\ndisturbance_time = 0.1\n",
            "robustness.supply_disturbance.disturbance_time",
        ),
        (
            "[robustness.supply_disturbance]\nduration = 1.0\n",
            "robustness.supply_disturbance.duration",
        ),
        // An 85 % sag at the low end of the supply spread (13.5 bar − 10 %)
        // falls below a 2 bar tank pressure.
        (
            "[plant]\ntank_pressure = 200000.0\n[robustness.supply_disturbance]\nenabled = true\nrelative_change = -0.85\n",
            "robustness.supply_disturbance.relative_change",
        ),
    ];
    for (text, key) in cases {
        let err = Config::from_toml_str(text, "c.toml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("c.toml") && err.contains(key), "{text}: {err}");
    }
    let err = Config::from_toml_str(
        "[robustness.parameters]\nbulk_modulus = { relativ = 0.1 }\n",
        "c.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("robustness.parameters.bulk_modulus"), "{err}");
    // A normal spread reaches 3σ: σ = 40 % of the mass is refused, 30 % is not.
    assert!(
        Config::from_toml_str(
            "[robustness.parameters]\nmoving_mass = { distribution = \"normal\", relative = 0.4 }\n",
            "c.toml"
        )
        .is_err()
    );
    assert!(
        Config::from_toml_str(
            "[robustness.parameters]\nmoving_mass = { distribution = \"normal\", relative = 0.3 }\n",
            "c.toml"
        )
        .is_ok()
    );
}

fn muplc(dir: &Path) -> Command {
    let mut cmd = Command::cargo_bin("muplc").expect("binary");
    cmd.current_dir(dir);
    cmd
}

fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(tree(&path));
        } else {
            out.push((path.display().to_string(), std::fs::read(&path).unwrap()));
        }
    }
    out.sort();
    out
}

#[test]
fn the_command_runs_shards_merges_and_reruns_a_valve() {
    let dir = tempfile::tempdir().unwrap();
    let config = "name = \"rb\"\n[robustness]\nvalves = 4\nstep_amplitudes_mm = [2.5]\nduration = 0.5\nreference_check_every = 2\n";
    std::fs::write(dir.path().join("rb.toml"), config).unwrap();
    let out = muplc(dir.path())
        .args(["--quiet", "robustness", "rb.toml", "--threads", "1"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = dir.path().join("muplc-out/rb-robustness");
    let single = tree(&report);
    let names: Vec<&str> = single.iter().map(|(n, _)| n.as_str()).collect();
    for file in [
        "index.html",
        "robustness.json",
        "valves.csv",
        "envelope.svg",
        "histograms.svg",
    ] {
        assert!(
            names.iter().any(|n| n.ends_with(file)),
            "{file} in {names:?}"
        );
    }
    let html = String::from_utf8(std::fs::read(report.join("index.html")).unwrap()).unwrap();
    assert!(html.contains("Robustness campaign") && html.contains("rb.toml --valve"));

    // Two threads, then two shards merged: the same report, byte for byte.
    for args in [
        vec!["--quiet", "robustness", "rb.toml", "--threads", "2"],
        vec![
            "--quiet",
            "robustness",
            "rb.toml",
            "--shard",
            "1/2",
            "-o",
            "s1.json",
        ],
        vec![
            "--quiet",
            "robustness",
            "rb.toml",
            "--shard",
            "2/2",
            "-o",
            "s2.json",
        ],
        vec![
            "--quiet",
            "robustness",
            "rb.toml",
            "--merge",
            "s2.json",
            "s1.json",
        ],
    ] {
        let out = muplc(dir.path()).args(&args).output().unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        if args.contains(&"--threads") || args.contains(&"--merge") {
            assert!(tree(&report) == single, "{args:?} changed the report");
        }
    }

    // One valve again: its seed and figures, as the report lists them.
    let out = muplc(dir.path())
        .args(["robustness", "rb.toml", "--valve", "3"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let csv = String::from_utf8(std::fs::read(report.join("valves.csv")).unwrap()).unwrap();
    let row = csv.lines().find(|l| l.starts_with("3,")).expect("valve 3");
    let seed = row.split(',').nth(1).unwrap();
    assert!(text.contains(&format!("valve 3 (seed {seed})")), "{text}");
    assert!(text.contains("2.5 mm: overshoot"), "{text}");

    // Bad input: exit 2 with the key or argument.
    for (args, needle) in [
        (vec!["robustness", "rb.toml", "--shard", "3/2"], "--shard"),
        (vec!["robustness", "rb.toml", "--valve", "4"], "--valve 4"),
        (vec!["robustness", "rb.toml", "--threads", "0"], "--threads"),
        (
            vec!["robustness", "rb.toml", "--merge", "s1.json"],
            "shard 2/2 is missing",
        ),
    ] {
        let out = muplc(dir.path()).args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
    std::fs::write(
        dir.path().join("bad.toml"),
        "[robustness.parameters]\nsupply_pressure = { relative = 2.0 }\n",
    )
    .unwrap();
    let out = muplc(dir.path())
        .args(["robustness", "bad.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("bad.toml") && stderr.contains("robustness.parameters.supply_pressure"),
        "{stderr}"
    );
}

#[test]
fn a_disturbance_of_zero_is_the_step_run_and_a_sag_acts_from_its_sample_on() {
    // The disturbance run with no change of supply is the plain setpoint
    // step, bit for bit: the wrapper adds nothing else. With a sag the
    // position is the same up to the disturbance sample and differs after.
    let mut base = input(1, DeadbandCompensation::default());
    base.options.step_amplitudes_mm = vec![1.5];
    base.options.duration = 1.2;
    base.options.random_reference.enabled = false;
    let d = base.options.supply_disturbance.clone();
    let mut zero = base.clone();
    zero.options.supply_disturbance.relative_change = 0.0;
    let zero = Campaign::new(zero).unwrap().run_valve(0);
    for c in 0..2 {
        let step = zero.steps.iter().find(|s| s.controller == c).unwrap();
        let run = zero.disturbance.iter().find(|r| r.controller == c).unwrap();
        assert_eq!(run.y, step.y, "controller {c}");
        assert!(run.figures.is_some());
    }
    assert!(zero.tracking.is_empty());
    let sag = Campaign::new(base).unwrap().run_valve(0);
    let at = (d.disturbance_time / 0.01).round() as usize;
    for c in 0..2 {
        let run = sag.disturbance.iter().find(|r| r.controller == c).unwrap();
        let quiet = zero.disturbance.iter().find(|r| r.controller == c).unwrap();
        // y[at] is measured before the supply changes over sample `at`.
        assert_eq!(run.y[..=at], quiet.y[..=at], "controller {c}");
        // The sag itself moves the spool, beyond the sensor noise.
        let effect = run.y[at + 1..]
            .iter()
            .zip(&quiet.y[at + 1..])
            .fold(0.0f32, |m, (a, b)| m.max((a - b).abs()));
        assert!(effect > 0.02, "controller {c}: {effect} mm");
        assert!(run.figures.is_some());
    }
}

#[test]
fn run_includes_the_campaign_when_asked() {
    let dir = tempfile::tempdir().unwrap();
    let config = "name = \"ir\"\n[robustness]\nin_run = true\nvalves = 2\nstep_amplitudes_mm = [2.5]\nduration = 0.5\nreference_check_every = 1\n[robustness.random_reference]\nduration = 1.5\n[robustness.supply_disturbance]\nenabled = true\ndisturbance_time = 0.5\nduration = 1.0\n";
    std::fs::write(dir.path().join("ir.toml"), config).unwrap();
    let out = muplc(dir.path()).args(["run", "ir.toml"]).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("robustness campaign (anti-windup): ")
            && stdout.contains("on 2 of 2 checked valves"),
        "{stdout}"
    );
    let report = dir.path().join("muplc-out/ir");
    let summary: muplc::robustness::RobustnessSummary =
        serde_json::from_slice(&std::fs::read(report.join("robustness/robustness.json")).unwrap())
            .unwrap();
    // The shipped controller only, with every test.
    assert_eq!(summary.controllers.len(), 1);
    assert!(summary.controllers[0].shipped);
    assert!(summary.controllers[0].random_reference.is_some());
    assert!(summary.controllers[0].supply_disturbance.is_some());
    assert!(summary.verified());
    for file in [
        "valves.csv",
        "tests.csv",
        "figures/envelope.svg",
        "figures/disturbance.svg",
    ] {
        assert!(report.join("robustness").join(file).is_file(), "{file}");
    }
    let html = String::from_utf8(std::fs::read(report.join("index.html")).unwrap()).unwrap();
    assert!(
        html.contains("Robustness campaign")
            && html.contains("robustness/figures/envelope.svg")
            && html.contains("Supply disturbance"),
        "index.html lacks the campaign"
    );
    // The PLC files are written (the pass rate does not gate them).
    assert!(dir.path().join("plc-out/ir/mu_controller.st").is_file());
}
