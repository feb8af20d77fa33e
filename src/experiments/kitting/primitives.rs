//! Stage 3, primitives: one DMP per skill from every execution of it in the
//! demonstrations.

use super::{stage, KittingError};
use crate::primitive::cartesian::quat_to_xyzw;
use crate::primitive::learn::fit_dmp;
use crate::primitive::{CartesianDmp, Demo, Dmp, DmpValidParams, PoseDemo};
use crate::primitive::{PrimitiveError, PrimitiveExecutor};
use crate::robot::Chain;
use crate::signal::{read_csv, CsvSpec};
use crate::sim::baxter::task::ik;
use crate::sim::baxter::world::ARM_JOINTS;
use crate::sim::baxter::Skill;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

/// A learned primitive of one skill.
#[derive(Debug, Clone)]
pub enum SkillPrimitive {
    /// A joint-space DMP (free-space motions).
    Joint(Dmp),
    /// A Cartesian DMP of the tool pose (Ude 2014), turned into joint
    /// set-points by IK at every sample: the contact skills (Pick, Place),
    /// whose straight approach line a joint-space DMP does not keep when the
    /// goal moves.
    Cartesian(CartesianDmp),
}

/// The robot's learned primitives, one per skill (index = skill id), with the
/// arm's kinematic chain for the Cartesian ones.
#[derive(Debug, Clone)]
pub struct SkillPrimitives {
    /// The primitives.
    pub primitives: Vec<SkillPrimitive>,
    /// The arm (base → right_gripper).
    pub chain: Chain,
}

fn rollout_failed(problem: String) -> PrimitiveError {
    PrimitiveError::BadParameter {
        name: "rollout",
        problem,
    }
}

impl PrimitiveExecutor for SkillPrimitives {
    fn rollout(
        &self,
        id: usize,
        from: &[f64],
        goal: &[f64],
        tau: f64,
        dt: f64,
    ) -> Result<Vec<Vec<f64>>, PrimitiveError> {
        match self.primitives.get(id) {
            None => Err(rollout_failed(format!("no primitive {id}"))),
            Some(SkillPrimitive::Joint(d)) => {
                let tr = d.rollout(from, goal, tau, dt)?;
                Ok((0..tr.time.len()).map(|k| tr.row(k).to_vec()).collect())
            }
            Some(SkillPrimitive::Cartesian(c)) => self.cartesian(c, from, goal, tau, dt),
        }
    }
}

impl SkillPrimitives {
    /// A Cartesian DMP from the tool pose of `from` to that of `goal`, turned
    /// into joint set-points by IK at every sample (seeded with the previous).
    fn cartesian(
        &self,
        c: &CartesianDmp,
        from: &[f64],
        goal: &[f64],
        tau: f64,
        dt: f64,
    ) -> Result<Vec<Vec<f64>>, PrimitiveError> {
        let a = self.chain.pose_unchecked(from);
        let b = self.chain.pose_unchecked(goal);
        let (pa, qa) = (a.translation.vector, quat_to_xyzw(&a.rotation));
        let (pb, qb) = (b.translation.vector, quat_to_xyzw(&b.rotation));
        let tr = c.rollout(pa.as_slice(), &qa, pb.as_slice(), &qb, tau, dt)?;
        let mut seed = from.to_vec();
        let mut out = Vec::with_capacity(tr.time.len());
        for (p, q) in tr.position.iter().zip(&tr.orientation) {
            let rot = UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]));
            let pose = Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), rot);
            seed = ik(&self.chain, "cartesian primitive", pose, &seed)
                .map_err(|e| rollout_failed(e.to_string()))?;
            out.push(seed.clone());
        }
        Ok(out)
    }
}

/// Learn one primitive per skill from the demonstration CSVs (skill from
/// `skill_id`; every contiguous execution of a skill is one demonstration):
/// a joint-space DMP on `q_*` for the free-space skills, a Cartesian DMP on
/// the tool pose `ee_x … ee_qw` for the contact skills Pick and Place.
pub fn learn_skill_primitives(
    files: &[std::path::PathBuf],
    params: &DmpValidParams,
) -> Result<Vec<SkillPrimitive>, KittingError> {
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
        let rec = read_csv(f, &spec).map_err(stage("primitives"))?;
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
                let bad = stage(format!("primitives: {}: skill {id}", f.display()));
                let q: Vec<f64> = (start..end).flat_map(|t| row(t)[..7].to_vec()).collect();
                joint[k].push(Demo::new(time.clone(), 7, q).map_err(bad)?);
                let pos = (start..end)
                    .map(|t| [row(t)[7], row(t)[8], row(t)[9]])
                    .collect();
                let ori = (start..end)
                    .map(|t| [row(t)[10], row(t)[11], row(t)[12], row(t)[13]])
                    .collect();
                let bad = stage(format!("primitives: {}: skill {id}", f.display()));
                pose[k].push(PoseDemo::new(time, pos, ori).map_err(bad)?);
            }
            start = i;
        }
    }
    (0..Skill::ALL.len())
        .map(|k| {
            let skill = Skill::ALL[k];
            let err = stage(format!("primitive of {}", skill.name()));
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
