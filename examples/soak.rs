//! A soak test of a running `touchless serve`: many clients connecting and leaving for a
//! long time, in every way a public installation sees (well-behaved, vanishing mid-stream,
//! stalled, hostile), while the server's memory, open files and threads are sampled.
//!
//! `cargo run --release --example soak -- PID [ADDR] [SECONDS] [CLIENTS]`
//! (defaults 127.0.0.1:6450, 120 s, 40 concurrent client loops). Prints one line per
//! sample and a summary; exits non-zero when the server died or stopped answering.

use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use tokio::io::AsyncWriteExt;
use tokio_tungstenite::tungstenite::Message;

fn proc_stat(pid: u32) -> Option<(u64, usize, usize)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let field =
        |k: &str| status.lines().find(|l| l.starts_with(k)).and_then(|l| l.split_whitespace().nth(1)).and_then(|v| v.parse::<u64>().ok());
    let rss_kb = field("VmRSS:")?;
    let threads = field("Threads:")? as usize;
    let fds = std::fs::read_dir(format!("/proc/{pid}/fd")).ok()?.count();
    Some((rss_kb, fds, threads))
}

#[derive(Default, Clone, Copy)]
struct Tally {
    sessions: u64,
    messages: u64,
    error_replies: u64,
    failures: u64,
}

type Ws = tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// Read `n` messages, each within 5 s.
async fn read(ws: &mut Ws, n: usize) -> Result<u64, String> {
    let mut got = 0u64;
    while (got as usize) < n {
        match tokio::time::timeout(Duration::from_secs(5), ws.next()).await {
            Ok(Some(Ok(_))) => got += 1,
            Ok(other) => return Err(format!("stream ended: {other:?}")),
            Err(_) => return Err("no message for 5 s".into()),
        }
    }
    Ok(got)
}

async fn session(addr: &str, kind: u64, t: &mut Tally) -> Result<(), String> {
    let path = if kind % 7 == 6 { "tuio" } else { "ws" };
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/{path}")).await.map_err(|e| format!("connect: {e}"))?;
    t.sessions += 1;
    match kind % 7 {
        // Well-behaved: read, close.
        0 | 1 => {
            t.messages += read(&mut ws, 60).await?;
            let _ = ws.close(None).await;
        }
        // Vanishes mid-stream (a browser tab killed): drop the socket without a close.
        2 => {
            t.messages += read(&mut ws, 20).await?;
            drop(ws);
        }
        // Stalls: never reads for a while (the server must drop it, not queue without bound).
        3 => {
            tokio::time::sleep(Duration::from_secs(6)).await;
            drop(ws);
        }
        // Hostile: malformed, binary and oversized messages; each gets an error reply and the
        // connection stays.
        4 => {
            t.messages += read(&mut ws, 5).await?;
            ws.send(Message::Text("{not json".into())).await.map_err(|e| e.to_string())?;
            ws.send(Message::Binary(vec![0u8; 64].into())).await.map_err(|e| e.to_string())?;
            ws.send(Message::Text(r#"{"type":"subscribe","channels":["nope"]}"#.into())).await.map_err(|e| e.to_string())?;
            for _ in 0..200 {
                match tokio::time::timeout(Duration::from_secs(5), ws.next()).await {
                    Ok(Some(Ok(Message::Text(m)))) if m.contains("\"error\"") => {
                        t.error_replies += 1;
                        if t.error_replies % 3 == 0 {
                            break;
                        }
                    }
                    Ok(Some(Ok(_))) => t.messages += 1,
                    other => return Err(format!("after hostile messages: {other:?}")),
                }
            }
            t.messages += read(&mut ws, 10).await?;
            let _ = ws.close(None).await;
        }
        // Subscribes to everything, the preview too, then a narrow filter.
        5 => {
            ws.send(Message::Text(r#"{"type":"subscribe","channels":["hands","touches","gestures","preview"]}"#.into()))
                .await
                .map_err(|e| e.to_string())?;
            t.messages += read(&mut ws, 40).await?;
            ws.send(Message::Text(r#"{"type":"subscribe","channels":["hands"],"users":[1]}"#.into())).await.map_err(|e| e.to_string())?;
            t.messages += read(&mut ws, 5).await.unwrap_or(0);
            let _ = ws.close(None).await;
        }
        // TUIO over WebSocket.
        _ => {
            t.messages += read(&mut ws, 60).await?;
            let _ = ws.close(None).await;
        }
    }
    Ok(())
}

/// A raw TCP connection that sends a half upgrade request and goes away.
async fn half_open(addr: &str) {
    if let Ok(mut s) = tokio::net::TcpStream::connect(addr).await {
        let _ = s.write_all(b"GET /ws HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\n").await;
        tokio::time::sleep(Duration::from_millis(300)).await;
    }
}

async fn http_ok(addr: &str, path: &str) -> bool {
    use tokio::io::AsyncReadExt;
    let Ok(Ok(mut s)) = tokio::time::timeout(Duration::from_secs(5), tokio::net::TcpStream::connect(addr)).await else { return false };
    if s.write_all(format!("GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n").as_bytes()).await.is_err() {
        return false;
    }
    let mut buf = Vec::new();
    matches!(tokio::time::timeout(Duration::from_secs(5), s.read_to_end(&mut buf)).await, Ok(Ok(_))) && buf.starts_with(b"HTTP/1.1 200")
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    let args: Vec<String> = std::env::args().collect();
    let pid: u32 = args.get(1).and_then(|s| s.parse().ok()).expect("usage: soak PID [ADDR] [SECONDS] [CLIENTS]");
    let addr = args.get(2).cloned().unwrap_or_else(|| "127.0.0.1:6450".into());
    let secs: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(120);
    let clients: u64 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(40);
    let end = Instant::now() + Duration::from_secs(secs);
    let mut tasks = Vec::new();
    for c in 0..clients {
        let addr = addr.clone();
        tasks.push(tokio::spawn(async move {
            let mut t = Tally::default();
            let mut k = c;
            while Instant::now() < end {
                if let Err(e) = session(&addr, k, &mut t).await {
                    t.failures += 1;
                    eprintln!("client {c} session kind {}: {e}", k % 7);
                }
                if k % 11 == 0 {
                    half_open(&addr).await;
                }
                k += clients;
            }
            t
        }));
    }
    let start = proc_stat(pid).expect("the server's /proc entry");
    println!("t_s rss_kb fds threads health");
    let (mut peak_rss, mut peak_fds, mut unhealthy) = (start.0, start.1, 0u32);
    let t0 = Instant::now();
    while Instant::now() < end {
        tokio::time::sleep(Duration::from_secs(10)).await;
        let ok = http_ok(&addr, "/health").await && http_ok(&addr, "/metrics").await;
        unhealthy += (!ok) as u32;
        match proc_stat(pid) {
            Some((rss, fds, th)) => {
                peak_rss = peak_rss.max(rss);
                peak_fds = peak_fds.max(fds);
                println!("{} {rss} {fds} {th} {}", t0.elapsed().as_secs(), if ok { "ok" } else { "FAIL" });
            }
            None => {
                println!("server gone");
                std::process::exit(1);
            }
        }
    }
    let mut total = Tally::default();
    for t in tasks {
        if let Ok(t) = t.await {
            total.sessions += t.sessions;
            total.messages += t.messages;
            total.error_replies += t.error_replies;
            total.failures += t.failures;
        }
    }
    // Let the server notice the last disconnects.
    tokio::time::sleep(Duration::from_secs(8)).await;
    let last = proc_stat(pid);
    println!(
        "sessions {} messages {} error replies {} failed sessions {} unhealthy samples {}",
        total.sessions, total.messages, total.error_replies, total.failures, unhealthy
    );
    println!(
        "rss start {} kB peak {peak_rss} kB end {:?} kB; fds start {} peak {peak_fds} end {:?}",
        start.0,
        last.map(|l| l.0),
        start.1,
        last.map(|l| l.1)
    );
    if last.is_none() || unhealthy > 0 {
        std::process::exit(1);
    }
}
