//! `muplc identify`: identification of the plant and its uncertainty
//! weight from the config's data (or `--data`/`--validation`, or the
//! embedded plant's experiment); writes the model file.

use std::path::Path;

use serde_json::json;

use muplc::pipeline;

use super::common::{Bar, experiment, load_config, to_json, write_output_file};
use super::files::ModelFile;
use super::{Failure, Global};

pub(super) fn identify(
    global: Global,
    config_path: Option<&Path>,
    data: Option<&Path>,
    validation: Option<&Path>,
    output: &Path,
) -> Result<(), Failure> {
    let (config, base) = load_config(config_path)?;
    let data = experiment(&config, &base, data, validation)?;
    let mut bar = Bar::new(global);
    let outcome = pipeline::identify(&config, &data, &mut bar);
    bar.finish();
    let identification = outcome?;
    let file = ModelFile {
        muplc_version: env!("CARGO_PKG_VERSION").to_string(),
        config_hash: config.hash(),
        data,
        identification,
    };
    write_output_file(output, &to_json(&file)?)?;
    let m = &file.identification.model;
    if global.json {
        println!(
            "{}",
            json!({
                "file": output.display().to_string(),
                "fit_validation": m.validation.fit_validation_nrmse,
                "lambda": m.lambda,
                "residuals_white": m.validation.residuals.residuals_white,
                "residuals_independent_of_input": m.validation.residuals.residuals_independent_of_input,
            })
        );
    } else if !global.quiet {
        println!(
            "BJ{:?} nk={}: fit {:.1} % on validation data, λ̂ = {:.4e}; {}",
            m.bj.orders(),
            m.bj.nk,
            m.validation.fit_validation_nrmse,
            m.lambda,
            m.validation.verdict
        );
        println!("wrote {}", output.display());
    }
    Ok(())
}
