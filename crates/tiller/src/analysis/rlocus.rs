//! Root locus: the closed-loop poles of 1 + k L = 0 as the gain k varies.

use crate::c64;
use crate::error::{ModelError, Result};
use crate::lti::{Domain, Poly, StateSpace, ss2tf};

/// The branches of a root locus.
#[derive(Clone, Debug, PartialEq)]
pub struct RootLocus {
    /// The gains, increasing from 0.
    pub gains: Vec<f64>,
    /// For each gain, the closed-loop poles (the roots of D + k N), ordered so that entry
    /// i of consecutive gains lies on the same branch.
    pub poles: Vec<Vec<c64>>,
    /// The open-loop poles (where the branches start, k = 0).
    pub open_poles: Vec<c64>,
    /// The open-loop zeros (where branches end as k → ∞).
    pub zeros: Vec<c64>,
}

/// The root locus of the SISO loop `l` under negative feedback k·L (MATLAB's `rlocus`):
/// the roots of D(x) + k N(x) with L = N/D its minimal transfer function (a discrete
/// loop's delay of d samples as z^d in D), at the gains `gains` (each ≥ 0, increasing),
/// or by default at k = 0 and `points` − 1 log-spaced gains from 10⁻³ k₀ to 10³ k₀,
/// k₀ = 1/|L| at the geometric mean of the loop's pole and zero frequencies (where the
/// locus bends). Branches are followed from gain to gain by nearest-root matching.
/// A continuous delay has no finite root locus: an error (approximate it by `pade`).
///
/// ```
/// use tiller::analysis::rlocus;
/// use tiller::lti::{Domain, Tf, tf2ss};
/// // L = 1/(s (s + 2)): poles −1 ± j√(k − 1) beyond k = 1.
/// let l = tf2ss(&Tf::new(&[1.0], &[1.0, 2.0, 0.0], Domain::Continuous)?)?;
/// let r = rlocus(&l, Some(&[0.0, 2.0]), 0)?;
/// assert!(r.poles[1].iter().all(|p| (p.re + 1.0).abs() < 1e-12 && (p.im.abs() - 1.0).abs() < 1e-12));
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn rlocus(l: &StateSpace, gains: Option<&[f64]>, points: usize) -> Result<RootLocus> {
    if l.p() != 1 || l.m() != 1 {
        return Err(ModelError::NotSiso {
            what: "rlocus",
            outputs: l.p(),
            inputs: l.m(),
        });
    }
    let delay = l.io_delay()[(0, 0)];
    if delay > 0.0 && l.domain() == Domain::Continuous {
        return Err(ModelError::DelayNotRepresentable {
            what: "rlocus",
            why: "a continuous delay gives infinitely many closed-loop poles: approximate it by pade, or sample the loop".into(),
        });
    }
    let tf = ss2tf(&l.without_delays())?;
    let g = tf.get(0, 0);
    let mut den = g.den().coeffs().to_vec();
    den.extend(std::iter::repeat_n(0.0, delay as usize));
    let den = Poly::new(&den)?;
    let num = g.num().clone();
    if num.is_zero() {
        return Err(ModelError::BadParameter(
            "rlocus: the loop is zero; its poles do not move".into(),
        ));
    }
    let open_poles = den.roots()?;
    let zeros = num.roots()?;
    let ks: Vec<f64> = match gains {
        Some(k) => {
            for (i, &x) in k.iter().enumerate() {
                if !(x.is_finite() && x >= 0.0) || (i > 0 && x < k[i - 1]) {
                    return Err(ModelError::BadParameter(format!(
                        "rlocus: gains[{i}] = {x}: gains must be finite, >= 0 and increasing"
                    )));
                }
            }
            k.to_vec()
        }
        None => {
            let f: Vec<f64> = open_poles
                .iter()
                .chain(&zeros)
                .map(|z| match l.domain() {
                    Domain::Continuous => z.norm(),
                    Domain::Discrete(ts) => z.ln().norm() / ts,
                })
                .filter(|x| x.is_finite() && *x > 1e-12)
                .collect();
            let w = if f.is_empty() {
                1.0
            } else {
                (f.iter().map(|x| x.ln()).sum::<f64>() / f.len() as f64).exp()
            };
            let x = match l.domain() {
                Domain::Continuous => c64::new(0.0, w),
                Domain::Discrete(ts) => c64::from_polar(1.0, (w * ts).min(3.0)),
            };
            let mag = (num.eval(x) / den.eval(x)).norm();
            let k0 = if mag.is_finite() && mag > 0.0 {
                1.0 / mag
            } else {
                1.0
            };
            let n = points.max(2);
            let mut v = vec![0.0];
            v.extend(super::freq::logspace(1e-3 * k0, 1e3 * k0, n - 1));
            v
        }
    };
    let mut poles: Vec<Vec<c64>> = Vec::with_capacity(ks.len());
    for &k in &ks {
        let ch = den.add(&num.scale(k));
        let mut r = ch.roots()?;
        if let Some(prev) = poles.last() {
            r = follow(prev, r);
        }
        poles.push(r);
    }
    Ok(RootLocus {
        gains: ks,
        poles,
        open_poles,
        zeros,
    })
}

/// `next` reordered so that entry i is the root nearest `prev[i]` (greedy, closest pairs
/// first); roots beyond `prev`'s count (a degree change) go last.
fn follow(prev: &[c64], mut next: Vec<c64>) -> Vec<c64> {
    let mut out = vec![None; prev.len()];
    let mut pairs: Vec<(f64, usize, usize)> = prev
        .iter()
        .enumerate()
        .flat_map(|(i, p)| {
            next.iter()
                .enumerate()
                .map(move |(j, q)| ((p - q).norm(), i, j))
        })
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut used = vec![false; next.len()];
    for (_, i, j) in pairs {
        if out[i].is_none() && !used[j] {
            out[i] = Some(next[j]);
            used[j] = true;
        }
    }
    let mut rest: Vec<c64> = next
        .drain(..)
        .enumerate()
        .filter(|(j, _)| !used[*j])
        .map(|(_, q)| q)
        .collect();
    let mut v: Vec<c64> = out.into_iter().flatten().collect();
    v.append(&mut rest);
    v
}
