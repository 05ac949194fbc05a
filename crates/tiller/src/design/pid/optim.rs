//! Nelder–Mead simplex minimisation (Nelder and Mead 1965, with the standard coefficients
//! of Lagarias et al. 1998: reflection 1, expansion 2, contraction ½, shrink ½), the
//! continuous optimiser of the PID tunings.

/// The result of [`nelder_mead`].
#[derive(Clone, Debug, PartialEq)]
pub struct Minimum {
    /// The best point found.
    pub x: Vec<f64>,
    /// f there.
    pub f: f64,
    /// Evaluations of f.
    pub evaluations: usize,
}

/// Minimises `f` from `x0` with an initial simplex of steps `step` along each axis, until
/// the simplex's values agree to `ftol` (relative) and its size is below `xtol`, or after
/// `max_evals` evaluations. Non-finite values count as +∞ (a constraint's way to refuse).
/// The best point ever evaluated is returned.
pub fn nelder_mead(
    f: &mut dyn FnMut(&[f64]) -> f64,
    x0: &[f64],
    step: f64,
    ftol: f64,
    xtol: f64,
    max_evals: usize,
) -> Minimum {
    let n = x0.len();
    let mut evals = 0;
    let mut eval = |x: &[f64], evals: &mut usize| {
        *evals += 1;
        let v = f(x);
        if v.is_nan() { f64::INFINITY } else { v }
    };
    let mut pts: Vec<Vec<f64>> = vec![x0.to_vec()];
    for i in 0..n {
        let mut p = x0.to_vec();
        p[i] += step;
        pts.push(p);
    }
    let mut vals: Vec<f64> = pts.iter().map(|p| eval(p, &mut evals)).collect();
    let point = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect()
    };
    while evals < max_evals {
        let mut idx: Vec<usize> = (0..=n).collect();
        idx.sort_by(|&a, &b| vals[a].total_cmp(&vals[b]));
        pts = idx.iter().map(|&i| pts[i].clone()).collect();
        vals = idx.iter().map(|&i| vals[i]).collect();
        let (best, worst) = (vals[0], vals[n]);
        let size = pts[1..]
            .iter()
            .map(|p| {
                p.iter()
                    .zip(&pts[0])
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        if best.is_finite() && (worst - best).abs() <= ftol * best.abs().max(1e-300) && size <= xtol
        {
            break;
        }
        let centroid: Vec<f64> = (0..n)
            .map(|j| pts[..n].iter().map(|p| p[j]).sum::<f64>() / n as f64)
            .collect();
        let xr = point(&centroid, &pts[n], -1.0);
        let fr = eval(&xr, &mut evals);
        if fr < vals[0] {
            let xe = point(&centroid, &pts[n], -2.0);
            let fe = eval(&xe, &mut evals);
            (pts[n], vals[n]) = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < vals[n - 1] {
            (pts[n], vals[n]) = (xr, fr);
        } else {
            // Contraction: outside when the reflection improved on the worst, else inside.
            let (xc, fc) = if fr < vals[n] {
                let xc = point(&centroid, &pts[n], -0.5);
                let fc = eval(&xc, &mut evals);
                (xc, fc)
            } else {
                let xc = point(&centroid, &pts[n], 0.5);
                let fc = eval(&xc, &mut evals);
                (xc, fc)
            };
            if fc < vals[n].min(fr) {
                (pts[n], vals[n]) = (xc, fc);
            } else {
                for i in 1..=n {
                    pts[i] = point(&pts[0], &pts[i], 0.5);
                    vals[i] = eval(&pts[i], &mut evals);
                }
            }
        }
    }
    let k = (0..=n)
        .min_by(|&a, &b| vals[a].total_cmp(&vals[b]))
        .unwrap_or(0);
    Minimum {
        x: pts[k].clone(),
        f: vals[k],
        evaluations: evals,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rosenbrock() {
        let mut f = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let m = nelder_mead(&mut f, &[-1.2, 1.0], 0.1, 1e-14, 1e-10, 5000);
        assert!(
            (m.x[0] - 1.0).abs() < 1e-5 && (m.x[1] - 1.0).abs() < 1e-5,
            "{m:?}"
        );
    }

    #[test]
    fn infinite_values_are_walls() {
        // min (x − 2)² subject to x ≤ 1 as +∞ beyond: the wall's edge.
        let mut f = |x: &[f64]| {
            if x[0] > 1.0 {
                f64::INFINITY
            } else {
                (x[0] - 2.0).powi(2)
            }
        };
        let m = nelder_mead(&mut f, &[0.0], 0.1, 1e-14, 1e-12, 2000);
        assert!((m.x[0] - 1.0).abs() < 1e-6, "{m:?}");
    }
}
