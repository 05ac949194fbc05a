//! Output-error refinement: the parameters of an ARX structure that minimise the free-run
//! simulation error Σ_k ‖y(k) − ŷ(k; θ)‖² (a prediction-error method for the model
//! y = A(q)⁻¹ B(q) u + e), by Levenberg–Marquardt from the least-squares estimate.
//!
//! The simulation ŷ(k) = φ̂(k)ᵀθ_j, whose regressor holds past *simulated* outputs, has
//! exact sensitivities by the forward recursion
//! ∂ŷ_j(k)/∂θ = e_j ⊗ φ̂(k) − Σ_l Σ_i a_{jl,i} ∂ŷ_l(k − i)/∂θ,
//! so every Jacobian is exact. Each step solves the damped problem
//! min ‖J δ − r‖² + μ ‖D δ‖² (D the column norms of J, Marquardt's scaling) through the
//! QR factor of [J | r], accumulated block by block.

use super::arx::{Arx, ArxOrders, arx_regressor, dot};
use super::data::IdData;
use super::lsq;
use crate::error::IdentError;
use faer::Mat;

/// Options of [`oe_refine`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OeOptions {
    /// Most Levenberg–Marquardt iterations.
    pub max_iter: usize,
    /// Stop when an accepted step lowers the cost by less than this, relative.
    pub rtol: f64,
}

impl Default for OeOptions {
    fn default() -> Self {
        OeOptions {
            max_iter: 100,
            rtol: 1e-10,
        }
    }
}

/// The result of [`oe_refine`].
#[derive(Clone, Debug, PartialEq)]
pub struct OeFit {
    /// The refined model (same orders; its covariance σ² (JᵀJ)⁻¹ per output block).
    pub model: Arx,
    /// Simulation-error cost Σ‖y − ŷ‖² of the starting model.
    pub cost_start: f64,
    /// The same cost after refinement.
    pub cost: f64,
    /// Iterations taken.
    pub iterations: usize,
}

fn cost_of(o: &ArxOrders, data: &IdData, theta: &[Vec<f64>]) -> Option<f64> {
    let (ny, p) = (data.ny(), o.params(data.ny(), data.nu()));
    let mut sim: Vec<Vec<f64>> = data.outputs().to_vec();
    let mut phi = vec![0.0; p];
    let mut cost = 0.0;
    for k in o.lag()..data.len() {
        arx_regressor(o, &sim, data.inputs(), k, &mut phi);
        for j in 0..ny {
            let v = dot(&phi, &theta[j]);
            if !v.is_finite() {
                return None;
            }
            sim[j][k] = v;
            cost += (data.y(j)[k] - v).powi(2);
        }
    }
    cost.is_finite().then_some(cost)
}

/// The R factor of [J | r] at θ (J = ∂ŷ/∂θ, r = y − ŷ over every output and k ≥ lag).
fn jacobian_r(o: &ArxOrders, data: &IdData, theta: &[Vec<f64>]) -> Mat<f64> {
    let (ny, nu) = (data.ny(), data.nu());
    let p = o.params(ny, nu);
    let np = ny * p;
    let na = o.na;
    let mut sim: Vec<Vec<f64>> = data.outputs().to_vec();
    // Sensitivities of the last na samples: ring[i][j] = ∂ŷ_j(k − 1 − i)/∂θ.
    let mut ring: Vec<Vec<Vec<f64>>> = vec![vec![vec![0.0; np]; ny]; na];
    let mut phi = vec![0.0; p];
    let mut parts = Vec::new();
    let mut blk = Mat::zeros(lsq::BLOCK_ROWS, np + 1);
    let mut row = 0;
    for k in o.lag()..data.len() {
        arx_regressor(o, &sim, data.inputs(), k, &mut phi);
        let mut now = vec![vec![0.0; np]; ny];
        for j in 0..ny {
            let th = &theta[j];
            let v = dot(&phi, th);
            let sj = &mut now[j];
            sj[j * p..(j + 1) * p].copy_from_slice(&phi);
            for l in 0..ny {
                for i in 1..=na {
                    let a = th[l * na + i - 1];
                    if a != 0.0 {
                        for (d, src) in sj.iter_mut().zip(&ring[i - 1][l]) {
                            *d -= a * src;
                        }
                    }
                }
            }
            for c in 0..np {
                blk[(row, c)] = sj[c];
            }
            blk[(row, np)] = data.y(j)[k] - v;
            row += 1;
            if row == lsq::BLOCK_ROWS {
                parts.push(lsq::r_factor(blk.as_ref()));
                row = 0;
            }
            sim[j][k] = v;
        }
        if na > 0 {
            ring.rotate_right(1);
            ring[0] = now;
        }
    }
    if row > 0 {
        parts.push(lsq::r_factor(blk.as_ref().subrows(0, row)));
    }
    lsq::stack_r(&parts, np + 1)
}

/// Refines `start` (an ARX estimate on `data`) to minimise the free-run simulation error
/// on the same data, by Levenberg–Marquardt with exact sensitivities. The simulation
/// starts from the measured first `lag` outputs, as [`Arx::simulate`] does. A trial step
/// whose simulation diverges is rejected like one that raises the cost. The result has
/// the same orders and parameter layout; its covariance is σ² (JᵀJ)⁻¹ at the optimum
/// (σ² = cost/(rows·ny − parameters)), the block of each output.
pub fn oe_refine(start: &Arx, data: &IdData, opts: OeOptions) -> Result<OeFit, IdentError> {
    let o = start.orders();
    start.simulate(data)?;
    let (ny, nu) = (data.ny(), data.nu());
    let p = o.params(ny, nu);
    let np = ny * p;
    let mut theta: Vec<Vec<f64>> = (0..ny).map(|j| start.theta(j).to_vec()).collect();
    let cost_start = cost_of(&o, data, &theta).ok_or(IdentError::Diverged { sample: o.lag() })?;
    let mut cost = cost_start;
    let mut mu: f64 = 1e-3;
    let mut iterations = 0;
    let mut r = jacobian_r(&o, data, &theta);
    let mut converged = false;
    while !converged && iterations < opts.max_iter && cost > 0.0 {
        iterations += 1;
        let d: Vec<f64> = (0..np)
            .map(|c| {
                (0..=c)
                    .map(|i| r[(i, c)].powi(2))
                    .sum::<f64>()
                    .sqrt()
                    .max(1e-300)
            })
            .collect();
        let mut accepted = false;
        for _ in 0..30 {
            // min ‖R11 δ − z‖² + μ‖D δ‖²: QR of [[R11, z], [√μ D, 0]].
            let mut m = Mat::zeros(2 * np, np + 1);
            for i in 0..np {
                for c in i..=np {
                    m[(i, c)] = r[(i, c)];
                }
                m[(np + i, i)] = mu.sqrt() * d[i];
            }
            let rr = lsq::r_factor(m.as_ref());
            let delta = lsq::back_substitute(
                rr.as_ref().submatrix(0, 0, np, np),
                rr.as_ref().submatrix(0, np, np, 1),
            );
            let trial: Vec<Vec<f64>> = (0..ny)
                .map(|j| {
                    (0..p)
                        .map(|i| theta[j][i] + delta[(j * p + i, 0)])
                        .collect()
                })
                .collect();
            match cost_of(&o, data, &trial) {
                Some(c) if c < cost => {
                    let gain = (cost - c) / cost;
                    theta = trial;
                    cost = c;
                    mu = (mu / 10.0).max(1e-12);
                    accepted = true;
                    converged = gain < opts.rtol;
                    break;
                }
                _ => mu *= 10.0,
            }
            if mu > 1e12 {
                break;
            }
        }
        if !accepted {
            break;
        }
        r = jacobian_r(&o, data, &theta);
    }
    let rows = data.len() - o.lag();
    let dof = (rows * ny).saturating_sub(np).max(1);
    let sigma2 = cost / dof as f64;
    let r11 = r.as_ref().submatrix(0, 0, np, np);
    let full = if lsq::rank(r11, rows * ny) == np {
        lsq::inverse_gram(r11)
    } else {
        Mat::from_fn(np, np, |_, _| f64::NAN)
    };
    let cov = (0..ny)
        .map(|j| Mat::from_fn(p, p, |a, b| sigma2 * full[(j * p + a, j * p + b)]))
        .collect();
    let model = Arx::from_parts(o, nu, data.ts(), theta, cov, vec![sigma2; ny], rows)?;
    Ok(OeFit {
        model,
        cost_start,
        cost,
        iterations,
    })
}
