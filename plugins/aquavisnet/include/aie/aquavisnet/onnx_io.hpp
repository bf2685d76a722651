// Writing and reading AquaVisNet weights as ONNX, without libtorch: the
// exporter builds the Table 1 graph (Conv, Relu, MaxPool with explicit pads
// and ceil_mode = 0, Flatten, Gemm, Softmax) with Protobuf classes generated
// from a subset of the public ONNX schema.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace aie::aquavisnet {

struct WeightTensor {
  std::vector<int64_t> dims;
  std::vector<float> values;
};

// The eight learnable tensors of Table 1, in PyTorch layout:
// conv weights [out, in, 3, 3], fc weights [out, in] (as nn::Linear).
struct Weights {
  WeightTensor conv1_w, conv1_b, conv2_w, conv2_b, fc1_w, fc1_b, fc2_w, fc2_b;
};

// Throws std::invalid_argument naming the first tensor whose shape or size
// differs from Table 1, or that holds a non-finite value.
void check_weights(const Weights& w);

// Weights drawn like PyTorch's default initialisation (uniform, fan-in
// scaled), from a fixed seed: for tests and as documentation of the shapes.
Weights random_weights(uint32_t seed);

struct ExportInfo {
  std::string producer = "aie train-classifier";
  std::string doc;                                // free text, e.g. how it was trained
  std::map<std::string, std::string> metadata;    // extra metadata_props
};

// Serialized ONNX model (opset 11) with input "input" [N,3,128,128] and
// output "probabilities" [N,4]; labels and preprocessing go in metadata_props.
std::string onnx_model_bytes(const Weights& w, const ExportInfo& info = {});
// Same, written to a file (throws std::runtime_error with the path on failure).
void write_onnx(const Weights& w, const std::string& path, const ExportInfo& info = {});

// Reads the weights of a Table 1 network from an ONNX file: the two Conv and
// two Gemm nodes in graph order, whatever their tensor names (so a model
// exported by torch.onnx works too). Throws std::runtime_error naming the
// file and what is wrong.
Weights read_onnx_weights(const std::string& path);

// A one-node ONNX graph, MaxPool 2x2/2 on a [1,1,size,size] input with the
// given ceil_mode: a probe of how an importer rounds pooled sizes.
std::string maxpool_probe_bytes(int size, bool ceil_mode);

}  // namespace aie::aquavisnet
