// libgf_hdf5.so: HDF5's C++ API for the importer and the exporter (interop/hdf5.h), loaded only when
// an HDF5 file is read or written (io/plugin.h). libhdf5 links libcurl and its TLS, Kerberos and LDAP
// stack: 32 of graspforge's 80 libraries, which cost every process 0.021 s to load, and only
// `import bigbird` and `export acronym` touch HDF5.
#include <H5Cpp.h>

#include "interop/hdf5_plugin_abi.h"

namespace {

H5::H5File* File(void* file) { return static_cast<H5::H5File*>(file); }

// HDF5's detail message, as the exception was thrown.
template <class F>
int Guard(std::string* why, const std::string& prefix, F&& f) {
  try {
    f();
    return 0;
  } catch (const H5::Exception& e) {
    *why = prefix + e.getDetailMsg();
    return 1;
  }
}

std::vector<uint64_t> DimsWithoutOnes(const H5::DataSet& ds) {
  const H5::DataSpace space = ds.getSpace();
  std::vector<hsize_t> d(space.getSimpleExtentNdims());
  if (!d.empty()) space.getSimpleExtentDims(d.data());
  std::vector<uint64_t> kept;
  for (hsize_t x : d)
    if (x != 1) kept.push_back(x);
  return kept;
}

std::string Shape(const std::vector<uint64_t>& d) {
  std::string s = "(";
  for (size_t i = 0; i < d.size(); ++i) s += (i ? ", " : "") + std::to_string(d[i]);
  return s + ")";
}

// HDF5 stamps every object header with its creation time by default; without the stamps the same
// export gives the same bytes.
H5::DSetCreatPropList Untimed() {
  H5::DSetCreatPropList p;
  H5Pset_obj_track_times(p.getId(), false);
  return p;
}

}  // namespace

GF_PLUGIN_EXPORT void* gf_hdf5_open(const char* file, int write, std::string* why) {
  H5::Exception::dontPrint();  // the library never prints: errors are ours to report
  try {
    return new H5::H5File(file, write ? H5F_ACC_TRUNC : H5F_ACC_RDONLY);
  } catch (const H5::Exception& e) {
    *why = e.getDetailMsg();
    return nullptr;
  }
}

GF_PLUGIN_EXPORT int gf_hdf5_close(void* file, std::string* why) {
  const int rc = Guard(why, "", [&] { File(file)->close(); });
  delete File(file);
  return rc;
}

GF_PLUGIN_EXPORT int gf_hdf5_has(void* file, const char* key) {
  try {
    return File(file)->nameExists(key) ? 1 : 0;
  } catch (const H5::Exception&) {
    return 0;
  }
}

GF_PLUGIN_EXPORT int gf_hdf5_read(void* file, const char* key, char kind, const std::vector<uint64_t>* dims, void* out,
                             std::string* why) {
  const std::string k = key;
  if (!gf_hdf5_has(file, key)) return *why = "no key '" + k + "'", 1;
  try {
    const H5::DataSet ds = File(file)->openDataSet(key);
    const bool right_type = kind == 'f' ? ds.getTypeClass() == H5T_FLOAT
                                        : ds.getTypeClass() == H5T_INTEGER && ds.getIntType().getSize() == 2 &&
                                              ds.getIntType().getSign() == H5T_SGN_NONE;
    if (!right_type) return *why = k + (kind == 'f' ? ": not a float array" : ": not a uint16 array"), 1;
    if (const std::vector<uint64_t> have = DimsWithoutOnes(ds); have != *dims)
      return *why = k + ": shape " + Shape(have) + ", expected " + Shape(*dims), 1;
    ds.read(out, kind == 'f' ? H5::PredType::NATIVE_DOUBLE : H5::PredType::NATIVE_UINT16);
    return 0;
  } catch (const H5::Exception& e) {
    return *why = k + ": " + e.getDetailMsg(), 1;
  }
}

GF_PLUGIN_EXPORT int gf_hdf5_write_group(void* file, const char* name, std::string* why) {
  const hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
  H5Pset_obj_track_times(gcpl, false);
  const hid_t g = H5Gcreate2(File(file)->getId(), name, H5P_DEFAULT, gcpl, H5P_DEFAULT);
  H5Pclose(gcpl);
  if (g < 0) return *why = std::string("cannot create group ") + name, 1;
  H5Gclose(g);
  return 0;
}

GF_PLUGIN_EXPORT int gf_hdf5_write(void* file, const char* key, char kind, const std::vector<uint64_t>* dims,
                              const void* data, std::string* why) {
  return Guard(why, "", [&] {
    const std::vector<hsize_t> d(dims->begin(), dims->end());
    const H5::DataSpace space = d.empty() ? H5::DataSpace(H5S_SCALAR) : H5::DataSpace(int(d.size()), d.data());
    const bool f64 = kind == 'f';
    File(file)
        ->createDataSet(key, f64 ? H5::PredType::IEEE_F64LE : H5::PredType::STD_I64LE, space, Untimed())
        .write(data, f64 ? H5::PredType::NATIVE_DOUBLE : H5::PredType::NATIVE_INT64);
  });
}

GF_PLUGIN_EXPORT int gf_hdf5_write_string(void* file, const char* key, const std::string* value, std::string* why) {
  return Guard(why, "", [&] {
    H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
    type.setCset(H5T_CSET_UTF8);
    File(file)->createDataSet(key, type, H5::DataSpace(H5S_SCALAR), Untimed()).write(*value, type);
  });
}
