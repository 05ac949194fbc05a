//! Continuous-time plants ẋ = f(x, u), y = h(x) and their integration between samples:
//! fixed-step classical Runge–Kutta (RK4) and the adaptive Dormand–Prince 5(4) pair
//! (J. R. Dormand, P. J. Prince, "A family of embedded Runge–Kutta formulae", J. Comput.
//! Appl. Math. 6, 1980), local extrapolation with the 5th-order solution and the standard
//! step-size controller (Hairer, Nørsett & Wanner, Solving ODEs I, §II.4).

// Stage loops index several arrays in step, as the tableau is written.
#![allow(clippy::needless_range_loop)]

use crate::error::ModelError;

/// A continuous-time plant with n states, m inputs and p outputs.
pub trait Plant: Sync {
    /// States.
    fn n(&self) -> usize;
    /// Inputs.
    fn m(&self) -> usize;
    /// Outputs.
    fn p(&self) -> usize;
    /// dx = f(x, u).
    fn deriv(&self, x: &[f64], u: &[f64], dx: &mut [f64]);
    /// y = h(x).
    fn output(&self, x: &[f64], y: &mut [f64]);
}

/// How the plant is integrated over one sample period with the input held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Classical RK4 with `substeps` equal steps per sample period.
    Rk4 {
        /// Steps per sample period (≥ 1).
        substeps: usize,
    },
    /// Dormand–Prince 5(4) with error control per component:
    /// |err_i| ≤ atol + rtol·max(|x_i|, |x_i,new|) in the RMS norm.
    DormandPrince {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
}

/// Scratch space for the integrators (allocated once per run).
#[derive(Clone, Debug)]
pub struct Workspace {
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    xnew: Vec<f64>,
    /// Dormand–Prince: the step size carried over to the next call.
    h_last: f64,
    /// Dormand–Prince: accepted and rejected steps so far.
    pub steps: (usize, usize),
}

impl Workspace {
    /// For a plant with n states.
    pub fn new(n: usize) -> Workspace {
        Workspace {
            k: std::array::from_fn(|_| vec![0.0; n]),
            tmp: vec![0.0; n],
            xnew: vec![0.0; n],
            h_last: 0.0,
            steps: (0, 0),
        }
    }
}

/// One RK4 step of size h from x (in place). Generic so that a known plant type is
/// inlined into the stages (a `&dyn Plant` works too). The small state sizes of the
/// built-in plants (3 and 6) run on stack arrays whose length the compiler knows, so the
/// stage updates unroll; the numbers are the same either way.
pub fn rk4_step<P: Plant + ?Sized>(plant: &P, x: &mut [f64], u: &[f64], h: f64, w: &mut Workspace) {
    fn on_stack<P: Plant + ?Sized, const N: usize>(plant: &P, x: &mut [f64], u: &[f64], h: f64) {
        let mut k = [[0.0; N]; 5];
        let [k1, k2, k3, k4, tmp] = &mut k;
        rk4_stages(plant, x, u, h, [k1, k2, k3, k4, tmp]);
    }
    match x.len() {
        3 => on_stack::<P, 3>(plant, x, u, h),
        6 => on_stack::<P, 6>(plant, x, u, h),
        _ => {
            let [k1, k2, k3, k4, ..] = &mut w.k;
            rk4_stages(plant, x, u, h, [k1, k2, k3, k4, &mut w.tmp]);
        }
    }
}

/// The four stages and the update of [`rk4_step`], on scratch slices of x's length.
#[inline(always)]
fn rk4_stages<P: Plant + ?Sized>(
    plant: &P,
    x: &mut [f64],
    u: &[f64],
    h: f64,
    [k1, k2, k3, k4, tmp]: [&mut [f64]; 5],
) {
    let n = x.len();
    let (k1, k2, k3, k4, tmp) = (
        &mut k1[..n],
        &mut k2[..n],
        &mut k3[..n],
        &mut k4[..n],
        &mut tmp[..n],
    );
    plant.deriv(x, u, k1);
    for ((t, xi), k) in tmp.iter_mut().zip(x.iter()).zip(k1.iter()) {
        *t = xi + 0.5 * h * k;
    }
    plant.deriv(tmp, u, k2);
    for ((t, xi), k) in tmp.iter_mut().zip(x.iter()).zip(k2.iter()) {
        *t = xi + 0.5 * h * k;
    }
    plant.deriv(tmp, u, k3);
    for ((t, xi), k) in tmp.iter_mut().zip(x.iter()).zip(k3.iter()) {
        *t = xi + h * k;
    }
    plant.deriv(tmp, u, k4);
    let h6 = h / 6.0;
    for i in 0..n {
        x[i] += h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

// Dormand–Prince 5(4) tableau (the plants are time-invariant, so the nodes c_i are not needed).
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order weights minus the embedded 4th-order ones.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Integrates x over [0, t] with u held, by Dormand–Prince 5(4). Errors when the step size
/// underflows (a stiff or singular right-hand side) or the state stops being finite.
pub fn dopri_advance(
    plant: &dyn Plant,
    x: &mut [f64],
    u: &[f64],
    t: f64,
    rtol: f64,
    atol: f64,
    w: &mut Workspace,
) -> Result<(), ModelError> {
    let n = x.len();
    let mut h = if w.h_last > 0.0 {
        w.h_last.min(t)
    } else {
        t.min(0.01 * t.max(1e-3))
    };
    let mut done = 0.0;
    while done < t {
        if t - done < h * (1.0 + 1e-12) {
            h = t - done;
        }
        if h.is_nan() || h <= 1e-14 * t.max(1.0) {
            return Err(ModelError::Numerical(format!(
                "Dormand-Prince step size underflow ({h:e}) after t = {done}: the ODE is stiff or not smooth here"
            )));
        }
        // Stages (no FSAL across calls: the input changes at each sample).
        plant.deriv(x, u, &mut w.k[0]);
        for s in 1..7 {
            for i in 0..n {
                let mut acc = x[i];
                for (j, a) in A[s][..s].iter().enumerate() {
                    acc += h * a * w.k[j][i];
                }
                w.tmp[i] = acc;
            }
            plant.deriv(&w.tmp, u, &mut w.k[s]);
        }
        // The 7th stage's argument is the 5th-order solution.
        w.xnew.copy_from_slice(&w.tmp);
        let mut err = 0.0;
        for i in 0..n {
            let mut e = 0.0;
            for (s, es) in E.iter().enumerate() {
                e += es * w.k[s][i];
            }
            e *= h;
            let sc = atol + rtol * x[i].abs().max(w.xnew[i].abs());
            err += (e / sc) * (e / sc);
        }
        let err = (err / n.max(1) as f64).sqrt();
        if !err.is_finite() {
            return Err(ModelError::Numerical(format!(
                "Dormand-Prince: the state is not finite after t = {done}"
            )));
        }
        let factor = if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        };
        if err <= 1.0 {
            x.copy_from_slice(&w.xnew);
            done += h;
            w.steps.0 += 1;
            w.h_last = h * factor;
            h *= factor;
        } else {
            w.steps.1 += 1;
            h *= factor.min(1.0);
        }
    }
    Ok(())
}

/// Advances x by one sample period `ts` with u held.
pub fn advance(
    plant: &dyn Plant,
    x: &mut [f64],
    u: &[f64],
    ts: f64,
    how: Integrator,
    w: &mut Workspace,
) -> Result<(), ModelError> {
    match how {
        Integrator::Rk4 { substeps } => {
            let k = substeps.max(1);
            let h = ts / k as f64;
            for _ in 0..k {
                rk4_step(plant, x, u, h, w);
            }
            Ok(())
        }
        Integrator::DormandPrince { rtol, atol } => dopri_advance(plant, x, u, ts, rtol, atol, w),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stack-array stages (n = 3 and 6) give the workspace stages' numbers bit for bit.
    #[test]
    fn rk4_on_the_stack_is_rk4_on_the_workspace() {
        for kinematics in [false, true] {
            let ship = crate::plants::Fossen3Dof::cybership1(0.04)
                .nonlinear(kinematics)
                .unwrap()
                .with_quadratic_damping([-1.0, -2.0, -0.5])
                .unwrap();
            let n = ship.n();
            let mut w = Workspace::new(n);
            let (mut a, mut b) = (vec![0.3; n], vec![0.3; n]);
            for k in 0..2000 {
                let tau = [(k as f64 * 0.01).sin(), 0.5, -0.2];
                rk4_step(&ship, &mut a, &tau, 0.01, &mut w);
                let [k1, k2, k3, k4, ..] = &mut w.k;
                rk4_stages(&ship, &mut b, &tau, 0.01, [k1, k2, k3, k4, &mut w.tmp]);
                assert_eq!(a, b, "step {k}, n = {n}");
            }
        }
    }

    /// ẋ_i = −λ_i x_i, one step of every size (stack and workspace paths): RK4's update is
    /// the degree-4 Taylor polynomial of e^{−λh}.
    #[test]
    fn rk4_step_is_the_taylor_polynomial_on_a_linear_decay() {
        struct Decay(Vec<f64>);
        impl Plant for Decay {
            fn n(&self) -> usize {
                self.0.len()
            }
            fn m(&self) -> usize {
                0
            }
            fn p(&self) -> usize {
                0
            }
            fn deriv(&self, x: &[f64], _u: &[f64], dx: &mut [f64]) {
                for ((d, xi), l) in dx.iter_mut().zip(x).zip(&self.0) {
                    *d = -l * xi;
                }
            }
            fn output(&self, _x: &[f64], _y: &mut [f64]) {}
        }
        let h = 0.1;
        for n in [1, 2, 3, 4, 6, 9] {
            let plant = Decay((0..n).map(|i| 1.0 + i as f64).collect());
            let mut x = vec![1.0; n];
            rk4_step(&plant, &mut x, &[], h, &mut Workspace::new(n));
            for (xi, l) in x.iter().zip(&plant.0) {
                let z = l * h;
                let want = 1.0 - z + z * z / 2.0 - z * z * z / 6.0 + z * z * z * z / 24.0;
                assert!((xi - want).abs() < 1e-15, "n = {n}: {xi} vs {want}");
            }
        }
    }
}
