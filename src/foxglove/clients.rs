//! The server's view of its clients (who subscribes to what, how many messages each one's full
//! queue dropped) and what clients send it: published commands, decoded and handed to the
//! [`CommandListener`]. Called from the SDK's per-client tasks; nothing here blocks.

use super::channels::Channel;
use super::control::{CommandListener, Refusal};
use crate::bag::writer::from_cdr;
use crate::msgs::{Header, WingCommand};
use foxglove::websocket::{ChannelView, Client, ClientChannel, ClientId, ServerListener};
use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// One client, as the server sees it.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct ClientStats {
    pub id: u32,
    /// Channels it subscribes to now.
    pub subscriptions: usize,
    /// Messages dropped from its queue because it read too slowly.
    pub dropped: u64,
    pub connected: bool,
}

/// The server's clients, counted.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct ServerStats {
    /// Clients connected now.
    pub connected: usize,
    /// Connections since the start.
    pub connections: u64,
    /// Messages dropped for slow clients, in all (those gone included).
    pub dropped: u64,
    /// Clients with subscriptions or still connected (the gone ones are folded into `dropped`).
    pub clients: Vec<ClientStats>,
    /// Commands published by clients and taken / refused.
    pub commands_taken: u64,
    pub commands_refused: u64,
    /// Service calls answered with success / with failure.
    pub services_succeeded: u64,
    pub services_failed: u64,
}

struct Record {
    client: Client,
    channels: HashSet<u64>,
    dropped: u64,
}

#[derive(Default)]
struct Book {
    clients: HashMap<ClientId, Record>,
    /// Drops of clients that are gone.
    dropped_gone: u64,
    /// Client channels advertised on the command topic: (client, channel id) → JSON or CDR.
    command_channels: HashMap<(ClientId, u32), Encoding>,
}

impl Book {
    /// Folds the records of clients that have gone away into the totals.
    fn prune(&mut self) {
        let gone: Vec<ClientId> = self
            .clients
            .iter()
            .filter(|(_, r)| !r.client.is_connected())
            .map(|(id, _)| *id)
            .collect();
        for id in gone {
            if let Some(r) = self.clients.remove(&id) {
                self.dropped_gone += r.dropped;
            }
        }
        self.command_channels
            .retain(|(c, _), _| self.clients.contains_key(c));
    }

    fn record(&mut self, client: &Client) -> &mut Record {
        self.clients.entry(client.id()).or_insert_with(|| Record {
            client: client.clone(),
            channels: HashSet::new(),
            dropped: 0,
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Json,
    Cdr,
}

/// The WingCommand fields in JSON (Foxglove's Publish panel); the header may be left out.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonCommand {
    #[serde(default)]
    header: Option<JsonHeader>,
    k_phi: f64,
    k_theta: f64,
    k_psi: f64,
    m_max: f64,
}

#[derive(serde::Deserialize, Default)]
struct JsonHeader {
    #[serde(default)]
    stamp: JsonStamp,
    #[serde(default)]
    frame_id: String,
}

#[derive(serde::Deserialize, Default)]
struct JsonStamp {
    #[serde(default)]
    sec: i32,
    #[serde(default)]
    nanosec: u32,
}

/// A WingCommand from a client's payload in `encoding` (`json` or `cdr`).
pub fn decode_command(encoding: &str, payload: &[u8]) -> Result<WingCommand, Refusal> {
    match encoding {
        "json" => {
            let c: JsonCommand = serde_json::from_slice(payload)
                .map_err(|e| Refusal::new("", format!("WingCommand JSON: {e}")))?;
            let h = c.header.unwrap_or_default();
            Ok(WingCommand {
                header: Header {
                    stamp: crate::msgs::Time {
                        sec: h.stamp.sec,
                        nanosec: h.stamp.nanosec,
                    },
                    frame_id: h.frame_id,
                },
                k_phi: c.k_phi,
                k_theta: c.k_theta,
                k_psi: c.k_psi,
                m_max: c.m_max,
            })
        }
        "cdr" => from_cdr(payload).map_err(|e| Refusal::new("", format!("WingCommand CDR: {e}"))),
        other => Err(Refusal::new(
            "",
            format!("encoding `{other}`: commands are taken as json or cdr"),
        )),
    }
}

/// The SDK's listener: client book-keeping and client publish.
pub(super) struct Listener {
    book: Mutex<Book>,
    /// Latched channels by id: their last message goes to each new subscriber.
    latched: HashMap<u64, Arc<Channel>>,
    connected: AtomicUsize,
    connections: AtomicU64,
    commands: Option<Arc<dyn CommandListener>>,
    command_topic: String,
    taken: AtomicU64,
    refused: AtomicU64,
    services_succeeded: AtomicU64,
    services_failed: AtomicU64,
}

impl Listener {
    pub(super) fn new(
        commands: Option<Arc<dyn CommandListener>>,
        command_topic: String,
        latched: HashMap<u64, Arc<Channel>>,
    ) -> Self {
        Self {
            book: Mutex::new(Book::default()),
            latched,
            connected: AtomicUsize::new(0),
            connections: AtomicU64::new(0),
            commands,
            command_topic,
            taken: AtomicU64::new(0),
            refused: AtomicU64::new(0),
            services_succeeded: AtomicU64::new(0),
            services_failed: AtomicU64::new(0),
        }
    }

    /// Clients connected now and connections since the start, leaving the records of gone
    /// clients for [`Self::stats`] (which folds them away once it has reported them).
    pub(super) fn connection_counts(&self) -> (usize, u64) {
        (
            self.connected.load(Ordering::Relaxed),
            self.connections.load(Ordering::Relaxed),
        )
    }

    pub(super) fn stats(&self) -> ServerStats {
        let mut book = match self.book.lock() {
            Ok(b) => b,
            Err(p) => p.into_inner(),
        };
        for r in book.clients.values_mut() {
            r.dropped = r.dropped.max(r.client.dropped_messages());
        }
        let clients: Vec<ClientStats> = book
            .clients
            .iter()
            .map(|(id, r)| ClientStats {
                id: u32::from(*id),
                subscriptions: r.channels.len(),
                dropped: r.dropped,
                connected: r.client.is_connected(),
            })
            .collect();
        let dropped = book.dropped_gone + clients.iter().map(|c| c.dropped).sum::<u64>();
        book.prune();
        let mut clients = clients;
        clients.sort_by_key(|c| c.id);
        ServerStats {
            connected: self.connected.load(Ordering::Relaxed),
            connections: self.connections.load(Ordering::Relaxed),
            dropped,
            clients,
            commands_taken: self.taken.load(Ordering::Relaxed),
            commands_refused: self.refused.load(Ordering::Relaxed),
            services_succeeded: self.services_succeeded.load(Ordering::Relaxed),
            services_failed: self.services_failed.load(Ordering::Relaxed),
        }
    }

    /// Counts a service call's answer.
    pub(super) fn count_service_answer(&self, success: bool) {
        let n = if success {
            &self.services_succeeded
        } else {
            &self.services_failed
        };
        n.fetch_add(1, Ordering::Relaxed);
    }

    /// Data messages waiting in the queues of every client.
    pub(super) fn queued(&self) -> usize {
        self.with_book(|b| b.clients.values().map(|r| r.client.queued_messages()).sum())
    }

    fn with_book<R>(&self, f: impl FnOnce(&mut Book) -> R) -> R {
        let mut book = match self.book.lock() {
            Ok(b) => b,
            Err(p) => p.into_inner(),
        };
        f(&mut book)
    }

    /// Hands a client's command to the listener; a refusal goes back to that client.
    fn take_command(&self, client: &Client, encoding: &str, payload: &[u8]) {
        let Some(commands) = &self.commands else {
            return;
        };
        let outcome = decode_command(encoding, payload).and_then(|c| commands.command(&c));
        match outcome {
            Ok(()) => {
                self.taken.fetch_add(1, Ordering::Relaxed);
            }
            Err(r) => {
                self.refused.fetch_add(1, Ordering::Relaxed);
                client.send_status(foxglove::websocket::Status::error(format!(
                    "{}: {r}",
                    self.command_topic
                )));
            }
        }
    }
}

impl ServerListener for Listener {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        let id = u64::from(channel.id());
        self.with_book(|b| {
            b.record(&client).channels.insert(id);
        });
        if let Some(ch) = self.latched.get(&id) {
            ch.send_last(client.sink_id());
        }
    }

    fn on_unsubscribe(&self, client: Client, channel: ChannelView) {
        let dropped = client.dropped_messages();
        self.with_book(|b| {
            let r = b.record(&client);
            r.channels.remove(&u64::from(channel.id()));
            r.dropped = r.dropped.max(dropped);
        });
    }

    fn on_client_advertise(&self, client: Client, channel: &ClientChannel) {
        if channel.topic != self.command_topic || self.commands.is_none() {
            return;
        }
        let encoding = match channel.encoding.as_str() {
            "json" => Encoding::Json,
            "cdr" => Encoding::Cdr,
            other => {
                client.send_status(foxglove::websocket::Status::error(format!(
                    "{}: encoding `{other}` is not taken (json or cdr)",
                    self.command_topic
                )));
                return;
            }
        };
        self.with_book(|b| {
            b.record(&client);
            b.command_channels
                .insert((client.id(), u32::from(channel.id)), encoding);
        });
    }

    fn on_client_unadvertise(&self, client: Client, channel: &ClientChannel) {
        self.with_book(|b| {
            b.command_channels
                .remove(&(client.id(), u32::from(channel.id)));
        });
    }

    fn on_message_data(&self, client: Client, channel: &ClientChannel, payload: &[u8]) {
        let encoding = self.with_book(|b| {
            b.command_channels
                .get(&(client.id(), u32::from(channel.id)))
                .copied()
        });
        match encoding {
            Some(Encoding::Json) => self.take_command(&client, "json", payload),
            Some(Encoding::Cdr) => self.take_command(&client, "cdr", payload),
            None => {}
        }
    }

    fn on_client_connect(&self) {
        self.connected.fetch_add(1, Ordering::Relaxed);
        self.connections.fetch_add(1, Ordering::Relaxed);
        self.with_book(Book::prune);
    }

    fn on_client_disconnect(&self) {
        let _ = self
            .connected
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |n| n.checked_sub(1));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_decode_from_json_and_cdr() {
        let j = br#"{"k_phi": 33.92, "k_theta": 1410.0, "k_psi": 10.0, "m_max": 21}"#;
        let c = decode_command("json", j).expect("json");
        assert_eq!(
            (c.k_phi, c.k_theta, c.k_psi, c.m_max),
            (33.92, 1410.0, 10.0, 21.0)
        );
        let with_header = br#"{"header": {"stamp": {"sec": 3, "nanosec": 4}, "frame_id": ""},
            "k_phi": 1, "k_theta": 2, "k_psi": 3, "m_max": 4}"#;
        assert_eq!(
            decode_command("json", with_header)
                .expect("json")
                .header
                .stamp
                .sec,
            3
        );
        let cdr = crate::bag::writer::cdr_bytes(&c).expect("cdr");
        assert_eq!(decode_command("cdr", &cdr).expect("cdr"), c);
        // A missing field, an unknown one, a string, a bad encoding: refused with the reason.
        for (enc, bad, says) in [
            (
                "json",
                &br#"{"k_phi": 1, "k_theta": 2, "k_psi": 3}"#[..],
                "m_max",
            ),
            (
                "json",
                br#"{"k_phi": 1, "k_theta": 2, "k_psi": 3, "m_max": 4, "k": 1}"#,
                "unknown field",
            ),
            (
                "json",
                br#"{"k_phi": "a", "k_theta": 2, "k_psi": 3, "m_max": 4}"#,
                "invalid type",
            ),
            ("json", b"not json", "WingCommand JSON"),
            ("cdr", &[1, 2, 3], "WingCommand CDR"),
            ("protobuf", b"", "json or cdr"),
        ] {
            let r = decode_command(enc, bad).expect_err("refused");
            assert!(
                r.reason.contains(says),
                "{enc} {:?}: {}",
                String::from_utf8_lossy(bad),
                r.reason
            );
        }
    }
}
