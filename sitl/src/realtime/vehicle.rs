//! The SITL vehicle: one plant, its flight software (`firmware::vehicle::Vehicle`), its battery
//! and its MAVLink bridge, advanced one tick at a time. No sockets and no clock: messages come in
//! as an iterator of [`Inbound`] and go out through [`SimVehicle::drain_outbound`], so the loop in
//! [`super::run`] (or a test) decides where they come from and go.
//!
//! Each tick: hand the inbound messages to the bridge (each under the panic boundary
//! [`guard::contain`]: one whose handling panics is counted and dropped), step the flight
//! software on the true state, forward its events as STATUSTEXT, step the mission protocol, step
//! the plant with the rotor commands, drain the battery, queue the telemetry that is due. May use
//! every lower wing.

use super::error::SitlError;
use crate::mavlink::bridge::Bridge;
use crate::mavlink::context::{LinkCtx, SnapExtra};
use crate::mavlink::geo::GeoOrigin;
use crate::mavlink::guard;
use crate::mavlink::wire::{Inbound, Outbound};
use crate::physics::battery::Battery;
use crate::physics::environment::Environment;
use crate::physics::plant::{Plant, PlantParams};
use firmware::airframe::Airframe;
use firmware::params::{ParamType, Params};
use firmware::state::VehicleState;
use firmware::vehicle::{Sensors, Vehicle, VehicleModel, VehicleOutput};
use firmware::{Mat3, Vec3, GRAVITY_M_S2};

/// Height of the default vehicle's centre of mass above its landing gear, m.
pub const LANDING_GEAR_HEIGHT_M: f64 = 0.1;
/// Mass of the default vehicle, kg.
pub const MASS_KG: f64 = 1.5;
/// Diagonal of the default vehicle's inertia (FRD body axes), kg m^2.
pub const INERTIA_DIAG_KGM2: [f64; 3] = [0.029125, 0.029125, 0.055225];
/// Motor time constant of the default vehicle, s.
pub const MOTOR_TIME_CONSTANT_S: f64 = 0.02;

/// What one simulated vehicle is.
#[derive(Clone, Debug)]
pub struct VehicleSpec {
    /// Airframe (rotor geometry).
    pub airframe: Airframe,
    /// MAV_TYPE reported (2 quad, 13 hexa, 14 octo).
    pub mav_type: u8,
    /// MAVLink system id (also written to MAV_SYS_ID).
    pub system_id: u8,
    /// Parameters to start with.
    pub params: Params,
}

/// One simulated vehicle with its flight software and bridge (no link).
pub struct SimVehicle {
    plant: Plant,
    vehicle: Vehicle,
    battery: Battery,
    bridge: Bridge,
    mav_type: u8,
    hover_thrust_n: f64,
    link_is_signed: bool,
    handler_panics: u64,
    last_output: Option<VehicleOutput>,
}

impl SimVehicle {
    /// A vehicle at rest on the ground at the origin of its local frame; `origin` is that point's
    /// geodetic position (home).
    pub fn new(spec: &VehicleSpec, origin: GeoOrigin) -> Result<Self, SitlError> {
        let inertia = Mat3::from_diagonal(&Vec3::from(INERTIA_DIAG_KGM2));
        let mut params = PlantParams::new(spec.airframe, MASS_KG, inertia);
        params.motor_time_constant_s = MOTOR_TIME_CONSTANT_S;
        params.landing_gear_height_m = LANDING_GEAR_HEIGHT_M;
        params.environment = Environment::ground();
        let start = VehicleState::at_rest(Vec3::new(0.0, 0.0, -LANDING_GEAR_HEIGHT_M));
        let plant = Plant::new(params, start).map_err(|e| SitlError::Plant(e.to_string()))?;
        let model = VehicleModel {
            airframe: spec.airframe,
            mass_kg: MASS_KG,
            inertia_frd_kgm2: inertia,
        };
        let mut vparams = spec.params;
        vparams
            .set("MAV_SYS_ID", f64::from(spec.system_id), ParamType::I32)
            .ok();
        Ok(Self {
            plant,
            vehicle: Vehicle::new(model, vparams),
            battery: Battery::default(),
            bridge: Bridge::new(spec.system_id, origin),
            mav_type: spec.mav_type,
            hover_thrust_n: MASS_KG * GRAVITY_M_S2,
            link_is_signed: false,
            handler_panics: 0,
            last_output: None,
        })
    }

    /// Whether the link verifies signatures (a key is active): every frame that reaches the
    /// bridge was then signed with it (or is on the accepted-unsigned list, none of which is a
    /// command). Set by the loop before each tick.
    pub fn set_link_signed(&mut self, signed: bool) {
        self.link_is_signed = signed;
    }

    /// The plant (ground-plane frame: z = -gear height on the ground).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The flight software.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The bridge (system id, scheduler, counters).
    pub fn bridge(&self) -> &Bridge {
        &self.bridge
    }

    /// The bridge, to tell it the link's room before a tick.
    pub fn bridge_mut(&mut self) -> &mut Bridge {
        &mut self.bridge
    }

    /// What the flight software decided in the last tick (`None` before the first), for the logs.
    pub fn last_output(&self) -> Option<&VehicleOutput> {
        self.last_output.as_ref()
    }

    /// MAV_TYPE reported (2 quad, 13 hexa, 14 octo).
    pub fn mav_type(&self) -> u8 {
        self.mav_type
    }

    /// The battery.
    pub fn battery(&self) -> &Battery {
        &self.battery
    }

    /// The flight software, to load or reset its parameters (the data directory's file).
    pub fn vehicle_mut(&mut self) -> &mut Vehicle {
        &mut self.vehicle
    }

    /// Inbound messages dropped because handling them panicked (see [`guard::contain`]).
    pub fn handler_panics(&self) -> u64 {
        self.handler_panics
    }

    /// The state the flight software sees: the plant's true state in a local frame whose origin is
    /// the centre of mass at rest on the spawn point (as PX4's EKF origin), i.e. the plant's
    /// (ground-plane) frame shifted up by the landing-gear height. On the ground z = 0.
    pub fn estimate(&self) -> VehicleState {
        let mut s = self.plant.state();
        s.pos_ned_m.z += LANDING_GEAR_HEIGHT_M;
        s
    }

    fn sensors(&self) -> Sensors {
        let st = self.estimate();
        Sensors {
            alt_above_ground_m: Some((-st.pos_ned_m.z).max(0.0)),
            battery_remaining: Some(self.battery.remaining()),
            gcs_heartbeat_s: self.bridge.gcs_heartbeat_s,
            mission_valid: false,
            rotor_speed_rad_s: None,
        }
    }

    fn extra(&self) -> SnapExtra {
        let a = self.plant.accel_ned_m_s2();
        SnapExtra {
            battery: self.battery,
            origin: self.bridge.origin,
            mav_type: self.mav_type,
            system_id: self.bridge.system_id,
            accel_ned_m_s2: [a.x, a.y, a.z],
            ftp: self.bridge.ftp.available(),
            omega_cmd_rad_s: self
                .last_output
                .as_ref()
                .map_or([0.0; firmware::airframe::MAX_ROTORS], |o| o.omega_cmd_rad_s),
        }
    }

    /// One tick of `dt_s` ending at `now_s` (s since boot), handling `inbound` first.
    pub fn tick(&mut self, now_s: f64, dt_s: f64, inbound: impl IntoIterator<Item = Inbound>) {
        let state = self.estimate();
        let extra = self.extra();
        for inb in inbound {
            let sensors = self.sensors();
            let mut ctx = LinkCtx {
                now_s,
                vehicle: &mut self.vehicle,
                state: &state,
                sensors: &sensors,
                extra: &extra,
                link_is_signed: self.link_is_signed,
            };
            let bridge = &mut self.bridge;
            // A message whose handling panics is logged, counted and dropped; the tick goes on.
            let handled = guard::contain("inbound message", || {
                #[cfg(test)]
                tests::panic_hook(&inb);
                bridge.handle(&inb, &mut ctx)
            });
            if handled.is_none() {
                self.handler_panics += 1;
            }
        }
        let sensors = self.sensors();
        let out = self.vehicle.step(now_s, &state, &sensors);
        while let Some(ev) = self.vehicle.pop_event() {
            if let Some(text) = ev.text() {
                self.bridge.event(ev.severity(), text);
            }
        }
        self.bridge.mission_tick(now_s, &mut self.vehicle);
        self.battery.drain_factor = self
            .battery
            .drain_factor_for_hover_time(self.vehicle.params().sim_bat_drain_s());
        self.plant.step(&out.omega_cmd_rad_s, dt_s);
        self.last_output = Some(out);
        let produced = self.plant.rotor_wrench().thrust_n;
        let armed = self.vehicle.commander().armed();
        self.battery.step(
            dt_s,
            if armed { produced } else { 0.0 },
            self.hover_thrust_n,
        );
        let st = self.estimate();
        let extra = self.extra();
        let snap = extra.snapshot(now_s, &st, &self.vehicle);
        self.bridge.telemetry(&snap);
    }

    /// The messages queued since the last call, in order.
    pub fn drain_outbound(&mut self) -> std::vec::Drain<'_, Outbound> {
        self.bridge.out.drain(..)
    }
}

#[cfg(test)]
mod tests;
