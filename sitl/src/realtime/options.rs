//! The options of `octolink sitl` ([`SitlOptions`]) and the checks made on them before anything
//! is bound ([`SitlOptions::validate`]: vehicle count, system id space, port plan, ready file).
//! May use the vehicle description, the port plan, the ready file and geo.

use super::error::SitlError;
use super::ports::{PortPlan, PortRequest};
use super::ready;
use super::spec::VehicleDescription;
use crate::mavlink::geo::GeoOrigin;
use crate::physics::core::Scalar;
use firmware::params::Params;
use std::net::SocketAddr;
use std::path::PathBuf;

/// Highest MAVLink system id a vehicle gets (255 is the ground station's by convention).
pub const MAX_SYSID: u8 = 254;

/// Options of `octolink sitl`.
#[derive(Clone, Debug)]
pub struct SitlOptions {
    /// Every vehicle's nominal model and true plant (`--airframe` preset or `--vehicle` file).
    pub vehicle: VehicleDescription,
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
    /// MAVLink 2 signing key from `--signing-key` (wins over a stored one), see
    /// `docs/security-signing.md`.
    pub signing_key: Option<[u8; 32]>,
    /// Root of the per-instance data dirs: instance i keeps its state in `data_dir/<i>`
    /// (parameters, ULogs, tlogs, signing record; `docs/storage.md`).
    pub data_dir: PathBuf,
    /// Write a tlog of every frame in and out (`--no-tlog` turns it off; `docs/logging.md`).
    pub tlog: bool,
    /// Write the ready file here once every vehicle accepts commands ([`super::ready`]).
    pub ready_file: Option<PathBuf>,
    /// Serve every vehicle on this one UDP address instead of per-vehicle links
    /// ([`crate::mavlink::transport::swarm`]).
    pub swarm: Option<SocketAddr>,
    /// Which controller core flies every vehicle (`--core f64|f32`, docs/scalar.md).
    pub core: Scalar,
}

impl SitlOptions {
    /// The port request of these options.
    pub fn port_request(&self) -> PortRequest {
        PortRequest {
            instance: self.instance,
            vehicles: self.vehicles,
            gcs_port: self.gcs_port,
            api_port: self.api_port,
            gcs_remote: self.gcs_remote,
            api_remote: self.api_remote,
        }
    }

    /// Check what can be checked before anything is bound: the vehicle count, the system id
    /// space, the port plan, the ready file's directory. Errors are [`SitlError::Usage`].
    pub fn validate(&self) -> Result<PortPlan, SitlError> {
        if self.vehicles == 0 {
            return Err(SitlError::Usage(
                "--vehicles must be at least 1, got 0".into(),
            ));
        }
        let last_sysid = u32::from(self.instance) + u32::from(self.vehicles);
        if last_sysid > u32::from(MAX_SYSID) {
            return Err(SitlError::Usage(format!(
                "--instance {} --vehicles {} needs MAVLink system ids up to {last_sysid}, but \
                 vehicles have ids 1..={MAX_SYSID} (one byte; 255 is the ground station's): at \
                 most {MAX_SYSID} vehicles in one process or swarm",
                self.instance, self.vehicles
            )));
        }
        let plan = if self.swarm.is_some() {
            PortPlan { vehicles: vec![] }
        } else {
            PortPlan::new(&self.port_request()).map_err(|e| SitlError::Usage(e.to_string()))?
        };
        if let Some(path) = &self.ready_file {
            ready::prepare(path).map_err(SitlError::Usage)?;
        }
        Ok(plan)
    }
}
