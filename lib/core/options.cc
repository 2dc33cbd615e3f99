#include "core/options.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <set>
#include <sstream>

#include "core/error.h"

namespace gf {

bool Range::Contains(double x) const {
  if (!std::isfinite(x)) return false;
  if (lo_open ? !(x > lo) : !(x >= lo)) return false;
  if (hi_open ? !(x < hi) : !(x <= hi)) return false;
  return true;
}

std::string Range::Text() const {
  auto num = [](double x) {
    std::ostringstream s;
    s << x;
    return s.str();
  };
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi)
    return "in " + std::string(lo_open ? "(" : "[") + num(lo) + ", " + num(hi) + (hi_open ? ")" : "]");
  if (has_lo) return (lo_open ? "> " : ">= ") + num(lo);
  if (has_hi) return (hi_open ? "< " : "<= ") + num(hi);
  if (lo_open || hi_open) return "finite";
  return {};
}

namespace {

std::string Join(const std::vector<std::string>& prefix, const char* key) {
  std::string path;
  for (const auto& p : prefix) path += p + ".";
  return path + key;
}

// Shared traversal: each field reaches Derived::Handle(path, spec, value, type name) with its full dotted
// key, whatever its type.
template <class Derived>
class PathVisitor : public OptionsVisitor {
 protected:
  void Field(const Spec& s, double* v) override { Dispatch(s, v, "float"); }
  void Field(const Spec& s, int* v) override { Dispatch(s, v, "int"); }
  void Field(const Spec& s, int64_t* v) override { Dispatch(s, v, "int"); }
  void Field(const Spec& s, uint64_t* v) override { Dispatch(s, v, "uint"); }
  void Field(const Spec& s, bool* v) override { Dispatch(s, v, "bool"); }
  void Field(const Spec& s, std::string* v) override { Dispatch(s, v, s.choices ? "choice" : "string"); }
  void Field(const Spec& s, std::vector<double>* v) override { Dispatch(s, v, "list of floats"); }
  void Field(const Spec& s, std::vector<std::string>* v) override { Dispatch(s, v, "list of strings"); }
  void Field(const Spec& s, Eigen::Vector3d* v) override { Dispatch(s, v, "[x, y, z]"); }

  void BeginGroup(const char* key, const char* doc) override {
    static_cast<Derived*>(this)->Group(Join(prefix_, key), doc);
    prefix_.push_back(key);
  }
  void EndGroup() override {
    prefix_.pop_back();
    static_cast<Derived*>(this)->GroupEnd();
  }
  void Group(const std::string&, const char*) {}
  void GroupEnd() {}

 private:
  template <class T>
  void Dispatch(const Spec& s, T* v, const char* type) {
    static_cast<Derived*>(this)->Handle(Join(prefix_, s.key), s, v, type);
  }
  std::vector<std::string> prefix_;
};

// The field's documentation with its range or choices appended, as --help and options.yaml print it.
std::string FullDoc(const OptionsVisitor::Spec& s) {
  std::string doc = s.doc;
  std::string rule = s.range.Text();
  if (s.choices) {
    rule = "one of";
    for (const auto& c : *s.choices) rule += " " + c;
  }
  if (!rule.empty()) doc += (doc.empty() ? "" : ", ") + rule;
  return doc;
}

// The shortest text that reads back as `x` ("0.05", not "0.050000000000000003").
std::string ShortestText(double x) {
  if (std::isnan(x)) return "nan";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

// The numbers a field holds, for its range test.
std::vector<double> Numbers(const double* v) { return {*v}; }
std::vector<double> Numbers(const int* v) { return {static_cast<double>(*v)}; }
std::vector<double> Numbers(const int64_t* v) { return {static_cast<double>(*v)}; }
std::vector<double> Numbers(const uint64_t* v) { return {static_cast<double>(*v)}; }
std::vector<double> Numbers(const std::vector<double>* v) { return *v; }
std::vector<double> Numbers(const Eigen::Vector3d* v) { return {(*v)[0], (*v)[1], (*v)[2]}; }

// The shortest text that reads back as the same double ("0.2", not yaml-cpp's "0.20000000000000001"),
// so that options files and --help show the values as written.
YAML::Node ToNode(double v) {
  if (!std::isfinite(v)) return YAML::Node(v);  // .inf, .nan as YAML spells them
  char text[32];
  const auto r = std::to_chars(text, text + sizeof(text), v);
  return YAML::Node(std::string(text, r.ptr));
}
YAML::Node ToNode(int v) { return YAML::Node(v); }
YAML::Node ToNode(int64_t v) { return YAML::Node(static_cast<long long>(v)); }
YAML::Node ToNode(uint64_t v) { return YAML::Node(static_cast<unsigned long long>(v)); }
YAML::Node ToNode(bool v) { return YAML::Node(v); }
YAML::Node ToNode(const std::string& v) { return YAML::Node(v); }
YAML::Node ToNode(const std::vector<double>& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (double x : v) n.push_back(ToNode(x));
  return n;
}
YAML::Node ToNode(const std::vector<std::string>& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (const auto& x : v) n.push_back(x);
  return n;
}
YAML::Node ToNode(const Eigen::Vector3d& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (int i = 0; i < 3; ++i) n.push_back(ToNode(v[i]));
  return n;
}

// Parses a YAML node into a field; throws std::runtime_error with the reason.
template <class T>
void FromNode(const YAML::Node& n, T* v) {
  try {
    *v = n.as<T>();
  } catch (const YAML::Exception&) {
    throw std::runtime_error("not a valid value");
  }
}
void FromNode(const YAML::Node& n, std::string* v) {
  // An empty flag value (`--split ''`, `--set fallback=`) or a bare `key:` in a file is the empty
  // string, not the "null" yaml-cpp would read.
  if (n.IsNull()) {
    v->clear();
    return;
  }
  FromNode<std::string>(n, v);
}
void FromNode(const YAML::Node& n, int64_t* v) {
  long long x;
  FromNode(n, &x);
  *v = x;
}
void FromNode(const YAML::Node& n, uint64_t* v) {
  unsigned long long x;
  FromNode(n, &x);
  *v = x;
}
void FromNode(const YAML::Node& n, Eigen::Vector3d* v) {
  std::vector<double> x;
  FromNode(n, &x);
  if (x.size() != 3) throw std::runtime_error("expected a list of 3 numbers");
  *v = Eigen::Vector3d(x[0], x[1], x[2]);
}

std::string YamlText(const YAML::Node& n) {
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

class Describer : public PathVisitor<Describer> {
 public:
  std::vector<OptionInfo> infos;
  template <class T>
  void Handle(const std::string& path, const Spec& s, T* v, const char* type) {
    OptionInfo info{path, type, YamlText(ToNode(*v)), FullDoc(s), s.range, {}};
    if (s.choices) info.choices = *s.choices;
    infos.push_back(std::move(info));
  }
};

// Reads fields from a flat map of dotted path -> node; records which paths were used. An enum's name
// outside its choices is an error here, where the file or flag that gave it is known.
class Reader : public PathVisitor<Reader> {
 public:
  explicit Reader(std::map<std::string, YAML::Node> values) : values_(std::move(values)) {}
  std::set<std::string> used;
  std::string error;

  template <class T>
  void Handle(const std::string& path, const Spec& s, T* v, const char* type) {
    auto it = values_.find(path);
    if (it == values_.end() || !error.empty()) return;
    used.insert(path);
    T parsed = *v;
    try {
      FromNode(it->second, &parsed);
    } catch (const std::exception& e) {
      error = "option '" + path + "': " + e.what() + " (expected " + type + ", got '" +
              YamlText(it->second) + "')";
      return;
    }
    if constexpr (std::is_same_v<T, std::string>) {
      if (s.choices && std::find(s.choices->begin(), s.choices->end(), parsed) == s.choices->end()) {
        error = "option '" + path + "': '" + parsed + "' is not " + FullDoc({"", "", {}, s.choices});
        return;
      }
    }
    *v = parsed;
  }

 private:
  std::map<std::string, YAML::Node> values_;
};

// Finds the first field outside its range or choices.
class RangeChecker : public PathVisitor<RangeChecker> {
 public:
  std::string error;
  template <class T>
  void Handle(const std::string& path, const Spec& s, T* v, const char*) {
    if (!error.empty()) return;
    if constexpr (std::is_same_v<T, std::string>) {
      if (s.choices && std::find(s.choices->begin(), s.choices->end(), *v) == s.choices->end())
        error = path + " must be " + FullDoc({"", "", {}, s.choices}) + " (got '" + *v + "')";
    } else if constexpr (!std::is_same_v<T, bool> && !std::is_same_v<T, std::vector<std::string>>) {
      for (double x : Numbers(v)) {
        if (s.range.Contains(x)) continue;
        const std::string rule = s.range.Text();
        error = path + " must be " + (rule.empty() ? std::string("a finite number") : rule) + " (got " +
                ShortestText(x) + ")";
        return;
      }
    }
  }
};

std::set<std::string> GroupPaths(const std::function<void(OptionsVisitor*)>& serialize) {
  Describer d;
  serialize(&d);
  std::set<std::string> groups;
  for (const auto& info : d.infos) {
    std::string path = info.key;
    for (auto dot = path.rfind('.'); dot != std::string::npos; dot = path.rfind('.')) {
      path = path.substr(0, dot);
      groups.insert(path);
    }
  }
  return groups;
}

// Flattens a YAML map into dotted paths, descending only into maps that are option groups, so a
// misspelt group name shows up as one unknown key. A key that is a list or a map (YAML's `? - a`) names
// no option: converting it threw yaml-cpp's own exception out of every options reader (fuzz_rig, 3
// bytes).
void Flatten(const YAML::Node& node, const std::string& prefix, const std::set<std::string>& groups,
             const std::string& context, std::map<std::string, YAML::Node>* out) {
  for (const auto& kv : node) {
    if (!kv.first.IsScalar())
      throw InputError(context, "a key " + std::string(prefix.empty() ? "" : "in '" + prefix + "' ") +
                                    "is a " + (kv.first.IsSequence() ? "list" : kv.first.IsMap() ? "map" : "null") +
                                    ", not an option name");
    const std::string path = prefix.empty() ? kv.first.Scalar() : prefix + "." + kv.first.Scalar();
    if (kv.second.IsMap() && groups.count(path)) {
      Flatten(kv.second, path, groups, context, out);
    } else {
      (*out)[path] = kv.second;
    }
  }
}

std::string KnownKeys(const std::function<void(OptionsVisitor*)>& serialize) {
  Describer d;
  serialize(&d);
  std::string keys;
  for (const auto& info : d.infos) keys += (keys.empty() ? "" : ", ") + info.key;
  return keys;
}

// Returns the reason the values could not be applied, or empty on success.
std::string ApplyValues(const std::map<std::string, YAML::Node>& values,
                        const std::function<void(OptionsVisitor*)>& serialize) {
  Reader reader(values);
  serialize(&reader);
  if (!reader.error.empty()) return reader.error;
  for (const auto& [path, node] : values) {
    if (!reader.used.count(path))
      return "unknown option '" + path + "' (known: " + KnownKeys(serialize) + ")";
  }
  return {};
}

void ReadYamlNode(const YAML::Node& root, const std::string& context,
                  const std::function<void(OptionsVisitor*)>& serialize) {
  if (root.IsNull()) return;  // an empty file sets nothing
  if (!root.IsMap()) throw InputError(context, "options must be a YAML map of key: value");
  std::map<std::string, YAML::Node> values;
  Flatten(root, "", GroupPaths(serialize), context, &values);
  if (auto why = ApplyValues(values, serialize); !why.empty()) throw InputError(context, why);
}

class Writer : public PathVisitor<Writer> {
 public:
  YAML::Emitter out;
  Writer() { out << YAML::BeginMap; }

  // yaml-cpp writes a comment where it is emitted, at the end of the current line: after the value,
  // so that each key's documentation sits on its own line ("voxel_m: 0.002  # voxel edge (m), > 0").
  template <class T>
  void Handle(const std::string& path, const Spec& s, T* v, const char*) {
    out << YAML::Key << path.substr(path.rfind('.') + 1) << YAML::Value;
    const YAML::Node n = ToNode(*v);
    if (n.IsSequence()) out << YAML::Flow;
    out << n << YAML::Comment(FullDoc(s));
  }
  void Group(const std::string& path, const char* doc) {
    out << YAML::Key << path.substr(path.rfind('.') + 1) << YAML::Value << YAML::Comment(doc)
        << YAML::BeginMap;
  }
  void GroupEnd() { out << YAML::EndMap; }
};

}  // namespace

namespace internal {

std::vector<OptionInfo> Describe(const std::function<void(OptionsVisitor*)>& serialize) {
  Describer d;
  serialize(&d);
  return d.infos;
}

void ReadYamlFile(const std::filesystem::path& file,
                  const std::function<void(OptionsVisitor*)>& serialize) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::BadFile&) {
    throw InputError(file, "cannot open options file");
  } catch (const YAML::Exception& e) {
    throw InputError(file, std::string("malformed YAML: ") + e.what());
  }
  ReadYamlNode(root, file.string(), serialize);
}

void ReadYamlText(const std::string& text, const std::string& context,
                  const std::function<void(OptionsVisitor*)>& serialize) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(context, std::string("malformed YAML: ") + e.what());
  }
  ReadYamlNode(root, context, serialize);
}

void ApplyOverrides(const std::map<std::string, std::string>& key_values,
                    const std::function<void(OptionsVisitor*)>& serialize) {
  std::map<std::string, YAML::Node> values;
  for (const auto& [key, text] : key_values) {
    try {
      values[key] = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      throw UsageError("option '" + key + "': cannot parse '" + text + "'");
    }
  }
  if (auto why = ApplyValues(values, serialize); !why.empty()) throw UsageError(why);
}

std::string CheckRanges(const std::function<void(OptionsVisitor*)>& serialize) {
  RangeChecker c;
  serialize(&c);
  return c.error;
}

std::string ToYaml(const std::function<void(OptionsVisitor*)>& serialize) {
  Writer w;
  serialize(&w);
  w.out << YAML::EndMap;
  return std::string(w.out.c_str()) + "\n";
}

}  // namespace internal
}  // namespace gf
