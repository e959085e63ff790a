//! The floor under `serve_latency`: what this machine's loopback TCP gives with no server at
//! all. One plain thread writes a message of the server's per-frame size (hands and touches,
//! about 2 KB) to each of N sockets in turn, 90 times a second; N minimal clients on a
//! two-thread tokio runtime (like the `serve_latency` clients) read it. Prints the median and
//! 99th percentile of the time from the frame's start to each client having it.
//!
//! `cargo bench --bench loopback_floor [-- CLIENTS...]` (default 1 100 1000). A server can only
//! add to these figures: with 100 clients they bound what `serve_latency` can reach here.

use std::io::Write;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::io::AsyncReadExt;

const MSG: usize = 2000;
const FRAMES: u64 = 300;

fn run(n: usize) -> (f64, f64) {
    let epoch = Instant::now();
    let sent: Arc<Vec<AtomicU64>> = Arc::new((0..FRAMES).map(|_| AtomicU64::new(0)).collect());
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().expect("runtime");
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let addr = listener.local_addr().expect("addr");
    let clients: Vec<_> = (0..n)
        .map(|_| {
            let sent = sent.clone();
            rt.spawn(async move {
                let mut s = tokio::net::TcpStream::connect(addr).await.expect("connect");
                s.set_nodelay(true).expect("nodelay");
                let mut buf = vec![0u8; MSG];
                let mut lat = Vec::with_capacity(FRAMES as usize);
                for _ in 0..FRAMES {
                    if s.read_exact(&mut buf).await.is_err() {
                        break;
                    }
                    let f = u64::from_le_bytes(buf[..8].try_into().unwrap_or_default()) as usize;
                    let now = epoch.elapsed().as_nanos() as u64;
                    lat.push(now.saturating_sub(sent[f.min(FRAMES as usize - 1)].load(Ordering::Relaxed)) as f64 / 1e6);
                }
                lat
            })
        })
        .collect();
    let mut socks: Vec<std::net::TcpStream> = (0..n)
        .map(|_| {
            let (s, _) = listener.accept().expect("accept");
            s.set_nodelay(true).expect("nodelay");
            s
        })
        .collect();
    std::thread::sleep(Duration::from_millis(300));
    let mut msg = vec![b'x'; MSG];
    let period = Duration::from_secs_f64(1.0 / 90.0);
    let start = Instant::now();
    for f in 0..FRAMES {
        msg[..8].copy_from_slice(&f.to_le_bytes());
        sent[f as usize].store(epoch.elapsed().as_nanos() as u64, Ordering::Relaxed);
        for s in socks.iter_mut() {
            s.write_all(&msg).expect("write");
        }
        if let Some(wait) = (start + period * (f as u32 + 1)).checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    let mut all: Vec<f64> = rt.block_on(async {
        let mut v = Vec::new();
        for c in clients {
            v.extend(c.await.unwrap_or_default());
        }
        v
    });
    all.sort_by(f64::total_cmp);
    let q = |p: f64| all.get(((all.len() as f64 * p) as usize).min(all.len().saturating_sub(1))).copied().unwrap_or(f64::NAN);
    (q(0.5), q(0.99))
}

fn main() {
    let counts: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let counts = if counts.is_empty() { vec![1, 100, 1000] } else { counts };
    println!("  clients    median_ms       p99_ms");
    for n in counts {
        let (m, p) = run(n);
        println!("  {n:>7} {m:>12.3} {p:>12.3}");
    }
}
