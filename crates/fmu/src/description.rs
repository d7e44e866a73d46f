//! `modelDescription.xml` of the FMU of one scenario.

use std::fmt::Write;

use sdmg_sim::CyberLayer;
use sdmg_sim::scenario::Scenario;

use crate::variables::{self, Causality, DerVar, Type, Var};
use crate::{FMI_VERSION, MODEL_IDENTIFIER};

/// The FMU's GUID: the crate version and a hash of the scenario's text, so an FMU and its
/// resources belong together (the library checks it at `fmi2Instantiate`). FNV-1a: an
/// identity check, not a security one.
pub fn guid(scenario_text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in scenario_text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("sdmg-{}-{h:016x}", env!("CARGO_PKG_VERSION"))
}

/// `modelDescription.xml` for `scenario` (parsed from `scenario_text`); the inputs' start
/// values are the droop-only DC operating point that `layer` starts from.
pub fn model_description(scenario_text: &str, scenario: &Scenario, layer: &CyberLayer) -> String {
    let mut x = String::new();
    let name = escape(&scenario.name);
    let h = scenario.control.primary_period;
    // `write!` into a String cannot fail.
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="{FMI_VERSION}" modelName="sdmg cyber layer: {name}" guid="{guid}" description="The cyber layer of sdmg for scenario {name}: every DER's controller (droop + PI, secondary control by broadcast gossip, power talk, DVSSS), the wireless network with its jammers and losses, and the tertiary level. The plant (converters, lines, loads) is the importer's." generationTool="sdmg {version}" variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        guid = guid(scenario_text),
        version = env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="false" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#
    );
    x.push_str(
        r#"  <UnitDefinitions>
    <Unit name="V"><BaseUnit kg="1" m="2" s="-3" A="-1"/></Unit>
    <Unit name="A"><BaseUnit A="1"/></Unit>
    <Unit name="W"><BaseUnit kg="1" m="2" s="-3"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Calls refused and bad inputs"/>
    <Category name="logEvents" description="Tertiary periods, decisions, takeovers"/>
  </LogCategories>
"#,
    );
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{:?}" stepSize="{h:?}"/>"#,
        scenario.run.duration
    );
    x.push_str("  <ModelVariables>\n");
    let vars = variables::all(scenario);
    for (k, var) in vars.iter().enumerate() {
        let _ = write!(
            x,
            r#"    <!-- {index} --><ScalarVariable name="{name}" valueReference="{vr}" description="{desc}" causality="{causality}" variability="{variability}"{initial}>"#,
            index = k + 1,
            name = escape(&var.name(scenario)),
            vr = var.value_reference(),
            desc = escape(var.spec().description),
            causality = match var.spec().causality {
                Causality::Input => "input",
                Causality::Output => "output",
                Causality::Parameter => "parameter",
            },
            variability = match (var.spec().causality, var.spec().ty) {
                (Causality::Parameter, _) => "fixed",
                (Causality::Input, Type::Real) => "continuous",
                _ => "discrete",
            },
            initial = match var.spec().causality {
                Causality::Output => r#" initial="calculated""#,
                _ => "",
            },
        );
        let start = match (var, var.spec().causality) {
            (Var::Der(u, DerVar::V), _) => Some(format!("{:?}", layer.start_voltage()[*u])),
            (Var::Der(u, DerVar::I), _) => Some(format!("{:?}", layer.start_current()[*u])),
            (_, Causality::Parameter) => Some(scenario.seed.to_string()),
            _ => None,
        };
        let tag = match var.spec().ty {
            Type::Real => "Real",
            Type::Integer => "Integer",
            Type::Boolean => "Boolean",
        };
        let _ = write!(x, "<{tag}");
        if let Some(start) = start {
            let _ = write!(x, r#" start="{start}""#);
        }
        if let Some(unit) = var.spec().unit {
            let _ = write!(x, r#" unit="{unit}""#);
        }
        x.push_str("/></ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    let outputs: Vec<usize> = (0..vars.len())
        .filter(|&k| vars[k].spec().causality == Causality::Output)
        .collect();
    // No direct feedthrough: outputs change only in fmi2DoStep.
    for k in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{}" dependencies=""/>"#, k + 1);
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for k in &outputs {
        let _ = writeln!(x, r#"      <Unknown index="{}"/>"#, k + 1);
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// `s` as XML attribute text.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "&#{};", c as u32);
            }
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_guid_follows_the_scenario_text() {
        assert_eq!(guid("a"), guid("a"));
        assert_ne!(guid("a"), guid("b"));
        assert!(guid("a").starts_with("sdmg-"));
    }

    #[test]
    fn names_are_escaped() {
        assert_eq!(escape(r#"a<b & "c"'"#), "a&lt;b &amp; &quot;c&quot;&apos;");
        assert_eq!(escape("x\ny"), "x&#10;y");
    }
}
