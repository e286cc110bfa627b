#pragma once
// icom's own Cyclone serdata for icom_dds::Envelope2: the serialised sample, held in memory
// icom chooses, with no copy that the wire does not need.
//
// Cyclone's default serdata (what a topic made from the idlc descriptor gets) serialises every
// written sample into a fresh heap buffer and copies every received one into another; at 9 MiB
// a fresh buffer is ~2300 page faults and a full pass over memory that was not in cache, per
// message and side (measured when this serdata replaced it: commit history of this file). Here:
//  - A loaned, published slot goes out as it is: the slot's memory has room for the CDR prefix
//    (the 4-byte encapsulation, the envelope's 100 fixed bytes, the sequence length) just
//    before the payload and for the padding after it, so the serialised sample is one
//    contiguous range of the slot, which Cyclone's transmit path references fragment by
//    fragment (to_ser_ref) until every reader has acknowledged it. The slot's memory is the
//    serdata's from then on; freeing the serdata gives it back to the Recycler.
//  - Everything else (dds_write of a sample: copying publish, bridging, small messages) and
//    every received sample is serialised into a block from the Recycler: memory that has been
//    used before, not a fresh mapping.
// The bytes on the wire are the ones the idlc type produces (XCDR1, little-endian, the
// padding count in the encapsulation options), so peers with the generated type (other icom
// builds, Python, ddsperf-style tools) interoperate; the type name is the same and, like the
// idlc descriptor built with NO_TYPE_INFO, it carries no XTypes type information.

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_sertype.h>

#include <cstddef>
#include <cstdint>
#include <span>

#include "dds/recycler.hpp"

namespace icom::internal::dds {

// The CDR prefix of an envelope: encapsulation header, fixed block, sequence length.
inline constexpr std::size_t kEnvelopePrefix = 4 + 100 + 4;
// Room a slot keeps before its data (>= kEnvelopePrefix, a multiple of 64 so the data stays
// 64-byte aligned) and after it (the serialised size is padded to a multiple of 4).
inline constexpr std::size_t kSlotHeadroom = 128;
inline constexpr std::size_t kSlotTailroom = 64;

// The icom_dds::Envelope2 sertype of a participant, its blocks from `recycler`. Cyclone owns
// the result once dds_create_topic_sertype() succeeded; on failure the caller unrefs it
// (ddsi_sertype_unref).
ddsi_sertype* make_envelope_sertype(Recycler* recycler);

// Whether `type` is one of ours (a topic of the participant made with make_envelope_sertype).
bool is_envelope_sertype(const ddsi_sertype* type) noexcept;

// A serdata for `type` (one of ours) over bytes that are already serialised in `block`: the
// sample occupies [offset, offset + size) (size a multiple of 4, prefix and padding written
// by the caller). Takes the block (given back to `recycler` when the serdata is freed, also
// when this returns nullptr: out of memory); one reference for the caller, which
// dds_writecdr() consumes.
ddsi_serdata* make_serialised(const ddsi_sertype* type, Recycler* recycler, Block block, std::size_t offset,
                              std::uint32_t size) noexcept;

// The serialised bytes of `d` when it is one of ours (contiguous; no reference taken).
bool serialised_bytes(const ddsi_serdata* d, std::span<const std::byte>& bytes) noexcept;

// Takes the block of `d` into `taken`, leaving `replacement` in its place to be given back
// with `d`: when `d` is one of ours, received (from the network, or converted from a local
// writer of another type: never a writer's own sample, which its history may send again) and
// holds at most `max_refs` references. The caller knows who holds the others (the delivery
// in progress) and that they read no more of it. False, nothing changed, otherwise.
bool exchange_block(ddsi_serdata* d, Block replacement, Block& taken, std::uint32_t max_refs) noexcept;

// Writes the CDR prefix of an envelope of `payload_size` bytes with fixed block `fields` at
// `out` (kEnvelopePrefix bytes) and zeroes the padding after the payload (up to 3 bytes at
// out + kEnvelopePrefix + payload_size); returns the serialised size (prefix, payload,
// padding). The payload in between is the caller's.
std::uint32_t write_prefix(std::byte* out, const std::uint8_t* fields, std::uint32_t payload_size) noexcept;

}  // namespace icom::internal::dds
