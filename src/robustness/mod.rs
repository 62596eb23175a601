//! The robustness campaign: the generated ST in closed loop with many
//! physical valves (Monte Carlo over the valve's spread), before the bench.
//!
//! The paper checks its controller on one nonlinear model with fixed
//! parameters and on samples of the linear uncertainty (`[KMS21]` Figs.
//! 10–11). A campaign asks how *this PLC code* behaves across the valves it
//! will meet: N valves are drawn around the nominal `[plant]` from the
//! spreads of `[robustness.parameters]` (supply pressure, oil temperature
//! through viscosity and bulk modulus, friction, spring rate and preload,
//! moving mass, micro-valve bore, solenoid time constants, sensor noise,
//! PWM phase: [`ParameterSpreads`]), and on each valve the generated
//! function block of the plain and of the anti-windup controller runs in
//! the embedded interpreter ([`crate::st`]) through the same closed-loop
//! runner and actuator map as the run's own tests ([`campaign::closed_loop`]),
//! one step of each amplitude from rest. Every `reference_check_every`-th
//! valve also runs the shipped block's Rust reference, which must give
//! bit-identical trajectories.
//!
//! Per step: overshoot, 10–90 % rise time, 2 % settling time,
//! steady-state error, the peak-to-peak output over the final window
//! (limit cycle, or noise), the share of time saturated and the peak |u|
//! (the metrics of [`crate::antiwindup::evaluation`], computed by the same
//! functions). [`summary`] gives nearest-rank percentiles P50/P95/max per
//! controller and amplitude, the pass rate against [`PassLimits`] and the
//! worst valves with their seed and parameters; `muplc robustness CONFIG
//! --valve K` re-runs valve K alone.
//!
//! Determinism: valve k depends on the campaign seed and k only
//! ([`sample`]); threads pick valves from a shared counter and results are
//! kept by index, so any thread count, and any split into shards
//! ([`Shard`], merged by [`merge`]), gives byte-identical results.
//!
//! Where to start: [`RobustnessOptions`] (the config section),
//! [`Campaign::new`] and [`Campaign::results`], [`summarize`].
//!
//! # References
//! - `[KMS21]` Kralev, Mitov, Slavov 2021 (`../shared/paper-mu-spool-valve.md`),
//!   §3 Figs. 10–13.
//! - `[Mer67]` H. E. Merritt, *Hydraulic Control Systems*, Wiley 1967, ch. 2
//!   (bulk modulus, entrained air, temperature).
//! - `[D341]` ASTM D341, *Viscosity–Temperature Charts for Liquid Petroleum
//!   Products* (Walther's equation).
//! - `[HF96]` R. J. Hyndman, Y. Fan, "Sample quantiles in statistical
//!   packages", *The American Statistician* 50(4), 1996 (definition 1,
//!   nearest rank).
//! - `[PVE]` Danfoss, *PVE Series 4 Technical Information* (pilot pressure).

pub mod campaign;
pub mod options;
pub mod sample;
pub mod summary;

pub use campaign::{
    Campaign, CampaignController, CampaignHeader, CampaignInput, CampaignResults, Shard,
    ValveResult, closed_loop, merge,
};
pub use options::{
    Distribution, ParameterSpreads, PassLimits, RandomReferenceTest, RobustnessOptions, Spread,
    SupplyDisturbanceTest,
};
pub use summary::{RobustnessSummary, effective_limits, summarize};

use crate::codegen::CodegenError;
use crate::plant::{PlantError, SimulationOptions, SpoolValveParams};
use crate::verify::VerifyError;

/// What went wrong in a campaign.
#[derive(Debug, thiserror::Error)]
pub enum RobustnessError {
    #[error("robustness.{key}: {reason}")]
    InvalidOption { key: String, reason: String },
    #[error("robustness: no controller to run")]
    NoControllers,
    #[error("robustness --merge: {0}")]
    Merge(String),
    #[error("robustness: {0}")]
    Codegen(#[from] CodegenError),
    #[error("robustness: {0}")]
    Verify(#[from] VerifyError),
    #[error("robustness: {0}")]
    Plant(#[from] PlantError),
}

impl RobustnessError {
    /// Bad input (exit code 2) as opposed to a failure.
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            RobustnessError::InvalidOption { .. } | RobustnessError::Merge(_)
        )
    }
}

impl RobustnessOptions {
    /// Checks every key, and that each spread keeps the plant valid at both
    /// ends of its reach (with the supply disturbance applied there too);
    /// the error names the key. (Here, not in `options`, because the ends
    /// are checked by drawing them with `sample`, which reads `options`.)
    pub fn validate(
        &self,
        plant: &SpoolValveParams,
        sim: &SimulationOptions,
    ) -> Result<(), RobustnessError> {
        self.validate_keys(sim)?;
        let bad = |key: &str, reason: String| {
            Err(RobustnessError::InvalidOption {
                key: key.to_string(),
                reason,
            })
        };
        for (name, spread) in self.parameters.entries() {
            let key = format!("parameters.{name}");
            // Both ends of the reach, this spread alone: a valve there must
            // be a valid plant.
            for z in [-spread.reach(), spread.reach()] {
                let mut deviation = sample::Deviation::nominal();
                deviation.set(name, z);
                let (mut p, s) = sample::apply(&self.parameters, &deviation, plant, sim);
                if name == "oil_temperature" {
                    let t = options::NOMINAL_OIL_TEMPERATURE_C + spread.apply(0.0, z);
                    let (lo, hi) = options::OIL_TEMPERATURE_RANGE_C;
                    if !(lo..=hi).contains(&t) {
                        return bad(
                            &key,
                            format!("reaches {t} °C: the viscosity law holds from {lo} to {hi} °C"),
                        );
                    }
                }
                let end = if z < 0.0 { "low" } else { "high" };
                if let Err(e) = p.validate() {
                    return bad(&key, format!("at the {end} end of its spread: {e}"));
                }
                if let Err(e) = s.validate() {
                    return bad(&key, format!("at the {end} end of its spread: {e}"));
                }
                if name == "sensor_noise" && s.noise_std_mm < 0.0 {
                    return bad(&key, format!("at the {end} end gives a negative noise σ"));
                }
                let d = &self.supply_disturbance;
                if name == "supply_pressure" && d.enabled {
                    p.supply_pressure = campaign::disturbed_supply(p.supply_pressure, d);
                    if let Err(e) = p.validate() {
                        return bad(
                            "supply_disturbance.relative_change",
                            format!("at the {end} end of the supply spread: {e}"),
                        );
                    }
                }
            }
        }
        Ok(())
    }
}
