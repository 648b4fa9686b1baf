//! Vectors, rotations and the ZYX Euler convention of the paper.
//!
//! The glam types are the ones rapier 0.36 speaks (`DVec3`, `DQuat`), re-exported so that every
//! crate of the workspace uses the same ones.

pub use rapier3d_f64::glamx::{DMat3, DQuat, DVec3};

/// Wraps an angle to (−π, π].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut w = a % two_pi;
    if w > std::f64::consts::PI {
        w -= two_pi;
    } else if w <= -std::f64::consts::PI {
        w += two_pi;
    }
    w
}

/// ZYX Euler angles `[φ, θ, ψ]` (roll, pitch, yaw) of a rotation, `R = Rz(ψ) Ry(θ) Rx(φ)`;
/// ψ in (−π, π].
#[inline]
pub fn euler_zyx(q: DQuat) -> [f64; 3] {
    let r = DMat3::from_quat(q);
    // glam matrices are column-major: r.col(j)[i] = R[i][j].
    let r31 = r.x_axis.z;
    let r32 = r.y_axis.z;
    let r33 = r.z_axis.z;
    let r21 = r.x_axis.y;
    let r11 = r.x_axis.x;
    let theta = (-r31).clamp(-1.0, 1.0).asin();
    let phi = r32.atan2(r33);
    let psi = r21.atan2(r11);
    [phi, theta, psi]
}

/// The ZYX yaw ψ ∈ (−π, π] of a unit quaternion, without building the matrix (hot path).
#[inline]
pub fn yaw_zyx(q: DQuat) -> f64 {
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// The rotation `Rz(ψ) Ry(θ) Rx(φ)`.
#[inline]
pub fn quat_from_euler_zyx(phi: f64, theta: f64, psi: f64) -> DQuat {
    DQuat::from_rotation_z(psi) * DQuat::from_rotation_y(theta) * DQuat::from_rotation_x(phi)
}

/// Euler rates `[φ', θ', ψ']` from body rates Ω (the inverse of eq 4).
/// Singular at θ = ±π/2; the cosine is floored to keep the result finite.
#[inline]
pub fn euler_rates(euler: [f64; 3], body_rates: DVec3) -> [f64; 3] {
    let (sphi, cphi) = euler[0].sin_cos();
    let ctheta = euler[1].cos();
    let ctheta = if ctheta.abs() < 1e-9 {
        1e-9f64.copysign(ctheta)
    } else {
        ctheta
    };
    let ttheta = euler[1].sin() / ctheta;
    let (p, q, r) = (body_rates.x, body_rates.y, body_rates.z);
    let a = q * sphi + r * cphi;
    [p + a * ttheta, q * cphi - r * sphi, a / ctheta]
}

/// Body rates Ω from Euler angles and rates (eq 4).
#[inline]
pub fn body_rates_from_euler(euler: [f64; 3], rates: [f64; 3]) -> DVec3 {
    let (sphi, cphi) = euler[0].sin_cos();
    let (stheta, ctheta) = euler[1].sin_cos();
    let [dphi, dtheta, dpsi] = rates;
    DVec3::new(
        dphi - dpsi * stheta,
        dtheta * cphi + dpsi * sphi * ctheta,
        -dtheta * sphi + dpsi * cphi * ctheta,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_round_trip() {
        for &(p, t, y) in &[(0.1, -0.2, 0.3), (-1.0, 0.5, 3.0), (0.0, 0.0, -2.5)] {
            let e = euler_zyx(quat_from_euler_zyx(p, t, y));
            assert!(
                (e[0] - p).abs() < 1e-12 && (e[1] - t).abs() < 1e-12 && (e[2] - y).abs() < 1e-12
            );
        }
    }

    #[test]
    fn matrix_matches_model_md() {
        // R[0][2] = cφ sθ cψ + sφ sψ (docs/PAPER.md §1)
        let (p, t, y) = (0.3f64, -0.4f64, 1.1f64);
        let r = DMat3::from_quat(quat_from_euler_zyx(p, t, y));
        let r13 = p.cos() * t.sin() * y.cos() + p.sin() * y.sin();
        assert!((r.z_axis.x - r13).abs() < 1e-12);
    }

    #[test]
    fn euler_rates_invert_eq4() {
        let e = [0.2, -0.3, 1.0];
        let rates = [0.5, -1.5, 2.0];
        let back = euler_rates(e, body_rates_from_euler(e, rates));
        for i in 0..3 {
            assert!((back[i] - rates[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn yaw_matches_full_extraction() {
        for &(p, t, y) in &[(0.1, -0.2, 0.3), (-1.0, 0.5, 3.0), (0.7, 1.2, -2.5)] {
            let q = quat_from_euler_zyx(p, t, y);
            assert!((yaw_zyx(q) - euler_zyx(q)[2]).abs() < 1e-12);
        }
    }

    #[test]
    fn wrap() {
        assert!((wrap_angle(5.0) - (5.0 - std::f64::consts::TAU)).abs() < 1e-12);
        assert_eq!(wrap_angle(0.5), 0.5);
        assert!((wrap_angle(-4.0) - (-4.0 + std::f64::consts::TAU)).abs() < 1e-12);
    }
}
