//! A self-drawn SVG of the task graph (no external `dot`): a layered left-to-right
//! layout, milestones as circles, behaviours as boxes, exploring nodes as orange
//! boxes, arrows labelled `count (frequency)` as in the IMP book's Fig. 6.8.
//!
//! **Layout** (the first two steps of Sugiyama's method). Cycles are broken by
//! ignoring the back edges of a depth-first search from the start; the layer of a
//! node is then its longest-path distance from the start in the remaining acyclic
//! graph, and the goal sits alone in the last layer. Within a layer, nodes are ordered by four sweeps of the barycentre heuristic (mean
//! position of their neighbours in the previous / next layer), with a virtual node
//! per crossed layer for long edges, which are drawn through those way points.
//! Forward edges are straight; backward and two-way edges are drawn as quadratic
//! curves bent to their left so both directions stay apart.

use super::graph::TaskGraph;
#[cfg(feature = "plot")]
use super::{
    dot::edge_label,
    graph::{Milestone, NodeKind},
    TaskError,
};
#[cfg(feature = "plot")]
use plotters::prelude::*;
#[cfg(feature = "plot")]
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::VecDeque;

/// Horizontal distance between layers, in pixels.
const DX: f64 = 190.0;
/// Vertical distance between nodes of a layer, in pixels.
const DY: f64 = 110.0;
/// Margin around the drawing, in pixels.
const MARGIN: f64 = 80.0;
/// Radius of a milestone circle.
#[cfg(feature = "plot")]
const RADIUS: f64 = 26.0;
/// Half-width and half-height of a behaviour box.
#[cfg(feature = "plot")]
const HALF_BOX: (f64, f64) = (58.0, 20.0);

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
    let n = graph.nodes().len();
    let goal = graph.goal();
    // 1. Break cycles: depth-first search from the start (then from any node not yet
    //    visited); an edge to a node on the DFS stack is a back edge and is ignored.
    let mut state = vec![0u8; n]; // 0 new, 1 on stack, 2 done
    let mut back = vec![false; graph.edges().len()];
    let roots = std::iter::once(graph.start()).chain(0..n);
    for root in roots {
        if state[root] != 0 {
            continue;
        }
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        state[root] = 1;
        while let Some(&mut (v, ref mut next)) = stack.last_mut() {
            let edges = graph.edges();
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
    // 2. Longest-path layering of the remaining DAG (Kahn's order); the goal alone
    //    in the last layer, nodes without predecessor (other than start) in layer 1.
    let dag: Vec<(usize, usize)> = graph
        .edges()
        .iter()
        .zip(&back)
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
    let last = (0..n)
        .filter(|&i| i != goal)
        .map(|i| layer[i])
        .max()
        .unwrap_or(0)
        .max(1)
        + 1;
    layer[goal] = last;
    // 3. Long edges get one virtual node per layer they cross, so that ordering
    //    keeps them clear of the nodes they pass and they are drawn around them.
    let mut vlayer = layer.clone();
    let mut vedges: Vec<(usize, usize)> = Vec::new();
    let mut routes = vec![Vec::new(); graph.edges().len()];
    for (k, e) in graph.edges().iter().enumerate() {
        if back[k] || e.from == e.to || layer[e.to] <= layer[e.from] {
            continue;
        }
        let mut prev = e.from;
        for l in layer[e.from] + 1..layer[e.to] {
            let v = vlayer.len();
            vlayer.push(l);
            vedges.push((prev, v));
            routes[k].push(v);
            prev = v;
        }
        vedges.push((prev, e.to));
    }
    let m = vlayer.len();
    // 4. Order within layers: by id, then four barycentre sweeps.
    let mut layers: Vec<Vec<usize>> = vec![Vec::new(); last + 1];
    for (i, &l) in vlayer.iter().enumerate() {
        layers[l].push(i);
    }
    let mut rank = vec![0.0; m];
    let set_rank = |layers: &Vec<Vec<usize>>, rank: &mut Vec<f64>| {
        for l in layers {
            for (k, &i) in l.iter().enumerate() {
                rank[i] = k as f64 - (l.len() as f64 - 1.0) / 2.0;
            }
        }
    };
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
                .map(|&i| {
                    let nb: Vec<f64> = vedges
                        .iter()
                        .filter_map(|&(a, b)| {
                            let (me, other) = if forward { (b, a) } else { (a, b) };
                            (me == i).then_some(rank[other])
                        })
                        .collect();
                    let key = if nb.is_empty() {
                        rank[i]
                    } else {
                        nb.iter().sum::<f64>() / nb.len() as f64
                    };
                    (key, i)
                })
                .collect();
            keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            layers[l] = keyed.into_iter().map(|(_, i)| i).collect();
            set_rank(&layers, &mut rank);
        }
    }
    let widest = layers.iter().map(Vec::len).max().unwrap_or(1).max(1);
    let width = 2.0 * MARGIN + last as f64 * DX;
    let height = (2.0 * MARGIN + (widest as f64 - 1.0) * DY + 40.0).max(260.0);
    let at = |i: usize| (MARGIN + vlayer[i] as f64 * DX, height / 2.0 + rank[i] * DY);
    let position = (0..n).map(at).collect();
    let routes = routes
        .iter()
        .map(|r| r.iter().map(|&v| at(v)).collect())
        .collect();
    Layout {
        layer,
        position,
        routes,
        size: (width.ceil() as u32, height.ceil() as u32),
    }
}

/// Is `p` inside the drawn shape of node `i` (centre `c`), with a few pixels' slack?
#[cfg(feature = "plot")]
fn inside(graph: &TaskGraph, i: usize, c: (f64, f64), p: (f64, f64)) -> bool {
    let (dx, dy) = (p.0 - c.0, p.1 - c.1);
    match graph.nodes()[i].kind {
        NodeKind::Milestone(_) => dx * dx + dy * dy <= (RADIUS + 5.0).powi(2),
        _ => dx.abs() <= HALF_BOX.0 + 3.0 && dy.abs() <= HALF_BOX.1 + 3.0,
    }
}

#[cfg(feature = "plot")]
fn px(p: (f64, f64)) -> (i32, i32) {
    (p.0.round() as i32, p.1.round() as i32)
}

/// Render the graph as an SVG document.
#[cfg(feature = "plot")]
pub fn to_svg(graph: &TaskGraph) -> Result<String, TaskError> {
    let lay = layout(graph);
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, lay.size).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| TaskError::Plot(e.to_string());
        root.fill(&WHITE).map_err(err)?;
        let font = |size: f64| {
            ("sans-serif", size)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Center))
        };
        let edge_colour = RGBColor(80, 80, 80);
        // Edges first, nodes on top.
        for (k, e) in graph.edges().iter().enumerate() {
            let (a, b) = (lay.position[e.from], lay.position[e.to]);
            let label = edge_label(graph, e.from, e.to);
            let stroke = if e.count == 0 {
                RGBColor(230, 120, 0).stroke_width(2)
            } else {
                edge_colour.stroke_width(2)
            };
            if e.from == e.to {
                let top = (a.0, a.1 - HALF_BOX.1 - 14.0);
                root.draw(&Circle::new(px(top), 14, stroke)).map_err(err)?;
                root.draw(&Text::new(label, px((top.0, top.1 - 24.0)), font(16.0)))
                    .map_err(err)?;
                continue;
            }
            let route = &lay.routes[k];
            let reverse = graph
                .edges()
                .iter()
                .any(|o| o.from == e.to && o.to == e.from);
            let curved = route.is_empty() && (reverse || lay.layer[e.to] <= lay.layer[e.from]);
            // The path: a Bézier bent to the left for back / two-way edges, else the
            // straight segments through the route's way points.
            let path: Vec<(f64, f64)> = if curved {
                let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                let len = (dx * dx + dy * dy).sqrt().max(1.0);
                let bend = 0.25 * len.max(120.0);
                // Left normal of the direction of travel (screen y points down).
                let c = (
                    (a.0 + b.0) / 2.0 + dy / len * bend,
                    (a.1 + b.1) / 2.0 - dx / len * bend,
                );
                (0..=64)
                    .map(|i| {
                        let t = i as f64 / 64.0;
                        let u = 1.0 - t;
                        (
                            u * u * a.0 + 2.0 * u * t * c.0 + t * t * b.0,
                            u * u * a.1 + 2.0 * u * t * c.1 + t * t * b.1,
                        )
                    })
                    .collect()
            } else {
                let corners: Vec<(f64, f64)> = std::iter::once(a)
                    .chain(route.iter().copied())
                    .chain(std::iter::once(b))
                    .collect();
                let mut p = Vec::new();
                for w in corners.windows(2) {
                    for i in 0..32 {
                        let t = i as f64 / 32.0;
                        p.push((
                            w[0].0 + t * (w[1].0 - w[0].0),
                            w[0].1 + t * (w[1].1 - w[0].1),
                        ));
                    }
                }
                p.push(b);
                p
            };
            let mid = path[path.len() / 2];
            let pts: Vec<(f64, f64)> = path
                .iter()
                .copied()
                .filter(|&p| !inside(graph, e.from, a, p) && !inside(graph, e.to, b, p))
                .collect();
            if pts.len() >= 2 {
                root.draw(&PathElement::new(
                    pts.iter().map(|&p| px(p)).collect::<Vec<_>>(),
                    stroke,
                ))
                .map_err(err)?;
                let tip = pts[pts.len() - 1];
                let back = pts[pts.len().saturating_sub(4)];
                let (ux, uy) = (tip.0 - back.0, tip.1 - back.1);
                let ul = (ux * ux + uy * uy).sqrt().max(1e-9);
                let (ux, uy) = (ux / ul, uy / ul);
                let head = [
                    tip,
                    (tip.0 - 11.0 * ux - 5.0 * uy, tip.1 - 11.0 * uy + 5.0 * ux),
                    (tip.0 - 11.0 * ux + 5.0 * uy, tip.1 - 11.0 * uy - 5.0 * ux),
                ];
                let fill = if e.count == 0 {
                    RGBColor(230, 120, 0)
                } else {
                    edge_colour
                };
                root.draw(&Polygon::new(
                    head.iter().map(|&p| px(p)).collect::<Vec<_>>(),
                    fill.filled(),
                ))
                .map_err(err)?;
            }
            let w = 7.0 * label.len() as f64 / 2.0 + 4.0;
            root.draw(&Rectangle::new(
                [px((mid.0 - w, mid.1 - 9.0)), px((mid.0 + w, mid.1 + 9.0))],
                WHITE.mix(0.85).filled(),
            ))
            .map_err(err)?;
            root.draw(&Text::new(label, px(mid), font(16.0)))
                .map_err(err)?;
        }
        for (i, n) in graph.nodes().iter().enumerate() {
            let c = lay.position[i];
            let (fill, border) = match n.kind {
                NodeKind::Milestone(Milestone::Start) => {
                    (RGBColor(200, 230, 201), RGBColor(46, 125, 50))
                }
                NodeKind::Milestone(Milestone::Goal) => {
                    (RGBColor(187, 222, 251), RGBColor(21, 101, 192))
                }
                NodeKind::Behaviour { .. } => (RGBColor(238, 238, 238), RGBColor(66, 66, 66)),
                NodeKind::Exploring { .. } => (RGBColor(255, 224, 178), RGBColor(230, 120, 0)),
            };
            match n.kind {
                NodeKind::Milestone(m) => {
                    let r = RADIUS as i32;
                    root.draw(&Circle::new(px(c), r, fill.filled()))
                        .map_err(err)?;
                    root.draw(&Circle::new(px(c), r, border.stroke_width(2)))
                        .map_err(err)?;
                    if m == Milestone::Goal {
                        root.draw(&Circle::new(px(c), r - 5, border.stroke_width(1)))
                            .map_err(err)?;
                    }
                }
                _ => {
                    let corners = [
                        px((c.0 - HALF_BOX.0, c.1 - HALF_BOX.1)),
                        px((c.0 + HALF_BOX.0, c.1 + HALF_BOX.1)),
                    ];
                    root.draw(&Rectangle::new(corners, fill.filled()))
                        .map_err(err)?;
                    root.draw(&Rectangle::new(corners, border.stroke_width(2)))
                        .map_err(err)?;
                }
            }
            root.draw(&Text::new(n.label.clone(), px(c), font(17.0)))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(buf)
}
