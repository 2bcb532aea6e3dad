#pragma once

// The names of an enum's values, written once in a table, for the options that are a choice
// among names (the YAML keeps the name, the code compares the enum; docs/design.md, "Build"):
//
//   constexpr EnumName<Mode> kModeNames[] = {{Mode::kA, "a"}, {Mode::kB, "b"}};
//   NameOf(kModeNames, Mode::kA) == "a";  FindName(kModeNames, "b")->value == Mode::kB;
//   NameList(kModeNames) == "a, b"  (Validator's "must be one of …" list)

#include <cstddef>
#include <string>

namespace bbc {

template <class E>
struct EnumName {
  E value;
  const char* name;
};

template <class E, size_t N>
const char* NameOf(const EnumName<E> (&names)[N], E value) {
  for (const EnumName<E>& n : names) {
    if (n.value == value) return n.name;
  }
  return "?";
}

// The entry named `name`; nullptr for none.
template <class E, size_t N>
const EnumName<E>* FindName(const EnumName<E> (&names)[N], const std::string& name) {
  for (const EnumName<E>& n : names) {
    if (name == n.name) return &n;
  }
  return nullptr;
}

template <class E, size_t N>
std::string NameList(const EnumName<E> (&names)[N]) {
  std::string list;
  for (const EnumName<E>& n : names) list += (list.empty() ? "" : ", ") + std::string(n.name);
  return list;
}

}  // namespace bbc
