#pragma once

// Helpers shared by the test binaries.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "common/check.h"

namespace bbc::testing_support {

// <TempDir>/<name>, removed first (so a rerun starts clean) and created when `create`.
inline std::string FreshDir(const std::string& name, bool create = true) {
  namespace fs = std::filesystem;
  const std::string path = (fs::path(testing::TempDir()) / name).lexically_normal().string();
  fs::remove_all(path);
  if (create) fs::create_directories(path);
  return path;
}

// Entries directly inside `folder`.
inline size_t CountEntries(const std::string& folder) {
  size_t n = 0;
  for (auto it = std::filesystem::directory_iterator(folder); it != std::filesystem::directory_iterator(); ++it) ++n;
  return n;
}

// The message of the bbc::Error that `f()` throws; "" when it returns. Any other exception
// escapes (and fails the test): bad input must end in our one-line error (docs/reliability.md).
template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const ::bbc::Error& e) {
    return e.what();
  }
  return "";
}

// EXPECT_TRUE(ThrowsErrorWith([&] { ... }, "part")): `f()` throws a bbc::Error whose message
// contains `part`; a failure prints the message that came instead.
template <class F>
::testing::AssertionResult ThrowsErrorWith(F&& f, const std::string& part) {
  try {
    f();
  } catch (const ::bbc::Error& e) {
    const std::string message = e.what();
    if (message.find(part) != std::string::npos) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "the error \"" << message << "\" does not contain \"" << part << "\"";
  }
  return ::testing::AssertionFailure() << "no bbc::Error thrown (expected one containing \"" << part << "\")";
}

}  // namespace bbc::testing_support
