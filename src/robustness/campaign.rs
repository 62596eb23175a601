//! Running the valves: each valve's step tests with the generated ST in the
//! interpreter, in parallel, and the results as a mergeable file.
//!
//! Threads take the next valve index from a shared counter and keep their
//! results by index, so the results are the same for any thread count:
//! a valve depends on (seed, index) only (`sample`), each run resets the
//! plant and the block, and nothing else is shared.

use std::sync::atomic::{AtomicUsize, Ordering};

use serde::{Deserialize, Serialize};

use super::RobustnessError;
use super::options::RobustnessOptions;
use super::options::{PRE_DISTURBANCE_WINDOW, RandomReferenceTest, SupplyDisturbanceTest};
use super::sample::{self, ValveDraw};
use crate::antiwindup::{DiscreteController, StepFigures, Trace};
use crate::codegen::CodegenOptions;
use crate::codegen::ElementType;
use crate::codegen::PlantInterface;
use crate::codegen::ir::ControllerIr;
use crate::plant::{
    ClosedLoopLog, Controller, Plant, PlantError, SimulationOptions, SpoolValve, SpoolValveParams,
    band_limited_random_reference, step_metrics_in_band, step_reference,
};
use crate::verify::{InterpretedLoopController, ReferenceLoopController, VerifyError};

/// One controller of the campaign with its generated ST.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignController {
    /// `plain` or `anti-windup`.
    pub name: String,
    /// The controller whose files the run writes.
    pub shipped: bool,
    pub controller: DiscreteController,
    pub codegen: CodegenOptions,
    pub st_source: String,
    /// The file name in diagnostics.
    pub st_file_name: String,
}

/// What a campaign runs: the nominal plant, the actuator map of the
/// generated code, the controllers and the section.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignInput {
    /// SHA-256 of the config (`Config::hash`), written into the results so
    /// that only shards of one campaign merge.
    pub config_hash: String,
    pub plant: SpoolValveParams,
    pub simulation: SimulationOptions,
    /// The generated code's plant interface (its dead-band compensation
    /// and operating point): the block drives the raw valve with u_valve.
    pub interface: PlantInterface,
    pub options: RobustnessOptions,
    pub controllers: Vec<CampaignController>,
}

/// A controller as the results name it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerInfo {
    pub name: String,
    pub shipped: bool,
}

/// Everything that identifies a campaign: shards merge only if theirs are
/// equal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignHeader {
    pub muplc_version: String,
    pub config_hash: String,
    pub valves: usize,
    pub seed: u64,
    pub step_amplitudes_mm: Vec<f64>,
    pub step_time: f64,
    pub ts: f64,
    pub controllers: Vec<ControllerInfo>,
    /// The random-reference test, if it ran.
    #[serde(default)]
    pub random_reference: Option<RandomReferenceTest>,
    /// The supply-disturbance test, if it ran.
    #[serde(default)]
    pub supply_disturbance: Option<SupplyDisturbanceTest>,
}

/// Shard `index` (1-based) of `count`: valves k with k mod count = index − 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Parses `I/N` (1 ≤ I ≤ N).
    pub fn parse(text: &str) -> Result<Shard, RobustnessError> {
        let bad = || RobustnessError::InvalidOption {
            key: "--shard".to_string(),
            reason: format!("`{text}` is not I/N with 1 ≤ I ≤ N (e.g. 2/8)"),
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The valve indices of this shard among `valves`.
    pub fn valves(&self, valves: usize) -> Vec<usize> {
        (self.index - 1..valves).step_by(self.count).collect()
    }
}

/// One controller on one step of one valve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepOutcome {
    /// Index into the header's controllers.
    pub controller: usize,
    pub amplitude_mm: f64,
    /// `None` if the run failed (see `failure`).
    pub figures: Option<StepFigures>,
    /// Fraction of samples with u beyond its limits.
    pub saturated_fraction: f64,
    /// max |u| before the limits.
    pub peak_abs_u: f64,
    /// Why the run stopped (the plant diverged, the interpreter failed).
    pub failure: Option<String>,
    /// The measured position (mm) per sample, for the envelope figures.
    pub y: Vec<f32>,
}

/// Figures of one controller on one random reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackingFigures {
    /// √(mean (r − y)²) over the run (mm).
    pub rms_error_mm: f64,
    /// max |r − y| over the run (mm).
    pub peak_error_mm: f64,
    /// Fraction of samples with u beyond its limits.
    pub saturated_fraction: f64,
    /// max |u| before the limits.
    pub peak_abs_u: f64,
}

/// One controller on one random reference of one valve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackingOutcome {
    /// Index into the header's controllers.
    pub controller: usize,
    /// Which of the valve's references (0-based).
    pub realization: usize,
    /// The seed of the reference's white noise ([`sample::reference_seed`]).
    pub seed: u64,
    /// `None` if the run failed (see `failure`).
    pub figures: Option<TrackingFigures>,
    pub failure: Option<String>,
}

/// Figures of one controller on the supply-pressure disturbance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DisturbanceFigures {
    /// max |y − ȳ| after the disturbance, ȳ the mean position over the
    /// window before it (mm).
    pub peak_deviation_mm: f64,
    /// Time from the disturbance after which |y − ȳ| stays within the
    /// recovery band (s); `None` if it is outside during the last tenth of
    /// the record after the disturbance.
    pub recovery_time: Option<f64>,
    /// Fraction of the samples after the disturbance with u beyond its
    /// limits.
    pub saturated_fraction: f64,
}

/// One controller on the supply-pressure disturbance of one valve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DisturbanceOutcome {
    /// Index into the header's controllers.
    pub controller: usize,
    /// `None` if the run failed (see `failure`).
    pub figures: Option<DisturbanceFigures>,
    pub failure: Option<String>,
    /// The measured position (mm) per sample, for the envelope figure.
    pub y: Vec<f32>,
}

/// The Rust f32/f64 reference next to the interpreted shipped block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceCheck {
    /// u and y had the same bits at every sample of every step.
    pub bit_identical: bool,
    /// The first difference, if any.
    pub first_difference: Option<String>,
}

/// A parameter value of a valve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterValue {
    pub name: String,
    pub value: f64,
}

/// One valve's draw and outcomes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValveResult {
    pub index: usize,
    pub seed: u64,
    /// The drawn values of the spread parameters (SI units; the oil
    /// temperature in °C, the sensor noise σ in mm).
    pub parameters: Vec<ParameterValue>,
    /// Controller-major, amplitudes in order.
    pub steps: Vec<StepOutcome>,
    /// The random-reference runs, controller-major, references in order
    /// (empty when the test is off).
    #[serde(default)]
    pub tracking: Vec<TrackingOutcome>,
    /// The supply-disturbance runs, one per controller (empty when the
    /// test is off).
    #[serde(default)]
    pub disturbance: Vec<DisturbanceOutcome>,
    /// The Rust reference beside the interpreted shipped block on every
    /// run of this valve (steps, random references, disturbance).
    pub reference_check: Option<ReferenceCheck>,
    /// The valve could not be built (its parameters failed the plant's
    /// checks).
    pub failure: Option<String>,
}

/// The results of a campaign or of one shard: the file that `--shard`
/// writes and `--merge` reads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignResults {
    pub header: CampaignHeader,
    /// `None` for a whole campaign (run at once or merged).
    pub shard: Option<Shard>,
    /// Sorted by index.
    pub valves: Vec<ValveResult>,
}

/// The values of the spread parameters of a drawn valve, in entry order.
fn parameter_values(draw: &ValveDraw) -> Vec<ParameterValue> {
    let (p, s) = (&draw.plant, &draw.simulation);
    [
        ("supply_pressure", p.supply_pressure),
        ("oil_temperature_c", draw.oil_temperature_c),
        ("viscous_friction", p.viscous_friction),
        ("coulomb_friction", p.coulomb_friction),
        ("bulk_modulus", p.bulk_modulus),
        ("spring_rate", p.spring_rate),
        ("spring_preload", p.spring_preload),
        ("moving_mass", p.moving_mass),
        ("micro_valve_diameter", p.micro_valve_diameter),
        ("solenoid_on_time_constant", p.solenoid_on_time_constant),
        ("solenoid_off_time_constant", p.solenoid_off_time_constant),
        ("sensor_noise_mm", s.noise_std_mm),
        ("pwm_phase", s.pwm_phase),
    ]
    .into_iter()
    .map(|(name, value)| ParameterValue {
        name: name.to_string(),
        value,
    })
    .collect()
}

/// The closed loop of every campaign run: `controller` (a block that
/// returns its u_valve, the dead-band compensation applied by the block
/// itself) on the raw `valve` (a [`SpoolValve`], or one whose supply
/// changes during the run), from rest, by the software-in-the-loop runner.
/// The one place where the campaign connects a block to the valve.
pub fn closed_loop(
    valve: &mut dyn Plant,
    controller: &mut dyn Controller,
    interface: &PlantInterface,
    reference: &[f64],
    k: &DiscreteController,
) -> Result<ClosedLoopLog, PlantError> {
    crate::verify::run_on_valve(valve, controller, reference, k, interface)
}

/// A controller compiled for the campaign.
struct Compiled {
    program: crate::st::Program,
    ir: ControllerIr,
}

/// A campaign ready to run: the input with each controller's ST compiled
/// once (the compiled program is shared by the threads).
pub struct Campaign {
    input: CampaignInput,
    compiled: Vec<Compiled>,
    header: CampaignHeader,
}

impl Campaign {
    /// Validates the section and compiles every controller's ST.
    pub fn new(input: CampaignInput) -> Result<Campaign, RobustnessError> {
        input.options.validate(&input.plant, &input.simulation)?;
        if input.controllers.is_empty() {
            return Err(RobustnessError::NoControllers);
        }
        let mut compiled = Vec::with_capacity(input.controllers.len());
        for c in &input.controllers {
            let program = crate::st::Program::compile(&c.st_source).map_err(|diagnostics| {
                VerifyError::Interpreter {
                    message: crate::st::diagnostics::render_list(
                        &diagnostics,
                        &c.st_source,
                        &c.st_file_name,
                        crate::st::diagnostics::MAX_LISTED,
                    ),
                }
            })?;
            let ir = ControllerIr::build(&c.controller, &input.interface, &c.codegen)?;
            // An instance now, so a missing block is an error before any
            // valve runs.
            InterpretedLoopController::new(&program, &c.st_source, &c.codegen)?;
            compiled.push(Compiled { program, ir });
        }
        let o = &input.options;
        let header = CampaignHeader {
            muplc_version: env!("CARGO_PKG_VERSION").to_string(),
            config_hash: input.config_hash.clone(),
            valves: o.valves,
            seed: o.seed,
            step_amplitudes_mm: o.step_amplitudes_mm.clone(),
            step_time: o.step_time,
            ts: input.simulation.ts,
            random_reference: o
                .random_reference
                .enabled
                .then(|| o.random_reference.clone()),
            supply_disturbance: o
                .supply_disturbance
                .enabled
                .then(|| o.supply_disturbance.clone()),
            controllers: input
                .controllers
                .iter()
                .map(|c| ControllerInfo {
                    name: c.name.clone(),
                    shipped: c.shipped,
                })
                .collect(),
        };
        Ok(Campaign {
            input,
            compiled,
            header,
        })
    }

    pub fn header(&self) -> &CampaignHeader {
        &self.header
    }

    pub fn input(&self) -> &CampaignInput {
        &self.input
    }

    /// Draws valve `index` (without running it).
    pub fn draw(&self, index: usize) -> ValveDraw {
        sample::draw(
            &self.input.options,
            &self.input.plant,
            &self.input.simulation,
            index,
        )
    }

    /// Runs valve `index`: every controller on every step, random
    /// reference and disturbance test, and the reference check where
    /// `reference_check_every` selects the valve.
    pub fn run_valve(&self, index: usize) -> ValveResult {
        let draw = self.draw(index);
        let mut result = ValveResult {
            index,
            seed: draw.seed,
            parameters: parameter_values(&draw),
            steps: Vec::new(),
            tracking: Vec::new(),
            disturbance: Vec::new(),
            reference_check: None,
            failure: None,
        };
        let mut valve = match SpoolValve::new(draw.plant.clone(), draw.simulation.clone()) {
            Ok(valve) => valve,
            Err(e) => {
                result.failure = Some(e.to_string());
                return result;
            }
        };
        let o = &self.input.options;
        let every = o.reference_check_every;
        let checked = every > 0 && index.is_multiple_of(every);
        let ts = draw.simulation.ts;
        let mut check = None;
        for (c, (controller, compiled)) in self
            .input
            .controllers
            .iter()
            .zip(&self.compiled)
            .enumerate()
        {
            let mut run = |plant: &mut dyn Plant, reference: &[f64], label: &str| {
                let check = (checked && controller.shipped).then_some(&mut check);
                self.checked_run(plant, controller, compiled, reference, check, label)
            };
            for &amplitude in &o.step_amplitudes_mm {
                let outcome = step_reference(amplitude, o.step_time, o.duration, ts)
                    .map_err(|e| e.to_string())
                    .and_then(|r| run(&mut valve, &r, &format!("step {amplitude} mm")));
                let band = o.limits.settling_band(amplitude);
                result.steps.push(match outcome {
                    Ok(log) => outcome_of(c, amplitude, o.step_time, band, log),
                    Err(failure) => StepOutcome {
                        controller: c,
                        amplitude_mm: amplitude,
                        figures: None,
                        saturated_fraction: 0.0,
                        peak_abs_u: 0.0,
                        failure: Some(failure),
                        y: Vec::new(),
                    },
                });
            }
            let random = &o.random_reference;
            for realization in (0..random.seeds_per_valve).filter(|_| random.enabled) {
                let seed = sample::reference_seed(draw.seed, realization);
                let outcome = band_limited_random_reference(
                    random.amplitude_mm,
                    random.bandwidth_hz,
                    random.duration,
                    ts,
                    seed,
                )
                .map_err(|e| e.to_string())
                .and_then(|r| run(&mut valve, &r, &format!("random reference {realization}")));
                let (figures, failure) = match outcome {
                    Ok(log) => (Some(tracking_figures(log)), None),
                    Err(failure) => (None, Some(failure)),
                };
                result.tracking.push(TrackingOutcome {
                    controller: c,
                    realization,
                    seed,
                    figures,
                    failure,
                });
            }
            let d = &o.supply_disturbance;
            if d.enabled {
                let outcome = step_reference(d.setpoint_mm, d.step_time, d.duration, ts)
                    .map_err(|e| e.to_string())
                    .and_then(|r| {
                        let mut plant =
                            SupplyStep::new(&mut valve, d).map_err(|e| e.to_string())?;
                        run(&mut plant, &r, "supply disturbance")
                    });
                result.disturbance.push(match outcome {
                    Ok(log) => disturbance_outcome(c, d, ts, log),
                    Err(failure) => DisturbanceOutcome {
                        controller: c,
                        figures: None,
                        failure: Some(failure),
                        y: Vec::new(),
                    },
                });
            }
        }
        result.reference_check = check;
        result
    }

    /// The interpreted block around `plant`, and with `check` the Rust
    /// reference too, its first difference kept in `check`.
    fn checked_run(
        &self,
        plant: &mut dyn Plant,
        controller: &CampaignController,
        compiled: &Compiled,
        reference: &[f64],
        check: Option<&mut Option<ReferenceCheck>>,
        label: &str,
    ) -> Result<ClosedLoopLog, String> {
        let log = self.interpreted_run(plant, controller, compiled, reference)?;
        if let Some(check) = check {
            let rust = self
                .reference_run(plant, controller, compiled, reference)
                .map_err(|e| e.to_string())?;
            let entry = check.get_or_insert(ReferenceCheck {
                bit_identical: true,
                first_difference: None,
            });
            if let Err(difference) = compare_logs(&log, &rust, label) {
                entry.bit_identical = false;
                entry.first_difference.get_or_insert(difference);
            }
        }
        Ok(log)
    }

    /// The generated ST in the interpreter around the valve.
    fn interpreted_run(
        &self,
        valve: &mut dyn Plant,
        controller: &CampaignController,
        compiled: &Compiled,
        reference: &[f64],
    ) -> Result<ClosedLoopLog, String> {
        let mut block = InterpretedLoopController::new(
            &compiled.program,
            &controller.st_source,
            &controller.codegen,
        )
        .map_err(|e| e.to_string())?
        .named(&controller.st_file_name);
        let log = closed_loop(
            valve,
            &mut block,
            &self.input.interface,
            reference,
            &controller.controller,
        );
        if let Some(error) = block.error() {
            return Err(format!("the interpreter stopped: {error}"));
        }
        log.map_err(|e| e.to_string())
    }

    /// The Rust reference of the same block around the valve.
    fn reference_run(
        &self,
        valve: &mut dyn Plant,
        controller: &CampaignController,
        compiled: &Compiled,
        reference: &[f64],
    ) -> Result<ClosedLoopLog, RobustnessError> {
        let (interface, k) = (&self.input.interface, &controller.controller);
        Ok(match controller.codegen.element_type {
            ElementType::Real => closed_loop(
                valve,
                &mut ReferenceLoopController::<f32>::new(&compiled.ir)?,
                interface,
                reference,
                k,
            )?,
            ElementType::Lreal => closed_loop(
                valve,
                &mut ReferenceLoopController::<f64>::new(&compiled.ir)?,
                interface,
                reference,
                k,
            )?,
        })
    }

    /// Runs the valves `indices` on `threads` threads (at least one);
    /// `progress` is called with the number of valves done after each one.
    /// The result is sorted by index and independent of `threads`.
    pub fn run(
        &self,
        indices: &[usize],
        threads: usize,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Vec<ValveResult> {
        let next = AtomicUsize::new(0);
        let done = AtomicUsize::new(0);
        let threads = threads.clamp(1, indices.len().max(1));
        let mut results: Vec<(usize, ValveResult)> = std::thread::scope(|scope| {
            let workers: Vec<_> = (0..threads)
                .map(|_| {
                    scope.spawn(|| {
                        let mut mine = Vec::new();
                        loop {
                            let position = next.fetch_add(1, Ordering::Relaxed);
                            let Some(&index) = indices.get(position) else {
                                break;
                            };
                            mine.push((position, self.run_valve(index)));
                            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                        }
                        mine
                    })
                })
                .collect();
            workers
                .into_iter()
                .flat_map(|w| match w.join() {
                    Ok(mine) => mine,
                    // A worker panicking is a bug; re-raise it here.
                    Err(panic) => std::panic::resume_unwind(panic),
                })
                .collect()
        });
        results.sort_by_key(|(position, _)| *position);
        results.into_iter().map(|(_, r)| r).collect()
    }

    /// The whole campaign, or one shard of it.
    pub fn results(
        &self,
        shard: Option<Shard>,
        threads: usize,
        progress: &(dyn Fn(usize) + Sync),
    ) -> CampaignResults {
        let valves = self.input.options.valves;
        let indices: Vec<usize> = match shard {
            Some(s) => s.valves(valves),
            None => (0..valves).collect(),
        };
        CampaignResults {
            header: self.header.clone(),
            shard,
            valves: self.run(&indices, threads, progress),
        }
    }
}

/// The figures of one run ([`crate::antiwindup::evaluation`]'s metrics,
/// settled into ± `band` of the amplitude: `PassLimits::settling_band`).
fn outcome_of(
    controller: usize,
    amplitude: f64,
    step_time: f64,
    band: f64,
    log: ClosedLoopLog,
) -> StepOutcome {
    let y: Vec<f32> = log.y.iter().map(|&v| v as f32).collect();
    let metrics = step_metrics_in_band(&log, amplitude, step_time, band);
    let trace = trace_of(log);
    let (figures, failure) = match metrics {
        Ok(m) => (
            Some(StepFigures {
                overshoot_percent: m.overshoot_percent,
                rise_time: m.rise_time,
                settling_time: m.settling_time,
                steady_state_error: m.steady_state_error,
                ripple_amplitude: m.ripple_amplitude,
            }),
            None,
        ),
        Err(e) => (None, Some(e.to_string())),
    };
    StepOutcome {
        controller,
        amplitude_mm: amplitude,
        figures,
        saturated_fraction: trace.saturated_fraction(),
        peak_abs_u: trace.peak_abs_u(),
        failure,
        y,
    }
}

/// The log as a [`Trace`], for its saturation and peak-|u| figures.
fn trace_of(log: ClosedLoopLog) -> Trace {
    Trace {
        label: String::new(),
        t: log.t,
        r: log.r,
        y: log.y,
        u: log.u,
        u_sat: log.u_sat,
    }
}

/// The tracking figures of a random-reference run: the error r − y over
/// the whole run (as the run's own random test,
/// [`crate::antiwindup::evaluation`]).
fn tracking_figures(log: ClosedLoopLog) -> TrackingFigures {
    let trace = trace_of(log);
    let n = trace.r.len().max(1) as f64;
    let errors = trace.r.iter().zip(&trace.y).map(|(r, y)| r - y);
    let (square, peak) = errors.fold((0.0f64, 0.0f64), |(s, p), e| (s + e * e, p.max(e.abs())));
    TrackingFigures {
        rms_error_mm: (square / n).sqrt(),
        peak_error_mm: peak,
        saturated_fraction: trace.saturated_fraction(),
        peak_abs_u: trace.peak_abs_u(),
    }
}

/// The sample at which the supply changes: the first at or after the
/// disturbance time (it acts from that sample's start on).
fn disturbance_sample(test: &SupplyDisturbanceTest, ts: f64) -> usize {
    (test.disturbance_time / ts - 1e-9).ceil().max(0.0) as usize
}

/// The supply pressure after the disturbance of a valve whose supply is
/// `supply`.
pub fn disturbed_supply(supply: f64, test: &SupplyDisturbanceTest) -> f64 {
    supply * (1.0 + test.relative_change)
}

/// A valve whose supply changes at the disturbance sample of `test`; the
/// valve's own supply is restored on every reset and when this is dropped,
/// so the valve's other runs do not see the disturbance.
struct SupplyStep<'a> {
    valve: &'a mut SpoolValve,
    nominal: f64,
    disturbed: f64,
    at: usize,
    sample: usize,
}

impl<'a> SupplyStep<'a> {
    fn new(valve: &'a mut SpoolValve, test: &SupplyDisturbanceTest) -> Result<Self, PlantError> {
        let nominal = valve.params().supply_pressure;
        let disturbed = disturbed_supply(nominal, test);
        // Both pressures checked now, so the switches below cannot fail.
        valve.set_supply_pressure(disturbed)?;
        valve.set_supply_pressure(nominal)?;
        let at = disturbance_sample(test, valve.sample_time());
        Ok(SupplyStep {
            valve,
            nominal,
            disturbed,
            at,
            sample: 0,
        })
    }
}

impl Plant for SupplyStep<'_> {
    fn reset(&mut self) {
        // Checked valid in `new`.
        let _ = self.valve.set_supply_pressure(self.nominal);
        self.valve.reset();
        self.sample = 0;
    }

    fn advance(&mut self, u_applied: f64) -> Result<(), PlantError> {
        if self.sample == self.at {
            self.valve.set_supply_pressure(self.disturbed)?;
        }
        self.sample += 1;
        self.valve.advance(u_applied)
    }

    fn measure(&mut self) -> f64 {
        self.valve.measure()
    }

    fn sample_time(&self) -> f64 {
        self.valve.sample_time()
    }
}

impl Drop for SupplyStep<'_> {
    fn drop(&mut self) {
        let _ = self.valve.set_supply_pressure(self.nominal);
    }
}

/// The figures of a disturbance run (module docs of
/// [`SupplyDisturbanceTest`]).
fn disturbance_outcome(
    controller: usize,
    test: &SupplyDisturbanceTest,
    ts: f64,
    log: ClosedLoopLog,
) -> DisturbanceOutcome {
    let y: Vec<f32> = log.y.iter().map(|&v| v as f32).collect();
    let at = disturbance_sample(test, ts).min(log.y.len());
    let window = ((PRE_DISTURBANCE_WINDOW / ts).round() as usize).clamp(1, at.max(1));
    let before = &log.y[at.saturating_sub(window)..at];
    let after = &log.y[at..];
    if before.is_empty() || after.is_empty() {
        return DisturbanceOutcome {
            controller,
            figures: None,
            failure: Some("the run ends before the disturbance".to_string()),
            y,
        };
    }
    let level = before.iter().sum::<f64>() / before.len() as f64;
    let deviation: Vec<f64> = after.iter().map(|v| (v - level).abs()).collect();
    let peak_deviation_mm = deviation.iter().fold(0.0f64, |m, d| m.max(*d));
    // The last sample outside the band; recovered if that is before the
    // last tenth of the record after the disturbance.
    let last_outside = deviation.iter().rposition(|d| *d > test.recovery_band_mm);
    let tail = (after.len() / 10).max(1);
    let recovery_time = match last_outside {
        None => Some(0.0),
        Some(k) if k + tail < after.len() => Some((k + 1) as f64 * ts),
        Some(_) => None,
    };
    let trace = trace_of(ClosedLoopLog {
        t: log.t[at..].to_vec(),
        r: log.r[at..].to_vec(),
        y: after.to_vec(),
        u: log.u[at..].to_vec(),
        u_sat: log.u_sat[at..].to_vec(),
    });
    DisturbanceOutcome {
        controller,
        figures: Some(DisturbanceFigures {
            peak_deviation_mm,
            recovery_time,
            saturated_fraction: trace.saturated_fraction(),
        }),
        failure: None,
        y,
    }
}

/// Bit-for-bit comparison of two runs' u and y.
fn compare_logs(a: &ClosedLoopLog, b: &ClosedLoopLog, label: &str) -> Result<(), String> {
    if a.u.len() != b.u.len() {
        return Err(format!(
            "{label}: {} samples interpreted, {} in the reference",
            a.u.len(),
            b.u.len()
        ));
    }
    for (name, x, y) in [("u", &a.u, &b.u), ("y", &a.y, &b.y)] {
        if let Some(k) = x
            .iter()
            .zip(y)
            .position(|(p, q)| p.to_bits() != q.to_bits())
        {
            return Err(format!(
                "{label}, sample {k}: {name} = {:e} interpreted, {:e} in the Rust reference",
                x[k], y[k]
            ));
        }
    }
    Ok(())
}

/// Combines the shard files of one campaign into the whole campaign's
/// results; `names` name the files in errors.
pub fn merge(
    shards: Vec<CampaignResults>,
    names: &[String],
) -> Result<CampaignResults, RobustnessError> {
    let name = |i: usize| {
        names
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("#{}", i + 1))
    };
    let Some(first) = shards.first() else {
        return Err(RobustnessError::Merge("no shard files given".to_string()));
    };
    let header = first.header.clone();
    let Some(count) = first.shard.map(|s| s.count) else {
        return Err(RobustnessError::Merge(format!(
            "{}: is a whole campaign, not a shard",
            name(0)
        )));
    };
    let mut seen = vec![None; count];
    for (i, s) in shards.iter().enumerate() {
        if s.header != header {
            return Err(RobustnessError::Merge(format!(
                "{} and {} are shards of different campaigns (config hash {} vs {})",
                name(0),
                name(i),
                header.config_hash,
                s.header.config_hash
            )));
        }
        let Some(shard) = s.shard.filter(|s| s.count == count) else {
            return Err(RobustnessError::Merge(format!(
                "{}: not a shard of {count}",
                name(i)
            )));
        };
        if let Some(j) = seen[shard.index - 1].replace(i) {
            return Err(RobustnessError::Merge(format!(
                "{} and {} are both shard {}/{count}",
                name(j),
                name(i),
                shard.index
            )));
        }
        let expected = shard.valves(header.valves);
        let got: Vec<usize> = s.valves.iter().map(|v| v.index).collect();
        if got != expected {
            return Err(RobustnessError::Merge(format!(
                "{}: shard {}/{count} does not hold its valves",
                name(i),
                shard.index
            )));
        }
    }
    if let Some(missing) = seen.iter().position(Option::is_none) {
        return Err(RobustnessError::Merge(format!(
            "shard {}/{count} is missing",
            missing + 1
        )));
    }
    let mut valves: Vec<ValveResult> = shards.into_iter().flat_map(|s| s.valves).collect();
    valves.sort_by_key(|v| v.index);
    Ok(CampaignResults {
        header,
        shard: None,
        valves,
    })
}
