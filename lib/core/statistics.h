// Order statistics of samples (errors, times, distances), one definition for every report.
#pragma once

#include <vector>

namespace gf {

/// The q-quantile as the sample of rank floor(q * n) in ascending order (clamped to the last; q is
/// clamped to [0, 1]): Quantile(v, 0.5) is the upper median v[n / 2]. NaN for no samples.
double Quantile(std::vector<double> values, double q);

/// Quantile(values, 0.5): the upper median. NaN for no samples.
double Median(std::vector<double> values);

}  // namespace gf
