//! The soak's bad-command injector (benches/soak.sh) in Rust: well-formed WingCommands with
//! values the node must refuse (NaN, inf, negative stiffness, out of Table 4.1's box) on
//! `rt/flapwing/command` at HZ, and a count of the rejections seen on `~/command_status`.
//! The Python one (tests/interop/support/soak_clients.py `inject`, `SOAK_INJECTOR=python`)
//! could not hold 1 kHz beside the rest of the soak on a loaded 2-core machine.
//!
//!   cargo run --release --example soak_injector -- SECS HZ [--domain N]
//!
//! Paced by sleeping to absolute deadlines; a slot missed by more than 0.1 s is skipped and
//! counted, never sent in a burst. Prints `PROGRESS ...` every 60 s and, at the end, one line
//! `RESULT {json}` with the keys of the Python injector. Starts DDS: run it inside
//! scripts/netns-run.sh (soak.sh does).

#[path = "support/matched.rs"]
mod support;

use flapwing::msgs::streams::Stream;
use flapwing::msgs::{CommandStatus, Header, RosMessage, Time, WingCommand};
use ros2_client::dds::rustdds::{
    self, CDRDeserializerAdapter, CDRSerializerAdapter, DomainParticipant, QosPolicies, TopicKind,
};
use serde::{Serialize, de::DeserializeOwned};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use support::matched;

/// Slots later than this are skipped, as the Python injector does.
const MAX_LAG: Duration = Duration::from_millis(100);
/// R3 of Table 4.1; each bad command changes one value of it.
const R3: [f64; 4] = [33.92, 1410.0, 8.0, 21.0];

type Reader<M> = rustdds::no_key::DataReader<M, CDRDeserializerAdapter<M>>;
type Writer<M> = rustdds::no_key::DataWriter<M, CDRSerializerAdapter<M>>;

/// The ten bad commands, in the Python injector's order (its `BAD`).
fn bad_commands() -> Vec<WingCommand> {
    let with = |i: usize, v: f64| {
        let mut c = R3;
        c[i] = v;
        WingCommand {
            k_phi: c[0],
            k_theta: c[1],
            k_psi: c[2],
            m_max: c[3],
            ..Default::default()
        }
    };
    vec![
        with(0, f64::NAN),
        with(1, -1.0),
        with(0, 500.0),
        with(2, f64::INFINITY),
        with(2, -8.0),
        with(3, -0.5),
        with(3, 41.0),
        with(1, 60000.0),
        with(0, 10.0),
        with(3, f64::NEG_INFINITY),
    ]
}

struct Args {
    secs: f64,
    hz: f64,
    domain: u16,
}

fn args() -> Result<Args, String> {
    let mut pos = Vec::new();
    let mut domain = std::env::var("ROS_DOMAIN_ID")
        .ok()
        .and_then(|d| d.parse().ok())
        .unwrap_or(0);
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        if a == "--domain" {
            let v = it.next().ok_or("--domain needs a value")?;
            domain = v.parse().map_err(|e| format!("--domain: {e}"))?;
        } else {
            pos.push(a);
        }
    }
    let [secs, hz] = pos.as_slice() else {
        return Err("usage: soak_injector SECS HZ [--domain N]".into());
    };
    let num = |s: &str, what: &str| -> Result<f64, String> {
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
            _ => Err(format!("{what} must be a positive number, got {s:?}")),
        }
    };
    Ok(Args {
        secs: num(secs, "SECS")?,
        hz: num(hz, "HZ")?,
        domain,
    })
}

/// The DDS topic of `s` (rt/flapwing/...) with `M`'s type and the node's QoS for it.
fn topic<M: RosMessage>(
    dp: &DomainParticipant,
    s: Stream,
) -> Result<(rustdds::Topic, QosPolicies), String> {
    let qos: QosPolicies = flapwing::ros::qos::of(s.qos()).into();
    let name = format!("rt{}", s.topic("/flapwing"));
    let ty = flapwing::ros::types::type_name::<M>().dds_msg_type();
    let t = dp
        .create_topic(name.clone(), ty, &qos, TopicKind::NoKey)
        .map_err(|e| format!("topic {name}: {e}"))?;
    Ok((t, qos))
}

fn reader<M: RosMessage + DeserializeOwned + 'static>(
    dp: &DomainParticipant,
    s: Stream,
) -> Result<Reader<M>, String> {
    let (t, qos) = topic::<M>(dp, s)?;
    dp.create_subscriber(&qos)
        .map_err(|e| format!("subscriber: {e}"))?
        .create_datareader_no_key::<M, CDRDeserializerAdapter<M>>(&t, Some(qos))
        .map_err(|e| format!("reader: {e}"))
}

fn writer<M: RosMessage + Serialize>(
    dp: &DomainParticipant,
    s: Stream,
) -> Result<Writer<M>, String> {
    let (t, qos) = topic::<M>(dp, s)?;
    dp.create_publisher(&qos)
        .map_err(|e| format!("publisher: {e}"))?
        .create_datawriter_no_key::<M, CDRSerializerAdapter<M>>(&t, Some(qos))
        .map_err(|e| format!("writer: {e}"))
}

#[derive(Default)]
struct Seen {
    rejected: u64,
    queue_full: u64,
    wrong: u64,
}

impl Seen {
    fn take(&mut self, r: &mut Reader<CommandStatus>) {
        while let Ok(Some(s)) = r.take_next_sample() {
            let st = s.into_value();
            if st.source == "command" && !st.accepted {
                self.rejected += 1;
                if st.reason.contains("queue full") {
                    self.queue_full += 1;
                } else if st.field.is_empty() || st.reason.is_empty() {
                    self.wrong += 1;
                }
            }
        }
    }
}

fn now_stamp() -> Time {
    let ns = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX));
    Time::from_nanos(ns)
}

fn run() -> Result<(), String> {
    let a = args()?;
    let dp = DomainParticipant::new(a.domain).map_err(|e| format!("participant: {e}"))?;
    let mut status = reader::<CommandStatus>(&dp, Stream::CommandStatus)?;
    let cmd = writer::<WingCommand>(&dp, Stream::Command)?;
    matched(&cmd, "the command writer", Duration::from_secs(60))?;
    std::thread::sleep(Duration::from_millis(500));
    Seen::default().take(&mut status); // statuses from before its first command are not its
    let mut seen = Seen::default();
    let mut msgs = bad_commands();
    let (mut n, mut refused, mut skipped, mut slot) = (0u64, 0u64, 0u64, 0u64);
    let period = 1.0 / a.hz;
    let t0 = Instant::now();
    let mut next_report = 60.0;
    loop {
        let now = t0.elapsed().as_secs_f64();
        if now >= a.secs {
            break;
        }
        let target = slot as f64 * period;
        if now < target {
            seen.take(&mut status);
            let wait = target - t0.elapsed().as_secs_f64();
            if wait > 0.0 {
                std::thread::sleep(Duration::from_secs_f64(wait));
            }
            continue;
        }
        if now - target > MAX_LAG.as_secs_f64() {
            let behind = (now * a.hz) as u64 - slot;
            skipped += behind;
            slot += behind;
        }
        slot += 1;
        let i = (n % msgs.len() as u64) as usize;
        msgs[i].header = Header {
            stamp: now_stamp(),
            frame_id: String::new(),
        };
        if cmd.write(msgs[i].clone(), None).is_err() {
            refused += 1; // this side's reliable history is full
        }
        n += 1;
        if now >= next_report {
            println!(
                "PROGRESS sent {} seen rejected {} skipped {skipped}",
                n - refused,
                seen.rejected
            );
            next_report += 60.0;
        }
    }
    let dt = t0.elapsed().as_secs_f64();
    let sent = n - refused;
    let until = Instant::now() + Duration::from_secs(10); // the last answers in flight
    while seen.rejected < sent && Instant::now() < until {
        seen.take(&mut status);
        std::thread::sleep(Duration::from_millis(50));
    }
    println!(
        "RESULT {{\"sent\": {sent}, \"refused\": {refused}, \"skipped\": {skipped}, \"seconds\": {:.3}, \
         \"rate_hz\": {:.1}, \"seen_rejected\": {}, \"seen_queue_full\": {}, \
         \"seen_without_field_or_reason\": {}, \"injector\": \"rust\"}}",
        dt,
        sent as f64 / dt,
        seen.rejected,
        seen.queue_full,
        seen.wrong
    );
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("soak_injector: {e}");
        std::process::exit(2);
    }
}
