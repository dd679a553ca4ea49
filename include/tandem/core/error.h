// Errors for bad input and the Result type that carries them.
//
// Library functions never throw for bad input: they return Result<T>, which holds either a value
// or a tandem::Error saying what failed, where (file:line:column or a message field) and why.
// Programming errors (broken invariants of the caller) are TANDEM_ASSERTs instead.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace tandem {

struct Error {
  std::string what;   // the operation that failed, e.g. "cannot read BVH"
  std::string where;  // the place: a file name, "file:line:column" or a message field
  std::string why;    // the reason, in the user's terms
  int line = 0;       // 1-based line in `where`'s file, 0 if not about a line
  int column = 0;     // 1-based column, 0 if unknown

  // "where: what: why", the one line a CLI prints.
  std::string message() const;
};

// "file:line:column" (":column" left out if 0, both if line is 0): the `where` of a place in a
// file, as MakeFileError writes it.
std::string FilePlace(const std::string& file, int line, int column);

// Builds an error located at a line and column of a named file.
Error MakeFileError(std::string what, const std::string& file, int line, int column,
                    std::string why);

// Either a value of type T or an Error. Cheap to move; check ok() before value().
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : data_(std::in_place_index<0>, std::move(value)) {}      // NOLINT: implicit
  Result(Error error) : data_(std::in_place_index<1>, std::move(error)) {}  // NOLINT: implicit

  bool ok() const { return data_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & { return std::get<0>(data_); }
  const T& value() const& { return std::get<0>(data_); }
  T&& value() && { return std::get<0>(std::move(data_)); }
  const Error& error() const { return std::get<1>(data_); }

  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  std::variant<T, Error> data_;
};

// Success or an Error, for operations without a value.
template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : error_(std::move(error)) {}  // NOLINT: implicit

  bool ok() const { return !error_.has_value(); }
  explicit operator bool() const { return ok(); }
  const Error& error() const { return *error_; }

 private:
  std::optional<Error> error_;
};

using Status = Result<void>;

}  // namespace tandem
