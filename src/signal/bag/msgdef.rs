//! ROS1 message definitions (the `.msg` text a bag stores in each connection
//! record) and a generic deserializer driven by them.
//!
//! The definition text is the root type's fields followed, for every type it
//! uses, by a section `MSG: pkg/Type` after a line of `=` signs (what
//! `gendeps --cat` produces and `rosbag record` stores). Field lines are
//! `TYPE NAME`, `TYPE[] NAME` or `TYPE[N] NAME`; constant lines (`TYPE NAME=VALUE`)
//! and comments (`#`) carry no bytes and are skipped. `Header` means
//! `std_msgs/Header`; a type without a package is looked up in the package of the
//! type that uses it.
//!
//! Serialisation (ROS1 wire format, little endian): primitives at their width,
//! `string` as a `u32` length and bytes, `time`/`duration` as two 32-bit words
//! (seconds, nanoseconds), variable arrays as a `u32` count then the elements,
//! fixed arrays as the elements alone, nested messages as their fields in order.

use std::collections::HashMap;

/// A primitive ROS field type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Prim {
    /// `bool` (one byte).
    Bool,
    /// `int8` (also the deprecated `byte`).
    I8,
    /// `uint8` (also the deprecated `char`).
    U8,
    /// `int16`.
    I16,
    /// `uint16`.
    U16,
    /// `int32`.
    I32,
    /// `uint32`.
    U32,
    /// `int64`.
    I64,
    /// `uint64`.
    U64,
    /// `float32`.
    F32,
    /// `float64`.
    F64,
    /// `string`.
    Str,
    /// `time`: unsigned seconds and nanoseconds.
    Time,
    /// `duration`: signed seconds and nanoseconds.
    Duration,
}

impl Prim {
    fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "bool" => Prim::Bool,
            "int8" | "byte" => Prim::I8,
            "uint8" | "char" => Prim::U8,
            "int16" => Prim::I16,
            "uint16" => Prim::U16,
            "int32" => Prim::I32,
            "uint32" => Prim::U32,
            "int64" => Prim::I64,
            "uint64" => Prim::U64,
            "float32" => Prim::F32,
            "float64" => Prim::F64,
            "string" => Prim::Str,
            "time" => Prim::Time,
            "duration" => Prim::Duration,
            _ => return None,
        })
    }

    /// Bytes on the ROS 1 wire (strings: the smallest, an empty one).
    pub(crate) fn min_size(self) -> usize {
        match self {
            Prim::Bool | Prim::I8 | Prim::U8 => 1,
            Prim::I16 | Prim::U16 => 2,
            Prim::I32 | Prim::U32 | Prim::F32 | Prim::Str => 4,
            Prim::I64 | Prim::U64 | Prim::F64 | Prim::Time | Prim::Duration => 8,
        }
    }
}

/// The type of one field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FieldType {
    /// A primitive.
    Prim(Prim),
    /// A nested message, by full name (`pkg/Type`).
    Msg(String),
}

/// Array-ness of a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Array {
    /// A single value.
    No,
    /// `T[]`: a `u32` count, then the elements.
    Var,
    /// `T[N]`: exactly `N` elements, no count.
    Fixed(usize),
}

/// One field of a message type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// Field name.
    pub name: String,
    /// Element type.
    pub ty: FieldType,
    /// Array-ness.
    pub array: Array,
}

/// A parsed definition: the root type and every type it uses.
#[derive(Debug, Clone)]
pub struct MsgDefs {
    /// Full name of the root type.
    pub root: String,
    types: HashMap<String, Vec<Field>>,
}

/// A decoded field's path (`wrench.force.x`), shared: a decoder may hand out
/// the same allocation for the same field of every message.
pub type FieldPath = std::sync::Arc<str>;

/// A decoded leaf value.
#[derive(Debug, Clone, PartialEq)]
pub enum Leaf {
    /// Any numeric field, `bool` (0/1), `time` and `duration` (seconds).
    Num(f64),
    /// A `string` field.
    Text(String),
}

/// Arrays longer than this are skipped over (images, point clouds), not flattened.
pub const MAX_FLATTENED_ARRAY: usize = 64;
/// Nesting depth beyond which a definition is refused (ROS types are shallow; a
/// cyclic definition would otherwise recurse forever).
pub(crate) const MAX_DEPTH: usize = 32;

fn package_of(full: &str) -> &str {
    full.split_once('/').map(|(p, _)| p).unwrap_or("")
}

fn resolve(name: &str, pkg: &str) -> FieldType {
    if let Some(p) = Prim::from_name(name) {
        return FieldType::Prim(p);
    }
    if name == "Header" {
        return FieldType::Msg("std_msgs/Header".into());
    }
    if name.contains('/') || pkg.is_empty() {
        FieldType::Msg(name.to_string())
    } else {
        FieldType::Msg(format!("{pkg}/{name}"))
    }
}

/// Why a message definition does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DefinitionError {
    /// A field line that is not `TYPE NAME`.
    #[error("`{0}`: expected `TYPE NAME`")]
    NotTypeName(String),
    /// An array type without `]`.
    #[error("`{0}`: unclosed array bracket")]
    UnclosedBracket(String),
    /// An array size that is not a number.
    #[error("`{ty}`: array size `{size}` is not a number")]
    ArraySize {
        /// The field type.
        ty: String,
        /// The size as written.
        size: String,
    },
    /// A malformed field declaration.
    #[error("`{0}`: not a valid field declaration")]
    InvalidField(String),
    /// A `===` separator not followed by `MSG: pkg/Type`.
    #[error("line {0}: expected `MSG: pkg/Type` after a `===` line")]
    MissingMsgLine(usize),
    /// A bad line, with its 1-based number.
    #[error("line {line}: {source}")]
    Line {
        /// 1-based line.
        line: usize,
        /// What is wrong with it.
        source: Box<DefinitionError>,
    },
    /// A field of a type the definition does not define.
    #[error("type `{ty}` of field `{owner}.{field}` is not defined in the definition")]
    UndefinedFieldType {
        /// The missing type.
        ty: String,
        /// The type holding the field.
        owner: String,
        /// The field.
        field: String,
    },
    /// The root type has no fields.
    #[error("no fields for root type `{0}`")]
    NoRootFields(String),
}

/// Why a message does not decode under its definition.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecodeError {
    /// Bytes after the end of the message.
    #[error("{left} bytes left over after the message (decoded {decoded} of {len})")]
    LeftOver {
        /// Bytes left.
        left: usize,
        /// Bytes decoded.
        decoded: usize,
        /// Message length.
        len: usize,
    },
    /// Types nested too deeply.
    #[error("type `{ty}` nests deeper than {max} levels", max = MAX_DEPTH)]
    TooDeep {
        /// The type.
        ty: String,
    },
    /// A type that is not defined.
    #[error("type `{0}` is not defined")]
    Undefined(String),
    /// An array longer than the bytes left.
    #[error(
        "offset {offset}: array `{path}` of {n} elements does not fit in the {left} bytes left"
    )]
    ArrayTooLong {
        /// Byte offset.
        offset: usize,
        /// Field path.
        path: String,
        /// Elements claimed.
        n: usize,
        /// Bytes left.
        left: usize,
    },
    /// A string that is not UTF-8.
    #[error("offset {offset}: string `{path}` is not UTF-8")]
    NotUtf8 {
        /// Byte offset.
        offset: usize,
        /// Field path.
        path: String,
    },
    /// The message ends early.
    #[error("offset {offset}: message ends after {len} bytes, {needed} more needed")]
    Truncated {
        /// Byte offset.
        offset: usize,
        /// Message length.
        len: usize,
        /// Bytes needed.
        needed: usize,
    },
}

fn parse_field(line: &str, pkg: &str) -> Result<Option<Field>, DefinitionError> {
    // A constant: `TYPE NAME=VALUE` (the value may itself contain `#`).
    let code = match line.split_once('#') {
        Some((c, _)) if !c.contains('=') => c,
        _ => line,
    };
    let code = code.trim();
    if code.is_empty() || code.contains('=') {
        return Ok(None);
    }
    let mut words = code.split_whitespace();
    let (Some(ty), Some(name), None) = (words.next(), words.next(), words.next()) else {
        return Err(DefinitionError::NotTypeName(code.to_string()));
    };
    let (base, array) = match ty.split_once('[') {
        None => (ty, Array::No),
        Some((base, rest)) => {
            let n = rest
                .strip_suffix(']')
                .ok_or_else(|| DefinitionError::UnclosedBracket(ty.to_string()))?;
            if n.is_empty() {
                (base, Array::Var)
            } else {
                let n: usize = n.parse().map_err(|_| DefinitionError::ArraySize {
                    ty: ty.to_string(),
                    size: n.to_string(),
                })?;
                (base, Array::Fixed(n))
            }
        }
    };
    let valid = |s: &str| {
        !s.is_empty()
            && s.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/')
    };
    if !valid(base) || !valid(name) || name.contains('/') {
        return Err(DefinitionError::InvalidField(code.to_string()));
    }
    Ok(Some(Field {
        name: name.to_string(),
        ty: resolve(base, pkg),
        array,
    }))
}

impl MsgDefs {
    /// Parse the definition text of type `root` (errors name the 1-based line).
    pub fn parse(root: &str, text: &str) -> Result<Self, DefinitionError> {
        let mut types: HashMap<String, Vec<Field>> = HashMap::new();
        let mut current = root.to_string();
        let mut fields = Vec::new();
        let mut expect_msg = false;
        for (i, raw) in text.lines().enumerate() {
            let line = raw.trim();
            let lno = i + 1;
            if line.len() >= 3 && line.chars().all(|c| c == '=') {
                types.insert(std::mem::take(&mut current), std::mem::take(&mut fields));
                expect_msg = true;
                continue;
            }
            if expect_msg {
                if line.is_empty() {
                    continue;
                }
                let name = line
                    .strip_prefix("MSG:")
                    .map(str::trim)
                    .filter(|n| !n.is_empty())
                    .ok_or(DefinitionError::MissingMsgLine(lno))?;
                current = name.to_string();
                expect_msg = false;
                continue;
            }
            let pkg = package_of(&current).to_string();
            if let Some(f) = parse_field(line, &pkg).map_err(|e| DefinitionError::Line {
                line: lno,
                source: Box::new(e),
            })? {
                fields.push(f);
            }
        }
        if !expect_msg {
            types.insert(current, fields);
        }
        let defs = Self {
            root: root.to_string(),
            types,
        };
        defs.check()?;
        Ok(defs)
    }

    fn check(&self) -> Result<(), DefinitionError> {
        for (ty, fields) in &self.types {
            for f in fields {
                if let FieldType::Msg(m) = &f.ty {
                    if !self.types.contains_key(m) {
                        return Err(DefinitionError::UndefinedFieldType {
                            ty: m.clone(),
                            owner: ty.clone(),
                            field: f.name.clone(),
                        });
                    }
                }
            }
        }
        if !self.types.contains_key(&self.root) {
            return Err(DefinitionError::NoRootFields(self.root.clone()));
        }
        Ok(())
    }

    /// Fields of a type, if defined.
    pub fn fields(&self, ty: &str) -> Option<&[Field]> {
        self.types.get(ty).map(Vec::as_slice)
    }

    /// Decode one serialised message into `(path, leaf)` pairs, paths dotted
    /// (`wrench.force.x`, arrays by index: `position.0`). For every array element
    /// under a top-level field there is also a path by the name in a `name`
    /// string array of the same index (`position.right_s0` for
    /// `sensor_msgs/JointState`). Errors give the byte offset in the message.
    pub fn decode(&self, data: &[u8]) -> Result<Vec<(FieldPath, Leaf)>, DecodeError> {
        let mut r = Reader { data, pos: 0 };
        let mut out = Vec::new();
        let mut path = String::new();
        self.decode_type(&self.root, &mut r, &mut path, &mut out, 0)?;
        if r.pos != data.len() {
            return Err(DecodeError::LeftOver {
                left: data.len() - r.pos,
                decoded: r.pos,
                len: data.len(),
            });
        }
        add_name_aliases(&mut out);
        Ok(out)
    }

    fn decode_type(
        &self,
        ty: &str,
        r: &mut Reader<'_>,
        path: &mut String,
        out: &mut Vec<(FieldPath, Leaf)>,
        depth: usize,
    ) -> Result<(), DecodeError> {
        if depth > MAX_DEPTH {
            return Err(DecodeError::TooDeep { ty: ty.to_string() });
        }
        let fields = self
            .types
            .get(ty)
            .ok_or_else(|| DecodeError::Undefined(ty.to_string()))?;
        for f in fields {
            let len = path.len();
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(&f.name);
            let count = match f.array {
                Array::No => None,
                Array::Fixed(n) => Some(n),
                Array::Var => Some(r.u32()? as usize),
            };
            match count {
                None => self.decode_value(&f.ty, r, path, out, depth, true)?,
                Some(n) => {
                    let min = match &f.ty {
                        FieldType::Prim(p) => p.min_size(),
                        FieldType::Msg(_) => 0,
                    };
                    if n.saturating_mul(min) > r.left() {
                        return Err(DecodeError::ArrayTooLong {
                            offset: r.pos,
                            path: path.clone(),
                            n,
                            left: r.left(),
                        });
                    }
                    let keep = n <= MAX_FLATTENED_ARRAY;
                    for k in 0..n {
                        let l2 = path.len();
                        path.push('.');
                        path.push_str(&k.to_string());
                        self.decode_value(&f.ty, r, path, out, depth, keep)?;
                        path.truncate(l2);
                    }
                }
            }
            path.truncate(len);
        }
        Ok(())
    }

    fn decode_value(
        &self,
        ty: &FieldType,
        r: &mut Reader<'_>,
        path: &mut String,
        out: &mut Vec<(FieldPath, Leaf)>,
        depth: usize,
        keep: bool,
    ) -> Result<(), DecodeError> {
        let leaf = match ty {
            FieldType::Msg(m) => {
                if keep {
                    return self.decode_type(m, r, path, out, depth + 1);
                }
                let mut sink = Vec::new();
                return self.decode_type(m, r, path, &mut sink, depth + 1);
            }
            FieldType::Prim(p) => match p {
                Prim::Bool | Prim::U8 => Leaf::Num(r.take(1)?[0] as f64),
                Prim::I8 => Leaf::Num(r.take(1)?[0] as i8 as f64),
                Prim::I16 => Leaf::Num(i16::from_le_bytes(r.array()?) as f64),
                Prim::U16 => Leaf::Num(u16::from_le_bytes(r.array()?) as f64),
                Prim::I32 => Leaf::Num(i32::from_le_bytes(r.array()?) as f64),
                Prim::U32 => Leaf::Num(r.u32()? as f64),
                Prim::I64 => Leaf::Num(i64::from_le_bytes(r.array()?) as f64),
                Prim::U64 => Leaf::Num(u64::from_le_bytes(r.array()?) as f64),
                Prim::F32 => Leaf::Num(f32::from_le_bytes(r.array()?) as f64),
                Prim::F64 => Leaf::Num(f64::from_le_bytes(r.array()?)),
                Prim::Time => {
                    let s = r.u32()? as f64;
                    Leaf::Num(s + r.u32()? as f64 * 1e-9)
                }
                Prim::Duration => {
                    let s = i32::from_le_bytes(r.array()?) as f64;
                    Leaf::Num(s + i32::from_le_bytes(r.array()?) as f64 * 1e-9)
                }
                Prim::Str => {
                    let n = r.u32()? as usize;
                    let at = r.pos;
                    let bytes = r.take(n)?;
                    let s = std::str::from_utf8(bytes).map_err(|_| DecodeError::NotUtf8 {
                        offset: at,
                        path: path.clone(),
                    })?;
                    Leaf::Text(s.to_string())
                }
            },
        };
        if keep {
            out.push((FieldPath::from(path.as_str()), leaf));
        }
        Ok(())
    }
}

/// `X.k` → also `X.<name.k>` for top-level arrays beside a `name` string array.
pub(crate) fn add_name_aliases(out: &mut Vec<(FieldPath, Leaf)>) {
    let names: HashMap<String, String> = out
        .iter()
        .filter_map(|(p, l)| match (p.strip_prefix("name."), l) {
            (Some(k), Leaf::Text(n)) if !n.is_empty() && !n.contains('.') => {
                Some((k.to_string(), n.clone()))
            }
            _ => None,
        })
        .collect();
    if names.is_empty() {
        return;
    }
    let mut extra = Vec::new();
    for (p, l) in out.iter() {
        if let (Some((field, k)), Leaf::Num(_)) = (p.split_once('.'), l) {
            if field != "name" && !k.contains('.') {
                if let Some(n) = names.get(k) {
                    extra.push((FieldPath::from(format!("{field}.{n}")), l.clone()));
                }
            }
        }
    }
    out.extend(extra);
}

struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn left(&self) -> usize {
        self.data.len() - self.pos
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        if n > self.left() {
            return Err(DecodeError::Truncated {
                offset: self.pos,
                len: self.data.len(),
                needed: n,
            });
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
    fn u32(&mut self) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WRENCH: &str = "Header header\nWrench wrench\n\
        ================================================================================\n\
        MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n\
        ================================================================================\n\
        MSG: geometry_msgs/Wrench\nVector3 force\nVector3 torque\n\
        ================================================================================\n\
        MSG: geometry_msgs/Vector3\n# comment\nfloat64 x\nfloat64 y\nfloat64 z\n";

    #[test]
    fn parses_and_decodes_a_wrench() {
        let d = MsgDefs::parse("geometry_msgs/WrenchStamped", WRENCH).unwrap();
        let mut b = Vec::new();
        b.extend(7u32.to_le_bytes());
        b.extend(3u32.to_le_bytes());
        b.extend(500_000_000u32.to_le_bytes());
        b.extend(2u32.to_le_bytes());
        b.extend(b"ft");
        for v in [1.0f64, 2.0, 3.0, 4.0, 5.0, 6.0] {
            b.extend(v.to_le_bytes());
        }
        let leaves = d.decode(&b).unwrap();
        assert_eq!(leaves[1], ("header.stamp".into(), Leaf::Num(3.5)));
        assert_eq!(
            leaves[2],
            ("header.frame_id".into(), Leaf::Text("ft".into()))
        );
        assert_eq!(leaves[8], ("wrench.torque.z".into(), Leaf::Num(6.0)));
        assert!(d
            .decode(&b[..b.len() - 1])
            .unwrap_err()
            .to_string()
            .contains("offset"));
    }

    #[test]
    fn refuses_undefined_types_and_bad_lines() {
        let e = MsgDefs::parse("a/B", "Foo f\n").unwrap_err().to_string();
        assert!(e.contains("a/Foo"), "{e}");
        let e = MsgDefs::parse("a/B", "float64\n").unwrap_err().to_string();
        assert!(e.contains("line 1"), "{e}");
        assert!(MsgDefs::parse("a/B", "int32 X=3 # c\nfloat64[3] v\n").is_ok());
    }
}
