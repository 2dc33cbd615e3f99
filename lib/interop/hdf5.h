// HDF5 files, read strictly and written as h5py writes them, through the plugin libgf_hdf5.so
// (hdf5_plugin.cc, loaded on first use: io/plugin.h). HDF5-free: no graspforge process links HDF5.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace gf {

/// One HDF5 file read strictly: every key must exist with the expected class and shape, so that a bad
/// file is an InputError naming the file and the key. Arrays come row-major, as the files hold them.
class Hdf5Reader {
 public:
  /// @throws InputError when `file` is missing or not an HDF5 file.
  explicit Hdf5Reader(const std::filesystem::path& file);
  ~Hdf5Reader();
  Hdf5Reader(const Hdf5Reader&) = delete;
  Hdf5Reader& operator=(const Hdf5Reader&) = delete;

  bool Has(const std::string& key) const;
  /// A float array whose shape, size-1 dimensions dropped, is `dims`.
  std::vector<double> Doubles(const std::string& key, const std::vector<uint64_t>& dims) const;
  /// An unsigned 16-bit array of `dims` (size-1 dimensions dropped) into `out`, which holds their product.
  void Uint16s(const std::string& key, const std::vector<uint64_t>& dims, uint16_t* out) const;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  void* file_ = nullptr;
};

/// A new HDF5 file as h5py writes one by default: float64 and int64 arrays little-endian and
/// row-major, scalars as scalar dataspaces, strings variable-length UTF-8; and without HDF5's
/// creation-time stamps, so that the same content gives the same bytes. Errors are WorkErrors
/// naming the file.
class Hdf5Writer {
 public:
  explicit Hdf5Writer(const std::filesystem::path& file);  ///< truncates any file there
  ~Hdf5Writer();                                           ///< closes, if Close() was not called
  Hdf5Writer(const Hdf5Writer&) = delete;
  Hdf5Writer& operator=(const Hdf5Writer&) = delete;

  void Group(const std::string& name);
  /// `dims` empty: a scalar.
  void Doubles(const std::string& key, const std::vector<uint64_t>& dims, const double* data);
  void Int64s(const std::string& key, const std::vector<uint64_t>& dims, const int64_t* data);
  void String(const std::string& key, const std::string& value);
  /// Flushes and closes; @throws WorkError when HDF5 cannot.
  void Close();

 private:
  void Check(int rc, const std::string& why) const;
  std::filesystem::path path_;
  void* file_ = nullptr;
};

}  // namespace gf
