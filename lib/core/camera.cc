#include "core/camera.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "core/error.h"
#include "core/json_io.h"

namespace gf {

std::string PinholeCamera::Check() const {
  if (width <= 0 || height <= 0) return "image size must be positive";
  if (!(std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) && std::isfinite(cy)))
    return "intrinsics are not finite";
  if (fx <= 0 || fy <= 0) return "focal lengths must be positive";
  // Finite but absurd values (1e300) make every projection overflow; stages then loop over
  // astronomically large pixel ranges instead of failing. The bounds are far beyond any real lens or
  // crop (a 100 mm lens on a 640 px sensor is fx ~ 10 width).
  const double size = std::max(width, height);
  if (fx > 1e4 * size || fy > 1e4 * size) return "focal lengths are over 10000 times the image size";
  if (std::abs(cx) > 1e3 * size || std::abs(cy) > 1e3 * size)
    return "principal point is over 1000 image sizes away from the image";
  return {};
}

nlohmann::json CameraToJson(const PinholeCamera& c) {
  return {{"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx}, {"cy", c.cy}, {"width", c.width},
          {"height", c.height}};
}

PinholeCamera CameraFromJson(const nlohmann::json& j) {
  PinholeCamera c;
  try {
    c.fx = j.at("fx").get<double>();
    c.fy = j.at("fy").get<double>();
    c.cx = j.at("cx").get<double>();
    c.cy = j.at("cy").get<double>();
    c.width = JsonInt(j, "width");
    c.height = JsonInt(j, "height");
  } catch (const nlohmann::json::exception& e) {
    throw ValueError(std::string("bad intrinsics: ") + e.what());
  } catch (const ValueError& e) {
    throw ValueError(std::string("bad intrinsics: ") + e.what());
  }
  if (auto why = c.Check(); !why.empty()) throw ValueError("bad intrinsics: " + why);
  return c;
}

}  // namespace gf
