//! The Leap Motion service's WebSocket on its own listener (127.0.0.1:6437 by default), so
//! LeapJS apps run unchanged: `/v1.json` ... `/v6.json` answer with the version header and
//! the device event, then one Leap frame per frame of the first source, paced like every
//! client (`pace`). Client messages (`enableGestures`, `background`, `focused`,
//! `optimizeHMD`, the old `heartbeat`) are read; only `enableGestures` changes what is sent.
//! Any page may connect, as the Leap service allowed, so the listener stays on loopback unless
//! `--insecure` is given.

use std::sync::Arc;
use std::time::Instant;

use axum::extract::ws::{close_code, CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, State};
use axum::response::Response;
use axum::routing::get;
use axum::Router;
use futures_util::{SinkExt, StreamExt};
use tokio::sync::broadcast;

use super::hub::{FrameMsg, Hub};
use super::pace::Pace;
use super::pace::Pacer;
use super::transport::{pace, ping_msg, read_failed, send_all, ws_config, AppState};
use crate::protocol::leap_json::{self, LeapEncoder};

pub fn router(st: AppState) -> Router {
    Router::new().route("/{file}", get(handler)).with_state(st)
}

async fn handler(ws: WebSocketUpgrade, State(st): State<AppState>, Path(file): Path<String>) -> Response {
    let version = file.strip_prefix('v').and_then(|f| f.strip_suffix(".json")).and_then(|n| n.parse::<u32>().ok());
    let max = st.max_message_bytes;
    ws_config(ws, max).on_upgrade(move |socket| client(socket, st, version))
}

/// What a LeapJS client may send; unknown keys are ignored, as the Leap service did.
#[derive(serde::Deserialize, Default)]
#[serde(rename_all = "camelCase")]
struct LeapClientMsg {
    enable_gestures: Option<bool>,
}

async fn client(socket: WebSocket, st: AppState, version: Option<u32>) {
    let (mut tx, mut rx) = socket.split();
    let Some(version) = version.filter(|v| leap_json::VERSIONS.contains(v)) else {
        // The Leap service's answer to a version it does not speak.
        let frame = CloseFrame { code: close_code::AWAY, reason: "unsupported protocol version; ask for /v1.json to /v6.json".into() };
        let _ = tokio::time::timeout(st.stall_timeout, tx.send(Message::Close(Some(frame)))).await;
        return;
    };
    let hello = [leap_json::header(version), leap_json::device_connect()].map(|t| Some(Message::Text(t.into())));
    if !send_all(&mut tx, [hello[0].clone(), hello[1].clone(), None, None], &st).await {
        return;
    }
    let fps = st.hub.descs.lock().ok().and_then(|d| d.first().map(|d| d.fps)).unwrap_or(30.0);
    let mut frames = st.hub.frames.subscribe();
    let mut gestures = st.hub.gestures.subscribe();
    let mut shutdown = st.shutdown.clone();
    let mut pacer = Pacer::new(st.max_lag);
    let mut enc = LeapEncoder::default();
    let mut last: Option<Arc<FrameMsg>> = None;
    let mut enabled = false;
    loop {
        tokio::select! {
            r = frames.recv() => match r {
                Ok(m) if m.source == 0 => {
                    let ping = match pace(&mut pacer, &st) {
                        Pace::Send(ping) => ping_msg(ping),
                        Pace::Drop => continue,
                        Pace::Cut => return,
                    };
                    let text = enc.frame(m.frame, m.t_ms, fps, &m.hands, &st.leap_space, &st.gestures);
                    last = Some(m);
                    if !send_all(&mut tx, [Some(Message::Text(text.into())), ping, None, None], &st).await {
                        return;
                    }
                }
                Ok(_) => {}
                Err(broadcast::error::RecvError::Lagged(n)) => Hub::inc(&st.hub.counters.dropped_messages, n),
                Err(broadcast::error::RecvError::Closed) => break,
            },
            r = gestures.recv() => match r {
                Ok(g) if enabled && g.source == 0 => enc.push_gestures(&g.events, last.as_ref().map_or(&[], |m| &m.hands), &st.leap_space),
                Ok(_) => {}
                Err(broadcast::error::RecvError::Lagged(n)) => Hub::inc(&st.hub.counters.dropped_messages, n),
                Err(broadcast::error::RecvError::Closed) => break,
            },
            m = rx.next() => match m {
                Some(Ok(Message::Text(t))) => match serde_json::from_str::<LeapClientMsg>(t.as_str()) {
                    Ok(msg) => enabled = msg.enable_gestures.unwrap_or(enabled),
                    Err(_) => Hub::inc(&st.hub.counters.bad_client_messages, 1),
                },
                Some(Ok(Message::Pong(p))) => pacer.pong(&p, Instant::now()),
                Some(Ok(Message::Close(_))) | None => break,
                Some(Ok(_)) => {}
                Some(Err(e)) => {
                    read_failed(&e, &mut tx, &mut rx, &st).await;
                    break;
                }
            },
            _ = shutdown.changed() => {
                let _ = tx.send(Message::Close(None)).await;
                break;
            }
        }
    }
}
