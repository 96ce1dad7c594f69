//! The runtime loop (feature `runtime`): the only place that reads the wall clock and sleeps.
//! It paces simulated time by `--speedup`, feeds received datagrams to the world and sends
//! what the world returns. Between deadlines it sleeps (no busy loop).

use super::clock::Pacing;
use super::planner_worker::PlanWorker;
use super::signing_store::{self, DropLog, StateSaver};
use super::tlog::TlogWriter;
use super::udp::UdpLink;

use crate::protocol::codec::{DecodeStats, Decoded, Encoder, Frames};
use crate::telemetry::outbox::Class;
use crate::time::{SimDuration, SimTime};
use crate::world::World;
use crate::world::outbound::{Dest, LinkId, Outbound, Payload};
use crate::world::signing::{Gated, sender_of};
use mavlink::dialects::common::MavMessage;
use std::fs::File;
use std::future::Future;
use std::io::BufWriter;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;
use tokio::sync::mpsc;
use tokio::time::Instant;

/// Largest datagram read.
const MAX_DATAGRAM: usize = 2048;
/// MAVLink id of SETUP_SIGNING (never recorded: it carries the key).
const MSG_SETUP_SIGNING: u32 = 256;
/// Longest the loop sleeps without checking the world, wall time.
const MAX_SLEEP: Duration = Duration::from_millis(50);
/// Shortest gap between two wakeups, wall time: streams due within it go out together, at
/// most this late. Bounds CPU at high telemetry rates (the API link streams ATTITUDE at 100 Hz).
const MIN_SLEEP: Duration = Duration::from_millis(10);

/// A received datagram with the link it arrived on.
struct Received {
    link: u8,
    addr: SocketAddr,
    bytes: Vec<u8>,
}

/// What the run saw, for the exit log.
#[derive(Debug, Default, Clone, Copy)]
pub struct RunStats {
    /// Decoding counters.
    pub decode: DecodeStats,
    /// Simulated time reached.
    pub sim_end: SimTime,
}

/// Everything the loop owns.
pub struct Runner {
    world: World,
    links: Vec<UdpLink>,
    encoders: Vec<Encoder>,
    pacing: Pacing,
    tlog: Option<TlogWriter<BufWriter<File>>>,
    stats: DecodeStats,
    state_dir: Option<PathBuf>,
    signing_saver: Option<StateSaver>,
    drop_log: DropLog,
    planner: PlanWorker,
    /// When the loop started (the wall clock the protocol timeouts also wait for).
    start: Instant,
}

impl Runner {
    /// A runner over bound links.
    pub fn new(
        world: World,
        links: Vec<UdpLink>,
        pacing: Pacing,
        tlog: Option<TlogWriter<BufWriter<File>>>,
    ) -> Self {
        let encoders = links.iter().map(|_| Encoder::new(world.own())).collect();
        let mut world = world;
        world.set_deferred_planning(true);
        Self {
            planner: PlanWorker::new(),
            start: Instant::now(),
            world,
            links,
            encoders,
            pacing,
            tlog,
            stats: DecodeStats::default(),
            state_dir: None,
            signing_saver: None,
            drop_log: DropLog::default(),
        }
    }

    /// Keep the signing key and signing state in `dir` (missions and parameters are saved by
    /// the world's sink before they are acknowledged); removes the temporary files an earlier
    /// process left there when it died mid-write.
    pub fn with_state_dir(mut self, dir: PathBuf) -> Self {
        match crate::persist::clean_stale_temp_files(&dir) {
            Ok(removed) => {
                for p in removed {
                    tracing::info!("removed stale temporary file {}", p.display());
                }
            }
            Err(e) => tracing::warn!(
                "cleaning stale temporary files in {} failed: {e}; remove *.tmp there by hand",
                dir.display()
            ),
        }
        self.signing_saver = Some(StateSaver::new(dir.clone()));
        self.state_dir = Some(dir);
        self
    }

    fn persist(&mut self) {
        let Some(dir) = self.state_dir.as_deref() else { return };
        if let Some(change) = self.world.take_key_change()
            && let Err(e) = signing_store::save_key(dir, &change)
        {
            tracing::error!("{e}; the signing key change lives until restart");
        }
    }

    fn save_signing(&mut self, force: bool) {
        if let Some(saver) = self.signing_saver.as_mut()
            && saver.due(force)
        {
            saver.save(self.world.signing_snapshot());
        }
    }

    /// Runs until `shutdown` resolves.
    pub async fn run(mut self, shutdown: impl Future<Output = ()>) -> RunStats {
        let (tx, mut rx) = mpsc::channel::<Received>(1024);
        for (i, link) in self.links.iter().enumerate() {
            spawn_receiver(i as u8, link, tx.clone());
        }
        drop(tx);
        tokio::pin!(shutdown);
        self.start = Instant::now();
        let start = self.start;
        let mut out = Vec::new();
        let Some(mut plans) = self.planner.take_news() else { return self.stats_now() };
        loop {
            let now = self.sim_now(start);
            self.world.set_wall_clock(self.wall_now());
            self.world.advance(now, &mut out);
            self.save_signing(false);
            self.flush(&mut out);
            self.planner.start_next(&mut self.world);
            let wake = self.next_wake(start, now);
            tokio::select! {
                r = rx.recv() => match r {
                    // The world stores missions and parameters through its sink before it
                    // answers them; a signing key change is stored here, before the flush.
                    Some(d) => {
                        self.world.set_wall_clock(self.wall_now());
                        self.on_datagram(d, self.sim_now(start), &mut out);
                        self.persist();
                    }
                    None => break,
                },
                Some(news) = plans.recv() => {
                    if let Some((id, result)) = self.planner.on_news(news) {
                        let now = self.sim_now(start);
                        self.world.plan_finished(id, result, now, &mut out);
                    }
                }
                () = tokio::time::sleep_until(wake) => {}
                () = &mut shutdown => break,
            }
        }
        self.save_signing(true);
        let c = self.world.signing().counts();
        tracing::info!(?c, "signing gate");
        if let Some(t) = self.tlog.as_mut()
            && let Err(e) = t.flush()
        {
            tracing::warn!("tlog flush failed: {e}");
        }
        self.stats_now()
    }

    fn stats_now(&self) -> RunStats {
        RunStats { decode: self.stats, sim_end: self.world.now() }
    }

    /// Wall time since the loop started, as µs on the simulated-time scale.
    fn wall_now(&self) -> SimTime {
        SimTime(u64::try_from(self.start.elapsed().as_micros()).unwrap_or(u64::MAX))
    }

    fn sim_now(&self, start: Instant) -> SimTime {
        self.pacing.sim_at(start.elapsed()).unwrap_or(self.world.now()).max(self.world.now())
    }

    fn next_wake(&self, start: Instant, now: SimTime) -> Instant {
        let next = self.world.next_deadline().unwrap_or(now + SimDuration::from_secs(1));
        let wall = start + self.pacing.wall_at(next);
        let earliest = Instant::now() + MIN_SLEEP;
        wall.clamp(earliest, Instant::now() + MAX_SLEEP)
    }

    /// Splits the datagram into frames; each goes through the world's signing gate before any
    /// service sees it, and only a frame that passes makes its sender a peer. The tlog records
    /// every frame except SETUP_SIGNING (it holds the key).
    fn on_datagram(&mut self, d: Received, now: SimTime, out: &mut Vec<Outbound>) {
        let sign_wall = signing_store::wall_timestamp();
        let wall = Instant::now().into_std();
        let link = LinkId(d.link);
        let mut frames = Frames::new(&d.bytes);
        for frame in frames.by_ref() {
            if frame.message_id() != MSG_SETUP_SIGNING
                && let Some(t) = self.tlog.as_mut()
                && let Err(e) = t.record(now.as_micros(), frame.bytes())
            {
                tracing::warn!("tlog write failed: {e}");
            }
            let (decoded, authenticated) =
                match self.world.gate_frame(link, &frame, sign_wall, &mut self.stats) {
                    Gated::Pass { decoded, authenticated } => (decoded, authenticated),
                    Gated::Dropped(cause) => {
                        let name = self.links.get(usize::from(d.link)).map_or("?", |l| l.name);
                        self.drop_log.note(name, d.addr, cause);
                        continue;
                    }
                    Gated::Unparsable => continue,
                };
            let from = sender_of(&decoded);
            let heartbeat = matches!(&decoded, Decoded::Message { msg, .. }
                if matches!(**msg, MavMessage::HEARTBEAT(_)));
            let pinned = self.world.transfer_peer().filter(|(l, _)| *l == link).map(|(_, p)| p);
            let peer = match self.links.get_mut(usize::from(d.link)) {
                Some(l) => l.heard(d.addr, from, heartbeat, wall, pinned),
                None => continue,
            };
            self.world.handle_gated(link, peer, decoded, authenticated, now, out);
        }
        frames.finish(&mut self.stats);
        tracing::debug!(stats = ?self.stats, "datagram from {}", d.addr);
    }

    /// Sends what the world returned; never waits (a busy socket queues, bounded).
    fn flush(&mut self, out: &mut Vec<Outbound>) {
        for l in &mut self.links {
            l.drain();
        }
        for o in out.drain(..) {
            let class = class_of(&o);
            match o.dest {
                Dest::AllLinks => {
                    // Recorded once (as it went out on the first link), sent on every link.
                    for i in 0..self.links.len() {
                        self.send(i, &o.payload, class, Target::All, i == 0);
                    }
                }
                Dest::Link(l) => self.send(usize::from(l.0), &o.payload, class, Target::All, true),
                Dest::Peer(l, id) => {
                    self.send(usize::from(l.0), &o.payload, class, Target::Id(id), true);
                }
                Dest::Reply(l, peer, id) => {
                    self.send(usize::from(l.0), &o.payload, class, Target::Peer(peer, id), true);
                }
            }
        }
    }

    /// Encodes (signed where a key is set) and sends one message; `record` puts it in the tlog
    /// (a message sent to every link is recorded once).
    fn send(&mut self, link: usize, payload: &Payload, class: Class, to: Target, record: bool) {
        if !self.world.sends_on(LinkId(link as u8)) {
            return;
        }
        let (Some(enc), Some(l)) = (self.encoders.get_mut(link), self.links.get_mut(link)) else {
            return;
        };
        let sign = self.world.sign_with(LinkId(link as u8), signing_store::wall_timestamp());
        let frame = match payload {
            Payload::Msg(m) => enc.encode_signed(m, sign),
            Payload::RawCommandAck { command, result, to } => {
                enc.encode_command_ack_signed(*command, *result, *to, sign)
            }
        };
        if let Some(t) = self.tlog.as_mut().filter(|_| record)
            && let Err(e) = t.record(self.world.now().as_micros(), &frame)
        {
            tracing::warn!("tlog write failed: {e}");
        }
        match to {
            Target::All => l.send_all(&frame, class),
            Target::Id(id) => l.send_to_id(&frame, id, class),
            Target::Peer(peer, id) => l.send_to_peer(&frame, peer, id, class),
        }
    }
}

/// Where on a link a datagram goes.
#[derive(Debug, Clone, Copy)]
enum Target {
    All,
    Id(crate::protocol::MavId),
    Peer(crate::world::outbound::PeerRef, crate::protocol::MavId),
}

/// Streams are telemetry (dropped first when a socket backs up); HEARTBEAT and everything
/// else (replies, STATUSTEXT, MISSION_CURRENT) are never dropped to make room.
fn class_of(o: &Outbound) -> Class {
    match (&o.payload, o.dest) {
        (Payload::Msg(MavMessage::HEARTBEAT(_)), _) => Class::Heartbeat,
        (_, Dest::Link(_)) => Class::Telemetry,
        _ => Class::Reply,
    }
}

fn spawn_receiver(link: u8, l: &UdpLink, tx: mpsc::Sender<Received>) {
    let socket = l.socket();
    let name = l.name;
    tokio::spawn(async move {
        let mut buf = vec![0u8; MAX_DATAGRAM];
        loop {
            match socket.recv_from(&mut buf).await {
                Ok((n, addr)) => {
                    let d = Received { link, addr, bytes: buf[..n].to_vec() };
                    if tx.send(d).await.is_err() {
                        return;
                    }
                }
                // ICMP errors and the like: log and keep serving.
                Err(e) => tracing::debug!(link = name, "recv error: {e}"),
            }
        }
    });
}
