//! The deviation formulation: the separation measured from a reference turning rigidly with
//! the radial stationary motion keeps a few ulps over 10 orbits, where the relative
//! formulation's stages round it to an ulp of |d| every time and drift by hundreds to
//! thousands of ulps.

use springsat::model::{Deviation, Relative};
use springsat::ode::{AdaptiveOptions, Dop853, Integrator, Output, Tolerance};
use springsat::{Params, radial};

const R1: f64 = 7_000_002.0;

fn ulp(x: f64) -> f64 {
    let x = x.abs();
    f64::from_bits(x.to_bits() + 1) - x
}

fn output_times(span: f64) -> Output {
    let mut times: Vec<f64> = (0..=200).map(|i| span * f64::from(i) / 200.0).collect();
    times[200] = span;
    Output::Times(times)
}

/// Worst departure of `|d|` (m) and of the extension (m) from the equilibrium's over 10
/// orbits, deviation formulation.
fn deviation_drift(params: &Params) -> (f64, f64) {
    let eq = radial(params, R1).unwrap();
    let model = Deviation::around(*params, &eq);
    let y0 = model.start_at(&eq);
    let span = 10.0 * 2.0 * std::f64::consts::PI / eq.omega;
    let rtol = 1e-13;
    let options = AdaptiveOptions {
        max_steps: 10_000_000,
        ..AdaptiveOptions::with_tolerances(rtol, model.tolerances(rtol, &y0))
    };
    let solution = Dop853::new(options)
        .solve(&model, (0.0, span), y0, &output_times(span), &[])
        .unwrap();
    assert!(solution.status.is_success(), "{}", solution.status);
    let mut separation = 0.0f64;
    let mut extension = 0.0f64;
    for (&t, y) in solution.t.iter().zip(&solution.y) {
        separation =
            separation.max((model.relative_state(t, y).separation.norm() - eq.separation).abs());
        extension = extension.max((model.extension(t, y) - eq.extension).abs());
    }
    (separation, extension)
}

/// The same for the relative formulation at the same rtol, for comparison.
fn relative_drift(params: &Params) -> f64 {
    let eq = radial(params, R1).unwrap();
    let model = Relative::new(*params);
    let y0 = eq.relative_state().to_flat();
    let span = 10.0 * 2.0 * std::f64::consts::PI / eq.omega;
    let rtol = 1e-13;
    let scales = springsat::model::Model::state_scales(&model, &y0);
    let options = AdaptiveOptions {
        max_steps: 10_000_000,
        ..AdaptiveOptions::with_tolerances(rtol, Tolerance::PerComponent(scales.map(|s| rtol * s)))
    };
    let solution = Dop853::new(options)
        .solve(&model, (0.0, span), y0, &output_times(span), &[])
        .unwrap();
    solution
        .y
        .iter()
        .map(|y| ((y[3] * y[3] + y[4] * y[4] + y[5] * y[5]).sqrt() - eq.separation).abs())
        .fold(0.0, f64::max)
}

#[test]
fn the_separation_keeps_a_few_ulps_at_the_radial_equilibrium() {
    for k in [1e-2, 1.0, 1e2, 1e4] {
        let params = Params {
            k,
            ..Params::default()
        };
        let eq = radial(&params, R1).unwrap();
        let unit = ulp(eq.separation);
        let (separation, extension) = deviation_drift(&params);
        let relative = relative_drift(&params);
        println!(
            "k = {k:e}: deviation {:.0} ulps, extension error {:.1e} of it; relative {:.0} ulps",
            separation / unit,
            extension / eq.extension,
            relative / unit
        );
        assert!(
            separation <= 4.0 * unit,
            "k = {k:e}: {:.0} ulps",
            separation / unit
        );
        assert!(relative > 10.0 * separation.max(unit), "k = {k:e}");
    }
}
