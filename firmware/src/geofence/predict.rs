//! GF_PREDICT: the point PX4 tests instead of the position (`GeofenceBreachAvoidance`): ahead
//! along the horizontal velocity by the multicopter's braking distance plus one fence-check
//! interval of travel, so the breach triggers while the vehicle can still stop at the boundary.
//! No heap.

use super::Vec2;
use crate::fastmath::FastNorm;
use crate::params::Params;
use crate::Real;

/// PX4 navigator's geofence check period (GEOFENCE_CHECK_INTERVAL_US), s.
pub const GEOFENCE_CHECK_INTERVAL_S: Real = 0.2;

/// Distance to stop from horizontal speed `speed_m_s` (>= 0) decelerating at MPC_ACC_HOR, plus
/// one check interval at that speed, m: v^2 / (2 a) + v T. (PX4 uses a jerk-limited profile
/// with MPC_JERK_AUTO, which Octolink's shaper does not have: pure acceleration limit.)
pub fn braking_distance_m(params: &Params, speed_m_s: Real) -> Real {
    let v = if speed_m_s.is_finite() {
        speed_m_s.abs()
    } else {
        0.0
    };
    let a = crate::fastmath::max(params.mpc_acc_hor_m_s2(), 0.1);
    v * v / (2.0 * a) + v * GEOFENCE_CHECK_INTERVAL_S
}

/// The test point: `pos_ne_m` moved along `vel_ne_m_s` by [`braking_distance_m`] (north-east,
/// m, m/s). At rest (or a non-finite velocity) it is the position.
pub fn test_point_ne_m(params: &Params, pos_ne_m: &Vec2, vel_ne_m_s: &Vec2) -> Vec2 {
    let v = vel_ne_m_s.fast_norm();
    if !v.is_finite() || v < 1e-3 {
        return *pos_ne_m;
    }
    pos_ne_m + vel_ne_m_s * (braking_distance_m(params, v) / v)
}
