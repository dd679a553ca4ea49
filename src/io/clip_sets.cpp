#include "tandem/io/clip_sets.h"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <cmath>
#include <set>

#include "internal/example_constraints_toml.h"
#include "tandem/io/file.h"

namespace tandem::io {
namespace {

constexpr std::size_t kMaxBytes = std::size_t{4} << 20;

// The tables of one key ("action", "segment" or "negative") of a parsed file. `label_key` is the
// table's required name field ("name", "action"), or empty for tables without one (negatives,
// labelled "none").
Result<std::vector<ClipSegmentSpec>> ParseTables(const toml::array& array, const std::string& name,
                                                 const std::filesystem::path& file,
                                                 std::string_view key, std::string_view label_key,
                                                 const std::string& what) {
  const auto at = [&](const toml::source_region& where, std::string why) {
    return MakeFileError(what, name, static_cast<int>(where.begin.line),
                         static_cast<int>(where.begin.column), std::move(why));
  };
  std::vector<ClipSegmentSpec> out;
  std::set<std::string> labels;
  const std::filesystem::path folder = file.parent_path();
  for (std::size_t i = 0; i < array.size(); ++i) {
    const toml::table* table = array.get(i)->as_table();
    const std::string path = fmt::format("{}[{}]", key, i);
    if (!table) return at(array.get(i)->source(), path + " must be a table");
    ClipSegmentSpec spec;
    spec.where = FilePlace(name, static_cast<int>(table->source().begin.line),
                           static_cast<int>(table->source().begin.column));
    if (label_key.empty()) spec.label = "none";
    const std::string_view constraint_hint = key == "action" ? ", constraint" : "";
    for (const auto& [k, v] : *table) {
      const std::string_view ks = k.str();
      const bool constraint = key == "action" && ks == "constraint";
      if ((label_key.empty() || ks != label_key) && ks != "clip" && ks != "start" && ks != "end" &&
          !constraint) {
        const std::string known =
            label_key.empty() ? std::string("clip, start, end")
                              : fmt::format("{}, clip, start, end{}", label_key, constraint_hint);
        return at(k.source(), fmt::format("unknown key '{}' in {} (known: {})", ks, path, known));
      }
    }
    std::vector<std::string_view> text_keys = {"clip"};
    if (!label_key.empty()) text_keys.insert(text_keys.begin(), label_key);
    for (std::string_view text_key : text_keys) {
      const toml::node* node = table->get(text_key);
      if (!node) return at(table->source(), fmt::format("{}.{} is missing", path, text_key));
      if (!node->is_string() || node->as_string()->get().empty()) {
        return at(node->source(), fmt::format("{}.{} must be a non-empty string", path, text_key));
      }
      const std::string& value = node->as_string()->get();
      if (text_key == "clip") {
        spec.clip = std::filesystem::path(value).is_absolute() ? std::filesystem::path(value)
                                                               : folder / value;
      } else {
        spec.label = value;
      }
    }
    if (key == "action") {
      if (spec.label == "none") {
        return at(table->get(label_key)->source(),
                  fmt::format("{}.name 'none' is reserved for segments without an action", path));
      }
      if (!labels.insert(spec.label).second) {
        return at(table->get(label_key)->source(),
                  fmt::format("{}.name '{}' is used twice", path, spec.label));
      }
    }
    for (std::string_view time_key : {"start", "end"}) {
      const toml::node* node = table->get(time_key);
      if (!node) continue;
      double value = 0;
      if (const auto* integer = node->as_integer()) {
        value = static_cast<double>(integer->get());
      } else if (const auto* floating = node->as_floating_point()) {
        value = floating->get();
      } else {
        return at(node->source(), fmt::format("{}.{} must be a number of seconds", path, time_key));
      }
      if (!(value >= 0) || !std::isfinite(value)) {
        return at(node->source(),
                  fmt::format("{}.{} must be >= 0 s, got {}", path, time_key, value));
      }
      (time_key == "start" ? spec.start : spec.end) = value;
    }
    if (spec.start && spec.end && !(*spec.end > *spec.start)) {
      return at(table->get("end")->source(), fmt::format("{}.end ({} s) must be after start ({} s)",
                                                         path, *spec.end, *spec.start));
    }
    if (const toml::node* node = table->get("constraint")) {
      auto constraints = internal::ReadExampleConstraints(*node, path + ".constraint", what, name);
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
  const auto at = [&](const toml::source_region& where, std::string why) {
    return MakeFileError(what, name, static_cast<int>(where.begin.line),
                         static_cast<int>(where.begin.column), std::move(why));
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
  auto out = ParseTables(*array, name, file, key, label_key, what);
  if (!out) return out.error();
  if (negatives) {
    negatives->clear();
    if (const toml::array* negative = root["negative"].as_array()) {
      auto parsed = ParseTables(*negative, name, file, "negative", "", what);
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
