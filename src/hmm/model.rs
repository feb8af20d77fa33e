//! The fitted sticky HDP-VAR-HMM: parameters of one posterior sample, ready to
//! score, decode and filter new data, and its versioned model file.

use super::design::Design;
use super::dwell::{backward_dwell, viterbi_dwell};
use super::hdp::HdpState;
use super::messages::{backward, emission_logliks, viterbi, Emission, Transitions};
use super::mniw::{cholesky_jittered, MniwPrior};
use super::params::HdpVarHmmValidParams;
use super::HmmError;
use crate::model_file::ModelFormat;
use crate::signal::Standardizer;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Parameters of a sticky HDP-VAR-HMM (one posterior sample).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HdpVarHmm {
    /// Output dimension d.
    pub d: usize,
    /// VAR order r.
    pub ar_order: usize,
    /// Whether regressors end with a constant 1.
    pub affine: bool,
    /// Dynamics `A_k = [A_1 … A_r b]` (d×p) per state.
    pub a: Vec<DMatrix<f64>>,
    /// Noise covariances Σ_k per state.
    pub sigma: Vec<DMatrix<f64>>,
    /// log π (L×L row-major).
    #[serde(serialize_with = "log_probs::serialize")]
    pub log_pi: Vec<f64>,
    /// log π_0 (uniform).
    #[serde(serialize_with = "log_probs::serialize")]
    pub log_pi0: Vec<f64>,
    /// β and concentrations of the sample.
    pub hdp: HdpState,
    /// The MNIW prior the model was fitted with.
    pub prior: MniwPrior,
    /// The hyper-parameters it was fitted with.
    pub params: HdpVarHmmValidParams,
}

/// A log-probability of a probability that is exactly 0 (log −∞, e.g. a
/// transition to a state whose β underflowed) as written to a model file: JSON
/// has no infinities (serde_json would write `null`, and the file could not be
/// read back). Every value below −745 is an exp-underflow zero in f64, so
/// reading this back changes no likelihood.
pub const LOG_ZERO_IN_FILE: f64 = -1e300;

mod log_probs {
    /// Serialise log-probabilities with −∞ written as [`super::LOG_ZERO_IN_FILE`].
    pub fn serialize<S: serde::Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        let finite = |x: &f64| {
            if *x == f64::NEG_INFINITY {
                super::LOG_ZERO_IN_FILE
            } else {
                *x
            }
        };
        s.collect_seq(v.iter().map(finite))
    }
}

impl HdpVarHmm {
    /// Number of states L.
    pub fn num_states(&self) -> usize {
        self.a.len()
    }

    /// Regressor dimension p.
    pub fn p(&self) -> usize {
        Design::regressor_dim(self.d, self.ar_order, self.affine)
    }

    /// Check internal consistency (after loading a file).
    pub fn validate(&self) -> Result<(), HmmError> {
        let l = self.a.len();
        let p = self.p();
        let bad = |m: String| Err(HmmError::Data(format!("inconsistent model: {m}")));
        if l == 0 {
            return bad("no state".into());
        }
        if self.sigma.len() != l || self.log_pi.len() != l * l || self.log_pi0.len() != l {
            return bad(format!(
                "{l} dynamics, {} covariances, {} transition entries, {} initial entries",
                self.sigma.len(),
                self.log_pi.len(),
                self.log_pi0.len()
            ));
        }
        for k in 0..l {
            if self.a[k].shape() != (self.d, p) || self.sigma[k].shape() != (self.d, self.d) {
                return bad(format!("state {k} has wrongly shaped parameters"));
            }
        }
        if self
            .log_pi
            .iter()
            .chain(&self.log_pi0)
            .any(|v| v.is_nan() || *v == f64::INFINITY)
        {
            return bad("transition log-probabilities contain NaN or +inf".into());
        }
        Ok(())
    }

    /// Prepared emissions (one Cholesky per state).
    pub fn emissions(&self) -> Result<Vec<Emission>, HmmError> {
        self.a
            .iter()
            .zip(&self.sigma)
            .enumerate()
            .map(|(k, (a, s))| {
                let (c, _) = cholesky_jittered(s)
                    .map_err(|e| HmmError::Numerics(format!("state {k}: Σ {e}")))?;
                Ok(Emission::new(a, &c.l()))
            })
            .collect()
    }

    /// Transition model.
    pub fn transitions(&self) -> Transitions {
        Transitions::from_log(self.num_states(), self.log_pi.clone(), self.log_pi0.clone())
    }

    /// `log p(y_{r+1:T} | y_{1:r}, θ)` of one sequence.
    pub fn log_likelihood(&self, design: &Design) -> Result<f64, HmmError> {
        let em = self.emissions()?;
        let (mut ll, mut msg) = (Vec::new(), Vec::new());
        emission_logliks(design, &em, &mut ll);
        let d = self.params.min_dwell();
        Ok(if d > 1 {
            backward_dwell(&self.transitions(), &ll, design.n, d, &mut msg)
        } else {
            backward(&self.transitions(), &ll, design.n, &mut msg)
        })
    }

    /// Most likely state sequence of one sequence (modelled samples only).
    pub fn viterbi(&self, design: &Design) -> Result<Vec<usize>, HmmError> {
        let em = self.emissions()?;
        let mut ll = Vec::new();
        emission_logliks(design, &em, &mut ll);
        let d = self.params.min_dwell();
        Ok(if d > 1 {
            viterbi_dwell(&self.transitions(), &ll, design.n, d).0
        } else {
            viterbi(&self.transitions(), &ll, design.n).0
        })
    }
}

/// What `spair segment` stores: the HMM plus everything needed to apply it to new
/// files the same way (columns, standardisation), and how it was obtained.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SegmentationModel {
    /// Signal columns, in order.
    pub columns: Vec<String>,
    /// Time column name.
    pub time_column: String,
    /// Standardisation fitted on the training data (identity if not asked for).
    pub standardizer: Standardizer,
    /// Every k-th sample was kept after block averaging (1 = none).
    pub downsample: usize,
    /// The fitted HMM.
    pub hmm: HdpVarHmm,
    /// Training files.
    pub training_files: Vec<String>,
}

impl ModelFormat for SegmentationModel {
    const FORMAT: &'static str = "spair.segmentation";
    const VERSION: u32 = 1;
}
