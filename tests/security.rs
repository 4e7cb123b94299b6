//! DDS Security end to end (`--features security`): the node with the `/flapwing` enclave of a
//! keystore from scripts/make-keystore.sh, and RustDDS participants with other credentials.
//!
//! The tests that start DDS are `#[ignore]`d in a plain `cargo test`: scripts/test-security.sh
//! runs them with `--ignored` inside the private network namespace (scripts/netns-run.sh). Each
//! uses its own domain. Every "nothing arrives" check runs beside a control client with valid
//! credentials that must receive within the same window, so a slow machine cannot pass it
//! vacuously.
#![cfg(feature = "security")]

mod common;

use flapwing::msgs::streams::Stream;
use flapwing::msgs::{CommandStatus, RosMessage, WingCommand, WingState};
use ros2_client::dds::rustdds::{
    self, CDRDeserializerAdapter, CDRSerializerAdapter, DomainParticipant,
    DomainParticipantBuilder, DomainParticipantSecurityConfigFiles, QosPolicies, TopicKind,
};
use serde::{Serialize, de::DeserializeOwned};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Liveness bound only (never a speed requirement): discovery plus authentication on a
/// loaded machine.
const PATIENCE: Duration = Duration::from_secs(90);
/// R3 of Table 4.1, as tests/interop sends it.
const R3: [f64; 4] = [33.92, 1410.0, 8.0, 21.0];

/// This test binary's files (keystores, node logs): one directory under target/, emptied when
/// the binary starts and left for reading afterwards (the logs explain a failure).
fn files(name: &str) -> PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("security");
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("test files directory");
        d
    })
    .join(name)
}

/// The keystores, made once: `main` (the node's) and `rogue` (another CA, same layout).
fn keystore(which: &str) -> PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    let dir = DIR.get_or_init(|| {
        let d = files("keystores");
        for ks in ["main", "rogue"] {
            let st = Command::new("scripts/make-keystore.sh")
                .arg(d.join(ks))
                .current_dir(env!("CARGO_MANIFEST_DIR"))
                .status()
                .expect("run scripts/make-keystore.sh");
            assert!(st.success(), "make-keystore.sh {ks}: {st}");
        }
        d
    });
    dir.join(which)
}

fn enclave(ks: &str, name: &str) -> PathBuf {
    keystore(ks).join("enclaves").join(name)
}

/// A running child process (the node, a client), killed when dropped.
struct Running(Child);

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts the node on `domain` with the `/flapwing` enclave; returns once it is publishing.
fn start_node(domain: u16, tag: &str) -> Running {
    start_secure_node(domain, tag, |cmd| {
        cmd.arg("--enclave")
            .arg(enclave("main", "flapwing"))
            .env_remove("ROS_SECURITY_ENABLE");
    })
}

/// Starts `flapwing node` on `domain`, with the security options or variables `secure` adds;
/// returns once it says it publishes securely.
fn start_secure_node(domain: u16, tag: &str, secure: impl FnOnce(&mut Command)) -> Running {
    let log = files(&format!("node-{tag}.log"));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_flapwing"));
    cmd.args(["node", "--publish-rate", "50", "--duration", "300"])
        .env("ROS_DOMAIN_ID", domain.to_string());
    secure(&mut cmd);
    let mut child = cmd
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(std::fs::File::create(&log).expect("node log"))
        .spawn()
        .expect("start flapwing node");
    let stdout = child.stdout.take().expect("stdout");
    let node = Running(child);
    let mut lines = BufReader::new(stdout).lines();
    match lines.next() {
        Some(Ok(l)) if l.contains("(DDS Security, enclave") => {}
        other => panic!(
            "node did not start securely: {other:?}; log: {}",
            std::fs::read_to_string(&log).unwrap_or_default()
        ),
    }
    // Keep draining stdout so that the node never blocks on a full pipe.
    std::thread::spawn(move || for _ in lines {});
    node
}

/// A participant on `domain`: secure with the enclave `dir`, plain without.
fn participant(domain: u16, dir: Option<&Path>) -> rustdds::dds::CreateResult<DomainParticipant> {
    let b = DomainParticipantBuilder::new(domain);
    match dir {
        Some(d) => b
            .builtin_security(
                DomainParticipantSecurityConfigFiles::with_ros_default_names(d, String::new()),
            )
            .build(),
        None => b.build(),
    }
}

/// The DDS topic of `s` (rt/flapwing/...) with `M`'s type and `s`'s QoS.
fn topic<M: RosMessage>(dp: &DomainParticipant, s: Stream) -> (rustdds::Topic, QosPolicies) {
    let qos: QosPolicies = flapwing::ros::qos::of(s.qos()).into();
    let name = format!("rt{}", s.topic("/flapwing"));
    let ty = flapwing::ros::types::type_name::<M>().dds_msg_type();
    let t = dp
        .create_topic(name, ty, &qos, TopicKind::NoKey)
        .expect("topic");
    (t, qos)
}

type Reader<M> = rustdds::no_key::DataReader<M, CDRDeserializerAdapter<M>>;
type Writer<M> = rustdds::no_key::DataWriter<M, CDRSerializerAdapter<M>>;

fn reader<M: RosMessage + DeserializeOwned + 'static>(
    dp: &DomainParticipant,
    s: Stream,
) -> Reader<M> {
    let (t, qos) = topic::<M>(dp, s);
    dp.create_subscriber(&qos)
        .expect("subscriber")
        .create_datareader_no_key::<M, CDRDeserializerAdapter<M>>(&t, Some(qos))
        .expect("reader")
}

fn writer<M: RosMessage + Serialize>(
    dp: &DomainParticipant,
    s: Stream,
) -> rustdds::dds::CreateResult<Writer<M>> {
    let (t, qos) = topic::<M>(dp, s);
    dp.create_publisher(&qos)
        .expect("publisher")
        .create_datawriter_no_key::<M, CDRSerializerAdapter<M>>(&t, Some(qos))
}

/// Every sample waiting in `r`.
fn drain<M: DeserializeOwned + 'static>(r: &mut Reader<M>) -> Vec<M> {
    let mut out = Vec::new();
    while let Ok(Some(s)) = r.take_next_sample() {
        out.push(s.into_value());
    }
    out
}

fn command(c: [f64; 4]) -> WingCommand {
    WingCommand {
        k_phi: c[0],
        k_theta: c[1],
        k_psi: c[2],
        m_max: c[3],
        ..Default::default()
    }
}

/// Polls `until` every 20 ms up to [`PATIENCE`]; true once it held.
fn within(mut until: impl FnMut() -> bool) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < PATIENCE {
        if until() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

/// A `/tuner` client: reads the state, sends `c` until its status arrives, then once more,
/// and returns that second status. Prints the time to the first state (discovery and
/// authentication) and the second command's round trip: figures, not checks.
fn tuner_commands(domain: u16, c: [f64; 4]) -> CommandStatus {
    let t0 = Instant::now();
    let dp = participant(domain, Some(&enclave("main", "tuner"))).expect("tuner participant");
    let mut state = reader::<WingState>(&dp, Stream::State);
    let mut status = reader::<CommandStatus>(&dp, Stream::CommandStatus);
    let cmd = writer::<WingCommand>(&dp, Stream::Command).expect("tuner may write ~/command");
    assert!(
        within(|| !drain(&mut state).is_empty()),
        "the tuner read no state"
    );
    let first_state = t0.elapsed();
    let mut last_sent = Instant::now() - Duration::from_secs(1);
    let mut answer = None;
    let got = within(|| {
        // The command topic is volatile: resend until the node's reader has matched.
        if last_sent.elapsed() > Duration::from_millis(500) {
            cmd.write(command(c), None).expect("write command");
            last_sent = Instant::now();
        }
        answer = drain(&mut status)
            .into_iter()
            .find(|s| s.source == "command");
        answer.is_some()
    });
    assert!(got, "no command_status for the tuner's command");
    // Statuses of the resends still on their way are not the second command's.
    std::thread::sleep(Duration::from_millis(500));
    drain(&mut status);
    let t1 = Instant::now();
    cmd.write(command(c), None).expect("write command");
    let mut second = None;
    assert!(
        within(|| {
            second = drain(&mut status)
                .into_iter()
                .find(|s| s.source == "command");
            second.is_some()
        }),
        "no status for the second command"
    );
    eprintln!(
        "[secure] first state {:.2} s after the participant, command -> status {:.2} ms",
        first_state.as_secs_f64(),
        t1.elapsed().as_secs_f64() * 1e3
    );
    second.expect("status")
}

#[test]
#[ignore = "starts DDS: scripts/test-security.sh runs it in the private netns"]
fn tuner_commands_the_node_and_gets_its_status() {
    let _node = start_node(71, "tuner");
    let st = tuner_commands(71, R3);
    assert!(st.accepted, "{st:?}");
    let k = &st.coefficients;
    assert_eq!([k.k_phi, k.k_theta, k.k_psi, k.m_max], R3, "{st:?}");
}

#[test]
#[ignore = "starts DDS: scripts/test-security.sh runs it in the private netns"]
fn observer_reads_the_state_but_cannot_command() {
    let _node = start_node(72, "observer");
    let dp = participant(72, Some(&enclave("main", "observer"))).expect("observer participant");
    let mut state = reader::<WingState>(&dp, Stream::State);
    let mut status = reader::<CommandStatus>(&dp, Stream::CommandStatus);
    assert!(
        within(|| !drain(&mut state).is_empty()),
        "the observer read no state"
    );
    // Its permissions grant no ~/command: RustDDS refuses the writer (DDS Security §8.4.2.9.5
    // check_create_datawriter), so nothing is ever sent.
    let w = writer::<WingCommand>(&dp, Stream::Command);
    assert!(w.is_err(), "the observer got a ~/command writer");
    // But it may log to /rosout, as every ROS node does (rcl will not create a node that
    // cannot). Only the permission is checked: nothing is written.
    let qos: QosPolicies = flapwing::ros::qos::of(flapwing::msgs::streams::TF).into();
    let rosout = dp
        .create_topic(
            "rt/rosout".into(),
            "rcl_interfaces::msg::dds_::Log_".into(),
            &qos,
            TopicKind::NoKey,
        )
        .expect("rosout topic");
    let log = dp
        .create_publisher(&qos)
        .expect("publisher")
        .create_datawriter_no_key::<WingCommand, CDRSerializerAdapter<WingCommand>>(&rosout, None);
    assert!(log.is_ok(), "the observer may not write /rosout");
    // The node answers a tuner's command, and the observer sees that status and no other.
    let st = tuner_commands(72, R3);
    assert!(st.accepted, "{st:?}");
    std::thread::sleep(Duration::from_secs(1));
    let seen: Vec<_> = drain(&mut status)
        .into_iter()
        .filter(|s| s.source == "command")
        .collect();
    assert!(!seen.is_empty(), "the observer read no command_status");
    assert!(
        seen.iter().all(|s| s.coefficients.k_psi == R3[2]),
        "{seen:?}"
    );
}

/// Topic names of the remote endpoints (not `dp`'s own) on the node's topics
/// (rt/flapwing/..., rq/flapwing/..., rr/flapwing/...) that `dp` discovered.
fn flapwing_endpoints(dp: &DomainParticipant) -> Vec<String> {
    use rustdds::RTPSEntity;
    let own = dp.guid().prefix;
    let w = dp
        .discovered_writers()
        .into_iter()
        .filter(|w| w.writer_proxy.remote_writer_guid.prefix != own)
        .map(|w| w.publication_topic_data.topic_name);
    let r = dp
        .discovered_readers()
        .into_iter()
        .filter(|r| r.reader_proxy.remote_reader_guid.prefix != own)
        .map(|r| r.subscription_topic_data.topic_name().clone());
    w.chain(r).filter(|t| t.contains("flapwing")).collect()
}

/// `intruder` and a valid `/tuner` watch the state together: the tuner gets samples and the
/// node's endpoints, the intruder neither; then the intruder's command (k_psi 9) is not applied.
fn intruder_gets_nothing(domain: u16, intruder: DomainParticipant) {
    let mut seen = reader::<WingState>(&intruder, Stream::State);
    let cmd = writer::<WingCommand>(&intruder, Stream::Command).expect("intruder writer");
    let control = participant(domain, Some(&enclave("main", "tuner"))).expect("tuner");
    let mut control_state = reader::<WingState>(&control, Stream::State);
    let mut status = reader::<CommandStatus>(&control, Stream::CommandStatus);
    let mut control_samples = 0;
    let mut intruder_samples = 0;
    let forged = [R3[0], R3[1], 9.0, R3[3]];
    assert!(
        within(|| {
            control_samples += drain(&mut control_state).len();
            intruder_samples += drain(&mut seen).len();
            let _ = cmd.write(command(forged), None);
            control_samples >= 100
        }),
        "the control tuner read no state"
    );
    assert_eq!(intruder_samples, 0, "the intruder read the state");
    assert!(!flapwing_endpoints(&control).is_empty());
    let found = flapwing_endpoints(&intruder);
    assert!(found.is_empty(), "the intruder discovered {found:?}");
    // The node answered nothing of the intruder's: a status for k_psi 9 would say it applied.
    let statuses = drain(&mut status);
    assert!(
        statuses.iter().all(|s| s.coefficients.k_psi != 9.0),
        "{statuses:?}"
    );
    // And it still answers a tuner.
    assert!(tuner_commands(domain, R3).accepted);
}

#[test]
#[ignore = "starts DDS: scripts/test-security.sh runs it in the private netns"]
fn a_participant_without_credentials_discovers_nothing() {
    let _node = start_node(73, "plain");
    intruder_gets_nothing(73, participant(73, None).expect("plain participant"));
}

#[test]
#[ignore = "starts DDS: scripts/test-security.sh runs it in the private netns"]
fn a_certificate_of_another_ca_is_refused() {
    let _node = start_node(74, "rogue");
    let rogue = participant(74, Some(&enclave("rogue", "tuner"))).expect("rogue participant");
    intruder_gets_nothing(74, rogue);
}

#[test]
#[ignore = "creates a secure participant: scripts/test-security.sh runs it in the private netns"]
fn the_node_refuses_permissions_signed_by_another_ca() {
    // Every file well formed, but permissions.p7s signed by the rogue permissions CA.
    let dir = files("mixed-enclave");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (f, _) in flapwing::ros::security::ENCLAVE_FILES {
        let from = if f == "permissions.p7s" {
            "rogue"
        } else {
            "main"
        };
        std::fs::copy(enclave(from, "flapwing").join(f), dir.join(f)).unwrap();
    }
    let out = Command::new(env!("CARGO_BIN_EXE_flapwing"))
        .args(["node", "--duration", "5", "--enclave"])
        .arg(&dir)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run node");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("DDS Security refused the enclave"), "{err}");
    assert!(err.contains("permissions"), "{err}");
}

#[test]
fn enforce_names_the_missing_file_and_starts_nothing() {
    // No DDS here: the files are checked before any participant exists.
    let ks = keystore("main");
    let dir = files("incomplete-enclave");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for f in [
        "identity_ca.cert.pem",
        "cert.pem",
        "key.pem",
        "permissions_ca.cert.pem",
    ] {
        std::fs::copy(ks.join("enclaves/flapwing").join(f), dir.join(f)).unwrap();
    }
    let out = common::flapwing(&[
        "node",
        "--duration",
        "1",
        "--enclave",
        dir.to_str().unwrap(),
    ]);
    common::assert_rejected(&out, &["governance.p7s", "missing"]);

    let ks_s = ks.to_str().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_flapwing"))
        .args(["node", "--duration", "1"])
        .env("ROS_SECURITY_ENABLE", "true")
        .env("ROS_SECURITY_STRATEGY", "Enforce")
        .env("ROS_SECURITY_KEYSTORE", ks_s)
        .env("ROS_SECURITY_ENCLAVE_OVERRIDE", "/nobody")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run node");
    common::assert_rejected(&out, &["enclave `/nobody`", "enclaves/nobody"]);
}

/// The Fast DDS client (tests/security/fastdds_client.cpp), built by
/// scripts/build-fastdds-client.sh (a no-op once built; scripts/test-security.sh runs it
/// outside the namespace, where apt can reach Debian).
fn fastdds_client() -> PathBuf {
    let out = Command::new("scripts/build-fastdds-client.sh")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run scripts/build-fastdds-client.sh");
    assert!(
        out.status.success(),
        "scripts/build-fastdds-client.sh: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let path = String::from_utf8_lossy(&out.stdout).trim().to_string();
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// The lines of the client's stdout that start with `word`, as key=value maps.
fn events<'a>(stdout: &'a str, word: &str) -> Vec<std::collections::HashMap<&'a str, &'a str>> {
    stdout
        .lines()
        .filter_map(|l| l.strip_prefix(word)?.strip_prefix(' '))
        .map(|rest| {
            rest.split(' ')
                .filter_map(|kv| kv.split_once('='))
                .collect()
        })
        .collect()
}

fn num(e: &std::collections::HashMap<&str, &str>, key: &str) -> f64 {
    e.get(key)
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no number `{key}` in {e:?}"))
}

/// The k_psi the Fast DDS client sends (R3 but for it), found again in the node's status.
const FASTDDS_K_PSI: f64 = 8.25;

#[test]
#[ignore = "starts DDS: scripts/test-security.sh runs it in the private netns"]
fn a_fast_dds_tuner_commands_the_node_and_a_plain_one_sees_nothing() {
    let client = fastdds_client();
    let _node = start_node(75, "fastdds");
    // The plain Fast DDS participant runs the whole time the secure one works, and 5 s more;
    // it never times out by itself.
    let plain_out = files("fastdds-plain.out");
    let plain = Running(
        Command::new(&client)
            .args(["--domain", "75", "--timeout", "600"])
            .stdout(std::fs::File::create(&plain_out).expect("plain client out"))
            .stderr(Stdio::null())
            .spawn()
            .expect("start the plain Fast DDS client"),
    );
    let out = Command::new(&client)
        .args(["--domain", "75", "--timeout", "90", "--commands", "3"])
        .args(["--k-psi", &FASTDDS_K_PSI.to_string()])
        .arg("--enclave")
        .arg(enclave("main", "tuner"))
        .output()
        .expect("run the Fast DDS client");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{}\nstdout:\n{stdout}\nstderr:\n{stderr}",
        out.status
    );
    eprintln!("{stdout}");

    // Ten state samples, decoded by the client: finite angles within a half turn, the phase
    // in [0, 1), steps increasing and wingbeats never going back.
    let states = events(&stdout, "state");
    assert!(states.len() >= 10, "{stdout}");
    for s in &states {
        for k in ["stroke", "deviation", "rotation"] {
            let v = num(s, k);
            assert!(
                v.is_finite() && v.abs() < std::f64::consts::PI,
                "{k} {v}: {s:?}"
            );
        }
        assert!(num(s, "stroke_rate").is_finite(), "{s:?}");
        let tau = num(s, "stroke_cycle");
        assert!((0.0..1.0).contains(&tau), "{s:?}");
    }
    for w in states.windows(2) {
        assert!(num(&w[1], "step") > num(&w[0], "step"), "{w:?}");
        assert!(num(&w[1], "wingbeat") >= num(&w[0], "wingbeat"), "{w:?}");
    }
    // Three commands, each accepted with exactly the coefficients sent.
    let statuses = events(&stdout, "status");
    assert_eq!(statuses.len(), 3, "{stdout}");
    for (i, s) in statuses.iter().enumerate() {
        assert_eq!(s.get("accepted"), Some(&"1"), "{s:?}");
        let sent = [R3[0], R3[1], FASTDDS_K_PSI + i as f64 * 1e-3, R3[3]];
        let got = ["k_phi", "k_theta", "k_psi", "m_max"].map(|k| num(s, k));
        assert_eq!(got, sent, "{s:?}");
    }
    // The node's /diagnostics reported the last one in force.
    let diag = events(&stdout, "diagnostics");
    assert_eq!(diag.len(), 1, "{stdout}");
    assert_eq!(num(&diag[0], "k_psi"), FASTDDS_K_PSI + 2e-3);

    // The node's own status history, read by a RustDDS /tuner, holds the Fast DDS commands.
    let dp = participant(75, Some(&enclave("main", "tuner"))).expect("tuner participant");
    let mut history = reader::<CommandStatus>(&dp, Stream::CommandStatus);
    let mut seen = Vec::new();
    assert!(
        within(|| {
            seen.extend(drain(&mut history));
            seen.iter()
                .any(|s| s.source == "command" && s.coefficients.k_psi == FASTDDS_K_PSI + 2e-3)
        }),
        "the node's command_status history lacks the Fast DDS command: {seen:?}"
    );

    // Meanwhile the plain participant discovered nothing it could read.
    std::thread::sleep(Duration::from_secs(5));
    drop(plain);
    let plain_stdout = std::fs::read_to_string(&plain_out).expect("plain client out");
    assert!(
        plain_stdout.contains("participant secure=0"),
        "{plain_stdout}"
    );
    assert!(!plain_stdout.contains("first_state"), "{plain_stdout}");
}

/// The keystore sros2 wrote (tests/data/sros2-keystore/README.md), for domain 76.
fn sros2_keystore() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/sros2-keystore")
}

/// Relative paths of the files and symlinks under `dir`, each with "l" (a link) or "f".
fn tree(dir: &Path) -> std::collections::BTreeMap<String, &'static str> {
    fn walk(root: &Path, d: &Path, out: &mut std::collections::BTreeMap<String, &'static str>) {
        for e in std::fs::read_dir(d).expect("read_dir") {
            let p = e.expect("entry").path();
            let t = std::fs::symlink_metadata(&p).expect("metadata").file_type();
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            if t.is_dir() {
                walk(root, &p, out);
            } else {
                out.insert(rel, if t.is_symlink() { "l" } else { "f" });
            }
        }
    }
    let mut out = std::collections::BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

#[test]
fn make_keystore_writes_the_names_sros2_writes() {
    // No DDS: the file names and links only. sros2 has one CA (public/ca.cert.pem,
    // private/ca.key.pem) that the identity and permissions names link to; make-keystore.sh
    // has two, the same names as files. Everything else is the same, link for link.
    let ours = tree(&keystore("main"));
    let mut theirs = tree(&sros2_keystore());
    theirs.remove("README.md");
    for (path, kind) in &theirs {
        if path == "public/ca.cert.pem" || path == "private/ca.key.pem" {
            continue;
        }
        let top_level_ca = path.starts_with("public/") || path.starts_with("private/");
        let want = if top_level_ca { "f" } else { kind };
        assert_eq!(
            ours.get(path.as_str()),
            Some(&want),
            "{path}: ours {ours:?}"
        );
    }
    // And each enclave holds the files the node reads, under sros2's names.
    for (f, _) in flapwing::ros::security::ENCLAVE_FILES {
        assert!(
            theirs.contains_key(&format!("enclaves/flapwing/{f}")),
            "{f}"
        );
    }
}

#[test]
#[ignore = "starts DDS: scripts/test-security.sh runs it in the private netns"]
fn an_sros2_keystore_secures_the_node_through_the_ros_variables() {
    let client = fastdds_client();
    let ks = sros2_keystore();
    let _node = start_secure_node(76, "sros2", |cmd| {
        cmd.env("ROS_SECURITY_ENABLE", "true")
            .env("ROS_SECURITY_STRATEGY", "Enforce")
            .env("ROS_SECURITY_KEYSTORE", &ks)
            .env_remove("ROS_SECURITY_ENCLAVE_OVERRIDE");
    });
    let out = Command::new(&client)
        .args(["--domain", "76", "--timeout", "90", "--k-psi", "8.5"])
        .arg("--enclave")
        .arg(ks.join("enclaves/tuner"))
        .output()
        .expect("run the Fast DDS client");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\nstdout:\n{stdout}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let statuses = events(&stdout, "status");
    assert_eq!(statuses.len(), 1, "{stdout}");
    assert_eq!(statuses[0].get("accepted"), Some(&"1"), "{stdout}");
    assert_eq!(num(&statuses[0], "k_psi"), 8.5, "{stdout}");
    assert_eq!(num(&events(&stdout, "diagnostics")[0], "k_psi"), 8.5);
}
