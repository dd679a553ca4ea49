// Reading TOML tables with errors that name the file, line, column and the key's path as the user
// writes it ("character[0].kd.alpha must be in [0, 1], got 2"), and suggest the nearest known key
// for a misspelt one. Shared by the scene and the clip-list (ACTIONS.toml, TEST.toml) parsers.
#pragma once

#include <fmt/format.h>
#include <toml++/toml.h>

#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tandem/core/error.h"
#include "tandem/core/math.h"

namespace tandem::io::internal {

using Keys = std::span<const std::string_view>;

// "a, b, c"
std::string Join(Keys keys);
bool Contains(Keys keys, std::string_view key);
// Levenshtein distance, for "did you mean" hints on misspelt keys.
std::size_t EditDistance(std::string_view a, std::string_view b);
// "a string", "an integer", ... for "must be a number, got a string".
std::string_view TypeName(const toml::node& node);

// An interval of allowed values, e.g. (0, 0.05].
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  bool Holds(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  // The rule as the error states it: "> 0", ">= 0", "in [0, 1]", "in (0, 0.05]".
  std::string Describe() const;
};

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr Range kAnyNumber{};
constexpr Range kPositive{0, kInf, true, false};
constexpr Range kNonNegative{0, kInf, false, false};
constexpr Range kUnit{0, 1, false, false};

// Where errors point: the file's name as the caller gave it, and the operation that failed
// ("cannot read scene").
class Locator {
 public:
  Locator(std::string what, std::string file) : what_(std::move(what)), file_(std::move(file)) {}

  const std::string& what() const { return what_; }
  const std::string& file() const { return file_; }

  Error At(const toml::source_region& where, std::string why) const {
    return MakeFileError(what_, file_, static_cast<int>(where.begin.line),
                         static_cast<int>(where.begin.column), std::move(why));
  }

 private:
  std::string what_;
  std::string file_;
};

// One TOML table being read, with its path as the user writes it ("character[0].kd"; empty for
// the top level). Each getter leaves `out` untouched when the key is absent.
class TableReader {
 public:
  TableReader(const Locator& locator, const toml::table& table, std::string path)
      : locator_(locator), table_(table), path_(std::move(path)) {}

  const toml::table& table() const { return table_; }
  const std::string& path() const { return path_; }

  // "character[0].kd.alpha", or "duration" at the top level.
  std::string PathOf(std::string_view key) const {
    return path_.empty() ? std::string(key) : fmt::format("{}.{}", path_, key);
  }
  const toml::node* Find(std::string_view key) const { return table_.get(key); }
  bool Has(std::string_view key) const { return table_.contains(key); }

  Error At(const toml::node& node, std::string why) const {
    return locator_.At(node.source(), std::move(why));
  }
  Error AtTable(std::string why) const { return locator_.At(table_.source(), std::move(why)); }
  // "file:line:column" of a key's value, for errors found after parsing; empty if absent.
  std::string WhereOf(std::string_view key) const {
    const toml::node* node = Find(key);
    if (!node) return {};
    return FilePlace(locator_.file(), static_cast<int>(node->source().begin.line),
                     static_cast<int>(node->source().begin.column));
  }

  // The first key (in file order) that is not one of `known`.
  Status CheckKeys(Keys known) const {
    const toml::key* first = nullptr;
    for (const auto& [key, value] : table_) {
      if (Contains(known, key.str())) continue;
      const auto& at = key.source().begin;
      if (!first || std::pair(at.line, at.column) <
                        std::pair(first->source().begin.line, first->source().begin.column)) {
        first = &key;
      }
    }
    if (!first) return {};
    std::string why = fmt::format("unknown key '{}'", first->str());
    if (!path_.empty()) why += fmt::format(" in {}", path_);
    std::string_view best;
    std::size_t best_distance = 3;  // suggest only close spellings
    for (std::string_view candidate : known) {
      const std::size_t d = EditDistance(first->str(), candidate);
      if (d < best_distance) {
        best_distance = d;
        best = candidate;
      }
    }
    if (!best.empty()) why += fmt::format(", did you mean '{}'?", best);
    why += fmt::format(" (known: {})", Join(known));
    return locator_.At(first->source(), std::move(why));
  }

  Status Number(std::string_view key, const Range& range, double* out) const {
    const toml::node* node = Find(key);
    if (!node) return {};
    auto value = NumberOf(*node, PathOf(key), range);
    if (!value) return value.error();
    *out = *value;
    return {};
  }
  Status Number(std::string_view key, const Range& range, std::optional<double>* out) const {
    if (!Has(key)) return {};
    double value = 0;
    if (Status s = Number(key, range, &value); !s) return s;
    *out = value;
    return {};
  }

  Status Boolean(std::string_view key, bool* out) const {
    const toml::node* node = Find(key);
    if (!node) return {};
    if (!node->is_boolean()) {
      return At(*node,
                fmt::format("{} must be true or false, got {}", PathOf(key), TypeName(*node)));
    }
    *out = **node->as_boolean();
    return {};
  }

  // A non-empty string.
  Status Text(std::string_view key, std::string* out) const {
    const toml::node* node = Find(key);
    if (!node) return {};
    if (!node->is_string()) {
      return At(*node, fmt::format("{} must be a string, got {}", PathOf(key), TypeName(*node)));
    }
    const std::string& text = **node->as_string();
    if (text.empty()) return At(*node, fmt::format("{} must not be empty", PathOf(key)));
    *out = text;
    return {};
  }

  // One of `allowed`.
  Status Choice(std::string_view key, Keys allowed, std::string* out) const {
    const toml::node* node = Find(key);
    if (!node) return {};
    if (!node->is_string() || !Contains(allowed, **node->as_string())) {
      const std::string got = node->is_string() ? fmt::format("'{}'", **node->as_string())
                                                : std::string(TypeName(*node));
      return At(*node,
                fmt::format("{} must be one of {}, got {}", PathOf(key), Join(allowed), got));
    }
    *out = **node->as_string();
    return {};
  }

  // Exactly 3 numbers, each in `range`.
  Status Vector(std::string_view key, const Range& range, Vec3* out) const {
    const toml::node* node = Find(key);
    if (!node) return {};
    const toml::array* array = node->as_array();
    if (!array || array->size() != 3) {
      const std::string got =
          array ? fmt::format("{} values", array->size()) : std::string(TypeName(*node));
      return At(*node, fmt::format("{} must be an array of 3 numbers [x, y, z], got {}",
                                   PathOf(key), got));
    }
    Vec3 v;
    for (int i = 0; i < 3; ++i) {
      auto value = NumberOf(*array->get(i), fmt::format("{}[{}]", PathOf(key), i), range);
      if (!value) return value.error();
      v[i] = *value;
    }
    *out = v;
    return {};
  }
  Status Vector(std::string_view key, const Range& range, std::optional<Vec3>* out) const {
    if (!Has(key)) return {};
    Vec3 v = Vec3::Zero();
    if (Status s = Vector(key, range, &v); !s) return s;
    *out = v;
    return {};
  }

  // A nested table, or nullptr when absent.
  Result<const toml::table*> Table(std::string_view key) const {
    const toml::node* node = Find(key);
    if (!node) return static_cast<const toml::table*>(nullptr);
    if (!node->is_table()) {
      return At(*node, fmt::format("{} must be a table, got {}", PathOf(key), TypeName(*node)));
    }
    return node->as_table();
  }

  // An array of tables ([[key]] sections), empty when absent.
  Result<std::vector<const toml::table*>> Tables(std::string_view key) const {
    std::vector<const toml::table*> out;
    const toml::node* node = Find(key);
    if (!node) return out;
    const toml::array* array = node->as_array();
    if (!array) {
      return At(*node,
                fmt::format("{0} must be an array of tables (write [[{0}]] sections), got {1}",
                            PathOf(key), TypeName(*node)));
    }
    for (std::size_t i = 0; i < array->size(); ++i) {
      const toml::node& element = *array->get(i);
      if (!element.is_table()) {
        return At(element,
                  fmt::format("{}[{}] must be a table, got {}", PathOf(key), i, TypeName(element)));
      }
      out.push_back(element.as_table());
    }
    return out;
  }

  // A finite number (integers are accepted) in `range`.
  Result<double> NumberOf(const toml::node& node, const std::string& path,
                          const Range& range) const {
    double value = 0;
    if (const auto* integer = node.as_integer()) {
      value = static_cast<double>(**integer);
    } else if (const auto* floating = node.as_floating_point()) {
      value = **floating;
    } else {
      return At(node, fmt::format("{} must be a number, got {}", path, TypeName(node)));
    }
    if (!std::isfinite(value)) {
      return At(node, fmt::format("{} must be a finite number, got {}", path, value));
    }
    if (!range.Holds(value)) {
      return At(node, fmt::format("{} must be {}, got {}", path, range.Describe(), value));
    }
    return value;
  }

 private:
  const Locator& locator_;
  const toml::table& table_;
  std::string path_;
};

}  // namespace tandem::io::internal
