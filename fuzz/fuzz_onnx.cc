// The ONNX file's graph signature (its inputs, outputs and their shapes), as infer and evaluate check a
// lab's weights against their contract before OpenCV DNN loads them (ReadOnnxSignature, our own
// protobuf wire reader: the bytes are outside data and reach it before any parser of OpenCV's).
#include "fuzz/fuzz_input.h"
#include "io/net_contract.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return gf::fuzz::LoadOrTypedError(data, size, "gpnet.onnx", [](const auto& f) { gf::ReadOnnxSignature(f); });
}
