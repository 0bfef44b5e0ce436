//! Prints one line per configuration: a 64-bit digest of everything a simulation, an ensemble
//! or a stationary motion's analysis returns (every number's bits, every status, count and
//! event), so that a refactoring that must not change results can be checked before and
//! after over several hundred configurations:
//!
//! ```text
//! cargo run --release -p springsat-benches --example fingerprint > before.txt
//! # ... change the code ...
//! cargo run --release -p springsat-benches --example fingerprint > after.txt
//! diff before.txt after.txt
//! ```
//!
//! The sections are `simulate` (every formulation and method, with and without friction,
//! soft and stiff springs, equal and unequal masses, output at every step or at given times,
//! dense output, events), `lanes` (ensembles in SIMD lanes of 4 and 8 on every instruction
//! set this machine has, against the runs alone) and `analysis` (the stationary motions and
//! their stability). A line is `section name digest`; the last line counts the lines. The
//! environment variable `FINGERPRINT_SECTIONS` (a comma-separated list of `simulate`,
//! `analysis` and `lanes`) runs only those sections, printing the same lines for them.

use springsat::ensemble::{Control, EnsembleOptions, Run, simulate_many};
use springsat::events::SatelliteEvent;
use springsat::simd::SimdPath;
use springsat::{
    Formulation, Frame, Initial, Method, Params, SimulationOptions, along_track, orbit_normal,
    radial, radial_roots, radial_threshold, simulate, stability,
};

/// FNV-1a over the text of a value's `Debug` form: `{:?}` prints every `f64` in its
/// shortest round-trip form, so two values print alike exactly when their bits agree.
fn digest(text: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Prints the line `section name digest`, or with `FINGERPRINT_TEXT` set the text itself (to
/// compare two builds' numbers where their bits may differ).
fn print(lines: &mut usize, section: &str, name: &str, text: &str) {
    *lines += 1;
    if std::env::var_os("FINGERPRINT_TEXT").is_some() {
        println!("{section} {name} {text}");
    } else {
        println!("{section} {name} {:016x}", digest(text));
    }
}

/// Whether the section `name` runs (`FINGERPRINT_SECTIONS`).
fn runs(name: &str) -> bool {
    std::env::var("FINGERPRINT_SECTIONS").map_or(true, |v| v.split(',').any(|s| s == name))
}

fn main() {
    let mut lines = 0usize;
    let masses = [(10.0, 10.0), (100.0, 5.0)];
    let springs = [0.07, 10.0, 1.0e4];
    let frictions = [0.0, 0.01];
    for &(m1, m2) in &masses {
        for &k in &springs {
            for &mu in &frictions {
                let p = Params {
                    m1,
                    m2,
                    k,
                    mu,
                    ..Params::default()
                };
                let tag = format!("m{m1}-{m2}_k{k}_mu{mu}");
                if runs("simulate") {
                    simulations(&mut lines, &p, &tag);
                }
                if runs("analysis") {
                    analysis(&mut lines, &p, &tag);
                }
            }
        }
    }
    if runs("lanes") {
        lanes(&mut lines);
    }
    println!("lines {lines}");
}

/// The starts of one parameter set: near the radial and the along-track motions.
fn starts(p: &Params) -> Vec<(&'static str, springsat::Equilibrium, Initial)> {
    let mut out = Vec::new();
    if let Ok(eq) = radial(p, 7_000_002.0) {
        let mut s = eq.relative_state();
        s.separation_vector.y += 0.1;
        s.separation_velocity.x += 1e-4;
        out.push(("radial", eq, Initial::Relative(s)));
    }
    if let Ok(eq) = along_track(p, 7.0e6) {
        let mut s = eq.relative_state();
        s.separation_vector.z += 0.05;
        s.com_velocity.x += 1e-3;
        out.push(("along", eq, Initial::Relative(s)));
    }
    out
}

fn methods(p: &Params, formulation: &Formulation) -> Vec<(String, Method, Option<f64>)> {
    let mut out = Vec::new();
    for rtol in [1e-8, 1e-11] {
        out.push((format!("dopri5-{rtol}"), Method::Dopri5, Some(rtol)));
        out.push((format!("dop853-{rtol}"), Method::Dop853, Some(rtol)));
        out.push((format!("auto-{rtol}"), Method::Auto, Some(rtol)));
        if p.mu == 0.0 && *formulation != Formulation::Rotating {
            out.push((format!("rkn12-{rtol}"), Method::Rkn12, Some(rtol)));
        }
    }
    let rate = (p.k / p.reduced_mass()).sqrt().max(2e-3);
    out.push(("rk4".into(), Method::Rk4 { dt: 0.5 / rate }, None));
    if p.mu == 0.0 && *formulation != Formulation::Rotating {
        out.push((
            "stormer".into(),
            Method::Stormer {
                dt: 0.1 / rate,
                order: 10,
            },
            None,
        ));
    }
    out
}

fn simulations(lines: &mut usize, p: &Params, tag: &str) {
    for (start_name, eq, initial) in starts(p) {
        let span = (0.0, 0.25 * 2.0 * std::f64::consts::PI / eq.omega());
        let formulations = [
            Formulation::Relative,
            Formulation::Inertial,
            Formulation::Rotating,
            Formulation::Deviation(eq.reference()),
        ];
        for formulation in formulations {
            for (method_name, method, rtol) in methods(p, &formulation) {
                let base = SimulationOptions::default()
                    .with_formulation(formulation)
                    .with_method(method)
                    .with_rtol(rtol)
                    .with_rotating_omega(eq.omega())
                    .with_max_steps(400_000);
                let n = 40;
                let times: Vec<f64> = (0..=n)
                    .map(|i| span.0 + (span.1 - span.0) * f64::from(i) / f64::from(n))
                    .collect();
                let variants = [
                    ("steps", base.clone()),
                    ("t_eval", base.clone().with_t_eval(times.clone())),
                    (
                        "dense-events",
                        base.clone()
                            .with_dense(true)
                            .with_output_frame(Frame::Rotating { omega: eq.omega() })
                            .with_events(vec![
                                SatelliteEvent::impact(),
                                SatelliteEvent::slack(),
                                SatelliteEvent::pitch(0.0),
                                SatelliteEvent::extension(eq.extension()),
                                SatelliteEvent::periapsis(),
                            ]),
                    ),
                ];
                for (variant, options) in variants {
                    let name = format!(
                        "{tag}_{start_name}_{}_{method_name}_{variant}",
                        formulation.as_str()
                    );
                    let text = match simulate(p, &initial, span, &options) {
                        Ok(run) => {
                            let mut text = format!("{:?}", (&run.t, &run.y, &run.relative));
                            text += &format!(
                                "{:?}",
                                (&run.extension, &run.status, &run.stats, &run.events)
                            );
                            text +=
                                &format!("{:?}", (run.t_final, run.y_final, run.relative_final));
                            if let Some(dense) = &run.dense {
                                for t in &times {
                                    text +=
                                        &format!("{:?}", (dense.state(*t), dense.extension(*t)));
                                }
                            }
                            text
                        }
                        Err(e) => format!("error {e}"),
                    };
                    print(lines, "simulate", &name, &text);
                }
            }
        }
    }
}

fn analysis(lines: &mut usize, p: &Params, tag: &str) {
    let mut out = Vec::new();
    out.push(format!("{:?}", radial_threshold(p, 7_000_002.0)));
    out.push(format!("{:?}", radial_roots(p, 7_000_002.0)));
    for r1 in [7_000_002.0, 4.2e7] {
        out.push(format!("{:?}", radial(p, r1).map(|eq| eq.parts())));
    }
    out.push(format!("{:?}", along_track(p, 7.0e6).map(|eq| eq.parts())));
    if p.m1 == p.m2 {
        let w = (p.gm / 7.0e6_f64.powi(3)).sqrt();
        out.push(format!("{:?}", orbit_normal(p, w).map(|eq| eq.parts())));
    }
    print(lines, "equilibria", tag, &out.join("\n"));
    let mut st = Vec::new();
    for eq in [radial(p, 7_000_002.0), along_track(p, 7.0e6)]
        .into_iter()
        .flatten()
    {
        // Each mode as `re im tolerance`, then the whole spectrum as `re im`.
        match stability(p, &eq) {
            Ok(s) => {
                for m in &s.modes {
                    st.push(format!(
                        "mode {:?} {:?} {:?} {}",
                        m.eigenvalue.re, m.eigenvalue.im, m.tolerance, m.class
                    ));
                }
                for z in &s.eigenvalues {
                    st.push(format!("eigenvalue {:?} {:?}", z.re, z.im));
                }
                st.push(format!(
                    "summary {:?} {:?} {} {}",
                    s.growth_rate, s.decay_rate, s.n_neutral, s.verdict
                ));
            }
            Err(e) => st.push(format!("error {e}")),
        }
    }
    print(lines, "stability", tag, &st.join(" | "));
}

fn lanes(lines: &mut usize) {
    let mut runs = Vec::new();
    for i in 0..24 {
        let p = Params {
            k: 0.07 * (1.0 + 0.1 * f64::from(i % 5)),
            mu: if i % 3 == 0 { 0.01 } else { 0.0 },
            ..Params::default()
        };
        let eq = radial(&p, 7_000_002.0).expect("a radial motion");
        let mut s = eq.relative_state();
        s.separation_vector.y += 0.01 * f64::from(i);
        s.separation_velocity.x += 1e-5 * f64::from(i);
        runs.push(Run {
            params: p,
            initial: Initial::Relative(s),
            formulation: if i % 7 == 0 {
                Some(Formulation::Deviation(eq.reference()))
            } else {
                None
            },
        });
    }
    let span = (0.0, 3000.0);
    let t_eval: Vec<f64> = (0..=30).map(|i| 100.0 * f64::from(i)).collect();
    for (name, options) in [
        ("auto", SimulationOptions::default().with_rtol(1e-10)),
        (
            "auto-t_eval-events",
            SimulationOptions::default()
                .with_rtol(1e-10)
                .with_t_eval(t_eval)
                .with_events(vec![
                    SatelliteEvent::impact(),
                    SatelliteEvent::pitch(0.0),
                    SatelliteEvent::slack(),
                ]),
        ),
        (
            "dop853",
            SimulationOptions::default()
                .with_method(Method::Dop853)
                .with_rtol(1e-9),
        ),
    ] {
        for extremes in [false, true] {
            let alone = simulate_many(
                &runs,
                span,
                &options,
                &EnsembleOptions::default()
                    .with_threads(1)
                    .with_extremes(extremes),
                &Control::new(),
            )
            .expect("an ensemble");
            let reference = format!("{alone:?}");
            print(
                lines,
                "lanes",
                &format!("{name}_x{extremes}_alone"),
                &reference,
            );
            for simd in SimdPath::available() {
                for count in [4, 8] {
                    let laned = simulate_many(
                        &runs,
                        span,
                        &options,
                        &EnsembleOptions::default()
                            .with_threads(1)
                            .with_extremes(extremes)
                            .with_lanes(count)
                            .with_simd(simd),
                        &Control::new(),
                    )
                    .expect("an ensemble");
                    let text = format!("{laned:?}");
                    // The lanes' lines are the same digest as alone when the bits agree.
                    print(
                        lines,
                        "lanes",
                        &format!("{name}_x{extremes}_{simd:?}_{count}"),
                        &text,
                    );
                    assert_eq!(
                        text, reference,
                        "lanes {count} on {simd:?} differ from alone"
                    );
                }
            }
        }
    }
}
