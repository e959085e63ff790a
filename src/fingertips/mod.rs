//! Fingertips (thesis chapter 3): one `Blob` → palm centre and the tips of the extended
//! fingers, per frame, with no learning.
//!
//! Per hand:
//! 1. **Grid.** The blob is sampled on a grid of about `grid_pitch_mm`, in strides of the
//!    segmentation lattice (1-4 lattice points, chosen from the blob's depth). The default
//!    3 mm is finer than the 3-px lattice for any hand beyond about 16 cm for the 320x240
//!    time-of-flight model (fx 241 px; 39 cm for the 640x480 Kinect, fx 588 px), so there
//!    the grid has a node per lattice point of the hand, and a hand costs more the nearer
//!    it is to the sensor (its area in pixels grows). A hand whose lattice points lie less
//!    than `quincunx_mm` (5 mm) apart, its nearest point within about 35 cm of the
//!    time-of-flight model (93 cm of the Kinect), keeps every other point, a quincunx
//!    ([`Grid::quincunx`]): half the nodes, at most 7.1 mm apart, as a hand 57 cm from the
//!    time-of-flight model is on the full grid. A pixel none of whose neighbours reads near
//!    its depth (a stray return in the gap between two fingers) is left out (`speck_mm`),
//!    so is one that lies between two opposite neighbours' depths, well behind one and in
//!    front of the other (a flying pixel: a reading that mixes a far finger's side with the
//!    background, `flying_mm`), and neighbours on different surfaces (a hand beside a
//!    deeper stretch of its arm) are not linked (`surface_jump_mm`).
//! 2. **Hand and forearm.** The thesis's cut at a quarter of the arm's depth range (eq. 3.2)
//!    gives a first hand set; its distance-transform maximum is a first palm centre. Then the
//!    split is made robust to a hand leaning backwards: the arm's direction is taken from
//!    where it leaves the blob behind the cut plane (or the image border), and every point
//!    beyond `split_factor` palm radii from the palm centre in that direction is forearm.
//!    The palm centre is the distance-transform maximum of what remains ([`palm`]).
//! 3. **Geodesic extrema.** Dijkstra over the 8-connected grid with 3D Euclidean edge costs
//!    from the palm centre; each further extremum is found by adding the previous one as a
//!    zero-distance source while keeping the distance map (Baak et al.), `candidates` of
//!    them, each with its shortest path ([`geodesic`]).
//! 4. **Rejection.** The wrist ellipse from the covariance of hand and forearm points, with
//!    the path penalty of eqs. 3.8-3.10 (threshold `wrist_threshold`, 0.3), for extrema on
//!    the arm's side of the palm centre (`wrist_arm_side`); the fist sphere
//!    of eq. 3.11 with its radius `fist_factor` × the palm radius measured at run time (so a
//!    child's hand gets a child's sphere); extrema that point back along the forearm; and
//!    extrema too close geodesically to an earlier one ([`reject`]). Then fingers held
//!    together: the second finger's tip is too near the first's for that last test, but it
//!    is still a local end of the distance from the palm centre, and the way from it to the
//!    nearest earlier tip runs round a fork (`fused_ratio`).
//! 5. **Refinement.** Each surviving tip moves to the full-resolution pixel that lies
//!    furthest along its finger's direction.
//!
//! Cost: O(blob pixels) for the grid, then a bucket-queue Dijkstra (O(n)) over its n nodes
//! from the palm centre, each further extremum re-relaxing only the nodes it brings nearer:
//! n is the hand's and visible forearm's lattice points, about 530 for the
//! benchmark's counting hand at arm's length and 860-1000 for hands at 26-37 cm (the
//! push, grasp, rotate and edge scripts), half that on the quincunx. Scratch: `Detector`;
//! allocates nothing after warm-up.

pub mod geodesic;
pub mod palm;
pub mod reject;
pub mod settings;

/// Extrema one search counts at most (`candidates`; every one with the labels verdict).
pub const MAX_CANDIDATES: usize = 16;

/// Extrema one search can return: `candidates` and the forearm extrema it does not count.
pub const MAX_EXTREMA: usize = MAX_CANDIDATES + geodesic::MAX_SKIPPED;

/// How near the image's edge a palm cut by it lies (mm at its depth): about a palm's width.
const EDGE_REACH_MM: f32 = 50.0;

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::depth::{DepthMm, Intrinsics};
pub use crate::estimate::{HandEstimate, HandFacts, Tip};
use crate::forest::Forest;
use crate::segment::{Blob, Segmentation};
pub use settings::FingertipSettings;

/// The detector's parameters. A user sets those of the configuration file's `[fingertips]`
/// tables ([`FingertipSettings`]); the others are fixed at [`FingertipConfig::DEFAULT`].
/// Every field stays public so that tests and tools can vary a rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "FingertipSettings", into = "FingertipSettings")]
pub struct FingertipConfig {
    /// What makes a geodesic extremum a fingertip: the hand-part forest's labels under it
    /// (when the engine has a forest; [`reject::LABEL_PROMINENCE_MM`]) or the rules alone.
    pub verdict: TipVerdict,
    /// Spacing of the working grid (mm).
    pub grid_pitch_mm: f32,
    /// A grid with a node per lattice point whose spacing at the hand is below this (mm)
    /// keeps every other point (`Grid::quincunx`). 0 turns this off.
    pub quincunx_mm: f32,
    /// Geodesic extrema searched per hand at most (the thesis uses 7); the search ends early
    /// at the first extremum too weak to be a finger, so the diagnostic candidate list can be
    /// shorter. Forearm extrema do not count (up to `geodesic::MAX_SKIPPED`), so the list
    /// can also be longer.
    pub candidates: usize,
    /// Wrist path-penalty threshold θ (eq. 3.10; 0.3 as in the thesis).
    pub wrist_threshold: f32,
    /// Only an extremum on the arm's side of the palm centre can be a wrist point (a thumb
    /// held up beside the hand, whose path crosses the wrist ellipse, is not one).
    pub wrist_arm_side: bool,
    /// Fist sphere radius β (eq. 3.11) as a multiple of the palm's inscribed radius, used
    /// when the forearm is not seen. A real palm is nearly square: its inscribed radius is
    /// about half the hand's breadth (41-50 mm on the SR305 and NYU captures), where the
    /// renderer's palm, a fan of metacarpals, measures about 0.37 of it. At 2.3 the sphere
    /// (about 100 mm) swallowed a real hand's extended ring finger and thumb (91 and 93 mm
    /// from the palm centre); 2.0 keeps them, at the cost of about 0.02 points of precision
    /// on the synthetic sets.
    pub fist_factor: f32,
    /// β as a multiple of the forearm's half-width just below the wrist, when it is seen: a
    /// steadier measure of the hand's size than the palm's foreshortened width.
    pub fist_arm_factor: f32,
    /// Forearm starts this many palm radii from the palm centre towards the arm.
    pub split_factor: f32,
    /// An extremum must lie this many palm radii (geodesically) from every earlier source.
    pub prominence_factor: f32,
    /// A path step counts as going deeper when depth grows by more than this (mm).
    pub depth_rise_mm: f32,
    /// Tips closer than this are one tip (mm).
    pub merge_mm: f32,
    /// Tips of two hands closer than this are one tip, the weaker of them dropped (mm; 0
    /// keeps both): where hands meet (thumbs crossed, a finger over the other hand), both
    /// hands' searches reach the same end of the surface, which only one finger makes. Two
    /// hands' real fingertips, even touching, stand further apart than 6 mm.
    pub cross_hand_merge_mm: f32,
    /// Fingers held together (`reject::fused_tips`): a local end of the hand beyond the fist
    /// sphere whose way to the nearest earlier tip is at least `fused_ratio` times the
    /// straight distance, and at least `fused_min_mm`, is a tip too. 0 turns this off.
    pub fused_ratio: f32,
    pub fused_min_mm: f32,
    /// The sensor's minimum range (mm; 0: unknown, and [`crate::engine::EngineConfig::for_sensor`]
    /// sets the source's where it is known). A hand held nearer than that reads as holes,
    /// whose rims read within `near_band_mm` of the range (the sensor's noise, and the
    /// grazing surface just beyond the rim that it drops). When the hand's nearest readings
    /// include such a rim, a tip with a rim reading within `near_tip_px` pixels lies on a
    /// hole's rim, not at a finger's end (`Verdict::TooNear`). `near_band_mm` 0 turns this off.
    pub sensor_min_mm: f32,
    pub near_band_mm: f32,
    /// A hand that reaches the sensor's minimum range (`sensor_min_mm`) has its fingertips
    /// near it: an extremum more than `near_reach_mm` behind the range lies on the arm (a
    /// strip of forearm joined to the hole's rim). 0 turns this off.
    pub near_reach_mm: f32,
    pub near_tip_px: u32,
    /// An exit cluster on the rim of a hole in the hand (a bent knuckle dipping behind the cut,
    /// seen through the gap between two fingers) is no arm while another cluster leaves the
    /// hand's outline. false: every cluster long enough is an arm.
    pub outline_arms: bool,
    /// Exits that reach (through the grid) less than half of the blob's nodes are not the
    /// hand's when the rest touches the image border: that border is its exit instead (a
    /// hand pushed near the sensor, beside a deeper piece of its own forearm that the
    /// segmentation joined to it). False keeps such exits.
    pub stranded_exits: bool,
    /// A palm judged cut by the image's edge (`edge_palm_min_mm`) takes the nodes up to this
    /// much nearer the arm's exit (geodesically, mm) as hand too, and judges no wrist
    /// ellipse (`palm::edge_hand`); 0 turns this off.
    pub edge_back_mm: f32,
    /// Grid nodes side by side in the image whose depths differ by more than this, plus 3% of
    /// the depth per lattice step between them, lie on different surfaces (a hand held in
    /// front of its own arm): no edge joins them (mm). 0 turns this off.
    pub surface_jump_mm: f32,
    /// A hand pixel none of whose 8 neighbours reads within this depth of it is a stray
    /// reading (one in the gap between two fingers would join them), not part of the hand
    /// (mm). 0 turns this off.
    pub speck_mm: f32,
    /// A hand pixel that lies between two opposite neighbours (along a row, a column or a
    /// diagonal), more than this behind the nearer and in front of the further, is a mixed
    /// reading at a depth edge (a flying pixel: part finger, part what lies behind it), not
    /// part of the hand (mm). 0 turns this off.
    pub flying_mm: f32,
    /// An extremum must be the furthest point from the palm centre within this radius (mm).
    pub extremity_mm: f32,
    /// The palm centre lies this far (min, max; mm, geodesically) behind the point of the
    /// hand furthest from where the arm leaves the blob.
    pub palm_back_mm: [f32; 2],
    /// ...and within this 3D distance of that point (mm): the part of a forearm beyond an
    /// exit in its middle (an arm resting on the body, its elbow off the image) is as far
    /// from the exit as a palm, but not near the hand's far end. 0 turns the test off.
    pub palm_reach_mm: f32,
    /// On a partial blob (fingers reaching in from the image border, the palm outside it),
    /// a fingertip lies at least `piece_tip_mm` (geodesically) from where its finger enters
    /// the image, and its finger's half-width stays below `piece_neck_mm`.
    pub piece_tip_mm: f32,
    pub piece_neck_mm: f32,
    /// ...and lies at most `piece_recede_mm` deeper than where its finger enters: a strip of
    /// forearm (beside a hand held inside the sensor's minimum range) recedes to the body.
    /// 0 turns this off.
    pub piece_recede_mm: f32,
    /// A palm narrower than `edge_palm_min_mm` (inscribed radius) whose centre lies within
    /// `EDGE_REACH_MM` of the image's edge, on an arm narrower than `edge_arm_min_mm`
    /// (half-width) or with none seen, is a palm the edge cuts: its piece of hand is judged
    /// as a partial blob's (above), not by a fist sphere and finger widths scaled from a palm
    /// and forearm the edge made look small. 0 turns this off.
    pub edge_palm_min_mm: f32,
    pub edge_arm_min_mm: f32,
    /// A palm narrower than this (inscribed radius, mm) is no hand's: the rim left of a hand
    /// pushed inside the sensor's minimum range, or a sliver of arm. Partial blobs and palms
    /// the image's edge cuts (`edge_palm_min_mm`) are judged as pieces instead. 0 turns this
    /// off.
    pub min_palm_mm: f32,
    /// A fingertip ends a finger: along the last `neck_mm` of its path the hand's half-width
    /// stays below `neck_factor` palm radii (a knuckle sits on the wide fist).
    pub neck_mm: f32,
    pub neck_factor: f32,
    /// An extremum within `knuckle_strength` fist radii of the palm centre whose neck is
    /// wider than `knuckle_neck` forearm half-widths (palm radii when the forearm is not
    /// seen) is the knuckle of a curled finger.
    pub knuckle_strength: f32,
    pub knuckle_neck: f32,
    /// A curling finger: an extremum within `curl_reach_radii` palm radii of the palm centre
    /// whose surface path from the centre is more than `curl_path_ratio` times that straight
    /// distance. The path climbs over the finger bent towards the sensor; an extended
    /// finger's runs nearly straight. 0 turns this off. On the quincunx (a hand near the
    /// sensor, `quincunx_mm`) the ratio is `curl_path_ratio_quincunx`: its nodes lie √2
    /// further apart, and the path cuts more of the curve over the finger. There 1.3 would
    /// also reject a straight finger or thumb pointing at the sensor (1.32-1.35 on the
    /// SR305 capture), so 1.4.
    pub curl_path_ratio: f32,
    pub curl_path_ratio_quincunx: f32,
    pub curl_reach_radii: f32,
    /// A forearm half-width above this many palm radii is not trusted as the hand's size
    /// (0 trusts every one).
    pub arm_palm_max: f32,
    /// A forearm half-width under this multiple of the palm's radius is not a forearm's
    /// either (a strip along the blob's edge): the palm is the measure then. 0 turns this off.
    pub arm_palm_min: f32,
    /// The neck and prominence limits in forearm half-widths, when the forearm is seen.
    pub neck_arm_factor: f32,
    pub prominence_arm_factor: f32,
    /// ...but at most this many palm radii (a forearm seen wide, obliquely, would raise it
    /// above a short finger's reach); 0 turns the cap off.
    pub prominence_palm_cap: f32,
    /// The fingertip search may cross this much forearm below the wrist (mm).
    pub wrist_band_mm: f32,
    /// Near the wrist, forearm nodes further than this many palm radii from the arm's axis
    /// are hand (a thumb held out sideways); 0 turns the test off.
    pub corridor_factor: f32,
    /// A palm found narrower than this fraction of the widest node up to twice as far back
    /// is a digit held out: the wider one is the palm (0 turns this off).
    pub palm_narrow: f32,
    /// A hand whose far end (its last `fist_front_mm`, geodesically, from the arm's exit) is
    /// at least `fist_front_ratio` palm radii wide, and whose only fingertip, if any, lies
    /// there, is closed (`HandObservation::closed`): curled fingers, not fingertips. A fist
    /// pointed at the sensor is shorter than the palm window, which then reaches the
    /// forearm: the palm is found there and the fist's front taken for a fingertip.
    /// `fist_front_ratio` 0 turns this off.
    pub fist_front_mm: f32,
    pub fist_front_ratio: f32,
    /// A closed hand's palm lies near its knuckles, not in the `palm_back_mm` window, which
    /// can reach the forearm behind a short fist. The palm is searched within
    /// `fist_palm_back_mm` (geodesically) of the far end instead when: the far end (its last
    /// `fist_front_mm`) is at least `fist_palm_ratio` times as wide as the widest node up to
    /// twice the window back, and covers at least `fist_front_area_mm2` (a mass, not a
    /// finger's end); the widest node near the far end lies within `fist_palm_reach` of its
    /// radii of it (knuckles on the palm's rim); and the window's palm lies further back than
    /// `fist_palm_back_mm`, its disc clear of that node's in the image (a separate part, not
    /// the palm under curled fingers leaning towards the sensor). `fist_palm_back_mm` 0
    /// turns this off.
    pub fist_palm_back_mm: f32,
    pub fist_palm_ratio: f32,
    pub fist_palm_reach: f32,
    pub fist_front_area_mm2: f32,
    /// Palm candidates at least this fraction of the widest distance-transform value tie;
    /// the one nearest the wrist wins (1 turns the tie-break off).
    pub palm_tie: f32,
    /// Of two maxima of the palm window's radius profile, the first behind the hand's far end
    /// is the palm when it reaches this fraction of the widest and the profile between them
    /// falls below `palm_dip` of it; 0 takes the widest.
    pub palm_first: f32,
    pub palm_dip: f32,
    /// The reported palm centre is the weighted mean of the nearly widest nodes within this
    /// many palm radii of the distance transform's maximum (0: the maximum's node itself).
    pub palm_point_radii: f32,
    /// How much wider (in palm radii) the searched band below the wrist is when the corridor
    /// test is on.
    pub thumb_band_radii: f32,
    /// Boundary nodes this close to the segmentation's cut (mm) are where an arm leaves the
    /// blob, as its crossings of the cut are; 0 turns this off.
    pub deep_exit_mm: f32,
    /// A blob that neither crosses the cut nor the image border but spans more than this
    /// depth (mm) is a whole arm in front of the body: its deepest nodes are taken as where
    /// the arm leaves it. 0 turns this off.
    pub floating_arm_depth_mm: f32,
    /// Such a blob is a whole arm too when it is long: some node lies at least this far (mm,
    /// in 3D) from its deepest nodes, further than a hand reaches from its wrist (a forearm
    /// held across the body, parallel to it, spans little depth). 0 turns this off.
    pub floating_arm_length_mm: f32,
    /// Exit points closer than this belong to one arm (mm).
    pub arm_gap_mm: f32,
    /// An arm's exit must be at least this long (mm): as many grid nodes at the blob's
    /// depth, spanning this length. Shorter clusters of exits are dropped (they join the
    /// largest when no cluster is long enough).
    pub min_arm_exit_mm: f32,
    /// With no exit across the cut, the arm leaves through the image border: only where the
    /// border nodes lie within this depth (mm) of the deepest of them. 0 keeps every border
    /// node.
    pub border_arm_band_mm: f32,
    /// When the furthest point from the arms' exits lies at least `second_arm_mm` away
    /// (geodesically) and within `second_arm_depth_mm` of the exits' mean depth, it is the
    /// end of a second arm (two touching hands, one arm with no exit), not a hand: it becomes
    /// an exit too. `second_arm_mm` 0 turns this off.
    pub second_arm_mm: f32,
    pub second_arm_depth_mm: f32,
    /// ...and when that end is at least this wide (mm, half-width): a forearm's end, not a
    /// fingertip.
    pub second_arm_width_mm: f32,
    /// Exit clusters whose centres are closer than this (mm, in x and y) are one arm.
    pub arm_merge_mm: f32,
    /// Each fingertip is reported this far (mm) behind the surface point found, along its
    /// viewing ray: the sensor sees the front of the rounded fingertip, while the tip (its
    /// extreme point) lies on its silhouette at about the depth of the finger's axis.
    pub tip_depth_mm: f32,
    /// Two hands on one arm's exit (forearms that cross before they leave the blob): a node
    /// whose straight distance from the arm's far end exceeds what one branch allows by this
    /// much (mm) is a second hand's (see `palm::fork`). 0 turns this off.
    pub fork_mm: f32,
    /// Two hands that touch on one arm's exit (see `palm::touching`): a second palm about as
    /// wide as the first (the narrower at least `touch_palm_ratio` of the wider; 0 turns this
    /// off), at least `touch_apart_radii` of the first's radii from it (3D), within
    /// `touch_level_mm` of its distance from the exit, with nodes of its own reaching
    /// `touch_finger_mm` beyond it and `touch_arm_mm` back towards the exit, down to exit
    /// nodes of its own.
    pub touch_palm_ratio: f32,
    pub touch_apart_radii: f32,
    pub touch_level_mm: f32,
    pub touch_finger_mm: f32,
    pub touch_arm_mm: f32,
    /// A hole in the hand's outline at least this large (mm²) bounds the distance transform
    /// as the outside does: background seen between two forearms that touch at both ends.
    /// Smaller ones are readings the sensor dropped. 0: no hole does.
    pub hole_edge_mm2: f32,
    /// How far back along its path (mm, 3D) a tip's finger direction is taken from, for the
    /// full-resolution refinement that moves the tip to the pixel furthest along the finger.
    /// Depth noise of a few millimetres on the tip and on a point 18 mm back could tilt the
    /// direction by 30° or more in depth, and the refinement then stopped short of the tip;
    /// 50 mm back, at the finger's base or the palm's edge, the direction is the finger's.
    pub finger_axis_mm: f32,
}

impl Default for FingertipConfig {
    fn default() -> Self {
        FingertipConfig::DEFAULT
    }
}

impl FingertipConfig {
    /// Every parameter's value: the configuration file's defaults, and the fixed values of
    /// the rest.
    pub const DEFAULT: FingertipConfig = FingertipConfig {
        verdict: TipVerdict::Labels,
        grid_pitch_mm: 3.0,
        quincunx_mm: 5.0,
        candidates: 7,
        wrist_threshold: 0.3,
        wrist_arm_side: true,
        fist_factor: 2.0,
        fist_arm_factor: 3.4,
        split_factor: 1.3,
        prominence_factor: 0.9,
        depth_rise_mm: 1.5,
        merge_mm: 14.0,
        cross_hand_merge_mm: 6.0,
        fused_ratio: 2.5,
        fused_min_mm: 40.0,
        sensor_min_mm: 0.0,
        near_band_mm: 8.0,
        near_reach_mm: 200.0,
        near_tip_px: 3,
        speck_mm: 20.0,
        flying_mm: 25.0,
        surface_jump_mm: 100.0,
        outline_arms: true,
        stranded_exits: true,
        edge_back_mm: 120.0,
        extremity_mm: 12.0,
        palm_back_mm: [35.0, 150.0],
        palm_reach_mm: 150.0,
        piece_tip_mm: 45.0,
        piece_neck_mm: 12.0,
        piece_recede_mm: 60.0,
        edge_palm_min_mm: 16.0,
        edge_arm_min_mm: 12.0,
        min_palm_mm: 10.0,
        neck_mm: 25.0,
        neck_factor: 0.6,
        neck_arm_factor: 0.7,
        arm_palm_max: 1.5,
        arm_palm_min: 0.25,
        knuckle_strength: 1.2,
        knuckle_neck: 0.4,
        curl_path_ratio: 1.5,
        curl_path_ratio_quincunx: 1.4,
        curl_reach_radii: 2.4,
        prominence_arm_factor: 4.0,
        prominence_palm_cap: 4.0,
        wrist_band_mm: 40.0,
        corridor_factor: 1.6,
        palm_tie: 1.0,
        palm_first: 0.9,
        palm_dip: 0.9,
        palm_point_radii: 0.5,
        palm_narrow: 0.5,
        fist_front_mm: 50.0,
        fist_front_ratio: 0.7,
        fist_palm_back_mm: 80.0,
        fist_palm_ratio: 0.5,
        fist_palm_reach: 3.0,
        fist_front_area_mm2: 700.0,
        thumb_band_radii: 1.0,
        deep_exit_mm: 25.0,
        floating_arm_depth_mm: 150.0,
        floating_arm_length_mm: 300.0,
        arm_gap_mm: 30.0,
        min_arm_exit_mm: 18.0,
        border_arm_band_mm: 40.0,
        second_arm_mm: 300.0,
        second_arm_depth_mm: 90.0,
        second_arm_width_mm: 15.0,
        arm_merge_mm: 70.0,
        tip_depth_mm: 2.0,
        fork_mm: 250.0,
        touch_palm_ratio: 0.8,
        touch_apart_radii: 2.5,
        touch_level_mm: 50.0,
        touch_finger_mm: 40.0,
        touch_arm_mm: 100.0,
        hole_edge_mm2: 600.0,
        finger_axis_mm: 50.0,
    };

    /// Check the values a user sets; the error names the first bad key and its value.
    pub fn validate(&self) -> Result<(), crate::config::ConfigError> {
        FingertipSettings::from(*self).validate()
    }
}

/// What judges a geodesic extremum (`[fingertips] verdict`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TipVerdict {
    /// The forest's labels: an extremum is a tip where they say a finger's distal segment
    /// and it is the furthest point from the palm centre round it, and forearm where they
    /// say forearm. The geodesic search then looks further (down to
    /// extrema a finger's breadth from every earlier one), since the labels, not the
    /// extremum's prominence, tell a fingertip from a bump on the outline.
    Labels,
    /// The geometric rules of thesis chapter 3 alone (fist sphere, wrist penalty, forearm,
    /// prominence, fingers held together), with no forest.
    Rules,
}

/// Why an extremum was or was not kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Tip,
    Fist,
    Wrist,
    Forearm,
    Weak,
    Duplicate,
    /// The finger leaves the image: the extremum lies on its border.
    Border,
    /// The extremum lies on the rim of readings the sensor dropped because the hand is
    /// nearer than it can measure (`FingertipConfig::sensor_min_mm`): the finger's end is not
    /// seen.
    TooNear,
    /// A sixth tip: a hand has five fingers, and the five found first (the furthest from
    /// every earlier source) are kept.
    Surplus,
    /// The forest labels it neither a distal segment nor the forearm (`TipVerdict::Labels`).
    NotDistal,
}

/// One geodesic extremum and its verdict.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Candidate {
    pub pos_mm: [f32; 3],
    pub px: [f32; 2],
    pub geodesic_mm: f32,
    pub wrist_penalty: f32,
    /// Distance from the palm centre alone (geodesic, mm), Euclidean distance to it (mm),
    /// and the finger's half-width near the tip (mm): the features the verdict used.
    pub from_centre_mm: f32,
    pub euclid_mm: f32,
    pub neck_mm: f32,
    /// The forest's votes over the candidate's patch, as shares: forearm, palm, and the
    /// proximal, middle and distal segments of any finger (zeros where it was not asked).
    pub part_shares: [f32; 5],
    pub verdict: Verdict,
}

/// What the detector found for one hand: the estimate the later stages read, and the
/// detector's own working (for the examples and the tests).
#[derive(Debug, Clone, Default)]
pub struct HandObservation {
    /// The palm, the tips and the hand's facts (`HandFacts::closed`: the far end is as wide
    /// as a palm and no fingertip was found elsewhere, `FingertipConfig::fist_front_ratio`;
    /// `HandFacts::partial`: `Blob::partial`).
    pub hand: HandEstimate,
    /// Half-width of the forearm below the wrist (mm), when seen.
    pub arm_radius_mm: Option<f32>,
    /// Unit image direction from the palm centre towards the forearm, if known.
    pub arm_dir_px: Option<[f32; 2]>,
    pub candidates: Vec<Candidate>,
}

impl HandObservation {
    /// An observation with room for every candidate and tip, so filling it never allocates.
    pub fn with_capacity() -> Self {
        let hand = HandEstimate { tips: Vec::with_capacity(MAX_EXTREMA), ..Default::default() };
        HandObservation { hand, candidates: Vec::with_capacity(MAX_EXTREMA), ..Default::default() }
    }

    fn clear(&mut self) {
        self.hand.clear();
        self.candidates.clear();
        self.arm_dir_px = None;
    }
}

impl AsRef<HandEstimate> for HandObservation {
    fn as_ref(&self) -> &HandEstimate {
        &self.hand
    }
}

/// The frame a hand is looked at in: its depth, the camera, the image size.
#[derive(Clone, Copy)]
pub(crate) struct View<'a> {
    pub z: DepthMm<'a>,
    pub k: &'a Intrinsics,
    pub width: u32,
    pub height: u32,
    /// The segmentation's far cut for this blob (mm): deeper readings are not the hand.
    pub cut_mm: f32,
}

/// Euclidean distance (mm).
#[inline]
pub(crate) fn dist3(a: [f32; 3], b: [f32; 3]) -> f32 {
    let (x, y, z) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    (x * x + y * y + z * z).sqrt()
}

/// The working grid of one hand.
#[derive(Debug, Default)]
pub struct Grid {
    pub stride: u32,
    /// Nodes only at every other lattice point, those whose absolute column and row sum to
    /// an even number (a quincunx, `palm::build`): half the nodes of the full grid, spaced
    /// √2 lattice points apart. (Odd points on a strip one point wide running between the
    /// even ones are nodes too.) A point in the hand without a node is -2 in `cell_node`.
    pub quincunx: bool,
    /// 1 / the focal length (px), so a node's footprint is `stride * z * inv_fx` mm wide.
    pub inv_fx: f32,
    pub u0: u32,
    pub v0: u32,
    pub gw: usize,
    pub gh: usize,
    /// Node index per cell, or -1. Cells are padded by one empty cell on every side: cell
    /// (x, y) of the `gw` x `gh` grid is at `(y + 1) * (gw + 2) + x + 1`.
    pub cell_node: Vec<i32>,
    /// Per node: (padded) cell index, 3D point (mm), image point (px).
    pub node_cell: Vec<u32>,
    pub node_pos: Vec<[f32; 3]>,
    pub node_px: Vec<[f32; 2]>,
    /// Per node: distance to the blob's boundary (mm).
    pub node_radius: Vec<f32>,
    /// Forearm (for the wrist ellipse and the arm's direction).
    pub node_forearm: Vec<bool>,
    /// Left out of the fingertip search: the forearm beyond `wrist_band_mm` below the wrist,
    /// and other arms' nodes. (A thumb held out sideways starts inside that band.)
    pub node_excluded: Vec<bool>,
    /// Per node: its 8 neighbours and the 3D lengths of those edges. Where there is no
    /// neighbour, the node itself with length 0: a loop that Dijkstra never relaxes (it
    /// brings no node nearer), so the searches need no test for it.
    pub node_nbr: Vec<[u32; 8]>,
    pub node_edge: Vec<[f32; 8]>,
    /// Shortest and longest edge (mm), for the bucket queue.
    pub min_edge: f32,
    pub max_edge: f32,
    /// Per node: geodesic distance from the nearest arm exit (mm), and that arm's label.
    pub node_exit_dist: Vec<f32>,
    pub node_label: Vec<u8>,
}

impl Grid {
    /// The spacing of neighbouring nodes (pixels): the stride, √2 of it on a quincunx.
    pub fn node_step_px(&self) -> f32 {
        self.stride as f32 * if self.quincunx { std::f32::consts::SQRT_2 } else { 1.0 }
    }
}

/// The fingertip stage with its scratch memory.
pub struct Detector {
    pub config: FingertipConfig,
    pub(crate) grid: Grid,
    /// The image size (pixels) and the finest segmentation lattice the buffers were
    /// reserved for; the lattice of the blob being looked at.
    reserved_px: usize,
    reserved_lattice: usize,
    lattice: usize,
    pub(crate) dt: Vec<u32>,
    pub(crate) geo: geodesic::Geodesic,
    extrema: Vec<geodesic::Extremum>,
    scratch_visit: Vec<u32>,
    scratch_seen: Vec<u32>,
    pub(crate) sources: Vec<u32>,
    /// Each source's cell column and row (`palm::arms`).
    pub(crate) source_xy: Vec<[i32; 2]>,
    pub(crate) arm_widths: Vec<f32>,
    pub(crate) stack: Vec<u32>,
    pub(crate) source_label: Vec<u8>,
    pub(crate) arms: Vec<u8>,
    /// Time spent per sub-stage in the last call (grid+split, geodesic, rejection+refine), ns.
    pub last_ns: [u64; 3],
    /// The hand-part forest the labels verdict reads (`TipVerdict::Labels`).
    forest: Option<Arc<Forest>>,
}

impl Detector {
    pub fn new(config: FingertipConfig) -> Self {
        Detector {
            config,
            grid: Grid::default(),
            reserved_px: 0,
            reserved_lattice: usize::MAX,
            lattice: 0,
            dt: Vec::new(),
            geo: geodesic::Geodesic::new(),
            extrema: Vec::new(),
            scratch_visit: Vec::new(),
            scratch_seen: Vec::new(),
            sources: Vec::new(),
            source_xy: Vec::new(),
            arm_widths: Vec::new(),
            stack: Vec::new(),
            source_label: Vec::new(),
            arms: Vec::new(),
            last_ns: [0; 3],
            forest: None,
        }
    }

    /// Judge extrema by `forest`'s labels (with `TipVerdict::Labels`); `None`: by the rules.
    pub fn set_forest(&mut self, forest: Option<Arc<Forest>>) {
        self.forest = forest;
    }

    /// The forest the verdict reads, when it reads one.
    pub(crate) fn labels(&self) -> Option<&Forest> {
        self.forest.as_deref().filter(|_| self.config.verdict == TipVerdict::Labels)
    }

    /// Detect the palm and fingertips of every hand in `blob` (one per arm: hands that
    /// touch share a blob), writing them to `out[*n..]` and advancing `*n`.
    pub fn run(&mut self, seg: &Segmentation, z: DepthMm<'_>, k: &Intrinsics, blob: &Blob, out: &mut Vec<HandObservation>, n: &mut usize) {
        let t0 = std::time::Instant::now();
        self.last_ns = [0; 3];
        let npx = seg.width as usize * seg.height as usize;
        // A segmentation made by hand (lattice 0) lies on the default lattice.
        let lattice = if seg.lattice == 0 { crate::segment::LATTICE } else { seg.lattice.clamp(1, 4) as usize };
        self.lattice = lattice;
        // Every per-hand buffer is bounded by the lattice's size: reserve it once for this
        // image size and the finest lattice the segmentation switches to for far hands
        // (`segment::FINE_LATTICE`), so a larger hand later, or the switch, never grows one.
        let finest = lattice.min(crate::segment::FINE_LATTICE);
        if self.reserved_px != npx || finest < self.reserved_lattice {
            self.reserved_px = npx;
            self.reserved_lattice = finest;
            self.reserve(npx / (finest * finest) + 1);
        }
        let pixels = seg.pixels.get(blob.range.0 as usize..blob.range.1 as usize).unwrap_or(&[]);
        if pixels.is_empty() || z.len() != npx {
            return;
        }
        let exits = seg.exits.get(blob.exit_range.0 as usize..blob.exit_range.1 as usize).unwrap_or(&[]);
        let view = View { z, k, width: seg.width, height: seg.height, cut_mm: blob.cut_mm };
        if palm::build(self, view, blob, pixels, exits).is_none() {
            return;
        }
        self.last_ns[0] += (std::time::Instant::now() - t0).as_nanos() as u64;
        let mut hands = if blob.partial { 1 } else { self.arms.len().max(1) };
        let n0 = *n;
        let mut next = 0;
        // At most one such split per blob: a hand split off is not split again.
        let mut touched = false;
        while next < hands {
            let h = next;
            next += 1;
            let t1 = std::time::Instant::now();
            let arm = self.arms.get(h).copied();
            let split = if blob.partial {
                palm::piece(self, z, seg.width as usize, seg.height as usize)
            } else {
                palm::hand(self, arm, blob, (seg.width, seg.height))
            };
            let Some(mut split) = split else { continue };
            // Two hands that touch on this arm: the second becomes an arm of its own, and
            // this one's palm is found again without it.
            if let Some(a) = arm.filter(|_| !blob.partial && !touched) {
                if palm::touching(self, a, split.centre) {
                    touched = true;
                    hands += 1;
                    let Some(again) = palm::hand(self, arm, blob, (seg.width, seg.height)) else { continue };
                    split = again;
                }
            }
            if !split.partial && self.cut_by_the_edge(&split, k, seg.width, seg.height) {
                split.partial = true;
                palm::edge_hand(&mut self.grid, arm, &mut split, self.config.edge_back_mm);
            }
            // A hand pushed inside the sensor's minimum range reads as a hole: what is left
            // of it is a rim of its edges and forearm, with no palm in it. (A palm the image's
            // edge cuts can be as narrow: it is judged as a partial blob, above.)
            if !split.partial && split.radius_mm < self.config.min_palm_mm {
                continue;
            }
            // Two arms of one blob never share a palm: hands that touch (thumbs meeting) can
            // lead both arms' searches to one of them, which is then one hand, not two.
            let p = self.grid.node_pos[split.centre];
            if out[n0..*n].iter().any(|o| dist3(o.hand.palm_mm, p) < o.hand.facts.palm_radius_mm.max(split.radius_mm)) {
                continue;
            }
            if out.len() <= *n {
                out.push(HandObservation::with_capacity());
            }
            self.observe(&split, arm, view, &mut out[*n], t1);
            *n += 1;
        }
    }

    /// The palm `split` found on `arm`, its geodesic extrema and the tips among them, into
    /// `o`; the sub-stages' times since `t1` are added to `last_ns`.
    fn observe(&mut self, split: &palm::Split, arm: Option<u8>, view: View<'_>, o: &mut HandObservation, t1: std::time::Instant) {
        o.clear();
        o.hand.palm_mm = self.grid.node_pos[split.centre];
        o.hand.palm_px = self.grid.node_px[split.centre];
        o.hand.facts.palm_radius_mm = split.radius_mm;
        o.hand.facts.partial = split.partial;
        o.arm_dir_px = split.arm_dir;
        o.arm_radius_mm = split.arm_radius_mm;
        (o.hand.facts.extent_mm, o.hand.facts.depth_mm) = palm::reach(&self.grid, arm, split.centre);
        let t2 = std::time::Instant::now();
        // Extrema only get weaker as sources are added: the search stops at the first that is
        // too weak to be a finger.
        let (count, weakest) = if self.labels().is_some() && !split.partial {
            (MAX_CANDIDATES, reject::LABEL_PROMINENCE_MM)
        } else {
            (self.config.candidates, reject::prominence_mm(&self.config, split))
        };
        let on_arm = reject::forearm_test(&self.grid, split, view.k);
        self.geo.run(&self.grid, split.centre, count, weakest, &mut self.extrema, on_arm);
        let t3 = std::time::Instant::now();
        reject::classify(self, split, view, o);
        (o.hand.palm_mm, o.hand.palm_px) = palm::palm_point(&self.grid, arm, split, self.config.palm_point_radii);
        let t4 = std::time::Instant::now();
        self.last_ns[0] += (t2 - t1).as_nanos() as u64;
        self.last_ns[1] += (t3 - t2).as_nanos() as u64;
        self.last_ns[2] += (t4 - t3).as_nanos() as u64;
    }

    /// Whether the palm `split` found is a palm cut by the image's edge
    /// (`FingertipConfig::edge_palm_min_mm`): too narrow for a palm, near the edge, on an arm
    /// too narrow for a forearm (or none).
    fn cut_by_the_edge(&self, split: &palm::Split, k: &Intrinsics, width: u32, height: u32) -> bool {
        let cfg = &self.config;
        if split.radius_mm >= cfg.edge_palm_min_mm || split.arm_radius_mm.is_some_and(|a| a >= cfg.edge_arm_min_mm) {
            return false;
        }
        let c = self.grid.node_px[split.centre];
        let reach_px = EDGE_REACH_MM * k.fx as f32 / self.grid.node_pos[split.centre][2].max(1.0);
        let edge = c[0].min(c[1]).min(width as f32 - 1.0 - c[0]).min(height as f32 - 1.0 - c[1]);
        edge < reach_px
    }

    fn reserve(&mut self, nodes: usize) {
        let g = &mut self.grid;
        // The padded cells, as the distance transform's.
        g.cell_node.reserve(nodes + 4 * (nodes as f64).sqrt() as usize + 8);
        g.node_cell.reserve(nodes);
        g.node_pos.reserve(nodes);
        g.node_px.reserve(nodes);
        g.node_radius.reserve(nodes);
        g.node_forearm.reserve(nodes);
        g.node_excluded.reserve(nodes);
        g.node_nbr.reserve(nodes);
        g.node_edge.reserve(nodes);
        g.node_exit_dist.reserve(nodes);
        g.node_label.reserve(nodes);
        self.dt.reserve(nodes + 4 * (nodes as f64).sqrt() as usize + 8);
        self.geo.reserve(nodes);
        // Exit pixels and boundary nodes near the cut, before duplicates are removed.
        self.sources.reserve(2 * nodes);
        self.source_label.reserve(nodes);
        self.source_xy.reserve(2 * nodes);
        // Arm labels: at most 8 (exit clusters and forks).
        self.arms.reserve(8);
        self.arm_widths.reserve(nodes);
        self.stack.reserve(nodes + 4 * (nodes as f64).sqrt() as usize + 8);
        self.scratch_visit.reserve(nodes);
        self.scratch_seen.reserve(nodes);
        self.extrema.reserve(MAX_EXTREMA);
    }

    /// Image position and forearm flag of every grid node of the last hand (for drawing).
    pub fn debug_nodes(&self) -> impl Iterator<Item = ([f32; 2], bool)> + '_ {
        self.grid.node_px.iter().copied().zip(self.grid.node_forearm.iter().copied())
    }
    /// Per node (for `examples/inspect`): image point, geodesic distance from the arm's exit
    /// (mm) and distance-transform radius (mm).
    pub fn debug_node_fields(&self) -> impl Iterator<Item = ([f32; 3], f32, f32)> + '_ {
        let g = &self.grid;
        g.node_px
            .iter()
            .enumerate()
            .map(|(i, p)| ([p[0], p[1], g.node_pos[i][2]], g.node_exit_dist.get(i).copied().unwrap_or(f32::NAN), g.node_radius[i]))
    }
    /// Per node of the last hand (for `examples/inspect`): image point, geodesic distance from
    /// the palm centre (mm) and from the nearest source of the fingertip search (mm).
    pub fn debug_geo(&self) -> impl Iterator<Item = ([f32; 2], f32, f32)> + '_ {
        let g = &self.grid;
        g.node_px
            .iter()
            .enumerate()
            .map(|(i, p)| (*p, self.geo.from_centre.get(i).copied().unwrap_or(f32::NAN), self.geo.dist.get(i).copied().unwrap_or(f32::NAN)))
    }
}

#[cfg(test)]
mod tests;
