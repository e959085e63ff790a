//! Rejecting extrema that are not fingertips, and refining the ones that are.

use super::palm::Split;
use super::{dist3, Candidate, Detector, HandObservation, Tip, Verdict, View};
use crate::depth::{DepthMm, Intrinsics};
use crate::forest::{Forest, Image, PARTS};
use crate::hand::part;

/// Palm radii below this are taken as this (mm): a palm so small is a measuring error.
const MIN_RADIUS_MM: f32 = 5.0;
/// The refined tip is a full-resolution pixel within this of the grid's tip, in depth and
/// in 3D (mm).
const REFINE_REACH_MM: f32 = 12.0;
/// Readings within this depth of a tip are its finger's (mm).
const FINGER_DEPTH_MM: f32 = 15.0;

/// With the labels verdict, the geodesic search goes on down to extrema this far (mm) from
/// every earlier source: about a finger's breadth (a child's 13 mm, an adult's 18-20), so
/// that the tips of fingers held together, a breadth apart along the hand's end, are each
/// looked at.
pub const LABEL_PROMINENCE_MM: f32 = 15.0;

/// A candidate's patch of labelled pixels: (2 × `LABEL_PATCH_PX` + 1)² pixels round it.
const LABEL_PATCH_PX: i32 = 1;

/// The share of a candidate's patch the forest must call forearm for it to be forearm.
const FOREARM_SHARE: f32 = 0.5;

/// The share of a candidate's patch the forest must call distal for it to be a tip. Below
/// half: a forest trained on hands at every turn spreads a fingertip's votes over the
/// distal and middle segments of neighbouring fingers. Much lower admits the tips of curled
/// fingers, which are distal too (no fist sphere sorts them out: it also drops extended
/// fingers of hands whose palm the Kinect's fattened outline widens).
const TIP_SHARE: f32 = 0.4;

/// What the forest's labels say of the extremum at image point `px`: `None` where they
/// call it a distal segment (a tip), else the verdict; and the patch's shares
/// ([`Candidate::part_shares`]).
fn label_verdict(forest: &Forest, view: &View<'_>, px: [f32; 2]) -> (Option<Verdict>, [f32; 5]) {
    let img = Image {
        depth: view.z.raw(),
        width: view.width as usize,
        height: view.height as usize,
        scale_mm: view.z.scale(),
        fx: view.k.fx as f32,
        fy: view.k.fy as f32,
        far_mm: view.cut_mm,
    };
    let mut scores = [0u32; PARTS];
    forest.patch_scores(&img, px[0].round() as i32, px[1].round() as i32, LABEL_PATCH_PX, &mut scores);
    let total = scores.iter().sum::<u32>() as f32;
    let segment = |k: usize| (0..5).map(|f| scores[part::digit(f, k) as usize]).sum::<u32>() as f32;
    let distal = segment(2);
    let share = |x: f32| if total > 0.0 { x / total } else { 0.0 };
    let shares = [
        share(scores[part::FOREARM as usize] as f32),
        share(scores[part::PALM as usize] as f32),
        share(segment(0)),
        share(segment(1)),
        share(distal),
    ];
    let verdict = if total <= 0.0 {
        Some(Verdict::NotDistal)
    } else if scores[part::FOREARM as usize] as f32 >= FOREARM_SHARE * total {
        Some(Verdict::Forearm)
    } else if distal < TIP_SHARE * total {
        Some(Verdict::NotDistal)
    } else {
        None
    };
    (verdict, shares)
}

/// The labels verdict on the extremum at grid node `node`, with the forest's part shares
/// under it where the forest was asked: the cheap tests first, so it is asked only of
/// extrema that could still be a tip.
fn labelled(
    forest: &Forest,
    view: &View<'_>,
    (geo, g): (&super::geodesic::Geodesic, &super::Grid),
    cfg: &super::FingertipConfig,
    node: usize,
    out: &HandObservation,
    (visit, seen): (&mut Vec<u32>, &mut Vec<u32>),
) -> (Verdict, [f32; 5]) {
    let pos = g.node_pos[node];
    if out.hand.tips.len() >= 5 {
        (Verdict::Surplus, [0.0; 5])
    } else if !geo.is_extremity(g, node, cfg.extremity_mm, visit, seen) {
        // Not the furthest point from the palm centre round it, as a fingertip is: a point
        // on the side of a finger near its tip, or a curled finger's knuckle (both labelled
        // distal too).
        (Verdict::Weak, [0.0; 5])
    } else if out.candidates.iter().any(|c| c.verdict == Verdict::Tip && dist3(c.pos_mm, pos) < cfg.merge_mm) {
        (Verdict::Duplicate, [0.0; 5])
    } else {
        let (v, shares) = label_verdict(forest, view, g.node_px[node]);
        (v.unwrap_or(Verdict::Tip), shares)
    }
}

/// The geodesic distance (to the nearest earlier source) below which an extremum is too
/// weak to be a finger (mm).
pub(super) fn prominence_mm(cfg: &super::FingertipConfig, split: &Split) -> f32 {
    if split.partial {
        return cfg.piece_tip_mm;
    }
    let r = split.radius_mm.max(MIN_RADIUS_MM);
    let cap = if cfg.prominence_palm_cap > 0.0 { cfg.prominence_palm_cap * r } else { f32::INFINITY };
    split.arm_radius_mm.map_or(cfg.prominence_factor * r, |a| (cfg.prominence_arm_factor * a).min(cap))
}

/// The wrist penalty of eq. 3.9: the fraction of path vertices inside the wrist ellipse
/// (Mahalanobis distance below 3, eq. 3.8) from which the path goes deeper. "Deeper" is
/// judged `ahead` vertices on (about 12 mm of path) against `rise_mm` plus the depth noise
/// at that distance, so sensor noise and quantisation do not read as a slope. With the arm's
/// direction known (`arm`: palm centre and unit direction, image), only vertices on the
/// arm's side of the palm centre count: the wrist lies towards the forearm, and a hand that
/// leans back sends its fingertip paths deeper too, but away from the arm.
pub fn wrist_penalty(
    path: &[u32],
    pos: &[[f32; 3]],
    px: &[[f32; 2]],
    wrist: ([f32; 2], [[f32; 2]; 2]),
    rise_mm: f32,
    ahead: usize,
    arm: Option<([f32; 2], [f32; 2])>,
) -> f32 {
    if path.len() < 2 {
        return 0.0;
    }
    let (c, inv) = wrist;
    let mut score = 0usize;
    for i in 0..path.len() - 1 {
        let a = path[i] as usize;
        let b = path[(i + ahead).min(path.len() - 1)] as usize;
        let p = px[a];
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        let m = dx * (inv[0][0] * dx + inv[0][1] * dy) + dy * (inv[1][0] * dx + inv[1][1] * dy);
        let zm = pos[a][2] / 1000.0;
        let arm_side = arm.is_none_or(|(pc, d)| (p[0] - pc[0]) * d[0] + (p[1] - pc[1]) * d[1] > 0.0);
        if m < 9.0 && arm_side && pos[b][2] > pos[a][2] + rise_mm + 3.0 * zm * zm {
            score += 1;
        }
    }
    score as f32 / path.len() as f32
}

/// Whether image point `px` points back along the arm from the palm centre `cpx`: beyond
/// 0.9 palm radii (`r_px`) towards it, within 45° of its direction.
#[inline]
fn points_at_arm(split: &Split, cpx: [f32; 2], r_px: f32, px: [f32; 2]) -> bool {
    along_arm(split, cpx, px).is_some_and(|along| {
        let (dx, dy) = (px[0] - cpx[0], px[1] - cpx[1]);
        along > 0.9 * r_px && along > 0.7 * (dx * dx + dy * dy).sqrt()
    })
}

/// How far image point `px` lies from the palm centre `cpx` along the arm's direction (px),
/// when that is known.
#[inline]
fn along_arm(split: &Split, cpx: [f32; 2], px: [f32; 2]) -> Option<f32> {
    split.arm_dir.map(|d| (px[0] - cpx[0]) * d[0] + (px[1] - cpx[1]) * d[1])
}

/// Whether `node` lies on the forearm band the search may cross (a digit's tip lies beyond
/// it).
#[inline]
fn on_forearm(g: &super::Grid, node: usize) -> bool {
    g.node_forearm.get(node).copied().unwrap_or(false)
}

/// The test `classify` rejects forearm extrema by (pointing back along the arm, or lying on
/// the forearm band), as a predicate over nodes: the search does not count such extrema
/// against its budget, so a forearm seen in several pieces cannot crowd out a finger.
pub(super) fn forearm_test<'a>(g: &'a super::Grid, split: &'a Split, k: &Intrinsics) -> impl Fn(usize) -> bool + 'a {
    let cpx = g.node_px[split.centre];
    let r_px = split.radius_mm.max(MIN_RADIUS_MM) * k.fx as f32 / g.node_pos[split.centre][2].max(1.0);
    move |node| points_at_arm(split, cpx, r_px, g.node_px[node]) || on_forearm(g, node)
}

/// A hand's measures the rejection tests share, from its split: the palm centre (mm, image),
/// the palm radius (mm, at least 5; and in pixels), the fist sphere's radius, the widest neck a finger has, and the
/// hand's size unit (the forearm's half-width when seen, else the palm's radius; mm).
struct Measures {
    centre: [f32; 3],
    cpx: [f32; 2],
    r: f32,
    r_px: f32,
    beta: f32,
    neck_max: f32,
    unit: f32,
    /// The sensor's minimum range, when the hand reaches nearer than it (`near_floor`).
    floor: Option<f32>,
    /// The path ratio of a curling finger on this grid (`FingertipConfig::curl_path_ratio`).
    curl: f32,
}

impl Measures {
    fn new(cfg: &super::FingertipConfig, g: &super::Grid, split: &Split, z: DepthMm<'_>, width: u32, k: &Intrinsics) -> Self {
        let centre = g.node_pos[split.centre];
        let r = split.radius_mm.max(MIN_RADIUS_MM);
        Measures {
            centre,
            cpx: g.node_px[split.centre],
            r,
            r_px: r * k.fx as f32 / centre[2].max(1.0),
            // The fist sphere (eq. 3.11): its radius from the hand's size measured at run
            // time, the forearm's width when it is seen (pose-independent), else the palm's.
            beta: split.arm_radius_mm.map_or(cfg.fist_factor * r, |a| cfg.fist_arm_factor * a),
            neck_max: split.arm_radius_mm.map_or(cfg.neck_factor * r, |a| cfg.neck_arm_factor * a),
            unit: split.arm_radius_mm.unwrap_or(r),
            floor: near_floor(cfg, g, z, width),
            curl: if g.quincunx { cfg.curl_path_ratio_quincunx } else { cfg.curl_path_ratio },
        }
    }

    /// A knuckle of a curled finger passes the fist sphere only just, and is wide: a
    /// fingertip that close to the sphere is a narrow one.
    fn knuckle(&self, cfg: &super::FingertipConfig, pos: [f32; 3], neck: f32) -> bool {
        dist3(pos, self.centre) < cfg.knuckle_strength * self.beta && neck > cfg.knuckle_neck * self.unit
    }

    /// A curling finger (`FingertipConfig::curl_path_ratio`): near the palm, at the end of a
    /// surface path much longer than the straight line.
    /// Whether the extremum at `pos` (with its finger's `neck` and its geodesic distance
    /// from the palm centre) is a curled finger's, for the rules verdict. Fingers reaching
    /// in from the border (a partial split) have no palm to measure a fist by: a finger is
    /// narrow. They have no forearm or wrist either, so the rules' later tests pass them (no
    /// arm direction, no forearm node, no wrist ellipse).
    fn fist(&self, cfg: &super::FingertipConfig, split: &Split, pos: [f32; 3], neck: f32, from_centre_mm: f32) -> bool {
        if split.partial {
            neck > cfg.piece_neck_mm || beyond(cfg.piece_recede_mm, pos[2], self.centre[2])
        } else {
            dist3(pos, self.centre) <= self.beta
                || neck > self.neck_max
                || self.knuckle(cfg, pos, neck)
                || self.curled(cfg, pos, from_centre_mm)
        }
    }

    fn curled(&self, cfg: &super::FingertipConfig, pos: [f32; 3], from_centre_mm: f32) -> bool {
        let d = dist3(pos, self.centre);
        self.curl > 0.0 && d < cfg.curl_reach_radii * self.r && from_centre_mm > self.curl * d
    }
}

/// Two hands cannot both end at one point of the surface (`cross_hand_merge_mm`): of two
/// tips of different hands closer than `mm`, the weaker goes (the one standing out less
/// from its palm), so a finger over the other hand is one tip, not one per hand.
pub fn one_tip_per_point(obs: &mut [HandObservation], mm: f32) {
    for b in 1..obs.len() {
        let (head, tail) = obs.split_at_mut(b);
        let y = &mut tail[0];
        for x in head.iter_mut() {
            let mut i = 0;
            while i < x.hand.tips.len() {
                let p = x.hand.tips[i];
                match y.hand.tips.iter().position(|q| dist3(p.pos_mm, q.pos_mm) < mm) {
                    Some(j) if y.hand.tips[j].strength >= p.strength => {
                        x.hand.tips.remove(i);
                        continue;
                    }
                    Some(j) => {
                        y.hand.tips.remove(j);
                    }
                    None => {}
                }
                i += 1;
            }
        }
    }
}

pub(super) fn classify(det: &mut Detector, split: &Split, view: View<'_>, out: &mut HandObservation) {
    let View { z, k, width, .. } = view;
    let cfg = det.config;
    let g = &det.grid;
    let m = Measures::new(&cfg, g, split, z, width, k);
    let (centre, cpx) = (m.centre, m.cpx);
    let prominence = prominence_mm(&cfg, split);
    let pitch_mm = g.node_step_px() * centre[2].max(1.0) / k.fx as f32;
    let ahead = ((12.0 / pitch_mm).round() as usize).max(1);
    let labels = det.forest.as_deref().filter(|_| cfg.verdict == super::TipVerdict::Labels);
    let (visit, seen) = (&mut det.scratch_visit, &mut det.scratch_seen);
    for ex in det.extrema.iter() {
        let pos = g.node_pos[ex.node];
        let px = g.node_px[ex.node];
        let path = &det.geo.paths[ex.path.0 as usize..ex.path.1 as usize];
        let penalty = split
            .wrist
            .map_or(0.0, |w| wrist_penalty(path, &g.node_pos, &g.node_px, w, cfg.depth_rise_mm, ahead, split.arm_dir.map(|d| (cpx, d))));
        let neck = neck_radius(path, &g.node_pos, &g.node_radius, cfg.neck_mm);
        let from_centre_mm = det.geo.from_centre.get(ex.node).copied().unwrap_or(0.0);
        // A wrist extremum lies at the wrist, on the arm's side of the palm centre. A thumb
        // held up beside the hand starts at the palm's base, so its path crosses the wrist
        // ellipse going deeper too, but it ends on the far side.
        let arm_side = || !cfg.wrist_arm_side || along_arm(split, cpx, px).is_none_or(|a| a > 0.0);
        let mut part_shares = [0.0; 5];
        let verdict = if let Some(f) = labels {
            let v;
            (v, part_shares) = labelled(f, &view, (&det.geo, g), &cfg, ex.node, out, (&mut *visit, &mut *seen));
            v
        } else if m.fist(&cfg, split, pos, neck, from_centre_mm) {
            Verdict::Fist
        } else if points_at_arm(split, cpx, m.r_px, px) || on_forearm(g, ex.node) {
            Verdict::Forearm
        } else if penalty >= cfg.wrist_threshold && arm_side() {
            Verdict::Wrist
        } else if ex.distance_mm < prominence || !det.geo.is_extremity(g, ex.node, cfg.extremity_mm, visit, seen) {
            Verdict::Weak
        } else if out.candidates.iter().any(|c| c.verdict == Verdict::Tip && dist3(c.pos_mm, pos) < cfg.merge_mm) {
            Verdict::Duplicate
        } else if out.hand.tips.len() >= 5 {
            Verdict::Surplus
        } else {
            Verdict::Tip
        };
        out.candidates.push(Candidate {
            pos_mm: pos,
            px,
            geodesic_mm: ex.distance_mm,
            wrist_penalty: penalty,
            from_centre_mm,
            euclid_mm: dist3(pos, centre),
            neck_mm: neck,
            part_shares,
            verdict,
        });
        if verdict == Verdict::Tip {
            finish_tip(g, &cfg, path, pos, &m, view, out);
        }
    }
    if cfg.fused_ratio > 0.0 && !split.partial && out.hand.tips.len() < 5 && labels.is_none() {
        fused_tips(det, split, &m, view, out);
    }
    let g = &det.grid;
    // Closed: a wide far end, and no fingertip but at that far end (a fist's front).
    if let Some(f) = split.far_node.filter(|_| cfg.fist_front_ratio > 0.0) {
        let far = g.node_pos[f];
        let at_front = |p: [f32; 3]| dist3(p, far) < cfg.fist_front_mm;
        let tips_at_front = out.candidates.iter().filter(|c| c.verdict == Verdict::Tip).all(|c| at_front(c.pos_mm));
        out.hand.facts.closed = split.front_radius_mm >= cfg.fist_front_ratio * m.r
            && out.hand.tips.len() <= 1
            && out.hand.facts.border_tips == 0
            && tips_at_front;
    }
}

/// Tips of fingers held together (`FingertipConfig::fused_ratio`). Two fingers that touch
/// along their length part only near their tips, so the second finger's tip lies close to
/// the first one's, geodesically: the search's extremum on that finger is a point on its side,
/// well short of the tip, and too weak. Its tip is still an end of the hand: a local maximum
/// of the distance from the palm centre. It is taken for a tip when, besides passing the
/// tests every tip passes (beyond the fist sphere, narrow, not on the forearm), the way to the
/// nearest source runs round a fork: `fused_ratio` times the straight distance, and at least
/// `fused_min_mm`. A point on a finger's side, whose way to its own tip is nearly straight,
/// is not one.
fn fused_tips(det: &mut Detector, split: &Split, m: &Measures, view: View<'_>, out: &mut HandObservation) {
    let cfg = det.config;
    // The last extremum the search found spreads as a source too.
    det.geo.settle(&det.grid);
    let (g, geo) = (&det.grid, &det.geo);
    let (visit, seen) = (&mut det.scratch_visit, &mut det.scratch_seen);
    let (centre, beta) = (m.centre, m.beta);
    for i in 0..g.node_pos.len() {
        if out.hand.tips.len() >= 5 {
            break;
        }
        let (dc, de) = (geo.from_centre[i], geo.dist[i]);
        // (The geodesic distance bounds the straight one: most nodes stop here.)
        if !(dc > beta && de >= cfg.fused_min_mm && de.is_finite()) {
            continue;
        }
        // A strict local maximum of the distance from the palm centre (the first of equals).
        if g.node_nbr[i].iter().any(|&v| {
            let v = v as usize;
            v != i && (geo.from_centre[v] > dc || (geo.from_centre[v] == dc && v < i))
        }) {
            continue;
        }
        let (pos, px) = (g.node_pos[i], g.node_px[i]);
        if dist3(pos, centre) <= beta || on_forearm(g, i) || points_at_arm(split, m.cpx, m.r_px, px) {
            continue;
        }
        if out.candidates.iter().any(|c| c.verdict == Verdict::Tip && dist3(c.pos_mm, pos) < cfg.merge_mm) {
            continue;
        }
        // Measured across the image: a node at the silhouette that reads deeper than its
        // neighbours has none within a 3D radius.
        if !geo.is_planar_extremity(g, i, cfg.extremity_mm, visit, seen) {
            continue;
        }
        // The way from the nearest source, for the fork and the finger's width and direction.
        visit.clear();
        let mut x = i;
        while visit.len() < g.node_pos.len() {
            visit.push(x as u32);
            let p = geo.pred[x] as usize;
            if p == x {
                break;
            }
            x = p;
        }
        visit.reverse();
        let path = &visit[..];
        let source = path[0] as usize;
        if source == split.centre || de < cfg.fused_ratio * dist3(pos, g.node_pos[source]) {
            continue;
        }
        let neck = neck_radius(path, &g.node_pos, &g.node_radius, cfg.neck_mm);
        if neck > m.neck_max || m.knuckle(&cfg, pos, neck) {
            continue;
        }
        out.candidates.push(Candidate {
            pos_mm: pos,
            px,
            geodesic_mm: de,
            wrist_penalty: 0.0,
            from_centre_mm: dc,
            euclid_mm: dist3(pos, centre),
            neck_mm: neck,
            part_shares: [0.0; 5],
            verdict: Verdict::Tip,
        });
        finish_tip(g, &cfg, path, pos, m, view, out);
    }
}

/// Pixels beyond a rim that read nothing, for the gap beside it to be a hole the sensor's
/// minimum range made. A silhouette's gap is narrower: the grazing surface and the pixels
/// that mix it with the background behind, one or two pixels, then the background.
const HOLE_PX: i64 = 3;

/// Whether pixel (x, y) lies on the rim of a hole: in one of the four directions, the next
/// `HOLE_PX` pixels, all in the image, read nothing.
fn beside_hole(z: DepthMm<'_>, w: usize, h: usize, x: usize, y: usize) -> bool {
    let dropped = |x: i64, y: i64| x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h && z.at(y as usize * w + x as usize) <= 0.0;
    let (x, y) = (x as i64, y as i64);
    [(-1, 0), (1, 0), (0, -1), (0, 1)].iter().any(|&(dx, dy)| (1..=HOLE_PX).all(|s| dropped(x + s * dx, y + s * dy)))
}

/// Whether a pixel within `r` pixels of `px` reads no deeper than `limit_mm` and lies on
/// the rim of a hole (`beside_hole`): the tip at `px` lies on the rim of a hole the sensor's
/// minimum range made.
fn on_rim(z: DepthMm<'_>, width: u32, px: [f32; 2], r: u32, limit_mm: f32) -> bool {
    let (w, r) = (width as usize, r as i64);
    let h = z.len() / w.max(1);
    let (u, v) = (px[0].round() as i64, px[1].round() as i64);
    for y in (v - r).max(0)..(v + r + 1).min(h as i64) {
        for x in (u - r).max(0)..(u + r + 1).min(w as i64) {
            let (x, y) = (x as usize, y as usize);
            let d = z.at(y * w + x);
            if d > 0.0 && d <= limit_mm && beside_hole(z, w, h, x, y) {
                return true;
            }
        }
    }
    false
}

/// The sensor's minimum range (`FingertipConfig::sensor_min_mm`), when the hand on grid `g`
/// reaches it: a reading within `near_band_mm` of the range lies on a hole's rim. Judged
/// at full resolution in the lattice cells of the nodes near the hand's nearest node (the
/// lattice's nearest point can lie a few millimetres behind the hand's).
fn near_floor(cfg: &super::FingertipConfig, g: &super::Grid, z: DepthMm<'_>, width: u32) -> Option<f32> {
    const CELL_MM: f32 = 8.0;
    let range = cfg.sensor_min_mm;
    if range <= 0.0 || cfg.near_band_mm <= 0.0 {
        return None;
    }
    let node_min = g.node_pos.iter().fold(f32::INFINITY, |m, p| m.min(p[2]));
    // (No node at all: `node_min` is infinite.) A reading well inside the range shows that
    // the range the source gave is wrong: then nothing is judged by it.
    if node_min > range + cfg.near_band_mm + CELL_MM || node_min < range - cfg.near_band_mm {
        return None;
    }
    let (w, s) = (width as usize, g.stride.max(1) as usize);
    let h = z.len() / w.max(1);
    let limit = range + cfg.near_band_mm;
    // The cells (pixel blocks from each node's pixel) of the nodes near the nearest one.
    let mut cells = g.node_pos.iter().zip(&g.node_px).filter(|(p, _)| p[2] <= node_min + CELL_MM);
    let rim = cells.any(|(_, u)| {
        let (x0, y0) = (u[0] as usize, u[1] as usize);
        (y0..(y0 + s).min(h)).any(|y| {
            (x0..(x0 + s).min(w)).any(|x| {
                let d = z.at(y * w + x);
                d > 0.0 && d <= limit && beside_hole(z, w, h, x, y)
            })
        })
    });
    rim.then_some(range)
}

/// The tip of a finger whose extremum (at `pos`, reached along `path`) passed: refined at
/// full resolution and added to `out`, or, for a finger that runs off the image, counted as
/// one the border cuts (its candidate, the last one, is marked so).
fn finish_tip(
    g: &super::Grid,
    cfg: &super::FingertipConfig,
    path: &[u32],
    pos: [f32; 3],
    m: &Measures,
    view: View<'_>,
    out: &mut HandObservation,
) {
    let View { z, k, width, height, .. } = view;
    let back = back_point(path, &g.node_pos, pos, cfg.finger_axis_mm).unwrap_or(m.centre);
    // On a quincunx the finger's end can lie a lattice point beyond its last node: the
    // window reaches one stride further.
    let mut tip = refine(if g.quincunx { 2 * g.stride } else { g.stride }, pos, back, view);
    if m.floor
        .is_some_and(|f| on_rim(z, width, tip.px, cfg.near_tip_px, f + cfg.near_band_mm) || beyond(cfg.near_reach_mm, tip.pos_mm[2], f))
    {
        if let Some(c) = out.candidates.last_mut() {
            c.verdict = Verdict::TooNear;
        }
        return;
    }
    // A finger that runs off the image ends at the border, not at its tip: the tip is not
    // seen, and the border pixel is no fingertip.
    if runs_off(tip, z, width, height, k) {
        if let Some(c) = out.candidates.last_mut() {
            c.verdict = Verdict::Border;
        }
        if let Some(b) = out.hand.facts.border_mm.get_mut(out.hand.facts.border_tips as usize) {
            *b = tip.pos_mm;
            out.hand.facts.border_tips += 1;
        }
        return;
    }
    tip.strength = dist3(pos, m.centre) / m.beta.max(1.0);
    tip.pos_mm = behind(tip.pos_mm, cfg.tip_depth_mm);
    out.hand.tips.push(tip);
}

/// Whether depth `z_mm` lies more than `mm` behind depth `from_mm` (`mm` 0: never). For
/// `FingertipConfig::near_reach_mm` and `piece_recede_mm`.
fn beyond(mm: f32, z_mm: f32, from_mm: f32) -> bool {
    mm > 0.0 && z_mm > from_mm + mm
}

/// `p` moved `mm` further along its viewing ray (its pixel stays the same). The sensor sees
/// the front of the rounded fingertip; the tip, its extreme point, lies on the silhouette at
/// about the depth of the finger's axis, a few millimetres behind the nearest reading.
fn behind(p: [f32; 3], mm: f32) -> [f32; 3] {
    let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    if n.is_nan() || n <= 0.0 || mm == 0.0 {
        return p;
    }
    let s = 1.0 + mm / n;
    [p[0] * s, p[1] * s, p[2] * s]
}

/// The median distance-transform radius of the path's last `mm` (3D length) before the
/// tip, leaving out the tip's own few millimetres: a finger's half-width for a fingertip, the
/// fist's for a knuckle.
fn neck_radius(path: &[u32], pos: &[[f32; 3]], radius: &[f32], mm: f32) -> f32 {
    let mut vals = [0.0f32; 48];
    let mut n = 0;
    let mut len = 0.0;
    let mut prev: Option<[f32; 3]> = None;
    for &i in path.iter().rev() {
        let p = pos[i as usize];
        if let Some(q) = prev {
            len += dist3(p, q);
        }
        prev = Some(p);
        if len > mm {
            break;
        }
        if len >= 0.25 * mm && n < vals.len() {
            vals[n] = radius[i as usize];
            n += 1;
        }
    }
    if n == 0 {
        return 0.0;
    }
    let v = &mut vals[..n];
    v.sort_unstable_by(f32::total_cmp);
    v[n / 2]
}

/// The path vertex about `mm` (3D) back from the tip, for the finger's direction.
fn back_point(path: &[u32], pos: &[[f32; 3]], tip: [f32; 3], mm: f32) -> Option<[f32; 3]> {
    path.iter().rev().map(|&i| pos[i as usize]).find(|&p| dist3(p, tip) >= mm)
}

/// Whether the surface at `tip` continues to the image border: within `BORDER_PX` of an
/// edge, every pixel from the tip outwards to that edge holds a reading within 15 mm of the
/// tip's depth, but for the last two (a sensor's outermost pixels are often dropped). Where
/// those last pixels are empty and the tip lies at least 2 px inside, the finger may as well
/// end there: it runs off only if it is as wide at the tip (at least 0.6 times) as 6 mm
/// behind it, as a finger cut by the dropped pixels is; a fingertip's rounded end is much
/// narrower.
pub(super) fn runs_off(tip: Tip, z: DepthMm<'_>, width: u32, height: u32, k: &Intrinsics) -> bool {
    const BORDER_PX: i32 = 5;
    let (w, h) = (width as i32, height as i32);
    let (u, v) = (tip.px[0].round() as i32, tip.px[1].round() as i32);
    let zt = tip.pos_mm[2];
    let at = |x: i32, y: i32| -> bool {
        (0..w).contains(&x) && (0..h).contains(&y) && {
            let zp = z.at(y as usize * width as usize + x as usize);
            zp > 0.0 && (zp - zt).abs() < FINGER_DEPTH_MM
        }
    };
    // (steps to the edge, direction) for each edge near the tip.
    let edges = [(u, (-1, 0)), (w - 1 - u, (1, 0)), (v, (0, -1)), (h - 1 - v, (0, 1))];
    // The hand's width across the direction (dx, dy) at `back` pixels behind the tip.
    let across = |back: i32, dx: i32, dy: i32| -> i32 {
        let (cu, cv) = (u - back * dx, v - back * dy);
        let (px, py) = (dy, dx);
        let mut n = 0;
        for sign in [-1, 1] {
            for s in 1..=40 {
                if !at(cu + sign * s * px, cv + sign * s * py) {
                    break;
                }
                n += 1;
            }
        }
        n + at(cu, cv) as i32
    };
    let cap_px = ((6.0 * k.fx as f32 / zt.max(1.0)).round() as i32).clamp(2, 12);
    edges.iter().any(|&(steps, (dx, dy))| {
        // The sensor's outermost pixels are often dropped: the last two steps may be empty.
        let reaches = (0..=BORDER_PX).contains(&steps) && (1..=steps).all(|s| s >= steps - 1 || at(u + s * dx, v + s * dy));
        if !reaches {
            return false;
        }
        // Unless the finger is seen to end there (its rounded end).
        let touches = (1..=steps).all(|s| at(u + s * dx, v + s * dy));
        touches || steps < 2 || (across(0, dx, dy) as f32) >= 0.6 * across(cap_px, dx, dy) as f32
    })
}

/// Move a grid tip to the full-resolution blob pixel furthest along the finger.
fn refine(stride: u32, tip: [f32; 3], back: [f32; 3], view: View<'_>) -> Tip {
    let View { z, k, width, height, .. } = view;
    let mut dir = [tip[0] - back[0], tip[1] - back[1], tip[2] - back[2]];
    let len = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
    let Some([tu, tv]) = k.image_from_camera(tip) else { return Tip { pos_mm: tip, px: [0.0, 0.0], strength: 0.0, finger: None } };
    if len < 1e-3 {
        return Tip { pos_mm: tip, px: [tu, tv], strength: 0.0, finger: None };
    }
    dir.iter_mut().for_each(|d| *d /= len);
    let reach = stride as i32 + 2;
    let (w, h) = (width as i32, height as i32);
    let (cu, cv) = (tu.round() as i32, tv.round() as i32);
    let mut best = (tip, [tu, tv]);
    let reach = reach.min(MAX_W as i32 / 2);
    let ww = 2 * reach + 1;
    // Full-resolution pixels near the tip (blobs list only lattice pixels), and the furthest
    // of them along the finger, which must be connected to the tip: a neighbouring finger
    // across a gap narrower than the window is not this finger's end. The furthest is taken
    // when the straight line to it runs over near pixels (missing one at a time at most);
    // else the furthest that a flood fill from the tip's pixel over them reaches, with steps
    // of up to two pixels: a one-pixel hole (a dropout, a noisy reading) does not cut the
    // finger off, a gap between two fingers is wider.
    let mut pos = [[0.0f32; 3]; MAX_W * MAX_W];
    let mut ok = [false; MAX_W * MAX_W];
    let along = |q: [f32; 3]| (q[0] - tip[0]) * dir[0] + (q[1] - tip[1]) * dir[1] + (q[2] - tip[2]) * dir[2];
    let mut far: Option<usize> = None;
    let mut far_s = 0.0f32;
    for y in 0..ww {
        for x in 0..ww {
            let (u, v) = (cu - reach + x, cv - reach + y);
            if u < 0 || v < 0 || u >= w || v >= h {
                continue;
            }
            let zp = z.at(v as usize * width as usize + u as usize);
            if zp <= 0.0 || (zp - tip[2]).abs() > REFINE_REACH_MM {
                continue;
            }
            let q = k.camera_from_image(u as f32, v as f32, zp);
            if dist3(q, tip) <= REFINE_REACH_MM {
                let c = (y * ww + x) as usize;
                pos[c] = q;
                ok[c] = true;
                let s = along(q);
                if s > far_s {
                    far_s = s;
                    far = Some(c);
                }
            }
        }
    }
    let c0 = (reach * ww + reach) as usize;
    let at = |c: usize| [(cu - reach + c as i32 % ww) as f32, (cv - reach + c as i32 / ww) as f32];
    let line_clear = |c: usize| {
        let (dx, dy) = (c as i32 % ww - reach, c as i32 / ww - reach);
        let steps = dx.abs().max(dy.abs());
        let mut missed = 0;
        for t in 1..=steps {
            let x = reach + (dx * t + dx.signum() * steps / 2) / steps;
            let y = reach + (dy * t + dy.signum() * steps / 2) / steps;
            missed = if ok[(y * ww + x) as usize] { 0 } else { missed + 1 };
            if missed >= 2 {
                return false;
            }
        }
        true
    };
    match far {
        _ if !ok[c0] => {}
        Some(c) if line_clear(c) => best = (pos[c], at(c)),
        Some(_) => {
            if let Some(c) = furthest_connected(&pos, &ok, (c0, ww), along) {
                best = (pos[c], at(c));
            }
        }
        None => {}
    }
    best.0 = steady_depth(best, view);
    Tip { pos_mm: best.0, px: best.1, strength: 0.0, finger: None }
}

/// The window of full-resolution pixels around a tip that `refine` reads: at most 8 px each
/// way (a grid stride of 6: a hand within about 160 mm of a 320x240 sensor on the 3-px
/// lattice), so its scratch stays small.
const MAX_W: usize = 2 * 8 + 1;

/// Of the window's pixels `ok` (points `pos`) that a flood fill from pixel `c0` reaches,
/// with steps of up to two pixels, the furthest along the finger (`along` > 0). The window
/// is `ww` pixels wide.
fn furthest_connected(pos: &[[f32; 3]], ok: &[bool], (c0, ww): (usize, i32), along: impl Fn([f32; 3]) -> f32) -> Option<usize> {
    let (mut best, mut best_s) = (None, 0.0f32);
    let mut seen = [false; MAX_W * MAX_W];
    let mut stack = [0u16; MAX_W * MAX_W];
    seen[c0] = true;
    stack[0] = c0 as u16;
    let mut top = 1;
    while top > 0 {
        top -= 1;
        let c = stack[top] as i32;
        let s = along(pos[c as usize]);
        if s > best_s {
            best_s = s;
            best = Some(c as usize);
        }
        for o in 0..25 {
            let (x, y) = (c % ww + o % 5 - 2, c / ww + o / 5 - 2);
            if x < 0 || y < 0 || x >= ww || y >= ww {
                continue;
            }
            let n = (y * ww + x) as usize;
            if !seen[n] && ok[n] {
                seen[n] = true;
                stack[top] = n as u16;
                top += 1;
            }
        }
    }
    best
}

/// The tip's depth, steadied. The tip pixel's own reading is the noisiest of the finger (a
/// silhouette pixel; on a structured-light sensor a thin finger's end is smeared by the
/// correlation window): it is checked against the median of the finger's readings within
/// `DEPTH_RADIUS_PX`, and only a reading that stands out from its neighbours is replaced (on
/// a low-noise sensor the pixel's own depth is the surface, and the neighbours lie a little
/// further back on the rounded fingertip).
fn steady_depth(best: ([f32; 3], [f32; 2]), view: View<'_>) -> [f32; 3] {
    let View { z, k, width, height, .. } = view;
    let (w, h) = (width as i32, height as i32);
    const DEPTH_RADIUS_PX: i32 = 1;
    const WINDOW: usize = ((2 * DEPTH_RADIUS_PX + 1) * (2 * DEPTH_RADIUS_PX + 1)) as usize;
    const OUTLIER_MM: f32 = 4.0;
    let [bu, bv] = best.1;
    let (bu, bv) = (bu as i32, bv as i32);
    let mut zs = [0.0f32; WINDOW];
    let mut n = 0;
    for v in (bv - DEPTH_RADIUS_PX).max(0)..=(bv + DEPTH_RADIUS_PX).min(h - 1) {
        for u in (bu - DEPTH_RADIUS_PX).max(0)..=(bu + DEPTH_RADIUS_PX).min(w - 1) {
            let zp = z.at(v as usize * width as usize + u as usize);
            if zp > 0.0 && (zp - best.0[2]).abs() <= FINGER_DEPTH_MM && n < zs.len() {
                zs[n] = zp;
                n += 1;
            }
        }
    }
    if n >= 3 {
        let v = &mut zs[..n];
        v.sort_unstable_by(f32::total_cmp);
        let zm = v[n / 2];
        if (best.0[2] - zm).abs() > OUTLIER_MM {
            return k.camera_from_image(best.1[0], best.1[1], zm);
        }
    }
    best.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::depth::DepthFrame;

    /// A 40x40 frame at 400 mm holding one finger, 9 px wide, rising from the bottom edge to
    /// row `top`; `cap` rounds its end (3, 5 and 7 px wide over its last three rows). Rows
    /// 0 and 1 hold no reading unless `edge_rows` (the sensor's outermost pixels).
    fn finger(top: usize, cap: bool, edge_rows: bool) -> DepthFrame {
        let (w, h) = (40usize, 40usize);
        let mut raw = vec![0u16; w * h];
        for y in top..h {
            let half = match y - top {
                0 if cap => 1,
                1 if cap => 2,
                2 if cap => 3,
                _ => 4,
            };
            for x in 20 - half..=20 + half {
                raw[y * w + x] = 400;
            }
        }
        if !edge_rows {
            raw[..2 * w].fill(0);
        }
        DepthFrame { width: w as u32, height: h as u32, raw, scale_mm: 1.0 }
    }

    fn off(f: &DepthFrame, top: usize) -> bool {
        let k = Intrinsics { fx: 300.0, fy: 300.0, cx: 20.0, cy: 20.0 };
        let tip = Tip { pos_mm: [0.0, (top as f32 - 20.0) * 400.0 / 300.0, 400.0], px: [20.0, top as f32], strength: 0.0, finger: None };
        runs_off(tip, f.depth_mm(), f.width, f.height, &k)
    }

    #[test]
    fn a_finger_cut_by_the_edge_runs_off_and_a_fingertip_before_it_does_not() {
        // Cut by the image's edge, seen up to it.
        assert!(off(&finger(0, false, true), 0));
        // Cut there, its outermost two rows dropped: as wide at row 2 as behind it.
        assert!(off(&finger(0, false, false), 2));
        // Its rounded end 2 px and 3 px inside, the rows beyond it empty: the tip is seen.
        assert!(!off(&finger(2, true, false), 2));
        assert!(!off(&finger(3, true, true), 3));
        // A tip on the outermost pixel but one stays ambiguous: not taken.
        assert!(off(&finger(1, true, false), 1));
        // Far from every edge nothing runs off.
        assert!(!off(&finger(10, true, true), 10));
    }
}
