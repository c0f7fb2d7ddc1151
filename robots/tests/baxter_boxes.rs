//! The shipped synthetic Baxter dataset (`data/baxter-boxes`) is what its
//! generator writes, every pose in it is Baxter's FK of its joints, and its
//! quaternions flip sign as real recordings do.

#[path = "../examples/baxter_boxes/scene.rs"]
#[allow(dead_code, unreachable_pub)]
mod scene;

use std::path::Path;

use robots::{Arm, Pose, Recording, SafetyCheck, Side};

fn data() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../data/baxter-boxes"))
}

#[test]
fn the_shipped_set_is_the_generators_output() {
    let demos = scene::generate(0).unwrap();
    let names = scene::file_names(&demos);
    assert_eq!(demos.len(), 3 * scene::DEMOS_PER_SKILL);
    let dir = tempfile::tempdir().unwrap();
    for (name, d) in names.iter().zip(&demos) {
        let out = dir.path().join(name);
        d.recording.write(&out).unwrap();
        let shipped = std::fs::read(data().join(name)).unwrap();
        assert!(
            std::fs::read(&out).unwrap() == shipped,
            "{name} differs from the generator's output: rerun `cargo run --release -p robots --example baxter_boxes -- data/baxter-boxes`"
        );
    }
    let manifest = std::fs::read_to_string(data().join("dataset.toml")).unwrap();
    assert_eq!(manifest, scene::manifest(&demos));
    // Every demo flips sign somewhere, as the README says.
    assert!(demos.iter().all(|d| d.sign_flips >= 1));
}

#[test]
fn every_shipped_pose_is_baxters_fk_of_its_joints_and_safe() {
    let arm = Arm::baxter(Side::Left);
    let check = SafetyCheck::new(&arm);
    let mut files = 0;
    for entry in std::fs::read_dir(data()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "csv") {
            continue;
        }
        files += 1;
        let rec = Recording::read(&path).unwrap();
        check
            .check(&rec.joint_trajectory(0).unwrap(), None)
            .unwrap();
        for s in &rec.samples {
            let fk = arm.fk(&s.arms[0].joints).unwrap();
            let recorded = Pose::from_array(s.arms[0].pose);
            assert!(fk.position_distance(&recorded) < 1e-6, "{}", path.display());
            assert!(
                fk.orientation_distance(&recorded) < 1e-6,
                "{}",
                path.display()
            );
        }
    }
    assert_eq!(files, 3 * scene::DEMOS_PER_SKILL);
}
