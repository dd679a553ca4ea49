#include "tandem/io/file.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <system_error>

namespace tandem::io {

Result<std::string> ReadFile(const std::filesystem::path& path, std::size_t max_bytes) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return Error{"cannot read file", name,
                 std::filesystem::exists(path, ec) ? "not a regular file" : "no such file"};
  }
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return Error{"cannot read file", name, ec.message()};
  if (size > max_bytes) {
    return Error{"cannot read file", name,
                 fmt::format("file is {} bytes, over the limit of {} bytes", size, max_bytes)};
  }
  std::FILE* f = std::fopen(name.c_str(), "rb");
  if (!f) return Error{"cannot read file", name, std::strerror(errno)};
  std::string bytes(size, '\0');
  const std::size_t got = size ? std::fread(bytes.data(), 1, size, f) : 0;
  const bool failed = std::ferror(f);
  std::fclose(f);
  if (failed || got != size) return Error{"cannot read file", name, "short read"};
  return bytes;
}

Status WriteFileAtomic(const std::filesystem::path& path, std::string_view bytes) {
  const std::string name = path.string();
  const std::string tmp = fmt::format("{}.tmp-{}", name, ::getpid());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return Error{"cannot write file", name, std::strerror(errno)};
  const bool wrote = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  const bool flushed = std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !flushed || !closed) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    return Error{"cannot write file", name, why};
  }
  if (std::rename(tmp.c_str(), name.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    return Error{"cannot write file", name, why};
  }
  return {};
}

}  // namespace tandem::io
