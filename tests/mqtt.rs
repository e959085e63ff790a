//! Many nodes through a real MQTT broker: Debian's `mosquitto` (`.ci/run` installs it),
//! started on a free loopback port for each test.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use futures_util::StreamExt;
use rumqttc::{AsyncClient, Event, MqttOptions, Packet, QoS};
use tokio_tungstenite::tungstenite::Message;
use touchless::serve::{self, mqtt::MqttConfig, ServeFile};

const MOSQUITTO: &str = "/usr/sbin/mosquitto";

/// A broker on a loopback port; killed when dropped.
struct Broker {
    port: u16,
    child: Child,
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").expect("bind").local_addr().expect("addr").port()
}

impl Broker {
    fn start() -> Broker {
        Broker::on(free_port())
    }

    fn on(port: u16) -> Broker {
        Broker::run(port, &["-p", &port.to_string()])
    }

    fn run(port: u16, args: &[&str]) -> Broker {
        let child = Command::new(MOSQUITTO)
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("mosquitto runs (apt-get install mosquitto)");
        let t0 = Instant::now();
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(t0.elapsed() < Duration::from_secs(10), "mosquitto did not listen on {port}");
            std::thread::sleep(Duration::from_millis(50));
        }
        Broker { port, child }
    }

    fn url(&self) -> String {
        format!("mqtt://127.0.0.1:{}", self.port)
    }

    fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Broker {
    fn drop(&mut self) {
        self.kill();
    }
}

fn node(sources: &[&str], url: &str, name: &str, subscribe: &[&str]) -> ServeFile {
    let mut file = ServeFile::default();
    file.server.leap = None;
    file.server.sources = sources.iter().map(|s| s.to_string()).collect();
    file.server.http = "127.0.0.1:0".into();
    file.server.tuio.clear();
    file.server.mqtt = Some(MqttConfig {
        url: url.into(),
        node: name.into(),
        subscribe: subscribe.iter().map(|s| s.to_string()).collect(),
        ..MqttConfig::default()
    });
    file
}

type Ws = tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

async fn connect(addr: std::net::SocketAddr) -> Ws {
    tokio_tungstenite::connect_async(format!("ws://{addr}/ws")).await.expect("connects").0
}

/// Read until a `hands` message from `node` with at least one hand, or `within` runs out.
async fn remote_hands(ws: &mut Ws, node: &str, within: Duration) -> Option<serde_json::Value> {
    let t0 = Instant::now();
    while t0.elapsed() < within {
        let Ok(Some(Ok(Message::Text(t)))) = tokio::time::timeout(Duration::from_secs(1), ws.next()).await else { continue };
        let v: serde_json::Value = serde_json::from_str(t.as_str()).expect("JSON");
        if v["type"] == "hands" && v["node"] == node && v["hands"].as_array().is_some_and(|h| !h.is_empty()) {
            return Some(v);
        }
    }
    None
}

/// Two nodes replaying different scenes publish; a third serves both to its WebSocket
/// client, each hand with its node, source and user.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(not(touchless_mosquitto), ignore = "needs mosquitto (apt-get install mosquitto)")]
async fn a_third_node_serves_the_hands_of_two_others() {
    let broker = Broker::start();
    let a = serve::start(node(&["synth:swipe"], &broker.url(), "a", &[])).await.expect("a starts");
    let b = serve::start(node(&["synth:counting"], &broker.url(), "b", &[])).await.expect("b starts");
    let c = serve::start(node(&["synth:idle"], &broker.url(), "c", &["*"])).await.expect("c starts");
    let mut ws = connect(c.addr).await;
    for name in ["a", "b"] {
        let m = remote_hands(&mut ws, name, Duration::from_secs(30)).await.unwrap_or_else(|| panic!("no hands from node {name}"));
        assert_eq!(m["source"], 0, "{m}");
        for h in m["hands"].as_array().expect("hands") {
            assert_eq!(h["node"], name);
            assert!(h["source"].is_u64() && h["user"].is_u64() && h["tips"].is_array(), "{h}");
        }
    }
    // A node never serves its own frames back, nor republishes another's.
    assert!(a.hub.counters.mqtt_published.load(std::sync::atomic::Ordering::Relaxed) > 0);
    for r in [a, b, c] {
        r.stop().await;
    }
}

/// The TUIO 1.1 2Dcur bundle of a packet: its source name and its alive session ids.
fn cursors(packet: &[u8]) -> Option<(String, Vec<i32>)> {
    use rosc::{OscPacket, OscType};
    let (_, OscPacket::Bundle(b)) = rosc::decoder::decode_udp(packet).ok()? else { return None };
    let msgs: Vec<_> = b.content.iter().filter_map(|p| if let OscPacket::Message(m) = p { Some(m) } else { None }).collect();
    if msgs.first()?.addr != "/tuio/2Dcur" {
        return None;
    }
    let arg = |m: &rosc::OscMessage, i: usize| m.args.get(i).cloned();
    let Some(OscType::String(source)) = arg(msgs[0], 1) else { return None };
    let alive = msgs.iter().find(|m| matches!(m.args.first(), Some(OscType::String(s)) if s == "alive"))?;
    let ids = alive.args[1..].iter().filter_map(|a| if let OscType::Int(i) = a { Some(*i) } else { None }).collect();
    Some((source, ids))
}

/// A node serves another node's touches to its own TUIO clients, under that node's source
/// name and with session ids of their own. (Lifting a quiet node's touches is tested in
/// `serve::mqtt`: here its last frame may have had none down.)
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(not(touchless_mosquitto), ignore = "needs mosquitto (apt-get install mosquitto)")]
async fn another_nodes_touches_reach_this_nodes_tuio_clients() {
    let broker = Broker::start();
    let udp = tokio::net::UdpSocket::bind("127.0.0.1:0").await.expect("UDP");
    let a = serve::start(node(&["synth:swipe"], &broker.url(), "a", &[])).await.expect("a starts");
    let mut file = node(&["synth:idle"], &broker.url(), "c", &["a"]);
    file.server.tuio = vec![udp.local_addr().expect("addr").to_string()];
    let c = serve::start(file).await.expect("c starts");
    let mut buf = vec![0u8; 65536];
    let t0 = Instant::now();
    let mut ids = Vec::new();
    while ids.is_empty() && t0.elapsed() < Duration::from_secs(30) {
        let Ok(Ok(n)) = tokio::time::timeout(Duration::from_secs(1), udp.recv(&mut buf)).await else { continue };
        if let Some((_, alive)) = cursors(&buf[..n]).filter(|(s, _)| s == "touchless:0@a") {
            ids = alive;
        }
    }
    assert!(!ids.is_empty(), "no cursors of node a over TUIO");
    assert!(ids.iter().all(|&i| i >= 1 << 20), "remote session ids stay apart from local ones: {ids:?}");
    a.stop().await;
    c.stop().await;
}

/// A node that dies without a word is seen offline at once through its last will; one that
/// stops says so itself.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(not(touchless_mosquitto), ignore = "needs mosquitto (apt-get install mosquitto)")]
async fn a_killed_node_is_seen_offline_through_its_last_will() {
    let broker = Broker::start();
    let (client, mut events) = AsyncClient::new(MqttOptions::new("watcher", "127.0.0.1", broker.port), 16);
    client.subscribe("touchless/k/status", QoS::AtLeastOnce).await.expect("subscribe");
    // The event loop runs on its own: its poll is not cancel-safe, so a timeout around it
    // could lose a message half read. The statuses come through a channel instead.
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    let watcher = tokio::spawn(async move {
        loop {
            match events.poll().await {
                Ok(Event::Incoming(Packet::Publish(p))) => {
                    if tx.send(p.payload).is_err() {
                        break;
                    }
                }
                Ok(_) => {}
                Err(_) => tokio::time::sleep(Duration::from_millis(100)).await,
            }
        }
    });
    let mut node = Command::new(env!("CARGO_BIN_EXE_touchless"))
        .args(["serve", "--source", "synth:idle", "--http", "127.0.0.1:0", "--no-tuio", "--no-leap"])
        .args(["--mqtt", &broker.url(), "--mqtt-node", "k"])
        .stderr(Stdio::null())
        .spawn()
        .expect("touchless runs");
    let mut statuses = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(40);
    let mut killed_at = None;
    while Instant::now() < deadline {
        let Ok(Some(payload)) = tokio::time::timeout(Duration::from_millis(500), rx.recv()).await else { continue };
        let v: serde_json::Value = serde_json::from_slice(&payload).expect("status JSON");
        assert_eq!(v["node"], "k");
        statuses.push(v["online"].as_bool().expect("online"));
        if v["online"] == true && killed_at.is_none() {
            node.kill().expect("SIGKILL");
            let _ = node.wait();
            killed_at = Some(Instant::now());
        } else if v["online"] == false {
            break;
        }
    }
    // Whatever happened above, no node is left running.
    let _ = node.kill();
    let _ = node.wait();
    watcher.abort();
    assert_eq!(statuses, [true, false], "online, then offline by the will");
    assert!(killed_at.expect("killed").elapsed() < Duration::from_secs(15), "the will came late");
}

/// The broker restarting: the nodes reconnect, and the serving node's own engine never stopped.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(not(touchless_mosquitto), ignore = "needs mosquitto (apt-get install mosquitto)")]
async fn nodes_reconnect_when_the_broker_restarts() {
    use std::sync::atomic::Ordering;
    let mut broker = Broker::start();
    let port = broker.port;
    let a = serve::start(node(&["synth:swipe"], &broker.url(), "a", &[])).await.expect("a starts");
    let c = serve::start(node(&["synth:idle"], &broker.url(), "c", &["a"])).await.expect("c starts");
    let mut ws = connect(c.addr).await;
    let before = remote_hands(&mut ws, "a", Duration::from_secs(30)).await.expect("a's hands before");
    broker.kill();
    let frames = c.hub.counters.frames.load(Ordering::Relaxed);
    tokio::time::sleep(Duration::from_secs(2)).await;
    assert!(c.hub.counters.frames.load(Ordering::Relaxed) > frames + 20, "c's engine ran on without the broker");
    let _broker = Broker::on(port);
    let after = remote_hands(&mut ws, "a", Duration::from_secs(30)).await.expect("a's hands after the restart");
    assert!(after["frame"].as_u64() > before["frame"].as_u64(), "new frames: {} then {}", before["frame"], after["frame"]);
    a.stop().await;
    c.stop().await;
}

/// `mqtts://`: two nodes reach a TLS-only broker, trusting the CA file that signed its
/// certificate (made here with openssl), and one serves the other's hands.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(not(touchless_mosquitto), ignore = "needs mosquitto (apt-get install mosquitto)")]
async fn nodes_meet_on_a_tls_broker_trusting_its_ca() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let sh = |args: &[&str]| {
        let out = Command::new("openssl").args(args).current_dir(d).output().expect("openssl runs");
        assert!(out.status.success(), "openssl {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    };
    sh(&[
        "req",
        "-x509",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-keyout",
        "ca.key",
        "-out",
        "ca.pem",
        "-days",
        "2",
        "-subj",
        "/CN=touchless test CA",
    ]);
    sh(&["req", "-newkey", "rsa:2048", "-nodes", "-keyout", "server.key", "-out", "server.csr", "-subj", "/CN=127.0.0.1"]);
    std::fs::write(d.join("san.ext"), "subjectAltName=IP:127.0.0.1\n").expect("write");
    sh(&[
        "x509",
        "-req",
        "-in",
        "server.csr",
        "-CA",
        "ca.pem",
        "-CAkey",
        "ca.key",
        "-CAcreateserial",
        "-out",
        "server.pem",
        "-days",
        "2",
        "-extfile",
        "san.ext",
    ]);
    let port = free_port();
    let conf = d.join("mosquitto.conf");
    let p = |f: &str| d.join(f).display().to_string();
    // Run as root (CI), mosquitto would switch to its own user, who cannot read the temporary
    // folder; `user` has no effect otherwise.
    let me = std::env::var("USER").unwrap_or_else(|_| "root".into());
    let text = format!(
        "user {me}\nlistener {port} 127.0.0.1\ncafile {}\ncertfile {}\nkeyfile {}\nallow_anonymous true\n",
        p("ca.pem"),
        p("server.pem"),
        p("server.key")
    );
    std::fs::write(&conf, text).expect("write");
    let _broker = Broker::run(port, &["-c", &conf.display().to_string()]);
    let url = format!("mqtts://127.0.0.1:{port}");
    let mut fa = node(&["synth:swipe"], &url, "a", &[]);
    let mut fc = node(&["synth:idle"], &url, "c", &["a"]);
    for f in [&mut fa, &mut fc] {
        if let Some(m) = f.server.mqtt.as_mut() {
            m.ca_file = Some(d.join("ca.pem"));
        }
    }
    let a = serve::start(fa).await.expect("a starts");
    let c = serve::start(fc).await.expect("c starts");
    let mut ws = connect(c.addr).await;
    assert!(remote_hands(&mut ws, "a", Duration::from_secs(30)).await.is_some(), "no hands from node a over TLS");
    a.stop().await;
    c.stop().await;
}

/// A client's `users` filter keeps those users of every node: of another node's two users it
/// gets the one it asked for, and nothing of the other.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(not(touchless_mosquitto), ignore = "needs mosquitto (apt-get install mosquitto)")]
async fn a_users_filter_applies_to_other_nodes_too() {
    use futures_util::SinkExt;
    let broker = Broker::start();
    let a = serve::start(node(&["synth:two-users:kinect"], &broker.url(), "a", &[])).await.expect("a starts");
    let c = serve::start(node(&["synth:idle"], &broker.url(), "c", &["a"])).await.expect("c starts");
    let mut ws = connect(c.addr).await;
    ws.send(Message::Text(r#"{"type":"subscribe","channels":["hands","touches"],"users":[1]}"#.into())).await.expect("send");
    let (mut kept, mut others) = (0, 0);
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(8) {
        let Ok(Some(Ok(Message::Text(t)))) = tokio::time::timeout(Duration::from_secs(1), ws.next()).await else { continue };
        let v: serde_json::Value = serde_json::from_str(t.as_str()).expect("JSON");
        let list = match v["type"].as_str() {
            Some("hands") => &v["hands"],
            Some("touches") => &v["touches"],
            _ => continue,
        };
        // No message stands for another node without saying which.
        assert!(v["source"].as_u64() < Some(1 << 16), "{v}");
        if v["node"] != "a" {
            continue;
        }
        for it in list.as_array().expect("list") {
            if it["user"] == 1 {
                kept += 1;
            } else {
                others += 1;
            }
        }
    }
    assert!(kept > 0, "no hand or touch of node a's user 1");
    assert_eq!(others, 0, "other users of node a got through the filter");
    a.stop().await;
    c.stop().await;
}
