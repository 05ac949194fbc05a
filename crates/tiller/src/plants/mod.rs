//! Physical plants of the case studies.

mod fopdt;
mod fossen3dof;
mod helicopter;

pub use fopdt::Fopdt;

pub use fossen3dof::{Fossen3Dof, Fossen3DofNonlinear};
pub use helicopter::{Helicopter, helicopter};
