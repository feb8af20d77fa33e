//! Online learning on a route (`spair navigate run`): one [`Supervisor`] with the
//! GP failure detector, the GP recovery policy (asking the operator for
//! demonstrations) and the simulated operator, over several laps, so that what
//! was learned on one lap is used on the next.

use super::operator::{OperatorParams, ScitosOperator};
use super::world::ScitosWorld;
use super::{NavEnv, ScitosError};
use crate::anomaly::Supervisor;
use crate::recovery::nav_gp::{
    DetectorParams, GpFailureDetector, NavGpParams, NavGpRecovery, PlaceDiagnoser,
};
use serde::{Deserialize, Serialize};

/// Online learning on a route: the supervisor with the GP detector, the GP
/// recovery (asking for demonstrations) and the operator, `laps` times.
pub fn learn_online(
    env: &NavEnv,
    route: &[String],
    laps: usize,
    window: usize,
    seed: u64,
) -> Result<(Vec<LapReport>, ScitosWorld), ScitosError> {
    let det = GpFailureDetector::new(DetectorParams {
        window,
        ..DetectorParams::default()
    })
    .map_err(|e| ScitosError::Config(e.to_string()))?;
    let mut sup: Supervisor<'_, ScitosWorld> =
        Supervisor::new(Box::new(det), Box::new(PlaceDiagnoser))
            .with_policy(Box::new(NavGpRecovery::new(NavGpParams {
                window,
                ..NavGpParams::default()
            })))
            .max_attempts(4);
    let mut op = ScitosOperator::new(OperatorParams::default(), seed ^ 0x0b5e);
    let mut laps_out = Vec::new();
    let mut last = None;
    for lap in 0..laps {
        let mut world = ScitosWorld::new(env, route, seed.wrapping_add(lap as u64 * 7919))?;
        let (n0, d0) = (op.noticed, op.demonstrations);
        let (c0, r0) = (op.confirmed, op.rejected);
        let rep = sup.run(&mut world, &mut op);
        let by = |name: &str| {
            rep.outcomes
                .iter()
                .filter(|o| o.resolved && o.attempts.iter().any(|(_, a)| matches!(a, crate::anomaly::Attempt::Resolved { action } if action.starts_with(name))))
                .count()
        };
        laps_out.push(LapReport {
            lap,
            succeeded: rep.succeeded,
            time: world.time(),
            anomalies: rep.outcomes.len(),
            noticed_by_operator: op.noticed - n0,
            detected_confirmed: op.confirmed - c0,
            detected_rejected: op.rejected - r0,
            demonstrations: op.demonstrations - d0,
            gp_recoveries: by("GP"),
        });
        last = Some(world);
    }
    let last = last.ok_or_else(|| ScitosError::Config("laps must be ≥ 1".into()))?;
    Ok((laps_out, last))
}

/// One lap of [`learn_online`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LapReport {
    /// Lap number.
    pub lap: usize,
    /// Route completed.
    pub succeeded: bool,
    /// Simulated time, s.
    pub time: f64,
    /// Anomalies handled.
    pub anomalies: usize,
    /// Failures the operator had to signal.
    pub noticed_by_operator: usize,
    /// Robot detections the operator confirmed.
    pub detected_confirmed: usize,
    /// Robot detections the operator rejected.
    pub detected_rejected: usize,
    /// Demonstrations given.
    pub demonstrations: usize,
    /// Anomalies resolved by the learned GP commands.
    pub gp_recoveries: usize,
}
