//! Direct solar flux (1.40–1.44): q_S = S · max(0, N·S), and 0 in shadow (1.79).

use nalgebra::{RealField, Vector3};

/// q_S (W/m²) and ∂q_S/∂N for the orbital-frame unit normal `n`, Sun unit vector `sun`, solar flux S.
///
/// At the clip N·S = 0 the one-sided (zero) gradient is returned, consistent with the zero value.
pub fn direct<T: RealField + Copy>(
    n: &Vector3<T>,
    sun: &Vector3<T>,
    solar_flux: T,
    in_shadow: bool,
) -> (T, Vector3<T>) {
    // cos ζ = N·S (1.42)
    let cos_zeta = n.dot(sun);
    if in_shadow || !(cos_zeta > T::zero()) {
        return (T::zero(), Vector3::zeros());
    }
    (solar_flux * cos_zeta, sun * solar_flux)
}
