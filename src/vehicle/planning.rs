//! Planning as a request: everything a script build needs, owned ([`PlanRequest`]), so that
//! a plan can run away from the event loop and come back later.
//!
//! By default the vehicle runs a request at once, inside the call that needed it (the same
//! result as building the script inline; `hexpilot fly` and the Rust tests work that way). With
//! [`Vehicle::set_deferred_planning`] it instead keeps the request as pending: it hovers where
//! it is (an arming that needs a plan stays disarmed on the ground until the plan is in), hands the request out through
//! [`Vehicle::take_plan_request`], and flies the script when [`Vehicle::plan_finished`] brings
//! the result. A result for anything but the newest request, or one that arrives after the
//! vehicle moved on (disarmed, or left the mode the plan was for), is dropped.

use super::script::builder::{compile, mission_script};
use super::script::ops::Op;
use super::script::route::{BuildContext, RouteBuilder};
use super::{FlightMode, MissionState, Outcome, Refusal, Severity, Vehicle, VehicleEvent};
use crate::geo::LocalFrame;
use crate::mission::fence::Fence;
use crate::mission::nav::NavStep;
use crate::mission::store::MissionStore;
use crate::time::SimTime;
use crate::vehicle::config::VehicleConfig;
use nalgebra::Vector3;

/// What a plan is for (what happens to its script).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanPurpose {
    /// The stored mission, from its current item.
    Mission,
    /// Return to launch.
    Return,
    /// A goto, then hold.
    Goto,
}

impl PlanPurpose {
    /// The mode the vehicle must still be in for the result to be flown.
    fn mode(self) -> FlightMode {
        match self {
            PlanPurpose::Mission => FlightMode::Mission,
            PlanPurpose::Return => FlightMode::Return,
            PlanPurpose::Goto => FlightMode::Hold,
        }
    }
}

#[derive(Debug, Clone)]
enum Job {
    Mission { steps: Vec<NavStep>, on_ground: bool },
    Return,
    Goto { target_ned_m: Vector3<f64> },
}

/// One script build with all its inputs, owned (it can be sent to another thread).
#[derive(Debug, Clone)]
pub struct PlanRequest {
    cfg: VehicleConfig,
    frame: LocalFrame,
    fence: Fence,
    /// Where the script starts, NED m from home.
    pos_ned_m: Vector3<f64>,
    /// Cruise speed, m/s.
    speed_mps: f64,
    job: Job,
}

/// A finished build: the ops to fly, or a readable planning failure.
pub type PlanResult = Result<Vec<Op>, String>;

impl PlanRequest {
    /// What the plan is for.
    pub fn purpose(&self) -> PlanPurpose {
        match self.job {
            Job::Mission { .. } => PlanPurpose::Mission,
            Job::Return => PlanPurpose::Return,
            Job::Goto { .. } => PlanPurpose::Goto,
        }
    }

    /// Builds the script (the planner's work; bounded by HEX_EXP_MAX per leg).
    ///
    /// # Errors
    /// A readable planning failure naming the item, leg or zone.
    pub fn run(&self) -> PlanResult {
        let ctx = BuildContext { cfg: &self.cfg, frame: &self.frame, fence: &self.fence };
        match &self.job {
            Job::Mission { steps, on_ground } => {
                mission_script(ctx, steps, self.pos_ned_m, *on_ground, self.speed_mps)
            }
            Job::Return => {
                let mut b = RouteBuilder::new(ctx, self.pos_ned_m, self.speed_mps);
                b.return_home(None).map_err(|e| e.to_string())?;
                compile(b.finish().map_err(|e| e.to_string())?)
            }
            Job::Goto { target_ned_m } => {
                let mut b = RouteBuilder::new(ctx, self.pos_ned_m, self.speed_mps);
                b.goal(*target_ned_m, self.cfg.acceptance_m, None, None);
                let mut ops = compile(b.finish().map_err(|e| e.to_string())?)?;
                // The path ends within the acceptance radius; then hold at the target itself.
                ops.push(Op::Wait {
                    pos_ned_m: *target_ned_m,
                    duration_s: f64::INFINITY,
                    yaw_rad: None,
                    seq: None,
                });
                Ok(ops)
            }
        }
    }
}

/// The plan the vehicle waits for (deferred planning only).
#[derive(Debug, Clone)]
pub(super) struct PendingPlan {
    id: u64,
    purpose: PlanPurpose,
    /// An arming that waits for the plan: the vehicle stays disarmed until it is in.
    arming: bool,
    /// Not yet handed out.
    request: Option<PlanRequest>,
    /// A goto's target, NED m.
    goto_ned_m: Option<Vector3<f64>>,
    /// A replan after the fence changed: a failure is GF_ACTION.
    airspace: bool,
}

/// Deferred-planning state of the vehicle.
#[derive(Debug, Clone, Default)]
pub(super) struct Planning {
    deferred: bool,
    last_id: u64,
    pending: Option<PendingPlan>,
}

impl Vehicle {
    /// Whether plans are handed out (true) or run inline at once (false, the default).
    pub fn set_deferred_planning(&mut self, deferred: bool) {
        self.planning.deferred = deferred;
    }

    /// The id of the plan the vehicle waits for, if any.
    pub fn pending_plan(&self) -> Option<u64> {
        self.planning.pending.as_ref().map(|p| p.id)
    }

    /// The pending request, once: whoever takes it runs it and calls [`Self::plan_finished`].
    pub fn take_plan_request(&mut self) -> Option<(u64, PlanRequest)> {
        let p = self.planning.pending.as_mut()?;
        p.request.take().map(|r| (p.id, r))
    }

    /// A request for the current state (inputs copied from the vehicle).
    fn plan_request(&self, fence: &Fence, job: Job) -> PlanRequest {
        PlanRequest {
            cfg: self.cfg.clone(),
            frame: self.frame,
            fence: self.fence_with_traffic(fence),
            pos_ned_m: self.pos_ned_m(),
            speed_mps: self.speed_override_mps.unwrap_or(self.cfg.cruise_mps),
            job,
        }
    }

    /// The stored mission's steps as a request.
    pub(super) fn mission_request(&self, fence: &Fence, steps: Vec<NavStep>) -> PlanRequest {
        let on_ground = self.heli.on_ground();
        self.plan_request(fence, Job::Mission { steps, on_ground })
    }

    /// A return to launch as a request.
    pub(super) fn return_request(&self, fence: &Fence) -> PlanRequest {
        self.plan_request(fence, Job::Return)
    }

    /// A goto as a request.
    pub(super) fn goto_request(&self, fence: &Fence, target_ned_m: Vector3<f64>) -> PlanRequest {
        self.plan_request(fence, Job::Goto { target_ned_m })
    }

    /// Runs `req` now and flies its script (inline), or keeps it pending and holds (deferred).
    ///
    /// # Errors
    /// Inline only: the planning failure (nothing changed).
    pub(super) fn plan_and_fly(
        &mut self,
        req: PlanRequest,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) -> Result<(), String> {
        if !self.planning.deferred {
            let ops = req.run()?;
            self.traffic_planned(now);
            self.fly_plan(req.purpose(), ops, now, events);
            return Ok(());
        }
        self.traffic_planned(now);
        self.hold_here();
        self.planning.last_id += 1;
        let id = self.planning.last_id;
        let purpose = req.purpose();
        let on_ground = self.heli.on_ground();
        let goto_ned_m = match req.job {
            Job::Goto { target_ned_m } => Some(target_ned_m),
            _ => None,
        };
        let p = PendingPlan {
            id,
            purpose,
            arming: false,
            request: Some(req),
            goto_ned_m,
            airspace: false,
        };
        self.planning.pending = Some(p);
        let what = match purpose {
            PlanPurpose::Mission => "mission",
            PlanPurpose::Return => "return",
            PlanPurpose::Goto => "goto",
        };
        let doing = if on_ground { "waiting on the ground" } else { "holding" };
        events.push(VehicleEvent::Said(Severity::Info, format!("Planning {what}; {doing}")));
        Ok(())
    }

    /// Called by `arm` once the mode's flight is asked for: if it waits for a plan, the
    /// vehicle disarms again and arms when the plan is in (true).
    pub(super) fn arm_when_planned(&mut self) -> bool {
        let Some(p) = self.planning.pending.as_mut() else { return false };
        p.arming = true;
        self.armed = false;
        true
    }

    /// The target of the goto whose plan is pending, NED m.
    pub(super) fn pending_goto(&self) -> Option<Vector3<f64>> {
        self.planning.pending.as_ref().and_then(|p| p.goto_ned_m)
    }

    /// Forgets the plan waited for (its result is dropped as stale when it comes).
    pub(super) fn drop_pending_plan(&mut self) {
        self.planning.pending = None;
    }

    /// Marks the pending plan as a replan after a fence change (a failure is GF_ACTION).
    pub(super) fn mark_airspace_replan(&mut self) {
        if let Some(p) = self.planning.pending.as_mut() {
            p.airspace = true;
        }
    }

    /// Whether an arming waits for its plan (a repeated arm request changes nothing).
    pub(super) fn arming_after_plan(&self) -> bool {
        self.planning.pending.as_ref().is_some_and(|p| p.arming)
    }

    fn fly_plan(
        &mut self,
        purpose: PlanPurpose,
        ops: Vec<Op>,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) {
        if purpose == PlanPurpose::Mission {
            self.mission_state = MissionState::Active;
        }
        self.run_script(ops, now, events);
    }

    /// The result of plan `id`: flown if it is the plan the vehicle waits for and the vehicle
    /// is still in the mode it was for (and armed, or for an arming that waits: still
    /// disarmed, then it arms); `None` if dropped (stale or unknown). A failure holds in the
    /// air (or leaves a waiting arming disarmed) and is the refusal; a replan after a fence
    /// change that fails takes GF_ACTION instead (around the fence of `missions`).
    pub fn plan_finished(
        &mut self,
        id: u64,
        result: PlanResult,
        missions: &MissionStore,
        now: SimTime,
    ) -> Option<Outcome> {
        let p = self.planning.pending.take_if(|p| p.id == id)?;
        if self.armed == p.arming || self.mode != p.purpose.mode() {
            return None;
        }
        let mut events = Vec::new();
        match result {
            Ok(ops) if p.arming => {
                self.armed = true;
                events.push(VehicleEvent::Said(Severity::Info, "Armed".into()));
                self.fly_plan(p.purpose, ops, now, &mut events);
                Some(Ok(events))
            }
            Ok(ops) => {
                self.fly_plan(p.purpose, ops, now, &mut events);
                Some(Ok(events))
            }
            Err(reason) if p.arming => Some(Err(Refusal(format!("Arming denied: {reason}")))),
            Err(reason)
                if p.purpose == PlanPurpose::Return && self.failsafe_in_force().is_some() =>
            {
                // A failsafe's Return that cannot be planned lands where it is.
                self.start_land(now, &mut events);
                self.mode = FlightMode::Land;
                Some(Err(Refusal(format!("Return failed: {reason}; landing"))))
            }
            Err(reason) if p.airspace => {
                self.no_route(&reason, missions, now, &mut events);
                Some(Ok(events))
            }
            Err(reason) => {
                self.hold_here();
                self.mode = FlightMode::Hold;
                Some(Err(Refusal(format!("Planning failed, holding: {reason}"))))
            }
        }
    }
}
