//! Helpers shared by the CLI tests: running the binary, golden files, bad-input checks.

use serde_json::Value;
use std::os::fd::{FromRawFd, IntoRawFd};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

pub fn tiller(args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_tiller"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the binary runs");
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Structural equality with numbers compared to 1e-9 relative (last-digit differences
/// between platforms are not regressions).
pub fn same(a: &Value, b: &Value, path: &str) -> Result<(), String> {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if (x - y).abs() <= 1e-9 * x.abs().max(y.abs()) + 1e-12 {
                Ok(())
            } else {
                Err(format!("{path}: {x} != {y}"))
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                return Err(format!("{path}: length {} != {}", x.len(), y.len()));
            }
            x.iter()
                .zip(y)
                .enumerate()
                .try_for_each(|(i, (p, q))| same(p, q, &format!("{path}[{i}]")))
        }
        (Value::Object(x), Value::Object(y)) => {
            let kx: Vec<_> = x.keys().collect();
            let ky: Vec<_> = y.keys().collect();
            if kx != ky {
                return Err(format!("{path}: keys {kx:?} != {ky:?}"));
            }
            x.iter()
                .try_for_each(|(k, v)| same(v, &y[k], &format!("{path}.{k}")))
        }
        _ if a == b => Ok(()),
        _ => Err(format!("{path}: {a} != {b}")),
    }
}

pub fn golden(name: &str, args: &[&str]) {
    let r = tiller(args);
    assert_eq!(r.code, 0, "{args:?}: {}", r.stderr);
    assert_eq!(
        r.stdout.lines().count(),
        1,
        "--json prints exactly one line"
    );
    let got: Value = serde_json::from_str(&r.stdout).expect("stdout is JSON");
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{name}.json"));
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(&file, serde_json::to_string_pretty(&got).unwrap() + "\n").unwrap();
    }
    let want: Value = serde_json::from_str(
        &std::fs::read_to_string(&file).unwrap_or_else(|_| panic!("missing {}", file.display())),
    )
    .unwrap();
    if let Err(e) = same(&got, &want, name) {
        panic!("{name} differs from its golden file: {e}");
    }
}

pub fn bad(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tiller-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs `analyze` on `text` and checks exit 2 and a one-line message containing `want`.
pub fn rejects(name: &str, text: &str, want: &str) {
    fails(name, text, &["analyze"], 2, want);
}

pub const DATA: &str = "crates/tiller-cli/tests/data";

pub fn data(name: &str) -> String {
    format!("{DATA}/{name}")
}

pub fn json_of(args: &[&str]) -> Value {
    let r = tiller(args);
    assert_eq!(r.code, 0, "{args:?}: {}", r.stderr);
    serde_json::from_str(&r.stdout).expect("stdout is JSON")
}

/// Every entry of `got` (a JSON matrix) within `abs + rel·|want|` of `want`.
pub fn close(got: &Value, want: &[&[f64]], rel: f64, abs: f64, what: &str) {
    for (i, row) in want.iter().enumerate() {
        for (j, &w) in row.iter().enumerate() {
            let g = got[i][j].as_f64().unwrap_or(f64::NAN);
            assert!(
                (g - w).abs() <= abs + rel * w.abs(),
                "{what}[{i}][{j}] = {g}, want {w}"
            );
        }
    }
}

/// Runs `args` on a file holding `text`; checks the exit status and a one-line message
/// naming the file and containing `want`.
pub fn fails(name: &str, text: &str, args: &[&str], code: i32, want: &str) {
    let p = bad(name, text);
    let ps = p.to_str().unwrap();
    let mut a = args.to_vec();
    a.insert(1, ps);
    let r = tiller(&a);
    assert_eq!(r.code, code, "{name}: exit {} ({})", r.code, r.stderr);
    assert_eq!(
        r.stderr.lines().count(),
        1,
        "{name}: one line: {:?}",
        r.stderr
    );
    assert!(
        r.stderr.contains(ps),
        "{name}: names the file: {}",
        r.stderr
    );
    assert!(
        r.stderr.contains(want),
        "{name}: expected {want:?} in {:?}",
        r.stderr
    );
    assert!(
        r.stdout.is_empty(),
        "{name}: nothing on stdout: {:?}",
        r.stdout
    );
    // With --json, stdout holds only {"error": ...}.
    a.push("--json");
    let j = tiller(&a);
    assert_eq!(j.code, code);
    let v: Value = serde_json::from_str(&j.stdout).unwrap();
    assert!(v["error"].as_str().unwrap().contains(want));
}

/// The pty master with close-on-exec set (serialport's `pair` leaves it inheritable, and a
/// child that inherits it would keep the pty up after this end hangs up): a CLOEXEC
/// duplicate replaces the original descriptor.
pub fn close_on_exec(master: serialport::TTYPort) -> serialport::TTYPort {
    let fd = master.into_raw_fd();
    // SAFETY: `fd` was just released by the TTYPort and is owned by nothing else.
    let original = unsafe { std::fs::File::from_raw_fd(fd) };
    let dup = original.try_clone().expect("F_DUPFD_CLOEXEC");
    drop(original);
    // SAFETY: the duplicate's descriptor is owned by `dup` alone and handed over here.
    unsafe { serialport::TTYPort::from_raw_fd(dup.into_raw_fd()) }
}

/// The child's output once it exits, or a test failure (and the child killed) after
/// `limit`: a stuck device must fail the test, never hang the suite.
pub fn wait_at_most(mut child: Child, limit: Duration) -> Output {
    let start = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the process did not exit within {limit:?} of the hang-up");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

/// Two programs' serial ports joined: two pty pairs whose masters a relay thread pair
/// copies into each other, so a program on `ports.0` talks to one on `ports.1` as over a
/// null-modem cable. Dropping it hangs both ports up.
pub struct PtyRelay {
    /// The two slaves' paths.
    pub ports: (String, String),
    keep: Vec<std::fs::File>,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    /// Bytes relayed so far, both ways.
    moved: std::sync::Arc<std::sync::atomic::AtomicU64>,
    threads: Vec<std::thread::JoinHandle<()>>,
}

impl PtyRelay {
    pub fn new() -> PtyRelay {
        use serialport::SerialPort;
        use std::sync::atomic::{AtomicBool, Ordering};
        let stop = std::sync::Arc::new(AtomicBool::new(false));
        let mut ends = Vec::new();
        let mut keep = Vec::new();
        let mut names = Vec::new();
        for _ in 0..2 {
            let (master, name, k) = pty();
            keep.push(k);
            ends.push(master);
            names.push(name);
        }
        let mut threads = Vec::new();
        let moved = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0));
        for (from, to) in [(0, 1), (1, 0)] {
            let mut src = ends[from].try_clone_native().unwrap();
            let mut dst = ends[to].try_clone_native().unwrap();
            src.set_timeout(Duration::from_millis(20)).unwrap();
            let stop = stop.clone();
            let moved = moved.clone();
            threads.push(std::thread::spawn(move || {
                use std::io::{Read, Write};
                let mut buf = [0u8; 4096];
                while !stop.load(Ordering::SeqCst) {
                    match src.read(&mut buf) {
                        Ok(n) if n > 0 => {
                            if dst.write_all(&buf[..n]).is_err() {
                                break;
                            }
                            moved.fetch_add(n as u64, Ordering::SeqCst);
                        }
                        // Timeouts, and EIO while no program holds the other slave.
                        _ => std::thread::sleep(Duration::from_micros(200)),
                    }
                }
            }));
        }
        drop(ends);
        PtyRelay {
            ports: (names[0].clone(), names[1].clone()),
            keep,
            stop,
            moved,
            threads,
        }
    }
}

impl Drop for PtyRelay {
    /// Hangs up once the line has been quiet for 100 ms (at most 3 s): what a program
    /// wrote just before it exited still reaches the other end.
    fn drop(&mut self) {
        use std::sync::atomic::Ordering;
        let start = Instant::now();
        let mut seen = self.moved.load(Ordering::SeqCst);
        while start.elapsed() < Duration::from_secs(3) {
            std::thread::sleep(Duration::from_millis(100));
            let now = self.moved.load(Ordering::SeqCst);
            if now == seen {
                break;
            }
            seen = now;
        }
        self.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        self.keep.clear();
    }
}

/// A program on stdin/stdout behind a serial port: a pty pair whose master a relay thread
/// pair joins to the child's pipes, so a program that opens `port` talks to the child as
/// to a device on a serial line. Dropping it kills the child.
pub struct PtyToChild {
    /// The slave's path.
    pub port: String,
    child: Child,
    keep: Option<std::fs::File>,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    threads: Vec<std::thread::JoinHandle<()>>,
}

impl PtyToChild {
    pub fn spawn(program: &Path) -> PtyToChild {
        use serialport::SerialPort;
        use std::io::{Read, Write};
        let (master, port, keep) = pty();
        let mut child = Command::new(program)
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .spawn()
            .expect("the device program runs");
        let mut to_child = child.stdin.take().unwrap();
        let mut from_child = child.stdout.take().unwrap();
        let mut rx = master.try_clone_native().unwrap();
        let mut tx = master;
        rx.set_timeout(Duration::from_millis(20)).unwrap();
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let stop1 = stop.clone();
        let t1 = std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            loop {
                match rx.read(&mut buf) {
                    Ok(n) if n > 0 => {
                        if to_child.write_all(&buf[..n]).is_err() || to_child.flush().is_err() {
                            break;
                        }
                    }
                    Ok(_) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                    Err(_) => std::thread::sleep(Duration::from_millis(1)),
                }
                if stop1.load(std::sync::atomic::Ordering::SeqCst) {
                    break;
                }
            }
        });
        let t2 = std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = from_child.read(&mut buf) {
                if n == 0 || tx.write_all(&buf[..n]).is_err() {
                    break;
                }
            }
        });
        PtyToChild {
            port,
            child,
            keep: Some(keep),
            stop,
            threads: vec![t2, t1],
        }
    }
}

impl Drop for PtyToChild {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::SeqCst);
        let _ = self.child.kill();
        let _ = self.child.wait();
        self.keep = None;
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// A directory of this test process's own, `tag` naming the test.
pub fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tiller-test-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The binary started with `args` (from the repository root), its output piped.
pub fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_tiller"))
        .args(args)
        .current_dir(root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs")
}

/// A CSV's columns by name, each as its text fields (text equality of Rust's shortest
/// round-trip numbers is equality of the values).
pub fn columns(path: &Path) -> std::collections::BTreeMap<String, Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols: std::collections::BTreeMap<String, Vec<String>> =
        head.iter().map(|h| (h.clone(), Vec::new())).collect();
    for l in lines {
        for (h, v) in head.iter().zip(l.split(',')) {
            cols.get_mut(h).unwrap().push(v.to_string());
        }
    }
    cols
}

/// Every column of a device run's `log` equals the same column of `simulate --csv`'s
/// `sim` over the log's `rows` rows; the only columns the log may lack are an observer's
/// `yhat_i`, which a device does not send.
pub fn assert_log_matches(log: &Path, sim: &Path, rows: usize) {
    let (got, want) = (columns(log), columns(sim));
    assert_eq!(got["t"].len(), rows, "rows of {}", log.display());
    for (name, col) in &got {
        let w = want
            .get(name)
            .unwrap_or_else(|| panic!("{name} is not a simulate column"));
        assert_eq!(col[..], w[..rows], "column {name} of {}", log.display());
    }
    for name in want.keys().filter(|k| !got.contains_key(*k)) {
        assert!(name.starts_with("yhat_"), "{name} missing from the log");
    }
}

/// Runs a build tool and fails the test with its output unless it succeeds.
pub fn run_ok(cmd: &mut Command) {
    let out = cmd.output().expect("the tool runs");
    assert!(
        out.status.success(),
        "{cmd:?}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The flags the exported C and the firmware's protocol build with (compile only).
pub const STRICT_C: [&str; 8] = [
    "-std=c99",
    "-O2",
    "-Wall",
    "-Wextra",
    "-Werror",
    "-pedantic",
    "-ffp-contract=off",
    "-c",
];

/// A pseudo-terminal pair for a program to open by path: the master (close-on-exec), the
/// slave's path, and a plain handle on the slave that keeps the pty up (raw, as `pair`
/// left it) until the program has opened it; it holds no lock and reads nothing.
pub fn pty() -> (serialport::TTYPort, String, std::fs::File) {
    use serialport::SerialPort;
    let (master, slave) = serialport::TTYPort::pair().expect("a pty pair");
    let path = slave.name().expect("the slave's name");
    let keep = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(&path)
        .unwrap();
    drop(slave);
    (close_on_exec(master), path, keep)
}

/// `tiller export FILE --lang c --type TY --out DIR [--prefix NAME]`, which must succeed.
pub fn export_c(file: &str, ty: &str, dir: &Path, prefix: Option<&str>) {
    let mut args = vec![
        "export",
        file,
        "--lang",
        "c",
        "--type",
        ty,
        "--out",
        dir.to_str().unwrap(),
    ];
    if let Some(p) = prefix {
        args.extend(["--prefix", p]);
    }
    let r = tiller(&args);
    assert_eq!(r.code, 0, "{}", r.stderr);
}
