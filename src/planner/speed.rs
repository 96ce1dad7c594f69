//! Speed intervals along a maneuver chain: the paper's Algorithm 1 (forward interval of a new
//! node) and Algorithm 2 (back-propagation with the `count_max`/`count_min` trick) as printed,
//! and the exact variant (forward envelope, backward envelope, maximal speeds).
//!
//! Speeds are path speeds in m/s. Speed changes only on Straights (at most `accel_mps2` up and
//! `decel_mps2` down over the Straight's length); during a Turn or Pitch it stays constant and
//! must lie in the maneuver's limit interval.

/// A closed speed interval `[lo, hi]`, m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Minimum speed, m/s.
    pub lo: f64,
    /// Maximum speed, m/s.
    pub hi: f64,
}

impl Interval {
    /// `[lo, hi]`.
    pub const fn new(lo: f64, hi: f64) -> Self {
        Interval { lo, hi }
    }

    /// The intersection, or `None` when empty.
    pub fn intersect(self, o: Interval) -> Option<Interval> {
        let iv = Interval::new(self.lo.max(o.lo), self.hi.min(o.hi));
        (iv.lo <= iv.hi).then_some(iv)
    }
}

/// The kind of maneuver that produced a chain node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepKind {
    /// The start node (no maneuver).
    Start,
    /// A Straight: speed may change.
    Straight,
    /// A Turn: speed constant.
    Turn,
    /// A Pitch: speed constant.
    Pitch,
}

/// The maneuver that produced a node: kind, length (m) and limit interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Maneuver kind.
    pub kind: StepKind,
    /// Length of the maneuver, m (used for Straights).
    pub s_m: f64,
    /// Minimum and maximum speed of the maneuver, m/s.
    pub lim: Interval,
}

/// Acceleration limits, m/s².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    /// Maximum acceleration, m/s².
    pub accel_mps2: f64,
    /// Maximum deceleration, m/s².
    pub decel_mps2: f64,
}

fn sqrt0(x: f64) -> f64 {
    x.max(0.0).sqrt()
}

/// Algorithm 1: the interval of a node produced by `step` from a node with interval `prev`.
/// Line 3 uses the deceleration limit, line 4 the acceleration limit; the radicand is clamped
/// at 0 and an empty Straight interval returns `None` (both unstated in the paper).
pub fn alg1(prev: Interval, step: &Step, dy: Dynamics) -> Option<Interval> {
    match step.kind {
        StepKind::Start => Some(prev),
        StepKind::Straight => {
            let lo = step.lim.lo.max(sqrt0(prev.lo * prev.lo - 2.0 * dy.decel_mps2 * step.s_m));
            let hi = step.lim.hi.min((prev.hi * prev.hi + 2.0 * dy.accel_mps2 * step.s_m).sqrt());
            (lo <= hi).then_some(Interval::new(lo, hi))
        }
        StepKind::Turn | StepKind::Pitch => prev.intersect(step.lim),
    }
}

/// A chain of nodes walked backwards by Algorithm 2 (search nodes or a plain vector).
pub trait SpeedChain {
    /// Node handle.
    type Id: Copy;
    /// The node's current interval.
    fn interval(&self, id: Self::Id) -> Interval;
    /// Overwrites the node's interval.
    fn set_interval(&mut self, id: Self::Id, iv: Interval);
    /// The maneuver that produced the node.
    fn step(&self, id: Self::Id) -> Step;
    /// The predecessor, `None` at the start.
    fn pred(&self, id: Self::Id) -> Option<Self::Id>;
}

/// Algorithm 2 as printed: back-propagates the interval of `new` into its ancestors.
pub fn alg2<C: SpeedChain>(chain: &mut C, new: C::Id, dy: Dynamics) {
    let (mut count_max, mut count_min) = (0i64, 0i64);
    let first = chain.interval(new);
    let (mut minspd, mut maxspd) = (first.lo, first.hi);
    let mut stack = Vec::new();
    let mut cur = chain.pred(new);
    while let Some(c) = cur {
        let iv = chain.interval(c);
        if !(iv.lo < minspd || iv.hi > maxspd) {
            break;
        }
        stack.push(c);
        let st = chain.step(c);
        if st.kind == StepKind::Straight {
            maxspd = st.lim.hi.min((maxspd * maxspd + 2.0 * dy.decel_mps2 * st.s_m).sqrt());
            if maxspd != st.lim.hi {
                count_max += 1;
            }
            minspd = st.lim.lo.max(sqrt0(minspd * minspd - 2.0 * dy.accel_mps2 * st.s_m));
            if minspd != st.lim.lo {
                count_min += 1;
            }
        }
        cur = chain.pred(c);
    }
    while let Some(c) = stack.pop() {
        let st = chain.step(c);
        if st.kind == StepKind::Straight {
            let undo_max = count_max >= count_min;
            let undo_min = count_max <= count_min;
            if undo_max {
                maxspd = sqrt0(maxspd * maxspd - 2.0 * dy.decel_mps2 * st.s_m);
                count_max -= 1;
            }
            if undo_min {
                minspd = (minspd * minspd + 2.0 * dy.accel_mps2 * st.s_m).sqrt();
                count_min -= 1;
            }
        }
        let iv = chain.interval(c);
        chain.set_interval(c, Interval::new(iv.lo.max(minspd), iv.hi.min(maxspd)));
    }
}

/// A chain held in vectors: node `i`'s predecessor is `i − 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct VecChain {
    /// Intervals per node.
    pub intervals: Vec<Interval>,
    /// Maneuver per node (`steps[0]` is the start).
    pub steps: Vec<Step>,
}

impl SpeedChain for VecChain {
    type Id = usize;
    fn interval(&self, id: usize) -> Interval {
        self.intervals[id]
    }
    fn set_interval(&mut self, id: usize, iv: Interval) {
        self.intervals[id] = iv;
    }
    fn step(&self, id: usize) -> Step {
        self.steps[id]
    }
    fn pred(&self, id: usize) -> Option<usize> {
        id.checked_sub(1)
    }
}

/// The paper's procedure over a whole chain: Algorithm 1 then Algorithm 2 at every new node.
/// Returns the final intervals, or the index of the first node Algorithm 1 rejects.
pub fn faithful_chain(
    start: Interval,
    steps: &[Step],
    dy: Dynamics,
) -> Result<Vec<Interval>, usize> {
    let mut chain = VecChain { intervals: Vec::with_capacity(steps.len()), steps: steps.to_vec() };
    for (i, st) in steps.iter().enumerate() {
        let prev = if i == 0 { start } else { chain.intervals[i - 1] };
        let iv = if i == 0 {
            start.intersect(st.lim).ok_or(0usize)?
        } else {
            alg1(prev, st, dy).ok_or(i)?
        };
        chain.intervals.push(iv);
        alg2(&mut chain, i, dy);
    }
    Ok(chain.intervals)
}

/// Exact forward envelope: the set of speeds reachable at each node. `Err(i)` if node `i` is
/// unreachable. `steps[0]` is the start (its limit intersects `start`).
pub fn forward(start: Interval, steps: &[Step], dy: Dynamics) -> Result<Vec<Interval>, usize> {
    let mut out = Vec::with_capacity(steps.len());
    let mut prev = start;
    for (i, st) in steps.iter().enumerate() {
        let iv = if i == 0 { start.intersect(st.lim) } else { alg1(prev, st, dy) };
        prev = iv.ok_or(i)?;
        out.push(prev);
    }
    Ok(out)
}

/// Exact backward pass: shrinks forward intervals to the speeds that also reach the end.
/// `Err(i)` names the first node (from the end) whose interval becomes empty.
pub fn backward(fwd: &mut [Interval], steps: &[Step], dy: Dynamics) -> Result<(), usize> {
    for i in (1..fwd.len()).rev() {
        let next = fwd[i];
        let st = &steps[i];
        let pre = match st.kind {
            StepKind::Straight => Interval::new(
                sqrt0(next.lo * next.lo - 2.0 * dy.accel_mps2 * st.s_m),
                (next.hi * next.hi + 2.0 * dy.decel_mps2 * st.s_m).sqrt(),
            ),
            _ => next,
        };
        fwd[i - 1] = fwd[i - 1].intersect(pre).ok_or(i - 1)?;
    }
    Ok(())
}

/// The exact variant over a chain: forward envelope, optional end target, backward pass.
/// Choosing every node's maximum gives a feasible profile (the maximum of feasible profiles is
/// feasible, as all constraints are difference constraints on v²).
pub fn exact_chain(
    start: Interval,
    steps: &[Step],
    target: Option<Interval>,
    dy: Dynamics,
) -> Result<Vec<Interval>, usize> {
    let mut iv = forward(start, steps, dy)?;
    if let (Some(t), Some(last)) = (target, iv.last_mut()) {
        *last = last.intersect(t).ok_or(steps.len() - 1)?;
    }
    backward(&mut iv, steps, dy)?;
    Ok(iv)
}

/// Checks a speed profile against the chain: Straights within `|v_i² − v_{i−1}²| ≤ 2·a·s`,
/// Turns and Pitches at constant speed, every speed inside its maneuver limit (tolerance
/// `tol` in m/s and m²/s²). Returns the first offending node and the violated constraint.
pub fn check_profile(
    speeds: &[f64],
    steps: &[Step],
    dy: Dynamics,
    tol: f64,
) -> Result<(), (usize, &'static str)> {
    for (i, (&v, st)) in speeds.iter().zip(steps).enumerate() {
        if v < st.lim.lo - tol || v > st.lim.hi + tol {
            return Err((i, "speed outside the maneuver limit"));
        }
        if i == 0 {
            continue;
        }
        let u = speeds[i - 1];
        match st.kind {
            StepKind::Straight => {
                let dv2 = v * v - u * u;
                if dv2 > 2.0 * dy.accel_mps2 * st.s_m + tol {
                    return Err((i, "acceleration limit"));
                }
                if -dv2 > 2.0 * dy.decel_mps2 * st.s_m + tol {
                    return Err((i, "deceleration limit"));
                }
            }
            _ if (v - u).abs() > tol => return Err((i, "speed changes during a Turn or Pitch")),
            _ => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const DY: Dynamics = Dynamics { accel_mps2: 2.0, decel_mps2: 2.0 };

    fn s(len: f64, hi: f64) -> Step {
        Step { kind: StepKind::Straight, s_m: len, lim: Interval::new(0.0, hi) }
    }

    #[test]
    fn must_slow_down_before_a_turn() {
        let turn = Step { kind: StepKind::Turn, s_m: 0.0, lim: Interval::new(0.0, 4.0) };
        let start = Step { kind: StepKind::Start, s_m: 0.0, lim: Interval::new(0.0, 20.0) };
        let steps = [start, s(20.0, 15.0), s(20.0, 15.0), s(20.0, 15.0), turn, s(20.0, 15.0)];
        let iv = exact_chain(Interval::new(0.0, 0.0), &steps, None, DY).expect("feasible");
        let v: Vec<f64> = iv.iter().map(|i| i.hi).collect();
        assert!(v[3] <= 4.0 + 1e-12 && v[2] > v[3], "{v:?}");
        check_profile(&v, &steps, DY, 1e-9).expect("maxima are feasible");
        let faithful = faithful_chain(Interval::new(0.0, 0.0), &steps, DY).expect("feasible");
        let vf: Vec<f64> = faithful.iter().map(|i| i.hi).collect();
        check_profile(&vf, &steps, DY, 1e-9).expect("paper regime: feasible");
    }

    #[test]
    fn turn_above_reachable_speed_is_rejected() {
        let fast_turn = Step { kind: StepKind::Turn, s_m: 0.0, lim: Interval::new(12.0, 20.0) };
        let start = Step { kind: StepKind::Start, s_m: 0.0, lim: Interval::new(0.0, 20.0) };
        assert_eq!(
            forward(Interval::new(0.0, 0.0), &[start, s(20.0, 15.0), fast_turn], DY),
            Err(2)
        );
    }
}
