//! Helpers shared by the hardening tests: run the built binary, fresh temp dirs, error checks.
#![allow(dead_code)]

use manta_testkit::ScratchDir;
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

pub fn cmd(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_manta"));
    c.args(args);
    c
}

pub fn manta(args: &[&str]) -> Output {
    cmd(args).output().expect("run manta")
}

/// Runs manta and kills it after `limit`: `None` when it was still running (it computed
/// instead of failing at once).
pub fn manta_within(args: &[&str], limit: Duration) -> Option<Output> {
    let child = cmd(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run manta");
    wait_within(child, limit)
}

/// Waits for `child` (its pipes are drained meanwhile) and kills it after `limit`: `None`
/// when it was still running then.
pub fn wait_within(child: Child, limit: Duration) -> Option<Output> {
    let pid = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(limit) {
        Ok(o) => Some(o.expect("output")),
        Err(_) => {
            // our own child, by its pid
            let _ = Command::new("kill").arg(pid.to_string()).status();
            let _ = rx.recv_timeout(Duration::from_secs(10));
            None
        }
    }
}

/// A fresh, empty directory under the system temp dir, removed when the test is done.
pub fn temp_dir(tag: &str) -> ScratchDir {
    ScratchDir::new(&format!("cli-hard-{tag}"))
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Exit code 2, no panic, every needle in stderr, nothing on stdout.
pub fn assert_user_error(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "stderr: {err}\nstdout: {}",
        stdout(o)
    );
    for n in needles {
        assert!(err.contains(n), "expected '{n}' in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
    assert!(o.stdout.is_empty(), "stdout: {}", stdout(o));
}

/// Every file name in `dir` (not recursive), sorted.
pub fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Every file in `dir` (not recursive) with its bytes, sorted by name.
pub fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    names(dir)
        .into_iter()
        .map(|n| {
            let bytes = std::fs::read(dir.join(&n)).unwrap_or_default();
            (n, bytes)
        })
        .collect()
}

/// A 5 x 5 node clamped plate deck (S4 split into triangles) with `step` appended.
pub fn plate_deck(step: &str) -> String {
    let mut s = String::from("*NODE, NSET=ALL\n");
    for j in 0..5 {
        for i in 0..5 {
            s.push_str(&format!("{}, {}., {}., 0.\n", 1 + i + 5 * j, i, j));
        }
    }
    s.push_str("*ELEMENT, TYPE=S4R, ELSET=PLATE\n");
    for j in 0..4 {
        for i in 0..4 {
            let a = 1 + i + 5 * j;
            s.push_str(&format!(
                "{}, {}, {}, {}, {}\n",
                1 + i + 4 * j,
                a,
                a + 1,
                a + 6,
                a + 5
            ));
        }
    }
    s.push_str("*NSET, NSET=ROOT, GENERATE\n1, 21, 5\n*NSET, NSET=TIP, GENERATE\n5, 25, 5\n*MATERIAL, NAME=M\n*ELASTIC\n1000., 0.3\n*DENSITY\n1e-9\n*SHELL SECTION, ELSET=PLATE, MATERIAL=M\n0.2\n*BOUNDARY\nROOT, ENCASTRE\n");
    s.push_str(step);
    s
}

/// A plate deck that completes in 4 increments (4 VTU frames).
pub fn good_deck() -> String {
    plate_deck("*STEP, NLGEOM, INC=20\n*STATIC, DIRECT\n0.25, 1.\n*CLOAD\nTIP, 3, -0.01\n*NODE PRINT, NSET=TIP\nU\n*END STEP\n")
}

/// A plate deck whose first increment fails (absurd load, one increment allowed).
pub fn failing_deck() -> String {
    plate_deck("*STEP, NLGEOM, INC=1\n*STATIC, DIRECT\n1., 1.\n*CLOAD\nTIP, 3, -1e9\n*NODE PRINT, NSET=TIP\nU\n*END STEP\n")
}

/// The tiny dome study used by these tests (about 3 s).
pub const TINY: [&str; 5] = ["--mesh-size", "2.5", "--height", "3.2", "--quiet"];
