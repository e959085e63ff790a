//! Protocol adapters: tracked hands and gesture events → the formats clients and files
//! speak: [`track_json`] (`touchless-track/1` lines, docs/sequence-format.md), [`ws_json`]
//! (the WebSocket protocol, docs/websocket-protocol.md) and [`tuio`] (TUIO 1.1 and 2.0 OSC
//! bundles) and [`leap_json`] (the Leap Motion service's JSON, for LeapJS apps). They
//! encode; the transports in `crate::serve` send.

pub mod leap_json;
pub mod track_json;
pub mod tuio;
pub mod ws_json;
