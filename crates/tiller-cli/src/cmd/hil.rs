//! `tiller hil FILE --port PATH [--baud N] [--log PATH.csv] [--realtime] [--samples N]`:
//! lockstep hardware in the loop. The file's plant is simulated here while its controller
//! runs on the device behind the port (firmware, or `tiller device`): each sample sends
//! MEASURE(k, y, r), waits for CONTROL(k, u) and only then advances the plant. The run is
//! `simulate`'s (same scenario, noise, seed, t_final, same engine), so with a lossless
//! link and the same number format its log equals `simulate --csv` bit for bit.
//!
//! Parse → `tiller_hil::HilHost` run by `tiller::sim::simulate` → report (the run's
//! indices and step metrics as `simulate` prints them, and the link's figures).

use super::Output;
use super::design::design_doc;
use super::simulate::{Paths, plant_of, report_closed_loop, run_closed_loop};
use crate::error::{CliError, Kind};
use crate::file::Doc;
use crate::file::simulation;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};
use tiller::lti::Short;
use tiller_core::Controller;
use tiller_core::frame::Format;
use tiller_hil::{
    Clock, HilHost, HilOptions, HilStats, LinkError, Paced, SerialLink, StopReason, quantiles,
};

/// The link options `hil` and `run` share.
#[derive(Clone, Copy, Debug)]
pub struct LinkOptions {
    /// Baud rate (reported against, not enforced).
    pub baud: u32,
    /// `--timeout-ms`.
    pub timeout_ms: u64,
    /// `--retries`.
    pub retries: u32,
    /// `--connect-timeout`, s.
    pub connect_timeout: f64,
}

impl LinkOptions {
    /// The session options, or the option that is out of range.
    pub fn session(&self) -> Result<HilOptions, CliError> {
        if self.timeout_ms == 0 {
            return Err(CliError::usage("--timeout-ms: must be at least 1"));
        }
        if !(self.connect_timeout.is_finite() && self.connect_timeout > 0.0) {
            return Err(CliError::usage(format!(
                "--connect-timeout {}: must be a positive number of seconds",
                self.connect_timeout
            )));
        }
        Ok(HilOptions {
            timeout: Duration::from_millis(self.timeout_ms),
            retries: self.retries,
            connect_timeout: Duration::from_secs_f64(self.connect_timeout.min(86_400.0)),
            ..HilOptions::default()
        })
    }
}

/// What `tiller hil` was asked.
pub struct HilArgs<'a> {
    /// The experiment file.
    pub file: &'a Path,
    /// The serial port.
    pub port: &'a str,
    /// Timeouts, retries, baud.
    pub link: LinkOptions,
    /// `--log`: the CSV written (and flushed) row by row.
    pub log: Option<&'a Path>,
    /// `--realtime`: pace the samples at Ts.
    pub realtime: bool,
    /// `--samples`: stop after this many.
    pub samples: Option<usize>,
}

/// A port that cannot be used: exit 2 with the reason (`PATH: no such port`, `PATH: port
/// busy`, …).
pub fn port_error(port: &str, e: LinkError) -> CliError {
    match e {
        LinkError::NoPort(_) | LinkError::Busy(_) => CliError::usage(e),
        other => CliError::usage(format!("--port {port}: {other}")),
    }
}

/// The link's figures, as every `hil` report (a refusal's too) carries them.
pub fn link_json(
    samples: usize,
    stop: &str,
    stats: Option<&HilStats>,
    elapsed: Duration,
    baud: u32,
) -> Value {
    let empty = HilStats::default();
    let s = stats.unwrap_or(&empty);
    let rtt = s.rtt_summary().map_or(
        Value::Null,
        |[min, median, p99, max]| json!({"min": min, "median": median, "p99": p99, "max": max}),
    );
    let bytes = s.bytes_sent + s.bytes_received;
    let secs = elapsed.as_secs_f64();
    json!({
        "samples": samples,
        "stop_reason": stop,
        "frames_rejected": s.frames_rejected,
        "retries": s.retries,
        "duplicates": s.duplicates,
        "bad_payloads": s.bad_payloads,
        "rtt_us": rtt,
        "throughput": {
            "bytes_per_s": if secs > 0.0 { bytes as f64 / secs } else { 0.0 },
            "baud_bytes_per_s": f64::from(baud) / 10.0,
            "bytes_sent": s.bytes_sent,
            "bytes_received": s.bytes_received,
            // The time a sample's MEASURE and CONTROL take on a line at the baud rate
            // (the lockstep's floor on Ts there), from the bytes of the run.
            "wire_s_per_sample": if samples > 0 && baud > 0 {
                json!(bytes as f64 * 10.0 / f64::from(baud) / samples as f64)
            } else {
                Value::Null
            },
        },
    })
}

/// The link's figures as text.
pub fn link_text(text: &mut String, link: &Value) {
    if let Some(r) = link["rtt_us"].as_object() {
        let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
        let _ = writeln!(
            text,
            "round trip: min {:.0} µs, median {:.0} µs, p99 {:.0} µs, max {:.0} µs",
            f("min"),
            f("median"),
            f("p99"),
            f("max")
        );
    }
    let tp = &link["throughput"];
    let (bps, limit) = (
        tp["bytes_per_s"].as_f64().unwrap_or(0.0),
        tp["baud_bytes_per_s"].as_f64().unwrap_or(0.0),
    );
    let _ = writeln!(
        text,
        "throughput: {bps:.0} B/s both ways together ({} B out, {} B in), {:.1} % of the {limit:.0} B/s the baud rate carries (8N1){}",
        tp["bytes_sent"],
        tp["bytes_received"],
        if limit > 0.0 {
            100.0 * bps / limit
        } else {
            0.0
        },
        if bps > limit {
            ": this link is not held to the baud rate (a pty, or USB)"
        } else {
            ""
        }
    );
    if let Some(w) = tp["wire_s_per_sample"].as_f64() {
        let _ = writeln!(
            text,
            "on a real {limit:.0} B/s line each sample's frames would take {:.3} ms",
            w * 1e3
        );
    }
    let _ = writeln!(
        text,
        "frames rejected {}, retries {}, late duplicates dropped {}",
        link["frames_rejected"], link["retries"], link["duplicates"]
    );
}

/// A refusal before the first sample: exit 2, with the report of an empty run.
fn refused(e: CliError, baud: u32) -> CliError {
    let json = link_json(0, "refused", None, Duration::ZERO, baud);
    e.with_report(json, String::new())
}

/// Runs the command.
pub fn run(a: &HilArgs) -> Result<Output, CliError> {
    let baud = a.link.baud;
    let opts = a.link.session().map_err(|e| refused(e, baud))?;
    let doc = Doc::load(a.file).map_err(|e| refused(e, baud))?;
    prepare_and_run(&doc, a, opts).map_err(|e| match e.report {
        Some(_) => e,
        None => refused(e, baud),
    })
}

fn prepare_and_run(doc: &Doc, a: &HilArgs, opts: HilOptions) -> Result<Output, CliError> {
    let mut paths = Paths::new(a.log, None);
    paths.csv_option = "--log";
    paths.flush_rows = true;
    paths.check(a.file)?;
    let mut designed = design_doc(doc)?;
    let ts = designed.model.ts().ok_or_else(|| {
        doc.err(
            "model",
            "the HIL loop is discrete: give the model a ts, or discretize it",
        )
    })?;
    let kind = designed.kind;
    let (rt, feedback) = designed.runtime.take().ok_or_else(|| {
        doc.err(
            "design.kind",
            format!("a \"{kind}\" design is not a controller a device runs"),
        )
    })?;
    let dims = (rt.n_measurements(), rt.n_references(), rt.n_controls());
    let mut run = simulation::closed_loop(doc, &designed.spec, &designed.model, dims.1, feedback)?;
    if let Some(n) = a.samples {
        if n == 0 {
            return Err(CliError::usage("--samples: must be at least 1"));
        }
        run.scenario.n_steps = run.scenario.n_steps.min(n);
    }
    let link = SerialLink::open(a.port, a.link.baud).map_err(|e| port_error(a.port, e))?;
    let flag = tiller_hil::sigint_flag();
    let host = HilHost::connect(link, dims, ts, opts)
        .map_err(|e| CliError::usage(format!("{}: {e}", a.port)))?;
    let format = host.format();
    let clock = a.realtime.then(|| Clock::new(Duration::from_secs_f64(ts)));
    let mut paced = Paced::new(host, clock).stop_on(flag);

    let plant = plant_of(&designed.spec, &designed.model, run.ts, run.integrator);
    let started = Instant::now();
    let (kept, bytes, outcome) =
        run_closed_loop(doc, &designed, &run, &plant, &mut paced, paths, false)?;
    let elapsed = started.elapsed();
    let stop = paced.stop_reason().or(paced.inner().stop_reason());
    if stop.is_some() {
        // Best effort: the device starts again from a clean state.
        paced.inner_mut().reset();
    }
    let samples = outcome.steps;
    let stats = paced.inner().stats().clone();
    let mut link = link_json(
        samples,
        stop.map_or("completed", StopReason::name),
        Some(&stats),
        elapsed,
        a.link.baud,
    );
    if let Some(c) = paced.clock() {
        let ts_us = ts * 1e6;
        let misses = c
            .lateness_us()
            .iter()
            .zip(&stats.rtt_us)
            .filter(|(l, r)| **l + **r > ts_us)
            .count();
        link["deadline_misses"] = json!(misses);
        link["jitter_us"] = jitter_json(c.lateness_us());
    }
    let mut text = String::new();
    let (out_json, out_text) = if samples > 0 {
        run.scenario.n_steps = samples;
        let out = report_closed_loop(doc, &designed, &run, (&kept, bytes), None, paths);
        (out.json, out.text)
    } else {
        (json!({}), String::new())
    };
    let mut json = out_json;
    for (k, v) in link.as_object().expect("an object") {
        json[k] = v.clone();
    }
    json["port"] = json!(a.port);
    json["baud"] = json!(a.link.baud);
    json["type"] = json!(match format {
        Format::F32 => "f32",
        Format::F64 => "f64",
    });
    json["realtime"] = json!(a.realtime);
    text.push_str(&out_text);
    let _ = writeln!(
        text,
        "\nlockstep HIL on {} ({} device, {} baud{}): {samples} samples, {}",
        a.port,
        json["type"].as_str().unwrap_or(""),
        a.link.baud,
        if a.realtime {
            format!(", paced at Ts = {} s", Short(ts))
        } else {
            String::new()
        },
        stop.map_or("completed", StopReason::name)
    );
    link_text(&mut text, &link);
    if let Some(m) = link.get("deadline_misses") {
        let _ = writeln!(
            text,
            "deadline misses {m}, wake-up jitter p99 {:.0} µs",
            link["jitter_us"]["p99"].as_f64().unwrap_or(0.0)
        );
    }
    if run.runs > 1 {
        let _ = writeln!(
            text,
            "(runs = {} in [simulation]: a HIL run is one run, with the first seed)",
            run.runs
        );
    }
    let Some(reason) = stop else {
        if let Some(k) = outcome.diverged_at {
            let what = "the state, output or control";
            let e = crate::output::run::diverged(&doc.file, k, run.ts, what, a.log);
            return Err(e.with_report(json, text));
        }
        return Ok(Output { json, text });
    };
    let why = match reason {
        StopReason::DeviceClosed => "the device closed the link".to_string(),
        StopReason::Timeout => format!(
            "no CONTROL after {} tries of {} ms each",
            opts.retries + 1,
            opts.timeout.as_millis()
        ),
        StopReason::NanControl => "the device sent a CONTROL holding NaN or Inf".to_string(),
        StopReason::Interrupted => "interrupted".to_string(),
    };
    let e = CliError::numerical(format!(
        "{}: the HIL run stopped at sample k = {samples} (t = {}): {why}; {}",
        doc.file,
        Short(samples as f64 * ts),
        match a.log {
            Some(p) => format!("the {samples} samples before it are in {}", p.display()),
            None => format!("{samples} samples ran"),
        }
    ));
    let kind = match reason {
        StopReason::Interrupted => Kind::Interrupted,
        _ => Kind::Numerical,
    };
    Err(e.kind(kind).with_report(json, text))
}

/// p99 and max of the wake-up lateness, µs.
pub fn jitter_json(lateness_us: &[f64]) -> Value {
    if lateness_us.is_empty() {
        return json!({"p99": 0.0, "max": 0.0});
    }
    let mut v = lateness_us.to_vec();
    let [_, median, p99, max] = quantiles(&mut v);
    json!({"median": median, "p99": p99, "max": max})
}
