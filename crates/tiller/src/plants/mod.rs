//! Physical plants of the case studies.

mod fossen3dof;
mod helicopter;

pub use fossen3dof::{Fossen3Dof, Fossen3DofNonlinear};
pub use helicopter::{helicopter, Helicopter};
