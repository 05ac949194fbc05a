//! Series, parallel, feedback and append connections of state-space models.
//! Each checks that the domains agree and the dimensions fit, and carries the models'
//! input and output delays where they stay input and output delays; where a delay would
//! end up inside the connection (MATLAB's internal delays) it is an error that says so.

use super::StateSpace;
use crate::error::{ModelError, Result};
use crate::linalg::{self, blkdiag, block2, hcat, vcat};
use faer::Mat;

fn concat(a: &[String], b: &[String]) -> Vec<String> {
    a.iter().chain(b).cloned().collect()
}

fn dims(what: &str, got: usize, want: usize) -> Result<()> {
    if got != want {
        return Err(ModelError::BadParameter(format!(
            "{what}: {got} does not match {want}"
        )));
    }
    Ok(())
}

/// `series(s1, s2)`: the output of `s1` drives `s2` (y = s2 · s1 · u, MATLAB's
/// `series(sys1, sys2)`). States are those of `s1` followed by those of `s2`.
///
/// ```
/// use tiller::lti::{series, tf2ss, Domain, Tf};
/// let g1 = tf2ss(&Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous).unwrap()).unwrap();
/// let g2 = tf2ss(&Tf::new(&[2.0], &[1.0, 3.0], Domain::Continuous).unwrap()).unwrap();
/// let g = series(&g1, &g2).unwrap();
/// assert!((g.dcgain().unwrap()[(0, 0)] - 2.0 / 3.0).abs() < 1e-14);
/// ```
pub fn series(s1: &StateSpace, s2: &StateSpace) -> Result<StateSpace> {
    s1.domain().check_same(&s2.domain())?;
    dims(
        "series: inputs of the second model vs outputs of the first",
        s2.m(),
        s1.p(),
    )?;
    let a = block2(
        s1.a(),
        Mat::zeros(s1.n(), s2.n()).as_ref(),
        (s2.b() * s1.c()).as_ref(),
        s2.a(),
    );
    let b = vcat(s1.b(), (s2.b() * s1.d()).as_ref());
    let c = hcat((s2.d() * s1.c()).as_ref(), s2.c());
    let d = s2.d() * s1.d();
    // A delay between the two commutes with s1 when it is the same on every channel: it
    // then joins s1's input delays.
    let inner: Vec<f64> = (0..s1.p())
        .map(|j| s1.output_delay()[j] + s2.input_delay()[j])
        .collect();
    let tau = inner.first().copied().unwrap_or(0.0);
    if inner.iter().any(|&t| t != tau) {
        return Err(ModelError::DelayNotRepresentable {
            what: "series",
            why: format!(
                "the delays between the two models differ by channel ({inner:?}): they would be internal delays (absorb_delay or pade them first)"
            ),
        });
    }
    let mut out = StateSpace::new(a, b, c, d, s1.domain())?;
    out.set_names_unchecked(
        concat(s1.state_names(), s2.state_names()),
        s1.input_names().to_vec(),
        s2.output_names().to_vec(),
    );
    out.with_delays(
        Some(s1.input_delay().iter().map(|t| t + tau).collect()),
        Some(s2.output_delay().to_vec()),
    )
}

/// `parallel(s1, s2)`: the same input drives both, outputs add (y = (s1 + s2) u).
pub fn parallel(s1: &StateSpace, s2: &StateSpace) -> Result<StateSpace> {
    s1.domain().check_same(&s2.domain())?;
    dims("parallel: input counts", s2.m(), s1.m())?;
    dims("parallel: output counts", s2.p(), s1.p())?;
    let a = blkdiag(s1.a(), s2.a());
    let b = vcat(s1.b(), s2.b());
    let c = hcat(s1.c(), s2.c());
    let d = s1.d() + s2.d();
    if s1.input_delay() != s2.input_delay() || s1.output_delay() != s2.output_delay() {
        return Err(ModelError::DelayNotRepresentable {
            what: "parallel",
            why: "the two models' input or output delays differ: the sum would need internal delays (absorb_delay or pade them first)".into(),
        });
    }
    let mut out = StateSpace::new(a, b, c, d, s1.domain())?;
    out.set_names_unchecked(
        concat(s1.state_names(), s2.state_names()),
        s1.input_names().to_vec(),
        s1.output_names().to_vec(),
    );
    Ok(out.keep_delays_of(s1))
}

/// Sign of the feedback connection.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FeedbackSign {
    /// u₁ = r − y₂ (MATLAB's default).
    Negative,
    /// u₁ = r + y₂.
    Positive,
}

/// `feedback(s1, s2, sign)`: `s1` in the forward path, `s2` in the feedback path,
/// u₁ = r ± y₂, u₂ = y₁, output y₁. Direct feedthrough in both is allowed; an algebraic
/// loop with I ∓ D₁D₂ singular is an error.
///
/// ```
/// use tiller::lti::{feedback, tf2ss, Domain, FeedbackSign, Tf};
/// let g = tf2ss(&Tf::new(&[1.0], &[1.0, 0.0], Domain::Continuous).unwrap()).unwrap();
/// let h = tiller::lti::StateSpace::gain(tiller::linalg::diag(&[1.0]), Domain::Continuous).unwrap();
/// let t = feedback(&g, &h, FeedbackSign::Negative).unwrap(); // 1/(s + 1)
/// assert!((t.poles().unwrap()[0].re + 1.0).abs() < 1e-14);
/// ```
pub fn feedback(s1: &StateSpace, s2: &StateSpace, sign: FeedbackSign) -> Result<StateSpace> {
    s1.domain().check_same(&s2.domain())?;
    if s1.has_delay() || s2.has_delay() {
        let fix = if s1.domain().is_discrete() {
            "absorb_delay turns a discrete delay into states"
        } else {
            "approximate a continuous delay by pade, or sample the loop first"
        };
        return Err(ModelError::DelayNotRepresentable {
            what: "feedback",
            why: format!("a delay inside a feedback loop is not an input or output delay ({fix})"),
        });
    }
    dims(
        "feedback: inputs of the feedback path vs outputs of the forward path",
        s2.m(),
        s1.p(),
    )?;
    dims(
        "feedback: outputs of the feedback path vs inputs of the forward path",
        s2.p(),
        s1.m(),
    )?;
    let sg = match sign {
        FeedbackSign::Negative => -1.0,
        FeedbackSign::Positive => 1.0,
    };
    let (p1, m1) = (s1.p(), s1.m());
    // y1 = F (C1 x1 + σ D1 C2 x2 + D1 r), F = (I − σ D1 D2)⁻¹.
    let e = Mat::<f64>::identity(p1, p1) - linalg::scale(sg, (s1.d() * s2.d()).as_ref());
    let f = linalg::inv(
        e.as_ref(),
        "the algebraic loop I - sign*D1*D2 of the feedback",
    )?;
    let fc1 = &f * s1.c();
    let fd1 = &f * s1.d();
    let fd1c2 = &fd1 * s2.c();
    let a11 = s1.a() + linalg::scale(sg, (s1.b() * s2.d() * &fc1).as_ref());
    let a12 = linalg::scale(sg, (s1.b() * (s2.c() + s2.d() * &fd1c2)).as_ref());
    let a21 = s2.b() * &fc1;
    let a22 = s2.a() + linalg::scale(sg, (s2.b() * &fd1c2).as_ref());
    let a = block2(a11.as_ref(), a12.as_ref(), a21.as_ref(), a22.as_ref());
    let b1 = s1.b() * (Mat::<f64>::identity(m1, m1) + linalg::scale(sg, (s2.d() * &fd1).as_ref()));
    let b = vcat(b1.as_ref(), (s2.b() * &fd1).as_ref());
    let c = hcat(fc1.as_ref(), linalg::scale(sg, fd1c2.as_ref()).as_ref());
    let mut out = StateSpace::new(a, b, c, fd1, s1.domain())?;
    out.set_names_unchecked(
        concat(s1.state_names(), s2.state_names()),
        s1.input_names().to_vec(),
        s1.output_names().to_vec(),
    );
    Ok(out)
}

/// `append(s1, s2)`: the two models side by side with their inputs and outputs stacked.
pub fn append(s1: &StateSpace, s2: &StateSpace) -> Result<StateSpace> {
    s1.domain().check_same(&s2.domain())?;
    let mut out = StateSpace::new(
        blkdiag(s1.a(), s2.a()),
        blkdiag(s1.b(), s2.b()),
        blkdiag(s1.c(), s2.c()),
        blkdiag(s1.d(), s2.d()),
        s1.domain(),
    )?;
    out.set_names_unchecked(
        concat(s1.state_names(), s2.state_names()),
        concat(s1.input_names(), s2.input_names()),
        concat(s1.output_names(), s2.output_names()),
    );
    out.with_delays(
        Some([s1.input_delay(), s2.input_delay()].concat()),
        Some([s1.output_delay(), s2.output_delay()].concat()),
    )
}
