#include "tandem/io/clip_sets.h"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <set>

#include "internal/example_constraints_toml.h"
#include "internal/toml_reader.h"
#include "tandem/io/file.h"

namespace tandem::io {
namespace {

constexpr std::size_t kMaxBytes = std::size_t{4} << 20;

// The tables of one key ("action", "segment" or "negative") of a parsed file. `label_key` is the
// table's required name field ("name", "action"), or empty for tables without one (negatives,
// labelled "none").
Result<std::vector<ClipSegmentSpec>> ParseTables(const toml::array& array,
                                                 const internal::Locator& locator,
                                                 const std::filesystem::path& file,
                                                 std::string_view key, std::string_view label_key) {
  const bool actions = key == "action";
  std::vector<std::string_view> known;
  if (!label_key.empty()) known.push_back(label_key);
  known.insert(known.end(), {"clip", "start", "end"});
  if (actions) known.push_back("constraint");
  std::vector<ClipSegmentSpec> out;
  std::set<std::string> labels;
  const std::filesystem::path folder = file.parent_path();
  for (std::size_t i = 0; i < array.size(); ++i) {
    const std::string path = fmt::format("{}[{}]", key, i);
    const toml::table* table = array.get(i)->as_table();
    if (!table) return locator.At(array.get(i)->source(), path + " must be a table");
    const internal::TableReader t(locator, *table, path);
    if (Status s = t.CheckKeys(known); !s) return s.error();
    ClipSegmentSpec spec;
    spec.where = FilePlace(locator.file(), static_cast<int>(table->source().begin.line),
                           static_cast<int>(table->source().begin.column));
    spec.label = "none";
    for (std::string_view text_key : {label_key, std::string_view("clip")}) {
      if (text_key.empty()) continue;
      if (!t.Has(text_key)) return t.AtTable(fmt::format("{} is missing", t.PathOf(text_key)));
      std::string value;
      if (Status s = t.Text(text_key, &value); !s) return s.error();
      if (text_key == "clip") {
        spec.clip = std::filesystem::path(value).is_absolute() ? std::filesystem::path(value)
                                                               : folder / value;
      } else {
        spec.label = value;
      }
    }
    if (actions) {
      if (spec.label == "none") {
        return t.At(*t.Find(label_key),
                    fmt::format("{} 'none' is reserved for segments without an action",
                                t.PathOf(label_key)));
      }
      if (!labels.insert(spec.label).second) {
        return t.At(*t.Find(label_key),
                    fmt::format("{} '{}' is used twice", t.PathOf(label_key), spec.label));
      }
    }
    // [s] clip times
    if (Status s = t.Number("start", internal::kNonNegative, &spec.start); !s) return s.error();
    if (Status s = t.Number("end", internal::kNonNegative, &spec.end); !s) return s.error();
    // A segment without a start begins at the clip's first frame, so end = 0 is empty too.
    if (spec.end && !(*spec.end > spec.start.value_or(0.0))) {
      return t.At(*t.Find("end"),
                  fmt::format("{} ({} s) must be after start ({} s)", t.PathOf("end"), *spec.end,
                              spec.start.value_or(0.0)));
    }
    if (const toml::node* node = t.Find("constraint")) {
      auto constraints = internal::ReadExampleConstraints(*node, t.PathOf("constraint"), locator);
      if (!constraints) return constraints.error();
      spec.constraints = std::move(*constraints);
    }
    out.push_back(std::move(spec));
  }
  return out;
}

// A whole file: [[key]] tables (at least one) and, if `negatives` is given, optional
// [[negative]] tables.
Result<std::vector<ClipSegmentSpec>> Parse(std::string_view text, const std::filesystem::path& file,
                                           std::string_view key, std::string_view label_key,
                                           std::vector<ClipSegmentSpec>* negatives = nullptr) {
  const std::string what = fmt::format("cannot read {} list", key);
  const std::string name = file.string();
  const internal::Locator locator(what, name);
  const auto at = [&](const toml::source_region& where, std::string why) {
    return locator.At(where, std::move(why));
  };
  toml::table root;
  try {
    root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    return at(e.source(), std::string(e.description()));
  }
  for (const auto& [k, v] : root) {
    if (k.str() == key || (negatives && k.str() == "negative")) {
      if (!v.is_array_of_tables()) {
        return at(k.source(), fmt::format("'{}' must be [[{}]] tables", k.str(), k.str()));
      }
      continue;
    }
    return at(k.source(),
              negatives ? fmt::format("unknown key '{}' (write [[{}]] and [[negative]] "
                                      "tables)",
                                      k.str(), key)
                        : fmt::format("unknown key '{}' (write [[{}]] tables)", k.str(), key));
  }
  const toml::array* array = root[key].as_array();
  if (!array || array->empty()) {
    return MakeFileError(what, name, 0, 0, fmt::format("no [[{}]] tables", key));
  }
  auto out = ParseTables(*array, locator, file, key, label_key);
  if (!out) return out.error();
  if (negatives) {
    negatives->clear();
    if (const toml::array* negative = root["negative"].as_array()) {
      auto parsed = ParseTables(*negative, locator, file, "negative", "");
      if (!parsed) return parsed.error();
      *negatives = std::move(*parsed);
    }
  }
  return out;
}

Result<std::vector<ClipSegmentSpec>> Read(const std::filesystem::path& file, std::string_view key,
                                          std::string_view label_key,
                                          std::vector<ClipSegmentSpec>* negatives = nullptr) {
  auto text = ReadFile(file, kMaxBytes);
  if (!text) return text.error();
  return Parse(*text, file, key, label_key, negatives);
}

}  // namespace

Result<std::vector<ClipSegmentSpec>> ParseActionSet(std::string_view text,
                                                    const std::filesystem::path& file) {
  return Parse(text, file, "action", "name");
}
Result<std::vector<ClipSegmentSpec>> ReadActionSet(const std::filesystem::path& file) {
  return Read(file, "action", "name");
}
Result<TrainingSet> ParseTrainingSet(std::string_view text, const std::filesystem::path& file) {
  TrainingSet set;
  auto actions = Parse(text, file, "action", "name", &set.negatives);
  if (!actions) return actions.error();
  set.actions = std::move(*actions);
  return set;
}
Result<TrainingSet> ReadTrainingSet(const std::filesystem::path& file) {
  TrainingSet set;
  auto actions = Read(file, "action", "name", &set.negatives);
  if (!actions) return actions.error();
  set.actions = std::move(*actions);
  return set;
}
Result<std::vector<ClipSegmentSpec>> ParseSegmentSet(std::string_view text,
                                                     const std::filesystem::path& file) {
  return Parse(text, file, "segment", "action");
}
Result<std::vector<ClipSegmentSpec>> ReadSegmentSet(const std::filesystem::path& file) {
  return Read(file, "segment", "action");
}

}  // namespace tandem::io
