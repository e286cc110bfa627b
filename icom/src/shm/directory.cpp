#include "shm/directory.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <linux/magic.h>
#include <sys/stat.h>
#include <sys/statfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <vector>

#include "channel/layout.hpp"
#include "icom/error.hpp"
#include "icom/shm_names.hpp"

namespace icom::internal {
namespace {

std::string sanitise(std::string_view text, std::size_t limit) {
  std::string out;
  for (const char c : text.substr(0, limit)) {
    const bool plain =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    out += plain ? c : '_';
  }
  return out;
}

std::string hex(std::uint64_t value, int digits) {
  char text[17];
  std::snprintf(text, sizeof text, "%0*llx", digits, static_cast<unsigned long long>(value));
  return text;
}

std::string mode_text(mode_t mode) {
  char text[8];
  std::snprintf(text, sizeof text, "%04o", static_cast<unsigned>(mode & 07777));
  return text;
}

// Why `info` (of a directory we would keep segments in) is not safe, or "".
std::string unsafe(const struct stat& info) {
  if (!S_ISDIR(info.st_mode)) return "is not a directory";
  if (info.st_uid != ::geteuid()) return "belongs to another user (uid " + std::to_string(info.st_uid) + ")";
  if ((info.st_mode & (S_IWGRP | S_IWOTH)) != 0)
    return "is writable by other users (mode " + mode_text(info.st_mode) + ")";
  return "";
}

// Opens `path`, creating it 0700 when missing; -1 and `why` when it is not a directory of
// ours that only we can write to (a symbolic link is refused: O_NOFOLLOW).
int open_private(const std::string& path, std::string& why) {
  if (::mkdir(path.c_str(), S_IRWXU) != 0 && errno != EEXIST) {
    why = std::string("cannot be created: ") + std::strerror(errno);
    return -1;
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) {
    why = errno == ELOOP || errno == ENOTDIR ? "is not a directory (a symbolic link or a file)"
                                             : std::string("cannot be opened: ") + std::strerror(errno);
    return -1;
  }
  struct stat info {};
  if (::fstat(fd, &info) != 0) {
    why = std::string("fstat failed: ") + std::strerror(errno);
  } else {
    why = unsafe(info);
  }
  if (!why.empty()) {
    ::close(fd);
    return -1;
  }
  return fd;
}

bool on_tmpfs(int fd) {
  struct statfs info {};
  return ::fstatfs(fd, &info) == 0 && (info.f_type == TMPFS_MAGIC || info.f_type == RAMFS_MAGIC);
}

// XDG_RUNTIME_DIR, when it is a directory of ours that nobody else can enter (as systemd
// makes it: /run/user/<uid>, 0700, tmpfs).
std::string runtime_directory() {
  const char* value = std::getenv("XDG_RUNTIME_DIR");
  if (value == nullptr || value[0] != '/') return "";
  struct stat info {};
  if (::lstat(value, &info) != 0 || !S_ISDIR(info.st_mode) || info.st_uid != ::geteuid() ||
      (info.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    return "";
  }
  return std::string(value) + "/icom";
}

// /run/icom for root, when /run is a tmpfs only root can create files in.
std::string run_directory() {
  if (::geteuid() != 0) return "";
  struct stat info {};
  if (::lstat("/run", &info) != 0 || !S_ISDIR(info.st_mode) || info.st_uid != 0 ||
      (info.st_mode & (S_IWGRP | S_IWOTH)) != 0) {
    return "";
  }
  const int fd = ::open("/run", O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return "";
  const bool tmpfs = on_tmpfs(fd);
  ::close(fd);
  return tmpfs ? "/run/icom" : "";
}

[[noreturn]] void refuse(const std::string& path, const std::string& why, const char* source = "") {
  throw Error("shared-memory directory '" + path + "'" + source + " " + why +
              "; icom keeps this user's segments there only if it is a directory of this user that "
              "others cannot write to. Set ICOM_SHM_DIR to such a directory (or run with XDG_RUNTIME_DIR "
              "set), or remove '" +
              path + "' if it is not yours");
}

SegmentDirectory choose() {
  SegmentDirectory out;
  std::string why;
  if (const char* chosen = std::getenv("ICOM_SHM_DIR"); chosen != nullptr && chosen[0] != '\0') {
    out.path = chosen;
    if (out.path[0] != '/') throw Error("ICOM_SHM_DIR='" + out.path + "' is not an absolute path");
    out.fd = open_private(out.path, why);
    if (out.fd < 0) refuse(out.path, why, " (ICOM_SHM_DIR)");
  } else if (std::string runtime = runtime_directory();
             !runtime.empty() || !(runtime = run_directory()).empty()) {
    out.path = runtime;
    out.fd = open_private(out.path, why);
    if (out.fd < 0) refuse(out.path, why);
  } else {
    // /dev/shm is world-writable (1777): anybody may take this name first.
    out.path = "/dev/shm/icom." + std::to_string(::geteuid());
    out.fd = open_private(out.path, why);
    struct stat parent {};
    if (out.fd < 0 && ::lstat("/dev/shm", &parent) == 0 && parent.st_uid == ::geteuid()) {
      // We own /dev/shm (root), so the sticky bit lets us move a squatter's entry aside
      // (rename does not follow a symbolic link); it stays there, renamed, for inspection.
      const std::string aside = out.path + ".squatted." + std::to_string(::getpid());
      if (::rename(out.path.c_str(), aside.c_str()) == 0) {
        std::fprintf(stderr, "icom: '%s' %s: moved it aside to '%s'\n", out.path.c_str(), why.c_str(),
                     aside.c_str());
        out.fd = open_private(out.path, why);
      }
    }
    if (out.fd < 0) refuse(out.path, why);
  }
  if (!on_tmpfs(out.fd)) {
    std::fprintf(stderr,
                 "icom: shared-memory directory '%s' is not on a tmpfs: segments are files there, "
                 "and the kernel may write their pages back to disk\n",
                 out.path.c_str());
  }
  return out;
}

}  // namespace

const SegmentDirectory& segment_directory() {
  // Chosen once; a failure is not cached (the user may fix it and try again).
  static std::mutex mutex;
  static SegmentDirectory directory;
  std::lock_guard lock(mutex);
  if (directory.fd < 0) directory = choose();
  return directory;
}

std::string segment_file_prefix(std::string_view system) {
  return "icom." + std::to_string(::geteuid()) + "." + sanitise(system, 48) + "." +
         hex(fnv1a(system.data(), system.size()) & 0xffffffffULL, 8) + ".";
}

std::string segment_file_name(std::string_view system, std::string_view topic) {
  std::string key(system);
  key += '\0';
  key += topic;
  return segment_file_prefix(system) + sanitise(topic, 96) + "." + hex(fnv1a(key.data(), key.size()), 16);
}

}  // namespace icom::internal

namespace icom {

std::string shm_directory() {
  return internal::segment_directory().path;
}

std::string shm_segment_path(std::string_view system, std::string_view topic) {
  return shm_directory() + "/" + internal::segment_file_name(system, topic);
}

std::string shm_system_file(std::string_view system, std::string_view name) {
  return shm_directory() + "/" + internal::segment_file_prefix(system) + std::string(name);
}

std::vector<std::string> shm_segments(std::string_view system) {
  const internal::SegmentDirectory& directory = internal::segment_directory();
  const std::string prefix = internal::segment_file_prefix(system);
  std::vector<std::string> out;
  const int fd = ::openat(directory.fd, ".", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return out;
  DIR* listing = ::fdopendir(fd);
  if (listing == nullptr) {
    ::close(fd);
    return out;
  }
  while (const dirent* entry = ::readdir(listing)) {
    const std::string_view name(entry->d_name);
    if (name.substr(0, prefix.size()) == prefix) out.push_back(directory.path + "/" + std::string(name));
  }
  ::closedir(listing);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace icom
