//! Inputs of the commander: manual sticks, offboard setpoints, the mission executor's
//! navigation target, and the per-step [`Context`].

use super::requests::Refusal;
use super::shaper::xy;
use super::Commander;
use crate::airframe::MAX_ROTORS;
use crate::estimation::EstimatorFail;
use crate::fastmath::FastNorm;
use crate::geofence::{FenceStatus, RallyPoints};
use crate::params::Params;
use crate::sensors::SensorFrame;
use crate::state::VehicleState;
use crate::{Mat3, Real, Vec3};
use nalgebra::ComplexField;

/// Manual control input (MANUAL_CONTROL divided by 1000), PX4 conventions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ManualInput {
    /// Pitch stick, -1..1, forward positive.
    pub x: Real,
    /// Roll stick, -1..1, right positive.
    pub y: Real,
    /// Throttle, 0..1, 0.5 = centre (MANUAL_CONTROL z is 0..1000).
    pub z: Real,
    /// Yaw stick, -1..1, right (nose right) positive.
    pub r: Real,
}

impl ManualInput {
    /// Sticks centred, throttle at mid: hold in Position and Altitude modes.
    pub const CENTERED: ManualInput = ManualInput {
        x: 0.0,
        y: 0.0,
        z: 0.5,
        r: 0.0,
    };

    /// Clamped into range, or `None` if a value is not finite.
    pub fn sanitized(self) -> Option<ManualInput> {
        if !(self.x.is_finite() && self.y.is_finite() && self.z.is_finite() && self.r.is_finite()) {
            return None;
        }
        Some(ManualInput {
            x: self.x.clamp(-1.0, 1.0),
            y: self.y.clamp(-1.0, 1.0),
            z: self.z.clamp(0.0, 1.0),
            r: self.r.clamp(-1.0, 1.0),
        })
    }
}

/// Offboard local setpoint (SET_POSITION_TARGET_LOCAL_NED after the type mask): `None` = ignored.
/// World frame NED; the link rotates BODY_NED velocities by the current yaw before this.
/// Semantics as PX4: position with optional velocity/acceleration feed-forward; velocity with
/// optional acceleration; or acceleration alone. With neither yaw nor yaw rate, the heading is held
/// (the commander fills `yaw_rad` in the [`Guidance`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LocalSetpoint {
    /// Position, NED, m.
    pub pos_ned_m: Option<Vec3>,
    /// Velocity, NED, m/s.
    pub vel_ned_m_s: Option<Vec3>,
    /// Acceleration, NED, m/s^2.
    pub acc_ned_m_s2: Option<Vec3>,
    /// Heading, rad (0 north, positive clockwise seen from above).
    pub yaw_rad: Option<Real>,
    /// Heading rate, rad/s.
    pub yaw_rate_rad_s: Option<Real>,
}

/// Attitude and collective thrust (SET_ATTITUDE_TARGET type mask 7, and the manual modes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeSetpoint {
    /// Desired attitude R_d, FRD body to NED world (orthonormal).
    pub rot_frd_to_ned: Mat3,
    /// Heading rate feed-forward, rad/s (0 if none).
    pub yaw_rate_rad_s: Real,
    /// Collective thrust normalized to the airframe's maximum, 0..1.
    pub thrust: Real,
}

/// Body rates and collective thrust (SET_ATTITUDE_TARGET type mask 128).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RatesSetpoint {
    /// Angular velocity, FRD body axes, rad/s.
    pub rate_frd_rad_s: Vec3,
    /// Collective thrust normalized to the airframe's maximum, 0..1.
    pub thrust: Real,
}

/// A setpoint received for Offboard mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OffboardSetpoint {
    /// Position / velocity / acceleration and heading, NED.
    Local(LocalSetpoint),
    /// Attitude and thrust.
    Attitude(AttitudeSetpoint),
    /// Body rates and thrust.
    Rates(RatesSetpoint),
}

pub(super) use crate::vec3_finite as vec_finite;

pub(super) fn opt_vec_ok(v: &Option<Vec3>) -> bool {
    v.as_ref().is_none_or(vec_finite)
}

pub(super) fn opt_ok(v: Option<Real>) -> bool {
    v.is_none_or(|x| x.is_finite())
}

pub(super) fn thrust_ok(t: Real) -> bool {
    (0.0..=1.0).contains(&t)
}

impl OffboardSetpoint {
    /// Finite values, something to follow (position, velocity or acceleration), thrust in 0..1,
    /// orthonormal attitude (within 1e-3).
    pub fn is_valid(&self) -> bool {
        match self {
            OffboardSetpoint::Local(l) => {
                (l.pos_ned_m.is_some() || l.vel_ned_m_s.is_some() || l.acc_ned_m_s2.is_some())
                    && opt_vec_ok(&l.pos_ned_m)
                    && opt_vec_ok(&l.vel_ned_m_s)
                    && opt_vec_ok(&l.acc_ned_m_s2)
                    && opt_ok(l.yaw_rad)
                    && opt_ok(l.yaw_rate_rad_s)
            }
            OffboardSetpoint::Attitude(a) => {
                let r = &a.rot_frd_to_ned;
                r.iter().all(|c| c.is_finite())
                    && (r.transpose() * r - Mat3::identity()).amax() < 1e-3
                    && r.determinant() > 0.0
                    && a.yaw_rate_rad_s.is_finite()
                    && thrust_ok(a.thrust)
            }
            OffboardSetpoint::Rates(b) => vec_finite(&b.rate_frd_rad_s) && thrust_ok(b.thrust),
        }
    }
}

/// A navigation target from the mission executor (Mission mode).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavTarget {
    /// Target position, NED, m (for `land`, only north and east are used).
    pub pos_ned_m: Vec3,
    /// Heading at the target, rad; `None` keeps the current heading.
    pub yaw_rad: Option<Real>,
    /// Horizontal speed, m/s; `None` = MPC_XY_CRUISE (always capped by MPC_XY_VEL_MAX).
    pub speed_m_s: Option<Real>,
    /// Fly to the horizontal position at the current altitude, then land there (NAV_LAND).
    pub land: bool,
}

/// Facts from sensors and the link the commander needs beyond the state estimate; the board's
/// (or the SITL's) glue fills them in each step (`firmware::vehicle::Vehicle::step`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sensors {
    /// Height of the landing gear above the surface below, m (SITL with ground plane: -z);
    /// `None` = unknown, then the land detector relies on thrust.
    pub alt_above_ground_m: Option<Real>,
    /// Remaining battery, 0..1 (`None` = no battery monitoring).
    pub battery_remaining: Option<Real>,
    /// Time of the last GCS heartbeat, s, same clock as `now_s` (`None` = never seen one).
    pub gcs_heartbeat_s: Option<Real>,
    /// A valid mission is loaded (Mission mode may be entered).
    pub mission_valid: bool,
    /// Measured rotor speeds (ESC telemetry), rad/s, >= 0, motor order (slots at and beyond the
    /// rotor count ignored); `None` = no ESC telemetry. The failure detector compares them with
    /// the commands, and the estimator takes the wrench of these speeds as the produced one.
    pub rotor_speed_rad_s: Option<[Real; MAX_ROTORS]>,
    /// The raw sensor samples of this step (IMU, baro, mag, GPS, rangefinder; `None` = no new
    /// sample): the onboard estimator's input when EKF2_EN = 1 (`docs/estimation.md`).
    pub raw: SensorFrame,
}

/// What the commander needs to know about the vehicle this step.
#[derive(Clone, Copy, Debug)]
pub struct Context<'a> {
    /// Estimated (SITL: true) state.
    pub state: &'a VehicleState,
    /// Current parameters.
    pub params: &'a Params,
    /// The position estimate is usable (GPS/EKF healthy); SITL: true.
    pub position_valid: bool,
    /// Last commanded collective thrust divided by the nominal weight m g (1 = hover); NaN unknown.
    pub thrust_to_weight: Real,
    /// Collective thrust needed to hover as a fraction of the maximum, 0..1 (manual throttle
    /// curve: stick 0.5 = hover).
    pub hover_thrust: Real,
    /// Ground distance, battery, GCS link and mission facts ([`Sensors`]); the commander reads
    /// neither the raw samples (`raw`) nor the ESC speeds, and the vehicle leaves them empty here.
    pub sensors: Sensors,
    /// The geofence verdict this step (`crate::geofence::Geofence::status`: zones, GF_PREDICT,
    /// GF_MAX_*); default: no breach.
    pub geofence: FenceStatus,
    /// Rally points, north-east, m, for the Return destination (borrowed: no per-step copy);
    /// default: none.
    pub rally: &'a RallyPoints,
    /// The estimator's first pre-flight failure (`None` = ready; always `None` with EKF2_EN = 0):
    /// arming is refused with its PX4 text (`docs/estimation.md`).
    pub estimator_fail: Option<EstimatorFail>,
}

/// The rally points of a context without any.
static NO_RALLY_POINTS: RallyPoints = RallyPoints::new();

impl<'a> Context<'a> {
    /// Position valid, ground distance unknown, thrust unknown, hover at half thrust, no battery,
    /// no GCS, no mission.
    pub fn new(state: &'a VehicleState, params: &'a Params) -> Self {
        Self {
            state,
            params,
            position_valid: true,
            thrust_to_weight: Real::NAN,
            hover_thrust: 0.5,
            sensors: Sensors::default(),
            geofence: FenceStatus::default(),
            rally: &NO_RALLY_POINTS,
            estimator_fail: None,
        }
    }
}

impl Commander {
    /// Store an offboard setpoint received at `now_s`. Invalid setpoints are ignored (as PX4
    /// ignores a setpoint with a non-finite value in a used field).
    pub fn set_offboard_setpoint(
        &mut self,
        now_s: Real,
        setpoint: OffboardSetpoint,
    ) -> Result<(), Refusal> {
        if !now_s.is_finite() || !setpoint.is_valid() {
            return Err(Refusal::InvalidSetpoint);
        }
        self.offboard = Some((now_s, setpoint));
        Ok(())
    }

    /// Store manual input received at `now_s` (clamped into range; non-finite refused).
    pub fn set_manual_input(&mut self, now_s: Real, input: ManualInput) -> Result<(), Refusal> {
        let input = input.sanitized().ok_or(Refusal::InvalidSetpoint)?;
        if !now_s.is_finite() {
            return Err(Refusal::InvalidSetpoint);
        }
        self.manual = Some((now_s, input));
        Ok(())
    }

    /// Set the target Mission mode flies to (`None`: hold at the last one). Non-finite refused.
    pub fn set_mission_target(&mut self, target: Option<NavTarget>) -> Result<(), Refusal> {
        if let Some(t) = &target {
            let ok = vec_finite(&t.pos_ned_m)
                && opt_ok(t.yaw_rad)
                && t.speed_m_s.is_none_or(|s| s.is_finite() && s > 0.0);
            if !ok {
                return Err(Refusal::InvalidParameter);
            }
        }
        if target != self.mission_target {
            self.mission_target = target;
            self.mission_dirty = true;
        }
        Ok(())
    }

    /// The current mission target (not a landing) is reached: within NAV_ACC_RAD horizontally and
    /// NAV_MC_ALT_RAD vertically.
    pub fn mission_target_reached(&self, ctx: &Context) -> bool {
        match self.mission_target {
            Some(t) if !t.land => {
                let d = ctx.state.pos_ned_m - t.pos_ned_m;
                xy(&d).fast_norm() <= ctx.params.nav_acc_rad_m()
                    && ComplexField::abs(d.z) <= ctx.params.nav_mc_alt_rad_m()
            }
            _ => false,
        }
    }

    #[cfg_attr(octolink_size, inline(never))]
    pub(super) fn manual_fresh(&self, now_s: Real, p: &Params) -> Option<ManualInput> {
        match self.manual {
            Some((t, m)) if now_s - t <= p.com_rc_loss_t_s() => Some(m),
            _ => None,
        }
    }

    pub(super) fn offboard_fresh(&self, now_s: Real, p: &Params) -> Option<OffboardSetpoint> {
        match self.offboard {
            Some((t, sp)) if now_s - t <= p.com_of_loss_t_s() => Some(sp),
            _ => None,
        }
    }
}
