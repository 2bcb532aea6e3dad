// `bbc-slam`: the SLAM side without LibTorch — `slam` (the integration demo on a sequence) and
// `infer` (one image) on ONNX exports through the runtime's OpenCV DNN backend. The same
// commands as `bbc slam` / `bbc infer`, in a process that does not load LibTorch
// (docs/design.md, "The SLAM side without LibTorch").

#include "tools/cli_support.h"
#include "tools/infer.h"
#include "tools/slam_run.h"

int main(int argc, char** argv) {
  bbc::CommandLine cli("bbc-slam", "BBC-Net C++ SLAM side without LibTorch: dense depth and mapping with ONNX exports");
  bbc::AddSlamCommand(cli.app(), cli.run());
  bbc::AddInferCommand(cli.app(), cli.run());
  return cli.Run(argc, argv);
}
