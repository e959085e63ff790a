//! The latency `touchless serve` adds: from a frame leaving the engine (published on the hub)
//! to a WebSocket client on loopback having received its `hands` message, with 1, 100 and
//! 1000 clients connected at once. Prints the median and 99th percentile per client count.
//! Not criterion: the quantity is a distribution over messages, not a function's run time.
//!
//! `cargo bench --bench serve_latency [-- CLIENTS...] [replay|render]` (default 1 100 1000,
//! both sources). Also printed:
//! the server-side part (engine → written to each client's socket), from the server's
//! `touchless_send_latency_seconds` histogram, as the bucket bound the median and p99 fall in.
//! Each client measures 300 `hands` messages of the built-in `idle` script at 90 frames per
//! second (the load), from two sources in turn:
//! - `replay`: frames rendered beforehand and replayed from memory, as a camera delivers them
//!   (the engine thread only tracks), the server's own cost;
//! - `render`: `synth:idle:clean@90`, rendered live on the engine thread, which then keeps
//!   one of the two cores busy about half the time and competes with the transports.
//!
//! `io_cpu_ms/frame`: the CPU time of the server's runtime threads per frame (the transports;
//! with `CLIENT_THREADS` unset the clients' reading is in it too).
//!
//! Environment: `TOUCHLESS_BENCH_MESSAGES` (messages per client, default 300, more for a
//! profile), `CLIENT_THREADS` (default 0: the clients share the server's two-thread runtime;
//! N: they run on a runtime of their own, as browsers are processes of their own), `CLIENT=lean`
//! (minimal raw-TCP WebSocket readers instead of tokio-tungstenite clients, to tell the
//! server's cost from the clients').

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use futures_util::StreamExt;
use tokio_tungstenite::tungstenite::Message;
use touchless::depth::DepthFrame;
use touchless::serve::{self, hub::DONE_RING, ServeFile};
use touchless::source::{self, Source, SourceError, SourceInfo};

const SPEC: &str = "synth:idle:clean@90";

/// Frames rendered once, played from memory in a loop.
#[derive(Clone)]
struct Replay {
    info: SourceInfo,
    frames: Vec<(DepthFrame, f64)>,
    i: usize,
    lap_ms: f64,
    laps: u64,
}

impl Replay {
    fn new(n: usize) -> Replay {
        let mut live = source::open(SPEC, true).expect("synthetic source");
        let info = live.info().clone();
        let frames: Vec<(DepthFrame, f64)> = (0..n)
            .map(|_| {
                let mut f = DepthFrame::new(info.width, info.height, 1.0);
                let t = live.next(&mut f).ok().flatten().unwrap_or(0.0);
                (f, t)
            })
            .collect();
        let lap_ms = n as f64 * 1000.0 / info.fps.max(1.0);
        Replay { info, frames, i: 0, lap_ms, laps: 0 }
    }
}

impl Source for Replay {
    fn info(&self) -> &SourceInfo {
        &self.info
    }
    fn next(&mut self, out: &mut DepthFrame) -> Result<Option<f64>, SourceError> {
        if self.i >= self.frames.len() {
            self.i = 0;
            self.laps += 1;
        }
        let (f, t) = &self.frames[self.i];
        out.reset(f.width, f.height, f.scale_mm);
        out.raw.copy_from_slice(&f.raw);
        self.i += 1;
        Ok(Some(self.laps as f64 * self.lap_ms + t))
    }
}

fn frame_of(text: &str) -> Option<u64> {
    let i = text.find("\"frame\":")? + 8;
    let rest = &text[i..];
    let end = rest.find(|c: char| !c.is_ascii_digit()).unwrap_or(rest.len());
    rest[..end].parse().ok()
}

/// A minimal WebSocket reader on a raw TCP stream: the handshake, then unmasked server
/// frames parsed in place from one reused buffer (no copy, no UTF-8 check, no allocation per
/// message), so that the client's own cost on the shared cores is as small as a client's can
/// be. Records the latency of each `hands` message when the read that completes it returns.
async fn lean_client(addr: std::net::SocketAddr, hub: Arc<touchless::serve::hub::Hub>, per_client: usize) -> Vec<f64> {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let mut s = loop {
        match tokio::net::TcpStream::connect(addr).await {
            Ok(s) => break s,
            Err(_) => tokio::time::sleep(Duration::from_millis(5)).await,
        }
    };
    let _ = s.set_nodelay(true);
    let req = format!(
        "GET /ws HTTP/1.1\r\nHost: {addr}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
    );
    if s.write_all(req.as_bytes()).await.is_err() {
        return Vec::new();
    }
    let mut buf = vec![0u8; 1 << 16];
    let (mut have, mut at) = (0usize, None);
    // The response head.
    while at.is_none() {
        match s.read(&mut buf[have..]).await {
            Ok(0) | Err(_) => return Vec::new(),
            Ok(k) => have += k,
        }
        at = buf[..have].windows(4).position(|w| w == b"\r\n\r\n").map(|i| i + 4);
    }
    let mut start = at.unwrap_or(0);
    let mut mine = Vec::with_capacity(per_client);
    let until = tokio::time::Instant::now() + Duration::from_secs(60 + per_client as u64 / 30);
    while mine.len() < per_client {
        // Parse every whole frame in buf[start..have].
        loop {
            let b = &buf[start..have];
            if b.len() < 2 {
                break;
            }
            let (len, head) = match b[1] & 0x7f {
                126 if b.len() >= 4 => (u16::from_be_bytes([b[2], b[3]]) as usize, 4),
                127 if b.len() >= 10 => (u64::from_be_bytes(b[2..10].try_into().unwrap_or([0; 8])) as usize, 10),
                126 | 127 => break,
                l => (l as usize, 2),
            };
            if b.len() < head + len {
                break;
            }
            let payload = &b[head..head + len];
            if b[0] & 0x0f == 1 && payload.starts_with(b"{\"type\":\"hands\"") {
                if let Some(f) = std::str::from_utf8(&payload[..payload.len().min(80)]).ok().and_then(frame_of) {
                    let now = hub.started.elapsed().as_nanos() as u64;
                    let done = hub.done_ns[f as usize % DONE_RING].load(Ordering::Relaxed);
                    if done > 0 && now >= done {
                        mine.push((now - done) as f64 / 1e6);
                    }
                }
            }
            start += head + len;
        }
        // Keep the unparsed tail at the front.
        buf.copy_within(start..have, 0);
        have -= start;
        start = 0;
        if have == buf.len() {
            buf.resize(buf.len() * 2, 0);
        }
        match tokio::time::timeout_at(until, s.read(&mut buf[have..])).await {
            Ok(Ok(k)) if k > 0 => have += k,
            _ => break,
        }
    }
    mine
}

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let counts = if args.is_empty() { vec![1, 100, 1000] } else { args };
    let picked: Vec<String> = std::env::args().skip(1).filter(|a| a == "replay" || a == "render").collect();
    let kinds: Vec<&str> = ["replay", "render"].into_iter().filter(|k| picked.is_empty() || picked.iter().any(|p| p == k)).collect();
    // Messages each client measures (`TOUCHLESS_BENCH_MESSAGES`, default 300).
    let per_client: usize = std::env::var("TOUCHLESS_BENCH_MESSAGES").ok().and_then(|v| v.parse().ok()).unwrap_or(300);
    let replay = kinds.contains(&"replay").then(|| Replay::new(180));
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).thread_name("server-io").enable_all().build().expect("runtime");
    println!(
        "{:>8} {:>8} {:>10} {:>12} {:>12} {:>16} {:>16} {:>10} {:>10} {:>14}",
        "source", "clients", "messages", "median_ms", "p99_ms", "sent_median_ms", "sent_p99_ms", "dropped", "fps", "io_cpu_ms/frame"
    );
    // Clients on their own runtime (CLIENT_THREADS, 0 = the server's), as a browser is its own process.
    // CLIENT=lean: minimal raw-TCP WebSocket readers instead of tokio-tungstenite clients.
    let lean = std::env::var("CLIENT").is_ok_and(|c| c == "lean");
    let ct: usize = std::env::var("CLIENT_THREADS").ok().and_then(|v| v.parse().ok()).unwrap_or(0);
    let crt = (ct > 0).then(|| {
        tokio::runtime::Builder::new_multi_thread().worker_threads(ct).thread_name("client-io").enable_all().build().expect("runtime")
    });
    let clients_handle = crt.as_ref().map(|r| r.handle().clone()).unwrap_or_else(|| rt.handle().clone());
    for (name, n) in kinds.into_iter().flat_map(|s| counts.iter().map(move |&n| (s, n))) {
        let replay = replay.clone();
        let clients = clients_handle.clone();
        rt.block_on(async move {
            let mut file = ServeFile::default();
            file.server.leap = None;
            file.server.sources = vec![SPEC.into()];
            file.server.http = "127.0.0.1:0".into();
            file.server.tuio.clear();
            file.server.client_queue_frames = 64;
            let running = if name == "replay" {
                serve::start_with_sources(file, vec![Box::new(replay.expect("replay frames"))]).await
            } else {
                serve::start(file).await
            }
            .expect("server");
            let addr = running.addr;
            let hub = running.hub.clone();
            let lat = Arc::new(std::sync::Mutex::new(Vec::<f64>::new()));
            let mut tasks = Vec::new();
            for _ in 0..n {
                let (hub, lat) = (hub.clone(), lat.clone());
                if lean {
                    tasks.push(clients.spawn(async move {
                        let mine = lean_client(addr, hub, per_client).await;
                        if let Ok(mut l) = lat.lock() {
                            l.extend(mine);
                        }
                    }));
                    continue;
                }
                let (mut ws, _) = loop {
                    // A 4 KiB read buffer, as the server's (tungstenite zeroes the whole
                    // buffer on every read; its 128 KiB default costs more than the read).
                    let cfg = tokio_tungstenite::tungstenite::protocol::WebSocketConfig::default().read_buffer_size(4096);
                    match tokio_tungstenite::connect_async_with_config(format!("ws://{addr}/ws"), Some(cfg), true).await {
                        Ok(c) => break c,
                        Err(_) => tokio::time::sleep(Duration::from_millis(5)).await,
                    }
                };
                tasks.push(clients.spawn(async move {
                    let mut mine = Vec::new();
                    let until = tokio::time::Instant::now() + Duration::from_secs(60 + per_client as u64 / 30);
                    while let Ok(Some(Ok(m))) = tokio::time::timeout_at(until, ws.next()).await {
                        let now = hub.started.elapsed().as_nanos() as u64;
                        if let Message::Text(t) = m {
                            if !t.as_str().starts_with("{\"type\":\"hands\"") {
                                continue;
                            }
                            if let Some(f) = frame_of(t.as_str()) {
                                let done = hub.done_ns[f as usize % DONE_RING].load(Ordering::Relaxed);
                                if done > 0 && now >= done {
                                    mine.push((now - done) as f64 / 1e6);
                                }
                            }
                        }
                        if mine.len() >= per_client {
                            break;
                        }
                    }
                    if let Ok(mut l) = lat.lock() {
                        l.extend(mine);
                    }
                }));
            }
            hub.counters.send_latency.reset();
            let f0 = hub.counters.frames.load(Ordering::Relaxed);
            let (t0, cpu0) = (std::time::Instant::now(), io_cpu_ms());
            for t in tasks {
                let _ = t.await;
            }
            let frames = (hub.counters.frames.load(Ordering::Relaxed) - f0) as f64;
            let fps = frames / t0.elapsed().as_secs_f64();
            let io_ms = (io_cpu_ms() - cpu0) / frames.max(1.0);
            let mut v = lat.lock().map(|l| l.clone()).unwrap_or_default();
            v.sort_by(f64::total_cmp);
            let q = |p: f64| v.get(((v.len() as f64 - 1.0) * p).round() as usize).copied().unwrap_or(f64::NAN);
            // Server side: engine → written to the socket (histogram bucket bounds).
            let sl = &hub.counters.send_latency;
            let sq = |p: f64| sl.quantile_us(p).map_or(f64::NAN, |u| u as f64 / 1000.0);
            println!(
                "{:>8} {:>8} {:>10} {:>12.3} {:>12.3} {:>16} {:>16} {:>10} {:>10.1} {:>14.3}",
                name,
                n,
                v.len(),
                q(0.5),
                q(0.99),
                format!("<= {:.2}", sq(0.5)),
                format!("<= {:.2}", sq(0.99)),
                hub.counters.dropped_messages.load(Ordering::Relaxed),
                fps,
                io_ms
            );
            running.stop().await;
        });
    }
}

/// CPU time (ms, user and system) the server's runtime threads (`server-io`: the transports,
/// and the clients too unless `CLIENT_THREADS` gives them their own) have used, from
/// `/proc/self/task/*/stat` (clock ticks of 10 ms, the kernel's usual USER_HZ).
fn io_cpu_ms() -> f64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else { return f64::NAN };
    let mut ticks = 0u64;
    for t in tasks.flatten() {
        let comm = std::fs::read_to_string(t.path().join("comm")).unwrap_or_default();
        if !comm.starts_with("server-io") {
            continue;
        }
        let stat = std::fs::read_to_string(t.path().join("stat")).unwrap_or_default();
        // Fields after the parenthesised name: state is the 3rd field, utime the 14th, stime the 15th.
        let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
        let f: Vec<&str> = rest.split_whitespace().collect();
        ticks += f.get(11).and_then(|v| v.parse::<u64>().ok()).unwrap_or(0) + f.get(12).and_then(|v| v.parse::<u64>().ok()).unwrap_or(0);
    }
    ticks as f64 * 10.0
}
