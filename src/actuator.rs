//! The actuator-side input map between the controller and the valve:
//! dead-band compensation, as proportional-valve amplifiers provide it
//! (the "jump" or "dead-band compensation" setting of valve electronics,
//! e.g. \[Bosch-RE\], \[Moog-G\]).
//!
//! A valve whose spool is held by a preloaded spring does not move until the
//! command exceeds a dead band d (on the embedded valve the spool leaves
//! neutral near |duty| = 0.18). A linear controller in front of it sees a
//! local gain that is zero inside the band and rises steeply outside, so
//! its loop gain depends on the step size. The compensation adds the dead
//! band to the command outside a small ramp around zero:
//!
//! ```text
//!            ⎧ sign(v)·(d + (1 − d)|v|)      |v| > w
//! comp(v) =  ⎨
//!            ⎩ v·(d + (1 − d)w)/w            |v| ≤ w
//! ```
//!
//! with v the controller's (limited) output in [−1, 1] and w the half-width
//! of the ramp through zero. comp is continuous, odd, strictly increasing,
//! maps [−1, 1] onto [−1, 1] (comp(±1) = ±1, so the duty limits are the same
//! on both sides), and is the identity for d = 0. The ramp keeps the map
//! continuous, so sensor noise around a set point at rest does not switch
//! the command between ±d. Its inverse, which turns the duty actually
//! applied back into the controller's coordinates for the anti-windup input
//! u_sat, is
//!
//! ```text
//!             ⎧ sign(c)·(|c| − d)/(1 − d)    |c| > d + (1 − d)w
//! comp⁻¹(c) = ⎨
//!             ⎩ c·w/(d + (1 − d)w)           otherwise.
//! ```
//!
//! Compensating slightly less than the true dead band is the usual practice
//! (a residual dead band of a few tenths of a per cent of duty cannot make
//! the loop hunt; an over-compensation can).
//!
//! The map is static and memoryless: the controller, identified and
//! synthesized for "valve ∘ comp", is the linear part; this module knows no
//! hydraulics and no PLC. Code generation renders the same map in ST and
//! its f32 reference ([`CompensationConstants::apply`] in f32) computes it
//! operation by operation as the generated code does.
//!
//! # References
//! - \[Bosch-RE\] Bosch Rexroth, RE 30050 (proportional amplifier VT-VSPA):
//!   "jump" (step height at zero) setting for valves with overlap.
//! - \[Moog-G\] Moog, *Electrohydraulic Valves… A Technical Look*: dead-band
//!   compensation of overlapped valves.

use serde::{Deserialize, Serialize};

/// The `[actuator]` section of the config: how the dead-band compensation
/// is set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorOptions {
    /// `"auto"` (the embedded valve's dead band measured on its static
    /// characteristic; off for measured data, whose input is taken as
    /// the valve's command), `"off"`, or the dead band d (duty).
    pub deadband: DeadbandSetting,
    /// Half-width w of the ramp through zero (controller units). Default
    /// 0.02: narrower than the sensor-noise band of a loop at rest times its
    /// gain, wide enough that comp is far from a relay.
    pub ramp: f64,
}

impl Default for ActuatorOptions {
    fn default() -> Self {
        ActuatorOptions {
            deadband: DeadbandSetting::Keyword(DeadbandKeyword::Auto),
            ramp: 0.02,
        }
    }
}

/// `deadband = "auto" | "off" | number`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum DeadbandSetting {
    Keyword(DeadbandKeyword),
    Value(f64),
}

/// The named settings of `deadband`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeadbandKeyword {
    Auto,
    Off,
}

impl ActuatorOptions {
    /// Checks the values that do not depend on the plant.
    pub fn validate(&self) -> Result<(), CompensationError> {
        let deadband = match self.deadband {
            DeadbandSetting::Value(d) => d,
            DeadbandSetting::Keyword(_) => 0.0,
        };
        DeadbandCompensation {
            deadband,
            ramp: self.ramp,
        }
        .validate()
    }

    /// The compensation these options give, with `measure` called for
    /// `"auto"` on the embedded valve (`embedded_plant`); `"auto"` on
    /// measured data is off.
    pub fn resolve<E>(
        &self,
        embedded_plant: bool,
        measure: impl FnOnce() -> Result<f64, E>,
    ) -> Result<DeadbandCompensation, E> {
        let deadband = match self.deadband {
            DeadbandSetting::Value(d) => d,
            DeadbandSetting::Keyword(DeadbandKeyword::Off) => 0.0,
            DeadbandSetting::Keyword(DeadbandKeyword::Auto) if embedded_plant => measure()?,
            DeadbandSetting::Keyword(DeadbandKeyword::Auto) => 0.0,
        };
        Ok(DeadbandCompensation {
            deadband,
            ramp: self.ramp,
        })
    }
}

/// Dead-band compensation at the controller's output (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DeadbandCompensation {
    /// The dead band d added to |v| outside the ramp (duty, in [0, 0.9]); 0
    /// switches the compensation off.
    pub deadband: f64,
    /// Half-width w of the linear ramp through zero, in controller units
    /// (in (0, 0.5]).
    pub ramp: f64,
}

impl Default for DeadbandCompensation {
    /// No compensation (d = 0): the identity map.
    fn default() -> Self {
        DeadbandCompensation {
            deadband: 0.0,
            ramp: 0.02,
        }
    }
}

/// A value of [`DeadbandCompensation`] outside its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("actuator.{key} = {value}: {requirement}")]
pub struct CompensationError {
    pub key: &'static str,
    pub value: f64,
    pub requirement: &'static str,
}

impl DeadbandCompensation {
    /// Checks the two values (exit-2 errors name the `actuator.*` key).
    pub fn validate(&self) -> Result<(), CompensationError> {
        if !(self.deadband.is_finite() && (0.0..=0.9).contains(&self.deadband)) {
            return Err(CompensationError {
                key: "deadband",
                value: self.deadband,
                requirement: "must lie in [0, 0.9] (duty)",
            });
        }
        if !(self.ramp.is_finite() && self.ramp > 0.0 && self.ramp <= 0.5) {
            return Err(CompensationError {
                key: "ramp",
                value: self.ramp,
                requirement: "must lie in (0, 0.5] (controller units)",
            });
        }
        Ok(())
    }

    /// Whether the map is the identity (d = 0).
    pub fn is_identity(&self) -> bool {
        self.deadband == 0.0
    }

    /// The slope of the ramp through zero, (d + (1 − d)w)/w.
    pub fn ramp_slope(&self) -> f64 {
        (self.deadband + (1.0 - self.deadband) * self.ramp) / self.ramp
    }

    /// The command at the end of the ramp, d + (1 − d)w: where comp⁻¹
    /// changes branch.
    pub fn ramp_end_command(&self) -> f64 {
        self.deadband + (1.0 - self.deadband) * self.ramp
    }

    /// comp(v) (module docs), in f64.
    pub fn apply(&self, v: f64) -> f64 {
        if self.is_identity() {
            return v;
        }
        let d = self.deadband;
        if v > self.ramp {
            d + (1.0 - d) * v
        } else if v < -self.ramp {
            -d + (1.0 - d) * v
        } else {
            v * self.ramp_slope()
        }
    }

    /// comp⁻¹(c) (module docs), in f64.
    pub fn invert(&self, c: f64) -> f64 {
        if self.is_identity() {
            return c;
        }
        let d = self.deadband;
        let edge = self.ramp_end_command();
        if c > edge {
            (c - d) / (1.0 - d)
        } else if c < -edge {
            (c + d) / (1.0 - d)
        } else {
            c / self.ramp_slope()
        }
    }

    /// The constants of the f32 code, each rounded once from f64: d, 1 − d,
    /// w, the ramp slope, the inverse slopes 1/(1 − d) and 1/slope, and the
    /// branch point of the inverse.
    pub fn constants_f32(&self) -> CompensationConstants<f32> {
        let c = self.constants_f64();
        CompensationConstants {
            deadband: c.deadband as f32,
            gain: c.gain as f32,
            ramp: c.ramp as f32,
            ramp_slope: c.ramp_slope as f32,
            inverse_gain: c.inverse_gain as f32,
            inverse_ramp_slope: c.inverse_ramp_slope as f32,
            ramp_end_command: c.ramp_end_command as f32,
        }
    }

    /// The constants of the code in f64 (LREAL).
    pub fn constants_f64(&self) -> CompensationConstants<f64> {
        let slope = self.ramp_slope();
        CompensationConstants {
            deadband: self.deadband,
            gain: 1.0 - self.deadband,
            ramp: self.ramp,
            ramp_slope: slope,
            inverse_gain: 1.0 / (1.0 - self.deadband),
            inverse_ramp_slope: 1.0 / slope,
            ramp_end_command: self.ramp_end_command(),
        }
    }
}

/// The named constants of the generated compensation code.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CompensationConstants<T> {
    /// d.
    pub deadband: T,
    /// 1 − d.
    pub gain: T,
    /// w.
    pub ramp: T,
    /// (d + (1 − d)w)/w.
    pub ramp_slope: T,
    /// 1/(1 − d).
    pub inverse_gain: T,
    /// w/(d + (1 − d)w).
    pub inverse_ramp_slope: T,
    /// d + (1 − d)w.
    pub ramp_end_command: T,
}

/// The arithmetic the generated code performs, one rounding per
/// operation, in the element type `T` (f32 for REAL, f64 for LREAL).
pub trait CompensationArithmetic:
    Copy
    + PartialOrd
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Neg<Output = Self>
{
}

impl CompensationArithmetic for f32 {}
impl CompensationArithmetic for f64 {}

impl<T: CompensationArithmetic> CompensationConstants<T> {
    /// comp(v) as the generated code computes it:
    /// `IF v > RAMP THEN d + GAIN*v ELSIF v < -RAMP THEN -d + GAIN*v ELSE v*SLOPE`.
    pub fn apply(&self, v: T) -> T {
        if v > self.ramp {
            self.deadband + self.gain * v
        } else if v < -self.ramp {
            -self.deadband + self.gain * v
        } else {
            v * self.ramp_slope
        }
    }

    /// comp⁻¹(c) as the generated code computes it:
    /// `IF c > EDGE THEN (c - d)*INV_GAIN ELSIF c < -EDGE THEN (c + d)*INV_GAIN
    /// ELSE c*INV_SLOPE`.
    pub fn invert(&self, c: T) -> T {
        if c > self.ramp_end_command {
            (c - self.deadband) * self.inverse_gain
        } else if c < -self.ramp_end_command {
            (c + self.deadband) * self.inverse_gain
        } else {
            c * self.inverse_ramp_slope
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn embedded() -> DeadbandCompensation {
        DeadbandCompensation {
            deadband: 0.17,
            ramp: 0.02,
        }
    }

    #[test]
    fn the_identity_when_switched_off() {
        let off = DeadbandCompensation::default();
        for v in [-1.0, -0.3, 0.0, 1e-9, 0.5, 1.0] {
            assert_eq!(off.apply(v), v);
            assert_eq!(off.invert(v), v);
        }
    }

    /// comp(±1) = ±1 (the limits are the same on both sides), comp(0) = 0,
    /// comp(±w) = ±(d + (1 − d)w) from both branches (continuity), and comp
    /// is odd and strictly increasing on a fine grid.
    #[test]
    fn maps_the_duty_range_onto_itself_continuously_and_monotonically() {
        let c = embedded();
        assert!((c.apply(1.0) - 1.0).abs() < 1e-15);
        assert!((c.apply(-1.0) + 1.0).abs() < 1e-15);
        assert_eq!(c.apply(0.0), 0.0);
        let w = c.ramp;
        let outer = c.deadband + (1.0 - c.deadband) * w;
        assert!((w * c.ramp_slope() - outer).abs() < 1e-15);
        assert!((c.apply(w) - outer).abs() < 1e-15);
        let mut previous = f64::NEG_INFINITY;
        for k in -2000..=2000 {
            let v = k as f64 / 2000.0;
            let out = c.apply(v);
            assert!(out > previous, "not increasing at {v}");
            assert!((out + c.apply(-v)).abs() < 1e-15, "not odd at {v}");
            previous = out;
        }
    }

    #[test]
    fn the_inverse_undoes_the_map() {
        let c = embedded();
        for k in -1000..=1000 {
            let v = k as f64 / 1000.0;
            assert!((c.invert(c.apply(v)) - v).abs() < 1e-14, "at {v}");
        }
    }

    /// The f32 code path rounds once per operation from constants rounded
    /// once: it agrees with the f64 map to a few f32 ulps, and its inverse
    /// undoes it to the same accuracy.
    #[test]
    fn the_f32_arithmetic_follows_the_f64_map_to_rounding() {
        let c = embedded();
        let k32 = c.constants_f32();
        for k in -1000..=1000 {
            let v = k as f64 / 1000.0;
            let out = k32.apply(v as f32) as f64;
            assert!(
                (out - c.apply(v)).abs() < 4.0 * f32::EPSILON as f64,
                "at {v}"
            );
            let back = k32.invert(out as f32) as f64;
            assert!((back - v).abs() < 16.0 * f32::EPSILON as f64, "at {v}");
        }
        let k64 = c.constants_f64();
        for v in [-0.7, -0.01, 0.0, 0.015, 0.3, 1.0] {
            assert!((k64.apply(v) - c.apply(v)).abs() < 1e-15);
        }
    }

    #[test]
    fn the_options_read_auto_off_and_a_number() {
        #[derive(Deserialize)]
        struct Doc {
            actuator: ActuatorOptions,
        }
        let read = |text: &str| toml::from_str::<Doc>(text).map(|d| d.actuator);
        let auto = read("[actuator]\n").unwrap();
        assert_eq!(auto, ActuatorOptions::default());
        let measured = || Ok::<f64, ()>(0.17);
        assert_eq!(auto.resolve(true, measured).unwrap().deadband, 0.17);
        assert_eq!(auto.resolve(false, measured).unwrap().deadband, 0.0);
        let off = read("[actuator]\ndeadband = \"off\"\n").unwrap();
        assert_eq!(off.resolve(true, measured).unwrap().deadband, 0.0);
        let value = read("[actuator]\ndeadband = 0.12\nramp = 0.05\n").unwrap();
        let resolved = value.resolve(true, || Err::<f64, ()>(())).unwrap();
        assert_eq!((resolved.deadband, resolved.ramp), (0.12, 0.05));
        assert!(read("[actuator]\ndeadband = \"sometimes\"\n").is_err());
        let too_big = read("[actuator]\ndeadband = 0.95\n").unwrap();
        assert_eq!(too_big.validate().unwrap_err().key, "deadband");
        // The canonical form round-trips.
        let text = toml::to_string(&value).unwrap();
        assert_eq!(toml::from_str::<ActuatorOptions>(&text).unwrap(), value);
        let text = toml::to_string(&auto).unwrap();
        assert!(text.contains("deadband = \"auto\""), "{text}");
    }

    #[test]
    fn out_of_range_values_name_their_key() {
        let bad = DeadbandCompensation {
            deadband: 0.95,
            ramp: 0.02,
        };
        assert_eq!(bad.validate().unwrap_err().key, "deadband");
        let bad = DeadbandCompensation {
            deadband: 0.1,
            ramp: 0.0,
        };
        assert_eq!(bad.validate().unwrap_err().key, "ramp");
        assert!(embedded().validate().is_ok());
    }
}
