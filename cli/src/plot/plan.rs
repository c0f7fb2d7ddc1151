//! Figures and tables of `cnmp plan` and the planning demo: the search tree
//! (kept, expanded and pruned nodes) and the stitched sequences.

use std::collections::HashMap;
use std::path::Path;

use cnmp_core::Skill;
use concat_planner::{NodeId, NodeStatus, SearchTree, Trajectory};
use plotters::prelude::*;

use crate::error::CliResult;
use crate::plot::{init_font, line_panels, plot_err, Series, PALETTE};
use crate::util::{num, Table};

const EXPANDED: RGBColor = RGBColor(31, 119, 180);
const KEPT: RGBColor = RGBColor(44, 160, 44);
const PRUNED: RGBColor = RGBColor(214, 39, 40);
const GREY: RGBColor = RGBColor(150, 150, 150);

/// Whether a node's status belongs to a group of the legend.
type StatusTest = fn(&NodeStatus) -> bool;

/// Positions of the nodes: x = depth, y = minus the leaf slot (leaves in
/// order top to bottom, a parent midway between its first and last child).
fn layout(tree: &SearchTree) -> (HashMap<NodeId, (f64, f64)>, usize) {
    fn place(
        tree: &SearchTree,
        id: NodeId,
        next: &mut usize,
        pos: &mut HashMap<NodeId, (f64, f64)>,
    ) -> f64 {
        let children = tree.children(id);
        let y = if children.is_empty() {
            *next += 1;
            (*next - 1) as f64
        } else {
            let ys: Vec<f64> = children
                .iter()
                .map(|&c| place(tree, c, next, pos))
                .collect();
            (ys[0] + ys[ys.len() - 1]) / 2.0
        };
        pos.insert(id, (tree.node(id).depth as f64, -y));
        y
    }
    let mut pos = HashMap::new();
    let mut next = 0;
    place(tree, tree.root(), &mut next, &mut pos);
    (pos, next)
}

fn colour(status: &NodeStatus) -> RGBColor {
    match status {
        NodeStatus::Expanded => EXPANDED,
        NodeStatus::Goal | NodeStatus::Leaf => KEPT,
        NodeStatus::Pruned(_) => PRUNED,
        NodeStatus::Open | NodeStatus::OutOfBeam => GREY,
    }
}

/// Draws the tree as a PNG: edges labelled with their skill, nodes coloured
/// by status, pruned nodes as red crosses.
pub(crate) fn tree(
    path: &Path,
    title: &str,
    tree: &SearchTree,
    skills: &[Skill],
    names: &[String],
) -> CliResult {
    init_font();
    let err = plot_err(path);
    let (pos, leaves) = layout(tree);
    let depth = tree.nodes().map(|(_, n)| n.depth).max().unwrap_or(0);
    let labels = leaves <= 300;
    let w = (200 * (depth as u32 + 1) + 240).min(4000);
    let h = (26 * leaves as u32 + 140).clamp(360, 8000);
    crate::plot::figure(path, (w, h), |root| {
        root.fill(&WHITE).map_err(&err)?;
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 20))
            .margin(20)
            .build_cartesian_2d(-0.3..depth as f64 + 0.9, -(leaves as f64)..0.6)
            .map_err(&err)?;
        let edges: Vec<_> = tree
            .nodes()
            .filter_map(|(id, n)| {
                let p = tree.parent(id)?;
                let c = if matches!(n.status, NodeStatus::Pruned(_)) {
                    PRUNED.mix(0.5)
                } else {
                    BLACK.mix(0.6)
                };
                Some(PathElement::new(vec![pos[&p], pos[&id]], c.stroke_width(2)))
            })
            .collect();
        chart.draw_series(edges).map_err(&err)?;
        let count = |f: StatusTest| tree.nodes().filter(|(_, n)| f(&n.status)).count();
        let groups: [(&str, StatusTest); 4] = [
            ("expanded", |s| matches!(s, NodeStatus::Expanded)),
            ("kept", |s| matches!(s, NodeStatus::Goal | NodeStatus::Leaf)),
            ("pruned", |s| matches!(s, NodeStatus::Pruned(_))),
            ("open / out of beam", |s| {
                matches!(s, NodeStatus::Open | NodeStatus::OutOfBeam)
            }),
        ];
        for (name, f) in groups {
            let n = count(f);
            if n == 0 {
                continue;
            }
            let pts: Vec<(f64, f64)> = tree
                .nodes()
                .filter(|(_, node)| f(&node.status))
                .map(|(id, _)| pos[&id])
                .collect();
            let label = if name == "pruned" {
                let mut by: HashMap<&str, usize> = HashMap::new();
                for (_, r) in tree.pruned() {
                    *by.entry(r.pruner.as_str()).or_default() += 1;
                }
                let mut by: Vec<_> = by.into_iter().collect();
                by.sort();
                let parts: Vec<String> = by.iter().map(|(k, v)| format!("{k} {v}")).collect();
                format!("pruned ({})", parts.join(", "))
            } else {
                format!("{name} ({n})")
            };
            if name == "pruned" {
                chart
                    .draw_series(
                        pts.iter()
                            .map(|&p| Cross::new(p, 7, PRUNED.stroke_width(3))),
                    )
                    .map_err(&err)?
                    .label(label)
                    .legend(|(x, y)| Cross::new((x + 10, y), 6, PRUNED.stroke_width(3)));
            } else {
                let c = colour(
                    &tree
                        .nodes()
                        .find(|(_, n)| f(&n.status))
                        .map(|(_, n)| n.status.clone())
                        .unwrap_or(NodeStatus::Open),
                );
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 6, c.filled())))
                    .map_err(&err)?
                    .label(label)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 6, c.filled()));
            }
        }
        let r = tree.root();
        chart
            .draw_series(std::iter::once(Circle::new(pos[&r], 7, BLACK.filled())))
            .map_err(&err)?;
        if labels {
            let style = ("sans-serif", 13).into_font().color(&BLACK);
            let text: Vec<_> = tree
                .nodes()
                .map(|(id, n)| {
                    let value = if names.len() == 1 {
                        format!(" {}={:+.2}", names[0], n.state[0])
                    } else {
                        String::new()
                    };
                    let s = match n.skill {
                        Some(k) => format!("{}{value}", skills[k].name),
                        None => format!("start{value}"),
                    };
                    EmptyElement::at(pos[&id]) + Text::new(s, (9, -7), style.clone())
                })
                .collect();
            chart.draw_series(text).map_err(&err)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()
            .map_err(&err)?;
        Ok(())
    })
}

/// Draws stitched sequences over the whole plan time, one panel per
/// dimension.
pub(crate) fn sequences(
    path: &Path,
    title: &str,
    trs: &[Trajectory],
    labels: &[String],
    names: &[String],
) -> CliResult {
    let named = trs.len() <= 12;
    let panels: Vec<_> = names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let series = trs
                .iter()
                .zip(labels)
                .enumerate()
                .map(|(i, (tr, l))| {
                    let pts = (0..tr.len()).map(|r| (tr.t[r], tr.mean(r)[k])).collect();
                    let label = if named { l.clone() } else { String::new() };
                    Series::line(label, pts, PALETTE[i % PALETTE.len()])
                })
                .collect();
            let t = if names.len() == 1 {
                title.to_string()
            } else {
                format!("{title}: {name}")
            };
            (t, "t over the sequence".to_string(), name.clone(), series)
        })
        .collect();
    line_panels(path, &panels, (900, 500))
}

/// The tree as a table: one row per node, with its status and the reason
/// of each prune.
pub(crate) fn tree_table(tree: &SearchTree, skills: &[Skill], names: &[String]) -> Table {
    let mut header: Vec<String> = ["node", "parent", "depth", "skill"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    header.extend(names.iter().cloned());
    header.extend(
        [
            "junction_gap",
            "start_std_max",
            "end_std_max",
            "cost",
            "status",
            "reason",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    let mut t = Table::new(header);
    for (id, n) in tree.nodes() {
        let (status, reason) = match &n.status {
            NodeStatus::Open => ("open", String::new()),
            NodeStatus::Expanded => ("expanded", String::new()),
            NodeStatus::Goal => ("goal", String::new()),
            NodeStatus::Leaf => ("leaf", String::new()),
            NodeStatus::Pruned(r) => ("pruned", r.to_string()),
            NodeStatus::OutOfBeam => ("out-of-beam", String::new()),
        };
        let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
        let mut row = vec![
            id.index().to_string(),
            tree.parent(id)
                .map_or(String::new(), |p| p.index().to_string()),
            n.depth.to_string(),
            n.skill.map_or(String::new(), |k| skills[k].name.clone()),
        ];
        row.extend(n.state.iter().map(|v| num(*v)));
        row.extend([
            num(n.junction_gap),
            num(max(&n.start_std)),
            num(max(&n.end_std)),
            num(n.cost),
            status.to_string(),
            reason,
        ]);
        t.push(row);
    }
    t
}
