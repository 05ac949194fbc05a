//! The firmware's C protocol (firmware/common/tiller_link.c) with the exported controller,
//! run by `tiller hil` as a device: built for the host (on stdin/stdout behind a pty) in
//! f64 and f32, and, when the ARM toolchain and QEMU are installed (.ci/run installs
//! them), built by `make -C firmware/mps2-an386` and run on QEMU's emulated Cortex-M4F.
//! Each HIL log equals `simulate --type T --csv` bit for bit.

use crate::common::{
    PtyToChild, STRICT_C, assert_log_matches, export_c, root, run_ok, scratch, tiller,
};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// `tiller hil FILE --port PORT --log` against a device already up, and its log against
/// `simulate --type ty --csv`, every column (the first `samples` rows).
fn hil_log_equals_simulate(file: &str, ty: &str, port: &str, dir: &Path, samples: &str) {
    let (log, sim) = (dir.join("hil.csv"), dir.join("sim.csv"));
    let r = tiller(&[
        "hil",
        file,
        "--port",
        port,
        "--log",
        log.to_str().unwrap(),
        "--samples",
        samples,
        "--json",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["type"], ty, "the device's format");
    assert_eq!(v["stop_reason"], "completed");
    assert_eq!(v["frames_rejected"], 0);
    let r = tiller(&[
        "simulate",
        file,
        "--type",
        ty,
        "--csv",
        sim.to_str().unwrap(),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_log_matches(&log, &sim, samples.parse().unwrap());
}

/// The host build: the exported controller, the protocol and a stdio main, with the
/// strict flags of the firmware.
fn host_device(file: &str, ty: &str, dir: &Path) -> PathBuf {
    export_c(file, ty, dir, None);
    let fw = root().join("firmware");
    let exe = dir.join("stdio_device");
    run_ok(
        Command::new("gcc")
            .args(&STRICT_C[..7])
            .arg("-I")
            .arg(dir)
            .arg("-I")
            .arg(fw.join("common"))
            .arg(fw.join("host/stdio_device.c"))
            .arg(fw.join("common/tiller_link.c"))
            .arg(dir.join("tiller_controller.c"))
            .arg("-o")
            .arg(&exe),
    );
    exe
}

#[test]
fn the_c_protocol_on_the_host_is_the_simulation_in_f64_and_f32() {
    for (file, ty, samples) in [
        ("examples/helicopter_lqg.toml", "f64", "3000"),
        ("examples/usv_xg0_dlqt.toml", "f32", "400"),
        ("examples/helicopter_lqg.toml", "f32", "3000"),
    ] {
        let dir = scratch(&format!("fw-host-{ty}-{}", samples));
        let exe = host_device(file, ty, &dir);
        let dev = PtyToChild::spawn(&exe);
        hil_log_equals_simulate(file, ty, &dev.port, &dir, samples);
    }
}

fn have(tool: &str) -> bool {
    Command::new(tool)
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// QEMU, killed when the test ends however it ends.
struct Qemu(Child);
impl Drop for Qemu {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts the firmware on QEMU's mps2-an386; the pty its UART0 is on.
fn qemu(elf: &Path, dir: &Path) -> (Qemu, String) {
    let out = dir.join("qemu.out");
    let child = Command::new("qemu-system-arm")
        .args([
            "-machine",
            "mps2-an386",
            "-cpu",
            "cortex-m4",
            "-nographic",
            "-monitor",
            "none",
            "-serial",
            "pty",
            "-kernel",
        ])
        .arg(elf)
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(Stdio::null())
        .spawn()
        .expect("qemu-system-arm runs");
    let q = Qemu(child);
    let start = Instant::now();
    loop {
        let text = std::fs::read_to_string(&out).unwrap_or_default();
        if let Some(at) = text.find("/dev/pts/") {
            let pty: String = text[at..]
                .chars()
                .take_while(|c| !c.is_whitespace())
                .collect();
            return (q, pty);
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "QEMU named no pty: {text}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn the_firmware_on_an_emulated_cortex_m4_is_the_simulation_bit_for_bit() {
    if !(have("arm-none-eabi-gcc") && have("qemu-system-arm") && have("make")) {
        eprintln!(
            "SKIPPED: arm-none-eabi-gcc, qemu-system-arm or make missing (.ci/run installs them)"
        );
        return;
    }
    for (file, samples) in [
        ("examples/usv_xg0_dlqt.toml", "400"),
        ("examples/helicopter_lqg.toml", "600"),
    ] {
        let dir = scratch(&format!("fw-qemu-{samples}"));
        let build = dir.join("build");
        run_ok(
            Command::new("make")
                .arg("-C")
                .arg(root().join("firmware/mps2-an386"))
                .arg(format!("EXPERIMENT={file}"))
                .arg(format!("TILLER={}", env!("CARGO_BIN_EXE_tiller")))
                .arg(format!("BUILD={}", build.display()))
                .current_dir(root()),
        );
        let elf = build.join("firmware.elf");
        assert!(elf.exists());
        let (_q, pty) = qemu(&elf, &dir);
        hil_log_equals_simulate(file, "f32", &pty, &dir, samples);
    }
}

/// A stand-in for the Arduino core: `Serial` on stdin/stdout, and a main that calls the
/// sketch's setup() and then loop() until stdin ends.
const ARDUINO_H: &str = r#"#include <stddef.h>
#include <stdint.h>
struct HostSerial {
    void begin(unsigned long baud);
    int available();
    int read();
    size_t write(const uint8_t *bytes, size_t n);
};
extern HostSerial Serial;
void setup();
void loop();
"#;

const ARDUINO_MAIN: &str = r#"#include <cstdio>
#include <cstdlib>
#include "Arduino.h"
HostSerial Serial;
static int pending = -2;
void HostSerial::begin(unsigned long) {}
int HostSerial::available() {
    if (pending == -2) {
        pending = std::getchar();
    }
    if (pending == EOF) {
        std::exit(0);
    }
    return 1;
}
int HostSerial::read() {
    int c = pending;
    pending = -2;
    return c;
}
size_t HostSerial::write(const uint8_t *bytes, size_t n) {
    size_t w = std::fwrite(bytes, 1, n, stdout);
    std::fflush(stdout);
    return w;
}
int main() {
    setup();
    for (;;) {
        loop();
    }
}
"#;

#[test]
fn the_arduino_sketch_on_a_host_serial_is_the_simulation() {
    let file = "examples/usv_xg0_dlqt.toml";
    let dir = scratch("fw-arduino");
    export_c(file, "f32", &dir, None);
    let fw = root().join("firmware");
    std::fs::write(dir.join("Arduino.h"), ARDUINO_H).unwrap();
    std::fs::write(dir.join("host_main.cpp"), ARDUINO_MAIN).unwrap();
    // As the Arduino builder does: the sketch becomes C++ with Arduino.h included first.
    let ino = std::fs::read_to_string(fw.join("arduino/tiller_device/tiller_device.ino")).unwrap();
    std::fs::write(
        dir.join("sketch.cpp"),
        format!("#include \"Arduino.h\"\n{ino}"),
    )
    .unwrap();
    run_ok(
        Command::new("gcc")
            .args(STRICT_C)
            .arg("-I")
            .arg(&dir)
            .arg(fw.join("common/tiller_link.c"))
            .arg(dir.join("tiller_controller.c"))
            .current_dir(&dir),
    );
    run_ok(
        Command::new("g++")
            .args([
                "-std=c++11",
                "-O2",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-c",
                "-I",
            ])
            .arg(&dir)
            .arg("-I")
            .arg(fw.join("common"))
            .arg(dir.join("sketch.cpp"))
            .arg(dir.join("host_main.cpp"))
            .current_dir(&dir),
    );
    run_ok(
        Command::new("g++")
            .args([
                "sketch.o",
                "host_main.o",
                "tiller_link.o",
                "tiller_controller.o",
                "-o",
                "sketch",
            ])
            .current_dir(&dir),
    );
    let dev = PtyToChild::spawn(&dir.join("sketch"));
    hil_log_equals_simulate(file, "f32", &dev.port, &dir, "400");
}

/// Reads lines of hexadecimal bytes; for each prints its COBS encoding, the CRC and
/// whether decoding the encoding gives it back.
const CODEC_CHECK: &str = r#"#include <stdio.h>
#include <string.h>
#include "tiller_link.h"
static unsigned char src[4096], enc[4200], dec[4200];
int main(void)
{
    static char line[9000];
    while (fgets(line, sizeof line, stdin)) {
        int n = 0, m, i, back;
        unsigned int v;
        char *p = line;
        while (sscanf(p, "%2x", &v) == 1) {
            src[n++] = (unsigned char)v;
            p += 2;
        }
        m = tl_cobs_encode(src, n, enc);
        for (i = 0; i < m; i++) {
            printf("%02x", enc[i]);
        }
        memcpy(dec, enc, (size_t)m);
        back = tl_cobs_decode(dec, m);
        printf(" %04x %d\n", tl_crc16(src, n), back == n && memcmp(dec, src, (size_t)n) == 0);
    }
    return 0;
}
"#;

#[test]
fn the_c_codec_equals_tiller_cores_on_random_bodies() {
    use std::io::Write;
    use tiller_core::frame::{cobs_encode, crc16};
    let dir = scratch("fw-codec");
    // The C codec needs a controller header for its sizes: any export does.
    export_c("examples/usv_xg0_dlqr.toml", "f64", &dir, None);
    std::fs::write(dir.join("codec_check.c"), CODEC_CHECK).unwrap();
    let fw = root().join("firmware");
    run_ok(
        Command::new("gcc")
            .args(["-std=c99", "-O2", "-Wall", "-Werror", "-I"])
            .arg(&dir)
            .arg("-I")
            .arg(fw.join("common"))
            .arg(dir.join("codec_check.c"))
            .arg(fw.join("common/tiller_link.c"))
            .arg(dir.join("tiller_controller.c"))
            .arg("-o")
            .arg(dir.join("codec_check")),
    );
    // Bodies of every length up to 700 around the 254-byte block, zero-free runs and
    // dense zeros (a fixed LCG: the same cases every run).
    let mut st: u64 = 20261218;
    let mut next = || {
        st = st
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (st >> 33) as u32
    };
    let mut bodies: Vec<Vec<u8>> = vec![vec![], vec![0], vec![0, 0], vec![1; 253], vec![1; 254]];
    bodies.push(vec![7; 255]);
    bodies.push(vec![7; 508]);
    for len in (0..700).step_by(7).chain(250..260) {
        let zeros = next() % 4; // 0: no zeros at all
        bodies.push(
            (0..len)
                .map(|_| {
                    let b = (next() % 256) as u8;
                    if zeros == 0 {
                        b.max(1)
                    } else if next() % (8 * zeros) == 0 {
                        0
                    } else {
                        b
                    }
                })
                .collect(),
        );
    }
    let input: String = bodies
        .iter()
        .map(|b| b.iter().map(|x| format!("{x:02x}")).collect::<String>() + "\n")
        .collect();
    let mut child = Command::new(dir.join("codec_check"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let feeder = std::thread::spawn(move || stdin.write_all(input.as_bytes()).unwrap());
    let out = child.wait_with_output().unwrap();
    feeder.join().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), bodies.len());
    for (b, line) in bodies.iter().zip(&lines) {
        let mut enc = vec![0u8; b.len() + b.len() / 254 + 2];
        let n = cobs_encode(b, &mut enc).unwrap();
        let want = format!(
            "{} {:04x} 1",
            enc[..n]
                .iter()
                .map(|x| format!("{x:02x}"))
                .collect::<String>(),
            crc16(b)
        );
        assert_eq!(*line, want, "a body of {} bytes", b.len());
    }
}
