//! Equilibria and their stability, checked against the physics page, against independent
//! evaluations of the equations, and against classical results.

mod common;

use common::paper::{R1, ROWS, paper};
use nalgebra::{Complex, Matrix4, Vector3};
use proptest::prelude::*;
use springsat::equilibria::radial_quartic;
use springsat::model::{Relative, Rotating};
use springsat::ode::OdeSystem;
use springsat::stability::jacobian;
use springsat::{
    Equilibrium, EquilibriumKind, EquilibriumParts, Error, ModeClass, Params, RootClass, Verdict,
    along_track, orbit_normal, orbit_normal_with_radius, radial, radial_roots, radial_threshold,
    stability,
};

#[test]
fn the_three_rows_of_the_physics_page() {
    // docs/PHYSICS.md section 5, rounded to the millimetre by the paper.
    for (k, r2, sep) in ROWS {
        let eq = radial(&paper(k), R1).unwrap();
        assert_eq!(format!("{:.3}", eq.r2()), format!("{r2:.3}"), "k = {k}");
        assert_eq!(
            format!("{:.3}", eq.separation()),
            format!("{sep:.3}"),
            "k = {k}"
        );
        assert_eq!(eq.kind(), EquilibriumKind::Radial);
    }
}

#[test]
fn the_table_file_matches_the_library() {
    // tests/data/paper_table.json is written by `paper_table --json`; the Python tests read it.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/paper_table.json"
    );
    let text = std::fs::read_to_string(path).expect("tests/data/paper_table.json");
    for (k, _, _) in ROWS {
        let eq = radial(&paper(k), R1).unwrap();
        let needle = format!(
            "\"k\": {k:e}, \"r2\": {:e}, \"separation\": {:e}",
            eq.r2(),
            eq.separation()
        );
        assert!(
            text.contains(&needle),
            "{needle} not in the file; regenerate it"
        );
    }
}

#[test]
fn the_papers_other_claims_hold() {
    // "one more positive root lies below the Earth's surface"
    for (k, _, _) in ROWS {
        let roots = radial_roots(&paper(k), R1).unwrap();
        let positive_below = roots
            .iter()
            .filter(|r| r.r2 > 0.0 && r.class == RootClass::BelowSurface)
            .count();
        assert_eq!(positive_below, 1, "k = {k}: {roots:?}");
        let physical = roots
            .iter()
            .filter(|r| r.class == RootClass::Physical)
            .count();
        assert_eq!(physical, 1, "k = {k}: {roots:?}");
        // Every root is a root of the expanded quartic (14), to its rounding.
        let a = radial_quartic(&paper(k), R1);
        for r in &roots {
            let terms: Vec<f64> = (0..5).map(|i| a[i] * r.r2.powi(i as i32)).collect();
            let value: f64 = terms.iter().sum();
            let scale: f64 = terms.iter().map(|t| t.abs()).sum();
            // Rounding of the expanded evaluation (~8 operations) plus the root's own
            // rounding: it is polished in s = r1 - r2, known to a few ulps of s.
            let slope = (1..5)
                .map(|i| (i as f64 * a[i] * r.r2.powi(i as i32 - 1)).abs())
                .sum::<f64>();
            let ulp_s = f64::EPSILON * r.separation.abs();
            assert!(
                value.abs() <= 16.0 * f64::EPSILON * scale + 4.0 * slope * ulp_s,
                "{r:?}: {value:e} of {scale:e}"
            );
            assert!(!r.reason.is_empty());
        }
    }
}

#[test]
fn below_the_threshold_radial_is_an_error_that_gives_it() {
    let t = radial_threshold(&paper(0.0), R1).unwrap();
    assert!(t.fold && t.k > 1e-5 && t.k < 1e-4, "{t:?}");
    // Just above: two physical roots close to the fold's separation; just below: none.
    let above = radial_roots(&paper(t.k * (1.0 + 1e-6)), R1).unwrap();
    let physical: Vec<_> = above
        .iter()
        .filter(|r| r.class == RootClass::Physical)
        .collect();
    assert_eq!(physical.len(), 2, "{above:?}");
    // They lie on either side of the fold.
    assert!(physical[0].separation > t.separation && physical[1].separation < t.separation);
    let eq = radial(&paper(t.k * (1.0 + 1e-6)), R1).unwrap();
    assert!(eq.separation() < t.separation);
    let below = radial_roots(&paper(t.k * (1.0 - 1e-6)), R1).unwrap();
    assert!(
        below.iter().all(|r| r.class != RootClass::Physical),
        "{below:?}"
    );
    match radial(&paper(t.k * (1.0 - 1e-6)), R1) {
        Err(e @ Error::NoEquilibrium { .. }) => {
            let text = e.to_string();
            assert!(
                text.contains("threshold") && text.contains(&format!("{:e}", t.k)),
                "{text}"
            );
        }
        other => panic!("expected NoEquilibrium, got {other:?}"),
    }
    // An independent estimate: the minimum of K(s) on a grid of separations, K written
    // out from eq. (12) with w^2 eliminated, differences taken naively.
    let p = paper(0.0);
    let k_of = |s: f64| {
        let r2 = R1 - s;
        let b = p.gm * (1.0 / r2.powi(3) - 1.0 / R1.powi(3));
        b / ((s - p.l) * (1.0 / (p.m1 * R1) + 1.0 / (p.m2 * r2)))
    };
    // Both roots just above the threshold balance at k (K's naive form keeps ~1e-12).
    for r in &physical {
        let k = k_of(r.separation);
        assert!(
            (k / (t.k * (1.0 + 1e-6)) - 1.0).abs() < 1e-10,
            "{k:e}, {r:?}"
        );
    }
    let grid_min = (1..20000)
        .map(|i| k_of(p.l + 10.0 * i as f64))
        .fold(f64::INFINITY, f64::min);
    // A quadratic minimum: a step of 10 m near s ~ 3000 m is within ~1e-5 relative; the
    // naive difference 1/r2^3 - 1/r1^3 loses ~4 digits at s ~ 3 km (1e-12 relative).
    assert!(
        grid_min >= t.k * (1.0 - 1e-10) && grid_min / t.k - 1.0 < 1e-4,
        "{grid_min:e} vs {:e}",
        t.k
    );
}

#[test]
fn extension_keeps_full_precision_up_to_k_1e9() {
    // The separation's equation evaluated from the extension itself (tidal term by Encke's
    // method, independent of the root-finder's formula), and k e converging like 1/k to the
    // tidal force as k grows.
    let mut previous: Option<f64> = None;
    for exponent in 0..=9 {
        let k = 10f64.powi(exponent);
        let p = paper(k);
        let eq = radial(&p, R1).unwrap();
        assert!(eq.extension() > 0.0);
        let res = eq.residuals(&p);
        assert!(
            res.separation < 1e-12 && res.com < 1e-12,
            "k = {k:e}: {res:?}"
        );
        let tension = k * eq.extension();
        if let Some(prev) = previous {
            assert!(
                (tension / prev - 1.0).abs() < 20.0 / k,
                "{tension:e} vs {prev:e}"
            );
        }
        previous = Some(tension);
    }
}

/// Checks the residuals of an equilibrium: the full-precision forms always; the absolute
/// one where the absolute positions can carry the spring force (their rounding, about
/// `eps |r|`, times `k/m` below 1e-13 of gravity).
fn assert_residuals(p: &Params, eq: &springsat::Equilibrium) -> Result<(), TestCaseError> {
    let res = eq.residuals(p);
    prop_assert!(res.com < 1e-12, "{:?}: {res:?}", eq.kind());
    prop_assert!(res.separation < 1e-12, "{:?}: {res:?}", eq.kind());
    let r = eq.r1().max(eq.r2());
    let representable = p.k * f64::EPSILON * r / p.m1.min(p.m2) < 1e-13 * p.gm / (r * r);
    if representable {
        prop_assert!(res.absolute < 1e-12, "{:?}: {res:?}", eq.kind());
    }
    // The relative state moves on the circle: the inertial relative model's centre of mass
    // accelerates by -w^2 R (a check through another formulation).
    let rel = eq.relative_state();
    let mut f = [0.0; 12];
    Relative::new(*p).rhs(0.0, &rel.to_flat(), &mut f);
    let w2 = eq.omega() * eq.omega();
    let want_com = Vector3::new(-w2 * rel.com.x, -w2 * rel.com.y, 0.0);
    let got_com = Vector3::new(f[6], f[7], f[8]);
    prop_assert!((got_com - want_com).norm() < 1e-12 * p.gm / rel.com.norm_squared());
    prop_assert_eq!(
        rel.com_velocity,
        Vector3::new(0.0, 0.0, eq.omega()).cross(&rel.com)
    );
    prop_assert_eq!(rel.separation_vector, eq.separation_vector());
    Ok(())
}

fn masses() -> impl Strategy<Value = (f64, f64)> {
    (-1.0f64..3.0, -1.0f64..3.0).prop_map(|(a, b)| (10f64.powf(a), 10f64.powf(b)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn along_track_satisfies_eq_20((m1, m2) in masses(), r in 6.5e6f64..4.2e7,
                                   l in 0.01f64..1e4, log_k in -6.0f64..9.0) {
        let p = Params { m1, m2, l, k: 10f64.powf(log_k), ..Params::default() };
        let eq = along_track(&p, r).unwrap();
        prop_assert_eq!(eq.extension(), 0.0);
        prop_assert!((eq.separation_vector().norm() / l - 1.0).abs() < 4.0 * f64::EPSILON);
        assert_residuals(&p, &eq)?;
    }

    #[test]
    fn orbit_normal_satisfies_eq_20((m1, m2) in masses(), r in 6.6e6f64..4.2e7,
                                    l in 0.1f64..100.0, log_k in -4.0f64..9.0) {
        let p = Params { m1, m2, l, k: 10f64.powf(log_k), ..Params::default() };
        let omega = (p.gm / (r * r * r)).sqrt();
        let eq = orbit_normal(&p, omega).unwrap();
        prop_assert!(eq.extension() < 0.0, "the spring is compressed: {eq:?}");
        assert_residuals(&p, &eq)?;
    }

    #[test]
    fn radial_satisfies_eq_20((m1, m2) in masses(), r1 in 6.6e6f64..4.2e7,
                              l in 0.1f64..100.0, above in 0.01f64..14.0) {
        let p0 = Params { m1, m2, l, ..Params::default() };
        let t = radial_threshold(&p0, r1).unwrap();
        let p = Params { k: t.k * 10f64.powf(above), ..p0 };
        let eq = radial(&p, r1).unwrap();
        prop_assert!(eq.extension() > 0.0 && eq.separation() < t.separation);
        assert_residuals(&p, &eq)?;
        // The quartic's roots, found another way, contain it.
        if p.k < 1e6 {
            let roots = radial_roots(&p, r1).unwrap();
            prop_assert!(roots.iter().any(|root| root.class == RootClass::Physical
                && (root.separation / eq.separation() - 1.0).abs() < 1e-9), "{roots:?} vs {eq:?}");
        }
    }
}

#[test]
fn orbit_normal_closed_form_is_the_limit_of_newton_and_obeys_eq_8() {
    let p = Params::default();
    let omega = 1.0e-3;
    let eq = orbit_normal(&p, omega).unwrap();
    // Eq. (8): m GM/(rho^2 + z1^2)^(3/2) = k (l - 2 z1)/z1.
    let z1 = eq.state().r1.z;
    let lhs = p.m1 * p.gm / eq.r1().powi(3);
    let rhs = p.k * (p.l - 2.0 * z1) / z1;
    assert!((lhs / rhs - 1.0).abs() < 1e-12, "{lhs:e} {rhs:e}");
    // Newton for nearly equal masses lands next to the closed form.
    let q = Params {
        m1: p.m1 * (1.0 + 1e-7),
        ..p
    };
    let near = orbit_normal(&q, omega).unwrap();
    assert!((near.separation_vector() - eq.separation_vector()).norm() < 1e-6);
    assert!((near.com() - eq.com()).norm() < 1e-6);
    // A genuinely unequal pair tilts the separation.
    let unequal = Params {
        m1: 3.0,
        m2: 30.0,
        ..p
    };
    let tilted = orbit_normal(&unequal, omega).unwrap();
    assert!(tilted.separation_vector().x.abs() > 1e-9, "{tilted:?}");
    // By radius: the centre of mass at the asked distance.
    for q in [p, unequal] {
        let by_radius = orbit_normal_with_radius(&q, 7.1e6).unwrap();
        assert!((by_radius.com().norm() / 7.1e6 - 1.0).abs() < 1e-14);
    }
}

#[test]
fn errors_name_the_input_and_the_rule() {
    let p = Params::default();
    let text = |e: Error| e.to_string();
    assert!(text(along_track(&p, 6.0e6).unwrap_err()).contains("surface"));
    assert!(text(along_track(&Params { l: 2e7, ..p }, 7e6).unwrap_err()).contains("l < 2r"));
    assert!(text(along_track(&p, f64::NAN).unwrap_err()).contains("`r`"));
    assert!(text(orbit_normal(&p, -1.0).unwrap_err()).contains("`omega`"));
    assert!(text(orbit_normal(&Params { k: 0.0, ..p }, 1e-3).unwrap_err()).contains("k = 0"));
    assert!(text(orbit_normal(&p, 1e-2).unwrap_err()).contains("surface"));
    assert!(text(radial(&p, 6.0e6).unwrap_err()).contains("surface"));
    assert!(text(radial(&Params { m1: -1.0, ..p }, R1).unwrap_err()).contains("`m1`"));
}

/// Roots of the monic quartic `x^4 + c3 x^3 + c2 x^2 + c1 x + c0`, `c = [c0, c1, c2, c3]`.
fn quartic_roots(c: [f64; 4]) -> Vec<Complex<f64>> {
    #[rustfmt::skip]
    let m = Matrix4::new(
        0.0, 0.0, 0.0, -c[0],
        1.0, 0.0, 0.0, -c[1],
        0.0, 1.0, 0.0, -c[2],
        0.0, 0.0, 1.0, -c[3],
    );
    // try_new with an iteration limit: the plain complex_eigenvalues() has none.
    nalgebra::linalg::Schur::try_new(m, f64::EPSILON, 10_000)
        .expect("Schur decomposition of a companion matrix")
        .complex_eigenvalues()
        .iter()
        .copied()
        .collect()
}

fn contains(modes: &[Complex<f64>], z: Complex<f64>, tol: f64) -> bool {
    modes.iter().any(|m| (m - z).norm() < tol)
}

#[test]
fn radial_modes_match_hills_equations() {
    // Hill's linearised equations for the separation of a radial dumbbell with a spring,
    // in units of w: in plane (x radial, y along track),
    //   x'' - 2y' = 3x - K x - c x',  y'' + 2x' = -3y   (K = k/(m_red w^2), c = mu/(m_red w)),
    // characteristic (s^2 + c s + K - 3)(s^2 + 3) + 4 s^2 = 0; out of plane z'' = -4z; the
    // centre of mass's epicycle at +-i. Their error is the satellite's size over the orbit's,
    // ~3e-7, times the mode's frequency.
    for (k, mu) in [(0.001, 0.0), (0.05, 0.0), (0.001, 0.01), (1.0, 0.3)] {
        let p = Params {
            k,
            mu,
            ..Params::default()
        };
        let eq = radial(&p, R1).unwrap();
        let s = stability(&p, &eq).unwrap();
        let w = eq.omega();
        let kk = k / p.reduced_mass() / (w * w);
        let c = mu / p.reduced_mass() / w;
        // s^4 + c s^3 + (K + 4) s^2 + 3c s + 3(K - 3)
        let hill = quartic_roots([3.0 * (kk - 3.0), 3.0 * c, kk + 4.0, c]);
        let modes: Vec<Complex<f64>> = s.modes.iter().map(|m| m.eigenvalue / w).collect();
        let tol = 1e-5 * (1.0 + kk.sqrt());
        for &z in &hill {
            assert!(
                contains(&modes, z, tol),
                "k = {k}, mu = {mu}: {z} not in {modes:?}"
            );
        }
        for z in [2.0, -2.0, 1.0, -1.0] {
            let z = Complex::new(0.0, z);
            assert!(
                contains(&modes, z, tol),
                "k = {k}: roll / epicycle {z} not in {modes:?}"
            );
        }
        assert_eq!(s.verdict, Verdict::SpectrallyStable, "{s:?}");
        if mu == 0.0 {
            assert_eq!(s.damped_count(), 0, "{s:?}");
            assert!(s.modes.iter().all(|m| m.eigenvalue.re.abs() <= s.tolerance));
        } else {
            // Every mode that Hill's equations damp by more than twice the tolerance is
            // classified damped (the stretch, and the pitch coupled to it by Coriolis where
            // that coupling is resolvable); the roll and the epicycle do not stretch the
            // spring and stay neutral.
            for z in hill.iter().filter(|z| z.re * w < -2.0 * s.tolerance) {
                let m = s
                    .modes
                    .iter()
                    .find(|m| (m.eigenvalue / w - z).norm() < tol)
                    .unwrap();
                assert_eq!(m.class, ModeClass::Damped, "{z}: {s:?}");
            }
            assert!(s.damped_count() >= 2, "{s:?}");
        }
    }
}

#[test]
fn rigid_limits_of_the_other_families() {
    // Hill's equations for a rigid rod (k -> inf), units of w: along track the pitch grows
    // as sqrt(3); along the orbit normal the modes solve s^4 - s^2 + 4 = 0, that is
    // s^2 = (1 +- i sqrt(15))/2. Corrections: m w^2/k ~ 1e-9 here and the size ratio.
    let p = Params {
        k: 1e4,
        ..Params::default()
    };
    let s1 = along_track(&p, R1).unwrap();
    let st1 = stability(&p, &s1).unwrap();
    assert_eq!(st1.verdict, Verdict::Unstable);
    assert!(
        (st1.growth_rate / s1.omega() - 3f64.sqrt()).abs() < 1e-6,
        "{st1:?}"
    );
    let s2 = orbit_normal(&p, s1.omega()).unwrap();
    let st2 = stability(&p, &s2).unwrap();
    assert_eq!(st2.verdict, Verdict::Unstable);
    let modes: Vec<Complex<f64>> = st2
        .modes
        .iter()
        .map(|m| m.eigenvalue / s2.omega())
        .collect();
    let root15 = 15f64.sqrt();
    let squares = [
        Complex::new(0.5, root15 / 2.0),
        Complex::new(0.5, -root15 / 2.0),
    ];
    for z in squares.iter().flat_map(|q| [q.sqrt(), -q.sqrt()]) {
        assert!(contains(&modes, z, 1e-6), "{z} not in {modes:?}");
    }
    let growing = st2
        .modes
        .iter()
        .filter(|m| m.class == ModeClass::Growing)
        .count();
    assert_eq!(growing, 2);
}

#[test]
fn the_full_spectrum_is_the_modes_plus_the_orbits_neutral_ones() {
    let unequal = Params {
        m1: 3.0,
        m2: 30.0,
        ..Params::default()
    };
    let damped = Params { mu: 0.1, ..unequal };
    for (p, eq) in [
        (Params::default(), radial(&Params::default(), R1).unwrap()),
        (damped, orbit_normal(&damped, 1.05e-3).unwrap()),
        (unequal, along_track(&unequal, 8e6).unwrap()),
        (damped, radial(&damped, R1).unwrap()),
    ] {
        let s = stability(&p, &eq).unwrap();
        assert_eq!(s.eigenvalues.len(), 12);
        assert_eq!(s.modes.len(), 8);
        let mut rest = s.eigenvalues.clone();
        for m in &s.modes {
            let i = rest.iter().position(|z| *z == m.eigenvalue).unwrap();
            rest.remove(i);
        }
        // What is left is the orbit's four, exactly (the double zero of the Jordan block and
        // +-i w); tests/modes.rs holds all twelve against the Schur form of another
        // linearisation.
        rest.sort_by(|a, b| a.im.total_cmp(&b.im));
        let mut orbit = s.orbit_eigenvalues.to_vec();
        orbit.sort_by(|a, b| a.im.total_cmp(&b.im));
        assert_eq!(rest, orbit, "{:?}", eq.kind());
    }
}

#[test]
fn jacobian_at_an_equilibrium_matches_central_differences() {
    let p = Params {
        mu: 0.05,
        m1: 4.0,
        ..Params::default()
    };
    let eq = orbit_normal(&p, 1.07e-3).unwrap();
    let y = eq.state().to_flat();
    let model = Rotating::new(p, eq.omega());
    let j = jacobian(&p, eq.omega(), &y);
    for c in 0..12 {
        // Steps small against the separation (2 m) and its rate.
        let h = if c < 6 { 1e-3 } else { 1e-6 };
        let (mut plus, mut minus) = (y, y);
        plus[c] += h;
        minus[c] -= h;
        let (mut fp, mut fm) = ([0.0; 12], [0.0; 12]);
        model.rhs(0.0, &plus, &mut fp);
        model.rhs(0.0, &minus, &mut fm);
        for r in 0..12 {
            let numeric = (fp[r] - fm[r]) / (plus[c] - minus[c]);
            // Rounding of the accelerations: gravity and centrifugal terms of 8 m/s^2, each
            // through ~15 roundings, so ~30 eps 8 m/s^2 over the step 2h, worst case; plus
            // the truncation h^2 f'''/6 relative to the entry (f''' ~ f'/rho^2, rho = 2 m).
            let tol = 32.0 * f64::EPSILON * 8.0 / h + 1e-6 * j[(r, c)].abs();
            assert!(
                (numeric - j[(r, c)]).abs() < tol,
                "({r},{c}): {numeric:e} vs {:e}",
                j[(r, c)]
            );
        }
    }
}

#[test]
fn an_equilibrium_reloads_from_its_parts_and_refuses_numbers_no_family_gives() {
    let p = paper(0.07);
    for eq in [
        radial(&p, R1).unwrap(),
        along_track(&p, 7e6).unwrap(),
        orbit_normal(&Params { m1: 7.0, ..p }, 1.1e-3).unwrap(),
    ] {
        assert_eq!(Equilibrium::from_parts(&eq.parts()).unwrap(), eq);
        // Its reference is its own numbers, marked as a stationary motion.
        let r = eq.reference();
        assert_eq!(
            (r.omega(), r.com(), r.separation_vector(), r.extension()),
            (eq.omega(), eq.com(), eq.separation_vector(), eq.extension())
        );
        assert!(r.is_stationary());
        let refused = |parts: EquilibriumParts| {
            assert!(
                matches!(
                    Equilibrium::from_parts(&parts),
                    Err(Error::NoEquilibrium { .. })
                ),
                "{parts:?}"
            )
        };
        refused(EquilibriumParts {
            omega: f64::NAN,
            ..eq.parts()
        });
        refused(EquilibriumParts {
            omega: 0.0,
            ..eq.parts()
        });
        refused(EquilibriumParts {
            separation_vector: Vector3::zeros(),
            ..eq.parts()
        });
        refused(EquilibriumParts {
            com: Vector3::new(1e200, 0.0, 0.0),
            ..eq.parts()
        });
        let mut moving = eq.parts();
        moving.state.v1.x = 1.0;
        refused(moving);
    }
}
