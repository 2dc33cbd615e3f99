// Options structs, Drake style: plain structs with documented `{}` defaults and one
// `void Serialize(OptionsVisitor* v)` listing each field once, with its key and documentation. That
// one list drives strict YAML loading (an unknown or misspelt key is an error), command-line
// overrides (`--set key=value`), `--help` text, and the resolved `<stage>.options.yaml` written beside
// every output, so the defaults live in exactly one place.
//
//   struct FuseOptions {
//     double voxel_m = 0.002;
//     void Serialize(OptionsVisitor* v) {
//       v->Visit("voxel_m", &voxel_m, "voxel edge (m), > 0");
//     }
//   };
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

namespace gf {

class OptionsVisitor {
 public:
  virtual ~OptionsVisitor() = default;
  virtual void Visit(const char* key, double* value, const char* doc) = 0;
  virtual void Visit(const char* key, int* value, const char* doc) = 0;
  virtual void Visit(const char* key, int64_t* value, const char* doc) = 0;
  virtual void Visit(const char* key, uint64_t* value, const char* doc) = 0;
  virtual void Visit(const char* key, bool* value, const char* doc) = 0;
  virtual void Visit(const char* key, std::string* value, const char* doc) = 0;
  virtual void Visit(const char* key, std::vector<double>* value, const char* doc) = 0;
  virtual void Visit(const char* key, std::vector<std::string>* value, const char* doc) = 0;
  virtual void Visit(const char* key, Eigen::Vector3d* value, const char* doc) = 0;

  /// A nested options group (any type with Serialize(OptionsVisitor*)), keyed as "key.field".
  template <class T>
  auto Visit(const char* key, T* group, const char* doc)
      -> decltype(group->Serialize(static_cast<OptionsVisitor*>(nullptr)), void()) {
    BeginGroup(key, doc);
    group->Serialize(this);
    EndGroup();
  }

 protected:
  virtual void BeginGroup(const char* key, const char* doc) = 0;
  virtual void EndGroup() = 0;
};

/// One documented option, as listed for --help.
struct OptionInfo {
  std::string key;  ///< dotted path, e.g. "noise.subpixel"
  std::string type;
  std::string value;  ///< current value as YAML text
  std::string doc;
};

namespace internal {
std::vector<OptionInfo> Describe(const std::function<void(OptionsVisitor*)>& serialize);
void ReadYamlFile(const std::filesystem::path& file,
                  const std::function<void(OptionsVisitor*)>& serialize);
void ReadYamlText(const std::string& text, const std::string& context,
                  const std::function<void(OptionsVisitor*)>& serialize);
void ApplyOverrides(const std::map<std::string, std::string>& key_values,
                    const std::function<void(OptionsVisitor*)>& serialize);
std::string ToYaml(const std::function<void(OptionsVisitor*)>& serialize);
}  // namespace internal

/// Every option of `opts` with its current value and documentation.
template <class T>
std::vector<OptionInfo> DescribeOptions(T opts) {
  return internal::Describe([&](OptionsVisitor* v) { opts.Serialize(v); });
}

/// Overwrites the fields of `opts` named in a YAML file. @throws InputError naming the file for an
/// unknown key, a wrong type or malformed YAML.
template <class T>
void ReadOptionsYaml(const std::filesystem::path& file, T* opts) {
  internal::ReadYamlFile(file, [&](OptionsVisitor* v) { opts->Serialize(v); });
}

/// Same from YAML text; errors name `context`.
template <class T>
void ReadOptionsYamlText(const std::string& text, const std::string& context, T* opts) {
  internal::ReadYamlText(text, context, [&](OptionsVisitor* v) { opts->Serialize(v); });
}

/// Applies "key" -> "YAML value" pairs (dotted keys for groups). @throws UsageError for an unknown
/// key or a value of the wrong type.
template <class T>
void ApplyOptionOverrides(const std::map<std::string, std::string>& key_values, T* opts) {
  internal::ApplyOverrides(key_values, [&](OptionsVisitor* v) { opts->Serialize(v); });
}

/// The options as YAML, with each field's documentation as a comment; ReadOptionsYaml reads it back.
template <class T>
std::string OptionsToYaml(T opts) {
  return internal::ToYaml([&](OptionsVisitor* v) { opts.Serialize(v); });
}

}  // namespace gf
