//! The experiment/model file format: TOML, or JSON with the same keys.
//!
//! The file is read into a [`Node`] tree, then walked by hand so that every error names
//! the file, the dotted key and the row/column (`model.a[2][1]: not a finite number`).
//! The format is documented in docs/file-format.md.
//!
//! One file per part: `doc` (the reader: [`Node`], [`Doc`], [`Table`]), `model` (`[model]`
//! and `discretize`: [`ModelSpec`]), `lti` (state space, transfer functions), `plants`
//! (physical plants), `noise` (`[model.noise]`), `scenario` (`[simulation]`: lengths,
//! profiles, limits, integrators), `simulation` (`[simulation]` as a whole closed- or
//! open-loop run), `design` (`[design]`: the kind and its weights), `limits` (the resource caps), `daq` (`[daq]`: the board of `tiller run`). Each turns file text into library values; the commands
//! call the library with them.

pub mod daq;
pub mod design;
mod doc;
pub mod limits;
mod lti;
mod model;
mod noise;
pub mod pid;
mod plants;
pub mod scenario;
pub mod simulation;

pub use doc::{Doc, Node, Table, read_bytes, read_text, ts_message};
pub use model::{
    Model, ModelSpec, NonlinearPlant, PLANTS, parse_method, parse_model, with_prewarp,
};
pub use noise::Noise;
