//! One UDP link: a bound socket, a default remote it always sends to (PX4 SITL's convention,
//! for clients that wait: QGroundControl on 14550, MAVSDK `udpin` on 14540+N), and every address
//! it has heard a valid MAVLink frame from (clients that speak first: MAVSDK `udpout`,
//! MAVProxy). Several ground stations are served at once.
//!
//! Peer rules (docs/protocol.md, "Peers"): each source address is one peer with a stable
//! handle ([`PeerRef`]) the world uses to answer a request at the address it came from. At most
//! [`MAX_PEERS`] peers and [`MAX_IDS_PER_PEER`] MAVLink identities per peer are remembered.
//! When full, a new address evicts the peer heard least recently among those that sent no
//! HEARTBEAT in the last [`HEARTBEAT_FRESH`] (ground stations send one every second), then among
//! the rest; a peer with a transfer in progress is never evicted. Sends never wait: a datagram
//! the socket cannot take at once waits in a bounded [`Outbox`] (telemetry dropped oldest
//! first, replies and HEARTBEAT never dropped to make room).

use crate::protocol::MavId;
use crate::telemetry::outbox::{Class, Outbox, Pushed};
use crate::world::outbound::PeerRef;
use std::collections::VecDeque;
use std::io;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::net::UdpSocket;

/// Most peers remembered per link.
pub const MAX_PEERS: usize = 16;
/// Most MAVLink identities remembered per peer (the oldest is forgotten first).
pub const MAX_IDS_PER_PEER: usize = 8;
/// A HEARTBEAT this recent protects a peer from eviction (before any silent one goes).
pub const HEARTBEAT_FRESH: Duration = Duration::from_secs(3);
/// Telemetry datagrams that wait for the socket at most, per link.
const OUTBOX_TELEMETRY: usize = 256;
/// Datagrams of any class that wait at most, per link.
const OUTBOX_LIMIT: usize = 1024;

/// A remote address and the MAVLink identities heard from it.
#[derive(Debug, Clone)]
struct Peer {
    addr: SocketAddr,
    handle: PeerRef,
    ids: VecDeque<MavId>,
    last_heard_seq: u64,
    last_heartbeat: Option<Instant>,
}

/// A bound UDP link.
#[derive(Debug)]
pub struct UdpLink {
    /// Human name for logs ("GCS", "API").
    pub name: &'static str,
    socket: Arc<UdpSocket>,
    default_remote: SocketAddr,
    peers: Vec<Peer>,
    heard_counter: u64,
    next_handle: u64,
    outbox: Outbox<(SocketAddr, Vec<u8>)>,
    /// Datagrams that failed to send (logged at debug level).
    pub send_errors: u64,
}

impl UdpLink {
    /// Binds `bind` and sends to `default_remote` until others are heard.
    ///
    /// # Errors
    /// The bind error (e.g. `AddrInUse`).
    pub async fn bind(
        name: &'static str,
        bind: SocketAddr,
        default_remote: SocketAddr,
    ) -> io::Result<Self> {
        let socket = Arc::new(UdpSocket::bind(bind).await?);
        Ok(Self {
            name,
            socket,
            default_remote,
            peers: Vec::new(),
            heard_counter: 0,
            next_handle: 0,
            outbox: Outbox::new(OUTBOX_TELEMETRY, OUTBOX_LIMIT),
            send_errors: 0,
        })
    }

    /// The bound address.
    ///
    /// # Errors
    /// If the socket has no local address.
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// The socket, shared with the task that receives on it.
    pub fn socket(&self) -> Arc<UdpSocket> {
        Arc::clone(&self.socket)
    }

    /// Records that `id` was heard from `addr` at `now` (only for frames that decoded;
    /// `heartbeat` for a HEARTBEAT) and returns the address's handle. `pinned` peers are never
    /// evicted; if every remembered peer is pinned the address is not remembered
    /// ([`PeerRef::UNKNOWN`]).
    pub fn heard(
        &mut self,
        addr: SocketAddr,
        id: MavId,
        heartbeat: bool,
        now: Instant,
        pinned: Option<PeerRef>,
    ) -> PeerRef {
        self.heard_counter += 1;
        let seq = self.heard_counter;
        let i = match self.peers.iter().position(|p| p.addr == addr) {
            Some(i) => i,
            None => {
                if self.peers.len() >= MAX_PEERS && !self.evict_one(now, pinned) {
                    return PeerRef::UNKNOWN;
                }
                self.next_handle += 1;
                let handle = PeerRef(self.next_handle);
                let p = Peer {
                    addr,
                    handle,
                    ids: VecDeque::new(),
                    last_heard_seq: seq,
                    last_heartbeat: None,
                };
                self.peers.push(p);
                self.peers.len() - 1
            }
        };
        let p = &mut self.peers[i];
        p.last_heard_seq = seq;
        if heartbeat {
            p.last_heartbeat = Some(now);
        }
        if let Some(k) = p.ids.iter().position(|x| *x == id) {
            p.ids.remove(k);
        } else if p.ids.len() >= MAX_IDS_PER_PEER {
            p.ids.pop_front();
        }
        p.ids.push_back(id);
        p.handle
    }

    /// Forgets one peer: silent ones (no fresh HEARTBEAT) before the others, least recently
    /// heard first, never `pinned`. False if every peer is pinned.
    fn evict_one(&mut self, now: Instant, pinned: Option<PeerRef>) -> bool {
        let fresh = |p: &Peer| {
            p.last_heartbeat.is_some_and(|t| now.saturating_duration_since(t) < HEARTBEAT_FRESH)
        };
        let victim = self
            .peers
            .iter()
            .enumerate()
            .filter(|(_, p)| Some(p.handle) != pinned)
            .min_by_key(|(_, p)| (fresh(p), p.last_heard_seq))
            .map(|(i, _)| i);
        match victim {
            Some(i) => {
                self.peers.swap_remove(i);
                true
            }
            None => false,
        }
    }

    /// Peers remembered.
    pub fn peer_count(&self) -> usize {
        self.peers.len()
    }

    /// Whether `handle` is still remembered.
    pub fn knows(&self, handle: PeerRef) -> bool {
        self.peers.iter().any(|p| p.handle == handle)
    }

    /// Sends to every peer and the default remote.
    pub fn send_all(&mut self, frame: &[u8], class: Class) {
        let mut sent_default = false;
        for i in 0..self.peers.len() {
            let addr = self.peers[i].addr;
            sent_default |= addr == self.default_remote;
            self.send_to(frame, addr, class);
        }
        if !sent_default {
            self.send_to(frame, self.default_remote, class);
        }
    }

    /// Sends to where `id` was last heard; to everyone if it never was.
    pub fn send_to_id(&mut self, frame: &[u8], id: MavId, class: Class) {
        let addr = self
            .peers
            .iter()
            .filter(|p| p.ids.contains(&id))
            .max_by_key(|p| p.last_heard_seq)
            .map(|p| p.addr);
        match addr {
            Some(a) => self.send_to(frame, a, class),
            None => self.send_all(frame, class),
        }
    }

    /// Sends to the address of `handle`; if it was forgotten, to where `id` was last heard.
    pub fn send_to_peer(&mut self, frame: &[u8], handle: PeerRef, id: MavId, class: Class) {
        match self.peers.iter().find(|p| p.handle == handle).map(|p| p.addr) {
            Some(a) => self.send_to(frame, a, class),
            None => self.send_to_id(frame, id, class),
        }
    }

    /// Sends what waits in the outbox, as far as the socket takes it now.
    pub fn drain(&mut self) {
        while let Some((class, (addr, frame))) = self.outbox.pop() {
            match self.socket.try_send_to(&frame, addr) {
                Ok(_) => {}
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    // Put it back in front: the order of replies matters.
                    self.requeue_front(class, addr, frame);
                    return;
                }
                Err(e) => self.failed(addr, &e),
            }
        }
    }

    /// Datagrams waiting for the socket.
    pub fn queued(&self) -> usize {
        self.outbox.len()
    }

    fn requeue_front(&mut self, class: Class, addr: SocketAddr, frame: Vec<u8>) {
        let mut rest = Outbox::new(OUTBOX_TELEMETRY, OUTBOX_LIMIT);
        rest.push(class, (addr, frame));
        while let Some((c, m)) = self.outbox.pop() {
            rest.push(c, m);
        }
        self.outbox = rest;
    }

    fn send_to(&mut self, frame: &[u8], addr: SocketAddr, class: Class) {
        if self.outbox.is_empty() {
            match self.socket.try_send_to(frame, addr) {
                Ok(_) => return,
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {}
                Err(e) => return self.failed(addr, &e),
            }
        }
        if self.outbox.push(class, (addr, frame.to_vec())) == Pushed::Refused {
            self.send_errors += 1;
            tracing::debug!(link = self.name, %addr, "outbox full: datagram dropped");
        }
    }

    fn failed(&mut self, addr: SocketAddr, e: &io::Error) {
        self.send_errors += 1;
        tracing::debug!(link = self.name, %addr, error = %e, "send failed");
    }
}
