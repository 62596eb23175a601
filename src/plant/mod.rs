//! The embedded plant: a pilot-operated 4/3 spool valve (Danfoss PVG/PVE
//! type) moved by four PWM-switched on/off micro valves, its simulation,
//! the excitation signals of the paper, and the closed-loop runner.
//!
//! Where to start: [`SpoolValveParams`] (physics, SI units, every default
//! with its source), [`SpoolValve`] (the plant, [`Plant`] trait),
//! [`identification_experiment`] (the paper's §2 data sets),
//! [`static_characteristic`] (steady position against duty),
//! [`run_closed_loop`] with a [`Controller`] and [`step_metrics`].
//!
//! # The hydraulic circuit (`[KMS21]` Fig. 1)
//!
//! Two pilot chambers at the spool ends: A on the left, B on the right. Each
//! is connected to the pilot supply p_S and to tank p_T by an on/off 2/2
//! micro valve, four in a bridge. The supply valves are **normally closed**
//! and the tank valves **normally open**, so that with every coil off both
//! chambers are vented and the centring spring returns the spool to
//! neutral: the actuator fails safe. The command u ∈ [−1, 1] (saturated)
//! selects a coil pair and its PWM duty |u| at the carrier
//! frequency (100 Hz by default, edge-aligned: each period starts with the
//! on time):
//!
//! - u > 0: the left pair switches (supply→A opens, A→tank closes during the
//!   on time), chamber A pressurises, the spool moves **right** (+x);
//! - u < 0: the right pair switches, chamber B pressurises, the spool moves
//!   left;
//! - u = 0: all coils off.
//!
//! The two valves of a pair share one armature travel a ∈ [0, 1] with the
//! first-order lag da/dt = (c − a)/τ, τ = τ_on while the coil c is on and
//! τ_off while it is off; the normally closed valve is open by a, the
//! normally open one by 1 − a.
//!
//! # Equations (state x, v, p_A, p_B, a_L, a_R)
//!
//! Orifice flow with a laminar region (`[Mer67]` ch. 3 for the turbulent law;
//! the blend is the one of the Simscape orifice block), smooth and
//! Lipschitz, turbulent for |Δp| ≫ p_t and linear in Δp for |Δp| ≪ p_t:
//!
//! ```text
//! Q(a, Δp) = a · C_d · A_o · √(2/ρ) · Δp / (Δp² + p_t²)^¼
//! ```
//!
//! Chamber pressures from the compressibility (continuity) equation
//! `[Mer67]` ch. 2, with V_A = V_d + A_s (s + x), V_B = V_d + A_s (s − x)
//! (V_d the dead volume left at the end stop, s the stroke):
//!
//! ```text
//! dp_A/dt = β/V_A · (Q_SA − Q_AT − A_s v)
//! dp_B/dt = β/V_B · (Q_SB − Q_BT + A_s v)
//! ```
//!
//! subject to p ≥ p_cav: a chamber whose oil balance would take it below the
//! cavitation pressure (about 0.1 bar absolute) stays there and fills the
//! missing volume with released air and vapour. The floor is a one-sided
//! constraint applied by projection after every RK4 step, and the released
//! volume V_cav is counted ([`SpoolValve::cavitated_volume`]), so the oil
//! balance ∫(Q_in − Q_out) dt + V_cav = ΔV + ∫V/β dp holds at all times.
//! (The vented chamber that the spool enlarges does cavitate in fast
//! strokes and in the PWM ripple at mid duties: its tank valve cannot refill
//! it faster against at most one bar of suction.)
//!
//! Spool mechanics:
//!
//! ```text
//! m dv/dt = A_s (p_A − p_B) − F_spring(x) − F_flow(x) − b v
//!           − F_c v/√(v² + v_c²) − F_stop(x, v)
//! F_spring = k_c x                                  for |x| ≤ x_c = F_0/k_c
//!          = sign(x) (F_0 + k (|x| − x_c))          otherwise
//! F_flow   = sign(x) · n_e · 2 C_d w (|x| − x_ov)⁺ Δp_m cos θ      [Mer67] ch. 5
//! F_stop   = sign(x) · max(0, k_s (|x| − s) + b_s v sign(x))   for |x| > s
//! ```
//!
//! The preloaded spring rests on the housing at neutral with the contact
//! stiffness k_c, so the spool stays put until the net force exceeds the
//! preload F_0 and the force law is continuous. F_flow is the steady flow
//! force of the main stage (n_e metering edges of area gradient w, opening
//! beyond the overlap x_ov, pressure drop Δp_m held by the compensator, jet
//! angle θ = 69°). The end stops are stiff damped contacts that only push;
//! their mode (≈ 1.3e4 rad/s) lies inside RK4's stability region at the
//! default substep.
//!
//! The output is the spool position in mm as an LVDT reads it, plus white
//! Gaussian noise from a seeded `ChaCha8Rng`.
//!
//! # Simulation
//!
//! The controller holds u over each sample period Ts (0.01 s). Inside it the
//! PWM edges are known in advance; the period is cut at them and each piece
//! of constant coil state is integrated by [`SimulationOptions::integrator`]:
//! by default the adaptive L-stable Rosenbrock method ROS4 (`[HW96]` §IV.7,
//! `rosenbrock.rs`) with the model's exact Jacobian, whose steps follow the
//! accuracy the position needs rather than the stiff modes; as the
//! reference, classical RK4 in equal substeps no longer than
//! [`SimulationOptions::substep`]. For RK4 the hydraulic
//! mode is stiff (β A_s²(1/V_A + 1/V_B)/m gives ≈ 1.2e4 rad/s; coupled
//! with the laminar venting of a chamber at its smallest volume the fastest
//! mode reaches ≈ 5e4 rad/s), so the substep is shortened where needed to
//! [`SpoolValve::stable_substep_limit`], a bound that keeps every
//! linearised mode inside RK4's stability region.
//!
//! # References
//!
//! - `[KMS21]` Kralev, Mitov, Slavov: Robust μ-controller for spool valve
//!   position, pilot operated with switching micro valves (MDPI, 2021),
//!   §1–§2, Fig. 1.
//! - `[Mer67]` H. E. Merritt, *Hydraulic Control Systems*, Wiley 1967:
//!   ch. 2 (fluid properties, compressibility), ch. 3 (orifice flow), ch. 5
//!   (spool valves, flow forces).
//! - `[Man05]` N. D. Manring, *Hydraulic Control Systems*, Wiley 2005.
//! - `[PVE]` Danfoss, *PVE Series 4 Electrohydraulic Actuators, Technical
//!   Information* (pilot pressure 13.5 bar, spool travel ±7 mm).
//! - `[HNW93]` Hairer, Nørsett, Wanner, *Solving Ordinary Differential
//!   Equations I*, 2nd ed., §II.1 (RK4).
//! - `[HNW96]` Hairer, Wanner, *Solving Ordinary Differential Equations II*,
//!   2nd ed., §IV.2 (stability regions of explicit methods), cited as
//!   `[HW96]` in `rosenbrock.rs` (§IV.7, Rosenbrock methods).
//! - `[OS10]` Oppenheim, Schafer, *Discrete-Time Signal Processing*, 3rd
//!   ed., §7.1 (bilinear transform).

mod closed_loop;
mod compensated;
mod excitation;
mod model;
mod params;
mod rosenbrock;
mod simulate;
mod sine_dwell;
#[cfg(test)]
mod tests;

pub use closed_loop::{
    ClosedLoopLog, Controller, StepMetrics, run_closed_loop, step_metrics, step_metrics_in_band,
};
pub use compensated::{CompensatedPlant, DEADBAND_POSITION_FRACTION, measured_deadband};
pub use excitation::{
    AmplitudeRecord, ExperimentConfig, band_limited_random_reference, chirp_with_noise,
    identification_experiment, step_reference, uncertainty_experiment,
};
pub use model::{ChamberFlows, Coils, MicroValveOpenings, ValveState};
pub use params::SpoolValveParams;
pub use simulate::{
    Integrator, SimulationOptions, SpoolValve, StepCounts, SubstepObserver, simulate_open_loop,
    static_characteristic,
};
pub use sine_dwell::{SineDwellOptions, SineDwellPoint, sine_dwell_response};

use crate::dataset::DatasetError;

/// What went wrong in building or running the plant.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    #[error("spool-valve parameter `{field}` = {value}: {reason}")]
    InvalidParameter {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error("simulation option `{field}` = {value}: {reason}")]
    InvalidOption {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error("experiment setting `{field}` = {value}: {reason}")]
    InvalidExperiment {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error("plant input at t = {time} s is not finite ({value})")]
    NonFiniteInput { time: f64, value: f64 },
    #[error("controller output at sample {index} is not finite ({value})")]
    NonFiniteControl { index: usize, value: f64 },
    #[error("the simulation diverged before t = {time} s (a state became non-finite)")]
    Diverged { time: f64 },
    #[error(
        "the adaptive integrator could not meet its tolerance at t = {time} s: the step fell to {step} s (loosen `tolerance` or use integrator = \"rk4_reference\")"
    )]
    StepTooSmall { time: f64, step: f64 },
    #[error("control limits must satisfy u_min < u_max, got [{u_min}, {u_max}]")]
    InvalidLimits { u_min: f64, u_max: f64 },
    #[error("{what} is empty")]
    Empty { what: &'static str },
    #[error(transparent)]
    Dataset(#[from] DatasetError),
}

/// A sampled single-input single-output plant: the embedded spool valve, or
/// any other model a user plugs in.
pub trait Plant {
    /// Returns to the initial state and restarts the noise sequence from
    /// its seed.
    fn reset(&mut self);
    /// Advances one sample period with the input held at `u_applied`.
    fn advance(&mut self, u_applied: f64) -> Result<(), PlantError>;
    /// The measured output now (for the spool valve: position in mm, with
    /// sensor noise).
    fn measure(&mut self) -> f64;
    /// The sample period (s).
    fn sample_time(&self) -> f64;
}
