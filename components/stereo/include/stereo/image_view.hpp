#pragma once
/// @file
/// @brief Non-owning image views (pointer, width, height, stride) and cv::Mat adapters.
///
/// The hot path works on views so a component can process icom frames in place; cv::Mat is
/// accepted at the API boundary through view() and to_mat(), which never copy pixels.

#include <cstddef>
#include <cstdint>

#include <opencv2/core.hpp>

#include "stereo/error.hpp"

namespace stereo {

/// @brief One 8-bit BGR pixel, the layout of CV_8UC3.
struct Bgr8 {
  std::uint8_t b, g, r;
};
static_assert(sizeof(Bgr8) == 3);

/// @brief A borrowed 2-D image of T: `stride` is in bytes between the starts of two rows.
/// @note A view is a plain value; concurrent writes to overlapping pixels need external
/// synchronisation, disjoint rows may be written from different threads.
template <typename T>
struct ImageView {
  T* data = nullptr;
  int width = 0;
  int height = 0;
  std::ptrdiff_t stride = 0;  ///< bytes from one row to the next

  ImageView() = default;
  ImageView(T* d, int w, int h, std::ptrdiff_t s) : data(d), width(w), height(h), stride(s) {}
  /// @brief A dense view: stride = width * sizeof(T).
  ImageView(T* d, int w, int h) : ImageView(d, w, h, static_cast<std::ptrdiff_t>(w) * static_cast<std::ptrdiff_t>(sizeof(T))) {}
  /// @brief Views of mutable pixels convert to views of const pixels.
  template <typename U>
  ImageView(const ImageView<U>& other)  // NOLINT(google-explicit-constructor): like T* -> const T*
    requires std::is_same_v<T, const U>
      : data(other.data), width(other.width), height(other.height), stride(other.stride) {}

  T* row(int y) const {
    using Byte = std::conditional_t<std::is_const_v<T>, const std::uint8_t, std::uint8_t>;
    return reinterpret_cast<T*>(reinterpret_cast<Byte*>(data) + stride * y);
  }
  T& at(int x, int y) const { return row(y)[x]; }
  bool empty() const { return data == nullptr || width <= 0 || height <= 0; }
  cv::Size size() const { return {width, height}; }
  /// @brief Rows [y0, y1) as a view of their own.
  ImageView rows(int y0, int y1) const { return {row(y0), width, y1 - y0, stride}; }
};

using GrayView = ImageView<std::uint8_t>;
using ConstGrayView = ImageView<const std::uint8_t>;
using BgrView = ImageView<Bgr8>;
using ConstBgrView = ImageView<const Bgr8>;
using Disparity16View = ImageView<std::uint16_t>;
using ConstDisparity16View = ImageView<const std::uint16_t>;

namespace detail {
template <typename T>
constexpr int cv_type_of() {
  using U = std::remove_const_t<T>;
  if constexpr (std::is_same_v<U, std::uint8_t>) return CV_8UC1;
  else if constexpr (std::is_same_v<U, Bgr8>) return CV_8UC3;
  else if constexpr (std::is_same_v<U, std::uint16_t>) return CV_16UC1;
  else if constexpr (std::is_same_v<U, std::int16_t>) return CV_16SC1;
  else if constexpr (std::is_same_v<U, float>) return CV_32FC1;
  else static_assert(sizeof(U) == 0, "no cv::Mat type for this pixel type");
}
}  // namespace detail

/// @brief A view of a cv::Mat's pixels (no copy).
/// @throws Error when the Mat's type does not match T; `what` names the argument.
template <typename T>
ImageView<T> view(const cv::Mat& mat, const char* what = "image") {
  if (mat.type() != detail::cv_type_of<T>() || mat.dims != 2) {
    throw Error(std::string(what) + ": expected a " + cv::typeToString(detail::cv_type_of<T>()) +
                " image, got " + cv::typeToString(mat.type()));
  }
  return {reinterpret_cast<T*>(mat.data), mat.cols, mat.rows, static_cast<std::ptrdiff_t>(mat.step[0])};
}

/// @brief A cv::Mat header over a view's pixels (no copy; the Mat does not own them).
template <typename T>
cv::Mat to_mat(const ImageView<T>& v) {
  return cv::Mat(v.height, v.width, detail::cv_type_of<T>(),
                 const_cast<void*>(static_cast<const void*>(v.data)), static_cast<std::size_t>(v.stride));
}

}  // namespace stereo
