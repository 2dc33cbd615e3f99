#include "core/options.h"

#include <yaml-cpp/yaml.h>

#include <set>
#include <sstream>

#include "core/error.h"

namespace gf {
namespace {

std::string Join(const std::vector<std::string>& prefix, const char* key) {
  std::string path;
  for (const auto& p : prefix) path += p + ".";
  return path + key;
}

// Shared traversal: subclasses see each field with its full dotted key.
class PathVisitor : public OptionsVisitor {
 public:
  void Visit(const char* k, double* v, const char* d) override { Field(Join(prefix_, k), v, "float", d); }
  void Visit(const char* k, int* v, const char* d) override { Field(Join(prefix_, k), v, "int", d); }
  void Visit(const char* k, int64_t* v, const char* d) override { Field(Join(prefix_, k), v, "int", d); }
  void Visit(const char* k, uint64_t* v, const char* d) override { Field(Join(prefix_, k), v, "uint", d); }
  void Visit(const char* k, bool* v, const char* d) override { Field(Join(prefix_, k), v, "bool", d); }
  void Visit(const char* k, std::string* v, const char* d) override { Field(Join(prefix_, k), v, "string", d); }
  void Visit(const char* k, std::vector<double>* v, const char* d) override {
    Field(Join(prefix_, k), v, "list of floats", d);
  }
  void Visit(const char* k, std::vector<std::string>* v, const char* d) override {
    Field(Join(prefix_, k), v, "list of strings", d);
  }
  void Visit(const char* k, Eigen::Vector3d* v, const char* d) override {
    Field(Join(prefix_, k), v, "[x, y, z]", d);
  }
  using OptionsVisitor::Visit;

 protected:
  void BeginGroup(const char* key, const char* doc) override {
    groups_.insert(Join(prefix_, key));
    Group(Join(prefix_, key), doc);
    prefix_.push_back(key);
  }
  void EndGroup() override {
    prefix_.pop_back();
    GroupEnd();
  }
  virtual void Group(const std::string&, const char*) {}
  virtual void GroupEnd() {}
  // One generic hook per field; `T` is one of the types above.
  virtual void Field(const std::string& path, double* v, const char* type, const char* doc) = 0;
  virtual void Field(const std::string& path, int* v, const char* type, const char* doc) = 0;
  virtual void Field(const std::string& path, int64_t* v, const char* type, const char* doc) = 0;
  virtual void Field(const std::string& path, uint64_t* v, const char* type, const char* doc) = 0;
  virtual void Field(const std::string& path, bool* v, const char* type, const char* doc) = 0;
  virtual void Field(const std::string& path, std::string* v, const char* type, const char* doc) = 0;
  virtual void Field(const std::string& path, std::vector<double>* v, const char* type, const char* doc) = 0;
  virtual void Field(const std::string& path, std::vector<std::string>* v, const char* type, const char* doc) = 0;
  virtual void Field(const std::string& path, Eigen::Vector3d* v, const char* type, const char* doc) = 0;

  std::vector<std::string> prefix_;
  std::set<std::string> groups_;
};

YAML::Node ToNode(double v) { return YAML::Node(v); }
YAML::Node ToNode(int v) { return YAML::Node(v); }
YAML::Node ToNode(int64_t v) { return YAML::Node(static_cast<long long>(v)); }
YAML::Node ToNode(uint64_t v) { return YAML::Node(static_cast<unsigned long long>(v)); }
YAML::Node ToNode(bool v) { return YAML::Node(v); }
YAML::Node ToNode(const std::string& v) { return YAML::Node(v); }
YAML::Node ToNode(const std::vector<double>& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (double x : v) n.push_back(x);
  return n;
}
YAML::Node ToNode(const std::vector<std::string>& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (const auto& x : v) n.push_back(x);
  return n;
}
YAML::Node ToNode(const Eigen::Vector3d& v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (int i = 0; i < 3; ++i) n.push_back(v[i]);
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

class Describer : public PathVisitor {
 public:
  std::vector<OptionInfo> infos;

 protected:
  template <class T>
  void Add(const std::string& path, T* v, const char* type, const char* doc) {
    infos.push_back({path, type, YamlText(ToNode(*v)), doc});
  }
  void Field(const std::string& p, double* v, const char* t, const char* d) override { Add(p, v, t, d); }
  void Field(const std::string& p, int* v, const char* t, const char* d) override { Add(p, v, t, d); }
  void Field(const std::string& p, int64_t* v, const char* t, const char* d) override { Add(p, v, t, d); }
  void Field(const std::string& p, uint64_t* v, const char* t, const char* d) override { Add(p, v, t, d); }
  void Field(const std::string& p, bool* v, const char* t, const char* d) override { Add(p, v, t, d); }
  void Field(const std::string& p, std::string* v, const char* t, const char* d) override { Add(p, v, t, d); }
  void Field(const std::string& p, std::vector<double>* v, const char* t, const char* d) override { Add(p, v, t, d); }
  void Field(const std::string& p, std::vector<std::string>* v, const char* t, const char* d) override { Add(p, v, t, d); }
  void Field(const std::string& p, Eigen::Vector3d* v, const char* t, const char* d) override { Add(p, v, t, d); }
};

// Reads fields from a flat map of dotted path -> node; records which paths were used.
class Reader : public PathVisitor {
 public:
  Reader(std::map<std::string, YAML::Node> values, std::string context)
      : values_(std::move(values)), context_(std::move(context)) {}
  std::set<std::string> used;
  const std::set<std::string>& groups() const { return groups_; }
  std::string error;

 protected:
  template <class T>
  void Read(const std::string& path, T* v, const char* type) {
    auto it = values_.find(path);
    if (it == values_.end() || !error.empty()) return;
    used.insert(path);
    try {
      FromNode(it->second, v);
    } catch (const std::exception& e) {
      error = "option '" + path + "': " + e.what() + " (expected " + type + ", got '" +
              YamlText(it->second) + "')";
    }
  }
  void Field(const std::string& p, double* v, const char* t, const char*) override { Read(p, v, t); }
  void Field(const std::string& p, int* v, const char* t, const char*) override { Read(p, v, t); }
  void Field(const std::string& p, int64_t* v, const char* t, const char*) override { Read(p, v, t); }
  void Field(const std::string& p, uint64_t* v, const char* t, const char*) override { Read(p, v, t); }
  void Field(const std::string& p, bool* v, const char* t, const char*) override { Read(p, v, t); }
  void Field(const std::string& p, std::string* v, const char* t, const char*) override { Read(p, v, t); }
  void Field(const std::string& p, std::vector<double>* v, const char* t, const char*) override { Read(p, v, t); }
  void Field(const std::string& p, std::vector<std::string>* v, const char* t, const char*) override { Read(p, v, t); }
  void Field(const std::string& p, Eigen::Vector3d* v, const char* t, const char*) override { Read(p, v, t); }

 private:
  std::map<std::string, YAML::Node> values_;
  std::string context_;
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
// misspelt group name shows up as one unknown key.
void Flatten(const YAML::Node& node, const std::string& prefix, const std::set<std::string>& groups,
             std::map<std::string, YAML::Node>* out) {
  for (const auto& kv : node) {
    const std::string path = prefix.empty() ? kv.first.as<std::string>()
                                            : prefix + "." + kv.first.as<std::string>();
    if (kv.second.IsMap() && groups.count(path)) {
      Flatten(kv.second, path, groups, out);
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
  Reader reader(values, "");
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
  Flatten(root, "", GroupPaths(serialize), &values);
  if (auto why = ApplyValues(values, serialize); !why.empty()) throw InputError(context, why);
}

class Writer : public PathVisitor {
 public:
  YAML::Emitter out;
  Writer() { out << YAML::BeginMap; }

 protected:
  template <class T>
  void Write(const std::string& path, T* v, const char* doc) {
    out << YAML::Comment(doc) << YAML::Key << path.substr(path.rfind('.') + 1) << YAML::Value;
    const YAML::Node n = ToNode(*v);
    if (n.IsSequence()) out << YAML::Flow;
    out << n;
  }
  void Group(const std::string& path, const char* doc) override {
    out << YAML::Comment(doc) << YAML::Key << path.substr(path.rfind('.') + 1) << YAML::Value
        << YAML::BeginMap;
  }
  void GroupEnd() override { out << YAML::EndMap; }
  void Field(const std::string& p, double* v, const char*, const char* d) override { Write(p, v, d); }
  void Field(const std::string& p, int* v, const char*, const char* d) override { Write(p, v, d); }
  void Field(const std::string& p, int64_t* v, const char*, const char* d) override { Write(p, v, d); }
  void Field(const std::string& p, uint64_t* v, const char*, const char* d) override { Write(p, v, d); }
  void Field(const std::string& p, bool* v, const char*, const char* d) override { Write(p, v, d); }
  void Field(const std::string& p, std::string* v, const char*, const char* d) override { Write(p, v, d); }
  void Field(const std::string& p, std::vector<double>* v, const char*, const char* d) override { Write(p, v, d); }
  void Field(const std::string& p, std::vector<std::string>* v, const char*, const char* d) override { Write(p, v, d); }
  void Field(const std::string& p, Eigen::Vector3d* v, const char*, const char* d) override { Write(p, v, d); }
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

std::string ToYaml(const std::function<void(OptionsVisitor*)>& serialize) {
  Writer w;
  serialize(&w);
  w.out << YAML::EndMap;
  return std::string(w.out.c_str()) + "\n";
}

}  // namespace internal
}  // namespace gf
