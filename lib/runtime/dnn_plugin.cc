// libgf_dnn.so: OpenCV DNN for the ONNX networks (runtime/weights.h), loaded only by the commands
// that run a network (io/plugin.h). libopencv_dnn and the protobuf it initialises cost every
// graspforge process 0.008 s to start, and none of a dataset's stages runs a network.
#include <opencv2/dnn.hpp>

#include "runtime/dnn_plugin_abi.h"

GF_PLUGIN_EXPORT void* gf_dnn_load(const char* onnx_file, std::string* why) {
  try {
    cv::dnn::Net net = cv::dnn::readNetFromONNX(onnx_file);
    if (net.empty()) return *why = "OpenCV loaded an empty network", nullptr;
    net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    return new cv::dnn::Net(std::move(net));
  } catch (const cv::Exception& e) {
    return *why = "OpenCV cannot load the model: " + e.err, nullptr;
  }
}

GF_PLUGIN_EXPORT void gf_dnn_free(void* net) { delete static_cast<cv::dnn::Net*>(net); }

GF_PLUGIN_EXPORT int gf_dnn_forward(void* net, const std::vector<GfDnnInput>* inputs, const char* output,
                              std::vector<float>* out, std::string* why) {
  auto& n = *static_cast<cv::dnn::Net*>(net);
  try {
    // Every input is set on every call: OpenCV would silently reuse an earlier blob otherwise.
    std::vector<cv::Mat> blobs;
    blobs.reserve(inputs->size());
    for (const GfDnnInput& in : *inputs) {
      const int shape[4] = {1, 1, in.height, in.width};
      blobs.emplace_back(4, shape, CV_32F, const_cast<float*>(in.data));
      n.setInput(blobs.back(), in.name);
    }
    cv::Mat flat;
    n.forward(output).convertTo(flat, CV_32F);  // a copy, continuous
    out->assign(flat.ptr<float>(), flat.ptr<float>() + flat.total());
    return 0;
  } catch (const cv::Exception& e) {
    return *why = e.err, 1;
  }
}
