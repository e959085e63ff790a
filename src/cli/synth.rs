//! `touchless synth`: render a built-in or file script to a `touchless-seq/1` folder.

use std::path::PathBuf;

use anyhow::{bail, Context};
use clap::Args;

use touchless::depth::SequenceWriter;
use touchless::synth::family::{family, FAMILIES};
use touchless::synth::library::{builtin, BUILTIN};
use touchless::synth::script::Script;
use touchless::synth::sensor::{Profile, SensorKind, SensorModel};
use touchless::synth::Synth;

#[derive(Debug, Args)]
pub struct SynthArgs {
    /// A built-in script name (see --list) or a script file (.toml or .json).
    #[arg(long, required_unless_present_any = ["list", "family"], conflicts_with = "family")]
    pub script: Option<String>,
    /// A scene family (see --list): a whole randomised scene drawn from --seed (0 when
    /// absent), with the blended surface and the measured Kinect.
    #[arg(long)]
    pub family: Option<String>,
    /// Output folder (created; must not hold a sequence already unless --force).
    #[arg(long, required_unless_present = "list")]
    pub out: Option<PathBuf>,
    /// Sensor model.
    #[arg(long, value_enum, default_value_t = SensorKind::Tof)]
    pub sensor: SensorKind,
    /// Draw a randomised variant (proportions, speed, position, noise) from this seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Overall hand scale (1.0 an average adult).
    #[arg(long)]
    pub hand_scale: Option<f32>,
    /// Join each hand's capsules into one surface with a smooth union of this radius (mm),
    /// as flesh joins fingers held together; the script's own value when absent.
    #[arg(long)]
    pub blend: Option<f32>,
    /// Sensor error model: `measured` is the Kinect calibrated against real frames (the
    /// default for families), `basic` the one the built-in scripts default to.
    #[arg(long, value_enum)]
    pub profile: Option<Profile>,
    /// Mirror the output left to right, as OpenNI delivers depth by default.
    #[arg(long)]
    pub mirror: bool,
    /// Render only the first N frames.
    #[arg(long)]
    pub frames: Option<usize>,
    /// Do not write part labels.
    #[arg(long)]
    pub no_labels: bool,
    /// Replace an existing sequence in the output folder.
    #[arg(long)]
    pub force: bool,
    /// List the built-in scripts, then the scene families (`family:` before their
    /// description), one per line, name first.
    #[arg(long)]
    pub list: bool,
}

pub fn run(a: SynthArgs) -> anyhow::Result<()> {
    if a.list {
        for (name, desc) in BUILTIN {
            outln!("{name:<16} {desc}");
        }
        for (name, desc) in FAMILIES {
            let only = if touchless::synth::family::MEASURE_ONLY.contains(&name) { " (measured only)" } else { "" };
            outln!("{name:<16} family: {desc}{only}");
        }
        return Ok(());
    }
    let Some(out) = a.out.clone() else { bail!("--out is required") };
    let profile = a.profile.unwrap_or(if a.family.is_some() { Profile::Measured } else { Profile::Basic });
    let mut sensor = SensorModel { profile, ..SensorModel::new(a.sensor) };
    if let Some(f) = &a.family {
        let Some(script) = family(f, &sensor, a.seed.unwrap_or(0)) else {
            bail!("{f}: not a scene family (see --list)");
        };
        return write(&a, f, script, sensor, out);
    }
    let Some(name) = a.script.clone() else { bail!("--script or --family is required") };
    let script = match builtin(&name, &sensor) {
        Some(s) => s,
        None => {
            let text = std::fs::read_to_string(&name)
                .with_context(|| format!("{name}: not a built-in script (see --list) and not a readable file"))?;
            Script::parse(&text).map_err(|e| anyhow::anyhow!("{name}: {e}"))?
        }
    };
    let script = match a.seed {
        Some(seed) => {
            let (s, v) = script.randomised(seed, a.hand_scale);
            sensor.noise_scale = v.noise_scale;
            tracing::info!(?v, "randomised variant");
            s
        }
        None => {
            let mut s = script;
            if let Some(scale) = a.hand_scale {
                for h in &mut s.hands {
                    h.shape.scale = scale;
                }
            }
            s
        }
    };
    write(&a, &name, script, sensor, out)
}

/// Overlaps between two hands' surfaces shallower than this (mm) pass: fingertips that
/// touch.
const CLASH_MM: f32 = 2.0;

/// Render `script` into the sequence folder `out`.
fn write(a: &SynthArgs, name: &str, mut script: Script, sensor: SensorModel, out: PathBuf) -> anyhow::Result<()> {
    if let Some(scale) = a.hand_scale.filter(|_| a.family.is_some()) {
        for h in &mut script.hands {
            h.shape.scale = scale;
        }
    }
    if let Some(k) = a.blend {
        if !(k.is_finite() && (0.0..=30.0).contains(&k)) {
            bail!("--blend {k}: must be between 0 and 30 mm");
        }
        script.scene.blend_mm = k;
    }
    if out.join("sequence.json").exists() && !a.force {
        bail!("{}: already holds a sequence (use --force to replace it)", out.display());
    }
    if a.force && out.exists() {
        for sub in ["depth", "labels"] {
            let _ = std::fs::remove_dir_all(out.join(sub));
        }
        for f in ["truth.jsonl", "gestures.json", "sequence.json"] {
            let _ = std::fs::remove_file(out.join(f));
        }
    }
    let gestures = script.gestures.clone();
    let mut synth = Synth::new(script, sensor, a.seed.unwrap_or(0)).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    synth.mirror = a.mirror;
    let frames = a.frames.map_or(synth.frames(), |n| n.min(synth.frames()));
    let mut writer = SequenceWriter::create(&out, synth.meta(), true)?;
    if let Some(g) = &gestures {
        writer.write_gestures(g)?;
    }
    let bar = indicatif::ProgressBar::new(frames as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} frames ({per_sec}, eta {eta})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(format!("synth {name} ({})", sensor.kind.name()));
    let (mut depth, mut labels, mut present) = (Vec::new(), Vec::new(), Vec::new());
    let started = std::time::Instant::now();
    // Frames where two hands pass through each other, and the deepest such overlap.
    let (mut clashes, mut deepest): (usize, Option<(f32, usize, usize, usize)>) = (0, None);
    for i in 0..frames {
        let truth = synth.render_frame(i, &mut depth, &mut labels, &mut present);
        writer.push(&depth, (!a.no_labels).then_some(&labels[..]), Some(&truth))?;
        if let Some((gap, h1, h2)) = synth.hand_gap_mm(i).filter(|g| g.0 < -CLASH_MM) {
            clashes += 1;
            if deepest.is_none_or(|d| gap < d.0) {
                deepest = Some((gap, i, h1, h2));
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    if let Some((gap, i, h1, h2)) = deepest {
        let id = |h: usize| synth.script.script.hands.get(h).map_or(h as u32, |t| t.id);
        tracing::warn!(
            "{name}: hands {} and {} pass through each other in {clashes} frames ({:.0} mm deep at frame {i}); no camera sees such a scene, and tips there are scored against it",
            id(h1),
            id(h2),
            -gap
        );
    }
    let meta = writer.finish()?;
    let secs = started.elapsed().as_secs_f64();
    outln!(
        "wrote {} frames ({}x{}, {}) to {} in {:.1} s ({:.0} frames/s including PNG encoding)",
        meta.frames,
        meta.width,
        meta.height,
        sensor.kind.name(),
        out.display(),
        secs,
        meta.frames as f64 / secs.max(1e-9)
    );
    Ok(())
}
