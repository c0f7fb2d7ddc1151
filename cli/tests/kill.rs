//! Training killed with SIGKILL at random moments leaves a loadable
//! checkpoint or none, never a partial file once the next run has written,
//! and a resume continues from the true best.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect()
}

#[test]
fn sigkill_at_random_moments_never_leaves_a_broken_checkpoint() {
    let bin = env!("CARGO_BIN_EXE_cnmp");
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A fixed sequence of kill delays (ms) spread over start-up, training
    // and checkpoint writes: a small LCG, so every machine tries the same.
    let mut x: u64 = 0x2545_f491;
    let mut loadable = 0;
    let mut partial = 0;
    for run in 0..20 {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let delay = 40 + (x >> 33) % 700;
        let ckpt = d.join("m.ckpt");
        let mut args = vec![
            "train".to_string(),
            "--dataset".into(),
            "updown".into(),
            "--time-budget".into(),
            "30".into(),
            "--validate-every".into(),
            "200".into(),
            "--checkpoint-every".into(),
            "0.02".into(),
            "--checkpoint".into(),
            ckpt.display().to_string(),
            "--out".into(),
            d.join("m.cnmp").display().to_string(),
            "-q".into(),
        ];
        if ckpt.exists() {
            args.extend(["--resume".into(), ckpt.display().to_string()]);
        }
        let mut child = Command::new(bin)
            .args(&args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay));
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        partial += leftovers(d).len();
        if ckpt.exists() {
            let ck = cnmp_train::Checkpoint::read(&ckpt)
                .unwrap_or_else(|e| panic!("run {run} (killed after {delay} ms): {e}"));
            assert!(ck.best().1.is_finite() || ck.step() == 0);
            loadable += 1;
        }
    }
    assert!(loadable > 0, "no run lived long enough to checkpoint");
    eprintln!(
        "20 kills: {loadable} left a loadable checkpoint, {partial} partial temporary files seen after a kill (each removed by a later write)"
    );
    // The next run cleans up whatever a kill left mid-write, and a resume
    // keeps the stored best.
    let ckpt = d.join("m.ckpt");
    let before = cnmp_train::Checkpoint::read(&ckpt).unwrap();
    let (best_before, step_before) = (before.best().1, before.step());
    let o = Command::new(bin)
        .args([
            "train",
            "--dataset",
            "updown",
            "--steps",
            &(step_before + 50).to_string(),
            "--validate-every",
            "200",
            "--checkpoint",
            ckpt.to_str().unwrap(),
            "--resume",
            ckpt.to_str().unwrap(),
            "--out",
            d.join("m.cnmp").to_str().unwrap(),
            "--json",
            "-q",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let last = String::from_utf8_lossy(&o.stdout)
        .lines()
        .last()
        .unwrap()
        .to_string();
    let v: serde_json::Value = serde_json::from_str(&last).unwrap();
    assert!(
        v["best_valid_mse"].as_f64().unwrap() <= best_before,
        "{last} vs {best_before}"
    );
    assert!(leftovers(d).is_empty(), "{:?}", leftovers(d));
    assert!(cnmp_core::Cnmp::load(d.join("m.cnmp")).is_ok());
}
