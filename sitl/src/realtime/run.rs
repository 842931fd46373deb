//! The real-time SITL (`octolink sitl`): vehicles stepped in lockstep at the physics rate, paced
//! to real time (or a multiple of it), each talking MAVLink through its own UDP link.
//!
//! Each tick (1 kHz by default) every vehicle drains its inbound queue into its bridge and steps
//! ([`SimVehicle::tick`]); its outbound messages go to the link thread. The loop sleeps until the
//! tick's deadline ([`Pacer`]); it never waits on a socket (the link runs on its own thread), so
//! MAVLink load cannot stretch its period. Period statistics ([`LoopStats`]) are printed with
//! `--stats`. May use the vehicle, pacing and statistics modules, the transport and geo.

use super::error::SitlError;
use super::options::SitlOptions;
use super::pacing::Pacer;
use super::ports::VehiclePorts;
use super::ready::{self, ReadyInfo, ReadySwarm, ReadyVehicle};
use super::stats::{report, report_signing, LoopStats, TimingStart};
use super::storage::{load_params, VehicleStorage};
use super::vehicle::{SimVehicle, VehicleSpec};
use crate::mavlink::geo::GeoOrigin;
use crate::mavlink::signing::LinkSigning;
use crate::mavlink::transport::swarm::{spawn_swarm, Swarm};
use crate::mavlink::transport::{self as link, EndpointConfig, LinkHandle};
use crate::storage::params::ParamStore;
use crate::storage::tlog::Tlog;
use crate::storage::DataDir;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Most inbound messages handled per vehicle per tick (the rest wait for the next tick).
pub const MAX_INBOUND_PER_TICK: usize = 256;
/// Replies one inbound message may cause at most, for the back-pressure budget (a command: its
/// COMMAND_ACK, a STATUSTEXT and the message it requested).
pub const REPLIES_PER_INBOUND: usize = 4;
/// Distance between the spawn points of consecutive instances (along east), m.
pub const SPAWN_SPACING_M: f64 = 2.0;
/// Seconds of simulated time between two `--stats` reports.
const REPORT_EVERY_S: f64 = 10.0;
/// After a MAVLink shutdown, how long the loop waits for the link thread to send the ACK.
const SHUTDOWN_FLUSH: std::time::Duration = std::time::Duration::from_millis(300);

/// Where a vehicle's link comes from.
pub enum LinkSource<'a> {
    /// Its own GCS and API endpoints on these ports.
    Own(&'a VehiclePorts),
    /// Its handle on the swarm endpoint, and the swarm's tlog.
    Swarm(LinkHandle, Option<Arc<Tlog>>),
}

/// A simulated vehicle with its UDP link.
pub struct LinkedVehicle {
    sim: SimVehicle,
    link: LinkHandle,
    api_remote: Option<SocketAddr>,
    gcs_remote: Option<SocketAddr>,
    storage: VehicleStorage,
    sent: Vec<crate::mavlink::wire::Outbound>,
    tlog: Option<Arc<Tlog>>,
    /// On the swarm: queue a tick's messages and wake the link once per tick (it packs them);
    /// on its own link: wake it per message, so each goes out in the order the tick made it
    /// (a per-tick wake let replies overtake a backlog of telemetry at speed factor 20: 2 of 50
    /// MAVSDK mission runs saw a stale position at MISSION_ITEM_REACHED, 0 of 30 per message).
    batched: bool,
}

impl LinkedVehicle {
    /// Instance `i` with local origin `origin`: its vehicle and its link (its own GCS and API
    /// endpoints, or its place on the swarm endpoint, whose one link streams PX4's "Normal" set).
    pub fn new(
        opts: &SitlOptions,
        i: u16,
        origin: GeoOrigin,
        source: LinkSource<'_>,
    ) -> Result<Self, SitlError> {
        let system_id = u8::try_from(1 + u32::from(i)).map_err(|_| SitlError::Instance(i))?;
        let data = DataDir::for_instance(&opts.data_dir, i);
        let spec = VehicleSpec {
            vehicle: opts.vehicle.clone(),
            system_id,
            params: load_params(&data, &opts.params),
            core: opts.core,
        };
        let mut sim = SimVehicle::new(&spec, origin)?;
        sim.bridge_mut().param_store = Some(ParamStore::new(data.params_path()));
        sim.bridge_mut().data_dir = Some(data.clone());
        let storage = VehicleStorage::new(data.clone(), sim.vehicle().params());
        // MAVLink FTP and log download serve the instance's data dir.
        sim.bridge_mut().set_data_dir(data.path());
        let ports = match source {
            LinkSource::Own(p) => p,
            LinkSource::Swarm(link, tlog) => {
                sim.bridge_mut().schedulers.truncate(1);
                return Ok(Self {
                    sim,
                    link,
                    api_remote: None,
                    gcs_remote: None,
                    storage,
                    sent: Vec::new(),
                    tlog,
                    batched: true,
                });
            }
        };
        let (gcs_remote, api_remote) = (ports.gcs_remote, ports.api_remote);
        let endpoints = vec![
            EndpointConfig {
                name: "gcs",
                bind: ports.gcs_bind,
                default_remote: gcs_remote,
            },
            EndpointConfig {
                name: "api",
                bind: ports.api_bind,
                default_remote: api_remote,
            },
        ];
        let signing = LinkSigning::new(opts.signing_key, Some(data.path().to_path_buf()));
        let tlog = if opts.tlog {
            Some(Arc::new(Tlog::start(data.tlog_dir())?))
        } else {
            None
        };
        let link = link::spawn_logged(endpoints, system_id, Arc::new(signing), tlog.clone())?;
        Ok(Self {
            sim,
            link,
            api_remote,
            gcs_remote,
            storage,
            sent: Vec::new(),
            tlog,
            batched: false,
        })
    }

    /// Local addresses of the GCS and API endpoints.
    pub fn local_addrs(&self) -> &[SocketAddr] {
        &self.link.local_addrs
    }

    /// One tick of `dt_s` ending at `now_s` (s): at most [`MAX_INBOUND_PER_TICK`] inbound
    /// messages (fewer while the link's replies lane is filling, see [`tick_budget`]), the
    /// vehicle step, then everything queued to the link (sent at [`LinkedVehicle::flush_link`]).
    pub fn tick(&mut self, now_s: f64, dt_s: f64) {
        let link = &self.link;
        let (inbound, params) = tick_budget(link.reply_room());
        self.sim.bridge_mut().param_streams.room = params;
        self.sim.set_link_signed(link.signing.is_active());
        let messages = std::iter::from_fn(|| link.recv()).take(inbound);
        self.sim.tick(now_s, dt_s, messages);
        self.sent.clear();
        self.sent.extend(self.sim.drain_outbound());
        let save_now = std::mem::take(&mut self.sim.bridge_mut().save_requested);
        self.storage
            .after_tick(&self.sim, now_s, &self.sent, save_now);
        for o in self.sent.drain(..) {
            // Bounded lanes: telemetry drops its oldest, replies count an overflow.
            if self.batched {
                self.link.queue(o);
            } else {
                self.link.send(o);
            }
        }
    }

    /// Wake the link thread for what the last [`LinkedVehicle::tick`] queued (the loop calls it
    /// once every vehicle has ticked).
    pub fn flush_link(&self) {
        self.link.flush();
    }

    /// The vehicle's data directory side (parameters, ULogs).
    pub fn storage(&self) -> &VehicleStorage {
        &self.storage
    }

    /// This vehicle's entry in the ready file (instance `i`).
    pub fn ready_entry(&self, i: u16) -> ReadyVehicle {
        let a = self.local_addrs();
        let gcs = a.first().copied().unwrap_or(([0, 0, 0, 0], 0).into());
        let api = a.get(1).copied().unwrap_or(gcs);
        let (gcs_url, gcs_mavsdk_url, gcs_pymavlink_url) = ready::urls(gcs);
        let (api_url, mavsdk_url, pymavlink_url) = ready::urls(api);
        let data = self.storage.data();
        ReadyVehicle {
            instance: u32::from(i),
            sysid: self.sim.bridge().system_id,
            gcs_port: gcs.port(),
            api_port: api.port(),
            gcs_url,
            api_url,
            mavsdk_url,
            pymavlink_url,
            gcs_mavsdk_url,
            gcs_pymavlink_url,
            data_dir: ready::absolute(data.path()),
            ulog_dir: ready::absolute(&data.log_dir()),
            tlog_path: self
                .tlog
                .as_ref()
                .map(|t| ready::absolute(&t.current_path())),
        }
    }
}

/// Back-pressure, from the free `room` of the link's replies lane (messages): how many inbound
/// messages this tick may handle and how many PARAM_VALUEs the list streams may send. Half the
/// room goes to each, so the replies they cause fit and replies are never dropped; what waits
/// stays in the bounded inbound queue (drop-newest, counted).
pub fn tick_budget(room: usize) -> (usize, usize) {
    let half = room / 2;
    ((half / REPLIES_PER_INBOUND).min(MAX_INBOUND_PER_TICK), half)
}

/// The local origin of instance `i`: `home` moved [`SPAWN_SPACING_M`] i east (PX4: each instance
/// has its own EKF origin at its spawn point), at home's altitude.
pub fn instance_origin(home: &GeoOrigin, i: u16) -> GeoOrigin {
    let spawn_e = SPAWN_SPACING_M * f64::from(i);
    let (lat, lon, _) = home.to_geodetic(0.0, spawn_e, 0.0);
    GeoOrigin {
        lat_deg: lat,
        lon_deg: lon,
        alt_amsl_m: home.alt_amsl_m,
    }
}

/// Run the SITL until killed (or `duration_s`).
pub fn run_sitl(opts: &SitlOptions) -> Result<LoopStats, SitlError> {
    let plan = opts.validate()?;
    let mut vehicles = Vec::new();
    let mut swarm = match opts.swarm {
        Some(bind) => Some(start_swarm(opts, bind)?),
        None => None,
    };
    for k in 0..opts.vehicles {
        // Spawn point by instance number, so one process per vehicle (--instance) and one
        // process for all (--vehicles) put instance i at the same place.
        let i = opts.instance + k;
        let source = match (&mut swarm, plan.vehicles.get(usize::from(k))) {
            (Some((sw, tlog)), _) if !sw.handles.is_empty() => {
                LinkSource::Swarm(sw.handles.remove(0), tlog.clone())
            }
            (None, Some(ports)) => LinkSource::Own(ports),
            _ => return Err(SitlError::Instance(i)),
        };
        vehicles.push(LinkedVehicle::new(
            opts,
            i,
            instance_origin(&opts.home, i),
            source,
        )?);
    }
    let swarm_addr = swarm.as_ref().map(|(s, _)| s.local_addr);
    print_banner(opts, &vehicles, swarm_addr);
    let stop = stop_on_signal();
    let dt = 1.0 / opts.rate_hz;
    let mut pacer = Pacer::new(dt, opts.speed_factor);
    let nominal_s = pacer.period().as_secs_f64();
    let mut stats = LoopStats::default();
    let timing = TimingStart::now();
    let mut last = Instant::now();
    let mut next_report = REPORT_EVERY_S;
    let mut k: u64 = 0;
    loop {
        k += 1;
        let now_s = k as f64 * dt;
        for v in vehicles.iter_mut() {
            v.tick(now_s, dt);
        }
        for v in &vehicles {
            v.flush_link();
        }
        if k == 1 {
            if let Some(path) = &opts.ready_file {
                ready_info(opts, &vehicles, swarm_addr)
                    .write(path)
                    .map_err(|e| SitlError::Ready(path.clone(), e))?;
            }
        }
        if opts.duration_s.is_some_and(|d| now_s >= d) || stop.load(Ordering::Relaxed) {
            break;
        }
        // MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN p1 2 on every vehicle: exit as PX4 SITL does, after
        // the link thread had time to send the ACK.
        if vehicles.iter().all(|v| v.sim.powered_off()) {
            std::thread::sleep(SHUTDOWN_FLUSH);
            break;
        }
        if opts.stats && now_s >= next_report {
            next_report += REPORT_EVERY_S;
            report(&stats, vehicles.iter().map(|v| v.link.report()), nominal_s);
            report_signing(vehicles.iter().map(|v| &v.link.signing.stats));
            println!(
                "{}",
                timing.line(
                    pacer.ticks,
                    pacer.late_ticks,
                    pacer.resyncs,
                    now_s,
                    vehicles.len()
                )
            );
        }
        pacer.wait();
        let t = Instant::now();
        stats.record((t - last).as_secs_f64(), nominal_s);
        last = t;
    }
    if opts.stats {
        report(&stats, vehicles.iter().map(|v| v.link.report()), nominal_s);
        report_signing(vehicles.iter().map(|v| &v.link.signing.stats));
        println!(
            "{}",
            timing.line(
                pacer.ticks,
                pacer.late_ticks,
                pacer.resyncs,
                k as f64 * dt,
                vehicles.len(),
            )
        );
    }
    if let Some(path) = &opts.ready_file {
        let _ = std::fs::remove_file(path);
    }
    for v in vehicles.iter_mut() {
        v.link.signing.persist();
        v.storage.close();
        if let Some(t) = &v.tlog {
            t.sync();
        }
    }
    Ok(stats)
}

/// The swarm endpoint for `opts.vehicles` vehicles on `bind`, with one tlog for all in the first
/// instance's data directory.
fn start_swarm(
    opts: &SitlOptions,
    bind: SocketAddr,
) -> Result<(Swarm, Option<Arc<Tlog>>), SitlError> {
    let ids: Vec<u8> = (0..opts.vehicles)
        .map(|k| u8::try_from(1 + u32::from(opts.instance) + u32::from(k)))
        .collect::<Result<_, _>>()
        .map_err(|_| SitlError::Instance(opts.instance))?;
    let tlog = if opts.tlog {
        let data = DataDir::for_instance(&opts.data_dir, opts.instance);
        data.create()?;
        Some(Arc::new(Tlog::start(data.tlog_dir())?))
    } else {
        None
    };
    let sw = spawn_swarm(bind, &ids, tlog.clone())?;
    Ok((sw, tlog))
}

/// The ready file's contents for `vehicles` (instances from `opts.instance` on).
fn ready_info(
    opts: &SitlOptions,
    vehicles: &[LinkedVehicle],
    swarm: Option<SocketAddr>,
) -> ReadyInfo {
    ReadyInfo {
        pid: std::process::id(),
        core: opts.core.name(),
        vehicles: vehicles
            .iter()
            .zip(opts.instance..)
            .map(|(v, i)| v.ready_entry(i))
            .collect(),
        swarm: swarm.map(|a| {
            let (url, mavsdk_url, pymavlink_url) = ready::urls(a);
            ReadySwarm {
                port: a.port(),
                url,
                mavsdk_url,
                pymavlink_url,
                sysids: vehicles.iter().map(|v| v.sim.bridge().system_id).collect(),
            }
        }),
        speed_factor: opts.speed_factor,
        rate_hz: opts.rate_hz,
    }
}

/// A flag set by SIGINT or SIGTERM, so the loop ends cleanly (ULogs closed, parameters on disk,
/// tlogs flushed). Without a handler thread (it could not start) the signals kill as before.
fn stop_on_signal() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let spawned = std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            let Ok(rt) = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
            else {
                return;
            };
            rt.block_on(async move {
                use tokio::signal::unix::{signal, SignalKind};
                let (Ok(mut int), Ok(mut term)) = (
                    signal(SignalKind::interrupt()),
                    signal(SignalKind::terminate()),
                ) else {
                    return;
                };
                tokio::select! {
                    _ = int.recv() => {}
                    _ = term.recv() => {}
                }
                flag.store(true, Ordering::Relaxed);
            });
        });
    if spawned.is_err() {
        eprintln!("octolink: warning: no signal handler; SIGINT ends the process at once");
    }
    stop
}

fn print_banner(opts: &SitlOptions, vehicles: &[LinkedVehicle], swarm: Option<SocketAddr>) {
    println!(
        "Octolink SITL: {} vehicle(s), {} Hz, speed factor {}, {} controller core",
        vehicles.len(),
        opts.rate_hz,
        opts.speed_factor,
        opts.core
    );
    if let Some(a) = swarm {
        let (_, m, p) = ready::urls(a);
        let ids = |v: Option<&LinkedVehicle>| v.map_or(0, |v| v.sim.bridge().system_id);
        println!(
            "  swarm on UDP {a}: sysids {}..={} (instances {}..), one link for all (PX4 Normal streams)",
            ids(vehicles.first()),
            ids(vehicles.last()),
            opts.instance
        );
        println!("    MAVSDK:    Mavsdk(...).add_any_connection(\"{m}\"), then systems()");
        println!("    pymavlink: mavutil.mavlink_connection(\"{p}\"), filter by get_srcSystem()");
        use std::io::Write;
        let _ = std::io::stdout().flush();
        return;
    }
    for (k, v) in vehicles.iter().enumerate() {
        let a = v.local_addrs();
        let api = a.get(1).map_or(0, SocketAddr::port);
        let gcs = a.first().map_or(0, SocketAddr::port);
        let i = u32::from(opts.instance) + k as u32;
        let to = |r: Option<SocketAddr>| r.map_or("whoever speaks first".into(), |a| a.to_string());
        println!(
            "  instance {i}: sysid {} | GCS link on UDP {gcs} (sends to {}: QGroundControl, MAVProxy) | API link on UDP {api} (sends to {})",
            v.sim.bridge().system_id, to(v.gcs_remote), to(v.api_remote)
        );
        if v.link.signing.is_active() {
            println!("    MAVLink 2 signing: on (unsigned and wrongly signed frames are dropped)");
        }
        match v.api_remote {
            Some(r) => {
                let remote = r.port();
                println!(
                    "    MAVSDK:    Mavsdk(...).add_any_connection(\"udpin://0.0.0.0:{remote}\")"
                );
                println!("    pymavlink: mavutil.mavlink_connection(\"udpin:0.0.0.0:{remote}\")");
            }
            None => {
                println!("    MAVSDK:    System().connect(\"udpout://127.0.0.1:{api}\")");
                println!("    pymavlink: mavutil.mavlink_connection(\"udpout:127.0.0.1:{api}\")");
            }
        }
    }
    use std::io::Write;
    let _ = std::io::stdout().flush();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mavlink::transport::queues::REPLY_CAPACITY;

    #[test]
    fn tick_budget_leaves_room_for_every_reply() {
        // An empty lane: the full inbound budget.
        let (inbound, params) = tick_budget(REPLY_CAPACITY);
        assert_eq!(inbound, MAX_INBOUND_PER_TICK);
        assert!(inbound * REPLIES_PER_INBOUND + params <= REPLY_CAPACITY);
        // A filling lane: less of both, never more replies than room.
        for room in [0, 1, 7, 100, 1000] {
            let (i, p) = tick_budget(room);
            assert!(i * REPLIES_PER_INBOUND + p <= room, "{room}");
        }
        assert_eq!(tick_budget(0), (0, 0));
    }
}
