//! ORBIT_EXECUTION_STATUS: the orbit being flown (PX4's `FlightTaskOrbit::sendTelemetry`), sent
//! only in Orbit mode. Radius signed (+ clockwise), centre lat/lon 1e-7 deg, altitude AMSL, m,
//! frame MAV_FRAME_GLOBAL as PX4. May use the snapshot and `firmware`.

use crate::mavlink::context::Snapshot;
use ::mavlink::dialects::common::{MavFrame, MavMessage, ORBIT_EXECUTION_STATUS_DATA};

/// The message, or `None` outside Orbit mode.
pub fn orbit_execution_status(s: &Snapshot) -> Option<MavMessage> {
    let o = s.vehicle.commander().orbit_status()?;
    let (lat, lon, alt) = s
        .origin
        .to_geodetic(o.center_ned_m.x, o.center_ned_m.y, o.z_ned_m);
    Some(MavMessage::ORBIT_EXECUTION_STATUS(
        ORBIT_EXECUTION_STATUS_DATA {
            time_usec: (s.now_s * 1e6) as u64,
            radius: (o.radius_m * o.speed_m_s.signum()) as f32,
            frame: MavFrame::MAV_FRAME_GLOBAL,
            x: (lat * 1e7).round() as i32,
            y: (lon * 1e7).round() as i32,
            z: alt as f32,
        },
    ))
}
