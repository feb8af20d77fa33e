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

pub mod cli;
pub mod gp;
pub mod model_file;
pub mod nav;
pub mod signal;
