// The one table of vehicle parameters: field name, SI unit, description.
//
// This file is included by `model/build.rs` (to name the generator's parameter symbols) and by the
// library (to define `VehicleParams`), so the order here is the order of the parameter vector
// `VehicleParams::to_array()` that every generated function takes. Append only at the end of a group
// you own; never reorder without regenerating (the build does that for you).
//
// Coefficient names follow the SNAME/Prestero notation: `Y_vv` is Y_{v|v|}, `Z_uuds` is Z_{uu δs},
// `K_pdot` is K_{ṗ}. Lift coefficients `Y_uv … N_ur` are Prestero's *combined* values (body lift,
// fin lift and the added-mass/Munk part together); the model subtracts the part that `C_A` already
// produces, so that the total force equals his combined coefficient.
macro_rules! vehicle_parameter_table {
    ($callback:ident) => {
        $callback! {
            mass, "kg", "rigid-body mass m (W = m g)";
            gravity, "m/s2", "gravitational acceleration g";
            buoyancy, "N", "buoyancy force B = rho g V";
            x_g, "m", "centre of gravity, body x (from the body origin at the centre of buoyancy)";
            y_g, "m", "centre of gravity, body y";
            z_g, "m", "centre of gravity, body z (positive down: below the centre of buoyancy)";
            x_b, "m", "centre of buoyancy, body x (0 when the origin is at the centre of buoyancy)";
            y_b, "m", "centre of buoyancy, body y";
            z_b, "m", "centre of buoyancy, body z";
            I_xx, "kg.m2", "moment of inertia about body x, about the body origin";
            I_yy, "kg.m2", "moment of inertia about body y, about the body origin";
            I_zz, "kg.m2", "moment of inertia about body z, about the body origin";
            I_xy, "kg.m2", "product of inertia xy (I_o(0,1) = -I_xy)";
            I_xz, "kg.m2", "product of inertia xz (I_o(0,2) = -I_xz)";
            I_yz, "kg.m2", "product of inertia yz (I_o(1,2) = -I_yz)";
            X_udot, "kg", "added mass X_u' (surge)";
            Y_vdot, "kg", "added mass Y_v' (sway)";
            Y_rdot, "kg.m", "added mass Y_r' (sway from yaw acceleration; must equal N_vdot)";
            Z_wdot, "kg", "added mass Z_w' (heave)";
            Z_qdot, "kg.m", "added mass Z_q' (heave from pitch acceleration; must equal M_wdot)";
            K_pdot, "kg.m2", "added inertia K_p' (roll)";
            M_wdot, "kg.m", "added mass M_w' (pitch from heave acceleration)";
            M_qdot, "kg.m2", "added inertia M_q' (pitch)";
            N_vdot, "kg.m", "added mass N_v' (yaw from sway acceleration)";
            N_rdot, "kg.m2", "added inertia N_r' (yaw)";
            X_uu, "kg/m", "axial quadratic drag X_u|u|";
            Y_vv, "kg/m", "crossflow drag Y_v|v|";
            Y_rr, "kg.m", "crossflow drag Y_r|r|";
            Z_ww, "kg/m", "crossflow drag Z_w|w|";
            Z_qq, "kg.m", "crossflow drag Z_q|q|";
            K_pp, "kg.m2", "rolling drag K_p|p|";
            M_ww, "kg", "crossflow drag moment M_w|w|";
            M_qq, "kg.m2", "crossflow drag moment M_q|q|";
            N_vv, "kg", "crossflow drag moment N_v|v|";
            N_rr, "kg.m2", "crossflow drag moment N_r|r|";
            Y_uv, "kg/m", "combined body and fin lift Y_uv";
            Y_ur, "kg", "combined added mass and fin lift Y_ur";
            Z_uw, "kg/m", "combined body and fin lift Z_uw";
            Z_uq, "kg", "combined added mass and fin lift Z_uq";
            M_uw, "kg", "combined body lift, fin lift and Munk moment M_uw";
            M_uq, "kg.m", "combined added mass and fin lift moment M_uq";
            N_uv, "kg", "combined body lift, fin lift and Munk moment N_uv";
            N_ur, "kg.m", "combined added mass and fin lift moment N_ur";
            Y_uudr, "kg/m", "rudder lift Y_uuδr: Y = Y_uudr u^2 δr (per rad)";
            Z_uuds, "kg/m", "stern-plane lift Z_uuδs: Z = Z_uuds u^2 δs (per rad)";
            M_uuds, "kg", "stern-plane moment M_uuδs: M = M_uuds u^2 δs (per rad)";
            N_uudr, "kg", "rudder moment N_uuδr: N = N_uudr u^2 δr (per rad)";
            X_prop, "N", "reference propeller thrust at which K_prop was measured";
            K_prop, "N.m", "propeller roll torque at X_prop thrust (scales with thrust)";
        }
    };
}
