//! Each design's control law as a linear state-space model: the runtime's own equations
//! (tiller-core), inputs [measurement; reference], output u, zero initial state. These
//! are what a loop analysis needs ([`crate::analysis::loopsens`] takes the feedback part
//! `−C_y`, [`feedback_part`]); a test steps each model beside its runtime.
//!
//! Conventions: MATLAB's `lqgreg` returns a regulator for positive feedback (u = C y); so
//! does [`LqgDesign::controller`], whose measurement columns are C_y. The loop analyses
//! use MATLAB's `loopsens` convention, u = −K y, so K = −C_y.

use super::{Dlqti, Lq, LqgDesign, Lqi, Result};
use crate::linalg::{self, block2, hcat};
use crate::lti::{Domain, StateSpace};
use faer::Mat;

fn names(prefix: &str, k: usize) -> Vec<String> {
    (1..=k).map(|i| format!("{prefix}{i}")).collect()
}

/// The model with inputs named y… (or x… for a state measurement) then r…, outputs u….
fn named(sys: StateSpace, meas: &str, nm: usize, nr: usize) -> Result<StateSpace> {
    let inputs = names(meas, nm).into_iter().chain(names("r", nr)).collect();
    let m = sys.p();
    Ok(sys.with_names(None, Some(inputs), Some(names("u", m)))?)
}

impl LqgDesign {
    /// The velocity-form LQG as a discrete model (sample time [`LqgDesign::ts`]) with
    /// state [x̂; u(k−1)], inputs [y; r] and output u:
    ///
    /// x̂(k+1) = (A_a − B_a K − L C_a) x̂ + L y + B_a K_y r,
    /// u(k) = u(k−1) − P_c K x̂ + P_c K_y r.
    ///
    /// Strictly proper from y (the predictor form: u(k) does not see y(k)).
    ///
    /// ```
    /// use tiller::design::lqg_velocity;
    /// use tiller::linalg::diag;
    /// use tiller::lti::{Domain, StateSpace};
    /// let plant = StateSpace::new(diag(&[0.9]), diag(&[0.1]), diag(&[1.0]), diag(&[0.0]), Domain::Discrete(0.1))?;
    /// let one = diag(&[1.0]);
    /// let d = lqg_velocity(&plant, diag(&[1.0, 1.0]).as_ref(), one.as_ref(), None, one.as_ref())?;
    /// let c = d.controller()?;
    /// assert_eq!((c.n(), c.m(), c.p()), (3, 2, 1)); // x̂ = [y; Δx] and u(k−1); inputs y, r
    /// assert_eq!(c.d()[(0, 0)], 0.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn controller(&self) -> Result<StateSpace> {
        let (na, m, p) = (self.aa.nrows(), self.ba.ncols(), self.ca.nrows());
        let l = &self.kalman.l;
        let pck = linalg::scale(-1.0, (&self.pc * &self.k).as_ref());
        let pcky = &self.pc * &self.ky;
        let f = &self.aa - &self.ba * &self.k - l * &self.ca;
        let a = block2(
            f.as_ref(),
            Mat::<f64>::zeros(na, m).as_ref(),
            pck.as_ref(),
            Mat::<f64>::identity(m, m).as_ref(),
        );
        let b = block2(
            l.as_ref(),
            (&self.ba * &self.ky).as_ref(),
            Mat::<f64>::zeros(m, p).as_ref(),
            pcky.as_ref(),
        );
        let c = hcat(pck.as_ref(), Mat::<f64>::identity(m, m).as_ref());
        let d = hcat(Mat::<f64>::zeros(m, p).as_ref(), pcky.as_ref());
        let sys = StateSpace::new(a, b, c, d, Domain::discrete(self.ts)?)?;
        named(sys, "y", p, p)
    }
}

impl Dlqti {
    /// DLQT-I as a discrete model with state [x(k−1); u(k−1)], inputs [x; r], output u:
    /// u(k) = u(k−1) − K₁ (x(k) − x(k−1)) − K₂ (C x(k−1) − r(k)).
    pub fn controller(&self) -> Result<StateSpace> {
        let (m, n, p) = (self.k1.nrows(), self.k1.ncols(), self.k2.ncols());
        let g = &self.k1 - &self.k2 * &self.c;
        let a = block2(
            Mat::<f64>::zeros(n, n).as_ref(),
            Mat::<f64>::zeros(n, m).as_ref(),
            g.as_ref(),
            Mat::<f64>::identity(m, m).as_ref(),
        );
        let mk1 = linalg::scale(-1.0, self.k1.as_ref());
        let b = block2(
            Mat::<f64>::identity(n, n).as_ref(),
            Mat::<f64>::zeros(n, p).as_ref(),
            mk1.as_ref(),
            self.k2.as_ref(),
        );
        let c = hcat(g.as_ref(), Mat::<f64>::identity(m, m).as_ref());
        let d = hcat(mk1.as_ref(), self.k2.as_ref());
        let sys = StateSpace::new(a, b, c, d, Domain::discrete(self.ts)?)?;
        named(sys, "x", n, p)
    }
}

impl Lqi {
    /// LQI as a model with state x_i, inputs [x; r], output u = −K_x x − K_i x_i, in the
    /// design's domain: discrete, x_i(k+1) = x_i(k) + Ts (r − C x − D u) (the runtime's
    /// equations); continuous, ẋ_i = r − C x − D u (the runtime integrates this by
    /// forward Euler at the rate it is given).
    pub fn controller(&self) -> Result<StateSpace> {
        let (m, n, p) = (self.k.nrows(), self.c.ncols(), self.c.nrows());
        let kx = super::cols(self.k.as_ref(), 0, n);
        let ki = super::cols(self.k.as_ref(), n, p);
        let h = self.ts.unwrap_or(1.0);
        let mut a = linalg::scale(h, (&self.d * &ki).as_ref());
        if self.ts.is_some() {
            a += Mat::<f64>::identity(p, p);
        }
        let bx = linalg::scale(h, (&self.d * &kx - &self.c).as_ref());
        let b = hcat(
            bx.as_ref(),
            linalg::scale(h, Mat::<f64>::identity(p, p).as_ref()).as_ref(),
        );
        let c = linalg::scale(-1.0, ki.as_ref());
        let d = hcat(
            linalg::scale(-1.0, kx.as_ref()).as_ref(),
            Mat::<f64>::zeros(m, p).as_ref(),
        );
        let domain = match self.ts {
            Some(ts) => Domain::discrete(ts)?,
            None => Domain::Continuous,
        };
        named(StateSpace::new(a, b, c, d, domain)?, "x", n, p)
    }
}

impl Lq {
    /// The regulator u = −K x as a static model in `domain` (the plant's), inputs x.
    pub fn controller(&self, domain: Domain) -> Result<StateSpace> {
        let n = self.k.ncols();
        let sys = StateSpace::gain(linalg::scale(-1.0, self.k.as_ref()), domain)?;
        named(sys, "x", n, 0)
    }
}

/// The feedback part K of a controller model C (inputs [measurement; reference]) in the
/// negative-feedback convention u = −K y: K = −C_y, the first `measurements` inputs.
///
/// ```
/// use tiller::design::feedback_part;
/// use tiller::linalg::from_rows;
/// use tiller::lti::{Domain, StateSpace};
/// let c = StateSpace::gain(from_rows(&[vec![-2.0, 0.5]])?, Domain::Continuous)?;
/// let k = feedback_part(&c, 1)?;
/// assert_eq!((k.m(), k.d()[(0, 0)]), (1, 2.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn feedback_part(controller: &StateSpace, measurements: usize) -> Result<StateSpace> {
    if measurements == 0 || measurements > controller.m() {
        return Err(crate::error::DesignError::Parameter {
            name: "measurements",
            value: measurements as f64,
            need: "between 1 and the controller's number of inputs",
        });
    }
    let b = super::cols(controller.b(), 0, measurements);
    let d = linalg::scale(-1.0, super::cols(controller.d(), 0, measurements).as_ref());
    let c = linalg::scale(-1.0, controller.c());
    let sys = StateSpace::new(controller.a().to_owned(), b, c, d, controller.domain())?;
    Ok(sys.with_names(
        Some(controller.state_names().to_vec()),
        Some(controller.input_names()[..measurements].to_vec()),
        Some(controller.output_names().to_vec()),
    )?)
}

/// The model the controller measures: the plant's outputs y for an output-feedback design
/// (LQG), or its states x for a state-feedback one (DLQR, DLQT-I, LQI): the plant with
/// C = I, D = 0.
pub fn measured_plant(plant: &StateSpace, state_feedback: bool) -> Result<StateSpace> {
    if !state_feedback {
        return Ok(plant.clone());
    }
    let n = plant.n();
    let sys = StateSpace::new(
        plant.a().to_owned(),
        plant.b().to_owned(),
        Mat::<f64>::identity(n, n),
        Mat::<f64>::zeros(n, plant.m()),
        plant.domain(),
    )?;
    Ok(sys.with_names(
        Some(plant.state_names().to_vec()),
        Some(plant.input_names().to_vec()),
        Some(plant.state_names().to_vec()),
    )?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tiller_core::Controller;

    /// Steps a discrete model x(k+1) = A x + B v, w = C x + D v.
    fn step_ss(sys: &StateSpace, x: &mut Vec<f64>, v: &[f64]) -> Vec<f64> {
        let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
        let w = (0..sys.p())
            .map(|i| {
                (0..sys.n()).map(|j| c[(i, j)] * x[j]).sum::<f64>()
                    + (0..sys.m()).map(|j| d[(i, j)] * v[j]).sum::<f64>()
            })
            .collect();
        *x = (0..sys.n())
            .map(|i| {
                (0..sys.n()).map(|j| a[(i, j)] * x[j]).sum::<f64>()
                    + (0..sys.m()).map(|j| b[(i, j)] * v[j]).sum::<f64>()
            })
            .collect();
        w
    }

    /// The controller model and the runtime, fed the same pseudo-random signals, agree.
    fn same_as_runtime(sys: &StateSpace, rt: &mut dyn Controller<f64>) {
        let (nm, nr, m) = (rt.n_measurements(), rt.n_references(), rt.n_controls());
        assert_eq!((sys.m(), sys.p()), (nm + nr, m));
        let mut x = vec![0.0; sys.n()];
        let mut rng = crate::rng::Rng::new(12345);
        let mut rnd = || rng.uniform() - 0.5;
        let mut u = vec![0.0; m];
        for k in 0..60 {
            let v: Vec<f64> = (0..nm + nr).map(|_| rnd()).collect();
            rt.step(&v[..nm], &v[nm..], &mut u);
            let w = step_ss(sys, &mut x, &v);
            for i in 0..m {
                assert!(
                    (u[i] - w[i]).abs() < 1e-11 * (1.0 + u[i].abs()),
                    "sample {k}, u{i}: runtime {} vs model {}",
                    u[i],
                    w[i]
                );
            }
        }
    }

    fn plant() -> StateSpace {
        let a = linalg::from_rows(&[
            vec![0.9, 0.1, 0.0],
            vec![-0.05, 0.8, 0.1],
            vec![0.0, 0.02, 0.95],
        ])
        .unwrap();
        let b = linalg::from_rows(&[vec![0.1, 0.0], vec![0.0, 0.2], vec![0.05, 0.1]]).unwrap();
        let c = linalg::from_rows(&[vec![1.0, 0.0, 0.0], vec![0.0, 1.0, 1.0]]).unwrap();
        StateSpace::new(a, b, c, Mat::zeros(2, 2), Domain::Discrete(0.1)).unwrap()
    }

    #[test]
    fn each_controller_model_is_its_runtime() {
        let g = plant();
        let i2 = Mat::<f64>::identity(2, 2);
        let lqg = super::super::lqg_velocity(
            &g,
            Mat::<f64>::identity(5, 5).as_ref(),
            i2.as_ref(),
            None,
            i2.as_ref(),
        )
        .unwrap();
        same_as_runtime(&lqg.controller().unwrap(), &mut lqg.runtime());
        let dl = super::super::dlqt_i(&g, i2.as_ref(), i2.as_ref()).unwrap();
        same_as_runtime(&dl.controller().unwrap(), &mut dl.runtime());
        let q5 = Mat::<f64>::identity(5, 5);
        let mut gd = g.clone();
        gd = StateSpace::new(
            gd.a().to_owned(),
            gd.b().to_owned(),
            gd.c().to_owned(),
            linalg::from_rows(&[vec![0.1, 0.0], vec![0.0, 0.05]]).unwrap(),
            gd.domain(),
        )
        .unwrap();
        let li = super::super::lqi(&gd, q5.as_ref(), i2.as_ref()).unwrap();
        same_as_runtime(&li.controller().unwrap(), &mut li.runtime(None).unwrap());
        let lq = super::super::dlqr(
            g.a(),
            g.b(),
            Mat::<f64>::identity(3, 3).as_ref(),
            i2.as_ref(),
        )
        .unwrap();
        same_as_runtime(&lq.controller(g.domain()).unwrap(), &mut lq.runtime());
    }

    #[test]
    fn feedback_part_refuses_a_bad_count() {
        let c = StateSpace::gain(Mat::<f64>::identity(1, 2), Domain::Continuous).unwrap();
        assert!(
            feedback_part(&c, 3)
                .unwrap_err()
                .to_string()
                .contains("measurements")
        );
        assert!(feedback_part(&c, 0).is_err());
    }
}
