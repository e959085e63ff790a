//! The latency `touchless serve` adds: from a frame leaving the engine (published on the hub)
//! to a WebSocket client on loopback having received its `hands` message, with 1, 100 and
//! 1000 clients connected at once. Prints the median and 99th percentile per client count.
//! Not criterion: the quantity is a distribution over messages, not a function's run time.
//!
//! `cargo bench --bench serve_latency [-- CLIENTS...]` (default 1 100 1000). Also printed:
//! the server-side part (engine → written to each client's socket), from the server's
//! `touchless_send_latency_seconds` histogram, as the bucket bound the median and p99 fall in. The source plays
//! the built-in `idle` script rendered at 90 frames per second (the load), and each
//! client measures 300 `hands` messages.

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use futures_util::StreamExt;
use tokio_tungstenite::tungstenite::Message;
use touchless::serve::{self, hub::DONE_RING, ServeFile};

fn frame_of(text: &str) -> Option<u64> {
    let i = text.find("\"frame\":")? + 8;
    let rest = &text[i..];
    let end = rest.find(|c: char| !c.is_ascii_digit()).unwrap_or(rest.len());
    rest[..end].parse().ok()
}

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let counts = if args.is_empty() { vec![1, 100, 1000] } else { args };
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().expect("runtime");
    println!(
        "{:>8} {:>10} {:>12} {:>12} {:>16} {:>16} {:>10} {:>10}",
        "clients", "messages", "median_ms", "p99_ms", "sent_median_ms", "sent_p99_ms", "dropped", "fps"
    );
    for n in counts {
        rt.block_on(async move {
            let mut file = ServeFile::default();
            file.server.sources = vec!["synth:idle:clean@90".into()];
            file.server.http = "127.0.0.1:0".into();
            file.server.tuio.clear();
            file.server.client_queue_frames = 64;
            let running = serve::start(file).await.expect("server");
            let addr = running.addr;
            let hub = running.hub.clone();
            let lat = Arc::new(std::sync::Mutex::new(Vec::<f64>::new()));
            let mut tasks = Vec::new();
            for _ in 0..n {
                let (hub, lat) = (hub.clone(), lat.clone());
                let (mut ws, _) = loop {
                    match tokio_tungstenite::connect_async(format!("ws://{addr}/ws")).await {
                        Ok(c) => break c,
                        Err(_) => tokio::time::sleep(Duration::from_millis(5)).await,
                    }
                };
                tasks.push(tokio::spawn(async move {
                    let mut mine = Vec::new();
                    let until = tokio::time::Instant::now() + Duration::from_secs(60);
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
                        if mine.len() >= 300 {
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
            let t0 = std::time::Instant::now();
            for t in tasks {
                let _ = t.await;
            }
            let fps = (hub.counters.frames.load(Ordering::Relaxed) - f0) as f64 / t0.elapsed().as_secs_f64();
            let mut v = lat.lock().map(|l| l.clone()).unwrap_or_default();
            v.sort_by(f64::total_cmp);
            let q = |p: f64| v.get(((v.len() as f64 - 1.0) * p).round() as usize).copied().unwrap_or(f64::NAN);
            // Server side: engine → written to the socket (histogram bucket bounds).
            let sl = &hub.counters.send_latency;
            let sq = |p: f64| sl.quantile_us(p).map_or(f64::NAN, |u| u as f64 / 1000.0);
            println!(
                "{:>8} {:>10} {:>12.3} {:>12.3} {:>16} {:>16} {:>10} {:>10.1}",
                n,
                v.len(),
                q(0.5),
                q(0.99),
                format!("<= {:.2}", sq(0.5)),
                format!("<= {:.2}", sq(0.99)),
                hub.counters.dropped_messages.load(Ordering::Relaxed),
                fps
            );
            running.stop().await;
        });
    }
}
