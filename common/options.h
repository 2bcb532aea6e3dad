#pragma once

// Options structs describe their fields once, in a Visit() method, so that one generic
// reader (YAML + --set overrides), writer (YAML, JSON) and validator serve all of them:
//
//   struct SynthOptions {
//     // Number of scenes to generate.
//     int scenes = 4;
//     void Visit(OptionsVisitor& v) { v.Field("scenes", scenes); }
//     std::string Validate() const {  // "scenes = 0: must be > 0"; the holder adds "synth."
//       return Validator("").Positive("scenes", scenes).message();
//     }
//   };

#include <initializer_list>
#include <sstream>
#include <string>
#include <vector>

namespace bbc {

class OptionsVisitor {
 public:
  virtual ~OptionsVisitor() = default;
  virtual void Field(const char* key, bool& value) = 0;
  virtual void Field(const char* key, int& value) = 0;
  virtual void Field(const char* key, double& value) = 0;
  virtual void Field(const char* key, std::string& value) = 0;
  virtual void Field(const char* key, std::vector<double>& value) = 0;
  virtual void Field(const char* key, std::vector<int>& value) = 0;

  // A nested section "key:" holding another Options struct.
  template <class T>
  void Section(const char* key, T& options) {
    BeginSection(key);
    options.Visit(*this);
    EndSection();
  }

 protected:
  virtual void BeginSection(const char* key) = 0;
  virtual void EndSection() = 0;
};

// The one prefix rule (docs/design.md, "Build"): an options struct's Validate() names its
// keys bare ("window = 1: must be >= 2"); whoever holds it adds its section's name, a parent
// struct with Section() and a caller validating one section alone with InSection(), so that a
// config's messages name the full path (`slam.optimizer.window = 1: …`). A class that
// validates the options it is given names the struct instead (`OptimizerOptions: window …`).
std::string InSection(const std::string& section, const std::string& message);

// Collects the first violated rule as "prefix.key = value: must be …" (prefix "" for bare keys).
class Validator {
 public:
  explicit Validator(std::string prefix) : prefix_(std::move(prefix)) {}

  template <class T>
  Validator& Positive(const char* key, T value) {
    if (!(value > 0)) Fail(key, value, "must be > 0");
    return *this;
  }
  template <class T>
  Validator& AtLeast(const char* key, T value, T lower) {
    if (!(value >= lower)) Fail(key, value, "must be >= " + ToText(lower));
    return *this;
  }
  template <class T>
  Validator& InRange(const char* key, T value, T lower, T upper) {
    if (!(value >= lower && value <= upper)) {
      Fail(key, value, "must be in [" + ToText(lower) + ", " + ToText(upper) + "]");
    }
    return *this;
  }
  Validator& OneOf(const char* key, const std::string& value,
                   std::initializer_list<const char*> choices);
  // A free-form rule: fails with `rule` when `ok` is false.
  template <class T>
  Validator& Require(bool ok, const char* key, T value, const std::string& rule) {
    if (!ok) Fail(key, value, rule);
    return *this;
  }
  // A [min, max] pair: two finite values with lower <= min <= max <= upper.
  template <class T>
  Validator& Interval(const char* key, const std::vector<T>& value, T lower, T upper) {
    std::string text = "[";
    for (size_t i = 0; i < value.size(); ++i) text += (i ? ", " : "") + ToText(value[i]);
    text += "]";
    const bool ok = value.size() == 2 && value[0] >= lower && value[0] <= value[1] && value[1] <= upper;
    if (!ok) Fail(key, text, "must be [min, max] with " + ToText(lower) + " <= min <= max <= " + ToText(upper));
    return *this;
  }
  // Adds the message of a Validate() at this struct's own level ("" = valid), e.g. a base's.
  Validator& Merge(const std::string& message);
  // Adds the message of a nested struct's Validate() held under `key` (prefixed "key.").
  Validator& Section(const char* key, const std::string& message);

  const std::string& message() const { return message_; }

 private:
  template <class T>
  static std::string ToText(const T& value) {
    std::ostringstream s;
    s << value;
    return s.str();
  }
  template <class T>
  void Fail(const char* key, const T& value, const std::string& rule) {
    if (!message_.empty()) return;
    message_ = (prefix_.empty() ? "" : prefix_ + ".") + key + " = " + ToText(value) + ": " + rule;
  }

  std::string prefix_;
  std::string message_;
};

}  // namespace bbc
