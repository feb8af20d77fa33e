//! Anomalies injected into a kitting run, and their ground-truth log.

use super::{SimError, Skill};
use rand::RngExt;

/// The anomaly types of the kitting world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AnomalyKind {
    /// A 40 N horizontal push on the gripper for 0.2 s (a co-worker bumps the arm).
    HumanCollision,
    /// The grasp constraint is released mid-transport and the finger force drops
    /// to 0.5 N: the object slides out and falls.
    Slip,
    /// A tool (a 6 cm box) is left on the arm's free transport path and stays
    /// there for the rest of the cycle (persistent, as in the IMP book: the
    /// arm cannot pass it by retrying; a person shows a way round); the
    /// co-worker takes it back when the cycle ends.
    ToolCollision,
    /// A fixed wall appears in the transport path and stays for the rest of
    /// the trial (persistent; every later transport meets it again).
    WallCollision,
    /// The object is displaced 7 cm just before the pick: the gripper closes on air.
    MissedGrasp,
}

impl AnomalyKind {
    /// All kinds.
    pub const ALL: [AnomalyKind; 5] = [
        AnomalyKind::HumanCollision,
        AnomalyKind::Slip,
        AnomalyKind::ToolCollision,
        AnomalyKind::WallCollision,
        AnomalyKind::MissedGrasp,
    ];

    /// Name used on the command line and in the manifest.
    pub fn name(self) -> &'static str {
        match self {
            AnomalyKind::HumanCollision => "human_collision",
            AnomalyKind::Slip => "slip",
            AnomalyKind::ToolCollision => "tool_collision",
            AnomalyKind::WallCollision => "wall_collision",
            AnomalyKind::MissedGrasp => "missed_grasp",
        }
    }

    /// Parse a name (see [`AnomalyKind::name`]).
    pub fn parse(s: &str) -> Option<Self> {
        AnomalyKind::ALL.into_iter().find(|k| k.name() == s)
    }

    /// Whether the anomaly persists (the cause stays until the motion
    /// changes: a tool left on the path, a wall); the others are accidental.
    pub fn persistent(self) -> bool {
        matches!(
            self,
            AnomalyKind::ToolCollision | AnomalyKind::WallCollision
        )
    }

    /// Whether it stays for the rest of the trial, so that every later cycle
    /// meets it again (a wall); a tool is taken back when its cycle ends.
    pub fn recurs(self) -> bool {
        matches!(self, AnomalyKind::WallCollision)
    }

    /// The skills in which it can physically happen (one is drawn per
    /// injection): a push in any motion; a slip while the object is carried;
    /// a tool left in a free transport path; the wall stands in the transport
    /// to the container; a grasp is missed in Pick.
    pub fn skills(self) -> &'static [Skill] {
        match self {
            AnomalyKind::HumanCollision => &[
                Skill::PrePick,
                Skill::Pick,
                Skill::Lift,
                Skill::PrePlace,
                Skill::Place,
                Skill::Reset,
            ],
            AnomalyKind::Slip => &[Skill::Lift, Skill::PrePlace, Skill::Place],
            AnomalyKind::ToolCollision => &[Skill::PrePick, Skill::PrePlace, Skill::Reset],
            AnomalyKind::WallCollision => &[Skill::PrePlace],
            AnomalyKind::MissedGrasp => &[Skill::Pick],
        }
    }

    /// When in the skill it starts, as a fraction of the skill's duration:
    /// a push or a slip somewhere along the motion (a slip before Place opens
    /// the gripper), an obstacle or a displaced object from the start.
    fn start_fraction(self, rng: &mut impl rand::Rng) -> f64 {
        match self {
            AnomalyKind::HumanCollision => rng.random_range(0.2..0.6),
            AnomalyKind::Slip => rng.random_range(0.2..0.5),
            _ => 0.0,
        }
    }
}

/// An injection drawn for one object: type, skill, start fraction.
pub type Scheduled = (AnomalyKind, Skill, f64);

/// At most one anomaly per object: the first type (in the order of `rates`)
/// whose draw hits, with its skill and start drawn ([`AnomalyKind::skills`]).
/// No second wall while one stands (`wall_standing`).
pub fn schedule(
    rates: &AnomalyRates,
    wall_standing: bool,
    rng: &mut impl rand::Rng,
) -> Option<Scheduled> {
    let mut scheduled = None;
    for &(kind, rate) in &rates.0 {
        let u: f64 = rng.random();
        if scheduled.is_some() || u >= rate || (kind.recurs() && wall_standing) {
            continue;
        }
        let skills = kind.skills();
        let skill = skills[rng.random_range(0..skills.len())];
        scheduled = Some((kind, skill, kind.start_fraction(rng)));
    }
    scheduled
}

/// Per-object injection probabilities, in the order given.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct AnomalyRates(pub Vec<(AnomalyKind, f64)>);

impl AnomalyRates {
    /// Parse `TYPE:RATE,...` (rates in `[0, 1]`; an empty string means none).
    pub fn parse(s: &str) -> Result<Self, SimError> {
        let mut out = Vec::new();
        for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let bad = |problem: String| SimError::BadParameter {
                name: "anomalies",
                problem,
            };
            let (name, rate) = part
                .split_once(':')
                .ok_or_else(|| bad(format!("`{part}` is not TYPE:RATE")))?;
            let kind = AnomalyKind::parse(name.trim()).ok_or_else(|| {
                let names: Vec<_> = AnomalyKind::ALL.iter().map(|k| k.name()).collect();
                bad(format!(
                    "unknown type `{name}` (known: {})",
                    names.join(", ")
                ))
            })?;
            let rate: f64 = rate
                .trim()
                .parse()
                .map_err(|_| bad(format!("rate `{rate}` is not a number")))?;
            if !(0.0..=1.0).contains(&rate) {
                return Err(bad(format!("rate {rate} is not in [0, 1]")));
            }
            out.push((kind, rate));
        }
        Ok(AnomalyRates(out))
    }
}

/// One injected anomaly, as logged in the manifest.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AnomalyEvent {
    /// Type.
    pub kind: AnomalyKind,
    /// Skill during which it started.
    pub skill: Skill,
    /// Object index (0-based) of the cycle.
    pub object: usize,
    /// Start time, s (the CSV `time`).
    pub start_time: f64,
    /// Duration of the disturbance, s (`None`: until the end of the run).
    pub duration: Option<f64>,
    /// `"accidental"` or `"persistent"` for an injected anomaly; `"natural"`
    /// for a failure nobody injected (logged by the supervised world's ground
    /// truth, e.g. the fingers struck the object and the grasp failed).
    pub nature: &'static str,
}

impl AnomalyEvent {
    /// The log entry of `kind` injected during `skill` of object `object`,
    /// active from `start` to `end` s (`end` infinite: until the end of the run).
    pub fn injected(kind: AnomalyKind, skill: Skill, object: usize, start: f64, end: f64) -> Self {
        Self {
            kind,
            skill,
            object,
            start_time: start,
            duration: end.is_finite().then_some(end - start),
            nature: if kind.persistent() {
                "persistent"
            } else {
                "accidental"
            },
        }
    }
}

/// Ground truth of a failure nobody injected: at the end of Pick, Lift or
/// Pre-place the gripper should hold the object. If it does not (`holding` is
/// false) and no event is logged for this object yet, the failure is a
/// *natural* missed grasp (end of Pick) or slip (later), dated at the start of
/// the skill (`skill_start`, s): e.g. the fingers struck the object on the
/// descent and knocked it over.
pub fn natural_failure(
    skill: Skill,
    holding: bool,
    events: &[AnomalyEvent],
    object: usize,
    skill_start: f64,
) -> Option<AnomalyEvent> {
    if !matches!(skill, Skill::Pick | Skill::Lift | Skill::PrePlace) || holding {
        return None;
    }
    if events.iter().any(|e| e.object == object) {
        return None;
    }
    let kind = if skill == Skill::Pick {
        AnomalyKind::MissedGrasp
    } else {
        AnomalyKind::Slip
    };
    Some(AnomalyEvent {
        kind,
        skill,
        object,
        start_time: skill_start,
        duration: None,
        nature: "natural",
    })
}
