//! Tracking with integral action.
//!
//! - [`dlqt_i`]: Ruscio's DLQT-I as in the USV case study: Ã = [[A_d, 0], [C_d, I]],
//!   B̃ = [[B_d], [0]], C̃ = [C_d I], Q̃ = C̃ᵀ Q C̃, K = (R + B̃ᵀP̃B̃)⁻¹B̃ᵀP̃Ã (MATLAB's
//!   `dlqr` of the augmented model: Δu = −K x̃), law u(k) = u(k−1) − K₁(x(k) − x(k−1))
//!   − K₂(y(k−1) − r(k)). The thesis prints −K (its Δu = K x̃).
//! - [`lqi`]: MATLAB's `lqi`: the integrator ẋ_i = r − y (continuous) or
//!   x_i(k+1) = x_i(k) + T_s (r(k) − y(k)) (discrete), u = −K [x; x_i].

use super::Result;
use super::{cols, row_major};
use crate::c64;
use crate::error::DesignError;
use crate::linalg::{self, block2};
use crate::lti::StateSpace;
use crate::riccati::{self, Options, Problem, Report};
use faer::{Mat, MatRef};

/// A DLQT-I design.
#[derive(Clone, Debug)]
pub struct Dlqti {
    /// Ã.
    pub a_aug: Mat<f64>,
    /// B̃.
    pub b_aug: Mat<f64>,
    /// C̃ = [C_d I].
    pub c_aug: Mat<f64>,
    /// Q̃ = C̃ᵀ Q C̃.
    pub q_aug: Mat<f64>,
    /// P̃.
    pub p: Mat<f64>,
    /// K = [K₁ K₂], Δu = −K x̃ (MATLAB's sign; the thesis prints −K).
    pub k: Mat<f64>,
    /// K₁ (m×n), on x(k) − x(k−1).
    pub k1: Mat<f64>,
    /// K₂ (m×p), on y(k−1) − r(k).
    pub k2: Mat<f64>,
    /// Closed-loop poles eig(Ã − B̃K).
    pub poles: Vec<c64>,
    /// C_d, kept for the runtime.
    pub c: Mat<f64>,
    /// Solver report.
    pub report: Report,
    /// The sample time of the plant (and of the controller).
    pub ts: f64,
}

/// DLQT-I of a discrete model with output weight Q (p×p) and input weight R (m×m).
pub fn dlqt_i(sys: &StateSpace, q: MatRef<f64>, r: MatRef<f64>) -> Result<Dlqti> {
    super::no_delay(sys, "DLQT-I")?;
    let Some(ts) = sys.ts() else {
        return Err(DesignError::Domain {
            design: "DLQT-I",
            needs: "discrete",
            hint: " (add discretize = { ts, method })",
        });
    };
    let (n, m, p) = (sys.n(), sys.m(), sys.p());
    super::dims("Q", q, p, p)?;
    super::dims("R", r, m, m)?;
    let a_aug = block2(
        sys.a(),
        Mat::<f64>::zeros(n, p).as_ref(),
        sys.c(),
        Mat::<f64>::identity(p, p).as_ref(),
    );
    let b_aug = linalg::vcat(sys.b(), Mat::<f64>::zeros(p, m).as_ref());
    let c_aug = linalg::hcat(sys.c(), Mat::<f64>::identity(p, p).as_ref());
    let q_aug = riccati::sym((c_aug.transpose() * q * &c_aug).as_ref());
    let s = riccati::dare_with(
        &Problem::new(a_aug.as_ref(), b_aug.as_ref(), q_aug.as_ref(), r),
        &Options::default(),
    )?;
    let k = s.k;
    Ok(Dlqti {
        k1: cols(k.as_ref(), 0, n),
        k2: cols(k.as_ref(), n, p),
        c: sys.c().to_owned(),
        a_aug,
        b_aug,
        c_aug,
        q_aug,
        p: s.x,
        k,
        poles: s.poles,
        report: s.report,
        ts,
    })
}

impl Dlqti {
    /// The design as the tiller-core runtime (measurement: the full state x), its
    /// buffer on the heap.
    pub fn runtime(&self) -> tiller_core::Dlqti<f64, Vec<f64>> {
        self.runtime_in()
    }

    /// [`Dlqti::runtime`] in `R` (f32 for a single-precision device).
    pub fn runtime_in<R: tiller_core::Real>(&self) -> tiller_core::Dlqti<R, Vec<R>> {
        let len = self.storage_len();
        self.load(vec![R::ZERO; len])
            .expect("buffer sized by storage_len")
    }

    /// The runtime over a fixed array of `LEN` = [`Dlqti::storage_len`] entries, as
    /// firmware holds it (no allocation); `None` for any other `LEN`. `LEN` is a constant
    /// expression of the sizes: `tiller_core::Dlqti::<f64, Vec<f64>>::storage_len(n, m, p)`
    /// is a `const fn` (stable Rust cannot derive it inside the type from n, m, p).
    ///
    /// ```
    /// use tiller::design::dlqt_i;
    /// use tiller::linalg::diag;
    /// use tiller::lti::{Domain, StateSpace};
    /// let plant = StateSpace::new(diag(&[0.9]), diag(&[0.1]), diag(&[1.0]), diag(&[0.0]), Domain::Discrete(0.1))?;
    /// let d = dlqt_i(&plant, diag(&[1.0]).as_ref(), diag(&[1.0]).as_ref())?;
    /// const LEN: usize = tiller_core::Dlqti::<f64, Vec<f64>>::storage_len(1, 1, 1);
    /// let rt = d.runtime_fixed::<LEN>().expect("LEN entries");
    /// assert!(d.runtime_fixed::<{ LEN + 1 }>().is_none());
    /// # let _ = rt;
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn runtime_fixed<const LEN: usize>(&self) -> Option<tiller_core::Dlqti<f64, [f64; LEN]>> {
        (LEN == self.storage_len()).then(|| self.load([0.0; LEN]))?
    }

    /// The buffer entries the runtime needs.
    pub fn storage_len(&self) -> usize {
        let (n, m, p) = (self.k1.ncols(), self.k1.nrows(), self.k2.ncols());
        tiller_core::Dlqti::<f64, Vec<f64>>::storage_len(n, m, p)
    }

    /// The runtime over `buf` with the design's blocks loaded; `None` when `buf` is not
    /// [`Dlqti::storage_len`] long.
    fn load<R: tiller_core::Real, S: AsRef<[R]> + AsMut<[R]>>(
        &self,
        buf: S,
    ) -> Option<tiller_core::Dlqti<R, S>> {
        let (n, m, p) = (self.k1.ncols(), self.k1.nrows(), self.k2.ncols());
        let mut rt = tiller_core::Dlqti::new(n, m, p, buf)?;
        rt.load(
            &row_major(self.k1.as_ref()),
            &row_major(self.k2.as_ref()),
            &row_major(self.c.as_ref()),
        )
        .expect("blocks sized by the design");
        Some(rt)
    }
}

/// An LQI design (MATLAB's `lqi`).
#[derive(Clone, Debug)]
pub struct Lqi {
    /// K = [K_x K_i], u = −K [x; x_i].
    pub k: Mat<f64>,
    /// Riccati solution of the augmented problem.
    pub p: Mat<f64>,
    /// Closed-loop poles of the augmented loop.
    pub poles: Vec<c64>,
    /// Solver report.
    pub report: Report,
    /// C and D of the plant and its sample time, kept for the runtime.
    pub(super) c: Mat<f64>,
    pub(super) d: Mat<f64>,
    pub(super) ts: Option<f64>,
}

impl Lqi {
    /// The design as the tiller-core runtime. A discrete design integrates with its own
    /// sample time (MATLAB's form) and `h` must be `None` or equal to it; a continuous
    /// design needs the rate the controller runs at, `h`, and integrates by forward Euler.
    pub fn runtime(&self, h: Option<f64>) -> Result<tiller_core::Lqi<f64, Vec<f64>>> {
        self.runtime_in(h)
    }

    /// [`Lqi::runtime`] in `R` (f32 for a single-precision device).
    pub fn runtime_in<R: tiller_core::Real>(
        &self,
        h: Option<f64>,
    ) -> Result<tiller_core::Lqi<R, Vec<R>>> {
        let len = self.storage_len();
        Ok(self
            .load(vec![R::ZERO; len], h)?
            .expect("buffer sized by storage_len"))
    }

    /// The runtime over a fixed array of `LEN` = [`Lqi::storage_len`] entries, as
    /// firmware holds it (no allocation); `Ok(None)` for any other `LEN`, and the errors
    /// of [`Lqi::runtime`] for `h`.
    pub fn runtime_fixed<const LEN: usize>(
        &self,
        h: Option<f64>,
    ) -> Result<Option<tiller_core::Lqi<f64, [f64; LEN]>>> {
        if LEN != self.storage_len() {
            return Ok(None);
        }
        self.load([0.0; LEN], h)
    }

    /// The buffer entries the runtime needs.
    pub fn storage_len(&self) -> usize {
        let (m, n, p) = (self.k.nrows(), self.c.ncols(), self.c.nrows());
        tiller_core::Lqi::<f64, Vec<f64>>::storage_len(n, m, p)
    }

    /// The runtime over `buf` at the integration step `h` (see [`Lqi::runtime`]); `None`
    /// when `buf` is not [`Lqi::storage_len`] long.
    fn load<R: tiller_core::Real, S: AsRef<[R]> + AsMut<[R]>>(
        &self,
        buf: S,
        h: Option<f64>,
    ) -> Result<Option<tiller_core::Lqi<R, S>>> {
        let (m, n, p) = (self.k.nrows(), self.c.ncols(), self.c.nrows());
        let h = match (self.ts, h) {
            (Some(ts), None) => ts,
            // The relative tolerance of every sample-time comparison (lti::same_ts).
            (Some(ts), Some(h)) if crate::lti::same_ts(ts, h) => ts,
            (Some(ts), Some(h)) => return Err(DesignError::SampleTime { ts, h }),
            (None, Some(h)) if h > 0.0 && h.is_finite() => h,
            (None, h) => {
                return Err(DesignError::NoSampleTime { design: "LQI", h });
            }
        };
        let Some(mut rt) = tiller_core::Lqi::new(n, m, p, buf) else {
            return Ok(None);
        };
        rt.load(
            &row_major(cols(self.k.as_ref(), 0, n).as_ref()),
            &row_major(cols(self.k.as_ref(), n, p).as_ref()),
            &row_major(self.c.as_ref()),
            &row_major(self.d.as_ref()),
            h,
        )
        .expect("blocks sized by the design");
        Ok(Some(rt))
    }
}

/// LQI for a continuous or discrete model: Q is (n + p)×(n + p), R is m×m.
pub fn lqi(sys: &StateSpace, q: MatRef<f64>, r: MatRef<f64>) -> Result<Lqi> {
    super::no_delay(sys, "LQI")?;
    let (n, m, p) = (sys.n(), sys.m(), sys.p());
    super::dims("Q", q, n + p, n + p)?;
    super::dims("R", r, m, m)?;
    let h = sys.ts().unwrap_or(1.0);
    let (corner, sign) = match sys.ts() {
        Some(_) => (Mat::<f64>::identity(p, p), -h),
        None => (Mat::<f64>::zeros(p, p), -1.0),
    };
    let a = block2(
        sys.a(),
        Mat::<f64>::zeros(n, p).as_ref(),
        linalg::scale(sign, sys.c()).as_ref(),
        corner.as_ref(),
    );
    let b = linalg::vcat(sys.b(), linalg::scale(sign, sys.d()).as_ref());
    let prob = Problem::new(a.as_ref(), b.as_ref(), q, r);
    let s = match sys.ts() {
        Some(_) => riccati::dare_with(&prob, &Options::default())?,
        None => riccati::care_with(&prob, &Options::default())?,
    };
    Ok(Lqi {
        k: s.k,
        p: s.x,
        poles: s.poles,
        report: s.report,
        c: sys.c().to_owned(),
        d: sys.d().to_owned(),
        ts: sys.ts(),
    })
}
