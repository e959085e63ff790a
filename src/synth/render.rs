//! Ray casting of capsules, spheres and planes into a depth image with part labels.
//!
//! Exact: every pixel's ray (through the pixel centre) is intersected analytically with
//! each primitive whose screen-space bounds contain the pixel; the nearest hit wins. The
//! depth stored is z along the optical axis, as sensors report it.
//! Cost: O(Σ primitive screen areas) ray tests plus one pass for the background planes.
//! Scratch: the per-pixel ray directions and the output buffers live in `Renderer` and are
//! reused; nothing is allocated per frame once the scene's primitive list has grown.

use nalgebra::Vector3;

use crate::depth::Intrinsics;

/// A primitive in the camera frame (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prim {
    pub a: Vector3<f32>,
    /// Equal to `a` for a sphere.
    pub b: Vector3<f32>,
    pub radius: f32,
    /// Spec part label (0 for the body and the room).
    pub part: u8,
    /// Which hand (index into the scene's hands), or `NO_HAND`.
    pub hand: u8,
}

pub const NO_HAND: u8 = u8::MAX;
/// `hit` value of a pixel that saw nothing.
pub const NO_HIT: u16 = u16::MAX;
/// `hit` values of the planes.
pub const HIT_WALL: u16 = u16::MAX - 1;
pub const HIT_TABLE: u16 = u16::MAX - 2;

/// A horizontal table top (camera y = `y_mm`, below the camera is +y) over a z and x range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table {
    pub y_mm: f32,
    pub z_range_mm: (f32, f32),
    pub x_range_mm: (f32, f32),
}

/// What to render.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    pub prims: Vec<Prim>,
    /// A wall facing the camera at this depth.
    pub wall_z_mm: Option<f32>,
    pub table: Option<Table>,
    /// Radius of the smooth union that joins one hand's primitives into one surface (mm),
    /// as flesh joins fingers held together; 0 renders the hard union of capsules.
    pub blend_mm: f32,
}

impl Scene {
    pub fn clear(&mut self) {
        self.prims.clear();
        self.wall_z_mm = None;
        self.table = None;
        self.blend_mm = 0.0;
    }
}

/// Renders scenes for one image size and intrinsics.
pub struct Renderer {
    pub width: u32,
    pub height: u32,
    pub intrinsics: Intrinsics,
    /// Unit ray direction per pixel.
    rays: Vec<[f32; 3]>,
    /// Depth (z, mm) per pixel; `f32::INFINITY` where nothing was hit.
    pub depth: Vec<f32>,
    /// Part label per pixel.
    pub labels: Vec<u8>,
    /// Index of the primitive hit per pixel (or `NO_HIT`, `HIT_WALL`, `HIT_TABLE`).
    pub hit: Vec<u16>,
    blend: Blend,
}

impl Renderer {
    pub fn new(width: u32, height: u32, intrinsics: Intrinsics) -> Self {
        let n = width as usize * height as usize;
        let mut rays = Vec::with_capacity(n);
        for v in 0..height {
            for u in 0..width {
                let d = Vector3::new(
                    ((u as f64 - intrinsics.cx) / intrinsics.fx) as f32,
                    ((v as f64 - intrinsics.cy) / intrinsics.fy) as f32,
                    1.0,
                )
                .normalize();
                rays.push([d.x, d.y, d.z]);
            }
        }
        Renderer {
            width,
            height,
            intrinsics,
            rays,
            depth: vec![f32::INFINITY; n],
            labels: vec![0; n],
            hit: vec![NO_HIT; n],
            blend: Blend::default(),
        }
    }

    /// Unit direction of pixel `i`'s ray.
    #[inline]
    pub fn ray(&self, i: usize) -> Vector3<f32> {
        let r = self.rays[i];
        Vector3::new(r[0], r[1], r[2])
    }

    /// Render `scene` into `depth`, `labels` and `hit`.
    pub fn render(&mut self, scene: &Scene) {
        self.depth.fill(f32::INFINITY);
        self.labels.fill(0);
        self.hit.fill(NO_HIT);
        if let Some(z) = scene.wall_z_mm {
            if z > 0.0 {
                self.depth.fill(z);
                self.hit.fill(HIT_WALL);
            }
        }
        if let Some(t) = scene.table {
            for i in 0..self.rays.len() {
                let r = self.rays[i];
                if r[1] <= 1e-6 {
                    continue;
                }
                let z = t.y_mm * r[2] / r[1];
                let x = z * r[0] / r[2];
                if z >= t.z_range_mm.0 && z <= t.z_range_mm.1 && x >= t.x_range_mm.0 && x <= t.x_range_mm.1 && z < self.depth[i] {
                    self.depth[i] = z;
                    self.hit[i] = HIT_TABLE;
                }
            }
        }
        for (pi, p) in scene.prims.iter().enumerate() {
            self.cast_prim(pi as u16, p);
        }
        if scene.blend_mm > 0.0 {
            let mut hands = [false; 256];
            for p in &scene.prims {
                if p.hand != NO_HAND {
                    hands[p.hand as usize] = true;
                }
            }
            for h in (0..NO_HAND).filter(|&h| hands[h as usize]) {
                self.blend_hand(&scene.prims, h, scene.blend_mm);
            }
        }
    }

    /// Screen bounds of a primitive: [u0, u1) × [v0, v1), clamped to the image.
    fn bounds(&self, p: &Prim) -> Option<(u32, u32, u32, u32)> {
        let r = p.radius;
        let lo = p.a.inf(&p.b).add_scalar(-r);
        let hi = p.a.sup(&p.b).add_scalar(r);
        if hi.z <= 1.0 {
            return None;
        }
        let k = &self.intrinsics;
        let (mut u0, mut u1, mut v0, mut v1) = (f32::INFINITY, f32::NEG_INFINITY, f32::INFINITY, f32::NEG_INFINITY);
        if lo.z <= 1.0 {
            (u0, v0, u1, v1) = (0.0, 0.0, self.width as f32, self.height as f32);
        } else {
            for c in 0..8 {
                let x = if c & 1 == 0 { lo.x } else { hi.x };
                let y = if c & 2 == 0 { lo.y } else { hi.y };
                let z = if c & 4 == 0 { lo.z } else { hi.z };
                let u = (x as f64 * k.fx / z as f64 + k.cx) as f32;
                let v = (y as f64 * k.fy / z as f64 + k.cy) as f32;
                u0 = u0.min(u);
                u1 = u1.max(u);
                v0 = v0.min(v);
                v1 = v1.max(v);
            }
        }
        let cu = |x: f32, m: u32| x.clamp(0.0, m as f32) as u32;
        let (a, b, c, d) =
            (cu(u0.floor(), self.width), cu(u1.ceil() + 1.0, self.width), cu(v0.floor(), self.height), cu(v1.ceil() + 1.0, self.height));
        (a < b && c < d).then_some((a, b, c, d))
    }

    fn cast_prim(&mut self, index: u16, p: &Prim) {
        let Some((u0, u1, v0, v1)) = self.bounds(p) else { return };
        let pre = CapsulePre::new(p);
        let w = self.width as usize;
        for v in v0..v1 {
            let row = v as usize * w;
            for u in u0..u1 {
                let i = row + u as usize;
                let r = self.rays[i];
                if let Some(t) = pre.intersect(r) {
                    let z = t * r[2];
                    if z < self.depth[i] {
                        self.depth[i] = z;
                        self.labels[i] = p.part;
                        self.hit[i] = index;
                    }
                }
            }
        }
    }

    /// Re-cast hand `hand`'s pixels against the smooth union of its primitives, by sphere
    /// tracing in screen tiles that each know the primitives near them. The blended surface
    /// lies inside the primitives inflated by k/4 (the polynomial smooth minimum is never
    /// more than k/4 below the hard one), so rays start where they enter that inflation and
    /// rays that miss it are skipped.
    fn blend_hand(&mut self, prims: &[Prim], hand: u8, k: f32) {
        let mut b = std::mem::take(&mut self.blend);
        b.caps.clear();
        let mut rect: Option<(u32, u32, u32, u32)> = None;
        for (pi, p) in prims.iter().enumerate().filter(|(_, p)| p.hand == hand) {
            let grown = Prim { radius: p.radius + 0.25 * k, ..*p };
            let Some(r) = self.bounds(&grown) else { continue };
            rect = Some(rect.map_or(r, |q| (q.0.min(r.0), q.1.max(r.1), q.2.min(r.2), q.3.max(r.3))));
            b.caps.push(SdfCap::new(pi as u16, p, 0.25 * k, r));
        }
        if let Some((u0, u1, v0, v1)) = rect {
            for tv in (v0..v1).step_by(TILE as usize) {
                for tu in (u0..u1).step_by(TILE as usize) {
                    let tile = (tu, (tu + TILE).min(u1), tv, (tv + TILE).min(v1));
                    b.near.clear();
                    b.near.extend(b.caps.iter().filter(|c| c.overlaps(tile)).copied());
                    if !b.near.is_empty() {
                        self.blend_tile(&b.near, tile, k);
                    }
                }
            }
        }
        self.blend = b;
    }

    fn blend_tile(&mut self, caps: &[SdfCap], (u0, u1, v0, v1): (u32, u32, u32, u32), k: f32) {
        let w = self.width as usize;
        for v in v0..v1 {
            for u in u0..u1 {
                let i = v as usize * w + u as usize;
                let rd = self.rays[i];
                if self.keeps_hard_surface(caps, i, k) {
                    continue;
                }
                let Some(t0) = caps.iter().filter_map(|c| c.grown.intersect(rd)).min_by(f32::total_cmp) else { continue };
                let t_end = (self.depth[i] / rd[2]).min(t0 + 4.0 * k + 30.0);
                if let Some((t, nearest)) = sphere_trace(caps, rd, t0, t_end, k) {
                    let z = t * rd[2];
                    if z < self.depth[i] {
                        self.depth[i] = z;
                        self.labels[i] = nearest.part;
                        self.hit[i] = nearest.index;
                    }
                }
            }
        }
    }

    /// Whether pixel `i`'s hard hit on one of `caps` is also its blended hit: every other
    /// primitive lies over 1.5·k from the hit, so the smooth minimum equals the hard one
    /// there and no fillet reaches in front of it.
    #[inline]
    fn keeps_hard_surface(&self, caps: &[SdfCap], i: usize, k: f32) -> bool {
        let Some(own) = caps.iter().position(|c| c.index == self.hit[i]) else { return false };
        let rd = self.rays[i];
        let t = self.depth[i] / rd[2];
        let p = [rd[0] * t, rd[1] * t, rd[2] * t];
        caps.iter().enumerate().all(|(j, c)| j == own || c.distance(p) > 1.5 * k)
    }

    /// Camera-frame surface normal at pixel `i` (which must have hit primitive `p`).
    pub fn normal_at(&self, i: usize, p: &Prim) -> Vector3<f32> {
        let r = self.ray(i);
        let z = self.depth[i];
        let point = r * (z / r.z.max(1e-6));
        let ba = p.b - p.a;
        let l2 = ba.norm_squared();
        let t = if l2 > 0.0 { ((point - p.a).dot(&ba) / l2).clamp(0.0, 1.0) } else { 0.0 };
        let n = point - (p.a + ba * t);
        let len = n.norm();
        if len > 1e-6 {
            n / len
        } else {
            -r
        }
    }
}

/// Screen tile of the blended pass (pixels on a side).
const TILE: u32 = 8;

/// A primitive of the blended pass: its distance field, its inflated ray test and its
/// screen bounds.
#[derive(Clone, Copy)]
struct SdfCap {
    a: [f32; 3],
    ba: [f32; 3],
    inv_baba: f32,
    radius: f32,
    part: u8,
    index: u16,
    grown: CapsulePre,
    bounds: (u32, u32, u32, u32),
}

impl SdfCap {
    fn new(index: u16, p: &Prim, grow: f32, bounds: (u32, u32, u32, u32)) -> Self {
        let ba = p.b - p.a;
        let l2 = ba.norm_squared();
        SdfCap {
            a: [p.a.x, p.a.y, p.a.z],
            ba: [ba.x, ba.y, ba.z],
            inv_baba: if l2 > 1e-9 { 1.0 / l2 } else { 0.0 },
            radius: p.radius,
            part: p.part,
            index,
            grown: CapsulePre::new(&Prim { radius: p.radius + grow, ..*p }),
            bounds,
        }
    }

    fn overlaps(&self, (u0, u1, v0, v1): (u32, u32, u32, u32)) -> bool {
        let (a, b, c, d) = self.bounds;
        a < u1 && u0 < b && c < v1 && v0 < d
    }

    #[inline]
    fn distance(&self, p: [f32; 3]) -> f32 {
        let pa = [p[0] - self.a[0], p[1] - self.a[1], p[2] - self.a[2]];
        let h = (dot(pa, self.ba) * self.inv_baba).clamp(0.0, 1.0);
        let d = [pa[0] - self.ba[0] * h, pa[1] - self.ba[1] * h, pa[2] - self.ba[2] * h];
        dot(d, d).sqrt() - self.radius
    }
}

/// Polynomial smooth minimum (Quilez): equal to `min` when `a` and `b` differ by more than
/// `k`, and at most k/4 below it where they meet.
#[inline]
fn smin(a: f32, b: f32, k: f32) -> f32 {
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

/// March along `rd` from `t` to `t_end` on the smooth union of `caps`: the hit's distance
/// and the primitive nearest it (whose label it takes).
fn sphere_trace(caps: &[SdfCap], rd: [f32; 3], mut t: f32, t_end: f32, k: f32) -> Option<(f32, SdfCap)> {
    for _ in 0..48 {
        if t > t_end {
            return None;
        }
        let p = [rd[0] * t, rd[1] * t, rd[2] * t];
        let (mut field, mut best, mut nearest) = (f32::INFINITY, f32::INFINITY, 0);
        for (j, c) in caps.iter().enumerate() {
            let d = c.distance(p);
            field = if field.is_finite() { smin(field, d, k) } else { d };
            if d < best {
                (best, nearest) = (d, j);
            }
        }
        if field < 0.2 {
            return Some((t, caps[nearest]));
        }
        t += field;
    }
    None
}

/// Distance along the unit ray from the origin to the first hit of `p`, if any.
pub fn ray_hit(p: &Prim, dir: Vector3<f32>) -> Option<f32> {
    CapsulePre::new(p).intersect([dir.x, dir.y, dir.z])
}

/// Scratch of the blended pass, kept between frames.
#[derive(Default)]
struct Blend {
    caps: Vec<SdfCap>,
    near: Vec<SdfCap>,
}

/// Per-primitive constants of the ray–capsule test (Quilez's formulation, rays from the
/// camera centre so `ro = 0`).
#[derive(Clone, Copy)]
struct CapsulePre {
    pa: [f32; 3],
    pb: [f32; 3],
    ba: [f32; 3],
    baba: f32,
    baoa: f32,
    oaoa: f32,
    obob: f32,
    rr: f32,
}

#[inline]
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl CapsulePre {
    fn new(p: &Prim) -> Self {
        let pa = [p.a.x, p.a.y, p.a.z];
        let pb = [p.b.x, p.b.y, p.b.z];
        let ba = [pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]];
        let oa = [-pa[0], -pa[1], -pa[2]];
        CapsulePre { pa, pb, ba, baba: dot(ba, ba), baoa: dot(ba, oa), oaoa: dot(oa, oa), obob: dot(pb, pb), rr: p.radius * p.radius }
    }

    /// Sphere at `c` with |c|² = `cc`: nearest positive hit distance.
    #[inline]
    fn sphere(rd: [f32; 3], c: [f32; 3], cc: f32, rr: f32) -> Option<f32> {
        // |t·rd − c|² = r² → t² − 2t(rd·c) + |c|² − r² = 0.
        let b = dot(rd, c);
        let h = b * b - (cc - rr);
        if h < 0.0 {
            return None;
        }
        let t = b - h.sqrt();
        (t > 0.0).then_some(t)
    }

    #[inline]
    fn intersect(&self, rd: [f32; 3]) -> Option<f32> {
        if self.baba < 1e-9 {
            return Self::sphere(rd, self.pa, self.oaoa, self.rr);
        }
        let bard = dot(self.ba, rd);
        let rdoa = -dot(rd, self.pa);
        let a = self.baba - bard * bard;
        if a > 1e-6 * self.baba {
            let b = self.baba * rdoa - self.baoa * bard;
            let c = self.baba * self.oaoa - self.baoa * self.baoa - self.rr * self.baba;
            let h = b * b - a * c;
            if h < 0.0 {
                return None;
            }
            let t = (-b - h.sqrt()) / a;
            let y = self.baoa + t * bard;
            if y > 0.0 && y < self.baba {
                return (t > 0.0).then_some(t);
            }
            let (c, cc) = if y <= 0.0 { (self.pa, self.oaoa) } else { (self.pb, self.obob) };
            return Self::sphere(rd, c, cc, self.rr);
        }
        // Ray along the axis: the nearer cap.
        match (Self::sphere(rd, self.pa, self.oaoa, self.rr), Self::sphere(rd, self.pb, self.obob, self.rr)) {
            (Some(x), Some(y)) => Some(x.min(y)),
            (x, y) => x.or(y),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prim(a: [f32; 3], b: [f32; 3], r: f32) -> Prim {
        Prim { a: Vector3::from(a), b: Vector3::from(b), radius: r, part: 7, hand: 0 }
    }

    #[test]
    fn capsule_hits_match_the_geometry() {
        let p = prim([0.0, -50.0, 500.0], [0.0, 50.0, 500.0], 10.0);
        // Straight down the optical axis: the front of the cylinder at z = 490.
        assert!((ray_hit(&p, Vector3::z()).expect("hit") - 490.0).abs() < 1e-2);
        // Past the top end: the hit lies on the end cap, r from the segment's end.
        let d = Vector3::new(0.0, 56.0, 500.0).normalize();
        let t = ray_hit(&p, d).expect("cap");
        assert!(((d * t - Vector3::new(0.0, 50.0, 500.0)).norm() - 10.0).abs() < 1e-2);
        // A miss beside it.
        assert!(ray_hit(&p, Vector3::new(0.1, 0.0, 1.0).normalize()).is_none());
        // A sphere, and a capsule seen end-on.
        let s = prim([0.0, 0.0, 300.0], [0.0, 0.0, 300.0], 20.0);
        assert!((ray_hit(&s, Vector3::z()).expect("sphere") - 280.0).abs() < 1e-3);
        let e = prim([0.0, 0.0, 300.0], [0.0, 0.0, 400.0], 20.0);
        assert!((ray_hit(&e, Vector3::z()).expect("end-on") - 280.0).abs() < 1e-3);
    }

    #[test]
    fn blended_surface_closes_a_narrow_gap_and_leaves_the_rest() {
        let k = Intrinsics { fx: 400.0, fy: 400.0, cx: 64.0, cy: 48.0 };
        let mut scene = Scene { wall_z_mm: Some(900.0), ..Default::default() };
        // Two fingers 18 mm wide with a 3 mm gap between them, 500 mm away.
        scene.prims.push(prim([-10.5, -60.0, 500.0], [-10.5, 60.0, 500.0], 9.0));
        scene.prims.push(Prim { part: 8, ..prim([10.5, -60.0, 500.0], [10.5, 60.0, 500.0], 9.0) });
        let mut hard = Renderer::new(128, 96, k);
        hard.render(&scene);
        scene.blend_mm = 8.0;
        let mut soft = Renderer::new(128, 96, k);
        soft.render(&scene);
        let row = 48 * 128;
        // The gap's middle: the wall through the hard union, flesh through the blended one.
        assert_eq!(hard.depth[row + 64], 900.0);
        assert!(soft.depth[row + 64] < 515.0, "gap reads {}", soft.depth[row + 64]);
        assert!([7, 8].contains(&soft.labels[row + 64]));
        // Each finger's front, away from the join, is where the capsule puts it.
        for u in [64 - 9, 64 + 9] {
            assert!((soft.depth[row + u] - hard.depth[row + u]).abs() < 0.05, "{} vs {}", soft.depth[row + u], hard.depth[row + u]);
        }
        // Nothing is added beyond the fingers' outer sides.
        let outer = 64 - ((20.0 + 1.0) * 400.0 / 500.0) as usize;
        assert_eq!(soft.depth[row + outer], 900.0);
    }

    #[test]
    fn nearest_surface_wins_and_labels_follow() {
        let mut r = Renderer::new(64, 48, Intrinsics { fx: 50.0, fy: 50.0, cx: 32.0, cy: 24.0 });
        let mut scene = Scene { wall_z_mm: Some(1000.0), ..Default::default() };
        scene.prims.push(Prim { part: 2, ..prim([-100.0, 0.0, 600.0], [100.0, 0.0, 600.0], 30.0) });
        scene.prims.push(Prim { part: 9, ..prim([0.0, -100.0, 400.0], [0.0, 100.0, 400.0], 10.0) });
        r.render(&scene);
        let c = 24 * 64 + 32;
        assert_eq!(r.labels[c], 9);
        assert!((r.depth[c] - 390.0).abs() < 0.5);
        let side = 24 * 64 + 32 + 10; // 10 px right: x ≈ 120 mm at 600: beside the bar's end cap? inside its length
        assert_eq!(r.labels[side], 2);
        assert_eq!(r.depth[0], 1000.0);
        assert_eq!(r.hit[0], HIT_WALL);
    }
}
