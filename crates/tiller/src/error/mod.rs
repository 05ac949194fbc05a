//! Typed errors, one enum per layer. Every variant says what went wrong and where.

mod design;
mod ident;
mod model;
mod riccati;
mod sim;

pub use design::*;
pub use ident::*;
pub use model::*;
pub use riccati::*;
pub use sim::*;
