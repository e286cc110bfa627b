#pragma once
/// @file
/// @brief Where icom keeps its shared-memory segments, for tools that list or remove them.
///
/// Each shm topic is one file, 0600, in a directory that only this user can create files in
/// (so no other local user can take a segment's name first and keep a system from
/// starting). The directory is chosen once per process:
///  1. `$ICOM_SHM_DIR` when set (created 0700 when missing);
///  2. else `$XDG_RUNTIME_DIR/icom` when XDG_RUNTIME_DIR is a directory of ours, mode 0700;
///  3. else, for root, `/run/icom` when /run is a tmpfs only root can write to;
///  4. else `/dev/shm/icom.<uid>`, created 0700. When another user made that name first,
///     root moves theirs aside (root owns /dev/shm); any other user gets an Error naming
///     the directory and ICOM_SHM_DIR.
/// It must be a directory (not a symbolic link) of this user that group and others cannot
/// write to. See docs/icom.md, "Shared memory".

#include <string>
#include <string_view>
#include <vector>

namespace icom {

/// @brief The directory of this user's segments, absolute (created when missing).
/// @throws Error when it cannot be used safely (another user's, a symlink, writable by
///         others, not a directory), naming it and what to do.
std::string shm_directory();

/// @brief The file of the shm segment of `topic` in the system (icom::Domain) `system`,
/// whether it exists or not: `shm_directory()/icom.<uid>.<system>.<hash>.<topic>.<hash>`
/// (characters outside [A-Za-z0-9_-] become '_', long parts are cut; the hashes keep
/// such names apart). @throws Error as shm_directory().
std::string shm_segment_path(std::string_view system, std::string_view topic);

/// @brief A file of the system's own beside its segments, for tools that need one (compage's
/// run lock): `shm_directory()/icom.<uid>.<system>.<hash>.<name>`. No segment has that name
/// (a segment's ends in a hash), and shm_segments() lists it. @throws Error as shm_directory().
std::string shm_system_file(std::string_view system, std::string_view name);

/// @brief The segments of `system` that exist now (full paths, sorted; no other system's).
/// @throws Error as shm_directory().
std::vector<std::string> shm_segments(std::string_view system);

}  // namespace icom
