//! The dataset manifest (`dataset.toml`): which files, columns, task
//! parameters and skills make the dataset.

use super::*;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct Manifest {
    time: Option<Spanned<String>>,
    values: Option<Spanned<Vec<String>>>,
    #[serde(default)]
    task_parameters: Vec<String>,
    /// Value columns that describe the world (env-state).
    world: Option<Spanned<Vec<String>>>,
    /// Levels of discrete value columns.
    levels: Option<Spanned<BTreeMap<String, Vec<f64>>>>,
    /// Orientation groups, each the value names of `x`, `y`, `z`, `w`.
    orientation: Option<Spanned<Vec<[String; 4]>>>,
    /// The folder demo files must lie in, relative to the manifest's
    /// folder (default: the manifest's folder itself).
    root: Option<Spanned<String>>,
    #[serde(default)]
    demo: Vec<ManifestDemo>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ManifestDemo {
    file: Spanned<String>,
    tp: Option<Spanned<Vec<f64>>>,
    skill: Option<String>,
    #[serde(default)]
    validation: bool,
}

pub(super) fn load_with_manifest(
    dir: &Path,
    manifest_path: &Path,
    options: LoadConfig,
) -> Result<Dataset> {
    let bytes = cnmp_core::read_capped(manifest_path, cnmp_core::MAX_DATA_BYTES, "manifest")?;
    let text = String::from_utf8(bytes).map_err(|_| Error::Manifest {
        path: manifest_path.to_path_buf(),
        reason: "not UTF-8 text".into(),
    })?;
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
    let base_real = std::fs::canonicalize(base).map_err(io_error(base))?;
    match std::fs::canonicalize(&root) {
        // A manifest may narrow where its demos lie, never widen it: a
        // `root` outside its own folder (`/`) would authorise itself.
        Ok(r)
            if manifest.root.is_some() && !options.allow_outside && !r.starts_with(&base_real) =>
        {
            let span = manifest.root.as_ref().map_or(0..0, |r| r.span());
            return Err(fail(
                span,
                format!(
                    "root `{}` lies outside the manifest's folder {} (a manifest cannot allow itself more; pass --allow-outside)",
                    fragment(manifest.root.as_ref().map_or(".", |r| r.get_ref().as_str())),
                    base_real.display()
                ),
            ));
        }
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
    let mut sources = Vec::with_capacity(manifest.demo.len());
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
                        "demo file `{}` lies outside {} (pass --allow-outside to read it)",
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
        sources.push(table.source);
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
            value_column(&data, name, |values| {
                format!("world dimension `{name}` is not a value column (values: {values})")
            })
            .map_err(|reason| fail(world.span(), reason))?;
        }
        data.world = world.get_ref().clone();
    }
    if let Some(levels) = &manifest.levels {
        for (name, l) in levels.get_ref() {
            value_column(&data, name, |values| {
                format!("levels for `{name}`, which is not a value column (values: {values})")
            })
            .map_err(|reason| fail(levels.span(), reason))?;
            if l.is_empty() || l.iter().any(|v| !v.is_finite()) {
                return Err(fail(
                    levels.span(),
                    format!("levels of `{name}` must be one or more finite numbers"),
                ));
            }
        }
        data.levels = levels.get_ref().clone();
    }
    // The manifest's groups, or else the recorder layout's quaternion.
    let groups = match &manifest.orientation {
        Some(o) => {
            let groups = data
                .orientation_columns(o.get_ref())
                .map_err(|e| fail(o.span(), e.to_string()))?;
            let as_groups: Vec<cnmp_core::OrientationGroup> = groups
                .iter()
                .map(|&columns| cnmp_core::OrientationGroup {
                    columns,
                    reference: cnmp_core::Quat::IDENTITY.xyzw(),
                    path: Vec::new(),
                })
                .collect();
            cnmp_core::Chart::new(data.d_y(), &as_groups)
                .map_err(|e| fail(o.span(), e.to_string()))?;
            groups
        }
        None => crate::recorder_orientation(&data.value_names)
            .into_iter()
            .collect(),
    };
    apply_orientations(&mut data, groups, &sources)?;
    Ok(data)
}

/// `Ok` when `name` is a value column of `data`, else the reason `message`
/// words from the list of the value columns.
fn value_column(
    data: &Dataset,
    name: &str,
    message: impl FnOnce(&str) -> String,
) -> std::result::Result<(), String> {
    if data.value_names.iter().any(|v| v == name) {
        Ok(())
    } else {
        Err(message(&list(&data.value_names)))
    }
}

/// Names must be non-empty and distinct.
pub(super) fn check_names(names: &[String], what: &str) -> std::result::Result<(), String> {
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
