//! Delays as model attributes: the FOPDT bench plant sampled exactly, c2d of fractional
//! delays against the continuous response, absorb_delay, interconnections, designs.

use tiller::discretize::{Method, c2d, d2c};
use tiller::linalg::diag;
use tiller::lti::{
    Domain, FeedbackSign, StateSpace, Tf, absorb_delay, feedback, series, ss2tf, tf2ss,
};
use tiller::plants::Fopdt;
use tiller::sim::{Feedback, Profile, Scenario, Trace, simulate, step_response};

/// The bench's reaction-curve model at 10 ms (examples/bench_fopdt_step.toml).
fn bench() -> (Fopdt, StateSpace) {
    let f = Fopdt::new(0.6365, 3.7412, 1.1224).unwrap();
    let g = f.sampled(0.01).unwrap();
    (f, g)
}

#[test]
fn the_bench_fopdt_is_a_second_order_rational_part_and_112_samples() {
    let (f, g) = bench();
    assert_eq!(
        (g.n(), g.input_delay(), g.output_delay()),
        (2, &[112.0][..], &[0.0][..])
    );
    // L = 112 Ts + ε, ε = 0.0024 s: (b1 z + b2) / (z (z − a)) z^-112.
    let (ts, eps) = (0.01, 1.1224 - 1.12);
    let a = (-ts / f.tau).exp();
    let e = (-(ts - eps) / f.tau).exp();
    let (b1, b2) = (f.k * (1.0 - e), f.k * (e - a));
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1.0);
    let h = ss2tf(&g).unwrap();
    let (num, den) = (h.get(0, 0).num().coeffs(), h.get(0, 0).den().coeffs());
    assert!(close(num[0], b1) && close(num[1], b2), "{num:?}");
    assert_eq!(den.len(), 3);
    assert!(
        close(den[0], 1.0) && close(den[1], -a) && den[2] == 0.0,
        "{den:?}"
    );
    let z = g.zeros().unwrap();
    assert!(
        z.len() == 1 && close(z[0].re, -b2 / b1) && z[0].im == 0.0,
        "{z:?}"
    );
    assert!((z[0].re + 0.3154).abs() < 1e-4);
    let p = g.poles().unwrap();
    assert!(p.iter().any(|p| p.norm() < 1e-15) && p.iter().any(|p| close(p.re, a)));
    assert!(close(g.dcgain().unwrap()[(0, 0)], 0.6365));
    assert_eq!(g.io_delay()[(0, 0)], 112.0);
}

#[test]
fn the_delay_line_gives_the_exact_sampled_response() {
    let (f, g) = bench();
    // K (1 − e^(−(t − L)/τ)) for t ≥ L, at every sample of 30 s.
    let tr = step_response(&g, 0, 3001).unwrap();
    for (k, y) in tr.y.iter().enumerate() {
        let t = k as f64 * 0.01;
        let want = if t <= f.l {
            0.0
        } else {
            f.k * (1.0 - (-(t - f.l) / f.tau).exp())
        };
        assert!((y - want).abs() < 1e-12, "k = {k}: {y} vs {want}");
    }
    // The same run with the delay as 112 states: equal to rounding (the sums of the
    // 114-state product are taken in another order, and the lag, a = 0.9973, carries
    // each sample's rounding on for about 1/(1 − a) = 375 samples).
    let chain = absorb_delay(&g).unwrap();
    assert_eq!((chain.n(), chain.has_delay()), (114, false));
    let tc = step_response(&chain, 0, 3001).unwrap();
    let worst =
        tr.y.iter()
            .zip(&tc.y)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
    assert!(worst <= 1e-13, "{worst}");
    // A closed loop through the engine uses the same delay lines: an output-feedback
    // controller that passes its reference through sees the same step.
    let mut pass = tiller::sim::PassThrough { p: 1, m: 1 };
    let sc = Scenario::new(3001)
        .feedback(Feedback::Output)
        .refs(Profile::steps(vec![(0.0, vec![1.0])], 1).unwrap());
    let mut te = Trace::with_capacity((2, 1, 1, 1), 3001);
    simulate(&g, &mut pass, &sc, &mut te).unwrap();
    assert_eq!(te.y, tr.y);
}

#[test]
fn c2d_of_fractional_and_whole_delays_is_exact_for_held_inputs() {
    // G(s) = e^(−τ s) [1/(s+1), 0; 0, 2/(s+3)] with two input delays and a whole-sample
    // output delay, at Ts = 0.1.
    let g = StateSpace::new(
        diag(&[-1.0, -3.0]),
        diag(&[1.0, 2.0]),
        diag(&[1.0, 1.0]),
        diag(&[0.0, 0.0]),
        Domain::Continuous,
    )
    .unwrap()
    .with_delays(Some(vec![0.23, 0.3]), Some(vec![0.0, 0.2]))
    .unwrap();
    let gd = c2d(&g, 0.1, Method::Zoh).unwrap();
    assert_eq!(gd.input_delay(), &[2.0, 3.0]);
    assert_eq!(gd.output_delay(), &[0.0, 2.0]);
    assert_eq!(gd.n(), 3, "one state for the one fractional delay");
    for (j, (tau, gain, pole)) in [(0.23, 1.0, 1.0), (0.5, 2.0 / 3.0, 3.0)]
        .into_iter()
        .enumerate()
    {
        let tr = step_response(&gd, j, 40).unwrap();
        for k in 0..40 {
            let t = k as f64 * 0.1;
            let want = if t <= tau {
                0.0
            } else {
                gain * (1.0 - (-pole * (t - tau)).exp())
            };
            let got = tr.y[k * 2 + j];
            assert!(
                (got - want).abs() < 1e-13,
                "input {j}, k = {k}: {got} vs {want}"
            );
        }
    }
    // Fractions need ZOH; whole samples go with any method; d2c gives seconds back.
    assert!(c2d(&g, 0.1, Method::Tustin { prewarp: None }).is_err());
    let whole = g.clone().with_delays(Some(vec![0.2, 0.3]), None).unwrap();
    let gt = c2d(&whole, 0.1, Method::Tustin { prewarp: None }).unwrap();
    assert_eq!(gt.input_delay(), &[2.0, 3.0]);
    let back = d2c(&c2d(&whole, 0.1, Method::Zoh).unwrap(), Method::Zoh).unwrap();
    for (a, b) in back.input_delay().iter().zip([0.2, 0.3]) {
        assert!((a - b).abs() < 1e-15);
    }
    // A fractional output delay of a MIMO model cannot move to the inputs.
    let bad = g.with_delays(None, Some(vec![0.05, 0.0])).unwrap();
    let e = c2d(&bad, 0.1, Method::Zoh).unwrap_err().to_string();
    assert!(
        e.contains("output_delay[0] = 0.05 s is not a whole number"),
        "{e}"
    );
}

#[test]
fn a_siso_output_delay_moves_to_the_input() {
    let lag = tf2ss(&Tf::new(&[1.0], &[1.0, 1.0], Domain::Continuous).unwrap()).unwrap();
    let out = c2d(
        &lag.clone().with_delays(None, Some(vec![0.25])).unwrap(),
        0.1,
        Method::Zoh,
    )
    .unwrap();
    let inp = c2d(
        &lag.with_delays(Some(vec![0.25]), None).unwrap(),
        0.1,
        Method::Zoh,
    )
    .unwrap();
    assert_eq!(out, inp);
}

#[test]
fn delays_are_validated_and_carried_or_refused_by_interconnections() {
    let one = |ts: Option<f64>| {
        let dom = ts.map_or(Domain::Continuous, Domain::Discrete);
        StateSpace::new(diag(&[0.5]), diag(&[1.0]), diag(&[1.0]), diag(&[0.0]), dom).unwrap()
    };
    let d = one(Some(1.0));
    for (v, want) in [
        (-1.0, "a delay must be finite and >= 0"),
        (f64::NAN, "a delay must be finite and >= 0"),
        (1.5, "a whole number of samples"),
    ] {
        let e = d
            .clone()
            .with_delays(Some(vec![v]), None)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("input_delay[0]") && e.contains(want), "{e}");
    }
    let e = d
        .clone()
        .with_delays(Some(vec![1.0, 2.0]), None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("has 2 entries, the model has 1 inputs"), "{e}");
    // In series a delay between the models joins the first one's input.
    let d2 = d
        .clone()
        .with_delays(Some(vec![2.0]), Some(vec![1.0]))
        .unwrap();
    let s = series(&d2, &d2).unwrap();
    assert_eq!(
        (s.input_delay(), s.output_delay()),
        (&[5.0][..], &[1.0][..])
    );
    // A delay inside a feedback loop is not an input or output delay.
    let e = feedback(&d2, &d, FeedbackSign::Negative)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("a delay inside a feedback loop") && e.contains("absorb_delay"),
        "{e}"
    );
    // A continuous delay has no finite realisation.
    let c = one(None).with_delays(Some(vec![0.1]), None).unwrap();
    assert!(absorb_delay(&c).unwrap_err().to_string().contains("pade"));
    // State-space designs refuse a delayed model, naming absorb_delay.
    let q = diag(&[1.0, 1.0]);
    let e = tiller::design::lqi(&d2, q.as_ref(), diag(&[1.0]).as_ref())
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("LQI needs the whole state") && e.contains("absorb_delay"),
        "{e}"
    );
}
