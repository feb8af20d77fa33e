//! The task graph and introspective movement primitives (IMPs).
//!
//! Following the IMP book (Rojas, Wu et al.; the graph `G` of behaviours `B`,
//! milestones `N` and exploring nodes, Fig. 6.8), a task is a directed graph whose
//! nodes are behaviours (one per movement primitive), a start and a goal milestone,
//! and exploring nodes that recovery adds later; its edges carry transition counts
//! over all demonstrations.
//!
//! - [`graph`]: the graph, its node kinds and the API recovery uses to branch it;
//! - [`dot`], [`svg`]: Graphviz DOT export and a self-drawn layered SVG;
//! - [`labels`]: label files from `spair segment` and cutting demos into segments;
//! - [`imp`]: an IMP (DMP + task-graph node + monitor slot) and the library file.

pub mod dot;
pub mod graph;
pub mod imp;
pub mod labels;
pub mod layout;
pub mod svg;

pub use graph::{Edge, Milestone, Node, NodeId, NodeKind, TaskGraph};
pub use imp::{Imp, ImpLibrary, LabelledDemo, LearnParams, SegmentSource};
pub use labels::{label_path, read_labels, segments, LabelFile, Segment};

use std::path::PathBuf;

/// Errors of the task module: label files, graph edits, library learning, export.
#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// A label file is malformed (1-based `line`; the header is line 1).
    #[error("{path}: line {line}: {problem}")]
    Label {
        /// Label file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// What is wrong.
        problem: String,
    },
    /// A label file does not match its demonstration.
    #[error("{path}: {problem}")]
    Mismatch {
        /// Label file.
        path: PathBuf,
        /// What does not match.
        problem: String,
    },
    /// A node id that is not in the graph.
    #[error("task graph has no node {0}")]
    UnknownNode(usize),
    /// An edge that the graph does not allow (into the start, out of the goal, ...).
    #[error("invalid edge {from} -> {to}: {problem}")]
    InvalidEdge {
        /// Source node.
        from: usize,
        /// Target node.
        to: usize,
        /// Why it is refused.
        problem: String,
    },
    /// The library has no primitive with this id.
    #[error("no primitive {0} in the library")]
    UnknownPrimitive(u32),
    /// Learning the primitive of a state failed.
    #[error("state {state}: {problem}")]
    Learn {
        /// The state (segment label) being learned.
        state: u32,
        /// What went wrong, with the segment's file and rows where known.
        problem: String,
    },
    /// Nothing to learn from.
    #[error("{0}")]
    Empty(String),
    /// Reading or writing the library file failed.
    #[error(transparent)]
    Model(#[from] crate::model_file::ModelFileError),
    /// A library read from a file is inconsistent.
    #[error("inconsistent IMP library: {0}")]
    Inconsistent(String),
    /// Drawing the SVG failed.
    #[error("drawing the task graph: {0}")]
    Plot(String),
}
