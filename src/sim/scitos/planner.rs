//! The global planner: A* over the 8-connected cells of the global costmap, with
//! navfn's cost model (Konolige's gradient planner as in ROS `navfn` /
//! `global_planner`): a cell costs `neutral + factor · c` per unit length where `c`
//! is its costmap cost, so that paths keep away from obstacles; cells at or above
//! [`INSCRIBED`] (the robot would touch an obstacle) are impassable.

use crate::nav::costmap::{Costmap, INSCRIBED, NO_INFORMATION};
use pathfinding::prelude::astar;

/// navfn's `neutral_cost` (per cell step, scaled by 1000 here).
const NEUTRAL: u64 = 50;
/// navfn's `cost_factor` (× 1000 / 1000).
const FACTOR: f64 = 3.0;

/// Shortest path (world points, start and goal included) on `costmap` from
/// `start` to `goal`; `None` if none exists. The start and goal cells may be
/// inscribed (the robot may start close to a wall or be sent close to one).
pub fn plan_path(
    costmap: &Costmap,
    start: (f64, f64),
    goal: (f64, f64),
) -> Option<Vec<(f64, f64)>> {
    let s = costmap.world_to_cell(start.0, start.1)?;
    let g = costmap.world_to_cell(goal.0, goal.1)?;
    let geo = costmap.geometry;
    let passable = |c: (usize, usize)| {
        let cost = costmap.cost(c.0, c.1).unwrap_or(NO_INFORMATION);
        c == s || c == g || (cost < INSCRIBED && cost != NO_INFORMATION)
    };
    let step_cost = |c: (usize, usize), diag: bool| {
        let cost = costmap.cost(c.0, c.1).unwrap_or(0) as f64;
        let per = NEUTRAL as f64 + FACTOR * cost;
        (per * if diag { 1414.0 } else { 1000.0 }) as u64
    };
    let (path, _) = astar(
        &s,
        |&(x, y)| {
            let mut out = Vec::with_capacity(8);
            for dy in -1isize..=1 {
                for dx in -1isize..=1 {
                    if dx == 0 && dy == 0 {
                        continue;
                    }
                    let (nx, ny) = (x as isize + dx, y as isize + dy);
                    if nx < 0 || ny < 0 || nx as usize >= geo.width || ny as usize >= geo.height {
                        continue;
                    }
                    let n = (nx as usize, ny as usize);
                    if passable(n) {
                        out.push((n, step_cost(n, dx != 0 && dy != 0)));
                    }
                }
            }
            out
        },
        |&(x, y)| {
            let (dx, dy) = ((x as i64 - g.0 as i64).abs(), (y as i64 - g.1 as i64).abs());
            let (mn, mx) = (dx.min(dy) as u64, dx.max(dy) as u64);
            NEUTRAL * (1414 * mn + 1000 * (mx - mn))
        },
        |&c| c == g,
    )?;
    let mut pts: Vec<(f64, f64)> = path
        .iter()
        .map(|&(x, y)| costmap.cell_to_world(x, y))
        .collect();
    if let Some(first) = pts.first_mut() {
        *first = start;
    }
    if let Some(last) = pts.last_mut() {
        *last = goal;
    }
    Some(pts)
}
