//! Synthesis benchmarks (release, one core: `taskset -c 1 cargo bench
//! --bench synth`). Targets: one full γ-iteration on a 24-state generalized
//! plant < 50 ms; the μ upper bound on 200 frequencies of the real closed
//! loop < 50 ms; the whole D-K iteration of the default example < 0.5 s
//! (issue 13), with the DC floor, the loop's |S| and |T| per iteration and
//! the stopping and choice rules.
//!
//! `dk_iteration_default_run` is the issue-13 figure: the whole D-K
//! iteration on the generalized plant of today's default run, built from
//! `tests/data/synth/default_run_models.json` (G and W_M as
//! `pipeline::identify` returns them for `Config::default()`) with the
//! default weights; `tests/synth_default_models.rs` fails when that file
//! is not what the default chain identifies today, or when this way of
//! building the plant differs from `pipeline::synthesize`'s, and
//! regenerates it (`MUPLC_UPDATE_SYNTH_DATA=1`).
//!
//! The `*_spool_reference` / `*_default_example` benches use the older
//! reference spool G and W_M of `tests/data/synth/spool_reference.json`
//! (see its `source`) that the synthesis unit tests share;
//! `dk_iteration_dc_floor_case` the uncertain model of an earlier default
//! run, `tests/data/synth/spool_default_run.json`, on which iteration 2
//! lands on the DC floor.

use divan::{Bencher, black_box};
use muplc::lti::{Domain, StateSpace};
use muplc::synth::mu::{BlockStructure, FullBlock, mu_sweep};
use muplc::synth::{
    ConstantDScale, GeneralizedPlant, ReductionOptions, SynthesisOptions, WeightsConfig,
    discrete_models_from_json, dk_iteration, dk_iteration_with, frequency_grid,
    generalized_plant_from_models, hinf_synthesis, reduce_controller, spool_reference_models,
};
use nalgebra::DMatrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

fn main() {
    divan::main();
}

fn spool_reference_plant() -> GeneralizedPlant {
    let (g, w_m) = spool_reference_models().expect("reference models");
    generalized_plant_from_models(&g, &w_m, &WeightsConfig::default(), None)
        .expect("generalized plant")
}

/// A seeded 24-state plant of the spool valve's shape (w: 2, u: 1, z: 3,
/// y: 1) with poles from −10⁻² to −10³ in a random basis and a biproper
/// measurement (D22 ≠ 0).
fn plant_24_states() -> GeneralizedPlant {
    let n = 24;
    let mut rng = ChaCha8Rng::seed_from_u64(24);
    let mut modal = DMatrix::zeros(n, n);
    let mut i = 0;
    while i < n {
        let magnitude = 10f64.powf(-2.0 + 5.0 * i as f64 / (n - 1) as f64);
        if i + 1 < n && i % 4 == 0 {
            modal[(i, i)] = -0.3 * magnitude;
            modal[(i + 1, i + 1)] = -0.3 * magnitude;
            modal[(i, i + 1)] = magnitude;
            modal[(i + 1, i)] = -magnitude;
            i += 2;
        } else {
            modal[(i, i)] = -magnitude;
            i += 1;
        }
    }
    let mut r =
        |rows, cols| DMatrix::from_fn(rows, cols, |_, _| rng.sample::<f64, _>(StandardNormal));
    let t = r(n, n) + DMatrix::identity(n, n) * 3.0;
    let t_inv = t.clone().try_inverse().expect("invertible basis");
    let a = &t * modal * &t_inv;
    let b = r(n, 3);
    let c = r(4, n);
    let mut d = DMatrix::zeros(4, 3);
    d[(2, 2)] = 0.1;
    d[(3, 1)] = 0.05;
    d[(3, 2)] = 0.02;
    let p = StateSpace::new(a, b, c, d, Domain::Continuous).expect("plant");
    let structure = BlockStructure::new(vec![
        FullBlock { rows: 1, cols: 1 },
        FullBlock { rows: 2, cols: 1 },
    ])
    .expect("structure");
    GeneralizedPlant::new(p, 2, 1, 3, 1, structure, vec![], vec![]).expect("generalized plant")
}

#[divan::bench]
fn gamma_iteration_24_states(bencher: Bencher) {
    let plant = plant_24_states();
    let options = SynthesisOptions::default();
    bencher.bench(|| black_box(hinf_synthesis(&plant, &options).expect("synthesis")));
}

#[divan::bench]
fn gamma_iteration_spool_reference(bencher: Bencher) {
    let plant = spool_reference_plant();
    let options = SynthesisOptions::default();
    bencher.bench(|| black_box(hinf_synthesis(&plant, &options).expect("synthesis")));
}

/// The μ upper and lower bounds on the default 200-point grid of the real
/// closed loop F_l(P, K) with the H∞ controller (responses precomputed).
#[divan::bench]
fn mu_sweep_closed_loop_200_frequencies(bencher: Bencher) {
    let plant = spool_reference_plant();
    let options = SynthesisOptions::default();
    let k = hinf_synthesis(&plant, &options).expect("synthesis").k;
    let omegas = frequency_grid(&plant, &options).expect("grid");
    let closed = plant.close_loop(&k).expect("closed loop");
    let responses = closed.freq_response(&omegas).expect("responses");
    bencher.bench(|| {
        black_box(mu_sweep(&omegas, &responses, &plant.block_structure, 0).expect("sweep"))
    });
}

/// The same including the closed loop's frequency response.
#[divan::bench]
fn mu_analysis_closed_loop_200_frequencies(bencher: Bencher) {
    let plant = spool_reference_plant();
    let options = SynthesisOptions::default();
    let k = hinf_synthesis(&plant, &options).expect("synthesis").k;
    let omegas = frequency_grid(&plant, &options).expect("grid");
    bencher.bench(|| {
        let closed = plant.close_loop(&k).expect("closed loop");
        let responses = closed.freq_response(&omegas).expect("responses");
        black_box(mu_sweep(&omegas, &responses, &plant.block_structure, 0).expect("sweep"))
    });
}

#[divan::bench(sample_count = 10)]
fn dk_iteration_default_example(bencher: Bencher) {
    let plant = spool_reference_plant();
    let options = SynthesisOptions::default();
    bencher.bench(|| black_box(dk_iteration(&plant, &options, &mut |_| {}).expect("D-K")));
}

/// The whole D-K iteration of today's default run (module docs).
#[divan::bench(sample_count = 10)]
fn dk_iteration_default_run(bencher: Bencher) {
    let (g, w_m) =
        discrete_models_from_json(include_str!("../tests/data/synth/default_run_models.json"))
            .expect("default-run models");
    let plant = generalized_plant_from_models(&g, &w_m, &WeightsConfig::default(), None)
        .expect("generalized plant");
    let options = SynthesisOptions::default();
    bencher.bench(|| black_box(dk_iteration(&plant, &options, &mut |_| {}).expect("D-K")));
}

#[divan::bench(sample_count = 10)]
fn dk_iteration_dc_floor_case(bencher: Bencher) {
    let (g, w_m) =
        discrete_models_from_json(include_str!("../tests/data/synth/spool_default_run.json"))
            .expect("default-run models");
    let plant = generalized_plant_from_models(&g, &w_m, &WeightsConfig::default(), None)
        .expect("generalized plant");
    let options = SynthesisOptions::default();
    bencher.bench(|| black_box(dk_iteration(&plant, &options, &mut |_| {}).expect("D-K")));
}

#[divan::bench(sample_count = 10)]
fn reduction_default_example(bencher: Bencher) {
    let plant = spool_reference_plant();
    let dk = dk_iteration(&plant, &SynthesisOptions::default(), &mut |_| {}).expect("D-K");
    let options = ReductionOptions::default();
    bencher.bench(|| black_box(reduce_controller(&plant, &dk, &options).expect("reduction")));
}

#[divan::bench(sample_count = 10)]
fn dk_iteration_default_example_constant_d(bencher: Bencher) {
    let plant = spool_reference_plant();
    let options = SynthesisOptions::default();
    bencher.bench(|| {
        black_box(dk_iteration_with(&plant, &options, &mut |_| {}, &ConstantDScale).expect("D-K"))
    });
}
