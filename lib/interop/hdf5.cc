#include "interop/hdf5.h"

#include <numeric>

#include "core/error.h"
#include "interop/hdf5_plugin_abi.h"
#include "io/plugin.h"

namespace fs = std::filesystem;

namespace gf {
namespace {

constexpr const char* kPlugin = "libgf_hdf5.so";

#define GF_HDF5(fn) GF_PLUGIN_FN(kPlugin, fn, "reading and writing HDF5")

uint64_t Count(const std::vector<uint64_t>& dims) {
  return std::accumulate(dims.begin(), dims.end(), uint64_t(1), std::multiplies<uint64_t>());
}

}  // namespace

Hdf5Reader::Hdf5Reader(const fs::path& file) : path_(file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(file, "no such file");
  std::string why;
  file_ = GF_HDF5(gf_hdf5_open)(file.c_str(), 0, &why);
  if (!file_) throw InputError(file, "not an HDF5 file (" + why + ")");
}

Hdf5Reader::~Hdf5Reader() {
  std::string ignored;  // read-only: nothing to flush
  if (file_) GF_HDF5(gf_hdf5_close)(file_, &ignored);
}

bool Hdf5Reader::Has(const std::string& key) const { return GF_HDF5(gf_hdf5_has)(file_, key.c_str()) != 0; }

std::vector<double> Hdf5Reader::Doubles(const std::string& key, const std::vector<uint64_t>& dims) const {
  std::vector<double> out(Count(dims));
  std::string why;
  if (GF_HDF5(gf_hdf5_read)(file_, key.c_str(), 'f', &dims, out.data(), &why)) throw InputError(path_, why);
  return out;
}

void Hdf5Reader::Uint16s(const std::string& key, const std::vector<uint64_t>& dims, uint16_t* out) const {
  std::string why;
  if (GF_HDF5(gf_hdf5_read)(file_, key.c_str(), 'u', &dims, out, &why)) throw InputError(path_, why);
}

Hdf5Writer::Hdf5Writer(const fs::path& file) : path_(file) {
  std::string why;
  file_ = GF_HDF5(gf_hdf5_open)(file.c_str(), 1, &why);
  if (!file_) throw WorkError(file.string() + ": HDF5: " + why);
}

Hdf5Writer::~Hdf5Writer() {
  std::string ignored;  // an unfinished file: the caller's error is the one to report
  if (file_) GF_HDF5(gf_hdf5_close)(file_, &ignored);
}

void Hdf5Writer::Check(int rc, const std::string& why) const {
  if (rc) throw WorkError(path_.string() + ": HDF5: " + why);
}

void Hdf5Writer::Group(const std::string& name) {
  std::string why;
  Check(GF_HDF5(gf_hdf5_write_group)(file_, name.c_str(), &why), why);
}

void Hdf5Writer::Doubles(const std::string& key, const std::vector<uint64_t>& dims, const double* data) {
  std::string why;
  Check(GF_HDF5(gf_hdf5_write)(file_, key.c_str(), 'f', &dims, data, &why), why);
}

void Hdf5Writer::Int64s(const std::string& key, const std::vector<uint64_t>& dims, const int64_t* data) {
  std::string why;
  Check(GF_HDF5(gf_hdf5_write)(file_, key.c_str(), 'i', &dims, data, &why), why);
}

void Hdf5Writer::String(const std::string& key, const std::string& value) {
  std::string why;
  Check(GF_HDF5(gf_hdf5_write_string)(file_, key.c_str(), &value, &why), why);
}

void Hdf5Writer::Close() {
  std::string why;
  void* file = file_;
  file_ = nullptr;
  Check(GF_HDF5(gf_hdf5_close)(file, &why), why);
}

}  // namespace gf
