//! `tiller simulate` with a `[design]`: the case-study loops, noise and Monte Carlo, every example, kinematics, and its bad input (open loops are in open_loop.rs).

use crate::common::*;
use std::path::Path;

#[test]
fn simulate_case_loops() {
    golden(
        "simulate_helicopter",
        &["simulate", "examples/helicopter_lqg.toml", "--json"],
    );
    golden(
        "simulate_usv_xg0_dlqt",
        &["simulate", "examples/usv_xg0_dlqt.toml", "--json"],
    );
    // The USV DLQT-I step metrics, t = k Ts (the thesis prints settling and peak times one
    // sample later): rise 3.03 / 4.14 / 0.97 s, overshoot 3.77 / 3.66 / 3.94 %.
    let v = json_of(&["simulate", "examples/usv_xg0_dlqt.toml", "--json"]);
    for (i, (rise, over, peak)) in [(3.03, 3.77, 6.2), (4.14, 3.66, 8.5), (0.97, 3.94, 2.0)]
        .into_iter()
        .enumerate()
    {
        let s = &v["step_info"][i];
        assert!((s["rise_time"].as_f64().unwrap() - rise).abs() < 0.006);
        assert!((s["overshoot"].as_f64().unwrap() - over).abs() < 0.006);
        assert!((s["peak_time"].as_f64().unwrap() - peak).abs() < 1e-9);
    }
    assert_eq!(v["n_steps"], 400);
    assert!(v["regulation"].is_null());
    // DLQR regulation from x0 = [2, 0.5, 1] (full model): 21.3 / 18.4 s.
    let r = json_of(&["simulate", "examples/usv_full_dlqr.toml", "--json"]);
    assert!((r["regulation"][0].as_f64().unwrap() - 21.3).abs() < 1e-9);
    assert!((r["regulation"][1].as_f64().unwrap() - 18.4).abs() < 1e-9);
    assert!(r["step_info"].is_null());
    // Helicopter: N = 3000 and tiller's nominal J_ISE.
    let h = json_of(&["simulate", "examples/helicopter_lqg.toml", "--json"]);
    assert_eq!(h["n_steps"], 3000);
    assert!((h["indices"]["ise"][0].as_f64().unwrap() - 0.0173727).abs() < 1e-6);
    assert!((h["design"]["ky"][0][0].as_f64().unwrap() - 0.2615).abs() < 5e-4);
    // The CSV: a header and one row per sample.
    let csv = std::env::temp_dir().join(format!("tiller-sim-{}.csv", std::process::id()));
    let r = tiller(&[
        "simulate",
        "examples/helicopter_lqg.toml",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("J_ISE"), "{}", r.stdout);
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // The LQG's observer adds its output estimate ŷ(k|k−1).
    assert_eq!(
        lines[0],
        "t,r_0,r_1,y_0,y_1,yhat_0,yhat_1,u_0,u_1,x_0,x_1,x_2,x_3"
    );
    assert_eq!(lines.len(), 3001);
    assert!(lines[1501].starts_with("75,1.3,0.5,"), "{}", lines[1501]);
    let _ = std::fs::remove_file(csv);
    // Plots: PNG and SVG by extension, text from the bundled font; anything else is refused.
    let dir = std::env::temp_dir();
    let png = dir.join(format!("tiller-sim-{}.png", std::process::id()));
    let svg = dir.join(format!("tiller-sim-{}.svg", std::process::id()));
    for (path, magic) in [(&png, &b"\x89PNG"[..]), (&svg, &b"<svg"[..])] {
        let r = tiller(&[
            "simulate",
            "examples/helicopter_lqg.toml",
            "--plot",
            path.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        let bytes = std::fs::read(path).unwrap();
        assert!(
            bytes.len() > 10_000,
            "{} is {} bytes",
            path.display(),
            bytes.len()
        );
        let start = bytes.windows(magic.len()).position(|w| w == magic);
        assert!(
            start.is_some_and(|i| i < 100),
            "{} lacks {magic:?}",
            path.display()
        );
        let _ = std::fs::remove_file(path);
    }
    let svg_text = {
        let r = tiller(&[
            "simulate",
            "examples/usv_xg0_dlqt.toml",
            "--plot",
            svg.to_str().unwrap(),
        ]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        std::fs::read_to_string(&svg).unwrap()
    };
    assert!(svg_text.contains("controls"), "the SVG carries its text");
    // What a reader sees: the LQG's estimated states under the model's names (x_a =
    // [y; Δx]) with the file's units, references and estimates dashed (many short
    // strokes), and the legends in a column right of the plots, never over the data.
    let heli = std::fs::read_to_string(root().join("examples/helicopter_lqg.toml")).unwrap();
    let with_units = bad(
        "heli_units.toml",
        &heli.replace(
            "output_names = [\"psi\", \"theta\"]",
            "output_names = [\"psi\", \"theta\"]\noutput_units = [\"rad\", \"rad\"]\nstate_units = [\"rad\", \"rad\", \"rad/s\", \"rad/s\"]",
        ),
    );
    let r = tiller(&[
        "simulate",
        with_units.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&svg).unwrap();
    for want in [
        "psi (rad)",
        "Δtheta_spd (rad/s)",
        "ŷ (psi)",
        "estimated states",
    ] {
        assert!(text.contains(want), "the figure lacks {want:?}");
    }
    assert!(
        !text.contains("x̂0") && !text.contains("\n20.0\n"),
        "default names or 20.0 ticks"
    );
    // Solid series are one polyline each; the dashed r and ŷ of two outputs add hundreds.
    let polylines = text.matches("<polyline").count();
    assert!(
        polylines > 200,
        "{polylines} polylines: the dashed series are not dashed"
    );
    // Legend texts start right of every plot area (the plots end 190 px before 1000).
    let x_of = |label: &str| -> f64 {
        let at = text.find(&format!("\n{label}\n</text>")).unwrap();
        let tag = &text[text[..at].rfind("<text").unwrap()..at];
        let x = tag.split("x=\"").nth(1).unwrap().split('"').next().unwrap();
        x.parse().unwrap()
    };
    assert!(x_of("r (psi)") > 810.0 && x_of("Δtheta_spd (rad/s)") > 810.0);
    let _ = std::fs::remove_file(&svg);
    let r = tiller(&[
        "simulate",
        "examples/helicopter_lqg.toml",
        "--plot",
        "/tmp/x.jpg",
    ]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr
            .contains("--plot /tmp/x.jpg: the plot file must end in .png or .svg"),
        "{}",
        r.stderr
    );
}

#[test]
fn simulate_with_noise_and_monte_carlo() {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/helicopter_lqg.toml"),
    )
    .unwrap();
    let noisy = base.replace(
        "t_final = 150.0\n",
        "t_final = 150.0\nnoise = true\nseed = 7\nruns = 6\n",
    );
    assert_ne!(noisy, base);
    let f = bad("heli_noisy.toml", &noisy);
    let a = json_of(&["simulate", f.to_str().unwrap(), "--json"]);
    let b = json_of(&["simulate", f.to_str().unwrap(), "--json"]);
    // Same seed, same numbers (bit for bit: the JSON texts are equal).
    assert_eq!(a.to_string(), b.to_string());
    assert_eq!(a["noise"], true);
    assert_eq!(a["seed"], 7);
    let mc = &a["monte_carlo"];
    assert_eq!(mc["runs"], 6);
    assert_eq!(mc["seeds"], serde_json::json!([7, 12]));
    let nominal = json_of(&["simulate", "examples/helicopter_lqg.toml", "--json"]);
    assert!(nominal["monte_carlo"].is_null());
    for i in 0..2 {
        let (m, s) = (
            mc["mean"]["ise"][i].as_f64().unwrap(),
            mc["std"]["ise"][i].as_f64().unwrap(),
        );
        // Noise adds error energy to the nominal loop's; the runs spread.
        assert!(m > nominal["indices"]["ise"][i].as_f64().unwrap());
        assert!(s > 0.0 && s < m);
    }
    // Another seed, another run.
    let other = bad("heli_noisy2.toml", &noisy.replace("seed = 7", "seed = 8"));
    let c = json_of(&["simulate", other.to_str().unwrap(), "--json"]);
    assert_ne!(a["indices"]["ise"], c["indices"]["ise"]);
}

#[test]
fn simulate_bad_input() {
    let head = "[model]\ndomain = \"discrete\"\nts = 0.1\na = [[0.9, 0.1], [0.0, 0.8]]\nb = [[0.0], [1.0]]\nc = [[1.0, 0.0]]\n[design]\nkind = \"dlqt-i\"\nq = [1]\nr = [1]\n";
    fails("nosim.toml", head, &["simulate"], 2, "simulation: missing");
    fails(
        "band.toml",
        &format!("{head}[simulation]\nt_final = 1\nregulation_band = -1\n"),
        &["simulate"],
        2,
        "simulation.regulation_band: must be positive (the |x_i| a settled state stays within), got -1",
    );
    // Output files are checked before the run: never the input file, never an unwritable
    // path (with a plain message, not the plotting backend's debug dump).
    let ok = format!("{head}[simulation]\nt_final = 1\n");
    let input = bad("own_csv.toml", &ok);
    let inp = input.to_str().unwrap();
    let r = tiller(&["simulate", inp, "--csv", inp]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert_eq!(
        r.stderr.trim(),
        format!("error: --csv {inp}: is the input file (it would be overwritten)")
    );
    assert_eq!(
        std::fs::read_to_string(&input).unwrap(),
        ok,
        "the input is untouched"
    );
    for option in ["--csv", "--plot"] {
        let r = tiller(&["simulate", inp, option, "/nonexistent-dir/x.png"]);
        assert_eq!(r.code, 2, "{}", r.stderr);
        assert_eq!(
            r.stderr.trim(),
            format!(
                "error: {option} /nonexistent-dir/x.png: No such file or directory (os error 2)"
            )
        );
    }
    fails(
        "tfinal.toml",
        &format!("{head}[simulation]\nt_final = -1\n"),
        &["simulate"],
        2,
        "simulation.t_final: must be positive",
    );
    fails(
        "refs.toml",
        &format!("{head}[simulation]\nt_final = 1\nreferences = [{{ t = 0, r = [1, 2] }}]\n"),
        &["simulate"],
        2,
        "simulation.references[0].r: has 2 values, the controller takes 1 references",
    );
    fails(
        "noise.toml",
        &format!("{head}[simulation]\nt_final = 1\nnoise = true\n"),
        &["simulate"],
        2,
        "model.noise: missing: noise = true needs [model.noise] with w (or w_var) and v (or v_var)",
    );
    fails(
        "seed.toml",
        &format!("{head}[simulation]\nt_final = 1\nseed = 3\n"),
        &["simulate"],
        2,
        "simulation.seed: has no effect without noise = true",
    );
    fails(
        "runs.toml",
        &format!("{head}[simulation]\nt_final = 1\nruns = 3\n"),
        &["simulate"],
        2,
        "simulation.runs: Monte-Carlo runs need noise = true",
    );
    fails(
        "runs_frac.toml",
        &format!("{head}[simulation]\nt_final = 1\nnoise = true\nruns = 2.5\n"),
        &["simulate"],
        2,
        "simulation.runs: must be a non-negative integer, got 2.5",
    );
    let noisy_head = head.replace(
        "c = [[1.0, 0.0]]\n",
        "c = [[1.0, 0.0]]\n[model.noise]\nw_var = [0.1, -0.1]\nv_var = [0.01]\n",
    );
    fails(
        "negvar.toml",
        &format!("{noisy_head}[simulation]\nt_final = 1\nnoise = true\n"),
        &["simulate"],
        2,
        "model.noise.w_var[1]: a variance must be >= 0, got -0.1",
    );
    let wide = head.replace(
        "c = [[1.0, 0.0]]\n",
        "c = [[1.0, 0.0]]\n[model.noise]\nw_var = [0.1]\nv_var = [0.01]\n",
    );
    fails(
        "nog.toml",
        &format!("{wide}[simulation]\nt_final = 1\nnoise = true\n"),
        &["simulate"],
        2,
        "model.noise.w_var: has 1 entries, must have 2 (one per column of g, or per state without g)",
    );
    // A state at the edge of the floating-point range overflows in A x: exit 1 naming the
    // sample, and the CSV keeps the sample before it.
    let boom = "[model]\ndomain = \"discrete\"\nts = 1\na = [[1.5]]\nb = [[1.0]]\n[design]\nkind = \"dlqr\"\nq = [1]\nr = [1]\n[simulation]\nt_final = 50\ninitial_state = [1.5e308]\n";
    let bf = bad("boom.toml", boom);
    let csv = std::env::temp_dir().join(format!("tiller-boom-{}.csv", std::process::id()));
    let r = tiller(&[
        "simulate",
        bf.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("diverged at sample 1 (t = 1)"),
        "{}",
        r.stderr
    );
    let kept = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(kept.lines().count(), 2, "{kept}");
    let _ = std::fs::remove_file(csv);
    fails(
        "order.toml",
        &format!(
            "{head}[simulation]\nt_final = 1\nreferences = [{{ t = 0.5, r = [1] }}, {{ t = 0.2, r = [2] }}]\n"
        ),
        &["simulate"],
        2,
        "simulation.references[1].t: times must increase: 0.2 follows 0.5",
    );
    fails(
        "sat.toml",
        &format!("{head}[simulation]\nt_final = 1\nsaturation = {{ min = [1], max = [0] }}\n"),
        &["simulate"],
        2,
        "simulation.saturation: saturation min[0] = 1 exceeds max[0] = 0",
    );
    fails(
        "satkey.toml",
        &format!("{head}[simulation]\nt_final = 1\nsaturation = {{ maximum = [1] }}\n"),
        &["simulate"],
        2,
        "simulation.saturation.maximum: unknown key",
    );
    fails(
        "dist.toml",
        &format!("{head}[simulation]\nt_final = 1\ndisturbances = [{{ t = 0.5, d = [1, 2] }}]\n"),
        &["simulate"],
        2,
        "simulation.disturbances[0].d: has 2 values, the plant has 1 inputs",
    );
    fails(
        "x0.toml",
        &format!("{head}[simulation]\nt_final = 1\ninitial_state = [1]\n"),
        &["simulate"],
        2,
        "simulation.initial_state: has 1 values, the model has 2 states",
    );
    fails(
        "typo.toml",
        &format!("{head}[simulation]\nt_final = 1\nt_finale = 2\n"),
        &["simulate"],
        2,
        "simulation.t_finale: unknown key",
    );
    let kal = "[model]\ndomain = \"discrete\"\nts = 0.1\na = [[0.9]]\nb = [[1.0]]\n[design]\nkind = \"kalman\"\nqn = [1]\nrn = [1]\n[simulation]\nt_final = 1\n";
    fails(
        "kalman.toml",
        kal,
        &["simulate"],
        2,
        "a \"kalman\" design is not a controller to simulate",
    );
    for (name, sim, want) in [
        (
            "tnm.toml",
            "t_final = 1.05\n",
            "simulation.t_final: 1.05 is not a multiple of Ts = 0.1 (the run has N = t_final/Ts samples): use 1 or 1.1",
        ),
        (
            "cl_ts.toml",
            "t_final = 1\nts = 0.1\n",
            "simulation.ts: a closed loop runs at the design's sample time",
        ),
        (
            "cl_in.toml",
            "t_final = 1\ninputs = [{ t = 0, u = [1] }]\n",
            "simulation.inputs: inputs are for open-loop runs",
        ),
        (
            "slope.toml",
            "t_final = 1\nreferences = [{ t = 0, r = [0], slope = [1, 2] }]\n",
            "simulation.references[0].slope: has 2 values, the controller takes 1 references",
        ),
        (
            "csvmiss.toml",
            "t_final = 1\nreferences_csv = \"no_such.csv\"\n",
            "simulation.references_csv: cannot read",
        ),
        (
            "csvboth.toml",
            "t_final = 1\nreferences_csv = \"r.csv\"\nreferences = [{ t = 0, r = [1] }]\n",
            "give either references or references_csv, not both",
        ),
        (
            "conv.toml",
            "t_final = 1\nstep_info = \"octave\"\n",
            "simulation.step_info: unknown convention \"octave\" (matlab or python-control)",
        ),
        (
            "rk.toml",
            "t_final = 1\nsubsteps = 4\n",
            "simulation.substeps: is for a nonlinear plant",
        ),
    ] {
        fails(
            name,
            &format!("{head}[simulation]\n{sim}"),
            &["simulate"],
            2,
            want,
        );
    }
    // A CSV of references, relative to the experiment file; a bad cell names its line.
    let dir = std::env::temp_dir().join(format!("tiller-refcsv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("r.csv"), "t,r\n0,0.5\n3,1\n").unwrap();
    std::fs::write(dir.join("bad.csv"), "t,r\n0,0.5\n3,one\n").unwrap();
    let f = dir.join("refcsv.toml");
    std::fs::write(
        &f,
        format!("{head}[simulation]\nt_final = 6\nreferences_csv = \"r.csv\"\n"),
    )
    .unwrap();
    let out = dir.join("refcsv.csv");
    let r = tiller(&[
        "simulate",
        f.to_str().unwrap(),
        "--csv",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let rows: Vec<String> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert!(
        rows[1].starts_with("0,0.5,") && rows[31].starts_with("3,1,"),
        "{} / {}",
        rows[1],
        rows[31]
    );
    std::fs::write(
        &f,
        format!("{head}[simulation]\nt_final = 6\nreferences_csv = \"bad.csv\"\n"),
    )
    .unwrap();
    let r = tiller(&["simulate", f.to_str().unwrap()]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr
            .contains("bad.csv: line 3: `one` (column `r`) is not a number"),
        "{}",
        r.stderr
    );
    let _ = std::fs::remove_dir_all(&dir);
    // A well-formed file runs: the integral action drives y to r = 1.
    let ok = bad(
        "sim_ok.toml",
        &format!("{head}[simulation]\nt_final = 60\nreferences = [{{ t = 0, r = [1] }}]\n"),
    );
    let lim = bad(
        "sim_sat.toml",
        &format!(
            "{head}[simulation]\nt_final = 60\nreferences = [{{ t = 0, r = [1] }}]\nsaturation = {{ min = [-0.05], max = [0.05], rate = [0.01] }}\ndisturbances = [{{ t = 30, d = [0.01] }}]\n"
        ),
    );
    let csv = std::env::temp_dir().join(format!("tiller-sat-{}.csv", std::process::id()));
    let r = tiller(&[
        "simulate",
        lim.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&csv).unwrap();
    let u: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap().parse().unwrap())
        .collect();
    assert!(
        u.iter().all(|v| v.abs() <= 0.05 + 1e-15),
        "the CSV holds the applied control"
    );
    assert!(
        u.windows(2)
            .all(|w| (w[1] - w[0]).abs() <= 0.01 * 0.1 + 1e-15)
    );
    let _ = std::fs::remove_file(csv);
    let v = json_of(&["simulate", ok.to_str().unwrap(), "--json"]);
    assert!(
        v["step_info"][0]["steady_state_error"]
            .as_f64()
            .unwrap()
            .abs()
            < 1e-6
    );
}

#[test]
fn every_example_simulates() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples");
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    let mut ran = 0;
    for n in &names {
        let text = std::fs::read_to_string(format!("{dir}/{n}")).unwrap();
        if !text.contains("[simulation]") {
            continue;
        }
        let v = json_of(&["simulate", &format!("examples/{n}"), "--json"]);
        assert!(v["n_steps"].as_u64().unwrap() > 0, "{n}");
        ran += 1;
    }
    assert!(ran >= 7, "{ran} examples simulated: {names:?}");
}

#[test]
fn simulate_with_kinematics() {
    // The nonlinear CyberShip I regulated from ν(0) = [2, 0.5, 1], with and without the
    // kinematics η̇ = R(ψ) ν: the controller reads ν either way, so ν, the controls and
    // every index are the same, and the trace gains x, y, ψ.
    let usv = std::fs::read_to_string(root().join("examples/usv_xg0_dlqr.toml")).unwrap();
    let zoh = "discretize = { ts = 0.1, method = \"zoh\" }\n";
    let nl = usv.replace(zoh, &format!("{zoh}nonlinear = true\n"));
    let kin = usv.replace(zoh, &format!("{zoh}nonlinear = true\nkinematics = true\n"));
    assert!(nl != usv && kin != nl);
    let (fnl, fkin) = (bad("usv_nl.toml", &nl), bad("usv_kin.toml", &kin));
    let a = json_of(&["simulate", fnl.to_str().unwrap(), "--json"]);
    let b = json_of(&["simulate", fkin.to_str().unwrap(), "--json"]);
    assert_eq!(a["indices"], b["indices"]);
    assert_eq!(a["regulation"], b["regulation"]);
    assert_eq!(
        b["regulation"].as_array().unwrap().len(),
        3,
        "η is not regulated"
    );
    let csv = std::env::temp_dir().join(format!("tiller-kin-{}.csv", std::process::id()));
    let r = tiller(&[
        "simulate",
        fkin.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&csv).unwrap();
    let _ = std::fs::remove_file(&csv);
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,y_0,y_1,y_2,u_0,u_1,u_2,x_0,x_1,x_2,x_3,x_4,x_5"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // ψ̇ = r: the heading against the trapezoid of the sampled yaw rate. The Coriolis
    // coupling makes r swing fast (1 to −1 rad/s in 0.3 s, then a decaying oscillation),
    // so on 0.1 s samples the trapezoid is only good to about 1.5e-2 rad; the kinematics
    // themselves are checked to 1e-10 in the library's tests (tests/nonlinear.rs).
    let mut psi = 0.0;
    for w in rows.windows(2) {
        psi += 0.5 * (w[0][9] + w[1][9]) * (w[1][0] - w[0][0]);
        assert!(
            (w[1][12] - psi).abs() < 3e-2,
            "t = {}: ψ {} vs {psi}",
            w[1][0],
            w[1][12]
        );
    }
    let last = rows.last().unwrap();
    assert!(last[12] < -1.0, "the vessel turned: ψ = {}", last[12]);
    // The position moved forward and sideways.
    assert!(last[10] > 1.0 && last[11].abs() > 0.1, "{last:?}");
    // Bad input.
    fails(
        "kin_lin.toml",
        &usv.replace(zoh, &format!("{zoh}kinematics = true\n")),
        &["simulate"],
        2,
        "model.kinematics: needs nonlinear = true",
    );
    fails(
        "kin_x0.toml",
        &kin.replace(
            "initial_state = [2.0, 0.5, 1.0]",
            "initial_state = [2.0, 0.5, 1.0, 0.0]",
        ),
        &["simulate"],
        2,
        "simulation.initial_state: has 4 values, the plant has 3 states and 3 kinematic ones (give 3 or 6)",
    );
    // A full initial state [ν; η] is taken as given: the start position shifts the path.
    let moved = bad(
        "kin_x6.toml",
        &kin.replace(
            "initial_state = [2.0, 0.5, 1.0]",
            "initial_state = [2.0, 0.5, 1.0, 10.0, -5.0, 0.0]",
        ),
    );
    let c = json_of(&["simulate", moved.to_str().unwrap(), "--json"]);
    assert_eq!(a["indices"], c["indices"]);
    // Noise acts on ν (G padded with zero rows for η): the same noisy run either way.
    let noisy = |text: &str, name: &str| {
        let t = format!(
            "{}\n[model.noise]\nw_var = [0.01, 0.01, 0.01]\nv_var = [1e-4, 1e-4, 1e-4]\n",
            text.replace("t_final = 40.0", "t_final = 40.0\nnoise = true\nseed = 3")
        );
        json_of(&["simulate", bad(name, &t).to_str().unwrap(), "--json"])
    };
    let (na, nb) = (
        noisy(&nl, "usv_nl_noise.toml"),
        noisy(&kin, "usv_kin_noise.toml"),
    );
    assert_eq!(na["indices"], nb["indices"]);
    assert_ne!(na["indices"], a["indices"]);
}

#[test]
fn simulate_in_f32_is_the_device_arithmetic() {
    let f64run = crate::common::json_of(&["simulate", "examples/helicopter_lqg.toml", "--json"]);
    let f32run = crate::common::json_of(&[
        "simulate",
        "examples/helicopter_lqg.toml",
        "--type",
        "f32",
        "--json",
    ]);
    assert_eq!(f64run["type"], "f64");
    assert_eq!(f32run["type"], "f32");
    // The same loop to f32 rounding: the indices agree to 1e-4 relative, and differ.
    let a = f64run["indices"]["ise"][0].as_f64().unwrap();
    let b = f32run["indices"]["ise"][0].as_f64().unwrap();
    assert!(a != b && ((a - b) / a).abs() < 1e-4, "ISE {a} vs {b}");
    let r = crate::common::tiller(&["simulate", "examples/helicopter_lqg.toml", "--type", "f16"]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("use f64 or f32"), "{}", r.stderr);
}

/// A name too long for the legend column is cut with an ellipsis there (the caption and
/// the axis keep it whole), instead of running off the figure.
#[test]
fn long_legend_names_end_in_an_ellipsis() {
    let long = "the_top_composition_of_the_column_in_mol_percent";
    let f = bad(
        "long_name.toml",
        &format!(
            "[model]\ndomain = \"discrete\"\nts = 1.0\nnum = [0.5]\nden = [1.0, -0.5]\noutput_names = [\"{long}\"]\n\n[simulation]\nt_final = 10.0\nstep = true\n"
        ),
    );
    let svg = scratch("long_name").join("long.svg");
    let r = tiller(&[
        "simulate",
        f.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&svg).unwrap();
    let legend = text
        .split("</text>")
        .map(|t| t.rsplit('>').next().unwrap_or("").trim())
        .find(|t| t.starts_with("y (the_top"))
        .unwrap_or_else(|| panic!("no legend entry in {}", &text[..2000.min(text.len())]));
    assert!(
        legend.ends_with('…') && legend.len() < long.len(),
        "{legend}"
    );
    assert!(text.contains(long), "the caption keeps the whole name");
}
