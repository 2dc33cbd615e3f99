#include "core/statistics.h"

#include <algorithm>
#include <cmath>

namespace gf {

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  const size_t n = v.size();
  const size_t k = std::min(n - 1, static_cast<size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(n)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

double Median(std::vector<double> v) { return Quantile(std::move(v), 0.5); }

}  // namespace gf
