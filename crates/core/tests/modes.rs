//! `Stability`'s eigenvectors, mode names and per-mode rates: the eigenvectors against the
//! analytic Jacobian of the absolute coordinates (another linearisation than the one the
//! stability module builds), the names, frequencies and rates against Hill's equations with
//! the spring's pre-tension (tests/common/hill.rs), and the three kinds of rate.

mod common;

use common::hill;
use common::paper::R1;
use nalgebra::{Complex, SMatrix, SVector};
use springsat::stability::jacobian;
use springsat::{
    Equilibrium, ModeName, ModeRate, Params, RateStatus, Stability, along_track, orbit_normal,
    radial, stability,
};

type C = Complex<f64>;

/// The default parameters with stiffness `kappa` in units of `m_red GM / R1^3` (about
/// `(w_s / w)^2`) and friction `c` in units of `m_red sqrt(GM / R1^3)` (about `mu / (m_red w)`).
fn params(kappa: f64, c: f64) -> Params {
    let d = Params::default();
    let w2 = d.gm / R1.powi(3);
    Params {
        k: kappa * d.reduced_mass() * w2,
        mu: c * d.reduced_mass() * w2.sqrt(),
        ..d
    }
}

/// `kappa = k / (m_red w^2)` and `c = mu / (m_red w)` of the model at its own rate `w`.
fn hill_units(p: &Params, eq: &Equilibrium) -> (f64, f64) {
    let w = eq.omega();
    let m_red = p.reduced_mass();
    (p.k / (m_red * w * w), p.mu / (m_red * w))
}

/// What Hill's equations leave out, relative: `(|d| / |R|)^2` for equal masses (the first
/// order cancels by symmetry), `|d| / |R|` otherwise.
fn size_floor(p: &Params, eq: &Equilibrium) -> f64 {
    let ratio = eq.separation() / eq.com().norm();
    if p.m1 == p.m2 { ratio * ratio } else { ratio }
}

/// The eigenvalues (units of `w`) with a name, each with its tolerance (units of `w`) and share.
fn named(s: &Stability, w: f64, name: ModeName) -> Vec<(C, f64, f64)> {
    (0..12)
        .filter(|&i| s.mode_names[i] == name)
        .map(|i| {
            (
                s.eigenvalues[i] / w,
                s.eigenvalue_tolerances[i] / w,
                s.mode_shares[i],
            )
        })
        .collect()
}

/// The Jacobian of the rotating-frame equations in the documented coordinates
/// `[dR, dd, dR', dd']`, from the analytic Jacobian of `[r1, r2, v1, v2]` (`jacobian`):
/// `J_x = T^-1 J_y T` with `dr1 = dR + (m2/M) dd`, `dr2 = dR - (m1/M) dd`.
fn documented_jacobian(p: &Params, eq: &Equilibrium) -> SMatrix<f64, 12, 12> {
    let j = jacobian(p, eq.omega(), &eq.state().to_flat());
    let (c1, c2) = (p.m1 / p.total_mass(), p.m2 / p.total_mass());
    let mut to_points = SMatrix::<f64, 12, 12>::zeros();
    let mut to_documented = SMatrix::<f64, 12, 12>::zeros();
    for block in [0, 6] {
        for i in 0..3 {
            // dr1, dr2 from dR, dd.
            to_points[(block + i, block + i)] = 1.0;
            to_points[(block + i, block + 3 + i)] = c2;
            to_points[(block + 3 + i, block + i)] = 1.0;
            to_points[(block + 3 + i, block + 3 + i)] = -c1;
            // dR, dd from dr1, dr2.
            to_documented[(block + i, block + i)] = c1;
            to_documented[(block + i, block + 3 + i)] = c2;
            to_documented[(block + 3 + i, block + i)] = 1.0;
            to_documented[(block + 3 + i, block + 3 + i)] = -1.0;
        }
    }
    to_documented * j * to_points
}

fn column(s: &Stability, j: usize) -> SVector<C, 12> {
    s.eigenvectors.column(j).into_owned()
}

/// The largest ratio over the rows of `|J x - z y|_i` to `rounding` times the size of the
/// row's terms, `(sum_k |J_ik| + |z|) max(|x|, |y|)` (the largest entries: a small entry of an
/// eigenvector carries the rounding of the larger terms it was computed from), plus
/// `absolute` times the size of `x`'s positions in the acceleration rows (the analytic
/// Jacobian's own error there).
fn residual_ratio(
    j: &SMatrix<f64, 12, 12>,
    x: &SVector<C, 12>,
    z: C,
    y: &SVector<C, 12>,
    rounding: f64,
    absolute: f64,
) -> f64 {
    let largest = |v: &SVector<C, 12>| v.iter().map(|c| c.norm()).fold(0.0, f64::max);
    let scale = largest(x).max(largest(y));
    let positions = (0..6).map(|k| x[k].norm()).fold(0.0, f64::max);
    (0..12)
        .map(|i| {
            let mut value = -z * y[i];
            for k in 0..12 {
                value += x[k] * j[(i, k)];
            }
            let row: f64 = (0..12).map(|k| j[(i, k)].abs()).sum();
            let floor = if i >= 6 { absolute * positions } else { 0.0 };
            value.norm() / (rounding * (row + z.norm()) * scale + floor)
        })
        .fold(0.0, f64::max)
}

/// Equilibria of every family, soft to stiff, with and without friction, equal and unequal
/// masses.
fn cases() -> Vec<(Params, Equilibrium)> {
    let mut out = Vec::new();
    for (k, mu, m2) in [
        (1e-3, 0.0, 10.0),
        (1e-3, 1e-2, 10.0),
        (0.07, 1e-3, 3.0),
        (1.0, 0.3, 10.0),
        (2.0e-5, 1e-3, 10.0),
        (1e4, 0.1, 10.0),
        (1e9, 1.0, 3.0),
    ] {
        let p = Params {
            k,
            mu,
            m2,
            ..Params::default()
        };
        let s3 = radial(&p, R1).unwrap();
        out.push((p, along_track(&p, R1).unwrap()));
        out.push((p, orbit_normal(&p, s3.omega()).unwrap()));
        out.push((p, s3));
    }
    out
}

#[test]
fn eigenvectors_solve_the_absolute_coordinates_linearisation() {
    for (p, eq) in cases() {
        let s = stability(&p, &eq).unwrap();
        let w = eq.omega();
        let j = documented_jacobian(&p, &eq);
        // The analytic Jacobian's own error: the tension from the absolute positions carries
        // k eps |r| (its documentation), an error of k eps |r| / (m |d|) in the acceleration
        // per unit displacement; the eigenvectors' own error is a rounding of the terms of
        // each row, a few hundred eps of them (the entries of the linearisation come out of
        // about a dozen roundings, the refinement adds n + 1: the stability module's bound).
        let m_min = p.m1.min(p.m2);
        let tension_error = p.k * f64::EPSILON * eq.com().norm() / (m_min * eq.separation());
        let rounding = 8.0 * 14.0 * f64::EPSILON;
        let mut worst: f64 = 0.0;
        for i in 0..12 {
            let z = s.eigenvalues[i];
            let x = column(&s, i);
            // The Jordan block's second column: J g = v (the first zero's column).
            let (target, shift) = if i > 0 && z == C::new(0.0, 0.0) && s.eigenvalues[i - 1] == z {
                (column(&s, i - 1), C::new(1.0, 0.0))
            } else {
                (x, z)
            };
            let ratio = residual_ratio(&j, &x, shift, &target, rounding, 4.0 * tension_error);
            worst = worst.max(ratio);
            assert!(
                ratio <= 1.0,
                "{:?} k = {}, mu = {}: column {i} ({}, {}) residual / allowed {ratio:e}",
                eq.kind(),
                p.k,
                p.mu,
                s.mode_names[i],
                z / w
            );
            if shift != z {
                continue;
            }
            // Normalised: the position part of unit norm, its largest entry real positive.
            let positions: f64 = (0..6).map(|k| x[k].norm_sqr()).sum::<f64>().sqrt();
            assert!((positions - 1.0).abs() < 1e-14, "{positions}");
            let big = (0..6)
                .max_by(|&a, &b| x[a].norm().total_cmp(&x[b].norm()))
                .unwrap();
            assert!(x[big].im == 0.0 && x[big].re > 0.0, "{}", x[big]);
        }
        println!(
            "{:?} k = {}, mu = {}, m2 = {}: worst residual / allowed {worst:.2e}",
            eq.kind(),
            p.k,
            p.mu,
            p.m2
        );
        // Conjugate eigenvalues have conjugate columns, exactly.
        for i in 0..12 {
            let z = s.eigenvalues[i];
            if z.im != 0.0 {
                // (Along the track the roll and the tilt share the eigenvalue +-i w.)
                let mirrored = (0..12).any(|k| {
                    s.eigenvalues[k] == z.conj()
                        && column(&s, k) == column(&s, i).map(|c| c.conj())
                        && s.mode_names[k] == s.mode_names[i]
                });
                assert!(mirrored, "{:?}: column {i} ({z})", eq.kind());
            }
        }
        // The Jordan block's generalised vector is orthogonal to the rotation.
        let zero = (0..12)
            .find(|&k| s.eigenvalues[k] == C::new(0.0, 0.0))
            .unwrap();
        let overlap: C = column(&s, zero)
            .iter()
            .zip(column(&s, zero + 1).iter())
            .map(|(a, b)| a.conj() * b)
            .sum();
        assert!(overlap.norm() < 1e-9, "{overlap}");
    }
}

#[test]
fn the_spectrum_is_the_absolute_linearisations() {
    // The twelve eigenvalues against the Schur form of the absolute coordinates' Jacobian (a
    // separate computation; its double zero splits by rounding into +-sqrt(eps |J|)).
    for (p, eq) in cases().into_iter().filter(|(p, _)| p.k <= 1e-3) {
        let s = stability(&p, &eq).unwrap();
        let w = eq.omega();
        let j = documented_jacobian(&p, &eq);
        let mut schur: Vec<C> = nalgebra::linalg::Schur::try_new(j, f64::EPSILON, 10_000)
            .unwrap()
            .complex_eigenvalues()
            .iter()
            .copied()
            .collect();
        for z in &s.eigenvalues {
            let i = (0..schur.len())
                .min_by(|&a, &b| (schur[a] - z).norm().total_cmp(&(schur[b] - z).norm()))
                .unwrap();
            // The unrefined Schur values err by up to sqrt(eps |J|) ~ 1e-8 |J| at the double
            // zero, eps |J| / gap elsewhere.
            assert!(
                (schur[i] - z).norm() < 1e-5 * w,
                "{:?}: {z} vs {:?}",
                eq.kind(),
                schur
            );
            schur.remove(i);
        }
        assert_eq!(s.eigenvalues.len(), 12);
        assert_eq!(s.mode_names.len(), 12);
        assert_eq!(s.mode_shares.len(), 12);
        assert_eq!(s.eigenvalue_tolerances.len(), 12);
        for (z, t) in s.orbit_eigenvalues.iter().zip([0.0; 4]) {
            let i = (0..12).find(|&k| s.eigenvalues[k] == *z).unwrap();
            assert_eq!(s.mode_names[i], ModeName::Orbit);
            assert_eq!(s.eigenvalue_tolerances[i], t);
        }
    }
}

/// The named modes of the radial family: two of each separation name, six orbit.
fn assert_counts(s: &Stability, counts: [usize; 4]) {
    for (name, count) in ModeName::ALL.iter().zip(counts) {
        let n = s.mode_names.iter().filter(|m| *m == name).count();
        assert_eq!(n, count, "{name}: {:?}", s.mode_names);
    }
}

/// The summary's frequency and rate against a Hill root `s` (units of `w`), to `allowed`
/// (1/s); an undetermined rate against the bound it is below.
fn assert_rate(rate: &ModeRate, s: C, w: f64, allowed: f64, what: &str) {
    // Measured: up to 0.70 of `allowed` for a frequency, 0.47 for a rate (the radial motion
    // near its threshold, kappa = 3.3 .. 5).
    println!(
        "{what}: frequency error / allowed {:.3e}, rate error / allowed {:.3e}",
        (rate.frequency - s.im.abs() * w).abs() / allowed,
        rate.decay_rate
            .map_or(0.0, |v| (v + s.re * w).abs() / allowed)
    );
    assert!(
        (rate.frequency - s.im.abs() * w).abs() <= allowed,
        "{what}: frequency {} vs Hill {} (allowed {allowed:e})",
        rate.frequency,
        s.im.abs() * w
    );
    match rate.status {
        RateStatus::Determined => {
            let value = rate.decay_rate.unwrap();
            assert!(
                (value + s.re * w).abs() <= allowed,
                "{what}: rate {value:e} vs Hill {:e} (allowed {allowed:e})",
                -s.re * w
            );
        }
        RateStatus::Undetermined => {
            assert_eq!(rate.decay_rate, None, "{what}");
            // The true rate is within the bound that hides it.
            assert!(
                (s.re * w).abs() <= rate.tolerance + allowed,
                "{what}: undetermined, but Hill's rate is {:e} (bound {:e})",
                -s.re * w,
                rate.tolerance
            );
        }
        RateStatus::ExactlyNeutral => {
            assert_eq!(rate.decay_rate, Some(0.0), "{what}");
            assert!((s.re * w).abs() <= allowed, "{what}: Hill {s}");
        }
    }
}

/// What Hill's equations may miss in a root (1/s), plus the mode's own `tolerance`: terms of
/// relative size `floor` (the gravity's expansion to second order, coefficients of order one
/// such as the 3/2 of the gradient's and the 3/4 of the orbital rate's), which move a root by
/// its condition times that, and the coupling to the centre of mass's epicycle
/// (`HillRoot::epicycle_coupling`); 64 eps of the root for the polynomial's own rounding.
fn hill_allowance(eq: &Equilibrium, floor: f64, tolerance: f64, root: &hill::HillRoot) -> f64 {
    let ratio = eq.separation() / eq.com().norm();
    let coupling = ratio * ratio * root.epicycle_coupling();
    tolerance
        + (4.0 * floor * root.condition + coupling + 64.0 * f64::EPSILON * root.s.norm())
            * eq.omega()
}

/// The shares of a column's mass-weighted norm: the centre of mass's, and the separation's
/// own split along `e_d`, along `e_p` and across both (each a fraction of the separation's).
fn shares_of(
    p: &Params,
    x: &SVector<C, 12>,
    e_d: &nalgebra::Vector3<f64>,
    e_p: &nalgebra::Vector3<f64>,
) -> (f64, [f64; 3]) {
    let e_o = e_d.cross(e_p);
    let com = p.total_mass() * (0..3).map(|k| x[k].norm_sqr()).sum::<f64>();
    let along = |e: &nalgebra::Vector3<f64>| {
        let c: C = (0..3).map(|k| x[3 + k] * e[k]).sum();
        c.norm_sqr()
    };
    let sep = [along(e_d), along(e_p), along(&e_o)];
    let total: f64 = sep.iter().sum();
    let weighted = p.reduced_mass() * total;
    (com / (com + weighted), sep.map(|v| v / total))
}

/// Counts of each status among the pitch summaries checked.
#[derive(Default)]
struct Seen {
    determined: usize,
    undetermined: usize,
}

/// The in-plane modes of a radial or along-track motion against Hill's roots: each named
/// eigenvalue is a root Hill's eigenvector names the same, with Hill's share; the summaries
/// are the least damped root of each name; the roll is the out-of-plane frequency, exactly
/// neutral with or without friction.
fn check_in_plane(p: &Params, eq: &Equilibrium, seen: &mut Seen) {
    let s = stability(p, eq).unwrap();
    let w = eq.omega();
    let (kappa, c) = hill_units(p, eq);
    let floor = size_floor(p, eq);
    let (roots, roll_root, share_at): (_, _, fn(C) -> f64) = match eq.kind() {
        springsat::EquilibriumKind::Radial => (
            hill::radial_in_plane(kappa, c),
            hill::roll(3.0),
            hill::radial_pitch_share,
        ),
        _ => (
            hill::along_track_in_plane(kappa, c),
            hill::roll(0.0),
            hill::along_track_pitch_share,
        ),
    };
    let what = format!(
        "{:?} kappa = {kappa:.4}, c = {c:.4}, m2 = {}",
        eq.kind(),
        p.m2
    );
    assert_counts(&s, [6, 2, 2, 2]);
    let is_pitch = hill::pitch_roots(&roots);
    let lead = |pitch: bool| {
        (0..4)
            .filter(|&i| is_pitch[i] == pitch)
            .max_by(|&a, &b| {
                roots[a]
                    .s
                    .re
                    .total_cmp(&roots[b].s.re)
                    .then(roots[a].s.im.total_cmp(&roots[b].s.im))
            })
            .map(|i| roots[i])
            .unwrap()
    };
    let (hill_pitch, hill_stretch) = (lead(true), lead(false));
    let (pitch, stretch, roll) = (s.pitch.unwrap(), s.stretch.unwrap(), s.roll.unwrap());
    for (rate, root, name) in [
        (&pitch, &hill_pitch, "pitch"),
        (&stretch, &hill_stretch, "stretch"),
        (&roll, &roll_root, "roll"),
    ] {
        let allowed = hill_allowance(eq, floor, rate.tolerance, root);
        assert_rate(rate, root.s, w, allowed, &format!("{what} {name}"));
    }
    // Each named eigenvalue is a Hill root of its name, its separation moving across and
    // along the line as Hill's eigenvector; its share is the documented one.
    let e_d = eq.separation_vector().normalize();
    let e_p = nalgebra::Vector3::z().cross(&e_d).normalize();
    for i in 0..12 {
        let name = s.mode_names[i];
        let x = column(&s, i);
        let (com, sep) = shares_of(p, &x, &e_d, &e_p);
        let expected = match name {
            ModeName::Orbit => com,
            ModeName::Pitch => sep[1] * (1.0 - com),
            ModeName::Roll => sep[2] * (1.0 - com),
            ModeName::Stretch => sep[0] * (1.0 - com),
        };
        assert!(
            (s.mode_shares[i] - expected).abs() < 1e-14,
            "{what} {name}: {expected}"
        );
        if !matches!(name, ModeName::Pitch | ModeName::Stretch) {
            continue;
        }
        let z = s.eigenvalues[i] / w;
        let tolerance = s.eigenvalue_tolerances[i];
        let k = (0..4)
            .min_by(|&a, &b| (roots[a].s - z).norm().total_cmp(&(roots[b].s - z).norm()))
            .unwrap();
        let root = roots[k];
        assert!(
            (root.s - z).norm() * w <= hill_allowance(eq, floor, tolerance, &root),
            "{what} {name}: {z} vs Hill {roots:?}"
        );
        assert_eq!(
            is_pitch[k],
            name == ModeName::Pitch,
            "{what} {name}: {z} vs {roots:?}"
        );
        // The separation's share across the line against Hill's eigenvector: its error is
        // that of Hill's root (the share's change over the root's allowance, either way) and
        // of its rows (terms of relative size floor, a few of them).
        let step = hill_allowance(eq, floor, 0.0, &root) / w;
        let moved = [C::new(step, 0.0), C::new(0.0, step)]
            .iter()
            .flat_map(|&d| [share_at(root.s + d), share_at(root.s - d)])
            .map(|other| (other - root.pitch_share).abs())
            .fold(0.0, f64::max);
        let allowed = moved + 10.0 * floor + 1e-14;
        let across = sep[1] / (sep[0] + sep[1]);
        assert!(
            (across - root.pitch_share).abs() <= allowed,
            "{what} {name}: across {across} vs Hill {} (allowed {allowed:e})",
            root.pitch_share
        );
    }
    // The roll: exactly neutral whatever the friction (a damper along the line exerts no
    // force out of the plane); without friction nothing is damped and every mode is
    // exactly neutral but along the track the growing pitch.
    assert_eq!(roll.status, RateStatus::ExactlyNeutral, "{what}");
    if c == 0.0 {
        assert_eq!(stretch.status, RateStatus::ExactlyNeutral, "{what}");
    } else {
        assert_eq!(stretch.status, RateStatus::Determined, "{what}");
    }
    match pitch.status {
        RateStatus::Undetermined => seen.undetermined += 1,
        RateStatus::Determined => seen.determined += 1,
        RateStatus::ExactlyNeutral => assert_eq!(c, 0.0, "{what}"),
    }
    println!(
        "{what}: pitch {:.5} w share {:.4} rate {:?} ({}), stretch {:.4} w rate {:?}",
        pitch.frequency / w,
        named(&s, w, ModeName::Pitch)[0].2,
        pitch.decay_rate,
        pitch.status,
        stretch.frequency / w,
        stretch.decay_rate
    );
}

#[test]
fn radial_names_frequencies_and_rates_follow_hills_equations() {
    // From the family's threshold (kappa -> 3, the lower in-plane mode radial) through the
    // crossing at kappa = 6 (both modes half and half, the lower at the orbit's frequency) to
    // rigid links; without friction, light and heavy friction; equal and unequal masses.
    let mut seen = Seen::default();
    for kappa in [3.3, 4.0, 5.0, 7.5, 10.0, 20.0, 100.0, 1e4, 1e8] {
        for c in [0.0, 0.01, 0.3, 2.0] {
            let p = params(kappa, c);
            check_in_plane(&p, &radial(&p, R1).unwrap(), &mut seen);
            let unequal = Params { m2: 3.0, ..p };
            check_in_plane(&unequal, &radial(&unequal, R1).unwrap(), &mut seen);
        }
    }
    // Both cases occur: a stiff link's pitch is damped at ~6 c / kappa^2 w, below its bound.
    assert!(seen.undetermined > 0 && seen.determined > 0);
}

#[test]
fn along_track_names_frequencies_and_rates_follow_hills_equations() {
    // Along the track the pitch grows (Hill: s^2 -> 3 for a rigid link) and the roll's
    // frequency is the orbit's (the unstressed spring exerts no torque out of the plane).
    let mut seen = Seen::default();
    for kappa in [2.0, 10.0, 100.0, 1e4, 1e8] {
        for c in [0.0, 0.3, 2.0] {
            let p = params(kappa, c);
            let eq = along_track(&p, R1).unwrap();
            check_in_plane(&p, &eq, &mut seen);
            // Both points on the circle of radius r: each one's out-of-plane motion is
            // z'' = -(GM / r^3) z = -w^2 z exactly, so the roll is the orbit's rate to its
            // rounding, not to Hill's accuracy; the eigenvector sets it apart from the tilt.
            let s = stability(&p, &eq).unwrap();
            let roll = s.roll.unwrap();
            assert!(
                (roll.frequency - eq.omega()).abs()
                    <= roll.tolerance + 4.0 * f64::EPSILON * eq.omega(),
                "{roll:?}"
            );
            let floor = size_floor(&p, &eq);
            for (z, tolerance, share) in named(&s, eq.omega(), ModeName::Roll) {
                assert!(
                    share > 1.0 - 10.0 * floor && z.re.abs() <= tolerance,
                    "{z} {share}"
                );
            }
            let pitch = s.pitch.unwrap();
            assert!(
                pitch.decay_rate.unwrap() < 0.0 && pitch.frequency == 0.0,
                "{pitch:?}"
            );
        }
    }
    assert_eq!(seen.undetermined, 0);
}

#[test]
fn orbit_normal_modes_follow_hills_equations() {
    // Across the line (both directions roll): s^4 - s^2 + 4 = 0, a quadruple, two of its
    // roots growing at Re sqrt((1 + i sqrt(15)) / 2) = 1.118 w with frequency 0.866 w; along
    // it the stretch s^2 + c s + kappa + 1 = 0. No pitch.
    for kappa in [10.0, 1e3, 1e6] {
        for c in [0.0, 0.5] {
            for m2 in [10.0, 3.0] {
                let p = Params {
                    m2,
                    ..params(kappa, c)
                };
                let w0 = radial(&p, R1).unwrap().omega();
                let eq = orbit_normal(&p, w0).unwrap();
                let s = stability(&p, &eq).unwrap();
                let w = eq.omega();
                let (kappa_w, c_w) = hill_units(&p, &eq);
                let floor = size_floor(&p, &eq);
                let what = format!("kappa = {kappa}, c = {c}, m2 = {m2}");
                assert_counts(&s, [6, 0, 4, 2]);
                assert_eq!(s.pitch, None, "{what}");
                let across = hill::orbit_normal_across();
                let along = hill::orbit_normal_along(kappa_w, c_w);
                for (name, roots) in [(ModeName::Roll, &across), (ModeName::Stretch, &along)] {
                    for (z, tolerance, share) in named(&s, w, name) {
                        let root = roots
                            .iter()
                            .min_by(|a, b| (a.s - z).norm().total_cmp(&(b.s - z).norm()))
                            .unwrap();
                        assert!(
                            (root.s - z).norm() * w
                                <= hill_allowance(&eq, floor, tolerance * w, root),
                            "{what} {name}: {z} vs {roots:?}"
                        );
                        assert!(share > 1.0 - 10.0 * floor, "{what} {name}: share {share}");
                    }
                }
                let roll = s.roll.unwrap();
                let lead = across
                    .iter()
                    .max_by(|a, b| a.s.re.total_cmp(&b.s.re))
                    .unwrap();
                assert_rate(
                    &roll,
                    lead.s,
                    w,
                    hill_allowance(&eq, floor, roll.tolerance, lead),
                    &what,
                );
                assert_eq!(roll.status, RateStatus::Determined, "{what}");
                assert!(roll.decay_rate.unwrap() < 0.0);
                let stretch = s.stretch.unwrap();
                let lead = along
                    .iter()
                    .max_by(|a, b| a.s.re.total_cmp(&b.s.re))
                    .unwrap();
                assert_rate(
                    &stretch,
                    lead.s,
                    w,
                    hill_allowance(&eq, floor, stretch.tolerance, lead),
                    &what,
                );
                let expected = if c == 0.0 {
                    RateStatus::ExactlyNeutral
                } else {
                    RateStatus::Determined
                };
                assert_eq!(stretch.status, expected, "{what}");
            }
        }
    }
}

#[test]
fn the_pitch_rate_has_no_boundary_where_the_epicycle_crosses_its_bound() {
    // The main job's map (mu = 1e-3 kg/s, k = 10^-5.5 .. 0.1, r1 = 6600 .. 42000 km): where
    // the slowest damped mode is the centre of mass's epicycle at the level of rounding
    // (decay_rate below 1e-12 1/s), the pitch's own rate is determined and Hill's.
    let mut epicycle_cells = 0;
    for i in 0..12 {
        let k = 10f64.powf(-5.5 + 4.5 * f64::from(i) / 11.0);
        for j in 0..6 {
            let r1 = 6.6e6 + (4.2e7 - 6.6e6) * f64::from(j) / 5.0;
            let p = Params {
                k,
                mu: 1e-3,
                ..Params::default()
            };
            let Ok(eq) = radial(&p, r1) else { continue };
            let s = stability(&p, &eq).unwrap();
            let pitch = s.pitch.unwrap();
            if s.decay_rate < 1e-12 {
                epicycle_cells += 1;
            }
            assert_eq!(
                pitch.status,
                RateStatus::Determined,
                "k = {k}, r1 = {r1}: {pitch:?}"
            );
            check_in_plane(&p, &eq, &mut Seen::default());
        }
    }
    assert!(epicycle_cells > 10, "{epicycle_cells}");
}
