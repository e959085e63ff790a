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

#[derive(Debug, Default)]
pub struct Geodesic {
    pub dist: Vec<f32>,
    /// With `from_sources`: the label of the source each node is nearest to.
    pub label: Vec<u8>,
    /// Distance from the palm centre alone (the first search), kept for the extremity test.
    pub from_centre: Vec<f32>,
    pub pred: Vec<u32>,
    heap: BinaryHeap<Reverse<(u32, u32)>>,
    pub paths: Vec<u32>,
}

#[inline]
fn key(d: f32) -> u32 {
    // Non-negative finite floats order like their bit patterns.
    d.max(0.0).to_bits()
}

impl Geodesic {
    /// Room for `nodes` nodes: the heap holds at most one entry per relaxed edge.
    pub fn reserve(&mut self, nodes: usize) {
        self.dist.reserve(nodes);
        self.from_centre.reserve(nodes);
        self.label.reserve(nodes);
        self.pred.reserve(nodes);
        self.paths.reserve(16 * nodes.min(4096));
        self.heap.reserve(8 * nodes);
    }

    /// Find up to `count` extrema from `centre` over the nodes of `g` not excluded.
    pub fn run(&mut self, g: &Grid, centre: usize, count: usize, out: &mut Vec<Extremum>) {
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
        self.heap.clear();
        self.heap.push(Reverse((0, centre as u32)));
        for k in 0..count {
            self.relax(g);
            if k == 0 {
                self.from_centre.clear();
                self.from_centre.extend_from_slice(&self.dist);
            }
            // The furthest reached node.
            let mut best = None;
            let mut bd = 0.0f32;
            for i in 0..n {
                let d = self.dist[i];
                if d.is_finite() && d > bd {
                    bd = d;
                    best = Some(i);
                }
            }
            let Some(e) = best else { break };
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
            self.dist[e] = 0.0;
            self.pred[e] = e as u32;
            self.heap.push(Reverse((0, e as u32)));
        }
    }

    /// Whether `node` is a local maximum of the distance from the palm centre: no node
    /// connected to it within `radius_mm` (3D, through nodes also within that radius) lies
    /// geodesically further. A branch's end passes; a point along a branch, or on a finger
    /// beside a longer one, does not look into the other finger.
    pub fn is_extremity(&self, g: &Grid, node: usize, radius_mm: f32, visit: &mut Vec<u32>, seen: &mut Vec<u32>) -> bool {
        let Some(&d) = self.from_centre.get(node) else { return false };
        let origin = g.node_pos[node];
        let r2 = radius_mm * radius_mm;
        visit.clear();
        visit.push(node as u32);
        seen.clear();
        seen.push(node as u32);
        while let Some(u) = visit.pop() {
            for &v in &g.node_nbr[u as usize] {
                if v == u32::MAX || seen.contains(&v) {
                    continue;
                }
                let p = g.node_pos[v as usize];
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
        self.heap.clear();
        for (&s, &l) in sources.iter().zip(labels) {
            if let Some(d) = self.dist.get_mut(s as usize) {
                *d = 0.0;
                self.label[s as usize] = l;
                self.heap.push(Reverse((0, s)));
            }
        }
        self.relax_with(g, false);
    }

    fn relax(&mut self, g: &Grid) {
        self.relax_with(g, true);
    }

    fn relax_with(&mut self, g: &Grid, skip_forearm: bool) {
        while let Some(Reverse((dk, u))) = self.heap.pop() {
            let u = u as usize;
            let du = self.dist[u];
            if key(du) < dk {
                continue; // stale entry
            }
            let (nb, ed) = (&g.node_nbr[u], &g.node_edge[u]);
            for k in 0..8 {
                let v = nb[k];
                if v == u32::MAX {
                    continue;
                }
                let v = v as usize;
                if skip_forearm && g.node_excluded[v] {
                    continue;
                }
                let nd = du + ed[k];
                if nd < self.dist[v] {
                    self.dist[v] = nd;
                    self.pred[v] = u as u32;
                    if !skip_forearm {
                        self.label[v] = self.label[u];
                    }
                    self.heap.push(Reverse((key(nd), v as u32)));
                }
            }
        }
    }
}
