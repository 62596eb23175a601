//! The `[verification]` section: how long the step-by-step comparison
//! and the software-in-the-loop run are.

use serde::{Deserialize, Serialize};

use super::equivalence::{MIN_SAMPLES, VerifyScenario};
use crate::antiwindup::evaluation::MIN_RESPONSE_SAMPLES;

/// Settings of the verification of the generated code (config section
/// `verification`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VerificationOptions {
    /// Calls of the step-by-step comparison (at least 2000).
    pub samples: usize,
    /// Seed of its input sequence.
    pub seed: u64,
    /// Step of the software-in-the-loop run (mm).
    pub sil_step_mm: f64,
    /// Length of the software-in-the-loop run (s).
    pub sil_duration: f64,
}

impl Default for VerificationOptions {
    fn default() -> Self {
        let scenario = VerifyScenario::default();
        VerificationOptions {
            samples: scenario.samples,
            seed: scenario.seed,
            sil_step_mm: 1.5,
            sil_duration: 2.0,
        }
    }
}

/// Most calls of the step-by-step comparison (the default is 2400).
pub const MAX_VERIFICATION_SAMPLES: usize = 1_000_000;

/// Time of the step of the software-in-the-loop run on the embedded valve
/// (s).
pub const SIL_STEP_TIME: f64 = 0.1;

impl VerificationOptions {
    /// Checks the values; the software-in-the-loop keys (the embedded
    /// valve's) only with the valve's sample time `valve_ts`.
    pub fn validate(&self, valve_ts: Option<f64>) -> Result<(), String> {
        if self.samples < MIN_SAMPLES {
            return Err(format!(
                "samples = {} is below the minimum {}",
                self.samples, MIN_SAMPLES
            ));
        }
        if self.samples > MAX_VERIFICATION_SAMPLES {
            return Err(format!(
                "`verification.samples` = {} is above the limit {MAX_VERIFICATION_SAMPLES} \
                 (each sample is one interpreted call of the block)",
                self.samples
            ));
        }
        let Some(ts) = valve_ts else {
            return Ok(());
        };
        for (key, value) in [
            ("sil_step_mm", self.sil_step_mm),
            ("sil_duration", self.sil_duration),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(format!(
                    "verification.{key} = {value} must be finite and positive"
                ));
            }
        }
        let response = MIN_RESPONSE_SAMPLES as f64 * ts;
        if self.sil_duration < SIL_STEP_TIME + response {
            return Err(format!(
                "verification.sil_duration = {} s: the run's step comes at {SIL_STEP_TIME} s \
                 and needs {} samples after it ({response} s at simulation.ts = {ts} s); set at \
                 least {:.6} s",
                self.sil_duration,
                MIN_RESPONSE_SAMPLES,
                SIL_STEP_TIME + response
            ));
        }
        Ok(())
    }
}
