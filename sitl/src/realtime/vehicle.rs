//! The SITL vehicle: one plant, its flight software (`firmware::vehicle::Vehicle`), its battery
//! and its MAVLink bridge, advanced one tick at a time. No sockets and no clock: messages come in
//! as an iterator of [`Inbound`] and go out through [`SimVehicle::drain_outbound`], so the loop in
//! [`super::run`] (or a test) decides where they come from and go.
//!
//! Each tick: hand the inbound messages to the bridge (each under the panic boundary
//! [`guard::contain`]: one whose handling panics is counted and dropped), sample the sensor
//! models (`sensing`: `Sensors.raw`), step the flight software (on the true state with
//! EKF2_EN = 0, on its estimate from the samples with 1; ESC telemetry: the plant's true rotor
//! speeds), forward its events
//! as STATUSTEXT, step the mission protocol, step the plant with the rotor commands, drain the
//! battery, queue the telemetry that is due. Changed SITL parameters (SIM_*) and injected motor
//! and sensor failures reach the plant and the sensors before the flight software steps; an accepted reboot or shutdown
//! (`power`) right after the messages. May use every lower wing.

use super::error::SitlError;
use super::spec::VehicleDescription;
use crate::mavlink::bridge::sim_params::SimParams;
use crate::mavlink::bridge::Bridge;
use crate::mavlink::context::{LinkCtx, SnapExtra};
use crate::mavlink::geo::GeoOrigin;
use crate::mavlink::guard;
use crate::mavlink::wire::{Inbound, Outbound};
use crate::physics::battery::Battery;
use crate::physics::core::{CoreVehicle, Scalar};
use crate::physics::plant::{Disturbance, Plant};
use crate::physics::sensors::SensorSuite;
use firmware::commander::Severity;
use firmware::params::{ParamType, Params};
use firmware::sensors::SensorFrame;
use firmware::state::VehicleState;
use firmware::vehicle::{Sensors, VehicleOutput};
use firmware::{Vec3, GRAVITY_M_S2};

/// What one simulated vehicle is.
#[derive(Clone, Debug)]
pub struct VehicleSpec {
    /// Nominal model and true plant (preset or `--vehicle` file).
    pub vehicle: VehicleDescription,
    /// MAVLink system id (also written to MAV_SYS_ID).
    pub system_id: u8,
    /// Parameters to start with (OCT_K* still at their defaults are scaled to the vehicle, see
    /// [`VehicleDescription::tune`]).
    pub params: Params,
    /// Which controller core flies (docs/scalar.md).
    pub core: Scalar,
}

/// One simulated vehicle with its flight software and bridge (no link).
pub struct SimVehicle {
    plant: Plant,
    vehicle: CoreVehicle,
    battery: Battery,
    bridge: Bridge,
    mav_type: u8,
    gear_height_m: f64,
    link_is_signed: bool,
    handler_panics: u64,
    /// `SimParams::generation` / `InjectedFailures::generation` last applied to the plant.
    applied: (u64, u64),
    /// The SITL parameters the plant last accepted (put back when it refuses new ones).
    accepted_sim: SimParams,
    last_output: Option<VehicleOutput>,
    /// Shut down by MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN (see `power`).
    powered_off: bool,
    /// The sensor models (see `sensing`).
    sensors: SensorSuite,
    /// Simulation time of the last GPS sample delivered, s.
    gps_last_s: Option<f64>,
}

impl SimVehicle {
    /// A vehicle at rest on the ground at the origin of its local frame; `origin` is that point's
    /// geodetic position (home).
    pub fn new(spec: &VehicleSpec, origin: GeoOrigin) -> Result<Self, SitlError> {
        let d = &spec.vehicle;
        let gear_height_m = d.plant.landing_gear_height_m;
        let start = VehicleState::at_rest(Vec3::new(0.0, 0.0, -gear_height_m));
        let plant =
            Plant::new(d.plant.clone(), start).map_err(|e| SitlError::Plant(e.to_string()))?;
        let sensors = SensorSuite::new(&sensing::sensor_config(
            &SimParams::default(),
            spec.system_id,
            &origin,
        ));
        let mut vparams = d.tune(spec.params);
        sensors.accel_calibration().fill(&mut vparams);
        vparams
            .set("MAV_SYS_ID", f64::from(spec.system_id), ParamType::I32)
            .ok();
        vparams
            .set("MAV_TYPE", f64::from(d.mav_type()), ParamType::I32)
            .ok();
        Ok(Self {
            plant,
            vehicle: CoreVehicle::new(spec.core, d.model, vparams).map_err(|e| {
                SitlError::Usage(format!(
                    "--core {}: the airframe is refused by that core ({e:?})",
                    spec.core
                ))
            })?,
            battery: Battery::default(),
            bridge: Bridge::new(spec.system_id, origin),
            mav_type: d.mav_type(),
            gear_height_m,
            link_is_signed: false,
            handler_panics: 0,
            applied: (0, 0),
            accepted_sim: SimParams::default(),
            last_output: None,
            powered_off: false,
            sensors,
            gps_last_s: None,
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
    pub fn vehicle(&self) -> &CoreVehicle {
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
    pub fn vehicle_mut(&mut self) -> &mut CoreVehicle {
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
        s.pos_ned_m.z += self.gear_height_m;
        s
    }

    /// The battery as the vehicle reads it: empty while a SYSTEM_BATTERY OFF failure is injected.
    fn battery_reading(&self) -> Battery {
        if self.bridge.failures.battery_off {
            drained(self.battery)
        } else {
            self.battery
        }
    }

    /// What the flight software reads besides the raw samples (those are added for its step).
    fn sensors(&self) -> Sensors {
        let st = self.estimate();
        Sensors {
            alt_above_ground_m: Some((-st.pos_ned_m.z).max(0.0)),
            battery_remaining: Some(self.battery_reading().remaining()),
            gcs_heartbeat_s: self.bridge.gcs_heartbeat_s,
            mission_valid: false,
            // ESC telemetry: the true (plant) rotor speeds, so a failed rotor shows.
            rotor_speed_rad_s: Some(self.plant.rotor_speeds_rad_s()),
            raw: Default::default(),
        }
    }

    fn extra(&self) -> SnapExtra {
        let a = self.plant.accel_ned_m_s2();
        SnapExtra {
            battery: self.battery_reading(),
            origin: self.bridge.origin,
            mav_type: self.mav_type,
            system_id: self.bridge.system_id,
            accel_ned_m_s2: [a.x, a.y, a.z],
            ftp: self.bridge.ftp.available(),
            raw: *self.sensors.last(),
            gps_last_s: self.gps_last_s,
            omega_cmd_rad_s: self
                .last_output
                .as_ref()
                .map_or([0.0; firmware::airframe::MAX_ROTORS], |o| o.omega_cmd_rad_s),
        }
    }

    /// One tick of `dt_s` ending at `now_s` (s since boot), handling `inbound` first.
    pub fn tick(&mut self, now_s: f64, dt_s: f64, inbound: impl IntoIterator<Item = Inbound>) {
        if self.powered_off {
            inbound.into_iter().for_each(drop);
            return;
        }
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
        // After a reboot the flight software starts from the reset plant, not the old state.
        let state = if self.apply_power_request() {
            self.estimate()
        } else {
            state
        };
        self.apply_world();
        let raw: SensorFrame = self.sense(now_s);
        let sensors = Sensors {
            raw,
            ..self.sensors()
        };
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
        let p = self.plant.params();
        let hover_thrust_n = (p.mass_kg + self.plant.disturbance().payload_kg) * GRAVITY_M_S2;
        self.battery
            .step(dt_s, if armed { produced } else { 0.0 }, hover_thrust_n);
        let st = self.estimate();
        let extra = self.extra();
        let snap = extra.snapshot(now_s, &st, &self.vehicle);
        self.bridge.telemetry(&snap);
    }

    /// Hand the SITL parameters (wind, payload, external wrench) and the injected motor faults to
    /// the plant when they changed. A value the plant refuses (cannot happen within the
    /// parameters' ranges) is reported by STATUSTEXT and the plant keeps its previous one.
    fn apply_world(&mut self) {
        let sim = self.bridge.sim_params;
        let failures = self.bridge.failures;
        if sim.generation() != self.applied.0 {
            match self
                .plant
                .set_disturbance(disturbance(&sim, self.bridge.system_id))
            {
                Ok(()) => self.accepted_sim = sim,
                Err(e) => {
                    self.bridge.sim_params = self.accepted_sim;
                    self.bridge.event(
                        Severity::Warning,
                        &format!(
                            "SIM parameter refused by the plant ({e:?}), previous values kept"
                        ),
                    );
                }
            }
            self.applied.0 = self.bridge.sim_params.generation();
            self.apply_sensor_params();
        }
        if failures.generation() != self.applied.1 {
            self.applied.1 = failures.generation();
            let n = self.plant.params().airframe.rotor_count();
            for (i, f) in failures.motors.iter().enumerate().take(n) {
                if self.plant.rotor_faults().get(i) != Some(f) {
                    self.plant.set_rotor_fault(i, *f).ok();
                }
            }
            self.sensors.set_faults(failures.sensors);
        }
    }

    /// The messages queued since the last call, in order.
    pub fn drain_outbound(&mut self) -> std::vec::Drain<'_, Outbound> {
        self.bridge.out.drain(..)
    }
}

/// The plant disturbance the SITL parameters describe; the gust process is seeded with the
/// system id, so each instance gets its own, reproducible gusts.
pub fn disturbance(sim: &SimParams, system_id: u8) -> Disturbance {
    Disturbance {
        wind_ned_m_s: Vec3::from(sim.wind_ned_m_s()),
        gust_amplitude_m_s: sim.gust_amplitude_m_s(),
        gust_seed: u64::from(system_id),
        payload_kg: sim.payload_kg(),
        ext_force_ned_n: Vec3::from(sim.ext_force_ned_n()),
        ext_torque_frd_nm: Vec3::from(sim.ext_torque_frd_nm()),
    }
}

/// A copy of `b` that reads empty (SYSTEM_BATTERY OFF): the same pack with all of its charge
/// consumed.
fn drained(b: Battery) -> Battery {
    let mut d = b;
    d.drain_factor = 1e12;
    // 1 s at idle current with a huge drain factor consumes the whole capacity (capped).
    d.step(1.0, 0.0, 1.0);
    d
}

mod power;
mod sensing;

pub use sensing::sensor_config;
#[cfg(test)]
mod tests;
