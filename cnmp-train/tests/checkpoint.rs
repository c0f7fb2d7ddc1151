//! Checkpoints: every stored value is checked (the same messages as the
//! settings), any corruption is refused, and a resumed run keeps the true
//! best model.

use std::path::{Path, PathBuf};

use cnmp_core::{CnmpConfig, Container, Variant};
use cnmp_train::{resume, train, Checkpoint, Dataset, Error, TrainConfig};

fn tiny(steps: u64, ckpt: &Path) -> TrainConfig {
    TrainConfig {
        net: CnmpConfig {
            encoder_hidden: vec![4],
            representation: 3,
            decoder_hidden: vec![4],
            ..Default::default()
        },
        steps,
        validate_every: 50,
        checkpoint: Some(ckpt.to_path_buf()),
        ..TrainConfig::default()
    }
}

fn make(dir: &Path) -> (Dataset, PathBuf, Vec<u8>) {
    let data = Dataset::builtin("updown").unwrap();
    let ckpt = dir.join("m.ckpt");
    train(&data, &tiny(120, &ckpt), &mut |_| {}).unwrap();
    let bytes = std::fs::read(&ckpt).unwrap();
    (data, ckpt, bytes)
}

/// The checkpoint with its `train_state` edited and a valid checksum.
fn edit_state(bytes: &[u8], edit: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
    let mut c = Container::from_bytes(bytes, Path::new("m.ckpt")).unwrap();
    let mut state: serde_json::Value = serde_json::from_str(&c.metadata["train_state"]).unwrap();
    edit(&mut state);
    c.metadata.insert("train_state".into(), state.to_string());
    c.to_bytes()
}

#[test]
fn a_checkpoint_is_written_at_the_end_and_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let (_, ckpt, _) = make(dir.path());
    let ck = Checkpoint::read(&ckpt).unwrap();
    assert_eq!(ck.step(), 120);
    assert!(ck.best().1.is_finite());
    // Still a model file: the current model loads from it.
    assert_eq!(cnmp_core::Cnmp::load(&ckpt).unwrap(), *ck.model());
}

#[test]
fn every_bit_flip_and_truncation_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (_, _, bytes) = make(dir.path());
    let p = Path::new("m.ckpt");
    assert!(Checkpoint::from_bytes(&bytes, p).is_ok());
    for i in 0..bytes.len() {
        for bit in 0..8 {
            let mut b = bytes.clone();
            b[i] ^= 1 << bit;
            let r = std::panic::catch_unwind(|| Checkpoint::from_bytes(&b, p).is_err());
            assert_eq!(r.ok(), Some(true), "flip of bit {bit} of byte {i}");
        }
    }
    for cut in 0..bytes.len() {
        assert!(
            Checkpoint::from_bytes(&bytes[..cut], p).is_err(),
            "cut {cut}"
        );
    }
}

#[test]
fn stored_settings_are_checked_like_the_flags() {
    let dir = tempfile::tempdir().unwrap();
    let (_, _, bytes) = make(dir.path());
    let p = Path::new("m.ckpt");
    let flag_error = |edit: fn(&mut TrainConfig)| {
        let mut c = TrainConfig::default();
        edit(&mut c);
        c.validate().unwrap_err().to_string()
    };
    let cases: Vec<(&str, serde_json::Value, String)> = vec![
        ("obs_max", 0.into(), flag_error(|c| c.obs_max = 0)),
        (
            "validate_every",
            0.into(),
            flag_error(|c| c.validate_every = 0),
        ),
        (
            "batch_size",
            1_000_000_000u64.into(),
            flag_error(|c| c.batch_size = 1_000_000_000),
        ),
        ("targets", 0.into(), flag_error(|c| c.targets = 0)),
        (
            "obs_noise",
            (-1.0).into(),
            flag_error(|c| c.obs_noise = cnmp_train::ObsNoise::Fixed(-1.0)),
        ),
    ];
    for (key, value, message) in cases {
        let b = edit_state(&bytes, |s| s["config"][key] = value);
        let e = Checkpoint::from_bytes(&b, p).unwrap_err().to_string();
        assert!(e.contains(&message), "{key}: `{e}` lacks `{message}`");
    }
    let b = edit_state(&bytes, |s| s["config"]["adam"]["lr"] = (-1.0).into());
    assert!(Checkpoint::from_bytes(&b, p).is_err());
    let b = edit_state(&bytes, |s| s["best_step"] = 1_000_000.into());
    assert!(Checkpoint::from_bytes(&b, p).is_err());
    let b = edit_state(&bytes, |s| s["word_pos"] = "x".into());
    assert!(Checkpoint::from_bytes(&b, p).is_err());
    let b = edit_state(&bytes, |s| s["config"]["net"]["representation"] = 7.into());
    assert!(Checkpoint::from_bytes(&b, p).is_err());
}

#[test]
fn resuming_keeps_and_reports_the_true_best() {
    let dir = tempfile::tempdir().unwrap();
    let (data, ckpt, bytes) = make(dir.path());
    // A stored best no later validation can beat.
    let b = edit_state(&bytes, |s| s["best_valid_mse"] = 1e-300.into());
    std::fs::write(&ckpt, &b).unwrap();
    let stored = Checkpoint::read(&ckpt).unwrap();
    let (best, _, best_step) = stored.best();
    let best = best.clone();
    let report = resume(&data, &ckpt, &tiny(300, &ckpt), &mut |_| {}).unwrap();
    assert_eq!(report.best_valid_mse, 1e-300);
    assert_eq!(report.best_step, best_step);
    assert_eq!(report.model.params(), best.params());
    // The checkpoint written at the end still holds that best.
    let after = Checkpoint::read(&ckpt).unwrap();
    assert_eq!(after.step(), 300);
    assert_eq!(after.best().1, 1e-300);
    assert_eq!(after.best().0.params(), best.params());
}

#[test]
fn a_contradicting_resume_is_refused_naming_both() {
    let dir = tempfile::tempdir().unwrap();
    let (data, ckpt, _) = make(dir.path());
    let mut c = tiny(300, &ckpt);
    c.net.variant = Variant::QueryOnly;
    let e = resume(&data, &ckpt, &c, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("both") && e.contains("query-only"), "{e}");
    let mut c = tiny(300, &ckpt);
    c.net.encoder_hidden = vec![8];
    let e = resume(&data, &ckpt, &c, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("[4]") && e.contains("[8]"), "{e}");
    // Same dimensions, other data.
    let mut other = data.clone();
    other.demos[0].values[0] += 1.0;
    let e = resume(&other, &ckpt, &tiny(300, &ckpt), &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("another dataset"), "{e}");
    let three = Dataset::builtin("three-skills").unwrap();
    assert!(matches!(
        resume(&three, &ckpt, &tiny(300, &ckpt), &mut |_| {}),
        Err(Error::Resume { .. })
    ));
}

#[test]
fn checkpoints_come_every_interval_not_only_at_validations() {
    let dir = tempfile::tempdir().unwrap();
    let data = Dataset::builtin("updown").unwrap();
    let ckpt = dir.path().join("m.ckpt");
    // Validation only at step 0 and at the end; checkpoints every 0.1 s,
    // watched from another thread while training runs for 1 s.
    let mut c = tiny(1_000_000_000, &ckpt);
    c.validate_every = 1_000_000_000;
    c.time_budget = Some(1.0);
    c.checkpoint_every = 0.1;
    let done = std::sync::atomic::AtomicBool::new(false);
    let (report, seen) = std::thread::scope(|s| {
        let watcher = s.spawn(|| {
            let mut seen = std::collections::BTreeSet::new();
            while !done.load(std::sync::atomic::Ordering::Relaxed) {
                if let Ok(ck) = Checkpoint::read(&ckpt) {
                    seen.insert(ck.step());
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            seen
        });
        let report = train(&data, &c, &mut |_| {}).unwrap();
        done.store(true, std::sync::atomic::Ordering::Relaxed);
        (report, watcher.join().unwrap())
    });
    let mid: Vec<_> = seen
        .iter()
        .filter(|&&s| s > 0 && s < report.steps)
        .collect();
    assert!(
        mid.len() >= 2,
        "checkpoints seen at steps {seen:?} of {}",
        report.steps
    );
    // And one at the very end.
    assert_eq!(Checkpoint::read(&ckpt).unwrap().step(), report.steps);
}
