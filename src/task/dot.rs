//! Graphviz DOT export of a [`TaskGraph`]: milestones as circles (the goal a double
//! circle), behaviours as boxes, exploring nodes as dashed orange boxes, edges
//! labelled `count (frequency)`.

use super::graph::{Milestone, NodeKind, TaskGraph};

/// Escape a string for a double-quoted DOT identifier.
fn quote(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// Edge label: the count and the transition frequency in percent.
pub fn edge_label(graph: &TaskGraph, from: usize, to: usize) -> String {
    let c = graph.count(from, to);
    format!("{c} ({:.0}%)", 100.0 * graph.frequency(from, to))
}

/// The graph in Graphviz DOT (left-to-right layout).
pub fn to_dot(graph: &TaskGraph) -> String {
    let mut s = String::from("digraph task {\n  rankdir=LR;\n  node [fontname=\"sans-serif\"];\n");
    for (i, n) in graph.nodes().iter().enumerate() {
        let attrs = match n.kind {
            NodeKind::Milestone(Milestone::Start) => {
                "shape=circle, style=filled, fillcolor=\"#c8e6c9\""
            }
            NodeKind::Milestone(Milestone::Goal) => {
                "shape=doublecircle, style=filled, fillcolor=\"#bbdefb\""
            }
            NodeKind::Behaviour { .. } => {
                "shape=box, style=\"rounded,filled\", fillcolor=\"#eeeeee\""
            }
            NodeKind::Exploring { .. } => {
                "shape=box, style=\"dashed,filled\", fillcolor=\"#ffe0b2\""
            }
        };
        s.push_str(&format!("  n{i} [label={}, {attrs}];\n", quote(&n.label)));
    }
    for e in graph.edges() {
        let style = if e.count == 0 { ", style=dashed" } else { "" };
        s.push_str(&format!(
            "  n{} -> n{} [label={}{style}];\n",
            e.from,
            e.to,
            quote(&edge_label(graph, e.from, e.to))
        ));
    }
    s.push_str("}\n");
    s
}
