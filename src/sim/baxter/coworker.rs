//! The human co-worker who hands the objects over.
//!
//! In the IMP kitting experiments a person puts the six objects on the table one
//! at a time, at their own pace, so objects can wait in line while the robot is
//! still busy with the previous one. Here the co-worker brings object `k + 1` a
//! random time after object `k` (uniform in [`ARRIVAL_GAP`], drawn from a stream
//! of its own so that the rest of the run draws the same numbers with or without
//! a queue) and sets it down on the first free [`QUEUE_SPOTS`] spot beside the
//! pick region. When the robot starts a cycle the co-worker slides the object at
//! the head of the line onto the pick spot (the body is moved there and comes to
//! rest); if nobody is waiting the next object is brought straight to the pick
//! spot. The queue spots lie on the side away from the container and below every
//! arm path, so waiting objects never touch the robot (tested).

use super::world::{BaxterScene, ObjectSpec, TABLE_TOP};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rapier3d::prelude::*;
use std::collections::VecDeque;

/// Where waiting objects are put `(x, y)`, m: beside the pick spot, on the side
/// away from the container (the transport path runs towards −y).
pub const QUEUE_SPOTS: [[f32; 2]; 2] = [[0.72, -0.12], [0.72, 0.04]];

/// Time between two arrivals, s (uniform); a cycle takes about 9 s.
pub const ARRIVAL_GAP: (f64, f64) = (2.0, 10.0);

/// When and where one object was brought, and when it was handed over.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Arrival {
    /// Object index (0-based order of the task).
    pub object: usize,
    /// Time the co-worker set it down, s.
    pub arrived: f64,
    /// Queue spot it waited on (`None`: brought straight to the pick spot).
    pub spot: Option<usize>,
    /// Time it was slid onto the pick spot, s.
    pub handed_over: Option<f64>,
    /// How far it moved on its queue spot while waiting, m (anything above a
    /// millimetre means the robot or another object touched it).
    pub drift_while_waiting: f64,
}

/// The co-worker's queue of objects.
#[derive(Debug)]
pub struct CoWorker {
    specs: Vec<ObjectSpec>,
    rng: StdRng,
    /// Objects brought so far (the next to bring is `brought`).
    brought: usize,
    /// Scene indices of the waiting objects, head first, with their spots.
    waiting: VecDeque<(usize, usize)>,
    /// Time the next object is brought, s.
    next_at: f64,
    /// Log of every arrival.
    arrivals: Vec<Arrival>,
}

impl CoWorker {
    /// A co-worker bringing `specs` in order; `seed` seeds the arrival times.
    pub fn new(specs: Vec<ObjectSpec>, seed: u64) -> Self {
        Self {
            specs,
            rng: StdRng::seed_from_u64(seed ^ 0xC0_70_0E_D0_0B_1E_C7),
            brought: 0,
            waiting: VecDeque::new(),
            next_at: 0.0,
            arrivals: Vec::new(),
        }
    }

    /// Every arrival so far.
    pub fn arrivals(&self) -> &[Arrival] {
        &self.arrivals
    }

    /// Number of objects waiting beside the pick region.
    pub fn waiting(&self) -> usize {
        self.waiting.len()
    }

    fn draw_gap(&mut self) -> f64 {
        self.rng.random_range(ARRIVAL_GAP.0..ARRIVAL_GAP.1)
    }

    /// Called once per sample at time `t`: if the next object is due and a queue
    /// spot is free, set it down there.
    pub fn tick(&mut self, world: &mut BaxterScene, t: f64) {
        if self.brought == 0 || self.brought >= self.specs.len() || t < self.next_at {
            return;
        }
        let free = (0..QUEUE_SPOTS.len()).find(|s| self.waiting.iter().all(|&(_, w)| w != *s));
        let Some(spot) = free else {
            return; // the line is full: the co-worker waits until a spot frees
        };
        let [x, y] = QUEUE_SPOTS[spot];
        let idx = world.spawn_object(&self.specs[self.brought], x, y, TABLE_TOP);
        self.waiting.push_back((idx, spot));
        self.arrivals.push(Arrival {
            object: self.brought,
            arrived: t,
            spot: Some(spot),
            handed_over: None,
            drift_while_waiting: 0.0,
        });
        self.brought += 1;
        self.next_at = t + self.draw_gap();
    }

    /// Start of a cycle at time `t`: put the next object on the pick spot at
    /// `(x, y)` and return its world index (`None` when all were handed over).
    pub fn hand_over(&mut self, world: &mut BaxterScene, t: f64, x: f32, y: f32) -> Option<usize> {
        let handed = self
            .arrivals
            .iter()
            .filter(|a| a.handed_over.is_some())
            .count();
        if handed >= self.specs.len() {
            return None;
        }
        if let Some((idx, spot)) = self.waiting.pop_front() {
            let h = world.objects[idx].spec.shape.height();
            let mut drift = 0.0;
            if let Some(b) = world.pw.bodies.get_mut(world.objects[idx].body) {
                let [qx, qy] = QUEUE_SPOTS[spot];
                let p = b.translation();
                drift = ((p.x - qx).powi(2) + (p.y - qy).powi(2)).sqrt() as f64;
                b.set_position(
                    Pose::from_translation(Vector::new(x, y, TABLE_TOP + h / 2.0)),
                    true,
                );
                b.set_linvel(Vector::ZERO, true);
                b.set_angvel(Vector::ZERO, true);
            }
            if let Some(a) = self.arrivals.iter_mut().find(|a| a.handed_over.is_none()) {
                a.handed_over = Some(t);
                a.drift_while_waiting = drift;
            }
            return Some(idx);
        }
        let idx = world.spawn_object(&self.specs[self.brought], x, y, TABLE_TOP);
        self.arrivals.push(Arrival {
            object: self.brought,
            arrived: t,
            spot: None,
            handed_over: Some(t),
            drift_while_waiting: 0.0,
        });
        self.brought += 1;
        self.next_at = t + self.draw_gap();
        Some(idx)
    }
}
