//! The composing layer: the experiment harnesses, one function per stage, each
//! building its world from the simulators, the learners from the library, and
//! a typed report. Nothing below this layer imports it.
//!
//! * [`kitting`] — the IMP/SPAIR manipulation pipeline on the simulated Baxter;
//! * [`navigation`] — Del Duchetto et al. (RA-L 2018) on the simulated Scitos:
//!   detection and recovery curves, and online learning on a route;
//! * [`ms2l`] — MS2L's DAgger iterations, β ablation and policy comparison.

pub mod kitting;
#[cfg(feature = "ms2l")]
pub mod ms2l;
#[cfg(feature = "plot")]
pub mod navigation;
