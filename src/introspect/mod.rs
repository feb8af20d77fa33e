//! Introspection: noticing that a skill went wrong and saying what went wrong
//! (the IMP/SPAIR monitor and diagnoser of Wu, Rojas et al.).
//!
//! - [`diagnoser`]: one sticky HDP-VAR-HMM per anomaly type, calibrated
//!   confidence and an `unknown` answer for types never seen;
//! - [`baselines`]: linfa classifiers on per-window summary features;
//! - [`cv`]: stratified k-fold splits and the confusion-matrix report.

pub mod baselines;
pub mod cv;
pub mod diagnoser;
