//! # spair — skill-failure introspection and recovery for robots
//!
//! A robot running a skill should notice when it goes wrong, say what went wrong,
//! and recover — learning from people instead of failing at the same spot again.
//! Everything in spair is organised around **one interface**, [`anomaly`]:
//!
//! ```text
//! World ─► Detector ─► Human confirms ─► Diagnoser ─► RecoveryPolicy ─► World
//!   ▲                                                     │ escalate
//!   └──────────── learn from the Outcome ◄────────────────┘
//! ```
//!
//! Start with the [`anomaly`] module docs: its traits ([`anomaly::Detector`],
//! [`anomaly::Diagnoser`], [`anomaly::RecoveryPolicy`], [`anomaly::Human`],
//! [`anomaly::World`]) and the [`anomaly::Supervisor`] loop are what the
//! manipulation recovery (reverse execution, human interaction: [`recovery`])
//! and the navigation recovery implement.
//!
//! ## The pipeline that builds the models, one module per stage
//!
//! ```text
//! signal ──► hmm (sticky HDP-VAR-HMM segmentation) ──► primitive (DMP) + task graph
//!                 └──► introspect (monitor, diagnoser) ◄──────────────┘
//! ```
//!
//! * [`signal`] — CSV time series, the IMP feature map, standardisation, streams;
//! * [`hmm`] — the sticky HDP-VAR-HMM (Fox et al. 2011) and its Gibbs sampler;
//! * [`segment`] — demonstrations into movement primitives;
//! * [`primitive`] and [`task`] — DMPs and the task graph with exploring nodes;
//! * [`introspect`] — the log-likelihood monitor (a `Detector`) and the diagnoser;
//! * [`recovery`] — recovery policies;
//! * [`report`] — self-contained HTML report pages;
//! * [`gp`] and [`nav`] — Gaussian processes and navigation maps for the
//!   navigation recovery;
//! * [`ms2l`] — self-supervised navigation from an imperfect sensor policy
//!   (MS2L: DAgger with a sensor-policy supervisor and a recording policy).
//!
//! Robots ([`robot`]: URDF kinematics) and simulators ([`sim`]) sit beside the
//! pipeline; the experiment harnesses that compose them ([`experiments`]) sit
//! on top.
//!
//! ## Glossary
//!
//! * **Skill** — a named stretch of a task that runs and is monitored as one unit:
//!   a kitting phase (Home, Pre-pick, Pick, Lift, Pre-place, Place, Reset) or a
//!   topological edge in navigation. Every observation carries its skill's label;
//!   the monitor keeps one model per skill; an alarm names its skill.
//! * **Primitive** — the learned motion that executes a skill: a DMP (joint space,
//!   or Cartesian for contact skills), learned from every execution of the skill
//!   in the demonstrations.
//! * **Behaviour** — a task-graph node that runs one primitive (the IMP book's
//!   `B`); recovery is stated in behaviours ("reverse to behaviour k").
//! * **Milestone** — the start and goal nodes of the task graph (nodes 0 and 1).
//! * **Exploring node** — a task-graph node added by recovery: it runs a new
//!   primitive from one node and rejoins the task at another.
//! * **Branch** — what human interaction learns for a persistent fault: a DMP from
//!   one demonstration, its goal offset (IMP book Eq. 6.5), the behaviour it
//!   replaces and its exploring node; taken without asking when the fault recurs.
//! * **Anomaly**, **diagnosis**, **outcome** — an alarm with its window; its type,
//!   confidence and nature (*accidental*: retrying works; *persistent*: the motion
//!   must change); how the episode ended, which every policy learns from.
//! * **Cycle** — one object's pass through the kitting task, Home → … → Reset.
//! * **Trial** — one evaluation run of six cycles on an unseen seed under the
//!   `Supervisor`, with or without injected anomalies.
//! * **Occurrence** — one instance of an anomaly that alarms are scored against: an
//!   injection, a recurrence of a standing wall, or a natural failure. The first
//!   alarm within its *latency budget* (a push: 0.5 s; other types: the end of the
//!   skill it struck + 0.5 s) detects it; alarms it explains while its effect lasts
//!   are *repeats*; any other alarm is a false alarm.
//!
//! The same glossary, with the types that implement each term, is `docs/glossary.md`.

// Numeric kernels index several arrays with the same subscript, as the equations do.
#![allow(clippy::needless_range_loop)]

pub mod anomaly;
#[cfg(feature = "sim")]
pub mod experiments;
#[doc(hidden)]
pub mod fuzz_harness;
pub mod gp;
pub mod hmm;
pub mod introspect;
pub mod model_file;
#[cfg(feature = "ms2l")]
pub mod ms2l;
pub mod nav;
pub mod params;
#[cfg(feature = "plot")]
pub mod plot;
pub mod primitive;
pub mod recovery;
pub mod report;
pub mod robot;
pub mod segment;
pub mod signal;
#[cfg(feature = "sim")]
pub mod sim;
pub mod task;
