//! Linear time-invariant models: state space ([`StateSpace`]), SISO transfer functions
//! ([`Tf`]) and transfer matrices ([`TfMatrix`]), conversions between them, minimal
//! realisation and interconnection; input and output delays as model attributes
//! (MATLAB's `InputDelay`/`OutputDelay`), turned into states by [`absorb_delay`].
//!
//! Every model carries its [`Domain`]; every operation that combines two models checks
//! that the domains agree (two discrete models must have the same sample time).

mod convert;
mod delay;
mod interconnect;
mod poly;
mod statespace;
mod tf;
mod zeros;

pub use convert::{MINREAL_TOL, minreal, ss2tf, tf2ss, tfm2ss};
pub use delay::{absorb_delay, absorb_io_delay, columns_with_io_delay, sum_columns};
pub use interconnect::{FeedbackSign, append, feedback, parallel, series};
pub use poly::Poly;
pub use statespace::{Short, StateSpace, fmt_complex};
pub use tf::{Tf, TfMatrix};

use crate::error::{ModelError, Result};
use core::fmt;

/// Time domain of a model: continuous time, or discrete time with a sample time in seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Domain {
    /// Continuous time (Laplace variable s).
    Continuous,
    /// Discrete time with sample time `Ts` seconds (z-transform variable z).
    Discrete(f64),
}

/// Relative tolerance under which two sample times count as equal.
pub const TS_RTOL: f64 = 1e-9;

/// A usable sample time: positive, finite and a normal number (a subnormal Ts such as
/// 1e-320 has lost its precision and makes 1/Ts infinite).
pub fn valid_ts(ts: f64) -> bool {
    ts.is_normal() && ts > 0.0
}

/// True when two sample times are equal to [`TS_RTOL`] relative: the one comparison of
/// sample times across tiller (model interconnections, runtimes, CLI checks).
pub fn same_ts(a: f64, b: f64) -> bool {
    (a - b).abs() <= TS_RTOL * a.abs().max(b.abs())
}

impl Domain {
    /// A discrete domain; errors unless `ts` is a valid sample time ([`valid_ts`]).
    pub fn discrete(ts: f64) -> Result<Self> {
        if valid_ts(ts) {
            Ok(Domain::Discrete(ts))
        } else {
            Err(ModelError::BadSampleTime(ts))
        }
    }

    /// The sample time, `None` for continuous time.
    pub fn ts(&self) -> Option<f64> {
        match *self {
            Domain::Continuous => None,
            Domain::Discrete(ts) => Some(ts),
        }
    }

    /// True for discrete time.
    pub fn is_discrete(&self) -> bool {
        matches!(self, Domain::Discrete(_))
    }

    /// Checks that the sample time of a discrete domain is valid.
    pub fn validate(&self) -> Result<()> {
        match *self {
            Domain::Continuous => Ok(()),
            Domain::Discrete(ts) => Domain::discrete(ts).map(|_| ()),
        }
    }

    /// Errors unless both domains are continuous, or both discrete with the same `Ts`.
    pub fn check_same(&self, other: &Domain) -> Result<()> {
        let same = match (*self, *other) {
            (Domain::Continuous, Domain::Continuous) => true,
            (Domain::Discrete(a), Domain::Discrete(b)) => same_ts(a, b),
            _ => false,
        };
        if same {
            Ok(())
        } else {
            Err(ModelError::DomainMismatch {
                left: self.to_string(),
                right: other.to_string(),
            })
        }
    }

    /// Whether a pole `z` is asymptotically stable in this domain
    /// (Re z < 0, or |z| < 1).
    pub fn is_stable_pole(&self, z: crate::c64) -> bool {
        match self {
            Domain::Continuous => z.re < 0.0,
            Domain::Discrete(_) => z.norm() < 1.0,
        }
    }

    /// The point where the DC gain is evaluated: s = 0 or z = 1.
    pub fn dc_point(&self) -> crate::c64 {
        match self {
            Domain::Continuous => crate::c64::new(0.0, 0.0),
            Domain::Discrete(_) => crate::c64::new(1.0, 0.0),
        }
    }

    /// `"s"` or `"z"`.
    pub fn var(&self) -> &'static str {
        match self {
            Domain::Continuous => "s",
            Domain::Discrete(_) => "z",
        }
    }
}

impl fmt::Display for Domain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Domain::Continuous => write!(f, "continuous"),
            Domain::Discrete(ts) => write!(f, "discrete (Ts = {})", Short(*ts)),
        }
    }
}

/// Natural frequency (rad/s) and damping ratio of a pole, as MATLAB's `damp`: a discrete
/// pole z is first mapped to s = ln(z)/Ts.
///
/// ```
/// use tiller::{c64, lti::{damp, Domain}};
/// let (wn, zeta) = damp(c64::new(-1.0, 1.0), Domain::Continuous);
/// assert!((wn - 2f64.sqrt()).abs() < 1e-15 && (zeta - 0.5f64.sqrt()).abs() < 1e-15);
/// ```
pub fn damp(pole: crate::c64, domain: Domain) -> (f64, f64) {
    let s = match domain {
        Domain::Continuous => pole,
        Domain::Discrete(ts) => pole.ln() / ts,
    };
    let wn = s.norm();
    let zeta = if wn == 0.0 {
        -1.0f64.copysign(s.re)
    } else {
        -s.re / wn
    };
    (wn, zeta)
}
