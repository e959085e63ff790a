//! Geodesic extrema by Dijkstra over the hand grid, with Baak's kept distance map: after
//! each extremum is found it becomes a zero-distance source and only the nodes it brings
//! closer are revisited.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::Grid;

/// One extremum: its node, its geodesic distance when found (to the nearest earlier
/// source), and its shortest path (node indices, centre first) in `Geodesic::paths`.
#[derive(Debug, Clone, Copy)]
pub struct Extremum {
    pub node: usize,
    pub distance_mm: f32,
    pub path: (u32, u32),
}

/// A monotone bucket queue (Dial's algorithm): buckets `width` wide, with `width` at most
/// the shortest edge, so every relaxation from bucket b lands in a later bucket and the
/// order within a bucket does not matter: the distances are exact. Buckets are circular
/// (`heads.len()` exceeds the longest edge over `width`), entries are pooled.
#[derive(Debug, Default)]
struct Buckets {
    inv_width: f32,
    /// `heads.len() - 1` (a power of two less one).
    mask: usize,
    heads: Vec<u32>,
    /// Entries: node, its distance when pushed, next entry in the same bucket.
    entries: Vec<(u32, f32, u32)>,
    cur: u32,
    live: usize,
}

const NONE: u32 = u32::MAX;

/// At most this many extrema per search are left out of its count.
pub const MAX_SKIPPED: usize = 6;

impl Buckets {
    fn reset(&mut self, width: f32, span: usize) {
        self.inv_width = 1.0 / width;
        let len = span.max(2).next_power_of_two();
        self.mask = len - 1;
        self.heads.clear();
        self.heads.resize(len, NONE);
        self.entries.clear();
        self.cur = 0;
        self.live = 0;
    }

    #[inline]
    fn push(&mut self, d: f32, node: u32) {
        let abs = (d * self.inv_width) as u32;
        if self.live == 0 || abs < self.cur {
            self.cur = abs;
        }
        let slot = abs as usize & self.mask;
        self.entries.push((node, d, self.heads[slot]));
        self.heads[slot] = (self.entries.len() - 1) as u32;
        self.live += 1;
    }

    /// Pop an entry of the lowest non-empty bucket.
    #[inline]
    fn pop(&mut self) -> Option<(f32, u32)> {
        if self.live == 0 {
            self.entries.clear();
            return None;
        }
        loop {
            let slot = self.cur as usize & self.mask;
            let e = self.heads[slot];
            if e != NONE {
                let (node, d, next) = self.entries[e as usize];
                self.heads[slot] = next;
                self.live -= 1;
                return Some((d, node));
            }
            self.cur += 1;
        }
    }
}

#[derive(Debug, Default)]
pub struct Geodesic {
    pub dist: Vec<f32>,
    /// With `from_sources`: the label of the source each node is nearest to.
    pub label: Vec<u8>,
    /// Distance from the palm centre alone (the first search), kept for the extremity test.
    pub from_centre: Vec<f32>,
    pub pred: Vec<u32>,
    heap: BinaryHeap<Reverse<(u32, u32)>>,
    buckets: Buckets,
    /// Use the bucket queue (true) or the binary heap (false, kept as the reference).
    pub use_buckets: bool,
    pub paths: Vec<u32>,
}

#[inline]
fn key(d: f32) -> u32 {
    // Non-negative finite floats order like their bit patterns.
    d.max(0.0).to_bits()
}

impl Geodesic {
    /// A search using the bucket queue.
    pub fn new() -> Self {
        Geodesic { use_buckets: true, ..Default::default() }
    }

    fn q_start(&mut self, g: &Grid) {
        if self.use_buckets {
            let w = (g.min_edge * 0.999).max(1e-3);
            let span = (g.max_edge / w).ceil() as usize + 2;
            self.buckets.reset(w, span);
        } else {
            self.heap.clear();
        }
    }

    #[inline]
    fn q_push(&mut self, d: f32, v: u32) {
        if self.use_buckets {
            self.buckets.push(d, v);
        } else {
            Queue::push(&mut self.heap, d, v);
        }
    }

    /// Room for `nodes` nodes: the heap holds at most one entry per relaxed edge.
    pub fn reserve(&mut self, nodes: usize) {
        self.dist.reserve(nodes);
        self.from_centre.reserve(nodes);
        self.label.reserve(nodes);
        self.pred.reserve(nodes);
        self.paths.reserve(16 * nodes.min(4096));
        self.heap.reserve(8 * nodes);
        self.buckets.entries.reserve(8 * nodes);
        self.buckets.heads.reserve(1024);
    }

    /// Find up to `count` extrema from `centre` over the nodes of `g` not excluded, stopping
    /// at the first whose distance falls below `min_mm` (every later one is nearer still).
    /// Extrema `skip` accepts do not count towards `count` (at most `MAX_SKIPPED` of them).
    pub fn run(&mut self, g: &Grid, centre: usize, count: usize, min_mm: f32, out: &mut Vec<Extremum>, skip: impl Fn(usize) -> bool) {
        out.clear();
        self.paths.clear();
        let n = g.node_pos.len();
        self.dist.clear();
        self.dist.resize(n, f32::INFINITY);
        self.pred.clear();
        self.pred.extend(0..n as u32);
        if centre >= n {
            return;
        }
        self.dist[centre] = 0.0;
        self.q_start(g);
        self.q_push(0.0, centre as u32);
        let (mut counted, mut skipped) = (0, 0);
        for k in 0..count + MAX_SKIPPED {
            if counted == count {
                break;
            }
            self.relax(g);
            if k == 0 {
                self.from_centre.clear();
                self.from_centre.extend_from_slice(&self.dist);
            }
            // The furthest reached node (the first of equals). Distances are non-negative, and
            // finite positive floats order like their bits: an integer maximum, which
            // vectorises, then its first position.
            const INF_BITS: u32 = 0x7f80_0000;
            let top = self.dist.iter().fold(0u32, |m, d| {
                let b = d.to_bits();
                if b < INF_BITS {
                    m.max(b)
                } else {
                    m
                }
            });
            let bd = f32::from_bits(top);
            let best = if top == 0 { None } else { self.dist.iter().position(|d| d.to_bits() == top) };
            let Some(e) = best else { break };
            if bd < min_mm {
                break;
            }
            let start = self.paths.len() as u32;
            let mut x = e;
            let mut guard = 0;
            loop {
                self.paths.push(x as u32);
                let p = self.pred[x] as usize;
                if p == x || guard > n {
                    break;
                }
                x = p;
                guard += 1;
            }
            self.paths[start as usize..].reverse();
            out.push(Extremum { node: e, distance_mm: bd, path: (start, self.paths.len() as u32) });
            if skipped < MAX_SKIPPED && skip(e) {
                skipped += 1;
            } else {
                counted += 1;
            }
            self.dist[e] = 0.0;
            self.pred[e] = e as u32;
            self.q_push(0.0, e as u32);
        }
    }

    /// Whether `node` is a local maximum of the distance from the palm centre: no node
    /// connected to it within `radius_mm` (3D, through nodes also within that radius) lies
    /// geodesically further. A branch's end passes; a point along a branch, or on a finger
    /// beside a longer one, does not look into the other finger.
    pub fn is_extremity(&self, g: &Grid, node: usize, radius_mm: f32, visit: &mut Vec<u32>, seen: &mut Vec<u32>) -> bool {
        self.is_end::<false>(g, node, radius_mm, visit, seen)
    }

    /// `is_extremity` with the radius measured across the image (at the node's depth), not
    /// in 3D: a node at the silhouette whose depth strays from its neighbours' (a reading
    /// mixing finger and background) has no neighbour within a 3D radius, and would pass.
    pub fn is_planar_extremity(&self, g: &Grid, node: usize, radius_mm: f32, visit: &mut Vec<u32>, seen: &mut Vec<u32>) -> bool {
        self.is_end::<true>(g, node, radius_mm, visit, seen)
    }

    fn is_end<const PLANAR: bool>(&self, g: &Grid, node: usize, radius_mm: f32, visit: &mut Vec<u32>, seen: &mut Vec<u32>) -> bool {
        let Some(&d) = self.from_centre.get(node) else { return false };
        let origin = if PLANAR {
            let (px, z) = (g.node_px[node], g.node_pos[node][2]);
            [px[0] * z * g.inv_fx, px[1] * z * g.inv_fx, 0.0]
        } else {
            g.node_pos[node]
        };
        let scale = if PLANAR { g.node_pos[node][2] * g.inv_fx } else { 1.0 };
        let r2 = radius_mm * radius_mm;
        visit.clear();
        visit.push(node as u32);
        seen.clear();
        seen.push(node as u32);
        while let Some(u) = visit.pop() {
            for &v in &g.node_nbr[u as usize] {
                if seen.contains(&v) {
                    continue;
                }
                let p = if PLANAR {
                    let q = g.node_px[v as usize];
                    [q[0] * scale, q[1] * scale, 0.0]
                } else {
                    g.node_pos[v as usize]
                };
                let e2 = (p[0] - origin[0]).powi(2) + (p[1] - origin[1]).powi(2) + (p[2] - origin[2]).powi(2);
                if e2 > r2 {
                    continue;
                }
                seen.push(v);
                let dv = self.from_centre[v as usize];
                if dv.is_finite() && dv > d + 0.5 {
                    return false;
                }
                visit.push(v);
            }
        }
        true
    }

    /// Multi-source Dijkstra from `sources` (with their `labels`) over every node, forearm
    /// included, into `self.dist` and `self.label`: the distance from where the arm leaves
    /// the blob, and which arm each node belongs to.
    pub fn from_sources(&mut self, g: &Grid, sources: &[u32], labels: &[u8]) {
        let n = g.node_pos.len();
        self.dist.clear();
        self.dist.resize(n, f32::INFINITY);
        self.label.clear();
        self.label.resize(n, u8::MAX);
        self.pred.clear();
        self.pred.extend(0..n as u32);
        self.q_start(g);
        for (&s, &l) in sources.iter().zip(labels) {
            if let Some(d) = self.dist.get_mut(s as usize) {
                *d = 0.0;
                self.label[s as usize] = l;
                self.q_push(0.0, s);
            }
        }
        self.relax_with::<false>(g);
    }

    /// Settle what `run` left queued: the last extremum it found becomes a source, but the
    /// search ends before that source spreads. Afterwards `dist` is the distance to the
    /// nearest of all the sources, and `pred` leads there.
    pub fn settle(&mut self, g: &Grid) {
        self.relax(g);
    }

    fn relax(&mut self, g: &Grid) {
        self.relax_with::<true>(g);
    }

    /// Settle the queue. `SKIP_FOREARM`: leave out excluded nodes (the fingertip search);
    /// otherwise carry the source labels along (the arms' search).
    fn relax_with<const SKIP_FOREARM: bool>(&mut self, g: &Grid) {
        let (dist, pred, label) = (&mut self.dist[..], &mut self.pred[..], &mut self.label[..]);
        if self.use_buckets {
            settle::<SKIP_FOREARM, _>(g, &mut self.buckets, dist, pred, label);
        } else {
            settle::<SKIP_FOREARM, _>(g, &mut self.heap, dist, pred, label);
        }
    }
}

/// A priority queue of (distance, node) for `settle`.
trait Queue {
    fn push(&mut self, d: f32, v: u32);
    fn pop(&mut self) -> Option<(f32, u32)>;
}

impl Queue for Buckets {
    #[inline]
    fn push(&mut self, d: f32, v: u32) {
        Buckets::push(self, d, v)
    }
    #[inline]
    fn pop(&mut self) -> Option<(f32, u32)> {
        Buckets::pop(self)
    }
}

impl Queue for BinaryHeap<Reverse<(u32, u32)>> {
    #[inline]
    fn push(&mut self, d: f32, v: u32) {
        BinaryHeap::push(self, Reverse((key(d), v)))
    }
    #[inline]
    fn pop(&mut self) -> Option<(f32, u32)> {
        BinaryHeap::pop(self).map(|Reverse((k, v))| (f32::from_bits(k), v))
    }
}

/// Dijkstra's main loop over `q`: pop the nearest entry, skip it if stale, relax its edges.
/// `label` is only written when `!SKIP_FOREARM` (it may be shorter otherwise).
#[inline]
fn settle<const SKIP_FOREARM: bool, Q: Queue>(g: &Grid, q: &mut Q, dist: &mut [f32], pred: &mut [u32], label: &mut [u8]) {
    while let Some((dk, u)) = q.pop() {
        let u = u as usize;
        let du = dist[u];
        if du < dk {
            continue; // stale entry
        }
        let (nb, ed) = (&g.node_nbr[u], &g.node_edge[u]);
        for k in 0..8 {
            // A missing neighbour is `u` itself, at length 0: never nearer than `du`.
            let v = nb[k] as usize;
            if SKIP_FOREARM && g.node_excluded[v] {
                continue;
            }
            let nd = du + ed[k];
            if nd < dist[v] {
                dist[v] = nd;
                pred[v] = u as u32;
                if !SKIP_FOREARM {
                    label[v] = label[u];
                }
                q.push(nd, v as u32);
            }
        }
    }
}
