//! Prints the DBC of the CAN sink's frames for a `base_id` (docs/can.md):
//! `cargo run --release --example can_dbc -- 0x400 [--fd] > mocapd_0x400.dbc`.
//! With 0x300 it prints the repo's `can/mocapd.dbc` (`--fd`: `can/mocapd_fd.dbc`).

use mocapd::sink::can::{dbc, frames};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let fd = args.iter().any(|a| a == "--fd");
    let base = args.iter().find(|a| *a != "--fd").map_or("0x300", |s| s);
    let parsed = match base.strip_prefix("0x").or_else(|| base.strip_prefix("0X")) {
        Some(hex) => u32::from_str_radix(hex, 16),
        None => base.parse(),
    };
    let top = frames::MAX_STD_ID - u32::from(frames::HIGHEST_OFFSET);
    match parsed {
        Ok(b) if b <= top => print!("{}", dbc::text(b as u16, fd)),
        _ => {
            eprintln!(
                "usage: can_dbc BASE_ID [--fd]  (BASE_ID in 0x000..=0x{top:03X}, e.g. 0x300)"
            );
            std::process::exit(64);
        }
    }
}
