//! End-to-end tests of the `tiller` binary: golden JSON for every command on the case
//! files, and one test per kind of bad input (exit status 2, one line naming file, key and
//! index). Regenerate the golden files with `UPDATE_GOLDEN=1 cargo test -p tiller-cli`
//! after checking the new values by hand.

mod bad_input;
mod check;
mod common;
mod daq;
mod device;
mod export;
mod firmware;
mod freq;
mod golden;
mod hil;
mod ident;
mod open_loop;
mod sigma;
mod simulate;
mod streaming;
mod tune;
