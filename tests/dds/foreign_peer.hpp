#pragma once
// A foreign peer for the DDS tests, written with Cyclone directly (the idlc-generated type and
// Cyclone's own serialisation, no icom code): a participant on this test's domain and a
// reliable QoS in the DDS partition of icom's `system`, so its endpoints meet icom's. The
// caller deletes both.

#include <dds/dds.h>

#include <cstdint>
#include <string>
#include <thread>

#include "dds_test_support.hpp"
#include "icom_dds.h"

namespace dds_test {

struct ForeignPeer {
  dds_entity_t participant = 0;
  dds_qos_t* qos = nullptr;
};

inline ForeignPeer foreign_peer(const std::string& system) {
  ForeignPeer peer;
  peer.participant = dds_create_participant(static_cast<dds_domainid_t>(domain_id()), nullptr, nullptr);
  peer.qos = dds_create_qos();
  dds_qset_reliability(peer.qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  const std::string partition = "icom." + system;
  dds_qset_partition1(peer.qos, partition.c_str());
  return peer;
}

// A plain Cyclone endpoint (the idlc type, KEEP_ALL, reliable) on DDS topic `name` in icom's
// partition of `system`, matched with `matched` icom endpoints (waited for, up to 10 s). Zero
// handles when something failed; the caller deletes `participant`.
struct ForeignEndpoint {
  dds_entity_t participant = 0;
  dds_entity_t endpoint = 0;  // the reader or the writer
};

inline ForeignEndpoint foreign_envelope_endpoint(const std::string& system, const std::string& name,
                                                 bool writer, std::uint32_t matched = 1) {
  auto [participant, qos] = foreign_peer(system);
  ForeignEndpoint made{participant, 0};
  if (participant <= 0) return {};
  const dds_entity_t topic =
      dds_create_topic(participant, &icom_dds_Envelope2_desc, name.c_str(), nullptr, nullptr);
  dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
  if (topic > 0)
    made.endpoint = writer ? dds_create_writer(participant, topic, qos, nullptr)
                           : dds_create_reader(participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  if (made.endpoint <= 0) {
    made.endpoint = 0;
    return made;
  }
  const bool ok = eventually([&] {
    std::uint32_t count = 0;
    if (writer) {
      dds_publication_matched_status_t status{};
      dds_get_publication_matched_status(made.endpoint, &status);
      count = status.current_count;
    } else {
      dds_subscription_matched_status_t status{};
      dds_get_subscription_matched_status(made.endpoint, &status);
      count = status.current_count;
    }
    return count == matched;
  });
  if (!ok) made.endpoint = 0;
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the icom side matched too
  return made;
}

}  // namespace dds_test
