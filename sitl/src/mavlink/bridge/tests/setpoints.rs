//! Offboard setpoint conversion (frames, type masks, NaN) and MANUAL_CONTROL.

use super::Rig;
use crate::mavlink::bridge::setpoints::{attitude_setpoint, global_setpoint, local_setpoint};
use crate::mavlink::geo::GeoOrigin;
use crate::mavlink::wire::InMsg;
use ::mavlink::dialects::common::{
    AttitudeTargetTypemask, MavFrame, MavMessage, PositionTargetTypemask, MANUAL_CONTROL_DATA,
    SET_ATTITUDE_TARGET_DATA, SET_POSITION_TARGET_GLOBAL_INT_DATA,
    SET_POSITION_TARGET_LOCAL_NED_DATA,
};
use firmware::commander::OffboardSetpoint;
use firmware::state::VehicleState;
use firmware::Vec3;

/// Type mask using position only (velocity, acceleration, yaw rate ignored; yaw used).
const POS_ONLY: u16 = 0b111_111_000 | 2048;

fn local(
    frame: MavFrame,
    mask: u16,
    xyz: [f32; 3],
    yaw: f32,
) -> SET_POSITION_TARGET_LOCAL_NED_DATA {
    SET_POSITION_TARGET_LOCAL_NED_DATA {
        x: xyz[0],
        y: xyz[1],
        z: xyz[2],
        yaw,
        coordinate_frame: frame,
        type_mask: PositionTargetTypemask::from_bits_truncate(mask),
        ..Default::default()
    }
}

fn pos_of(sp: Option<OffboardSetpoint>) -> (Option<Vec3>, Option<f64>) {
    match sp {
        Some(OffboardSetpoint::Local(l)) => (l.pos_ned_m, l.yaw_rad),
        other => panic!("{other:?}"),
    }
}

#[test]
fn local_ned_and_body_offset_frames() {
    // Vehicle at (1, 2, -3) facing east.
    let mut st = VehicleState::at_rest(Vec3::new(1.0, 2.0, -3.0));
    st.rot_frd_to_ned = firmware::so3::rot_from_euler_zyx(0.0, 0.0, std::f64::consts::FRAC_PI_2);
    let s = local(
        MavFrame::MAV_FRAME_LOCAL_NED,
        POS_ONLY,
        [5.0, 0.0, -2.0],
        0.5,
    );
    let (p, yaw) = pos_of(local_setpoint(&s, &st));
    assert_eq!(p, Some(Vec3::new(5.0, 0.0, -2.0)));
    assert_eq!(yaw, Some(0.5));
    // BODY_OFFSET_NED: 1 m "forward" of an east-facing vehicle is 1 m east of it.
    let s = local(
        MavFrame::MAV_FRAME_BODY_OFFSET_NED,
        POS_ONLY,
        [1.0, 0.0, 0.0],
        0.0,
    );
    let p = pos_of(local_setpoint(&s, &st)).0.unwrap();
    assert!((p - Vec3::new(1.0, 3.0, -3.0)).norm() < 1e-9, "{p}");
    // Unsupported frame, NaN in a used field, nothing used: ignored.
    let s = local(
        MavFrame::MAV_FRAME_LOCAL_ENU,
        POS_ONLY,
        [1.0, 0.0, 0.0],
        0.0,
    );
    assert_eq!(local_setpoint(&s, &st), None);
    let s = local(
        MavFrame::MAV_FRAME_LOCAL_NED,
        POS_ONLY,
        [f32::NAN, 0.0, 0.0],
        0.0,
    );
    assert_eq!(local_setpoint(&s, &st), None);
    let s = local(
        MavFrame::MAV_FRAME_LOCAL_NED,
        POS_ONLY,
        [1.0, 0.0, 0.0],
        f32::NAN,
    );
    assert_eq!(local_setpoint(&s, &st), None);
    let s = local(
        MavFrame::MAV_FRAME_LOCAL_NED,
        0b111_111_111 | 3072,
        [1.0; 3],
        0.0,
    );
    assert_eq!(local_setpoint(&s, &st), None);
    // NaN in an ignored field is fine.
    let s = local(
        MavFrame::MAV_FRAME_LOCAL_NED,
        POS_ONLY | 1024,
        [1.0; 3],
        f32::NAN,
    );
    assert_eq!(pos_of(local_setpoint(&s, &st)).1, None);
}

#[test]
fn global_int_altitudes_are_amsl_or_above_home() {
    let o = GeoOrigin::PX4_DEFAULT;
    let lat = (o.lat_deg * 1e7).round() as i32 + 899; // ~10 m north
    let lon = (o.lon_deg * 1e7).round() as i32;
    let s = |frame, alt| SET_POSITION_TARGET_GLOBAL_INT_DATA {
        lat_int: lat,
        lon_int: lon,
        alt,
        coordinate_frame: frame,
        type_mask: PositionTargetTypemask::from_bits_truncate(POS_ONLY | 1024),
        ..Default::default()
    };
    // Home 1 m below the origin (z = +1): 10 m above home is z = -9.
    let p = pos_of(global_setpoint(
        &s(MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 10.0),
        &o,
        1.0,
    ))
    .0
    .unwrap();
    assert!(
        (p.x - 10.0).abs() < 0.05 && p.y.abs() < 0.05 && (p.z + 9.0).abs() < 1e-9,
        "{p}"
    );
    let p = pos_of(global_setpoint(
        &s(MavFrame::MAV_FRAME_GLOBAL_INT, 498.0),
        &o,
        1.0,
    ))
    .0
    .unwrap();
    assert!((p.z + 10.0).abs() < 1e-9, "{p}");
    assert_eq!(
        global_setpoint(&s(MavFrame::MAV_FRAME_LOCAL_NED, 1.0), &o, 0.0),
        None
    );
}

#[test]
fn attitude_target_needs_thrust_and_a_unit_quaternion() {
    let s = |q: [f32; 4], thrust: f32, mask: u8| SET_ATTITUDE_TARGET_DATA {
        q,
        thrust,
        type_mask: AttitudeTargetTypemask::from_bits_truncate(mask),
        ..Default::default()
    };
    match attitude_setpoint(&s([1.0, 0.0, 0.0, 0.0], 0.6, 7)) {
        Some(OffboardSetpoint::Attitude(a)) => {
            assert_eq!(a.thrust, 0.6f32 as f64);
            assert!((a.rot_frd_to_ned - firmware::Mat3::identity()).amax() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(attitude_setpoint(&s([2.0, 0.0, 0.0, 0.0], 0.6, 7)), None);
    assert_eq!(attitude_setpoint(&s([1.0, 0.0, 0.0, 0.0], 1.5, 7)), None);
    assert_eq!(
        attitude_setpoint(&s([1.0, 0.0, 0.0, 0.0], f32::NAN, 7)),
        None
    );
    // Attitude ignored: body rates.
    assert!(matches!(
        attitude_setpoint(&s([f32::NAN; 4], 0.5, 128)),
        Some(OffboardSetpoint::Rates(_))
    ));
}

#[test]
fn setpoints_the_vehicle_refuses_are_counted() {
    let mut r = Rig::new();
    let bad = local(MavFrame::MAV_FRAME_LOCAL_ENU, POS_ONLY, [1.0; 3], 0.0);
    r.send(InMsg::Msg(MavMessage::SET_POSITION_TARGET_LOCAL_NED(bad)));
    assert_eq!(r.bridge.setpoints_ignored, 1);
    // MANUAL_CONTROL for another system is not ours to count.
    r.send(InMsg::Msg(MavMessage::MANUAL_CONTROL(
        MANUAL_CONTROL_DATA {
            target: 9,
            ..Default::default()
        },
    )));
    assert_eq!(r.bridge.setpoints_ignored, 1);
}
