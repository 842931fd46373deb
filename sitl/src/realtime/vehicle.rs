//! The SITL: vehicles stepped in lockstep at the physics rate, paced to real time (or a multiple of
//! it), talking MAVLink through `link` and `bridge`.
//!
//! Each tick (1 kHz by default): drain the inbound MAVLink queue into the bridge, step the flight
//! software on the true state, step the plant with its rotor commands, drain the battery, queue the
//! telemetry that is due. The loop sleeps until the tick's deadline; it never waits on a socket
//! (the link runs on its own thread), so MAVLink load cannot stretch its period. Period statistics
//! (mean, p99, max, overruns) are kept and printed with `--stats`.

use crate::mavlink::bridge::{Bridge, SnapExtra};
use crate::mavlink::geo::GeoOrigin;
use crate::mavlink::transport::{self as link, EndpointConfig, LinkHandle};
use crate::physics::battery::Battery;
use crate::physics::environment::Environment;
use crate::physics::plant::{Plant, PlantParams};
use firmware::airframe::Airframe;
use firmware::commander::Event;
use firmware::params::Params;
use firmware::state::VehicleState;
use firmware::vehicle::{Sensors, Vehicle, VehicleModel};
use firmware::{Mat3, Vec3, GRAVITY_M_S2};
use std::net::SocketAddr;
use std::time::{Duration, Instant};

/// Most inbound messages handled per vehicle per tick (the rest wait for the next tick).
const MAX_INBOUND_PER_TICK: usize = 256;
/// Distance between the spawn points of consecutive instances (along east), m.
pub const SPAWN_SPACING_M: f64 = 2.0;
/// Height of the default vehicle's centre of mass above its landing gear, m.
pub const LANDING_GEAR_HEIGHT_M: f64 = 0.1;

/// Options of `octolink sitl`.
#[derive(Clone, Debug)]
pub struct SitlOptions {
    /// Airframe of every vehicle.
    pub airframe: Airframe,
    /// MAV_TYPE reported (2 quad, 13 hexa, 14 octo).
    pub mav_type: u8,
    /// First instance number i (ports 18570+i, 14580+i; sysid 1+i).
    pub instance: u16,
    /// Number of vehicles (instances i..i+n-1); instance j spawns 2 j m east of `home`.
    pub vehicles: u16,
    /// Simulated seconds per wall-clock second.
    pub speed_factor: f64,
    /// Geodetic home of instance 0.
    pub home: GeoOrigin,
    /// Physics and control rate, Hz.
    pub rate_hz: f64,
    /// Override of the GCS bind port (of the first vehicle; vehicle k of the process adds k).
    pub gcs_port: Option<u16>,
    /// Override of the API bind port (of the first vehicle; vehicle k of the process adds k).
    pub api_port: Option<u16>,
    /// Override of where the GCS link sends first (first vehicle; vehicle k adds k to the port).
    pub gcs_remote: Option<SocketAddr>,
    /// Override of where the API link sends first (first vehicle; vehicle k adds k to the port).
    pub api_remote: Option<SocketAddr>,
    /// Stop after this much simulated time, s.
    pub duration_s: Option<f64>,
    /// Print loop and link statistics every 10 s and at the end.
    pub stats: bool,
    /// Parameters to start with.
    pub params: Params,
}

/// Loop period statistics.
#[derive(Clone, Debug, Default)]
pub struct LoopStats {
    histogram_us: Vec<u64>,
    count: u64,
    sum_s: f64,
    max_s: f64,
    /// Ticks that started more than one period late.
    pub overruns: u64,
}

impl LoopStats {
    fn record(&mut self, period_s: f64, nominal_s: f64) {
        if self.histogram_us.is_empty() {
            self.histogram_us = vec![0; 20_001];
        }
        let us = ((period_s * 1e6) as usize).min(20_000);
        self.histogram_us[us] += 1;
        self.count += 1;
        self.sum_s += period_s;
        self.max_s = self.max_s.max(period_s);
        if period_s > 2.0 * nominal_s {
            self.overruns += 1;
        }
    }

    /// (mean, p99, max) period, s.
    pub fn summary(&self) -> (f64, f64, f64) {
        if self.count == 0 {
            return (0.0, 0.0, 0.0);
        }
        let target = (self.count as f64 * 0.99).ceil() as u64;
        let mut acc = 0;
        let mut p99 = 0.0;
        for (us, n) in self.histogram_us.iter().enumerate() {
            acc += n;
            if acc >= target {
                p99 = us as f64 * 1e-6;
                break;
            }
        }
        (self.sum_s / self.count as f64, p99, self.max_s)
    }
}

/// One simulated vehicle with its flight software and link.
pub struct SimVehicle {
    plant: Plant,
    vehicle: Vehicle,
    battery: Battery,
    bridge: Bridge,
    link: LinkHandle,
    mav_type: u8,
    hover_thrust_n: f64,
    api_remote: SocketAddr,
    gcs_remote: SocketAddr,
}

impl SimVehicle {
    /// Spawn instance `i` at local NED `spawn_ned_m` (on the ground) with origin `origin`.
    pub fn new(
        opts: &SitlOptions,
        i: u16,
        spawn_ne_m: (f64, f64),
        origin: GeoOrigin,
    ) -> Result<Self, String> {
        let mass = 1.5;
        let inertia = Mat3::from_diagonal(&Vec3::new(0.029125, 0.029125, 0.055225));
        let mut params = PlantParams::new(opts.airframe, mass, inertia);
        params.motor_time_constant_s = 0.02;
        params.landing_gear_height_m = LANDING_GEAR_HEIGHT_M;
        params.environment = Environment::ground();
        let start = VehicleState::at_rest(Vec3::new(
            spawn_ne_m.0,
            spawn_ne_m.1,
            -LANDING_GEAR_HEIGHT_M,
        ));
        let plant = Plant::new(params, start).map_err(|e| format!("plant: {e}"))?;
        let model = VehicleModel {
            airframe: opts.airframe,
            mass_kg: mass,
            inertia_frd_kgm2: inertia,
        };
        let system_id =
            u8::try_from(1 + u32::from(i)).map_err(|_| "instance must be < 255".to_string())?;
        // Port overrides are those of the first vehicle; vehicle k of this process adds k.
        let k = i.saturating_sub(opts.instance);
        let shift = |a: SocketAddr| SocketAddr::new(a.ip(), a.port().saturating_add(k));
        let gcs_port = opts.gcs_port.map_or(18570 + i, |p| p.saturating_add(k));
        let api_port = opts.api_port.map_or(14580 + i, |p| p.saturating_add(k));
        let gcs_remote = opts
            .gcs_remote
            .map_or(([127, 0, 0, 1], 14550).into(), shift);
        let api_remote = opts
            .api_remote
            .map_or(([127, 0, 0, 1], 14540 + i).into(), shift);
        let endpoints = vec![
            EndpointConfig {
                name: "gcs",
                bind: ([0, 0, 0, 0], gcs_port).into(),
                default_remote: gcs_remote,
            },
            EndpointConfig {
                name: "api",
                bind: ([0, 0, 0, 0], api_port).into(),
                default_remote: api_remote,
            },
        ];
        let link = link::spawn(endpoints, system_id).map_err(|e| e.to_string())?;
        let mut vparams = opts.params;
        vparams
            .set(
                "MAV_SYS_ID",
                f64::from(system_id),
                firmware::params::ParamType::I32,
            )
            .ok();
        Ok(Self {
            plant,
            vehicle: Vehicle::new(model, vparams),
            battery: Battery::default(),
            bridge: Bridge::new(system_id, origin),
            link,
            mav_type: opts.mav_type,
            hover_thrust_n: mass * GRAVITY_M_S2,
            api_remote,
            gcs_remote,
        })
    }

    /// Local addresses of the GCS and API endpoints.
    pub fn local_addrs(&self) -> &[SocketAddr] {
        &self.link.local_addrs
    }

    /// The state the flight software sees: the plant's true state in a local frame whose origin is
    /// the centre of mass at rest on the spawn point (as PX4's EKF origin), i.e. the plant's
    /// (ground-plane) frame shifted up by the landing-gear height. On the ground z = 0.
    fn estimate(&self) -> VehicleState {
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
        }
    }

    /// One tick of `dt_s` ending at `now_s`.
    pub fn tick(&mut self, now_s: f64, dt_s: f64) {
        let state = self.estimate();
        let a = self.plant.accel_ned_m_s2();
        let mut extra = SnapExtra {
            battery: self.battery,
            origin: self.bridge.origin,
            mav_type: self.mav_type,
            system_id: self.bridge.system_id,
            accel_ned_m_s2: [a.x, a.y, a.z],
        };
        for _ in 0..MAX_INBOUND_PER_TICK {
            let Ok(inb) = self.link.inbound.try_recv() else {
                break;
            };
            let sensors = self.sensors();
            self.bridge
                .handle(now_s, &inb, &mut self.vehicle, &state, &sensors, &extra);
        }
        let sensors = self.sensors();
        let out = self.vehicle.step(now_s, &state, &sensors);
        while let Some(ev) = self.vehicle.pop_event() {
            if let Some(text) = event_text(&ev) {
                self.bridge.event(ev.severity().level(), text);
            }
        }
        self.bridge.mission_tick(now_s, &mut self.vehicle);
        self.battery.drain_factor = self
            .battery
            .drain_factor_for_hover_time(self.vehicle.params().sim_bat_drain_s());
        self.plant.step(&out.omega_cmd_rad_s, dt_s);
        let produced = self.plant.rotor_wrench().thrust_n;
        let armed = self.vehicle.commander().armed();
        self.battery.step(
            dt_s,
            if armed { produced } else { 0.0 },
            self.hover_thrust_n,
        );
        let st = self.estimate();
        extra.battery = self.battery;
        let a = self.plant.accel_ned_m_s2();
        extra.accel_ned_m_s2 = [a.x, a.y, a.z];
        let snap = extra.snapshot(now_s, &st, &self.vehicle);
        self.bridge.telemetry(&snap);
        for o in self.bridge.out.drain(..) {
            // The link thread outlives the loop; a send error means it stopped.
            let _ = self.link.outbound.send(o);
        }
    }
}

fn event_text(ev: &Event) -> Option<&'static str> {
    ev.text()
}

/// Run the SITL until killed (or `duration_s`).
pub fn run_sitl(opts: &SitlOptions) -> Result<LoopStats, String> {
    let mut vehicles = Vec::new();
    for k in 0..opts.vehicles {
        let i = opts.instance + k;
        // One local frame per vehicle, its origin at its own spawn point (PX4: each instance has
        // its own EKF origin at its spawn point).
        // Spawn point by instance number, so one process per vehicle (--instance) and one
        // process for all (--vehicles) put instance i at the same place.
        let spawn_e = SPAWN_SPACING_M * f64::from(i);
        let (lat, lon, _) = opts.home.to_geodetic(0.0, spawn_e, 0.0);
        let origin = GeoOrigin {
            lat_deg: lat,
            lon_deg: lon,
            alt_amsl_m: opts.home.alt_amsl_m,
        };
        vehicles.push(SimVehicle::new(opts, i, (0.0, 0.0), origin)?);
    }
    print_banner(opts, &vehicles);
    let dt = 1.0 / opts.rate_hz;
    let period = Duration::from_secs_f64(dt / opts.speed_factor);
    let mut stats = LoopStats::default();
    let mut start = Instant::now();
    let mut ticks_since_start: u32 = 0;
    let mut last = Instant::now();
    let mut next_report = 10.0;
    let mut k: u64 = 0;
    loop {
        k += 1;
        let now_s = k as f64 * dt;
        for v in vehicles.iter_mut() {
            v.tick(now_s, dt);
        }
        if opts.duration_s.is_some_and(|d| now_s >= d) {
            break;
        }
        if opts.stats && now_s >= next_report {
            next_report += 10.0;
            report(&stats, &vehicles, period.as_secs_f64());
        }
        ticks_since_start += 1;
        let deadline = start + period * ticks_since_start;
        let t = Instant::now();
        if t < deadline {
            std::thread::sleep(deadline - t);
        } else if t - deadline > Duration::from_millis(100) {
            // Far behind (suspended, debugger): resynchronise instead of running to catch up.
            start = t;
            ticks_since_start = 0;
        }
        let t = Instant::now();
        stats.record((t - last).as_secs_f64(), period.as_secs_f64());
        last = t;
    }
    if opts.stats {
        report(&stats, &vehicles, period.as_secs_f64());
    }
    Ok(stats)
}

fn report(stats: &LoopStats, vehicles: &[SimVehicle], nominal_s: f64) {
    let (mean, p99, max) = stats.summary();
    let mut link = [0u64; 5];
    for v in vehicles {
        for (a, b) in link.iter_mut().zip(v.link.stats.snapshot()) {
            *a += b;
        }
    }
    println!(
        "loop: nominal {:.0} us, mean {:.1} us, p99 {:.0} us, max {:.0} us, overruns {} | link: rx {} datagrams, {} frames, {} malformed, {} foreign, tx {} frames",
        nominal_s * 1e6,
        mean * 1e6,
        p99 * 1e6,
        max * 1e6,
        stats.overruns,
        link[0],
        link[1],
        link[2],
        link[3],
        link[4]
    );
}

fn print_banner(opts: &SitlOptions, vehicles: &[SimVehicle]) {
    println!(
        "Octolink SITL: {} vehicle(s), {} Hz, speed factor {}",
        vehicles.len(),
        opts.rate_hz,
        opts.speed_factor
    );
    for (k, v) in vehicles.iter().enumerate() {
        let a = v.local_addrs();
        let api = a.get(1).map_or(0, SocketAddr::port);
        let gcs = a.first().map_or(0, SocketAddr::port);
        let i = u32::from(opts.instance) + k as u32;
        let remote = v.api_remote.port();
        println!(
            "  instance {i}: sysid {} | GCS link on UDP {gcs} (sends to {}: QGroundControl, MAVProxy) | API link on UDP {api} (sends to {})",
            v.bridge.system_id, v.gcs_remote, v.api_remote
        );
        println!("    MAVSDK:    Mavsdk(...).add_any_connection(\"udpin://0.0.0.0:{remote}\")");
        println!("    pymavlink: mavutil.mavlink_connection(\"udpin:0.0.0.0:{remote}\")");
    }
    use std::io::Write;
    let _ = std::io::stdout().flush();
}
