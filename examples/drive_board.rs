//! An emulated drive board for a Purdue-scale hummingbird wing (params/hummingbird-dc.yaml),
//! over the HIL link's UDP frames in lockstep (docs/hil.md): what a board's firmware does,
//! against the virtual wing.
//!
//!     target/release/flapwing node --params params/hummingbird-dc.yaml \
//!         --hil udp://127.0.0.1:9870 --lockstep &
//!     cargo run --release --example drive_board -- [--wing 127.0.0.1:9870] [--target-deg 60]
//!
//! Each control tick it sends the H-bridge voltage V = A sin(2π f t) and waits for the tick's
//! sensor frame (sending the frame again if the reply is lost). Each wingbeat it estimates the
//! stroke amplitude from the encoder (half the peak-to-peak of φ over one drive period).
//! Phase 1, `--hold` seconds at 34 Hz: a PI loop on A brings the amplitude to the target.
//! Phase 2, `--sweep` seconds: A held, f swept slowly from `--from` to `--to` Hz. The stroke
//! is heavily damped (the air, and the motor's back-EMF, a viscous damper of η N² k_t² / R), so
//! its angle amplitude per volt only falls with f; its rate amplitude per volt, 2π f times
//! it, peaks where the spring and the inertia put the resonance, whatever the damping (the
//! rotating wing lowers the stroke inertia, so above the still wing's 37.2 Hz). One line per
//! simulated second.

use flapwing::hil::frame::{DriveFrame, FLAG_ENABLE, FLAG_RESTART, SensorFrame};
use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

/// The board's side of the link.
struct Board {
    socket: UdpSocket,
    wing: SocketAddr,
    seq: u32,
    /// Frames sent again because the reply was lost.
    resent: u64,
}

impl Board {
    fn new(wing: SocketAddr) -> std::io::Result<Self> {
        let socket = UdpSocket::bind("127.0.0.1:0")?;
        socket.set_read_timeout(Some(Duration::from_millis(200)))?;
        Ok(Self {
            socket,
            wing,
            seq: 0,
            resent: 0,
        })
    }

    /// Sends tick `tick`'s drive and returns the wing's sensor frame for it.
    fn exchange(&mut self, tick: u64, volts: f64, flags: u32) -> Result<SensorFrame, String> {
        let frame = DriveFrame {
            seq: self.seq,
            tick,
            u0: volts,
            u1: 0.0,
            flags,
        }
        .encode();
        self.seq = self.seq.wrapping_add(1);
        let mut buf = [0u8; 128];
        for attempt in 0..50 {
            if attempt > 0 {
                self.resent += 1;
            }
            self.socket
                .send_to(&frame, self.wing)
                .map_err(|e| format!("send to {}: {e}", self.wing))?;
            // A timeout: the frame or its reply was lost, the same frame again.
            while let Ok(n) = self.socket.recv(&mut buf) {
                let Ok(s) = SensorFrame::decode(&buf[..n]) else {
                    continue;
                };
                if s.tick == tick {
                    return Ok(s);
                }
                if s.status & flapwing::hil::frame::STATUS_WRONG_TICK != 0 {
                    return Err(format!("the wing refused tick {tick}: it is at {}", s.tick));
                }
            }
        }
        Err(format!("no answer from {} for tick {tick}", self.wing))
    }
}

/// The stroke amplitude of each wingbeat, from the encoder.
#[derive(Default)]
struct Amplitude {
    min: f64,
    max: f64,
    start: f64,
    started: bool,
    last: Option<f64>,
}

impl Amplitude {
    /// φ (deg) at time `t` for a drive at `f` Hz; the amplitude when a wingbeat is complete.
    fn push(&mut self, t: f64, phi: f64, f: f64) -> Option<f64> {
        if !self.started {
            (self.min, self.max, self.start, self.started) = (phi, phi, t, true);
            return None;
        }
        self.min = self.min.min(phi);
        self.max = self.max.max(phi);
        if t - self.start < 1.0 / f {
            return None;
        }
        let a = 0.5 * (self.max - self.min);
        (self.min, self.max, self.start) = (phi, phi, t);
        self.last = Some(a);
        Some(a)
    }
}

struct Args {
    wing: SocketAddr,
    rate: f64,
    target_deg: f64,
    hold: f64,
    sweep: f64,
    from: f64,
    to: f64,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        wing: "127.0.0.1:9870".parse().map_err(|e| format!("{e}"))?,
        rate: 1000.0,
        target_deg: 60.0,
        hold: 10.0,
        sweep: 30.0,
        from: 28.0,
        to: 46.0,
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let v = it.next().ok_or(format!("{k} needs a value"))?;
        let num = || v.parse::<f64>().map_err(|e| format!("{k} {v}: {e}"));
        match k.as_str() {
            "--wing" => a.wing = v.parse().map_err(|e| format!("--wing {v}: {e}"))?,
            "--rate" => a.rate = num()?,
            "--target-deg" => a.target_deg = num()?,
            "--hold" => a.hold = num()?,
            "--sweep" => a.sweep = num()?,
            "--from" => a.from = num()?,
            "--to" => a.to = num()?,
            _ => {
                return Err(format!(
                    "unknown {k} (--wing, --rate, --target-deg, --hold, --sweep, --from, --to)"
                ));
            }
        }
    }
    Ok(a)
}

fn run(args: &Args) -> Result<(), String> {
    const F0: f64 = 34.0;
    const MAX_VOLTS: f64 = 18.0;
    let (kp, ki) = (0.05, 0.5);
    let mut board = Board::new(args.wing).map_err(|e| e.to_string())?;
    let wall = Instant::now();
    // Tick 0 restarts the wing: at rest, and the board's count starts here.
    board.exchange(0, 0.0, FLAG_ENABLE | FLAG_RESTART)?;
    let (mut volts, mut integral, mut phase) = (6.0, 0.0, 0.0);
    let mut amp = Amplitude::default();
    let (mut best_f, mut best_gain) = (0.0, 0.0);
    let mut held = f64::NAN;
    let hold_ticks = (args.hold * args.rate) as u64;
    let total = hold_ticks + (args.sweep * args.rate) as u64;
    let mut next_line = 1.0;
    // The line reports the second since the last one: mean lift, rms current (one sample at a
    // whole second sits at the same phase of every wingbeat and says little).
    let (mut lift_sum, mut i2_sum, mut n_line) = (0.0, 0.0, 0u32);
    println!(
        "drive_board: {} lockstep at {} Hz; hold {} deg at {F0} Hz for {} s, then sweep {}..{} Hz over {} s",
        args.wing, args.rate, args.target_deg, args.hold, args.from, args.to, args.sweep
    );
    for tick in 1..=total {
        let t = tick as f64 / args.rate;
        let sweeping = tick > hold_ticks;
        let f = if sweeping {
            let s = (tick - hold_ticks) as f64 / (total - hold_ticks) as f64;
            args.from + s * (args.to - args.from)
        } else {
            F0
        };
        // The phase accumulates, so that a changing frequency does not jump the waveform.
        phase += 2.0 * std::f64::consts::PI * f / args.rate;
        let s = board.exchange(tick, volts * phase.sin(), FLAG_ENABLE)?;
        (lift_sum, i2_sum, n_line) = (
            lift_sum + s.lift,
            i2_sum + s.current * s.current,
            n_line + 1,
        );
        if let Some(a) = amp.push(t, s.phi.to_degrees(), f) {
            if sweeping {
                // Rate amplitude per volt, deg/s/V.
                let gain = 2.0 * std::f64::consts::PI * f * a / volts;
                if gain > best_gain {
                    (best_gain, best_f) = (gain, f);
                }
            } else {
                held = a;
                let error = args.target_deg - a;
                let dt = 1.0 / f;
                integral += error * dt;
                let v = 6.0 + kp * error + ki * integral;
                volts = v.clamp(0.0, MAX_VOLTS);
                if v != volts {
                    integral -= error * dt; // anti-windup at the rail
                }
            }
        }
        if s.time >= next_line - 1e-9 {
            next_line += 1.0;
            let a = amp.last.unwrap_or(f64::NAN);
            let n = f64::from(n_line.max(1));
            println!(
                "t {:5.1} s  {}  f {f:5.2} Hz  drive {volts:6.3} V  amplitude {a:6.2} deg  current rms {:.3} A  mean lift {:+6.2} mN  status {:#x}",
                s.time,
                if sweeping { "sweep" } else { "hold " },
                (i2_sum / n).sqrt(),
                lift_sum / n * 1e3,
                s.status
            );
            (lift_sum, i2_sum, n_line) = (0.0, 0.0, 0);
        }
    }
    let secs = wall.elapsed().as_secs_f64();
    println!(
        "drive_board: held {held:.1} deg at {volts:.3} V; resonance near {best_f:.2} Hz (stroke rate {best_gain:.0} deg/s per V); \
         {total} ticks in {secs:.2} s wall ({:.0} ticks/s, {:.1}x real time), {} frames resent",
        total as f64 / secs,
        total as f64 / secs / args.rate,
        board.resent
    );
    Ok(())
}

fn main() {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("drive_board: {e}");
            std::process::exit(2);
        }
    };
    if let Err(e) = run(&args) {
        eprintln!("drive_board: {e}");
        std::process::exit(1);
    }
}
