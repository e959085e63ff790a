//! Protocol adapters: tracked hands → the formats clients and files speak. So far the
//! `touchless-track/1` JSON lines of `docs/sequence-format.md`.

pub mod track_json;
