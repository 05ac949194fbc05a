//! `tiller sigma FILE [--at input|output]`: singular values over frequency. A file with a
//! controller `[design]` (lqg, dlqr, lqr, dlqt-i, lqi) gives the loop of its `[model]` and
//! the designed controller (MATLAB's `loopsens` convention): σ of L, S and T, their peaks,
//! the closed-loop poles and the multiloop margins; a file without `[design]` gives
//! σ(G(jω)) of the model. Parse → `tiller::analysis` → report.

use super::Output;
use super::freq::{Grid, fmt_fixed, frequencies};
use crate::error::CliError;
use crate::file::Doc;
use crate::output::{self as out, plot};
use serde_json::{Value, json};
use std::fmt::Write;
use std::path::Path;
use tiller::analysis::{LoopBreak, loop_sigma, loopsens, multiloop_margins, sigma};
use tiller::design::{feedback_part, measured_plant};

fn db(x: f64) -> f64 {
    20.0 * x.log10()
}

/// Singular-value series in dB: one per σ_i (largest first) over the grid.
fn series_db(s: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let k = s.first().map_or(0, |v| v.len());
    (0..k)
        .map(|i| s.iter().map(|v| db(v[i])).collect())
        .collect()
}

fn json_series(s: &[Vec<f64>]) -> Value {
    Value::Array(series_db(s).iter().map(|v| out::vec(v)).collect())
}

/// The break point named by `--at`.
fn parse_at(at: &str) -> Result<LoopBreak, CliError> {
    match at {
        "input" => Ok(LoopBreak::Input),
        "output" => Ok(LoopBreak::Output),
        other => Err(CliError::usage(format!(
            "--at: \"{other}\" is not a break point; use input (the plant's actuators) or output (its sensors)"
        ))),
    }
}

/// Runs the command.
pub fn run(path: &Path, at: &str, grid: Grid, plot_to: Option<&Path>) -> Result<Output, CliError> {
    let at = parse_at(at)?;
    if let Some(p) = plot_to {
        plot::check_extension(p).map_err(|e| CliError::usage(format!("--plot: {e}")))?;
    }
    let doc = Doc::load(path)?;
    if doc.table("design")?.is_none() {
        return model_sigma(&doc, path, grid, plot_to);
    }
    if super::design::is_pid(&doc)? {
        return Err(CliError::input(
            &doc.file,
            "design",
            "kind = \"pid\" is a SISO loop: its margins, Ms and Mt are `tiller margins` of the loop model",
        ));
    }
    let d = super::design::design_doc(&doc)?;
    let Some((ctl, state_fb)) = &d.controller else {
        return Err(CliError::input(
            &doc.file,
            "design",
            format!(
                "kind = \"{}\" designs an estimator, not a controller: there is no loop to break",
                d.kind
            ),
        ));
    };
    if *state_fb && at == LoopBreak::Output {
        return Err(CliError::usage(format!(
            "--at output: a {} design feeds back the whole state x, not the outputs y, so its loop breaks only at the plant input (--at input)",
            d.kind
        )));
    }
    let num = |e| CliError::at(&doc.file, "design", e);
    let plant = measured_plant(&d.model, *state_fb).map_err(num)?;
    let k = feedback_part(ctl, plant.p()).map_err(num)?;
    let loops = loopsens(&plant, &k).map_err(|e| CliError::at(&doc.file, "design", e))?;
    let l = loops.at(at);
    let w = frequencies(l, grid)?;
    let model_err = |e| CliError::at(&doc.file, "design", e);
    let sg = loop_sigma(l, &w).map_err(model_err)?;
    let mm = match loops.stable {
        true => Some(multiloop_margins(l).map_err(model_err)?),
        false => None,
    };
    let at_name = match at {
        LoopBreak::Input => "input",
        LoopBreak::Output => "output",
    };
    let mut json = json!({
        "kind": d.kind,
        "at": at_name,
        "size": l.m(),
        "ts": l.ts().map_or(Value::Null, out::num),
        "stable": loops.stable,
        "poles": out::complexes(&loops.poles),
        "w": out::vec(&w),
        "sigma_l_db": json_series(&sg.l),
        "sigma_s_db": json_series(&sg.s),
        "sigma_t_db": json_series(&sg.t),
    });
    let mut text = format!(
        "{}: the {} loop broken at the plant {at_name} (L = {}, {}x{}, {}), u = -K y\n",
        doc.file,
        d.kind,
        match at {
            LoopBreak::Input => "K P",
            LoopBreak::Output => "P K",
        },
        l.p(),
        l.m(),
        l.domain()
    );
    let radius = loops.poles.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let _ = writeln!(
        text,
        "closed loop: {} ({} poles, {})",
        if loops.stable { "stable" } else { "UNSTABLE" },
        loops.poles.len(),
        match l.domain().is_discrete() {
            true => format!("largest |z| = {}", fmt_fixed(radius)),
            false => format!(
                "rightmost Re s = {}",
                fmt_fixed(
                    loops
                        .poles
                        .iter()
                        .map(|z| z.re)
                        .fold(f64::NEG_INFINITY, f64::max)
                )
            ),
        }
    );
    if let Some(m) = &mm {
        json["ms"] = out::num(m.ms);
        json["w_ms"] = out::num(m.w_ms);
        json["mt"] = out::num(m.mt);
        json["w_mt"] = out::num(m.w_mt);
        json["gain_margin"] = json!([out::num(m.gain.0), out::num(m.gain.1)]);
        json["gain_margin_db"] = json!([out::num(db(m.gain.0)), out::num(db(m.gain.1))]);
        json["phase_margin_deg"] = out::num(m.phase_deg);
        let _ = writeln!(
            text,
            "peak of sigma_max(S) Ms = {} at {} rad/s; of sigma_max(T) Mt = {} at {} rad/s",
            fmt_fixed(m.ms),
            out::fmt_num(m.w_ms),
            fmt_fixed(m.mt),
            out::fmt_num(m.w_mt)
        );
        let _ = writeln!(
            text,
            "multiloop margins (every channel at the plant {at_name} at once, independently): gain {} to {} ({} to {} dB), phase +-{} deg",
            fmt_fixed(m.gain.0),
            fmt_fixed(m.gain.1),
            fmt_fixed(db(m.gain.0)),
            fmt_fixed(db(m.gain.1)),
            fmt_fixed(m.phase_deg)
        );
    } else {
        let _ = writeln!(
            text,
            "(no margins: the closed loop is unstable, so S and T are not its sensitivities)"
        );
    }
    table(&mut text, &w, &[("L", &sg.l), ("S", &sg.s), ("T", &sg.t)]);
    if let Some(p) = plot_to {
        let title = format!("{}: {} loop at the plant {at_name}", doc.file, d.kind);
        let fig = figure(
            title,
            &w,
            &[
                ("singular values of L", &sg.l, None),
                (
                    "singular values of S = (I + L)^-1",
                    &sg.s,
                    mm.map(|m| (m.w_ms, m.ms)),
                ),
                (
                    "singular values of T = L (I + L)^-1",
                    &sg.t,
                    mm.map(|m| (m.w_mt, m.mt)),
                ),
            ],
        );
        plot::plane_plot(p, &fig)
            .map_err(|e| CliError::usage(format!("--plot: {}: {e}", p.display())))?;
    }
    Ok(Output { json, text })
}

/// σ(G(jω)) of the `[model]`.
fn model_sigma(
    doc: &Doc,
    path: &Path,
    grid: Grid,
    plot_to: Option<&Path>,
) -> Result<Output, CliError> {
    let (_, sys) = super::load_model(path)?;
    let w = frequencies(&sys, grid)?;
    let s = sigma(&sys, &w).map_err(|e| CliError::at(&doc.file, "model", e))?;
    let json = json!({
        "w": out::vec(&w),
        "sigma_db": json_series(&s),
        "ts": sys.ts().map_or(Value::Null, out::num),
    });
    let mut text = format!(
        "{}: singular values of the {}x{} {} model\n",
        doc.file,
        sys.p(),
        sys.m(),
        sys.domain()
    );
    table(&mut text, &w, &[("G", &s)]);
    if let Some(p) = plot_to {
        let fig = figure(
            format!("Singular values: {}", doc.file),
            &w,
            &[("singular values of G", &s, None)],
        );
        plot::plane_plot(p, &fig)
            .map_err(|e| CliError::usage(format!("--plot: {}: {e}", p.display())))?;
    }
    Ok(Output { json, text })
}

/// A table of σ_max and σ_min of each named set, about a row per twelfth of the grid.
fn table(text: &mut String, w: &[f64], sets: &[(&str, &Vec<Vec<f64>>)]) {
    let _ = write!(text, "\n{:>14}", "w (rad/s)");
    for (name, _) in sets {
        let _ = write!(
            text,
            "  {:>13}  {:>13}",
            format!("max {name} (dB)"),
            format!("min {name} (dB)")
        );
    }
    text.push('\n');
    let step = (w.len() / 12).max(1);
    let rows = (0..w.len()).step_by(step).chain([w.len() - 1]);
    let mut last = usize::MAX;
    for k in rows {
        if k == last {
            continue;
        }
        last = k;
        let _ = write!(text, "{:>14}", out::fmt_num(w[k]));
        for (_, s) in sets {
            let v = &s[k];
            let _ = write!(
                text,
                "  {:>13}  {:>13}",
                fmt_fixed(db(v[0])),
                fmt_fixed(db(v[v.len() - 1]))
            );
        }
        text.push('\n');
    }
}

/// A panel: caption, singular values per frequency, and its peak (ω, value).
type Panel<'a> = (&'a str, &'a Vec<Vec<f64>>, Option<(f64, f64)>);

/// Panels of singular values in dB over log ω, each with 0 dB and its peak marked.
fn figure(title: String, w: &[f64], panels: &[Panel]) -> plot::PlaneFigure {
    let lw: Vec<f64> = w.iter().map(|x| x.log10()).collect();
    let panels = panels
        .iter()
        .map(|(caption, s, peak)| {
            let mut series: Vec<plot::PlaneSeries> = series_db(s)
                .into_iter()
                .enumerate()
                .map(|(i, v)| plot::PlaneSeries {
                    name: format!("sigma {}", i + 1),
                    // The dB of an infinite σ (a pole on the boundary) is dropped.
                    pts: lw
                        .iter()
                        .zip(v)
                        .filter(|(_, y)| y.is_finite())
                        .map(|(x, y)| (*x, y))
                        .collect(),
                    colour: Some(i),
                    kind: "line",
                })
                .collect();
            series.push(plot::PlaneSeries {
                name: "0 dB".into(),
                pts: vec![(lw[0], 0.0), (lw[lw.len() - 1], 0.0)],
                colour: None,
                kind: "dashed",
            });
            if let Some((wp, mp)) = peak {
                series.push(plot::PlaneSeries {
                    name: format!("peak {} dB", fmt_fixed(db(*mp))),
                    pts: vec![(wp.log10(), db(*mp))],
                    colour: Some(3),
                    kind: "circle",
                });
            }
            plot::PlanePanel {
                caption: (*caption).to_string(),
                x_desc: "frequency (rad/s)",
                y_desc: "dB",
                x_log: true,
                series,
                range: None,
            }
        })
        .collect();
    plot::PlaneFigure { title, panels }
}
