//! `muplc simulate`: the identification experiment on the embedded plant,
//! written as the estimation and validation CSV files (t,u,y).

use std::path::Path;

use serde_json::json;

use muplc::pipeline;

use super::common::{load_config, write_output_file};
use super::{Failure, Global};

pub(super) fn simulate(
    global: Global,
    config_path: Option<&Path>,
    output: &Path,
) -> Result<(), Failure> {
    let (config, _) = load_config(config_path)?;
    let data = pipeline::simulated_experiment(&config)?;
    let mut written = Vec::new();
    for (name, set) in [
        ("identification.csv", &data.estimation),
        ("validation.csv", &data.validation),
    ] {
        let mut bytes = Vec::new();
        set.write_csv(&mut bytes)
            .map_err(|e| Failure::Failed(e.into()))?;
        let path = output.join(name);
        write_output_file(&path, &bytes)?;
        written.push(path);
    }
    if global.json {
        println!(
            "{}",
            json!({
                "files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
                "samples": data.estimation.len(),
                "ts": data.estimation.ts,
            })
        );
    } else if !global.quiet {
        for path in &written {
            println!(
                "wrote {} ({} samples at Ts = {} s)",
                path.display(),
                data.estimation.len(),
                data.estimation.ts
            );
        }
    }
    Ok(())
}
