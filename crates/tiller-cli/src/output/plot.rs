//! Plots of a simulated run (PNG or SVG by the file's extension), as the theses draw them:
//! one panel per output with its reference, measurement and (with an observer) estimate,
//! one panel with the controls, and one with the estimated states when there are any. Text uses the bundled DejaVu Sans (assets/), so no system fonts are needed.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;
use tiller::sim::Trace;

/// DejaVu Sans, Bitstream Vera licence (assets/DejaVuSans.LICENSE).
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bundled font is valid; a failure would only lose the text, never the plot.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Names of the signals and the title of the figure.
pub struct Labels<'a> {
    /// Figure title.
    pub title: &'a str,
    /// Output names (p).
    pub outputs: &'a [String],
    /// Input names (m).
    pub inputs: &'a [String],
}

/// At most this many points per series: longer runs are reduced to the minimum and the
/// maximum of each bucket, which keeps peaks and noise bands visible.
const MAX_POINTS: usize = 4000;

fn decimate(t: &[f64], v: &[f64]) -> Vec<(f64, f64)> {
    if t.len() <= MAX_POINTS {
        return t.iter().copied().zip(v.iter().copied()).collect();
    }
    let bucket = t.len().div_ceil(MAX_POINTS / 2);
    let mut out = Vec::with_capacity(MAX_POINTS + 2);
    for (ts, vs) in t.chunks(bucket).zip(v.chunks(bucket)) {
        let (mut lo, mut hi) = (0, 0);
        for (i, x) in vs.iter().enumerate() {
            if *x < vs[lo] {
                lo = i;
            }
            if *x > vs[hi] {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((ts[a], vs[a]));
        if b != a {
            out.push((ts[b], vs[b]));
        }
    }
    out
}

/// The y range of some series, padded by 5 % (and widened when flat).
fn range(series: &[&[f64]]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &v in *s {
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

type Series = (String, Vec<(f64, f64)>, RGBColor, bool);

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    y_desc: &str,
    t_end: f64,
    (lo, hi): (f64, f64),
    series: Vec<Series>,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end.max(f64::MIN_POSITIVE), lo..hi)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(y_desc)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    for (name, pts, colour, dashed) in series {
        let style = ShapeStyle::from(colour).stroke_width(if dashed { 1 } else { 2 });
        let legend_style = style;
        chart
            .draw_series(LineSeries::new(pts, style))
            .map_err(e)?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], legend_style));
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(e)?;
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    tr: &Trace,
    l: &Labels,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (_, m, p, nr) = tr.dims;
    let root = root.titled(l.title, ("sans-serif", 20)).map_err(e)?;
    let areas = root.split_evenly((panels(tr), 1));
    let t_end = tr.t.last().copied().unwrap_or(1.0);
    for i in 0..p {
        let y = tr.y_of(i);
        let name = l.outputs.get(i).cloned().unwrap_or_else(|| format!("y{i}"));
        let mut series = Vec::new();
        let mut all: Vec<&[f64]> = vec![&y];
        let r = if nr == p { Some(tr.r_of(i)) } else { None };
        if let Some(r) = &r {
            all.push(r);
            series.push((
                format!("r ({name})"),
                decimate(&tr.t, r),
                RGBColor(0, 0, 0),
                true,
            ));
        }
        series.push((
            format!("y ({name})"),
            decimate(&tr.t, &y),
            COLOURS[i % 6],
            false,
        ));
        let yh = tr.yhat_of(i);
        if !yh.is_empty() {
            series.push((
                format!("ŷ ({name})"),
                decimate(&tr.t, &yh),
                COLOURS[(i + 3) % 6],
                true,
            ));
        }
        panel(
            &areas[i],
            &format!("output {name}"),
            &name,
            t_end,
            range(&all),
            series,
        )?;
    }
    let us: Vec<Vec<f64>> = (0..m).map(|j| tr.u_of(j)).collect();
    let all: Vec<&[f64]> = us.iter().map(|u| u.as_slice()).collect();
    let series = us
        .iter()
        .enumerate()
        .map(|(j, u)| {
            let name = l.inputs.get(j).cloned().unwrap_or_else(|| format!("u{j}"));
            (name, decimate(&tr.t, u), COLOURS[j % 6], false)
        })
        .collect();
    if m > 0 {
        panel(&areas[p], "controls", "u", t_end, range(&all), series)?;
    }
    if tr.nxhat > 0 {
        let xs: Vec<Vec<f64>> = (0..tr.nxhat).map(|j| tr.xhat_of(j)).collect();
        let all: Vec<&[f64]> = xs.iter().map(|x| x.as_slice()).collect();
        let series = xs
            .iter()
            .enumerate()
            .map(|(j, x)| (format!("x̂{j}"), decimate(&tr.t, x), COLOURS[j % 6], false))
            .collect();
        panel(
            &areas[panels(tr) - 1],
            "estimated states",
            "x̂",
            t_end,
            range(&all),
            series,
        )?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Outputs, controls (when there are inputs) and, with an observer, the estimated states.
fn panels(tr: &Trace) -> usize {
    tr.dims.2 + usize::from(tr.dims.1 > 0) + usize::from(tr.nxhat > 0)
}

/// The plot file's format from its extension: an error unless it is .png or .svg.
pub fn check_extension(path: &Path) -> Result<(), String> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png" | "svg") => Ok(()),
        _ => Err("the plot file must end in .png or .svg".into()),
    }
}

/// Writes the figure of `tr` to `path`: PNG for `.png`, SVG for `.svg`.
pub fn plot(path: &Path, tr: &Trace, labels: &Labels) -> Result<(), String> {
    check_extension(path)?;
    // The backends report a path they cannot write as a debug dump: open it here first
    // for a plain message.
    std::fs::File::create(path).map_err(|e| e.to_string())?;
    register_font();
    let size = (1000u32, 260 * panels(tr) as u32 + 40);
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png") => draw(
            BitMapBackend::new(path, size).into_drawing_area(),
            tr,
            labels,
        ),
        Some("svg") => draw(SVGBackend::new(path, size).into_drawing_area(), tr, labels),
        _ => Err("the plot file must end in .png or .svg".into()),
    }
}
