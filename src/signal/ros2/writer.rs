//! A small MCAP writer (the `mcap` crate's) for tests, fixtures, benchmarks and
//! fuzzing seeds, and the `ros2msg` schemas of the message types spair reads, as
//! rosbag2 stores them (root fields, then `MSG: pkg/Type` sections).

use std::collections::BTreeMap;
use std::io::Cursor;

const SEP: &str =
    "================================================================================\n";
const HEADER: &str =
    "MSG: std_msgs/Header\n# Standard metadata\nbuiltin_interfaces/Time stamp\nstring frame_id\n";
const TIME: &str = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
const VECTOR3: &str = "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";
const WRENCH: &str = "MSG: geometry_msgs/Wrench\nVector3  force\nVector3  torque\n";
const TWIST: &str = "MSG: geometry_msgs/Twist\nVector3  linear\nVector3  angular\n";
const POSE: &str = "MSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n";
const POINT: &str = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n";
const QUAT: &str =
    "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";

fn join(root: &str, deps: &[&str]) -> String {
    let mut s = root.to_string();
    for d in deps {
        s.push_str(SEP);
        s.push_str(d);
    }
    s
}

/// Schema of `geometry_msgs/msg/WrenchStamped`.
pub fn wrench_stamped() -> String {
    join(
        "std_msgs/Header header\nWrench wrench\n",
        &[HEADER, TIME, WRENCH, VECTOR3],
    )
}

/// Schema of `sensor_msgs/msg/JointState`.
pub fn joint_state() -> String {
    join(
        "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
        &[HEADER, TIME],
    )
}

/// Schema of `geometry_msgs/msg/PoseStamped`.
pub fn pose_stamped() -> String {
    join(
        "std_msgs/Header header\nPose pose\n",
        &[HEADER, TIME, POSE, POINT, QUAT],
    )
}

/// Schema of `geometry_msgs/msg/TwistStamped`.
pub fn twist_stamped() -> String {
    join(
        "std_msgs/Header header\nTwist twist\n",
        &[HEADER, TIME, TWIST, VECTOR3],
    )
}

/// How messages are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// Message records directly in the data section, no summary.
    Flat,
    /// Uncompressed chunks of about `chunk_size` bytes, with a summary.
    Chunked,
    /// zstd-compressed chunks, with a summary.
    #[cfg(feature = "compression")]
    Zstd,
    /// lz4-compressed chunks, with a summary.
    #[cfg(feature = "compression")]
    Lz4,
}

impl Layout {
    #[cfg(feature = "compression")]
    fn compression(self) -> Option<mcap::Compression> {
        match self {
            Layout::Zstd => Some(mcap::Compression::Zstd),
            Layout::Lz4 => Some(mcap::Compression::Lz4),
            Layout::Flat | Layout::Chunked => None,
        }
    }

    #[cfg(not(feature = "compression"))]
    fn compression(self) -> Option<mcap::Compression> {
        None
    }
}

/// Errors of the writer (the `mcap` crate's).
#[derive(Debug, thiserror::Error)]
#[error("writing MCAP: {0}")]
pub struct WriteError(#[from] mcap::McapError);

/// An MCAP file being written into memory.
pub struct McapWriter {
    inner: mcap::Writer<Cursor<Vec<u8>>>,
    sequence: u32,
}

impl McapWriter {
    /// A new file with `layout`; chunks close after about `chunk_size` bytes.
    pub fn new(layout: Layout, chunk_size: u64) -> Result<Self, WriteError> {
        let compression = layout.compression();
        let flat = layout == Layout::Flat;
        let inner = mcap::WriteOptions::new()
            .profile("ros2")
            .compression(compression)
            .use_chunks(!flat)
            .chunk_size(Some(chunk_size))
            .emit_summary_records(!flat)
            .emit_summary_offsets(!flat)
            .create(Cursor::new(Vec::new()))?;
        Ok(Self { inner, sequence: 0 })
    }

    /// A channel of CDR messages of type `msg_type` (`pkg/msg/Type`) with its
    /// `ros2msg` schema; returns its id.
    pub fn channel(
        &mut self,
        topic: &str,
        msg_type: &str,
        schema: &str,
    ) -> Result<u16, WriteError> {
        let s = self
            .inner
            .add_schema(msg_type, "ros2msg", schema.as_bytes())?;
        Ok(self.inner.add_channel(s, topic, "cdr", &BTreeMap::new())?)
    }

    /// One message on channel `id`, logged at `t` seconds since the epoch.
    pub fn message(&mut self, id: u16, t: f64, data: &[u8]) -> Result<(), WriteError> {
        let ns = (t * 1e9).round().max(0.0) as u64;
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: self.sequence,
            log_time: ns,
            publish_time: ns,
        };
        self.sequence += 1;
        Ok(self.inner.write_to_known_channel(&header, data)?)
    }

    /// Close the file and return its bytes.
    pub fn finish(mut self) -> Result<Vec<u8>, WriteError> {
        self.inner.finish()?;
        Ok(self.inner.into_inner().into_inner())
    }
}
