//! Stage 4: demonstrations from the training failure states, the GP regressor
//! fitted on them, and the recovery of every test failure (the recovery curve
//! and the nominal-stack baseline).

use super::report::{RecoveryPoint, TrialTrace};
use super::runs::RunRecord;
use super::NavExperimentError;
use crate::anomaly::{Anomaly, Attempt, Detector, Observation, Outcome, Supervisor, World};
use crate::recovery::nav2::Nav2Recovery;
use crate::recovery::nav_gp::{
    place_of, NavDemonstration, NavGpParams, NavGpRecovery, PlaceDiagnoser, VarianceGate,
};
use crate::sim::scitos::{Driver, OperatorParams, ScitosOperator, ScitosWorld};
use rayon::prelude::*;
use std::time::Instant;

/// The regressor's scan window, variance gate and inducing inputs (`None`:
/// the policy's default).
pub type RegressorChoice = (usize, VarianceGate, Option<usize>);

/// A driven path: positions `(x, y)`, m.
pub type Path = Vec<(f64, f64)>;

/// The operator's teleoperated demonstrations from the failure states of (at
/// most `max_demos` of) the training failure runs.
pub fn demonstrate(train_fail: &[&RunRecord], max_demos: usize) -> Vec<NavDemonstration> {
    train_fail
        .par_iter()
        .take(max_demos)
        .filter_map(|r| {
            let mut w = r.snapshot.clone()?;
            let mut op = ScitosOperator::new(OperatorParams::default(), r.seed ^ 0xde30);
            op.teleoperate(&mut w)
        })
        .collect()
}

/// A recovery policy fitted on demonstrations, with what the report shows of
/// its regressor.
#[derive(Debug, Clone)]
pub struct FittedRecovery {
    /// The policy (asking disabled), holding the regressor of the place.
    pub policy: NavGpRecovery,
    /// Fit time (with ML-II), s.
    pub fit_seconds: f64,
    /// Training samples of the regressor.
    pub training_points: usize,
    /// Fitted length-scale.
    pub length_scale: f64,
    /// Fitted noise σ (normalised).
    pub noise_std: f64,
    /// Variance threshold in force.
    pub tau: f64,
}

/// Fit the GP recovery of the demonstrations' place (non-empty `demos`), with
/// demonstrations on request disabled, for a scan window and variance gate.
pub fn train_regressor(
    demos: &[NavDemonstration],
    (window, gate, n_inducing): RegressorChoice,
    (n_rays, range): (usize, f64),
) -> Result<FittedRecovery, NavExperimentError> {
    let mut params = NavGpParams::default()
        .window(window)
        .gate(gate)
        .ask_human(false);
    if let Some(m) = n_inducing {
        params = params.n_inducing(m);
    }
    let mut policy = NavGpRecovery::new(params.check().map_err(NavExperimentError::Recovery)?);
    let t0 = Instant::now();
    let fitted = policy
        .fit_demonstrations(demos, n_rays, range)
        .map_err(NavExperimentError::Recovery)?;
    let fit_seconds = t0.elapsed().as_secs_f64();
    let training_points = fitted.gp.n_train();
    let (length_scale, noise_std) = (fitted.gp.kernel().length_scale, fitted.gp.noise_std());
    let tau = fitted.tau;
    let place = demos
        .first()
        .map(|d| place_of(&d.skill))
        .unwrap_or_default();
    policy.set_place(&place, demos.to_vec(), fitted);
    Ok(FittedRecovery {
        policy,
        fit_seconds,
        training_points,
        length_scale,
        noise_std,
        tau,
    })
}

/// A detector that never fires (the operator signals every failure).
struct OperatorOnly;

impl Detector for OperatorOnly {
    fn observe(&mut self, _obs: Observation<'_>) -> Option<Anomaly> {
        None
    }
    fn reset(&mut self) {}
}

/// The operator's anomaly at a recorded failure.
fn noticed_anomaly(world: &ScitosWorld) -> Anomaly {
    Anomaly::noticed_by_human(world.time(), world.skill(), world.leg_time(), Vec::new())
}

/// How a learned recovery from a test failure ended (the report counts them).
pub fn recovery_end(outcome: &Outcome, ok: bool) -> &'static str {
    let first = outcome.attempts.first().map(|(_, a)| a);
    match (first, ok) {
        (Some(Attempt::Escalate { reason }), _) if reason.contains("after 0 steps") => {
            "unsure_at_once"
        }
        (Some(Attempt::Escalate { .. }), _) => "unsure_before_progress",
        (Some(Attempt::Resolved { action }), true) if action.contains("reached the goal") => {
            "gp_reached_goal"
        }
        (Some(Attempt::Resolved { .. }), true) => "stack_finished_after_hand_back",
        (Some(Attempt::Resolved { .. }), false) => "stack_failed_after_hand_back",
        _ => "other",
    }
}

/// A recovered test failure: the trial's trace and the path the learned
/// policy drove.
pub type Recovered = (TrialTrace, Vec<(f64, f64)>);

/// Bumper stops since the world's count was `before`.
fn collisions_by(world: &ScitosWorld, before: usize) -> usize {
    world.collisions.saturating_sub(before)
}

/// An outcome's attempts as the policies reported them.
fn attempts_of(outcome: &Outcome) -> Vec<String> {
    outcome
        .attempts
        .iter()
        .map(|(_, a)| format!("{a:?}"))
        .collect()
}

/// Distance from the believed pose to the edge's goal, m.
fn goal_distance(world: &ScitosWorld) -> f64 {
    let (x, y, _) = world.believed_pose();
    let (gx, gy, _) = world.leg_goal();
    (gx - x).hypot(gy - y)
}

/// Recover one test failure from its failure state with `policy` through the
/// [`Supervisor`] (demonstrations disabled), then let the stack finish the
/// route: the trial's trace ([`TrialTrace`]) and the path the recovery drove.
/// `None` for a run without a failure state.
pub fn recover_failure(policy: &NavGpRecovery, run: &RunRecord) -> Option<Recovered> {
    let mut world = run.snapshot.clone()?;
    let start = world.trace.len();
    let start_leg_time = world.leg_time();
    let edge = world.skill();
    let mut op = ScitosOperator::new(
        OperatorParams {
            allow_demonstrations: false,
            ..OperatorParams::default()
        },
        run.seed ^ 0xe7a1,
    );
    let mut sup: Supervisor<'_, ScitosWorld> =
        Supervisor::new(Box::new(OperatorOnly), Box::new(PlaceDiagnoser))
            .with_policy(Box::new(policy.clone()))
            .max_attempts(3);
    let c0 = world.collisions;
    let outcome = sup.handle(noticed_anomaly(&world), &mut world, &mut op);
    let learned_collisions = collisions_by(&world, c0);
    let c1 = world.collisions;
    let (ok, refailures, last_attempts) = if outcome.resolved {
        let rep = sup.run(&mut world, &mut op);
        (
            rep.succeeded || (world.succeeded() && !rep.aborted),
            rep.outcomes.len(),
            rep.outcomes.last().map(attempts_of).unwrap_or_default(),
        )
    } else {
        (false, 0, Vec::new())
    };
    let dt = world.env().cfg.dt;
    let learned: Vec<(f64, f64)> = world.trace[start..]
        .iter()
        .filter(|t| t.driver == Driver::Recovery)
        .map(|t| (t.x, t.y))
        .collect();
    let trace = TrialTrace {
        seed: run.seed,
        edge,
        ok,
        end: recovery_end(&outcome, ok).to_string(),
        attempts: attempts_of(&outcome),
        start_leg_time,
        learned_seconds: learned.len() as f64 * dt,
        learned_collisions,
        stack_collisions: collisions_by(&world, c1),
        refailures,
        end_leg_time: world.leg_time(),
        timed_out: !ok && world.leg_time() > world.env().cfg.leg_timeout,
        last_learned_at: learned.last().copied(),
        end_at: world.trace.last().map(|t| (t.x, t.y)),
        end_mode: format!("{:?}", world.mode()),
        end_goal_distance: goal_distance(&world),
        last_attempts,
    };
    Some((trace, learned))
}

/// One point of the recovery curve, and the recovered paths: the first `m`
/// demonstrations' regressor recovering every test failure.
pub fn evaluate_recovery(
    demos: &[NavDemonstration],
    m: usize,
    test_fail: &[&RunRecord],
    window: RegressorChoice,
    scans: (usize, f64),
) -> Result<(RecoveryPoint, Vec<Path>), NavExperimentError> {
    let fitted = train_regressor(&demos[..m], window, scans)?;
    let results: Vec<Recovered> = test_fail
        .par_iter()
        .filter_map(|r| recover_failure(&fitted.policy, r))
        .collect();
    let successes = results.iter().filter(|r| r.0.ok).count();
    let mut ends = std::collections::BTreeMap::new();
    for r in &results {
        *ends.entry(r.0.end.clone()).or_insert(0) += 1;
    }
    let point = RecoveryPoint {
        demonstrations: m,
        training_points: fitted.training_points,
        successes,
        runs: test_fail.len(),
        success: successes as f64 / test_fail.len().max(1) as f64,
        fit_seconds: fitted.fit_seconds,
        length_scale: fitted.length_scale,
        noise_std: fitted.noise_std,
        tau: fitted.tau,
        ends,
        trials: results.iter().map(|r| r.0.clone()).collect(),
    };
    Ok((point, results.into_iter().map(|r| r.1).collect()))
}

/// The recovery curve over `sizes` (sizes of 0 or above the demonstrations
/// available are skipped), with the recovered paths of the largest model.
pub fn recovery_curve(
    demos: &[NavDemonstration],
    test_fail: &[&RunRecord],
    sizes: &[usize],
    window: RegressorChoice,
    scans: (usize, f64),
) -> Result<(Vec<RecoveryPoint>, Vec<Path>), NavExperimentError> {
    let largest = sizes.iter().filter(|&&k| k <= demos.len()).max();
    let mut curve = Vec::new();
    let mut recovered_paths = Vec::new();
    for &m in sizes {
        if m > demos.len() || m == 0 {
            continue;
        }
        let (point, paths) = evaluate_recovery(demos, m, test_fail, window, scans)?;
        if Some(&m) == largest {
            recovered_paths = paths;
        }
        curve.push(point);
    }
    Ok((curve, recovered_paths))
}

/// nav2's default recovery from each test failure's state, through the
/// [`Supervisor`] as the learned policy: the share of test failures whose
/// route is then completed.
pub fn nav2_success(test_fail: &[&RunRecord]) -> f64 {
    let ok = test_fail
        .par_iter()
        .filter(|r| {
            r.snapshot.clone().is_some_and(|mut world| {
                let mut op = ScitosOperator::new(
                    OperatorParams {
                        allow_demonstrations: false,
                        ..OperatorParams::default()
                    },
                    r.seed ^ 0xe7a1,
                );
                let mut sup: Supervisor<'_, ScitosWorld> =
                    Supervisor::new(Box::new(OperatorOnly), Box::new(PlaceDiagnoser))
                        .with_policy(Box::new(Nav2Recovery::default()))
                        .max_attempts(1);
                let outcome = sup.handle(noticed_anomaly(&world), &mut world, &mut op);
                outcome.resolved && {
                    let rep = sup.run(&mut world, &mut op);
                    rep.succeeded || (world.succeeded() && !rep.aborted)
                }
            })
        })
        .count();
    ok as f64 / test_fail.len().max(1) as f64
}

/// The baseline: the share of test failures the nominal stack, left alone
/// from the failure state, still completes.
pub fn baseline_success(test_fail: &[&RunRecord]) -> f64 {
    let ok = test_fail
        .par_iter()
        .filter(|r| {
            r.snapshot.clone().is_some_and(|mut w| {
                while w.step().is_some() {}
                w.succeeded()
            })
        })
        .count();
    ok as f64 / test_fail.len().max(1) as f64
}
