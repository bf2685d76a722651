// The shape every AquaVisNet ONNX file has, checked on the file's bytes
// before OpenCV's importer sees them: OpenCV 4.6 crashes on some models that
// are valid Protobuf (a Conv whose weights no initializer gives, found by
// fuzz_onnx_model), so what it is handed must already be a model of the
// shape it is known to read.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace aie::aquavisnet {

// Empty when `bytes` are a well-formed ONNX model built like Table 1: one
// float input [N,3,128,128] (its shape, where declared), one output, at most
// kMaxNodes nodes in graph order, each a Conv, Relu, MaxPool, Flatten, Gemm
// or Softmax with its weights as float initializers of the sizes they
// declare and every attribute one that fixes its shape, of its type and in
// range. Otherwise what is wrong, for an error message; `readable` is set
// false when the bytes are not an ONNX Protobuf at all.
std::string onnx_shape_problem(const uint8_t* bytes, size_t size, bool& readable);

inline constexpr int kMaxNodes = 64;

}  // namespace aie::aquavisnet
