//! The files passed between the per-stage subcommands: the model file that
//! `identify` writes and `synth` reads, the controller file that `synth`
//! writes and `generate` reads, and the check of a model file read from
//! disk.

use std::path::Path;

use muplc::pipeline::{self, ExperimentData, Identification};

use super::Failure;

/// The model file of `identify`: the data and the identified model.
#[derive(serde::Serialize, serde::Deserialize)]
pub(super) struct ModelFile {
    pub(super) muplc_version: String,
    pub(super) config_hash: String,
    pub(super) data: ExperimentData,
    pub(super) identification: Identification,
}

/// The controller file of `synth`.
#[derive(serde::Serialize, serde::Deserialize)]
pub(super) struct SynthFile {
    pub(super) muplc_version: String,
    pub(super) config_hash: String,
    pub(super) model: ModelFile,
    pub(super) synthesis: pipeline::Synthesis,
    pub(super) antiwindup: pipeline::AntiWindup,
}

/// Checks a model file read from disk beyond its JSON shape, as the
/// identification that writes it guarantees: its data sets (lengths,
/// finite values in range, the record limit) and its transfer functions
/// (finite, a nonzero denominator, no higher order than identification
/// fits). Errors name the file and the key.
pub(super) fn check_model_file(path: &Path, model: &ModelFile) -> Result<(), Failure> {
    use muplc::lti::TransferFunction;
    let bad = |key: &str, message: String| {
        Failure::Input(anyhow::anyhow!(
            "{}: key `{key}`: {message}",
            path.display()
        ))
    };
    for (key, set) in [
        ("data.estimation", &model.data.estimation),
        ("data.validation", &model.data.validation),
    ] {
        set.validate().map_err(|e| bad(key, e.to_string()))?;
    }
    let uncertain = &model.identification.uncertain;
    // G = q^-nk B/F: its order is at most nk + nb - 1 or nf; W_M is fitted
    // by the magnitude-fit kernel.
    let g_order = 10 * muplc::ident::options::MAX_ORDER + muplc::ident::options::MAX_ORDER;
    let w_order = muplc::lti::magnitude_fit::MAX_MAGNITUDE_FIT_ORDER;
    for (key, tf, max) in [
        ("identification.uncertain.g", &uncertain.g, g_order),
        ("identification.uncertain.w_m", &uncertain.w_m, w_order),
    ] {
        TransferFunction::new(tf.num.clone(), tf.den.clone(), tf.domain)
            .map_err(|e| bad(key, e.to_string()))?;
        let order = tf.num.len().max(tf.den.len()).saturating_sub(1);
        if order > max {
            return Err(bad(
                key,
                format!("order {order} is above {max}, the highest identification fits"),
            ));
        }
    }
    Ok(())
}
