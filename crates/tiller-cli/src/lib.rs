//! The `tiller` command-line tool as a library: the file format ([`file`]), the
//! subcommands ([`cmd`]) and output formatting ([`output`]). `main.rs` only parses the
//! command line and prints.

pub mod cmd;
pub mod error;
pub mod file;
pub mod output;
