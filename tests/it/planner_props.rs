//! Property tests of the honeycomb planner on random small honeycombs with random zones.

use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::planner::config::{Heuristic, PlannerConfig, SpeedAlgorithm, VehicleMode};
use hexpilot::planner::hex::{HEADINGS, Hex, is_diagonal, step_len_cells, turned};
use hexpilot::planner::internals::{
    GoalHeuristic, Interval, Lattice, LegQuery, LevelGrid, Limits, MoveTable, Searcher, State,
    Step, StepKind, Window, check_profile, exact_chain, faithful_chain, plan_on_lattice,
};
use hexpilot::planner::zones::{ShapeNe, ZoneNe};
use hexpilot::planner::{Dynamics, Maneuver, Plan, PlanError, StartState, Waypoint};
use proptest::prelude::*;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

fn frame() -> LocalFrame {
    LocalFrame::new(GeoPoint { lat_deg: 58.3925, lon_deg: 15.5708, alt_amsl_m: 90.0 })
}

/// A random small problem: lattice, config, start and goal.
struct Problem {
    cfg: PlannerConfig,
    lat: Lattice,
    start: StartState,
    goal: Waypoint,
}

fn random_cfg(rng: &mut SmallRng, ctol: bool) -> PlannerConfig {
    let mut cfg = PlannerConfig {
        cell_m: 20.0,
        level_m: 15.0,
        alt_min_m: 30.0,
        alt_max_m: 30.0 + 15.0 * f64::from(rng.gen_range(0..3u8)),
        straight_max_mps: rng.gen_range(6.0..16.0),
        accel_mps2: rng.gen_range(1.0..3.0),
        decel_mps2: rng.gen_range(1.0..3.0),
        ..PlannerConfig::default()
    };
    if ctol {
        cfg.mode = VehicleMode::Ctol;
        cfg.ctol_min_mps = rng.gen_range(2.0..5.0);
        cfg.ctol_rmin_m = rng.gen_range(5.0..15.0);
        cfg.lat_accel_mps2 = rng.gen_range(2.0..6.0);
        cfg.turn_max_mps = 12.0;
    }
    cfg
}

fn random_zones(rng: &mut SmallRng, n: usize, extent_m: f64) -> Vec<ZoneNe> {
    (0..n)
        .map(|i| {
            let centre = (rng.gen_range(0.0..extent_m), rng.gen_range(0.0..extent_m * 0.87));
            let shape = if rng.gen_bool(0.7) {
                ShapeNe::Circle { centre, radius_m: rng.gen_range(3.0..35.0) }
            } else {
                let r = rng.gen_range(10.0..40.0);
                ShapeNe::Polygon(vec![
                    centre,
                    (centre.0 + r, centre.1 + 0.3 * r),
                    (centre.0 + 0.2 * r, centre.1 + r),
                ])
            };
            let band = rng.gen_bool(0.3).then(|| (0.0, rng.gen_range(20.0..60.0)));
            ZoneNe { shape, inclusion: false, alt_band_rel_m: band, label: format!("zone {i}") }
        })
        .collect()
}

fn free_states(lat: &Lattice) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for cell in 0..lat.win.ncells() {
        for lev in 0..lat.win.nlev {
            if !lat.is_blocked(cell, lev) {
                out.push((cell, lev));
            }
        }
    }
    out
}

fn problem(seed: u64, ctol: bool) -> Option<Problem> {
    let mut rng = SmallRng::seed_from_u64(seed);
    let cfg = random_cfg(&mut rng, ctol);
    let (lmin, lmax) = cfg.level_range();
    let n = rng.gen_range(10..16usize);
    let win = Window { c0: 0, w0: 0, ncols: n, nrows: n, lmin, nlev: (lmax - lmin + 1) as usize };
    let nz = rng.gen_range(0..7);
    let zones = random_zones(&mut rng, nz, n as f64 * cfg.cell_m);
    let lat = Lattice::new(win, cfg.cell_m, cfg.level_m, cfg.margin_m, zones);
    let free = free_states(&lat);
    if free.len() < 2 {
        return None;
    }
    let (sc, sl) = free[rng.gen_range(0..free.len())];
    let (gc, gl) = free[rng.gen_range(0..free.len())];
    let at = |c: usize| lat.hex_of(c).to_ne_m(cfg.cell_m);
    let alt = |l: usize| lat.level_alt_m(l);
    let v0 = if ctol {
        cfg.ctol_min_mps
    } else if rng.gen_bool(0.5) {
        0.0
    } else {
        rng.gen_range(0.0..4.0)
    };
    let start = StartState {
        north_m: at(sc).0,
        east_m: at(sc).1,
        alt_rel_m: alt(sl),
        heading_deg: 30.0 * f64::from(rng.gen_range(0..12u8)),
        speed_mps: v0,
    };
    let goal = Waypoint {
        north_m: at(gc).0,
        east_m: at(gc).1,
        alt_rel_m: alt(gl),
        heading_deg: rng.gen_bool(0.3).then(|| 30.0 * f64::from(rng.gen_range(0..12u8))),
        speed_max_mps: None,
        item_seq: None,
    };
    Some(Problem { cfg, lat, start, goal })
}

fn plan(p: &Problem, cfg: &PlannerConfig) -> Result<Plan, PlanError> {
    plan_on_lattice(cfg, &frame(), &p.lat, &p.start, std::slice::from_ref(&p.goal))
}

fn free(lat: &Lattice, h: Hex, level: i32) -> bool {
    let lev = level - lat.win.lmin;
    lev >= 0
        && (lev as usize) < lat.win.nlev
        && lat.cell_of(h).is_some_and(|c| !lat.is_blocked(c, lev as usize))
}

/// Every step is a legal maneuver, obeys the sequencing rules and enters no blocked cell.
fn check_legal(p: &Problem, plan: &Plan) -> Result<(), String> {
    let pts = &plan.points;
    let ctol = p.cfg.mode == VehicleMode::Ctol;
    if !free(&p.lat, pts[0].hex, pts[0].level) {
        return Err("start cell blocked".into());
    }
    for i in 1..pts.len() {
        let (a, b) = (&pts[i - 1], &pts[i]);
        let next = pts.get(i + 1).map(|n| n.maneuver);
        let flanks_free = |from: Hex, h: usize, level: i32| {
            !is_diagonal(h)
                || (free(&p.lat, from.step(turned(h, -1)), level)
                    && free(&p.lat, from.step(turned(h, 1)), level))
        };
        let ok = match b.maneuver {
            Maneuver::Straight => {
                b.heading == a.heading
                    && b.level == a.level
                    && b.hex == a.hex.step(b.heading)
                    && free(&p.lat, b.hex, b.level)
                    && flanks_free(a.hex, b.heading, b.level)
            }
            Maneuver::Turn => {
                let k = (b.heading + HEADINGS - a.heading) % HEADINGS;
                b.hex == a.hex
                    && b.level == a.level
                    && [1, 2, 3, 9, 10, 11].contains(&k)
                    && a.maneuver != Maneuver::Turn
                    && next == Some(Maneuver::Straight)
            }
            Maneuver::Pitch => {
                let moved = if ctol { a.hex.step(a.heading) } else { a.hex };
                b.heading == a.heading
                    && (b.level - a.level).abs() == 1
                    && b.hex == moved
                    && matches!(a.maneuver, Maneuver::Straight | Maneuver::Start)
                    && next == Some(Maneuver::Straight)
                    && free(&p.lat, b.hex, b.level)
                    && (!ctol
                        || (free(&p.lat, b.hex, a.level)
                            && flanks_free(a.hex, b.heading, a.level)
                            && flanks_free(a.hex, b.heading, b.level)))
            }
            _ => false,
        };
        if !ok {
            return Err(format!("illegal step {i}: {a:?} -> {b:?}"));
        }
    }
    Ok(())
}

/// The speed limit of a Pitch by `dl` levels along heading `h`: CTOL climbs at Straight speeds;
/// a VTOL's vertical rate `level · v / s` over the next Straight stays within HEX_VZ_UP/DN.
fn pitch_limit(c: &PlannerConfig, dl: i32, h: usize) -> f64 {
    if c.mode == VehicleMode::Ctol {
        return c.straight_max_mps;
    }
    let vz = if dl > 0 { c.climb_max_mps } else { c.descent_max_mps };
    (vz * step_len_cells(h) * c.cell_m / c.level_m).min(c.pitch_max_mps).min(c.straight_max_mps)
}

/// The speed profile is feasible against limits computed independently from the config.
fn check_speeds(p: &Problem, plan: &Plan) -> Result<(), String> {
    let c = &p.cfg;
    let tol = 1e-6;
    let vmin = if c.mode == VehicleMode::Ctol { c.ctol_min_mps } else { 0.0 };
    for (i, w) in plan.points.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        let (u, v) = (a.speed_mps, b.speed_mps);
        if v < vmin - tol || v < b.speed_min_mps - tol || v > b.speed_max_mps + tol {
            return Err(format!(
                "point {}: speed {v} outside its interval or below minimum",
                i + 1
            ));
        }
        let bad = match b.maneuver {
            Maneuver::Straight => {
                let s = step_len_cells(b.heading) * c.cell_m;
                v * v - u * u > 2.0 * c.accel_mps2 * s + tol
                    || u * u - v * v > 2.0 * c.decel_mps2 * s + tol
                    || v > c.straight_max_mps + tol
            }
            Maneuver::Turn => {
                let k = (b.heading + HEADINGS - a.heading) % HEADINGS;
                let theta = (30.0 * k.min(HEADINGS - k) as f64).to_radians();
                let r = c.cell_m / (2.0 * (theta / 2.0).tan());
                let lim = (c.lat_accel_mps2 * r).sqrt().min(c.turn_max_mps);
                (v - u).abs() > tol || v > lim + tol
            }
            Maneuver::Pitch => {
                let lim = pitch_limit(c, b.level - a.level, b.heading);
                let after = plan.points.get(i + 2).map_or(0.0, |n| n.speed_mps);
                // A VTOL flies the level change along the next Straight: within the climb or
                // descent rate at both of its ends.
                let vtol_after = c.mode == VehicleMode::Vtol && after > lim + tol;
                (v - u).abs() > tol || v > lim + tol || vtol_after
            }
            _ => true,
        };
        if bad {
            return Err(format!("point {}: infeasible speed {u} -> {v} ({:?})", i + 1, b.maneuver));
        }
    }
    let end = plan.points.last().map_or(0.0, |p| p.speed_mps);
    if (end - vmin).abs() > tol {
        return Err(format!("does not end at the minimum speed: {end}"));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn plans_are_legal_and_feasible(seed in any::<u64>(), ctol in any::<bool>()) {
        let Some(p) = problem(seed, ctol) else { return Ok(()) };
        match plan(&p, &p.cfg) {
            Ok(pl) => {
                prop_assert!(check_legal(&p, &pl).is_ok(), "{:?}", check_legal(&p, &pl));
                prop_assert!(check_speeds(&p, &pl).is_ok(), "{:?}", check_speeds(&p, &pl));
            }
            Err(PlanError::Unreachable { .. }) => {}
            // Already at the final waypoint while moving: documented refusal.
            Err(PlanError::SpeedInfeasible { .. })
                if p.start.north_m == p.goal.north_m
                    && p.start.east_m == p.goal.east_m
                    && p.start.alt_rel_m == p.goal.alt_rel_m
                    && p.start.speed_mps > 0.0 => {}
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }

    #[test]
    fn faithful_search_plans_are_legal_and_checked(seed in any::<u64>(), ctol in any::<bool>()) {
        let Some(p) = problem(seed, ctol) else { return Ok(()) };
        let cfg = PlannerConfig { speed_alg: SpeedAlgorithm::Faithful, ..p.cfg.clone() };
        match plan(&p, &cfg) {
            Ok(pl) => {
                prop_assert!(check_legal(&p, &pl).is_ok(), "{:?}", check_legal(&p, &pl));
                prop_assert!(check_speeds(&p, &pl).is_ok(), "{:?}", check_speeds(&p, &pl));
            }
            // The paper's maxima may be infeasible: the planner says so instead of flying them.
            Err(PlanError::Unreachable { .. } | PlanError::SpeedInfeasible { .. }) => {}
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }

    #[test]
    fn astar_cost_equals_dijkstra(seed in any::<u64>(), ctol in any::<bool>()) {
        let Some(p) = problem(seed, ctol) else { return Ok(()) };
        let astar = plan(&p, &p.cfg);
        let dijkstra = plan(&p, &PlannerConfig { heuristic: Heuristic::Zero, ..p.cfg.clone() });
        match (&astar, &dijkstra) {
            (Ok(a), Ok(d)) => {
                prop_assert_eq!(a.legs[0].cost_units, d.legs[0].cost_units);
                prop_assert!(a.expansions <= d.expansions);
            }
            (Err(a), Err(b)) => prop_assert_eq!(a, b),
            _ => prop_assert!(false, "A* {:?} vs Dijkstra {:?}", astar.map(|_| ()), dijkstra.map(|_| ())),
        }
    }

    #[test]
    fn dodecagonal_never_exceeds_cost_to_go(seed in any::<u64>(), ctol in any::<bool>()) {
        let Some(p) = problem(seed, ctol) else { return Ok(()) };
        let mut rng = SmallRng::seed_from_u64(seed ^ 0x5eed);
        let limits = Limits::for_leg(&p.cfg, p.cfg.straight_max_mps);
        let table = MoveTable::new(&p.cfg, limits);
        let goal_hex = Hex::from_ne_m(p.goal.north_m, p.goal.east_m, p.cfg.cell_m);
        let goal_cell = p.lat.cell_of(goal_hex).expect("goal in window");
        let goal_lev = ((p.goal.alt_rel_m / p.cfg.level_m).round() as i32 - p.lat.win.lmin) as usize;
        let costs = (table.cost_s[0], table.cost_s[1], table.cost_vert);
        let h = GoalHeuristic::new(Heuristic::Dodecagonal, p.cfg.mode, goal_hex, goal_lev as i32, costs);
        let mut searcher = Searcher::new(&p.lat, 1 << 17);
        let free = free_states(&p.lat);
        for _ in 0..8 {
            let (cell, lev) = free[rng.gen_range(0..free.len())];
            let start = State { cell, lev, heading: rng.gen_range(0..HEADINGS) };
            let v0 = limits.straight.lo;
            let q = LegQuery {
                start,
                start_iv: Interval::new(v0, v0),
                goal: (goal_cell, goal_lev),
                goal_heading: None,
                target: None,
                table: table.clone(),
                heuristic: Heuristic::Zero,
                speed_alg: SpeedAlgorithm::Exact,
                budget: u32::MAX,
            };
            if let Ok(path) = searcher.search(&p.lat, &q) {
                let est = h.eval(p.lat.hex_of(cell), lev as i32);
                prop_assert!(est <= path.cost, "h {} > true {} from {:?}", est, path.cost, start);
            }
        }
    }

    #[test]
    fn same_input_gives_identical_plan(seed in any::<u64>(), ctol in any::<bool>()) {
        let Some(p) = problem(seed, ctol) else { return Ok(()) };
        let a = plan(&p, &p.cfg);
        let b = plan(&p, &p.cfg);
        prop_assert_eq!(&a, &b);
        // Rasterising the zones in reverse order changes nothing.
        let mut zones = p.lat.zones.clone();
        zones.reverse();
        let lat2 = Lattice::new(p.lat.win, p.cfg.cell_m, p.cfg.level_m, p.cfg.margin_m, zones);
        prop_assert_eq!(&p.lat.blocked, &lat2.blocked);
        let c = plan_on_lattice(&p.cfg, &frame(), &lat2, &p.start, std::slice::from_ref(&p.goal));
        prop_assert_eq!(a.map(|x| x.points), c.map(|x| x.points));
    }

    #[test]
    fn faithful_alg2_equals_exact_in_the_paper_regime(seed in any::<u64>()) {
        let mut rng = SmallRng::seed_from_u64(seed);
        let (mut steps, dy, v0) = random_chain(&mut rng, true);
        // The regime where the counter trick is exact: one Straight limit for all Straights
        // that the back-propagated envelope never reaches (see docs/planner.md).
        let len_m: f64 = steps.iter().map(|s| s.s_m).sum();
        let reach = (v0 * v0 + 2.0 * (dy.accel_mps2 + dy.decel_mps2) * len_m).sqrt();
        for s in steps.iter_mut().filter(|s| s.kind == StepKind::Straight) {
            s.lim.hi = reach + 1.0;
        }
        let start = Interval::new(v0, v0);
        let exact = exact_chain(start, &steps, None, dy);
        let faithful = faithful_chain(start, &steps, dy);
        match (exact, faithful) {
            (Ok(e), Ok(f)) => {
                for (i, (a, b)) in e.iter().zip(&f).enumerate() {
                    prop_assert!((a.lo - b.lo).abs() < 1e-9 && (a.hi - b.hi).abs() < 1e-9,
                        "node {}: exact {:?} faithful {:?}", i, a, b);
                }
            }
            (Err(a), Err(b)) => prop_assert_eq!(a, b),
            (e, f) => prop_assert!(false, "exact {:?} faithful {:?}", e.is_ok(), f.is_ok()),
        }
    }

    #[test]
    fn exact_profile_is_feasible_in_every_regime(seed in any::<u64>()) {
        let mut rng = SmallRng::seed_from_u64(seed);
        let (steps, dy, v0) = random_chain(&mut rng, false);
        let target = rng.gen_bool(0.5).then(|| Interval::new(0.0, rng.gen_range(0.0..5.0)));
        if let Ok(iv) = exact_chain(Interval::new(v0, v0), &steps, target, dy) {
            let v: Vec<f64> = iv.iter().map(|i| i.hi).collect();
            prop_assert!(check_profile(&v, &steps, dy, 1e-9).is_ok(), "{:?}", check_profile(&v, &steps, dy, 1e-9));
            if let (Some(t), Some(last)) = (target, v.last()) {
                prop_assert!(*last <= t.hi + 1e-9);
            }
        }
    }
}

/// A random maneuver chain. `paper` = the paper's regime: every Straight `[0, V]`, Turns with
/// maximum-only limits, every Turn followed by a Straight. Otherwise Turns get minimum speeds
/// and Straights get different limits.
fn random_chain(rng: &mut SmallRng, paper: bool) -> (Vec<Step>, Dynamics, f64) {
    let dy = Dynamics { accel_mps2: rng.gen_range(0.5..3.0), decel_mps2: rng.gen_range(0.5..3.0) };
    let vmax = rng.gen_range(5.0..20.0);
    let mut steps =
        vec![Step { kind: StepKind::Start, s_m: 0.0, lim: Interval::new(0.0, f64::INFINITY) }];
    let n = rng.gen_range(2..25);
    let mut last_turn = false;
    for _ in 0..n {
        let s_m = if rng.gen_bool(0.5) { 20.0 } else { 34.64 };
        let turn_ok = !last_turn && steps.len() > 1;
        if turn_ok && rng.gen_bool(0.35) {
            let kind = if rng.gen_bool(0.7) { StepKind::Turn } else { StepKind::Pitch };
            let hi = rng.gen_range(1.0..vmax);
            let lo = if paper { 0.0 } else { rng.gen_range(0.0..hi) };
            steps.push(Step { kind, s_m: 0.0, lim: Interval::new(lo, hi) });
            last_turn = true;
        } else {
            let hi = if paper { vmax } else { rng.gen_range(2.0..vmax) };
            let lo = if paper { 0.0 } else { rng.gen_range(0.0..hi * 0.5) };
            steps.push(Step { kind: StepKind::Straight, s_m, lim: Interval::new(lo, hi) });
            last_turn = false;
        }
    }
    let v0 = if rng.gen_bool(0.5) { 0.0 } else { rng.gen_range(0.0..vmax) };
    (steps, dy, v0)
}

/// The notes measured that the paper's counter trick breaks outside its regime; the seeded
/// search below finds such chains, so the exact variant is needed.
#[test]
fn faithful_alg2_fails_outside_the_paper_regime() {
    let mut rng = SmallRng::seed_from_u64(7);
    let mut infeasible = 0;
    let mut differs = 0;
    for _ in 0..3000 {
        let (steps, dy, v0) = random_chain(&mut rng, false);
        let start = Interval::new(v0, v0);
        let (Ok(e), Ok(f)) =
            (exact_chain(start, &steps, None, dy), faithful_chain(start, &steps, dy))
        else {
            continue;
        };
        let vf: Vec<f64> = f.iter().map(|i| i.hi).collect();
        infeasible += usize::from(check_profile(&vf, &steps, dy, 1e-9).is_err());
        differs += usize::from(e.iter().zip(&f).any(|(a, b)| (a.lo - b.lo).abs() > 1e-6));
    }
    assert!(infeasible > 0, "faithful maxima were always feasible");
    assert!(differs > 0, "faithful minima always matched");
}

/// With a Straight limit that binds during back-propagation, the printed counter trick undoes
/// an envelope step that was saturated at the limit and over-clamps; its maxima can then be
/// infeasible (measured and documented in docs/planner.md).
#[test]
fn faithful_alg2_over_clamps_when_the_straight_limit_binds() {
    let mut rng = SmallRng::seed_from_u64(11);
    let (mut total, mut infeasible) = (0, 0);
    for _ in 0..2000 {
        let (steps, dy, v0) = random_chain(&mut rng, true);
        let start = Interval::new(v0, v0);
        let (Ok(e), Ok(f)) =
            (exact_chain(start, &steps, None, dy), faithful_chain(start, &steps, dy))
        else {
            continue;
        };
        total += 1;
        let vf: Vec<f64> = f.iter().map(|i| i.hi).collect();
        infeasible += usize::from(check_profile(&vf, &steps, dy, 1e-9).is_err());
        assert_eq!(e.len(), f.len());
    }
    eprintln!("binding straight limit: {infeasible} of {total} faithful profiles infeasible");
    assert!(infeasible > 0);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Level placement: altitudes that share a spacing in [HEX_LEVEL_M/2, HEX_LEVEL_M] from
    /// the lowest are all levels; any altitudes get a grid no worse than any other spacing in
    /// that range anchored there; the levels lie between floor and ceiling.
    #[test]
    fn waypoint_altitudes_are_levels(
        level_dm in 20i64..=150,
        base_dm in 50i64..=400,
        ks in proptest::collection::vec(0i64..=12, 1..8),
        noise in proptest::collection::vec(-20i64..=20, 1..8),
        exact in any::<bool>(),
    ) {
        let cfg = PlannerConfig {
            level_m: level_dm as f64 / 10.0,
            alt_min_m: 5.0,
            alt_max_m: 150.0,
            ..PlannerConfig::default()
        };
        let step_dm = (level_dm + 1) / 2 + (base_dm % ((level_dm + 2) / 2));
        let alts: Vec<f64> = ks
            .iter()
            .zip(noise.iter().chain(std::iter::repeat(&0)))
            .map(|(&k, &n)| (base_dm + k * step_dm + if exact { 0 } else { n }) as f64 / 10.0)
            .collect();
        let g = LevelGrid::choose(&cfg, alts[0], &alts);
        prop_assert!(g.step_m <= cfg.level_m + 1e-9 && g.step_m >= cfg.level_m / 2.0 - 0.1);
        let worst = |g: &LevelGrid| {
            alts.iter().map(|&a| (g.alt_m(g.nearest(a)) - a).abs()).fold(0.0, f64::max)
        };
        if exact && step_dm <= level_dm {
            prop_assert!(worst(&g) < 1e-6, "{alts:?} not all levels of {g:?}");
        }
        for s in (level_dm / 2).max(1)..=level_dm {
            let other = LevelGrid { base_m: g.base_m, step_m: s as f64 / 10.0 };
            prop_assert!(worst(&g) <= worst(&other) + 1e-6, "{g:?} worse than {other:?}");
        }
        let (lo, hi) = g.range(&cfg);
        prop_assert!(g.alt_m(lo) >= cfg.alt_min_m - 1e-6 && g.alt_m(hi) <= cfg.alt_max_m + 1e-6);
        prop_assert!(g.alt_m(lo - 1) < cfg.alt_min_m && g.alt_m(hi + 1) > cfg.alt_max_m);
    }
}
