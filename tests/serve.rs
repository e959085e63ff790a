//! `touchless serve` end to end, with real sockets on port 0: a WebSocket client gets hello,
//! hand frames and gesture events from a synthetic source; hostile messages are refused while
//! the connection stays; TUIO 1.1 and 2.0 bundles arrive over UDP and decode; HTTP endpoints
//! answer.

use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use tokio_tungstenite::tungstenite::Message;
use touchless::serve::hub::SourceState;
use touchless::serve::{self, ServeFile};

/// A server on a free loopback port playing `sources`, with no TUIO targets.
fn loopback(sources: &[&str]) -> ServeFile {
    let mut file = ServeFile::default();
    file.server.leap = None;
    file.server.sources = sources.iter().map(|s| s.to_string()).collect();
    file.server.http = "127.0.0.1:0".into();
    file.server.tuio.clear();
    file
}

/// A snapshot of every source's status.
fn source_status(hub: &touchless::serve::hub::Hub) -> Vec<touchless::serve::hub::SourceStatus> {
    hub.sources.lock().map(|s| s.clone()).expect("status")
}

async fn next_json(ws: &mut (impl StreamExt<Item = Result<Message, tokio_tungstenite::tungstenite::Error>> + Unpin)) -> serde_json::Value {
    loop {
        let m = tokio::time::timeout(Duration::from_secs(20), ws.next()).await.expect("a message in time").expect("open").expect("ok");
        if let Message::Text(t) = m {
            let v: serde_json::Value = serde_json::from_str(t.as_str()).expect("JSON");
            SEEN.with(|s| s.borrow_mut().push(v.clone()));
            return v;
        }
    }
}

/// An independent decoder, python-osc (PyPI; `.ci/run` installs it), must read the bundle:
/// its messages, in order, with `/tuio2/frm` first and `/tuio2/alv` last for TUIO 2.0 and
/// `source`, `alive`, ..., `fseq` for TUIO 1.1.
fn python_osc_reads(packet: &[u8], what: &str) {
    let script = r#"
import sys
from pythonosc.osc_bundle import OscBundle
b = OscBundle(sys.stdin.buffer.read())
msgs = [m for m in b]
for m in msgs:
    print(m.address, m.params[0] if m.params else "")
"#;
    // Output captured: a missing module's traceback is no part of a test run.
    let probe = std::process::Command::new("python3").args(["-c", "import pythonosc"]).output();
    if !probe.is_ok_and(|o| o.status.success()) {
        assert!(std::env::var_os("CI").is_none(), "python-osc is missing in CI (pip install python-osc)");
        eprintln!("note: python-osc not installed; {what} checked with rosc only");
        return;
    }
    use std::io::Write;
    let mut child = std::process::Command::new("python3")
        .args(["-c", script])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("python3");
    child.stdin.take().expect("stdin").write_all(packet).expect("write");
    let out = child.wait_with_output().expect("python-osc ran");
    assert!(out.status.success(), "python-osc refused the {what} bundle: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    if what == "TUIO 2.0" {
        assert!(lines.first().is_some_and(|l| l.starts_with("/tuio2/frm")), "{text}");
        assert!(lines.last().is_some_and(|l| l.starts_with("/tuio2/alv")), "{text}");
    } else {
        assert!(lines.first().is_some_and(|l| l.ends_with(" source")), "{text}");
        assert!(lines.get(1).is_some_and(|l| l.ends_with(" alive")), "{text}");
        assert!(lines.last().is_some_and(|l| l.ends_with(" fseq")), "{text}");
    }
}

thread_local! {
    /// Every message a test received (checked against the protocol's JSON Schema).
    static SEEN: std::cell::RefCell<Vec<serde_json::Value>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Every message validates against docs/websocket-protocol.schema.json; returns the types seen.
fn validate_seen() -> std::collections::BTreeSet<String> {
    let schema: serde_json::Value =
        serde_json::from_str(include_str!("../docs/websocket-protocol.schema.json")).expect("the schema is JSON");
    let v = jsonschema::validator_for(&schema).expect("a valid schema");
    // The schema can fail: a frame without its hands, an unknown type.
    assert!(!v.is_valid(&serde_json::json!({"type": "hands", "source": 0, "frame": 1, "t_ms": 0.0})));
    assert!(!v.is_valid(&serde_json::json!({"type": "launch"})));
    let mut types = std::collections::BTreeSet::new();
    SEEN.with(|s| {
        for m in s.borrow().iter() {
            let errors: Vec<String> = v.iter_errors(m).map(|e| e.to_string()).collect();
            assert!(errors.is_empty(), "{m} does not validate: {errors:?}");
            types.insert(m["type"].as_str().unwrap_or("").to_string());
        }
    });
    types
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn websocket_tuio_and_http_end_to_end() {
    let udp1 = std::net::UdpSocket::bind("127.0.0.1:0").expect("udp");
    let udp2 = std::net::UdpSocket::bind("127.0.0.1:0").expect("udp");
    udp1.set_read_timeout(Some(Duration::from_secs(10))).expect("timeout");
    udp2.set_read_timeout(Some(Duration::from_secs(10))).expect("timeout");
    let mut file = ServeFile::default();
    file.server.leap = None;
    file.server.sources = vec!["synth:swipe".into()];
    file.server.http = "127.0.0.1:0".into();
    file.server.tuio = vec![udp1.local_addr().expect("a").to_string()];
    file.server.tuio2 = vec![udp2.local_addr().expect("a").to_string()];
    let running = serve::start(file).await.expect("server starts");
    let addr = running.addr;

    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws")).await.expect("connect");
    let hello = next_json(&mut ws).await;
    assert_eq!(hello["type"], "hello");
    assert_eq!(hello["protocol"], "touchless-ws/1");
    assert_eq!(hello["sources"][0]["name"], "synth:swipe");

    // Hostile and malformed messages: an error back, and the stream goes on.
    ws.send(Message::Text("{not json".into())).await.expect("send");
    ws.send(Message::Text(r#"{"type":"launch_missiles"}"#.into())).await.expect("send");
    let mut errors = 0;
    let mut hands_with_tips = 0;
    let mut swipe = None;
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(25) && (swipe.is_none() || errors < 2 || hands_with_tips < 5) {
        let v = next_json(&mut ws).await;
        match v["type"].as_str() {
            Some("error") => errors += 1,
            Some("hands")
                if v["hands"].as_array().is_some_and(|h| h.iter().any(|h| h["tips"].as_array().is_some_and(|t| !t.is_empty()))) =>
            {
                hands_with_tips += 1;
            }
            Some("gestures") => {
                if let Some(e) = v["events"].as_array().and_then(|e| e.iter().find(|e| e["kind"] == "swipe")) {
                    swipe = Some(e.clone());
                }
            }
            _ => {}
        }
    }
    assert_eq!(errors, 2, "each bad message is answered with an error");
    assert!(hands_with_tips >= 5, "hand frames with fingertips arrive");
    let swipe = swipe.expect("the swipe script's first swipe arrives as a gesture event");
    assert_eq!(swipe["phase"], "instant");
    assert!(swipe["direction"].is_string());

    // Subscribing narrows the stream; ping answers pong.
    ws.send(Message::Text(r#"{"type":"subscribe","channels":["touches"]}"#.into())).await.expect("send");
    ws.send(Message::Text(r#"{"type":"ping","id":7}"#.into())).await.expect("send");
    let mut pong = false;
    let mut kinds = std::collections::HashSet::new();
    for _ in 0..60 {
        let v = next_json(&mut ws).await;
        if v["type"] == "pong" {
            assert_eq!(v["id"], 7);
            pong = true;
        } else if pong {
            kinds.insert(v["type"].as_str().unwrap_or("").to_string());
        }
    }
    assert!(pong);
    assert_eq!(kinds.into_iter().collect::<Vec<_>>(), vec!["touches".to_string()]);

    // A client that vanishes without a closing handshake (a tab killed) sent nothing bad.
    let (mut gone, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws")).await.expect("connect");
    assert_eq!(next_json(&mut gone).await["type"], "hello");
    drop(gone);
    // An over-long message closes that client only.
    let big = format!(r#"{{"type":"ping","pad":"{}"}}"#, "x".repeat(64 * 1024));
    let _ = ws.send(Message::Text(big.into())).await;
    let (mut ws2, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws")).await.expect("the server still accepts");
    assert_eq!(next_json(&mut ws2).await["type"], "hello");
    // Both are gone once only `ws2` is connected: the two hostile messages and the over-long
    // one are the bad messages; the vanished client is not.
    let clients = || running.hub.counters.ws_clients.load(std::sync::atomic::Ordering::Relaxed);
    let t1 = Instant::now();
    while clients() > 1 && t1.elapsed() < Duration::from_secs(10) {
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert_eq!(clients(), 1);
    assert_eq!(running.hub.counters.bad_client_messages.load(std::sync::atomic::Ordering::Relaxed), 3);
    ws2.send(Message::Text(r#"{"type":"subscribe","channels":["preview"]}"#.into())).await.expect("send");
    while next_json(&mut ws2).await["type"] != "preview" {}
    let types = validate_seen();
    for t in ["hello", "hands", "touches", "gestures", "preview", "error", "pong"] {
        assert!(types.contains(t), "a {t} message was seen and validated: {types:?}");
    }

    // TUIO 1.1 and 2.0 over UDP.
    let mut buf = vec![0u8; 65536];
    let mut profiles = std::collections::HashSet::new();
    for _ in 0..30 {
        let n = udp1.recv(&mut buf).expect("a TUIO 1.1 packet");
        let (_, p) = rosc::decoder::decode_udp(&buf[..n]).expect("valid OSC");
        let rosc::OscPacket::Bundle(b) = p else { panic!("TUIO 1.1 sends bundles") };
        let addrs: Vec<String> =
            b.content.iter().filter_map(|c| if let rosc::OscPacket::Message(m) = c { Some(m.addr.clone()) } else { None }).collect();
        assert!(addrs.windows(2).all(|w| w[0] == w[1]), "one profile per bundle");
        profiles.insert(addrs[0].clone());
    }
    assert_eq!(profiles.len(), 3, "{profiles:?}");
    let n1 = udp1.recv(&mut buf).expect("a packet");
    python_osc_reads(&buf[..n1], "TUIO 1.1");
    let n = udp2.recv(&mut buf).expect("a TUIO 2.0 packet");
    let (_, p) = rosc::decoder::decode_udp(&buf[..n]).expect("valid OSC");
    let rosc::OscPacket::Bundle(b) = p else { panic!("bundle") };
    let first = match &b.content[0] {
        rosc::OscPacket::Message(m) => m.addr.clone(),
        _ => String::new(),
    };
    assert_eq!(first, "/tuio2/frm");
    python_osc_reads(&buf[..n], "TUIO 2.0");

    // HTTP.
    let get = |path: &str| {
        let path = path.to_string();
        async move {
            use tokio::io::{AsyncReadExt, AsyncWriteExt};
            let mut s = tokio::net::TcpStream::connect(addr).await.expect("tcp");
            s.write_all(format!("GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n").as_bytes()).await.expect("w");
            let mut out = String::new();
            s.read_to_string(&mut out).await.expect("r");
            out
        }
    };
    assert!(get("/health").await.contains("200 OK"));
    let m = get("/metrics").await;
    assert!(m.contains("touchless_frames_total") && m.contains("touchless_bad_client_messages_total"), "{m}");
    let s = get("/api/status").await;
    assert!(s.contains("\"state\":\"running\""), "{s}");
    running.stop().await;
}

#[tokio::test]
async fn refuses_to_listen_beyond_loopback_without_a_token() {
    let mut file = ServeFile::default();
    file.server.http = "0.0.0.0:0".into();
    file.server.tuio.clear();
    let e = serve::start(file).await.err().expect("refused");
    assert!(e.to_string().contains("token"), "{e}");
    assert!(ServeFile::from_toml("[server]\nhttpp = \"x\"").expect_err("unknown key").to_string().contains("httpp"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_token_is_checked() {
    let mut file = loopback(&["synth:idle"]);
    file.server.token = Some("s3cret-s3cret-s3cret".into());
    let running = serve::start(file).await.expect("starts");
    let addr = running.addr;
    assert!(tokio_tungstenite::connect_async(format!("ws://{addr}/ws")).await.is_err(), "no token: refused");
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws?token=s3cret-s3cret-s3cret")).await.expect("with the token");
    assert_eq!(next_json(&mut ws).await["type"], "hello");
    running.stop().await;
}

/// Setting `allowed_origins` keeps the server's own demo page working: its origin is the
/// server's, which is always allowed. Other origins not listed are refused.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_servers_own_origin_is_always_allowed() {
    use tokio_tungstenite::tungstenite::client::IntoClientRequest;
    let mut file = loopback(&["synth:idle"]);
    file.server.allowed_origins = vec!["http://example.com".into()];
    let running = serve::start(file).await.expect("starts");
    let addr = running.addr;
    let with_origin = |origin: String| {
        let mut req = format!("ws://{addr}/ws").into_client_request().expect("request");
        req.headers_mut().insert("origin", origin.parse().expect("header"));
        req
    };
    let (mut ws, _) = tokio_tungstenite::connect_async(with_origin(format!("http://{addr}"))).await.expect("the server's own page");
    assert_eq!(next_json(&mut ws).await["type"], "hello");
    assert!(tokio_tungstenite::connect_async(with_origin("http://elsewhere.example".into())).await.is_err(), "another origin");
    let (mut ws, _) = tokio_tungstenite::connect_async(with_origin("http://example.com".into())).await.expect("a listed origin");
    assert_eq!(next_json(&mut ws).await["type"], "hello");
    running.stop().await;
}

/// A client message over the size limit closes the socket with close code 1009 (message
/// too big), not a dropped connection.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_over_long_message_is_closed_with_code_1009() {
    let running = serve::start(loopback(&["synth:idle"])).await.expect("starts");
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{}/ws", running.addr)).await.expect("connects");
    assert_eq!(next_json(&mut ws).await["type"], "hello");
    let long = format!("{{\"type\":\"ping\",\"pad\":\"{}\"}}", "x".repeat(64 * 1024));
    ws.send(Message::Text(long.into())).await.expect("sends");
    let code = tokio::time::timeout(Duration::from_secs(20), async {
        while let Some(m) = ws.next().await {
            match m {
                Ok(Message::Close(f)) => return f.map(|f| u16::from(f.code)),
                Ok(_) => continue,
                Err(_) => return None,
            }
        }
        None
    })
    .await
    .expect("closed in time");
    assert_eq!(code, Some(1009));
    running.stop().await;
}

/// One HTTP GET on a fresh connection; the whole response.
async fn http_get(addr: std::net::SocketAddr, path: &str) -> String {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    let mut s = tokio::net::TcpStream::connect(addr).await.expect("tcp");
    s.write_all(format!("GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n").as_bytes()).await.expect("w");
    let mut out = String::new();
    s.read_to_string(&mut out).await.expect("r");
    out
}

/// With a token set, `/api/status` and `/metrics` need it too; `/health` does not.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn status_and_metrics_need_the_token_when_one_is_set() {
    let mut file = loopback(&["synth:idle"]);
    file.server.token = Some("0123456789abcdef".into());
    let running = serve::start(file).await.expect("starts");
    let addr = running.addr;
    for path in ["/api/status", "/metrics"] {
        assert!(http_get(addr, path).await.starts_with("HTTP/1.1 401"), "{path} without the token");
        let ok = http_get(addr, &format!("{path}?token=0123456789abcdef")).await;
        assert!(ok.starts_with("HTTP/1.1 200"), "{path} with the token: {ok}");
    }
    assert!(http_get(addr, "/health").await.starts_with("HTTP/1.1 200"));
    running.stop().await;
}

/// The file server serves the demo's own pages, scripts, styles, `vendor/` scripts and `data/`,
/// and nothing else of its folder (no `package.json`, no `test/`), nor a link out of it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_the_demos_own_files_are_served() {
    let dir = tempfile::tempdir().expect("tmp");
    let root = dir.path().join("web");
    std::fs::create_dir_all(root.join("data")).expect("mkdir");
    std::fs::create_dir_all(root.join("test")).expect("mkdir");
    std::fs::create_dir_all(root.join("vendor")).expect("mkdir");
    let files = [
        ("index.html", "<p>demo"),
        ("app.js", "//app"),
        ("package.json", "{}"),
        ("test/e2e.mjs", "//t"),
        ("data/items.json", "[]"),
        ("vendor/d3.min.js", "//d3"),
        ("vendor/package.json", "{}"),
    ];
    for (f, body) in files {
        std::fs::write(root.join(f), body).expect("write");
    }
    let secret = dir.path().join("secret.txt");
    std::fs::write(&secret, "secret").expect("write");
    std::os::unix::fs::symlink(&secret, root.join("leak.html")).expect("symlink");
    let mut file = loopback(&["synth:idle"]);
    file.server.web_root = Some(root);
    let running = serve::start(file).await.expect("starts");
    let addr = running.addr;
    for ok in ["/", "/index.html", "/app.js", "/data/items.json", "/vendor/d3.min.js"] {
        assert!(http_get(addr, ok).await.starts_with("HTTP/1.1 200"), "{ok}");
    }
    let refused =
        ["/package.json", "/test/e2e.mjs", "/leak.html", "/../secret.txt", "/data/../package.json", "/.hidden.js", "/vendor/package.json"];
    for no in refused {
        let r = http_get(addr, no).await;
        assert!(r.starts_with("HTTP/1.1 404") || r.starts_with("HTTP/1.1 400"), "{no}: {r}");
        assert!(!r.contains("secret") && !r.contains("{}"), "{no}: {r}");
    }
    running.stop().await;
}

/// An empty or short token (an unset shell variable, `--token ""`) refuses to start, so it
/// cannot open the server with `?token=`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_empty_or_short_token_is_refused_at_start() {
    for token in ["", "short"] {
        let mut file = loopback(&["synth:idle"]);
        file.server.token = Some(token.into());
        let e = match serve::start(file).await {
            Ok(running) => {
                running.stop().await;
                panic!("token {token:?} was accepted");
            }
            Err(e) => e.to_string(),
        };
        assert!(e.contains("server.token") && e.contains("16"), "{e}");
    }
}

/// A client that stops reading is dropped once its socket stays blocked; another client on
/// the same server keeps every frame, in order.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stalled_client_is_dropped_and_others_keep_their_stream() {
    // A fast source with a large preview on every frame fills a stalled socket quickly.
    let mut file = loopback(&["synth:idle:clean@60"]);
    file.server.preview_fps = 60.0;
    file.server.stall_timeout_ms = 300;
    file.server.client_queue_frames = 256;
    let running = serve::start(file).await.expect("starts");
    let addr = running.addr;
    // The stalled client: a tiny receive buffer, subscribed to the preview, never reads.
    let sock = tokio::net::TcpSocket::new_v4().expect("socket");
    sock.set_recv_buffer_size(4096).expect("rcvbuf");
    let stream = sock.connect(addr).await.expect("connect");
    let (mut stalled, _) = tokio_tungstenite::client_async(format!("ws://{addr}/ws"), stream).await.expect("handshake");
    stalled.send(Message::Text(r#"{"type":"subscribe","channels":["hands","preview"]}"#.into())).await.expect("send");
    // The healthy client reads everything.
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws")).await.expect("connect");
    let mut frames = Vec::new();
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(40) {
        let v = next_json(&mut ws).await;
        if v["type"] == "hands" {
            frames.push(v["frame"].as_u64().expect("frame"));
        }
        if running.hub.counters.slow_disconnects.load(std::sync::atomic::Ordering::Relaxed) > 0 && frames.len() > 120 {
            break;
        }
    }
    let dropped = running.hub.counters.slow_disconnects.load(std::sync::atomic::Ordering::Relaxed);
    assert!(dropped >= 1, "the stalled client was disconnected ({} frames seen)", frames.len());
    assert!(
        frames.windows(2).all(|w| w[1] == w[0] + 1),
        "the healthy client lost no frame: {:?}",
        frames.windows(2).find(|w| w[1] != w[0] + 1)
    );
    drop(stalled);
    running.stop().await;
}

/// A client that reads slowly (about 20 KB/s, below the stream's rate) gets a thinned stream
/// that stays fresh: no frame reaches it more than 0.5 s after it reached a healthy client
/// beside it, and it is still served at the end. The healthy client keeps every frame.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_slow_reader_gets_a_fresh_stream_and_others_keep_theirs() {
    let running = serve::start(loopback(&["synth:demo"])).await.expect("starts");
    let addr = running.addr;
    let run = Duration::from_secs(12);
    let healthy = tokio::spawn(async move {
        let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws")).await.expect("connect");
        let mut seen = std::collections::HashMap::new();
        let t0 = Instant::now();
        while t0.elapsed() < run + Duration::from_secs(2) {
            let v = next_json(&mut ws).await;
            if v["type"] == "hands" {
                seen.insert(v["frame"].as_u64().expect("frame"), Instant::now());
            }
        }
        seen
    });
    let (mut slow, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws")).await.expect("connect");
    let (mut got, mut bytes) = (Vec::new(), 0usize);
    let t0 = Instant::now();
    while t0.elapsed() < run {
        let m = tokio::time::timeout(Duration::from_secs(5), slow.next()).await.expect("served throughout").expect("open").expect("ok");
        if let Message::Text(t) = m {
            let v: serde_json::Value = serde_json::from_str(t.as_str()).expect("JSON");
            if v["type"] == "hands" {
                got.push((v["frame"].as_u64().expect("frame"), Instant::now()));
            }
            bytes += t.len();
            tokio::time::sleep(Duration::from_secs_f64(t.len() as f64 / 20_000.0)).await;
        }
    }
    let seen = healthy.await.expect("healthy client");
    let mut frames: Vec<u64> = seen.keys().copied().collect();
    frames.sort_unstable();
    assert!(
        frames.windows(2).all(|w| w[1] == w[0] + 1),
        "the healthy client lost no frame: {:?}",
        frames.windows(2).find(|w| w[1] != w[0] + 1)
    );
    let late: Vec<f64> = got.iter().filter_map(|(f, t)| seen.get(f).map(|h| t.saturating_duration_since(*h).as_secs_f64())).collect();
    let worst = late.iter().copied().fold(0.0, f64::max);
    eprintln!(
        "slow reader: {} frames of the healthy client's {}, {} bytes in {:?}, worst {worst:.3} s behind",
        got.len(),
        frames.len(),
        bytes,
        run
    );
    assert!(
        late.len() > 20 && late.len() + 5 >= got.len(),
        "the slow reader's frames were also the healthy client's ({} of {})",
        late.len(),
        got.len()
    );
    assert!(got.len() < frames.len() * 9 / 10, "the stream was thinned ({} of {} frames)", got.len(), frames.len());
    assert!(worst <= 0.5, "the slow reader fell {worst:.3} s behind");
    let last = got.last().map(|(_, t)| t.duration_since(t0)).unwrap_or_default();
    assert!(last + Duration::from_secs(1) >= run, "the slow reader was served to the end (last frame at {last:?})");
    running.stop().await;
}

/// The LeapJS endpoint: the version header and the device event, then Leap frames with
/// hands and pointables in Leap's space (mm, y up); swipes as Leap gestures once the client
/// enables them; an unsupported version is closed with 1001.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn leapjs_clients_get_leap_frames_and_gestures() {
    let mut file = loopback(&["synth:swipe"]);
    file.server.leap = Some("127.0.0.1:0".into());
    let running = serve::start(file).await.expect("starts");
    let leap = running.leap_addr.expect("the LeapJS endpoint runs");
    let (mut bad, _) = tokio_tungstenite::connect_async(format!("ws://{leap}/v9.json")).await.expect("connect");
    match tokio::time::timeout(Duration::from_secs(5), bad.next()).await.expect("an answer") {
        Some(Ok(Message::Close(Some(f)))) => assert_eq!(u16::from(f.code), 1001),
        other => panic!("expected a close with 1001, got {other:?}"),
    }
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{leap}/v6.json")).await.expect("connect");
    let header = next_json(&mut ws).await;
    assert_eq!(header["version"], 6, "{header}");
    assert!(header["serviceVersion"].as_str().is_some_and(|s| s.starts_with("touchless")), "{header}");
    let event = next_json(&mut ws).await;
    assert_eq!(event["event"]["type"], "deviceConnect", "{event}");
    ws.send(Message::Text(r#"{"enableGestures": true}"#.into())).await.expect("send");
    ws.send(Message::Text(r#"{"background": true}"#.into())).await.expect("send");
    let (mut hands_seen, mut swipes, mut last_id) = (0, 0, -1i64);
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(40) && (hands_seen < 30 || swipes == 0) {
        let f = next_json(&mut ws).await;
        let id = f["id"].as_i64().expect("id");
        assert!(id > last_id, "frame ids increase");
        last_id = id;
        assert!(f["timestamp"].as_i64().is_some() && f["currentFrameRate"].as_f64().is_some_and(|r| r > 0.0), "{f}");
        assert!(f["interactionBox"]["size"][0].as_f64().is_some_and(|s| s > 100.0), "{f}");
        for h in f["hands"].as_array().expect("hands") {
            hands_seen += 1;
            // The swipe script's hand is held in front of the camera: above the device, near it.
            let y = h["palmPosition"][1].as_f64().expect("palm y");
            assert!((0.0..600.0).contains(&y), "palm {} mm above the device", y);
            assert!(["left", "right"].contains(&h["type"].as_str().expect("type")), "{h}");
            for k in ["palmVelocity", "palmNormal", "direction", "sphereCenter"] {
                assert_eq!(h[k].as_array().map(|a| a.len()), Some(3), "{k}: {h}");
            }
        }
        for p in f["pointables"].as_array().expect("pointables") {
            assert!(
                f["hands"].as_array().expect("hands").iter().any(|h| h["id"] == p["handId"]),
                "a pointable's hand is in the frame: {p}"
            );
            assert!(p["type"].as_u64().is_some_and(|t| t <= 4), "{p}");
            assert_eq!(p["tipPosition"].as_array().map(|a| a.len()), Some(3), "{p}");
        }
        for g in f["gestures"].as_array().expect("gestures") {
            if g["type"] == "swipe" {
                swipes += 1;
                let d = g["direction"].as_array().expect("direction");
                assert!(d[0].as_f64().expect("x").abs() == 1.0 || d[1].as_f64().expect("y").abs() == 1.0, "{g}");
                assert!(["start", "update", "stop"].contains(&g["state"].as_str().expect("state")), "{g}");
            }
        }
    }
    assert!(hands_seen >= 30, "hands in the Leap frames ({hands_seen})");
    assert!(swipes >= 1, "a swipe arrived as a Leap gesture");
    running.stop().await;
}

/// Two sources at once, each on its own engine thread: both stream, tagged with their id.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn several_sources_stream_tagged() {
    let file = loopback(&["synth:swipe", "synth:idle:kinect"]);
    let running = serve::start(file).await.expect("starts");
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{}/ws", running.addr)).await.expect("connect");
    let hello = next_json(&mut ws).await;
    assert_eq!(hello["sources"].as_array().map(|s| s.len()), Some(2));
    assert_eq!(hello["sources"][1]["width"], 640, "the kinect source is 640 wide");
    let mut seen = std::collections::BTreeSet::new();
    let t0 = Instant::now();
    while seen.len() < 2 && t0.elapsed() < Duration::from_secs(20) {
        let v = next_json(&mut ws).await;
        if v["type"] == "hands" {
            let s = v["source"].as_u64().expect("source");
            assert!(v["hands"].as_array().expect("hands").iter().all(|h| h["source"] == s));
            seen.insert(s);
        }
    }
    assert_eq!(seen.into_iter().collect::<Vec<_>>(), vec![0, 1]);
    // Filtering by source.
    ws.send(Message::Text(r#"{"type":"subscribe","channels":["hands"],"sources":[1]}"#.into())).await.expect("send");
    let mut n = 0;
    while n < 40 {
        let v = next_json(&mut ws).await;
        if v["type"] == "hands" {
            n += 1;
            if n > 5 {
                assert_eq!(v["source"], 1);
            }
        }
    }
    running.stop().await;
}

/// A source that vanishes (a pulled cable) and comes back: reported in /api/status while it
/// is gone, reopened when it returns, and the other source keeps streaming meanwhile.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_vanishing_source_is_reported_and_reopened() {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    use touchless::depth::DepthFrame;
    use touchless::source::{self, Source, SourceError, SourceInfo};

    struct Flaky {
        inner: Box<dyn Source>,
        gone: Arc<AtomicBool>,
        reopened: Arc<AtomicBool>,
    }
    impl Source for Flaky {
        fn info(&self) -> &SourceInfo {
            self.inner.info()
        }
        fn next(&mut self, out: &mut DepthFrame) -> Result<Option<f64>, SourceError> {
            if self.gone.load(Ordering::Relaxed) {
                return Err(SourceError::Open { spec: "flaky".into(), message: "device unplugged".into() });
            }
            self.inner.next(out)
        }
        fn reopen(&mut self) -> Result<(), SourceError> {
            if self.gone.load(Ordering::Relaxed) {
                return Err(SourceError::Open { spec: "flaky".into(), message: "still unplugged".into() });
            }
            self.reopened.store(true, Ordering::Relaxed);
            Ok(())
        }
    }
    let (gone, reopened) = (Arc::new(AtomicBool::new(false)), Arc::new(AtomicBool::new(false)));
    let flaky = Flaky { inner: source::open("synth:idle", true).expect("synth"), gone: gone.clone(), reopened: reopened.clone() };
    let running = serve::start_with_sources(loopback(&[]), vec![Box::new(flaky), source::open("synth:swipe", true).expect("synth")])
        .await
        .expect("starts");
    tokio::time::sleep(Duration::from_millis(1200)).await;
    assert_eq!(source_status(&running.hub)[0].state, SourceState::Running);
    gone.store(true, Ordering::Relaxed);
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let s = source_status(&running.hub);
    assert_eq!(s[0].state, SourceState::Error, "{:?}", s[0]);
    assert!(s[0].last_error.as_deref().is_some_and(|e| e.contains("unplugged")), "{:?}", s[0]);
    let other_before = s[1].frames;
    tokio::time::sleep(Duration::from_millis(800)).await;
    assert!(source_status(&running.hub)[1].frames > other_before, "the other source kept streaming");
    gone.store(false, Ordering::Relaxed);
    tokio::time::sleep(Duration::from_millis(2000)).await;
    let s = source_status(&running.hub);
    assert!(reopened.load(Ordering::Relaxed), "the source was reopened");
    assert_eq!(s[0].state, SourceState::Running, "{:?}", s[0]);
    running.stop().await;
}

/// A camera missing at start: the server starts anyway, reports the source's error in
/// /api/status and keeps trying; the other source streams.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_camera_missing_at_start_is_waited_for() {
    let file = loopback(&["openni2", "synth:idle"]);
    let running = serve::start(file).await.expect("starts without the camera");
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let s = source_status(&running.hub);
    assert_eq!(s[0].state, SourceState::Error, "{:?}", s[0]);
    let e = s[0].last_error.clone().unwrap_or_default();
    assert!(e.contains("OpenNI2") || e.contains("libOpenNI2"), "{e}");
    assert!(s[1].frames > 10, "the other source streams: {:?}", s[1]);
    running.stop().await;
}

/// Room messages over `seconds` of a server whose two sources play the same scene, the
/// second posed at `shift` (mm) in the room: (messages with hands, hands seen by both
/// sources, hands in all), and the shift seen between the two sources' own room palms.
async fn room_with_two_sensors(shift: [f32; 3]) -> (usize, usize, usize, Option<f64>) {
    use touchless::serve::room::SourcePose;
    let mut file = loopback(&["synth:swipe", "synth:swipe"]);
    file.server.room.sources = vec![
        SourcePose { source: 0, translation_mm: [0.0; 3], rotation_deg: [0.0; 3] },
        SourcePose { source: 1, translation_mm: shift, rotation_deg: [0.0; 3] },
    ];
    let running = serve::start(file).await.expect("starts");
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{}/ws", running.addr)).await.expect("connects");
    assert_eq!(next_json(&mut ws).await["type"], "hello");
    ws.send(Message::Text(r#"{"type":"subscribe","channels":["room","hands"]}"#.into())).await.expect("send");
    let (mut with_hands, mut both, mut all, mut offset) = (0, 0, 0, None);
    let t0 = std::time::Instant::now();
    while t0.elapsed() < Duration::from_secs(6) {
        let m = next_json(&mut ws).await;
        if m["type"] == "hands" && m["source"] == 1 {
            // A posed source's hands carry room coordinates: the camera palm moved by the pose.
            if let Some(h) = m["hands"].as_array().and_then(|h| h.first()) {
                let (p, r) = (&h["palm"], &h["room"]["palm"]);
                offset = Some(r[0].as_f64().expect("room x") - p[0].as_f64().expect("x"));
            }
        }
        if m["type"] != "room" {
            continue;
        }
        let hands = m["hands"].as_array().expect("room hands");
        with_hands += !hands.is_empty() as usize;
        all += hands.len();
        both += hands.iter().filter(|h| h["seen_by"].as_array().is_some_and(|s| s.len() == 2)).count();
    }
    running.stop().await;
    eprintln!("room, second sensor at {shift:?}: {with_hands} messages with hands, {both} of {all} hands seen by both");
    (with_hands, both, all, offset)
}

/// Two sensors posed to see one hand give one room hand, seen by both; posed a metre apart
/// they give two.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_hand_two_sensors_see_is_one_hand_in_the_room() {
    let (msgs, both, all, offset) = room_with_two_sensors([0.0; 3]).await;
    assert!(msgs > 60, "{msgs} room messages with hands in 6 s");
    assert!(both * 10 >= all * 8, "{both} of {all} room hands seen by both sensors");
    assert_eq!(offset, Some(0.0));
    let (msgs, both, all, offset) = room_with_two_sensors([1000.0, 0.0, 0.0]).await;
    assert!(msgs > 60, "{msgs} room messages with hands in 6 s");
    assert_eq!(both, 0, "hands a metre apart merged");
    assert!(all >= msgs * 2 - msgs / 5, "{all} room hands in {msgs} messages: two hands most of the time");
    assert!(offset.is_some_and(|o| (o - 1000.0).abs() < 0.05), "room palm offset {offset:?}");
}
