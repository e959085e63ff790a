//! Gesture scoring, as the spec says: an output event that starts a gesture (`instant` or
//! `begin`) matches a label of the same kind, and the same direction, shape or letter where
//! the label has one, if its time lies in `[start_ms, end_ms + 250]`; a label matches one
//! event at most. Unmatched events are false positives. Per kind and overall: precision,
//! recall, F1, and the latency (event time − `start_ms`) of the matched events.
//!
//! Events are matched in time order, each to the open label that ends first: for points
//! against intervals this greedy order finds a largest matching. Kinds outside the spec's
//! table (`cursor`, the pointer of cursor-and-select, whose click is the scored `select`)
//! are counted apart and not scored.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::depth::truth::GESTURE_KINDS;
use crate::depth::GestureLabel;

/// Events may come this long after a label's end and still match it (ms).
pub const LATE_MS: f64 = 250.0;

/// One gesture onset from a tracker's output.
#[derive(Debug, Clone, PartialEq)]
pub struct Onset {
    pub kind: String,
    /// Direction, shape or letter: whichever the kind has.
    pub attr: Option<String>,
    pub t_ms: f64,
}

impl Onset {
    pub fn from_event(e: &touchless_gestures::GestureEvent) -> Option<Onset> {
        if !e.is_onset() {
            return None;
        }
        let attr = e.direction.map(|d| d.name().to_string()).or(e.shape.map(|s| s.name().to_string())).or(e.letter.map(|c| c.to_string()));
        Some(Onset { kind: e.kind.name().to_string(), attr, t_ms: e.t_ms })
    }

    /// From a `touchless-track/1` event object and its frame's time.
    pub fn from_json(v: &serde_json::Value, t_ms: f64) -> Option<Onset> {
        let phase = v.get("phase")?.as_str()?;
        if phase != "instant" && phase != "begin" {
            return None;
        }
        let kind = v.get("kind")?.as_str()?.to_string();
        let attr = ["direction", "shape", "letter"].iter().find_map(|k| v.get(*k).and_then(|x| x.as_str()).map(str::to_string));
        Some(Onset { kind, attr, t_ms })
    }
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct KindScore {
    pub labels: usize,
    pub events: usize,
    pub matched: usize,
    pub precision: Option<f64>,
    pub recall: Option<f64>,
    pub f1: Option<f64>,
    pub latency_median_ms: Option<f64>,
    pub latency_max_ms: Option<f64>,
}

#[derive(Debug, Clone, Default, Serialize)]
pub struct GestureReport {
    pub per_kind: BTreeMap<String, KindScore>,
    pub overall: KindScore,
    pub false_positives: usize,
    /// False positives per minute of sequence.
    pub false_per_minute: f64,
    /// Onsets of kinds the spec does not score (by kind).
    pub unscored: BTreeMap<String, usize>,
    pub duration_ms: f64,
}

fn label_attr(l: &GestureLabel) -> Option<&str> {
    l.direction.as_deref().or(l.shape.as_deref()).or(l.letter.as_deref())
}

fn finish(s: &mut KindScore, lat: &mut [f64]) {
    s.precision = (s.events > 0).then(|| s.matched as f64 / s.events as f64);
    s.recall = (s.labels > 0).then(|| s.matched as f64 / s.labels as f64);
    s.f1 = match (s.precision, s.recall) {
        (Some(p), Some(r)) if p + r > 0.0 => Some(2.0 * p * r / (p + r)),
        (Some(_), Some(_)) => Some(0.0),
        // No labels and no events of this kind: nothing to score.
        _ => None,
    };
    lat.sort_by(f64::total_cmp);
    s.latency_median_ms = (!lat.is_empty()).then(|| {
        let n = lat.len();
        if n % 2 == 1 {
            lat[n / 2]
        } else {
            0.5 * (lat[n / 2 - 1] + lat[n / 2])
        }
    });
    s.latency_max_ms = lat.last().copied();
}

/// Score onsets against labels over a sequence lasting `duration_ms`.
pub fn score(labels: &[GestureLabel], onsets: &[Onset], duration_ms: f64) -> GestureReport {
    let mut order: Vec<usize> = (0..onsets.len()).collect();
    order.sort_by(|&a, &b| onsets[a].t_ms.total_cmp(&onsets[b].t_ms));
    let mut used = vec![false; labels.len()];
    let mut rep = GestureReport { duration_ms, ..Default::default() };
    let mut lat: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for k in GESTURE_KINDS.iter().filter(|k| labels.iter().any(|l| l.kind == **k) || onsets.iter().any(|o| o.kind == **k)) {
        rep.per_kind.insert(k.to_string(), KindScore::default());
    }
    for l in labels {
        rep.per_kind.entry(l.kind.clone()).or_default().labels += 1;
    }
    for &i in &order {
        let o = &onsets[i];
        if !GESTURE_KINDS.contains(&o.kind.as_str()) {
            *rep.unscored.entry(o.kind.clone()).or_default() += 1;
            continue;
        }
        let s = rep.per_kind.entry(o.kind.clone()).or_default();
        s.events += 1;
        let best = (0..labels.len())
            .filter(|&j| {
                let l = &labels[j];
                !used[j]
                    && l.kind == o.kind
                    && label_attr(l).is_none_or(|a| o.attr.as_deref() == Some(a))
                    && o.t_ms >= l.start_ms
                    && o.t_ms <= l.end_ms + LATE_MS
            })
            .min_by(|&a, &b| labels[a].end_ms.total_cmp(&labels[b].end_ms));
        match best {
            Some(j) => {
                used[j] = true;
                s.matched += 1;
                lat.entry(o.kind.clone()).or_default().push(o.t_ms - labels[j].start_ms);
            }
            None => rep.false_positives += 1,
        }
    }
    let mut all_lat = Vec::new();
    for (k, s) in rep.per_kind.iter_mut() {
        let mut l = lat.remove(k).unwrap_or_default();
        all_lat.extend_from_slice(&l);
        finish(s, &mut l);
        rep.overall.labels += s.labels;
        rep.overall.events += s.events;
        rep.overall.matched += s.matched;
    }
    finish(&mut rep.overall, &mut all_lat);
    rep.false_per_minute = if duration_ms > 0.0 { rep.false_positives as f64 / (duration_ms / 60_000.0) } else { 0.0 };
    rep
}

#[cfg(test)]
mod tests {
    use super::*;

    fn label(kind: &str, dir: Option<&str>, s: f64, e: f64) -> GestureLabel {
        GestureLabel {
            kind: kind.into(),
            direction: dir.map(Into::into),
            shape: None,
            letter: None,
            hands: vec![0],
            start_ms: s,
            end_ms: e,
        }
    }
    fn onset(kind: &str, attr: Option<&str>, t: f64) -> Onset {
        Onset { kind: kind.into(), attr: attr.map(Into::into), t_ms: t }
    }

    #[test]
    fn matches_per_the_spec() {
        let labels = [
            label("swipe", Some("left"), 1000.0, 1400.0),
            label("swipe", Some("right"), 3000.0, 3300.0),
            label("grasp", None, 5000.0, 5200.0),
        ];
        let onsets = [
            onset("swipe", Some("left"), 1100.0), // TP, latency 100
            onset("swipe", Some("left"), 1200.0), // second event for the same label: FP
            onset("swipe", Some("left"), 3100.0), // wrong direction: FP
            onset("grasp", None, 5450.0),         // within end + 250: TP
            onset("cursor", None, 100.0),         // unscored
        ];
        let r = score(&labels, &onsets, 60_000.0);
        let sw = &r.per_kind["swipe"];
        assert_eq!((sw.labels, sw.events, sw.matched), (2, 3, 1));
        assert_eq!(sw.latency_median_ms, Some(100.0));
        assert_eq!(r.per_kind["grasp"].matched, 1);
        assert_eq!(r.false_positives, 2);
        assert!((r.false_per_minute - 2.0).abs() < 1e-9);
        assert_eq!(r.unscored["cursor"], 1);
        assert!((r.overall.precision.expect("p") - 0.5).abs() < 1e-9);
        assert!((r.overall.recall.expect("r") - 2.0 / 3.0).abs() < 1e-9);
        // Just outside the late window: no match.
        let r = score(&labels[2..], &[onset("grasp", None, 5451.0)], 1000.0);
        assert_eq!(r.overall.matched, 0);
    }

    #[test]
    fn an_early_event_takes_the_label_that_ends_first() {
        let labels = [label("push", None, 0.0, 2000.0), label("push", None, 500.0, 700.0)];
        let r = score(&labels, &[onset("push", None, 600.0), onset("push", None, 1500.0)], 3000.0);
        assert_eq!(r.overall.matched, 2);
    }
}
