//! Telemetry messages built from a snapshot, and the scheduler's timing.

use super::*;
use crate::mavlink::context::SnapExtra;
use crate::mavlink::geo::GeoOrigin;
use crate::physics::battery::Battery;
use crate::physics::core::CoreVehicle;
use firmware::airframe::Airframe;
use firmware::params::Params;
use firmware::state::VehicleState;
use firmware::vehicle::{Sensors, Vehicle, VehicleModel};
use firmware::{Mat3, Vec3};

fn vehicle() -> CoreVehicle {
    let model = VehicleModel {
        airframe: Airframe::quad_x(),
        mass_kg: 1.5,
        inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::new(0.03, 0.03, 0.05)),
    };
    CoreVehicle::F64(Vehicle::new(model, Params::new()))
}

fn extra() -> SnapExtra {
    SnapExtra {
        battery: Battery::default(),
        origin: GeoOrigin::PX4_DEFAULT,
        mav_type: 13,
        system_id: 3,
        accel_ned_m_s2: [0.0; 3],
        ftp: false,
        omega_cmd_rad_s: [0.0; firmware::airframe::MAX_ROTORS],
        raw: Default::default(),
        gps_last_s: None,
    }
}

#[test]
fn heartbeat_and_extended_sys_state_encode_the_commander() {
    let mut v = vehicle();
    let st = VehicleState::at_rest(Vec3::zeros());
    let sn = Sensors {
        alt_above_ground_m: Some(0.0),
        battery_remaining: Some(1.0),
        gcs_heartbeat_s: Some(0.0),
        mission_valid: false,
        rotor_speed_rad_s: None,
        raw: Default::default(),
    };
    v.step(0.5, &st, &sn);
    let e = extra();
    let snap = e.snapshot(0.5, &st, &v);
    let mode = v.commander().mode();
    match build(0, &snap) {
        Some(MavMessage::HEARTBEAT(h)) => {
            assert_eq!(h.custom_mode, px4::custom_mode(mode));
            assert_eq!(h.autopilot, MavAutopilot::MAV_AUTOPILOT_PX4);
            assert_eq!(h.mavtype, MavType::MAV_TYPE_HEXAROTOR);
            assert_eq!(h.system_status, MavState::MAV_STATE_STANDBY);
            // Custom mode enabled, not armed.
            assert_eq!(h.base_mode.bits() & 129, 1);
            assert_eq!(h.mavlink_version, 3);
        }
        other => panic!("{other:?}"),
    }
    match build(245, &snap) {
        Some(MavMessage::EXTENDED_SYS_STATE(x)) => {
            assert_eq!(x.landed_state, MavLandedState::MAV_LANDED_STATE_ON_GROUND);
        }
        other => panic!("{other:?}"),
    }
    match build(33, &snap) {
        Some(MavMessage::GLOBAL_POSITION_INT(g)) => {
            assert_eq!(g.lat, 473_977_420);
            assert_eq!(g.lon, 85_455_940);
            assert_eq!(g.alt, 488_000);
            assert_eq!(g.relative_alt, 0);
        }
        other => panic!("{other:?}"),
    }
    assert!(build(9999, &snap).is_none());
}

#[test]
fn base_mode_follows_px4() {
    // Armed | custom | stabilize | guided | auto for the AUTO modes; Manual 81, Offboard 17.
    assert_eq!(base_mode(FlightMode::Hold, true), 128 | 1 | 4 | 8 | 16);
    assert_eq!(base_mode(FlightMode::Manual, false), 81);
    assert_eq!(base_mode(FlightMode::PosCtl, false), 81);
    assert_eq!(base_mode(FlightMode::Offboard, false), 17);
    assert_eq!(base_mode(FlightMode::Offboard, true), 128 | 17);
}

#[test]
fn scheduler_counts_match_the_intervals() {
    let mut s = Scheduler::default();
    let mut counts = std::collections::HashMap::new();
    let mut due = Vec::new();
    // Ticks in (0, 5) s; every stream is first due at t = 0, then on its grid.
    for k in 1..5000u32 {
        due.clear();
        s.due(f64::from(k) * 1e-3, &mut due);
        for id in &due {
            *counts.entry(*id).or_insert(0u32) += 1;
        }
    }
    // Onboard: HEARTBEAT 1 Hz, SYS_STATUS 5 Hz, ATTITUDE 100 Hz, HOME_POSITION 0.5 Hz.
    assert_eq!(counts[&0], 5);
    assert_eq!(counts[&1], 25);
    assert_eq!(counts[&30], 500);
    assert_eq!(counts[&242], 3); // 2 s: at 0, 2, 4
    assert!(!counts.contains_key(&26), "SCALED_IMU is off by default");
    assert!(s.knows(30) && s.knows(26) && !s.knows(148));
    // Unknown ids cannot be scheduled; 0 restores the default; -1 stops.
    assert!(!s.set_interval(148, 1e6, 5.0));
    assert!(s.set_interval(30, 500_000.0, 5.0));
    assert_eq!(s.interval_s(30), Some(0.5));
    assert!(s.set_interval(30, 0.0, 5.0));
    assert_eq!(s.interval_s(30), Some(0.01));
    // A message off by default: on with an interval, off again with 0 (its default).
    assert!(s.set_interval(26, 20_000.0, 5.0));
    assert_eq!(s.interval_s(26), Some(0.02));
    assert!(s.set_interval(26, 0.0, 5.0));
    assert_eq!(s.interval_s(26), None);
    assert!(s.set_interval(30, -1.0, 5.0));
    assert_eq!(s.interval_s(30), None);
    // Intervals below 1 ms are clamped to 1 ms.
    assert!(s.set_interval(31, 10.0, 5.0));
    assert_eq!(s.interval_s(31), Some(0.001));
}

#[test]
fn the_gcs_link_is_normal_and_the_api_link_onboard() {
    let gcs = Scheduler::new(LinkMode::of_endpoint(0));
    let api = Scheduler::new(LinkMode::of_endpoint(1));
    assert_eq!(gcs.mode(), LinkMode::Normal);
    assert_eq!(api.mode(), LinkMode::Onboard);
    assert_eq!(gcs.interval_s(ATTITUDE_DATA::ID), Some(1.0 / 15.0));
    assert_eq!(api.interval_s(ATTITUDE_DATA::ID), Some(0.01));
    assert_eq!(gcs.interval_s(HIGHRES_IMU_DATA::ID), None);
    assert_eq!(api.interval_s(HIGHRES_IMU_DATA::ID), Some(0.02));
    assert_eq!(api.interval_s(ODOMETRY_DATA::ID), Some(1.0 / 30.0));
}

#[test]
fn heartbeat_interval_cannot_be_changed_or_stopped() {
    let mut s = Scheduler::default();
    for iv in [-1.0, 0.0, 5e6, 1.0, f64::NAN] {
        assert!(!s.set_interval(HEARTBEAT_DATA::ID, iv, 0.0), "{iv}");
        assert_eq!(s.interval_s(HEARTBEAT_DATA::ID), Some(1.0));
    }
    // Other streams still obey; NaN changes nothing.
    assert!(!s.set_interval(ATTITUDE_DATA::ID, f64::NAN, 0.0));
    assert_eq!(s.interval_s(ATTITUDE_DATA::ID), Some(0.01));
    assert!(s.set_interval(ATTITUDE_DATA::ID, -1.0, 0.0));
    assert_eq!(s.interval_s(ATTITUDE_DATA::ID), None);
    let mut due = Vec::new();
    for k in 0..=300 {
        s.due(f64::from(k) * 0.01, &mut due);
    }
    assert_eq!(
        due.iter().filter(|id| **id == HEARTBEAT_DATA::ID).count(),
        4
    );
    assert!(!due.contains(&ATTITUDE_DATA::ID));
    assert!(streamable(ATTITUDE_DATA::ID) && !streamable(AUTOPILOT_VERSION_DATA::ID));
}

/// The samples of ideal sensors at `st` (at rest, no contact acceleration), as of `t_s`.
fn ideal_samples(st: &VehicleState, t_s: f64) -> firmware::sensors::SensorFrame {
    use crate::physics::sensors::{SensorConfig, SensorSuite, Truth};
    let mut suite = SensorSuite::new(&SensorConfig::ideal());
    let truth = Truth {
        state: *st,
        accel_ned_m_s2: Vec3::zeros(),
        gravity_m_s2: firmware::GRAVITY_M_S2,
        gear_height_m: Some(0.0),
    };
    suite.step(t_s, &truth);
    *suite.last()
}

#[test]
fn sensor_messages_report_the_samples_and_gps_times_out() {
    let v = vehicle();
    let mut st = VehicleState::at_rest(Vec3::new(10.0, 0.0, -5.0));
    let mut e = extra();
    e.raw = ideal_samples(&st, 2.0);
    e.gps_last_s = Some(2.0);
    // The truth moves on; the sensor messages report the last samples.
    st.pos_ned_m.z = -50.0;
    let snap = e.snapshot(2.5, &st, &v);
    match build(GPS_RAW_INT_DATA::ID, &snap) {
        Some(MavMessage::GPS_RAW_INT(m)) => {
            assert_eq!(m.fix_type, GpsFixType::GPS_FIX_TYPE_3D_FIX);
            assert_eq!((m.satellites_visible, m.alt), (10, 493_000));
            assert!(m.lat > 473_977_420, "{}", m.lat);
        }
        other => panic!("{other:?}"),
    }
    match build(SCALED_PRESSURE_DATA::ID, &snap) {
        // ISA at 493 m AMSL.
        Some(MavMessage::SCALED_PRESSURE(m)) => assert!((m.press_abs - 955.41).abs() < 0.05),
        other => panic!("{other:?}"),
    }
    // HIL_STATE_QUATERNION is the truth: 538 m AMSL.
    match build(HIL_STATE_QUATERNION_DATA::ID, &snap) {
        Some(MavMessage::HIL_STATE_QUATERNION(m)) => assert_eq!(m.alt, 538_000),
        other => panic!("{other:?}"),
    }
    // ESTIMATOR_STATUS: the vehicle's (ideal while EKF2_EN = 0).
    match build(ESTIMATOR_STATUS_DATA::ID, &snap) {
        Some(MavMessage::ESTIMATOR_STATUS(m)) => {
            assert_eq!(m.vel_ratio, 0.0);
            assert!(m.flags.contains(EstimatorStatusFlags::ESTIMATOR_ATTITUDE));
        }
        other => panic!("{other:?}"),
    }
    // No GPS sample for more than a second: no fix, no satellites.
    let snap = e.snapshot(3.5, &st, &v);
    match build(GPS_RAW_INT_DATA::ID, &snap) {
        Some(MavMessage::GPS_RAW_INT(m)) => {
            assert_eq!(m.fix_type, GpsFixType::GPS_FIX_TYPE_NO_FIX);
            assert_eq!((m.satellites_visible, m.lat, m.eph), (0, 0, u16::MAX));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn ideal_imu_odometry_and_outputs_at_rest() {
    let v = vehicle();
    let st = VehicleState::at_rest(Vec3::zeros());
    let mut e = extra();
    e.raw = ideal_samples(&st, 2.0);
    let snap = e.snapshot(2.0, &st, &v);
    match build(HIGHRES_IMU_DATA::ID, &snap) {
        Some(MavMessage::HIGHRES_IMU(m)) => {
            // Specific force at rest: -g on body z (FRD), no rotation.
            assert!((m.zacc + 9.81).abs() < 1e-4 && m.xacc.abs() < 1e-6, "{m:?}");
            assert_eq!((m.xgyro, m.ygyro, m.zgyro), (0.0, 0.0, 0.0));
            // ISA at 488 m AMSL: about 955 hPa.
            assert!((m.abs_pressure - 955.4).abs() < 1.0, "{}", m.abs_pressure);
        }
        other => panic!("{other:?}"),
    }
    match build(SCALED_IMU_DATA::ID, &snap) {
        Some(MavMessage::SCALED_IMU(m)) => assert_eq!(m.zacc, -1000),
        other => panic!("{other:?}"),
    }
    match build(ODOMETRY_DATA::ID, &snap) {
        Some(MavMessage::ODOMETRY(m)) => {
            assert_eq!(m.frame_id, MavFrame::MAV_FRAME_LOCAL_NED);
            assert_eq!(m.child_frame_id, MavFrame::MAV_FRAME_BODY_FRD);
            assert_eq!(m.q, [1.0, 0.0, 0.0, 0.0]);
        }
        other => panic!("{other:?}"),
    }
    // Disarmed: every motor at PWM_DISARMED, the rest 0; four active outputs.
    match build(SERVO_OUTPUT_RAW_DATA::ID, &snap) {
        Some(MavMessage::SERVO_OUTPUT_RAW(m)) => {
            assert_eq!([m.servo1_raw, m.servo4_raw, m.servo5_raw], [900, 900, 0]);
        }
        other => panic!("{other:?}"),
    }
    match build(ACTUATOR_OUTPUT_STATUS_DATA::ID, &snap) {
        Some(MavMessage::ACTUATOR_OUTPUT_STATUS(m)) => {
            assert_eq!(m.active, 4);
            assert_eq!(m.actuator[3], 900.0);
        }
        other => panic!("{other:?}"),
    }
    match build(GPS_GLOBAL_ORIGIN_DATA::ID, &snap) {
        Some(MavMessage::GPS_GLOBAL_ORIGIN(m)) => {
            assert_eq!((m.latitude, m.altitude), (473_977_420, 488_000));
        }
        other => panic!("{other:?}"),
    }
    match build(SYSTEM_TIME_DATA::ID, &snap) {
        // After 2025-01-01 and at 2 s since boot.
        Some(MavMessage::SYSTEM_TIME(m)) => {
            assert!(m.time_unix_usec > 1_735_689_600_000_000);
            assert_eq!(m.time_boot_ms, 2000);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn vehicles_of_one_process_spread_their_streams_over_each_interval() {
    // Vehicle 1 keeps the unphased schedule (every stream due at t = 0).
    assert_eq!(super::stream_phase(1), 0.0);
    let phases: Vec<f64> = (1..=254).map(super::stream_phase).collect();
    assert!(phases.iter().all(|p| (0.0..1.0).contains(p)));
    // 200 vehicles at 1 kHz: a 1 Hz stream (HEARTBEAT) falls due for at most 2 of them in any
    // one tick, where unphased all 200 fell due together.
    let mut per_tick = std::collections::HashMap::new();
    for sysid in 1..=200u8 {
        let mut s = Scheduler::with_phase(LinkMode::Onboard, super::stream_phase(sysid));
        let mut due = Vec::new();
        for k in 0..1000u32 {
            due.clear();
            s.due(f64::from(k) * 1e-3, &mut due);
            if due.contains(&HEARTBEAT_DATA::ID) {
                *per_tick.entry(k).or_insert(0u32) += 1;
            }
        }
    }
    assert_eq!(
        per_tick.values().sum::<u32>(),
        200,
        "each vehicle beat once in 1 s"
    );
    assert!(
        per_tick.values().all(|n| *n <= 2),
        "{:?}",
        per_tick.values().max()
    );
    // A phase outside 0..1 (or NaN) is clamped, never a stream that never starts.
    let mut s = Scheduler::with_phase(LinkMode::Onboard, f64::NAN);
    let mut due = Vec::new();
    s.due(0.0, &mut due);
    assert!(due.contains(&HEARTBEAT_DATA::ID));
    let mut s = Scheduler::with_phase(LinkMode::Onboard, 7.0);
    due.clear();
    s.due(1.0, &mut due);
    assert!(
        due.contains(&HEARTBEAT_DATA::ID),
        "phase 7 clamps to 1: due at 1 s"
    );
}

#[test]
fn a_reboot_restores_each_links_own_stream_set() {
    let mut b = crate::mavlink::bridge::Bridge::new(3, crate::mavlink::geo::GeoOrigin::PX4_DEFAULT);
    assert!(b.schedulers[0].set_interval(ATTITUDE_DATA::ID, -1.0, 1.0));
    b.power_cycle();
    // The GCS link goes back to "Normal" (it once came back "Onboard"), the API link to "Onboard".
    assert_eq!(b.schedulers[0].mode(), LinkMode::Normal);
    assert_eq!(
        b.schedulers[0].interval_s(ATTITUDE_DATA::ID),
        Some(1.0 / 15.0)
    );
    assert_eq!(b.schedulers[1].mode(), LinkMode::Onboard);
}
