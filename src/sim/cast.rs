//! The performers of a scene of real motion (`Scenario::acts`): each one's
//! body, heading and clips drawn from the seed, and their spacing. People
//! do not walk through one another: a performer whose drawn motion would
//! take their hips within [`MIN_GAP_M`] of someone placed before them, at
//! the same instant, is drawn again (other clips, pieces and heading; the
//! same body), up to [`TRIES`] times, keeping the draw that stays farthest
//! away; while two people still meet, the whole cast is drawn again so,
//! up to [`ROUNDS`] times, and the round whose nearest two are farthest
//! apart is kept. Without this the street's performers, who go round
//! spots a metre or two apart, came within 0.6 m of one another in 47 of
//! 48 seeds (down to 0.02 m), which no tracker can tell apart and no
//! street shows.
//!
//! The first round draws every body and first draw from the scene's
//! stream in the order it always did, and redraws from their own
//! streams: where that round keeps everyone clear, only the performers
//! drawn again differ from the scene before the rule, and a scene whose
//! people never met is unchanged.

use super::clips::{self, Class, Part};
use super::performer::{Performer, Steer};
use super::scene::normal;
use super::{Act, FPS};
use crate::body::BodyDims;
use crate::camera::Floor;
use crate::coco;
use glam::{DVec2, DVec3};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// How near two performers' hips may come, m: side by side, shoulders
/// nearly touching.
pub(super) const MIN_GAP_M: f64 = 0.6;

/// Draws of one performer's motion tried in a round before the farthest
/// is kept.
const TRIES: u64 = 16;

/// Rounds of placing the whole cast again (the same bodies, other draws)
/// while two people still come nearer than MIN_GAP_M.
const ROUNDS: u64 = 8;

/// The longest piece of a clip a performer plays before steering again, s.
const PIECE_S: f64 = 2.5;

/// One performer placed in a scene.
pub(super) struct Cast {
    pub performer: Performer,
    pub stature: f64,
    pub class: Class,
}

/// The performers of `acts`, clips from `part`, for a scene of `duration`
/// s on `floor`: bodies, headings and first draws from `rng` (the scene's
/// people stream), redraws from streams of `seed`.
pub(super) fn cast(
    acts: &[Act],
    part: Part,
    duration: f64,
    floor: &Floor,
    seed: u64,
    rng: &mut SmallRng,
) -> Vec<Cast> {
    let mut bodies = Vec::with_capacity(acts.len());
    let mut best: Option<(f64, Vec<Performer>)> = None;
    for round in 0..ROUNDS {
        let (near, performers) =
            spaced(acts, &mut bodies, part, duration, floor, (seed, round), rng);
        if best.as_ref().is_none_or(|(b, _)| near > *b) {
            best = Some((near, performers));
        }
        if near >= MIN_GAP_M {
            break;
        }
    }
    let (_, performers) = best.expect("one round at least");
    (performers.into_iter().zip(acts).zip(bodies))
        .map(|((performer, act), dims)| Cast {
            performer,
            stature: dims.stature,
            class: act.class,
        })
        .collect()
}

/// One round of placing `acts` performed by `bodies`, each performer kept
/// clear of those before them where one of TRIES draws does so, else the
/// draw that comes least near: the nearest any two come, m, and the
/// performers. Round 0 draws each body and its first draw from `rng`, in
/// the order the scene's stream always gave them; the other draws come
/// from streams of `seed` and the round.
fn spaced(
    acts: &[Act],
    bodies: &mut Vec<BodyDims>,
    part: Part,
    duration: f64,
    floor: &Floor,
    (seed, round): (u64, u64),
    rng: &mut SmallRng,
) -> (f64, Vec<Performer>) {
    let frames = (duration * FPS).round() as usize;
    let mut placed: Vec<Vec<Option<DVec3>>> = Vec::new();
    let (mut performers, mut near) = (Vec::new(), f64::INFINITY);
    for (k, act) in acts.iter().enumerate() {
        if bodies.len() == k {
            bodies.push(body(rng));
        }
        let dims = &bodies[k];
        let mut best: Option<(f64, Performer, Vec<Option<DVec3>>)> = None;
        for attempt in 0..TRIES {
            let p = match (round, attempt) {
                (0, 0) => draw(act, part, duration, dims, rng),
                _ => {
                    let n = (round * acts.len() as u64 + k as u64) * TRIES + attempt;
                    draw(
                        act,
                        part,
                        duration,
                        dims,
                        &mut SmallRng::seed_from_u64(redraw_seed(seed, n)),
                    )
                }
            };
            let h = hips(&p, floor, frames);
            let g = gap(&h, &placed);
            if best.as_ref().is_none_or(|(b, ..)| g > *b) {
                best = Some((g, p, h));
            }
            if g >= MIN_GAP_M {
                break;
            }
        }
        let (g, p, h) = best.expect("one draw at least");
        near = near.min(g);
        placed.push(h);
        performers.push(p);
    }
    (near, performers)
}

/// A performer's body: the tables at a stature of 1.55-1.95 m, segments 5
/// % off them (1 SD, as people are), breadths and the head 7 %.
fn body(rng: &mut SmallRng) -> BodyDims {
    let sd = [0.05, 0.05, 0.05, 0.05, 0.05, 0.07, 0.07, 0.07];
    let f = sd.map(|s: f64| (1.0 + s * normal(rng)).clamp(1.0 - 2.5 * s, 1.0 + 2.5 * s));
    BodyDims::from_stature(rng.random_range(1.55..1.95)).scaled(&f)
}

/// `act` performed by `dims`: a heading 30 degrees either side of the
/// act's, then pieces of at most PIECE_S from a random point of a random
/// clip of `part` (the steering acts between pieces, so a dancer's leaps
/// do not carry them out of the scene, and two seeds differ even on a
/// one-clip pool).
fn draw(act: &Act, part: Part, duration: f64, dims: &BodyDims, rng: &mut SmallRng) -> Performer {
    let pool = clips::of(act.class, part);
    let yaw = (act.yaw_deg + rng.random_range(-30.0..30.0)).to_radians();
    let steer = Steer {
        spot: DVec2::new(act.spot.0, act.spot.1),
        radius: act.radius,
        max_turn: act.max_turn,
    };
    let next = || {
        let m = pool[rng.random_range(0..pool.len())].motion(dims.stature);
        let m = m.with_body(dims);
        let s = m.frames.len() as f64 / m.fps;
        let from = rng.random_range(0.0..=(s - PIECE_S).max(0.0));
        m.span(from, from + PIECE_S)
    };
    Performer::chain(next, yaw, steer, act.start, duration)
}

/// The performer's mid-hip (camera frame) at every frame, None while they
/// are not in the scene.
fn hips(p: &Performer, floor: &Floor, frames: usize) -> Vec<Option<DVec3>> {
    (0..frames)
        .map(|f| p.sites(floor, f as f64 / FPS).map(|s| coco::mid_hip(&s)))
        .collect()
}

/// The nearest `h` comes to any of `placed` at the same frame, m
/// (infinite if they never share one).
fn gap(h: &[Option<DVec3>], placed: &[Vec<Option<DVec3>>]) -> f64 {
    let pairs = placed.iter().flat_map(|o| h.iter().zip(o));
    pairs
        .filter_map(|(a, b)| Some(a.as_ref()?.distance(*b.as_ref()?)))
        .fold(f64::INFINITY, f64::min)
}

/// The seed of redraw `n` (counted over rounds, performers and tries).
fn redraw_seed(seed: u64, n: u64) -> u64 {
    seed ^ n.wrapping_mul(0x9e37_79b9_7f4a_7c15).rotate_left(17)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{generate, Scenario};

    /// The nearest two people's hips come in a scene, m.
    fn nearest(scenario: Scenario, seed: u64) -> f64 {
        let scene = generate(scenario, seed, 0.0);
        let mut near = f64::INFINITY;
        for f in &scene.truth {
            for (i, a) in f.persons.iter().enumerate() {
                for b in &f.persons[i + 1..] {
                    let d = DVec3::from(a.root).distance(DVec3::from(b.root));
                    near = near.min(d);
                }
            }
        }
        near
    }

    #[test]
    fn performers_do_not_walk_through_one_another() {
        for scenario in Scenario::REAL {
            for seed in 1..=6 {
                let near = nearest(scenario, seed);
                assert!(
                    near >= MIN_GAP_M,
                    "{scenario} seed {seed}: hips {near} m apart"
                );
            }
        }
    }
}
