//! Conversions of the flight software's types (`firmware::vehicle::Vehicle`'s inputs and outputs:
//! requests, setpoints, sensors, events, status, mission items, fences, rally points, parameter
//! values) between the two cores, for [`super::CoreVehicle`]. Field by field and variant by
//! variant with the macros of `convert.rs`; the containers with private fields (mission plan,
//! geofence, rally points, parameters) are rebuilt through their public builders.

use super::convert::{both_ways, enum_both_ways, enum_fields_both_ways};
use super::{ToF32, ToF64};

both_ways!(commander::ManualInput { x, y, z, r });
both_ways!(commander::FollowTarget {
    pos_ned_m,
    vel_ned_m_s
});
both_ways!(commander::LocalSetpoint {
    pos_ned_m,
    vel_ned_m_s,
    acc_ned_m_s2,
    yaw_rad,
    yaw_rate_rad_s
});
both_ways!(commander::AttitudeSetpoint {
    rot_frd_to_ned,
    yaw_rate_rad_s,
    thrust
});
both_ways!(commander::RatesSetpoint {
    rate_frd_rad_s,
    thrust
});
enum_fields_both_ways!(commander::OffboardSetpoint {
    Local(a),
    Attitude(a),
    Rates(a)
});
both_ways!(commander::OrbitRequest {
    radius_m,
    speed_m_s,
    yaw,
    center_ned_m,
    z_ned_m
});
both_ways!(commander::OrbitStatus {
    center_ned_m,
    z_ned_m,
    radius_m,
    speed_m_s,
    yaw,
    initial_yaw_rad,
    approaching
});
enum_both_ways!(commander::OrbitYaw {
    FrontToCenter,
    HoldInitialHeading,
    Uncontrolled,
    FrontTangent,
    RcControlled
});
enum_both_ways!(commander::FlightMode {
    Manual,
    AltCtl,
    PosCtl,
    Stabilized,
    Takeoff,
    Hold,
    Mission,
    Rtl,
    Land,
    Offboard,
    Orbit,
    FollowTarget
});
enum_both_ways!(commander::SystemStatus {
    Standby,
    Active,
    Critical
});
enum_both_ways!(commander::LandedState {
    OnGround,
    InAir,
    Takeoff,
    Landing
});
enum_both_ways!(commander::DisarmReason {
    Command,
    Forced,
    AutoPreflight,
    AutoLanded,
    Failsafe
});
enum_fields_both_ways!(commander::Request {
    Arm { force },
    Disarm { force },
    Takeoff {
        altitude_above_home_m
    },
    Land,
    ReturnToLaunch,
    SetMode(m),
    Reposition {
        pos_ned_m,
        yaw_rad,
        speed_m_s
    },
    SetHome { pos_ned_m },
    SetRoi { roi_ned_m },
    ChangeSpeed { speed_m_s },
    FlightTermination,
    Orbit(o),
});
enum_both_ways!(estimation::EstimatorFail {
    MissingData,
    NoHeadingReference,
    HeadingInvalid,
    HorizontalVelocityUnstable,
    VerticalVelocityUnstable,
    HorizontalPositionUnstable,
    HeightUnstable,
    GpsFixTooLow,
    GpsSatellites,
    GpsHorizontalError,
    GpsVerticalError
});
enum_fields_both_ways!(commander::Refusal {
    AlreadyArmed,
    AlreadyDisarmed,
    ArmNotLanded,
    ArmNotLevel,
    ArmBatteryLow,
    ArmInvalidState,
    ArmNoPosition,
    ArmNoManualControl,
    ArmNoOffboardSetpoint,
    ArmNoMission,
    ArmModePrevents(m),
    ArmOutsideGeofence,
    DisarmNotLanded,
    TakeoffNotArmed,
    NoPosition(m),
    NoManualControl(m),
    NoOffboardSetpoint,
    NoMission,
    NoHome,
    RepositionNotFlying,
    NoPositionEstimate,
    InvalidParameter,
    InvalidSetpoint,
    TerminationNotArmed,
    Terminated,
    OrbitNotFlying,
    ArmEstimator(f),
});
enum_fields_both_ways!(commander::Event {
    ModeChanged { from, to, failsafe },
    Armed { forced },
    Disarmed(r),
    TakeoffDetected,
    TakeoffDone,
    Landed,
    OffboardLost,
    ManualControlLost,
    PositionLost,
    DataLinkLost,
    DataLinkRegained,
    BatteryLow,
    BatteryCritical,
    BatteryEmergency,
    GeofenceBreach,
    HomeSet,
    MotorFailure { rotor },
    AttitudeFailure,
    Terminated,
    GnssFusionStopped,
    GnssFusionStarted,
});
both_ways!(sensors::ImuSample {
    dt_s,
    gyro_frd_rad_s,
    accel_frd_m_s2
});
both_ways!(sensors::BaroSample { alt_m });
both_ways!(sensors::MagSample { field_frd_gauss });
both_ways!(sensors::GpsSample {
    pos_ned_m,
    vel_ned_m_s,
    eph_m,
    epv_m,
    fix_type,
    satellites,
    age_s
});
both_ways!(sensors::RangeSample { dist_m });
both_ways!(sensors::SensorFrame {
    imu,
    baro,
    mag,
    gps,
    range,
    mag_ref_ned_gauss
});
both_ways!(commander::Sensors {
    alt_above_ground_m,
    battery_remaining,
    gcs_heartbeat_s,
    mission_valid,
    rotor_speed_rad_s,
    raw
});
both_ways!(vehicle::VehicleOutput {
    omega_cmd_rad_s,
    commanded,
    allocation,
    reference,
    att_err,
    attitude_desired
});
both_ways!(estimation::Innovations {
    gps_vel_ned_m_s,
    gps_vel_var_ned,
    gps_pos_ned_m,
    gps_pos_var_ned,
    baro_hgt_m,
    baro_hgt_var,
    heading_rad,
    heading_var,
    rng_hgt_m,
    rng_hgt_var
});
both_ways!(estimation::EstimatorStatus {
    test_ratio_vel,
    test_ratio_pos,
    test_ratio_hgt,
    test_ratio_mag,
    test_ratio_rng,
    flags,
    pos_horiz_accuracy_m,
    pos_vert_accuracy_m,
    converged,
    gps_ok,
    baro_ok,
    mag_ok,
    innovations
});
both_ways!(geofence::FenceStatus {
    breached,
    outside_now
});
enum_both_ways!(mission::MissionState {
    NoMission,
    NotStarted,
    Active,
    Paused,
    Complete
});
enum_fields_both_ways!(mission::MissionEvent {
    Current(s),
    Reached(s),
    Finished,
    CameraTrigger(n)
});
enum_fields_both_ways!(mission::ItemError {
    Error,
    UnsupportedFrame,
    Unsupported,
    NoSpace,
    InvalidParam(i),
    InvalidSequence,
    Cancelled
});
enum_fields_both_ways!(mission::Altitude { Ned(z), AboveHome(z) });
enum_fields_both_ways!(mission::SpeedChange {
    Set(v),
    Default,
    Unchanged
});
enum_fields_both_ways!(mission::CameraCommand {
    TriggerDistance { dist_m, now },
    StartCapture { interval_s, count },
    StopCapture
});
enum_fields_both_ways!(mission::MissionItem {
    Waypoint {
        ne_m,
        alt,
        hold_s,
        accept_radius_m,
        yaw_rad
    },
    Takeoff { ne_m, alt, yaw_rad },
    Land { ne_m, yaw_rad },
    LoiterTime { ne_m, alt, time_s },
    Delay { time_s },
    LoiterUnlimited { ne_m, alt, yaw_rad },
    LoiterToAlt { ne_m, alt },
    ConditionDelay { time_s },
    LandStart,
    SetHome { pos },
    Roi { pos },
    Camera(c),
    ReturnToLaunch,
    ChangeSpeed(c),
    Payload { command },
    Jump { target, repeat },
});
enum_both_ways!(geofence::FenceError {
    NoSpace,
    TooFewVertices,
    VertexCountMismatch,
    OpenPolygon,
    SelfIntersecting,
    InvalidRadius,
    InvalidPosition,
    Unsupported
});
enum_both_ways!(geofence::RallyError {
    NoSpace,
    InvalidPosition
});
enum_both_ways!(params::ParamType { F32, I32 });
enum_both_ways!(params::ParamError {
    UnknownName,
    WrongType,
    OutOfRange,
    NotFinite,
    NotInteger,
    RefusedInFlight
});

/// The wire value is the same in both cores (an `f32` or an `i32`): no rounding either way.
impl ToF32 for firmware::params::ParamValue {
    type Out = firmware_f32::params::ParamValue;
    fn to_f32(&self) -> Self::Out {
        match *self {
            Self::F32(x) => Self::Out::F32(x),
            Self::I32(x) => Self::Out::I32(x),
        }
    }
}

impl ToF64 for firmware_f32::params::ParamValue {
    type Out = firmware::params::ParamValue;
    fn to_f64(&self) -> Self::Out {
        match *self {
            Self::F32(x) => Self::Out::F32(x),
            Self::I32(x) => Self::Out::I32(x),
        }
    }
}

/// The f32 core's parameters as the f64 core's, exact (each is a 32-bit wire value in both,
/// docs/scalar.md). The table is the same, so every value the f32 core holds is accepted again.
pub fn params_to_f64(p: &firmware_f32::params::Params) -> firmware::params::Params {
    let mut out = firmware::params::Params::new();
    for i in 0..firmware::params::Params::count() {
        if let Some(v) = p.value(i) {
            // Cannot fail: the same table accepted this value in the f32 core.
            let _ = out.set_value(i, v.to_f64());
        }
    }
    out
}

/// The f64 core's parameters as the f32 core's, exact (see [`params_to_f64`]).
pub fn params_to_f32(p: &firmware::params::Params) -> firmware_f32::params::Params {
    let mut out = firmware_f32::params::Params::new();
    for i in 0..firmware::params::Params::count() {
        if let Some(v) = p.value(i) {
            // Cannot fail: the same table accepted this value in the f64 core.
            let _ = out.set_value(i, v.to_f32());
        }
    }
    out
}

/// The plan in the f32 core: the same items (rounded) and autocontinue flags. The two plans
/// have the same capacity, so `push` cannot run out of room.
pub fn plan_to_f32(
    p: &firmware::mission::MissionPlan,
) -> Result<firmware_f32::mission::MissionPlan, firmware::mission::ItemError> {
    let mut out = firmware_f32::mission::MissionPlan::new();
    for seq in 0..p.len() {
        if let Some(item) = p.get(seq) {
            out.push(item.to_f32(), p.autocontinue(seq))
                .map_err(|e| e.to_f64())?;
        }
    }
    Ok(out)
}

/// The rally points in the f32 core (rounded), with the same opaque id.
pub fn rally_to_f32(
    r: &firmware::geofence::RallyPoints,
) -> Result<firmware_f32::geofence::RallyPoints, firmware::geofence::RallyError> {
    let mut out = firmware_f32::geofence::RallyPoints::new();
    for p in r.points_ne_m() {
        out.push([p.x as f32, p.y as f32]).map_err(|e| e.to_f64())?;
    }
    Ok(out.with_opaque_id(r.opaque_id()))
}

/// The fence in the f32 core: its zones handed again to the f32 builder as the fence items the
/// link received (polygon vertices with their count, circles with their radius, the return
/// point), rounded; the builder checks them again (a polygon only just simple in f64 may be
/// refused after rounding).
pub fn fence_to_f32(
    f: &firmware::geofence::Geofence,
) -> Result<firmware_f32::geofence::Geofence, firmware::geofence::FenceError> {
    use firmware::geofence::{cmd, Shape};
    use firmware_f32::geofence::FenceItem;
    let mut b = firmware_f32::geofence::GeofenceBuilder::new();
    for z in f.zones() {
        match z.shape {
            Shape::Polygon { .. } => {
                let v = f.vertices(z);
                let command = if z.inclusion {
                    cmd::POLYGON_INCLUSION
                } else {
                    cmd::POLYGON_EXCLUSION
                };
                for p in v {
                    b.push(&FenceItem {
                        command,
                        param1: v.len() as f32,
                        ne_m: [p.x as f32, p.y as f32],
                    })
                    .map_err(|e| e.to_f64())?;
                }
            }
            Shape::Circle(c) => b
                .push(&FenceItem {
                    command: if z.inclusion {
                        cmd::CIRCLE_INCLUSION
                    } else {
                        cmd::CIRCLE_EXCLUSION
                    },
                    param1: c.radius_m as f32,
                    ne_m: [c.center_ne_m.x as f32, c.center_ne_m.y as f32],
                })
                .map_err(|e| e.to_f64())?,
        }
    }
    if let Some(p) = f.return_point_ne_m() {
        b.push(&FenceItem {
            command: cmd::RETURN_POINT,
            param1: 0.0,
            ne_m: [p.x as f32, p.y as f32],
        })
        .map_err(|e| e.to_f64())?;
    }
    b.finish(f.opaque_id()).map_err(|e| e.to_f64())
}
