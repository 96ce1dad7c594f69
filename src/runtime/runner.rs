//! The runtime loop (feature `runtime`): the only place that reads the wall clock and sleeps.
//! It paces simulated time by `--speedup`, feeds received datagrams to the world and sends
//! what the world returns. Between deadlines it sleeps (no busy loop).

use super::clock::Pacing;
use super::tlog::TlogWriter;
use super::udp::UdpLink;
use crate::protocol::codec::{DecodeStats, Decoded, Encoder, decode_datagram};
use crate::time::{SimDuration, SimTime};
use crate::world::World;
use crate::world::outbound::{Dest, LinkId, Outbound, Payload};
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
        }
    }

    /// Persist changed parameters and missions in `dir`.
    pub fn with_state_dir(mut self, dir: PathBuf) -> Self {
        self.state_dir = Some(dir);
        self
    }

    fn persist(&mut self) {
        let dirty = self.world.take_dirty();
        let Some(dir) = self.state_dir.as_deref() else { return };
        if dirty.params
            && let Err(e) = self.world.params().save_overrides(dir)
        {
            tracing::error!(
                "saving parameters to {} failed: {e}; changes live until restart",
                dir.display()
            );
        }
        if dirty.missions
            && let Err(e) = crate::mission::persist::save(dir, self.world.missions())
        {
            tracing::error!(
                "saving missions to {} failed: {e}; they live until restart",
                dir.display()
            );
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
            self.flush(&mut out).await;
            let wake = self.next_wake(start, now);
            tokio::select! {
                r = rx.recv() => match r {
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

    fn on_datagram(&mut self, d: Received, now: SimTime, out: &mut Vec<Outbound>) {
        if let Some(t) = self.tlog.as_mut()
            && let Err(e) = t.record(now.as_micros(), &d.bytes)
        {
            tracing::warn!("tlog write failed: {e}");
        }
        for decoded in decode_datagram(&d.bytes, &mut self.stats) {
            let from = match &decoded {
                Decoded::Message { from, .. } | Decoded::UnknownCommand { from, .. } => *from,
            };
            if let Some(link) = self.links.get_mut(usize::from(d.link)) {
                link.heard(d.addr, from);
            }
            self.world.handle(LinkId(d.link), decoded, now, out);
        }
        tracing::debug!(stats = ?self.stats, "datagram from {}", d.addr);
    }

    async fn flush(&mut self, out: &mut Vec<Outbound>) {
        for o in out.drain(..) {
            match o.dest {
                Dest::AllLinks => {
                    // Recorded once (as it went out on the first link), sent on every link.
                    for i in 0..self.links.len() {
                        self.send(i, &o.payload, None, i == 0).await;
                    }
                }
                Dest::Link(l) => self.send(usize::from(l.0), &o.payload, None, true).await,
                Dest::Peer(l, id) => self.send(usize::from(l.0), &o.payload, Some(id), true).await,
            }
        }
    }

    async fn send(
        &mut self,
        link: usize,
        payload: &Payload,
        to: Option<crate::protocol::MavId>,
        record: bool,
    ) {
        let (Some(enc), Some(l)) = (self.encoders.get_mut(link), self.links.get_mut(link)) else {
            return;
        };
        let frame = match payload {
            Payload::Msg(m) => enc.encode(m),
            Payload::RawCommandAck { command, result, to } => {
                enc.encode_command_ack(*command, *result, *to)
            }
        };
        if let Some(t) = self.tlog.as_mut().filter(|_| record)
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
