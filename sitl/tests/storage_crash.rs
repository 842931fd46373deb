//! Crash safety of the parameter file (docs/storage.md): a process that saves two parameter sets
//! alternately, as fast as it can, is killed with SIGKILL at a random moment, 100 times; after
//! each kill the file loads as the old set or the new one, never anything else, and no kill ever
//! leaves a file that must be set aside.
//!
//! The saving process is this test binary itself, re-run on the hidden `child_saves_forever`
//! test with `OCTOLINK_SAVE_LOOP_DIR` set (a small test mode; without the variable that test does
//! nothing).

use firmware::params::{ParamType, Params};
use sitl::storage::params::ParamStore;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const ENV: &str = "OCTOLINK_SAVE_LOOP_DIR";
/// Kills.
const ROUNDS: usize = 100;

/// The two sets: every F32 parameter moved within its range by `k` (1 or 2) steps of 1/16.
fn set(k: f64) -> Params {
    let mut p = Params::new();
    for i in 0..Params::count() {
        let d = Params::def(i).expect("index in range");
        if d.ty == ParamType::F32 && d.name() != "MAV_SYS_ID" {
            let v = d.min() + (d.max() - d.min()) * k / 16.0;
            p.set_index(i, v, d.ty).expect("in range");
        }
    }
    p
}

#[test]
fn child_saves_forever() {
    let Ok(dir) = std::env::var(ENV) else {
        return;
    };
    let store = ParamStore::new(Path::new(&dir).join("params"));
    let (a, b) = (set(1.0), set(2.0));
    println!("saving");
    loop {
        store.save(&a).expect("save a");
        store.save(&b).expect("save b");
    }
}

/// Tiny xorshift, so the kill delays vary without a dependency.
fn next(seed: &mut u64) -> u64 {
    *seed ^= *seed << 13;
    *seed ^= *seed >> 7;
    *seed ^= *seed << 17;
    *seed
}

#[test]
fn kill_9_during_saves_leaves_old_or_new_never_corrupt() {
    let dir = tempfile::tempdir().expect("tempdir");
    let store = ParamStore::new(dir.path().join("params"));
    let (a, b) = (set(1.0), set(2.0));
    assert_ne!(a, b);
    let exe = std::env::current_exe().expect("test binary");
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    let (mut got_a, mut got_b) = (0, 0);
    let started = Instant::now();
    for round in 0..ROUNDS {
        let mut child = Command::new(&exe)
            .args([
                "--exact",
                "child_saves_forever",
                "--nocapture",
                "--test-threads=1",
            ])
            .env(ENV, dir.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn the saving process");
        // Let it start and save a while: 5..45 ms.
        std::thread::sleep(Duration::from_millis(5 + next(&mut seed) % 40));
        child.kill().expect("SIGKILL");
        let _ = child.wait();
        match store.load() {
            Ok((p, _)) if p == a => got_a += 1,
            Ok((p, _)) if p == b => got_b += 1,
            // Killed before its first save ever finished (first rounds only): no file yet.
            Ok((p, 0)) if p == Params::new() && got_a + got_b == 0 => {}
            other => panic!("round {round}: the file loads as neither set: {other:?}"),
        }
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "bound: 100 rounds in 60 s"
        );
    }
    // Only params and (perhaps) params.tmp: nothing was ever set aside.
    for e in std::fs::read_dir(dir.path()).expect("dir") {
        let name = e.expect("entry").file_name().into_string().expect("utf-8");
        assert!(
            name == "params" || name == "params.tmp",
            "unexpected {name}"
        );
    }
    println!(
        "{ROUNDS} kills in {:.1} s: old set {got_a}, new set {got_b}",
        started.elapsed().as_secs_f64()
    );
    assert!(got_a + got_b >= ROUNDS - 5, "most kills came after a save");
}
