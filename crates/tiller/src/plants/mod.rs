//! Physical plants of the case studies.

mod fossen3dof;

pub use fossen3dof::Fossen3Dof;
