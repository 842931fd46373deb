//! The real-time SITL's side of the boundary: [`CoreVehicle`], the flight software
//! (`firmware::vehicle::Vehicle`) of the f64 or the f32 core, with the methods the MAVLink bridge
//! and the SITL vehicle use, under the same names, taking and returning the f64 core's types.
//!
//! The f64 arm calls `firmware::vehicle::Vehicle` directly (the same calls as before). The f32
//! arm converts every input with [`ToF32`] and every output with [`ToF64`]; what the bridge reads
//! by reference it keeps as exact f64 mirrors, refreshed by the calls that change them: the
//! nominal model (never changes), the parameters (exact: 32-bit wire values in both cores), the
//! geofence and the rally points (as set). The commander and the mission executor change as the
//! core flies, so they are read through [`CommanderRef`] and [`MissionRef`] / [`MissionMut`].

use super::convert::airframe_to_f32;
use super::convert_vehicle::{fence_to_f32, params_to_f32, params_to_f64, rally_to_f32};
use super::views::{CommanderRef, MissionMut, MissionRef};
use super::{Scalar, ToF32, ToF64};
use firmware::airframe::AirframeError;
use firmware::commander::{Event, FollowTarget, ManualInput, OffboardSetpoint, Refusal, Request};
use firmware::control::WrenchEstimate;
use firmware::estimation::EstimatorStatus;
use firmware::geofence::{FenceError, FenceStatus, Geofence, RallyError, RallyPoints};
use firmware::params::{ParamError, ParamType, ParamValue, Params};
use firmware::state::VehicleState;
use firmware::vehicle::{Sensors, Vehicle, VehicleModel, VehicleOutput};

/// The flight software of either core.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // the f64 arm stays inline, as `SimVehicle` held it before
pub enum CoreVehicle {
    /// `firmware::vehicle::Vehicle` (f64).
    F64(Vehicle),
    /// `firmware_f32::vehicle::Vehicle` (f32) and the f64 mirrors of what is read by reference.
    F32(Box<F32Vehicle>),
}

/// The f32 core's vehicle with exact f64 mirrors of its model, parameters, fence and rally points.
#[derive(Clone, Debug)]
pub struct F32Vehicle {
    core: firmware_f32::vehicle::Vehicle,
    model: VehicleModel,
    params: Params,
    geofence: Geofence,
    rally: RallyPoints,
}

impl CoreVehicle {
    /// `Vehicle::new` of the chosen core. The f32 core gets the model rounded to f32 and the
    /// parameters exactly; an airframe the f32 core refuses after rounding is an error.
    pub fn new(scalar: Scalar, model: VehicleModel, params: Params) -> Result<Self, AirframeError> {
        Ok(match scalar {
            Scalar::F64 => CoreVehicle::F64(Vehicle::new(model, params)),
            Scalar::F32 => {
                let m32 = firmware_f32::vehicle::VehicleModel {
                    airframe: airframe_to_f32(&model.airframe)?,
                    mass_kg: model.mass_kg as f32,
                    inertia_frd_kgm2: model.inertia_frd_kgm2.to_f32(),
                };
                CoreVehicle::F32(Box::new(F32Vehicle {
                    core: firmware_f32::vehicle::Vehicle::new(m32, params_to_f32(&params)),
                    model,
                    params,
                    geofence: Geofence::new(),
                    rally: RallyPoints::new(),
                }))
            }
        })
    }

    /// Which core flies.
    pub fn scalar(&self) -> Scalar {
        match self {
            CoreVehicle::F64(_) => Scalar::F64,
            CoreVehicle::F32(_) => Scalar::F32,
        }
    }

    /// `Vehicle::reboot` (parameters, mission, fence and rally points are kept).
    pub fn reboot(&mut self) {
        match self {
            CoreVehicle::F64(v) => v.reboot(),
            CoreVehicle::F32(v) => v.core.reboot(),
        }
    }

    /// `Vehicle::is_terminated`: flight termination latched until a reboot.
    pub fn is_terminated(&self) -> bool {
        match self {
            CoreVehicle::F64(v) => v.is_terminated(),
            CoreVehicle::F32(v) => v.core.is_terminated(),
        }
    }

    /// `Vehicle::step`: one control period at `now_s` (s) with the true `state` (NED / FRD, SI).
    pub fn step(&mut self, now_s: f64, state: &VehicleState, sensors: &Sensors) -> VehicleOutput {
        match self {
            CoreVehicle::F64(v) => v.step(now_s, state, sensors),
            CoreVehicle::F32(v) => v
                .core
                .step(now_s as f32, &state.to_f32(), &sensors.to_f32())
                .to_f64(),
        }
    }

    /// `Vehicle::request`: a refusal changes nothing.
    pub fn request(
        &mut self,
        now_s: f64,
        req: Request,
        state: &VehicleState,
        sensors: &Sensors,
    ) -> Result<(), Refusal> {
        match self {
            CoreVehicle::F64(v) => v.request(now_s, req, state, sensors),
            CoreVehicle::F32(v) => v
                .core
                .request(
                    now_s as f32,
                    req.to_f32(),
                    &state.to_f32(),
                    &sensors.to_f32(),
                )
                .map_err(|e| e.to_f64()),
        }
    }

    /// `Vehicle::set_offboard_setpoint`.
    pub fn set_offboard_setpoint(
        &mut self,
        now_s: f64,
        sp: OffboardSetpoint,
    ) -> Result<(), Refusal> {
        match self {
            CoreVehicle::F64(v) => v.set_offboard_setpoint(now_s, sp),
            CoreVehicle::F32(v) => v
                .core
                .set_offboard_setpoint(now_s as f32, sp.to_f32())
                .map_err(|e| e.to_f64()),
        }
    }

    /// `Vehicle::set_follow_target`.
    pub fn set_follow_target(&mut self, now_s: f64, t: FollowTarget) -> Result<(), Refusal> {
        match self {
            CoreVehicle::F64(v) => v.set_follow_target(now_s, t),
            CoreVehicle::F32(v) => v
                .core
                .set_follow_target(now_s as f32, t.to_f32())
                .map_err(|e| e.to_f64()),
        }
    }

    /// `Vehicle::set_manual_input`.
    pub fn set_manual_input(&mut self, now_s: f64, input: ManualInput) -> Result<(), Refusal> {
        match self {
            CoreVehicle::F64(v) => v.set_manual_input(now_s, input),
            CoreVehicle::F32(v) => v
                .core
                .set_manual_input(now_s as f32, input.to_f32())
                .map_err(|e| e.to_f64()),
        }
    }

    /// `Vehicle::pop_event`.
    pub fn pop_event(&mut self) -> Option<Event> {
        match self {
            CoreVehicle::F64(v) => v.pop_event(),
            CoreVehicle::F32(v) => v.core.pop_event().map(|e| e.to_f64()),
        }
    }

    /// `Vehicle::wrench_estimate` (force N NED, torque N m generalized).
    pub fn wrench_estimate(&self) -> Option<WrenchEstimate> {
        match self {
            CoreVehicle::F64(v) => v.wrench_estimate(),
            CoreVehicle::F32(v) => v.core.wrench_estimate().to_f64(),
        }
    }

    /// `Vehicle::estimated_mass_kg`, kg.
    pub fn estimated_mass_kg(&self) -> Option<f64> {
        match self {
            CoreVehicle::F64(v) => v.estimated_mass_kg(),
            CoreVehicle::F32(v) => v.core.estimated_mass_kg().to_f64(),
        }
    }

    /// `Vehicle::estimate`: the state the flight software flies on (NED / FRD, SI).
    pub fn estimate(&self) -> VehicleState {
        match self {
            CoreVehicle::F64(v) => *v.estimate(),
            CoreVehicle::F32(v) => v.core.estimate().to_f64(),
        }
    }

    /// `Vehicle::estimator_status`.
    pub fn estimator_status(&self) -> EstimatorStatus {
        match self {
            CoreVehicle::F64(v) => *v.estimator_status(),
            CoreVehicle::F32(v) => v.core.estimator_status().to_f64(),
        }
    }

    /// `Vehicle::last_thrust_fraction`, 0..1 of the maximum thrust.
    pub fn last_thrust_fraction(&self) -> f64 {
        match self {
            CoreVehicle::F64(v) => v.last_thrust_fraction(),
            CoreVehicle::F32(v) => v.core.last_thrust_fraction() as f64,
        }
    }

    /// The nominal model (f64, as given to [`Self::new`]).
    pub fn model(&self) -> &VehicleModel {
        match self {
            CoreVehicle::F64(v) => v.model(),
            CoreVehicle::F32(v) => &v.model,
        }
    }

    /// Current parameters (exact in both cores).
    pub fn params(&self) -> &Params {
        match self {
            CoreVehicle::F64(v) => v.params(),
            CoreVehicle::F32(v) => &v.params,
        }
    }

    /// `Vehicle::set_param`; returns the stored value. In the f32 core a whole `INT32` value goes
    /// in as its exact wire value (an `f32` would round 2^24 + 1 to 2^24: `CAL_*_ID`); anything
    /// else goes through the core's `set_param`, which applies the same checks.
    pub fn set_param(&mut self, name: &str, value: f64, ty: ParamType) -> Result<f64, ParamError> {
        match self {
            CoreVehicle::F64(v) => v.set_param(name, value, ty),
            CoreVehicle::F32(v) => {
                let whole_i32 = value.fract() == 0.0
                    && (f64::from(i32::MIN)..=f64::from(i32::MAX)).contains(&value);
                let r = if ty == ParamType::I32 && whole_i32 {
                    let wire = firmware_f32::params::ParamValue::I32(value as i32);
                    v.core
                        .set_param_value(name, wire)
                        .map(|x| x.to_f64().as_f64())
                } else {
                    v.core
                        .set_param(name, value as f32, ty.to_f32())
                        .map(f64::from)
                };
                v.params = params_to_f64(v.core.params());
                r.map_err(|e| e.to_f64())
            }
        }
    }

    /// `Vehicle::set_param_value` (exact wire value).
    pub fn set_param_value(
        &mut self,
        name: &str,
        value: ParamValue,
    ) -> Result<ParamValue, ParamError> {
        match self {
            CoreVehicle::F64(v) => v.set_param_value(name, value),
            CoreVehicle::F32(v) => {
                let r = v.core.set_param_value(name, value.to_f32());
                v.params = params_to_f64(v.core.params());
                r.map(|x| x.to_f64()).map_err(|e| e.to_f64())
            }
        }
    }

    /// The commander (mode, armed and landed state, home).
    pub fn commander(&self) -> CommanderRef<'_> {
        match self {
            CoreVehicle::F64(v) => CommanderRef::F64(v.commander()),
            CoreVehicle::F32(v) => CommanderRef::F32(v.core.commander()),
        }
    }

    /// The mission executor, read only.
    pub fn mission(&self) -> MissionRef<'_> {
        match self {
            CoreVehicle::F64(v) => MissionRef::F64(v.mission()),
            CoreVehicle::F32(v) => MissionRef::F32(v.core.mission()),
        }
    }

    /// The mission executor, for the mission protocol.
    pub fn mission_mut(&mut self) -> MissionMut<'_> {
        match self {
            CoreVehicle::F64(v) => MissionMut::F64(v.mission_mut()),
            CoreVehicle::F32(v) => MissionMut::F32(v.core.mission_mut()),
        }
    }

    /// The geofence (f64; as set).
    pub fn geofence(&self) -> &Geofence {
        match self {
            CoreVehicle::F64(v) => v.geofence(),
            CoreVehicle::F32(v) => &v.geofence,
        }
    }

    /// `Vehicle::set_geofence`. The f64 core cannot refuse; the f32 core refuses a fence that
    /// its builder refuses after rounding (then nothing changes).
    pub fn set_geofence(&mut self, fence: Geofence) -> Result<(), FenceError> {
        match self {
            CoreVehicle::F64(v) => v.set_geofence(fence),
            CoreVehicle::F32(v) => {
                v.core.set_geofence(fence_to_f32(&fence)?);
                v.geofence = fence;
            }
        }
        Ok(())
    }

    /// The rally points (f64; as set).
    pub fn rally(&self) -> &RallyPoints {
        match self {
            CoreVehicle::F64(v) => v.rally(),
            CoreVehicle::F32(v) => &v.rally,
        }
    }

    /// `Vehicle::set_rally`; the f32 core refuses a point beyond f32's range (nothing changes).
    pub fn set_rally(&mut self, rally: RallyPoints) -> Result<(), RallyError> {
        match self {
            CoreVehicle::F64(v) => v.set_rally(rally),
            CoreVehicle::F32(v) => {
                v.core.set_rally(rally_to_f32(&rally)?);
                v.rally = rally;
            }
        }
        Ok(())
    }

    /// `Vehicle::mission_fence_violation`: the first mission item outside the fence.
    pub fn mission_fence_violation(&mut self) -> Option<usize> {
        match self {
            CoreVehicle::F64(v) => v.mission_fence_violation(),
            CoreVehicle::F32(v) => v.core.mission_fence_violation(),
        }
    }

    /// `Vehicle::geofence_status` at `state`.
    pub fn geofence_status(&self, state: &VehicleState) -> FenceStatus {
        match self {
            CoreVehicle::F64(v) => v.geofence_status(state),
            CoreVehicle::F32(v) => v.core.geofence_status(&state.to_f32()).to_f64(),
        }
    }
}
