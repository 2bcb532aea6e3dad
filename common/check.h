#pragma once

// Throwing checks for broken contracts (docs/design.md, "Architecture", tier 1). A failed check throws
// bbc::Error carrying the file, line, the expression and, for the comparison forms,
// both values:
//
//   BBC_CHECK_EQ(bases.size(), num_bases) << "bases of keyframe " << id;
//   -> "camera.cc:42: check failed: bases.size() == num_bases (3 vs. 4): bases of keyframe 7"

#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace bbc {

// The one exception type of the project. The CLI prints what() as one line: the message is
// made one line here (control characters from echoed input, e.g. a key read from a corrupt
// file, become \n / \xHH escapes; beyond 2000 characters it is cut with "…"), so no caller can
// break that promise (docs/reliability.md).
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message);
  explicit Error(const char* message) : Error(std::string(message)) {}
};

// `text` as it appears in an Error message (see Error).
std::string OneLine(const std::string& text);

namespace internal {

// Collects the message of a failed check.
class CheckMessage {
 public:
  CheckMessage(const char* file, int line, const std::string& what);
  template <class T>
  CheckMessage& operator<<(const T& value) {
    if (!has_user_text_) {
      stream_ << ": ";
      has_user_text_ = true;
    }
    stream_ << value;
    return *this;
  }
  std::string str() const { return stream_.str(); }

 private:
  std::ostringstream stream_;
  bool has_user_text_ = false;
};

// `Thrower() & message` throws; `&` binds looser than `<<`, so the user's stream
// is complete before the throw.
struct Thrower {
  [[noreturn]] void operator&(const CheckMessage& message) const;
};

// Compares integers of mixed signedness by value, everything else with the operator.
template <class A, class B>
constexpr bool SafeLess(const A& a, const B& b) {
  if constexpr (std::is_integral_v<A> && std::is_integral_v<B> &&
                std::is_signed_v<A> != std::is_signed_v<B>) {
    if constexpr (std::is_signed_v<A>) {
      return a < 0 || static_cast<std::make_unsigned_t<A>>(a) < b;
    } else {
      return b >= 0 && a < static_cast<std::make_unsigned_t<B>>(b);
    }
  } else {
    return a < b;
  }
}
template <class A, class B>
constexpr bool SafeEqual(const A& a, const B& b) {
  if constexpr (std::is_integral_v<A> && std::is_integral_v<B>) {
    return !SafeLess(a, b) && !SafeLess(b, a);
  } else {
    return a == b;
  }
}

template <class T>
void StreamValue(std::ostream& os, const T& value) {
  if constexpr (std::is_same_v<T, char> || std::is_same_v<T, signed char> ||
                std::is_same_v<T, unsigned char>) {
    os << static_cast<int>(value);
  } else {
    os << value;
  }
}

// Returns nullptr when `ok`, else "expr (a vs. b)".
template <class A, class B>
std::unique_ptr<std::string> CheckOpMessage(bool ok, const A& a, const B& b, const char* expr) {
  if (ok) return nullptr;
  std::ostringstream s;
  s << expr << " (";
  StreamValue(s, a);
  s << " vs. ";
  StreamValue(s, b);
  s << ")";
  return std::make_unique<std::string>(s.str());
}

}  // namespace internal
}  // namespace bbc

#define BBC_CHECK(condition)                                                   \
  while (!(condition))                                                         \
  ::bbc::internal::Thrower() &                                                 \
      ::bbc::internal::CheckMessage(__FILE__, __LINE__, "check failed: " #condition)

#define BBC_CHECK_OP_(pred, a, b, op_text)                                            \
  while (auto bbc_check_text_ = ::bbc::internal::CheckOpMessage(                       \
             pred, (a), (b), #a " " op_text " " #b))                                    \
  ::bbc::internal::Thrower() &                                                         \
      ::bbc::internal::CheckMessage(__FILE__, __LINE__, "check failed: " + *bbc_check_text_)

#define BBC_CHECK_EQ(a, b) BBC_CHECK_OP_(::bbc::internal::SafeEqual((a), (b)), a, b, "==")
#define BBC_CHECK_NE(a, b) BBC_CHECK_OP_(!::bbc::internal::SafeEqual((a), (b)), a, b, "!=")
#define BBC_CHECK_LT(a, b) BBC_CHECK_OP_(::bbc::internal::SafeLess((a), (b)), a, b, "<")
#define BBC_CHECK_LE(a, b) BBC_CHECK_OP_(!::bbc::internal::SafeLess((b), (a)), a, b, "<=")
#define BBC_CHECK_GT(a, b) BBC_CHECK_OP_(::bbc::internal::SafeLess((b), (a)), a, b, ">")
#define BBC_CHECK_GE(a, b) BBC_CHECK_OP_(!::bbc::internal::SafeLess((a), (b)), a, b, ">=")

// Throws bbc::Error with a message built by streaming: BBC_THROW() << "file " << path;
#define BBC_THROW() ::bbc::internal::Thrower() & ::bbc::internal::CheckMessage(nullptr, 0, "")
