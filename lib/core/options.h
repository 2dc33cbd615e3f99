// Options structs, Drake style: plain structs with documented `{}` defaults and one
// `void Serialize(OptionsVisitor* v)` listing each field once, with its key and documentation. That
// one list drives strict YAML loading (an unknown or misspelt key is an error), command-line
// overrides (`--set key=value`), `--help` text, and the resolved `<stage>.options.yaml` written beside
// every output, so the defaults live in exactly one place. A field's range (Range) and an enum's
// names (VisitEnum) are stated there too: CheckOptionRanges enforces them and the documentation prints
// them, so a range is written once.
//
//   struct FuseOptions {
//     double voxel_m = 0.002;
//     void Serialize(OptionsVisitor* v) {
//       v->Visit("voxel_m", &voxel_m, "voxel edge (m)", Above(0));
//     }
//   };
#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <optional>
#include <string_view>
#include <cstdint>
#include <functional>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

namespace gf {

/// The values a numeric field accepts, stated once in Serialize: Check, `--help` and the resolved
/// `<stage>.options.yaml` all take it from there. For a list or a vector it applies to every element.
/// NaN and the infinities are outside every range (a field without one still rejects them): no
/// option means anything at infinity, and an infinite friction, mass or time makes the simulator and
/// the planner run away instead of failing where the value was given.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;  ///< lo itself is excluded
  bool hi_open = false;
  bool Contains(double x) const;
  /// "> 0", ">= 1", "in [0, 0.05)", "finite"; empty for the unbounded range.
  std::string Text() const;
};
inline Range AtLeast(double lo) { return {lo, std::numeric_limits<double>::infinity(), false, false}; }
inline Range Above(double lo) { return {lo, std::numeric_limits<double>::infinity(), true, false}; }
inline Range AtMost(double hi) { return {-std::numeric_limits<double>::infinity(), hi, false, false}; }
inline Range Below(double hi) { return {-std::numeric_limits<double>::infinity(), hi, false, true}; }
/// [lo, hi].
inline Range InRange(double lo, double hi) { return {lo, hi, false, false}; }
/// [lo, hi): the upper bound itself excluded.
inline Range InRangeBelow(double lo, double hi) { return {lo, hi, false, true}; }
/// (lo, hi].
inline Range InRangeAbove(double lo, double hi) { return {lo, hi, true, false}; }
/// (lo, hi).
inline Range InRangeOpen(double lo, double hi) { return {lo, hi, true, true}; }
/// Any finite value.
inline Range Finite() {
  return {-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(), true, true};
}

/// The name of each value of an enum option, in the order `--help` lists them:
///   inline constexpr EnumNames<SnapMethod, 2> kSnapMethodNames{{{SnapMethod::kCenter, "center"},
///                                                                {SnapMethod::kNearest, "nearest"}}};
template <class E>
struct EnumName {
  E value;
  const char* name;
};
template <class E, std::size_t N>
using EnumNames = std::array<EnumName<E>, N>;

/// The name of `value` in `names` ("" if it has none).
template <class E, std::size_t N>
const char* NameOf(const EnumNames<E, N>& names, E value) {
  for (const auto& n : names)
    if (n.value == value) return n.name;
  return "";
}

/// The value named `name`, or nullopt.
template <class E, std::size_t N>
std::optional<E> ParseEnum(const EnumNames<E, N>& names, std::string_view name) {
  for (const auto& n : names)
    if (name == n.name) return n.value;
  return std::nullopt;
}

class OptionsVisitor {
 public:
  virtual ~OptionsVisitor() = default;

  /// What one field accepts, besides its type.
  struct Spec {
    const char* key;
    const char* doc;
    Range range;                                        ///< numeric fields
    const std::vector<std::string>* choices = nullptr;  ///< string fields: the allowed values
  };

  void Visit(const char* key, double* value, const char* doc, const Range& range = {}) {
    Field({key, doc, range, nullptr}, value);
  }
  void Visit(const char* key, int* value, const char* doc, const Range& range = {}) {
    Field({key, doc, range, nullptr}, value);
  }
  void Visit(const char* key, int64_t* value, const char* doc, const Range& range = {}) {
    Field({key, doc, range, nullptr}, value);
  }
  void Visit(const char* key, uint64_t* value, const char* doc, const Range& range = {}) {
    Field({key, doc, range, nullptr}, value);
  }
  void Visit(const char* key, bool* value, const char* doc) { Field({key, doc, {}, nullptr}, value); }
  void Visit(const char* key, std::string* value, const char* doc) { Field({key, doc, {}, nullptr}, value); }
  /// A string that must be one of `choices` (prefer VisitEnum where code branches on the value).
  void Visit(const char* key, std::string* value, const char* doc, const std::vector<std::string>& choices) {
    Field({key, doc, {}, &choices}, value);
  }
  void Visit(const char* key, std::vector<double>* value, const char* doc, const Range& range = {}) {
    Field({key, doc, range, nullptr}, value);
  }
  void Visit(const char* key, std::vector<std::string>* value, const char* doc) {
    Field({key, doc, {}, nullptr}, value);
  }
  void Visit(const char* key, Eigen::Vector3d* value, const char* doc, const Range& range = {}) {
    Field({key, doc, range, nullptr}, value);
  }

  /// An enum option, read and written by its names; a name outside `names` is an error where it is
  /// read (YAML file or --set), so code downstream switches on the enum instead of comparing strings.
  template <class E, std::size_t N>
  void VisitEnum(const char* key, E* value, const char* doc, const EnumNames<E, N>& names) {
    std::vector<std::string> choices;
    for (const auto& n : names) choices.push_back(n.name);
    std::string text = NameOf(names, *value);
    Field({key, doc, {}, &choices}, &text);
    if (auto parsed = ParseEnum(names, text)) *value = *parsed;
  }

  /// A nested options group (any type with Serialize(OptionsVisitor*)), keyed as "key.field".
  template <class T>
  auto Visit(const char* key, T* group, const char* doc)
      -> decltype(group->Serialize(static_cast<OptionsVisitor*>(nullptr)), void()) {
    BeginGroup(key, doc);
    group->Serialize(this);
    EndGroup();
  }

 protected:
  virtual void Field(const Spec& spec, double* value) = 0;
  virtual void Field(const Spec& spec, int* value) = 0;
  virtual void Field(const Spec& spec, int64_t* value) = 0;
  virtual void Field(const Spec& spec, uint64_t* value) = 0;
  virtual void Field(const Spec& spec, bool* value) = 0;
  virtual void Field(const Spec& spec, std::string* value) = 0;
  virtual void Field(const Spec& spec, std::vector<double>* value) = 0;
  virtual void Field(const Spec& spec, std::vector<std::string>* value) = 0;
  virtual void Field(const Spec& spec, Eigen::Vector3d* value) = 0;
  virtual void BeginGroup(const char* key, const char* doc) = 0;
  virtual void EndGroup() = 0;
};

/// One documented option, as listed for --help.
struct OptionInfo {
  std::string key;  ///< dotted path, e.g. "noise.subpixel"
  std::string type;
  std::string value;  ///< current value as YAML text
  std::string doc;    ///< the field's documentation followed by its range or choices
  Range range;        ///< numeric fields: the accepted values
  std::vector<std::string> choices;  ///< enum fields: the accepted names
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
std::string CheckRanges(const std::function<void(OptionsVisitor*)>& serialize);
}  // namespace internal

/// The first field of `opts` (nested groups included) outside its Range or choices, as
/// "anneal.steps must be >= 1 (got 0)"; empty when all are valid. Each options struct's Check() starts
/// with it and adds only the rules that relate fields to each other.
template <class T>
std::string CheckOptionRanges(T opts) {
  return internal::CheckRanges([&](OptionsVisitor* v) { opts.Serialize(v); });
}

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
