//! Helpers the tests of this crate family share (the `testing` feature, which `model` and
//! `control` enable for their tests only).
#![allow(clippy::panic)] // a misspelt name in the helper is the test's failure

use rand::Rng;

use crate::physics::ADAPTIVE_TIES;
use crate::vehicle::parameter_index;
use crate::VehicleParams;

/// REMUS 100 with every parameter scaled by a factor drawn in [0.7, 1.3], the structural zeros
/// (centre-of-gravity and buoyancy offsets, products of inertia) made non-zero, so that every
/// generated term is exercised, and law 4's tied added-mass partners ([`ADAPTIVE_TIES`])
/// equal; drawn again until the vehicle is valid ([`VehicleParams::validate`]).
pub fn random_vehicle(rng: &mut impl Rng) -> VehicleParams {
    let base = VehicleParams::remus100();
    loop {
        let mut a = base.to_array();
        for v in a.iter_mut() {
            *v *= rng.gen_range(0.7..1.3);
        }
        for (name, half_width) in [
            ("x_g", 0.02),
            ("y_g", 0.01),
            ("x_b", 0.02),
            ("z_b", 0.01),
            ("I_xy", 0.01),
            ("I_xz", 0.01),
            ("I_yz", 0.05),
        ] {
            a[index(name)] = rng.gen_range(-half_width..half_width);
        }
        for (lead, follow) in ADAPTIVE_TIES {
            a[index(follow)] = a[index(lead)];
        }
        let p = VehicleParams::from_array(&a);
        if p.validate().is_ok() {
            return p;
        }
    }
}

fn index(name: &str) -> usize {
    parameter_index(name).unwrap_or_else(|| panic!("no vehicle parameter `{name}`"))
}
