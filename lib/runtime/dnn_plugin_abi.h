// The functions of libgf_dnn.so (dnn_plugin.cc), declared once for both sides: weights.cc takes
// their types from here when it looks them up (io/plugin.h), so a change of signature on one side
// fails to compile instead of calling through the wrong type. Nothing here is defined in gf_runtime.
// OpenCV's exceptions never leave the plugin: failures come back as a message in `why`.
#pragma once

#include <string>
#include <vector>

#include "io/plugin.h"


/// One network input: a 1 x 1 x height x width float blob.
struct GfDnnInput {
  std::string name;
  int height = 0, width = 0;
  const float* data = nullptr;
};

/// An ONNX model loaded by OpenCV DNN for its own backend on the CPU (a cv::dnn::Net), or null with
/// `why` (OpenCV's error, or that the network it loaded is empty).
GF_PLUGIN_EXPORT void* gf_dnn_load(const char* onnx_file, std::string* why);
GF_PLUGIN_EXPORT void gf_dnn_free(void* net);
/// Sets every input, runs the network to output `output` and copies it into `out`; 0, or 1 with `why`.
GF_PLUGIN_EXPORT int gf_dnn_forward(void* net, const std::vector<GfDnnInput>* inputs, const char* output,
                              std::vector<float>* out, std::string* why);
