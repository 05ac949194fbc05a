//! LQG in velocity form with DC-gain precompensation (the helicopter case study;
//! conventions in docs/case-studies.md):
//!
//! K_s = C (I − A)⁻¹ B, P_c = K_s⁻¹, B_pc = B P_c,
//! A_a = [[I, C A], [0, A]], B_a = [[C B_pc], [B_pc]], C_a = [I 0]  (x_a = [y; Δx]),
//! K = dlqr(A_a, B_a, Q_lq, R_lq), K_y = the first p columns of K,
//! L = the predictor gain of the dual DARE (A_aᵀ, C_aᵀ, Q_kf, R_kf) (= dlqr(A_aᵀ, C_aᵀ, Q_kf, R_kf)ᵀ).

use super::Result;
use super::{Kalman, cols, dlqr, row_major};
use crate::c64;
use crate::error::DesignError;
use crate::linalg::{self, block2};
use crate::lti::StateSpace;
use crate::riccati::Report;
use faer::{Mat, MatRef};

/// The LQG design and everything a report needs.
#[derive(Clone, Debug)]
pub struct LqgDesign {
    /// DC gain K_s.
    pub ks: Mat<f64>,
    /// Precompensator P_c = K_s⁻¹.
    pub pc: Mat<f64>,
    /// Augmented A_a.
    pub aa: Mat<f64>,
    /// Augmented B_a.
    pub ba: Mat<f64>,
    /// Augmented C_a = [I 0].
    pub ca: Mat<f64>,
    /// Regulator gain K (Δu = −K x̂ + K_y r).
    pub k: Mat<f64>,
    /// Reference gain K_y.
    pub ky: Mat<f64>,
    /// Riccati solution of the regulator.
    pub p: Mat<f64>,
    /// The estimator (predictor gain `l`, filter gain `m`, covariances).
    pub kalman: Kalman,
    /// Regulator poles eig(A_a − B_a K).
    pub poles_regulator: Vec<c64>,
    /// Estimator poles eig(A_a − L C_a).
    pub poles_estimator: Vec<c64>,
    /// Regulator solver report.
    pub report: Report,
    /// The sample time of the plant (and of the controller).
    pub ts: f64,
}

/// Designs the velocity-form LQG of a discrete model (square: m = p). `q_kf = None` means
/// C_aᵀ C_a, the helicopter thesis's choice.
pub fn lqg_velocity(
    sys: &StateSpace,
    q_lq: MatRef<f64>,
    r_lq: MatRef<f64>,
    q_kf: Option<MatRef<f64>>,
    r_kf: MatRef<f64>,
) -> Result<LqgDesign> {
    super::no_delay(sys, "the velocity-form LQG")?;
    let Some(ts) = sys.ts() else {
        return Err(DesignError::Domain {
            design: "the velocity-form LQG",
            needs: "discrete",
            hint: "",
        });
    };
    let (n, m, p) = (sys.n(), sys.m(), sys.p());
    if m != p {
        return Err(DesignError::NotSquare {
            why: "the DC-gain precompensator",
            m,
            p,
        });
    }
    let na = n + p;
    super::dims("Q_lq", q_lq, na, na)?;
    super::dims("R_lq", r_lq, m, m)?;
    super::dims("R_kf", r_kf, p, p)?;
    let ks = sys.dcgain()?;
    let pc = linalg::inv(
        ks.as_ref(),
        "the DC gain Ks (the plant has a transmission zero at z = 1)",
    )?;
    let (a, b, c) = (sys.a(), sys.b(), sys.c());
    let bpc = b * &pc;
    let aa = block2(
        Mat::<f64>::identity(p, p).as_ref(),
        (c * a).as_ref(),
        Mat::<f64>::zeros(n, p).as_ref(),
        a,
    );
    let ba = linalg::vcat((c * &bpc).as_ref(), bpc.as_ref());
    let ca = linalg::hcat(
        Mat::<f64>::identity(p, p).as_ref(),
        Mat::<f64>::zeros(p, n).as_ref(),
    );
    let reg = dlqr(aa.as_ref(), ba.as_ref(), q_lq, r_lq)?;
    let ky = cols(reg.k.as_ref(), 0, p);
    let qkf = match q_kf {
        Some(q) => {
            super::dims("Q_kf", q, na, na)?;
            q.to_owned()
        }
        None => ca.transpose() * &ca,
    };
    // The process noise enters every augmented state directly: G = I, Qn = Q_kf.
    let kalman = super::dlqe(
        aa.as_ref(),
        Mat::<f64>::identity(na, na).as_ref(),
        ca.as_ref(),
        qkf.as_ref(),
        r_kf,
    )?;
    Ok(LqgDesign {
        ks,
        pc,
        poles_estimator: kalman.poles.clone(),
        aa,
        ba,
        ca,
        k: reg.k,
        ky,
        p: reg.p,
        kalman,
        poles_regulator: reg.poles,
        report: reg.report,
        ts,
    })
}

impl LqgDesign {
    /// The design as the tiller-core runtime the simulator and the device run.
    pub fn runtime(&self) -> tiller_core::Lqg<f64, Vec<f64>> {
        self.runtime_in()
    }

    /// [`LqgDesign::runtime`] in `R` (f32 for a single-precision device: the combined
    /// matrix is formed in f64 and rounded once).
    pub fn runtime_in<R: tiller_core::Real>(&self) -> tiller_core::Lqg<R, Vec<R>> {
        let (na, m, p) = (self.aa.nrows(), self.ba.ncols(), self.ca.nrows());
        let len = tiller_core::Lqg::<R, Vec<R>>::storage_len(na, m, p);
        let mut rt = tiller_core::Lqg::new(na, m, p, vec![R::ZERO; len])
            .expect("buffer sized by storage_len");
        let [k, ky, pc, aa, ba, ca, l] = self.blocks();
        rt.load(&k, &ky, &pc, &aa, &ba, &ca, &l)
            .expect("blocks sized by the design");
        rt
    }

    /// The design as the compile-time-sized runtime [`tiller_core::LqgFixed`] (the form
    /// of firmware with fixed sizes, and of [`crate::sim::simulate_fixed`]), in `R` (f64
    /// or f32); `None` unless the design has NA = p + n augmented states, M inputs and P
    /// outputs.
    ///
    /// ```
    /// use tiller::design::lqg_velocity;
    /// use tiller::linalg::diag;
    /// use tiller::lti::{Domain, StateSpace};
    /// let plant = StateSpace::new(diag(&[0.9]), diag(&[0.1]), diag(&[1.0]), diag(&[0.0]), Domain::Discrete(0.1))?;
    /// let one = diag(&[1.0]);
    /// let d = lqg_velocity(&plant, diag(&[1.0, 1.0]).as_ref(), one.as_ref(), None, one.as_ref())?;
    /// assert!(d.runtime_fixed::<f32, 2, 1, 1>().is_some());
    /// assert!(d.runtime_fixed::<f64, 3, 1, 1>().is_none());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn runtime_fixed<R: tiller_core::Real, const NA: usize, const M: usize, const P: usize>(
        &self,
    ) -> Option<tiller_core::LqgFixed<R, NA, M, P>> {
        if (self.aa.nrows(), self.ba.ncols(), self.ca.nrows()) != (NA, M, P) {
            return None;
        }
        let mut rt = tiller_core::LqgFixed::new();
        let [k, ky, pc, aa, ba, ca, l] = self.blocks();
        rt.load(&k, &ky, &pc, &aa, &ba, &ca, &l).ok()?;
        Some(rt)
    }

    /// K, K_y, P_c, A_a, B_a, C_a, L row-major, as the runtimes load them.
    fn blocks(&self) -> [Vec<f64>; 7] {
        [
            &self.k,
            &self.ky,
            &self.pc,
            &self.aa,
            &self.ba,
            &self.ca,
            &self.kalman.l,
        ]
        .map(|x| row_major(x.as_ref()))
    }
}
