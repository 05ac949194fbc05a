//! `tiller simulate` without a `[design]`: open loops (MATLAB's `lsim` and its time vector, the per-input `step`), nonlinear plants integrated open loop, and open-loop noise.

use crate::common::*;

#[test]
fn step_per_input_is_matlabs_step() {
    // G(s) = [1/(s+1), 0; 0.5/(s+2), 1/(s+2)]: MATLAB's step(sys) steps each input alone.
    let f = bad(
        "step2.toml",
        "[model]\na = [[-1.0, 0.0], [0.0, -2.0]]\nb = [[1.0, 0.0], [0.5, 1.0]]\nc = [[1.0, 0.0], [0.0, 1.0]]\n[simulation]\nts = 0.1\nt_final = 20.0\nstep = true\n",
    );
    let v = json_of(&["simulate", f.to_str().unwrap(), "--json"]);
    assert_eq!(v["step"], "per-input");
    let yf = |i: usize, j: usize| v["y_final"][i][j].as_f64().unwrap();
    // Final values → the DC gain [1, 0; 0.25, 0.5] (e^-20 and e^-40 away).
    for (i, j, g) in [(0, 0, 1.0), (0, 1, 0.0), (1, 0, 0.25), (1, 1, 0.5)] {
        assert!(
            (yf(i, j) - g).abs() < 1e-8,
            "y_final[{i}][{j}] = {}",
            yf(i, j)
        );
    }
    // Output 0 from input 0 is 1 − e^(−t): MATLAB's rise time ln 9; no response from
    // input 1 has no rise time.
    let rise = v["step_info"][0][0]["rise_time"].as_f64().unwrap();
    assert!((rise - 9f64.ln()).abs() < 2e-3, "{rise}");
    assert!(v["step_info"][0][1]["rise_time"].is_null());
    let csv = std::env::temp_dir().join(format!("tiller-step2-{}.csv", std::process::id()));
    let r = tiller(&[
        "simulate",
        f.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(
        text.lines().next(),
        Some("t,y_0_u_0,y_0_u_1,y_1_u_0,y_1_u_1")
    );
    assert_eq!(text.lines().count(), 202);
    let _ = std::fs::remove_file(csv);
    // A step and explicit inputs together are refused, naming the key.
    let both = bad(
        "step_inputs.toml",
        &std::fs::read_to_string(&f).unwrap().replace(
            "step = true\n",
            "step = true\ninputs = [{ t = 0, u = [1, 1] }]\n",
        ),
    );
    let r = tiller(&["simulate", both.to_str().unwrap()]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("simulation.inputs") && r.stderr.contains("step = true"),
        "{}",
        r.stderr
    );
}

#[test]
fn simulate_open_loop_and_nonlinear_plants() {
    // A continuous first-order lag sampled exactly (ZOH): y(k) = 1 − e^(−k Ts).
    let lag = bad(
        "lag.toml",
        "[model]\ndomain = \"continuous\"\na = [[-1.0]]\nb = [[1.0]]\nc = [[1.0]]\n[simulation]\nts = 0.1\nt_final = 20\ninputs = [{ t = 0, u = [1] }]\n",
    );
    let csv = std::env::temp_dir().join(format!("tiller-lag-{}.csv", std::process::id()));
    let r = tiller(&[
        "simulate",
        lag.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0], "t,y_0,u_0,x_0",
        "no reference columns in an open loop"
    );
    for (k, line) in lines.iter().skip(1).enumerate() {
        let y: f64 = line.split(',').nth(1).unwrap().parse().unwrap();
        assert!(
            (y - (1.0 - (-0.1 * k as f64).exp())).abs() < 1e-13,
            "k = {k}: {y}"
        );
    }
    let _ = std::fs::remove_file(csv);
    let v = json_of(&["simulate", lag.to_str().unwrap(), "--json"]);
    assert_eq!(v["open_loop"], true);
    // 0:Ts:t_final, as MATLAB's lsim: the last sample is at t_final.
    assert_eq!(v["n_steps"], 201);
    assert_eq!(lines.len(), 202);
    assert!(lines[201].starts_with("20,"), "{}", lines[201]);
    assert_eq!(v["step"], "inputs");
    // MATLAB stepinfo of 1 − e^(−t): rise ln 9, settling ln 50 (interpolated on 0.1 s).
    let si = &v["step_info"][0];
    assert!(
        (si["rise_time"].as_f64().unwrap() - 9f64.ln()).abs() < 2e-3,
        "{si}"
    );
    assert!(
        (si["settling_time"].as_f64().unwrap() - 50f64.ln()).abs() < 2e-3,
        "{si}"
    );
    // python-control's convention reports sample times instead.
    let pc = bad(
        "lag_pc.toml",
        &std::fs::read_to_string(&lag).unwrap().replace(
            "[simulation]\n",
            "[simulation]\nstep_info = \"python-control\"\n",
        ),
    );
    let w = json_of(&["simulate", pc.to_str().unwrap(), "--json"]);
    let rise = w["step_info"][0]["rise_time"].as_f64().unwrap();
    assert!(((rise / 0.1) - (rise / 0.1).round()).abs() < 1e-9, "{rise}");
    // A biproper discrete model: the feedthrough shows at k = 0, and a ramp input.
    let bip = bad(
        "biproper.toml",
        "[model]\ndomain = \"discrete\"\nts = 1\na = [[0.5]]\nb = [[1.0]]\nc = [[0.5]]\nd = [[1.0]]\n[simulation]\nt_final = 3\ninputs = [{ t = 0, u = [0], slope = [1] }]\n",
    );
    let v = json_of(&["simulate", bip.to_str().unwrap(), "--json"]);
    // u = 0, 1, 2, 3: x = 0, 0, 1, 2.5, so y(3) = 0.5·2.5 + 3.
    assert_eq!(v["y_final"][0], 4.25);
    assert!(v["step_info"].is_null(), "a ramp is not a step");
    // Open-loop noise: x(k+1) = 0.5 x(k) + w(k), y(k) = x(k) + v(k) with zero input, so
    // var y = σw²/(1 − 0.25) + σv² = 0.01/0.75 + 0.04; the same seed gives the same run.
    let noisy = |seed: u64| {
        bad(
            &format!("ol_noisy_{seed}.toml"),
            &format!(
                "[model]\ndomain = \"discrete\"\nts = 1\na = [[0.5]]\nb = [[1.0]]\nc = [[1.0]]\n[model.noise]\nw_var = [0.01]\nv_var = [0.04]\n[simulation]\nt_final = 20000\ninputs = [{{ t = 0, u = [0] }}]\nnoise = true\nseed = {seed}\n"
            ),
        )
    };
    let ys = |seed: u64| {
        let csv =
            std::env::temp_dir().join(format!("tiller-ol-noise-{seed}-{}.csv", std::process::id()));
        let r = tiller(&[
            "simulate",
            noisy(seed).to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        assert!(r.stdout.contains("with noise"), "{}", r.stdout);
        let text = std::fs::read_to_string(&csv).unwrap();
        let _ = std::fs::remove_file(&csv);
        assert!(text.starts_with("t,y_0,u_0,x_0\n"), "no reference columns");
        text.lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap())
            .collect::<Vec<f64>>()
    };
    let (a, b, c) = (ys(4), ys(4), ys(5));
    assert_eq!(a, b);
    assert_ne!(a, c);
    let var = a.iter().map(|y| y * y).sum::<f64>() / a.len() as f64;
    let want = 0.01 / 0.75 + 0.04;
    assert!(
        (var / want - 1.0).abs() < 0.05,
        "var y = {var}, want {want}"
    );
    let v = json_of(&["simulate", noisy(4).to_str().unwrap(), "--json"]);
    assert_eq!(v["noise"], true);
    // Bad open-loop input.
    let base =
        "[model]\ndomain = \"continuous\"\na = [[-1.0]]\nb = [[1.0]]\nc = [[1.0]]\n[simulation]\n";
    for (name, sim, want) in [
        (
            "nots.toml",
            "t_final = 1\n",
            "simulation.ts: missing: a continuous model needs the output sample time ts",
        ),
        (
            "ol_noise.toml",
            "ts = 0.1\nt_final = 1\nnoise = true\n",
            "model.noise: missing: noise = true needs [model.noise]",
        ),
        (
            "ol_seed.toml",
            "ts = 0.1\nt_final = 1\nseed = 3\n",
            "simulation.seed: has no effect without noise = true",
        ),
        (
            "ol_runs.toml",
            "ts = 0.1\nt_final = 1\nruns = 3\n",
            "simulation.runs: is for a closed loop",
        ),
        (
            "ol_u.toml",
            "ts = 0.1\nt_final = 1\ninputs = [{ t = 0, u = [1, 2] }]\n",
            "simulation.inputs[0].u: has 2 values, the model has 1 inputs",
        ),
        (
            "ol_ts.toml",
            "ts = -0.1\nt_final = 1\n",
            "simulation.ts: must be positive, got -0.1",
        ),
    ] {
        fails(name, &format!("{base}{sim}"), &["simulate"], 2, want);
    }
    fails(
        "ol_dts.toml",
        "[model]\ndomain = \"discrete\"\nts = 0.1\na = [[0.5]]\nb = [[1.0]]\nc = [[1.0]]\n[simulation]\nts = 0.2\nt_final = 1\n",
        &["simulate"],
        2,
        "simulation.ts: the model is discrete with Ts = 0.1; ts = 0.2 would resample it",
    );
    // A first-order-plus-dead-time plant, its delay sampled exactly (L = 3.5 Ts): the step
    // shows from k = 4 on, and matches K (1 − e^(−(t − L)/τ)) at every sample.
    let fo = "[model]\nplant = \"fopdt\"\ndiscretize = { ts = 0.1, method = \"zoh\" }\n[model.params]\nk = 0.6365\ntau = 3.7412\nl = 0.35\ndelay = \"exact\"\n[simulation]\nt_final = 30\ninputs = [{ t = 0, u = [1] }]\n";
    let fof = bad("fopdt.toml", fo);
    let csv = std::env::temp_dir().join(format!("tiller-fopdt-{}.csv", std::process::id()));
    let r = tiller(&[
        "simulate",
        fof.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for (k, line) in std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .enumerate()
    {
        let y: f64 = line.split(',').nth(1).unwrap().parse().unwrap();
        let t = k as f64 * 0.1;
        let want = if t < 0.35 {
            0.0
        } else {
            0.6365 * (1.0 - (-(t - 0.35) / 3.7412).exp())
        };
        assert!((y - want).abs() < 1e-12, "k = {k}: {y} vs {want}");
    }
    let _ = std::fs::remove_file(csv);
    // The Padé version approximates it: the same final value, n = 1 + order.
    let pade = bad(
        "fopdt_pade.toml",
        &fo.replace("delay = \"exact\"", "pade_order = 3"),
    );
    let v = json_of(&["simulate", pade.to_str().unwrap(), "--json"]);
    let w = json_of(&["simulate", fof.to_str().unwrap(), "--json"]);
    let (a, b) = (
        v["y_final"][0].as_f64().unwrap(),
        w["y_final"][0].as_f64().unwrap(),
    );
    assert!((a - b).abs() < 1e-4, "{a} vs {b}");
    for (name, text, want) in [
        (
            "fo_tau.toml",
            fo.replace("tau = 3.7412", "tau = 0"),
            "fopdt: the time constant must be positive",
        ),
        (
            "fo_delay.toml",
            fo.replace("delay = \"exact\"", "delay = \"thiran\""),
            "model.params.delay: unknown delay model \"thiran\" (pade or exact)",
        ),
        (
            "fo_method.toml",
            fo.replace("method = \"zoh\"", "method = \"tustin\""),
            "model.discretize.method: an exact sampled delay is ZOH",
        ),
        (
            "fo_order.toml",
            fo.replace("delay = \"exact\"", "pade_order = 0"),
            "model.params.pade_order: must be a whole number 1 ... 10",
        ),
        (
            "fo_nl.toml",
            fo.replace("[model.params]", "nonlinear = true\n[model.params]"),
            "model.nonlinear: fopdt has no nonlinear model",
        ),
    ] {
        fails(name, &text, &["simulate"], 2, want);
    }
    // The nonlinear CyberShip I under the DLQR designed on its linearisation: at a small
    // initial speed it regulates like the linear model; at the thesis's x0 the Coriolis
    // coupling changes the settling times.
    let usv = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/usv_xg0_dlqr.toml"
    ))
    .unwrap();
    let usv = &usv[..usv.find("[expected]").unwrap()];
    let small = usv.replace(
        "initial_state = [2.0, 0.5, 1.0]",
        "initial_state = [2e-4, 5e-5, 1e-4]\nregulation_band = 2e-6",
    );
    let lin = bad("usv_small.toml", &small);
    let nl = bad(
        "usv_small_nl.toml",
        &small.replace("method = \"zoh\" }", "method = \"zoh\" }\nnonlinear = true"),
    );
    let (a, b) = (
        json_of(&["simulate", lin.to_str().unwrap(), "--json"]),
        json_of(&["simulate", nl.to_str().unwrap(), "--json"]),
    );
    for i in 0..3 {
        let (ta, tb) = (
            a["regulation"][i].as_f64().unwrap(),
            b["regulation"][i].as_f64().unwrap(),
        );
        assert!(
            (ta - tb).abs() <= 0.2,
            "state {i}: linear {ta} s, nonlinear {tb} s"
        );
    }
    let big = bad(
        "usv_big_nl.toml",
        &usv.replace("method = \"zoh\" }", "method = \"zoh\" }\nnonlinear = true"),
    );
    let c = json_of(&["simulate", big.to_str().unwrap(), "--json"]);
    assert_ne!(
        c["regulation"],
        json_of(&["simulate", "examples/usv_xg0_dlqr.toml", "--json"])["regulation"]
    );
    // Monte-Carlo runs of the nonlinear plant, in parallel, reproducible from the seed.
    let mc_nl = bad(
        "nl_runs.toml",
        &format!(
            "{}\nnoise = true\nruns = 3\n",
            usv.replace("method = \"zoh\" }", "method = \"zoh\" }\nnonlinear = true")
                .replace("n_v = 0.0", "n_v = 0.0\n[model.noise]\nw_var = [0.01, 0.01, 0.01]\nv_var = [0.0001, 0.0001, 0.0001]")
        ),
    );
    let m1 = json_of(&["simulate", mc_nl.to_str().unwrap(), "--json"]);
    assert_eq!(m1["monte_carlo"]["runs"], 3);
    assert_eq!(
        m1["monte_carlo"],
        json_of(&["simulate", mc_nl.to_str().unwrap(), "--json"])["monte_carlo"]
    );
    // One noisy run of the nonlinear plant is reproducible from its seed.
    let noisy_nl = bad(
        "nl_noisy.toml",
        &format!(
            "{}\nnoise = true\nseed = 7\n",
            usv.replace("method = \"zoh\" }", "method = \"zoh\" }\nnonlinear = true")
                .replace("n_v = 0.0", "n_v = 0.0\n[model.noise]\nw_var = [0.01, 0.01, 0.01]\nv_var = [0.0001, 0.0001, 0.0001]")
        ),
    );
    let (p1, p2) = (
        json_of(&["simulate", noisy_nl.to_str().unwrap(), "--json"]),
        json_of(&["simulate", noisy_nl.to_str().unwrap(), "--json"]),
    );
    assert_eq!(p1["indices"], p2["indices"]);
    assert_ne!(p1["indices"], c["indices"]);
    fails(
        "quad_lin.toml",
        &usv.replace("n_v = 0.0", "n_v = 0.0\nx_uu = -1.0"),
        &["simulate"],
        2,
        "model.params.x_uu: quadratic damping needs nonlinear = true",
    );
    fails(
        "nl_ss.toml",
        "[model]\ndomain = \"discrete\"\nts = 0.1\na = [[0.5]]\nb = [[1.0]]\nc = [[1.0]]\nnonlinear = true\n[simulation]\nt_final = 1\n",
        &["simulate"],
        2,
        "model.nonlinear: unknown key",
    );
}
