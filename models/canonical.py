"""Deterministic form of an ONNX graph (tf2onnx's output differs from run to run).

tf2onnx names the nodes and tensors it creates with a global counter and
visits some of them in an order that changes between runs, so two conversions
of the same model give the same computation with different names and node
order. canonicalize() hashes every tensor by what computes it (op, attributes,
hashes of its inputs; initializers by content), sorts the nodes topologically
with ties broken by that hash, and renames everything by position (see the
comment in canonicalize). Graph inputs and outputs keep their names;
value_info is dropped (ONNX Runtime infers shapes).
"""
import hashlib
import heapq
import re

import onnx
from onnx import numpy_helper

_COUNTER = re.compile(r"__\d+")


def _h(*parts):
    m = hashlib.sha256()
    for p in parts:
        m.update(p if isinstance(p, bytes) else str(p).encode())
        m.update(b"\0")
    return m.hexdigest()


def _attr_bytes(a):
    a = onnx.AttributeProto.FromString(a.SerializeToString())
    if a.type == onnx.AttributeProto.TENSOR:
        a.t.name = ""
    if a.type in (onnx.AttributeProto.GRAPH, onnx.AttributeProto.GRAPHS):
        raise ValueError("subgraph attributes are not supported")
    return a.SerializeToString()


def canonicalize(model):
    g = model.graph
    h = {}
    for i in g.input:
        h[i.name] = _h("input", i.name)
    for t in g.initializer:
        h[t.name] = _h("init", t.data_type, list(t.dims), numpy_helper.to_array(t).tobytes())
    all_nodes = list(g.node)  # one wrapper object per node, so id() is stable below
    key = {}
    pending = list(all_nodes)
    while pending:  # hash in dependency order without trusting the given order
        rest = []
        for n in pending:
            if all(i == "" or i in h for i in n.input):
                k = _h("node", n.domain, n.op_type, *sorted(_attr_bytes(a) for a in n.attribute),
                       *[h.get(i, "") for i in n.input])
                key[id(n)] = k
                for j, o in enumerate(n.output):
                    h[o] = _h(k, j)
            else:
                rest.append(n)
        if len(rest) == len(pending):
            raise ValueError("graph has a cycle or a missing input")
        pending = rest

    producer = {o: n for n in all_nodes for o in n.output}
    deps = {id(n): {id(producer[i]) for i in n.input if i in producer} for n in all_nodes}
    users = {}
    for n in all_nodes:
        for d in deps[id(n)]:
            users.setdefault(d, []).append(n)
    byid = {id(n): n for n in all_nodes}
    indeg = {i: len(d) for i, d in deps.items()}
    heap = [(key[i], _COUNTER.sub("", byid[i].name), i) for i, d in indeg.items() if d == 0]
    heapq.heapify(heap)
    order = []
    while heap:
        _, _, i = heapq.heappop(heap)
        order.append(byid[i])
        for u in users.get(i, []):
            indeg[id(u)] -= 1
            if indeg[id(u)] == 0:
                heapq.heappush(heap, (key[id(u)], _COUNTER.sub("", u.name), id(u)))
    assert len(order) == len(all_nodes)

    # Names. Conv nodes keep tf2onnx's name (the TF scope, e.g. .../center_0/conv2d_4/...), which is
    # stable: no two Convs share weights, so none is ever merged with another. Every other node is
    # named after its op type: tf2onnx merges duplicate nodes and which original name survives the
    # merge changes from run to run. Conv weights and biases are named after their Conv.
    keep = {i.name for i in g.input} | {o.name for o in g.output}
    rename = {i.name: i.name for i in g.input}
    init_names = {t.name for t in g.initializer}
    nodes = []
    for j, n in enumerate(order):
        n = onnx.NodeProto.FromString(n.SerializeToString())
        base = _COUNTER.sub("", n.name) if n.op_type == "Conv" else n.op_type
        n.name = f"{base}__{j}"
        for k, i in enumerate(n.input):
            if i in init_names and i not in rename:
                suffix = {1: "W", 2: "B"}.get(k) if n.op_type == "Conv" else None
                rename[i] = f"{n.name}/{suffix}" if suffix else f"const__{len(rename)}"
        for k, o in enumerate(n.output):
            rename[o] = o if o in keep else f"{n.name}:{k}"
        nodes.append(n)
    for n in nodes:
        for k, i in enumerate(n.input):
            if i:
                n.input[k] = rename[i]
        for k, o in enumerate(n.output):
            n.output[k] = rename[o]
    inits = [t for t in g.initializer if t.name in rename]  # unused initializers are dropped
    for t in inits:
        t.name = rename[t.name]
    inits.sort(key=lambda t: t.name)
    del g.node[:]
    g.node.extend(nodes)
    del g.initializer[:]
    g.initializer.extend(inits)
    del g.value_info[:]
    return model


def prune_opsets(model):
    """Drop opset imports of domains that no node uses (keeps the default domain)."""
    used = {n.domain for n in model.graph.node} | {""}
    keep = [o for o in model.opset_import if (o.domain if o.domain != "ai.onnx" else "") in used]
    del model.opset_import[:]
    model.opset_import.extend(keep)
    return model
