//! The deviation formulation: the centre of mass and the separation measured from the radial
//! stationary motion keep a few ulps over 10 orbits, where the relative formulation's stages
//! round the separation to an ulp of |d| every time, its error control lets the centre of
//! mass err by rtol |R|, and the separation drifts by tens to thousands of ulps.

mod common;

use common::paper::R1;
use springsat::model::{Deviation, Model, Reference, Relative};
use springsat::ode::{AdaptiveOptions, Dop853, Integrator, OdeSystem, Output, Tolerance};
use springsat::simulate::DefaultTolerances;
use springsat::{
    Error, Formulation, Initial, Params, SimulationOptions, along_track, orbit_normal, radial,
    simulate,
};

fn ulp(x: f64) -> f64 {
    let x = x.abs();
    f64::from_bits(x.to_bits() + 1) - x
}

fn output_times(span: f64) -> Output {
    let mut times: Vec<f64> = (0..=200).map(|i| span * f64::from(i) / 200.0).collect();
    times[200] = span;
    Output::Times(times)
}

/// Worst departure of `|d|` (m), of the extension (m) and of the centre of mass (m) from the
/// equilibrium's over 10 orbits, deviation formulation.
fn deviation_drift(params: &Params) -> (f64, f64, f64) {
    let eq = radial(params, R1).unwrap();
    let model = Deviation::new(*params, &eq.reference()).unwrap();
    let y0 = model.start_at_reference();
    let span = 10.0 * 2.0 * std::f64::consts::PI / eq.omega();
    let rtol = 1e-13;
    let options = AdaptiveOptions::with_tolerances(rtol, model.default_atol(rtol, &y0))
        .with_max_steps(10_000_000);
    let solution = Dop853::new(options)
        .solve(&model, (0.0, span), y0, &output_times(span), &[])
        .unwrap();
    assert!(solution.status.is_success(), "{}", solution.status);
    let mut separation = 0.0f64;
    let mut extension = 0.0f64;
    let mut com = 0.0f64;
    for (&t, y) in solution.t.iter().zip(&solution.y) {
        com = com.max((y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt());
        separation = separation
            .max((model.relative_state(t, y).separation_vector.norm() - eq.separation()).abs());
        extension = extension.max((model.extension(t, y) - eq.extension()).abs());
    }
    (separation, extension, com)
}

/// The same for the relative formulation at the same rtol, for comparison.
fn relative_drift(params: &Params) -> f64 {
    let eq = radial(params, R1).unwrap();
    let model = Relative::new(*params);
    let y0 = eq.relative_state().to_flat();
    let span = 10.0 * 2.0 * std::f64::consts::PI / eq.omega();
    let rtol = 1e-13;
    let options = AdaptiveOptions::with_tolerances(rtol, model.default_atol(rtol, &y0))
        .with_max_steps(10_000_000);
    let solution = Dop853::new(options)
        .solve(&model, (0.0, span), y0, &output_times(span), &[])
        .unwrap();
    solution
        .y
        .iter()
        .map(|y| ((y[3] * y[3] + y[4] * y[4] + y[5] * y[5]).sqrt() - eq.separation()).abs())
        .fold(0.0, f64::max)
}

#[test]
fn the_separation_keeps_a_few_ulps_at_the_radial_equilibrium() {
    for k in [1e-4, 1e-2, 1.0, 1e2, 1e4, 1e6] {
        keeps_a_few_ulps(k);
    }
}

fn keeps_a_few_ulps(k: f64) {
    {
        let params = Params {
            k,
            ..Params::default()
        };
        let eq = radial(&params, R1).unwrap();
        let unit = ulp(eq.separation());
        let (separation, extension, com) = deviation_drift(&params);
        let relative = relative_drift(&params);
        println!(
            "k = {k:e}: deviation {:.1} ulps, extension error {extension:.1e} m = {:.1e} of it \
             ({:.0} of its ulps), centre of mass {com:.1e} m; relative {:.0} ulps",
            separation / unit,
            extension / eq.extension(),
            extension / ulp(eq.extension()),
            relative / unit
        );
        // A few ulps of |d|: 1 ulp for k >= 1e-2 (the extension 0.2 to 0.5 of one, however
        // small the extension: it is computed from the deviation, not from the rounded |d|),
        // the deviation's error control (a 64th of an ulp of |d| per step) accumulated over
        // the steps. The softest spring answers most to the rounding of its forces: at
        // k = 1e-4 the separation drifts by 3 to 9 ulps (measured at rtol 1e-12 to 1e-14 and
        // with atol / 8), which does not fall with the tolerance.
        let few = if k < 1e-2 { 10.0 } else { 4.0 } * unit;
        assert!(
            extension <= few,
            "k = {k:e}: extension error {extension:e} m"
        );
        // The centre of mass within an ulp of the orbit's radius (9.3e-10 m), where the
        // relative formulation lets it err by rtol |R| = 7e-7 m.
        assert!(com <= ulp(R1), "k = {k:e}: centre of mass off by {com:e} m");
        assert!(
            separation <= few,
            "k = {k:e}: {:.0} ulps",
            separation / unit
        );
        assert!(relative > 10.0 * separation.max(unit), "k = {k:e}");
    }
}

#[test]
fn a_perturbed_motion_is_the_relative_formulations_motion() {
    // Away from the reference the deviation formulation must be the same equations: start
    // 1 cm and 1 mm/s off the radial motion (with friction), integrate both for an orbit.
    let params = Params {
        k: 0.07,
        mu: 0.01,
        ..Params::default()
    };
    let eq = radial(&params, R1).unwrap();
    let model = Deviation::new(params, &eq.reference()).unwrap();
    let mut start = eq.relative_state();
    start.separation_vector += nalgebra::Vector3::new(0.01, -0.005, 0.002);
    start.separation_velocity += nalgebra::Vector3::new(-0.001, 0.0005, 0.0003);
    let state = start.to_state(&params);
    let y_dev = model.state_from_inertial(0.0, &state);
    let relative = Relative::new(params);
    let y_rel = start.to_flat();
    let span = 2.0 * std::f64::consts::PI / eq.omega();
    let rtol = 1e-12;
    let times = output_times(span);
    let dev = Dop853::new(AdaptiveOptions::with_tolerances(
        rtol,
        model.default_atol(rtol, &y_dev),
    ))
    .solve(&model, (0.0, span), y_dev, &times, &[])
    .unwrap();
    let scales = DefaultTolerances::state_scales(&relative, &y_rel);
    let rel = Dop853::new(AdaptiveOptions::with_tolerances(
        rtol,
        Tolerance::PerComponent(scales.map(|s| rtol * s)),
    ))
    .solve(&relative, (0.0, span), y_rel, &times, &[])
    .unwrap();
    let mut worst_separation = 0.0f64;
    let mut worst_com = 0.0f64;
    for ((&t, a), b) in dev.t.iter().zip(&dev.y).zip(&rel.y) {
        let s = model.relative_state(t, a);
        let d = nalgebra::Vector3::new(b[3], b[4], b[5]);
        let com = nalgebra::Vector3::new(b[0], b[1], b[2]);
        worst_separation = worst_separation.max((s.separation_vector - d).norm());
        worst_com = worst_com.max((s.com - com).norm());
    }
    println!(
        "perturbed: separation gap {worst_separation:e} m, centre of mass gap {worst_com:e} m"
    );
    // Both keep the separation to about rtol of its 2 m per step over some 3000 steps, and
    // the centre of mass to rtol of its 7e6 m: a few hundred times that, at most.
    assert!(worst_separation < 1e3 * rtol * 2.0, "{worst_separation:e}");
    assert!(worst_com < 1e3 * rtol * 7e6, "{worst_com:e}");
    // The motion is far from the reference: a wrong equation would show.
    let moved = dev
        .y
        .iter()
        .map(|y| (y[3] * y[3] + y[4] * y[4] + y[5] * y[5]).sqrt())
        .fold(0.0, f64::max);
    assert!(moved > 0.005, "{moved}");
}

#[test]
fn the_balanced_centripetal_excess_differs_from_the_direct_one_by_rounding() {
    // The direct difference omega^2 - GM/|R|^3 carries the rounding of both terms, a few
    // eps GM/|R|^3; the balanced one must agree with it to that, or a stationary motion's
    // reference would change the physics rather than its rounding.
    for k in [1e-4, 0.07, 1e4] {
        let p = Params {
            k,
            m1: 7.0,
            ..Params::default()
        };
        for eq in [
            radial(&p, R1).unwrap(),
            along_track(&p, 7_000_000.0).unwrap(),
            orbit_normal(&p, 1.1e-3).unwrap(),
        ] {
            let model = Deviation::new(p, &eq.reference()).unwrap();
            let com_gravity = p.gm / eq.com().norm().powi(3);
            let gap = (model.centripetal_excess() - model.direct_centripetal_excess()).abs();
            assert!(
                gap <= 4.0 * f64::EPSILON * com_gravity,
                "{:?} k = {k}: gap {gap:e} against GM/R^3 = {com_gravity:e}",
                eq.kind()
            );
            // And the reference is then a solution of the model's equations: the
            // deviation's acceleration at zero is rounding of the tidal terms.
            let mut f = [0.0; 12];
            model.rhs(0.0, &[0.0; 12], &mut f);
            let com_scale = com_gravity * eq.com().norm();
            let com_accel = (f[6] * f[6] + f[7] * f[7] + f[8] * f[8]).sqrt();
            assert!(
                com_accel <= 1e-6 * f64::EPSILON * com_scale,
                "{:?}: {com_accel:e}",
                eq.kind()
            );
        }
    }
}

#[test]
fn a_reference_of_other_parameters_is_an_error_naming_it() {
    let p = Params {
        k: 0.07,
        ..Params::default()
    };
    let eq = radial(&p, R1).unwrap();
    let name = |result: Result<Deviation, Error>| match result {
        Err(Error::InvalidSetting { name, rule }) => (name, rule),
        other => panic!("expected InvalidSetting, got {other:?}"),
    };
    // Another natural length: the extension no longer fits the separation.
    let other_l = Params { l: 2.5, ..p };
    let (what, rule) = name(Deviation::new(other_l, &eq.reference()));
    assert_eq!(what, "reference");
    assert!(rule.contains("extension"), "{rule}");
    // Another planet: the centre of mass is not in balance there.
    let other_gm = Params {
        gm: 1.01 * p.gm,
        ..p
    };
    let (what, rule) = name(Deviation::new(other_gm, &eq.reference()));
    assert_eq!(what, "reference");
    assert!(rule.contains("balance"), "{rule}");
    // The centre of mass's balance does not involve the spring or the friction: the same
    // reference serves for another stiffness (its separation then moves, exactly as the
    // equations say) or friction.
    let other_k = Params { k: 0.08, ..p };
    assert!(Deviation::new(other_k, &eq.reference()).is_ok());
    assert!(Deviation::new(Params { mu: 0.3, ..p }, &eq.reference()).is_ok());
    // The same numbers as a reference that does not claim to be stationary: accepted with
    // the direct difference, whatever the planet.
    let r = eq.reference();
    let general = Reference::new(r.omega(), r.com(), r.separation_vector(), r.extension()).unwrap();
    let model = Deviation::new(other_gm, &general).unwrap();
    assert_eq!(
        model.centripetal_excess().to_bits(),
        model.direct_centripetal_excess().to_bits()
    );
    // Through simulate, the error names the reference too.
    let options =
        SimulationOptions::default().with_formulation(Formulation::Deviation(eq.reference()));
    let result = simulate(
        &other_gm,
        &Initial::Relative(eq.relative_state()),
        (0.0, 10.0),
        &options,
    );
    assert!(
        matches!(
            result,
            Err(Error::InvalidSetting {
                name: "reference",
                ..
            })
        ),
        "{result:?}"
    );
}
