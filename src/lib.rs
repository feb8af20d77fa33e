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
//! pipeline.

// Numeric kernels index several arrays with the same subscript, as the equations do.
#![allow(clippy::needless_range_loop)]

pub mod anomaly;
#[doc(hidden)]
pub mod fuzz_harness;
pub mod gp;
pub mod hmm;
pub mod introspect;
#[cfg(feature = "sim")]
pub mod kitting;
pub mod model_file;
#[cfg(feature = "ms2l")]
pub mod ms2l;
pub mod nav;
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
