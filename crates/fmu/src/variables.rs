//! The FMU's variables: one table, read by `modelDescription.xml` and by the instance.
//!
//! Value references: the run's outputs and the seed below 1000; DER number `u` (0-based, in
//! the scenario's order) has `1000·(u+1) + k` for its six variables, `k` as in [`DerVar`].

use sdmg_sim::scenario::Scenario;

/// The FMI type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    Real,
    Integer,
    Boolean,
}

/// What `modelDescription.xml` says of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Spec {
    /// The run's variable's name, or a DER's quantity (`der<id>.<quantity>`).
    pub quantity: &'static str,
    pub causality: Causality,
    pub ty: Type,
    pub unit: Option<&'static str>,
    pub description: &'static str,
}

/// Declares a block of variables once, a row each (`Variant = value reference: quantity,
/// causality type, unit, description`): the enum, its discriminants the value references (or
/// offsets in a DER's block), the array of every variant in order, and each one's [`Spec`].
macro_rules! variables {
    ($(
        $(#[doc = $doc:literal])*
        pub enum $name:ident in $all:ident {
            $($var:ident = $vr:literal: $quantity:literal, $causality:ident $ty:ident,
              $unit:expr, $description:literal;)*
        }
    )*) => {$(
        $(#[doc = $doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum $name {
            $(#[doc = $description] $var = $vr,)*
        }

        const $all: &[$name] = &[$($name::$var),*];

        impl $name {
            /// What `modelDescription.xml` says of it.
            pub const fn spec(self) -> Spec {
                match self {
                    $($name::$var => Spec {
                        quantity: $quantity,
                        causality: Causality::$causality,
                        ty: Type::$ty,
                        unit: $unit,
                        description: $description,
                    },)*
                }
            }
        }
    )*};
}

variables! {
    /// One DER's variables, by their offset in its block of value references.
    pub enum DerVar in DER_VARS {
        V = 0: "v", Input Real, Some("V"), "measured output voltage";
        I = 1: "i", Input Real, Some("A"), "measured output current, positive when injecting";
        ICmd = 2: "i_cmd", Output Real, Some("A"), "current command, held until the next step";
        VStar = 3: "v_star", Output Real, Some("V"),
            "droop reference v*_u of a voltage source (the measured voltage otherwise)";
        Mode = 4: "mode", Output Integer, None, "0 off, 1 current source, 2 voltage source";
        Capacity = 5: "capacity", Output Real, Some("W"),
            "capacity P_u,M in the running tertiary period";
    }

    /// The run's variables.
    pub enum RunVar in RUN_VARS {
        Period = 1: "period", Output Integer, None, "the running tertiary period, from 1";
        Agreed = 2: "agreed", Output Boolean, None,
            "the views of the last power-talk channel agreed";
        JSc = 3: "j_sc", Output Real, Some("A"),
            "J^sc at the end of the last closed tertiary period";
        JCq = 4: "j_cq", Output Real, None, "J^cq of the running period's voltage-source set";
        VscCount = 5: "vsc_count", Output Integer, None, "DERs in voltage-source mode now";
        Takeovers = 6: "takeovers", Output Integer, None,
            "watchdog takeovers in the running period";
        Decisions = 7: "decisions", Output Integer, None, "power-talk channels decided so far";
        Seed = 10: "seed", Parameter Integer, None,
            "the seed of every random stream (capacities, losses, noise)";
    }
}

/// A variable of the FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Var {
    Run(RunVar),
    /// DER number `u` (0-based).
    Der(usize, DerVar),
}

/// How a variable is exchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Input,
    Output,
    Parameter,
}

impl Var {
    pub fn value_reference(self) -> u32 {
        match self {
            Var::Run(r) => r as u32,
            Var::Der(u, k) => 1000 * (u as u32 + 1) + k as u32,
        }
    }

    /// The variable of value reference `vr` in an FMU of `ders` DERs.
    pub fn from_value_reference(vr: u32, ders: usize) -> Option<Var> {
        if vr < 1000 {
            return RUN_VARS
                .iter()
                .find(|r| **r as u32 == vr)
                .map(|&r| Var::Run(r));
        }
        let u = (vr / 1000 - 1) as usize;
        let k = DER_VARS.get((vr % 1000) as usize)?;
        (u < ders).then_some(Var::Der(u, *k))
    }

    /// What `modelDescription.xml` says of it.
    pub const fn spec(self) -> Spec {
        match self {
            Var::Run(r) => r.spec(),
            Var::Der(_, k) => k.spec(),
        }
    }

    /// The name in `modelDescription.xml`: `der<id>.<quantity>` or the run's.
    pub fn name(self, scenario: &Scenario) -> String {
        match self {
            Var::Run(r) => r.spec().quantity.to_string(),
            Var::Der(u, k) => format!("der{}.{}", scenario.ders[u].id, k.spec().quantity),
        }
    }
}

/// Every variable, in the order of `modelDescription.xml`: the seed (when the scenario's
/// fits an `fmi2Integer`), the run's outputs, then each DER's six.
pub fn all(scenario: &Scenario) -> Vec<Var> {
    let mut vars = Vec::with_capacity(RUN_VARS.len() + 6 * scenario.ders.len());
    if i32::try_from(scenario.seed).is_ok() {
        vars.push(Var::Run(RunVar::Seed));
    }
    vars.extend(
        RUN_VARS
            .iter()
            .filter(|&&r| r != RunVar::Seed)
            .map(|&r| Var::Run(r)),
    );
    for u in 0..scenario.ders.len() {
        vars.extend(DER_VARS.iter().map(|&k| Var::Der(u, k)));
    }
    vars
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_references_round_trip_and_are_unique() {
        let s = Scenario::case_study();
        let vars = all(&s);
        assert_eq!(vars.len(), 8 + 6 * 9);
        assert_eq!(vars[0], Var::Run(RunVar::Seed));
        let mut refs: Vec<u32> = vars.iter().map(|v| v.value_reference()).collect();
        for (v, &r) in vars.iter().zip(&refs) {
            assert_eq!(Var::from_value_reference(r, 9), Some(*v));
        }
        refs.sort_unstable();
        refs.dedup();
        assert_eq!(refs.len(), vars.len());
        assert_eq!(Var::Der(8, DerVar::Capacity).value_reference(), 9005);
        assert_eq!(Var::Der(8, DerVar::Capacity).name(&s), "der9.capacity");
        for vr in [0, 8, 999, 1006, 10_000, 10_001, u32::MAX] {
            assert_eq!(Var::from_value_reference(vr, 9), None, "{vr}");
        }
    }
}
