//! The DAgger iterations (Table I, Fig. 10): a collection run, aggregation, and
//! both networks retrained on the aggregate, warm-started from the previous
//! iteration's.

use super::params::Ms2lParams;
use super::report::IterationReport;
use super::runs::{histograms, human_run, self_supervised_run, stream};
use crate::ms2l::dagger::{train_policies, Dataset};
use crate::ms2l::net::{NavPolicy, RecordingPolicy};
use crate::ms2l::{Ms2lError, SensorPolicy};
use crate::sim::ms2l::Ms2lWorld;

/// The trained navigation and recording policies.
pub type Models = (NavPolicy, RecordingPolicy);

/// Iteration `it`: the human drives the first, the learned `models` the
/// others; the recorded observations join `data` and the policies are
/// retrained on it. Returns the iteration's row, the new models and the
/// training's wall time in seconds (for the log only: reports stay
/// byte-identical for a seed).
pub fn dagger_iteration(
    world: &Ms2lWorld,
    sensor: &SensorPolicy,
    p: &Ms2lParams,
    it: usize,
    models: Option<&Models>,
    data: &mut Dataset,
) -> Result<(IterationReport, Models, f64), Ms2lError> {
    let res = match models {
        None if it == 1 => human_run(world, sensor, p)?,
        Some((pi_p, pi_r)) if it > 1 => {
            let mut rng = stream(p.seed, it as u64);
            self_supervised_run(world, (pi_p, pi_r), p.beta, sensor, p, it, &mut rng)?
        }
        _ => return Err(Ms2lError::EmptyData("models")),
    };
    let (v_hist, w_hist) = histograms(&res, p.bins);
    let recorded = res.recorded.len();
    let size = data.aggregate(res.recorded.clone());
    let mut rng = stream(p.seed, 100 + it as u64);
    let init = models.map(|(a, b)| (a, b));
    let wall = std::time::Instant::now();
    let (pi_p, pi_r, train) = train_policies(data, &p.net, (p.gamma, p.tau), init, &mut rng)?;
    let train_seconds = wall.elapsed().as_secs_f64();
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
        oracle_checked: res.sensor_fails.len(),
        recorded_precision: res.sensor_fails.iter().filter(|&&f| !f).count() as f64
            / res.sensor_fails.len().max(1) as f64,
        dataset_size: size,
        train,
        v_hist,
        w_hist,
    };
    Ok((row, (pi_p, pi_r), train_seconds))
}

/// The log line of an iteration.
pub fn describe(row: &IterationReport) -> String {
    format!(
        "iteration {} ({}): distance {:.1} m, time {:.1} s ({:?}), recorded {}/{} ({:.1} %, precision {:.2} of {}), mean π_r {:.2}, |D| = {}, π_p loss {:.4}, ε rate {:.2}",
        row.iteration,
        row.driver,
        row.distance,
        row.time,
        row.end,
        row.recorded,
        row.seen,
        100.0 * row.ratio,
        row.recorded_precision,
        row.oracle_checked,
        row.mean_p_r,
        row.dataset_size,
        row.train.pi_p_loss,
        row.train.positive_rate
    )
}
