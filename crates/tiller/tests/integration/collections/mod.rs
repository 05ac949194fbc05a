//! The Riccati benchmark collections (issue 13): every example of CAREX and DAREX
//! (Benner, Laub and Mehrmann 1995, "A collection of benchmark examples for the numerical
//! solution of algebraic Riccati equations I: continuous-time case" and "II: discrete-time
//! case"; Abels and Benner 1999, the versions 2.0 that SLICOT's BB01AD and BB02AD
//! generate), written here from their definitions, at the collections' default parameters
//! and at further values across each parameter's range. The examples that the
//! collections read from data files take the published data (`tests/data/riccati`).
//!
//! Each case either solves — relative error of X against the closed form where the paper
//! gives one, relative residual, and the forward-error bound holding on the true error —
//! or is refused with the reason the paper predicts. `print_collections_table` (run with
//! `--ignored --nocapture`) prints the table of docs/riccati.md.

mod carex;
mod darex;
mod reference;

use tiller::riccati::{Options, Problem, Solution, care_with, dare_with};
use tiller::{Mat, RiccatiError};

/// Which equation.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Eq {
    Care,
    Dare,
}

/// What a case must do.
#[derive(Clone, Debug)]
pub enum Expect {
    /// Solve with relative error of X (against the closed form, when there is one) and
    /// relative residual at most these.
    Solve { err: f64, res: f64 },
    /// Be refused with an error whose text contains this.
    Refuse(&'static str),
}

/// One example of a collection at one parameter value.
pub struct Case {
    pub eq: Eq,
    /// "CAREX 2.1", with the parameter in `param`.
    pub id: &'static str,
    pub param: String,
    pub p: Problem,
    /// The closed-form solution, where the paper gives one.
    pub x: Option<Mat<f64>>,
    pub expect: Expect,
}

impl Case {
    pub fn new(eq: Eq, id: &'static str, param: impl Into<String>, p: Problem) -> Self {
        Case {
            eq,
            id,
            param: param.into(),
            p,
            x: None,
            expect: Expect::Solve { err: 0.0, res: 0.0 },
        }
    }
    pub fn exact(mut self, x: Mat<f64>) -> Self {
        self.x = Some(x);
        self
    }
    pub fn solves(mut self, err: f64, res: f64) -> Self {
        self.expect = Expect::Solve { err, res };
        self
    }
    pub fn refused(mut self, why: &'static str) -> Self {
        self.expect = Expect::Refuse(why);
        self
    }
    pub fn solve(&self) -> Result<Solution, RiccatiError> {
        let o = Options::default();
        match self.eq {
            Eq::Care => care_with(&self.p, &o),
            Eq::Dare => dare_with(&self.p, &o),
        }
    }
}

/// The numbers of a data file: `#` lines are comments, Fortran's `D` exponents and the
/// exponent without a letter (`0.12317-02`, in one of the published files) are read as
/// Fortran's list-directed input reads them.
pub fn numbers(text: &str) -> Vec<f64> {
    text.lines()
        .filter(|l| !l.trim_start().starts_with('#'))
        .flat_map(str::split_whitespace)
        .map(|t| {
            let mut s = t.replace(['D', 'd'], "e");
            if !s.contains('e')
                && let Some(k) = s[1..].find(['+', '-'])
            {
                s.insert(k + 1, 'e');
            }
            s.parse::<f64>()
                .unwrap_or_else(|_| panic!("not a number: {t}"))
        })
        .collect()
}

/// Reads a data file's numbers in order.
pub struct Reader {
    v: Vec<f64>,
    pos: usize,
}

impl Reader {
    pub fn new(text: &str) -> Self {
        Reader {
            v: numbers(text),
            pos: 0,
        }
    }
    pub fn take(&mut self, n: usize) -> Vec<f64> {
        let out = self.v[self.pos..self.pos + n].to_vec();
        self.pos += n;
        out
    }
    /// The next rows × cols numbers as a matrix stored row by row.
    pub fn rows(&mut self, rows: usize, cols: usize) -> Mat<f64> {
        let v = self.take(rows * cols);
        Mat::from_fn(rows, cols, |i, j| v[i * cols + j])
    }
    /// Every number was used.
    pub fn done(&self) {
        assert_eq!(self.pos, self.v.len(), "the data file has unread numbers");
    }
}

/// I of order n.
pub fn eye(n: usize) -> Mat<f64> {
    Mat::identity(n, n)
}

/// A case of the equation `eq` without S and E.
pub fn case(
    eq: Eq,
    id: &'static str,
    param: impl Into<String>,
    a: Mat<f64>,
    b: Mat<f64>,
    q: Mat<f64>,
    r: Mat<f64>,
) -> Case {
    Case::new(
        eq,
        id,
        param,
        Problem::new(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref()),
    )
}

/// CᵀWC.
pub fn ctwc(c: &Mat<f64>, w: &Mat<f64>) -> Mat<f64> {
    let q = c.transpose() * w * c;
    Mat::from_fn(q.nrows(), q.ncols(), |i, j| 0.5 * (q[(i, j)] + q[(j, i)]))
}

/// V = I − (2/3)·11ᵀ (3×3, symmetric and orthogonal), CAREX 2.6 and DAREX 2.4.
pub fn v3() -> Mat<f64> {
    Mat::from_fn(3, 3, |i, j| if i == j { 1.0 / 3.0 } else { -2.0 / 3.0 })
}

/// ‖M‖_F.
fn fro(m: &Mat<f64>) -> f64 {
    m.norm_l2()
}

/// What a run gave, for the table and the checks.
pub struct Outcome {
    pub n: usize,
    pub m: usize,
    pub result: Result<(Option<f64>, Solution), String>,
}

pub fn run(c: &Case) -> Outcome {
    let (n, m) = (c.p.a.nrows(), c.p.b.ncols());
    let result = match c.solve() {
        Ok(s) => {
            let err =
                c.x.as_ref()
                    .map(|x| fro(&(&s.x - x)) / fro(x).max(f64::MIN_POSITIVE));
            Ok((err, s))
        }
        Err(e) => Err(e.to_string()),
    };
    Outcome { n, m, result }
}

/// Checks one case against its expectation: None, or what is wrong, naming the case.
pub fn check(c: &Case, o: &Outcome) -> Option<String> {
    let name = format!("{} ({})", c.id, c.param);
    match (&c.expect, &o.result) {
        (Expect::Solve { err, res }, Ok((e, s))) => {
            let r = &s.report;
            if r.rel_residual.is_nan() || r.rel_residual > *res {
                return Some(format!(
                    "{name}: residual {:.1e} above {res:.0e}",
                    r.rel_residual
                ));
            }
            if !(r.condition.is_finite() && r.forward_error_bound.is_finite()) {
                return Some(format!("{name}: no condition or bound"));
            }
            let e = (*e)?;
            if e > *err {
                return Some(format!("{name}: error {e:.1e} above {err:.0e}"));
            }
            // The bound holds on the true error, once the data's own rounding is allowed
            // for (the closed form is of the exact data, the solver sees the stored one:
            // up to κε more, κ the reported condition), and exceeds the larger of the
            // error and ε by at most 10⁴.
            let data = r.condition * f64::EPSILON;
            let bound = r.forward_error_bound;
            if e > bound + data {
                return Some(format!(
                    "{name}: error {e:.1e} above the bound {bound:.1e} + κε {data:.1e}"
                ));
            }
            if bound > 1e4 * e.max(f64::EPSILON) {
                return Some(format!(
                    "{name}: bound {bound:.1e} more than 10⁴ times the error {e:.1e} and ε"
                ));
            }
            None
        }
        (Expect::Solve { .. }, Err(e)) => Some(format!("{name}: refused: {e}")),
        (Expect::Refuse(why), Err(e)) => {
            (!e.contains(why)).then(|| format!("{name}: refused, but not for «{why}»: {e}"))
        }
        (Expect::Refuse(why), Ok(_)) => {
            Some(format!("{name}: solved, but should be refused ({why})"))
        }
    }
}

/// Runs and checks every case, then fails listing every case that did not hold.
fn check_all(cases: Vec<Case>) {
    let bad: Vec<String> = cases.iter().filter_map(|c| check(c, &run(c))).collect();
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else {
        format!("{v:.1e}")
    }
}

/// A Markdown table row.
pub fn row(c: &Case, o: &Outcome) -> String {
    let head = format!("| {} | {} | {} | {} |", c.id, c.param, o.n, o.m);
    match &o.result {
        Ok((e, s)) => {
            let r = &s.report;
            format!(
                "{head} {} | {} | {} | {} | {} |",
                sci(r.condition),
                e.map_or("—".into(), sci),
                sci(r.forward_error_bound),
                sci(r.rel_residual),
                if r.refined {
                    "robust, Newton"
                } else {
                    "robust"
                }
            )
        }
        Err(e) => format!("{head} — | — | — | — | refused: {e} |"),
    }
}

#[test]
fn carex() {
    check_all(carex::cases());
}

#[test]
fn darex() {
    check_all(darex::cases());
}

#[test]
#[ignore = "prints the table of docs/riccati.md"]
fn print_collections_table() {
    println!("| example | parameter | n | m | condition | error | bound | residual | result |");
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    let default_44 = carex::c44(211);
    for c in carex::cases()
        .into_iter()
        .chain([default_44])
        .chain(darex::cases())
    {
        println!("{}", row(&c, &run(&c)));
    }
}

/// CAREX 4.4 at the collection's default size, l = 211 (n = 421, m = 211): a minute at the
/// test profile's optimisation level (the Hamiltonian is 842 × 842), so a test of its own
/// that runs beside the others.
#[test]
fn carex_4_4_at_the_default_size() {
    check_all(vec![carex::c44(211).solves(0.0, 1e-12)]);
}
