//! The serial link's framing against corruption: a million damaged frames,
//! none taken for a message that was not sent. (Garbage inserted in front of
//! a frame, ending in a zero, leaves the frame itself whole behind it: that
//! frame is the message sent, and taking it is right.)

use fprog::link::message::MAX_MESSAGE;
use fprog::link::{encode_frame, Command, FrameReader, Message, RobotMode, State, MAX_WIRE};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_message(rng: &mut ChaCha8Rng) -> Message {
    let six = |rng: &mut ChaCha8Rng| std::array::from_fn(|_| rng.random_range(-3.0..3.0));
    if rng.random_bool(0.5) {
        Message::State(state(six(rng), rng.random_bool(0.3).then(|| six(rng))))
    } else {
        Message::Command(Command {
            q_des: six(rng),
            qd_ff: six(rng),
        })
    }
}

/// A state at `q`, with a new sample `wrench` if any.
fn state(q: [f64; 6], wrench: Option<[f64; 6]>) -> State {
    State {
        q,
        q_link: q,
        q_des: q,
        servo: [0; 6],
        mode: RobotMode::Following,
        wrench,
        fresh: wrench.is_some(),
        round_trip_us: 250,
        saturated: false,
        distances: [0.0; 4],
        distances_len: 0,
    }
}

/// Damages a frame (its ending zero excluded) in one of the ways a serial
/// line does: flipped bits, bytes overwritten, bytes lost, bytes inserted.
fn damage(rng: &mut ChaCha8Rng, frame: &[u8]) -> Vec<u8> {
    let body = &frame[..frame.len() - 1];
    let mut bad = body.to_vec();
    match rng.random_range(0..4) {
        0 => {
            for _ in 0..rng.random_range(1..=8) {
                let bit = rng.random_range(0..bad.len() * 8);
                bad[bit / 8] ^= 1 << (bit % 8);
            }
        }
        1 => {
            for _ in 0..rng.random_range(1..=4) {
                let at = rng.random_range(0..bad.len());
                bad[at] = rng.random();
            }
        }
        2 => {
            let at = rng.random_range(0..bad.len());
            let n = rng.random_range(1..=4).min(bad.len() - at);
            bad.drain(at..at + n);
        }
        _ => {
            let at = rng.random_range(0..=bad.len());
            for _ in 0..rng.random_range(1..=4) {
                bad.insert(at, rng.random());
            }
        }
    }
    bad.push(0);
    bad
}

#[test]
fn a_million_corrupted_frames_none_accepted() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let mut reader = FrameReader::new();
    let (mut damaged, mut accepted, mut sent_intact, mut resynced) = (0u32, 0u32, 0u32, 0u32);
    let mut payload = [0u8; MAX_MESSAGE];
    let mut wire = [0u8; MAX_WIRE];
    while damaged < 1_000_000 {
        let message = random_message(&mut rng);
        let n = message.encode(damaged, &mut payload);
        let len = encode_frame(&payload[..n], &mut wire);
        let bad = damage(&mut rng, &wire[..len]);
        if bad == wire[..len] {
            continue; // the damage undid itself (a bit flipped twice)
        }
        damaged += 1;
        for &b in &bad {
            if let Some(Ok(p)) = reader.push(b) {
                match Message::decode(p) {
                    Ok(got) if got == (damaged - 1, message) => resynced += 1,
                    Ok(_) => accepted += 1,
                    Err(_) => {}
                }
            }
        }
        // Every tenth frame an intact one follows: the reader has found its
        // place again after the damage.
        if damaged % 10 == 0 {
            let mut got = None;
            for &b in &wire[..len] {
                if let Some(Ok(p)) = reader.push(b) {
                    got = Some(Message::decode(p));
                }
            }
            assert_eq!(got, Some(Ok((damaged - 1, message))));
            sent_intact += 1;
        }
    }
    assert_eq!(sent_intact, 100_000);
    assert_eq!(accepted, 0, "damaged frames taken for messages");
    // Only garbage ending in a zero inserted before the frame leaves it
    // whole: a small share of the insertions.
    assert!(resynced < 50_000, "{resynced} frames came through whole");
}

/// The frame sizes `docs/link.md` gives, and the line rates computed from
/// them.
#[test]
fn frames_have_the_documented_sizes() {
    use fprog::link::{Clock, Hello, SensorTiming};
    let hello = Message::Hello(Hello {
        model: 2,
        joints: 6,
        sensor: Some(SensorTiming {
            period: 0.007,
            delay: 0.01,
        }),
        distances: 0,
        delay_cycles: 1,
        clock: Clock::Robot,
        cycle: 0.002,
        ranges: [[-1.0, 1.0]; 6],
        speeds: [1.0; 6],
    });
    let command = Message::Command(Command {
        q_des: [0.5; 6],
        qd_ff: [0.0; 6],
    });
    let wire = |m: Message| {
        let mut payload = [0u8; MAX_MESSAGE];
        let n = m.encode(1, &mut payload);
        encode_frame(&payload[..n], &mut [0u8; MAX_WIRE])
    };
    let bare = Message::State(state([0.5; 6], None));
    let sampled = Message::State(state([0.5; 6], Some([1.0; 6])));
    assert_eq!(
        [
            wire(hello),
            wire(bare),
            wire(sampled),
            wire(command),
            wire(Message::Bye)
        ],
        [186, 166, 214, 108, 12]
    );
    // 8N1: ten bits a byte. A state with a sample and its command in
    // sequence at 2 Mbaud: 1.61 ms of a 2 ms cycle.
    let seconds = (wire(sampled) + wire(command)) as f64 * 10.0 / 2e6;
    assert!((seconds - 1.61e-3).abs() < 1e-9, "{seconds}");
}
