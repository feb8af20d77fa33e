//! The multimodal feature map of the IMP papers (Wu, Rojas et al.).
//!
//! Wrist wrench, end-effector twist and two 4x7 tactile arrays are reduced to six
//! channels `y_t = [|f|, |m|, |v_lin|, |v_ang|, std(tactile_l), std(tactile_r)]`:
//! the Euclidean norms of force, moment, linear and angular velocity, and the
//! (population) standard deviation of each tactile array's 28 taxels, which is large
//! when a pad is pressed unevenly (an object in the grasp) and zero when it is not
//! touched.

/// Names of the six IMP feature channels, in order.
pub const IMP_FEATURE_NAMES: [&str; 6] = [
    "f_norm",
    "m_norm",
    "v_lin",
    "v_ang",
    "tactile_l_std",
    "tactile_r_std",
];

/// Raw sensor readings at one instant, as the feature map needs them.
#[derive(Debug, Clone, Copy)]
pub struct ImpFeatureInput<'a> {
    /// Wrench `[fx, fy, fz, mx, my, mz]` (N, N·m).
    pub wrench: &'a [f64; 6],
    /// Twist `[vx, vy, vz, wx, wy, wz]` (m/s, rad/s).
    pub twist: &'a [f64; 6],
    /// Left pad taxels, 4x7 = 28 values, any order.
    pub tactile_left: &'a [f64; 28],
    /// Right pad taxels, 4x7 = 28 values.
    pub tactile_right: &'a [f64; 28],
}

fn norm3(v: &[f64]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn population_std(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n).sqrt()
}

/// Feature vector of one sample: `[|f|, |m|, |v_lin|, |v_ang|, std(l), std(r)]`.
pub fn imp_features_row(input: ImpFeatureInput<'_>) -> [f64; 6] {
    [
        norm3(&input.wrench[0..3]),
        norm3(&input.wrench[3..6]),
        norm3(&input.twist[0..3]),
        norm3(&input.twist[3..6]),
        population_std(input.tactile_left),
        population_std(input.tactile_right),
    ]
}

/// Feature vectors of a whole run (all slices must have the same length).
pub fn imp_features(
    wrench: &[[f64; 6]],
    twist: &[[f64; 6]],
    tactile_left: &[[f64; 28]],
    tactile_right: &[[f64; 28]],
) -> Result<Vec<[f64; 6]>, String> {
    let n = wrench.len();
    if twist.len() != n || tactile_left.len() != n || tactile_right.len() != n {
        return Err(format!(
            "feature inputs differ in length: wrench {n}, twist {}, tactile_l {}, tactile_r {}",
            twist.len(),
            tactile_left.len(),
            tactile_right.len()
        ));
    }
    Ok((0..n)
        .map(|t| {
            imp_features_row(ImpFeatureInput {
                wrench: &wrench[t],
                twist: &twist[t],
                tactile_left: &tactile_left[t],
                tactile_right: &tactile_right[t],
            })
        })
        .collect())
}
