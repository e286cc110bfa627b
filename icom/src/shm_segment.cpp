#include "shm_segment.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

#include "channel.hpp"
#include "icom/error.hpp"

namespace icom::internal {
namespace {

// A creator initialises a segment in microseconds; one that is not ready after this long
// was left by a process that died in between.
constexpr auto ready_timeout = std::chrono::seconds(2);

std::string describe(const std::string& name, std::string_view topic) {
  return "shared-memory segment '" + name + "' of topic '" + std::string(topic) + "'";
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

 private:
  int fd_;
};

std::byte* map(int fd, std::size_t size, const std::string& what) {
  void* address = ::mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  if (address == MAP_FAILED) fail(what, "mmap", errno);
  return static_cast<std::byte*>(address);
}

}  // namespace

ShmSegment::ShmSegment(std::string name, std::byte* base, std::size_t size, ino_t inode) noexcept
    : name_(std::move(name)), inode_(inode) {
  base_ = base;
  size_ = size;
}

ShmSegment::~ShmSegment() {
  if (base_) ::munmap(base_, size_);
}

std::shared_ptr<ShmSegment> ShmSegment::create(const std::string& name, std::size_t size, std::string_view topic) {
  const std::string what = describe(name, topic);
  FileDescriptor fd(::shm_open(name.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, S_IRUSR | S_IWUSR));
  if (fd.get() < 0) {
    if (errno == EEXIST) return nullptr;
    fail(what, "shm_open", errno);
  }
  struct stat info {};
  ::fstat(fd.get(), &info);
  if (::ftruncate(fd.get(), static_cast<off_t>(size)) != 0) {
    const int error = errno;
    ::shm_unlink(name.c_str());
    fail(what, "ftruncate", error);
  }
  try {
    return std::make_shared<ShmSegment>(name, map(fd.get(), size, what), size, info.st_ino);
  } catch (...) {
    ::shm_unlink(name.c_str());
    throw;
  }
}

std::shared_ptr<ShmSegment> ShmSegment::open(const std::string& name, std::string_view topic, OpenStatus& status) {
  const std::string what = describe(name, topic);
  FileDescriptor fd(::shm_open(name.c_str(), O_RDWR | O_CLOEXEC, 0));
  if (fd.get() < 0) {
    if (errno == ENOENT) {
      status = OpenStatus::missing;
      return nullptr;
    }
    fail(what, "shm_open", errno);
  }
  struct stat info {};
  if (::fstat(fd.get(), &info) != 0) fail(what, "fstat", errno);
  if (info.st_uid != ::geteuid()) throw Error(what + " belongs to another user (uid " + std::to_string(info.st_uid) + ")");
  if ((info.st_mode & (S_IRWXG | S_IRWXO)) != 0) throw Error(what + " is accessible to other users; refusing it");

  // Wait until the creator has sized and initialised it.
  const auto give_up = std::chrono::steady_clock::now() + ready_timeout;
  for (;;) {
    if (::fstat(fd.get(), &info) != 0) fail(what, "fstat", errno);
    const auto size = static_cast<std::size_t>(info.st_size);
    if (size >= sizeof(SegmentHeader)) {
      std::byte* base = map(fd.get(), size, what);
      auto segment = std::make_shared<ShmSegment>(name, base, size, info.st_ino);
      switch (Channel::readiness(base)) {
        case Channel::Readiness::ready:
          status = OpenStatus::opened;
          return segment;
        case Channel::Readiness::corrupt:
          throw Error(what + " is corrupt: bad magic (not an icom segment, or scribbled over)");
        case Channel::Readiness::initialising:
          break;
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
  const int fd = ::shm_open(name.c_str(), O_RDONLY | O_CLOEXEC, 0);
  if (fd < 0) return;
  struct stat info {};
  const bool same = ::fstat(fd, &info) == 0 && info.st_ino == inode;
  ::close(fd);
  if (same) ::shm_unlink(name.c_str());
}

}  // namespace icom::internal
