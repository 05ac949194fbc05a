//! tiller-core's runtimes and helpers against references written here, loop by loop, from
//! their documented equations (not from the code under test): every control law, reset
//! back to the first-step behaviour, direct feedthrough, f32 against f64, storage of the
//! wrong length and blocks of the wrong size.

use tiller_core::{
    BadBlock, Columns, Controller, Dlqti, Lqg, LqgFixed, Lqi, Real, StateFeedback,
    StateFeedbackBuf, dot, gemv, gemv_fixed, gemv_inline,
};

/// A small deterministic generator: uniform in (−0.5, 0.5).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }
    fn vec(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.next()).collect()
    }
}

/// y = M x for M row-major (rows × x.len()).
fn mat_vec(m: &[f64], x: &[f64]) -> Vec<f64> {
    let cols = x.len();
    (0..m.len() / cols.max(1))
        .map(|i| (0..cols).map(|j| m[i * cols + j] * x[j]).sum())
        .collect()
}

fn close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * (1.0 + y.abs()),
            "{what}[{i}]: {x} vs {y}"
        );
    }
}

#[test]
fn state_feedback_is_minus_k_x() {
    let mut g = Rng(1);
    let k = g.vec(6);
    let mut fixed = StateFeedback::<f64, 3, 2>::from_f64(&k).unwrap();
    let mut buf = StateFeedbackBuf::<f64, _>::new(3, 2, k.clone()).unwrap();
    assert_eq!(fixed.gain()[1][2], k[5]);
    for _ in 0..20 {
        let x = g.vec(3);
        let want: Vec<f64> = mat_vec(&k, &x).iter().map(|v| -v).collect();
        let (mut u1, mut u2) = ([0.0; 2], [0.0; 2]);
        fixed.step(&x, &[], &mut u1);
        buf.step(&x, &[], &mut u2);
        close(&u1, &want, 1e-15, "StateFeedback");
        close(&u2, &want, 1e-15, "StateFeedbackBuf");
    }
    for c in [&fixed as &dyn Controller<f64>, &buf] {
        assert_eq!(
            (c.n_measurements(), c.n_references(), c.n_controls()),
            (3, 0, 2)
        );
        assert!(c.state_estimate().is_empty());
        assert!(!c.control_ahead(&[], &mut [0.0; 2]));
        assert!(!c.output_estimate(&mut [0.0; 2]));
    }
    // Static: reset changes nothing.
    let before = fixed.clone();
    fixed.reset();
    buf.reset();
    assert_eq!(fixed, before);
    assert!(StateFeedback::<f64, 3, 2>::from_f64(&k[..5]).is_none());
    assert!(StateFeedbackBuf::<f64, _>::new(3, 2, vec![0.0; 5]).is_none());
    // f32 within its rounding.
    let mut f = StateFeedback::<f32, 3, 2>::from_f64(&k).unwrap();
    let x = [0.3f32, -0.2, 0.1];
    let mut u = [0.0f32; 2];
    f.step(&x, &[], &mut u);
    let want = mat_vec(&k, &[0.3, -0.2, 0.1]);
    for (a, b) in u.iter().zip(&want) {
        assert!((*a as f64 + b).abs() < 1e-6);
    }
}

/// u(k) = u(k−1) − K1 (x(k) − x(k−1)) − K2 (C x(k−1) − r(k)), zero memory.
#[test]
fn dlqti_follows_its_incremental_law_and_resets() {
    let mut g = Rng(2);
    // Sizes with m·n ≠ m + n and so on, so that a block length or an index that adds
    // where it should multiply shows.
    let (n, m, p) = (4, 3, 3);
    let (k1, k2, c) = (g.vec(m * n), g.vec(m * p), g.vec(p * n));
    let len = Dlqti::<f64, Vec<f64>>::storage_len(n, m, p);
    assert_eq!(len, m * n + m * p + p * n + n + m);
    let mut rt = Dlqti::new(n, m, p, vec![1.0; len]).unwrap();
    assert!(Dlqti::new(n, m, p, vec![0.0; len + 1]).is_none());
    assert_eq!(rt.load(&k1[1..], &k2, &c), Err(BadBlock("K1")));
    assert_eq!(rt.load(&k1, &k2[1..], &c), Err(BadBlock("K2")));
    assert_eq!(rt.load(&k1, &k2, &c[1..]), Err(BadBlock("C")));
    rt.load(&k1, &k2, &c).unwrap();
    assert_eq!(
        (rt.n_measurements(), rt.n_references(), rt.n_controls()),
        (n, p, m)
    );
    let inputs: Vec<(Vec<f64>, Vec<f64>)> = (0..30).map(|_| (g.vec(n), g.vec(p))).collect();
    let run = |rt: &mut Dlqti<f64, Vec<f64>>| {
        let mut out = Vec::new();
        let mut u = vec![0.0; m];
        for (x, r) in &inputs {
            rt.step(x, r, &mut u);
            out.push(u.clone());
        }
        out
    };
    let got = run(&mut rt);
    let (mut xp, mut up) = (vec![0.0; n], vec![0.0; m]);
    for (k, (x, r)) in inputs.iter().enumerate() {
        let dx: Vec<f64> = (0..n).map(|j| x[j] - xp[j]).collect();
        let e: Vec<f64> = mat_vec(&c, &xp).iter().zip(r).map(|(y, r)| y - r).collect();
        let (a, b) = (mat_vec(&k1, &dx), mat_vec(&k2, &e));
        let u: Vec<f64> = (0..m).map(|i| up[i] - a[i] - b[i]).collect();
        close(&got[k], &u, 1e-14, "DLQT-I u");
        xp = x.clone();
        up = u;
    }
    // reset: the same inputs give the same controls again.
    rt.reset();
    assert_eq!(run(&mut rt), got);
}

/// u = −Kx x − Ki x_i, y = C x + D u, x_i(k+1) = x_i(k) + h (r − y).
#[test]
fn lqi_follows_its_law_with_feedthrough_and_resets() {
    let mut g = Rng(3);
    let (n, m, p) = (4, 3, 3);
    let (kx, ki, c, d) = (g.vec(m * n), g.vec(m * p), g.vec(p * n), g.vec(p * m));
    let h = 0.05;
    let len = Lqi::<f64, Vec<f64>>::storage_len(n, m, p);
    assert_eq!(len, m * n + m * p + p * n + p * m + 1 + p);
    assert!(Lqi::new(n, m, p, vec![0.0; len - 1]).is_none());
    let mut rt = Lqi::new(n, m, p, vec![7.0; len]).unwrap();
    assert!(rt.integrator().iter().all(|&v| v == 0.0));
    for (i, name) in ["Kx", "Ki", "C", "D"].iter().enumerate() {
        let mut blocks = [kx.clone(), ki.clone(), c.clone(), d.clone()];
        blocks[i].pop();
        assert_eq!(
            rt.load(&blocks[0], &blocks[1], &blocks[2], &blocks[3], h),
            Err(BadBlock(name))
        );
    }
    rt.load(&kx, &ki, &c, &d, h).unwrap();
    assert_eq!(
        (rt.n_measurements(), rt.n_references(), rt.n_controls()),
        (n, p, m)
    );
    let inputs: Vec<(Vec<f64>, Vec<f64>)> = (0..30).map(|_| (g.vec(n), g.vec(p))).collect();
    let run = |rt: &mut Lqi<f64, Vec<f64>>| {
        let mut out = Vec::new();
        let mut u = vec![0.0; m];
        for (x, r) in &inputs {
            rt.step(x, r, &mut u);
            out.push((u.clone(), rt.integrator().to_vec()));
        }
        out
    };
    let got = run(&mut rt);
    let mut xi = vec![0.0; p];
    for (k, (x, r)) in inputs.iter().enumerate() {
        let (a, b) = (mat_vec(&kx, x), mat_vec(&ki, &xi));
        let u: Vec<f64> = (0..m).map(|i| -a[i] - b[i]).collect();
        let (cx, du) = (mat_vec(&c, x), mat_vec(&d, &u));
        for j in 0..p {
            xi[j] += h * (r[j] - (cx[j] + du[j]));
        }
        close(&got[k].0, &u, 1e-14, "LQI u");
        close(&got[k].1, &xi, 1e-14, "LQI x_i");
    }
    rt.reset();
    assert!(rt.integrator().iter().all(|&v| v == 0.0));
    assert_eq!(run(&mut rt), got);
}

/// The velocity-form LQG equations, evaluated literally.
struct LqgRef {
    na: usize,
    m: usize,
    p: usize,
    b: [Vec<f64>; 7],
    xh: Vec<f64>,
    up: Vec<f64>,
}

impl LqgRef {
    fn step(&mut self, y: &[f64], r: &[f64]) -> Vec<f64> {
        let [k, ky, pc, aa, ba, ca, l] = &self.b;
        let (na, m, p) = (self.na, self.m, self.p);
        let (kx, kyr) = (mat_vec(k, &self.xh), mat_vec(ky, r));
        let du: Vec<f64> = (0..m).map(|i| kyr[i] - kx[i]).collect();
        let pdu = mat_vec(pc, &du);
        let u: Vec<f64> = (0..m).map(|i| self.up[i] + pdu[i]).collect();
        let cx = mat_vec(ca, &self.xh);
        let e: Vec<f64> = (0..p).map(|i| y[i] - cx[i]).collect();
        let (ax, bu, le) = (mat_vec(aa, &self.xh), mat_vec(ba, &du), mat_vec(l, &e));
        self.xh = (0..na).map(|i| ax[i] + bu[i] + le[i]).collect();
        self.up = u.clone();
        u
    }
}

#[test]
fn lqg_runtimes_follow_the_velocity_form_and_reset() {
    const NA: usize = 4;
    const M: usize = 2;
    const P: usize = 2;
    let mut g = Rng(4);
    let lens = [M * NA, M * P, M * M, NA * NA, NA * M, P * NA, NA * P];
    let b: [Vec<f64>; 7] = lens.map(|n| g.vec(n).iter().map(|v| 0.6 * v).collect());
    let len = Lqg::<f64, Vec<f64>>::storage_len(NA, M, P);
    assert!(Lqg::new(NA, M, P, vec![0.0; len + 1]).is_none());
    let mut buf = Lqg::new(NA, M, P, vec![3.0; len]).unwrap();
    let mut fixed = LqgFixed::<f64, NA, M, P>::new();
    let names = ["K", "Ky", "Pc", "Aa", "Ba", "Ca", "L"];
    for (i, name) in names.iter().enumerate() {
        let mut bad = b.clone();
        bad[i].push(0.0);
        let [k, ky, pc, aa, ba, ca, l] = &bad;
        assert_eq!(buf.load(k, ky, pc, aa, ba, ca, l), Err(BadBlock(name)));
        assert_eq!(fixed.load(k, ky, pc, aa, ba, ca, l), Err(BadBlock(name)));
    }
    let [k, ky, pc, aa, ba, ca, l] = &b;
    buf.load(k, ky, pc, aa, ba, ca, l).unwrap();
    fixed.load(k, ky, pc, aa, ba, ca, l).unwrap();
    let inputs: Vec<(Vec<f64>, Vec<f64>)> = (0..40).map(|_| (g.vec(P), g.vec(P))).collect();
    let mut reference = LqgRef {
        na: NA,
        m: M,
        p: P,
        b: b.clone(),
        xh: vec![0.0; NA],
        up: vec![0.0; M],
    };
    let run = |c: &mut dyn Controller<f64>| {
        let mut out = Vec::new();
        for (y, r) in &inputs {
            let (mut ahead, mut yhat, mut u) = ([0.0; M], [0.0; P], [0.0; M]);
            assert!(c.control_ahead(r, &mut ahead));
            assert!(c.output_estimate(&mut yhat));
            let xh = c.state_estimate().to_vec();
            c.step(y, r, &mut u);
            out.push((u, ahead, yhat, xh));
        }
        out
    };
    let (gb, gf) = (run(&mut buf), run(&mut fixed));
    for (k, (y, r)) in inputs.iter().enumerate() {
        let yhat = mat_vec(ca, &reference.xh);
        let xh = reference.xh.clone();
        let u = reference.step(y, r);
        for got in [&gb[k], &gf[k]] {
            close(&got.0, &u, 1e-12, "LQG u");
            close(&got.1, &u, 1e-12, "LQG control_ahead");
            close(&got.2, &yhat, 1e-12, "LQG ŷ");
            close(&got.3, &xh, 1e-12, "LQG x̂");
        }
    }
    for c in [&buf as &dyn Controller<f64>, &fixed] {
        assert_eq!(
            (c.n_measurements(), c.n_references(), c.n_controls()),
            (P, P, M)
        );
    }
    buf.reset();
    fixed.reset();
    assert_eq!(run(&mut buf), gb);
    assert_eq!(run(&mut fixed), gf);
    // f32: the same loop within f32 rounding.
    let mut f = LqgFixed::<f32, NA, M, P>::new();
    f.load(k, ky, pc, aa, ba, ca, l).unwrap();
    for (k, (y, r)) in inputs.iter().enumerate() {
        let (y32, r32) = (y.map_f32(), r.map_f32());
        let mut u = [0.0f32; M];
        f.step(&y32, &r32, &mut u);
        for (i, (a, b)) in u.iter().zip(&gb[k].0).enumerate() {
            assert!((*a as f64 - b).abs() < 1e-4, "f32 u{i} at {k}");
        }
    }
}

trait MapF32 {
    fn map_f32(&self) -> Vec<f32>;
}

impl MapF32 for Vec<f64> {
    fn map_f32(&self) -> Vec<f32> {
        self.iter().map(|&v| v as f32).collect()
    }
}

#[test]
fn real_for_f32_and_f64() {
    fn check<R: Real>(tiny: R, normal: R) {
        assert_eq!(R::ZERO.to_f64(), 0.0);
        assert_eq!(R::ONE.to_f64(), 1.0);
        assert!(R::MIN_POSITIVE.to_f64() > 0.0 && R::MIN_POSITIVE.to_f64() < 1e-30);
        // Subnormals (either sign) flush to zero; normal numbers stay, MIN_POSITIVE too.
        assert_eq!(tiny.flush_subnormal().to_f64(), 0.0);
        assert_eq!((-tiny).flush_subnormal().to_f64(), 0.0);
        assert_eq!(normal.flush_subnormal().to_f64(), normal.to_f64());
        assert_eq!((-normal).flush_subnormal().to_f64(), -normal.to_f64());
        assert_eq!(
            R::MIN_POSITIVE.flush_subnormal().to_f64(),
            R::MIN_POSITIVE.to_f64()
        );
        assert_eq!((-normal).magnitude().to_f64(), normal.to_f64());
        assert_eq!(normal.magnitude().to_f64(), normal.to_f64());
        let (lo, hi) = (R::from_f64(-1.0), R::from_f64(2.0));
        assert_eq!(R::from_f64(-3.0).clamp_to(lo, hi).to_f64(), -1.0);
        assert_eq!(R::from_f64(5.0).clamp_to(lo, hi).to_f64(), 2.0);
        assert_eq!(R::from_f64(0.5).clamp_to(lo, hi).to_f64(), 0.5);
        assert_eq!(hi.clamp_to(lo, hi).to_f64(), 2.0);
        assert_eq!(R::from_f64(0.25).to_f64(), 0.25);
    }
    check::<f32>(f32::from_bits(1), 1.5e-30);
    check::<f64>(f64::from_bits(1), 1.5e-300);
    // f32 rounds to nearest on the way in and converts exactly on the way out.
    assert_eq!(f32::from_f64(0.1), 0.1f32);
    assert_eq!((0.1f32).to_f64(), 0.1f32 as f64);
    assert_ne!((0.1f32).to_f64(), 0.1);
    assert_eq!(f64::from_f64(0.1), 0.1);
    assert_eq!(f32::MIN_POSITIVE.to_f64(), f32::MIN_POSITIVE as f64);
    assert_eq!(<f64 as Real>::MIN_POSITIVE, f64::MIN_POSITIVE);
}

#[test]
fn products_against_a_plain_loop() {
    let mut g = Rng(5);
    for rows in [1, 2, 3, 4, 5, 8, 9, 16, 17, 25, 33] {
        for cols in [1, 2, 3, 5, 7, 12] {
            // Column-major M.
            let m = g.vec(rows * cols);
            let x = g.vec(cols);
            let y0 = g.vec(rows);
            let want: Vec<f64> = (0..rows)
                .map(|i| (0..cols).map(|j| m[j * rows + i] * x[j]).sum())
                .collect();
            for acc in [false, true] {
                let (mut a, mut b) = (y0.clone(), y0.clone());
                gemv(&m, &x, &mut a, acc);
                gemv_inline(&m, &x, &mut b, acc);
                let w: Vec<f64> = (0..rows)
                    .map(|i| want[i] + if acc { y0[i] } else { 0.0 })
                    .collect();
                close(&a, &w, 1e-14, &format!("gemv {rows}x{cols} acc {acc}"));
                assert_eq!(a, b, "gemv_inline is gemv");
            }
        }
        let a = g.vec(rows);
        let b = g.vec(rows);
        let want: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - want).abs() < 1e-14);
    }
    // The fixed-size forms give gemv's numbers bit for bit.
    let m: [[f64; 3]; 5] = core::array::from_fn(|_| core::array::from_fn(|_| g.next()));
    let x: [f64; 5] = core::array::from_fn(|_| g.next());
    let flat: Vec<f64> = m.iter().flatten().copied().collect();
    for acc in [false, true] {
        let mut y = [0.25, -0.5, 1.0];
        let mut z = y.to_vec();
        gemv_fixed(&m, &x, &mut y, acc);
        gemv(&flat, &x, &mut z, acc);
        assert_eq!(y.to_vec(), z);
    }
    // Columns: two blocks, a skipped block of zeros, from a given y.
    let y0 = [0.5, -1.0, 2.0];
    let mut c = Columns::<f64, 3, 2>::from_y(&y0);
    let (m1, m2): ([[f64; 3]; 2], [[f64; 3]; 3]) = (
        core::array::from_fn(|j| m[j]),
        core::array::from_fn(|j| m[j + 2]),
    );
    c.add(&m1, &[x[0], x[1]]);
    c.skip(1);
    c.add(&m2, &[x[2], x[3], x[4]]);
    let mut full = [[0.0; 3]; 6];
    full[..2].copy_from_slice(&m1);
    full[3..].copy_from_slice(&m2);
    let mut want = y0;
    gemv_fixed(&full, &[x[0], x[1], 0.0, x[2], x[3], x[4]], &mut want, true);
    assert_eq!(c.finish(), want);
    let mut fresh = Columns::<f64, 3, 4>::default();
    fresh.add(&m1, &[x[0], x[1]]);
    let mut w = [0.0; 3];
    gemv_fixed(&m1, &[x[0], x[1]], &mut w, false);
    assert_eq!(fresh.finish(), w);
}

/// gemv's documented order, written out: y_i = (sum of its accumulator sets, joined
/// pairwise), column j into set j mod G, set 0 starting from y with `acc`; G = 4 up to 4
/// rows, 2 up to 16, and above 16 rows 2 in the panels of eight rows and 4 in the rows
/// left over.
fn gemv_documented(m: &[f64], x: &[f64], y: &mut [f64], acc: bool) {
    let rows = y.len();
    let panel_rows = if rows > 16 { rows - rows % 8 } else { 0 };
    for i in 0..rows {
        let g = match rows {
            0..=4 => 4,
            5..=16 => 2,
            _ if i < panel_rows => 2,
            _ => 4,
        };
        let mut s = vec![0.0; g];
        if acc {
            s[0] = y[i];
        }
        for (j, xj) in x.iter().enumerate() {
            s[j % g] += m[j * rows + i] * xj;
        }
        y[i] = if g == 4 {
            (s[0] + s[1]) + (s[2] + s[3])
        } else {
            s[0] + s[1]
        };
    }
}

#[test]
fn gemv_sums_in_its_documented_order() {
    let mut g = Rng(7);
    for rows in 1..=41 {
        for cols in [1, 2, 5, 7, 11] {
            // Entries of very different magnitudes, so that another order rounds differently.
            let m: Vec<f64> = (0..rows * cols)
                .map(|k| g.next() * 10f64.powi((k % 9) as i32 - 4))
                .collect();
            let x = g.vec(cols);
            for acc in [false, true] {
                let y0 = g.vec(rows);
                let (mut a, mut b) = (y0.clone(), y0.clone());
                gemv(&m, &x, &mut a, acc);
                gemv_documented(&m, &x, &mut b, acc);
                assert_eq!(a, b, "{rows}x{cols}, acc {acc}");
            }
        }
    }
}

/// LqgFixed sums as Lqg does, bit for bit, also where n_a + m and n_a · m fall on
/// different sides of 4 (the choice of accumulator sets).
#[test]
fn the_fixed_lqg_is_the_buffer_lqg_bit_for_bit() {
    fn check<const NA: usize, const M: usize, const P: usize>(g: &mut Rng) {
        let lens = [M * NA, M * P, M * M, NA * NA, NA * M, P * NA, NA * P];
        let b: [Vec<f64>; 7] = lens.map(|n| g.vec(n));
        let [k, ky, pc, aa, ba, ca, l] = &b;
        let mut buf = Lqg::new(
            NA,
            M,
            P,
            vec![0.0; Lqg::<f64, Vec<f64>>::storage_len(NA, M, P)],
        )
        .unwrap();
        let mut fixed = LqgFixed::<f64, NA, M, P>::new();
        buf.load(k, ky, pc, aa, ba, ca, l).unwrap();
        fixed.load(k, ky, pc, aa, ba, ca, l).unwrap();
        for _ in 0..20 {
            let (y, r) = (g.vec(P), g.vec(P));
            let (mut a1, mut a2) = (vec![0.0; M], vec![0.0; M]);
            fixed.control_ahead(&r, &mut a1);
            buf.control_ahead(&r, &mut a2);
            let (mut u1, mut u2) = (vec![0.0; M], vec![0.0; M]);
            fixed.step(&y, &r, &mut u1);
            buf.step(&y, &r, &mut u2);
            assert_eq!(a1, u1, "({NA},{M},{P}) control_ahead");
            assert_eq!(u1, u2, "({NA},{M},{P}) u");
            // Lqg's control_ahead sums in another order: equal to rounding.
            close(&a2, &u2, 1e-14, "Lqg control_ahead");
            assert_eq!(fixed.estimate().to_vec(), buf.estimate().to_vec());
        }
    }
    let mut g = Rng(8);
    check::<4, 1, 1>(&mut g);
    check::<1, 4, 2>(&mut g);
    check::<2, 2, 2>(&mut g);
    check::<3, 1, 1>(&mut g);
    check::<6, 2, 2>(&mut g);
}

/// gemv's dispatch by row count: each size's kernel against the fixed-size product of the
/// same size, which sums in the documented order (four accumulator sets up to 4 rows, two
/// up to 16), bit for bit.
#[test]
fn gemv_sums_in_the_documented_order_for_every_size() {
    fn check<const ROWS: usize, const COLS: usize>(g: &mut Rng) {
        // Entries of very different magnitudes, so that another order rounds differently.
        let m: [[f64; ROWS]; COLS] = core::array::from_fn(|j| {
            core::array::from_fn(|i| g.next() * 10f64.powi(((i + 3 * j) % 9) as i32 - 4))
        });
        let x: [f64; COLS] = core::array::from_fn(|_| g.next());
        let flat: Vec<f64> = m.iter().flatten().copied().collect();
        for acc in [false, true] {
            let mut y: [f64; ROWS] = core::array::from_fn(|_| g.next());
            let mut z = y.to_vec();
            gemv_fixed(&m, &x, &mut y, acc);
            gemv(&flat, &x, &mut z, acc);
            assert_eq!(y.to_vec(), z, "{ROWS}x{COLS}, acc {acc}");
        }
    }
    let mut g = Rng(6);
    macro_rules! sizes {
        ($($r:literal)*) => {$(
            check::<$r, 7>(&mut g);
            check::<$r, 11>(&mut g);
        )*};
    }
    sizes!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17);
}

#[test]
fn complementary_filter_follows_its_law() {
    use tiller_core::ComplementaryFilter;
    assert!(ComplementaryFilter::new(1.5f64, 0.01).is_none());
    assert!(ComplementaryFilter::new(-0.1f64, 0.01).is_none());
    assert!(ComplementaryFilter::new(0.5f64, 0.0).is_none());
    assert!(ComplementaryFilter::new(0.5f64, f64::INFINITY).is_none());
    let (a, dt) = (0.9f64, 0.02);
    let mut f = ComplementaryFilter::new(a, dt).unwrap();
    assert!((f.time_constant() - 0.18).abs() < 1e-12);
    // Against the recursion written out, on a varying rate and angle.
    let mut theta = 0.0f64;
    for k in 0..200 {
        let (w, acc) = ((k as f64 * 0.1).sin(), (k as f64 * 0.05).cos() * 3.0);
        theta = a * (theta + w * dt) + (1.0 - a) * acc;
        assert_eq!(f.update(w, acc), theta, "k = {k}");
    }
    assert_eq!(f.angle(), theta);
    // α = 1 integrates the gyroscope alone; α = 0 is the accelerometer alone.
    let mut g = ComplementaryFilter::new(1.0f64, 0.5).unwrap();
    g.reset(1.0);
    assert_eq!(g.update(2.0, 100.0), 2.0);
    assert!(g.time_constant().is_infinite());
    let mut h = ComplementaryFilter::new(0.0f32, 0.5).unwrap();
    assert_eq!(h.update(2.0, 7.0), 7.0);
}
