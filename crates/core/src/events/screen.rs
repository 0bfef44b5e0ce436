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
//! ulps of its scale (and crosses once where the ends' values differ in sign and its rate
//! keeps its sign).
//!
//! # Proofs over several steps
//! The same bounds over several steps' time from a step's start alone, with the expansion
//! from the start ([`beyond_zero_after`]), prove that the function keeps its sign over all
//! of them; the summary of each step's end carries the proof, and a step that ends inside it
//! is cleared with a comparison. The impact's proof ([`impact_horizon`]) uses the relative
//! motion's energy `|u|^2/2 + K x^2/2`, which only the tidal force's work changes (the
//! spring's is its own potential's, friction dissipates), so its bound of the separation
//! holds over an orbit's part as well as a step; the other screens try such a proof over
//! four steps or more and fall back on the step's own after a failure for 16 steps.
//!
//! The bounds are those of the exact motion through the step's ends: the interpolant differs
//! from it by the integration's own error, so a dip of the interpolant through zero that is
//! shallower than that error may be cleared (it is no property of the motion).

use nalgebra::Vector3;

use crate::model::{Model, Relative, RelativeState, attitude, orbital_angles, tidal_difference};
use crate::ode::OdeSystem;
use crate::ode::events::{Screen, Summary};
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

    /// The impact's screen: both points stay outside the planet over the step. First by a
    /// proof from the step's start alone over a horizon of several steps
    /// ([`impact_horizon`]), which the steps after it reuse while they end inside it (noted
    /// in the summary: no bound is computed for them), the horizon twice the last one that
    /// held (in steps of this length, at most 64) or that one; else by the bounds over this
    /// step from both its ends.
    fn clears_impact(&self, start: &Summary, end: &mut Summary, above: bool) -> bool {
        if !above {
            return false;
        }
        let (t0, t1, until) = (start[0], end[0], start[CERTIFIED]);
        let forward = t1 >= t0;
        let inside = |limit: f64| if forward { t1 <= limit } else { t1 >= limit };
        let last = start[HORIZON];
        if inside(until) {
            end[CERTIFIED] = until;
            end[HORIZON] = last;
            return true;
        }
        let (a, b) = (End::of(start), End::of(end));
        let h = (t1 - t0).abs();
        let c = &self.constants;
        let surface = c.planet_radius * (1.0 + 64.0 * f64::EPSILON);
        let last = if last >= 2.0 { last } else { 8.0 };
        for steps in [(2.0 * last).min(64.0), last] {
            let horizon = steps * h;
            if impact_horizon(c, &a.s, horizon, !forward).is_some_and(|low| low > surface) {
                end[CERTIFIED] = if forward { t0 + horizon } else { t0 - horizon };
                end[HORIZON] = steps;
                return true;
            }
        }
        StepBounds::new(c, &a.s, Some(&b.s), h, !forward)
            .is_some_and(|bounds| bounds.segment_low > surface)
    }
}

/// A lower bound of the distance from the planet's centre of both points over the time
/// `horizon` (s) from `s` (backward if `backward`), from `s` alone, or `None` where none is
/// found. The centre of mass stays beyond the least distance of the Keplerian orbits of its
/// energy and angular momentum as the tidal coupling `dA` may change them, or of its radial
/// motion over the horizon. The separation: the relative motion's energy per reduced mass
/// `E = |u|^2/2 + K x^2/2` changes at `E' = -c x'^2 + u.G` (the spring's work is its own
/// potential's, friction only dissipates), so `sqrt(2 E)` grows at most at `|G|` (and
/// `c sqrt(2 E)` more backward), which bounds `|x|` by `sqrt(2 E / K)` and by
/// `|x0| + t sqrt(2 E)`. Each bound assumes the others' candidate (a separation below
/// `rho_c`, a distance beyond `r_c`) and holds if its result stays inside the candidate (the
/// motion cannot leave it first); a few rounds find one.
fn impact_horizon(c: &Constants, s: &RelativeState, horizon: f64, backward: bool) -> Option<f64> {
    let gm = c.gm;
    let (d, u) = (&s.separation_vector, &s.separation_velocity);
    let rho = d.norm();
    let x0 = (rho - c.l).abs();
    let root_energy = (u.norm_squared() + c.stiffness * x0 * x0).sqrt();
    let raising = if backward { c.damping } else { 0.0 };
    let radius = s.com.norm();
    let energy = 0.5 * s.com_velocity.norm_squared() - gm / radius;
    let momentum = s.com.cross(&s.com_velocity).norm();
    let radial = s.com.dot(&s.com_velocity).abs() / radius;
    let kepler = |energy: f64, momentum: f64| {
        let root = (gm * gm + 2.0 * energy * momentum * momentum)
            .max(0.0)
            .sqrt();
        momentum * momentum / (gm + root)
    };
    let (mut rho_c, mut r_c, mut energy_c) =
        (2.0 * rho, kepler(energy, momentum), 2.0 * root_energy);
    for _ in 0..6 {
        let segment = r_c - c.mu_max * rho_c;
        if !(segment > 0.0 && r_c.is_finite() && rho_c.is_finite()) {
            return None;
        }
        let s3 = segment * segment * segment;
        let tidal = 2.0 * gm * rho_c / s3;
        let grown = root_energy + horizon * (tidal + raising * energy_c);
        let amplitude = if c.stiffness > 0.0 {
            grown / c.stiffness.sqrt()
        } else {
            f64::INFINITY
        };
        let rho_new = c.l + amplitude.min(x0 + horizon * grown);
        // The centre of mass: its invariants change at |V| |dA| and |R| |dA|.
        let coupling = 3.0 * gm * c.mu1 * c.mu2 * rho_c * rho_c / (s3 * segment);
        let speed = (2.0 * energy + 2.0 * gm / r_c).max(0.0).sqrt() + horizon * coupling;
        let far = radius + horizon * speed;
        let energy_high = energy + horizon * speed * coupling;
        let momentum_low = (momentum - horizon * far * coupling).max(0.0);
        let pull = gm / (r_c * r_c) + coupling;
        let local = radius - radial * horizon - 0.5 * pull * horizon * horizon;
        let r_new = kepler(energy_high, momentum_low).max(local);
        if rho_new < rho_c && r_new > r_c && grown < energy_c {
            return Some(r_new - c.mu_max * rho_new);
        }
        if rho_new >= rho_c {
            rho_c = 1.25 * rho_new;
        }
        if grown >= energy_c {
            energy_c = 1.25 * grown;
        }
        if r_new <= r_c {
            // Below by twice the shortfall, which the next round's slightly larger coupling
            // does not use up.
            r_c = r_new - 2.0 * (r_c - r_new) - 1e-12 * r_new;
        }
    }
    None
}

/// Where a summary notes the end of a proof that reaches beyond its step, NaN where there
/// is none, and the proof's horizon in steps (negative: the steps to wait before trying
/// one again).
const CERTIFIED: usize = 21;
const HORIZON: usize = 22;
/// Where a summary notes the bounds of the last step's motion that held (the candidate of
/// [`StepBounds::new`], its changes per second), a first guess for the next step's.
const HINT: usize = 23;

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
    /// The last bounds' candidate, a first guess for the next (NaN where there is none).
    hint: Candidate,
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
            hint: Candidate {
                root_energy: summary[HINT],
                momentum: summary[HINT + 1],
                energy_change: summary[HINT + 2],
                momentum_change: summary[HINT + 3],
            },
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
    fn summarize(&self, t: f64, y: &[f64; 12], summary: &mut Summary) {
        let s = self.model.relative_state(t, y);
        summary[0] = t;
        summary[CERTIFIED] = f64::NAN;
        summary[HINT..HINT + 4].fill(f64::NAN);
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
    }

    fn clears(&self, start: &Summary, end: &mut Summary, g_start: f64, g_end: f64) -> bool {
        if let Watched::Impact = self.watched {
            return self.clears_impact(start, end, g_start > 0.0 && g_end > 0.0);
        }
        let (a, b) = (End::of(start), End::of(end));
        let h = (b.t - a.t).abs();
        let forward = b.t >= a.t;
        // Ends of one sign: the function keeps it. Ends of opposite signs: the function is
        // monotone, so it has the one zero they show.
        let monotone = (g_start > 0.0) != (g_end > 0.0);
        let (until, wait) = (start[CERTIFIED], start[HORIZON]);
        end[HORIZON] = if wait < 0.0 { wait + 1.0 } else { wait };
        if !monotone {
            // A proof from an earlier step's start that reaches beyond this step.
            let inside = if forward { b.t <= until } else { b.t >= until };
            if inside {
                end[CERTIFIED] = until;
                return true;
            }
            // A new one from this step's start over several steps, twice the last that
            // held (at most 64) or that one (at least 4: shorter proofs cost more than the
            // steps' own); after a failure, again 16 steps later.
            if wait >= 0.0 {
                let last = wait.max(4.0);
                for steps in [(2.0 * last).min(64.0), last] {
                    let horizon = steps * h;
                    if self.proves(&a, None, (g_start, g_start), horizon, forward, &mut None) {
                        end[CERTIFIED] = if forward {
                            a.t + horizon
                        } else {
                            a.t - horizon
                        };
                        end[HORIZON] = steps;
                        return true;
                    }
                }
                end[HORIZON] = -16.0;
            }
        }
        let mut held = None;
        let cleared = self.proves(&a, Some(&b), (g_start, g_end), h, forward, &mut held);
        if let Some(k) = held {
            end[HINT..HINT + 4].copy_from_slice(&[
                k.root_energy,
                k.momentum,
                k.energy_change,
                k.momentum_change,
            ]);
        }
        cleared
    }
}

impl<M: Model> BuiltinScreen<M> {
    /// Whether the watched function has no other zero than its values `g` at the ends show
    /// over the step of length `h` from `a` to `b` (forward in time if `forward`): without
    /// `b`, over the time `h` from `a`, from `a` alone (its values both `g.0`), the Taylor
    /// expansion from `a` over all of it. With `b`, `hint` gets the bounds' candidate that
    /// held, for the next step.
    fn proves(
        &self,
        a: &End,
        b: Option<&End>,
        (g_start, g_end): (f64, f64),
        h: f64,
        forward: bool,
        hint: &mut Option<Candidate>,
    ) -> bool {
        // The derivatives in the direction of integration.
        let direction = if forward { 1.0 } else { -1.0 };
        let c = &self.constants;
        let Some((bounds, held)) =
            StepBounds::with_shift(c, &a.s, b.map(|e| &e.s), h, !forward, true, Some(&a.hint))
        else {
            return false;
        };
        if b.is_some() {
            // For the next step's bounds: per second for the changes.
            *hint = Some(Candidate {
                energy_change: held.energy_change / h,
                momentum_change: held.momentum_change / h,
                ..held
            });
        }
        let one_sided = b.is_none();
        let b = b.unwrap_or(a);
        // How far a quantity of bounded rate can stray from its values at the ends: half the
        // step from the nearer of two ends, all of it from one.
        let reach = if one_sided { h } else { 0.5 * h };
        let beyond_zero = |start: &[f64], end: &[f64], next: (f64, f64), margin: f64| {
            if one_sided {
                beyond_zero_after(start, next, h, margin)
            } else {
                beyond_zero(start, end, next, h, margin)
            }
        };
        let monotone = (g_start > 0.0) != (g_end > 0.0);
        match self.watched {
            Watched::Impact => false,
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
                        64.0 * f64::EPSILON * scale,
                    )
                } else {
                    let margin = 64.0 * f64::EPSILON * (rho_a.max(rho_b) + offset.abs());
                    beyond_zero(&start, &end, (-jerk, jerk), margin)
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
                    reach,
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
                        64.0 * f64::EPSILON * scale,
                    )
                } else {
                    let scale = c.k * rho_a.max(rho_b) + c.mu * bounds.speed;
                    beyond_zero(&start, &end, curvature, 64.0 * f64::EPSILON * scale)
                }
            }
            Watched::Pitch { angle } | Watched::Roll { angle } => {
                let (Some((pitch_a, plane_a, speed_a)), Some((pitch_b, plane_b, speed_b))) =
                    (a.orbital(), b.orbital())
                else {
                    return false;
                };
                let Some((speed, acceleration)) =
                    bounds.orbital_motion(c, speed_a.max(speed_b), reach)
                else {
                    return false;
                };
                // The in-plane part of d over the step, from both ends (or the one).
                let plane = if one_sided {
                    plane_a - h * speed
                } else {
                    0.5 * (plane_a + plane_b - h * speed)
                };
                if plane.is_nan() || plane <= 0.0 {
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
                        ((d.dot(u) / length).powi(2) + (length * e.roll_rate).powi(2)).sqrt()
                    };
                    let rate = speed.min(end_rate(a).max(end_rate(b)) + reach * curve);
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
                    64.0 * f64::EPSILON * scale,
                )
            }
            Watched::RadialVelocity => {
                let slope =
                    |e: &End| e.s.com_velocity.norm_squared() + e.s.com.dot(&e.com_acceleration);
                let bound = bounds.radial_velocity_curvature(c);
                let start = [g_start, direction * slope(a)];
                let end = [g_end, direction * slope(b)];
                if monotone {
                    let scale = bounds.com_speed * bounds.com_speed;
                    beyond_zero(
                        &start[1..],
                        &end[1..],
                        (-bound, bound),
                        64.0 * f64::EPSILON * scale,
                    )
                } else {
                    let scale = bounds.com_high * bounds.com_speed;
                    beyond_zero(&start, &end, (-bound, bound), 64.0 * f64::EPSILON * scale)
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

/// Whether a function with these value and derivatives at the start of a time `h` (`[g]`,
/// `[g, g']` or `[g, g', g'']`) and its next derivative in `next` over that time stays beyond
/// zero, on the side of its value, by more than `margin`: its Taylor expansion from the
/// start with the remainder at its least, over all of the time.
fn beyond_zero_after(start: &[f64], next: (f64, f64), h: f64, margin: f64) -> bool {
    let q = start.len();
    let sign = if start[0] > 0.0 {
        1.0
    } else if start[0] < 0.0 {
        -1.0
    } else {
        return false;
    };
    // The expansion of sign * g, its remainder's bound at its least.
    let least = if sign > 0.0 { next.0 } else { -next.1 };
    let mut coefficients = [0.0; 4];
    let factorial = [1.0, 1.0, 2.0, 6.0];
    for (i, &v) in start.iter().enumerate() {
        coefficients[i] = sign * v / factorial[i];
    }
    coefficients[q] = least / factorial[q];
    least_of_cubic(&coefficients, h) > margin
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
    /// `|R|'`, m/s.
    com_radial_rate: f64,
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
            com_radial_rate: s.com.dot(&s.com_velocity) / radius,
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
    /// `backward`; without `b`, over the time `h` from `a`, from `a` alone), or `None` if no
    /// candidate is confirmed in a few tries (a step too long for its motion, or a motion
    /// near the model's singularities).
    fn new(
        c: &Constants,
        a: &RelativeState,
        b: Option<&RelativeState>,
        h: f64,
        backward: bool,
    ) -> Option<Self> {
        Self::with_shift(c, a, b, h, backward, true, None).map(|(bounds, _)| bounds)
    }

    /// [`StepBounds::new`], the oscillator's energy taken about the start's balanced
    /// extension (`shifted`: its growth `(t - t0) sup |F'|`, quadratic in the time, the
    /// tighter over a step) or about zero (its growth `|F|`, linear, the tighter over many).
    /// A first guess `hint` of the candidate (the last step's) saves rounds; the candidate
    /// that held is returned with the bounds.
    fn with_shift(
        c: &Constants,
        a: &RelativeState,
        b: Option<&RelativeState>,
        h: f64,
        backward: bool,
        shifted: bool,
        hint: Option<&Candidate>,
    ) -> Option<(Self, Candidate)> {
        // Friction lowers the oscillator's energy forward in time and raises it backward:
        // `sqrt(E)` grows at most at `|F - F_s| + c sqrt(E)` then.
        let raising = if backward { c.damping } else { 0.0 };
        let shift = if shifted {
            Invariants::shift(c, a)
        } else {
            0.0
        };
        let start = Invariants::of(c, a, shift);
        let end = b.map(|b| Invariants::of(c, b, shift));
        let other = end.unwrap_or(start);
        let mut candidate = Candidate {
            root_energy: 1.05 * start.root_energy.max(other.root_energy) + f64::MIN_POSITIVE,
            momentum: 1.05 * start.momentum.max(other.momentum) + f64::MIN_POSITIVE,
            energy_change: 2.0 * (other.com_energy - start.com_energy).abs()
                + 1e-15 * start.com_energy.abs(),
            momentum_change: 2.0 * (other.com_momentum - start.com_momentum).abs()
                + 1e-15 * start.com_momentum,
        };
        if let Some(hint) = hint {
            // Not a bound: only where the next round starts (NaN keeps the own guess).
            candidate.root_energy = candidate.root_energy.max(hint.root_energy);
            candidate.momentum = candidate.momentum.max(hint.momentum);
            candidate.energy_change = candidate.energy_change.max(hint.energy_change * h);
            candidate.momentum_change = candidate.momentum_change.max(hint.momentum_change * h);
        }
        for _ in 0..16 {
            // From the start alone: what holds until the motion first leaves the candidate.
            let bounds = Self::within(c, &start, None, shift, &candidate, h)?;
            // About the balanced extension, |F - F_s| <= (t - t0) sup |F'|; about zero (or
            // without a spring), |F| itself.
            let forcing = if shifted && c.stiffness > 0.0 {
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
                return Self::within(c, &start, end.as_ref(), shift, &grown, h)
                    .map(|bounds| (bounds, candidate));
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
        let speed = (rate * rate + transverse * transverse).sqrt();
        // The centre of mass between the periapsis and the apoapsis of the extreme orbits.
        let energy = start.com_energy + k.energy_change;
        let momentum = (start.com_momentum - k.momentum_change).max(0.0);
        let gm = c.gm;
        let root = (gm * gm + 2.0 * energy * momentum * momentum)
            .max(0.0)
            .sqrt();
        let kepler_low = momentum * momentum / (gm + root);
        // Over the time h, also |R| >= |R0| - |R0'| h - B h^2/2 with |R|'' >= -B,
        // B = GM/r^2 + |dA| at the Keplerian least distance r.
        let kepler_segment = kepler_low - c.mu_max * separation_high;
        let pull = gm / (kepler_low * kepler_low)
            + 3.0 * gm * c.mu1 * c.mu2 * separation_high * separation_high / kepler_segment.powi(4);
        let local_low = if kepler_segment > 0.0 {
            start.com_distance - start.com_radial_rate.abs() * h - 0.5 * pull * h * h
        } else {
            0.0
        };
        let com_low = kepler_low.max(local_low);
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
    /// `reach sup |x''|` of its values at the ends (`reach` half the step for its two ends,
    /// all of it for its start alone), and below `|d'| + |W| |d|`.
    fn orbital_motion(&self, c: &Constants, end_speed: f64, reach: f64) -> Option<(f64, f64)> {
        let (low, high) = (self.com_momentum_low, self.com_momentum_high);
        if low.is_nan() || low <= 0.0 {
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
        let speed = (self.speed + turn * rho).min(end_speed + reach * acceleration);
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
    /// quantity `q` with `|q'| <= b` stays within `reach b` of the range of its values at the
    /// ends (`reach` half the step for its two ends, all of it for its start alone).
    /// `sup |T'|` and `T''` bound each other; each round of the iteration keeps a valid bound
    /// of `sup |T'|`, since its new bound grows with it.
    fn tension_curvature(&self, c: &Constants, reach: f64, ends: Ends) -> (f64, f64) {
        let (rho, w, p) = (self.separation_low, self.transverse, self.extension_rate);
        let half = reach;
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
        for _ in 0..2 {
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
        let mut proved = vec![0; watched.len()];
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
            let Some(bounds) = StepBounds::new(&c, &a, Some(&b), length, t1 < t0) else {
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
                0.5 * length,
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
                bounds.orbital_motion(&c, end_speed(&a).max(end_speed(&b)), 0.5 * length)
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
                let screen = BuiltinScreen::new(model.clone(), w);
                let (ga, gb) = (watched_value(p, w, &a), watched_value(p, w, &b));
                if ga == 0.0 || gb == 0.0 || ga.is_nan() || gb.is_nan() {
                    continue;
                }
                screened[k] += 1;
                let summary = |t: f64, s: &RelativeState| {
                    let mut summary = [0.0; crate::ode::events::SUMMARY_WIDTH];
                    screen.summarize(t, &s.to_flat(), &mut summary);
                    summary
                };
                let mut end_summary = summary(t1, &b);
                if !screen.clears(&summary(t0, &a), &mut end_summary, ga, gb) {
                    continue;
                }
                cleared[k] += 1;
                // A proof from the start alone over four steps' time: no zero up to its end.
                if w != Watched::Impact && (ga > 0.0) == (gb > 0.0) {
                    let horizon = 4.0 * length;
                    let start_end = End::of(&summary(t0, &a));
                    if screen.proves(&start_end, None, (ga, ga), horizon, t1 > t0, &mut None) {
                        let (_, last) = dense.span().unwrap();
                        let reach = if t1 > t0 {
                            (t0 + horizon).min(last)
                        } else {
                            (t0 - horizon).max(last)
                        };
                        for j in 0..=400 {
                            let t = t0 + (reach - t0) * f64::from(j) / 400.0;
                            let g = watched_value(p, w, &dense.relative(t).unwrap());
                            assert!(
                                g * ga > 0.0,
                                "{w:?} proved from {t0} over {horizon} s, but {g} at {t}"
                            );
                        }
                        proved[k] += 1;
                    }
                }
                let until = end_summary[CERTIFIED];
                if until.is_finite() {
                    // A proof beyond the step: the function keeps its sign up to its end
                    // (within the run).
                    let (first, last) = dense.span().unwrap();
                    let limit = if t1 > t0 {
                        until.min(last)
                    } else {
                        until.max(last)
                    };
                    for j in 0..=400 {
                        let t = t0 + (limit - t0) * f64::from(j) / 400.0;
                        let g = watched_value(p, w, &dense.relative(t).unwrap());
                        assert!(
                            g * ga > 0.0,
                            "{w:?} cleared up to {until} from {t0}, but {g} at {t}"
                        );
                    }
                    let _ = first;
                }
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
        println!("proved over four steps {proved:?}");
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
        // An orbit that meets the planet: its periapsis 180 km below the surface, reached
        // half an orbit after the start at apoapsis, 630 km up.
        let p = Params {
            k: 0.07,
            mu: 0.01,
            ..Params::default()
        };
        let mut s = radial(&p, 7_000_002.0).unwrap().relative_state();
        s.com_velocity *= 0.97;
        expect(
            check_run(&p, s, (0.0, 3000.0), Method::Dop853, &watched),
            [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
    }
}
