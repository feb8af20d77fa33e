//! The task graph `G = (B ∪ N ∪ E, edges)` of the IMP book: behaviours `B` (one per
//! movement primitive), start and goal milestones `N`, and exploring nodes `E`
//! added by recovery. Edges carry the number of times the transition was observed
//! over all demonstrations; the transition frequency of an edge is its count over
//! the total count leaving its source (Fig. 6.8).

use super::TaskError;
use serde::{Deserialize, Serialize};

/// Index of a node in [`TaskGraph::nodes`].
pub type NodeId = usize;

/// The two milestones every task has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Milestone {
    /// Where every demonstration begins.
    Start,
    /// Where every demonstration ends.
    Goal,
}

/// What a node stands for.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NodeKind {
    /// A behaviour: the execution of movement primitive `primitive` (its segment state).
    Behaviour {
        /// Id of the primitive (the segmentation state it was learned from).
        primitive: u32,
    },
    /// The start or goal milestone.
    Milestone(Milestone),
    /// An exploring node: a branch added by recovery that runs `via_primitive`
    /// from node `from` and continues at node `to`.
    Exploring {
        /// Primitive executed on the branch.
        via_primitive: u32,
        /// Node the branch leaves.
        from: NodeId,
        /// Node the branch rejoins.
        to: NodeId,
    },
}

/// A node of the task graph.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Node {
    /// What the node stands for.
    pub kind: NodeKind,
    /// Human-readable label (used in the DOT and SVG exports).
    pub label: String,
}

/// A directed edge with its observed transition count.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Edge {
    /// Source node.
    pub from: NodeId,
    /// Target node.
    pub to: NodeId,
    /// Number of observed transitions (0 for a branch not yet traversed).
    pub count: u64,
}

/// The task graph. Node 0 is the start milestone, node 1 the goal milestone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskGraph {
    nodes: Vec<Node>,
    edges: Vec<Edge>,
    /// Number of demonstrations (label sequences) recorded.
    demonstrations: u64,
}

impl Default for TaskGraph {
    fn default() -> Self {
        Self::new()
    }
}

impl TaskGraph {
    /// A graph with only the start and goal milestones.
    pub fn new() -> Self {
        Self {
            nodes: vec![
                Node {
                    kind: NodeKind::Milestone(Milestone::Start),
                    label: "start".into(),
                },
                Node {
                    kind: NodeKind::Milestone(Milestone::Goal),
                    label: "goal".into(),
                },
            ],
            edges: Vec::new(),
            demonstrations: 0,
        }
    }

    /// Build a graph from label sequences (one per demonstration; runs of equal
    /// labels are one behaviour execution): see [`record_sequence`](Self::record_sequence).
    pub fn from_label_sequences(sequences: &[Vec<u32>]) -> Self {
        let mut g = Self::new();
        for s in sequences {
            g.record_sequence(s);
        }
        g
    }

    /// The start milestone.
    pub fn start(&self) -> NodeId {
        0
    }

    /// The goal milestone.
    pub fn goal(&self) -> NodeId {
        1
    }

    /// All nodes; a [`NodeId`] indexes this slice.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// All edges, in insertion order.
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// Number of demonstrations recorded with [`record_sequence`](Self::record_sequence).
    pub fn demonstrations(&self) -> u64 {
        self.demonstrations
    }

    /// Node `id`, if it exists.
    pub fn node(&self, id: NodeId) -> Option<&Node> {
        self.nodes.get(id)
    }

    fn check(&self, id: NodeId) -> Result<(), TaskError> {
        if id < self.nodes.len() {
            Ok(())
        } else {
            Err(TaskError::UnknownNode(id))
        }
    }

    /// The behaviour node of primitive `primitive`, if any.
    pub fn behaviour(&self, primitive: u32) -> Option<NodeId> {
        self.nodes
            .iter()
            .position(|n| n.kind == NodeKind::Behaviour { primitive })
    }

    /// The behaviour node of `primitive`, created (labelled `B<primitive>`) if absent.
    pub fn add_behaviour(&mut self, primitive: u32) -> NodeId {
        if let Some(id) = self.behaviour(primitive) {
            return id;
        }
        self.nodes.push(Node {
            kind: NodeKind::Behaviour { primitive },
            label: format!("B{primitive}"),
        });
        self.nodes.len() - 1
    }

    fn check_edge(&self, from: NodeId, to: NodeId) -> Result<(), TaskError> {
        self.check(from)?;
        self.check(to)?;
        let refuse = |problem: &str| {
            Err(TaskError::InvalidEdge {
                from,
                to,
                problem: problem.into(),
            })
        };
        if from == self.goal() {
            return refuse("the goal milestone has no successor");
        }
        if to == self.start() {
            return refuse("the start milestone has no predecessor");
        }
        Ok(())
    }

    /// Add `count` observations of the transition `from → to` (creating the edge).
    pub fn add_transitions(
        &mut self,
        from: NodeId,
        to: NodeId,
        count: u64,
    ) -> Result<(), TaskError> {
        self.check_edge(from, to)?;
        match self.edges.iter_mut().find(|e| e.from == from && e.to == to) {
            Some(e) => e.count += count,
            None => self.edges.push(Edge { from, to, count }),
        }
        Ok(())
    }

    /// Record one observation of the transition `from → to`.
    pub fn record_transition(&mut self, from: NodeId, to: NodeId) -> Result<(), TaskError> {
        self.add_transitions(from, to, 1)
    }

    /// Record one demonstration given as its per-sample (or per-segment) label
    /// sequence: runs of equal labels collapse to one behaviour, and the
    /// transitions start → first, each behaviour → the next, last → goal are counted.
    /// An empty sequence counts start → goal.
    pub fn record_sequence(&mut self, labels: &[u32]) {
        let mut prev = self.start();
        let mut last_label = None;
        for &l in labels {
            if last_label == Some(l) {
                continue;
            }
            last_label = Some(l);
            let id = self.add_behaviour(l);
            // Behaviour nodes are never start or goal: this cannot fail.
            let _ = self.record_transition(prev, id);
            prev = id;
        }
        let goal = self.goal();
        let _ = self.record_transition(prev, goal);
        self.demonstrations += 1;
    }

    /// Observed count of `from → to` (0 if there is no such edge).
    pub fn count(&self, from: NodeId, to: NodeId) -> u64 {
        self.edges
            .iter()
            .find(|e| e.from == from && e.to == to)
            .map(|e| e.count)
            .unwrap_or(0)
    }

    /// Total count of the edges leaving `from`.
    pub fn out_count(&self, from: NodeId) -> u64 {
        self.edges
            .iter()
            .filter(|e| e.from == from)
            .map(|e| e.count)
            .sum()
    }

    /// Transition frequency `count(from → to) / Σ_k count(from → k)` (0 when nothing
    /// leaving `from` has been observed).
    pub fn frequency(&self, from: NodeId, to: NodeId) -> f64 {
        let total = self.out_count(from);
        if total == 0 {
            0.0
        } else {
            self.count(from, to) as f64 / total as f64
        }
    }

    /// Edges leaving `from`.
    pub fn out_edges(&self, from: NodeId) -> impl Iterator<Item = &Edge> {
        self.edges.iter().filter(move |e| e.from == from)
    }

    /// Add an exploring node: a branch leaving `from` that executes primitive
    /// `via_primitive` and continues at `to`. The edges `from → E` and `E → to` are
    /// created with count 0 (known, not yet traversed); call
    /// [`record_transition`](Self::record_transition) each time the branch runs.
    /// Returns the new node. Refuses unknown nodes, a branch out of the goal and a
    /// branch into the start.
    pub fn add_exploring_node(
        &mut self,
        from: NodeId,
        via_primitive: u32,
        to: NodeId,
    ) -> Result<NodeId, TaskError> {
        self.check_edge(from, to)?;
        let id = self.nodes.len();
        self.nodes.push(Node {
            kind: NodeKind::Exploring {
                via_primitive,
                from,
                to,
            },
            label: format!("E{id}: via B{via_primitive}"),
        });
        self.edges.push(Edge {
            from,
            to: id,
            count: 0,
        });
        self.edges.push(Edge {
            from: id,
            to,
            count: 0,
        });
        Ok(id)
    }

    /// Exploring nodes, in insertion order.
    pub fn exploring_nodes(&self) -> impl Iterator<Item = NodeId> + '_ {
        self.nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| matches!(n.kind, NodeKind::Exploring { .. }))
            .map(|(i, _)| i)
    }

    /// Check the invariants a graph read from a file must satisfy: node 0 is the
    /// start and node 1 the goal milestone, no other milestone, one behaviour node
    /// per primitive, every edge between
    /// existing nodes, none into the start or out of the goal, no duplicate edge, and
    /// exploring nodes that reference existing nodes.
    pub fn validate(&self) -> Result<(), TaskError> {
        let bad = |problem: String| Err(TaskError::Inconsistent(format!("task graph: {problem}")));
        if self.nodes.len() < 2
            || self.nodes[0].kind != NodeKind::Milestone(Milestone::Start)
            || self.nodes[1].kind != NodeKind::Milestone(Milestone::Goal)
        {
            return bad("nodes 0 and 1 must be the start and goal milestones".into());
        }
        for (i, n) in self.nodes.iter().enumerate().skip(2) {
            match n.kind {
                NodeKind::Milestone(_) => {
                    return bad(format!("node {i} is a second milestone"));
                }
                NodeKind::Exploring { from, to, .. } => {
                    self.check(from)?;
                    self.check(to)?;
                }
                NodeKind::Behaviour { primitive } => {
                    if self.behaviour(primitive) != Some(i) {
                        return bad(format!("primitive {primitive} has two behaviour nodes"));
                    }
                }
            }
        }
        for (k, e) in self.edges.iter().enumerate() {
            self.check_edge(e.from, e.to)?;
            if self.edges[..k]
                .iter()
                .any(|o| o.from == e.from && o.to == e.to)
            {
                return bad(format!("duplicate edge {} -> {}", e.from, e.to));
            }
        }
        Ok(())
    }
}
