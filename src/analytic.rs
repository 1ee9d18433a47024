//! Closed-form solutions that the tests and examples check the solver against
//! (Johnson, *Contact Mechanics*, 1985: Hertz Sect. 4.2 (sphere and cylinder), Cattaneo–Mindlin Sect. 7.1,
//! Mindlin–Deresiewicz Sect. 7.3). `e_star` is the plane-strain modulus
//! `E / (1 - nu^2)` of the elastic body against a rigid one; `g` its shear modulus.
use std::f64::consts::PI;

/// Hertz's rigid sphere on an elastic half-space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hertz {
    /// Total normal force P (N).
    pub force: f64,
    /// Contact radius a (m).
    pub radius: f64,
    /// Maximum pressure p0 (Pa).
    pub max_pressure: f64,
}

impl Hertz {
    /// A sphere of radius `r` indented by `d`: `a = sqrt(R d)`, `P = 4/3 E* sqrt(R) d^1.5`,
    /// `p0 = 2 E* a / (pi R)`.
    pub fn indented(e_star: f64, r: f64, d: f64) -> Hertz {
        let a = (r * d).sqrt();
        Hertz {
            force: 4.0 / 3.0 * e_star * r.sqrt() * d.powf(1.5),
            radius: a,
            max_pressure: 2.0 * e_star * a / (PI * r),
        }
    }
    /// A sphere of radius `r` pressed by the force `p`: `a = (3 P R / (4 E*))^(1/3)`.
    pub fn loaded(e_star: f64, r: f64, p: f64) -> Hertz {
        let a = (3.0 * p * r / (4.0 * e_star)).cbrt();
        Hertz::indented(e_star, r, a * a / r)
    }

    /// The stresses on the axis at depth `z` below the centre (Johnson eq. 3.45): the
    /// radial (= hoop) stress `σ_r / p0 = -(1 + ν) [1 - (z/a) atan(a/z)] + 1/2 (1 +
    /// z²/a²)^-1` and the normal stress `σ_z / p0 = -(1 + z²/a²)^-1` (Pa, compression
    /// negative), for a body of Poisson's ratio `nu`.
    pub fn axis_stress(&self, z: f64, nu: f64) -> [f64; 2] {
        let (a, p0) = (self.radius, self.max_pressure);
        let s = 1.0 / (1.0 + (z / a).powi(2));
        let edge = if z == 0.0 { 1.0 } else { 1.0 - z / a * (a / z).atan() };
        [p0 * (-(1.0 + nu) * edge + 0.5 * s), -p0 * s]
    }

    /// The radial stress on the surface at the contact's edge, `(1 - 2ν) p0 / 3` (Pa,
    /// tension; Johnson eq. 3.44), the largest tensile stress of the contact.
    pub fn edge_stress(&self, nu: f64) -> f64 {
        (1.0 - 2.0 * nu) * self.max_pressure / 3.0
    }
}

/// Hertz's rigid cylinder of radius `r` on an elastic half-space (plane strain, per
/// unit length of the cylinder).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HertzLine {
    /// Normal force per unit length P' (N/m).
    pub force_per_length: f64,
    /// Contact half-width a (m).
    pub half_width: f64,
    /// Maximum pressure p0 (Pa).
    pub max_pressure: f64,
}

impl HertzLine {
    /// The contact of half-width `a`: `P' = pi a^2 E* / (4R)`, `p0 = a E* / (2R)`.
    pub fn of_half_width(e_star: f64, r: f64, a: f64) -> HertzLine {
        HertzLine {
            force_per_length: PI * a * a * e_star / (4.0 * r),
            half_width: a,
            max_pressure: a * e_star / (2.0 * r),
        }
    }
    /// The contact under `p` per unit length: `a = sqrt(4 P' R / (pi E*))`.
    pub fn loaded(e_star: f64, r: f64, p: f64) -> HertzLine {
        HertzLine::of_half_width(e_star, r, (4.0 * p * r / (PI * e_star)).sqrt())
    }
}

/// Cattaneo–Mindlin: a tangential force `Q < mu P` after the normal force `P` on a
/// Hertz contact of radius `a`, without normal–tangential coupling (nu = 0.5 against a
/// rigid body, or identical bodies).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CattaneoMindlin {
    pub mu: f64,
    pub force: f64,
    pub radius: f64,
    pub shear_modulus: f64,
    pub poisson: f64,
}

impl CattaneoMindlin {
    /// Stick radius over contact radius at `Q / (mu P) = t`: `(1 - t)^(1/3)`.
    pub fn stick_ratio(t: f64) -> f64 {
        (1.0 - t).cbrt()
    }
    /// The tangential displacement at gross slip, `3 mu P (2 - nu) / (16 G a)`.
    pub fn slip_displacement(&self) -> f64 {
        3.0 * self.mu * self.force * (2.0 - self.poisson)
            / (16.0 * self.shear_modulus * self.radius)
    }
    /// The tangential displacement at `Q / (mu P) = t`: `δ_slip [1 - (1 - t)^(2/3)]`.
    pub fn displacement(&self, t: f64) -> f64 {
        self.slip_displacement() * (1.0 - (1.0 - t).powf(2.0 / 3.0))
    }
    /// Mindlin–Deresiewicz: the friction work of one full cycle between `±Q*`, `t =
    /// Q* / (mu P)`: `9 mu^2 P^2 (2 - nu) / (10 G a) [1 - (1-t)^(5/3) - (5t/6)(1 + (1-t)^(2/3))]`.
    pub fn energy_per_cycle(&self, t: f64) -> f64 {
        let (mu, p) = (self.mu, self.force);
        9.0 * mu * mu * p * p * (2.0 - self.poisson) / (10.0 * self.shear_modulus * self.radius)
            * (1.0 - (1.0 - t).powf(5.0 / 3.0) - 5.0 * t / 6.0 * (1.0 + (1.0 - t).powf(2.0 / 3.0)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_forms_are_consistent() {
        let h = Hertz::indented(2.3e11, 100.0, 7e-5);
        let back = Hertz::loaded(2.3e11, 100.0, h.force);
        assert!(
            (back.radius - h.radius).abs() < 1e-12 * h.radius
                && (back.max_pressure - h.max_pressure).abs() < 1e-9 * h.max_pressure
        );
        // The mean pressure is 2/3 of the maximum.
        assert!(
            (h.force / (PI * h.radius * h.radius) - 2.0 / 3.0 * h.max_pressure).abs()
                < 1e-9 * h.max_pressure
        );
        // A cylinder: back from the load per unit length; the mean pressure is pi/4 of p0.
        let line = HertzLine::loaded(2.3e11, 0.01, 2e5);
        assert!(
            (HertzLine::of_half_width(2.3e11, 0.01, line.half_width).force_per_length / 2e5 - 1.0)
                .abs()
                < 1e-12
        );
        assert!((2e5 / (2.0 * line.half_width) / line.max_pressure - PI / 4.0).abs() < 1e-12);
        let cm = CattaneoMindlin {
            mu: 0.3,
            force: 1e6,
            radius: 0.08,
            shear_modulus: 8e10,
            poisson: 0.5,
        };
        assert_eq!(CattaneoMindlin::stick_ratio(0.0), 1.0);
        assert!((cm.displacement(1.0) - cm.slip_displacement()).abs() < 1e-20);
        // Small amplitudes: the energy grows as t^3 (Johnson eq. 7.59).
        let (e1, e2) = (cm.energy_per_cycle(1e-2), cm.energy_per_cycle(2e-2));
        assert!((e2 / e1 - 8.0).abs() < 0.1, "{}", e2 / e1);
    }
}
