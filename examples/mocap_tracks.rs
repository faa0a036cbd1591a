//! Makes the bundled motion tracks (`data/mocap/*.tsv`) from the CMU BVH
//! clips: `cargo run --release --example mocap_tracks -- ../shared/mocap data/mocap`.
//! Reads the source's INDEX.tsv (folder, file, subject, trial, description
//! columns), turns every clip of a rig `sim::mocap` reads into COCO-17
//! keypoints at 30 fps for a person of `clips::STORED_STATURE`, and writes
//! one track per clip; clips of other rigs are listed and skipped.

use mocapd::sim::bvh::Bvh;
use mocapd::sim::clips::{self, STORED_STATURE};
use mocapd::sim::mocap::Motion;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [src, out] = &args[..] else {
        eprintln!("usage: mocap_tracks SOURCE_DIR OUT_DIR  (SOURCE_DIR holds INDEX.tsv)");
        std::process::exit(64);
    };
    let index = Path::new(src).join("INDEX.tsv");
    let text = std::fs::read_to_string(&index)
        .unwrap_or_else(|e| fail(&format!("{}: {e}", index.display())));
    std::fs::create_dir_all(out).unwrap_or_else(|e| fail(&format!("{out}: {e}")));
    for line in text.lines().skip(1) {
        let cols: Vec<&str> = line.split('\t').collect();
        let [folder, file, subject, trial, what, ..] = cols[..] else {
            fail(&format!("{}: short row \"{line}\"", index.display()))
        };
        let path = Path::new(src).join(folder).join(file);
        let bvh = std::fs::read_to_string(&path)
            .map_err(|e| e.to_string())
            .and_then(|t| Bvh::parse(&t).map_err(|e| e.to_string()))
            .unwrap_or_else(|e| fail(&format!("{}: {e}", path.display())));
        let id = file.trim_end_matches(".bvh");
        let m = match Motion::from_bvh(&bvh, 30.0, 0.05, STORED_STATURE) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("skipped {id}: {e}");
                continue;
            }
        };
        let header = [
            ("clip", id.to_string()),
            (
                "source",
                format!(
                    "CMU Graphics Lab Motion Capture Database (mocap.cs.cmu.edu), \
                     subject {subject} trial {trial}: {what}; {folder}/{file}"
                ),
            ),
        ];
        let dest = Path::new(out).join(format!("{id}.tsv"));
        std::fs::write(&dest, clips::write(&m, &header))
            .unwrap_or_else(|e| fail(&format!("{}: {e}", dest.display())));
        println!("{id}: {} frames, {}", m.frames.len(), m.rig);
    }
}

fn fail(msg: &str) -> ! {
    eprintln!("mocap_tracks: {msg}");
    std::process::exit(1);
}
