//! `tiller bode FILE` and `tiller margins FILE`: the frequency response of a `[model]`,
//! and the stability margins of a `[model]` taken as the open loop L under unity negative
//! feedback. Parse → `tiller::analysis` → report.

use super::Output;
use crate::error::CliError;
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

/// The grid: `--wmin`/`--wmax` where given, else the automatic range's ends.
pub(super) fn frequencies(sys: &StateSpace, g: Grid) -> Result<Vec<f64>, CliError> {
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
    let (doc, sys) = super::load_model(path)?;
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
    // A MIMO model's singular values in dB, one series per σ_i (largest first).
    let sigma_db: Vec<Vec<f64>> = if siso {
        Vec::new()
    } else {
        let s = sigma(&sys, &w).map_err(num)?;
        (0..p.min(m))
            .map(|i| s.iter().map(|x| 20.0 * x[i].log10()).collect())
            .collect()
    };
    if !siso {
        json["sigma_db"] = Value::Array(sigma_db.iter().map(|v| out::vec(v)).collect());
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
            sigma_db,
        };
        plot::bode_plot(pth, &fig)
            .map_err(|e| CliError::usage(format!("--plot: {}: {e}", pth.display())))?;
    }
    Ok(Output { json, text })
}

pub(super) fn fmt_fixed(x: f64) -> String {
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

/// `tiller margins FILE [--plot PATH]`: gain, phase and delay margins of the `[model]` as
/// the open loop, with the sensitivity peaks Ms and Mt; the plot is the Nyquist diagram and
/// |S|, |T| over frequency.
pub fn run_margins(path: &Path, plot_to: Option<&Path>) -> Result<Output, CliError> {
    if let Some(p) = plot_to {
        plot::check_extension(p).map_err(|e| CliError::usage(format!("--plot: {e}")))?;
    }
    let (doc, sys) = super::load_model(path)?;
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
    if let Some(p) = plot_to {
        let fig = margins_figure(&doc.file, &sys, &m, &pk).map_err(num)?;
        plot::plane_plot(p, &fig)
            .map_err(|e| CliError::usage(format!("--plot: {}: {e}", p.display())))?;
    }
    Ok(Output { json, text })
}

fn series(
    name: impl Into<String>,
    pts: Vec<(f64, f64)>,
    colour: Option<usize>,
    kind: &'static str,
) -> plot::PlaneSeries {
    plot::PlaneSeries {
        name: name.into(),
        pts,
        colour,
        kind,
    }
}

/// The Nyquist diagram (L(jω) for ω ≥ 0, its mirror, the unit circle and −1) in a window
/// around the critical point, and |S|, |T| in dB.
fn margins_figure(
    file: &str,
    sys: &StateSpace,
    m: &Margins,
    pk: &Peaks,
) -> Result<plot::PlaneFigure, tiller::ModelError> {
    let auto = default_frequencies(sys, 2);
    let w = logspace(auto[0] / 100.0, auto[1] * 10.0, 4000);
    let l = tiller::analysis::freqresp(sys, &w)?.channel(0, 0);
    // The window: the critical point and the curve where |L| <= 10, at least ±2.
    let r = l
        .iter()
        .map(|z| z.norm())
        .filter(|x| *x <= 10.0)
        .fold(2.0f64, f64::max)
        * 1.1;
    let keep = |z: &tiller::c64| z.norm() <= 3.0 * r;
    let pos: Vec<(f64, f64)> = l.iter().filter(|z| keep(z)).map(|z| (z.re, z.im)).collect();
    let neg: Vec<(f64, f64)> = l
        .iter()
        .filter(|z| keep(z))
        .map(|z| (z.re, -z.im))
        .collect();
    let circle: Vec<(f64, f64)> = (0..=200)
        .map(|k| {
            let t = k as f64 * std::f64::consts::TAU / 200.0;
            (t.cos(), t.sin())
        })
        .collect();
    let nyq = plot::PlanePanel {
        caption: format!(
            "Nyquist: GM {} dB, PM {} deg",
            m.gm_db.map_or("inf".into(), |g| format!("{g:.2}")),
            m.pm_deg.map_or("inf".into(), |p| format!("{p:.2}"))
        ),
        x_desc: "Re L",
        y_desc: "Im L",
        x_log: false,
        series: vec![
            series("L(jw), w >= 0", pos, Some(0), "line"),
            series("w <= 0", neg, Some(0), "dashed"),
            series("|L| = 1", circle, None, "dashed"),
            series("-1", vec![(-1.0, 0.0)], Some(1), "cross"),
        ],
        range: Some(((-r, r), (-r, r))),
    };
    let lw: Vec<f64> = w.iter().map(|x| x.log10()).collect();
    let db = |f: &dyn Fn(tiller::c64) -> f64| -> Vec<(f64, f64)> {
        lw.iter()
            .zip(&l)
            .map(|(x, z)| (*x, 20.0 * f(*z).log10()))
            .collect()
    };
    let s_db = db(&|z| 1.0 / (1.0 + z).norm());
    let t_db = db(&|z| (z / (1.0 + z)).norm());
    let span = (lw[0], lw[lw.len() - 1]);
    let ms_db = 20.0 * pk.ms.log10();
    // |T| falls without bound: the panel shows 40 dB below the peaks.
    let top = s_db
        .iter()
        .chain(&t_db)
        .map(|p| p.1)
        .fold(f64::NEG_INFINITY, f64::max)
        + 3.0;
    let sens_range = Some((span, (top - 43.0, top)));
    // Points below the window are left out (plotters would draw them on its edge).
    let s_db: Vec<(f64, f64)> = s_db.into_iter().filter(|p| p.1 >= top - 43.0).collect();
    let t_db: Vec<(f64, f64)> = t_db.into_iter().filter(|p| p.1 >= top - 43.0).collect();
    let sens = plot::PlanePanel {
        caption: format!("sensitivity: Ms = {:.3}, Mt = {:.3}", pk.ms, pk.mt),
        x_desc: "frequency (rad/s)",
        y_desc: "dB",
        x_log: true,
        series: vec![
            series("|S|", s_db, Some(0), "line"),
            series("|T|", t_db, Some(1), "line"),
            series("Ms", vec![(span.0, ms_db), (span.1, ms_db)], None, "dashed"),
        ],
        range: sens_range,
    };
    Ok(plot::PlaneFigure {
        title: format!("margins: {file}"),
        panels: vec![nyq, sens],
    })
}

/// `tiller rlocus FILE [--points N] [--plot PATH]`: the root locus of the `[model]` as the
/// open loop under negative feedback k·L.
pub fn run_rlocus(path: &Path, points: usize, plot_to: Option<&Path>) -> Result<Output, CliError> {
    if let Some(p) = plot_to {
        plot::check_extension(p).map_err(|e| CliError::usage(format!("--plot: {e}")))?;
    }
    if points < 2 {
        return Err(CliError::usage(format!(
            "--points: need at least 2, got {points}"
        )));
    }
    let (doc, sys) = super::load_model(path)?;
    let r = tiller::analysis::rlocus(&sys, None, points)
        .map_err(|e| CliError::at(&doc.file, "model", e))?;
    let json = json!({
        "gains": out::vec(&r.gains),
        "poles": r.poles.iter().map(|p| out::complexes(p)).collect::<Vec<_>>(),
        "open_loop_poles": out::complexes(&r.open_poles),
        "zeros": out::complexes(&r.zeros),
        "ts": sys.ts().map_or(Value::Null, out::num),
    });
    let mut text = format!(
        "{}: root locus of 1 + k L = 0, {} gains from 0 to {}\nopen-loop poles: {}\nzeros: {}\n",
        doc.file,
        r.gains.len(),
        out::fmt_num(r.gains[r.gains.len() - 1]),
        r.open_poles
            .iter()
            .map(|&z| out::fmt_complex(z))
            .collect::<Vec<_>>()
            .join(", "),
        if r.zeros.is_empty() {
            "none".into()
        } else {
            r.zeros
                .iter()
                .map(|&z| out::fmt_complex(z))
                .collect::<Vec<_>>()
                .join(", ")
        }
    );
    // Where a branch first leaves the stability region, between two gains of the grid.
    let domain = sys.domain();
    let stable = |ps: &Vec<tiller::c64>| ps.iter().all(|&p| domain.is_stable_pole(p));
    if let Some(i) = (1..r.poles.len()).find(|&i| stable(&r.poles[i - 1]) && !stable(&r.poles[i])) {
        let _ = writeln!(
            text,
            "the closed loop becomes unstable between k = {} and k = {}",
            out::fmt_num(r.gains[i - 1]),
            out::fmt_num(r.gains[i])
        );
    }
    if let Some(p) = plot_to {
        let nb = r.poles.first().map_or(0, Vec::len);
        let mut ser: Vec<plot::PlaneSeries> = (0..nb)
            .map(|b| {
                let pts = r
                    .poles
                    .iter()
                    .filter_map(|ps| ps.get(b).map(|z| (z.re, z.im)))
                    .collect();
                series(format!("branch {}", b + 1), pts, Some(b), "line")
            })
            .collect();
        if domain.is_discrete() {
            let circle: Vec<(f64, f64)> = (0..=200)
                .map(|k| {
                    let t = k as f64 * std::f64::consts::TAU / 200.0;
                    (t.cos(), t.sin())
                })
                .collect();
            ser.push(series("|z| = 1", circle, None, "dashed"));
        }
        ser.push(series(
            "poles",
            r.open_poles.iter().map(|z| (z.re, z.im)).collect(),
            None,
            "cross",
        ));
        if !r.zeros.is_empty() {
            ser.push(series(
                "zeros",
                r.zeros.iter().map(|z| (z.re, z.im)).collect(),
                None,
                "circle",
            ));
        }
        let fig = plot::PlaneFigure {
            title: format!("root locus: {}", doc.file),
            panels: vec![plot::PlanePanel {
                caption: "closed-loop poles of 1 + k L".into(),
                x_desc: "real",
                y_desc: "imaginary",
                x_log: false,
                series: ser,
                range: None,
            }],
        };
        plot::plane_plot(p, &fig)
            .map_err(|e| CliError::usage(format!("--plot: {}: {e}", p.display())))?;
    }
    Ok(Output { json, text })
}
