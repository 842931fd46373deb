//! Shared helpers of the firmware's integration tests: the control period, the synthetic vehicle
//! that follows the reference perfectly ([`follow_track`]: state = reference, ground plane at
//! z = 0), parameter sets, and the two harnesses built on them ([`commander_sim::Sim`], a
//! commander alone; [`mission_sim::Sim`], a commander flown by the mission executor), and the
//! allocation tests' airframes and invariants ([`allocation`]). Each test crate uses a part of
//! this module.
#![allow(dead_code)]

pub mod allocation;
pub mod commander_sim;
pub mod flight;
#[cfg(feature = "mission")]
pub mod mission_sim;
pub mod sensor_sim;

use firmware::params::{ParamId, Params};
use firmware::so3;
use firmware::state::VehicleState;
use firmware::trajectory::FlatOutput;
use firmware::{Real, Vec3, GRAVITY_M_S2};

/// Control period of the synthetic loop, s (50 Hz).
pub const DT: Real = 0.02;

/// Perfect tracking of a `Track` reference with a ground plane at z = 0 (NED): the state becomes
/// the reference (level, at the reference's yaw). Returns the thrust / weight the vehicle needed;
/// a reference below ground is carried by the ground (z = 0, at rest, thrust 0.2).
pub fn follow_track(s: &mut VehicleState, f: &FlatOutput) -> Real {
    s.pos_ned_m = f.pos_ned_m;
    s.vel_ned_m_s = f.vel_ned_m_s;
    s.rot_frd_to_ned = so3::rot_from_euler_zyx(0.0, 0.0, f.yaw_rad);
    if s.pos_ned_m.z >= 0.0 {
        s.pos_ned_m.z = 0.0;
        s.vel_ned_m_s = Vec3::zeros();
        0.2
    } else {
        1.0 - f.acc_ned_m_s2.z / GRAVITY_M_S2
    }
}

/// Default parameters with `pairs` set.
pub fn params_with(pairs: &[(ParamId, Real)]) -> Params {
    let mut p = Params::new();
    for (id, v) in pairs {
        p.set_id(*id, *v).unwrap();
    }
    p
}
