arc_derive::from_spec!("specs/no_such_spec.toml", name = motor);

fn main() {}
