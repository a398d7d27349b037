//! Present so that the `[build-dependencies]` (host-side feature requests) take part in the
//! build; it does nothing.
fn main() {}
