//! `muplc synth`: the μ-synthesis, reduction and anti-windup from a model
//! file written by `identify`; writes the controller file.

use std::path::Path;

use serde_json::json;

use muplc::pipeline;

use super::common::{Bar, load_config, read_json, to_json, write_output_file};
use super::files::{ModelFile, SynthFile, check_model_file};
use super::{Failure, Global};

pub(super) fn synth(
    global: Global,
    config_path: Option<&Path>,
    model: &Path,
    output: &Path,
) -> Result<(), Failure> {
    let (config, _) = load_config(config_path)?;
    let model_path = model;
    let model: ModelFile = read_json(model_path)?;
    check_model_file(model_path, &model)?;
    let mut bar = Bar::new(global);
    let outcome = pipeline::synthesize(&config, &model.identification.uncertain, &mut bar)
        .and_then(|synthesis| {
            pipeline::anti_windup(
                &config,
                &model.identification,
                &synthesis,
                &model.data,
                &mut bar,
            )
            .map(|aw| (synthesis, aw))
        });
    bar.finish();
    let (synthesis, antiwindup) = outcome?;
    let file = SynthFile {
        muplc_version: env!("CARGO_PKG_VERSION").to_string(),
        config_hash: config.hash(),
        model,
        synthesis,
        antiwindup,
    };
    write_output_file(output, &to_json(&file)?)?;
    let dk = &file.synthesis.dk;
    if global.json {
        println!(
            "{}",
            json!({
                "file": output.display().to_string(),
                "peak_mu": dk.peak_mu,
                "reduced_order": file.synthesis.reduced.order,
                "anti_windup": file.antiwindup.reduced.choice,
            })
        );
    } else if !global.quiet {
        println!(
            "peak μ {:.4} (order {}), reduced to order {}; anti-windup M = {}",
            dk.peak_mu,
            dk.controller.k.order(),
            file.synthesis.reduced.order,
            file.antiwindup.reduced.choice
        );
        println!("wrote {}", output.display());
    }
    Ok(())
}
