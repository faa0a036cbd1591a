//! How tall the benchmark's performers stand while they move:
//! `cargo run --release --example clip_heights`. Every catalogue clip
//! (`sim::clips::CLIPS`) is rebuilt on the tables' body of 1.75 m (as the
//! scenes rebuild their performers, without the per-segment spread) and
//! measured frame by frame above the floor under its lower ankle: the
//! eyes' and the hips' height as shares of stature, and the stance leg's
//! extension (hip to ankle over thigh plus shank; 1 is straight). The
//! stature estimate (`track::init::height_sample`) divides eye heights by
//! the standing share, printed last.

use glam::DVec3;
use mocapd::body::anthropometry::BodyDims;
use mocapd::sim::clips::CLIPS;

const STATURE: f64 = 1.75;

/// The value at quantile `p` of `v` (sorted here).
fn quantile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    let dims = BodyDims::from_stature(STATURE);
    let mid = |f: &[DVec3; 17], a: usize, b: usize| (f[a] + f[b]) / 2.0;
    println!("clip   class       part      eyes p50  p90   hips p50  p90   stance leg p50  p90");
    for clip in &CLIPS {
        let m = clip.motion(STATURE).with_body(&dims);
        let (mut eyes, mut hips, mut legs) = (Vec::new(), Vec::new(), Vec::new());
        for f in &m.frames {
            let stance = if f[15].y < f[16].y { 11 } else { 12 };
            let floor = f[stance + 4].y - dims.ankle_height;
            eyes.push((mid(f, 1, 2).y - floor) / STATURE);
            hips.push((mid(f, 11, 12).y - floor) / STATURE);
            let (hip, knee, ankle) = (f[stance], f[stance + 2], f[stance + 4]);
            legs.push(hip.distance(ankle) / (hip.distance(knee) + knee.distance(ankle)));
        }
        println!(
            "{:6} {:11} {:9} {:8.3} {:5.3} {:8.3} {:5.3} {:14.3} {:5.3}",
            clip.id,
            clip.class.name(),
            clip.part.name(),
            quantile(&mut eyes, 0.5),
            quantile(&mut eyes, 0.9),
            quantile(&mut hips, 0.5),
            quantile(&mut hips, 0.9),
            quantile(&mut legs, 0.5),
            quantile(&mut legs, 0.9),
        );
    }
    let eye = BodyDims::stature_from_eye_height(1.0).recip();
    println!(
        "standing (the tables): eyes {eye:.3}, hips {:.3}, leg 1",
        dims.hip_height / STATURE
    );
}
