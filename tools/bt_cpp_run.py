#!/usr/bin/env python3
"""Load a gesturec BehaviorTree.CPP v4 XML file in the real BehaviorTree.CPP library
(through the `behaviortreepy` bindings, `pip install behaviortreepy==0.1.4`) and tick it.

The custom nodes (every ID declared in the file's <TreeNodesModel>: Pick, Place and the
conditions) are registered as simple nodes that record their ticks. The bindings cannot
declare ports for simple nodes, so the attributes of custom nodes are removed before
loading (their ports are checked against the TreeNodesModel by the Rust tests); every
built-in node (Sequence, Repeat, LoopString, IfThenElse, Script, ScriptCondition,
KeepRunningUntilFailure, ...) is parsed, validated and run by BehaviorTree.CPP itself.

A condition returns SUCCESS for its first --successes ticks (counted per condition ID),
then FAILURE. Prints one JSON object: {"status": ..., "ticks": [[ID, name], ...]}.
Exit 0 when the tree was built and ticked, 1 when BehaviorTree.CPP rejected it.
"""
import argparse
import json
import sys
import xml.etree.ElementTree as ET


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("xml")
    ap.add_argument("--successes", type=int, default=0, help="SUCCESS ticks per condition ID before FAILURE")
    a = ap.parse_args()
    import behaviortreepy as bt

    root = ET.parse(a.xml).getroot()
    model = root.find("TreeNodesModel")
    if model is None:
        sys.exit("no <TreeNodesModel> in the file")
    actions = [n.get("ID") for n in model if n.tag == "Action"]
    conditions = [n.get("ID") for n in model if n.tag == "Condition"]
    custom = set(actions) | set(conditions)
    for tree in root.iter("BehaviorTree"):
        for el in tree.iter():
            if el.tag in custom:
                for k in [k for k in el.attrib if k != "name"]:
                    del el.attrib[k]
    text = ET.tostring(root, encoding="unicode")

    ticks = []
    counts = {}

    def action(kind):
        def tick(node):
            ticks.append([kind, node.name()])
            return bt.NodeStatus.SUCCESS
        return tick

    def condition(kind):
        def tick(node):
            counts[kind] = counts.get(kind, 0) + 1
            ok = counts[kind] <= a.successes
            ticks.append([kind, node.name(), ok])
            return bt.NodeStatus.SUCCESS if ok else bt.NodeStatus.FAILURE
        return tick

    f = bt.BehaviorTreeFactory()
    for k in actions:
        f.register_simple_action(k, action(k))
    for k in conditions:
        f.register_simple_condition(k, condition(k))
    try:
        tree = f.create_tree_from_text(text)
    except Exception as e:  # BehaviorTree.CPP's own error message
        print(json.dumps({"error": str(e)}))
        return 1
    status = tree.tick_while_running()
    print(json.dumps({"status": str(status).split(".")[-1], "ticks": ticks}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
