#include "shm/segment.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>
#include <utility>

#include "channel/channel.hpp"
#include "icom/error.hpp"
#include "shm/directory.hpp"

namespace icom::internal {
namespace {

// A creator initialises a segment in microseconds; one that is not ready after this long
// was left by a process that died in between.
constexpr auto ready_timeout = std::chrono::seconds(2);

std::string full_path(const std::string& name) {
  return segment_directory().path + "/" + name;
}

std::string describe(const std::string& name, std::string_view topic) {
  return "shared-memory segment '" + full_path(name) + "' of topic '" + std::string(topic) + "'";
}

[[noreturn]] void fail(const std::string& what, const char* call, int error) {
  throw Error(what + ": " + call + " failed: " + std::strerror(error));
}

class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) noexcept : fd_(fd) {}
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  int get() const noexcept { return fd_; }
  int release() noexcept { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

std::byte* map(int fd, std::size_t size, const std::string& what) {
  void* address = ::mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  if (address == MAP_FAILED) fail(what, "mmap", errno);
  return static_cast<std::byte*>(address);
}

}  // namespace

ShmSegment::ShmSegment(std::string name, std::byte* base, std::size_t size, ino_t inode, int fd) noexcept
    : name_(std::move(name)), inode_(inode), fd_(fd) {
  base_ = base;
  size_ = size;
}

ShmSegment::~ShmSegment() {
  if (base_) ::munmap(base_, size_);
  if (fd_ >= 0) ::close(fd_);  // drops our flock
}

std::string ShmSegment::path() const {
  return full_path(name_);
}

std::string ShmSegment::removal_hint(const std::string& name) {
  return "stop the processes that use it, or remove it with: rm '" + full_path(name) + "'";
}

bool ShmSegment::sole_user() noexcept {
  return ::flock(fd_, LOCK_EX | LOCK_NB) == 0;
}

std::shared_ptr<ShmSegment> ShmSegment::create(const std::string& name, std::size_t size,
                                               std::string_view topic) {
  const std::string what = describe(name, topic);
  const int directory = segment_directory().fd;
  FileDescriptor fd(::openat(directory, name.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC,
                             S_IRUSR | S_IWUSR));
  if (fd.get() < 0) {
    if (errno == EEXIST) return nullptr;
    fail(what, "open", errno);
  }
  // Ours from the start: nobody may take it for unused while we initialise it.
  ::flock(fd.get(), LOCK_SH);
  struct stat info {};
  ::fstat(fd.get(), &info);
  if (::ftruncate(fd.get(), static_cast<off_t>(size)) != 0) {
    const int error = errno;
    ::unlinkat(directory, name.c_str(), 0);
    fail(what, "ftruncate", error);
  }
  try {
    std::byte* base = map(fd.get(), size, what);
    return std::make_shared<ShmSegment>(name, base, size, info.st_ino, fd.release());
  } catch (...) {
    ::unlinkat(directory, name.c_str(), 0);
    throw;
  }
}

std::shared_ptr<ShmSegment> ShmSegment::open(const std::string& name, std::string_view topic,
                                             OpenStatus& status) {
  const std::string what = describe(name, topic);
  FileDescriptor fd(::openat(segment_directory().fd, name.c_str(), O_RDWR | O_NOFOLLOW | O_CLOEXEC));
  if (fd.get() < 0) {
    if (errno == ENOENT) {
      status = OpenStatus::missing;
      return nullptr;
    }
    if (errno == ELOOP) throw Error(what + " is a symbolic link; refusing it");
    fail(what, "open", errno);
  }
  struct stat info {};
  if (::fstat(fd.get(), &info) != 0) fail(what, "fstat", errno);
  if (info.st_uid != ::geteuid())
    throw Error(what + " belongs to another user (uid " + std::to_string(info.st_uid) + ")");
  if (!S_ISREG(info.st_mode)) throw Error(what + " is not a regular file; refusing it");
  if ((info.st_mode & (S_IRWXG | S_IRWXO)) != 0)
    throw Error(what + " is accessible to other users; refusing it");

  // Wait until the creator has sized and initialised it.
  const auto give_up = std::chrono::steady_clock::now() + ready_timeout;
  for (;;) {
    if (::fstat(fd.get(), &info) != 0) fail(what, "fstat", errno);
    const auto size = static_cast<std::size_t>(info.st_size);
    if (size >= sizeof(SegmentHeader)) {
      std::byte* base = map(fd.get(), size, what);
      auto segment = std::make_shared<ShmSegment>(name, base, size, info.st_ino, -1);
      switch (Channel::readiness(base)) {
        case Channel::Readiness::ready:
          // Attached from here on (a replacer holds it exclusively: busy, look again).
          if (::flock(fd.get(), LOCK_SH | LOCK_NB) != 0) {
            status = OpenStatus::busy;
            return nullptr;
          }
          segment->fd_ = fd.release();
          status = OpenStatus::opened;
          return segment;
        case Channel::Readiness::corrupt:
          // No process holds a lock on it: its users are all gone, replace it like a stale one.
          if (::flock(fd.get(), LOCK_EX | LOCK_NB) == 0) {
            status = OpenStatus::stale;
            unlink_if_same(name, info.st_ino);
            return nullptr;
          }
          throw Error(what +
                      " is corrupt: bad magic (not an icom segment, or scribbled over) and still in use; " +
                      removal_hint(name));
        case Channel::Readiness::initialising: break;
      }
    }
    if (std::chrono::steady_clock::now() > give_up) {
      status = OpenStatus::stale;
      unlink_if_same(name, info.st_ino);
      return nullptr;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

void ShmSegment::unlink_if_same(const std::string& name, ino_t inode) noexcept {
  try {
    const int directory = segment_directory().fd;
    struct stat info {};
    if (::fstatat(directory, name.c_str(), &info, AT_SYMLINK_NOFOLLOW) == 0 && info.st_ino == inode) {
      ::unlinkat(directory, name.c_str(), 0);
    }
  } catch (...) {
  }
}

}  // namespace icom::internal
