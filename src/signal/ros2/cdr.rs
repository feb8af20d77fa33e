//! CDR as ROS 2 serialises messages (XCDR1, what rosbag2 records through
//! `rmw_fastrtps` and `rmw_cyclonedds`; OMG DDS-XTypes 1.3 §7.4.3 "plain" CDR).
//!
//! A message is a 4-byte encapsulation header — `0x00`, the representation
//! (`0x00` big-, `0x01` little-endian CDR), two option bytes — then the fields in
//! order. Each primitive is aligned to its own size (1, 2, 4 or 8 bytes) counted
//! from the end of the header; `string` is a `uint32` length that includes a
//! terminating NUL, then the bytes; a sequence `T[]` (bounded or not) is a
//! `uint32` count then the elements; a fixed array `T[N]` the elements alone; a
//! nested message its fields; a message type without fields one octet (the
//! `structure_needs_at_least_one_member` rosidl adds). Time and duration are two
//! 4-byte words (sec, nanosec) read as seconds. Up to 3 bytes after the last
//! field are alignment padding; more are an error.

use crate::signal::bag::msgdef::{
    add_name_aliases, Array, DecodeError, FieldPath, FieldType, Leaf, MsgDefs, Prim, MAX_DEPTH,
    MAX_FLATTENED_ARRAY,
};

/// Why a CDR message cannot be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CdrError {
    /// Shorter than the encapsulation header.
    #[error("message of {0} bytes has no 4-byte CDR encapsulation header")]
    NoHeader(usize),
    /// A representation other than plain CDR.
    #[error("encapsulation {0:#04x} {1:#04x}: only plain CDR (00 00 big-endian, 00 01 little-endian) is supported")]
    Encapsulation(u8, u8),
    /// The fields do not decode (offsets count from the start of the message).
    #[error(transparent)]
    Decode(#[from] DecodeError),
}

/// A message type resolved for decoding: every nested type by index (looked up
/// once, not per message).
#[derive(Debug, Clone)]
pub struct Plan {
    /// `(type name, fields)`; the root is 0.
    types: Vec<(String, Vec<PlanField>)>,
}

#[derive(Debug, Clone)]
struct PlanField {
    name: String,
    kind: Kind,
    array: Array,
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    Prim(Prim),
    Msg(usize),
}

impl Plan {
    /// Resolve the types of `defs` reachable from its root.
    pub fn new(defs: &MsgDefs) -> Result<Self, DecodeError> {
        let mut plan = Plan { types: Vec::new() };
        let mut index = std::collections::HashMap::new();
        plan.resolve(defs, &defs.root, &mut index, 0)?;
        Ok(plan)
    }

    fn resolve(
        &mut self,
        defs: &MsgDefs,
        ty: &str,
        index: &mut std::collections::HashMap<String, usize>,
        depth: usize,
    ) -> Result<usize, DecodeError> {
        if let Some(&i) = index.get(ty) {
            return Ok(i);
        }
        if depth > MAX_DEPTH {
            return Err(DecodeError::TooDeep { ty: ty.to_string() });
        }
        let fields = defs
            .fields(ty)
            .ok_or_else(|| DecodeError::Undefined(ty.to_string()))?;
        let at = self.types.len();
        index.insert(ty.to_string(), at);
        self.types.push((ty.to_string(), Vec::new()));
        let mut out = Vec::with_capacity(fields.len());
        for f in fields {
            let kind = match &f.ty {
                FieldType::Prim(p) => Kind::Prim(*p),
                FieldType::Msg(m) => Kind::Msg(self.resolve(defs, m, index, depth + 1)?),
            };
            out.push(PlanField {
                name: f.name.clone(),
                kind,
                array: f.array,
            });
        }
        self.types[at].1 = out;
        Ok(at)
    }

    /// Decode one CDR message into `(path, leaf)` pairs, named as
    /// [`MsgDefs::decode`] names them (dotted paths, array indices, `name` aliases).
    pub fn decode(&self, data: &[u8]) -> Result<Vec<(FieldPath, Leaf)>, CdrError> {
        self.decode_cached(data, &mut PathCache::default())
    }

    /// [`decode`](Self::decode), handing out the paths of `cache` where they
    /// repeat those of the previous message (one allocation per path, not per
    /// message).
    pub fn decode_cached(
        &self,
        data: &[u8],
        cache: &mut PathCache,
    ) -> Result<Vec<(FieldPath, Leaf)>, CdrError> {
        let Some(head) = data.get(..4) else {
            return Err(CdrError::NoHeader(data.len()));
        };
        let little = match (head[0], head[1]) {
            (0, 0) => false,
            (0, 1) => true,
            (a, b) => return Err(CdrError::Encapsulation(a, b)),
        };
        let mut r = Reader {
            data,
            pos: 4,
            little,
        };
        let mut out = Vec::with_capacity(cache.paths.len());
        let mut path = std::mem::take(&mut cache.buf);
        path.clear();
        let mut sink = Sink {
            out: &mut out,
            paths: &mut cache.paths,
        };
        let done = self.decode_type(0, &mut r, &mut path, &mut sink, 0, true);
        cache.buf = path;
        done?;
        if r.left() > 3 {
            return Err(DecodeError::LeftOver {
                left: r.left(),
                decoded: r.pos,
                len: data.len(),
            }
            .into());
        }
        add_name_aliases(&mut out);
        Ok(out)
    }

    fn decode_type(
        &self,
        ty: usize,
        r: &mut Reader<'_>,
        path: &mut String,
        out: &mut Sink<'_>,
        depth: usize,
        keep: bool,
    ) -> Result<(), DecodeError> {
        let (name, fields) = &self.types[ty];
        if depth > MAX_DEPTH {
            return Err(DecodeError::TooDeep { ty: name.clone() });
        }
        if fields.is_empty() {
            r.take(1)?;
        }
        for f in fields {
            let len = path.len();
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(&f.name);
            let n = match f.array {
                Array::No => {
                    self.decode_value(f.kind, r, path, out, depth, keep)?;
                    path.truncate(len);
                    continue;
                }
                Array::Fixed(n) => n,
                Array::Var => r.u32()? as usize,
            };
            let min = match f.kind {
                Kind::Prim(p) => p.min_size(),
                Kind::Msg(_) => 0,
            };
            if n.saturating_mul(min) > r.left() {
                return Err(DecodeError::ArrayTooLong {
                    offset: r.pos,
                    path: path.clone(),
                    n,
                    left: r.left(),
                });
            }
            let keep_all = keep && n <= MAX_FLATTENED_ARRAY;
            for k in 0..n {
                let l2 = path.len();
                if keep_all {
                    path.push('.');
                    path.push_str(&k.to_string());
                }
                self.decode_value(f.kind, r, path, out, depth, keep_all)?;
                path.truncate(l2);
            }
            path.truncate(len);
        }
        Ok(())
    }

    fn decode_value(
        &self,
        kind: Kind,
        r: &mut Reader<'_>,
        path: &mut String,
        out: &mut Sink<'_>,
        depth: usize,
        keep: bool,
    ) -> Result<(), DecodeError> {
        let p = match kind {
            Kind::Msg(m) => return self.decode_type(m, r, path, out, depth + 1, keep),
            Kind::Prim(p) => p,
        };
        let leaf = prim(p, r, path)?;
        if keep {
            out.push(path, leaf);
        }
        Ok(())
    }
}

/// The paths of the last message decoded, by position, and the buffer paths
/// are built in.
#[derive(Debug, Clone, Default)]
pub struct PathCache {
    paths: Vec<FieldPath>,
    buf: String,
}

/// Where leaves go: the message's list, paths from the previous message's.
struct Sink<'a> {
    out: &'a mut Vec<(FieldPath, Leaf)>,
    paths: &'a mut Vec<FieldPath>,
}

impl Sink<'_> {
    /// Add leaf `leaf` at `path`, with the cached path if it is the same.
    fn push(&mut self, path: &str, leaf: Leaf) {
        let i = self.out.len();
        let p = match self.paths.get(i).filter(|p| &***p == path) {
            Some(p) => p.clone(),
            None => {
                let p = FieldPath::from(path);
                self.paths.truncate(i);
                self.paths.push(p.clone());
                p
            }
        };
        self.out.push((p, leaf));
    }
}

/// Decode one CDR message with the types of `defs` ([`Plan::decode`]; resolve a
/// [`Plan`] once to decode many).
pub fn decode(defs: &MsgDefs, data: &[u8]) -> Result<Vec<(FieldPath, Leaf)>, CdrError> {
    Plan::new(defs)?.decode(data)
}

fn prim(p: Prim, r: &mut Reader<'_>, path: &str) -> Result<Leaf, DecodeError> {
    Ok(match p {
        Prim::Bool | Prim::U8 => Leaf::Num(r.take(1)?[0] as f64),
        Prim::I8 => Leaf::Num(r.take(1)?[0] as i8 as f64),
        Prim::I16 => Leaf::Num(r.word::<2>()? as u16 as i16 as f64),
        Prim::U16 => Leaf::Num(r.word::<2>()? as f64),
        Prim::I32 => Leaf::Num(r.u32()? as i32 as f64),
        Prim::U32 => Leaf::Num(r.u32()? as f64),
        Prim::I64 => Leaf::Num(r.word::<8>()? as i64 as f64),
        Prim::U64 => Leaf::Num(r.word::<8>()? as f64),
        Prim::F32 => Leaf::Num(f32::from_bits(r.u32()?) as f64),
        Prim::F64 => Leaf::Num(f64::from_bits(r.word::<8>()?)),
        Prim::Time | Prim::Duration => {
            let s = r.u32()? as i32 as f64;
            Leaf::Num(s + r.u32()? as f64 * 1e-9)
        }
        Prim::Str => {
            let n = r.u32()? as usize;
            let at = r.pos;
            let bytes = r.take(n)?;
            let bytes = bytes.strip_suffix(&[0]).unwrap_or(bytes);
            let s = std::str::from_utf8(bytes).map_err(|_| DecodeError::NotUtf8 {
                offset: at,
                path: path.to_string(),
            })?;
            Leaf::Text(s.to_string())
        }
    })
}

struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    little: bool,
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
                needed: n - self.left(),
            });
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    /// An `N`-byte unsigned word, aligned to `N` from the end of the header.
    fn word<const N: usize>(&mut self) -> Result<u64, DecodeError> {
        let pad = (N - (self.pos - 4) % N) % N;
        let b = self.take(pad + N)?;
        let b = &b[pad..];
        let mut v = 0u64;
        for k in 0..N {
            let byte = if self.little { b[N - 1 - k] } else { b[k] };
            v = (v << 8) | byte as u64;
        }
        Ok(v)
    }

    fn u32(&mut self) -> Result<u32, DecodeError> {
        Ok(self.word::<4>()? as u32)
    }
}

/// A CDR encoder for tests, fixtures and benchmarks: fields appended in order,
/// each aligned as [`decode`] expects.
#[derive(Debug, Clone)]
pub struct CdrBuf {
    /// The message so far (header included).
    pub bytes: Vec<u8>,
    little: bool,
}

impl CdrBuf {
    /// An empty message, little-endian (as x86 and ARM ROS 2 hosts write it) or big-endian.
    pub fn new(little: bool) -> Self {
        Self {
            bytes: vec![0, little as u8, 0, 0],
            little,
        }
    }

    fn put<const N: usize>(mut self, le: [u8; N], be: [u8; N]) -> Self {
        while (self.bytes.len() - 4) % N != 0 {
            self.bytes.push(0);
        }
        self.bytes
            .extend_from_slice(if self.little { &le } else { &be });
        self
    }

    /// An octet (`uint8`, `byte`, `bool`).
    pub fn u8(mut self, v: u8) -> Self {
        self.bytes.push(v);
        self
    }

    /// An `int32`.
    pub fn i32(self, v: i32) -> Self {
        self.put(v.to_le_bytes(), v.to_be_bytes())
    }

    /// A `uint32` (also a sequence count).
    pub fn u32(self, v: u32) -> Self {
        self.put(v.to_le_bytes(), v.to_be_bytes())
    }

    /// `float64`s.
    pub fn f64s(self, vs: &[f64]) -> Self {
        vs.iter()
            .fold(self, |b, v| b.put(v.to_le_bytes(), v.to_be_bytes()))
    }

    /// A `float64[]` sequence.
    pub fn f64_seq(self, vs: &[f64]) -> Self {
        self.u32(vs.len() as u32).f64s(vs)
    }

    /// A `string` (length with the NUL, bytes, NUL).
    pub fn str(self, s: &str) -> Self {
        let mut b = self.u32(s.len() as u32 + 1);
        b.bytes.extend_from_slice(s.as_bytes());
        b.bytes.push(0);
        b
    }

    /// A `string[]` sequence.
    pub fn str_seq(self, ss: &[&str]) -> Self {
        ss.iter().fold(self.u32(ss.len() as u32), |b, s| b.str(s))
    }

    /// A `std_msgs/Header`: stamp `t` (s) and frame id.
    pub fn header(self, t: f64, frame: &str) -> Self {
        let sec = t.floor();
        let ns = ((t - sec) * 1e9).round().min(999_999_999.0);
        self.i32(sec as i32).u32(ns as u32).str(frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::ros2::schema;

    const DEFS: &str = "std_msgs/Header header\nuint8 flag\nfloat64[] v\nint16 s\n\
        ================================================================================\n\
        MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";

    #[test]
    fn decodes_both_byte_orders_with_alignment() {
        let d = schema::parse("a/msg/T", DEFS).unwrap();
        for little in [true, false] {
            let b = CdrBuf::new(little).header(3.25, "ft").u8(7);
            let b = b
                .f64_seq(&[1.5, -2.0])
                .put((-3i16).to_le_bytes(), (-3i16).to_be_bytes());
            // Header 4, stamp 8, "ft" 4+3, flag at 19, count at 20, doubles at 28.
            assert_eq!(b.bytes.len(), 4 + 8 + 7 + 1 + 4 + 4 + 16 + 2);
            let leaves = decode(&d, &b.bytes).unwrap();
            assert_eq!(leaves[0], ("header.stamp".into(), Leaf::Num(3.25)));
            assert_eq!(
                leaves[1],
                ("header.frame_id".into(), Leaf::Text("ft".into()))
            );
            assert_eq!(leaves[2], ("flag".into(), Leaf::Num(7.0)));
            assert_eq!(leaves[4], ("v.1".into(), Leaf::Num(-2.0)));
            assert_eq!(leaves[5], ("s".into(), Leaf::Num(-3.0)));
        }
    }

    #[test]
    fn short_messages_and_other_encapsulations_fail_with_an_offset() {
        let d = schema::parse("a/msg/T", DEFS).unwrap();
        let b = CdrBuf::new(true)
            .header(1.0, "x")
            .u8(1)
            .f64_seq(&[1.0, 2.0])
            .bytes;
        let e = decode(&d, &b[..b.len() - 4]).unwrap_err().to_string();
        assert!(e.contains("offset"), "{e}");
        let mut x = b.clone();
        x[1] = 0x07;
        let e = decode(&d, &x).unwrap_err().to_string();
        assert!(e.contains("0x07"), "{e}");
        assert!(matches!(decode(&d, &b[..2]), Err(CdrError::NoHeader(2))));
    }
}
