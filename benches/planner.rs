//! Planner benchmarks on fixed seeded scenarios (`cargo bench --bench planner`).
//!
//! (a) A 256×256-cell, 8-level honeycomb (20 m cells, 15 m levels) with 120 random cylindrical
//!     zones and 20 queries whose start and goal are at least 150 cells apart: ms per query,
//!     expansions per second and path cost against the optimum, per heuristic.
//! (b) A 20 km, 10-waypoint mission at 20 m cells with 50 zones, end to end (window,
//!     rasterisation, search, speed profile).
//!
//! Before the criterion groups run, a summary table is printed (one pass, wall clock).
#![expect(clippy::disallowed_methods, reason = "benchmarks measure wall time")]

use criterion::{Criterion, criterion_group, criterion_main};
use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mission::fence::{Fence, Shape, Zone};
use hexpilot::planner::config::{Heuristic, PlannerConfig, SpeedAlgorithm};
use hexpilot::planner::internals::{
    Interval, Lattice, LegPath, LegQuery, Limits, MoveTable, Searcher, State, Window,
    plan_on_lattice, queue_span,
};
use hexpilot::planner::zones::{ShapeNe, ZoneNe};
use hexpilot::planner::{StartState, Waypoint, plan_mission};
use nalgebra::Vector3;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use std::time::Instant;

const HOME: GeoPoint = GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 };

fn cfg_a() -> PlannerConfig {
    // Pinned to 15 m levels: 256×256×8 as in docs/benchmarks.md, whatever HEX_LEVEL_M says.
    PlannerConfig { level_m: 15.0, alt_min_m: 30.0, alt_max_m: 135.0, ..PlannerConfig::default() }
}

/// Scenario (a): lattice and 20 queries.
struct ScenarioA {
    lat: Lattice,
    queries: Vec<(State, (usize, usize))>,
    table: MoveTable,
}

fn scenario_a() -> ScenarioA {
    let cfg = cfg_a();
    let mut rng = SmallRng::seed_from_u64(2011);
    let (lmin, lmax) = cfg.level_range();
    let win =
        Window { c0: 0, w0: 0, ncols: 256, nrows: 256, lmin, nlev: (lmax - lmin + 1) as usize };
    let (n_max, e_max) = (256.0 * cfg.cell_m, 256.0 * cfg.cell_m * 0.866);
    let zones: Vec<ZoneNe> = (0..120)
        .map(|i| ZoneNe {
            shape: ShapeNe::Circle {
                centre: (rng.gen_range(0.0..n_max), rng.gen_range(0.0..e_max)),
                radius_m: rng.gen_range(30.0..160.0),
            },
            inclusion: false,
            alt_band_rel_m: rng.gen_bool(0.5).then(|| (0.0, rng.gen_range(40.0..140.0))),
            label: format!("cylinder {i}"),
        })
        .collect();
    let lat = Lattice::new(win, cfg.cell_m, cfg.level_m, cfg.margin_m, zones);
    let mut queries = Vec::new();
    while queries.len() < 20 {
        let pick =
            |rng: &mut SmallRng| (rng.gen_range(0..win.ncells()), rng.gen_range(0..win.nlev));
        let (s, g) = (pick(&mut rng), pick(&mut rng));
        if lat.is_blocked(s.0, s.1) || lat.is_blocked(g.0, g.1) {
            continue;
        }
        if lat.hex_of(s.0).hex_distance(lat.hex_of(g.0)) < 150 {
            continue;
        }
        queries.push((State { cell: s.0, lev: s.1, heading: rng.gen_range(0..12) }, g));
    }
    let table = MoveTable::new(&cfg, Limits::for_leg(&cfg, cfg.straight_max_mps));
    ScenarioA { lat, queries, table }
}

fn query(sc: &ScenarioA, i: usize, h: Heuristic) -> LegQuery {
    let (start, goal) = sc.queries[i];
    LegQuery {
        start,
        start_iv: Interval::new(0.0, 0.0),
        goal,
        goal_heading: None,
        target: Some(Interval::new(0.0, 0.0)),
        table: sc.table.clone(),
        heuristic: h,
        speed_alg: SpeedAlgorithm::Exact,
        budget: u32::MAX,
    }
}

fn run_all(sc: &ScenarioA, s: &mut Searcher, h: Heuristic) -> Vec<(f64, Option<LegPath>)> {
    (0..sc.queries.len())
        .map(|i| {
            let q = query(sc, i, h);
            let t0 = Instant::now();
            let r = s.search(&sc.lat, &q).ok();
            (t0.elapsed().as_secs_f64() * 1e3, r)
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() { f64::NAN } else { v[v.len() / 2] }
}

/// Passes of the 20 queries per row of the summary (Dijkstra: one, it takes seconds).
const PASSES: usize = 7;

/// One summary row from `passes` runs of the 20 queries: the fastest pass (fewest total ms)
/// gives median and mean ms per query and expansions per second; the median pass gives a
/// second rate, so the spread on a shared machine shows.
struct Row {
    median_ms: f64,
    mean_ms: f64,
    mexp_best: f64,
    mexp_median: f64,
    expansions: u64,
    runs: Vec<(f64, Option<LegPath>)>,
}

fn row(sc: &ScenarioA, s: &mut Searcher, h: Heuristic, passes: usize) -> Row {
    let mut all: Vec<Vec<(f64, Option<LegPath>)>> =
        (0..passes).map(|_| run_all(sc, s, h)).collect();
    let total = |r: &Vec<(f64, Option<LegPath>)>| r.iter().map(|x| x.0).sum::<f64>();
    all.sort_by(|a, b| total(a).total_cmp(&total(b)));
    let exp: u64 =
        all[0].iter().filter_map(|r| r.1.as_ref()).map(|p| u64::from(p.expansions)).sum();
    let rate = |r: &Vec<(f64, Option<LegPath>)>| exp as f64 / total(r) / 1e3;
    let mexp_median = rate(&all[all.len() / 2]);
    let runs = all.swap_remove(0);
    Row {
        median_ms: median(runs.iter().map(|r| r.0).collect()),
        mean_ms: total(&runs) / sc.queries.len() as f64,
        mexp_best: rate(&runs),
        mexp_median,
        expansions: exp,
        runs,
    }
}

fn summary_a(sc: &ScenarioA) {
    let mut s = Searcher::new(&sc.lat, queue_span(&sc.table));
    let optimum: Vec<Option<u32>> = run_all(sc, &mut s, Heuristic::Dodecagonal)
        .into_iter()
        .map(|(_, p)| p.map(|p| p.cost))
        .collect();
    println!("(a) 256x256x8, 120 cylinders, 20 queries >= 150 cells; fastest of {PASSES} passes");
    println!("heuristic      median_ms  mean_ms  Mexp/s  (median pass)  exp/query  cost/optimum");
    for h in [Heuristic::Dodecagonal, Heuristic::Vancouver, Heuristic::Zero] {
        let r = row(sc, &mut s, h, if h == Heuristic::Zero { 1 } else { PASSES });
        let (mut c, mut o) = (0u64, 0u64);
        for (run, opt) in r.runs.iter().zip(&optimum) {
            if let (Some(p), Some(opt)) = (&run.1, opt) {
                c += u64::from(p.cost);
                o += u64::from(*opt);
            }
        }
        let found = r.runs.iter().filter(|x| x.1.is_some()).count().max(1);
        println!(
            "{:<14} {:>9.2} {:>8.2} {:>7.2} {:>14.2} {:>10.0} {:>13.4}",
            format!("{h:?}"),
            r.median_ms,
            r.mean_ms,
            r.mexp_best,
            r.mexp_median,
            r.expansions as f64 / found as f64,
            c as f64 / o.max(1) as f64
        );
    }
    // Baseline: the same search with a plain binary-heap open list.
    let mut heap = Searcher::with_binary_heap(&sc.lat);
    let r = row(sc, &mut heap, Heuristic::Dodecagonal, PASSES);
    println!(
        "{:<14} {:>9.2} {:>8.2} {:>7.2} {:>14.2} {:>10.0}",
        "Dodec+binheap",
        r.median_ms,
        r.mean_ms,
        r.mexp_best,
        r.mexp_median,
        r.expansions as f64 / sc.queries.len() as f64
    );
}

/// Scenario (b): a 10-waypoint loop of about 20 km with 50 zones near the route.
fn scenario_b() -> (Fence, StartState, Vec<Waypoint>) {
    let frame = LocalFrame::new(HOME);
    let mut rng = SmallRng::seed_from_u64(58);
    let radius_m = 3250.0;
    let pts: Vec<(f64, f64)> = (0..10)
        .map(|k| {
            let a = f64::from(k) * std::f64::consts::TAU / 10.0;
            let r = radius_m * rng.gen_range(0.9..1.1);
            (r * a.cos() - radius_m, r * a.sin())
        })
        .collect();
    let mut zones = Vec::new();
    let mut i = 0u16;
    while zones.len() < 50 {
        let (a, b) = (pts[i as usize % 10], pts[(i as usize + 1) % 10]);
        i += 1;
        let t = rng.gen_range(0.15..0.85);
        let off = rng.gen_range(-150.0..150.0);
        let c = (a.0 + t * (b.0 - a.0) + off, a.1 + t * (b.1 - a.1) - off);
        let radius_m = rng.gen_range(60.0..250.0);
        // Keep waypoints (and the start, 60 m west of waypoint 0) clear.
        let near =
            |p: &(f64, f64)| ((p.0 - c.0).powi(2) + (p.1 - c.1).powi(2)).sqrt() < radius_m + 150.0;
        if pts.iter().any(near) {
            continue;
        }
        let g = frame.to_geo(Vector3::new(c.0, c.1, 0.0));
        zones.push(Zone {
            shape: Shape::Circle { lat_deg: g.lat_deg, lon_deg: g.lon_deg, radius_m },
            inclusion: false,
            alt_band_rel_m: None,
            first_seq: zones.len() as u16,
        });
    }
    let start = StartState {
        north_m: pts[0].0,
        east_m: pts[0].1 - 60.0,
        alt_rel_m: 60.0,
        heading_deg: 0.0,
        speed_mps: 0.0,
    };
    let goals = pts
        .iter()
        .cycle()
        .skip(1)
        .take(10)
        .map(|&(n, e)| Waypoint {
            north_m: n,
            east_m: e,
            alt_rel_m: 60.0,
            heading_deg: None,
            speed_max_mps: None,
            item_seq: None,
        })
        .collect();
    (Fence { zones, return_point: None }, start, goals)
}

fn summary_b() {
    let (fence, start, goals) = scenario_b();
    let frame = LocalFrame::new(HOME);
    let t0 = Instant::now();
    let plan = plan_mission(&PlannerConfig::default(), &frame, &fence, &start, &goals);
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    match plan {
        Ok(p) => println!(
            "(b) 10 waypoints, 50 zones: {:.1} km planned, {} expansions, {:.1} ms end to end",
            p.length_m / 1e3,
            p.expansions,
            ms
        ),
        Err(e) => println!("(b) failed: {e}"),
    }
    // Break-down: window + rasterisation, then the legs, on the fixed grid of 15 m levels from
    // 30 m (the figures before per-plan level placement; `plan_mission` above searches only
    // the levels the mission spans).
    let cfg = PlannerConfig { level_m: 15.0, alt_min_m: 30.0, ..PlannerConfig::default() };
    let (lmin, lmax) = cfg.level_range();
    let t0 = Instant::now();
    let mut pts = vec![(start.north_m, start.east_m)];
    pts.extend(goals.iter().map(|g| (g.north_m, g.east_m)));
    let win = Window::around(&pts, cfg.window_m, cfg.cell_m, lmin, lmax);
    let lat = Lattice::new(
        win,
        cfg.cell_m,
        cfg.level_m,
        cfg.margin_m,
        ZoneNe::from_fence(&fence, &frame),
    );
    let raster_ms = t0.elapsed().as_secs_f64() * 1e3;
    let t1 = Instant::now();
    let plan = plan_on_lattice(&cfg, &frame, &lat, &start, &goals);
    let legs_ms = t1.elapsed().as_secs_f64() * 1e3;
    let per_leg: Vec<u32> =
        plan.map(|p| p.legs.iter().map(|l| l.expansions).collect()).unwrap_or_default();
    println!(
        "    window {}x{}x{} ({:.1} M states): raster {raster_ms:.1} ms, legs {legs_ms:.1} ms, expansions per leg {per_leg:?}",
        win.ncols,
        win.nrows,
        win.nlev,
        win.nstates() as f64 / 1e6
    );
}

/// `HEXPILOT_BENCH_LOOP=n`: run the (a) queries n times with the default heuristic and exit
/// (for `perf stat`; prints the expansion count so cycles per expansion can be computed).
fn loop_mode(sc: &ScenarioA) -> bool {
    let Some(n) = std::env::var("HEXPILOT_BENCH_LOOP").ok().and_then(|v| v.parse::<u32>().ok())
    else {
        return false;
    };
    let mut s = if std::env::var("HEXPILOT_BENCH_HEAP").is_ok() {
        Searcher::with_binary_heap(&sc.lat)
    } else {
        Searcher::new(&sc.lat, queue_span(&sc.table))
    };
    let mut exp = 0u64;
    for _ in 0..n {
        for (_, p) in run_all(sc, &mut s, Heuristic::Dodecagonal) {
            exp += p.map_or(0, |p| u64::from(p.expansions));
        }
    }
    println!("loop: {exp} expansions");
    true
}

fn benches(c: &mut Criterion) {
    let sc = scenario_a();
    if loop_mode(&sc) {
        return;
    }
    if !std::env::args().any(|a| a == "--profile-time") {
        summary_a(&sc);
        summary_b();
    }
    let mut s = Searcher::new(&sc.lat, queue_span(&sc.table));
    let mut g = c.benchmark_group("a_20_queries");
    g.sample_size(10);
    for h in [Heuristic::Dodecagonal, Heuristic::Vancouver] {
        g.bench_function(format!("{h:?}"), |b| {
            b.iter(|| {
                for i in 0..sc.queries.len() {
                    black_box(s.search(&sc.lat, &query(&sc, i, h)).ok());
                }
            })
        });
    }
    g.finish();
    let (fence, start, goals) = scenario_b();
    let frame = LocalFrame::new(HOME);
    let mut g = c.benchmark_group("b_mission_20km");
    g.sample_size(10);
    g.bench_function("end_to_end", |b| {
        b.iter(|| {
            black_box(plan_mission(&PlannerConfig::default(), &frame, &fence, &start, &goals).ok())
        })
    });
    g.finish();
}

criterion_group!(planner, benches);
criterion_main!(planner);
