//! Integration tests of the MLP engine (spec motor-control §7). One binary, modules per topic.
//! The DTNC use of the net (input encoding, decision rule, a switching-table fit) is tested in
//! `crates/dtc/tests`.
#![allow(missing_docs)]

use nn::{Dense, InitScheme, InputScaling, Mlp, OUTPUTS};
use numerics::Real;

/// A net whose outputs can be computed by hand: only neuron 0 of each hidden layer is driven.
fn hand_net() -> Mlp<f64, 3> {
    let mut l1 = Dense::<f64, 3, 10>::zeros();
    l1.weights[0] = [1.0, 0.0, 0.0];
    let mut l2 = Dense::<f64, 10, 10>::zeros();
    l2.weights[0][0] = 2.0;
    l2.biases[0] = -1.0;
    let mut l3 = Dense::<f64, 10, 3>::zeros();
    for k in 0..3 {
        l3.weights[k][0] = 1.0;
        l3.weights[k][1] = k as f64;
    }
    l3.biases = [0.0, 0.1, 0.2];
    Mlp::new(l1, l2, l3, InputScaling::default()).unwrap()
}

#[cfg(feature = "train")]
/// A smooth 3-input regression problem on a 5×5×5 grid.
fn smooth_data() -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for i in 0..5 {
        for j in 0..5 {
            for k in 0..5 {
                let x = [-1.0 + 0.5 * i as f64, -1.0 + 0.5 * j as f64, -1.0 + 0.5 * k as f64];
                let y = [
                    0.5 + 0.4 * Real::sin(x[0] + 0.5 * x[2]),
                    0.3 * x[1] * x[0] + 0.2,
                    0.5 * Real::exp(-x[2] * x[2]),
                ];
                xs.push(x);
                ys.push(y);
            }
        }
    }
    (xs, ys)
}

mod forward {
    use super::*;

    #[test]
    fn forward_matches_hand_computation() {
        let net = hand_net();
        // x1 = 0: a1₀ = 0.5, a2₀ = logsig(2·0.5 − 1) = 0.5, other hidden 0.5.
        let y = net.forward([0.0, 0.3, -0.7]);
        let want = [0.5, 0.5 + 0.5 + 0.1, 0.5 + 1.0 + 0.2];
        for k in 0..3 {
            assert!((y[k] - want[k]).abs() < 1e-15, "{k}: {} vs {}", y[k], want[k]);
        }
        // x1 = ln 3: a1₀ = 0.75, a2₀ = logsig(0.5) = 1/(1 + e^−0.5).
        let x1 = 1.098_612_288_668_109_8;
        let a2 = 1.0 / (1.0 + Real::exp(-0.5f64));
        let y = net.forward([x1, 0.0, 0.0]);
        for (k, yk) in y.iter().enumerate() {
            let want = a2 + 0.5 * k as f64 + [0.0, 0.1, 0.2][k];
            assert!((yk - want).abs() < 1e-15, "{k}: {yk} vs {want}");
        }
    }

    #[test]
    fn f32_cast_agrees_with_f64_forward() {
        for enc_seed in 0..4u64 {
            let n3 =
                Mlp::<f64, 3>::init(InitScheme::NguyenWidrow, enc_seed, InputScaling::default()).unwrap();
            let n4 = Mlp::<f64, 4>::init(InitScheme::Xavier, enc_seed, InputScaling::default()).unwrap();
            let (m3, m4) = (n3.cast::<f32>(), n4.cast::<f32>());
            let mut g = nn::SplitMix64::new(99 + enc_seed);
            for _ in 0..200 {
                let x = [g.next_symmetric(), g.next_symmetric(), g.next_symmetric(), g.next_symmetric()];
                let y64 = n3.forward([x[0], x[1], x[2]]);
                let y32 = m3.forward([x[0] as f32, x[1] as f32, x[2] as f32]);
                let z64 = n4.forward(x);
                let z32 = m4.forward(x.map(|v| v as f32));
                for k in 0..OUTPUTS {
                    assert!((y64[k] - y32[k] as f64).abs() < 1e-5, "raw {k}: {} vs {}", y64[k], y32[k]);
                    assert!((z64[k] - z32[k] as f64).abs() < 1e-5, "sincos {k}: {} vs {}", z64[k], z32[k]);
                }
            }
        }
    }

    #[test]
    fn from_layers_checks_shapes() {
        let net = Mlp::<f64, 3>::init(InitScheme::NguyenWidrow, 5, InputScaling::default()).unwrap();
        let rows = |l: &[[f64; 3]]| l.iter().map(|r| r.to_vec()).collect::<Vec<_>>();
        let w1 = rows(&net.layer1().weights);
        let w2: Vec<Vec<f64>> = net.layer2().weights.iter().map(|r| r.to_vec()).collect();
        let w3: Vec<Vec<f64>> = net.layer3().weights.iter().map(|r| r.to_vec()).collect();
        let (b1, b2, b3) = (net.layer1().biases, net.layer2().biases, net.layer3().biases);
        let s = *net.scaling();
        let back = Mlp::<f64, 3>::from_layers(&w1, &b1, &w2, &b2, &w3, &b3, s).unwrap();
        assert_eq!(back, net);
        // Wrong column count in layer 1 (a 4-input matrix for a 3-input net).
        let mut w1_bad = w1.clone();
        w1_bad[4].push(0.0);
        let e = Mlp::<f64, 3>::from_layers(&w1_bad, &b1, &w2, &b2, &w3, &b3, s).unwrap_err();
        assert_eq!(e, nn::WeightsError::Shape { layer: 1, what: "weight columns", expected: 3, found: 4 });
        assert!(e.to_string().contains("layer 1 weight columns"), "{e}");
        let e = Mlp::<f64, 3>::from_layers(&w1, &b1, &w2, &b2, &w3[..2], &b3, s).unwrap_err();
        assert_eq!(e, nn::WeightsError::Shape { layer: 3, what: "weight rows", expected: 3, found: 2 });
        let e = Mlp::<f64, 3>::from_layers(&w1, &b1, &w2, &b2[..9], &w3, &b3, s).unwrap_err();
        assert_eq!(e, nn::WeightsError::Shape { layer: 2, what: "biases", expected: 10, found: 9 });
        let mut w2_nan = w2.clone();
        w2_nan[1][2] = f64::NAN;
        let e = Mlp::<f64, 3>::from_layers(&w1, &b1, &w2_nan, &b2, &w3, &b3, s).unwrap_err();
        assert_eq!(e, nn::WeightsError::NonFinite { layer: 2, what: "weights", index: 12 });
    }

    #[test]
    fn init_is_deterministic_and_seed_dependent() {
        let a = Mlp::<f64, 4>::init(InitScheme::NguyenWidrow, 11, InputScaling::default()).unwrap();
        let b = Mlp::<f64, 4>::init(InitScheme::NguyenWidrow, 11, InputScaling::default()).unwrap();
        let c = Mlp::<f64, 4>::init(InitScheme::NguyenWidrow, 12, InputScaling::default()).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        // Nguyen–Widrow layer 1: rows of norm 4·0.7·10^(1/4) (inputs already in [−1, 1]).
        let want = 4.0 * 0.7 * numerics::gateway::pow(10.0, 0.25);
        for row in &a.layer1().weights {
            let n = Real::sqrt(row.iter().map(|w| w * w).sum::<f64>());
            assert!((n - want).abs() < 1e-12, "{n} vs {want}");
        }
    }
}

#[cfg(feature = "std")]
mod document {
    use super::*;
    use nn::{TrainingMeta, WeightsDocument, WeightsError};

    fn doc_net() -> Mlp<f64, 3> {
        let s = InputScaling { h_torque_nm: 0.37, h_flux_wb: 0.0021 };
        Mlp::<f64, 3>::init(InitScheme::NguyenWidrow, 2025, s).unwrap()
    }

    #[test]
    fn json_round_trip_preserves_bits_and_hash() {
        let net = doc_net();
        let meta = TrainingMeta {
            method: "external".into(),
            data_digest: "sha256:abc".into(),
            settings: None,
            report: None,
            notes: Some("test".into()),
        };
        let text = net.to_json(Some(meta.clone()));
        let doc = WeightsDocument::from_json(&text).unwrap();
        assert_eq!(doc.training, Some(meta));
        let back: Mlp<f64, 3> = doc.to_mlp().unwrap();
        let (mut p, mut q) = ([0.0; 183], [0.0; 183]);
        net.write_params(&mut p).unwrap();
        back.write_params(&mut q).unwrap();
        for (a, b) in p.iter().zip(&q) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        assert_eq!(back.scaling(), net.scaling());
        assert_eq!(back.content_hash_hex(), net.content_hash_hex());
        assert_eq!(doc.content_hash.hex, net.content_hash_hex());
        assert_eq!(doc.content_hash.hex.len(), 64);
        // Writing the parsed document again gives the same text.
        assert_eq!(WeightsDocument::from_mlp(&back, doc.training.clone()).to_json(), text);
        // The run-time-dispatched loader picks the raw net.
        assert_eq!(doc.to_any().unwrap(), nn::AnyMlp::Raw(net));
    }

    #[test]
    fn canonical_bytes_layout() {
        let net = doc_net();
        let b = nn::canonical_bytes(&net);
        assert_eq!(b.len(), 21 + 16 + 1 + 16 + 8 * 183);
        assert_eq!(&b[..21], b"evtraction.nn.mlp.v1\0");
        assert_eq!(&b[21..25], &3u32.to_le_bytes());
        assert_eq!(b[37], 0);
        assert_eq!(&b[38..46], &0.37f64.to_le_bytes());
        assert_eq!(&b[54..62], &net.layer1().weights[0][0].to_le_bytes());
    }

    #[test]
    fn tampered_hash_is_rejected() {
        let net = doc_net();
        let mut doc = WeightsDocument::from_mlp(&net, None);
        let first = if doc.content_hash.hex.starts_with('0') { "1" } else { "0" };
        doc.content_hash.hex.replace_range(0..1, first);
        let e = doc.to_mlp::<3>().unwrap_err();
        assert!(matches!(e, WeightsError::HashMismatch { .. }), "{e}");
        assert!(e.to_string().contains("content hash mismatch"), "{e}");
    }

    #[test]
    fn tampered_weight_or_scaling_is_rejected() {
        let net = doc_net();
        let text = net.to_json(None);
        let mut doc = WeightsDocument::from_json(&text).unwrap();
        doc.layers[1].weights[3][4] += 1e-12;
        assert!(matches!(doc.to_mlp::<3>(), Err(WeightsError::HashMismatch { .. })));
        let mut doc = WeightsDocument::from_json(&text).unwrap();
        doc.input.h_flux_wb = 0.002;
        assert!(matches!(doc.to_mlp::<3>(), Err(WeightsError::HashMismatch { .. })));
    }

    #[test]
    fn wrong_topology_is_rejected() {
        let text = doc_net().to_json(None);
        // A 3-input document loaded as the 4-input net.
        let e = Mlp::<f64, 4>::from_json(&text).unwrap_err();
        assert_eq!(e, WeightsError::Topology { field: "inputs", expected: 4, found: 3 });
        assert!(e.to_string().contains("topology `inputs`: expected 4, found 3"), "{e}");
        let mut doc = WeightsDocument::from_json(&text).unwrap();
        doc.topology.hidden = vec![10, 20];
        assert_eq!(
            doc.to_mlp::<3>().unwrap_err(),
            WeightsError::Topology { field: "hidden[1]", expected: 10, found: 20 }
        );
        let mut doc = WeightsDocument::from_json(&text).unwrap();
        doc.activations.hidden = "tansig".into();
        assert!(matches!(doc.to_mlp::<3>(), Err(WeightsError::Activation { layer: "hidden", .. })));
        let mut doc = WeightsDocument::from_json(&text).unwrap();
        doc.input.angle_encoding = nn::AngleEncoding::SinCos;
        assert!(matches!(doc.to_mlp::<3>(), Err(WeightsError::EncodingMismatch { .. })));
        let mut doc = WeightsDocument::from_json(&text).unwrap();
        doc.layers[0].weights.pop();
        assert_eq!(
            doc.to_mlp::<3>().unwrap_err(),
            WeightsError::Shape { layer: 1, what: "weight rows", expected: 10, found: 9 }
        );
        let mut doc = WeightsDocument::from_json(&text).unwrap();
        doc.format = "something.else".into();
        assert!(matches!(doc.to_mlp::<3>(), Err(WeightsError::Format { .. })));
        let e = WeightsDocument::from_json("{\"format\": 3}").unwrap_err();
        assert!(matches!(e, WeightsError::Json { .. }), "{e}");
    }

    #[test]
    fn f32_net_documents_widen_exactly() {
        let n32 = doc_net().cast::<f32>();
        let back: Mlp<f64, 3> = Mlp::from_json(&n32.to_json(None)).unwrap();
        assert_eq!(back.cast::<f32>(), n32);
        assert_eq!(back.content_hash_hex(), n32.content_hash_hex());
    }
}

#[cfg(feature = "train")]
mod train {
    use super::*;
    use nn::{LmSettings, StopReason, TrainError};

    #[test]
    fn jacobian_matches_central_differences() {
        let net = Mlp::<f64, 4>::init(InitScheme::NguyenWidrow, 8, InputScaling::default()).unwrap();
        let x = [0.3, -0.6, 0.8, -0.2];
        let (y, rows) = nn::jacobian(&net, &x);
        assert_eq!(y, net.forward(x));
        let n = Mlp::<f64, 4>::N_PARAMS;
        let mut p = vec![0.0; n];
        net.write_params(&mut p).unwrap();
        let h = 1e-6;
        let mut worst: f64 = 0.0;
        for i in 0..n {
            let mut pp = p.clone();
            pp[i] += h;
            let yp = net.with_params(&pp).unwrap().forward(x);
            pp[i] -= 2.0 * h;
            let ym = net.with_params(&pp).unwrap().forward(x);
            for k in 0..3 {
                let fd = (yp[k] - ym[k]) / (2.0 * h);
                worst = worst.max((fd - rows[k][i]).abs());
            }
        }
        assert!(worst < 1e-8, "worst |J − FD| = {worst}");
    }

    #[test]
    fn lm_fits_a_smooth_function_monotonically_and_reproducibly() {
        let (x, y) = smooth_data();
        let (tx, ty, vx, vy) = nn::split_every_nth(&x, &y, 7);
        assert_eq!((tx.len(), vx.len()), (108, 17));
        let settings = LmSettings { epochs: 25, seed: 3, ..LmSettings::default() };
        let mut seen = Vec::new();
        let (net, rep) = nn::train_lm(&tx, &ty, &vx, &vy, &settings, &mut |e| seen.push(*e)).unwrap();
        assert_eq!(seen, rep.history);
        assert_eq!(rep.history.len() as u32, rep.epochs + 1);
        let mse = rep.train_mse();
        for w in rep.history.windows(2) {
            assert!(w[1].train_mse <= w[0].train_mse, "MSE rose: {w:?}");
            if w[1].accepted {
                assert!(w[1].train_mse < w[0].train_mse, "accepted step without decrease: {w:?}");
            }
        }
        assert!(mse[0] > 10.0 * mse[rep.epochs as usize], "{mse:?}");
        assert!(mse[rep.epochs as usize] < 1e-3, "final train MSE {}", mse[rep.epochs as usize]);
        let best_val = rep.history[rep.best_epoch as usize].val_mse.unwrap();
        assert_eq!(nn::mse(&net, &vx, &vy), best_val);
        // The same seed gives the same bits.
        let (net2, rep2) = nn::train_lm(&tx, &ty, &vx, &vy, &settings, &mut |_| {}).unwrap();
        assert_eq!(net2.content_hash_hex(), net.content_hash_hex());
        assert_eq!(rep2, rep);
        // Another seed gives another net.
        let other = LmSettings { seed: 4, epochs: 2, ..settings.clone() };
        let (net3, _) = nn::train_lm(&tx, &ty, &vx, &vy, &other, &mut |_| {}).unwrap();
        assert_ne!(net3.content_hash_hex(), net.content_hash_hex());
    }

    #[test]
    fn stops_on_goal_and_on_max_epochs() {
        let (x, y) = smooth_data();
        let s = LmSettings { goal_mse: 1.0, ..LmSettings::default() };
        let (_, rep) = nn::train_lm(&x, &y, &[], &[], &s, &mut |_| {}).unwrap();
        assert_eq!((rep.stop, rep.epochs), (StopReason::GoalMet, 0));
        let s = LmSettings { epochs: 3, ..LmSettings::default() };
        let (net, rep) = nn::train_lm(&x[..20], &y[..20], &[], &[], &s, &mut |_| {}).unwrap();
        assert_eq!((rep.stop, rep.epochs, rep.best_epoch), (StopReason::MaxEpochs, 3, 3));
        assert_eq!(nn::mse(&net, &x[..20], &y[..20]), rep.history[3].train_mse);
    }

    #[test]
    fn validation_stop_after_max_fail() {
        // Validation targets that the training data contradict: the validation MSE soon rises.
        let (x, y) = smooth_data();
        let vy: Vec<[f64; 3]> = y.iter().map(|t| [1.0 - t[0], -t[1], 2.0 - t[2]]).collect();
        let s = LmSettings { epochs: 60, max_fail: 3, ..LmSettings::default() };
        let (net, rep) = nn::train_lm(&x[..60], &y[..60], &x[..60], &vy[..60], &s, &mut |_| {}).unwrap();
        assert_eq!(rep.stop, StopReason::ValidationStop, "{:?}", rep.history);
        assert_eq!(rep.epochs, rep.best_epoch + 3);
        assert_eq!(rep.history.last().unwrap().val_fail, 3);
        let best = rep.history[rep.best_epoch as usize].val_mse.unwrap();
        assert!(rep.history.iter().all(|e| e.val_mse.unwrap() >= best));
        assert_eq!(nn::mse(&net, &x[..60], &vy[..60]), best);
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let (x, y) = smooth_data();
        let s = LmSettings::default();
        let e = nn::train_lm(&x[..3], &y[..2], &[], &[], &s, &mut |_| {}).unwrap_err();
        assert_eq!(e, TrainError::LengthMismatch { set: "training", inputs: 3, targets: 2 });
        let e = nn::train_lm::<3>(&[], &[], &[], &[], &s, &mut |_| {}).unwrap_err();
        assert_eq!(e, TrainError::EmptyTrainingSet);
        let mut bad = y.clone();
        bad[5][1] = f64::INFINITY;
        let e = nn::train_lm(&x, &bad, &[], &[], &s, &mut |_| {}).unwrap_err();
        assert_eq!(e, TrainError::NonFinite { what: "training targets", sample: 5 });
        let e = nn::train_lm(&x, &y, &[], &[], &LmSettings { mu_dec: 2.0, ..s.clone() }, &mut |_| {})
            .unwrap_err();
        assert!(matches!(e, TrainError::Setting { field: "mu_dec", .. }), "{e}");
        let e = nn::train_lm::<5>(&[[0.0; 5]], &[[0.0; 3]], &[], &[], &s, &mut |_| {}).unwrap_err();
        assert!(e.to_string().contains("5 inputs"), "{e}");
    }

    #[test]
    fn settings_toml_style_defaults_round_trip_through_json() {
        let s = LmSettings::default();
        let text = serde_json::to_string(&s).unwrap();
        let back: LmSettings = serde_json::from_str(&text).unwrap();
        assert_eq!(back, s);
        let partial: LmSettings = serde_json::from_str("{\"epochs\": 10}").unwrap();
        assert_eq!(partial, LmSettings { epochs: 10, ..LmSettings::default() });
    }
}
