//! Helpers shared by the integration tests that run the binary, write files or re-check a
//! command by a route of their own (`mod common;` in each test file; not every test uses
//! every helper).
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `psc` binary cargo built for these tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_psc");

/// A fresh, empty folder `psc-<test binary>-<pid>-<name>` in the temp folder.
pub fn tmp(name: &str) -> PathBuf {
    let exe = std::env::current_exe().ok();
    let binary = exe
        .as_ref()
        .and_then(|p| p.file_stem())
        .map_or("test".into(), |s| s.to_string_lossy());
    let d = std::env::temp_dir().join(format!("psc-{binary}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every regular file of `dir` with its bytes, sorted by name.
pub fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            (name, std::fs::read(&p).unwrap())
        })
        .collect();
    v.sort();
    v
}

/// The exit status (-1 for a signal).
pub fn code(r: &Output) -> i32 {
    r.status.code().unwrap_or(-1)
}

/// The standard error, as text.
pub fn stderr(r: &Output) -> String {
    String::from_utf8_lossy(&r.stderr).to_string()
}

/// Asserts exit status 0, showing stderr otherwise.
pub fn assert_ok(r: &Output) {
    assert_eq!(
        r.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
}

/// Runs the binary with `args` and asserts that it exits 0.
pub fn run_ok<S: AsRef<OsStr>>(args: &[S]) -> Output {
    let r = Command::new(BIN).args(args).output().unwrap();
    assert_ok(&r);
    r
}

/// max_{s∈[0,1]} |dp/ds| of p = Σ c_j P_j(2s − 1) on a dense grid, by the recurrence
/// P'_{k+1} = P'_{k−1} + (2k + 1) P_k (not psc's coefficient route), d/ds = 2 d/dx.
pub fn dense_max_abs_slope(c: &[f64]) -> f64 {
    let n = 400_000;
    (0..=n)
        .map(|i| {
            let x = 2.0 * i as f64 / n as f64 - 1.0;
            let (mut p0, mut p1) = (1.0, x);
            let (mut d0, mut d1) = (0.0, 1.0);
            let mut sum = c.get(1).map_or(0.0, |c1| c1 * d1);
            for (j, cj) in c.iter().enumerate().skip(2) {
                let k = (j - 1) as f64;
                let p2 = ((2.0 * k + 1.0) * x * p1 - k * p0) / (k + 1.0);
                let d2 = d0 + (2.0 * k + 1.0) * p1;
                sum += cj * d2;
                (p0, p1, d0, d1) = (p1, p2, d1, d2);
            }
            (2.0 * sum).abs()
        })
        .fold(0.0, f64::max)
}
