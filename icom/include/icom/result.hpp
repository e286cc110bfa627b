#pragma once
/// @file result.hpp
/// @brief Errors of the messaging hot path: Errc, ErrorInfo and Result<T>.
///
/// Loaning, publishing and receiving never throw and never allocate; they return a
/// Result<T> that holds either the value or an ErrorInfo (an Errc plus the topic's name).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

namespace icom {

/// @brief Why a hot-path operation did not succeed.
enum class Errc : std::uint8_t {
  timeout = 1,    ///< nothing arrived (or no slot/room became free) before the deadline
  stopped,        ///< the endpoint was closed or its Domain shut down
  too_large,      ///< the message exceeds the topic's max_payload
  would_block,    ///< keep_latest: every slot is held by receivers; nothing was written
  type_mismatch,  ///< the data does not match the endpoint's message type
  corrupt,        ///< shared state failed a bounds or consistency check
  closed,         ///< the endpoint is empty (moved from) or the peer is gone
};

/// @brief A short, fixed description of an error code ("timed out", ...).
std::string_view to_string(Errc code) noexcept;

/// @brief An error code and the topic it happened on.
///
/// topic() refers to the endpoint's own copy of the topic name: use it (or message()) while
/// the endpoint lives. Thread-safety: an immutable value.
class ErrorInfo {
 public:
  constexpr ErrorInfo(Errc code, std::string_view topic = {}) noexcept : code_(code), topic_(topic) {}
  constexpr Errc code() const noexcept { return code_; }
  constexpr std::string_view topic() const noexcept { return topic_; }
  /// @brief "topic 'stereo/raw': timed out" (allocates; not for the hot path).
  std::string message() const;
  friend constexpr bool operator==(const ErrorInfo& error, Errc code) noexcept { return error.code_ == code; }

 private:
  Errc code_;
  std::string_view topic_;
};

namespace internal {
/// Called when value() is used on a failed Result: a programming error, so it aborts.
[[noreturn]] void bad_result_access(const ErrorInfo& error) noexcept;
}  // namespace internal

/// @brief Either a T or an ErrorInfo, like C++23's std::expected<T, ErrorInfo>.
///
/// Thread-safety: a value type; not synchronised.
template <class T>
class [[nodiscard]] Result {
  static_assert(!std::is_reference_v<T>, "Result holds values");

 public:
  Result(T value) noexcept(std::is_nothrow_move_constructible_v<T>) : value_(std::move(value)) {}
  Result(ErrorInfo error) noexcept : error_(error) {}
  Result(Errc code, std::string_view topic = {}) noexcept : error_(code, topic) {}

  bool ok() const noexcept { return value_.has_value(); }
  explicit operator bool() const noexcept { return ok(); }

  /// @brief The value; calling it on an error aborts with the error's message.
  T& value() & noexcept { check(); return *value_; }
  const T& value() const& noexcept { check(); return *value_; }
  T&& value() && noexcept { check(); return std::move(*value_); }
  T& operator*() & noexcept { return value(); }
  const T& operator*() const& noexcept { return value(); }
  T&& operator*() && noexcept { return std::move(*this).value(); }
  T* operator->() noexcept { return &value(); }
  const T* operator->() const noexcept { return &value(); }

  /// @brief The error; meaningful only when !ok().
  const ErrorInfo& error() const noexcept { return error_; }

 private:
  void check() const noexcept {
    if (!value_) internal::bad_result_access(error_);
  }
  std::optional<T> value_;
  ErrorInfo error_{Errc::closed};
};

/// @brief Success or an ErrorInfo.
template <>
class [[nodiscard]] Result<void> {
 public:
  Result() noexcept = default;
  Result(ErrorInfo error) noexcept : error_(error), ok_(false) {}
  Result(Errc code, std::string_view topic = {}) noexcept : error_(code, topic), ok_(false) {}
  bool ok() const noexcept { return ok_; }
  explicit operator bool() const noexcept { return ok_; }
  const ErrorInfo& error() const noexcept { return error_; }

 private:
  ErrorInfo error_{Errc::closed};
  bool ok_ = true;
};

}  // namespace icom
