//! The fixed input sequence of the compiled harness: every event at a
//! fixed sample, so that a mismatch can be read against the sequence.
//!
//! r: a step to 0.5 at sample 20, a step to −0.7 at 400, a sine of
//! amplitude 0.6 about 0.2 with period 250 samples from 800, steps to ±3
//! (far beyond what u ∈ [−1, 1] can follow: u saturates) from 1450, back
//! to 0.4 at 2100. y is the verification's first-order plant fed with the
//! applied control plus uniform noise of ±0.01 (seeded ChaCha8). The
//! applied control u_sat is clipped to ±0.05 on 1000–1149, ±0.5 on
//! 1500–1599 and ±0.02 on 2300–2399 (saturation of the actuator, narrow
//! enough to bite on controllers of low gain); reset pulses at 600, 1700–1702
//! and 2500; disabled (manual control 0.3, then −0.4) on 900–939 and
//! 2000–2029, with a reset inside the second window. With the PLC Coder
//! interface, `ssMethodType` = 0 (initialize) at 0, 1500 and 2600, an
//! unknown method 3 at 1200, 1201 and 2800, and 1 (step) otherwise.

use muplc::verify::ScenarioCall;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Calls of the sequence.
pub const SAMPLES: usize = 3000;

/// The sequence; `plc_coder` adds `ssMethodType` to every call.
pub fn calls(plc_coder: bool) -> Vec<ScenarioCall> {
    let mut rng = ChaCha8Rng::seed_from_u64(0x6d75_706c_6331);
    (0..SAMPLES)
        .map(|k| {
            let r = match k {
                0..20 => 0.0,
                20..400 => 0.5,
                400..800 => -0.7,
                800..1450 => {
                    let phase = 2.0 * std::f64::consts::PI * (k - 800) as f64 / 250.0;
                    0.2 + 0.6 * phase.sin()
                }
                1450..1800 => 3.0,
                1800..2100 => -3.0,
                _ => 0.4,
            };
            let (enable, manual_u) = match k {
                900..940 => (false, 0.3),
                2000..2030 => (false, -0.4),
                _ => (true, 0.0),
            };
            let reset = matches!(k, 600 | 1700..1703 | 2010 | 2500);
            let episode_limit = match k {
                1000..1150 => Some(0.05),
                1500..1600 => Some(0.5),
                2300..2400 => Some(0.02),
                _ => None,
            };
            let method = plc_coder.then_some(match k {
                0 | 1500 | 2600 => 0,
                1200 | 1201 | 2800 => 3,
                _ => 1,
            });
            ScenarioCall {
                method,
                r,
                reset,
                enable,
                noise: rng.random_range(-0.01..0.01),
                episode_limit,
                manual_u,
            }
        })
        .collect()
}
