// Span2D<T>: a non-owning row-major view of (rows x cols) elements, e.g. (nframes x njoints).
#pragma once

#include <cstddef>
#include <span>

#include "tandem/core/assert.h"

namespace tandem {

template <typename T>
class Span2D {
 public:
  Span2D() = default;
  Span2D(T* data, std::size_t rows, std::size_t cols) : data_(data), rows_(rows), cols_(cols) {}

  std::size_t rows() const { return rows_; }
  std::size_t cols() const { return cols_; }
  std::size_t size() const { return rows_ * cols_; }
  T* data() const { return data_; }

  std::span<T> operator[](std::size_t row) const {
    TANDEM_ASSERT(row < rows_, "Span2D row out of range");
    return {data_ + row * cols_, cols_};
  }
  T& operator()(std::size_t row, std::size_t col) const {
    TANDEM_ASSERT(row < rows_ && col < cols_, "Span2D index out of range");
    return data_[row * cols_ + col];
  }

 private:
  T* data_ = nullptr;
  std::size_t rows_ = 0;
  std::size_t cols_ = 0;
};

}  // namespace tandem
