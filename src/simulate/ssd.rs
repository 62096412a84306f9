//! An SSP's `SystemStructure.ssd` (and its `.ssv` parameter sets) as `levelsim simulate` runs
//! it: one flat system of FMU components, their connectors, the connections between them, the
//! parameter bindings (inline `ssv:ParameterSet`s and `.ssv` files in the package) and the
//! DefaultExperiment. SSP 1.0 and 2.0 are read alike: elements are matched by their local
//! names, whatever the namespace prefix. What the master cannot honour is refused by name
//! (nested systems, signal dictionaries, transformations on connections, parameter mappings,
//! ...), never skipped.

use crate::Error;

/// The deepest nesting of elements an SSD or SSV may have: SSP's own schema nests about ten
/// deep (a system's elements' connectors' types); a file nested 10^6 deep overflowed the stack.
pub const MAX_XML_DEPTH: usize = 64;
/// The most elements an SSD or SSV may hold (its 64 MB bound allows some 10^6).
pub const MAX_XML_ELEMENTS: usize = 1_000_000;
/// The most components a system may have: each is an FMU instance unpacked and loaded.
pub const MAX_COMPONENTS: usize = 1_000;
/// The most connections a system may have.
pub const MAX_CONNECTIONS: usize = 100_000;

/// An XML element: local name, attributes (local names), children.
#[derive(Debug, Clone, Default)]
struct Node {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Node>,
}

impl Node {
    fn attr(&self, k: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.as_str())
    }
    fn child(&self, k: &str) -> Option<&Node> {
        self.children.iter().find(|c| c.name == k)
    }
    fn all<'a>(&'a self, k: &'a str) -> impl Iterator<Item = &'a Node> + 'a {
        self.children.iter().filter(move |c| c.name == k)
    }
}

/// Parse `xml` into its root element (`what` names the file in errors).
fn parse(xml: &str, what: &str) -> Result<Node, Error> {
    use quick_xml::events::{BytesStart, Event};
    let bad =
        |e: &dyn std::fmt::Display| Error::Invalid(format!("{what}: not well-formed XML: {e}"));
    let node = |e: &BytesStart| -> Result<Node, Error> {
        let mut attrs = Vec::new();
        for a in e.attributes() {
            let a = a.map_err(|e| bad(&e))?;
            let k = a.key.local_name().as_ref().to_string();
            let v = a
                .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                .map_err(|e| bad(&e))?
                .into_owned();
            attrs.push((k, v));
        }
        Ok(Node {
            name: e.local_name().as_ref().to_string(),
            attrs,
            children: Vec::new(),
        })
    };
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut stack: Vec<Node> = Vec::new();
    let mut elements = 0usize;
    loop {
        let ev = reader.read_event().map_err(|e| bad(&e))?;
        if matches!(ev, Event::Start(_) | Event::Empty(_)) {
            elements += 1;
            if elements > MAX_XML_ELEMENTS {
                return Err(Error::Invalid(format!(
                    "{what}: more than {MAX_XML_ELEMENTS} elements; at most {MAX_XML_ELEMENTS}"
                )));
            }
        }
        match ev {
            Event::Start(e) => {
                if stack.len() >= MAX_XML_DEPTH {
                    return Err(Error::Invalid(format!(
                        "{what}: elements nested more than {MAX_XML_DEPTH} deep (at `{}`, byte {}); at most {MAX_XML_DEPTH}",
                        e.local_name().as_ref(),
                        reader.buffer_position()
                    )));
                }
                stack.push(node(&e)?)
            }
            Event::Empty(e) => {
                let n = node(&e)?;
                match stack.last_mut() {
                    Some(p) => p.children.push(n),
                    None => return Ok(n),
                }
            }
            Event::End(_) => {
                let n = stack.pop().ok_or_else(|| bad(&"unbalanced end tag"))?;
                match stack.last_mut() {
                    Some(p) => p.children.push(n),
                    None => return Ok(n),
                }
            }
            Event::Eof => return Err(bad(&"no root element")),
            _ => {}
        }
    }
}

/// The type of a connector or parameter, as the SSD names it (`ssc:Real`, SSP 2's
/// `ssc:Float64`, ...); `None` if the connector gives none.
pub type TypeName = Option<String>;

/// A connector of a component.
#[derive(Debug, Clone, PartialEq)]
pub struct Connector {
    /// Its name (the FMU variable's name).
    pub name: String,
    /// `input`, `output`, `parameter`, `calculatedParameter`, `inout` (SSP 2), ...
    pub kind: String,
    /// Its declared type.
    pub ty: TypeName,
    /// The unit of an `ssc:Real`/`ssc:Float64` type, if given.
    pub unit: Option<String>,
}

/// A parameter value from a binding: the variable's name, the SSV type element and its text.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// The variable's name in the component.
    pub name: String,
    /// `Real`, `Integer`, `Boolean`, `String`, `Float64`, `Int32`, ...
    pub ty: String,
    /// The `value` attribute as written.
    pub value: String,
    /// Where it was bound (for errors): the SSD or the `.ssv` file.
    pub origin: String,
}

/// A component: an FMU in the package.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// Its name in the system.
    pub name: String,
    /// The FMU's path inside the package (`source`).
    pub source: String,
    /// Its connectors, in the SSD's order.
    pub connectors: Vec<Connector>,
    /// Its parameters, in binding order (a later one for the same name wins).
    pub parameters: Vec<Parameter>,
}

/// One connection: `(component, connector)` to `(component, connector)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    /// Start (the source).
    pub from: (String, String),
    /// End (the destination).
    pub to: (String, String),
}

/// The system of an SSD.
#[derive(Debug, Clone, PartialEq)]
pub struct Ssd {
    /// The system's name.
    pub name: String,
    /// The components, in the SSD's order (Gauss-Seidel steps them in this order).
    pub components: Vec<Component>,
    /// The connections.
    pub connections: Vec<Connection>,
    /// The system's own output connectors and the (component, connector) each is fed by.
    pub outputs: Vec<(String, (String, String))>,
    /// DefaultExperiment `startTime`, `stopTime` \[s\].
    pub start: Option<f64>,
    /// See `start`.
    pub stop: Option<f64>,
    /// The communication step \[s\] of an OSP annotation in the DefaultExperiment
    /// (`osp:FixedStepAlgorithm baseStepSize`, as libcosim reads it), if any.
    pub step: Option<f64>,
}

/// Connector and parameter type elements the SSD may give (SSP 1.0 and 2.0).
const TYPES: [&str; 17] = [
    "Real",
    "Integer",
    "Boolean",
    "String",
    "Enumeration",
    "Binary",
    "Float64",
    "Float32",
    "Int8",
    "UInt8",
    "Int16",
    "UInt16",
    "Int32",
    "UInt32",
    "Int64",
    "UInt64",
    "Clock",
];

fn type_of(n: &Node) -> Option<&Node> {
    n.children.iter().find(|c| TYPES.contains(&c.name.as_str()))
}

fn time(n: &Node, k: &str) -> Result<Option<f64>, Error> {
    n.attr(k)
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    Error::Invalid(format!(
                        "SystemStructure.ssd: {k}=\"{v}\" is not a finite number of seconds"
                    ))
                })
        })
        .transpose()
}

fn refuse(what: String) -> Error {
    Error::Invalid(format!(
        "SystemStructure.ssd: {what} is not supported by `levelsim simulate`"
    ))
}

/// The parameters of an `ssv:ParameterSet` element.
fn parameter_set(set: &Node, origin: &str) -> Result<Vec<Parameter>, Error> {
    let mut out = Vec::new();
    for p in set
        .child("Parameters")
        .into_iter()
        .flat_map(|p| p.all("Parameter"))
    {
        let name = p.attr("name").unwrap_or_default().to_string();
        let t = type_of(p).ok_or_else(|| {
            Error::Invalid(format!("{origin}: parameter `{name}` has no type element"))
        })?;
        if matches!(t.name.as_str(), "Enumeration" | "Binary" | "Clock") {
            return Err(refuse(format!(
                "{origin}: parameter `{name}`: an ssv:{} value",
                t.name
            )));
        }
        let value = t.attr("value").ok_or_else(|| {
            Error::Invalid(format!(
                "{origin}: parameter `{name}`: ssv:{} has no value",
                t.name
            ))
        })?;
        out.push(Parameter {
            name,
            ty: t.name.clone(),
            value: value.to_string(),
            origin: origin.to_string(),
        });
    }
    Ok(out)
}

/// The parameters of the `ssd:ParameterBindings` of `element` (`who` names it); `.ssv` files
/// are read with `read(path)`.
fn bindings(
    element: &Node,
    who: &str,
    read: &mut dyn FnMut(&str) -> Result<String, Error>,
) -> Result<Vec<Parameter>, Error> {
    let mut out = Vec::new();
    for b in element
        .child("ParameterBindings")
        .into_iter()
        .flat_map(|b| b.all("ParameterBinding"))
    {
        if b.child("ParameterMapping").is_some() {
            return Err(refuse(format!("{who}: a ParameterMapping")));
        }
        if let Some(p) = b.attr("prefix").filter(|p| !p.is_empty()) {
            return Err(refuse(format!(
                "{who}: a ParameterBinding prefix (\"{p}\")"
            )));
        }
        if let Some(t) = b
            .attr("type")
            .filter(|t| *t != "application/x-ssp-parameter-set")
        {
            return Err(refuse(format!("{who}: a ParameterBinding of type \"{t}\"")));
        }
        if let Some(s) = b.attr("source") {
            if b.attr("sourceBase") == Some("component") {
                return Err(refuse(format!(
                    "{who}: a ParameterBinding with sourceBase=\"component\" ({s})"
                )));
            }
            let text = read(s)?;
            let root = parse(&text, s)?;
            if root.name != "ParameterSet" {
                return Err(Error::Invalid(format!(
                    "{s}: the root element is `{}`, not ssv:ParameterSet",
                    root.name
                )));
            }
            out.extend(parameter_set(&root, s)?);
        }
        for v in b.all("ParameterValues") {
            for set in v.all("ParameterSet") {
                out.extend(parameter_set(set, &format!("SystemStructure.ssd ({who})"))?);
            }
        }
    }
    Ok(out)
}

fn connectors(element: &Node, who: &str) -> Result<Vec<Connector>, Error> {
    let mut out = Vec::new();
    for c in element
        .child("Connectors")
        .into_iter()
        .flat_map(|c| c.all("Connector"))
    {
        let name = c.attr("name").unwrap_or_default().to_string();
        let t = type_of(c);
        if let Some(t) = t.filter(|t| matches!(t.name.as_str(), "Binary" | "Clock")) {
            return Err(refuse(format!(
                "{who}: connector `{name}` of type {}",
                t.name
            )));
        }
        out.push(Connector {
            kind: c.attr("kind").unwrap_or("output").to_string(),
            ty: t.map(|t| t.name.clone()),
            unit: t.and_then(|t| t.attr("unit")).map(str::to_string),
            name,
        });
    }
    Ok(out)
}

impl Ssd {
    /// Read the SSD text; `read(path)` gives the text of a file in the package (`.ssv`).
    pub fn parse(
        xml: &str,
        read: &mut dyn FnMut(&str) -> Result<String, Error>,
    ) -> Result<Ssd, Error> {
        let root = parse(xml, "SystemStructure.ssd")?;
        if root.name != "SystemStructureDescription" {
            return Err(Error::Invalid(format!(
                "SystemStructure.ssd: the root element is `{}`, not ssd:SystemStructureDescription",
                root.name
            )));
        }
        let sys = root.child("System").ok_or_else(|| {
            Error::Invalid("SystemStructure.ssd: no ssd:System element".to_string())
        })?;
        let sys_name = sys.attr("name").unwrap_or_default().to_string();
        // bounded before anything is built: each component is an FMU unpacked and loaded
        let count = |list: &str, item: &str| {
            sys.child(list)
                .map_or(0, |l| l.children.iter().filter(|c| c.name == item).count())
        };
        let (nc, nk) = (
            count("Elements", "Component"),
            count("Connections", "Connection"),
        );
        if nc > MAX_COMPONENTS {
            return Err(Error::Invalid(format!(
                "SystemStructure.ssd: the system `{sys_name}` has {nc} components; at most {MAX_COMPONENTS}"
            )));
        }
        if nk > MAX_CONNECTIONS {
            return Err(Error::Invalid(format!(
                "SystemStructure.ssd: the system `{sys_name}` has {nk} connections; at most {MAX_CONNECTIONS}"
            )));
        }
        let ex = root.child("DefaultExperiment");
        let start = ex.map(|e| time(e, "startTime")).transpose()?.flatten();
        let stop = ex.map(|e| time(e, "stopTime")).transpose()?.flatten();
        let step = match ex.and_then(|e| find(e, "FixedStepAlgorithm")) {
            Some(a) => time(a, "baseStepSize")?.filter(|h| *h > 0.0),
            None => None,
        };
        if sys.child("SignalDictionaries").is_some() {
            return Err(refuse(format!("system `{sys_name}`: SignalDictionaries")));
        }
        let mut components = Vec::new();
        for e in sys
            .child("Elements")
            .into_iter()
            .flat_map(|e| e.children.iter())
        {
            let name = e.attr("name").unwrap_or_default().to_string();
            match e.name.as_str() {
                "Component" => {}
                "System" => {
                    return Err(refuse(format!(
                        "the nested ssd:System `{name}` (only one flat system of FMU components is)"
                    )));
                }
                other => return Err(refuse(format!("the element ssd:{other} `{name}`"))),
            }
            let who = format!("component `{name}`");
            if let Some(t) = e
                .attr("type")
                .filter(|t| *t != "application/x-fmu-sharedlibrary")
            {
                return Err(refuse(format!("{who} of type \"{t}\" (only FMUs are)")));
            }
            if let Some(i) = e.attr("implementation").filter(|i| *i == "ModelExchange") {
                return Err(refuse(format!(
                    "{who} with implementation=\"{i}\" (Co-Simulation is)"
                )));
            }
            let source = e.attr("source").ok_or_else(|| {
                Error::Invalid(format!("SystemStructure.ssd: {who} has no source"))
            })?;
            components.push(Component {
                connectors: connectors(e, &who)?,
                parameters: bindings(e, &who, read)?,
                source: source.to_string(),
                name,
            });
        }
        // the system's own parameter bindings name `component.variable`
        for p in bindings(sys, &format!("system `{sys_name}`"), read)? {
            let c = components
                .iter_mut()
                .filter(|c| p.name.starts_with(&format!("{}.", c.name)))
                .max_by_key(|c| c.name.len())
                .ok_or_else(|| {
                    Error::Invalid(format!(
                        "{}: parameter `{}` names no component (`COMPONENT.VARIABLE`)",
                        p.origin, p.name
                    ))
                })?;
            let name = p.name[c.name.len() + 1..].to_string();
            c.parameters.push(Parameter { name, ..p });
        }
        let sys_connectors = connectors(sys, &format!("system `{sys_name}`"))?;
        let mut connections = Vec::new();
        let mut outputs = Vec::new();
        for c in sys
            .child("Connections")
            .into_iter()
            .flat_map(|c| c.all("Connection"))
        {
            let end = |k: &str| c.attr(k).unwrap_or_default().to_string();
            let (se, sc, ee, ec) = (
                c.attr("startElement"),
                end("startConnector"),
                c.attr("endElement"),
                end("endConnector"),
            );
            let text = format!(
                "{}.{sc} -> {}.{ec}",
                se.unwrap_or(&sys_name),
                ee.unwrap_or(&sys_name)
            );
            if let Some(t) = c
                .children
                .iter()
                .find(|t| t.name.ends_with("Transformation"))
            {
                return Err(refuse(format!("the {} on connection {text}", t.name)));
            }
            if c.attr("suppressUnitConversion") == Some("true") {
                // nothing to suppress: units are never converted (mismatches are refused)
            }
            match (se, ee) {
                (Some(se), Some(ee)) => connections.push(Connection {
                    from: (se.to_string(), sc),
                    to: (ee.to_string(), ec),
                }),
                (Some(se), None) => {
                    let k = sys_connectors.iter().find(|k| k.name == ec);
                    if k.is_none_or(|k| k.kind != "output") {
                        return Err(Error::Invalid(format!(
                            "SystemStructure.ssd: connection {text}: the system has no output connector `{ec}`"
                        )));
                    }
                    outputs.push((ec, (se.to_string(), sc)));
                }
                (None, _) => {
                    return Err(refuse(format!(
                        "connection {text} from the system's own input `{sc}` (nothing would drive it)"
                    )));
                }
            }
        }
        Ok(Ssd {
            name: sys_name,
            components,
            connections,
            outputs,
            start,
            stop,
            step,
        })
    }
}

/// The first element called `name` under `n`, depth first.
fn find<'a>(n: &'a Node, name: &str) -> Option<&'a Node> {
    n.children.iter().find_map(|c| {
        if c.name == name {
            Some(c)
        } else {
            find(c, name)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn none(p: &str) -> Result<String, Error> {
        Err(Error::Invalid(format!("no {p}")))
    }

    const SSD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="s">
  <ssd:System name="sys">
    <ssd:Connectors><ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
    <ssd:Elements>
      <ssd:Component name="a" source="resources/A.fmu">
        <ssd:Connectors><ssd:Connector name="y" kind="output"><ssc:Real unit="m"/></ssd:Connector></ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="resources/a.ssv"/>
          <ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
            <ssv:Parameter name="k"><ssv:Integer value="3"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="b" source="resources/B.fmu">
        <ssd:Connectors><ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector></ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
      <ssd:Connection startElement="a" startConnector="y" endConnector="y"/>
    </ssd:Connections>
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="s"><ssv:Parameters>
      <ssv:Parameter name="b.tau"><ssv:Real value="0.5"/></ssv:Parameter>
    </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="2.5"/>
</ssd:SystemStructureDescription>"#;

    const SSV: &str = r#"<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="a"><ssv:Parameters>
<ssv:Parameter name="tau"><ssv:Real value="2.0"/></ssv:Parameter>
<ssv:Parameter name="on"><ssv:Boolean value="true"/></ssv:Parameter>
</ssv:Parameters></ssv:ParameterSet>"#;

    #[test]
    fn reads_components_connections_bindings_and_the_experiment() {
        let mut read = |p: &str| {
            assert_eq!(p, "resources/a.ssv");
            Ok(SSV.to_string())
        };
        let s = Ssd::parse(SSD, &mut read).unwrap();
        assert_eq!(s.name, "sys");
        assert_eq!((s.start, s.stop), (Some(0.0), Some(2.5)));
        let names: Vec<_> = s.components.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["a", "b"]);
        let a = &s.components[0];
        assert_eq!(a.source, "resources/A.fmu");
        assert_eq!(a.connectors[0].unit.as_deref(), Some("m"));
        let p: Vec<_> = a
            .parameters
            .iter()
            .map(|p| (p.name.as_str(), p.ty.as_str(), p.value.as_str()))
            .collect();
        assert_eq!(
            p,
            [
                ("tau", "Real", "2.0"),
                ("on", "Boolean", "true"),
                ("k", "Integer", "3")
            ]
        );
        assert_eq!(s.components[1].parameters[0].name, "tau");
        assert_eq!(s.connections.len(), 1);
        assert_eq!(s.connections[0].to, ("b".to_string(), "u".to_string()));
        assert_eq!(s.outputs, [("y".to_string(), ("a".into(), "y".into()))]);
    }

    #[test]
    fn reads_an_osp_step_annotation() {
        let xml = SSD.replace(
            r#"<ssd:DefaultExperiment startTime="0" stopTime="2.5"/>"#,
            r#"<ssd:DefaultExperiment startTime="0" stopTime="2.5"><ssd:Annotations><ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"><osp:FixedStepAlgorithm baseStepSize="0.004"/></osp:Algorithm></ssc:Annotation></ssd:Annotations></ssd:DefaultExperiment>"#,
        );
        assert_ne!(xml, SSD);
        let s = Ssd::parse(&xml, &mut |_| Ok(SSV.to_string())).unwrap();
        assert_eq!((s.stop, s.step), (Some(2.5), Some(0.004)));
        assert_eq!(
            Ssd::parse(SSD, &mut |_| Ok(SSV.to_string())).unwrap().step,
            None
        );
    }

    #[test]
    fn refuses_what_it_does_not_do_by_name() {
        let cases = [
            (
                r#"<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>"#,
                r#"<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"><ssc:LinearTransformation factor="2"/></ssd:Connection>"#,
                "LinearTransformation",
            ),
            (
                r#"<ssd:Component name="b" source="resources/B.fmu">"#,
                r#"<ssd:System name="sub"/><ssd:Component name="b" source="resources/B.fmu">"#,
                "nested ssd:System `sub`",
            ),
            (
                r#"<ssd:ParameterBinding source="resources/a.ssv"/>"#,
                r#"<ssd:ParameterBinding source="resources/a.ssv"><ssd:ParameterMapping/></ssd:ParameterBinding>"#,
                "ParameterMapping",
            ),
            (
                r#"source="resources/B.fmu""#,
                r#"source="resources/B.ssd" type="application/x-ssp-definition""#,
                "application/x-ssp-definition",
            ),
            (
                r#"source="resources/B.fmu""#,
                r#"source="resources/B.fmu" implementation="ModelExchange""#,
                "implementation=\"ModelExchange\"",
            ),
            (
                r#"<ssd:ParameterBinding source="resources/a.ssv"/>"#,
                r#"<ssd:ParameterBinding source="resources/a.ssv" prefix="inner."/>"#,
                "ParameterBinding prefix (\"inner.\")",
            ),
            (
                r#"<ssd:ParameterBinding source="resources/a.ssv"/>"#,
                r#"<ssd:ParameterBinding source="resources/a.ssv" sourceBase="component"/>"#,
                "sourceBase=\"component\"",
            ),
            (
                r#"<ssd:ParameterBinding source="resources/a.ssv"/>"#,
                r#"<ssd:ParameterBinding source="resources/a.ssv" type="application/x-other"/>"#,
                "ParameterBinding of type \"application/x-other\"",
            ),
            (
                r#"<ssv:Integer value="3"/>"#,
                r#"<ssv:Enumeration value="red"/>"#,
                "parameter `k`: an ssv:Enumeration value",
            ),
            (
                r#"<ssv:Integer value="3"/>"#,
                r#"<ssv:Binary value="00ff"/>"#,
                "parameter `k`: an ssv:Binary value",
            ),
            (
                r#"<ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>"#,
                r#"<ssd:Connector name="u" kind="input"><ssc:Binary/></ssd:Connector>"#,
                "connector `u` of type Binary",
            ),
            (
                r#"<ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>"#,
                r#"<ssd:Connector name="u" kind="input"><ssc:Clock/></ssd:Connector>"#,
                "connector `u` of type Clock",
            ),
            (
                r#"<ssd:Elements>"#,
                r#"<ssd:SignalDictionaries><ssd:SignalDictionary name="d"/></ssd:SignalDictionaries><ssd:Elements>"#,
                "system `sys`: SignalDictionaries",
            ),
            (
                r#"<ssd:Component name="b" source="resources/B.fmu">"#,
                r#"<ssd:SignalDictionaryReference name="r" dictionary="d"/><ssd:Component name="b" source="resources/B.fmu">"#,
                "the element ssd:SignalDictionaryReference `r`",
            ),
        ];
        for (from, to, needle) in cases {
            let xml = SSD.replace(from, to);
            assert_ne!(xml, SSD, "{from}");
            let e = Ssd::parse(&xml, &mut |_| Ok(SSV.to_string()))
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle) && e.contains("not supported"), "{e}");
        }
        // a missing .ssv is the reader's error
        let e = Ssd::parse(SSD, &mut none).unwrap_err().to_string();
        assert!(e.contains("no resources/a.ssv"), "{e}");
    }

    /// Hostile sizes are refused by name before anything is built: nesting 10^6 deep (in the
    /// system and inside DefaultExperiment: a stack overflow, SIGABRT, before), more components
    /// or connections than the bounds (20,000 components hung past 60 s before).
    #[test]
    fn nesting_and_counts_are_bounded() {
        let head = r#"<ssd:SystemStructureDescription xmlns:ssd="x" version="1.0" name="s">"#;
        let deep = |inside: &str| {
            format!(
                "{head}{inside}{}{}</ssd:SystemStructureDescription>",
                "<a>".repeat(1_000_000),
                "</a>".repeat(1_000_000)
            )
        };
        for xml in [deep(""), deep("<ssd:DefaultExperiment>")] {
            let e = Ssd::parse(&xml, &mut none).unwrap_err().to_string();
            assert!(
                e.contains("nested more than 64 deep") && e.contains("at most 64"),
                "{e}"
            );
        }
        let system = |elements: &str, connections: &str| {
            format!(
                "{head}<ssd:System name=\"sys\"><ssd:Elements>{elements}</ssd:Elements><ssd:Connections>{connections}</ssd:Connections></ssd:System></ssd:SystemStructureDescription>"
            )
        };
        let comps: String = (0..=MAX_COMPONENTS)
            .map(|i| format!("<ssd:Component name=\"c{i}\" source=\"a.fmu\"/>"))
            .collect();
        let e = Ssd::parse(&system(&comps, ""), &mut none)
            .unwrap_err()
            .to_string();
        assert!(e.contains("1001 components; at most 1000"), "{e}");
        let conns: String = (0..=MAX_CONNECTIONS)
            .map(|i| format!("<ssd:Connection startElement=\"a\" startConnector=\"y{i}\" endElement=\"b\" endConnector=\"u{i}\"/>"))
            .collect();
        let e = Ssd::parse(&system("", &conns), &mut none)
            .unwrap_err()
            .to_string();
        assert!(e.contains("100001 connections; at most 100000"), "{e}");
        let many = format!(
            "{head}{}</ssd:SystemStructureDescription>",
            "<b/>".repeat(MAX_XML_ELEMENTS)
        );
        let e = Ssd::parse(&many, &mut none).unwrap_err().to_string();
        assert!(e.contains("more than 1000000 elements"), "{e}");
    }
}
