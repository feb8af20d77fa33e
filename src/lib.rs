//! # spair — skill-failure introspection and recovery for robots
//!
//! The pipeline, one module per stage:
//!
//! ```text
//! signal ──► hmm (sticky HDP-VAR-HMM segmentation) ──► primitive (DMP) + task graph
//!                 └──► introspect (monitor, diagnoser) ◄──────────────┘
//! live stream ─► Detector ─► Diagnoser ─► RecoveryPolicy ─► world (sim or robot)
//! ```
//!
//! Robots (`robot`) and simulators sit beside the pipeline.

// Numeric kernels index several arrays with the same subscript, as the equations do.
#![allow(clippy::needless_range_loop)]

pub mod anomaly;
pub mod cli;
pub mod gp;
pub mod hmm;
pub mod introspect;
pub mod model_file;
pub mod nav;
pub mod plot;
pub mod primitive;
pub mod robot;
pub mod segment;
pub mod signal;
pub mod sim;
pub mod task;
