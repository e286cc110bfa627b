#pragma once
// Small text helpers shared by the configuration code (private).

#include <string>
#include <string_view>
#include <vector>

namespace compage::detail {

std::string_view trim(std::string_view text) noexcept;
std::string to_lower(std::string_view text);
/// Splits on commas and newlines, trimming each element. "" gives no elements.
std::vector<std::string> split_list(std::string_view text);
/// Levenshtein distance, for "did you mean" suggestions.
std::size_t edit_distance(std::string_view a, std::string_view b);
/// The closest candidate if it is close enough to be a plausible typo, else "".
std::string closest_match(std::string_view word, const std::vector<std::string>& candidates);
/// " (did you mean 'x'?)" or "".
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);
std::string join(const std::vector<std::string>& items, std::string_view separator);

}  // namespace compage::detail
