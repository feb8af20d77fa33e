//! Diagnostics of the learning pipeline, separated from the method:
//! behaviour cloning of one teacher (the sensor policy, or the human with and
//! without the label lag) on the teacher's own collection run, and π_p alone
//! driving the test runs. If π_p cannot reach its teacher's distance on the
//! teacher's own data, the network, its input or its training is at fault,
//! not MS2L.

use super::params::Ms2lParams;
use super::runs::{mean, stream, test_runs};
use crate::ms2l::episode::{run_episode, Driver, EpisodeParams};
use crate::ms2l::net::NavPolicy;
use crate::ms2l::{Ms2lError, SensorPolicy};
use crate::sim::ms2l::{HumanPolicy, Ms2lWorld, Route, WorldKind};
use serde::{Deserialize, Serialize};

/// One behaviour-cloning check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BcCheck {
    /// The teacher ("sensor" or "human").
    pub teacher: String,
    /// Label lag of the human's samples, steps.
    pub label_lag: usize,
    /// Training samples (the teacher's collection run).
    pub samples: usize,
    /// π_p's final training loss (Eq. 2 without the L2 term, normalised units).
    pub train_loss: f64,
    /// The loss of predicting the labels' mean (the loss of a π_p that learned nothing).
    pub constant_loss: f64,
    /// For a teacher with few distinct commands: the fraction of samples whose
    /// nearest distinct command to π_p's output is the label.
    pub class_accuracy: f64,
    /// Test distances of π_p alone, m.
    pub imitation_distances: Vec<f64>,
    /// Test distances of the teacher, m.
    pub teacher_distances: Vec<f64>,
}

/// The teacher's collection run in `world`, π_p trained on it from scratch,
/// and test runs of π_p alone and of the teacher.
pub fn bc_check(
    world: &Ms2lWorld,
    sensor: &SensorPolicy,
    p: &Ms2lParams,
    teacher: &str,
    label_lag: usize,
) -> Result<BcCheck, Ms2lError> {
    let route = Route::new(world.maps.route.clone())?;
    let make_teacher = || -> Result<Driver<'static>, Ms2lError> {
        Ok(match teacher {
            "sensor" => Driver::Sensor(*sensor),
            _ => Driver::Human(HumanPolicy::new(p.human, route.clone())?),
        })
    };
    let mut ep = EpisodeParams::new(p.iteration_seconds, true);
    ep.label_lag = label_lag;
    let mut rng = stream(p.seed, 1);
    let mut d = make_teacher()?;
    let res = run_episode(world, &mut d, sensor, world.maps.start, &ep, 1, &mut rng)?;
    let xs: Vec<Vec<f32>> = res.recorded.iter().map(|s| s.x.clone()).collect();
    let ys: Vec<[f32; 2]> = res.recorded.iter().map(|s| s.label.normalised()).collect();
    let mut rng = stream(p.seed, 101);
    let (pi_p, train_loss) = NavPolicy::train(&p.net, (&xs, &ys), None, &mut rng)?;
    let (pred, _) = pi_p.predict(&xs)?;
    let mut make = || Ok(Driver::Imitation(&pi_p));
    let imitation = test_runs(world, &mut make, sensor, p)?;
    let mut make = || make_teacher();
    let teacher_runs = test_runs(world, &mut make, sensor, p)?;
    Ok(BcCheck {
        teacher: teacher.into(),
        label_lag,
        samples: xs.len(),
        train_loss,
        constant_loss: constant_loss(&ys),
        class_accuracy: class_accuracy(&pred, &ys),
        imitation_distances: imitation.iter().map(|r| r.distance).collect(),
        teacher_distances: teacher_runs.iter().map(|r| r.distance).collect(),
    })
}

/// `1/N Σ ‖y − ȳ‖²`.
fn constant_loss(ys: &[[f32; 2]]) -> f64 {
    let n = ys.len().max(1) as f64;
    let m = ys.iter().fold([0.0f64; 2], |a, y| {
        [a[0] + y[0] as f64 / n, a[1] + y[1] as f64 / n]
    });
    ys.iter()
        .map(|y| (y[0] as f64 - m[0]).powi(2) + (y[1] as f64 - m[1]).powi(2))
        .sum::<f64>()
        / n
}

/// The fraction of predictions whose nearest distinct label (at most 16
/// classes; 0 with more) is the sample's label.
fn class_accuracy(pred: &[[f32; 2]], ys: &[[f32; 2]]) -> f64 {
    let mut classes: Vec<[f32; 2]> = Vec::new();
    for y in ys {
        if !classes.contains(y) {
            classes.push(*y);
        }
        if classes.len() > 16 {
            return 0.0;
        }
    }
    let d = |a: &[f32; 2], b: &[f32; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
    let hits = pred
        .iter()
        .zip(ys)
        .filter(|(p, y)| {
            classes
                .iter()
                .min_by(|a, b| d(p, a).total_cmp(&d(p, b)))
                .is_some_and(|c| c == *y)
        })
        .count();
    hits as f64 / ys.len().max(1) as f64
}

/// The behaviour-cloning checks in `kind`: the sensor policy, the human with
/// no label lag and with the lag of its reaction delay; `log` gets one line each.
pub fn diagnose(
    kind: WorldKind,
    p: &Ms2lParams,
    log: &mut dyn FnMut(&str),
) -> Result<Vec<BcCheck>, Ms2lError> {
    p.check()?;
    let world = Ms2lWorld::new(kind);
    let sensor = SensorPolicy::new(p.sensor)?;
    let mut out = Vec::new();
    for (teacher, lag) in [("sensor", 0), ("human", 0), ("human", p.human.delay)] {
        let c = bc_check(&world, &sensor, p, teacher, lag)?;
        log(&format!(
            "BC of {teacher} (lag {lag}): {} samples, loss {:.4} (constant {:.4}), class accuracy {:.2}, π_p alone {:.1} m {:?}, teacher {:.1} m",
            c.samples,
            c.train_loss,
            c.constant_loss,
            c.class_accuracy,
            mean(&c.imitation_distances),
            c.imitation_distances.iter().map(|d| (d * 10.0).round() / 10.0).collect::<Vec<_>>(),
            mean(&c.teacher_distances)
        ));
        out.push(c);
    }
    Ok(out)
}
