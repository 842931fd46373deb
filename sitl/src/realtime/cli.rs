//! The value parsers of `octolink sitl`'s options (`--home`, `--speed-factor`), for clap: errors
//! are strings because clap prints them. May use the MAVLink wing's geodesy and the core's
//! [`Scalar`] only.

use crate::mavlink::geo::GeoOrigin;
use crate::physics::core::Scalar;

/// `--core f64|f32`: which controller core flies (docs/scalar.md).
pub fn parse_core(s: &str) -> Result<Scalar, String> {
    Scalar::from_name(s).ok_or_else(|| {
        format!(
            "must be one of {} (the scalar of the controller core), got {s:?}",
            Scalar::NAMES.join(", ")
        )
    })
}

/// `--home LAT,LON,ALT` (deg, deg, m AMSL). Errors are strings because clap's value parser
/// prints them.
pub fn parse_home(s: &str) -> Result<GeoOrigin, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!(
            "expected LAT,LON,ALT (deg, deg, m AMSL), got {s:?}"
        ));
    }
    let num = |name: &str, v: &str| -> Result<f64, String> {
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("{name} must be a finite number, got {v:?}"))
    };
    let home = GeoOrigin {
        lat_deg: num("LAT", parts[0])?,
        lon_deg: num("LON", parts[1])?,
        alt_amsl_m: num("ALT", parts[2])?,
    };
    if !(-90.0..=90.0).contains(&home.lat_deg) {
        return Err(format!("LAT must be in [-90, 90], got {}", home.lat_deg));
    }
    if !(-180.0..=180.0).contains(&home.lon_deg) {
        return Err(format!("LON must be in [-180, 180], got {}", home.lon_deg));
    }
    Ok(home)
}

/// `--speed-factor F`: simulated seconds per wall-clock second, finite and > 0.
pub fn parse_speed_factor(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(f) if f.is_finite() && f > 0.0 => Ok(f),
        _ => Err(format!("must be a number > 0 (1.0 = real time), got {s:?}")),
    }
}

/// `--vehicles N`: at least 1 (the upper bound is the system id space or, with `--swarm`, the
/// machine; checked with the other options).
pub fn parse_vehicles(s: &str) -> Result<u16, String> {
    match s.parse::<u32>() {
        Ok(0) => Err("must be at least 1 (a SITL flies one or more vehicles), got 0".into()),
        Ok(n) => u16::try_from(n).map_err(|_| {
            format!("{n} is more than MAVLink's system ids allow (vehicles have ids 1..=254)")
        }),
        Err(_) => Err(format!("must be a whole number >= 1, got {s:?}")),
    }
}

/// `--gcs-port P` / `--api-port P`: a UDP port 0..=65535, 0 for an ephemeral port.
pub fn parse_port(s: &str) -> Result<u16, String> {
    s.parse::<u16>().map_err(|_| {
        format!("must be a UDP port in 0..=65535 (0 = an ephemeral port the OS picks), got {s:?}")
    })
}

/// `--swarm udp:HOST:PORT` (also `udp://HOST:PORT` or `HOST:PORT`): the one UDP address all
/// vehicles are served on. HOST is an IP address or a name that resolves (the first address
/// wins); PORT 0 is an ephemeral port.
pub fn parse_swarm(s: &str) -> Result<std::net::SocketAddr, String> {
    use std::net::ToSocketAddrs;
    let rest = s
        .strip_prefix("udp://")
        .or_else(|| s.strip_prefix("udp:"))
        .unwrap_or(s);
    if rest.contains("://") || rest.starts_with("tcp:") {
        return Err(format!(
            "only UDP is served: expected udp:HOST:PORT, got {s:?}"
        ));
    }
    rest.to_socket_addrs()
        .ok()
        .and_then(|mut a| a.next())
        .ok_or_else(|| format!("expected udp:HOST:PORT (e.g. udp:127.0.0.1:14550), got {s:?}"))
}
