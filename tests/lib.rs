//! End-to-end tests across oac crates live in `tests/`.
