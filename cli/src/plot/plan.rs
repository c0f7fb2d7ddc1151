//! Figures and tables of `cnmp plan` and the planning demo: the search tree
//! (kept, expanded and pruned nodes) and the stitched sequences.

use std::collections::HashMap;
use std::path::Path;

use cnmp_core::Skill;
use concat_planner::{NodeId, NodeStatus, SearchTree, Trajectory};
use plotters::prelude::*;

use crate::error::{CliError, CliResult};
use crate::plot::sheet::Sheet;
use crate::plot::{
    draw_legend, init_font, legend_width, line_panels, plot_err, Entry, Series, LEGEND, PALETTE,
    TITLE,
};
use crate::util::{num, Table};

const EXPANDED: RGBColor = RGBColor(31, 119, 180);
const KEPT: RGBColor = RGBColor(44, 160, 44);
const PRUNED: RGBColor = RGBColor(214, 39, 40);
const GREY: RGBColor = RGBColor(150, 150, 150);

/// How a node of a drawn tree ended, as the legend groups it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Group {
    Expanded,
    Kept,
    Pruned,
    Open,
}

impl Group {
    fn of(status: &NodeStatus) -> Group {
        match status {
            NodeStatus::Expanded => Group::Expanded,
            NodeStatus::Goal | NodeStatus::Leaf => Group::Kept,
            NodeStatus::Pruned(_) => Group::Pruned,
            NodeStatus::Open | NodeStatus::OutOfBeam => Group::Open,
        }
    }

    /// The group of a status as [`tree_table`] writes it.
    fn of_name(status: &str) -> Option<Group> {
        Some(match status {
            "expanded" => Group::Expanded,
            "goal" | "leaf" => Group::Kept,
            "pruned" => Group::Pruned,
            "open" | "out-of-beam" => Group::Open,
            _ => return None,
        })
    }

    fn colour(self) -> RGBColor {
        match self {
            Group::Expanded => EXPANDED,
            Group::Kept => KEPT,
            Group::Pruned => PRUNED,
            Group::Open => GREY,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Group::Expanded => "expanded",
            Group::Kept => "kept",
            Group::Pruned => "pruned",
            Group::Open => "open / out of beam",
        }
    }
}

/// One node as drawn: its parent (an index into the view's nodes), depth,
/// label and group.
type ViewNode = (Option<usize>, usize, String, Group);

/// A search tree as drawn: its nodes, parents before children, and for
/// each pruned node its pruner's name.
#[derive(Debug, Default)]
struct TreeView {
    nodes: Vec<ViewNode>,
    pruners: Vec<String>,
}

impl TreeView {
    /// The view of a planner's tree: nodes labelled by their skill (and
    /// the value reached, for one value dimension).
    fn of(tree: &SearchTree, skills: &[Skill], names: &[String]) -> TreeView {
        let ids: HashMap<NodeId, usize> = tree
            .nodes()
            .enumerate()
            .map(|(i, (id, _))| (id, i))
            .collect();
        let mut view = TreeView::default();
        for (id, n) in tree.nodes() {
            let skill = n.skill.map_or("start", |k| skills[k].name.as_str());
            let state = (names.len() == 1).then(|| n.state[0]);
            view.nodes.push((
                tree.parent(id).map(|p| ids[&p]),
                n.depth,
                node_label(skill, names, state),
                Group::of(&n.status),
            ));
            if let NodeStatus::Pruned(r) = &n.status {
                view.pruners.push(r.pruner.clone());
            }
        }
        view
    }

    fn children(&self) -> Vec<Vec<usize>> {
        let mut c = vec![Vec::new(); self.nodes.len()];
        for (i, n) in self.nodes.iter().enumerate() {
            if let Some(p) = n.0 {
                c[p].push(i);
            }
        }
        c
    }
}

/// A node's label: its skill, and `name=value` for a one-dimensional state.
fn node_label(skill: &str, names: &[String], state: Option<f64>) -> String {
    match state {
        Some(v) => format!("{skill} {}={v:+.2}", names[0]),
        None => skill.to_string(),
    }
}

/// Positions of the nodes: x = depth, y = minus the leaf slot (leaves in
/// order top to bottom, a parent midway between its first and last child).
fn layout(view: &TreeView) -> (Vec<(f64, f64)>, usize) {
    let children = view.children();
    let n = view.nodes.len();
    let mut pos = vec![(0.0, 0.0); n];
    let mut y = vec![0.0; n];
    let mut next = 0usize;
    // Depth first without recursion (a tree may be 1024 deep).
    let mut stack: Vec<(usize, bool)> = (0..n)
        .rev()
        .filter(|&i| view.nodes[i].0.is_none())
        .map(|r| (r, false))
        .collect();
    while let Some((i, done)) = stack.pop() {
        let kids = &children[i];
        if kids.is_empty() {
            y[i] = next as f64;
            next += 1;
        } else if done {
            y[i] = (y[kids[0]] + y[kids[kids.len() - 1]]) / 2.0;
        } else {
            stack.push((i, true));
            stack.extend(kids.iter().rev().map(|&c| (c, false)));
            continue;
        }
        pos[i] = (view.nodes[i].1 as f64, -y[i]);
    }
    (pos, next)
}

/// Draws the tree as a PNG: nodes coloured by status and labelled with
/// their skill, pruned nodes as red crosses.
pub(crate) fn tree(
    path: &Path,
    title: &str,
    tree: &SearchTree,
    skills: &[Skill],
    names: &[String],
) -> CliResult {
    draw_tree(path, title, &TreeView::of(tree, skills, names))
}

/// Whether a header is [`tree_table`]'s.
pub(crate) fn is_tree_table(names: &[String]) -> bool {
    names.len() >= 6
        && names[..4] == ["node", "parent", "depth", "skill"]
        && names.iter().any(|n| n == "status")
}

/// Draws a tree read back from [`tree_table`]'s CSV.
pub(crate) fn tree_of_table(sheet: &Sheet, out: &Path) -> CliResult {
    let file = sheet.path().display().to_string();
    let bad = |what: String| CliError::input(format!("{file}: {what}"));
    let status = sheet
        .col("status")
        .ok_or_else(|| bad("no `status` column".into()))?;
    let reasons = sheet.col("reason").map(|j| sheet.texts(j));
    let first_stat = sheet.col("junction_gap").unwrap_or(status);
    let state_names: Vec<String> = sheet.names[4..first_stat].to_vec();
    let node = sheet.numbers(0)?;
    let parent = sheet.optional(1)?;
    let depth = sheet.numbers(2)?;
    let skill = sheet.texts(3);
    let states = (4..first_stat)
        .map(|j| sheet.numbers(j))
        .collect::<CliResult<Vec<_>>>()?;
    let status = sheet.texts(status);
    let index: HashMap<u64, usize> = node
        .iter()
        .enumerate()
        .map(|(i, &n)| (n as u64, i))
        .collect();
    let mut view = TreeView::default();
    for i in 0..sheet.len() {
        let p = match parent[i] {
            None => None,
            Some(p) => Some(*index.get(&(p as u64)).ok_or_else(|| {
                bad(format!(
                    "node {}: parent {p} is not a node of the file",
                    node[i]
                ))
            })?),
        };
        if p.is_some_and(|p| p >= i) {
            return Err(bad(format!("node {}: its parent comes after it", node[i])));
        }
        let group = Group::of_name(status[i]).ok_or_else(|| {
            bad(format!(
                "node {}: unknown status `{}`",
                node[i],
                csv_table::fragment(status[i])
            ))
        })?;
        let name = if skill[i].is_empty() {
            "start"
        } else {
            skill[i]
        };
        let state = (state_names.len() == 1).then(|| states[0][i]);
        view.nodes.push((
            p,
            depth[i] as usize,
            node_label(name, &state_names, state),
            group,
        ));
        if group == Group::Pruned {
            let r = reasons.as_ref().map_or("", |r| r[i]);
            view.pruners
                .push(r.split(':').next().unwrap_or("").trim().to_string());
        }
    }
    let name = sheet
        .path()
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    draw_tree(out, &format!("{name}: search tree"), &view)
}

/// The legend of a tree: each group present, with its count (the pruned
/// by pruner).
fn tree_entries(view: &TreeView) -> Vec<Entry> {
    let mut entries = Vec::new();
    for g in [Group::Expanded, Group::Kept, Group::Pruned, Group::Open] {
        let n = view.nodes.iter().filter(|v| v.3 == g).count();
        if n == 0 {
            continue;
        }
        let label = if g == Group::Pruned {
            let mut by: Vec<(String, usize)> = Vec::new();
            for p in &view.pruners {
                match by.iter_mut().find(|(k, _)| k == p) {
                    Some((_, c)) => *c += 1,
                    None => by.push((p.clone(), 1)),
                }
            }
            by.sort();
            let parts: Vec<String> = by.iter().map(|(k, v)| format!("{k} {v}")).collect();
            format!("pruned ({})", parts.join(", "))
        } else {
            format!("{} ({n})", g.name())
        };
        entries.push(Entry {
            label,
            color: g.colour(),
            dashed: false,
            markers: true,
            band: false,
            cross: g == Group::Pruned,
        });
    }
    entries
}

/// Draws a [`TreeView`]: edges, labels on a white ground above each node
/// (drawn over the edges, so that none runs through a label), the nodes by
/// group, and the legend in a strip to the right.
fn draw_tree(path: &Path, title: &str, view: &TreeView) -> CliResult {
    init_font();
    let err = plot_err(path);
    let (pos, leaves) = layout(view);
    let depth = view.nodes.iter().map(|n| n.1).max().unwrap_or(0);
    let labels = leaves <= 300;
    let entries = tree_entries(view);
    let lw = legend_width(&entries);
    let w = (230 * (depth as u32 + 1) + 120).min(4000);
    let h = (34 * leaves as u32 + 140).clamp(360, 8000);
    crate::plot::figure(path, (w + lw, h), |root| {
        root.fill(&WHITE).map_err(&err)?;
        let (main, strip) = root.split_horizontally(w);
        let mut chart = ChartBuilder::on(&main)
            .caption(title, ("sans-serif", TITLE))
            .margin(20)
            .build_cartesian_2d(-0.3..depth as f64 + 0.9, -(leaves as f64)..0.6)
            .map_err(&err)?;
        let edges: Vec<_> = view
            .nodes
            .iter()
            .enumerate()
            .filter_map(|(i, n)| {
                let p = n.0?;
                let c = if n.3 == Group::Pruned {
                    PRUNED.mix(0.5)
                } else {
                    BLACK.mix(0.6)
                };
                Some(PathElement::new(vec![pos[p], pos[i]], c.stroke_width(2)))
            })
            .collect();
        chart.draw_series(edges).map_err(&err)?;
        if labels {
            let size = LEGEND - 2;
            let style = ("sans-serif", size).into_font().color(&BLACK);
            let boxes: Vec<_> = view
                .nodes
                .iter()
                .enumerate()
                .map(|(i, n)| {
                    let w = n.2.chars().count() as i32 * size as i32 * 55 / 100 + 8;
                    EmptyElement::at(pos[i])
                        + Rectangle::new([(4, -26), (4 + w, -8)], WHITE.mix(0.9).filled())
                        + Text::new(n.2.clone(), (8, -25), style.clone())
                })
                .collect();
            chart.draw_series(boxes).map_err(&err)?;
        }
        for g in [Group::Open, Group::Expanded, Group::Kept, Group::Pruned] {
            let pts = view
                .nodes
                .iter()
                .enumerate()
                .filter(|(_, n)| n.3 == g)
                .map(|(i, _)| pos[i]);
            let c = g.colour();
            if g == Group::Pruned {
                chart
                    .draw_series(pts.map(|p| Cross::new(p, 7, c.stroke_width(3))))
                    .map_err(&err)?;
            } else {
                chart
                    .draw_series(pts.map(|p| Circle::new(p, 6, c.filled())))
                    .map_err(&err)?;
            }
        }
        let roots = view.nodes.iter().enumerate().filter(|(_, n)| n.0.is_none());
        chart
            .draw_series(roots.map(|(i, _)| Circle::new(pos[i], 7, BLACK.filled())))
            .map_err(&err)?;
        draw_legend(&strip, &entries, path)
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
