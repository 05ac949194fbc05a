//! Discretisation (c2d), its inverse (d2c) and Padé approximation of delays.
//!
//! Conventions (the state-space realisations returned, where tools differ):
//! - **ZOH**: exact, Φ = e^{AT}, Γ = ∫₀ᵀ e^{Aτ} dτ B: the blocks of the exponential of
//!   [[A, B], [0, 0]]·T (A may be singular), computed by [`crate::linalg::expm_zoh`] without
//!   forming the block matrix.
//! - **FOH** (triangle hold): the state ξ(k) = x(k) − Γ₂ u(k), giving A_d = Φ,
//!   B_d = Γ₁ + (Φ − I) Γ₂, C_d = C, D_d = D + C Γ₂. This is scipy's `cont2discrete(method='foh')`
//!   realisation; MATLAB's has the same transfer function.
//! - **Tustin** (bilinear, optional prewarp ω): scipy's `gbt` realisation with α = ½:
//!   A_d = (I − AT'/2)⁻¹(I + AT'/2), B_d = (I − AT'/2)⁻¹ B T', C_d = C (I − AT'/2)⁻¹,
//!   D_d = D + C (I − AT'/2)⁻¹ B T'/2, where T' = T without prewarp and
//!   T' = 2 tan(ωT/2)/ω with it. MATLAB/SLICOT split the √T' between B_d and C_d
//!   differently; the transfer function is the same.
//! - **Euler** (forward): A_d = I + AT, B_d = BT. **Backward** Euler: s = (z − 1)/(zT),
//!   scipy's `gbt` with α = 1.
//! - **Matched** (SISO): poles and finite zeros map by z = e^{sT}; no zeros are added at
//!   z = −1; the gain matches the low-frequency asymptote (the DC gain, or with ν
//!   integrators G(s) ≈ G₀ s^{−ν} against G_d ≈ G_d0 ((z − 1)/T)^{−ν}).

use crate::c64;
use crate::error::{ModelError, Result};
use crate::linalg::{self, block2, expm, expm_zoh, logm};
use crate::lti::{Domain, Poly, StateSpace, Tf, TfMatrix, ss2tf, tf2ss};
use faer::Mat;

/// A discretisation method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Zero-order hold (exact for piecewise-constant inputs).
    Zoh,
    /// First-order (triangle) hold.
    Foh,
    /// Bilinear transform, with an optional prewarp frequency in rad/s.
    Tustin {
        /// Frequency (rad/s) at which the continuous and discrete responses match exactly.
        prewarp: Option<f64>,
    },
    /// Forward Euler, s = (z − 1)/T.
    Euler,
    /// Backward Euler, s = (z − 1)/(zT).
    Backward,
    /// Matched pole-zero (SISO only).
    Matched,
}

impl Method {
    /// Parses `zoh`, `foh`, `tustin`, `euler`, `backward`, `matched` (case-insensitive).
    pub fn parse(s: &str) -> Option<Method> {
        Some(match s.to_ascii_lowercase().as_str() {
            "zoh" => Method::Zoh,
            "foh" => Method::Foh,
            "tustin" | "bilinear" => Method::Tustin { prewarp: None },
            "euler" | "forward" | "forward_euler" => Method::Euler,
            "backward" | "backward_euler" => Method::Backward,
            "matched" => Method::Matched,
            _ => return None,
        })
    }

    /// The canonical lower-case name.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Zoh => "zoh",
            Method::Foh => "foh",
            Method::Tustin { .. } => "tustin",
            Method::Euler => "euler",
            Method::Backward => "backward",
            Method::Matched => "matched",
        }
    }
}

/// The names accepted by [`Method::parse`], for error messages.
pub const METHOD_NAMES: &str = "zoh, foh, tustin, euler, backward, matched";

fn need_continuous(sys_domain: Domain, what: &'static str) -> Result<()> {
    if sys_domain.is_discrete() {
        return Err(ModelError::WrongDomain {
            what,
            needs: "continuous",
            got: sys_domain.to_string(),
        });
    }
    Ok(())
}

/// Continuous → discrete with sample time `ts`.
///
/// ```
/// use tiller::discretize::{c2d, Method};
/// use tiller::lti::{tf2ss, ss2tf, Domain, Tf};
/// // The angular bench: 0.1701/(s + 0.2673) at 10 ms gives 0.001699/(z - 0.99733).
/// let g = tf2ss(&Tf::new(&[0.1701], &[1.0, 0.2673], Domain::Continuous).unwrap()).unwrap();
/// let gd = ss2tf(&c2d(&g, 0.01, Method::Zoh).unwrap()).unwrap();
/// assert!((gd.get(0, 0).den().coeffs()[1] + 0.99733).abs() < 1e-5);
/// ```
///
/// Delays (MATLAB's `c2d` of a model with `InputDelay`/`OutputDelay`): a delay τ = d·Ts + ε
/// (0 ≤ ε < Ts) becomes d whole samples of input (or output) delay. A fraction ε of an
/// input delay stays in the rational part, exactly for held inputs (ZOH only): one state
/// per such input holds its previous value, and x(k+1) = Φ x(k) + Γ₀ u'(k) + Γ₁ u'(k−1)
/// with u'(k) = u(k − d), Γ₀ = ∫₀^(Ts−ε) e^(As) ds B and Γ₁ = e^(A(Ts−ε)) ∫₀^ε e^(As) ds B
/// (Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, §4.3.4). A fraction
/// of an output delay is moved to the input of a SISO model and refused otherwise.
///
/// ```
/// use tiller::discretize::{c2d, Method};
/// use tiller::lti::{tf2ss, Domain, Tf};
/// // e^(−0.25 s)/(s + 1) at Ts = 0.1: 2 whole samples and a fraction 0.05 s.
/// let g = tf2ss(&Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous)?)?
///     .with_delays(Some(vec![0.25]), None)?;
/// let gd = c2d(&g, 0.1, Method::Zoh)?;
/// assert_eq!((gd.n(), gd.input_delay()), (2, &[2.0][..]));
/// assert!((gd.dcgain()?[(0, 0)] - 1.0).abs() < 1e-12);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn c2d(sys: &StateSpace, ts: f64, method: Method) -> Result<StateSpace> {
    need_continuous(sys.domain(), "c2d")?;
    Domain::discrete(ts)?;
    if sys.has_delay() {
        return c2d_delayed(sys, ts, method);
    }
    c2d_rational(sys, ts, method)
}

/// A delay of `tau` seconds as whole samples of `ts` and the fraction left (a fraction
/// within roundoff of 0 or Ts counts as a whole sample).
pub(crate) fn split_delay(tau: f64, ts: f64) -> (f64, f64) {
    let mut d = (tau / ts).floor();
    let mut eps = tau - d * ts;
    if eps > ts * (1.0 - 1e-9) {
        d += 1.0;
        eps = 0.0;
    } else if eps < ts * 1e-9 {
        eps = 0.0;
    }
    (d, eps)
}

fn c2d_delayed(sys: &StateSpace, ts: f64, method: Method) -> Result<StateSpace> {
    let (m, p) = (sys.m(), sys.p());
    let mut tau_in = sys.input_delay().to_vec();
    let mut tau_out = sys.output_delay().to_vec();
    if m == 1 && p == 1 && split_delay(tau_out[0], ts).1 > 0.0 {
        // SISO: an output delay is an input delay.
        tau_in[0] += tau_out[0];
        tau_out[0] = 0.0;
    }
    let mut d_out = Vec::with_capacity(p);
    for (i, &t) in tau_out.iter().enumerate() {
        let (d, eps) = split_delay(t, ts);
        if eps > 0.0 {
            return Err(ModelError::DelayNotRepresentable {
                what: "c2d",
                why: format!(
                    "output_delay[{i}] = {t} s is not a whole number of samples of Ts = {ts} s; a MIMO model cannot move the fraction to its inputs (give it as input delays)"
                ),
            });
        }
        d_out.push(d);
    }
    let split: Vec<(f64, f64)> = tau_in.iter().map(|&t| split_delay(t, ts)).collect();
    let d_in: Vec<f64> = split.iter().map(|s| s.0).collect();
    let frac: Vec<usize> = (0..m).filter(|&j| split[j].1 > 0.0).collect();
    if frac.is_empty() {
        return c2d_rational(&sys.without_delays(), ts, method)?
            .with_delays(Some(d_in), Some(d_out));
    }
    if method != Method::Zoh {
        return Err(ModelError::MethodNotSupported {
            what: "c2d of a delay that is not a whole number of samples",
            method: method.name(),
            supported: "zoh (exact for held inputs; or round the delay to whole samples)",
        });
    }
    let (n, f) = (sys.n(), frac.len());
    let (a, c, d) = (sys.a(), sys.c(), sys.d());
    let (phi, mut gam) = expm_zoh(a, sys.b(), ts)?;
    let mut ad = Mat::<f64>::zeros(n + f, n + f);
    let mut bd = Mat::<f64>::zeros(n + f, m);
    let mut cd = Mat::<f64>::zeros(p, n + f);
    let mut dd = d.to_owned();
    for (l, &j) in frac.iter().enumerate() {
        let eps = split[j].1;
        let bj = sys.b().subcols(j, 1);
        let (e_rest, g0) = expm_zoh(a, bj, ts - eps)?;
        let (_, g_eps) = expm_zoh(a, bj, eps)?;
        let g1 = &e_rest * &g_eps;
        for i in 0..n {
            gam[(i, j)] = g0[(i, 0)];
            ad[(i, n + l)] = g1[(i, 0)];
        }
        bd[(n + l, j)] = 1.0;
        // At a sample the held input is still the previous one for the fraction ε: D
        // acts on the stored value.
        for i in 0..p {
            cd[(i, n + l)] = d[(i, j)];
            dd[(i, j)] = 0.0;
        }
    }
    for i in 0..n {
        for k in 0..n {
            ad[(i, k)] = phi[(i, k)];
        }
        for j in 0..m {
            bd[(i, j)] = gam[(i, j)];
        }
    }
    for i in 0..p {
        for k in 0..n {
            cd[(i, k)] = c[(i, k)];
        }
    }
    let mut states = sys.state_names().to_vec();
    states.extend(
        frac.iter()
            .map(|&j| format!("{}(k-1)", sys.input_names()[j])),
    );
    StateSpace::new(ad, bd, cd, dd, Domain::discrete(ts)?)?
        .with_names(
            Some(states),
            Some(sys.input_names().to_vec()),
            Some(sys.output_names().to_vec()),
        )?
        .with_delays(Some(d_in), Some(d_out))
}

/// [`c2d`] of the rational part (the model has no delays).
fn c2d_rational(sys: &StateSpace, ts: f64, method: Method) -> Result<StateSpace> {
    let domain = Domain::discrete(ts)?;
    let (n, m) = (sys.n(), sys.m());
    let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
    match method {
        Method::Zoh => {
            let (ad, bd) = expm_zoh(a, b, ts)?;
            sys.rebuild(ad, bd, c.to_owned(), d.to_owned(), domain)
        }
        Method::Foh => {
            // exp([[AT, BT, 0], [0, 0, I], [0, 0, 0]]) = [[Φ, Γ₁, Γ₂], [0, I, I], [0, 0, I]].
            let k = n + 2 * m;
            let mut blk = Mat::<f64>::zeros(k, k);
            for i in 0..n {
                for j in 0..n {
                    blk[(i, j)] = a[(i, j)] * ts;
                }
                for j in 0..m {
                    blk[(i, n + j)] = b[(i, j)] * ts;
                }
            }
            for j in 0..m {
                blk[(n + j, n + m + j)] = 1.0;
            }
            let e = expm(blk.as_ref())?;
            let phi = e.submatrix(0, 0, n, n).to_owned();
            let g1 = e.submatrix(0, n, n, m).to_owned();
            let g2 = e.submatrix(0, n + m, n, m).to_owned();
            let bd = &g1 + (&phi - Mat::<f64>::identity(n, n)) * &g2;
            let dd = d + c * &g2;
            sys.rebuild(phi, bd, c.to_owned(), dd, domain)
        }
        Method::Tustin { prewarp } => {
            let tp = match prewarp {
                None => ts,
                Some(w) => {
                    if !(w.is_finite() && w > 0.0 && w * ts < core::f64::consts::PI) {
                        return Err(ModelError::BadParameter(format!(
                            "prewarp frequency must be in (0, π/Ts) = (0, {:.6}) rad/s, got {w}",
                            core::f64::consts::PI / ts
                        )));
                    }
                    2.0 * (w * ts / 2.0).tan() / w
                }
            };
            gbt(sys, tp, 0.5, domain)
        }
        Method::Euler => {
            let ad = Mat::<f64>::identity(n, n) + linalg::scale(ts, a);
            sys.rebuild(ad, linalg::scale(ts, b), c.to_owned(), d.to_owned(), domain)
        }
        Method::Backward => gbt(sys, ts, 1.0, domain),
        Method::Matched => {
            if sys.m() != 1 || sys.p() != 1 {
                return Err(ModelError::NotSiso {
                    what: "matched pole-zero discretisation",
                    inputs: sys.m(),
                    outputs: sys.p(),
                });
            }
            let g = ss2tf(sys)?;
            let gd = c2d_matched(g.get(0, 0), ts)?;
            let out = tf2ss(&gd)?;
            Ok(out.with_names(
                None,
                Some(sys.input_names().to_vec()),
                Some(sys.output_names().to_vec()),
            )?)
        }
    }
}

/// Generalised bilinear transform (scipy's `gbt`) with step `tp` and weight `alpha`.
fn gbt(sys: &StateSpace, tp: f64, alpha: f64, domain: Domain) -> Result<StateSpace> {
    let n = sys.n();
    let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
    let id = Mat::<f64>::identity(n, n);
    let ima = &id - linalg::scale(alpha * tp, a);
    let what = format!(
        "I - {alpha}*T*A (the model has a pole at s = {})",
        1.0 / (alpha * tp)
    );
    let ad = linalg::solve(
        ima.as_ref(),
        (&id + linalg::scale((1.0 - alpha) * tp, a)).as_ref(),
        &what,
    )?;
    let bd = linalg::solve(ima.as_ref(), linalg::scale(tp, b).as_ref(), &what)?;
    let cd = linalg::solve_right(c, ima.as_ref(), &what)?;
    let dd = d + linalg::scale(alpha, (c * &bd).as_ref());
    sys.rebuild(ad, bd, cd, dd, domain)
}

/// Tolerance for "this pole/zero sits at the origin" in the matched transform.
fn at_origin(z: c64, scale: f64) -> bool {
    z.norm() <= 1e-10 * scale.max(1.0)
}

/// Matched pole-zero discretisation of a SISO transfer function.
pub fn c2d_matched(g: &Tf, ts: f64) -> Result<Tf> {
    need_continuous(g.domain(), "c2d")?;
    let domain = Domain::discrete(ts)?;
    if g.num().is_zero() {
        return Tf::new(&[0.0], &[1.0], domain);
    }
    let poles = g.poles()?;
    let zeros = g.zeros()?;
    let scale = poles
        .iter()
        .chain(&zeros)
        .fold(0.0f64, |m, z| m.max(z.norm()));
    let k = g.num().coeffs()[0] / g.den().coeffs()[0];
    let pd: Vec<c64> = poles.iter().map(|p| (p * ts).exp()).collect();
    let zd: Vec<c64> = zeros.iter().map(|z| (z * ts).exp()).collect();
    // G(s) ≈ G0 s^(−ν) near s = 0; G_d(z) ≈ G_d0 ((z − 1)/T)^(−ν) near z = 1.
    let nu = poles.iter().filter(|p| at_origin(**p, scale)).count() as i32
        - zeros.iter().filter(|z| at_origin(**z, scale)).count() as i32;
    let mut g0 = c64::new(k, 0.0);
    for z in zeros.iter().filter(|z| !at_origin(**z, scale)) {
        g0 *= -z;
    }
    for p in poles.iter().filter(|p| !at_origin(**p, scale)) {
        g0 /= -p;
    }
    let mut gd0 = c64::new(1.0, 0.0);
    for (z, zc) in zd.iter().zip(&zeros) {
        if !at_origin(*zc, scale) {
            gd0 *= c64::new(1.0, 0.0) - z;
        }
    }
    for (p, pc) in pd.iter().zip(&poles) {
        if !at_origin(*pc, scale) {
            gd0 /= c64::new(1.0, 0.0) - p;
        }
    }
    if gd0.norm() == 0.0 || !gd0.re.is_finite() {
        return Err(ModelError::Singular(
            "matched transform: a mapped pole sits at z = 1".into(),
        ));
    }
    let kd = (g0 * ts.powi(nu) / gd0).re;
    let num = Poly::from_roots(&zd).scale(kd);
    let den = Poly::from_roots(&pd);
    Tf::new(num.coeffs(), den.coeffs(), domain)
}

/// Discrete → continuous. ZOH inverts [`c2d`] with the matrix logarithm (an error when A
/// has a real eigenvalue ≤ 0, which no continuous model maps to); Tustin inverts the
/// bilinear map (an error at an eigenvalue −1).
///
/// ```
/// use tiller::discretize::{d2c, Method};
/// use tiller::lti::{tf2ss, Domain, Tf};
/// // 0.001699/(z - 0.9973) at 10 ms: the pole maps to s = ln(0.9973)/0.01 = -0.27037.
/// let gd = tf2ss(&Tf::new(&[0.001699], &[1.0, -0.9973], Domain::discrete(0.01).unwrap()).unwrap()).unwrap();
/// let g = d2c(&gd, Method::Zoh).unwrap();
/// assert!((g.a()[(0, 0)] + 0.27037).abs() < 1e-5);
/// ```
pub fn d2c(sys: &StateSpace, method: Method) -> Result<StateSpace> {
    let ts = sys.ts().ok_or(ModelError::WrongDomain {
        what: "d2c",
        needs: "discrete",
        got: "continuous".into(),
    })?;
    // Whole-sample delays are d·Ts seconds (MATLAB's d2c keeps them the same way).
    let secs = |v: &[f64]| v.iter().map(|d| d * ts).collect::<Vec<f64>>();
    d2c_rational(sys, ts, method)?.with_delays(
        Some(secs(sys.input_delay())),
        Some(secs(sys.output_delay())),
    )
}

fn d2c_rational(sys: &StateSpace, ts: f64, method: Method) -> Result<StateSpace> {
    let (n, m) = (sys.n(), sys.m());
    let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
    match method {
        Method::Zoh => {
            for z in linalg::eigenvalues(a)? {
                if z.re <= 0.0 && z.im.abs() <= 1e-12 * z.norm().max(1e-300) {
                    return Err(ModelError::Singular(format!(
                        "d2c (zoh): the model has the real pole z = {:.6e} <= 0, which no continuous model gives under a zero-order hold",
                        z.re
                    )));
                }
            }
            let blk = block2(
                a,
                b,
                Mat::<f64>::zeros(m, n).as_ref(),
                Mat::<f64>::identity(m, m).as_ref(),
            );
            let l = logm(blk.as_ref())?;
            let ac = Mat::from_fn(n, n, |i, j| l[(i, j)] / ts);
            let bc = Mat::from_fn(n, m, |i, j| l[(i, n + j)] / ts);
            sys.rebuild(ac, bc, c.to_owned(), d.to_owned(), Domain::Continuous)
        }
        Method::Tustin { prewarp } => {
            let tp = match prewarp {
                None => ts,
                Some(w) if w.is_finite() && w > 0.0 && w * ts < core::f64::consts::PI => {
                    2.0 * (w * ts / 2.0).tan() / w
                }
                Some(w) => {
                    return Err(ModelError::BadParameter(format!(
                        "prewarp frequency must be in (0, π/Ts), got {w}"
                    )));
                }
            };
            let id = Mat::<f64>::identity(n, n);
            let a_plus_i = a + &id;
            let what =
                "A + I (the model has a pole at z = -1, which the bilinear map sends to infinity)";
            // A = (2/T')(A_d + I)⁻¹(A_d − I), B = (2/T')(A_d + I)⁻¹ B_d,
            // C = 2 C_d (A_d + I)⁻¹, D = D_d − C_d (A_d + I)⁻¹ B_d.
            let ac = linalg::scale(
                2.0 / tp,
                linalg::solve(a_plus_i.as_ref(), (a - &id).as_ref(), what)?.as_ref(),
            );
            let x = linalg::solve(a_plus_i.as_ref(), b, what)?;
            let bc = linalg::scale(2.0 / tp, x.as_ref());
            let cc = linalg::scale(
                2.0,
                linalg::solve_right(c, a_plus_i.as_ref(), what)?.as_ref(),
            );
            let dc = d - c * &x;
            sys.rebuild(ac, bc, cc, dc, Domain::Continuous)
        }
        other => Err(ModelError::MethodNotSupported {
            what: "d2c",
            method: other.name(),
            supported: "zoh and tustin",
        }),
    }
}

/// c2d of every entry of a transfer matrix (each SISO entry by [`c2d_tf`], so the
/// channels stay exact: no common-denominator realisation of the whole matrix).
///
/// ```
/// use tiller::discretize::{c2d_tfm, Method};
/// use tiller::lti::{Domain, Tf, TfMatrix};
/// let (g1, g2) = (Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous)?, Tf::new(&[2.0], &[1.0, 3.0], Domain::Continuous)?);
/// let g = TfMatrix::new(vec![vec![g1, g2]])?;
/// let gd = c2d_tfm(&g, 0.1, Method::Zoh)?;
/// assert_eq!(gd.entries()[0].len(), 2);
/// # Ok::<(), tiller::ModelError>(())
/// ```
pub fn c2d_tfm(g: &TfMatrix, ts: f64, method: Method) -> Result<TfMatrix> {
    let rows = g
        .entries()
        .iter()
        .map(|r| {
            r.iter()
                .map(|e| c2d_tf(e, ts, method))
                .collect::<Result<Vec<_>>>()
        })
        .collect::<Result<Vec<_>>>()?;
    TfMatrix::new(rows)
}

/// c2d of a SISO transfer function: matched directly, every other method through a
/// state-space realisation and back.
pub fn c2d_tf(g: &Tf, ts: f64, method: Method) -> Result<Tf> {
    if method == Method::Matched {
        return c2d_matched(g, ts);
    }
    let sd = c2d(&tf2ss(g)?, ts, method)?;
    Ok(ss2tf(&sd)?.get(0, 0).clone())
}

/// d2c of a SISO transfer function through a state-space realisation.
pub fn d2c_tf(g: &Tf, method: Method) -> Result<Tf> {
    let sc = d2c(&tf2ss(g)?, method)?;
    Ok(ss2tf(&sc)?.get(0, 0).clone())
}

/// The [n/n] Padé approximant of the delay e^(−L s), n = 1..=10, with a monic
/// denominator: num/den with coefficients c_k = (2n − k)! n! / ((2n)! k! (n − k)!) L^k
/// and alternating signs in the numerator.
///
/// ```
/// let p = tiller::discretize::pade(0.85, 1).unwrap(); // (1 - 0.425 s)/(1 + 0.425 s)
/// assert!((p.num().coeffs()[0] + 1.0).abs() < 1e-15);
/// assert!((p.den().coeffs()[1] - 2.0 / 0.85).abs() < 1e-12);
/// ```
pub fn pade(delay: f64, order: usize) -> Result<Tf> {
    if !(1..=10).contains(&order) {
        return Err(ModelError::BadParameter(format!(
            "Padé order must be 1..=10, got {order}"
        )));
    }
    if !(delay.is_finite() && delay >= 0.0) {
        return Err(ModelError::BadParameter(format!(
            "delay must be finite and >= 0, got {delay}"
        )));
    }
    if delay == 0.0 {
        return Tf::new(&[1.0], &[1.0], Domain::Continuous);
    }
    let n = order;
    let mut c = vec![1.0; n + 1];
    for k in 1..=n {
        c[k] = c[k - 1] * (n - k + 1) as f64 / (k * (2 * n - k + 1)) as f64 * delay;
    }
    // Descending powers: coefficient of s^k sits at index n − k.
    let lead = c[n];
    let den: Vec<f64> = (0..=n).rev().map(|k| c[k] / lead).collect();
    let num: Vec<f64> = (0..=n)
        .rev()
        .map(|k| {
            if k % 2 == 1 {
                -c[k] / lead
            } else {
                c[k] / lead
            }
        })
        .collect();
    Tf::new(&num, &den, Domain::Continuous)
}
