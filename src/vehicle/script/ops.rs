//! A script: the primitive operations the vehicle strings together for Takeoff, Mission,
//! Return, Land and goto, executed one after another on the closed-loop helicopter. Each op
//! knows the guidance directive it flies and when it is done; ops tied to a mission item report
//! it current when they start and reached when they finish.

use super::route::Travel;
use crate::guidance::{Directive, RefPath};
use crate::time::SimTime;
use crate::vehicle::helicopter::Helicopter;
use nalgebra::Vector3;
use std::collections::VecDeque;

/// Altitude error under which a climb is complete, m.
const CLIMB_DONE_M: f64 = 0.5;
/// Vertical speed under which a climb is complete, m/s.
const CLIMB_DONE_VZ_MPS: f64 = 0.5;

/// One primitive operation.
#[derive(Debug, Clone, PartialEq)]
pub enum Op {
    /// Climb (or descend) vertically to `target_ned_m`.
    Climb {
        /// Target, NED m.
        target_ned_m: Vector3<f64>,
        /// Mission item, if any.
        seq: Option<u16>,
    },
    /// Follow a planned path; `marks` are (path point index, mission seq) reached in order.
    Follow {
        /// The path.
        path: RefPath,
        /// Items reached when the point is passed, in path order.
        marks: Vec<(usize, u16)>,
        /// The travel the path was made from (the planner's input and output).
        travel: Box<Travel>,
    },
    /// Hover at a point for a while.
    Wait {
        /// Where, NED m.
        pos_ned_m: Vector3<f64>,
        /// How long, s.
        duration_s: f64,
        /// Heading to hold, rad (`None` = the heading when the wait began).
        yaw_rad: Option<f64>,
        /// Mission item, if any.
        seq: Option<u16>,
    },
    /// Descend and touch down over a point.
    Land {
        /// North, m.
        north_m: f64,
        /// East, m.
        east_m: f64,
        /// Mission item, if any.
        seq: Option<u16>,
    },
    /// A mission item with nothing to fly (camera, gimbal, speed change): reached at once.
    Reached {
        /// The item.
        seq: u16,
    },
    /// Wait on the ground, then disarm (PX4's COM_DISARM_LAND).
    Disarm {
        /// Seconds after touchdown.
        after_s: f64,
    },
}

/// What the script reports as it runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OpEvent {
    /// A mission item became current.
    Current(u16),
    /// A mission item was reached.
    Reached(u16),
    /// The vehicle should disarm now.
    Disarm,
    /// The script ran out of ops.
    Finished,
}

/// A queue of ops and the progress of the first.
#[derive(Debug, Clone, Default)]
pub struct Script {
    ops: VecDeque<Op>,
    started: Option<SimTime>,
    marks_done: usize,
    /// Heading when the current op started (held by Wait), rad.
    yaw_at_start_rad: f64,
    /// Every travel of the script as built, in order (kept while ops are flown and dropped).
    planned: Vec<Travel>,
}

impl Script {
    /// A script of `ops`.
    pub fn new(ops: Vec<Op>) -> Self {
        let planned = ops
            .iter()
            .filter_map(|o| match o {
                Op::Follow { travel, .. } => Some(travel.as_ref().clone()),
                _ => None,
            })
            .collect();
        Self { ops: ops.into(), started: None, marks_done: 0, yaw_at_start_rad: 0.0, planned }
    }

    /// The travels the script was built with, in flight order, flown or not.
    pub fn planned(&self) -> &[Travel] {
        &self.planned
    }

    /// Whether nothing is left to do.
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    /// The op being flown.
    pub fn current(&self) -> Option<&Op> {
        self.ops.front()
    }

    /// The last op (a goto's final hold).
    pub fn last(&self) -> Option<&Op> {
        self.ops.back()
    }

    /// The guidance directive for the current op (`None` when the script is empty).
    pub fn directive(&self) -> Option<Directive<'_>> {
        let start = self.started.unwrap_or(SimTime::ZERO);
        Some(match self.ops.front()? {
            Op::Climb { target_ned_m, .. } => Directive::ClimbTo { pos_ned_m: *target_ned_m },
            Op::Follow { path, .. } => Directive::FollowPath { path, start },
            Op::Wait { pos_ned_m, yaw_rad, .. } => Directive::HoldPosition {
                pos_ned_m: *pos_ned_m,
                yaw_rad: yaw_rad.unwrap_or(self.yaw_at_start_rad),
            },
            Op::Land { north_m, east_m, .. } => {
                Directive::Land { north_m: *north_m, east_m: *east_m }
            }
            Op::Reached { .. } | Op::Disarm { .. } => Directive::Idle,
        })
    }

    /// Advances the script at `now` given the vehicle's progress; pushes what happened.
    pub fn tick(&mut self, now: SimTime, heli: &Helicopter, events: &mut Vec<OpEvent>) {
        loop {
            let Some(op) = self.ops.front() else { return };
            if self.started.is_none() {
                self.started = Some(now);
                self.marks_done = 0;
                self.yaw_at_start_rad = heli.sensed_state().euler_rad().2;
                if let Some(seq) = first_seq(op) {
                    events.push(OpEvent::Current(seq));
                }
                if matches!(op, Op::Follow { .. } | Op::Land { .. }) {
                    // Guidance progress still describes the previous directive until the
                    // helicopter has flown this one for a step: judge it from the next tick.
                    return;
                }
            }
            let elapsed_s = now.saturating_since(self.started.unwrap_or(now)).as_secs_f64();
            if !self.op_done(heli, elapsed_s, events) {
                return;
            }
            if let Some(op) = self.ops.pop_front() {
                finish(&op, self.marks_done, events);
            }
            self.started = None;
            if self.ops.is_empty() {
                events.push(OpEvent::Finished);
                return;
            }
        }
    }

    fn op_done(&mut self, heli: &Helicopter, elapsed_s: f64, events: &mut Vec<OpEvent>) -> bool {
        let Some(op) = self.ops.front() else { return true };
        let s = heli.sensed_state();
        match op {
            Op::Climb { target_ned_m, .. } => {
                (s.pos_ned_m.z - target_ned_m.z).abs() < CLIMB_DONE_M
                    && s.vel_ned_mps.z.abs() < CLIMB_DONE_VZ_MPS
            }
            Op::Follow { marks, .. } => {
                let status = heli.progress().path;
                let passed = status.passed_index;
                while let Some(&(idx, seq)) = marks.get(self.marks_done) {
                    if passed.is_none_or(|p| p < idx) {
                        break;
                    }
                    events.push(OpEvent::Reached(seq));
                    self.marks_done += 1;
                    if let Some(&(_, next)) = marks.get(self.marks_done) {
                        events.push(OpEvent::Current(next));
                    }
                }
                status.finished
            }
            Op::Wait { duration_s, .. } => elapsed_s >= *duration_s,
            Op::Land { .. } => heli.progress().touched_down,
            Op::Reached { .. } => true,
            Op::Disarm { after_s } => {
                if heli.on_ground() && elapsed_s >= *after_s {
                    events.push(OpEvent::Disarm);
                    true
                } else {
                    false
                }
            }
        }
    }
}

fn first_seq(op: &Op) -> Option<u16> {
    match op {
        Op::Climb { seq, .. } | Op::Wait { seq, .. } | Op::Land { seq, .. } => *seq,
        Op::Follow { marks, .. } => marks.first().map(|m| m.1),
        Op::Reached { seq } => Some(*seq),
        Op::Disarm { .. } => None,
    }
}

fn finish(op: &Op, marks_done: usize, events: &mut Vec<OpEvent>) {
    match op {
        Op::Climb { seq: Some(s), .. }
        | Op::Wait { seq: Some(s), .. }
        | Op::Land { seq: Some(s), .. } => {
            events.push(OpEvent::Reached(*s));
        }
        Op::Reached { seq } => events.push(OpEvent::Reached(*seq)),
        Op::Follow { marks, .. } => {
            events.extend(marks.iter().skip(marks_done).map(|m| OpEvent::Reached(m.1)));
        }
        _ => {}
    }
}
