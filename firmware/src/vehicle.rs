//! The flight software as one object: commander -> reference -> control stack -> allocation.
//!
//! The control stack is [`ControlStack`] with the SITL's default configuration: the geometric
//! controller (seed Ex. 5), no estimator (the OCT_EST_* parameters come back with a later issue).
//!
//! `Vehicle::step(now, state, sensors)` is what a flight controller's main loop calls at its control
//! rate. The caller (SITL or a real board's glue) passes time, the state estimate and a few sensor
//! facts; the vehicle returns rotor speed commands. Requests (arm, takeoff, modes), offboard
//! setpoints, manual input and parameter changes arrive through the methods below; nothing here
//! knows MAVLink.

use crate::airframe::{Airframe, MAX_ROTORS};
use crate::allocation::{Allocation, Allocator};
/// The sensor facts of a step: the commander's [`Sensors`] (`Context::sensors`), re-exported here
/// for the board's glue.
pub use crate::commander::Sensors;
use crate::commander::{
    AttitudeSetpoint, Commander, Context, Event, Guidance, ManualInput, OffboardSetpoint, Refusal,
    Request,
};
use crate::control::{ControlStack, ControllerKind, ControllerParams};
use crate::mission::Mission;
use crate::params::{ParamError, ParamType, Params};
use crate::state::{VehicleState, Wrench};
use crate::trajectory::FlatOutput;
use crate::{Mat3, Real, Vec3, GRAVITY_M_S2};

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
}

/// Commander, controller and allocator with their parameters.
#[derive(Clone, Debug)]
pub struct Vehicle {
    model: VehicleModel,
    params: Params,
    commander: Commander,
    mission: Mission,
    allocator: Allocator,
    control: ControlStack<VEHICLE_MAX_ESTIMATOR_ORDER>,
    last_thrust_n: Real,
    /// Bit i set = rotor i believed healthy.
    healthy_mask: u16,
}

/// Mask with a bit for each of the `n` rotors.
fn all_rotors_mask(n: usize) -> u16 {
    if n >= 16 {
        u16::MAX
    } else {
        (1u16 << n) - 1
    }
}

/// Largest estimator order the flight vehicle reserves room for (the headless runner's stack holds
/// up to `MAX_ORDER` = 150, about 7 kB in f64, which a flight controller's stack should not carry).
pub const VEHICLE_MAX_ESTIMATOR_ORDER: usize = 8;

impl Vehicle {
    /// Flight software for `model` with parameters `params`.
    pub fn new(model: VehicleModel, params: Params) -> Self {
        let control = ControlStack::without_estimator(
            ControllerKind::Geometric,
            Self::controller_params(&model, &params),
        );
        Self {
            allocator: Allocator::new(&model.airframe),
            model,
            params,
            commander: Commander::new(),
            mission: Mission::new(),
            control,
            last_thrust_n: 0.0,
            healthy_mask: all_rotors_mask(model.airframe.rotor_count()),
        }
    }

    /// Power cycle: a new commander (disarmed, Hold, no flight termination, no home), every rotor
    /// healthy again, the estimator restarted; parameters and the mission are kept (PX4 keeps
    /// both in storage).
    pub fn reboot(&mut self) {
        *self = Self::new(self.model, self.params);
    }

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

    /// Rotors the flight software believes healthy: bit i = rotor i (motor order, 0-based).
    pub fn healthy_rotor_mask(&self) -> u16 {
        self.healthy_mask
    }

    /// Flight termination latched (motors off until [`Self::reboot`]).
    pub fn is_terminated(&self) -> bool {
        self.commander.is_terminated()
    }

    fn controller_params(model: &VehicleModel, p: &Params) -> ControllerParams {
        ControllerParams {
            mass_kg: model.mass_kg,
            inertia_frd_kgm2: model.inertia_frd_kgm2,
            kp: p.oct_kp(),
            kv: p.oct_kv(),
            kr: p.oct_kr(),
            kw: p.oct_kw(),
            max_tilt_rad: Some(p.mpc_tiltmax_air_rad()),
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

    /// Set a parameter; gains take effect at the next step. Unchanged on error.
    pub fn set_param(&mut self, name: &str, value: f64, ty: ParamType) -> Result<f64, ParamError> {
        let v = self.params.set(name, value, ty)?;
        self.control
            .set_params(Self::controller_params(&self.model, &self.params));
        Ok(v)
    }

    /// The commander (mode, armed state, landed state, home).
    pub fn commander(&self) -> &Commander {
        &self.commander
    }

    /// The mission executor (plan, current item, progress).
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// The mission executor, to replace or clear the mission, set the current item and drain
    /// its progress events (the link's mission protocol).
    pub fn mission_mut(&mut self) -> &mut Mission {
        &mut self.mission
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
        let mission_valid = self.mission.is_valid();
        let ctx = context(
            &self.params,
            &self.model,
            self.last_thrust_n,
            state,
            sensors,
            mission_valid,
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

    /// Manual sticks (POSCTL, ALTCTL, STABILIZED).
    pub fn set_manual_input(&mut self, now_s: Real, input: ManualInput) -> Result<(), Refusal> {
        self.commander.set_manual_input(now_s, input)
    }

    /// One control step at `now_s` (s, monotonic).
    pub fn step(&mut self, now_s: Real, state: &VehicleState, sensors: &Sensors) -> VehicleOutput {
        let mission_valid = self.mission.is_valid();
        let ctx = context(
            &self.params,
            &self.model,
            self.last_thrust_n,
            state,
            sensors,
            mission_valid,
        );
        if self.commander.is_terminated() {
            return self.terminated_output();
        }
        self.mission.update(now_s, &mut self.commander, &ctx);
        let guidance = self.commander.update(now_s, &ctx);
        let (commanded, reference, att_err, idle) = match guidance {
            Guidance::Idle => (Wrench::default(), None, 0.0, Some(0.0)),
            Guidance::SpoolIdle => (Wrench::default(), None, 0.0, Some(IDLE_SPEED_FRACTION)),
            Guidance::Track(reference) => {
                let (w, e) = self.track(state, &reference);
                (w, Some(reference), e, None)
            }
            Guidance::Attitude(sp) | Guidance::Offboard(OffboardSetpoint::Attitude(sp)) => {
                let (w, e) = self.attitude_wrench(state, &sp);
                (w, None, e, None)
            }
            Guidance::Offboard(OffboardSetpoint::Rates(sp)) => {
                let tau = self.control.rate_torque(state, &sp.rate_frd_rad_s);
                let thrust = sp.thrust.clamp(0.0, 1.0) * self.model.airframe.max_thrust_n();
                (
                    Wrench {
                        thrust_n: thrust,
                        torque_frd_nm: tau,
                    },
                    None,
                    0.0,
                    None,
                )
            }
            Guidance::Offboard(OffboardSetpoint::Local(_)) => {
                // The commander shapes local setpoints into `Track`; hold here if it ever does not.
                let hold = FlatOutput::hover(
                    state.pos_ned_m,
                    crate::so3::euler_zyx(&state.rot_frd_to_ned).z,
                );
                let (w, e) = self.track(state, &hold);
                (w, Some(hold), e, None)
            }
        };
        let allocation = match idle {
            Some(fraction) => {
                let mut omega = [0.0; MAX_ROTORS];
                let w = fraction * self.model.airframe.omega_max_rad_s;
                let w = if fraction > 0.0 {
                    w.max(self.model.airframe.omega_min_rad_s)
                } else {
                    0.0
                };
                omega[..self.model.airframe.rotor_count()]
                    .iter_mut()
                    .for_each(|o| *o = w);
                let produced = self.allocator.wrench_of(&omega);
                Allocation {
                    omega_rad_s: omega,
                    produced,
                    unallocated: Wrench::default(),
                    saturated: false,
                }
            }
            None => self.allocator.allocate(&commanded),
        };
        self.last_thrust_n = allocation.produced.thrust_n;
        VehicleOutput {
            omega_cmd_rad_s: allocation.omega_rad_s,
            commanded,
            allocation,
            reference,
            att_err,
        }
    }

    /// Motors off (flight termination).
    fn terminated_output(&mut self) -> VehicleOutput {
        let omega = [0.0; MAX_ROTORS];
        let produced = self.allocator.wrench_of(&omega);
        self.last_thrust_n = 0.0;
        VehicleOutput {
            omega_cmd_rad_s: omega,
            commanded: Wrench::default(),
            allocation: Allocation {
                omega_rad_s: omega,
                produced,
                unallocated: Wrench::default(),
                saturated: false,
            },
            reference: None,
            att_err: 0.0,
        }
    }

    /// Track `reference` through the control stack: (wrench, ||e_R||). The geometric controller
    /// cannot fail; an RPY controller at its singularity commands zero wrench (the commander's
    /// failsafes take over).
    fn track(&mut self, state: &VehicleState, reference: &FlatOutput) -> (Wrench, Real) {
        match self.control.step(state, reference) {
            Ok(out) => (out.wrench, out.att_err.norm()),
            Err(_) => (Wrench::default(), 0.0),
        }
    }

    fn attitude_wrench(&self, state: &VehicleState, sp: &AttitudeSetpoint) -> (Wrench, Real) {
        // Heading-rate feed-forward about world down, expressed in the desired body frame.
        let w_d = sp.rot_frd_to_ned.transpose() * Vec3::z() * sp.yaw_rate_rad_s;
        let (tau, e_r) = self
            .control
            .attitude_torque(state, &sp.rot_frd_to_ned, &w_d);
        let thrust = sp.thrust.clamp(0.0, 1.0) * self.model.airframe.max_thrust_n();
        (
            Wrench {
                thrust_n: thrust,
                torque_frd_nm: tau,
            },
            e_r.norm(),
        )
    }
}

fn context<'a>(
    params: &'a Params,
    model: &VehicleModel,
    last_thrust_n: Real,
    state: &'a VehicleState,
    sensors: &Sensors,
    mission_valid: bool,
) -> Context<'a> {
    let mut ctx = Context::new(state, params);
    ctx.position_valid = true;
    ctx.thrust_to_weight = last_thrust_n / (model.mass_kg * GRAVITY_M_S2);
    ctx.hover_thrust = Vehicle::hover_fraction(model);
    ctx.sensors = *sensors;
    ctx.sensors.mission_valid |= mission_valid;
    ctx
}
