//! The serial link: the same frames COBS-framed with a zero delimiter over a tty (a board's USB
//! CDC port), raw mode at the given baud rate. Thin I/O over termios (`libc`); the file
//! descriptor is non-blocking, so tokio can watch it (`tokio::io::unix::AsyncFd`) and feed the
//! same [`cobs::Decoder`]. Unix only.

use super::cobs;
use super::link::{Incoming, Link, wait_readable};
use std::ffi::CString;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};
use std::path::Path;
use std::time::{Duration, Instant};

/// The default baud rate of `--hil serial` (issue 12 §2).
pub const DEFAULT_BAUD: u32 = 921_600;

#[derive(Debug)]
pub struct SerialLink {
    fd: OwnedFd,
    decoder: cobs::Decoder,
    rx: [u8; 256],
    rx_len: usize,
    rx_pos: usize,
    /// The last packet, decoded (borrowed by [`Incoming::Frame`]).
    packet: [u8; cobs::MAX_ENCODED],
    tx: [u8; cobs::MAX_ENCODED + 2],
}

fn os_error() -> std::io::Error {
    std::io::Error::last_os_error()
}

/// The termios speed of a standard baud rate (9600 ... 4000000), or why not.
pub fn speed(baud: u32) -> std::io::Result<libc::speed_t> {
    Ok(match baud {
        9600 => libc::B9600,
        19200 => libc::B19200,
        38400 => libc::B38400,
        57600 => libc::B57600,
        115_200 => libc::B115200,
        230_400 => libc::B230400,
        460_800 => libc::B460800,
        500_000 => libc::B500000,
        921_600 => libc::B921600,
        1_000_000 => libc::B1000000,
        1_500_000 => libc::B1500000,
        2_000_000 => libc::B2000000,
        3_000_000 => libc::B3000000,
        4_000_000 => libc::B4000000,
        _ => {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("baud rate {baud} is not one of the standard rates (9600 ... 4000000)"),
            ));
        }
    })
}

/// Puts `fd` in raw mode (8N1, no flow control, no echo) at `baud`.
pub fn make_raw(fd: RawFd, baud: u32) -> std::io::Result<()> {
    let s = speed(baud)?;
    // SAFETY: tcgetattr/tcsetattr write into and read from a termios we own; fd is open.
    unsafe {
        let mut t: libc::termios = std::mem::zeroed();
        if libc::tcgetattr(fd, &mut t) != 0 {
            return Err(os_error());
        }
        libc::cfmakeraw(&mut t);
        t.c_cflag |= libc::CLOCAL | libc::CREAD;
        t.c_cflag &= !libc::CRTSCTS;
        t.c_cc[libc::VMIN] = 0;
        t.c_cc[libc::VTIME] = 0;
        if libc::cfsetispeed(&mut t, s) != 0 || libc::cfsetospeed(&mut t, s) != 0 {
            return Err(os_error());
        }
        if libc::tcsetattr(fd, libc::TCSANOW, &t) != 0 {
            return Err(os_error());
        }
    }
    Ok(())
}

impl SerialLink {
    /// Opens the tty at `path` (e.g. /dev/ttyACM0) in raw mode at `baud`.
    pub fn open(path: &Path, baud: u32) -> std::io::Result<Self> {
        let c = CString::new(path.as_os_str().as_encoded_bytes()).map_err(|_| {
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "a NUL in the tty path")
        })?;
        // SAFETY: a valid C string; the returned descriptor is owned below.
        let fd = unsafe {
            libc::open(
                c.as_ptr(),
                libc::O_RDWR | libc::O_NOCTTY | libc::O_NONBLOCK | libc::O_CLOEXEC,
            )
        };
        if fd < 0 {
            return Err(os_error());
        }
        // SAFETY: fd was just opened and is owned by nothing else.
        let fd = unsafe { OwnedFd::from_raw_fd(fd) };
        make_raw(fd.as_raw_fd(), baud)?;
        Ok(Self::from_fd(fd))
    }

    /// A link over an already configured, non-blocking descriptor.
    pub fn from_fd(fd: OwnedFd) -> Self {
        Self {
            fd,
            decoder: cobs::Decoder::default(),
            rx: [0; 256],
            rx_len: 0,
            rx_pos: 0,
            packet: [0; cobs::MAX_ENCODED],
            tx: [0; cobs::MAX_ENCODED + 2],
        }
    }

    /// Reads what is there into the receive buffer; false if nothing was.
    fn fill(&mut self) -> std::io::Result<bool> {
        // SAFETY: reads at most rx.len() bytes into our buffer.
        let n = unsafe {
            libc::read(
                self.fd.as_raw_fd(),
                self.rx.as_mut_ptr().cast(),
                self.rx.len(),
            )
        };
        if n < 0 {
            let e = os_error();
            return match e.kind() {
                std::io::ErrorKind::WouldBlock | std::io::ErrorKind::Interrupted => Ok(false),
                _ => Err(e),
            };
        }
        self.rx_len = n as usize;
        self.rx_pos = 0;
        Ok(n > 0)
    }
}

impl AsRawFd for SerialLink {
    fn as_raw_fd(&self) -> RawFd {
        self.fd.as_raw_fd()
    }
}

impl Link for SerialLink {
    fn recv(&mut self, timeout: Duration) -> std::io::Result<Incoming<'_>> {
        let deadline = Instant::now() + timeout;
        loop {
            while self.rx_pos < self.rx_len {
                let b = self.rx[self.rx_pos];
                self.rx_pos += 1;
                match self.decoder.push(b) {
                    None => {}
                    Some(Ok(p)) => {
                        let n = p.len();
                        self.packet[..n].copy_from_slice(p);
                        return Ok(Incoming::Frame(&self.packet[..n]));
                    }
                    Some(Err(e)) => return Ok(Incoming::Framing(e)),
                }
            }
            if !self.fill()? {
                let left = deadline.saturating_duration_since(Instant::now());
                if left.is_zero() || !wait_readable(self.fd.as_raw_fd(), left)? {
                    return Ok(Incoming::Timeout);
                }
            }
        }
    }

    fn accept_sender(&mut self) {}

    fn send(&mut self, frame: &[u8]) -> std::io::Result<()> {
        let n = cobs::encode(frame, &mut self.tx);
        let tx = self.tx;
        self.write_all(&tx[..n])
    }
}

impl SerialLink {
    /// Writes raw bytes to the line (the frames go through [`Link::send`]; this is for an
    /// emulated board or a test that puts noise on the line).
    pub fn write_all(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        let mut sent = 0;
        while sent < bytes.len() {
            // SAFETY: writes from the caller's buffer, within its length.
            let w = unsafe {
                libc::write(
                    self.fd.as_raw_fd(),
                    bytes[sent..].as_ptr().cast(),
                    bytes.len() - sent,
                )
            };
            if w < 0 {
                let e = os_error();
                match e.kind() {
                    std::io::ErrorKind::WouldBlock => {
                        let mut p = libc::pollfd {
                            fd: self.fd.as_raw_fd(),
                            events: libc::POLLOUT,
                            revents: 0,
                        };
                        // SAFETY: one pollfd we own.
                        unsafe { libc::poll(&mut p, 1, 100) };
                    }
                    std::io::ErrorKind::Interrupted => {}
                    _ => return Err(e),
                }
            } else {
                sent += w as usize;
            }
        }
        Ok(())
    }
}

/// A pseudo-terminal pair (tests, benchmarks, an emulated board), both ends raw; the
/// controller end non-blocking. Keep `device` open until the link has opened `path`.
#[derive(Debug)]
pub struct Pty {
    pub controller: OwnedFd,
    pub device: OwnedFd,
    pub path: std::path::PathBuf,
}

pub fn open_pty() -> std::io::Result<Pty> {
    let (mut m, mut s) = (0, 0);
    let mut name = [0 as libc::c_char; 128];
    // SAFETY: openpty writes two descriptors and a NUL-terminated name into our buffers.
    let r = unsafe {
        libc::openpty(
            &mut m,
            &mut s,
            name.as_mut_ptr(),
            std::ptr::null(),
            std::ptr::null(),
        )
    };
    if r != 0 {
        return Err(os_error());
    }
    // SAFETY: both descriptors were just opened; we own them.
    let (m, s) = unsafe { (OwnedFd::from_raw_fd(m), OwnedFd::from_raw_fd(s)) };
    make_raw(s.as_raw_fd(), DEFAULT_BAUD)?;
    make_raw(m.as_raw_fd(), DEFAULT_BAUD)?;
    // SAFETY: fcntl on our own descriptor.
    unsafe {
        let flags = libc::fcntl(m.as_raw_fd(), libc::F_GETFL);
        if flags < 0 || libc::fcntl(m.as_raw_fd(), libc::F_SETFL, flags | libc::O_NONBLOCK) < 0 {
            return Err(os_error());
        }
    }
    // SAFETY: openpty NUL-terminates the name.
    let path = unsafe { std::ffi::CStr::from_ptr(name.as_ptr()) }
        .to_string_lossy()
        .into_owned();
    Ok(Pty {
        controller: m,
        device: s,
        path: path.into(),
    })
}
