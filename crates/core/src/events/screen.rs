//! Screens of the built-in events: proofs, from what is known at a step's two ends, that an
//! event function has no zero inside the step, so that the step needs no interpolant for
//! it (see [`crate::ode::Event`] for the search a step that is not cleared gets).
//!
//! # The bounds over a step
//! Every built-in event is a function of the relative state `s = (R, d, V, u = d')`, whose
//! motion is, with `m` the reduced mass, `K = k/m`, `c = mu/m`, `x = |d| - l` the extension:
//! - the centre of mass: `R'' = -GM R/|R|^3 + dA`, where `dA` (the tidal coupling of the
//!   satellite's size) is at most `3 GM mu1 mu2 |d|^2 / s^4` (`mu_i = m_i/M`, `s` the least
//!   distance from the planet's centre of the segment `r2 r1`: the second-order remainder
//!   of `x/|x|^3` about `R`, whose second derivative has norm `6/|x|^4`). So its specific
//!   energy `e = |V|^2/2 - GM/|R|` changes at most at `|V| |dA|`, its angular momentum
//!   `H = |R x V|` at most at `|R| |dA|`, and `|R|` stays between the periapsis and the
//!   apoapsis of the Keplerian orbit of the extreme `(e, H)`, since
//!   `|R|'^2 = 2 e + 2 GM/|R| - H^2/|R|^2 >= 0` at every instant;
//! - the separation: `d'' = G - (k x + mu x') d/(m |d|)`, `G = -GM (r1/|r1|^3 - r2/|r2|^3)`
//!   the tidal difference, at most `2 GM |d| / s^3`. The spring is central, so `L = d x u`
//!   changes at most at `|d| |G|` and the transverse rate is `|u_perp| = |L|/|d|`; the
//!   extension obeys `x'' + c x' + K x = F`, `F = |u_perp|^2/|d| + d.G/|d|` (the centrifugal
//!   and tidal forcing), so the energy about the extension `x_s = F_s/K` where the spring
//!   balances the start's forcing `F_s`, `E = x'^2 + K (x - x_s)^2`, has `sqrt(E)` growing at
//!   most at `|F - F_s| <= (t - t0) sup |F'|` forward in time (friction only lowers it; it
//!   raises it backward, by at most `c sqrt(E)`; without a spring, at `|F|` about 0). That
//!   bounds `|x - x_s|` by `sqrt(E/K)` and `|x'|` by `sqrt(E)` over a step of any length.
//!
//! These growth rates depend on the bounds themselves (through `|d|`, `s`, `|V|`), so the
//! bounds are a candidate that is checked: if the growth over the step from the start's
//! values stays strictly inside the candidate, the motion cannot leave it (at its first exit
//! it would have grown less than the candidate allows), and the grown values are valid
//! bounds over the whole step ([`StepBounds::new`]). Each screen then bounds a derivative of
//! its function over the step from these and takes the Taylor expansions from both ends
//! ([`lower_bound`]): the function keeps its sign if both stay beyond zero by a margin of 64
//! ulps of its scale.
//!
//! The bounds are those of the exact motion through the step's ends: the interpolant differs
//! from it by the integration's own error, so a dip of the interpolant through zero that is
//! shallower than that error may be cleared (it is no property of the motion).

use nalgebra::Vector3;

use crate::model::{Model, Relative, RelativeState, attitude, orbital_angles, tidal_difference};
use crate::ode::OdeSystem;
use crate::ode::events::{SUMMARY_WIDTH, Screen, Summary};
use crate::params::Params;

/// The function a built-in event watches, as its screen bounds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Watched {
    /// Either point at the planet's surface (the impact).
    Impact,
    /// The extension minus `offset`, m (the extension, the separation, the slack without
    /// friction).
    Extension {
        /// The value the extension crosses, m.
        offset: f64,
    },
    /// The tension `k x + mu x'`, N (the slack with friction).
    Tension,
    /// The radial velocity `R . V`, m^2/s (periapsis and apoapsis).
    RadialVelocity,
    /// `sin(pitch - angle)` (the pitch crossing `angle`, rad).
    Pitch {
        /// The angle, rad.
        angle: f64,
    },
    /// `roll - angle` (the roll crossing `angle`, rad).
    Roll {
        /// The angle, rad.
        angle: f64,
    },
}

impl Watched {
    /// Whether its screen needs the accelerations at the step's ends.
    fn needs_accelerations(self) -> bool {
        !matches!(self, Watched::Impact)
    }

    /// Whether its screen needs the attitude's rates at the step's ends.
    fn needs_attitude(self) -> bool {
        matches!(self, Watched::Pitch { .. } | Watched::Roll { .. })
    }
}

/// The constants of the motion that the bounds use.
#[derive(Debug, Clone, Copy)]
struct Constants {
    gm: f64,
    /// The mass fractions `m1/M`, `m2/M` and their larger one.
    mu1: f64,
    mu2: f64,
    mu_max: f64,
    k: f64,
    l: f64,
    mu: f64,
    /// `k/m_red` (1/s^2) and `mu/m_red` (1/s).
    stiffness: f64,
    damping: f64,
    planet_radius: f64,
}

impl Constants {
    fn new(p: &Params) -> Self {
        let total = p.total_mass();
        let (mu1, mu2) = (p.m1 / total, p.m2 / total);
        let reduced = p.reduced_mass();
        Self {
            gm: p.gm,
            mu1,
            mu2,
            mu_max: mu1.max(mu2),
            k: p.k,
            l: p.l,
            mu: p.mu,
            stiffness: p.k / reduced,
            damping: p.mu / reduced,
            planet_radius: p.planet_radius,
        }
    }
}

/// The screen of a built-in event on the state of `model`.
pub(crate) struct BuiltinScreen<M> {
    model: M,
    watched: Watched,
    constants: Constants,
    /// The relative formulation, for the accelerations at the ends.
    relative: Relative,
}

impl<M: Model> BuiltinScreen<M> {
    pub(crate) fn new(model: M, watched: Watched) -> Self {
        let params = *model.params();
        Self {
            model,
            watched,
            constants: Constants::new(&params),
            relative: Relative::new(params),
        }
    }
}

/// One end of a step, as [`BuiltinScreen::summarize`] keeps it:
/// `[t, R, d, V, u, d'', R'', pitch', roll']`.
struct End {
    t: f64,
    s: RelativeState,
    /// `d''` and `R''`, m/s^2 (zero where the screen does not need them).
    separation_acceleration: Vector3<f64>,
    com_acceleration: Vector3<f64>,
    /// The pitch's and the roll's rates in the turning orbital frame, rad/s (zero where the
    /// screen does not need them).
    pitch_rate: f64,
    roll_rate: f64,
}

impl End {
    fn of(summary: &Summary) -> Self {
        let v = |i: usize| Vector3::new(summary[i], summary[i + 1], summary[i + 2]);
        let mut flat = [0.0; 12];
        flat.copy_from_slice(&summary[1..13]);
        Self {
            t: summary[0],
            s: RelativeState::from_flat(&flat),
            separation_acceleration: v(13),
            com_acceleration: v(16),
            pitch_rate: summary[19],
            roll_rate: summary[20],
        }
    }

    /// The pitch (rad), the in-plane part of the separation `|d| cos(roll)` (m), and the
    /// speed of `d` in the orbital frame (m/s): `None` where the angles are undefined.
    fn orbital(&self) -> Option<(f64, f64, f64)> {
        let (pitch, roll) = orbital_angles(&self.s)?;
        let (d, u) = (&self.s.separation_vector, &self.s.separation_velocity);
        let rho = d.norm();
        let rate = d.dot(u) / rho;
        let in_plane = rho * roll.cos();
        let speed =
            (rate * rate + (in_plane * self.pitch_rate).powi(2) + (rho * self.roll_rate).powi(2))
                .sqrt();
        Some((pitch, in_plane, speed))
    }

    /// `|d|`, `|d|'` and `|d|''` (m, m/s, m/s^2).
    fn separation_derivatives(&self) -> [f64; 3] {
        let (d, u) = (&self.s.separation_vector, &self.s.separation_velocity);
        let rho = d.norm();
        let rate = d.dot(u) / rho;
        let acceleration =
            (u.norm_squared() - rate * rate) / rho + d.dot(&self.separation_acceleration) / rho;
        [rho, rate, acceleration]
    }
}

impl<M: Model + Send + Sync> Screen<12> for BuiltinScreen<M> {
    fn summarize(&self, t: f64, y: &[f64; 12]) -> Summary {
        let s = self.model.relative_state(t, y);
        let mut summary = [0.0; SUMMARY_WIDTH];
        summary[0] = t;
        let flat = s.to_flat();
        summary[1..13].copy_from_slice(&flat);
        if self.watched.needs_attitude() {
            let a = attitude(self.model.params(), &s);
            summary[19] = a.pitch_rate;
            summary[20] = a.roll_rate;
        } else if self.watched.needs_accelerations() {
            let mut f = [0.0; 12];
            self.relative.rhs(t, &flat, &mut f);
            summary[13..16].copy_from_slice(&f[9..12]);
            summary[16..19].copy_from_slice(&f[6..9]);
        }
        summary
    }

    fn clears(&self, start: &Summary, end: &Summary, g_start: f64, g_end: f64) -> bool {
        let (a, b) = (End::of(start), End::of(end));
        let h = (b.t - a.t).abs();
        // The derivatives in the direction of integration.
        let direction = if b.t >= a.t { 1.0 } else { -1.0 };
        let c = &self.constants;
        let Some(bounds) = StepBounds::new(c, &a.s, &b.s, h, b.t < a.t) else {
            return false;
        };
        // Ends of one sign: the function keeps it. Ends of opposite signs: the function is
        // monotone, so it has the one zero they show.
        let monotone = (g_start > 0.0) != (g_end > 0.0);
        match self.watched {
            Watched::Impact => {
                // Both points stay outside the planet: nothing to expand.
                !monotone
                    && g_start > 0.0
                    && bounds.segment_low > c.planet_radius * (1.0 + 64.0 * f64::EPSILON)
            }
            Watched::Extension { offset } => {
                let [rho_a, rate_a, acceleration_a] = a.separation_derivatives();
                let [rho_b, rate_b, acceleration_b] = b.separation_derivatives();
                let jerk = bounds.separation_jerk(c);
                let start = [g_start, direction * rate_a, acceleration_a];
                let end = [g_end, direction * rate_b, acceleration_b];
                if monotone {
                    let scale = bounds.extension_rate;
                    beyond_zero(
                        &start[1..],
                        &end[1..],
                        (-jerk, jerk),
                        h,
                        64.0 * f64::EPSILON * scale,
                    )
                } else {
                    let margin = 64.0 * f64::EPSILON * (rho_a.max(rho_b) + offset.abs());
                    beyond_zero(&start, &end, (-jerk, jerk), h, margin)
                }
            }
            Watched::Tension => {
                let [rho_a, rate_a, acceleration_a] = a.separation_derivatives();
                let [rho_b, rate_b, acceleration_b] = b.separation_derivatives();
                let slope = |rate: f64, acceleration: f64| c.k * rate + c.mu * acceleration;
                // F = x'' + K x + c x'.
                let forcing = |rho: f64, rate: f64, acceleration: f64| {
                    acceleration + c.stiffness * (rho - c.l) + c.damping * rate
                };
                let (slope_a, slope_b) =
                    (slope(rate_a, acceleration_a), slope(rate_b, acceleration_b));
                let curvature = bounds.tension_curvature(
                    c,
                    h,
                    Ends {
                        tension: [g_start, g_end],
                        rate: [slope_a, slope_b],
                        forcing: [
                            forcing(rho_a, rate_a, acceleration_a),
                            forcing(rho_b, rate_b, acceleration_b),
                        ],
                    },
                );
                let start = [g_start, direction * slope_a];
                let end = [g_end, direction * slope_b];
                if monotone {
                    let scale =
                        c.k * bounds.extension_rate + c.mu * bounds.extension_acceleration(c);
                    beyond_zero(
                        &start[1..],
                        &end[1..],
                        curvature,
                        h,
                        64.0 * f64::EPSILON * scale,
                    )
                } else {
                    let scale = c.k * rho_a.max(rho_b) + c.mu * bounds.speed;
                    beyond_zero(&start, &end, curvature, h, 64.0 * f64::EPSILON * scale)
                }
            }
            Watched::Pitch { angle } | Watched::Roll { angle } => {
                let (Some((pitch_a, plane_a, speed_a)), Some((pitch_b, plane_b, speed_b))) =
                    (a.orbital(), b.orbital())
                else {
                    return false;
                };
                let Some((speed, acceleration)) = bounds.orbital_motion(c, speed_a.max(speed_b), h)
                else {
                    return false;
                };
                // The in-plane part of d over the step, from both ends.
                let plane = 0.5 * (plane_a + plane_b - h * speed);
                if !(plane > 0.0) {
                    return false;
                }
                let (start, end, bound) = if let Watched::Pitch { .. } = self.watched {
                    // g = sin(pitch - angle): |g''| <= pitch'^2 + |pitch''|, with
                    // |pitch'| <= |x'|/p and |pitch''| <= |x''|/p + 2 |x'|^2/p^2.
                    let turn = speed / plane;
                    let bound = turn * turn + acceleration / plane + 2.0 * turn * turn;
                    let g = |pitch: f64, rate: f64| (pitch - angle).cos() * rate;
                    (
                        [g_start, direction * g(pitch_a, a.pitch_rate)],
                        [g_end, direction * g(pitch_b, b.pitch_rate)],
                        bound,
                    )
                } else {
                    // g = roll - angle, the angle of w = (p, x_n), a curve of length |d|:
                    // |w''| <= |x''| + |x'|^2/p, |w'| within h |w''|/2 of its values at the
                    // ends (|w'|^2 = |d|'^2 + |d|^2 roll'^2 there), and
                    // |roll''| <= |w''|/|d| + 2 |w'|^2/|d|^2.
                    let rho = bounds.separation_low;
                    let curve = acceleration + speed * speed / plane;
                    let end_rate = |e: &End| {
                        let (d, u) = (&e.s.separation_vector, &e.s.separation_velocity);
                        let length = d.norm();
                        (d.dot(u) / length).hypot(length * e.roll_rate)
                    };
                    let rate = speed.min(end_rate(&a).max(end_rate(&b)) + 0.5 * h * curve);
                    let bound = curve / rho + 2.0 * rate * rate / (rho * rho);
                    (
                        [g_start, direction * a.roll_rate],
                        [g_end, direction * b.roll_rate],
                        bound,
                    )
                };
                let slice = usize::from(monotone);
                let scale = if monotone {
                    start[1].abs() + end[1].abs() + bound * h
                } else {
                    std::f64::consts::PI
                };
                beyond_zero(
                    &start[slice..],
                    &end[slice..],
                    (-bound, bound),
                    h,
                    64.0 * f64::EPSILON * scale,
                )
            }
            Watched::RadialVelocity => {
                let slope =
                    |e: &End| e.s.com_velocity.norm_squared() + e.s.com.dot(&e.com_acceleration);
                let bound = bounds.radial_velocity_curvature(c);
                let start = [g_start, direction * slope(&a)];
                let end = [g_end, direction * slope(&b)];
                if monotone {
                    let scale = bounds.com_speed * bounds.com_speed;
                    beyond_zero(
                        &start[1..],
                        &end[1..],
                        (-bound, bound),
                        h,
                        64.0 * f64::EPSILON * scale,
                    )
                } else {
                    let scale = bounds.com_high * bounds.com_speed;
                    beyond_zero(
                        &start,
                        &end,
                        (-bound, bound),
                        h,
                        64.0 * f64::EPSILON * scale,
                    )
                }
            }
        }
    }
}

/// Whether a function with these values and derivatives at both ends of a step of length
/// `h` (in the time from the start towards the end: `[g]`, `[g, g']` or `[g, g', g'']`) and
/// its next derivative in `next` (`(least, greatest)`) over the step stays beyond zero, on
/// the side of its values at the ends, by more than `margin`.
fn beyond_zero(start: &[f64], end: &[f64], next: (f64, f64), h: f64, margin: f64) -> bool {
    if start[0] > 0.0 && end[0] > 0.0 {
        lower_bound(start, end, next, h) > margin
    } else if start[0] < 0.0 && end[0] < 0.0 {
        let negated = |v: &[f64]| {
            let mut w = [0.0; 3];
            for (wi, vi) in w.iter_mut().zip(v) {
                *wi = -vi;
            }
            w
        };
        let (s, e) = (negated(start), negated(end));
        lower_bound(&s[..start.len()], &e[..end.len()], (-next.1, -next.0), h) > margin
    } else {
        false
    }
}

/// A lower bound over a step of length `h` of a function whose value and first `q`
/// derivatives (`q` = 0, 1 or 2) at the start are `start` and at the end `end` (derivatives
/// in the time from the start towards the end), and whose derivative of order `q + 1` lies in
/// `next` over the step: the least of the Taylor expansion from the start, with its
/// remainder at its least, over the first half of the step, and of the one from the end
/// over the second half.
fn lower_bound(start: &[f64], end: &[f64], next: (f64, f64), h: f64) -> f64 {
    let half = 0.5 * h;
    // Coefficients of the expansions in the distance from their end; an odd power of the
    // distance from the end takes the derivative's other bound.
    let (from_start, from_end) = match start.len() {
        1 => ([start[0], next.0, 0.0, 0.0], [end[0], -next.1, 0.0, 0.0]),
        2 => (
            [start[0], start[1], 0.5 * next.0, 0.0],
            [end[0], -end[1], 0.5 * next.0, 0.0],
        ),
        _ => (
            [start[0], start[1], 0.5 * start[2], next.0 / 6.0],
            [end[0], -end[1], 0.5 * end[2], -next.1 / 6.0],
        ),
    };
    least_of_cubic(&from_start, half).min(least_of_cubic(&from_end, half))
}

/// The least value of `c0 + c1 x + c2 x^2 + c3 x^3` over `[0, width]`.
fn least_of_cubic(c: &[f64; 4], width: f64) -> f64 {
    let value = |x: f64| c[0] + x * (c[1] + x * (c[2] + x * c[3]));
    let mut least = value(0.0).min(value(width));
    // The roots of the derivative c1 + 2 c2 x + 3 c3 x^2.
    let (a, b, c0) = (3.0 * c[3], 2.0 * c[2], c[1]);
    let mut consider = |x: f64| {
        if x > 0.0 && x < width {
            least = least.min(value(x));
        }
    };
    if a == 0.0 {
        if b != 0.0 {
            consider(-c0 / b);
        }
    } else {
        let discriminant = b * b - 4.0 * a * c0;
        if discriminant >= 0.0 {
            // The root of larger magnitude without cancellation, then the other from the
            // product of the roots.
            let q = -0.5 * (b + discriminant.sqrt().copysign(b));
            if q != 0.0 {
                consider(q / a);
                consider(c0 / q);
            } else {
                consider(0.0);
            }
        }
    }
    least
}

/// Bounds over one step of the exact motion through its ends (see the module's account).
#[derive(Debug, Clone, Copy)]
struct StepBounds {
    /// The extension's least and greatest values, m.
    extension_low: f64,
    extension_high: f64,
    /// The separation's least and greatest values, m.
    separation_low: f64,
    separation_high: f64,
    /// The largest `|x'|`, `|u_perp|` and `|u|`, m/s.
    extension_rate: f64,
    transverse: f64,
    speed: f64,
    /// The centre of mass's least and greatest distance, m, and largest speed, m/s.
    com_low: f64,
    com_high: f64,
    com_speed: f64,
    /// The largest radial speed of the centre of mass, m/s.
    com_radial_speed: f64,
    /// The least and greatest specific angular momentum `|R x V|` of the centre of mass,
    /// m^2/s.
    com_momentum_low: f64,
    com_momentum_high: f64,
    /// The least distance from the planet's centre of the segment between the points, m.
    segment_low: f64,
    /// The largest tidal difference `|G|` (m/s^2) and its rate (m/s^3).
    tidal: f64,
    tidal_rate: f64,
    /// The largest tidal coupling of the centre of mass `|dA|` (m/s^2) and its rate (m/s^3).
    coupling: f64,
    coupling_rate: f64,
}

/// The tension (N), its rate (N/s) and the forcing of the extension `F` (m/s^2) at both
/// ends of a step, for [`StepBounds::tension_curvature`].
#[derive(Debug, Clone, Copy)]
struct Ends {
    tension: [f64; 2],
    rate: [f64; 2],
    forcing: [f64; 2],
}

/// What the candidate of [`StepBounds::new`] bounds: `sqrt(E)` (m/s, the oscillator's energy
/// about the start's balanced extension), `|L|` (m^2/s), and the changes of the centre of
/// mass's specific energy (m^2/s^2) and angular momentum (m^2/s).
#[derive(Debug, Clone, Copy)]
struct Candidate {
    root_energy: f64,
    momentum: f64,
    energy_change: f64,
    momentum_change: f64,
}

/// The relative motion's invariants at one end.
#[derive(Debug, Clone, Copy)]
struct Invariants {
    extension: f64,
    /// `sqrt(x'^2 + K (x - x_s)^2)`, m/s, about the shifted extension `x_s` (the start's).
    root_energy: f64,
    momentum: f64,
    com_energy: f64,
    com_momentum: f64,
    com_distance: f64,
}

impl Invariants {
    /// The invariants of `s`, its oscillator's energy about the extension `shift` (m).
    fn of(c: &Constants, s: &RelativeState, shift: f64) -> Self {
        let (d, u) = (&s.separation_vector, &s.separation_velocity);
        let rho = d.norm();
        let x = rho - c.l;
        let rate = d.dot(u) / rho;
        let radius = s.com.norm();
        let off = x - shift;
        Self {
            extension: x,
            root_energy: (rate * rate + c.stiffness * off * off).sqrt(),
            momentum: d.cross(u).norm(),
            com_energy: 0.5 * s.com_velocity.norm_squared() - c.gm / radius,
            com_momentum: s.com.cross(&s.com_velocity).norm(),
            com_distance: radius,
        }
    }

    /// The extension `x_s` (m) about which the oscillator's energy of a step from `s` is
    /// taken: where the spring balances the forcing `F` at `s`, `F/K` (0 without a spring).
    fn shift(c: &Constants, s: &RelativeState) -> f64 {
        if c.stiffness == 0.0 {
            return 0.0;
        }
        let (d, u) = (&s.separation_vector, &s.separation_velocity);
        let rho = d.norm();
        let rate = d.dot(u) / rho;
        let r2 = s.com - c.mu1 * d;
        let tidal = -c.gm * tidal_difference(&r2, d);
        let forcing = (u.norm_squared() - rate * rate) / rho + d.dot(&tidal) / rho;
        forcing / c.stiffness
    }
}

impl StepBounds {
    /// The bounds over a step of length `h` (s) from `a` to `b` (backward in time if
    /// `backward`), or `None` if no candidate is confirmed in a few tries (a step too long
    /// for its motion, or a motion near the model's singularities).
    fn new(
        c: &Constants,
        a: &RelativeState,
        b: &RelativeState,
        h: f64,
        backward: bool,
    ) -> Option<Self> {
        // Friction lowers the oscillator's energy forward in time and raises it backward:
        // `sqrt(E)` grows at most at `|F - F_s| + c sqrt(E)` then.
        let raising = if backward { c.damping } else { 0.0 };
        let shift = Invariants::shift(c, a);
        let (start, end) = (Invariants::of(c, a, shift), Invariants::of(c, b, shift));
        let mut candidate = Candidate {
            root_energy: 1.05 * start.root_energy.max(end.root_energy) + f64::MIN_POSITIVE,
            momentum: 1.05 * start.momentum.max(end.momentum) + f64::MIN_POSITIVE,
            energy_change: 2.0 * (end.com_energy - start.com_energy).abs()
                + 1e-15 * start.com_energy.abs(),
            momentum_change: 2.0 * (end.com_momentum - start.com_momentum).abs()
                + 1e-15 * start.com_momentum,
        };
        for _ in 0..16 {
            // From the start alone: what holds until the motion first leaves the candidate.
            let bounds = Self::within(c, &start, None, shift, &candidate, h)?;
            // With a spring, |F - F_s| <= (t - t0) sup |F'|; without, |F| itself.
            let forcing = if c.stiffness > 0.0 {
                0.5 * h * bounds.forcing_rate()
            } else {
                bounds.transverse * bounds.transverse / bounds.separation_low + bounds.tidal
            };
            let grown = Candidate {
                root_energy: start.root_energy + h * (forcing + raising * candidate.root_energy),
                momentum: start.momentum + h * bounds.separation_high * bounds.tidal,
                energy_change: h * bounds.com_speed * bounds.coupling,
                momentum_change: h * bounds.com_high * bounds.coupling,
            };
            let inside = grown.root_energy < candidate.root_energy
                && grown.momentum < candidate.momentum
                && grown.energy_change < candidate.energy_change
                && grown.momentum_change < candidate.momentum_change;
            if inside {
                // The motion stays in the candidate over the whole step, so it grows at
                // most as computed from it, and its end is known too.
                return Self::within(c, &start, Some(&end), shift, &grown, h);
            }
            // The next candidate: a little beyond what this one grows to (a fixed-point
            // iteration, which converges where the growth is a contraction).
            let widen = |needed: f64| 1.02 * needed + f64::MIN_POSITIVE;
            candidate = Candidate {
                root_energy: widen(grown.root_energy),
                momentum: widen(grown.momentum),
                energy_change: widen(grown.energy_change),
                momentum_change: widen(grown.momentum_change),
            };
        }
        None
    }

    /// The bounds over a step of length `h` from `start` of a motion within the candidate
    /// `k` (its oscillator's energy about the extension `shift`), with what the step's `end`
    /// adds (the motion's extension near it) when it is known that the motion stays within
    /// `k` up to it; `None` where they do not keep the model regular (a separation or a
    /// distance from the planet's centre that may vanish).
    fn within(
        c: &Constants,
        start: &Invariants,
        end: Option<&Invariants>,
        shift: f64,
        k: &Candidate,
        h: f64,
    ) -> Option<Self> {
        let rate = k.root_energy;
        // |x - x_s| <= sqrt(E/K), and |x - x0| <= h |x'| from either end.
        let amplitude = if c.stiffness > 0.0 {
            rate / c.stiffness.sqrt()
        } else {
            f64::INFINITY
        };
        let mut extension_low = (shift - amplitude).max(start.extension - h * rate);
        let mut extension_high = (shift + amplitude).min(start.extension + h * rate);
        if let Some(end) = end {
            // From both ends: |x(t) - x0| <= (t - t0) |x'| and |x(t) - x1| <= (t1 - t) |x'|.
            let sum = start.extension + end.extension;
            extension_low = extension_low.max(0.5 * (sum - h * rate));
            extension_high = extension_high.min(0.5 * (sum + h * rate));
        }
        let (separation_low, separation_high) = (c.l + extension_low, c.l + extension_high);
        if !(separation_low > 0.0 && separation_high >= separation_low) {
            return None;
        }
        let transverse = k.momentum / separation_low;
        let speed = rate.hypot(transverse);
        // The centre of mass between the periapsis and the apoapsis of the extreme orbits.
        let energy = start.com_energy + k.energy_change;
        let momentum = (start.com_momentum - k.momentum_change).max(0.0);
        let gm = c.gm;
        let root = (gm * gm + 2.0 * energy * momentum * momentum)
            .max(0.0)
            .sqrt();
        let com_low = momentum * momentum / (gm + root);
        let com_high = if energy < 0.0 {
            // Not below the periapsis, which rounding can reach on a circular orbit.
            ((gm + root) / (2.0 * -energy)).max(com_low)
        } else {
            start.com_distance + h * (2.0 * energy + 2.0 * gm / com_low).sqrt()
        };
        let segment_low = com_low - c.mu_max * separation_high;
        if !(segment_low > 0.0 && com_low.is_finite() && com_high.is_finite()) {
            return None;
        }
        let com_speed = (2.0 * energy + 2.0 * gm / com_low).max(0.0).sqrt();
        // |R|'^2 = 2 e + 2 GM/r - H^2/r^2, at its largest over [com_low, com_high]: at
        // r = H^2/GM if that lies inside, else at the nearer end.
        let radial = |r: f64| 2.0 * energy + 2.0 * gm / r - momentum * momentum / (r * r);
        // (Not `clamp`, which panics on the NaN of a hostile input.)
        let peak = (momentum * momentum / gm).max(com_low).min(com_high);
        let com_radial_speed = radial(peak).max(0.0).sqrt();
        let s3 = segment_low * segment_low * segment_low;
        let s4 = s3 * segment_low;
        let s5 = s4 * segment_low;
        let mass_product = c.mu1 * c.mu2;
        let tidal = 2.0 * gm * separation_high / s3;
        let tidal_rate = gm * (6.0 * separation_high * com_speed / s4 + 2.0 * speed / s3);
        let coupling = 3.0 * gm * mass_product * separation_high * separation_high / s4;
        let coupling_rate = gm
            * mass_product
            * (12.0 * separation_high * separation_high * com_speed / s5
                + 6.0 * separation_high * speed / s4);
        Some(Self {
            extension_low,
            extension_high,
            separation_low,
            separation_high,
            extension_rate: rate,
            transverse,
            speed,
            com_low,
            com_high,
            com_speed,
            com_radial_speed,
            com_momentum_low: momentum,
            com_momentum_high: start.com_momentum + k.momentum_change,
            segment_low,
            tidal,
            tidal_rate,
            coupling,
            coupling_rate,
        })
    }

    /// The largest speed `|x'|` (m/s) and acceleration `|x''|` (m/s^2) over the step of the
    /// separation's coordinates `x` in the orbital frame of the centre of mass (`e_r` along
    /// `R`, `e_n` along `R x V`), given the largest speed at the step's ends `end_speed`;
    /// `None` without angular momentum. The frame turns at
    /// `W = (H/|R|^2) e_n + (|R| (dA.e_n)/H) e_r` (`H = |R x V|`, which changes at most at
    /// `|R| |dA|`), so `Q x' = d' - W x d` and `Q x'' = d'' - W' x d - 2 W x d' + W x (W x d)`:
    /// `|x''| <= |d''| + |W'| |d| + 2 |W| |d'| + |W|^2 |d|`, and `|x'|` stays within
    /// `h sup |x''| / 2` of its values at the ends (and below `|d'| + |W| |d|`).
    fn orbital_motion(&self, c: &Constants, end_speed: f64, h: f64) -> Option<(f64, f64)> {
        let (low, high) = (self.com_momentum_low, self.com_momentum_high);
        if !(low > 0.0) {
            return None;
        }
        let (r_low, r_high) = (self.com_low, self.com_high);
        let r2 = r_low * r_low;
        // |H'| <= |R| |dA|, |e_n'| <= |R| |dA| / H, |e_r'| <= |V| / |R|.
        let torque = r_high * self.coupling;
        let normal_turn = torque / low;
        let turn = high / r2 + normal_turn;
        let turn_rate = torque / r2
            + 2.0 * high * self.com_radial_speed / (r2 * r_low)
            + high / r2 * normal_turn
            + (self.com_radial_speed * self.coupling
                + r_high * self.coupling_rate
                + r_high * self.coupling * normal_turn)
                / low
            + torque * torque / (low * low)
            + normal_turn * self.com_speed / r_low;
        let x = self.extension_low.abs().max(self.extension_high.abs());
        // |d''| <= |T|/m + |G|.
        let separation_acceleration =
            c.stiffness * x + c.damping * self.extension_rate + self.tidal;
        let rho = self.separation_high;
        let acceleration =
            separation_acceleration + turn_rate * rho + 2.0 * turn * self.speed + turn * turn * rho;
        let speed = (self.speed + turn * rho).min(end_speed + 0.5 * h * acceleration);
        Some((speed, acceleration))
    }

    /// The largest `|F'|` over the step, m/s^3, of the extension's forcing
    /// `F = |u_perp|^2/|d| + d.G/|d|`: `F' = 3 u_perp.G/|d| - 3 x' |u_perp|^2/|d|^2 + d.G'/|d|`.
    fn forcing_rate(&self) -> f64 {
        let (rho, w, p) = (self.separation_low, self.transverse, self.extension_rate);
        3.0 * w * self.tidal / rho + 3.0 * p * w * w / (rho * rho) + self.tidal_rate
    }

    /// The largest `|x''|` over the step, m/s^2: `x'' = |u_perp|^2/|d| - K x - c x' + d.G/|d|`.
    fn extension_acceleration(&self, c: &Constants) -> f64 {
        let x = self.extension_low.abs().max(self.extension_high.abs());
        self.transverse * self.transverse / self.separation_low
            + c.stiffness * x
            + c.damping * self.extension_rate
            + self.tidal
    }

    /// The largest `|x'''|` over the step, m/s^3:
    /// `x''' = 3 u_perp.G/|d| - 3 x' |u_perp|^2/|d|^2 - K x' - c x'' + d.G'/|d|`.
    fn separation_jerk(&self, c: &Constants) -> f64 {
        let (rho, w, p) = (self.separation_low, self.transverse, self.extension_rate);
        3.0 * w * self.tidal / rho
            + 3.0 * p * w * w / (rho * rho)
            + c.stiffness * p
            + c.damping * self.extension_acceleration(c)
            + self.tidal_rate
    }

    /// The least and greatest second derivative of the tension `T = k x + mu x'` over the
    /// step, N/s^2, from `T'' = k F + mu F' - K T - c T'` with the forcing
    /// `F = |u_perp|^2/|d| + d.G/|d|`, `F' = 3 u_perp.G/|d| - 3 x' |u_perp|^2/|d|^2 + d.G'/|d|`,
    /// where `F`, `T` and `T'` are bounded from their values at the step's `ends` too: a
    /// quantity `q` with `|q'| <= b` over a step of length `h` stays within `h b / 2` of the
    /// range of its values at the two ends. `sup |T'|` and `T''` bound each other; each round
    /// of the iteration keeps a valid bound of `sup |T'|`, since its new bound grows with it.
    fn tension_curvature(&self, c: &Constants, h: f64, ends: Ends) -> (f64, f64) {
        let (rho, w, p) = (self.separation_low, self.transverse, self.extension_rate);
        let half = 0.5 * h;
        let forcing_rate = self.forcing_rate();
        let [f0, f1] = ends.forcing;
        let forcing = (
            (-self.tidal).max(f0.min(f1) - half * forcing_rate),
            (w * w / rho + self.tidal).min(f0.max(f1) + half * forcing_rate),
        );
        let [t0, t1] = ends.tension;
        let end_rate = ends.rate[0].abs().max(ends.rate[1].abs());
        let mut rate = c.k * p + c.mu * self.extension_acceleration(c);
        let mut curvature = (f64::NEG_INFINITY, f64::INFINITY);
        for _ in 0..4 {
            let tension = (
                (c.k * self.extension_low - c.mu * p).max(t0.min(t1) - half * rate),
                (c.k * self.extension_high + c.mu * p).min(t0.max(t1) + half * rate),
            );
            let spread = c.mu * forcing_rate + c.damping * rate;
            curvature = (
                c.k * forcing.0 - c.stiffness * tension.1 - spread,
                c.k * forcing.1 - c.stiffness * tension.0 + spread,
            );
            let largest = curvature.0.abs().max(curvature.1.abs());
            rate = rate.min(end_rate + half * largest);
        }
        curvature
    }

    /// The largest `|(R.V)''|` over the step, m^2/s^3, from
    /// `(R.V)'' = -GM (R.V)/|R|^3 + 3 V.dA + R.dA'`.
    fn radial_velocity_curvature(&self, c: &Constants) -> f64 {
        let low3 = self.com_low * self.com_low * self.com_low;
        c.gm * self.com_high * self.com_radial_speed / low3
            + 3.0 * self.com_speed * self.coupling
            + self.com_high * self.coupling_rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RelativeState;
    use crate::{Initial, Method, SimulationOptions, radial, simulate};

    #[test]
    fn the_least_of_a_cubic_is_at_an_end_or_a_turning_point() {
        // (x - 1)^2 on [0, 3]: 0 at 1.
        assert_eq!(least_of_cubic(&[1.0, -2.0, 1.0, 0.0], 3.0), 0.0);
        // x^3 - 3x on [0, 2]: -2 at 1.
        assert_eq!(least_of_cubic(&[0.0, -3.0, 0.0, 1.0], 2.0), -2.0);
        // Increasing: its start.
        assert_eq!(least_of_cubic(&[0.5, 1.0, 1.0, 1.0], 2.0), 0.5);
        // A line: its lower end.
        assert_eq!(least_of_cubic(&[1.0, -1.0, 0.0, 0.0], 4.0), -3.0);
    }

    #[test]
    fn the_taylor_bounds_hold_for_a_cosine_and_clear_only_what_keeps_its_sign() {
        // cos(t) + offset on [0.3, 2.3]: its second and third derivatives lie in [-1, 1].
        for offset in [0.5, 1.05, 2.0, -1.05, -2.0] {
            let g = |t: f64| [t.cos() + offset, -t.sin(), -t.cos()];
            let (a, b) = (g(0.3), g(2.3));
            let values = (0..=2000).map(|i| (0.3 + 2.0 * f64::from(i) / 2000.0).cos() + offset);
            let (least, most) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
            for q in [2, 3] {
                let bound = lower_bound(&a[..q], &b[..q], (-1.0, 1.0), 2.0);
                assert!(bound <= least + 1e-15, "{offset}: {bound} > {least}");
                let cleared = beyond_zero(&a[..q], &b[..q], (-1.0, 1.0), 2.0, 0.0);
                assert!(!cleared || least > 0.0 || most < 0.0, "{offset} {q}");
                if offset.abs() >= 2.0 {
                    // Far from zero: cleared.
                    assert!(cleared, "{offset} {q}");
                }
            }
        }
    }

    /// A tiny linear congruential generator: uniform in [0, 1).
    fn uniform(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The functions the screens watch, of the relative state, as `ode_event` computes them
    /// in the relative formulation.
    fn watched_value(p: &Params, watched: Watched, s: &RelativeState) -> f64 {
        let (d, u) = (&s.separation_vector, &s.separation_velocity);
        let rho = d.norm();
        match watched {
            Watched::Impact => {
                let both = s.to_state(p);
                let lowest = both.r1.norm_squared().min(both.r2.norm_squared());
                lowest - p.planet_radius * p.planet_radius
            }
            Watched::Extension { offset } => rho - p.l - offset,
            Watched::Tension => p.k * (rho - p.l) + p.mu * d.dot(u) / rho,
            Watched::RadialVelocity => s.com.dot(&s.com_velocity),
            Watched::Pitch { angle } => {
                orbital_angles(s).map_or(f64::NAN, |(p, _)| (p - angle).sin())
            }
            Watched::Roll { angle } => orbital_angles(s).map_or(f64::NAN, |(_, r)| r - angle),
        }
    }

    /// `|d|'`, `|d|''` and `F = x'' + K x + c x'` of a state, and `(R.V)'`, from the
    /// relative model's right-hand side.
    fn rates(p: &Params, s: &RelativeState) -> (f64, f64, f64, f64) {
        let mut f = [0.0; 12];
        Relative::new(*p).rhs(0.0, &s.to_flat(), &mut f);
        let (d, u) = (&s.separation_vector, &s.separation_velocity);
        let rho = d.norm();
        let rate = d.dot(u) / rho;
        let d_accel = Vector3::new(f[9], f[10], f[11]);
        let acceleration = (u.norm_squared() - rate * rate) / rho + d.dot(&d_accel) / rho;
        let m = p.reduced_mass();
        let forcing = acceleration + p.k / m * (rho - p.l) + p.mu / m * rate;
        let com_accel = Vector3::new(f[6], f[7], f[8]);
        let radial_rate = s.com_velocity.norm_squared() + s.com.dot(&com_accel);
        (rate, acceleration, forcing, radial_rate)
    }

    /// Over every step of a run of `p` from `start` with `method`: the bounds of
    /// [`StepBounds`] hold at 200 points of the step's interpolant, its derivative bounds
    /// hold for central differences of the rates there, and a step that a screen clears has
    /// no zero of its function at those points (ends of one sign) or one (ends of opposite
    /// signs). Returns how many steps each screen cleared, and how many it was asked about.
    fn check_run(
        p: &Params,
        start: RelativeState,
        span: (f64, f64),
        method: Method,
        watched: &[Watched],
    ) -> (Vec<usize>, Vec<usize>) {
        let options = SimulationOptions::default()
            .with_method(method)
            .with_events(vec![])
            .with_dense(true);
        let run = simulate(p, &Initial::Relative(start), span, &options).unwrap();
        assert!(run.status.is_success(), "{}", run.status);
        let dense = run.dense.as_ref().unwrap();
        let (starts, lengths, _) = dense.solution().steps();
        let model = Relative::new(*p);
        let c = Constants::new(p);
        let mut cleared = vec![0; watched.len()];
        let mut screened = vec![0; watched.len()];
        // A relative allowance for the interpolant's own error and rounding.
        let slack = |v: f64| v * (1.0 + 1e-9) + 1e-300;
        for (i, (&t0, &h)) in starts.iter().zip(lengths).enumerate() {
            let t1 = if i + 1 == starts.len() {
                dense.span().unwrap().1
            } else {
                t0 + h
            };
            let at = |t: f64| dense.relative(t).unwrap();
            let (a, b) = (at(t0), at(t1));
            let length = (t1 - t0).abs();
            let Some(bounds) = StepBounds::new(&c, &a, &b, length, t1 < t0) else {
                continue;
            };
            let samples: Vec<f64> = (0..=200)
                .map(|j| t0 + (t1 - t0) * f64::from(j) / 200.0)
                .collect();
            for &t in &samples {
                let s = at(t);
                let (d, u) = (s.separation_vector, s.separation_velocity);
                let rho = d.norm();
                let x = rho - p.l;
                let rate = d.dot(&u) / rho;
                let transverse = d.cross(&u).norm() / rho;
                let radius = s.com.norm();
                let near = 1e-9 * rho;
                assert!(
                    x >= bounds.extension_low - near && x <= bounds.extension_high + near,
                    "{t}: x {x} in {bounds:?}"
                );
                assert!(
                    rate.abs() <= slack(bounds.extension_rate),
                    "{t}: {bounds:?}"
                );
                assert!(transverse <= slack(bounds.transverse), "{t}: {bounds:?}");
                assert!(u.norm() <= slack(bounds.speed), "{t}: {bounds:?}");
                assert!(
                    radius >= bounds.com_low * (1.0 - 1e-12)
                        && radius <= bounds.com_high * (1.0 + 1e-12),
                    "{t}: |R| {radius} {bounds:?}"
                );
                assert!(s.com_velocity.norm() <= slack(bounds.com_speed), "{t}");
                let radial_speed = s.com.dot(&s.com_velocity).abs() / radius;
                assert!(
                    radial_speed <= slack(bounds.com_radial_speed) + 1e-9 * bounds.com_speed,
                    "{t}: {radial_speed} {bounds:?}"
                );
                let mut f = [0.0; 12];
                model.rhs(0.0, &s.to_flat(), &mut f);
                let tension = p.k * x + p.mu * rate;
                let d_accel = Vector3::new(f[9], f[10], f[11]);
                let tidal = d_accel + tension / p.reduced_mass() * d / rho;
                assert!(tidal.norm() <= slack(bounds.tidal), "{t}: {bounds:?}");
                let com_accel = Vector3::new(f[6], f[7], f[8]);
                let coupling = com_accel + p.gm * s.com / radius.powi(3);
                // The coupling against the rounding of the gravity it is the rest of.
                let rounding = 1e-14 * p.gm / (radius * radius);
                assert!(
                    coupling.norm() <= slack(bounds.coupling) + rounding,
                    "{t}: dA {} {bounds:?}",
                    coupling.norm()
                );
            }
            // The derivative bounds against central differences of the rates (steps of a
            // 400th of the step: their error, O(delta^2) of the next derivative, is far
            // below the 1% allowed).
            let delta = (t1 - t0) / 400.0;
            let jerk = bounds.separation_jerk(&c);
            let tension_at = |s: &RelativeState| watched_value(p, Watched::Tension, s);
            let tension_rate = |s: &RelativeState| {
                let (rate, acceleration, _, _) = rates(p, s);
                p.k * rate + p.mu * acceleration
            };
            let curvature = bounds.tension_curvature(
                &c,
                length,
                Ends {
                    tension: [tension_at(&a), tension_at(&b)],
                    rate: [tension_rate(&a), tension_rate(&b)],
                    forcing: [rates(p, &a).2, rates(p, &b).2],
                },
            );
            let radial = bounds.radial_velocity_curvature(&c);
            for &t in &samples[2..samples.len() - 2] {
                let (minus, plus) = (rates(p, &at(t - delta)), rates(p, &at(t + delta)));
                let (tm, tp) = (tension_rate(&at(t - delta)), tension_rate(&at(t + delta)));
                let extension_jerk = (plus.1 - minus.1) / (2.0 * delta);
                let tension_curvature = (tp - tm) / (2.0 * delta);
                let radial_curvature = (plus.3 - minus.3) / (2.0 * delta);
                assert!(
                    extension_jerk.abs() <= 1.01 * jerk + 1e-300,
                    "{t}: x''' = {extension_jerk} beyond {jerk}"
                );
                let allowed = 0.01 * (curvature.1 - curvature.0);
                assert!(
                    tension_curvature >= curvature.0 - allowed
                        && tension_curvature <= curvature.1 + allowed,
                    "{t}: T'' = {tension_curvature} beyond {curvature:?}"
                );
                assert!(
                    radial_curvature.abs() <= 1.01 * radial + 1e-9 * bounds.com_speed,
                    "{t}: (R.V)'' = {radial_curvature} beyond {radial}"
                );
            }
            // The orbital frame's motion of d: its speed at the samples within the bound, and
            // the pitch's and roll's second derivatives (central differences of their rates)
            // within what the screens allow.
            let end_speed = |e: &RelativeState| {
                let at = attitude(p, e);
                let (_, roll) = orbital_angles(e).unwrap();
                let plane = at.separation * roll.cos();
                (at.separation_rate.powi(2)
                    + (plane * at.pitch_rate).powi(2)
                    + (at.separation * at.roll_rate).powi(2))
                .sqrt()
            };
            if let Some((speed, acceleration)) =
                bounds.orbital_motion(&c, end_speed(&a).max(end_speed(&b)), length)
            {
                for &t in &samples[2..samples.len() - 2] {
                    let s = at(t);
                    assert!(
                        end_speed(&s) <= slack(speed),
                        "{t}: orbital speed {} > {speed}",
                        end_speed(&s)
                    );
                    let (minus, plus) = (attitude(p, &at(t - delta)), attitude(p, &at(t + delta)));
                    let pitch2 = (plus.pitch_rate - minus.pitch_rate) / (2.0 * delta);
                    let roll2 = (plus.roll_rate - minus.roll_rate) / (2.0 * delta);
                    let (_, roll) = orbital_angles(&s).unwrap();
                    let plane = s.separation_vector.norm() * roll.cos();
                    let rho = bounds.separation_low;
                    let turn = speed / plane;
                    let pitch_bound = acceleration / plane + 2.0 * turn * turn;
                    let roll_bound = (acceleration + speed * speed / plane) / rho
                        + 2.0 * speed * speed / (rho * rho);
                    // (The screen's own bound is tighter still where |w'| is small; both
                    // enclose the sampled second derivative.)
                    assert!(
                        pitch2.abs() <= 1.01 * pitch_bound,
                        "{t}: pitch'' {pitch2} > {pitch_bound}"
                    );
                    assert!(
                        roll2.abs() <= 1.01 * roll_bound,
                        "{t}: roll'' {roll2} > {roll_bound}"
                    );
                }
            }
            for (k, &w) in watched.iter().enumerate() {
                let screen = BuiltinScreen::new(model, w);
                let (ga, gb) = (watched_value(p, w, &a), watched_value(p, w, &b));
                if ga == 0.0 || gb == 0.0 || ga.is_nan() || gb.is_nan() {
                    continue;
                }
                screened[k] += 1;
                let summary = |t: f64, s: &RelativeState| screen.summarize(t, &s.to_flat());
                if !screen.clears(&summary(t0, &a), &summary(t1, &b), ga, gb) {
                    continue;
                }
                cleared[k] += 1;
                // No zero between ends of one sign; one between ends of opposite signs.
                let values: Vec<f64> = samples
                    .iter()
                    .map(|&t| watched_value(p, w, &at(t)))
                    .collect();
                let changes = values
                    .windows(2)
                    .filter(|v| (v[0] > 0.0) != (v[1] > 0.0))
                    .count();
                let expected = usize::from((ga > 0.0) != (gb > 0.0));
                assert_eq!(
                    changes, expected,
                    "{w:?} cleared on [{t0}, {t1}]: {values:?}"
                );
            }
        }
        (cleared, screened)
    }

    /// The new user's device (100 kg and 5 kg, 100 m, k = 1e-3 N/m, at 400 km), with and
    /// without friction, from starts near its radial motion with random separation
    /// velocities (the spring going slack in some), on the default method; the paper's
    /// example oscillating on an eccentric orbit, forward and backward; and a satellite a
    /// tenth of its orbit's radius (unit scales), whose tidal forces are strong.
    #[test]
    fn a_cleared_step_has_no_zero_and_the_step_bounds_hold() {
        let watched = [
            Watched::Impact,
            Watched::Extension { offset: 0.0 },
            Watched::Extension { offset: 1.0 },
            Watched::Tension,
            Watched::RadialVelocity,
            Watched::Pitch { angle: 0.0 },
            Watched::Pitch { angle: 0.3 },
            Watched::Roll { angle: 0.01 },
        ];
        let mut seed = 7;
        // Most steps cleared (else the screens would save nothing): all but a few for the
        // impact, far from the planet; most of the others.
        let expect = |(cleared, asked): (Vec<usize>, Vec<usize>), least: [f64; 8]| {
            println!("cleared {cleared:?} of {asked:?}");
            for ((c, a), l) in cleared.iter().zip(&asked).zip(least) {
                assert!(*c as f64 >= l * *a as f64, "{cleared:?} of {asked:?}");
            }
        };
        for mu in [0.05, 0.0] {
            let p = Params {
                m1: 100.0,
                m2: 5.0,
                l: 100.0,
                k: 1e-3,
                mu,
                ..Params::default()
            };
            let eq = radial(&p, p.planet_radius + 400e3).unwrap();
            for _ in 0..6 {
                let mut s = eq.relative_state();
                s.separation_velocity.x += 0.25 * (2.0 * uniform(&mut seed) - 1.0);
                s.separation_velocity.y += 0.25 * (2.0 * uniform(&mut seed) - 1.0);
                s.separation_velocity.z += 0.05 * (2.0 * uniform(&mut seed) - 1.0);
                s.com_velocity *= 1.0 + 1e-3 * uniform(&mut seed);
                let run = check_run(&p, s, (0.0, 6000.0), Method::Auto, &watched);
                expect(run, [0.99, 0.6, 0.6, 0.6, 0.9, 0.5, 0.5, 0.0]);
            }
        }
        // The paper's example oscillating on an eccentric orbit; backward, the friction makes
        // the oscillation grow until the separation nearly collapses, where no bound holds.
        let p = Params {
            k: 0.07,
            mu: 0.01,
            ..Params::default()
        };
        let mut s = radial(&p, 7_000_002.0).unwrap().relative_state();
        s.separation_velocity += Vector3::new(1e-3, 1e-3, 1e-3);
        s.com_velocity *= 1.02;
        expect(
            check_run(&p, s, (0.0, 6000.0), Method::Dop853, &watched),
            [0.99, 0.6, 0.6, 0.6, 0.9, 0.5, 0.5, 0.0],
        );
        expect(
            check_run(&p, s, (0.0, -6000.0), Method::Dop853, &watched),
            [0.0; 8],
        );
        // Unit scales: the bounds hold where they are found (seldom, for such tides).
        let p = Params {
            gm: 1.0,
            m1: 1.5,
            m2: 0.7,
            k: 0.8,
            l: 0.1,
            mu: 0.05,
            planet_radius: 0.5,
        };
        let s = RelativeState {
            com: Vector3::new(1.0, 0.0, 0.0),
            separation_vector: Vector3::new(0.12, 0.02, 0.01),
            com_velocity: Vector3::new(0.0, 1.05, 0.1),
            separation_velocity: Vector3::new(0.01, 0.1, -0.02),
        };
        expect(
            check_run(&p, s, (0.0, 30.0), Method::Dop853, &watched),
            [0.0; 8],
        );
    }
}
