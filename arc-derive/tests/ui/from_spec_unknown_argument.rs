arc_derive::from_spec!("specs/motor.toml", name = motor, sample_rate = 2500.0);

fn main() {}
