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

/// The columns of a model whose channel delays `io` (p × m, MATLAB's `ioDelay`: seconds
/// when continuous, whole samples when discrete) need not split into input and output
/// delays: column j is the rational part seen from input j alone (its minimal
/// realisation) with the input delay minᵢ io_ij and the output delays io_ij − min, which
/// always split. The model is their sum over the inputs ([`sum_columns`]); each column can
/// be sampled (`c2d`) and absorbed on its own.
pub fn columns_with_io_delay(sys: &StateSpace, io: faer::MatRef<f64>) -> Result<Vec<StateSpace>> {
    let (m, p) = (sys.m(), sys.p());
    sys.check_io_shape(io)?;
    let total = sys.io_delay();
    (0..m)
        .map(|j| {
            let col = StateSpace::new(
                sys.a().to_owned(),
                sys.b().subcols(j, 1).to_owned(),
                sys.c().to_owned(),
                sys.d().subcols(j, 1).to_owned(),
                sys.domain(),
            )?
            .with_names(
                Some(sys.state_names().to_vec()),
                Some(vec![sys.input_names()[j].clone()]),
                Some(sys.output_names().to_vec()),
            )?;
            let col = super::minreal(&col, None)?;
            let d: Vec<f64> = (0..p).map(|i| total[(i, j)] + io[(i, j)]).collect();
            let first = d.iter().copied().fold(f64::INFINITY, f64::min);
            col.with_delays(
                Some(vec![first]),
                Some(d.iter().map(|&v| v - first).collect()),
            )
        })
        .collect()
}

/// The model whose input j drives `cols[j]` (single-input models without delays, all with
/// the same outputs and domain) and whose outputs are the columns' outputs summed: states
/// side by side, each named after its column's input when there are several.
pub fn sum_columns(cols: &[StateSpace]) -> Result<StateSpace> {
    let Some(first) = cols.first() else {
        return Err(ModelError::NoChannels);
    };
    let (p, domain) = (first.p(), first.domain());
    if let Some(c) = cols
        .iter()
        .find(|c| c.m() != 1 || c.p() != p || c.domain() != domain || c.has_delay())
    {
        return Err(ModelError::Shape {
            name: "sum_columns",
            expected: format!("single-input columns with {p} outputs, {domain:?}, no delays"),
            rows: c.p(),
            cols: c.m(),
        });
    }
    let m = cols.len();
    let n: usize = cols.iter().map(|c| c.n()).sum();
    let (mut a, mut b) = (Mat::<f64>::zeros(n, n), Mat::<f64>::zeros(n, m));
    let (mut c, mut d) = (Mat::<f64>::zeros(p, n), Mat::<f64>::zeros(p, m));
    let mut names = Vec::with_capacity(n);
    let mut k = 0;
    for (j, col) in cols.iter().enumerate() {
        let nj = col.n();
        for r in 0..nj {
            for s in 0..nj {
                a[(k + r, k + s)] = col.a()[(r, s)];
            }
            b[(k + r, j)] = col.b()[(r, 0)];
        }
        for i in 0..p {
            for s in 0..nj {
                c[(i, k + s)] = col.c()[(i, s)];
            }
            d[(i, j)] = col.d()[(i, 0)];
        }
        let u = &col.input_names()[0];
        names.extend(col.state_names().iter().map(|x| {
            if m > 1 {
                format!("{x}[{u}]")
            } else {
                x.clone()
            }
        }));
        k += nj;
    }
    let inputs = cols.iter().map(|c| c.input_names()[0].clone()).collect();
    StateSpace::new(a, b, c, d, domain)?.with_names(
        Some(names),
        Some(inputs),
        Some(first.output_names().to_vec()),
    )
}

/// [`absorb_delay`] for channel delays `io` (p × m whole samples) that need not split into
/// input and output delays (they would need MATLAB's internal delays): the columns of
/// [`columns_with_io_delay`], each absorbed, summed. Exact, with the states of each
/// column's minimal realisation and its delay chains.
///
/// ```
/// use tiller::lti::{absorb_io_delay, Domain, StateSpace};
/// use tiller::linalg::diag;
/// // Two decoupled lags, the off-diagonal delay pattern [[1, 3], [4, 0]] does not split.
/// let g = StateSpace::new(diag(&[0.5, 0.8]), diag(&[1.0, 1.0]), tiller::Mat::from_fn(2, 2, |_, _| 1.0), diag(&[0.0, 0.0]), Domain::Discrete(1.0))?;
/// let io = tiller::Mat::from_fn(2, 2, |i, j| [[1.0, 3.0], [4.0, 0.0]][i][j]);
/// let h = absorb_io_delay(&g, io.as_ref())?;
/// assert!(!h.has_delay());
/// // y2 answers u1 after 4 samples of delay and 1 of the lag.
/// let tr = tiller::sim::step_response(&h, 0, 7).unwrap();
/// let y2: Vec<f64> = tr.y.chunks(2).map(|y| y[1]).collect();
/// assert_eq!(&y2[..6], &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn absorb_io_delay(sys: &StateSpace, io: faer::MatRef<f64>) -> Result<StateSpace> {
    let cols = columns_with_io_delay(sys, io)?
        .iter()
        .map(absorb_delay)
        .collect::<Result<Vec<_>>>()?;
    sum_columns(&cols)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_channel_answers_after_its_own_delay() {
        // A coupled 3-state, 2 × 2 model with Wood and Berry's delay pattern in samples,
        // [[1, 3], [7, 3]] (1 + 3 ≠ 3 + 7: no input/output split), against each channel's
        // own step response shifted by its delay.
        let a = crate::linalg::from_rows(&[
            vec![0.6, 0.2, 0.0],
            vec![-0.1, 0.7, 0.1],
            vec![0.0, 0.3, 0.5],
        ])
        .unwrap();
        let b =
            crate::linalg::from_rows(&[vec![1.0, 0.0], vec![0.5, -0.4], vec![0.0, 1.0]]).unwrap();
        let c = crate::linalg::from_rows(&[vec![1.0, 0.0, 0.3], vec![0.2, -1.0, 1.0]]).unwrap();
        let d = Mat::<f64>::zeros(2, 2);
        let g = StateSpace::new(a.clone(), b.clone(), c.clone(), d, Domain::Discrete(1.0)).unwrap();
        let io = Mat::from_fn(2, 2, |i, j| [[1.0, 3.0], [7.0, 3.0]][i][j]);
        assert!(g.clone().with_io_delay(io.as_ref()).is_err());
        let h = absorb_io_delay(&g, io.as_ref()).unwrap();
        assert!(!h.has_delay());
        // Columns: 3 states each, chains of 1 and 3 samples on the inputs, 6 more on
        // y2 of the first column.
        assert_eq!(h.n(), 3 + 1 + 6 + 3 + 3);
        let n_steps = 40;
        for j in 0..2 {
            let got = crate::sim::step_response(&h, j, n_steps).unwrap();
            for i in 0..2 {
                let siso = StateSpace::new(
                    a.clone(),
                    b.subcols(j, 1).to_owned(),
                    c.subrows(i, 1).to_owned(),
                    Mat::zeros(1, 1),
                    Domain::Discrete(1.0),
                )
                .unwrap();
                let want = crate::sim::step_response(&siso, 0, n_steps).unwrap();
                let shift = io[(i, j)] as usize;
                for k in 0..n_steps {
                    let w = if k < shift { 0.0 } else { want.y[k - shift] };
                    let y = got.y[k * 2 + i];
                    assert!(
                        (y - w).abs() < 1e-12,
                        "u{j} → y{i}, k = {k}: {y} against {w}"
                    );
                }
            }
        }
    }

    #[test]
    fn sum_columns_refuses_what_it_cannot_sum() {
        let one = |v: f64| Mat::<f64>::from_fn(1, 1, |_, _| v);
        let s = StateSpace::new(
            one(0.5),
            one(1.0),
            one(1.0),
            one(0.0),
            Domain::Discrete(1.0),
        )
        .unwrap();
        assert!(sum_columns(&[]).is_err());
        let delayed = s.clone().with_delays(Some(vec![2.0]), None).unwrap();
        assert!(sum_columns(&[s.clone(), delayed]).is_err());
        let other = StateSpace::new(
            one(0.5),
            one(1.0),
            one(1.0),
            one(0.0),
            Domain::Discrete(0.1),
        )
        .unwrap();
        assert!(sum_columns(&[s, other]).is_err());
    }
}
