#pragma once

// Loading Options structs from YAML configs with command-line overrides, and writing
// the resolved configuration back. yaml-cpp stays inside config.cc.
//
// Rules: every key in the file or in an override must name a field (an unknown key is an
// error naming it and where it came from); values must have the field's type; overrides
// ("train.learning_rate=1e-4") are applied after the file.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/json_io.h"
#include "common/options.h"

namespace bbc {

using VisitFn = std::function<void(OptionsVisitor&)>;

// Reads `path` (may be empty: defaults only) and then `overrides` into the struct visited by
// `visit`. Throws bbc::Error with one line naming the file or override and the key.
void LoadOptions(const std::string& path, const std::vector<std::string>& overrides,
                 const VisitFn& visit);
// The same for YAML text (e.g. a config stored in a checkpoint); `source` names it in errors.
void LoadOptionsFromText(const std::string& text, const std::string& source,
                         const std::vector<std::string>& overrides, const VisitFn& visit);
// The same, reading only the top-level keys the visited struct has and ignoring the others:
// one section of a larger stored config (e.g. the `augment` section of the config an exported
// model carries, read by the LibTorch-free SLAM side). Keys inside a known section still
// must be known.
void LoadOptionsSubsetFromText(const std::string& text, const std::string& source, const VisitFn& visit);
// The value at a dotted `key` ("augment.resize_height") of YAML text, std::nullopt when the
// text has no such key; throws bbc::Error naming `source` on a syntax error or when the key
// holds a map or list. For one setting of a stored config whose struct a library does not
// have (the runtime reads the training scale from an exported model's config).
std::optional<std::string> ConfigScalar(const std::string& text, const std::string& source, const std::string& key);
// The struct as YAML (what a config file for it holds) and as JSON.
std::string OptionsToYaml(const VisitFn& visit);
Json OptionsToJson(const VisitFn& visit);

template <class T>
void LoadOptions(const std::string& path, const std::vector<std::string>& overrides, T& options) {
  LoadOptions(path, overrides, VisitFn([&](OptionsVisitor& v) { options.Visit(v); }));
}
template <class T>
void LoadOptionsFromText(const std::string& text, const std::string& source,
                         const std::vector<std::string>& overrides, T& options) {
  LoadOptionsFromText(text, source, overrides, VisitFn([&](OptionsVisitor& v) { options.Visit(v); }));
}
template <class T>
std::string OptionsToYaml(T& options) {
  return OptionsToYaml(VisitFn([&](OptionsVisitor& v) { options.Visit(v); }));
}
template <class T>
Json OptionsToJson(T& options) {
  return OptionsToJson(VisitFn([&](OptionsVisitor& v) { options.Visit(v); }));
}

}  // namespace bbc
