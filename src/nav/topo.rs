//! Topological maps: named waypoints (poses) joined by directed edges, in the
//! spirit of the STRANDS topological navigation used with the Scitos G5, and the
//! shortest route between two waypoints (Dijkstra over Euclidean edge lengths).
//!
//! YAML layout:
//! ```yaml
//! name: lab
//! nodes:
//!   - {name: w1, x: 1.0, y: 2.0, yaw: 0.0}
//! edges:
//!   - {from: w1, to: w2, action: move_base}   # action optional
//! ```

use super::{write_atomic, NavError};
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::path::Path;

/// A waypoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopoNode {
    /// Unique name.
    pub name: String,
    /// Position x (m, map frame).
    pub x: f64,
    /// Position y (m, map frame).
    pub y: f64,
    /// Heading (rad).
    pub yaw: f64,
}

/// A directed edge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopoEdge {
    /// Start node name.
    pub from: String,
    /// End node name.
    pub to: String,
    /// Navigation action used along it (default `move_base`).
    #[serde(default = "default_action")]
    pub action: String,
}

fn default_action() -> String {
    "move_base".into()
}

/// A topological map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TopoMap {
    /// Map name.
    pub name: String,
    /// Waypoints.
    pub nodes: Vec<TopoNode>,
    /// Directed edges.
    #[serde(default)]
    pub edges: Vec<TopoEdge>,
}

#[derive(PartialEq)]
struct Item(f64, usize);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on the distance.
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

impl TopoMap {
    /// Read and validate a topological map YAML file.
    pub fn load(path: &Path) -> Result<Self, NavError> {
        let text = std::fs::read_to_string(path).map_err(|source| NavError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(path, &text)
    }

    /// Parse and validate YAML text (`path` only names the file in errors):
    /// unique node names, finite poses, edges between existing nodes.
    pub fn parse(path: &Path, text: &str) -> Result<Self, NavError> {
        let map: TopoMap = serde_norway::from_str(text).map_err(|e| NavError::Yaml {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let topo = |problem: String| NavError::Topo {
            path: path.to_path_buf(),
            problem,
        };
        if map.nodes.is_empty() {
            return Err(topo("no nodes".into()));
        }
        let mut seen = HashMap::new();
        for n in &map.nodes {
            if n.name.is_empty() {
                return Err(topo("a node has an empty name".into()));
            }
            if ![n.x, n.y, n.yaw].iter().all(|v| v.is_finite()) {
                return Err(topo(format!("node `{}` has a non-finite pose", n.name)));
            }
            if seen.insert(n.name.as_str(), ()).is_some() {
                let pattern = format!("name: {}", n.name);
                let line = text
                    .lines()
                    .enumerate()
                    .filter(|(_, l)| l.contains(&pattern))
                    .map(|(i, _)| (i + 1).to_string())
                    .collect::<Vec<_>>()
                    .join(", ");
                return Err(topo(format!(
                    "duplicate node name `{}` (lines {line})",
                    n.name
                )));
            }
        }
        for e in &map.edges {
            for end in [&e.from, &e.to] {
                if !seen.contains_key(end.as_str()) {
                    return Err(topo(format!(
                        "edge {} -> {} names unknown node `{end}`",
                        e.from, e.to
                    )));
                }
            }
        }
        Ok(map)
    }

    /// Write the map as YAML, atomically.
    pub fn save(&self, path: &Path) -> Result<(), NavError> {
        write_atomic(path, self.to_yaml().as_bytes())
    }

    /// The YAML text (one flow mapping per node and edge, stable formatting).
    pub fn to_yaml(&self) -> String {
        let mut s = format!("name: {}\nnodes:\n", self.name);
        for n in &self.nodes {
            s += &format!(
                "  - {{name: {}, x: {:.3}, y: {:.3}, yaw: {:.4}}}\n",
                n.name, n.x, n.y, n.yaw
            );
        }
        s += "edges:\n";
        for e in &self.edges {
            s += &format!(
                "  - {{from: {}, to: {}, action: {}}}\n",
                e.from, e.to, e.action
            );
        }
        s
    }

    /// The node called `name`.
    pub fn node(&self, name: &str) -> Result<&TopoNode, NavError> {
        self.nodes
            .iter()
            .find(|n| n.name == name)
            .ok_or_else(|| NavError::UnknownNode(name.into()))
    }

    /// Shortest route (by summed Euclidean edge length) from `from` to `to`, as the
    /// list of node names including both ends.
    pub fn route(&self, from: &str, to: &str) -> Result<Vec<String>, NavError> {
        let idx: HashMap<&str, usize> = self
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.name.as_str(), i))
            .collect();
        let s = *idx
            .get(from)
            .ok_or_else(|| NavError::UnknownNode(from.into()))?;
        let t = *idx
            .get(to)
            .ok_or_else(|| NavError::UnknownNode(to.into()))?;
        let n = self.nodes.len();
        let mut adj = vec![Vec::new(); n];
        for e in &self.edges {
            if let (Some(&a), Some(&b)) = (idx.get(e.from.as_str()), idx.get(e.to.as_str())) {
                let (p, q) = (&self.nodes[a], &self.nodes[b]);
                adj[a].push((b, (p.x - q.x).hypot(p.y - q.y)));
            }
        }
        let mut dist = vec![f64::INFINITY; n];
        let mut prev = vec![usize::MAX; n];
        let mut heap = BinaryHeap::new();
        dist[s] = 0.0;
        heap.push(Item(0.0, s));
        while let Some(Item(d, u)) = heap.pop() {
            if d > dist[u] {
                continue;
            }
            if u == t {
                break;
            }
            for &(v, w) in &adj[u] {
                let nd = d + w;
                if nd < dist[v] {
                    dist[v] = nd;
                    prev[v] = u;
                    heap.push(Item(nd, v));
                }
            }
        }
        if !dist[t].is_finite() {
            return Err(NavError::NoRoute {
                from: from.into(),
                to: to.into(),
            });
        }
        let mut path = vec![t];
        while *path.last().unwrap_or(&s) != s {
            let p = prev[*path.last().unwrap_or(&s)];
            path.push(p);
        }
        path.reverse();
        Ok(path
            .into_iter()
            .map(|i| self.nodes[i].name.clone())
            .collect())
    }

    /// Length (m) of a route given as node names.
    pub fn route_length(&self, route: &[String]) -> Result<f64, NavError> {
        let mut len = 0.0;
        for w in route.windows(2) {
            let (a, b) = (self.node(&w[0])?, self.node(&w[1])?);
            len += (a.x - b.x).hypot(a.y - b.y);
        }
        Ok(len)
    }
}
