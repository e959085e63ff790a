//! Segmentation: `DepthFrame` (raw units, image space) → hand candidates (`Blob`s: pixel
//! lists with their area, depth range and where the arm leaves them).
//!
//! The thesis (§3.2) placed a backplane at the depth of the user's face, found by a colour
//! face detector. With depth only, we find the user's body instead: the nearest depth at
//! which a large physical area (pixels weighted by (z/f)², so the area is in mm² whatever
//! the distance) gathers within a 100 mm slab. Candidates are depth-continuous 8-connected
//! components in front of the body, each with its own cut: `arm_depth_mm` behind its
//! nearest point, but never further than `body_margin_mm` in front of the body for a hand
//! held well in front of it (the forearm behind is not needed) and never nearer than
//! `near_body_margin_mm` for a hand held near it (a seated user's hand beside the torso,
//! which one cut would run through). The components are flooded at the near cut first: one
//! whose nearest point lies `arm_depth_mm` in front of it keeps that cut. The rest of the
//! scene is flooded at the far cut, and those of its components whose own cut is nearer
//! are flooded again from their own points (`Segmenter::flood_cuts`). A component followed to
//! the far cut is dropped when the cut runs along most of its boundary (a bump of the body:
//! a face, a shoulder), when it comes nowhere `near_body_reach_mm` in front of the body, or
//! when it touches a hand in front (a piece of that hand's arm). Components too small (or
//! too large) for a hand once their size is normalised by depth are rejected. A fixed
//! interaction volume from configuration replaces the body search when set.
//!
//! Components are found on a lattice of every third pixel in each direction
//! (`lattice_px`; the fingertip stage samples hands on a grid at least as coarse, and refines
//! tips at full resolution), so blobs list the lattice pixels; areas count each as 3x3
//! pixels (`lattice_px` squared).
//!
//! Cost: one copy of the lattice rows (in mm), a histogram over every second lattice point
//! each way, and one flood fill over the candidate lattice points in front of the near cut;
//! points behind it, and components near the body, are flooded once or twice more.
//! Scratch: `Segmenter` (depth in mm, label image, flood-fill stack, pixel lists);
//! allocates nothing after the first frames.

use serde::{Deserialize, Serialize};

use crate::config::{non_negative, ConfigError};
use crate::depth::{DepthFrame, Intrinsics};

/// How the working volume is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SegmentMode {
    /// Find the user's body and take what is in front of it.
    #[default]
    Auto,
    /// A fixed interaction volume: depths in `[volume_near_mm, volume_far_mm)`.
    Volume,
}

/// Segmentation settings (the `[segment]` table of the configuration file).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SegmentConfig {
    pub mode: SegmentMode,
    /// With `mode = "volume"`: the interaction volume's near and far depth (mm).
    pub volume_near_mm: f32,
    pub volume_far_mm: f32,
    /// A hand held well in front of the body is cut off this much in front of the body's
    /// front surface (mm).
    pub body_margin_mm: f32,
    /// A hand held near the body (a seated user, a hand beside the torso) is followed up to
    /// this much in front of the body's front surface (mm): the margin only needs to clear
    /// the body's own relief. Equal to `body_margin_mm`, every hand has that one cut.
    pub near_body_margin_mm: f32,
    /// Each candidate's cut lies this far behind its nearest point (mm), between the two
    /// margins: a hand and the forearm the hand-forearm split needs lie within it.
    pub arm_depth_mm: f32,
    /// A candidate near the body reaches at least this far in front of the body's front
    /// surface somewhere (mm): the relief of clothes and shoulders does not.
    pub near_body_reach_mm: f32,
    /// A candidate near the body whose cut runs along more than this fraction of its
    /// boundary is a bump of the body (a face, a shoulder), not a hand.
    pub max_exit_fraction: f32,
    /// Physical area that marks a body within a 100 mm slab (mm²).
    pub body_area_mm2: f32,
    /// Without a body in view, hands are taken within this depth of the nearest surface.
    pub no_body_reach_mm: f32,
    /// A body seen within this many frames is kept when it is hidden (a hand pushed towards
    /// the camera covers most of the torso).
    pub body_memory_frames: u32,
    /// A component smaller than this (mm², depth-normalised) is not a hand.
    pub min_hand_area_mm2: f32,
    /// A component larger than this is not a hand (a body or a wall that came too near).
    pub max_hand_area_mm2: f32,
    /// Neighbouring pixels belong to one component when their depths differ by less than
    /// this plus 3% of the depth (mm).
    pub continuity_mm: f32,
    /// At most this many hands per frame, the largest first.
    pub max_hands: usize,
    /// Spacing of the segmentation lattice (pixels, 1-4): candidates are found on every
    /// `lattice_px`-th pixel in each direction, and the fingertip grid's spacing is a multiple
    /// of it. 3 is the default; 2 does about twice the work per frame and resolves narrow
    /// gaps between fingers better (see docs/configuration.md).
    pub lattice_px: usize,
    /// Where `lattice_px` pixels span more than this at the furthest hand of the last frame
    /// (mm; a hand far from the sensor: 8.7 mm at 70 cm from the 320x240 time-of-flight
    /// camera), the next frames use a lattice of [`FINE_LATTICE`] pixels, until the coarse
    /// one spans under 90% of this again. Fingers there are only two or three coarse
    /// points wide, and merge. 0 keeps `lattice_px` always.
    pub fine_lattice_mm: f32,
    /// A component smaller than a hand but at least this large (mm²) joins the hand it
    /// touches across a depth step of at most `attach_mm` (a finger behind its neighbour).
    pub attach_min_area_mm2: f32,
    pub attach_mm: f32,
    /// A hand that reaches neither the cut nor the border joins a piece that does (its own
    /// forearm, seen behind it) across a depth step of at most this (mm): a hand pushed near
    /// the sensor meets its forearm across a steep step.
    pub floating_attach_mm: f32,
    /// A component smaller than a hand but at least this large (mm²) that reaches neither
    /// the cut nor another hand, but the image border, is part of a hand whose palm lies
    /// outside the image (fingers reaching in from the edge): a partial blob
    /// (`Blob::partial`), whose fingertips are found but not its palm. 0 turns this off.
    pub border_piece_min_area_mm2: f32,
}

impl Default for SegmentConfig {
    fn default() -> Self {
        SegmentConfig {
            mode: SegmentMode::Auto,
            volume_near_mm: 200.0,
            volume_far_mm: 800.0,
            body_margin_mm: 100.0,
            near_body_margin_mm: 40.0,
            arm_depth_mm: 200.0,
            near_body_reach_mm: 80.0,
            max_exit_fraction: 0.5,
            body_area_mm2: 45_000.0,
            no_body_reach_mm: 350.0,
            body_memory_frames: 90,
            min_hand_area_mm2: 2_500.0,
            max_hand_area_mm2: 90_000.0,
            continuity_mm: 20.0,
            max_hands: 4,
            lattice_px: LATTICE,
            fine_lattice_mm: 7.5,
            attach_min_area_mm2: 300.0,
            attach_mm: 80.0,
            floating_attach_mm: 300.0,
            border_piece_min_area_mm2: 700.0,
        }
    }
}

impl SegmentConfig {
    /// Check every value; the error names the first bad key and its value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let (near_mm, far_mm) = (self.volume_near_mm, self.volume_far_mm);
        if !(near_mm.is_finite() && far_mm.is_finite() && near_mm >= 0.0 && far_mm > near_mm) {
            return Err(ConfigError::invalid(
                "segment.volume_near_mm..volume_far_mm",
                format!("{near_mm}..{far_mm}"),
                "needs 0 <= near < far",
            ));
        }
        if self.near_body_margin_mm > self.body_margin_mm {
            let reason = format!("must not exceed body_margin_mm ({})", self.body_margin_mm);
            return Err(ConfigError::invalid("segment.near_body_margin_mm", self.near_body_margin_mm, reason));
        }
        non_negative(&[
            ("segment.body_margin_mm", self.body_margin_mm),
            ("segment.near_body_margin_mm", self.near_body_margin_mm),
            ("segment.arm_depth_mm", self.arm_depth_mm),
            ("segment.near_body_reach_mm", self.near_body_reach_mm),
            ("segment.max_exit_fraction", self.max_exit_fraction),
            ("segment.body_area_mm2", self.body_area_mm2),
            ("segment.no_body_reach_mm", self.no_body_reach_mm),
            ("segment.min_hand_area_mm2", self.min_hand_area_mm2),
            ("segment.max_hand_area_mm2", self.max_hand_area_mm2),
            ("segment.continuity_mm", self.continuity_mm),
            ("segment.border_piece_min_area_mm2", self.border_piece_min_area_mm2),
            ("segment.fine_lattice_mm", self.fine_lattice_mm),
        ])?;
        if !(1..=4).contains(&self.lattice_px) {
            return Err(ConfigError::invalid("segment.lattice_px", self.lattice_px, "must be 1..=4"));
        }
        if self.max_hands == 0 || self.max_hands > 16 {
            return Err(ConfigError::invalid("segment.max_hands", self.max_hands, "must be 1..=16"));
        }
        Ok(())
    }
}

/// One hand candidate. Its pixels are `Segmentation::pixels[range]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Blob {
    pub range: (u32, u32),
    /// Exit pixels (where the arm continues behind the cut plane) are
    /// `Segmentation::exits[exit_range]`.
    pub exit_range: (u32, u32),
    /// Bounding box: [u0, u1) × [v0, v1).
    pub bbox: (u32, u32, u32, u32),
    pub area_mm2: f32,
    pub z_min_mm: f32,
    pub z_max_mm: f32,
    /// This blob's cut: its pixels are nearer, its exits lead to pixels beyond (mm).
    pub cut_mm: f32,
    /// The blob lies near the body, so it was followed up to the far cut
    /// (`near_body_margin_mm`): the hand itself may reach that cut, and its boundary there
    /// is no sign of an arm's end.
    pub near_body: bool,
    /// Lattice points on the blob's boundary (with a neighbour outside it).
    pub boundary: u32,
    /// Part of a hand whose palm lies outside the image: fingers reaching in from the
    /// border, too small for a hand and meeting neither the cut nor another hand.
    pub partial: bool,
}

impl Blob {
    pub fn len(&self) -> usize {
        (self.range.1 - self.range.0) as usize
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What segmentation found in one frame.
#[derive(Debug, Clone, Default)]
pub struct Segmentation {
    pub width: u32,
    pub height: u32,
    /// Depth of the body's front surface, when one was found (mm).
    pub body_mm: Option<f32>,
    /// Candidates are nearer than this (mm); each blob's own cut (`Blob::cut_mm`) may be
    /// nearer still.
    pub cut_mm: f32,
    pub blobs: Vec<Blob>,
    /// The lattice spacing the blobs' pixels lie on (`SegmentConfig::lattice_px`, or
    /// `FINE_LATTICE` after a frame with a far hand, `SegmentConfig::fine_lattice_mm`; 0, in
    /// a segmentation made by hand, stands for the default `LATTICE`).
    pub lattice: u32,
    /// Pixel indices of all kept blobs.
    pub pixels: Vec<u32>,
    pub exits: Vec<u32>,
}

/// Default spacing of the segmentation lattice (pixels).
pub const LATTICE: usize = 3;
/// The lattice far hands are segmented on (`SegmentConfig::fine_lattice_mm`; pixels).
pub const FINE_LATTICE: usize = 2;
/// At most this many connected components per frame are examined.
pub const MAX_COMPONENTS: usize = 4096;
const HIST_BIN_MM: f32 = 20.0;
const HIST_BINS: usize = 400; // 0..8 m
const SLAB_BINS: usize = 5; // 100 mm
/// The area nearer than the front of the scene may hold (mm²): a fingertip's worth.
const FRONT_AREA_MM2: f32 = 2000.0;
/// The body's depth follows each frame's by this fraction (exponential smoothing)...
const BODY_SMOOTHING: f32 = 0.3;
/// ...unless the two lie this far apart (mm): then the body seen is taken as it is.
const BODY_JUMP_MM: f32 = 150.0;
/// Neighbouring lattice points are depth-continuous within `continuity_mm` plus this
/// fraction of their depth (a surface seen obliquely steps further at a distance).
const CONTINUITY_PER_MM: f32 = 0.03;

/// Segmentation stage with its scratch memory.
pub struct Segmenter {
    pub config: SegmentConfig,
    /// Depth at the lattice points (mm), padded by one point of 0 (no reading) on every
    /// side, so the flood fill needs no bounds tests.
    lz: Vec<f32>,
    /// The padded lattice width and the lattice height `lz` was laid out for.
    lz_dims: (usize, usize),
    /// Component label per lattice point (0 none), padded like `lz`.
    label: Vec<u16>,
    /// Flood-fill stack: padded lattice index and lattice coordinates.
    stack: Vec<(u32, u32, u32)>,
    hist: Vec<f32>,
    comp_pixels: Vec<u32>,
    comp_exits: Vec<u32>,
    comps: Vec<Blob>,
    join: Vec<u32>,
    order: Vec<u32>,
    /// The far cut's pass (`flood_cuts`): its components and lists, and whether each
    /// touches a final near-cut component; whether each near-cut component is final.
    comps2: Vec<Blob>,
    pixels2: Vec<u32>,
    exits2: Vec<u32>,
    touched: Vec<bool>,
    front: Vec<bool>,
    /// The components being assembled, and their lists.
    comps3: Vec<Blob>,
    pixels3: Vec<u32>,
    exits3: Vec<u32>,
    smoothed_body: Option<f32>,
    body_unseen: u32,
    /// The lattice this frame is segmented on (`SegmentConfig::fine_lattice_mm`; 0 before
    /// the first frame).
    lattice: usize,
}

impl Segmenter {
    pub fn new(config: SegmentConfig) -> Self {
        Segmenter {
            config,
            lz: Vec::new(),
            lz_dims: (0, 0),
            label: Vec::new(),
            stack: Vec::new(),
            hist: vec![0.0; HIST_BINS],
            comp_pixels: Vec::new(),
            comp_exits: Vec::new(),
            comps: Vec::new(),
            join: Vec::new(),
            order: Vec::new(),
            comps2: Vec::new(),
            pixels2: Vec::new(),
            exits2: Vec::new(),
            touched: Vec::new(),
            front: Vec::new(),
            comps3: Vec::new(),
            pixels3: Vec::new(),
            exits3: Vec::new(),
            smoothed_body: None,
            body_unseen: 0,
            lattice: 0,
        }
    }

    /// Forget temporal state (a new sequence).
    pub fn reset(&mut self) {
        self.smoothed_body = None;
        self.body_unseen = 0;
        self.lattice = 0;
    }

    /// The finest lattice this segmenter may use (pixels): buffers are sized for it.
    fn finest(&self) -> usize {
        if self.config.fine_lattice_mm > 0.0 {
            self.config.lattice_px.min(FINE_LATTICE)
        } else {
            self.config.lattice_px
        }
    }

    /// The next frame's lattice, from this one's hands: the fine lattice while the coarse
    /// one spans more than `fine_lattice_mm` at the furthest hand's nearest point, the
    /// coarse one again once it spans under 90% of that. No hands: no change.
    fn choose_lattice(&mut self, out: &Segmentation, k: &Intrinsics) {
        let (coarse, fine) = (self.config.lattice_px, self.finest());
        let Some(z) = out.blobs.iter().map(|b| b.z_min_mm).filter(|z| z.is_finite()).reduce(f32::max) else { return };
        let span = coarse as f32 * z / k.fx as f32;
        let limit = self.config.fine_lattice_mm;
        if fine < coarse && span > limit {
            self.lattice = fine;
        } else if span <= 0.9 * limit || fine == coarse {
            self.lattice = coarse;
        }
    }

    /// Segment `frame` into `out`.
    pub fn run(&mut self, frame: &DepthFrame, k: &Intrinsics, out: &mut Segmentation) {
        if !(self.lattice == self.config.lattice_px || self.lattice == self.finest()) {
            self.lattice = self.config.lattice_px;
        }
        // One copy of the segmenter per lattice spacing, so its index arithmetic stays constant.
        match self.lattice {
            1 => self.run_on::<1>(frame, k, out),
            3 => self.run_on::<3>(frame, k, out),
            4 => self.run_on::<4>(frame, k, out),
            _ => self.run_on::<2>(frame, k, out),
        }
        self.choose_lattice(out, k);
    }

    fn run_on<const LATTICE: usize>(&mut self, frame: &DepthFrame, k: &Intrinsics, out: &mut Segmentation) {
        out.lattice = LATTICE as u32;
        let (w, h) = (frame.width as usize, frame.height as usize);
        let n = w * h;
        out.width = frame.width;
        out.height = frame.height;
        out.blobs.clear();
        out.pixels.clear();
        out.exits.clear();
        out.body_mm = None;
        let depth = frame.depth_mm();
        let (raw, scale) = (depth.raw(), depth.scale());
        // A frame whose buffer does not match its size has no pixels the detector could read.
        if n == 0 || raw.len() != n || !k.is_valid() {
            out.cut_mm = 0.0;
            return;
        }
        let inv_ff = (1.0 / (k.fx * k.fy)) as f32;
        let (lw, lh, pw, most) = self.copy_lattice::<LATTICE>(raw, scale, w, h);
        let (near, cut) = match self.config.mode {
            SegmentMode::Volume => (self.config.volume_near_mm, self.config.volume_far_mm),
            SegmentMode::Auto => self.body_cut::<LATTICE>((lw, lh, pw), inv_ff, out),
        };
        // A hand well in front of the body is cut `body_margin_mm` in front of it; one near
        // the body is followed up to `near_body_margin_mm` (the first pass's cut).
        let cut_near = match (self.config.mode, out.body_mm) {
            (SegmentMode::Auto, Some(b)) => (b - self.config.body_margin_mm).min(cut),
            _ => cut,
        };
        out.cut_mm = cut;
        self.reserve(most, out);
        let cell_area = inv_ff * (LATTICE * LATTICE) as f32;
        // Each component's own cut: `arm_depth_mm` behind its nearest point, between the two
        // margins. A component too large for a hand at the far cut (a hand joined to the
        // body's relief) takes the near one.
        if cut_near < cut {
            self.flood_cuts::<LATTICE>(w, h, near, cut_near, cut, cell_area);
            // A bump of the body's relief that reaches the far cut (a face, a shoulder) meets
            // the cut nearly all around; a hand meets it only where its forearm leaves.
            let bump = self.config.max_exit_fraction;
            let reach = out.body_mm.map_or(cut_near, |b| b - self.config.near_body_reach_mm);
            for c in self.comps.iter_mut() {
                c.near_body = c.cut_mm >= cut;
                let exits = (c.exit_range.1 - c.exit_range.0) as f32;
                if c.near_body && (exits > bump * c.boundary as f32 || c.z_min_mm >= reach) {
                    c.area_mm2 = 0.0; // too small for a hand or a piece of one
                }
            }
        } else {
            self.flood::<LATTICE>(w, h, near, cut, cell_area);
        }
        // A finger seen behind its neighbour (a yawed hand) meets the hand only across a
        // depth step larger than the continuity tolerance, and forms a component of its own.
        // Such a component (larger than flying-pixel debris) joins the hand blob it touches
        // where the step is below `attach_mm`. So does a hand that never reaches the cut (no
        // exits) but touches a component that does: a hand pushed close to the sensor, its
        // forearm pointing at it, meets its own forearm only across a steep depth step.
        let (min_a, max_a) = (self.config.min_hand_area_mm2, self.config.max_hand_area_mm2);
        if cut_near < cut {
            self.drop_arm_pieces::<LATTICE>(w, pw, (min_a, max_a));
        }
        self.find_joins::<LATTICE>(w, pw, cut_near, (min_a, max_a));
        self.merge_joins();
        self.emit(w, h, (min_a, max_a), out);
    }

    /// The lattice, (lw x lh) points every `LATTICE` pixels, copied once into a padded image
    /// in mm; the histogram and the flood fills read only that copy, so the frame itself is
    /// read once (and only its lattice rows). Returns `(lw, lh, pw, most)`: the lattice's
    /// size, its padded width, and the padded size of the finest lattice, which every buffer
    /// is reserved for.
    fn copy_lattice<const LATTICE: usize>(&mut self, raw: &[u16], scale: f32, w: usize, h: usize) -> (usize, usize, usize, usize) {
        let (lw, lh) = (w.div_ceil(LATTICE), h.div_ceil(LATTICE));
        let pw = lw + 2;
        // Every buffer is sized for the finest lattice this segmenter may switch to, so a
        // switch allocates nothing either.
        let fine = self.finest();
        let most = (w.div_ceil(fine) + 2) * (h.div_ceil(fine) + 2);
        // Every interior point is written below; the padding is never written, so it stays 0
        // from the first frame of this size (and lattice).
        if self.lz_dims != (pw, lh) {
            self.lz.clear();
            self.lz.reserve(most);
            self.lz.resize(pw * (lh + 2), 0.0);
            self.lz_dims = (pw, lh);
        }
        for ly in 0..lh {
            let src = &raw[ly * LATTICE * w..ly * LATTICE * w + w];
            let dst = &mut self.lz[(ly + 1) * pw + 1..(ly + 1) * pw + 1 + lw];
            // Indexed, not `step_by`: the compiler keeps the stride constant this way.
            for (lx, d) in dst.iter_mut().enumerate() {
                *d = src[lx * LATTICE] as f32 * scale;
            }
        }
        (lw, lh, pw, most)
    }

    /// The body's depth from the lattice's depth-area histogram, smoothed over frames, and
    /// the cut in front of it: `(near, cut)`.
    fn body_cut<const LATTICE: usize>(&mut self, (lw, lh, pw): (usize, usize, usize), inv_ff: f32, out: &mut Segmentation) -> (f32, f32) {
        self.hist.iter_mut().for_each(|b| *b = 0.0);
        let mut zmin = f32::INFINITY;
        // Every second lattice point each way (every 6th pixel on the default lattice):
        // the body's slab is a large-area statistic.
        let hist_step = 2 * LATTICE;
        let weight = inv_ff * (hist_step * hist_step) as f32;
        let inv_bin = 1.0 / HIST_BIN_MM;
        for ly in (0..lh).step_by(2) {
            let row = (ly + 1) * pw + 1;
            for &z in self.lz[row..row + lw].iter().step_by(2) {
                if z > 0.0 {
                    let b = ((z * inv_bin) as usize).min(HIST_BINS - 1);
                    self.hist[b] += z * z * weight;
                    zmin = zmin.min(z);
                }
            }
        }
        // The nearest depth with some substance, so a stray near reading does not count
        // as the front of the scene.
        let mut acc = 0.0;
        let front = self.hist.iter().position(|&a| {
            acc += a;
            acc >= FRONT_AREA_MM2
        });
        let front = front.map_or(zmin, |b| b as f32 * HIST_BIN_MM);
        let seen = self.find_body(front);
        // A user does not vanish: when a hand near the camera hides most of the torso,
        // the body seen within the last `body_memory_frames` stands in.
        let body = match (seen, self.smoothed_body) {
            (Some(b), Some(s)) if (b - s).abs() < BODY_JUMP_MM => Some(s + BODY_SMOOTHING * (b - s)),
            (Some(b), _) => Some(b),
            (None, Some(s)) if self.body_unseen < self.config.body_memory_frames => Some(s),
            (None, _) => None,
        };
        self.body_unseen = if seen.is_some() { 0 } else { self.body_unseen.saturating_add(1) };
        self.smoothed_body = body;
        out.body_mm = body;
        match body {
            Some(b) => (0.0, b - self.config.near_body_margin_mm.min(self.config.body_margin_mm)),
            None if zmin.is_finite() => (0.0, zmin + self.config.no_body_reach_mm),
            None => (0.0, 0.0),
        }
    }

    /// Reserve every buffer to the lattice's size (components to `MAX_COMPONENTS`) once, so
    /// no frame ever grows them.
    fn reserve(&mut self, most: usize, out: &mut Segmentation) {
        for v in [&mut self.comp_pixels, &mut self.comp_exits] {
            v.reserve(most);
        }
        self.stack.reserve(most);
        self.comps.reserve(MAX_COMPONENTS);
        self.join.reserve(MAX_COMPONENTS);
        self.order.reserve(MAX_COMPONENTS);
        for v in [&mut self.comps2, &mut self.comps3] {
            v.reserve(MAX_COMPONENTS);
        }
        self.touched.reserve(MAX_COMPONENTS);
        self.front.reserve(MAX_COMPONENTS);
        for v in [&mut self.pixels2, &mut self.exits2, &mut self.pixels3, &mut self.exits3] {
            v.reserve(most);
        }
        out.pixels.reserve(most);
        out.exits.reserve(most);
        out.blobs.reserve(16);
    }

    /// A candidate near the body that touches a hand held well in front of it is a piece of
    /// that hand's arm (forearms that cross, seen behind one another), not a hand: its area
    /// goes to 0.
    fn drop_arm_pieces<const LATTICE: usize>(&mut self, w: usize, pw: usize, (min_a, max_a): (f32, f32)) {
        for ci in 0..self.comps.len() {
            let c = self.comps[ci];
            if !c.near_body || c.area_mm2 < min_a {
                continue;
            }
            let touches = self.comp_pixels[c.range.0 as usize..c.range.1 as usize].iter().any(|&p| {
                let q = padded::<LATTICE>(p, w, pw);
                [q - pw - 1, q - pw, q - pw + 1, q - 1, q + 1, q + pw - 1, q + pw, q + pw + 1].iter().any(|&n| {
                    let l = self.label[n];
                    l != 0 && {
                        let o = &self.comps[(l - 1) as usize];
                        !o.near_body && o.area_mm2 >= min_a && o.area_mm2 <= max_a
                    }
                })
            });
            if touches {
                self.comps[ci].area_mm2 = 0.0;
            }
        }
    }

    /// For each piece too small for a hand (or a hand that reaches no cut), the hand it joins
    /// across the smallest depth step within the limits (`join`, `u32::MAX` for none).
    fn find_joins<const LATTICE: usize>(&mut self, w: usize, pw: usize, cut_near: f32, (min_a, max_a): (f32, f32)) {
        self.join.clear();
        self.join.resize(self.comps.len(), u32::MAX);
        for ci in 0..self.comps.len() {
            let c = self.comps[ci];
            let floating = c.exit_range.0 == c.exit_range.1;
            // A piece near the body is a hand of its own or nothing: followed up to the far
            // cut, it would bring a hand the forearm its own cut left out. One that lies
            // wholly in front of the near cut brought nothing from behind it (a finger whose
            // base the thumb hides, too small to be final at the near cut): it may join.
            let near_body = c.near_body && c.z_max_mm >= cut_near;
            if (c.area_mm2 >= min_a && !floating) || c.area_mm2 < self.config.attach_min_area_mm2 || near_body {
                continue;
            }
            let mut best: Option<(f32, usize)> = None;
            // The lattice is padded by one unlabelled point on every side: every neighbour
            // is in it.
            for &p in &self.comp_pixels[c.range.0 as usize..c.range.1 as usize] {
                let cp = padded::<LATTICE>(p, w, pw);
                let zp = self.lz[cp];
                for q in [cp - pw - 1, cp - pw, cp - pw + 1, cp - 1, cp + 1, cp + pw - 1, cp + pw, cp + pw + 1] {
                    let l = self.label[q];
                    if l == 0 || (l - 1) as usize == ci {
                        continue;
                    }
                    let other = &self.comps[(l - 1) as usize];
                    if other.area_mm2 < min_a || other.area_mm2 > max_a {
                        continue;
                    }
                    if c.area_mm2 >= min_a && other.exit_range.0 == other.exit_range.1 {
                        continue; // a floating hand joins only a piece that reaches the body
                    }
                    let zq = self.lz[q];
                    let step = (zq - zp).abs();
                    // A floating hand may meet its forearm across a steeper step.
                    let limit = if floating { self.config.floating_attach_mm } else { self.config.attach_mm };
                    if step <= limit && best.is_none_or(|(s, _)| step < s) {
                        best = Some((step, (l - 1) as usize));
                    }
                }
            }
            if let Some((_, to)) = best {
                self.join[ci] = to as u32;
            }
        }
    }

    /// Follow join chains to their ends and merge the joined pieces into their hands' records
    /// (pixels are gathered by `emit`).
    fn merge_joins(&mut self) {
        // A piece may join a hand that itself joins its forearm (a finger behind the thumb of
        // a hand pushed in front of its arm): it belongs where that hand goes. Targets are
        // hand-sized, and a hand-sized piece joins only one that reaches the cut, which joins
        // nothing, so chains are at most two long; the guard only bounds the walk.
        for ci in 0..self.join.len() {
            let mut to = self.join[ci];
            let mut guard = 0;
            while to != u32::MAX && self.join[to as usize] != u32::MAX && guard < self.join.len() {
                to = self.join[to as usize];
                guard += 1;
            }
            self.join[ci] = to;
        }
        for ci in 0..self.comps.len() {
            let to = self.join[ci];
            if to != u32::MAX {
                let c = self.comps[ci];
                let t = &mut self.comps[to as usize];
                t.area_mm2 += c.area_mm2;
                t.z_min_mm = t.z_min_mm.min(c.z_min_mm);
                t.z_max_mm = t.z_max_mm.max(c.z_max_mm);
                t.bbox = (t.bbox.0.min(c.bbox.0), t.bbox.1.max(c.bbox.1), t.bbox.2.min(c.bbox.2), t.bbox.3.max(c.bbox.3));
            }
        }
    }

    /// The hands: components of a hand's size (or partial ones), the largest `max_hands`,
    /// ordered left to right, with the pixels and exits of the pieces that joined them.
    fn emit(&mut self, w: usize, h: usize, (min_a, max_a): (f32, f32), out: &mut Segmentation) {
        self.order.clear();
        let piece_min = self.config.border_piece_min_area_mm2;
        for ci in 0..self.comps.len() {
            let c = &mut self.comps[ci];
            let a = c.area_mm2;
            let (u0, u1, v0, v1) = c.bbox;
            let at_border = u0 == 0 || v0 == 0 || u1 as usize >= w || v1 as usize >= h;
            let floating = c.exit_range.0 == c.exit_range.1;
            c.partial = piece_min > 0.0 && a >= piece_min && a < min_a && floating && !c.near_body && at_border;
            if self.join[ci] == u32::MAX && ((a >= min_a && a <= max_a) || c.partial) {
                self.order.push(ci as u32);
            }
        }
        // Keep the largest `max_hands`, then order them left to right for stable output.
        let comps = &self.comps;
        self.order.sort_unstable_by(|&a, &b| comps[b as usize].area_mm2.total_cmp(&comps[a as usize].area_mm2));
        self.order.truncate(self.config.max_hands);
        self.order.sort_unstable_by_key(|&c| comps[c as usize].bbox.0);
        for oi in 0..self.order.len() {
            let ci = self.order[oi] as usize;
            let c = self.comps[ci];
            let s0 = out.pixels.len() as u32;
            let e0 = out.exits.len() as u32;
            for (pi, piece) in self.comps.iter().enumerate() {
                if pi == ci || self.join[pi] == ci as u32 {
                    out.pixels.extend_from_slice(&self.comp_pixels[piece.range.0 as usize..piece.range.1 as usize]);
                    out.exits.extend_from_slice(&self.comp_exits[piece.exit_range.0 as usize..piece.exit_range.1 as usize]);
                }
            }
            out.blobs.push(Blob { range: (s0, out.pixels.len() as u32), exit_range: (e0, out.exits.len() as u32), ..c });
        }
    }

    /// Depth-continuous 8-connected components of the lattice points in `(near, cut)`, into
    /// `label`, `comps`, `comp_pixels` and `comp_exits` (a component's index is its label - 1).
    fn flood<const LATTICE: usize>(&mut self, w: usize, h: usize, near: f32, cut: f32, cell_area: f32) {
        let (lw, lh) = (w.div_ceil(LATTICE), h.div_ceil(LATTICE));
        let pw = lw + 2;
        self.label.clear();
        let fine = self.finest();
        self.label.reserve((w.div_ceil(fine) + 2) * (h.div_ceil(fine) + 2));
        self.label.resize(pw * (lh + 2), 0);
        self.comp_pixels.clear();
        self.comp_exits.clear();
        self.comps.clear();
        let f = Fill::<LATTICE> { lz: &self.lz, w, h, pw, near, cont: self.config.continuity_mm, cell_area };
        let out = (&mut self.comp_pixels, &mut self.comp_exits, &mut self.comps, &mut self.touched);
        f.flood_all::<false>(&mut self.label, &mut self.stack, out, cut, 0, 0);
    }

    /// The components at their own cuts (`arm_depth_mm` behind their nearest point, between
    /// `cut_near` and `cut`; `cut_near` for one too large for a hand), into `label`, `comps`,
    /// `comp_pixels` and `comp_exits`: what flooding at the far cut `cut` and then flooding
    /// each component again from its own points at its own cut gives, with one flood fewer
    /// for a hand held well in front of the body.
    ///
    /// 1. The components at `cut_near`. One whose nearest point lies `arm_depth_mm` or more in
    ///    front of it is final: the far cut's component that holds it has `cut_near` for its
    ///    own cut (its nearest point is no further), and the components of that one at
    ///    `cut_near` are the near cut's.
    /// 2. The far cut, over every point outside those final components. A component that
    ///    touches one is part of its far component: it is dropped, but the near cut's
    ///    components inside it are final too. Any other is a far component of its own, kept
    ///    as it is when its own cut is the far one, else flooded again from its own points.
    fn flood_cuts<const LATTICE: usize>(&mut self, w: usize, h: usize, near: f32, cut_near: f32, cut: f32, cell_area: f32) {
        let pw = w.div_ceil(LATTICE) + 2;
        let pad = |p: u32| padded::<LATTICE>(p, w, pw);
        let (max_a, depth) = (self.config.max_hand_area_mm2, self.config.arm_depth_mm);
        self.flood::<LATTICE>(w, h, near, cut_near, cell_area);
        let na = self.comps.len();
        self.front.clear();
        for c in &self.comps {
            let front = c.z_min_mm + depth <= cut_near;
            self.front.push(front);
            if !front {
                for &p in &self.comp_pixels[c.range.0 as usize..c.range.1 as usize] {
                    self.label[pad(p)] = 0;
                }
            }
        }
        self.comps2.clear();
        self.pixels2.clear();
        self.exits2.clear();
        self.touched.clear();
        let f = Fill::<LATTICE> { lz: &self.lz, w, h, pw, near, cont: self.config.continuity_mm, cell_area };
        let out = (&mut self.pixels2, &mut self.exits2, &mut self.comps2, &mut self.touched);
        f.flood_all::<true>(&mut self.label, &mut self.stack, out, cut, na, na as u16);
        let nb = self.comps2.len();
        self.comps3.clear();
        self.pixels3.clear();
        self.exits3.clear();
        for (i, c) in self.comps.iter().enumerate() {
            let own = &self.comp_pixels[c.range.0 as usize..c.range.1 as usize];
            let keep = self.front[i] || {
                // The far component that holds it (none if the far pass ran out of room).
                let l = own.first().map_or(0, |&p| self.label[pad(p)] as usize);
                l > na && l - na - 1 < nb && self.touched[l - na - 1]
            };
            if keep && self.comps3.len() < MAX_COMPONENTS {
                let (s0, e0) = (self.pixels3.len() as u32, self.exits3.len() as u32);
                self.pixels3.extend_from_slice(own);
                self.exits3.extend_from_slice(&self.comp_exits[c.exit_range.0 as usize..c.exit_range.1 as usize]);
                self.comps3.push(Blob { range: (s0, self.pixels3.len() as u32), exit_range: (e0, self.exits3.len() as u32), ..*c });
            }
        }
        for (j, c) in self.comps2.iter().enumerate() {
            if self.touched[j] {
                continue;
            }
            let own = &self.pixels2[c.range.0 as usize..c.range.1 as usize];
            let cc = if c.area_mm2 > max_a { cut_near } else { (c.z_min_mm + depth).clamp(cut_near, cut) };
            if cc >= cut {
                if self.comps3.len() >= MAX_COMPONENTS {
                    continue;
                }
                let (s0, e0) = (self.pixels3.len() as u32, self.exits3.len() as u32);
                self.pixels3.extend_from_slice(own);
                self.exits3.extend_from_slice(&self.exits2[c.exit_range.0 as usize..c.exit_range.1 as usize]);
                self.comps3.push(Blob { range: (s0, self.pixels3.len() as u32), exit_range: (e0, self.exits3.len() as u32), ..*c });
                continue;
            }
            for &p in own {
                self.label[pad(p)] = 0;
            }
            for &p in own {
                let q = pad(p);
                if self.label[q] == 0 && f.lz[q] < cc && self.comps3.len() < MAX_COMPONENTS {
                    let lab = (na + nb + 1 + self.comps3.len()) as u16;
                    let (b, _) = f.grow::<false>((&mut self.label, &mut self.stack), (&mut self.pixels3, &mut self.exits3), q, cc, lab, 0);
                    self.comps3.push(b);
                }
            }
        }
        std::mem::swap(&mut self.comps, &mut self.comps3);
        std::mem::swap(&mut self.comp_pixels, &mut self.pixels3);
        std::mem::swap(&mut self.comp_exits, &mut self.exits3);
        // Labels name the final components (index + 1).
        self.label.fill(0);
        for (ci, c) in self.comps.iter().enumerate() {
            for &p in &self.comp_pixels[c.range.0 as usize..c.range.1 as usize] {
                self.label[pad(p)] = ci as u16 + 1;
            }
        }
    }

    /// The nearest slab of 100 mm holding at least `body_area_mm2`; returns the depth where
    /// that mass begins (the body's front). A slab at the very front of the scene (nothing
    /// in front of it) must hold three times as much: several hands held at one depth can
    /// gather the area of a partly hidden torso, but not of a whole one.
    fn find_body(&self, zmin: f32) -> Option<f32> {
        let need = self.config.body_area_mm2;
        let mut window: f32 = self.hist[..SLAB_BINS].iter().sum();
        for b in 0..HIST_BINS - SLAB_BINS {
            let at_front = (b as f32 * HIST_BIN_MM) < zmin + 100.0;
            if window >= if at_front { 3.0 * need } else { need } {
                // The body's mode: the fullest bin of this slab and the next; its front is the
                // first bin before the mode holding a quarter of the mode's area (arms and
                // shoulders in front of the torso stay in front of the front).
                let end = (b + 2 * SLAB_BINS).min(HIST_BINS);
                let mode = (b..end).max_by(|&i, &j| self.hist[i].total_cmp(&self.hist[j])).unwrap_or(b);
                let quarter = 0.25 * self.hist[mode];
                let mut front = mode;
                while front > b && self.hist[front - 1] >= quarter {
                    front -= 1;
                }
                return Some(front as f32 * HIST_BIN_MM);
            }
            window += self.hist[b + SLAB_BINS] - self.hist[b];
        }
        None
    }
}

/// The padded lattice index of lattice pixel `p` of an image `w` wide (`pw`: the padded
/// lattice's width).
#[inline]
fn padded<const LATTICE: usize>(p: u32, w: usize, pw: usize) -> usize {
    ((p as usize / w) / LATTICE + 1) * pw + (p as usize % w) / LATTICE + 1
}

/// One flood fill's fixed inputs: the padded lattice depths and the continuity rule, on a
/// lattice of spacing `LATTICE`.
struct Fill<'a, const LATTICE: usize> {
    lz: &'a [f32],
    w: usize,
    h: usize,
    /// Padded lattice width.
    pw: usize,
    near: f32,
    cont: f32,
    cell_area: f32,
}

impl<const LATTICE: usize> Fill<'_, LATTICE> {
    /// Flood, in raster order, every point in `(near, cut)` that no component holds yet:
    /// components labelled from `lab0 + 1` on, at most `MAX_COMPONENTS` of them (a frame of
    /// pure noise: the first components are enough), their pixels, exits and records
    /// appended to `out`'s lists; with `WALL`, whether each touches a point labelled
    /// `1..=wall` is appended to `out`'s last.
    #[allow(clippy::type_complexity)]
    fn flood_all<const WALL: bool>(
        &self,
        label: &mut [u16],
        stack: &mut Vec<(u32, u32, u32)>,
        (pixels, exits, comps, touched): (&mut Vec<u32>, &mut Vec<u32>, &mut Vec<Blob>, &mut Vec<bool>),
        cut: f32,
        lab0: usize,
        wall: u16,
    ) {
        let (lw, lh) = (self.w.div_ceil(LATTICE), self.h.div_ceil(LATTICE));
        let (lz, pw, near) = (self.lz, self.pw, self.near);
        'seeds: for sy in 0..lh {
            let row = (sy + 1) * pw + 1;
            for (sx, &zs) in lz[row..row + lw].iter().enumerate() {
                let seed = row + sx;
                if !(zs > near && zs < cut) || label[seed] != 0 {
                    continue;
                }
                if comps.len() >= MAX_COMPONENTS {
                    break 'seeds;
                }
                let lab = (lab0 + comps.len() + 1) as u16;
                let (b, t) = self.grow::<WALL>((&mut *label, &mut *stack), (&mut *pixels, &mut *exits), seed, cut, lab, wall);
                comps.push(b);
                if WALL {
                    touched.push(t);
                }
            }
        }
    }

    /// Flood the component of padded lattice point `seed` over the points in `(near, cut)`,
    /// labelling it `lab`; its pixels and exits are appended to `pixels` and `exits`. Points
    /// labelled `1..=wall` are another component's: not entered, but with `WALL` the returned
    /// flag says whether the component touches one (across the continuity rule).
    #[allow(clippy::type_complexity)]
    fn grow<const WALL: bool>(
        &self,
        (label, stack): (&mut [u16], &mut Vec<(u32, u32, u32)>),
        (pixels, exits): (&mut Vec<u32>, &mut Vec<u32>),
        seed: usize,
        cut: f32,
        lab: u16,
        wall: u16,
    ) -> (Blob, bool) {
        let (w, h, pw, near, lz) = (self.w, self.h, self.pw, self.near, self.lz);
        // The 8 neighbours of a lattice point, as offsets in the padded lattice, and their
        // steps in lattice coordinates.
        let pwi = pw as isize;
        let offs: [isize; 8] = [-pwi - 1, -pwi, -pwi + 1, -1, 1, pwi - 1, pwi, pwi + 1];
        const DX: [u32; 8] = [u32::MAX, 0, 1, u32::MAX, 1, u32::MAX, 0, 1];
        const DY: [u32; 8] = [u32::MAX, u32::MAX, u32::MAX, 0, 0, 1, 1, 1];
        let start = pixels.len() as u32;
        let exit_start = exits.len() as u32;
        let (mut area, mut zlo, mut zhi) = (0.0f32, f32::INFINITY, 0.0f32);
        let mut boundary = 0u32;
        let mut touched = false;
        let (mut lu0, mut lu1, mut lv0, mut lv1) = (u32::MAX, 0u32, u32::MAX, 0u32);
        label[seed] = lab;
        stack.clear();
        stack.push((seed as u32, (seed % pw - 1) as u32, (seed / pw - 1) as u32));
        while let Some((c, lx, ly)) = stack.pop() {
            let c = c as usize;
            let p = (ly as usize * LATTICE) * w + lx as usize * LATTICE;
            let zp = lz[c];
            pixels.push(p as u32);
            area += zp * zp * self.cell_area;
            zlo = zlo.min(zp);
            zhi = zhi.max(zp);
            lu0 = lu0.min(lx);
            lu1 = lu1.max(lx);
            lv0 = lv0.min(ly);
            lv1 = lv1.max(ly);
            let tol = self.cont + CONTINUITY_PER_MM * zp;
            let (mut exit, mut edge) = (false, false);
            for k in 0..8 {
                let q = c.wrapping_add_signed(offs[k]);
                let zq = lz[q];
                if zq <= 0.0 || (zq - zp).abs() > tol {
                    edge = true;
                    continue;
                }
                if zq >= cut {
                    exit = true;
                } else if zq <= near {
                    edge = true;
                } else if label[q] == 0 {
                    label[q] = lab;
                    stack.push((q as u32, lx.wrapping_add(DX[k]), ly.wrapping_add(DY[k])));
                } else if WALL && label[q] <= wall {
                    touched = true;
                }
            }
            if exit {
                exits.push(p as u32);
            }
            boundary += (exit || edge) as u32;
        }
        // The seed is a point, so the bounds are set.
        let (u0, v0) = (lu0 * LATTICE as u32, lv0 * LATTICE as u32);
        let u1 = ((lu1 as usize * LATTICE + LATTICE).min(w)) as u32;
        let v1 = ((lv1 as usize * LATTICE + LATTICE).min(h)) as u32;
        // Every component is kept for now; the small ones may still join a hand.
        let b = Blob {
            range: (start, pixels.len() as u32),
            exit_range: (exit_start, exits.len() as u32),
            bbox: (u0, u1, v0, v1),
            area_mm2: area,
            z_min_mm: zlo,
            z_max_mm: zhi,
            cut_mm: cut,
            near_body: false,
            boundary,
            partial: false,
        };
        (b, touched)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::synth::library::builtin;
    use crate::synth::sensor::{SensorKind, SensorModel};
    use crate::synth::Synth;

    fn frame(name: &str, kind: SensorKind, i: usize) -> (DepthFrame, Intrinsics, usize) {
        let sensor = SensorModel::new(kind);
        let mut s = Synth::new(builtin(name, &sensor).expect("builtin"), sensor, 3).expect("synth");
        let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
        let truth = s.render_frame(i, &mut d, &mut l, &mut p);
        (DepthFrame { width: sensor.width, height: sensor.height, raw: d, scale_mm: 1.0 }, sensor.intrinsics, truth.hands.len())
    }

    #[test]
    fn finds_the_body_and_one_blob_per_hand() {
        for (name, kind, i) in [("counting", SensorKind::Tof, 40), ("zoom", SensorKind::Tof, 20), ("two-users", SensorKind::Kinect, 60)] {
            let (f, k, hands) = frame(name, kind, i);
            let mut seg = Segmenter::new(SegmentConfig::default());
            let mut out = Segmentation::default();
            seg.run(&f, &k, &mut out);
            let body = out.body_mm.expect("body found");
            let want = SensorModel::new(kind).body_depth_mm - 100.0;
            assert!((body - want).abs() < 60.0, "{name}: body front {body}, expected about {want}");
            assert_eq!(out.blobs.len(), hands, "{name}: blobs {:?}", out.blobs);
        }
    }

    #[test]
    fn a_hand_pushed_near_the_sensor_keeps_its_forearm() {
        // The end of a push: the hand 160-250 mm from the sensor meets its forearm across a
        // steep depth step, and the forearm's far end alone reaches the body. It must join
        // the hand, not stand as a second hand.
        let sensor = SensorModel::new(SensorKind::Tof);
        let (script, _) = builtin("push", &sensor).expect("builtin").randomised(1226, Some(1.0));
        let mut s = Synth::new(script, sensor, 1226).expect("synth");
        let (mut d, mut l, mut p) = (Vec::new(), Vec::new(), Vec::new());
        let mut seg = Segmenter::new(SegmentConfig::default());
        let mut out = Segmentation::default();
        let (mut near, mut one) = (0, 0);
        for i in 0..s.frames() {
            let truth = s.render_frame(i, &mut d, &mut l, &mut p);
            let f = DepthFrame { width: sensor.width, height: sensor.height, raw: d.clone(), scale_mm: 1.0 };
            seg.run(&f, &sensor.intrinsics, &mut out);
            if truth.hands.len() == 1 && out.blobs.iter().any(|b| b.z_min_mm < 250.0) {
                near += 1;
                one += (out.blobs.len() == 1) as usize;
            }
        }
        assert!(near >= 10, "only {near} near frames");
        assert!(one as f32 >= 0.9 * near as f32, "one blob in {one} of {near} near frames");
    }

    /// A seated user's hand held out sideways beside the torso (as in the RealSense captures
    /// of `shared/data/real`): the torso at 700 mm, the forearm leaving it at 690 mm and
    /// rising to 650 mm at the wrist, the palm at 645 mm and four fingers reaching 615 mm.
    /// Returns the frame and whether each pixel is palm or finger.
    pub(crate) fn hand_beside_the_body() -> (DepthFrame, Vec<bool>) {
        let (w, h) = (320usize, 240usize);
        let mut raw = vec![0u16; w * h];
        let mut hand = vec![false; w * h];
        let mut put = |x: usize, y: usize, z: f32, is_hand: bool| {
            raw[y * w + x] = z.round() as u16;
            hand[y * w + x] = is_hand;
        };
        for y in 20..240 {
            for x in 200..300 {
                put(x, y, 700.0, false);
            }
        }
        for y in 110..130 {
            for x in 90..200 {
                put(x, y, 650.0 + 40.0 * (x - 90) as f32 / 110.0, false);
            }
        }
        for y in 105..135 {
            for x in 60..90 {
                put(x, y, 645.0, true);
            }
        }
        for y0 in [106, 114, 122, 130] {
            for y in y0..y0 + 5 {
                for x in 34..60 {
                    put(x, y, 615.0 + 25.0 * (x - 34) as f32 / 26.0, true);
                }
            }
        }
        (DepthFrame { width: w as u32, height: h as u32, raw, scale_mm: 1.0 }, hand)
    }

    /// A body 700 mm away and two fingers 350 mm away, 11 px (16 mm) wide, reaching 50 and
    /// 40 px into the image from `x0` (0: from the left border, their hand outside it).
    pub(crate) fn fingers_from_the_border(x0: usize) -> DepthFrame {
        let (w, h) = (320usize, 240usize);
        let mut raw = vec![0u16; w * h];
        for y in 20..240 {
            for x in 100..300 {
                raw[y * w + x] = 700;
            }
        }
        for (y0, len) in [(60, 50), (100, 40)] {
            for y in y0..y0 + 11 {
                for x in x0..x0 + len {
                    raw[y * w + x] = 350;
                }
            }
        }
        DepthFrame { width: w as u32, height: h as u32, raw, scale_mm: 1.0 }
    }

    #[test]
    fn fingers_reaching_in_from_the_border_are_partial_blobs() {
        let k = Intrinsics::TOF_320X240;
        let mut out = Segmentation::default();
        Segmenter::new(SegmentConfig::default()).run(&fingers_from_the_border(0), &k, &mut out);
        assert_eq!(out.blobs.len(), 2, "blobs {:?}", out.blobs);
        for b in &out.blobs {
            assert!(b.partial, "{b:?}");
            assert!(b.area_mm2 < SegmentConfig::default().min_hand_area_mm2, "{b:?}");
            let px = &out.pixels[b.range.0 as usize..b.range.1 as usize];
            assert!(px.iter().all(|&p| (p % 320) < 50 && (60..111).contains(&(p / 320))), "a finger's pixels only");
        }
        // The same fingers away from the border are debris, and so are they with the rule off.
        Segmenter::new(SegmentConfig::default()).run(&fingers_from_the_border(20), &k, &mut out);
        assert!(out.blobs.is_empty(), "blobs {:?}", out.blobs);
        let off = SegmentConfig { border_piece_min_area_mm2: 0.0, ..Default::default() };
        Segmenter::new(off).run(&fingers_from_the_border(0), &k, &mut out);
        assert!(out.blobs.is_empty(), "blobs {:?}", out.blobs);
    }

    #[test]
    fn a_hand_held_beside_the_body_is_followed_to_its_forearm() {
        let (f, hand) = hand_beside_the_body();
        let k = Intrinsics::TOF_320X240;
        let mut out = Segmentation::default();
        // One cut `body_margin_mm` in front of the body runs in front of the whole hand.
        let single = SegmentConfig { near_body_margin_mm: 100.0, ..Default::default() };
        Segmenter::new(single).run(&f, &k, &mut out);
        assert!(out.blobs.is_empty(), "one cut at {} found {:?}", out.cut_mm, out.blobs);
        // Near the body, the hand is followed up to `near_body_margin_mm` in front of it.
        Segmenter::new(SegmentConfig::default()).run(&f, &k, &mut out);
        assert_eq!(out.blobs.len(), 1, "{:?}", out.blobs);
        let b = out.blobs[0];
        assert!(b.near_body && (b.cut_mm - 660.0).abs() < 25.0, "{b:?}");
        let lattice_hand = (0..f.raw.len()).filter(|&p| hand[p] && (p % 320) % LATTICE == 0 && (p / 320) % LATTICE == 0).count();
        let kept = out.pixels.iter().filter(|&&p| hand[p as usize]).count();
        assert!(kept as f32 >= 0.98 * lattice_hand as f32, "kept {kept} of {lattice_hand} hand pixels");
        let exits = &out.exits[b.exit_range.0 as usize..b.exit_range.1 as usize];
        assert!(!exits.is_empty() && exits.iter().all(|&p| p % 320 > 100), "exits must lie on the forearm");
    }

    /// Depth `z(x, y)` (mm, rounded) over columns `xs` and rows `ys` of a 320-pixel-wide frame.
    fn paint(raw: &mut [u16], xs: std::ops::Range<usize>, ys: std::ops::Range<usize>, z: impl Fn(usize, usize) -> f32) {
        for y in ys {
            for x in xs.clone() {
                raw[y * 320 + x] = z(x, y).round() as u16;
            }
        }
    }

    #[test]
    fn a_piece_of_arm_near_the_body_beside_a_hand_in_front_is_no_hand() {
        // Two forearms crossing: the far part of one, 610-640 mm, seen beside the other hand
        // held at 350-450 mm in front of a body at 700 mm.
        let (w, h) = (320usize, 240usize);
        let scene = |with_hand: bool| {
            let mut raw = vec![0u16; w * h];
            paint(&mut raw, 220..320, 20..240, |_, _| 700.0);
            paint(&mut raw, 120..160, 150..200, |_, y| 610.0 + 30.0 * (y - 150) as f32 / 50.0);
            if with_hand {
                paint(&mut raw, 60..120, 100..200, |_, y| 350.0 + (y - 100) as f32);
            }
            DepthFrame { width: w as u32, height: h as u32, raw, scale_mm: 1.0 }
        };
        let k = Intrinsics::TOF_320X240;
        let mut out = Segmentation::default();
        Segmenter::new(SegmentConfig::default()).run(&scene(false), &k, &mut out);
        assert!(out.blobs.len() == 1 && out.blobs[0].near_body, "alone, the piece is a hand near the body: {:?}", out.blobs);
        Segmenter::new(SegmentConfig::default()).run(&scene(true), &k, &mut out);
        assert!(out.blobs.len() == 1 && !out.blobs[0].near_body && out.blobs[0].z_min_mm < 400.0, "{:?}", out.blobs);
    }

    /// Segment a 320x240 frame of `raw` depths with the defaults; the one blob found, and
    /// how many of the pixels of `xs` x `ys` (a finger) it holds. Panics unless one blob.
    fn one_blob_holding(raw: Vec<u16>, xs: std::ops::Range<usize>, ys: std::ops::Range<usize>) -> (Blob, Vec<u32>, usize) {
        let f = DepthFrame { width: 320, height: 240, raw, scale_mm: 1.0 };
        let mut out = Segmentation::default();
        Segmenter::new(SegmentConfig::default()).run(&f, &Intrinsics::TOF_320X240, &mut out);
        assert_eq!(out.blobs.len(), 1, "{:?}", out.blobs);
        let b = out.blobs[0];
        let px = out.pixels[b.range.0 as usize..b.range.1 as usize].to_vec();
        let kept = ys.flat_map(|y| xs.clone().map(move |x| (y * 320 + x) as u32)).filter(|p| px.contains(p)).count();
        (b, px, kept)
    }

    #[test]
    fn a_finger_behind_a_hand_in_front_of_its_forearm_stays_with_the_hand() {
        // A hand pushed in front of its own forearm (a depth step of 100 mm between them) and
        // its little finger seen behind the thumb (a step of 50 mm): the finger joins the
        // hand, which joins the forearm, and the finger must reach the hand's blob too.
        let (w, h) = (320usize, 240usize);
        let mut raw = vec![0u16; w * h];
        paint(&mut raw, 200..300, 20..240, |_, _| 700.0);
        paint(&mut raw, 120..200, 110..135, |x, _| 450.0 + 240.0 * (x - 120) as f32 / 80.0);
        paint(&mut raw, 60..120, 95..150, |_, _| 350.0);
        paint(&mut raw, 40..60, 99..111, |_, _| 400.0);
        let (b, px, kept) = one_blob_holding(raw, 40..60, 99..111);
        assert!(px.iter().any(|&p| p % 320 > 150), "the forearm is in the blob");
        assert!(kept > 0 && b.bbox.0 <= 42, "the finger's pixels are in the blob: {kept}, box {:?}", b.bbox);
    }

    #[test]
    fn a_finger_behind_the_thumb_joins_its_hand_in_front_of_the_body() {
        // A hand at 470 mm, 250 mm in front of the body, its forearm running back to it, and
        // its little finger seen beside it 70 mm deeper, its base hidden behind the thumb: a
        // piece too small to be final at the near cut (its own cut lies beyond it), so it was
        // followed to the far cut and marked near the body, though nothing behind the near
        // cut came with it. It joins the hand.
        let (w, h) = (320usize, 240usize);
        let mut raw = vec![0u16; w * h];
        paint(&mut raw, 200..300, 20..240, |_, _| 720.0);
        paint(&mut raw, 120..200, 110..135, |x, _| 480.0 + 230.0 * (x - 120) as f32 / 80.0);
        paint(&mut raw, 60..120, 95..150, |_, _| 470.0);
        paint(&mut raw, 40..60, 99..111, |x, _| 540.0 + (60 - x) as f32);
        let (b, _, kept) = one_blob_holding(raw, 40..60, 99..111);
        assert!(kept > 0 && b.bbox.0 <= 42, "the finger's pixels are in the hand's blob: {kept}, box {:?}", b.bbox);
    }

    #[test]
    fn a_bump_of_the_body_near_the_cut_is_no_hand() {
        // A face or a shoulder: a mound on the body that comes 70 mm nearer. It reaches the
        // far cut all around (or not far enough in front of the body).
        let (w, h) = (320usize, 240usize);
        let mut raw = vec![0u16; w * h];
        for y in 20..240 {
            for x in 100..260 {
                let r2 = ((x as f32 - 180.0).powi(2) + (y as f32 - 100.0).powi(2)) / 900.0;
                raw[y * w + x] = (750.0 - 70.0 * (-r2).exp()).round() as u16;
            }
        }
        let f = DepthFrame { width: w as u32, height: h as u32, raw, scale_mm: 1.0 };
        let mut out = Segmentation::default();
        // Either test alone rejects it; with both off it is a candidate.
        for (reach, frac, found) in [(80.0, 0.5, 0), (0.0, 0.5, 0), (80.0, 1.0, 0), (0.0, 1.0, 1)] {
            let c = SegmentConfig { near_body_reach_mm: reach, max_exit_fraction: frac, ..Default::default() };
            Segmenter::new(c).run(&f, &Intrinsics::TOF_320X240, &mut out);
            assert_eq!(out.blobs.len(), found, "reach {reach} fraction {frac}, body at {:?}: {:?}", out.body_mm, out.blobs);
        }
    }

    #[test]
    fn a_fixed_volume_works_and_bad_frames_do_not_panic() {
        let (f, k, _) = frame("counting", SensorKind::Tof, 40);
        let mut seg =
            Segmenter::new(SegmentConfig { mode: SegmentMode::Volume, volume_near_mm: 200.0, volume_far_mm: 600.0, ..Default::default() });
        let mut out = Segmentation::default();
        seg.run(&f, &k, &mut out);
        assert_eq!(out.blobs.len(), 1);
        assert!(out.pixels.iter().all(|&p| f.mm(p % 320, p / 320) < 600.0));
        assert!(out.pixels.iter().all(|&p| (p % 320) as usize % LATTICE == 0 && (p / 320) as usize % LATTICE == 0), "lattice pixels only");
        let mut seg = Segmenter::new(SegmentConfig::default());
        for raw in [vec![0u16; 320 * 240], vec![u16::MAX; 320 * 240], vec![7u16; 3]] {
            seg.run(&DepthFrame { width: 320, height: 240, raw, scale_mm: 1.0 }, &k, &mut out);
        }
        seg.run(&DepthFrame { width: 0, height: 0, raw: vec![], scale_mm: f32::NAN }, &k, &mut out);
        assert!(out.blobs.is_empty());
    }

    /// The lattice follows the furthest hand's depth: the fine one while the coarse one
    /// spans more than `fine_lattice_mm` there, the coarse one again below 90% of that;
    /// with no hand in view it stays; 0 turns the switch off.
    #[test]
    fn the_lattice_follows_the_furthest_hand() {
        let k = Intrinsics::TOF_320X240;
        let mut seg = Segmenter::new(SegmentConfig::default());
        let at_all = |seg: &mut Segmenter, zs: &[f32]| {
            let mut out = Segmentation::default();
            out.blobs.extend(zs.iter().map(|&z| Blob { z_min_mm: z, ..Blob::default() }));
            seg.choose_lattice(&out, &k);
            seg.lattice
        };
        let at = |seg: &mut Segmenter, z: Option<f32>| at_all(seg, z.as_slice());
        // 3 px span 7.5 mm at 603.6 mm from this camera.
        assert_eq!(at(&mut seg, Some(450.0)), 3);
        assert_eq!(at(&mut seg, Some(700.0)), 2);
        assert_eq!(at(&mut seg, None), 2, "no hands: no change");
        assert_eq!(at(&mut seg, Some(580.0)), 2, "within the band: no change");
        assert_eq!(at(&mut seg, Some(530.0)), 3);
        // The furthest hand decides.
        assert_eq!(at_all(&mut seg, &[400.0, 720.0]), 2);
        let mut fixed = Segmenter::new(SegmentConfig { fine_lattice_mm: 0.0, ..Default::default() });
        assert_eq!(at(&mut fixed, Some(900.0)), 3);
    }
}
