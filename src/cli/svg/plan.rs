//! An SVG picture of a plan: the honeycomb cells around the route, the fence zones (exclusion
//! red, inclusion green outline), the waypoints and the path coloured by speed (blue slow, red
//! fast), north up.

use hexpilot::planner::hex::{Hex, circumradius_m};
use hexpilot::planner::zones::{ShapeNe, ZoneNe};
use hexpilot::planner::{Maneuver, Plan};
use std::collections::BTreeSet;
use std::fmt::Write;

/// Most cells drawn; beyond this only the path's own cells are outlined.
const MAX_CELLS: usize = 30_000;
/// Picture width, px.
const WIDTH_PX: f64 = 1000.0;

struct View {
    n_max: f64,
    e_min: f64,
    scale: f64,
}

impl View {
    fn xy(&self, (n, e): (f64, f64)) -> (f64, f64) {
        ((e - self.e_min) * self.scale, (self.n_max - n) * self.scale)
    }
}

fn speed_colour(v: f64, vmax: f64) -> String {
    let t = if vmax > 0.0 { (v / vmax).clamp(0.0, 1.0) } else { 0.0 };
    format!("rgb({},{},{})", (255.0 * t) as u8, (60.0 * (1.0 - t)) as u8, (255.0 * (1.0 - t)) as u8)
}

fn cells_around(plan: &Plan, ring: i32) -> BTreeSet<Hex> {
    let mut cells = BTreeSet::new();
    for p in &plan.points {
        cells.insert(p.hex);
    }
    if cells.len() * (3 * ring * (ring + 1) + 1) as usize > MAX_CELLS {
        return cells;
    }
    let path: Vec<Hex> = cells.iter().copied().collect();
    for h in path {
        for dq in -ring..=ring {
            for dr in (-ring).max(-dq - ring)..=ring.min(-dq + ring) {
                cells.insert(Hex::new(h.q + dq, h.r + dr));
            }
        }
    }
    cells
}

/// Renders `plan` with `zones` (local metres) as an SVG document.
pub fn plan_svg(plan: &Plan, zones: &[ZoneNe]) -> String {
    let cells = cells_around(plan, 3);
    let d = plan.cell_m;
    let mut b = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for h in &cells {
        let (n, e) = h.to_ne_m(d);
        b = (b.0.min(n), b.1.min(e), b.2.max(n), b.3.max(e));
    }
    let pad = 2.0 * d;
    let (n_min, e_min, n_max, e_max) = (b.0 - pad, b.1 - pad, b.2 + pad, b.3 + pad);
    let scale = WIDTH_PX / (e_max - e_min).max(1.0);
    let view = View { n_max, e_min, scale };
    let height = (n_max - n_min) * scale;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH_PX:.0}" height="{:.0}" viewBox="0 0 {WIDTH_PX:.0} {:.0}">"#,
        height + 40.0,
        height + 40.0
    );
    s.push_str("<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<g id=\"zones\">\n");
    for z in zones {
        draw_zone(&mut s, &view, z);
    }
    s.push_str("</g>\n<g id=\"honeycomb\" fill=\"none\" stroke=\"#ccc\" stroke-width=\"0.5\">\n");
    let r = circumradius_m(d);
    for h in &cells {
        let (n, e) = h.to_ne_m(d);
        let pts: Vec<String> = (0..6)
            .map(|k| {
                let a = (30.0 + 60.0 * f64::from(k)).to_radians();
                let (x, y) = view.xy((n + r * a.cos(), e + r * a.sin()));
                format!("{x:.1},{y:.1}")
            })
            .collect();
        let _ = writeln!(s, "<polygon points=\"{}\"/>", pts.join(" "));
    }
    s.push_str("</g>\n");
    draw_path(&mut s, &view, plan);
    let _ = writeln!(
        s,
        "<text x=\"8\" y=\"{:.0}\" font-family=\"sans-serif\" font-size=\"14\">{:.0} m, {:.0} s, {} expansions; colour = speed (blue 0, red max)</text>\n</svg>",
        height + 28.0,
        plan.length_m,
        plan.duration_s,
        plan.expansions
    );
    s
}

fn draw_zone(s: &mut String, view: &View, z: &ZoneNe) {
    let style = if z.inclusion {
        "fill=\"none\" stroke=\"#2a2\" stroke-width=\"2\""
    } else {
        "fill=\"#f66\" fill-opacity=\"0.45\" stroke=\"#c00\""
    };
    match &z.shape {
        ShapeNe::Circle { centre, radius_m } => {
            let (x, y) = view.xy(*centre);
            let _ = writeln!(
                s,
                "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{:.1}\" {style}><title>{}</title></circle>",
                radius_m * view.scale,
                z.label
            );
        }
        ShapeNe::Polygon(v) => {
            let pts: Vec<String> =
                v.iter().map(|&p| view.xy(p)).map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
            let _ = writeln!(
                s,
                "<polygon points=\"{}\" {style}><title>{}</title></polygon>",
                pts.join(" "),
                z.label
            );
        }
    }
}

fn draw_path(s: &mut String, view: &View, plan: &Plan) {
    let vmax = plan.points.iter().map(|p| p.speed_mps).fold(0.0, f64::max);
    s.push_str("<g id=\"path\" stroke-width=\"3\" stroke-linecap=\"round\">\n");
    for w in plan.points.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if a.hex == b.hex {
            continue;
        }
        let (x1, y1) = view.xy((a.ned_m[0], a.ned_m[1]));
        let (x2, y2) = view.xy((b.ned_m[0], b.ned_m[1]));
        let c = speed_colour(0.5 * (a.speed_mps + b.speed_mps), vmax);
        let _ = writeln!(
            s,
            "<line x1=\"{x1:.1}\" y1=\"{y1:.1}\" x2=\"{x2:.1}\" y2=\"{y2:.1}\" stroke=\"{c}\"/>"
        );
    }
    s.push_str("</g>\n<g id=\"waypoints\" font-family=\"sans-serif\" font-size=\"12\">\n");
    for (i, l) in plan.legs.iter().enumerate() {
        let p = &plan.points[l.goal_point.min(plan.points.len() - 1)];
        let (x, y) = view.xy((p.ned_m[0], p.ned_m[1]));
        let label = l.item_seq.map_or(format!("{}", i + 1), |q| format!("#{q}"));
        let _ = writeln!(
            s,
            "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"6\" fill=\"none\" stroke=\"black\" stroke-width=\"2\"/><text x=\"{:.1}\" y=\"{:.1}\">{label} ({:.0} m)</text>",
            x + 8.0,
            y - 8.0,
            p.alt_rel_m
        );
    }
    if let Some(p) = plan.points.iter().find(|p| p.maneuver != Maneuver::Start) {
        let (x, y) = view.xy((p.ned_m[0], p.ned_m[1]));
        let _ = writeln!(
            s,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"10\" height=\"10\" fill=\"black\"><title>start</title></rect>",
            x - 5.0,
            y - 5.0
        );
    }
    s.push_str("</g>\n");
}
