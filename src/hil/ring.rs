//! A link fed from another thread of the same process: the node's ROS link (`--hil ros`),
//! whose `~/drive` subscription runs on the node's tokio tasks while the loop thread takes the
//! frames. A preallocated ring of encoded drive frames; the loop thread parks while it is
//! empty and the feeder wakes it. The replies go out from the publisher (`~/sensors`), so
//! [`Link::send`] has nothing to do here.

use super::frame::DRIVE_FRAME_LEN;
use super::link::{Incoming, Link};
use rtrb::{Consumer, Producer, RingBuffer};
use std::sync::{Arc, OnceLock};
use std::thread::Thread;
use std::time::Duration;

/// Frames that may wait for the loop (a board far ahead of it loses the oldest: counted).
pub const RING_FRAMES: usize = 1024;

/// The loop thread's end.
#[derive(Debug)]
pub struct RingLink {
    rx: Consumer<[u8; DRIVE_FRAME_LEN]>,
    thread: Arc<OnceLock<Thread>>,
    frame: [u8; DRIVE_FRAME_LEN],
}

/// The feeding end (the subscription's task).
#[derive(Debug)]
pub struct RingFeeder {
    tx: Producer<[u8; DRIVE_FRAME_LEN]>,
    thread: Arc<OnceLock<Thread>>,
}

/// A ring link and its feeder.
pub fn ring_link() -> (RingLink, RingFeeder) {
    let (tx, rx) = RingBuffer::new(RING_FRAMES);
    let thread = Arc::new(OnceLock::new());
    (
        RingLink {
            rx,
            thread: thread.clone(),
            frame: [0; DRIVE_FRAME_LEN],
        },
        RingFeeder { tx, thread },
    )
}

impl RingFeeder {
    /// Hands a frame to the loop; false if the ring was full (the frame is lost).
    pub fn feed(&mut self, frame: [u8; DRIVE_FRAME_LEN]) -> bool {
        let ok = self.tx.push(frame).is_ok();
        if let Some(t) = self.thread.get() {
            t.unpark();
        }
        ok
    }
}

impl Link for RingLink {
    fn recv(&mut self, timeout: Duration) -> std::io::Result<Incoming<'_>> {
        self.thread.get_or_init(std::thread::current);
        if self.rx.is_empty() {
            // An unpark between the look and the park makes the park return at once.
            std::thread::park_timeout(timeout);
        }
        match self.rx.pop() {
            Ok(f) => {
                self.frame = f;
                Ok(Incoming::Frame(&self.frame))
            }
            Err(_) => Ok(Incoming::Timeout),
        }
    }

    fn accept_sender(&mut self) {}

    fn send(&mut self, _frame: &[u8]) -> std::io::Result<()> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    #[test]
    fn a_fed_frame_wakes_the_waiting_loop() {
        let (mut link, mut feeder) = ring_link();
        assert_eq!(
            link.recv(Duration::from_millis(1)).unwrap(),
            Incoming::Timeout
        );
        let t = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(50));
            assert!(feeder.feed([7; DRIVE_FRAME_LEN]));
            feeder
        });
        let start = Instant::now();
        let mut got = None;
        // Bounded by the frames' arrival, not timed: a spurious wake-up just loops.
        while start.elapsed() < Duration::from_secs(30) {
            if let Incoming::Frame(f) = link.recv(Duration::from_secs(30)).unwrap() {
                got = Some(f.to_vec());
                break;
            }
        }
        assert_eq!(got, Some(vec![7; DRIVE_FRAME_LEN]));
        t.join().unwrap();
    }
}
