//! Spherical-cap geometry and the conformal (stereographic) chart used to mesh caps.

use std::f64::consts::PI;

/// A spherical cap standing on the plane `z = 0`: base radius `R`, apex height `h`
/// (apex on the axis at `z = h`).
///
/// * sphere radius `rho = (R^2 + h^2) / (2 h)`, sphere centre at `z = h - rho`;
/// * profile `z(r) = sqrt(rho^2 - r^2) - (rho - h)` for `r <= R` (upper branch; for
///   `h > R` the cap overhangs its base circle and is not a graph over the base disk);
/// * cap (polar) angle `alpha`, seen from the sphere centre, between the axis and the
///   base circle: `tan(alpha / 2) = h / R`, i.e. `sin(alpha) = R / rho` with
///   `alpha <= pi/2` for `h <= R` (`h <= rho`) and `alpha = pi - asin(R / rho)` for `h > R`;
/// * arc length apex -> rim `S = rho * alpha`, area `2 pi rho h`,
///   volume between cap and base plane `pi h^2 (3 rho - h) / 3`,
///   rim slope `tan(alpha)` (`dz/dr -> -tan(alpha)` at `r -> R`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cap {
    /// Base radius `R` (mm).
    pub radius: f64,
    /// Apex height `h` (mm).
    pub height: f64,
}

impl Cap {
    /// Cap of base radius `radius` and apex height `height` (no validation).
    pub fn new(radius: f64, height: f64) -> Cap {
        Cap { radius, height }
    }

    /// Sphere radius `rho = (R^2 + h^2) / (2 h)`.
    pub fn sphere_radius(&self) -> f64 {
        (self.radius * self.radius + self.height * self.height) / (2.0 * self.height)
    }

    /// Cap angle `alpha = 2 atan(h / R)` in `(0, pi)` (correct branch for `h > R`).
    pub fn cap_angle(&self) -> f64 {
        2.0 * (self.height / self.radius).atan()
    }

    /// Arc length from the apex to the rim along a meridian, `S = rho * alpha`.
    pub fn arc_length(&self) -> f64 {
        self.sphere_radius() * self.cap_angle()
    }

    /// Cap area `2 pi rho h`.
    pub fn area(&self) -> f64 {
        2.0 * PI * self.sphere_radius() * self.height
    }

    /// Volume between the cap and its base disk, `pi h^2 (3 rho - h) / 3`.
    pub fn volume(&self) -> f64 {
        PI * self.height * self.height * (3.0 * self.sphere_radius() - self.height) / 3.0
    }

    /// Largest horizontal distance of the cap from its axis: `R` for `h <= R`,
    /// `rho` for an overhanging cap (`h > R`).
    pub fn footprint_radius(&self) -> f64 {
        if self.height > self.radius {
            self.sphere_radius()
        } else {
            self.radius
        }
    }

    /// Profile height `z(r) = sqrt(rho^2 - r^2) - (rho - h)` (upper branch), `r` clamped to `[0, R]`.
    pub fn z_at(&self, r: f64) -> f64 {
        let rho = self.sphere_radius();
        let r = r.clamp(0.0, self.radius);
        (rho * rho - r * r).max(0.0).sqrt() - (rho - self.height)
    }

    /// Conformal chart of the cap: the parameter disk `u <= R` (u = distance from the
    /// axis in the parameter plane) maps to the cap by the stereographic projection from
    /// the antipode of the apex, scaled so that the rim `u = R` maps to itself:
    ///
    /// `tau = h u / R^2 = tan(theta / 2)` (theta = polar angle from the sphere centre),
    /// `r(u) = 2 rho tau / (1 + tau^2) = rho sin(theta)`,
    /// `z(u) = h - 2 rho tau^2 / (1 + tau^2) = rho cos(theta) - (rho - h)`.
    ///
    /// Returns `(r, z)`. The map is conformal with isotropic stretch [`Self::chart_stretch`].
    pub fn chart(&self, u: f64) -> (f64, f64) {
        let rho = self.sphere_radius();
        let tau = self.height * u / (self.radius * self.radius);
        let d = 1.0 + tau * tau;
        (2.0 * rho * tau / d, self.height - 2.0 * rho * tau * tau / d)
    }

    /// Isotropic stretch (physical length / parameter length) of [`Self::chart`] at `u`:
    /// `lambda(u) = (1 + T^2) / (1 + tau^2)`, `T = h / R`; `lambda = 1` at the rim and
    /// `1 + T^2 = 2 rho h / R^2` at the apex.
    pub fn chart_stretch(&self, u: f64) -> f64 {
        let t = self.height / self.radius;
        let tau = self.height * u / (self.radius * self.radius);
        (1.0 + t * t) / (1.0 + tau * tau)
    }

    /// Geodesic distance on the cap from the chart point `u` to the rim: `rho (alpha - theta(u))`.
    pub fn distance_to_rim(&self, u: f64) -> f64 {
        let tau = self.height * u / (self.radius * self.radius);
        (self.sphere_radius() * (self.cap_angle() - 2.0 * tau.atan())).max(0.0)
    }

    /// Chart parameter `u` of the point at horizontal distance `r` from the axis on the
    /// upper part of the cap (`theta <= pi/2`): inverts `r = 2 rho tau / (1 + tau^2)` as
    /// `tau = r / (rho + sqrt(rho^2 - r^2))`, `u = tau R^2 / h`. `None` for `r` outside
    /// `[0, min(R, rho)]`.
    pub fn chart_parameter_of_radius(&self, r: f64) -> Option<f64> {
        let rho = self.sphere_radius();
        if !(r >= 0.0 && r <= self.radius.min(rho)) {
            return None;
        }
        let tau = r / (rho + (rho * rho - r * r).max(0.0).sqrt());
        Some(tau * self.radius * self.radius / self.height)
    }
}
