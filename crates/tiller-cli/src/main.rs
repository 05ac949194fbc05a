//! The `tiller` binary: parse the command line, run one subcommand, print its table or
//! its JSON object, exit 0 (success), 2 (bad input) or 1 (numerical failure).

use clap::{Args, Parser, Subcommand};
use std::io::Write;
use std::path::PathBuf;
use tiller_cli::cmd::{self, Output};
use tiller_cli::error::CliError;

#[derive(Parser)]
#[command(
    name = "tiller",
    version,
    about = "Digital control toolkit: model, analyse, design, simulate, deploy"
)]
struct Cli {
    /// Print exactly one JSON object on stdout instead of tables.
    #[arg(long, global = true)]
    json: bool,
    #[command(subcommand)]
    cmd: Command,
}

// One value per process: the size of its largest variant costs nothing.
#[allow(clippy::large_enum_variant)]
/// The frequency grid of `bode` and `sigma`.
#[derive(Args)]
struct GridArgs {
    /// Lowest frequency, rad/s (default: a decade below the slowest pole or zero).
    #[arg(long, allow_negative_numbers = true)]
    wmin: Option<f64>,
    /// Highest frequency, rad/s (default: a decade above the fastest, or pi/Ts).
    #[arg(long, allow_negative_numbers = true)]
    wmax: Option<f64>,
    /// Number of log-spaced frequencies.
    #[arg(long, default_value_t = 500)]
    points: usize,
}

impl GridArgs {
    fn grid(&self) -> cmd::freq::Grid {
        cmd::freq::Grid {
            wmin: self.wmin,
            wmax: self.wmax,
            points: self.points,
        }
    }
}

/// The serial link options of `hil` (and `run`).
#[derive(Args)]
struct LinkArgs {
    /// The serial port (an existing device: a USB-serial board, a pty's slave).
    #[arg(long)]
    port: String,
    /// Baud rate (a positive integer; the link is not throttled, throughput is reported).
    #[arg(long, default_value_t = 115_200)]
    baud: u32,
    /// How long to wait for each reply, ms.
    #[arg(long = "timeout-ms", default_value_t = 100)]
    timeout_ms: u64,
    /// Resends of an unanswered frame before the run stops.
    #[arg(long, default_value_t = 3)]
    retries: u32,
    /// How long to keep sending HELLO until the device answers, s.
    #[arg(long = "connect-timeout", default_value_t = 5.0)]
    connect_timeout: f64,
}

impl LinkArgs {
    fn options(&self) -> cmd::hil::LinkOptions {
        cmd::hil::LinkOptions {
            baud: self.baud,
            timeout_ms: self.timeout_ms,
            retries: self.retries,
            connect_timeout: self.connect_timeout,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Poles, zeros, DC gain, controllability/observability ranks and stability of a model.
    Analyze {
        /// Model file (TOML, or JSON by extension).
        file: PathBuf,
    },
    /// Discretise a continuous model.
    C2d {
        /// Model file.
        file: PathBuf,
        /// Sample time in seconds.
        #[arg(long, allow_negative_numbers = true)]
        ts: f64,
        /// zoh, foh, tustin, euler, backward or matched.
        #[arg(long, default_value = "zoh")]
        method: String,
        /// Tustin prewarp frequency in rad/s.
        #[arg(long, allow_negative_numbers = true)]
        prewarp: Option<f64>,
    },
    /// Convert a discrete model to continuous time.
    D2c {
        /// Model file.
        file: PathBuf,
        /// zoh or tustin.
        #[arg(long, default_value = "zoh")]
        method: String,
        /// Tustin prewarp frequency in rad/s.
        #[arg(long, allow_negative_numbers = true)]
        prewarp: Option<f64>,
    },
    /// Transfer matrix of a model (exact per channel).
    Tf {
        /// Model file.
        file: PathBuf,
    },
    /// Stabilising solution of the discrete algebraic Riccati equation in FILE (a, b, q, r,
    /// optional s, e at top level).
    Dare {
        /// Riccati problem file.
        file: PathBuf,
        /// robust (doubling + Newton; default) or schur (Laub's method).
        #[arg(long, default_value = "robust")]
        method: String,
        /// Also print Laub's intermediate matrices (Z, eigenvalues, U11, U21, S11).
        #[arg(long)]
        explain: bool,
        /// Refuse a non-symmetric Q or R instead of symmetrising it with a warning.
        #[arg(long)]
        strict: bool,
    },
    /// Stabilising solution of the continuous algebraic Riccati equation in FILE.
    Care {
        /// Riccati problem file.
        file: PathBuf,
        /// robust (Hamiltonian Schur + Newton; default) or schur (unrefined).
        #[arg(long, default_value = "robust")]
        method: String,
        /// Also print the Hamiltonian matrix, its ordered eigenvalues and U11, U21.
        #[arg(long)]
        explain: bool,
        /// Refuse a non-symmetric Q or R instead of symmetrising it with a warning.
        #[arg(long)]
        strict: bool,
    },
    /// Run the [design] of a file (dlqr, lqr, kalman, lqg, dlqt-i, lqi) on its [model].
    Design {
        /// Experiment or model file with [model] and [design].
        file: PathBuf,
    },
    /// Close the file's [design] on its (discrete) [model] with the [simulation] scenario:
    /// indices, step metrics or regulation settling, optional CSV of every signal.
    Simulate {
        /// Experiment file with [model], [design] and [simulation].
        file: PathBuf,
        /// Write every sample (t, r_*, y_*, u_*, x_*) to this CSV file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Draw the outputs with their references and the controls to this PNG or SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// No progress bar (it is shown on stderr for long and Monte-Carlo runs, only when
        /// stdout is a terminal).
        #[arg(long)]
        quiet: bool,
        /// The controller's number format: f64, or f32 as a single-precision device runs
        /// it (y and r rounded to f32 in, u widened out; plant and log stay f64).
        #[arg(long = "type", default_value = "f64")]
        number_type: String,
    },
    /// Run the file's analysis, design and simulation and compare every [expected] key
    /// tiller computes (tolerances in [expected.tolerance]); exit 1 on any miss.
    Check {
        /// Experiment file with [expected].
        file: PathBuf,
    },
    /// PID tuning of a [design] kind = "pid" file: a rule table (zn, zn-closed, cc,
    /// cc-thesis, simc, amigo, imc) on its [design] fopdt, the damping-ratio PI, loop
    /// shaping (loopshape: [design] wc, pm) or the grid search over K (s + a)^2/s, each
    /// controller with its discrete q's and closed-loop step metrics.
    Tune {
        /// File with [design] kind = "pid" (and fopdt = { k, t, l }).
        file: PathBuf,
        /// The tuning method (overrides [design] tuning).
        #[arg(long)]
        method: Option<String>,
        /// Damping tuning: the target overshoot in percent (overrides [design] overshoot).
        #[arg(long, allow_negative_numbers = true)]
        overshoot: Option<f64>,
        /// Damping tuning: the PI zero's Ti in s (overrides [design] ti).
        #[arg(long, allow_negative_numbers = true)]
        ti: Option<f64>,
    },
    /// Bode magnitude and unwrapped phase of a model (singular values too when MIMO); a
    /// SISO model's margins are marked on the plot.
    Bode {
        /// Model file.
        file: PathBuf,
        #[command(flatten)]
        grid: GridArgs,
        /// Draw magnitude and phase to this PNG or SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Singular values over frequency: of the loop of the [model] and its designed
    /// controller (lqg, dlqr, lqr, dlqt-i, lqi; MATLAB's loopsens convention, u = -K y): L,
    /// S = (I + L)^-1 and T, their peaks, the closed-loop poles and the multiloop margins;
    /// of the [model] itself when the file has no [design].
    Sigma {
        /// Model file, with or without a controller [design].
        file: PathBuf,
        /// Where the loop is broken: input (the plant's actuators, L = K P) or output (its
        /// sensors, L = P K).
        #[arg(long, default_value = "input")]
        at: String,
        #[command(flatten)]
        grid: GridArgs,
        /// Draw the singular values (L, S and T panels) to this PNG or SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// The device emulator: the file's designed controller behind a serial port, answering
    /// the lockstep HIL protocol (docs/protocol.md) as firmware would, until the port
    /// hangs up.
    Device {
        /// Experiment file with [model] (discrete) and a controller [design].
        file: PathBuf,
        /// The serial port (an existing device, for example a pty's slave).
        #[arg(long)]
        port: String,
        /// Baud rate (a positive integer; the link is not throttled).
        #[arg(long, default_value_t = 115_200)]
        baud: u32,
        /// The controller's number format on the device and the wire: f64 or f32.
        #[arg(long = "type", default_value = "f64")]
        number_type: String,
        /// controller (the file's controller, for `tiller hil`) or daq (a DAQ board around
        /// the file's simulated plant, for `tiller run`).
        #[arg(long, default_value = "controller")]
        role: String,
        /// With --role daq: record every CONTROL applied (k, u_0, ...) to this CSV.
        #[arg(long)]
        log: Option<PathBuf>,
        /// With --role daq: samples per session (default t_final / Ts).
        #[arg(long)]
        samples: Option<usize>,
    },
    /// The real-time DAQ loop: the file's controller on this PC at Ts (monotonic clock,
    /// always paced) against a DAQ board behind --port (ADC readings in, outputs out;
    /// `tiller device --role daq` emulates one). Safe output on any stop. Exit 0
    /// completed, 1 stopped by a link fault, 2 refused, 130 interrupted.
    Run {
        /// Experiment file with [model] (discrete), a controller [design], [simulation] and
        /// optionally [daq].
        file: PathBuf,
        #[command(flatten)]
        link: LinkArgs,
        /// Write every sample to this CSV as it goes (flushed per row).
        #[arg(long)]
        log: Option<PathBuf>,
        /// Stop after this many samples (default: t_final / Ts).
        #[arg(long)]
        samples: Option<usize>,
    },
    /// The file's designed controller as firmware source: a C99 header and source (no
    /// malloc, no library calls) or a Rust module over tiller-core, whose step equals
    /// `simulate --type T` bit for bit.
    Export {
        /// Experiment file with [model] (discrete) and a controller [design].
        file: PathBuf,
        /// c or rust.
        #[arg(long)]
        lang: String,
        /// The number format: f64 or f32.
        #[arg(long = "type", default_value = "f64")]
        number_type: String,
        /// The directory to write to (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Name the files NAME.{h,c} (or NAME.rs) and the C identifiers NAME_ / NAME_ in
        /// upper case instead of tiller_ / TILLER_.
        #[arg(long)]
        prefix: Option<String>,
    },
    /// Lockstep hardware in the loop: the file's plant simulated here, its controller on
    /// the device behind --port (firmware or `tiller device`), one MEASURE/CONTROL round
    /// trip per sample; the log equals `simulate --csv` on a lossless link. Exit 0
    /// completed, 1 stopped by a link fault, 2 refused, 130 interrupted.
    Hil {
        /// Experiment file with [model] (discrete), a controller [design] and [simulation].
        file: PathBuf,
        #[command(flatten)]
        link: LinkArgs,
        /// Write every sample to this CSV as it comes (flushed per row; simulate's columns).
        #[arg(long)]
        log: Option<PathBuf>,
        /// Pace the samples at Ts on the monotonic clock (default: as fast as the link).
        #[arg(long)]
        realtime: bool,
        /// Stop after this many samples (default: t_final / Ts).
        #[arg(long)]
        samples: Option<usize>,
    },
    /// Gain, phase and delay margins of the [model] as the open loop L under unity negative
    /// feedback (MATLAB's margin and allmargin), with the peaks Ms of |S| and Mt of |T|.
    Margins {
        /// Model file: the open loop.
        file: PathBuf,
        /// Draw the Nyquist diagram and |S|, |T| to this PNG or SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Root locus of the [model] as the open loop L: the closed-loop poles of 1 + k L = 0.
    Rlocus {
        /// Model file: the open loop.
        file: PathBuf,
        /// Number of gains (0, then log-spaced).
        #[arg(long, default_value_t = 400)]
        points: usize,
        /// Draw the branches to this PNG or SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// A decoupler for a two-input two-output pair of the [model] (simplified, ideal or
    /// inverted), the decoupled loops Q = G D and the steady-state relative gain array.
    Decouple {
        /// Model file.
        file: PathBuf,
        /// simplified, ideal or inverted.
        #[arg(long, default_value = "simplified")]
        method: String,
        /// The pair's outputs i,j (1-based), with --inputs, to pick it from a larger model.
        #[arg(long)]
        outputs: Option<String>,
        /// The pair's inputs i,j (1-based).
        #[arg(long)]
        inputs: Option<String>,
    },
    /// A pseudo-random binary sequence (maximum-length shift register) to excite a plant:
    /// the CSV `k,u` on stdout, or to --csv.
    Prbs {
        /// Register length n (2..=31): the period is 2^n - 1 bits.
        #[arg(long)]
        order: u32,
        /// Levels -A and +A.
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        amplitude: f64,
        /// Samples each bit is held.
        #[arg(long, default_value_t = 1)]
        hold: usize,
        /// Samples to write (default: one period).
        #[arg(long)]
        samples: Option<usize>,
        /// Low and high levels LO,HI instead of -A,+A.
        #[arg(long, allow_hyphen_values = true)]
        levels: Option<String>,
        /// Write the CSV `k,u` to this file.
        #[arg(long)]
        csv: Option<PathBuf>,
    },
    /// Identify a discrete ARX model from a CSV log (least squares, or recursive least
    /// squares), validate it, and write it as a [model] table.
    Identify {
        /// The CSV log: a header row, then one row per sample.
        data: PathBuf,
        /// Input column(s): names or 1-based positions, comma-separated.
        #[arg(long)]
        u: String,
        /// Output column(s): names or 1-based positions, comma-separated.
        #[arg(long)]
        y: String,
        /// Sample time in seconds (default: from a uniform t or time column).
        #[arg(long, allow_negative_numbers = true)]
        ts: Option<f64>,
        /// Orders NA,NB,NK: A(q) y(k) = B(q) u(k - NK) + e(k).
        #[arg(long)]
        arx: String,
        /// Recursive least squares with this forgetting factor in (0, 1].
        #[arg(long, allow_negative_numbers = true)]
        rls: Option<f64>,
        /// Which RLS iterate: final, or best-validation (lowest validation MSE).
        #[arg(long, default_value = "final")]
        select: String,
        /// Try every K-th RLS iterate with --select best-validation (default: every one,
        /// up to 10000 candidates).
        #[arg(long)]
        select_stride: Option<usize>,
        /// Write every RLS iterate to this CSV.
        #[arg(long)]
        trajectory: Option<PathBuf>,
        /// Hold out the last FRACTION of the samples for validation.
        #[arg(long, allow_negative_numbers = true)]
        validate: Option<f64>,
        /// Remove none, the mean or a linear trend (computed on the estimation part).
        #[arg(long, default_value = "none")]
        detrend: String,
        /// Keep every Q-th sample after an anti-aliasing filter.
        #[arg(long)]
        decimate: Option<usize>,
        /// Refine by output-error minimisation (Levenberg-Marquardt on the simulation error).
        #[arg(long)]
        oe: bool,
        /// Lags of the residual tests.
        #[arg(long, default_value_t = tiller::ident::RESID_LAGS)]
        resid_lags: usize,
        /// Draw measured against simulated outputs to this PNG or SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Write the model as a [model] table to this TOML file.
        #[arg(long)]
        model_out: Option<PathBuf>,
    },
    /// Run tiller's standard benchmark workloads.
    Bench {
        /// Run only this workload.
        #[arg(long)]
        only: Option<String>,
        /// Seconds of repetitions per workload size (at least 5 repetitions are timed).
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        budget: f64,
    },
}

fn run(cli: &Cli) -> Result<Output, CliError> {
    match &cli.cmd {
        Command::Analyze { file } => cmd::analyze::run(file),
        Command::C2d {
            file,
            ts,
            method,
            prewarp,
        } => cmd::convert::run_c2d(file, *ts, cmd::convert::method(method, *prewarp)?),
        Command::D2c {
            file,
            method,
            prewarp,
        } => cmd::convert::run_d2c(file, cmd::convert::method(method, *prewarp)?),
        Command::Tf { file } => cmd::convert::run_tf(file),
        Command::Dare {
            file,
            method,
            explain,
            strict,
        } => cmd::riccati::run(
            file,
            cmd::riccati::Equation::Dare,
            cmd::riccati::method(method)?,
            *strict,
            *explain,
        ),
        Command::Care {
            file,
            method,
            explain,
            strict,
        } => cmd::riccati::run(
            file,
            cmd::riccati::Equation::Care,
            cmd::riccati::method(method)?,
            *strict,
            *explain,
        ),
        Command::Design { file } => cmd::design::run(file),
        Command::Simulate {
            file,
            csv,
            plot,
            quiet,
            number_type,
        } => {
            use std::io::IsTerminal;
            let progress = !*quiet && std::io::stdout().is_terminal();
            let precision = cmd::simulate::Precision::parse(number_type)?;
            cmd::simulate::run(file, csv.as_deref(), plot.as_deref(), progress, precision)
        }
        Command::Check { file } => cmd::check::run(file),
        Command::Tune {
            file,
            method,
            overshoot,
            ti,
        } => cmd::tune::run_tune(
            file,
            method.as_deref(),
            tiller_cli::file::pid::Overrides {
                overshoot: *overshoot,
                ti: *ti,
            },
        ),
        Command::Bode { file, grid, plot } => {
            cmd::freq::run_bode(file, grid.grid(), plot.as_deref())
        }
        Command::Sigma {
            file,
            at,
            grid,
            plot,
        } => cmd::sigma::run(file, at, grid.grid(), plot.as_deref()),
        Command::Device {
            file,
            port,
            baud,
            number_type,
            role,
            log,
            samples,
        } => {
            let precision = cmd::simulate::Precision::parse(number_type)?;
            match role.as_str() {
                "controller" => {
                    if log.is_some() || samples.is_some() {
                        return Err(CliError::usage(
                            "--log and --samples are for --role daq (a controller device serves until the host hangs up)",
                        ));
                    }
                    cmd::device::run(file, port, *baud, precision)
                }
                "daq" => cmd::daq::serve_board(&cmd::daq::BoardArgs {
                    file,
                    port,
                    baud: *baud,
                    precision,
                    log: log.as_deref(),
                    samples: *samples,
                }),
                other => Err(CliError::usage(format!(
                    "--role: \"{other}\" is not a role; use controller or daq"
                ))),
            }
        }
        Command::Run {
            file,
            link,
            log,
            samples,
        } => cmd::daq::run_loop(&cmd::hil::HilArgs {
            file,
            port: &link.port,
            link: link.options(),
            log: log.as_deref(),
            realtime: true,
            samples: *samples,
        }),
        Command::Export {
            file,
            lang,
            number_type,
            out,
            prefix,
        } => cmd::export::run(&cmd::export::ExportArgs {
            file,
            lang,
            precision: cmd::simulate::Precision::parse(number_type)?,
            out,
            prefix: prefix.as_deref(),
        }),
        Command::Hil {
            file,
            link,
            log,
            realtime,
            samples,
        } => cmd::hil::run(&cmd::hil::HilArgs {
            file,
            port: &link.port,
            link: link.options(),
            log: log.as_deref(),
            realtime: *realtime,
            samples: *samples,
        }),
        Command::Margins { file, plot } => cmd::freq::run_margins(file, plot.as_deref()),
        Command::Rlocus { file, points, plot } => {
            cmd::freq::run_rlocus(file, *points, plot.as_deref())
        }
        Command::Decouple {
            file,
            method,
            outputs,
            inputs,
        } => cmd::decouple::run(file, method, outputs.as_deref(), inputs.as_deref()),
        Command::Prbs {
            order,
            amplitude,
            hold,
            samples,
            levels,
            csv,
        } => cmd::ident::run_prbs(&cmd::ident::PrbsArgs {
            order: *order,
            amplitude: *amplitude,
            hold: *hold,
            samples: *samples,
            levels: levels.clone(),
            csv: csv.clone(),
        }),
        Command::Identify {
            data,
            u,
            y,
            ts,
            arx,
            rls,
            select,
            select_stride,
            trajectory,
            validate,
            detrend,
            decimate,
            oe,
            resid_lags,
            plot,
            model_out,
        } => cmd::ident::run_identify(&cmd::ident::IdentifyArgs {
            data: data.clone(),
            u: u.clone(),
            y: y.clone(),
            ts: *ts,
            arx: arx.clone(),
            rls: *rls,
            select: select.clone(),
            select_stride: *select_stride,
            trajectory: trajectory.clone(),
            validate: *validate,
            detrend: detrend.clone(),
            decimate: *decimate,
            oe: *oe,
            resid_lags: *resid_lags,
            plot: plot.clone(),
            model_out: model_out.clone(),
        }),
        Command::Bench { only, budget } => cmd::bench::run(only.as_deref(), *budget),
    }
}

/// Every `warnings` list of a command's JSON (a Riccati report's symmetrised Q, ...),
/// printed on stderr: stdout holds only the tables or the one JSON object.
fn warnings(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(o) => {
            for (k, x) in o {
                match (k.as_str(), x) {
                    ("warnings", serde_json::Value::Array(ws)) => {
                        out.extend(ws.iter().filter_map(|w| w.as_str().map(String::from)));
                    }
                    _ => warnings(x, out),
                }
            }
        }
        serde_json::Value::Array(a) => a.iter().for_each(|x| warnings(x, out)),
        _ => {}
    }
}

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    let cli = Cli::parse();
    let code = match run(&cli) {
        Ok(out) => {
            let mut ws = Vec::new();
            warnings(&out.json, &mut ws);
            for w in ws {
                eprintln!("warning: {w}");
            }
            let mut so = std::io::stdout().lock();
            let r = if cli.json {
                writeln!(so, "{}", out.json)
            } else {
                write!(so, "{}", out.text)
            };
            let missed = matches!(cli.cmd, Command::Check { .. })
                && out.json["missed"].as_array().is_some_and(|m| !m.is_empty());
            if r.is_err() || missed { 1 } else { 0 }
        }
        Err(e) => {
            match (&e.report, cli.json) {
                (Some(r), true) => {
                    let mut v = r.0.clone();
                    v["error"] = serde_json::json!(e.msg);
                    println!("{v}");
                }
                (Some(r), false) => print!("{}", r.1),
                (None, true) => println!("{}", serde_json::json!({ "error": e.msg })),
                (None, false) => {}
            }
            eprintln!("error: {e}");
            e.exit_code()
        }
    };
    std::process::exit(code);
}
