//! The working grid, the palm centre and the hand/forearm split.

use super::{dist3, Detector, FingertipConfig, Grid, View};
use crate::depth::DepthMm;
use crate::segment::Blob;

/// Exit nodes kept for the arm clustering.
pub(crate) const MAX_EXITS: usize = 1024;

/// A node's distance-transform radius is the distance to the last hand node towards the
/// nearest edge plus this margin (pixels): on a 2-px grid the radius is then the cell count
/// times the stride. The radius-relative limits are set with this margin on every stride.
const RADIUS_MARGIN_PX: f32 = 2.0;

/// How far back from the far end (in `FingertipConfig::arm_gap_mm`) the second-arm rule
/// measures an arm's cut by the image border.
const BORDER_BACK_GAPS: f32 = 4.0;

/// Bins of the palm window's radius profile (`FingertipConfig::palm_first`).
const PROFILE_BINS: usize = 16;
const PROFILE_BIN_MM: f32 = 10.0;

/// A forearm whose band below the wrist has at least one node in `OFF_IMAGE_FRACTION` on the
/// image's border runs off the image there (`hand`).
const OFF_IMAGE_FRACTION: usize = 5;
/// The band below the wrist whose widths measure the forearm (mm).
const ARM_BAND_MM: f32 = 60.0;
/// A hand's own spacing is judged this far behind the blob's nearest point (mm): at the
/// hand, not its fingertips.
const HAND_BEHIND_NEAREST_MM: f32 = 50.0;
/// A lattice point without a node takes the node beside it on the same surface: within
/// `SAME_SURFACE_MM` plus `SAME_SURFACE_PER_MM` of the depth.
const SAME_SURFACE_MM: f32 = 10.0;
const SAME_SURFACE_PER_MM: f32 = 0.05;
/// Beyond `surface_jump_mm`, a surface seen obliquely may step by this fraction of its depth
/// per lattice step.
const SLOPE_PER_STEP: f32 = 0.03;
/// With no arm to go by, the deepest quarter of the blob's depth range is forearm (thesis
/// eq. 3.2).
const BASELINE_ARM_FRACTION: f32 = 0.25;

/// Whether `blob` reaches the image's border (its outermost lattice rows or columns).
fn touches_border(blob: &Blob, width: u32, height: u32, lattice: u32) -> bool {
    let (u0, u1, v0, v1) = blob.bbox;
    u0 < lattice || v0 < lattice || u1 + lattice >= width || v1 + lattice >= height
}

/// Whether node `i` lies on the image's border (within a grid step of it).
fn on_image_border(g: &Grid, i: usize, width: u32, height: u32) -> bool {
    let [x, y] = g.node_px[i];
    let to_border = x.min(y).min(width as f32 - 1.0 - x).min(height as f32 - 1.0 - y);
    to_border < g.stride as f32
}

/// The result of the split.
#[derive(Debug, Clone, Copy)]
pub struct Split {
    /// Node of the palm centre.
    pub centre: usize,
    /// Inscribed palm radius (mm).
    pub radius_mm: f32,
    /// Unit image direction from the palm centre towards the forearm.
    pub arm_dir: Option<[f32; 2]>,
    /// The wrist ellipse (eqs. 3.7-3.8): centre (px) and inverse covariance (px⁻²).
    pub wrist: Option<([f32; 2], [[f32; 2]; 2])>,
    /// Median half-width of the forearm within 60 mm below the wrist (mm), if seen: a
    /// cylinder looks equally wide from every side, so it measures the hand's size whatever
    /// the pose.
    pub arm_radius_mm: Option<f32>,
    /// The node of the hand furthest (geodesically) from its arm's exit, and the widest
    /// half-width (mm) within `fist_front_mm` of it: a fingertip's few millimetres on an
    /// open hand, a palm's width on a fist's curled fingers.
    pub far_node: Option<usize>,
    pub front_radius_mm: f32,
    /// The hand's palm lies outside the image (`Blob::partial`): `centre` is where the
    /// fingers enter it, `radius_mm` the widest half-width of the piece.
    pub partial: bool,
}

/// Build the grid for `blob`, its distance transform, and the arms: where they leave the
/// blob, and which nodes belong to which.
pub(super) fn build(det: &mut Detector, view: View<'_>, blob: &Blob, pixels: &[u32], exits: &[u32]) -> Option<()> {
    let View { k, width, height, .. } = view;
    let w = width as usize;
    let zmid = 0.5 * (blob.z_min_mm + blob.z_max_mm);
    let fx = k.fx as f32;
    let pitch = zmid / fx;
    // A multiple of the segmentation lattice, so grid anchors fall on blob pixels.
    let lattice = det.lattice as u32;
    let stride = (((det.config.grid_pitch_mm / pitch.max(1e-3)) / lattice as f32).round() as u32).clamp(1, 4) * lattice;
    // A hand whose lattice points lie closer than `quincunx_mm` keeps every other one, so it
    // costs about what a hand further away does. Its spacing is judged at the hand, the
    // blob's near end (the forearm runs back to the body).
    let q = det.config.quincunx_mm;
    let quincunx = stride == lattice && q > 0.0 && stride as f32 * (blob.z_min_mm + HAND_BEHIND_NEAREST_MM) / fx < q;
    let (u0, u1, v0, v1) = blob.bbox;
    let g: &mut Grid = &mut det.grid;
    g.stride = stride;
    g.quincunx = quincunx;
    g.inv_fx = 1.0 / fx;
    g.u0 = u0;
    g.v0 = v0;
    g.gw = ((u1.saturating_sub(u0)).div_ceil(stride)) as usize;
    g.gh = ((v1.saturating_sub(v0)).div_ceil(stride)) as usize;
    let cells = g.gw * g.gh;
    if cells == 0 || cells > 4_000_000 {
        return None;
    }
    // Cells are padded by one empty cell on every side, so neighbours need no bounds tests.
    let pw = g.gw + 2;
    g.cell_node.clear();
    g.cell_node.resize(pw * (g.gh + 2), -1);
    g.node_cell.clear();
    g.node_pos.clear();
    g.node_px.clear();
    // A cell's node is its anchor pixel, or else the first blob pixel along its diagonal:
    // the `rank`-th lattice point along it. Each blob pixel on a diagonal marks its cell with
    // the lowest rank seen (as `-2 - rank`; -1 is empty), then the cells' nodes are numbered
    // row by row. (No image-sized mask of the blob: the hand's pixels are all it reads.)
    if w == 0 {
        return None;
    }
    mark_cells(g, &det.config, view, blob, pixels, lattice);
    number_nodes(g, view, lattice);
    let nn = g.node_pos.len();
    if nn < 4 {
        return None;
    }
    edges(&mut det.grid, det.config.surface_jump_mm, lattice as f32);
    distance_transform(det, fx, zmid);
    // The exit an arm needs, in nodes of this grid: the same length in millimetres at every
    // distance.
    let node_mm = (det.grid.node_step_px() * pitch).max(1e-3);
    let min_nodes = (det.config.min_arm_exit_mm / node_mm).ceil().max(1.0) as usize;
    find_exits(det, view, blob, pixels, exits, min_nodes);
    let gap_cells = ((det.config.arm_gap_mm * fx / zmid.max(1.0)) / stride as f32).ceil().max(1.0) as i64;
    arms(det, gap_cells, min_nodes, node_mm);
    if det.config.stranded_exits && stranded_exits(det, w, height as usize, min_nodes) {
        arms(det, gap_cells, min_nodes, node_mm);
    }
    second_arm(det, view, blob, exits, gap_cells, (min_nodes, node_mm));
    fork(det);
    Some(())
}

/// Mark each cell of the grid that holds a blob pixel on its diagonal (stray readings and
/// flying pixels left out) with the lowest such pixel's rank along it.
fn mark_cells(g: &mut Grid, cfg: &FingertipConfig, view: View<'_>, blob: &Blob, pixels: &[u32], lattice: u32) {
    let View { z, width, height, .. } = view;
    let (w, npx) = (width as usize, width as usize * height as usize);
    let (speck_mm, flying_mm) = (cfg.speck_mm, cfg.flying_mm);
    let (u0, u1, v0, v1) = blob.bbox;
    let (stride, pw) = (g.stride, g.gw + 2);
    for &p in pixels {
        let (uu, vv) = (p % width, p / width);
        if p as usize >= npx || uu < u0 || vv < v0 || uu >= u1 || vv >= v1 {
            continue;
        }
        let (du, dv) = (uu - u0, vv - v0);
        let (gx, gy) = ((du / stride) as usize, (dv / stride) as usize);
        let off = du % stride;
        if off != dv % stride || off % lattice != 0 || gx >= g.gw || gy >= g.gh {
            continue;
        }
        if speck(z, w, npx, p as usize, speck_mm) || flying(z, w, npx, p as usize, flying_mm) {
            continue;
        }
        let mark = -2 - (off / lattice) as i32;
        let c = &mut g.cell_node[(gy + 1) * pw + gx + 1];
        if *c == -1 || mark > *c {
            *c = mark;
        }
    }
}

/// Number the marked cells' nodes row by row, with their 3D and image points.
fn number_nodes(g: &mut Grid, view: View<'_>, lattice: u32) {
    let View { z, k, width, .. } = view;
    let w = width as usize;
    let (inv_fx, inv_fy) = (1.0 / k.fx, 1.0 / k.fy);
    let (stride, pw, u0, v0, quincunx) = (g.stride, g.gw + 2, g.u0, g.v0, g.quincunx);
    // On a quincunx, a point whose (absolute) column and row sum to an odd number keeps its
    // mark (-2: in the hand, no node).
    let parity = ((u0 / stride + v0 / stride) & 1) as usize;
    for gy in 0..g.gh {
        for gx in 0..g.gw {
            let cell = (gy + 1) * pw + gx + 1;
            let mark = g.cell_node[cell];
            if mark == -1 {
                continue;
            }
            if quincunx && (gx + gy + parity) & 1 == 1 {
                // Two odd points touching diagonally with neither point beside both in the
                // hand (a strip one point wide, running diagonally between the even points)
                // are a link no even node follows: both are nodes too.
                let inside = |c: usize| g.cell_node[c] != -1;
                let lone = |d: usize, side: usize, vert: usize| inside(d) && !inside(side) && !inside(vert);
                let (up, down) = (cell - pw, cell + pw);
                if !(lone(down + 1, cell + 1, down)
                    || lone(down - 1, cell - 1, down)
                    || lone(up + 1, cell + 1, up)
                    || lone(up - 1, cell - 1, up))
                {
                    continue;
                }
            }
            let d = (-2 - mark) as u32 * lattice;
            let (uu, vv) = (u0 + gx as u32 * stride + d, v0 + gy as u32 * stride + d);
            let zp = z.at(vv as usize * w + uu as usize);
            g.cell_node[cell] = g.node_pos.len() as i32;
            g.node_cell.push(cell as u32);
            // `Intrinsics::camera_from_image` with the divisions hoisted: a product by the
            // reciprocal in f64. It may differ from the quotient in the f64's last bit,
            // which the rounding to f32 hides in all but about one value in 10^8.
            let zd = zp as f64;
            g.node_pos.push([((uu as f64 - k.cx) * zd * inv_fx) as f32, ((vv as f64 - k.cy) * zd * inv_fy) as f32, zp]);
            g.node_px.push([uu as f32, vv as f32]);
        }
    }
}

/// Two hands that touch, only one of whose arms has an exit: the other arm's end, which
/// lies as deep as the exit (a forearm ends at the body; a hand is held in front of it),
/// is then the furthest point from that exit, and would be taken for the hand. It is an
/// exit of its own.
///
/// Near the body (`Blob::near_body`) a hand lies as deep as its own arm's exit: the rule
/// does not apply.
fn second_arm(det: &mut Detector, view: View<'_>, blob: &Blob, exits: &[u32], gap_cells: i64, (min_nodes, node_mm): (usize, f32)) {
    let (width, height) = (view.width, view.height);
    let w = width as usize;
    let (far_min, depth) = (det.config.second_arm_mm, det.config.second_arm_depth_mm);
    if far_min > 0.0 && !det.sources.is_empty() && !blob.near_body {
        let g = &det.grid;
        let de = &g.node_exit_dist;
        let far = de.iter().copied().filter(|d| d.is_finite()).fold(0.0f32, f32::max);
        let exit_z = det.sources.iter().map(|&n| g.node_pos[n as usize][2]).sum::<f32>() / det.sources.len() as f32;
        if far >= far_min {
            let (mut zs, mut n, mut wide) = (0.0f32, 0usize, 0.0f32);
            // Where the blob's arm crosses the cut, the far end may instead be another arm
            // leaving through the image's side (one user's two hands touching in the image,
            // one forearm running off it). The border cuts that arm short, and its radii
            // with it: its width is then the cut's, half its length along the border, taken
            // over `BORDER_BACK_GAPS` arm gaps since it crosses the border obliquely.
            let (mut edge, mut on_edge) = ([0u32; 32], 0usize);
            let (l, wf, hf) = (det.lattice as f32, w as f32, height as f32);
            let border_back = far - BORDER_BACK_GAPS * det.config.arm_gap_mm;
            let across_border = !exits.is_empty() && touches_border(blob, width, height, det.lattice as u32);
            for (i, &d) in de.iter().enumerate() {
                if !d.is_finite() {
                    continue;
                }
                if d >= far - det.config.arm_gap_mm {
                    zs += g.node_pos[i][2];
                    n += 1;
                }
                // Its width a little further back (the very end of a rounded forearm is
                // thin too).
                if d >= far - 2.0 * det.config.arm_gap_mm {
                    wide = wide.max(g.node_radius[i]);
                }
                if across_border && d >= border_back && on_edge < edge.len() {
                    let [x, y] = g.node_px[i];
                    if x < l || y < l || x + l >= wf || y + l >= hf {
                        edge[on_edge] = i as u32;
                        on_edge += 1;
                    }
                }
            }
            let edge = &edge[..on_edge];
            for (k, &a) in edge.iter().enumerate() {
                for &b in &edge[k + 1..] {
                    wide = wide.max(0.5 * dist3(g.node_pos[a as usize], g.node_pos[b as usize]));
                }
            }
            // A forearm ends wide; a hand's furthest point is a fingertip.
            if n >= min_nodes && zs / n as f32 >= exit_z - depth && wide >= det.config.second_arm_width_mm {
                let before = det.sources.len();
                for i in 0..de.len() {
                    if de[i].is_finite() && de[i] >= far - det.config.arm_gap_mm {
                        det.sources.push(i as u32);
                    }
                }
                if det.sources.len() > before {
                    arms(det, gap_cells, min_nodes, node_mm);
                }
            }
        }
    }
}

/// Where the arm leaves the blob (`Detector::sources`): behind the cut plane, else at the
/// image border, else (a whole arm in front of the body) at its deepest nodes.
fn find_exits(det: &mut Detector, view: View<'_>, blob: &Blob, pixels: &[u32], exits: &[u32], min_nodes: usize) {
    let (z, w, hgt) = (view.z, view.width as usize, view.height as usize);
    let g: &Grid = &det.grid;
    det.sources.clear();
    let cell_of = |g: &Grid, p: u32| -> Option<u32> {
        let (x, y) = ((p as usize % w) as u32, (p as usize / w) as u32);
        if x < g.u0 || y < g.v0 {
            return None;
        }
        let (cx, cy) = (((x - g.u0) / g.stride) as usize, ((y - g.v0) / g.stride) as usize);
        if cx >= g.gw || cy >= g.gh {
            return None;
        }
        let pw = g.gw + 2;
        let c = (cy + 1) * pw + cx + 1;
        let n = g.cell_node[c];
        if n >= 0 {
            return Some(n as u32);
        }
        // A quincunx's point without a node: the node beside it nearest in depth, if on the
        // same surface (a hand held in front of its arm can lie beside the arm's exit in the
        // image).
        if n != -2 {
            return None;
        }
        let zp = z.at(p as usize);
        let dz = |m: i32| (m >= 0).then(|| (m as u32, (g.node_pos[m as usize][2] - zp).abs()));
        let best = [c - 1, c + 1, c - pw, c + pw].iter().filter_map(|&q| dz(g.cell_node[q])).min_by(|a, b| a.1.total_cmp(&b.1));
        best.filter(|&(_, d)| d <= SAME_SURFACE_MM + SAME_SURFACE_PER_MM * zp).map(|(m, _)| m)
    };
    for &p in exits {
        if let Some(n) = cell_of(g, p) {
            det.sources.push(n);
        }
    }
    if det.sources.is_empty() {
        // Blob pixels lie on the segmentation lattice: its outermost rows and columns are
        // the border (the image's last row or column may fall between lattice points).
        let l = det.lattice;
        for &p in pixels {
            let (x, y) = (p as usize % w, p as usize / w);
            if x < l || y < l || x + l >= w || y + l >= hgt {
                if let Some(n) = cell_of(g, p) {
                    det.sources.push(n);
                }
            }
        }
        // A hand so near that its fingers, thumb and forearm all run off the image: the arm
        // is the deepest of them (the thesis's cue, eq. 3.2), so only the border nodes near
        // the deepest one are its exit.
        deepest_border(g, &mut det.sources, det.config.border_arm_band_mm, min_nodes);
    }
    // An arm that ends just in front of the cut (an elbow tucked in, meeting the body across
    // a depth step rather than crossing the cut) leaves there too: its boundary nodes within
    // `deep_exit_mm` of the cut are exits (only the boundary crosses the cut).
    // A blob followed up to the far cut near the body (`Blob::near_body`) may reach that cut
    // with the hand itself: its boundary there is no arm's end.
    let (band, cut_mm) = (det.config.deep_exit_mm, blob.cut_mm);
    if band > 0.0 && cut_mm > 0.0 && !blob.near_body {
        for (i, p) in g.node_pos.iter().enumerate() {
            if p[2] >= cut_mm - band && on_boundary(g, i) {
                det.sources.push(i as u32);
            }
        }
    }
    // A whole arm in front of the body (an elbow tucked in, its end meeting the body across
    // a depth step) neither crosses the cut nor the border. The thesis's cue (eq. 3.2) still
    // holds: the forearm is the deepest part of an arm, so its deepest nodes are its exit.
    // A hand alone (a push, its forearm hidden behind it) is too shallow to count, and too
    // short: an arm held across the body spans little depth, but reaches further from its
    // deepest end than a hand does from its wrist.
    let (deep, long) = (det.config.floating_arm_depth_mm, det.config.floating_arm_length_mm);
    if det.sources.is_empty() && (deep > 0.0 || long > 0.0) {
        let zmax = g.node_pos.iter().fold(0.0f32, |m, p| m.max(p[2]));
        let zcut = zmax - 0.1 * if deep > 0.0 { deep } else { long };
        for (i, p) in g.node_pos.iter().enumerate() {
            if p[2] >= zcut {
                det.sources.push(i as u32);
            }
        }
        let arm = (deep > 0.0 && blob.z_max_mm - blob.z_min_mm > deep) || (long > 0.0 && reaches(&g.node_pos, &det.sources, long));
        if !arm {
            det.sources.clear();
        }
    }
}

/// The `k`-th largest of `depths` (k at most 16; 0 if there are fewer).
fn kth_deepest(depths: impl Iterator<Item = f32>, k: usize) -> f32 {
    let mut top = [0.0f32; 16];
    let k = k.clamp(1, top.len());
    for d in depths {
        if d > top[k - 1] {
            let mut j = k - 1;
            while j > 0 && top[j - 1] < d {
                top[j] = top[j - 1];
                j -= 1;
            }
            top[j] = d;
        }
    }
    top[k - 1]
}

/// Keep only the border exits `sources` within `band` (`border_arm_band_mm`) of the deepest
/// depth that as many of them reach as an arm's exit needs (`min_nodes`): a strip of a
/// deeper surface (the far forearm seen beside the hand's edge) is narrower than a
/// forearm's cross-section, and does not set the band.
fn deepest_border(g: &Grid, sources: &mut Vec<u32>, band: f32, min_nodes: usize) {
    if band <= 0.0 {
        return;
    }
    let zmax = kth_deepest(sources.iter().map(|&n| g.node_pos[n as usize][2]), min_nodes);
    sources.retain(|&n| g.node_pos[n as usize][2] >= zmax - band);
}

/// Exits that reach only a minority of the blob's nodes (a deeper piece of the forearm
/// seen beside a hand pushed near the sensor, which the segmentation joined to it but which
/// lies on another surface, so the grid does not link them) are not the hand's. When the
/// nodes they do not reach touch the image's border with at least an arm's exit of nodes,
/// those border nodes replace them (`Detector::sources`), the deepest of them as in
/// `find_exits`: the hand's own arm leaves the image there. When they do not (a forearm
/// ending in front of the body, its exit a few mixed readings at the hand's silhouette that
/// lie deeper than the forearm's end), the deepest of them replace them, as for an arm
/// wholly in front of the body (`floating_arm_depth_mm`). Returns whether the exits changed.
fn stranded_exits(det: &mut Detector, w: usize, h: usize, min_nodes: usize) -> bool {
    let g: &Grid = &det.grid;
    let nn = g.node_pos.len();
    if det.sources.is_empty() || g.node_exit_dist.len() != nn {
        return false;
    }
    let reached = g.node_exit_dist.iter().filter(|d| d.is_finite()).count();
    if 2 * reached >= nn {
        return false;
    }
    let l = det.lattice as f32;
    let (wf, hf) = (w as f32, h as f32);
    let border = |i: usize| {
        let [x, y] = g.node_px[i];
        !g.node_exit_dist[i].is_finite() && (x < l || y < l || x + l >= wf || y + l >= hf)
    };
    if (0..nn).filter(|&i| border(i)).count() < min_nodes.max(1) {
        // No border: the stranded nodes' own deepest ones (a forearm that ends in front of
        // nothing, where readings mixing hand and body beside the hand would be its exit).
        let deep = det.config.floating_arm_depth_mm;
        if deep <= 0.0 {
            return false;
        }
        let free = |i: usize| !g.node_exit_dist[i].is_finite();
        let zmax = kth_deepest((0..nn).filter(|&i| free(i)).map(|i| g.node_pos[i][2]), min_nodes);
        let zcut = zmax - 0.1 * deep;
        det.sources.clear();
        det.sources.extend((0..nn).filter(|&i| free(i) && g.node_pos[i][2] >= zcut).map(|i| i as u32));
        return true;
    }
    det.sources.clear();
    det.sources.extend((0..nn).filter(|&i| border(i)).map(|i| i as u32));
    deepest_border(g, &mut det.sources, det.config.border_arm_band_mm, min_nodes);
    true
}

/// Whether some node lies at least `mm` (3D) from the centroid of the nodes `from`.
fn reaches(pos: &[[f32; 3]], from: &[u32], mm: f32) -> bool {
    if from.is_empty() {
        return false;
    }
    let n = from.len() as f32;
    let mut c = [0.0f32; 3];
    for &i in from {
        let p = pos[i as usize];
        for k in 0..3 {
            c[k] += p[k] / n;
        }
    }
    pos.iter().any(|&p| dist3(p, c) >= mm)
}

/// Whether node `i` lies on the hand's boundary: a lattice point next to it is not in the
/// hand. (On the full grid, a node with a missing neighbour; a quincunx node's neighbours
/// along rows and columns are two points away, and one can be missing inside the hand.)
fn on_boundary(g: &Grid, i: usize) -> bool {
    if !g.quincunx {
        return g.node_nbr[i].contains(&(i as u32));
    }
    let (c, pw) = (g.node_cell[i] as usize, g.gw + 2);
    [c - pw - 1, c - pw, c - pw + 1, c - 1, c + 1, c + pw - 1, c + pw, c + pw + 1].iter().any(|&q| g.cell_node[q] == -1)
}

/// Whether pixel `p` is a speck: a reading none of whose 8 neighbours lies within `tol_mm`
/// of it (a stray return in the gap between two fingers, which would join them).
fn speck(z: DepthMm<'_>, w: usize, npx: usize, p: usize, tol_mm: f32) -> bool {
    if tol_mm <= 0.0 || p < w + 1 || p + w + 1 >= npx {
        return false;
    }
    let zp = z.at(p);
    let near = |q: usize| (z.at(q) - zp).abs() <= tol_mm;
    !(near(p - 1) || near(p + 1) || near(p - w) || near(p + w) || near(p - w - 1) || near(p - w + 1) || near(p + w - 1) || near(p + w + 1))
}

/// Whether pixel `p` is a flying pixel: a mixed reading at a depth edge, which lies between
/// two opposite neighbours (along a row, a column or a diagonal), more than `tol_mm` behind
/// the nearer and in front of the further. (A surface steep enough to do that is seen at a
/// grazing angle, where the sensor mixes too.)
fn flying(z: DepthMm<'_>, w: usize, npx: usize, p: usize, tol_mm: f32) -> bool {
    if tol_mm <= 0.0 || p < w + 1 || p + w + 1 >= npx {
        return false;
    }
    // In raw units (the tolerance rounded down to one, and at most the raw range, so the
    // bounds below cannot overflow whatever the scale), on the three rows around `p` (read
    // once each, bounds checked once).
    let (r, t) = (z.raw(), (tol_mm / z.scale()).min(u16::MAX as f32) as i32);
    let (up, mid, down) = (&r[p - w - 1..p - w + 2], &r[p - 1..p + 2], &r[p + w - 1..p + w + 2]);
    let (lo, hi) = (mid[1] as i32 - t, mid[1] as i32 + t);
    let between = |a: u16, b: u16| {
        let (near, far) = (a.min(b) as i32, a.max(b) as i32);
        near > 0 && near < lo && far > hi
    };
    between(mid[0], mid[2]) || between(up[1], down[1]) || between(up[0], down[2]) || between(up[2], down[0])
}

/// The graph: 8-neighbours and their 3D edge lengths, once per hand. Each edge is measured
/// once, from the node that comes first (nodes are numbered row by row), and stored on both.
/// Neighbours on different surfaces (`FingertipConfig::surface_jump_mm`) are not linked.
fn edges(g: &mut Grid, jump: f32, lattice: f32) {
    if g.quincunx {
        link::<true>(g, jump, lattice)
    } else {
        link::<false>(g, jump, lattice)
    }
}

/// `edges` on the full grid, or (`QUINCUNX`, `Grid::quincunx`) on a quincunx: there, in each
/// of the 8 directions a node's neighbour is the next lattice point if it is a node (a
/// diagonal one, or an odd point made a node), else, along a row or column, the point after
/// it, if that is a node and the point between is in the hand: a gap one point wide between
/// two fingers cuts them apart, as on the full grid.
fn link<const QUINCUNX: bool>(g: &mut Grid, jump: f32, lattice: f32) {
    let nn = g.node_pos.len();
    // Directions 4..8 of the neighbour order (-1,-1), (0,-1), (1,-1), (-1,0), (1,0), (-1,1),
    // (0,1), (1,1) point to later nodes; the opposite of direction k is 7 - k. Each node's
    // row is written once: its forward edges measured, its backward ones copied from the
    // earlier node's forward edge (already in `node_edge`).
    let pw = g.gw + 2;
    let forward = [1, pw - 1, pw, pw + 1];
    let (mut lo, mut hi) = (f32::INFINITY, 0.0f32);
    let (cells, cell_node, pos) = (&g.node_cell[..], &g.cell_node[..], &g.node_pos[..]);
    let (nbr, edge) = (&mut g.node_nbr, &mut g.node_edge);
    nbr.clear();
    edge.clear();
    let px = &g.node_px[..];
    // Nodes on one surface: their depths differ by at most `jump`, plus 3% of the depth per
    // lattice step between them. (A point of the hand beside a deeper part of the arm in the
    // image, both in the blob, is not a step along the surface.)
    let same = |a: usize, b: usize| {
        let (za, zb) = (pos[a][2], pos[b][2]);
        let dz = (za - zb).abs();
        // (Most edges: no step over `jump` at all.)
        if jump <= 0.0 || dz <= jump {
            return true;
        }
        let steps = ((px[a][0] - px[b][0]).abs().max((px[a][1] - px[b][1]).abs()) / lattice).max(1.0);
        dz <= jump + steps * SLOPE_PER_STEP * za.max(zb)
    };
    let node = |c: Option<usize>| c.and_then(|c| cell_node.get(c)).and_then(|&n| usize::try_from(n).ok());
    let inside = |c: Option<usize>| c.and_then(|c| cell_node.get(c)).is_some_and(|&n| n != -1);
    for i in 0..nn {
        let c = cells[i] as usize;
        let pu = pos[i];
        let (mut nb, mut ed) = ([i as u32; 8], [0.0f32; 8]);
        for (j, &o) in forward.iter().enumerate() {
            let (back, ahead) = if QUINCUNX {
                let axial = j == 0 || j == 2;
                let step = |k: usize, ahead: bool| if ahead { c.checked_add(k * o) } else { c.checked_sub(k * o) };
                let reach = |ahead: bool| {
                    node(step(1, ahead)).or_else(|| (axial && inside(step(1, ahead))).then(|| node(step(2, ahead))).flatten())
                };
                (reach(false), reach(true))
            } else {
                // The padding keeps every neighbour of a node inside the cells.
                (usize::try_from(cell_node[c - o]).ok(), usize::try_from(cell_node[c + o]).ok())
            };
            // The earlier node found this edge as its forward one (on a quincunx it may have
            // found none).
            if let Some(u) = back {
                // (The earlier node linked to this one, unless the surfaces differ.)
                if nbr[u][4 + j] == i as u32 {
                    nb[3 - j] = u as u32;
                    ed[3 - j] = edge[u][4 + j];
                }
            }
            if let Some(v) = ahead.filter(|&v| same(i, v)) {
                let e = dist3(pu, pos[v]);
                nb[4 + j] = v as u32;
                ed[4 + j] = e;
                if e > 0.0 && e < lo {
                    lo = e;
                }
                if e > hi {
                    hi = e;
                }
            }
        }
        nbr.push(nb);
        edge.push(ed);
    }
    g.min_edge = lo;
    g.max_edge = hi;
}

/// Chamfer (3-4) distance transform on the grid: each node's distance to the blob's outside
/// (`Grid::node_radius`, mm).
fn distance_transform(det: &mut Detector, fx: f32, zmid: f32) {
    // Chamfer (3-4) distance transform on the grid, padded by one background cell on every
    // side so the passes need no bounds tests; the outside of the blob is the boundary.
    // Only background connected to the border is boundary: holes inside the hand (pixels a
    // sensor dropped at a grazing angle) must not shrink the palm's inscribed circle.
    let (gw, gh) = (det.grid.gw, det.grid.gh);
    det.dt.clear();
    det.dt.resize((gw + 2) * (gh + 2), DT_FAR);
    outside_background(det);
    open_large_holes(det, zmid);
    chamfer(det, fx);
}

/// A distance-transform cell not yet reached.
const DT_FAR: u32 = u32::MAX / 2;

/// Mark the background connected to the grid's border as boundary (0).
fn outside_background(det: &mut Detector) {
    let g: &Grid = &det.grid;
    let (gw, gh) = (g.gw, g.gh);
    let pw = gw + 2;
    let dt = &mut det.dt;
    // In each row, the cells before its first node and after its last are outside at once
    // (most of the background); only the background between them (gaps between fingers, and
    // holes) is flooded from its outside neighbours.
    for y in 0..gh + 2 {
        let row = &mut dt[y * pw..(y + 1) * pw];
        let cells = if y == 0 || y == gh + 1 { None } else { Some(&g.cell_node[y * pw + 1..y * pw + 1 + gw]) };
        let first = cells.and_then(|c| c.iter().position(|&n| n != -1));
        let last = cells.and_then(|c| c.iter().rposition(|&n| n != -1));
        match (first, last) {
            (Some(a), Some(b)) => {
                row[..=a].fill(0);
                row[b + 2..].fill(0);
            }
            _ => row.fill(0),
        }
    }
    det.stack.clear();
    for y in 1..=gh {
        for x in 1..=gw {
            let i = y * pw + x;
            if dt[i] != 0 && g.cell_node[i] == -1 && (dt[i - 1] == 0 || dt[i + 1] == 0 || dt[i - pw] == 0 || dt[i + pw] == 0) {
                dt[i] = 0;
                det.stack.push(i as u32);
            }
        }
    }
    while let Some(i) = det.stack.pop() {
        let i = i as usize;
        let (x, y) = (i % pw, i / pw);
        for (nx, ny) in [(x.wrapping_sub(1), y), (x + 1, y), (x, y.wrapping_sub(1)), (x, y + 1)] {
            if nx == 0 || ny == 0 || nx >= pw - 1 || ny > gh {
                continue;
            }
            let j = ny * pw + nx;
            if dt[j] != 0 && g.cell_node[j] == -1 {
                dt[j] = 0;
                det.stack.push(j as u32);
            }
        }
    }
}

/// A large hole is background seen through the hand's outline, not dropped readings: the
/// gap between two forearms that touch at both ends (hands held together), a thumb and
/// finger ring held wide. It bounds the palms beside it (it becomes boundary too).
fn open_large_holes(det: &mut Detector, zmid: f32) {
    let g: &Grid = &det.grid;
    let (gh, pw) = (g.gh, g.gw + 2);
    let dt = &mut det.dt;
    const FAR: u32 = DT_FAR;
    let hole_min = det.config.hole_edge_mm2;
    if hole_min > 0.0 {
        let cell = g.stride as f32 * zmid * g.inv_fx;
        let min_cells = (hole_min / (cell * cell).max(1e-3)).ceil() as usize;
        const SEEN: u32 = FAR - 1;
        for seed in pw..pw * (gh + 1) {
            if dt[seed] != FAR || g.cell_node[seed] != -1 {
                continue;
            }
            // Count the hole, marking it seen; then clear it if large enough.
            for (from, to) in [(FAR, SEEN), (SEEN, 0)] {
                let mut size = 0usize;
                dt[seed] = to;
                det.stack.push(seed as u32);
                while let Some(i) = det.stack.pop() {
                    let i = i as usize;
                    size += 1;
                    for j in [i - 1, i + 1, i - pw, i + pw] {
                        if dt[j] == from && g.cell_node[j] == -1 {
                            dt[j] = to;
                            det.stack.push(j as u32);
                        }
                    }
                }
                if size < min_cells {
                    break;
                }
            }
        }
    }
}

/// The distance transform's two passes over `det.dt` (0 outside the hand, large inside),
/// and each node's radius from it.
fn chamfer(det: &mut Detector, fx: f32) {
    let g: &mut Grid = &mut det.grid;
    let stride = g.stride;
    let (gw, gh) = (g.gw, g.gh);
    let pw = gw + 2;
    let dt = &mut det.dt;
    // The two passes, row by row against the row before (after): slices of one row each.
    for y in 1..=gh {
        let (before, rest) = dt.split_at_mut(y * pw);
        let (prev, row) = (&before[(y - 1) * pw..], &mut rest[..pw]);
        for x in 1..=gw {
            if row[x] > 0 {
                let m = (row[x - 1] + 3).min(prev[x] + 3).min(prev[x - 1] + 4).min(prev[x + 1] + 4);
                row[x] = row[x].min(m);
            }
        }
    }
    for y in (1..=gh).rev() {
        let (upto, after) = dt.split_at_mut((y + 1) * pw);
        let (row, next) = (&mut upto[y * pw..], &after[..pw]);
        for x in (1..=gw).rev() {
            if row[x] > 0 {
                let m = (row[x + 1] + 3).min(next[x] + 3).min(next[x + 1] + 4).min(next[x - 1] + 4);
                row[x] = row[x].min(m);
            }
        }
    }
    // The transform counts cells to the nearest cell outside the hand; the hand's edge lies
    // somewhere in between, so a coarser grid would measure every radius wider (by up to a
    // cell), and every limit set in palm radii would move with the stride. The radius is
    // the distance to the last hand node plus `RADIUS_MARGIN_PX`, the same on every stride.
    // (On a stride coarser than the lattice a cell's node may be any blob pixel on its
    // diagonal, so cells at the edge count as inside more often and radii still come out
    // wider: a 6-px grid on the 3-px lattice measured forearm half-widths up to 8 mm wider.)
    g.node_radius.clear();
    let s = stride as f32;
    for (&c, p) in g.node_cell.iter().zip(&g.node_pos) {
        let cells_dist = dt[c as usize] as f32 / 3.0;
        g.node_radius.push(((cells_dist - 1.0) * s + RADIUS_MARGIN_PX) * p[2] / fx);
    }
}

/// Two hands on one arm's exit: forearms that cross or touch before they leave the blob
/// (arms folded, hands apart) make a Y whose two ends are both hands. The far end `a` of an
/// arm is one. A node `b` is the end of a branch `(d_a(b) + d(b) - d(a)) / 2` long, where `d`
/// is the distance from the exit and `d_a` from `a` (geodesic both): about 0 along one arm
/// however bent, a finger's length between one hand's fingers. A branch at least `fork_mm`
/// long is a second hand's: the arm's nodes nearer (geodesically) to its end than to `a`
/// become an arm of their own. Every arm pays for the Dijkstra from `a` (5-9% of a hand's
/// instructions): no cheaper test bounds the branch from below. (A straight-line excess
/// `|a b| + d(b) - d(a)` is at most twice the branch, not at least: asked first, it skips
/// two hands whose forearms meet in a V below them, their ends 250 mm apart and as far from
/// the exit.)
fn fork(det: &mut Detector) {
    let min = det.config.fork_mm;
    if min <= 0.0 {
        return;
    }
    let arms_before = det.arms.len();
    for ai in 0..arms_before {
        let arm = det.arms[ai];
        let g = &det.grid;
        let (de, lab) = (&g.node_exit_dist, &g.node_label);
        let nn = g.node_pos.len();
        let mine = |i: usize| lab[i] == arm && de[i].is_finite();
        let Some(a) = (0..nn).filter(|&i| mine(i)).max_by(|&x, &y| de[x].total_cmp(&de[y])) else { continue };
        det.geo.from_sources(&det.grid, &[a as u32], &[arm]);
        let (g, da) = (&det.grid, &det.geo.dist);
        let (de, lab) = (&g.node_exit_dist, &g.node_label);
        let mine = |i: usize| lab[i] == arm && de[i].is_finite() && da[i].is_finite();
        let branch = |i: usize| 0.5 * (da[i] + de[i] - de[a]);
        let Some(b) = (0..nn).filter(|&i| mine(i)).max_by(|&x, &y| branch(x).total_cmp(&branch(y))) else { continue };
        if branch(b) < min {
            continue;
        }
        let Some(new) = free_label(det) else { return };
        det.geo.from_sources(&det.grid, &[a as u32, b as u32], &[arm, new]);
        split_arm(det, arm, new);
    }
}

/// An arm label no arm or exit uses (there are 8).
fn free_label(det: &Detector) -> Option<u8> {
    (0..8u8).find(|l| !det.arms.contains(l) && !det.source_label.contains(l))
}

/// Arm `arm`'s nodes that the last two-source search (`det.geo`, sources labelled `arm` and
/// `new`) gave to `new` become arm `new`'s.
fn split_arm(det: &mut Detector, arm: u8, new: u8) {
    let g = &mut det.grid;
    for i in 0..g.node_pos.len() {
        if g.node_label[i] == arm && g.node_exit_dist[i].is_finite() && det.geo.label[i] == new {
            g.node_label[i] = new;
        }
    }
    det.arms.push(new);
}

/// Two hands that touch, their forearms meeting before they leave the blob (one user's two
/// hands held together in front of the body): their exits are one arm, and the paths
/// between the hands run through where they touch, too short for a fork. Each hand has its
/// palm: `c1`, the one found on arm `arm`, is one. A second disc is another hand's palm when
/// it is about as wide (the narrower at least `touch_palm_ratio` of the wider, both at least
/// `edge_palm_min_mm`: a wrist or forearm behind a palm is wider than it), at least
/// `touch_apart_radii` of the first's radii away, at about the same distance from the exit
/// (within `touch_level_mm`), and the nodes nearer to it than to the first reach
/// `touch_finger_mm` further from the exit than it (its fingers; a wrist or an elbow has the
/// first hand beyond it) and `touch_arm_mm` nearer, down to exit nodes of its own (its
/// forearm; curled or joined fingers beyond the first palm have none), each disc keeping
/// `touch_palm_ratio` of its radius clear of the other's side. The arm's nodes nearer to the
/// second palm become an arm of their own (pushed to `det.arms`), and the radii are measured
/// again with the seam between the two as an edge. Returns whether it split the arm.
pub(super) fn touching(det: &mut Detector, arm: u8, c1: usize) -> bool {
    let cfg = det.config;
    if cfg.touch_palm_ratio <= 0.0 || det.arms.len() >= 4 {
        return false;
    }
    let g = &det.grid;
    let (de, lab, r) = (&g.node_exit_dist, &g.node_label, &g.node_radius);
    let nn = g.node_pos.len();
    if c1 >= nn || !de[c1].is_finite() {
        return false;
    }
    let mine = |i: usize| lab[i] == arm && de[i].is_finite();
    let widest = |keep: &dyn Fn(usize) -> bool| (0..nn).filter(|&i| mine(i) && keep(i)).max_by(|&x, &y| r[x].total_cmp(&r[y]));
    let (p1, r1, d1) = (g.node_pos[c1], r[c1], de[c1]);
    let apart = cfg.touch_apart_radii * r1;
    let level = cfg.touch_level_mm;
    let Some(c2) = widest(&|i| (de[i] - d1).abs() <= level && dist3(p1, g.node_pos[i]) >= apart) else { return false };
    if r[c2].min(r1) < cfg.touch_palm_ratio * r[c2].max(r1) || r[c2].min(r1) < cfg.edge_palm_min_mm {
        return false;
    }
    let Some(new) = free_label(det) else { return false };
    det.geo.from_sources(&det.grid, &[c1 as u32, c2 as u32], &[arm, new]);
    let g = &det.grid;
    let (de, lab, side) = (&g.node_exit_dist, &g.node_label, &det.geo.label);
    // Its fingers reach beyond it, and its own forearm back to the exit: some of the arm's
    // exit nodes lie nearer to it than to the first palm, and some nearer to that.
    let (ahead, back) = (de[c2] + cfg.touch_finger_mm, de[c2] - cfg.touch_arm_mm);
    let theirs = |i: usize| lab[i] == arm && side[i] == new && de[i].is_finite();
    if !(0..nn).any(|i| theirs(i) && de[i] >= ahead) || !(0..nn).any(|i| theirs(i) && de[i] <= back) {
        return false;
    }
    let exits = |s: u8| det.sources.iter().filter(|&&e| lab[e as usize] == arm && side[e as usize] == s).count();
    if exits(new) < 2 || exits(arm) < 2 {
        return false;
    }
    // Each disc lies on its own side of the seam (fingers held together beyond a palm make a
    // disc too, but half of it lies on the palm's side).
    let p2 = g.node_pos[c2];
    let (mut seam1, mut seam2) = (f32::INFINITY, f32::INFINITY);
    for i in 0..nn {
        if lab[i] != arm || !de[i].is_finite() {
            continue;
        }
        if side[i] == new {
            seam1 = seam1.min(dist3(p1, g.node_pos[i]));
        } else {
            seam2 = seam2.min(dist3(p2, g.node_pos[i]));
        }
    }
    if seam1 < cfg.touch_palm_ratio * r1 || seam2 < cfg.touch_palm_ratio * r[c2] {
        return false;
    }
    split_arm(det, arm, new);
    // Where the hands touch, neither's palm ends in the blob's outline: the seam between
    // the two arms' nodes bounds both, and the radii are measured again.
    let g = &det.grid;
    let pw = g.gw + 2;
    let label_at = |c: usize| {
        let n = g.cell_node[c];
        if n < 0 {
            u8::MAX
        } else {
            g.node_label[n as usize]
        }
    };
    for &c in &g.node_cell {
        let c = c as usize;
        let l = label_at(c);
        if (l == arm || l == new)
            && [c - 1, c + 1, c - pw, c + pw].iter().any(|&o| matches!(label_at(o), x if x != l && (x == arm || x == new)))
        {
            det.dt[c] = 0;
        }
    }
    chamfer(det, 1.0 / det.grid.inv_fx);
    true
}

/// Cluster the exit nodes in `det.sources` into arms (`det.arms`, `det.source_label`) and
/// label every node with its geodesically nearest arm and the distance to its exit.
pub(super) fn arms(det: &mut Detector, gap_cells: i64, min_nodes: usize, node_mm: f32) {
    thin_exits(det);
    cluster_exits(det, gap_cells);
    merge_clusters(det);
    let (is_arm, largest) = arm_clusters(det, min_nodes, node_mm);
    keep_arms(det, is_arm, largest);
}

/// Sort and dedup the exit nodes. The arm clustering is quadratic in them: a frame whose
/// every node is an exit (noise, a blob filling the image) keeps an even sample of them.
fn thin_exits(det: &mut Detector) {
    det.sources.sort_unstable();
    det.sources.dedup();
    if det.sources.len() > MAX_EXITS {
        let step = det.sources.len().div_ceil(MAX_EXITS);
        let mut k = 0;
        det.sources.retain(|_| {
            k += 1;
            (k - 1) % step == 0
        });
    }
}

/// Arms: clusters of exit nodes (gaps of up to `arm_gap_mm` join). Hands that touch make one
/// blob with two arms; each node then belongs to the arm it is geodesically nearest.
fn cluster_exits(det: &mut Detector, gap_cells: i64) {
    let g: &Grid = &det.grid;
    det.source_label.clear();
    det.source_label.resize(det.sources.len(), u8::MAX);
    let mut arms = 0u8;
    let gwl = g.gw + 2;
    // Each exit's cell column and row, once (the clustering compares every pair).
    det.source_xy.clear();
    det.source_xy.extend(det.sources.iter().map(|&n| {
        let c = g.node_cell[n as usize] as usize;
        [(c % gwl) as i32, (c / gwl) as i32]
    }));
    let gap = gap_cells.min(i32::MAX as i64) as i32;
    for i in 0..det.sources.len() {
        if det.source_label[i] != u8::MAX {
            continue;
        }
        let label = arms.min(7);
        arms = arms.saturating_add(1);
        det.source_label[i] = label;
        // Breadth-first over the exit nodes: O(n²) in their number.
        det.stack.clear();
        det.stack.push(i as u32);
        while let Some(a) = det.stack.pop() {
            let [ax, ay] = det.source_xy[a as usize];
            for bi in 0..det.sources.len() {
                if det.source_label[bi] == u8::MAX {
                    let [bx, by] = det.source_xy[bi];
                    if (ax - bx).abs().max((ay - by).abs()) <= gap {
                        det.source_label[bi] = label;
                        det.stack.push(bi as u32);
                    }
                }
            }
        }
    }
}

/// Clusters whose centres lie closer than `arm_merge_mm` are one arm whose exit was broken
/// up by holes: two arms' exits are at least a forearm apart.
fn merge_clusters(det: &mut Detector) {
    let g: &Grid = &det.grid;
    let mut cent = [[0.0f32; 3]; 8];
    for (i, &l) in det.source_label.iter().enumerate() {
        let p = g.node_pos[det.sources[i] as usize];
        let c = &mut cent[l as usize];
        c[0] += p[0];
        c[1] += p[1];
        c[2] += 1.0;
    }
    let mut alias: [u8; 8] = [0, 1, 2, 3, 4, 5, 6, 7];
    for a in 0..8usize {
        for b in 0..a {
            if cent[a][2] > 0.0 && cent[b][2] > 0.0 {
                let (ax, ay) = (cent[a][0] / cent[a][2], cent[a][1] / cent[a][2]);
                let (bx, by) = (cent[b][0] / cent[b][2], cent[b][1] / cent[b][2]);
                if ((ax - bx).powi(2) + (ay - by).powi(2)).sqrt() < det.config.arm_merge_mm {
                    alias[a] = alias[b];
                    break;
                }
            }
        }
    }
    for l in det.source_label.iter_mut() {
        *l = alias[*l as usize];
    }
}

/// Which clusters are arms, and the largest cluster. An arm's exit is a cross-section of the
/// forearm: it has `min_nodes` nodes, and they span `min_arm_exit_mm` (each node covering
/// `node_mm`).
fn arm_clusters(det: &Detector, min_nodes: usize, node_mm: f32) -> ([bool; 8], u8) {
    let g: &Grid = &det.grid;
    // Smaller clusters (a few noisy
    // exit pixels, or a bent finger's knuckle dipping behind the cut: on a coarse lattice a
    // compact patch of exits has the nodes but not the length) are no arm.
    let mut sizes = [0usize; 8];
    let mut lo = [[f32::INFINITY; 2]; 8];
    let mut hi = [[f32::NEG_INFINITY; 2]; 8];
    for (i, &l) in det.source_label.iter().enumerate() {
        let (l, p) = (l as usize, g.node_pos[det.sources[i] as usize]);
        sizes[l] += 1;
        for k in 0..2 {
            lo[l][k] = lo[l][k].min(p[k]);
            hi[l][k] = hi[l][k].max(p[k]);
        }
    }
    let mut is_arm: [bool; 8] = std::array::from_fn(|l| {
        let span = (hi[l][0] - lo[l][0]).hypot(hi[l][1] - lo[l][1]) + node_mm;
        sizes[l] >= min_nodes && span >= det.config.min_arm_exit_mm
    });
    // An exit on the rim of a hole in the hand (a knuckle dipping behind the cut, seen
    // through the gap between two fingers) is no arm's while another arm leaves the hand on
    // its outside: a forearm crosses the cut at the blob's outline.
    if det.config.outline_arms {
        let pw = g.gw + 2;
        let dt = &det.dt;
        let mut outer = [false; 8];
        for (i, &l) in det.source_label.iter().enumerate() {
            let c = g.node_cell[det.sources[i] as usize] as usize;
            if [c - 1, c + 1, c - pw, c + pw].iter().any(|&q| g.cell_node[q] == -1 && dt.get(q).is_none_or(|&d| d == 0)) {
                outer[l as usize] = true;
            }
        }
        if (0..8).any(|l| is_arm[l] && outer[l]) {
            for l in 0..8 {
                is_arm[l] &= outer[l];
            }
        }
    }
    let largest = (0..8).max_by_key(|&l| (is_arm[l], sizes[l])).unwrap_or(0) as u8;
    (is_arm, largest)
}

/// Keep the arms' exits (with no arm at all, every cluster joins the largest), and label
/// every node with its nearest arm and its distance.
fn keep_arms(det: &mut Detector, is_arm: [bool; 8], largest: u8) {
    let g: &mut Grid = &mut det.grid;
    if is_arm[largest as usize] {
        // Far from every arm (nearer ones were merged into it above), they are no exit
        // either: they are dropped. With no arm at all, every cluster joins the largest.
        let mut k = 0;
        let labels = &det.source_label;
        det.sources.retain(|_| {
            k += 1;
            is_arm[labels[k - 1] as usize]
        });
        det.source_label.retain(|&l| is_arm[l as usize]);
    } else {
        det.source_label.fill(largest);
    }
    det.arms.clear();
    for l in 0..8u8 {
        if is_arm[l as usize] {
            det.arms.push(l);
        }
    }
    if det.arms.is_empty() && !det.sources.is_empty() {
        det.arms.push(largest);
    }
    if !det.sources.is_empty() {
        det.geo.from_sources(g, &det.sources, &det.source_label);
        g.node_exit_dist.clear();
        g.node_exit_dist.extend_from_slice(&det.geo.dist);
        g.node_label.clear();
        g.node_label.extend_from_slice(&det.geo.label);
    }
}

/// Of the hand's nodes on arm `arm` that are not forearm: the furthest (3D) distance from
/// the palm centre `centre` (mm), and their mean depth (mm).
pub(super) fn reach(g: &Grid, arm: Option<u8>, centre: usize) -> (f32, f32) {
    let c = g.node_pos[centre];
    let (mut best, mut zsum, mut n) = (0.0f32, 0.0f64, 0u32);
    for (i, p) in g.node_pos.iter().enumerate() {
        if g.node_forearm.get(i).copied().unwrap_or(false) || arm.is_some_and(|a| g.node_label.get(i) != Some(&a)) {
            continue;
        }
        best = best.max((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2));
        zsum += p[2] as f64;
        n += 1;
    }
    (best.sqrt(), if n > 0 { (zsum / n as f64) as f32 } else { c[2] })
}

/// The node of the widest distance-transform value among those `keep` accepts.
#[inline]
fn argmax(g: &Grid, keep: impl Fn(usize) -> bool) -> Option<usize> {
    (0..g.node_pos.len()).filter(|&i| keep(i)).max_by(|&a, &b| g.node_radius[a].total_cmp(&g.node_radius[b]))
}

/// Find the palm of the hand on arm `arm` (or, with no arm, of the whole blob) and mark
/// every node that is not that hand as forearm.
pub(super) fn hand(det: &mut Detector, arm: Option<u8>, blob: &Blob, (width, height): (u32, u32)) -> Option<Split> {
    let cfg = det.config;
    no_forearm(&mut det.grid);
    det.arm_widths.clear();
    let (mut far_node, mut front_radius_mm) = (None, 0.0f32);
    let centre = match arm {
        None => {
            // No way to tell where the arm is: the thesis's baseline (eq. 3.2), the nearer
            // three quarters of the depth range are hand, and nothing is forearm.
            let g = &det.grid;
            let wdepth = blob.z_max_mm - BASELINE_ARM_FRACTION * (blob.z_max_mm - blob.z_min_mm);
            argmax(g, |i| g.node_pos[i][2] < wdepth).or_else(|| argmax(g, |_| true))?
        }
        Some(arm) => {
            let found = palm_centre(&det.grid, &cfg, arm)?;
            (far_node, front_radius_mm) = (found.far_node, found.front_radius_mm);
            let c = palm_proper(&det.grid, &cfg, arm, &found);
            split_forearm(det, arm, c, blob, (width, height));
            c
        }
    };
    let g = &det.grid;
    let (arm_dir, wrist) = wrist_ellipse(g, arm, centre);
    let radius_mm = g.node_radius[centre];
    let arm_radius_mm = arm_radius(&cfg, &mut det.arm_widths, arm, radius_mm);
    Some(Split { centre, radius_mm, arm_dir, wrist, arm_radius_mm, far_node, front_radius_mm, partial: false })
}

/// Whether node `i` is arm `arm`'s and reached from its exit.
fn on_arm(g: &Grid, arm: u8, i: usize) -> bool {
    g.node_label[i] == arm && g.node_exit_dist[i].is_finite()
}

/// Whether node `i` lies within `palm_reach_mm` of the position `pf` (the far end's).
fn within_reach(g: &Grid, cfg: &FingertipConfig, pf: [f32; 3], i: usize) -> bool {
    let reach2 = if cfg.palm_reach_mm > 0.0 { cfg.palm_reach_mm * cfg.palm_reach_mm } else { f32::INFINITY };
    let p = g.node_pos[i];
    (p[0] - pf[0]).powi(2) + (p[1] - pf[1]).powi(2) + (p[2] - pf[2]).powi(2) <= reach2
}

/// The widest nodes of the windows behind an arm's far end (ties go to the last node, as
/// `Iterator::max_by` has them).
struct Windows {
    /// The palm window, `palm_back_mm` behind the far end and within `palm_reach_mm` of it.
    window: Option<usize>,
    /// The widest node of the arm.
    any: Option<usize>,
    /// Within `fist_front_mm` of the far end, and the area there (mm²).
    front: Option<usize>,
    front_area: f32,
    /// A window reaching twice as far back.
    wide: Option<usize>,
    /// Within `fist_palm_back_mm` of the far end.
    fist: Option<usize>,
    /// The window's radius profile: the widest node per `PROFILE_BIN_MM` of distance behind
    /// the far end (`palm_first`).
    profile: [Option<usize>; PROFILE_BINS],
}

/// Where the palm search of one arm stands: its far end, and the centre found so far with
/// the band of distances from the exit it was taken in.
struct PalmFound {
    far_node: Option<usize>,
    /// The far end's position.
    far_pos: [f32; 3],
    front_radius_mm: f32,
    centre: usize,
    band: (f32, f32),
}

/// The profile bin of distance `d` from the exit, for a far end at `far`.
fn profile_bin(cfg: &FingertipConfig, far: f32, d: f32) -> usize {
    (((far - d - cfg.palm_back_mm[0]) / PROFILE_BIN_MM).max(0.0) as usize).min(PROFILE_BINS - 1)
}

/// One pass over arm `arm`'s nodes for the windows behind its far end, at distance `far`
/// from the exit and at `pf`.
fn scan_windows(g: &Grid, cfg: &FingertipConfig, arm: u8, far: f32, pf: [f32; 3]) -> Windows {
    let (de, r) = (&g.node_exit_dist, &g.node_radius);
    let (lo, hi) = (far - cfg.palm_back_mm[1], far - cfg.palm_back_mm[0]);
    let (lo_wide, front) = (far - 2.0 * cfg.palm_back_mm[1], far - cfg.fist_front_mm);
    let wider = |best: Option<usize>, i: usize| best.is_none_or(|b| r[i].total_cmp(&r[b]).is_ge());
    let lo_fist = far - cfg.fist_palm_back_mm;
    let mut w = Windows { window: None, any: None, front: None, front_area: 0.0, wide: None, fist: None, profile: [None; PROFILE_BINS] };
    for i in 0..g.node_pos.len() {
        if !on_arm(g, arm, i) {
            continue;
        }
        let d = de[i];
        if wider(w.any, i) {
            w.any = Some(i);
        }
        let close = within_reach(g, cfg, pf, i);
        if close && d >= lo && d <= hi {
            if wider(w.window, i) {
                w.window = Some(i);
            }
            if cfg.palm_first > 0.0 {
                let b = profile_bin(cfg, far, d);
                if wider(w.profile[b], i) {
                    w.profile[b] = Some(i);
                }
            }
        }
        if d > front {
            let side = g.stride as f32 * g.node_pos[i][2] * g.inv_fx;
            w.front_area += side * side * if g.quincunx { 2.0 } else { 1.0 };
            if wider(w.front, i) {
                w.front = Some(i);
            }
        }
        if close && d >= lo_wide && d <= hi && wider(w.wide, i) {
            w.wide = Some(i);
        }
        if d >= lo_fist && wider(w.fist, i) {
            w.fist = Some(i);
        }
    }
    w
}

/// Two maxima of the profile with a narrower stretch between them: the palm, and further
/// back the wrist seen obliquely or the thumb's base beside it, which can measure as wide on
/// a coarse grid. The first (from the far end) is the palm when it is nearly as wide
/// (`palm_first`) and the profile dips between them (`palm_dip`).
fn first_maximum(g: &Grid, cfg: &FingertipConfig, w: &Windows, far: f32) -> Option<usize> {
    let r = &g.node_radius;
    match w.window {
        Some(c) if cfg.palm_first > 0.0 => {
            let rr = |b: usize| w.profile[b].map_or(0.0, |i| r[i]);
            let wb = profile_bin(cfg, far, g.node_exit_dist[c]);
            let first = (0..wb).find(|&b| rr(b) >= cfg.palm_first * r[c]);
            let peak = first.map(|mut b| {
                while b + 1 < wb && rr(b + 1) >= rr(b) {
                    b += 1;
                }
                b
            });
            match peak {
                Some(b) if (b + 1..wb).any(|v| rr(v) < cfg.palm_dip * rr(b)) => w.profile[b],
                _ => Some(c),
            }
        }
        c => c,
    }
}

/// The palm centre of arm `arm` by geodesic distance from its exit. The hand is the far end:
/// its furthest point is a fingertip or the knuckles, and the palm centre lies
/// `palm_back_mm` behind it.
fn palm_centre(g: &Grid, cfg: &FingertipConfig, arm: u8) -> Option<PalmFound> {
    let (de, r) = (&g.node_exit_dist, &g.node_radius);
    let mut far_node = None;
    for i in 0..g.node_pos.len() {
        if on_arm(g, arm, i) && far_node.is_none_or(|f| de[i].total_cmp(&de[f]).is_ge()) {
            far_node = Some(i);
        }
    }
    let pf = far_node.map_or([0.0; 3], |f| g.node_pos[f]);
    let far = far_node.map_or(0.0, |f| de[f].max(0.0));
    let (lo, hi) = (far - cfg.palm_back_mm[1], far - cfg.palm_back_mm[0]);
    let lo_wide = far - 2.0 * cfg.palm_back_mm[1];
    let lo_fist = far - cfg.fist_palm_back_mm;
    let w = scan_windows(g, cfg, arm, far, pf);
    let c0 = first_maximum(g, cfg, &w, far).or(w.any)?;
    let front_radius_mm = w.front.map_or(0.0, |f| r[f]);
    // A long digit held out sideways (a thumb, an index) can be the far end itself; the
    // window behind it then holds only the digit. A palm much wider than what was found,
    // somewhat further back, is the palm.
    let (mut lo, mut hi, c0) = match w.wide {
        Some(wi) if r[c0] < cfg.palm_narrow * r[wi] => (lo_wide, hi, wi),
        _ => (lo, hi, c0),
    };
    // A closed hand's far end is its knuckles, nearly as wide as the palm: the fist is
    // shorter than the window, which then reaches the forearm behind it (near the elbow,
    // wider than a small fist). The fist's palm lies close behind its knuckles. It is taken
    // there when the far end is wide and massive, the widest node near it lies within a few
    // of its radii of the far end, and the wider node found further back is a separate disc:
    // the palm under curled fingers that lean towards the sensor overlaps the fist in the
    // image, the forearm does not.
    let widest = w.wide.map_or(r[c0], |wi| r[wi].max(r[c0]));
    let apart = |a: usize, b: usize| {
        let (pa, pb) = (g.node_pos[a], g.node_pos[b]);
        (pa[0] - pb[0]).hypot(pa[1] - pb[1]) > r[a] + r[b]
    };
    let centre = match w.fist {
        Some(f)
            if cfg.fist_palm_back_mm > 0.0
                && de[c0] < lo_fist
                && front_radius_mm >= cfg.fist_palm_ratio * widest
                && far - de[f] <= cfg.fist_palm_reach * r[f]
                && w.front_area >= cfg.fist_front_area_mm2
                && apart(f, c0) =>
        {
            (lo, hi) = (lo_fist, far);
            f
        }
        _ => c0,
    };
    Some(PalmFound { far_node, far_pos: pf, front_radius_mm, centre, band: (lo, hi) })
}

/// Curled fingers can make a second maximum of the distance transform, nearly as wide as
/// the palm and further from the wrist; the choice between them would flip from frame to
/// frame. Of the nodes within `palm_tie` of the widest, take the one nearest the wrist: the
/// palm proper. (`palm_first` chooses among the maxima itself, and turns this off.)
fn palm_proper(g: &Grid, cfg: &FingertipConfig, arm: u8, found: &PalmFound) -> usize {
    let (de, c0, (lo, hi)) = (&g.node_exit_dist, found.centre, found.band);
    let rmin = if cfg.palm_first > 0.0 { f32::INFINITY } else { cfg.palm_tie * g.node_radius[c0] };
    (0..g.node_pos.len())
        .filter(|&i| on_arm(g, arm, i) && de[i] >= lo && de[i] <= hi && g.node_radius[i] >= rmin && within_reach(g, cfg, found.far_pos, i))
        .min_by(|&a, &b| de[a].total_cmp(&de[b]))
        .unwrap_or(c0)
}

/// Mark arm `arm`'s forearm for a palm at node `c`: nodes nearer the exit than the palm by
/// more than `split_factor` radii, and every node of another arm; and keep the forearm's
/// widths just below the wrist in `det.arm_widths`.
fn split_forearm(det: &mut Detector, arm: u8, c: usize, blob: &Blob, (width, height): (u32, u32)) {
    let cfg = det.config;
    let g: &mut Grid = &mut det.grid;
    let nn = g.node_pos.len();
    let limit = g.node_exit_dist[c] - cfg.split_factor * g.node_radius[c];
    // With the corridor test, the searched band below the wrist is wider by
    // `thumb_band_radii` palm radii, so that a thumb growing beside the wrist is reached.
    let band = cfg.wrist_band_mm + if cfg.corridor_factor > 0.0 { cfg.thumb_band_radii * g.node_radius[c] } else { 0.0 };
    // A thumb held out sideways grows from the base of the palm, next to the wrist, and lies
    // nearer the exit than the palm: it is not forearm. Near the wrist, forearm nodes lie in
    // a corridor along the arm; nodes further from its axis than `corridor_factor` palm radii
    // are hand. The corridor's axis runs to the forearm's centroid, summed in the same pass.
    let (mut ax, mut ay, mut an) = (0.0f32, 0.0f32, 0.0f32);
    for i in 0..nn {
        let m = on_arm(g, arm, i);
        let de = g.node_exit_dist[i];
        g.node_forearm[i] = !m || de < limit;
        g.node_excluded[i] = !m || de < limit - band;
        if m && g.node_forearm[i] {
            ax += g.node_pos[i][0];
            ay += g.node_pos[i][1];
            an += 1.0;
        }
    }
    let r = g.node_radius[c];
    let pc = g.node_pos[c];
    let (dx, dy) = (ax / an.max(1.0) - pc[0], ay / an.max(1.0) - pc[1]);
    let len = (dx * dx + dy * dy).sqrt();
    let corridor = an > 0.0 && len > 1.0 && cfg.corridor_factor > 0.0;
    let (ux, uy) = if corridor { (dx / len, dy / len) } else { (0.0, 0.0) };
    // The corridor, and the forearm's widths just below the wrist (read after the corridor
    // has moved a node to the hand), in one pass.
    det.arm_widths.clear();
    let mut off_image = 0usize;
    let at_border = touches_border(blob, width, height, g.stride);
    for i in 0..nn {
        if !(on_arm(g, arm, i) && g.node_forearm[i]) {
            continue;
        }
        let de = g.node_exit_dist[i];
        if corridor && de >= limit - band {
            let (px, py) = (g.node_pos[i][0] - pc[0], g.node_pos[i][1] - pc[1]);
            let perp = (px * uy - py * ux).abs();
            if perp > cfg.corridor_factor * r {
                g.node_forearm[i] = false;
                g.node_excluded[i] = false;
                continue;
            }
        }
        if de < limit && de >= limit - ARM_BAND_MM {
            det.arm_widths.push(g.node_radius[i]);
            off_image += (at_border && on_image_border(g, i, width, height)) as usize;
        }
    }
    // A forearm that runs off the image just below the wrist (a hand at the image's side,
    // its arm along the border) shows a slice of its width, not its width: the hand's size
    // is then the palm's. (Sized by such a slice, 8 mm in half-width, the fist tests reject
    // the fingers beside it.)
    if off_image * OFF_IMAGE_FRACTION >= det.arm_widths.len() {
        det.arm_widths.clear();
    }
}

/// One pass over the hand's arm (every node for `arm` `None`): the forearm's centroid (the
/// arm's direction in the image points to it) and the covariance of all points about the
/// palm centre (the wrist ellipse, eq. 3.7, centred on that centroid).
#[allow(clippy::type_complexity)]
fn wrist_ellipse(g: &Grid, arm: Option<u8>, centre: usize) -> (Option<[f32; 2]>, Option<([f32; 2], [[f32; 2]; 2])>) {
    let c = g.node_px[centre];
    let (mut sx, mut sy, mut sn) = (0.0f32, 0.0f32, 0.0f32);
    let (mut sxx, mut sxy, mut syy) = (0.0f32, 0.0f32, 0.0f32);
    let mut n = 0.0f32;
    for (i, p) in g.node_px.iter().enumerate() {
        if arm.is_some_and(|a| g.node_label.get(i) != Some(&a)) {
            continue;
        }
        if g.node_forearm[i] {
            sx += p[0];
            sy += p[1];
            sn += 1.0;
        }
        n += 1.0;
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let mut arm_dir = None;
    if sn > 0.0 {
        let (dx, dy) = (sx / sn - c[0], sy / sn - c[1]);
        let len = (dx * dx + dy * dy).sqrt();
        if len > 1.0 {
            arm_dir = Some([dx / len, dy / len]);
        }
    }
    let n = n.max(1.0);
    let (sxx, sxy, syy) = (sxx / n, sxy / n, syy / n);
    let det2 = sxx * syy - sxy * sxy;
    let wrist = match sn > 0.0 {
        true if det2 > 1e-6 => Some(([sx / sn, sy / sn], [[syy / det2, -sxy / det2], [-sxy / det2, sxx / det2]])),
        _ => None,
    };
    (arm_dir, wrist)
}

/// The forearm's half-width: the 80th percentile of the distance transform just below the
/// wrist (the centre line's value, not the edges'). A forearm much wider than the palm is
/// not one forearm (an arm folded against the body, two arms side by side): the palm is the
/// better measure then.
fn arm_radius(cfg: &FingertipConfig, widths: &mut [f32], arm: Option<u8>, radius_mm: f32) -> Option<f32> {
    if arm.is_none() || widths.len() < 5 {
        return None;
    }
    let k = (widths.len() * 4 / 5).min(widths.len() - 1);
    Some(*widths.select_nth_unstable_by(k, f32::total_cmp).1)
        .filter(|&a| cfg.arm_palm_max <= 0.0 || a <= cfg.arm_palm_max * radius_mm)
        .filter(|&a| a >= cfg.arm_palm_min * radius_mm)
}

/// The split of a palm the image's edge cuts (`Detector::cut_by_the_edge`): the palm found
/// is a finger's base at the edge, and the other fingers in view (a thumb) can lie nearer
/// the arm's exit than it. The nodes of arm `arm` up to `back_mm` nearer (geodesically) are
/// hand, not forearm; the forearm beyond stays forearm. Nor is there a wrist to judge them
/// by: its ellipse was measured from a palm that is not one. `back_mm` 0 changes nothing.
pub(super) fn edge_hand(g: &mut Grid, arm: Option<u8>, split: &mut Split, back_mm: f32) {
    if back_mm <= 0.0 {
        return;
    }
    let Some(&dc) = g.node_exit_dist.get(split.centre).filter(|d| d.is_finite()) else {
        return;
    };
    for i in 0..g.node_pos.len() {
        let mine = arm.is_none_or(|a| g.node_label.get(i) == Some(&a));
        if mine && g.node_exit_dist.get(i).is_some_and(|&d| d.is_finite() && d >= dc - back_mm) {
            g.node_forearm[i] = false;
            g.node_excluded[i] = false;
        }
    }
    split.wrist = None;
}

/// The split of a partial blob (`Blob::partial`, fingers reaching in from the image border,
/// their palm outside it): nothing is forearm, and the fingertip search starts where the
/// fingers enter the image, at the exit node nearest (in the image) to the exits' centroid;
/// for a finger lying along the border, at the end of its border furthest from its far end.
pub(super) fn piece(det: &mut Detector, z: DepthMm<'_>, w: usize, h: usize) -> Option<Split> {
    let g: &mut Grid = &mut det.grid;
    no_forearm(g);
    let n = det.sources.len() as f32;
    if n == 0.0 {
        return None;
    }
    let (mut cx, mut cy) = (0.0f32, 0.0f32);
    for &s in &det.sources {
        let p = g.node_px[s as usize];
        cx += p[0] / n;
        cy += p[1] / n;
    }
    let d2 = |s: u32| {
        let p = g.node_px[s as usize];
        (p[0] - cx).powi(2) + (p[1] - cy).powi(2)
    };
    let mut centre = det.sources.iter().copied().min_by(|&a, &b| d2(a).total_cmp(&d2(b)))? as usize;
    // A finger the border cuts lengthwise (lying along it, its root off the image) touches
    // the border along most of its length: no node lies as far from the border as a tip
    // must lie from the entry, and the entry's middle is nearer the tip than the finger is
    // long. It enters at the end of its border furthest (round the piece) from its far end,
    // and all of its border lies on that side of the far end. (A bent finger bulging in from
    // the border, or one whose end runs off the image again, has border on both sides.)
    let far = g.node_exit_dist.iter().enumerate().filter(|(_, d)| d.is_finite()).max_by(|a, b| a.1.total_cmp(b.1));
    if let Some((far, &far_mm)) = far {
        if far_mm < det.config.piece_tip_mm {
            det.geo.from_sources(g, &[far as u32], &[0]);
            let dist = &det.geo.dist;
            let end = det.sources.iter().copied().filter(|&s| dist[s as usize].is_finite());
            if let Some(root) = end.max_by(|&a, &b| dist[a as usize].total_cmp(&dist[b as usize])) {
                let (pf, pr) = (g.node_px[far], g.node_px[root as usize]);
                let root_side = |p: [f32; 2]| (p[0] - pf[0]) * (pr[0] - pf[0]) + (p[1] - pf[1]) * (pr[1] - pf[1]) >= 0.0;
                let one_side = det.sources.iter().all(|&s| {
                    let p = g.node_px[s as usize];
                    root_side(p) && root_side(along_border(z, w, h, p, g.node_pos[s as usize][2], pf))
                });
                if one_side {
                    centre = root as usize;
                }
            }
        }
    }
    let radius_mm = g.node_radius.iter().copied().fold(0.0f32, f32::max);
    Some(Split { centre, radius_mm, arm_dir: None, wrist: None, arm_radius_mm: None, far_node: None, front_radius_mm: 0.0, partial: true })
}

/// How far the surface at border pixel `p` (a node's pixel on the image's outermost lattice
/// row or column, reading `zp` mm) runs along the image's edge towards `toward`, at full
/// resolution: the last pixel of the edge's outermost line, from `p`'s place on it, reached
/// by steps of depth-continuous readings (a dropped reading or two is stepped over). A
/// finger whose end runs off the image again meets the edge in a strip narrower than the
/// lattice.
fn along_border(z: DepthMm<'_>, w: usize, h: usize, p: [f32; 2], zp: f32, toward: [f32; 2]) -> [f32; 2] {
    const STEP_MM: f32 = 15.0;
    const GAP_PX: usize = 2;
    let (x, y) = (p[0].round().max(0.0) as usize, p[1].round().max(0.0) as usize);
    // The edge `p` lies within a lattice step (at most 4 px) of: its line's fixed
    // coordinate, `p`'s place along it, and whether it is a vertical edge.
    let m = 4;
    let (fixed, t0, vertical) = if x + m >= w {
        (w - 1, y, true)
    } else if x < m {
        (0, y, true)
    } else if y + m >= h {
        (h - 1, x, false)
    } else if y < m {
        (0, x, false)
    } else {
        return p;
    };
    let len = if vertical { h } else { w };
    let target = if vertical { toward[1] } else { toward[0] };
    let dir: isize = if target >= t0 as f32 { 1 } else { -1 };
    let at = |t: usize| if vertical { z.at(t * w + fixed) } else { z.at(fixed * w + t) };
    let mut last = t0;
    let mut zl = zp;
    let mut t = t0 as isize;
    let mut gap = 0;
    loop {
        t += dir;
        if t < 0 || t as usize >= len {
            break;
        }
        let zt = at(t as usize);
        if zt > 0.0 && (zt - zl).abs() <= STEP_MM * (gap + 1) as f32 {
            (last, zl, gap) = (t as usize, zt, 0);
        } else {
            gap += 1;
            if gap > GAP_PX {
                break;
            }
        }
    }
    if vertical {
        [fixed as f32, last as f32]
    } else {
        [last as f32, fixed as f32]
    }
}

/// The palm centre reported for the hand: the mean of the nodes around the split's centre
/// node (within `reach_radii` of its radius, 3D) that are nearly as wide (within one grid
/// step), each weighted by how far it stands above that floor. The maximum of the distance
/// transform is a plateau on a grid: its argmax hops between nodes from frame to frame, the
/// plateau's weighted middle does not.
pub(super) fn palm_point(g: &Grid, arm: Option<u8>, split: &Split, reach_radii: f32) -> ([f32; 3], [f32; 2]) {
    let c = split.centre;
    let (pc, uc) = (g.node_pos[c], g.node_px[c]);
    if split.partial || reach_radii <= 0.0 {
        return (pc, uc);
    }
    let r = g.node_radius[c];
    let rmin = r - g.stride as f32 * pc[2] * g.inv_fx;
    let reach2 = (reach_radii * r).powi(2);
    let (mut sp, mut su, mut n) = ([0.0f32; 3], [0.0f32; 2], 0.0f32);
    for i in 0..g.node_pos.len() {
        if g.node_forearm[i] || g.node_radius[i] < rmin || arm.is_some_and(|a| g.node_label.get(i) != Some(&a)) {
            continue;
        }
        let p = g.node_pos[i];
        if (p[0] - pc[0]).powi(2) + (p[1] - pc[1]).powi(2) + (p[2] - pc[2]).powi(2) > reach2 {
            continue;
        }
        // Weighted by how far above the plateau's floor the node stands.
        let wt = g.node_radius[i] - rmin + 1e-3;
        for k in 0..3 {
            sp[k] += wt * p[k];
        }
        su[0] += wt * g.node_px[i][0];
        su[1] += wt * g.node_px[i][1];
        n += wt;
    }
    if n == 0.0 {
        return (pc, uc);
    }
    ([sp[0] / n, sp[1] / n, sp[2] / n], [su[0] / n, su[1] / n])
}

/// Mark no node forearm, and none excluded from the fingertip search.
fn no_forearm(g: &mut Grid) {
    let nn = g.node_pos.len();
    g.node_forearm.clear();
    g.node_forearm.resize(nn, false);
    g.node_excluded.clear();
    g.node_excluded.resize(nn, false);
}
