#pragma once

// What the libFuzzer targets in fuzz/ share (docs/reliability.md, "Fuzzing"). A target feeds
// one parser bad bytes; the parser's contract (docs/design.md, "Conventions") is that bad
// input ends in a bbc::Error with one non-empty line. Anything else — a sanitizer report, a
// signal, another exception type escaping, a multi-line message — is a finding.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/check.h"

namespace bbc::fuzz {

// This process's scratch folder (under $TMPDIR, else /tmp), removed at exit.
const std::string& ScratchDir();

void WriteFile(const std::string& path, const std::string& bytes);
std::string ReadFile(const std::string& path);

// Runs `fn`; a bbc::Error whose message is one non-empty line is the expected outcome of
// bad input. A bbc::Error with an empty or multi-line message aborts (a finding); other
// exceptions escape to libFuzzer, which reports them as crashes.
template <class F>
void ExpectCleanError(F&& fn);

// Fills every empty folder among the command-line arguments (libFuzzer's corpus folders)
// with `seeds`, one file each: a fresh corpus starts from what our writers produce.
void WriteSeedsIntoEmptyCorpora(int argc, char** argv, const std::vector<std::string>& seeds);

// A small dataset of `kind` written once by the synthetic world's writer (1 scene, 3 frames,
// the format's resolution × 0.1), in which one file at a time is replaced by the input.
class DatasetUnderFuzz {
 public:
  // `files`: paths relative to the dataset folder; "DIR/*.EXT" is the first such file in DIR.
  // `open_path`: what DatasetOptions::path names, relative to the folder ("" = the folder).
  DatasetUnderFuzz(const std::string& kind, const std::string& open_path,
                   const std::vector<std::string>& files, const std::string& split = "all");

  // Seeds: for every file i, the byte i followed by the file's content.
  std::vector<std::string> Seeds() const;

  // data[0] % files picks the file, data[1…] replaces it (the file replaced last is
  // restored first); then the dataset is opened and every frame read, as training does
  // (Identity() included).
  void Run(const uint8_t* data, size_t size);

 private:
  std::string kind_, folder_, open_path_, split_;
  std::vector<std::string> files_, originals_;
  int replaced_ = -1;
};

// Aborts with "FUZZ FINDING: what" (libFuzzer reports it as a crash); whether a message is
// one non-empty line.
void FailWithMessage(const std::string& what);
bool IsOneLine(const std::string& message);

template <class F>
void ExpectCleanError(F&& fn) {
  try {
    fn();
  } catch (const ::bbc::Error& e) {
    if (!IsOneLine(e.what())) FailWithMessage(std::string("bbc::Error is not one line: '") + e.what() + "'");
  }
}

}  // namespace bbc::fuzz
