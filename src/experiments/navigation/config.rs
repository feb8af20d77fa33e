//! The scenarios and the configuration of the navigation experiments.

use crate::recovery::nav_gp::VarianceGate;
use serde::{Deserialize, Serialize};

/// The paper's two situations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scenario {
    /// Narrow doors: pairs w1↔w2 and w3↔w4, window 10.
    Door,
    /// Goal close to a wall corner: pair w5↔w6, window 20.
    Corner,
}

impl Scenario {
    /// Waypoint pairs.
    pub fn pairs(self) -> Vec<(String, String)> {
        let p = |a: &str, b: &str| (a.to_string(), b.to_string());
        match self {
            Scenario::Door => vec![p("w1", "w2"), p("w3", "w4")],
            Scenario::Corner => vec![p("w5", "w6")],
        }
    }

    /// Scan window (paper: 10 for doors, 20 for corners).
    pub fn window(self) -> usize {
        match self {
            Scenario::Door => 10,
            Scenario::Corner => 20,
        }
    }
}

/// Experiment configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExperimentConfig {
    /// Scenario.
    pub scenario: Scenario,
    /// Test failure runs per pair (half per direction).
    pub runs: usize,
    /// Seed.
    pub seed: u64,
    /// Detector training sizes (failure observations).
    pub train_sizes: Vec<usize>,
    /// Observations of the paper's on-the-job detection protocol at which its
    /// curve is measured (empty: not run).
    #[serde(default)]
    pub observation_sizes: Vec<usize>,
    /// Variance gate of the recovery regressor.
    #[serde(default)]
    pub gate: VarianceGate,
    /// Inducing inputs of the sparse recovery regressor (`None`: the
    /// policy's default, [`crate::recovery::nav_gp::NavGpParams::n_inducing`]).
    #[serde(default)]
    pub n_inducing: Option<usize>,
    /// Recovery training sizes (demonstrations).
    pub demo_sizes: Vec<usize>,
    /// Cap on runs drawn per failure wanted.
    pub max_run_factor: usize,
    /// Also measure the nominal stack left alone from the failure states.
    pub baseline: bool,
}

impl ExperimentConfig {
    /// The paper's configuration: 20 runs, sizes 5, 10, 20, 30, 40 and 5…35,
    /// observations 5, 10, …, 50, the calibrated variance gate.
    pub fn paper(scenario: Scenario, seed: u64) -> Self {
        Self {
            scenario,
            runs: 20,
            seed,
            train_sizes: vec![5, 10, 20, 30, 40],
            observation_sizes: (1..=10).map(|k| 5 * k).collect(),
            gate: VarianceGate::Calibrated,
            n_inducing: None,
            demo_sizes: vec![5, 10, 15, 20, 25, 30, 35],
            max_run_factor: 8,
            baseline: true,
        }
    }

    /// Training failures needed: the largest training or demonstration size.
    pub fn train_failures_needed(&self) -> usize {
        self.train_sizes
            .iter()
            .chain(&self.demo_sizes)
            .copied()
            .max()
            .unwrap_or(0)
    }
}
