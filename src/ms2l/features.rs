//! The observation as the networks' input: the depth image pooled into blocks of
//! 2 columns × 4 rows, each block giving its mean inverse depth
//! `min_depth / d` over the valid pixels (0 when none) and its fraction of valid
//! pixels (so "no depth" is distinguishable from "far"), followed by the two
//! ultrasonic ranges divided by their maximum. For the default 32 × 24 image:
//! 16 × 6 × 2 + 2 = 194 inputs, all in `[0, 1]`.

use crate::sim::ms2l::{Observation, SonarParams, StereoParams};

/// Block width (columns).
pub const BLOCK_W: usize = 2;
/// Block height (rows).
pub const BLOCK_H: usize = 4;

/// Length of the feature vector for a camera and sonar.
pub fn feature_len(cam: &StereoParams) -> usize {
    cam.width.div_ceil(BLOCK_W) * cam.height.div_ceil(BLOCK_H) * 2 + 2
}

/// The feature vector of `obs`.
pub fn features(obs: &Observation, cam: &StereoParams, sonar: &SonarParams) -> Vec<f32> {
    let img = &obs.image;
    let (bw, bh) = (img.width.div_ceil(BLOCK_W), img.height.div_ceil(BLOCK_H));
    let mut out = Vec::with_capacity(bw * bh * 2 + 2);
    let min_d = cam.min_depth as f32;
    for by in 0..bh {
        for bx in 0..bw {
            let (mut sum, mut valid, mut n) = (0.0f32, 0usize, 0usize);
            for r in by * BLOCK_H..((by + 1) * BLOCK_H).min(img.height) {
                for c in bx * BLOCK_W..((bx + 1) * BLOCK_W).min(img.width) {
                    n += 1;
                    let d = img.at(r, c);
                    if d > 0.0 {
                        valid += 1;
                        sum += (min_d / d).min(1.0);
                    }
                }
            }
            out.push(if valid > 0 { sum / valid as f32 } else { 0.0 });
            out.push(valid as f32 / n.max(1) as f32);
        }
    }
    for u in obs.sonar {
        out.push((u / sonar.max_range).clamp(0.0, 1.0) as f32);
    }
    out
}
