//! Run the kitting task and record it: CSV rows, ground truth, feature plot.

use super::anomaly::{
    natural_failure, schedule, AnomalyEvent, AnomalyKind, AnomalyRates, Scheduled,
};
use super::coworker::{Arrival, CoWorker};
use super::sensors::{gauss, sense, SensorFrame, SensorNoise};
use super::task::{home_joints, plan_object, tool_position, SkillPlan};
use super::world::{kitting_objects, pick_spot, BaxterScene, ARM_JOINTS};
use super::{SimError, Skill};
use crate::robot::RobotModel;
use crate::signal::IMP_FEATURE_NAMES;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rapier3d::prelude::*;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Parameters of one recorded run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RunParams {
    /// URDF of the robot.
    pub urdf: PathBuf,
    /// Seed of everything random in the run.
    pub seed: u64,
    /// Sensor rate, Hz.
    pub rate: f64,
    /// Physics steps per sensor sample.
    pub substeps: usize,
    /// Objects in the run (at most 6).
    pub objects: usize,
    /// Anomaly probabilities per object.
    pub anomalies: AnomalyRates,
    /// Sensor noise.
    pub noise: SensorNoise,
}

impl RunParams {
    /// Defaults: 100 Hz, 2 physics steps per sample (200 Hz physics), six objects.
    pub fn new(urdf: PathBuf, seed: u64) -> Self {
        Self {
            urdf,
            seed,
            rate: 100.0,
            substeps: 2,
            objects: 6,
            anomalies: AnomalyRates::default(),
            noise: SensorNoise::default(),
        }
    }
}

/// A recorded run.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// CSV header columns.
    pub columns: Vec<String>,
    /// CSV text (header and rows).
    pub csv: String,
    /// Sample times, s.
    pub time: Vec<f64>,
    /// Skill id per row.
    pub skill_ids: Vec<usize>,
    /// The six IMP features per row.
    pub features: Vec<[f64; 6]>,
    /// Injected anomalies and natural failures (ground truth).
    pub anomalies: Vec<AnomalyEvent>,
    /// When each object was brought and handed over (the queue).
    pub arrivals: Vec<Arrival>,
    /// What the robot perceived at the start of each object's cycle.
    pub perceived: Vec<super::task::Perception>,
    /// Simulated time, s.
    pub sim_time: f64,
}

/// The CSV columns, in order (units: s, N, N·m, m, rad, rad/s, N·m, m).
pub fn csv_columns() -> Vec<String> {
    let mut c: Vec<String> = ["time", "skill", "skill_id", "object", "anomaly"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for n in ["fx", "fy", "fz", "mx", "my", "mz"] {
        c.push(n.into());
    }
    for side in ["l", "r"] {
        for i in 0..28 {
            c.push(format!("taxel_{side}_{i:02}"));
        }
    }
    for n in [
        "x", "y", "z", "qx", "qy", "qz", "qw", "vx", "vy", "vz", "wx", "wy", "wz",
    ] {
        c.push(format!("ee_{n}"));
    }
    for pre in ["q", "qd", "effort"] {
        for j in ARM_JOINTS {
            c.push(format!("{pre}_{}", j.trim_start_matches("right_")));
        }
    }
    for n in ["gripper_l", "gripper_r", "gripper_closed", "grasped"] {
        c.push(n.into());
    }
    for n in IMP_FEATURE_NAMES {
        c.push(n.into());
    }
    c
}

/// An injected disturbance while it lasts.
pub(super) struct Active {
    pub(super) kind: AnomalyKind,
    pub(super) start: f64,
    pub(super) end: f64,
    pub(super) body: Option<RigidBodyHandle>,
    pub(super) dir: Vector,
}

/// Apply the active disturbances at time `t` (the push of a human collision)
/// and end those whose time is over (remove a tool moved into the path).
pub(super) fn update_disturbances(world: &mut BaxterScene, active: &mut Vec<Active>, t: f64) {
    active.retain(|a| {
        if t >= a.end {
            if a.kind == AnomalyKind::HumanCollision {
                world.push = Vector::ZERO;
            }
            if let Some(b) = a.body {
                world.pw.remove_body(b);
            }
            false
        } else {
            if a.kind == AnomalyKind::HumanCollision {
                world.push = a.dir * 40.0;
            }
            true
        }
    });
}

/// Half extents of the wall of a wall collision (x, y, z), m: a thin plate
/// across the transport path, narrow enough (12 cm) that it blocks the
/// transport (Pre-place) but not the return to home (Reset).
pub const WALL_HALF: [f32; 3] = [0.06, 0.01, 0.12];
/// Half extents of the tool of a tool collision, m: a box on the middle of
/// the transport path.
pub const TOOL_HALF: [f32; 3] = [0.03, 0.03, 0.03];

/// The co-worker takes back the tools left on the path (at the end of their
/// cycle): they are removed at the next [`update_disturbances`]. Whether there
/// was one.
pub(super) fn take_back_tools(active: &mut [Active], t: f64) -> bool {
    let mut any = false;
    for a in active
        .iter_mut()
        .filter(|a| a.kind == AnomalyKind::ToolCollision)
    {
        a.end = a.end.min(t);
        any = true;
    }
    any
}

/// Height of the wall's centre above the middle of the transport path, m.
pub const WALL_LIFT: f32 = 0.05;

/// Move from zero joints to `q_home` in 1.5 s and settle 0.5 s (not recorded).
pub(super) fn warm_up(world: &mut BaxterScene, q_home: &[f64]) {
    let warm = SkillPlan {
        skill: Skill::Home,
        path: vec![vec![0.0; 7], q_home.to_vec()],
        move_time: 1.5,
        duration: 2.0,
    };
    let dt = world.dt as f64;
    for s in 0..(warm.duration / dt).round() as usize {
        world.set_arm_targets(&warm.at(s as f64 * dt));
        world.step();
    }
}

/// The run's constant F/T bias: uniform in ±`bias_max` N per force axis and a
/// tenth of that (N·m) per moment axis.
pub(super) fn draw_bias(noise: &SensorNoise, rng: &mut StdRng) -> Vec<f64> {
    (0..6)
        .map(|i| {
            let b = noise.bias_max * (2.0 * rng.random::<f64>() - 1.0);
            if i < 3 {
                b
            } else {
                b * 0.1
            }
        })
        .collect()
}

/// Simulate one kitting run.
pub fn record_run(params: &RunParams) -> Result<RunOutput, SimError> {
    if !(params.rate > 0.0 && params.rate <= 1000.0) || params.substeps == 0 || params.objects == 0
    {
        return Err(SimError::BadParameter {
            name: "rate/substeps/objects",
            problem: "rate in (0, 1000] Hz, substeps ≥ 1 and objects ≥ 1".into(),
        });
    }
    let mut rng = StdRng::seed_from_u64(params.seed);
    let model = RobotModel::load(&params.urdf)?;
    let chain = model.chain("base", "right_gripper")?;
    let dt = (1.0 / params.rate / params.substeps as f64) as f32;
    let mut world = BaxterScene::new(&params.urdf, dt)?;
    let q_home = home_joints(&chain)?;
    // Warm-up (not recorded): from zero joints to home in 1.5 s, settle 0.5 s.
    warm_up(&mut world, &q_home);
    let bias = draw_bias(&params.noise, &mut rng);
    let objects = kitting_objects();
    let coworker = CoWorker::new(
        objects.iter().take(params.objects).cloned().collect(),
        params.seed,
    );
    let mut rec = Recorder::new(params, world, chain, rng, bias, coworker);
    for (i, spec) in objects.iter().take(params.objects).enumerate() {
        if !rec.object(i, spec, &q_home)? {
            break;
        }
    }
    Ok(rec.finish())
}

/// A run being recorded: the world, what drives it, and the rows so far.
struct Recorder<'a> {
    params: &'a RunParams,
    world: BaxterScene,
    chain: crate::robot::Chain,
    rng: StdRng,
    /// The run's constant F/T bias.
    bias: Vec<f64>,
    coworker: CoWorker,
    out: RunOutput,
    /// Disturbances in effect.
    active: Vec<Active>,
    /// Simulated time of the next sample, s.
    t: f64,
}

impl<'a> Recorder<'a> {
    fn new(
        params: &'a RunParams,
        world: BaxterScene,
        chain: crate::robot::Chain,
        rng: StdRng,
        bias: Vec<f64>,
        coworker: CoWorker,
    ) -> Self {
        let columns = csv_columns();
        let mut csv = columns.join(",");
        csv.push('\n');
        Self {
            params,
            world,
            chain,
            rng,
            bias,
            coworker,
            out: RunOutput {
                columns,
                csv,
                time: Vec::new(),
                skill_ids: Vec::new(),
                features: Vec::new(),
                anomalies: Vec::new(),
                arrivals: Vec::new(),
                perceived: Vec::new(),
                sim_time: 0.0,
            },
            active: Vec::new(),
            t: 0.0,
        }
    }

    /// One object's cycle: the co-worker slides it onto the pick spot, the
    /// camera sees it (ground truth plus Gaussian noise), the robot runs its
    /// skills; whatever is not in the container is taken away after. `false`
    /// when no object was left to hand over.
    fn object(
        &mut self,
        i: usize,
        spec: &super::world::ObjectSpec,
        q_home: &[f64],
    ) -> Result<bool, SimError> {
        let (ox, oy) = pick_spot(&mut self.rng);
        let Some(idx) = self.coworker.hand_over(&mut self.world, self.t, ox, oy) else {
            return Ok(false);
        };
        let noise = &self.params.noise;
        let seen = (
            ox as f64 + noise.camera_sigma * gauss(&mut self.rng),
            oy as f64 + noise.camera_sigma * gauss(&mut self.rng),
        );
        let plan = plan_object(&self.chain, q_home, spec, seen, i)?;
        self.out
            .perceived
            .push(super::task::Perception::new(spec, seen, i));
        let mut scheduled = schedule(&self.params.anomalies, false, &mut self.rng);
        for sp in &plan {
            let skill_start = self.t;
            self.skill(sp, i, idx, &mut scheduled);
            let holding = self.world.grasp.is_some_and(|(_, k)| k == idx);
            if let Some(e) = natural_failure(sp.skill, holding, &self.out.anomalies, i, skill_start)
            {
                self.out.anomalies.push(e);
            }
        }
        if !self.world.object_in_container(idx) {
            self.world.remove_object(idx);
        }
        take_back_tools(&mut self.active, self.t);
        update_disturbances(&mut self.world, &mut self.active, self.t);
        Ok(true)
    }

    /// One skill execution of object `i` (body `idx`), sample by sample; the
    /// scheduled anomaly is injected when its moment comes.
    fn skill(&mut self, sp: &SkillPlan, i: usize, idx: usize, scheduled: &mut Option<Scheduled>) {
        let dt_sample = 1.0 / self.params.rate;
        let n = (sp.duration * self.params.rate).round() as usize;
        for s in 0..n {
            let tl = s as f64 * dt_sample;
            self.world.set_arm_targets(&sp.at(tl));
            // Gripper: close after the pick descent, open after the place descent.
            match sp.skill {
                Skill::Pick if tl >= sp.move_time => self.world.command_gripper(false, 20.0),
                Skill::Place if tl >= sp.move_time => self.world.command_gripper(true, 20.0),
                Skill::Home if s == 0 => self.world.command_gripper(true, 20.0),
                _ => {}
            }
            if let Some((kind, skill, frac)) = *scheduled {
                if skill == sp.skill && tl >= frac * sp.duration {
                    *scheduled = None;
                    self.inject(kind, sp, i, idx);
                }
            }
            update_disturbances(&mut self.world, &mut self.active, self.t);
            self.coworker.tick(&mut self.world, self.t);
            self.sample(sp, i);
            self.t += dt_sample;
        }
    }

    /// Inject `kind` now, and log it as ground truth.
    fn inject(&mut self, kind: AnomalyKind, sp: &SkillPlan, i: usize, idx: usize) {
        let ev = inject(
            &mut self.world,
            &self.chain,
            kind,
            sp,
            idx,
            self.t,
            &mut self.rng,
        );
        let event = AnomalyEvent::injected(kind, sp.skill, i, ev.start, ev.end);
        self.out.anomalies.push(event);
        self.active.push(ev);
    }

    /// Step the physics to the next sample, sense, and write the row.
    fn sample(&mut self, sp: &SkillPlan, i: usize) {
        let mut prev_v = None;
        for _ in 0..self.params.substeps {
            prev_v = self
                .world
                .grasp
                .and_then(|(_, k)| self.world.pw.bodies.get(self.world.objects[k].body))
                .map(|b| b.linvel());
            self.world.step();
        }
        let t = self.t;
        let anomaly_on = self.active.iter().any(|a| t >= a.start) as u8;
        let frame = sense(
            &self.world,
            prev_v,
            &self.bias,
            &self.params.noise,
            &mut self.rng,
        );
        let csv = &mut self.out.csv;
        let _ = write!(
            csv,
            "{t:.3},{},{},{i},{anomaly_on}",
            sp.skill.name(),
            sp.skill.id()
        );
        write_values(csv, &self.world, &frame);
        self.out.time.push(t);
        self.out.skill_ids.push(sp.skill.id());
        self.out.features.push(frame.features);
    }

    fn finish(mut self) -> RunOutput {
        self.out.arrivals = self.coworker.arrivals().to_vec();
        self.out.sim_time = self.t;
        self.out
    }
}

/// The values of one CSV row after its labels, in [`csv_columns`] order.
fn write_values(csv: &mut String, world: &BaxterScene, f: &SensorFrame) {
    let mut put = |v: f64| {
        let _ = write!(csv, ",{v:.4}");
    };
    f.wrench
        .iter()
        .chain(&f.tactile_l)
        .chain(&f.tactile_r)
        .chain(&f.pose)
        .chain(&f.twist)
        .for_each(|v| put(*v));
    let (q, qd) = world.arm_state();
    q.iter()
        .chain(&qd)
        .chain(&world.efforts())
        .chain(&world.finger_state())
        .for_each(|v| put(*v as f64));
    put(if world.gripper_open_commanded() {
        0.0
    } else {
        1.0
    });
    put(if world.grasp.is_some() { 1.0 } else { 0.0 });
    f.features.iter().for_each(|v| put(*v));
    csv.push('\n');
}

pub(super) fn inject(
    world: &mut BaxterScene,
    chain: &crate::robot::Chain,
    kind: AnomalyKind,
    sp: &SkillPlan,
    obj: usize,
    t: f64,
    rng: &mut StdRng,
) -> Active {
    let mid = tool_position(chain, &sp.at(0.5 * sp.move_time));
    let mid = Vector::new(mid.x as f32, mid.y as f32, mid.z as f32);
    let mut a = Active {
        kind,
        start: t,
        end: f64::INFINITY,
        body: None,
        dir: Vector::ZERO,
    };
    match kind {
        AnomalyKind::HumanCollision => {
            let ang = rng.random_range(0.0..std::f32::consts::TAU);
            a.dir = Vector::new(ang.cos(), ang.sin(), 0.0);
            a.end = t + 0.2;
        }
        AnomalyKind::Slip => {
            world.release();
            world.grasp_inhibit = true;
            world.command_gripper(false, 0.5);
            a.end = t + 0.01;
        }
        AnomalyKind::ToolCollision => {
            // Stays until the end of its cycle ([`take_back_tools`]).
            let half = Vector::new(TOOL_HALF[0], TOOL_HALF[1], TOOL_HALF[2]);
            a.body = Some(world.add_obstacle(mid, half, false));
        }
        AnomalyKind::WallCollision => {
            // Stays: `end` is infinite, so the body is never removed.
            a.body = Some(world.add_obstacle(
                mid + Vector::new(0.0, 0.0, WALL_LIFT),
                Vector::new(WALL_HALF[0], WALL_HALF[1], WALL_HALF[2]),
                false,
            ));
        }
        AnomalyKind::MissedGrasp => {
            if let Some(b) = world.pw.bodies.get_mut(world.objects[obj].body) {
                let p = b.translation();
                b.set_translation(p + Vector::new(0.07, 0.0, 0.0), true);
                b.set_linvel(Vector::ZERO, true);
            }
            a.end = t + 0.01;
        }
    }
    a
}
