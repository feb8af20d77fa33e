//! The trimmed-moments threshold ([`Spread::Trimmed`]): an outlier nominal
//! curve is removed before μ(t), σ(t); curves that are alike are kept (but
//! for a few of the random ones).

use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use spair::introspect::threshold::{outlier_curves, ThresholdCurve};
use spair::introspect::Spread;

/// `n` random-walk curves of `len` steps: increments N(−1, 0.5²), seeded.
fn nominal_curves(n: usize, len: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = StdRng::seed_from_u64(seed);
    let inc = Normal::new(-1.0, 0.5).expect("normal");
    (0..n)
        .map(|_| {
            let mut l = 0.0;
            (0..len)
                .map(|_| {
                    l += inc.sample(&mut rng);
                    l
                })
                .collect()
        })
        .collect()
}

#[test]
fn curves_that_are_alike_are_kept() {
    for seed in 0..5 {
        let curves = nominal_curves(40, 60, seed);
        let out = outlier_curves(&curves);
        // The rule takes the largest |M_i(t)| over 60 steps, so a Gaussian
        // random walk crosses 3.5 now and then: a few, never the cap of 10.
        let n = out.iter().filter(|o| **o).count();
        assert!(n <= 2, "seed {seed}: {n} of 40 trimmed");
        let trimmed = ThresholdCurve::fit_with(&curves, Spread::Trimmed).expect("fit");
        let moments = ThresholdCurve::fit_with(&curves, Spread::Moments).expect("fit");
        assert_eq!((trimmed.trimmed, trimmed.runs), (n, 40 - n));
        let (s_t, s_m) = (trimmed.std[59], moments.std[59]);
        assert!(
            (s_t - s_m).abs() < 0.25 * s_m,
            "seed {seed}: {s_t} against {s_m}"
        );
        if n == 0 {
            assert_eq!(trimmed, moments);
        }
    }
}

#[test]
fn an_odd_curve_is_trimmed_before_the_moments() {
    let mut curves = nominal_curves(40, 60, 7);
    // One execution brushed an object 20 steps in: 300 nats lost at once.
    for v in &mut curves[13][20..] {
        *v -= 300.0;
    }
    let out = outlier_curves(&curves);
    let flagged: Vec<usize> = (0..out.len()).filter(|&i| out[i]).collect();
    assert_eq!(flagged, vec![13]);
    let trimmed = ThresholdCurve::fit_with(&curves, Spread::Trimmed).expect("fit");
    let moments = ThresholdCurve::fit_with(&curves, Spread::Moments).expect("fit");
    assert_eq!((trimmed.trimmed, trimmed.runs), (1, 39));
    // The moments' band is inflated by the one curve; the trimmed one is that
    // of the other 39.
    let mut clean = curves.clone();
    clean.remove(13);
    let reference = ThresholdCurve::fit_with(&clean, Spread::Moments).expect("fit");
    assert!(moments.std[40] > 5.0 * reference.std[40]);
    assert_eq!(trimmed.std, reference.std);
    assert_eq!(trimmed.mean, reference.mean);
    // Before the odd step, the odd curve is like the others.
    assert!(moments.std[10] < 2.0 * reference.std[10]);
}

#[test]
fn at_most_a_quarter_of_the_curves_are_trimmed() {
    let mut curves = nominal_curves(12, 30, 3);
    // Five of twelve are odd (a second mode, not outliers to drop wholesale).
    for c in curves.iter_mut().take(5) {
        for (t, v) in c.iter_mut().enumerate() {
            *v -= 50.0 * t as f64;
        }
    }
    let out = outlier_curves(&curves);
    assert!(out.iter().filter(|o| **o).count() <= 12 / 4);
    // Three curves are too few to trim any.
    let three = nominal_curves(3, 30, 4);
    assert!(outlier_curves(&three).iter().all(|o| !o));
}
