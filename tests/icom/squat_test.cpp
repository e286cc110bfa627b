// Name squatting (issue 14): another local user creates what our segments would be called
// first. Segments live in a directory only this user can create files in (icom/shm_names.hpp),
// so that user cannot keep a system from starting. The squatter is real: a process of uid
// 65534 (nobody), forked and setresuid'd, or started with setpriv; the tests need root.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/statfs.h>
#include <sys/wait.h>
#include <unistd.h>

#include <linux/magic.h>

#include <cstdio>
#include <filesystem>
#include <functional>

#include "icom/shm_names.hpp"
#include "peer_process.hpp"
#include "test_support.hpp"

namespace {

using namespace std::chrono_literals;
using icom_test::Pose;
constexpr uid_t nobody = 65534;

// Runs `body` in a child process as uid/gid `nobody`; its exit status (0: body returned true).
int as_nobody(const std::function<bool()>& body) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::setresgid(nobody, nobody, nobody) != 0 || ::setresuid(nobody, nobody, nobody) != 0) ::_exit(2);
    ::_exit(body() ? 0 : 1);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// The segment name icom used before issue 14: /dev/shm/icom.<uid>.<system>.<topic>.<hash>.
std::string old_style_path(const std::string& system, const std::string& topic) {
  auto sanitise = [](const std::string& text) {
    std::string out;
    for (const char c : text)
      out += std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-' ? c : '_';
    return out;
  };
  std::string key = system;
  key += '\0';
  key += topic;
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const char c : key) hash = (hash ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(hash));
  return "/dev/shm/icom." + std::to_string(::geteuid()) + "." + sanitise(system) + "." + sanitise(topic) +
         "." + hex;
}

class Squatting : public ::testing::Test {
 protected:
  void SetUp() override {
    if (::geteuid() != 0) GTEST_SKIP() << "needs root (to act as another user)";
  }
};

TEST_F(Squatting, SquattedSegmentNamesDoNotStopASystem) {
  const std::string system = icom_test::unique_system("squat");
  icom::Domain domain(system);
  const std::string old_name = old_style_path(system, "pose");
  const std::string new_name = domain.segment_name("pose");
  // The squatter takes the predictable names: where icom used to put the segment, and where
  // it puts it now (which it cannot: the directory is ours, 0700).
  EXPECT_EQ(as_nobody([&] {
              const int fd = ::open(old_name.c_str(), O_CREAT | O_EXCL | O_WRONLY, 0644);
              if (fd < 0) return false;
              ::close(fd);
              return ::open(new_name.c_str(), O_CREAT | O_EXCL | O_WRONLY, 0644) < 0 && errno == EACCES;
            }),
            0);
  struct stat info {};
  ASSERT_EQ(::stat(old_name.c_str(), &info), 0);
  EXPECT_EQ(info.st_uid, nobody);
  {
    const icom::TopicOptions options{.name = "pose", .transport = icom::Transport::shm};
    auto pub = domain.publisher<Pose>(options);
    auto sub = domain.subscriber<Pose>(options);
    ASSERT_TRUE(pub.publish(Pose{0, 0, 0, 4}).ok());
    EXPECT_EQ(sub.receive(1s).value()->id, 4u);
  }
  ::unlink(old_name.c_str());
  // The directory is ours and private.
  ASSERT_EQ(::lstat(icom::shm_directory().c_str(), &info), 0);
  EXPECT_TRUE(S_ISDIR(info.st_mode));
  EXPECT_EQ(info.st_uid, ::geteuid());
  EXPECT_EQ(info.st_mode & 077, 0u);
  EXPECT_TRUE(icom::shm_segments(system).empty());
}

// The fallback directory /dev/shm/icom.0 taken first by another user: root moves the
// squatter aside (it owns /dev/shm) and starts. In a mount namespace with a /dev/shm of its
// own, so the tests beside it keep theirs; the peer is a fresh process (the directory is
// chosen once per process).
TEST_F(Squatting, SquattedDirectoryDoesNotStopRoot) {
  if (std::system("unshare -m true >/dev/null 2>&1") != 0) GTEST_SKIP() << "no mount namespaces here";
  struct statfs run {};
  const bool run_is_tmpfs = ::statfs("/run", &run) == 0 && run.f_type == TMPFS_MAGIC;
  const std::string script =
      "mount -t tmpfs -o mode=1777 icom-test /dev/shm || exit 90; "
      "setpriv --reuid=65534 --regid=65534 --clear-groups sh -c "
      "'mkdir -m 0777 /dev/shm/icom.0 && touch /dev/shm/icom.0/x' || exit 91; "
      "env -u ICOM_SHM_DIR -u XDG_RUNTIME_DIR " ICOM_TEST_PEER
      " publish system=squat-dir topic=t count=1 || exit 92; "
      "echo owner $(stat -c %u /dev/shm/icom.0); ls -d /dev/shm/icom.0.squatted.* >/dev/null && echo aside";
  test_support::ChildProcess child({"unshare", "-m", "--propagation", "private", "sh", "-c", script});
  ASSERT_TRUE(child.expect("done")) << testing::PrintToString(child.other_lines());
  if (!run_is_tmpfs) {  // root uses /dev/shm/icom.0 (else /run/icom: nothing to squat)
    EXPECT_TRUE(child.expect("owner 0"));
    EXPECT_TRUE(child.expect("aside"));
  }
  EXPECT_EQ(child.wait(), 0);
}

// A directory icom is told to use (ICOM_SHM_DIR) that another user made: a clear error that
// names it and the way out, not a crash or a segment in someone else's directory.
TEST_F(Squatting, ForeignShmDirIsRefusedWithItsName) {
  const std::string directory = "/tmp/icom-squat-" + std::to_string(::getpid());
  ASSERT_EQ(as_nobody([&] { return ::mkdir(directory.c_str(), 0777) == 0; }), 0);
  test_support::ChildProcess child({"env", "ICOM_SHM_DIR=" + directory, ICOM_TEST_PEER, "publish",
                                    "system=squat-env", "topic=t", "count=1"});
  const auto error = child.expect("error");
  ASSERT_TRUE(error);
  EXPECT_NE(error->find("'" + directory + "'"), std::string::npos) << *error;
  EXPECT_NE(error->find("belongs to another user"), std::string::npos) << *error;
  EXPECT_NE(error->find("ICOM_SHM_DIR"), std::string::npos) << *error;
  EXPECT_EQ(child.wait(), 3);
  std::filesystem::remove_all(directory);
}

}  // namespace
