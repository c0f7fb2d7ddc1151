//! Loading datasets: LASA shapes, the robot recorder layout, manifests, the
//! built-in sets, and every kind of bad input.

use std::fs;
use std::path::{Path, PathBuf};

use cnmp_train::{Dataset, Error, BUILTIN_DATASETS};

fn data_dir(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A fresh folder under the target's temporary directory holding `files`.
fn case(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cnmp-train-datasets")
        .join(name);
    if dir.exists() {
        fs::remove_dir_all(&dir).unwrap();
    }
    fs::create_dir_all(&dir).unwrap();
    for (file, text) in files {
        fs::write(dir.join(file), text).unwrap();
    }
    dir
}

/// Loads `dir` expecting an error; returns it with its message.
fn fails(dir: &Path, manifest: Option<&Path>) -> (Error, String) {
    match Dataset::from_dir(dir, manifest) {
        Ok(d) => panic!("loaded {} demos from {}", d.demos.len(), dir.display()),
        Err(e) => {
            let msg = e.to_string();
            (e, msg)
        }
    }
}

/// Checks an `Error::Csv` at `file`, `line`, `column` whose message has `needles`.
fn csv_at(err: &(Error, String), file: &str, line: usize, column: usize, needles: &[&str]) {
    let (e, msg) = err;
    match e {
        Error::Csv {
            path,
            line: l,
            column: c,
            ..
        } => {
            assert!(path.ends_with(file), "{msg}");
            assert_eq!((*l, *c), (line, column), "{msg}");
        }
        other => panic!("expected a CSV error, got {other:?}"),
    }
    assert!(msg.contains(&format!("{file}:{line}:{column}:")), "{msg}");
    for n in needles {
        assert!(msg.contains(n), "`{n}` not in: {msg}");
    }
}

/// Checks an `Error::Manifest` whose message has `needles`.
fn manifest_err(err: &(Error, String), needles: &[&str]) {
    let (e, msg) = err;
    assert!(matches!(e, Error::Manifest { .. }), "{e:?}");
    assert!(msg.contains("dataset.toml"), "{msg}");
    for n in needles {
        assert!(msg.contains(n), "`{n}` not in: {msg}");
    }
}

fn assert_close(a: f64, b: f64, tol: f64, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b}");
}

// ---------------------------------------------------------------- LASA

/// Checks a LASA shape folder: seven demos of 1000 rows of `t,x,y`, and the
/// first row of `demo_0.csv`.
fn check_lasa_shape(dir: &Path, first_row: [f64; 2]) {
    let data = Dataset::from_dir(dir, None).unwrap();
    assert_eq!(data.value_names, ["x", "y"]);
    assert!(data.tp_names.is_empty());
    assert_eq!(data.demos.len(), 7);
    let names: Vec<&str> = data.demos.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(
        names,
        (0..7).map(|i| format!("demo_{i}.csv")).collect::<Vec<_>>()
    );
    for d in &data.demos {
        assert_eq!(d.len(), 1000);
        assert_eq!(d.values.len(), 2000);
        assert!(d.tp.is_empty() && d.skill.is_none() && !d.validation);
        assert_eq!(d.phase[0], 0.0);
        assert_eq!(d.phase[999], 1.0);
        assert!(d.phase.windows(2).all(|w| w[0] < w[1]));
    }
    assert_eq!(data.demos[0].row(0), first_row);
    assert_eq!(data.training().count(), 7);
}

#[test]
fn loads_a_lasa_shape_as_it_is() {
    // The shape the repository ships: 0.000000,-9.689086,0.605568 first.
    check_lasa_shape(&data_dir("../data/lasa/Leaf_1"), [-9.689086, 0.605568]);
}

/// Needs `../shared` beside the repository (CI has it; in a fresh clone
/// without it the build script sets `no_shared` and the test shows as
/// ignored, with the reason).
#[test]
#[cfg_attr(no_shared, ignore = "needs ../shared beside the repository")]
fn shared_loads_the_lasa_angle_shape() {
    let dir = data_dir("../../shared/data/lasa/Angle");
    assert!(
        dir.is_dir(),
        "{} is absent (needs ../shared beside the repository)",
        dir.display()
    );
    // The first row of demo_0.csv: 0.000000,-43.793103,-3.103448.
    check_lasa_shape(&dir, [-43.793103, -3.103448]);
}

// ---------------------------------------------------------------- recorder layout

const UR10_JOINTS: [&str; 6] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
];
const POSE: [&str; 7] = [
    "________p_x________",
    "________p_y________",
    "________p_z________",
    "________q_x________",
    "________q_y________",
    "________q_z________",
    "________q_w________",
];

fn recorder_values(joints: &[&str]) -> Vec<String> {
    POSE.iter()
        .copied()
        .chain(["gripper_position", "gripper_force"])
        .chain(joints.iter().copied())
        .map(String::from)
        .collect()
}

#[test]
fn loads_the_ur10_recorder_layout_without_time_stamps() {
    let data = Dataset::from_dir(&data_dir("tests/data/ur10"), None).unwrap();
    // Header names are trimmed; `ROS secs` and `ROS nsecs` are not values.
    assert_eq!(data.value_names, recorder_values(&UR10_JOINTS));
    let names: Vec<&str> = data.demos.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(names, ["pick_0.csv", "pick_1.csv"]);
    for d in &data.demos {
        // Time in ms, 10 ms apart: the phase does not care about units.
        assert_eq!(d.phase, [0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(d.values.len(), 5 * 15);
    }
    // pick_0.csv row 2: p_x 0.61, gripper closed, shoulder_pan_joint 0.22,
    // wrist_3_joint 0.72; row 5: gripper_position 1, gripper_force 12.5.
    let row = data.demos[0].row(1);
    assert_eq!(row[0], 0.61);
    assert_eq!(row[7..9], [0.0, 0.0]);
    assert_eq!(row[9], 0.22);
    assert_eq!(row[14], 0.72);
    assert_eq!(data.demos[0].row(4)[7..9], [1.0, 12.5]);
}

#[test]
fn loads_the_baxter_recorder_layout() {
    let joints = [
        "right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2",
    ];
    let data = Dataset::from_dir(&data_dir("tests/data/baxter"), None).unwrap();
    assert_eq!(data.value_names, recorder_values(&joints));
    let names: Vec<&str> = data.demos.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(names, ["reach_high.csv", "reach_low.csv"]);
    let low = &data.demos[1];
    assert_eq!(low.phase, [0.0, 0.25, 0.5, 0.75, 1.0]);
    assert_eq!(low.row(0)[8], 0.0); // gripper_force
    assert_eq!(low.row(4)[8], 12.5);
    assert_eq!(low.row(0)[9..], [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]);
}

// ---------------------------------------------------------------- manifest

#[test]
fn a_manifest_sets_values_task_parameters_skills_and_validation() {
    // The fixture's `root = ".."` reaches the baxter fixtures beside it:
    // the user's allow_outside permits that, the manifest alone cannot.
    let dir = data_dir("tests/data/manifest");
    let (e, _) = fails(&dir, None);
    assert!(e.to_string().contains("root `..` lies outside"), "{e}");
    let opts = cnmp_train::LoadConfig {
        allow_outside: true,
    };
    let data = Dataset::from_dir_with(&dir, None, opts).unwrap();
    // `p_z` names the padded `________p_z________` column.
    assert_eq!(data.value_names, ["right_s0", "right_s1", "p_z"]);
    assert_eq!(data.tp_names, ["height"]);
    let names: Vec<&str> = data.demos.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "../baxter/reach_low.csv",
            "../baxter/reach_high.csv",
            "wave.csv"
        ]
    );
    let tps: Vec<&[f64]> = data.demos.iter().map(|d| &d.tp[..]).collect();
    assert_eq!(tps, [[0.1], [0.3], [0.2]]);
    let skills: Vec<String> = data.skills().into_iter().map(|s| s.name).collect();
    assert_eq!(skills, ["reach", "wave"]);
    assert_eq!(data.training().count(), 2);
    assert_eq!(
        data.validation()
            .map(|d| d.name.as_str())
            .collect::<Vec<_>>(),
        ["wave.csv"]
    );

    let low = &data.demos[0];
    assert_eq!(low.len(), 5);
    assert_eq!(low.row(0), [0.1, 0.2, 0.3]);
    // wave.csv has its columns in another order: they are picked by name.
    let wave = &data.demos[2];
    assert_eq!(wave.phase, [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0]);
    assert_eq!(wave.row(1), [-0.1, 0.4, 0.45]);
}

#[test]
fn an_explicit_manifest_replaces_the_folder_one() {
    let dir = case(
        "explicit",
        &[
            ("a.csv", "t,x,y\n0,1,2\n1,3,4\n"),
            ("b.csv", "t,x,y\n0,5,6\n2,7,8\n"),
            ("dataset.toml", "values = [\"nope\"]\n[[demo]]\nfile = \"a.csv\"\n"),
            (
                "other.toml",
                "values = [\"y\"]\ntask_parameters = [\"k\"]\n[[demo]]\nfile = \"b.csv\"\ntp = [2.5]\n",
            ),
        ],
    );
    let data = Dataset::from_dir(&dir, Some(&dir.join("other.toml"))).unwrap();
    assert_eq!(data.value_names, ["y"]);
    assert_eq!(data.demos.len(), 1);
    assert_eq!(data.demos[0].values, [6.0, 8.0]);
    assert_eq!(data.demos[0].phase, [0.0, 1.0]);
    assert_eq!(data.demos[0].tp, [2.5]);
}

#[test]
fn a_manifest_without_values_takes_all_but_time_and_accepts_world_keys() {
    let toml = r#"
task_parameters = ["a", "b"]
world = ["object"]
levels = { object = [0, 1, 2] }

[[demo]]
file = "one.csv"
tp = [1, 0]

[[demo]]
file = "two.csv"
tp = [0, 1]
validation = true
"#;
    let dir = case(
        "world-keys",
        &[
            ("one.csv", "time,x,object\n0,0.5,0\n5,0.6,1\n10,0.7,2\n"),
            ("two.csv", "object,time,x\n2,0,0.1\n2,1,0.2\n"),
            ("dataset.toml", toml),
        ],
    );
    let data = Dataset::from_dir(&dir, None).unwrap();
    assert_eq!(data.value_names, ["x", "object"]);
    assert_eq!(data.demos[0].phase, [0.0, 0.5, 1.0]);
    assert_eq!(data.demos[0].values, [0.5, 0.0, 0.6, 1.0, 0.7, 2.0]);
    assert_eq!(data.demos[1].values, [0.1, 2.0, 0.2, 2.0]);
    assert!(data.demos[1].validation);
    assert_eq!(data.demos[1].tp, [0.0, 1.0]);
}

// ---------------------------------------------------------------- errors in CSV files

#[test]
fn a_non_numeric_cell_names_line_column_and_text() {
    let dir = case("non-numeric", &[("bad.csv", "t,x,y\n0,1,2\n1,abc,3\n")]);
    csv_at(&fails(&dir, None), "bad.csv", 3, 2, &["`abc`", "`x`"]);

    let dir = case("empty-cell", &[("bad.csv", "t,x,y\n0,1,2\n1,2,\n")]);
    csv_at(&fails(&dir, None), "bad.csv", 3, 3, &["empty", "`y`"]);

    let dir = case("nan-cell", &[("bad.csv", "t,x\n0,1\n1,NaN\n2,3\n")]);
    csv_at(&fails(&dir, None), "bad.csv", 3, 2, &["NaN", "finite"]);
}

#[test]
fn blank_lines_do_not_shift_line_numbers() {
    let dir = case("blank-lines", &[("bad.csv", "t,x\n\n0,1\n\n1,x1\n")]);
    csv_at(&fails(&dir, None), "bad.csv", 5, 2, &["`x1`"]);

    let dir = case("crlf", &[("bad.csv", "t,x\r\n\r\n0,1\r\n1,x1\r\n")]);
    csv_at(&fails(&dir, None), "bad.csv", 4, 2, &["`x1`"]);

    let dir = case("not-utf8", &[("bad.csv", "t,x\n0,1\n1,2\n")]);
    fs::write(dir.join("bad.csv"), b"t,x\n0,1\n1,\xff\n").unwrap();
    csv_at(&fails(&dir, None), "bad.csv", 3, 2, &["UTF-8"]);
}

#[test]
fn a_row_with_the_wrong_number_of_fields() {
    let dir = case("short-row", &[("bad.csv", "t,x,y\n0,1,2\n1,2\n2,3,4\n")]);
    csv_at(
        &fails(&dir, None),
        "bad.csv",
        3,
        3,
        &["2 fields", "header has 3"],
    );

    let dir = case("long-row", &[("bad.csv", "t,x,y\n0,1,2\n1,2,3\n2,3,4,5\n")]);
    csv_at(
        &fails(&dir, None),
        "bad.csv",
        4,
        4,
        &["4 fields", "header has 3"],
    );
}

#[test]
fn time_must_increase() {
    let dir = case("time-repeats", &[("bad.csv", "t,x\n0,1\n1,2\n1,3\n")]);
    csv_at(&fails(&dir, None), "bad.csv", 4, 1, &["does not increase"]);

    let dir = case("time-backwards", &[("bad.csv", "x,Time\n1,0\n2,10\n3,5\n")]);
    csv_at(
        &fails(&dir, None),
        "bad.csv",
        4,
        2,
        &["does not increase", "`Time`"],
    );
}

#[test]
fn a_demo_needs_two_rows_and_a_header() {
    let dir = case("one-row", &[("bad.csv", "t,x\n0,1\n")]);
    csv_at(&fails(&dir, None), "bad.csv", 2, 0, &["at least 2"]);

    let dir = case("empty-file", &[("bad.csv", "")]);
    csv_at(&fails(&dir, None), "bad.csv", 1, 0, &["empty"]);
}

#[test]
fn a_file_without_a_time_column_lists_its_columns() {
    let dir = case("no-time", &[("bad.csv", "s,x\n0,1\n1,2\n")]);
    csv_at(
        &fails(&dir, None),
        "bad.csv",
        1,
        0,
        &["no time column", "`s`, `x`"],
    );
}

#[test]
fn a_duplicate_header_name_is_an_error() {
    let dir = case("duplicate", &[("bad.csv", "t,x, x\n0,1,2\n1,2,3\n")]);
    csv_at(&fails(&dir, None), "bad.csv", 1, 3, &["`x` appears twice"]);
}

#[test]
fn files_with_different_value_columns() {
    let dir = case(
        "different-columns",
        &[
            ("a.csv", "t,x,y\n0,1,2\n1,2,3\n"),
            ("b.csv", "t,x,z\n0,1,2\n1,2,3\n"),
        ],
    );
    csv_at(
        &fails(&dir, None),
        "b.csv",
        1,
        3,
        &["a.csv", "missing `y`", "extra `z`"],
    );

    // The same columns in another order are fine.
    let dir = case(
        "reordered-columns",
        &[
            ("a.csv", "t,x,y\n0,1,2\n1,2,3\n"),
            ("b.csv", "y,t,x\n20,0,10\n30,1,11\n"),
        ],
    );
    let data = Dataset::from_dir(&dir, None).unwrap();
    assert_eq!(data.demos[1].values, [10.0, 20.0, 11.0, 30.0]);
}

#[test]
fn a_folder_without_csv_files() {
    let dir = case("no-csv", &[("notes.txt", "t,x\n0,1\n")]);
    let (e, msg) = fails(&dir, None);
    assert!(matches!(e, Error::Dataset(_)), "{e:?}");
    assert!(
        msg.contains("no CSV files") && msg.contains("no-csv"),
        "{msg}"
    );

    let (e, msg) = fails(&dir.join("missing"), None);
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    assert!(msg.contains("missing"), "{msg}");
}

// ---------------------------------------------------------------- errors in manifests

const GOOD_CSV: &str = "Time,a,b\n0,1,2\n10,2,3\n";

#[test]
fn a_time_column_named_in_the_manifest_is_missing() {
    let dir = case(
        "manifest-time",
        &[
            ("a.csv", "t,a,b\n0,1,2\n1,2,3\n"),
            (
                "dataset.toml",
                "time = \"Time\"\n[[demo]]\nfile = \"a.csv\"\n",
            ),
        ],
    );
    csv_at(
        &fails(&dir, None),
        "a.csv",
        1,
        0,
        &["`Time`", "`t`, `a`, `b`"],
    );
}

#[test]
fn a_value_column_named_in_the_manifest_is_missing() {
    let dir = case(
        "manifest-value",
        &[
            ("a.csv", GOOD_CSV),
            (
                "dataset.toml",
                "values = [\"a\", \"c\"]\n[[demo]]\nfile = \"a.csv\"\n",
            ),
        ],
    );
    csv_at(
        &fails(&dir, None),
        "a.csv",
        1,
        0,
        &["value column `c`", "dataset.toml", "`Time`, `a`, `b`"],
    );
}

#[test]
fn a_demo_file_that_does_not_exist() {
    let dir = case(
        "manifest-missing-file",
        &[
            ("a.csv", GOOD_CSV),
            (
                "dataset.toml",
                "[[demo]]\nfile = \"a.csv\"\n\n[[demo]]\nfile = \"gone.csv\"\n",
            ),
        ],
    );
    manifest_err(
        &fails(&dir, None),
        &["line 5, column 8", "`gone.csv`", "does not exist"],
    );
}

#[test]
fn a_tp_of_the_wrong_length() {
    let dir = case(
        "manifest-tp-length",
        &[
            ("a.csv", GOOD_CSV),
            (
                "dataset.toml",
                "task_parameters = [\"p\", \"q\"]\n[[demo]]\nfile = \"a.csv\"\ntp = [1.0]\n",
            ),
        ],
    );
    manifest_err(
        &fails(&dir, None),
        &["line 4, column 6", "1 entries", "has 2"],
    );

    let dir = case(
        "manifest-tp-missing",
        &[
            ("a.csv", GOOD_CSV),
            (
                "dataset.toml",
                "task_parameters = [\"p\"]\n[[demo]]\nfile = \"a.csv\"\n",
            ),
        ],
    );
    manifest_err(&fails(&dir, None), &["line 3", "no tp"]);
}

#[test]
fn malformed_manifests() {
    for (name, toml, needle) in [
        (
            "unknown-key",
            "valuez = [\"a\"]\n[[demo]]\nfile = \"a.csv\"\n",
            "valuez",
        ),
        (
            "unknown-demo-key",
            "[[demo]]\nfile = \"a.csv\"\nweight = 2\n",
            "weight",
        ),
        ("bad-toml", "values = [\"a\"\n", "line 1"),
        ("no-demos", "values = [\"a\"]\n", "no [[demo]]"),
        (
            "empty-values",
            "values = []\n[[demo]]\nfile = \"a.csv\"\n",
            "values is empty",
        ),
        (
            "twice",
            "values = [\"a\", \"a\"]\n[[demo]]\nfile = \"a.csv\"\n",
            "twice",
        ),
        (
            "time-value",
            "time = \"Time\"\nvalues = [\"Time\"]\n[[demo]]\nfile = \"a.csv\"\n",
            "time column",
        ),
    ] {
        let dir = case(
            &format!("manifest-{name}"),
            &[("a.csv", GOOD_CSV), ("dataset.toml", toml)],
        );
        let (e, msg) = fails(&dir, None);
        assert!(msg.contains(needle), "{name}: `{needle}` not in: {msg}");
        assert!(
            matches!(e, Error::Manifest { .. } | Error::Csv { .. }),
            "{name}: {e:?}"
        );
    }
}

#[test]
fn manifest_demos_with_different_columns() {
    let dir = case(
        "manifest-different-columns",
        &[
            ("a.csv", GOOD_CSV),
            ("b.csv", "Time,a,c\n0,1,2\n10,2,3\n"),
            (
                "dataset.toml",
                "[[demo]]\nfile = \"a.csv\"\n[[demo]]\nfile = \"b.csv\"\n",
            ),
        ],
    );
    csv_at(
        &fails(&dir, None),
        "b.csv",
        1,
        3,
        &["missing `b`", "extra `c`"],
    );
}

// ---------------------------------------------------------------- built-in sets

#[test]
fn builtin_names_and_unknown_ones() {
    assert_eq!(
        BUILTIN_DATASETS,
        ["updown", "three-skills", "two-arms", "reach"]
    );
    let err = Dataset::builtin("three").unwrap_err();
    assert!(matches!(err, Error::UnknownDataset { .. }));
    assert!(err.to_string().contains("updown, three-skills"), "{err}");
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

#[test]
fn updown_follows_its_formulas() {
    let data = Dataset::builtin("updown").unwrap();
    data.check().unwrap();
    assert_eq!(data.value_names, ["y"]);
    assert_eq!(data.tp_names, ["tp"]);
    let expect = [
        (2.0, 0.1, 1.0, false),
        (2.0, 0.2, 1.0, false),
        (2.0, 0.3, 1.0, false),
        (-2.0, 0.2, 2.0, false),
        (-2.0, 0.3, 2.0, false),
        (-2.0, 0.4, 2.0, false),
        (2.0, 0.155, 1.0, true),
        (2.0, 0.22, 1.0, true),
        (-2.0, 0.25, 2.0, true),
        (-2.0, 0.35, 2.0, true),
    ];
    assert_eq!(data.demos.len(), expect.len());
    let x = linspace(-0.5, 0.5, 200);
    for (d, &(p0, p1, tp, validation)) in data.demos.iter().zip(&expect) {
        assert_eq!(d.len(), 200);
        assert_eq!(d.tp, [tp]);
        assert_eq!(d.validation, validation);
        assert_eq!(
            d.skill.as_deref(),
            Some(if tp == 1.0 { "up" } else { "down" })
        );
        for (i, &x) in x.iter().enumerate() {
            assert_close(d.phase[i], x + 0.5, 1e-12, "phase");
            assert_close(d.values[i], x / p0 + p1, 1e-12, &d.name);
        }
    }
    assert_eq!(
        data.skills()
            .iter()
            .map(|s| (s.name.as_str(), s.tp.clone()))
            .collect::<Vec<_>>(),
        [("up", vec![1.0]), ("down", vec![2.0])]
    );
}

#[test]
fn three_skills_follows_its_formulas() {
    let data = Dataset::builtin("three-skills").unwrap();
    data.check().unwrap();
    assert_eq!(data.d_y(), 1);
    assert_eq!(data.d_tp(), 3);
    let line = |x: f64, c: f64| -0.5 * x + c;
    let parabola = |x: f64, c: f64| -0.7 * x * x + 1.4 * x + c;
    let sine = |x: f64, c: f64| 0.1 * (10.0 * (x - 1.4)).sin() + c;
    type Shape = fn(f64, f64) -> f64;
    let shapes: [(&str, Shape, [f64; 3]); 3] = [
        ("line", line, [1.0, 0.0, 0.0]),
        ("parabola", parabola, [0.0, 1.0, 0.0]),
        ("sine", sine, [0.0, 0.0, 1.0]),
    ];
    let expect = [
        (0, 0.99, false),
        (0, 0.49, false),
        (1, 0.0, false),
        (1, 0.4, false),
        (2, 0.3, false),
        (2, 1.0, false),
        (0, 0.74, true),
        (1, 0.2, true),
        (2, 0.65, true),
    ];
    assert_eq!(data.demos.len(), expect.len());
    let x = linspace(0.0, 1.0, 200);
    for (d, &(k, c, validation)) in data.demos.iter().zip(&expect) {
        let (skill, f, tp) = shapes[k];
        assert_eq!(d.skill.as_deref(), Some(skill));
        assert_eq!(d.tp, tp);
        assert_eq!(d.validation, validation);
        assert_eq!(d.len(), 200);
        for (i, &x) in x.iter().enumerate() {
            assert_close(d.phase[i], x, 1e-12, "phase");
            assert_close(d.values[i], f(x, c), 1e-12, &d.name);
        }
    }
}

#[test]
fn builtins_match_the_pytorch_reference() {
    for (name, reference) in [("updown", UPDOWN_REF), ("three-skills", THREE_SKILLS_REF)] {
        let data = Dataset::builtin(name).unwrap();
        assert_eq!(data.demos.len(), reference.len(), "{name}");
        for (d, (tp, points)) in data.demos.iter().zip(reference) {
            assert_eq!(d.tp, *tp, "{name} {}", d.name);
            for (&i, &(phase, y)) in REF_INDICES.iter().zip(points) {
                assert_close(d.phase[i], phase, 1e-12, &d.name);
                assert_close(d.values[i], y, 1e-12, &d.name);
            }
        }
    }
}

/// Per demo: its tp, and (phase, y) at each of `REF_INDICES`.
type Reference = &'static [(&'static [f64], [(f64, f64); 5])];

/// Indices at which the reference values below were taken.
const REF_INDICES: [usize; 5] = [0, 1, 77, 150, 199];
/// `updown()` of cnmp_torch.py (numpy): per demo, training then validation,
/// the tp and (phase, y) at `REF_INDICES`.
#[rustfmt::skip]
const UPDOWN_REF: Reference = &[
    (&[1.0], [(0.0, -0.15), (0.005025125628140725, -0.14748743718592963), (0.3869346733668342, 0.043467336683417096), (0.7537688442211056, 0.2268844221105528), (1.0, 0.35)]),
    (&[1.0], [(0.0, -0.04999999999999999), (0.005025125628140725, -0.047487437185929626), (0.3869346733668342, 0.1434673366834171), (0.7537688442211056, 0.3268844221105528), (1.0, 0.45)]),
    (&[1.0], [(0.0, 0.04999999999999999), (0.005025125628140725, 0.05251256281407035), (0.3869346733668342, 0.24346733668341708), (0.7537688442211056, 0.4268844221105528), (1.0, 0.55)]),
    (&[2.0], [(0.0, 0.45), (0.005025125628140725, 0.44748743718592965), (0.3869346733668342, 0.2565326633165829), (0.7537688442211056, 0.07311557788944723), (1.0, -0.04999999999999999)]),
    (&[2.0], [(0.0, 0.55), (0.005025125628140725, 0.5474874371859296), (0.3869346733668342, 0.3565326633165829), (0.7537688442211056, 0.1731155778894472), (1.0, 0.04999999999999999)]),
    (&[2.0], [(0.0, 0.65), (0.005025125628140725, 0.6474874371859296), (0.3869346733668342, 0.45653266331658293), (0.7537688442211056, 0.27311557788944724), (1.0, 0.15000000000000002)]),
    (&[1.0], [(0.0, -0.095), (0.005025125628140725, -0.09248743718592964), (0.3869346733668342, 0.09846733668341709), (0.7537688442211056, 0.28188442211055276), (1.0, 0.405)]),
    (&[1.0], [(0.0, -0.03), (0.005025125628140725, -0.027487437185929636), (0.3869346733668342, 0.1634673366834171), (0.7537688442211056, 0.3468844221105528), (1.0, 0.47)]),
    (&[2.0], [(0.0, 0.5), (0.005025125628140725, 0.49748743718592964), (0.3869346733668342, 0.3065326633165829), (0.7537688442211056, 0.12311557788944721), (1.0, 0.0)]),
    (&[2.0], [(0.0, 0.6), (0.005025125628140725, 0.5974874371859296), (0.3869346733668342, 0.4065326633165829), (0.7537688442211056, 0.2231155778894472), (1.0, 0.09999999999999998)]),
];
/// `three_skills()` of cnmp_torch.py (numpy): per demo, training then validation,
/// the tp and (phase, y) at `REF_INDICES`.
#[rustfmt::skip]
const THREE_SKILLS_REF: Reference = &[
    (&[1.0, 0.0, 0.0], [(0.0, 0.99), (0.005025125628140704, 0.9874874371859297), (0.3869346733668342, 0.7965326633165829), (0.7537688442211056, 0.6131155778894473), (1.0, 0.49)]),
    (&[1.0, 0.0, 0.0], [(0.0, 0.49), (0.005025125628140704, 0.48748743718592963), (0.3869346733668342, 0.2965326633165829), (0.7537688442211056, 0.1131155778894472), (1.0, -0.010000000000000009)]),
    (&[0.0, 1.0, 0.0], [(0.0, 0.0), (0.005025125628140704, 0.007017499558091967), (0.3869346733668342, 0.4369056336961188), (0.7537688442211056, 0.6575591525466528), (1.0, 0.7)]),
    (&[0.0, 1.0, 0.0], [(0.0, 0.4), (0.005025125628140704, 0.40701749955809197), (0.3869346733668342, 0.8369056336961188), (0.7537688442211056, 1.0575591525466528), (1.0, 1.1)]),
    (&[0.0, 0.0, 1.0], [(0.0, 0.20093926443051296), (0.005025125628140704, 0.2017511441918239), (0.3869346733668342, 0.36487002240293065), (0.7537688442211056, 0.2821830127630843), (1.0, 0.37568024953079276)]),
    (&[0.0, 0.0, 1.0], [(0.0, 0.900939264430513), (0.005025125628140704, 0.9017511441918239), (0.3869346733668342, 1.0648700224029306), (0.7537688442211056, 0.9821830127630843), (1.0, 1.0756802495307927)]),
    (&[1.0, 0.0, 0.0], [(0.0, 0.74), (0.005025125628140704, 0.7374874371859297), (0.3869346733668342, 0.5465326633165829), (0.7537688442211056, 0.3631155778894472), (1.0, 0.24)]),
    (&[0.0, 1.0, 0.0], [(0.0, 0.2), (0.005025125628140704, 0.20701749955809198), (0.3869346733668342, 0.6369056336961187), (0.7537688442211056, 0.8575591525466528), (1.0, 0.8999999999999999)]),
    (&[0.0, 0.0, 1.0], [(0.0, 0.550939264430513), (0.005025125628140704, 0.5517511441918239), (0.3869346733668342, 0.7148700224029306), (0.7537688442211056, 0.6321830127630843), (1.0, 0.7256802495307928)]),
];

#[test]
fn a_model_records_each_skills_demo_speed() {
    // updown: lines of slope 1/2 up and -1/2 down over phase.
    let info = Dataset::builtin("updown").unwrap().model_info();
    for skill in ["up", "down"] {
        let v = &info.speeds[skill];
        assert_eq!(v.len(), 1);
        assert_close(v[0], 0.5, 1e-9, skill);
    }
    assert_eq!(
        info.speed_of(&[2.0]).unwrap(),
        info.speeds["down"].as_slice()
    );
    assert!(info.speed_of(&[1.5]).is_none());
    // three-skills: the parabola -0.7 x^2 + 1.4 x is the fastest, 1.4 at
    // x = 0; the sine 0.1 sin(10 (x - 1.4)) at most 1.0.
    let info = Dataset::builtin("three-skills").unwrap().model_info();
    assert_close(info.speeds["parabola"][0], 1.4, 0.01, "parabola");
    assert_close(info.speeds["line"][0], 0.5, 1e-9, "line");
    assert!(info.speeds["sine"][0] <= 1.0 && info.speeds["sine"][0] > 0.99);
}

// ---------------------------------------------------------------- containment

#[test]
fn manifest_demo_files_stay_inside_the_manifest_folder() {
    use cnmp_train::LoadConfig;
    let top = case("containment", &[("outside.csv", "t,y\n0,0\n1,1\n")]);
    let inner = top.join("data");
    fs::create_dir_all(&inner).unwrap();
    fs::write(inner.join("a.csv"), "t,y\n0,0\n1,1\n").unwrap();
    std::os::unix::fs::symlink(top.join("outside.csv"), inner.join("link.csv")).unwrap();
    let abs = top.join("outside.csv").display().to_string();
    let manifest = |file: &str, root: &str| {
        format!("{root}[[demo]]\nfile = \"a.csv\"\n[[demo]]\nfile = \"{file}\"\n")
    };
    for file in [
        "../outside.csv",
        abs.as_str(),
        "link.csv",
        "./../data/../outside.csv",
    ] {
        fs::write(inner.join("dataset.toml"), manifest(file, "")).unwrap();
        let err = fails(&inner, None);
        manifest_err(&err, &["outside", "--allow-outside", "line 4"]);
        let opts = LoadConfig {
            allow_outside: true,
        };
        let data = Dataset::from_dir_with(&inner, None, opts).unwrap();
        assert_eq!(data.demos.len(), 2, "{file}");
        // The manifest's own root cannot let it reach the folder above
        // (nor `/`): only the user's --allow-outside does.
        for root in ["root = \"..\"\n", "root = \"/\"\n"] {
            fs::write(inner.join("dataset.toml"), manifest(file, root)).unwrap();
            manifest_err(
                &fails(&inner, None),
                &[
                    "root",
                    "outside the manifest's folder",
                    "--allow-outside",
                    "line 1",
                ],
            );
            let data = Dataset::from_dir_with(&inner, None, opts).unwrap();
            assert_eq!(data.demos.len(), 2, "{file}");
        }
    }
    // A root inside the manifest's folder narrows it.
    fs::create_dir_all(inner.join("sub")).unwrap();
    fs::write(inner.join("sub/b.csv"), "t,y\n0,0\n1,1\n").unwrap();
    fs::write(
        inner.join("dataset.toml"),
        "root = \"sub\"\n[[demo]]\nfile = \"sub/b.csv\"\n",
    )
    .unwrap();
    assert_eq!(Dataset::from_dir(&inner, None).unwrap().demos.len(), 1);
    // Inside is fine, also through a subfolder and back.
    fs::write(inner.join("dataset.toml"), manifest("./a.csv", "")).unwrap();
    assert_eq!(Dataset::from_dir(&inner, None).unwrap().demos.len(), 2);
    // A root that does not exist is named.
    fs::write(
        inner.join("dataset.toml"),
        manifest("a.csv", "root = \"nope\"\n"),
    )
    .unwrap();
    manifest_err(&fails(&inner, None), &["root", "nope"]);
}

#[test]
fn a_file_that_is_not_csv_is_never_echoed_at_length() {
    let long = format!("root:x:0:0:root:/root:/bin/bash{}\n", "A".repeat(400));
    let binary = "\u{1}\u{2}\u{7f}ELF\u{0}\u{0}garbage\u{1b}[31m\n1,2\n";
    for (name, text) in [
        (
            "passwd",
            format!("{long}daemon:x:1:1::/usr/sbin:/usr/sbin/nologin\n"),
        ),
        ("binary", binary.to_string()),
        (
            "wide",
            format!(
                "{}\n",
                (0..200)
                    .map(|i| format!("c{i}"))
                    .collect::<Vec<_>>()
                    .join(",")
            ),
        ),
    ] {
        let dir = case(&format!("not-csv-{name}"), &[("x.csv", &text)]);
        let (_, msg) = fails(&dir, None);
        assert!(msg.len() < 600, "{name}: {} chars: {msg}", msg.len());
        assert!(
            !msg.contains("AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA"),
            "{msg}"
        );
        assert!(!msg.contains('\u{1b}') && !msg.contains('\u{0}'), "{msg:?}");
        assert_eq!(msg.lines().count(), 1, "{msg}");
    }
}

// ---------------------------------------------------------------- silent garbage

#[test]
fn skills_and_task_parameters_must_not_be_ambiguous() {
    let csv = "t,y\n0,0\n1,1\n";
    let demo = |file: &str, tp: f64, skill: &str| {
        format!("[[demo]]\nfile = \"{file}\"\ntp = [{tp}]\nskill = \"{skill}\"\n")
    };
    let files = [("a.csv", csv), ("b.csv", csv), ("c.csv", csv)];
    // Two skills on one task parameter: an error naming both.
    let m = format!(
        "task_parameters = [\"h\"]\n{}{}",
        demo("a.csv", 1.0, "up"),
        demo("b.csv", 1.0, "down")
    );
    let mut with_m: Vec<(&str, &str)> = files.to_vec();
    with_m.push(("dataset.toml", &m));
    let dir = case("two-skills-one-tp", &with_m);
    let (_, msg) = fails(&dir, None);
    assert!(
        msg.contains("`up`") && msg.contains("`down`") && msg.contains("same task parameters"),
        "{msg}"
    );
    // One skill on two task parameters: loaded, with a warning naming both.
    let m = format!(
        "task_parameters = [\"h\"]\n{}{}{}",
        demo("a.csv", 1.0, "reach"),
        demo("b.csv", 2.0, "reach"),
        demo("c.csv", 3.0, "reach")
    );
    let mut with_m: Vec<(&str, &str)> = files.to_vec();
    with_m.push(("dataset.toml", &m));
    let dir = case("one-skill-two-tp", &with_m);
    let data = Dataset::from_dir(&dir, None).unwrap();
    let w = data.warnings();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("`reach`") && w[0].contains("[2.0]") && w[0].contains("1 more"),
        "{w:?}"
    );
    assert!(Dataset::builtin("two-arms").unwrap().warnings().is_empty());
}

#[test]
fn values_too_large_for_the_arithmetic_are_refused() {
    for v in ["1e300", "-1e101", "1.7e308"] {
        let dir = case(
            &format!("huge-{v}"),
            &[("a.csv", &format!("t,y\n0,0\n0.5,{v}\n1,1\n"))],
        );
        let (_, msg) = fails(&dir, None);
        assert!(msg.contains("beyond"), "{v}: {msg}");
    }
    let dir = case("large-but-fine", &[("a.csv", "t,y\n0,0\n0.5,1e99\n1,1\n")]);
    assert!(Dataset::from_dir(&dir, None).is_ok());
}

// ---------------------------------------------------------------- orientations

#[test]
fn orientation_groups_load_normalised_continuous_and_counted() {
    // A manifest names the group; row 3 flips sign, row 4 is scaled by 1.05.
    let csv = "t,x,qx,qy,qz,qw\n0,0,0,0,0.0998,0.995\n1,1,0,0,-0.1987,-0.9801\n2,2,0,0,0.2955,0.9553\n3,3,0,0,0.4091,0.9647\n";
    let manifest = "orientation = [[\"qx\", \"qy\", \"qz\", \"qw\"]]\n[[demo]]\nfile = \"a.csv\"\n[[demo]]\nfile = \"b.csv\"\n";
    let dir = case(
        "orientation-ok",
        &[("a.csv", csv), ("b.csv", csv), ("dataset.toml", manifest)],
    );
    let d = Dataset::from_dir(&dir, None).unwrap();
    assert_eq!(d.orientations, vec![[1, 2, 3, 4]]);
    assert_eq!(d.flipped, 2);
    for demo in &d.demos {
        for i in 0..demo.len() {
            let r = demo.row(i);
            let n = (r[1] * r[1] + r[2] * r[2] + r[3] * r[3] + r[4] * r[4]).sqrt();
            assert_close(n, 1.0, 1e-15, "norm");
            assert!(r[4] > 0.0, "row {i} keeps one sign");
        }
    }
    // The recorder layout's padded columns form a group without a manifest.
    let rec = "Time,________p_x________,________q_x________,________q_y________,________q_z________,________q_w________\n0,0,0,0,0,1\n100,1,0,0,0.1,0.995\n";
    let dir = case("orientation-recorder", &[("r.csv", rec)]);
    let d = Dataset::from_dir(&dir, None).unwrap();
    assert_eq!(d.orientations, vec![[1, 2, 3, 4]]);
}

#[test]
fn a_quaternion_of_the_wrong_norm_names_file_line_and_column() {
    let csv = "t,x,qx,qy,qz,qw\n0,0,0,0,0,1\n1,1,0,0,0,0.5\n";
    let manifest = "orientation = [[\"qx\", \"qy\", \"qz\", \"qw\"]]\n[[demo]]\nfile = \"a.csv\"\n";
    let dir = case(
        "orientation-norm",
        &[("a.csv", csv), ("dataset.toml", manifest)],
    );
    let e = fails(&dir, None);
    csv_at(&e, "a.csv", 3, 3, &["quaternion", "norm 0.5"]);
    let manifest = "orientation = [[\"qx\", \"qy\", \"qq\", \"qw\"]]\n[[demo]]\nfile = \"a.csv\"\n";
    let dir = case(
        "orientation-name",
        &[("a.csv", csv), ("dataset.toml", manifest)],
    );
    manifest_err(
        &fails(&dir, None),
        &["line 1", "`qq` is not a value column"],
    );
}

/// One rule for every front end (the folder loader, Python's arrays): a
/// name names one dimension, and each row of a demo is later than the
/// one before.
#[test]
fn duplicate_names_and_repeated_times_are_refused_by_the_dataset_check() {
    let demo = |phase: Vec<f64>| cnmp_train::Demo {
        name: "d".into(),
        values: vec![0.0; phase.len() * 2],
        phase,
        tp: vec![1.0],
        skill: None,
        validation: false,
    };
    let data = |values: [&str; 2], tp: &str, phase: Vec<f64>| cnmp_train::Dataset {
        value_names: values.iter().map(|s| s.to_string()).collect(),
        tp_names: vec![tp.to_string()],
        demos: vec![demo(phase)],
        ..Default::default()
    };
    let even = vec![0.0, 0.5, 1.0];
    data(["x", "y"], "tp", even.clone()).check().unwrap();
    let e = data(["x", "x"], "tp", even.clone())
        .check()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`x`") && e.contains("value 0 and value 1"),
        "{e}"
    );
    let e = data(["x", "y"], "y", even).check().unwrap_err().to_string();
    assert!(e.contains("value 1 and task parameter 0"), "{e}");
    let e = data(["x", "y"], "tp", vec![0.0, 0.0, 1.0])
        .check()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("demo `d`") && e.contains("row 0 to row 1"),
        "{e}"
    );
}
