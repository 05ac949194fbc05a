//! `cargo bench -p tiller`: the standard workloads of `tiller bench`, timed in-process
//! (median and minimum over repetitions after a warm-up).

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    println!("c2d (ZOH, Ts = 0.1): n, m, median ms, min ms, reps");
    for r in tiller::bench::bench_c2d(2.0) {
        println!(
            "{:>5} {:>4} {:>10.4} {:>10.4} {:>6}",
            r.n,
            r.m,
            r.timing.median_s * 1e3,
            r.timing.min_s * 1e3,
            r.timing.reps
        );
    }
    println!("dare (robust, rho(A) = 1.05, Q = R = I): n, m, median ms, min ms, reps, residual");
    for r in tiller::bench::bench_dare(2.0) {
        println!(
            "{:>5} {:>4} {:>10.4} {:>10.4} {:>6} {:>10.2e}",
            r.n,
            r.m,
            r.timing.median_s * 1e3,
            r.timing.min_s * 1e3,
            r.timing.reps,
            r.rel_residual
        );
    }
    let t = tiller::bench::bench_lqg(2.0);
    println!(
        "helicopter LQG design: median {:.4} ms, min {:.4} ms, {} reps",
        t.median_s * 1e3,
        t.min_s * 1e3,
        t.reps
    );
    for (what, r) in [
        (
            "closed loop, LQG, compile-time sizes",
            tiller::bench::bench_closed_loop(2.0, true),
        ),
        (
            "closed loop, LQG, run-time sizes",
            tiller::bench::bench_closed_loop(2.0, false),
        ),
        (
            "Monte Carlo, helicopter LQG",
            tiller::bench::bench_monte_carlo(2.0),
        ),
        (
            "nonlinear CyberShip I, RK4",
            tiller::bench::bench_nonlinear(2.0, false),
        ),
        (
            "nonlinear CyberShip I with kinematics, RK4",
            tiller::bench::bench_nonlinear(2.0, true),
        ),
    ] {
        println!(
            "{what}: n = {}, m = {}, p = {}, {} steps x {} runs: median {:.2} ms, min {:.2} ms, {} reps",
            r.n,
            r.m,
            r.p,
            r.steps,
            r.runs,
            r.timing.median_s * 1e3,
            r.timing.min_s * 1e3,
            r.timing.reps
        );
    }
    for (what, r) in [
        ("arx ARX(4, 4, 1)", tiller::bench::bench_arx(2.0)),
        ("rls ARX(5, 5, 1)", tiller::bench::bench_rls(2.0)),
    ] {
        println!(
            "{what}: {} samples, {} parameters: median {:.2} ms, min {:.2} ms, {} reps",
            r.samples,
            r.params,
            r.timing.median_s * 1e3,
            r.timing.min_s * 1e3,
            r.timing.reps
        );
    }
    let g = tiller::bench::bench_pid_grid(2.0);
    println!(
        "pid_grid: {} points x {} samples: median {:.2} ms, min {:.2} ms, {} reps",
        g.points,
        g.samples,
        g.timing.median_s * 1e3,
        g.timing.min_s * 1e3,
        g.timing.reps
    );
    let f = tiller::bench::bench_frame_roundtrip(1.0);
    println!(
        "frame_roundtrip: {} values, {} bytes: median {:.3} us, min {:.3} us, {} reps",
        f.values,
        f.wire_bytes,
        f.timing.median_s * 1e6,
        f.timing.min_s * 1e6,
        f.timing.reps
    );
}
