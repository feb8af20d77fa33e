//! The models of the kitting pipeline: DMPs learned from the demonstrations,
//! the monitor as the supervisor's [`Detector`], and the HMM diagnoser as its
//! [`Diagnoser`].

use crate::anomaly::{Anomaly, Detector, Diagnoser, Diagnosis, Nature, Observation};
use crate::introspect::diagnoser::Diagnoser as HmmDiagnoser;
use crate::introspect::monitor::Detection;
use crate::introspect::{MonitorModel, MonitorRunner, OutcomeChecker, OutcomeModel, Run};
use crate::primitive::learn::fit_dmp;
use crate::primitive::{CartesianDmp, Demo, DmpParams, PoseDemo};
use crate::signal::{read_csv, CsvSpec, TimeSeries, IMP_FEATURE_NAMES};
use crate::sim::baxter::kitting::{LogRow, SkillPrimitive};
use crate::sim::baxter::world::ARM_JOINTS;
use crate::sim::baxter::Skill;
use std::path::Path;

/// Learn one primitive per skill from the demonstration CSVs (skill from
/// `skill_id`; every contiguous execution of a skill is one demonstration):
/// a joint-space DMP on `q_*` for the free-space skills, a Cartesian DMP on
/// the tool pose `ee_x … ee_qw` for the contact skills Pick and Place.
pub fn learn_skill_primitives(
    files: &[std::path::PathBuf],
    params: &DmpParams,
) -> Result<Vec<SkillPrimitive>, String> {
    let mut columns: Vec<String> = ARM_JOINTS
        .iter()
        .map(|j| format!("q_{}", j.trim_start_matches("right_")))
        .collect();
    columns.extend(["x", "y", "z", "qx", "qy", "qz", "qw"].map(|c| format!("ee_{c}")));
    let spec = CsvSpec {
        columns: Some(columns),
        time_column: "time".into(),
        label_columns: vec!["skill_id".into()],
        text_columns: vec![],
    };
    let mut joint: Vec<Vec<Demo>> = vec![Vec::new(); Skill::ALL.len()];
    let mut pose: Vec<Vec<PoseDemo>> = vec![Vec::new(); Skill::ALL.len()];
    for f in files {
        let rec = read_csv(f, &spec).map_err(|e| e.to_string())?;
        let ids = &rec.labels[0];
        let s = &rec.series;
        let d = s.dim();
        let mut start = 0;
        for i in 1..=ids.len() {
            if i < ids.len() && ids[i] == ids[start] {
                continue;
            }
            let id = ids[start];
            // Include the next row (the shared boundary) when there is one.
            let end = (i + 1).min(ids.len());
            if (0..Skill::ALL.len() as i64).contains(&id) && end - start >= 3 {
                let k = id as usize;
                let t0 = s.time[start];
                let time: Vec<f64> = s.time[start..end].iter().map(|t| t - t0).collect();
                let row = |t: usize| &s.data[t * d..(t + 1) * d];
                let bad =
                    |e: crate::primitive::DemoError| format!("{}: skill {id}: {e}", f.display());
                let q: Vec<f64> = (start..end).flat_map(|t| row(t)[..7].to_vec()).collect();
                joint[k].push(Demo::new(time.clone(), 7, q).map_err(bad)?);
                let pos = (start..end)
                    .map(|t| [row(t)[7], row(t)[8], row(t)[9]])
                    .collect();
                let ori = (start..end)
                    .map(|t| [row(t)[10], row(t)[11], row(t)[12], row(t)[13]])
                    .collect();
                pose[k].push(PoseDemo::new(time, pos, ori).map_err(bad)?);
            }
            start = i;
        }
    }
    (0..Skill::ALL.len())
        .map(|k| {
            let skill = Skill::ALL[k];
            let err =
                |e: crate::primitive::PrimitiveError| format!("primitive of {}: {e}", skill.name());
            if matches!(skill, Skill::Pick | Skill::Place) {
                CartesianDmp::fit(&pose[k], params)
                    .map(SkillPrimitive::Cartesian)
                    .map_err(err)
            } else {
                fit_dmp(&joint[k], params)
                    .map(SkillPrimitive::Joint)
                    .map_err(err)
            }
        })
        .collect()
}

/// A logged run as a monitor training run (the six IMP features, the sample
/// label as the skill).
pub fn run_of_log(name: &str, log: &[LogRow]) -> Result<Run, String> {
    let time: Vec<f64> = log.iter().map(|r| r.t).collect();
    let data: Vec<f64> = log.iter().flat_map(|r| r.features).collect();
    let columns = IMP_FEATURE_NAMES.iter().map(|s| s.to_string()).collect();
    Ok(Run {
        name: name.to_string(),
        series: TimeSeries::new(time, columns, data)?,
        skills: log.iter().map(|r| r.label.clone()).collect(),
    })
}

/// One point of the monitor's trace.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TracePoint {
    /// Time, s.
    pub t: f64,
    /// Skill.
    pub skill: String,
    /// Cumulative log-likelihood L_t.
    pub loglik: f64,
    /// Threshold θ(t).
    pub threshold: f64,
}

/// The supervisor's detector: the log-likelihood monitor, and the skill-outcome
/// check for what the monitor cannot see (an expected event that does not
/// happen). Both see every sample; the monitor's alarm wins if both fire at
/// once. An alarm is handed on after `post` more samples have been added to
/// its window, so that the diagnoser sees the anomaly itself and not only
/// what led up to it (the robot keeps still for that long in the IMP setup;
/// here the motion goes on for `post` samples). The reported alarm time is the
/// time of the alarm, not of the hand-over. Keeps a trace of L_t and θ(t).
pub struct KittingDetector<'m> {
    runner: MonitorRunner<'m>,
    outcome: OutcomeChecker<'m>,
    pending: Option<(Anomaly, usize)>,
    /// Samples added to an alarm's window before it is handed on.
    pub post: usize,
    /// Every modelled sample's L_t and θ(t).
    pub trace: Vec<TracePoint>,
    /// Alarms raised by the outcome check.
    pub outcome_alarms: usize,
    /// Times of the last observation before each [`Detector::reset`] (where
    /// the supervisor restarted detection), so a replay can restart there too.
    pub resets: Vec<f64>,
    last_time: f64,
}

impl<'m> KittingDetector<'m> {
    /// Combine a trained monitor and outcome check.
    pub fn new(model: &'m MonitorModel, outcome: &'m OutcomeModel) -> Result<Self, String> {
        Self::with_detection(model, outcome, model.params.detection())
    }

    /// As [`KittingDetector::new`], with the monitor deciding by `detection`.
    pub fn with_detection(
        model: &'m MonitorModel,
        outcome: &'m OutcomeModel,
        detection: Detection,
    ) -> Result<Self, String> {
        Ok(Self {
            runner: MonitorRunner::with_detection(model, detection).map_err(|e| e.to_string())?,
            outcome: OutcomeChecker::new(outcome),
            pending: None,
            post: 10,
            trace: Vec::new(),
            outcome_alarms: 0,
            resets: Vec::new(),
            last_time: f64::NEG_INFINITY,
        })
    }
}

impl Detector for KittingDetector<'_> {
    fn observe(&mut self, obs: Observation<'_>) -> Option<Anomaly> {
        self.last_time = obs.time;
        let from_outcome = self.outcome.observe(obs);
        let a = self.runner.observe(obs).or_else(|| {
            self.outcome_alarms += from_outcome.is_some() as usize;
            from_outcome
        });
        if let Some(s) = self.runner.status() {
            if self.trace.last().is_none_or(|p| p.t < obs.time) {
                self.trace.push(TracePoint {
                    t: obs.time,
                    skill: obs.skill.to_string(),
                    loglik: s.loglik,
                    threshold: s.threshold,
                });
            }
        }
        if let Some((mut p, left)) = self.pending.take() {
            p.window.push(obs.values.to_vec());
            if left <= 1 {
                return Some(p);
            }
            self.pending = Some((p, left - 1));
            return None;
        }
        match a {
            Some(a) if self.post > 0 => {
                self.pending = Some((a, self.post));
                None
            }
            other => other,
        }
    }

    fn reset(&mut self) {
        self.runner.reset();
        self.outcome.reset();
        self.pending = None;
        self.resets.push(self.last_time);
    }

    /// The outcome check judges a skill's end state on the first sample of the
    /// next skill, and any alarm is held back `post` samples.
    fn settle_steps(&self) -> usize {
        self.post + 1
    }
}

/// Where each anomaly type is seen: `p(skill | type)`, learned from the skills in
/// which the training alarms of each type fired.
///
/// The window models of the diagnoser see only the signals; but a slip cannot
/// happen before the object is lifted and a missed grasp shows at the end of
/// Pick, and the two leave the same empty gripper in the window. The skill
/// is evidence the signals do not carry, so the diagnosis combines both as a
/// naive-Bayes product, `p(c | x, s) ∝ p(c | x) · p(s | c)` (window and skill
/// taken as independent given the type). `p(s | c)` is the posterior mean under
/// a Dirichlet(1, …, 1) prior over the skills seen in training plus one bucket
/// for any other skill, so no type is ever ruled out by its skill alone. A
/// branch skill `base~fault` counts as its base skill.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SkillLikelihood {
    /// Types, in the diagnoser's class order.
    pub classes: Vec<String>,
    /// Skills seen in training.
    pub skills: Vec<String>,
    /// `counts[c][s]`: training alarms of type `c` in skill `s`.
    pub counts: Vec<Vec<usize>>,
}

impl SkillLikelihood {
    /// Count `(type, skill)` pairs of the training alarms; `classes` gives the order.
    pub fn fit(pairs: &[(String, String)], classes: &[String]) -> Self {
        let mut skills: Vec<String> = pairs.iter().map(|(_, s)| base_skill(s).into()).collect();
        skills.sort();
        skills.dedup();
        let mut counts = vec![vec![0; skills.len()]; classes.len()];
        for (c, s) in pairs {
            let (Some(ci), Some(si)) = (
                classes.iter().position(|k| k == c),
                skills.iter().position(|k| k == base_skill(s)),
            ) else {
                continue;
            };
            counts[ci][si] += 1;
        }
        Self {
            classes: classes.to_vec(),
            skills,
            counts,
        }
    }

    /// `p(skill | class c)`: Dirichlet(1) posterior mean over the training skills
    /// and one bucket for all others.
    pub fn prob(&self, c: usize, skill: &str) -> f64 {
        let Some(row) = self.counts.get(c) else {
            return 1.0;
        };
        let n: usize = row.iter().sum();
        let k = match self.skills.iter().position(|s| s == base_skill(skill)) {
            Some(si) => row[si],
            None => 0,
        };
        (k as f64 + 1.0) / (n as f64 + self.skills.len() as f64 + 1.0)
    }
}

/// `pre_place~wall_collision` → `pre_place`.
fn base_skill(skill: &str) -> &str {
    skill.split('~').next().unwrap_or(skill)
}

/// The HMM diagnoser behind the shared [`Diagnoser`] trait: the alarm's window
/// (at `sample_period` s) is scored by the per-type models (calibrated
/// probabilities), combined with the skill of the alarm by [`SkillLikelihood`];
/// if the window models reject the window (the unknown rule of
/// [`crate::introspect::diagnoser`]) the diagnosis is `unknown`. Types listed in
/// `persistent` are persistent, all others (and `unknown`) accidental — an
/// unknown anomaly is first retried, and escalates to a human if retrying fails.
#[derive(Clone)]
pub struct WindowDiagnoser<'d> {
    /// The trained per-type models.
    pub model: &'d HmmDiagnoser,
    /// Where each type is seen (`None`: signals only).
    pub skills: Option<&'d SkillLikelihood>,
    /// Persistent types.
    pub persistent: Vec<String>,
    /// Sample period of the windows, s.
    pub sample_period: f64,
}

impl Diagnoser for WindowDiagnoser<'_> {
    fn diagnose(&self, anomaly: &Anomaly) -> Diagnosis {
        let unknown = || Diagnosis::new(Diagnosis::UNKNOWN, 0.0, Nature::Accidental);
        let n = anomaly.window.len();
        let time: Vec<f64> = (0..n).map(|k| k as f64 * self.sample_period).collect();
        let data: Vec<f64> = anomaly.window.iter().flatten().copied().collect();
        let Ok(series) = TimeSeries::new(time, anomaly.columns.clone(), data) else {
            return unknown();
        };
        let Ok(d) = self.model.diagnose("alarm window", &series) else {
            return unknown();
        };
        let mut post = d.probabilities.clone();
        if let Some(sk) = self.skills {
            post.iter_mut()
                .enumerate()
                .for_each(|(c, p)| *p *= sk.prob(c, &anomaly.skill));
        }
        let z: f64 = post.iter().sum();
        let best = (0..post.len()).max_by(|&a, &b| post[a].total_cmp(&post[b]));
        match (d.label, best) {
            (Some(_), Some(b)) if z > 0.0 => {
                let label = self.model.classes[b].label.clone();
                let nature = if self.persistent.contains(&label) {
                    Nature::Persistent
                } else {
                    Nature::Accidental
                };
                Diagnosis::new(label, post[b] / z, nature)
            }
            _ => Diagnosis::new(Diagnosis::UNKNOWN, d.confidence, Nature::Accidental),
        }
    }
}

/// Does `path` exist as a directory we may write into?
pub fn ensure_dir(path: &Path) -> Result<(), String> {
    std::fs::create_dir_all(path).map_err(|e| format!("{}: {e}", path.display()))
}
