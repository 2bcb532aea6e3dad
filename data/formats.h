#pragma once

// The dataset formats (docs/formats.md) in one table: each format's name, its reader, and
// the writer of the synthetic world in it. `data.kind`, OpenDataset (data/dataset.h), `bbc
// synth --format` and WriteSynthFormat (data/synth_dataset.h) all read this table: a new
// format is one reader, one writer and one row here.

#include <memory>
#include <string>
#include <vector>

#include "common/progress.h"
#include "data/dataset.h"

namespace bbc {

namespace synth {
struct SynthOptions;
}

struct DatasetFormat {
  const char* name;
  // Opens one dataset (a ScanNet scans/ root is split into its scans by OpenDataset first);
  // null for synth-stream, which OpenDataset renders from the world.
  std::unique_ptr<Dataset> (*open)(const DatasetOptions& options);
  // Writes the synthetic world in this format into an existing, empty folder (null: a kind
  // with nothing on disk).
  void (*write)(const synth::SynthOptions& options, const std::string& folder, ProgressBar& progress);
};

// Every format, in the order messages list them.
const std::vector<DatasetFormat>& DatasetFormats();
// The format called `name`, or nullptr.
const DatasetFormat* FindDatasetFormat(const std::string& name);
// "native, nyu-mat, …" for messages.
std::string DatasetFormatList();

}  // namespace bbc
