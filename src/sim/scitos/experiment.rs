//! The experiments of Del Duchetto et al. (RA-L 2018, § V) on the simulated
//! Scitos: failure detection (sensitivity and precision against the number of
//! failure observations) and recovery (success against the number of
//! demonstrations), per waypoint pair, in both directions.
//!
//! Protocol (every number from seeded simulation, nothing scripted):
//! 1. **Runs.** An edge is driven by the nominal stack from near its first
//!    waypoint; the operator signals a failure when the robot stops progressing
//!    ([`ScitosOperator::not_progressing`], after a reaction time). Training runs
//!    (seeds `seed·10⁶ + i`) and test runs (`seed·10⁶ + 500 000 + i`) alternate the
//!    two directions; test runs are drawn until each direction has `runs / 2`
//!    failures (at most `max_run_factor` times as many runs). How often the
//!    stack fails is reported per direction.
//! 2. **Detection.** For each training size `n`, a [`GpFailureDetector`] learns
//!    from the training runs up to the `n`-th failure (positives at the signal,
//!    negatives from the nominal parts and from runs without failure) and is
//!    replayed through [`Detector::observe`] on every test run: an alarm at or
//!    after the ground-truth onset ([`ScitosWorld::failure_onset`]) of a failure
//!    run is a true positive (the run ends there); any other alarm is a false
//!    positive (the operator rejects it and the run goes on); a failure run
//!    without a true positive before the operator's signal is a miss.
//! 3. **Recovery.** The operator demonstrates from the failure state of every
//!    training failure run (privileged teleoperation). For each number of
//!    demonstrations `m`, a [`NavGpRecovery`] fitted on the first `m` (both
//!    directions) recovers each test failure from its failure state, through
//!    [`Supervisor`], with demonstrations disabled: success = the route's goal is
//!    reached using only the learned commands (and the nominal stack after
//!    them), within the edge's time limit. The baseline is the nominal stack left
//!    alone from the same states.

use super::operator::{OperatorParams, ScitosOperator};
use super::world::{Driver, NavDemonstration, NavEnv, ScitosWorld};
use super::ScitosError;
use crate::anomaly::{Anomaly, AnomalySource, Detector, Human, Observation, Supervisor, World};
use crate::recovery::nav_gp::{
    place_of, DetectorParams, GpFailureDetector, NavGpParams, NavGpRecovery, PlaceDiagnoser,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The paper's two situations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scenario {
    /// Narrow doors: pairs w1↔w2 and w3↔w4, window 10.
    Door,
    /// Goal close to a wall corner: pair w5↔w6, window 20.
    Corner,
}

impl Scenario {
    /// Waypoint pairs.
    pub fn pairs(self) -> Vec<(String, String)> {
        let p = |a: &str, b: &str| (a.to_string(), b.to_string());
        match self {
            Scenario::Door => vec![p("w1", "w2"), p("w3", "w4")],
            Scenario::Corner => vec![p("w5", "w6")],
        }
    }

    /// Scan window (paper: 10 for doors, 20 for corners).
    pub fn window(self) -> usize {
        match self {
            Scenario::Door => 10,
            Scenario::Corner => 20,
        }
    }
}

/// Experiment configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExperimentConfig {
    /// Scenario.
    pub scenario: Scenario,
    /// Test failure runs per pair (half per direction).
    pub runs: usize,
    /// Seed.
    pub seed: u64,
    /// Detector training sizes (failure observations).
    pub train_sizes: Vec<usize>,
    /// Recovery training sizes (demonstrations).
    pub demo_sizes: Vec<usize>,
    /// Cap on runs drawn per failure wanted.
    pub max_run_factor: usize,
    /// Also measure the nominal stack left alone from the failure states.
    pub baseline: bool,
}

impl ExperimentConfig {
    /// The paper's configuration: 20 runs, sizes 5, 10, 20, 30, 40 and 5…35.
    pub fn paper(scenario: Scenario, seed: u64) -> Self {
        Self {
            scenario,
            runs: 20,
            seed,
            train_sizes: vec![5, 10, 20, 30, 40],
            demo_sizes: vec![5, 10, 15, 20, 25, 30, 35],
            max_run_factor: 8,
            baseline: true,
        }
    }
}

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
        // The stuck period seen in hindsight: after the last time the robot was
        // still `notice_progress` farther from the goal than at the signal.
        let (gx, gy, _) = world.leg_goal();
        let d = |t: &super::world::TracePoint| (t.x - gx).hypot(t.y - gy);
        if let Some(last) = world.trace.last() {
            let dn = d(last);
            let progress = OperatorParams::default().notice_progress;
            let stuck = world
                .trace
                .iter()
                .rev()
                .find(|t| d(t) - dn >= progress)
                .map_or(0.0, |t| t.t);
            rec.onset = Some(rec.onset.map_or(stuck, |o| o.min(stuck)).min(tn));
        }
    }
    rec.succeeded = world.succeeded();
    rec.path = world.trace.iter().map(|t| (t.x, t.y)).collect();
    Ok(rec)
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
    let done = |runs: &[RunRecord]| {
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
    };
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

/// Failure frequency of one direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frequency {
    /// Edge `a->b`.
    pub edge: String,
    /// Runs.
    pub runs: usize,
    /// Runs the operator signalled as failed.
    pub failures: usize,
}

/// One point of the detection curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectionPoint {
    /// Failure observations learned.
    pub train_failures: usize,
    /// Positive / negative windows.
    pub positives: usize,
    /// Negative windows.
    pub negatives: usize,
    /// True positives (failure runs detected before the operator's signal).
    pub tp: usize,
    /// False alarms.
    pub fp: usize,
    /// Missed failure runs.
    pub missed: usize,
    /// tp / failure runs.
    pub sensitivity: f64,
    /// tp / (tp + fp) (1 when no alarm at all and no failure).
    pub precision: f64,
    /// Mean lead of the detection over the operator's signal, s.
    pub mean_lead: f64,
    /// Classifier fit time, s.
    pub fit_seconds: f64,
}

/// One point of the recovery curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecoveryPoint {
    /// Demonstrations used.
    pub demonstrations: usize,
    /// Training samples of the regressor.
    pub training_points: usize,
    /// Successful recoveries.
    pub successes: usize,
    /// Test failures.
    pub runs: usize,
    /// successes / runs.
    pub success: f64,
    /// Regressor fit time (with ML-II), s.
    pub fit_seconds: f64,
    /// Fitted length-scale.
    pub length_scale: f64,
    /// Fitted noise σ (normalised).
    pub noise_std: f64,
    /// Variance threshold in force.
    pub tau: f64,
}

/// Everything measured for one pair.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PairReport {
    /// Pair `a-b`.
    pub pair: String,
    /// Scan window.
    pub window: usize,
    /// Failure frequency per direction over all runs drawn (training and test).
    pub frequency: Vec<Frequency>,
    /// Training failures available.
    pub train_failures: usize,
    /// Test failure runs / test runs without failure.
    pub test_failures: usize,
    /// Test runs without a failure (false alarms are counted on them too).
    pub test_nominal: usize,
    /// Detection curve.
    pub detection: Vec<DetectionPoint>,
    /// Demonstrations that reached the goal / given.
    pub demonstrations_reached: usize,
    /// Demonstrations given.
    pub demonstrations_given: usize,
    /// Recovery curve.
    pub recovery: Vec<RecoveryPoint>,
    /// Nominal stack alone from the failure states: successes / runs.
    pub baseline_success: Option<f64>,
    /// Demonstrated paths (for figures).
    #[serde(skip)]
    pub demo_paths: Vec<Vec<(f64, f64)>>,
    /// GP-driven paths of the largest model (for figures).
    #[serde(skip)]
    pub recovered_paths: Vec<Vec<(f64, f64)>>,
    /// Nominal paths of the test failures up to the signal.
    #[serde(skip)]
    pub failure_paths: Vec<Vec<(f64, f64)>>,
}

/// A detector that never fires (the operator signals every failure).
struct OperatorOnly;

impl Detector for OperatorOnly {
    fn observe(&mut self, _obs: Observation<'_>) -> Option<Anomaly> {
        None
    }
    fn reset(&mut self) {}
}

fn replay(det: &mut GpFailureDetector, run: &RunRecord) -> (usize, usize, Option<f64>) {
    det.reset();
    let (mut tp, mut fp) = (0, 0);
    let mut lead = None;
    for (t, skill, scan) in &run.scans {
        let obs = Observation {
            time: *t,
            skill,
            values: scan,
        };
        if det.observe(obs).is_some() {
            match run.onset {
                Some(o) if *t >= o - 1e-9 && run.notice.is_some() => {
                    tp += 1;
                    lead = run.notice.map(|n| n - t);
                    break;
                }
                _ => fp += 1,
            }
        }
    }
    (tp, fp, lead)
}

/// The operator's anomaly at a recorded failure.
fn noticed_anomaly(world: &ScitosWorld) -> Anomaly {
    Anomaly {
        time: world.time(),
        skill: world.skill(),
        skill_time: world.leg_time(),
        score: 0.0,
        threshold: 0.0,
        margin: 0.0,
        columns: Vec::new(),
        window: Vec::new(),
        source: AnomalySource::Human,
    }
}

/// Run the experiment on one pair.
pub fn run_pair(
    env: &NavEnv,
    cfg: &ExperimentConfig,
    pair: &(String, String),
    pair_index: usize,
) -> Result<PairReport, ScitosError> {
    let window = cfg.scenario.window();
    let base = cfg.seed.wrapping_mul(1_000_000) + pair_index as u64 * 100_000_000;
    let need_train = cfg
        .train_sizes
        .iter()
        .chain(&cfg.demo_sizes)
        .copied()
        .max()
        .unwrap_or(0);
    let train = collect_runs(
        env,
        pair,
        base,
        None,
        Some(need_train),
        need_train.max(1) * cfg.max_run_factor,
    )?;
    let half = cfg.runs.div_ceil(2);
    let mut test = collect_runs(
        env,
        pair,
        base + 500_000,
        Some(half),
        None,
        (half * 2).max(1) * cfg.max_run_factor,
    )?;
    let mut frequency = Vec::new();
    for d in 0..2 {
        let (a, b) = if d == 0 {
            (&pair.0, &pair.1)
        } else {
            (&pair.1, &pair.0)
        };
        let of = |runs: &[RunRecord]| -> (usize, usize) {
            let dir: Vec<&RunRecord> = runs.iter().filter(|r| &r.route[0] == a).collect();
            (dir.len(), dir.iter().filter(|r| r.notice.is_some()).count())
        };
        let (r1, f1) = of(&train);
        let (r2, f2) = of(&test);
        frequency.push(Frequency {
            edge: format!("{a}->{b}"),
            runs: r1 + r2,
            failures: f1 + f2,
        });
    }
    // At most `half` failure runs per direction (the other direction may have
    // needed more runs to reach its count).
    let mut kept = [0usize; 2];
    test.retain(|r| {
        let d = usize::from(r.route[0] != pair.0);
        if r.notice.is_some() {
            kept[d] += 1;
            kept[d] <= half
        } else {
            true
        }
    });
    let train_fail: Vec<&RunRecord> = train.iter().filter(|r| r.notice.is_some()).collect();
    let test_fail: Vec<&RunRecord> = test.iter().filter(|r| r.notice.is_some()).collect();
    let test_nominal = test.len() - test_fail.len();

    // Detection.
    let mut detection = Vec::new();
    for &n in &cfg.train_sizes {
        if n > train_fail.len() || n == 0 {
            continue;
        }
        let mut det = GpFailureDetector::new(DetectorParams {
            window,
            ..DetectorParams::default()
        })
        .map_err(|e| ScitosError::Config(e.to_string()))?;
        let mut seen = 0;
        for r in &train {
            if seen >= n {
                break;
            }
            let h: Vec<(f64, &str, &[f64])> = r
                .scans
                .iter()
                .map(|(t, s, v)| (*t, s.as_str(), v.as_slice()))
                .collect();
            det.add_execution(&h, r.notice);
            seen += usize::from(r.notice.is_some());
        }
        let t0 = Instant::now();
        det.fit()
            .map_err(|e| ScitosError::Config(format!("detector fit: {e}")))?;
        let fit_seconds = t0.elapsed().as_secs_f64();
        let res: Vec<(usize, usize, Option<f64>)> = test
            .par_iter()
            .map(|r| replay(&mut det.clone(), r))
            .collect();
        let tp: usize = res.iter().map(|r| r.0).sum();
        let fp: usize = res.iter().map(|r| r.1).sum();
        let leads: Vec<f64> = res.iter().filter_map(|r| r.2).collect();
        let (positives, negatives) = det.training_counts();
        detection.push(DetectionPoint {
            train_failures: n,
            positives,
            negatives,
            tp,
            fp,
            missed: test_fail.len() - tp,
            sensitivity: tp as f64 / test_fail.len().max(1) as f64,
            precision: if tp + fp == 0 {
                1.0
            } else {
                tp as f64 / (tp + fp) as f64
            },
            mean_lead: if leads.is_empty() {
                0.0
            } else {
                leads.iter().sum::<f64>() / leads.len() as f64
            },
            fit_seconds,
        });
    }

    // Demonstrations from the training failure states.
    let max_demos = cfg.demo_sizes.iter().copied().max().unwrap_or(0);
    let demos: Vec<NavDemonstration> = train_fail
        .par_iter()
        .take(max_demos)
        .filter_map(|r| {
            let mut w = r.snapshot.clone()?;
            let mut op = ScitosOperator::new(OperatorParams::default(), r.seed ^ 0xde30);
            op.teleoperate(&mut w)
        })
        .collect();
    let demonstrations_given = demos.len();
    let demonstrations_reached = demos.iter().filter(|d| d.reached).count();
    let n_rays = env.cfg.virtual_laser.n_rays;

    // Recovery.
    let mut recovery = Vec::new();
    let mut recovered_paths = Vec::new();
    let gp_params = NavGpParams {
        window,
        ask_human: false,
        ..NavGpParams::default()
    };
    for &m in &cfg.demo_sizes {
        if m > demos.len() || m == 0 {
            continue;
        }
        let mut policy = NavGpRecovery::new(gp_params);
        let used = &demos[..m];
        let t0 = Instant::now();
        let (gp, tau) = policy
            .fit_demonstrations(used, n_rays)
            .map_err(|e| ScitosError::Config(format!("recovery fit: {e}")))?;
        let fit_seconds = t0.elapsed().as_secs_f64();
        let training_points = gp.n_train();
        let (length_scale, noise_std) = (gp.kernel().length_scale, gp.noise_std());
        policy.set_place(&place_of(&used[0].skill), used.to_vec(), gp, tau);
        let results: Vec<(bool, Vec<(f64, f64)>)> = test_fail
            .par_iter()
            .filter_map(|r| {
                let mut world = r.snapshot.clone()?;
                let start = world.trace.len();
                let mut op = ScitosOperator::new(
                    OperatorParams {
                        allow_demonstrations: false,
                        ..OperatorParams::default()
                    },
                    r.seed ^ 0xe7a1,
                );
                let mut sup: Supervisor<'_, ScitosWorld> =
                    Supervisor::new(Box::new(OperatorOnly), Box::new(PlaceDiagnoser))
                        .with_policy(Box::new(policy.clone()))
                        .max_attempts(3);
                let outcome = sup.handle(noticed_anomaly(&world), &mut world, &mut op);
                let ok = outcome.resolved && {
                    let rep = sup.run(&mut world, &mut op);
                    rep.succeeded || (world.succeeded() && !rep.aborted)
                };
                let path = world.trace[start..]
                    .iter()
                    .filter(|t| t.driver == Driver::Recovery)
                    .map(|t| (t.x, t.y))
                    .collect();
                Some((ok, path))
            })
            .collect();
        let successes = results.iter().filter(|r| r.0).count();
        if Some(&m) == cfg.demo_sizes.iter().filter(|&&k| k <= demos.len()).max() {
            recovered_paths = results.into_iter().map(|r| r.1).collect();
        }
        recovery.push(RecoveryPoint {
            demonstrations: m,
            training_points,
            successes,
            runs: test_fail.len(),
            success: successes as f64 / test_fail.len().max(1) as f64,
            fit_seconds,
            length_scale,
            noise_std,
            tau,
        });
    }

    // Baseline: the nominal stack alone from the failure states.
    let baseline_success = cfg.baseline.then(|| {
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
    });

    Ok(PairReport {
        pair: format!("{}-{}", pair.0, pair.1),
        window,
        frequency,
        train_failures: train_fail.len(),
        test_failures: test_fail.len(),
        test_nominal,
        detection,
        demonstrations_reached,
        demonstrations_given,
        recovery,
        baseline_success,
        demo_paths: demos.iter().map(|d| d.path.clone()).collect(),
        recovered_paths,
        failure_paths: test_fail.iter().map(|r| r.path.clone()).collect(),
    })
}
