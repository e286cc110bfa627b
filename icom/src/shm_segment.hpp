#pragma once
// ShmSegment: one POSIX shared-memory object mapped into this process.

#include <sys/types.h>

#include <memory>
#include <string>
#include <string_view>

#include "channel_memory.hpp"

namespace icom::internal {

class ShmSegment final : public ChannelMemory {
 public:
  enum class OpenStatus { opened, missing, stale };

  // Creates `name` exclusively (O_CREAT | O_EXCL, mode 0600) with `size` zeroed bytes;
  // nullptr when it exists already. @throws Error on any other failure.
  static std::shared_ptr<ShmSegment> create(const std::string& name, std::size_t size, std::string_view topic);
  // Opens an existing segment and waits for its creator to finish initialising it. Status
  // `missing`: it vanished; `stale`: never became ready (its creator died). @throws Error
  // when it belongs to another user or is readable by others.
  static std::shared_ptr<ShmSegment> open(const std::string& name, std::string_view topic, OpenStatus& status);
  // Removes the name if it still refers to this segment (not to a newer one).
  static void unlink_if_same(const std::string& name, ino_t inode) noexcept;

  ~ShmSegment() override;
  void on_last_leave() noexcept override { unlink_if_same(name_, inode_); }
  void unlink() noexcept { unlink_if_same(name_, inode_); }
  const std::string& name() const noexcept { return name_; }
  ino_t inode() const noexcept { return inode_; }

  ShmSegment(std::string name, std::byte* base, std::size_t size, ino_t inode) noexcept;
 private:
  std::string name_;
  ino_t inode_;
};

}  // namespace icom::internal
