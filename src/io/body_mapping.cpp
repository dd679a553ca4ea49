#include "tandem/io/body_mapping.h"

#include <fmt/format.h>
#include <toml++/toml.h>

#include "tandem/io/file.h"

namespace tandem::io {
namespace {

constexpr std::string_view kWhat = "cannot read body mapping";

Error At(std::string_view file, const toml::source_region& where, std::string why) {
  return MakeFileError(std::string(kWhat), std::string(file), static_cast<int>(where.begin.line),
                       static_cast<int>(where.begin.column), std::move(why));
}

}  // namespace

Result<std::map<anim::Segment, std::string>> ParseBodyMapping(std::string_view text,
                                                              std::string_view source_name) {
  toml::table table;
  try {
    table = toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    return At(source_name, e.source(), std::string(e.description()));
  }
  std::map<anim::Segment, std::string> out;
  const toml::node* segments = table.get("segments");
  if (!segments) {
    return Error{std::string(kWhat), std::string(source_name), "no [segments] table"};
  }
  if (!segments->is_table()) {
    return At(source_name, segments->source(), "'segments' must be a table");
  }
  for (const auto& [key, value] : *segments->as_table()) {
    const auto segment = anim::SegmentFromName(key.str());
    if (!segment) {
      std::string known;
      for (int s = 0; s < anim::kNumSegments; ++s) {
        known += (s ? ", " : "") + std::string(anim::SegmentName(static_cast<anim::Segment>(s)));
      }
      return At(source_name, key.source(),
                fmt::format("unknown segment 'segments.{}' (known: {})", key.str(), known));
    }
    const auto name = value.value<std::string>();
    if (!name || name->empty()) {
      return At(source_name, value.source(),
                fmt::format("'segments.{}' must be a joint name (a non-empty string)", key.str()));
    }
    out[*segment] = *name;
  }
  return out;
}

Result<std::map<anim::Segment, std::string>> ReadBodyMapping(const std::filesystem::path& path) {
  auto text = ReadFile(path, std::size_t{1} << 20);
  if (!text) {
    Error e = text.error();
    e.what = std::string(kWhat);
    return e;
  }
  return ParseBodyMapping(*text, path.string());
}

}  // namespace tandem::io
