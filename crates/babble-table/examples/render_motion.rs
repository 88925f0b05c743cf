//! Renders one protocol motion as a PNG strip.
//! `cargo run --release -p babble-table --example render_motion -- T 1 2 0 1 1 out.png`
//! (tool, object location, touch, stretch 0=left/1=right, finish 0=swing/1=pull, grasp 0/1).

use babble_table::protocol::{Finish, KeyPoses, Motion, Side, run_motion};
use babble_table::render::{encode_png, strip};
use babble_table::{Outcome, TableModel, ToolKind, WorldParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let n = |i: usize| a.get(i).and_then(|s| s.parse::<usize>().ok()).unwrap_or(0);
    let model = TableModel::new(WorldParams::default())?;
    let keys = KeyPoses::new(&model)?;
    let m = Motion {
        tool: ToolKind::parse(a.first().map_or("T", String::as_str))?,
        object_location: n(1),
        touch: n(2),
        stretch: if n(3) == 0 { Side::Left } else { Side::Right },
        finish: if n(4) == 0 { Finish::Swing } else { Finish::Pull },
        grasp: n(5) == 1,
    };
    let rec = run_motion(&model, &keys, &m, 0)?;
    let o = Outcome::measure(&rec, 0.04);
    println!("{m:?}\n{o:?}\ngrasped_at {:?}", rec.grasped_at);
    let out = a.get(6).map_or("motion.png", String::as_str);
    std::fs::write(out, encode_png(&strip(&model, &rec, 4))?)?;
    Ok(())
}
