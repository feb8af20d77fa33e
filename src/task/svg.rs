//! A self-drawn SVG of the task graph (no external `dot`) on the layered layout
//! of [`super::layout`]: milestones as circles, behaviours as boxes, exploring
//! nodes as orange boxes, arrows labelled `count (frequency)` as in the IMP
//! book's Fig. 6.8. Forward edges are straight (through the way points of long
//! edges); backward and two-way edges are drawn as quadratic curves bent to
//! their left so both directions stay apart.

pub use super::layout::{layout, Layout};
#[cfg(feature = "plot")]
use super::{
    dot::edge_label,
    graph::{Edge, Milestone, NodeKind, TaskGraph},
    TaskError,
};
#[cfg(feature = "plot")]
use plotters::coord::Shift;
#[cfg(feature = "plot")]
use plotters::prelude::*;
#[cfg(feature = "plot")]
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Radius of a milestone circle.
#[cfg(feature = "plot")]
const RADIUS: f64 = 26.0;
/// Half-width and half-height of a behaviour box.
#[cfg(feature = "plot")]
const HALF_BOX: (f64, f64) = (58.0, 20.0);
/// Grey of ordinary edges.
#[cfg(feature = "plot")]
const EDGE: RGBColor = RGBColor(80, 80, 80);
/// Orange of edges never taken (to and from exploring nodes).
#[cfg(feature = "plot")]
const UNTAKEN: RGBColor = RGBColor(230, 120, 0);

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
        root.fill(&WHITE).map_err(plot_error)?;
        // Edges first, nodes on top.
        for (k, e) in graph.edges().iter().enumerate() {
            draw_edge(&root, graph, &lay, k, e)?;
        }
        for i in 0..graph.nodes().len() {
            draw_node(&root, graph, lay.position[i], i)?;
        }
        root.present().map_err(plot_error)?;
    }
    Ok(buf)
}

#[cfg(feature = "plot")]
type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

#[cfg(feature = "plot")]
fn plot_error<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> TaskError {
    TaskError::Plot(e.to_string())
}

#[cfg(feature = "plot")]
fn font(size: f64) -> TextStyle<'static> {
    ("sans-serif", size)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Center))
}

/// Edge `k` (`e`): a loop above its node, or its path with an arrow head, and
/// its label on a white patch at the middle.
#[cfg(feature = "plot")]
fn draw_edge(
    root: &Area,
    graph: &TaskGraph,
    lay: &Layout,
    k: usize,
    e: &Edge,
) -> Result<(), TaskError> {
    let (a, b) = (lay.position[e.from], lay.position[e.to]);
    let label = edge_label(graph, e.from, e.to);
    let colour = if e.count == 0 { UNTAKEN } else { EDGE };
    let stroke = colour.stroke_width(2);
    if e.from == e.to {
        let top = (a.0, a.1 - HALF_BOX.1 - 14.0);
        root.draw(&Circle::new(px(top), 14, stroke))
            .map_err(plot_error)?;
        root.draw(&Text::new(label, px((top.0, top.1 - 24.0)), font(16.0)))
            .map_err(plot_error)?;
        return Ok(());
    }
    let route = &lay.routes[k];
    let reverse = graph
        .edges()
        .iter()
        .any(|o| o.from == e.to && o.to == e.from);
    let curved = route.is_empty() && (reverse || lay.layer[e.to] <= lay.layer[e.from]);
    let path = if curved {
        bent_path(a, b)
    } else {
        straight_path(a, route, b)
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
        .map_err(plot_error)?;
        let head = arrow_head(pts[pts.len() - 1], pts[pts.len().saturating_sub(4)]);
        root.draw(&Polygon::new(
            head.iter().map(|&p| px(p)).collect::<Vec<_>>(),
            colour.filled(),
        ))
        .map_err(plot_error)?;
    }
    let w = 7.0 * label.len() as f64 / 2.0 + 4.0;
    root.draw(&Rectangle::new(
        [px((mid.0 - w, mid.1 - 9.0)), px((mid.0 + w, mid.1 + 9.0))],
        WHITE.mix(0.85).filled(),
    ))
    .map_err(plot_error)?;
    root.draw(&Text::new(label, px(mid), font(16.0)))
        .map_err(plot_error)?;
    Ok(())
}

/// A quadratic Bézier from `a` to `b` bent to the left of the direction of
/// travel (screen y points down), 65 points.
#[cfg(feature = "plot")]
fn bent_path(a: (f64, f64), b: (f64, f64)) -> Vec<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len = (dx * dx + dy * dy).sqrt().max(1.0);
    let bend = 0.25 * len.max(120.0);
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
}

/// Straight segments from `a` through the way points `route` to `b`, 32
/// points per segment.
#[cfg(feature = "plot")]
fn straight_path(a: (f64, f64), route: &[(f64, f64)], b: (f64, f64)) -> Vec<(f64, f64)> {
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
}

/// The triangle of an arrow ending at `tip`, coming from `back`.
#[cfg(feature = "plot")]
fn arrow_head(tip: (f64, f64), back: (f64, f64)) -> [(f64, f64); 3] {
    let (ux, uy) = (tip.0 - back.0, tip.1 - back.1);
    let ul = (ux * ux + uy * uy).sqrt().max(1e-9);
    let (ux, uy) = (ux / ul, uy / ul);
    [
        tip,
        (tip.0 - 11.0 * ux - 5.0 * uy, tip.1 - 11.0 * uy + 5.0 * ux),
        (tip.0 - 11.0 * ux + 5.0 * uy, tip.1 - 11.0 * uy - 5.0 * ux),
    ]
}

/// Node `i` at `c`: a circle (a double one for the goal) or a box, and its label.
#[cfg(feature = "plot")]
fn draw_node(root: &Area, graph: &TaskGraph, c: (f64, f64), i: usize) -> Result<(), TaskError> {
    let n = &graph.nodes()[i];
    let (fill, border) = match n.kind {
        NodeKind::Milestone(Milestone::Start) => (RGBColor(200, 230, 201), RGBColor(46, 125, 50)),
        NodeKind::Milestone(Milestone::Goal) => (RGBColor(187, 222, 251), RGBColor(21, 101, 192)),
        NodeKind::Behaviour { .. } => (RGBColor(238, 238, 238), RGBColor(66, 66, 66)),
        NodeKind::Exploring { .. } => (RGBColor(255, 224, 178), UNTAKEN),
    };
    if let NodeKind::Milestone(m) = n.kind {
        let r = RADIUS as i32;
        root.draw(&Circle::new(px(c), r, fill.filled()))
            .map_err(plot_error)?;
        root.draw(&Circle::new(px(c), r, border.stroke_width(2)))
            .map_err(plot_error)?;
        if m == Milestone::Goal {
            root.draw(&Circle::new(px(c), r - 5, border.stroke_width(1)))
                .map_err(plot_error)?;
        }
    } else {
        let corners = [
            px((c.0 - HALF_BOX.0, c.1 - HALF_BOX.1)),
            px((c.0 + HALF_BOX.0, c.1 + HALF_BOX.1)),
        ];
        root.draw(&Rectangle::new(corners, fill.filled()))
            .map_err(plot_error)?;
        root.draw(&Rectangle::new(corners, border.stroke_width(2)))
            .map_err(plot_error)?;
    }
    root.draw(&Text::new(n.label.clone(), px(c), font(17.0)))
        .map_err(plot_error)?;
    Ok(())
}
