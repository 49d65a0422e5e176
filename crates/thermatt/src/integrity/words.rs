//! [`Visit`] for the public-field types the estimator keeps. Each impl destructures its type exhaustively, so a new
//! field fails to compile here until it is covered by the checksum.

use super::{real, static_str, Visit, Visitor};
use crate::attitude::{ConfidenceConfig, DescentConfig, InitConfig, Loss, NoiseModel, Policy, RestartConfig};
use crate::estimator::{
    ChannelHealth, EpochProvider, EstimatorConfig, Exclusion, HealthConfig, OrbitSource, SunSource,
};
use crate::flux::AlbedoModel;
use crate::ihcp::{BeckConfig, Flags, FluxEstimate};
use crate::sensor::{Coating, Material, Property, SensorSpec, Thermocouples};
use crate::sun::FluxDistance;
use nalgebra::RealField;

impl Visit for Coating {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        let Coating {
            name,
            solar_absorptance,
            emissivity,
            range_k,
        } = self;
        static_str(name, v);
        v.f64(solar_absorptance);
        v.f64(emissivity);
        range_k.visit(v);
    }
}

impl Visit for Property {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        match self {
            Property::Constant(x) => {
                v.tag(0);
                v.f64(x);
            }
            Property::LinearCelsius { at_0c, per_k, range_k } => {
                v.tag(1);
                v.f64(at_0c);
                v.f64(per_k);
                range_k.visit(v);
            }
            Property::Table(t) => {
                // The table itself is `'static` (flash); its address and length are checksummed.
                v.tag(2);
                v.tag(t.as_ptr() as usize as u64);
                v.tag(t.len() as u64);
            }
        }
    }
}

impl Visit for Material {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        let Material {
            name,
            density_kg_m3,
            specific_heat,
            conductivity,
            heat_capacity_scale,
            conductivity_scale,
        } = self;
        static_str(name, v);
        v.f64(density_kg_m3);
        specific_heat.visit(v);
        conductivity.visit(v);
        v.f64(heat_capacity_scale);
        v.f64(conductivity_scale);
    }
}

impl Visit for SensorSpec {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        let SensorSpec {
            name,
            material,
            coating,
            thickness_m,
            side_m,
            thermocouples,
            leak_conductance_w_k,
            structure_temp_k,
        } = self;
        static_str(name, v);
        material.visit(v);
        coating.visit(v);
        v.f64(thickness_m);
        v.f64(side_m);
        v.tag(match thermocouples {
            Thermocouples::Plate => 0,
            Thermocouples::FrontAndBack => 1,
        });
        v.f64(leak_conductance_w_k);
        v.f64(structure_temp_k);
    }
}

impl Visit for BeckConfig {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        let BeckConfig {
            future_steps,
            sigma_t_k,
            quantum_k,
            nominal_dt_s,
            gap_factor,
            max_abs_flux_w_m2,
            temp_range_k,
            use_front,
            max_consecutive_rejects,
        } = self;
        future_steps.visit(v);
        for x in [sigma_t_k, quantum_k, nominal_dt_s, gap_factor, max_abs_flux_w_m2] {
            v.f64(x);
        }
        temp_range_k.visit(v);
        use_front.visit(v);
        max_consecutive_rejects.visit(v);
    }
}

impl Visit for Flags {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        v.u16(&mut self.0);
    }
}

impl<T: RealField + Copy> Visit for FluxEstimate<T> {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        let FluxEstimate {
            t_start_s,
            t_end_s,
            absorbed_flux_w_m2,
            sigma_w_m2,
            front_k,
            flags,
        } = self;
        v.f64(t_start_s);
        v.f64(t_end_s);
        real(absorbed_flux_w_m2, v);
        real(sigma_w_m2, v);
        real(front_k, v);
        flags.visit(v);
    }
}

impl Visit for Exclusion {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        v.tag(*self as u64);
    }
}

impl Visit for ChannelHealth {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        let ChannelHealth {
            fault,
            good_since_fault,
            last_accepted_t_s,
            repeats,
            last_flags,
            samples,
            rejected,
            initialised_t_s,
        } = self;
        fault.visit(v);
        good_since_fault.visit(v);
        last_accepted_t_s.visit(v);
        repeats.visit(v);
        last_flags.visit(v);
        samples.visit(v);
        rejected.visit(v);
        initialised_t_s.visit(v);
    }
}

impl Visit for HealthConfig {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        let HealthConfig {
            stuck_samples,
            stale_after_s,
            recovery_samples,
            warmup_s,
            max_hold_s,
            max_bracket_s,
            outlier_sigma,
            model_rel,
            model_floor_w_m2,
        } = self;
        stuck_samples.visit(v);
        recovery_samples.visit(v);
        for x in [
            stale_after_s,
            warmup_s,
            max_hold_s,
            max_bracket_s,
            outlier_sigma,
            model_rel,
            model_floor_w_m2,
        ] {
            v.f64(x);
        }
    }
}

impl<T: RealField + Copy> Visit for DescentConfig<T> {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        let DescentConfig {
            gradient_tolerance,
            step_tolerance_rad,
            max_iterations,
            reset_every,
            free,
            faithful_steps,
            abandon_above,
            abandon_after,
        } = self;
        real(gradient_tolerance, v);
        real(step_tolerance_rad, v);
        max_iterations.visit(v);
        reset_every.visit(v);
        free.visit(v);
        faithful_steps.visit(v);
        optional_real(abandon_above, v);
        abandon_after.visit(v);
    }
}

impl<T: RealField + Copy> Visit for InitConfig<T> {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        let InitConfig {
            azimuth_samples,
            starts,
            albedo_iterations,
            gauss_newton_scan,
            jitter_starts,
            jitter_rad,
            residual_tolerance,
        } = self;
        azimuth_samples.visit(v);
        starts.visit(v);
        albedo_iterations.visit(v);
        gauss_newton_scan.visit(v);
        jitter_starts.visit(v);
        real(jitter_rad, v);
        real(residual_tolerance, v);
    }
}

impl Visit for Policy {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        match self {
            Policy::Faithful => v.tag(0),
            Policy::Smart { restarts } => {
                v.tag(1);
                restarts.visit(v);
            }
        }
    }
}

impl<T: RealField + Copy> Visit for RestartConfig<T> {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        let RestartConfig {
            restarts,
            merge_angle_rad,
            ambiguity_ratio,
            ambiguity_floor_w2_m4,
            prune_ratio,
            descent,
            policy,
            init,
            noise,
            loss,
            confidence,
            confidence_restarts,
        } = self;
        restarts.visit(v);
        real(merge_angle_rad, v);
        real(ambiguity_ratio, v);
        real(ambiguity_floor_w2_m4, v);
        optional_real(prune_ratio, v);
        descent.visit(v);
        policy.visit(v);
        init.visit(v);
        match noise {
            None => v.tag(0),
            Some(NoiseModel { relative, floor_w_m2 }) => {
                v.tag(1);
                real(relative, v);
                real(floor_w_m2, v);
            }
        }
        match loss {
            Loss::LeastSquares => v.tag(0),
            Loss::Huber { k } => {
                v.tag(1);
                real(k, v);
            }
            Loss::Cauchy { c } => {
                v.tag(2);
                real(c, v);
            }
        }
        let ConfidenceConfig {
            min_likelihood_ratio,
            max_cost_per_dof,
            max_sigma_rad,
        } = confidence;
        real(min_likelihood_ratio, v);
        real(max_cost_per_dof, v);
        real(max_sigma_rad, v);
        confidence_restarts.visit(v);
    }
}

impl<T: RealField + Copy> Visit for EstimatorConfig<T> {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        let EstimatorConfig {
            solver,
            warm_restarts,
            cold_restarts,
            warm_max_gap_s,
            health,
            prefer_continuity,
            protection,
            max_evaluations,
        } = self;
        solver.visit(v);
        warm_restarts.visit(v);
        cold_restarts.visit(v);
        v.f64(warm_max_gap_s);
        health.visit(v);
        prefer_continuity.visit(v);
        max_evaluations.visit(v);
        // The protection switches are checksummed (an upset cannot silently turn them off) but never flipped.
        v.tag(
            u64::from(protection.checksums)
                | u64::from(protection.self_check) << 1
                | u64::from(protection.dual_execution) << 2,
        );
    }
}

impl Visit for OrbitSource {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        match self {
            OrbitSource::Kepler {
                orbit,
                time_since_node_at_zero_s,
            } => {
                v.tag(0);
                orbit.visit(v);
                v.f64(time_since_node_at_zero_s);
            }
            #[cfg(feature = "tle")]
            OrbitSource::Tle { orbit, epoch_at_zero } => {
                v.tag(1);
                orbit.visit(v);
                epoch_at_zero.visit(v);
            }
        }
    }
}

impl Visit for SunSource {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        match self {
            SunSource::Equinox {
                days_since_vernal_equinox_at_zero,
            } => {
                v.tag(0);
                v.f64(days_since_vernal_equinox_at_zero);
            }
            SunSource::Dated { epoch_at_zero } => {
                v.tag(1);
                epoch_at_zero.visit(v);
            }
        }
    }
}

impl Visit for EpochProvider {
    fn visit<V: Visitor>(&mut self, v: &mut V) {
        let EpochProvider {
            planet,
            orbit,
            sun,
            solar_constant_w_m2,
            flux_distance,
            albedo_model,
        } = self;
        v.tag(*planet as u64);
        orbit.visit(v);
        sun.visit(v);
        v.f64(solar_constant_w_m2);
        v.tag(match flux_distance {
            FluxDistance::Mean => 0,
            FluxDistance::Instantaneous => 1,
        });
        v.tag(match albedo_model {
            AlbedoModel::Dissertation => 0,
            AlbedoModel::Quadrature => 1,
        });
    }
}

/// An optional scalar of the estimator's type.
fn optional_real<T: RealField + Copy, V: Visitor>(x: &mut Option<T>, v: &mut V) {
    match x {
        None => v.tag(0),
        Some(x) => {
            v.tag(1);
            v.real(x);
        }
    }
}
