//! A hostile client of `flapwing node`: raw RustDDS writers that send to
//! `rt/<ns>/flapwing/command` what a WingCommand reader must refuse, for
//! tests/interop/test_hostile.py. Every malformed payload carries the B3 coefficients where
//! a decoder could find them, so that one taken by mistake shows on the node.
//!
//!   cargo run --release --example hostile_commands -- [--domain N] [--count K] [--topic T]
//!
//! Sends `K` samples of each kind (default 5), waits until they are acknowledged, and prints
//! one line `sent <kind> <n>` per kind, the kind being the node's /diagnostics key that must
//! count it. Starts DDS: run it inside scripts/netns-run.sh.

#[path = "support/matched.rs"]
mod support;

use flapwing::msgs::{self as m, cdr};
use ros2_client::dds::rustdds::{
    self, DomainParticipant, QosPolicies, QosPolicyBuilder, RepresentationIdentifier, TopicKind,
    no_key::{DataWriter, SerializerAdapter},
    policy::{Durability, History, Reliability},
};
use std::marker::PhantomData;
use std::time::Duration;
use support::matched;

/// A serializer adapter that sends the bytes as they are, under representation `R`.
struct Raw<R>(PhantomData<R>);

trait Rep {
    const ID: [u8; 2];
}
/// Plain little-endian CDR.
struct CdrLe;
impl Rep for CdrLe {
    const ID: [u8; 2] = [0x00, 0x01];
}
/// Parameter-list CDR: RustDDS's CDR reader accepts it, a plain type must not.
struct PlCdrLe;
impl Rep for PlCdrLe {
    const ID: [u8; 2] = [0x00, 0x03];
}
/// No representation at all.
struct Bogus;
impl Rep for Bogus {
    const ID: [u8; 2] = [0xab, 0xcd];
}

impl<R: Rep> SerializerAdapter<Vec<u8>> for Raw<R> {
    type Error = std::io::Error;

    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::from_bytes(&R::ID).expect("two bytes")
    }

    fn to_bytes(value: &Vec<u8>) -> Result<rustdds::bytes::Bytes, Self::Error> {
        Ok(rustdds::bytes::Bytes::from(value.clone()))
    }
}

fn qos() -> QosPolicies {
    QosPolicyBuilder::new()
        .reliability(Reliability::Reliable {
            max_blocking_time: rustdds::Duration::from_millis(500),
        })
        .history(History::KeepLast { depth: 100 })
        .durability(Durability::Volatile)
        .build()
}

/// The body of a well-formed B3 WingCommand (little endian, no encapsulation header).
fn b3_body() -> Vec<u8> {
    let c = m::WingCommand {
        k_phi: 120.24,
        k_theta: 1388.6,
        k_psi: 11.31,
        m_max: 21.0,
        ..m::WingCommand::default()
    };
    let data = cdr::encode(&c).expect("encodes");
    cdr::body(&data).expect("body").to_vec()
}

/// A B3 command whose frame_id is 4 bytes that are not UTF-8.
fn not_utf8() -> Vec<u8> {
    let mut b = vec![0u8; 8];
    b.extend_from_slice(&4u32.to_le_bytes());
    b.extend_from_slice(&[0xff, 0xfe, 0xfd, 0x00]);
    b.extend_from_slice(&b3_body()[16..]);
    b
}

/// How long a writer may take to match the node's reader.
const PATIENCE: Duration = Duration::from_secs(30);

struct Args {
    domain: u16,
    count: usize,
    topic: String,
}

fn args() -> Result<Args, String> {
    let mut a = Args {
        domain: std::env::var("ROS_DOMAIN_ID")
            .ok()
            .and_then(|d| d.parse().ok())
            .unwrap_or(0),
        count: 5,
        topic: "rt/flapwing/command".into(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let value = it.next().ok_or(format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--domain" => a.domain = value.parse().map_err(|e| format!("--domain: {e}"))?,
            "--count" => a.count = value.parse().map_err(|e| format!("--count: {e}"))?,
            "--topic" => a.topic = value,
            _ => return Err(format!("unknown argument {flag}")),
        }
    }
    Ok(a)
}

fn run() -> Result<(), String> {
    let a = args()?;
    let err = |what: &'static str| move |e: rustdds::dds::CreateError| format!("{what}: {e}");
    let ours = DomainParticipant::new(a.domain).map_err(err("participant"))?;
    let topic = ours
        .create_topic(
            a.topic.clone(),
            "flapwing_msgs::msg::dds_::WingCommand_".into(),
            &qos(),
            TopicKind::NoKey,
        )
        .map_err(err("topic"))?;
    let publisher = ours.create_publisher(&qos()).map_err(err("publisher"))?;
    let le = publisher
        .create_datawriter_no_key::<Vec<u8>, Raw<CdrLe>>(&topic, None)
        .map_err(err("writer"))?;
    let pl = publisher
        .create_datawriter_no_key::<Vec<u8>, Raw<PlCdrLe>>(&topic, None)
        .map_err(err("writer"))?;
    let bogus = publisher
        .create_datawriter_no_key::<Vec<u8>, Raw<Bogus>>(&topic, None)
        .map_err(err("writer"))?;
    // Another participant: a topic of the same name with another type.
    let foreign = DomainParticipant::new(a.domain).map_err(err("participant"))?;
    let string_topic = foreign
        .create_topic(
            a.topic.clone(),
            "std_msgs::msg::dds_::String_".into(),
            &qos(),
            TopicKind::NoKey,
        )
        .map_err(err("topic"))?;
    let string_writer = foreign
        .create_publisher(&qos())
        .map_err(err("publisher"))?
        .create_datawriter_no_key::<Vec<u8>, Raw<CdrLe>>(&string_topic, None)
        .map_err(err("writer"))?;
    matched(&le, "WingCommand writer", PATIENCE)?;
    matched(&pl, "WingCommand writer (PL_CDR)", PATIENCE)?;
    matched(&bogus, "WingCommand writer (bogus encapsulation)", PATIENCE)?;
    matched(&string_writer, "std_msgs/String writer", PATIENCE)?;

    let good = b3_body();
    let mut huge = good.clone();
    huge.resize(1 << 20, 0);
    let mut trailing = good.clone();
    trailing.extend_from_slice(&[0x55; 8]);
    type LeWriter = DataWriter<Vec<u8>, Raw<CdrLe>>;
    let sends: [(&str, &LeWriter, Vec<u8>); 5] = [
        ("undecodable", &le, not_utf8()),
        ("truncated", &le, good[..good.len() - 4].to_vec()),
        ("oversized", &le, huge),
        ("trailing_bytes", &le, trailing),
        // Bytes that decode as B3: only the writer's type refuses them.
        ("wrong_type", &string_writer, good.clone()),
    ];
    let write_err = |e: rustdds::dds::WriteError<Vec<u8>>| format!("write: {e}");
    for (kind, w, bytes) in &sends {
        for _ in 0..a.count {
            w.write(bytes.clone(), None).map_err(write_err)?;
        }
        println!("sent {kind} {}", a.count);
    }
    for _ in 0..a.count {
        pl.write(good.clone(), None).map_err(write_err)?;
        bogus.write(good.clone(), None).map_err(write_err)?;
    }
    println!("sent bad_encapsulation {}", 2 * a.count);
    let acked = |ok: Result<bool, rustdds::dds::WriteError<()>>| ok.unwrap_or(false);
    let wait = Duration::from_secs(20);
    let all = acked(le.wait_for_acknowledgments(wait))
        && acked(pl.wait_for_acknowledgments(wait))
        && acked(bogus.wait_for_acknowledgments(wait))
        && acked(string_writer.wait_for_acknowledgments(wait));
    if !all {
        return Err("not every sample was acknowledged in 20 s".into());
    }
    println!("acknowledged");
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("hostile_commands: {e}");
        std::process::exit(1);
    }
}
