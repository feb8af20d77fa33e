//! A best-effort pre-scan of the URDF text, before `urdf-rs` parses it, so that
//! errors name the element: `urdf-rs` reports an unknown joint type or a bad number
//! without saying in which joint or link it is, and it silently drops tokens that do
//! not parse inside `xyz="…"` lists and accepts `nan`.
//!
//! The scanner only understands tags and attributes (comments, processing
//! instructions, CDATA and DOCTYPE are skipped). When the text confuses it, it gives
//! up quietly and leaves the diagnosis to `urdf-rs`.

/// One problem found, with enough context for [`super::RobotError`].
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum ScanProblem {
    /// A joint with a `type` that is not a URDF joint type.
    UnknownJointType { joint: String, kind: String },
    /// A numeric attribute that does not parse, has the wrong count, or is not finite.
    BadNumber { element: String, problem: String },
    /// A structural problem found in the text (e.g. a revolute joint with no `<limit>`).
    Invalid { element: String, problem: String },
}

struct Tag<'a> {
    name: &'a str,
    attrs: Vec<(&'a str, &'a str)>,
    closing: bool,
    self_closing: bool,
    line: usize,
}

/// Attributes holding one number.
const SCALAR_ATTRS: &[&str] = &[
    "lower",
    "upper",
    "effort",
    "velocity",
    "value",
    "ixx",
    "ixy",
    "ixz",
    "iyy",
    "iyz",
    "izz",
    "radius",
    "length",
    "damping",
    "friction",
    "multiplier",
    "offset",
    "soft_lower_limit",
    "soft_upper_limit",
    "k_position",
    "k_velocity",
    "rising",
    "falling",
];

/// Attributes holding a vector, with their length.
const VECTOR_ATTRS: &[(&str, usize)] = &[
    ("xyz", 3),
    ("rpy", 3),
    ("size", 3),
    ("scale", 3),
    ("rgba", 4),
];

/// Joint types `urdf-rs` 0.9 accepts (URDF's six plus urdf-rs's `spherical`).
const JOINT_TYPES: &[&str] = &[
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

fn tags(text: &str) -> Option<Vec<Tag<'_>>> {
    let b = text.as_bytes();
    let mut i = 0;
    let mut out = Vec::new();
    let mut line = 1;
    let mut line_at = 0;
    let skip_to = |from: usize, pat: &str| text[from..].find(pat).map(|k| from + k + pat.len());
    while let Some(k) = text[i..].find('<') {
        let start = i + k;
        line += text[line_at..start].bytes().filter(|&c| c == b'\n').count();
        line_at = start;
        let rest = &text[start..];
        if rest.starts_with("<!--") {
            i = skip_to(start, "-->")?;
            continue;
        }
        if rest.starts_with("<![CDATA[") {
            i = skip_to(start, "]]>")?;
            continue;
        }
        if rest.starts_with("<?") {
            i = skip_to(start, "?>")?;
            continue;
        }
        if rest.starts_with("<!") {
            i = skip_to(start, ">")?;
            continue;
        }
        let mut j = start + 1;
        let closing = b.get(j) == Some(&b'/');
        if closing {
            j += 1;
        }
        let name_start = j;
        while j < b.len() && !b[j].is_ascii_whitespace() && b[j] != b'>' && b[j] != b'/' {
            j += 1;
        }
        let name = &text[name_start..j];
        if name.is_empty() {
            return None;
        }
        let mut attrs = Vec::new();
        let mut self_closing = false;
        loop {
            while j < b.len() && b[j].is_ascii_whitespace() {
                j += 1;
            }
            match b.get(j)? {
                b'>' => {
                    j += 1;
                    break;
                }
                b'/' => {
                    if b.get(j + 1) != Some(&b'>') {
                        return None;
                    }
                    self_closing = true;
                    j += 2;
                    break;
                }
                _ => {}
            }
            let an = j;
            while j < b.len() && b[j] != b'=' && !b[j].is_ascii_whitespace() && b[j] != b'>' {
                j += 1;
            }
            let attr = &text[an..j];
            while j < b.len() && b[j].is_ascii_whitespace() {
                j += 1;
            }
            if b.get(j) != Some(&b'=') {
                return None;
            }
            j += 1;
            while j < b.len() && b[j].is_ascii_whitespace() {
                j += 1;
            }
            let quote = *b.get(j)?;
            if quote != b'"' && quote != b'\'' {
                return None;
            }
            let vs = j + 1;
            let ve = vs + text[vs..].find(quote as char)?;
            attrs.push((attr, &text[vs..ve]));
            j = ve + 1;
        }
        out.push(Tag {
            name,
            attrs,
            closing,
            self_closing,
            line,
        });
        i = j;
    }
    Some(out)
}

fn check_number(token: &str) -> Result<f64, String> {
    match token.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("`{token}` is not finite ({v})")),
        Err(_) if token.contains("${") || token.contains("$(") => Err(format!(
            "`{token}` is an unexpanded xacro expression (run xacro first)"
        )),
        Err(_) => Err(format!("`{token}` is not a number")),
    }
}

fn check_attr(attr: &str, value: &str) -> Option<String> {
    if SCALAR_ATTRS.contains(&attr) {
        return check_number(value.trim())
            .err()
            .map(|e| format!("attribute {attr}=\"{value}\": {e}"));
    }
    if let Some((_, n)) = VECTOR_ATTRS.iter().find(|(a, _)| *a == attr) {
        let tokens: Vec<&str> = value.split_whitespace().collect();
        for t in &tokens {
            if let Err(e) = check_number(t) {
                return Some(format!("attribute {attr}=\"{value}\": {e}"));
            }
        }
        if tokens.len() != *n {
            return Some(format!(
                "attribute {attr}=\"{value}\": expected {n} numbers, found {}",
                tokens.len()
            ));
        }
    }
    None
}

/// Scan `text` for problems `urdf-rs` would report without naming the element.
/// Returns the first one found, or `None` (also when the scanner gives up).
pub(crate) fn scan(text: &str) -> Option<ScanProblem> {
    let tags = tags(text)?;
    // Stack of open elements: (tag name, its `name` attribute).
    let mut stack: Vec<(&str, Option<&str>)> = Vec::new();
    let mut joint: Option<OpenJoint> = None;
    for tag in &tags {
        if tag.closing {
            if let Some(pos) = stack.iter().rposition(|(n, _)| *n == tag.name) {
                stack.truncate(pos);
            }
            if tag.name == "joint" && stack.iter().all(|(n, _)| *n != "joint") {
                if let Some(p) = finish_joint(joint.take()) {
                    return Some(p);
                }
            }
            continue;
        }
        let name_attr = tag
            .attrs
            .iter()
            .find(|(a, _)| *a == "name")
            .map(|(_, v)| *v);
        // Only top-level joints (children of <robot>) are URDF joints; a
        // <joint name=…> inside <transmission> or <mimic joint=…> is a reference.
        let top_level = stack.len() == 1 && stack[0].0 == "robot";
        if tag.name == "joint" && top_level {
            let jname = name_attr.unwrap_or("").to_string();
            let kind = tag
                .attrs
                .iter()
                .find(|(a, _)| *a == "type")
                .map(|(_, v)| v.to_string())
                .unwrap_or_default();
            if !JOINT_TYPES.contains(&kind.as_str()) {
                return Some(ScanProblem::UnknownJointType { joint: jname, kind });
            }
            joint = Some(OpenJoint {
                name: jname,
                kind,
                line: tag.line,
                ..OpenJoint::default()
            });
        }
        if let (Some(j), true) = (joint.as_mut(), stack.len() == 2) {
            match tag.name {
                "parent" => j.parent = true,
                "child" => j.child = true,
                _ => {}
            }
        }
        if tag.name == "limit" {
            if let Some(j) = joint.as_mut() {
                j.limit = true;
                if !tag.attrs.iter().any(|(a, _)| *a == "velocity") {
                    return Some(ScanProblem::Invalid {
                        element: format!("joint `{}` <limit> (line {})", j.name, tag.line),
                        problem: "the velocity attribute is required".into(),
                    });
                }
            }
        }
        let in_urdf_element = stack
            .iter()
            .any(|(n, _)| matches!(*n, "link" | "joint" | "material"))
            || (top_level && matches!(tag.name, "link" | "joint" | "material"));
        if in_urdf_element
            && !stack
                .iter()
                .any(|(n, _)| *n == "gazebo" || *n == "transmission")
        {
            for (attr, value) in &tag.attrs {
                if let Some(problem) = check_attr(attr, value) {
                    let owner = stack
                        .iter()
                        .chain(std::iter::once(&(tag.name, name_attr)))
                        .rev()
                        .find(|(n, _)| matches!(*n, "link" | "joint" | "material"))
                        .map(|(n, nm)| format!("{n} `{}`", nm.unwrap_or("?")))
                        .unwrap_or_else(|| "robot".into());
                    return Some(ScanProblem::BadNumber {
                        element: format!("{owner} <{}> (line {})", tag.name, tag.line),
                        problem,
                    });
                }
            }
        }
        if tag.self_closing {
            if tag.name == "joint" && top_level {
                if let Some(p) = finish_joint(joint.take()) {
                    return Some(p);
                }
            }
        } else {
            stack.push((tag.name, name_attr));
        }
    }
    None
}

/// The top-level joint being read.
#[derive(Default)]
struct OpenJoint {
    name: String,
    kind: String,
    line: usize,
    limit: bool,
    parent: bool,
    child: bool,
}

fn finish_joint(joint: Option<OpenJoint>) -> Option<ScanProblem> {
    let OpenJoint {
        name,
        kind,
        line,
        limit,
        parent,
        child,
    } = joint?;
    for (present, what) in [(parent, "parent"), (child, "child")] {
        if !present {
            return Some(ScanProblem::Invalid {
                element: format!("joint `{name}` (line {line})"),
                problem: format!("no <{what} link=\"…\"/> element"),
            });
        }
    }
    if (kind == "revolute" || kind == "prismatic") && !limit {
        return Some(ScanProblem::Invalid {
            element: format!("joint `{name}` (line {line})"),
            problem: format!("a {kind} joint needs a <limit lower upper effort velocity> element"),
        });
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_unknown_type_and_bad_numbers() {
        let t = r#"<robot name="r"><!-- <joint name="c" type="bogus"/> -->
            <link name="a"/><joint name="j" type="hinge"><parent link="a"/></joint></robot>"#;
        assert_eq!(
            scan(t),
            Some(ScanProblem::UnknownJointType {
                joint: "j".into(),
                kind: "hinge".into()
            })
        );
        let t = "<robot name=\"r\">\n<link name=\"a\"><inertial><mass value=\"1,5\"/></inertial></link></robot>";
        match scan(t) {
            Some(ScanProblem::BadNumber { element, .. }) => {
                assert_eq!(element, "link `a` <mass> (line 2)")
            }
            other => panic!("{other:?}"),
        }
        let t = r#"<robot name="r"><joint name="j" type="fixed"><origin xyz="0 nan 0"/></joint></robot>"#;
        assert!(matches!(scan(t), Some(ScanProblem::BadNumber { .. })));
        let t =
            r#"<robot name="r"><joint name="j" type="fixed"><parent link="a"/></joint></robot>"#;
        assert!(matches!(scan(t), Some(ScanProblem::Invalid { .. })));
        let t = r#"<robot name="r"><joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#;
        assert_eq!(scan(t), None);
        let t = r#"<robot name="r"><joint name="j" type="fixed"><origin xyz="0 nan 0"/></joint></robot>"#;
        assert!(matches!(scan(t), Some(ScanProblem::BadNumber { .. })));
        let t = r#"<robot name="r"><joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>"#;
        assert!(matches!(scan(t), Some(ScanProblem::Invalid { .. })));
        let t =
            r#"<robot name="r"><transmission name="t"><joint name="j"/></transmission></robot>"#;
        assert_eq!(scan(t), None);
    }
}
