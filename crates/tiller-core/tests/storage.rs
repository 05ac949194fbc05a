//! The accessors firmware export reads: `storage` and `from_storage` rebuild a runtime
//! that steps exactly as the original (its parameters kept, its state reset), a buffer of
//! the wrong length is refused, and `matrix`, `blocks`, `gain` and `dims` give the loaded
//! parameters in their documented layouts.

use tiller_core::{Controller, Dlqti, IncrementalPid, Lqg, Lqi, StateFeedbackBuf};

/// Steps two controllers side by side on the same inputs and compares their controls.
fn same_steps<A: Controller<f64>, B: Controller<f64>>(a: &mut A, b: &mut B, samples: usize) {
    let (ny, nr, nu) = (a.n_measurements(), a.n_references(), a.n_controls());
    let (mut ua, mut ub) = (vec![0.0; nu], vec![0.0; nu]);
    for k in 0..samples {
        let y: Vec<f64> = (0..ny)
            .map(|i| ((k * 7 + i * 3) % 11) as f64 * 0.1 - 0.4)
            .collect();
        let r: Vec<f64> = (0..nr).map(|i| 1.0 + i as f64 * 0.5).collect();
        a.step(&y, &r, &mut ua);
        b.step(&y, &r, &mut ub);
        assert_eq!(ua, ub, "sample {k}");
    }
}

#[test]
fn lqg_from_storage_is_the_same_runtime_at_rest() {
    let (na, m, p) = (3, 1, 1);
    let len = Lqg::<f64, Vec<f64>>::storage_len(na, m, p);
    let mut a = Lqg::new(na, m, p, vec![0.0; len]).unwrap();
    a.load(
        &[0.4, 0.2, 0.1],
        &[0.5],
        &[2.0],
        &[1.0, 0.9, 0.1, 0.0, 0.8, 0.2, 0.0, 0.0, 0.7],
        &[0.2, 0.1, 0.3],
        &[1.0, 0.0, 0.0],
        &[0.6, 0.1, 0.05],
    )
    .unwrap();
    // Run it a while: from_storage must reset the state it copies.
    let mut u = [0.0];
    a.step(&[0.3], &[1.0], &mut u);
    let mut b = Lqg::from_storage(na, m, p, a.storage().to_vec()).unwrap();
    a.reset();
    same_steps(&mut a, &mut b, 40);
    assert_eq!(b.dims(), (na, m, p));
    assert_eq!(b.matrix().len(), (na + m) * (na + 2 * p));
    // C_a column-major: [1, 0, 0] as a 1 x 3 row.
    assert_eq!(b.output_matrix(), &[1.0, 0.0, 0.0]);
    // M's Δu row, y column is 0; its r column is Pc Ky = 1.
    let rows = na + m;
    assert_eq!(b.matrix()[na * rows + na], 0.0);
    assert_eq!(b.matrix()[(na + 1) * rows + na], 1.0);
    assert!(Lqg::from_storage(na, m, p, vec![0.0; len - 1]).is_none());
}

#[test]
fn dlqti_and_lqi_from_storage_and_their_blocks() {
    let mut a = Dlqti::new(
        2,
        1,
        1,
        vec![0.0; Dlqti::<f64, Vec<f64>>::storage_len(2, 1, 1)],
    )
    .unwrap();
    a.load(&[2.0, 0.5], &[0.7], &[1.0, 0.0]).unwrap();
    let mut u = [0.0];
    a.step(&[0.3, 0.1], &[1.0], &mut u);
    let mut b = Dlqti::from_storage(2, 1, 1, a.storage().to_vec()).unwrap();
    a.reset();
    same_steps(&mut a, &mut b, 30);
    assert_eq!(b.blocks(), [&[2.0, 0.5][..], &[0.7][..], &[1.0, 0.0][..]]);
    assert_eq!(b.dims(), (2, 1, 1));
    assert!(Dlqti::from_storage(2, 1, 1, vec![0.0; 3]).is_none());

    let mut a = Lqi::new(
        2,
        1,
        1,
        vec![0.0; Lqi::<f64, Vec<f64>>::storage_len(2, 1, 1)],
    )
    .unwrap();
    a.load(&[1.5, 0.2], &[-0.8], &[1.0, 0.0], &[0.0], 0.1)
        .unwrap();
    a.step(&[0.3, 0.1], &[1.0], &mut u);
    let mut b = Lqi::from_storage(2, 1, 1, a.storage().to_vec()).unwrap();
    assert_eq!(
        b.integrator(),
        &[0.0],
        "from_storage starts the integrator at rest"
    );
    a.reset();
    same_steps(&mut a, &mut b, 30);
    let (blocks, h) = b.blocks();
    assert_eq!(
        blocks,
        [&[1.5, 0.2][..], &[-0.8][..], &[1.0, 0.0][..], &[0.0][..]]
    );
    assert_eq!(h, 0.1);
    assert_eq!(b.dims(), (2, 1, 1));
    assert!(Lqi::from_storage(2, 1, 1, vec![0.0; 2]).is_none());
}

#[test]
fn state_feedback_gain_and_dims() {
    let c = StateFeedbackBuf::new(3, 2, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
    assert_eq!(c.dims(), (3, 2));
    assert_eq!(c.gain(), &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
}

#[test]
fn incremental_pid_coefficients_and_limits() {
    let c = IncrementalPid::new([2.0f32, -1.5, 0.25]);
    assert_eq!(c.coefficients(), &[2.0, -1.5, 0.25]);
    assert_eq!(c.limits(), None);
    let c = c.with_limits(-1.0, 3.0).unwrap();
    assert_eq!(c.limits(), Some((-1.0, 3.0)));
}
