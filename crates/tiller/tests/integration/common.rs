//! Helpers shared by the integration tests.

use tiller::Mat;
use tiller::linalg::from_rows;
use tiller::lti::{Domain, StateSpace};

/// A matrix from rows (a test writes its data as printed).
pub fn m(rows: &[&[f64]]) -> Mat<f64> {
    from_rows(&rows.iter().map(|r| r.to_vec()).collect::<Vec<_>>()).unwrap()
}

/// The identified helicopter model as the thesis prints it (eq. (7), four decimals), not
/// `tiller::plants::helicopter()`: the reference tests check the library against print.
pub fn helicopter() -> StateSpace {
    let a = m(&[
        &[0.98693, 0.00680, 0.01817, 0.01255],
        &[0.00251, 0.92555, 0.00574, -0.00428],
        &[-0.16821, 0.41685, 0.43939, 0.34065],
        &[0.05298, -1.15616, 0.12515, -0.01020],
    ]);
    let b = m(&[
        &[0.05586, -0.03637],
        &[-0.00944, 0.11051],
        &[0.80150, -1.06704],
        &[-0.20499, 1.77447],
    ]);
    let c = m(&[&[1.0, 0.0, 0.0, 0.0], &[0.0, 1.0, 0.0, 0.0]]);
    StateSpace::new(a, b, c, Mat::zeros(2, 2), Domain::discrete(0.05).unwrap()).unwrap()
}
