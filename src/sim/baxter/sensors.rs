//! Sensor models: wrist F/T, tactile pads, end-effector pose and twist.
//! See the module doc of [`super`] for what each measures.

use super::world::BaxterScene;
use rand::rngs::StdRng;
use rand::RngExt;
use rapier3d::prelude::*;

/// Taxel rows (along the finger) and columns (across it).
pub const TAXEL_ROWS: usize = 7;
/// Taxel columns.
pub const TAXEL_COLS: usize = 4;
/// Taxel pitch, m.
pub const TAXEL_PITCH: f32 = 0.004;
/// Width of the Gaussian kernel spreading a contact force over taxels, m.
pub const TAXEL_SIGMA: f32 = 0.003;

/// Noise and bias levels of the sensors.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SensorNoise {
    /// F/T force noise σ, N.
    pub force_sigma: f64,
    /// F/T moment noise σ, N·m.
    pub moment_sigma: f64,
    /// Largest |bias| per F/T axis (drawn uniformly per run), N or N·m/10.
    pub bias_max: f64,
    /// Taxel noise σ, N.
    pub taxel_sigma: f64,
    /// Object-pose "camera" noise σ, m.
    pub camera_sigma: f64,
}

impl Default for SensorNoise {
    fn default() -> Self {
        Self {
            force_sigma: 0.03,
            moment_sigma: 0.003,
            bias_max: 0.5,
            taxel_sigma: 0.002,
            camera_sigma: 0.002,
        }
    }
}

/// A standard normal draw (Box–Muller) from the run's RNG.
pub fn gauss(rng: &mut StdRng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn pair_forces(
    world: &BaxterScene,
    c: ColliderHandle,
    mut f: impl FnMut(ColliderHandle, Vector, Vector),
) {
    let dt = world.dt;
    for pair in world.pw.contact_pairs_with(c) {
        let (other, sign) = if pair.collider1 == c {
            (pair.collider2, -1.0)
        } else {
            (pair.collider1, 1.0)
        };
        let Some(c1) = world.pw.colliders.get(pair.collider1) else {
            continue;
        };
        let pose1 = *c1.position();
        for m in pair.manifolds() {
            for p in &m.points {
                if p.data.impulse <= 0.0 {
                    continue;
                }
                // Normal points out of collider1; the impulse pushes collider2 along it.
                let force = m.data.normal * (sign * p.data.impulse / dt);
                let point = pose1.transform_point(p.local_p1);
                f(other, force, point);
            }
        }
    }
}

/// True wrench `[fx, fy, fz, mx, my, mz]` on the distal side of the wrist, in the
/// `right_hand` frame about its origin (N, N·m). `held_prev_vel` is the held
/// object's linear velocity one physics step ago.
pub fn wrist_wrench(world: &BaxterScene, held_prev_vel: Option<Vector>) -> [f64; 6] {
    let Some(hand) = world.pw.bodies.get(world.hand) else {
        return [0.0; 6];
    };
    let origin = hand.position().translation;
    let held = world.grasp.map(|(_, i)| world.objects[i].collider);
    let mut f_tot = Vector::ZERO;
    let mut m_tot = Vector::ZERO;
    let mut add = |f: Vector, p: Vector| {
        f_tot += f;
        m_tot += (p - origin).cross(f);
    };
    for &c in &world.distal_colliders {
        pair_forces(world, c, |other, f, p| {
            if !world.distal_colliders.contains(&other) && Some(other) != held {
                add(f, p);
            }
        });
    }
    if let Some(g) = world.pw.bodies.get(world.gripper) {
        if world.push != Vector::ZERO {
            add(world.push, g.center_of_mass());
        }
    }
    if let (Some((_, i)), Some(v0)) = (world.grasp, held_prev_vel) {
        let o = &world.objects[i];
        if let Some(rb) = world.pw.bodies.get(o.body) {
            let a = (rb.linvel() - v0) / world.dt;
            // Contacts the held object makes with the world (not the gripper).
            let mut f_env = Vector::ZERO;
            pair_forces(world, o.collider, |other, f, _| {
                if !world.distal_colliders.contains(&other) {
                    f_env += f;
                }
            });
            // Newton on the object: F_gripper→obj = m a − m g − F_env; the sensor
            // feels the opposite.
            let f_obj = -(a * o.spec.mass - world.pw.gravity * o.spec.mass - f_env);
            add(f_obj, rb.center_of_mass());
        }
    }
    let r = hand.position().rotation;
    let f = r.inverse() * f_tot;
    let m = r.inverse() * m_tot;
    [
        f.x as f64, f.y as f64, f.z as f64, m.x as f64, m.y as f64, m.z as f64,
    ]
}

/// True taxel forces of pad `k` (0 = l, 1 = r), row-major `r * 4 + c`, N.
pub fn tactile(world: &BaxterScene, k: usize) -> [f64; 28] {
    let mut out = [0.0f64; 28];
    let Some(pad) = world.pw.bodies.get(world.pads[k]) else {
        return out;
    };
    let pose = *pad.position();
    let c = world.pad_colliders[k];
    let inv2s2 = 1.0 / (2.0 * TAXEL_SIGMA * TAXEL_SIGMA);
    pair_forces(world, c, |other, f, p| {
        if world.distal_colliders.contains(&other) {
            return;
        }
        let local = pose.inverse_transform_point(p);
        let fl = pose.rotation.inverse() * f;
        let normal = fl.y.abs();
        let mut w = [0.0f32; 28];
        let mut sum = 0.0;
        for r in 0..TAXEL_ROWS {
            for col in 0..TAXEL_COLS {
                let tx = (col as f32 - 1.5) * TAXEL_PITCH;
                let tz = (r as f32 - 3.0) * TAXEL_PITCH;
                let d2 = (local.x - tx).powi(2) + (local.z - tz).powi(2);
                let v = (-d2 * inv2s2).exp();
                w[r * TAXEL_COLS + col] = v;
                sum += v;
            }
        }
        if sum > 1e-6 {
            for i in 0..28 {
                out[i] += (normal * w[i] / sum) as f64;
            }
        }
    });
    out
}

/// End-effector (`right_gripper`) pose `[x, y, z, qx, qy, qz, qw]` and twist
/// `[vx, vy, vz, wx, wy, wz]` in the base frame.
pub fn ee_pose_twist(world: &BaxterScene) -> ([f64; 7], [f64; 6]) {
    let Some(t) = world.pw.bodies.get(world.tool) else {
        return ([0.0; 7], [0.0; 6]);
    };
    let p = t.position();
    let mut q = p.rotation;
    if q.w < 0.0 {
        q = -q;
    }
    let v = t.linvel();
    let w = t.angvel();
    (
        [
            p.translation.x,
            p.translation.y,
            p.translation.z,
            q.x,
            q.y,
            q.z,
            q.w,
        ]
        .map(|x| x as f64),
        [v.x, v.y, v.z, w.x, w.y, w.z].map(|x| x as f64),
    )
}

/// Everything the robot senses at one sample, with bias and noise applied.
#[derive(Debug, Clone, Copy)]
pub struct SensorFrame {
    /// Wrist wrench `[fx, fy, fz, mx, my, mz]`, N and N·m.
    pub wrench: [f64; 6],
    /// Left pad taxels, N.
    pub tactile_l: [f64; 28],
    /// Right pad taxels, N.
    pub tactile_r: [f64; 28],
    /// Tool pose `[x, y, z, qx, qy, qz, qw]`.
    pub pose: [f64; 7],
    /// Tool twist `[vx, vy, vz, wx, wy, wz]`.
    pub twist: [f64; 6],
    /// The IMP feature vector.
    pub features: [f64; 6],
}

/// Read every sensor: the F/T wrench plus the run's `bias` and noise, the
/// tactile pads plus noise (clamped at zero: a taxel measures pressure), the
/// tool pose and twist, and the IMP features computed from them. The noise
/// draws come in a fixed order (wrench, left pad, right pad), so a seeded run
/// is reproducible.
pub fn sense(
    world: &BaxterScene,
    held_prev_vel: Option<Vector>,
    bias: &[f64],
    noise: &SensorNoise,
    rng: &mut StdRng,
) -> SensorFrame {
    let w = wrist_wrench(world, held_prev_vel);
    let mut wrench = [0.0; 6];
    for k in 0..6 {
        let sd = if k < 3 {
            noise.force_sigma
        } else {
            noise.moment_sigma
        };
        wrench[k] = w[k] + bias.get(k).copied().unwrap_or(0.0) + sd * gauss(rng);
    }
    let mut tactile_l = tactile(world, 0);
    let mut tactile_r = tactile(world, 1);
    for v in tactile_l.iter_mut().chain(tactile_r.iter_mut()) {
        *v = (*v + noise.taxel_sigma * gauss(rng)).max(0.0);
    }
    let (pose, twist) = ee_pose_twist(world);
    let features = crate::signal::imp_features_row(crate::signal::ImpFeatureInput {
        wrench: &wrench,
        twist: &twist,
        tactile_left: &tactile_l,
        tactile_right: &tactile_r,
    });
    SensorFrame {
        wrench,
        tactile_l,
        tactile_r,
        pose,
        twist,
        features,
    }
}
