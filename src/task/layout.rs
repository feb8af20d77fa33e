//! A layered left-to-right layout of the task graph (the first two steps of
//! Sugiyama's method). Cycles are broken by ignoring the back edges of a
//! depth-first search from the start; the layer of a node is then its
//! longest-path distance from the start in the remaining acyclic graph, and the
//! goal sits alone in the last layer. Within a layer, nodes are ordered by four
//! sweeps of the barycentre heuristic (mean position of their neighbours in the
//! previous / next layer), with a virtual node per crossed layer for long edges,
//! which are drawn through those way points.

use super::graph::TaskGraph;
use std::collections::VecDeque;

/// Horizontal distance between layers, in pixels.
const DX: f64 = 190.0;
/// Vertical distance between nodes of a layer, in pixels.
const DY: f64 = 110.0;
/// Margin around the drawing, in pixels.
const MARGIN: f64 = 80.0;

/// Node positions of a layered layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Layer (column) of each node.
    pub layer: Vec<usize>,
    /// Centre of each node in pixels.
    pub position: Vec<(f64, f64)>,
    /// Per edge (in [`TaskGraph::edges`] order): the way points of an edge that
    /// crosses layers (empty for neighbouring layers and for back edges).
    pub routes: Vec<Vec<(f64, f64)>>,
    /// Canvas size in pixels.
    pub size: (u32, u32),
}

/// Compute the layered layout of `graph` (see the module documentation).
pub fn layout(graph: &TaskGraph) -> Layout {
    let back = back_edges(graph);
    let layer = layers(graph, &back);
    let last = layer[graph.goal()];
    let virt = VirtualGraph::new(graph, &back, &layer);
    let (layers, rank) = order(&virt, last);
    let n = graph.nodes().len();
    let widest = layers.iter().map(Vec::len).max().unwrap_or(1).max(1);
    let width = 2.0 * MARGIN + last as f64 * DX;
    let height = (2.0 * MARGIN + (widest as f64 - 1.0) * DY + 40.0).max(260.0);
    let at = |i: usize| {
        (
            MARGIN + virt.layer[i] as f64 * DX,
            height / 2.0 + rank[i] * DY,
        )
    };
    Layout {
        layer,
        position: (0..n).map(at).collect(),
        routes: virt
            .routes
            .iter()
            .map(|r| r.iter().map(|&v| at(v)).collect())
            .collect(),
        size: (width.ceil() as u32, height.ceil() as u32),
    }
}

/// Step 1: the back edges of a depth-first search from the start (then from any
/// node not yet visited): an edge to a node on the DFS stack.
fn back_edges(graph: &TaskGraph) -> Vec<bool> {
    let n = graph.nodes().len();
    let edges = graph.edges();
    let mut state = vec![0u8; n]; // 0 new, 1 on stack, 2 done
    let mut back = vec![false; edges.len()];
    for root in std::iter::once(graph.start()).chain(0..n) {
        if state[root] != 0 {
            continue;
        }
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        state[root] = 1;
        while let Some(&mut (v, ref mut next)) = stack.last_mut() {
            if let Some(k) = (*next..edges.len()).find(|&k| edges[k].from == v) {
                *next = k + 1;
                let w = edges[k].to;
                match state[w] {
                    0 => {
                        state[w] = 1;
                        stack.push((w, 0));
                    }
                    1 => back[k] = true,
                    _ => {}
                }
            } else {
                state[v] = 2;
                stack.pop();
            }
        }
    }
    back
}

/// Step 2: longest-path layering of the graph without its back edges (Kahn's
/// order); nodes without predecessor (other than the start) in layer 1, the goal
/// alone in the last layer.
fn layers(graph: &TaskGraph, back: &[bool]) -> Vec<usize> {
    let n = graph.nodes().len();
    let dag: Vec<(usize, usize)> = graph
        .edges()
        .iter()
        .zip(back)
        .filter(|(e, b)| !**b && e.from != e.to)
        .map(|(e, _)| (e.from, e.to))
        .collect();
    let mut indeg = vec![0usize; n];
    for &(_, b) in &dag {
        indeg[b] += 1;
    }
    let mut layer = vec![0usize; n];
    for (i, l) in layer.iter_mut().enumerate() {
        if i != graph.start() && indeg[i] == 0 {
            *l = 1;
        }
    }
    let mut queue: VecDeque<usize> = (0..n).filter(|&i| indeg[i] == 0).collect();
    while let Some(a) = queue.pop_front() {
        for &(_, b) in dag.iter().filter(|(f, _)| *f == a) {
            layer[b] = layer[b].max(layer[a] + 1);
            indeg[b] -= 1;
            if indeg[b] == 0 {
                queue.push_back(b);
            }
        }
    }
    let goal = graph.goal();
    let last = (0..n)
        .filter(|&i| i != goal)
        .map(|i| layer[i])
        .max()
        .unwrap_or(0)
        .max(1)
        + 1;
    layer[goal] = last;
    layer
}

/// Step 3: the graph with one virtual node per layer a long edge crosses, so
/// that ordering keeps long edges clear of the nodes they pass.
struct VirtualGraph {
    /// Layer of every node, real ones first.
    layer: Vec<usize>,
    /// Edges between neighbouring layers.
    edges: Vec<(usize, usize)>,
    /// Per real edge: its virtual nodes.
    routes: Vec<Vec<usize>>,
}

impl VirtualGraph {
    fn new(graph: &TaskGraph, back: &[bool], layer: &[usize]) -> Self {
        let mut g = Self {
            layer: layer.to_vec(),
            edges: Vec::new(),
            routes: vec![Vec::new(); graph.edges().len()],
        };
        for (k, e) in graph.edges().iter().enumerate() {
            if back[k] || e.from == e.to || layer[e.to] <= layer[e.from] {
                continue;
            }
            let mut prev = e.from;
            for l in layer[e.from] + 1..layer[e.to] {
                let v = g.layer.len();
                g.layer.push(l);
                g.edges.push((prev, v));
                g.routes[k].push(v);
                prev = v;
            }
            g.edges.push((prev, e.to));
        }
        g
    }
}

/// Step 4: order within layers, by id, then four barycentre sweeps; the
/// layers and every node's rank (centred position) in its layer.
fn order(g: &VirtualGraph, last: usize) -> (Vec<Vec<usize>>, Vec<f64>) {
    let mut layers: Vec<Vec<usize>> = vec![Vec::new(); last + 1];
    for (i, &l) in g.layer.iter().enumerate() {
        layers[l].push(i);
    }
    let mut rank = vec![0.0; g.layer.len()];
    set_rank(&layers, &mut rank);
    for sweep in 0..4 {
        let forward = sweep % 2 == 0;
        let order: Vec<usize> = if forward {
            (1..=last).collect()
        } else {
            (0..last).rev().collect()
        };
        for l in order {
            let mut keyed: Vec<(f64, usize)> = layers[l]
                .iter()
                .map(|&i| (barycentre(g, &rank, i, forward), i))
                .collect();
            keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            layers[l] = keyed.into_iter().map(|(_, i)| i).collect();
            set_rank(&layers, &mut rank);
        }
    }
    (layers, rank)
}

fn set_rank(layers: &[Vec<usize>], rank: &mut [f64]) {
    for l in layers {
        for (k, &i) in l.iter().enumerate() {
            rank[i] = k as f64 - (l.len() as f64 - 1.0) / 2.0;
        }
    }
}

/// Mean rank of `i`'s neighbours in the previous (`forward`) or next layer;
/// its own rank when it has none.
fn barycentre(g: &VirtualGraph, rank: &[f64], i: usize, forward: bool) -> f64 {
    let nb: Vec<f64> = g
        .edges
        .iter()
        .filter_map(|&(a, b)| {
            let (me, other) = if forward { (b, a) } else { (a, b) };
            (me == i).then_some(rank[other])
        })
        .collect();
    if nb.is_empty() {
        rank[i]
    } else {
        nb.iter().sum::<f64>() / nb.len() as f64
    }
}
