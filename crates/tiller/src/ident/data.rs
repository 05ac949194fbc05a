//! Input–output data for identification: from a CSV log, with mean or linear trend
//! removal, estimation/validation split and decimation.

use crate::error::IdentError;
use crate::signal::CsvTable;

/// Sampled input–output data: `nu` input and `ny` output signals of equal length at a
/// uniform sample time.
#[derive(Clone, Debug, PartialEq)]
pub struct IdData {
    ts: f64,
    u: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    u_names: Vec<String>,
    y_names: Vec<String>,
}

/// A column of a CSV log: by its header name, or by its 1-based position.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Column {
    /// The header name.
    Name(String),
    /// 1-based position.
    Index(usize),
}

impl Column {
    /// Reads a command-line choice: a header name, or else a 1-based index when it is all
    /// digits. A name wins over an index (a column named `2` is that column).
    pub fn parse(s: &str) -> Column {
        match s.parse::<usize>() {
            Ok(i) if !s.starts_with('+') => Column::Index(i),
            _ => Column::Name(s.to_string()),
        }
    }

    fn resolve(&self, table: &CsvTable) -> Result<usize, IdentError> {
        let columns = || table.names().join(", ");
        match self {
            Column::Name(n) => table.find(n).ok_or_else(|| IdentError::NoColumn {
                name: n.clone(),
                columns: columns(),
            }),
            Column::Index(i) => {
                if let Some(j) = table.find(&i.to_string()) {
                    return Ok(j);
                }
                if *i >= 1 && *i <= table.names().len() {
                    Ok(i - 1)
                } else {
                    Err(IdentError::NoColumn {
                        name: format!("{i} (by position: the header has {})", table.names().len()),
                        columns: columns(),
                    })
                }
            }
        }
    }
}

/// How to remove a trend before estimation (MATLAB's `detrend`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Detrend {
    /// Keep the data as they are.
    None,
    /// Subtract each signal's mean (the bench thesis's y − mean(y)).
    Mean,
    /// Subtract each signal's least-squares line a + b·k.
    Linear,
}

impl Detrend {
    /// `none`, `mean` or `linear`.
    pub fn parse(s: &str) -> Option<Detrend> {
        match s {
            "none" => Some(Detrend::None),
            "mean" => Some(Detrend::Mean),
            "linear" => Some(Detrend::Linear),
            _ => None,
        }
    }
}

/// The trend removed from each signal: value a + b·k at sample k (k counted from the
/// first sample of the data it was computed on; b = 0 for a mean).
#[derive(Clone, Debug, PartialEq)]
pub struct Trend {
    /// (a, b) per input.
    pub u: Vec<(f64, f64)>,
    /// (a, b) per output.
    pub y: Vec<(f64, f64)>,
}

fn line_fit(v: &[f64], how: Detrend) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    match how {
        Detrend::None => (0.0, 0.0),
        Detrend::Mean => (mean, 0.0),
        Detrend::Linear => {
            if v.len() < 2 {
                return (mean, 0.0);
            }
            // Centred abscissae keep the normal equations of a line well conditioned.
            let kc = (n - 1.0) / 2.0;
            let (mut sxy, mut sxx) = (0.0, 0.0);
            for (k, &x) in v.iter().enumerate() {
                let d = k as f64 - kc;
                sxy += d * (x - mean);
                sxx += d * d;
            }
            let b = sxy / sxx;
            (mean - b * kc, b)
        }
    }
}

impl IdData {
    /// Data from signals `u[i][k]` (input i, sample k) and `y[j][k]`, sampled every `ts`
    /// seconds; every signal must have the same length and finite samples. Names default
    /// to `u1…`, `y1…`.
    ///
    /// ```
    /// use tiller::ident::IdData;
    /// let d = IdData::new(0.1, vec![vec![1.0, 0.0, 1.0]], vec![vec![0.0, 0.5, 0.25]])?;
    /// assert_eq!((d.len(), d.nu(), d.ny()), (3, 1, 1));
    /// # Ok::<(), tiller::IdentError>(())
    /// ```
    pub fn new(ts: f64, u: Vec<Vec<f64>>, y: Vec<Vec<f64>>) -> Result<IdData, IdentError> {
        let u_names = (1..=u.len()).map(|i| format!("u{i}")).collect();
        let y_names = (1..=y.len()).map(|i| format!("y{i}")).collect();
        IdData::named(ts, u, y, u_names, y_names)
    }

    /// As [`IdData::new`], with the signals' names.
    pub fn named(
        ts: f64,
        u: Vec<Vec<f64>>,
        y: Vec<Vec<f64>>,
        u_names: Vec<String>,
        y_names: Vec<String>,
    ) -> Result<IdData, IdentError> {
        if !crate::lti::valid_ts(ts) {
            return Err(crate::ModelError::BadSampleTime(ts).into());
        }
        if y.is_empty() {
            return Err(IdentError::Structure(
                "the data need at least one output".into(),
            ));
        }
        let n = y[0].len();
        for (what, sig, names) in [("input", &u, &u_names), ("output", &y, &y_names)] {
            if names.len() != sig.len() {
                return Err(IdentError::Structure(format!(
                    "{} {what} names for {} {what}s",
                    names.len(),
                    sig.len()
                )));
            }
            for (s, name) in sig.iter().zip(names) {
                if s.len() != n {
                    return Err(IdentError::Length {
                        what: format!("{what} `{name}`"),
                        got: s.len(),
                        want: n,
                    });
                }
                if let Some(k) = s.iter().position(|v| !v.is_finite()) {
                    return Err(IdentError::NotFinite {
                        what: format!("{what} `{name}`"),
                        sample: k,
                        value: s[k],
                    });
                }
            }
        }
        Ok(IdData {
            ts,
            u,
            y,
            u_names,
            y_names,
        })
    }

    /// Data from the columns of a CSV log. The sample time is `ts` when given; otherwise
    /// it is read from a `t` or `time` column, which must then be uniform to 1e-6 relative
    /// (a `k` column is a sample index and gives no sample time). Errors name the column
    /// and the line.
    ///
    /// ```
    /// use tiller::ident::{Column, IdData};
    /// use tiller::signal::CsvTable;
    /// let t = CsvTable::parse("time,u,y\n0,1,0\n0.5,1,0.4\n1,0,0.7\n")?;
    /// let d = IdData::from_table(&t, &[Column::parse("u")], &[Column::parse("3")], None)?;
    /// assert_eq!(d.ts(), 0.5);
    /// assert_eq!(d.y(0), &[0.0, 0.4, 0.7]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn from_table(
        table: &CsvTable,
        u: &[Column],
        y: &[Column],
        ts: Option<f64>,
    ) -> Result<IdData, IdentError> {
        let (uj, yj, ts) = pick_columns(table, u, y, ts)?;
        let col = |j: &usize| table.column(*j).to_vec();
        let name = |j: &usize| table.names()[*j].clone();
        IdData::named(
            ts,
            uj.iter().map(col).collect(),
            yj.iter().map(col).collect(),
            uj.iter().map(name).collect(),
            yj.iter().map(name).collect(),
        )
    }

    /// [`IdData::from_table`] taking the table, whose columns are then moved, not copied
    /// (a 10⁶-row log is 8 MB a column).
    pub fn from_table_owned(
        table: CsvTable,
        u: &[Column],
        y: &[Column],
        ts: Option<f64>,
    ) -> Result<IdData, IdentError> {
        let (uj, yj, ts) = pick_columns(&table, u, y, ts)?;
        let (names, mut cols) = table.into_columns();
        let mut take = |j: &usize| std::mem::take(&mut cols[*j]);
        let (us, ys) = (
            uj.iter().map(&mut take).collect(),
            yj.iter().map(&mut take).collect(),
        );
        let name = |j: &usize| names[*j].clone();
        IdData::named(
            ts,
            us,
            ys,
            uj.iter().map(name).collect(),
            yj.iter().map(name).collect(),
        )
    }

    /// Sample time (s).
    pub fn ts(&self) -> f64 {
        self.ts
    }
    /// Samples per signal.
    pub fn len(&self) -> usize {
        self.y[0].len()
    }
    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Inputs.
    pub fn nu(&self) -> usize {
        self.u.len()
    }
    /// Outputs.
    pub fn ny(&self) -> usize {
        self.y.len()
    }
    /// Input i.
    pub fn u(&self, i: usize) -> &[f64] {
        &self.u[i]
    }
    /// Output i.
    pub fn y(&self, i: usize) -> &[f64] {
        &self.y[i]
    }
    /// Every input.
    pub fn inputs(&self) -> &[Vec<f64>] {
        &self.u
    }
    /// Every output.
    pub fn outputs(&self) -> &[Vec<f64>] {
        &self.y
    }
    /// Input names.
    pub fn u_names(&self) -> &[String] {
        &self.u_names
    }
    /// Output names.
    pub fn y_names(&self) -> &[String] {
        &self.y_names
    }

    /// Samples `from..to`.
    pub fn slice(&self, from: usize, to: usize) -> IdData {
        let cut = |s: &Vec<Vec<f64>>| s.iter().map(|v| v[from..to].to_vec()).collect();
        IdData {
            ts: self.ts,
            u: cut(&self.u),
            y: cut(&self.y),
            u_names: self.u_names.clone(),
            y_names: self.y_names.clone(),
        }
    }

    /// Splits off the last ⌊`fraction`·N⌋ samples for validation (MATLAB users split
    /// `data(1:k)` and `data(k+1:end)` the same way): `(estimation, validation)`.
    /// `fraction` must lie in [0, 1); 0 gives no validation part.
    pub fn split(&self, fraction: f64) -> Result<(IdData, Option<IdData>), IdentError> {
        self.clone().into_split(fraction)
    }

    /// [`IdData::split`] taking the data: the estimation part keeps their buffers and only
    /// the validation part is copied.
    pub fn into_split(mut self, fraction: f64) -> Result<(IdData, Option<IdData>), IdentError> {
        if !(0.0..1.0).contains(&fraction) {
            return Err(IdentError::Range {
                name: "validation fraction",
                value: fraction,
                range: "[0, 1)",
            });
        }
        let n = self.len();
        let nv = (fraction * n as f64).floor() as usize;
        if nv == 0 {
            return Ok((self, None));
        }
        let cut = |s: &mut Vec<Vec<f64>>| s.iter_mut().map(|v| v.split_off(n - nv)).collect();
        let val = IdData {
            ts: self.ts,
            u: cut(&mut self.u),
            y: cut(&mut self.y),
            u_names: self.u_names.clone(),
            y_names: self.y_names.clone(),
        };
        Ok((self, Some(val)))
    }

    /// The trend of each signal ([`Detrend`]), computed on these data.
    pub fn trend(&self, how: Detrend) -> Trend {
        Trend {
            u: self.u.iter().map(|v| line_fit(v, how)).collect(),
            y: self.y.iter().map(|v| line_fit(v, how)).collect(),
        }
    }

    /// These data with `trend` removed; sample 0 of these data is sample `offset` of the
    /// data the trend was computed on (the validation part continues the line of the
    /// estimation part).
    pub fn detrended(&self, trend: &Trend, offset: usize) -> IdData {
        let mut d = self.clone();
        d.detrend(trend, offset);
        d
    }

    /// [`IdData::detrended`] in place (no trend, as [`Detrend::None`] gives, leaves the
    /// samples untouched).
    pub fn detrend(&mut self, trend: &Trend, offset: usize) {
        let sub = |s: &mut Vec<Vec<f64>>, tr: &[(f64, f64)]| {
            for (v, &(a, b)) in s.iter_mut().zip(tr) {
                if a == 0.0 && b == 0.0 {
                    continue;
                }
                for (k, x) in v.iter_mut().enumerate() {
                    *x -= a + b * (k + offset) as f64;
                }
            }
        };
        sub(&mut self.u, &trend.u);
        sub(&mut self.y, &trend.y);
    }

    /// Every `q`-th sample after an anti-aliasing low-pass filter, at sample time q·Ts.
    /// The filter is a linear-phase FIR (a Hamming-windowed sinc of 20q + 1 taps, cutoff
    /// at the new Nyquist frequency π/(q·Ts), unit DC gain), applied centred so that it
    /// adds no delay; near both ends the window is renormalised over the samples that
    /// exist. `q = 1` returns the data unchanged.
    pub fn decimate(&self, q: usize) -> Result<IdData, IdentError> {
        if q == 0 {
            return Err(IdentError::Range {
                name: "decimation factor",
                value: 0.0,
                range: "the integers >= 1",
            });
        }
        if q == 1 {
            return Ok(self.clone());
        }
        let half = 10 * q;
        let taps: Vec<f64> = (0..=2 * half)
            .map(|i| {
                let x = i as f64 - half as f64;
                let sinc = if x == 0.0 {
                    1.0 / q as f64
                } else {
                    (std::f64::consts::PI * x / q as f64).sin() / (std::f64::consts::PI * x)
                };
                let w =
                    0.54 - 0.46 * (2.0 * std::f64::consts::PI * i as f64 / (2 * half) as f64).cos();
                sinc * w
            })
            .collect();
        let filt = |v: &Vec<f64>| -> Vec<f64> {
            let n = v.len();
            (0..n)
                .step_by(q)
                .map(|k| {
                    let (mut acc, mut wsum) = (0.0, 0.0);
                    for (i, &h) in taps.iter().enumerate() {
                        let j = k as isize + i as isize - half as isize;
                        if j >= 0 && (j as usize) < n {
                            acc += h * v[j as usize];
                            wsum += h;
                        }
                    }
                    acc / wsum
                })
                .collect()
        };
        IdData::named(
            self.ts * q as f64,
            self.u.iter().map(filt).collect(),
            self.y.iter().map(filt).collect(),
            self.u_names.clone(),
            self.y_names.clone(),
        )
    }
}

/// The input and output columns of `table` (each used once, the time column by neither)
/// and the sample time.
fn pick_columns(
    table: &CsvTable,
    u: &[Column],
    y: &[Column],
    ts: Option<f64>,
) -> Result<(Vec<usize>, Vec<usize>, f64), IdentError> {
    let mut used: Vec<usize> = Vec::new();
    let mut pick = |c: &Column| -> Result<usize, IdentError> {
        let j = c.resolve(table)?;
        if used.contains(&j) {
            return Err(IdentError::ColumnTwice {
                name: table.names()[j].clone(),
            });
        }
        used.push(j);
        Ok(j)
    };
    let uj = u.iter().map(&mut pick).collect::<Result<Vec<_>, _>>()?;
    let yj = y.iter().map(&mut pick).collect::<Result<Vec<_>, _>>()?;
    let time = table
        .names()
        .iter()
        .position(|n| n.eq_ignore_ascii_case("t") || n.eq_ignore_ascii_case("time"));
    if let Some(tj) = time
        && used.contains(&tj)
    {
        return Err(IdentError::ColumnTwice {
            name: table.names()[tj].clone(),
        });
    }
    let ts = match (ts, time) {
        (Some(ts), _) => ts,
        (None, Some(tj)) => uniform_step(table, tj)?,
        (None, None) => return Err(IdentError::NoSampleTime),
    };
    Ok((uj, yj, ts))
}

/// The step of a time column, checked uniform to 1e-6 relative.
fn uniform_step(table: &CsvTable, tj: usize) -> Result<f64, IdentError> {
    let t = table.column(tj);
    if t.len() < 2 {
        return Err(IdentError::NoSampleTime);
    }
    let mean = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    for k in 1..t.len() {
        let dt = t[k] - t[k - 1];
        if mean.is_nan() || mean <= 0.0 || (dt - mean).abs() > 1e-6 * mean {
            // Nine digits: the message shows 0.2, not 0.19999999999999998.
            let r9 = |x: f64| format!("{x:.8e}").parse::<f64>().unwrap_or(x);
            return Err(IdentError::NonUniformTime {
                line: table.line_of(k),
                dt: r9(dt),
                mean: r9(mean),
            });
        }
    }
    Ok(mean)
}
