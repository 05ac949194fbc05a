//! The DAQ setup, both ends. `tiller run FILE --port PATH`: the real-time loop, the
//! file's controller on the PC at Ts against a DAQ board behind the port (always paced).
//! `tiller device FILE --role daq --port PATH`: the board emulator, the file's plant and
//! `[simulation]` scenario behind the port, one plant step per CONTROL. With a lossless
//! link the run's log equals `simulate --csv` bit for bit. Parse → `tiller_hil::run_daq`
//! / `tiller_hil::DaqBoard` run by `tiller::sim::simulate` → report.

use super::Output;
use super::design::{Designed, design_doc};
use super::hil::{HilArgs, jitter_json, link_json, link_text, port_error};
use super::simulate::{Paths, Precision, plant_of};
use crate::error::{CliError, Kind};
use crate::file::simulation::{self, ClosedLoopRun};
use crate::file::{Doc, daq};
use serde_json::json;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Duration;
use tiller::lti::Short;
use tiller::sim::Feedback;
use tiller_core::Controller;
use tiller_core::frame::Format;
use tiller_hil::{
    DaqBoard, DaqConfig, DaqHost, DaqLog, DaqRow, SerialLink, SessionEnd, StopReason, run_daq,
};

/// The file's design and its closed-loop scenario (`--samples` applied): what both ends
/// run.
fn load(
    doc: &Doc,
    samples: Option<usize>,
    role: &str,
) -> Result<(Designed, ClosedLoopRun, f64), CliError> {
    let designed = design_doc(doc)?;
    let ts = designed.model.ts().ok_or_else(|| {
        doc.err(
            "model",
            format!("the {role} runs a discrete loop: give the model a ts, or discretize it"),
        )
    })?;
    let kind = designed.kind;
    let Some((rt, feedback)) = designed.runtime.as_ref() else {
        return Err(doc.err(
            "design.kind",
            format!("a \"{kind}\" design is not a controller the {role} runs"),
        ));
    };
    let mut run = simulation::closed_loop(
        doc,
        &designed.spec,
        &designed.model,
        rt.n_references(),
        *feedback,
    )?;
    if let Some(n) = samples {
        if n == 0 {
            return Err(CliError::usage("--samples: must be at least 1"));
        }
        run.scenario.n_steps = run.scenario.n_steps.min(n);
    }
    Ok((designed, run, ts))
}

/// `x_` when the controller reads the state, else `y_`: `simulate --csv`'s names.
fn measured(feedback: Feedback) -> &'static str {
    match feedback {
        Feedback::Output => "y_",
        Feedback::State | Feedback::LeadingStates(_) => "x_",
    }
}

/// `tiller run`: the real-time DAQ loop (see the module docs).
pub fn run_loop(a: &HilArgs) -> Result<Output, CliError> {
    let baud = a.link.baud;
    let refused = |e: CliError| match e.report {
        Some(_) => e,
        None => {
            let json = link_json(0, "refused", None, Duration::ZERO, baud);
            e.with_report(json, String::new())
        }
    };
    let opts = a.link.session().map_err(refused)?;
    let doc = Doc::load(a.file).map_err(refused)?;
    run_loop_doc(&doc, a, opts).map_err(refused)
}

fn run_loop_doc(doc: &Doc, a: &HilArgs, opts: tiller_hil::HilOptions) -> Result<Output, CliError> {
    let mut paths = Paths::new(a.log, None);
    paths.csv_option = "--log";
    paths.check(a.file)?;
    let (mut designed, run, ts) = load(doc, a.samples, "DAQ loop")?;
    let (mut rt, feedback) = designed.runtime.take().expect("checked by load");
    let (ny, nr, nu) = (rt.n_measurements(), rt.n_references(), rt.n_controls());
    let spec = daq::parse(doc, ny, nu)?;
    let mut log = match a.log {
        None => None,
        Some(p) => {
            let f = std::fs::File::create(p)
                .map_err(|e| CliError::usage(format!("--log {}: {e}", p.display())))?;
            let w = DaqLog::new(
                f,
                (nr, ny, nu),
                measured(feedback),
                spec.calibration.clone(),
            )
            .map_err(|e| CliError::usage(format!("--log {}: {e}", p.display())))?;
            Some(w)
        }
    };
    let link = SerialLink::open(a.port, a.link.baud).map_err(|e| port_error(a.port, e))?;
    let flag = tiller_hil::sigint_flag();
    let mut host = DaqHost::connect(link, (ny, nu), ts, opts)
        .map_err(|e| CliError::usage(format!("{}: {e}", a.port)))?;
    let cfg = DaqConfig {
        ts,
        n_steps: run.scenario.n_steps,
        refs: run.scenario.refs.clone(),
        limits: run.scenario.limits.clone(),
        u_min: spec.u_min.clone(),
        u_max: spec.u_max.clone(),
        u_safe: spec.u_safe.clone(),
    };
    let out = run_daq(&mut host, &mut rt, &cfg, flag, &mut |row: DaqRow| {
        if let Some(w) = log.as_mut() {
            w.row(&row);
        }
    });
    if let (Some(w), Some(p)) = (log, a.log) {
        w.finish()
            .map_err(|e| CliError::usage(format!("--log {}: {e}", p.display())))?;
    }
    let stats = host.stats().clone();
    let mut json = link_json(
        out.samples,
        out.stop.map_or("completed", StopReason::name),
        Some(&stats),
        out.elapsed,
        a.link.baud,
    );
    json["deadline_misses"] = json!(out.deadline_misses);
    json["jitter_us"] = jitter_json(&out.lateness_us);
    json["port"] = json!(a.port);
    json["baud"] = json!(a.link.baud);
    json["ts"] = json!(ts);
    json["kind"] = json!(designed.kind);
    json["type"] = json!(match host.format() {
        Format::F32 => "f32",
        Format::F64 => "f64",
    });
    json["u_safe"] = json!(spec.u_safe);
    let mut text = format!(
        "{}: real-time DAQ loop on {} ({} controller on the PC, Ts = {} s, {} board): {} samples, {}\n",
        doc.file,
        a.port,
        designed.kind,
        Short(ts),
        json["type"].as_str().unwrap_or(""),
        out.samples,
        out.stop.map_or("completed", StopReason::name)
    );
    let _ = writeln!(
        text,
        "deadline misses {}, wake-up jitter p99 {:.0} µs, max {:.0} µs",
        out.deadline_misses,
        json["jitter_us"]["p99"].as_f64().unwrap_or(0.0),
        json["jitter_us"]["max"].as_f64().unwrap_or(0.0)
    );
    link_text(&mut text, &json);
    if let Some(p) = a.log {
        let _ = writeln!(text, "wrote {}", p.display());
    }
    let Some(reason) = out.stop else {
        return Ok(Output { json, text });
    };
    let _ = writeln!(
        text,
        "the safe output {:?} was sent with k = {}",
        spec.u_safe, out.samples
    );
    let why = match reason {
        StopReason::DeviceClosed => "the board closed the link".to_string(),
        StopReason::Timeout => format!(
            "no MEASURE after {} tries of {} ms each",
            opts.retries + 1,
            opts.timeout.as_millis()
        ),
        StopReason::NanControl => "the controller's output is NaN or Inf".to_string(),
        StopReason::Interrupted => "interrupted".to_string(),
    };
    let e = CliError::numerical(format!(
        "{}: the DAQ run stopped at sample k = {} (t = {}): {why}; the safe output was sent{}",
        doc.file,
        out.samples,
        Short(out.samples as f64 * ts),
        match a.log {
            Some(p) => format!(
                "; the {} samples before it are in {}",
                out.samples,
                p.display()
            ),
            None => String::new(),
        }
    ));
    let kind = match reason {
        StopReason::Interrupted => Kind::Interrupted,
        _ => Kind::Numerical,
    };
    Err(e.kind(kind).with_report(json, text))
}

/// What `tiller device --role daq` was asked.
pub struct BoardArgs<'a> {
    /// The experiment file.
    pub file: &'a Path,
    /// The serial port.
    pub port: &'a str,
    /// Baud rate.
    pub baud: u32,
    /// The wire's number format.
    pub precision: Precision,
    /// `--log`: every CONTROL applied.
    pub log: Option<&'a Path>,
    /// `--samples`.
    pub samples: Option<usize>,
}

/// `tiller device --role daq`: the board emulator (see the module docs). Serves sessions
/// until the port hangs up.
pub fn serve_board(a: &BoardArgs) -> Result<Output, CliError> {
    let doc = Doc::load(a.file)?;
    let (designed, run, ts) = load(&doc, a.samples, "DAQ board")?;
    let rt = &designed.runtime.as_ref().expect("checked by load").0;
    let dims = (rt.n_measurements(), rt.n_references(), rt.n_controls());
    let format = match a.precision {
        Precision::F64 => Format::F64,
        Precision::F32 => Format::F32,
    };
    let log = match a.log {
        None => None,
        Some(p) => Some(
            std::fs::File::create(p)
                .map_err(|e| CliError::usage(format!("--log {}: {e}", p.display())))?,
        ),
    };
    let link = SerialLink::open(a.port, a.baud).map_err(|e| port_error(a.port, e))?;
    let mut board = DaqBoard::new(link, format, dims, ts, super::device::IDLE);
    if let (Some(f), Some(p)) = (log, a.log) {
        board
            .log_to(Box::new(f))
            .map_err(|e| CliError::usage(format!("--log {}: {e}", p.display())))?;
    }
    let plant = plant_of(&designed.spec, &designed.model, run.ts, run.integrator);
    let term = tiller_hil::sigterm_flag();
    board.stop_on(term);
    let exit = loop {
        tiller::sim::simulate(&plant, &mut board, &run.scenario, &mut ())
            .map_err(|e| CliError::at(&doc.file, "simulation", e))?;
        match board.next_session() {
            Some(SessionEnd::Closed) => break "closed",
            Some(SessionEnd::Idle) if term.load(std::sync::atomic::Ordering::SeqCst) => {
                break "terminated";
            }
            _ => {}
        }
    };
    let sessions = board.sessions();
    let json = json!({
        "port": a.port,
        "role": "daq",
        "type": match a.precision { Precision::F64 => "f64", Precision::F32 => "f32" },
        "sessions": sessions,
        "controls_applied": board.applied(),
        "exit": exit,
    });
    let text = format!(
        "{}: the DAQ board emulator on {}: sessions {sessions}, controls applied {}, then {}\n",
        doc.file,
        a.port,
        board.applied(),
        if exit == "closed" {
            "the port closed"
        } else {
            "SIGTERM"
        }
    );
    Ok(Output { json, text })
}
