#pragma once
// `compage status`: the client of the control protocol (control_protocol.hpp). Asks every
// process of a running system and merges their answers into one document.

#include <chrono>
#include <string>

#include <nlohmann/json.hpp>

#include "compage/config.hpp"

namespace compage::runtime {

/// The document of one whole system: every host's processes asked (in parallel), merged.
/// On one host, the runs are those the system's lock file lists (running_launchers()); of
/// those, the runs of `config`'s instances (a .ini that joins another shows its own run).
/// Processes that do not answer are listed with "reachable": false and the reason.
nlohmann::json query_status(const SystemConfig& config, std::chrono::milliseconds timeout);

/// The human-readable view of query_status()'s document.
std::string format_status(const nlohmann::json& status);

}  // namespace compage::runtime
