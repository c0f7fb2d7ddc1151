//! Loading datasets from folders of CSV files, with an optional manifest
//! (the formats are documented on [`Dataset::from_dir`]).

use std::collections::{BTreeMap, HashSet};
use std::fs;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::dataset::{phase_of, Dataset, Demo};
use crate::error::{Error, Result};

/// The manifest file looked for in a dataset folder.
mod manifest;
mod table;

use csv_table::Header;
use manifest::load_with_manifest;
use table::*;

const MANIFEST_NAME: &str = "dataset.toml";
/// Time column names tried when none is given.
const TIME_NAMES: &[&str] = &["t", "time", "Time"];
/// Time-stamp columns of the robot recorder layout, never default values.
const STAMP_NAMES: &[&str] = &["ROS secs", "ROS nsecs"];

/// How [`Dataset::from_dir_with`] loads a folder.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadConfig {
    /// Let a manifest name demo files outside its folder (its `root`) and
    /// the data folder: `../x.csv`, absolute paths, symlinks leading out.
    pub allow_outside: bool,
}

/// Which columns to read from each file.
struct Selection<'a> {
    /// The time column's name, or `None` for the default names.
    time: Option<&'a str>,
    /// The value names, or `None` for "all but time and time stamps".
    values: Option<&'a [String]>,
    /// Where the names came from, for error messages.
    source: Option<&'a Path>,
}

/// One parsed CSV file.
struct Table {
    names: Vec<String>,
    phase: Vec<f64>,
    values: Vec<f64>,
    source: Source,
}

/// Where a demo's numbers are in its file, for errors found after
/// loading (a quaternion of the wrong norm).
struct Source {
    path: PathBuf,
    /// The file line of each row.
    lines: Vec<usize>,
    /// The file column (0-based) of each value.
    columns: Vec<usize>,
}

/// Makes `groups` the orientation groups of `data` (loaded from the
/// files of `sources`, one per demo): a quaternion of a norm far from 1
/// is an [`Error::Csv`] naming its file, line and the column of its `x`;
/// then [`Dataset::set_orientations`] normalises and aligns.
fn apply_orientations(
    data: &mut Dataset,
    groups: Vec<[usize; 4]>,
    sources: &[Source],
) -> Result<()> {
    let d_y = data.d_y();
    for (d, src) in data.demos.iter().zip(sources) {
        for (i, row) in d.values.chunks(d_y).enumerate() {
            for g in &groups {
                if let Err(e) = cnmp_core::Quat::new(g.map(|c| row[c])) {
                    let names: Vec<&str> =
                        g.iter().map(|&c| data.value_names[c].as_str()).collect();
                    return Err(csv_error(
                        &src.path,
                        src.lines[i],
                        src.columns[g[0]] + 1,
                        format!("quaternion ({}): {e}", list(&names)),
                    ));
                }
            }
        }
    }
    data.set_orientations(groups)
}

impl Dataset {
    /// Loads a folder of CSV files, one demo per file.
    ///
    /// `manifest` overrides `dir/dataset.toml`; without either, every
    /// `*.csv` file of `dir`, sorted by file name, is a training demo with no
    /// task parameters. Errors name the file and, where there is one, the
    /// 1-based line and column; bad input never panics. The result passes
    /// [`Dataset::check`].
    ///
    /// # Layout
    ///
    /// A dataset folder holds one CSV file per demonstration, each with a header
    /// row. Header names are trimmed of surrounding whitespace; columns with an
    /// empty name are ignored. The time column is the manifest's `time`, or else
    /// the leftmost column named `t`, `time` or `Time`. Time may be in any unit
    /// (the robot recorder writes milliseconds): each demo's time is mapped to
    /// phase [0, 1] by [`phase_of`], and it must increase strictly from row to
    /// row.
    ///
    /// The default values are every column but the time column and the
    /// time-stamp columns `ROS secs` and `ROS nsecs` of the robot recorder layout
    /// (`Time`, `ROS secs`, `ROS nsecs`, the padded pose columns, the gripper
    /// columns, then the joints), in the order of the first file. Later files must
    /// have the same value columns, in any order.
    ///
    /// # Manifest
    ///
    /// If `DIR/dataset.toml` exists (or a manifest is passed explicitly) it says
    /// which files are demos and what they mean:
    ///
    /// ```toml
    /// time = "Time"                       # optional
    /// values = ["shoulder_pan_joint", "shoulder_lift_joint"]   # default: all but time
    /// task_parameters = ["tp"]            # default: none
    /// [[demo]]
    /// file = "jump.csv"                   # relative to the manifest's folder
    /// tp = [1.0]
    /// skill = "jump"                      # optional
    /// validation = false                  # optional
    /// ```
    ///
    /// Only the listed demos are loaded. A demo file is looked for next to the
    /// manifest first, then in the dataset folder. A value name matches a header
    /// name exactly, or an underscore-padded header such as `________p_x________`
    /// by its bare name `p_x`. Two more keys describe the world (env-state):
    /// `world = ["object"]` marks value columns as world dimensions, and
    /// `levels = { object = [0, 1, 2] }` makes value columns discrete with
    /// these levels; both travel with a model trained on the data.
    ///
    /// # Orientations
    ///
    /// `orientation = [["qx", "qy", "qz", "qw"]]` makes each list of four
    /// value names (scalar last, as in ROS `geometry_msgs`) one unit
    /// quaternion; without the key (and without a manifest), the recorder
    /// layout's `________q_x________` ... `________q_w________` columns are
    /// one group. Loading normalises every quaternion (a norm further than
    /// [`cnmp_core::QUAT_NORM_TOLERANCE`] from 1, or 0, is an
    /// [`Error::Csv`] naming the file, line and the column of its `x`),
    /// makes each demo sign-continuous and puts all demos in one
    /// hemisphere ([`Dataset::set_orientations`]; [`Dataset::flipped`]
    /// says how many rows were negated).
    ///
    /// # Errors
    ///
    /// - [`Error::Csv`], with the file, line and column: a cell that is not a
    ///   finite number, a row with the wrong number of fields, time not
    ///   increasing, fewer than two rows, a repeated header name, value
    ///   columns that differ from the first file's; a missing time or value
    ///   column (the header's line, column 0, and the columns found).
    /// - [`Error::Manifest`], with the manifest's line and column where it
    ///   applies: malformed TOML or an unknown key, a demo file that does not
    ///   exist, a `tp` whose length differs from `task_parameters`.
    /// - [`Error::Dataset`]: a folder without CSV files, or a dataset that
    ///   fails [`Dataset::check`]; [`Error::Io`]: a file or folder that cannot
    ///   be read.
    ///
    /// ```no_run
    /// use std::path::Path;
    /// let data = cnmp_train::Dataset::from_dir(Path::new("data/lasa/Angle"), None)?;
    /// assert_eq!(data.value_names, ["x", "y"]);
    /// # Ok::<(), cnmp_train::Error>(())
    /// ```
    pub fn from_dir(dir: &Path, manifest: Option<&Path>) -> Result<Dataset> {
        Self::from_dir_with(dir, manifest, LoadConfig::default())
    }

    /// [`Dataset::from_dir`] with options. A manifest's demo files must
    /// resolve (symlinks followed) inside the manifest's folder, or its
    /// `root = "..."` (relative to the manifest), or the data folder `dir`,
    /// unless `options.allow_outside`.
    pub fn from_dir_with(
        dir: &Path,
        manifest: Option<&Path>,
        options: LoadConfig,
    ) -> Result<Dataset> {
        let default_manifest = dir.join(MANIFEST_NAME);
        let manifest = match manifest {
            Some(m) => Some(m.to_path_buf()),
            None if default_manifest.is_file() => Some(default_manifest),
            None => None,
        };
        let data = match manifest {
            Some(m) => load_with_manifest(dir, &m, options)?,
            None => load_plain(dir)?,
        };
        data.check()?;
        Ok(data)
    }
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn csv_error(path: &Path, line: usize, column: usize, reason: impl Into<String>) -> Error {
    Error::Csv {
        path: path.to_path_buf(),
        line,
        column,
        reason: reason.into(),
    }
}

/// Every `*.csv` file of `dir`, sorted by file name.
fn csv_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for entry in fs::read_dir(dir).map_err(io_error(dir))? {
        let path = entry.map_err(io_error(dir))?.path();
        let is_csv = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
        if is_csv && path.is_file() {
            files.push(path);
        }
    }
    if files.is_empty() {
        return Err(Error::Dataset(format!("no CSV files in {}", dir.display())));
    }
    files.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
    Ok(files)
}

fn demo_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

fn load_plain(dir: &Path) -> Result<Dataset> {
    let files = csv_files(dir)?;
    let mut data = Dataset::default();
    let mut sources = Vec::with_capacity(files.len());
    let mut first: Option<PathBuf> = None;
    for path in &files {
        let table = match &first {
            None => read_table(
                path,
                &Selection {
                    time: None,
                    values: None,
                    source: None,
                },
            )?,
            Some(first) => {
                check_same_columns(path, first, &data.value_names, None)?;
                read_table(
                    path,
                    &Selection {
                        time: None,
                        values: Some(&data.value_names),
                        source: None,
                    },
                )?
            }
        };
        if first.is_none() {
            data.value_names = table.names;
            first = Some(path.clone());
        }
        sources.push(table.source);
        data.demos
            .push(Demo::new(demo_name(path), table.phase, table.values));
    }
    // The recorder layout's quaternion is one orientation group.
    let groups: Vec<[usize; 4]> = crate::recorder_orientation(&data.value_names)
        .into_iter()
        .collect();
    apply_orientations(&mut data, groups, &sources)?;
    Ok(data)
}

/// Checks that `path` has exactly the value columns `names` (read from
/// `first`), in any order.
fn check_same_columns(
    path: &Path,
    first: &Path,
    names: &[String],
    time: Option<&str>,
) -> Result<()> {
    let Header {
        names: header,
        line: header_line,
    } = read_header(path)?;
    let time = find_time(path, &header, header_line, time)?;
    let own: Vec<&str> = default_values(&header, time)
        .into_iter()
        .map(|(_, n)| n)
        .collect();
    let extra: Vec<&str> = own
        .iter()
        .copied()
        .filter(|n| !names.iter().any(|m| m == n))
        .collect();
    let missing: Vec<&str> = names
        .iter()
        .map(String::as_str)
        .filter(|n| !own.contains(n))
        .collect();
    if extra.is_empty() && missing.is_empty() {
        return Ok(());
    }
    let column = extra
        .first()
        .and_then(|e| header.iter().position(|h| h == e))
        .map_or(0, |i| i + 1);
    let mut reason = format!("value columns differ from {}:", demo_name(first));
    if !missing.is_empty() {
        reason += &format!(" missing {}", list(&missing));
    }
    if !extra.is_empty() {
        if !missing.is_empty() {
            reason += ";";
        }
        reason += &format!(" extra {}", list(&extra));
    }
    Err(csv_error(path, header_line, column, reason))
}

/// Names for an error message: at most 12, each a short escaped fragment,
/// so that a file that is not CSV is never echoed at length.
fn list<S: AsRef<str>>(names: &[S]) -> String {
    let mut out = names
        .iter()
        .take(12)
        .map(|n| format!("`{}`", fragment(n.as_ref())))
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > 12 {
        out.push_str(&format!(" and {} more", names.len() - 12));
    }
    out
}

pub(crate) use csv_table::fragment;

/// 1-based line and column of a byte offset in `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one() {
        let text = "a = 1\nbb = [2]\n";
        assert_eq!(line_col(text, 0), (1, 1));
        assert_eq!(line_col(text, 6), (2, 1));
        assert_eq!(line_col(text, 11), (2, 6));
    }

    #[test]
    fn padded_names_match_bare_names() {
        let header: Vec<String> = ["Time", "________p_x________", "p_y"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(find_value(&header, "p_x"), Some(1));
        assert_eq!(find_value(&header, "________p_x________"), Some(1));
        assert_eq!(find_value(&header, "p_y"), Some(2));
        assert_eq!(find_value(&header, "p_z"), None);
    }
}
