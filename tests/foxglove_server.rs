//! The Foxglove server with fakes of its listener traits, over a real WebSocket on 127.0.0.1
//! (a tokio-tungstenite client speaking the protocol's JSON and binary ops): parameters listed,
//! set, refused with the reason and left unchanged; commands published as JSON and CDR reach the
//! command listener, bad ones are refused back to the client; the three services answer; status
//! messages reach the client; a channel nobody subscribes to encodes nothing; a latched one gives
//! its last message to each new subscriber; the node's sink serves the HIL streams the node
//! has, logged at the simulated time in lockstep.

use flapwing::bag::writer::cdr_bytes;
use flapwing::foxglove::{
    ChannelSpec, CommandListener, Control, FoxgloveServer, ParamValue, ParameterListener, Refusal,
    ServerConfig, ServiceCall, ServiceListener, StatusLevel,
};
use flapwing::foxglove::{NodeSink, SimClock};
use flapwing::msgs::WingCommand;
use flapwing::msgs::sink::{Record, Sink};
use flapwing::msgs::streams::Stream;
use futures::future::BoxFuture;
use futures::{SinkExt, StreamExt};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;

/// Parameters that must be finite and >= 0 (as the node's coefficients).
struct FakeParams(Mutex<BTreeMap<String, f64>>);

impl ParameterListener for FakeParams {
    fn parameters(&self) -> Vec<(String, ParamValue)> {
        let p = self.0.lock().expect("lock");
        p.iter()
            .map(|(k, v)| (k.clone(), ParamValue::Float(*v)))
            .collect()
    }
    fn set_parameter(
        &self,
        name: &str,
        value: &ParamValue,
    ) -> BoxFuture<'static, Result<ParamValue, Refusal>> {
        // Decided at once; a real program's answer comes later (the future waits for it).
        let answer = self.set_now(name, value);
        Box::pin(async move { answer })
    }
}

impl FakeParams {
    fn set_now(&self, name: &str, value: &ParamValue) -> Result<ParamValue, Refusal> {
        let mut p = self.0.lock().expect("lock");
        if !p.contains_key(name) {
            return Err(Refusal::new(name, "no such parameter"));
        }
        let x = value
            .as_f64()
            .ok_or_else(|| Refusal::new(name, format!("not a number: {value:?}")))?;
        if !(x.is_finite() && x >= 0.0) {
            return Err(Refusal::new(
                name,
                format!("{x} must be a finite number >= 0"),
            ));
        }
        p.insert(name.to_owned(), x);
        Ok(ParamValue::Float(x))
    }
}

#[derive(Default)]
struct FakeCommands(Mutex<Vec<WingCommand>>);

impl CommandListener for FakeCommands {
    fn command(&self, c: &WingCommand) -> Result<(), Refusal> {
        if c.m_max < 0.0 {
            return Err(Refusal::new("m_max", "must be >= 0"));
        }
        self.0.lock().expect("lock").push(c.clone());
        Ok(())
    }
}

#[derive(Default)]
struct FakeServices {
    calls: Mutex<Vec<ServiceCall>>,
}

impl ServiceListener for FakeServices {
    fn call(&self, s: ServiceCall) -> BoxFuture<'static, Result<String, Refusal>> {
        let mut calls = self.calls.lock().expect("lock");
        calls.push(s);
        let answer = if s == ServiceCall::Resume && !calls.contains(&ServiceCall::Pause) {
            Err(Refusal::new("", "not paused"))
        } else {
            Ok(format!("{} done", s.name()))
        };
        Box::pin(async move {
            // Answered from the server's runtime after a wait, as the node's loop answers.
            tokio::time::sleep(Duration::from_millis(5)).await;
            answer
        })
    }
}

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

async fn connect(addr: std::net::SocketAddr, subprotocol: &str) -> Ws {
    let mut req = format!("ws://{addr}")
        .into_client_request()
        .expect("request");
    req.headers_mut().insert(
        "sec-websocket-protocol",
        subprotocol.parse().expect("header"),
    );
    let (ws, resp) = tokio_tungstenite::connect_async(req)
        .await
        .expect("connects");
    assert_eq!(
        resp.headers()
            .get("sec-websocket-protocol")
            .and_then(|h| h.to_str().ok()),
        Some(subprotocol)
    );
    ws
}

/// The next message, JSON (text) or binary, within 10 s.
async fn next(ws: &mut Ws) -> Message {
    loop {
        let m = tokio::time::timeout(Duration::from_secs(10), ws.next())
            .await
            .expect("a message within 10 s")
            .expect("open")
            .expect("no error");
        match m {
            Message::Ping(_) | Message::Pong(_) => continue,
            m => return m,
        }
    }
}

/// The next JSON message with this `op`, skipping others (kept for later if `keep`).
async fn next_op(ws: &mut Ws, op: &str) -> Value {
    loop {
        if let Message::Text(t) = next(ws).await {
            let v: Value = serde_json::from_str(&t).expect("json");
            if v["op"] == op {
                return v;
            }
        }
    }
}

fn param(v: &Value, name: &str) -> Option<Value> {
    v["parameters"]
        .as_array()?
        .iter()
        .find(|p| p["name"] == name)
        .map(|p| p["value"].clone())
}

#[test]
fn listeners_take_parameters_commands_and_services() {
    let params = Arc::new(FakeParams(Mutex::new(BTreeMap::from([
        ("k_psi".to_string(), 8.0),
        ("k_phi".to_string(), 33.92),
    ]))));
    let commands = Arc::new(FakeCommands::default());
    let services = Arc::new(FakeServices::default());
    let control = Control {
        parameters: Some(params.clone()),
        commands: Some(commands.clone()),
        services: Some(services.clone()),
        command_topic: "/flapwing/command".into(),
        service_prefix: "/flapwing".into(),
    };
    let config = ServerConfig {
        addr: "127.0.0.1:0".parse().expect("addr"),
        ..ServerConfig::default()
    };
    let specs = [
        ChannelSpec::of_type("/flapwing/state", "flapwing_msgs/WingState").expect("spec"),
        ChannelSpec::of_type("/flapwing/scene", "foxglove_msgs/SceneUpdate").expect("spec"),
    ];
    let server = FoxgloveServer::start(&config, &specs, control, None).expect("starts");
    let addr = server.addr();
    assert!(addr.ip().is_loopback() && addr.port() != 0);
    let state = server.channel("/flapwing/state").expect("channel").clone();

    // Nobody subscribes: publishing encodes nothing.
    let encoded = AtomicUsize::new(0);
    let encode = || {
        encoded.fetch_add(1, Ordering::Relaxed);
        Some(vec![0, 1, 0, 0])
    };
    assert!(!state.publish_with(1, encode));
    assert_eq!(encoded.load(Ordering::Relaxed), 0);

    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    rt.block_on(async {
        let mut ws = connect(addr, "foxglove.sdk.v1").await;
        let info = next_op(&mut ws, "serverInfo").await;
        let caps: Vec<&str> = info["capabilities"]
            .as_array()
            .expect("capabilities")
            .iter()
            .filter_map(|c| c.as_str())
            .collect();
        for c in ["clientPublish", "parameters", "parametersSubscribe", "services"] {
            assert!(caps.contains(&c), "{c} not in {caps:?}");
        }
        let adv = next_op(&mut ws, "advertise").await;
        let chans = adv["channels"].as_array().expect("channels");
        let state_ch = chans
            .iter()
            .find(|c| c["topic"] == "/flapwing/state")
            .expect("state advertised");
        assert_eq!(state_ch["encoding"], "cdr");
        assert_eq!(state_ch["schemaName"], "flapwing_msgs/msg/WingState");
        assert_eq!(state_ch["schemaEncoding"], "ros2msg");
        assert!(state_ch["schema"].as_str().expect("text").contains("float64 stroke"));
        let services_adv = next_op(&mut ws, "advertiseServices").await;
        let service_id = |name: &str| {
            services_adv["services"]
                .as_array()
                .expect("services")
                .iter()
                .find(|s| s["name"] == name)
                .and_then(|s| s["id"].as_u64())
                .unwrap_or_else(|| panic!("{name} not advertised"))
        };

        // Parameters: listed; set to 10; refused at -1 and at "NaN" (null in JSON).
        let get = json!({"op": "getParameters", "parameterNames": [], "id": "g"});
        ws.send(Message::Text(get.to_string().into())).await.expect("send");
        let v = next_op(&mut ws, "parameterValues").await;
        assert_eq!(param(&v, "k_psi"), Some(json!(8.0)));
        let set = |x: Value, typed: bool, id: &str| {
            let mut p = json!({"name": "k_psi", "value": x});
            if typed {
                p["type"] = json!("float64");
            }
            json!({"op": "setParameters", "id": id, "parameters": [p]})
        };
        ws.send(Message::Text(set(json!(10.0), true, "s1").to_string().into()))
            .await
            .expect("send");
        let v = next_op(&mut ws, "parameterValues").await;
        assert_eq!(param(&v, "k_psi"), Some(json!(10.0)), "{v}");
        // -1: the listener refuses, with its reason; a string ("NaN"): not a number. Each time
        // the answer gives the value still in force.
        for (bad, says) in [(json!(-1.0), "must be a finite number"), (json!("NaN"), "not a number")] {
            ws.send(Message::Text(set(bad.clone(), bad.is_number(), "s2").to_string().into()))
                .await
                .expect("send");
            let st = next_op(&mut ws, "status").await;
            let msg = st["message"].as_str().expect("message");
            assert!(msg.contains("k_psi") && msg.contains(says), "{bad}: {msg}");
            assert_eq!(st["level"], 2, "an error: {st}");
            let v = next_op(&mut ws, "parameterValues").await;
            assert_eq!(param(&v, "k_psi"), Some(json!(10.0)), "unchanged after {bad}: {v}");
        }
        // NaN as a JavaScript client sends it (JSON has no NaN: null), typed or not: the SDK
        // refuses the message before any handler; the value stays.
        for typed in [true, false] {
            ws.send(Message::Text(set(Value::Null, typed, "s3").to_string().into()))
                .await
                .expect("send");
            let st = next_op(&mut ws, "status").await;
            assert_eq!(st["level"], 2, "an error: {st}");
            assert!(st["message"].as_str().expect("m").contains("Invalid message"), "{st}");
        }
        ws.send(Message::Text(get.to_string().into())).await.expect("send");
        let v = next_op(&mut ws, "parameterValues").await;
        assert_eq!(param(&v, "k_psi"), Some(json!(10.0)), "{v}");
        assert_eq!(params.0.lock().expect("lock")["k_psi"], 10.0);

        // Client publish: a JSON channel and a CDR channel on the command topic.
        let adv = json!({"op": "advertise", "channels": [
            {"id": 1, "topic": "/flapwing/command", "encoding": "json", "schemaName": "flapwing_msgs/msg/WingCommand"},
            {"id": 2, "topic": "/flapwing/command", "encoding": "cdr", "schemaName": "flapwing_msgs/msg/WingCommand"}]});
        ws.send(Message::Text(adv.to_string().into())).await.expect("send");
        let publish = |channel: u32, payload: &[u8]| {
            let mut b = vec![0x01];
            b.extend_from_slice(&channel.to_le_bytes());
            b.extend_from_slice(payload);
            Message::Binary(b.into())
        };
        let j = br#"{"k_phi": 33.92, "k_theta": 1410.0, "k_psi": 10.0, "m_max": 21.0}"#;
        ws.send(publish(1, j)).await.expect("send");
        let cdr = cdr_bytes(&WingCommand {
            k_phi: 40.0,
            k_theta: 900.0,
            k_psi: 6.0,
            m_max: 19.0,
            ..Default::default()
        })
        .expect("cdr");
        ws.send(publish(2, &cdr)).await.expect("send");
        ws.send(publish(1, br#"{"k_phi": 1, "k_theta": 2, "k_psi": 3, "m_max": -4}"#))
            .await
            .expect("send");
        let st = next_op(&mut ws, "status").await;
        assert!(st["message"].as_str().expect("m").contains("m_max: must be >= 0"), "{st}");
        ws.send(publish(1, br#"{"k_phi": 1}"#)).await.expect("send");
        let st = next_op(&mut ws, "status").await;
        assert!(st["message"].as_str().expect("m").contains("missing field"), "{st}");
        {
            let got = commands.0.lock().expect("lock");
            assert_eq!(got.len(), 2);
            assert_eq!((got[0].k_psi, got[0].m_max), (10.0, 21.0));
            assert_eq!((got[1].k_phi, got[1].k_theta), (40.0, 900.0));
        }

        // Services: JSON and CDR calls, answered in the same encoding.
        let call = |id: u64, call_id: u32, encoding: &str, payload: &[u8]| {
            let mut b = vec![0x02];
            b.extend_from_slice(&(id as u32).to_le_bytes());
            b.extend_from_slice(&call_id.to_le_bytes());
            b.extend_from_slice(&(encoding.len() as u32).to_le_bytes());
            b.extend_from_slice(encoding.as_bytes());
            b.extend_from_slice(payload);
            Message::Binary(b.into())
        };
        let reply = |m: Message| -> (u32, String, Vec<u8>) {
            let Message::Binary(b) = m else {
                panic!("binary reply expected, got {m:?}")
            };
            assert_eq!(b[0], 0x03, "service call response");
            let call_id = u32::from_le_bytes(b[5..9].try_into().expect("4"));
            let n = u32::from_le_bytes(b[9..13].try_into().expect("4")) as usize;
            let enc = String::from_utf8(b[13..13 + n].to_vec()).expect("utf8");
            (call_id, enc, b[13 + n..].to_vec())
        };
        ws.send(call(service_id("/flapwing/resume"), 7, "json", b"{}"))
            .await
            .expect("send");
        let (cid, enc, body) = reply(next(&mut ws).await);
        let r: Value = serde_json::from_slice(&body).expect("json");
        assert_eq!((cid, enc.as_str()), (7, "json"));
        assert_eq!(r["success"], false, "resume before pause: {r}");
        assert_eq!(r["message"], "not paused");
        ws.send(call(service_id("/flapwing/pause"), 8, "cdr", &[0, 1, 0, 0, 0]))
            .await
            .expect("send");
        let (cid, enc, body) = reply(next(&mut ws).await);
        assert_eq!((cid, enc.as_str()), (8, "cdr"));
        let r: flapwing::msgs::TriggerResponse =
            flapwing::bag::writer::from_cdr(&body).expect("cdr Trigger response");
        assert!(r.success && r.message == "pause done", "{r:?}");
        ws.send(call(service_id("/flapwing/reset"), 9, "json", b"{}"))
            .await
            .expect("send");
        let (_, _, body) = reply(next(&mut ws).await);
        assert_eq!(
            serde_json::from_slice::<Value>(&body).expect("json")["success"],
            true
        );
        assert_eq!(
            *services.calls.lock().expect("lock"),
            [ServiceCall::Resume, ServiceCall::Pause, ServiceCall::Reset]
        );

        // Status messages reach the client.
        server.publish_status(StatusLevel::Warning, "recorder behind", "diag/recorder");
        let st = next_op(&mut ws, "status").await;
        assert_eq!((st["level"].as_u64(), st["id"].as_str()), (Some(1), Some("diag/recorder")));

        // Subscribed: now the channel encodes and delivers, with the log time given.
        let sub = json!({"op": "subscribe", "subscriptions": [{"id": 5, "channelId": state_ch["id"]}]});
        ws.send(Message::Text(sub.to_string().into())).await.expect("send");
        let deadline = std::time::Instant::now() + Duration::from_secs(10);
        while !state.subscribed() {
            assert!(std::time::Instant::now() < deadline, "subscription not seen");
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        assert!(state.publish_with(123_456_789, encode));
        assert_eq!(encoded.load(Ordering::Relaxed), 1);
        let m = loop {
            if let Message::Binary(b) = next(&mut ws).await {
                break b;
            }
        };
        assert_eq!(m[0], 0x01);
        assert_eq!(u32::from_le_bytes(m[1..5].try_into().expect("4")), 5);
        assert_eq!(u64::from_le_bytes(m[5..13].try_into().expect("8")), 123_456_789);
        assert_eq!(&m[13..], &[0, 1, 0, 0]);
        let stats = server.stats();
        assert_eq!((stats.connected, stats.connections, stats.dropped), (1, 1, 0));
        assert_eq!((stats.commands_taken, stats.commands_refused), (2, 2));
        assert_eq!((stats.services_succeeded, stats.services_failed), (2, 1));
        assert_eq!(stats.clients.len(), 1);
        assert_eq!(stats.clients[0].subscriptions, 1);
        ws.close(None).await.expect("close");
    });
    // Gone: the client is forgotten, the channel stops encoding.
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while server.stats().connected != 0 || state.subscribed() {
        assert!(std::time::Instant::now() < deadline, "{:?}", server.stats());
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(server.stats().clients.is_empty());
    server.stop();
}

/// The data message of a subscription (op 0x01): (subscription id, log time, payload).
fn data(m: &[u8]) -> (u32, u64, Vec<u8>) {
    assert_eq!(m[0], 0x01, "message data");
    (
        u32::from_le_bytes(m[1..5].try_into().expect("4")),
        u64::from_le_bytes(m[5..13].try_into().expect("8")),
        m[13..].to_vec(),
    )
}

#[test]
fn a_latched_channel_gives_its_last_message_to_each_new_subscriber() {
    let config = ServerConfig {
        addr: "127.0.0.1:0".parse().expect("addr"),
        ..ServerConfig::default()
    };
    let specs = [
        ChannelSpec::of_type("/flapwing/marker", "visualization_msgs/Marker")
            .expect("spec")
            .latched(true),
        ChannelSpec::of_type("/flapwing/state", "flapwing_msgs/WingState").expect("spec"),
    ];
    let server = FoxgloveServer::start(&config, &specs, Control::default(), None).expect("starts");
    let marker = server.channel("/flapwing/marker").expect("marker").clone();
    let state = server.channel("/flapwing/state").expect("state").clone();
    // Before anyone connects: the latched channel keeps its message, the other drops it.
    assert!(marker.wanted() && !state.wanted());
    marker.publish_cdr(&[0, 1, 0, 0, 1], 10);
    marker.publish_cdr(&[0, 1, 0, 0, 2], 20);
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    rt.block_on(async {
        for sub_id in [1u32, 2] {
            let mut ws = connect(server.addr(), "foxglove.websocket.v1").await;
            let adv = next_op(&mut ws, "advertise").await;
            let id = adv["channels"]
                .as_array()
                .expect("channels")
                .iter()
                .find(|c| c["topic"] == "/flapwing/marker")
                .expect("marker advertised")["id"]
                .clone();
            let sub =
                json!({"op": "subscribe", "subscriptions": [{"id": sub_id, "channelId": id}]});
            ws.send(Message::Text(sub.to_string().into()))
                .await
                .expect("send");
            // The last one only, with its own log time.
            let m = loop {
                if let Message::Binary(b) = next(&mut ws).await {
                    break b;
                }
            };
            assert_eq!(data(&m), (sub_id, 20, vec![0, 1, 0, 0, 2]));
            // Then what comes next, once.
            marker.publish_cdr(&[0, 1, 0, 0, 3], 30);
            let m = loop {
                if let Message::Binary(b) = next(&mut ws).await {
                    break b;
                }
            };
            assert_eq!(data(&m), (sub_id, 30, vec![0, 1, 0, 0, 3]));
            marker.publish_cdr(&[0, 1, 0, 0, 2], 20);
            ws.close(None).await.expect("close");
        }
    });
    server.stop();
}

#[test]
fn a_busy_address_is_a_clear_error() {
    let held = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let config = ServerConfig {
        addr: held.local_addr().expect("addr"),
        ..ServerConfig::default()
    };
    let e = FoxgloveServer::start(&config, &[], Control::default(), None).expect_err("busy");
    assert!(
        e.to_string()
            .contains("cannot serve Foxglove on 127.0.0.1:"),
        "{e}"
    );
}

mod common;

#[test]
fn replay_foxglove_refuses_bad_options_clearly() {
    use common::{assert_rejected, flapwing};
    let bag = "bags/hover-b3.mcap";
    assert_rejected(
        &flapwing(&["replay", bag, "--foxglove", "8765"]),
        &["--foxglove 8765", "HOST:PORT"],
    );
    assert_rejected(
        &flapwing(&["replay", bag, "--foxglove", "127.0.0.1:70000"]),
        &["127.0.0.1:70000"],
    );
    assert_rejected(
        &flapwing(&["replay", bag, "--foxglove", "--foxglove-queue", "0"]),
        &["--foxglove-queue must be at least 1"],
    );
    assert_rejected(
        &flapwing(&["replay", bag, "--foxglove", "--to-node"]),
        &["exclude each other"],
    );
    assert_rejected(
        &flapwing(&["replay", bag, "--foxglove", "--topics", "/nope"]),
        &["not in the recording: /nope"],
    );
    let held = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let busy = held.local_addr().expect("addr").to_string();
    assert_rejected(
        &flapwing(&["replay", bag, "--foxglove", &busy]),
        &["cannot serve Foxglove on"],
    );
}

/// The topics a client of `sink` is advertised.
async fn advertised(ws: &mut Ws) -> Vec<(String, u64)> {
    let adv = next_op(ws, "advertise").await;
    adv["channels"]
        .as_array()
        .expect("channels")
        .iter()
        .map(|c| {
            let topic = c["topic"].as_str().expect("topic").to_owned();
            (topic, c["id"].as_u64().expect("id"))
        })
        .collect()
}

#[test]
fn the_node_sink_serves_the_hil_streams_at_the_simulated_time() {
    let config = ServerConfig {
        addr: "127.0.0.1:0".parse().expect("addr"),
        ..ServerConfig::default()
    };
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    // Without HIL: no drive, sensors or clock channels.
    let plain: Vec<Stream> = Stream::of_node(false).collect();
    let sink =
        NodeSink::start(&config, "/flapwing", &plain, None, Control::default()).expect("starts");
    let topics = rt.block_on(async {
        let mut ws = connect(sink.addr(), "foxglove.websocket.v1").await;
        advertised(&mut ws).await
    });
    sink.stop();
    let names: Vec<&str> = topics.iter().map(|t| t.0.as_str()).collect();
    assert!(
        names.contains(&"/flapwing/state") && names.contains(&"/flapwing/scene"),
        "{names:?}"
    );
    for absent in [
        "/flapwing/drive",
        "/flapwing/sensors",
        "/clock",
        "/parameter_events",
    ] {
        assert!(!names.contains(&absent), "{absent} in {names:?}");
    }
    // Lockstep: all three, and a message logged at its own stamp (or, without one, the clock's
    // time), not at its wall-clock one.
    let hil: Vec<Stream> = Stream::of_node(true).collect();
    let sim_ns = 2_500_000_000i64;
    let clock: SimClock = Arc::new(move || sim_ns);
    let sink = NodeSink::start(&config, "/flapwing", &hil, Some(clock), Control::default())
        .expect("starts");
    rt.block_on(async {
        let mut ws = connect(sink.addr(), "foxglove.websocket.v1").await;
        let topics = advertised(&mut ws).await;
        let id = |name: &str| {
            topics
                .iter()
                .find(|t| t.0 == name)
                .unwrap_or_else(|| panic!("{name} advertised: {topics:?}"))
                .1
        };
        let (_, _) = (id("/flapwing/drive"), id("/flapwing/sensors"));
        let sub =
            json!({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": id("/clock")}]});
        ws.send(Message::Text(sub.to_string().into()))
            .await
            .expect("send");
        let t0 = std::time::Instant::now();
        while !sink.wants(Stream::Clock) {
            assert!(
                t0.elapsed() < Duration::from_secs(10),
                "subscription not taken"
            );
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        let wall = 1_797_000_000_000_000_000i64;
        let payload: Arc<[u8]> = Arc::from(&[0u8, 1, 0, 0, 2, 0, 0, 0, 0, 0, 0, 0][..]);
        let r = Record {
            stream: Stream::Clock,
            publish_ns: wall,
            log_ns: wall,
            data: payload.clone(),
        };
        assert!(sink.offer(&r));
        let short: Arc<[u8]> = Arc::from(&[0u8, 1, 0, 0][..]);
        assert!(sink.offer(&Record {
            data: short.clone(),
            ..r
        }));
        let mut got = Vec::new();
        while got.len() < 2 {
            if let Message::Binary(b) = next(&mut ws).await {
                got.push(data(&b));
            }
        }
        assert_eq!(got[0], (7, 2_000_000_000, payload.to_vec()));
        assert_eq!(got[1], (7, sim_ns as u64, short.to_vec()));
    });
    sink.stop();
}
