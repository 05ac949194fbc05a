//! Signals over time that the simulator reads and writes, below both [`crate::sim`] and
//! [`crate::metrics`]: [`Profile`] (steps, ramps and CSV samples for references,
//! disturbances and open-loop inputs), [`Trace`] (a recorded run) and [`Sink`] (whatever
//! receives a run's samples: a trace, running indices, a CSV writer, the [`Envelope`] a
//! figure of a long run needs).

use crate::error::SimError;

mod csv;
pub use csv::{CsvTable, parse_f64};

/// A piecewise signal over time, for references and input disturbances: breakpoints
/// `t_i` with a value `v_i` and a slope `s_i`, and from each breakpoint until the next,
/// r(t) = v_i + s_i (t − t_i). Profile have zero slopes, a ramp a nonzero one, and samples
/// read from a CSV are steps held until the next sample (zero-order hold). Before the
/// first breakpoint the signal is zero.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    /// (t, value, slope), strictly increasing in t.
    pub(crate) points: Vec<(f64, Vec<f64>, Vec<f64>)>,
}

impl Profile {
    /// Piecewise-constant steps `(t, r)`, each holding from its time on; every `r` must
    /// have `p` entries and the times must strictly increase.
    ///
    /// ```
    /// use tiller::sim::Profile;
    /// let r = Profile::steps(vec![(0.0, vec![1.0]), (2.0, vec![0.5])], 1)?;
    /// assert_eq!(r.at(1.0), vec![1.0]);
    /// assert_eq!(r.at(2.0), vec![0.5]);
    /// # Ok::<(), tiller::SimError>(())
    /// ```
    pub fn steps(points: Vec<(f64, Vec<f64>)>, p: usize) -> Result<Profile, SimError> {
        Profile::ramps(
            points
                .into_iter()
                .map(|(t, r)| {
                    let z = vec![0.0; r.len()];
                    (t, r, z)
                })
                .collect(),
            p,
        )
    }

    /// Piecewise-linear segments `(t, r, slope)`: from t on, r + slope·(τ − t) until the
    /// next segment (slopes in units per second).
    ///
    /// ```
    /// use tiller::sim::Profile;
    /// // A ramp of 0.5/s from t = 1 that stops (holds 2.0) at t = 5.
    /// let r = Profile::ramps(vec![(1.0, vec![0.0], vec![0.5]), (5.0, vec![2.0], vec![0.0])], 1)?;
    /// assert_eq!(r.at(3.0), vec![1.0]);
    /// assert_eq!(r.at(9.0), vec![2.0]);
    /// # Ok::<(), tiller::SimError>(())
    /// ```
    pub fn ramps(points: Vec<(f64, Vec<f64>, Vec<f64>)>, p: usize) -> Result<Profile, SimError> {
        for (i, (t, r, s)) in points.iter().enumerate() {
            if r.len() != p || s.len() != p {
                return Err(SimError::ProfileWidth {
                    entry: i,
                    got: if r.len() != p { r.len() } else { s.len() },
                    want: p,
                });
            }
            if !t.is_finite() || r.iter().chain(s).any(|v| !v.is_finite()) {
                return Err(SimError::ProfileNotFinite { entry: i });
            }
            if i > 0 && *t <= points[i - 1].0 {
                return Err(SimError::ProfileOrder {
                    entry: i,
                    t: *t,
                    prev: points[i - 1].0,
                });
            }
        }
        Ok(Profile { points })
    }

    /// Samples from CSV text: a header row naming a `t` column and `p` value columns (every
    /// column but `t`, in order), then one row per sample, each held until the next. Blank
    /// lines and lines starting with `#` are skipped. Errors name the line.
    ///
    /// ```
    /// use tiller::sim::Profile;
    /// let r = Profile::from_csv("t,r_1\n0,0\n0.5,1\n1,0.25\n", 1)?;
    /// assert_eq!(r.at(0.7), vec![1.0]);
    /// # Ok::<(), tiller::SimError>(())
    /// ```
    pub fn from_csv(text: &str, p: usize) -> Result<Profile, SimError> {
        let table = CsvTable::parse(text)?;
        let names = table.names();
        let tcol = names
            .iter()
            .position(|n| n.eq_ignore_ascii_case("t") || n.eq_ignore_ascii_case("time"))
            .ok_or_else(|| SimError::CsvNoTime {
                line: table.header_line(),
                header: names.join(","),
            })?;
        if names.len() != p + 1 {
            return Err(SimError::CsvColumns {
                line: table.header_line(),
                got: names.len() - 1,
                want: p,
            });
        }
        let t = table.column(tcol);
        let mut points: Vec<(f64, Vec<f64>)> = Vec::with_capacity(table.rows());
        for (k, &tk) in t.iter().enumerate() {
            if k > 0 && tk <= t[k - 1] {
                return Err(SimError::CsvOrder {
                    line: table.line_of(k),
                    t: tk,
                    prev: t[k - 1],
                });
            }
            let vals = (0..names.len())
                .filter(|&j| j != tcol)
                .map(|j| table.column(j)[k])
                .collect();
            points.push((tk, vals));
        }
        Profile::steps(points, p)
    }

    /// No signal (zero: a regulator, or no disturbance).
    pub fn none() -> Profile {
        Profile { points: Vec::new() }
    }

    /// True when the signal is zero throughout.
    pub fn is_none(&self) -> bool {
        self.points.is_empty()
    }

    /// The breakpoint times.
    pub fn times(&self) -> impl Iterator<Item = f64> + '_ {
        self.points.iter().map(|(t, _, _)| *t)
    }

    /// True when every segment is flat (steps only): then step metrics apply.
    pub fn is_steps(&self) -> bool {
        self.points
            .iter()
            .all(|(_, _, s)| s.iter().all(|v| *v == 0.0))
    }

    /// The value at time t.
    pub fn at(&self, t: f64) -> Vec<f64> {
        let width = self.points.first().map_or(0, |p| p.1.len());
        let mut out = vec![0.0; width];
        self.fill(&mut Cursor::new(), t, &mut out);
        out
    }

    /// out ← r(t), for nondecreasing t along a run. The cursor remembers the segment, so a
    /// run of N samples over P breakpoints costs O(N + P), not O(N·P), and it skips the
    /// work while a flat segment (a step) lasts.
    #[inline(always)]
    pub(crate) fn fill(&self, cur: &mut Cursor, t: f64, out: &mut [f64]) {
        // Half a nanosecond of slack so a step at t = k·Ts lands on sample k despite roundoff.
        if t + 5e-10 >= cur.until {
            self.fill_segment(cur, t, out);
        }
    }

    /// [`Profile::fill`] past the time until which the last values hold.
    #[inline(never)]
    fn fill_segment(&self, cur: &mut Cursor, t: f64, out: &mut [f64]) {
        let tt = t + 5e-10;
        let due = |i: usize| self.points.get(i).is_some_and(|p| p.0 <= tt);
        if !due(cur.i) {
            // Before the first breakpoint: zero until it.
            out.fill(0.0);
            cur.until = self.points.first().map_or(f64::INFINITY, |p| p.0);
            return;
        }
        while due(cur.i + 1) {
            cur.i += 1;
        }
        let (t0, v, s) = &self.points[cur.i];
        let flat = s.iter().all(|x| *x == 0.0);
        for ((o, v), s) in out.iter_mut().zip(v).zip(s) {
            *o = if *s == 0.0 { *v } else { v + s * (t - t0) };
        }
        cur.until = match (flat, self.points.get(cur.i + 1)) {
            (false, _) => f64::NEG_INFINITY,
            (true, Some(next)) => next.0,
            (true, None) => f64::INFINITY,
        };
    }
}

/// Where a run is in a [`Profile`]: the segment, and the time until which the values
/// written last still hold (−∞: recompute every sample).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Cursor {
    i: usize,
    until: f64,
}

impl Cursor {
    pub(crate) fn new() -> Cursor {
        Cursor {
            i: 0,
            until: f64::NEG_INFINITY,
        }
    }
}

/// A simulated run, sample by sample, row-major (sample k of signal i at `k * width + i`).
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Sample times.
    pub t: Vec<f64>,
    /// References, N×(references).
    pub r: Vec<f64>,
    /// Outputs, N×p.
    pub y: Vec<f64>,
    /// Controls, N×m.
    pub u: Vec<f64>,
    /// States, N×n.
    pub x: Vec<f64>,
    /// The controller's output estimate ŷ(k|k−1), N×p, when it has an observer (else empty).
    pub yhat: Vec<f64>,
    /// The controller's state estimate x̂(k|k−1), N×`nxhat` (else empty).
    pub xhat: Vec<f64>,
    /// Entries of x̂ per sample (0 without an observer).
    pub nxhat: usize,
    /// (n, m, p, references).
    pub dims: (usize, usize, usize, usize),
}

impl Trace {
    /// Samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// True when no sample was taken.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    fn column(v: &[f64], width: usize, i: usize) -> Vec<f64> {
        v.iter().skip(i).step_by(width.max(1)).copied().collect()
    }
    /// Output i over time.
    pub fn y_of(&self, i: usize) -> Vec<f64> {
        Self::column(&self.y, self.dims.2, i)
    }
    /// Control i over time.
    pub fn u_of(&self, i: usize) -> Vec<f64> {
        Self::column(&self.u, self.dims.1, i)
    }
    /// State i over time.
    pub fn x_of(&self, i: usize) -> Vec<f64> {
        Self::column(&self.x, self.dims.0, i)
    }
    /// Reference i over time.
    pub fn r_of(&self, i: usize) -> Vec<f64> {
        Self::column(&self.r, self.dims.3, i)
    }
    /// Output estimate i over time (empty without an observer).
    pub fn yhat_of(&self, i: usize) -> Vec<f64> {
        if self.yhat.is_empty() {
            return Vec::new();
        }
        Self::column(&self.yhat, self.dims.2, i)
    }
    /// State estimate i over time (empty without an observer).
    pub fn xhat_of(&self, i: usize) -> Vec<f64> {
        if self.xhat.is_empty() {
            return Vec::new();
        }
        Self::column(&self.xhat, self.nxhat, i)
    }
}

/// Receives every sample of a run: the time, the reference, the measured output (with
/// measurement noise when there is any), the control and the state.
pub trait Sink {
    /// Sample k at time t.
    fn sample(&mut self, t: f64, r: &[f64], y: &[f64], u: &[f64], x: &[f64]);
    /// The controller's estimates ŷ(k|k−1) and x̂(k|k−1) at sample k, handed just before
    /// [`Sink::sample`] of the same k when the controller has an observer. Ignored unless
    /// the sink wants them.
    fn estimate(&mut self, _yhat: &[f64], _xhat: &[f64]) {}
    /// True when the sink records [`Sink::estimate`] (so a run computes ŷ only then).
    fn wants_estimates(&self) -> bool {
        false
    }
}

impl Trace {
    /// An empty trace for a run of `n_steps` samples (storage reserved up front).
    pub fn with_capacity(dims: (usize, usize, usize, usize), n_steps: usize) -> Trace {
        let (n, m, p, nr) = dims;
        Trace {
            t: Vec::with_capacity(n_steps),
            r: Vec::with_capacity(n_steps * nr),
            y: Vec::with_capacity(n_steps * p),
            u: Vec::with_capacity(n_steps * m),
            x: Vec::with_capacity(n_steps * n),
            yhat: Vec::new(),
            xhat: Vec::new(),
            nxhat: 0,
            dims,
        }
    }
}

impl Sink for Trace {
    fn sample(&mut self, t: f64, r: &[f64], y: &[f64], u: &[f64], x: &[f64]) {
        self.t.push(t);
        self.r.extend_from_slice(r);
        self.y.extend_from_slice(y);
        self.u.extend_from_slice(u);
        self.x.extend_from_slice(x);
    }
    fn wants_estimates(&self) -> bool {
        true
    }
    fn estimate(&mut self, yhat: &[f64], xhat: &[f64]) {
        if self.yhat.capacity() == 0 {
            let n = self.t.capacity();
            self.yhat.reserve(n * yhat.len());
            self.xhat.reserve(n * xhat.len());
        }
        self.nxhat = xhat.len();
        self.yhat.extend_from_slice(yhat);
        self.xhat.extend_from_slice(xhat);
    }
}

/// Bytes a [`Trace`] of `n_steps` samples takes: per sample the time, `nr` references,
/// `p` outputs, `m` controls, `n` states and, with an observer, `p` output and `nxhat`
/// state estimates (8 bytes each). A caller can refuse a run whose trace would not fit
/// before starting it, and stream it instead ([`CsvWriter`],
/// [`crate::metrics::RunningIndices`]).
pub fn trace_bytes(dims: (usize, usize, usize, usize), nxhat: usize, n_steps: usize) -> u128 {
    let (n, m, p, nr) = dims;
    let per = 1 + nr + p + m + n + if nxhat > 0 { p + nxhat } else { 0 };
    per as u128 * 8 * n_steps as u128
}

/// Streams every sample of a run to CSV text as it comes, so a run of any length is kept
/// whole in bounded memory: columns `t`, `r_i`, `y_i`, `yhat_i` (with an observer), `u_i`,
/// `x_i`, numbers in Rust's shortest round-trip form (`tiller simulate --csv`). Rows go
/// through the writer's buffer; [`CsvWriter::finish`] flushes, and the first write error
/// is kept and reported there (a sink cannot fail mid-run).
///
/// ```
/// use tiller::signal::{CsvWriter, Sink};
/// let mut w = CsvWriter::new(Vec::new(), (1, 1, 1, 1), false)?;
/// w.sample(0.0, &[1.0], &[0.5], &[0.25], &[2.0]);
/// let text = String::from_utf8(w.finish()?).unwrap();
/// assert_eq!(text, "t,r_0,y_0,u_0,x_0\n0,1,0.5,0.25,2\n");
/// # Ok::<(), std::io::Error>(())
/// ```
pub struct CsvWriter<W: std::io::Write> {
    out: std::io::BufWriter<W>,
    estimates: bool,
    yhat: Vec<f64>,
    row: String,
    err: Option<std::io::Error>,
    flush_rows: bool,
}

impl<W: std::io::Write> CsvWriter<W> {
    /// A writer for samples of `dims` = (n, m, p, references); `estimates` adds the
    /// `yhat_i` columns (the controller has an observer). Writes the header.
    pub fn new(
        out: W,
        dims: (usize, usize, usize, usize),
        estimates: bool,
    ) -> std::io::Result<CsvWriter<W>> {
        use std::io::Write as _;
        let (n, m, p, nr) = dims;
        let mut out = std::io::BufWriter::with_capacity(1 << 16, out);
        let mut head = vec!["t".to_string()];
        head.extend((0..nr).map(|i| format!("r_{i}")));
        head.extend((0..p).map(|i| format!("y_{i}")));
        if estimates {
            head.extend((0..p).map(|i| format!("yhat_{i}")));
        }
        head.extend((0..m).map(|i| format!("u_{i}")));
        head.extend((0..n).map(|i| format!("x_{i}")));
        writeln!(out, "{}", head.join(","))?;
        Ok(CsvWriter {
            out,
            estimates,
            yhat: vec![0.0; if estimates { p } else { 0 }],
            row: String::new(),
            err: None,
            flush_rows: false,
        })
    }

    /// Flushes each row as it is written: a log that is complete up to the last sample
    /// whatever ends the process (a HIL or real-time run, slow next to the write).
    pub fn flush_each_row(&mut self) {
        self.flush_rows = true;
    }

    /// Flushes the rows and hands back the writer, or the first error met.
    pub fn finish(mut self) -> std::io::Result<W> {
        if let Some(e) = self.err.take() {
            return Err(e);
        }
        self.out.into_inner().map_err(|e| e.into_error())
    }
}

impl<W: std::io::Write> Sink for CsvWriter<W> {
    fn sample(&mut self, t: f64, r: &[f64], y: &[f64], u: &[f64], x: &[f64]) {
        use std::fmt::Write as _;
        use std::io::Write as _;
        if self.err.is_some() {
            return;
        }
        self.row.clear();
        let _ = write!(self.row, "{t}");
        let est: &[f64] = if self.estimates { &self.yhat } else { &[] };
        for v in r.iter().chain(y).chain(est).chain(u).chain(x) {
            let _ = write!(self.row, ",{v}");
        }
        self.row.push('\n');
        let mut wrote = self.out.write_all(self.row.as_bytes());
        if self.flush_rows && wrote.is_ok() {
            wrote = self.out.flush();
        }
        if let Err(e) = wrote {
            self.err = Some(e);
        }
    }
    fn estimate(&mut self, yhat: &[f64], _xhat: &[f64]) {
        if self.estimates {
            self.yhat.copy_from_slice(yhat);
        }
    }
    fn wants_estimates(&self) -> bool {
        self.estimates
    }
}

/// Hands every sample to two sinks (nest it for more): a run kept whole and streamed to a
/// file at once, or indices computed while the samples go to a CSV.
pub struct Tee<'a, A: Sink + ?Sized, B: Sink + ?Sized>(pub &'a mut A, pub &'a mut B);

impl<A: Sink + ?Sized, B: Sink + ?Sized> Sink for Tee<'_, A, B> {
    #[inline]
    fn sample(&mut self, t: f64, r: &[f64], y: &[f64], u: &[f64], x: &[f64]) {
        self.0.sample(t, r, y, u, x);
        self.1.sample(t, r, y, u, x);
    }
    fn estimate(&mut self, yhat: &[f64], xhat: &[f64]) {
        if self.0.wants_estimates() {
            self.0.estimate(yhat, xhat);
        }
        if self.1.wants_estimates() {
            self.1.estimate(yhat, xhat);
        }
    }
    fn wants_estimates(&self) -> bool {
        self.0.wants_estimates() || self.1.wants_estimates()
    }
}

/// A sink that keeps nothing (the sink of a run wanted only for its side effects).
impl Sink for () {
    #[inline]
    fn sample(&mut self, _t: f64, _r: &[f64], _y: &[f64], _u: &[f64], _x: &[f64]) {}
}

/// Keeps a run's envelope for a figure in bounded memory: the samples are grouped in
/// `buckets` consecutive buckets and each bucket kept as two rows, the minimum of every
/// signal over the bucket (at the bucket's first time) and its maximum (at its last
/// time). Drawn as lines, the two rows trace the band a full-resolution plot of a long
/// run shows, peaks and noise included, from 2 × `buckets` rows whatever the run's
/// length. [`Envelope::finish`] gives the rows as a [`Trace`] (a run no longer than
/// 2 × `buckets` samples is kept as it is).
///
/// ```
/// use tiller::signal::{Envelope, Sink};
/// let mut env = Envelope::new((1, 1, 1, 0), 1_000_000, 1000);
/// for k in 0..1_000_000 {
///     let v = if k == 123_456 { 9.0 } else { (k % 7) as f64 };
///     env.sample(k as f64, &[], &[v], &[0.0], &[v]);
/// }
/// let tr = env.finish();
/// assert_eq!(tr.len(), 2000);
/// assert_eq!(tr.y.iter().cloned().fold(f64::MIN, f64::max), 9.0); // the peak is kept
/// ```
pub struct Envelope {
    /// Samples per bucket (1: every sample kept).
    bucket: usize,
    /// Samples in the current bucket.
    k: usize,
    /// The current sample's row [r, y, u, x, ŷ, x̂] and the bucket's minima and maxima.
    row: Vec<f64>,
    /// The estimates [ŷ, x̂] of the coming sample.
    pending: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// The bucket's first and last times.
    t0: f64,
    t1: f64,
    /// Estimates arrived (their columns are part of the rows).
    est: bool,
    out: Trace,
}

impl Envelope {
    /// An envelope of a run of `n_steps` samples of `dims` (n, m, p, references) in at
    /// most `buckets` buckets (at least 1).
    pub fn new(dims: (usize, usize, usize, usize), n_steps: usize, buckets: usize) -> Envelope {
        let buckets = buckets.max(1);
        let bucket = if n_steps <= 2 * buckets {
            1
        } else {
            n_steps.div_ceil(buckets)
        };
        let rows = if bucket == 1 { n_steps } else { 2 * buckets };
        Envelope {
            bucket,
            k: 0,
            row: Vec::new(),
            pending: Vec::new(),
            lo: Vec::new(),
            hi: Vec::new(),
            t0: 0.0,
            t1: 0.0,
            est: false,
            out: Trace::with_capacity(dims, rows),
        }
    }

    /// Appends one row ([r, y, u, x, ŷ, x̂]) to the trace at time `t`.
    fn push(out: &mut Trace, t: f64, row: &[f64], est: bool) {
        let (n, m, p, nr) = out.dims;
        let (r, rest) = row.split_at(nr);
        let (y, rest) = rest.split_at(p);
        let (u, rest) = rest.split_at(m);
        let (x, rest) = rest.split_at(n);
        if est {
            let (yhat, xhat) = rest.split_at(p);
            out.estimate(yhat, xhat);
        }
        out.sample(t, r, y, u, x);
    }

    /// Closes the current bucket.
    fn flush(&mut self) {
        if self.k == 0 {
            return;
        }
        Self::push(&mut self.out, self.t0, &self.lo, self.est);
        Self::push(&mut self.out, self.t1, &self.hi, self.est);
        self.k = 0;
    }

    /// The envelope's rows.
    pub fn finish(mut self) -> Trace {
        self.flush();
        self.out
    }
}

impl Sink for Envelope {
    fn sample(&mut self, t: f64, r: &[f64], y: &[f64], u: &[f64], x: &[f64]) {
        if self.bucket == 1 {
            if self.est {
                let (yhat, xhat) = self.pending.split_at(self.out.dims.2);
                self.out.estimate(yhat, xhat);
            }
            self.out.sample(t, r, y, u, x);
            return;
        }
        self.row.clear();
        for s in [r, y, u, x, &self.pending] {
            self.row.extend_from_slice(s);
        }
        if self.k == 0 {
            self.t0 = t;
            self.lo.clone_from(&self.row);
            self.hi.clone_from(&self.row);
        } else {
            for ((lo, hi), v) in self.lo.iter_mut().zip(self.hi.iter_mut()).zip(&self.row) {
                *lo = lo.min(*v);
                *hi = hi.max(*v);
            }
        }
        self.t1 = t;
        self.k += 1;
        if self.k == self.bucket {
            self.flush();
        }
    }
    fn estimate(&mut self, yhat: &[f64], xhat: &[f64]) {
        // Kept until the sample of the same k arrives.
        self.est = true;
        self.pending.clear();
        self.pending.extend_from_slice(yhat);
        self.pending.extend_from_slice(xhat);
    }
    fn wants_estimates(&self) -> bool {
        true
    }
}
