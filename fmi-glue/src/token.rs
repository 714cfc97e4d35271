//! The instantiation token (FMI 2 `guid`).
//!
//! **Choice.** The token must be baked into the shared library (it is compared in
//! `fmi2Instantiate`) *and* written into `modelDescription.xml`, so it has to be known when the
//! cdylib is compiled, before any XML or binary exists. It is therefore a content hash of what
//! defines the interface: [`ModelInfo`] (identifier, name, version, texts, flags, default
//! experiment, extra units — not `generation_tool`) and every field of every [`Variable`]. It is a
//! `const fn`, evaluated at compile time for [`crate::CoSimModel::INSTANTIATION_TOKEN`], and the XML
//! writer calls the same function, so unchanged content gives the same GUID and any change to the
//! table or the flags gives a new one. The binary's code is *not* hashed: a physics change that
//! keeps the interface keeps the GUID (bump `ModelInfo::version` to force a new one).
//!
//! Hash: 128-bit FNV-1a over a length-prefixed encoding, formatted as an RFC 9562 version-8
//! ("custom") UUID in braces, e.g. `{5f3a…-…}`.

use crate::model::ModelInfo;
use crate::variables::{Causality, Initial, Unit, VarKind, Variability, Variable};

const FNV_OFFSET: u128 = 0x6c62_272e_07bb_0142_62b8_2175_6295_c58d;
const FNV_PRIME: u128 = 0x0000_0000_0100_0000_0000_0000_0000_013b;

/// A GUID string `{xxxxxxxx-xxxx-8xxx-yxxx-xxxxxxxxxxxx}` (38 ASCII bytes).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Guid(pub [u8; 38]);

impl Guid {
    /// The GUID as text.
    pub fn as_str(&self) -> &str {
        // Only ASCII hex digits, dashes and braces are ever written.
        std::str::from_utf8(&self.0).unwrap_or("{invalid}")
    }
}

impl std::fmt::Debug for Guid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::fmt::Display for Guid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

const fn byte(h: u128, b: u8) -> u128 {
    (h ^ b as u128).wrapping_mul(FNV_PRIME)
}

const fn u64(mut h: u128, x: u64) -> u128 {
    let b = x.to_le_bytes();
    let mut i = 0;
    while i < 8 {
        h = byte(h, b[i]);
        i += 1;
    }
    h
}

const fn bytes(mut h: u128, s: &[u8]) -> u128 {
    h = u64(h, s.len() as u64);
    let mut i = 0;
    while i < s.len() {
        h = byte(h, s[i]);
        i += 1;
    }
    h
}

const fn str(h: u128, s: &str) -> u128 {
    bytes(h, s.as_bytes())
}

const fn f64(h: u128, x: f64) -> u128 {
    u64(h, x.to_bits())
}

const fn opt_f64(h: u128, x: Option<f64>) -> u128 {
    match x {
        None => byte(h, 0),
        Some(v) => f64(byte(h, 1), v),
    }
}

const fn opt_i32(h: u128, x: Option<i32>) -> u128 {
    match x {
        None => byte(h, 0),
        Some(v) => u64(byte(h, 1), v as u32 as u64),
    }
}

const fn opt_str(h: u128, x: Option<&str>) -> u128 {
    match x {
        None => byte(h, 0),
        Some(s) => str(byte(h, 1), s),
    }
}

const fn opt_vrs(mut h: u128, x: Option<&[u32]>) -> u128 {
    match x {
        None => byte(h, 0),
        Some(list) => {
            h = u64(byte(h, 1), list.len() as u64);
            let mut i = 0;
            while i < list.len() {
                h = u64(h, list[i] as u64);
                i += 1;
            }
            h
        }
    }
}

const fn causality(c: Causality) -> u8 {
    match c {
        Causality::Parameter => 1,
        Causality::CalculatedParameter => 2,
        Causality::Input => 3,
        Causality::Output => 4,
        Causality::Local => 5,
        Causality::Independent => 6,
    }
}

const fn variability(v: Variability) -> u8 {
    match v {
        Variability::Constant => 1,
        Variability::Fixed => 2,
        Variability::Tunable => 3,
        Variability::Discrete => 4,
        Variability::Continuous => 5,
    }
}

const fn initial(i: Option<Initial>) -> u8 {
    match i {
        None => 0,
        Some(Initial::Exact) => 1,
        Some(Initial::Approx) => 2,
        Some(Initial::Calculated) => 3,
    }
}

const fn variable(mut h: u128, v: &Variable) -> u128 {
    h = str(h, v.name);
    h = u64(h, v.value_reference as u64);
    h = byte(h, causality(v.causality));
    h = byte(h, variability(v.variability));
    h = byte(h, initial(v.initial));
    h = str(h, v.description);
    h = match v.kind {
        VarKind::Real {
            start,
            unit,
            min,
            max,
            nominal,
        } => {
            h = f64(byte(h, b'R'), start);
            h = opt_str(h, unit);
            h = opt_f64(h, min);
            h = opt_f64(h, max);
            opt_f64(h, nominal)
        }
        VarKind::Integer { start, min, max } => {
            h = u64(byte(h, b'I'), start as u32 as u64);
            h = opt_i32(h, min);
            opt_i32(h, max)
        }
        VarKind::Boolean { start } => byte(byte(h, b'B'), start as u8),
        VarKind::String { start } => str(byte(h, b'S'), start),
    };
    h = opt_vrs(h, v.depends_on);
    h = opt_vrs(h, v.initial_depends_on);
    match v.derivative {
        None => byte(h, 0),
        Some(s) => u64(byte(h, 1), s as u64),
    }
}

const fn unit(mut h: u128, u: &Unit) -> u128 {
    h = str(h, u.name);
    let b = &u.base;
    let exps = [b.kg, b.m, b.s, b.a, b.k, b.mol, b.cd, b.rad];
    let mut i = 0;
    while i < exps.len() {
        h = byte(h, exps[i] as u8);
        i += 1;
    }
    h = f64(h, b.factor);
    f64(h, b.offset)
}

/// The 128-bit content hash behind the token.
pub const fn content_hash(info: &ModelInfo, vars: &[Variable]) -> u128 {
    let mut h = str(FNV_OFFSET, "fmi-glue instantiation token v1");
    h = str(h, info.model_identifier);
    h = str(h, info.model_name);
    h = str(h, info.version);
    h = str(h, info.description);
    h = str(h, info.author);
    h = str(h, info.copyright);
    h = str(h, info.license);
    h = match info.default_experiment {
        None => byte(h, 0),
        Some(e) => {
            h = f64(byte(h, 1), e.start_time);
            h = f64(h, e.stop_time);
            h = f64(h, e.step_size);
            opt_f64(h, e.tolerance)
        }
    };
    let c = &info.capabilities;
    let flags = [
        c.can_handle_variable_communication_step_size,
        c.can_get_and_set_fmu_state,
        c.can_serialize_fmu_state,
        c.provides_directional_derivative,
        c.can_be_instantiated_only_once_per_process,
        info.model_exchange,
    ];
    let mut i = 0;
    while i < flags.len() {
        h = byte(h, flags[i] as u8);
        i += 1;
    }
    h = u64(h, info.extra_units.len() as u64);
    i = 0;
    while i < info.extra_units.len() {
        h = unit(h, &info.extra_units[i]);
        i += 1;
    }
    h = u64(h, vars.len() as u64);
    i = 0;
    while i < vars.len() {
        h = variable(h, &vars[i]);
        i += 1;
    }
    h
}

/// Format 128 bits as a braced version-8 UUID.
pub const fn guid_from_hash(hash: u128) -> Guid {
    let mut b = hash.to_be_bytes();
    b[6] = (b[6] & 0x0f) | 0x80; // version 8 (custom)
    b[8] = (b[8] & 0x3f) | 0x80; // RFC 9562 variant
    const HEX: &[u8; 16] = b"0123456789abcdef";
    let mut out = [0u8; 38];
    out[0] = b'{';
    let mut o = 1;
    let mut i = 0;
    while i < 16 {
        if i == 4 || i == 6 || i == 8 || i == 10 {
            out[o] = b'-';
            o += 1;
        }
        out[o] = HEX[(b[i] >> 4) as usize];
        out[o + 1] = HEX[(b[i] & 0x0f) as usize];
        o += 2;
        i += 1;
    }
    out[37] = b'}';
    Guid(out)
}

/// The instantiation token for a model: [`guid_from_hash`] of [`content_hash`].
pub const fn instantiation_token(info: &ModelInfo, vars: &[Variable]) -> Guid {
    guid_from_hash(content_hash(info, vars))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guid_format() {
        let g = guid_from_hash(0);
        assert_eq!(g.as_str(), "{00000000-0000-8000-8000-000000000000}");
        let g = guid_from_hash(u128::MAX);
        assert_eq!(g.as_str(), "{ffffffff-ffff-8fff-bfff-ffffffffffff}");
    }

    #[test]
    fn fnv_reference_value() {
        // FNV-1a 128 of the empty input is the offset basis; of "a" a known value.
        assert_eq!(
            byte(FNV_OFFSET, b'a'),
            0xd228_cb69_6f1a_8caf_7891_2b70_4e4a_8964
        );
    }

    #[test]
    fn token_changes_with_content() {
        const A: &[Variable] = &[Variable::real_input("u", 0, 0.0)];
        const B: &[Variable] = &[Variable::real_input("u", 0, 1.0)];
        let info = ModelInfo::new("m", "", "1");
        assert_eq!(instantiation_token(&info, A), instantiation_token(&info, A));
        assert_ne!(instantiation_token(&info, A), instantiation_token(&info, B));
        let info2 = ModelInfo::new("m", "", "2");
        assert_ne!(
            instantiation_token(&info, A),
            instantiation_token(&info2, A)
        );
    }
}
