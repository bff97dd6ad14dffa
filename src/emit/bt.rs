//! BehaviorTree.CPP v4 XML from the IR (the mapping is in `docs/bt.md`).
//!
//! Takes: an [`ir::Program`] and [`BtOptions`].
//! Gives: one XML document: `<root BTCPP_format="4" main_tree_to_execute=…>`
//! with one `<BehaviorTree>` built from the library's own nodes (Sequence,
//! Repeat, IfThenElse, KeepRunningUntilFailure, Fallback, Inverter, Script,
//! ScriptCondition, LoopString, AlwaysSuccess) and the custom nodes `Pick`,
//! `Place`, `ObjectPresent`, `ObjectAbsent`, `WidthWithin`, all declared
//! with their ports in `<TreeNodesModel>` so that Groot2 opens the file.
//! Must never: emit an attribute BehaviorTree.CPP would take for an
//! undeclared port (spans go into the `name` attribute), or unescaped text.

use super::m;
use crate::ir::{self, Cond, Node, Pick, Subject};
use std::fmt::Write as _;

/// Options of the BT emitter.
#[derive(Clone, Debug, PartialEq)]
pub struct BtOptions {
    /// The `ID` of the tree.
    pub tree_id: String,
    /// The iteration guard of while loops (as the simulator's).
    pub max_iterations: u64,
}

impl Default for BtOptions {
    fn default() -> Self {
        BtOptions {
            tree_id: "GestureProgram".into(),
            max_iterations: 100,
        }
    }
}

/// Escapes text for an XML attribute value ([`super::escape_attribute`]).
pub use super::escape_attribute as esc;

struct W {
    out: String,
    opts: BtOptions,
    whiles: usize,
}

impl W {
    fn line(&mut self, depth: usize, text: &str) {
        let _ = writeln!(self.out, "{}{}", "  ".repeat(depth), text);
    }

    fn block(&mut self, nodes: &[Node], depth: usize, name: &str) {
        match nodes {
            [] => self.line(depth, "<AlwaysSuccess/>"),
            [one] => self.node(one, depth),
            _ => {
                self.line(depth, &format!("<Sequence name=\"{}\">", esc(name)));
                for n in nodes {
                    self.node(n, depth + 1);
                }
                self.line(depth, "</Sequence>");
            }
        }
    }

    fn subject_ports(s: &Subject) -> String {
        match s {
            Subject::At { position, object } => format!(
                "x=\"{}\" y=\"{}\" expected=\"{}\"",
                m(position[0]),
                m(position[1]),
                esc(object)
            ),
            Subject::Element { var } => format!("object=\"{{{}}}\"", esc(var)),
        }
    }

    fn cond(&mut self, c: &Cond, s: &Subject, depth: usize) {
        let ports = Self::subject_ports(s);
        let at = c.span().short();
        let text = match c {
            Cond::Present { .. } => format!("<ObjectPresent name=\"yes {at}\" {ports}/>"),
            Cond::Absent { .. } => format!("<ObjectAbsent name=\"no {at}\" {ports}/>"),
            Cond::WidthWithin {
                pinch, min, max, ..
            } => {
                format!(
                    "<WidthWithin name=\"pinch {pinch} {at}\" {ports} min=\"{}\" max=\"{}\"/>",
                    m(*min),
                    m(*max)
                )
            }
        };
        self.line(depth, &text);
    }

    fn conds(&mut self, cs: &[Cond], s: &Subject, depth: usize) {
        if let [one] = cs {
            self.cond(one, s, depth);
        } else {
            self.line(depth, "<Sequence name=\"and\">");
            for c in cs {
                self.cond(c, s, depth + 1);
            }
            self.line(depth, "</Sequence>");
        }
    }

    fn node(&mut self, n: &Node, depth: usize) {
        let at = n.span().short();
        match n {
            Node::Move { pick, place, .. } => {
                self.line(depth, &format!("<Sequence name=\"move {at}\">"));
                let p = match pick {
                    Pick::At {
                        position,
                        object,
                        span,
                        ..
                    } => format!(
                        "<Pick name=\"pick {}\" x=\"{}\" y=\"{}\" expected=\"{}\"/>",
                        span.short(),
                        m(position[0]),
                        m(position[1]),
                        esc(object)
                    ),
                    Pick::Element { var, span } => format!(
                        "<Pick name=\"pick {}\" object=\"{{{}}}\"/>",
                        span.short(),
                        esc(var)
                    ),
                };
                self.line(depth + 1, &p);
                let on = place
                    .on
                    .as_deref()
                    .map(|o| format!(" on=\"{}\"", esc(o)))
                    .unwrap_or_default();
                self.line(
                    depth + 1,
                    &format!(
                        "<Place name=\"place {}\" x=\"{}\" y=\"{}\"{on}/>",
                        place.span.short(),
                        m(place.position[0]),
                        m(place.position[1])
                    ),
                );
                self.line(depth, "</Sequence>");
            }
            Node::Repeat { count, body, .. } => {
                self.line(
                    depth,
                    &format!("<Repeat name=\"repeat {at}\" num_cycles=\"{count}\">"),
                );
                self.block(body, depth + 1, "body");
                self.line(depth, "</Repeat>");
            }
            Node::ForEach {
                var, group, body, ..
            } => {
                let queue: Vec<&str> = group.members.iter().map(|mm| mm.id.as_str()).collect();
                self.line(
                    depth,
                    &format!("<LoopString name=\"for-each {at}\" queue=\"{}\" value=\"{{{}}}\" if_empty=\"SUCCESS\">", esc(&queue.join(";")), esc(var)),
                );
                self.block(body, depth + 1, "body");
                self.line(depth, "</LoopString>");
            }
            Node::While {
                conds,
                subject,
                body,
                ..
            } => {
                self.whiles += 1;
                let counter = format!("while_{}_iterations", self.whiles);
                let max = self.opts.max_iterations;
                self.line(depth, &format!("<Sequence name=\"while {at}\">"));
                self.line(depth + 1, &format!("<Script code=\"{counter} := 0\"/>"));
                self.line(depth + 1, "<Fallback>");
                self.line(depth + 2, "<KeepRunningUntilFailure>");
                self.line(depth + 3, "<Sequence name=\"iteration\">");
                self.conds(conds, subject, depth + 4);
                self.line(depth + 4, &format!("<Script code=\"{counter} += 1\"/>"));
                self.line(
                    depth + 4,
                    &format!("<ScriptCondition name=\"guard\" code=\"{counter} &lt;= {max}\"/>"),
                );
                self.block(body, depth + 4, "body");
                self.line(depth + 3, "</Sequence>");
                self.line(depth + 2, "</KeepRunningUntilFailure>");
                self.line(
                    depth + 2,
                    "<Inverter name=\"done when the condition fails\">",
                );
                self.conds(conds, subject, depth + 3);
                self.line(depth + 2, "</Inverter>");
                self.line(depth + 1, "</Fallback>");
                self.line(depth, "</Sequence>");
            }
            Node::If { arms, .. } => self.arms(arms, depth),
        }
    }

    fn arms(&mut self, arms: &[ir::Arm], depth: usize) {
        let Some((first, rest)) = arms.split_first() else {
            self.line(depth, "<AlwaysSuccess/>");
            return;
        };
        match (&first.subject, first.conds.is_empty()) {
            (Some(s), false) => {
                self.line(
                    depth,
                    &format!("<IfThenElse name=\"if {}\">", first.span.short()),
                );
                self.conds(&first.conds, s, depth + 1);
                self.block(&first.body, depth + 1, "then");
                if rest.is_empty() {
                    self.line(depth + 1, "<AlwaysSuccess name=\"no branch holds\"/>");
                } else {
                    self.arms(rest, depth + 1);
                }
                self.line(depth, "</IfThenElse>");
            }
            // An arm without conditions always holds: it is the else.
            _ => self.block(&first.body, depth, &format!("else {}", first.span.short())),
        }
    }
}

const MODEL: &str = r#"  <TreeNodesModel>
    <Action ID="Pick">
      <input_port name="x" type="double">Pick the topmost object whose footprint contains (x, y), metres</input_port>
      <input_port name="y" type="double">See x</input_port>
      <input_port name="object" type="std::string">Or: pick this object (the current element of a for-each) wherever it is</input_port>
      <input_port name="expected" type="std::string">The object seen at (x, y) when the program was compiled (informational)</input_port>
    </Action>
    <Action ID="Place">
      <input_port name="x" type="double">Lower the held object, centred above (x, y), onto whatever is under its footprint</input_port>
      <input_port name="y" type="double">See x</input_port>
      <input_port name="on" type="std::string">If given: place on top of this object, wherever it stands now (x, y: where it stood at compile time)</input_port>
    </Action>
    <Condition ID="ObjectPresent">
      <input_port name="x" type="double">SUCCESS if an object's footprint contains (x, y)</input_port>
      <input_port name="y" type="double">See x</input_port>
      <input_port name="object" type="std::string">Or: SUCCESS if this element still stands where its iteration began</input_port>
      <input_port name="expected" type="std::string">The object there at compile time (informational)</input_port>
    </Condition>
    <Condition ID="ObjectAbsent">
      <input_port name="x" type="double">SUCCESS if no object's footprint contains (x, y)</input_port>
      <input_port name="y" type="double">See x</input_port>
      <input_port name="object" type="std::string">Or: SUCCESS if this element no longer stands where its iteration began</input_port>
      <input_port name="expected" type="std::string">The object there at compile time (informational)</input_port>
    </Condition>
    <Condition ID="WidthWithin">
      <input_port name="x" type="double">SUCCESS if the topmost object at (x, y) is there and its width lies in [min, max]</input_port>
      <input_port name="y" type="double">See x</input_port>
      <input_port name="object" type="std::string">Or: SUCCESS if this element's width lies in [min, max]</input_port>
      <input_port name="expected" type="std::string">The object there at compile time (informational)</input_port>
      <input_port name="min" type="double">Smallest width, metres (width = the smaller horizontal extent)</input_port>
      <input_port name="max" type="double">Largest width, metres</input_port>
    </Condition>
  </TreeNodesModel>
"#;

/// The program as BehaviorTree.CPP v4 XML.
///
/// ```
/// use gesturec::{world::scene::Scene, emit::bt};
/// let scene = Scene::from_json(r#"{"format":"gesturec-scene","version":1,"robot":{"base":[0,0,0],"reach":0.85},
///   "objects":[{"id":"a","center":[0.4,0.1,0.02],"size":[0.04,0.04,0.04]}]}"#)?;
/// let (ir, _) = gesturec::compile(&gesturec::parse_script("point @a point (0.5, 0.2)")?, &scene)?;
/// let xml = bt::emit(&ir, &bt::BtOptions::default());
/// assert!(xml.contains(r#"<root BTCPP_format="4" main_tree_to_execute="GestureProgram">"#));
/// assert!(xml.contains(r#"<Pick name="pick b0-8" x="0.400" y="0.100" expected="a"/>"#));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn emit(program: &ir::Program, opts: &BtOptions) -> String {
    let mut w = W {
        out: String::new(),
        opts: opts.clone(),
        whiles: 0,
    };
    let id = esc(&opts.tree_id);
    w.line(0, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    w.line(
        0,
        &format!("<root BTCPP_format=\"4\" main_tree_to_execute=\"{id}\">"),
    );
    w.line(1, &format!("<BehaviorTree ID=\"{id}\">"));
    w.block(&program.program, 2, "program");
    w.line(1, "</BehaviorTree>");
    w.out.push_str(MODEL);
    w.line(0, "</root>");
    w.out
}
