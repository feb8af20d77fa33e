//! The MS2L experiments on one training world, into one [`Report`]:
//!
//! * **DAgger iterations (Table I, Fig. 10)** — iteration 1: the human drives a
//!   collection run, every observation is labelled by the human; iterations
//!   2…K: π_p drives (v scaled by 1 − π_r), observations with π_r(x) > β are
//!   recorded and labelled by the sensor policy. After each iteration both
//!   networks are retrained on the aggregate. Reported per iteration: distance
//!   and time before the first collision, observations seen, recorded, their
//!   ratio, and histograms of the recorded v and ω.
//! * **β ablation (Table II)** — from the models after iteration
//!   `ablation_after` (3), one more iteration with each β (0.99, 0.5, 0.1):
//!   recorded ratio, and the distance of the retrained policy in a test run.
//! * **Comparison (Table III)** — the sensor policy, the human and the final
//!   learned policy, `test_runs` test runs each (no resets) in each of the three
//!   worlds (the learned policy is the one trained in the training world).

use super::dagger::{train_policies, Dataset};
use super::episode::{run_episode, Driver, EpisodeParams, EpisodeResult};
use super::human::{HumanParams, HumanPolicy, Route};
use super::net::{NavPolicy, NetParams, RecordingPolicy};
pub use super::report::{
    AblationReport, ComparisonReport, Histogram, IterationReport, PathReport, Report, Targets,
};
use super::sensor_policy::{SensorPolicy, SensorPolicyParams};
use super::{invalid, Ms2lError};
use crate::sim::ms2l::{World, WorldKind};
use rand::rngs::StdRng;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

/// Hyper-parameters of an MS2L experiment (defaults: the paper's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ms2lParams {
    /// Seed of every random stream.
    pub seed: u64,
    /// DAgger iterations (1 human pre-training + the rest self-supervised).
    pub iterations: usize,
    /// Length of each collection run, s.
    pub iteration_seconds: f64,
    /// Length of each test run, s.
    pub test_seconds: f64,
    /// Test runs per policy and world.
    pub test_runs: usize,
    /// Weight γ of the human term in Eq. 3.
    pub gamma: f64,
    /// Error threshold τ of Eq. 4.
    pub tau: f64,
    /// Recording threshold β.
    pub beta: f64,
    /// β values of the ablation.
    pub ablation_betas: Vec<f64>,
    /// The ablation starts from the models after this iteration.
    pub ablation_after: usize,
    /// Networks.
    pub net: NetParams,
    /// Algorithm 1.
    pub sensor: SensorPolicyParams,
    /// The human.
    pub human: HumanParams,
    /// Histogram bins.
    pub bins: usize,
}

impl Default for Ms2lParams {
    fn default() -> Self {
        Self {
            seed: 0,
            iterations: 5,
            iteration_seconds: 250.0,
            test_seconds: 250.0,
            test_runs: 3,
            gamma: 0.8,
            tau: 0.00025,
            beta: 0.99,
            ablation_betas: vec![0.99, 0.5, 0.1],
            ablation_after: 3,
            net: NetParams::default(),
            sensor: SensorPolicyParams::default(),
            human: HumanParams::default(),
            bins: 20,
        }
    }
}

impl Ms2lParams {
    /// Check the values.
    pub fn check(&self) -> Result<(), Ms2lError> {
        if self.iterations == 0 {
            return Err(invalid("iterations", 0.0, "≥ 1"));
        }
        for (n, v) in [
            ("iteration_seconds", self.iteration_seconds),
            ("test_seconds", self.test_seconds),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(invalid(n, v, "a positive duration"));
            }
        }
        if self.test_runs == 0 {
            return Err(invalid("test_runs", 0.0, "≥ 1"));
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return Err(invalid("gamma", self.gamma, "in [0, 1]"));
        }
        if !(self.tau >= 0.0 && self.tau.is_finite()) {
            return Err(invalid("tau", self.tau, "≥ 0"));
        }
        for &b in std::iter::once(&self.beta).chain(&self.ablation_betas) {
            if !(0.0..=1.0).contains(&b) {
                return Err(invalid("beta", b, "in [0, 1]"));
            }
        }
        if self.ablation_after == 0 {
            return Err(invalid("ablation_after", 0.0, "≥ 1"));
        }
        if self.bins == 0 {
            return Err(invalid("bins", 0.0, "≥ 1"));
        }
        self.net.check()?;
        self.sensor.check()?;
        self.human.check()
    }
}

fn stream(seed: u64, tag: u64) -> StdRng {
    StdRng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(tag))
}

fn world_tag(k: WorldKind) -> u64 {
    match k {
        WorldKind::Hallway => 1,
        WorldKind::Classroom => 2,
        WorldKind::HallwayNoise => 3,
    }
}

fn histograms(res: &EpisodeResult, bins: usize) -> (Histogram, Histogram) {
    (
        Histogram::new(res.recorded.iter().map(|s| s.label.v), -0.5, 0.5, bins),
        Histogram::new(res.recorded.iter().map(|s| s.label.w), -4.5, 4.5, bins),
    )
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// One self-supervised collection run with the learned policies.
fn self_supervised_run(
    world: &World,
    models: (&NavPolicy, &RecordingPolicy),
    beta: f64,
    sensor: &SensorPolicy,
    p: &Ms2lParams,
    iteration: usize,
    rng: &mut StdRng,
) -> Result<EpisodeResult, Ms2lError> {
    let mut d = Driver::Learned {
        pi_p: models.0,
        pi_r: models.1,
        beta,
    };
    let ep = EpisodeParams::new(p.iteration_seconds, true);
    run_episode(world, &mut d, sensor, world.maps.start, &ep, iteration, rng)
}

/// Test runs of the drivers `make` builds, in `world` (seeded per world and
/// run, the same streams for every policy).
fn test_runs<'a>(
    world: &World,
    make: &mut dyn FnMut() -> Result<Driver<'a>, Ms2lError>,
    sensor: &SensorPolicy,
    p: &Ms2lParams,
) -> Result<Vec<EpisodeResult>, Ms2lError> {
    let ep = EpisodeParams::new(p.test_seconds, false);
    let mut out = Vec::new();
    for r in 0..p.test_runs {
        let mut rng = stream(p.seed, 1000 + 10 * world_tag(world.kind) + r as u64);
        let mut d = make()?;
        out.push(run_episode(
            world,
            &mut d,
            sensor,
            world.maps.start,
            &ep,
            0,
            &mut rng,
        )?);
    }
    Ok(out)
}

/// Run the experiments with `world` as the training world. `log` receives one
/// line per phase.
pub fn run_experiment(
    kind: WorldKind,
    p: &Ms2lParams,
    log: &mut dyn FnMut(&str),
) -> Result<Report, Ms2lError> {
    p.check()?;
    let world = World::new(kind);
    let sensor = SensorPolicy::new(p.sensor)?;
    let route = Route::new(world.maps.route.clone())?;
    let mut data = Dataset::default();
    let mut iterations = Vec::new();
    let mut beta_ablation = Vec::new();

    // Iteration 1: the human pre-training run.
    let mut rng = stream(p.seed, 1);
    let mut human = Driver::Human(HumanPolicy::new(p.human, route.clone())?);
    let ep = EpisodeParams::new(p.iteration_seconds, true);
    let res = run_episode(
        &world,
        &mut human,
        &sensor,
        world.maps.start,
        &ep,
        1,
        &mut rng,
    )?;
    let mut last = res;
    let mut models: Option<(NavPolicy, RecordingPolicy)> = None;
    for it in 1..=p.iterations {
        if it > 1 {
            let Some((pi_p, pi_r)) = models.as_ref() else {
                return Err(Ms2lError::EmptyData("models"));
            };
            let mut rng = stream(p.seed, it as u64);
            last = self_supervised_run(&world, (pi_p, pi_r), p.beta, &sensor, p, it, &mut rng)?;
        }
        let res = last.clone();
        let (v_hist, w_hist) = histograms(&res, p.bins);
        let recorded = res.recorded.len();
        let size = data.aggregate(res.recorded.clone());
        let mut rng = stream(p.seed, 100 + it as u64);
        let (pi_p, pi_r, train) = train_policies(&data, &p.net, p.gamma, p.tau, &mut rng)?;
        let row = IterationReport {
            iteration: it,
            driver: if it == 1 { "human" } else { "learned" }.into(),
            distance: res.distance,
            time: res.time,
            end: res.end,
            resets: res.resets,
            seen: res.seen,
            recorded,
            ratio: recorded as f64 / res.seen.max(1) as f64,
            mean_p_r: res.mean_p_r,
            dataset_size: size,
            train,
            v_hist,
            w_hist,
        };
        log(&format!(
            "iteration {it} ({}): distance {:.1} m, time {:.1} s ({:?}), recorded {}/{} ({:.1} %), |D| = {}, π_p loss {:.4}, ε rate {:.2}",
            row.driver,
            row.distance,
            row.time,
            row.end,
            row.recorded,
            row.seen,
            100.0 * row.ratio,
            row.dataset_size,
            train.pi_p_loss,
            train.positive_rate
        ));
        iterations.push(row);
        models = Some((pi_p, pi_r));

        // β ablation from the models after iteration `ablation_after`.
        if it == p.ablation_after && !p.ablation_betas.is_empty() {
            let Some((pi_p, pi_r)) = models.as_ref() else {
                return Err(Ms2lError::EmptyData("models"));
            };
            for (bi, &beta) in p.ablation_betas.iter().enumerate() {
                let mut rng = stream(p.seed, 200 + bi as u64);
                let res =
                    self_supervised_run(&world, (pi_p, pi_r), beta, &sensor, p, it + 1, &mut rng)?;
                let mut d2 = data.clone();
                d2.aggregate(res.recorded.clone());
                let mut rng = stream(p.seed, 300 + bi as u64);
                let (a_p, a_r, _) = train_policies(&d2, &p.net, p.gamma, p.tau, &mut rng)?;
                let mut make = || {
                    Ok(Driver::Learned {
                        pi_p: &a_p,
                        pi_r: &a_r,
                        beta,
                    })
                };
                let tests = test_runs(&world, &mut make, &sensor, p)?;
                let row = AblationReport {
                    beta,
                    seen: res.seen,
                    recorded: res.recorded.len(),
                    ratio: res.recorded.len() as f64 / res.seen.max(1) as f64,
                    distance: res.distance,
                    test_distance: mean(&tests.iter().map(|t| t.distance).collect::<Vec<_>>()),
                };
                log(&format!(
                    "β ablation {beta}: recorded {}/{} ({:.1} %), test distance {:.1} m",
                    row.recorded,
                    row.seen,
                    100.0 * row.ratio,
                    row.test_distance
                ));
                beta_ablation.push(row);
            }
        }
    }
    let Some((pi_p, pi_r)) = models.as_ref() else {
        return Err(Ms2lError::EmptyData("models"));
    };

    // Table III: sensor, human, learned in the three worlds.
    let mut comparison = Vec::new();
    let mut paths = Vec::new();
    for wk in WorldKind::ALL {
        let w = World::new(wk);
        let wroute = Route::new(w.maps.route.clone())?;
        for policy in ["sensor", "human", "learned"] {
            let mut make = || -> Result<Driver<'_>, Ms2lError> {
                Ok(match policy {
                    "sensor" => Driver::Sensor(SensorPolicy::new(p.sensor)?),
                    "human" => Driver::Human(HumanPolicy::new(p.human, wroute.clone())?),
                    _ => Driver::Learned {
                        pi_p,
                        pi_r,
                        beta: p.beta,
                    },
                })
            };
            let runs = test_runs(&w, &mut make, &sensor, p)?;
            let distances: Vec<f64> = runs.iter().map(|r| r.distance).collect();
            let times: Vec<f64> = runs.iter().map(|r| r.time).collect();
            let row = ComparisonReport {
                world: wk,
                policy: policy.into(),
                mean_distance: mean(&distances),
                mean_time: mean(&times),
                distances,
                times,
                ends: runs.iter().map(|r| r.end).collect(),
            };
            log(&format!(
                "{} {}: mean distance {:.1} m, mean time {:.1} s, runs {:?}",
                wk.name(),
                policy,
                row.mean_distance,
                row.mean_time,
                row.distances
                    .iter()
                    .map(|d| (d * 10.0).round() / 10.0)
                    .collect::<Vec<_>>()
            ));
            comparison.push(row);
            if wk == kind {
                if let Some(r) = runs.first() {
                    paths.push(PathReport {
                        policy: policy.into(),
                        world: wk,
                        points: r.path.iter().step_by(5).copied().collect(),
                        end: r.end,
                    });
                }
            }
        }
    }
    let dist = |wk: WorldKind, pol: &str| {
        comparison
            .iter()
            .find(|c| c.world == wk && c.policy == pol)
            .map(|c| c.mean_distance)
            .unwrap_or(0.0)
    };
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::INFINITY };
    let targets = Targets {
        hallway_learned_over_sensor: ratio(
            dist(WorldKind::Hallway, "learned"),
            dist(WorldKind::Hallway, "sensor"),
        ),
        noisy_learned_over_human: ratio(
            dist(WorldKind::HallwayNoise, "learned"),
            dist(WorldKind::HallwayNoise, "human"),
        ),
        max_recorded_ratio: iterations
            .iter()
            .skip(1)
            .map(|r| r.ratio)
            .fold(0.0, f64::max),
    };
    Ok(Report {
        spair_version: env!("CARGO_PKG_VERSION").into(),
        world: kind,
        params: p.clone(),
        iterations,
        beta_ablation,
        comparison,
        targets,
        paths,
    })
}
