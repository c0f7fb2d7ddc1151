//! Loading datasets from folders of CSV files, with an optional manifest
//! (the formats are documented on [`Dataset::from_dir`]).

use std::collections::{BTreeMap, HashMap, HashSet};
use std::fs;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::dataset::{phase_of, Dataset, Demo};
use crate::error::{Error, Result};

/// The manifest file looked for in a dataset folder.
const MANIFEST_NAME: &str = "dataset.toml";
/// Time column names tried when none is given.
const TIME_NAMES: &[&str] = &["t", "time", "Time"];
/// Time-stamp columns of the robot recorder layout, never default values.
const STAMP_NAMES: &[&str] = &["ROS secs", "ROS nsecs"];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    time: Option<Spanned<String>>,
    values: Option<Spanned<Vec<String>>>,
    #[serde(default)]
    task_parameters: Vec<String>,
    /// Value columns that describe the world (env-state).
    world: Option<Spanned<Vec<String>>>,
    /// Levels of discrete value columns.
    levels: Option<Spanned<BTreeMap<String, Vec<f64>>>>,
    /// The folder demo files must lie in, relative to the manifest's
    /// folder (default: the manifest's folder itself).
    root: Option<Spanned<String>>,
    #[serde(default)]
    demo: Vec<ManifestDemo>,
}

/// How [`Dataset::from_dir_with`] loads a folder.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadConfig {
    /// Let a manifest name demo files outside its folder (its `root`) and
    /// the data folder: `../x.csv`, absolute paths, symlinks leading out.
    pub allow_outside: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestDemo {
    file: Spanned<String>,
    tp: Option<Spanned<Vec<f64>>>,
    skill: Option<String>,
    #[serde(default)]
    validation: bool,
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
        data.demos.push(Demo {
            name: demo_name(path),
            phase: table.phase,
            values: table.values,
            tp: Vec::new(),
            skill: None,
            validation: false,
        });
    }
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
    let (header, header_line) = read_header(path)?;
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

/// A short, escaped fragment of text read from a file: at most 32
/// characters, control and non-ASCII characters escaped.
pub(crate) fn fragment(s: &str) -> String {
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i == 32 {
            out.push_str("...");
            break;
        }
        if c.is_ascii_graphic() || c == ' ' {
            out.push(c);
        } else {
            out.extend(c.escape_default());
        }
    }
    out
}

/// 1-based line and column of a byte offset in `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

fn load_with_manifest(dir: &Path, manifest_path: &Path, options: LoadConfig) -> Result<Dataset> {
    let text = fs::read_to_string(manifest_path).map_err(io_error(manifest_path))?;
    let fail = |span: std::ops::Range<usize>, reason: String| {
        let (line, column) = line_col(&text, span.start);
        Error::Manifest {
            path: manifest_path.to_path_buf(),
            reason: format!("line {line}, column {column}: {reason}"),
        }
    };
    // One line: where, and toml's message without its source excerpt.
    let manifest: Manifest = toml::from_str(&text).map_err(|e| {
        let reason = e.message().trim().replace('\n', "; ");
        match e.span() {
            Some(span) => fail(span, reason),
            None => Error::Manifest {
                path: manifest_path.to_path_buf(),
                reason,
            },
        }
    })?;
    if manifest.demo.is_empty() {
        return Err(Error::Manifest {
            path: manifest_path.to_path_buf(),
            reason: "no [[demo]] listed".into(),
        });
    }
    if let Some(values) = &manifest.values {
        if values.get_ref().is_empty() {
            return Err(fail(values.span(), "values is empty".into()));
        }
        check_names(values.get_ref(), "values").map_err(|reason| fail(values.span(), reason))?;
        if let Some(time) = &manifest.time {
            if values.get_ref().contains(time.get_ref()) {
                return Err(fail(
                    values.span(),
                    format!("the time column `{}` is also a value", time.get_ref()),
                ));
            }
        }
    }
    check_names(&manifest.task_parameters, "task_parameters").map_err(|reason| {
        Error::Manifest {
            path: manifest_path.to_path_buf(),
            reason,
        }
    })?;

    let base = manifest_path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    // Where demo files may lie: the manifest's folder (or its `root`) and
    // the data folder, both with symlinks resolved.
    let mut allowed: Vec<PathBuf> = Vec::new();
    let root = match &manifest.root {
        Some(r) => base.join(r.get_ref()),
        None => base.to_path_buf(),
    };
    match std::fs::canonicalize(&root) {
        Ok(r) => allowed.push(r),
        Err(e) => {
            let span = manifest.root.as_ref().map_or(0..0, |r| r.span());
            return Err(fail(
                span,
                format!(
                    "root `{}`: {e}",
                    fragment(manifest.root.as_ref().map_or(".", |r| r.get_ref().as_str()))
                ),
            ));
        }
    }
    if let Ok(d) = std::fs::canonicalize(dir) {
        if !allowed.contains(&d) {
            allowed.push(d);
        }
    }
    let d_tp = manifest.task_parameters.len();
    let mut data = Dataset {
        value_names: manifest
            .values
            .as_ref()
            .map(|v| v.get_ref().clone())
            .unwrap_or_default(),
        tp_names: manifest.task_parameters.clone(),
        demos: Vec::with_capacity(manifest.demo.len()),
        ..Default::default()
    };
    let mut first: Option<PathBuf> = None;
    for entry in &manifest.demo {
        let tp = match &entry.tp {
            Some(tp) => {
                if tp.get_ref().len() != d_tp {
                    return Err(fail(
                        tp.span(),
                        format!(
                            "demo `{}`: tp has {} entries, task_parameters has {}",
                            entry.file.get_ref(),
                            tp.get_ref().len(),
                            d_tp
                        ),
                    ));
                }
                if let Some(i) = tp.get_ref().iter().position(|v| !v.is_finite()) {
                    return Err(fail(
                        tp.span(),
                        format!(
                            "demo `{}`: tp entry {} is not finite",
                            entry.file.get_ref(),
                            i + 1
                        ),
                    ));
                }
                tp.get_ref().clone()
            }
            None if d_tp == 0 => Vec::new(),
            None => {
                return Err(fail(
                    entry.file.span(),
                    format!(
                        "demo `{}` has no tp; task_parameters has {d_tp} entries",
                        entry.file.get_ref()
                    ),
                ))
            }
        };
        let rel = Path::new(entry.file.get_ref());
        let candidates: Vec<PathBuf> = if rel.is_absolute() {
            vec![rel.to_path_buf()]
        } else {
            let mut c = vec![base.join(rel)];
            let in_dir = dir.join(rel);
            if in_dir != c[0] {
                c.push(in_dir);
            }
            c
        };
        let Some(path) = candidates.iter().find(|p| p.is_file()) else {
            let looked = candidates
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(" and ");
            return Err(fail(
                entry.file.span(),
                format!(
                    "demo file `{}` does not exist (looked for {looked})",
                    entry.file.get_ref()
                ),
            ));
        };

        if !options.allow_outside {
            let real = std::fs::canonicalize(path).map_err(io_error(path))?;
            if !allowed.iter().any(|a| real.starts_with(a)) {
                return Err(fail(
                    entry.file.span(),
                    format!(
                        "demo file `{}` lies outside {} (set `root` in the manifest or pass --allow-outside)",
                        fragment(entry.file.get_ref()),
                        allowed
                            .iter()
                            .map(|a| a.display().to_string())
                            .collect::<Vec<_>>()
                            .join(" and ")
                    ),
                ));
            }
        }
        let values_given = manifest.values.is_some();
        if !values_given {
            if let Some(first) = &first {
                let time = manifest.time.as_ref().map(|t| t.get_ref().as_str());
                check_same_columns(path, first, &data.value_names, time)?;
            }
        }
        let table = read_table(
            path,
            &Selection {
                time: manifest.time.as_ref().map(|t| t.get_ref().as_str()),
                values: (values_given || first.is_some()).then_some(&data.value_names[..]),
                source: Some(manifest_path),
            },
        )?;
        if first.is_none() {
            data.value_names = table.names;
            first = Some(path.clone());
        }
        data.demos.push(Demo {
            name: entry.file.get_ref().clone(),
            phase: table.phase,
            values: table.values,
            tp,
            skill: entry.skill.clone(),
            validation: entry.validation,
        });
    }
    if let Some(world) = &manifest.world {
        check_names(world.get_ref(), "world").map_err(|reason| fail(world.span(), reason))?;
        for name in world.get_ref() {
            if !data.value_names.contains(name) {
                return Err(fail(
                    world.span(),
                    format!(
                        "world dimension `{name}` is not a value column (values: {})",
                        list(&data.value_names)
                    ),
                ));
            }
        }
        data.world = world.get_ref().clone();
    }
    if let Some(levels) = &manifest.levels {
        for (name, l) in levels.get_ref() {
            if !data.value_names.contains(name) {
                return Err(fail(
                    levels.span(),
                    format!(
                        "levels for `{name}`, which is not a value column (values: {})",
                        list(&data.value_names)
                    ),
                ));
            }
            if l.is_empty() || l.iter().any(|v| !v.is_finite()) {
                return Err(fail(
                    levels.span(),
                    format!("levels of `{name}` must be one or more finite numbers"),
                ));
            }
        }
        data.levels = levels.get_ref().clone();
    }
    Ok(data)
}

/// Names must be non-empty and distinct.
fn check_names(names: &[String], what: &str) -> std::result::Result<(), String> {
    let mut seen = HashSet::new();
    for n in names {
        if n.trim().is_empty() {
            return Err(format!("{what}: an empty name"));
        }
        if !seen.insert(n.as_str()) {
            return Err(format!("{what}: `{n}` appears twice"));
        }
    }
    Ok(())
}

/// A CSV file in memory, with where its lines start.
///
/// The csv crate's own line numbers drift after blank lines and CRLF line
/// ends, so lines are counted here from the records' byte offsets.
/// Bytes of memory available, where the system says (`MemAvailable` of
/// `/proc/meminfo`).
fn available_memory() -> Option<u64> {
    let text = fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

struct Source {
    bytes: Vec<u8>,
    /// Byte offset of the start of each line after the first.
    line_starts: Vec<usize>,
}

impl Source {
    fn read(path: &Path) -> Result<Source> {
        // A file whose parse cannot fit in memory is refused before it is
        // read: loading holds the text, its line index and the numbers
        // (about 3x the file), training a few times the numbers.
        let len = fs::metadata(path).map_err(io_error(path))?.len();
        if let Some(avail) = available_memory() {
            if len.saturating_mul(6) > avail {
                return Err(Error::Dataset(format!(
                    "{}: {} MB is too large for this machine ({} MB of memory available; loading and training need about 6x the file)",
                    path.display(),
                    len >> 20,
                    avail >> 20
                )));
            }
        }
        let bytes = fs::read(path).map_err(io_error(path))?;
        let mut line_starts = Vec::new();
        for (i, &b) in bytes.iter().enumerate() {
            let ends_line = b == b'\n' || (b == b'\r' && bytes.get(i + 1) != Some(&b'\n'));
            if ends_line {
                line_starts.push(i + 1);
            }
        }
        Ok(Source { bytes, line_starts })
    }

    fn reader(&self) -> csv::Reader<&[u8]> {
        csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(&self.bytes[..])
    }

    /// 1-based line of a record that csv reports at byte offset `byte`
    /// (which may point at blank lines skipped before the record).
    fn line_of(&self, position: Option<&csv::Position>) -> usize {
        let Some(p) = position else { return 0 };
        let mut b = usize::try_from(p.byte())
            .unwrap_or(usize::MAX)
            .min(self.bytes.len());
        while matches!(self.bytes.get(b), Some(b'\n' | b'\r')) {
            b += 1;
        }
        1 + self.line_starts.partition_point(|&s| s <= b)
    }
}

fn map_csv_error(path: &Path, src: &Source, e: csv::Error) -> Error {
    let line = src.line_of(e.position());
    match e.into_kind() {
        csv::ErrorKind::Io(source) => Error::Io {
            path: path.to_path_buf(),
            source,
        },
        csv::ErrorKind::Utf8 { err, .. } => {
            csv_error(path, line, err.field() + 1, "not valid UTF-8")
        }
        other => csv_error(path, line, 0, format!("{other:?}")),
    }
}

/// Reads the header row: trimmed names (a leading byte-order mark removed).
fn read_header(path: &Path) -> Result<(Vec<String>, usize)> {
    let src = Source::read(path)?;
    header_of(path, &src, &mut src.reader())
}

fn header_of(
    path: &Path,
    src: &Source,
    rdr: &mut csv::Reader<&[u8]>,
) -> Result<(Vec<String>, usize)> {
    let mut record = csv::StringRecord::new();
    let got = rdr
        .read_record(&mut record)
        .map_err(|e| map_csv_error(path, src, e))?;
    if !got {
        return Err(csv_error(path, 1, 0, "the file is empty (no header row)"));
    }
    let line = src.line_of(record.position());
    let names: Vec<String> = record
        .iter()
        .map(|h| h.trim_start_matches('\u{feff}').trim().to_string())
        .collect();
    let mut seen: HashMap<&str, usize> = HashMap::new();
    for (j, n) in names.iter().enumerate() {
        if n.is_empty() {
            continue;
        }
        if let Some(i) = seen.insert(n, j) {
            return Err(csv_error(
                path,
                line,
                j + 1,
                format!(
                    "column `{}` appears twice (also column {})",
                    fragment(n),
                    i + 1
                ),
            ));
        }
    }
    Ok((names, line))
}

/// Index of the time column.
fn find_time(path: &Path, header: &[String], line: usize, name: Option<&str>) -> Result<usize> {
    let found = match name {
        Some(n) => header.iter().position(|h| h == n),
        None => header.iter().position(|h| TIME_NAMES.contains(&h.as_str())),
    };
    found.ok_or_else(|| {
        let wanted = match name {
            Some(n) => format!("no time column `{n}` (named in the manifest)"),
            None => format!("no time column (one of {})", list(TIME_NAMES)),
        };
        csv_error(
            path,
            line,
            0,
            format!("{wanted}; columns found: {}", list(&nonempty(header))),
        )
    })
}

fn nonempty(header: &[String]) -> Vec<&str> {
    header
        .iter()
        .map(String::as_str)
        .filter(|h| !h.is_empty())
        .collect()
}

/// All columns but time, time stamps and unnamed ones: (index, name).
fn default_values(header: &[String], time: usize) -> Vec<(usize, &str)> {
    header
        .iter()
        .enumerate()
        .filter(|&(j, h)| j != time && !h.is_empty() && !STAMP_NAMES.contains(&h.as_str()))
        .map(|(j, h)| (j, h.as_str()))
        .collect()
}

/// Index of the column for value `name`: exact, or an underscore-padded
/// header whose bare name is `name`.
fn find_value(header: &[String], name: &str) -> Option<usize> {
    header.iter().position(|h| h == name).or_else(|| {
        header
            .iter()
            .position(|h| h.starts_with('_') && h.trim_matches('_') == name)
    })
}

fn read_table(path: &Path, sel: &Selection<'_>) -> Result<Table> {
    let src = Source::read(path)?;
    let mut rdr = src.reader();
    let (header, header_line) = header_of(path, &src, &mut rdr)?;
    let time = find_time(path, &header, header_line, sel.time)?;
    let (names, columns): (Vec<String>, Vec<usize>) = match sel.values {
        None => default_values(&header, time)
            .into_iter()
            .map(|(j, n)| (n.to_string(), j))
            .unzip(),
        Some(wanted) => {
            let mut columns = Vec::with_capacity(wanted.len());
            for n in wanted {
                match find_value(&header, n) {
                    Some(j) if j == time => {
                        return Err(csv_error(
                            path,
                            header_line,
                            j + 1,
                            format!("value `{n}` is the time column"),
                        ))
                    }
                    Some(j) => columns.push(j),
                    None => {
                        let from = sel
                            .source
                            .map(|m| format!(" (named in the values of {})", m.display()))
                            .unwrap_or_default();
                        return Err(csv_error(
                            path,
                            header_line,
                            0,
                            format!(
                                "no value column `{n}`{from}; columns found: {}",
                                list(&nonempty(&header))
                            ),
                        ));
                    }
                }
            }
            (wanted.to_vec(), columns)
        }
    };
    if names.is_empty() {
        return Err(csv_error(
            path,
            header_line,
            0,
            format!(
                "no value columns besides time; columns found: {}",
                list(&nonempty(&header))
            ),
        ));
    }

    let mut times = Vec::new();
    let mut values = Vec::new();
    let mut record = csv::StringRecord::new();
    let mut last_line = header_line;
    loop {
        match rdr.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(map_csv_error(path, &src, e)),
        }
        let line = src.line_of(record.position());
        last_line = line;
        if record.len() != header.len() {
            let column = record.len().min(header.len()) + 1;
            return Err(csv_error(
                path,
                line,
                column,
                format!("{} fields, the header has {}", record.len(), header.len()),
            ));
        }
        let cell = |j: usize| -> Result<f64> {
            let text = &record[j];
            if text.is_empty() {
                return Err(csv_error(
                    path,
                    line,
                    j + 1,
                    format!("empty cell in column `{}`", fragment(&header[j])),
                ));
            }
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(csv_error(
                    path,
                    line,
                    j + 1,
                    format!(
                        "`{}` in column `{}` is not a finite number",
                        fragment(text),
                        fragment(&header[j])
                    ),
                )),
                Err(_) => Err(csv_error(
                    path,
                    line,
                    j + 1,
                    format!(
                        "`{}` in column `{}` is not a number",
                        fragment(text),
                        fragment(&header[j])
                    ),
                )),
            }
        };
        let t = cell(time)?;
        if let Some(&prev) = times.last() {
            if t <= prev {
                return Err(csv_error(
                    path,
                    line,
                    time + 1,
                    format!(
                        "time does not increase: {} after {} in column `{}`",
                        &record[time], prev, header[time]
                    ),
                ));
            }
        }
        times.push(t);
        for &j in &columns {
            values.push(cell(j)?);
        }
    }
    if times.len() < 2 {
        return Err(csv_error(
            path,
            last_line,
            0,
            format!("{} data rows; a demo needs at least 2", times.len()),
        ));
    }
    let phase =
        phase_of(&times).map_err(|e| csv_error(path, last_line, time + 1, e.to_string()))?;
    Ok(Table {
        names,
        phase,
        values,
    })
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
