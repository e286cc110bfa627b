#pragma once
// A Cyclone sertype and serdata for samples that icom holds serialised already: the XCDR1
// bytes of a generated type (icom/idl/cdr.hpp) under its DDS type name, as rmw_cyclonedds
// puts them on the wire (ros2_typed_format.cpp). The serdata is bytes and nothing else: it
// never serialises or deserialises a sample (icom writes with dds_writecdr and reads with
// dds_takecdr), so one sertype serves every generated type; only its name differs.
//  - keyless (one instance), no XTypes type information (matched by topic and type name, as
//    rmw_cyclonedds' own sertype), allowed_data_representation XCDR1 only: Cyclone then gives
//    the endpoints [XCDR1], and an XCDR2-only peer does not match (no silent misreading);
//  - a written sample is made by the caller into a serdata of ours (make_cdr_serdata: small
//    ones inline in the serdata's allocation, large ones in a block of the participant's
//    Recycler), or is a loaned slot's own block (wrap_cdr_block: no copy before the socket);
//  - a received sample is copied once from Cyclone's fragments into the same kinds of memory,
//    contiguous, which the transport's take path reads through to_ser_ref.

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_sertype.h>

#include <cstddef>
#include <cstdint>

#include "dds/recycler.hpp"

namespace icom::internal::dds {

// The sertype of DDS type `type_name` (copied), its blocks from `recycler`. Cyclone owns the
// result once dds_create_topic_sertype() succeeded; on failure the caller unrefs it.
ddsi_sertype* make_cdr_sertype(const char* type_name, Recycler* recycler);

// Whether `type` is one of make_cdr_sertype's.
bool is_cdr_sertype(const ddsi_sertype* type) noexcept;

// A serdata of `type` (one of ours) holding `size` bytes (the encapsulation header included)
// that the caller writes at `out` before handing it over; the bytes after `size` up to the
// next multiple of 4 are zeroed and belong to the sample (serdata size = size padded to 4).
// One reference for the caller, which dds_writecdr() consumes. nullptr: out of memory.
ddsi_serdata* make_cdr_serdata(const ddsi_sertype* type, std::size_t size, std::byte*& out) noexcept;

// A serdata of `type` over bytes already serialised in `block` (a slot's, from `recycler`):
// the sample is [offset, offset + size), size a multiple of 4, written by the caller. Takes
// the block (given back to `recycler` when the serdata is freed, also when this returns
// nullptr: out of memory).
ddsi_serdata* wrap_cdr_block(const ddsi_sertype* type, Recycler* recycler, Block block, std::size_t offset,
                             std::uint32_t size) noexcept;

}  // namespace icom::internal::dds
