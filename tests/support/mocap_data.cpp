#include "mocap_data.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

namespace tandem::testing {

std::filesystem::path SourceDir() {
  if (const char* env = std::getenv("TANDEM_SOURCE_DIR"); env && *env) return env;
  return TANDEM_SOURCE_DIR_DEFAULT;
}

std::filesystem::path MocapDir() {
  std::filesystem::path dir;
  if (const char* env = std::getenv("TANDEM_MOCAP_DIR"); env && *env) {
    dir = env;
  } else {
    dir = SourceDir() / ".." / "shared" / "data" / "mocap";
  }
  if (!std::filesystem::is_directory(dir)) {
    std::fprintf(stderr,
                 "FATAL: motion-capture folder not found at %s (set TANDEM_MOCAP_DIR or check out "
                 "../shared beside the repository)\n",
                 dir.string().c_str());
    std::abort();
  }
  return std::filesystem::canonical(dir);
}

std::vector<std::filesystem::path> MocapFiles() {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(MocapDir())) {
    if (entry.path().extension() == ".bvh") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace tandem::testing
