//! An SVG picture of the plan, the smoothed trajectory and the zones (north up, east right).

use std::fmt::Write;

/// Image width, px.
const WIDTH_PX: f64 = 1000.0;
/// Margin around the drawing, px.
const MARGIN_PX: f64 = 20.0;

/// The SVG text: zones (NED polylines of (north, east) in m) filled red, the plan dashed blue
/// with its points, the trajectory in black.
pub fn svg(plan_ne: &[(f64, f64)], traj_ne: &[(f64, f64)], zones: &[Vec<(f64, f64)>]) -> String {
    svg_with_legend(plan_ne, traj_ne, zones, "plan (blue, dashed), smoothed trajectory (black)")
}

/// As [`svg`], with `legend` naming the two lines (e.g. a mission and a flown track).
pub fn svg_with_legend(
    plan_ne: &[(f64, f64)],
    traj_ne: &[(f64, f64)],
    zones: &[Vec<(f64, f64)>],
    legend: &str,
) -> String {
    let all = plan_ne.iter().chain(traj_ne).chain(zones.iter().flatten());
    let (mut n0, mut n1, mut e0, mut e1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(n, e) in all {
        (n0, n1, e0, e1) = (n0.min(n), n1.max(n), e0.min(e), e1.max(e));
    }
    if n0 > n1 {
        (n0, n1, e0, e1) = (0.0, 1.0, 0.0, 1.0);
    }
    let scale = (WIDTH_PX - 2.0 * MARGIN_PX) / (e1 - e0).max(n1 - n0).max(1.0);
    let map = Map { n1, e0, scale };
    draw(&map, (n1 - n0) * scale + 2.0 * MARGIN_PX, plan_ne, traj_ne, zones, legend)
}

/// What [`svg_with_marks`] draws, all (north, east) m.
pub struct Layers<'a> {
    /// The plan or mission waypoints (blue, dashed).
    pub plan_ne: &'a [(f64, f64)],
    /// The flown or smoothed track (black).
    pub traj_ne: &'a [(f64, f64)],
    /// No-flight zones (red).
    pub zones: &'a [Vec<(f64, f64)>],
    /// Other traffic's tracks (orange, dashed).
    pub tracks_ne: &'a [Vec<(f64, f64)>],
    /// Where incidents happened (numbered from 1, orange rings).
    pub marks_ne: &'a [(f64, f64)],
}

/// As [`svg_with_legend`], with traffic tracks and numbered incident marks.
pub fn svg_with_marks(l: &Layers, legend: &str) -> String {
    let extra: Vec<(f64, f64)> =
        l.tracks_ne.iter().flatten().chain(l.marks_ne).chain(l.plan_ne).copied().collect();
    let all = extra.iter().chain(l.traj_ne).chain(l.zones.iter().flatten());
    let (mut n0, mut n1, mut e0, mut e1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(n, e) in all {
        (n0, n1, e0, e1) = (n0.min(n), n1.max(n), e0.min(e), e1.max(e));
    }
    if n0 > n1 {
        (n0, n1, e0, e1) = (0.0, 1.0, 0.0, 1.0);
    }
    let scale = (WIDTH_PX - 2.0 * MARGIN_PX) / (e1 - e0).max(n1 - n0).max(1.0);
    let map = Map { n1, e0, scale };
    let height = (n1 - n0) * scale + 2.0 * MARGIN_PX;
    let text = draw(&map, height, l.plan_ne, l.traj_ne, l.zones, legend);
    let mut layer = String::new();
    for t in l.tracks_ne {
        let _ = writeln!(
            layer,
            r##"<polyline points="{}" fill="none" stroke="#e08000" stroke-width="2" stroke-dasharray="3,3"/>"##,
            map.points(t)
        );
    }
    for (i, &(n, e)) in l.marks_ne.iter().enumerate() {
        let (x, y) = map.xy(n, e);
        let _ = writeln!(
            layer,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="6" fill="none" stroke="#e08000" stroke-width="2"/><text x="{:.1}" y="{:.1}" font-family="sans-serif" font-size="11" fill="#a05000">{}</text>"##,
            x + 7.0,
            y - 7.0,
            i + 1
        );
    }
    text.replace("</svg>\n", &format!("{layer}</svg>\n"))
}

/// NED metres → SVG pixels (north up).
struct Map {
    n1: f64,
    e0: f64,
    scale: f64,
}

impl Map {
    fn xy(&self, n: f64, e: f64) -> (f64, f64) {
        ((e - self.e0) * self.scale + MARGIN_PX, (self.n1 - n) * self.scale + MARGIN_PX)
    }

    fn points(&self, pts: &[(f64, f64)]) -> String {
        let mut s = String::new();
        for &(n, e) in pts {
            let (x, y) = self.xy(n, e);
            let _ = write!(s, "{x:.1},{y:.1} ");
        }
        s
    }
}

fn draw(
    map: &Map,
    height: f64,
    plan_ne: &[(f64, f64)],
    traj_ne: &[(f64, f64)],
    zones: &[Vec<(f64, f64)>],
    legend: &str,
) -> String {
    let points = |p: &[(f64, f64)]| map.points(p);
    let xy = |n: f64, e: f64| map.xy(n, e);
    let scale = map.scale;
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH_PX:.0}" height="{height:.0}" viewBox="0 0 {WIDTH_PX:.0} {height:.0}">"#
    );
    let _ = writeln!(out, r##"<rect width="100%" height="100%" fill="#ffffff"/>"##);
    for z in zones {
        let _ = writeln!(
            out,
            r##"<polygon points="{}" fill="#e04040" fill-opacity="0.35" stroke="#a00000"/>"##,
            points(z)
        );
    }
    let _ = writeln!(
        out,
        r##"<polyline points="{}" fill="none" stroke="#2060d0" stroke-width="2" stroke-dasharray="6,4"/>"##,
        points(plan_ne)
    );
    for &(n, e) in plan_ne {
        let (x, y) = xy(n, e);
        let _ = writeln!(out, r##"<circle cx="{x:.1}" cy="{y:.1}" r="2.5" fill="#2060d0"/>"##);
    }
    let _ = writeln!(
        out,
        r##"<polyline points="{}" fill="none" stroke="#000000" stroke-width="1.5"/>"##,
        points(traj_ne)
    );
    let _ = writeln!(
        out,
        r##"<text x="{MARGIN_PX}" y="14" font-family="sans-serif" font-size="12">{legend}, zones (red); 1 px = {:.2} m</text>"##,
        1.0 / scale
    );
    out.push_str("</svg>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svg_draws_zones_plan_and_trajectory() {
        let zones = vec![
            vec![(10.0, 10.0), (20.0, 10.0), (20.0, 20.0)],
            vec![(50.0, 0.0), (60.0, 0.0), (60.0, 5.0)],
        ];
        let text =
            svg(&[(0.0, 0.0), (100.0, 0.0)], &[(0.0, 0.0), (50.0, 1.0), (100.0, 0.0)], &zones);
        assert!(text.starts_with("<svg"));
        assert_eq!(text.matches("<polygon").count(), 2);
        assert_eq!(text.matches("<polyline").count(), 2);
        assert!(text.trim_end().ends_with("</svg>"));
    }

    #[test]
    fn marks_and_tracks_are_drawn_and_numbered() {
        let zones = vec![vec![(10.0, 10.0), (20.0, 10.0), (20.0, 20.0)]];
        let tracks = vec![vec![(50.0, 80.0), (50.0, -80.0)]];
        let marks = [(0.0, 0.0), (100.0, 5.0)];
        let text = svg_with_marks(
            &Layers {
                plan_ne: &[(0.0, 0.0), (100.0, 0.0)],
                traj_ne: &[(0.0, 0.0), (100.0, 0.0)],
                zones: &zones,
                tracks_ne: &tracks,
                marks_ne: &marks,
            },
            "legend",
        );
        assert_eq!(text.matches(r#"stroke-dasharray="3,3""#).count(), 1);
        assert_eq!(text.matches(r#"r="6""#).count(), 2);
        assert!(text.contains(">2</text>"));
        assert!(text.trim_end().ends_with("</svg>"));
    }
}
