//! Assignment of least total cost between rows (tracks) and columns (detections).
//!
//! For five or fewer pairs the thesis's exhaustive search over permutations is used (a
//! depth-first search over them, cutting the branches that cannot beat the best found,
//! cheaper than the Hungarian method at that size); beyond that the
//! Hungarian (Kuhn–Munkres) method in its O(n³) shortest-augmenting-path form. Pairs whose
//! cost is `f32::INFINITY` (gated out) are never made. No allocation after warm-up.

/// Assignment solver with scratch memory.
#[derive(Debug, Default, Clone)]
pub struct Assigner {
    u: Vec<f64>,
    v: Vec<f64>,
    p: Vec<usize>,
    way: Vec<usize>,
    minv: Vec<f64>,
    used: Vec<bool>,
    square: Vec<f64>,
}

/// Cost used for gated-out pairs inside the solvers.
const BIG: f64 = 1e12;

/// Depth-first search over the injective maps of the smaller side (at most 5) into the
/// larger (at most 7), every permutation in turn, cutting the branches that cannot beat the
/// best total found so far (costs are not negative).
struct Search<'a> {
    c: &'a [[f64; 7]; 5],
    small: usize,
    large: usize,
    cur: [usize; 5],
    best: f64,
    best_at: [usize; 5],
}

impl Search<'_> {
    fn run(&mut self, s: usize, used: u32, acc: f64) {
        if s == self.small {
            if acc < self.best {
                self.best = acc;
                self.best_at = self.cur;
            }
            return;
        }
        for l in 0..self.large {
            let a = acc + self.c[s][l];
            if used & (1 << l) != 0 || a >= self.best {
                continue;
            }
            self.cur[s] = l;
            self.run(s + 1, used | (1 << l), a);
        }
    }
}

impl Assigner {
    /// `cost[r * cols + c]`; writes `out[r] = Some(c)` for each assigned row.
    pub fn solve(&mut self, cost: &[f32], rows: usize, cols: usize, out: &mut Vec<Option<usize>>) {
        out.clear();
        out.resize(rows, None);
        if rows == 0 || cols == 0 || cost.len() < rows * cols {
            return;
        }
        if rows.min(cols) <= 5 && rows.max(cols) <= 7 {
            self.permutations(cost, rows, cols, out);
        } else {
            self.hungarian(cost, rows, cols, out);
        }
        for r in 0..rows {
            if let Some(c) = out[r] {
                if !cost[r * cols + c].is_finite() {
                    out[r] = None;
                }
            }
        }
    }

    fn permutations(&mut self, cost: &[f32], rows: usize, cols: usize, out: &mut [Option<usize>]) {
        // Assign every element of the smaller side to a distinct element of the larger one.
        let transpose = rows > cols;
        let (small, large) = if transpose { (cols, rows) } else { (rows, cols) };
        let mut c = [[0.0f64; 7]; 5];
        let mut lo = f64::INFINITY;
        for (s, row) in c.iter_mut().enumerate().take(small) {
            for (l, x) in row.iter_mut().enumerate().take(large) {
                let v = if transpose { cost[l * cols + s] } else { cost[s * cols + l] };
                *x = if v.is_finite() { v as f64 } else { BIG };
                lo = lo.min(*x);
            }
        }
        // Every complete assignment has `small` pairs, so shifting all costs by one constant
        // keeps the best one; with none negative, a partial sum only grows, and a branch whose
        // partial sum already reaches the best total is cut.
        for row in c.iter_mut().take(small) {
            row.iter_mut().take(large).for_each(|x| *x -= lo);
        }
        let mut search = Search { c: &c, small, large, cur: [0; 5], best: f64::INFINITY, best_at: [0; 5] };
        search.run(0, 0, 0.0);
        for (s, &l) in search.best_at[..small].iter().enumerate() {
            if transpose {
                out[l] = Some(s);
            } else {
                out[s] = Some(l);
            }
        }
    }

    fn hungarian(&mut self, cost: &[f32], rows: usize, cols: usize, out: &mut [Option<usize>]) {
        let n = rows.max(cols);
        self.square.clear();
        self.square.resize(n * n, 0.0);
        for r in 0..rows {
            for c in 0..cols {
                let x = cost[r * cols + c];
                self.square[r * n + c] = if x.is_finite() { x as f64 } else { BIG };
            }
        }
        // e-maxx formulation, 1-based with a virtual row/column 0.
        self.u.clear();
        self.u.resize(n + 1, 0.0);
        self.v.clear();
        self.v.resize(n + 1, 0.0);
        self.p.clear();
        self.p.resize(n + 1, 0);
        self.way.clear();
        self.way.resize(n + 1, 0);
        for i in 1..=n {
            self.p[0] = i;
            let mut j0 = 0;
            self.minv.clear();
            self.minv.resize(n + 1, f64::INFINITY);
            self.used.clear();
            self.used.resize(n + 1, false);
            loop {
                self.used[j0] = true;
                let i0 = self.p[j0];
                let mut delta = f64::INFINITY;
                let mut j1 = 0;
                for j in 1..=n {
                    if !self.used[j] {
                        let cur = self.square[(i0 - 1) * n + (j - 1)] - self.u[i0] - self.v[j];
                        if cur < self.minv[j] {
                            self.minv[j] = cur;
                            self.way[j] = j0;
                        }
                        if self.minv[j] < delta {
                            delta = self.minv[j];
                            j1 = j;
                        }
                    }
                }
                for j in 0..=n {
                    if self.used[j] {
                        self.u[self.p[j]] += delta;
                        self.v[j] -= delta;
                    } else {
                        self.minv[j] -= delta;
                    }
                }
                j0 = j1;
                if self.p[j0] == 0 {
                    break;
                }
            }
            loop {
                let j1 = self.way[j0];
                self.p[j0] = self.p[j1];
                j0 = j1;
                if j0 == 0 {
                    break;
                }
            }
        }
        for j in 1..=n {
            let i = self.p[j];
            if i >= 1 && i <= rows && j <= cols {
                out[i - 1] = Some(j - 1);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn total(cost: &[f32], cols: usize, a: &[Option<usize>]) -> f64 {
        a.iter().enumerate().filter_map(|(r, c)| c.map(|c| cost[r * cols + c] as f64)).sum()
    }

    /// Brute force over all injective maps of the smaller side.
    fn brute(cost: &[f32], rows: usize, cols: usize) -> f64 {
        fn rec(cost: &[f32], rows: usize, cols: usize, r: usize, used: &mut Vec<bool>, acc: f64, best: &mut f64) {
            if r == rows {
                if used.iter().filter(|&&u| u).count() == rows.min(cols) {
                    *best = best.min(acc);
                }
                return;
            }
            let mut any = false;
            for c in 0..cols {
                if !used[c] {
                    any = true;
                    used[c] = true;
                    rec(cost, rows, cols, r + 1, used, acc + cost[r * cols + c] as f64, best);
                    used[c] = false;
                }
            }
            if !any || rows > cols {
                rec(cost, rows, cols, r + 1, used, acc, best);
            }
        }
        let mut best = f64::INFINITY;
        rec(cost, rows, cols, 0, &mut vec![false; cols], 0.0, &mut best);
        best
    }

    proptest! {
        #[test]
        fn both_solvers_find_the_least_total_cost(rows in 1usize..7, cols in 1usize..7, seed in 0u64..1000) {
            let mut x = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
            let cost: Vec<f32> = (0..rows * cols).map(|_| { x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407); ((x >> 40) % 1000) as f32 }).collect();
            let mut a = Assigner::default();
            let mut out = Vec::new();
            a.solve(&cost, rows, cols, &mut out);
            let want = brute(&cost, rows, cols);
            prop_assert_eq!(out.iter().filter(|c| c.is_some()).count(), rows.min(cols));
            prop_assert!((total(&cost, cols, &out) - want).abs() < 1e-6);
            let mut h = vec![None; rows];
            a.hungarian(&cost, rows, cols, &mut h);
            prop_assert!((total(&cost, cols, &h) - want).abs() < 1e-6);
        }
    }

    #[test]
    fn gated_pairs_are_never_made() {
        let inf = f32::INFINITY;
        let cost = [1.0, inf, inf, inf];
        let mut out = Vec::new();
        Assigner::default().solve(&cost, 2, 2, &mut out);
        assert_eq!(out, vec![Some(0), None]);
        let big: Vec<f32> = (0..81).map(|i| if i % 10 == 0 { 1.0 } else { inf }).collect();
        Assigner::default().solve(&big, 9, 9, &mut out);
        assert!(out.iter().all(|c| c.is_some()), "the diagonal of a 9x9 through the Hungarian path");
    }
}
