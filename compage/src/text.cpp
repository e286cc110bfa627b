#include "text.hpp"

#include <algorithm>
#include <cctype>

namespace compage::detail {

std::string_view trim(std::string_view text) noexcept {
  const auto is_space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  while (!text.empty() && is_space(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
  return text;
}

std::string to_lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::vector<std::string> split_list(std::string_view text) {
  // A value continued on indented lines (inih joins them with '\n') reads as if the line
  // breaks were commas; a comma right before the break is not doubled.
  std::string normalized;
  for (const char c : trim(text)) {
    if (c == '\n') {
      const std::string_view so_far = trim(normalized);
      if (!so_far.empty() && so_far.back() != ',') normalized += ',';
    } else {
      normalized += c;
    }
  }
  std::vector<std::string> out;
  const std::string_view all = trim(normalized);
  if (all.empty()) return out;
  std::size_t begin = 0;
  while (true) {
    const std::size_t end = all.find(',', begin);
    const std::size_t stop = end == std::string_view::npos ? all.size() : end;
    out.emplace_back(trim(all.substr(begin, stop - begin)));
    if (end == std::string_view::npos) break;
    begin = end + 1;
  }
  return out;  // empty elements ("1,,2", "1,") are kept for the caller to report
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + cost});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string closest_match(std::string_view word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::string::npos;
  const std::string lowered = to_lower(word);
  for (const auto& candidate : candidates) {
    const std::size_t d = edit_distance(lowered, to_lower(candidate));
    if (d < best_distance) {
      best_distance = d;
      best = candidate;
    }
  }
  const std::size_t limit = std::max<std::size_t>(2, word.size() / 3);
  return best_distance <= limit ? best : std::string{};
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  const std::string match = closest_match(word, candidates);
  return match.empty() ? std::string{} : " (did you mean '" + match + "'?)";
}

std::string join(const std::vector<std::string>& items, std::string_view separator) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i != 0) out += separator;
    out += items[i];
  }
  return out;
}

}  // namespace compage::detail
