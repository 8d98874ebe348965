//! A top-down view of the road around the ego, drawn into palette-indexed frames: lanes and
//! markings, every vehicle to scale coloured by its role (the ego, its leader, the slow leader
//! placed at the start, the others), the ego's lane-change decision, and a readout of the time,
//! speed and acceleration. Pure Rust and deterministic: the same episode gives the same pixels.
//! [`crate::video`] encodes frames as a GIF; [`Frame::rgb`] gives the `height x width x 3` bytes
//! Gymnasium's `rgb_array` returns.
//!
//! ```
//! use lanechange_eval::env::{EnvConfig, LaneChangeEnv};
//! use lanechange_eval::render::{Layout, Scene, render};
//! let mut env = LaneChangeEnv::new(EnvConfig::default(), 7)?;
//! let scene = Scene::capture(&mut env, None)?;
//! let frame = render(&scene, &Layout::default());
//! assert_eq!(frame.pixels.len(), (frame.width * frame.height) as usize);
//! assert_eq!(frame.rgb().len(), 3 * frame.pixels.len());
//! # Ok::<(), lanechange_eval::EvalError>(())
//! ```

use traffic_sim::{VehicleId, VehicleState};

use crate::env::{Action, LaneChangeEnv};
use crate::error::{Result, invalid};

/// The colours of a frame, by palette index ([`PALETTE`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Colour {
    /// Off the road.
    Verge = 0,
    /// The carriageway.
    Road = 1,
    /// Lane markings and road edges.
    Marking = 2,
    /// The ego.
    Ego = 3,
    /// The ego's leader in its own lane.
    Leader = 4,
    /// The slow leader placed ahead of the ego at the start (the episode's initial leader).
    SlowLeader = 5,
    /// Every other vehicle.
    Other = 6,
    /// The readout's background.
    Panel = 7,
    /// The readout's text.
    Text = 8,
    /// The lane-change request: the marker beside the ego and the word in the readout.
    Change = 9,
}

/// RGB of each [`Colour`], in index order; a GIF's global palette.
pub const PALETTE: [[u8; 3]; 10] = [
    [74, 112, 66],
    [92, 92, 96],
    [236, 236, 236],
    [40, 150, 255],
    [255, 160, 20],
    [220, 40, 40],
    [190, 190, 196],
    [24, 24, 28],
    [240, 240, 240],
    [255, 226, 0],
];

/// Vehicle width drawn, m (the simulator is one-dimensional within a lane; SUMO's default
/// passenger car is 1.8 m wide).
pub const VEHICLE_WIDTH_M: f64 = 1.8;

/// The window a frame shows, and its scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Frame width, px.
    pub width: u32,
    /// Scale, px per m (both axes: vehicles and lanes are to scale).
    pub px_per_m: f64,
    /// Road shown behind the ego's front bumper, m (the window follows the ego).
    pub behind_m: f64,
    /// Height of the readout row above the road, px.
    pub readout_px: u32,
    /// Verge drawn above and below the road, px.
    pub verge_px: u32,
}

impl Default for Layout {
    /// 640 px for 128 m of road at 5 px/m, the ego's front 40 m from the left edge.
    fn default() -> Self {
        Self {
            width: 640,
            px_per_m: 5.0,
            behind_m: 40.0,
            readout_px: 12,
            verge_px: 6,
        }
    }
}

impl Layout {
    /// Checks that the window is drawable.
    ///
    /// # Errors
    /// [`crate::EvalError::Invalid`] naming the field for a zero width, a non-positive or
    /// non-finite scale, or a negative `behind_m`.
    pub fn validate(&self) -> Result<()> {
        if self.width == 0 || self.width > 8192 {
            return Err(invalid(
                "render.width",
                format!("must be in 1..=8192, got {}", self.width),
            ));
        }
        if !(self.px_per_m.is_finite() && self.px_per_m > 0.0 && self.px_per_m <= 100.0) {
            return Err(invalid(
                "render.px_per_m",
                format!("must be in (0, 100], got {}", self.px_per_m),
            ));
        }
        if !(self.behind_m.is_finite() && self.behind_m >= 0.0) {
            return Err(invalid(
                "render.behind_m",
                format!("must be finite and >= 0, got {}", self.behind_m),
            ));
        }
        Ok(())
    }

    /// Height of a lane, px.
    pub fn lane_px(&self, lane_width_m: f64) -> u32 {
        (lane_width_m * self.px_per_m).round() as u32
    }

    /// Frame height for a road of `lanes` lanes `lane_width_m` wide, px.
    pub fn height(&self, lanes: usize, lane_width_m: f64) -> u32 {
        self.readout_px + 2 * self.verge_px + lanes as u32 * self.lane_px(lane_width_m)
    }

    /// The pixel row of the centre of `lane` (lane 0, the rightmost, at the bottom).
    pub fn lane_centre_row(&self, lane: usize, lanes: usize, lane_width_m: f64) -> f64 {
        let lane_px = f64::from(self.lane_px(lane_width_m));
        let road_top = f64::from(self.readout_px + self.verge_px);
        road_top + ((lanes - 1 - lane) as f64 + 0.5) * lane_px
    }
}

/// What one frame shows: the road and every vehicle at one moment of an episode.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Simulation time since the ego appeared, s.
    pub time: f64,
    /// The ego.
    pub ego: VehicleState,
    /// Every vehicle on the road (the ego included).
    pub vehicles: Vec<VehicleState>,
    /// The ego's leader in its own lane, if any.
    pub leader: Option<VehicleId>,
    /// The episode's initial leader (the placed slow leader under the typical start).
    pub slow_leader: Option<VehicleId>,
    /// The action about to be applied, if known (its lane-change request and acceleration).
    pub action: Option<Action>,
    /// Lanes on the road.
    pub lanes: usize,
    /// Lane width, m.
    pub lane_width: f64,
    /// Road length, m.
    pub road_length: f64,
    /// A label for the readout (the controller's name), empty for none.
    pub label: String,
}

impl Scene {
    /// The scene of `env` as it stands, with the action about to be applied if given.
    ///
    /// # Errors
    /// [`crate::EvalError::Sim`] when the backend cannot list its vehicles (SUMO's, today).
    pub fn capture(env: &mut LaneChangeEnv, action: Option<Action>) -> Result<Self> {
        let road = env.config().sim.road;
        let slow_leader = env.initial_leader();
        let ep = env.episode_mut();
        let time = ep.elapsed();
        let ego = ep.ego()?;
        let leader = ep.neighbours()?.own.leader.id;
        let vehicles = ep.all_vehicles()?;
        Ok(Self {
            time,
            ego,
            vehicles,
            leader,
            slow_leader,
            action,
            lanes: road.lanes,
            lane_width: road.lane_width,
            road_length: road.length,
            label: String::new(),
        })
    }

    /// The scene with `label` in its readout.
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }
}

/// One rendered frame: palette indices ([`PALETTE`]), row-major, `width * height` of them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// One palette index per pixel, row-major from the top left.
    pub pixels: Vec<u8>,
}

impl Frame {
    fn new(width: u32, height: u32, fill: Colour) -> Self {
        Self {
            width,
            height,
            pixels: vec![fill as u8; (width * height) as usize],
        }
    }

    /// The frame as RGB bytes, row-major `height x width x 3` (Gymnasium's `rgb_array`).
    pub fn rgb(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|&i| PALETTE[usize::from(i)])
            .collect()
    }

    /// The frames one above the other (their widths must agree).
    ///
    /// # Errors
    /// [`crate::EvalError::Invalid`] for no frames or frames of different widths.
    pub fn stack(frames: &[&Frame]) -> Result<Frame> {
        let Some(first) = frames.first() else {
            return Err(invalid("frames", "nothing to stack"));
        };
        if frames.iter().any(|f| f.width != first.width) {
            return Err(invalid("frames", "stacked frames need one width"));
        }
        let mut pixels = Vec::with_capacity(frames.iter().map(|f| f.pixels.len()).sum());
        for f in frames {
            pixels.extend_from_slice(&f.pixels);
        }
        Ok(Frame {
            width: first.width,
            height: frames.iter().map(|f| f.height).sum(),
            pixels,
        })
    }

    /// Fills the rectangle `[x0, x1) x [y0, y1)` (clipped to the frame).
    fn fill(&mut self, x0: f64, x1: f64, y0: f64, y1: f64, c: Colour) {
        let clip = |v: f64, hi: u32| v.round().clamp(0.0, f64::from(hi)) as u32;
        let (x0, x1) = (clip(x0, self.width), clip(x1, self.width));
        let (y0, y1) = (clip(y0, self.height), clip(y1, self.height));
        for y in y0..y1 {
            let row = (y * self.width) as usize;
            self.pixels[row + x0 as usize..row + x1 as usize].fill(c as u8);
        }
    }

    /// Writes `text` in the 8x8 font with its top left at `(x, y)`; returns the x after it.
    fn text(&mut self, x: u32, y: u32, text: &str, c: Colour) -> u32 {
        let mut x = x;
        for ch in text.chars() {
            let glyph = font8x8::legacy::BASIC_LEGACY
                .get(ch as usize)
                .copied()
                .unwrap_or([0; 8]);
            for (dy, bits) in glyph.iter().enumerate() {
                for dx in 0..8u32 {
                    let (px, py) = (x + dx, y + dy as u32);
                    if bits >> dx & 1 == 1 && px < self.width && py < self.height {
                        self.pixels[(py * self.width + px) as usize] = c as u8;
                    }
                }
            }
            x += 8;
        }
        x
    }
}

/// Draws `scene` into a frame of [`Layout::width`] x [`Layout::height`] pixels.
pub fn render(scene: &Scene, layout: &Layout) -> Frame {
    let lane_px = f64::from(layout.lane_px(scene.lane_width));
    let height = layout.height(scene.lanes, scene.lane_width);
    let mut f = Frame::new(layout.width, height, Colour::Verge);
    let s = layout.px_per_m;
    // Road coordinate (m) to pixel column: the ego's front bumper sits `behind_m` from the left.
    let left_m = scene.ego.pos - layout.behind_m;
    let col = |x_m: f64| (x_m - left_m) * s;
    let road_top = f64::from(layout.readout_px + layout.verge_px);
    let road_bottom = road_top + scene.lanes as f64 * lane_px;
    f.fill(
        col(0.0),
        col(scene.road_length),
        road_top,
        road_bottom,
        Colour::Road,
    );
    // Edges, solid; lane boundaries, dashed 3 m in 9 m of road (they move with the traffic).
    let (x0, x1) = (col(0.0).max(0.0), col(scene.road_length));
    for y in [road_top, road_bottom - 1.0] {
        f.fill(x0, x1, y, y + 1.0, Colour::Marking);
    }
    let first_dash = (left_m / 9.0).floor() * 9.0;
    let right_m = left_m + f64::from(layout.width) / s;
    for k in 1..scene.lanes {
        let y = road_top + k as f64 * lane_px;
        let mut m = first_dash.max(0.0);
        while m < right_m.min(scene.road_length) {
            f.fill(col(m), col(m + 3.0), y - 0.5, y + 0.5, Colour::Marking);
            m += 9.0;
        }
    }
    let half_w = 0.5 * VEHICLE_WIDTH_M * s;
    let vehicle = |f: &mut Frame, v: &VehicleState, role: Colour| {
        let yc = layout.lane_centre_row(v.lane, scene.lanes, scene.lane_width);
        f.fill(
            col(v.pos - v.length),
            col(v.pos),
            yc - half_w,
            yc + half_w,
            role,
        );
    };
    for v in &scene.vehicles {
        let role = if v.id == scene.ego.id {
            Colour::Ego
        } else if Some(v.id) == scene.slow_leader {
            Colour::SlowLeader
        } else if Some(v.id) == scene.leader {
            Colour::Leader
        } else {
            Colour::Other
        };
        // The ego is drawn last, on top.
        if role == Colour::Ego {
            continue;
        }
        vehicle(&mut f, v, role);
    }
    let ego = &scene.ego;
    vehicle(&mut f, ego, Colour::Ego);
    let yc = layout.lane_centre_row(ego.lane, scene.lanes, scene.lane_width);
    let change = scene.action.is_some_and(|a| a.change_lane);
    if change {
        // A marker on the side of the lane the ego asks for (the other lane: left if any).
        let up = ego.lane + 1 < scene.lanes;
        let y = if up { yc - half_w - 2.0 } else { yc + half_w };
        f.fill(
            col(ego.pos - ego.length),
            col(ego.pos),
            y,
            y + 2.0,
            Colour::Change,
        );
    }
    f.fill(
        0.0,
        f64::from(layout.width),
        0.0,
        f64::from(layout.readout_px),
        Colour::Panel,
    );
    let mut x = 2;
    if !scene.label.is_empty() {
        x = f.text(x, 2, &scene.label, Colour::Text) + 8;
    }
    let accel = scene.action.map_or(ego.accel, |a| a.accel);
    let readout = format!(
        "t {:5.1} s  v {:5.2} m/s  a {:+5.2} m/s2  ",
        scene.time, ego.speed, accel
    );
    x = f.text(x, 2, &readout, Colour::Text);
    if scene.action.is_some() {
        let (word, c) = if change {
            ("CHANGE", Colour::Change)
        } else {
            ("keep", Colour::Text)
        };
        f.text(x, 2, word, c);
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use traffic_sim::Control;

    fn car(id: VehicleId, lane: usize, pos: f64) -> VehicleState {
        VehicleState {
            id,
            lane,
            pos,
            speed: 13.0,
            accel: 0.0,
            jerk: 0.0,
            length: 5.0,
            max_speed: 13.89,
            lateral: 0.0,
            control: Control::Model,
        }
    }

    fn scene() -> Scene {
        let ego = car(1, 0, 300.0);
        Scene {
            time: 1.0,
            ego,
            vehicles: vec![ego, car(2, 0, 330.0), car(3, 1, 290.0)],
            leader: Some(2),
            slow_leader: Some(2),
            action: Some(Action {
                accel: 0.5,
                change_lane: true,
            }),
            lanes: 2,
            lane_width: 3.2,
            road_length: 1000.0,
            label: "tlacc".into(),
        }
    }

    #[test]
    fn vehicles_sit_to_scale_where_the_layout_puts_them() {
        let layout = Layout::default();
        let f = render(&scene(), &layout);
        // 12 px readout + 2 x 6 px verge + 2 lanes of 3.2 m at 5 px/m (16 px each).
        assert_eq!((f.width, f.height), (640, 56));
        let at = |x: u32, y: u32| f.pixels[(y * f.width + x) as usize];
        // The ego's front is 40 m from the left: columns 175..200 (5 m), lane 0's centre at
        // row 12 + 6 + 16 + 8 = 42, 4.5 px either side.
        assert_eq!(at(190, 42), Colour::Ego as u8);
        assert_eq!(at(190, 38), Colour::Ego as u8);
        assert_eq!(at(190, 46), Colour::Ego as u8);
        assert_ne!(at(190, 36), Colour::Ego as u8);
        assert_ne!(at(201, 42), Colour::Ego as u8);
        // The slow leader 30 m ahead: columns 325..350 in the same lane.
        assert_eq!(at(340, 42), Colour::SlowLeader as u8);
        // The car in lane 1, 10 m behind: columns 125..150, row 26.
        assert_eq!(at(140, 26), Colour::Other as u8);
        // The change request: a marker above the ego (towards lane 1).
        assert_eq!(at(190, 36), Colour::Change as u8);
        assert_eq!(
            f,
            render(&scene(), &layout),
            "the same scene, the same pixels"
        );
    }

    #[test]
    fn bad_layouts_name_their_field() {
        let l = Layout {
            px_per_m: f64::NAN,
            ..Layout::default()
        };
        assert!(l.validate().unwrap_err().to_string().contains("px_per_m"));
        let l = Layout {
            width: 0,
            ..Layout::default()
        };
        assert!(l.validate().unwrap_err().to_string().contains("width"));
    }
}
