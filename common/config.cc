#include "common/config.h"

#include <filesystem>
#include <fstream>
#include <iterator>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "common/check.h"

namespace bbc {
namespace {

std::string Join(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

// Where each leaf key of the merged tree came from ("cfg.yaml:12" or "--set a.b=1").
using Origins = std::map<std::string, std::string>;

// A mapping key as a name; YAML's complex keys ("? [a, b]: 1") and null keys are an error
// (found by fuzz_config, docs/reliability.md: yaml-cpp's BadConversion escaped).
std::string KeyName(const YAML::Node& key, const std::string& where) {
  if (!key.IsScalar()) {
    BBC_THROW() << where << ":" << key.Mark().line + 1 << ": keys must be plain names, not "
                << (key.IsMap() ? "a map" : key.IsSequence() ? "a list" : "empty");
  }
  return key.Scalar();
}

void RecordOrigins(const YAML::Node& node, const std::string& prefix, const std::string& file,
                   Origins& origins) {
  if (node.IsMap()) {
    for (const auto& item : node) {
      const std::string key = Join(prefix, KeyName(item.first, file));
      const std::string here = file + ":" + std::to_string(item.first.Mark().line + 1);
      // yaml-cpp keeps both entries of a repeated key and reads the first: a silent mistake.
      const auto seen = origins.find(key);
      if (seen != origins.end()) BBC_THROW() << here << ": key '" << key << "' given twice (first at " << seen->second << ")";
      origins[key] = here;
      RecordOrigins(item.second, key, file, origins);
    }
  }
}

std::string OriginOf(const Origins& origins, const std::string& key) {
  const auto it = origins.find(key);
  return it == origins.end() ? std::string("config") : it->second;
}

// Pass 1: which keys exist, and which of them are sections.
class KeyCollector : public OptionsVisitor {
 public:
  std::set<std::string> fields, sections;
  void Field(const char* key, bool&) override { Add(key); }
  void Field(const char* key, int&) override { Add(key); }
  void Field(const char* key, double&) override { Add(key); }
  void Field(const char* key, std::string&) override { Add(key); }
  void Field(const char* key, std::vector<double>&) override { Add(key); }
  void Field(const char* key, std::vector<int>&) override { Add(key); }

 protected:
  void BeginSection(const char* key) override {
    prefix_.push_back(Join(prefix_.empty() ? "" : prefix_.back(), key));
    sections.insert(prefix_.back());
  }
  void EndSection() override { prefix_.pop_back(); }

 private:
  void Add(const char* key) { fields.insert(Join(prefix_.empty() ? "" : prefix_.back(), key)); }
  std::vector<std::string> prefix_;
};

void CheckKnownKeys(const YAML::Node& node, const std::string& prefix, const KeyCollector& known,
                    const Origins& origins) {
  for (const auto& item : node) {
    const std::string key = Join(prefix, KeyName(item.first, "config"));
    if (known.sections.count(key)) {
      if (!item.second.IsMap() && !item.second.IsNull()) {
        BBC_THROW() << OriginOf(origins, key) << ": '" << key << "' is a section and needs keys";
      }
      if (item.second.IsMap()) CheckKnownKeys(item.second, key, known, origins);
    } else if (!known.fields.count(key)) {
      BBC_THROW() << OriginOf(origins, key) << ": unknown key '" << key << "'";
    }
  }
}

// Pass 2: reads the values.
class YamlReader : public OptionsVisitor {
 public:
  YamlReader(const YAML::Node& root, const Origins& origins) : origins_(origins) {
    stack_.push_back({root, ""});
  }
  void Field(const char* key, bool& value) override {
    Read(key, "true or false", [&](const YAML::Node& n) { value = n.as<bool>(); });
  }
  void Field(const char* key, int& value) override {
    Read(key, "an integer", [&](const YAML::Node& n) { value = n.as<int>(); });
  }
  void Field(const char* key, double& value) override {
    Read(key, "a number", [&](const YAML::Node& n) { value = n.as<double>(); });
  }
  void Field(const char* key, std::string& value) override {
    Read(key, "a string", [&](const YAML::Node& n) { value = n.as<std::string>(); });
  }
  void Field(const char* key, std::vector<double>& value) override { ReadList(key, "numbers", value); }
  void Field(const char* key, std::vector<int>& value) override { ReadList(key, "integers", value); }

 protected:
  void BeginSection(const char* key) override {
    YAML::Node node = Lookup(key);
    stack_.push_back({node && node.IsMap() ? node : YAML::Node(), Join(stack_.back().prefix, key)});
  }
  void EndSection() override { stack_.pop_back(); }

 private:
  struct Frame {
    YAML::Node node;
    std::string prefix;
  };

  YAML::Node Lookup(const char* key) const {
    const YAML::Node& map = stack_.back().node;
    if (!map || !map.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node found = map[key];
    if (!found.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    return found;
  }

  template <class T>
  void ReadList(const char* key, const char* what, std::vector<T>& value) {
    const YAML::Node node = Lookup(key);
    if (!node) return;
    const std::string full = Join(stack_.back().prefix, key);
    std::vector<T> out;
    try {
      if (node.IsScalar() && (node.Scalar().empty() || node.Scalar().find_first_of(" \t") != std::string::npos)) {
        // The older form of a list: one string of space-separated values ("" = empty), as
        // configs stored in models and checkpoints before data.intrinsics became a list hold
        // (a single value without a space is not a list: an error, as before).
        std::istringstream words(node.Scalar());
        for (std::string word; words >> word;) {
          const YAML::Node item = YAML::Load(word);
          if (!item.IsScalar()) throw YAML::BadConversion(node.Mark());
          out.push_back(item.as<T>());
        }
      } else {
        if (!node.IsSequence()) throw YAML::BadConversion(node.Mark());
        for (const auto& item : node) {
          if (!item.IsScalar()) throw YAML::BadConversion(item.Mark());
          out.push_back(item.as<T>());
        }
      }
    } catch (const YAML::Exception&) {
      BBC_THROW() << OriginOf(origins_, full) << ": " << full << ": expected a list of " << what;
    }
    value = out;
  }

  template <class Fn>
  void Read(const char* key, const char* expected, Fn&& assign) {
    const YAML::Node node = Lookup(key);
    if (!node.IsDefined()) return;
    const std::string full = Join(stack_.back().prefix, key);
    try {
      if (!node.IsScalar()) throw YAML::BadConversion(node.Mark());
      assign(node);
    } catch (const YAML::BadConversion&) {
      const std::string text = node.IsScalar() ? node.Scalar() : std::string("a non-scalar value");
      BBC_THROW() << OriginOf(origins_, full) << ": " << full << ": expected " << expected
                  << ", got '" << text << "'";
    }
  }

  std::vector<Frame> stack_;
  const Origins& origins_;
};

void ApplyOverride(YAML::Node& root, const std::string& assignment, Origins& origins) {
  const std::string origin = "--set " + assignment;
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    BBC_THROW() << origin << ": expected key=value (e.g. train.learning_rate=1e-4)";
  }
  const std::string key = assignment.substr(0, eq);
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t dot = key.find('.', start);
    parts.push_back(key.substr(start, dot - start));
    if (parts.back().empty()) BBC_THROW() << origin << ": empty key segment in '" << key << "'";
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    BBC_THROW() << origin << ": cannot parse the value: " << e.msg;
  }
  YAML::Node current = root;
  std::string path;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    path = Join(path, parts[i]);
    YAML::Node child = current[parts[i]];
    if (!child.IsMap()) {
      current[parts[i]] = YAML::Node(YAML::NodeType::Map);
      child = current[parts[i]];
    }
    origins[path] = origin;
    current.reset(child);
  }
  current[parts.back()] = value;
  origins[key] = origin;
}

std::string FormatDouble(double v) {
  char buffer[40];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof(buffer), "%.*g", precision, v);
    if (std::strtod(buffer, nullptr) == v) break;
  }
  std::string s = buffer;
  // Keep it a float in YAML ("1" would read back fine, but "1.0" says what it is).
  if (std::isfinite(v) && s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

class YamlWriter : public OptionsVisitor {
 public:
  YAML::Emitter out;
  YamlWriter() { out << YAML::BeginMap; }
  void Field(const char* key, bool& v) override { out << YAML::Key << key << YAML::Value << v; }
  void Field(const char* key, int& v) override { out << YAML::Key << key << YAML::Value << v; }
  void Field(const char* key, double& v) override {
    out << YAML::Key << key << YAML::Value << FormatDouble(v);
  }
  void Field(const char* key, std::string& v) override {
    out << YAML::Key << key << YAML::Value << YAML::DoubleQuoted << v;
  }
  void Field(const char* key, std::vector<double>& v) override {
    out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (double x : v) out << FormatDouble(x);
    out << YAML::EndSeq;
  }
  void Field(const char* key, std::vector<int>& v) override {
    out << YAML::Key << key << YAML::Value << YAML::Flow << v;
  }

 protected:
  void BeginSection(const char* key) override {
    out << YAML::Key << key << YAML::Value << YAML::BeginMap;
  }
  void EndSection() override { out << YAML::EndMap; }
};

class JsonWriter : public OptionsVisitor {
 public:
  Json root = Json::object();
  JsonWriter() { stack_.push_back(&root); }
  void Field(const char* key, bool& v) override { (*stack_.back())[key] = v; }
  void Field(const char* key, int& v) override { (*stack_.back())[key] = v; }
  void Field(const char* key, double& v) override { (*stack_.back())[key] = v; }
  void Field(const char* key, std::string& v) override { (*stack_.back())[key] = v; }
  void Field(const char* key, std::vector<double>& v) override { (*stack_.back())[key] = v; }
  void Field(const char* key, std::vector<int>& v) override { (*stack_.back())[key] = v; }

 protected:
  void BeginSection(const char* key) override {
    Json& child = (*stack_.back())[key];
    child = Json::object();
    stack_.push_back(&child);
  }
  void EndSection() override { stack_.pop_back(); }

 private:
  std::vector<Json*> stack_;
};

}  // namespace

namespace {

void LoadParsed(YAML::Node root, Origins origins, const std::string& source,
                const std::vector<std::string>& overrides, const VisitFn& visit) {
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) BBC_THROW() << source << ": a config file must be a map of sections";
  if (!source.empty()) RecordOrigins(root, "", source, origins);
  for (const std::string& assignment : overrides) ApplyOverride(root, assignment, origins);
  KeyCollector known;
  visit(known);
  CheckKnownKeys(root, "", known, origins);
  YamlReader reader(root, origins);
  visit(reader);
}

}  // namespace

void LoadOptions(const std::string& path, const std::vector<std::string>& overrides,
                 const VisitFn& visit) {
  YAML::Node root(YAML::NodeType::Map);
  if (!path.empty()) {
    if (std::filesystem::is_directory(path)) BBC_THROW() << path << ": is a folder, not a config file";
    std::ifstream in(path, std::ios::binary);
    if (!in) BBC_THROW() << path << ": cannot open config file";
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // A UTF-8 byte-order mark (what some editors write first) is not part of the YAML.
    if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);
    try {
      root = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      BBC_THROW() << path << ":" << e.mark.line + 1 << ": YAML syntax error: " << e.msg;
    }
  }
  LoadParsed(root, {}, path, overrides, visit);
}

namespace {

YAML::Node ParseText(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    BBC_THROW() << source << ":" << e.mark.line + 1 << ": YAML syntax error: " << e.msg;
  }
}

}  // namespace

void LoadOptionsFromText(const std::string& text, const std::string& source,
                         const std::vector<std::string>& overrides, const VisitFn& visit) {
  LoadParsed(ParseText(text, source), {}, source, overrides, visit);
}

void LoadOptionsSubsetFromText(const std::string& text, const std::string& source, const VisitFn& visit) {
  const YAML::Node parsed = ParseText(text, source);
  if (!parsed.IsMap()) {
    LoadParsed(parsed, {}, source, {}, visit);  // the usual message
    return;
  }
  KeyCollector known;
  visit(known);
  YAML::Node subset(YAML::NodeType::Map);
  for (const auto& item : parsed) {
    const std::string key = KeyName(item.first, source);
    if (known.sections.count(key) || known.fields.count(key)) subset[key] = item.second;
  }
  LoadParsed(subset, {}, source, {}, visit);
}

std::optional<std::string> ConfigScalar(const std::string& text, const std::string& source, const std::string& key) {
  YAML::Node node = ParseText(text, source);
  size_t begin = 0;
  for (;;) {
    const size_t dot = key.find('.', begin);
    const std::string part = key.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin);
    if (!node.IsMap()) return std::nullopt;
    node = node[part];
    if (!node.IsDefined() || node.IsNull()) return std::nullopt;
    if (dot == std::string::npos) break;
    begin = dot + 1;
  }
  if (!node.IsScalar()) BBC_THROW() << source << ": " << key << " is not a single value";
  return node.Scalar();
}

std::string OptionsToYaml(const VisitFn& visit) {
  YamlWriter writer;
  visit(writer);
  writer.out << YAML::EndMap;
  return std::string(writer.out.c_str()) + "\n";
}

Json OptionsToJson(const VisitFn& visit) {
  JsonWriter writer;
  visit(writer);
  return writer.root;
}

}  // namespace bbc
