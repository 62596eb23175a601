//! The crate's error: one variant per stage, each wrapping that stage's own
//! typed error (which holds the facts).

use crate::antiwindup::{AntiWindupError, DiscreteControllerError};
use crate::codegen::CodegenError;
use crate::config::ConfigError;
use crate::dataset::DatasetError;
use crate::design_check::DesignCheckError;
use crate::ident::IdentError;
use crate::plant::PlantError;
use crate::synth::SynthError;
use crate::verify::VerifyError;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("{}", prefixed("data", .0))]
    Dataset(#[from] DatasetError),
    #[error("{}", prefixed("plant simulation", .0))]
    Plant(#[from] PlantError),
    #[error("{}", prefixed("identification", .0))]
    Ident(#[from] IdentError),
    #[error("{}", prefixed("synthesis", .0))]
    Synth(#[from] SynthError),
    #[error("{}", prefixed("anti-windup", .0))]
    AntiWindup(#[from] AntiWindupError),
    #[error("{}", prefixed("discrete controller", .0))]
    DiscreteController(#[from] DiscreteControllerError),
    #[error("{}", prefixed("code generation", .0))]
    Codegen(#[from] CodegenError),
    // Prefixed as before the verification left codegen, so that messages
    // (and the tests and scripts that read them) stay the same.
    #[error("{}", prefixed("code generation", .0))]
    Verify(#[from] VerifyError),
    #[error("{}", prefixed("design check", .0))]
    DesignCheck(#[from] DesignCheckError),
    #[error("verification: {0}")]
    Verification(String),
}

/// `stage: message`, unless the stage's own message already starts with
/// the stage's name (many do: "anti-windup: …").
fn prefixed(stage: &str, error: &dyn std::fmt::Display) -> String {
    let message = error.to_string();
    if message.starts_with(stage) {
        message
    } else {
        format!("{stage}: {message}")
    }
}

impl Error {
    /// Whether the error is the user's input (config, data files), as
    /// opposed to a stage that could not finish or a check that failed.
    pub fn is_input_error(&self) -> bool {
        matches!(self, Error::Config(_) | Error::Dataset(_))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stage_is_named_once() {
        let own = Error::AntiWindup(AntiWindupError::NoStates);
        assert_eq!(own.to_string(), "anti-windup: the controller has no states");
        let foreign = Error::AntiWindup(AntiWindupError::NotSiso {
            inputs: 2,
            outputs: 1,
        });
        assert!(foreign.to_string().starts_with("anti-windup needs"));
        let plain = Error::Verification("x".to_string());
        assert_eq!(plain.to_string(), "verification: x");
    }
}
