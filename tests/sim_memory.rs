//! Issue 14: memory of a simulation is flat in its duration (logs are
//! streamed to disk, the plot preview and the animation are bounded): the
//! peak resident memory of a 100 s run is within 2x of a 10 s one.
//! (Before streaming: 20 MB for 10 s, 100 MB for 60 s.)
#![cfg(target_os = "linux")]
use std::process::Command;

/// Runs `seawalk simulate` on `scene` and returns (exit code, peak RSS in KiB)
/// of that child alone (wait4 on its pid).
fn run(scene: &str, dir: &std::path::Path, name: &str) -> (i32, i64) {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, scene).unwrap();
    let out = dir.join(name);
    peak(&[
        "simulate",
        "--quiet",
        "--scene",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

/// Runs the binary with `args` (stdout discarded); (exit code, peak RSS in KiB).
#[allow(clippy::zombie_processes)] // reaped by wait4, which also gives its rusage
fn peak(args: &[&str]) -> (i32, i64) {
    let child = Command::new(env!("CARGO_BIN_EXE_seawalk"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value; wait4 fills it in.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: pid is our own child, not yet reaped; the pointers are valid.
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(r, pid);
    // Reaped by wait4 above; `child` only held the handle.
    drop(child);
    (libc::WEXITSTATUS(status), usage.ru_maxrss)
}

#[test]
fn peak_memory_of_a_100_s_run_is_within_2x_of_a_10_s_run() {
    let d = tempfile::tempdir().unwrap();
    // 2 ms steps and 500 Hz logging keep the debug-build test short; every
    // output (log, extra, plot, animation) is on.
    let scene = |t: f64| {
        format!(
            "[sim]\nduration_s = {t}\ndt_s = 0.002\ncontrol_dt_s = 0.002\n\
             [controller]\nkind = \"stand\"\n[log]\nrate_hz = 500.0\n"
        )
    };
    let (c10, m10) = run(&scene(10.0), d.path(), "s10");
    let (c100, m100) = run(&scene(100.0), d.path(), "s100");
    assert_eq!((c10, c100), (0, 0));
    let rows = |n: &str| {
        std::fs::read_to_string(d.path().join(n).join("log.csv"))
            .unwrap()
            .lines()
            .count()
            - 1
    };
    assert_eq!(rows("s100"), 50_000, "the whole log is on disk");
    assert_eq!(rows("s10"), 5_000);
    eprintln!("peak RSS: 10 s {m10} KiB, 100 s {m100} KiB");
    assert!(
        (m100 as f64) < 2.0 * m10 as f64,
        "peak RSS 100 s = {m100} KiB vs 10 s = {m10} KiB"
    );
}

/// The same for `model eval --random N`: samples are written as computed.
#[test]
fn peak_memory_of_model_eval_does_not_grow_with_n() {
    let (c1, m1) = peak(&["model", "eval", "--random", "2000", "--seed", "1"]);
    let (c2, m2) = peak(&["model", "eval", "--random", "20000", "--seed", "1"]);
    assert_eq!((c1, c2), (0, 0));
    eprintln!("peak RSS: model eval 2000 samples {m1} KiB, 20000 samples {m2} KiB");
    // Holding 20000 samples (~5 kB of JSON each) would need about 100 MB.
    assert!((m2 as f64) < 2.0 * m1 as f64, "{m2} KiB vs {m1} KiB");
}
