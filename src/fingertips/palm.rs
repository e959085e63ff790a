//! The working grid, the palm centre and the hand/forearm split.

use super::{Detector, Grid};
use crate::depth::Intrinsics;
use crate::segment::Blob;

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
}

/// Build the grid for `blob`, find the palm and mark the forearm nodes.
#[allow(clippy::too_many_arguments)]
pub(super) fn build(
    det: &mut Detector,
    width: u32,
    height: u32,
    z: &[f32],
    k: &Intrinsics,
    blob: &Blob,
    pixels: &[u32],
    exits: &[u32],
) -> Option<Split> {
    let w = width as usize;
    let zmid = 0.5 * (blob.z_min_mm + blob.z_max_mm);
    let fx = k.fx as f32;
    let pitch = zmid / fx;
    let stride = ((det.config.grid_pitch_mm / pitch.max(1e-3)).round() as u32).clamp(1, 8);
    let (u0, u1, v0, v1) = blob.bbox;
    let g: &mut Grid = &mut det.grid;
    g.stride = stride;
    g.u0 = u0;
    g.v0 = v0;
    g.gw = ((u1.saturating_sub(u0)).div_ceil(stride)) as usize;
    g.gh = ((v1.saturating_sub(v0)).div_ceil(stride)) as usize;
    let cells = g.gw * g.gh;
    if cells == 0 || cells > 4_000_000 {
        return None;
    }
    g.cell_node.clear();
    g.cell_node.resize(cells, -1);
    g.node_cell.clear();
    g.node_pixel.clear();
    g.node_pos.clear();
    g.node_px.clear();
    for gy in 0..g.gh {
        for gx in 0..g.gw {
            let (u, v) = (u0 + gx as u32 * stride, v0 + gy as u32 * stride);
            // The cell's anchor pixel, or else the first blob pixel along its diagonal.
            let mut found = None;
            for d in 0..stride {
                let (uu, vv) = (u + d, v + d);
                if uu < u1 && vv < v1 {
                    let p = vv as usize * w + uu as usize;
                    if det.stamp.get(p).is_some_and(|&s| s == det.current) {
                        found = Some((p, uu, vv));
                        break;
                    }
                }
            }
            if let Some((p, uu, vv)) = found {
                let zp = z[p];
                g.cell_node[gy * g.gw + gx] = g.node_pos.len() as i32;
                g.node_cell.push((gy * g.gw + gx) as u32);
                g.node_pixel.push(p as u32);
                g.node_pos.push(k.camera_from_image(uu as f32, vv as f32, zp));
                g.node_px.push([uu as f32, vv as f32]);
            }
        }
    }
    let nn = g.node_pos.len();
    if nn < 4 {
        return None;
    }
    // Chamfer (3-4) distance transform on the grid, the outside of the blob as boundary.
    let dt = &mut det.dt;
    dt.clear();
    dt.resize(cells, 0.0);
    let (gw, gh) = (g.gw, g.gh);
    for i in 0..cells {
        dt[i] = if g.cell_node[i] >= 0 { f32::INFINITY } else { 0.0 };
    }
    let at = |dt: &Vec<f32>, x: isize, y: isize| -> f32 {
        if x < 0 || y < 0 || x as usize >= gw || y as usize >= gh {
            0.0
        } else {
            dt[y as usize * gw + x as usize]
        }
    };
    for y in 0..gh as isize {
        for x in 0..gw as isize {
            let i = y as usize * gw + x as usize;
            if dt[i] > 0.0 {
                let m =
                    (at(dt, x - 1, y) + 3.0).min(at(dt, x, y - 1) + 3.0).min(at(dt, x - 1, y - 1) + 4.0).min(at(dt, x + 1, y - 1) + 4.0);
                dt[i] = dt[i].min(m);
            }
        }
    }
    for y in (0..gh as isize).rev() {
        for x in (0..gw as isize).rev() {
            let i = y as usize * gw + x as usize;
            if dt[i] > 0.0 {
                let m =
                    (at(dt, x + 1, y) + 3.0).min(at(dt, x, y + 1) + 3.0).min(at(dt, x + 1, y + 1) + 4.0).min(at(dt, x - 1, y + 1) + 4.0);
                dt[i] = dt[i].min(m);
            }
        }
    }
    g.node_radius.clear();
    for i in 0..nn {
        let cells_dist = dt[g.node_cell[i] as usize] / 3.0;
        g.node_radius.push(cells_dist * stride as f32 * g.node_pos[i][2] / fx);
    }

    // Baseline split (eq. 3.2): the nearer three quarters of the depth range are hand.
    let wdepth = blob.z_max_mm - 0.25 * (blob.z_max_mm - blob.z_min_mm);
    let argmax = |g: &Grid, keep: &dyn Fn(usize) -> bool| -> Option<usize> {
        (0..g.node_pos.len()).filter(|&i| keep(i)).max_by(|&a, &b| g.node_radius[a].total_cmp(&g.node_radius[b]))
    };
    let mut centre = argmax(g, &|i| g.node_pos[i][2] < wdepth).or_else(|| argmax(g, &|_| true))?;

    // Where the arm leaves the blob: behind the cut plane, else the image border, else the
    // deepest quarter.
    let mean_px = |it: &mut dyn Iterator<Item = [f32; 2]>| -> Option<[f32; 2]> {
        let (mut s, mut n) = ([0.0f32; 2], 0.0f32);
        for p in it {
            s[0] += p[0];
            s[1] += p[1];
            n += 1.0;
        }
        (n > 0.0).then(|| [s[0] / n, s[1] / n])
    };
    let px_of = |p: u32| [(p as usize % w) as f32, (p as usize / w) as f32];
    let hgt = height as usize;
    let exit = mean_px(&mut exits.iter().map(|&p| px_of(p)))
        .or_else(|| {
            mean_px(
                &mut pixels
                    .iter()
                    .filter(|&&p| {
                        let (x, y) = (p as usize % w, p as usize / w);
                        x == 0 || y == 0 || x + 1 == w || y + 1 == hgt
                    })
                    .map(|&p| px_of(p)),
            )
        })
        .or_else(|| mean_px(&mut (0..nn).filter(|&i| g.node_pos[i][2] >= wdepth).map(|i| g.node_px[i])));

    g.node_forearm.clear();
    g.node_forearm.resize(nn, false);
    let mut arm_dir = None;
    for _ in 0..2 {
        let c = g.node_px[centre];
        let r_px = g.node_radius[centre] * fx / g.node_pos[centre][2].max(1.0);
        let Some(e) = exit else { break };
        let (dx, dy) = (e[0] - c[0], e[1] - c[1]);
        let len = (dx * dx + dy * dy).sqrt();
        if len < 0.8 * r_px || len < 1.0 {
            arm_dir = None;
            g.node_forearm.iter_mut().for_each(|f| *f = false);
            break;
        }
        let d = [dx / len, dy / len];
        arm_dir = Some(d);
        let limit = det.config.split_factor * r_px;
        for i in 0..nn {
            let p = g.node_px[i];
            g.node_forearm[i] = (p[0] - c[0]) * d[0] + (p[1] - c[1]) * d[1] > limit;
        }
        let fore = &g.node_forearm;
        match argmax(g, &|i| !fore[i]) {
            Some(nc) if nc != centre => centre = nc,
            _ => break,
        }
    }
    let radius_mm = g.node_radius[centre];

    // Wrist ellipse: covariance of all points about the palm centre (eq. 3.7), centred on
    // the forearm's centroid.
    let c = g.node_px[centre];
    let (mut sxx, mut sxy, mut syy) = (0.0f32, 0.0f32, 0.0f32);
    for p in &g.node_px {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let n = nn as f32;
    let (sxx, sxy, syy) = (sxx / n, sxy / n, syy / n);
    let det2 = sxx * syy - sxy * sxy;
    let wrist_c = mean_px(&mut (0..nn).filter(|&i| g.node_forearm[i]).map(|i| g.node_px[i]));
    let wrist = match wrist_c {
        Some(wc) if det2 > 1e-6 => Some((wc, [[syy / det2, -sxy / det2], [-sxy / det2, sxx / det2]])),
        _ => None,
    };
    Some(Split { centre, radius_mm, arm_dir, wrist })
}
