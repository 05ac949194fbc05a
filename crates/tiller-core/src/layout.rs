//! Flat storage for the runtimes: every matrix and state vector of a controller lives in
//! one buffer of `R` (a fixed array on a microcontroller, a `Vec` on the host), carved into
//! blocks by offsets computed from the dimensions. One generic buffer type keeps the
//! runtime code identical on both sides.

/// Offsets of consecutive blocks in a flat buffer.
pub(crate) struct Layout<const K: usize> {
    pub(crate) start: [usize; K],
    pub(crate) len: usize,
}

impl<const K: usize> Layout<K> {
    /// Blocks of the given sizes, in order.
    pub(crate) const fn new(sizes: [usize; K]) -> Self {
        let mut start = [0; K];
        let mut acc = 0;
        let mut i = 0;
        while i < K {
            start[i] = acc;
            acc += sizes[i];
            i += 1;
        }
        Layout { start, len: acc }
    }
}

/// Σ a_i b_i over the shorter of the two slices, with four partial sums: one running sum
/// makes every product wait for the previous addition, and that latency, not the
/// arithmetic, bounds a controller step.
///
/// ```
/// assert_eq!(tiller_core::dot(&[1.0, 2.0, 3.0, 4.0, 5.0], &[1.0; 5]), 15.0);
/// ```
#[inline]
pub fn dot<R: crate::Real>(a: &[R], b: &[R]) -> R {
    let k = a.len().min(b.len());
    let (a, b) = (&a[..k], &b[..k]);
    let mut s = [R::ZERO; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        s[0] += *x * *y;
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

/// y ← M x (`acc` false) or y ← y + M x (`acc` true), for a column-major M with `y.len()`
/// rows and `x.len()` columns (`m.len()` = rows·cols).
///
/// Column-major on purpose: a column update y += M[:, j] x_j is independent across rows,
/// so rows map to SIMD lanes and to independent accumulators, and with interleaved
/// accumulator sets the dependency chain is a half or a quarter of the number of columns
/// instead of a row's whole dot product. Up to 16 rows are one panel whose height is a
/// compile-time constant (a control loop's matrices are small), so the whole column is
/// in registers and no index is checked twice; taller matrices go in panels of eight.
///
/// ```
/// // M = [[1, 2], [3, 4]] column-major is [1, 3, 2, 4].
/// let mut y = [1.0, 1.0];
/// tiller_core::gemv(&[1.0, 3.0, 2.0, 4.0], &[1.0, 1.0], &mut y, true);
/// assert_eq!(y, [4.0, 8.0]);
/// ```
#[inline]
pub fn gemv<R: crate::Real>(m: &[R], x: &[R], y: &mut [R], acc: bool) {
    gemv_inline(m, x, y, acc)
}

/// [`gemv`], always inlined: for the few hot loops (a runtime's step, the simulator's
/// sample loop) where keeping the product in the caller's registers pays for the code.
#[inline(always)]
pub fn gemv_inline<R: crate::Real>(m: &[R], x: &[R], y: &mut [R], acc: bool) {
    let rows = y.len();
    assert!(
        m.len() == rows * x.len(),
        "gemv: M has {} entries, not {}x{}",
        m.len(),
        rows,
        x.len()
    );
    // Small panels take four accumulator sets (a quarter-length chain), taller ones two
    // (registers run out).
    match rows {
        0 => {}
        1 => full::<R, 1, 4>(m, x, y, acc),
        2 => full::<R, 2, 4>(m, x, y, acc),
        3 => full::<R, 3, 4>(m, x, y, acc),
        4 => full::<R, 4, 4>(m, x, y, acc),
        5 => full::<R, 5, 2>(m, x, y, acc),
        6 => full::<R, 6, 2>(m, x, y, acc),
        7 => full::<R, 7, 2>(m, x, y, acc),
        8 => full::<R, 8, 2>(m, x, y, acc),
        9 => full::<R, 9, 2>(m, x, y, acc),
        10 => full::<R, 10, 2>(m, x, y, acc),
        11 => full::<R, 11, 2>(m, x, y, acc),
        12 => full::<R, 12, 2>(m, x, y, acc),
        13 => full::<R, 13, 2>(m, x, y, acc),
        14 => full::<R, 14, 2>(m, x, y, acc),
        15 => full::<R, 15, 2>(m, x, y, acc),
        16 => full::<R, 16, 2>(m, x, y, acc),
        _ => tall(m, x, y, acc),
    }
}

/// [`gemv`] for a matrix whose size is a compile-time constant: M column-major as COLS
/// columns of ROWS entries (`m[j]` is column j). The same kernel and the same order of
/// additions as [`gemv`], so both give the same numbers bit for bit; with the sizes known
/// the product unrolls completely (the form of a loop whose sizes are fixed, as on a
/// microcontroller).
///
/// ```
/// // M = [[1, 2], [3, 4]]: columns [1, 3] and [2, 4].
/// let mut y = [1.0, 1.0];
/// tiller_core::gemv_fixed(&[[1.0, 3.0], [2.0, 4.0]], &[1.0, 1.0], &mut y, true);
/// assert_eq!(y, [4.0, 8.0]);
/// ```
#[inline(always)]
pub fn gemv_fixed<R: crate::Real, const ROWS: usize, const COLS: usize>(
    m: &[[R; ROWS]; COLS],
    x: &[R; COLS],
    y: &mut [R; ROWS],
    acc: bool,
) {
    // The accumulator sets of gemv's dispatch (a constant condition: one arm survives).
    if ROWS == 0 {
    } else if ROWS <= 4 {
        full::<R, ROWS, 4>(m.as_flattened(), x, y, acc)
    } else if ROWS <= 16 {
        full::<R, ROWS, 2>(m.as_flattened(), x, y, acc)
    } else {
        tall(m.as_flattened(), x, y, acc)
    }
}

/// y = M₁ x₁ + M₂ x₂ + … for blocks of compile-time size sharing ROWS rows, accumulated
/// column by column into G interleaved sets as [`gemv`] does for one matrix: column j of
/// the concatenation [M₁ M₂ …] goes to set j mod G. So [`Columns::add`] of the blocks in
/// turn sums in exactly the order of `gemv` on the concatenated matrix with G sets (G = 4
/// up to 4 rows, 2 up to 16), up to the sign of an exact zero: a set starts from its first
/// product instead of from +0, which saves an addition per set (0 + (−0) is +0).
///
/// ```
/// use tiller_core::Columns;
/// // [1 2 | 3] [1; 1 | 2] = 1 + 2 + 6.
/// let mut c = Columns::<f64, 1, 4>::new();
/// c.add(&[[1.0], [2.0]], &[1.0, 1.0]);
/// c.add(&[[3.0]], &[2.0]);
/// assert_eq!(c.finish(), [9.0]);
/// ```
#[derive(Clone, Debug)]
pub struct Columns<R: crate::Real, const ROWS: usize, const G: usize> {
    s: [[R; ROWS]; G],
    /// Columns added so far.
    j: usize,
    /// Set 0 started from a given y.
    from_y: bool,
}

impl<R: crate::Real, const ROWS: usize, const G: usize> Default for Columns<R, ROWS, G> {
    fn default() -> Self {
        Self::new()
    }
}

impl<R: crate::Real, const ROWS: usize, const G: usize> Columns<R, ROWS, G> {
    /// An empty sum.
    #[inline(always)]
    pub fn new() -> Self {
        assert!(G > 0, "Columns needs at least one accumulator set");
        Columns {
            s: [[R::ZERO; ROWS]; G],
            j: 0,
            from_y: false,
        }
    }

    /// A sum starting from y (gemv's `acc`).
    #[inline(always)]
    pub fn from_y(y: &[R; ROWS]) -> Self {
        let mut c = Self::new();
        c.s[0] = *y;
        c.from_y = true;
        c
    }

    /// Adds M x, M column-major (`m[j]` is column j).
    #[inline(always)]
    pub fn add<const C: usize>(&mut self, m: &[[R; ROWS]; C], x: &[R; C]) {
        for (col, xj) in m.iter().zip(x) {
            let g = self.j % G;
            let fresh = self.j < G && !(g == 0 && self.from_y);
            let sg = &mut self.s[g];
            for i in 0..ROWS {
                sg[i] = if fresh {
                    col[i] * *xj
                } else {
                    sg[i] + col[i] * *xj
                };
            }
            self.j += 1;
        }
    }

    /// Counts `n` columns without adding them: where [`gemv`] would multiply a block of
    /// zeros, so the later columns land in the same sets.
    #[inline(always)]
    pub fn skip(&mut self, n: usize) {
        self.j += n;
    }

    /// The sum: the sets added pairwise as [`gemv`] joins them.
    #[inline(always)]
    pub fn finish(&self) -> [R; ROWS] {
        let mut y = [R::ZERO; ROWS];
        join(&self.s, &mut y);
        y
    }
}

/// [`gemv`] for more than 16 rows: panels of eight, then the rest one row at a time.
#[inline(never)]
fn tall<R: crate::Real>(m: &[R], x: &[R], y: &mut [R], acc: bool) {
    let rows = y.len();
    let mut r0 = 0;
    while rows - r0 >= 8 {
        panel::<R, 8, 2>(m, rows, r0, x, &mut y[r0..r0 + 8], acc);
        r0 += 8;
    }
    while r0 < rows {
        panel::<R, 1, 4>(m, rows, r0, x, &mut y[r0..r0 + 1], acc);
        r0 += 1;
    }
}

/// y (B rows) from a column-major M of exactly B rows, with G interleaved accumulator
/// sets (columns j, j + G, … go to set j mod G). Walking M in whole chunks of G columns
/// leaves nothing to check inside the loop.
#[inline(always)]
fn full<R: crate::Real, const B: usize, const G: usize>(m: &[R], x: &[R], y: &mut [R], acc: bool) {
    let y = &mut y[..B];
    let mut s = [[R::ZERO; B]; G];
    if acc {
        s[0].copy_from_slice(y);
    }
    let mut mc = m.chunks_exact(G * B);
    let mut xc = x.chunks_exact(G);
    for (cg, xg) in (&mut mc).zip(&mut xc) {
        for (g, sg) in s.iter_mut().enumerate() {
            let c = &cg[g * B..(g + 1) * B];
            for i in 0..B {
                sg[i] += c[i] * xg[g];
            }
        }
    }
    for ((sg, c), xj) in s
        .iter_mut()
        .zip(mc.remainder().chunks_exact(B))
        .zip(xc.remainder())
    {
        for i in 0..B {
            sg[i] += c[i] * *xj;
        }
    }
    join(&s, y);
}

/// y = the sum of the G accumulator sets, pairwise (log2(G) additions).
#[inline(always)]
fn join<R: crate::Real, const B: usize, const G: usize>(s: &[[R; B]; G], y: &mut [R]) {
    for i in 0..B {
        let mut v = s[0][i];
        if G == 4 {
            v = (v + s[1][i]) + (s[2][i] + s[3][i]);
        } else {
            for sg in &s[1..] {
                v += sg[i];
            }
        }
        y[i] = v;
    }
}

/// Rows r0 .. r0 + B of y (= `y[..B]`) from a column-major M with leading dimension `ld`,
/// with G interleaved accumulator sets (columns j, j + G, … go to set j mod G).
#[inline(always)]
fn panel<R: crate::Real, const B: usize, const G: usize>(
    m: &[R],
    ld: usize,
    r0: usize,
    x: &[R],
    y: &mut [R],
    acc: bool,
) {
    let y = &mut y[..B];
    let cols = x.len();
    let mut s = [[R::ZERO; B]; G];
    if acc {
        s[0].copy_from_slice(y);
    }
    let col = |j: usize| -> &[R] { &m[j * ld + r0..j * ld + r0 + B] };
    let whole = cols - cols % G;
    let mut j = 0;
    while j < whole {
        for (g, sg) in s.iter_mut().enumerate() {
            let (c, xj) = (col(j + g), x[j + g]);
            for i in 0..B {
                sg[i] += c[i] * xj;
            }
        }
        j += G;
    }
    for (g, sg) in s.iter_mut().enumerate().take(cols - whole) {
        let (c, xj) = (col(whole + g), x[whole + g]);
        for i in 0..B {
            sg[i] += c[i] * xj;
        }
    }
    join(&s, y);
}

/// `from_storage`, `storage` and `dims` of a runtime over a flat buffer (fields: the
/// first size `$n`, then `m`, `p`, `buf`, `_r`; a `storage_len` and a `reset` that clears
/// only the state): what firmware export reads and rebuilds.
macro_rules! storage_accessors {
    ($t:ident, $n:ident) => {
        impl<R: Real, S: AsRef<[R]> + AsMut<[R]>> $t<R, S> {
            /// A runtime over a buffer taken as it is (a [`Self::storage`] copy: the
            /// parameters kept, the state reset); `None` when `buf` has the wrong length.
            pub fn from_storage($n: usize, m: usize, p: usize, buf: S) -> Option<Self> {
                if buf.as_ref().len() != Self::storage_len($n, m, p) {
                    return None;
                }
                let mut c = $t {
                    $n,
                    m,
                    p,
                    buf,
                    _r: core::marker::PhantomData,
                };
                c.reset();
                Some(c)
            }

            /// The whole buffer: the parameters as loaded (rounded to `R`) and the state.
            /// With [`Self::from_storage`] it is how generated firmware embeds a designed
            /// controller as one constant array (`tiller export --lang rust`).
            pub fn storage(&self) -> &[R] {
                self.buf.as_ref()
            }

            /// The sizes (first size, m, p) the runtime was built for.
            pub fn dims(&self) -> (usize, usize, usize) {
                (self.$n, self.m, self.p)
            }
        }
    };
}
pub(crate) use storage_accessors;

/// Copies f64 values into a block, converting.
pub(crate) fn load<R: crate::Real>(dst: &mut [R], src: &[f64]) -> bool {
    if dst.len() != src.len() {
        return false;
    }
    for (d, s) in dst.iter_mut().zip(src) {
        *d = R::from_f64(*s);
    }
    true
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::vec::Vec;

    /// A small deterministic generator (the core has no dependencies).
    pub(crate) fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn gemv_matches_the_definition_for_every_shape() {
        let mut st = 7;
        for rows in 0..20 {
            for cols in 0..13 {
                let m: Vec<f64> = (0..rows * cols).map(|_| lcg(&mut st)).collect();
                let x: Vec<f64> = (0..cols).map(|_| lcg(&mut st)).collect();
                let y0: Vec<f64> = (0..rows).map(|_| lcg(&mut st)).collect();
                for acc in [false, true] {
                    let mut y = y0.clone();
                    gemv(&m, &x, &mut y, acc);
                    for i in 0..rows {
                        let want: f64 = (0..cols).map(|j| m[j * rows + i] * x[j]).sum::<f64>()
                            + if acc { y0[i] } else { 0.0 };
                        assert!(
                            (y[i] - want).abs() < 1e-14,
                            "{rows}x{cols} acc={acc} row {i}: {} vs {want}",
                            y[i]
                        );
                    }
                }
            }
        }
    }

    /// gemv_fixed against gemv, bit for bit, over shapes on both sides of the dispatch.
    #[test]
    fn gemv_fixed_is_gemv_bit_for_bit() {
        fn check<const R: usize, const C: usize>(st: &mut u64) {
            let mut m = [[0.0f64; R]; C];
            m.iter_mut().flatten().for_each(|v| *v = lcg(st));
            let x: [f64; C] = core::array::from_fn(|_| lcg(st));
            let y0: [f64; R] = core::array::from_fn(|_| lcg(st));
            for acc in [false, true] {
                let (mut a, mut b) = (y0, y0);
                gemv_fixed(&m, &x, &mut a, acc);
                gemv(m.as_flattened(), &x, &mut b, acc);
                assert_eq!(a, b, "{R}x{C} acc={acc}");
            }
        }
        let mut st = 3;
        check::<0, 3>(&mut st);
        check::<1, 1>(&mut st);
        check::<2, 7>(&mut st);
        check::<4, 5>(&mut st);
        check::<5, 0>(&mut st);
        check::<6, 8>(&mut st);
        check::<10, 12>(&mut st);
        check::<16, 9>(&mut st);
        check::<19, 4>(&mut st);
    }

    /// Columns over blocks against gemv of the concatenated matrix, bit for bit.
    #[test]
    fn columns_sum_as_gemv_of_the_concatenation() {
        fn check<const R: usize, const G: usize, const C1: usize, const C2: usize>(
            st: &mut u64,
            acc: bool,
        ) {
            let mut m1 = [[0.0f64; R]; C1];
            let mut m2 = [[0.0f64; R]; C2];
            m1.iter_mut().flatten().for_each(|v| *v = lcg(st));
            m2.iter_mut().flatten().for_each(|v| *v = lcg(st));
            let x1: [f64; C1] = core::array::from_fn(|_| lcg(st));
            let x2: [f64; C2] = core::array::from_fn(|_| lcg(st));
            let y0: [f64; R] = core::array::from_fn(|_| lcg(st));
            let mut c = if acc {
                Columns::<f64, R, G>::from_y(&y0)
            } else {
                Columns::new()
            };
            c.add(&m1, &x1);
            c.add(&m2, &x2);
            let mut m: Vec<f64> = m1.as_flattened().to_vec();
            m.extend_from_slice(m2.as_flattened());
            let mut x = x1.to_vec();
            x.extend_from_slice(&x2);
            let mut want = y0;
            gemv(&m, &x, &mut want, acc);
            assert_eq!(c.finish(), want, "{R} rows, {C1}+{C2} columns, acc={acc}");
        }
        let mut st = 9;
        for acc in [false, true] {
            check::<1, 4, 3, 2>(&mut st, acc);
            check::<2, 4, 6, 0>(&mut st, acc);
            check::<2, 4, 1, 1>(&mut st, acc);
            check::<4, 4, 5, 7>(&mut st, acc);
            check::<6, 2, 6, 2>(&mut st, acc);
            check::<8, 2, 8, 4>(&mut st, acc);
            check::<16, 2, 3, 0>(&mut st, acc);
        }
    }

    #[test]
    #[should_panic(expected = "gemv: M has 5 entries, not 2x3")]
    fn gemv_refuses_a_matrix_of_the_wrong_size() {
        gemv(&[0.0f64; 5], &[0.0; 3], &mut [0.0; 2], false);
    }
}
