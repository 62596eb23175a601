//! Simulation of the spool valve: PWM segments, the two integrators, the
//! sensor, and the open-loop experiment.
//!
//! Within one controller sample the duty is held. The PWM edges inside the
//! sample are known in advance, so the sample is cut at them into segments
//! of constant coil state, and each segment is integrated on its own: by
//! default with the adaptive L-stable Rosenbrock method
//! ([`super::rosenbrock`]), or with classical fourth-order Runge–Kutta
//! (`[HNW93]` §II.1, Table 1.2) in equal substeps no longer than
//! [`SimulationOptions::substep`], the reference. The right-hand side is
//! smooth inside each segment except at a few Lipschitz kinks (end-stop
//! contact, spring retainers), so either method keeps its accuracy across
//! the switching.
//!
//! # Accuracy and speed
//!
//! Measured on this project's 2-core machine against the RK4 reference
//! (whose own error, from halving its substep, is 4e-5 mm on the
//! identification experiment and 1e-5 mm in a closed-loop step), the tests
//! in `plant/tests.rs` bounding every difference by a tenth of the sensor
//! noise (5e-4 mm):
//!
//! | run | integrator | max \|Δy\| | steps per sample | real time |
//! |---|---|---|---|---|
//! | identification experiment | RK4, 5e-5 s | reference | 200 | ≈ 225× |
//! | identification experiment | Rosenbrock, `tolerance` 1e-6 | 8e-5 mm | ≈ 45 | ≈ 730× |
//! | closed-loop step (PI, 1.5 mm) | Rosenbrock, 1e-6 | 5e-5 mm | 58 | ≈ 490× |
//! | closed-loop step (PI, 1.5 mm) | Rosenbrock, `closed_loop_tolerance` 1e-5 | 2.4e-4 mm | 30 | ≈ 905× |
//! | the default block's steps, 0.5…2.5 mm | Rosenbrock, 1e-5 | — | 24–31 | 890–1180× (1006× mean) |
//!
//! Open-loop records are simulated at the tighter `tolerance` because the
//! chain downstream of them amplifies differences far below the noise:
//! changing the rounding of the orifice law alone (relative 1e-16 per
//! evaluation) moved the identified parameters by 1e-10 but the W_M fit by
//! 1 % and the shipped controller's reduced order from 6 to 9. Closed-loop
//! runs only judge a controller, on bands of 0.05 mm and more: at 1e-5 the
//! default robustness campaign's percentiles move by less than 0.02
//! percentage points of overshoot and its pass rates not at all, in half
//! the time (`examples/robustness_default.rs`, `benches/plant.rs`).

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use rand::RngExt;

use super::model::{Coils, IterationMatrix, Jacobian, Model, STATES, ValveState};
use super::params::SpoolValveParams;
use super::rosenbrock::{self, StepLimits, StepSize, StiffSystem};
use super::{Plant, PlantError};
use crate::dataset::Dataset;

/// How the plant is simulated and measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationOptions {
    /// Controller sample time (s): the duty is held over it and the output
    /// is sampled once per period. Default 0.01 s `[KMS21]` §2.
    pub ts: f64,
    /// How each piece of constant coil state is integrated. Default
    /// [`Integrator::Rosenbrock`].
    pub integrator: Integrator,
    /// Longest step of [`Integrator::Rk4Reference`] (s); shortened to
    /// [`SpoolValve::stable_substep_limit`] if that is shorter. Default
    /// 5e-5 s (200 substeps per sample, 20 per solenoid time constant),
    /// inside that limit for the default parameters (5.7e-5 s). Unused by
    /// the Rosenbrock integrator.
    pub substep: f64,
    /// Local error tolerance of [`Integrator::Rosenbrock`], relative to the
    /// full scale of each state (stroke, the spool speed that the full
    /// supply flow gives, the pilot pressure range, the armature travel).
    /// Default 1e-6: the open-loop records (identification experiment,
    /// uncertainty records, static characteristic) are simulated this
    /// accurately because the chain downstream amplifies differences far
    /// below the sensor noise (module docs). Unused by the RK4 reference.
    pub tolerance: f64,
    /// The tolerance of the closed-loop runs on the valve (the step tests,
    /// software in the loop, the robustness campaign):
    /// [`SimulationOptions::closed_loop`]. Default 1e-5: half the steps
    /// of 1e-6, with the closed-loop position within 1e-4 mm of the RK4
    /// reference (module docs; a fiftieth of the sensor noise and a
    /// five-hundredth of the campaign's narrowest settling band). Unused by
    /// the RK4 reference.
    pub closed_loop_tolerance: f64,
    /// Standard deviation of the additive Gaussian noise of the position
    /// sensor (mm). Default 0.005 mm (estimate: LVDT demodulator noise
    /// and a 12-bit conversion over ±8 mm, whose step is 3.9 µm).
    pub noise_std_mm: f64,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Position of the PWM carrier at t = 0 as a fraction of its period, in
    /// [0, 1). With 0 every period starts with the coil on at t = 0.
    pub pwm_phase: f64,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            ts: 0.01,
            integrator: Integrator::Rosenbrock,
            substep: 5e-5,
            tolerance: 1e-6,
            closed_loop_tolerance: 1e-5,
            noise_std_mm: 0.005,
            seed: 1,
            pwm_phase: 0.0,
        }
    }
}

/// Most RK4 substeps per sample that [`SimulationOptions::substep`] may
/// ask for (the default asks for 200); `crate::config::limits` bounds the steps of
/// a whole run, with the stability limit of the plant parameters.
pub const MAX_SUBSTEPS_PER_SAMPLE: f64 = 1e5;

impl SimulationOptions {
    /// Checks the options on their own; [`SpoolValve::new`] also checks the
    /// substep against the model's stiffness.
    pub fn validate(&self) -> Result<(), PlantError> {
        let bad = |field, value, reason| {
            Err(PlantError::InvalidOption {
                field,
                value,
                reason,
            })
        };
        if !(self.ts.is_finite() && self.ts > 0.0) {
            return bad("ts", self.ts, "must be finite and positive");
        }
        if !(self.substep.is_finite() && self.substep > 0.0) {
            return bad("substep", self.substep, "must be finite and positive");
        }
        if self.substep > self.ts {
            return bad(
                "substep",
                self.substep,
                "must not exceed the sample time ts",
            );
        }
        if self.ts / self.substep > MAX_SUBSTEPS_PER_SAMPLE {
            return bad(
                "substep",
                self.substep,
                "must be at least ts/100000 (at most 100 000 RK4 steps per sample)",
            );
        }
        for (field, value) in [
            ("tolerance", self.tolerance),
            ("closed_loop_tolerance", self.closed_loop_tolerance),
        ] {
            if !(value > 0.0 && value <= 1e-2) {
                return bad(
                    field,
                    value,
                    "must lie in (0, 0.01] (a fraction of each state's full scale)",
                );
            }
        }
        if !(self.noise_std_mm.is_finite() && self.noise_std_mm >= 0.0) {
            return bad(
                "noise_std_mm",
                self.noise_std_mm,
                "must be finite and not negative",
            );
        }
        if !(0.0..1.0).contains(&self.pwm_phase) {
            return bad("pwm_phase", self.pwm_phase, "must lie in [0, 1)");
        }
        Ok(())
    }
}

impl SimulationOptions {
    /// The options of a closed-loop run: [`SimulationOptions::closed_loop_tolerance`]
    /// in place of the open-loop [`SimulationOptions::tolerance`], all else
    /// kept (applying it twice changes nothing).
    pub fn closed_loop(&self) -> SimulationOptions {
        SimulationOptions {
            tolerance: self.closed_loop_tolerance,
            ..self.clone()
        }
    }
}

/// The integration method for the pieces of constant coil state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Classical RK4 in equal substeps no longer than
    /// [`SimulationOptions::substep`] (`[HNW93]` §II.1): the reference,
    /// bounded by the stability of the stiffest mode rather than by
    /// accuracy (≈ 170–240× real time, module docs).
    Rk4Reference,
    /// The L-stable Rosenbrock method ROS4 of order 4(3) with step-size
    /// control (`[HW96]` §IV.7, `plant/rosenbrock.rs`), meeting
    /// [`SimulationOptions::tolerance`] on every step; the exact Jacobian
    /// comes from the model. Its steps follow accuracy, not the stiff modes.
    Rosenbrock,
}

/// A callback that receives (t, state, coils) after every integration
/// step (every RK4 substep, or every accepted Rosenbrock step).
pub type SubstepObserver<'a> = dyn FnMut(f64, &ValveState, Coils) + 'a;

/// The embedded nonlinear spool valve as a sampled plant.
#[derive(Debug, Clone)]
pub struct SpoolValve {
    params: SpoolValveParams,
    options: SimulationOptions,
    model: Model,
    state: ValveState,
    /// Number of samples advanced since the last reset; time is
    /// `samples · ts`, computed by multiplication so it does not drift.
    samples: u64,
    rng: ChaCha8Rng,
    /// The RK4 step used: the requested one, or the stability limit if
    /// that is shorter.
    substep: f64,
    /// 1/tolerance of each state for the Rosenbrock integrator.
    inverse_tolerances: [f64; STATES],
    /// The coil state of the last segment integrated (none after a reset):
    /// a change starts a transient that the step-size control is told of.
    previous_coils: Option<Coils>,
    /// The Rosenbrock step-size controller, carried from segment to segment
    /// and from sample to sample (reset with the valve).
    step_size: StepSize,
    /// Steps taken since the last reset.
    counts: StepCounts,
    /// Volume each chamber (A, B) has filled with released air and vapour
    /// since the last reset (m³).
    cavitated: [f64; 2],
    /// Segment boundaries of the current sample (reused, no allocation per
    /// sample after the first).
    breakpoints: Vec<f64>,
}

/// Fraction of the PWM period below which two edges count as one.
const EDGE_MERGE: f64 = 1e-9;

/// |λ·h| allowed for the bound on the fastest mode. RK4 is stable on the
/// negative real axis to −2.785 and on the imaginary axis to ±2√2 ≈ ±2.83
/// (`[HNW96]` §IV.2, Fig. 2.1); the stiff modes here are real or well
/// damped, and the bound they are compared with is an over-estimate.
const STABLE_STEP_PRODUCT: f64 = 2.7;

impl SpoolValve {
    /// A valve at rest in neutral (coils off, chambers vented).
    pub fn new(params: SpoolValveParams, options: SimulationOptions) -> Result<Self, PlantError> {
        params.validate()?;
        options.validate()?;
        let substep = options.substep.min(stable_substep_limit(&params));
        let model = Model::new(&params);
        let state = ValveState::at_rest(&params);
        let rng = ChaCha8Rng::seed_from_u64(options.seed);
        let inverse_tolerances = model
            .error_scale()
            .map(|scale| 1.0 / (options.tolerance * scale));
        Ok(SpoolValve {
            params,
            options,
            model,
            state,
            samples: 0,
            rng,
            substep,
            inverse_tolerances,
            previous_coils: None,
            step_size: StepSize::new(substep),
            counts: StepCounts::default(),
            cavitated: [0.0; 2],
            breakpoints: Vec::with_capacity(8),
        })
    }

    /// The current continuous state.
    pub fn state(&self) -> &ValveState {
        &self.state
    }

    /// The parameters the valve was built with.
    pub fn params(&self) -> &SpoolValveParams {
        &self.params
    }

    /// The simulation options the valve was built with.
    pub fn options(&self) -> &SimulationOptions {
        &self.options
    }

    /// The RK4 step in use (s).
    pub fn substep(&self) -> f64 {
        self.substep
    }

    /// Integration steps taken since the last reset.
    pub fn step_counts(&self) -> StepCounts {
        self.counts
    }

    /// Volume (m³) that chambers A and B have filled with released air and
    /// vapour since the last reset: the oil their pressure floor stands in
    /// for. With it the oil balance ∫(Q_in − Q_out) dt + V_cav = ΔV + ∫V/β dp
    /// holds at all times (with the RK4 reference to its quadrature; the
    /// Rosenbrock integrator, which holds the floor in its equations,
    /// counts the volume to first order in its step).
    pub fn cavitated_volume(&self) -> [f64; 2] {
        self.cavitated
    }

    /// Simulated time since the last reset (s).
    pub fn time(&self) -> f64 {
        self.samples as f64 * self.options.ts
    }

    /// The longest RK4 step that keeps every linearised mode of the model
    /// inside RK4's stability region, from a bound on the fastest mode (s).
    /// A longer [`SimulationOptions::substep`] is shortened to it.
    pub fn stable_substep_limit(params: &SpoolValveParams) -> f64 {
        stable_substep_limit(params)
    }

    /// Like [`Plant::advance`], and calls `observer(t, state, coils)` after
    /// every RK4 substep, so that the fine-step trajectory (ripple, flows)
    /// can be inspected.
    pub fn advance_traced(
        &mut self,
        u_applied: f64,
        observer: &mut SubstepObserver<'_>,
    ) -> Result<(), PlantError> {
        self.integrate_sample(u_applied, Some(observer))
    }

    fn integrate_sample(
        &mut self,
        u_applied: f64,
        mut observer: Option<&mut SubstepObserver<'_>>,
    ) -> Result<(), PlantError> {
        if !u_applied.is_finite() {
            return Err(PlantError::NonFiniteInput {
                time: self.time(),
                value: u_applied,
            });
        }
        let u = u_applied.clamp(-1.0, 1.0);
        let duty = u.abs();
        let energised = Coils {
            left: u > 0.0,
            right: u < 0.0,
        };
        let released = Coils {
            left: false,
            right: false,
        };
        let t0 = self.time();
        let t1 = (self.samples + 1) as f64 * self.options.ts;
        let period = 1.0 / self.params.pwm_frequency;
        let phase = self.options.pwm_phase;
        pwm_breakpoints(t0, t1, period, phase, duty, &mut self.breakpoints);

        let mut x = self.state.to_array();
        for w in 0..self.breakpoints.len().saturating_sub(1) {
            let (a, b) = (self.breakpoints[w], self.breakpoints[w + 1]);
            // The coil state is constant on (a, b); read it at the middle.
            let carrier = ((0.5 * (a + b)) / period + phase).fract();
            let coils = if carrier < duty { energised } else { released };
            match self.options.integrator {
                Integrator::Rk4Reference => {
                    self.rk4_segment(&mut x, a, b, coils, &mut observer);
                }
                Integrator::Rosenbrock => {
                    self.rosenbrock_segment(&mut x, a, b, coils, &mut observer)?;
                }
            }
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(PlantError::Diverged { time: t1 });
        }
        self.state = ValveState::from_array(&x);
        self.samples += 1;
        Ok(())
    }

    /// Integrates (a, b) with RK4 in equal substeps of at most the stable
    /// substep.
    fn rk4_segment(
        &mut self,
        x: &mut [f64; STATES],
        a: f64,
        b: f64,
        coils: Coils,
        observer: &mut Option<&mut SubstepObserver<'_>>,
    ) {
        let steps = ((b - a) / self.substep).ceil().max(1.0);
        let h = (b - a) / steps;
        for i in 0..steps as u64 {
            *x = rk4_step(&self.model, x, h, coils);
            self.project_cavitation(x);
            if let Some(observe) = observer.as_mut() {
                observe(a + (i + 1) as f64 * h, &ValveState::from_array(x), coils);
            }
        }
        self.counts.accepted += steps as u64;
    }

    /// Integrates (a, b) with the adaptive Rosenbrock method.
    fn rosenbrock_segment(
        &mut self,
        x: &mut [f64; STATES],
        a: f64,
        b: f64,
        coils: Coils,
        observer: &mut Option<&mut SubstepObserver<'_>>,
    ) -> Result<(), PlantError> {
        let segment = Segment {
            model: &self.model,
            coils,
        };
        let limits = StepLimits {
            min_step: MIN_STEP,
            max_step: self.options.ts,
        };
        let switched = self.previous_coils != Some(coils);
        self.previous_coils = Some(coils);
        let cavitated = &mut self.cavitated;
        let mut t_previous = a;
        let counts = rosenbrock::integrate(
            &segment,
            x,
            (a, b),
            &self.inverse_tolerances,
            &mut self.step_size,
            limits,
            switched,
            |t, y| {
                // What a chamber held on the floor lacked over the step
                // (its rate at the step's end, first order in the step),
                // plus what a stage's undershoot below the floor stands for.
                let rates = segment.model.cavitation_rate(y);
                let [a, b] = segment.model.cavitate_both(y);
                cavitated[0] += a + (t - t_previous) * rates[0];
                cavitated[1] += b + (t - t_previous) * rates[1];
                t_previous = t;
                if let Some(observe) = observer.as_mut() {
                    observe(t, &ValveState::from_array(y), coils);
                }
            },
        )
        .map_err(|failure| match failure {
            rosenbrock::Failure::StepTooSmall { time, step } => {
                PlantError::StepTooSmall { time, step }
            }
            rosenbrock::Failure::NonFinite { time } => PlantError::Diverged { time },
        })?;
        self.counts.accepted += counts.accepted;
        self.counts.rejected += counts.rejected;
        Ok(())
    }

    /// The cavitation floor is a one-sided constraint, applied by projection
    /// after every step: a stiff penalty in the right-hand side would leave
    /// RK4's stability region.
    fn project_cavitation(&mut self, x: &mut [f64; STATES]) {
        let [a, b] = self.model.cavitate_both(x);
        self.cavitated[0] += a;
        self.cavitated[1] += b;
    }

    /// Changes the pilot supply pressure from now on, the state kept: a
    /// supply that sags or recovers during a run (a disturbance input).
    /// The integrator keeps the error scales it was built with, so the
    /// change does not also change how accurately the run is computed.
    /// [`Plant::reset`] keeps the pressure in force (and
    /// [`SpoolValve::params`] reports it): a caller that wants the former
    /// one back sets it again. The error names the parameter if the
    /// pressure is not a valid supply.
    pub fn set_supply_pressure(&mut self, pressure: f64) -> Result<(), PlantError> {
        let params = SpoolValveParams {
            supply_pressure: pressure,
            ..self.params.clone()
        };
        params.validate()?;
        self.model = Model::new(&params);
        self.params = params;
        Ok(())
    }

    /// Flows through the micro valves in the current state.
    pub fn flows(&self) -> super::model::ChamberFlows {
        self.model.flows(&self.state)
    }

    #[cfg(test)]
    pub(crate) fn model(&self) -> &Model {
        &self.model
    }
}

/// Steps of the integrator: RK4 substeps, or accepted and rejected
/// Rosenbrock steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepCounts {
    pub accepted: u64,
    pub rejected: u64,
}

/// Shortest Rosenbrock step (s) before the integrator gives up: far below
/// any time scale of the model (the fastest mode is ≈ 2e-5 s).
const MIN_STEP: f64 = 1e-10;

/// One piece of constant coil state as a stiff system for the Rosenbrock
/// kernel.
struct Segment<'a> {
    model: &'a Model,
    coils: Coils,
}

impl StiffSystem<STATES> for Segment<'_> {
    type Jacobian = Jacobian;
    type Factor = IterationMatrix;

    #[inline]
    fn derivative(&self, y: &[f64; STATES]) -> [f64; STATES] {
        self.model.derivative_on_floor(y, self.coils)
    }

    #[inline]
    fn linearise(&self, y: &[f64; STATES]) -> ([f64; STATES], Jacobian) {
        self.model.linearise_on_floor(y, self.coils)
    }

    #[inline]
    fn factor(&self, jacobian: &Jacobian, g: f64) -> Option<IterationMatrix> {
        jacobian.factor(g)
    }

    #[inline]
    fn solve(&self, factor: &IterationMatrix, r: &[f64; STATES]) -> [f64; STATES] {
        factor.solve(r)
    }
}

impl Plant for SpoolValve {
    fn reset(&mut self) {
        self.state = ValveState::at_rest(&self.params);
        self.samples = 0;
        self.cavitated = [0.0; 2];
        self.step_size = StepSize::new(self.substep);
        self.previous_coils = None;
        self.counts = StepCounts::default();
        self.rng = ChaCha8Rng::seed_from_u64(self.options.seed);
    }

    fn advance(&mut self, u_applied: f64) -> Result<(), PlantError> {
        self.integrate_sample(u_applied, None)
    }

    fn measure(&mut self) -> f64 {
        let noise = if self.options.noise_std_mm > 0.0 {
            let z: f64 = self.rng.sample(StandardNormal);
            self.options.noise_std_mm * z
        } else {
            0.0
        };
        self.state.position_mm() + noise
    }

    fn sample_time(&self) -> f64 {
        self.options.ts
    }
}

/// One classical RK4 step (`[HNW93]` §II.1).
#[inline]
fn rk4_step(model: &Model, x: &[f64; STATES], h: f64, coils: Coils) -> [f64; STATES] {
    let shifted = |base: &[f64; STATES], k: &[f64; STATES], c: f64| {
        let mut out = *base;
        for (o, ki) in out.iter_mut().zip(k) {
            *o += c * ki;
        }
        out
    };
    let k1 = model.derivative(x, coils);
    let k2 = model.derivative(&shifted(x, &k1, 0.5 * h), coils);
    let k3 = model.derivative(&shifted(x, &k2, 0.5 * h), coils);
    let k4 = model.derivative(&shifted(x, &k3, h), coils);
    let mut out = *x;
    for i in 0..STATES {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

/// Fills `out` with t0, the PWM edges strictly inside (t0, t1), and t1.
/// The coil is on while the carrier position frac(t/P + phase) is below the
/// duty (edge-aligned PWM: each period starts with the on time).
fn pwm_breakpoints(t0: f64, t1: f64, period: f64, phase: f64, duty: f64, out: &mut Vec<f64>) {
    out.clear();
    out.push(t0);
    if duty > 0.0 && duty < 1.0 {
        let first = (t0 / period + phase).floor() as i64;
        let last = (t1 / period + phase).ceil() as i64;
        let merge = EDGE_MERGE * period;
        for n in first..=last {
            for edge in [
                (n as f64 - phase) * period,
                (n as f64 + duty - phase) * period,
            ] {
                if edge > t0 + merge && edge < t1 - merge {
                    out.push(edge);
                }
            }
        }
        out.sort_by(f64::total_cmp);
    }
    out.push(t1);
}

/// The longest stable RK4 substep: [`STABLE_STEP_PRODUCT`] over an estimate
/// of the fastest mode, the root sum of squares of the rates of the stiff
/// subsystems, each from its linearisation (`[Mer67]` ch. 5 for the
/// hydraulic spring β·A²·(1/V_A + 1/V_B)). The coupled modes are faster
/// than any subsystem alone, and the root sum of squares covers that; it is
/// not a proven bound, so the tests check it against the eigenvalues of the
/// Jacobian along a run through all regimes (for the defaults the estimate
/// is 4.7e4 rad/s, the fastest mode found 3.4e4 rad/s).
fn stable_substep_limit(p: &SpoolValveParams) -> f64 {
    let area = p.spool_area();
    let m = p.moving_mass;
    // Hydraulic spring with the spool at an end stop (smallest volume on one
    // side), plus the mechanical springs acting at the same time.
    let v_small = p.dead_volume;
    let v_large = p.dead_volume + 2.0 * area * p.stroke;
    let hydraulic = p.bulk_modulus * area * area * (1.0 / v_small + 1.0 / v_large);
    let stiffness = hydraulic + p.end_stop_stiffness.max(p.centring_contact_stiffness);
    // Damping of all friction terms at once (the smoothed Coulomb law has
    // the slope F_c/v_c at rest). A mass-spring-damper has |λ| = √(k/m)
    // when underdamped and |λ| < c/m when overdamped.
    let damping = p.viscous_friction + p.end_stop_damping + p.coulomb_friction / p.coulomb_velocity;
    let mechanical = (stiffness / m).sqrt().max(damping / m);
    // A chamber at the smallest volume, its valves in their laminar region:
    // rate β/V·dQ/dp. The two valves of a chamber share one armature and
    // their openings add up to one full bore.
    let laminar_slope = p.discharge_coefficient
        * p.micro_valve_area()
        * (2.0 / (p.oil_density * p.laminar_transition_pressure)).sqrt();
    let venting = p.bulk_modulus / v_small * laminar_slope;
    let solenoid = 1.0
        / p.solenoid_on_time_constant
            .min(p.solenoid_off_time_constant);
    let fastest = (mechanical * mechanical + venting * venting + solenoid * solenoid).sqrt();
    STABLE_STEP_PRODUCT / fastest
}

/// Runs an open-loop experiment from the plant's current state: at each
/// sample k the output `y[k]` is measured, then `u[k]` (saturated to [−1, 1])
/// is held for one sample period. Returns the saturated input and the
/// measured output. Call [`Plant::reset`] first for an experiment from
/// rest.
pub fn simulate_open_loop(plant: &mut dyn Plant, u: &[f64]) -> Result<Dataset, PlantError> {
    let mut applied = Vec::with_capacity(u.len());
    let mut measured = Vec::with_capacity(u.len());
    for (k, &uk) in u.iter().enumerate() {
        if !uk.is_finite() {
            return Err(PlantError::NonFiniteInput {
                time: k as f64 * plant.sample_time(),
                value: uk,
            });
        }
        let u_sat = uk.clamp(-1.0, 1.0);
        measured.push(plant.measure());
        plant.advance(u_sat)?;
        applied.push(u_sat);
    }
    Ok(Dataset::new(plant.sample_time(), applied, measured)?)
}

/// The static characteristic: for each constant duty in `duties`, the
/// spool position (mm) that a fresh, noise-free valve settles to after
/// `settle_time` seconds, averaged (time-weighted by the trapezoidal rule
/// over every integration step) across the next 0.1 s, so that the PWM ripple averages out (exactly for
/// carriers that fit a whole number of periods in 0.1 s, such as 100 Hz).
pub fn static_characteristic(
    params: &SpoolValveParams,
    sim: &SimulationOptions,
    duties: &[f64],
    settle_time: f64,
) -> Result<Vec<f64>, PlantError> {
    if !(settle_time.is_finite() && settle_time >= 0.0) {
        return Err(PlantError::InvalidExperiment {
            field: "settle_time",
            value: settle_time,
            reason: "must be finite and not negative",
        });
    }
    let options = SimulationOptions {
        noise_std_mm: 0.0,
        ..sim.clone()
    };
    let settle_samples = (settle_time / options.ts).ceil() as u64;
    let average_samples = (0.1 / options.ts).ceil().max(1.0) as u64;
    duties
        .iter()
        .map(|&duty| {
            let mut valve = SpoolValve::new(params.clone(), options.clone())?;
            for _ in 0..settle_samples {
                valve.advance(duty)?;
            }
            let (mut t_prev, mut x_prev) = (valve.time(), valve.state().position);
            let mut area = 0.0;
            let mut span = 0.0;
            let mut accumulate = |t: f64, s: &ValveState, _: Coils| {
                area += 0.5 * (t - t_prev) * (s.position + x_prev);
                span += t - t_prev;
                (t_prev, x_prev) = (t, s.position);
            };
            for _ in 0..average_samples {
                valve.advance_traced(duty, &mut accumulate)?;
            }
            Ok(1e3 * area / span)
        })
        .collect()
}
