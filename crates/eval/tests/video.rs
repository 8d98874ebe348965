//! The clips `trace --video` and `compare` write (issue 29): a GIF that decodes, with one frame
//! per `stride` steps of the episode, and the ego at the pixel rows of its lane.

use lanechange_eval::controllers::build;
use lanechange_eval::env::{EnvConfig, LaneChangeEnv};
use lanechange_eval::keys::ControllerKind;
use lanechange_eval::render::{Colour, Layout};
use lanechange_eval::video::{record, write_clip};
use traffic_sim::StartProtocol;

/// Decoded frames: `(width, height, palette indices)`.
fn decode(bytes: &[u8]) -> Vec<(u16, u16, Vec<u8>)> {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts.read_info(bytes).expect("a GIF");
    let mut frames = Vec::new();
    while let Some(f) = dec.read_next_frame().expect("a frame") {
        frames.push((f.width, f.height, f.buffer.to_vec()));
    }
    frames
}

/// Rows holding an ego-coloured pixel.
fn ego_rows(width: u16, pixels: &[u8]) -> Vec<usize> {
    let w = usize::from(width);
    (0..pixels.len() / w)
        .filter(|&y| pixels[y * w..(y + 1) * w].contains(&(Colour::Ego as u8)))
        .collect()
}

#[test]
fn a_clip_has_a_frame_per_stride_and_the_ego_in_its_lane() {
    let mut cfg = EnvConfig::default();
    cfg.scenario.start = StartProtocol::Typical;
    let seed = 3_123_621_641_968;
    let (stride, steps) = (3, 200);
    let mut env = LaneChangeEnv::new(cfg, seed).unwrap();
    let mut ctrl = build(ControllerKind::Tlacc, &cfg, None).unwrap();
    let scenes = record(&mut env, ctrl.as_mut(), seed, stride, Some(steps)).unwrap();
    // Steps 0, 3, ..., 198: ceil(200 / 3) = 67 frames.
    assert_eq!(scenes.len(), 67);
    let mut bytes = Vec::new();
    let written = write_clip(
        &mut bytes,
        &Layout::default(),
        &cfg,
        stride,
        std::slice::from_ref(&scenes),
    )
    .unwrap();
    assert_eq!(written, 67);
    let frames = decode(&bytes);
    assert_eq!(frames.len(), 67);
    // 12 px readout, 6 px verge, two 3.2 m lanes at 5 px/m (16 px), 6 px verge: 56 px high.
    // Lane 0 (the right lane, at the bottom) is centred on row 42, lane 1 on row 26; the ego is
    // 1.8 m (9 px) wide: rows 38-46 in lane 0, 22-30 in lane 1.
    for ((w, h, pixels), scene) in frames.iter().zip(&scenes) {
        assert_eq!((*w, *h), (640, 56));
        let rows = ego_rows(*w, pixels);
        let expected: Vec<usize> = match scene.ego.lane {
            0 => (38..=46).collect(),
            _ => (22..=30).collect(),
        };
        assert_eq!(
            rows, expected,
            "ego in lane {} at t = {}",
            scene.ego.lane, scene.time
        );
    }
    // The same episode gives the same bytes.
    let mut again = Vec::new();
    write_clip(&mut again, &Layout::default(), &cfg, stride, &[scenes]).unwrap();
    assert_eq!(bytes, again);
}

#[test]
fn two_panels_stack_and_a_bad_stride_is_refused() {
    let cfg = EnvConfig::default();
    let mut env = LaneChangeEnv::new(cfg, 5).unwrap();
    let mut ctrl = build(ControllerKind::Acc, &cfg, None).unwrap();
    let a = record(&mut env, ctrl.as_mut(), 5, 5, Some(20)).unwrap();
    let b = record(&mut env, ctrl.as_mut(), 5, 5, Some(10)).unwrap();
    let mut bytes = Vec::new();
    // The shorter panel holds its last frame: 4 frames of 112 px.
    assert_eq!(
        write_clip(&mut bytes, &Layout::default(), &cfg, 5, &[a, b]).unwrap(),
        4
    );
    let frames = decode(&bytes);
    assert_eq!(frames.len(), 4);
    assert!(frames.iter().all(|(w, h, _)| (*w, *h) == (640, 112)));
    let err = record(&mut env, ctrl.as_mut(), 5, 6, None).unwrap_err();
    assert!(err.to_string().contains("stride"), "{err}");
}
