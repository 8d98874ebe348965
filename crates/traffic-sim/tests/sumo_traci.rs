//! The TraCI decoder on hand-built and random bytes: framing as computed by hand, typed errors for
//! malformed or truncated replies, and never a panic.
#![cfg(feature = "sumo")]

use proptest::prelude::*;
use traffic_sim::SimError;
use traffic_sim::sumo::traci::{Batch, Expect, Value, cmd, decode_replies, var};

/// `[len][cmd][result][string description]`.
fn status(command: u8, result: u8, text: &str) -> Vec<u8> {
    let mut m = vec![(7 + text.len()) as u8, command, result];
    m.extend_from_slice(&(text.len() as i32).to_be_bytes());
    m.extend_from_slice(text.as_bytes());
    m
}

/// A leader reply: status, then `[len][0xb4][0x68]["ego"][compound 2][string id][double d]`.
fn leader_reply(id: &str, d: f64) -> Vec<u8> {
    let mut body = vec![
        0xb4,
        var::LEADER,
        0,
        0,
        0,
        3,
        b'e',
        b'g',
        b'o',
        0x0f,
        0,
        0,
        0,
        2,
        0x0c,
    ];
    body.extend_from_slice(&(id.len() as i32).to_be_bytes());
    body.extend_from_slice(id.as_bytes());
    body.push(0x0b);
    body.extend_from_slice(&d.to_be_bytes());
    let mut m = status(cmd::GET_VEHICLE, 0, "");
    m.push((body.len() + 1) as u8);
    m.extend_from_slice(&body);
    m
}

/// A step reply with one simulation subscription of the arrived list `["a"]`.
fn step_reply() -> Vec<u8> {
    let mut m = status(cmd::SIMSTEP, 0, "");
    m.extend_from_slice(&1i32.to_be_bytes());
    // [0][i32 len][0xeb][string ""][1 var][0x7a][OK][stringlist ["a"]]
    let mut sub = vec![
        0xeb,
        0,
        0,
        0,
        0,
        1,
        var::ARRIVED_IDS,
        0x00,
        0x0e,
        0,
        0,
        0,
        1,
    ];
    sub.extend_from_slice(&1i32.to_be_bytes());
    sub.push(b'a');
    m.push(0);
    m.extend_from_slice(&((sub.len() + 5) as i32).to_be_bytes());
    m.extend_from_slice(&sub);
    m
}

const LEADER: Expect = Expect::Get {
    cmd: cmd::GET_VEHICLE,
    var: var::LEADER,
};

#[test]
fn set_speed_message_by_hand() {
    let mut b = Batch::new();
    b.set_speed("v1", 12.5);
    // Command: len byte 1 + id 1 + var 1 + i32 4 + "v1" 2 + type 1 + f64 8 = 18; message 4 + 18.
    // [i32 22][len 18][0xc4][0x40][i32 2]"v1"[0x0b][12.5]
    let mut want = vec![0, 0, 0, 22, 18, 0xc4, 0x40, 0, 0, 0, 2, b'v', b'1', 0x0b];
    want.extend_from_slice(&12.5f64.to_be_bytes());
    assert_eq!(b.message(), want);
}

#[test]
fn change_lane_message_by_hand() {
    let mut b = Batch::new();
    b.change_lane("e", 1, 0.1);
    // [len][0xc4][0x13][i32 1]"e"[0x0f][i32 2][0x08][1][0x0b][0.1]
    let mut cmd_bytes = vec![
        0xc4, 0x13, 0, 0, 0, 1, b'e', 0x0f, 0, 0, 0, 2, 0x08, 1, 0x0b,
    ];
    cmd_bytes.extend_from_slice(&0.1f64.to_be_bytes());
    // 23 bytes after the length byte: command length 24, message 28.
    assert_eq!(cmd_bytes.len(), 23);
    let mut want = vec![0, 0, 0, 28, 24];
    want.extend_from_slice(&cmd_bytes);
    assert_eq!(b.message(), want);
}

#[test]
fn decodes_leader_step_and_error_in_one_message() {
    let mut m = leader_reply("flow.3", 17.5);
    m.extend(status(cmd::SET_VEHICLE, 0xff, "Vehicle 'x' is not known"));
    m.extend(step_reply());
    let expects = [LEADER, Expect::Status(cmd::SET_VEHICLE), Expect::SimStep];
    let out = decode_replies(&[&m], &expects).unwrap();
    assert_eq!(out[0], Ok(Value::Pair(Some(("flow.3".into(), 17.5)))));
    assert!(matches!(
        &out[1],
        Err(SimError::Traci { command: 0xc4, status: "error", message }) if message.contains("not known")
    ));
    match &out[2] {
        Ok(Value::Subscriptions(s)) => {
            assert_eq!(s.len(), 1);
            assert_eq!(s[0].command, cmd::SUBSCRIBE_SIM);
            assert_eq!(
                s[0].vars,
                vec![(var::ARRIVED_IDS, Ok(Value::StrList(vec!["a".into()])))]
            );
        }
        other => panic!("{other:?}"),
    }
    // No leader is ("", -1).
    let none = leader_reply("", -1.0);
    assert_eq!(
        decode_replies(&[&none], &[LEADER]).unwrap(),
        vec![Ok(Value::Pair(None))]
    );
}

#[test]
fn every_truncation_is_a_typed_error() {
    let mut m = leader_reply("flow.3", 17.5);
    m.extend(step_reply());
    let expects = [LEADER, Expect::SimStep];
    assert!(decode_replies(&[&m], &expects).is_ok());
    for cut in 0..m.len() {
        match decode_replies(&[&m[..cut]], &expects) {
            Err(SimError::TraciProtocol(_)) => {}
            other => panic!("cut at {cut}: {other:?}"),
        }
    }
    // Trailing garbage is rejected too.
    let mut long = m.clone();
    long.push(0);
    assert!(matches!(
        decode_replies(&[&long], &expects),
        Err(SimError::TraciProtocol(_))
    ));
}

fn any_expect() -> impl Strategy<Value = Expect> {
    prop_oneof![
        Just(Expect::SimStep),
        Just(Expect::Version),
        Just(Expect::Status(cmd::SET_VEHICLE)),
        Just(Expect::Subscribe(cmd::SUBSCRIBE_VEHICLE)),
        Just(Expect::Subscribe(cmd::SUBSCRIBE_VEHICLE_CONTEXT)),
        prop::sample::select(vec![
            var::LEADER,
            var::FOLLOWER,
            var::NEIGHBORS,
            var::SPEED,
            var::ID_LIST,
            var::COLLISIONS
        ])
        .prop_map(|v| Expect::Get {
            cmd: if v == var::COLLISIONS {
                cmd::GET_SIM
            } else {
                cmd::GET_VEHICLE
            },
            var: v
        }),
    ]
}

proptest! {
    #[test]
    fn random_bytes_never_panic(
        bytes in prop::collection::vec(any::<u8>(), 0..512),
        expects in prop::collection::vec(any_expect(), 1..6),
    ) {
        let _ = decode_replies(&[&bytes], &expects);
    }

    #[test]
    fn mutated_valid_replies_never_panic(
        flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let mut m = leader_reply("flow.3", 17.5);
        m.extend(step_reply());
        for (i, b) in flips {
            let at = i.index(m.len());
            m[at] = b;
        }
        let end = cut.index(m.len() + 1);
        let _ = decode_replies(&[&m[..end]], &[LEADER, Expect::SimStep]);
    }
}
