//! The `[robustness]` config section: how many valves, drawn how, and the
//! tests each runs.
//!
//! Each entry of `[robustness.parameters]` is a [`Spread`] around the
//! nominal value of `[plant]` (or `[simulation]` for the sensor noise and
//! the PWM phase): half-width (uniform) or σ (normal, truncated at ±3σ) of
//! `relative · |nominal| + absolute`. The defaults, and where each comes
//! from, are on the fields of [`ParameterSpreads`].

use serde::{Deserialize, Serialize};

use super::RobustnessError;
use crate::plant::SimulationOptions;

/// The shape of a spread.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    /// Uniform over nominal ± width: a tolerance band.
    Uniform,
    /// Gaussian with σ = width, redrawn beyond ±3σ so every valve stays
    /// physical.
    Normal,
}

/// Largest |z| a normal draw may take (in σ).
pub const NORMAL_TRUNCATION: f64 = 3.0;

/// The spread of one parameter: width = `relative · |nominal| + absolute`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Spread {
    pub distribution: Distribution,
    /// Width as a fraction of the nominal value.
    pub relative: f64,
    /// Width in the parameter's unit.
    pub absolute: f64,
}

impl Default for Spread {
    fn default() -> Self {
        Spread::uniform(0.0)
    }
}

impl Spread {
    /// A uniform relative tolerance ± `relative`.
    pub const fn uniform(relative: f64) -> Self {
        Spread {
            distribution: Distribution::Uniform,
            relative,
            absolute: 0.0,
        }
    }

    const fn uniform_absolute(absolute: f64) -> Self {
        Spread {
            distribution: Distribution::Uniform,
            relative: 0.0,
            absolute,
        }
    }

    /// The width around `nominal`.
    pub fn width(&self, nominal: f64) -> f64 {
        self.relative * nominal.abs() + self.absolute
    }

    /// The largest |z| of a draw: 1 (uniform) or [`NORMAL_TRUNCATION`].
    pub fn reach(&self) -> f64 {
        match self.distribution {
            Distribution::Uniform => 1.0,
            Distribution::Normal => NORMAL_TRUNCATION,
        }
    }

    /// `nominal + width · z`; exactly `nominal` for a zero width.
    pub fn apply(&self, nominal: f64, z: f64) -> f64 {
        let width = self.width(nominal);
        if width == 0.0 {
            nominal
        } else {
            nominal + width * z
        }
    }

    fn is_zero(&self) -> bool {
        self.width(1.0) == 0.0
    }
}

/// The spreads of the physical parameters (`[robustness.parameters]`).
///
/// Where a default says "estimate", it is a tolerance of the order that
/// manufacturers' data sheets and the textbooks give for such a part, not a
/// measured spread of PVE actuators (none is published); a user with
/// incoming-inspection data sets their own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParameterSpreads {
    /// Pilot supply pressure (Pa). Default ±10 % uniform (estimate: the
    /// 13.5 bar pilot supply `[PVE]` comes from a pressure-reducing valve;
    /// its setting tolerance and its sag under the pilot flow of four micro
    /// valves).
    pub supply_pressure: Spread,
    /// Oil temperature (K) around [`NOMINAL_OIL_TEMPERATURE_C`], at which the
    /// nominal `viscous_friction` and `bulk_modulus` hold. Default ±20 K
    /// uniform (20–60 °C: a mobile machine from a cold start to its working
    /// temperature). Scales the viscous friction with the kinematic
    /// viscosity of ISO VG 46 oil (`[D341]`) and the bulk modulus by
    /// [`BULK_MODULUS_TEMPERATURE_COEFFICIENT`] per kelvin.
    pub oil_temperature: Spread,
    /// Viscous friction (N·s/m), at a given temperature. Default ±20 %
    /// uniform (estimate: Petroff shear goes with 1/clearance, and a 10 µm
    /// film has a few µm of bore and spool tolerance).
    pub viscous_friction: Spread,
    /// Coulomb friction (N). Default ±50 % uniform (estimate:
    /// contamination, surface finish, side load).
    pub coulomb_friction: Spread,
    /// Effective bulk modulus (Pa), at a given temperature. Default ±30 %
    /// uniform (entrained air lowers the effective modulus strongly,
    /// `[Mer67]` ch. 2; the nominal 1 GPa already assumes some air).
    pub bulk_modulus: Spread,
    /// Centring spring rate (N/m). Default ±10 % uniform (estimate: the
    /// rate tolerance of commercial compression springs).
    pub spring_rate: Spread,
    /// Spring preload (N). Default ±15 % uniform (estimate: rate tolerance
    /// plus the installed-length tolerance).
    pub spring_preload: Spread,
    /// Moving mass (kg). Default ±5 % uniform (estimate: the spring's share
    /// and the retainers).
    pub moving_mass: Spread,
    /// Micro-valve bore diameter (m). Default ±5 % uniform (estimate:
    /// ±0.04 mm on the 0.8 mm bore).
    pub micro_valve_diameter: Spread,
    /// Solenoid time constant while switching on (s). Default ±20 %
    /// uniform (estimate: coil resistance rises 0.39 %/K in copper over the
    /// temperature window; supply-voltage tolerance).
    pub solenoid_on_time_constant: Spread,
    /// Solenoid time constant while switching off (s). Default ±20 %
    /// uniform (as `solenoid_on_time_constant`).
    pub solenoid_off_time_constant: Spread,
    /// Standard deviation of the position sensor noise (mm). Default
    /// ±50 % uniform (estimate: LVDT demodulators and their wiring differ).
    pub sensor_noise: Spread,
    /// Phase of the PWM carrier at t = 0 (fraction of its period, wrapped
    /// into [0, 1)). Default ±0.5 uniform: any phase, as the valve
    /// electronics' carrier runs free of the PLC cycle.
    pub pwm_phase: Spread,
    /// Each valve its own sensor-noise sequence (seeded from the valve's
    /// seed). Default true; false gives every valve `simulation.seed`.
    pub independent_noise: bool,
}

/// The temperature at which the nominal plant's viscous friction and bulk
/// modulus hold (°C): 40 °C, the reference temperature of the ISO viscosity
/// grades (ISO 3448).
pub const NOMINAL_OIL_TEMPERATURE_C: f64 = 40.0;

/// Relative change of the bulk modulus per kelvin: −0.4 %/K (estimate of
/// the order of the decrease that `[Mer67]` ch. 2 shows for mineral oil).
pub const BULK_MODULUS_TEMPERATURE_COEFFICIENT: f64 = -0.004;

/// Coldest and hottest oil the viscosity law is used for (°C): the range
/// over which the ASTM D341 chart is drawn for mineral oils.
pub const OIL_TEMPERATURE_RANGE_C: (f64, f64) = (-20.0, 120.0);

impl Default for ParameterSpreads {
    fn default() -> Self {
        ParameterSpreads {
            supply_pressure: Spread::uniform(0.10),
            oil_temperature: Spread::uniform_absolute(20.0),
            viscous_friction: Spread::uniform(0.20),
            coulomb_friction: Spread::uniform(0.50),
            bulk_modulus: Spread::uniform(0.30),
            spring_rate: Spread::uniform(0.10),
            spring_preload: Spread::uniform(0.15),
            moving_mass: Spread::uniform(0.05),
            micro_valve_diameter: Spread::uniform(0.05),
            solenoid_on_time_constant: Spread::uniform(0.20),
            solenoid_off_time_constant: Spread::uniform(0.20),
            sensor_noise: Spread::uniform(0.50),
            pwm_phase: Spread::uniform_absolute(0.5),
            independent_noise: true,
        }
    }
}

impl ParameterSpreads {
    /// Every spread with its key, in the order a valve draws them (fixed:
    /// a new key is appended, so existing campaigns keep their valves).
    pub fn entries(&self) -> [(&'static str, &Spread); 13] {
        [
            ("supply_pressure", &self.supply_pressure),
            ("oil_temperature", &self.oil_temperature),
            ("viscous_friction", &self.viscous_friction),
            ("coulomb_friction", &self.coulomb_friction),
            ("bulk_modulus", &self.bulk_modulus),
            ("spring_rate", &self.spring_rate),
            ("spring_preload", &self.spring_preload),
            ("moving_mass", &self.moving_mass),
            ("micro_valve_diameter", &self.micro_valve_diameter),
            ("solenoid_on_time_constant", &self.solenoid_on_time_constant),
            (
                "solenoid_off_time_constant",
                &self.solenoid_off_time_constant,
            ),
            ("sensor_noise", &self.sensor_noise),
            ("pwm_phase", &self.pwm_phase),
        ]
    }

    /// No parameter varies (the noise sequence may still).
    pub fn all_zero(&self) -> bool {
        self.entries().iter().all(|(_, s)| s.is_zero())
    }
}

/// What counts as a pass (`[robustness.limits]`). Where `[design_check]`
/// sets `max_overshoot_percent` or `max_settling_time` (limits on the
/// linear step), the stricter of the two applies.
///
/// A step is settled once the measured position stays within ± the larger
/// of 2 % of the step and `min_settling_band_mm` of it, for at least the
/// last tenth of the run after the step; a step that does not settle
/// within the run fails whether or not `max_settling_time` is set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PassLimits {
    /// Overshoot (% of the step). Default 20 % (what the paper's plain
    /// controller reaches at 2.5 mm, `[KMS21]` Fig. 12, and its authors
    /// did not dare on the bench).
    pub max_overshoot_percent: f64,
    /// Settling time after the step (s, optional). Default none: neither
    /// the paper nor `[design_check]` sets one, and the default controller
    /// creeps into the band over 0.5–1.4 s (its integral action; see
    /// README), so any number here is the application's, not muplc's.
    pub max_settling_time: Option<f64>,
    /// The narrowest settling band (mm). Default 0.05 mm: the PWM ripple
    /// of the micro valves and the sensor noise give the measured position
    /// of a settled valve a peak-to-peak of up to 0.047 mm (measured over
    /// 100 default valves), so a ±2 % band of a 0.5 mm step (±0.01 mm)
    /// cannot be held by any controller; 0.05 mm is also
    /// `max_steady_state_error_mm`.
    pub min_settling_band_mm: f64,
    /// |steady-state error| (mm). Default 0.05 mm (1 % of the largest
    /// default step's stroke share; ten sensor-noise σ).
    pub max_steady_state_error_mm: f64,
    /// Peak-to-peak output over the final window (mm): a limit cycle, or
    /// noise. Default 0.1 mm (about 20 σ of the default sensor noise, so
    /// noise alone passes).
    pub max_limit_cycle_mm: f64,
}

impl Default for PassLimits {
    fn default() -> Self {
        PassLimits {
            max_overshoot_percent: 20.0,
            max_settling_time: None,
            min_settling_band_mm: 0.05,
            max_steady_state_error_mm: 0.05,
            max_limit_cycle_mm: 0.1,
        }
    }
}

impl PassLimits {
    /// The settling band for a step of `amplitude_mm`, as a fraction of it.
    pub fn settling_band(&self, amplitude_mm: f64) -> f64 {
        (self.min_settling_band_mm / amplitude_mm.abs()).max(0.02)
    }
}

/// The random-reference test (`[robustness.random_reference]`): each
/// controller tracks a band-limited random position reference
/// ([`crate::plant::band_limited_random_reference`]), the shape of the
/// run's own random test (`[evaluation.random_reference]`) but shorter, as
/// it runs on every valve. Figures: RMS and peak tracking error, the share
/// of time saturated, peak |u|.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomReferenceTest {
    /// Run it. Default true.
    pub enabled: bool,
    /// Largest |r| (mm). Default 2.0 (as `[evaluation.random_reference]`).
    pub amplitude_mm: f64,
    /// Low-pass corner (Hz). Default 1.0 (as `[evaluation.random_reference]`).
    pub bandwidth_hz: f64,
    /// Length (s). Default 3.0: three corner periods, enough for the error
    /// statistics of a loop whose closed-loop band (≈ 10 rad/s) is well above
    /// the corner, at a third of the run's own 10 s.
    pub duration: f64,
    /// References per valve, each from its own seed (drawn from the valve's
    /// seed, so the plain and the anti-windup controller of a valve track
    /// the same ones). Default 1.
    pub seeds_per_valve: usize,
}

impl Default for RandomReferenceTest {
    fn default() -> Self {
        RandomReferenceTest {
            enabled: true,
            amplitude_mm: 2.0,
            bandwidth_hz: 1.0,
            duration: 3.0,
            seeds_per_valve: 1,
        }
    }
}

/// The supply-pressure disturbance test (`[robustness.supply_disturbance]`):
/// the loop holds `setpoint_mm` (stepped to at `step_time`), and at
/// `disturbance_time` the pilot supply of the valve changes by
/// `relative_change` of its (drawn) value, in one sample: a pressure-reducing
/// valve that sags when another consumer opens. Figures: the peak deviation
/// of the position from its mean over the 0.1 s before the disturbance, the
/// recovery time (after which it stays within `recovery_band_mm` of that
/// mean), the share of time saturated after the disturbance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupplyDisturbanceTest {
    /// Run it. Default false (it adds a 2 s run per controller and valve,
    /// a third to the campaign's time).
    pub enabled: bool,
    /// The position held (mm). Default 1.5 (mid-range of the step set).
    pub setpoint_mm: f64,
    /// Time of the setpoint step (s). Default 0.1.
    pub step_time: f64,
    /// Time of the supply change (s). Default 1.0 (the creep toward the
    /// setpoint is nearly over: see README).
    pub disturbance_time: f64,
    /// Relative change of the supply pressure. Default −0.2 (a 20 % sag,
    /// twice the default ±10 % spread of its setting).
    pub relative_change: f64,
    /// Length of the run (s). Default 2.0 (1 s after the disturbance).
    pub duration: f64,
    /// Band around the pre-disturbance position that counts as recovered
    /// (mm). Default 0.05 mm (as `limits.max_steady_state_error_mm`).
    pub recovery_band_mm: f64,
}

impl Default for SupplyDisturbanceTest {
    fn default() -> Self {
        SupplyDisturbanceTest {
            enabled: false,
            setpoint_mm: 1.5,
            step_time: 0.1,
            disturbance_time: 1.0,
            relative_change: -0.2,
            duration: 2.0,
            recovery_band_mm: 0.05,
        }
    }
}

/// The window before the disturbance whose mean position the deviation is
/// measured from (s).
pub const PRE_DISTURBANCE_WINDOW: f64 = 0.1;

/// The `[robustness]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobustnessOptions {
    /// Number of valves drawn. Default 1000.
    pub valves: usize,
    /// Seed of the campaign; valve k draws from its own stream of it.
    pub seed: u64,
    /// Step amplitudes (mm), each run from rest. Default the paper's Fig. 12
    /// set, 0.5 to 2.5 mm.
    pub step_amplitudes_mm: Vec<f64>,
    /// Time of the step (s). Default 0.1.
    pub step_time: f64,
    /// Length of each step run (s). Default 2.0: the default controller
    /// creeps into its settling band in up to 1.4 s, and a step must stay
    /// there for the last tenth of the run to count as settled; the final
    /// fifth is the steady-state window.
    pub duration: f64,
    /// Every how many valves the shipped controller also runs as the Rust
    /// f32 reference, which must give bit-identical trajectories (0: none).
    /// Default 50 (20 of 1000 valves).
    pub reference_check_every: usize,
    /// How many of the worst valves the report lists. Default 10.
    pub worst_listed: usize,
    /// Directory of the campaign's report; `{name}` is the run's name.
    /// Default `muplc-out/{name}-robustness` (beside the run's report,
    /// which owns its own directory).
    pub report_dir: String,
    /// `muplc run` also runs the campaign on the shipped controller after
    /// the design check and puts its section (and its files, under
    /// `robustness/`) in the run's report. Default false (the run stays as
    /// fast as without it). The pass rate is reported, not a gate: the PLC
    /// files are written whatever it is (the design check gates them).
    pub in_run: bool,
    pub random_reference: RandomReferenceTest,
    pub supply_disturbance: SupplyDisturbanceTest,
    pub limits: PassLimits,
    pub parameters: ParameterSpreads,
}

impl Default for RobustnessOptions {
    fn default() -> Self {
        RobustnessOptions {
            valves: 1000,
            seed: 17,
            step_amplitudes_mm: vec![0.5, 1.0, 1.5, 2.0, 2.5],
            step_time: 0.1,
            duration: 2.0,
            reference_check_every: 50,
            worst_listed: 10,
            report_dir: "muplc-out/{name}-robustness".to_string(),
            in_run: false,
            random_reference: RandomReferenceTest::default(),
            supply_disturbance: SupplyDisturbanceTest::default(),
            limits: PassLimits::default(),
            parameters: ParameterSpreads::default(),
        }
    }
}

/// Most valves a campaign may draw.
pub const MAX_VALVES: usize = 1_000_000;
/// Most step amplitudes.
pub const MAX_AMPLITUDES: usize = 20;
/// Longest step run (s).
pub const MAX_DURATION: f64 = 60.0;

impl RobustnessOptions {
    /// Checks every key on its own (the module root's `validate` also
    /// checks the plant at the ends of each spread); the error names the
    /// key.
    pub(super) fn validate_keys(&self, sim: &SimulationOptions) -> Result<(), RobustnessError> {
        let bad = |key: &str, reason: String| {
            Err(RobustnessError::InvalidOption {
                key: key.to_string(),
                reason,
            })
        };
        if self.valves == 0 || self.valves > MAX_VALVES {
            return bad(
                "valves",
                format!("= {}: must be in 1..={MAX_VALVES}", self.valves),
            );
        }
        let n = self.step_amplitudes_mm.len();
        if n == 0 || n > MAX_AMPLITUDES {
            return bad(
                "step_amplitudes_mm",
                format!("has {n} amplitudes: needs 1..={MAX_AMPLITUDES}"),
            );
        }
        if let Some(a) = self
            .step_amplitudes_mm
            .iter()
            .find(|a| !(a.is_finite() && **a != 0.0))
        {
            return bad(
                "step_amplitudes_mm",
                format!("holds {a}: must be finite and nonzero"),
            );
        }
        if !(self.step_time.is_finite() && self.step_time >= 0.0) {
            return bad(
                "step_time",
                format!("= {}: must be finite, ≥ 0", self.step_time),
            );
        }
        if !(self.duration.is_finite()
            && self.duration > self.step_time + 10.0 * sim.ts
            && self.duration <= MAX_DURATION)
        {
            return bad(
                "duration",
                format!(
                    "= {}: must exceed step_time by ten samples and be at most {MAX_DURATION} s",
                    self.duration
                ),
            );
        }
        if self.worst_listed > 1000 {
            return bad(
                "worst_listed",
                format!("= {}: at most 1000", self.worst_listed),
            );
        }
        if self.report_dir.trim().is_empty() {
            return bad("report_dir", "must not be empty".to_string());
        }
        let l = &self.limits;
        for (key, value) in [
            ("limits.max_overshoot_percent", l.max_overshoot_percent),
            (
                "limits.max_settling_time",
                l.max_settling_time.unwrap_or(1.0),
            ),
            ("limits.min_settling_band_mm", l.min_settling_band_mm),
            (
                "limits.max_steady_state_error_mm",
                l.max_steady_state_error_mm,
            ),
            ("limits.max_limit_cycle_mm", l.max_limit_cycle_mm),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return bad(key, format!("= {value}: must be finite and positive"));
            }
        }
        for (name, spread) in self.parameters.entries() {
            let key = format!("parameters.{name}");
            if !(spread.relative.is_finite() && spread.relative >= 0.0) {
                return bad(
                    &format!("{key}.relative"),
                    format!("= {}: must be finite, ≥ 0", spread.relative),
                );
            }
            if !(spread.absolute.is_finite() && spread.absolute >= 0.0) {
                return bad(
                    &format!("{key}.absolute"),
                    format!("= {}: must be finite, ≥ 0", spread.absolute),
                );
            }
        }
        self.random_reference.validate(sim)?;
        self.supply_disturbance.validate(sim)
    }
}

/// `robustness.{key}` = `value` is refused for `reason`.
fn invalid(key: &str, reason: String) -> RobustnessError {
    RobustnessError::InvalidOption {
        key: key.to_string(),
        reason,
    }
}

/// Most references per valve of the random-reference test.
pub const MAX_SEEDS_PER_VALVE: usize = 20;

impl RandomReferenceTest {
    fn validate(&self, sim: &SimulationOptions) -> Result<(), RobustnessError> {
        let key = |k: &str| format!("random_reference.{k}");
        if !(self.amplitude_mm.is_finite() && self.amplitude_mm > 0.0) {
            return Err(invalid(
                &key("amplitude_mm"),
                format!("= {}: must be finite and positive", self.amplitude_mm),
            ));
        }
        if !(self.bandwidth_hz.is_finite()
            && self.bandwidth_hz > 0.0
            && self.bandwidth_hz < 0.5 / sim.ts)
        {
            return Err(invalid(
                &key("bandwidth_hz"),
                format!(
                    "= {}: must be positive and below the Nyquist frequency {} Hz",
                    self.bandwidth_hz,
                    0.5 / sim.ts
                ),
            ));
        }
        if !(self.duration.is_finite()
            && self.duration >= 1.0 / self.bandwidth_hz + 10.0 * sim.ts
            && self.duration <= MAX_DURATION)
        {
            return Err(invalid(
                &key("duration"),
                format!(
                    "= {}: must cover the fade-in (1/bandwidth_hz) and ten samples, and be at most {MAX_DURATION} s",
                    self.duration
                ),
            ));
        }
        if self.seeds_per_valve == 0 || self.seeds_per_valve > MAX_SEEDS_PER_VALVE {
            return Err(invalid(
                &key("seeds_per_valve"),
                format!(
                    "= {}: must be in 1..={MAX_SEEDS_PER_VALVE}",
                    self.seeds_per_valve
                ),
            ));
        }
        Ok(())
    }
}

impl SupplyDisturbanceTest {
    fn validate(&self, sim: &SimulationOptions) -> Result<(), RobustnessError> {
        let key = |k: &str| format!("supply_disturbance.{k}");
        if !(self.setpoint_mm.is_finite() && self.setpoint_mm != 0.0) {
            return Err(invalid(
                &key("setpoint_mm"),
                format!("= {}: must be finite and nonzero", self.setpoint_mm),
            ));
        }
        if !(self.step_time.is_finite() && self.step_time >= 0.0) {
            return Err(invalid(
                &key("step_time"),
                format!("= {}: must be finite, ≥ 0", self.step_time),
            ));
        }
        if !(self.disturbance_time.is_finite()
            && self.disturbance_time >= self.step_time + PRE_DISTURBANCE_WINDOW)
        {
            return Err(invalid(
                &key("disturbance_time"),
                format!(
                    "= {}: must come at least {PRE_DISTURBANCE_WINDOW} s after step_time (the window the deviation is measured from)",
                    self.disturbance_time
                ),
            ));
        }
        // The supply stays above the tank: checked against the plant with
        // the spread (module root).
        if !(self.relative_change.is_finite() && self.relative_change > -1.0) {
            return Err(invalid(
                &key("relative_change"),
                format!("= {}: must be finite and above −1", self.relative_change),
            ));
        }
        if !(self.duration.is_finite()
            && self.duration > self.disturbance_time + 10.0 * sim.ts
            && self.duration <= MAX_DURATION)
        {
            return Err(invalid(
                &key("duration"),
                format!(
                    "= {}: must exceed disturbance_time by ten samples and be at most {MAX_DURATION} s",
                    self.duration
                ),
            ));
        }
        if !(self.recovery_band_mm.is_finite() && self.recovery_band_mm > 0.0) {
            return Err(invalid(
                &key("recovery_band_mm"),
                format!("= {}: must be finite and positive", self.recovery_band_mm),
            ));
        }
        Ok(())
    }
}
