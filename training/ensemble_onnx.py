#!/usr/bin/env python3
"""Average the softmax outputs of K gesturec MLP ONNX files into one ONNX graph.

For evaluation only (docs/model.md, "Session 11"): gesturec runs any ONNX graph
through tract (`--model OUT.onnx`), but only the plain Gemm chain on its fast path,
so an ensemble is never shipped.

    python3 training/ensemble_onnx.py OUT.onnx A/gesture_mlp.onnx B/gesture_mlp.onnx ...
"""
import sys
import numpy as np
import onnx
from onnx import helper, numpy_helper, TensorProto

out, ins = sys.argv[1], sys.argv[2:]
nodes, inits, probs = [], [], []
meta = None
for k, path in enumerate(ins):
    m = onnx.load(path)
    if meta is None:
        meta = {p.key: p.value for p in m.metadata_props}
    ren = {i.name: f"m{k}_{i.name}" for i in m.graph.initializer}
    for n in m.graph.node:
        for o in n.output:
            ren[o] = f"m{k}_{o}"
    for i in m.graph.initializer:
        a = numpy_helper.to_array(i)
        inits.append(numpy_helper.from_array(a, ren[i.name]))
    for n in m.graph.node:
        new = helper.make_node(n.op_type, [ren.get(x, x) for x in n.input], [ren[o] for o in n.output], name=f"m{k}_{n.name}")
        new.attribute.extend(n.attribute)
        nodes.append(new)
    probs.append(ren["probabilities"])
nodes.append(helper.make_node("Sum", probs, ["sum"], name="sum"))
inits.append(numpy_helper.from_array(np.array([1.0 / len(ins)], dtype=np.float32), "inv_k"))
nodes.append(helper.make_node("Mul", ["sum", "inv_k"], ["probabilities"], name="mean"))
g = helper.make_graph(nodes, "gesture_mlp_ensemble",
                      [helper.make_tensor_value_info("features", TensorProto.FLOAT, ["batch", 93])],
                      [helper.make_tensor_value_info("probabilities", TensorProto.FLOAT, ["batch", 12])], inits)
model = helper.make_model(g, opset_imports=[helper.make_opsetid("", 13)], producer_name="ensemble")
model.ir_version = 8
for k, v in meta.items():
    p = model.metadata_props.add(); p.key, p.value = k, v
onnx.checker.check_model(model)
onnx.save(model, out)
print("wrote", out, len(ins), "models")
