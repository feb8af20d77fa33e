//! Stage 3, primitives: one DMP per skill from every execution of it in the
//! demonstrations.

use super::{stage, KittingError};
use crate::primitive::learn::fit_dmp;
use crate::primitive::{CartesianDmp, Demo, DmpParams, PoseDemo};
use crate::signal::{read_csv, CsvSpec};
use crate::sim::baxter::kitting::SkillPrimitive;
use crate::sim::baxter::world::ARM_JOINTS;
use crate::sim::baxter::Skill;

/// Learn one primitive per skill from the demonstration CSVs (skill from
/// `skill_id`; every contiguous execution of a skill is one demonstration):
/// a joint-space DMP on `q_*` for the free-space skills, a Cartesian DMP on
/// the tool pose `ee_x … ee_qw` for the contact skills Pick and Place.
pub fn learn_skill_primitives(
    files: &[std::path::PathBuf],
    params: &DmpParams,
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

