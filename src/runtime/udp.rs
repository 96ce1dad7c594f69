//! One UDP link: a bound socket, a default remote it always sends to (PX4 SITL's convention,
//! for clients that wait: QGroundControl on 14550, MAVSDK `udpin` on 14540+N), and every address
//! it has heard a valid MAVLink frame from (clients that speak first: MAVSDK `udpout`,
//! MAVProxy). Several ground stations are served at once.

use crate::protocol::MavId;
use std::io;
use std::net::SocketAddr;
use std::sync::Arc;
use tokio::net::UdpSocket;

/// Most peers remembered per link; the least recently heard is forgotten first.
const MAX_PEERS: usize = 16;

/// A remote address and the MAVLink identities heard from it.
#[derive(Debug, Clone)]
struct Peer {
    addr: SocketAddr,
    ids: Vec<MavId>,
    last_heard_seq: u64,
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

    /// Records that `id` was heard from `addr` (only for frames that decoded).
    pub fn heard(&mut self, addr: SocketAddr, id: MavId) {
        self.heard_counter += 1;
        let seq = self.heard_counter;
        if let Some(p) = self.peers.iter_mut().find(|p| p.addr == addr) {
            p.last_heard_seq = seq;
            if !p.ids.contains(&id) {
                p.ids.push(id);
            }
            return;
        }
        if self.peers.len() >= MAX_PEERS
            && let Some(oldest) =
                self.peers.iter().enumerate().min_by_key(|(_, p)| p.last_heard_seq).map(|(i, _)| i)
        {
            self.peers.swap_remove(oldest);
        }
        self.peers.push(Peer { addr, ids: vec![id], last_heard_seq: seq });
    }

    /// Sends to every peer and the default remote.
    pub async fn send_all(&mut self, frame: &[u8]) {
        let mut sent_default = false;
        for i in 0..self.peers.len() {
            let addr = self.peers[i].addr;
            sent_default |= addr == self.default_remote;
            self.send_to(frame, addr).await;
        }
        if !sent_default {
            self.send_to(frame, self.default_remote).await;
        }
    }

    /// Sends to where `id` was last heard; to everyone if it never was.
    pub async fn send_to_id(&mut self, frame: &[u8], id: MavId) {
        let addr = self
            .peers
            .iter()
            .filter(|p| p.ids.contains(&id))
            .max_by_key(|p| p.last_heard_seq)
            .map(|p| p.addr);
        match addr {
            Some(a) => self.send_to(frame, a).await,
            None => self.send_all(frame).await,
        }
    }

    async fn send_to(&mut self, frame: &[u8], addr: SocketAddr) {
        if let Err(e) = self.socket.send_to(frame, addr).await {
            self.send_errors += 1;
            tracing::debug!(link = self.name, %addr, error = %e, "send failed");
        }
    }
}
