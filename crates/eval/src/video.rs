//! Episodes as GIF clips: [`crate::render`]'s palette-indexed frames written through the `gif`
//! crate with one fixed global palette (no quantisation, so encoding stays cheap), and the
//! recording of an episode's scenes with a controller.
//!
//! ```
//! use lanechange_eval::controllers::{Controller, build};
//! use lanechange_eval::env::{EnvConfig, LaneChangeEnv};
//! use lanechange_eval::keys::ControllerKind;
//! use lanechange_eval::render::Layout;
//! use lanechange_eval::video::{Clip, record};
//! let cfg = EnvConfig::default();
//! let mut env = LaneChangeEnv::new(cfg, 3)?;
//! let mut ctrl = build(ControllerKind::Tlacc, &cfg, None)?;
//! let scenes = record(&mut env, ctrl.as_mut(), 3, 5, Some(40))?;
//! let mut bytes = Vec::new();
//! let mut clip = Clip::new(&mut bytes, &Layout::default(), &cfg, 1, 5)?;
//! for s in &scenes {
//!     clip.push_stacked(&[s])?;
//! }
//! clip.finish()?;
//! assert_eq!(&bytes[..6], b"GIF89a");
//! # Ok::<(), lanechange_eval::EvalError>(())
//! ```

use std::borrow::Cow;
use std::io::Write;
use std::path::Path;

use crate::controllers::Controller;
use crate::env::{EnvConfig, LaneChangeEnv};
use crate::error::{Result, invalid};
use crate::render::{Frame, Layout, PALETTE, Scene, render};

/// The largest frame stride a clip takes: at 0.1 s steps, 2 frames a second at the least.
pub const MAX_STRIDE: usize = 5;

fn gif_err(e: gif::EncodingError) -> crate::EvalError {
    invalid("gif", e.to_string())
}

/// The scenes of one episode of `ctrl` on `env` from `seed`: the first, then one every
/// `stride` steps, each with the action about to be applied, up to `max_steps` steps if given.
///
/// # Errors
/// [`crate::EvalError::Invalid`] for a stride outside `1..=MAX_STRIDE`; the environment's and the
/// controller's errors.
pub fn record(
    env: &mut LaneChangeEnv,
    ctrl: &mut dyn Controller,
    seed: u64,
    stride: usize,
    max_steps: Option<usize>,
) -> Result<Vec<Scene>> {
    if !(1..=MAX_STRIDE).contains(&stride) {
        return Err(invalid(
            "stride",
            format!("must be in 1..={MAX_STRIDE}, got {stride}"),
        ));
    }
    let mut obs = env.reset(seed)?;
    ctrl.reset();
    let mut scenes = Vec::new();
    for k in 0.. {
        if max_steps.is_some_and(|m| k >= m) {
            break;
        }
        let a = ctrl.act(&obs)?;
        if k % stride == 0 {
            scenes.push(Scene::capture(env, Some(a))?);
        }
        let s = env.step(a)?;
        obs = s.obs;
        if s.terminated || s.truncated {
            break;
        }
    }
    Ok(scenes)
}

/// A GIF being written: frames of one size, each shown for `stride` simulation steps.
pub struct Clip<W: Write> {
    encoder: gif::Encoder<W>,
    layout: Layout,
    width: u16,
    height: u16,
    delay_cs: u16,
}

impl<W: Write> Clip<W> {
    /// A clip of `panels` stacked panels of the road of `env`, one frame per `stride` steps of
    /// `env.sim.dt`, looping.
    ///
    /// # Errors
    /// [`crate::EvalError::Invalid`] for a bad layout, stride or a frame larger than a GIF holds;
    /// the writer's errors.
    pub fn new(
        writer: W,
        layout: &Layout,
        env: &EnvConfig,
        panels: usize,
        stride: usize,
    ) -> Result<Self> {
        layout.validate()?;
        if !(1..=MAX_STRIDE).contains(&stride) {
            return Err(invalid(
                "stride",
                format!("must be in 1..={MAX_STRIDE}, got {stride}"),
            ));
        }
        let road = env.sim.road;
        let height = layout.height(road.lanes, road.lane_width) as usize * panels.max(1);
        let (Ok(width), Ok(height)) = (u16::try_from(layout.width), u16::try_from(height)) else {
            return Err(invalid("render", "a GIF frame is at most 65535 px a side"));
        };
        let palette: Vec<u8> = PALETTE.iter().flatten().copied().collect();
        let mut encoder = gif::Encoder::new(writer, width, height, &palette).map_err(gif_err)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(gif_err)?;
        let delay_cs = (env.sim.dt * stride as f64 * 100.0).round().max(1.0) as u16;
        Ok(Self {
            encoder,
            layout: *layout,
            width,
            height,
            delay_cs,
        })
    }

    /// Appends one frame.
    ///
    /// # Errors
    /// [`crate::EvalError::Invalid`] for a frame of another size than the clip's.
    pub fn push(&mut self, frame: &Frame) -> Result<()> {
        if (frame.width, frame.height) != (u32::from(self.width), u32::from(self.height)) {
            return Err(invalid(
                "frame",
                format!(
                    "{}x{} in a {}x{} clip",
                    frame.width, frame.height, self.width, self.height
                ),
            ));
        }
        let gif_frame = gif::Frame {
            width: self.width,
            height: self.height,
            delay: self.delay_cs,
            buffer: Cow::Borrowed(&frame.pixels),
            ..gif::Frame::default()
        };
        self.encoder.write_frame(&gif_frame).map_err(gif_err)
    }

    /// Renders `scenes` one above the other and appends them as one frame.
    ///
    /// # Errors
    /// As [`push`](Self::push).
    pub fn push_stacked(&mut self, scenes: &[&Scene]) -> Result<()> {
        let frames: Vec<Frame> = scenes.iter().map(|s| render(s, &self.layout)).collect();
        let refs: Vec<&Frame> = frames.iter().collect();
        self.push(&Frame::stack(&refs)?)
    }

    /// Writes the trailer and hands the writer back.
    ///
    /// # Errors
    /// The writer's errors.
    pub fn finish(self) -> Result<W> {
        self.encoder
            .into_inner()
            .map_err(|e| invalid("gif", e.to_string()))
    }
}

/// Writes a clip of the panels `runs` (each an episode's scenes), stacked in order, into
/// `writer`; a shorter episode holds its last frame until the longest ends. Returns the frames
/// written.
///
/// # Errors
/// As [`Clip::new`] and [`Clip::push`]; [`crate::EvalError::Invalid`] for a panel with no scenes.
pub fn write_clip<W: Write>(
    writer: W,
    layout: &Layout,
    env: &EnvConfig,
    stride: usize,
    runs: &[Vec<Scene>],
) -> Result<usize> {
    if runs.iter().any(Vec::is_empty) || runs.is_empty() {
        return Err(invalid("clip", "every panel needs at least one scene"));
    }
    let mut clip = Clip::new(writer, layout, env, runs.len(), stride)?;
    let frames = runs.iter().map(Vec::len).max().unwrap_or(0);
    for k in 0..frames {
        let row: Vec<&Scene> = runs.iter().map(|r| &r[k.min(r.len() - 1)]).collect();
        clip.push_stacked(&row)?;
    }
    clip.finish()?
        .flush()
        .map_err(|e| invalid("gif", e.to_string()))?;
    Ok(frames)
}

/// Runs each `(label, controller)` of `panels` on the traffic of `seed` under `env` and writes
/// the episodes, stacked in that order, as a GIF at `path` ([`record`], [`write_clip`]). Returns
/// the frames written.
///
/// # Errors
/// [`crate::EvalError::Io`] when the file cannot be written; as [`record`] and [`write_clip`].
pub fn write_episode_clip(
    path: &Path,
    env: &EnvConfig,
    seed: u64,
    stride: usize,
    panels: &mut [(String, Box<dyn Controller>)],
) -> Result<usize> {
    let mut runs = Vec::with_capacity(panels.len());
    for (label, ctrl) in panels.iter_mut() {
        let mut e = LaneChangeEnv::new(*env, seed)?;
        let scenes = record(&mut e, ctrl.as_mut(), seed, stride, None)?;
        runs.push(
            scenes
                .into_iter()
                .map(|s| s.with_label(label.clone()))
                .collect(),
        );
    }
    let io = |source| crate::EvalError::Io {
        path: path.display().to_string(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    write_clip(
        std::io::BufWriter::new(file),
        &Layout::default(),
        env,
        stride,
        &runs,
    )
}
