//! The 2-DoF helicopter's identified discrete model (UFPA thesis, eqs. 6–12): states
//! [ψ, θ, ψ̇, θ̇] (yaw, pitch and their discrete derivatives), inputs [u_l, u_v] (rotor
//! voltages), outputs [ψ, θ], Ts = 0.05 s, with the process-noise input Γ and the noise
//! variances the thesis identifies.

use crate::linalg::from_rows;
use crate::lti::{Domain, StateSpace};
use faer::Mat;

/// The identified model with its noise description.
#[derive(Clone, Debug)]
pub struct Helicopter {
    /// x(k) = A x(k−1) + B u(k−1) + Γ w(k−1), y = C x + v.
    pub model: StateSpace,
    /// Γ, 4×4.
    pub gamma: Mat<f64>,
    /// Variances of w.
    pub w_var: [f64; 4],
    /// Variances of v.
    pub v_var: [f64; 2],
}

fn rows(r: &[&[f64]]) -> Mat<f64> {
    from_rows(&r.iter().map(|x| x.to_vec()).collect::<Vec<_>>()).expect("constant rows")
}

/// The case-study model, as printed (decimal commas turned into points).
///
/// ```
/// let h = tiller::plants::helicopter();
/// assert_eq!((h.model.n(), h.model.m(), h.model.p()), (4, 2, 2));
/// ```
pub fn helicopter() -> Helicopter {
    let a = rows(&[
        &[0.98693, 0.00680, 0.01817, 0.01255],
        &[0.00251, 0.92555, 0.00574, -0.00428],
        &[-0.16821, 0.41685, 0.43939, 0.34065],
        &[0.05298, -1.15616, 0.12515, -0.01020],
    ]);
    let b = rows(&[
        &[0.05586, -0.03637],
        &[-0.00944, 0.11051],
        &[0.80150, -1.06704],
        &[-0.20499, 1.77447],
    ]);
    let c = rows(&[&[1.0, 0.0, 0.0, 0.0], &[0.0, 1.0, 0.0, 0.0]]);
    let gamma = rows(&[
        &[0.00374, 0.00599, -0.01101, -0.01207],
        &[-0.01709, 0.08964, -0.00304, -0.00583],
        &[-0.09341, 0.35006, -0.26538, -0.34307],
        &[-0.41855, 2.28729, -0.07562, -0.20413],
    ]);
    let model = StateSpace::new(a, b, c, Mat::zeros(2, 2), Domain::Discrete(0.05))
        .expect("constant dimensions");
    Helicopter {
        model,
        gamma,
        w_var: [0.00146, 0.00027, 0.14741, 0.06085],
        v_var: [0.00146, 0.00027],
    }
}
