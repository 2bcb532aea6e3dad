#include "common/check.h"

#include <algorithm>
#include <cstring>

namespace bbc {

std::string OneLine(const std::string& text) {
  constexpr size_t kMaxLength = 2000;
  std::string out;
  out.reserve(std::min(text.size(), kMaxLength + 8));
  for (const char c : text) {
    if (out.size() >= kMaxLength) {
      out += "…";
      break;
    }
    const unsigned char u = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (u < 0x20 && c != '\t') {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[u >> 4];
      out += hex[u & 15];
    } else {
      out += c;
    }
  }
  return out;
}

Error::Error(const std::string& message) : std::runtime_error(OneLine(message)) {}

}  // namespace bbc

namespace bbc::internal {

CheckMessage::CheckMessage(const char* file, int line, const std::string& what) {
  if (file != nullptr) {
    const char* slash = std::strrchr(file, '/');
    stream_ << (slash ? slash + 1 : file) << ":" << line << ": " << what;
  } else {
    // BBC_THROW: the user's text is the whole message, without a ": " prefix.
    stream_ << what;
    has_user_text_ = true;
  }
}

void Thrower::operator&(const CheckMessage& message) const { throw Error(message.str()); }

}  // namespace bbc::internal
