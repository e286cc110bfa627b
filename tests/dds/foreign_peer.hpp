#pragma once
// A foreign peer for the DDS tests, written with Cyclone directly (the idlc-generated type and
// Cyclone's own serialisation, no icom code): a participant on this test's domain and a
// reliable QoS in the DDS partition of icom's `system`, so its endpoints meet icom's. The
// caller deletes both.

#include <dds/dds.h>

#include <string>

#include "dds_test_support.hpp"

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

}  // namespace dds_test
