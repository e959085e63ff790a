//! The `[fingertips]` tables of the configuration file: the knobs a user sets, in one
//! sub-table per step of the stage. Every other parameter of the detector is fixed in
//! [`FingertipConfig::DEFAULT`]. `docs/configuration.md` gives each key's unit and effect.

use serde::{Deserialize, Serialize};

use super::FingertipConfig;
use crate::config::{non_negative, ConfigError};

const D: FingertipConfig = FingertipConfig::DEFAULT;

/// `[fingertips]`: what the stage reports.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FingertipSettings {
    /// What makes an extremum a tip: "labels" (the forest's) or "rules".
    pub verdict: super::TipVerdict,
    /// The sensor's minimum range (mm); 0: from the sequence or the camera.
    pub sensor_min_mm: f32,
    /// How far behind the surface point found each tip is reported (mm, at most 20).
    pub tip_depth_mm: f32,
    /// Tips of one hand closer than this are one tip (mm).
    pub merge_mm: f32,
    /// Tips of two hands closer than this are one tip (mm); 0 keeps both.
    pub cross_hand_merge_mm: f32,
    /// The finger's direction, for refining its tip, is taken from this far back (mm).
    pub finger_axis_mm: f32,
    pub grid: GridSettings,
    pub arms: ArmSettings,
    pub palm: PalmSettings,
    pub edge: EdgeSettings,
}

/// `[fingertips.grid]`: the working grid over the hand.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GridSettings {
    /// Spacing of the grid at the hand (mm, at least 0.5).
    pub pitch_mm: f32,
    /// A hand whose lattice points lie closer than this keeps every other one (mm); 0 off.
    pub quincunx_mm: f32,
    /// A pixel with no neighbour within this depth is a stray reading (mm); 0 off.
    pub speck_mm: f32,
    /// A pixel this far between its neighbours' depths is a flying pixel (mm); 0 off.
    pub flying_mm: f32,
}

/// `[fingertips.arms]`: where arms leave the hand's blob.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArmSettings {
    /// Exit points closer than this belong to one arm (mm).
    pub gap_mm: f32,
    /// An arm's exit is at least this long (mm).
    pub min_exit_mm: f32,
    /// A far end this far from the exit and as deep is a second arm's (mm); 0 off.
    pub second_arm_mm: f32,
}

/// `[fingertips.palm]`: the palm centre and the forearm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PalmSettings {
    /// The palm centre lies this far (min, max; mm, geodesically) behind the hand's far end.
    pub back_mm: [f32; 2],
    /// ...and within this 3D distance of it (mm); 0 off.
    pub reach_mm: f32,
    /// The forearm starts this many palm radii from the palm centre.
    pub split_factor: f32,
    /// The fingertip search may cross this much forearm below the wrist (mm).
    pub wrist_band_mm: f32,
}

/// `[fingertips.edge]`: hands the image's edge or the sensor's range cuts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EdgeSettings {
    /// On fingers reaching in from the image's edge, a tip lies this far from the edge (mm).
    pub piece_tip_mm: f32,
    /// Readings within this of the sensor's minimum range are the rim of a hole it cut (mm);
    /// 0 off.
    pub near_band_mm: f32,
}

impl Default for FingertipSettings {
    fn default() -> Self {
        D.into()
    }
}
impl Default for GridSettings {
    fn default() -> Self {
        FingertipSettings::from(D).grid
    }
}
impl Default for ArmSettings {
    fn default() -> Self {
        FingertipSettings::from(D).arms
    }
}
impl Default for PalmSettings {
    fn default() -> Self {
        FingertipSettings::from(D).palm
    }
}
impl Default for EdgeSettings {
    fn default() -> Self {
        FingertipSettings::from(D).edge
    }
}

impl From<FingertipConfig> for FingertipSettings {
    fn from(c: FingertipConfig) -> Self {
        FingertipSettings {
            verdict: c.verdict,
            sensor_min_mm: c.sensor_min_mm,
            tip_depth_mm: c.tip_depth_mm,
            merge_mm: c.merge_mm,
            cross_hand_merge_mm: c.cross_hand_merge_mm,
            finger_axis_mm: c.finger_axis_mm,
            grid: GridSettings { pitch_mm: c.grid_pitch_mm, quincunx_mm: c.quincunx_mm, speck_mm: c.speck_mm, flying_mm: c.flying_mm },
            arms: ArmSettings { gap_mm: c.arm_gap_mm, min_exit_mm: c.min_arm_exit_mm, second_arm_mm: c.second_arm_mm },
            palm: PalmSettings {
                back_mm: c.palm_back_mm,
                reach_mm: c.palm_reach_mm,
                split_factor: c.split_factor,
                wrist_band_mm: c.wrist_band_mm,
            },
            edge: EdgeSettings { piece_tip_mm: c.piece_tip_mm, near_band_mm: c.near_band_mm },
        }
    }
}

impl From<FingertipSettings> for FingertipConfig {
    /// The detector's parameters: these settings over [`FingertipConfig::DEFAULT`].
    fn from(s: FingertipSettings) -> Self {
        let (g, a, p, e) = (s.grid, s.arms, s.palm, s.edge);
        FingertipConfig {
            verdict: s.verdict,
            sensor_min_mm: s.sensor_min_mm,
            tip_depth_mm: s.tip_depth_mm,
            merge_mm: s.merge_mm,
            cross_hand_merge_mm: s.cross_hand_merge_mm,
            grid_pitch_mm: g.pitch_mm,
            quincunx_mm: g.quincunx_mm,
            speck_mm: g.speck_mm,
            flying_mm: g.flying_mm,
            arm_gap_mm: a.gap_mm,
            min_arm_exit_mm: a.min_exit_mm,
            second_arm_mm: a.second_arm_mm,
            palm_back_mm: p.back_mm,
            palm_reach_mm: p.reach_mm,
            split_factor: p.split_factor,
            wrist_band_mm: p.wrist_band_mm,
            finger_axis_mm: s.finger_axis_mm,
            piece_tip_mm: e.piece_tip_mm,
            near_band_mm: e.near_band_mm,
            ..D
        }
    }
}

impl FingertipSettings {
    /// Check every value; the error names the first bad key and its value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let (g, a, p, e) = (&self.grid, &self.arms, &self.palm, &self.edge);
        non_negative(&[
            ("fingertips.sensor_min_mm", self.sensor_min_mm),
            ("fingertips.tip_depth_mm", self.tip_depth_mm),
            ("fingertips.merge_mm", self.merge_mm),
            ("fingertips.cross_hand_merge_mm", self.cross_hand_merge_mm),
            ("fingertips.finger_axis_mm", self.finger_axis_mm),
            ("fingertips.grid.pitch_mm", g.pitch_mm),
            ("fingertips.grid.quincunx_mm", g.quincunx_mm),
            ("fingertips.grid.speck_mm", g.speck_mm),
            ("fingertips.grid.flying_mm", g.flying_mm),
            ("fingertips.arms.gap_mm", a.gap_mm),
            ("fingertips.arms.min_exit_mm", a.min_exit_mm),
            ("fingertips.arms.second_arm_mm", a.second_arm_mm),
            ("fingertips.palm.back_mm[0]", p.back_mm[0]),
            ("fingertips.palm.back_mm[1]", p.back_mm[1]),
            ("fingertips.palm.reach_mm", p.reach_mm),
            ("fingertips.palm.split_factor", p.split_factor),
            ("fingertips.palm.wrist_band_mm", p.wrist_band_mm),
            ("fingertips.edge.piece_tip_mm", e.piece_tip_mm),
            ("fingertips.edge.near_band_mm", e.near_band_mm),
        ])?;
        if g.pitch_mm < 0.5 {
            return Err(ConfigError::invalid("fingertips.grid.pitch_mm", g.pitch_mm, "must be at least 0.5"));
        }
        if self.tip_depth_mm > 20.0 {
            return Err(ConfigError::invalid(
                "fingertips.tip_depth_mm",
                self.tip_depth_mm,
                "must be at most 20 (a fingertip's radius is under 10 mm)",
            ));
        }
        if p.back_mm[0] > p.back_mm[1] {
            return Err(ConfigError::invalid("fingertips.palm.back_mm", format!("{:?}", p.back_mm), "needs min <= max"));
        }
        Ok(())
    }

    /// How many keys the tables have (the sub-tables' keys counted one by one), kept to at
    /// most 20: every other parameter is fixed in `FingertipConfig::DEFAULT`, among them
    /// those only the rules verdict reads (the forest's labels make them redundant).
    pub const KEYS: usize = 6 + 4 + 3 + 4 + 2;
}

const _: () = assert!(FingertipSettings::KEYS <= 20);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_settings_are_the_defaults_and_map_back_to_them() {
        assert_eq!(FingertipConfig::from(FingertipSettings::default()), FingertipConfig::default());
        let text = toml::to_string(&FingertipSettings::default()).expect("toml");
        let keys = text.lines().filter(|l| l.contains(" = ")).count();
        assert_eq!(keys, FingertipSettings::KEYS, "{text}");
    }

    #[test]
    fn a_bad_value_names_its_key_and_value() {
        let s: FingertipSettings = toml::from_str("[palm]\nreach_mm = -3.0\n").expect("parses");
        assert_eq!(s.validate().expect_err("negative").to_string(), "fingertips.palm.reach_mm = -3: must be a non-negative number");
        let e = toml::from_str::<FingertipSettings>("[palm]\nreach = 3.0\n").expect_err("unknown key");
        assert!(e.to_string().contains("reach"), "{e}");
        // A key set in a sub-table reaches the detector, the rest stay at their defaults.
        let s: FingertipSettings = toml::from_str("[arms]\nsecond_arm_mm = 50.0\n").expect("parses");
        let c = FingertipConfig::from(s);
        assert_eq!((c.second_arm_mm, c.fork_mm), (50.0, FingertipConfig::DEFAULT.fork_mm));
        // What only the rules verdict reads is fixed, not a key.
        let e = toml::from_str::<FingertipSettings>("[reject]\nfist_factor = 2.5\n").expect_err("no such table");
        assert!(e.to_string().contains("reject"), "{e}");
    }
}
