//! The errors of the real-time SITL ([`SitlError`]): building a vehicle (plant parameters, system
//! id) and binding its MAVLink endpoints. May use the standard library only.

use std::fmt;

/// Why the SITL could not start (or had to stop).
#[derive(Debug)]
pub enum SitlError {
    /// The plant refused its parameters (message from `physics::plant`).
    Plant(String),
    /// Instance number too large for a MAVLink system id (1 + instance must be < 256).
    Instance(u16),
    /// A MAVLink endpoint could not be bound or its thread started.
    Link(std::io::Error),
    /// Options that cannot work together (vehicle count, system ids, ports, ready file); found
    /// before anything is bound, exit 2.
    Usage(String),
    /// The ready file could not be written.
    Ready(std::path::PathBuf, std::io::Error),
}

impl fmt::Display for SitlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SitlError::Plant(e) => write!(f, "plant: {e}"),
            SitlError::Instance(_) => write!(f, "instance must be < 255"),
            SitlError::Link(e) => write!(f, "{e}"),
            SitlError::Usage(e) => write!(f, "{e}"),
            SitlError::Ready(p, e) => write!(f, "cannot write the ready file {}: {e}", p.display()),
        }
    }
}

impl std::error::Error for SitlError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SitlError::Link(e) | SitlError::Ready(_, e) => Some(e),
            _ => None,
        }
    }
}

impl From<std::io::Error> for SitlError {
    fn from(e: std::io::Error) -> Self {
        SitlError::Link(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_are_those_of_the_old_strings() {
        assert_eq!(
            SitlError::Instance(300).to_string(),
            "instance must be < 255"
        );
        assert_eq!(
            SitlError::Plant("bad mass".into()).to_string(),
            "plant: bad mass"
        );
        let io = std::io::Error::new(std::io::ErrorKind::AddrInUse, "cannot bind gcs link");
        let e = SitlError::from(io);
        assert_eq!(e.to_string(), "cannot bind gcs link");
        assert!(std::error::Error::source(&e).is_some());
    }
}
