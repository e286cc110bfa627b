// The [system] section (its keys: builtin_keys.cpp) and the [dds] section (icom's table).

#include <fmt/format.h>

#include <icom/error.hpp>

#include "builtin_keys.hpp"
#include "text.hpp"

namespace compage::config {

void Validator::read_system(const Section& section, SystemConfig& config) {
  for (const auto& s : section.settings) {
    const SystemKey* key = find_key(system_keys(), s.key);
    if (key == nullptr) {
      unknown_key(section, s, {&system_schema()});
      continue;
    }
    if (const auto value = parse(section, s, key->parameter)) key->bind(*this, config, *value);
  }
}

// [dds]: every key goes through icom::set_dds_option (icom::DdsSettings, icom::dds_keys()).
void Validator::read_dds(const Section& section, SystemConfig& config) {
  std::vector<std::string> known;
  for (const auto& key : icom::dds_keys()) known.emplace_back(key.key);
  for (const auto& s : section.settings) {
    if (std::find(known.begin(), known.end(), s.key) == known.end()) {
      error(fmt::format("{}: [dds] unknown key '{}'{}; [dds] keys: {}", where(s), s.key,
                        detail::did_you_mean(s.key, known), detail::join(known, ", ")));
      continue;
    }
    try {
      icom::set_dds_option(config.dds, s.key, detail::trim(s.value));
    } catch (const icom::Error& e) {
      error(fmt::format("{}: [dds] {}: {}", where(s), s.key, e.what()));
    }
  }
  try {
    config.dds.validate();
  } catch (const icom::Error& e) {
    error(fmt::format("{}: [dds] {}", where(section), e.what()));
  }
}

}  // namespace compage::config
