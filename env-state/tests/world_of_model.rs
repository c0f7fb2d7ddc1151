//! A model keeps the world its data described: trained on `two-arms` it
//! reads back the thesis's world; a manifest's `world` and `levels` reach
//! the model file.

use cnmp_core::{Cnmp, CnmpConfig};
use cnmp_train::Dataset;
use env_state::{Kind, World};

#[test]
fn two_arms_model_knows_its_world() {
    let data = Dataset::builtin("two-arms").unwrap();
    let info = data.model_info();
    assert_eq!(World::of_model(&info).unwrap(), World::two_arms());
}

#[test]
fn a_manifest_world_travels_with_the_model_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    for (file, obj) in [("a.csv", 0.0), ("b.csv", 2.0)] {
        let rows: String = (0..5)
            .map(|i| format!("{},{},{obj}\n", i as f64 * 0.25, i as f64 * 0.1))
            .collect();
        std::fs::write(dir.join(file), format!("t,gripper,object\n{rows}")).unwrap();
    }
    std::fs::write(
        dir.join("dataset.toml"),
        "world = [\"object\"]\nlevels = { object = [0, 1, 2] }\n\
         [[demo]]\nfile = \"a.csv\"\n[[demo]]\nfile = \"b.csv\"\n",
    )
    .unwrap();
    let data = Dataset::from_dir(dir, None).unwrap();
    assert_eq!(data.world, ["object"]);
    let config = CnmpConfig {
        d_tp: 0,
        d_y: 2,
        ..Default::default()
    };
    let model = Cnmp::new(config, 0)
        .unwrap()
        .with_info(data.model_info())
        .unwrap();
    let path = dir.join("m.cnmp");
    model.save(&path).unwrap();
    let back = Cnmp::load(&path).unwrap();
    let world = World::of_model(back.info()).unwrap();
    assert_eq!(world.names(), ["gripper", "object"]);
    assert_eq!(world.world_indices(), [1]);
    assert_eq!(world.dims()[1].kind, Kind::Discrete(vec![0.0, 1.0, 2.0]));
    assert_eq!(world.dims()[0].kind, Kind::Continuous);
}

#[test]
fn manifest_world_errors_name_the_line() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(dir.join("a.csv"), "t,gripper\n0,0\n1,1\n").unwrap();
    for (manifest, needle) in [
        (
            "world = [\"object\"]\n",
            "world dimension `object` is not a value column",
        ),
        ("levels = { grip = [0, 1] }\n", "levels for `grip`"),
        ("levels = { gripper = [] }\n", "one or more finite numbers"),
    ] {
        std::fs::write(
            dir.join("dataset.toml"),
            format!("{manifest}[[demo]]\nfile = \"a.csv\"\n"),
        )
        .unwrap();
        let e = Dataset::from_dir(dir, None).unwrap_err().to_string();
        assert!(e.contains(needle), "{e}");
        assert!(e.contains("line 1"), "{e}");
    }
}
