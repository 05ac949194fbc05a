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
    /// Output units (p, or empty): the panels' axis labels.
    pub output_units: &'a [String],
    /// Names of the estimated states x̂ (or empty: x̂0, x̂1, …).
    pub estimates: Vec<String>,
    /// What the series are: a closed loop's or an identification's.
    pub series: SeriesNames,
}

/// The legend names of the output series and the title of the input panel.
#[derive(Clone, Copy, Debug)]
pub struct SeriesNames {
    /// The output (solid).
    pub y: &'static str,
    /// The estimate or model output (dashed).
    pub yhat: &'static str,
    /// The input panel's title.
    pub inputs: &'static str,
}

impl SeriesNames {
    /// A closed loop: y, the observer's ŷ, the controls.
    pub const LOOP: SeriesNames = SeriesNames {
        y: "y",
        yhat: "ŷ",
        inputs: "controls",
    };
    /// Identification: the measured output against the model's simulated one.
    pub const IDENT: SeriesNames = SeriesNames {
        y: "measured",
        yhat: "simulated",
        inputs: "inputs",
    };
}

impl Labels<'_> {
    fn output_axis(&self, i: usize, name: &str) -> String {
        match self.output_units.get(i) {
            Some(u) if !u.is_empty() => format!("{name} ({u})"),
            _ => name.to_string(),
        }
    }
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

/// How a series is drawn: measured signals solid, references and estimates dashed and
/// thinner (an estimate on top of its measurement stays visible).
#[derive(Clone, Copy, PartialEq)]
enum Stroke {
    Solid,
    Dashed,
    /// Points marked ×, not joined (open-loop poles, the critical point).
    Cross,
    /// Points marked ○ (zeros).
    Circle,
}

type Series = (String, Vec<(f64, f64)>, RGBColor, Stroke);

/// Tick labels without a trailing ".0" (20, not 20.0), exponent form when tiny or huge.
fn tick(v: &f64) -> String {
    let v = if v.abs() < 1e-12 { 0.0 } else { *v };
    let s = format!("{:.6}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if v != 0.0 && !(1e-3..1e6).contains(&v.abs()) {
        format!("{v:.1e}")
    } else {
        s.to_string()
    }
}

/// Width of the legend column right of each panel (at scale 1): legends never cover data,
/// and the same width on every panel keeps their time axes aligned. It holds a name such
/// as "y (x_bottom ← reflux)"; a longer one is cut with an ellipsis.
const LEGEND_WIDTH: u32 = 190;

/// A panel's horizontal axis: its label, and whether the values are log₁₀ of the
/// quantity (a frequency axis, ticks labelled with the frequency itself).
#[derive(Clone, Copy)]
struct XAxis<'a> {
    desc: &'a str,
    log: bool,
}

const TIME: XAxis<'static> = XAxis {
    desc: "t (s)",
    log: false,
};

/// A tick of a log₁₀ axis: the value 10^v (0.01, 1, 100, 1e+03).
fn log_tick(v: &f64) -> String {
    let x = 10f64.powf(*v);
    if (v - v.round()).abs() < 1e-9 {
        let e = v.round() as i32;
        if (-3..=4).contains(&e) {
            return tick(&10f64.powi(e));
        }
        return format!("1e{e}");
    }
    format!("{:.2}", x)
        .trim_end_matches('0')
        .trim_end_matches('.')
        .to_string()
}

#[allow(clippy::too_many_arguments)]
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    k: u32,
    caption: &str,
    x: XAxis,
    y_desc: &str,
    (t0, t_end): (f64, f64),
    (lo, hi): (f64, f64),
    series: Vec<Series>,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let px = |v: u32| (v * k) as i32;
    // A name longer than the legend column is cut with an ellipsis rather than by the
    // figure's edge.
    let font = ("sans-serif", px(13)).into_font().color(&BLACK);
    let width_of = |s: &str| area.estimate_text_size(s, &font).map_or(0, |(w, _)| w);
    let (panel_w, legend_w) = (area.dim_in_pixel().0, LEGEND_WIDTH * k);
    let room = legend_w.saturating_sub(40 * k);
    let fit = |name: &str| -> String {
        if width_of(name) <= room {
            return name.to_string();
        }
        let mut cut: String = name.to_string();
        while !cut.is_empty() && width_of(&format!("{cut}…")) > room {
            cut.pop();
        }
        format!("{cut}…")
    };
    let (plot_area, legend_area) = area.split_horizontally(panel_w - legend_w);
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(caption, ("sans-serif", px(17)))
        .margin(px(10))
        .x_label_area_size(px(38))
        .y_label_area_size(px(64))
        .build_cartesian_2d(t0..t_end.max(t0 + f64::MIN_POSITIVE), lo..hi)
        .map_err(e)?;
    // A log axis gets one label per decade (plotters' linear ticks would fall between).
    let x_labels = if x.log {
        ((t_end - t0).ceil() as usize + 1).max(3)
    } else {
        10
    };
    chart
        .configure_mesh()
        .x_labels(x_labels)
        .x_desc(x.desc)
        .y_desc(y_desc)
        .x_label_formatter(if x.log { &log_tick } else { &tick })
        .y_label_formatter(&tick)
        .label_style(("sans-serif", px(13)))
        .axis_desc_style(("sans-serif", px(14)))
        // A light grid, as matplotlib and MATLAB draw it: major lines pale grey, minor
        // lines barely there.
        .bold_line_style(RGBColor(215, 215, 215).stroke_width(k))
        .light_line_style(RGBColor(242, 242, 242).stroke_width(k))
        .draw()
        .map_err(e)?;
    let style_of = |colour: RGBColor, stroke: Stroke| {
        let width = match stroke {
            Stroke::Solid | Stroke::Cross | Stroke::Circle => 2 * k,
            Stroke::Dashed => (3 * k).div_ceil(2),
        };
        ShapeStyle::from(colour).stroke_width(width)
    };
    for (i, (name, pts, colour, stroke)) in series.into_iter().enumerate() {
        let style = style_of(colour, stroke);
        let size = px(5);
        match stroke {
            // Segment by segment: plotters' bitmap backend joins a polyline's segments
            // with unlimited mitres, so a signal that reverses within a pixel (a PID's
            // derivative ringing) would draw a spike across the whole figure.
            Stroke::Solid => chart.draw_series(
                pts.windows(2)
                    .map(|w| PathElement::new(vec![w[0], w[1]], style)),
            ),
            Stroke::Dashed => chart.draw_series(DashedLineSeries::new(pts, px(7), px(5), style)),
            Stroke::Cross => chart.draw_series(pts.into_iter().map(|p| Cross::new(p, size, style))),
            Stroke::Circle => {
                chart.draw_series(pts.into_iter().map(|p| Circle::new(p, size, style)))
            }
        }
        .map_err(e)?;
        // The legend entry in the column beside the plot: a stroke sample and the name.
        let (x, y) = (px(4), px(38) + i as i32 * px(19));
        let seg = px(26);
        let pieces = match stroke {
            Stroke::Solid => vec![(0, seg)],
            Stroke::Dashed => vec![(0, px(10)), (px(16), seg)],
            Stroke::Cross | Stroke::Circle => vec![],
        };
        for (a, b) in pieces {
            legend_area
                .draw(&PathElement::new(vec![(x + a, y), (x + b, y)], style))
                .map_err(e)?;
        }
        match stroke {
            Stroke::Cross => legend_area.draw(&Cross::new((x + seg / 2, y), size, style)),
            Stroke::Circle => legend_area.draw(&Circle::new((x + seg / 2, y), size, style)),
            _ => Ok(()),
        }
        .map_err(e)?;
        legend_area
            .draw(&Text::new(
                fit(&name),
                (x + seg + px(6), y - px(7)),
                font.clone(),
            ))
            .map_err(e)?;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    k: u32,
    tr: &Trace,
    l: &Labels,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (_, m, p, nr) = tr.dims;
    let root = root
        .titled(l.title, ("sans-serif", (20 * k) as i32))
        .map_err(e)?;
    let areas = root.split_evenly((panels(tr), 1));
    let t_end = tr.t.last().copied().unwrap_or(1.0);
    // A run starts at 0; a validation part at its own first sample.
    let t0 = tr.t.first().copied().filter(|&t| t > 0.0).unwrap_or(0.0);
    let t_span = (t0, t_end);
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
                RGBColor(60, 60, 60),
                Stroke::Dashed,
            ));
        }
        series.push((
            format!("{} ({name})", l.series.y),
            decimate(&tr.t, &y),
            COLOURS[i % 6],
            Stroke::Solid,
        ));
        let yh = tr.yhat_of(i);
        if !yh.is_empty() {
            series.push((
                format!("{} ({name})", l.series.yhat),
                decimate(&tr.t, &yh),
                COLOURS[(i + 3) % 6],
                Stroke::Dashed,
            ));
        }
        let axis = l.output_axis(i, &name);
        let range = range(&all);
        panel(
            &areas[i],
            k,
            &format!("output {name}"),
            TIME,
            &axis,
            t_span,
            range,
            series,
        )?;
    }
    if m > 0 {
        let us: Vec<Vec<f64>> = (0..m).map(|j| tr.u_of(j)).collect();
        let all: Vec<&[f64]> = us.iter().map(|u| u.as_slice()).collect();
        let series = us
            .iter()
            .enumerate()
            .map(|(j, u)| {
                let name = l.inputs.get(j).cloned().unwrap_or_else(|| format!("u{j}"));
                (name, decimate(&tr.t, u), COLOURS[j % 6], Stroke::Solid)
            })
            .collect();
        panel(
            &areas[p],
            k,
            l.series.inputs,
            TIME,
            "u",
            t_span,
            range(&all),
            series,
        )?;
    }
    if tr.nxhat > 0 {
        let xs: Vec<Vec<f64>> = (0..tr.nxhat).map(|j| tr.xhat_of(j)).collect();
        let all: Vec<&[f64]> = xs.iter().map(|x| x.as_slice()).collect();
        let series = xs
            .iter()
            .enumerate()
            .map(|(j, x)| {
                // No precomposed x-hat glyph: the panel's title says these are estimates.
                let name = l
                    .estimates
                    .get(j)
                    .cloned()
                    .unwrap_or_else(|| format!("x{j}"));
                (name, decimate(&tr.t, x), COLOURS[j % 6], Stroke::Solid)
            })
            .collect();
        let last = panels(tr) - 1;
        panel(
            &areas[last],
            k,
            "estimated states",
            TIME,
            "estimate",
            t_span,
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

/// The mean of each 2×2 block of an RGB image of 2w × 2h pixels: w × h pixels.
fn downsample_2x(big: &[u8], w: usize, h: usize) -> Vec<u8> {
    let mut small = vec![0u8; w * h * 3];
    let bw = 2 * w;
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let at = |yy: usize, xx: usize| big[(yy * bw + xx) * 3 + c] as u32;
                let sum = at(2 * y, 2 * x)
                    + at(2 * y, 2 * x + 1)
                    + at(2 * y + 1, 2 * x)
                    + at(2 * y + 1, 2 * x + 1);
                small[(y * w + x) * 3 + c] = ((sum + 2) / 4) as u8;
            }
        }
    }
    small
}

/// A figure drawn at scale `k` (1 for SVG, 2 for the oversampled PNG).
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>, k: u32) -> Result<(), String>;
}

struct RunFigure<'a> {
    tr: &'a Trace,
    labels: &'a Labels<'a>,
}

impl Figure for RunFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>, k: u32) -> Result<(), String> {
        draw(root, k, self.tr, self.labels)
    }
}

/// Writes a figure of w × h pixels to `path`: PNG for `.png`, SVG for `.svg`. A PNG is
/// drawn at twice its size and averaged down 2×2, which anti-aliases its lines and text
/// (the bitmap backend draws neither smoothed); an SVG is smoothed by its viewer.
fn render(path: &Path, (w, h): (u32, u32), fig: &impl Figure) -> Result<(), String> {
    check_extension(path)?;
    // The backends report a path they cannot write as a debug dump: open it here first
    // for a plain message.
    std::fs::File::create(path).map_err(|e| e.to_string())?;
    register_font();
    let svg = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    if svg {
        return fig.draw(SVGBackend::new(path, (w, h)).into_drawing_area(), 1);
    }
    let mut big = vec![0u8; (4 * w * h * 3) as usize];
    fig.draw(
        BitMapBackend::with_buffer(&mut big, (2 * w, 2 * h)).into_drawing_area(),
        2,
    )?;
    let small = downsample_2x(&big, w as usize, h as usize);
    let mut out = BitMapBackend::new(path, (w, h));
    out.blit_bitmap((0, 0), (w, h), &small)
        .map_err(|e| e.to_string())?;
    out.present().map_err(|e| e.to_string())
}

/// Writes the figure of `tr` to `path` (PNG or SVG by the extension).
pub fn plot(path: &Path, tr: &Trace, labels: &Labels) -> Result<(), String> {
    let size = (1000u32, 260 * panels(tr) as u32 + 40);
    render(path, size, &RunFigure { tr, labels })
}

/// One channel's Bode curves.
pub struct BodeCurve {
    /// Legend name (`y1 ← u1`, or the model's output and input names).
    pub name: String,
    /// Magnitude, dB.
    pub mag_db: Vec<f64>,
    /// Unwrapped phase, degrees.
    pub phase_deg: Vec<f64>,
}

/// A Bode figure: the magnitude and phase panels on a log-frequency axis, with the 0 dB
/// and −180° lines and, for a loop, its crossover frequencies marked.
pub struct BodeFigure<'a> {
    /// Figure title.
    pub title: &'a str,
    /// Frequencies, rad/s.
    pub w: &'a [f64],
    /// The channels.
    pub curves: Vec<BodeCurve>,
    /// Gain-crossover frequency (rad/s) with its label, drawn on both panels.
    pub wcp: Option<(f64, String)>,
    /// Phase-crossover frequency with its label.
    pub wcg: Option<(f64, String)>,
    /// A MIMO model's singular values in dB, one series per σ_i (largest first), drawn in
    /// a third panel.
    pub sigma_db: Vec<Vec<f64>>,
}

impl Figure for BodeFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>, k: u32) -> Result<(), String> {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
        root.fill(&WHITE).map_err(e)?;
        let root = root
            .titled(self.title, ("sans-serif", (20 * k) as i32))
            .map_err(e)?;
        let panels = if self.sigma_db.is_empty() { 2 } else { 3 };
        let areas = root.split_evenly((panels, 1));
        let lw: Vec<f64> = self.w.iter().map(|w| w.log10()).collect();
        let span = (lw[0], *lw.last().unwrap_or(&lw[0]));
        let x = XAxis {
            desc: "frequency (rad/s)",
            log: true,
        };
        let grey = RGBColor(120, 120, 120);
        for (pi, (caption, y_desc)) in [("magnitude", "dB"), ("phase", "degrees")]
            .into_iter()
            .enumerate()
        {
            let data: Vec<&[f64]> = self
                .curves
                .iter()
                .map(|c| {
                    if pi == 0 {
                        &c.mag_db[..]
                    } else {
                        &c.phase_deg[..]
                    }
                })
                .collect();
            let (lo, hi) = range(&data);
            let mut series: Vec<Series> = self
                .curves
                .iter()
                .zip(&data)
                .enumerate()
                .map(|(i, (c, d))| {
                    let pts = lw.iter().copied().zip(d.iter().copied()).collect();
                    (c.name.clone(), pts, COLOURS[i % 6], Stroke::Solid)
                })
                .collect();
            let level = if pi == 0 { 0.0 } else { -180.0 };
            if (lo..=hi).contains(&level) {
                let name = if pi == 0 { "0 dB" } else { "-180°" };
                series.push((
                    name.into(),
                    vec![(span.0, level), (span.1, level)],
                    grey,
                    Stroke::Dashed,
                ));
            }
            for (mark, colour) in [(&self.wcp, COLOURS[1]), (&self.wcg, COLOURS[3])] {
                let Some((wc, label)) = mark else { continue };
                let lx = wc.log10();
                if lx >= span.0 && lx <= span.1 {
                    series.push((
                        label.clone(),
                        vec![(lx, lo), (lx, hi)],
                        colour,
                        Stroke::Dashed,
                    ));
                }
            }
            panel(&areas[pi], k, caption, x, y_desc, span, (lo, hi), series)?;
        }
        if !self.sigma_db.is_empty() {
            let data: Vec<&[f64]> = self.sigma_db.iter().map(|v| &v[..]).collect();
            let series = self
                .sigma_db
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    let pts = lw.iter().copied().zip(v.iter().copied()).collect();
                    (format!("σ{}", i + 1), pts, COLOURS[i % 6], Stroke::Solid)
                })
                .collect();
            panel(
                &areas[2],
                k,
                "singular values",
                x,
                "dB",
                span,
                range(&data),
                series,
            )?;
        }
        root.present().map_err(e)?;
        Ok(())
    }
}

/// One curve or marker set of a [`PlaneFigure`] panel.
pub struct PlaneSeries {
    /// Legend name.
    pub name: String,
    /// The points (x, y).
    pub pts: Vec<(f64, f64)>,
    /// Colour index (0–5), or `None` for grey.
    pub colour: Option<usize>,
    /// `line`, `dashed`, `cross` or `circle`.
    pub kind: &'static str,
}

/// One panel of a [`PlaneFigure`].
pub struct PlanePanel {
    /// Caption.
    pub caption: String,
    /// Horizontal axis label.
    pub x_desc: &'static str,
    /// Vertical axis label.
    pub y_desc: &'static str,
    /// Whether x holds log₁₀ of a frequency (ticks labelled with the frequency).
    pub x_log: bool,
    /// The series.
    pub series: Vec<PlaneSeries>,
    /// The plotted ranges (x, y), or `None` for the data's.
    pub range: Option<((f64, f64), (f64, f64))>,
}

/// A figure of panels of curves and markers on linear (or log-frequency) axes: Nyquist
/// diagrams, root loci, sensitivity magnitudes.
pub struct PlaneFigure {
    /// Figure title.
    pub title: String,
    /// The panels, stacked.
    pub panels: Vec<PlanePanel>,
}

impl Figure for PlaneFigure {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>, k: u32) -> Result<(), String> {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
        root.fill(&WHITE).map_err(e)?;
        let root = root
            .titled(&self.title, ("sans-serif", (20 * k) as i32))
            .map_err(e)?;
        let areas = root.split_evenly((self.panels.len().max(1), 1));
        for (p, area) in self.panels.iter().zip(&areas) {
            let xs: Vec<f64> = p
                .series
                .iter()
                .flat_map(|s| s.pts.iter().map(|q| q.0))
                .collect();
            let ys: Vec<f64> = p
                .series
                .iter()
                .flat_map(|s| s.pts.iter().map(|q| q.1))
                .collect();
            let (xr, yr) = p.range.unwrap_or((range(&[&xs]), range(&[&ys])));
            let series = p
                .series
                .iter()
                .map(|s| {
                    let colour = s.colour.map_or(RGBColor(120, 120, 120), |c| COLOURS[c % 6]);
                    let stroke = match s.kind {
                        "dashed" => Stroke::Dashed,
                        "cross" => Stroke::Cross,
                        "circle" => Stroke::Circle,
                        _ => Stroke::Solid,
                    };
                    (s.name.clone(), s.pts.clone(), colour, stroke)
                })
                .collect();
            let x = XAxis {
                desc: p.x_desc,
                log: p.x_log,
            };
            panel(area, k, &p.caption, x, p.y_desc, xr, yr, series)?;
        }
        root.present().map_err(e)?;
        Ok(())
    }
}

/// Writes a [`PlaneFigure`] to `path` (PNG or SVG by the extension).
pub fn plane_plot(path: &Path, fig: &PlaneFigure) -> Result<(), String> {
    render(path, (1000, 420 * fig.panels.len().max(1) as u32 + 40), fig)
}

/// Writes a Bode figure to `path` (PNG or SVG by the extension).
pub fn bode_plot(path: &Path, fig: &BodeFigure) -> Result<(), String> {
    let h = if fig.sigma_db.is_empty() { 600 } else { 880 };
    render(path, (1000, h), fig)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hard_edge_comes_out_smoothed() {
        // A 4×2 image: black, black, white, white per row, with the edge inside the
        // second 2×2 block when shifted by one column: [b, w | w, w] → grey, white.
        let px = |v: u8| [v, v, v];
        let row: Vec<u8> = [0u8, 255, 255, 255].iter().flat_map(|&v| px(v)).collect();
        let big = [row.clone(), row].concat();
        let small = downsample_2x(&big, 2, 1);
        assert_eq!(small, vec![128, 128, 128, 255, 255, 255]);
    }

    #[test]
    fn ticks_drop_a_trailing_zero() {
        assert_eq!(tick(&20.0), "20");
        assert_eq!(tick(&0.25), "0.25");
        assert_eq!(tick(&-1e-14), "0");
        assert_eq!(tick(&2.5e-5), "2.5e-5");
    }
}
