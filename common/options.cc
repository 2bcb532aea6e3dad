#include "common/options.h"

namespace bbc {

Validator& Validator::OneOf(const char* key, const std::string& value,
                            std::initializer_list<const char*> choices) {
  std::string list;
  for (const char* c : choices) {
    if (value == c) return *this;
    list += (list.empty() ? "" : ", ") + std::string(c);
  }
  Fail(key, "'" + value + "'", "must be one of " + list);
  return *this;
}

Validator& Validator::Merge(const std::string& message) {
  if (message_.empty()) message_ = message;
  return *this;
}

Validator& Validator::Section(const char* key, const std::string& message) {
  return Merge(message.empty() ? message : InSection(prefix_.empty() ? key : prefix_ + "." + key, message));
}

std::string InSection(const std::string& section, const std::string& message) {
  return message.empty() ? message : section + "." + message;
}

}  // namespace bbc
