// libFuzzer target: the sparse point text of `bbc infer --sparse` (runtime/sparse_text.h).

#include "fuzz/fuzz_support.h"
#include "runtime/sparse_text.h"

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  bbc::fuzz::WriteSeedsIntoEmptyCorpora(
      *argc, *argv,
      {"# u v depth\n10 20 1.5\n30.5 40.25 2.75\n", "0 0 0.1\r\n1e2 1e1 3 # comment\n\n   \n", "5 5 -1\n"});
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  bbc::fuzz::ExpectCleanError([&] { bbc::ParseSparseText(text, "fuzz.txt"); });
  return 0;
}
