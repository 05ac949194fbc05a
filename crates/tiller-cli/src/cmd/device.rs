//! `tiller device FILE --port PATH [--baud N] [--type f64|f32]`: the device emulator. The
//! file's designed controller (the same tiller-core runtime `simulate` runs) behind a
//! serial port, answering as firmware would (docs/protocol.md): HELLO resets it and is
//! answered with its format, sizes and sample time; each MEASURE steps it once. It serves
//! sessions until the port hangs up, then exits 0. Parse → `tiller_hil::Device` → report.

use super::Output;
use super::design::design_doc;
use super::hil::port_error;
use super::simulate::Precision;
use crate::error::CliError;
use crate::file::Doc;
use serde_json::json;
use std::path::Path;
use std::time::Duration;
use tiller_core::frame::Format;
use tiller_hil::{Device, DeviceExit, SerialLink};

/// How long a silent port is waited on before SIGTERM is checked and the wait starts
/// again (no timeout: a device waits for its host).
pub(crate) const IDLE: Duration = Duration::from_millis(250);

/// Runs the command.
pub fn run(path: &Path, port: &str, baud: u32, precision: Precision) -> Result<Output, CliError> {
    let doc = Doc::load(path)?;
    let mut designed = design_doc(&doc)?;
    let ts = designed.model.ts().ok_or_else(|| {
        doc.err(
            "model",
            "the device runs a discrete controller: give the model a ts, or discretize it",
        )
    })?;
    let kind = designed.kind;
    let not_a_controller = || {
        doc.err(
            "design.kind",
            format!("a \"{kind}\" design is not a controller a device can run"),
        )
    };
    // The controller first: a file that has none is refused before the port is touched.
    let (rt64, rt32) = match precision {
        Precision::F64 => (
            Some(designed.runtime.take().ok_or_else(not_a_controller)?.0),
            None,
        ),
        Precision::F32 => (
            None,
            Some(designed.runtime32.take().ok_or_else(not_a_controller)?),
        ),
    };
    let link = SerialLink::open(port, baud).map_err(|e| port_error(port, e))?;
    let (exit, steps) = match (rt64, rt32) {
        (Some(rt), _) => serve(Device::new(rt, Format::F64, ts), link, port)?,
        (None, Some(rt)) => serve(Device::new(rt, Format::F32, ts), link, port)?,
        (None, None) => return Err(not_a_controller()),
    };
    let json = json!({
        "port": port,
        "kind": kind,
        "type": match precision { Precision::F64 => "f64", Precision::F32 => "f32" },
        "steps": steps,
        "exit": match exit { DeviceExit::Closed => "closed", DeviceExit::Idle => "terminated" },
    });
    let text = format!(
        "{}: served the {kind} controller on {port}: {steps} samples, then {}\n",
        doc.file,
        match exit {
            DeviceExit::Closed => "the port closed",
            DeviceExit::Idle => "SIGTERM",
        }
    );
    Ok(Output { json, text })
}

fn serve<R: tiller_core::Real, C: tiller_core::Controller<R>>(
    mut dev: Device<R, C>,
    mut link: SerialLink,
    port: &str,
) -> Result<(DeviceExit, u64), CliError> {
    let term = tiller_hil::sigterm_flag();
    loop {
        match dev.serve(&mut link, IDLE) {
            Ok(DeviceExit::Idle) if term.load(std::sync::atomic::Ordering::SeqCst) => {
                return Ok((DeviceExit::Idle, dev.steps()));
            }
            Ok(DeviceExit::Idle) => continue,
            Ok(exit) => return Ok((exit, dev.steps())),
            Err(e) => return Err(port_error(port, e)),
        }
    }
}
