//! Fossen's 3-DoF horizontal-plane model of a surface vessel (surge u, sway v, yaw rate r):
//! M ν̇ + C(ν) ν + D ν = τ. This module holds the parameters and the linear low-speed
//! model (Coriolis neglected) used for design: A = −M⁻¹ D_p, B = M⁻¹, C = I, D = 0.

use crate::error::{ModelError, Result};
use crate::linalg;
use crate::lti::{Domain, StateSpace};
use faer::Mat;

/// Parameters in SNAME notation (hydrodynamic derivatives carry their usual signs:
/// added-mass derivatives such as X_u̇ are negative, linear damping X_u negative).
#[derive(Clone, Debug, PartialEq)]
pub struct Fossen3Dof {
    /// Mass m (kg).
    pub m: f64,
    /// Yaw moment of inertia I_z (kg m²).
    pub iz: f64,
    /// Longitudinal position of the centre of gravity x_g (m).
    pub xg: f64,
    /// Added mass X_u̇ (kg).
    pub x_udot: f64,
    /// Added mass Y_v̇ (kg).
    pub y_vdot: f64,
    /// Added inertia N_ṙ (kg m²).
    pub n_rdot: f64,
    /// Coupling added mass Y_ṙ.
    pub y_rdot: f64,
    /// Coupling added mass N_v̇.
    pub n_vdot: f64,
    /// Linear surge damping X_u (kg/s).
    pub x_u: f64,
    /// Linear sway damping Y_v (kg/s).
    pub y_v: f64,
    /// Linear yaw damping N_r (kg m²/s).
    pub n_r: f64,
    /// Coupling damping Y_r.
    pub y_r: f64,
    /// Coupling damping N_v.
    pub n_v: f64,
}

impl Fossen3Dof {
    /// CyberShip I (1:70 supply ship, NTNU) as in the UFMA thesis, with centre of gravity `xg`
    /// (0 for the "x_g0" model, −0.04 m for the full one).
    pub fn cybership1(xg: f64) -> Self {
        Fossen3Dof {
            m: 17.6,
            iz: 1.80,
            xg,
            x_udot: -1.40,
            y_vdot: -17.6,
            n_rdot: -0.18,
            y_rdot: 0.0,
            n_vdot: 0.0,
            x_u: -4.0,
            y_v: -6.0,
            n_r: -1.0,
            y_r: 0.0,
            n_v: 0.0,
        }
    }

    /// Checks finiteness, a positive mass and inertia, and a positive-definite M.
    pub fn validate(&self) -> Result<()> {
        let fields = [
            ("m", self.m),
            ("iz", self.iz),
            ("xg", self.xg),
            ("x_udot", self.x_udot),
            ("y_vdot", self.y_vdot),
            ("n_rdot", self.n_rdot),
            ("y_rdot", self.y_rdot),
            ("n_vdot", self.n_vdot),
            ("x_u", self.x_u),
            ("y_v", self.y_v),
            ("n_r", self.n_r),
            ("y_r", self.y_r),
            ("n_v", self.n_v),
        ];
        for (k, v) in fields {
            if !v.is_finite() {
                return Err(ModelError::BadParameter(format!(
                    "fossen3dof parameter {k} is not finite ({v})"
                )));
            }
        }
        if self.m <= 0.0 {
            return Err(ModelError::BadParameter(format!(
                "fossen3dof parameter m (mass) must be positive, got {}",
                self.m
            )));
        }
        if self.iz <= 0.0 {
            return Err(ModelError::BadParameter(format!(
                "fossen3dof parameter iz (inertia) must be positive, got {}",
                self.iz
            )));
        }
        let mm = self.mass_matrix();
        let ev = mm
            .self_adjoint_eigenvalues(faer::Side::Lower)
            .map_err(|e| ModelError::Numerical(format!("{e:?}")))?;
        let sym = (mm[(1, 2)] - mm[(2, 1)]).abs() <= 1e-12 * (1.0 + mm[(1, 2)].abs());
        if !sym || ev.iter().any(|&x| x <= 0.0) {
            return Err(ModelError::BadParameter(
                "fossen3dof: the mass matrix M = M_RB + M_A is not symmetric positive definite (check the added-mass signs: X_udot, Y_vdot, N_rdot are usually negative)".into(),
            ));
        }
        Ok(())
    }

    /// M = M_RB + M_A.
    pub fn mass_matrix(&self) -> Mat<f64> {
        let mxg = self.m * self.xg;
        linalg::from_rows(&[
            vec![self.m - self.x_udot, 0.0, 0.0],
            vec![0.0, self.m - self.y_vdot, mxg - self.y_rdot],
            vec![0.0, mxg - self.n_vdot, self.iz - self.n_rdot],
        ])
        .expect("3x3 literal")
    }

    /// Linear damping D_p = −[[X_u, 0, 0], [0, Y_v, Y_r], [0, N_v, N_r]].
    pub fn damping_matrix(&self) -> Mat<f64> {
        linalg::from_rows(&[
            vec![-self.x_u, 0.0, 0.0],
            vec![0.0, -self.y_v, -self.y_r],
            vec![0.0, -self.n_v, -self.n_r],
        ])
        .expect("3x3 literal")
    }

    /// The continuous linear model A = −M⁻¹D_p, B = M⁻¹, C = I, D = 0 with states and
    /// outputs `u, v, r` and inputs `tau_u, tau_v, tau_r`.
    pub fn linear_model(&self) -> Result<StateSpace> {
        self.validate()?;
        let minv = linalg::inv(self.mass_matrix().as_ref(), "the mass matrix M")?;
        let a = -(&minv * self.damping_matrix());
        let names = |v: [&str; 3]| Some(v.iter().map(|s| s.to_string()).collect());
        StateSpace::new(
            a,
            minv,
            Mat::identity(3, 3),
            Mat::zeros(3, 3),
            Domain::Continuous,
        )?
        .with_names(
            names(["u", "v", "r"]),
            names(["tau_u", "tau_v", "tau_r"]),
            names(["u", "v", "r"]),
        )
    }
}

/// The nonlinear 3-DoF model M ν̇ + C(ν) ν + D ν + D_n(ν) ν = τ as a continuous
/// [`crate::sim::ode::Plant`], with the full rigid-body and added-mass Coriolis matrices
/// (Fossen, Handbook of Marine Craft Hydrodynamics and Motion Control, 2011, §6.5 and §7.1):
///
/// C_RB(ν) = [[0, 0, −m(x_g r + v)], [0, 0, m u], [m(x_g r + v), −m u, 0]],
/// C_A(ν) = [[0, 0, Y_v̇ v + ½(N_v̇ + Y_ṙ) r], [0, 0, −X_u̇ u], [−Y_v̇ v − ½(N_v̇ + Y_ṙ) r, X_u̇ u, 0]],
///
/// and optional quadratic damping D_n(ν) = −diag(X_|u|u |u|, Y_|v|v |v|, N_|r|r |r|). The
/// USV thesis's eq. (3.2) drops the m x_g r term of C_RB (exact only for x_g = 0); it is kept
/// here. C(ν)ν and D_n(ν)ν are quadratic in ν, so the linearisation at ν = 0 is
/// [`Fossen3Dof::linear_model`]. With kinematics the state is [u, v, r, x, y, ψ] and
/// η̇ = R(ψ) ν; the outputs are always ν.
#[derive(Clone, Debug)]
pub struct Fossen3DofNonlinear {
    p: Fossen3Dof,
    minv: [[f64; 3]; 3],
    /// Quadratic damping X_|u|u, Y_|v|v, N_|r|r (≤ 0 by the sign convention; 0 = none).
    pub quadratic: [f64; 3],
    kinematics: bool,
}

impl Fossen3Dof {
    /// The nonlinear model (no quadratic damping; see [`Fossen3DofNonlinear::with_quadratic_damping`]).
    ///
    /// ```
    /// use tiller::plants::Fossen3Dof;
    /// use tiller::sim::ode::Plant;
    /// let ship = Fossen3Dof::cybership1(0.04).nonlinear(false).unwrap();
    /// let mut dx = [0.0; 3];
    /// ship.deriv(&[0.0; 3], &[1.0, 0.0, 0.0], &mut dx); // pure surge force from rest
    /// assert!((dx[0] - 1.0 / 19.0).abs() < 1e-12 && dx[1] == 0.0);
    /// ```
    pub fn nonlinear(&self, kinematics: bool) -> Result<Fossen3DofNonlinear> {
        self.validate()?;
        let mi = linalg::inv(self.mass_matrix().as_ref(), "the mass matrix M")?;
        Ok(Fossen3DofNonlinear {
            p: self.clone(),
            minv: std::array::from_fn(|i| std::array::from_fn(|j| mi[(i, j)])),
            quadratic: [0.0; 3],
            kinematics,
        })
    }
}

impl Fossen3DofNonlinear {
    /// Adds quadratic damping X_|u|u, Y_|v|v, N_|r|r (finite, ≤ 0: damping opposes motion).
    pub fn with_quadratic_damping(mut self, d: [f64; 3]) -> Result<Self> {
        if d.iter().any(|v| !v.is_finite() || *v > 0.0) {
            return Err(ModelError::BadParameter(format!(
                "fossen3dof: quadratic damping X_|u|u, Y_|v|v, N_|r|r must be finite and <= 0, got {d:?}"
            )));
        }
        self.quadratic = d;
        Ok(self)
    }

    /// C(ν)ν + D ν + D_n(ν)ν: everything but M ν̇ and τ.
    #[inline(always)]
    fn forces(&self, nu: [f64; 3]) -> [f64; 3] {
        let p = &self.p;
        let [u, v, r] = nu;
        let a = 0.5 * (p.n_vdot + p.y_rdot);
        let mg = p.m * (p.xg * r + v);
        // C_RB ν and C_A ν.
        let c = [
            -mg * r + (p.y_vdot * v + a * r) * r,
            p.m * u * r - p.x_udot * u * r,
            mg * u - p.m * u * v + (-p.y_vdot * v - a * r) * u + p.x_udot * u * v,
        ];
        let d = [-p.x_u * u, -p.y_v * v - p.y_r * r, -p.n_v * v - p.n_r * r];
        let q = self.quadratic;
        let dn = [
            -q[0] * u.abs() * u,
            -q[1] * v.abs() * v,
            -q[2] * r.abs() * r,
        ];
        std::array::from_fn(|i| c[i] + d[i] + dn[i])
    }
}

impl crate::sim::ode::Plant for Fossen3DofNonlinear {
    fn n(&self) -> usize {
        if self.kinematics { 6 } else { 3 }
    }
    fn m(&self) -> usize {
        3
    }
    fn p(&self) -> usize {
        3
    }
    // Always inlined: a few dozen flops, which a generic integrator (rk4_step::<Self>)
    // should see in its stages rather than call four times.
    #[inline(always)]
    fn deriv(&self, x: &[f64], tau: &[f64], dx: &mut [f64]) {
        let nu = [x[0], x[1], x[2]];
        let f = self.forces(nu);
        let g = [tau[0] - f[0], tau[1] - f[1], tau[2] - f[2]];
        for (d, row) in dx.iter_mut().zip(&self.minv) {
            *d = row[0] * g[0] + row[1] * g[1] + row[2] * g[2];
        }
        if self.kinematics {
            let (s, c) = x[5].sin_cos();
            dx[3] = c * nu[0] - s * nu[1];
            dx[4] = s * nu[0] + c * nu[1];
            dx[5] = nu[2];
        }
    }
    fn output(&self, x: &[f64], y: &mut [f64]) {
        y.copy_from_slice(&x[..3]);
    }
}
