//! The fence (feature `geofence`): store, builder, errors and the breach verdict of each
//! step; the geometry in `polygon` and `circle`, the GF_PREDICT test point in `predict`, and
//! (with the feature `mission`) the fence against a mission plan in `plan_check`.

#[path = "circle.rs"]
mod circle;
#[cfg(feature = "mission")]
#[path = "plan_check.rs"]
mod plan_check;
#[path = "polygon.rs"]
pub mod polygon;
#[path = "predict.rs"]
mod predict;
#[cfg(test)]
#[path = "tests.rs"]
mod tests;

pub use circle::Circle;
pub use predict::{braking_distance_m, test_point_ne_m, GEOFENCE_CHECK_INTERVAL_S};

use super::{FenceStatus, Vec2};
use crate::fastmath::FastNorm;
use crate::params::Params;
use crate::{Real, Vec3};

/// Fence items (polygon vertices + circles + return point) one fence holds.
pub const FENCE_CAPACITY: usize = 64;

/// Why a fence item or a fence was refused; [`FenceError::item_error`] is the MAV_MISSION code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FenceError {
    /// More than [`FENCE_CAPACITY`] items (MAV_MISSION_NO_SPACE).
    NoSpace,
    /// A polygon vertex count (param1) below 3 or not finite (MAV_MISSION_ERROR, as PX4).
    TooFewVertices,
    /// A vertex whose count or kind differs from its polygon's first vertex (MAV_MISSION_ERROR).
    VertexCountMismatch,
    /// A polygon that ends before its vertex count (MAV_MISSION_ERROR).
    OpenPolygon,
    /// A polygon with crossing or folded edges, a repeated vertex or no area (MAV_MISSION_ERROR).
    SelfIntersecting,
    /// A circle radius that is not finite or not > 0 (MAV_MISSION_INVALID_PARAM1).
    InvalidRadius,
    /// A vertex, centre or return point that is not finite (MAV_MISSION_INVALID_PARAM5_X).
    InvalidPosition,
    /// Not a fence command (MAV_MISSION_UNSUPPORTED).
    Unsupported,
}

impl FenceError {
    /// Short reason for a STATUSTEXT.
    pub fn reason(self) -> &'static str {
        match self {
            FenceError::NoSpace => "too many fence items (max 64)",
            FenceError::TooFewVertices => "polygon with fewer than 3 vertices",
            FenceError::VertexCountMismatch => "polygon vertex count mismatch",
            FenceError::OpenPolygon => "polygon not closed (vertices missing)",
            FenceError::SelfIntersecting => "polygon self-intersecting",
            FenceError::InvalidRadius => "circle radius not positive",
            FenceError::InvalidPosition => "invalid position",
            FenceError::Unsupported => "not a fence item",
        }
    }
}

/// MAV_CMD numbers of the fence and rally items.
pub mod cmd {
    /// NAV_FENCE_RETURN_POINT.
    pub const RETURN_POINT: u16 = 5000;
    /// NAV_FENCE_POLYGON_VERTEX_INCLUSION.
    pub const POLYGON_INCLUSION: u16 = 5001;
    /// NAV_FENCE_POLYGON_VERTEX_EXCLUSION.
    pub const POLYGON_EXCLUSION: u16 = 5002;
    /// NAV_FENCE_CIRCLE_INCLUSION.
    pub const CIRCLE_INCLUSION: u16 = 5003;
    /// NAV_FENCE_CIRCLE_EXCLUSION.
    pub const CIRCLE_EXCLUSION: u16 = 5004;
    /// NAV_RALLY_POINT.
    pub const RALLY_POINT: u16 = 5100;
}

/// One fence item as the link hands it over: MAV_CMD, param1 (vertex count or radius, m) and
/// the position north-east, m, local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FenceItem {
    /// MAV_CMD (5000..=5004).
    pub command: u16,
    /// param1: the vertex count of a polygon vertex, the radius of a circle, m.
    pub param1: Real,
    /// North, east, m, local frame.
    pub ne_m: [Real; 2],
}

/// A polygon or a circle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Vertices `start..start + len` of the fence's vertex table.
    Polygon {
        /// First vertex.
        start: u8,
        /// Vertex count (>= 3).
        len: u8,
    },
    /// A circle.
    Circle(Circle),
}

/// A polygon or circle and whether the vehicle must stay inside it (inclusion) or out of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Zone {
    /// The shape.
    pub shape: Shape,
    /// Inclusion (stay inside) or exclusion (stay outside).
    pub inclusion: bool,
}

const NO_ZONE: Zone = Zone {
    shape: Shape::Polygon { start: 0, len: 0 },
    inclusion: false,
};

/// A validated fence (fixed capacity, `Copy`-free but `Clone`). Empty: no zone, no return point.
#[derive(Clone, Debug, PartialEq)]
pub struct Geofence {
    vertices: [Vec2; FENCE_CAPACITY],
    n_vertices: usize,
    zones: [Zone; FENCE_CAPACITY],
    n_zones: usize,
    return_point_ne_m: Option<Vec2>,
    opaque_id: u32,
}

impl Default for Geofence {
    fn default() -> Self {
        Self::new()
    }
}

/// The polygon being built: its kind, declared vertex count, first vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
struct OpenPolygon {
    inclusion: bool,
    count: usize,
    start: usize,
}

/// Builds a [`Geofence`] item by item (the upload), validating as it goes; [`finish`] checks the
/// whole fence. Nothing is stored in the vehicle until the caller swaps the result in.
///
/// [`finish`]: GeofenceBuilder::finish
#[derive(Clone, Debug, PartialEq)]
pub struct GeofenceBuilder {
    fence: Geofence,
    items: usize,
    open: Option<OpenPolygon>,
}

impl Default for GeofenceBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl GeofenceBuilder {
    /// No items yet.
    pub fn new() -> Self {
        Self {
            fence: Geofence::new(),
            items: 0,
            open: None,
        }
    }

    /// Add one item; a refused item leaves the builder unusable for a valid fence (the upload
    /// ends).
    pub fn push(&mut self, it: &FenceItem) -> Result<(), FenceError> {
        if self.items >= FENCE_CAPACITY {
            return Err(FenceError::NoSpace);
        }
        let p = Vec2::new(it.ne_m[0], it.ne_m[1]);
        if !p.x.is_finite() || !p.y.is_finite() {
            return Err(FenceError::InvalidPosition);
        }
        let f = &mut self.fence;
        match it.command {
            cmd::POLYGON_INCLUSION | cmd::POLYGON_EXCLUSION => {
                let inclusion = it.command == cmd::POLYGON_INCLUSION;
                // PX4: vertex_count = (uint16_t)(param1 + 0.5).
                let count = if it.param1.is_finite() && it.param1 >= 0.0 {
                    (it.param1 + 0.5) as usize
                } else {
                    0
                };
                if count < 3 {
                    return Err(FenceError::TooFewVertices);
                }
                match self.open {
                    Some(o) if o.inclusion != inclusion || o.count != count => {
                        return Err(FenceError::VertexCountMismatch);
                    }
                    Some(_) => {}
                    None => {
                        if f.n_vertices + count > FENCE_CAPACITY {
                            return Err(FenceError::NoSpace);
                        }
                        self.open = Some(OpenPolygon {
                            inclusion,
                            count,
                            start: f.n_vertices,
                        });
                    }
                }
                f.vertices[f.n_vertices] = p;
                f.n_vertices += 1;
                if let Some(o) = self.open {
                    if f.n_vertices - o.start == o.count {
                        let v = &f.vertices[o.start..f.n_vertices];
                        if !polygon::is_simple(v) {
                            return Err(FenceError::SelfIntersecting);
                        }
                        f.zones[f.n_zones] = Zone {
                            shape: Shape::Polygon {
                                start: o.start as u8,
                                len: o.count as u8,
                            },
                            inclusion: o.inclusion,
                        };
                        f.n_zones += 1;
                        self.open = None;
                    }
                }
            }
            cmd::CIRCLE_INCLUSION | cmd::CIRCLE_EXCLUSION | cmd::RETURN_POINT => {
                if self.open.is_some() {
                    return Err(FenceError::OpenPolygon);
                }
                if it.command == cmd::RETURN_POINT {
                    f.return_point_ne_m = Some(p);
                } else {
                    if !(it.param1.is_finite() && it.param1 > 0.0) {
                        return Err(FenceError::InvalidRadius);
                    }
                    f.zones[f.n_zones] = Zone {
                        shape: Shape::Circle(Circle {
                            center_ne_m: p,
                            radius_m: it.param1,
                        }),
                        inclusion: it.command == cmd::CIRCLE_INCLUSION,
                    };
                    f.n_zones += 1;
                }
            }
            _ => return Err(FenceError::Unsupported),
        }
        self.items += 1;
        Ok(())
    }

    /// The fence, if every polygon is complete; `opaque_id` is the link's CRC of the items.
    pub fn finish(mut self, opaque_id: u32) -> Result<Geofence, FenceError> {
        if self.open.is_some() {
            return Err(FenceError::OpenPolygon);
        }
        self.fence.opaque_id = opaque_id;
        Ok(self.fence)
    }
}

impl Geofence {
    /// No zones, no return point (a `const fn`: `Vehicle::empty`).
    pub const fn new() -> Self {
        Self {
            vertices: [Vec2::new(0.0, 0.0); FENCE_CAPACITY],
            n_vertices: 0,
            zones: [NO_ZONE; FENCE_CAPACITY],
            n_zones: 0,
            return_point_ne_m: None,
            opaque_id: 0,
        }
    }

    /// No zone (the return point alone does not fence anything).
    pub fn is_empty(&self) -> bool {
        self.n_zones == 0
    }

    /// The zones, in upload order.
    pub fn zones(&self) -> &[Zone] {
        self.zones.get(..self.n_zones).unwrap_or(&[])
    }

    /// The vertices of a polygon zone (empty for a circle), north-east, m.
    pub fn vertices(&self, z: &Zone) -> &[Vec2] {
        match z.shape {
            Shape::Polygon { start, len } => {
                let s = usize::from(start);
                self.vertices
                    .get(s..s.saturating_add(usize::from(len)))
                    .unwrap_or(&[])
            }
            Shape::Circle(_) => &[],
        }
    }

    /// The fence return point, north-east, m.
    pub fn return_point_ne_m(&self) -> Option<Vec2> {
        self.return_point_ne_m
    }

    /// The CRC the link computed over the uploaded items (MISSION_CURRENT fence_id); 0 empty.
    pub fn opaque_id(&self) -> u32 {
        self.opaque_id
    }

    fn zone_contains(&self, z: &Zone, p: &Vec2) -> bool {
        match z.shape {
            Shape::Polygon { .. } => polygon::contains(self.vertices(z), p),
            Shape::Circle(c) => c.contains(p),
        }
    }

    /// `p` (north-east, m) is allowed, as PX4's `Geofence::checkPolygons`: inside at least one
    /// inclusion zone (when there is any) and inside no exclusion zone.
    pub fn allows(&self, p: &Vec2) -> bool {
        let mut had_inclusion = false;
        let mut inside_inclusion = false;
        for z in self.zones() {
            if z.inclusion {
                had_inclusion = true;
                inside_inclusion |= self.zone_contains(z, p);
            } else if self.zone_contains(z, p) {
                return false;
            }
        }
        !had_inclusion || inside_inclusion
    }

    /// Evaluate the fence and GF_MAX_* at `pos_ned_m` moving at `vel_ned_m_s` (NED, m, m/s),
    /// with `home_ned_m` for the distance limits (`None`: no distance limit yet).
    pub fn status(
        &self,
        params: &Params,
        home_ned_m: Option<Vec3>,
        pos_ned_m: &Vec3,
        vel_ned_m_s: &Vec3,
    ) -> FenceStatus {
        let here = Vec2::new(pos_ned_m.x, pos_ned_m.y);
        if !here.x.is_finite() || !here.y.is_finite() {
            return FenceStatus::default();
        }
        let (hor, ver) = (params.gf_max_hor_dist_m(), params.gf_max_ver_dist_m());
        let distance_limits = home_ned_m.is_some() && (hor > 0.0 || ver > 0.0);
        if self.is_empty() && !distance_limits {
            // No zone (every point allowed) and no distance limit: the verdict below would be
            // "no breach" for every point, so the stopping point is not formed (same result).
            return FenceStatus::default();
        }
        let test = if params.gf_predict() {
            test_point_ne_m(params, &here, &Vec2::new(vel_ned_m_s.x, vel_ned_m_s.y))
        } else {
            here
        };
        let outside_now = !self.allows(&here);
        let mut breached = outside_now || !self.allows(&test);
        if let Some(home) = home_ned_m {
            let home_ne = Vec2::new(home.x, home.y);
            let far = |p: &Vec2| hor > 0.0 && (p - home_ne).fast_norm() > hor;
            breached |= far(&here) || far(&test);
            breached |= ver > 0.0 && home.z - pos_ned_m.z > ver;
        }
        FenceStatus {
            breached,
            outside_now,
        }
    }
}
