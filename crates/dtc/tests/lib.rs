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
