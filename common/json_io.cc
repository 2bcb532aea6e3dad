#include "common/json_io.h"

#include "common/check.h"
#include "common/file_util.h"

namespace bbc {

void WriteJsonFile(const std::string& path, const Json& value) {
  WriteFileAtomic(path, value.dump(2) + "\n");
}

Json ReadJsonFile(const std::string& path) {
  const std::string text = ReadFile(path);
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {  // parse_error, and out_of_range for huge numbers
    BBC_THROW() << path << ": invalid JSON: " << e.what();
  }
}

}  // namespace bbc
