//! The control-oriented model of the paper (eqs 18–23, 28–31): `X'' = f(X) + g(X)·U + d`.

use quadsmc_env::QuadParams;

/// Channel order used everywhere in this crate: the paper's `X = [φ, θ, ψ, x, y, z]`.
pub const CHANNELS: [&str; 6] = ["phi", "theta", "psi", "x", "y", "z"];

/// Index of each channel in [`CHANNELS`].
pub mod channel {
    /// Roll φ.
    pub const PHI: usize = 0;
    /// Pitch θ.
    pub const THETA: usize = 1;
    /// Yaw ψ.
    pub const PSI: usize = 2;
    /// x.
    pub const X: usize = 3;
    /// y.
    pub const Y: usize = 4;
    /// z (up).
    pub const Z: usize = 5;
}

/// What a sliding-mode controller knows of the vehicle: the drift `f(X, X')` and the input
/// gains `b_i` of `X_i'' = f_i + b_i U_i + d_i`, with `U = [U2, U3, U4, Ux, Uy, U1]`.
///
/// Drag, aerodynamic friction, the rotor gyroscopic torque and the Euler/body-rate difference are
/// not in it: the paper lumps them into the disturbance `d`.
///
/// ```
/// use quadsmc_controllers::ControlModel;
/// use quadsmc_env::QuadParams;
/// let model = ControlModel::new(&QuadParams::default());
/// // z'' = U1/m − g: hovering needs U1 = m g.
/// let f = model.drift([0.0; 6]);
/// assert!((f[5] + model.input_gain()[5] * 0.65 * 9.806).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlModel {
    /// `a1 = (Iy − Iz)/Ix`, `a2 = (Iz − Ix)/Iy`, `a3 = (Ix − Iy)/Iz`.
    pub a: [f64; 3],
    /// `b = [l/Ix, l/Iy, 1/Iz, 1/m, 1/m, 1/m]`.
    pub b: [f64; 6],
    /// Gravity, m/s².
    pub g: f64,
}

impl ControlModel {
    /// The model of a vehicle with `params` (the controllers pass the *nominal* parameters).
    pub fn new(params: &QuadParams) -> Self {
        let p = params;
        Self {
            a: [
                (p.iy - p.iz) / p.ix,
                (p.iz - p.ix) / p.iy,
                (p.ix - p.iy) / p.iz,
            ],
            b: [
                p.l / p.ix,
                p.l / p.iy,
                1.0 / p.iz,
                1.0 / p.m,
                1.0 / p.m,
                1.0 / p.m,
            ],
            g: p.g,
        }
    }

    /// `f = [a1 ψ'θ', a2 φ'ψ', a3 θ'φ', 0, 0, −g]` from the rates `X' = [φ', θ', ψ', x', y', z']`.
    #[inline]
    pub fn drift(&self, rates: [f64; 6]) -> [f64; 6] {
        let [dphi, dtheta, dpsi] = [rates[0], rates[1], rates[2]];
        [
            self.a[0] * dpsi * dtheta,
            self.a[1] * dphi * dpsi,
            self.a[2] * dtheta * dphi,
            0.0,
            0.0,
            -self.g,
        ]
    }

    /// The input gains `b_i`.
    #[inline]
    pub fn input_gain(&self) -> [f64; 6] {
        self.b
    }
}
