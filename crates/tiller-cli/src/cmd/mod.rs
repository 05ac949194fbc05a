//! One module per subcommand. Each returns an [`Output`]: the JSON object and the text
//! table, so that `main` only chooses which to print.

pub mod analyze;
pub mod bench;
pub mod check;
pub mod convert;
pub mod daq;
pub mod decouple;
pub mod design;
pub mod device;
pub mod export;
pub mod freq;
pub mod hil;
pub mod ident;
pub mod riccati;
pub mod sigma;
pub mod simulate;
pub mod tune;

use serde_json::Value;

/// What a command produces.
pub struct Output {
    /// The JSON object printed with `--json`.
    pub json: Value,
    /// The readable text printed otherwise.
    pub text: String,
}

/// The file's `[model]` as a state-space model, with the loaded document (for its name and
/// keyed errors).
pub(crate) fn load_model(
    path: &std::path::Path,
) -> Result<(crate::file::Doc, tiller::lti::StateSpace), crate::error::CliError> {
    let doc = crate::file::Doc::load(path)?;
    let spec = crate::file::parse_model(&doc)?;
    let sys = spec
        .model
        .to_ss()
        .map_err(|e| crate::error::CliError::at(&doc.file, "model", e))?;
    Ok((doc, sys))
}
