//! Output helpers: JSON values (matrices as arrays of rows, complex numbers as `[re, im]`,
//! non-finite or absent values as null) and plain-text tables; a run's sinks and report
//! ([`run`]) and its figure ([`plot`]).

pub mod plot;
pub mod run;

use serde_json::{Value, json};
use std::fmt::Write;
use tiller::{MatRef, c64};

/// A number, or null when it is not finite.
pub fn num(x: f64) -> Value {
    serde_json::Number::from_f64(x)
        .map(Value::Number)
        .unwrap_or(Value::Null)
}

/// A matrix as an array of rows.
pub fn mat(a: MatRef<f64>) -> Value {
    Value::Array(
        (0..a.nrows())
            .map(|i| Value::Array((0..a.ncols()).map(|j| num(a[(i, j)])).collect()))
            .collect(),
    )
}

/// A list of numbers.
pub fn vec(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|&x| num(x)).collect())
}

/// A complex number as `[re, im]`.
pub fn complex(z: c64) -> Value {
    json!([num(z.re), num(z.im)])
}

/// A complex matrix as rows of `[re, im]` pairs.
pub fn cmat(a: MatRef<c64>) -> Value {
    Value::Array(
        (0..a.nrows())
            .map(|i| Value::Array((0..a.ncols()).map(|j| complex(a[(i, j)])).collect()))
            .collect(),
    )
}

/// A list of complex numbers.
pub fn complexes(v: &[c64]) -> Value {
    Value::Array(v.iter().map(|&z| complex(z)).collect())
}

/// A nested coefficient grid (outputs × inputs × coefficients).
pub fn grid(g: &[Vec<Vec<f64>>]) -> Value {
    Value::Array(
        g.iter()
            .map(|r| Value::Array(r.iter().map(|c| vec(c)).collect()))
            .collect(),
    )
}

/// Formats a number for tables: 6 significant digits, exponent when very large or small.
pub fn fmt_num(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    let ax = x.abs();
    if (1e-4..1e6).contains(&ax) {
        let digits = (5 - ax.log10().floor() as i32).clamp(0, 10) as usize;
        let s = format!("{x:.digits$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        if s == "-0" { "0".into() } else { s }
    } else {
        format!("{x:.5e}")
    }
}

/// Formats a complex number for tables.
pub fn fmt_complex(z: c64) -> String {
    if z.im == 0.0 {
        fmt_num(z.re)
    } else {
        format!(
            "{} {} {}i",
            fmt_num(z.re),
            if z.im < 0.0 { "-" } else { "+" },
            fmt_num(z.im.abs())
        )
    }
}

/// A matrix as aligned text, one row per line, each line indented by `indent`.
pub fn fmt_mat(a: MatRef<f64>, indent: &str) -> String {
    if a.nrows() == 0 || a.ncols() == 0 {
        return format!("{indent}[] ({}x{})\n", a.nrows(), a.ncols());
    }
    let cells: Vec<Vec<String>> = (0..a.nrows())
        .map(|i| (0..a.ncols()).map(|j| fmt_num(a[(i, j)])).collect())
        .collect();
    let w = cells.iter().flatten().map(String::len).max().unwrap_or(1);
    let mut out = String::new();
    for row in cells {
        out.push_str(indent);
        let line: Vec<String> = row.iter().map(|c| format!("{c:>w$}")).collect();
        out.push_str(&line.join("  "));
        out.push('\n');
    }
    out
}

/// A titled matrix block.
pub fn section(title: &str, a: MatRef<f64>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{title} =");
    s.push_str(&fmt_mat(a, "  "));
    s
}

/// A polynomial as text in descending powers of `var`.
pub fn fmt_poly(c: &[f64], var: &str) -> String {
    let n = c.len().saturating_sub(1);
    let mut terms = Vec::new();
    for (k, &x) in c.iter().enumerate() {
        if x == 0.0 && c.len() > 1 {
            continue;
        }
        let p = n - k;
        let coef = fmt_num(x.abs());
        let body = match p {
            0 => coef,
            1 if x.abs() == 1.0 => var.to_string(),
            1 => format!("{coef} {var}"),
            _ if x.abs() == 1.0 => format!("{var}^{p}"),
            _ => format!("{coef} {var}^{p}"),
        };
        let sign = if x < 0.0 { "-" } else { "+" };
        terms.push((sign, body));
    }
    if terms.is_empty() {
        return "0".into();
    }
    let mut s = String::new();
    for (i, (sign, body)) in terms.iter().enumerate() {
        if i == 0 {
            if *sign == "-" {
                s.push('-');
            }
        } else {
            s.push_str(if *sign == "-" { " - " } else { " + " });
        }
        s.push_str(body);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_and_polys() {
        assert_eq!(fmt_num(0.61803398875), "0.618034");
        assert_eq!(fmt_num(-2.0), "-2");
        assert_eq!(fmt_num(1.5e-7), "1.50000e-7");
        assert_eq!(fmt_poly(&[1.0, -0.9973], "z"), "z - 0.9973");
        assert_eq!(
            fmt_poly(&[0.0286, 0.0144, 0.0], "s"),
            "0.0286 s^2 + 0.0144 s"
        );
        assert_eq!(num(f64::NAN), Value::Null);
    }
}
