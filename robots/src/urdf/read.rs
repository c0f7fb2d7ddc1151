//! Reading a URDF document as hostile input: a size limit, a streaming
//! screen (well-formed XML, no DTD and so no entity expansion, a nesting
//! limit, no xacro macros) that also notes where each link and joint
//! stands, then `urdf-rs` for the structure and a check of every number,
//! name and link the arm depends on.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

use crate::error::{Error, Result};

/// The largest URDF read (bytes). Real arm descriptions are tens of
/// kilobytes (Baxter's, with both arms, head and grippers, is 52 kB);
/// meshes live in files of their own.
pub const MAX_URDF_BYTES: u64 = 8 * 1024 * 1024;

/// Deepest element nesting accepted (a URDF nests about five deep).
const MAX_DEPTH: usize = 64;

/// Most elements accepted (Baxter's file has about 700).
const MAX_ELEMENTS: usize = 200_000;

/// A parsed and checked URDF document.
#[derive(Debug)]
pub(crate) struct Document {
    /// What errors call the file (its path, or a built-in's name).
    pub(crate) file: String,
    pub(crate) robot: urdf_rs::Robot,
    /// 1-based line of each `<joint>` and `<link>` by name.
    joint_lines: HashMap<String, usize>,
    link_lines: HashMap<String, usize>,
    /// Joints that have a `<limit>` element.
    with_limit: HashSet<String>,
    /// Joint index by name.
    pub(crate) joint_index: HashMap<String, usize>,
    /// The joint whose child each link is.
    pub(crate) parent_joint: HashMap<String, usize>,
    /// The joints whose parent each link is, in file order.
    pub(crate) child_joints: HashMap<String, Vec<usize>>,
    /// The one link that is no joint's child.
    pub(crate) root: String,
}

impl Document {
    /// Reads and checks the URDF file at `path`.
    pub(crate) fn read_file(path: &Path) -> Result<Document> {
        let file = path.display().to_string();
        let io = |e: std::io::Error| Error::Urdf {
            file: file.clone(),
            line: None,
            element: "file".into(),
            reason: format!("cannot read: {e}"),
        };
        // A device or a pipe is refused unopened, a file larger than the
        // limit unread (also one still growing).
        let bytes =
            cnmp_core::read_capped(path, MAX_URDF_BYTES, "URDF arm description").map_err(|e| {
                match e {
                    cnmp_core::Error::Io { source, .. } => io(source),
                    e => Error::Core(e),
                }
            })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            let line = e.as_bytes()[..at].iter().filter(|b| **b == b'\n').count() + 1;
            Error::Urdf {
                file: file.clone(),
                line: Some(line),
                element: "file".into(),
                reason: "not UTF-8 text".into(),
            }
        })?;
        Document::parse(&text, &file)
    }

    /// Parses and checks URDF `text`; `file` names it in errors.
    pub(crate) fn parse(text: &str, file: &str) -> Result<Document> {
        if text.len() as u64 > MAX_URDF_BYTES {
            return Err(Error::Urdf {
                file: file.into(),
                line: None,
                element: "file".into(),
                reason: format!(
                    "larger than {} MiB: not a URDF arm description",
                    MAX_URDF_BYTES / (1024 * 1024)
                ),
            });
        }
        let screen = screen(text, file)?;
        let robot = urdf_rs::read_from_string(text).map_err(|e| Error::Urdf {
            file: file.into(),
            line: None,
            element: "robot".into(),
            reason: one_line(&e.to_string()),
        })?;
        let mut doc = Document {
            file: file.into(),
            robot,
            joint_lines: screen.joint_lines,
            link_lines: screen.link_lines,
            with_limit: screen.with_limit,
            joint_index: HashMap::new(),
            parent_joint: HashMap::new(),
            child_joints: HashMap::new(),
            root: String::new(),
        };
        doc.check()?;
        Ok(doc)
    }

    /// An error about joint `name`.
    pub(crate) fn joint_error(&self, name: &str, reason: impl Into<String>) -> Error {
        self.error_at(
            self.joint_lines.get(name),
            format!("joint `{name}`"),
            reason,
        )
    }

    /// An error about link `name`.
    pub(crate) fn link_error(&self, name: &str, reason: impl Into<String>) -> Error {
        self.error_at(self.link_lines.get(name), format!("link `{name}`"), reason)
    }

    /// An error about the document as a whole.
    pub(crate) fn robot_error(&self, reason: impl Into<String>) -> Error {
        self.error_at(None, "robot".into(), reason)
    }

    /// An error about `element`, written at `line` of the file if known.
    fn error_at(&self, line: Option<&usize>, element: String, reason: impl Into<String>) -> Error {
        Error::Urdf {
            file: self.file.clone(),
            line: line.copied(),
            element,
            reason: reason.into(),
        }
    }

    /// Whether joint `name` has a `<limit>` element.
    pub(crate) fn has_limit(&self, name: &str) -> bool {
        self.with_limit.contains(name)
    }

    fn check(&mut self) -> Result<()> {
        let robot = &self.robot;
        if robot.links.is_empty() {
            return Err(self.robot_error("no <link>"));
        }
        let mut links = HashSet::new();
        for l in &robot.links {
            if l.name.is_empty() {
                return Err(self.robot_error("a <link> without a name"));
            }
            if !links.insert(l.name.as_str()) {
                return Err(self.link_error(&l.name, "defined twice"));
            }
        }
        let mut joint_index = HashMap::new();
        for (i, j) in robot.joints.iter().enumerate() {
            if j.name.is_empty() {
                return Err(self.robot_error("a <joint> without a name"));
            }
            if joint_index.insert(j.name.clone(), i).is_some() {
                return Err(self.joint_error(&j.name, "defined twice"));
            }
        }
        let mut parent_joint: HashMap<String, usize> = HashMap::new();
        let mut child_joints: HashMap<String, Vec<usize>> = HashMap::new();
        for (i, j) in robot.joints.iter().enumerate() {
            for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
                if !links.contains(link.as_str()) {
                    return Err(
                        self.joint_error(&j.name, format!("{role} link `{link}` is not defined"))
                    );
                }
            }
            if j.parent.link == j.child.link {
                return Err(self.joint_error(
                    &j.name,
                    format!("link `{}` is its own parent (a loop)", j.child.link),
                ));
            }
            if let Some(&other) = parent_joint.get(&j.child.link) {
                return Err(self.joint_error(
                    &j.name,
                    format!(
                        "link `{}` is already the child of joint `{}`: a link has one parent joint (a loop or a second parent)",
                        j.child.link, robot.joints[other].name
                    ),
                ));
            }
            parent_joint.insert(j.child.link.clone(), i);
            child_joints
                .entry(j.parent.link.clone())
                .or_default()
                .push(i);
            self.check_numbers(j)?;
        }
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|l| !parent_joint.contains_key(*l))
            .collect();
        let root = match roots.as_slice() {
            [one] => one.to_string(),
            [] => {
                return Err(
                    self.robot_error("every link is some joint's child: the joints form a loop")
                )
            }
            many => {
                return Err(self.robot_error(format!(
                    "{} links are no joint's child, a URDF has one root: {}",
                    many.len(),
                    list(many.iter().copied())
                )))
            }
        };
        // With one parent per link and one root, a link the root does not
        // reach sits on a loop.
        let mut seen = HashSet::new();
        let mut stack = vec![root.clone()];
        while let Some(l) = stack.pop() {
            if !seen.insert(l.clone()) {
                continue;
            }
            for &c in child_joints.get(&l).map(Vec::as_slice).unwrap_or(&[]) {
                stack.push(robot.joints[c].child.link.clone());
            }
        }
        if let Some(l) = robot.links.iter().find(|l| !seen.contains(&l.name)) {
            let name = l.name.clone();
            return Err(self.link_error(
                &name,
                format!("not reached from the root `{root}`: its joints form a loop"),
            ));
        }
        for j in &robot.joints {
            if let Some(m) = &j.mimic {
                match joint_index.get(&m.joint) {
                    None => {
                        return Err(self.joint_error(
                            &j.name,
                            format!("<mimic joint=\"{}\">: no such joint", m.joint),
                        ))
                    }
                    Some(&k) if robot.joints[k].mimic.is_some() || m.joint == j.name => {
                        return Err(self.joint_error(
                            &j.name,
                            format!(
                                "<mimic joint=\"{}\">: that joint mimics a joint itself",
                                m.joint
                            ),
                        ))
                    }
                    Some(_) => {}
                }
            }
        }
        self.joint_index = joint_index;
        self.parent_joint = parent_joint;
        self.child_joints = child_joints;
        self.root = root;
        Ok(())
    }

    fn check_numbers(&self, j: &urdf_rs::Joint) -> Result<()> {
        let finite = |what: &str, v: &[f64]| -> Result<()> {
            match v.iter().find(|x| !x.is_finite()) {
                Some(x) => {
                    Err(self.joint_error(&j.name, format!("{what} is {x}, not a finite number")))
                }
                None => Ok(()),
            }
        };
        finite("<origin xyz>", &j.origin.xyz[..])?;
        finite("<origin rpy>", &j.origin.rpy[..])?;
        let movable = matches!(
            j.joint_type,
            urdf_rs::JointType::Revolute
                | urdf_rs::JointType::Continuous
                | urdf_rs::JointType::Prismatic
        );
        if movable {
            finite("<axis xyz>", &j.axis.xyz[..])?;
            let a = &j.axis.xyz;
            let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            if norm < 1e-9 {
                return Err(self.joint_error(
                    &j.name,
                    format!("<axis xyz=\"{} {} {}\"> has zero length", a[0], a[1], a[2]),
                ));
            }
        }
        let l = &j.limit;
        finite("<limit lower>", &[l.lower])?;
        finite("<limit upper>", &[l.upper])?;
        finite("<limit velocity>", &[l.velocity])?;
        finite("<limit effort>", &[l.effort])?;
        if matches!(
            j.joint_type,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic
        ) {
            if !self.has_limit(&j.name) {
                return Err(self.joint_error(
                    &j.name,
                    "a revolute or prismatic joint needs <limit lower upper velocity>",
                ));
            }
            if l.lower > l.upper {
                return Err(self.joint_error(
                    &j.name,
                    format!(
                        "<limit lower=\"{}\"> is above upper=\"{}\"",
                        l.lower, l.upper
                    ),
                ));
            }
        }
        if let Some(m) = &j.mimic {
            finite("<mimic multiplier>", &[m.multiplier.unwrap_or(1.0)])?;
            finite("<mimic offset>", &[m.offset.unwrap_or(0.0)])?;
        }
        Ok(())
    }
}

/// What the streaming screen learns on the way.
struct Screen {
    joint_lines: HashMap<String, usize>,
    link_lines: HashMap<String, usize>,
    with_limit: HashSet<String>,
}

/// The 1-based line of byte `offset` in `text`.
fn line_at(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1
}

/// Lines of offsets that only grow, counted once.
struct Lines<'a> {
    text: &'a [u8],
    offset: usize,
    line: usize,
}

impl Lines<'_> {
    fn at(&mut self, offset: usize) -> usize {
        let end = offset.min(self.text.len());
        if end < self.offset {
            return line_at(std::str::from_utf8(self.text).unwrap_or(""), end);
        }
        self.line += self.text[self.offset..end]
            .iter()
            .filter(|b| **b == b'\n')
            .count();
        self.offset = end;
        self.line
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Up to twelve names, comma-separated, with a count of the rest.
pub(crate) fn list<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let all: Vec<&str> = names.collect();
    let shown: Vec<String> = all.iter().take(12).map(|n| format!("`{n}`")).collect();
    let more = all.len().saturating_sub(12);
    if more > 0 {
        format!("{} and {more} more", shown.join(", "))
    } else {
        shown.join(", ")
    }
}

fn name_of(e: &BytesStart<'_>) -> Option<String> {
    e.try_get_attribute("name")
        .ok()
        .flatten()
        .and_then(|a| a.unescape_value().ok().map(|v| v.into_owned()))
}

/// One pass over the XML without building it: refuses what would make the
/// tree builders of `urdf-rs` expensive or unsafe, and notes lines.
fn screen(text: &str, file: &str) -> Result<Screen> {
    let err = |offset: usize, element: &str, reason: String| Error::Urdf {
        file: file.into(),
        line: Some(line_at(text, offset)),
        element: element.into(),
        reason,
    };
    let mut reader = Reader::from_str(text);
    let mut depth = 0usize;
    let mut count = 0usize;
    let mut open: Vec<String> = Vec::new();
    let mut joint: Option<String> = None;
    let mut out = Screen {
        joint_lines: HashMap::new(),
        link_lines: HashMap::new(),
        with_limit: HashSet::new(),
    };
    let mut seen_robot = false;
    let mut lines = Lines {
        text: text.as_bytes(),
        offset: 0,
        line: 1,
    };
    loop {
        let at = reader.buffer_position() as usize;
        let ev = reader.read_event().map_err(|e| {
            err(
                reader.error_position() as usize,
                "XML",
                one_line(&e.to_string()),
            )
        })?;
        let (start, empty) = match &ev {
            Event::Start(s) => (Some(s), false),
            Event::Empty(s) => (Some(s), true),
            _ => (None, false),
        };
        if let Some(s) = start {
            count += 1;
            if count > MAX_ELEMENTS {
                return Err(err(at, "XML", format!("more than {MAX_ELEMENTS} elements")));
            }
            let tag = String::from_utf8_lossy(s.name().as_ref()).into_owned();
            if tag.starts_with("xacro:") {
                return Err(err(
                    at,
                    &format!("<{tag}>"),
                    "a xacro macro: expand the file with xacro first (`xacro robot.urdf.xacro > robot.urdf`)".into(),
                ));
            }
            if depth == 0 {
                if tag != "robot" || seen_robot {
                    return Err(err(
                        at,
                        &format!("<{tag}>"),
                        "the document's element must be one <robot>".into(),
                    ));
                }
                seen_robot = true;
            }
            let line = lines.at(at);
            for a in s.attributes() {
                let bad = match a {
                    Err(e) => Some(e.to_string()),
                    Ok(a) => a.unescape_value().err().map(|e| e.to_string()),
                };
                if let Some(reason) = bad {
                    return Err(err(at, &format!("<{tag}>"), one_line(&reason)));
                }
            }
            match (depth, tag.as_str()) {
                (1, "joint") => {
                    let name = name_of(s).unwrap_or_default();
                    out.joint_lines.entry(name.clone()).or_insert(line);
                    joint = Some(name);
                }
                (1, "link") => {
                    let name = name_of(s).unwrap_or_default();
                    out.link_lines.entry(name).or_insert(line);
                }
                (2, "limit") => {
                    if let (Some(j), Some("joint")) = (&joint, open.get(1).map(String::as_str)) {
                        out.with_limit.insert(j.clone());
                    }
                }
                _ => {}
            }
            if !empty {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Err(err(
                        at,
                        &format!("<{tag}>"),
                        format!("elements nested more than {MAX_DEPTH} deep"),
                    ));
                }
                open.push(tag);
            } else if depth == 1 && tag == "joint" {
                joint = None;
            }
            continue;
        }
        match ev {
            Event::End(_) => {
                depth = depth.saturating_sub(1);
                if open.pop().as_deref() == Some("joint") && depth == 1 {
                    joint = None;
                }
            }
            Event::DocType(_) => {
                return Err(err(
                    at,
                    "<!DOCTYPE>",
                    "document type declarations are refused (entity definitions can expand without bound)".into(),
                ))
            }
            Event::GeneralRef(r) => {
                let name = String::from_utf8_lossy(&r).into_owned();
                let predefined = matches!(name.as_str(), "lt" | "gt" | "amp" | "apos" | "quot")
                    || name.starts_with('#');
                if !predefined {
                    return Err(err(at, "XML", format!("entity `&{name};` is not defined")));
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if !seen_robot {
        return Err(Error::Urdf {
            file: file.into(),
            line: None,
            element: "robot".into(),
            reason: "no <robot> element".into(),
        });
    }
    if depth != 0 {
        return Err(err(
            text.len(),
            "XML",
            format!("{depth} element(s) not closed at the end"),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO: &str = r#"<robot name="t">
  <link name="a"/>
  <link name="b"/>
  <joint name="j" type="revolute">
    <parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/>
  </joint>
</robot>"#;

    fn err(text: &str) -> String {
        Document::parse(text, "t.urdf").unwrap_err().to_string()
    }

    /// The fuzzer's find: an undefined entity whose name holds a newline
    /// (`&` ... `;` across lines) is named on one line, escaped.
    #[test]
    fn a_name_with_a_newline_stays_on_one_line() {
        let m = err("&\0\0\0\0\0\n\0\0;");
        assert!(m.starts_with("t.urdf:1: XML: entity `&"), "{m}");
        assert!(!m.contains('\n') && m.contains("\\n"), "{m}");
    }

    #[test]
    fn a_good_file_parses_with_lines() {
        let d = Document::parse(TWO, "t.urdf").unwrap();
        assert_eq!(d.root, "a");
        assert_eq!(d.joint_lines["j"], 4);
        assert!(d.has_limit("j"));
    }

    #[test]
    fn bad_files_are_one_line_errors_naming_file_and_element() {
        let cases = [
            (
                TWO.replace("0 0 1", "0 0 0"),
                "t.urdf:4: joint `j`: <axis xyz=\"0 0 0\"> has zero length",
            ),
            (
                TWO.replace("lower=\"-1\"", "lower=\"NaN\""),
                "t.urdf:4: joint `j`: <limit lower> is NaN",
            ),
            (
                TWO.replace("<child link=\"b\"/>", "<child link=\"c\"/>"),
                "t.urdf:4: joint `j`: child link `c` is not defined",
            ),
            (
                TWO.replace("<child link=\"b\"/>", "<child link=\"a\"/>"),
                "t.urdf:4: joint `j`: link `a` is its own parent",
            ),
            (
                TWO.replace(
                    "<robot name=\"t\">",
                    "<!DOCTYPE r [<!ENTITY a \"aaaa\">]><robot name=\"t\">",
                ),
                "t.urdf:1: <!DOCTYPE>: document type declarations are refused",
            ),
            (
                TWO.replace("name=\"t\"", "name=\"&lol;\""),
                "t.urdf:1: <robot>: at 1..4: unrecognized entity `lol`",
            ),
            (TWO.replace("</robot>", ""), "t.urdf:9: XML:"),
            (
                TWO.replace("<link name=\"b\"/>", "<link name=\"b\"/><link name=\"c\"/>"),
                "t.urdf: robot: 2 links are no joint's child",
            ),
            (
                TWO.replace(
                    "<limit lower=\"-1\" upper=\"1\" velocity=\"1\" effort=\"1\"/>",
                    "",
                ),
                "t.urdf:4: joint `j`: a revolute or prismatic joint needs <limit",
            ),
            (
                TWO.replace(
                    "<link name=\"a\"/>",
                    "<xacro:macro name=\"m\"/><link name=\"a\"/>",
                ),
                "t.urdf:2: <xacro:macro>: a xacro macro",
            ),
        ];
        for (text, want) in cases {
            let e = err(&text);
            assert!(e.starts_with(want), "{e}\n  wanted: {want}");
            assert!(!e.contains('\n'), "{e}");
        }
    }

    #[test]
    fn loops_are_found() {
        // a -> b -> c -> b: c is b's second parent.
        let text = r#"<robot name="t"><link name="a"/><link name="b"/><link name="c"/>
<joint name="j1" type="fixed"><parent link="a"/><child link="b"/></joint>
<joint name="j2" type="fixed"><parent link="b"/><child link="c"/></joint>
<joint name="j3" type="fixed"><parent link="c"/><child link="b"/></joint></robot>"#;
        let e = err(text);
        assert!(
            e.contains("t.urdf:4: joint `j3`: link `b` is already the child of joint `j1`"),
            "{e}"
        );
        // b <-> c with the root a beside them.
        let text = r#"<robot name="t"><link name="a"/><link name="b"/><link name="c"/>
<joint name="j2" type="fixed"><parent link="b"/><child link="c"/></joint>
<joint name="j3" type="fixed"><parent link="c"/><child link="b"/></joint></robot>"#;
        let e = err(text);
        assert!(e.contains("form a loop"), "{e}");
    }

    #[test]
    fn deep_nesting_and_many_elements_are_refused() {
        let deep = format!(
            "<robot name=\"t\">{}{}</robot>",
            "<a>".repeat(100),
            "</a>".repeat(100)
        );
        assert!(err(&deep).contains("nested more than 64 deep"));
        let many = format!(
            "<robot name=\"t\">{}</robot>",
            "<x/>".repeat(MAX_ELEMENTS + 1)
        );
        assert!(err(&many).contains("more than 200000 elements"));
    }

    #[test]
    fn a_file_above_the_size_limit_is_refused_before_parsing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.urdf");
        let f = std::fs::File::create(&path).unwrap();
        f.set_len(100 * 1024 * 1024).unwrap();
        let e = Document::read_file(&path).unwrap_err().to_string();
        assert!(
            e.contains("big.urdf: file: cannot read: 104857600 bytes, larger than the 8 MiB"),
            "{e}"
        );
    }
}
