#pragma once

// Shared pieces of the `bbc bench …` commands: machine facts and the result file.

#include <string>

#include "common/json_io.h"

namespace bbc {

// CPU model, logical cores, memory, OpenCV/compiler versions: recorded with every result.
Json MachineInfo();

// Throws bbc::Error unless `path` is free or holds an earlier result of the benchmark `name`
// (a JSON file whose "benchmark" is `name`): a benchmark replaces only its own result file
// (docs/reliability.md, "Outputs never touch inputs"). Called before measuring.
void CheckBenchmarkFileReplaceable(const std::string& path, const std::string& name);

// Writes {"benchmark": name, "machine": MachineInfo(), "results": results} to `path`
// (atomically; folders created), after CheckBenchmarkFileReplaceable.
void WriteBenchmarkFile(const std::string& path, const std::string& name, const Json& results);

}  // namespace bbc
