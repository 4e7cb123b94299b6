//! The UDP link: one frame per datagram. Binds 127.0.0.1 unless given another address; the
//! replies go to the sender of the last valid drive frame (a frame that fails a check does not
//! redirect them). Thin I/O over `std::net`, non-blocking, waited on with `ppoll`;
//! `into_socket` hands the socket to tokio (`tokio::net::UdpSocket::from_std`) for an async
//! shell around the same core.

use super::link::{Incoming, Link, wait_readable};
use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};
use std::os::fd::AsRawFd;
use std::time::Duration;

/// The default bind address of `--hil udp` (issue 12 §2).
pub const DEFAULT_UDP: &str = "127.0.0.1:9870";

#[derive(Debug)]
pub struct UdpLink {
    socket: UdpSocket,
    /// The sender of the last valid drive frame.
    peer: Option<SocketAddr>,
    /// The sender of the last datagram.
    from: Option<SocketAddr>,
    /// Big enough that an over-long datagram is seen whole, and refused as long.
    buf: Vec<u8>,
}

impl UdpLink {
    /// Binds `addr` (e.g. 127.0.0.1:9870; port 0 picks a free one).
    pub fn bind(addr: SocketAddr) -> std::io::Result<Self> {
        let socket = UdpSocket::bind(addr)?;
        socket.set_nonblocking(true)?;
        Ok(Self {
            socket,
            peer: None,
            from: None,
            buf: vec![0; 2048],
        })
    }

    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Where the replies go.
    pub fn peer(&self) -> Option<SocketAddr> {
        self.peer
    }

    pub fn into_socket(self) -> UdpSocket {
        self.socket
    }
}

impl Link for UdpLink {
    fn recv(&mut self, timeout: Duration) -> std::io::Result<Incoming<'_>> {
        let mut waited = false;
        loop {
            match self.socket.recv_from(&mut self.buf) {
                Ok((n, from)) => {
                    self.from = Some(from);
                    return Ok(Incoming::Frame(&self.buf[..n]));
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => {
                    if waited || !wait_readable(self.socket.as_raw_fd(), timeout)? {
                        return Ok(Incoming::Timeout);
                    }
                    waited = true;
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                // A port the last reply went to is closed (ICMP): not this link's failure.
                Err(e) if e.kind() == ErrorKind::ConnectionRefused => {}
                Err(e) => return Err(e),
            }
        }
    }

    fn accept_sender(&mut self) {
        if self.from.is_some() {
            self.peer = self.from;
        }
    }

    fn send(&mut self, frame: &[u8]) -> std::io::Result<()> {
        if let Some(peer) = self.peer {
            match self.socket.send_to(frame, peer) {
                Ok(_) => {}
                Err(e) if e.kind() == ErrorKind::ConnectionRefused => {}
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }
}
