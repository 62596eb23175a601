//! `muplc generate`: the design check, the ST function block and PLCopen
//! XML, and their verification, from a controller file written by
//! `synth`; writes the PLC files (.st, .xml, controller file for
//! `muplc verify`) if the gate passes.

use std::path::Path;

use anyhow::Context;
use serde_json::json;

use muplc::output::{Claim, Protected};
use muplc::pipeline;

use super::common::{Bar, load_config, output_failure, plc_set, read_json, set_paths};
use super::files::SynthFile;
use super::run::{plc_gate, print_design_check};
use super::{Failure, Global, input};

pub(super) fn generate(
    global: Global,
    config_path: Option<&Path>,
    controller: &Path,
    output: Option<&Path>,
) -> Result<(), Failure> {
    let (config, _) = load_config(config_path)?;
    let file: SynthFile = read_json(controller)?;
    file.antiwindup
        .discrete
        .validate()
        .with_context(|| format!("{}: antiwindup.discrete", controller.display()))
        .map_err(input)?;
    let dir = output
        .map(Path::to_path_buf)
        .unwrap_or_else(|| config.resolve_dir(&config.output.plc_dir));
    let inputs = config_path
        .map(Path::to_path_buf)
        .into_iter()
        .chain([controller.to_path_buf()])
        .collect();
    let claim = Claim::new(&[&dir], &Protected { inputs }).map_err(output_failure)?;
    let description = format!(
        "{}: mu-controller of order {} reduced to {}, anti-windup M = {}",
        config.name,
        file.synthesis.dk.controller.k.order(),
        file.synthesis.reduced.order,
        file.antiwindup.reduced.choice
    );
    let mut bar = Bar::new(global);
    let plant_interface = pipeline::plant_interface(&file.model.data, &file.model.identification);
    let outcome = pipeline::design_check(
        &config,
        &file.model.identification.uncertain,
        &file.synthesis,
        &file.antiwindup,
        &mut bar,
    )
    .and_then(|design| {
        let code = pipeline::generate_code(
            &config,
            &file.antiwindup.discrete,
            &plant_interface,
            &description,
            design.header_warning(),
            &file.antiwindup.evaluation.plant,
            &mut bar,
        )?;
        let verification =
            pipeline::verify_code(&config, &file.antiwindup.discrete, &code, &mut bar)?;
        Ok((design, code, verification))
    });
    bar.finish();
    let (design, code, verification) = outcome?;
    if !global.quiet && !global.json {
        print_design_check(&design);
    }
    plc_gate(&config, &verification, &design).map_err(|reason| {
        Failure::Failed(anyhow::anyhow!(
            "{reason}; {} is left as it was",
            dir.display()
        ))
    })?;
    let set = plc_set(&dir, &config, &code, &file.antiwindup.discrete)?;
    let written = set_paths(&set);
    claim.commit(&[set]).map_err(output_failure)?;
    if global.json {
        println!(
            "{}",
            json!({
                "files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
                "verification_passed": verification.equivalence.passed(),
                "software_in_the_loop_bit_identical": verification.sil.bit_identical,
                "design_check_passed": design.passed,
                "design_check": design.summary,
            })
        );
    } else if !global.quiet {
        for path in &written {
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}
