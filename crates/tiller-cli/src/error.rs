//! The CLI's error: a one-line message and the exit status it maps to.

use std::fmt;
use tiller::export::ExportError;
use tiller::{DesignError, IdentError, ModelError, RiccatiError, SimError};

/// Exit status classes: 2 for bad input (files, keys, options), 1 for numerical failure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The input is malformed, inconsistent or asks for something undefined.
    Input,
    /// The computation failed on valid input, or a run was aborted by a link fault.
    Numerical,
    /// The user stopped a run (SIGINT): exit 130, as a shell reports it.
    Interrupted,
}

/// A one-line error naming the file and key where it applies.
#[derive(Debug, Clone, PartialEq)]
pub struct CliError {
    /// Input or numerical.
    pub kind: Kind,
    /// The whole message, file and key included.
    pub msg: String,
    /// What a run did before it stopped (its JSON and its text), printed on stdout as a
    /// successful run's would be: a failed HIL run still reports its samples.
    pub report: Option<Box<(serde_json::Value, String)>>,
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
            report: None,
        }
    }

    /// Bad input not tied to a file (a command-line option).
    pub fn usage(msg: impl fmt::Display) -> Self {
        CliError {
            kind: Kind::Input,
            msg: msg.to_string(),
            report: None,
        }
    }

    /// A numerical failure on valid input (exit 1).
    pub fn numerical(msg: impl fmt::Display) -> Self {
        CliError {
            kind: Kind::Numerical,
            msg: msg.to_string(),
            report: None,
        }
    }

    /// A library error in the context of `file` and `key`. Its class decides the exit
    /// status: bad input (a malformed or inconsistent request) exits 2, a numerical
    /// failure on valid input (no stabilising solution, a diverging run) exits 1. This
    /// is the one place library errors become exit statuses.
    pub fn at(file: &str, key: &str, e: impl LibraryError) -> Self {
        let kind = if e.is_input_error() {
            Kind::Input
        } else {
            Kind::Numerical
        };
        let mut out = CliError::input(file, key, &e);
        out.kind = kind;
        out
    }

    /// The same error of another class.
    pub fn kind(mut self, kind: Kind) -> Self {
        self.kind = kind;
        self
    }

    /// The error with the report of what was done before it (`json`, `text`).
    pub fn with_report(mut self, json: serde_json::Value, text: String) -> Self {
        self.report = Some(Box::new((json, text)));
        self
    }

    /// The process exit status.
    pub fn exit_code(&self) -> i32 {
        match self.kind {
            Kind::Input => 2,
            Kind::Numerical => 1,
            Kind::Interrupted => 130,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.msg)
    }
}

impl std::error::Error for CliError {}

/// A library error and its class (see [`CliError::at`]).
pub trait LibraryError: fmt::Display {
    /// Bad input rather than a numerical failure.
    fn is_input_error(&self) -> bool;
}

impl LibraryError for ModelError {
    fn is_input_error(&self) -> bool {
        ModelError::is_input_error(self)
    }
}

impl LibraryError for RiccatiError {
    fn is_input_error(&self) -> bool {
        RiccatiError::is_input_error(self)
    }
}

impl LibraryError for SimError {
    fn is_input_error(&self) -> bool {
        SimError::is_input_error(self)
    }
}

impl LibraryError for DesignError {
    fn is_input_error(&self) -> bool {
        DesignError::is_input_error(self)
    }
}

impl LibraryError for IdentError {
    fn is_input_error(&self) -> bool {
        IdentError::is_input_error(self)
    }
}

impl LibraryError for ExportError {
    fn is_input_error(&self) -> bool {
        ExportError::is_input_error(self)
    }
}
