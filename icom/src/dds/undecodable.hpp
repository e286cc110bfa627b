#pragma once
// Samples Cyclone could not deserialise, counted from its log.
//
// A sample that Cyclone itself cannot deserialise (its default serdata normalises the CDR of
// the ROS 2 image type on receipt: a bad string or sequence length) never reaches a reader, so
// the reader's decoder cannot count it. Cyclone says so only in a warning ("data(application,
// ...): GUID #SEQ: deserialization TOPIC/TYPE failed (...)", q_receive.c), so icom installs
// Cyclone's log sink (once per process, with the first participant), counts those per domain
// and DDS topic, and every icom reader of that topic adds the count since its creation to its
// `dropped`. Every line still goes to standard error, as with Cyclone's default sink.

#include <dds/dds.h>

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

namespace icom::internal {

// Thread-safe; one per process, never destroyed (Cyclone may log until exit).
class Undecodable {
 public:
  static Undecodable& instance();
  // Installs the log sink (once per process).
  void install();
  // The count of undecodable samples of DDS topic `topic` in domain `domain`.
  std::shared_ptr<std::atomic<std::uint64_t>> counter(std::uint32_t domain, const std::string& topic);

 private:
  static void sink(void*, const dds_log_data_t* data);
  void count(std::uint32_t domain, const std::string& topic);
  std::once_flag installed_;
  std::mutex mutex_;
  std::map<std::pair<std::uint32_t, std::string>, std::shared_ptr<std::atomic<std::uint64_t>>> counters_;
};

}  // namespace icom::internal
