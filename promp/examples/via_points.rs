//! Fits a ProMP to five noisy demonstrations of a 2-D curve, conditions it
//! on a start and a middle via-point, and prints the conditioned mean and
//! standard deviation at a few phases.
//!
//! `cargo run -p promp --example via_points`

use promp::{ProMp, ProMpConfig, Trajectory};

fn main() -> promp::Result<()> {
    let steps = 100;
    let times: Vec<f64> = (0..steps).map(|i| i as f64 / (steps - 1) as f64).collect();
    // Five demos: quarter circles of radius 0.9 to 1.1, each shifted
    // sideways a little.
    let demos: Vec<Vec<f64>> = (0..5)
        .map(|k| {
            let r = 0.9 + 0.05 * k as f64;
            let shift = 0.05 * (2.0 * k as f64 + 1.0).sin();
            times
                .iter()
                .flat_map(|t| {
                    let a = std::f64::consts::FRAC_PI_2 * t;
                    [r * a.cos() + shift, r * a.sin()]
                })
                .collect()
        })
        .collect();
    let demos: Vec<Trajectory> = demos.iter().map(|y| Trajectory::new(&times, y)).collect();
    let promp = ProMp::fit(2, &demos, &ProMpConfig::default())?;
    println!(
        "fitted {} weights in {} EM iterations",
        promp.n_weights(),
        promp.iterations()
    );
    let y_cov = [1e-4, 0.0, 0.0, 1e-4];
    let cond = promp
        .condition_position(&[1.05, 0.0], &y_cov, 0.0, 1.0)?
        .condition_position(&[0.74, 0.74], &y_cov, 0.5, 1.0)?;
    println!("via-points: (1.05, 0.00) at phase 0, (0.74, 0.74) at 0.5, variance 1e-4");
    let at = [0.0, 0.25, 0.5, 0.75, 1.0];
    let prior = promp.mean_trajectory(&at)?;
    let mean = cond.mean_trajectory(&at)?;
    let var = cond.var_trajectory(&at)?;
    println!("phase | fitted x  y     | conditioned x  y  std x  std y");
    for (i, t) in at.iter().enumerate() {
        println!(
            "{t:5.2} | {:6.3} {:6.3} | {:6.3} {:6.3} {:6.4} {:6.4}",
            prior[2 * i],
            prior[2 * i + 1],
            mean[2 * i],
            mean[2 * i + 1],
            var[2 * i].sqrt(),
            var[2 * i + 1].sqrt()
        );
    }
    Ok(())
}
