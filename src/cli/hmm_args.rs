//! The sticky HDP-VAR-HMM's command-line options, shared by the subcommands that
//! fit one (`segment`, `diagnose train|eval`); each group takes its defaults from
//! a library preset ([`HdpVarHmmParams::segmentation`],
//! [`HdpVarHmmParams::diagnosis`]). One struct per preset, from one macro: clap
//! keeps a derived default in a static, which a generic struct would share
//! between presets.

use clap::Args;
use spair::hmm::{HdpVarHmmParams, HdpVarHmmValidParams};

macro_rules! hmm_args {
    ($(#[$doc:meta])* $name:ident, $preset:path, $valid:path) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Args)]
        pub struct $name {
            /// Weak-limit truncation L.
            #[arg(long, default_value_t = $valid().truncation())]
            pub truncation: usize,
            /// VAR order r.
            #[arg(long, default_value_t = $valid().ar_order())]
            pub ar_order: usize,
            /// Gibbs iterations per chain.
            #[arg(long, default_value_t = $valid().iterations())]
            pub iterations: usize,
            /// Burn-in iterations.
            #[arg(long, default_value_t = $valid().burn_in())]
            pub burn_in: usize,
            /// Independent chains per model (run in parallel).
            #[arg(long, default_value_t = $valid().chains())]
            pub chains: usize,
            /// Random seed (the sampler's, and every other draw of the command).
            #[arg(long, default_value_t = $valid().seed())]
            pub seed: u64,
        }

        impl $name {
            /// The preset with these options set (not yet checked).
            pub fn params(&self) -> HdpVarHmmParams {
                $preset()
                    .truncation(self.truncation)
                    .ar_order(self.ar_order)
                    .iterations(self.iterations)
                    .burn_in(self.burn_in)
                    .chains(self.chains)
                    .seed(self.seed)
            }
        }
    };
}

hmm_args!(
    /// Model and sampler options, defaults [`HdpVarHmmParams::segmentation`].
    SegmentationHmmArgs,
    HdpVarHmmParams::segmentation,
    HdpVarHmmValidParams::segmentation
);

hmm_args!(
    /// Model and sampler options, defaults [`HdpVarHmmParams::diagnosis`].
    DiagnosisHmmArgs,
    HdpVarHmmParams::diagnosis,
    HdpVarHmmValidParams::diagnosis
);
