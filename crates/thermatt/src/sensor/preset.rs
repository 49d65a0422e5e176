//! Named sensor presets ДРТП-1 and ДРТП-2 (§4.2.2–4.2.3) and the optional conductive leak to the structure.

use super::coating::{Coating, EKOM2};
use super::material::{Material, COPPER_DRTP1, OTM931};
use super::SensorError;

/// Where the thermocouples sit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Thermocouples {
    /// One thermocouple on the (thin, isothermal) plate, ДРТП-1.
    Plate,
    /// Thermocouples on the heated front face (control) and on the back face (measurement), ДРТП-2.
    FrontAndBack,
}

/// A sensor plate: material, coating, geometry, instrumentation and the leak to the mounting structure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSpec {
    /// Preset name.
    pub name: &'static str,
    /// Plate material.
    pub material: Material,
    /// Coating of the front (sensing, radiating) face.
    pub coating: Coating,
    /// Thickness d (m).
    pub thickness_m: f64,
    /// Side of the square plate (m); sets the area A = side² that turns a conductance G into a per-area leak.
    pub side_m: f64,
    /// Thermocouple layout.
    pub thermocouples: Thermocouples,
    /// Conductance G (W/K) from the back face to the structure; 0 means the insulated back of (1.7).
    pub leak_conductance_w_k: f64,
    /// Structure temperature T_s (K) the leak connects to.
    pub structure_temp_k: f64,
}

impl SensorSpec {
    /// Plate area A = side² (m²).
    pub fn area_m2(&self) -> f64 {
        self.side_m * self.side_m
    }

    /// The per-area leak coefficient h = G / A (W/(m²·K)); the back face loses h (T_back − T_s).
    pub fn leak_w_m2k(&self) -> f64 {
        self.leak_conductance_w_k / self.area_m2()
    }

    /// The same sensor with a conductive leak G (W/K) to a structure at `structure_temp_k` (K).
    pub fn with_leak(self, conductance_w_k: f64, structure_temp_k: f64) -> Result<Self, SensorError> {
        if !(conductance_w_k >= 0.0 && conductance_w_k.is_finite() && structure_temp_k > 0.0) {
            return Err(SensorError::InvalidLeak {
                conductance_w_k,
                structure_temp_k,
            });
        }
        Ok(SensorSpec {
            leak_conductance_w_k: conductance_w_k,
            structure_temp_k,
            ..self
        })
    }

    /// Checks geometry and optics; every constructor in this crate calls it.
    pub fn validate(&self) -> Result<(), SensorError> {
        let geometry_ok = self.thickness_m > 0.0
            && self.thickness_m.is_finite()
            && self.side_m > 0.0
            && self.side_m.is_finite()
            && self.material.density_kg_m3 > 0.0
            && self.material.density_kg_m3.is_finite();
        if !geometry_ok {
            return Err(SensorError::InvalidGeometry {
                thickness_m: self.thickness_m,
                side_m: self.side_m,
                density_kg_m3: self.material.density_kg_m3,
            });
        }
        let e = self.coating.emissivity;
        if !(0.0..=1.0).contains(&e) {
            return Err(SensorError::InvalidEmissivity { emissivity: e });
        }
        if !(self.leak_conductance_w_k >= 0.0 && self.leak_conductance_w_k.is_finite()) {
            return Err(SensorError::InvalidLeak {
                conductance_w_k: self.leak_conductance_w_k,
                structure_temp_k: self.structure_temp_k,
            });
        }
        Ok(())
    }
}

/// ДРТП-1 (§4.2.2, Fig. 4.9): copper 30×30×0.3 mm, ЭКОМ-2, one type K thermocouple (100 µm) on the plate;
/// c(T) from (4.2). Insulated back unless a leak is added with [`SensorSpec::with_leak`].
pub const fn drtp1() -> SensorSpec {
    SensorSpec {
        name: "drtp1",
        material: COPPER_DRTP1,
        coating: EKOM2,
        thickness_m: 0.3e-3,
        side_m: 30e-3,
        thermocouples: Thermocouples::Plate,
        leak_conductance_w_k: 0.0,
        structure_temp_k: 293.15,
    }
}

/// ДРТП-2 (§4.2.3, Fig. 4.10): OTM-931 ceramic 30×30×3 mm, ЭКОМ-2, type K thermocouples on both faces.
pub const fn drtp2() -> SensorSpec {
    SensorSpec {
        name: "drtp2",
        material: OTM931,
        coating: EKOM2,
        thickness_m: 3e-3,
        side_m: 30e-3,
        thermocouples: Thermocouples::FrontAndBack,
        leak_conductance_w_k: 0.0,
        structure_temp_k: 293.15,
    }
}

/// Looks a preset up by name (`"drtp1"` or `"drtp2"`).
pub fn by_name(name: &str) -> Option<SensorSpec> {
    match name {
        "drtp1" => Some(drtp1()),
        "drtp2" => Some(drtp2()),
        _ => None,
    }
}
