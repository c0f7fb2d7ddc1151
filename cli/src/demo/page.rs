//! The demo's report page, `index.html`: every figure with a caption
//! saying what it shows and the numbers that go with it, read from the
//! demo's summary. One self-contained file (no network: the style is
//! inline, the figures are the PNGs beside it); a small script marks the
//! page `data-figures="ok N"` once every figure has loaded, or names the
//! ones that did not (shown at the top of the page, and what the browser
//! check of CI reads).
//!
//! Each figure is one entry of [`FIGURES`]: its file, title, caption and
//! the function that takes its numbers from the summary.

use std::fmt::Write as _;

use serde_json::Value;

/// A table of numbers beside a figure.
#[derive(Debug, Default)]
pub(crate) struct Numbers {
    pub(crate) header: Vec<String>,
    pub(crate) rows: Vec<Vec<String>>,
    /// A sentence under the table.
    pub(crate) note: String,
}

/// One figure of the page.
#[derive(Debug)]
pub(crate) struct Figure {
    /// The PNG, beside the page.
    pub(crate) file: &'static str,
    pub(crate) title: &'static str,
    /// What the figure shows, for someone who has not read the code.
    pub(crate) caption: &'static str,
    /// Its numbers from the demo's summary (`None` when the summary has none).
    pub(crate) numbers: fn(&Value) -> Option<Numbers>,
}

/// The thesis's `updown` table (PyTorch, 1e6 steps, variant `both`): MSE
/// of the demonstrated and interpolated demos for tp 1 and 2.
const THESIS_UPDOWN: [(&str, &str, f64); 4] = [
    ("demonstrated", "1", 2.2e-6),
    ("demonstrated", "2", 2.9e-8),
    ("interpolated", "1", 2.9e-6),
    ("interpolated", "2", 2.6e-7),
];

/// The figures of the page, in order.
pub(crate) const FIGURES: &[Figure] = &[
    Figure {
        file: "updown_predictions.png",
        title: "updown: predictions from each demonstration's first point",
        caption: "The model trained on the thesis's updown set (skill up, tp 1, rising lines; skill down, tp 2, falling lines), conditioned on the first point of each demonstration (black dot) and asked for the whole trajectory: solid the predicted mean with its 2-std band, dashed the demonstration. Left the training demos, right the validation demos it never saw (interpolated offsets). One colour per skill in both panels.",
        numbers: updown_numbers,
    },
    Figure {
        file: "three-skills_predictions.png",
        title: "three-skills: lines, parabolas and sines in one network",
        caption: "The thesis's three-skill set (one-hot task parameters), predicted as above from each demonstration's first point; one colour per skill.",
        numbers: three_numbers,
    },
    Figure {
        file: "blend_trajectory.png",
        title: "Blend: from up at t = 0 to down at t = 1",
        caption: "The task parameter moves from up's to down's over the phase, so that one trajectory passes both conditions (black dots): the linear schedule with its 2-std band, the other schedules as lines, and the plain CNMP conditioned on both points at once (red dashed), which meets neither skill's shape. Grey: the training demos of each skill.",
        numbers: blend_numbers,
    },
    Figure {
        file: "blend_surface.png",
        title: "Blend: the task-parameter surface",
        caption: "The predicted mean (colour) for every phase and every task parameter between up (1) and down (2), conditioned on the blend's start; the white line is the task parameter the linear blend uses at each phase.",
        numbers: no_numbers,
    },
    Figure {
        file: "blend_path.png",
        title: "Blend: the conditioning path",
        caption: "Left: where the one observation the blend conditions on sits at each phase (red), between the trajectories of the two conditions; right: the task parameter over the phase for each schedule.",
        numbers: no_numbers,
    },
    Figure {
        file: "plan_all_tree.png",
        title: "Concatenation: every sequence of up and down (thesis fig. 4.20)",
        caption: "The search tree of every sequence of four skills from y = 0, without pruning: nodes are labelled with the skill applied and the value it ends at.",
        numbers: plan_all_numbers,
    },
    Figure {
        file: "plan_all_sequences.png",
        title: "Concatenation: the sixteen stitched sequences",
        caption: "Each sequence of the tree above, stitched end to end over four units of time (one per skill).",
        numbers: no_numbers,
    },
    Figure {
        file: "plan_kept_tree.png",
        title: "Concatenation: pruned at the junctions (thesis fig. 4.21)",
        caption: "The same search with the junction pruner: a skill whose predicted start is more than 0.1 from where the previous one ended is pruned (red crosses); green the sequences kept.",
        numbers: plan_kept_numbers,
    },
    Figure {
        file: "plan_kept_sequences.png",
        title: "Concatenation: the sequences kept",
        caption: "The sequences the junction pruner keeps, stitched as above: no jump at a junction.",
        numbers: no_numbers,
    },
    Figure {
        file: "two_arms_world.png",
        title: "The two-arm example (thesis table 4.4)",
        caption: "The world state along the plan found from [0, 0, 2] to the object at 2 with both arms in the centre forbidden: each arm's position and the object's, one unit of time per skill.",
        numbers: two_arms_numbers,
    },
    Figure {
        file: "pushed_run.png",
        title: "Closed-loop execution: a reach pushed in the middle",
        caption: "A model trained on the built-in reach demos (a UR10 reaching one goal from eight starts) runs tick by tick on the simulated UR10 (a first-order lag of 0.03 s) from a start none of the demos had; 2 s in, the elbow is pushed 0.2 rad. Closed loop, every tick re-conditions the model on the measured joints: the command follows the arm from where the push left it to the goal, never asking for a jump. Open loop, the same plan is played: its next setpoint asks for the whole push in one tick, and the safety check refuses it and stops the run (the line ends there).",
        numbers: pushed_numbers,
    },
    Figure {
        file: "lasa.png",
        title: "LASA: a real handwriting shape, one demonstration held out",
        caption: "Trained on the other demonstrations of the first LASA shape, the model is conditioned on three via-points of the held-out one (red) and predicts the rest: the plane, then each coordinate over the phase with the 2-std band. Grey the training demos, black dashed the held-out demo.",
        numbers: lasa_numbers,
    },
    Figure {
        file: "boxes_joints.png",
        title: "Task space: the thesis's Baxter box move (section 6.2.2), planned in poses, played in joints",
        caption: "One model learned three pick-and-place skills of Baxter's left gripper, each demonstrated separately as the gripper's position and unit quaternion (data/baxter-boxes, synthetic). The planner found the sequence that takes the box from the table to its new place; IK turned the planned poses into the arm's joints, warm-started point by point, and the safety check passed them. Left the gripper's 3-D path (forward kinematics of those joints) with its frames (x red, y green, z blue) along it; right each joint over time.",
        numbers: boxes_numbers,
    },
];

/// A table's header.
fn names(cells: &[&str]) -> Vec<String> {
    cells.iter().map(|c| c.to_string()).collect()
}

fn no_numbers(_: &Value) -> Option<Numbers> {
    None
}

fn sci(v: &Value) -> String {
    v.as_f64()
        .map_or_else(|| "-".into(), |x| format!("{x:.2e}"))
}

fn fixed(v: &Value, digits: usize) -> String {
    v.as_f64()
        .map_or_else(|| "-".into(), |x| format!("{x:.digits$}"))
}

/// The eval table of a built-in set, with the thesis's MSE where given.
fn eval_numbers(set: &Value, thesis: &[(&str, &str, f64)]) -> Option<Numbers> {
    let eval = set.get("eval")?;
    let mut header = names(&["kind", "tp", "MSE", "RMSE"]);
    if !thesis.is_empty() {
        header.push("thesis MSE".into());
    }
    let mut rows = Vec::new();
    for kind in ["demonstrated", "interpolated"] {
        for (tp, m) in eval.get(kind)?.as_object()? {
            let mut row = vec![
                kind.to_string(),
                tp.clone(),
                sci(&m["mse"]),
                sci(&m["rmse"]),
            ];
            if !thesis.is_empty() {
                row.push(
                    thesis
                        .iter()
                        .find(|(k, t, _)| *k == kind && t == tp)
                        .map_or_else(|| "-".into(), |(_, _, v)| format!("{v:.1e}")),
                );
            }
            rows.push(row);
        }
    }
    Some(Numbers {
        header,
        rows,
        note: format!(
            "{} training steps in {} s; MSE of the predicted mean over each demo, conditioned on its first point (the thesis's validation).",
            set["steps"],
            fixed(&set["seconds"], 1)
        ),
    })
}

fn updown_numbers(s: &Value) -> Option<Numbers> {
    let mut n = eval_numbers(s.get("updown")?, &THESIS_UPDOWN)?;
    n.note
        .push_str(" Thesis: PyTorch, 1e6 steps, variant both.");
    Some(n)
}

fn three_numbers(s: &Value) -> Option<Numbers> {
    eval_numbers(s.get("three-skills")?, &[])
}

fn list(v: &Value, digits: usize) -> String {
    v.as_array().map_or_else(
        || "-".into(),
        |a| {
            a.iter()
                .map(|x| fixed(x, digits))
                .collect::<Vec<_>>()
                .join(", ")
        },
    )
}

fn blend_numbers(s: &Value) -> Option<Numbers> {
    let b = s.get("blend")?;
    let mut rows = Vec::new();
    let mut baseline = None;
    for (name, m) in b.get("schedules")?.as_object()? {
        baseline.get_or_insert_with(|| list(&m["baseline_condition_errors"], 4));
        rows.push(vec![
            name.clone(),
            list(&m["condition_errors"], 4),
            list(&m["max_step"], 4),
            if m["within_demo_speed"].as_bool() == Some(true) {
                "yes".into()
            } else {
                "no".into()
            },
        ]);
    }
    Some(Numbers {
        header: names(&["schedule", "condition errors", "largest step", "within the demos' speed"]),
        rows,
        note: format!(
            "Distance of the blend from each condition, and its largest step between two of 200 phases (the demos' largest: {}). The plain CNMP on both conditions misses them by {}.",
            fixed(&b["demo_max_step"], 4),
            baseline.unwrap_or_else(|| "-".into())
        ),
    })
}

fn plan_all_numbers(s: &Value) -> Option<Numbers> {
    let p = s.get("plan")?;
    Some(Numbers {
        header: vec!["depth".into(), "sequences".into()],
        rows: vec![vec![p["depth"].to_string(), p["sequences"].to_string()]],
        note: "Every sequence of the two skills to the full depth.".into(),
    })
}

fn plan_kept_numbers(s: &Value) -> Option<Numbers> {
    let p = s.get("plan")?;
    let kept = p["kept"].as_array().map_or_else(String::new, |k| {
        k.iter()
            .filter_map(Value::as_str)
            .collect::<Vec<_>>()
            .join("; ")
    });
    Some(Numbers {
        header: names(&["pruner", "expanded", "pruned", "sequences kept"]),
        rows: vec![vec![
            p["pruner"].as_str().unwrap_or("-").to_string(),
            p["expanded"].to_string(),
            p["pruned"].to_string(),
            p["sequences_kept"].to_string(),
        ]],
        note: format!(
            "Kept: {kept}. The sequence pruner ({}) keeps {}.",
            p["sequence_filter"]["pruner"].as_str().unwrap_or("-"),
            p["sequence_filter"]["sequences_kept"]
        ),
    })
}

fn two_arms_numbers(s: &Value) -> Option<Numbers> {
    let runs = s.get("two-arms-plan")?.as_object()?;
    let rows = runs
        .iter()
        .map(|(strategy, r)| {
            let plan = r["plan"].as_array().map_or_else(String::new, |p| {
                p.iter()
                    .filter_map(Value::as_str)
                    .collect::<Vec<_>>()
                    .join(" -> ")
            });
            vec![
                strategy.clone(),
                if plan.is_empty() {
                    "(none)".into()
                } else {
                    plan
                },
                r["expanded"].to_string(),
                r["pruned"].to_string(),
            ]
        })
        .collect();
    Some(Numbers {
        header: names(&["search", "plan", "expanded", "pruned"]),
        rows,
        note: "The thesis's plan: left-pick-place-to-centre -> left-move-to-side -> right-move-to-centre -> right-pick-place-to-side.".into(),
    })
}

fn pushed_numbers(s: &Value) -> Option<Numbers> {
    let runs = s.get("pushed-run")?.as_object()?;
    let rows = runs
        .iter()
        .map(|(name, r)| {
            let rad = |k: &str| {
                r[k].as_f64()
                    .map_or_else(String::new, |v| format!("{v:.4}"))
            };
            vec![
                name.clone(),
                r["ticks"].to_string(),
                rad("largest_tracking_error_after_push_rad"),
                rad("end_from_goal_rad"),
                r["fault"].as_str().unwrap_or("none").to_string(),
            ]
        })
        .collect();
    Some(Numbers {
        header: names(&[
            "run",
            "ticks",
            "largest tracking error after the push (rad)",
            "last measured state from the goal (rad)",
            "fault",
        ]),
        rows,
        note: "The push is 0.2 rad. Open loop the tracking error grows with it until the safety check refuses the next setpoint; closed loop it stays a small part of it, and the run ends at the goal.".into(),
    })
}

fn lasa_numbers(s: &Value) -> Option<Numbers> {
    let l = s.get("lasa").filter(|l| !l.is_null())?;
    let rows = l["scores"]
        .as_object()?
        .iter()
        .map(|(p, v)| {
            vec![
                p.clone(),
                fixed(&v["rmse"], 3),
                fixed(&l["promp"][p]["rmse"], 3),
                fixed(&l["mean_demo"], 3),
            ]
        })
        .collect();
    Some(Numbers {
        header: names(&["via-points", "CNMP RMSE (mm)", "ProMP RMSE (mm)", "mean demo RMSE (mm)"]),
        rows,
        note: format!(
            "Shape {}, demo {} held out, {} training steps. RMSE over the held-out demo; ProMP conditioned on the same via-points; the mean demo ignores them.",
            l["shape"].as_str().unwrap_or("-"),
            l["held_out"],
            l["steps"]
        ),
    })
}

fn boxes_numbers(s: &Value) -> Option<Numbers> {
    let b = s.get("baxter-boxes").filter(|b| !b.is_null())?;
    let plan = b["plan"]
        .as_array()?
        .iter()
        .filter_map(|p| p.as_str())
        .collect::<Vec<_>>()
        .join(" -> ");
    Some(Numbers {
        header: names(&["plan", "joint points", "seconds on the arm", "FK vs plan (m)", "FK vs plan (rad)"]),
        rows: vec![vec![
            plan,
            b["points"].to_string(),
            fixed(&b["seconds_on_arm"], 1),
            sci(&b["fk_position_error_m"]),
            sci(&b["fk_orientation_error_rad"]),
        ]],
        note: format!(
            "{} training steps; pose distance |dp| + rho angle(dq) with rho = {} m per rad. The thesis's plan: table to green, green to yellow, over blue.",
            b["steps"],
            fixed(&b["rho"], 3)
        ),
    })
}

/// Escapes text for HTML.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const STYLE: &str =
    "body{font-family:sans-serif;max-width:1400px;margin:2em auto;padding:0 1em;color:#222}\
figure{margin:2em 0;padding-bottom:1.5em;border-bottom:1px solid #ddd}\
figure img{max-width:100%;height:auto;display:block}\
figcaption{margin:.6em 0;max-width:60em;line-height:1.4}\
table{border-collapse:collapse;margin:.5em 0;font-size:.95em}\
th,td{border:1px solid #bbb;padding:.25em .6em;text-align:left}\
th{background:#f0f0f0}.note{color:#555;max-width:60em}\
#status{padding:.5em;margin:1em 0}#status.broken{background:#fdd;border:1px solid #c00}";

/// Marks the body `data-figures` once every image has loaded or failed:
/// `ok N`, or `broken: FILE, ...` (also shown in `#status`).
const SCRIPT: &str = "window.addEventListener('load',function(){\
var imgs=Array.prototype.slice.call(document.images);\
var bad=imgs.filter(function(i){return !(i.complete&&i.naturalWidth>0);}).map(function(i){return i.getAttribute('src');});\
var s=document.getElementById('status');\
if(bad.length){document.body.dataset.figures='broken: '+bad.join(', ');s.className='broken';\
s.textContent='Figures that did not load (keep them beside this page): '+bad.join(', ');}\
else{document.body.dataset.figures='ok '+imgs.length;s.textContent=imgs.length+' figures.';}});";

/// The page for `summary`; `present(file)` says whether a figure was
/// drawn (one that was not is named in a list at the end).
pub(crate) fn page(summary: &Value, present: &dyn Fn(&str) -> bool) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>CNMP demo</title>\
<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><style>{STYLE}</style></head>\n<body>\n\
<h1>CNMP demo</h1>\n<p>What <code>cnmp demo</code> trained, predicted, blended and planned. \
Every figure is a PNG beside this page; each CSV it was drawn from is there too and \
<code>cnmp plot FILE.csv</code> draws it again. The numbers are also in <code>summary.json</code>.</p>\n\
<div id=\"status\">Loading figures.</div>\n"
    );
    let mut missing = Vec::new();
    for f in FIGURES {
        if !present(f.file) {
            missing.push(f);
            continue;
        }
        let _ = write!(
            h,
            "<figure id=\"{id}\">\n<h2>{title}</h2>\n<img src=\"{file}\" alt=\"{title}\">\n<figcaption>{caption}</figcaption>\n",
            id = esc(f.file.trim_end_matches(".png")),
            title = esc(f.title),
            file = esc(f.file),
            caption = esc(f.caption),
        );
        if let Some(n) = (f.numbers)(summary) {
            h.push_str("<table>\n<tr>");
            for c in &n.header {
                let _ = write!(h, "<th>{}</th>", esc(c));
            }
            h.push_str("</tr>\n");
            for r in &n.rows {
                h.push_str("<tr>");
                for c in r {
                    let _ = write!(h, "<td>{}</td>", esc(c));
                }
                h.push_str("</tr>\n");
            }
            let _ = writeln!(h, "</table>\n<p class=\"note\">{}</p>", esc(&n.note));
        }
        h.push_str("</figure>\n");
    }
    if !missing.is_empty() {
        h.push_str("<h2>Not drawn in this run</h2>\n<ul>\n");
        for f in missing {
            let why = match f.file {
                "lasa.png" => "no LASA folder (give --lasa DIR)",
                "boxes_joints.png" => summary["baxter-boxes"]["why"]
                    .as_str()
                    .unwrap_or("no pose-skill folder (give --boxes DIR)"),
                "two_arms_world.png" => "no two-arm plan was found (train longer)",
                _ => "not written",
            };
            let _ = writeln!(h, "<li>{}: {}</li>", esc(f.title), esc(why));
        }
        h.push_str("</ul>\n");
    }
    let _ = write!(h, "<script>{SCRIPT}</script>\n</body></html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_figure_has_a_caption_and_the_page_escapes_and_lists_the_missing() {
        for f in FIGURES {
            assert!(
                f.file.ends_with(".png") && f.caption.len() > 40,
                "{}",
                f.file
            );
        }
        let summary = serde_json::json!({
            "updown": {"steps": 10, "seconds": 1.0, "eval": {
                "demonstrated": {"1": {"mse": 1e-6, "rmse": 1e-3}},
                "interpolated": {"2": {"mse": 2e-6, "rmse": 1.4e-3}}}},
            "lasa": null,
        });
        let html = page(&summary, &|f| f != "lasa.png");
        assert!(html.contains("<img src=\"updown_predictions.png\""));
        assert!(
            html.contains("<td>1.00e-6</td><td>1.00e-3</td><td>2.2e-6</td>"),
            "{html}"
        );
        assert!(!html.contains("src=\"lasa.png\""));
        assert!(html.contains("no LASA folder"));
        assert!(!html.contains("http"));
        assert_eq!(esc("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
