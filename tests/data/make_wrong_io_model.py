"""Writes tests/data/wrong_io.onnx: a valid ONNX model with the wrong I/O for
MoveNet (float32 [1, 3, 224, 224] in, the same out), for the detector's
bad-model test. Needs the `onnx` package: pip install onnx==1.17.0."""
import onnx
from onnx import TensorProto, helper

x = helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, 224, 224])
y = helper.make_tensor_value_info("scores", TensorProto.FLOAT, [1, 3, 224, 224])
graph = helper.make_graph([helper.make_node("Identity", ["image"], ["scores"])], "wrong_io", [x], [y])
model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
model.ir_version = 8
onnx.checker.check_model(model)
onnx.save(model, "tests/data/wrong_io.onnx")
