//! MQTT: many nodes meet on a standard broker (Mosquitto, EMQX, HiveMQ). Each node publishes
//! its frames, touches and gestures as the WebSocket protocol's JSON under
//! `touchless/<node>/<source>/{hands,touches,gestures}`, and a retained
//! `touchless/<node>/status` with a last will, so a node that dies is seen offline at once.
//! A node may subscribe to other nodes and serve their hands and gestures to its own
//! WebSocket clients, each message and hand marked with its `node`.
//!
//! `mqtts://` speaks TLS (rustls), trusting `ca_file` or the system's roots. The client
//! ([`rumqttc`]) reconnects by itself; the engines never wait for the broker:
//! messages go through a bounded queue and are dropped (counted) when it is full.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use axum::extract::ws::Utf8Bytes;
use rumqttc::{AsyncClient, Event, EventLoop, LastWill, MqttOptions, Packet, QoS};
use serde::{Deserialize, Serialize};
use tokio::sync::{broadcast, watch};

use super::fanout::{Clients, Fanout};
use super::hub::{FrameMsg, GestureMsg, Hub, TuioMsg};
use crate::protocol::tuio;
use touchless_gestures::Touch;

/// The `[server.mqtt]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MqttConfig {
    /// The broker, `mqtt://HOST[:PORT]` (port 1883 by default) or `mqtts://HOST[:PORT]` for
    /// TLS (port 8883).
    pub url: String,
    /// With `mqtts://`: a PEM file of the certificate authority that signed the broker's
    /// certificate; none: the system's root certificates.
    pub ca_file: Option<std::path::PathBuf>,
    /// This node's name in the topics: letters, digits, `-` and `_`.
    pub node: String,
    /// Broker credentials; `TOUCHLESS_MQTT_USERNAME` and `TOUCHLESS_MQTT_PASSWORD` override them.
    pub username: Option<String>,
    pub password: Option<String>,
    /// Other nodes whose hands and gestures this node serves to its clients; `*` for all.
    pub subscribe: Vec<String>,
}

impl Default for MqttConfig {
    fn default() -> Self {
        MqttConfig { url: String::new(), ca_file: None, node: "node".into(), username: None, password: None, subscribe: Vec::new() }
    }
}

pub use super::hub::REMOTE_SOURCE_BASE;
/// The most remote sources one node serves.
const MAX_REMOTE_SOURCES: usize = 256;
/// Requests queued for the broker before new ones are dropped.
const QUEUE: usize = 256;

/// The broker's host, port and whether it speaks TLS, from `mqtt://HOST[:PORT]` or
/// `mqtts://HOST[:PORT]`.
pub fn parse_url(url: &str) -> anyhow::Result<(String, u16, bool)> {
    let (rest, tls) = if let Some(r) = url.strip_prefix("mqtt://") {
        (r, false)
    } else if let Some(r) = url.strip_prefix("mqtts://") {
        (r, true)
    } else {
        anyhow::bail!("server.mqtt.url: {url:?} is not an MQTT URL like mqtt://127.0.0.1:1883 or mqtts://broker:8883");
    };
    let rest = rest.trim_end_matches('/');
    let default_port = if tls { 8883 } else { 1883 };
    let (host, port) = match rest.rsplit_once(':') {
        Some((h, p)) if !h.ends_with(']') || h.starts_with('[') => {
            (h, p.parse::<u16>().with_context(|| format!("server.mqtt.url: {url:?}: bad port {p:?}"))?)
        }
        _ => (rest, default_port),
    };
    let host = host.trim_start_matches('[').trim_end_matches(']');
    anyhow::ensure!(!host.is_empty(), "server.mqtt.url: {url:?} names no host");
    Ok((host.to_string(), port, tls))
}

/// TLS by rustls (the ring provider), trusting `ca_file`'s certificates or the system's.
fn tls_config(ca_file: Option<&std::path::Path>) -> anyhow::Result<rumqttc::TlsConfiguration> {
    use rustls::pki_types::{pem::PemObject, CertificateDer};
    let mut roots = rustls::RootCertStore::empty();
    match ca_file {
        Some(p) => {
            let pem = std::fs::read(p).with_context(|| format!("server.mqtt.ca_file: cannot read {}", p.display()))?;
            for cert in CertificateDer::pem_slice_iter(&pem) {
                let cert = cert.with_context(|| format!("server.mqtt.ca_file: {} is not PEM certificates", p.display()))?;
                roots.add(cert).with_context(|| format!("server.mqtt.ca_file: a certificate in {} is not usable", p.display()))?;
            }
            anyhow::ensure!(!roots.is_empty(), "server.mqtt.ca_file: {} holds no certificate", p.display());
        }
        None => {
            roots.add_parsable_certificates(rustls_native_certs::load_native_certs().certs);
            anyhow::ensure!(!roots.is_empty(), "server.mqtt: no system root certificates for mqtts://; set server.mqtt.ca_file");
        }
    }
    // ring rather than aws-lc-rs (rustls's default, with post-quantum key exchange): it
    // builds with the C compiler alone, and brokers negotiate classical key exchange anyway.
    #[allow(deprecated)]
    let provider = rustls::crypto::ring::default_provider();
    let config = rustls::ClientConfig::builder_with_provider(Arc::new(provider))
        .with_safe_default_protocol_versions()?
        .with_root_certificates(roots)
        .with_no_client_auth();
    Ok(rumqttc::TlsConfiguration::Rustls(Arc::new(config)))
}

fn check_node(node: &str) -> anyhow::Result<()> {
    let ok = !node.is_empty() && node.len() <= 64 && node.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    anyhow::ensure!(ok, "server.mqtt.node: {node:?} must be 1-64 letters, digits, '-' or '_' (it is part of the topics)");
    Ok(())
}

/// Connect to the broker (in the background: a broker that is down is retried) and start
/// publishing, and serving the subscribed nodes. Returns the task, which ends on shutdown
/// after publishing the node offline.
/// `touch` maps other nodes' touches for this node's TUIO clients.
pub fn start(
    cfg: &MqttConfig,
    hub: Arc<Hub>,
    fanout: Arc<Fanout>,
    touch: touchless_gestures::config::TouchConfig,
    shutdown: watch::Receiver<bool>,
) -> anyhow::Result<tokio::task::JoinHandle<()>> {
    let (host, port, tls) = parse_url(&cfg.url)?;
    check_node(&cfg.node)?;
    let status_topic = format!("touchless/{}/status", cfg.node);
    let mut opts = MqttOptions::new(format!("touchless-{}", cfg.node), host, port);
    opts.set_keep_alive(Duration::from_secs(5));
    opts.set_max_packet_size(1 << 20, 1 << 20);
    if tls {
        opts.set_transport(rumqttc::Transport::tls_with_config(tls_config(cfg.ca_file.as_deref())?));
    }
    opts.set_last_will(LastWill::new(&status_topic, status_json(&cfg.node, false, &hub), QoS::AtLeastOnce, true));
    let user = std::env::var("TOUCHLESS_MQTT_USERNAME").ok().or_else(|| cfg.username.clone());
    let pass = std::env::var("TOUCHLESS_MQTT_PASSWORD").ok().or_else(|| cfg.password.clone());
    if let Some(u) = user {
        opts.set_credentials(u, pass.unwrap_or_default());
    }
    let (client, eventloop) = AsyncClient::new(opts, QUEUE);
    let node = Node { name: cfg.node.clone(), status_topic, subscribe: cfg.subscribe.clone(), client, hub, fanout, touch };
    Ok(tokio::spawn(node.run(eventloop, shutdown)))
}

/// `{"type":"status","node":..,"online":..,"server":..,"sources":[..]}`.
fn status_json(node: &str, online: bool, hub: &Hub) -> Vec<u8> {
    let sources = hub.descs.lock().map(|d| d.clone()).unwrap_or_default();
    serde_json::json!({
        "type": "status",
        "node": node,
        "online": online,
        "server": concat!("touchless ", env!("CARGO_PKG_VERSION")),
        "sources": sources,
    })
    .to_string()
    .into_bytes()
}

struct Node {
    name: String,
    status_topic: String,
    subscribe: Vec<String>,
    client: AsyncClient,
    hub: Arc<Hub>,
    /// Where other nodes' frames go to this node's `/ws` clients.
    fanout: Arc<Fanout>,
    touch: touchless_gestures::config::TouchConfig,
}

impl Node {
    async fn run(self, eventloop: EventLoop, mut shutdown: watch::Receiver<bool>) {
        let mut frames = self.hub.frames.subscribe();
        let mut gestures = self.hub.gestures.subscribe();
        let mut remote = Remote::new(&self.name, self.hub.clone(), self.fanout.clone(), self.touch);
        // The event loop runs in a task of its own: its poll is not cancel-safe (a poll
        // dropped while connecting makes it connect again, and the broker then takes the
        // first session over and sends its will), so it is never raced against the rest.
        let (tx, mut events) = tokio::sync::mpsc::channel(QUEUE);
        let pump = tokio::spawn(pump(eventloop, tx));
        let mut tick = tokio::time::interval(REMOTE_QUIET / 2);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        loop {
            tokio::select! {
                ev = events.recv() => match ev {
                    Some(FromBroker::Connected) => self.on_connect(),
                    Some(FromBroker::Publish(p)) => remote.handle(&p.topic, &p.payload),
                    None => break,
                },
                _ = tick.tick() => remote.lift_quiet(Instant::now()),
                // Messages this task fell behind on (while it waited out an outage) are the
                // MQTT queue's drops, not a WebSocket client's.
                r = frames.recv() => match r {
                    Ok(m) => self.publish_frame(&m),
                    Err(broadcast::error::RecvError::Lagged(n)) => Hub::inc(&self.hub.counters.mqtt_dropped, n),
                    Err(broadcast::error::RecvError::Closed) => break,
                },
                r = gestures.recv() => match r {
                    Ok(m) => self.publish_gestures(&m),
                    Err(broadcast::error::RecvError::Lagged(n)) => Hub::inc(&self.hub.counters.mqtt_dropped, n),
                    Err(broadcast::error::RecvError::Closed) => break,
                },
                _ = shutdown.changed() => break,
            }
        }
        self.go_offline(pump).await;
    }

    /// (Re)connected: the status, retained, and the subscriptions (the session is clean).
    fn on_connect(&self) {
        let status = status_json(&self.name, true, &self.hub);
        let _ = self.client.try_publish(&self.status_topic, QoS::AtLeastOnce, true, status);
        for n in &self.subscribe {
            let topic = if n == "*" { "touchless/+/+/+".to_string() } else { format!("touchless/{n}/+/+") };
            if let Err(e) = self.client.try_subscribe(topic, QoS::AtLeastOnce) {
                tracing::warn!("MQTT: cannot subscribe to node {n}: {e}");
            }
        }
    }

    fn publish_frame(&self, m: &FrameMsg) {
        if m.source >= REMOTE_SOURCE_BASE {
            return; // another node's, passed on to our clients only
        }
        // The newest frame wins: QoS 0, and dropped when the queue is full.
        for (kind, json) in [("hands", &m.hands_json), ("touches", &m.touches_json)] {
            self.try_publish(kind, m.source, QoS::AtMostOnce, json);
        }
    }

    fn publish_gestures(&self, m: &GestureMsg) {
        if m.source < REMOTE_SOURCE_BASE {
            self.try_publish("gestures", m.source, QoS::AtLeastOnce, &m.json);
        }
    }

    fn try_publish(&self, kind: &str, source: u32, qos: QoS, json: &Utf8Bytes) {
        let topic = format!("touchless/{}/{source}/{kind}", self.name);
        match self.client.try_publish(topic, qos, false, json.as_bytes()) {
            Ok(()) => Hub::inc(&self.hub.counters.mqtt_published, 1),
            Err(_) => Hub::inc(&self.hub.counters.mqtt_dropped, 1),
        }
    }

    /// Say this node is going, as the last will would, and disconnect cleanly.
    async fn go_offline(self, mut pump: tokio::task::JoinHandle<()>) {
        let _ = self.client.try_publish(&self.status_topic, QoS::AtLeastOnce, true, status_json(&self.name, false, &self.hub));
        let _ = self.client.try_disconnect();
        if tokio::time::timeout(Duration::from_secs(2), &mut pump).await.is_err() {
            pump.abort();
        }
    }
}

/// What the MQTT connection brings `Node::run`.
enum FromBroker {
    /// (Re)connected.
    Connected,
    Publish(rumqttc::Publish),
}

/// Drive the MQTT connection until the client disconnects or `Node::run` is gone. A broker
/// that is down is retried every second.
async fn pump(mut eventloop: EventLoop, tx: tokio::sync::mpsc::Sender<FromBroker>) {
    let mut down_since: Option<Instant> = None;
    loop {
        match eventloop.poll().await {
            Ok(Event::Incoming(Packet::ConnAck(_))) => {
                if let Some(t) = down_since.take() {
                    tracing::info!("MQTT: connected again after {:.1} s", t.elapsed().as_secs_f64());
                }
                if tx.send(FromBroker::Connected).await.is_err() {
                    break;
                }
            }
            Ok(Event::Incoming(Packet::Publish(p))) => {
                if tx.send(FromBroker::Publish(p)).await.is_err() {
                    break;
                }
            }
            Ok(Event::Outgoing(rumqttc::Outgoing::Disconnect)) => break,
            Ok(_) => {}
            Err(e) => {
                if down_since.is_none() {
                    tracing::warn!("MQTT: broker unreachable ({e}); retrying every second");
                    down_since = Some(Instant::now());
                }
                if tx.is_closed() {
                    break;
                }
                tokio::time::sleep(Duration::from_secs(1)).await;
            }
        }
    }
}

/// Other nodes' messages, passed on to this node's clients.
struct Remote {
    own: String,
    hub: Arc<Hub>,
    /// (node, source) → the local source id its frames carry.
    ids: HashMap<(String, u32), u32>,
    /// A remote source's hands waiting for the same frame's touches.
    pending: HashMap<u32, (u64, f64, Utf8Bytes)>,
    touch: touchless_gestures::config::TouchConfig,
    fanout: Arc<Fanout>,
    clients: Clients,
    /// Each remote source's last TUIO frame: when, its source name, its number, and whether
    /// it had touches down.
    last_tuio: HashMap<u32, (Instant, String, u64, bool)>,
}

impl Remote {
    fn new(own: &str, hub: Arc<Hub>, fanout: Arc<Fanout>, touch: touchless_gestures::config::TouchConfig) -> Self {
        let (ids, pending, last_tuio) = (HashMap::new(), HashMap::new(), HashMap::new());
        Remote { own: own.to_string(), hub, ids, pending, touch, fanout, clients: Clients::default(), last_tuio }
    }

    fn handle(&mut self, topic: &str, payload: &[u8]) {
        let parts: Vec<&str> = topic.split('/').collect();
        let ["touchless", node, source, kind] = parts.as_slice() else { return };
        let Ok(source) = source.parse::<u32>() else { return };
        if *node == self.own || !matches!(*kind, "hands" | "touches" | "gestures") {
            return;
        }
        let Some(msg) = mark(payload, kind, node) else {
            Hub::inc(&self.hub.counters.bad_client_messages, 1);
            return;
        };
        let Some(id) = self.local_id(node, source) else { return };
        let frame = msg.get("frame").and_then(|v| v.as_u64()).unwrap_or(0);
        let t_ms = msg.get("t_ms").and_then(|v| v.as_f64()).unwrap_or(0.0);
        let json: Utf8Bytes = msg.to_string().into();
        match *kind {
            "hands" => {
                // A frame whose touches never came (QoS 0) goes out with none.
                if let Some((f, t, h)) = self.pending.remove(&id) {
                    self.send_frame(id, f, t, h, empty_touches(node, source, f, t));
                }
                self.pending.insert(id, (frame, t_ms, json));
            }
            "touches" => {
                if let Some((f, t, h)) = self.pending.remove(&id) {
                    if f == frame {
                        self.send_tuio(id, node, source, f, &json);
                        self.send_frame(id, f, t, h, json);
                    } else {
                        self.send_frame(id, f, t, h, empty_touches(node, source, f, t));
                    }
                }
            }
            _ => {
                let g = Arc::new(GestureMsg { source: id, frame, t_ms, json, events: Vec::new() });
                self.fanout.gesture(&mut self.clients, &g, &self.hub);
                let _ = self.hub.gestures.send(g);
            }
        }
    }

    fn local_id(&mut self, node: &str, source: u32) -> Option<u32> {
        if let Some(&id) = self.ids.get(&(node.to_string(), source)) {
            return Some(id);
        }
        if self.ids.len() >= MAX_REMOTE_SOURCES {
            return None;
        }
        let id = REMOTE_SOURCE_BASE + self.ids.len() as u32;
        tracing::info!("MQTT: serving node {node}'s source {source}");
        self.ids.insert((node.to_string(), source), id);
        Some(id)
    }

    /// Another node's touches for this node's TUIO clients, while any listens, under the
    /// TUIO source `touchless:SOURCE@NODE`.
    fn send_tuio(&mut self, id: u32, node: &str, source: u32, frame: u64, touches_json: &Utf8Bytes) {
        if self.hub.tuio.receiver_count() == 0 {
            return;
        }
        let Some(touches) = remote_touches(id, touches_json.as_str()) else {
            Hub::inc(&self.hub.counters.bad_client_messages, 1);
            return;
        };
        let name = format!("touchless:{source}@{node}");
        tuio_frame(&self.hub, &self.touch, &name, frame, &touches);
        let down = touches.iter().any(|t| t.phase != touchless_gestures::TouchPhase::Up);
        self.last_tuio.insert(id, (Instant::now(), name, frame, down));
    }

    /// A remote source whose frames stopped coming (its node died, or the broker went) with
    /// touches down: a frame with none, so that TUIO clients lift them.
    fn lift_quiet(&mut self, now: Instant) {
        for (at, name, frame, down) in self.last_tuio.values_mut() {
            if *down && now.saturating_duration_since(*at) > REMOTE_QUIET {
                *frame += 1;
                tuio_frame(&self.hub, &self.touch, name, *frame, &[]);
                *down = false;
            }
        }
    }

    fn send_frame(&mut self, id: u32, frame: u64, t_ms: f64, hands_json: Utf8Bytes, touches_json: Utf8Bytes) {
        let m =
            FrameMsg { source: id, frame, t_ms, done: Instant::now(), hands_json, touches_json, hands: Vec::new(), touches: Vec::new() };
        let m = Arc::new(m);
        self.fanout.frame(&mut self.clients, &m, &self.hub);
        let _ = self.hub.frames.send(m);
    }
}

/// How long a remote source may send nothing before its touches are lifted for TUIO clients.
const REMOTE_QUIET: Duration = Duration::from_millis(500);

/// One TUIO frame of another node's source `name` for this node's TUIO clients: TUIO 1.1
/// cursors (2D and 3D; no blobs: a hand's extent does not travel over MQTT) and TUIO 2.0
/// pointers.
fn tuio_frame(hub: &Hub, cfg: &touchless_gestures::config::TouchConfig, name: &str, frame: u64, touches: &[Touch]) {
    let fseq = frame as i32;
    let time = rosc::OscTime::try_from(std::time::SystemTime::now()).unwrap_or(rosc::OscTime { seconds: 0, fractional: 1 });
    let tuio1 = tuio::tuio1_bundles(&crate::track::TrackedFrame::default(), touches, fseq, name, cfg);
    let _ = hub.tuio.send(Arc::new(TuioMsg {
        tuio1: tuio1.into_iter().map(axum::body::Bytes::from).collect(),
        tuio2: axum::body::Bytes::from(tuio::tuio2_bundle(touches, fseq, time, (0, 0), name, cfg)),
    }));
}

/// Bits of a TUIO session id left to the remote source's own touch and hand ids; above them,
/// which remote source (from 1), so that no two nodes' touches share an id, nor this node's.
const REMOTE_ID_BITS: u32 = 20;

/// Another node's touches message, read back, with its touch and hand ids moved into the
/// range of its local source id `id`.
fn remote_touches(id: u32, json: &str) -> Option<Vec<Touch>> {
    #[derive(serde::Deserialize)]
    struct Touches {
        touches: Vec<Touch>,
    }
    let mut t = serde_json::from_str::<Touches>(json).ok()?.touches;
    let base = (id - REMOTE_SOURCE_BASE + 1) << REMOTE_ID_BITS;
    let low = (1 << REMOTE_ID_BITS) - 1;
    for t in &mut t {
        t.id = base | (t.id & low);
        t.hand = base | (t.hand & low);
    }
    Some(t)
}

/// A remote message, checked to be a `kind` message, with `node` set on it and on each of
/// its hands, touches or events.
fn mark(payload: &[u8], kind: &str, node: &str) -> Option<serde_json::Value> {
    let mut v: serde_json::Value = serde_json::from_slice(payload).ok()?;
    let obj = v.as_object_mut()?;
    if obj.get("type")?.as_str()? != kind {
        return None;
    }
    obj.insert("node".into(), node.into());
    let list = match kind {
        "hands" => "hands",
        "touches" => "touches",
        _ => "events",
    };
    for item in obj.get_mut(list)?.as_array_mut()? {
        item.as_object_mut()?.insert("node".into(), node.into());
    }
    Some(v)
}

fn empty_touches(node: &str, source: u32, frame: u64, t_ms: f64) -> Utf8Bytes {
    serde_json::json!({"type": "touches", "node": node, "source": source, "frame": frame, "t_ms": t_ms, "touches": []}).to_string().into()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A TUIO 1.1 2Dcur bundle's alive session ids and its fseq.
    fn alive_and_fseq(bundle: &[u8]) -> (Vec<i32>, i32) {
        use rosc::{OscPacket, OscType};
        let (_, OscPacket::Bundle(b)) = rosc::decoder::decode_udp(bundle).expect("OSC") else { panic!("a bundle") };
        let (mut alive, mut fseq) = (Vec::new(), -1);
        for p in b.content {
            let OscPacket::Message(m) = p else { continue };
            match m.args.first() {
                Some(OscType::String(s)) if s == "alive" => {
                    alive = m.args[1..].iter().filter_map(|a| a.clone().int()).collect();
                }
                Some(OscType::String(s)) if s == "fseq" => fseq = m.args[1].clone().int().expect("fseq"),
                _ => {}
            }
        }
        (alive, fseq)
    }

    #[tokio::test]
    async fn a_quiet_remote_sources_touches_are_lifted_for_tuio_clients() {
        let hub = Hub::new(8, 8);
        let mut tuio = hub.tuio.subscribe();
        let mut r = Remote::new("c", hub.clone(), Fanout::new(Duration::from_secs(3), Vec::new().into()), Default::default());
        let t = Touch {
            id: 3,
            hand: 1,
            user: 0,
            phase: touchless_gestures::TouchPhase::Move,
            x: 0.5,
            y: 0.5,
            z: 0.5,
            pos_mm: [0.0, 0.0, 600.0],
            vx: 0.0,
            vy: 0.0,
            vz: 0.0,
            accel: 0.0,
        };
        let json = serde_json::json!({"type": "touches", "source": 0, "frame": 7, "t_ms": 0.0, "touches": [t]}).to_string();
        r.send_tuio(REMOTE_SOURCE_BASE, "a", 0, 7, &json.into());
        let (alive, fseq) = alive_and_fseq(&tuio.try_recv().expect("a TUIO frame").tuio1[0]);
        assert_eq!((alive, fseq), (vec![(1 << REMOTE_ID_BITS) | 3], 7), "the id moved above this node's own");
        r.lift_quiet(Instant::now());
        assert!(tuio.try_recv().is_err(), "not quiet yet");
        r.lift_quiet(Instant::now() + REMOTE_QUIET + Duration::from_millis(50));
        let (alive, fseq) = alive_and_fseq(&tuio.try_recv().expect("the lifting frame").tuio1[0]);
        assert_eq!((alive, fseq), (vec![], 8));
        r.lift_quiet(Instant::now() + 2 * REMOTE_QUIET);
        assert!(tuio.try_recv().is_err(), "lifted once");
    }

    #[test]
    fn urls_name_host_and_port_or_say_what_is_wrong() {
        assert_eq!(parse_url("mqtt://127.0.0.1:1884").expect("valid"), ("127.0.0.1".into(), 1884, false));
        assert_eq!(parse_url("mqtt://broker.local").expect("valid"), ("broker.local".into(), 1883, false));
        assert_eq!(parse_url("mqtt://[::1]:1885").expect("valid"), ("::1".into(), 1885, false));
        assert_eq!(parse_url("mqtts://broker").expect("valid"), ("broker".into(), 8883, true));
        assert!(parse_url("http://x").expect_err("refused").to_string().contains("not an MQTT URL"));
        assert!(parse_url("mqtt://x:port").expect_err("refused").to_string().contains("bad port"));
        assert!(parse_url("mqtt://").is_err());
    }

    #[test]
    fn node_names_are_one_topic_level() {
        assert!(check_node("hall-2_a").is_ok());
        for bad in ["", "a/b", "a+", "#", "a b"] {
            assert!(check_node(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn remote_messages_carry_their_node_and_wrong_ones_are_refused() {
        let m = mark(br#"{"type":"hands","source":0,"frame":3,"hands":[{"id":1,"user":0}]}"#, "hands", "a").expect("valid");
        assert_eq!(m["node"], "a");
        assert_eq!(m["hands"][0]["node"], "a");
        assert_eq!(m["hands"][0]["user"], 0);
        assert!(mark(br#"{"type":"touches","touches":[]}"#, "hands", "a").is_none(), "wrong type");
        assert!(mark(b"not json", "hands", "a").is_none());
        assert!(mark(br#"{"type":"gestures","events":[1]}"#, "gestures", "a").is_none(), "an event that is no object");
    }
}
