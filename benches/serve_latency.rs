//! The latency `touchless serve` adds, beside the floor under it, in one run: from a frame
//! leaving the engine (published on the hub) to a WebSocket client on loopback having
//! received its `hands` message, with 1, 100 and 1000 clients connected at once. Prints the
//! median and 99th percentile per client count and source, for every run, then a summary:
//! the median over the runs, their spread, and the server's ratio to the floor.
//! Not criterion: the quantity is a distribution over messages, not a function's run time.
//!
//! `cargo bench --bench serve_latency [-- CLIENTS...] [floor|replay|render]...` (default
//! 1 100 1000, all three). Each client measures 300 `hands` messages at 90 frames per second:
//! - `floor`: no server. One plain thread writes each frame, a WebSocket text message of the
//!   size the server's frames have (hands and touches), to each socket in turn: what this
//!   machine's loopback gives, which a server can only add to;
//! - `replay`: the built-in `idle` script's frames, rendered beforehand and replayed from
//!   memory as a camera delivers them (the engine thread only tracks): the server's own cost;
//! - `render`: `synth:idle:clean@90`, rendered live on the engine thread, which then keeps
//!   one core busy about half the time and competes with the transports.
//!
//! The clients are the same minimal readers in all three: the handshake, then frames parsed
//! in place from one reused buffer, answering the server's Pings.
//!
//! Where the machine has two cores or more, the writing side (the floor's thread; the
//! server's runtime and engine) runs on the first core and the clients on the second, so
//! the writer never shares a core with the readers. Each count's first run is a warm-up,
//! not reported.
//!
//! Also printed: the server-side part (engine → written to each client's socket), from the
//! server's `touchless_send_latency_seconds` histogram, as the bucket bound the median and
//! p99 fall in; `io_cpu_ms/frame`, the transports' CPU time per frame: the server's runtime
//! threads', plus the median time its engine thread spends publishing a frame (encoding the
//! messages and writing them to the `/ws` clients, which never waits), or the floor's writer
//! thread's; `client_ms/frame`, the clients' thread's.
//!
//! Environment: `TOUCHLESS_BENCH_MESSAGES` (messages per client, default 300),
//! `TOUCHLESS_BENCH_RUNS` (runs per count and source after the warm-up, default 3),
//! `PIN=0` (no core pinning).

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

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

/// When frame `f` left its writer, if known: the latency clock of one run.
type Clock = Arc<dyn Fn(u64) -> Option<f64> + Send + Sync>;

/// What one client measured: latencies (ms), and bytes and `hands` messages received.
#[derive(Default)]
struct Got {
    lat: Vec<f64>,
    bytes: usize,
    frames: usize,
}

/// A minimal WebSocket reader on a raw TCP stream: the handshake, then unmasked server
/// frames parsed in place from one reused buffer (no copy, no UTF-8 check, no allocation per
/// message), so that the client's own cost on the shared cores is as small as a client's can
/// be. Answers Pings (with a zero mask). Records the latency of each `hands` message when
/// the read that completes it returns.
async fn lean_client(addr: std::net::SocketAddr, clock: Clock, per_client: usize) -> Got {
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
    let mut got = Got::default();
    if s.write_all(req.as_bytes()).await.is_err() {
        return got;
    }
    let mut buf = vec![0u8; 1 << 16];
    let (mut have, mut at) = (0usize, None);
    // The response head.
    while at.is_none() {
        match s.read(&mut buf[have..]).await {
            Ok(0) | Err(_) => return got,
            Ok(k) => have += k,
        }
        at = buf[..have].windows(4).position(|w| w == b"\r\n\r\n").map(|i| i + 4);
    }
    let mut start = at.unwrap_or(0);
    got.lat.reserve(per_client);
    let mut pongs: Vec<u8> = Vec::new();
    let until = tokio::time::Instant::now() + Duration::from_secs(60 + per_client as u64 / 30);
    while got.lat.len() < per_client {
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
            got.bytes += head + len;
            if b[0] & 0x0f == 9 && len < 126 {
                pongs.extend_from_slice(&[0x8a, 0x80 | len as u8, 0, 0, 0, 0]);
                pongs.extend_from_slice(payload);
            }
            if b[0] & 0x0f == 1 && payload.starts_with(b"{\"type\":\"hands\"") {
                got.frames += 1;
                if let Some(f) = std::str::from_utf8(&payload[..payload.len().min(80)]).ok().and_then(frame_of) {
                    if let Some(ms) = clock(f) {
                        got.lat.push(ms);
                    }
                }
            }
            start += head + len;
        }
        if !pongs.is_empty() {
            if s.write_all(&pongs).await.is_err() {
                break;
            }
            pongs.clear();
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
    got
}

/// One run's figures.
#[derive(Clone, Copy, Default)]
struct Row {
    median: f64,
    p99: f64,
    sent_median: f64,
    sent_p99: f64,
    messages: usize,
    dropped: u64,
    fps: f64,
    io_ms: f64,
    /// CPU time per frame of the clients' thread.
    client_ms: f64,
    /// Bytes per frame a client received.
    frame_bytes: usize,
}

fn quantiles(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v.get(((v.len() as f64 - 1.0) * p).round() as usize).copied().unwrap_or(f64::NAN);
    (q(0.5), q(0.99))
}

/// Gather the clients' figures.
async fn collect(tasks: Vec<tokio::task::JoinHandle<Got>>) -> (Vec<f64>, usize) {
    let (mut lat, mut bytes, mut frames) = (Vec::new(), 0, 0);
    for t in tasks {
        if let Ok(g) = t.await {
            lat.extend(g.lat);
            bytes += g.bytes;
            frames += g.frames;
        }
    }
    (lat, bytes / frames.max(1))
}

/// The floor: a plain thread writing a `frame_bytes` WebSocket text message per frame to
/// each of `n` sockets in turn, 90 times a second, to the same clients as the server's.
fn floor_run(n: usize, frame_bytes: usize, per_client: usize, clients: &tokio::runtime::Handle) -> Row {
    use std::io::{Read, Write};
    let epoch = std::time::Instant::now();
    let ring: Arc<Vec<std::sync::atomic::AtomicU64>> = Arc::new((0..DONE_RING).map(|_| Default::default()).collect());
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let addr = listener.local_addr().expect("addr");
    let r = ring.clone();
    let clock: Clock = Arc::new(move |f| {
        let done = r[f as usize % DONE_RING].load(Ordering::Relaxed);
        let now = epoch.elapsed().as_nanos() as u64;
        (done > 0 && now >= done).then(|| (now - done) as f64 / 1e6)
    });
    let tasks: Vec<_> = (0..n).map(|_| clients.spawn(lean_client(addr, clock.clone(), per_client))).collect();
    let mut socks: Vec<std::net::TcpStream> = (0..n)
        .filter_map(|_| {
            let (mut s, _) = listener.accept().ok()?;
            s.set_nodelay(true).ok()?;
            let mut head = Vec::new();
            let mut b = [0u8; 512];
            while !head.windows(4).any(|w| w == b"\r\n\r\n") {
                let k = s.read(&mut b).ok().filter(|&k| k > 0)?;
                head.extend_from_slice(&b[..k]);
            }
            s.write_all(b"HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\r\n").ok()?;
            Some(s)
        })
        .collect();
    std::thread::sleep(Duration::from_millis(300));
    let body = frame_bytes.saturating_sub(4).max(64);
    let mut msg = vec![b' '; 4 + body];
    msg[..4].copy_from_slice(&[0x81, 126, (body >> 8) as u8, body as u8]);
    let period = Duration::from_secs_f64(1.0 / 90.0);
    let frames = per_client as u64 + 30;
    let start = std::time::Instant::now();
    let (cpu0, client0) = (thread_cpu_ms(), threads_cpu_ms("client-io"));
    for f in 1..=frames {
        let text = format!("{{\"type\":\"hands\",\"frame\":{f},\"pad\":\"");
        msg[4..4 + text.len()].copy_from_slice(text.as_bytes());
        ring[f as usize % DONE_RING].store(epoch.elapsed().as_nanos() as u64, Ordering::Relaxed);
        socks.retain_mut(|s| s.write_all(&msg).is_ok());
        if let Some(wait) = (start + period * f as u32).checked_duration_since(std::time::Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    let fps = frames as f64 / start.elapsed().as_secs_f64();
    let io_ms = (thread_cpu_ms() - cpu0) / frames as f64;
    drop(socks);
    let (lat, bytes) = clients.block_on(collect(tasks));
    let client_ms = (threads_cpu_ms("client-io") - client0) / frames as f64;
    let (median, p99) = quantiles(lat.clone());
    Row {
        median,
        p99,
        sent_median: f64::NAN,
        sent_p99: f64::NAN,
        messages: lat.len(),
        dropped: 0,
        fps,
        io_ms,
        client_ms,
        frame_bytes: bytes,
    }
}

/// The server, fed by `replay` frames or rendering live, to `n` clients.
fn server_run(rt: &tokio::runtime::Runtime, replay: Option<Replay>, n: usize, per_client: usize, clients: &tokio::runtime::Handle) -> Row {
    let clients = clients.clone();
    rt.block_on(async move {
        let mut file = ServeFile::default();
        file.server.leap = None;
        file.server.sources = vec![SPEC.into()];
        file.server.http = "127.0.0.1:0".into();
        file.server.tuio.clear();
        file.server.client_queue_frames = 64;
        let running = match replay {
            Some(r) => serve::start_with_sources(file, vec![Box::new(r)]).await,
            None => serve::start(file).await,
        }
        .expect("server");
        let hub = running.hub.clone();
        let h = hub.clone();
        let clock: Clock = Arc::new(move |f| {
            let now = h.started.elapsed().as_nanos() as u64;
            let done = h.done_ns[f as usize % DONE_RING].load(Ordering::Relaxed);
            (done > 0 && now >= done).then(|| (now - done) as f64 / 1e6)
        });
        let tasks: Vec<_> = (0..n).map(|_| clients.spawn(lean_client(running.addr, clock.clone(), per_client))).collect();
        hub.counters.send_latency.reset();
        let f0 = hub.counters.frames.load(Ordering::Relaxed);
        let d0 = hub.counters.dropped_messages.load(Ordering::Relaxed);
        let (t0, cpu0, client0) = (std::time::Instant::now(), io_cpu_ms(), threads_cpu_ms("client-io"));
        let (lat, bytes) = collect(tasks).await;
        let frames = (hub.counters.frames.load(Ordering::Relaxed) - f0) as f64;
        let client_ms = (threads_cpu_ms("client-io") - client0) / frames.max(1.0);
        let fps = frames / t0.elapsed().as_secs_f64();
        // The engine thread's part: encoding and writing, which never waits on a socket, so
        // its time is CPU time.
        let publish_ms = hub.sources.lock().ok().and_then(|s| s.first().map(|s| s.publish_ms)).unwrap_or(0.0);
        let io_ms = (io_cpu_ms() - cpu0) / frames.max(1.0) + publish_ms;
        let (median, p99) = quantiles(lat.clone());
        // Server side: engine → written to the socket (histogram bucket bounds).
        let sl = &hub.counters.send_latency;
        let sq = |p: f64| sl.quantile_us(p).map_or(f64::NAN, |u| u as f64 / 1000.0);
        let dropped = hub.counters.dropped_messages.load(Ordering::Relaxed) - d0;
        running.stop().await;
        Row {
            median,
            p99,
            sent_median: sq(0.5),
            sent_p99: sq(0.99),
            messages: lat.len(),
            dropped,
            fps,
            io_ms,
            client_ms,
            frame_bytes: bytes,
        }
    })
}

/// Keep the calling thread (and threads it starts later) on one core.
fn pin(core: usize) {
    use nix::sched::{sched_setaffinity, CpuSet};
    let mut set = CpuSet::new();
    if set.set(core).is_ok() {
        let _ = sched_setaffinity(nix::unistd::Pid::from_raw(0), &set);
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let counts: Vec<usize> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let counts = if counts.is_empty() { vec![1, 100, 1000] } else { counts };
    let picked: Vec<&str> = ["floor", "replay", "render"].into_iter().filter(|k| args.iter().any(|a| a == k)).collect();
    let kinds = if picked.is_empty() { vec!["floor", "replay", "render"] } else { picked };
    let env = |k: &str, d: usize| std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d);
    let per_client = env("TOUCHLESS_BENCH_MESSAGES", 300);
    let runs = env("TOUCHLESS_BENCH_RUNS", 3).max(1);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let pinned = cores >= 2 && std::env::var("PIN").map_or(true, |v| v != "0");
    if pinned {
        // This thread starts the floor's writer and the server's engine: they keep core 0.
        pin(0);
    }
    let replay = Replay::new(180);
    // The server's runtime: a worker per core it may use.
    let mut b = tokio::runtime::Builder::new_multi_thread();
    b.worker_threads(if pinned { 1 } else { 2 }).thread_name("server-io").enable_all();
    if pinned {
        b.on_thread_start(|| pin(0));
    }
    let rt = b.build().expect("runtime");
    let mut cb = tokio::runtime::Builder::new_multi_thread();
    cb.worker_threads(if pinned { 1 } else { 2 }).thread_name("client-io").enable_all();
    if pinned {
        cb.on_thread_start(|| pin(1));
    }
    let crt = cb.build().expect("client runtime");
    println!(
        "cores {cores}, {}; {runs} runs after a warm-up; {per_client} messages per client",
        if pinned { "writers on core 0, clients on core 1" } else { "not pinned" }
    );
    println!(
        "{:>8} {:>8} {:>4} {:>10} {:>10} {:>10} {:>14} {:>14} {:>9} {:>7} {:>15} {:>15} {:>8}",
        "source",
        "clients",
        "run",
        "messages",
        "median_ms",
        "p99_ms",
        "sent_median_ms",
        "sent_p99_ms",
        "dropped",
        "fps",
        "io_cpu_ms/frame",
        "client_ms/frame",
        "bytes"
    );
    let mut summary: Vec<(&str, usize, Vec<Row>)> = Vec::new();
    for &n in &counts {
        // The server's bytes per frame, for the floor to write as much.
        let mut frame_bytes = 2000;
        for run in 0..=runs {
            for &kind in &kinds {
                let row = match kind {
                    "floor" => floor_run(n, frame_bytes, per_client, crt.handle()),
                    "replay" => server_run(&rt, Some(replay.clone()), n, per_client, crt.handle()),
                    _ => server_run(&rt, None, n, per_client, crt.handle()),
                };
                if kind != "floor" && row.frame_bytes > 0 {
                    frame_bytes = row.frame_bytes;
                }
                let label = if run == 0 { "warm".to_string() } else { run.to_string() };
                println!(
                    "{:>8} {:>8} {:>4} {:>10} {:>10.3} {:>10.3} {:>14} {:>14} {:>9} {:>7.1} {:>15.3} {:>15.3} {:>8}",
                    kind,
                    n,
                    label,
                    row.messages,
                    row.median,
                    row.p99,
                    format!("<= {:.2}", row.sent_median),
                    format!("<= {:.2}", row.sent_p99),
                    row.dropped,
                    row.fps,
                    row.io_ms,
                    row.client_ms,
                    row.frame_bytes
                );
                if run > 0 {
                    match summary.iter_mut().find(|(k, c, _)| *k == kind && *c == n) {
                        Some((_, _, rows)) => rows.push(row),
                        None => summary.push((kind, n, vec![row])),
                    }
                }
            }
        }
    }
    print_summary(&summary);
}

/// Per count and source: the median over the runs, their range, and the ratio to the
/// floor's median over the runs.
fn print_summary(summary: &[(&str, usize, Vec<Row>)]) {
    let med = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    let range = |v: &[f64]| {
        let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        format!("{lo:.3}-{hi:.3}")
    };
    println!("\nsummary (median of the runs, range, ratio to the floor's):");
    println!(
        "{:>8} {:>8} {:>10} {:>14} {:>7} {:>10} {:>14} {:>7} {:>15} {:>9}",
        "source", "clients", "median_ms", "range", "x floor", "p99_ms", "range", "x floor", "io_cpu_ms/frame", "dropped"
    );
    for (kind, n, rows) in summary {
        let m: Vec<f64> = rows.iter().map(|r| r.median).collect();
        let p: Vec<f64> = rows.iter().map(|r| r.p99).collect();
        let floor = summary.iter().find(|(k, c, _)| *k == "floor" && c == n).map(|(_, _, r)| r);
        let fm = floor.map_or(f64::NAN, |r| med(r.iter().map(|r| r.median).collect()));
        let fp = floor.map_or(f64::NAN, |r| med(r.iter().map(|r| r.p99).collect()));
        let (mm, pm) = (med(m.clone()), med(p.clone()));
        let io = med(rows.iter().map(|r| r.io_ms).collect());
        let dropped: u64 = rows.iter().map(|r| r.dropped).sum();
        println!(
            "{:>8} {:>8} {:>10.3} {:>14} {:>7.2} {:>10.3} {:>14} {:>7.2} {:>15.3} {:>9}",
            kind,
            n,
            mm,
            range(&m),
            mm / fm,
            pm,
            range(&p),
            pm / fp,
            io,
            dropped
        );
    }
}

/// CPU time (ms, user and system) this thread has used (the floor's writer).
fn thread_cpu_ms() -> f64 {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap_or_default();
    stat_ticks(&stat) as f64 * 10.0
}

/// utime + stime of a `/proc/.../stat` line, in clock ticks.
fn stat_ticks(stat: &str) -> u64 {
    // Fields after the parenthesised name: state is the 3rd field, utime the 14th, stime the 15th.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    f.get(11).and_then(|v| v.parse::<u64>().ok()).unwrap_or(0) + f.get(12).and_then(|v| v.parse::<u64>().ok()).unwrap_or(0)
}

/// CPU time (ms, user and system) the server's runtime threads (`server-io`: the
/// transports) have used, from `/proc/self/task/*/stat` (clock ticks of 10 ms, the kernel's
/// usual USER_HZ).
fn io_cpu_ms() -> f64 {
    threads_cpu_ms("server-io")
}

/// CPU time (ms) of the threads whose name starts with `prefix`.
fn threads_cpu_ms(prefix: &str) -> f64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else { return f64::NAN };
    let mut ticks = 0u64;
    for t in tasks.flatten() {
        let comm = std::fs::read_to_string(t.path().join("comm")).unwrap_or_default();
        if !comm.starts_with(prefix) {
            continue;
        }
        ticks += stat_ticks(&std::fs::read_to_string(t.path().join("stat")).unwrap_or_default());
    }
    ticks as f64 * 10.0
}
