//! Runs `stability` on the three stationary motions (radial S3, along-track S1, orbit-normal
//! S2; default parameters with mu = 1e-3 kg/s) N times each, for a profiler:
//! `valgrind --tool=callgrind target/release/examples/stability_profile 110` minus the same
//! with 10 is the instructions of 100 triples, repeatably on a busy machine.

use std::hint::black_box;

use springsat::{Params, along_track, orbit_normal, radial, stability};

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(100);
    let p = Params {
        mu: 1e-3,
        ..Params::default()
    };
    let s3 = radial(&p, 7_000_002.0).expect("the radial motion");
    let s1 = along_track(&p, 7.0e6).expect("the along-track motion");
    let s2 = orbit_normal(&p, s3.omega()).expect("the orbit-normal motion");
    let mut sum = 0.0;
    for _ in 0..n {
        for eq in [&s3, &s1, &s2] {
            let st = stability(&p, black_box(eq)).expect("its stability");
            sum += black_box(st).growth_rate;
        }
    }
    println!("sum of the growth rates {sum:e} 1/s");
}
