//! The optional reference prefilter of the generated block: a second
//! degree of freedom that shapes the reference r before the feedback
//! controller sees it (\[KMS21\] §6 suggests one to improve tracking), off
//! by default (`[codegen.prefilter]`).
//!
//! # The filter
//! A first-order lag F(s) = 1 / (τ s + 1) with time constant τ,
//! discretized by zero-order hold (step invariance, \[FPW98\] §6.3.1): the
//! PLC holds r between calls, so ZOH is the exact sampled equivalent of
//! the continuous filter driven by that held r, and the samples of a step
//! response are those of the continuous one, r_f\[m\] = 1 − aᵐ after a step
//! at m = 0, with a = e^(−Ts/τ). Tustin would put a zero at z = −1 and
//! pass half of a step at once, which is the kick a prefilter is meant to
//! remove. The recursion is
//!
//! ```text
//! r_f[k+1] = r_f[k] + g (r[k] − r_f[k]),   g = 1 − a = −expm1(−Ts/τ),
//! ```
//!
//! written in this increment form on purpose: whatever value g takes once
//! rounded to REAL, r_f = r is a fixed point (the increment is exactly
//! zero), so the DC gain is exactly 1 in f32 too; the rounding of g only
//! moves the time constant, by a relative 2⁻²⁴. The form a·r_f + g·r would
//! not have that property: fl(a) + fl(g) need not be 1, and the products
//! round separately.
//!
//! Rounding still stalls the increment form short of r: once
//! |g (r − r_f)| < ½ ulp(r_f) the sum rounds back to r_f, up to 1/(2g)
//! ulps away. The block therefore ends the approach where the filter can
//! no longer move: when r_f + g (r − r_f) rounds to r_f it takes r_f := r,
//! a jump of at most ulp(r_f)/(2g) (≤ 500 ulps with τ ≤ 1000 Ts, 3·10⁻⁵
//! relative: below any sensor's resolution). After settling on a constant
//! r the filtered reference is r exactly, bit for bit.
//!
//! # Start without a kick
//! As a PLC PT1 block, the filter starts at its input: on the first call
//! after power-up, a reset, an initialize (PLC Coder) or a disabled call,
//! r_f := r before it is used, and while the block is disabled r_f tracks
//! r. The filter only shapes the changes of r while the loop runs: a
//! reference that is constant from the start passes unchanged, and the
//! first enabled call sees the same error e = r − y as without the filter.
//! The anti-windup and tracking semantics are unchanged: the filter is in
//! front of e = r_f − y and nothing else reads it.
//!
//! # References
//! - \[KMS21\] Kralev, Mitov, Slavov (2021), §6 (Conclusions): "the use of
//!   a pre-filter on the reference signal may improve the tracking
//!   performance of the closed-loop system".
//! - \[FPW98\] G. F. Franklin, J. D. Powell, M. Workman, Digital Control of
//!   Dynamic Systems, 3rd ed., 1998, §6.3.1 (zero-order-hold equivalent).

use serde::{Deserialize, Serialize};

use super::CodegenError;

/// Smallest τ / Ts: below it the filter is hardly more than a one-sample
/// delay (a = e⁻¹ at τ = Ts).
pub const MIN_TIME_CONSTANT_SAMPLES: f64 = 1.0;
/// Largest τ / Ts: above it the final snap of the REAL filter (module
/// docs) exceeds 500 ulps, and a filter that slow is a ramp generator's
/// job.
pub const MAX_TIME_CONSTANT_SAMPLES: f64 = 1000.0;

/// Which prefilter the block applies to r.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PrefilterKind {
    /// r enters e = r − y unchanged (the default).
    #[default]
    None,
    /// The first-order lag 1/(τ s + 1), ZOH-discretized (module docs).
    FirstOrder,
}

/// The `[codegen.prefilter]` config section.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PrefilterOptions {
    pub kind: PrefilterKind,
    /// τ in seconds, for `kind = "first_order"`: between Ts and 1000 Ts.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_constant: Option<f64>,
}

impl PrefilterOptions {
    /// A first-order prefilter with time constant `tau` (s).
    pub fn first_order(tau: f64) -> Self {
        PrefilterOptions {
            kind: PrefilterKind::FirstOrder,
            time_constant: Some(tau),
        }
    }

    /// The default: no filter, nothing set (the section is then left out
    /// of the canonical config, so its hash is that of a config without
    /// the section).
    pub fn is_off(&self) -> bool {
        *self == PrefilterOptions::default()
    }

    /// The checks that need no sample time. Errors name the key.
    pub fn validate(&self) -> Result<(), CodegenError> {
        let bad =
            |key: &'static str, message: String| Err(CodegenError::Prefilter { key, message });
        match (self.kind, self.time_constant) {
            (PrefilterKind::None, None) => Ok(()),
            (PrefilterKind::None, Some(tau)) => bad(
                "codegen.prefilter.time_constant",
                format!(
                    "= {tau} s is set but kind = \"none\": set kind = \"first_order\" to filter \
                     the reference, or remove the time constant"
                ),
            ),
            (PrefilterKind::FirstOrder, None) => bad(
                "codegen.prefilter.time_constant",
                "is missing: kind = \"first_order\" needs the time constant in seconds".to_string(),
            ),
            (PrefilterKind::FirstOrder, Some(tau)) if !(tau.is_finite() && tau > 0.0) => bad(
                "codegen.prefilter.time_constant",
                format!("= {tau} s must be finite and positive"),
            ),
            (PrefilterKind::FirstOrder, Some(_)) => Ok(()),
        }
    }

    /// [`validate`](Self::validate) and the bounds of τ against the sample
    /// time `ts` (s).
    pub fn check_sample_time(&self, ts: f64) -> Result<(), CodegenError> {
        self.validate()?;
        if let Some(tau) = self.time_constant {
            let samples = tau / ts;
            if !(MIN_TIME_CONSTANT_SAMPLES..=MAX_TIME_CONSTANT_SAMPLES).contains(&samples) {
                return Err(CodegenError::Prefilter {
                    key: "codegen.prefilter.time_constant",
                    message: format!(
                        "= {tau} s is {samples} sample times (simulation.ts = {ts} s); it must \
                         lie between {MIN_TIME_CONSTANT_SAMPLES} Ts = {} s (shorter is no more \
                         than a one-sample delay) and {MAX_TIME_CONSTANT_SAMPLES} Ts = {} s \
                         (longer loses REAL resolution in the filter's step)",
                        MIN_TIME_CONSTANT_SAMPLES * ts,
                        MAX_TIME_CONSTANT_SAMPLES * ts
                    ),
                });
            }
        }
        Ok(())
    }

    /// The discrete filter at sample time `ts`, `None` when off.
    pub fn discretize(&self, ts: f64) -> Result<Option<DiscretePrefilter>, CodegenError> {
        self.check_sample_time(ts)?;
        Ok(match (self.kind, self.time_constant) {
            (PrefilterKind::FirstOrder, Some(tau)) => Some(DiscretePrefilter::zoh(tau, ts)),
            _ => None,
        })
    }
}

/// The ZOH-discretized first-order prefilter (module docs), in f64.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DiscretePrefilter {
    /// τ (s).
    pub time_constant: f64,
    /// Ts (s).
    pub ts: f64,
    /// The pole a = e^(−Ts/τ).
    pub pole: f64,
    /// The gain g = 1 − a of the increment, computed as −expm1(−Ts/τ) so
    /// that it keeps full relative precision for τ ≫ Ts.
    pub gain: f64,
}

impl DiscretePrefilter {
    /// One sentence for the report.
    pub fn describe(&self) -> String {
        format!(
            "Reference prefilter on: the block filters r by the first-order lag 1/(τs + 1), \
             τ = {} s ({:.1} Ts), discretized by zero-order hold (pole a = {:.6}), starting \
             at r on the first call, a reset or a disable; e = r_f − y.",
            self.time_constant,
            self.time_constant / self.ts,
            self.pole
        )
    }

    /// The ZOH equivalent of 1/(τ s + 1) at sample time `ts`.
    pub fn zoh(time_constant: f64, ts: f64) -> Self {
        let x = -ts / time_constant;
        DiscretePrefilter {
            time_constant,
            ts,
            pole: x.exp(),
            gain: -x.exp_m1(),
        }
    }
}

/// The prefilter's equations in f64, with the block's start rule (module
/// docs) and without the REAL snap: the independent truth that the Rust
/// reference is checked against, and the filter of the f64 closed-loop
/// evaluation ([`crate::antiwindup::evaluation::ReferenceFilter`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdealPrefilter {
    filter: DiscretePrefilter,
    /// r_f\[k\] for the next call; `None` before the first call.
    state: Option<f64>,
}

impl IdealPrefilter {
    pub fn new(filter: DiscretePrefilter) -> Self {
        IdealPrefilter {
            filter,
            state: None,
        }
    }

    /// One call: r_f\[k\] (r itself when `start`, or on the first call),
    /// and r_f\[k+1\] = a r_f\[k\] + (1 − a) r\[k\] kept for the next.
    pub fn step(&mut self, r: f64, start: bool) -> f64 {
        let current = match self.state {
            Some(state) if !start => state,
            _ => r,
        };
        let f = &self.filter;
        self.state = Some(f.pole * current + f.gain * r);
        current
    }

    /// The power-up state: the next call starts the filter at its input.
    pub fn reset(&mut self) {
        self.state = None;
    }
}

impl crate::antiwindup::evaluation::ReferenceFilter for IdealPrefilter {
    fn reset(&mut self) {
        IdealPrefilter::reset(self);
    }

    fn filter(&mut self, r: f64) -> f64 {
        self.step(r, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codegen::PlantInterface;
    use crate::codegen::fixtures;
    use crate::codegen::ir::ControllerIr;
    use crate::codegen::options::{CodegenOptions, ElementType, ResetMode};
    use crate::codegen::reference::{BlockInputs, Element, IdealController, ReferenceController};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn options(element_type: ElementType, tau: f64) -> CodegenOptions {
        CodegenOptions {
            element_type,
            prefilter: PrefilterOptions::first_order(tau),
            ..CodegenOptions::default()
        }
    }

    fn call<T: Element>(r: T, y: T, reset: bool, enable: bool) -> BlockInputs<T> {
        BlockInputs {
            r,
            y,
            u_sat: T::ZERO,
            reset,
            enable,
        }
    }

    /// A constant reference gives r_f = r exactly, bit for bit, after
    /// settling, in REAL for every τ in the allowed range and references
    /// of every magnitude: the increment form has r as its fixed point and
    /// the settle test ends the approach that rounding would stall. The
    /// naive loop r_f + g (r − r_f) without the test stalls short of r on
    /// most of these cases, so the test is needed.
    #[test]
    fn dc_gain_is_exactly_one_in_real() {
        let k = fixtures::dense_stable(2, 3);
        let ts = k.ts;
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut stalled = 0;
        let cases = 60;
        for case in 0..cases {
            let samples: f64 = rng.random_range(1.0..1000.0);
            let tau = samples * ts;
            let ir = ControllerIr::build(
                &k,
                &PlantInterface::default(),
                &options(ElementType::Real, tau),
            )
            .expect("valid");
            let mut block = ReferenceController::<f32>::new(&ir).expect("REAL");
            let start: f32 = rng.random_range(-3.0..3.0);
            let target: f32 = rng.random_range(-3.0..3.0) * 10f32.powi(rng.random_range(-3..3));
            block.step(&call(start, 0.0, false, true));
            // 40 time constants bring |r − r_f| below 2⁻⁵⁷ |step|: rounding
            // is what is left.
            let calls = (40.0 * samples) as usize + 10;
            for _ in 0..calls {
                block.step(&call(target, 0.0, false, true));
            }
            let r_f = block.filtered_reference().expect("on");
            assert_eq!(
                r_f.to_bits(),
                target.to_bits(),
                "case {case}: τ = {samples} Ts, {r_f} vs {target}"
            );
            // The naive recursion in f32 from the same start.
            let g = ir.prefilter().expect("on").gain as f32;
            let mut naive = start;
            for _ in 0..calls {
                naive = naive + g * (target - naive);
            }
            stalled += usize::from(naive != target);
        }
        assert!(
            stalled > cases / 4,
            "the naive loop stalled on only {stalled} of {cases}"
        );
    }

    /// The REAL block's filtered reference follows the closed form
    /// 1 − aᵐ of the ZOH step response: each call rounds a subtraction, a
    /// product and a sum (3 · 2⁻²⁴ relative of values ≤ 1) and g itself is
    /// rounded (2⁻²⁴ relative in a, whose error grows as m aᵐ⁻¹ ≤ 1/(e ln
    /// (1/a)) ≈ τ/(e Ts)); the recursion contracts by a < 1, so the error
    /// stays below (3/(1 − a) + τ/Ts) · 2⁻²⁴.
    #[test]
    fn real_step_response_matches_the_closed_form() {
        let k = fixtures::dense_stable(3, 4);
        for samples in [1.0, 2.5, 10.0, 100.0] {
            let tau = samples * k.ts;
            let ir = ControllerIr::build(
                &k,
                &PlantInterface::default(),
                &options(ElementType::Real, tau),
            )
            .expect("valid");
            let design = ir.prefilter().expect("on").design;
            let mut block = ReferenceController::<f32>::new(&ir).expect("REAL");
            block.step(&call(0.0, 0.0, false, true));
            let bound = (3.0 / (1.0 - design.pole) + samples) * f64::from(f32::EPSILON) / 2.0;
            for m in 1..(20.0 * samples) as i32 {
                block.step(&call(1.0, 0.0, false, true));
                let expected = 1.0 - design.pole.powi(m);
                let got = f64::from(block.filtered_reference().expect("on"));
                assert!(
                    (got - expected).abs() <= bound,
                    "τ = {samples} Ts, m = {m}: {got} vs {expected} (bound {bound:e})"
                );
            }
        }
    }

    /// The first call after power-up, after a reset and after a disable
    /// computes the same u as the block without a prefilter: the filter
    /// starts at r, so nothing kicks. The calls after it differ only once
    /// r moves.
    #[test]
    fn first_scan_reset_and_enable_do_not_kick() {
        let k = fixtures::dense_stable(6, 8);
        for reset in [ResetMode::Zero, ResetMode::Bumpless] {
            let plain_options = CodegenOptions {
                reset,
                ..CodegenOptions::default()
            };
            let filtered_options = CodegenOptions {
                reset,
                ..options(ElementType::Real, 0.05)
            };
            let build = |o: &CodegenOptions| {
                ReferenceController::<f32>::new(
                    &ControllerIr::build(&k, &PlantInterface::default(), o).expect("valid"),
                )
                .expect("REAL")
            };
            let (mut plain, mut filtered) = (build(&plain_options), build(&filtered_options));
            let both = |plain: &mut ReferenceController<f32>,
                        filtered: &mut ReferenceController<f32>,
                        inputs: BlockInputs<f32>| {
                (plain.step(&inputs), filtered.step(&inputs))
            };
            // Power-up with r = 2.5 mm held and y elsewhere: identical.
            for _ in 0..5 {
                let (a, b) = both(&mut plain, &mut filtered, call(2.5, 0.3, false, true));
                assert_eq!(a, b, "{reset:?}: constant r from power-up");
            }
            // A step of r: the filter now shapes it (ZOH: r_f moves from
            // the next call on).
            let (a, b) = both(&mut plain, &mut filtered, call(1.0, 0.3, false, true));
            assert_ne!(a, b, "{reset:?}: the step is filtered");
            // A reset restarts the filter at r: the reset call is the
            // plain block's.
            let (a, b) = both(&mut plain, &mut filtered, call(-0.4, 0.1, true, true));
            assert_eq!(a, b, "{reset:?}: reset call");
            assert_eq!(filtered.filtered_reference(), Some(-0.4));
            // Disabled, the filter tracks r; the first enabled call after
            // it is again the plain block's.
            both(&mut plain, &mut filtered, call(0.7, 0.1, false, false));
            let (a, b) = both(&mut plain, &mut filtered, call(0.9, 0.1, false, true));
            assert_eq!(a, b, "{reset:?}: first call after a disable");
            // PLC Coder initialize: the power-up state again.
            filtered.initialize();
            plain.initialize();
            assert_eq!(filtered.filtered_reference(), Some(0.0));
            let (a, b) = both(&mut plain, &mut filtered, call(1.7, 0.0, false, true));
            assert_eq!(a, b, "{reset:?}: first call after initialize");
        }
    }

    /// The LREAL reference (increment form, settle test) agrees with the
    /// ideal controller (a·r_f + g·r, nalgebra products) to rounding over
    /// random references, resets and disables.
    #[test]
    fn lreal_reference_with_prefilter_matches_the_ideal_controller() {
        let k = fixtures::dense_stable(8, 9);
        let o = options(ElementType::Lreal, 0.04);
        let ir = ControllerIr::build(&k, &PlantInterface::default(), &o).expect("valid");
        let mut reference = ReferenceController::<f64>::new(&ir).expect("LREAL");
        let mut ideal = IdealController::new(&k, o.reset, &PlantInterface::default())
            .expect("valid")
            .with_prefilter(ir.prefilter().map(|p| p.design));
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut r = 0.0;
        for step in 0..3000 {
            if step % 200 == 0 {
                r = rng.random_range(-2.0..2.0);
            }
            let inputs = BlockInputs {
                r,
                y: rng.random_range(-1.0..1.0),
                u_sat: rng.random_range(-1.0..1.0),
                reset: step % 97 == 50,
                enable: step % 211 < 200,
            };
            let a = reference.step(&inputs);
            let b = ideal.step(&inputs);
            // The reference's u without a prefilter already agrees to
            // this bound (reference.rs); the filter adds a few eps of |r|.
            let scale = 1.0
                + ideal.states().iter().fold(0.0, |m: f64, v| m.max(v.abs())) * k.c.amax() * 8.0
                + 4.0;
            assert!(
                (a.u - b.u).abs() <= 4.0 * 200.0 * f64::EPSILON * 10.0 * scale,
                "step {step}: {} vs {}",
                a.u,
                b.u
            );
        }
    }

    #[test]
    fn the_ir_rejects_a_time_constant_out_of_range_for_the_controller() {
        let k = fixtures::dense_stable(2, 1);
        let err = ControllerIr::build(
            &k,
            &PlantInterface::default(),
            &options(ElementType::Real, 0.2 * k.ts),
        )
        .expect_err("too short");
        assert!(
            err.to_string().contains("codegen.prefilter.time_constant"),
            "{err}"
        );
    }

    #[test]
    fn zoh_step_response_is_the_sampled_continuous_one() {
        // After a step at m = 0 from rest the ZOH equivalent gives
        // 1 − e^(−m Ts/τ) at every sample (step invariance).
        let (tau, ts) = (0.03, 0.01);
        let mut f = IdealPrefilter::new(DiscretePrefilter::zoh(tau, ts));
        assert_eq!(f.step(0.0, false), 0.0);
        for m in 0..200 {
            let expected = 1.0 - (-(m as f64) * ts / tau).exp();
            let got = f.step(1.0, false);
            assert!(
                (got - expected).abs() <= 1e-15,
                "m = {m}: {got} vs {expected}"
            );
        }
    }

    #[test]
    fn the_filter_starts_at_its_input() {
        let mut f = IdealPrefilter::new(DiscretePrefilter::zoh(0.05, 0.01));
        assert_eq!(f.step(2.5, false), 2.5);
        assert_eq!(f.step(2.5, false), 2.5);
        f.step(0.0, false);
        assert_eq!(f.step(1.0, true), 1.0, "a start takes the input");
        f.reset();
        assert_eq!(f.step(-0.7, false), -0.7, "power-up takes the input");
    }

    #[test]
    fn gain_keeps_its_precision_for_slow_filters() {
        // 1 − e^(−x) = x − x²/2 + x³/6 − …
        let f = DiscretePrefilter::zoh(1000.0, 1e-3);
        let x: f64 = 1e-6;
        let series = x - x * x / 2.0 + x * x * x / 6.0;
        assert!((f.gain - series).abs() <= 1e-16 * series, "{}", f.gain);
        assert_eq!(f.pole + f.gain, 1.0);
    }

    #[test]
    fn options_are_checked_naming_the_key() {
        assert!(PrefilterOptions::default().check_sample_time(0.01).is_ok());
        assert!(PrefilterOptions::default().is_off());
        assert!(!PrefilterOptions::first_order(0.05).is_off());
        assert!(
            PrefilterOptions::first_order(0.05)
                .check_sample_time(0.01)
                .is_ok()
        );
        for (options, needle) in [
            (PrefilterOptions::first_order(f64::NAN), "finite"),
            (PrefilterOptions::first_order(-0.1), "positive"),
            (PrefilterOptions::first_order(0.0), "positive"),
            (PrefilterOptions::first_order(f64::INFINITY), "finite"),
            (PrefilterOptions::first_order(0.005), "between"),
            (PrefilterOptions::first_order(10.5), "between"),
            (
                PrefilterOptions {
                    kind: PrefilterKind::FirstOrder,
                    time_constant: None,
                },
                "missing",
            ),
            (
                PrefilterOptions {
                    kind: PrefilterKind::None,
                    time_constant: Some(0.05),
                },
                "kind = \"none\"",
            ),
        ] {
            let err = options.check_sample_time(0.01).expect_err("invalid");
            let text = err.to_string();
            assert!(text.contains("codegen.prefilter.time_constant"), "{text}");
            assert!(text.contains(needle), "{text}");
        }
        // The bounds themselves are allowed.
        assert!(
            PrefilterOptions::first_order(0.01)
                .check_sample_time(0.01)
                .is_ok()
        );
        assert!(
            PrefilterOptions::first_order(9.99)
                .check_sample_time(0.01)
                .is_ok()
        );
    }

    #[test]
    fn the_section_parses_and_rejects_unknown_keys_and_kinds() {
        let on: PrefilterOptions =
            toml::from_str("kind = \"first_order\"\ntime_constant = 0.04").expect("valid");
        assert_eq!(on, PrefilterOptions::first_order(0.04));
        assert!(toml::from_str::<PrefilterOptions>("kind = \"second_order\"").is_err());
        assert!(toml::from_str::<PrefilterOptions>("tau = 0.04").is_err());
        // Off serializes to nothing but the kind.
        let text = toml::to_string(&PrefilterOptions::default()).expect("serializes");
        assert_eq!(text.trim(), "kind = \"none\"");
    }
}
