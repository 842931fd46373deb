//! What a SITL vehicle keeps in its data directory while it flies (`docs/storage.md`,
//! `docs/logging.md`): its parameters (loaded at start, saved on every change by a background
//! saver, `MAV_CMD_PREFLIGHT_STORAGE` in the bridge) and its ULogs (one per arming with
//! SDLOG_MODE 0, from boot with 1 and 2), fed after each tick with the samples of
//! [`super::ulog_topics`] and the STATUSTEXTs the vehicle sent. The tlog lives in the link
//! ([`crate::mavlink::transport`]). May use the vehicle, the storage wing and the wire types.

use super::ulog_topics::{self, StatusTimes};
use super::vehicle::SimVehicle;
use crate::mavlink::wire::{OutMsg, Outbound};
use crate::storage::datadir::{utc_stamp, DataDir};
use crate::storage::params::{sitl_defaults, ParamSaver, ParamStore};
use crate::storage::ulog::{topics, LogLevel, UlogWriter, SYS_NAME};
use crate::storage::writer::Prune;
use ::mavlink::dialects::common::{MavMessage, MavSeverity};
use firmware::params::{ParamType, Params};
use std::path::PathBuf;

/// ULog files kept in `log/` (the oldest are removed when a new one opens).
pub const KEEP_ULOGS: usize = 50;
/// Largest ULog file, bytes: at this size the file is closed (with a logged message saying so)
/// and the next one opens at the next arming. `log/` thus never passes 50 x 256 MiB.
pub const MAX_ULOG_BYTES: u64 = 256 * 1024 * 1024;
/// Rate of the slow topics (status, battery, land detector, failsafe flags), Hz.
pub const SLOW_RATE_HZ: f64 = 10.0;

/// The data directory side of one vehicle.
pub struct VehicleStorage {
    data: DataDir,
    saver: Option<ParamSaver>,
    saved: Params,
    ulog: Option<UlogWriter>,
    /// SDLOG_MODE in force (read at start and at each disarm).
    mode: i32,
    files: u32,
    times: StatusTimes,
    next_fast_s: f64,
    next_slow_s: f64,
    armed: bool,
    /// ULog files written (closed or open), in order.
    pub written: Vec<PathBuf>,
}

/// Which parameters a data directory gives a vehicle at start: `defaults` with the stored values
/// applied (a corrupt file is reported, set aside, and the defaults are used).
pub fn load_params(data: &DataDir, defaults: &Params) -> Params {
    let store = ParamStore::new(data.params_path());
    match store.load() {
        Ok((stored, n)) => {
            if n > 0 {
                println!("    parameters: {n} loaded from {}", store.path().display());
            }
            let base = sitl_defaults();
            let mut p = *defaults;
            for i in 0..Params::count() {
                if stored.get(i) != base.get(i) {
                    if let (Some(d), Some(v)) = (Params::def(i), stored.get(i)) {
                        let _ = p.set_index(i, v, d.ty);
                    }
                }
            }
            p
        }
        Err(e) => {
            eprintln!("octolink: warning: {e}; parameters at their defaults");
            *defaults
        }
    }
}

impl VehicleStorage {
    /// The storage of `data` for a vehicle whose parameters are now `params` (as loaded).
    pub fn new(data: DataDir, params: &Params) -> Self {
        if let Err(e) = data.create() {
            eprintln!(
                "octolink: warning: cannot create data directory {}: {e}",
                data.path().display()
            );
        }
        let saver = ParamSaver::spawn(ParamStore::new(data.params_path()))
            .map_err(|e| eprintln!("octolink: warning: parameter saver: {e}"))
            .ok();
        Self {
            data,
            saver,
            saved: *params,
            ulog: None,
            mode: params.sdlog_mode(),
            files: 0,
            times: StatusTimes::default(),
            next_fast_s: 0.0,
            next_slow_s: 0.0,
            armed: false,
            written: Vec::new(),
        }
    }

    /// The data directory.
    pub fn data(&self) -> &DataDir {
        &self.data
    }

    fn open_ulog(&mut self, sim: &SimVehicle, now_s: f64) {
        self.files += 1;
        let name = format!(
            "{}_{}.ulg",
            utc_stamp(crate::storage::atomic::unix_s()),
            self.files
        );
        let path = self.data.log_dir().join(name);
        crate::storage::writer::prune_now(&Prune {
            dir: self.data.log_dir(),
            suffix: ".ulg",
            keep: KEEP_ULOGS.saturating_sub(1),
        });
        let ver = env!("CARGO_PKG_VERSION");
        let sys = sim.bridge().system_id.to_string();
        let info = [
            ("sys_name", SYS_NAME),
            ("ver_sw", ver),
            ("ver_hw", "OCTOLINK_SITL"),
            ("sys_uuid", sys.as_str()),
        ];
        match UlogWriter::create(
            &path,
            us(now_s),
            &info,
            sim.vehicle().params(),
            &topics::ALL,
        ) {
            Ok(w) => {
                self.written.push(path);
                self.ulog = Some(w);
                self.next_fast_s = now_s;
                self.next_slow_s = now_s;
                self.times.last = None;
            }
            Err(e) => eprintln!(
                "octolink: warning: cannot start ULog {}: {e}",
                path.display()
            ),
        }
    }

    /// After a tick at `now_s` (s since boot): save changed parameters (or all of them when
    /// `save_now`: a PREFLIGHT_STORAGE save), open or close the ULog by SDLOG_MODE, log the
    /// samples due and the STATUSTEXTs among `sent`.
    pub fn after_tick(&mut self, sim: &SimVehicle, now_s: f64, sent: &[Outbound], save_now: bool) {
        let params = *sim.vehicle().params();
        if save_now && params == self.saved {
            if let Some(s) = &self.saver {
                s.save(params);
            }
        }
        if params != self.saved {
            if let Some(w) = self.ulog.as_mut() {
                for i in 0..Params::count() {
                    if params.get(i) != self.saved.get(i) {
                        if let (Some(d), Some(v)) = (Params::def(i), params.get(i)) {
                            w.parameter(d.name(), d.ty == ParamType::I32, v);
                        }
                    }
                }
            }
            self.saved = params;
            if let Some(s) = &self.saver {
                s.save(params);
            }
        }
        let armed = sim.vehicle().commander().armed();
        let boot_start = self.files == 0 && (self.mode == 1 || self.mode == 2);
        if self.ulog.is_none() && (boot_start || (armed && !self.armed && self.mode == 0)) {
            self.open_ulog(sim, now_s);
        }
        let disarmed = self.armed && !armed;
        self.armed = armed;
        self.log_samples(sim, now_s, sent);
        if disarmed {
            if self.mode != 2 {
                if let Some(w) = self.ulog.take() {
                    w.close();
                }
            }
            self.mode = params.sdlog_mode();
        }
    }

    fn log_samples(&mut self, sim: &SimVehicle, now_s: f64, sent: &[Outbound]) {
        let Some(w) = self.ulog.as_mut() else {
            return;
        };
        let ts = us(now_s);
        for o in sent {
            if let OutMsg::Msg(MavMessage::STATUSTEXT(t)) = &o.msg {
                let bytes: [u8; 50] = t.text.into();
                let text = bytes.split(|b| *b == 0).next().unwrap_or(&[]);
                w.log(level(t.severity), ts, &String::from_utf8_lossy(text));
            }
        }
        if w.stats().bytes.load(std::sync::atomic::Ordering::Relaxed) >= MAX_ULOG_BYTES {
            w.log(
                LogLevel::Warning,
                ts,
                "Log size limit reached, logging stopped",
            );
            eprintln!(
                "octolink: warning: {} reached {MAX_ULOG_BYTES} bytes; closed",
                w.path().display()
            );
            if let Some(w) = self.ulog.take() {
                w.close();
            }
            return;
        }
        let changed = self.times.update(sim, ts);
        let rate = sim.vehicle().params().oct_log_rate_hz().max(1.0);
        // Half a tick of slack so a rate that divides the loop rate samples every k-th tick.
        if now_s + 1e-7 >= self.next_fast_s {
            self.next_fast_s = (self.next_fast_s + 1.0 / rate).max(now_s);
            for (topic, rec) in ulog_topics::fast(sim, ts) {
                w.data(topic, rec);
            }
            for (topic, rec) in super::ulog_estimation::estimation(sim, ts) {
                w.data(topic, rec);
            }
        }
        if now_s + 1e-7 >= self.next_slow_s {
            self.next_slow_s = (self.next_slow_s + 1.0 / SLOW_RATE_HZ).max(now_s);
            for (topic, rec) in ulog_topics::slow(sim, now_s, ts, &self.times) {
                w.data(topic, rec);
            }
        } else if changed {
            let (topic, rec) = ulog_topics::status(sim, ts, &self.times);
            w.data(topic, rec);
        }
    }

    /// At shutdown: close the ULog and wait until the parameters are on disk.
    pub fn close(&mut self) {
        if let Some(w) = self.ulog.take() {
            w.close();
        }
        if let Some(s) = self.saver.take() {
            s.flush();
        }
    }
}

/// µs since boot of `now_s`, the clock of every ULog timestamp (as telemetry's `time_usec`).
fn us(now_s: f64) -> u64 {
    (now_s * 1e6).round() as u64
}

/// ULog level of a STATUSTEXT severity (both are syslog levels).
fn level(s: MavSeverity) -> LogLevel {
    match s {
        MavSeverity::MAV_SEVERITY_EMERGENCY => LogLevel::Emergency,
        MavSeverity::MAV_SEVERITY_ALERT => LogLevel::Alert,
        MavSeverity::MAV_SEVERITY_CRITICAL => LogLevel::Critical,
        MavSeverity::MAV_SEVERITY_ERROR => LogLevel::Error,
        MavSeverity::MAV_SEVERITY_WARNING => LogLevel::Warning,
        MavSeverity::MAV_SEVERITY_NOTICE => LogLevel::Notice,
        MavSeverity::MAV_SEVERITY_INFO => LogLevel::Info,
        MavSeverity::MAV_SEVERITY_DEBUG => LogLevel::Debug,
    }
}
