//! The map between the inertial frame `Oxyz` and axes `O x~ y~ z` turning about `Oz` at a
//! constant rate `omega` (paper eqs. 15-16). The two coincide at `t = 0`.

use nalgebra::Vector3;

use crate::state::State;

/// Rotates `v` about `Oz` by `angle` (rad).
#[inline]
fn rotate_z(v: &Vector3<f64>, angle: f64) -> Vector3<f64> {
    let (sin, cos) = angle.sin_cos();
    Vector3::new(v.x * cos - v.y * sin, v.x * sin + v.y * cos, v.z)
}

/// `omega z^ x r`: the velocity that the frame's rotation gives a point at rest in it.
#[inline]
fn transport_velocity(omega: f64, r: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-omega * r.y, omega * r.x, 0.0)
}

/// Position (m) and velocity (m/s) of one point from the rotating frame to the inertial one
/// at time `t` (s): `r = Rz(omega t) r~`, `v = Rz(omega t) (v~ + omega z^ x r~)`.
pub fn point_to_inertial(
    r: &Vector3<f64>,
    v: &Vector3<f64>,
    omega: f64,
    t: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let angle = omega * t;
    (
        rotate_z(r, angle),
        rotate_z(&(v + transport_velocity(omega, r)), angle),
    )
}

/// Position (m) and velocity (m/s) of one point from the inertial frame to the rotating one
/// at time `t` (s): the inverse of [`point_to_inertial`].
pub fn point_to_rotating(
    r: &Vector3<f64>,
    v: &Vector3<f64>,
    omega: f64,
    t: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let angle = -omega * t;
    let r_rot = rotate_z(r, angle);
    (
        r_rot,
        rotate_z(v, angle) - transport_velocity(omega, &r_rot),
    )
}

/// A state given in the frame rotating at `omega` (rad/s), expressed in the inertial frame at
/// time `t` (s).
pub fn rotating_to_inertial(s: &State, omega: f64, t: f64) -> State {
    let (r1, v1) = point_to_inertial(&s.r1, &s.v1, omega, t);
    let (r2, v2) = point_to_inertial(&s.r2, &s.v2, omega, t);
    State { r1, r2, v1, v2 }
}

/// An inertial state expressed in the frame rotating at `omega` (rad/s) at time `t` (s).
pub fn inertial_to_rotating(s: &State, omega: f64, t: f64) -> State {
    let (r1, v1) = point_to_rotating(&s.r1, &s.v1, omega, t);
    let (r2, v2) = point_to_rotating(&s.r2, &s.v2, omega, t);
    State { r1, r2, v1, v2 }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Vector3<f64>, b: &Vector3<f64>, tol: f64) -> bool {
        (a - b).norm() <= tol * (1.0 + b.norm())
    }

    #[test]
    fn a_point_at_rest_in_the_rotating_frame_moves_on_a_circle() {
        let omega = 1.1e-3;
        let r = Vector3::new(7.0e6, 0.0, 5.0);
        for t in [0.0, 100.0, 1234.5, -300.0] {
            let (ri, vi) = point_to_inertial(&r, &Vector3::zeros(), omega, t);
            let angle = omega * t;
            let expected_r = Vector3::new(7.0e6 * angle.cos(), 7.0e6 * angle.sin(), 5.0);
            let expected_v = Vector3::new(
                -7.0e6 * omega * angle.sin(),
                7.0e6 * omega * angle.cos(),
                0.0,
            );
            assert!(close(&ri, &expected_r, 1e-15), "{ri} vs {expected_r}");
            assert!(close(&vi, &expected_v, 1e-15), "{vi} vs {expected_v}");
        }
    }

    #[test]
    fn the_velocity_map_is_the_time_derivative_of_the_position_map() {
        // v = d/dt [Rz(omega t) r~(t)] for a point moving as r~(t) = r0 + u t in the rotating frame.
        let omega = 2.0e-3;
        let r0 = Vector3::new(1.0e6, -2.0e6, 3.0e5);
        let u = Vector3::new(10.0, 20.0, -5.0);
        let t = 42.0;
        let h = 1e-3;
        let pos = |t: f64| point_to_inertial(&(r0 + u * t), &u, omega, t).0;
        let numeric = (pos(t + h) - pos(t - h)) / (2.0 * h);
        let (_, v) = point_to_inertial(&(r0 + u * t), &u, omega, t);
        assert!(close(&v, &numeric, 1e-9), "{v} vs {numeric}");
    }

    #[test]
    fn both_directions_are_inverse() {
        let s = State {
            r1: Vector3::new(7.0e6, 1.0, 2.0),
            r2: Vector3::new(6.9e6, -3.0, 4.0),
            v1: Vector3::new(1.0, 7546.0, 0.3),
            v2: Vector3::new(-2.0, 7500.0, 0.1),
        };
        for (omega, t) in [(1.0e-3, 0.0), (1.0e-3, 5000.0), (-3.0e-4, -77.0)] {
            let back = rotating_to_inertial(&inertial_to_rotating(&s, omega, t), omega, t);
            for (a, b) in [
                (back.r1, s.r1),
                (back.r2, s.r2),
                (back.v1, s.v1),
                (back.v2, s.v2),
            ] {
                assert!(close(&a, &b, 1e-15), "{a} vs {b}");
            }
        }
    }
}
