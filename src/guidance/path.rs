//! The reference path guidance follows: time-stamped points with speeds and acceptance radii.
//!
//! This is the planner-independent input type: the integrator adapts the planner's plan (NED
//! relative to home, or lat/lon/alt through `crate::geo::LocalFrame`) into a [`RefPath`].

use super::GuidanceError;
use nalgebra::Vector3;

/// One point of a reference path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefPoint {
    /// Position, NED relative to home, m (down = −altitude above home).
    pub pos_ned_m: Vector3<f64>,
    /// Planned speed when passing this point, m/s (≥ 0).
    pub speed_mps: f64,
    /// Planned time of passing this point, s from the start of the path (non-decreasing).
    pub t_s: f64,
    /// Acceptance radius: the point counts as passed once the vehicle is this close (3D), m.
    /// A value ≤ 0 means "use the guidance default" (`HCTL_ACC_RAD`).
    pub acceptance_m: f64,
}

impl RefPoint {
    /// A point from a geodetic position (lat/lon/alt AMSL) through the home frame `frame`,
    /// for adapting a planner's plan: speed m/s, time s, acceptance radius m.
    pub fn from_geo(
        frame: &crate::geo::LocalFrame,
        geo: crate::geo::GeoPoint,
        speed_mps: f64,
        t_s: f64,
        acceptance_m: f64,
    ) -> Self {
        Self { pos_ned_m: frame.to_ned_m(geo), speed_mps, t_s, acceptance_m }
    }
}

/// A validated reference path with its cumulative arc length.
#[derive(Debug, Clone, PartialEq)]
pub struct RefPath {
    points: Vec<RefPoint>,
    cum_len_m: Vec<f64>,
}

impl RefPath {
    /// Validates `points` (at least one, all finite, speeds ≥ 0, times non-decreasing).
    pub fn new(points: Vec<RefPoint>) -> Result<Self, GuidanceError> {
        if points.is_empty() {
            return Err(GuidanceError::EmptyPath);
        }
        for (i, p) in points.iter().enumerate() {
            let finite = p.pos_ned_m.iter().all(|v| v.is_finite())
                && p.speed_mps.is_finite()
                && p.t_s.is_finite()
                && p.acceptance_m.is_finite();
            if !finite || p.speed_mps < 0.0 {
                return Err(GuidanceError::BadPoint { index: i });
            }
            if i > 0 && p.t_s < points[i - 1].t_s {
                return Err(GuidanceError::TimeGoesBack { index: i, t_s: p.t_s });
            }
        }
        let mut cum_len_m = Vec::with_capacity(points.len());
        let mut acc = 0.0;
        cum_len_m.push(0.0);
        for w in points.windows(2) {
            acc += (w[1].pos_ned_m - w[0].pos_ned_m).norm();
            cum_len_m.push(acc);
        }
        Ok(Self { points, cum_len_m })
    }

    /// The points.
    pub fn points(&self) -> &[RefPoint] {
        &self.points
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always false (a path has at least one point); for API symmetry.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Arc length from the first point to point `i`, m.
    pub fn cum_len_m(&self, i: usize) -> f64 {
        self.cum_len_m[i.min(self.cum_len_m.len() - 1)]
    }

    /// Total length, m.
    pub fn length_m(&self) -> f64 {
        self.cum_len_m.last().copied().unwrap_or(0.0)
    }

    /// Planned duration (last time stamp minus first), s.
    pub fn duration_s(&self) -> f64 {
        self.points[self.points.len() - 1].t_s - self.points[0].t_s
    }

    /// Planned arc length at path time `t_s`, linear between points; `cursor` is a search hint
    /// (index of the segment last used; keeps this O(1) for monotone time).
    pub fn arc_at_time(&self, t_s: f64, cursor: &mut usize) -> f64 {
        let p = &self.points;
        if p.len() == 1 || t_s <= p[0].t_s {
            return 0.0;
        }
        let mut i = (*cursor).min(p.len() - 2);
        while i > 0 && p[i].t_s > t_s {
            i -= 1;
        }
        while i + 2 < p.len() && p[i + 1].t_s <= t_s {
            i += 1;
        }
        *cursor = i;
        let (a, b) = (&p[i], &p[i + 1]);
        let span = b.t_s - a.t_s;
        let u = if span > 1e-9 { ((t_s - a.t_s) / span).clamp(0.0, 1.0) } else { 1.0 };
        self.cum_len_m[i] + u * (self.cum_len_m[i + 1] - self.cum_len_m[i])
    }
}
