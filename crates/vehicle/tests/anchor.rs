//! Spec vehicle §8: the constant-speed harness against the exact linear single-track solution
//! `../reference/linear_single_track_step.csv`.

use std::path::PathBuf;
use vehicle::{Inputs, Kinematics, Params, State, SteeringGeometry, rhs, rk4_step_with};

/// Rows of the reference CSV: (t, v_y, r, a_y).
fn reference() -> Vec<(f64, f64, f64, f64)> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/reference/linear_single_track_step.csv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (ct, cvy, cr, cay) = (col("t_s"), col("vy_mps"), col("r_radps"), col("ay_mps2"));
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
            (v[ct], v[cvy], v[cr], v[cay])
        })
        .collect()
}

/// Relative errors (v_y, r, a_y): max|err| / max|ref| over the 3 s record.
fn harness(geometry: SteeringGeometry, kinematics: Kinematics, h: f64) -> (f64, f64, f64) {
    let p = Params::linear_anchor(geometry, kinematics);
    p.validate().unwrap();
    let rows = reference();
    let inp = Inputs::from_steering(&p, 0.02, [0.0; 4]);
    let mut s = State::rolling(&p, 20.0);
    let per_row = (1e-3 / h).round() as usize;
    let (mut e_vy, mut e_r, mut e_ay, mut m_vy, mut m_r, mut m_ay) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (k, &(t, vy, r, ay)) in rows.iter().enumerate() {
        assert!((t - k as f64 * 1e-3).abs() < 1e-9);
        let (_, d) = rhs(&p, &s, &inp);
        e_vy = e_vy.max((s.vy - vy).abs());
        e_r = e_r.max((s.r - r).abs());
        e_ay = e_ay.max((d.ay_mps2 - ay).abs());
        m_vy = m_vy.max(vy.abs());
        m_r = m_r.max(r.abs());
        m_ay = m_ay.max(ay.abs());
        for _ in 0..per_row {
            // v_x held at 20 m/s: the harness drops dv_x/dt (spec vehicle §8).
            s = rk4_step_with(&s, h, |x| {
                let mut dx = rhs(&p, x, &inp).0;
                dx.vx = 0.0;
                dx
            });
        }
    }
    (e_vy / m_vy, e_r / m_r, e_ay / m_ay)
}

#[test]
fn nonlinear_parallel_matches_linear_anchor_to_1e3() {
    let (vy, r, ay) = harness(SteeringGeometry::Parallel, Kinematics::Exact, 1e-3);
    eprintln!("parallel exact: vy {vy:.3e} r {r:.3e} ay {ay:.3e}");
    assert!(vy <= 1e-3 && r <= 1e-3, "vy {vy} r {r}");
}

#[test]
fn nonlinear_ackermann_matches_linear_anchor_to_1e3() {
    let (vy, r, ay) = harness(SteeringGeometry::Ackermann, Kinematics::Exact, 1e-3);
    eprintln!("ackermann exact: vy {vy:.3e} r {r:.3e} ay {ay:.3e}");
    assert!(vy <= 1e-3 && r <= 1e-3, "vy {vy} r {r}");
}

#[test]
fn linear_mode_parallel_matches_linear_anchor_to_1e6() {
    for h in [1e-3, 1e-4] {
        let (vy, r, ay) = harness(SteeringGeometry::Parallel, Kinematics::Linear, h);
        eprintln!("parallel linear h={h}: vy {vy:.3e} r {r:.3e} ay {ay:.3e}");
        assert!(vy <= 1e-6 && r <= 1e-6 && ay <= 1e-6, "vy {vy} r {r} ay {ay}");
    }
}
