//! Cost of one evaluation of each model's right-hand side.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use springsat::Params;
use springsat::model::{Inertial, Model, Relative, Rotating};
use springsat::state::State;

fn start() -> State {
    let r = 7.0e6;
    let v = (Params::default().gm / r).sqrt();
    State {
        r1: [r + 2.0, 0.0, 0.0].into(),
        r2: [r, 0.0, 0.0].into(),
        v1: [0.0, v, 0.0].into(),
        v2: [0.0, v, 0.001].into(),
    }
}

fn bench_model(c: &mut Criterion, name: &str, model: &impl Model) {
    let y = model.state_from_inertial(0.0, &start());
    let mut dydt = [0.0; 12];
    c.bench_function(name, |b| {
        b.iter(|| {
            model.rhs(0.0, black_box(&y), &mut dydt);
            black_box(&dydt);
        })
    });
}

fn rhs(c: &mut Criterion) {
    let p = Params {
        mu: 0.01,
        ..Params::default()
    };
    bench_model(c, "rhs/inertial", &Inertial::new(p));
    bench_model(c, "rhs/rotating", &Rotating::new(p, 1.07e-3));
    bench_model(c, "rhs/relative", &Relative::new(p));
}

criterion_group!(benches, rhs);
criterion_main!(benches);
