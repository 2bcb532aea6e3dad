// common/zip_check.h: a ZIP archive's structure and CRCs, checked before LibTorch reads it.
// The archives here are written by the test itself (stored and deflated entries, as LibTorch
// writes them); a real LibTorch checkpoint is checked in train/trainer_test.

#include "common/zip_check.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <string>
#include <utility>
#include <vector>

#include "common/check.h"

namespace bbc {
namespace {

void Put(std::string& s, uint64_t v, int size) {
  for (int i = 0; i < size; ++i) s.push_back(static_cast<char>(v >> (8 * i) & 0xFF));
}

// A minimal ZIP writer: entries {name, content, deflate?}; local headers carry sizes and CRCs.
std::string Zip(const std::vector<std::pair<std::string, std::string>>& entries, bool compress) {
  std::string out, directory;
  for (const auto& [name, content] : entries) {
    std::string data = content;
    if (compress) {
      z_stream z{};
      deflateInit2(&z, 6, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY);
      data.assign(deflateBound(&z, content.size()), '\0');
      z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(content.data()));
      z.avail_in = static_cast<uInt>(content.size());
      z.next_out = reinterpret_cast<Bytef*>(data.data());
      z.avail_out = static_cast<uInt>(data.size());
      EXPECT_EQ(::deflate(&z, Z_FINISH), Z_STREAM_END);
      data.resize(z.total_out);
      deflateEnd(&z);
    }
    const uint32_t crc = static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(content.data()), static_cast<uInt>(content.size())));
    const uint64_t offset = out.size();
    const auto header = [&](std::string& s, bool central) {
      Put(s, central ? 0x02014b50 : 0x04034b50, 4);
      if (central) Put(s, 20, 2);
      Put(s, 20, 2), Put(s, 0, 2), Put(s, compress ? 8 : 0, 2), Put(s, 0, 4);
      Put(s, crc, 4), Put(s, data.size(), 4), Put(s, content.size(), 4), Put(s, name.size(), 2), Put(s, 0, 2);
      if (central) Put(s, 0, 2), Put(s, 0, 2), Put(s, 0, 2), Put(s, 0, 4), Put(s, offset, 4);
      s += name;
    };
    header(out, false);
    out += data;
    header(directory, true);
  }
  const uint64_t directory_offset = out.size();
  out += directory;
  Put(out, 0x06054b50, 4), Put(out, 0, 2), Put(out, 0, 2), Put(out, entries.size(), 2), Put(out, entries.size(), 2);
  Put(out, directory.size(), 4), Put(out, directory_offset, 4), Put(out, 0, 2);
  return out;
}

std::string ErrorOf(const std::string& bytes) {
  try {
    CheckZipArchive(bytes, "model.pt");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

const std::vector<std::pair<std::string, std::string>> kEntries = {
    {"archive/data.pkl", std::string(300, 'p') + "end"}, {"archive/code/m.py", "def forward(self):\n  return 1\n"},
    {"archive/version", "3\n"}};

TEST(ZipCheck, IntactArchivesPass) {
  EXPECT_EQ(ErrorOf(Zip(kEntries, false)), "");
  EXPECT_EQ(ErrorOf(Zip(kEntries, true)), "");
  EXPECT_EQ(ErrorOf(Zip({}, false)), "") << "an empty archive is well formed";
}

TEST(ZipCheck, CorruptArchivesAreOneLineNamingTheFileAndWhat) {
  const std::string stored = Zip(kEntries, false), deflated = Zip(kEntries, true);
  std::string flipped = stored;
  flipped[30 + 16 + 5] ^= 0x01;  // inside data.pkl's content (after its 30 + 16-byte header)
  EXPECT_NE(ErrorOf(flipped).find("model.pt: corrupt or truncated archive ('archive/data.pkl' fails its CRC-32)"),
            std::string::npos)
      << ErrorOf(flipped);
  std::string bad_deflate = deflated;
  bad_deflate[30 + 16] ^= 0x5A;  // the first entry's deflate stream
  EXPECT_NE(ErrorOf(bad_deflate).find("archive/data.pkl"), std::string::npos) << ErrorOf(bad_deflate);
  EXPECT_NE(ErrorOf(stored.substr(0, stored.size() / 2)).find("no end-of-central-directory record"), std::string::npos);
  EXPECT_NE(ErrorOf(stored.substr(0, 10)).find("too short"), std::string::npos);
  EXPECT_NE(ErrorOf("").find("model.pt: corrupt or truncated archive"), std::string::npos);
  // Central-directory entry 0 pointed at entry 1's local header (what fuzz_checkpoint did).
  std::string swapped = stored;
  const size_t first = swapped.find(std::string("PK\x01\x02", 4));
  ASSERT_NE(first, std::string::npos);
  const size_t second = swapped.find(std::string("PK\x01\x02", 4), first + 4);
  swapped.replace(first + 42, 4, swapped.substr(second + 42, 4));
  EXPECT_NE(ErrorOf(swapped).find("'archive/data.pkl' points at another entry"), std::string::npos) << ErrorOf(swapped);
  // A recorded size past the data.
  std::string oversized = stored;
  oversized[first + 20] = '\x7f', oversized[first + 21] = '\x7f';
  EXPECT_NE(ErrorOf(oversized).find("runs past its data"), std::string::npos) << ErrorOf(oversized);
  // Every prefix of the archive is an error of ours, never a crash.
  for (size_t n = 0; n < deflated.size(); n += 7) EXPECT_NE(ErrorOf(deflated.substr(0, n)), "") << n;
}

}  // namespace
}  // namespace bbc
