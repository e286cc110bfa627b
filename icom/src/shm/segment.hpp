#pragma once
// ShmSegment: one shared-memory segment (a file in the user's segment directory, see
// shm/directory.hpp) mapped into this process.
//
// Every process attached to a segment holds a shared flock() on it for as long as it is
// attached (the kernel drops it when the process dies, whatever it did to the segment's
// memory), so "does any live process still use it?" has an answer that no scribble can
// fake: sole_user().

#include <sys/types.h>

#include <memory>
#include <string>
#include <string_view>

#include "channel/memory.hpp"

namespace icom::internal {

class ShmSegment final : public ChannelMemory {
 public:
  enum class OpenStatus { opened, missing, stale, busy };
  const char* kind() const noexcept override { return "shm"; }

  // Creates `name` exclusively (O_CREAT | O_EXCL | O_NOFOLLOW, mode 0600) with `size` zeroed
  // bytes; nullptr when it exists already. @throws Error on any other failure.
  static std::shared_ptr<ShmSegment> create(const std::string& name, std::size_t size,
                                            std::string_view topic);
  // Opens an existing segment and waits for its creator to finish initialising it. Status
  // `missing`: it vanished; `stale`: it was removed, as it never became ready (its creator
  // died) or has a corrupt header and no live process uses it; `busy`: another process is
  // replacing it. @throws Error when it belongs to another user, is accessible to others, or
  // is corrupt while live processes use it (the message says how to remove it).
  static std::shared_ptr<ShmSegment> open(const std::string& name, std::string_view topic,
                                          OpenStatus& status);
  // Removes the name if it still refers to this segment (not to a newer one).
  static void unlink_if_same(const std::string& name, ino_t inode) noexcept;
  // "remove it with: rm '<path>'": for the messages about corrupt segments.
  static std::string removal_hint(const std::string& name);

  ~ShmSegment() override;
  void on_last_leave() noexcept override { unlink_if_same(name_, inode_); }
  void unlink() noexcept { unlink_if_same(name_, inode_); }
  // True when no other process is attached (live): then it is ours to replace. Our shared
  // lock becomes exclusive (when true) or is dropped (false): call it only before leaving.
  bool sole_user() noexcept;
  const std::string& name() const noexcept { return name_; }
  // The full path, for messages.
  std::string path() const;
  ino_t inode() const noexcept { return inode_; }

  ShmSegment(std::string name, std::byte* base, std::size_t size, ino_t inode, int fd) noexcept;

 private:
  std::string name_;
  ino_t inode_;
  int fd_;  // holds the flock
};

}  // namespace icom::internal
