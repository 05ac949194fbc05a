//! Numeric CSV tables: a header row of names, then rows of numbers, read column by column.
//!
//! The format is what lab loggers and spreadsheets write: comma-separated, one header row,
//! `\n` or `\r\n` line ends, spaces around cells ignored, blank lines and lines starting
//! with `#` skipped, header names optionally in double quotes. Every cell must be a finite
//! number. Large files are parsed in parallel in blocks of whole lines, and numbers
//! without per-cell allocation ([`parse_f64`]), so reading is close to the speed of the
//! disk: a 14 MB, 10⁶-row log takes tens of milliseconds.

use crate::error::CsvError;
use rayon::prelude::*;

/// A parsed CSV table, stored by column.
#[derive(Clone, Debug, PartialEq)]
pub struct CsvTable {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    lines: Vec<u32>,
    header_line: usize,
}

/// Below this many bytes a file is parsed on one thread.
const PARALLEL_BYTES: usize = 1 << 20;

impl CsvTable {
    /// Parses `text`. Errors name the line (1-based, counting every line of the file) and
    /// the column by its header name.
    ///
    /// ```
    /// use tiller::signal::CsvTable;
    /// let t = CsvTable::parse("t,u,y\n0,1,0\n0.1,1,0.5\n")?;
    /// assert_eq!(t.rows(), 2);
    /// assert_eq!(t.column(t.find("y").unwrap()), &[0.0, 0.5]);
    /// assert_eq!(t.line_of(1), 3);
    /// # Ok::<(), tiller::error::CsvError>(())
    /// ```
    pub fn parse(text: &str) -> Result<CsvTable, CsvError> {
        CsvTable::parse_bytes(text.as_bytes())
    }

    /// [`CsvTable::parse`] on bytes that need not be UTF-8: numbers are ASCII, and a
    /// header name or a cell that is not valid UTF-8 is shown lossily in its error.
    pub fn parse_bytes(bytes: &[u8]) -> Result<CsvTable, CsvError> {
        // The header: the first line that is neither blank nor a comment.
        let mut pos = 0;
        let mut line = 0usize;
        let (header_line, names) = loop {
            if pos >= bytes.len() {
                return Err(CsvError::Empty);
            }
            let end = memchr(b'\n', &bytes[pos..]).map_or(bytes.len(), |i| pos + i);
            line += 1;
            let l = trim(&bytes[pos..end]);
            pos = (end + 1).min(bytes.len());
            if !l.is_empty() && l[0] != b'#' {
                break (line, header(l, line)?);
            }
        };
        let body = &bytes[pos..];
        let chunks = split_lines(body, if body.len() < PARALLEL_BYTES { 1 } else { 8 });
        // Lines before each chunk, so each reports its own line numbers.
        let counts: Vec<usize> = chunks
            .par_iter()
            .map(|c| c.iter().filter(|&&b| b == b'\n').count())
            .collect();
        let mut first = Vec::with_capacity(chunks.len());
        let mut acc = header_line;
        for c in &counts {
            first.push(acc);
            acc += c;
        }
        // Each chunk writes its rows straight into its own range of the final columns
        // (as many rows as it has line ends, one more when it ends without one); the
        // ranges are closed up afterwards, which moves nothing unless some lines were
        // blank or comments.
        let bounds: Vec<usize> = chunks
            .iter()
            .zip(&counts)
            .map(|(c, &k)| k + usize::from(c.last().is_some_and(|&b| b != b'\n')))
            .collect();
        let total: usize = bounds.iter().sum();
        let w = names.len();
        let mut columns: Vec<Vec<f64>> = (0..w).map(|_| vec![0.0; total]).collect();
        let mut lines = vec![0u32; total];
        let mut outs: Vec<(Vec<&mut [f64]>, &mut [u32])> = Vec::with_capacity(chunks.len());
        {
            let mut rest: Vec<&mut [f64]> = columns.iter_mut().map(|c| &mut c[..]).collect();
            let mut lrest: &mut [u32] = &mut lines[..];
            for &b in &bounds {
                let mut cols = Vec::with_capacity(w);
                for r in rest.iter_mut() {
                    let (head, tail) = std::mem::take(r).split_at_mut(b);
                    cols.push(head);
                    *r = tail;
                }
                let (lh, lt) = std::mem::take(&mut lrest).split_at_mut(b);
                lrest = lt;
                outs.push((cols, lh));
            }
        }
        let rows: Vec<Result<usize, CsvError>> = chunks
            .par_iter()
            .zip(first.par_iter())
            .zip(outs.par_iter_mut())
            .map(|((c, &l0), (cols, ls))| parse_chunk(c, l0, &names, cols, ls))
            .collect();
        let mut at = 0;
        let mut start = 0;
        for (r, &b) in rows.into_iter().zip(&bounds) {
            let r = r?;
            if start != at {
                for c in columns.iter_mut() {
                    c.copy_within(start..start + r, at);
                }
                lines.copy_within(start..start + r, at);
            }
            at += r;
            start += b;
        }
        for c in columns.iter_mut() {
            c.truncate(at);
        }
        lines.truncate(at);
        if lines.is_empty() {
            return Err(CsvError::NoSamples);
        }
        Ok(CsvTable {
            names,
            columns,
            lines,
            header_line,
        })
    }

    /// Column names, as in the header.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of data rows.
    pub fn rows(&self) -> usize {
        self.lines.len()
    }

    /// Column `j` (0-based).
    pub fn column(&self, j: usize) -> &[f64] {
        &self.columns[j]
    }

    /// The index of the column named `name` (exactly as in the header).
    pub fn find(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The file line of data row `row` (0-based row, 1-based line).
    pub fn line_of(&self, row: usize) -> usize {
        self.lines[row] as usize
    }

    /// The header's file line.
    pub fn header_line(&self) -> usize {
        self.header_line
    }

    /// The names and the columns, moved out of the table.
    pub fn into_columns(self) -> (Vec<String>, Vec<Vec<f64>>) {
        (self.names, self.columns)
    }
}

fn memchr(b: u8, s: &[u8]) -> Option<usize> {
    s.iter().position(|&c| c == b)
}

fn trim(s: &[u8]) -> &[u8] {
    s.trim_ascii()
}

fn header(l: &[u8], line: usize) -> Result<Vec<String>, CsvError> {
    let mut names: Vec<String> = Vec::new();
    for (j, cell) in l.split(|&b| b == b',').enumerate() {
        let mut c = trim(cell);
        if c.len() >= 2 && c[0] == b'"' && c[c.len() - 1] == b'"' {
            c = trim(&c[1..c.len() - 1]);
        }
        let name = String::from_utf8_lossy(c).into_owned();
        if name.is_empty() {
            return Err(CsvError::EmptyName {
                line,
                column: j + 1,
            });
        }
        if names.contains(&name) {
            return Err(CsvError::DuplicateColumn { line, name });
        }
        names.push(name);
    }
    Ok(names)
}

/// Splits `body` into about `n` pieces, each ending just after a `\n` (the last at the end).
fn split_lines(body: &[u8], n: usize) -> Vec<&[u8]> {
    let mut out = Vec::with_capacity(n);
    let mut start = 0;
    for i in 1..n {
        let target = (body.len() * i / n).max(start);
        if target >= body.len() {
            break;
        }
        let end = memchr(b'\n', &body[target..]).map_or(body.len(), |k| target + k + 1);
        out.push(&body[start..end]);
        start = end;
    }
    out.push(&body[start..]);
    out
}

/// Parses a block of whole lines. Each line is first tried by [`fast_line`], one pass
/// over its bytes that parses every cell as it goes; a line it does not take (a comment,
/// a blank line, a number for the standard parser, a malformed cell) goes through the
/// general path, which gives the same values and names any error.
fn parse_chunk(
    chunk: &[u8],
    line0: usize,
    names: &[String],
    columns: &mut [&mut [f64]],
    lines: &mut [u32],
) -> Result<usize, CsvError> {
    let mut row = vec![0.0; names.len()];
    let mut line = line0;
    let mut i = 0;
    let mut at = 0;
    while i < chunk.len() {
        line += 1;
        let next = match fast_line(chunk, i, &mut row) {
            Some(next) => next,
            None => {
                let end = memchr(b'\n', &chunk[i..]).map_or(chunk.len(), |k| i + k);
                if !general_line(&chunk[i..end], line, names, &mut row)? {
                    i = end + 1;
                    continue;
                }
                end + 1
            }
        };
        // A line is a row only up to the chunk's count of line ends (its bound).
        for (c, &v) in columns.iter_mut().zip(&row) {
            c[at] = v;
        }
        lines[at] = u32::try_from(line).unwrap_or(u32::MAX);
        at += 1;
        i = next;
    }
    Ok(at)
}

/// The common line: `w` cells of [`fast_prefix`] numbers, with spaces, tabs or a `\r`
/// around them, separated by commas, ending at `\n` or at the end of `b`. Writes the
/// values to `row` and returns where the next line starts.
#[inline]
fn fast_line(b: &[u8], mut i: usize, row: &mut [f64]) -> Option<usize> {
    let w = row.len();
    let space = |c: u8| c == b' ' || c == b'\t' || c == b'\r';
    for (j, slot) in row.iter_mut().enumerate() {
        while b.get(i).is_some_and(|&c| space(c)) {
            i += 1;
        }
        let (v, end) = fast_prefix(b, i)?;
        i = end;
        while b.get(i).is_some_and(|&c| space(c)) {
            i += 1;
        }
        if j + 1 < w {
            if b.get(i) != Some(&b',') {
                return None;
            }
            i += 1;
        }
        *slot = v;
    }
    match b.get(i) {
        None => Some(i),
        Some(b'\n') => Some(i + 1),
        _ => None,
    }
}

/// One line (without its `\n`) by the general rules: `Ok(false)` for a blank or comment
/// line, else its cells in `row`, or the error naming the line and the column.
fn general_line(
    raw: &[u8],
    line: usize,
    names: &[String],
    row: &mut [f64],
) -> Result<bool, CsvError> {
    let w = names.len();
    let l = trim(raw);
    if l.is_empty() || l[0] == b'#' {
        return Ok(false);
    }
    let mut got = 0;
    for cell in l.split(|&b| b == b',') {
        if got < w {
            let c = trim(cell);
            let column = || names[got].clone();
            if c.is_empty() {
                return Err(CsvError::Missing {
                    line,
                    column: column(),
                });
            }
            let cell_text = || String::from_utf8_lossy(c).into_owned();
            let v = parse_f64(c).ok_or_else(|| CsvError::NotNumber {
                line,
                column: column(),
                cell: cell_text(),
            })?;
            if !v.is_finite() {
                return Err(CsvError::NotFinite {
                    line,
                    column: column(),
                    cell: cell_text(),
                });
            }
            row[got] = v;
        }
        got += 1;
    }
    if got != w {
        return Err(CsvError::Cells { line, got, want: w });
    }
    Ok(true)
}

const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Parses a decimal number (`-1.25`, `3e-4`, `inf`, `NaN`) as Rust's `str::parse::<f64>`
/// does, with the same correctly rounded result, without allocating. Numbers with at most
/// 15 significant digits and a decimal exponent within ±22 of them — what loggers write —
/// take Clinger's fast path: the integer of the digits and the power of ten are both
/// exact doubles, so one multiplication or division rounds correctly. Anything else goes
/// to the standard parser.
///
/// ```
/// use tiller::signal::parse_f64;
/// assert_eq!(parse_f64(b"-0.125"), Some(-0.125));
/// assert_eq!(parse_f64(b"1e-3"), Some(0.001));
/// assert_eq!(parse_f64(b"1.2.3"), None);
/// ```
pub fn parse_f64(s: &[u8]) -> Option<f64> {
    fast_f64(s).or_else(|| std::str::from_utf8(s).ok()?.parse().ok())
}

fn fast_f64(s: &[u8]) -> Option<f64> {
    fast_prefix(s, 0).and_then(|(v, end)| (end == s.len()).then_some(v))
}

/// The number that starts at `s[i]`, by the fast path of [`parse_f64`], and where it
/// ends; `None` when the digits there need the standard parser (or are no number).
#[inline(always)]
fn fast_prefix(s: &[u8], mut i: usize) -> Option<(f64, usize)> {
    let neg = match s.get(i)? {
        b'-' => {
            i += 1;
            true
        }
        b'+' => {
            i += 1;
            false
        }
        _ => false,
    };
    let first = i;
    let mut m = 0u64;
    let int = digits(s, &mut i, &mut m);
    let mut exp: i32 = 0;
    let mut frac = 0;
    if s.get(i) == Some(&b'.') {
        i += 1;
        frac = digits(s, &mut i, &mut m);
        exp -= frac as i32;
    }
    let digits = int + frac;
    if digits == 0 {
        return None;
    }
    // Up to 15 digits are at most 15 significant ones; beyond, leading zeros do not count
    // (m ignores them too: it only wraps past 19 significant digits).
    if digits > 15 {
        let zeros = s[first..i]
            .iter()
            .take_while(|&&c| c == b'0' || c == b'.')
            .filter(|&&c| c == b'0')
            .count();
        if digits - zeros > 15 {
            return None;
        }
    }
    if let Some(&(b'e' | b'E')) = s.get(i) {
        i += 1;
        let eneg = match s.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let mut e: i32 = 0;
        let mut ed = 0;
        while let Some(&c) = s.get(i) {
            if !c.is_ascii_digit() || ed == 4 {
                break;
            }
            e = e * 10 + (c - b'0') as i32;
            ed += 1;
            i += 1;
        }
        if ed == 0 {
            return None;
        }
        exp += if eneg { -e } else { e };
    }
    // m < 10¹⁵ (at most 15 significant digits): exact through i64, whose conversion is
    // one instruction where u64's is a branchy sequence.
    let mf = m as i64 as f64;
    let v = if m == 0 {
        0.0
    } else if (0..=22).contains(&exp) {
        mf * POW10[exp as usize]
    } else if (-22..0).contains(&exp) {
        mf / POW10[(-exp) as usize]
    } else {
        return None;
    };
    Some((if neg { -v } else { v }, i))
}

/// Reads decimal digits at `s[*i..]` into `m` (wrapping: only used with at most 15
/// significant digits); returns how many digits it read. Eight bytes at a time where
/// eight remain (SWAR: a run of any length costs one load and three multiplications, and
/// no branch on each digit, whose exit the CPU cannot predict); byte by byte at the end.
#[inline(always)]
fn digits(s: &[u8], i: &mut usize, m: &mut u64) -> usize {
    let start = *i;
    while let Some(w) = s.get(*i..*i + 8) {
        let mut b = [0u8; 8];
        b.copy_from_slice(w);
        // Little-endian: byte 0 is the first character, the most significant digit.
        let x = u64::from_le_bytes(b).wrapping_sub(0x3030_3030_3030_3030);
        // A byte's high bit is set here when it is not a digit (below '0': it wrapped;
        // above '9': adding 0x76 carries it past 0x7f). Borrows and carries only move
        // upwards, so the lowest flagged byte is the first non-digit.
        let bad = (x | x.wrapping_add(0x7676_7676_7676_7676)) & 0x8080_8080_8080_8080;
        let n = (bad.trailing_zeros() / 8) as usize;
        if n == 0 {
            return *i - start;
        }
        // The n digits moved to the top bytes; the zero bytes below are leading zeros.
        let v = if n == 8 { x } else { x << (8 * (8 - n)) };
        *m = m.wrapping_mul(POW10_U64[n]).wrapping_add(swar8(v));
        *i += n;
        if n < 8 {
            return *i - start;
        }
    }
    while let Some(&c) = s.get(*i) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *m = m.wrapping_mul(10).wrapping_add(d as u64);
        *i += 1;
    }
    *i - start
}

/// 10⁰ … 10⁸.
const POW10_U64: [u64; 9] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
];

/// The value of eight digit bytes (0–9 each, the first the most significant): pairs, then
/// quadruples, then the whole, each by one multiplication that adds a lane to ten, a
/// hundred or ten thousand times its neighbour.
#[inline(always)]
fn swar8(x: u64) -> u64 {
    let x = (x.wrapping_mul(10) + (x >> 8)) & 0x00ff_00ff_00ff_00ff;
    let x = (x.wrapping_mul(100) + (x >> 16)) & 0x0000_ffff_0000_ffff;
    (x.wrapping_mul(10_000) + (x >> 32)) & 0xffff_ffff
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fast_path_rounds_as_the_standard_parser() {
        for s in [
            "0",
            "-0",
            "1",
            "0.1",
            "0.3",
            "123.456",
            "-9.999999999999999",
            "1e22",
            "1e-22",
            "4.35e-7",
            "0.000123",
            "+7.5",
            "1.",
            ".5",
            "-.5e1",
            "99999999999999.9",
            "0.0000000000000000123",
            "000000000000000001.5",
            "0.1234567890123456",
            "1234567890.123456789",
        ] {
            let want: f64 = s.parse().unwrap();
            assert_eq!(
                parse_f64(s.as_bytes()).map(f64::to_bits),
                Some(want.to_bits()),
                "{s}"
            );
        }
        for s in ["", "-", ".", "e5", "1e", "1e+", "1,2", "0x10", "1 2", "--1"] {
            assert_eq!(parse_f64(s.as_bytes()), None, "{s:?}");
        }
        assert!(parse_f64(b"NaN").unwrap().is_nan());
        assert_eq!(parse_f64(b"-inf"), Some(f64::NEG_INFINITY));
        assert_eq!(parse_f64(b"1e400"), Some(f64::INFINITY));
        assert_eq!(
            parse_f64(b"12345678901234567890"),
            Some(1.2345678901234567e19)
        );
    }

    #[test]
    fn eight_at_a_time_equals_digit_by_digit() {
        // Every run length 0..=20 at every alignment, followed by a non-digit or the end.
        let digits_ref = |s: &[u8]| -> (usize, u64) {
            let n = s.iter().take_while(|c| c.is_ascii_digit()).count();
            let m = s[..n].iter().fold(0u64, |m, &c| {
                m.wrapping_mul(10).wrapping_add((c - b'0') as u64)
            });
            (n, m)
        };
        let pool = b"9081726354";
        for len in 0..=20 {
            for pad in 0..8 {
                for tail in [&b""[..], b",", b".5", b"/", b":", b"e3\n"] {
                    let mut s: Vec<u8> = vec![b' '; pad];
                    s.extend((0..len).map(|k| pool[(k * 7 + len) % 10]));
                    s.extend_from_slice(tail);
                    let (mut i, mut m) = (pad, 0u64);
                    let n = digits(&s, &mut i, &mut m);
                    assert_eq!(
                        (n, m),
                        digits_ref(&s[pad..]),
                        "{:?}",
                        String::from_utf8_lossy(&s)
                    );
                    assert_eq!(i, pad + n);
                }
            }
        }
    }

    #[test]
    fn chunks_split_on_line_ends() {
        let body = b"1\n22\n333\n4444\n";
        for n in 1..8 {
            let parts = split_lines(body, n);
            assert_eq!(parts.concat(), body.to_vec());
            for p in &parts[..parts.len() - 1] {
                assert_eq!(p.last(), Some(&b'\n'));
            }
        }
    }

    /// A naive reference: every line split and parsed by the standard library.
    fn reference(text: &str) -> (Vec<Vec<f64>>, Vec<usize>) {
        let mut cols: Vec<Vec<f64>> = Vec::new();
        let mut lines = Vec::new();
        let mut header = true;
        for (i, l) in text.split('\n').enumerate() {
            let l = l.trim();
            if l.is_empty() || l.starts_with('#') {
                continue;
            }
            if header {
                cols = vec![Vec::new(); l.split(',').count()];
                header = false;
                continue;
            }
            for (c, cell) in cols.iter_mut().zip(l.split(',')) {
                c.push(cell.trim().parse().unwrap());
            }
            lines.push(i + 1);
        }
        (cols, lines)
    }

    #[test]
    fn the_parallel_table_equals_a_line_by_line_parse() {
        // Over 1 MB, so eight chunks; comment and blank lines, CRLF, spaces, signs,
        // exponents and a number for the standard parser scattered through it, so that
        // chunks close up their row ranges and lines take both paths.
        let mut text = String::from("# log\nt, u ,y\n");
        let mut x: u64 = 7;
        for k in 0..60_000u64 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let v = (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            match k % 97 {
                0 => text.push('\n'),
                1 => text.push_str("# note\n"),
                2 => text.push_str(&format!("{k}, {v:e} ,-{}\r\n", v.abs())),
                3 => text.push_str(&format!("{k},+{},12345678901234567890\n", v.abs())),
                _ => text.push_str(&format!("{k},{v},{}\n", v * 3.0)),
            }
        }
        text.push_str("60000,1,2");
        assert!(text.len() > PARALLEL_BYTES);
        let t = CsvTable::parse(&text).unwrap();
        let (cols, lines) = reference(&text);
        assert_eq!(t.rows(), lines.len());
        for (j, c) in cols.iter().enumerate() {
            let got: Vec<u64> = t.column(j).iter().map(|v| v.to_bits()).collect();
            let want: Vec<u64> = c.iter().map(|v| v.to_bits()).collect();
            assert!(got == want, "column {j}");
        }
        assert!((0..t.rows()).all(|r| t.line_of(r) == lines[r]));
        assert_eq!(t.names(), ["t", "u", "y"]);
    }

    #[test]
    fn errors_in_a_parallel_chunk_name_their_line() {
        let mut text = String::from("a,b\n");
        for k in 0..200_000 {
            text.push_str(&format!("{k},{k}.5\n"));
        }
        text.push_str("1,x\n");
        let e = CsvTable::parse(&text).unwrap_err();
        assert!(
            matches!(e, CsvError::NotNumber { line: 200_002, .. }),
            "{e:?}"
        );
    }
}
