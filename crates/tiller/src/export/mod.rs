//! Source code of a designed controller for firmware: a self-contained C99 header and
//! source (no allocation, no library calls) and a Rust module over tiller-core, each with
//! the runtime's own numbers as constants (`tiller export`).
//!
//! The generated step performs the operations of the tiller-core runtime in the same
//! order (the same partial sums of the products, the same flushing of subnormal states),
//! with the constants the runtime holds after loading the design (already rounded to
//! f32 for an f32 export) printed with enough digits to round-trip: 17 significant
//! digits for f64, 9 for f32. Compiled without floating-point contraction
//! (`-ffp-contract=off`, so no fused multiply-add replaces a product and a sum), its
//! controls equal the runtime's bit for bit, and so `tiller simulate --type T`'s.
//!
//! ```
//! use tiller::design::{dlqr, Runtime};
//! use tiller::export::{c_source, rust_source};
//! use tiller::linalg::diag;
//! let one = diag(&[1.0]);
//! let lq = dlqr(diag(&[1.1]).as_ref(), one.as_ref(), one.as_ref(), one.as_ref()).unwrap();
//! let rt: Runtime<f32> = Runtime::from(lq.runtime_in::<f32>());
//! let c = c_source(&rt, 0.1, None).unwrap();
//! assert!(c.header.contains("#define TILLER_NU 1"));
//! assert!(c.source.contains("void tiller_step(tiller_ctrl_t *c"));
//! let rs = rust_source(&rt, 0.1).unwrap();
//! assert!(rs.contains("tiller_core::StateFeedbackBuf"));
//! ```

mod c;
mod rust;

pub use c::{CSource, c_source};
pub use rust::rust_source;

use crate::design::Runtime;
use thiserror::Error;
use tiller_core::{Controller, Real};

/// Why a controller cannot be exported.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ExportError {
    /// The prefix is not a C identifier.
    #[error(
        "prefix \"{0}\" is not a C identifier (letters, digits and _, not starting with a digit)"
    )]
    Prefix(String),
    /// A constant is NaN or infinite.
    #[error("the {kind} controller's constant {index} of {block} is {value}: not exportable")]
    NotFinite {
        /// The controller kind.
        kind: &'static str,
        /// The block.
        block: &'static str,
        /// Its index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The sample time is not a positive number.
    #[error("the sample time {0} s is not a positive number")]
    SampleTime(f64),
}

impl ExportError {
    /// Every export error is a problem of the request (exit 2 in the CLI).
    pub fn is_input_error(&self) -> bool {
        true
    }
}

/// A number type code can be generated for: f32 or f64.
pub trait ExportReal: Real {
    /// The C type.
    const C_TYPE: &'static str;
    /// The Rust type.
    const RUST_TYPE: &'static str;
    /// A literal that converts back to exactly this value: in C 17 significant digits
    /// for f64 (`%.17g`), 9 with an `f` suffix for f32 (`%.9g`); in Rust (`rust`) the
    /// shortest digits that round-trip, with the type's suffix.
    fn literal(self, rust: bool) -> String;
}

impl ExportReal for f64 {
    const C_TYPE: &'static str = "double";
    const RUST_TYPE: &'static str = "f64";
    fn literal(self, rust: bool) -> String {
        if rust {
            format!("{self:?}_f64")
        } else {
            format!("{self:.16e}")
        }
    }
}

impl ExportReal for f32 {
    const C_TYPE: &'static str = "float";
    const RUST_TYPE: &'static str = "f32";
    fn literal(self, rust: bool) -> String {
        if rust {
            format!("{self:?}_f32")
        } else {
            format!("{self:.8e}f")
        }
    }
}

/// A constant block of the runtime: its name and values.
pub(crate) struct Block<'a, R> {
    pub(crate) name: &'static str,
    pub(crate) values: &'a [R],
}

/// What the generators need of a runtime: its kind, sizes and constant blocks.
pub(crate) struct Parts<'a, R> {
    pub(crate) kind: &'static str,
    pub(crate) ny: usize,
    pub(crate) nr: usize,
    pub(crate) nu: usize,
    pub(crate) blocks: Vec<Block<'a, R>>,
}

/// The runtime's kind, sizes and constants, each checked finite.
pub(crate) fn parts<R: ExportReal>(rt: &Runtime<R>, ts: f64) -> Result<Parts<'_, R>, ExportError> {
    if !(ts.is_finite() && ts > 0.0) {
        return Err(ExportError::SampleTime(ts));
    }
    let blocks: Vec<Block<R>> = match rt {
        Runtime::StateFeedback(c) => vec![Block {
            name: "k",
            values: c.gain(),
        }],
        // C_a serves only the output estimate, which a device does not report.
        Runtime::Lqg(c) => vec![Block {
            name: "m",
            values: c.matrix(),
        }],
        Runtime::Dlqti(c) => {
            let [k1, k2, cm] = c.blocks();
            vec![
                Block {
                    name: "k1",
                    values: k1,
                },
                Block {
                    name: "k2",
                    values: k2,
                },
                Block {
                    name: "c",
                    values: cm,
                },
            ]
        }
        Runtime::Pid(c) => vec![Block {
            name: "q",
            values: c.coefficients(),
        }],
        Runtime::Lqi(c) => {
            let ([kx, ki, cm, d], _) = c.blocks();
            vec![
                Block {
                    name: "kx",
                    values: kx,
                },
                Block {
                    name: "ki",
                    values: ki,
                },
                Block {
                    name: "c",
                    values: cm,
                },
                Block {
                    name: "d",
                    values: d,
                },
            ]
        }
    };
    let kind = rt.kind();
    for b in &blocks {
        if let Some((index, v)) = b.values.iter().enumerate().find(|(_, v)| {
            let x = v.to_f64();
            !x.is_finite()
        }) {
            return Err(ExportError::NotFinite {
                kind,
                block: b.name,
                index,
                value: v.to_f64(),
            });
        }
    }
    Ok(Parts {
        kind,
        ny: rt.n_measurements(),
        nr: rt.n_references(),
        nu: rt.n_controls(),
        blocks,
    })
}

/// The values as literals, `per_line` to a line, indented.
pub(crate) fn literals<R: ExportReal>(v: &[R], rust: bool, indent: &str) -> String {
    let per_line = 4;
    v.chunks(per_line)
        .map(|ch| {
            let items: Vec<String> = ch.iter().map(|x| x.literal(rust)).collect();
            format!("{indent}{},", items.join(", "))
        })
        .collect::<Vec<_>>()
        .join("\n")
}
