//! Stage 2: recorded runs of an edge with the nominal stack, and the training
//! and test collections of a waypoint pair.

use crate::anomaly::{Human, World};
use crate::sim::scitos::{NavEnv, OperatorParams, ScitosError, ScitosOperator, ScitosWorld};
use rayon::prelude::*;

/// One recorded run of an edge.
#[derive(Debug, Clone)]
pub struct RunRecord {
    /// Edge.
    pub route: [String; 2],
    /// Seed.
    pub seed: u64,
    /// Per step: time, skill, virtual scan.
    pub scans: Vec<(f64, String, Vec<f64>)>,
    /// Ground-truth failure onset.
    pub onset: Option<f64>,
    /// Operator's signal.
    pub notice: Option<f64>,
    /// The world at the signal.
    pub snapshot: Option<ScitosWorld>,
    /// Whether the edge was completed.
    pub succeeded: bool,
    /// True path.
    pub path: Vec<(f64, f64)>,
}

/// Drive one edge with the nominal stack until it ends or the operator signals.
pub fn record_run(env: &NavEnv, a: &str, b: &str, seed: u64) -> Result<RunRecord, ScitosError> {
    let route = [a.to_string(), b.to_string()];
    let mut world = ScitosWorld::new(env, &route, seed)?;
    let mut op = ScitosOperator::new(OperatorParams::default(), seed ^ 0x5eed);
    let mut rec = RunRecord {
        route,
        seed,
        scans: Vec::new(),
        onset: None,
        notice: None,
        snapshot: None,
        succeeded: false,
        path: Vec::new(),
    };
    while let Some(s) = world.step() {
        rec.scans.push((s.time, s.skill, s.values));
        if op.notices_failure(&world).is_some() {
            rec.notice = Some(world.time());
            rec.snapshot = Some(world.clone());
            break;
        }
    }
    rec.onset = world.failure_onset();
    if let Some(tn) = rec.notice {
        if let Some(stuck) = stuck_since(&world) {
            rec.onset = Some(rec.onset.map_or(stuck, |o| o.min(stuck)).min(tn));
        }
    }
    rec.succeeded = world.succeeded();
    rec.path = world.trace.iter().map(|t| (t.x, t.y)).collect();
    Ok(rec)
}

/// The stuck period seen in hindsight: the last time the robot was still
/// `notice_progress` farther from the goal than now (0 when it never was);
/// `None` without a trajectory.
fn stuck_since(world: &ScitosWorld) -> Option<f64> {
    let (gx, gy, _) = world.leg_goal();
    let d = |t: &crate::sim::scitos::TracePoint| (t.x - gx).hypot(t.y - gy);
    let dn = d(world.trace.last()?);
    let progress = OperatorParams::default().notice_progress;
    Some(
        world
            .trace
            .iter()
            .rev()
            .find(|t| d(t) - dn >= progress)
            .map_or(0.0, |t| t.t),
    )
}

/// Whether the collection target is met: each direction has `per_direction`
/// failures (or `total` failures overall when given).
fn target_met(runs: &[RunRecord], per_direction: Option<usize>, total: Option<usize>) -> bool {
    let f = |d: usize| {
        runs.iter()
            .enumerate()
            .filter(|(i, r)| i % 2 == d && r.notice.is_some())
            .count()
    };
    match (per_direction, total) {
        (Some(k), _) => f(0) >= k && f(1) >= k,
        (None, Some(t)) => f(0) + f(1) >= t,
        (None, None) => true,
    }
}

/// Runs alternating the directions of `pair` until each direction has
/// `per_direction` failures (or `total` failures overall when given), at most
/// `cap` runs. Deterministic (runs are simulated in parallel in batches).
pub fn collect_runs(
    env: &NavEnv,
    pair: &(String, String),
    seed_base: u64,
    per_direction: Option<usize>,
    total: Option<usize>,
    cap: usize,
) -> Result<Vec<RunRecord>, ScitosError> {
    let mut out: Vec<RunRecord> = Vec::new();
    let done = |runs: &[RunRecord]| target_met(runs, per_direction, total);
    while !done(&out) && out.len() < cap {
        let start = out.len();
        let batch: Vec<usize> = (start..(start + 8).min(cap)).collect();
        let recs: Result<Vec<_>, _> = batch
            .par_iter()
            .map(|&i| {
                let (a, b) = if i % 2 == 0 {
                    (&pair.0, &pair.1)
                } else {
                    (&pair.1, &pair.0)
                };
                record_run(env, a, b, seed_base + i as u64)
            })
            .collect();
        out.extend(recs?);
    }
    // Trim the runs after the point where the target was met (keeps the
    // collection independent of the batch size).
    let mut n = out.len();
    while n > 0 && done(&out[..n - 1]) {
        n -= 1;
    }
    out.truncate(n);
    Ok(out)
}
