//! Drawing one valve: its seed, its deviations z (one per spread, in σ or
//! half-widths) and the plant parameters they give.
//!
//! Valve k of a campaign with seed S draws from stream k of
//! `ChaCha8Rng::seed_from_u64(S)`: its first word is the valve's seed, from
//! which a fresh ChaCha8 draws the deviations in the fixed order of
//! [`ParameterSpreads::entries`] (every entry draws, zero width or not, so
//! changing one spread leaves the others' draws alone) and, with
//! `independent_noise`, the sensor-noise seed. A valve therefore depends on
//! (S, k) only: not on the thread that runs it, the shard, or the other
//! valves.
//!
//! Temperature (`[D341]`): the kinematic viscosity of ISO VG 46 mineral oil
//! follows Walther's equation log₁₀ log₁₀(ν + 0.7) = A − B log₁₀ T (ν in
//! mm²/s, T in K) through ν(40 °C) = 46 mm²/s and ν(100 °C) = 6.8 mm²/s
//! (viscosity index ≈ 100); the viscous friction scales with ν(T)/ν(40 °C)
//! (Petroff shear is linear in the dynamic viscosity; the density changes
//! by < 0.1 %/K and is left out), the bulk modulus with
//! 1 + [`BULK_MODULUS_TEMPERATURE_COEFFICIENT`]·(T − 40 °C).

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::options::{
    BULK_MODULUS_TEMPERATURE_COEFFICIENT, Distribution, NOMINAL_OIL_TEMPERATURE_C,
    NORMAL_TRUNCATION, ParameterSpreads, RobustnessOptions,
};
use crate::plant::{SimulationOptions, SpoolValveParams};

/// Number of spreads (entries of [`ParameterSpreads::entries`]).
pub const SPREADS: usize = 13;

/// The deviation of each parameter of one valve, in the spread's units of
/// width (uniform: in [−1, 1]; normal: in σ, |z| ≤ 3), in entry order.
#[derive(Debug, Clone, PartialEq)]
pub struct Deviation {
    pub z: [f64; SPREADS],
}

impl Deviation {
    /// Every parameter at its nominal value.
    pub fn nominal() -> Self {
        Deviation { z: [0.0; SPREADS] }
    }

    /// Sets the deviation of the entry `name` (no effect for an unknown
    /// name).
    pub fn set(&mut self, name: &str, z: f64) {
        let spreads = ParameterSpreads::default();
        if let Some(i) = spreads.entries().iter().position(|(n, _)| *n == name) {
            self.z[i] = z;
        }
    }
}

/// The seed of valve `index` in a campaign seeded with `seed`.
pub fn valve_seed(seed: u64, index: usize) -> u64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index as u64);
    rng.next_u64()
}

/// The seed of random reference `realization` of the valve seeded with
/// `valve_seed`: the first word of stream 1 + `realization` of the
/// valve's generator (the deviations draw from stream 0), so a valve's
/// references depend on its seed only and one more reference per valve
/// leaves the others as they were.
pub fn reference_seed(valve_seed: u64, realization: usize) -> u64 {
    let mut rng = ChaCha8Rng::seed_from_u64(valve_seed);
    rng.set_stream(1 + realization as u64);
    rng.next_u64()
}

/// One drawn valve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValveDraw {
    pub index: usize,
    pub seed: u64,
    /// Oil temperature (°C).
    pub oil_temperature_c: f64,
    pub plant: SpoolValveParams,
    /// What the valve's closed-loop runs are simulated with: the run's
    /// options at their closed-loop tolerance
    /// ([`SimulationOptions::closed_loop`]), noise and PWM phase drawn.
    pub simulation: SimulationOptions,
}

/// Draws valve `index` (module docs).
pub fn draw(
    options: &RobustnessOptions,
    plant: &SpoolValveParams,
    sim: &SimulationOptions,
    index: usize,
) -> ValveDraw {
    let seed = valve_seed(options.seed, index);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut deviation = Deviation::nominal();
    for (z, (_, spread)) in deviation.z.iter_mut().zip(options.parameters.entries()) {
        *z = match spread.distribution {
            Distribution::Uniform => rng.random_range(-1.0..=1.0),
            Distribution::Normal => loop {
                let z: f64 = rng.sample(StandardNormal);
                if z.abs() <= NORMAL_TRUNCATION {
                    break z;
                }
            },
        };
    }
    let noise_seed = rng.next_u64();
    // A closed-loop run: at the closed-loop tolerance.
    let (plant, mut simulation) = apply(&options.parameters, &deviation, plant, &sim.closed_loop());
    if options.parameters.independent_noise {
        simulation.seed = noise_seed;
    }
    ValveDraw {
        index,
        seed,
        oil_temperature_c: NOMINAL_OIL_TEMPERATURE_C
            + options
                .parameters
                .oil_temperature
                .apply(0.0, deviation.z[1]),
        plant,
        simulation,
    }
}

/// Kinematic viscosity of ISO VG 46 oil at `celsius` (mm²/s), Walther's
/// equation through the grade's two reference points (module docs).
pub fn viscosity_vg46(celsius: f64) -> f64 {
    let walther = |nu: f64| (nu + 0.7f64).log10().log10();
    let (t40, t100) = (313.15f64.log10(), 373.15f64.log10());
    let (w40, w100) = (walther(46.0), walther(6.8));
    let b = (w40 - w100) / (t100 - t40);
    let a = w40 + b * t40;
    let w = a - b * (celsius + 273.15).log10();
    10f64.powf(10f64.powf(w)) - 0.7
}

/// The plant and simulation options of a valve with `deviation` from the
/// nominal `plant` and `sim`; zero deviations keep every nominal value bit
/// for bit.
pub fn apply(
    spreads: &ParameterSpreads,
    deviation: &Deviation,
    plant: &SpoolValveParams,
    sim: &SimulationOptions,
) -> (SpoolValveParams, SimulationOptions) {
    let z = &deviation.z;
    let mut p = plant.clone();
    let mut s = sim.clone();
    p.supply_pressure = spreads.supply_pressure.apply(p.supply_pressure, z[0]);
    let temperature_offset = spreads.oil_temperature.apply(0.0, z[1]);
    p.viscous_friction = spreads.viscous_friction.apply(p.viscous_friction, z[2]);
    p.coulomb_friction = spreads.coulomb_friction.apply(p.coulomb_friction, z[3]);
    p.bulk_modulus = spreads.bulk_modulus.apply(p.bulk_modulus, z[4]);
    if temperature_offset != 0.0 {
        let t = NOMINAL_OIL_TEMPERATURE_C + temperature_offset;
        p.viscous_friction *= viscosity_vg46(t) / viscosity_vg46(NOMINAL_OIL_TEMPERATURE_C);
        p.bulk_modulus *= 1.0 + BULK_MODULUS_TEMPERATURE_COEFFICIENT * temperature_offset;
    }
    p.spring_rate = spreads.spring_rate.apply(p.spring_rate, z[5]);
    p.spring_preload = spreads.spring_preload.apply(p.spring_preload, z[6]);
    p.moving_mass = spreads.moving_mass.apply(p.moving_mass, z[7]);
    p.micro_valve_diameter = spreads
        .micro_valve_diameter
        .apply(p.micro_valve_diameter, z[8]);
    p.solenoid_on_time_constant = spreads
        .solenoid_on_time_constant
        .apply(p.solenoid_on_time_constant, z[9]);
    p.solenoid_off_time_constant = spreads
        .solenoid_off_time_constant
        .apply(p.solenoid_off_time_constant, z[10]);
    s.noise_std_mm = spreads.sensor_noise.apply(s.noise_std_mm, z[11]);
    let phase = spreads.pwm_phase.apply(s.pwm_phase, z[12]);
    s.pwm_phase = if phase == s.pwm_phase {
        phase
    } else {
        // rem_euclid can round a tiny negative phase up to exactly 1.0.
        let wrapped = phase.rem_euclid(1.0);
        if wrapped >= 1.0 { 0.0 } else { wrapped }
    };
    (p, s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_viscosity_law_passes_through_the_grade_points() {
        // ISO 3448: VG 46 is 46 mm²/s at 40 °C; 6.8 mm²/s at 100 °C is the
        // grade's value at viscosity index 100.
        assert!((viscosity_vg46(40.0) - 46.0).abs() < 1e-9);
        assert!((viscosity_vg46(100.0) - 6.8).abs() < 1e-9);
        // Colder is thicker, monotonically; at 20 °C a VG 46 oil is about
        // 130 mm²/s (ASTM D341 chart).
        let nu20 = viscosity_vg46(20.0);
        assert!(nu20 > 110.0 && nu20 < 150.0, "{nu20}");
        assert!(viscosity_vg46(60.0) < 46.0);
    }

    #[test]
    fn zero_deviation_keeps_every_nominal_value() {
        let (p, s) = apply(
            &ParameterSpreads::default(),
            &Deviation::nominal(),
            &SpoolValveParams::default(),
            &SimulationOptions::default(),
        );
        assert_eq!(p, SpoolValveParams::default());
        assert_eq!(s, SimulationOptions::default());
    }

    #[test]
    fn draws_stay_inside_their_spreads_and_depend_on_seed_and_index_only() {
        let options = RobustnessOptions::default();
        let (plant, sim) = (SpoolValveParams::default(), SimulationOptions::default());
        let a = draw(&options, &plant, &sim, 7);
        assert_eq!(a, draw(&options, &plant, &sim, 7));
        assert_ne!(a, draw(&options, &plant, &sim, 8));
        for k in 0..200 {
            let v = draw(&options, &plant, &sim, k);
            let rel = |x: f64, nominal: f64| (x / nominal - 1.0).abs();
            assert!(rel(v.plant.supply_pressure, plant.supply_pressure) <= 0.1 + 1e-12);
            assert!(rel(v.plant.spring_rate, plant.spring_rate) <= 0.1 + 1e-12);
            assert!((0.0..1.0).contains(&v.simulation.pwm_phase));
            assert!((20.0..=60.0).contains(&v.oil_temperature_c));
            assert!(v.plant.validate().is_ok());
        }
    }
}
