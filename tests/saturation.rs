//! Magnetic saturation from flux maps (`[motor] model = "flux_map"`, module `pmsm::fluxmap`,
//! `docs/SATURATION.md`): the linear map against the constant-inductance plant and the reference
//! CSV, the shipped saturated map (its Table 1 corner, the inverse, the MTPA shift), the energy
//! balance of Test 1 on the map, the reciprocity check, and the option off by default and refused
//! by Test 2.

use evtraction::config::{ControllerKind, MagneticModel, MotorConfig, SpeedSource, Test1Config};
use evtraction::open_loop::{OpenLoopConfig, run};
use evtraction::test1::Test1Sim;
use evtraction_tests::{read_csv, reference_dir, set_timeline};
use pmsm::fluxmap::FluxMap;
use pmsm::{Dq, Machine, Magnetics, MechParams, MotorParams, rk4_step};
use std::path::PathBuf;

fn map_path(name: &str) -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/flux-maps").join(name);
    p.to_string_lossy().into_owned()
}

fn load(name: &str) -> FluxMap {
    FluxMap::from_csv_str(&std::fs::read_to_string(map_path(name)).unwrap()).unwrap()
}

fn flux_map_motor(name: &str) -> MotorConfig {
    MotorConfig {
        model: MagneticModel::FluxMap,
        flux_map_csv: Some(map_path(name)),
        ..MotorConfig::default()
    }
}

#[test]
fn the_linear_map_reproduces_the_constant_inductance_plant() {
    // The same RK4 on both plants, open loop from zero current, 10 ms at h = 5 µs.
    let lin = Machine::new(MotorParams::default(), MechParams::default()).unwrap();
    let map = load("table1-linear.csv");
    let sat = lin.with_magnetics(&map);
    let mut worst = 0.0f64;
    for (w_mech, vd, vq) in
        [(0.0, 10.0, 5.0), (200.0, -20.0, 80.0), (400.0, -60.0, 190.0), (-300.0, 40.0, -150.0)]
    {
        let w_e = 3.0 * w_mech;
        let v = Dq::new(vd, vq);
        let (mut a, mut b) = (lin.initial_state(0.0, 0.0).psi, sat.initial_state(0.0, 0.0).psi);
        for k in 0..2000 {
            let t = k as f64 * 5e-6;
            a = rk4_step(&a, t, 5e-6, |_, p| lin.flux_derivative(*p, v, w_e));
            b = rk4_step(&b, t, 5e-6, |_, p| sat.flux_derivative(*p, v, w_e));
            let (ia, ib) = (lin.current_dq(a), sat.current_dq(b));
            worst = worst.max((ia.d - ib.d).abs()).max((ia.q - ib.q).abs());
            assert!((lin.torque(a) - sat.torque(b)).abs() < 1e-9);
        }
    }
    eprintln!("linear map vs constant-inductance plant: worst current difference {worst:.2e} A");
    assert!(worst < 1e-9, "{worst:e} A");

    // The open-loop scenario on the map: the reference CSV (to its 10 printed digits) and the
    // linear open-loop run (to 1e-9 A).
    let (h, rows) = read_csv(&reference_dir().join("pmsm_dq_step.csv"));
    let (iid, iiq) =
        (h.iter().position(|c| c == "id_exact").unwrap(), h.iter().position(|c| c == "iq_exact").unwrap());
    let base = OpenLoopConfig {
        t_end_s: rows.last().unwrap()[0],
        dt_s: rows[1][0] - rows[0][0],
        ..OpenLoopConfig::default()
    };
    let ours = run(&OpenLoopConfig { motor: flux_map_motor("table1-linear.csv"), ..base.clone() }).unwrap();
    let linear = run(&base).unwrap();
    assert_eq!(ours.len(), rows.len());
    let (mut vs_ref, mut vs_lin) = (0.0f64, 0.0f64);
    for ((o, r), l) in ours.iter().zip(&rows).zip(&linear) {
        vs_ref = vs_ref.max((o[1] - r[iid]).abs()).max((o[2] - r[iiq]).abs());
        vs_lin = vs_lin.max((o[1] - l[1]).abs()).max((o[2] - l[2]).abs());
    }
    eprintln!(
        "open loop on the linear map: {vs_ref:.2e} A from the reference CSV, {vs_lin:.2e} A from linear"
    );
    assert!(vs_ref < 1e-6 && vs_lin < 1e-9, "{vs_ref:e} {vs_lin:e}");
}

#[test]
fn the_shipped_saturated_map_has_the_table1_corner_and_inverts() {
    let m = load("table1-saturated.csv");
    let (id, iq) = (m.i_d_axis().to_vec(), m.i_q_axis().to_vec());
    let a0 = id.iter().position(|&x| x == 0.0).unwrap();
    let b0 = iq.iter().position(|&x| x == 0.0).unwrap();
    assert_eq!(m.sample(a0, b0), Dq::new(0.148, 0.0));
    // d axis: no saturation along i_d at i_q = 0; q axis: Richardson extrapolation of the central
    // differences over ±20 A and ±40 A to the zero-current slope.
    let l_d = (m.sample(a0 + 1, b0).d - m.sample(a0 - 1, b0).d) / 40.0;
    let dq = |k: usize| (m.sample(a0, b0 + k).q - m.sample(a0, b0 - k).q) / (40.0 * k as f64);
    let l_q = (4.0 * dq(1) - dq(2)) / 3.0;
    assert!((l_d - 0.54e-3).abs() < 1e-12, "{l_d}");
    assert!((l_q - 1.05e-3).abs() < 0.005 * 1.05e-3, "{l_q}");
    // Saturated: the q-axis incremental inductance at 200 A is below half of L_q, and the magnet
    // flux falls with i_q.
    assert!(m.co_energy(Dq::new(0.0, 200.0)).l_qq < 0.5 * 1.05e-3);
    assert!(m.co_energy(Dq::new(0.0, 100.0)).psi.d < 0.148 - 0.005);
    assert!(m.reciprocity().relative < pmsm::fluxmap::RECIPROCITY_WARN, "{:?}", m.reciprocity());
    // i(ψ(i)) = i over the grid and beyond its nodes.
    let mut worst = 0.0f64;
    for jq in 0..=120 {
        for jd in 0..=100 {
            let i = Dq::new(-299.5 + 4.99 * jd as f64, -299.5 + 4.99 * jq as f64);
            let back = m.current(m.flux(i));
            worst = worst.max((back.d - i.d).abs()).max((back.q - i.q).abs());
        }
    }
    eprintln!("saturated map: worst |i(psi(i)) - i| = {worst:.2e} A");
    assert!(worst < 1e-9, "{worst:e} A");
}

#[test]
fn saturation_lowers_the_mtpa_torque_and_turns_it_towards_the_q_axis() {
    let (sat, lin) = (load("table1-saturated.csv"), load("table1-linear.csv"));
    let closed = dtc::Mtpa::<f64>::new(pmsm::MotorModel::default(), 94.0);
    for i_s in [20.0, 47.0, 94.0] {
        let (s, l) = (sat.mtpa(3.0, i_s), lin.mtpa(3.0, i_s));
        eprintln!(
            "|i| = {i_s} A: linear T = {:.3} N·m at i_d = {:.2} A, psi = {:.5} Wb; saturated T = {:.3} N·m at \
             i_d = {:.2} A, psi = {:.5} Wb",
            l.torque_nm, l.i.d, l.flux_wb, s.torque_nm, s.i.d, s.flux_wb
        );
        // The linear map's MTPA is the closed form (spec §4.1).
        let c = closed.currents_from_magnitude(i_s);
        assert!((l.i.d - c.d).abs() < 1e-4 && (l.torque_nm - closed.torque(c)).abs() < 1e-9 * (1.0 + i_s));
        // Saturation: less torque per ampere, less reluctance torque (i_d less negative), less flux.
        assert!(s.torque_nm < l.torque_nm && s.i.d > l.i.d && s.flux_wb < l.flux_wb, "{s:?} {l:?}");
    }
    let (s, l) = (sat.mtpa(3.0, 94.0), lin.mtpa(3.0, 94.0));
    assert!(s.torque_nm < 0.95 * l.torque_nm && s.i.d > l.i.d + 5.0);
}

/// A 0.2 s Test 1 on the saturated map: conventional DTC, encoder, 200 rad/s, a 45 N·m load from
/// 0.1 s (|i| ≈ 70 A, well into q-axis saturation).
fn saturated_test1() -> Test1Config {
    let mut c = Test1Config { motor: flux_map_motor("table1-saturated.csv"), ..Test1Config::default() };
    c.control.controller = ControllerKind::Dtc;
    c.control.speed_source = SpeedSource::Encoder;
    set_timeline(&mut c.scenario, 0.2, 200.0, 0.1, [5.0, 45.0]);
    c
}

#[test]
fn test1_on_the_saturated_map_holds_speed_with_the_map_mtpa_and_closes_the_energy_balance() {
    let mut c = saturated_test1();
    // The energy accumulators come with the non-ideal inverter: its conduction drops.
    c.inverter.switch_v0_v = 1.1;
    c.inverter.switch_r_on_ohm = 0.02;
    c.inverter.diode_vf_v = 0.9;
    let mut sim = Test1Sim::new(c).unwrap();
    let map = sim.flux_map().expect("flux map in use").clone();
    let table = *sim.flux_ref_table().expect("the map's MTPA table");
    let w0 = map.energy_j(sim.plant_state().psi);
    while sim.step_index() < sim.steps_total() {
        sim.step().unwrap();
    }
    let e = *sim.inverter_energy().unwrap();
    let w = map.energy_j(sim.plant_state().psi) - w0;
    let residual = e.dc_j - e.inverter_loss_j - e.copper_j - e.mech_j - w;
    let m = sim.metrics();
    eprintln!(
        "saturated Test 1: energy residual {:.2e} relative ({residual:.3e} J of {:.3} J); speed post {:.3} rad/s, \
         flux post {:.5} Wb",
        residual / e.dc_j,
        e.dc_j,
        m.windows.post.speed_mean_rad_s,
        m.windows.post.flux_mean_wb
    );
    assert!(e.dc_j > 0.0 && e.copper_j > 0.0 && residual.abs() < 1e-6 * e.dc_j, "{residual} J of {e:?}");
    assert!((m.windows.post.speed_mean_rad_s - 200.0).abs() < 1.0, "{}", m.windows.post.speed_mean_rad_s);
    // The controller's ψ* is the map's MTPA: T_max and the flux at 45 N·m from the table.
    let p = map.mtpa(3.0, 94.0);
    assert!((table.t_max() - p.torque_nm).abs() < 1e-12);
    let i45 = sim.current_dq(sim.plant_state().psi).norm();
    assert!(i45 > 60.0 && i45 < 94.0, "{i45} A");
}

#[test]
fn a_non_reciprocal_map_is_refused_naming_the_field_and_the_worst_cell() {
    // The saturated map with ψ_d skewed by 0.2 mH·i_q and ψ_q left alone.
    let text = std::fs::read_to_string(map_path("table1-saturated.csv")).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split(',').collect();
        match f.first().and_then(|x| x.parse::<f64>().ok()) {
            Some(_) => {
                let (iq, psi_d): (f64, f64) = (f[1].parse().unwrap(), f[2].parse().unwrap());
                out.push_str(&format!("{},{},{:e},{}\n", f[0], f[1], psi_d + 0.2e-3 * iq, f[3]));
            }
            None => out.push_str(&format!("{line}\n")),
        }
    }
    let path = std::env::temp_dir().join(format!("evtraction-nonreciprocal-{}.csv", std::process::id()));
    std::fs::write(&path, out).unwrap();
    let mut c = saturated_test1();
    c.motor.flux_map_csv = Some(path.to_string_lossy().into_owned());
    let e = Test1Sim::new(c).err().expect("refused").to_string();
    std::fs::remove_file(&path).ok();
    assert!(
        e.contains("motor.flux_map_csv") && e.contains("not reciprocal") && e.contains("worst cell"),
        "{e}"
    );
}

#[test]
fn flux_maps_are_off_by_default_checked_on_load_and_refused_by_test2() {
    let d = Test1Config::default();
    assert_eq!(d.motor.model, MagneticModel::Linear);
    assert!(Test1Sim::new(d.clone()).unwrap().flux_map().is_none());
    let printed = evtraction::config::to_toml(&d);
    assert!(!printed.contains("\nmodel") && !printed.contains("flux_map"), "{printed}");
    // The fields round-trip through the printed config.
    let c = saturated_test1();
    let again = evtraction::config::load_test1(&evtraction::config::to_toml(&c), &[]).unwrap();
    assert_eq!(again, c);
    // Errors name the field.
    let e = |text: &str| {
        evtraction::config::load_test1(text, &[]).and_then(|c| c.validate()).unwrap_err().to_string()
    };
    assert!(e("[motor]\nmodel = \"flux_map\"\n").contains("motor.flux_map_csv"));
    assert!(e("[motor]\nmodel = \"saturated\"\n").contains("motor.model"));
    assert!(e("[motor]\nflux_map_csv = \"x.csv\"\n").contains("motor.flux_map_csv"));
    let missing = Test1Sim::new(
        evtraction::config::load_test1(
            "[motor]\nmodel = \"flux_map\"\nflux_map_csv = \"/nonexistent.csv\"\n",
            &[],
        )
        .unwrap(),
    )
    .err()
    .unwrap()
    .to_string();
    assert!(missing.contains("motor.flux_map_csv") && missing.contains("cannot read"), "{missing}");
    let e2 = evtraction::test2::load_config("[motor]\nmodel = \"flux_map\"\n", &[]).unwrap_err().to_string();
    assert!(e2.contains("model"), "{e2}");
}
