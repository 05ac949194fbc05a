//! The designs the HIL tests run: the helicopter's LQG and the USV's DLQT-I with the case
//! studies' weights.

use tiller::design::{Dlqti, LqgDesign, dlqt_i, lqg_velocity};
use tiller::linalg::diag;
use tiller::lti::StateSpace;
use tiller::plants::{Fossen3Dof, Helicopter, helicopter};

/// The helicopter and its velocity-form LQG (Q = diag(1, 1, 500, 500, 500, 500), R = I).
pub fn heli_lqg() -> (Helicopter, LqgDesign) {
    let h = helicopter();
    let q = diag(&[1.0, 1.0, 500.0, 500.0, 500.0, 500.0]);
    let r = diag(&[1.0, 1.0]);
    let d = lqg_velocity(&h.model, q.as_ref(), r.as_ref(), None, r.as_ref()).unwrap();
    (h, d)
}

/// CyberShip I (x_g = 0) sampled by ZOH at `ts`, and its DLQT-I with Q = R = I.
pub fn usv_dlqti(ts: f64) -> (StateSpace, Dlqti) {
    let sys = Fossen3Dof::cybership1(0.0).linear_model().unwrap();
    let sys = tiller::discretize::c2d(&sys, ts, tiller::discretize::Method::Zoh).unwrap();
    let q = diag(&[1.0, 1.0, 1.0]);
    let d = dlqt_i(&sys, q.as_ref(), q.as_ref()).unwrap();
    (sys, d)
}
