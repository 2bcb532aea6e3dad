#pragma once

// ScanNet: the .sens stream (docs/formats.md; streamed, never held in memory) and the exported
// frame folders (color/, depth/, pose/, intrinsic/). Colour is resized to the depth
// resolution and the colour intrinsics scaled with it; frames whose camera-to-world pose
// has non-finite entries (ScanNet's −inf) are skipped and counted.

#include <memory>
#include <string>

#include "common/progress.h"
#include "data/dataset.h"
#include "data/synth_dataset.h"

namespace bbc {

// `path`: a .sens file, or a folder holding exactly one.
std::unique_ptr<Dataset> OpenScanNetSens(const DatasetOptions& options);
// `path`: an exported folder with color/, depth/, pose/, intrinsic/.
std::unique_ptr<Dataset> OpenScanNetFrames(const DatasetOptions& options);

namespace synth {
// Writers into an existing, empty `folder`: one scene folder "sceneXXXX_00" per scene, as
// ScanNet ships them: <scene>/<scene>.sens (jpeg colour 1296×968, zlib depth 640×480,
// depth shift 1000, some invalid −inf poses), or the exported layout.
void WriteScanNetSens(const SynthOptions& options, const std::string& folder, ProgressBar& progress);
void WriteScanNetFrames(const SynthOptions& options, const std::string& folder, ProgressBar& progress);
}  // namespace synth

}  // namespace bbc
