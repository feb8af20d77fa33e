//! The composing layer: the experiments that run spair's pipelines end to end
//! on the simulators, one function per stage. Nothing below this layer
//! imports it.
//!
//! * [`kitting`] — the IMP/SPAIR manipulation pipeline on the simulated Baxter.

pub mod kitting;
