//! Writes the synthetic Baxter Cartesian dataset of the thesis's section
//! 6.2.2 experiment (three pick-and-place skills, see `scene.rs`) into a
//! folder: one recorder CSV per demonstration and the `dataset.toml`
//! manifest that names the pose columns, the skills and the validation
//! demos.
//!
//! ```text
//! cargo run --release -p robots --example baxter_boxes -- data/baxter-boxes
//! ```
//!
//! The shipped `data/baxter-boxes/` is this program's output with the
//! default seed (0); a test regenerates it and compares.

mod scene;

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let Some(dir) = args.next().map(PathBuf::from) else {
        eprintln!("usage: baxter_boxes DIR [SEED]");
        return ExitCode::from(2);
    };
    let seed = match args.next().map(|s| s.parse::<u64>()) {
        None => 0,
        Some(Ok(s)) => s,
        Some(Err(e)) => {
            eprintln!("SEED: {e}");
            return ExitCode::from(2);
        }
    };
    match write(&dir, seed) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}: {e}", dir.display());
            ExitCode::from(1)
        }
    }
}

fn write(dir: &std::path::Path, seed: u64) -> Result<(), Box<dyn std::error::Error>> {
    let demos = scene::generate(seed)?;
    std::fs::create_dir_all(dir)?;
    let manifest = scene::manifest(&demos);
    for (file, demo) in scene::file_names(&demos).iter().zip(&demos) {
        demo.recording.write(dir.join(file))?;
        println!(
            "{file}: {} rows, {} sign flips",
            demo.recording.samples.len(),
            demo.sign_flips
        );
    }
    let mut text = String::new();
    let _ = write!(text, "{manifest}");
    std::fs::write(dir.join("dataset.toml"), text)?;
    Ok(())
}
