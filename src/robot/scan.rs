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

/// The tags of `text` in order, with the line each starts on; comments, CDATA,
/// processing instructions and DOCTYPE are skipped. `None` when the text is not
/// tags the scanner understands (an unterminated construct, a bad attribute).
fn tags(text: &str) -> Option<Vec<Tag<'_>>> {
    let mut i = 0;
    let mut out = Vec::new();
    let mut line = 1;
    let mut line_at = 0;
    let skip_to = |from: usize, pat: &str| text[from..].find(pat).map(|k| from + k + pat.len());
    while let Some(k) = text[i..].find('<') {
        let start = i + k;
        line += text[line_at..start].bytes().filter(|&c| c == b'\n').count();
        line_at = start;
        if let Some(end) = markup_end(&text[start..]) {
            i = skip_to(start, end)?;
            continue;
        }
        let (tag, end) = parse_tag(text, start, line)?;
        out.push(tag);
        i = end;
    }
    Some(out)
}

/// The terminator of the comment, CDATA section, processing instruction or
/// DOCTYPE that `rest` starts with, or `None` if it starts with a tag.
fn markup_end(rest: &str) -> Option<&'static str> {
    [
        ("<!--", "-->"),
        ("<![CDATA[", "]]>"),
        ("<?", "?>"),
        ("<!", ">"),
    ]
    .into_iter()
    .find(|(open, _)| rest.starts_with(open))
    .map(|(_, end)| end)
}

/// The tag starting at `text[start] == '<'` (on line `line`) and the index just
/// after its `>`.
fn parse_tag(text: &str, start: usize, line: usize) -> Option<(Tag<'_>, usize)> {
    let b = text.as_bytes();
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
    let self_closing;
    loop {
        j = skip_space(b, j);
        match b.get(j)? {
            b'>' => {
                j += 1;
                self_closing = false;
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
        let (attr, end) = parse_attr(text, j)?;
        attrs.push(attr);
        j = end;
    }
    let tag = Tag {
        name,
        attrs,
        closing,
        self_closing,
        line,
    };
    Some((tag, j))
}

/// The attribute `name="value"` (or single-quoted) starting at `text[j]`, and the
/// index just after its closing quote.
fn parse_attr(text: &str, mut j: usize) -> Option<((&str, &str), usize)> {
    let b = text.as_bytes();
    let an = j;
    while j < b.len() && b[j] != b'=' && !b[j].is_ascii_whitespace() && b[j] != b'>' {
        j += 1;
    }
    let attr = &text[an..j];
    j = skip_space(b, j);
    if b.get(j) != Some(&b'=') {
        return None;
    }
    j = skip_space(b, j + 1);
    let quote = *b.get(j)?;
    if quote != b'"' && quote != b'\'' {
        return None;
    }
    let vs = j + 1;
    let ve = vs + text[vs..].find(quote as char)?;
    Some(((attr, &text[vs..ve]), ve + 1))
}

/// The first index from `j` that is not ASCII whitespace (or `b.len()`).
fn skip_space(b: &[u8], mut j: usize) -> usize {
    while j < b.len() && b[j].is_ascii_whitespace() {
        j += 1;
    }
    j
}

/// Parse one number token; not finite, an unexpanded xacro expression or not a
/// number is an error naming the token.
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

/// The problem with attribute `attr="value"` if it is one of [`SCALAR_ATTRS`] or
/// [`VECTOR_ATTRS`] and does not hold the right count of finite numbers.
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
    let mut scanner = Scanner::default();
    for tag in &tags {
        let problem = if tag.closing {
            scanner.close(tag)
        } else {
            scanner.open(tag)
        };
        if problem.is_some() {
            return problem;
        }
    }
    None
}

/// The state of [`scan`] between tags.
#[derive(Default)]
struct Scanner<'a> {
    /// Stack of open elements: (tag name, its `name` attribute).
    stack: Vec<(&'a str, Option<&'a str>)>,
    /// The top-level joint being read.
    joint: Option<OpenJoint>,
}

impl<'a> Scanner<'a> {
    /// A closing tag: pop up to its element; the end of a top-level joint is
    /// checked by [`finish_joint`].
    fn close(&mut self, tag: &Tag<'a>) -> Option<ScanProblem> {
        if let Some(pos) = self.stack.iter().rposition(|(n, _)| *n == tag.name) {
            self.stack.truncate(pos);
        }
        if tag.name == "joint" && self.stack.iter().all(|(n, _)| *n != "joint") {
            return finish_joint(self.joint.take());
        }
        None
    }

    /// An opening (or self-closing) tag: a top-level joint starts (its type
    /// checked), its `<parent>`, `<child>` and `<limit>` are noted, numeric
    /// attributes of URDF elements are checked, and the element is pushed.
    fn open(&mut self, tag: &Tag<'a>) -> Option<ScanProblem> {
        let name_attr = tag
            .attrs
            .iter()
            .find(|(a, _)| *a == "name")
            .map(|(_, v)| *v);
        // Only top-level joints (children of <robot>) are URDF joints; a
        // <joint name=…> inside <transmission> or <mimic joint=…> is a reference.
        let top_level = self.stack.len() == 1 && self.stack[0].0 == "robot";
        if tag.name == "joint" && top_level {
            match open_joint(tag, name_attr) {
                Ok(j) => self.joint = Some(j),
                Err(p) => return Some(p),
            }
        }
        if let (Some(j), true) = (self.joint.as_mut(), self.stack.len() == 2) {
            match tag.name {
                "parent" => j.parent = true,
                "child" => j.child = true,
                _ => {}
            }
        }
        if tag.name == "limit" {
            if let Some(j) = self.joint.as_mut() {
                j.limit = true;
                if !tag.attrs.iter().any(|(a, _)| *a == "velocity") {
                    return Some(ScanProblem::Invalid {
                        element: format!("joint `{}` <limit> (line {})", j.name, tag.line),
                        problem: "the velocity attribute is required".into(),
                    });
                }
            }
        }
        if let Some(p) = self.check_numbers(tag, name_attr, top_level) {
            return Some(p);
        }
        if tag.self_closing {
            if tag.name == "joint" && top_level {
                return finish_joint(self.joint.take());
            }
        } else {
            self.stack.push((tag.name, name_attr));
        }
        None
    }

    /// The first bad numeric attribute of `tag` (see [`check_attr`]) if it is in
    /// a `<link>`, `<joint>` or `<material>` (or is one at the top level) and not
    /// inside `<gazebo>` or `<transmission>`; the element names its owner.
    fn check_numbers(
        &self,
        tag: &Tag<'a>,
        name_attr: Option<&'a str>,
        top_level: bool,
    ) -> Option<ScanProblem> {
        let stack = &self.stack;
        let in_urdf_element = stack
            .iter()
            .any(|(n, _)| matches!(*n, "link" | "joint" | "material"))
            || (top_level && matches!(tag.name, "link" | "joint" | "material"));
        if !in_urdf_element
            || stack
                .iter()
                .any(|(n, _)| *n == "gazebo" || *n == "transmission")
        {
            return None;
        }
        let problem = tag
            .attrs
            .iter()
            .find_map(|(attr, value)| check_attr(attr, value))?;
        let owner = stack
            .iter()
            .chain(std::iter::once(&(tag.name, name_attr)))
            .rev()
            .find(|(n, _)| matches!(*n, "link" | "joint" | "material"))
            .map(|(n, nm)| format!("{n} `{}`", nm.unwrap_or("?")))
            .unwrap_or_else(|| "robot".into());
        Some(ScanProblem::BadNumber {
            element: format!("{owner} <{}> (line {})", tag.name, tag.line),
            problem,
        })
    }
}

/// A top-level `<joint>` starts: its `type` must be a URDF joint type.
fn open_joint(tag: &Tag<'_>, name_attr: Option<&str>) -> Result<OpenJoint, ScanProblem> {
    let jname = name_attr.unwrap_or("").to_string();
    let kind = tag
        .attrs
        .iter()
        .find(|(a, _)| *a == "type")
        .map(|(_, v)| v.to_string())
        .unwrap_or_default();
    if !JOINT_TYPES.contains(&kind.as_str()) {
        return Err(ScanProblem::UnknownJointType { joint: jname, kind });
    }
    Ok(OpenJoint {
        name: jname,
        kind,
        line: tag.line,
        ..OpenJoint::default()
    })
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

/// The end of a top-level joint: it needs `<parent>` and `<child>`, and a
/// revolute or prismatic joint a `<limit>`.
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
