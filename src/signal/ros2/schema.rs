//! ROS 2 message definitions (`ros2msg` schemas, as rosbag2 stores them in an
//! MCAP schema record), read into the same [`MsgDefs`] as ROS 1 definitions.
//!
//! The text has the ROS 1 layout — the root type's fields, then for every type
//! it uses a section `MSG: pkg/Type` after a line of `=` signs — and the field
//! syntax of ROS 2 `.msg` files, which differs from ROS 1 in:
//! - type names with the interface kind, `pkg/msg/Type` (read as `pkg/Type`);
//! - bounded strings and sequences, `string<=N`, `T[<=N]` (serialised as their
//!   unbounded forms);
//! - default values after the field name (`float64 x 0.5`), which carry no bytes,
//!   and constants `TYPE NAME=VALUE` as in ROS 1;
//! - `byte` and `char` as unsigned octets;
//! - time as `builtin_interfaces/Time` {int32 sec, uint32 nanosec} and
//!   `builtin_interfaces/Duration` {int32 sec, uint32 nanosec}, read here as one
//!   leaf in seconds (the [`Prim::Time`]/[`Prim::Duration`] of ROS 1), so that
//!   `header.stamp` names the same value in both.
//!
//! Each line is rewritten into its ROS 1 form (one output line per input line,
//! so parse errors keep their line numbers) and parsed by [`MsgDefs::parse`].
//!
//! [`Prim::Time`]: crate::signal::bag::msgdef::Prim::Time
//! [`Prim::Duration`]: crate::signal::bag::msgdef::Prim::Duration

use crate::signal::bag::msgdef::{DefinitionError, MsgDefs};

/// Why a `ros2msg` schema cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SchemaError {
    /// A field type this reader does not decode.
    #[error("line {line}: type `{ty}` is not supported")]
    Unsupported {
        /// 1-based line.
        line: usize,
        /// The type as written.
        ty: String,
    },
    /// The definition does not parse.
    #[error(transparent)]
    Definition(#[from] DefinitionError),
}

/// `pkg/msg/Type` → `pkg/Type` (other names unchanged).
pub fn short_type_name(name: &str) -> String {
    let parts: Vec<&str> = name.split('/').collect();
    match parts.as_slice() {
        [pkg, "msg", ty] => format!("{pkg}/{ty}"),
        _ => name.to_string(),
    }
}

/// Parse the `ros2msg` schema text of the type `name` (`pkg/msg/Type`).
pub fn parse(name: &str, text: &str) -> Result<MsgDefs, SchemaError> {
    let mut ros1 = String::with_capacity(text.len());
    for (i, line) in text.lines().enumerate() {
        ros1.push_str(&rewrite_line(line, i + 1)?);
        ros1.push('\n');
    }
    Ok(MsgDefs::parse(&short_type_name(name), &ros1)?)
}

/// One line in its ROS 1 form (see the module docs); blank for lines that
/// carry no bytes.
fn rewrite_line(line: &str, lno: usize) -> Result<String, SchemaError> {
    let code = line.trim();
    if code.len() >= 3 && code.chars().all(|c| c == '=') {
        return Ok(code.to_string());
    }
    if let Some(msg) = code.strip_prefix("MSG:") {
        return Ok(format!("MSG: {}", short_type_name(msg.trim())));
    }
    if code.is_empty() || code.starts_with('#') {
        return Ok(String::new());
    }
    let (ty, rest) = code.split_once(char::is_whitespace).unwrap_or((code, ""));
    let rest = rest.trim_start();
    let end = rest
        .find(|c: char| c.is_whitespace() || c == '=' || c == '#')
        .unwrap_or(rest.len());
    let (name, after) = rest.split_at(end);
    if after.trim_start().starts_with('=') {
        return Ok(String::new());
    }
    Ok(format!("{} {name}", rewrite_type(ty, lno)?)
        .trim()
        .to_string())
}

/// A field type in its ROS 1 form: bounds dropped, `pkg/msg/T` → `pkg/T`,
/// octets unsigned, builtin time types as `time`/`duration`.
fn rewrite_type(ty: &str, lno: usize) -> Result<String, SchemaError> {
    let (base, array) = match ty.find('[') {
        Some(i) => ty.split_at(i),
        None => (ty, ""),
    };
    let array = match array.strip_prefix("[<=").and_then(|r| r.strip_suffix(']')) {
        Some(n) if is_number(n) => "[]",
        _ => array,
    };
    let base = match base.split_once("<=") {
        Some((b, n)) if is_number(n) && (b == "string" || b == "wstring") => b,
        _ => base,
    };
    let base = match short_type_name(base).as_str() {
        "wstring" => {
            return Err(SchemaError::Unsupported {
                line: lno,
                ty: ty.to_string(),
            })
        }
        "byte" | "char" => "uint8".to_string(),
        "builtin_interfaces/Time" => "time".to_string(),
        "builtin_interfaces/Duration" => "duration".to_string(),
        other => other.to_string(),
    };
    Ok(format!("{base}{array}"))
}

fn is_number(s: &str) -> bool {
    !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::bag::msgdef::{Array, FieldType, Prim};

    #[test]
    fn reads_ros2_syntax() {
        let text = "# comment\nstd_msgs/Header header\nstring<=8 name \"a # b\"\n\
            float64[<=3] v [1.0, 2.0]\nint32 X = 4\nint32 Y=5\nbyte b\nuint8[4] q\n\
            ================================================================================\n\
            MSG: std_msgs/msg/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
            ================================================================================\n\
            MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
        let d = parse("acme/msg/Thing", text).unwrap();
        assert_eq!(d.root, "acme/Thing");
        let f = d.fields("acme/Thing").unwrap();
        let names: Vec<&str> = f.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["header", "name", "v", "b", "q"]);
        assert_eq!(f[1].ty, FieldType::Prim(Prim::Str));
        assert_eq!(f[2].array, Array::Var);
        assert_eq!(f[3].ty, FieldType::Prim(Prim::U8));
        assert_eq!(f[4].array, Array::Fixed(4));
        let h = d.fields("std_msgs/Header").unwrap();
        assert_eq!(h[0].ty, FieldType::Prim(Prim::Time));
    }

    #[test]
    fn refuses_wstring_and_bad_lines_with_their_line() {
        let e = parse("a/msg/B", "int32 a\nwstring w\n").unwrap_err();
        assert_eq!(e.to_string(), "line 2: type `wstring` is not supported");
        let e = parse("a/msg/B", "int32 a\nfloat64\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2"), "{e}");
        let e = parse("a/msg/B", "Missing m\n").unwrap_err().to_string();
        assert!(e.contains("a/Missing"), "{e}");
    }
}
