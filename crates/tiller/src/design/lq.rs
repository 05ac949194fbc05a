//! LQ regulators: MATLAB's `lqr` and `dlqr` forms, u = −K x.

use super::Result;
use crate::c64;
use crate::riccati::{self, Options, Problem, Report};
use faer::{Mat, MatRef};

/// An LQ design: gain, Riccati solution and closed-loop poles.
#[derive(Clone, Debug)]
pub struct Lq {
    /// K with u = −K x: (R + BᵀPB)⁻¹(BᵀPA + Nᵀ) (discrete) or R⁻¹(BᵀP + Nᵀ) (continuous).
    pub k: Mat<f64>,
    /// The stabilising Riccati solution P.
    pub p: Mat<f64>,
    /// Closed-loop poles, eig(A − BK).
    pub poles: Vec<c64>,
    /// Solver report.
    pub report: Report,
}

impl From<riccati::Solution> for Lq {
    fn from(s: riccati::Solution) -> Self {
        Lq {
            k: s.k,
            p: s.x,
            poles: s.poles,
            report: s.report,
        }
    }
}

impl Lq {
    /// The regulator as a tiller-core runtime with run-time sizes (the host simulator).
    pub fn runtime(&self) -> tiller_core::StateFeedbackBuf<f64, Vec<f64>> {
        self.runtime_in()
    }

    /// [`Lq::runtime`] in `R` (f32 for a single-precision device: K rounded once).
    pub fn runtime_in<R: tiller_core::Real>(&self) -> tiller_core::StateFeedbackBuf<R, Vec<R>> {
        let k = super::row_major(self.k.as_ref())
            .into_iter()
            .map(R::from_f64)
            .collect();
        tiller_core::StateFeedbackBuf::new(self.k.ncols(), self.k.nrows(), k).expect("K is m x n")
    }

    /// The regulator as a fixed-size tiller-core runtime (u = −K x); `None` when
    /// the gain does not have `M` rows and `N` columns.
    pub fn runtime_fixed<const N: usize, const M: usize>(
        &self,
    ) -> Option<tiller_core::StateFeedback<f64, N, M>> {
        if self.k.nrows() != M || self.k.ncols() != N {
            return None;
        }
        tiller_core::StateFeedback::from_f64(&super::row_major(self.k.as_ref()))
    }
}

/// Discrete LQR: minimises Σ xᵀQx + uᵀRu for x(k+1) = A x(k) + B u(k).
///
/// ```
/// use tiller::design::dlqr;
/// use tiller::linalg::{diag, from_rows};
/// let a = from_rows(&[vec![1.0, 0.1], vec![0.0, 1.0]]).unwrap();
/// let b = from_rows(&[vec![0.005], vec![0.1]]).unwrap();
/// let d = dlqr(a.as_ref(), b.as_ref(), diag(&[1.0, 1.0]).as_ref(), diag(&[1.0]).as_ref()).unwrap();
/// assert!(d.poles.iter().all(|z| z.norm() < 1.0));
/// ```
pub fn dlqr(a: MatRef<f64>, b: MatRef<f64>, q: MatRef<f64>, r: MatRef<f64>) -> Result<Lq> {
    dlqr_with(&Problem::new(a, b, q, r), &Options::default())
}

/// Discrete LQR of a [`Problem`] (cross term N as `s`).
pub fn dlqr_with(p: &Problem, o: &Options) -> Result<Lq> {
    Ok(riccati::dare_with(p, o).map(Lq::from)?)
}

/// Continuous LQR: minimises ∫ xᵀQx + uᵀRu for ẋ = A x + B u.
pub fn lqr(a: MatRef<f64>, b: MatRef<f64>, q: MatRef<f64>, r: MatRef<f64>) -> Result<Lq> {
    lqr_with(&Problem::new(a, b, q, r), &Options::default())
}

/// Continuous LQR of a [`Problem`].
pub fn lqr_with(p: &Problem, o: &Options) -> Result<Lq> {
    Ok(riccati::care_with(p, o).map(Lq::from)?)
}

/// LQR of a model, the equation chosen by its domain: the DARE ([`dlqr`]) for a discrete
/// model, the CARE ([`lqr`]) for a continuous one — MATLAB's `lqr(sys, Q, R)`.
///
/// ```
/// use tiller::design::lqr_sys;
/// use tiller::linalg::diag;
/// use tiller::lti::{Domain, StateSpace};
/// let one = diag(&[1.0]);
/// let g = StateSpace::new(diag(&[1.0]), one.clone(), one.clone(), diag(&[0.0]), Domain::Continuous)?;
/// let k = lqr_sys(&g, one.as_ref(), one.as_ref())?;
/// assert!((k.k[(0, 0)] - (1.0 + 2f64.sqrt())).abs() < 1e-12); // s = −√2
/// let gd = StateSpace::new(diag(&[1.1]), one.clone(), one.clone(), diag(&[0.0]), Domain::Discrete(0.1))?;
/// assert!(lqr_sys(&gd, one.as_ref(), one.as_ref())?.poles[0].norm() < 1.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn lqr_sys(sys: &crate::lti::StateSpace, q: MatRef<f64>, r: MatRef<f64>) -> Result<Lq> {
    super::no_delay(sys, "LQR")?;
    if sys.domain().is_discrete() {
        dlqr(sys.a(), sys.b(), q, r)
    } else {
        lqr(sys.a(), sys.b(), q, r)
    }
}
