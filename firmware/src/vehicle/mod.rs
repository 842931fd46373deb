//! The flight software as one object: commander -> reference -> control stack -> allocation.
//!
//! The control stack is [`ControlStack`]: the controller OCT_CTRL selects (geometric by default,
//! seed Ex. 5; hierarchical or passivity-based RPY, seed Ex. 2) and, with OCT_EST_EN, the momentum
//! estimator (seed Ex. 4) of order OCT_EST_ORDER and pole OCT_EST_POLE, fed back with
//! OCT_EST_COMP. The failure detector (`commander::failure_detector`) watches the rotors and the
//! attitude; a failed rotor leaves the allocation (CA_FAILURE_MODE), a critical attitude failure
//! terminates the flight (CBRK_FLIGHTTERM). Decisions: `docs/control.md` (controller and
//! estimator in flight) and `docs/failure-detection.md`.
//!
//! Files: this one (the object, its accessors and requests), `step` (one control step),
//! `config` (parameters -> control stack), `failures` (failure detector -> actions), `probe`
//! (stage markers for profiling a step on a board), `init` (the `const` empty vehicle and the
//! in-place `configure` / `reboot`, so that a board can keep it in a `static`).
//!
//! `Vehicle::step(now, state, sensors)` is what a flight controller's main loop calls at its control
//! rate. The caller (SITL or a real board's glue) passes time, the state estimate and a few sensor
//! facts; the vehicle returns rotor speed commands. Requests (arm, takeoff, modes), offboard
//! setpoints, manual input and parameter changes arrive through the methods below; nothing here
//! knows MAVLink.

use crate::airframe::{Airframe, MAX_ROTORS};
use crate::allocation::{all_rotors_mask, Allocation, Allocator};
/// The sensor facts of a step: the commander's [`Sensors`] (`Context::sensors`), re-exported here
/// for the board's glue.
pub use crate::commander::Sensors;
use crate::commander::{
    Commander, Context, Event, FailureDetector, ManualInput, OffboardSetpoint, Refusal, Request,
};
use crate::control::{ControlStack, ControllerParams};
#[cfg(feature = "ekf")]
use crate::estimation::Estimation;
use crate::geofence::{FenceStatus, RallyPoints};
use crate::params::{ParamError, ParamType, ParamValue, Params};
use crate::state::{VehicleState, Wrench};
use crate::trajectory::FlatOutput;
use crate::{Mat3, Real, Vec3, GRAVITY_M_S2};

mod config;
mod failures;
mod init;
mod parts;
pub mod probe;
mod step;

pub use config::COMP_RAMP_S;
pub use failures::{
    degraded_tilt_max_rad, heading_limited, DEGRADED_THRUST_SHARE, DEGRADED_YAW_ERROR_MAX_RAD,
};

/// Rotor speed while armed on the ground, as a fraction of w_max (PX4's idle spin, ~15 %).
pub const IDLE_SPEED_FRACTION: Real = 0.15;

/// The nominal model the flight software knows (the true one lives in the simulator).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleModel {
    /// Rotor geometry and coefficients (for allocation).
    pub airframe: Airframe,
    /// Nominal mass, kg, > 0.
    pub mass_kg: Real,
    /// Nominal inertia, FRD, kg m^2.
    pub inertia_frd_kgm2: Mat3,
}

/// What one step decided.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleOutput {
    /// Rotor speed commands, rad/s, motor order; 0 when disarmed.
    pub omega_cmd_rad_s: [Real; MAX_ROTORS],
    /// Wrench the controller asked for (u_T N, tau N m FRD).
    pub commanded: Wrench,
    /// Allocation result (the wrench the commanded speeds really give, saturation).
    pub allocation: Allocation,
    /// Reference tracked this step (position modes), for logging.
    pub reference: Option<FlatOutput>,
    /// Attitude error ||e_R|| of this step (0 when not flying).
    pub att_err: Real,
    /// Desired attitude (FRD -> NED) and body rate (FRD, rad/s) of this step, for the logs:
    /// the geometric controller's R_d, w_d in position modes, the setpoint in attitude modes;
    /// rate mode gives (`None`, rate); `None` when idle or with an RPY controller.
    pub attitude_desired: (Option<Mat3>, Option<Vec3>),
}

/// Commander, controller and allocator with their parameters.
///
/// Zero bits are a valid `Vehicle` (an unconfigured one: no rotors, every parameter 0, so every
/// step commands 0 rad/s until [`Self::configure`]): no member holds a reference, a `NonZero` or
/// an enum whose discriminants exclude 0. A board may therefore keep it in a zero-initialised
/// `static` (`.bss`, no flash image; docs/embedded.md "Putting the core on a board"). Keep it so
/// (`firmware/tests/vehicle_static.rs` steps and configures a zeroed vehicle).
#[derive(Clone, Debug)]
pub struct Vehicle {
    model: VehicleModel,
    params: Params,
    commander: Commander,
    /// The mission executor (feature `mission`), kept across reboots.
    #[cfg(feature = "mission")]
    mission: crate::mission::Mission,
    /// The geofence (`crate::geofence`, feature `geofence`), kept across reboots as PX4's dataman.
    #[cfg(feature = "geofence")]
    geofence: crate::geofence::Geofence,
    /// The rally points, kept across reboots.
    rally: RallyPoints,
    /// The mission's first item outside the fence, cached (features `mission` and `geofence`).
    #[cfg(all(feature = "mission", feature = "geofence"))]
    feasibility: parts::FenceFeasibility,
    allocator: Allocator,
    control: ControlStack<VEHICLE_MAX_ESTIMATOR_ORDER>,
    last_thrust_n: Real,
    /// Last commanded collective thrust (the controller's, before allocation), N: what the land
    /// detector compares with the weight, as PX4's reads the thrust setpoint
    /// (`actuator_controls` throttle), not the allocator's output.
    last_thrust_cmd_n: Real,
    /// Failure detector (its latched motor failures are the unhealthy rotors).
    detector: FailureDetector,
    /// Rotor commands of the last step, rad/s (what the next measurement answers).
    last_omega_cmd_rad_s: [Real; MAX_ROTORS],
    /// Time of the last step, s.
    last_step_s: Option<Real>,
    /// Control period measured between the last two steps, s (the estimator's T_s).
    dt_s: Real,
    /// The onboard state estimator (EKF2_EN, feature `ekf`) and the estimate the vehicle flies on.
    #[cfg(feature = "ekf")]
    estimation: Estimation,
}

/// Largest estimator order the flight vehicle reserves room for (the headless runner's stack holds
/// up to `MAX_ORDER` = 150, about 7 kB in f64, which a flight controller's stack should not carry).
pub const VEHICLE_MAX_ESTIMATOR_ORDER: usize = 8;

impl Vehicle {
    /// The estimated external wrench (seed eq. 38), `None` while the estimator is off
    /// (OCT_EST_EN = 0). Force N NED, torque N m generalized (conjugate to ZYX angles).
    pub fn wrench_estimate(&self) -> Option<crate::control::WrenchEstimate> {
        self.control
            .has_estimator()
            .then(|| self.control.estimate())
    }

    /// Mass implied by the estimate, kg (seed eq. 39-41: m + f_z / g); `None` while the
    /// estimator is off.
    pub fn estimated_mass_kg(&self) -> Option<Real> {
        self.control.estimated_mass_kg()
    }

    /// Rotors the flight software believes healthy: bit i = rotor i (motor order, 0-based); a
    /// rotor the failure detector declared failed stays out until [`Self::reboot`].
    pub fn healthy_rotor_mask(&self) -> u16 {
        all_rotors_mask(self.model.airframe.rotor_count()) & !self.detector.failed_motor_mask()
    }

    /// The allocator (its healthy-rotor mask and the axes it still commands).
    pub fn allocator(&self) -> &Allocator {
        &self.allocator
    }

    /// The control stack (controller kind, estimator configuration, compensation share).
    pub fn control(&self) -> &ControlStack<VEHICLE_MAX_ESTIMATOR_ORDER> {
        &self.control
    }

    /// Flight termination latched (motors off until [`Self::reboot`]).
    pub fn is_terminated(&self) -> bool {
        self.commander.is_terminated()
    }

    /// The controller's parameters from `p`; with rotors out of `healthy_rotor_mask` the tilt is
    /// limited further by the thrust the healthy rotors have left
    /// ([`failures::degraded_tilt_max_rad`]).
    pub(super) fn controller_params(
        model: &VehicleModel,
        p: &Params,
        healthy_rotor_mask: u16,
    ) -> ControllerParams {
        let mut max_tilt_rad = p.mpc_tiltmax_air_rad();
        if healthy_rotor_mask != crate::allocation::all_rotors_mask(model.airframe.rotor_count()) {
            max_tilt_rad = crate::fastmath::min(
                max_tilt_rad,
                failures::degraded_tilt_max_rad(model, healthy_rotor_mask),
            );
        }
        ControllerParams {
            mass_kg: model.mass_kg,
            inertia_frd_kgm2: model.inertia_frd_kgm2,
            kp: p.oct_kp(),
            kv: p.oct_kv(),
            kr: p.oct_kr(),
            kw: p.oct_kw(),
            max_tilt_rad: Some(max_tilt_rad),
        }
    }

    /// The nominal model.
    pub fn model(&self) -> &VehicleModel {
        &self.model
    }

    /// Current parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Set a parameter; it takes effect at the next step. Unchanged on error; OCT_CTRL and
    /// EKF2_EN are refused in the air ([`ParamError::RefusedInFlight`]: only landed or disarmed).
    pub fn set_param(
        &mut self,
        name: &str,
        value: Real,
        ty: ParamType,
    ) -> Result<Real, ParamError> {
        let mut p = self.params;
        let v = p.set(name, value, ty)?;
        self.apply_params(p)?;
        Ok(v)
    }

    /// Set a parameter from its exact wire value (the link's path); see [`Self::set_param`].
    pub fn set_param_value(
        &mut self,
        name: &str,
        value: ParamValue,
    ) -> Result<ParamValue, ParamError> {
        let mut p = self.params;
        let i = Params::index_of(name).ok_or(ParamError::UnknownName)?;
        let v = p.set_value(i, value)?;
        self.apply_params(p)?;
        Ok(v)
    }

    /// Take `p` as the new parameters (refusing an OCT_CTRL or EKF2_EN change in the air).
    fn apply_params(&mut self, p: Params) -> Result<(), ParamError> {
        let reboot_param = p.oct_ctrl() != self.params.oct_ctrl() || self.ekf_en_changes(&p);
        if reboot_param && self.in_air() {
            return Err(ParamError::RefusedInFlight);
        }
        self.params = p;
        self.control.set_params(Self::controller_params(
            &self.model,
            &self.params,
            self.allocator.mask(),
        ));
        self.control.set_kind(config::controller_kind(&self.params));
        self.sync_estimator();
        Ok(())
    }

    /// Armed and not landed.
    fn in_air(&self) -> bool {
        self.commander.armed() && !self.commander.landed()
    }

    /// The commander (mode, armed state, landed state, home).
    pub fn commander(&self) -> &Commander {
        &self.commander
    }

    /// The rally points (north-east, m, local frame).
    pub fn rally(&self) -> &RallyPoints {
        &self.rally
    }

    /// Replace the rally points; the next Return start uses them.
    pub fn set_rally(&mut self, rally: RallyPoints) {
        self.rally = rally;
    }

    /// Next commander event (for STATUSTEXT), oldest first.
    pub fn pop_event(&mut self) -> Option<Event> {
        self.commander.pop_event()
    }

    /// Last produced collective thrust as a fraction of the maximum, 0..1.
    pub fn last_thrust_fraction(&self) -> Real {
        (self.last_thrust_n / self.model.airframe.max_thrust_n()).clamp(0.0, 1.0)
    }

    /// Collective thrust to hover as a fraction of the maximum.
    pub fn hover_thrust_fraction(&self) -> Real {
        Self::hover_fraction(&self.model)
    }

    fn hover_fraction(model: &VehicleModel) -> Real {
        (model.mass_kg * GRAVITY_M_S2 / model.airframe.max_thrust_n()).clamp(0.0, 1.0)
    }

    /// A request (arm, takeoff, land, mode change, ...); a refusal changes nothing.
    pub fn request(
        &mut self,
        now_s: Real,
        req: Request,
        state: &VehicleState,
        sensors: &Sensors,
    ) -> Result<(), Refusal> {
        let mission_valid = self.mission_valid();
        let flown = self.flown_state(state);
        let state = &flown;
        let ctx = context(
            &self.params,
            &self.model,
            self.last_thrust_cmd_n,
            state,
            sensors,
            mission_valid,
            #[cfg(feature = "ekf")]
            &self.estimation,
            self.geofence_status(state),
            &self.rally,
        );
        self.commander.request(now_s, req, &ctx)
    }

    /// An offboard setpoint (kept even outside Offboard, as PX4 does, to allow the switch).
    pub fn set_offboard_setpoint(
        &mut self,
        now_s: Real,
        sp: OffboardSetpoint,
    ) -> Result<(), Refusal> {
        self.commander.set_offboard_setpoint(now_s, sp)
    }

    /// A Follow Me target report (FOLLOW_TARGET), see [`Commander::set_follow_target`].
    pub fn set_follow_target(
        &mut self,
        now_s: Real,
        t: crate::commander::FollowTarget,
    ) -> Result<(), Refusal> {
        self.commander.set_follow_target(now_s, t)
    }

    /// Manual sticks (POSCTL, ALTCTL, STABILIZED).
    pub fn set_manual_input(&mut self, now_s: Real, input: ManualInput) -> Result<(), Refusal> {
        self.commander.set_manual_input(now_s, input)
    }
}

/// The commander's context of this step (its `sensors.raw` and `sensors.rotor_speed_rad_s`
/// empty), built in one piece: every field written once (no
/// default context overwritten field by field, which on a board costs a clear and copies of
/// its ~300 bytes each step). The caller's fields are passed one by one so that it borrows only
/// the vehicle fields read here.
/// `estimation` (feature `ekf`) is passed whole and read here: its facts computed by the callers
/// put the pre-flight checks at each call site (~1.1 kB more flash at opt-level 3, measured).
/// Without the EKF the position is valid and there is no pre-flight failure (as EKF2_EN = 0).
#[allow(clippy::too_many_arguments)]
#[cfg_attr(octolink_size, inline(never))]
pub(super) fn context<'a>(
    params: &'a Params,
    model: &VehicleModel,
    last_thrust_cmd_n: Real,
    state: &'a VehicleState,
    sensors: &Sensors,
    mission_valid: bool,
    #[cfg(feature = "ekf")] estimation: &Estimation,
    geofence: FenceStatus,
    rally: &'a RallyPoints,
) -> Context<'a> {
    #[cfg(feature = "ekf")]
    let (position_valid, estimator_fail) =
        (estimation.position_valid(), estimation.preflight_fail());
    #[cfg(not(feature = "ekf"))]
    let (position_valid, estimator_fail) = (true, None);
    Context {
        state,
        params,
        position_valid,
        thrust_to_weight: last_thrust_cmd_n / (model.mass_kg * GRAVITY_M_S2),
        hover_thrust: Vehicle::hover_fraction(model),
        // The raw samples and the ESC speeds are the estimators' and the failure detector's
        // inputs, not the commander's: left empty here (copying their 176 bytes cost a `memcpy`
        // call per step on the board).
        sensors: Sensors {
            alt_above_ground_m: sensors.alt_above_ground_m,
            battery_remaining: sensors.battery_remaining,
            gcs_heartbeat_s: sensors.gcs_heartbeat_s,
            mission_valid: sensors.mission_valid | mission_valid,
            rotor_speed_rad_s: None,
            raw: crate::sensors::SensorFrame::default(),
        },
        geofence,
        rally,
        estimator_fail,
    }
}
