//! `touchless serve`: stream tracks and gestures over WebSocket and TUIO. With no camera it
//! plays the built-in `demo` scene (two users performing the whole gesture vocabulary).

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use touchless::serve::{self, ServeFile};

#[derive(Debug, Args)]
pub struct ServeArgs {
    /// A source: synth:NAME[:tof|kinect|clean], seq:DIR (or icvl:, msra:, nyu:). Repeat for
    /// several. [default: synth:demo]
    #[arg(long)]
    pub source: Vec<String>,
    /// HTTP and WebSocket address [default: 127.0.0.1:6450].
    #[arg(long)]
    pub http: Option<String>,
    /// TUIO 1.1 UDP target HOST:PORT; repeat for several [default: 127.0.0.1:3333].
    #[arg(long)]
    pub tuio: Vec<String>,
    /// TUIO 2.0 UDP target HOST:PORT; repeat for several [default: none].
    #[arg(long)]
    pub tuio2: Vec<String>,
    /// Send no TUIO over UDP.
    #[arg(long)]
    pub no_tuio: bool,
    /// Token clients must present (required to listen beyond loopback).
    #[arg(long)]
    pub token: Option<String>,
    /// Listen beyond loopback without a token.
    #[arg(long)]
    pub insecure: bool,
    /// Address of the LeapJS endpoint (the Leap service's /v6.json) [default: 127.0.0.1:6437].
    #[arg(long, value_name = "ADDR")]
    pub leap: Option<String>,
    /// Serve no LeapJS endpoint.
    #[arg(long, conflicts_with = "leap")]
    pub no_leap: bool,
    /// Publish to an MQTT broker, mqtt://HOST[:PORT] or mqtts:// for TLS, and serve the nodes --mqtt-subscribe names.
    #[arg(long, value_name = "URL")]
    pub mqtt: Option<String>,
    /// With mqtts://, a PEM file of the CA that signed the broker's certificate [default: the
    /// system's roots].
    #[arg(long, value_name = "FILE", requires = "mqtt")]
    pub mqtt_ca: Option<PathBuf>,
    /// This node's name in the MQTT topics [default: node].
    #[arg(long, value_name = "NAME", requires = "mqtt")]
    pub mqtt_node: Option<String>,
    /// Another node whose hands and gestures to serve here; * for all; repeat for several.
    #[arg(long, value_name = "NODE", requires = "mqtt")]
    pub mqtt_subscribe: Vec<String>,
    /// Play recorded sequences once instead of looping.
    #[arg(long)]
    pub once: bool,
    /// Refuse to start when a camera is missing (by default the server starts and opens the
    /// camera when it appears).
    #[arg(long)]
    pub require_cameras: bool,
    /// Configuration file (TOML): [server], [gestures.*], [segment], [fingertips], [track].
    #[arg(long)]
    pub config: Option<PathBuf>,
}

pub fn run(a: ServeArgs) -> anyhow::Result<()> {
    let mut file = match &a.config {
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
            ServeFile::from_toml(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?
        }
        None => ServeFile::default(),
    };
    let s = &mut file.server;
    if !a.source.is_empty() {
        s.sources = a.source.clone();
    }
    if let Some(h) = &a.http {
        s.http = h.clone();
    }
    if !a.tuio.is_empty() {
        s.tuio = a.tuio.clone();
    }
    if a.no_tuio {
        s.tuio.clear();
        s.tuio2.clear();
    }
    if !a.tuio2.is_empty() {
        s.tuio2 = a.tuio2.clone();
    }
    if a.token.is_some() {
        s.token = a.token.clone();
    }
    s.insecure |= a.insecure;
    if a.leap.is_some() {
        s.leap = a.leap.clone();
    }
    if a.no_leap {
        s.leap = None;
    }
    if let Some(url) = &a.mqtt {
        let m = s.mqtt.get_or_insert_with(Default::default);
        m.url = url.clone();
    }
    if let Some(m) = s.mqtt.as_mut() {
        if a.mqtt_ca.is_some() {
            m.ca_file = a.mqtt_ca.clone();
        }
        if let Some(n) = &a.mqtt_node {
            m.node = n.clone();
        }
        if !a.mqtt_subscribe.is_empty() {
            m.subscribe = a.mqtt_subscribe.clone();
        }
    }
    s.loop_sequences &= !a.once;
    s.wait_for_cameras &= !a.require_cameras;
    let rt = tokio::runtime::Builder::new_multi_thread().enable_all().thread_name("touchless-io").build()?;
    let file_mqtt = file.server.mqtt.clone().filter(|m| !m.url.is_empty());
    rt.block_on(async move {
        let running = serve::start(file).await?;
        tracing::info!("touchless serve: http://{}/ (WebSocket /ws, TUIO /tuio); Ctrl-C to stop", running.addr);
        eprintln!(
            "touchless: serving on http://{} (open it for the demo page; JSON /ws, TUIO /tuio, /health, /metrics, /api/status)",
            running.addr
        );
        if let Some(m) = file_mqtt.as_ref() {
            eprintln!("touchless: publishing to {} as node {}", m.url, m.node);
        }
        if let Some(l) = running.leap_addr {
            eprintln!("touchless: LeapJS apps connect to ws://{l}/v6.json");
        }
        serve::shutdown_signal().await;
        eprintln!("touchless: shutting down");
        running.stop().await;
        anyhow::Ok(())
    })
}
