//! One module per subcommand. Each returns an [`Output`]: the JSON object and the text
//! table, so that `main` only chooses which to print.

pub mod analyze;
pub mod bench;
pub mod check;
pub mod convert;
pub mod decouple;
pub mod design;
pub mod freq;
pub mod ident;
pub mod riccati;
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
