#pragma once
// The directory of this user's shm segments (see icom/shm_names.hpp for how it is chosen),
// opened once per process: segments are created, opened and removed relative to its
// descriptor (openat), so a path changed under us cannot redirect them.

#include <string>
#include <string_view>

namespace icom::internal {

struct __attribute__((visibility("hidden"))) SegmentDirectory {
  std::string path;  // absolute, for messages and tools
  int fd = -1;       // O_DIRECTORY, kept open for the life of the process
};

// The process' directory, chosen and opened at the first call. @throws Error.
__attribute__((visibility("hidden"))) const SegmentDirectory& segment_directory();

// "icom.<uid>.<system>.<hash8>.<topic>.<hash16>" (a file name in the directory).
__attribute__((visibility("hidden"))) std::string segment_file_name(std::string_view system,
                                                                    std::string_view topic);
// What every segment file name of `system` starts with (and no other system's).
__attribute__((visibility("hidden"))) std::string segment_file_prefix(std::string_view system);

}  // namespace icom::internal
