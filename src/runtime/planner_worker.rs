//! Runs the vehicle's plan requests away from the event loop, on tokio's blocking pool, one at
//! a time: while one runs, only the newest request waits (an older waiting one is stale
//! anyway). A plan is bounded by HEX_EXP_MAX expansions per leg (its parameter range caps what a
//! peer can ask for) and by [`PLAN_WALL_MAX`] of wall time, after which the vehicle is told it
//! failed (the thread still ends within its expansion budget, and no other plan starts before
//! it has).

use crate::vehicle::planning::{PlanRequest, PlanResult};
use crate::world::World;
use std::time::Duration;
use tokio::sync::mpsc;

/// Longest a plan may take in wall time before the vehicle is told it failed.
pub const PLAN_WALL_MAX: Duration = Duration::from_secs(30);

/// What the worker task reports.
#[derive(Debug)]
pub enum WorkerNews {
    /// Plan `id` ended (or ran out of wall time) with this result.
    Finished(u64, PlanResult),
    /// The worker thread is free again.
    Idle,
}

/// The plan worker of one runtime.
#[derive(Debug)]
pub struct PlanWorker {
    tx: mpsc::Sender<WorkerNews>,
    rx: Option<mpsc::Receiver<WorkerNews>>,
    busy: bool,
    waiting: Option<(u64, PlanRequest)>,
}

impl Default for PlanWorker {
    fn default() -> Self {
        Self::new()
    }
}

impl PlanWorker {
    /// An idle worker.
    pub fn new() -> Self {
        let (tx, rx) = mpsc::channel(4);
        Self { tx, rx: Some(rx), busy: false, waiting: None }
    }

    /// The channel the loop selects on (taken once).
    pub fn take_news(&mut self) -> Option<mpsc::Receiver<WorkerNews>> {
        self.rx.take()
    }

    /// Takes the world's new request, if any, and starts the newest waiting one if the worker
    /// is free.
    pub fn start_next(&mut self, world: &mut World) {
        if let Some(r) = world.take_plan_request() {
            self.waiting = Some(r);
        }
        if self.busy {
            return;
        }
        let Some((id, req)) = self.waiting.take() else { return };
        self.busy = true;
        let tx = self.tx.clone();
        tokio::spawn(async move {
            let mut job = tokio::task::spawn_blocking(move || req.run());
            let result = match tokio::time::timeout(PLAN_WALL_MAX, &mut job).await {
                Ok(Ok(r)) => r,
                Ok(Err(e)) => Err(format!("the planner stopped: {e}")),
                Err(_) => Err(format!(
                    "planning took longer than {} s; move the goal or raise HEX_CELL_M",
                    PLAN_WALL_MAX.as_secs()
                )),
            };
            let timed_out = !job.is_finished();
            let _ = tx.send(WorkerNews::Finished(id, result)).await;
            if timed_out {
                let _ = job.await;
            }
            let _ = tx.send(WorkerNews::Idle).await;
        });
    }

    /// Notes what the worker reported; returns a finished plan for the world.
    pub fn on_news(&mut self, news: WorkerNews) -> Option<(u64, PlanResult)> {
        match news {
            WorkerNews::Finished(id, r) => Some((id, r)),
            WorkerNews::Idle => {
                self.busy = false;
                None
            }
        }
    }
}
