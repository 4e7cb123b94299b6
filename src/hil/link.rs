//! What a transport gives the HIL core, and a blocking loop that serves a [`Rig`] in lockstep
//! over any of them from a plain thread. (From tokio, wrap the transport's socket or file
//! descriptor instead: the framing is the same sans-io code; see docs/hil.md.)

use super::cobs::CobsError;
use super::rig::{Handled, Rig};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// One arrival on a link.
#[derive(Debug, PartialEq, Eq)]
pub enum Incoming<'a> {
    /// A frame's bytes (a UDP datagram, a decoded COBS packet).
    Frame(&'a [u8]),
    /// Bytes that did not make a packet (a COBS error on a serial line).
    Framing(CobsError),
    /// Nothing within the timeout.
    Timeout,
}

/// A frame transport (UDP, serial).
pub trait Link {
    /// Waits up to `timeout` for the next arrival.
    fn recv(&mut self, timeout: Duration) -> std::io::Result<Incoming<'_>>;
    /// The last frame was valid: its sender is the peer the replies go to (UDP).
    fn accept_sender(&mut self);
    /// Sends a frame to the peer (nothing if there is none yet).
    fn send(&mut self, frame: &[u8]) -> std::io::Result<()>;
}

/// Waits until `fd` is readable or `timeout` passes; false on timeout. `ppoll` with a
/// nanosecond timeout: a socket's receive timeout and `poll` round to the kernel's tick or a
/// millisecond, too coarse for a 10 kHz control tick.
pub fn wait_readable(fd: std::os::fd::RawFd, timeout: Duration) -> std::io::Result<bool> {
    let mut p = libc::pollfd {
        fd,
        events: libc::POLLIN,
        revents: 0,
    };
    let ts = libc::timespec {
        tv_sec: timeout.as_secs().min(i32::MAX as u64) as libc::time_t,
        tv_nsec: libc::c_long::from(timeout.subsec_nanos() as i32),
    };
    // SAFETY: one pollfd and one timespec we own; no signal mask.
    let r = unsafe { libc::ppoll(&mut p, 1, &ts, std::ptr::null()) };
    if r < 0 {
        let e = std::io::Error::last_os_error();
        if e.kind() == std::io::ErrorKind::Interrupted {
            return Ok(false);
        }
        return Err(e);
    }
    Ok(r > 0)
}

/// Serves `rig` in lockstep over `link` until `stop` is set: every frame is handed to the rig
/// and its reply sent; the watchdog is polled at least four times per watchdog period.
/// `on_handled` sees every outcome (for logging or diagnostics).
pub fn serve_lockstep(
    link: &mut dyn Link,
    rig: &mut Rig,
    stop: &AtomicBool,
    mut on_handled: impl FnMut(&Handled, &Rig),
) -> std::io::Result<()> {
    let origin = Instant::now();
    let poll = Duration::from_secs_f64((rig.session().config().watchdog / 4.0).max(1e-4));
    while !stop.load(Ordering::Relaxed) {
        let now = origin.elapsed().as_secs_f64();
        let handled = match link.recv(poll)? {
            Incoming::Frame(bytes) => rig.on_frame(bytes, now),
            Incoming::Framing(_) => rig.on_framing_error(),
            Incoming::Timeout => Handled {
                notices: rig.poll(now),
                ..Handled::default()
            },
        };
        if handled.valid {
            link.accept_sender();
        }
        if let Some(reply) = &handled.reply {
            link.send(&reply.encode())?;
        }
        on_handled(&handled, rig);
    }
    Ok(())
}
