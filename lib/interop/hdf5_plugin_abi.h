// The functions of libgf_hdf5.so (hdf5_plugin.cc), declared once for both sides: hdf5.cc takes
// their types from here when it looks them up (io/plugin.h), so a change of signature on one side
// fails to compile instead of calling through the wrong type. Nothing here is defined in gf_interop.
// Each returns 0, or 1 with the reason in `why` (HDF5's own exceptions never leave the plugin).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/plugin.h"


/// An open file (an H5::H5File), or null with `why`. `write`: created, truncating any file there.
GF_PLUGIN_EXPORT void* gf_hdf5_open(const char* file, int write, std::string* why);
/// Closes and frees `file`; 1 if HDF5 could not flush it.
GF_PLUGIN_EXPORT int gf_hdf5_close(void* file, std::string* why);
/// Whether `key` names an object of the file; 0 for a malformed key.
GF_PLUGIN_EXPORT int gf_hdf5_has(void* file, const char* key);
/// Dataset `key` into `out`: kind 'f' a float array as doubles, 'u' an unsigned 16-bit integer
/// array. Its shape with size-1 dimensions dropped must be `dims`, and `out` holds their product.
GF_PLUGIN_EXPORT int gf_hdf5_read(void* file, const char* key, char kind, const std::vector<uint64_t>* dims, void* out,
                             std::string* why);
/// A group, without HDF5's creation-time stamp.
GF_PLUGIN_EXPORT int gf_hdf5_write_group(void* file, const char* name, std::string* why);
/// A little-endian dataset of `dims` (none: a scalar) from `data`, row-major: kind 'f' float64
/// from doubles, 'i' int64 from int64_t. No creation-time stamp.
GF_PLUGIN_EXPORT int gf_hdf5_write(void* file, const char* key, char kind, const std::vector<uint64_t>* dims,
                              const void* data, std::string* why);
/// A scalar variable-length UTF-8 string.
GF_PLUGIN_EXPORT int gf_hdf5_write_string(void* file, const char* key, const std::string* value, std::string* why);
