//! Unit tests of the recorder, summary, CSV and plots.

use super::csv::csv_line;
use super::*;
use firmware::airframe::MAX_ROTORS;

fn row(t: f64, e: f64, thrust: f64) -> Row {
    Row {
        time_s: t,
        pos_err_m: [e, 0.0, 0.0],
        vel_err_m_s: [0.0, 2.0 * e, 0.0],
        att_err: [0.0, 0.0, 3.0 * e],
        rate_err_rad_s: [4.0 * e, 0.0, 0.0],
        thrust_n: thrust,
        pos_ned_m: [t, 0.0, -1.0],
        rotor_count: 4,
        rotor_omega_rad_s: [500.0; MAX_ROTORS],
        ..Row::default()
    }
}

/// 10 s at 100 Hz: e_p ramps 0 -> 1 over the first 5 s then holds 0.5; thrust 20 N for
/// t < 8 s and 14.715 N after.
fn synthetic(decimation: usize) -> Recorder {
    let mut rec = Recorder::new(decimation);
    for k in 0..=1000 {
        let t = k as f64 * 0.01;
        let e = if t <= 5.0 { t / 5.0 } else { 0.5 };
        let u = if t < 8.0 - 1e-9 { 20.0 } else { 14.715 };
        rec.push(row(t, e, u));
    }
    rec
}

#[test]
fn statistics_of_synthetic_rows() {
    let rec = synthetic(10);
    let s = rec.summary(&RunInfo {
        scenario: "synthetic".into(),
        wall_time_s: 0.5,
        ..RunInfo::default()
    });
    assert_eq!(s.samples, 1001);
    assert!((s.max_position_error_m - 1.0).abs() < 1e-12);
    assert!((s.max_velocity_error_m_s - 2.0).abs() < 1e-12);
    assert!((s.max_attitude_error - 3.0).abs() < 1e-12);
    assert!((s.max_angular_velocity_error_rad_s - 4.0).abs() < 1e-12);
    assert!((s.final_position_error_m - 0.5).abs() < 1e-12);
    // RMS by direct computation.
    let mut sum = 0.0;
    for k in 0..=1000 {
        let t = k as f64 * 0.01;
        let e: f64 = if t <= 5.0 { t / 5.0 } else { 0.5 };
        sum += e * e;
    }
    let rms = (sum / 1001.0).sqrt();
    assert!((s.rms_position_error_m - rms).abs() < 1e-12);
    // Last 2 s (t in [8, 10]) all at 14.715 N.
    assert!(
        (s.hover_thrust_n - 14.715).abs() < 1e-9,
        "hover {}",
        s.hover_thrust_n
    );
    assert!((s.sim_time_s - 10.0).abs() < 1e-12);
    assert!((s.real_time_factor.unwrap() - 20.0).abs() < 1e-9);
    assert!(s.stable);
    assert_eq!(s.final_position_ned_m, [10.0, 0.0, -1.0]);
    assert_eq!(s.final_thrust_n, 14.715);
    // Decimation: rows 0, 10, ..., 1000 kept (the last one is kept by the rule).
    assert_eq!(rec.rows().len(), 101);
    assert_eq!(rec.output_rows().count(), 101);
}

#[test]
fn last_row_is_output_even_when_not_kept() {
    let mut rec = Recorder::new(10);
    for k in 0..15 {
        rec.push(row(k as f64, 0.0, 1.0));
    }
    assert_eq!(rec.rows().len(), 2);
    let out: Vec<f64> = rec.output_rows().map(|r| r.time_s).collect();
    assert_eq!(out, vec![0.0, 10.0, 14.0]);
}

#[test]
fn divergence_and_nan_make_unstable_and_json_null() {
    let mut rec = synthetic(1);
    assert!(
        !rec.summary(&RunInfo {
            diverged: true,
            ..RunInfo::default()
        })
        .stable
    );
    rec.push(row(10.01, f64::NAN, 14.0));
    let s = rec.summary(&RunInfo::default());
    assert!(!s.stable);
    // NaN does not poison the maximum.
    assert!((s.max_position_error_m - 1.0).abs() < 1e-12);
    assert_eq!(s.real_time_factor, None);
    let json: serde_json::Value = serde_json::from_str(&s.to_json_pretty()).unwrap();
    for key in [
        "estimated_force_n",
        "estimated_torque_nm",
        "estimated_mass_kg",
        "estimator_settling_time_s",
        "real_time_factor",
    ] {
        assert!(json[key].is_null(), "{key}");
    }
}

#[test]
fn summary_json_has_contract_fields() {
    let s = synthetic(1).summary(&RunInfo {
        estimated_force_n: Some([0.5, 0.5, 0.0]),
        estimated_torque_nm: Some([0.0, 0.0, 0.2]),
        estimated_mass_kg: Some(1.25),
        estimator_settling_time_s: Some(0.1),
        wall_time_s: 1.0,
        ..RunInfo::default()
    });
    let json: serde_json::Value = serde_json::to_value(&s).unwrap();
    for key in CONTRACT_KEYS {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    assert_eq!(json["estimated_force_n"].as_array().unwrap().len(), 3);
    assert_eq!(json["estimated_torque_nm"][2], 0.2);
    let back: Summary = serde_json::from_value(json).unwrap();
    assert_eq!(back, s);
}

#[test]
fn hover_thrust_uses_whole_run_when_shorter_than_window() {
    let mut rec = Recorder::new(1);
    rec.push(row(0.0, 0.0, 10.0));
    rec.push(row(0.5, 0.0, 20.0));
    let s = rec.summary(&RunInfo::default());
    assert!((s.hover_thrust_n - 15.0).abs() < 1e-12);
}

#[test]
fn settling_time_of_a_first_order_step() {
    // f(t) = 0.5 (1 - exp(-50 t)): within 2 % of 0.5 (10 mN) after ln(50)/50 = 0.078 s.
    let mut rec = Recorder::new(1);
    for k in 0..=2000 {
        let t = k as f64 * 1e-3;
        let mut r = row(t, 0.0, 14.0);
        let f = 0.5 * (1.0 - (-50.0 * t).exp());
        r.est_force_n = [f, f, 0.0];
        r.est_torque_nm = [0.0, 0.0, 0.4 * f];
        rec.push(r);
    }
    let ts = rec.estimator_settling_time_s(0.02, 1e-3, 1e-3).unwrap();
    let expected = (50.0f64).ln() / 50.0;
    assert!((ts - expected).abs() < 2e-3, "settling {ts} vs {expected}");
    assert_eq!(
        Recorder::new(1).estimator_settling_time_s(0.02, 0.0, 0.0),
        None
    );
}

#[test]
fn csv_header_and_lines_agree() {
    let rec = synthetic(100);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ts.csv");
    rec.write_csv(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time_s");
    assert_eq!(&header[1..4], &["pos_n_m", "pos_e_m", "pos_d_m"]);
    assert!(header.contains(&"rotor4_omega_rad_s"));
    assert!(!header.contains(&"rotor5_omega_rad_s"));
    assert!(header.contains(&"thrust_n"));
    assert!(header.contains(&"est_torque_z_nm"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 11);
    for l in &rows {
        assert_eq!(l.split(',').count(), header.len());
    }
    let last: Vec<f64> = rows[10].split(',').map(|v| v.parse().unwrap()).collect();
    // Tiny values use an exponent and parse back exactly.
    let mut line = String::new();
    let mut r = Row {
        time_s: 1.7785577830625264e-11,
        ..Row::default()
    };
    r.pos_ned_m = [-3.5e-300, 123.456, 1e20];
    csv_line(&mut line, &r, 0, false);
    assert!(
        line.starts_with("1.7785577830625264e-11,-3.5e-300,123.456,1e20,"),
        "{line}"
    );
    assert_eq!(last[0], 10.0);
    let thrust_col = header.iter().position(|h| *h == "thrust_n").unwrap();
    assert_eq!(last[thrust_col], 14.715);
}

#[test]
fn plots_are_non_empty_pngs() {
    let mut rec = synthetic(5);
    // A NaN in the middle must not break drawing.
    rec.push(row(10.01, f64::NAN, 14.0));
    rec.push(row(10.02, 1e-6, 14.0));
    let dir = tempfile::tempdir().unwrap();
    let files = rec.write_plots(dir.path()).unwrap();
    assert_eq!(files.len(), PLOT_FILES.len());
    for name in PLOT_FILES {
        let p = dir.path().join(name);
        let bytes = std::fs::read(&p).unwrap();
        assert!(bytes.len() > 1000, "{name} is {} bytes", bytes.len());
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{name} is not a PNG");
    }
    assert!(matches!(
        Recorder::new(1).write_plots(dir.path()),
        Err(OutputError::NoSamples)
    ));
}

/// The runner's fast path (statistics of every step, rows built only when kept, the last one
/// handed over by `finish`) gives the same summary and output rows as pushing every full row.
#[test]
fn push_step_and_finish_equal_push() {
    let mut rows: Vec<Row> = (0..=1234)
        .map(|k| {
            let t = k as f64 * 0.001;
            row(t, (t * 7.0).sin() * 1e-3, 14.0 + t)
        })
        .collect();
    rows[700].att_err[1] = f64::NAN;
    for r in rows.iter_mut().skip(1000) {
        r.env = Some(EnvSample {
            rotor_gain: [1.1; MAX_ROTORS],
            effect_thrust_n: r.time_s,
            effect_torque_frd_nm: [0.0, r.time_s * 1e-3, 0.0],
            gear_height_m: Some(0.2),
            on_ground: false,
        });
    }
    for decimation in [1, 10, 7] {
        let mut full = Recorder::new(decimation);
        let mut fast = Recorder::with_capacity(decimation, rows.len(), 0.001);
        let mut built = 0;
        for r in &rows {
            full.push(*r);
            fast.push_step(&r.step_sample(), || {
                built += 1;
                *r
            });
        }
        fast.finish(*rows.last().unwrap());
        assert_eq!(built, rows.len().div_ceil(decimation), "rows built");
        let info = RunInfo::default();
        assert_eq!(full.summary(&info), fast.summary(&info));
        assert!(!fast.all_finite());
        let a: Vec<Row> = full.output_rows().copied().collect();
        let b: Vec<Row> = fast.output_rows().copied().collect();
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert!(x.time_s == y.time_s && x.pos_err_m == y.pos_err_m);
        }
        assert_eq!(
            full.estimator_settling_time_s(0.05, 0.01, 0.01),
            fast.estimator_settling_time_s(0.05, 0.01, 0.01)
        );
    }
}
