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
}

impl Scene {
    pub fn clear(&mut self) {
        self.prims.clear();
        self.wall_z_mm = None;
        self.table = None;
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
        Renderer { width, height, intrinsics, rays, depth: vec![f32::INFINITY; n], labels: vec![0; n], hit: vec![NO_HIT; n] }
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

/// Distance along the unit ray from the origin to the first hit of `p`, if any.
pub fn ray_hit(p: &Prim, dir: Vector3<f32>) -> Option<f32> {
    CapsulePre::new(p).intersect([dir.x, dir.y, dir.z])
}

/// Per-primitive constants of the ray–capsule test (Quilez's formulation, rays from the
/// camera centre so `ro = 0`).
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
