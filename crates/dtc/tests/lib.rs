//! Integration tests of the dtc crate against the reference data.

mod mtpa_reference {
    use dtc::mtpa::{Mtpa, base_speed_mech, end_of_mtpa_speed_mech, voltage_limited_point};
    use pmsm::{MotorModel, MotorParams};

    /// (T*, i_d, i_q, ψ*) from `../shared/reference/mtpa_vectors.py` (`mtpa_from_torque`, 30 Newton
    /// iterations in numpy float64), printed with `repr`.
    const VECTORS: [(f64, f64, f64, f64); 7] = [
        (5.0, -0.19383404168809193, 7.502496277913509, 0.14810498113409848),
        (15.0, -1.717334857676775, 22.39002188620391, 0.14893978268151384),
        (20.0, -3.012752614637435, 29.721468206813945, 0.14966295144510555),
        (40.0, -11.1057824317528, 57.846286942448806, 0.15444738554329698),
        (65.0, -25.495916348579442, 89.71542058545917, 0.16398825996671487),
        (65.55, -25.843703600809818, 90.37498798287203, 0.16423374373307906),
        (-20.0, -3.012752614637435, -29.721468206813945, 0.14966295144510555),
    ];

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    #[test]
    fn vectors_f64_to_1e_9() {
        let s = Mtpa::<f64>::new(MotorModel::from_motor(&MotorParams::table1_reproduce()), 94.0);
        for (t, id, iq, psi) in VECTORS {
            let i = s.currents(t);
            assert!(rel(i.d, id) < 1e-9, "T={t}: id {} vs {id}", i.d);
            assert!(rel(i.q, iq) < 1e-9, "T={t}: iq {} vs {iq}", i.q);
            assert!(rel(s.flux_ref(t), psi) < 1e-9, "T={t}: psi");
        }
    }

    #[test]
    fn vectors_f32_to_1e_5() {
        let s = Mtpa::<f32>::new(MotorModel::from_motor(&MotorParams::table1_reproduce()), 94.0);
        for (t, id, iq, psi) in VECTORS {
            let i = s.currents(t as f32);
            assert!(rel(i.d as f64, id) < 1e-5, "T={t}: id {} vs {id}", i.d);
            assert!(rel(i.q as f64, iq) < 1e-5, "T={t}: iq");
            assert!(rel(s.flux_ref(t as f32) as f64, psi) < 1e-5, "T={t}: psi");
        }
        // Small torque where the naive form cancels badly in f32 (spec §4.5).
        let i = s.currents(0.5);
        let exact = Mtpa::<f64>::new(MotorModel::from_motor(&MotorParams::default()), 94.0).currents(0.5);
        assert!(rel(i.d as f64, exact.d) < 1e-5, "{} vs {}", i.d, exact.d);
    }

    #[test]
    fn table1_reproduction() {
        let m = MotorParams::table1_reproduce();
        let s = Mtpa::<f64>::new(MotorModel::from_motor(&m), m.i_max_a);
        // Reference values from mtpa_vectors.py: 65.55186404595129 N·m, 466.81196870583227 rad/s, 518.018 rad/s.
        assert!(rel(s.t_max(), 65.55) < 1e-4, "{}", s.t_max());
        assert!(rel(s.t_max(), 65.55186404595129) < 1e-12);
        assert!(rel(base_speed_mech(&m), 466.81) < 1e-4);
        assert!(rel(base_speed_mech(&m), 466.81196870583227) < 1e-12);
        assert!(rel(end_of_mtpa_speed_mech(&m), 518.02) < 1e-4);
        let stated = MotorParams::table1_stated();
        let s100 = Mtpa::<f64>::new(MotorModel::from_motor(&stated), stated.i_max_a);
        assert!(rel(s100.t_max(), 70.10774725581729) < 1e-12);
        assert!(rel(base_speed_mech(&stated), 460.9663471057916) < 1e-12);
        // Corrected Eq. 22: at Ω_b it returns i_d,max; at Ω_end it returns 0.
        let imax = s.currents_from_magnitude(94.0);
        let p = voltage_limited_point(&m, base_speed_mech(&m));
        assert!((p.d - imax.d).abs() < 1e-9 && (p.q - imax.q).abs() < 1e-9, "{p:?} vs {imax:?}");
        let p = voltage_limited_point(&m, end_of_mtpa_speed_mech(&m));
        assert!(p.d.abs() < 1e-9 && p.q.abs() < 1e-6);
    }
}

/// The DTNC use of the MLP engine (spec motor-control §7): input encoding, decision rule, duties,
/// and a Levenberg–Marquardt fit of the switching table.
mod dtnc {
    use dtc::ZeroVectorMode;
    use dtc::dtnc::{DtncNet, encode};
    use dtc::sector::sector;
    use dtc::switching_table::select;
    use nn::{Dense, InputScaling, LmSettings, Mlp, TrainingMeta, WeightsDocument};
    use pmsm::SwitchState;

    /// The Takahashi table of spec §3.5 in `Classic` zero-vector mode with zero-width bands on e_ψ
    /// and ±h_T on e_T: the label function of a switching-table-like data set.
    fn table_label(e_t: f64, e_psi: f64, theta: f64, h_t: f64) -> SwitchState {
        let c_t = if e_t >= h_t {
            1
        } else if e_t <= -h_t {
            -1
        } else {
            0
        };
        select(u8::from(e_psi > 0.0), c_t, sector(theta), SwitchState::V0, ZeroVectorMode::Classic)
    }

    fn legs(s: SwitchState) -> [f64; 3] {
        [s.a() as u8 as f64, s.b() as u8 as f64, s.c() as u8 as f64]
    }

    /// Grid data set of the table (raw controller signals → labels), encoded with `NI`.
    fn table_data<const NI: usize>(n_t: usize, n_psi: usize, n_th: usize) -> (Vec<[f64; NI]>, Vec<[f64; 3]>) {
        let s = InputScaling::<f64>::default();
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for i in 0..n_t {
            let e_t = -2.0 + 4.0 * (i as f64 + 0.5) / n_t as f64;
            for j in 0..n_psi {
                let e_psi = -0.008 + 0.016 * (j as f64 + 0.5) / n_psi as f64;
                for m in 0..n_th {
                    let th = -core::f64::consts::PI + core::f64::consts::TAU * (m as f64 + 0.5) / n_th as f64;
                    xs.push(encode(&s, e_t, e_psi, th));
                    ys.push(legs(table_label(e_t, e_psi, th, s.h_torque_nm)));
                }
            }
        }
        (xs, ys)
    }

    #[test]
    fn decide_thresholds_at_one_half_and_duties_clamp() {
        // Zero weights: the outputs are the layer-3 biases whatever the inputs.
        let mut l3 = Dense::<f64, 10, 3>::zeros();
        l3.biases = [0.5, 1.1, -0.2];
        let net = Mlp::new(Dense::zeros(), Dense::zeros(), l3, InputScaling::default()).unwrap();
        assert_eq!(net.decide(0.0, 0.0, 0.0), SwitchState::from_legs(true, true, false));
        assert_eq!(net.duties(0.3, -0.001, 2.0), [0.5, 1.0, 0.0]);
        assert_eq!(nn::AnyMlp::Raw(net).decide(-100.0, 0.0, 0.0), SwitchState::from_legs(true, true, false));
        // NaN inputs propagate to NaN outputs through a non-zero layer 1 and decide V0.
        let mut l1 = Dense::<f64, 3, 10>::zeros();
        l1.weights[0] = [1.0, 0.0, 0.0];
        let mut l2 = Dense::<f64, 10, 10>::zeros();
        l2.weights[0][0] = 1.0;
        let mut l3 = Dense::<f64, 10, 3>::zeros();
        l3.weights = [[1.0; 10]; 3];
        let net = Mlp::new(l1, l2, l3, InputScaling::default()).unwrap();
        assert_eq!(net.decide(f64::NAN, 0.0, 0.0), SwitchState::V0);
        assert_eq!(net.duties(f64::NAN, 0.0, 0.0), [0.0; 3]);
    }

    #[test]
    fn lm_learns_a_switching_table_with_sincos_inputs() {
        // 4 torque × 2 flux × 30 angle cells of the Takahashi table.
        let (x, y) = table_data::<4>(4, 2, 30);
        let (tx, ty, vx, vy) = nn::split_every_nth(&x, &y, 7);
        let settings = LmSettings { epochs: 30, seed: 1, max_fail: 30, ..LmSettings::default() };
        let (net, rep) = nn::train_lm(&tx, &ty, &vx, &vy, &settings, &mut |_| {}).unwrap();
        let acc = nn::accuracy(&net, &tx, &ty);
        assert_eq!(acc.samples, tx.len() as u64);
        assert!(acc.bit_accuracy() > 0.95, "bit accuracy {} after {} epochs", acc.bit_accuracy(), rep.epochs);
        assert!(acc.state_accuracy() > 0.85, "state accuracy {}", acc.state_accuracy());
        // The weights document records the run and reloads to the same net.
        let mut summary = rep.summary();
        summary.train_accuracy = Some(acc);
        let meta = TrainingMeta::levenberg_marquardt("test-grid-4x2x30", &settings, summary);
        let text = net.to_json(Some(meta));
        let doc = WeightsDocument::from_json(&text).unwrap();
        assert_eq!(doc.to_mlp::<4>().unwrap(), net);
        let rec = doc.training.unwrap();
        assert_eq!(rec.settings, Some(settings));
        assert_eq!(rec.report.unwrap().train_accuracy, Some(acc));
    }
}
