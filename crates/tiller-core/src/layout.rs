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

/// y += M x for a row-major `rows`×`cols` block M.
#[inline]
pub(crate) fn mat_vec_add<R: crate::Real>(m: &[R], rows: usize, cols: usize, x: &[R], y: &mut [R]) {
    for (i, yi) in y.iter_mut().enumerate().take(rows) {
        *yi += dot(&m[i * cols..(i + 1) * cols], x);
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
