//! Integration tests of the stability analysis: the analytic matrix against the numerical
//! Jacobian, the open-loop limit against the classic single-track model, and the predicted
//! decay and growth rates against the nonlinear simulation.

use nalgebra::Matrix2;
use veer_analysis::corridor::{ClosedLoop, beam_distance_m, corridor_state, vehicle_state};
use veer_analysis::linear::analytic_matrix;
use veer_analysis::modes::{eigenvalues, max_real};
use veer_analysis::{Setup, analyse, critical};
use veer_assist::{
    Assist, OperatorCommand, Reading, SensorConfig, SensorMount, Settings, Shaping, preset,
};
use veer_sim::geometry::{Shape, Vec2, World};
use veer_sim::vehicle::{VehicleInput, VehicleParams, rk4_step};

fn table1(speed: f64, half_width: f64) -> Setup {
    Setup::from_preset(&preset::PAPER_TABLE1, speed, half_width)
}

/// A strong, deliberately lopsided layout: linear laws, three sensors at different offsets
/// and lateral positions, one beam tilted forward, on a robot with `a != b`, `c_f != c_r`.
/// The offsets `q` are set so the contributions cancel at the operating point (0.3 + 0.2
/// from the left, 0.5 from the right): the centred, straight pose stays an equilibrium.
fn lopsided(speed: f64) -> Setup {
    let half_width = 0.30;
    let sensor = |mount: SensorMount, p: f64, g0: f64| {
        let d0 = beam_distance_m(&mount, half_width, 0.0, 0.0).unwrap();
        SensorConfig {
            mount,
            steer: Shaping::Linear { p, q: g0 + p * d0 },
            brake: Shaping::Linear { p: 1.0, q: 1.0 },
        }
    };
    Setup {
        vehicle: VehicleParams {
            a_m: 0.06,
            b_m: 0.10,
            cf_n_per_rad: 12.0,
            cr_n_per_rad: 20.0,
            ..VehicleParams::default()
        },
        sensors: vec![
            sensor(
                SensorMount::left(0.12, 0.08).with_beam_angle_rad(1.2),
                3.0,
                0.3,
            ),
            sensor(SensorMount::left(-0.03, 0.07), 1.5, 0.2),
            sensor(SensorMount::right(0.06, 0.08), 4.0, 0.5),
        ],
        settings: Settings::default(),
        speed_mps: speed,
        half_width_m: half_width,
    }
}

fn assert_jacobians_agree(setup: &Setup) {
    let r = analyse(setup).unwrap();
    let scale = r.a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let rel = r.jacobian_max_abs_diff / scale;
    assert!(
        rel < 1e-6,
        "u = {}: max diff {} of max |A| {scale} (rel {rel:e})\nA = {:?}\nA_num = {:?}",
        setup.speed_mps,
        r.jacobian_max_abs_diff,
        r.a,
        r.a_numeric
    );
}

#[test]
fn analytic_matrix_equals_numerical_jacobian() {
    for u in [0.08, 0.3, 1.0, 3.0] {
        for scale in [1.0, 100.0] {
            assert_jacobians_agree(&table1(u, 0.25).with_steer_scale(scale));
            assert_jacobians_agree(&table1(u, 0.35).with_steer_scale(scale));
        }
        assert_jacobians_agree(&lopsided(u));
        assert_jacobians_agree(&lopsided(u).with_offset_shift(0.05));
    }
    // The lopsided layout really exercises the general terms.
    let r = analyse(&lopsided(0.3)).unwrap();
    assert!(r.equilibrium_steer_rad.abs() < 1e-12);
    assert!(r.warnings.len() == 1, "{:?}", r.warnings); // only: eq. 27 not exact
    assert!(!r.reduced.exact);
    assert!(r.params.k_x_rad_per_m > 5.0);
}

/// The printed eq. 25-26 multiply `x` by `sum p_i l_i`; the derivation says `sum p_i`.
/// With Table 1's layout the two differ by a factor of about 20, so this can tell them apart.
#[test]
fn x_column_carries_sum_p_not_sum_p_l() {
    let setup = table1(0.3, 0.35).with_steer_scale(100.0);
    let (a, g) = analytic_matrix(&setup);
    let v = &setup.vehicle;
    let sum_p: f64 = g.sensors.iter().map(|s| s.p_rad_per_m).sum();
    let sum_pl: f64 = g.sensors.iter().map(|s| s.p_rad_per_m * s.offset_m).sum();
    assert!((a[(1, 0)] + v.cf_n_per_rad * sum_p / v.mass_kg).abs() < 1e-9);
    assert!((a[(3, 0)] - v.a_m * v.cf_n_per_rad * sum_p / v.yaw_inertia_kgm2).abs() < 1e-9);
    assert!(
        (a[(3, 2)] - (0.3 - v.a_m * v.cf_n_per_rad * sum_pl) / v.yaw_inertia_kgm2).abs() < 1e-9
    );
    let num = ClosedLoop::new(&setup).unwrap().jacobian();
    assert!((num[(1, 0)] - a[(1, 0)]).abs() < 1e-6 * a[(1, 0)].abs());
}

#[test]
fn assist_off_is_single_track_plus_two_zeros() {
    for vehicle in [
        VehicleParams::default(),
        VehicleParams {
            a_m: 0.05,
            b_m: 0.11,
            cf_n_per_rad: 10.0,
            cr_n_per_rad: 25.0,
            ..VehicleParams::default()
        },
    ] {
        for u in [0.2, 0.5, 2.0] {
            let setup = Setup {
                vehicle,
                ..table1(u, 0.35).with_steer_scale(0.0)
            };
            let e = eigenvalues(&analytic_matrix(&setup).0);
            // Classic (u_y, omega) model, eq. 22-23 with delta = 0.
            let (m, i, a, b) = (
                vehicle.mass_kg,
                vehicle.yaw_inertia_kgm2,
                vehicle.a_m,
                vehicle.b_m,
            );
            let (cf, cr) = (vehicle.cf_n_per_rad, vehicle.cr_n_per_rad);
            let two = Matrix2::new(
                -(cf + cr) / (m * u),
                -(a * cf - b * cr) / (m * u) - u,
                -(a * cf - b * cr) / (i * u),
                -(a * a * cf + b * b * cr) / (i * u),
            );
            let mut expected: Vec<(f64, f64)> = two
                .complex_eigenvalues()
                .iter()
                .map(|c| (c.re, c.im))
                .chain([(0.0, 0.0), (0.0, 0.0)])
                .collect();
            let mut got: Vec<(f64, f64)> = e.iter().map(|e| (e.re, e.im)).collect();
            let key =
                |p: &(f64, f64), q: &(f64, f64)| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1));
            expected.sort_by(key);
            got.sort_by(key);
            for (g, x) in got.iter().zip(&expected) {
                let tol = 1e-7 * (1.0 + x.0.abs() + x.1.abs());
                assert!(
                    (g.0 - x.0).abs() < tol && (g.1 - x.1).abs() < tol,
                    "u {u}: {got:?} vs {expected:?}"
                );
            }
        }
    }
}

#[test]
fn open_loop_critical_speed_is_the_oversteer_formula() {
    // Table 1: a c_f = 1.35 > b c_r = 1.05 N m/rad, so the robot oversteers.
    let setup = table1(0.3, 0.35).with_steer_scale(0.0);
    let v = &setup.vehicle;
    let l = v.a_m + v.b_m;
    let (cf, cr) = (v.cf_n_per_rad, v.cr_n_per_rad);
    let formula = (cf * cr * l * l / (v.mass_kg * (v.a_m * cf - v.b_m * cr))).sqrt();
    let found = critical::critical_speed(&setup).speed_mps().unwrap();
    // See critical.rs: the triple zero eigenvalue at the crossing limits this to ~1e-5.
    assert!(
        (found - formula).abs() < 1e-5 * formula,
        "{found} vs {formula}"
    );
    assert!((formula - 3.7995).abs() < 1e-3);
}

/// The nonlinear simulation: veer-sim's RK4 at 1 ms, wall distances from veer-sim's ray
/// caster (not from this crate's formula), the real assist, the wheel angle equal to the
/// command. The speed is held by zero drive resistance and zero force; the assist's braking
/// output is not applied (it changes only `u_x`, eq. 24). Returns samples `(t, x)`.
fn simulate(setup: &Setup, x0_m: f64, t_end_s: f64) -> Vec<(f64, f64)> {
    let params = VehicleParams {
        rolling_resistance_n: 0.0,
        viscous_drag_n_per_mps: 0.0,
        ..setup.vehicle
    };
    let mut assist = Assist::<8>::new(&setup.sensors, setup.settings).unwrap();
    let l = setup.half_width_m;
    let world = World::new(&[
        Shape::Segment {
            a: Vec2::new(-10.0, l),
            b: Vec2::new(1000.0, l),
        },
        Shape::Segment {
            a: Vec2::new(-10.0, -l),
            b: Vec2::new(1000.0, -l),
        },
    ]);
    let mut s = vehicle_state(&[x0_m, 0.0, 0.0, 0.0], setup.speed_mps);
    let dt = 1e-3;
    let n = (t_end_s / dt).round() as usize;
    let mut out = Vec::with_capacity(n);
    let mut readings = [Reading::NoReturn; 8];
    for k in 0..n {
        let t = k as f64 * dt;
        let (sp, cp) = s.heading_rad.sin_cos();
        for (r, c) in readings.iter_mut().zip(&setup.sensors) {
            let m = &c.mount;
            let origin = Vec2::new(
                s.x_m + m.offset_m * cp - m.lateral_m * sp,
                s.y_m + m.offset_m * sp + m.lateral_m * cp,
            );
            let dir = Vec2::from_angle(s.heading_rad + m.beam_angle_rad);
            *r = match world.cast_ray(origin, dir, m.range_max_m + 1.0) {
                Some(d) => Reading::Distance(d),
                None => Reading::NoReturn,
            };
        }
        let op = OperatorCommand {
            steer_rad: 0.0,
            force_n: 0.0,
            stamp_s: t,
        };
        let cmd = assist.step(t, &op, &readings[..setup.sensors.len()], s.ux_mps);
        out.push((t, corridor_state(&s)[0]));
        s = rk4_step(
            &params,
            &s,
            &VehicleInput {
                wheel_angle_rad: cmd.steer_rad,
                drive_force_n: 0.0,
            },
            dt,
        );
        assert!(s.is_finite());
    }
    out
}

/// Exponential rate, 1/s, of the envelope of `x(t)` after `t_from_s`: least squares of
/// `ln |x|` at the extrema (refined by a parabola through the three samples around each).
fn envelope_rate(samples: &[(f64, f64)], t_from_s: f64) -> (f64, usize) {
    let mut peaks = Vec::new();
    for w in samples.windows(3) {
        let ((t0, a), (t1, b), (_, c)) = (w[0], w[1], w[2]);
        if t0 < t_from_s || (b - a) * (c - b) >= 0.0 {
            continue;
        }
        let h = t1 - t0;
        let den = a - 2.0 * b + c;
        let shift = 0.5 * (a - c) / den;
        let peak = b - 0.25 * (a - c) * shift;
        peaks.push((t1 + shift * h, peak.abs().ln()));
    }
    let n = peaks.len() as f64;
    let (st, sy) = peaks
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mt, my) = (st / n, sy / n);
    let (sxy, sxx) = peaks.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.0 - mt) * (p.1 - my), b + (p.0 - mt) * (p.0 - mt))
    });
    (sxy / sxx, peaks.len())
}

#[test]
fn simulation_decays_at_the_dominant_rate() {
    // Table 1's law scaled by 100 (Table 1 itself settles in about half an hour, see
    // docs/stability.md): dominant pair about -0.24 +- 1.17i, the other modes near -31 and
    // -76 1/s, so the tail is the pair alone.
    let setup = table1(0.3, 0.35).with_steer_scale(100.0);
    let e = eigenvalues(&analytic_matrix(&setup).0);
    let predicted = max_real(&e);
    assert!(predicted < -0.1 && e[2].re < 50.0 * predicted, "{e:?}");
    let x = simulate(&setup, 0.005, 25.0);
    let (rate, peaks) = envelope_rate(&x, 2.0);
    assert!(peaks >= 6, "{peaks}");
    let rel = (rate - predicted) / predicted;
    println!("decay: fitted {rate}, predicted {predicted}");
    assert!(
        rel.abs() < 0.05,
        "fitted {rate}, predicted {predicted} ({peaks} peaks)"
    );
}

#[test]
fn simulation_grows_at_the_predicted_rate_above_the_critical_speed() {
    let base = table1(0.3, 0.35).with_steer_scale(100.0);
    let crit = critical::critical_speed(&base).speed_mps().unwrap();
    let setup = base.at_speed(1.2);
    assert!(1.2 > crit + 0.2, "{crit}");
    let e = eigenvalues(&analytic_matrix(&setup).0);
    let predicted = max_real(&e);
    assert!(predicted > 0.3 && e[2].re < -10.0 * predicted, "{e:?}");
    // From 0.5 mm for 6 s: grows about 25-fold, to about 1 cm, still near-linear.
    let x = simulate(&setup, 0.0005, 6.0);
    let (rate, peaks) = envelope_rate(&x, 1.0);
    assert!(peaks >= 6, "{peaks}");
    let rel = (rate - predicted) / predicted;
    println!("growth: fitted {rate}, predicted {predicted}");
    assert!(
        rel.abs() < 0.07,
        "fitted {rate}, predicted {predicted} ({peaks} peaks)"
    );
}

/// Reverse: the analytic matrix (|u| in the damping, sign(u) on the phi and steering
/// terms) matches the numerical Jacobian of the nonlinear loop; with the corrections kept
/// (the gate made negligible) the loop grows, with the default gate it has no growing mode.
#[test]
fn reverse_is_analysed_and_the_gate_keeps_it_from_growing() {
    let preset = veer_presets::VEER_CALIBRATED;
    for u in [-0.1, -0.3, -0.8] {
        let mut ungated = Setup::from_preset(&preset, u, 0.35);
        ungated.settings.reverse_gate_mps = 1e6; // corrections at full strength
        let r = analyse(&ungated).unwrap();
        assert!(
            r.jacobian_max_abs_diff < 1e-6,
            "{u}: {}",
            r.jacobian_max_abs_diff
        );
        assert!(
            r.max_real > 0.05,
            "{u}: kept corrections grow in reverse ({})",
            r.max_real
        );
        let gated = analyse(&Setup::from_preset(&preset, u, 0.35)).unwrap();
        assert!(gated.jacobian_max_abs_diff < 1e-6);
        assert!(gated.max_real <= 1e-9, "{u}: {}", gated.max_real);
    }
    // Forward is unchanged by the gate.
    let fwd = analyse(&Setup::from_preset(&preset, 0.3, 0.35)).unwrap();
    assert!(fwd.stable);
}
