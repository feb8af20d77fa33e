//! Finite-difference gradient checks of every layer and of both policies'
//! losses, learning on a small problem, determinism, shape errors.

use super::kernels::ConvShape;
use super::layers::{Conv, Dense};
use super::model::{Acts, Net};
use super::train::{batch_grad, fit, Loss, Rows};
use super::{NavPolicy, NetInput, NetParams, RecordingPolicy};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

fn random(rng: &mut StdRng, n: usize) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
}

/// `‖a − b‖ / max(‖a‖, ‖b‖)` in f64.
fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let diff: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    norm(&diff) / norm(a).max(norm(b)).max(1e-12)
}

/// Central differences `(f(θ + ε) − f(θ − ε)) / 2ε` of `f` over every entry
/// of `theta`.
fn numeric(theta: &mut [f32], f: &mut dyn FnMut(&[f32]) -> f64) -> Vec<f64> {
    const EPS: f32 = 3e-3;
    (0..theta.len())
        .map(|j| {
            let keep = theta[j];
            theta[j] = keep + EPS;
            let up = f(theta);
            theta[j] = keep - EPS;
            let down = f(theta);
            theta[j] = keep;
            (up - down) / (2.0 * EPS as f64)
        })
        .collect()
}

fn widen(v: &[f32]) -> Vec<f64> {
    v.iter().map(|&x| x as f64).collect()
}

/// The loss `Σ c · y` of a layer's output `y`.
fn linear(c: &[f32], y: &[f32]) -> f64 {
    c.iter().zip(y).map(|(&c, &y)| c as f64 * y as f64).sum()
}

#[test]
fn dense_gradients_match_finite_differences() {
    let mut rng = StdRng::seed_from_u64(1);
    let (n, fi, fo) = (3, 7, 5);
    let d = Dense::new(fi, fo, &mut rng);
    let mut x = random(&mut rng, n * fi);
    let c = random(&mut rng, n * fo);
    let (mut dw, mut db, mut dx) = (vec![0.0; fi * fo], vec![0.0; fo], vec![0.0; n * fi]);
    d.backward(&x, &c, (&mut dw, &mut db), Some(&mut dx))
        .unwrap();
    let mut y = vec![0.0; n * fo];
    let mut w = d.w.clone();
    let num_w = numeric(&mut w, &mut |w| {
        let l = Dense {
            w: w.to_vec(),
            ..d.clone()
        };
        l.forward(&x, &mut y).unwrap();
        linear(&c, &y)
    });
    let mut b = d.b.clone();
    let num_b = numeric(&mut b, &mut |b| {
        let l = Dense {
            b: b.to_vec(),
            ..d.clone()
        };
        l.forward(&x, &mut y).unwrap();
        linear(&c, &y)
    });
    let num_x = numeric(&mut x.clone(), &mut |xp| {
        d.forward(xp, &mut y).unwrap();
        linear(&c, &y)
    });
    x.clear();
    assert!(rel_err(&num_w, &widen(&dw)) < 1e-2);
    assert!(rel_err(&num_b, &widen(&db)) < 1e-2);
    assert!(rel_err(&num_x, &widen(&dx)) < 1e-2);
    // A wrong length is an error, not a panic.
    assert!(d.forward(&x, &mut y).is_err());
}

#[test]
fn conv_gradients_match_finite_differences() {
    let mut rng = StdRng::seed_from_u64(2);
    for (k, h, w) in [(5, 9, 8), (3, 6, 7)] {
        let s = ConvShape::new(2, h, w, k);
        let conv = Conv::new(s, 3, &mut rng);
        let x = random(&mut rng, s.in_len());
        let mut c = random(&mut rng, conv.out_len());
        let (mut y, mut cols) = (vec![0.0; conv.out_len()], Vec::new());
        // The pre-activations z (all positive with the bias raised by 100):
        // outputs within 0.02 of the ReLU's kink leave the loss, so that the
        // differences of step 3·10⁻³ see a smooth function.
        let raised = Conv {
            b: conv.b.iter().map(|b| b + 100.0).collect(),
            ..conv.clone()
        };
        raised.forward(&x, &mut cols, &mut y).unwrap();
        for (c, &y) in c.iter_mut().zip(&y) {
            if (y - 100.0).abs() < 0.02 {
                *c = 0.0;
            }
        }
        conv.forward(&x, &mut cols, &mut y).unwrap();
        // δ through the ReLU: zero where the output is.
        let dz: Vec<f32> = c
            .iter()
            .zip(&y)
            .map(|(&c, &y)| if y > 0.0 { c } else { 0.0 })
            .collect();
        let (mut dw, mut db) = (vec![0.0; conv.w.len()], vec![0.0; 3]);
        let mut dx = vec![0.0; s.in_len()];
        conv.backward(&x, &dz, &mut cols, (&mut dw, &mut db), Some(&mut dx))
            .unwrap();
        let mut eval = |l: &Conv, x: &[f32]| {
            let mut cols = Vec::new();
            l.forward(x, &mut cols, &mut y).unwrap();
            linear(&c, &y)
        };
        let num_w = numeric(&mut conv.w.clone(), &mut |w| {
            eval(
                &Conv {
                    w: w.to_vec(),
                    ..conv.clone()
                },
                &x,
            )
        });
        let num_b = numeric(&mut conv.b.clone(), &mut |b| {
            eval(
                &Conv {
                    b: b.to_vec(),
                    ..conv.clone()
                },
                &x,
            )
        });
        let num_x = numeric(&mut x.clone(), &mut |xp| eval(&conv, xp));
        let e = [
            rel_err(&num_w, &widen(&dw)),
            rel_err(&num_b, &widen(&db)),
            rel_err(&num_x, &widen(&dx)),
        ];
        assert!(e.iter().all(|&e| e < 1e-2), "k = {k}: {e:?}");
    }
}

/// `L + λ Σ w²` of `net` on a batch.
fn total(net: &Net, x: &[&[f32]], y: &[f32], loss: Loss, lambda: f32) -> f64 {
    let mut acts = Acts::default();
    net.forward(x, &mut acts).unwrap();
    loss.value(acts.output(), y, x.len()) + lambda as f64 * net.l2()
}

/// Every tensor's gradient by [`batch_grad`] against central differences.
fn check_net(mut net: Net, x: &[Vec<f32>], y: &[f32], loss: Loss) {
    let lambda = 0.05;
    let rows: Vec<&[f32]> = x.iter().map(Vec::as_slice).collect();
    let mut grads = net.zero_grads();
    let mut ws = (Acts::default(), Vec::new());
    batch_grad(&net, (&rows, y), (loss, lambda), &mut ws, &mut grads).unwrap();
    for (i, g) in grads.iter().enumerate() {
        let mut theta = net.tensors()[i].to_vec();
        let num = numeric(&mut theta, &mut |t| {
            net.tensors_mut()[i].copy_from_slice(t);
            total(&net, &rows, y, loss, lambda)
        });
        net.tensors_mut()[i].copy_from_slice(&theta);
        let e = rel_err(&num, &widen(g));
        assert!(e < 1e-2, "{loss:?} tensor {i}: relative error {e}");
    }
}

fn small_params() -> NetParams {
    NetParams {
        image: [8, 8],
        channels: [2, 3, 3],
        hidden: [6, 5],
        r_hidden: 4,
        ..NetParams::default()
    }
}

fn nav_data(p: &NetParams, n: usize, rng: &mut StdRng) -> (Vec<Vec<f32>>, Vec<f32>) {
    let xs: Vec<Vec<f32>> = (0..n).map(|_| random(rng, p.input_len())).collect();
    // A learnable target: the sonars and the grey plane's mean.
    let plane = p.image[0] * p.image[1];
    let ys = xs
        .iter()
        .flat_map(|x| {
            let grey = x[..plane].iter().sum::<f32>() / plane as f32;
            [x[x.len() - 2] - 0.5 * x[x.len() - 1], 4.0 * grey]
        })
        .collect();
    (xs, ys)
}

#[test]
fn pi_p_loss_gradient_matches_finite_differences() {
    let mut rng = StdRng::seed_from_u64(3);
    let p = small_params();
    let net = Net::nav(p.image, p.input, &p.channels, &p.hidden, &mut rng);
    let (xs, ys) = nav_data(&p, 4, &mut rng);
    check_net(net, &xs, &ys, Loss::Imitation);
}

#[test]
fn pi_r_loss_gradient_matches_finite_differences() {
    let mut rng = StdRng::seed_from_u64(4);
    let net = Net::mlp(&[6, 4, 1], &mut rng);
    let xs: Vec<Vec<f32>> = (0..5).map(|_| random(&mut rng, 6)).collect();
    let ys = [1.0, 0.0, 0.0, 1.0, 1.0];
    check_net(net, &xs, &ys, Loss::Bce);
}

#[test]
fn training_reduces_the_loss() {
    let mut rng = StdRng::seed_from_u64(5);
    let p = NetParams {
        epochs: 40,
        batch: 16,
        ..small_params()
    };
    let mut net = Net::nav(p.image, p.input, &p.channels, &p.hidden, &mut rng);
    let (xs, ys) = nav_data(&p, 128, &mut rng);
    let flat: Vec<f32> = xs.concat();
    let rows: Vec<&[f32]> = xs.iter().map(Vec::as_slice).collect();
    let before = total(&net, &rows, &ys, Loss::Imitation, 0.0);
    let x = Rows {
        data: &flat,
        dim: p.input_len(),
    };
    let after = fit(&mut net, (&x, &ys), &p, &mut rng, Loss::Imitation).unwrap();
    assert!(after < 0.3 * before, "loss {before} → {after}");
    assert!((after - total(&net, &rows, &ys, Loss::Imitation, 0.0)).abs() < 1e-9);
}

/// Train both policies from a seed.
fn train_both(seed: u64) -> (NavPolicy, RecordingPolicy, Vec<u32>) {
    let mut rng = StdRng::seed_from_u64(seed);
    let p = NetParams {
        epochs: 3,
        batch: 8,
        input: NetInput::Depth,
        ..small_params()
    };
    let (xs, ys) = nav_data(&p, 40, &mut rng);
    let labels: Vec<[f32; 2]> = ys.chunks_exact(2).map(|r| [r[0], r[1]]).collect();
    let (pi_p, _) = NavPolicy::train(&p, (&xs, &labels), None, &mut rng).unwrap();
    let (pred, feats) = pi_p.predict(&xs).unwrap();
    let eps: Vec<bool> = pred.iter().zip(&labels).map(|(a, l)| a[0] > l[0]).collect();
    let (pi_r, _) = RecordingPolicy::train(&p, (&feats, &eps), None, &mut rng).unwrap();
    let mut bits: Vec<u32> = pred.iter().flatten().map(|v| v.to_bits()).collect();
    bits.extend(
        pi_r.prob(&feats)
            .unwrap()
            .iter()
            .map(|&q| (q as f32).to_bits()),
    );
    (pi_p, pi_r, bits)
}

#[test]
fn training_is_deterministic_for_a_seed() {
    let (a, b) = (train_both(6), train_both(6));
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2);
    assert_ne!(a.2, train_both(7).2);
}

#[test]
fn shape_mismatches_are_errors() {
    let (pi_p, pi_r, _) = train_both(8);
    assert!(pi_p.predict(&[vec![0.0; pi_p.dim() + 1]]).is_err());
    assert!(pi_p.predict_one(&[0.0; 3]).is_err());
    assert!(pi_r.prob(&[vec![0.0; 2]]).is_err());
    assert!(pi_p
        .predict(&[])
        .is_ok_and(|(a, f)| a.is_empty() && f.is_empty()));
}

#[test]
fn input_gradient_matches_finite_differences() {
    for (seed, input) in [
        (9, NetInput::GreyDepth),
        (10, NetInput::Grey),
        (11, NetInput::Depth),
    ] {
        let (pi_p, _, _) = train_both(seed);
        let p = NetParams {
            input,
            ..small_params()
        };
        let mut rng = StdRng::seed_from_u64(seed);
        let (xs, ys) = nav_data(&p, 20, &mut rng);
        let labels: Vec<[f32; 2]> = ys.chunks_exact(2).map(|r| [r[0], r[1]]).collect();
        let pi_p = match input {
            NetInput::Depth => pi_p,
            _ => {
                NavPolicy::train(&p, (&xs, &labels), None, &mut rng)
                    .unwrap()
                    .0
            }
        };
        let plane = p.image[0] * p.image[1];
        for k in 0..2 {
            let g = pi_p.input_gradient(&xs[0], k).unwrap();
            assert_eq!(g.len(), xs[0].len());
            let num = numeric(&mut xs[0].clone(), &mut |x| {
                pi_p.predict_one(x).unwrap().0[k] as f64
            });
            let e = rel_err(&num, &widen(&g));
            assert!(e < 1e-2, "{input:?} output {k}: relative error {e}");
            // A plane the convolutions do not read has no influence.
            let unread = match input {
                NetInput::Grey => Some(plane..2 * plane),
                NetInput::Depth => Some(0..plane),
                NetInput::GreyDepth => None,
            };
            if let Some(r) = unread {
                assert!(g[r].iter().all(|&v| v == 0.0), "{input:?}");
            }
            assert!(g.iter().any(|&v| v != 0.0), "{input:?} output {k}");
        }
    }
    let (pi_p, _, _) = train_both(12);
    assert!(pi_p.input_gradient(&[0.0; 3], 0).is_err());
    assert!(pi_p.input_gradient(&vec![0.0; pi_p.dim()], 2).is_err());
}
