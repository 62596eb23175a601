//! `tests/data/synth/default_run_models.json` holds G and W_M exactly as
//! today's default run identifies them (`Config::default()`, the embedded
//! valve: `pipeline::simulated_experiment` then `pipeline::identify`), so
//! that `benches/synth.rs` measures the D-K iteration of the default run
//! and not of an older model. This test recomputes them and fails when the
//! committed file differs in any bit; after a change to the default
//! experiment, identification or weights, regenerate it with
//!
//! ```text
//! MUPLC_UPDATE_SYNTH_DATA=1 cargo test --release --test synth_default_models
//! ```
//!
//! It also checks that the bench's way of building the generalized plant
//! from the file (`synth::generalized_plant_from_models`) gives the plant
//! that `pipeline::synthesize` builds for the default run.

use std::path::Path;

use muplc::config::Config;
use muplc::pipeline::{self, Silent};
use muplc::synth::{discrete_models_from_json, generalized_plant_from_models};

const FILE: &str = "tests/data/synth/default_run_models.json";

const SOURCE: &str = "G and W_M of the default run (Config::default(): the embedded spool \
valve's default identification experiment, identification and W_M fit) exactly as \
muplc::pipeline::identify returns them (serde_json, full precision; descending powers of z). \
Written and checked bit for bit by tests/synth_default_models.rs; regenerate with \
MUPLC_UPDATE_SYNTH_DATA=1 cargo test --release --test synth_default_models. benches/synth.rs \
(dk_iteration_default_run) builds its generalized plant from it with the default weights.";

#[test]
fn the_committed_default_run_models_are_todays_default_identification() {
    let config = Config::default();
    let data = pipeline::simulated_experiment(&config).expect("experiment");
    let identification = pipeline::identify(&config, &data, &mut Silent).expect("identified");
    let (g, w_m) = (&identification.uncertain.g, &identification.uncertain.w_m);
    let document = serde_json::json!({
        "source": SOURCE,
        "ts": g.domain.sample_time(),
        "g": { "num": g.num, "den": g.den },
        "w_m": { "num": w_m.num, "den": w_m.den },
    });
    let text = serde_json::to_string_pretty(&document).expect("serializes") + "\n";
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(FILE);
    if std::env::var_os("MUPLC_UPDATE_SYNTH_DATA").is_some() {
        std::fs::write(&path, &text).expect("writes the reference data");
    }
    let committed = std::fs::read_to_string(&path).expect("the committed file");
    assert!(
        committed == text,
        "{FILE} is not what the default chain identifies today; regenerate it with \
         MUPLC_UPDATE_SYNTH_DATA=1 cargo test --release --test synth_default_models"
    );

    // The bench's plant is the pipeline's plant of the default run.
    let (g_file, w_m_file) = discrete_models_from_json(&committed).expect("reads");
    assert_eq!((&g_file, &w_m_file), (g, w_m));
    let bench_plant = generalized_plant_from_models(&g_file, &w_m_file, &config.weights, None)
        .expect("generalized plant");
    let synthesis_input = muplc::synth::continuous_models(g, w_m, None).expect("continuous");
    let mut pipeline_plant =
        muplc::synth::generalized_plant(&synthesis_input.0, &synthesis_input.1, &config.weights)
            .expect("generalized plant");
    pipeline_plant.sample_time = g.domain.sample_time();
    assert_eq!(bench_plant, pipeline_plant);
}
