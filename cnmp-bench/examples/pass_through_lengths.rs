//! The pass-through length training records for each built-in dataset, the
//! few-demos benchmark's synthetic set, and (optionally) every shape
//! folder of a LASA-style folder, with its first three demos as the
//! few-demos benchmark takes them:
//!
//! ```sh
//! cargo run -p cnmp-bench --example pass_through_lengths -- ../shared/data/lasa
//! ```

use cnmp_bench::{few_demos, lasa};
use cnmp_train::{Dataset, BUILTIN_DATASETS};

fn show(name: &str, data: &Dataset) {
    match data.pass_through_length() {
        Some(l) => println!("{name:<24} {l:.3}"),
        None => println!(
            "{name:<24} none (falls back to {})",
            cnmp_core::DEFAULT_PASS_THROUGH
        ),
    }
}

fn main() -> Result<(), cnmp_bench::Error> {
    for name in BUILTIN_DATASETS {
        show(name, &Dataset::builtin(name)?);
    }
    show(few_demos::SYNTHETIC_NAME, &few_demos::synthetic(0).data);
    if let Some(dir) = std::env::args().nth(1) {
        for s in lasa::load_shapes(dir.as_ref())? {
            let mut three = s.data.clone();
            three.demos.truncate(few_demos::DEMOS);
            show(&format!("{} (all)", s.name), &s.data);
            show(&format!("{} (first 3)", s.name), &three);
        }
    }
    Ok(())
}
