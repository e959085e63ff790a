//! End-to-end latency across nodes: from a frame leaving node A's engine to a WebSocket client
//! of node B having its `hands` message, through a Mosquitto broker on loopback; beside it, in
//! the same run, the broker's own round trip for a plain MQTT client (publish, receive its own
//! message back). Prints the median and 99th percentile of each.
//!
//! `cargo bench --bench mqtt_latency` (needs `/usr/sbin/mosquitto`; `MESSAGES`, default 600).
//! Not criterion: the quantity is a distribution over messages.

use std::process::{Command, Stdio};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use futures_util::StreamExt;
use rumqttc::{AsyncClient, Event, MqttOptions, Packet, QoS};
use tokio_tungstenite::tungstenite::Message;
use touchless::serve::{self, hub::DONE_RING, mqtt::MqttConfig, ServeFile};

fn node(source: &str, url: &str, name: &str, subscribe: &[&str]) -> ServeFile {
    let mut file = ServeFile::default();
    file.server.leap = None;
    file.server.sources = vec![source.into()];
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

fn quantiles(mut v: Vec<f64>) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
    (q(0.5), q(0.99))
}

/// The broker's own round trip: a message published and received back by one client.
async fn broker_rtt(port: u16, n: usize) -> Vec<f64> {
    let (client, mut events) = AsyncClient::new(MqttOptions::new("rtt", "127.0.0.1", port), 64);
    client.subscribe("bench/rtt", QoS::AtMostOnce).await.expect("subscribe");
    // Wait for the subscription to take.
    while !matches!(events.poll().await, Ok(Event::Incoming(Packet::SubAck(_)))) {}
    let t0 = Instant::now();
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let sent = t0.elapsed().as_nanos() as u64;
        client.publish("bench/rtt", QoS::AtMostOnce, false, sent.to_be_bytes().to_vec()).await.expect("publish");
        loop {
            if let Ok(Event::Incoming(Packet::Publish(p))) = events.poll().await {
                let s = u64::from_be_bytes(p.payload[..8].try_into().unwrap_or([0; 8]));
                out.push((t0.elapsed().as_nanos() as u64 - s) as f64 / 1e6);
                break;
            }
        }
        // The frames' own pace, about 90 per second.
        tokio::time::sleep(Duration::from_millis(11)).await;
    }
    out
}

fn main() {
    let n: usize = std::env::var("MESSAGES").ok().and_then(|s| s.parse().ok()).unwrap_or(600);
    let port = std::net::TcpListener::bind("127.0.0.1:0").expect("bind").local_addr().expect("addr").port();
    let mut broker = Command::new("/usr/sbin/mosquitto")
        .args(["-p", &port.to_string()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("mosquitto (apt-get install mosquitto)");
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        std::thread::sleep(Duration::from_millis(50));
    }
    let url = format!("mqtt://127.0.0.1:{port}");
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().expect("runtime");
    rt.block_on(async {
        let a = serve::start(node("synth:idle:clean@90", &url, "a", &[])).await.expect("a");
        let b = serve::start(node("synth:idle:clean@90", &url, "b", &["a"])).await.expect("b");
        let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{}/ws", b.addr)).await.expect("ws");
        let mut e2e = Vec::with_capacity(n);
        while e2e.len() < n {
            let t = match ws.next().await {
                Some(Ok(Message::Text(t))) => t,
                Some(Ok(_)) => continue, // the pacing's Pings
                _ => break,
            };
            let v: serde_json::Value = serde_json::from_str(t.as_str()).expect("JSON");
            if v["type"] != "hands" || v["node"] != "a" {
                continue;
            }
            let Some(f) = v["frame"].as_u64() else { continue };
            let now = a.hub.started.elapsed().as_nanos() as u64;
            let done = a.hub.done_ns[f as usize % DONE_RING].load(Ordering::Relaxed);
            if done > 0 && now >= done {
                e2e.push((now - done) as f64 / 1e6);
            }
        }
        let rtt = broker_rtt(port, n).await;
        let (m, p) = quantiles(e2e);
        println!("node A engine → broker → node B → WebSocket client: median {m:.3} ms, p99 {p:.3} ms ({n} frames)");
        let (m, p) = quantiles(rtt);
        println!("broker round trip (plain MQTT client, publish → own message back): median {m:.3} ms, p99 {p:.3} ms");
        let dropped = a.hub.counters.mqtt_dropped.load(Ordering::Relaxed);
        println!("messages dropped at node A's MQTT queue: {dropped}");
        a.stop().await;
        b.stop().await;
    });
    let _ = broker.kill();
    let _ = broker.wait();
}
