//! The runtime loop (feature `runtime`): the only place that reads the wall clock and sleeps.
//! It paces simulated time by `--speedup`, feeds received datagrams to the world and sends
//! what the world returns. Between deadlines it sleeps (no busy loop).

use super::clock::Pacing;
use super::signing_store::{self, DropLog, StateSaver};
use super::tlog::TlogWriter;
use super::udp::UdpLink;
use crate::protocol::codec::{DecodeStats, Encoder, Frames};
use crate::time::{SimDuration, SimTime};
use crate::world::World;
use crate::world::outbound::{Dest, LinkId, Outbound, Payload};
use crate::world::signing::FrameOutcome;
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
/// MAVLink id of SETUP_SIGNING, never written to the tlog.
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
        Self {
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
    /// the world's sink before they are acknowledged).
    pub fn with_state_dir(mut self, dir: PathBuf) -> Self {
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

    /// Runs until `shutdown` resolves.
    pub async fn run(mut self, shutdown: impl Future<Output = ()>) -> RunStats {
        let (tx, mut rx) = mpsc::channel::<Received>(1024);
        for (i, link) in self.links.iter().enumerate() {
            spawn_receiver(i as u8, link, tx.clone());
        }
        drop(tx);
        tokio::pin!(shutdown);
        let start = Instant::now();
        let mut out = Vec::new();
        loop {
            let now = self.sim_now(start);
            self.world.advance(now, &mut out);
            self.save_signing(false);
            self.flush(&mut out).await;
            let wake = self.next_wake(start, now);
            tokio::select! {
                r = rx.recv() => match r {
                    // The world stores missions and parameters through its sink before it
                    // answers them; a signing key change is stored here, before the flush.
                    Some(d) => {
                        self.on_datagram(d, self.sim_now(start), &mut out);
                        self.persist();
                    }
                    None => break,
                },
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
        RunStats { decode: self.stats, sim_end: self.world.now() }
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

    fn save_signing(&mut self, force: bool) {
        if let Some(saver) = self.signing_saver.as_mut()
            && saver.due(force)
        {
            saver.save(self.world.signing_snapshot());
        }
    }

    /// Splits the datagram into frames; each goes through the world's signing gate before any
    /// service sees it. The tlog records every frame except SETUP_SIGNING (it holds the key).
    fn on_datagram(&mut self, d: Received, now: SimTime, out: &mut Vec<Outbound>) {
        let wall = signing_store::wall_timestamp();
        let mut frames = Frames::new(&d.bytes);
        for frame in frames.by_ref() {
            if frame.message_id() != MSG_SETUP_SIGNING
                && let Some(t) = self.tlog.as_mut()
                && let Err(e) = t.record(now.as_micros(), frame.bytes())
            {
                tracing::warn!("tlog write failed: {e}");
            }
            let link = LinkId(d.link);
            match self.world.receive_frame(link, &frame, wall, now, &mut self.stats, out) {
                FrameOutcome::Handled { from, .. } => {
                    if let Some(l) = self.links.get_mut(usize::from(d.link)) {
                        l.heard(d.addr, from);
                    }
                }
                FrameOutcome::Dropped(cause) => {
                    let name = self.links.get(usize::from(d.link)).map_or("?", |l| l.name);
                    self.drop_log.note(name, d.addr, cause);
                }
                FrameOutcome::Unparsable => {}
            }
        }
        frames.finish(&mut self.stats);
        tracing::debug!(stats = ?self.stats, "datagram from {}", d.addr);
    }

    async fn flush(&mut self, out: &mut Vec<Outbound>) {
        for o in out.drain(..) {
            match o.dest {
                Dest::AllLinks => {
                    for i in 0..self.links.len() {
                        self.send(i, &o.payload, None).await;
                    }
                }
                Dest::Link(l) => self.send(usize::from(l.0), &o.payload, None).await,
                Dest::Peer(l, id) => self.send(usize::from(l.0), &o.payload, Some(id)).await,
            }
        }
    }

    async fn send(&mut self, link: usize, payload: &Payload, to: Option<crate::protocol::MavId>) {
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
        if let Some(t) = self.tlog.as_mut()
            && let Err(e) = t.record(self.world.now().as_micros(), &frame)
        {
            tracing::warn!("tlog write failed: {e}");
        }
        match to {
            Some(id) => l.send_to_id(&frame, id).await,
            None => l.send_all(&frame).await,
        }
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
