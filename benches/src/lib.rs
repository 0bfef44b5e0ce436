//! Shared set-up for springsat's criterion benchmarks (the benches live in `benches/benches/`).
