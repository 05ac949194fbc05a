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

/// Σ a_i b_i.
#[inline]
pub(crate) fn dot<R: crate::Real>(a: &[R], b: &[R]) -> R {
    let mut acc = R::ZERO;
    for (x, y) in a.iter().zip(b) {
        acc += *x * *y;
    }
    acc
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
