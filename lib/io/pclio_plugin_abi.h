// The functions of libgf_pclio.so (pclio_plugin.cc), declared once for both sides: cloud_io.cc takes
// their types from here (GF_PLUGIN_FN, io/plugin.h). Each returns 0, or 1 with the reason in `why`
// for a file that is not such a cloud or mesh (the caller's InputError).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "io/plugin.h"

/// Every vertex's x, y, z, nx, ny, nz.
GF_PLUGIN_EXPORT int gf_pclio_read_cloud(const char* file, std::vector<std::array<float, 6>>* points, std::string* why);
/// A PLY mesh's vertices and polygons, as PCL reads them.
GF_PLUGIN_EXPORT int gf_pclio_read_polygons(const char* file, std::vector<std::array<float, 3>>* vertices,
                                            std::vector<std::vector<int>>* polygons, std::string* why);
/// A binary PLY of the points (x, y, z, nx, ny, nz, curvature 0) at `file`.
GF_PLUGIN_EXPORT int gf_pclio_write_cloud(const char* file, const std::vector<std::array<float, 6>>* points,
                                          std::string* why);
