//! `tiller bode FILE` and `tiller margins FILE`: the frequency response of a `[model]`,
//! and the stability margins of a `[model]` taken as the open loop L under unity negative
//! feedback. Parse → `tiller::analysis` → report.

use super::Output;
use crate::error::CliError;
use crate::file::{Doc, parse_model};
use crate::output::{self as out, plot};
use serde_json::{Value, json};
use std::fmt::Write;
use std::path::Path;
use tiller::analysis::{
    AllMargins, Margins, Peaks, allmargin, bode, default_frequencies, logspace, margin,
    sensitivity_peaks, sigma,
};
use tiller::lti::StateSpace;

/// The frequency grid options.
#[derive(Clone, Copy, Debug, Default)]
pub struct Grid {
    /// Lowest frequency, rad/s.
    pub wmin: Option<f64>,
    /// Highest frequency, rad/s.
    pub wmax: Option<f64>,
    /// Number of log-spaced points.
    pub points: usize,
}

fn load(path: &Path) -> Result<(Doc, StateSpace), CliError> {
    let doc = Doc::load(path)?;
    let spec = parse_model(&doc)?;
    let sys = spec
        .model
        .to_ss()
        .map_err(|e| CliError::at(&doc.file, "model", e))?;
    Ok((doc, sys))
}

/// The grid: `--wmin`/`--wmax` where given, else the automatic range's ends.
fn frequencies(sys: &StateSpace, g: Grid) -> Result<Vec<f64>, CliError> {
    if g.points < 2 {
        return Err(CliError::usage(format!(
            "--points: need at least 2 points, got {}",
            g.points
        )));
    }
    let auto = default_frequencies(sys, 2);
    let lo = g.wmin.unwrap_or(auto[0]);
    let hi = g.wmax.unwrap_or(auto[1]);
    for (name, v) in [("--wmin", lo), ("--wmax", hi)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(CliError::usage(format!(
                "{name}: frequencies must be positive and finite rad/s, got {v}"
            )));
        }
    }
    if lo >= hi {
        return Err(CliError::usage(format!(
            "--wmin {lo} must be below --wmax {hi}"
        )));
    }
    Ok(logspace(lo, hi, g.points))
}

/// `tiller bode FILE [--wmin] [--wmax] [--points] [--plot PATH]`.
pub fn run_bode(path: &Path, grid: Grid, plot_to: Option<&Path>) -> Result<Output, CliError> {
    if let Some(p) = plot_to {
        plot::check_extension(p).map_err(|e| CliError::usage(format!("--plot: {e}")))?;
    }
    let (doc, sys) = load(path)?;
    let num = |e| CliError::at(&doc.file, "model", e);
    let w = frequencies(&sys, grid)?;
    let b = bode(&sys, &w).map_err(num)?;
    let (p, m) = (sys.p(), sys.m());
    let siso = p == 1 && m == 1;
    let arrays = |v: &[Vec<Vec<f64>>]| -> Value {
        if siso {
            out::vec(&v[0][0])
        } else {
            Value::Array(
                v.iter()
                    .map(|row| Value::Array(row.iter().map(|c| out::vec(c)).collect()))
                    .collect(),
            )
        }
    };
    let mut json = json!({
        "w": out::vec(&w),
        "mag_db": arrays(&b.mag_db),
        "phase_deg": arrays(&b.phase_deg),
        "ts": sys.ts().map_or(Value::Null, out::num),
        "outputs": sys.output_names(),
        "inputs": sys.input_names(),
    });
    if !siso {
        // Singular values in dB, one series per σ_i (largest first).
        let s = sigma(&sys, &w).map_err(num)?;
        let k = p.min(m);
        json["sigma_db"] = Value::Array(
            (0..k)
                .map(|i| {
                    let v: Vec<f64> = s.iter().map(|x| 20.0 * x[i].log10()).collect();
                    out::vec(&v)
                })
                .collect(),
        );
    }
    let margins = if siso {
        Some(margin(&sys).map_err(num)?)
    } else {
        None
    };
    let mut text = format!(
        "{}: Bode of a {}x{} {} model, {} points from {} to {} rad/s\n",
        doc.file,
        p,
        m,
        sys.domain(),
        w.len(),
        out::fmt_num(w[0]),
        out::fmt_num(w[w.len() - 1])
    );
    // One row per decade or so: the whole grid is in --json.
    let step = (w.len() / 12).max(1);
    for i in 0..p {
        for j in 0..m {
            if !siso {
                let _ = writeln!(
                    text,
                    "\n{} <- {}",
                    sys.output_names()[i],
                    sys.input_names()[j]
                );
            }
            let _ = writeln!(
                text,
                "{:>14}  {:>12}  {:>12}",
                "w (rad/s)", "mag (dB)", "phase (deg)"
            );
            for k in (0..w.len()).step_by(step).chain([w.len() - 1]) {
                let _ = writeln!(
                    text,
                    "{:>14}  {:>12}  {:>12}",
                    out::fmt_num(w[k]),
                    fmt_fixed(b.mag_db[i][j][k]),
                    fmt_fixed(b.phase_deg[i][j][k])
                );
                if k == w.len() - 1 {
                    break;
                }
            }
        }
    }
    if let Some(mg) = &margins {
        text.push('\n');
        text.push_str(&margins_line(mg));
    }
    if let Some(pth) = plot_to {
        let curves = (0..p)
            .flat_map(|i| (0..m).map(move |j| (i, j)))
            .map(|(i, j)| plot::BodeCurve {
                name: if siso {
                    sys.output_names()[0].clone()
                } else {
                    format!("{} <- {}", sys.output_names()[i], sys.input_names()[j])
                },
                mag_db: b.mag_db[i][j].clone(),
                phase_deg: b.phase_deg[i][j].clone(),
            })
            .collect();
        let title = format!("Bode: {}", doc.file);
        let fig = plot::BodeFigure {
            title: &title,
            w: &w,
            curves,
            wcp: margins
                .and_then(|mg| mg.wcp)
                .map(|x| (x, format!("wcp {}", out::fmt_num(x)))),
            wcg: margins
                .and_then(|mg| mg.wcg.filter(|&x| x > 0.0))
                .map(|x| (x, format!("wcg {}", out::fmt_num(x)))),
        };
        plot::bode_plot(pth, &fig)
            .map_err(|e| CliError::usage(format!("--plot: {}: {e}", pth.display())))?;
    }
    Ok(Output { json, text })
}

fn fmt_fixed(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        format!("{x}")
    }
}

fn margins_line(m: &Margins) -> String {
    let gm = match (m.gm_db, m.wcg) {
        (Some(db), Some(w)) => format!("{} dB at {} rad/s", fmt_fixed(db), out::fmt_num(w)),
        _ => "inf (no phase crossover)".into(),
    };
    let pm = match (m.pm_deg, m.wcp) {
        (Some(pm), Some(w)) => format!("{} deg at {} rad/s", fmt_fixed(pm), out::fmt_num(w)),
        _ => "inf (|L| never crosses 1)".into(),
    };
    let dm =
        m.dm.map_or("inf".into(), |d| format!("{} s", out::fmt_num(d)));
    format!("gain margin {gm}\nphase margin {pm}\ndelay margin {dm}\n")
}

fn opt(x: Option<f64>) -> Value {
    x.map_or(Value::Null, out::num)
}

fn margins_json(m: &Margins, all: &AllMargins, pk: &Peaks) -> Value {
    json!({
        "gm": opt(m.gm),
        "gm_db": opt(m.gm_db),
        "wcg": opt(m.wcg),
        "pm_deg": opt(m.pm_deg),
        "wcp": opt(m.wcp),
        "dm": opt(m.dm),
        "wdm": opt(m.wdm),
        "ms": out::num(pk.ms),
        "w_ms": out::num(pk.w_ms),
        "mt": out::num(pk.mt),
        "w_mt": out::num(pk.w_mt),
        "stable": m.stable,
        "all": {
            "gain": all.gain.iter().map(|c| json!({"w": out::num(c.w), "gm": out::num(c.margin), "gm_db": out::num(20.0 * c.margin.log10())})).collect::<Vec<_>>(),
            "phase": all.phase.iter().map(|c| json!({"w": out::num(c.w), "pm_deg": out::num(c.margin)})).collect::<Vec<_>>(),
            "delay": all.delay.iter().map(|c| json!({"w": out::num(c.w), "dm": out::num(c.margin)})).collect::<Vec<_>>(),
            "searched_to": if all.searched_to.is_finite() { out::num(all.searched_to) } else { Value::Null },
        },
    })
}

/// `tiller margins FILE`: gain, phase and delay margins of the `[model]` as the open loop,
/// with the sensitivity peaks Ms and Mt.
pub fn run_margins(path: &Path) -> Result<Output, CliError> {
    let (doc, sys) = load(path)?;
    let num = |e| CliError::at(&doc.file, "model", e);
    let all = allmargin(&sys).map_err(num)?;
    let m = margin(&sys).map_err(num)?;
    let pk = sensitivity_peaks(&sys).map_err(num)?;
    let json = margins_json(&m, &all, &pk);
    let mut text = format!(
        "{}: the {} model as the open loop L under unity negative feedback\n",
        doc.file,
        sys.domain()
    );
    text.push_str(&margins_line(&m));
    let _ = writeln!(
        text,
        "Ms = {} at {} rad/s, Mt = {} at {} rad/s",
        fmt_fixed(pk.ms),
        out::fmt_num(pk.w_ms),
        fmt_fixed(pk.mt),
        out::fmt_num(pk.w_mt)
    );
    let _ = writeln!(
        text,
        "closed loop: {}",
        match m.stable {
            Some(true) => "stable",
            Some(false) => "UNSTABLE",
            None => "stability not decided (a continuous delay in the loop)",
        }
    );
    if all.gain.len() + all.phase.len() > 2 {
        let _ = writeln!(text, "\nall crossings:");
        for c in &all.gain {
            let _ = writeln!(
                text,
                "  phase crossover {:>12} rad/s: gain margin {} dB",
                out::fmt_num(c.w),
                fmt_fixed(20.0 * c.margin.log10())
            );
        }
        for c in &all.phase {
            let _ = writeln!(
                text,
                "  gain crossover  {:>12} rad/s: phase margin {} deg",
                out::fmt_num(c.w),
                fmt_fixed(c.margin)
            );
        }
    }
    if all.searched_to.is_finite() {
        let _ = writeln!(
            text,
            "(the delay's phase crossovers were searched up to {} rad/s)",
            out::fmt_num(all.searched_to)
        );
    }
    Ok(Output { json, text })
}
