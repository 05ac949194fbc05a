//! The CLI's error: a one-line message and the exit status it maps to.

use std::fmt;
use tiller::{ModelError, RiccatiError};

/// Exit status classes: 2 for bad input (files, keys, options), 1 for numerical failure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The input is malformed, inconsistent or asks for something undefined.
    Input,
    /// The computation failed on valid input.
    Numerical,
}

/// A one-line error naming the file and key where it applies.
#[derive(Debug, Clone, PartialEq)]
pub struct CliError {
    /// Input or numerical.
    pub kind: Kind,
    /// The whole message, file and key included.
    pub msg: String,
}

impl CliError {
    /// Bad input at `key` of `file`.
    pub fn input(file: &str, key: &str, msg: impl fmt::Display) -> Self {
        let msg = if key.is_empty() {
            format!("{file}: {msg}")
        } else {
            format!("{file}: {key}: {msg}")
        };
        CliError {
            kind: Kind::Input,
            msg,
        }
    }

    /// Bad input not tied to a file (a command-line option).
    pub fn usage(msg: impl fmt::Display) -> Self {
        CliError {
            kind: Kind::Input,
            msg: msg.to_string(),
        }
    }

    /// A numerical failure on valid input (exit 1).
    pub fn numerical(msg: impl fmt::Display) -> Self {
        CliError {
            kind: Kind::Numerical,
            msg: msg.to_string(),
        }
    }

    /// A library error in the context of `file` and `key`; its class decides the exit status.
    pub fn model(file: &str, key: &str, e: ModelError) -> Self {
        let kind = match e {
            ModelError::Singular(_) | ModelError::Numerical(_) => Kind::Numerical,
            _ => Kind::Input,
        };
        let mut out = CliError::input(file, key, e);
        out.kind = kind;
        out
    }

    /// A Riccati/design error: malformed weights and unsupported requests are bad input
    /// (exit 2); a problem without a stabilising solution is a numerical failure (exit 1).
    pub fn riccati(file: &str, key: &str, e: RiccatiError) -> Self {
        let kind = if e.is_input_error() {
            Kind::Input
        } else {
            Kind::Numerical
        };
        let mut out = CliError::input(file, key, e);
        out.kind = kind;
        out
    }

    /// The process exit status.
    pub fn exit_code(&self) -> i32 {
        match self.kind {
            Kind::Input => 2,
            Kind::Numerical => 1,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.msg)
    }
}

impl std::error::Error for CliError {}
