#include "data/formats.h"

#include "data/euroc.h"
#include "data/native.h"
#include "data/nyu.h"
#include "data/rosbag.h"
#include "data/scannet.h"
#include "data/synth_dataset.h"
#include "data/tum.h"

namespace bbc {

const std::vector<DatasetFormat>& DatasetFormats() {
  static const std::vector<DatasetFormat> formats = {
      {"native", OpenNative, synth::WriteNative},
      {"nyu-mat", OpenNyuMat, synth::WriteNyuMat},
      {"nyu-h5", OpenNyuH5, synth::WriteNyuH5},
      {"scannet-sens", OpenScanNetSens, synth::WriteScanNetSens},
      {"scannet-frames", OpenScanNetFrames, synth::WriteScanNetFrames},
      {"tum", OpenTum, synth::WriteTum},
      {"euroc", OpenEuroc, synth::WriteEuroc},
      {"rosbag", OpenRosbag, synth::WriteRosbag},
      // Rendered on demand from the config's synth section (OpenDataset): no reader of a
      // path, nothing to write.
      {"synth-stream", nullptr, nullptr},
  };
  return formats;
}

const DatasetFormat* FindDatasetFormat(const std::string& name) {
  for (const DatasetFormat& f : DatasetFormats()) {
    if (name == f.name) return &f;
  }
  return nullptr;
}

std::string DatasetFormatList() {
  std::string list;
  for (const DatasetFormat& f : DatasetFormats()) list += (list.empty() ? "" : ", ") + std::string(f.name);
  return list;
}

}  // namespace bbc
