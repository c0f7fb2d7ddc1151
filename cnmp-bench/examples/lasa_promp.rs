//! Scores the ProMP baseline of the LASA benchmark (`cnmp_bench::lasa::
//! promp_fold`: 20 basis functions per dimension, via-point variance 1) on
//! every fold of a folder of shape folders, with no network trained, and
//! prints one JSON object: the mean RMSE per protocol and every fold's.
//! `cnmp-bench/ci/promp-vs-python.sh` compares it with the Python package.
//!
//! `cargo run -p cnmp-bench --example lasa_promp -- ../shared/data/lasa`

use std::path::PathBuf;

use cnmp_bench::lasa::{self, PROTOCOLS};
use serde_json::{json, Map, Value};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(dir) = std::env::args_os().nth(1).map(PathBuf::from) else {
        return Err("usage: lasa_promp DATA_DIR (a folder of shape folders)".into());
    };
    let shapes = lasa::load_shapes(&dir)?;
    let mut folds = Vec::new();
    let mut sums = vec![0.0; PROTOCOLS.len()];
    for shape in &shapes {
        for h in 0..shape.data.demos.len() {
            let scores = lasa::promp_fold(shape, h)?;
            let mut o = Map::new();
            o.insert("shape".into(), json!(shape.name));
            o.insert("held_out".into(), json!(h));
            for ((p, s), sum) in PROTOCOLS.iter().zip(&scores).zip(&mut sums) {
                o.insert(p.name.into(), json!(s.rmse));
                *sum += s.rmse;
            }
            folds.push(Value::Object(o));
        }
    }
    let mut out = Map::new();
    for (p, sum) in PROTOCOLS.iter().zip(&sums) {
        out.insert(p.name.into(), json!(sum / folds.len() as f64));
    }
    out.insert("folds".into(), Value::Array(folds));
    println!("{}", Value::Object(out));
    Ok(())
}
