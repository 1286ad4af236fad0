//! `modelDescription.xml` of FMI 2.0 and FMI 3.0 Co-Simulation, written from the variable
//! table ([`super::variables`]).

use super::variables::{Causality, Variable, UNITS};
use super::{FmiVersion, Unit, MODEL_IDENTIFIER};
use std::fmt::Write;

/// The model description of `unit` for FMI `version`.
pub fn model_description(unit: &Unit, version: FmiVersion) -> String {
    let scenario = unit.scenario();
    let variables = unit.layout().variables();
    let mut x = String::new();
    let token = unit.token();
    let name = escape(&scenario.name);
    let description = escape(if scenario.description.is_empty() {
        "phrod scenario"
    } else {
        &scenario.description
    });
    let tool = concat!("phrod ", env!("CARGO_PKG_VERSION"));
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    match version {
        FmiVersion::Two => {
            let _ = writeln!(
                x,
                "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{name}\" guid=\"{token}\" description=\"{description}\" generationTool=\"{tool}\" variableNamingConvention=\"flat\" numberOfEventIndicators=\"0\">"
            );
            let _ = writeln!(
                x,
                "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" canHandleVariableCommunicationStepSize=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\"/>"
            );
        }
        FmiVersion::Three => {
            let _ = writeln!(
                x,
                "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{name}\" instantiationToken=\"{token}\" description=\"{description}\" generationTool=\"{tool}\" variableNamingConvention=\"flat\">"
            );
            let _ = writeln!(
                x,
                "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" canHandleVariableCommunicationStepSize=\"true\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" providesIntermediateUpdate=\"false\" hasEventMode=\"false\"/>"
            );
        }
    }
    x.push_str("  <UnitDefinitions>\n");
    for (unit_name, [kg, m, second, ampere]) in UNITS {
        let mut base = String::new();
        for (symbol, e) in [("kg", kg), ("m", m), ("s", second), ("A", ampere)] {
            if e != 0 {
                let _ = write!(base, " {symbol}=\"{e}\"");
            }
        }
        let _ = writeln!(
            x,
            "    <Unit name=\"{}\"><BaseUnit{base}/></Unit>",
            escape(unit_name)
        );
    }
    x.push_str("  </UnitDefinitions>\n");
    let _ = writeln!(
        x,
        "  <DefaultExperiment startTime=\"0\" stopTime=\"{}\" stepSize=\"{}\"/>",
        scenario.duration, scenario.dt
    );
    x.push_str("  <ModelVariables>\n");
    if version == FmiVersion::Three {
        x.push_str("    <Float64 name=\"time\" valueReference=\"0\" causality=\"independent\" variability=\"continuous\" unit=\"s\" description=\"simulated time\"/>\n");
    }
    for v in &variables {
        variable(&mut x, version, v, unit.start(v));
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let outputs: Vec<(usize, &Variable)> = variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .collect();
    match version {
        FmiVersion::Two => {
            x.push_str("    <Outputs>\n");
            for (i, _) in &outputs {
                let _ = writeln!(x, "      <Unknown index=\"{}\"/>", i + 1);
            }
            x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
            for (i, _) in &outputs {
                let _ = writeln!(x, "      <Unknown index=\"{}\"/>", i + 1);
            }
            x.push_str("    </InitialUnknowns>\n");
        }
        FmiVersion::Three => {
            for (_, v) in &outputs {
                let _ = writeln!(x, "    <Output valueReference=\"{}\"/>", v.reference);
            }
            for (_, v) in &outputs {
                let _ = writeln!(
                    x,
                    "    <InitialUnknown valueReference=\"{}\"/>",
                    v.reference
                );
            }
        }
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

fn unit_attr(v: &Variable) -> String {
    if v.unit.is_empty() {
        String::new()
    } else {
        format!(" unit=\"{}\"", escape(v.unit))
    }
}

/// One variable: `<ScalarVariable>…<Real/>` in FMI 2.0, `<Float64/>` in FMI 3.0; the same
/// attributes in both.
fn variable(x: &mut String, version: FmiVersion, v: &Variable, start: f64) {
    let (causality, variability, initial) = match v.causality {
        Causality::Parameter => ("parameter", "fixed", " initial=\"exact\""),
        Causality::Input => ("input", "continuous", ""),
        Causality::Output => ("output", "continuous", " initial=\"calculated\""),
    };
    let start = match v.causality {
        Causality::Output => String::new(),
        _ => format!(" start=\"{}\"", number(start)),
    };
    let attributes = format!(
        "name=\"{}\" valueReference=\"{}\" causality=\"{causality}\" variability=\"{variability}\"{initial} description=\"{}\"",
        v.name,
        v.reference,
        escape(v.description)
    );
    let value = format!("{}{start}", unit_attr(v));
    let _ = match version {
        FmiVersion::Two => writeln!(
            x,
            "    <ScalarVariable {attributes}><Real{value}/></ScalarVariable>"
        ),
        FmiVersion::Three => writeln!(x, "    <Float64 {attributes}{value}/>"),
    };
}

/// A number as XML wants it: the shortest text that reads back to the same f64.
fn number(v: f64) -> String {
    let mut b = ryu::Buffer::new();
    b.format(v).to_string()
}

/// Text safe inside an XML attribute.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' | '\r' | '\t' => out.push(' '),
            c if (c as u32) < 0x20 => {}
            c => out.push(c),
        }
    }
    out
}
