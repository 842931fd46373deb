//! The UDP port plan of `octolink sitl` ([`PortPlan`]): which ports every vehicle binds and where
//! it sends first, and the checks that refuse a plan whose vehicles would hear each other.
//!
//! - Default (PX4 SITL scheme): instance i binds GCS 18570+i (sends to 14550) and API 14580+i
//!   (sends to 14540+i).
//! - `--gcs-port P` / `--api-port P` (P > 0): vehicle k of the process binds P+k.
//! - Port 0: every vehicle binds its own ephemeral port and has no a-priori remote (it answers
//!   whoever speaks first), unless `--gcs-remote` / `--api-remote` names one.
//! - A plan in which one vehicle's remote is another's (or its own) bound port, or two vehicles
//!   bind the same port, is refused ([`PortError`]): from 41 vehicles on, instance i's API remote
//!   14540+i is instance (i-40)'s API port, and the vehicles would receive each other's telemetry.
//!   `--swarm` serves any number of vehicles on one port instead.
//!
//! May use the standard library only.

use std::collections::HashMap;
use std::fmt;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};

/// PX4 SITL: the GCS link of instance i binds this + i.
pub const GCS_BIND_BASE: u16 = 18570;
/// PX4 SITL: the API (offboard) link of instance i binds this + i.
pub const API_BIND_BASE: u16 = 14580;
/// PX4 SITL: the API link of instance i sends to this + i.
pub const API_REMOTE_BASE: u16 = 14540;
/// PX4 SITL: every GCS link sends to this port.
pub const GCS_REMOTE_PORT: u16 = 14550;

/// The ports of one vehicle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VehiclePorts {
    /// GCS link bind address (port 0: ephemeral).
    pub gcs_bind: SocketAddr,
    /// Where the GCS link sends before a peer speaks (`None`: nowhere).
    pub gcs_remote: Option<SocketAddr>,
    /// API link bind address (port 0: ephemeral).
    pub api_bind: SocketAddr,
    /// Where the API link sends before a peer speaks (`None`: nowhere).
    pub api_remote: Option<SocketAddr>,
}

/// What the user asked for (the CLI options).
#[derive(Clone, Copy, Debug, Default)]
pub struct PortRequest {
    /// First instance number.
    pub instance: u16,
    /// Number of vehicles.
    pub vehicles: u16,
    /// `--gcs-port` (0: ephemeral).
    pub gcs_port: Option<u16>,
    /// `--api-port` (0: ephemeral).
    pub api_port: Option<u16>,
    /// `--gcs-remote` of the first vehicle (vehicle k adds k to the port).
    pub gcs_remote: Option<SocketAddr>,
    /// `--api-remote` of the first vehicle (vehicle k adds k to the port).
    pub api_remote: Option<SocketAddr>,
}

/// Why a port plan is refused.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PortError {
    /// A port of vehicle `instance` would pass 65535.
    Overflow {
        /// Instance number.
        instance: u32,
        /// Which link ("gcs", "api").
        link: &'static str,
    },
    /// The remote of `sender`'s `link` is a port bound by `receiver`.
    Collision {
        /// Instance whose link sends there.
        sender: u32,
        /// Its link.
        link: &'static str,
        /// The port.
        port: u16,
        /// Instance that binds it.
        receiver: u32,
    },
    /// Two vehicles would bind the same port.
    DuplicateBind {
        /// The port.
        port: u16,
        /// First instance binding it.
        first: u32,
        /// Second instance binding it.
        second: u32,
    },
}

impl fmt::Display for PortError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const HINT: &str = "use --swarm udp:HOST:PORT to serve all vehicles on one port, \
                            or ephemeral ports (--gcs-port 0 --api-port 0)";
        match self {
            PortError::Overflow { instance, link } => {
                write!(
                    f,
                    "the {link} port of instance {instance} would pass 65535; {HINT}"
                )
            }
            PortError::Collision {
                sender,
                link,
                port,
                receiver,
            } => write!(
                f,
                "the {link} link of instance {sender} would send to UDP {port}, which instance \
                 {receiver} binds: the vehicles would receive each other's telemetry (PX4's port \
                 scheme collides from 41 vehicles on); {HINT}"
            ),
            PortError::DuplicateBind {
                port,
                first,
                second,
            } => write!(
                f,
                "instances {first} and {second} would both bind UDP {port}; {HINT}"
            ),
        }
    }
}

impl std::error::Error for PortError {}

/// Every vehicle's ports, checked.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PortPlan {
    /// Ports of vehicle k of the process (instance `instance + k`).
    pub vehicles: Vec<VehiclePorts>,
}

const ANY: IpAddr = IpAddr::V4(Ipv4Addr::UNSPECIFIED);
const LOCALHOST: IpAddr = IpAddr::V4(Ipv4Addr::LOCALHOST);

fn port_of(
    over: Option<u16>,
    base: u16,
    i: u32,
    k: u32,
    link: &'static str,
) -> Result<u16, PortError> {
    let p = match over {
        Some(0) => return Ok(0),
        Some(p) => u32::from(p) + k,
        None => u32::from(base) + i,
    };
    u16::try_from(p).map_err(|_| PortError::Overflow { instance: i, link })
}

fn remote_of(
    over: Option<SocketAddr>,
    bind_port: Option<u16>,
    default: Option<u32>,
    i: u32,
    k: u32,
    link: &'static str,
) -> Result<Option<SocketAddr>, PortError> {
    let port = match (over, bind_port, default) {
        (Some(a), _, _) => u32::from(a.port()) + k,
        // Ephemeral bind: no a-priori partner.
        (None, Some(0), _) => return Ok(None),
        (None, _, Some(p)) => p,
        (None, _, None) => return Ok(None),
    };
    let ip = over.map_or(LOCALHOST, |a| a.ip());
    u16::try_from(port)
        .map(|p| Some(SocketAddr::new(ip, p)))
        .map_err(|_| PortError::Overflow { instance: i, link })
}

fn is_local(ip: IpAddr) -> bool {
    ip.is_loopback() || ip.is_unspecified()
}

impl PortPlan {
    /// The plan for `req`, refused if a port overflows, two vehicles bind one port, or a
    /// vehicle's remote on this machine is a port a vehicle binds.
    pub fn new(req: &PortRequest) -> Result<Self, PortError> {
        let mut vehicles = Vec::with_capacity(usize::from(req.vehicles));
        for k in 0..u32::from(req.vehicles) {
            let i = u32::from(req.instance) + k;
            let gcs = port_of(req.gcs_port, GCS_BIND_BASE, i, k, "gcs")?;
            let api = port_of(req.api_port, API_BIND_BASE, i, k, "api")?;
            let api_default = u32::from(API_REMOTE_BASE) + i;
            vehicles.push(VehiclePorts {
                gcs_bind: SocketAddr::new(ANY, gcs),
                gcs_remote: remote_of(
                    req.gcs_remote,
                    req.gcs_port,
                    Some(u32::from(GCS_REMOTE_PORT)),
                    i,
                    k,
                    "gcs",
                )?,
                api_bind: SocketAddr::new(ANY, api),
                api_remote: remote_of(
                    req.api_remote,
                    req.api_port,
                    Some(api_default),
                    i,
                    k,
                    "api",
                )?,
            });
        }
        let plan = Self { vehicles };
        plan.check(req.instance)?;
        Ok(plan)
    }

    fn check(&self, instance: u16) -> Result<(), PortError> {
        let inst = |k: usize| u32::from(instance) + k as u32;
        let mut bound: HashMap<u16, u32> = HashMap::new();
        for (k, v) in self.vehicles.iter().enumerate() {
            for port in [v.gcs_bind.port(), v.api_bind.port()] {
                if port == 0 {
                    continue;
                }
                if let Some(first) = bound.insert(port, inst(k)) {
                    return Err(PortError::DuplicateBind {
                        port,
                        first,
                        second: inst(k),
                    });
                }
            }
        }
        for (k, v) in self.vehicles.iter().enumerate() {
            for (link, remote) in [("gcs", v.gcs_remote), ("api", v.api_remote)] {
                let Some(r) = remote.filter(|r| is_local(r.ip())) else {
                    continue;
                };
                if let Some(&receiver) = bound.get(&r.port()) {
                    return Err(PortError::Collision {
                        sender: inst(k),
                        link,
                        port: r.port(),
                        receiver,
                    });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(vehicles: u16) -> PortRequest {
        PortRequest {
            vehicles,
            ..PortRequest::default()
        }
    }

    #[test]
    fn the_px4_scheme_holds_up_to_40_vehicles_and_names_the_collision_after() {
        let plan = PortPlan::new(&req(40)).unwrap();
        let v39 = plan.vehicles[39];
        assert_eq!(v39.gcs_bind.port(), 18609);
        assert_eq!(v39.api_bind.port(), 14619);
        assert_eq!(v39.api_remote.unwrap().port(), 14579);
        assert_eq!(v39.gcs_remote.unwrap().port(), 14550);
        let e = PortPlan::new(&req(41)).unwrap_err();
        assert_eq!(
            e,
            PortError::Collision {
                sender: 40,
                link: "api",
                port: 14580,
                receiver: 0
            }
        );
        assert!(e.to_string().contains("--swarm"), "{e}");
        // Instance 5 onwards: 14540+45 = 14585 is instance 5's API port.
        let shifted = PortRequest {
            instance: 5,
            vehicles: 41,
            ..PortRequest::default()
        };
        assert!(matches!(
            PortPlan::new(&shifted),
            Err(PortError::Collision { sender: 45, .. })
        ));
    }

    #[test]
    fn ephemeral_ports_give_every_vehicle_its_own_and_no_remote() {
        let r = PortRequest {
            vehicles: 300,
            gcs_port: Some(0),
            api_port: Some(0),
            ..PortRequest::default()
        };
        let plan = PortPlan::new(&r).unwrap();
        assert_eq!(plan.vehicles.len(), 300);
        for v in &plan.vehicles {
            assert_eq!((v.gcs_bind.port(), v.api_bind.port()), (0, 0));
            assert_eq!((v.gcs_remote, v.api_remote), (None, None));
        }
        // An explicit remote still counts with port 0.
        let r = PortRequest {
            vehicles: 2,
            api_port: Some(0),
            api_remote: Some("127.0.0.1:30000".parse().unwrap()),
            ..PortRequest::default()
        };
        let plan = PortPlan::new(&r).unwrap();
        assert_eq!(plan.vehicles[1].api_remote.unwrap().port(), 30001);
    }

    #[test]
    fn overflowing_and_duplicate_ports_are_refused() {
        let r = PortRequest {
            vehicles: 3,
            api_port: Some(65534),
            ..PortRequest::default()
        };
        assert_eq!(
            PortPlan::new(&r).unwrap_err(),
            PortError::Overflow {
                instance: 2,
                link: "api"
            }
        );
        let r = PortRequest {
            vehicles: 2,
            gcs_port: Some(20000),
            api_port: Some(20001),
            ..PortRequest::default()
        };
        assert!(matches!(
            PortPlan::new(&r),
            Err(PortError::DuplicateBind { port: 20001, .. })
        ));
        // A remote elsewhere never collides with a local bind.
        let r = PortRequest {
            vehicles: 60,
            api_remote: Some("10.0.0.2:14580".parse().unwrap()),
            ..PortRequest::default()
        };
        assert!(PortPlan::new(&r).is_ok());
    }
}
