//! The geofence as zones: exclusion polygons and circles (no-flight zones) and an optional
//! inclusion polygon or circle (the allowed area), read from fence-list items.
//!
//! Vertices stay in WGS84 degrees; the planner projects them into its local frame.

use super::item::{MissionItem, cmd};
use thiserror::Error;

/// A zone's shape, in WGS84 degrees and metres.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Shape {
    /// A polygon given by its vertices (latitude, longitude in degrees), not closed explicitly.
    Polygon(Vec<(f64, f64)>),
    /// A circle with centre (latitude, longitude in degrees) and radius in metres.
    Circle {
        /// Centre latitude, degrees.
        lat_deg: f64,
        /// Centre longitude, degrees.
        lon_deg: f64,
        /// Radius, m.
        radius_m: f64,
    },
}

/// One fence zone.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Zone {
    /// Its shape.
    pub shape: Shape,
    /// True for an inclusion zone (the allowed area), false for a no-flight zone.
    pub inclusion: bool,
    /// Optional altitude band relative to home, m (min, max); `None` = all altitudes.
    pub alt_band_rel_m: Option<(f64, f64)>,
    /// The seq of the zone's first item in the fence list (for readable errors).
    pub first_seq: u16,
}

/// The whole fence.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Fence {
    /// Zones in upload order.
    pub zones: Vec<Zone>,
    /// The optional breach return point (latitude, longitude degrees, altitude relative m).
    pub return_point: Option<(f64, f64, f64)>,
}

/// Why a fence list is not a valid fence. Maps to MAV_MISSION_RESULT in the protocol.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FenceError {
    /// A polygon's vertex count (param1) is below 3 or changes inside the polygon.
    #[error(
        "fence item {seq}: polygon vertex count {count} is inconsistent; send param1 = vertex count (>= 3) on every vertex"
    )]
    BadVertexCount {
        /// Offending item.
        seq: u16,
        /// The param1 value seen.
        count: f32,
    },
    /// The list ended in the middle of a polygon.
    #[error("fence item {seq}: polygon needs {expected} vertices but the list ends after {got}")]
    TruncatedPolygon {
        /// First item of the polygon.
        seq: u16,
        /// Vertex count announced.
        expected: usize,
        /// Vertices present.
        got: usize,
    },
    /// A circle radius is not a positive finite number.
    #[error(
        "fence item {seq}: circle radius {radius} m is not positive; send param1 = radius in metres"
    )]
    BadRadius {
        /// Offending item.
        seq: u16,
        /// The radius seen.
        radius: f32,
    },
    /// A vertex or centre is not a valid WGS84 coordinate.
    #[error("fence item {seq}: coordinate ({lat}, {lon}) is out of range")]
    BadCoordinate {
        /// Offending item.
        seq: u16,
        /// Latitude, degrees.
        lat: f64,
        /// Longitude, degrees.
        lon: f64,
    },
    /// A non-fence command in a fence list.
    #[error("fence item {seq}: command {command} is not a fence command (5000-5004)")]
    NotAFenceCommand {
        /// Offending item.
        seq: u16,
        /// The command.
        command: u16,
    },
}

impl FenceError {
    /// The seq of the offending item.
    pub fn seq(&self) -> u16 {
        match self {
            FenceError::BadVertexCount { seq, .. }
            | FenceError::TruncatedPolygon { seq, .. }
            | FenceError::BadRadius { seq, .. }
            | FenceError::BadCoordinate { seq, .. }
            | FenceError::NotAFenceCommand { seq, .. } => *seq,
        }
    }
}

fn checked_latlon(it: &MissionItem) -> Result<(f64, f64), FenceError> {
    let (lat, lon) = (it.lat_deg(), it.lon_deg());
    if lat.abs() > 90.0 || lon.abs() > 180.0 {
        return Err(FenceError::BadCoordinate { seq: it.seq, lat, lon });
    }
    Ok((lat, lon))
}

impl Fence {
    /// Builds the fence from a fence list (items in seq order).
    ///
    /// # Errors
    /// The first inconsistency found, naming the item.
    pub fn from_items(items: &[MissionItem]) -> Result<Fence, FenceError> {
        let mut fence = Fence::default();
        let mut i = 0;
        while i < items.len() {
            let it = &items[i];
            match it.command {
                cmd::FENCE_POLYGON_INCLUSION | cmd::FENCE_POLYGON_EXCLUSION => {
                    let zone = polygon_at(items, i)?;
                    i += match &zone.shape {
                        Shape::Polygon(v) => v.len(),
                        Shape::Circle { .. } => 1,
                    };
                    fence.zones.push(zone);
                    continue;
                }
                cmd::FENCE_CIRCLE_INCLUSION | cmd::FENCE_CIRCLE_EXCLUSION => {
                    let (lat_deg, lon_deg) = checked_latlon(it)?;
                    if !(it.param1.is_finite() && it.param1 > 0.0) {
                        return Err(FenceError::BadRadius { seq: it.seq, radius: it.param1 });
                    }
                    fence.zones.push(Zone {
                        shape: Shape::Circle { lat_deg, lon_deg, radius_m: f64::from(it.param1) },
                        inclusion: it.command == cmd::FENCE_CIRCLE_INCLUSION,
                        alt_band_rel_m: None,
                        first_seq: it.seq,
                    });
                }
                cmd::FENCE_RETURN_POINT => {
                    let (lat, lon) = checked_latlon(it)?;
                    fence.return_point = Some((lat, lon, f64::from(it.z)));
                }
                other => return Err(FenceError::NotAFenceCommand { seq: it.seq, command: other }),
            }
            i += 1;
        }
        Ok(fence)
    }

    /// The exclusion (no-flight) zones.
    pub fn exclusions(&self) -> impl Iterator<Item = &Zone> {
        self.zones.iter().filter(|z| !z.inclusion)
    }

    /// The inclusion zones (the allowed area is their union; none = everywhere).
    pub fn inclusions(&self) -> impl Iterator<Item = &Zone> {
        self.zones.iter().filter(|z| z.inclusion)
    }
}

fn polygon_at(items: &[MissionItem], start: usize) -> Result<Zone, FenceError> {
    let first = &items[start];
    let count = first.param1;
    if !(count.is_finite() && count >= 3.0 && count.fract() == 0.0) {
        return Err(FenceError::BadVertexCount { seq: first.seq, count });
    }
    let n = count as usize;
    if start + n > items.len() {
        return Err(FenceError::TruncatedPolygon {
            seq: first.seq,
            expected: n,
            got: items.len() - start,
        });
    }
    let mut vertices = Vec::with_capacity(n);
    for it in &items[start..start + n] {
        if it.command != first.command || it.param1 != count {
            return Err(FenceError::BadVertexCount { seq: it.seq, count: it.param1 });
        }
        vertices.push(checked_latlon(it)?);
    }
    Ok(Zone {
        shape: Shape::Polygon(vertices),
        inclusion: first.command == cmd::FENCE_POLYGON_INCLUSION,
        alt_band_rel_m: None,
        first_seq: first.seq,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::item::{MissionKind, frame};

    fn item(seq: u16, command: u16, p1: f32, lat: f64, lon: f64) -> MissionItem {
        MissionItem {
            seq,
            frame: frame::GLOBAL,
            command,
            current: seq == 0,
            autocontinue: false,
            param1: p1,
            param2: 0.0,
            param3: 0.0,
            param4: 0.0,
            x: (lat * 1e7) as i32,
            y: (lon * 1e7) as i32,
            z: 0.0,
            kind: MissionKind::Fence,
        }
    }

    #[test]
    fn polygon_and_circle_parse() {
        let items = [
            item(0, cmd::FENCE_POLYGON_EXCLUSION, 3.0, 47.0, 8.0),
            item(1, cmd::FENCE_POLYGON_EXCLUSION, 3.0, 47.001, 8.0),
            item(2, cmd::FENCE_POLYGON_EXCLUSION, 3.0, 47.0, 8.001),
            item(3, cmd::FENCE_CIRCLE_EXCLUSION, 30.0, 47.002, 8.002),
        ];
        let f = Fence::from_items(&items).expect("valid fence");
        assert_eq!(f.zones.len(), 2);
        assert!(matches!(&f.zones[0].shape, Shape::Polygon(v) if v.len() == 3));
        assert!(matches!(f.zones[1].shape, Shape::Circle { radius_m, .. } if radius_m == 30.0));
    }

    #[test]
    fn inconsistent_counts_and_bad_radius_are_refused() {
        let short = [
            item(0, cmd::FENCE_POLYGON_EXCLUSION, 4.0, 47.0, 8.0),
            item(1, cmd::FENCE_POLYGON_EXCLUSION, 4.0, 47.001, 8.0),
        ];
        assert!(matches!(Fence::from_items(&short), Err(FenceError::TruncatedPolygon { .. })));
        let changed = [
            item(0, cmd::FENCE_POLYGON_EXCLUSION, 3.0, 47.0, 8.0),
            item(1, cmd::FENCE_POLYGON_EXCLUSION, 4.0, 47.001, 8.0),
            item(2, cmd::FENCE_POLYGON_EXCLUSION, 3.0, 47.0, 8.001),
        ];
        assert_eq!(Fence::from_items(&changed).map_err(|e| e.seq()), Err(1));
        let circle = [item(0, cmd::FENCE_CIRCLE_EXCLUSION, -1.0, 47.0, 8.0)];
        assert!(matches!(Fence::from_items(&circle), Err(FenceError::BadRadius { .. })));
    }
}
