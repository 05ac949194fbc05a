//! Delays as states: [`absorb_delay`] (MATLAB's `absorbDelay`), for the designs that
//! need the whole state of a delayed plant (state feedback, LQG on the delayed model).

use super::{Domain, StateSpace};
use crate::error::{ModelError, Result};
use faer::Mat;

/// The discrete model with its input and output delays turned into states: input j
/// delayed by d_j samples gets the chain s₁(k+1) = u_j(k), s_l(k+1) = s_{l−1}(k) and the
/// rational part reads s_{d_j}; output i delayed by d_i samples is the end of a chain fed
/// by the rational part's output. The states are the rational part's, then each input's
/// chain (oldest last), then each output's. The result has no delays and the same
/// response; it has Σd more states. A continuous delay has no finite realisation: use
/// [`crate::discretize::pade`], or sample the model first.
///
/// ```
/// use tiller::lti::{absorb_delay, Domain, StateSpace};
/// use tiller::linalg::diag;
/// let g = StateSpace::new(diag(&[0.5]), diag(&[1.0]), diag(&[1.0]), diag(&[0.0]), Domain::Discrete(1.0))?
///     .with_delays(Some(vec![2.0]), None)?;
/// let h = absorb_delay(&g)?;
/// assert_eq!((h.n(), h.has_delay()), (3, false));
/// // Three samples from input to output: two of delay and one of the lag.
/// let tr = tiller::sim::step_response(&h, 0, 4).unwrap();
/// assert_eq!(tr.y, vec![0.0, 0.0, 0.0, 1.0]);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn absorb_delay(sys: &StateSpace) -> Result<StateSpace> {
    if !sys.has_delay() {
        return Ok(sys.clone());
    }
    let Domain::Discrete(ts) = sys.domain() else {
        return Err(ModelError::DelayNotRepresentable {
            what: "absorb_delay",
            why: "a continuous delay has no finite state-space realisation: approximate it by pade, or sample the model (c2d) first".into(),
        });
    };
    let (n, m, p) = (sys.n(), sys.m(), sys.p());
    let din: Vec<usize> = sys.input_delay().iter().map(|&d| d as usize).collect();
    let dout: Vec<usize> = sys.output_delay().iter().map(|&d| d as usize).collect();
    let ni: usize = din.iter().sum();
    let no: usize = dout.iter().sum();
    let nt = n + ni + no;
    let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
    let mut at = Mat::<f64>::zeros(nt, nt);
    let mut bt = Mat::<f64>::zeros(nt, m);
    // The rational part's input j: u_j itself, or the last state of its chain; its
    // output row i is [C_i over x, D_ij over those inputs].
    let mut feed = vec![None; m];
    let mut k = n;
    let mut names = sys.state_names().to_vec();
    for j in 0..m {
        if din[j] == 0 {
            continue;
        }
        bt[(k, j)] = 1.0;
        for l in 1..din[j] {
            at[(k + l, k + l - 1)] = 1.0;
        }
        let u = &sys.input_names()[j];
        names.extend((1..=din[j]).map(|l| format!("{u}(k-{l})")));
        feed[j] = Some(k + din[j] - 1);
        k += din[j];
    }
    for i in 0..n {
        for l in 0..n {
            at[(i, l)] = a[(i, l)];
        }
        for j in 0..m {
            match feed[j] {
                None => bt[(i, j)] = b[(i, j)],
                Some(s) => at[(i, s)] = b[(i, j)],
            }
        }
    }
    // y_raw = C x + D u' as a row over [states | inputs].
    let raw = |i: usize| -> (Vec<f64>, Vec<f64>) {
        let mut row = vec![0.0; nt];
        let mut du = vec![0.0; m];
        row[..n].copy_from_slice(&(0..n).map(|l| c[(i, l)]).collect::<Vec<_>>());
        for j in 0..m {
            match feed[j] {
                None => du[j] = d[(i, j)],
                Some(s) => row[s] = d[(i, j)],
            }
        }
        (row, du)
    };
    let mut ct = Mat::<f64>::zeros(p, nt);
    let mut dt = Mat::<f64>::zeros(p, m);
    for i in 0..p {
        let (row, du) = raw(i);
        if dout[i] == 0 {
            for l in 0..nt {
                ct[(i, l)] = row[l];
            }
            for j in 0..m {
                dt[(i, j)] = du[j];
            }
            continue;
        }
        // The chain's first state takes y_raw(k); the output reads its last.
        for l in 0..nt {
            at[(k, l)] = row[l];
        }
        for j in 0..m {
            bt[(k, j)] = du[j];
        }
        for l in 1..dout[i] {
            at[(k + l, k + l - 1)] = 1.0;
        }
        ct[(i, k + dout[i] - 1)] = 1.0;
        let y = &sys.output_names()[i];
        names.extend((1..=dout[i]).map(|l| format!("{y}(k-{l})")));
        k += dout[i];
    }
    StateSpace::new(at, bt, ct, dt, Domain::Discrete(ts))?.with_names(
        Some(names),
        Some(sys.input_names().to_vec()),
        Some(sys.output_names().to_vec()),
    )
}
