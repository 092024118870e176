//! Sampler values against hand-computed ones (glTF 2.0 Appendix C), for every interpolation.

use std::sync::Arc;

use super::*;

fn sampler(input: &[f32], output: &[f32], interpolation: Interpolation, width: usize) -> Sampler {
    let s = Sampler { input: input.to_vec(), output: output.to_vec(), interpolation, width };
    s.check().expect("a valid sampler");
    s
}

fn at(s: &Sampler, t: f32, rotation: bool) -> Vec<f32> {
    let mut out = vec![f32::NAN; s.width];
    s.sample(t, rotation, &mut out);
    out
}

fn close(a: &[f32], b: &[f32]) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() < 1e-5, "{a:?} != {b:?}");
    }
}

#[test]
fn step_holds_the_key_at_or_before() {
    let s = sampler(&[0.0, 1.0, 2.0], &[0.0, 10.0, 20.0], Interpolation::Step, 1);
    assert_eq!(at(&s, 0.5, false), [0.0]);
    assert_eq!(at(&s, 0.999, false), [0.0]);
    assert_eq!(at(&s, 1.0, false), [10.0]);
    assert_eq!(at(&s, 1.5, false), [10.0]);
    // Before the first key and after the last: the end values.
    assert_eq!(at(&s, -3.0, false), [0.0]);
    assert_eq!(at(&s, 7.0, false), [20.0]);
}

#[test]
fn linear_interpolates_vectors_with_non_uniform_intervals() {
    let s = sampler(&[1.0, 2.0, 6.0], &[0.0, 0.0, 0.0, 10.0, -2.0, 4.0, 30.0, 2.0, 8.0], Interpolation::Linear, 3);
    close(&at(&s, 1.25, false), &[2.5, -0.5, 1.0]);
    // A quarter of the way through the 4 s interval.
    close(&at(&s, 3.0, false), &[15.0, -1.0, 5.0]);
    close(&at(&s, 0.0, false), &[0.0, 0.0, 0.0]);
    close(&at(&s, 9.0, false), &[30.0, 2.0, 8.0]);
}

#[test]
fn linear_rotation_takes_the_short_way_round() {
    // Identity, then 270° about Z: as 4-vectors more than 90° apart, so the second key is
    // negated (-90° about Z) and halfway is -45° about Z.
    let half = (135f32).to_radians();
    let s = sampler(&[0.0, 1.0], &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, half.sin(), half.cos()], Interpolation::Linear, 4);
    let eighth = (22.5f32).to_radians();
    close(&at(&s, 0.5, true), &[0.0, 0.0, -eighth.sin(), eighth.cos()]);
    // A quarter of the way: -22.5° about Z, on the sphere (not a normalised lerp of the keys).
    let sixteenth = (11.25f32).to_radians();
    close(&at(&s, 0.25, true), &[0.0, 0.0, -sixteenth.sin(), sixteenth.cos()]);
}

#[test]
fn cubic_spline_scales_tangents_by_the_key_interval() {
    // Keys at 0, 1 and 3 (intervals of 1 and 2 s), each (in-tangent, value, out-tangent).
    let s = sampler(
        &[0.0, 1.0, 3.0],
        &[0.0, 0.0, 1.0, /**/ 2.0, 1.0, 2.0, /**/ 4.0, 5.0, 0.0],
        Interpolation::CubicSpline,
        1,
    );
    // s = 0.5 in [0, 1]: 0.5·0 + 0.125·1·1 + 0.5·1 - 0.125·1·2.
    close(&at(&s, 0.5, false), &[0.375]);
    // s = 0.5 in [1, 3], dt = 2: 0.5·1 + 0.125·2·2 + 0.5·5 - 0.125·2·4.
    close(&at(&s, 2.0, false), &[2.5]);
    // s = 0.25 in [1, 3]: h00 = 0.84375, h10 = 0.140625, h01 = 0.15625, h11 = -0.046875.
    close(&at(&s, 1.5, false), &[0.84375 + 0.140625 * 2.0 * 2.0 + 0.15625 * 5.0 - 0.046875 * 2.0 * 4.0]);
    // The keys themselves, and the ends: the values, not the tangents.
    close(&at(&s, 1.0, false), &[1.0]);
    close(&at(&s, -1.0, false), &[0.0]);
    close(&at(&s, 4.0, false), &[5.0]);
}

#[test]
fn cubic_spline_rotations_are_normalised() {
    let q0 = [0.0, 0.0, 0.0, 1.0];
    let q1 = [0.0, (0.5f32).sin(), 0.0, (0.5f32).cos()];
    let zero = [0.0; 4];
    let mut output = Vec::new();
    for q in [q0, q1] {
        output.extend(zero);
        output.extend(q);
        output.extend(zero);
    }
    let s = sampler(&[0.0, 2.0], &output, Interpolation::CubicSpline, 4);
    let q = at(&s, 1.0, true);
    let length = q.iter().map(|c| c * c).sum::<f32>().sqrt();
    assert!((length - 1.0).abs() < 1e-6, "|q| = {length}");
    // With zero tangents halfway is the normalised average: half the 1-radian turn about Y.
    close(&q, &[0.0, (0.25f32).sin(), 0.0, (0.25f32).cos()]);
}

#[test]
fn bad_samplers_are_named() {
    let bad = |input: &[f32], output: &[f32], interpolation| {
        Sampler { input: input.to_vec(), output: output.to_vec(), interpolation, width: 1 }.check().unwrap_err()
    };
    assert!(bad(&[0.0, 1.0, 1.0], &[0.0; 3], Interpolation::Linear).contains("not increasing"));
    assert!(bad(&[0.0, 1.0], &[0.0; 3], Interpolation::Linear).contains("3 output values for 2 keys"));
    assert!(bad(&[0.0, 1.0], &[0.0; 2], Interpolation::CubicSpline).contains("6 are needed"));
    assert!(bad(&[], &[], Interpolation::Step).contains("no keys"));
    assert!(bad(&[0.0, f32::NAN], &[0.0; 2], Interpolation::Step).contains("not finite"));
    // Sampling a bad sampler writes nothing (and does not panic).
    let s = Sampler { input: vec![0.0, 1.0], output: vec![1.0], interpolation: Interpolation::Linear, width: 1 };
    assert!(at(&s, 0.5, false)[0].is_nan());
}

fn player(duration: f32) -> AnimationPlayer {
    let clip = AnimationClip {
        name: Some("walk".into()),
        samplers: vec![sampler(&[0.0, duration], &[0.0, 1.0], Interpolation::Linear, 1)],
        channels: Vec::new(),
        duration,
    };
    AnimationPlayer::new(Arc::from(vec![clip]), Arc::new(AnimationTargets::default()))
}

#[test]
fn players_loop_or_stop_at_the_end() {
    let mut p = player(2.0);
    p.advance(2.5);
    assert!((p.time - 0.5).abs() < 1e-6);
    p.speed = -1.0;
    p.advance(1.0);
    assert!((p.time - 1.5).abs() < 1e-6, "backwards wraps too: {}", p.time);
    let mut once = player(2.0);
    once.looping = false;
    once.advance(3.0);
    assert_eq!((once.time, once.playing), (2.0, false));
    once.advance(1.0);
    assert_eq!(once.time, 2.0, "a stopped player stays");
    assert_eq!(once.find("walk"), Some(0));
    assert_eq!(once.find("0"), Some(0));
    assert_eq!(once.find("1"), None);
    assert_eq!(once.find("run"), None);
}
